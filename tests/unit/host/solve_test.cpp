// Solver building blocks and the pose solver on scripted performers.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>

#include "fake/marker_synth.hpp"
#include "fake/scripted_performer.hpp"
#include "io/marker_set_file.hpp"
#include "solve/evaluation.hpp"
#include "solve/performer_calibration.hpp"
#include "solve/pose_solver.hpp"
#include "solve/rigid_fit.hpp"
#include "solve/shoulder_fit.hpp"
#include "solve/two_bone_ik.hpp"

using namespace doppel;
using model::Quat;
using model::Vec3;

TEST(Swivel, PoleIsCarriedByTheLimbsDirection)
{
	const solve::PerformerModel pm;
	const solve::Swivel &knee = pm.knee[0];
	auto near = [](const Vec3 &a, const Vec3 &b) { return glm::length(a - b) < 1e-9; };
	// Leg hanging: knee forward; thigh raised in front: knee up; leg out to
	// the side (abduction about the forward axis): still forward.
	EXPECT_TRUE(near(glm::normalize(solve::swivelPole(knee, Vec3(0, -1, 0))), Vec3(0, 0, 1)));
	EXPECT_TRUE(near(glm::normalize(solve::swivelPole(knee, Vec3(0, 0, 2))), Vec3(0, 1, 0)));
	EXPECT_TRUE(near(glm::normalize(solve::swivelPole(knee, Vec3(1, 0, 0))), Vec3(0, 0, 1)));
	// No direction: the rest pole.
	EXPECT_TRUE(near(glm::normalize(solve::swivelPole(knee, Vec3(0.0))), Vec3(0, 0, 1)));
	// Elbow at its rest direction: the rest pole across it, back, down and
	// out; mirror images left and right.
	const Vec3 rest = pm.elbow[0].restDirection;
	Vec3 l = glm::normalize(solve::swivelPole(pm.elbow[0], rest));
	Vec3 r = glm::normalize(solve::swivelPole(pm.elbow[1], rest * Vec3(-1, 1, 1)));
	EXPECT_NEAR(glm::dot(l, rest), 0.0, 1e-12);
	EXPECT_LT(l.z, 0.0);
	EXPECT_LT(l.y, 0.0);
	EXPECT_GT(l.x, 0.0);
	EXPECT_NEAR(std::atan2(l.x, std::hypot(l.y, l.z)), 0.21, 0.01); // 12 degrees out
	EXPECT_TRUE(near(r, l * Vec3(-1, 1, 1)));
	// Across the limb everywhere; continuous: within 120 degrees of the rest
	// direction a 1 degree turn of the limb turns the pole by at most
	// 1 / cos(120 / 2) = 2 degrees (1 / cos(theta / 2) at theta from the rest).
	std::mt19937 rng(7);
	std::normal_distribution<double> g;
	for (int i = 0; i < 2000; ++i) {
		Vec3 d = glm::normalize(Vec3(g(rng), g(rng), g(rng)));
		Vec3 p = glm::normalize(solve::swivelPole(knee, d));
		if (glm::dot(d, -glm::normalize(knee.restDirection)) < 0.999) {
			EXPECT_NEAR(glm::dot(p, d), 0.0, 1e-9);
		}
		if (glm::dot(d, glm::normalize(knee.restDirection)) < std::cos(2.0 * M_PI / 3.0))
			continue;
		Vec3 axis = glm::normalize(glm::cross(d, Vec3(g(rng), g(rng), g(rng))));
		Vec3 d2 = glm::angleAxis(M_PI / 180.0, axis) * d;
		Vec3 p2 = glm::normalize(solve::swivelPole(knee, d2));
		EXPECT_LT(std::acos(std::clamp(glm::dot(p, p2), -1.0, 1.0)), 2.02 * M_PI / 180.0);
	}
}

