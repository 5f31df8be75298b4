// walk/walk_detector.hpp - walking-in-place gesture detection (Oshita 2006,
// section 6.2) on the solved player's motion, with the missed-step
// tolerance the paper lacks (section 7).
//
// Input: one solved pose per frame (segment world transforms, the pose
// solver's SolveResult::pose) at a steady rate (tested at 60 - 240 Hz), in
// time order,
// optionally with the solver's per-segment confidence. The detector
// differentiates the pelvis, ankle (foot segment origin) and wrist (hand
// segment origin) positions itself and expresses the velocities in the
// player's heading frame (the smoothed pelvis yaw), so "forward" is where
// the player faces.
//
// Fuzzy memberships (eq. 7). The printed formula, (v - a) / d inside the
// band, is negative below the mean and peaks at the band's edge, so it is
// not a membership. We use the triangular membership the paper's Fig. 11
// draws, 1 - |v - a| / d inside |v - a| < d and 0 outside. A condition that
// the paper words as "a large value" (a foot rising, a hand swinging
// forward) is one-sided: at or beyond the mean it scores 1 (Membership::
// oneSided), so a faster gesture is never less of a gesture.
//
// States (Fig. 9): right leg up -> right leg down -> left leg up -> left
// leg down -> right leg up ... The full-body score of an "up" state (eq. 8)
// is min(foot rising, pelvis horizontally still, opposite hand forward,
// same-side hand backward), to which we add the other foot still and on
// its floor, the lifted foot not travelling and the pelvis still over a
// longer span (the last steps of stepping around the area otherwise pass
// for a start); the lower-body score of any state (eq. 9) is
// min(this foot's vertical membership, the other foot still, pelvis still).
// A walk starts when a full-body "up" score stays above startThreshold for
// startHoldSeconds. While walking, the state moves on when the lower-body
// score of the next state exceeds stepThreshold, at least minStateSeconds
// after the current state began (the wait around the velocity zero
// crossings, where every membership drops).
//
// Beyond the paper: a missed state does not stop the walk. The state may
// skip one (move on by two states when the later one scores above
// skipThreshold: a "down" or an "up" went unrecognised), after
// resyncPeriods of a step with nothing recognised either foot's "up" takes
// the walk up again (a step too small to see), and the walk ends only when
//  - both feet have been still (speed below stillSpeed) for longer than
//    the pauses between this player's steps (with a margin, bounded), or
//  - no state has been recognised for missedStepPeriods of the current
//    step period while the feet still move (a hesitant or noisy step),
// and frames whose foot or pelvis confidence is below minConfidence (a
// marker dropout the solver is bridging) count for neither: the walk coasts
// at its last cadence through them, for at most maxMissedSeconds.
//
// Outputs: cadence (steps per second) from the state transitions of the
// last two strides (up to up, down to down); speed from the cadence
// (speedForCadence, matched to the walking motion's strides), negative for
// the walking-backwards gesture (see DetectorOptions::backwardFootSpeed);
// turn rate from the pelvis yaw relative to the screen direction (+Z),
// with a dead zone; the generic time (0..1 over one stride, 0 = right foot
// strike) from the state and the time spent in it, never running
// backwards.
//
// Pure: no files, clocks or globals; identical input gives identical output.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::walk {

using model::Vec3;

// The walking states, named for the log contract (issue 11 item 7).
enum class WalkState : int { kNone = 0, kRightLegUp, kRightLegDown, kLeftLegUp, kLeftLegDown };

// "none", "right_leg_up", "right_leg_down", "left_leg_up", "left_leg_down".
std::string_view walkStateName(WalkState state);
// Inverse of walkStateName(); nullopt for any other string.
std::optional<WalkState> walkStateFromName(std::string_view name);
// The state that follows @state in the cycle (kNone -> kNone).
WalkState nextWalkState(WalkState state);
// Generic time (0..1) at which @state begins: left_leg_up 0 (the right foot
// has just landed), left_leg_down 0.25, right_leg_up 0.5, right_leg_down
// 0.75. kNone gives 0.
double stateGenericTime(WalkState state);

// Triangular fuzzy membership with mean a and dispersion d (> 0):
// 1 - |v - a| / d for |v - a| < d, else 0. oneSided > 0: values above a
// score 1; oneSided < 0: values below a score 1.
struct Membership {
	double mean = 0.0;
	double spread = 1.0;
	int oneSided = 0;
	double operator()(double v) const;
};

