// control/coordinator.hpp - the avatar controller: the coordinator of
// Oshita 2006 (sections 3-5) with the two tracking controllers, the
// integrator, the foot contacts and the reactions to impacts.
//
// Each step (fixed dt = 1 / rate) takes the input target (the solved
// player posture and velocity in the capture area, interpolated or held to
// the step's time by an InputBuffer) and:
//  1. places the input in the world (the anchor: a yaw and a floor offset,
//     moved when the avatar comes back from a reaction somewhere else, so
//     that the player is tracked from where the avatar stands);
//  2. runs the reaction state machine: after an impact, type (a) weights
//     (section 5.2: the impact is first assumed small); when the XcoM
//     leaves the support polygon within type (a)'s phase 1 because of the
//     impact (lostMargin further out than the XcoM minus the impact's shift
//     of it: a walk's own momentum is no fall), the balance
//     state is watched for searchWindow more seconds and the one with the
//     largest balance value is the search key (eq. 5) into the reaction
//     database. The clip found gives type (b) (outcome step) or (c) (fall);
//     a "recover" clip (no protective step) means the impact is recovered
//     in the active control phase, so type (a) goes on without a clip. A
//     clip is placed where the avatar stands and timed so that its key
//     frame is the moment of that balance state. After a type (c) clip the
//     stand-up clip is played (section 5.4), then the input is tracked
//     again;
//  3. player recovery (beyond the paper, section 7's future work): during
//     phases 1-2 of a type (c) reaction, if the player's base of support
//     (relative to where the player's ankles stood at the impact, in the
//     player's heading frame) contains the XcoM the avatar had when its
//     balance was judged lost (relative to where the avatar's ankles
//     stood, in its heading frame: Hof's capture point, where a step stops
//     an inverted pendulum) for recoveryHold seconds, while the base the
//     player stood on at the impact does not (the player's own step made
//     the difference), the fall becomes a recovery: the reaction goes on
//     as type (b), blending back to the input over `blend` seconds from
//     there, and the input's lower body weight is raised to 1 so the
//     avatar takes the player's step;
//  4. weights per part (Fig. 7; eq. 6 on the upper body, arms and head);
//  5. the two controllers' accelerations, blended, integrated;
//  6. feet in contact - near the floor (within footContactLift of the
//     target foot's local floor: its lowest height lately, at least the
//     standing ankle height) and slow, in the avatar and in the blended
//     target, and within footLockReach of each other - are locked where
//     the target foot stands, in position and orientation, and the leg is
//     corrected by two-bone IK (solve::solveTwoBone) so the foot does not
//     slide; the leg's joint velocities follow the correction. Out of a
//     walk a lock creeps after its target foot at footCreep, so a lock
//     taken while blending does not keep the leg off the target's angles;
//  7. the balance state (XcoM, support polygon, key) of the new pose.
// Walking (section 6, when the library has a walking motion): the
// walk::WalkDetector watches the input (capture frame); while it says
// walking and no reaction runs, the walking motion, sampled at the
// detector's generic time, speed and turn and moved through the world by
// walk::rootMotion, is the system-generated motion. Its weight rises over
// walkBlend seconds after the start and falls over walkBlend after the
// stop. Section 6.3: the lower body and pelvis follow the walk (input
// weight 1 - blend); the upper body, arms and head take the input with
// weight g = eq6(1 - armSwing, player's hand and head speed sum, v) at a
// full walk (1 - blend (1 - g) while blending): an arm swinging like a
// walking arm, or still, leaves the upper body to the walk, any other
// movement (a punch, a wave) is tracked. While walking the anchor follows
// the avatar, so the player is tracked from where the avatar has walked
// to. An impact ends the walk.
// Deterministic: the same inputs, impacts and library give the same states.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "control/balance.hpp"
#include "control/impact.hpp"
#include "control/reaction_db.hpp"
#include "control/reaction_weights.hpp"
#include "walk/walk_detector.hpp"
#include "walk/walk_motion.hpp"