TEST(TwoBoneIk, LengthUncertaintyFlexesByTheExpectedFlexion)
{
	solve::TwoBoneChain exact{Vec3(0, -0.45, 0), Vec3(0, -0.45, 0), Vec3(0, 0, -1), 2.6};
	solve::TwoBoneChain soft = exact;
	soft.lengthSigma = 0.04;
	const Vec3 root(0.1, 1.0, 0.0), pole(0, 0, 1);
	double lastFlex = 10.0;
	for (double d = 0.50; d <= 0.96; d += 0.01) {
		const Vec3 target = root + Vec3(0.0, -d, 0.05 * d);
		auto e = solve::solveTwoBone(exact, root, target, pole);
		auto s = solve::solveTwoBone(soft, root, target, pole);
		// Never straighter than an uncertain chain allows, monotone in d.
		EXPECT_LE(s.flex, lastFlex + 1e-12) << d;
		lastFlex = s.flex;
		// Bones keep their lengths and connect; the end stays on the line.
		EXPECT_LT(glm::length(root + s.upper * soft.bone1 - s.middle), 1e-9);
		EXPECT_LT(glm::length(s.middle + s.lower * soft.bone2 - s.end), 1e-9);
		const Vec3 u = glm::normalize(target - root);
		EXPECT_LT(glm::length(glm::cross(s.end - root, u)), 1e-9) << d;
		if (std::abs(d - 0.9) > 0.005) { // reachability, as exact IK
			EXPECT_EQ(s.reached, d < 0.9) << d;
		}
		if (d <= 0.70) { // well inside the reach: as exact IK
			EXPECT_NEAR(s.flex, e.flex, 0.02) << d;
		}
	}
	// At and beyond full reach exact IK is straight; the expected flexion of
	// chains 4 % longer or shorter is not.
	auto full = solve::solveTwoBone(soft, root, root + Vec3(0, -0.9, 0), pole);
	EXPECT_GT(full.flex, 0.15);
	EXPECT_EQ(solve::solveTwoBone(exact, root, root + Vec3(0, -0.9, 0), pole).flex, 0.0);
	// sigma 0 is exact IK.
	soft.lengthSigma = 0.0;
	auto same = solve::solveTwoBone(soft, root, root + Vec3(0.1, -0.8, 0.1), pole);
	auto ref = solve::solveTwoBone(exact, root, root + Vec3(0.1, -0.8, 0.1), pole);
	EXPECT_EQ(same.flex, ref.flex);
	EXPECT_LT(glm::length(same.end - ref.end), 1e-15);
}

TEST(TwoBoneIk, ReachesTargetsOnThePoleSide)
{
	solve::TwoBoneChain arm{Vec3(0.3, 0, 0), Vec3(0.25, 0, 0), Vec3(0, 0, 1), 2.6};
	// legend: target, pole, reachable
	struct Case {
		Vec3 target, pole;
		bool reachable;
	} cases[] = {
		{{0.4, -0.2, 0.1}, {0, -1, -1}, true},
		{{0.0, -0.5, 0.1}, {0, 0, -1}, true},
		{{0.2, 0.2, 0.3}, {0, -1, 0}, true},
		{{0.54, 0.0, 0.0}, {0, -1, -1}, true},  // almost straight
		{{1.0, 0.0, 0.0}, {0, -1, -1}, false},  // too far: clamped straight
		{{0.01, 0.0, 0.0}, {0, -1, -1}, false}, // too close for the flex limit
	};
	Vec3 root(0.1, 1.4, 0.0);
	for (const Case &c : cases) {
		auto r = solve::solveTwoBone(arm, root, root + c.target, c.pole);
		EXPECT_EQ(r.reached, c.reachable);
		if (c.reachable) {
			EXPECT_LT(glm::length(r.end - (root + c.target)), 1e-9);
		}
		// Bones keep their lengths and connect.
		EXPECT_NEAR(glm::length(r.middle - root), 0.3, 1e-9);
		EXPECT_LT(glm::length(root + r.upper * arm.bone1 - r.middle), 1e-9);
		EXPECT_LT(glm::length(r.middle + r.lower * arm.bone2 - r.end), 1e-9);
		EXPECT_LE(r.flex, 2.6 + 1e-9);
		// The elbow is on the pole's side of the root-target line.
		Vec3 u = glm::normalize(c.target);
		Vec3 off = (r.middle - root) - glm::dot(r.middle - root, u) * u;
		Vec3 pole = c.pole - glm::dot(c.pole, u) * u;
		if (glm::length(off) > 1e-6) {
			EXPECT_GT(glm::dot(off, pole), 0.0);
		}
	}
}

