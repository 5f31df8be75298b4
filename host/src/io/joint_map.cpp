#include "io/joint_map.hpp"

#include <cmath>

#include "io/json_util.hpp"

namespace doppel::io {

using namespace json_util;
using model::kSegmentCount;

namespace {
constexpr double kMaxBoneMetres = 10.0;      // a segment's offset from its parent
constexpr double kMinLimbBoneMetres = 0.01;  // upper arm, forearm, thigh, shin
constexpr double kMaxPositionMetres = 1000.0; // any position channel, scaled
} // namespace

JointMap parseJointMap(const std::string &text, const std::string &source)
{
	json j = parse(text, source);
	if (string(member(j, "format", source, ""), source, "format") != "doppel-jointmap")
		fail(source, "format", "expected \"doppel-jointmap\"");
	if (number(member(j, "version", source, ""), source, "version", 0, 1e9) != 1)
		fail(source, "version", "only version 1 is supported");
	JointMap m;
	if (const json *n = optionalMember(j, "name"))
		m.name = string(*n, source, "name");
	m.scale = number(member(j, "scale_m_per_unit", source, ""), source, "scale_m_per_unit", 1e-6, 1e3);
	if (const json *d = optionalMember(j, "drop_first_frames"))
		m.dropFirstFrames = static_cast<int>(number(*d, source, "drop_first_frames", 0, 1e6));
	const json &segs = member(j, "segments", source, "");
	if (!segs.is_object())
		fail(source, "segments", "expected an object keyed by segment name");
	for (auto it = segs.begin(); it != segs.end(); ++it)
		if (!model::segmentFromName(it.key()))
			fail(source, "segments." + it.key(), "not a human-model segment name");
	for (int s = 0; s < kSegmentCount; ++s) {
		std::string name(model::segmentName(s));
		const json &e = member(segs, name.c_str(), source, "segments");
		std::string f = "segments." + name;
		m.origin[s] = string(member(e, "origin", source, f), source, f + ".origin");
		const json *fr = optionalMember(e, "frame");
		m.frame[s] = fr ? string(*fr, source, f + ".frame") : m.origin[s];
		if (const json *t = optionalMember(e, "tip_end_of"))
			m.tipEndOf[s] = string(*t, source, f + ".tip_end_of");
	}
	return m;
}

JointMap loadJointMap(const std::string &path) { return parseJointMap(readFile(path), path); }

MappedClip::MappedClip(BvhClip clip, const JointMap &map, const std::string &source)
    : clip_(std::move(clip)), scale_(map.scale), drop_(map.dropFirstFrames)
{
	frameCount_ = clip_.frameCount - drop_;
	if (frameCount_ <= 0)
		throw InputError(source + ": MOTION: no frames left after dropping " +
				 std::to_string(drop_) + " (joint map drop_first_frames)");
	auto need = [&](const std::string &joint, int s, const char *what) {
		int i = clip_.find(joint);
		if (i < 0)
			throw InputError(source + ": joint map " + map.name + ": segment " +
					 std::string(model::segmentName(s)) + " " + what + " '" + joint +
					 "' is not a joint of this BVH");
		return i;
	};
	for (int s = 0; s < kSegmentCount; ++s) {
		originJoint_[s] = need(map.origin[s], s, "origin");
		frameJoint_[s] = need(map.frame[s], s, "frame");
	}
	// Rest pose = all channels zero; BVH rest rotations are the identity, so
	// offsets are plain differences of rest positions.
	std::vector<Vec3> rest(clip_.joints.size());
	for (size_t i = 0; i < clip_.joints.size(); ++i) {
		const BvhJoint &jt = clip_.joints[i];
		rest[i] = (jt.parent < 0 ? Vec3(0.0) : rest[jt.parent]) + jt.offset;
	}
	skeleton_ = model::Skeleton{};
	for (int s = 1; s < kSegmentCount; ++s) {
		int p = model::segmentParent(s);
		skeleton_.offset[s] = (rest[originJoint_[s]] - rest[originJoint_[p]]) * scale_;
		skeleton_.tip[p] = skeleton_.offset[s];
	}
	// Chain segments with several children (pelvis, chest) point their tip at
	// the spine child.
	skeleton_.tip[model::kPelvis] = skeleton_.offset[model::kAbdomen];
	skeleton_.tip[model::kChest] = skeleton_.offset[model::kHead];
	for (int s = 0; s < kSegmentCount; ++s) {
		if (map.tipEndOf[s].empty())
			continue;
		int j = need(map.tipEndOf[s], s, "tip_end_of");
		if (!clip_.joints[j].hasEnd)
			throw InputError(source + ": joint map " + map.name + ": segment " +
					 std::string(model::segmentName(s)) + " tip_end_of '" +
					 map.tipEndOf[s] + "' has no End Site");
		skeleton_.tip[s] = (rest[j] + clip_.joints[j].endOffset - rest[originJoint_[s]]) * scale_;
	}
	// Pelvis tip for the capsule: between the hips.
	skeleton_.tip[model::kPelvis] =
		0.5 * (skeleton_.offset[model::kLThigh] + skeleton_.offset[model::kRThigh]);

	// A skeleton the solver and the synthesiser can work with: the limb
	// bones have length, and nothing is larger than a body at this scale.
	const std::string at = source + ": joint map " + map.name + " at " + std::to_string(scale_) + " m/unit: ";
	for (int s = 1; s < kSegmentCount; ++s) {
		const double len = glm::length(skeleton_.offset[s]);
		if (len > kMaxBoneMetres)
			throw InputError(at + "segment " + std::string(model::segmentName(s)) + " starts " +
					 std::to_string(len) + " m from its parent (more than " +
					 std::to_string(static_cast<int>(kMaxBoneMetres)) + " m): wrong scale?");
	}
	for (int s : {model::kLForearm, model::kLHand, model::kRForearm, model::kRHand, model::kLShin,
		      model::kLFoot, model::kRShin, model::kRFoot}) {
		if (glm::length(skeleton_.offset[s]) < kMinLimbBoneMetres)
			throw InputError(at + "segment " + std::string(model::segmentName(s)) +
					 " starts where its parent does: a limb bone of zero length");
	}
	// Positions in the motion (root and any other position channels).
	for (int f = 0; f < clip_.frameCount; ++f) {
		const double *v = clip_.frame(f);
		for (const BvhJoint &jt : clip_.joints)
			for (size_t c = 0; c < jt.channels.size(); ++c) {
				BvhChannel ch = jt.channels[c];
				bool position = ch == BvhChannel::kXpos || ch == BvhChannel::kYpos || ch == BvhChannel::kZpos;
				if (position && std::abs(v[jt.firstChannel + c] * scale_) > kMaxPositionMetres)
					throw InputError(source + ": MOTION: frame " + std::to_string(f) + ": joint '" +
							 jt.name + "' is more than 1 km from the origin at " +
							 std::to_string(scale_) + " m/unit: wrong scale?");
			}
	}
}

model::Pose MappedClip::pose(int i) const
{
	BvhPose bp = bvhForwardKinematics(clip_, i + drop_);
	model::Pose p;
	for (int s = 0; s < kSegmentCount; ++s) {
		p.position[s] = bp.position[originJoint_[s]] * scale_;
		p.rotation[s] = bp.rotation[frameJoint_[s]];
	}
	return p;
}

model::Posture MappedClip::posture(int i) const { return model::postureFromPose(pose(i)); }

} // namespace doppel::io
