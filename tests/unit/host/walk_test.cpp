// walk/: memberships, state names, root motion, the foot-contact keytimes
// and the blended walking motion on the shipped CMU clips, and the
// detector's state cycle, determinism and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "fake/takes.hpp"
#include "io/joint_map.hpp"
#include "walk/walk_detector.hpp"
#include "walk/walk_motion.hpp"

using namespace doppel;
using model::Vec3;

namespace {

walk::ExampleClip loadClip(const std::string &name)
{
	static const io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	io::MappedClip c(io::loadBvh("data/motions/cmu/" + name + ".bvh"), map, name);
	walk::ExampleClip e{name, c.frameTime(), c.skeleton(), {}};
	for (int i = 0; i < c.frameCount(); ++i)
		e.frames.push_back(c.posture(i));
	return e;
}

const std::vector<walk::ExampleClip> &clips()
{
	static const std::vector<walk::ExampleClip> all = [] {
		std::vector<walk::ExampleClip> v;
		for (const std::string &n : walk::defaultExampleNames())
			v.push_back(loadClip(n));
		return v;
	}();
	return all;
}

const walk::WalkMotion &motion()
{
	static const walk::WalkMotion m(clips());
	return m;
}

double maxJointAngle(const model::Posture &a, const model::Posture &b)
{
	double worst = model::rotvecAngle(model::rotvecDifference(a.rootRotation, b.rootRotation));
	for (int j = 0; j < model::kJointCount; ++j)
		worst = std::max(worst, model::rotvecAngle(model::rotvecDifference(a.joints[j], b.joints[j])));
	return worst;
}

} // namespace

TEST(WalkMembership, Triangular)
{
	// legend: mean, spread, one-sided, value, expected
	struct Case {
		double a, d;
		int side;
		double v, want;
	} cases[] = {
		{0.0, 1.0, 0, 0.0, 1.0},   {0.0, 1.0, 0, 0.5, 0.5},   {0.0, 1.0, 0, -0.5, 0.5},
		{0.0, 1.0, 0, 1.0, 0.0},   {0.0, 1.0, 0, -3.0, 0.0},  {0.3, 0.3, +1, 0.15, 0.5},
		{0.3, 0.3, +1, 0.0, 0.0},  {0.3, 0.3, +1, 2.0, 1.0},  {0.3, 0.3, +1, -0.1, 0.0},
		{-0.2, 0.2, -1, -5.0, 1.0}, {-0.2, 0.2, -1, -0.1, 0.5}, {-0.2, 0.2, -1, 0.1, 0.0},
		{0.0, 1.0, 0, NAN, 0.0},
	};
	for (const Case &c : cases) {
		walk::Membership m{c.a, c.d, c.side};
		EXPECT_NEAR(m(c.v), c.want, 1e-12) << c.a << " " << c.d << " " << c.side << " " << c.v;
	}
}

TEST(WalkState, NamesCycleAndGenericTimes)
{
	using S = walk::WalkState;
	// legend: state, contract name, next state, generic time it begins at
	struct Case {
		S s;
		const char *name;
		S next;
		double g;
	} cases[] = {
		{S::kNone, "none", S::kNone, 0.0},
		{S::kRightLegUp, "right_leg_up", S::kRightLegDown, 0.5},
		{S::kRightLegDown, "right_leg_down", S::kLeftLegUp, 0.75},
		{S::kLeftLegUp, "left_leg_up", S::kLeftLegDown, 0.0},
		{S::kLeftLegDown, "left_leg_down", S::kRightLegUp, 0.25},
	};
	for (const Case &c : cases) {
		EXPECT_EQ(walk::walkStateName(c.s), c.name);
		EXPECT_EQ(walk::walkStateFromName(c.name), c.s);
		EXPECT_EQ(walk::nextWalkState(c.s), c.next);
		EXPECT_DOUBLE_EQ(walk::stateGenericTime(c.s), c.g);
	}
	EXPECT_FALSE(walk::walkStateFromName("walking"));
	EXPECT_FALSE(walk::walkStateFromName(""));
	EXPECT_FALSE(walk::walkStateFromName("Right_leg_up"));
}

