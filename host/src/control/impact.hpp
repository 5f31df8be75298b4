// control/impact.hpp - an impact on a character (a hit by the opponent or a
// scripted hit from HITS.jsonl) and its effect on the character's velocity.
//
// The response is the impulse's effect on a chain of rigid bodies with the
// mass matrix approximated by its diagonal (a Jacobian-transpose
// response): the root gets dv = J / m and dw = I_body^-1 (r x J) about
// the centre of mass, and each joint between the hit segment and the root
// gets dw_j = (r_j x J) / I_j, I_j the inertia about the joint's axis of
// the segments it carries (point masses at the segments' centres of mass,
// de Leva's fractions), so a hit on a hand swings the arm more than the
// trunk. Velocities are in the model's frames (joint rates in the parent's
// frame).
#pragma once

#include "control/tracking.hpp"

namespace doppel::control {

struct Impact {
	double t = 0.0;         // s, controller time it applies at
	int segment = model::kChest;
	Vec3 direction{0.0, 0.0, -1.0}; // world, unit
	double impulse = 0.0;   // N s
};

// Change @state's velocity by the impact at the hit segment's centre of mass.
void applyImpact(CharacterState &state, const model::Skeleton &skel, const Impact &impact);

} // namespace doppel::control
