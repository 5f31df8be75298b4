// Host parsers and writers: BVH (parse, FK, export round trip, malformed
// input), joint maps, marker sets, marker and posture JSONL.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "../common/case_table.hpp"
#include "io/bvh.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "io/posture_jsonl.hpp"

using namespace doppel;
using model::Vec3;

namespace {

std::string slurp(const std::string &path)
{
	std::ifstream in(path);
	std::ostringstream ss;
	ss << in.rdbuf();
	return ss.str();
}

// Expect an InputError whose message contains every needle, on one line.
template <typename F> void expectError(F &&f, std::initializer_list<const char *> needles, const char *legend)
{
	try {
		f();
		ADD_FAILURE() << legend << ": no error";
	} catch (const io::InputError &e) {
		std::string m = e.what();
		EXPECT_EQ(m.find('\n'), std::string::npos) << legend << ": " << m;
		for (const char *n : needles)
			EXPECT_NE(m.find(n), std::string::npos) << legend << ": '" << n << "' not in: " << m;
	}
}

const char *kTiny = "tests/fixtures/host/tiny.bvh";

} // namespace

TEST(Bvh, ParsesTinyAndComputesFk)
{
	io::BvhClip c = io::loadBvh(kTiny);
	ASSERT_EQ(c.joints.size(), 3u);
	EXPECT_EQ(c.channelCount, 12);
	EXPECT_EQ(c.frameCount, 2);
	EXPECT_DOUBLE_EQ(c.frameTime, 0.01);
	EXPECT_TRUE(c.joints[1].hasEnd);
	EXPECT_EQ(c.find("Leg"), 2);
	// Frame 1: root at (1, 10, 0) turned 90 deg about Z; Leg offset (1,0,0)
	// becomes (0,1,0); Leg's own X rotation does not move its origin.
	io::BvhPose p = io::bvhForwardKinematics(c, 1);
	EXPECT_LT(glm::length(p.position[0] - Vec3(1, 10, 0)), 1e-12);
	EXPECT_LT(glm::length(p.position[2] - Vec3(1, 11, 0)), 1e-12);
	EXPECT_LT(glm::length(p.position[1] - Vec3(-1, 10, 0)), 1e-12);
}

