// control/tracking.hpp - the tracking controllers and the integrator
// (Oshita 2006 section 4).
//
// Every joint and the root orientation follow eq. 2,
//   qdd = k (q_target - q) + d (qd_target - qd),
// on rotation vectors (the error is the short-way rotation from q to the
// target, in the parent's frame, the frame the model's velocities use), with
// one k and d for all joints. The pelvis position follows eq. 3 with its own
// k_pelvis, d_pelvis. Two controllers run side by side, one on the input
// motion and one on the system-generated motion; their accelerations are
// summed with a weight per body part each (the coordinator sets them). The
// weights are not normalised: Fig. 7 of the paper gives the input a small
// weight and the reactive motion none right after a small impact, so the
// avatar drifts on the impact's velocity and is slowly pulled back.
//
// Defaults: k = 900 s^-2, d = 60 s^-1 (critically damped, omega = 30 rad/s):
// a unit step is at 50 % after 56 ms, 90 % after 130 ms, 99 % after 220 ms
// (continuous time; the 100 Hz integrator's figures are in the README and
// host_control_test). A ramp of constant velocity is followed without lag,
// since eq. 2 feeds the target velocity forward.
//
// The integrator is semi-implicit Euler at a fixed step: velocity first,
// then the posture with the new velocity (stable for omega * dt < 2).
#pragma once

#include <array>

#include "control/body_parts.hpp"
#include "model/human_model.hpp"

namespace doppel::control {

using model::Posture;
using model::Quat;
using model::Vec3;

struct Gains {
	double k = 900.0;       // s^-2, joints and root orientation (eq. 2)
	double d = 60.0;        // s^-1
	double kPelvis = 900.0; // s^-2, root position (eq. 3)
	double dPelvis = 60.0;  // s^-1
};

// Posture M and velocity Mdot of a character (model::Posture conventions).
struct CharacterState {
	Posture posture;
	Posture velocity;
};

// A target of a tracking controller: a posture and its velocity.
struct Target {
	Posture posture;
	Posture velocity;
};

// Eq. 2 for the root orientation and every joint, eq. 3 for the root
// position. The result uses the Posture layout for accelerations.
Posture trackingAcceleration(const CharacterState &state, const Target &target, const Gains &gains);

// Sum of the two controllers' outputs, each joint weighted by its part's
// weight (the root's position and orientation by the lower body's).
Posture blendAccelerations(const Posture &input, const PartWeights &inputWeights, const Posture &system,
			   const PartWeights &systemWeights);

// One semi-implicit Euler step of dt seconds.
void integrate(CharacterState &state, const Posture &acceleration, double dt);

// Blend two target postures per part (w = weight of b), for the foot and
// pelvis targets of the blended motion: root position lerped, rotations
// slerped.
Posture blendPostures(const Posture &a, const Posture &b, const PartWeights &wb);

} // namespace doppel::control
