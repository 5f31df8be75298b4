// doppel-calib: AprilTag boards, detection, multi-camera calibration, drift check.
// Exit codes: 0 ok, 1 check found drift over the threshold, 2 bad input or usage.
#include "doppel/calib/board.h"
#include "doppel/calib/calibration_io.h"
#include "doppel/calib/detect.h"
#include "doppel/calib/error.h"
#include "doppel/calib/image_io.h"
#include "doppel/calib/report.h"
#include "doppel/calib/solve.h"

#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <fcntl.h>
#include <sys/wait.h>
#include <string>
#include <unistd.h>
#include <vector>

using namespace doppel::calib;

namespace
{

const char *kUsage =
        "usage: doppel-calib <command> [options]\n"
        "\n"
        "commands:\n"
        "  board    generate a printable AprilTag board (PDF, SVG, PNG preview, board JSON)\n"
        "  detect   detect tags in PGM/PNG images and print JSON\n"
        "  solve    calibrate all cameras from a frame folder -> calibration.json + report\n"
        "  check    measure the drift of a calibration on new views\n"
        "  capture  grab synchronised snapshots from a running doppel-capd into a frame folder,\n"
        "           with live board coverage and the views still missing\n"
        "\n"
        "Run 'doppel-calib <command> --help' for the options of each command.\n";

const char *kBoardHelp =
        "usage: doppel-calib board [options]\n"
        "  --family NAME      tag family: tag36h11 (default), tag25h9, tag16h5\n"
        "  --rows N           tag rows, 1..50 (default 4)\n"
        "  --cols N           tag columns, 1..50 (default 5)\n"
        "  --tag-size MM      black-border edge of one tag, 5..1000 mm (default 100)\n"
        "  --gap MM           white space between tags, >= 2 tag cells (default 25)\n"
        "  --first-id N       id of the top-left tag (default 0); ids grow along rows\n"
        "  --out PREFIX       writes PREFIX.pdf, PREFIX.svg, PREFIX.png, PREFIX.json (default: "
        "board)\n"
        "  --preview-px-per-mm X  PNG preview scale (default 2)\n"
        "Board frame: origin at the centre of the tag grid, +x right, +y to the top of the page,\n"
        "+z out of the page. On the floor, the page top points away from the screen (-Z world).\n"
        "Print at 100% with laser toner: colour inks are invisible in near-IR.\n";

const char *kDetectHelp =
        "usage: doppel-calib detect [options] IMAGE...\n"
        "  --family NAME      tag family (default tag36h11), or\n"
        "  --board FILE       take the family from a board JSON and keep only its ids\n"
        "  --fast             tracking mode (quad_decimate 2, no sub-pixel refinement)\n"
        "  --threads N        detector threads (default 1)\n"
        "Prints JSON: per image, per tag: id, corners (refined) and raw_corners, in libapriltag's\n"
        "order (bottom-left, bottom-right, top-right, top-left of the printed tag), in OpenCV's\n"
        "pixel convention (first pixel centre at (0,0); libapriltag's +0.5 offset is removed).\n";

const char *kSolveHelp =
        "usage: doppel-calib solve --board FILE --frames DIR [options]\n"
        "  --board FILE           board JSON from 'doppel-calib board'\n"
        "  --frames DIR           frame folder: DIR/cam0/000000.pgm (or .png), DIR/cam1/..., same "
        "number =\n"
        "                         one synchronised group\n"
        "  --floor-view N         frame number with the board flat on the floor (default 0)\n"
        "  --board-thickness MM   board face height above the floor, 0..200 mm (default 0)\n"
        "  --lens FILE            fixed intrinsics for every camera (JSON with width, height, K, "
        "dist,\n"
        "                         or a calibration.json); default: calibrate each camera\n"
        "  --fix-intrinsics       keep calibrateCamera's intrinsics fixed in the bundle "
        "adjustment\n"
        "  --huber PX             robust loss scale (default 1.0)\n"
        "  --outlier PX           outlier threshold (default: max(0.5 px, 6 robust sigma) per "
        "camera)\n"
        "  --min-tags N           ignore views with fewer tags (default 2)\n"
        "  --serial ID=SERIAL     camera serial for calibration.json (repeatable)\n"
        "  --out FILE             calibration output (default calibration.json)\n"
        "  --report DIR           report folder (default calibration-report)\n"
        "  --threads N            detector threads (default 1)\n"
        "  --quiet                no progress bar\n";

const char *kCheckHelp =
        "usage: doppel-calib check --calibration FILE --board FILE --frames DIR [options]\n"
        "  --calibration FILE     calibration.json to check\n"
        "  --board FILE           board JSON\n"
        "  --frames DIR           new views (frame-folder layout)\n"
        "  --threshold PX         allowed RMS drift per camera (default 0.5)\n"
        "  --threads N            detector threads (default 1)\n"
        "Fits each frame's board pose with the calibration held fixed and reports the per-camera\n"
        "RMS reprojection error (drift). Exit 1 when any camera exceeds the threshold.\n";

const char *kCaptureHelp =
        "usage: doppel-calib capture --board FILE --out DIR [options]\n"
        "Grabs synchronised grayscale snapshots from a running doppel-capd over its\n"
        "authenticated control channel (through doppel-capctl) into DIR/camN/NNNNNN.pgm, the\n"
        "frame folder 'doppel-calib solve' reads. After each view it prints which cameras saw\n"
        "the board and where in each image (a 3x3 grid: # = tags seen there), and at the end\n"
        "which views are still missing. Move the board between views.\n"
        "  --board FILE       board JSON (doppel-calib board); tags of other ids are ignored\n"
        "  --out DIR          the frame folder (views are added after what is there)\n"
        "  --views N          snapshots to take, 1..500 (default 20)\n"
        "  --interval S       seconds between snapshots, 0..60 (default 2)\n"
        "  --min-tags N       tags a camera must see for the view to count, 1..1000 (default 4)\n"
        "  --connect H:P      the daemon's control.listen (default 127.0.0.1:41100)\n"
        "  --key FILE         the control key (default /etc/doppel/capd.key)\n"
        "  --capctl PATH      doppel-capctl to use (default: next to this program's build\n"
        "                     folder, else from PATH)\n"
        "Exit: 0 every camera saw the board in all 9 image cells and every pair of cameras\n"
        "shared a view; 1 views still missing (listed); 2 bad input or the daemon failed.\n";

std::string gArgv0;

// Minimal option parser: --key value, --flag, positional arguments.
struct Args {
	std::string cmd;
	std::map<std::string, std::vector<std::string>> opts;
	std::vector<std::string> positional;