TEST(Bvh, MalformedInputGivesOneLineErrors)
{
	const std::string good = slurp(kTiny);
	auto replace = [&](const std::string &from, const std::string &to) {
		std::string s = good;
		size_t i = s.find(from);
		EXPECT_NE(i, std::string::npos) << from;
		return s.replace(i, from.size(), to);
	};
	// legend: what is broken, the text, words the message must contain
	struct Case {
		const char *legend;
		std::string text;
		std::initializer_list<const char *> needles;
	} cases[] = {
		{"empty file", "", {"mem:1", "HIERARCHY"}},
		{"not BVH", "hello world", {"HIERARCHY", "hello"}},
		{"bad channel count", replace("CHANNELS 3 Zrotation Yrotation Xrotation\n\t\tEnd",
					     "CHANNELS 4 Zrotation Yrotation Xrotation Xrotation\n\t\tEnd"),
		 {"mem:9", "CHANNELS", "4 channels"}},
		{"unknown channel", replace("Zrotation Yrotation Xrotation\n\t\tEnd", "Zrotation Wrotation Xrotation\n\t\tEnd"),
		 {"CHANNELS", "Wrotation"}},
		{"bad number", replace("OFFSET 0 2 0", "OFFSET 0 two 0"), {"mem:8", "OFFSET", "two"}},
		{"nan offset", replace("OFFSET 0 2 0", "OFFSET 0 nan 0"), {"OFFSET", "finite"}},
		{"huge offset", replace("OFFSET 0 2 0", "OFFSET 0 1e308 0"), {"mem:8", "OFFSET", "out of range"}},
		{"huge motion value", replace("1 10 0 90 0 0 0 0 0 0 0 45", "1 10 0 90 0 0 0 0 0 0 0 4e6"),
		 {"mem:29", "MOTION", "out of range", "4e6"}},
		{"extra brace", replace("MOTION", "}\nMOTION"), {"mem:25", "MOTION", "got '}'"}},
		{"frame too short", replace("1 10 0 90 0 0 0 0 0 0 0 45", "1 10 0 90 0 0"),
		 {"mem:29", "MOTION", "frame 1 has 6 values, expected 12"}},
		{"frame too long", replace("1 10 0 90 0 0 0 0 0 0 0 45", "1 10 0 90 0 0 0 0 0 0 0 45 7"),
		 {"MOTION", "more than 12"}},
		{"frames count high", replace("Frames: 2", "Frames: 5"), {"Frames: says 5"}},
		{"frames count low", replace("Frames: 2", "Frames: 1"), {"more frame lines"}},
		{"negative frames", replace("Frames: 2", "Frames: -1"), {"Frames", "whole number"}},
		{"zero frame time", replace("Frame Time: 0.01", "Frame Time: 0"), {"Frame Time"}},
		{"duplicate joint", replace("JOINT Leg", "JOINT Chest"), {"duplicate joint name"}},
		{"two end sites", replace("OFFSET 0 1 0\n\t\t}", "OFFSET 0 1 0\n\t\t}\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}"),
		 {"two End Sites"}},
		{"huge frames", replace("Frames: 2", "Frames: 99999999999"), {"Frames", "1e7"}},
		// Found by fuzz_bvh: a channel count far beyond int range.
		{"huge channel count", replace("CHANNELS 6 X", "CHANNELS 11111111111111111111111111111111116 X"),
		 {"mem:5", "CHANNELS", "allowed 0, 3 or 6"}},
		{"binary junk", std::string("HIERARCHY\nROOT \x01\x02\n{\n\x7f"), {"mem:"}},
	};
	for (const Case &c : cases)
		expectError([&] { io::parseBvh(c.text, "mem"); }, c.needles, c.legend);
	expectError([] { io::loadBvh("tests/fixtures/host/bad_frames.bvh"); },
		    {"bad_frames.bvh", "MOTION", "Frames: says 3"}, "fixture");
	expectError([] { io::loadBvh("tests/fixtures/host/no_such_file.bvh"); }, {"cannot open"}, "missing file");
}

TEST(Bvh, ExportRoundTripsThroughParserAndKeepsPositions)
{
	model::Skeleton sk = model::makeSkeleton(model::Proportions{});
	std::vector<model::Posture> frames(3);
	frames[1].rootPosition = Vec3(0.2, 1.0, 0.3);
	frames[1].rootRotation = Vec3(0.1, 1.2, -0.3);
	frames[2].rootPosition = Vec3(0.0, 0.9, 0.0);
	for (int j = 0; j < model::kJointCount; ++j) {
		frames[1].joints[j] = Vec3(0.3 * std::sin(j), 0.2 * std::cos(j), 0.1 * j / 19.0);
		frames[2].joints[j] = Vec3(0.0, 1.4, 0.0); // near gimbal-lock in ZYX
	}
	std::ostringstream out;
	io::writeBvh(out, sk, frames, 1.0 / 120.0);
	io::BvhClip c = io::parseBvh(out.str(), "export");
	ASSERT_EQ(c.joints.size(), 20u);
	EXPECT_EQ(c.channelCount, 6 + 19 * 3);
	EXPECT_EQ(c.frameCount, 3);
	// Map our segments to the exported joints by name and compare FK.
	io::JointMap map;
	map.scale = 1.0;
	for (int s = 0; s < model::kSegmentCount; ++s)
		map.origin[s] = map.frame[s] = std::string(model::segmentName(s));
	io::MappedClip mc(c, map, "export");
	for (int f = 0; f < 3; ++f) {
		model::Pose a = model::forwardKinematics(sk, frames[f]);
		model::Pose b = mc.pose(f);
		for (int s = 0; s < model::kSegmentCount; ++s)
			EXPECT_LT(glm::length(a.position[s] - b.position[s]), 1e-5)
				<< "frame " << f << " " << model::segmentName(s);
	}
}

