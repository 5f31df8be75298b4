// The evaluation harness of issue 12 checked on its own: the routine
// performer does what the routine asks, placement draws stay within the
// ranges of the issue and span them, retargeted clips keep the body's bone
// lengths, synthetic bodies span 1.40 - 2.00 m, and the body split is
// fixed and disjoint.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "fake/bodies.hpp"
#include "fake/marker_synth.hpp"
#include "fake/placement.hpp"
#include "fake/routine_take.hpp"
#include "io/input_error.hpp"
#include "io/marker_set_file.hpp"
#include "model/body_shape.hpp"

using namespace doppel;
using model::Vec3;

namespace {

constexpr double kDeg = M_PI / 180.0;

io::JointMap cmuMap() { return io::loadJointMap("data/jointmaps/cmu.json"); }

const fake::PerformedStep *findStep(const fake::RoutinePerformer &r, solve::RoutineStep s)
{
	for (const auto &p : r.steps())
		if (p.step == s)
			return &p;
	return nullptr;
}

model::Pose poseAt(const fake::RoutinePerformer &r, double t)
{
	return model::forwardKinematics(r.skeleton(), r.posture(t));
}

double armOf(const model::Skeleton &s, int side)
{
	return glm::length(s.offset[model::kLForearm + 4 * side]) + glm::length(s.offset[model::kLHand + 4 * side]);
}

double legOf(const model::Skeleton &s, int side)
{
	return glm::length(s.offset[model::kLShin + 4 * side]) + glm::length(s.offset[model::kLFoot + 4 * side]);
}

} // namespace

TEST(SyntheticBodies, StaturesSpanTheRangeAndProportionsVary)
{
	double lo = 1e9, hi = 0.0, thighLo = 1e9, thighHi = 0.0;
	for (uint64_t seed = 1; seed <= 200; ++seed) {
		fake::Body b = fake::syntheticBody(seed);
		ASSERT_GE(b.stature, 1.40 - 1e-6) << seed;
		ASSERT_LE(b.stature, 2.00 + 1e-6) << seed;
		lo = std::min(lo, b.stature);
		hi = std::max(hi, b.stature);
		const double thigh = glm::length(b.skeleton.offset[model::kLShin]) / b.stature;
		thighLo = std::min(thighLo, thigh);
		thighHi = std::max(thighHi, thigh);
	}
	EXPECT_LT(lo, 1.45);
	EXPECT_GT(hi, 1.95);
	// +-10 % per segment (and the base shape's blend): thigh per stature
	// varies by well over 10 % between bodies.
	EXPECT_GT(thighHi / thighLo, 1.12);
	// Deterministic.
	EXPECT_EQ(fake::syntheticBody(7).skeleton.offset[model::kLShin], fake::syntheticBody(7).skeleton.offset[model::kLShin]);
	EXPECT_NE(fake::syntheticBody(7).stature, fake::syntheticBody(8).stature);
}

