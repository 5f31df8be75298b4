// Tests of the avatar control library (host/src/control): the tracking
// controllers' step response, the integrator's rate independence, the
// balance state, the reaction database search, the Fig. 7 weights and the
// coordinator's reaction sequence. Reaction clips here are test fixtures
// made from CMU clips (data/motions/cmu), not the product's database.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <tuple>
#include <random>

#include "control/balance.hpp"
#include "control/coordinator.hpp"
#include "control/input_buffer.hpp"
#include "control/library_files.hpp"
#include "control/opponent.hpp"
#include "control/reaction_db.hpp"
#include "control/reaction_weights.hpp"
#include "control/tracking.hpp"
#include "fake/scripted_performer.hpp"
#include "io/input_error.hpp"
#include "model/rotvec.hpp"
#include "solve/two_bone_ik.hpp"

#ifndef DOPPEL_DATA_DIR
#define DOPPEL_DATA_DIR "data"
#endif

using namespace doppel;
using namespace doppel::control;
using model::Posture;
using model::Vec3;

namespace {

std::string data(const std::string &rel) { return std::string(DOPPEL_DATA_DIR) + "/" + rel; }

const MotionClip &cmuClip(const std::string &name)
{
	static std::map<std::string, MotionClip> cache;
	auto it = cache.find(name);
	if (it == cache.end())
		it = cache.emplace(name, loadMappedClip(data("motions/cmu/" + name + ".bvh"), data("jointmaps/cmu.json")))
			     .first;
	return it->second;
}

double maxJointError(const Posture &a, const Posture &b)
{
	double e = 0.0;
	for (int j = 0; j < model::kJointCount; ++j)
		e = std::max(e, model::rotvecAngle(model::rotvecCompose(a.joints[j], -b.joints[j])));
	return e;
}

} // namespace

// Eq. 2 on one joint: a 0.5 rad step. Figures of the 100 Hz integrator
// (continuous time: 56 / 130 / 220 ms).
TEST(ControlTracking, StepResponse)
{
	CharacterState s;
	Target t;
	t.posture.joints[model::jointOfSegment(model::kLForearm)] = Vec3(0.0, 0.0, 0.5);
	Gains g;
	double t50 = -1, t90 = -1, t99 = -1, peak = 0.0;
	const double dt = 0.01;
	for (int i = 1; i <= 100; ++i) {
		integrate(s, trackingAcceleration(s, t, g), dt);
		const double q = s.posture.joints[model::jointOfSegment(model::kLForearm)].z / 0.5;
		peak = std::max(peak, q);
		if (t50 < 0 && q >= 0.5)
			t50 = i * dt;
		if (t90 < 0 && q >= 0.9)
			t90 = i * dt;
		if (t99 < 0 && q >= 0.99)
			t99 = i * dt;
	}
	RecordProperty("t50_ms", std::to_string(t50 * 1e3));
	RecordProperty("t90_ms", std::to_string(t90 * 1e3));
	RecordProperty("t99_ms", std::to_string(t99 * 1e3));
	std::printf("step response at 100 Hz: 50 %% %.0f ms, 90 %% %.0f ms, 99 %% %.0f ms, overshoot %.2f %%\n",
		    t50 * 1e3, t90 * 1e3, t99 * 1e3, (peak - 1.0) * 100.0);
	// Semi-implicit Euler at 100 Hz lags the continuous response a little
	// (measured: 50, 140, 260 ms).
	EXPECT_NEAR(t50, 0.05, 0.011);
	EXPECT_NEAR(t90, 0.14, 0.011);
	EXPECT_NEAR(t99, 0.26, 0.011);
	EXPECT_LT(peak, 1.02); // critically damped: (almost) no overshoot
}

// A target turning at constant rate is followed without lag (eq. 2 feeds
// the target velocity forward), the root position likewise (eq. 3).
TEST(ControlTracking, RampWithoutLag)
{
	CharacterState s;
	Gains g;
	const double w = 1.0, dt = 0.01;
	for (int i = 1; i <= 200; ++i) {
		Target t;
		t.posture.joints[3] = Vec3(0.0, w * i * dt, 0.0);
		t.velocity.joints[3] = Vec3(0.0, w, 0.0);
		t.posture.rootPosition = Vec3(0.5 * i * dt, 1.0, 0.0);
		t.velocity.rootPosition = Vec3(0.5, 0.0, 0.0);
		integrate(s, trackingAcceleration(s, t, g), dt);
	}
	EXPECT_NEAR(s.posture.joints[3].y, 2.0, 0.01);
	EXPECT_NEAR(s.posture.rootPosition.x, 1.0, 0.005);
}

