// control/impact.hpp - an impact on a character (a hit by the opponent or a
// scripted hit from HITS.jsonl) and its effect on the character's velocity.
//
// The response treats the character as physics' "effective body" of the
// struck segment at that instant (physics::effectiveSegments, the model
// Moore & Wilhelms' response in physics/collision.hpp uses): for the
// pelvis, abdomen, chest or head the whole body locked rigid, so the root
// gets dv = J / m and dw = I^-1 (r x J) about the centre of mass; for a
// limb segment the limb locked rigid, swinging about its root joint (upper
// arm or thigh) with the angular velocity that moves its centre by J / m
// plus its own spin. Velocities are in the model's frames (joint rates in
// the parent's frame).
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
