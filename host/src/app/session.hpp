// app/session.hpp - doppel-host's pure core: marker frames in, avatar states,
// render frames and log lines out. No threads, sockets, files or clocks:
// the app feeds it frames (from the receiver, a file or a fake performer)
// and tells it how far to step; the same frames, hits, actions and library
// give the same states, log and pictures.
//
// Data flow per marker frame (pushFrame):
//   calibrating: buffered until a frame lies more than calibrationSeconds
//   after the first (solve::SequenceOptions, the quick start "stand still,
//   arms relaxed"); then solve::calibratePerformer on the window and every
//   buffered frame is solved; afterwards each frame is solved on arrival
//   (solve::PoseSolver). Valid solves wait in order for the controller.
// Per controller step (step(), fixed dt = 1 / controller rate):
//   scripted hits due, key hits and the opponent's last hit are applied;
//   the solved frames up to the step's time go into the InputBuffer; the
//   AvatarController steps on its sample; the opponent steps against the
//   new avatar pose. The controller starts at the first valid solve, with
//   the opponent opponentDistance in front of it.
// This matches what doppel-solve and the headless doppel-host did in batch
// (solve::solveSequence, then the controller), so logs stay the same.
#pragma once

#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/keys.hpp"
#include "control/coordinator.hpp"
#include "control/input_buffer.hpp"
#include "control/opponent.hpp"
#include "render/frame.hpp"
#include "solve/marker_set.hpp"
#include "solve/pose_solver.hpp"
#include "solve/sequence.hpp"

namespace doppel::app {

struct SessionConfig {
	solve::SequenceOptions sequence{};      // calibration window, prior, solver
	control::ControllerOptions controller{}; // rate, gains, ...
	control::OpponentOptions opponent{};    // seed etc.; start is set at the controller's start
	double opponentDistance = 2.5;          // m in front (+Z) of the first solved pelvis
	double opponentSide = 0.0;              // m to the avatar's right (-X) of that
	double testHitImpulse = 45.0;           // N s, Action::kTestHit
	double bigHitImpulse = 110.0;           // N s, Action::kBigHit
	double shove = 0.3;                     // m per opponent shove
	// Scripted hit times count from the first input frame (a live stream's
	// clock is the box's) instead of being times of the input's clock.
	bool hitsFromFirstFrame = false;
};

// What the session plays besides the input. The session owns it.
struct SessionLibrary {
	control::MotionLibrary motions;                    // reactions, stand-up
	std::unique_ptr<control::MotionClip> opponentClip; // null: no opponent
	std::unique_ptr<walk::WalkMotion> opponentWalk;    // may be null
	// The walking motion for the calibrated avatar body; null: no walking.
	std::function<std::unique_ptr<walk::WalkMotion>(const model::Skeleton &)> walkFor;
};

// Something a viewer or the demo's summary wants to know about, at
// controller (stream) time t.
struct SessionEvent {
	double t = 0.0;
	std::string kind;   // "calibrated", "hit", "walk", "walk-stop", "reaction", "clip", "stand-up", "recovered"
	std::string detail; // e.g. "type c", "chest 110 N s (opponent)"
};

class HostSession {
public:
	// @hits: scripted hits in time order (control::loadHits).
	HostSession(solve::MarkerSet set, SessionConfig config, SessionLibrary library,
		    std::vector<control::Impact> hits = {});
	~HostSession();
	HostSession(const HostSession &) = delete;
	HostSession &operator=(const HostSession &) = delete;

	// One marker frame; frames come in time order (an older or equal time
	// is ignored and counted). Throws std::invalid_argument when the
	// calibration window cannot calibrate the performer.
	void pushFrame(const solve::MarkerFrame &frame);
	// The input has ended: a stream shorter than the calibration window is
	// calibrated on what came. Throws as pushFrame.
	void finishInput();