TEST(BodySplit, FixedDisjointAndLoadable)
{
	fake::BodySplit split = fake::loadBodySplit("data/bodies/split.json");
	std::set<std::string> tuning(split.tuning.begin(), split.tuning.end());
	EXPECT_EQ(tuning.size(), split.tuning.size());
	EXPECT_EQ(split.tuning.size() + split.heldOut.size(), 43u + 6u); // 43 CMU subjects + 6 clip subjects
	for (const auto &h : split.heldOut)
		EXPECT_EQ(tuning.count(h), 0u) << h;
	for (const char *clip : {"cmu-clip:08_04", "cmu-clip:09_01", "cmu-clip:13_18", "cmu-clip:16_47",
				 "cmu-clip:132_17", "cmu-clip:140_03"})
		EXPECT_NE(std::find(split.heldOut.begin(), split.heldOut.end(), clip), split.heldOut.end()) << clip;
	EXPECT_LT(split.tuningSeedLast, split.heldOutSeedFirst);
	const io::JointMap map = cmuMap();
	for (const auto &v : {split.tuning, split.heldOut})
		for (const auto &spec : v) {
			fake::Body b = fake::bodyFromSpec(spec, map, "data");
			EXPECT_GT(b.stature, 1.4) << spec;
			EXPECT_LT(b.stature, 2.0) << spec;
		}
	EXPECT_EQ(split.heldOutSynthetic(2), (std::vector<std::string>{"synthetic:1001", "synthetic:1002"}));
	// legend: a malformed split, the message it must give
	const std::pair<const char *, const char *> bad[] = {
		{R"({"format":"doppel-body-split","version":1,"tuning":{"bodies":["cmu:01_02"],"synthetic_seeds":[1,10]},)"
		 R"("held_out":{"bodies":["cmu:01_02"],"synthetic_seeds":[11,20]}})",
		 "listed twice"},
		{R"({"format":"doppel-body-split","version":1,"tuning":{"bodies":[],"synthetic_seeds":[1,10]},)"
		 R"("held_out":{"bodies":[],"synthetic_seeds":[5,20]}})",
		 "overlaps"},
		{R"({"format":"doppel-body-split","version":2})", "version"},
		{R"({"format":"doppel-body-split","version":1,"tuning":{"bodies":[],"synthetic_seeds":[3,1]},)"
		 R"("held_out":{"bodies":[],"synthetic_seeds":[5,20]}})",
		 "first is after last"},
	};
	for (const auto &[text, msg] : bad) {
		try {
			fake::parseBodySplit(text, "split.json");
			ADD_FAILURE() << "accepted: " << text;
		} catch (const io::InputError &e) {
			EXPECT_NE(std::string(e.what()).find(msg), std::string::npos) << e.what();
		}
	}
	for (const char *spec : {"synthetic:", "synthetic:-3", "cmu:../x", "cmu:", "walker", "cmu:99_99"})
		EXPECT_THROW(fake::bodyFromSpec(spec, map, "data"), io::InputError) << spec;
}

