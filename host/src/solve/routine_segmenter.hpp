// solve/routine_segmenter.hpp - which steps of the booth calibration routine
// (calibration_routine.hpp) a take shows, found from the motion itself, never
// from a timer: each frame is labelled with the step its motion fits (or
// none), so a step done slowly, partly, out of order or not at all is seen
// for what it is. Pure.
//
// Per frame, from the cluster poses and the four single markers:
//  - squat:  both feet flat, the pelvis at least squatDrop below its standing
//            height;
//  - legs:   one foot at least footUp above its flat height or moving at
//            swingSpeed, the other flat and still;
//  - arms:   both feet flat, a hand at least armLift from where it hangs
//            relaxed (relative to the chest cluster, world axes: a bent trunk
//            carries the shoulders and hands together); when never still, at
//            least armReach from the chest cluster and no lower than
//            armBelowChest under it;
//  - trunk:  feet flat, the chest turned at least turnDegrees from its rest
//            orientation in the pelvis frame, or turning at turnSpeed;
//  - head:   feet flat, the trunk at rest, the head turned or turning the
//            same way in the chest frame;
//  - stand:  feet flat, trunk and head at rest, every point slower than
//            stillSpeed;
// checked in that order, and only while upright (the chest cluster within
// 45 deg of straight above the pelvis cluster, 60 for the trunk's bends:
// lying or crawling is never a step), then each frame takes the label most frames
// within smoothWindow have (marker noise makes single frames flicker
// between standing and a slow turn). Rest orientations and the standing pelvis height are
// taken from the still frames (all frames when none are still).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "solve/calibration_routine.hpp"
#include "solve/score.hpp"

namespace doppel::solve {

// One frame as the calibration sees it: the raw cluster frames (the
// markers' centroid and the cluster axes, not the segment origins, which
// depend on the placement being measured) and the single markers.
struct CalibrationFrame {
	double t = 0.0;
	enum { kPelvisCluster, kChestCluster, kHeadCluster };
	std::array<bool, 3> hasCluster{false, false, false};
	std::array<RigidPose, 3> cluster{};
	enum { kLHandMarker, kRHandMarker, kLFootMarker, kRFootMarker };
	std::array<bool, 4> hasMarker{false, false, false, false};
	std::array<model::Vec3, 4> marker{};
};

struct RoutineOptions {
	double stillSpeed = 0.08;    // m/s
	double footUp = 0.06;        // m above the flat height
	double swingSpeed = 0.3;     // m/s: a swinging foot
	double footFlat = 0.03;      // m: within this of the flat height = flat
	double squatDrop = 0.12;     // m
	double armLift = 0.2;        // m from the relaxed hand's place
	double armReach = 0.45;      // m from the chest cluster origin (never still)
	double armBelowChest = 0.35; // m (never still)
	double turnDegrees = 8.0;
	double turnSpeed = 30.0;     // deg/s
	double restDegrees = 6.0;    // trunk "at rest" for the head step
	double speedWindow = 0.1;    // s either side for the speeds
	double smoothWindow = 0.15;  // s either side: each label the majority's
};

struct StepSeen {
	RoutineStep step = RoutineStep::StandStill;
	int frames = 0;
	double seconds = 0.0;  // frames times the median frame step
	double first = 0.0, last = 0.0; // times of the first and last labelled frame
	// How much of the step's motion was shown: stand: seconds still; head,
	// trunk: the largest turn from rest (degrees); arms: the hands' largest
	// elevation range (degrees, either side); legs: the foot's largest swing
	// from its flat place (degrees about the hip, approximate); squat: the
	// pelvis drop (m).
	double range = 0.0;
};

struct RoutineDetection {
	std::vector<int> label; // per frame: static_cast<int>(RoutineStep) or -1
	std::array<StepSeen, kRoutineStepCount> steps{};
	double standingPelvisHeight = 0.0; // m, pelvis cluster origin
	std::array<double, 2> footFlatHeight{0.0, 0.0}; // m, foot markers
	// Frames of a step (indices into the frames given).
	std::vector<int> framesOf(RoutineStep s) const;
};

RoutineDetection detectRoutine(const std::vector<CalibrationFrame> &frames, const RoutineOptions &options = {});

} // namespace doppel::solve