TEST(Bvh, ExportKeepsChannelsContinuous)
{
	// The root spins one and a half turns about (nearly) Z over 90 frames (away
	// from ZYX gimbal lock, where Euler channels move fast legitimately).
	model::Skeleton sk = model::makeSkeleton(model::Proportions{});
	std::vector<model::Posture> frames(91);
	for (int i = 0; i <= 90; ++i)
		frames[i].rootRotation = model::quatToRotvec(glm::angleAxis(3.0 * M_PI * i / 90.0, Vec3(0.05, 0.1, 1)));
	std::ostringstream out;
	io::writeBvh(out, sk, frames, 0.01);
	io::BvhClip c = io::parseBvh(out.str(), "spin");
	double maxJump = 0.0;
	for (int f = 1; f < c.frameCount; ++f)
		for (int k = 3; k < 6; ++k)
			maxJump = std::max(maxJump, std::abs(c.frame(f)[k] - c.frame(f - 1)[k]));
	EXPECT_LT(maxJump, 10.0); // degrees per frame; a wrap would be ~360
	// And the rotations are still right.
	io::BvhPose p = io::bvhForwardKinematics(c, 90);
	model::Quat want = glm::angleAxis(3.0 * M_PI, glm::normalize(Vec3(0.05, 0.1, 1)));
	EXPECT_LT(std::min(glm::length(p.rotation[0] - want), glm::length(p.rotation[0] + want)), 1e-5);
}

TEST(Bvh, EulerZyxInvertsComposition)
{
	const Vec3 cases[] = {{0.1, 0.2, 0.3}, {-2.0, 1.0, 3.0}, {0.0, M_PI / 2, 0.4}, {1.0, -M_PI / 2, 0.0}};
	for (const Vec3 &e : cases) {
		model::Quat q = glm::angleAxis(e.x, Vec3(0, 0, 1)) * glm::angleAxis(e.y, Vec3(0, 1, 0)) *
				glm::angleAxis(e.z, Vec3(1, 0, 0));
		Vec3 back = io::eulerZyxFromQuat(q);
		model::Quat q2 = glm::angleAxis(back.x, Vec3(0, 0, 1)) * glm::angleAxis(back.y, Vec3(0, 1, 0)) *
				 glm::angleAxis(back.z, Vec3(1, 0, 0));
		EXPECT_LT(std::min(glm::length(q - q2), glm::length(q + q2)), 1e-6);
	}
}

TEST(JointMap, CmuMapLoadsAndMatchesClip)
{
	io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	EXPECT_DOUBLE_EQ(map.scale, 0.066);
	EXPECT_EQ(map.dropFirstFrames, 1);
	io::MappedClip clip(io::loadBvh("data/motions/cmu/16_47.bvh"), map, "16_47");
	EXPECT_EQ(clip.frameCount(), 416);
	// Subject 16: thigh = |(2.406, -6.610, 0)| units.
	EXPECT_NEAR(glm::length(clip.skeleton().offset[model::kLShin]), 7.0343 * 0.066, 1e-3);
	// The pelvis is about 1 m up and the head above the chest.
	model::Pose p = clip.pose(0);
	EXPECT_GT(p.position[model::kPelvis].y, 0.9);
	EXPECT_GT(p.position[model::kHead].y, p.position[model::kChest].y - 1e-9);
}

// The CMU map puts our chest origin (the abdomen-chest joint, lower thorax)
// at CMU Spine and orients the chest by Spine, the joint whose rotation
// carries the Spine -> Spine1 bone. So the chest is a rigid segment of the
// clip: the neck base (head origin) and the clavicle origins, all at
// Spine1, are the chest origin plus the chest rotation times a constant
// offset, and our forward kinematics reproduces the clip's own joints.
TEST(JointMap, CmuChestIsRigidAndOriginsDistinct)
{
	io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	io::MappedClip clip(io::loadBvh("data/motions/cmu/16_47.bvh"), map, "16_47");
	const model::Skeleton &sk = clip.skeleton();
	// Subject 16: Hips -> Spine |(0, 2.124, -0.255)| and Spine -> Spine1
	// |(0.056, 2.144, -0.033)| units at 0.066 m.
	EXPECT_NEAR(glm::length(sk.offset[model::kChest]), 2.1392 * 0.066, 1e-3);
	EXPECT_NEAR(glm::length(sk.offset[model::kHead]), 2.1448 * 0.066, 1e-3);
	EXPECT_EQ(sk.offset[model::kLClavicle], sk.offset[model::kHead]);
	EXPECT_EQ(sk.offset[model::kAbdomen], Vec3(0.0)); // LowerBack sits on Hips
	const int chain[] = {model::kAbdomen, model::kChest, model::kHead, model::kLClavicle,
			     model::kRClavicle, model::kLUpperArm, model::kRUpperArm, model::kLForearm,
			     model::kRForearm, model::kLHand, model::kRHand};
	for (int i : {0, 137, 415}) {
		model::Pose truth = clip.pose(i);
		model::Pose fk = model::forwardKinematics(sk, clip.posture(i));
		for (int s : chain)
			EXPECT_LT(glm::length(fk.position[s] - truth.position[s]), 1e-6)
				<< "frame " << i << " " << model::segmentName(s);
		EXPECT_GT(glm::length(truth.position[model::kHead] - truth.position[model::kChest]), 0.13);
		EXPECT_GT(glm::length(truth.position[model::kChest] - truth.position[model::kAbdomen]), 0.13);
	}
}

