// physics/ragdoll.hpp - a PD-driven MuJoCo ragdoll of the 20-segment human
// model, pushed from a standing pose (after Zordan et al. 2005, paper ref.
// 18), to generate the reaction database clips (issue 11 item 6). Built only
// when MuJoCo is found (library doppel::ragdoll).
//
// The ragdoll. One MuJoCo body per model segment, its frame the segment
// frame (so the recorded body rotations are the model's Pose and
// model::postureFromPose maps them back exactly). Capsules from
// model::collisionCapsules collide with the floor only (no self-collision);
// the feet are flat boxes from heel to toe tip. Masses are the de Leva
// fractions of model::massFraction, inertias those of solid cylinders along
// the capsules. Joints are chains of hinges with limits (hinges() lists
// them); clavicles and toes are welded. Each hinge has a position servo
// (gain kp, torque limit) and joint damping kd (integrated implicitly):
// tau = kp (target - q) - kd q', clamped.
//
// The controller, every step (1200 Hz). Standing: the hinges hold the
// standing pose, and both legs lean (hips against ankles, the pelvis level,
// at most ankleLimit) so the extrapolated centre of mass (XcoM, Hof 2005:
// CoM + v sqrt(l / g), l = the standing pelvis height) goes back over a
// point 3 cm (for 1.75 m) in front of the ankles; the trunk gives way
// passively and the arms swing forward, back or sideways against the XcoM's
// lead (armGain, from reflexDelay after the push's start on) (recover).
// When the XcoM leaves the support polygon (convex hull of the soles in
// contact) by more than stepMargin, from reflexDelay after the push's
// start on, one foot steps (the one off the floor,
// else the one on the side the XcoM heads, a tie broken by the seed; later
// steps alternate): its ankle follows an arc of swingTime, by leg IK with the
// pelvis as it is, to where the capture point will be at touchdown
// (growing as e^(t sqrt(g / l)) from the stance sole, predicted stepLead
// ahead) plus stepBeyond, keeping the standing foot spacing from the stance
// foot; the stance leg's IK keeps the pelvis upright at standing height.
// After a step both legs hold their feet by IK, the pelvis moved towards
// the middle of the soles. Up to maxSteps steps. When the chest tilts
// beyond fallTilt, the pelvis drops below fallHeight of its standing
// height, or no step is left and the XcoM is 0.35 m outside, the servo
// gains drop to fallGain of their values and the targets return to the
// standing pose (fall).
//
// Deterministic: the same skeleton, push, options and seed give the same
// clip bit for bit on the same build (MuJoCo is single-threaded here).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::physics {

using model::Vec3;

// One hinge of the ragdoll: which segment it moves, its axis in the
// segment frame, range (rad), servo gain (N m / rad) and damping
// (N m s / rad) for a 70 kg, 1.70 m body (scaled by mass and stature),
// torque limit (N m, same scaling).
struct Hinge {
	std::string name; // "<segment>_<axis>", e.g. "lthigh_x"
	int segment;
	Vec3 axis;
	double lo, hi;
	double kp, kd, torque;
};
// All hinges, in the order of the MuJoCo model's joints after the root.
const std::vector<Hinge> &hinges();

struct Push {
	int segment = model::kChest; // model::Segment pushed
	Vec3 direction{0, 0, -1};    // unit, horizontal, world (the body starts facing +Z at the origin)
	double impulse = 40.0;       // N s, delivered as a constant force over duration
	double duration = 0.1;       // s
};

struct ReactionOptions {
	double frameRate = 60.0;     // recorded frames per second (1200 / frameRate steps per frame)
	double preImpact = 0.2;      // s of standing recorded before the push
	double settleTime = 0.6;     // s simulated (not recorded) before that, to come to rest
	double maxDuration = 3.5;    // s, clip length cap (from the first recorded frame)
	double tailAfterSettled = 0.3; // s recorded after the body has settled
	bool stepping = true;        // protective steps enabled
	int maxSteps = 2;            // protective steps before giving up
	double stepMargin = 0.02;    // m the XcoM must be outside the support polygon to step
	double swingTime = 0.25;     // s of a step's swing (the foot travels in the first 70 %)
	double stepLead = 0.15;      // s added to the swing's remaining time when predicting the capture point
	double stepBeyond = 0.05;    // m past the capture point the swing ankle aims
	double armGain = 6.0;        // rad of arm swing per metre of XcoM lead (capped)
	double reflexDelay = 0.2;    // s from the push's start to the arm swing and the first step (reflex latency)
	double ankleLimit = 0.08;    // rad, largest lean of the legs the balance servo asks for
	double fallTilt = 0.8;       // rad of trunk tilt that starts a fall
	double fallHeight = 0.7;     // fraction of the standing pelvis height
	double fallGain = 0.25;      // servo gain factor once falling
	std::uint64_t seed = 1;      // stance jitter (+-1 degree per hinge) and tie-breaks
};

enum class Outcome { Recover, Step, Fall };
const char *outcomeName(Outcome o); // "recover", "step", "fall"

struct ReactionKeytimes {
	double impact = 0.0;         // s from the clip start: the push begins
	std::optional<double> step;  // first protective step's lift-off
	std::optional<double> ground; // first contact of anything but the feet with the floor
	double settled = 0.0;        // the CoM speed stays below 0.1 m/s from here on (or the clip end)
};

struct ReactionClip {
	std::vector<model::Posture> frames; // the model's posture per frame, metres
	double frameTime = 1.0 / 60.0;
	Outcome outcome = Outcome::Recover;
	ReactionKeytimes keytimes;
	int steps = 0;                // protective steps taken
	double standingPelvisHeight = 0.0; // m, at the clip start
	// Diagnostics over the recorded frames.
	double maxLimitExcess = 0.0;  // rad, largest hinge excursion beyond its range
	std::vector<Vec3> com;        // centre of mass per frame, world
};

// Simulate one push. Throws std::runtime_error when MuJoCo rejects the model
// or the simulation becomes unstable (non-finite state), naming the cause.
ReactionClip simulateReaction(const model::Skeleton &skel, const Push &push,
			      const ReactionOptions &options = {});

// The MJCF text of the ragdoll for a skeleton (also for inspection: the
// generator's --mjcf option writes it).
std::string ragdollMjcf(const model::Skeleton &skel);

} // namespace doppel::physics