TEST(Evaluation, TrueSwivelTurnsOnlyTheMiddleJointsBack)
{
	// A bent posture; the "solved" one has the left knee and the right elbow
	// turned about their limb axes, and the left hand moved: the true swivel
	// puts the knee and elbow back and leaves everything else as solved.
	model::Skeleton sk = model::makeSkeleton({});
	model::Posture m;
	m.joints[model::kLThigh - 1] = Vec3(-0.9, 0.2, 0.1);
	m.joints[model::kLShin - 1] = Vec3(1.2, 0.0, 0.0);
	m.joints[model::kRUpperArm - 1] = Vec3(0.3, 0.5, -0.6);
	m.joints[model::kRForearm - 1] = Vec3(0.0, -1.4, 0.0);
	model::Pose truthPose = model::forwardKinematics(sk, m);
	solve::Origins truth = truthPose.position, solved = truth;
	auto turn = [&](int root, int mid, int end, double angle) {
		Vec3 axis = glm::normalize(truth[end] - truth[root]);
		solved[mid] = truth[root] + glm::angleAxis(angle, axis) * (truth[mid] - truth[root]);
	};
	turn(model::kLThigh, model::kLShin, model::kLFoot, 0.7);
	turn(model::kRUpperArm, model::kRForearm, model::kRHand, -1.1);
	solved[model::kLHand] += Vec3(0.03, 0.0, 0.0);
	EXPECT_GT(glm::length(solved[model::kLShin] - truth[model::kLShin]), 0.1);
	solve::Origins fixed = solve::withTrueSwivel(truth, solved);
	for (int s = 0; s < model::kSegmentCount; ++s) {
		const Vec3 want = s == model::kLShin || s == model::kRForearm ? truth[s] : solved[s];
		EXPECT_LT(glm::length(fixed[s] - want), 1e-9) << model::segmentName(s);
	}
	// Turning keeps the solved bone lengths.
	EXPECT_NEAR(glm::length(fixed[model::kLShin] - fixed[model::kLThigh]),
		    glm::length(solved[model::kLShin] - solved[model::kLThigh]), 1e-12);
	// With a solved limb that differs in more than the swivel (here: the
	// knee 4 cm off its true place and turned), the turned knee is the
	// nearest to the true one of all turns about the solved axis.
	solved = truth;
	solved[model::kLShin] += Vec3(0.03, 0.0, 0.025);
	turn(model::kLThigh, model::kLShin, model::kLFoot, 1.9);
	fixed = solve::withTrueSwivel(truth, solved);
	const double best = glm::length(fixed[model::kLShin] - truth[model::kLShin]);
	const Vec3 hip = solved[model::kLThigh];
	const Vec3 axis = glm::normalize(solved[model::kLFoot] - hip);
	for (int k = 0; k < 360; ++k) {
		Vec3 knee = hip + glm::angleAxis(k * M_PI / 180.0, axis) * (solved[model::kLShin] - hip);
		EXPECT_GE(glm::length(knee - truth[model::kLShin]), best - 1e-12) << k << " deg";
	}
}

TEST(RigidFit, RecoversRandomTransforms)
{
	std::mt19937_64 rng(3);
	std::uniform_real_distribution<double> u(-1, 1);
	const Vec3 local[3] = {{-0.1145, -0.0351, 0}, {0.0955, -0.0351, 0}, {0.019, 0.0701, 0}};
	for (int i = 0; i < 200; ++i) {
		Quat q = glm::normalize(Quat(u(rng), u(rng), u(rng), u(rng)));
		Vec3 t(u(rng), u(rng) + 1, u(rng));
		Vec3 world[3];
		for (int k = 0; k < 3; ++k)
			world[k] = q * local[k] + t;
		Quat rq;
		Vec3 rt;
		ASSERT_TRUE(solve::fitRigid(local, world, 3, &rq, &rt));
		EXPECT_LT(std::min(glm::length(rq - q), glm::length(rq + q)), 1e-9);
		EXPECT_LT(glm::length(rt - t), 1e-9);
	}
	const Vec3 line[3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
	Quat rq;
	Vec3 rt;
	EXPECT_FALSE(solve::fitRigid(line, line, 3, &rq, &rt));
	EXPECT_FALSE(solve::fitRigid(local, local, 2, &rq, &rt));
}

namespace {

struct ScriptRun {
	solve::ErrorStats stats;
	std::vector<solve::SolveResult> results;
};

// Scripted performer -> markers -> solver with the true skeleton.
ScriptRun runScripted(fake::Script script, const fake::SynthOptions &so, double seconds,
		const std::function<void(solve::MarkerFrame &, int)> &edit = {})
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	fake::ScriptOptions opt;
	fake::ScriptedPerformer perf(script, opt);
	fake::MarkerSynth synth(solve::placedOnBody(ms, perf.skeleton()), so); // the cap on this head
	solve::PerformerModel pm;
	pm.skeleton = perf.skeleton();
	pm.markerSet = ms;
	pm.footFlatHeight = {-perf.skeleton().offset[model::kLToe].y, -perf.skeleton().offset[model::kLToe].y};
	// The true skeleton and exact marker offsets: nothing about the limbs'
	// reach is uncertain, so exact IK (a straight idle leg stays straight).
	pm.legLengthSigma = pm.armLengthSigma = 0.0;
	solve::PoseSolver solver(pm);
	std::vector<solve::Origins> truth, solved;
	ScriptRun run;
	for (int i = 0; i < static_cast<int>(seconds * 100); ++i) {
		double t = i * 0.01;
		model::Pose p = model::forwardKinematics(perf.skeleton(), perf.posture(t));
		solve::MarkerFrame f = synth.frame(p, i, t);
		if (edit)
			edit(f, i);
		run.results.push_back(solver.solve(f));
		truth.push_back(p.position);
		solved.push_back(run.results.back().pose.position);
	}
	run.stats = solve::originErrors(truth, solved);
	return run;
}

// Marker frames of a scripted performer at 100 fps, clean or with 2 mm
// noise and 5 % dropouts.
std::vector<solve::MarkerFrame> scriptedFrames(const fake::ScriptedPerformer &perf,
						const solve::MarkerSet &ms, int count, bool noisy = false,
						unsigned seed = 7)
{
	fake::SynthOptions so;
	if (noisy) {
		so.noiseMm = 2.0;
		so.dropout = 0.05;
		so.seed = seed;
	}
	fake::MarkerSynth synth(solve::placedOnBody(ms, perf.skeleton()), so); // the cap on this head
	std::vector<solve::MarkerFrame> frames;
	for (int i = 0; i < count; ++i)
		frames.push_back(
			synth.frame(model::forwardKinematics(perf.skeleton(), perf.posture(i * 0.01)), i, i * 0.01));
	return frames;
}

} // namespace

