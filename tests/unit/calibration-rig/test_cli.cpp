// doppel-calib end to end: --help, one-line errors with exit 2, solve ->
// calibration.json + report, check exit codes on good and moved cameras.
#include "booth_scene.h"
#include "doppel/calib/calibration_io.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

using namespace doppel::calib;
using namespace doppel::calib::test;
namespace fs = std::filesystem;

namespace
{

struct CliRun {
	int rc;
	std::string out, err;
};

CliRun run(const std::string &args)
{
	static int n = 0;
	const std::string base =
	        fs::temp_directory_path() /
	        ("doppel-calib-cli-" + std::to_string(::getpid()) + "-" + std::to_string(n++));
	const std::string cmd = std::string(DOPPEL_CALIB_EXE) + " " + args + " >" + base +
	                        ".out 2>" + base + ".err";
	const int st = std::system(cmd.c_str());
	auto slurp = [](const std::string &p) {
		std::ifstream f(p);
		return std::string(std::istreambuf_iterator<char>(f), {});
	};
	CliRun r{WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(base + ".out"), slurp(base + ".err")};
	fs::remove(base + ".out");
	fs::remove(base + ".err");
	return r;
}

std::string tempDir(const std::string &name)
{
	const fs::path p = fs::temp_directory_path() /
	                   ("doppel-calib-" + name + "-" + std::to_string(::getpid()));
	fs::remove_all(p);
	fs::create_directories(p);
	return p.string();
}

} // namespace

// Issue 16, bad case 8 and weak classes: a huge image is refused from its
// header, before the decoder allocates, and the board JSON's types are
// checked with the file's name.
TEST(CalibCli, HugeImagesAndWrongTypesAreRefusedClearly)
{
	const std::string dir = tempDir("clihuge");
	// A 20000 x 20000 PNG of zeros (a few hundred bytes; 400 MB decoded).
	const CliRun gen = run("board --out " + dir + "/board");
	ASSERT_EQ(gen.rc, 0) << gen.err;
	{
		std::ofstream f(dir + "/huge.pgm", std::ios::binary);
		f << "P5\n20000 20000\n255\n";
	}
	CliRun r = run("detect " + dir + "/huge.pgm");
	EXPECT_EQ(r.rc, 2);
	EXPECT_NE(r.err.find("huge.pgm: size 20000x20000 outside 1..4096 per side"), std::string::npos) << r.err;
	{
		std::ifstream in(dir + "/board.json");
		nlohmann::json j = nlohmann::json::parse(in);
		j["family"] = 36;
		std::ofstream(dir + "/f36.json") << j.dump();
	}
	r = run("detect --board " + dir + "/f36.json " + dir + "/huge.pgm");
	EXPECT_EQ(r.rc, 2);
	EXPECT_NE(r.err.find("f36.json: family: expected a string"), std::string::npos) << r.err;
	EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
	fs::remove_all(dir);
}

TEST(CalibCli, HelpEverywhere)
{
	for (const char *c :
	     {"--help", "board --help", "detect --help", "solve --help", "check --help"}) {
		SCOPED_TRACE(c);
		const CliRun r = run(c);
		EXPECT_EQ(r.rc, 0);
		EXPECT_NE(r.out.find("usage: doppel-calib"), std::string::npos);
	}
}

TEST(CalibCli, BadInputIsOneLineAndExit2)
{
	const std::string dir = tempDir("clibad");
	struct Case {
		const char *legend;
		std::string args, expect;
	};
	const Case cases[] = {
	        {"no command", "", "usage"},
	        {"unknown command", "frobnicate", "unknown command 'frobnicate'"},
	        {"unknown option", "board --colour red", "board: unknown option --colour"},
	        {"bad number", "board --rows lots",
	         "board: --rows: expected an integer 1..50, got 'lots'"},
	        {"rows out of range", "board --rows 99",
	         "--rows: expected an integer 1..50, got '99'"},
	        {"missing board option", "solve --frames " + dir, "solve: --board is required"},
	        {"missing board file", "solve --board " + dir + "/none.json --frames " + dir,
	         "none.json: cannot open board file"},
	        {"missing image", "detect " + dir + "/x.pgm", "x.pgm: image not found"},
	        {"bad serial", "solve --board b --frames f --serial cam0",
	         "--serial: expected ID=SERIAL"},
	        // Issue 16: options ignored, truncated or leaking library internals.
	        {"overflowing serial id", "solve --board b --frames f --serial 99999999999999999999=a",
	         "--serial: expected ID=SERIAL with ID 0..255"},
	        {"stray argument", "solve --board b --frames f extra", "solve: unexpected argument 'extra'"},
	        {"empty --out", "board --out ''", "board: --out: expected a file name stem"},
	        {"preview too large", "board --rows 24 --cols 24 --tag-size 100 --preview-px-per-mm 10 --out " + dir + "/big",
	         "px preview is over 8192 px per side"},
	        {"missing output folder", "board --out " + dir + "/none/b", "none/b.pdf: cannot create: No such file or directory"},
	        {"directory for an image", "detect " + dir, "is a directory, not an image"},
	};
	for (const auto &c : cases) {
		SCOPED_TRACE(c.legend);
		const CliRun r = run(c.args);
		EXPECT_EQ(r.rc, 2) << r.err;
		EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
		if (c.expect != "usage") {
			EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
		}
	}
	fs::remove_all(dir);
}

