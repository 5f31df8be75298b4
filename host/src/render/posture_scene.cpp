// render/posture_scene.cpp - see posture_scene.hpp.
#include "render/posture_scene.hpp"

#include <algorithm>
#include <cmath>

namespace doppel::render {

namespace {

using model::Vec3;

double legLength(const model::Skeleton &s)
{
	return glm::length(s.offset[model::kLShin]) + glm::length(s.offset[model::kLFoot]);
}

double spineLength(const model::Skeleton &s)
{
	return glm::length(s.offset[model::kChest]) + glm::length(s.offset[model::kHead]);
}

} // namespace

model::Skeleton skeletonFromRecord(const io::PostureRecord &r)
{
	// Segment rotations do not depend on the skeleton's dimensions.
	model::Pose rot = model::forwardKinematics(model::makeSkeleton({}), r.posture);
	model::Skeleton s;
	for (int i = 1; i < model::kSegmentCount; ++i) {
		int p = model::segmentParent(i);
		s.offset[size_t(i)] = glm::inverse(rot.rotation[size_t(p)]) * (r.origins[size_t(i)] - r.origins[size_t(p)]);
	}
	// Tips as makeSkeleton() sets them: the chain child's origin, the leaf
	// ends from the mean body shape scaled to this body.
	for (int i = 1; i < model::kSegmentCount; ++i)
		s.tip[size_t(model::segmentParent(i))] = s.offset[size_t(i)];
	s.tip[model::kChest] = s.offset[model::kHead];
	s.tip[model::kAbdomen] = s.offset[model::kChest];
	s.tip[model::kPelvis] = s.offset[model::kLThigh] * Vec3(0.0, 1.0, 1.0);
	model::Skeleton ref = model::makeSkeleton({});
	double legs = legLength(ref) > 0.0 ? legLength(s) / legLength(ref) : 1.0;
	double spine = spineLength(ref) > 0.0 ? spineLength(s) / spineLength(ref) : 1.0;
	double scale = std::isfinite(legs + spine) && legs + spine > 0.2 ? 0.5 * (legs + spine) : 1.0;
	for (int leaf : {model::kHead, model::kLHand, model::kRHand, model::kLToe, model::kRToe})
		s.tip[size_t(leaf)] = ref.tip[size_t(leaf)] * scale;
	return s;
}

Character characterFromRecord(const io::PostureRecord &r)
{
	Character c;
	c.skeleton = skeletonFromRecord(r);
	c.pose = model::forwardKinematics(c.skeleton, r.posture);
	return c;
}

Character guardOpponent(double stature, double x, double z, double heading)
{
	model::Proportions pr;
	pr.stature = stature;
	Character c;
	c.skeleton = model::makeSkeleton(pr);
	const model::Skeleton &k = c.skeleton;
	double pelvisHeight = -(k.offset[model::kLThigh].y + k.offset[model::kLShin].y + k.offset[model::kLFoot].y) +
			      0.05 * stature / 1.7;
	model::Posture m;
	m.rootPosition = Vec3(x, pelvisHeight, z);
	m.rootRotation = Vec3(0.0, heading, 0.0);
	const double d = 3.14159265358979323846 / 180.0;
	m.joints[size_t(model::jointOfSegment(model::kLUpperArm))] = Vec3(0.0, 0.0, -70.0 * d);
	m.joints[size_t(model::jointOfSegment(model::kRUpperArm))] = Vec3(0.0, 0.0, 70.0 * d);
	m.joints[size_t(model::jointOfSegment(model::kLForearm))] = Vec3(0.0, -95.0 * d, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kRForearm))] = Vec3(0.0, 95.0 * d, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kLThigh))] = Vec3(-12.0 * d, 0.0, -4.0 * d);
	m.joints[size_t(model::jointOfSegment(model::kRThigh))] = Vec3(8.0 * d, 0.0, 4.0 * d);
	m.joints[size_t(model::jointOfSegment(model::kLShin))] = Vec3(14.0 * d, 0.0, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kRShin))] = Vec3(10.0 * d, 0.0, 0.0);
	c.pose = model::forwardKinematics(c.skeleton, m);
	// Stand on the floor: the lowest capsule surface at y = 0.
	double low = 1e9;
	for (const model::Capsule &k : model::collisionCapsules(c.skeleton, c.pose))
		low = std::min({low, k.a.y - k.radius, k.b.y - k.radius});
	m.rootPosition.y -= low;
	c.pose = model::forwardKinematics(c.skeleton, m);
	return c;
}

} // namespace doppel::render
