// fake/scripted_performer.hpp - built-in performers for host-only runs:
// idle, sway, punches, walk (in place, at a cadence), turn (in place),
// squat, step (walking around the capture area), arms (straight-arm circles
// out to the sides: the optional calibration move). Each is a function of time
// that gives a posture of a body with settable height and proportions. Hand
// and foot paths are scripted in space and turned into joint rotations by
// the same two-bone IK the solver uses, so limbs always keep their lengths.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::fake {

enum class Script { kIdle, kSway, kPunches, kWalk, kTurn, kSquat, kStep, kArmCircles };

// "idle", "sway", ... ; nullopt for an unknown name.
std::optional<Script> scriptFromName(const std::string &name);
std::vector<std::string> scriptNames();

struct ScriptOptions {
	model::Proportions body{};
	double cadence = 110.0;      // steps per minute (walk, turn, step)
	double turnRate = 1.0;       // rad/s (turn)
	double areaRadius = 0.8;     // metres (step: circle walked around)
};

// Where a scripted body is: the targets every performer is built from.
// The pelvis sits at root (world) turned by yaw about +Y, rolled by roll,
// shifted sideways by sway (metres along its own x); the trunk leans
// forward by lean and twists by chestYaw (split over abdomen and chest).
// Each ankle (0 left, 1 right) is lifted by lift and moved forward by stride
// from under its hip (the feet do not sway); each wrist is at hand, relative
// to its shoulder in the chest frame. Limbs follow by the solver's two-bone
// IK, so they keep their lengths.
struct BodyTargets {
	model::Vec3 root{0.0};
	double yaw = 0.0, roll = 0.0, lean = 0.0, sway = 0.0, chestYaw = 0.0;
	double lift[2] = {0.0, 0.0}, stride[2] = {0.0, 0.0};
	model::Vec3 hand[2] = {model::Vec3(0.0), model::Vec3(0.0)};
};
model::Posture posePerformer(const model::Skeleton &skeleton, const BodyTargets &targets);

class ScriptedPerformer {
public:
	ScriptedPerformer(Script script, ScriptOptions options);
	const model::Skeleton &skeleton() const { return skeleton_; }
	model::Posture posture(double t) const;

private:
	Script script_;
	ScriptOptions options_;
	model::Skeleton skeleton_;
	double legLength_ = 0.0, armLength_ = 0.0, ankleHeight_ = 0.0;
};

} // namespace doppel::fake