// Per-part blending: a zero weight leaves the part's joints to drift; the
// root follows the lower body's weight.
TEST(ControlTracking, BlendByPart)
{
	Posture in, sys;
	for (int j = 0; j < model::kJointCount; ++j) {
		in.joints[j] = Vec3(1.0, 0.0, 0.0);
		sys.joints[j] = Vec3(0.0, 1.0, 0.0);
	}
	in.rootPosition = Vec3(1.0);
	PartWeights wi{1.0, 0.0, 0.5, 0.0, 0.0}, ws{0.0, 1.0, 0.5, 0.0, 0.0};
	Posture a = blendAccelerations(in, wi, sys, ws);
	EXPECT_EQ(a.rootPosition, Vec3(1.0));
	EXPECT_EQ(a.joints[model::jointOfSegment(model::kLThigh)], Vec3(1.0, 0.0, 0.0));
	EXPECT_EQ(a.joints[model::jointOfSegment(model::kChest)], Vec3(0.0, 1.0, 0.0));
	EXPECT_EQ(a.joints[model::jointOfSegment(model::kLHand)], Vec3(0.5, 0.5, 0.0));
	EXPECT_EQ(a.joints[model::jointOfSegment(model::kRHand)], Vec3(0.0));
	EXPECT_EQ(a.joints[model::jointOfSegment(model::kHead)], Vec3(0.0));
}

// Input frames: interpolated between frames, held (zero velocity) after.
TEST(ControlInput, InterpolateAndHold)
{
	InputBuffer b;
	Posture p0, p1;
	p1.rootPosition = Vec3(1.0, 0.0, 0.0);
	p1.joints[0] = Vec3(0.0, 0.0, 0.4);
	b.push(0.0, p0);
	b.push(0.1, p1);
	Target mid = b.sample(0.05);
	EXPECT_NEAR(mid.posture.rootPosition.x, 0.5, 1e-12);
	EXPECT_NEAR(mid.posture.joints[0].z, 0.2, 1e-9);
	EXPECT_NEAR(mid.velocity.rootPosition.x, 10.0, 1e-9);
	Target after = b.sample(0.5);
	EXPECT_EQ(after.posture.rootPosition.x, 1.0);
	EXPECT_EQ(after.velocity.rootPosition.x, 0.0);
}

// The same smooth motion delivered at 30 Hz (irregular) and at 120 Hz
// gives nearly the same avatar: the controller's step does not depend on
// the input rate.
TEST(ControlInput, RateIndependent)
{
	fake::ScriptedPerformer perf(fake::Script::kPunches, {});
	MotionLibrary lib;
	auto run = [&](std::function<double(int)> time, int frames) {
		AvatarController c(perf.skeleton(), lib);
		InputBuffer b;
		b.push(time(0), perf.posture(time(0)));
		c.reset(0.0, b.sample(0.0));
		int next = 1;
		while (c.nextTime() < 3.0) {
			const double t = c.nextTime();
			while (next < frames && time(next) <= t + 0.05) { // ~50 ms latency buffer
				b.push(time(next), perf.posture(time(next)));
				++next;
			}
			c.step(b.sample(t));
		}
		return c.status().state.posture;
	};
	const Posture a = run([](int i) { return i / 120.0; }, 400);
	const Posture b = run([](int i) { return i / 30.0 + (i % 3 == 1 ? 0.007 : 0.0); }, 100);
	const double err = maxJointError(a, b);
	std::printf("30 Hz irregular vs 120 Hz input: largest joint difference %.2f deg\n", err * 180.0 / M_PI);
	EXPECT_LT(err, 3.0 * M_PI / 180.0);
}

TEST(ControlBalance, HullAndInside)
{
	struct Case {
		const char *legend;
		Point2 p;
		bool inside;
	} cases[] = {{"centre", {0.5, 0.5}, true},     {"corner", {1.0, 1.0}, true},
		     {"outside x", {1.1, 0.5}, false}, {"outside z", {0.5, -0.01}, false},
		     {"edge", {0.0, 0.3}, true}};
	std::vector<Point2> pts{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.2, 0.7}, {1, 1}};
	auto hull = convexHull(pts);
	ASSERT_EQ(hull.size(), 4u);
	for (const Case &c : cases)
		EXPECT_EQ(insideConvex(hull, c.p), c.inside) << c.legend;
	EXPECT_FALSE(insideConvex(convexHull({{0, 0}, {1, 1}}), {0.5, 0.5}));
}

// Eq. 4 with the body's leg length; standing still, the XcoM is the CoM and
// lies inside the feet's polygon; moving, it leads the CoM by sqrt(l/g) v.
TEST(ControlBalance, XcomEq4)
{
	fake::ScriptedPerformer perf(fake::Script::kIdle, {});
	const auto &skel = perf.skeleton();
	BalanceTracker tr(skel);
	Posture m = perf.posture(0.0);
	const double l = legLength(skel);
	// Hip joint over the soles of a 1.70 m CMU-mean body (long CMU legs).
	EXPECT_GT(l, 0.85);
	EXPECT_LT(l, 1.05);
	auto s0 = tr.update(model::forwardKinematics(skel, m), 0.01);
	EXPECT_TRUE(s0.inside);
	EXPECT_NEAR(glm::length(s0.xcom - s0.com), 0.0, 1e-12);
	m.rootPosition += Vec3(0.01, 0.0, 0.0); // 1 m/s to the left
	auto s1 = tr.update(model::forwardKinematics(skel, m), 0.01);
	EXPECT_NEAR(s1.xcom.x - s1.com.x, std::sqrt(l / 9.81) * 1.0, 1e-9);
	EXPECT_NEAR(s1.comVelocity.x, 1.0, 1e-9);
	// The key's XcoM (heading frame, x = left) points left.
	EXPECT_GT(s1.key[0], 0.2f);
}

