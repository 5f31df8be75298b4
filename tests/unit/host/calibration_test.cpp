// Pure pieces of the performer calibration on data made here, not by the
// code under test: SCoRE on two rigid marker triangles turning about a known
// point (noisy markers, fitted by Horn's method), sphere fits with bent-limb
// samples, the routine segmenter on a hand-made routine; then the whole
// calibration on doppel-fake's routine performer (full, quick and skipped
// steps) for what the report says.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "fake/bodies.hpp"
#include "fake/marker_synth.hpp"
#include "fake/placement.hpp"
#include "fake/routine_take.hpp"
#include "io/marker_set_file.hpp"
#include "solve/performer_calibration.hpp"
#include "solve/rigid_fit.hpp"
#include "solve/routine_segmenter.hpp"
#include "solve/score.hpp"
#include "solve/shoulder_fit.hpp"

using namespace doppel;
using model::Quat;
using model::Vec3;

namespace {

// Pose of a scalene triangle of markers (cluster frame: centroid origin)
// from its noisy markers, as the box would report it.
solve::RigidPose noisyClusterPose(const Quat &r, const Vec3 &t, double noise, std::mt19937_64 &rng)
{
	const Vec3 local[3] = {Vec3(-0.066, 0.0, -0.018), Vec3(0.054, 0.0, -0.018), Vec3(0.012, 0.0, 0.037)};
	std::normal_distribution<double> n(0.0, noise);
	Vec3 world[3];
	for (int i = 0; i < 3; ++i)
		world[i] = r * local[i] + t + Vec3(n(rng), n(rng), n(rng));
	solve::RigidPose p;
	EXPECT_TRUE(solve::fitRigid(local, world, 3, &p.rotation, &p.position));
	return p;
}

struct ScoreCase {
	double rangeDeg;
	double noise;
	bool twoAxes;
};

// A: the chest, walking forward and yawing; B: the head on a ball joint at
// `centre` (A frame), `inB` from B's cluster, nodding and turning.
double scoreError(const ScoreCase &c, uint64_t seed, solve::CentreOfRotation *out)
{
	std::mt19937_64 rng(seed);
	const Vec3 centreInA(0.01, 0.21, 0.1), centreInB(-0.005, -0.33, 0.012);
	std::vector<solve::RigidPose> a, b;
	const double range = c.rangeDeg * M_PI / 180.0;
	for (int i = 0; i < 300; ++i) {
		const double t = i / 100.0;
		const Quat ra = glm::angleAxis(0.3 * std::sin(0.7 * t), Vec3(0, 1, 0)) *
				glm::angleAxis(0.1 * std::sin(1.3 * t), Vec3(1, 0, 0));
		const Vec3 ta(0.2 * t, 1.35 + 0.02 * std::sin(5.0 * t), 0.1 * std::cos(t));
		// Nod (x) in the first half, turn (y) in the second, both times a
		// bit of roll; incommensurate frequencies.
		const double nod = range * std::sin(2.1 * t) * (c.twoAxes ? (t < 1.5 ? 1.0 : 0.3) : 1.0);
		const double turn = c.twoAxes ? range * std::sin(1.7 * t + 0.5) * (t < 1.5 ? 0.3 : 1.0) : 0.0;
		const Quat rel = glm::angleAxis(turn, Vec3(0, 1, 0)) * glm::angleAxis(nod, Vec3(1, 0, 0));
		const Quat rb = ra * rel;
		const Vec3 centreWorld = ra * centreInA + ta;
		const Vec3 tb = centreWorld - rb * centreInB;
		a.push_back(noisyClusterPose(ra, ta, c.noise, rng));
		b.push_back(noisyClusterPose(rb, tb, c.noise, rng));
	}
	auto s = solve::scoreCentre(a, b);
	if (!s)
		return -1.0;
	if (out)
		*out = *s;
	return std::max(glm::length(s->inA - centreInA), glm::length(s->inB - centreInB));
}

} // namespace

