#include "fake/scripted_performer.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "solve/pose_solver.hpp"
#include "solve/two_bone_ik.hpp"

namespace doppel::fake {

using namespace model;

namespace {

const char *const kNames[] = {"idle", "sway", "punches", "walk", "turn", "squat", "step", "arms"};

double bump(double phase) // 0..1 smooth pulse over one cycle, peak at 0.5
{
	double s = std::sin(M_PI * (phase - std::floor(phase)));
	return s * s;
}

} // namespace

std::optional<Script> scriptFromName(const std::string &name)
{
	for (int i = 0; i < static_cast<int>(std::size(kNames)); ++i)
		if (name == kNames[i])
			return static_cast<Script>(i);
	return std::nullopt;
}

std::vector<std::string> scriptNames() { return {std::begin(kNames), std::end(kNames)}; }

ScriptedPerformer::ScriptedPerformer(Script script, ScriptOptions options)
    : script_(script), options_(options), skeleton_(makeSkeleton(options.body))
{
	legLength_ = glm::length(skeleton_.offset[kLShin]) + glm::length(skeleton_.offset[kLFoot]);
	armLength_ = glm::length(skeleton_.offset[kLForearm]) + glm::length(skeleton_.offset[kLHand]);
	ankleHeight_ = -skeleton_.offset[kLToe].y;
}

Posture ScriptedPerformer::posture(double t) const
{
	const Skeleton &sk = skeleton_;
	const double stepHz = options_.cadence / 120.0; // one cycle = two steps
	double standY = -sk.offset[kLThigh].y + legLength_ * 0.995 + ankleHeight_;
	Vec3 root(0.0, standY, 0.0);
	double yaw = 0.0, roll = 0.0, lean = 0.0;
	// Per side (0 left, 1 right): foot lift, stride along heading, and hand
	// offsets in the chest frame relative to the shoulder.
	double lift[2] = {0, 0}, stride[2] = {0, 0};
	Vec3 hand[2] = {Vec3(0.03, -armLength_ * 0.97, 0.04), Vec3(-0.03, -armLength_ * 0.97, 0.04)};
	double sway = 0.0;
	const double tau = 2.0 * M_PI;
	switch (script_) {
	case Script::kIdle:
		root.y -= 0.004 * (1.0 + std::sin(tau * 0.25 * t));
		lean = 0.02 * std::sin(tau * 0.25 * t);
		break;
	case Script::kSway:
		sway = 0.08 * std::sin(tau * 0.4 * t);
		roll = -0.05 * std::sin(tau * 0.4 * t);
		break;
	case Script::kPunches:
		for (int s = 0; s < 2; ++s) {
			double sign = s == 0 ? 1.0 : -1.0;
			double p = bump(0.8 * t + 0.5 * s) * (std::fmod(0.8 * t + 0.5 * s, 2.0) < 1.0 ? 1.0 : 0.0);
			Vec3 guard(sign * -0.12, -0.12, 0.28);
			Vec3 punch(sign * -0.15, 0.0, armLength_ * 0.95);
			hand[s] = guard + (punch - guard) * p;
		}
		yaw = 0.15 * std::sin(tau * 0.4 * t);
		break;
	case Script::kWalk:
	case Script::kTurn:
		for (int s = 0; s < 2; ++s) {
			double ph = stepHz * t + 0.5 * s;
			lift[s] = (script_ == Script::kWalk ? 0.12 : 0.06) * bump(ph) *
				  (std::fmod(ph, 1.0) < 0.5 ? 1.0 : 0.0);
			double sign = s == 0 ? 1.0 : -1.0;
			hand[s].z += 0.12 * std::sin(tau * (stepHz * t + 0.5 * s)) * -1.0;
			(void)sign;
		}
		if (script_ == Script::kTurn)
			yaw = options_.turnRate * t;
		break;
	case Script::kSquat: {
		double d = 0.5 * (1.0 - std::cos(tau * 0.25 * t));
		root.y -= 0.30 * d * legLength_ / 0.84;
		lean = 0.35 * d;
		for (int s = 0; s < 2; ++s)
			hand[s] = Vec3(s == 0 ? -0.05 : 0.05, -0.05, armLength_ * 0.9 * d + 0.04);
		break;
	}
	case Script::kArmCircles:
		// Straight-arm circles (99.8 % of the reach) around the horizontal
		// sideways direction, one every 1.25 s, growing and shrinking between
		// 20 and 65 degrees out from it every 1.6 s: the straight-arm range of
		// motion the calibration fits the shoulder joint centres to. Circles
		// of one size would not do (a sphere through a circle is not unique),
		// nor small ones (a sphere fit to a cap of half-angle a amplifies
		// noise along its axis by about 1 / (1 - cos a)).
		for (int s = 0; s < 2; ++s) {
			double sign = s == 0 ? 1.0 : -1.0;
			double a = tau * t / 1.25;
			double cone = 0.35 + 0.79 * (0.5 + 0.5 * std::sin(tau * t / 1.6));
			Vec3 u(sign * std::cos(cone), std::sin(cone) * std::sin(a), std::sin(cone) * std::cos(a));
			hand[s] = glm::normalize(u) * (armLength_ * 0.998);
		}
		break;
	case Script::kStep: {
		double speed = 0.3;
		double ang = speed * t / options_.areaRadius;
		root.x = options_.areaRadius * std::cos(ang) - options_.areaRadius;
		root.z = options_.areaRadius * std::sin(ang);
		yaw = ang; // heading along the circle's tangent (+Z at t = 0)
		double strideLen = speed / std::max(0.1, stepHz);
		for (int s = 0; s < 2; ++s) {
			double ph = stepHz * t + 0.5 * s;
			double f = ph - std::floor(ph);
			lift[s] = f < 0.5 ? 0.1 * bump(2.0 * f) : 0.0;
			// Swing forward during the lift, slide back during stance.
			stride[s] = f < 0.5 ? strideLen * (2.0 * f - 0.5) : strideLen * (0.5 - 2.0 * (f - 0.5));
			hand[s].z -= 0.5 * stride[s];
		}
		break;
	}
	}
	BodyTargets bt;
	bt.root = root;
	bt.yaw = yaw;
	bt.roll = roll;
	bt.lean = lean;
	bt.sway = sway;
	for (int k = 0; k < 2; ++k) {
		bt.lift[k] = lift[k];
		bt.stride[k] = stride[k];
		bt.hand[k] = hand[k];
	}
	return posePerformer(sk, bt);
}

Posture posePerformer(const Skeleton &sk, const BodyTargets &bt)
{
	Posture m;
	const double ankleHeight = -sk.offset[kLToe].y;
	const Vec3 root = bt.root;
	const double yaw = bt.yaw, roll = bt.roll, lean = bt.lean, sway = bt.sway;
	const double *lift = bt.lift, *stride = bt.stride;
	const Vec3 *hand = bt.hand;
	Quat heading = glm::angleAxis(yaw, Vec3(0, 1, 0));
	Quat pelvisR = heading * glm::angleAxis(roll, Vec3(0, 0, 1));
	m.rootPosition = root + heading * Vec3(sway, 0, 0);
	m.rootRotation = quatToRotvec(pelvisR);
	m.joints[kAbdomen - 1] = Vec3(lean * 0.5, 0, -roll * 0.5);
	m.joints[kChest - 1] = Vec3(lean * 0.5, 0, -roll * 0.5);
	if (bt.chestYaw != 0.0)
		for (int j : {kAbdomen - 1, kChest - 1})
			m.joints[j] = rotvecCompose(Vec3(0.0, 0.5 * bt.chestYaw, 0.0), m.joints[j]);
	Pose pose = forwardKinematics(sk, m);
	// Legs: ankles under the hips (no sway: feet stay planted), lifted and
	// shifted by the script.
	for (int s = 0; s < 2; ++s) {
		int thigh = kLThigh + 4 * s;
		Vec3 hipLocal = sk.offset[thigh];
		Vec3 ankle = Vec3(root.x, 0.0, root.z) +
			     heading * Vec3(hipLocal.x, 0.0, hipLocal.z + stride[s]);
		ankle.y = ankleHeight + lift[s];
		solve::TwoBoneChain chain{sk.offset[thigh + 1], sk.offset[thigh + 2], Vec3(0, 0, -1), 2.6};
		// Same swivel as the solver's default performer model.
		const Vec3 pole = solve::swivelPole(solve::PerformerModel{}.knee[s],
						    glm::conjugate(pose.rotation[kPelvis]) * (ankle - pose.position[thigh]));
		auto ik = solve::solveTwoBone(chain, pose.position[thigh], ankle, pose.rotation[kPelvis] * pole);
		m.joints[thigh - 1] = quatToRotvec(glm::conjugate(pose.rotation[kPelvis]) * ik.upper);
		m.joints[thigh] = quatToRotvec(glm::conjugate(ik.upper) * ik.lower);
		Quat foot = solve::levelFoot(ik.upper, chain.bone1, pose.rotation[kPelvis]);
		m.joints[thigh + 1] = quatToRotvec(glm::conjugate(ik.lower) * foot);
	}
	// Arms: wrist targets relative to the shoulder, in the chest frame.
	for (int s = 0; s < 2; ++s) {
		int upper = kLUpperArm + 4 * s;
		Vec3 shoulder = pose.position[upper];
		Vec3 wrist = shoulder + pose.rotation[kChest] * hand[s];
		solve::TwoBoneChain chain{sk.offset[upper + 1], sk.offset[upper + 2], Vec3(0, 0, 1), 2.6};
		Vec3 pole = pose.rotation[kChest] * solve::swivelPole(solve::PerformerModel{}.elbow[s], hand[s]);
		auto ik = solve::solveTwoBone(chain, shoulder, wrist, pole);
		m.joints[upper - 1] = quatToRotvec(glm::conjugate(pose.rotation[upper - 1]) * ik.upper);
		m.joints[upper] = quatToRotvec(glm::conjugate(ik.upper) * ik.lower);
		m.joints[upper + 1] = Vec3(0.0);
	}
	return m;
}

} // namespace doppel::fake