TEST(JointMap, Malformed)
{
	const std::string good = slurp("data/jointmaps/cmu.json");
	auto replace = [&](const std::string &from, const std::string &to) {
		std::string s = good;
		size_t i = s.find(from);
		EXPECT_NE(i, std::string::npos) << from;
		return s.replace(i, from.size(), to);
	};
	expectError([&] { io::parseJointMap(replace("\"scale_m_per_unit\": 0.066", "\"scale_m_per_unit\": -1"), "m"); },
		    {"m: scale_m_per_unit", "out of range"}, "negative scale");
	expectError([&] { io::parseJointMap(replace("\"rtoe\":", "\"rtoes\":"), "m"); },
		    {"segments.rtoes", "not a human-model segment"}, "bad segment name");
	expectError([&] { io::parseJointMap(replace("{ \"origin\": \"Hips\" }", "{ }"), "m"); },
		    {"segments.pelvis.origin", "missing"}, "missing origin");
	expectError([&] { io::parseJointMap("{", "m"); }, {"m: JSON", "syntax error"}, "bad json");
	io::JointMap map = io::parseJointMap(replace("\"origin\": \"Spine\"", "\"origin\": \"Spine9\""), "m");
	expectError([&] { io::MappedClip(io::loadBvh("data/motions/cmu/16_47.bvh"), map, "clip"); },
		    {"clip", "chest", "Spine9", "not a joint"}, "joint not in clip");
}

TEST(JointMap, MappedClipRejectsSkeletonsNoBodyHas)
{
	io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	const std::string good = slurp("data/motions/cmu/16_47.bvh");
	// Every OFFSET zero: limb bones of no length (the solver would divide by them).
	std::string zero;
	{
		std::istringstream in(good);
		std::string line;
		bool motion = false;
		while (std::getline(in, line)) {
			motion = motion || line.rfind("MOTION", 0) == 0;
			size_t at = line.find("OFFSET");
			if (!motion && at != std::string::npos)
				line = line.substr(0, at) + "OFFSET 0 0 0";
			zero += line + "\n";
		}
	}
	expectError([&] { io::MappedClip(io::parseBvh(zero, "z.bvh"), map, "z.bvh"); },
		    {"z.bvh", "lforearm", "zero length"}, "zero offsets");
	// A scale that makes the body kilometres tall.
	io::JointMap huge = map;
	huge.scale = 1000.0;
	expectError([&] { io::MappedClip(io::parseBvh(good, "h.bvh"), huge, "h.bvh"); },
		    {"h.bvh", "m/unit", "wrong scale"}, "huge scale");
	// A root position 1e5 units out (6.6 km at 0.066 m/unit).
	std::string far = good;
	size_t motion = far.find("Frame Time:");
	size_t line = far.find('\n', motion) + 1;
	far.replace(line, far.find(' ', line) - line, "100000");
	expectError([&] { io::MappedClip(io::parseBvh(far, "f.bvh"), map, "f.bvh"); },
		    {"f.bvh", "MOTION: frame 0", "Hips", "1 km"}, "far root");
}

