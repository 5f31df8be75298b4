// fake/placement.hpp - where a player actually wears the markers. A booth
// never knows this exactly; the evaluation draws it per take (seeded) and
// synthesises the markers from it, and the solver is never told.
//
// Nominal places are on THIS body's anatomy, not the marker set file's
// offsets (in the frames of the human model: +X left, +Y up, +Z forward; H =
// the body's stature):
//  - cap (head cluster): its centroid kCapLift above the vertex (the head
//    segment's tip), the cap level;
//  - upper back (chest cluster): centred, 60 % of the way from the chest
//    origin up to the head origin, 0.07 H behind the spine, level;
//  - belt (pelvis cluster): centred, 0.03 H above the pelvis origin, 0.065 H
//    behind it;
//  - gloves: on the back of the hand, 45 % of the way from the wrist to the
//    finger tips, 2 cm above the hand's mid-plane;
//  - shoes: over the instep, half way from the ankle to the toe joint, at
//    80 % of the ankle's height above the toe joint plus 1 cm.
// Drawn errors (uniform, independent per axis, per take), the ranges of
// issue 12 (what a booth varies):
//  - cap: anywhere on the top of the head within +-capRange along X and Z,
//    following the crown (a sphere of radius 0.055 H under the vertex: the
//    cap tilts with the scalp; the arc is the centroid's) and turned about its normal by up to
//    +-capTwistDeg;
//  - upper back and belt: within +-range along X and Y on the back, +-1 cm
//    in depth (clothing), turned about the back's normal (Z) by up to
//    +-twistDeg and tilted about X and Y by up to +-tiltDeg;
//  - gloves and shoes: within +-range along the two axes of the surface
//    (hand: X, Z; foot: X, Z) and +-5 mm off it (Y).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/human_model.hpp"
#include "solve/marker_set.hpp"

namespace doppel::fake {

constexpr double kCapLift = 0.015; // m: cap fabric, marker base and radius above the scalp

struct PlacementRanges {
	double cap = 0.05, capTwistDeg = 15.0;
	double chest = 0.05, chestTwistDeg = 10.0, chestTiltDeg = 5.0;
	double belt = 0.05, beltTwistDeg = 8.0, beltTiltDeg = 5.0;
	double hand = 0.02, foot = 0.02;
	double depth = 0.01;   // clusters on the back: off the surface
	double normal = 0.005; // gloves and shoes: off the surface
};

struct ClusterPlacement {
	std::string name;
	int segment = -1;
	model::Vec3 nominal{0.0};  // centroid on this body (segment frame)
	model::Vec3 worn{0.0};     // where it is worn
	model::Quat rotation{1.0, 0.0, 0.0, 0.0}; // cluster frame -> segment frame
	// The error in the surface's own terms: cap: arc offsets along X and Z;
	// back/belt: offsets along X, Y and depth Z. Metres.
	model::Vec3 surfaceOffset{0.0};
	model::Vec3 angleDeg{0.0};  // twist about the normal, tilt about X, tilt about Y
};

struct MarkerPlacement {
	std::string label;
	int segment = -1;
	model::Vec3 nominal{0.0}, worn{0.0}; // segment frame
};

struct Placement {
	std::vector<ClusterPlacement> clusters; // in MarkerSet::clusters order
	std::vector<MarkerPlacement> markers;   // the single markers, in MarkerSet::markers order
};

// The body's nominal places, no error. @set must have a cluster on the
// head, chest and pelvis and single markers on hands and feet (booth13);
// throws std::invalid_argument for a cluster or single marker on another
// segment.
Placement nominalPlacement(const model::Skeleton &body, const solve::MarkerSet &set);
// Nominal places plus errors drawn from @seed within @ranges.
Placement drawPlacement(const model::Skeleton &body, const solve::MarkerSet &set, uint64_t seed,
			const PlacementRanges &ranges = {});
// @set with every marker's offsetInSegment (and each cluster's
// originInSegment) where @placement wears it; the clusters keep their
// geometry (inCluster). For synthesis only: the solver gets the file's set.
solve::MarkerSet wornMarkerSet(const solve::MarkerSet &set, const Placement &placement);
// JSON object of a placement (nominal, worn, error in cm and degrees).
std::string placementJson(const Placement &placement);

} // namespace doppel::fake
