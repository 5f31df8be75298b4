// The command-line tools end to end: doppel-sim-booth renders a frame
// folder, doppel-recon turns it into marker JSONL that must match the
// truth, doppel-blobs reads PGM and PNG alike; bad input gives one-line
// errors and non-zero exits.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <cjson/cJSON.h>
#include <png.h>

namespace {

std::string tmpdir()
{
	static std::string d;
	if (d.empty()) {
		char tmpl[] = "/tmp/doppel_tools_XXXXXX";
		d = mkdtemp(tmpl);
	}
	return d;
}

int run(const std::string &cmd, std::string *err = nullptr)
{
	std::string errfile = tmpdir() + "/stderr.txt";
	int rc = std::system((cmd + " 2>" + errfile).c_str());
	if (err) {
		std::ifstream f(errfile);
		std::stringstream ss;
		ss << f.rdbuf();
		*err = ss.str();
	}
	return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::vector<cJSON *> read_jsonl(const std::string &path)
{
	std::vector<cJSON *> out;
	std::ifstream f(path);
	std::string line;
	while (std::getline(f, line)) {
		cJSON *j = cJSON_Parse(line.c_str());
		EXPECT_TRUE(j) << path << ": bad line " << line.substr(0, 80);
		if (j)
			out.push_back(j);
	}
	return out;
}

class Tools : public ::testing::Test {
protected:
	static void SetUpTestSuite()
	{
		// 0.5 s from a cold start with the hands apart (see track.h on crossed
		// hands at a cold start).
		std::string cmd = std::string(DOPPEL_SIM_BOOTH) + " --out " + tmpdir() +
				  "/booth --start 19.5 --seconds 0.5 --seed 5";
		ASSERT_EQ(run(cmd), 0) << cmd;
		cmd = std::string(DOPPEL_SIM_BOOTH) + " --out " + tmpdir() +
		      "/strays --start 19.5 --seconds 0.3 --seed 6 --strays 24";
		ASSERT_EQ(run(cmd), 0) << cmd;
	}
	static void TearDownTestSuite() { std::system(("rm -rf " + tmpdir()).c_str()); }
};

struct Match {
	long wrong = 0, right = 0, segs = 0, ghosts = 0;
	size_t frames = 0;
};

// Runs doppel-recon on a frame folder and scores it against truth.jsonl.
Match recon_vs_truth(const std::string &dir, const std::string &extra)
{
	Match r;
	std::string cmd = std::string(DOPPEL_RECON) + " --calib " + dir + "/calibration.json --markerset " +
			  "data/markersets/booth13.json --frames " + dir + " --out " + dir + "/out.jsonl" + extra;
	std::string err;
	EXPECT_EQ(run(cmd, &err), 0) << err;
	auto out = read_jsonl(dir + "/out.jsonl"), truth = read_jsonl(dir + "/truth.jsonl");
	EXPECT_EQ(out.size(), truth.size());
	r.frames = out.size();
	long &wrong = r.wrong, &right = r.right, &segs = r.segs;
	for (size_t f = 0; f < out.size(); f++) {
		EXPECT_EQ(cJSON_GetObjectItem(out[f], "frame")->valueint, (int)f);
		cJSON *m, *tm;
		cJSON_ArrayForEach(m, cJSON_GetObjectItem(out[f], "markers"))
		{
			cJSON *label = cJSON_GetObjectItem(m, "label");
			if (cJSON_GetObjectItem(m, "predicted"))
				continue;
			cJSON *p = cJSON_GetObjectItem(m, "p");
			bool near_truth = false;
			cJSON_ArrayForEach(tm, cJSON_GetObjectItem(truth[f], "markers"))
			{
				cJSON *tp = cJSON_GetObjectItem(tm, "p");
				double d = 0;
				for (int k = 0; k < 3; k++)
					d += std::pow(cJSON_GetArrayItem(p, k)->valuedouble - cJSON_GetArrayItem(tp, k)->valuedouble, 2);
				if (std::sqrt(d) < 0.02) {
					near_truth = true;
					if (!cJSON_IsString(label))
						continue;
					bool same = std::string(label->valuestring) == cJSON_GetObjectItem(tm, "label")->valuestring;
					(same ? right : wrong)++;
				}
			}
			r.ghosts += !near_truth;
		}
		segs += cJSON_GetArraySize(cJSON_GetObjectItem(out[f], "segments"));
	}
	for (auto *j : out)
		cJSON_Delete(j);
	for (auto *j : truth)
		cJSON_Delete(j);
	return r;
}

TEST_F(Tools, ReconMatchesTheTruth)
{
	Match r = recon_vs_truth(tmpdir() + "/booth", "");
	std::printf("doppel-recon: %zu frames, %ld labels right, %ld wrong, %ld segment poses, %ld ghosts\n",
		    r.frames, r.right, r.wrong, r.segs, r.ghosts);
	ASSERT_EQ(r.frames, 50u);
	EXPECT_EQ(r.wrong, 0);
	EXPECT_GT(r.right, 50 * 11);
	EXPECT_GT(r.segs, 50 * 3 - 10);
	EXPECT_EQ(r.ghosts, 0);
}

TEST_F(Tools, ReconWithLearnedBackgroundIgnoresStrayLight)
{
	std::string dir = tmpdir() + "/strays";
	Match plain = recon_vs_truth(dir, ""), masked = recon_vs_truth(dir, " --background " + dir + "/empty");
	std::printf("24 strays per camera: %ld stray points without the mask, %ld with; labels %ld right, %ld wrong "
		    "(without the mask: %ld right, %ld wrong)\n",
		    plain.ghosts, masked.ghosts, masked.right, masked.wrong, plain.right, plain.wrong);
	ASSERT_EQ(masked.frames, 30u);
	EXPECT_GT(plain.ghosts, 0); // the strays really do make points
	EXPECT_EQ(masked.ghosts, 0);
	EXPECT_EQ(masked.wrong, 0);
	EXPECT_GT(masked.right, 30 * 10);
}

TEST_F(Tools, BlobsReadsPgmAndPngAlike)
{
	std::string pgm = tmpdir() + "/booth/cam0/000010.pgm", png = tmpdir() + "/frame.png";
	// Re-encode the PGM as PNG.
	std::ifstream f(pgm, std::ios::binary);
	std::string magic;
	int w, h, maxval;
	f >> magic >> w >> h >> maxval;
	f.get();
	std::vector<uint8_t> px(w * h);
	f.read((char *)px.data(), px.size());
	png_image pi{};
	pi.version = PNG_IMAGE_VERSION;
	pi.width = w;
	pi.height = h;
	pi.format = PNG_FORMAT_GRAY;
	ASSERT_TRUE(png_image_write_to_file(&pi, png.c_str(), 0, px.data(), 0, nullptr));
	std::string a = tmpdir() + "/a.json", b = tmpdir() + "/b.json";
	ASSERT_EQ(run(std::string(DOPPEL_BLOBS) + " " + pgm + " > " + a), 0);
	ASSERT_EQ(run(std::string(DOPPEL_BLOBS) + " " + png + " > " + b), 0);
	auto ja = read_jsonl(a), jb = read_jsonl(b);
	ASSERT_EQ(ja.size(), 1u);
	ASSERT_EQ(jb.size(), 1u);
	cJSON *ba = cJSON_GetObjectItem(ja[0], "blobs"), *bb = cJSON_GetObjectItem(jb[0], "blobs");
	EXPECT_GE(cJSON_GetArraySize(ba), 9);
	ASSERT_EQ(cJSON_GetArraySize(ba), cJSON_GetArraySize(bb));
	for (int i = 0; i < cJSON_GetArraySize(ba); i++)
		EXPECT_EQ(cJSON_GetObjectItem(cJSON_GetArrayItem(ba, i), "x")->valuedouble,
			  cJSON_GetObjectItem(cJSON_GetArrayItem(bb, i), "x")->valuedouble);
	EXPECT_EQ(cJSON_GetObjectItem(ja[0], "width")->valueint, 640);
	cJSON_Delete(ja[0]);
	cJSON_Delete(jb[0]);
}

TEST_F(Tools, BadInputGivesOneLineErrors)
{
	std::string dir = tmpdir() + "/booth", err;
	{
		std::ofstream bad(tmpdir() + "/bad_calib.json");
		bad << R"({"format":"doppel-calibration","version":1,"cameras":[{"id":0,"width":640}]})";
	}
	{
		std::ofstream junk(tmpdir() + "/junk.pgm");
		junk << "P5\n640 480\n65535\n";
	}
	struct {
		const char *legend;
		std::string cmd;
		int rc;
		std::string message;
	} cases[] = {
		{ "missing options", std::string(DOPPEL_RECON) + " --calib x", 2, "usage: doppel-recon" },
		{ "bad calibration", std::string(DOPPEL_RECON) + " --calib " + tmpdir() + "/bad_calib.json --markerset data/markersets/booth13.json --frames " + dir + " --out /dev/null",
		  1, "doppel-recon: " + tmpdir() + "/bad_calib.json: cameras[0].height: missing\n" },
		{ "no camera folders", std::string(DOPPEL_RECON) + " --calib " + dir + "/calibration.json --markerset data/markersets/booth13.json --frames " + tmpdir() + " --out /dev/null",
		  1, "doppel-recon: " + tmpdir() + "/cam0: missing (the calibration has camera 0)\n" },
		{ "bad fps", std::string(DOPPEL_RECON) + " --fps 0 --calib a --markerset b --frames c --out d", 2,
		  "doppel-recon: --fps: \"0\" is not a number in 1..1000\n" },
		{ "16-bit PGM", std::string(DOPPEL_BLOBS) + " " + tmpdir() + "/junk.pgm", 1,
		  "doppel-blobs: " + tmpdir() + "/junk.pgm: PGM maxval must be 1..255 (8-bit)\n" },
		{ "bad threshold", std::string(DOPPEL_BLOBS) + " --threshold 255 x", 2,
		  "doppel-blobs: --threshold: \"255\" is not an integer in 0..254\n" },
	};
	for (auto &c : cases) {
		EXPECT_EQ(run(c.cmd + " > /dev/null", &err), c.rc) << c.legend;
		EXPECT_EQ(err.compare(0, c.message.size(), c.message), 0) << c.legend << ": got " << err;
	}
}

// Issue 16, weak classes: folder problems are errors that name them, a
// failing run leaves an existing output as it was, and a failed write to
// standard output is an exit 1.
TEST_F(Tools, FrameFolderProblemsAndOutputs)
{
	const std::string booth = tmpdir() + "/booth", calib = booth + "/calibration.json";
	auto folder = [&](const std::string &name, const std::string &setup) {
		std::string d = tmpdir() + "/" + name;
		std::string cmd = "rm -rf " + d + " && mkdir -p " + d + " && cp -r " + booth + "/cam0 " + booth +
				  "/cam1 " + booth + "/cam2 " + d + " && cd " + d + " && " + setup;
		EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
		return d;
	};
	const std::string recon = std::string(DOPPEL_RECON) + " --calib " + calib +
				  " --markerset data/markersets/booth13.json --out /dev/null --frames ";
	struct {
		const char *legend;
		std::string dir, message;
	} cases[] = {
		{ "a gap", folder("gap", "rm cam0/000003.pgm cam1/000003.pgm cam2/000003.pgm"),
		  "/gap: frame 000003 is missing from every camera (frames run to 000049)" },
		{ "a camera folder missing", folder("nocam2", "rm -r cam2"), "/nocam2/cam2: missing (the calibration has camera 2)" },
		{ "pgm beside png", folder("both", "cp cam1/000004.pgm cam1/000004.png"), "/both/cam1/000004: both .pgm and .png; keep one" },
		{ "cam0 beside cam00", folder("twice", "cp -r cam0 cam00"), "/twice: cam0" },
		{ "not a folder", booth + "/calibration.json", "/booth/calibration.json: not a folder" },
		{ "a folder for a frame", folder("dirframe", "rm cam2/000005.pgm && mkdir cam2/000005.pgm"), "/dirframe/cam2/000005.pgm: is a directory, not an image" },
	};
	std::string err;
	for (auto &c : cases) {
		EXPECT_EQ(run(recon + c.dir + " > /dev/null", &err), 1) << c.legend;
		EXPECT_NE(err.find(c.message), std::string::npos) << c.legend << ": got " << err;
		EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.legend << ": got " << err;
	}
	// One camera short of a frame is allowed and reported.
	std::string partial = folder("partial", "rm cam1/000010.pgm");
	EXPECT_EQ(run(recon + partial, &err), 0) << err;
	EXPECT_NE(err.find("/partial/cam1: 1 of 50 frames missing"), std::string::npos) << err;
	// A failing run leaves a good output as it was, and leaves no temporary.
	const std::string out = tmpdir() + "/good.jsonl";
	{
		std::ofstream f(out);
		f << "keep me\n";
	}
	const std::string onto = std::string(DOPPEL_RECON) + " --calib " + calib +
				 " --markerset data/markersets/booth13.json --out " + out + " --frames ";
	EXPECT_EQ(run(onto + cases[0].dir, &err), 1) << err;
	EXPECT_EQ(run(onto + booth + "/cam0", &err), 1) << err;
	std::ifstream kept(out);
	std::string line;
	std::getline(kept, line);
	EXPECT_EQ(line, "keep me");
	EXPECT_NE(run("ls " + tmpdir() + " | grep -q tmp-"), 0) << "a temporary was left behind";
	// A run that succeeds replaces it.
	EXPECT_EQ(run(onto + booth, &err), 0) << err;
	EXPECT_EQ(read_jsonl(out).size(), 50u);
	// Standard output that cannot be written is an error.
	EXPECT_EQ(run(std::string(DOPPEL_BLOBS) + " " + booth + "/cam0/000000.pgm > /dev/full", &err), 1);
	EXPECT_NE(err.find("doppel-blobs: standard output: write error"), std::string::npos) << err;
	EXPECT_EQ(run(std::string(DOPPEL_RECON) + " --calib " + calib +
			      " --markerset data/markersets/booth13.json --out - --frames " + booth + " > /dev/full",
		      &err),
		  1);
	EXPECT_NE(err.find("doppel-recon: standard output: write error"), std::string::npos) << err;
	// A newline in a file name stays inside one JSON line.
	ASSERT_EQ(std::system(("cp " + booth + "/cam0/000000.pgm '" + tmpdir() + "/a\nb.pgm'").c_str()), 0);
	ASSERT_EQ(run(std::string(DOPPEL_BLOBS) + " '" + tmpdir() + "/a\nb.pgm' > " + tmpdir() + "/nl.json", &err), 0) << err;
	std::vector<cJSON *> lines = read_jsonl(tmpdir() + "/nl.json");
	ASSERT_EQ(lines.size(), 1u);
	for (cJSON *j : lines)
		cJSON_Delete(j);
}

} // namespace