TEST(Score, FindsTheBallJointOfTwoMovingClusters)
{
	solve::CentreOfRotation c;
	// Exact data: exact centre.
	EXPECT_LT(scoreError({30.0, 0.0, true}, 1, &c), 1e-6);
	EXPECT_NEAR(c.rms, 0.0, 1e-6);
	EXPECT_GT(c.rangeDegrees, 20.0);
	// 2 mm marker noise on a 7-12 cm triangle (cluster rotations about 2 deg
	// off, 1 cm at the neck): a 45-degree nod and turn locates the centre
	// within 2 cm over several seeds, and sigma says about how far: the
	// error is within 3.5 sigma (the worst seeds reach 3: the calibration
	// takes 2 sigma as its uncertainty).
	for (uint64_t seed = 1; seed <= 5; ++seed) {
		const double e = scoreError({45.0, 0.002, true}, seed, &c);
		std::printf("seed %d: error %.1f mm, sigma %.1f mm, range %.0f deg\n", static_cast<int>(seed), e * 1e3,
			    c.sigma * 1e3, c.rangeDegrees);
		EXPECT_GE(e, 0.0);
		EXPECT_LT(e, 0.02) << seed;
		EXPECT_GT(c.sigma, 0.0);
		EXPECT_LT(e, 3.5 * c.sigma) << seed;
	}
}

TEST(Score, SmallOrOneAxisMotionIsFlaggedNotTrusted)
{
	solve::CentreOfRotation c;
	// One axis only: the centre is free along it (singular or a large sigma).
	const double e = scoreError({30.0, 0.0, false}, 3, &c);
	EXPECT_TRUE(e < 0.0 || c.sigma > 0.01 || e < 1e-3);
	// A 5-degree wobble with noise: sigma large compared with a full move.
	solve::CentreOfRotation full;
	scoreError({45.0, 0.002, true}, 4, &full);
	const double small = scoreError({5.0, 0.002, true}, 4, &c);
	ASSERT_GE(small, 0.0);
	EXPECT_GT(c.sigma, 2.0 * full.sigma);
	EXPECT_LT(c.rangeDegrees, 10.0);
	// Too few frames or no relative rotation: nothing.
	std::vector<solve::RigidPose> a(5), b(5);
	EXPECT_FALSE(solve::scoreCentre(a, b).has_value());
	std::vector<solve::RigidPose> a2(50), b2(50);
	EXPECT_FALSE(solve::scoreCentre(a2, b2).has_value());
}

TEST(Score, RejectsNonFiniteInput)
{
	std::vector<solve::RigidPose> a(30), b(30);
	for (int i = 0; i < 30; ++i)
		b[i].rotation = glm::angleAxis(0.02 * i, glm::normalize(Vec3(1, 1, 0)));
	a[7].position.x = NAN;
	EXPECT_FALSE(solve::scoreCentre(a, b).has_value());
}