TEST(MarkerSet, Booth13Loads)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	EXPECT_EQ(ms.name, "booth13");
	ASSERT_EQ(ms.clusters.size(), 3u);
	EXPECT_EQ(ms.clusters[0].name, "head");
	EXPECT_EQ(ms.clusters[2].segment, model::kPelvis);
	ASSERT_EQ(ms.markers.size(), 13u);
	EXPECT_EQ(ms.markers[*ms.findLabel("lhand")].wireId, 9);
	EXPECT_EQ(ms.singleMarkerOn(model::kRFoot), ms.findLabel("rfoot"));
	for (const auto &c : ms.clusters)
		EXPECT_EQ(c.markers.size(), 3u);
	// Cluster marker offsets include the cluster origin.
	const auto &ha = ms.markers[*ms.findLabel("head_a")];
	EXPECT_LT(glm::length(ha.offsetInSegment - Vec3(-0.0657, 0.342, -0.0285)), 1e-12);
	// Placement ranges: clusters +-5 cm, gloves and shoes +-2 cm; the cap
	// sits 15 mm over the vertex, moved with the head by placedOnBody.
	EXPECT_DOUBLE_EQ(ms.clusters[1].placementRange, 0.05);
	EXPECT_DOUBLE_EQ(ms.markers[*ms.findLabel("lhand")].placementRange, 0.02);
	EXPECT_DOUBLE_EQ(ms.clusters[0].aboveVertex, 0.015);
	EXPECT_LT(ms.clusters[1].aboveVertex, 0.0);
	model::Skeleton body = model::makeSkeleton({});
	body.tip[model::kHead] = Vec3(0.0, 0.25, 0.0);
	const solve::MarkerSet on = solve::placedOnBody(ms, body);
	EXPECT_NEAR(on.clusters[0].originInSegment.y, 0.265, 1e-12);
	EXPECT_NEAR(on.markers[*on.findLabel("head_a")].offsetInSegment.y, 0.265, 1e-12);
	EXPECT_EQ(on.clusters[1].originInSegment, ms.clusters[1].originInSegment);
}

TEST(MarkerSet, Malformed)
{
	const std::string good = slurp("data/markersets/booth13.json");
	auto replace = [&](const std::string &from, const std::string &to) {
		std::string s = good;
		size_t i = s.find(from);
		EXPECT_NE(i, std::string::npos) << from;
		return s.replace(i, from.size(), to);
	};
	struct Case {
		const char *legend;
		std::string text;
		std::initializer_list<const char *> needles;
	} cases[] = {
		{"wrong format", replace("\"doppel-markerset\"", "\"doppel-calibration\""), {"ms: format"}},
		{"version 2", replace("\"version\": 1", "\"version\": 2"), {"ms: version"}},
		{"unknown segment", replace("\"human_segment\": \"lhand\"", "\"human_segment\": \"lpaw\""),
		 {"markers[9].human_segment", "lpaw"}},
		{"duplicate wire id", replace("\"wire_id\": 12", "\"wire_id\": 11"), {"markers[12].wire_id", "duplicate"}},
		{"wire id too big", replace("\"wire_id\": 12", "\"wire_id\": 255"), {"markers[12].wire_id", "out of range"}},
		{"fractional wire id", replace("\"wire_id\": 12", "\"wire_id\": 1.5"), {"markers[12].wire_id", "integer"}},
		{"duplicate label", replace("\"label\": \"rfoot\"", "\"label\": \"lfoot\""), {"markers[12].label", "duplicate"}},
		{"unknown cluster", replace("\"cluster\": \"head\",   \"p\": [-0.0657", "\"cluster\": \"hat\",   \"p\": [-0.0657"),
		 {"markers[0].cluster", "hat"}},
		{"short vector", replace("[ 0.0, 0.0, 0.07], \"placement", "[ 0.0, 0.07], \"placement"), {"nominal_offset_in_segment", "3 numbers"}},
		{"far marker", replace("[ 0.05, 0.02, 0.0]", "[ 5.0, 0.02, 0.0]"), {"nominal_offset_in_segment[0]", "out of range"}},
		{"string number", replace("[ 0.05, 0.02, 0.0]", "[ \"0.05\", 0.02, 0.0]"), {"expected a number"}},
		{"cluster of two", [&] {
			 std::string t = replace("{ \"label\": \"head_c\",   \"wire_id\": 2,  \"cluster\": \"head\",",
						 "{ \"label\": \"head_c\",   \"wire_id\": 2,  \"human_segment\": \"head\", \"nominal_offset_in_segment\": [0,0,0], \"x\": \"head\",");
			 std::string from = "[\"head_a\", \"head_b\", \"head_c\"]";
			 return t.replace(t.find(from), from.size(), "[\"head_a\", \"head_b\"]");
		 }(),
		 {"clusters[0]", "2 markers"}},
		{"cluster list mismatch", replace("\"markers\": [\"chest_a\", \"chest_b\", \"chest_c\"]", "\"markers\": [\"chest_a\", \"chest_b\", \"head_c\"]"),
		 {"clusters[1].markers", "does not match"}},
		{"bad human_segments", replace("\"rfoot\", \"rtoe\"]", "\"rtoe\", \"rfoot\"]"), {"human_segments[18]"}},
		{"truncated", good.substr(0, good.size() / 2), {"ms: JSON", "syntax error"}},
		{"not an object", "[1,2,3]", {"ms: ", "expected an object"}},
		{"placement range too big", replace("\"placement_range_m\": 0.05,", "\"placement_range_m\": 0.5,"),
		 {"clusters[0].placement_range_m", "out of range"}},
		{"vertex cap on the chest", replace("\"nominal_origin_in_segment\": [0.0, 0.18, -0.12],",
						    "\"nominal_origin_in_segment\": [0.0, 0.18, -0.12], \"above_vertex_m\": 0.01,"),
		 {"clusters[1].above_vertex_m", "head"}},
		{"range on a cluster marker", replace("\"cluster\": \"head\",   \"p\": [-0.0657, 0.0,    -0.0185] }",
						      "\"cluster\": \"head\",   \"p\": [-0.0657, 0.0,    -0.0185], \"placement_range_m\": 0.01 }"),
		 {"markers[0].placement_range_m"}},
	};
	for (const Case &c : cases)
		expectError([&] { io::parseMarkerSet(c.text, "ms"); }, c.needles, c.legend);
}

