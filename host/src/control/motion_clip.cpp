// control/motion_clip.cpp - clip sampling and placement.
#include "control/motion_clip.hpp"

#include <algorithm>
#include <cmath>

#include "control/balance.hpp"
#include "control/input_buffer.hpp"
#include "model/rotvec.hpp"

namespace doppel::control {

Posture MotionClip::posture(double t) const
{
	if (frames.empty())
		return Posture{};
	const double f = std::clamp(t / frameTime, 0.0, static_cast<double>(frames.size() - 1));
	const size_t i = std::min(static_cast<size_t>(f), frames.size() - 1);
	if (i + 1 >= frames.size())
		return frames.back();
	return interpolatePosture(frames[i], frames[i + 1], f - static_cast<double>(i));
}

Target MotionClip::sample(double t) const
{
	Target out;
	out.posture = posture(t);
	if (frames.size() < 2 || t < 0.0 || t > duration())
		return out;
	const double h = frameTime;
	const double t0 = std::max(0.0, t - 0.5 * h), t1 = std::min(duration(), t + 0.5 * h);
	if (t1 > t0)
		out.velocity = model::postureVelocity(posture(t0), posture(t1), t1 - t0);
	return out;
}

Vec3 Placement::vector(const Vec3 &v) const { return model::rotvecRotate(yawRotvec(yaw), v) * scale; }

Vec3 Placement::point(const Vec3 &p) const { return vector(p - from) + to; }

Posture Placement::apply(const Posture &m) const
{
	Posture out = m;
	out.rootPosition = point(m.rootPosition);
	out.rootRotation = model::rotvecCompose(yawRotvec(yaw), m.rootRotation);
	return out;
}

Target Placement::apply(const Target &t) const
{
	Target out;
	out.posture = apply(t.posture);
	out.velocity = t.velocity;
	out.velocity.rootPosition = vector(t.velocity.rootPosition);
	out.velocity.rootRotation = model::rotvecRotate(yawRotvec(yaw), t.velocity.rootRotation);
	return out;
}

Placement alignPostures(const model::Skeleton &clipSkel, const Posture &clipPosture,
			const model::Skeleton &charSkel, const Posture &charPosture)
{
	Placement p;
	const double hc = headingOf(model::rotvecToQuat(clipPosture.rootRotation));
	const double ha = headingOf(model::rotvecToQuat(charPosture.rootRotation));
	p.yaw = ha - hc;
	p.from = Vec3(clipPosture.rootPosition.x, 0.0, clipPosture.rootPosition.z);
	p.to = Vec3(charPosture.rootPosition.x, 0.0, charPosture.rootPosition.z);
	const double lc = legLength(clipSkel), la = legLength(charSkel);
	p.scale = lc > 0.0 ? la / lc : 1.0;
	return p;
}

} // namespace doppel::control