	bool has(const std::string &k) const
	{
		return opts.count(k) > 0;
	}
	std::string str(const std::string &k, const std::string &def) const
	{
		return has(k) ? opts.at(k).back() : def;
	}
	double num(const std::string &k, double def, double lo, double hi) const
	{
		if (!has(k))
			return def;
		const std::string &s = opts.at(k).back();
		char *end = nullptr;
		const double v = std::strtod(s.c_str(), &end);
		if (s.empty() || *end || !(v >= lo && v <= hi))
			throw Error(cmd + ": --" + k + ": expected a number " + std::to_string(lo) +
			            ".." + std::to_string(hi) + ", got '" + s + "'");
		return v;
	}
	int integer(const std::string &k, int def, int lo, int hi) const
	{
		if (!has(k))
			return def;
		const std::string &s = opts.at(k).back();
		char *end = nullptr;
		const long v = std::strtol(s.c_str(), &end, 10);
		if (s.empty() || *end || v < lo || v > hi)
			throw Error(cmd + ": --" + k + ": expected an integer " +
			            std::to_string(lo) + ".." + std::to_string(hi) + ", got '" + s +
			            "'");
		return static_cast<int>(v);
	}
	std::string required(const std::string &k) const
	{
		if (!has(k))
			throw Error(cmd + ": --" + k + " is required (see doppel-calib " + cmd +
			            " --help)");
		return opts.at(k).back();
	}
};

Args parse(int argc, char **argv, const std::vector<std::string> &valued,
           const std::vector<std::string> &flags)
{
	Args a;
	a.cmd = argv[1];
	for (int i = 2; i < argc; ++i) {
		std::string s = argv[i];
		if (s.rfind("--", 0) == 0 && s.size() > 2) {
			const std::string k = s.substr(2);
			if (std::find(flags.begin(), flags.end(), k) != flags.end()) {
				a.opts[k].push_back("1");
			} else if (std::find(valued.begin(), valued.end(), k) != valued.end()) {
				if (i + 1 >= argc)
					throw Error(a.cmd + ": --" + k + " needs a value");
				a.opts[k].push_back(argv[++i]);
			} else {
				throw Error(a.cmd + ": unknown option " + s +
				            " (see doppel-calib " + a.cmd + " --help)");
			}
		} else {
			a.positional.push_back(s);
		}
	}
	return a;
}

// Terminal progress bar on stderr; silent when stderr is not a terminal.
class ProgressBar
{
      public:
	explicit ProgressBar(bool enabled) : on_(enabled && isatty(2)) {}
	~ProgressBar()
	{
		finish();
	}
	void update(double f, const std::string &label)
	{
		if (!on_)
			return;
		const int pct = static_cast<int>(100 * std::clamp(f, 0.0, 1.0));
		const auto now = std::chrono::steady_clock::now();
		if (pct == lastPct_ && now - last_ < std::chrono::milliseconds(100))
			return;
		lastPct_ = pct;
		last_ = now;
		const int width = 30, fill = pct * width / 100;
		std::fprintf(stderr, "\r[%.*s%*s] %3d%% %-50.50s", fill,
		             "##############################", width - fill, "", pct,
		             label.c_str());
		std::fflush(stderr);
		dirty_ = true;
	}
	void finish()
	{
		if (on_ && dirty_)
			std::fputc('\n', stderr);
		dirty_ = false;
	}