TEST(CalibCli, BoardAndDetect)
{
	const std::string dir = tempDir("clidetect");
	const CliRun b = run("board --rows 2 --cols 3 --tag-size 60 --gap 15 --first-id 5 --out " +
	                     dir + "/b");
	ASSERT_EQ(b.rc, 0) << b.err;
	EXPECT_NE(b.out.find("ids 5..10"), std::string::npos) << b.out;
	for (const char *ext : {".pdf", ".svg", ".png", ".json"})
		EXPECT_TRUE(fs::exists(dir + "/b" + ext)) << ext;
	// Render the board and detect it through the CLI.
	const Board board = loadBoardJson(dir + "/b.json");
	const TagFamily fam(board.spec.family);
	CameraModel cam;
	cam.width = 640;
	cam.height = 480;
	cam.fx = cam.fy = 754;
	cam.cx = 319.5;
	cam.cy = 239.5;
	Pose p;
	p.R = Eigen::AngleAxisd(M_PI + 0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
	p.t = {0, 0, 0.8};
	cv::imwrite(dir + "/view.png", renderBoardView(board, fam, cam, p, RenderParams{}));
	const CliRun d = run("detect --board " + dir + "/b.json " + dir + "/view.png");
	ASSERT_EQ(d.rc, 0) << d.err;
	const auto j = nlohmann::json::parse(d.out);
	ASSERT_EQ(j["images"][0]["tags"].size(), 6u);
	const auto truth = trueCorners(board, cam, p);
	for (size_t i = 0; i < 6; ++i) {
		const auto &t = j["images"][0]["tags"][i];
		EXPECT_EQ(t["id"].get<int>(), truth[i].id);
		for (int k = 0; k < 4; ++k) {
			const Eigen::Vector2d c(t["corners"][k][0].get<double>(),
			                        t["corners"][k][1].get<double>());
			EXPECT_LT((c - truth[i].px[k]).norm(), 0.15);
		}
	}
	fs::remove_all(dir);
}

TEST(CalibCli, SolveThenCheck)
{
	const std::string fixture = renderBoothScene(makeBoothScene(), fixtureRoot() + "/booth");
	const std::string dir = tempDir("clisolve");
	const CliRun s = run("solve --board " + fixture + "/board.json --frames " + fixture +
	                     " --floor-view 0 --board-thickness 4 --serial 0=M100 --serial 1=M101 "
	                     "--serial 2=M102 --out " +
	                     dir + "/calibration.json --report " + dir + "/report");
	ASSERT_EQ(s.rc, 0) << s.err;
	std::printf("%s", s.out.c_str());
	for (const char *f : {"/calibration.json", "/report/report.html", "/report/report.json",
	                      "/report/cam0_coverage.png", "/report/cam2_residuals.png"})
		EXPECT_TRUE(fs::exists(dir + f)) << f;
	// The contract: format, version, 3 cameras with K/dist/R/t/rms_px, world.
	std::ifstream f(dir + "/calibration.json");
	const auto j = nlohmann::json::parse(f);
	EXPECT_EQ(j["format"], "doppel-calibration");
	EXPECT_EQ(j["version"], 1);
	ASSERT_EQ(j["cameras"].size(), 3u);
	EXPECT_EQ(j["cameras"][1]["serial"], "M101");
	for (const char *k : {"id", "serial", "width", "height", "K", "dist", "R", "t", "rms_px"})
		EXPECT_TRUE(j["cameras"][0].contains(k)) << k;
	EXPECT_EQ(j["world"]["up"], "+y");
	EXPECT_EQ(j["world"]["floor_view"], 0);
	const auto cal = loadCalibrationJson(dir + "/calibration.json");
	ASSERT_EQ(cal.size(), 3u);

	const CliRun ok = run("check --calibration " + dir + "/calibration.json --board " +
	                      fixture + "/board.json --frames " + fixture);
	std::printf("%s", ok.out.c_str());
	EXPECT_EQ(ok.rc, 0) << ok.out << ok.err;
	// Knock camera 1 by 0.5 degree about its x axis (6.6 px of image shift).
	// Shared views absorb part of it in the board poses (measured: 0.1 deg
	// shows as 0.17 px, 0.3 deg as 0.48 px), so 0.5 deg must cross 0.5 px.
	auto moved = j;
	Eigen::Matrix3d R;
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c)
			R(r, c) = moved["cameras"][1]["R"][3 * r + c].get<double>();
	R = Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix() * R;
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c)
			moved["cameras"][1]["R"][3 * r + c] = R(r, c);
	std::ofstream(dir + "/moved.json") << moved.dump();
	const CliRun bad = run("check --calibration " + dir + "/moved.json --board " + fixture +
	                       "/board.json --frames " + fixture);
	std::printf("%s", bad.out.c_str());
	EXPECT_EQ(bad.rc, 1) << bad.out << bad.err;
	EXPECT_NE(bad.out.find("cam1: drift"), std::string::npos);
	EXPECT_NE(bad.out.find("OVER THRESHOLD"), std::string::npos);
	// A stricter threshold than the real residual also fails.
	EXPECT_EQ(run("check --threshold 0.01 --calibration " + dir + "/calibration.json --board " +
	              fixture + "/board.json --frames " + fixture)
	                  .rc,
	          1);
	// A broken calibration file is a bad-input error naming the field.
	auto broken = j;
	broken["cameras"][2]["K"][8] = 2;
	std::ofstream(dir + "/broken.json") << broken.dump();
	const CliRun br = run("check --calibration " + dir + "/broken.json --board " + fixture +
	                      "/board.json --frames " + fixture);
	EXPECT_EQ(br.rc, 2);
	EXPECT_NE(br.err.find("broken.json: cameras[2].K: expected [fx,0,cx, 0,fy,cy, 0,0,1]"),
	          std::string::npos)
	        << br.err;
	fs::remove_all(dir);
}
