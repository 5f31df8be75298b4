// physics/ragdoll + doppel-gen-reactions: short generated clips are
// plausible. The bodies here (1.66 m / 61 kg and 1.82 m / 88 kg) are not
// among the generator's three, which its gains were tuned on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "io/bvh.hpp"
#include "physics/ragdoll.hpp"

using namespace doppel;
using namespace doppel::physics;

namespace {

model::Skeleton body(double stature, double mass)
{
	model::Proportions p;
	p.stature = stature;
	p.mass = mass;
	return model::makeSkeleton(p);
}

Vec3 direction(double degrees)
{
	double a = degrees * M_PI / 180.0;
	return Vec3(std::sin(a), 0.0, std::cos(a));
}

void expectSane(const ReactionClip &clip)
{
	ASSERT_GT(clip.frames.size(), 30u);
	for (const model::Posture &m : clip.frames) {
		ASSERT_TRUE(std::isfinite(m.rootPosition.x + m.rootPosition.y + m.rootPosition.z));
		for (const Vec3 &q : m.joints)
			ASSERT_TRUE(std::isfinite(q.x + q.y + q.z));
		// Knees are hinges about X within their range.
		for (int shin : {model::kLShin, model::kRShin}) {
			const Vec3 &k = m.joints[model::jointOfSegment(shin)];
			EXPECT_LT(std::abs(k.y) + std::abs(k.z), 1e-6);
			EXPECT_GT(k.x, -0.02 - 0.05);
			EXPECT_LT(k.x, 2.5 + 0.05);
		}
	}
	// MuJoCo's limits are soft: a few hundredths of a radian at impact.
	EXPECT_LT(clip.maxLimitExcess, 0.1);
	EXPECT_EQ(clip.com.size(), clip.frames.size());
	// Starts standing, pelvis at the origin.
	EXPECT_NEAR(clip.frames[0].rootPosition.x, 0.0, 1e-9);
	EXPECT_NEAR(clip.frames[0].rootPosition.z, 0.0, 1e-9);
	EXPECT_GT(clip.frames[0].rootPosition.y, 0.9);
}

// How far the CoM travelled along @dir between the impact and 0.4 s later.
double comTravel(const ReactionClip &clip, const Vec3 &dir)
{
	size_t i0 = static_cast<size_t>(std::lround(clip.keytimes.impact / clip.frameTime));
	size_t i1 = std::min(clip.com.size() - 1, i0 + static_cast<size_t>(std::lround(0.4 / clip.frameTime)));
	return glm::dot(clip.com[i1] - clip.com[i0], dir);
}

} // namespace

TEST(Ragdoll, SmallPushRecoversStanding)
{
	auto s = body(1.66, 61);
	Push push{model::kChest, direction(200), 10.0, 0.1};
	ReactionClip clip = simulateReaction(s, push);
	expectSane(clip);
	EXPECT_EQ(clip.outcome, Outcome::Recover);
	EXPECT_FALSE(clip.keytimes.ground);
	EXPECT_GT(comTravel(clip, push.direction), 0.005);
	EXPECT_GT(clip.frames.back().rootPosition.y, 0.95 * clip.standingPelvisHeight);
	EXPECT_NEAR(clip.keytimes.impact, 0.2, 1e-9);
	EXPECT_GE(clip.keytimes.settled, clip.keytimes.impact);
}

TEST(Ragdoll, LargePushFalls)
{
	auto s = body(1.82, 88);
	Push push{model::kChest, direction(100), 160.0, 0.1};
	ReactionClip clip = simulateReaction(s, push);
	expectSane(clip);
	EXPECT_EQ(clip.outcome, Outcome::Fall);
	ASSERT_TRUE(clip.keytimes.ground);
	EXPECT_GT(*clip.keytimes.ground, clip.keytimes.impact);
	EXPECT_GT(comTravel(clip, push.direction), 0.1);
	EXPECT_LT(clip.frames.back().rootPosition.y, 0.45);
	// It fell the way it was pushed.
	const Vec3 end = clip.com.back() - clip.com.front();
	EXPECT_GT(glm::dot(end, push.direction), 0.4);
}