      private:
	bool on_, dirty_ = false;
	int lastPct_ = -1;
	std::chrono::steady_clock::time_point last_{};
};

int cmdBoard(const Args &a)
{
	BoardSpec s;
	s.family = a.str("family", s.family);
	s.rows = a.integer("rows", s.rows, 1, 50);
	s.cols = a.integer("cols", s.cols, 1, 50);
	s.firstId = a.integer("first-id", 0, 0, 100000);
	s.tagSize = a.num("tag-size", 100, 5, 1000) / 1000.0;
	s.gap = a.num("gap", 25, 0, 1000) / 1000.0;
	const double ppmm = a.num("preview-px-per-mm", 2, 0.1, 20);
	const std::string out = a.str("out", "board");
	if (out.empty() || out.back() == '/')
		throw Error("board: --out: expected a file name stem such as 'board' or 'prints/a4', got '" +
		            out + "'");
	const Board b = makeBoard(s);
	writeBoardPrint(b, out + ".pdf", out + ".svg", out + ".png", ppmm);
	saveBoardJson(b, out + ".json");
	for (const auto &l : boardDescription(b))
		std::printf("%s\n", l.c_str());
	std::printf("wrote %s.pdf %s.svg (%.1f x %.1f mm page) %s.png %s.json\n", out.c_str(),
	            out.c_str(), std::max(b.width, 0.16) * 1000, (b.height + 0.034) * 1000,
	            out.c_str(), out.c_str());
	return 0;
}

nlohmann::json cornersJson(const std::array<Eigen::Vector2d, 4> &c)
{
	nlohmann::json j = nlohmann::json::array();
	for (const auto &p : c)
		j.push_back({p.x(), p.y()});
	return j;
}

int cmdDetect(const Args &a)
{
	if (a.positional.empty())
		throw Error("detect: no images given (see doppel-calib detect --help)");
	std::string family = a.str("family", "tag36h11");
	std::optional<Board> board;
	if (a.has("board")) {
		board = loadBoardJson(a.str("board", ""));
		family = board->spec.family;
	}
	DetectorOptions o;
	o.calibrationMode = !a.has("fast");
	o.threads = a.integer("threads", 1, 1, 64);
	Detector det(family, o);
	nlohmann::json out;
	out["family"] = family;
	out["mode"] = o.calibrationMode ? "calibration" : "fast";
	out["convention"] = "OpenCV pixel centres (first pixel centre at 0,0); corners "
	                    "bottom-left, bottom-right, "
	                    "top-right, top-left of the printed tag";
	out["images"] = nlohmann::json::array();
	for (const auto &path : a.positional) {
		const cv::Mat img = loadGray(path);
		nlohmann::json ji;
		ji["path"] = path;
		ji["width"] = img.cols;
		ji["height"] = img.rows;
		ji["tags"] = nlohmann::json::array();
		for (const auto &t : det.detect(img)) {
			if (board && board->indexOf(t.id) < 0)
				continue;
			ji["tags"].push_back({{"id", t.id},
			                      {"hamming", t.hamming},
			                      {"decision_margin", t.decisionMargin},
			                      {"refined", t.refined},
			                      {"corners", cornersJson(t.corners)},
			                      {"raw_corners", cornersJson(t.rawCorners)}});
		}
		out["images"].push_back(ji);
	}
	std::printf("%s\n", out.dump(1).c_str());
	if (std::fflush(stdout) != 0 || std::ferror(stdout))
		throw Error("detect: standard output: write error");
	return 0;
}

int cmdSolve(const Args &a)
{
	const std::string boardPath = a.required("board");
	const std::string framesDir = a.required("frames");
	const std::string outPath = a.str("out", "calibration.json");
	const std::string reportDir = a.str("report", "calibration-report");
	CalibrationMeta meta;
	meta.board = boardPath;
	if (a.has("serial"))
		for (const auto &s : a.opts.at("serial")) {
			const auto eq = s.find('=');
			// Named: strtol's end pointer must point into a live string.
			const std::string idText = eq == std::string::npos ? std::string() : s.substr(0, eq);
			char *end = nullptr;
			const long id = eq == std::string::npos ? -1 : std::strtol(idText.c_str(), &end, 10);
			if (eq == std::string::npos || eq == 0 || *end || id < 0 || id > 255)
				throw Error("solve: --serial: expected ID=SERIAL with ID 0..255 (e.g. 0=M12345), "
				            "got '" +
				            s + "'");
			meta.serials[static_cast<int>(id)] = s.substr(eq + 1);
		}
	SolveOptions o;
	o.floorView = a.integer("floor-view", 0, 0, 999999999);
	o.boardThickness = a.num("board-thickness", 0, 0, 200) / 1000.0;
	o.huberPx = a.num("huber", 1.0, 0.01, 100);
	o.outlierPx = a.num("outlier", 0, 0, 1000);
	o.minTagsPerView = a.integer("min-tags", 2, 1, 1000);
	o.refineIntrinsics = !a.has("fix-intrinsics");
	o.boardPath = boardPath;
	if (a.has("lens"))
		o.lens = loadLensPreset(a.str("lens", ""));
	const Board board = loadBoardJson(boardPath);
	const FrameFolder ff = scanFrameFolder(framesDir);
	ProgressBar bar(!a.has("quiet"));
	const DetectionSet ds =
	        detectFrames(ff, board, boardPath, a.integer("threads", 1, 1, 64),
	                     [&](double f, const std::string &l) { bar.update(0.4 * f, l); });
	o.progress = [&](double f, const std::string &l) { bar.update(0.4 + 0.6 * f, l); };
	const SolveResult r = solveRig(ds, board, o);
	bar.finish();
	saveCalibrationJson(r, meta, outPath);
	writeReport(r, {boardPath, framesDir, outPath}, reportDir);
	std::printf("%-6s %6s %7s %8s %8s %8s %8s %10s %14s\n", "camera", "views", "corners",
	            "rms_px", "median", "max", "outliers", "sigma_fx", "sigma_pose");
	for (const auto &c : r.cameras)
		std::printf("cam%-3d %6d %7d %8.4f %8.4f %8.4f %8d %10.3f %7.2fmm/%.3fdeg\n", c.id,
		            c.views, c.observations, c.rms, c.median, c.max, c.outliers, c.sigmaFx,
		            c.sigmaPosMm, c.sigmaRotDeg);
	std::printf("worst views:");
	for (size_t i = 0; i < std::min<size_t>(3, r.worstViews.size()); ++i)
		std::printf(" cam%d/frame %d (%.3f px)", r.worstViews[i].cam, r.worstViews[i].frame,
		            r.worstViews[i].rms);
	std::printf("\nwrote %s and %s/report.html\n", outPath.c_str(), reportDir.c_str());
	return 0;
}

int cmdCheck(const Args &a)
{
	const std::string calPath = a.required("calibration");
	const std::string boardPath = a.required("board");
	const std::string framesDir = a.required("frames");
	const double thr = a.num("threshold", 0.5, 0.001, 1000);
	const auto cal = loadCalibrationJson(calPath);
	const Board board = loadBoardJson(boardPath);
	const DetectionSet ds = detectFrames(scanFrameFolder(framesDir), board, boardPath,
	                                     a.integer("threads", 1, 1, 64));
	const CheckResult r = checkCalibration(ds, board, cal);
	bool over = false;
	for (const auto &[cam, d] : r.driftPx) {
		const bool bad = d > thr;
		over |= bad;
		std::printf("cam%d: drift %.3f px over %d corners (%d gross errors left out)%s\n",
		            cam, d, r.corners.at(cam),
		            r.rejected.count(cam) ? r.rejected.at(cam) : 0,
		            bad ? "  OVER THRESHOLD" : "");
	}
	std::printf("worst drift %.3f px, threshold %.3f px: %s\n", r.worst, thr,
	            over ? "RECALIBRATE" : "ok");
	return over ? 1 : 0;
}

// Runs doppel-capctl with args; its exit status, or -1 if it could not run.
int runCapctl(const std::string &capctl, const std::vector<std::string> &args)
{
	std::vector<char *> argv;
	argv.push_back(const_cast<char *>(capctl.c_str()));
	for (const auto &a : args)
		argv.push_back(const_cast<char *>(a.c_str()));
	argv.push_back(nullptr);
	const pid_t pid = fork();
	if (pid < 0)
		return -1;
	if (pid == 0) {
		// Its JSON answer is not ours to print; its errors (stderr) are.
		const int devnull = open("/dev/null", O_WRONLY);
		if (devnull >= 0)
			dup2(devnull, 1);
		execvp(argv[0], argv.data());
		_exit(127);
	}
	int st = 0;
	if (waitpid(pid, &st, 0) != pid || !WIFEXITED(st))
		return -1;
	return WEXITSTATUS(st);
}

std::string findCapctl(const Args &a)
{
	if (a.has("capctl"))
		return a.str("capctl", "");
	// Build tree: build/calibration-rig/doppel-calib -> build/firmware/doppel-capctl.
	const std::filesystem::path self(gArgv0);
	const auto sibling = self.parent_path().parent_path() / "firmware" / "doppel-capctl";
	std::error_code ec;
	if (!self.parent_path().empty() && std::filesystem::exists(sibling, ec))
		return sibling.string();
	return "doppel-capctl";
}

int cmdCapture(const Args &a)
{
	const Board board = loadBoardJson(a.required("board"));
	const std::string out = a.required("out");
	const int views = a.integer("views", 20, 1, 500);
	const double interval = a.num("interval", 2, 0, 60);
	const int minTags = a.integer("min-tags", 4, 1, 1000);
	const std::string capctl = findCapctl(a);
	const std::vector<std::string> conn = {"--connect", a.str("connect", "127.0.0.1:41100"), "--key",
	                                       a.str("key", "/etc/doppel/capd.key")};
	DetectorOptions o;
	o.calibrationMode = false; // live feedback: the solve detects again, carefully
	Detector det(board.spec.family, o);

	std::map<int, std::array<int, 9>> cells; // camera -> tags per 3x3 cell, all views
	std::map<int, int> seenViews;            // camera -> views with >= minTags tags
	std::map<std::pair<int, int>, int> shared; // camera pair -> views both saw
	std::set<int> cameras;
	for (int v = 0; v < views; ++v) {
		if (v && interval > 0)
			usleep(static_cast<useconds_t>(interval * 1e6));
		std::vector<std::string> args = conn;
		args.push_back("snapshot");
		args.push_back(out);
		const int rc = runCapctl(capctl, args);
		if (rc != 0)
			throw Error("capture: " + capctl + " snapshot failed (exit " + std::to_string(rc) +
			            "); is doppel-capd running with its control channel?");
		// The view just written: the highest frame number.
		const FrameFolder ff = scanFrameFolder(out);
		const int frame = ff.frameNumbers().back();
		std::vector<int> sawBoard;
		std::string line = "view " + std::to_string(v + 1) + "/" + std::to_string(views) +
		                   " (frame " + std::to_string(frame) + "):";
		for (int cam : ff.cameras) {
			cameras.insert(cam);
			auto it = ff.frames.at(cam).find(frame);
			if (it == ff.frames.at(cam).end()) {
				line += " cam" + std::to_string(cam) + " no image;";
				continue;
			}
			const cv::Mat img = loadGray(it->second);
			std::array<int, 9> here{};
			int n = 0;
			for (const auto &t : det.detect(img)) {
				if (board.indexOf(t.id) < 0)
					continue;
				Eigen::Vector2d c = Eigen::Vector2d::Zero();
				for (const auto &p : t.corners)
					c += p / 4.0;
				const int cx = std::clamp(static_cast<int>(3 * c.x() / img.cols), 0, 2);
				const int cy = std::clamp(static_cast<int>(3 * c.y() / img.rows), 0, 2);
				here[cy * 3 + cx]++;
				n++;
			}
			std::string grid;
			for (int i = 0; i < 9; ++i) {
				grid += here[i] ? '#' : '.';
				if (i % 3 == 2 && i < 8)
					grid += '|';
			}
			line += " cam" + std::to_string(cam) + " " + std::to_string(n) + " tags [" + grid + "];";
			if (n >= minTags) {
				sawBoard.push_back(cam);
				seenViews[cam]++;
				for (int i = 0; i < 9; ++i)
					cells[cam][i] += here[i];
			}
		}
		for (size_t i = 0; i < sawBoard.size(); ++i)
			for (size_t j = i + 1; j < sawBoard.size(); ++j)
				shared[{sawBoard[i], sawBoard[j]}]++;
		line.pop_back();
		std::printf("%s\n", line.c_str());
		std::fflush(stdout);
	}
	// What is still missing.
	static const char *const cellName[9] = {"top-left", "top", "top-right", "left", "centre",
	                                        "right", "bottom-left", "bottom", "bottom-right"};
	std::vector<std::string> missing;
	for (int cam : cameras) {
		if (!seenViews[cam]) {
			missing.push_back("cam" + std::to_string(cam) + ": the board was never seen (at least " +
			                  std::to_string(minTags) + " tags)");
			continue;
		}
		std::string empty;
		for (int i = 0; i < 9; ++i)
			if (!cells[cam][i])
				empty += std::string(empty.empty() ? "" : ", ") + cellName[i];
		if (!empty.empty())
			missing.push_back("cam" + std::to_string(cam) + ": no tags yet in the image's " + empty);
	}
	for (int a1 : cameras)
		for (int b1 : cameras)
			if (a1 < b1 && !shared[{a1, b1}])
				missing.push_back("cam" + std::to_string(a1) + " and cam" + std::to_string(b1) +
				                  ": no view where both saw the board");
	std::printf("%d views in %s", views, out.c_str());
	for (int cam : cameras)
		std::printf("; cam%d saw the board in %d", cam, seenViews[cam]);
	std::printf("\n");
	if (missing.empty()) {
		std::printf("coverage complete: run doppel-calib solve --board %s --frames %s\n",
		            a.required("board").c_str(), out.c_str());
		return 0;
	}
	std::printf("still missing:\n");
	for (const auto &m : missing)
		std::printf("  %s\n", m.c_str());
	return 1;
}

} // namespace

