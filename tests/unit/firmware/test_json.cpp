// calibration.json and marker-set readers: valid files, and one-line errors
// naming the file, the key and the problem for broken ones.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <string>

#include "../common/case_table.hpp"

extern "C" {
#include "vision/calib_json.h"
#include "vision/markerset.h"
}

namespace {

const char *kCalib = R"({ "format": "doppel-calibration", "version": 1,
  "cameras": [ { "id": 0, "serial": "M12345", "width": 640, "height": 480,
                 "K": [750,0,320, 0,751,240, 0,0,1], "dist": [-0.1,0.01,0,0,0],
                 "R": [1,0,0, 0,1,0, 0,0,1], "t": [0,-1,3], "rms_px": 0.12, "extra": [1] },
               { "id": 2, "width": 640, "height": 480,
                 "K": [750,0,320, 0,750,240, 0,0,1], "dist": [0,0,0,0,0],
                 "R": [0,0,1, 0,1,0, -1,0,0], "t": [0,-1,3] } ],
  "world": { "up": "+y", "board": "board.json", "floor_view": 17 } })";

std::string replace(std::string s, const std::string &from, const std::string &to)
{
	size_t at = s.find(from);
	EXPECT_NE(at, std::string::npos) << from;
	if (at != std::string::npos)
		s.replace(at, from.size(), to);
	return s;
}

TEST(CalibJson, ParsesTheDesignExample)
{
	calib c;
	char err[256];
	ASSERT_EQ(calib_json_parse(kCalib, strlen(kCalib), "rig.json", &c, err, sizeof(err)), 0) << err;
	ASSERT_EQ(c.ncams, 2);
	EXPECT_EQ(c.cams[0].id, 0);
	EXPECT_STREQ(c.cams[0].serial, "M12345");
	EXPECT_EQ(c.cams[0].K[4], 751);
	EXPECT_EQ(c.cams[0].dist[0], -0.1);
	EXPECT_EQ(c.cams[0].t[2], 3);
	EXPECT_EQ(c.cams[0].rms_px, 0.12);
	EXPECT_EQ(c.cams[1].id, 2);
	EXPECT_EQ(c.cams[1].R[2], 1);
}

TEST(CalibJson, BrokenFilesGiveOneLineErrors)
{
	struct {
		const char *legend, *from, *to, *message;
	} cases[] = {
		{ "short K", "\"K\": [750,0,320, 0,751,240, 0,0,1]", "\"K\": [750,0,320, 0,751,240, 0,0]",
		  "rig.json: cameras[0].K: expected 9 numbers, got 8" },
		{ "not a rotation", "\"R\": [1,0,0, 0,1,0, 0,0,1]", "\"R\": [1,0,0, 0,1,0, 0,0,2]",
		  "rig.json: cameras[0].R: not a rotation (R^T R differs from I by 3)" },
		{ "reflection", "\"R\": [1,0,0, 0,1,0, 0,0,1]", "\"R\": [1,0,0, 0,1,0, 0,0,-1]",
		  "rig.json: cameras[0].R: a reflection (det -1), not a rotation" },
		{ "width zero", "\"width\": 640, \"height\": 480,\n                 \"K\": [750,0,320, 0,751",
		  "\"width\": 0, \"height\": 480,\n                 \"K\": [750,0,320, 0,751",
		  "rig.json: cameras[0].width: 0 is not an integer in 1..65535" },
		{ "duplicate id", "\"id\": 2", "\"id\": 0", "rig.json: cameras[1].id: id 0 is used twice" },
		{ "string in dist", "[-0.1,0.01,0,0,0]", "[-0.1,\"x\",0,0,0]",
		  "rig.json: cameras[0].dist: element 1 is not a finite number" },
		{ "wrong format", "doppel-calibration", "doppel-calib",
		  "rig.json: format: expected \"doppel-calibration\"" },
		{ "future version", "\"version\": 1", "\"version\": 2",
		  "rig.json: version: 2 is not an integer in 1..1" },
		{ "missing t", ", \"t\": [0,-1,3], \"rms_px\"", ", \"rms_px\"", "rig.json: cameras[0].t: missing" },
		{ "truncated JSON", "\"world\"", "\"world", "rig.json: (document): not valid JSON" },
		/* Issue 16: doppel-calib took the last of two keys, this reader the first. */
		{ "duplicate key", "\"width\": 640,", "\"width\": 640, \"width\": 320,",
		  "rig.json: cameras[0].width: duplicate key" },
		{ "duplicate top-level key", "\"version\": 1", "\"version\": 1, \"version\": 1",
		  "rig.json: version: duplicate key" },
	};
	for (auto &c : cases) {
		std::string text = replace(kCalib, c.from, c.to);
		calib cal;
		char err[256];
		EXPECT_EQ(calib_json_parse(text.data(), text.size(), "rig.json", &cal, err, sizeof(err)), -EINVAL)
			<< c.legend;
		EXPECT_STREQ(err, c.message) << c.legend;
		EXPECT_EQ(cal.ncams, 0) << c.legend;
	}
}