// Eq. 5 scan against brute force on keys computed from CMU clips at many
// times, plus random perturbations.
TEST(ControlReactionDb, SearchMatchesBruteForce)
{
	std::vector<BalanceKey> keys;
	for (const char *name : {"16_47", "09_01", "13_18", "140_03"}) {
		auto bal = clipBalance(cmuClip(name));
		for (size_t i = 5; i < bal.size(); i += 7)
			keys.push_back(bal[i].key);
	}
	ASSERT_GT(keys.size(), 200u);
	ReactionIndex idx;
	for (const auto &k : keys)
		idx.add(k);
	std::mt19937_64 rng(7);
	std::normal_distribution<float> n(0.0f, 0.1f);
	for (int q = 0; q < 200; ++q) {
		BalanceKey query = keys[rng() % keys.size()];
		for (float &v : query)
			v += n(rng);
		int brute = 0;
		for (size_t i = 1; i < keys.size(); ++i)
			if (keyDistance(keys[i], query) < keyDistance(keys[static_cast<size_t>(brute)], query))
				brute = static_cast<int>(i);
		const int got = idx.nearest(query);
		EXPECT_NEAR(keyDistance(keys[static_cast<size_t>(got)], query),
			    keyDistance(keys[static_cast<size_t>(brute)], query), 1e-4f);
	}
	// Exact keys find themselves; a filter excludes.
	EXPECT_EQ(idx.nearest(keys[17]), 17);
	std::vector<bool> allowed(keys.size(), true);
	allowed[17] = false;
	EXPECT_NE(idx.nearest(keys[17], allowed), 17);
	EXPECT_EQ(idx.nearest(keys[0], std::vector<bool>(keys.size(), false)), -1);
}

// Keytimes from the motion: a clip that stands, is pushed and steps (a CMU
// walk start stands in for it) gets phase 2 at the first lift-off.
TEST(ControlReactionDb, KeytimesFromMotion)
{
	ReactionClip rc;
	rc.motion = cmuClip("16_47");
	rc.outcome = Outcome::kStep;
	analyzeReaction(rc, 0.1);
	const Keytimes &k = rc.keytimes;
	EXPECT_GE(k.key, 0.1);
	EXPECT_LE(k.key, 0.3 + 1e-9);
	EXPECT_GE(k.phase2, k.key);
	EXPECT_LE(k.phase2, k.phase3);
	EXPECT_LE(k.phase3, k.end);
	EXPECT_THROW(analyzeReaction(rc, 100.0), std::invalid_argument);
	// A fall (the get-up played backwards: standing, then down to the
	// floor) has its passive phase where the pelvis has dropped.
	ReactionClip fall;
	fall.motion = cmuClip("140_03");
	std::reverse(fall.motion.frames.begin(), fall.motion.frames.end());
	fall.outcome = Outcome::kFall;
	analyzeReaction(fall, 0.05);
	const double drop = fall.motion.posture(fall.keytimes.phase3).rootPosition.y;
	const double stand = fall.motion.posture(0.05).rootPosition.y;
	EXPECT_NEAR(drop / stand, 0.75, 0.03);
}

TEST(ControlWeights, Fig7Curves)
{
	WeightOptions o; // wLow 0.1, aDuration 0.8, blend 0.3
	struct Case {
		const char *legend;
		ReactionType type;
		double t, input, reactive;
	} cases[] = {
		{"a at impact", ReactionType::kA, 0.0, 0.1, 0.0},
		{"a halfway", ReactionType::kA, 0.4, 0.55, 0.0},
		{"a done", ReactionType::kA, 0.8, 1.0, 0.0},
		{"b start", ReactionType::kB, 0.0, 0.1, 0.0},
		{"b reactive up", ReactionType::kB, 0.3, 0.1, 1.0},
		{"b before blend", ReactionType::kB, 1.7, 0.1, 1.0},
		{"b blending", ReactionType::kB, 1.85, 0.55, 0.5},
		{"b recovered", ReactionType::kB, 2.0, 1.0, 0.0},
		{"c phase 2", ReactionType::kC, 1.0, 0.1, 1.0},
		{"c blending", ReactionType::kC, 1.85, 0.05, 1.0},
		{"c passive", ReactionType::kC, 2.5, 0.0, 1.0},
	};
	for (const Case &c : cases) {
		WeightPair w = reactionWeights(c.type, o, c.t, 0.0, 2.0, 3.0);
		EXPECT_NEAR(w.input, c.input, 1e-9) << c.legend;
		EXPECT_NEAR(w.reactive, c.reactive, 1e-9) << c.legend;
	}
	WeightPair tr = transitionWeights(o, 4.85, 5.0);
	EXPECT_NEAR(tr.input, 0.5, 1e-9);
	EXPECT_NEAR(tr.reactive, 0.5, 1e-9);
	// Eq. 6.
	EXPECT_EQ(eq6(0.8, 2.0, 1.5), 0.8);
	EXPECT_NEAR(eq6(0.8, 0.75, 1.5), 0.4, 1e-12);
	EXPECT_EQ(eq6(0.8, 0.0, 1.5), 0.0);
}

