// io/posture_jsonl.hpp - posture JSONL, written by doppel-solve (the solved
// posture) and doppel-fake --truth (the ground truth), read by doppel-eval.
// One frame per line:
// {"frame":0,"t":0.0,
//  "origins":{"pelvis":[x,y,z], ... all 20 segments, world, metres},
//  "root":{"p":[x,y,z],"q":[rotation vector]},
//  "joints":{"abdomen":[rotation vector], ... 19 joints named by the child
//            segment, each in its parent's frame, radians},
//  "confidence":{"pelvis":1.0, ...}}            (doppel-solve only)
#pragma once

#include <array>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::io {

struct PostureRecord {
	int64_t frame = 0;
	double t = 0.0;
	std::array<model::Vec3, model::kSegmentCount> origins{};
	model::Posture posture;
	std::optional<std::array<double, model::kSegmentCount>> confidence;
};

std::string formatPostureLine(const PostureRecord &r);
// Throws InputError "FILE:LINE: FIELD: PROBLEM".
PostureRecord parsePostureLine(const std::string &line, const std::string &where);
// Frame numbers and times must increase from line to line.
std::vector<PostureRecord> readPostureJsonl(std::istream &in, const std::string &source);

} // namespace doppel::io