struct DetectorOptions {
	// Memberships, velocities in m/s in the player's heading frame.
	Membership footRising{0.30, 0.30, +1};   // vertical velocity of the lifted foot
	Membership footFalling{-0.25, 0.25, -1}; // vertical velocity of the lowering foot
	Membership footStill{0.0, 0.30, 0};      // vertical velocity of the standing foot
	Membership pelvisStill{0.0, 0.40, 0};    // horizontal speed of the pelvis (over pelvisSpan)
	Membership handForward{0.15, 0.15, +1};  // forward velocity of the forward-swinging hand
	Membership handBackward{-0.15, 0.15, -1};
	// Start only (beyond eq. 8, so that the last steps of stepping around
	// the area, a squat or a sway do not start a walk): the pelvis'
	// horizontal speed over startPelvisSpan, the standing foot's height
	// above its floor (footDown), the lifted foot's forward velocity
	// (footInPlace: travelling forwards is stepping, not walking in place).
	Membership startPelvisStill{0.0, 0.25, 0};
	double startPelvisSpan = 0.60;
	Membership footDown{0.0, 0.06, 0};
	Membership footInPlace{0.0, 1.0, -1}; // forward velocity: backwards is allowed
	double floorLeak = 0.02;       // m/s: how fast a foot's floor estimate rises
	double startThreshold = 0.5;   // full-body score that starts a walk
	double startHoldSeconds = 0.05; // ... held this long
	double stepThreshold = 0.4;    // lower-body score that moves the state on
	double stepHoldSeconds = 0.03; // ... held this long (noise spikes are shorter)
	double skipThreshold = 0.65;   // score that moves it on by two states (one was missed)
	double minStateSeconds = 0.08; // wait after a transition before the next
	// Stop rules (see the file comment).
	double stillSpeed = 0.10;      // m/s, both feet's speed below this = still
	// ... for stillGain x the longest recent pause between this player's
	// steps + stillMargin, within [stillSeconds, maxStillSeconds]. The
	// pause estimate starts at initialPause and follows the pauses seen
	// (a maximum that decays by 30 % a step).
	double stillGain = 1.3;
	double stillMargin = 0.12;
	double stillSeconds = 0.25;
	double maxStillSeconds = 0.40;
	double initialPause = 0.30;
	double resyncPeriods = 0.8;    // step periods unseen after which either foot's "up" is taken
	double missedStepPeriods = 3.0; // step periods without a recognised state
	double maxMissedSeconds = 2.5;  // ... but never longer than this
	double minConfidence = 0.5;     // solver confidence below which a foot, the pelvis or a hand is not seen
	// Velocity estimate: the newest position minus the one this span
	// before, over the time between them, then a first-order low-pass with
	// this time constant.
	double velocitySpan = 0.08;
	double velocityTau = 0.04;
	// The pelvis' horizontal speed is its travel over this span: the
	// sideways shift over the standing foot of every step averages out,
	// stepping around the area does not.
	double pelvisSpan = 0.30;
	// Cadence and speed.
	double initialCadence = 1.5;   // steps/s assumed until two steps are seen
	double minCadence = 0.6, maxCadence = 4.0;
	double speedRate = 2.0;        // m/s^2, how fast the reported speed follows
	// Speed (m/s) at a step rate (steps/s), linear between rows, clamped
	// at the ends. The default is WalkMotion::speedForCadence() of the
	// shipped examples for a 1.70 m avatar (rounded; capped at the fastest
	// run's 4 m/s): at that speed the avatar's feet cover the ground the
	// blended stride does at the player's step rate. Build it from the
	// WalkMotion in use to keep them matched.
	std::vector<std::array<double, 2>> speedForCadence{
		{0.8, 0.67}, {1.0, 0.83}, {1.5, 1.25}, {2.0, 1.83}, {2.5, 2.95}, {2.8, 4.0}};
	// Walking backwards (beyond the paper, which names it as hard): walking
	// in place kicking the heels back. When the lifted foot's mean forward
	// velocity over each of the last two "up" states is below
	// -backwardFootSpeed the walk goes backwards (speed negative, scaled by
	// backwardSpeedScale); above -forwardFootSpeed, forwards again.
	double backwardFootSpeed = 0.12;
	double forwardFootSpeed = 0.05;
	double backwardSpeedScale = 0.6;
	// Turn: the pelvis yaw (low-passed with yawTau) relative to +Z; beyond
	// the dead zone, turn rate = turnGain * (|yaw| - deadZone), at most
	// maxTurnRate. Positive = to the player's left (counter-clockwise seen
	// from above, about +Y).
	double yawTau = 0.25;
	double turnDeadZone = 0.10;  // rad
	double turnGain = 1.5;       // (rad/s) / rad
	double maxTurnRate = 1.2;    // rad/s
};

