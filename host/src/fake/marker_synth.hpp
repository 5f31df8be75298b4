// fake/marker_synth.hpp - virtual markers: place a marker set on a posed
// body and degrade the result like a real capture would (noise, dropouts,
// occlusions). Deterministic for a given seed.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "model/human_model.hpp"
#include "solve/marker_frame.hpp"
#include "solve/marker_set.hpp"

namespace doppel::fake {

struct SynthOptions {
	double noiseMm = 0.0;        // Gaussian sigma per coordinate, millimetres
	double dropout = 0.0;        // probability a marker is missing in a frame
	double occlusionRate = 0.0;  // occlusions started per marker per second
	double occlusionSeconds = 0.2; // length of each occlusion
	int cameras = 3;             // reported "cams" for a visible marker
	// Total dropouts: frames at times in [begin, end) carry no markers and
	// no segment poses (a player leaving the cameras' view, a blinded box).
	std::vector<std::array<double, 2>> blackouts;
	uint64_t seed = 1;
};

class MarkerSynth {
public:
	MarkerSynth(solve::MarkerSet set, SynthOptions options);

	// Markers of one frame of a body whose segments are at @pose (world).
	// Clusters whose markers are all visible also get a segment pose, fitted
	// to their noisy markers as the box does.
	solve::MarkerFrame frame(const model::Pose &pose, int64_t frameNumber, double t);

	const solve::MarkerSet &markerSet() const { return set_; }

private:
	solve::MarkerSet set_;
	SynthOptions options_;
	std::mt19937_64 rng_;
	std::vector<double> occludedUntil_;
};

} // namespace doppel::fake