TEST(Ragdoll, Deterministic)
{
	auto s = body(1.66, 61);
	Push push{model::kPelvis, direction(45), 30.0, 0.1};
	ReactionOptions opt;
	opt.maxDuration = 1.5;
	ReactionClip a = simulateReaction(s, push, opt), b = simulateReaction(s, push, opt);
	ASSERT_EQ(a.frames.size(), b.frames.size());
	for (size_t i = 0; i < a.frames.size(); ++i) {
		EXPECT_EQ(a.frames[i].rootPosition, b.frames[i].rootPosition);
		EXPECT_EQ(a.frames[i].joints, b.frames[i].joints);
	}
	opt.seed = 2;
	ReactionClip c = simulateReaction(s, push, opt);
	EXPECT_NE(a.frames.back().joints, c.frames.back().joints) << "the seed jitters the stance";
}

TEST(Ragdoll, RejectsBadInput)
{
	auto s = body(1.70, 70);
	Push push;
	ReactionOptions opt;
	opt.frameRate = 70; // does not divide 1200
	EXPECT_THROW(simulateReaction(s, push, opt), std::invalid_argument);
	push.segment = 42;
	EXPECT_THROW(simulateReaction(s, push), std::invalid_argument);
}

#ifdef DOPPEL_GEN_REACTIONS
TEST(GenReactions, WritesClipAndSidecar)
{
	char dir[] = "/tmp/doppel_gen_reactions_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	const std::string cmd = std::string(DOPPEL_GEN_REACTIONS) +
				" --out " + dir + " --segments head --directions 1 --sizes 12 --bodies small" +
				" --duration 1.2 --quiet > /dev/null";
	ASSERT_EQ(std::system(cmd.c_str()), 0);
	const std::string base = std::string(dir) + "/head_a000_s";
	std::ifstream js(base + ".json");
	ASSERT_TRUE(js) << base << ".json";
	nlohmann::json j = nlohmann::json::parse(js);
	EXPECT_EQ(j["format"], "doppel-reaction");
	EXPECT_EQ(j["version"], 1);
	EXPECT_EQ(j["impact"]["segment"], "head");
	EXPECT_DOUBLE_EQ(j["impact"]["impulse"].get<double>(), 6.0); // the head's impulse is halved
	EXPECT_DOUBLE_EQ(j["impact"]["direction"][2].get<double>(), 1.0);
	EXPECT_DOUBLE_EQ(j["impact"]["t"].get<double>(), 0.2);
	EXPECT_TRUE(j["outcome"] == "recover" || j["outcome"] == "step" || j["outcome"] == "fall");
	EXPECT_EQ(j["body"]["name"], "small");
	EXPECT_TRUE(j["keytimes"]["step"].is_null() || j["keytimes"]["step"].is_number());
	EXPECT_TRUE(j["keytimes"]["ground"].is_null() || j["keytimes"]["ground"].is_number());
	EXPECT_GE(j["keytimes"]["settled"].get<double>(), 0.2);
	// The BVH reads back as the model's 20 joints at 60 Hz, long enough for
	// every keytime, standing at the start.
	io::BvhClip bvh = io::loadBvh(base + ".bvh");
	EXPECT_EQ(bvh.joints.size(), 20u);
	EXPECT_NEAR(bvh.frameTime, 1.0 / 60.0, 1e-6);
	const double duration = bvh.frameTime * (bvh.frameCount - 1);
	EXPECT_LE(j["keytimes"]["settled"].get<double>(), duration + 1e-6);
	EXPECT_GT(bvh.frame(0)[1], 0.9); // pelvis height, m
	// Bad options: one-line error, non-zero exit.
	EXPECT_NE(std::system((std::string(DOPPEL_GEN_REACTIONS) + " --sizes 0 2> /dev/null").c_str()), 0);
	EXPECT_NE(std::system((std::string(DOPPEL_GEN_REACTIONS) + " --out /nonexistent/x 2> /dev/null").c_str()), 0);
	std::remove((base + ".json").c_str());
	std::remove((base + ".bvh").c_str());
	rmdir(dir);
}
#endif