namespace {

// An avatar standing (idle performer) with a library; hits applied at 1 s.
struct HitRun {
	std::vector<AvatarStatus> log;
	std::vector<Posture> input;
};

// @body: the performer whose skeleton the avatar has (and whose idle
// posture is the input unless @input says otherwise).
HitRun runHit(const MotionLibrary &lib, const Impact &hit, double seconds,
	      std::function<Posture(double)> input = nullptr, ControllerOptions opt = {},
	      const fake::ScriptOptions &body = {})
{
	fake::ScriptedPerformer perf(fake::Script::kIdle, body);
	if (!input)
		input = [&](double t) { return perf.posture(t); };
	AvatarController c(perf.skeleton(), lib, opt);
	Target t0;
	t0.posture = input(0.0);
	c.reset(0.0, t0);
	HitRun r;
	bool hitDone = false;
	Posture prev = t0.posture;
	while (c.nextTime() < seconds) {
		const double t = c.nextTime();
		if (!hitDone && t >= hit.t) {
			c.impact(hit);
			hitDone = true;
		}
		Target in;
		in.posture = input(t);
		in.velocity = model::postureVelocity(prev, in.posture, c.dt());
		prev = in.posture;
		r.log.push_back(c.step(in));
		r.input.push_back(in.posture);
	}
	return r;
}

MotionLibrary fallLibrary()
{
	MotionLibrary lib;
	// The get-up's rising part played backwards: standing, then down.
	ReactionClip fall;
	fall.motion = cmuClip("140_03");
	auto [from, to] = standUpSpan(fall.motion);
	auto &f = fall.motion.frames;
	const double ft = fall.motion.frameTime;
	f = std::vector<Posture>(f.begin() + static_cast<long>(from / ft), f.begin() + static_cast<long>(to / ft) + 1);
	std::reverse(f.begin(), f.end());
	fall.motion.name = "test_fall";
	fall.outcome = Outcome::kFall;
	analyzeReaction(fall, 0.05);
	lib.addReaction(fall);
	lib.setStandUp(cmuClip("140_03"));
	return lib;
}

} // namespace

// A small hit: type (a) only, the feet stay where they stood, and the
// avatar is back on the input afterwards.
TEST(ControlCoordinator, SmallImpactTypeA)
{
	MotionLibrary lib = fallLibrary();
	Impact hit{1.0, model::kChest, Vec3(0.0, 0.0, -1.0), 8.0};
	HitRun r = runHit(lib, hit, 3.0);
	bool sawA = false;
	Vec3 foot0 = r.log[95].pose.position[model::kLFoot];
	double slide = 0.0;
	for (const auto &s : r.log) {
		EXPECT_NE(s.type, ReactionType::kC);
		EXPECT_NE(s.type, ReactionType::kB);
		sawA |= s.type == ReactionType::kA;
		if (s.t > 0.95 && s.t < 2.0)
			slide = std::max(slide, glm::length(s.pose.position[model::kLFoot] - foot0));
	}
	EXPECT_TRUE(sawA);
	EXPECT_LT(slide, 0.005); // the locked foot does not slide
	EXPECT_LT(maxJointError(r.log.back().state.posture, r.input.back()), 2.0 * M_PI / 180.0);
}

// A large hit with only falls in the database: balance lost, type (c), the
// three phases, the stand-up, then tracking again within 5 degrees.
TEST(ControlCoordinator, LargeImpactFallsAndStandsUp)
{
	MotionLibrary lib = fallLibrary();
	Impact hit{1.0, model::kChest, Vec3(0.0, 0.0, -1.0), 60.0};
	HitRun r = runHit(lib, hit, 16.0);
	std::vector<Phase> seen;
	double lowest = 10.0;
	double backAt = -1.0;
	for (const auto &s : r.log) {
		if (seen.empty() || seen.back() != s.phase)
			seen.push_back(s.phase);
		lowest = std::min(lowest, s.pose.position[model::kPelvis].y);
		if (s.type == ReactionType::kC && s.phase != Phase::kTransition) {
			EXPECT_EQ(s.clip, 0);
		}
		if (backAt < 0 && s.t > 2.0 && s.phase == Phase::kNone)
			backAt = s.t;
	}
	std::vector<Phase> want{Phase::kNone, Phase::k1, Phase::k2, Phase::k3, Phase::kTransition, Phase::kNone};
	EXPECT_EQ(seen, want);
	EXPECT_LT(lowest, 0.4); // it went down
	ASSERT_GT(backAt, 0.0);
	EXPECT_LT(backAt, 15.0);
	size_t later = 0;
	while (later + 1 < r.log.size() && r.log[later].t < backAt + 1.0)
		++later;
	const double err = maxJointError(r.log[later].state.posture, r.input[later]);
	std::printf("fall: back to tracking at %.2f s; 1 s later the largest joint error is %.2f deg\n", backAt,
		    err * 180.0 / M_PI);
	EXPECT_LT(err, 5.0 * M_PI / 180.0);
}

// Determinism: the same input and hits give bit-identical states.
TEST(ControlCoordinator, Deterministic)
{
	MotionLibrary lib = fallLibrary();
	Impact hit{0.5, model::kHead, Vec3(1.0, 0.0, 0.3), 40.0};
	HitRun a = runHit(lib, hit, 3.0), b = runHit(lib, hit, 3.0);
	ASSERT_EQ(a.log.size(), b.log.size());
	for (size_t i = 0; i < a.log.size(); ++i)
		ASSERT_EQ(0, std::memcmp(&a.log[i].state, &b.log[i].state, sizeof(CharacterState))) << i;
}