TEST(SphereFit, StraightLimbCentreDespiteBentSamples)
{
	// A hip at (0.09, -0.08, 0.03) of a pelvis frame; a foot marker 0.86 m
	// away while the leg is straight, swinging 30 deg forward and back and
	// 30 out; a third of the samples with the knee bent 20-60 deg (the
	// marker up to 15 cm closer), 2 mm noise.
	std::mt19937_64 rng(7);
	std::uniform_real_distribution<double> u(0.0, 1.0);
	std::normal_distribution<double> n(0.0, 0.002);
	const Vec3 hip(0.09, -0.08, 0.03);
	const double r = 0.86;
	std::vector<Vec3> pts;
	for (int i = 0; i < 400; ++i) {
		const double t = i / 100.0;
		const double fwd = (t < 2.0 ? 0.52 * std::sin(3.0 * t) : 0.1 * std::sin(3.0 * t));
		const double out = (t >= 2.0 ? 0.55 * std::abs(std::sin(2.5 * t)) : 0.05);
		Vec3 d = glm::angleAxis(out, Vec3(0, 0, 1)) * glm::angleAxis(-fwd, Vec3(1, 0, 0)) * Vec3(0, -1, 0);
		double reach = r;
		if (u(rng) < 0.33) {
			const double knee = (20.0 + 40.0 * u(rng)) * M_PI / 180.0;
			reach = 2.0 * 0.43 * std::cos(knee / 2.0); // two equal bones
		}
		pts.push_back(hip + reach * d + Vec3(n(rng), n(rng), n(rng)));
	}
	const solve::ShoulderFitOptions o = solve::hipFitOptions();
	auto fit = solve::fitShoulderCentre(pts, hip + Vec3(0.04, 0.05, -0.04), o);
	ASSERT_TRUE(fit.has_value());
	EXPECT_LT(glm::length(fit->centre - hip), 0.015);
	EXPECT_NEAR(fit->radius, r, 0.015);
	// A plain fit of all the samples is pulled off by the bent ones.
	auto plain = solve::fitSphere(pts);
	ASSERT_TRUE(plain.has_value());
	EXPECT_GT(glm::length(plain->centre - hip), glm::length(fit->centre - hip));
	// One arc (forward-back only, in a plane): refused.
	std::vector<Vec3> arc;
	for (int i = 0; i < 200; ++i) {
		const double fwd = 0.5 * std::sin(i / 20.0);
		arc.push_back(hip + r * (glm::angleAxis(-fwd, Vec3(1, 0, 0)) * Vec3(0, -1, 0)));
	}
	EXPECT_FALSE(solve::fitShoulderCentre(arc, hip, o).has_value());
}

namespace {

// A hand-made routine: standing, head, trunk, arms, left leg, right leg,
// squat; each step's own motion only, in world coordinates.
struct Body {
	Vec3 pelvis{0.0, 1.0, 0.0};
	Quat pelvisR{1, 0, 0, 0}, chestR{1, 0, 0, 0}, headR{1, 0, 0, 0};
	Vec3 hand[2], foot[2];
};

solve::CalibrationFrame frameOf(const Body &b, double t)
{
	solve::CalibrationFrame f;
	f.t = t;
	f.hasCluster = {true, true, true};
	f.cluster[0] = {b.pelvis + b.pelvisR * Vec3(0, 0.05, -0.12), b.pelvisR};
	const Vec3 chest = b.pelvis + b.pelvisR * Vec3(0, 0.3, 0);
	f.cluster[1] = {chest + b.chestR * Vec3(0, 0.18, -0.12), b.chestR};
	const Vec3 neck = chest + b.chestR * Vec3(0, 0.25, 0);
	f.cluster[2] = {neck + b.headR * Vec3(0, 0.3, 0), b.headR};
	f.hasMarker = {true, true, true, true};
	for (int s = 0; s < 2; ++s) {
		f.marker[s] = b.hand[s];
		f.marker[2 + s] = b.foot[s];
	}
	return f;
}

Body standing()
{
	Body b;
	b.hand[0] = Vec3(0.2, 0.85, 0.0);
	b.hand[1] = Vec3(-0.2, 0.85, 0.0);
	b.foot[0] = Vec3(0.1, 0.07, 0.07);
	b.foot[1] = Vec3(-0.1, 0.07, 0.07);
	return b;
}

} // namespace