TEST(Placement, DrawsStayWithinTheIssueRangesAndSpanThem)
{
	const solve::MarkerSet set = io::loadMarkerSet("data/markersets/booth13.json");
	const fake::PlacementRanges r; // the issue's: 5 cm clusters, 2 cm hands and feet
	ASSERT_DOUBLE_EQ(r.cap, 0.05);
	ASSERT_DOUBLE_EQ(r.chest, 0.05);
	ASSERT_DOUBLE_EQ(r.belt, 0.05);
	ASSERT_DOUBLE_EQ(r.hand, 0.02);
	ASSERT_DOUBLE_EQ(r.foot, 0.02);
	const double eps = 1e-9;
	Vec3 widest[3] = {Vec3(0.0), Vec3(0.0), Vec3(0.0)};
	double widestSingle = 0.0;
	for (uint64_t body = 1001; body <= 1004; ++body) {
		const model::Skeleton sk = fake::syntheticBody(body).skeleton;
		for (uint64_t seed = 1; seed <= 300; ++seed) {
			fake::Placement p = fake::drawPlacement(sk, set, seed);
			ASSERT_EQ(p.clusters.size(), 3u);
			ASSERT_EQ(p.markers.size(), 4u);
			for (size_t c = 0; c < 3; ++c) {
				const auto &cl = p.clusters[c];
				const Vec3 d = cl.worn - cl.nominal;
				if (cl.segment == model::kHead) {
					// Along the crown: arc offsets within +-5 cm, and the cap
					// moves no further than that sideways or forwards.
					ASSERT_LE(std::abs(cl.surfaceOffset.x), r.cap + eps);
					ASSERT_LE(std::abs(cl.surfaceOffset.z), r.cap + eps);
					ASSERT_LE(std::abs(d.x), r.cap + eps);
					ASSERT_LE(std::abs(d.z), r.cap + eps);
					ASSERT_LE(d.y, eps); // never above the top of the head
					ASSERT_LE(std::abs(cl.angleDeg.x), r.capTwistDeg + eps);
				} else {
					const double range = cl.segment == model::kChest ? r.chest : r.belt;
					ASSERT_LE(std::abs(d.x), range + eps);
					ASSERT_LE(std::abs(d.y), range + eps);
					ASSERT_LE(std::abs(d.z), r.depth + eps);
					ASSERT_LE(glm::length(d - cl.surfaceOffset), eps);
					const double twist = cl.segment == model::kChest ? r.chestTwistDeg : r.beltTwistDeg;
					ASSERT_LE(std::abs(cl.angleDeg.x), twist + eps);
				}
				// The rotation is what the angles say: at most twist + tilts.
				// (the cap: its twist and the scalp's tilt under an arc of up
				// to 5 cm per axis on a crown of radius 0.055 H).
				const double angle = 2.0 * std::acos(std::min(1.0, std::abs(static_cast<double>(cl.rotation.w))));
				const double h = fake::syntheticBody(body).stature;
				const double most = cl.segment == model::kHead
							    ? r.capTwistDeg * kDeg + std::hypot(r.cap, r.cap) / (0.055 * h + fake::kCapLift)
							    : (10.0 + 2.0 * 5.0) * kDeg;
				ASSERT_LE(angle, most + 1e-9) << cl.name;
				widest[c] = glm::max(widest[c], glm::abs(cl.surfaceOffset));
			}
			for (const auto &m : p.markers) {
				const Vec3 d = m.worn - m.nominal;
				ASSERT_LE(std::abs(d.x), r.hand + eps) << m.label;
				ASSERT_LE(std::abs(d.z), r.hand + eps) << m.label;
				ASSERT_LE(std::abs(d.y), r.normal + eps) << m.label;
				widestSingle = std::max({widestSingle, std::abs(d.x), std::abs(d.z)});
			}
		}
	}
	// The draws span the ranges (not a few millimetres around the nominal).
	EXPECT_GT(widest[0].x, 0.045);
	EXPECT_GT(widest[0].z, 0.045);
	for (int c = 1; c < 3; ++c) {
		EXPECT_GT(widest[c].x, 0.045);
		EXPECT_GT(widest[c].y, 0.045);
	}
	EXPECT_GT(widestSingle, 0.018);
	// Per take: seeds differ, a seed repeats.
	const model::Skeleton sk = fake::syntheticBody(1001).skeleton;
	EXPECT_EQ(fake::drawPlacement(sk, set, 4).clusters[0].worn, fake::drawPlacement(sk, set, 4).clusters[0].worn);
	EXPECT_NE(fake::drawPlacement(sk, set, 4).clusters[0].worn, fake::drawPlacement(sk, set, 5).clusters[0].worn);
}

TEST(Placement, CapSitsOnTopOfThisBodysHead)
{
	const solve::MarkerSet set = io::loadMarkerSet("data/markersets/booth13.json");
	const int head = *set.findCluster("head");
	double lo = 1e9, hi = 0.0;
	for (uint64_t seed = 1001; seed <= 1040; ++seed) {
		const fake::Body b = fake::syntheticBody(seed);
		const fake::Placement p = fake::nominalPlacement(b.skeleton, set);
		const Vec3 cap = p.clusters[head].nominal;
		EXPECT_NEAR(cap.y, b.skeleton.tip[model::kHead].y + fake::kCapLift, 1e-12);
		lo = std::min(lo, cap.y);
		hi = std::max(hi, cap.y);
	}
	// Scaled with the player (head size), not a fixed 0.20 m over the neck.
	EXPECT_GT(hi - lo, 0.05);
	EXPECT_GT(lo, 0.20);
}