// The marker-set table the box's reader agrees on
// (tests/fixtures/markersets/cases.tsv; firmware test Markerset.SharedTable).
TEST(MarkerSet, SharedTableAgreesWithTheBox)
{
	const auto rows = doppel::test::readCaseTable("tests/fixtures/markersets/cases.tsv");
	for (const auto &c : rows) {
		std::string err;
		try {
			io::loadMarkerSet(c.file);
		} catch (const io::InputError &e) {
			err = e.what();
		}
		if (c.expect.empty())
			EXPECT_EQ(err, "") << c.legend;
		else
			EXPECT_NE(err.find(c.expect), std::string::npos) << c.legend << ": " << err;
	}
	EXPECT_GE(rows.size(), 8u);
}

TEST(MarkerJsonl, RoundTripAndDesignExample)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	// The example line of DESIGN.md.
	const std::string example =
		"{\"frame\":120,\"t\":1.2,\"markers\":[{\"id\":7,\"label\":\"lhand\",\"p\":[0.31,1.02,0.12],\"cams\":3,\"res_mm\":0.4}],"
		"\"segments\":[{\"label\":\"pelvis\",\"p\":[0,0.95,0],\"q\":[0,0,0,1],\"err_mm\":0.6}]}";
	solve::MarkerFrame f = io::parseMarkerLine(example, ms, "x:1");
	EXPECT_EQ(f.frame, 120);
	EXPECT_DOUBLE_EQ(f.t, 1.2);
	ASSERT_EQ(f.markers.size(), 1u);
	EXPECT_EQ(f.markers[0].marker, *ms.findLabel("lhand"));
	EXPECT_EQ(f.markers[0].cameras, 3);
	ASSERT_EQ(f.segments.size(), 1u);
	EXPECT_EQ(f.segments[0].cluster, 2);
	// Unlabelled marker.
	solve::MarkerFrame g = io::parseMarkerLine(
		"{\"frame\":1,\"t\":0.01,\"markers\":[{\"id\":3,\"label\":null,\"p\":[1,2,3]}]}", ms, "x:2");
	EXPECT_EQ(g.markers[0].marker, -1);
	// Round trip.
	solve::MarkerFrame h = io::parseMarkerLine(io::formatMarkerLine(f, ms), ms, "x:3");
	EXPECT_LT(glm::length(h.markers[0].position - f.markers[0].position), 1e-6);
	EXPECT_EQ(h.segments[0].cluster, f.segments[0].cluster);
	EXPECT_NEAR(h.segments[0].errorMm, 0.6, 1e-9);
	// The writer refuses what the reader would reject.
	f.markers[0].position.x = INFINITY;
	expectError([&] { io::formatMarkerLine(f, ms); }, {"marker frame 120", "lhand.p", "not writable"}, "inf");
	f.markers[0].position.x = 150.0;
	expectError([&] { io::formatMarkerLine(f, ms); }, {"lhand.p", "not writable"}, "beyond 100 m");
}