TEST(WalkRootMotion, StraightArcAndSteps)
{
	auto straight = walk::rootMotion(0.0, 1.5, 0.0, 0.1);
	EXPECT_NEAR(straight.displacement.z, 0.15, 1e-12);
	EXPECT_NEAR(straight.displacement.x, 0.0, 1e-12);
	EXPECT_EQ(straight.headingChange, 0.0);
	// Heading pi/2 faces +X.
	auto side = walk::rootMotion(M_PI / 2, 1.0, 0.0, 1.0);
	EXPECT_NEAR(side.displacement.x, 1.0, 1e-12);
	EXPECT_NEAR(side.displacement.z, 0.0, 1e-12);
	// A quarter circle to the left: radius 2/pi.
	auto arc = walk::rootMotion(0.0, 1.0, M_PI / 2, 1.0);
	EXPECT_NEAR(arc.headingChange, M_PI / 2, 1e-12);
	EXPECT_NEAR(arc.displacement.x, 2.0 / M_PI, 1e-12);
	EXPECT_NEAR(arc.displacement.z, 2.0 / M_PI, 1e-12);
	// Many small steps add up to the one arc.
	Vec3 p(0.0);
	double h = 0.0;
	for (int i = 0; i < 100; ++i) {
		auto r = walk::rootMotion(h, 1.0, M_PI / 2, 0.01);
		p += r.displacement;
		h += r.headingChange;
	}
	EXPECT_NEAR(glm::length(p - arc.displacement), 0.0, 1e-9);
	EXPECT_NEAR(h, M_PI / 2, 1e-12);
}

TEST(WalkRootMotion, PlaceInWorld)
{
	model::Posture local;
	local.rootPosition = Vec3(0.02, 0.9, 0.01);
	local.rootRotation = Vec3(0.0, 0.1, 0.0);
	model::Posture w = walk::placeInWorld(local, Vec3(3.0, 0.0, -1.0), M_PI / 2);
	EXPECT_NEAR(w.rootPosition.x, 3.0 + 0.01, 1e-12); // local +Z becomes +X
	EXPECT_NEAR(w.rootPosition.z, -1.0 - 0.02, 1e-12);
	EXPECT_NEAR(w.rootPosition.y, 0.9, 1e-12);
	EXPECT_NEAR(w.rootRotation.y, M_PI / 2 + 0.1, 1e-12);
}

TEST(WalkContacts, AlternateOnAWalkAndFlyOnARun)
{
	// legend: clip, running (a flight phase between the feet's contacts)
	for (auto [name, running] : {std::pair{"16_47", false}, std::pair{"09_01", true}}) {
		walk::ExampleClip c = loadClip(name);
		auto contacts = walk::detectFootContacts(c.skeleton, c.frames, c.frameTime);
		ASSERT_GE(contacts[0].size(), 2u) << name;
		ASSERT_GE(contacts[1].size(), 2u) << name;
		// Strikes alternate between the feet.
		std::vector<std::pair<double, int>> strikes;
		for (int side = 0; side < 2; ++side)
			for (const auto &k : contacts[side]) {
				EXPECT_LT(k.begin, k.end);
				if (k.begin > 0.0)
					strikes.push_back({k.begin, side});
			}
		std::sort(strikes.begin(), strikes.end());
		for (size_t i = 1; i < strikes.size(); ++i)
			EXPECT_NE(strikes[i].second, strikes[i - 1].second) << name << " strike " << i;
		// Stance: a walk's foot is down for more than half its stride, a run's for less.
		double stance = contacts[0][1].end - contacts[0][1].begin;
		if (running)
			EXPECT_LT(stance, 0.3) << name;
		else
			EXPECT_GT(stance, 0.45) << name;
	}
}

