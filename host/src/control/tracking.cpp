// control/tracking.cpp - eq. 2 and 3, weighting and the integrator.
#include "control/tracking.hpp"

#include "model/rotvec.hpp"

namespace doppel::control {

namespace {

// Short-way rotation taking q to target, in the parent's frame (the frame
// of the model's angular velocities: w = log(R_b R_a^T) / dt).
Vec3 rotationError(const Vec3 &target, const Vec3 &q) { return model::rotvecCompose(target, -q); }

} // namespace

Posture trackingAcceleration(const CharacterState &s, const Target &t, const Gains &g)
{
	Posture a;
	a.rootPosition = g.kPelvis * (t.posture.rootPosition - s.posture.rootPosition) +
			 g.dPelvis * (t.velocity.rootPosition - s.velocity.rootPosition);
	a.rootRotation = g.k * rotationError(t.posture.rootRotation, s.posture.rootRotation) +
			 g.d * (t.velocity.rootRotation - s.velocity.rootRotation);
	for (int j = 0; j < model::kJointCount; ++j)
		a.joints[j] = g.k * rotationError(t.posture.joints[j], s.posture.joints[j]) +
			      g.d * (t.velocity.joints[j] - s.velocity.joints[j]);
	return a;
}

Posture blendAccelerations(const Posture &in, const PartWeights &wi, const Posture &sys, const PartWeights &ws)
{
	Posture a;
	a.rootPosition = wi[kPartLower] * in.rootPosition + ws[kPartLower] * sys.rootPosition;
	a.rootRotation = wi[kPartLower] * in.rootRotation + ws[kPartLower] * sys.rootRotation;
	for (int j = 0; j < model::kJointCount; ++j) {
		const int p = partOfSegment(j + 1);
		a.joints[j] = wi[p] * in.joints[j] + ws[p] * sys.joints[j];
	}
	return a;
}

void integrate(CharacterState &s, const Posture &acc, double dt)
{
	s.velocity.rootPosition += acc.rootPosition * dt;
	s.velocity.rootRotation += acc.rootRotation * dt;
	for (int j = 0; j < model::kJointCount; ++j)
		s.velocity.joints[j] += acc.joints[j] * dt;
	s.posture = model::integratePosture(s.posture, s.velocity, dt);
}

Posture blendPostures(const Posture &a, const Posture &b, const PartWeights &wb)
{
	Posture m;
	const double wl = wb[kPartLower];
	m.rootPosition = a.rootPosition + wl * (b.rootPosition - a.rootPosition);
	m.rootRotation = model::rotvecSlerp(a.rootRotation, b.rootRotation, wl);
	for (int j = 0; j < model::kJointCount; ++j)
		m.joints[j] = model::rotvecSlerp(a.joints[j], b.joints[j], wb[partOfSegment(j + 1)]);
	return m;
}

} // namespace doppel::control
