// io/bvh.hpp - Biovision Hierarchy (BVH) files: parse, forward kinematics,
// and export of our human model's motion.
//
// Rotation channels are applied in the order listed (e.g. "Zrotation
// Yrotation Xrotation" gives R = Rz * Ry * Rx), as Blender and the CMU
// converter do. Lengths are in the file's own units; callers scale them.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::io {

using model::Quat;
using model::Vec3;

enum class BvhChannel { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
	std::string name;
	int parent = -1; // index into BvhClip::joints; -1 for the root
	Vec3 offset{0.0};
	std::vector<BvhChannel> channels;
	int firstChannel = 0; // index of channels[0] in a frame's values
	bool hasEnd = false;  // has an "End Site" child
	Vec3 endOffset{0.0};
};

struct BvhClip {
	std::vector<BvhJoint> joints; // parents precede children (file order)
	int channelCount = 0;
	double frameTime = 0.0; // seconds
	int frameCount = 0;
	std::vector<double> values; // frameCount * channelCount, degrees / units

	const double *frame(int i) const { return values.data() + static_cast<size_t>(i) * channelCount; }
	// Index of a joint by name, or -1.
	int find(const std::string &name) const;
};

// Parse BVH text. @source names the input in error messages (usually the
// path). Throws InputError "SOURCE:LINE: FIELD: PROBLEM" on malformed input:
// unknown keywords, bad numbers, wrong channel counts, frame lines with the
// wrong number of values, more or fewer frames than "Frames:" says, non-finite
// values or values beyond +-1e6, or more than 1024 joints / 1e7 values.
BvhClip parseBvh(const std::string &text, const std::string &source);
// Read and parse a file. Throws InputError (also when it cannot be read).
BvhClip loadBvh(const std::string &path);

// World transforms of every joint at one frame, in file units.
struct BvhPose {
	std::vector<Vec3> position;
	std::vector<Quat> rotation;
};
BvhPose bvhForwardKinematics(const BvhClip &clip, int frame);

// Write the motion of a human model as BVH: 20 joints named like the model
// segments (root "pelvis" with 6 channels Xposition Yposition Zposition
// Zrotation Yrotation Xrotation, every other joint 3 rotation channels in
// the same ZYX order), End Sites at the leaf tips. Units: metres (1 BVH unit
// = 1 m, import into Blender with scale 1). The rest pose is the model's
// neutral T-pose. Channels are kept continuous across frames (no jumps at
// +-180 degrees). @frameTime in seconds.
void writeBvh(std::ostream &out, const model::Skeleton &skel,
	      const std::vector<model::Posture> &frames, double frameTime);

// ZYX Euler angles (radians, order z, y, x) with R = Rz * Ry * Rx.
Vec3 eulerZyxFromQuat(const Quat &q);
// The Euler triple equal to @e (same rotation) that lies nearest @reference.
Vec3 nearestEulerZyx(const Vec3 &e, const Vec3 &reference);

} // namespace doppel::io
