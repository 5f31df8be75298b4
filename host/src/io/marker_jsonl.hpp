// io/marker_jsonl.hpp - marker JSONL (DESIGN.md), one frame per line:
// {"frame":120,"t":1.2,"markers":[{"id":7,"label":"lhand","p":[x,y,z],
//   "cams":3,"res_mm":0.4}],"segments":[{"label":"pelvis","p":[x,y,z],
//   "q":[x,y,z,w],"err_mm":0.6}]}
// "label" is null for an unlabelled marker. Segment labels are cluster names.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "solve/marker_frame.hpp"
#include "solve/marker_set.hpp"

namespace doppel::io {

// Parse one line. @where is "FILE:LINE" for messages. Throws InputError
// "FILE:LINE: FIELD: PROBLEM": bad JSON, missing frame/t/markers, labels not
// in the marker set or used by two markers, non-finite or out-of-range
// coordinates (the shared ranges of solve/frame_limits.hpp: |p| <= 100 m),
// quaternions whose norm is not 1 +- 1e-3, more than 64 markers or 16
// segments.
solve::MarkerFrame parseMarkerLine(const std::string &line, const solve::MarkerSet &set,
				   const std::string &where);
// Serialise one frame as one line (no newline).
std::string formatMarkerLine(const solve::MarkerFrame &frame, const solve::MarkerSet &set);

// Reads a whole stream; blank lines are skipped. Frame numbers and times
// must increase from line to line (a repeated or backward frame is an
// error: it would make velocities infinite or negative). Throws InputError.
std::vector<solve::MarkerFrame> readMarkerJsonl(std::istream &in, const solve::MarkerSet &set,
						 const std::string &source);

} // namespace doppel::io