TEST(WalkMotion, ExamplesMeasuredFromTheClips)
{
	const auto &ex = motion().examples();
	ASSERT_EQ(ex.size(), 7u);
	for (const auto &e : ex) {
		SCOPED_TRACE(e.name);
		EXPECT_LT(e.cycleBegin, e.middleStrike);
		EXPECT_LT(e.middleStrike, e.cycleEnd);
		const bool run = e.name == "09_01" || e.name == "16_36";
		EXPECT_EQ(e.running, run);
		if (run) {
			EXPECT_GT(e.speed, 2.5);
			EXPECT_GT(e.cadence, 2.3);
		} else {
			EXPECT_GT(e.speed, 0.7);
			EXPECT_LT(e.speed, 2.3);
			EXPECT_GT(e.cadence, 1.3);
			EXPECT_LT(e.cadence, 2.3);
		}
		if (e.name == "16_27")
			EXPECT_GT(e.turn, 0.5); // left
		else if (e.name == "16_20")
			EXPECT_LT(e.turn, -0.5); // right
		else
			EXPECT_LT(std::abs(e.turn), 0.25);
	}
	EXPECT_LT(motion().minSpeed(), 1.5);
	EXPECT_GT(motion().maxSpeed(), 3.5);
	// The stride covers its ground at a step rate: speed rises with cadence.
	double last = 0.0;
	for (double c = 0.8; c <= 3.0; c += 0.2) {
		double v = motion().speedForCadence(c);
		EXPECT_GT(v, last) << c;
		last = v;
	}
}

TEST(WalkMotion, BlendWeightsAndRunning)
{
	// legend: speed, turn, expected run weight range
	struct Case {
		double speed, turn, runLo, runHi;
	} cases[] = {
		{0.5, 0.0, 0.0, 0.0}, {1.3, 0.0, 0.0, 0.0}, {2.0, 0.0, 0.0, 0.05},
		{3.5, 0.0, 1.0, 1.0}, {6.0, 0.0, 1.0, 1.0}, {1.3, 0.8, 0.0, 0.0},
		{1.3, -0.8, 0.0, 0.0}, {NAN, NAN, 0.0, 0.0},
	};
	for (const Case &c : cases) {
		walk::WalkSample s = motion().sample(0.3, c.speed, c.turn);
		double sum = 0.0;
		for (double w : s.weights) {
			EXPECT_GE(w, 0.0);
			sum += w;
		}
		EXPECT_NEAR(sum, 1.0, 1e-9) << c.speed << " " << c.turn;
		EXPECT_GE(s.runWeight, c.runLo - 1e-9) << c.speed;
		EXPECT_LE(s.runWeight, c.runHi + 1e-9) << c.speed;
		EXPECT_GT(s.stridePeriod, 0.5);
		EXPECT_LT(s.stridePeriod, 1.5);
	}
	// A left turn mixes in the left-turning example, a right turn the right one.
	const auto &ex = motion().examples();
	auto weightOf = [&](const walk::WalkSample &s, const char *name) {
		for (size_t k = 0; k < ex.size(); ++k)
			if (ex[k].name == name)
				return s.weights[k];
		return -1.0;
	};
	EXPECT_GT(weightOf(motion().sample(0.0, 1.3, 0.6), "16_27"), 0.2);
	EXPECT_EQ(weightOf(motion().sample(0.0, 1.3, 0.6), "16_20"), 0.0);
	EXPECT_GT(weightOf(motion().sample(0.0, 1.3, -0.6), "16_20"), 0.2);
	EXPECT_EQ(weightOf(motion().sample(0.0, 1.3, 0.0), "16_27"), 0.0);
}