TEST(MarkerJsonl, Malformed)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	struct Case {
		const char *legend;
		const char *line;
		std::initializer_list<const char *> needles;
	} cases[] = {
		{"not json", "{\"frame\":", {"f:9: JSON", "syntax error"}},
		// Found by fuzz_marker_jsonl: nlohmann throws out_of_range, not
		// parse_error, for a number it cannot hold.
		{"number overflow", "{\"frame\":1,\"t\":-0.01e351,\"markers\":[]}", {"f:9: JSON", "number out of range"}},
		{"array", "[1]", {"f:9: JSON", "object"}},
		// Issue 16: duplicate keys were read as the last value here and the
		// first in cJSON; trailing bytes were ignored by some readers.
		{"duplicate key", "{\"frame\":1,\"frame\":2,\"t\":0,\"markers\":[]}", {"f:9: JSON", "duplicate key \"frame\""}},
		{"nested duplicate key", "{\"frame\":1,\"t\":0,\"markers\":[{\"id\":1,\"id\":2,\"label\":null,\"p\":[0,0,0]}]}",
		 {"f:9: JSON", "duplicate key \"id\""}},
		{"trailing bytes", "{\"frame\":1,\"t\":0,\"markers\":[]} x", {"f:9: JSON", "syntax error"}},
		{"no frame", "{\"t\":0,\"markers\":[]}", {"f:9: frame", "missing"}},
		{"float frame", "{\"frame\":1.5,\"t\":0,\"markers\":[]}", {"frame", "integer"}},
		{"negative frame", "{\"frame\":-1,\"t\":0,\"markers\":[]}", {"frame", "out of range"}},
		{"markers not array", "{\"frame\":1,\"t\":0,\"markers\":{}}", {"markers", "array"}},
		{"unknown label", "{\"frame\":1,\"t\":0,\"markers\":[{\"id\":1,\"label\":\"lelbow\",\"p\":[0,0,0]}]}",
		 {"markers[0].label", "lelbow", "booth13"}},
		{"p too short", "{\"frame\":1,\"t\":0,\"markers\":[{\"id\":1,\"label\":null,\"p\":[0,0]}]}", {"markers[0].p"}},
		{"p far away", "{\"frame\":1,\"t\":0,\"markers\":[{\"id\":1,\"label\":null,\"p\":[0,1e9,0]}]}",
		 {"markers[0].p[1]", "out of range"}},
		{"label number", "{\"frame\":1,\"t\":0,\"markers\":[{\"id\":1,\"label\":5,\"p\":[0,0,0]}]}",
		 {"markers[0].label", "string"}},
		{"bad quaternion", "{\"frame\":1,\"t\":0,\"markers\":[],\"segments\":[{\"label\":\"head\",\"p\":[0,0,0],\"q\":[0,0,0,0.5]}]}",
		 {"segments[0].q", "unit quaternion"}},
		{"unknown segment", "{\"frame\":1,\"t\":0,\"markers\":[],\"segments\":[{\"label\":\"lhand\",\"p\":[0,0,0],\"q\":[0,0,0,1]}]}",
		 {"segments[0].label", "not a cluster"}},
		// Issue 16, bad case 6: a decoy lhand 0.5 m from the real one.
		{"label twice", "{\"frame\":1,\"t\":0,\"markers\":[{\"id\":1,\"label\":\"lhand\",\"p\":[0,1,0]},"
				"{\"id\":2,\"label\":\"lhand\",\"p\":[0.5,1,0]}]}",
		 {"f:9: markers", "lhand", "two markers"}},
	};
	for (const Case &c : cases)
		expectError([&] { io::parseMarkerLine(c.line, ms, "f:9"); }, c.needles, c.legend);
	// Repeated frames and time going backwards (issue 16, weak class).
	struct Sequence {
		const char *legend;
		const char *text;
		std::initializer_list<const char *> needles;
	} sequences[] = {
		{"repeated frame", "{\"frame\":1,\"t\":0,\"markers\":[]}\n{\"frame\":1,\"t\":0,\"markers\":[]}\n",
		 {"s.jsonl:2: frame", "repeated"}},
		{"frame numbers back", "{\"frame\":5,\"t\":0,\"markers\":[]}\n{\"frame\":4,\"t\":0.01,\"markers\":[]}\n",
		 {"s.jsonl:2: frame", "4", "5"}},
		{"time back", "{\"frame\":1,\"t\":0.5,\"markers\":[]}\n{\"frame\":2,\"t\":0.49,\"markers\":[]}\n",
		 {"s.jsonl:2: t", "not after"}},
	};
	for (const Sequence &c : sequences) {
		std::istringstream in(c.text);
		expectError([&] { io::readMarkerJsonl(in, ms, "s.jsonl"); }, c.needles, c.legend);
	}
	// A file without newlines is not read whole into one line (issue 16:
	// overlong lines), and a NUL inside a line is refused.
	{
		std::istringstream in("{\"frame\":0,\"t\":0,\"markers\":[]}\n" + std::string(3u << 20, ' ') + "x\n");
		expectError([&] { io::readMarkerJsonl(in, ms, "s.jsonl"); }, {"s.jsonl:2: line", "longer than 1048576 bytes"},
			    "overlong line");
	}
	{
		std::string text = "{\"frame\":0,\"t\":0,\"markers\":[]}";
		text += '\0';
		text += "junk\n";
		std::istringstream in(text);
		expectError([&] { io::readMarkerJsonl(in, ms, "s.jsonl"); }, {"s.jsonl:1: JSON", "NUL byte"}, "NUL in a line");
	}
	std::ifstream in("tests/fixtures/host/bad_markers.jsonl");
	expectError([&] { io::readMarkerJsonl(in, ms, "bad_markers.jsonl"); },
		    {"bad_markers.jsonl:2", "label", "lelbow"}, "fixture");
}