TEST(Placement, SynthesisedMarkersAreWhereTheyAreWorn)
{
	const solve::MarkerSet set = io::loadMarkerSet("data/markersets/booth13.json");
	const fake::Body b = fake::syntheticBody(1003);
	const fake::Placement p = fake::drawPlacement(b.skeleton, set, 9);
	const solve::MarkerSet worn = fake::wornMarkerSet(set, p);
	fake::RoutinePerformer r(b.skeleton, {}, 2);
	const model::Pose pose = poseAt(r, 3.0);
	fake::MarkerSynth synth(worn, {});
	const solve::MarkerFrame f = synth.frame(pose, 0, 0.0);
	ASSERT_EQ(f.markers.size(), 13u);
	ASSERT_EQ(f.segments.size(), 3u);
	for (const auto &seg : f.segments) {
		const auto &cp = p.clusters[seg.cluster];
		const Vec3 want = pose.position[cp.segment] + pose.rotation[cp.segment] * cp.worn;
		EXPECT_LT(glm::length(seg.position - want), 1e-6) << cp.name;
		// The cluster's reported rotation carries the drawn twist and tilt.
		const model::Quat rel = glm::conjugate(pose.rotation[cp.segment]) * seg.rotation;
		EXPECT_LT(glm::length(model::quatToRotvec(rel * glm::conjugate(cp.rotation))), 1e-6) << cp.name;
	}
	for (const auto &m : f.markers) {
		const auto &def = worn.markers[m.marker];
		EXPECT_LT(glm::length(m.position - (pose.position[def.segment] + pose.rotation[def.segment] * def.offsetInSegment)),
			  1e-9);
		// Not at the marker set file's offsets (the solver's assumption).
		EXPECT_GT(glm::length(def.offsetInSegment - set.markers[m.marker].offsetInSegment), 1e-3) << def.label;
	}
}

TEST(Retarget, BoneLengthsAreTheBodys)
{
	const io::JointMap map = cmuMap();
	const io::MappedClip clip(io::loadBvh("data/motions/cmu/13_18.bvh"), map, "13_18");
	for (uint64_t seed : {1001, 1002}) {
		const fake::Body b = fake::syntheticBody(seed);
		fake::RetargetedClip rc(clip, b.skeleton);
		double maxDiffFromClip = 0.0, minFootY = 1e9;
		for (int i = 0; i < rc.frameCount(); i += 7) {
			const model::Pose pose = model::forwardKinematics(b.skeleton, rc.posture(i));
			for (int s = 1; s < model::kSegmentCount; ++s) {
				const int parent = model::segmentParent(s);
				const double bone = glm::length(pose.position[s] - pose.position[parent]);
				ASSERT_NEAR(bone, glm::length(b.skeleton.offset[s]), 1e-9) << model::segmentName(s);
				maxDiffFromClip = std::max(maxDiffFromClip, std::abs(bone - glm::length(clip.skeleton().offset[s])));
			}
			// Rotations are the clip's.
			const model::Posture want = clip.posture(i), got = rc.posture(i);
			for (int j = 0; j < model::kJointCount; ++j)
				ASSERT_LT(glm::length(want.joints[j] - got.joints[j]), 1e-12);
			minFootY = std::min({minFootY, pose.position[model::kLToe].y, pose.position[model::kRToe].y});
		}
		EXPECT_GT(maxDiffFromClip, 0.01); // a different body than the clip's subject
		// Root path scaled by the hip height: the toes still reach the floor.
		EXPECT_LT(std::abs(minFootY), 0.06) << seed;
	}
}