int main(int argc, char **argv)
{
	gArgv0 = argv[0];
	if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
		std::fputs(kUsage, argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	const std::string cmd = argv[1];
	struct Cmd {
		const char *name, *help;
		std::vector<std::string> valued, flags;
		int (*run)(const Args &);
	};
	// Library warnings (OpenCV's "[ WARN:0@...]" lines) would break the
	// one-line error contract; every problem is reported by our own errors.
	cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
	const Cmd cmds[] = {
	        {"board",
	         kBoardHelp,
	         {"family", "rows", "cols", "tag-size", "gap", "first-id", "out",
	          "preview-px-per-mm"},
	         {},
	         cmdBoard},
	        {"detect", kDetectHelp, {"family", "board", "threads"}, {"fast"}, cmdDetect},
	        {"solve",
	         kSolveHelp,
	         {"board", "frames", "floor-view", "board-thickness", "lens", "huber", "outlier",
	          "min-tags", "serial", "out", "report", "threads"},
	         {"fix-intrinsics", "quiet"},
	         cmdSolve},
	        {"capture",
	         kCaptureHelp,
	         {"board", "out", "views", "interval", "min-tags", "connect", "key", "capctl"},
	         {},
	         cmdCapture},
	        {"check",
	         kCheckHelp,
	         {"calibration", "board", "frames", "threshold", "threads"},
	         {},
	         cmdCheck},
	};
	for (const auto &c : cmds) {
		if (cmd != c.name)
			continue;
		for (int i = 2; i < argc; ++i)
			if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
				std::fputs(c.help, stdout);
				return 0;
			}
		try {
			auto flags = c.flags;
			Args a = parse(argc, argv, c.valued, flags);
			if (cmd != "detect" && !a.positional.empty())
				throw Error(cmd + ": unexpected argument '" + a.positional.front() +
				            "' (see doppel-calib " + cmd + " --help)");
			return c.run(a);
		} catch (const Error &e) {
			std::fprintf(stderr, "doppel-calib: %s\n", e.what());
			return 2;
		} catch (const std::exception &e) {
			std::fprintf(stderr, "doppel-calib: %s: %s\n", cmd.c_str(), e.what());
			return 2;
		}
	}
	std::fprintf(stderr, "doppel-calib: unknown command '%s' (see doppel-calib --help)\n",
	             cmd.c_str());
	return 2;
}