TEST(PostureJsonl, RoundTrip)
{
	io::PostureRecord r;
	r.frame = 17;
	r.t = 0.17;
	for (int s = 0; s < model::kSegmentCount; ++s)
		r.origins[s] = Vec3(s, -s, 0.5 * s);
	for (int j = 0; j < model::kJointCount; ++j)
		r.posture.joints[j] = Vec3(0.01 * j, 0.0, -0.02 * j);
	r.posture.rootPosition = Vec3(1, 2, 3);
	std::array<double, model::kSegmentCount> conf{};
	conf.fill(0.5);
	r.confidence = conf;
	io::PostureRecord b = io::parsePostureLine(io::formatPostureLine(r), "p:1");
	EXPECT_EQ(b.frame, 17);
	EXPECT_LT(glm::length(b.origins[19] - r.origins[19]), 1e-6);
	EXPECT_LT(glm::length(b.posture.joints[18] - r.posture.joints[18]), 1e-6);
	ASSERT_TRUE(b.confidence);
	EXPECT_DOUBLE_EQ((*b.confidence)[3], 0.5);
	expectError([] { io::parsePostureLine("{\"frame\":1,\"t\":0,\"origins\":{}}", "p:2"); },
		    {"p:2", "joints", "missing"}, "no joints");
	// The writer refuses what the reader would reject (nan is not JSON).
	r.origins[model::kLShin].y = NAN;
	expectError([&] { io::formatPostureLine(r); }, {"posture frame 17", "origins.lshin", "not writable"}, "nan");
	r.origins[model::kLShin].y = 0.0;
	r.posture.joints[model::kLUpperArm - 1].x = 1e300;
	expectError([&] { io::formatPostureLine(r); }, {"joints.lupperarm", "not writable"}, "huge");
}