TEST(CalibJson, TrailingBytesAreErrors)
{
	calib cal;
	char err[256];
	std::string garbage = std::string(kCalib) + "\n{\"format\": 1}\n";
	EXPECT_EQ(calib_json_parse(garbage.data(), garbage.size(), "rig.json", &cal, err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::string(err).find("rig.json: (document): trailing bytes at byte"), std::string::npos) << err;
	std::string nul = std::string(kCalib) + '\0' + "junk";
	EXPECT_EQ(calib_json_parse(nul.data(), nul.size(), "rig.json", &cal, err, sizeof(err)), -EINVAL);
	EXPECT_NE(std::string(err).find("rig.json: (document): NUL byte at byte"), std::string::npos) << err;
	std::string spaces = std::string(kCalib) + " \n\t\r\n";
	EXPECT_EQ(calib_json_parse(spaces.data(), spaces.size(), "rig.json", &cal, err, sizeof(err)), 0) << err;
	std::string many = "{\"format\": \"doppel-calibration\", \"x\": [";
	for (int i = 0; i < 2000; i++)
		many += (i ? ",0" : "0");
	many += "]}";
	EXPECT_EQ(calib_json_parse(many.data(), many.size(), "rig.json", &cal, err, sizeof(err)), -EINVAL);
	EXPECT_STREQ(err, "rig.json: x: more than 1024 members");
}

TEST(CalibJson, SaveLoadRoundTrip)
{
	calib a, b;
	char err[256];
	ASSERT_EQ(calib_json_parse(kCalib, strlen(kCalib), "rig.json", &a, err, sizeof(err)), 0);
	std::string path = ::testing::TempDir() + "doppel_calib_roundtrip.json";
	ASSERT_EQ(calib_json_save(path.c_str(), &a), 0);
	ASSERT_EQ(calib_json_load(path.c_str(), &b, err, sizeof(err)), 0) << err;
	ASSERT_EQ(b.ncams, a.ncams);
	for (int i = 0; i < a.ncams; i++) {
		EXPECT_EQ(0, memcmp(a.cams[i].K, b.cams[i].K, sizeof(a.cams[i].K)));
		EXPECT_EQ(0, memcmp(a.cams[i].R, b.cams[i].R, sizeof(a.cams[i].R)));
		EXPECT_EQ(0, memcmp(a.cams[i].dist, b.cams[i].dist, sizeof(a.cams[i].dist)));
	}
	std::remove(path.c_str());
	EXPECT_EQ(calib_json_load("/nonexistent/calibration.json", &b, err, sizeof(err)), -ENOENT);
	EXPECT_STREQ(err, "/nonexistent/calibration.json: cannot read: No such file or directory");
}

TEST(Markerset, ReadsBooth13)
{
	markerset ms;
	char err[256];
	ASSERT_EQ(markerset_load("data/markersets/booth13.json", &ms, err, sizeof(err)), 0) << err;
	EXPECT_STREQ(ms.name, "booth13");
	EXPECT_EQ(ms.nmarkers, 13);
	ASSERT_EQ(ms.nclusters, 3);
	EXPECT_STREQ(ms.clusters[0].segment, "head");
	EXPECT_STREQ(ms.clusters[1].segment, "chest");
	EXPECT_STREQ(ms.clusters[2].segment, "pelvis");
	EXPECT_DOUBLE_EQ(ms.marker_diameter, 0.015);
	for (int i = 0; i < 13; i++)
		EXPECT_EQ(ms.markers[i].wire_id, i);
	EXPECT_EQ(ms.markers[markerset_find_wire(&ms, 9)].role, MARKERSET_ROLE_LHAND);
	EXPECT_EQ(ms.markers[markerset_find_wire(&ms, 10)].role, MARKERSET_ROLE_RHAND);
	EXPECT_EQ(ms.markers[markerset_find_wire(&ms, 11)].role, MARKERSET_ROLE_LFOOT);
	EXPECT_EQ(ms.markers[markerset_find_wire(&ms, 12)].role, MARKERSET_ROLE_RFOOT);
	EXPECT_EQ(ms.clusters[2].marker[1], 7);
	EXPECT_EQ(ms.markers[7].p[0], 0.1128);
}

TEST(Markerset, BrokenFilesGiveOneLineErrors)
{
	char *text;
	FILE *f = std::fopen("data/markersets/booth13.json", "rb");
	ASSERT_TRUE(f);
	std::string base;
	char buf[4096];
	size_t n;
	while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0)
		base.append(buf, n);
	std::fclose(f);
	(void)text;
	struct {
		const char *legend, *from, *to, *message;
	} cases[] = {
		{ "side length disagrees", "\"ab\": 0.120", "\"ab\": 0.125",
		  "booth13.json: clusters[0].side_lengths_m.ab: cluster \"head\": 0.1250 m, but the marker "
		  "coordinates give 0.1200 m" },
		{ "unknown cluster", "\"cluster\": \"head\",   \"p\": [-0.0657", "\"cluster\": \"hat\",   \"p\": [-0.0657",
		  "booth13.json: markers[0].cluster: no cluster \"hat\"" },
		{ "duplicate wire id", "\"wire_id\": 12", "\"wire_id\": 11",
		  "booth13.json: markers[12].wire_id: wire id 11 is used twice" },
		{ "wire id out of range", "\"wire_id\": 12", "\"wire_id\": 255",
		  "booth13.json: markers[12].wire_id: 255 is not an integer in 0..254" },
		{ "short p", "[ 0.0543, 0.0,    -0.0185]", "[ 0.0543, 0.0]",
		  "booth13.json: markers[1].p: expected 3 numbers, got 2" },
		{ "wrong format", "doppel-markerset", "doppel-markers",
		  "booth13.json: format: expected \"doppel-markerset\"" },
	};
	for (auto &c : cases) {
		std::string t = replace(base, c.from, c.to);
		markerset ms;
		char err[256];
		EXPECT_EQ(markerset_parse(t.data(), t.size(), "booth13.json", &ms, err, sizeof(err)), -EINVAL)
			<< c.legend;
		EXPECT_STREQ(err, c.message) << c.legend;
	}
}

} // namespace

