// Bad input gives one clear error line; degenerate data is refused.
#include "../common/case_table.hpp"
#include "booth_scene.h"
#include "doppel/calib/calibration_io.h"
#include "doppel/calib/error.h"
#include "doppel/calib/solve.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>

using namespace doppel::calib;
using namespace doppel::calib::test;
namespace fs = std::filesystem;

namespace
{

std::string tempDir(const std::string &name)
{
	const fs::path p = fs::temp_directory_path() /
	                   ("doppel-calib-" + name + "-" + std::to_string(::getpid()));
	fs::remove_all(p);
	fs::create_directories(p);
	return p.string();
}

// Runs f, expects an Error whose one-line message contains every needle.
template <typename F> void expectError(F f, std::initializer_list<const char *> needles)
{
	try {
		f();
		ADD_FAILURE() << "no error";
	} catch (const Error &e) {
		const std::string m = e.what();
		std::printf("  error: %s\n", m.c_str());
		EXPECT_EQ(m.find('\n'), std::string::npos) << m;
		for (const char *n : needles)
			EXPECT_NE(m.find(n), std::string::npos)
			        << "missing '" << n << "' in: " << m;
	}
}

// Exact corners as detections, for the frames and cameras chosen by `keep`.
DetectionSet exactCorners(const BoothScene &s, const std::vector<Pose> &worldFromBoard)
{
	DetectionSet ds;
	ds.dir = "synthetic";
	for (size_t c = 0; c < s.cams.size(); ++c) {
		ds.cameras.push_back(static_cast<int>(c));
		for (size_t f = 0; f < worldFromBoard.size(); ++f) {
			ViewDetections v;
			v.cam = static_cast<int>(c);
			v.frame = static_cast<int>(f);
			v.width = s.cams[c].width;
			v.height = s.cams[c].height;
			const Pose bc = s.worldToCam[c] * worldFromBoard[f];
			if (bc.R(2, 2) > 0) // board seen from behind
				continue;
			for (const auto &tc : trueCorners(s.board, s.cams[c], bc, 4.0)) {
				TagDetection t;
				t.id = tc.id;
				t.corners = tc.px;
				v.tags.push_back(t);
			}
			ds.views.push_back(v);
		}
	}
	return ds;
}

std::string boothDir()
{
	return renderBoothScene(makeBoothScene(), fixtureRoot() + "/booth");
}

} // namespace

TEST(CalibBadInput, BlankImages)
{
	const std::string dir = tempDir("blank");
	for (int c = 0; c < 3; ++c) {
		fs::create_directories(dir + "/cam" + std::to_string(c));
		for (int f = 0; f < 3; ++f) {
			char name[64];
			std::snprintf(name, sizeof name, "/cam%d/%06d.pgm", c, f);
			cv::imwrite(dir + name,
			            cv::Mat(480, 640, CV_8U, cv::Scalar(c == 0 ? 0 : 128)));
		}
	}
	const Board b = makeBoard({});
	expectError([&] { detectFrames(scanFrameFolder(dir), b, "board.json"); },
	            {"/cam0: no tag36h11 tags found in any of 3 images"});
	fs::remove_all(dir);
}

TEST(CalibBadInput, FrameFolderProblems)
{
	const std::string dir = tempDir("folder");
	expectError([&] { scanFrameFolder(dir + "/nope"); }, {"nope: frame folder not found"});
	expectError([&] { scanFrameFolder(dir); }, {"no camera folders (expected"});
	fs::create_directories(dir + "/cam0");
	expectError([&] { scanFrameFolder(dir); }, {"cam0: no frames"});
	std::ofstream(dir + "/cam0/000000.pgm") << "P5\n2 2\n65535\n12345678"; // 16-bit PGM
	const FrameFolder ff = scanFrameFolder(dir);
	expectError([&] { loadGray(ff.frames.at(0).at(0)); },
	            {"000000.pgm: pixel depth: expected 8-bit, got 16-bit"});
	std::ofstream(dir + "/cam0/000000.pgm", std::ios::trunc) << "garbage";
	expectError([&] { loadGray(dir + "/cam0/000000.pgm"); },
	            {"000000.pgm: not a readable PGM or PNG"});
	fs::remove_all(dir);
}

