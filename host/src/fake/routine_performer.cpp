#include "fake/routine_performer.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "solve/pose_solver.hpp"
#include "solve/two_bone_ik.hpp"

namespace doppel::fake {

using namespace model;
using solve::RoutineStep;

namespace {

constexpr double kDeg = M_PI / 180.0;

double smooth(double x) // 0..1 smoothstep, clamped
{
	x = std::clamp(x, 0.0, 1.0);
	return x * x * (3.0 - 2.0 * x);
}

double bump(double x) // one smooth pulse over [0, 1], 0 at both ends, 1 at 0.5
{
	if (x <= 0.0 || x >= 1.0)
		return 0.0;
	const double s = std::sin(M_PI * x);
	return s * s;
}

// Ramps in over the first 12 % of a step and out over the last 12 %.
double envelope(double u) { return smooth(u / 0.12) * smooth((1.0 - u) / 0.12); }

// Reach of a two-bone limb of bones a and b whose middle joint is flexed by
// @flex (0 = straight).
double reachAt(double a, double b, double flex) { return std::sqrt(a * a + b * b + 2.0 * a * b * std::cos(flex)); }

} // namespace

RoutineVariant parseRoutineVariant(const std::string &text)
{
	RoutineVariant v;
	if (text == "full")
		return v;
	if (text == "quick") {
		v.quick = true;
		return v;
	}
	std::stringstream ss(text);
	std::string item;
	bool any = false;
	while (std::getline(ss, item, ',')) {
		any = true;
		if (item == "bent-arms") {
			v.bentArms = true;
			continue;
		}
		if (item == "bent-knees") {
			v.bentKnees = true;
			continue;
		}
		if (item == "quick") {
			v.quick = true;
			continue;
		}
		const size_t eq = item.find('=');
		const std::string key = item.substr(0, eq), name = eq == std::string::npos ? "" : item.substr(eq + 1);
		if (eq == std::string::npos || (key != "skip" && key != "partial"))
			throw std::invalid_argument("--routine-variant: '" + item +
						    "': expected full, quick, skip=STEP, partial=STEP, bent-arms or bent-knees");
		int found = -1;
		for (int i = 0; i < solve::kRoutineStepCount; ++i)
			if (solve::kRoutine[i].name == name)
				found = i;
		if (found < 0) {
			std::string all;
			for (const auto &s : solve::kRoutine)
				all += (all.empty() ? "" : ", ") + std::string(s.name);
			throw std::invalid_argument("--routine-variant: '" + item + "': unknown step '" + name + "' (one of " +
						    all + ")");
		}
		v.how[found] = key == "skip" ? StepHow::Skipped : StepHow::Partial;
	}
	if (!any)
		throw std::invalid_argument("--routine-variant: empty");
	return v;
}

std::string routineVariantName(const RoutineVariant &v)
{
	std::string out;
	auto add = [&](const std::string &s) { out += (out.empty() ? "" : ",") + s; };
	if (v.quick)
		add("quick");
	for (int i = 0; i < solve::kRoutineStepCount; ++i)
		if (v.how[i] != StepHow::Full)
			add((v.how[i] == StepHow::Skipped ? "skip=" : "partial=") + std::string(solve::kRoutine[i].name));
	if (v.bentArms)
		add("bent-arms");
	if (v.bentKnees)
		add("bent-knees");
	return out.empty() ? "full" : out;
}

RoutineVariant strangerVariant(uint64_t seed)
{
	std::mt19937_64 rng(seed * 0xa0761d6478bd642full + 0xe7037ed1a0b428dbull);
	std::uniform_real_distribution<double> uni(0.0, 1.0);
	RoutineVariant v;
	for (int i = 1; i < solve::kRoutineStepCount; ++i) {
		const double a = uni(rng), b = uni(rng);
		v.how[i] = a < 0.1 ? StepHow::Skipped : b < 0.15 ? StepHow::Partial : StepHow::Full;
	}
	v.bentArms = uni(rng) < 0.3;
	v.bentKnees = uni(rng) < 0.3;
	return v;
}

RoutinePerformer::RoutinePerformer(const Skeleton &body, const RoutineVariant &variant, uint64_t seed)
    : body_(body), variant_(variant)
{
	legLength_ = glm::length(body_.offset[kLShin]) + glm::length(body_.offset[kLFoot]);
	armLength_ = glm::length(body_.offset[kLForearm]) + glm::length(body_.offset[kLHand]);
	ankleHeight_ = -body_.offset[kLToe].y;
	standY_ = -body_.offset[kLThigh].y + legLength_ * 0.995 + ankleHeight_;
	std::mt19937_64 rng(seed * 0xd1342543de82ef95ull + 0x2545f4914f6cdd1dull);
	std::uniform_real_distribution<double> uni(0.0, 1.0);
	auto in = [&](double lo, double hi) { return lo + (hi - lo) * uni(rng); };
	circlePeriod_ = in(1.0, 1.4);
	elbowBend_ = in(30.0, 50.0) * kDeg;
	kneeBend_ = in(20.0, 40.0) * kDeg;
	swayPhase_ = in(0.0, 2.0 * M_PI);
	double t = 0.0;
	for (int i = 0; i < solve::kRoutineStepCount; ++i) {
		// Every step draws its numbers, performed or not, so a variant does
		// not change the others' timing and ranges.
		const double speed = in(0.8, 1.4), range = in(0.7, 1.15), pause = in(0.3, 1.2);
		if ((variant_.quick && i > 0) || variant_.how[i] == StepHow::Skipped)
			continue;
		const bool partial = variant_.how[i] == StepHow::Partial;
		PerformedStep s;
		s.step = solve::kRoutine[i].step;
		s.partial = partial;
		s.rangeScale = range * (partial ? 0.6 : 1.0);
		s.start = t;
		s.end = t + solve::kRoutine[i].nominalSeconds * speed * (partial ? 0.5 : 1.0);
		steps_.push_back(s);
		t = s.end + pause;
	}
	duration_ = t;
}

Posture RoutinePerformer::posture(double t) const
{
	const Skeleton &sk = body_;
	const double tau = 2.0 * M_PI;
	// Targets, all relaxed standing unless a step moves them.
	Vec3 root(0.0, standY_, 0.0);
	root.x += 0.004 * std::sin(tau * 0.3 * t + swayPhase_); // quiet standing sway
	double sway = 0.0;
	Vec3 trunk(0.01 * std::sin(tau * 0.25 * t + swayPhase_), 0.0, 0.0); // x bend, y twist, z side
	Vec3 head(0.0);
	int swingSide = -1;
	Vec3 swingDir(0.0, -1.0, 0.0);
	double swingWeight = 0.0;
	double armWeight = 0.0, armsForward = 0.0, circleCone = 0.0, circleAngle = 0.0;
	for (const PerformedStep &s : steps_) {
		if (t < s.start || t >= s.end)
			continue;
		const double len = s.end - s.start, u = (t - s.start) / len, A = s.rangeScale, w = envelope(u);
		switch (s.step) {
		case RoutineStep::StandStill:
			break;
		case RoutineStep::Head:
			if (s.partial || u < 0.5) {
				const double v = s.partial ? u : u / 0.5;
				head.x = w * A * 25.0 * kDeg * std::sin(tau * 2.0 * v); // two nods
			} else {
				head.y = w * A * 55.0 * kDeg * std::sin(tau * (u - 0.5) / 0.5); // left, then right
			}
			break;
		case RoutineStep::Trunk:
			if (s.partial || u < 1.0 / 3.0) {
				trunk.x += A * 40.0 * kDeg * bump(s.partial ? u : 3.0 * u);
			} else if (u < 2.0 / 3.0) {
				trunk.z += A * 20.0 * kDeg * std::sin(tau * (3.0 * u - 1.0));
			} else {
				trunk.y += A * 30.0 * kDeg * std::sin(tau * (3.0 * u - 2.0));
			}
			break;
		case RoutineStep::Arms:
			armWeight = w;
			// Circles growing from small to big (partial: the small ones).
			circleCone = A * (15.0 + 55.0 * u) * kDeg;
			circleAngle = tau * (t - s.start) / circlePeriod_;
			break;
		case RoutineStep::LeftLeg:
		case RoutineStep::RightLeg: {
			swingSide = s.step == RoutineStep::LeftLeg ? 0 : 1;
			swingWeight = w;
			// Weight over the standing foot.
			sway = (swingSide == 0 ? -1.0 : 1.0) * 0.8 * std::abs(sk.offset[kLThigh].x) * w;
			// The pelvis comes down as it moves over the standing foot, so
			// that leg keeps its length and the foot stays planted.
			{
				const double v = legLength_ * 0.995;
				root.y -= v - std::sqrt(v * v - sway * sway);
			}
			if (s.partial || u < 0.6) {
				const double ph = std::sin(tau * 2.0 * (s.partial ? u : u / 0.6));
				const double phi = A * (ph > 0.0 ? 35.0 : 20.0) * kDeg * ph; // forward, back
				swingDir = Vec3(0.0, -std::cos(phi), std::sin(phi));
			} else {
				const double alpha = A * 30.0 * kDeg * bump(2.0 * (u - 0.6) / 0.4); // out, twice
				swingDir = Vec3((swingSide == 0 ? 1.0 : -1.0) * std::sin(alpha), -std::cos(alpha), 0.0);
			}
			break;
		}
		case RoutineStep::Squat: {
			const double d = bump(u);
			root.y -= 0.38 * legLength_ * A * d;
			trunk.x += 0.45 * A * d;
			armsForward = d;
			break;
		}
		}
	}
	Posture m;
	const Quat heading(1.0, 0.0, 0.0, 0.0);
	m.rootPosition = root + heading * Vec3(sway, 0.0, 0.0);
	m.rootRotation = Vec3(0.0);
	m.joints[kAbdomen - 1] = 0.5 * trunk;
	m.joints[kChest - 1] = 0.5 * trunk;
	m.joints[kHead - 1] = head;
	Pose pose = forwardKinematics(sk, m);
	const Quat pelvisR = pose.rotation[kPelvis];
	for (int s = 0; s < 2; ++s) {
		const int thigh = kLThigh + 4 * s;
		const Vec3 hipLocal = sk.offset[thigh];
		// Feet planted under the hips of the neutral stance (the pelvis
		// sways over them).
		Vec3 ankle = Vec3(0.0, ankleHeight_, 0.0) + heading * Vec3(hipLocal.x, 0.0, hipLocal.z);
		if (s == swingSide && swingWeight > 0.0) {
			const double reach = variant_.bentKnees ? reachAt(glm::length(sk.offset[thigh + 1]),
									    glm::length(sk.offset[thigh + 2]), kneeBend_)
								: (glm::length(sk.offset[thigh + 1]) + glm::length(sk.offset[thigh + 2])) * 0.999;
			const Vec3 swing = pose.position[thigh] + pelvisR * (swingDir * reach);
			ankle = ankle + (swing - ankle) * swingWeight;
		}
		solve::TwoBoneChain chain{sk.offset[thigh + 1], sk.offset[thigh + 2], Vec3(0, 0, -1), 2.6};
		const Vec3 pole = solve::swivelPole(solve::PerformerModel{}.knee[s],
						    glm::conjugate(pelvisR) * (ankle - pose.position[thigh]));
		auto ik = solve::solveTwoBone(chain, pose.position[thigh], ankle, pelvisR * pole);
		m.joints[thigh - 1] = quatToRotvec(glm::conjugate(pelvisR) * ik.upper);
		m.joints[thigh] = quatToRotvec(glm::conjugate(ik.upper) * ik.lower);
		const Quat foot = solve::levelFoot(ik.upper, chain.bone1, pelvisR);
		m.joints[thigh + 1] = quatToRotvec(glm::conjugate(ik.lower) * foot);
	}
	const Quat chestR = pose.rotation[kChest];
	for (int s = 0; s < 2; ++s) {
		const int upper = kLUpperArm + 4 * s;
		const double out = s == 0 ? 1.0 : -1.0;
		const Vec3 shoulder = pose.position[upper];
		// Relaxed: hanging, a little out and forward.
		Vec3 wrist = shoulder + heading * Vec3(out * 0.05, -armLength_ * 0.97, 0.03);
		if (armWeight > 0.0) {
			const double reach = variant_.bentArms ? reachAt(glm::length(sk.offset[upper + 1]),
									   glm::length(sk.offset[upper + 2]), elbowBend_)
							       : (glm::length(sk.offset[upper + 1]) + glm::length(sk.offset[upper + 2])) * 0.998;
			const Vec3 dir(out * std::cos(circleCone), std::sin(circleCone) * std::sin(circleAngle),
				       std::sin(circleCone) * std::cos(circleAngle));
			const Vec3 circle = shoulder + chestR * (dir * reach);
			wrist = wrist + (circle - wrist) * armWeight;
		}
		if (armsForward > 0.0) {
			const Vec3 front = shoulder + heading * Vec3(-out * 0.04, -0.15 * armLength_, 0.93 * armLength_);
			wrist = wrist + (front - wrist) * armsForward;
		}
		solve::TwoBoneChain chain{sk.offset[upper + 1], sk.offset[upper + 2], Vec3(0, 0, 1), 2.6};
		const Vec3 pole =
			chestR * solve::swivelPole(solve::PerformerModel{}.elbow[s], glm::conjugate(chestR) * (wrist - shoulder));
		auto ik = solve::solveTwoBone(chain, shoulder, wrist, pole);
		m.joints[upper - 1] = quatToRotvec(glm::conjugate(pose.rotation[upper - 1]) * ik.upper);
		m.joints[upper] = quatToRotvec(glm::conjugate(ik.upper) * ik.lower);
		m.joints[upper + 1] = Vec3(0.0);
	}
	return m;
}

} // namespace doppel::fake