/* The table of calibration files that the box's reader and doppel-calib's
 * must agree on (tests/fixtures/calibration/cases.tsv; the calibration-rig
 * test CalibJsonShared.AgreesWithTheBox reads the same table). */
TEST(CalibJson, SharedPlausibilityTable)
{
	const std::string dir = "tests/fixtures/calibration/";
	const auto rows = doppel::test::readCaseTable(dir + "cases.tsv");
	for (const auto &c : rows) {
		calib cal;
		char err[256];
		int rc = calib_json_load((dir + c.file).c_str(), &cal, err, sizeof err);
		if (c.expect.empty()) {
			EXPECT_EQ(rc, 0) << c.legend << ": " << err;
		} else {
			EXPECT_EQ(rc, -EINVAL) << c.legend;
			EXPECT_NE(std::string(err).find(c.expect), std::string::npos) << c.legend << ": " << err;
			EXPECT_EQ(std::string(err).find('\n'), std::string::npos) << err;
		}
	}
	EXPECT_GE(rows.size(), 10u);
}

/* The marker-set table the host's reader agrees on
 * (tests/fixtures/markersets/cases.tsv; host test
 * MarkerSet.SharedTableAgreesWithTheBox). */
TEST(Markerset, SharedTable)
{
	const auto rows = doppel::test::readCaseTable("tests/fixtures/markersets/cases.tsv");
	for (const auto &c : rows) {
		markerset ms;
		char err[512];
		int rc = markerset_load(c.file.c_str(), &ms, err, sizeof err);
		if (c.expect.empty()) {
			EXPECT_EQ(rc, 0) << c.legend << ": " << err;
		} else {
			EXPECT_EQ(rc, -EINVAL) << c.legend;
			EXPECT_NE(std::string(err).find(c.expect), std::string::npos) << c.legend << ": " << err;
		}
	}
	EXPECT_GE(rows.size(), 8u);
}
