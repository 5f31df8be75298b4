// solve/marker_set.hpp - where the markers sit on the body (pure data).
// Parsed from a "doppel-markerset" JSON file by io::loadMarkerSet().
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "model/human_model.hpp"
#include "model/rotvec.hpp"

namespace doppel::solve {

using model::Quat;
using model::Vec3;

// A rigid cluster of markers on one segment. The cluster frame is parallel
// to the segment frame; its origin (the markers' centroid) sits at
// originInSegment. On the wire its segment-pose label is its index in
// MarkerSet::clusters (booth13: head 0, chest 1, pelvis 2).
struct Cluster {
	std::string name;
	int segment = -1;             // model::Segment
	Vec3 originInSegment{0.0};
	std::vector<int> markers;     // indices into MarkerSet::markers
	// How far (metres, any direction) the cluster may sit from its nominal
	// place on a player: originInSegment is only the starting point, the
	// performer calibration measures the placement.
	double placementRange = 0.05;
	// A cluster worn on the top of the head (a cap): its nominal origin is
	// this far (metres) above the vertex, which moves with the player's
	// head (placedOnBody); < 0 = a fixed nominal origin.
	double aboveVertex = -1.0;
};

struct MarkerDef {
	std::string label;
	int wireId = -1;
	int cluster = -1;             // index into clusters, or -1 for a single marker
	Vec3 inCluster{0.0};          // position in the cluster frame (cluster markers)
	int segment = -1;             // model::Segment the marker rides on
	Vec3 offsetInSegment{0.0};    // position in the segment frame (all markers)
	// Single markers: how far (metres) a player may wear it from its
	// nominal offset (clusters: the cluster's placementRange).
	double placementRange = 0.02;
};

struct MarkerSet {
	std::string name;
	double markerDiameter = 0.015;
	std::vector<Cluster> clusters;
	std::vector<MarkerDef> markers;

	std::optional<int> findLabel(const std::string &label) const;
	std::optional<int> findWireId(int wireId) const;
	std::optional<int> findCluster(const std::string &name) const;
	// The single (non-cluster) marker on a segment, if any.
	std::optional<int> singleMarkerOn(int segment) const;
	// The cluster on a segment, if any.
	std::optional<int> clusterOn(int segment) const;
	// Move a cluster's origin (segment frame) and its markers with it.
	void setClusterOrigin(int cluster, const Vec3 &originInSegment);
};

// The marker set at its nominal places on a body: clusters worn on the top
// of the head (aboveVertex >= 0) sit aboveVertex over the skeleton's vertex
// (head origin + tip), keeping the nominal x and z; everything else as
// given. What a synthesiser places at "nominal" and what the calibration
// starts from.
MarkerSet placedOnBody(const MarkerSet &set, const model::Skeleton &skeleton);

} // namespace doppel::solve
