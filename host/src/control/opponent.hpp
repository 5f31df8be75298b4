// control/opponent.hpp - the autonomous opponent (Oshita 2006 section 7):
// it approaches the avatar and attacks with motions chosen at random
// (seeded) from a motion set, tracking them with the same PD controllers
// as the avatar. Contacts between the two characters' capsules get the
// Moore & Wilhelms impulse of physics::collide(); the avatar's share is a
// hit (an Impact for the coordinator), the opponent takes the opposite one
// through applyImpact().
//
// Motion set: attack windows found in a clip (the boxing clip 13_18): every
// local maximum of a hand's speed relative to the pelvis above
// attackSpeed, at least 0.5 s from the previous one, gives the window
// [peak - 0.45 s, peak + 0.35 s]. The first second of the clip before the
// first window is the guard it plays while approaching and waiting.
//
// Behaviour: approach (walking towards the avatar at walkSpeed with the
// walking motion, or gliding in its guard without one, while farther than
// attackRange), attack (a random window, standing,
// facing the avatar), wait (guard, pauseMin .. pauseMax s, random), then
// again. Random choices use std::mt19937_64 (its sequence is fixed by the
// standard) with plain modulo arithmetic, so a seed gives the same choices
// on every platform.
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "control/impact.hpp"
#include "control/motion_clip.hpp"
#include "physics/collision.hpp"
#include "walk/walk_motion.hpp"

namespace doppel::control {

struct OpponentOptions {
	uint64_t seed = 1;
	Vec3 start{0.0, 0.0, 2.5}; // floor position, world
	double walkSpeed = 0.8;    // m/s
	double attackRange = 0.75; // m, pelvis to pelvis on the floor
	double pauseMin = 0.6, pauseMax = 1.8; // s
	double attackSpeed = 3.0;  // m/s, hand speed that marks a punch
	double minImpulse = 1.0;   // N s: lighter contacts are brushes, not hits
	double cooldown = 0.4;     // s between hits
	Gains gains{};
};

struct AttackWindow {
	double start = 0.0, end = 0.0;
};

// Attack windows of a clip (see the header comment).
std::vector<AttackWindow> findAttacks(const MotionClip &clip, double attackSpeed);

class Opponent {
public:
	enum class Mode { kApproach, kAttack, kWait };
	// @clip is borrowed and must outlive the opponent; @skel is its body.
	// Throws std::invalid_argument when the clip has no attack window.
	// @walk (borrowed, may be null): a walking motion for the opponent's
	// body; with it the opponent walks when it approaches, else it glides
	// in its guard.
	Opponent(const MotionClip &clip, const model::Skeleton &skel, OpponentOptions options,
		 const walk::WalkMotion *walk = nullptr);

	// Advance by dt towards the avatar at @avatarPose; returns the hit it
	// lands on the avatar this step, if any.
	std::optional<Impact> step(double t, double dt, const model::Skeleton &avatarSkel,
				   const model::Pose &avatarPose);

	const CharacterState &state() const { return state_; }
	const model::Pose &pose() const { return pose_; }
	const model::Skeleton &skeleton() const { return skel_; }
	Mode mode() const { return mode_; }
	int attack() const { return attack_; } // window index, -1 when not attacking
	const std::vector<AttackWindow> &attacks() const { return attacks_; }

private:
	void startMode(Mode m, double t, const model::Pose &avatarPose);

	const MotionClip &clip_;
	model::Skeleton skel_;
	OpponentOptions options_;
	std::vector<AttackWindow> attacks_;
	AttackWindow guard_;
	std::mt19937_64 rng_;
	Mode mode_ = Mode::kApproach;
	int attack_ = -1;
	double modeStart_ = 0.0, modeEnd_ = 0.0;
	double clipStart_ = 0.0; // clip time at modeStart_
	Placement place_;
	Vec3 floor_{0.0};        // where it stands
	double yaw_ = 0.0;       // facing
	double lastHit_ = -1e9;
	CharacterState state_;
	model::Pose pose_, prevPose_, prevAvatar_;
	bool havePrev_ = false, havePrevAvatar_ = false;
	std::vector<physics::Contact> contacts_;
	const walk::WalkMotion *walk_ = nullptr;
	Vec3 walkRoot_{0.0};
	double walkHeading_ = 0.0, walkTime_ = 0.0;
	Posture walkPrev_;
	bool haveWalkPrev_ = false;
};

} // namespace doppel::control