TEST(RoutinePerformer, StepsTimesAndVariants)
{
	const fake::Body b = fake::syntheticBody(1005);
	for (uint64_t seed = 1; seed <= 20; ++seed) {
		fake::RoutinePerformer r(b.skeleton, {}, seed);
		ASSERT_EQ(r.steps().size(), 7u);
		double prevEnd = 0.0;
		for (size_t i = 0; i < r.steps().size(); ++i) {
			const auto &s = r.steps()[i];
			EXPECT_EQ(s.step, solve::kRoutine[i].step); // in the routine's order
			const double len = s.end - s.start, nominal = solve::kRoutine[i].nominalSeconds;
			EXPECT_GE(len, 0.8 * nominal - 1e-9);
			EXPECT_LE(len, 1.4 * nominal + 1e-9);
			if (i > 0) {
				EXPECT_GE(s.start - prevEnd, 0.3 - 1e-9);
				EXPECT_LE(s.start - prevEnd, 1.2 + 1e-9);
			}
			EXPECT_GE(s.rangeScale, 0.7 - 1e-9);
			EXPECT_LE(s.rangeScale, 1.15 + 1e-9);
			prevEnd = s.end;
		}
		EXPECT_GT(r.duration(), 20.0 * 0.8);
		EXPECT_LT(r.duration(), 20.0 * 1.4 + 6 * 1.2 + 1.2);
	}
	fake::RoutinePerformer quick(b.skeleton, fake::parseRoutineVariant("quick"), 3);
	ASSERT_EQ(quick.steps().size(), 1u);
	EXPECT_EQ(quick.steps()[0].step, solve::RoutineStep::StandStill);
	EXPECT_LT(quick.duration(), 2.0 * 1.4 + 1.2 + 1e-9);
	fake::RoutinePerformer full(b.skeleton, {}, 3);
	fake::RoutinePerformer skipped(b.skeleton, fake::parseRoutineVariant("skip=arms,partial=head"), 3);
	EXPECT_EQ(findStep(skipped, solve::RoutineStep::Arms), nullptr);
	ASSERT_EQ(skipped.steps().size(), 6u);
	const auto *head = findStep(skipped, solve::RoutineStep::Head);
	ASSERT_NE(head, nullptr);
	EXPECT_TRUE(head->partial);
	const auto *fullHead = findStep(full, solve::RoutineStep::Head);
	EXPECT_NEAR(head->end - head->start, 0.5 * (fullHead->end - fullHead->start), 1e-9);
	EXPECT_NEAR(head->rangeScale, 0.6 * fullHead->rangeScale, 1e-9);
	// A partial head step only nods: no turn about the vertical.
	for (double t = head->start; t < head->end; t += 0.02)
		EXPECT_NEAR(skipped.posture(t).joints[model::kHead - 1].y, 0.0, 1e-12);
	// Deterministic for a seed; another seed moves differently.
	EXPECT_EQ(full.posture(7.3).joints[model::kChest - 1], fake::RoutinePerformer(b.skeleton, {}, 3).posture(7.3).joints[model::kChest - 1]);
	EXPECT_NE(full.duration(), fake::RoutinePerformer(b.skeleton, {}, 4).duration());
	EXPECT_EQ(fake::routineVariantName(fake::parseRoutineVariant("partial=head,skip=arms,bent-knees")),
		  "partial=head,skip=arms,bent-knees");
	// Strangers: every step but the first is sometimes skipped or partial;
	// bent limbs happen; the quick start is never drawn.
	std::array<int, solve::kRoutineStepCount> skips{}, partials{};
	int bentArms = 0, bentKnees = 0;
	for (uint64_t seed = 1; seed <= 400; ++seed) {
		const fake::RoutineVariant v = fake::strangerVariant(seed);
		EXPECT_FALSE(v.quick);
		for (int i = 0; i < solve::kRoutineStepCount; ++i) {
			skips[i] += v.how[i] == fake::StepHow::Skipped;
			partials[i] += v.how[i] == fake::StepHow::Partial;
		}
		bentArms += v.bentArms;
		bentKnees += v.bentKnees;
	}
	EXPECT_EQ(skips[0] + partials[0], 0);
	for (int i = 1; i < solve::kRoutineStepCount; ++i) {
		EXPECT_GT(skips[i], 15) << i;
		EXPECT_GT(partials[i], 20) << i;
	}
	EXPECT_GT(bentArms, 80);
	EXPECT_GT(bentKnees, 80);
	for (const char *bad : {"", "skip=neck", "skip", "lazy", "partial=", "bent-arms,,x"})
		EXPECT_THROW(fake::parseRoutineVariant(bad), std::invalid_argument) << bad;
}