// The opponent approaches, attacks with windows of the boxing clip and
// lands hits on a standing avatar; its choices follow the seed.
TEST(ControlOpponent, ApproachesAndHits)
{
	const MotionClip &box = cmuClip("13_18");
	auto attacks = findAttacks(box, 3.0);
	EXPECT_GE(attacks.size(), 3u);
	fake::ScriptedPerformer perf(fake::Script::kIdle, {});
	auto walker = loadWalkMotion(data("motions/cmu"), data("jointmaps/cmu.json"), box.skeleton);
	auto run = [&](uint64_t seed) {
		OpponentOptions o;
		o.seed = seed;
		Opponent opp(box, box.skeleton, o, walker.get());
		std::vector<int> chosen;
		int hits = 0;
		double closest = 10.0;
		for (int i = 1; i <= 1500; ++i) {
			const double t = i * 0.01;
			auto pose = model::forwardKinematics(perf.skeleton(), perf.posture(t));
			auto h = opp.step(t, 0.01, perf.skeleton(), pose);
			hits += h ? 1 : 0;
			if (h) {
				EXPECT_GT(h->impulse, 0.0);
				EXPECT_NEAR(glm::length(h->direction), 1.0, 1e-9);
			}
			if (opp.attack() >= 0 && (chosen.empty() || chosen.back() != opp.attack()))
				chosen.push_back(opp.attack());
			const Vec3 d = opp.pose().position[model::kPelvis] - pose.position[model::kPelvis];
			closest = std::min(closest, std::hypot(d.x, d.z));
		}
		return std::make_tuple(chosen, hits, closest);
	};
	auto [c1, h1, d1] = run(1);
	auto [c2, h2, d2] = run(1);
	auto [c3, h3, d3] = run(99);
	std::printf("opponent: %zu attacks, %d hits, closest %.2f m\n", c1.size(), h1, d1);
	EXPECT_EQ(c1, c2);
	EXPECT_EQ(h1, h2);
	EXPECT_NE(c1, c3);
	EXPECT_LT(d1, 0.9);
	EXPECT_GE(c1.size(), 4u);
	EXPECT_GE(h1 + h3, 1);
}

// HITS.jsonl: good lines parse, bad ones give one-line errors naming the
// line and field.
TEST(ControlFiles, HitsFile)
{
	struct Case {
		const char *legend;
		const char *text;
		const char *error; // substring, nullptr = valid
	} cases[] = {
		{"good", "{\"t\":1,\"segment\":\"chest\",\"direction\":[0,0,-1],\"impulse\":20}\n", nullptr},
		{"bad segment", "{\"t\":1,\"segment\":\"chst\",\"direction\":[0,0,-1],\"impulse\":20}\n", ":1: segment:"},
		{"zero direction", "{\"t\":1,\"segment\":\"chest\",\"direction\":[0,0,0],\"impulse\":20}\n", "direction"},
		{"negative impulse", "{\"t\":1,\"segment\":\"head\",\"direction\":[1,0,0],\"impulse\":-2}\n", "impulse"},
		{"missing t", "{\"segment\":\"head\",\"direction\":[1,0,0],\"impulse\":2}\n", ": t:"},
		{"unknown key", "{\"t\":1,\"segment\":\"head\",\"direction\":[1,0,0],\"impulse\":2,\"x\":1}\n", "x: unknown"},
		{"backwards", "{\"t\":2,\"segment\":\"head\",\"direction\":[1,0,0],\"impulse\":2}\n"
			      "{\"t\":1,\"segment\":\"head\",\"direction\":[1,0,0],\"impulse\":2}\n", ":2: t:"},
		{"not json", "hello\n", ":1: JSON"},
	};
	const std::string path = ::testing::TempDir() + "/control_hits_test.jsonl";
	for (const Case &c : cases) {
		{
			std::ofstream f(path);
			f << c.text;
		}
		if (!c.error) {
			auto hits = loadHits(path);
			ASSERT_EQ(hits.size(), 1u) << c.legend;
			EXPECT_EQ(hits[0].segment, model::kChest);
			continue;
		}
		try {
			loadHits(path);
			ADD_FAILURE() << c.legend << ": no error";
		} catch (const io::InputError &e) {
			EXPECT_NE(std::string(e.what()).find(c.error), std::string::npos) << c.legend << ": " << e.what();
			EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << c.legend;
		}
	}
}

namespace {

// The product's reaction database (data/motions/reactions, generated by
// physics' ragdoll: other bodies, 60 Hz) and the full stand-up clip.
// @sizes: which of the generated sizes to load ("s", "m", "l").
MotionLibrary *loadProductLibrary(std::vector<const char *> sizes)
{
	auto *l = new MotionLibrary;
	std::vector<std::string> names;
	for (const char *seg : {"chest", "pelvis", "head"})
		for (int a = 0; a < 360; a += 45)
			for (const char *size : sizes) {
				char b[64];
				std::snprintf(b, sizeof b, "%s_a%03d_%s", seg, a, size);
				names.push_back(b);
			}
	for (const auto &n : names)
		l->addReaction(loadReactionClip(data("motions/reactions/" + n + ".bvh")));
	l->setStandUp(cmuClip("140_03"));
	return l;
}

const MotionLibrary &productLibrary()
{
	static MotionLibrary *lib = loadProductLibrary({"s", "m", "l"});
	return *lib;
}

// An idle performer of another build than the clips' bodies.
fake::ScriptOptions tallBody()
{
	fake::ScriptOptions o;
	o.body.stature = 1.82;
	o.body.legScale = 1.04;
	o.body.mass = 80.0;
	return o;
}

} // namespace

