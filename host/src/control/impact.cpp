// control/impact.cpp - diagonal-inertia impulse response.
#include "control/impact.hpp"

#include <cmath>

#include "physics/collision.hpp"

namespace doppel::control {

using namespace model;

void applyImpact(CharacterState &state, const Skeleton &skel, const Impact &hit)
{
	const double len = glm::length(hit.direction);
	if (!(hit.impulse > 0.0) || !(len > 0.0) || hit.segment < 0 || hit.segment >= kSegmentCount)
		return;
	const Vec3 J = hit.direction / len * hit.impulse;
	const Pose pose = forwardKinematics(skel, state.posture);
	const auto mask = physics::effectiveSegments(hit.segment);
	const physics::RigidBody body = physics::lockedBody(skel, pose, mask);
	if (!(body.mass > 0.0))
		return;
	// The impulse acts at the struck segment's centre of mass.
	const Vec3 point = pose.position[hit.segment] +
			   pose.rotation[hit.segment] * (physics::segmentCentreFraction(hit.segment) * skel.tip[hit.segment]);
	const Vec3 dv = J / body.mass;
	const Vec3 dw = glm::inverse(body.inertia) * glm::cross(point - body.centre, J);
	if (mask[kPelvis]) { // the whole body: the root moves and turns
		state.velocity.rootPosition += dv + glm::cross(dw, pose.position[kPelvis] - body.centre);
		state.velocity.rootRotation += dw;
		return;
	}
	// A limb: it swings about its root joint (the first segment of the
	// limb that carries mass: upper arm or thigh), the body stays.
	int root = hit.segment;
	while (segmentParent(root) >= 0 && mask[segmentParent(root)] && massFraction(segmentParent(root)) > 0.0)
		root = segmentParent(root);
	const Vec3 lever = body.centre - pose.position[root];
	const double l2 = glm::dot(lever, lever);
	// Angular velocity that moves the limb's centre by dv, plus its spin.
	Vec3 w = dw + (l2 > 1e-9 ? glm::cross(lever, dv) / l2 : Vec3(0.0));
	state.velocity.joints[jointOfSegment(root)] += glm::inverse(pose.rotation[segmentParent(root)]) * w;
}

} // namespace doppel::control