TEST(RoutineSegmenter, FindsEachStepFromItsMotion)
{
	std::vector<solve::CalibrationFrame> frames;
	double t = 0.0;
	const double dt = 0.01;
	auto run = [&](double seconds, const std::function<void(Body &, double)> &pose) {
		for (double s = 0.0; s < seconds; s += dt, t += dt) {
			Body b = standing();
			pose(b, s);
			frames.push_back(frameOf(b, t));
		}
	};
	run(2.0, [](Body &, double) {});
	run(3.0, [](Body &b, double s) {
		const Quat r = glm::angleAxis(0.5 * std::sin(2.0 * s), Vec3(s < 1.5 ? 1 : 0, s < 1.5 ? 0 : 1, 0));
		b.headR = r;
	});
	run(3.0, [](Body &b, double s) {
		b.chestR = glm::angleAxis(0.4 * std::sin(2.0 * s), Vec3(1, 0, 0));
		b.headR = b.chestR;
	});
	run(4.0, [](Body &b, double s) {
		for (int side = 0; side < 2; ++side) {
			const double sx = side ? -1.0 : 1.0;
			const double el = 0.5 * std::sin(3.0 * s) * (0.3 + 0.2 * s);
			b.hand[side] = Vec3(0.0, 1.45, -0.05) + 0.65 * Vec3(sx * std::cos(el), std::sin(el), 0.2 * std::cos(3.0 * s));
		}
	});
	run(3.0, [](Body &b, double s) { b.foot[0] += Vec3(0.0, 0.15 + 0.1 * std::sin(3 * s), 0.3 * std::sin(3 * s)); });
	run(1.0, [](Body &, double) {}); // a pause between the legs
	run(3.0, [](Body &b, double s) { b.foot[1] += Vec3(0.0, 0.15 + 0.1 * std::sin(3 * s), 0.3 * std::sin(3 * s)); });
	run(2.0, [](Body &b, double s) { b.pelvis.y -= 0.35 * std::sin(M_PI * s / 2.0); });
	const solve::RoutineDetection d = solve::detectRoutine(frames);
	using S = solve::RoutineStep;
	auto sec = [&](S s) { return d.steps[static_cast<int>(s)].seconds; };
	EXPECT_GT(sec(S::StandStill), 2.0); // the start and the pause
	EXPECT_GT(sec(S::Head), 2.0);
	EXPECT_GT(sec(S::Trunk), 2.0);
	EXPECT_GT(sec(S::Arms), 3.0);
	EXPECT_GT(sec(S::LeftLeg), 2.5);
	EXPECT_GT(sec(S::RightLeg), 2.5);
	EXPECT_GT(sec(S::Squat), 0.8);
	// In order: the head step before the trunk, the left leg before the right.
	EXPECT_LT(d.steps[static_cast<int>(S::Head)].first, d.steps[static_cast<int>(S::Trunk)].first);
	EXPECT_LT(d.steps[static_cast<int>(S::LeftLeg)].last, d.steps[static_cast<int>(S::RightLeg)].first);
	EXPECT_GT(d.steps[static_cast<int>(S::Head)].range, 20.0);
	EXPECT_GT(d.steps[static_cast<int>(S::Squat)].range, 0.3);
	// No frame of the squat is called a leg step, and no head frame a trunk one.
	for (size_t i = 0; i < frames.size(); ++i) {
		if (frames[i].t > 19.0 + 0.2 && frames[i].t < 21.0 - 0.2) {
			EXPECT_NE(d.label[i], static_cast<int>(S::LeftLeg));
		}
	}
	// A take that skips the arms and the legs: those steps are not seen.
	std::vector<solve::CalibrationFrame> part(frames.begin(), frames.begin() + 800);
	const solve::RoutineDetection p = solve::detectRoutine(part);
	EXPECT_EQ(p.steps[static_cast<int>(S::Arms)].frames, 0);
	EXPECT_EQ(p.steps[static_cast<int>(S::LeftLeg)].frames, 0);
	EXPECT_EQ(p.steps[static_cast<int>(S::Squat)].frames, 0);
	EXPECT_GT(p.steps[static_cast<int>(S::Head)].frames, 200);
}

namespace {

// doppel-fake's routine performer (a different author's model of the
// routine) on a synthetic body of the tuning half with a drawn placement,
// 1 mm noise, 100 Hz; the calibration report of what it did.
solve::CalibrationReport routineReport(const std::string &variant, uint64_t seed, double *trueStature = nullptr)
{
	const solve::MarkerSet set = io::loadMarkerSet("data/markersets/booth13.json");
	const fake::Body body = fake::syntheticBody(seed);
	const solve::MarkerSet worn = fake::wornMarkerSet(set, fake::drawPlacement(body.skeleton, set, seed));
	fake::RoutineTake take(body.skeleton, fake::parseRoutineVariant(variant), seed, nullptr, 100.0);
	fake::SynthOptions so;
	so.noiseMm = 1.0;
	so.seed = seed;
	fake::MarkerSynth synth(worn, so);
	solve::PerformerCalibrator cal(set);
	for (int i = 0; i < take.frameCount(); ++i)
		cal.add(synth.frame(model::forwardKinematics(take.skeleton(), take.posture(i)), i, i * take.frameTime()));
	solve::CalibrationReport rep;
	cal.calibrate(&rep);
	if (trueStature)
		*trueStature = body.stature;
	return rep;
}

const solve::StepReport &stepOf(const solve::CalibrationReport &r, solve::RoutineStep s)
{
	return r.steps[static_cast<int>(s)];
}

} // namespace