namespace doppel::control {

// Everything the controller plays besides the input, loaded by the app
// (control/library_files.hpp) and borrowed by the controller.
struct MotionLibrary {
	std::vector<ReactionClip> reactions;
	ReactionIndex index;
	std::optional<MotionClip> standUp;
	double standUpStart = 0.0; // where the stand-up clip starts rising (standUpSpan())
	double standUpEnd = 0.0;   // where it stands still
	// The walking motion (section 6.1); no walking without it.
	std::unique_ptr<walk::WalkMotion> walk;
	void addReaction(ReactionClip clip);
	void setStandUp(MotionClip clip);
};

// The part of a stand-up clip that is played: from 1 s before the pelvis
// first rises 10 % of the way from its lowest to its highest height (a
// clip may lie still for seconds first) to 0.5 s after it reaches 85 % of
// its highest height for good (clamped to the clip).
std::pair<double, double> standUpSpan(const MotionClip &clip);

struct ControllerOptions {
	double rate = 100.0;       // Hz, >= 100
	Gains gains{};
	WeightOptions weights{};
	double searchWindow = kSearchWindow; // s of balance watched after it is lost (clip keys: the same)
	double contactHeight = 0.05; // m, support polygon
	// The impact must make the loss of balance: the XcoM must be this much
	// further out of the support polygon than it would be without the
	// impact's shift of it (eq. 4 on the CoM's velocity change J / m). So a walk's
	// own momentum is no fall, and a push that moves the XcoM less than this
	// is recovered in place (the ankle and hip strategies' margin).
	double lostMargin = 0.04; // m
	double footContactLift = 0.03; // m above the standing ankle height
	double footContactSpeed = 0.3; // m/s, horizontal
	double footReleaseDistance = 0.04; // m, target foot away from its lock (3D)
	double footLockReach = 0.015; // m, avatar foot to target foot for a lock
	double footCreep = 0.03;      // m/s, a locked foot's creep to its target
	double footFloorRise = 0.1;   // m/s, how fast a foot's local floor forgets a low
	double speedSmoothing = 0.1; // s, low-pass of the eq. 6 speeds
	double walkBlend = 0.3;      // s, walking weight ramps
	bool playerRecovery = true;
	double recoveryHold = 0.1; // s
};

enum class Phase { kNone, k1, k2, k3, kTransition };
const char *phaseName(Phase p);      // "none", "1", "2", "3", "transition"
const char *reactionTypeName(ReactionType t); // nullptr for none, "a", "b", "c"

struct AvatarStatus {
	double t = 0.0;
	CharacterState state;
	model::Pose pose;
	model::Pose inputPose;       // the input as placed in the world
	PartWeights input = kAllOne; // weight of the input controller per part
	PartWeights system = kAllZero; // weight of the system-generated motion's
	Phase phase = Phase::kNone;
	ReactionType type = ReactionType::kNone;
	int clip = -1;               // reaction clip index, -1 = none
	bool standingUp = false;
	bool recoveredByPlayer = false; // this reaction was turned from a fall
	BalanceState balance;
	double heading = 0.0;
	std::array<bool, 2> footLocked{false, false}; // left, right
	int impacts = 0;             // impacts applied so far
	walk::WalkStatus walk;       // the detector's view of the input
	bool walking = false;        // the walking motion is being tracked
	double walkBlend = 0.0;      // its weight on the lower body
};

class AvatarController {
public:
	// @skel: the avatar's body (the calibrated player's). @library is
	// borrowed and must outlive the controller.
	AvatarController(const model::Skeleton &skel, const MotionLibrary &library, ControllerOptions options = {});

	// Start at time t standing in the input posture (capture frame = world).
	void reset(double t, const Target &input);
	double dt() const { return dt_; }
	// Time of the next step's result: sample the input there.
	double nextTime() const { return status_.t + dt_; }
	// Apply an impact now (its t is not used).
	void impact(const Impact &hit);
	// Advance one step with the input target at nextTime() and, when
	// known, the solver's confidence per segment of the newest input frame
	// (the walking detector bridges dropouts with it).
	const AvatarStatus &step(const Target &input,
				 const std::array<double, model::kSegmentCount> *confidence = nullptr);
	const AvatarStatus &status() const { return status_; }
	const model::Skeleton &skeleton() const { return skel_; }

private:
	struct Reaction {
		ReactionType type = ReactionType::kNone;
		double t0 = 0.0;          // impact
		bool searching = false;
		bool searched = false;    // one search per impact
		double searchStart = 0.0;
		BalanceState best;
		double bestTime = 0.0;
		int clip = -1;
		double clipOffset = 0.0;  // clip time = t + clipOffset
		double clipStart = 0.0;   // when the clip took over
		Placement place;
		double p2 = 0.0, p3 = 0.0, end = 0.0; // controller times
		bool standingUp = false;
		double s1 = 0.0, standOffset = 0.0; // stand-up end, clip time - t
		Placement standPlace;
		bool reanchored = false;
		bool recovered = false;
		double recoveryFor = 0.0;
	};
	void updateReaction(double t, const Target &inputWorld);
	void startClip(int clip, double t, double atTime);
	std::vector<Point2> playerSupport(const model::Pose &inputPose) const;
	bool playerSupportsXcom(const model::Pose &inputPose) const;
	// The XcoM is out of the support polygon and the impact put it there
	// (see lostMargin).
	bool balanceLost() const;
	void reanchor(const Target &captureInput, bool releaseFeet = true);
	bool updateWalk(const Target &capture, Target *walkTarget);
	Target placeInput(const Target &capture) const;
	void lockFeet(const Posture &target, const Posture &before);

	model::Skeleton skel_;
	const MotionLibrary &lib_;
	ControllerOptions opt_;
	double dt_;
	double leg_;
	double ankleHeight_;
	BalanceTracker balance_;
	Vec3 impactShift_{0.0}; // XcoM shift of the impacts of this type (a) reaction
	AvatarStatus status_;
	Reaction r_;
	double anchorYaw_ = 0.0;
	Vec3 anchorOffset_{0.0};
	std::array<Vec3, 3> prevInputEnd_{}; // lhand, rhand, head (world)
	bool havePrevInput_ = false;
	double inputSpeedSum_ = 0.0;
	std::array<bool, 2> locked_{false, false};
	std::array<Vec3, 2> lockAt_{};
	std::array<Quat, 2> lockRot_{};
	Target lastCapture_;
	std::array<Vec3, 2> prevTargetAnkle_{};
	std::array<double, 2> footFloor_{};
	bool haveTargetAnkle_ = false;
	walk::WalkDetector detector_;
	Vec3 walkRoot_{0.0};
	double walkHeading_ = 0.0;
	Posture prevWalkTarget_;
	bool havePrevWalk_ = false;
	Vec3 avatarRef_{0.0}, inputRef_{0.0};
	double avatarRefHeading_ = 0.0, inputRefHeading_ = 0.0;
	std::vector<Point2> inputRefSupport_;
	BalanceState impactBalance_; // the balance state just before the impact
};

} // namespace doppel::control