// Acceptance (issue 11): impacts of three sizes from 8 directions on the
// chest and the pelvis. Small (15 N s) gives type (a) only; large (110 N s)
// gives type (c), a fall, the stand-up, then tracking again, and 1 s after
// that every joint is within 5 degrees of the input.
namespace {

// Chest and pelvis hits of 15, 45 and 110 N s (on 80 kg; scaled by the
// mass of @body, so a size is a velocity change) from 8 directions on @lib.
// Asserts: small gives (a) only (when @checkSmall); after every reaction, 1 s after tracking
// resumed, every joint is within 5 degrees of the input. Returns how many
// of the 16 large hits fell (type (c), down, stood up).
int eightDirections(const MotionLibrary &lib, const char *label, bool checkSmall,
		    const fake::ScriptOptions &body = tallBody())
{
	fake::ScriptedPerformer perf(fake::Script::kIdle, body);
	auto input = [&](double t) { return perf.posture(t); };
	double worst = 0.0;
	int counts[3][4] = {};
	int largeFalls = 0;
	std::string misses, table;
	for (int seg : {model::kChest, model::kPelvis})
		for (int a = 0; a < 360; a += 45)
			for (int size = 0; size < 3; ++size) {
				// Sizes as velocity changes: 15, 45, 110 N s on 80 kg, scaled
				// by the body's mass.
				const double m = body.body.mass / 80.0;
				const double J[3] = {15.0 * m, 45.0 * m, 110.0 * m};
				const Vec3 dir(std::sin(a * M_PI / 180.0), 0.0, std::cos(a * M_PI / 180.0));
				ControllerOptions opt;
				HitRun r = runHit(lib, Impact{1.0, seg, dir, J[size]}, 12.0, input, opt, body);
				bool a_ = false, b_ = false, c_ = false, stood = false;
				std::string chosen = "none";
				for (const auto &s : r.log)
					if (s.clip >= 0) {
						chosen = lib.reactions[static_cast<size_t>(s.clip)].motion.name;
						break;
					}
				double low = 10.0, backAt = -1.0;
				for (const auto &s : r.log) {
					a_ |= s.type == ReactionType::kA;
					b_ |= s.type == ReactionType::kB;
					c_ |= s.type == ReactionType::kC;
					stood |= s.phase == Phase::kTransition;
					low = std::min(low, s.pose.position[model::kPelvis].y);
					if (backAt < 0 && s.t > 1.2 && s.phase == Phase::kNone)
						backAt = s.t;
				}
				counts[size][c_ ? 3 : b_ ? 2 : a_ ? 1 : 0]++;
				if (size == 0)
					table += "\n  " + std::string(model::segmentName(seg)) + " " + std::to_string(a) + " deg:";
				table += std::string(" ") + (c_ ? "c" : b_ ? "b" : a_ ? "a" : "-");
				const std::string what = std::string(model::segmentName(seg)) + " " + std::to_string(a) +
							 " deg " + std::to_string(J[size]) + " N s, clip " + chosen;
				if (size == 0 && checkSmall) {
					EXPECT_TRUE(a_ && !b_ && !c_) << what;
				}
				if (size == 2) {
					if (c_ && stood && low < 0.5)
						++largeFalls; // type (c), down on the floor, stood up
					else
						misses += " [" + what + "]";
				}
				if (!(backAt > 0.0)) {
					ADD_FAILURE() << what << ": never back to tracking";
					continue;
				}
				size_t later = 0;
				while (later + 1 < r.log.size() && r.log[later].t < backAt + 1.0)
					++later;
				if (!(r.log[later].t > backAt + 0.99)) {
					ADD_FAILURE() << what << ": the run ended too early";
					continue;
				}
				const double err = maxJointError(r.log[later].state.posture, r.input[later]);
				worst = std::max(worst, err);
				EXPECT_LT(err, 5.0 * M_PI / 180.0) << what;
			}
	std::printf("%s, 16 hits per size (N s per 80 kg): 15 N s a %d b %d c %d; 45 N s a %d b %d c %d; 110 N s a %d b %d c %d; "
		    "worst joint error 1 s after tracking resumed %.2f deg\n",
		    label, counts[0][1], counts[0][2], counts[0][3], counts[1][1], counts[1][2], counts[1][3], counts[2][1],
		    counts[2][2], counts[2][3], worst * 180.0 / M_PI);
	std::printf("%s: large hits that did not fall:%s\n", label, misses.empty() ? " none" : misses.c_str());
	std::printf("%s: type per segment and direction (15, 45, 110 N s):%s\n", label, table.c_str());
	return largeFalls;
}

} // namespace

// A second body, held out like the first: none of the generator's three
// (1.60 / 1.75 / 1.88 m) and shorter-legged than the first test body.
fake::ScriptOptions shortBody()
{
	fake::ScriptOptions o;
	o.body.stature = 1.66;
	o.body.legScale = 0.97;
	o.body.mass = 62.0;
	return o;
}

