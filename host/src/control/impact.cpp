// control/impact.cpp - diagonal-inertia impulse response.
#include "control/impact.hpp"

#include <cmath>

namespace doppel::control {

using namespace model;

namespace {

Vec3 segmentCom(const Skeleton &skel, const Pose &pose, int s)
{
	// The same centre fractions as model::centreOfMass would need; the
	// midpoint of the segment is close enough for the lever arms here.
	return pose.position[s] + pose.rotation[s] * (0.5 * skel.tip[s]);
}

bool carries(int ancestor, int s)
{
	for (; s >= 0; s = segmentParent(s))
		if (s == ancestor)
			return true;
	return false;
}

// Inertia about a unit axis through @pivot of the segments under @top
// (all segments for top < 0), point masses.
double inertiaAbout(const Skeleton &skel, const Pose &pose, int top, const Vec3 &pivot, const Vec3 &axis)
{
	double I = 0.0;
	for (int s = 0; s < kSegmentCount; ++s) {
		if (top >= 0 && !carries(top, s))
			continue;
		const double m = massFraction(s) * skel.mass;
		const Vec3 d = segmentCom(skel, pose, s) - pivot;
		const double along = glm::dot(d, axis);
		I += m * (glm::dot(d, d) - along * along);
	}
	// Each segment's own inertia about its centre: a floor so that a
	// lever arm along the axis does not divide by zero.
	return I + 0.02 * skel.mass * 0.01;
}

} // namespace

void applyImpact(CharacterState &state, const Skeleton &skel, const Impact &hit)
{
	const double len = glm::length(hit.direction);
	if (!(hit.impulse > 0.0) || !(len > 0.0))
		return;
	const Vec3 J = hit.direction / len * hit.impulse;
	const Pose pose = forwardKinematics(skel, state.posture);
	const Vec3 point = segmentCom(skel, pose, hit.segment);
	state.velocity.rootPosition += J / skel.mass;
	const Vec3 com = centreOfMass(skel, pose);
	auto angular = [&](int top, const Vec3 &pivot) {
		const Vec3 L = glm::cross(point - pivot, J);
		const double l = glm::length(L);
		if (l < 1e-12)
			return Vec3(0.0);
		return L / inertiaAbout(skel, pose, top, pivot, L / l);
	};
	state.velocity.rootRotation += angular(-1, com);
	for (int s = hit.segment; s > kPelvis; s = segmentParent(s)) {
		const Vec3 w = angular(s, pose.position[s]); // world
		const int parent = segmentParent(s);
		state.velocity.joints[jointOfSegment(s)] += glm::inverse(pose.rotation[parent]) * w;
	}
}

} // namespace doppel::control