TEST(RoutinePerformer, MovesAsTheRoutineAsks)
{
	using namespace model;
	for (uint64_t bodySeed : {1006, 1007}) {
		const fake::Body b = fake::syntheticBody(bodySeed);
		const Skeleton &sk = b.skeleton;
		for (const char *v : {"full", "bent-arms,bent-knees"}) {
			const fake::RoutineVariant variant = fake::parseRoutineVariant(v);
			const bool bent = variant.bentArms;
			fake::RoutinePerformer r(sk, variant, bodySeed);
			// Standing still: feet planted, nothing but quiet sway.
			const auto *stand = findStep(r, solve::RoutineStep::StandStill);
			const Pose p0 = poseAt(r, stand->start);
			for (double t = stand->start; t < stand->end; t += 0.05) {
				const Pose p = poseAt(r, t);
				EXPECT_LT(glm::length(p.position[kLFoot] - p0.position[kLFoot]), 0.01);
				EXPECT_LT(glm::length(p.position[kHead] - p0.position[kHead]), 0.02);
			}
			// Head: turns relative to the chest by tens of degrees.
			const auto *head = findStep(r, solve::RoutineStep::Head);
			double headMax = 0.0;
			for (double t = head->start; t < head->end; t += 0.02)
				headMax = std::max(headMax, rotvecAngle(r.posture(t).joints[kHead - 1]));
			EXPECT_GT(headMax, 0.6 * 25.0 * kDeg);
			// Trunk: chest bends on the pelvis.
			const auto *trunk = findStep(r, solve::RoutineStep::Trunk);
			double trunkMax = 0.0;
			for (double t = trunk->start; t < trunk->end; t += 0.02) {
				const Pose p = poseAt(r, t);
				trunkMax = std::max(trunkMax, rotvecAngle(quatToRotvec(glm::conjugate(p.rotation[kPelvis]) * p.rotation[kChest])));
			}
			EXPECT_GT(trunkMax, 0.6 * 40.0 * kDeg);
			// Arm circles: straight (99.8 % of the reach) unless bent, and
			// growing: the hand travels over a wide cone.
			const auto *arms = findStep(r, solve::RoutineStep::Arms);
			double minUp = 1e9, maxUp = -1e9;
			for (double u = 0.2; u < 0.85; u += 0.01) {
				const double t = arms->start + u * (arms->end - arms->start);
				const Pose p = poseAt(r, t);
				for (int s = 0; s < 2; ++s) {
					const double reach = glm::length(p.position[kLHand + 4 * s] - p.position[kLUpperArm + 4 * s]);
					if (bent) {
						EXPECT_LT(reach, 0.985 * armOf(sk, s));
					} else {
						EXPECT_NEAR(reach, 0.998 * armOf(sk, s), 1e-6);
					}
				}
				const Vec3 d = p.position[kLHand] - p.position[kLUpperArm];
				minUp = std::min(minUp, d.y / glm::length(d));
				maxUp = std::max(maxUp, d.y / glm::length(d));
			}
			EXPECT_GT(maxUp - minUp, 2.0 * std::sin(30.0 * kDeg));
			// Leg swings: the swinging foot leaves the floor, the leg straight
			// unless bent, the standing foot planted.
			for (int side = 0; side < 2; ++side) {
				const auto *leg = findStep(r, side == 0 ? solve::RoutineStep::LeftLeg : solve::RoutineStep::RightLeg);
				const int swing = kLThigh + 4 * side, stand = kLThigh + 4 * (1 - side);
				const Pose start = poseAt(r, leg->start);
				double lift = 0.0, minKnee = 1e9, maxKnee = 0.0;
				for (double u = 0.15; u < 0.85; u += 0.01) {
					const double t = leg->start + u * (leg->end - leg->start);
					const Pose p = poseAt(r, t);
					lift = std::max(lift, p.position[swing + 2].y - start.position[swing + 2].y);
					EXPECT_LT(glm::length(p.position[stand + 2] - start.position[stand + 2]), 0.005);
					const double knee = rotvecAngle(r.posture(t).joints[swing]);
					minKnee = std::min(minKnee, knee);
					maxKnee = std::max(maxKnee, knee);
				}
				EXPECT_GT(lift, 0.04);
				if (variant.bentKnees) {
					EXPECT_GT(minKnee, 19.0 * kDeg);
					EXPECT_LT(maxKnee, 41.0 * kDeg);
				} else {
					EXPECT_LT(maxKnee, 6.0 * kDeg);
				}
			}
			// Squat: the pelvis goes down by a fifth of the leg or more.
			const auto *squat = findStep(r, solve::RoutineStep::Squat);
			const double top = poseAt(r, squat->start).position[kPelvis].y;
			const double bottom = poseAt(r, 0.5 * (squat->start + squat->end)).position[kPelvis].y;
			EXPECT_GT(top - bottom, 0.2 * legOf(sk, 0) * 0.7);
		}
	}
}

