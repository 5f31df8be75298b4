// control/input_buffer.cpp - interpolated or held input targets.
#include "control/input_buffer.hpp"

#include "model/rotvec.hpp"

namespace doppel::control {

Posture interpolatePosture(const Posture &a, const Posture &b, double u)
{
	Posture m;
	m.rootPosition = a.rootPosition + u * (b.rootPosition - a.rootPosition);
	m.rootRotation = model::rotvecSlerp(a.rootRotation, b.rootRotation, u);
	for (int j = 0; j < model::kJointCount; ++j)
		m.joints[j] = model::rotvecSlerp(a.joints[j], b.joints[j], u);
	return m;
}

void InputBuffer::push(double t, const Posture &posture)
{
	if (!frames_.empty() && !(t > frames_.back().t)) {
		frames_.back().posture = posture;
		return;
	}
	frames_.push_back(Frame{t, posture});
}

Target InputBuffer::sample(double t)
{
	// Drop frames no later sample can need (keep one before the window).
	while (frames_.size() > 2 && frames_[1].t < t - keep_)
		frames_.pop_front();
	Target out;
	if (t <= frames_.front().t) {
		out.posture = frames_.front().posture;
		return out;
	}
	if (t >= frames_.back().t) {
		out.posture = frames_.back().posture;
		return out;
	}
	size_t lo = 0, hi = frames_.size() - 1;
	while (hi - lo > 1) {
		size_t mid = (lo + hi) / 2;
		(frames_[mid].t <= t ? lo : hi) = mid;
	}
	const Frame &a = frames_[lo], &b = frames_[hi];
	const double dt = b.t - a.t;
	out.posture = interpolatePosture(a.posture, b.posture, (t - a.t) / dt);
	out.velocity = model::postureVelocity(a.posture, b.posture, dt);
	return out;
}

} // namespace doppel::control
