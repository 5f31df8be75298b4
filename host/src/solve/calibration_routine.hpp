// solve/calibration_routine.hpp - the booth's performer calibration routine:
// the contract between the HUD prompts, doppel-fake's routine performer and
// the solver's calibration (issue 12).
//
// About 20 s, in this order. The solver detects each step from the motion
// itself, never from a timer, so the durations are what the HUD and the fake
// performer aim at, not windows the solver cuts. A slow, partial or skipped
// step is calibrated from what was shown; the quick start is step 1 alone.
#pragma once

#include <array>
#include <string_view>

namespace doppel::solve {

enum class RoutineStep {
	StandStill, // arms relaxed at the sides: stature, feet, the clusters at rest
	Head,       // nod and turn: the neck (head <-> chest centre of rotation)
	Trunk,      // bend forward and sideways, twist: the lumbar pivot (chest <-> pelvis)
	Arms,       // straight-arm circles of changing size: the shoulder centres
	LeftLeg,    // straight-leg swings forward, back and out: the left hip centre
	RightLeg,   // the same, right
	Squat,      // one slow squat: the knees, the leg lengths
};

constexpr int kRoutineStepCount = 7;

struct RoutineStepInfo {
	RoutineStep step;
	std::string_view name;     // machine name (reports, doppel-fake options)
	std::string_view prompt;   // what the HUD says
	double nominalSeconds;     // what the player is asked to take
};

constexpr std::array<RoutineStepInfo, kRoutineStepCount> kRoutine{{
	{RoutineStep::StandStill, "stand", "Stand still, arms relaxed", 2.0},
	{RoutineStep::Head, "head", "Nod your head, then turn it left and right", 3.0},
	{RoutineStep::Trunk, "trunk", "Bend forward, bend to each side, twist", 3.0},
	{RoutineStep::Arms, "arms", "Straight arms: draw circles, small to big", 4.0},
	{RoutineStep::LeftLeg, "left-leg", "Left leg straight: swing it forward, back and out", 3.0},
	{RoutineStep::RightLeg, "right-leg", "Right leg straight: swing it forward, back and out", 3.0},
	{RoutineStep::Squat, "squat", "One slow squat", 2.0},
}};

constexpr const RoutineStepInfo &routineStep(RoutineStep s) { return kRoutine[static_cast<int>(s)]; }

} // namespace doppel::solve