TEST(PoseSolver, ScriptedPerformersWithTrueSkeleton)
{
	// legend: script, median and p95 bounds (cm). Feet are the approximate
	// part (the solver tilts lifted feet towards the shin).
	struct Case {
		fake::Script script;
		double median, p95;
	} cases[] = {
		{fake::Script::kIdle, 0.1, 0.2},  {fake::Script::kSway, 0.5, 2.0},
		{fake::Script::kPunches, 0.5, 2.0}, {fake::Script::kWalk, 0.5, 5.0},
		{fake::Script::kTurn, 0.5, 4.0},  {fake::Script::kSquat, 0.5, 3.0},
		{fake::Script::kStep, 0.5, 5.0},
	};
	for (const Case &c : cases) {
		ScriptRun r = runScripted(c.script, {}, 4.0);
		EXPECT_LT(r.stats.median * 100, c.median) << static_cast<int>(c.script) << " " << r.stats.summary();
		EXPECT_LT(r.stats.p95 * 100, c.p95) << static_cast<int>(c.script) << " " << r.stats.summary();
	}
}

TEST(PoseSolver, MissingMarkersAreHeldWithDecayingConfidence)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	int lhand = *ms.findLabel("lhand");
	// Remove the left hand marker from frame 100 on.
	ScriptRun r = runScripted(fake::Script::kPunches, {}, 2.0, [&](solve::MarkerFrame &f, int i) {
		if (i < 100)
			return;
		for (size_t k = 0; k < f.markers.size(); ++k)
			if (f.markers[k].marker == lhand) {
				f.markers.erase(f.markers.begin() + static_cast<long>(k));
				break;
			}
	});
	EXPECT_DOUBLE_EQ(r.results[99].confidence[model::kLHand], 1.0);
	EXPECT_LT(r.results[110].confidence[model::kLHand], 0.6); // 0.1 s at half-life 0.1 s
	EXPECT_GT(r.results[110].confidence[model::kLHand], 0.4);
	EXPECT_DOUBLE_EQ(r.results[160].confidence[model::kLHand], 0.0); // past holdSeconds
	EXPECT_DOUBLE_EQ(r.results[160].confidence[model::kRHand], 1.0);
	EXPECT_TRUE(r.results[160].valid);
}

TEST(PoseSolver, NoPelvisMeansNotValid)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	solve::PerformerModel pm;
	pm.skeleton = model::makeSkeleton({});
	pm.markerSet = ms;
	solve::PoseSolver solver(pm);
	solve::MarkerFrame empty;
	solve::SolveResult r = solver.solve(empty);
	EXPECT_FALSE(r.valid);
	// Non-finite inputs are ignored, not propagated.
	solve::MarkerFrame bad;
	solve::ObservedSegment s;
	s.cluster = 2;
	s.position = Vec3(NAN, 0, 0);
	bad.segments.push_back(s);
	EXPECT_FALSE(solver.solve(bad).valid);
}

