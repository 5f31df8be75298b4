// fake/routine_performer.hpp - a scripted stranger doing the booth
// calibration routine of solve/calibration_routine.hpp on any body: stand
// still; nod and turn the head; bend the trunk forward and to each side and
// twist it; straight-arm circles growing from small to big; each leg's
// straight swings forward, back and out (standing on the other leg); one
// slow squat. The performer rests, standing relaxed, between steps.
//
// Per seed (uniform): each step's duration is its nominal duration times
// 0.8 - 1.4 (speed), its range of motion 0.7 - 1.15 of the nominal ranges
// (head: nod 25 deg, turn 55 deg; trunk: bend 40 deg, side 20 deg, twist
// 30 deg; arms: circles from 15 to 70 deg out of the horizontal; legs: 35
// deg forward, 20 deg back, 30 deg out; squat: hips down 38 % of the leg),
// the pause after it 0.3 - 1.2 s, the arm circles' period 1.0 - 1.4 s.
// Variants (RoutineVariant) are what real strangers do: the quick start
// (step 1 only), a step skipped, a step done partially (only its first
// movement, for half its time, at 60 % of the range), bent elbows in the
// arm circles (30 - 50 deg) and bent knees in the leg swings (20 - 40 deg).
//
// Arms and legs are placed by the solver's two-bone IK, so bones keep the
// body's lengths; standing feet stay planted. Deterministic for a body,
// variant and seed.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "model/human_model.hpp"
#include "solve/calibration_routine.hpp"

namespace doppel::fake {

enum class StepHow { Full, Partial, Skipped };

struct RoutineVariant {
	bool quick = false; // step 1 (stand) only
	std::array<StepHow, solve::kRoutineStepCount> how{};
	bool bentArms = false;  // elbows bent in the arm circles
	bool bentKnees = false; // knees bent in the leg swings
};

// "full", "quick", or a comma-separated list of skip=STEP, partial=STEP,
// bent-arms, bent-knees (STEP: a calibration_routine.hpp machine name:
// stand, head, trunk, arms, left-leg, right-leg, squat). Throws
// std::invalid_argument "--routine-variant: ..." naming the bad item.
RoutineVariant parseRoutineVariant(const std::string &text);
std::string routineVariantName(const RoutineVariant &v);
// A stranger's routine, drawn from @seed: each of steps 2-7 skipped with
// probability 0.1 and otherwise done partially with probability 0.15; bent
// elbows in the circles and bent knees in the swings each with probability
// 0.3 (the "stranger" variant of doppel-fake and doppel-eval-calibration).
RoutineVariant strangerVariant(uint64_t seed);

struct PerformedStep {
	solve::RoutineStep step;
	double start = 0.0, end = 0.0; // seconds
	bool partial = false;
	double rangeScale = 1.0;       // of the nominal range of motion
};

class RoutinePerformer {
public:
	RoutinePerformer(const model::Skeleton &body, const RoutineVariant &variant, uint64_t seed);

	const model::Skeleton &skeleton() const { return body_; }
	// Length of the routine, the final rest included.
	double duration() const { return duration_; }
	const std::vector<PerformedStep> &steps() const { return steps_; }
	model::Posture posture(double t) const;

private:
	model::Skeleton body_;
	RoutineVariant variant_;
	std::vector<PerformedStep> steps_;
	double duration_ = 0.0;
	double circlePeriod_ = 1.2;
	double elbowBend_ = 0.0, kneeBend_ = 0.0; // radians, bent variants
	double swayPhase_ = 0.0;
	double legLength_ = 0.0, armLength_ = 0.0, ankleHeight_ = 0.0, standY_ = 0.0;
};

} // namespace doppel::fake