TEST(RoutineTake, ThenAClipRetargeted)
{
	const io::JointMap map = cmuMap();
	const io::MappedClip clip(io::loadBvh("data/motions/cmu/16_47.bvh"), map, "16_47");
	const fake::Body b = fake::bodyFromSpec("cmu:02_06", map, "data");
	fake::RoutineTake take(b.skeleton, fake::parseRoutineVariant("quick"), 5, &clip, 0.0);
	EXPECT_DOUBLE_EQ(take.frameTime(), clip.frameTime());
	EXPECT_EQ(take.frameCount(), take.clipFirstFrame() + clip.frameCount());
	EXPECT_GE(take.clipStart(), take.routine().duration() + fake::RoutineTake::kBlendSeconds - 1e-9);
	// No jumps: consecutive frames stay close through the blend.
	for (int i = 1; i < take.frameCount(); ++i) {
		const model::Pose a = model::forwardKinematics(take.skeleton(), take.posture(i - 1));
		const model::Pose c = model::forwardKinematics(take.skeleton(), take.posture(i));
		ASSERT_LT(glm::length(a.position[model::kPelvis] - c.position[model::kPelvis]), 0.05) << i;
	}
	fake::RoutineTake alone(b.skeleton, {}, 5, nullptr, 100.0);
	EXPECT_LT(alone.clipStart(), 0.0);
	EXPECT_EQ(alone.clipFirstFrame(), alone.frameCount());
}

TEST(Bodies, TrueStatureIsTheStandingVertexHeight)
{
	// What a tape measure gives in doppel-fake's booth: the head's tip over
	// the floor while the routine's performer stands still (its legs at
	// 99.5 % of their length: a few millimetres lower).
	const io::JointMap map = cmuMap();
	for (const char *spec : {"synthetic:1001", "synthetic:1005", "cmu:02_06", "cmu-clip:16_47"}) {
		const fake::Body b = fake::bodyFromSpec(spec, map, "data");
		fake::RoutinePerformer r(b.skeleton, fake::parseRoutineVariant("quick"), 1);
		const model::Pose p = poseAt(r, 0.5);
		const double vertex = (p.position[model::kHead] + p.rotation[model::kHead] * b.skeleton.tip[model::kHead]).y;
		EXPECT_LT(vertex, b.stature) << spec;
		EXPECT_GT(vertex, b.stature - 0.012) << spec;
	}
}