// The memberships and scores of one frame (for logs and tuning).
struct WalkScores {
	// Full-body (eq. 8) score of right_leg_up and left_leg_up.
	double fullRightUp = 0.0, fullLeftUp = 0.0;
	// Lower-body (eq. 9) score of each state, indexed by WalkState (0 unused).
	std::array<double, 5> lower{};
	// The velocities they were computed from (m/s, heading frame): pelvis
	// horizontal speed, vertical velocity of each ankle and forward
	// velocity of each wrist (index 0 left, 1 right).
	double pelvisSpeed = 0.0;
	std::array<double, 2> footVy{}, handVz{};
	// How walking-like the arms are: the hand memberships of the current
	// phase's swing (0..1), for the upper-body weight of section 6.3.
	double armSwing = 0.0;
};

struct WalkStatus {
	WalkState state = WalkState::kNone;
	bool walking = false;
	bool started = false;   // this update started a walk
	bool stopped = false;   // this update ended one
	bool coasting = false;  // walking on without recognising a state (missed step, dropout)
	double speed = 0.0;     // m/s along the avatar's heading (negative: backwards)
	bool backward = false;  // the gesture asks for walking backwards
	double turn = 0.0;      // rad/s, + = left
	double cadence = 0.0;   // steps per second (one step = one foot's lift and landing)
	double genericTime = 0.0; // 0..1 over one stride, 0 = right foot strike
	double pelvisYaw = 0.0; // rad, low-passed, relative to +Z
	WalkScores scores;
};

class WalkDetector {
public:
	explicit WalkDetector(DetectorOptions options = {});

	// One frame of the solved player at time @t (seconds, increasing).
	// @confidence: the solver's per-segment confidence (nullptr = all 1).
	// A step back in time or a gap over 0.25 s resets the velocity
	// estimate (and ends a walk after the gap only if the stop rules say
	// so on the frames that follow).
	WalkStatus update(double t, const model::Pose &pose,
			  const std::array<double, model::kSegmentCount> *confidence = nullptr);
	const WalkStatus &status() const { return status_; }
	// Number of walks started since construction or reset().
	int64_t starts() const { return starts_; }
	void reset();
	const DetectorOptions &options() const { return options_; }

	// Speed for a cadence from options().speedForCadence.
	double speedFor(double cadence) const;

private:
	struct Sample {
		double t = 0.0;
		std::array<Vec3, 5> p{}; // pelvis, lfoot, rfoot, lhand, rhand (world)
	};
	void estimateVelocities(double t, const model::Pose &pose);
	WalkScores score() const;
	void enterState(double t, WalkState s);

	DetectorOptions options_;
	WalkStatus status_;
	int64_t starts_ = 0;
	std::vector<Sample> history_;        // recent positions, oldest first
	std::array<Vec3, 5> velocity_{};     // heading frame, low-passed
	double pelvisSpeed_ = 0.0;           // horizontal, over pelvisSpan
	double startPelvisSpeed_ = 0.0;      // horizontal, over startPelvisSpan
	std::array<double, 2> floor_{}, footHeight_{}; // per foot, m
	bool haveFloor_ = false;
	bool haveVelocity_ = false;
	double lastT_ = 0.0;
	bool haveLast_ = false;
	double yaw_ = 0.0;
	bool haveYaw_ = false;
	double startHeld_ = 0.0;             // seconds a full-body score has been high
	double stepHeld_ = 0.0;              // seconds the next state's score has been high
	WalkState stepCandidate_ = WalkState::kNone;
	WalkState startCandidate_ = WalkState::kNone;
	double stateSince_ = 0.0;            // when the current state began
	double unseenTime_ = 0.0;            // seen time since the last recognised state
	double stillTime_ = 0.0;             // both feet still, seconds
	double blindTime_ = 0.0;             // feet unseen, seconds
	double pauseEstimate_ = 0.0;         // the player's still pause between steps, s
	double lastStillRun_ = 0.0;          // length of the last still run since a transition
	struct Transition {
		double t;
		int quarter; // cumulative quarter strides since the walk began
	};
	std::vector<Transition> transitions_; // the last two strides' transitions
	int quarter_ = 0;
	double cadence_ = 0.0;
	// Lifted foot's forward velocity summed over the current "up" state,
	// and the means of the last two.
	double upForwardSum_ = 0.0;
	int upForwardCount_ = 0;
	std::array<double, 2> upForward_{};
	int upStates_ = 0;
};

} // namespace doppel::walk