TEST(WalkMotion, KeytimesLineUpTheFeetAndTheLoopCloses)
{
	const model::Skeleton sk = model::makeSkeleton({});
	for (double speed : {0.8, 1.5, 2.5, 3.5}) {
		SCOPED_TRACE(testing::Message() << "speed " << speed);
		// Foot heights over the stride: the right foot lands at g = 0 and the
		// left at g = 0.5, so each is near its lowest there.
		double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9}, atStrike[2] = {0, 0};
		model::Posture prev = motion().sample(0.0, speed, 0.0).posture;
		double worstStep = 0.0;
		for (int k = 0; k <= 200; ++k) {
			double g = k / 200.0;
			model::Posture m = motion().sample(g, speed, 0.0).posture;
			model::Pose p = model::forwardKinematics(sk, m);
			for (int side = 0; side < 2; ++side) {
				double y = p.position[side == 0 ? model::kLFoot : model::kRFoot].y -
					   p.position[model::kPelvis].y;
				lo[side] = std::min(lo[side], y);
				hi[side] = std::max(hi[side], y);
			}
			if (k == 0)
				atStrike[1] = p.position[model::kRFoot].y - p.position[model::kPelvis].y;
			if (k == 100)
				atStrike[0] = p.position[model::kLFoot].y - p.position[model::kPelvis].y;
			if (k > 0)
				worstStep = std::max(worstStep, maxJointAngle(prev, m));
			prev = m;
		}
		for (int side = 0; side < 2; ++side) {
			EXPECT_GT(hi[side] - lo[side], 0.05);
			EXPECT_LT(atStrike[side] - lo[side], 0.3 * (hi[side] - lo[side])) << "side " << side;
		}
		// No jumps over the stride (1/200 of it per step; the CMU toes move
		// up to 0.18 rad in that at toe-off) and across the loop.
		EXPECT_LT(worstStep, 0.25);
		EXPECT_LT(maxJointAngle(motion().sample(0.9999, speed, 0.0).posture,
					motion().sample(0.0, speed, 0.0).posture),
			  0.02);
		EXPECT_LT(maxJointAngle(motion().sample(-0.25, speed, 0.0).posture,
					motion().sample(0.75, speed, 0.0).posture),
			  1e-9);
	}
}

TEST(WalkMotion, PelvisHeightScalesWithTheAvatar)
{
	walk::WalkMotionOptions small;
	small.avatarLegLength = 0.7;
	walk::WalkMotionOptions tall;
	tall.avatarLegLength = 1.05;
	walk::WalkMotion a(clips(), small), b(clips(), tall);
	// Strides scale with the legs too: the same blend is 1.5 times as fast.
	double ya = a.sample(0.2, 1.0, 0.0).posture.rootPosition.y;
	double yb = b.sample(0.2, 1.5, 0.0).posture.rootPosition.y;
	EXPECT_NEAR(yb / ya, 1.5, 1e-9);
	EXPECT_NEAR(b.examples()[0].speed / a.examples()[0].speed, 1.5, 1e-9);
	EXPECT_GT(ya, 0.6);
	EXPECT_LT(ya, 0.8);
}

TEST(WalkMotion, BadClipsAreRejectedByName)
{
	auto message = [](std::vector<walk::ExampleClip> c) {
		try {
			walk::WalkMotion m(std::move(c));
		} catch (const std::invalid_argument &e) {
			return std::string(e.what());
		}
		return std::string("no error");
	};
	walk::ExampleClip still = loadClip("16_47");
	still.name = "standing";
	still.frames.assign(200, still.frames.front());
	EXPECT_NE(message({still}).find("walk: standing: no complete stride"), std::string::npos) << message({still});
	walk::ExampleClip one = still;
	one.name = "one";
	one.frames.resize(1);
	EXPECT_NE(message({one}).find("walk: one: fewer than 2 frames"), std::string::npos);
	walk::ExampleClip bad = loadClip("16_47");
	bad.name = "badtime";
	bad.frameTime = 0.0;
	EXPECT_NE(message({bad}).find("walk: badtime: frame time"), std::string::npos);
	EXPECT_NE(message({loadClip("16_27")}).find("no straight example"), std::string::npos);
	EXPECT_NE(message({}).find("no straight example"), std::string::npos);
}

namespace {

// The detector on a take's true poses (no markers, no solver).
std::vector<walk::WalkStatus> detectTrue(const fake::Take &take, walk::WalkDetector &det, double fps = 100.0)
{
	std::vector<walk::WalkStatus> out;
	for (int i = 0; i < static_cast<int>(take.duration() * fps); ++i) {
		double t = i / fps;
		out.push_back(det.update(t, model::forwardKinematics(take.skeleton(), take.posture(t))));
	}
	return out;
}

} // namespace