TEST(PoseSolver, JointLimitsClamp)
{
	Vec3 big(0, 0, 3.0);
	EXPECT_NEAR(glm::length(solve::clampJoint(model::kHead - 1, big)), solve::jointLimit(model::kHead - 1), 1e-12);
	Vec3 small(0, 0, 0.1);
	EXPECT_EQ(solve::clampJoint(model::kHead - 1, small), small);
}

TEST(PerformerCalibration, MeasuresLegsAndArmsOfScriptedPerformers)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	// legend: stature, script
	const std::pair<double, fake::Script> cases[] = {
		{1.55, fake::Script::kWalk}, {1.70, fake::Script::kIdle}, {1.90, fake::Script::kStep}};
	for (const auto &c : cases) {
		fake::ScriptOptions opt;
		opt.body.stature = c.first;
		fake::ScriptedPerformer perf(c.second, opt);
		std::vector<solve::MarkerFrame> frames = scriptedFrames(perf, ms, 200);
		solve::CalibrationReport rep;
		solve::PerformerModel pm = solve::calibratePerformer(frames, ms, {}, &rep);
		double leg = glm::length(perf.skeleton().offset[model::kLShin]) +
			     glm::length(perf.skeleton().offset[model::kLFoot]);
		EXPECT_NEAR(rep.legLength[0], leg, 0.02 * leg) << c.first << " " << rep.summary();
		EXPECT_NEAR(rep.scale, c.first / 1.70, 0.02) << rep.summary();
	}
	EXPECT_THROW(solve::calibratePerformer({}, ms), std::invalid_argument);
}

TEST(PerformerCalibration, MeasuresStatureOfScriptedPerformers)
{
	// The stature the calibration reads from 2 s of markers, within 2 % of
	// the performer's, for idle, sway and walk performers of three heights.
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	// legend: stature (m), script
	struct Case {
		double stature;
		fake::Script script;
	};
	std::vector<Case> cases;
	for (double h : {1.50, 1.70, 1.90})
		for (fake::Script s : {fake::Script::kIdle, fake::Script::kSway, fake::Script::kWalk})
			cases.push_back({h, s});
	for (const Case &c : cases) {
		fake::ScriptOptions opt;
		opt.body.stature = c.stature;
		fake::ScriptedPerformer perf(c.script, opt);
		for (int noisy = 0; noisy < 2; ++noisy) {
			std::vector<solve::MarkerFrame> frames = scriptedFrames(perf, ms, 200, noisy != 0);
			solve::CalibrationReport rep;
			solve::calibratePerformer(frames, ms, {}, &rep);
			if (std::getenv("DOPPEL_CALIBRATION_PRINT"))
				std::printf("stature %.2f script %d noisy %d: %.4f m (%+.2f %%)\n", c.stature,
					    static_cast<int>(c.script), noisy, rep.stature,
					    100.0 * (rep.stature / c.stature - 1.0));
			EXPECT_NEAR(rep.stature, c.stature, 0.02 * c.stature)
				<< c.stature << " " << static_cast<int>(c.script) << " noisy " << noisy << " "
				<< rep.summary();
		}
	}
}