	bool calibrated() const { return solver_ != nullptr; }
	// The controller runs (calibrated and the pelvis seen once).
	bool started() const { return avatar_ != nullptr; }
	bool haveInput() const { return haveFirst_; }
	double firstInputTime() const { return firstT_; }
	double lastInputTime() const { return lastT_; }
	// Calibration window filled so far, 0 .. 1.
	double calibrationProgress() const;
	const solve::CalibrationReport &calibrationReport() const { return report_; }
	uint64_t framesIn() const { return framesIn_; }
	uint64_t framesOutOfOrder() const { return outOfOrder_; }
	// Time of the newest valid solve waiting or fed (-inf when none).
	double lastSolvedTime() const { return lastSolved_; }

	// The controller (requires started()).
	double time() const;
	double nextTime() const;
	double dt() const;
	const control::AvatarStatus &status() const;
	// One controller step at nextTime().
	const control::AvatarStatus &step();
	// Steps while nextTime() <= until; @after runs after each. Returns the
	// number of steps (0 before started()).
	int advance(double until, const std::function<void()> &after = {});
	// The evaluation log line of the last step.
	std::string logLine() const;

	// Keyboard actions that change the session (hits, reset, the
	// opponent); view actions are ignored here. Takes effect at the next
	// step.
	void apply(Action a);
	bool opponentPaused() const { return opponentPaused_; }
	// Where the opponent stands relative to where its own motion puts it
	// (the sum of the shoves).
	model::Vec3 opponentShove() const { return shove_; }

	// The picture's content (no camera, default view toggles): the avatar,
	// the opponent, markers, overlays and the HUD values the session knows
	// (calibration prompt, walking, reaction, weights, box status when set).
	render::Frame frame() const;
	void setBoxStatus(std::optional<render::BoxStatus> box) { box_ = std::move(box); }
	// HUD notes added to every frame (key help, messages).
	void setNotes(std::vector<std::string> notes) { notes_ = std::move(notes); }

	const std::vector<SessionEvent> &events() const { return events_; }
	int impactsApplied() const { return applied_; }
	const model::Skeleton &avatarSkeleton() const;
	const control::MotionLibrary &library() const { return lib_.motions; }
	bool hasOpponent() const { return opponent_ != nullptr; }
	// The opponent's pose in the world (requires hasOpponent()).
	model::Pose opponentPose() const;

private:
	struct Solved {
		double t;
		model::Posture posture;
		std::array<double, model::kSegmentCount> confidence;
	};
	void calibrate();
	void solveOne(const solve::MarkerFrame &f);
	void start();
	void makeOpponent();
	void feed(double until);
	void noteMarkers(const solve::MarkerFrame &f);
	void event(double t, std::string kind, std::string detail = "");
	void watch(const control::AvatarStatus &before, const control::AvatarStatus &now);
	control::Impact frontHit(double impulse) const;

	solve::MarkerSet set_;
	SessionConfig cfg_;
	SessionLibrary lib_;
	std::vector<control::Impact> hits_;
	size_t nextHit_ = 0;

	std::vector<solve::MarkerFrame> window_;
	bool haveFirst_ = false;
	double firstT_ = 0.0, lastT_ = 0.0;
	uint64_t framesIn_ = 0, outOfOrder_ = 0;
	solve::CalibrationReport report_;
	solve::PerformerModel performer_;
	std::unique_ptr<solve::PoseSolver> solver_;
	std::deque<Solved> pending_;
	double lastSolved_;

	std::unique_ptr<control::AvatarController> avatar_;
	control::InputBuffer buffer_;
	std::optional<std::array<double, model::kSegmentCount>> confidence_;
	control::Target lastTarget_; // capture frame, the last step's input
	std::unique_ptr<control::Opponent> opponent_;
	std::optional<control::Impact> opponentHit_;
	std::vector<control::Impact> keyHits_;
	bool resetPending_ = false;
	bool opponentPaused_ = false;
	bool resumed_ = false; // the opponent's first step after a pause
	model::Vec3 shove_{0.0};
	int applied_ = 0;
	std::optional<control::Impact> lastHit_; // for the contacts overlay
	double lastHitT_ = -1e9;

	std::vector<render::Marker> markers_; // marker-set order, capture frame
	std::optional<render::BoxStatus> box_;
	std::vector<std::string> notes_;
	std::vector<SessionEvent> events_;
};

} // namespace doppel::app