TEST(WalkDetector, CyclesThroughTheFourStatesInOrder)
{
	// legend: frame rate of the input (the detector takes any rate)
	for (double fps : {60.0, 100.0, 120.0, 240.0}) {
		fake::Take take = *fake::namedTake("walk-1.5hz", 42);
		walk::WalkDetector det;
		auto st = detectTrue(take, det, fps);
		std::vector<walk::WalkState> seq;
		for (const auto &s : st)
			if (s.state != walk::WalkState::kNone && (seq.empty() || seq.back() != s.state))
				seq.push_back(s.state);
		SCOPED_TRACE(testing::Message() << fps << " fps");
		EXPECT_EQ(det.starts(), 1);
		ASSERT_GT(seq.size(), 12u); // 5.2 s of steps at 1.5 steps/s: 7.8 steps of 2 states
		for (size_t i = 1; i < seq.size(); ++i)
			EXPECT_EQ(seq[i], walk::nextWalkState(seq[i - 1])) << "transition " << i;
		// The generic time never runs backwards while walking (mod 1).
		double worstBack = 0.0;
		for (size_t i = 1; i < st.size(); ++i)
			if (st[i].walking && st[i - 1].walking) {
				double d = st[i].genericTime - st[i - 1].genericTime;
				d -= std::round(d);
				worstBack = std::min(worstBack, d);
			}
		EXPECT_GE(worstBack, 0.0);
	}
}

TEST(WalkDetector, DeterministicAndResettable)
{
	fake::Take take = *fake::namedTake("walk-2hz", 7);
	auto hash = [&](walk::WalkDetector &det) {
		std::string all;
		for (const auto &s : detectTrue(take, det)) {
			char buf[128];
			std::snprintf(buf, sizeof buf, "%d %.17g %.17g %.17g %.17g;", static_cast<int>(s.state), s.speed, s.turn,
				      s.genericTime, s.cadence);
			all += buf;
		}
		return std::hash<std::string>{}(all);
	};
	walk::WalkDetector a, b;
	size_t first = hash(a);
	EXPECT_EQ(first, hash(b));
	a.reset();
	EXPECT_EQ(a.starts(), 0);
	EXPECT_EQ(first, hash(a));
}

TEST(WalkDetector, BadFramesChangeNothing)
{
	fake::Take take = *fake::namedTake("walk-1.5hz", 3);
	walk::WalkDetector det;
	auto st = detectTrue(take, det);
	ASSERT_EQ(det.starts(), 1);
	// Mid-walk: a frame with a NaN, then one back in time, then a long gap.
	walk::WalkDetector d2;
	walk::WalkStatus last;
	for (int i = 0; i < 600; ++i)
		last = d2.update(i / 100.0, model::forwardKinematics(take.skeleton(), take.posture(i / 100.0)));
	ASSERT_TRUE(last.walking);
	model::Pose nanPose = model::forwardKinematics(take.skeleton(), take.posture(6.0));
	nanPose.position[model::kLFoot].y = NAN;
	walk::WalkStatus s = d2.update(6.0, nanPose);
	EXPECT_EQ(s.state, last.state);
	EXPECT_EQ(s.genericTime, last.genericTime);
	s = d2.update(5.0, model::forwardKinematics(take.skeleton(), take.posture(5.0)));
	EXPECT_TRUE(std::isfinite(s.speed));
	EXPECT_TRUE(std::isfinite(s.genericTime));
	// After a long gap with the player standing still, the walk ends.
	for (int i = 0; i < 300; ++i)
		s = d2.update(100.0 + i / 100.0, model::forwardKinematics(take.skeleton(), take.posture(0.5)));
	EXPECT_FALSE(s.walking);
}