TEST(ShoulderFit, SphereThroughACapOfPoints)
{
	std::mt19937 rng(3);
	std::normal_distribution<double> g;
	const Vec3 centre(0.18, 0.05, -0.02);
	const double radius = 0.6;
	std::vector<Vec3> cap, arc;
	for (int i = 0; i < 300; ++i) {
		// Directions about 35 degrees (RMS) around +X, 1 mm noise.
		Vec3 d = glm::normalize(Vec3(1.0, 0.7 * g(rng), 0.7 * g(rng)));
		cap.push_back(centre + radius * d + 0.001 * Vec3(g(rng), g(rng), g(rng)));
		// One arc in the sagittal plane (a walking swing).
		double a = -0.4 + 0.8 * i / 299.0;
		arc.push_back(centre + radius * Vec3(0.05, -std::cos(a), std::sin(a)));
	}
	auto fit = solve::fitSphere(cap);
	ASSERT_TRUE(fit.has_value());
	EXPECT_LT(glm::length(fit->centre - centre), 0.003);
	EXPECT_NEAR(fit->radius, radius, 0.003);
	EXPECT_LT(fit->rms, 0.002);
	// Too few, or all in one plane: no sphere.
	EXPECT_FALSE(solve::fitSphere({cap[0], cap[1], cap[2]}).has_value());
	std::vector<Vec3> flat;
	for (int i = 0; i < 20; ++i)
		flat.push_back(Vec3(std::cos(i * 0.3), std::sin(i * 0.3), 0.0));
	auto flatFit = solve::fitSphere(flat);
	EXPECT_TRUE(!flatFit || flatFit->rms < 1e-9); // a circle: centre along its axis is free
	// The shoulder fit: the cap locates the centre from a prior 4 cm off;
	// an arc does not qualify, nor a ring (circles of one size); bent-arm
	// points well inside are dropped.
	const Vec3 prior = centre + Vec3(0.02, -0.03, 0.02);
	auto shoulder = solve::fitShoulderCentre(cap, prior);
	ASSERT_TRUE(shoulder.has_value());
	EXPECT_LT(glm::length(shoulder->centre - centre), 0.003);
	EXPECT_FALSE(solve::fitShoulderCentre(arc, prior).has_value());
	std::vector<Vec3> ring;
	for (int i = 0; i < 300; ++i) {
		const double a = 2.0 * M_PI * i / 300.0;
		ring.push_back(centre + radius * Vec3(std::cos(0.9), std::sin(0.9) * std::sin(a), std::sin(0.9) * std::cos(a)) +
			       0.001 * Vec3(g(rng), g(rng), g(rng)));
	}
	EXPECT_FALSE(solve::fitShoulderCentre(ring, prior).has_value());
	std::vector<Vec3> withBent = cap;
	for (int i = 0; i < 40; ++i)
		withBent.push_back(centre + (radius - 0.02) * glm::normalize(Vec3(1.0, 0.3 * g(rng), 0.3 * g(rng))));
	auto robust = solve::fitShoulderCentre(withBent, prior);
	ASSERT_TRUE(robust.has_value());
	EXPECT_LT(glm::length(robust->centre - centre), 0.003);
}

TEST(PerformerCalibration, ArmCirclesLocateTheShoulders)
{
	// A performer whose shoulders and arms are not the body shape's: wider,
	// lower, longer arms. Without a straight-arm move the shoulders stay the
	// prior's; arm circles put them within 1 cm and the arms within 1 cm.
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	fake::ScriptOptions opt;
	opt.body.stature = 1.75;
	opt.body.widthScale = 1.2;
	opt.body.torsoScale = 0.9;
	opt.body.armScale = 1.08;
	// legend: script, with 2 mm noise and 5 % dropouts
	const std::pair<fake::Script, bool> cases[] = {{fake::Script::kArmCircles, false},
						       {fake::Script::kArmCircles, true},
						       {fake::Script::kIdle, false},
						       {fake::Script::kWalk, false}};
	for (const auto &[script, noisy] : cases) {
		fake::ScriptedPerformer perf(script, opt);
		std::vector<solve::MarkerFrame> frames = scriptedFrames(perf, ms, 250, noisy, 11);
		solve::CalibrationReport rep;
		solve::PerformerModel pm = solve::calibratePerformer(frames, ms, {}, &rep);
		const model::Skeleton &truth = perf.skeleton(), &cal = pm.skeleton;
		for (int side = 0; side < 2; ++side) {
			const int clav = model::kLClavicle + 4 * side, upper = clav + 1;
			// Shoulder joint centres in the chest cluster's frame (the
			// calibration also moves the chest origin it measures them from).
			const int chestCl = *ms.clusterOn(model::kChest);
			const Vec3 want = truth.offset[clav] + truth.offset[upper] - ms.clusters[chestCl].originInSegment;
			const Vec3 have = cal.offset[clav] + cal.offset[upper] - pm.markerSet.clusters[chestCl].originInSegment;
			const double err = glm::length(have - want);
			const double arm = glm::length(truth.offset[upper + 1]) + glm::length(truth.offset[upper + 2]);
			if (script == fake::Script::kArmCircles) {
				EXPECT_TRUE(rep.shoulderFitted[side]) << rep.summary();
				EXPECT_LT(err, noisy ? 0.015 : 0.002) << side << " " << rep.summary();
				EXPECT_NEAR(rep.armLength[side], arm, noisy ? 0.01 : 0.002) << side << " " << rep.summary();
			} else {
				EXPECT_FALSE(rep.shoulderFitted[side]) << rep.summary();
				EXPECT_GT(err, 0.025) << side << " " << rep.summary();
			}
		}
	}
}
