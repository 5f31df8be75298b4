// control/input_buffer.hpp - the input motion as the fixed-step controller
// sees it: solved postures arrive at their own times and rate; the buffer
// gives the target (posture and velocity) at any controller time.
//
// Between two frames the posture is interpolated (root lerped, rotations
// slerped) and the velocity is the pair's finite difference. Past the last
// frame the last posture is held with zero velocity (a live stream that
// has not delivered yet, or has stopped); before the first, the first is
// held. Frames must come in time order; a frame whose time is not after
// the last one replaces it. Only the frames needed for times after
// the last one sampled minus keepSeconds are kept.
#pragma once

#include <deque>

#include "control/tracking.hpp"

namespace doppel::control {

class InputBuffer {
public:
	explicit InputBuffer(double keepSeconds = 1.0) : keep_(keepSeconds) {}
	void push(double t, const Posture &posture);
	bool empty() const { return frames_.empty(); }
	// Target at time t. Requires !empty().
	Target sample(double t);
	double lastTime() const { return frames_.empty() ? 0.0 : frames_.back().t; }

private:
	struct Frame {
		double t;
		Posture posture;
	};
	double keep_;
	std::deque<Frame> frames_;
};

// Interpolation between two postures (root lerped, rotations slerped).
Posture interpolatePosture(const Posture &a, const Posture &b, double u);

} // namespace doppel::control