TEST(RoutineCalibration, FullRoutineUsesEveryMeasuringStep)
{
	using S = solve::RoutineStep;
	for (uint64_t seed : {11u, 12u}) {
		double h = 0.0;
		const solve::CalibrationReport r = routineReport("full", seed, &h);
		for (S s : {S::StandStill, S::Head, S::Trunk, S::Arms, S::LeftLeg, S::RightLeg, S::Squat})
			EXPECT_TRUE(stepOf(r, s).seen) << solve::routineStep(s).name << " seed " << seed;
		for (S s : {S::StandStill, S::Head, S::Trunk, S::Arms, S::LeftLeg, S::RightLeg})
			EXPECT_TRUE(stepOf(r, s).used) << solve::routineStep(s).name << ": " << stepOf(r, s).note;
		EXPECT_FALSE(r.quickStart);
		EXPECT_TRUE(r.neckMeasured) << r.summary();
		EXPECT_TRUE(r.shoulderFitted[0] && r.shoulderFitted[1]) << r.summary();
		EXPECT_EQ(r.hip[0].source, solve::EstimateSource::Combined);
		EXPECT_EQ(r.statureEstimate.source, solve::EstimateSource::Measured);
		// Within issue 12's 1.5 %.
		EXPECT_NEAR(r.statureEstimate.value, h, 0.015 * h) << r.summary();
		// The squat is seen but cannot measure (no marker on the shins).
		EXPECT_FALSE(stepOf(r, S::Squat).used);
		EXPECT_FALSE(stepOf(r, S::Squat).note.empty());
	}
}

TEST(RoutineCalibration, SkippedAndQuickStepsAreReportedMissed)
{
	using S = solve::RoutineStep;
	const solve::CalibrationReport quick = routineReport("quick", 13);
	EXPECT_TRUE(quick.quickStart);
	EXPECT_TRUE(stepOf(quick, S::StandStill).used);
	for (S s : {S::Head, S::Arms, S::LeftLeg, S::RightLeg, S::Squat}) {
		EXPECT_FALSE(stepOf(quick, s).used) << solve::routineStep(s).name;
		EXPECT_EQ(stepOf(quick, s).note, "not seen") << solve::routineStep(s).name;
	}
	EXPECT_GE(quick.missed().size(), 5u);
	EXPECT_FALSE(quick.neckMeasured);
	EXPECT_EQ(quick.shoulder[0].source, solve::EstimateSource::Combined); // from the standing neck + prior

	const solve::CalibrationReport noArms = routineReport("skip=arms", 14);
	EXPECT_FALSE(stepOf(noArms, S::Arms).seen);
	EXPECT_FALSE(stepOf(noArms, S::Arms).used);
	EXPECT_FALSE(noArms.shoulderFitted[0] || noArms.shoulderFitted[1]);
	EXPECT_TRUE(stepOf(noArms, S::Head).used);
	EXPECT_TRUE(stepOf(noArms, S::LeftLeg).used);

	const solve::CalibrationReport noLeft = routineReport("skip=left-leg", 15);
	EXPECT_FALSE(stepOf(noLeft, S::LeftLeg).used);
	EXPECT_TRUE(stepOf(noLeft, S::RightLeg).used);
	EXPECT_EQ(noLeft.hip[0].source, solve::EstimateSource::Combined);
	bool listed = false;
	for (const std::string &m : noLeft.missed())
		listed = listed || m.rfind("left-leg", 0) == 0;
	EXPECT_TRUE(listed);
}
