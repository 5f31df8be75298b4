// fake/takes.hpp - performances for the walking tests and host-only runs:
// a timeline of activities (idle, walking in place, sway, punches, squats,
// stepping around the area) performed by a body whose size, proportions
// and style are drawn from a seed.
//
// Walking in place. Cadence counts steps per second (one foot's lift and
// landing; two steps make a stride), as ScriptOptions::cadence counts steps
// per minute. Each step lasts 1 / cadence, jittered per step; the stepping
// foot lifts for `duty` of the step (a raised-sine height profile, the
// knee carried a little forward) and lands, the other foot stands. The
// hands swing fore and aft in opposition to the legs (the left hand goes
// forward while the right leg rises), with the take's amplitude and a phase
// lag; the pelvis bobs and shifts over the standing foot. The gesture
// starts when the first foot leaves the floor and ends when the last one
// lands: Take::walks() gives those times.
//
// The other activities are the ScriptedPerformer scripts of the same body,
// played at a rate drawn per segment, facing where the previous walk left
// the performer facing; stepping around the area lasts whole laps so the
// performer ends where they began. Consecutive segments are
// cross-faded over blendSeconds.
//
// Deterministic: the same segments, style and seed give the same motion.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fake/scripted_performer.hpp"
#include "model/human_model.hpp"

namespace doppel::fake {

enum class Activity { kIdle, kWalkInPlace, kSway, kPunches, kSquat, kStepAround };

// How one performer moves: drawn per take from a seed (drawStyle).
struct Style {
	model::Proportions body{};
	double lift = 0.12;          // m, foot lift when walking in place
	double duty = 0.75;          // fraction of a step the stepping foot is up
	double kneeForward = 0.03;   // m, forward travel of the lifted foot at its top
	double heelBack = 0.18;      // m, backward travel of a heel kick (walking backwards)
	double armSwing = 0.10;      // m, fore-aft amplitude of each hand
	double armLag = 0.05;        // strides, hand swing behind the legs
	double cadenceJitter = 0.04; // relative standard deviation of each step's duration
	double bob = 0.01;           // m, pelvis vertical bob per step
	double shift = 0.015;        // m, pelvis shift over the standing foot
	bool rightFirst = true;      // first stepping foot
	double noiseMm = 1.0;        // marker noise the take is recorded with (MarkerSynth)
};

// A style drawn from @seed: stature 1.4 - 2.0 m, arm, leg, torso and width
// scales 0.92 - 1.08, lift 7 - 16 cm (x stature / 1.7),
// duty 0.70 - 0.90 (the pause between steps is at most 0.3 s at 1 step/s),
// knee travel 0 - 6 cm, heel kick 12 - 25 cm, arm swing 5 - 15 cm, arm lag -0.05 - 0.15 strides,
// cadence jitter 2 - 6 %, bob 0.5 - 2 cm, either foot first, noise 0.5 - 3 mm.
Style drawStyle(uint64_t seed);

struct Segment {
	Activity activity = Activity::kIdle;
	double seconds = 1.0;
	double cadence = 1.5;   // steps per second (walking in place)
	double yaw = 0.0;       // rad, pelvis yaw reached during the segment (+ = left)
	double yawAt = 0.0;     // s into the segment when the turn to yaw starts (0.6 s long)
	double rate = 1.0;      // other activities: script seconds per second
	double areaRadius = 0.8; // stepping around: radius of the circle, m
	double backwardAt = -1.0; // walking: steps from this many s in kick the heels back
	int hesitantStep = -1;  // walking: this step (0-based) is hesitant:
	double hesitantLift = 0.25;   // ... lifts this fraction of the height
	double hesitantStretch = 1.3; // ... and lasts this much longer
};

class Take {
public:
	// @seed drives the per-step jitter and the other activities' rates.
	Take(std::vector<Segment> segments, Style style, uint64_t seed);

	const model::Skeleton &skeleton() const { return performer_.skeleton(); }
	const Style &style() const { return style_; }
	double duration() const { return duration_; }
	model::Posture posture(double t) const;

	// Walking-in-place gestures: first lift-off to last landing, seconds.
	struct Gesture {
		double start = 0.0, end = 0.0;
		double cadence = 0.0; // steps per second asked for
	};
	const std::vector<Gesture> &walks() const { return walks_; }
	// Total marker dropouts the take asks for ([begin, end) seconds, for
	// SynthOptions::blackouts).
	const std::vector<std::array<double, 2>> &blackouts() const { return blackouts_; }
	void setBlackouts(std::vector<std::array<double, 2>> b) { blackouts_ = std::move(b); }

	static constexpr double blendSeconds = 0.8;

private:
	struct Step {
		double start, length, lift; // s, s, m
		int foot;                   // 0 left, 1 right
		bool back;                  // a heel kick (the gesture for walking backwards)
	};
	struct Placed {
		Segment segment;
		double begin = 0.0;
		double startYaw = 0.0;      // pelvis yaw at the segment start
		std::vector<Step> steps;    // walking
	};
	model::Posture segmentPosture(const Placed &p, double t) const;

	Style style_;
	std::vector<Placed> placed_;
	std::vector<Gesture> walks_;
	std::vector<std::array<double, 2>> blackouts_;
	double duration_ = 0.0;
	ScriptedPerformer performer_;            // the body (skeleton)
	std::vector<ScriptedPerformer> scripts_; // per segment, its script and options
	double legLength_ = 0.0, armLength_ = 0.0, standY_ = 0.0;
};

// Named takes for doppel-fake and the host's fake: inputs, with the seed
// drawing the style:
//   walk-1hz, walk-1.5hz, walk-2hz, walk-3hz: 3 s idle, 6 s walking in place
//     at that cadence, 3 s idle;
//   walk-turn: 3 s idle, 9 s walking in place at 1.5 Hz turning the pelvis
//     30 degrees left 3 s in, 3 s idle;
//   walk-hesitant: as walk-1.5hz with the fifth step hesitant;
//   walk-backward: 3 s idle, 10 s walking in place at 1.5 Hz, kicking the
//     heels back (the gesture for walking backwards) from 4 s in, 3 s idle;
//   walk-dropout: as walk-1.5hz with a 150 ms total marker dropout 2 - 3.5 s
//     into the walk (drawn from the seed; Take::blackouts());
//   mixed: 3 s idle, then 60 s of idle, punches, sway, squats and stepping
//     around in an order drawn from the seed (no walking gesture).
// nullopt for an unknown name.
std::optional<Take> namedTake(const std::string &name, uint64_t seed);
std::vector<std::string> takeNames();

// A non-walking performance of about @seconds: segments of 6 - 15 s of
// idle, punches, sway and squats, and single laps of stepping around, in an
// order drawn from @seed, after 3 s of idle.
std::vector<Segment> mixedSegments(double seconds, uint64_t seed);

} // namespace doppel::fake