TEST(CalibBadInput, TooFewTagsPerView)
{
	// A one-tag board: every view has a single tag, below --min-tags 2.
	BoothScene s = makeBoothScene();
	BoardSpec spec;
	spec.rows = spec.cols = 1;
	s.board = makeBoard(spec);
	const DetectionSet ds = exactCorners(s, s.worldFromBoard);
	SolveOptions o;
	expectError([&] { solveRig(ds, s.board, o); },
	            {"synthetic/cam0: only 0 views with at least 2 tags (need 4)"});
}

TEST(CalibBadInput, BoardWithOtherIds)
{
	const std::string dir = boothDir();
	BoardSpec spec;
	spec.firstId = 100;
	const Board other = makeBoard(spec);
	expectError([&] { detectFrames(scanFrameFolder(dir), other, "other.json"); },
	            {"other.json: ids 100..119 match none of the", "wrong board file?"});
}

TEST(CalibBadInput, BoardWithOtherLayout)
{
	// Same ids, but the gap is 30 mm instead of 25: geometry does not fit.
	const std::string dir = boothDir();
	BoardSpec spec;
	spec.gap = 0.030;
	const Board other = makeBoard(spec);
	const DetectionSet ds = detectFrames(scanFrameFolder(dir), other, "other.json");
	SolveOptions o;
	o.boardPath = "other.json";
	expectError([&] { solveRig(ds, other, o); },
	            {"other.json: layout does not fit the views of", "gap_m"});
}

TEST(CalibBadInput, DegenerateParallelViewsRefused)
{
	// Every view is the same fronto-parallel board, only translated: focal
	// length and distance cannot be separated.
	const BoothScene s = makeBoothScene();
	std::vector<Pose> poses;
	const Pose camFromWorld = s.worldToCam[0];
	for (int i = 0; i < 8; ++i) {
		Pose bc;
		bc.R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
		bc.t = {0.05 * (i % 3) - 0.05, 0.04 * (i % 2), 2.0 + 0.05 * i};
		poses.push_back(camFromWorld.inverse() * bc);
	}
	const DetectionSet ds = exactCorners(s, poses);
	DetectionSet cam0;
	cam0.dir = ds.dir;
	cam0.cameras = {0};
	for (const auto &v : ds.views)
		if (v.cam == 0)
			cam0.views.push_back(v);
	SolveOptions o;
	expectError([&] { solveRig(cam0, s.board, o); }, {"synthetic/cam0: degenerate views"});
}

TEST(CalibBadInput, DisconnectedCameraRefused)
{
	// Camera 2 only sees its own close views: nothing ties it to the rig.
	const BoothScene s = makeBoothScene();
	DetectionSet ds = exactCorners(s, s.worldFromBoard);
	ds.views.erase(
	        std::remove_if(ds.views.begin(), ds.views.end(),
	                       [](const ViewDetections &v) { return v.cam == 2 && v.frame < 33; }),
	        ds.views.end());
	SolveOptions o;
	expectError([&] { solveRig(ds, s.board, o); }, {"cam2: shares no view"});
}

TEST(CalibBadInput, MissingFloorView)
{
	const BoothScene s = makeBoothScene();
	const DetectionSet ds = exactCorners(s, s.worldFromBoard);
	SolveOptions o;
	o.floorView = 999;
	expectError([&] { solveRig(ds, s.board, o); }, {"floor view: frame 999 has no view"});
}

// The table of calibration files that doppel-calib's reader and the box's
// must agree on (tests/fixtures/calibration/cases.tsv; the firmware test
// CalibJson.SharedPlausibilityTable reads the same table).
TEST(CalibJsonShared, AgreesWithTheBox)
{
	const std::string dir = "tests/fixtures/calibration/";
	const auto rows = doppel::test::readCaseTable(dir + "cases.tsv");
	for (const auto &c : rows) {
		std::string err;
		try {
			doppel::calib::loadCalibrationJson(dir + c.file);
		} catch (const doppel::calib::Error &e) {
			err = e.what();
		}
		if (c.expect.empty()) {
			EXPECT_EQ(err, "") << c.legend;
		} else {
			EXPECT_NE(err.find(c.expect), std::string::npos) << c.legend << ": " << err;
			EXPECT_EQ(err.find('\n'), std::string::npos) << err;
		}
	}
	EXPECT_GE(rows.size(), 10u);
}
