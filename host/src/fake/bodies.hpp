// fake/bodies.hpp - the bodies the evaluation plays its performers on: the
// CMU subject skeletons (data/skeletons/cmu, and the subjects of the clips in
// data/motions/cmu) and synthetic bodies drawn from a seed, with the fixed
// split into tuning and held-out bodies of data/bodies/split.json.
//
// A synthetic body (seed N): stature uniform in 1.40 - 2.00 m; a base shape
// blended between the CMU mean and the published body shape
// (model/body_shape.hpp) by a weight uniform in [0, 1], so it is centred on
// neither prior; then every segment's length scaled by its own factor,
// uniform in 0.90 - 1.10 (spine to chest, chest to neck, neck to vertex,
// shoulder width and height, upper arm, forearm, hand, hip width, hip depth,
// thigh, shin, foot, toes; the left and right side differ by up to 1 %); and
// finally the whole skeleton rescaled so its stature (standingStature) is
// the drawn one. Deterministic for a seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/joint_map.hpp"
#include "model/human_model.hpp"

namespace doppel::fake {

struct Body {
	std::string name;        // "cmu:02_06", "synthetic:1001" or the BVH path
	model::Skeleton skeleton;
	double stature = 0.0;    // metres: standingStature(skeleton)
};

// A body's stature as a tape measure gives it in doppel-fake's booth: the
// vertex (the head's tip) above the floor standing upright, each leg
// straight under its hip and the trunk and head as in the rest pose, with
// the toe joints on the floor (y = 0), as doppel-fake's performers stand
// every body. (model::bodyShapeOf's stature adds a published toe joint
// height of 0.012 H under the toes, 1.2 % more, and takes the head's tip
// as upright.)
double standingStature(const model::Skeleton &skeleton);

// A synthetic body (see above).
Body syntheticBody(uint64_t seed);

// The rest-pose skeleton of a BVH file (a subject skeleton or any clip of the
// subject) through @map (its drop_first_frames is ignored). Throws
// io::InputError naming the file.
Body bvhBody(const std::string &path, const io::JointMap &map, const std::string &name = "");

// "synthetic:SEED", "cmu:SUBJECT" (data/skeletons/cmu/SUBJECT.bvh, under
// @dataDir), "cmu-clip:CLIP" (the subject of data/motions/cmu/CLIP.bvh), or a
// path to a .bvh file. Throws io::InputError "--body: ..."
// for anything else.
Body bodyFromSpec(const std::string &spec, const io::JointMap &map, const std::string &dataDir);

// The fixed split (data/bodies/split.json, format "doppel-body-split"
// version 1).
struct BodySplit {
	std::vector<std::string> tuning;   // body specs
	std::vector<std::string> heldOut;  // body specs
	uint64_t tuningSeedFirst = 0, tuningSeedLast = 0;   // synthetic seeds
	uint64_t heldOutSeedFirst = 0, heldOutSeedLast = 0;
	// The first @count held-out synthetic bodies' specs.
	std::vector<std::string> heldOutSynthetic(int count) const;
	std::vector<std::string> tuningSynthetic(int count) const;
};
// Throws io::InputError "FILE: FIELD: PROBLEM" on a malformed file, a body
// in both halves or overlapping seed ranges.
BodySplit parseBodySplit(const std::string &text, const std::string &source);
BodySplit loadBodySplit(const std::string &path);

} // namespace doppel::fake