// The whole shipped database (72 clips: small, medium and large pushes).
// Eq. 5 chooses among all of them, and every large hit from every
// direction falls (type (c)), stands up and tracks again, on two bodies the
// clips were not generated with; small hits stay type (a).
TEST(ControlAcceptance, ImpactsFromEightDirections)
{
	const MotionLibrary &lib = productLibrary();
	ASSERT_EQ(lib.reactions.size(), 72u);
	EXPECT_EQ(eightDirections(lib, "all 72 clips, 1.82 m body", true), 16);
	EXPECT_EQ(eightDirections(lib, "all 72 clips, 1.66 m body", true, shortBody()), 16);
}

// The fall machinery on its own: with only the generated large (fall)
// clips, every large hit from 8 directions falls, stands up and tracks
// again, each with a clip pushed within 45 degrees of its direction.
const MotionLibrary &fallClips()
{
	static MotionLibrary *lib = loadProductLibrary({"l"});
	return *lib;
}

TEST(ControlAcceptance, LargeImpactsFallWithFallClips)
{
	ASSERT_EQ(fallClips().reactions.size(), 24u);
	EXPECT_EQ(eightDirections(fallClips(), "the 24 large clips", false), 16);
}

namespace {

// The idle performer stepping with the right foot to @length metres along
// @dir (floor) from the midpoint of its feet, starting at @start, 0.25 s
// long, 5 cm lift (the leg's reach limits it: the pelvis stays).
std::function<Posture(double)> steppingPlayer(const fake::ScriptedPerformer &perf, double start, double length,
					      Vec3 dir)
{
	return [&perf, start, length, dir](double t) {
		Posture m = perf.posture(t);
		const double u = std::clamp((t - start) / 0.25, 0.0, 1.0);
		if (u <= 0.0 || length <= 0.0)
			return m;
		const auto &skel = perf.skeleton();
		model::Pose pose = model::forwardKinematics(skel, m);
		const double s = u * u * (3.0 - 2.0 * u);
		// The foot goes to @length behind the midpoint of the feet (under
		// the body's line of fall, where a protective step goes).
		const Vec3 from = pose.position[model::kRFoot];
		const Vec3 mid = 0.5 * (pose.position[model::kLFoot] + pose.position[model::kRFoot]);
		const Vec3 to = Vec3(mid.x, from.y, mid.z) + length * dir;
		const Vec3 target = from + s * (to - from) + Vec3(0.0, 0.05 * std::sin(M_PI * u), 0.0);
		solve::TwoBoneChain chain{skel.offset[model::kRShin], skel.offset[model::kRFoot], Vec3(0.0, 0.0, -1.0), 2.6};
		const Vec3 hip = pose.position[model::kRThigh];
		const auto res = solve::solveTwoBone(chain, hip, target, pose.position[model::kRShin] - hip);
		const model::Quat foot = pose.rotation[model::kRFoot];
		m.joints[model::jointOfSegment(model::kRThigh)] =
			model::quatToRotvec(glm::inverse(pose.rotation[model::kPelvis]) * res.upper);
		m.joints[model::jointOfSegment(model::kRShin)] = model::quatToRotvec(glm::inverse(res.upper) * res.lower);
		m.joints[model::jointOfSegment(model::kRFoot)] = model::quatToRotvec(glm::inverse(res.lower) * foot);
		return m;
	};
}

} // namespace

// Beyond the paper (section 7's future work): the player's own protective
// step turns a pending fall into a recovery. A 45 N s push on the chest from
// the front (the avatar falls backwards); the player steps back with the
// right foot 0.05 s after the hit, a 0.25 s step. Standing still it falls; a long enough
// step recovers it (the figures are printed and in the README).
TEST(ControlAcceptance, PlayerStepRecovers)
{
	const MotionLibrary &lib = fallClips(); // every lost balance is a pending fall
	fake::ScriptedPerformer perf(fake::Script::kIdle, tallBody());
	std::string table;
	int recoveries = 0;
	for (double J : {50.0, 60.0, 70.0, 90.0}) {
		const Impact hit{1.0, model::kChest, Vec3(0.0, 0.0, -1.0), J};
		char b[64];
		std::snprintf(b, sizeof b, "\n  %3.0f N s:", J);
		table += b;
		for (double len : {0.0, 0.2, 0.3, 0.4, 0.5, 0.6}) {
			HitRun r = runHit(lib, hit, 6.0, steppingPlayer(perf, 1.05, len, Vec3(0.0, 0.0, -1.0)), {},
					  tallBody());
			bool fell = false, recovered = false, reacted = false;
			for (const auto &s : r.log) {
				fell |= s.phase == Phase::k3 || s.phase == Phase::kTransition;
				recovered |= s.recoveredByPlayer;
				reacted |= s.type == ReactionType::kC;
			}
			std::snprintf(b, sizeof b, " %.1f m %s,", len,
				      recovered ? "recovered" : fell ? "fell" : reacted ? "?" : "(a)");
			table += b;
			if (len == 0.0) {
				EXPECT_FALSE(recovered) << J << " N s: standing still is no recovery";
			}
			if (recovered) {
				EXPECT_FALSE(fell) << J << " N s, " << len << " m";
				++recoveries;
			}
		}
	}
	std::printf("player steps back 0.05 s after a push on the chest from the front (0.25 s step):%s\n",
		    table.c_str());
	EXPECT_GT(recoveries, 0);
}

