// solve/frame_limits.hpp - the one set of ranges that every source of marker
// frames applies (the marker JSONL reader and writer, the UDP receiver), so
// a value one source rejects is rejected by all of them.
#pragma once

#include <cmath>

#include "solve/marker_frame.hpp"

namespace doppel::solve {

constexpr double kMaxFrameTime = 1e9;    // |t|, seconds (box clock)
constexpr double kMaxCoordinate = 100.0; // |p| per axis, metres
constexpr double kMaxResidualMm = 1e6;   // marker res_mm, segment err_mm

inline bool withinRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

// The marker-set index of the first label that two markers of @f carry, or
// -1 when every label is used at most once. A label seen twice means one of
// the two is a stray or a mislabel, and nothing in the frame says which.
inline int duplicateLabel(const MarkerFrame &f)
{
	for (size_t i = 0; i < f.markers.size(); ++i)
		for (size_t j = i + 1; j < f.markers.size(); ++j)
			if (f.markers[i].marker >= 0 && f.markers[i].marker == f.markers[j].marker)
				return f.markers[i].marker;
	return -1;
}

} // namespace doppel::solve