TEST(WalkMotion, BackwardsIsTheWalkInReverse)
{
	// legend: generic time
	for (double g : {0.0, 0.1, 0.37, 0.5, 0.93}) {
		walk::WalkSample back = motion().sample(g, -1.2, 0.0);
		walk::WalkSample fwd = motion().sample(g == 0.0 ? 0.0 : 1.0 - g, 1.2, 0.0);
		EXPECT_LT(maxJointAngle(back.posture, fwd.posture), 1e-12) << g;
		EXPECT_EQ(back.weights, fwd.weights);
	}
	auto r = walk::rootMotion(0.0, -0.8, 0.0, 0.5);
	EXPECT_NEAR(r.displacement.z, -0.4, 1e-12);
}

TEST(WalkMotion, RetargetKeepsBoneDirections)
{
	const walk::ExampleClip &c = clips()[0];
	const model::Skeleton to = model::makeSkeleton({});
	for (int i : {0, 100, 250}) {
		const model::Posture &m = c.frames[i];
		// Onto its own skeleton: nothing changes.
		EXPECT_LT(maxJointAngle(walk::retargetPosture(m, c.skeleton, c.skeleton), m), 1e-9);
		// Onto ours: each limb bone points the same way in the world.
		model::Pose a = model::forwardKinematics(c.skeleton, m);
		model::Pose b = model::forwardKinematics(to, walk::retargetPosture(m, c.skeleton, to));
		// legend: bone (segment, its child)
		for (auto [s, child] : {std::pair{model::kRThigh, model::kRShin}, std::pair{model::kRShin, model::kRFoot},
					std::pair{model::kLThigh, model::kLShin}, std::pair{model::kLUpperArm, model::kLForearm},
					std::pair{model::kRForearm, model::kRHand}}) {
			Vec3 da = glm::normalize(a.position[child] - a.position[s]);
			Vec3 db = glm::normalize(b.position[child] - b.position[s]);
			EXPECT_GT(glm::dot(da, db), std::cos(1e-6)) << "frame " << i << " segment " << s;
		}
		EXPECT_EQ(b.rotation[model::kPelvis], a.rotation[model::kPelvis]);
	}
}

TEST(WalkMotion, StanceFeetDoNotSlide)
{
	// Played at the player's cadence with speedForCadence, the avatar's
	// stance toe should stay put while the avatar travels: its speed while
	// within 1.5 cm of its lowest, as a fraction of the travel speed. The
	// raw clips themselves give 0.04-0.28 m/s (toe roll-off and strike).
	// legend: steps per second, largest slip fraction
	const model::Skeleton sk = model::makeSkeleton({});
	for (auto [cadence, bound] : {std::pair{1.0, 0.15}, std::pair{1.5, 0.15}, std::pair{2.0, 0.30},
				      std::pair{2.5, 0.15}, std::pair{3.0, 0.15}}) {
		// 2.0 steps/s is mostly 132_17, whose only stride is its first,
		// accelerating from standing: the constant-speed playback slides.
		const double speed = motion().speedForCadence(cadence), dt = 0.005;
		double g = 0.0;
		Vec3 root(0.0);
		std::vector<Vec3> toe;
		double lo = 1e9;
		for (int i = 0; i < static_cast<int>(4.0 / cadence / dt); ++i) {
			model::Posture w = walk::placeInWorld(motion().sample(g, speed, 0.0).posture, root, 0.0);
			toe.push_back(model::forwardKinematics(sk, w).position[model::kRToe]);
			lo = std::min(lo, toe.back().y);
			root += walk::rootMotion(0.0, speed, 0.0, dt).displacement;
			g += dt * cadence / 2.0;
		}
		double sum = 0.0;
		int n = 0;
		for (size_t i = 1; i < toe.size(); ++i)
			if (toe[i].y < lo + 0.015) {
				sum += std::hypot(toe[i].x - toe[i - 1].x, toe[i].z - toe[i - 1].z) / dt;
				++n;
			}
		ASSERT_GT(n, 20) << cadence;
		EXPECT_LT(sum / n / speed, bound) << cadence << " steps/s, " << speed << " m/s";
	}
}