// Section 6.3 in the coordinator: walking in place (the scripted walker at
// 110 steps/min) makes the avatar walk: the lower body follows the walking
// motion (input weight 0), the avatar travels forward, and its feet are
// locked while they stand (a locked foot does not slide).
TEST(ControlWalking, WalksThroughTheWorld)
{
	fake::ScriptedPerformer perf(fake::Script::kWalk, tallBody());
	MotionLibrary lib;
	lib.walk = loadWalkMotion(data("motions/cmu"), data("jointmaps/cmu.json"), perf.skeleton());
	AvatarController c(perf.skeleton(), lib);
	Target t0;
	t0.posture = perf.posture(0.0);
	c.reset(0.0, t0);
	double startedAt = -1.0, slide = 0.0, lowerAtFull = 1.0;
	std::array<Vec3, 2> lockedAt{};
	std::array<bool, 2> wasLocked{false, false};
	int lockedSteps = 0;
	Posture prev = t0.posture;
	while (c.nextTime() < 6.0) {
		const double t = c.nextTime();
		Target in;
		in.posture = perf.posture(t);
		in.velocity = model::postureVelocity(prev, in.posture, c.dt());
		prev = in.posture;
		const AvatarStatus &s = c.step(in);
		if (startedAt < 0 && s.walking)
			startedAt = t;
		if (s.walkBlend >= 1.0)
			lowerAtFull = std::min(lowerAtFull, 1.0 - s.input[kPartLower]);
		for (size_t side = 0; side < 2; ++side) {
			const Vec3 foot = s.pose.position[side == 0 ? model::kLFoot : model::kRFoot];
			if (s.footLocked[side] && !wasLocked[side])
				lockedAt[side] = foot;
			// Locks taken while walking (standing ones creep to their target).
			if (s.footLocked[side] && s.walking && t > startedAt + 0.5) {
				slide = std::max(slide, glm::length(foot - lockedAt[side]));
				++lockedSteps;
			}
			wasLocked[side] = s.footLocked[side];
		}
	}
	const AvatarStatus &end = c.status();
	std::printf("walking: started at %.2f s, %.2f m travelled in 6 s, feet locked on %d foot-steps, "
		    "largest slide while locked %.1f mm\n",
		    startedAt, end.pose.position[model::kPelvis].z, lockedSteps, slide * 1e3);
	ASSERT_GT(startedAt, 0.0);
	EXPECT_LT(startedAt, 1.0);
	EXPECT_TRUE(end.walking);
	EXPECT_NEAR(lowerAtFull, 1.0, 1e-9); // the walk has the lower body alone
	EXPECT_GT(end.pose.position[model::kPelvis].z, 4.0);
	EXPECT_GT(lockedSteps, 100);
	EXPECT_LT(slide, 0.002);
}

// A hit while walking: the walk's own momentum carries the XcoM ahead of the
// stance foot (and on, when the hit stops the walk), which is no loss of
// balance; only the XcoM shift the impact itself makes counts (lostMargin).
// With a database of falls alone every search falls, so a light push (8 N s,
// from the front and from behind, at four phases of the gait) must not
// search at all, while a heavy one (80 N s, in the direction of the walk)
// still falls.
TEST(ControlWalking, LightHitsDoNotFellAWalker)
{
	const fake::ScriptOptions body = tallBody();
	fake::ScriptedPerformer perf(fake::Script::kWalk, body);
	MotionLibrary lib = fallLibrary();
	lib.walk = loadWalkMotion(data("motions/cmu"), data("jointmaps/cmu.json"), perf.skeleton());
	auto walkIn = [&](double t) { return perf.posture(t); };
	auto outcome = [&](double at, double dirZ, double impulse) {
		Impact hit{at, model::kChest, Vec3(0.0, 0.0, dirZ), impulse};
		fake::ScriptedPerformer p(fake::Script::kWalk, body);
		AvatarController c(p.skeleton(), lib);
		Target t0;
		t0.posture = walkIn(0.0);
		c.reset(0.0, t0);
		bool hitDone = false, walkingAtHit = false, fell = false;
		Posture prev = t0.posture;
		while (c.nextTime() < at + 1.5) {
			const double t = c.nextTime();
			if (!hitDone && t >= at) {
				walkingAtHit = c.status().walking;
				c.impact(hit);
				hitDone = true;
			}
			Target in;
			in.posture = walkIn(t);
			in.velocity = model::postureVelocity(prev, in.posture, c.dt());
			prev = in.posture;
			fell |= c.step(in).type == ReactionType::kC;
		}
		EXPECT_TRUE(walkingAtHit) << "hit at " << at << " s";
		return fell;
	};
	for (double at : {3.0, 3.15, 3.3, 3.45}) {
		EXPECT_FALSE(outcome(at, -1.0, 8.0)) << "8 N s from the front at " << at << " s felled the walker";
		EXPECT_FALSE(outcome(at, 1.0, 8.0)) << "8 N s from behind at " << at << " s felled the walker";
	}
	EXPECT_TRUE(outcome(3.0, 1.0, 80.0)) << "80 N s from behind did not fell the walker";
}
