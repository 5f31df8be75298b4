// doppel-eval-calibration: the performer-calibration evaluation of issue 12.
// For every body of one half of the fixed split (data/bodies/split.json),
// every clip and every mode (quick start, full routine): doppel-fake's
// routine performer on the body with a drawn marker placement, then the clip
// retargeted onto the body; the markers (and nothing else) go through the
// doppel-solve program; the solved segment origins of the clip's frames are
// scored against the body's true joint centres, pooled per clip and over the
// gated clips, with the stature the solver reported.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "fake/bodies.hpp"
#include "fake/marker_synth.hpp"
#include "fake/placement.hpp"
#include "fake/routine_take.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"
#include "io/json_util.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "io/output_file.hpp"
#include "io/posture_jsonl.hpp"
#include "solve/evaluation.hpp"

extern char **environ;

using namespace doppel;

namespace {

const char *kHelp =
	"usage: doppel-eval-calibration [options]\n"
	"The performer-calibration evaluation (issue 12): the booth routine, then each\n"
	"CMU clip retargeted, on the held-out bodies with drawn marker placements,\n"
	"solved by doppel-solve from the markers alone, scored against the bodies'\n"
	"true joint centres on the clip's frames. Prints per mode (quick start,\n"
	"full routine) a row per clip and the gated clips pooled: pooled median and\n"
	"p95, each joint group's median, the stature error; then the joint-group\n"
	"table of the gated clips.\n"
	"\n"
	"bodies (data/bodies/split.json; see data/bodies/README.md):\n"
	"  --half H             held-out (default) or tuning\n"
	"  --cmu N              the first N CMU bodies of the half (default 6; 'all')\n"
	"  --synthetic N        the first N synthetic seeds of the half (default 6)\n"
	"  --bodies LIST        comma-separated body specs instead (synthetic:SEED,\n"
	"                       cmu:SUBJECT, cmu-clip:CLIP, FILE.bvh)\n"
	"  --split FILE         the split (default data/bodies/split.json)\n"
	"takes:\n"
	"  --clips LIST         clip names in data/motions/cmu (default: all nine)\n"
	"  --ungated LIST       clips reported but not pooled or gated (default 140_03)\n"
	"  --modes LIST         quick and/or full (default quick,full)\n"
	"  --variant V          the full mode's routine variant (default full; see\n"
	"                       doppel-fake --routine-variant), or stranger: skips,\n"
	"                       partial steps and bent limbs drawn per take\n"
	"  --placement P        drawn (default), body or file (doppel-fake --placement)\n"
	"  --noise-mm S         marker noise (default 1)\n"
	"  --dropout P          marker dropout probability (default 0)\n"
	"  --seed N             base seed of routines, placements and noise (default 1)\n"
	"solver:\n"
	"  --solver PATH        doppel-solve program (default: next to this one)\n"
	"  --solver-args ARGS   extra arguments, split at spaces (e.g. \"--height 1.8\")\n"
	"  --calib-window W     routine (default): pass --calib-seconds up to the end\n"
	"                       of the routine (the clip is never in it); solver: pass\n"
	"                       nothing, the solver's own default\n"
	"  --markerset FILE     the marker set given to doppel-solve (default\n"
	"                       data/markersets/booth13.json); the placement is drawn\n"
	"                       around the body, never read from it\n"
	"  --report-stature     pass --calibration-report FILE to the solver and read\n"
	"                       its \"stature\" (metres, or {\"value\": metres}) instead of\n"
	"                       the stderr summary; when it lists \"missed\" steps, say\n"
	"                       per mode how many skipped steps it named, and how many\n"
	"                       performed ones\n"
	"output and gates (exit 3 when one fails; full mode and gated clips unless\n"
	"quick-):\n"
	"  --per-body           also print one row per body and clip\n"
	"  --json FILE          write every figure as JSON\n"
	"  --max-median-cm X, --max-p95-cm X       pooled over the gated clips\n"
	"  --max-group-median-cm X                 every joint group's median\n"
	"  --max-stature-pct X                     every run's stature error\n"
	"  --quick-max-median-cm X, --quick-max-p95-cm X   the quick start's pooled\n"
	"  --jobs N             runs in parallel (default 1)\n"
	"  --work DIR           keep the runs' marker, truth and posture files here\n"
	"                       (default: a temporary folder, removed)\n";

struct Run {
	int body = 0, clip = 0, mode = 0; // indices
	// results
	bool ok = false;
	std::string error;
	solve::GroupErrors errors;
	double trueStature = 0.0, solvedStature = std::nan("");
	double calibSeconds = 0.0;
	std::string variant; // as performed
	// With --report-stature, when the report lists "missed" steps: the
	// steps skipped (quick start: all but the first), how many of them the
	// report names as missed, and the performed ones it names.
	bool haveMissed = false;
	int skipped = 0, skippedReported = 0, performedReported = 0;
};

std::vector<std::string> splitList(const std::string &s, char sep)
{
	std::vector<std::string> out;
	std::stringstream ss(s);
	std::string item;
	while (std::getline(ss, item, sep))
		if (!item.empty())
			out.push_back(item);
	return out;
}

uint64_t mix(uint64_t a, uint64_t b)
{
	uint64_t x = a * 0x9e3779b97f4a7c15ull ^ (b + 0x7f4a7c159e3779b9ull + (a << 6) + (a >> 2));
	x ^= x >> 31;
	x *= 0xbf58476d1ce4e5b9ull;
	x ^= x >> 27;
	return x;
}

// Runs @argv, stdout to /dev/null, stderr to @errPath. Returns the exit
// status, or -1 when it could not start or was killed (@why says which).
int runProgram(const std::vector<std::string> &argv, const std::string &errPath, std::string *why)
{
	std::vector<char *> cargs;
	for (const auto &a : argv)
		cargs.push_back(const_cast<char *>(a.c_str()));
	cargs.push_back(nullptr);
	posix_spawn_file_actions_t fa;
	posix_spawn_file_actions_init(&fa);
	posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
	posix_spawn_file_actions_addopen(&fa, 2, errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
	pid_t pid = 0;
	int rc = posix_spawn(&pid, cargs[0], &fa, nullptr, cargs.data(), environ);
	posix_spawn_file_actions_destroy(&fa);
	if (rc != 0) {
		*why = "could not start: " + std::string(std::strerror(rc));
		return -1;
	}
	int status = 0;
	while (waitpid(pid, &status, 0) < 0)
		if (errno != EINTR) {
			*why = "lost: " + std::string(std::strerror(errno));
			return -1;
		}
	if (WIFSIGNALED(status))
		*why = "killed by signal " + std::to_string(WTERMSIG(status));
	else if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
		*why = "could not run (exit 127)";
	return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string readText(const std::string &path)
{
	std::ifstream in(path);
	std::stringstream ss;
	ss << in.rdbuf();
	return ss.str();
}

std::string lastLine(const std::string &text)
{
	std::string t = text;
	while (!t.empty() && t.back() == '\n')
		t.pop_back();
	size_t nl = t.rfind('\n');
	return nl == std::string::npos ? t : t.substr(nl + 1);
}

struct Setup {
	std::vector<fake::Body> bodies;
	std::vector<std::string> clipNames;
	std::vector<std::unique_ptr<io::MappedClip>> clips;
	std::vector<bool> gated;
	std::vector<std::string> modes; // "quick", "full"
	fake::RoutineVariant fullVariant;
	std::string placement = "drawn";
	double noiseMm = 1.0, dropout = 0.0;
	uint64_t seed = 1;
	solve::MarkerSet set;
	std::string markerSetPath, solver, work;
	std::vector<std::string> solverArgs;
	bool routineWindow = true, reportStature = false, keepFiles = false, stranger = false;
};

void perform(const Setup &S, Run &r, int index)
{
	const fake::Body &body = S.bodies[r.body];
	const io::MappedClip &clip = *S.clips[r.clip];
	r.trueStature = body.stature;
	// Quick and full takes of one body and clip share the placement, the
	// routine's draws and the noise: they differ only in what is performed.
	const uint64_t takeSeed = mix(mix(S.seed, static_cast<uint64_t>(r.body) + 1), static_cast<uint64_t>(r.clip) + 1);
	fake::RoutineVariant variant = S.modes[r.mode] == "quick" ? fake::parseRoutineVariant("quick")
				       : S.stranger			  ? fake::strangerVariant(mix(takeSeed, 4))
									  : S.fullVariant;
	r.variant = fake::routineVariantName(variant);
	fake::RoutineTake take(body.skeleton, variant, takeSeed, &clip, 0.0);
	fake::SynthOptions so;
	so.noiseMm = S.noiseMm;
	so.dropout = S.dropout;
	so.seed = mix(takeSeed, 3);
	std::optional<fake::Placement> placement;
	if (S.placement == "drawn")
		placement = fake::drawPlacement(body.skeleton, S.set, mix(takeSeed, 2));
	else if (S.placement == "body")
		placement = fake::nominalPlacement(body.skeleton, S.set);
	fake::MarkerSynth synth(placement ? fake::wornMarkerSet(S.set, *placement) : S.set, so);
	const std::string stem = S.work + "/run" + std::to_string(index) + "_" + S.modes[r.mode] + "_" +
				 S.clipNames[r.clip];
	const std::string markers = stem + ".markers.jsonl", solved = stem + ".posture.jsonl",
			  err = stem + ".solve.txt", report = stem + ".report.json";
	std::map<int64_t, solve::Origins> truth;
	{
		std::ofstream out(markers);
		for (int i = 0; i < take.frameCount(); ++i) {
			const model::Pose pose = model::forwardKinematics(take.skeleton(), take.posture(i));
			out << io::formatMarkerLine(synth.frame(pose, i, i * take.frameTime()), S.set) << '\n';
			if (i >= take.clipFirstFrame())
				truth[i] = pose.position;
		}
		if (!out.flush()) {
			r.error = markers + ": write error";
			return;
		}
	}
	std::vector<std::string> argv = {S.solver, "--markerset", S.markerSetPath, "--in", markers, "--out", solved};
	r.calibSeconds = take.routine().duration();
	if (S.routineWindow) {
		char buf[32];
		std::snprintf(buf, sizeof buf, "%.3f", r.calibSeconds);
		argv.insert(argv.end(), {"--calib-seconds", buf});
	}
	if (S.reportStature)
		argv.insert(argv.end(), {"--calibration-report", report});
	argv.insert(argv.end(), S.solverArgs.begin(), S.solverArgs.end());
	std::string why;
	const int rc = runProgram(argv, err, &why);
	const std::string errText = readText(err);
	if (rc != 0) {
		r.error = S.solver + (rc < 0 ? " " + why : " exited " + std::to_string(rc)) + ": " + lastLine(errText);
		return;
	}
	try {
		std::ifstream in = io::openInputFile(solved);
		std::vector<io::PostureRecord> recs = io::readPostureJsonl(in, solved);
		size_t matched = 0;
		for (const auto &p : recs) {
			auto it = truth.find(p.frame);
			if (it == truth.end())
				continue;
			r.errors.add(it->second, p.origins);
			++matched;
		}
		if (matched * 10 < truth.size() * 9) {
			r.error = solved + ": only " + std::to_string(matched) + " of the clip's " +
				  std::to_string(truth.size()) + " frames solved";
			return;
		}
		if (S.reportStature) {
			nlohmann::json j = io::json_util::parse(io::json_util::readFile(report), report);
			const nlohmann::json *v = j.contains("stature") ? &j["stature"] : nullptr;
			if (v && v->is_object() && v->contains("value"))
				v = &(*v)["value"];
			if (!v || !v->is_number())
				throw io::InputError(report + ": stature: expected a number (metres) or {\"value\": metres}");
			r.solvedStature = v->get<double>();
			if (j.contains("missed") && j["missed"].is_array()) {
				std::set<std::string> missed;
				for (const auto &m : j["missed"])
					if (m.is_string()) // "STEP" or "STEP: why"
						missed.insert(m.get<std::string>().substr(0, m.get<std::string>().find(':')));
				r.haveMissed = true;
				for (int i = 0; i < solve::kRoutineStepCount; ++i) {
					const bool skip = (variant.quick && i > 0) || variant.how[i] == fake::StepHow::Skipped;
					const bool named = missed.count(std::string(solve::kRoutine[i].name)) != 0;
					r.skipped += skip;
					r.skippedReported += skip && named;
					r.performedReported += !skip && named;
				}
			}
		} else {
			static const std::regex kStature("stature ([0-9.]+) m");
			std::smatch m;
			if (std::regex_search(errText, m, kStature))
				r.solvedStature = std::stod(m[1]);
		}
	} catch (const io::InputError &e) {
		r.error = e.what();
		return;
	}
	if (!S.keepFiles)
		for (const std::string &f : {markers, solved, err, report})
			std::remove(f.c_str());
	r.ok = true;
}

double quantileOf(std::vector<double> v, double q)
{
	if (v.empty())
		return std::nan("");
	std::sort(v.begin(), v.end());
	double pos = q * static_cast<double>(v.size() - 1);
	size_t i = static_cast<size_t>(pos);
	double f = pos - static_cast<double>(i);
	return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

std::string jsonFigures(const solve::GroupErrors &e)
{
	char buf[160];
	std::string out = "{";
	for (int g = 0; g < solve::kJointGroupCount; ++g) {
		auto f = e.group(static_cast<solve::JointGroup>(g));
		std::snprintf(buf, sizeof buf, "\"%s\":{\"median_cm\":%.3f,\"p95_cm\":%.3f},",
			      solve::jointGroupName(static_cast<solve::JointGroup>(g)), f.median * 100, f.p95 * 100);
		out += buf;
	}
	auto f = e.pooled();
	std::snprintf(buf, sizeof buf, "\"pooled\":{\"median_cm\":%.3f,\"p95_cm\":%.3f},\"frames\":%zu}", f.median * 100,
		      f.p95 * 100, e.frames());
	return out + buf;
}

} // namespace

int main(int argc, char **argv)
{
	cli::Args args(argc, argv,
		       {"--half", "--cmu", "--synthetic", "--bodies", "--split", "--clips", "--ungated", "--modes",
			"--variant", "--placement", "--noise-mm", "--dropout", "--seed", "--solver", "--solver-args",
			"--calib-window", "--markerset", "--json", "--max-median-cm", "--max-p95-cm",
			"--max-group-median-cm", "--max-stature-pct", "--quick-max-median-cm", "--quick-max-p95-cm",
			"--jobs", "--work"},
		       {"--per-body", "--report-stature"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	Setup S;
	S.noiseMm = args.num("--noise-mm", 1.0, 0.0, 100.0);
	S.dropout = args.num("--dropout", 0.0, 0.0, 0.9);
	S.seed = static_cast<uint64_t>(args.integer("--seed", 1, 0, 1000000000000000LL));
	const int jobs = static_cast<int>(args.integer("--jobs", 1, 1, 64));
	const double maxMedian = args.num("--max-median-cm", 1e9, 0.0, 1e9);
	const double maxP95 = args.num("--max-p95-cm", 1e9, 0.0, 1e9);
	const double maxGroupMedian = args.num("--max-group-median-cm", 1e9, 0.0, 1e9);
	const double maxStature = args.num("--max-stature-pct", 1e9, 0.0, 1e9);
	const double quickMaxMedian = args.num("--quick-max-median-cm", 1e9, 0.0, 1e9);
	const double quickMaxP95 = args.num("--quick-max-p95-cm", 1e9, 0.0, 1e9);
	long long cmuCount = 6, synthCount = 6;
	if (args.str("--cmu", "") == "all")
		cmuCount = 1000000;
	else
		cmuCount = args.integer("--cmu", 6, 0, 1000000);
	synthCount = args.integer("--synthetic", 6, 0, 1000000);
	auto usage = [](const std::string &msg) {
		std::fprintf(stderr, "doppel-eval-calibration: %s\n", msg.c_str());
		return 2;
	};
	if (!args.error().empty())
		return usage(args.error());
	const std::string half = args.str("--half", "held-out");
	if (half != "held-out" && half != "tuning")
		return usage("--half: '" + half + "': expected held-out or tuning");
	if (args.has("--bodies") && (args.has("--cmu") || args.has("--synthetic") || args.has("--half")))
		return usage("--bodies: not with --cmu, --synthetic or --half");
	S.placement = args.str("--placement", "drawn");
	if (S.placement != "drawn" && S.placement != "body" && S.placement != "file")
		return usage("--placement: '" + S.placement + "': expected drawn, body or file");
	const std::string window = args.str("--calib-window", "routine");
	if (window != "routine" && window != "solver")
		return usage("--calib-window: '" + window + "': expected routine or solver");
	S.routineWindow = window == "routine";
	S.reportStature = args.has("--report-stature");
	S.modes = splitList(args.str("--modes", "quick,full"), ',');
	if (S.modes.empty())
		return usage("--modes: empty");
	for (const auto &m : S.modes)
		if (m != "quick" && m != "full")
			return usage("--modes: '" + m + "': expected quick or full");
	S.stranger = args.str("--variant", "") == "stranger";
	try {
		if (!S.stranger)
			S.fullVariant = fake::parseRoutineVariant(args.str("--variant", "full"));
	} catch (const std::invalid_argument &e) {
		return usage(std::string("--variant") + (e.what() + std::strlen("--routine-variant")));
	}
	S.solverArgs = splitList(args.str("--solver-args", ""), ' ');
	if (args.has("--solver")) {
		S.solver = args.str("--solver", "");
	} else {
		std::error_code ec;
		auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
		S.solver = (ec ? std::filesystem::path(argv[0]) : self).parent_path().string() + "/doppel-solve";
	}
	if (access(S.solver.c_str(), X_OK) != 0)
		return usage("--solver: " + S.solver + ": not an executable program");
	int status = 0;
	try {
		S.markerSetPath = args.str("--markerset", cli::dataPath("markersets/booth13.json"));
		S.set = io::loadMarkerSet(S.markerSetPath);
		const io::JointMap map = io::loadJointMap(cli::dataPath("jointmaps/cmu.json"));
		const std::string dataDir = DOPPEL_DATA_DIR;
		std::vector<std::string> specs;
		if (args.has("--bodies")) {
			specs = splitList(args.str("--bodies", ""), ',');
			if (specs.empty())
				return usage("--bodies: empty");
		} else {
			const fake::BodySplit split = fake::loadBodySplit(args.str("--split", cli::dataPath("bodies/split.json")));
			const auto &list = half == "held-out" ? split.heldOut : split.tuning;
			// Spread over the list (CMU subjects, then the clips' subjects).
			const size_t n = std::min<size_t>(list.size(), static_cast<size_t>(cmuCount));
			for (size_t i = 0; i < n; ++i)
				specs.push_back(list[i * list.size() / n]);
			for (const auto &s : half == "held-out" ? split.heldOutSynthetic(static_cast<int>(synthCount))
								: split.tuningSynthetic(static_cast<int>(synthCount)))
				specs.push_back(s);
		}
		if (specs.empty())
			return usage("no bodies (--cmu 0 --synthetic 0)");
		for (const auto &s : specs)
			S.bodies.push_back(fake::bodyFromSpec(s, map, dataDir));
		S.clipNames = splitList(args.str("--clips", "16_47,16_20,16_27,08_04,132_17,09_01,16_36,13_18,140_03"), ',');
		if (S.clipNames.empty())
			return usage("--clips: empty");
		const auto ungated = splitList(args.str("--ungated", "140_03"), ',');
		for (const auto &c : S.clipNames) {
			if (c.find('/') != std::string::npos)
				return usage("--clips: '" + c + "': a clip name in data/motions/cmu, without .bvh");
			const std::string path = dataDir + "/motions/cmu/" + c + ".bvh";
			S.clips.push_back(std::make_unique<io::MappedClip>(io::loadBvh(path), map, path));
			S.gated.push_back(std::find(ungated.begin(), ungated.end(), c) == ungated.end());
		}
		bool removeWork = false;
		if (args.has("--work")) {
			S.work = args.str("--work", "");
			S.keepFiles = true;
			std::error_code ec;
			std::filesystem::create_directories(S.work, ec);
			if (ec)
				throw io::InputError("--work: " + S.work + ": " + ec.message());
		} else {
			char tmpl[] = "/tmp/doppel-eval-calibration.XXXXXX";
			if (!mkdtemp(tmpl))
				throw io::InputError(std::string("/tmp: cannot create a folder: ") + std::strerror(errno));
			S.work = tmpl;
			removeWork = true;
		}
		std::vector<Run> runs;
		for (int m = 0; m < static_cast<int>(S.modes.size()); ++m)
			for (int c = 0; c < static_cast<int>(S.clips.size()); ++c)
				for (int b = 0; b < static_cast<int>(S.bodies.size()); ++b) {
					Run r;
					r.body = b;
					r.clip = c;
					r.mode = m;
					runs.push_back(std::move(r));
				}
		std::printf("doppel-eval-calibration: %zu bodies (%s), %zu clips, placement %s, noise %.1f mm, seed %llu, "
			    "%zu runs through %s\n",
			    S.bodies.size(), args.has("--bodies") ? "given" : half.c_str(), S.clips.size(),
			    S.placement.c_str(), S.noiseMm, static_cast<unsigned long long>(S.seed), runs.size(),
			    S.solver.c_str());
		std::string bodyLine;
		for (const auto &b : S.bodies) {
			char buf[96];
			std::snprintf(buf, sizeof buf, "%s%s %.2f m", bodyLine.empty() ? "" : ", ", b.name.c_str(), b.stature);
			bodyLine += buf;
		}
		std::printf("  bodies: %s\n", bodyLine.c_str());
		std::fflush(stdout);
		std::atomic<size_t> next{0};
		auto worker = [&] {
			for (size_t i; (i = next++) < runs.size();)
				perform(S, runs[i], static_cast<int>(i));
		};
		std::vector<std::thread> pool;
		for (int j = 0; j < jobs; ++j)
			pool.emplace_back(worker);
		for (auto &t : pool)
			t.join();
		if (removeWork)
			std::filesystem::remove_all(S.work);
		int failed = 0;
		for (const auto &r : runs)
			if (!r.ok) {
				++failed;
				std::fprintf(stderr, "doppel-eval-calibration: %s on %s (%s): %s\n", S.clipNames[r.clip].c_str(),
					     S.bodies[r.body].name.c_str(), S.modes[r.mode].c_str(), r.error.c_str());
			}
		if (failed)
			status = 1;
		std::string json = "{\"format\":\"doppel-eval-calibration\",\"version\":1,\"modes\":{";
		std::vector<std::string> gateFailures;
		for (int m = 0; m < static_cast<int>(S.modes.size()); ++m) {
			const bool quick = S.modes[m] == "quick";
			std::printf("\n%s (%s):\n", quick ? "quick start" : "full routine",
				    quick      ? "stand still only"
				    : S.stranger ? "stranger: a variant drawn per take"
						 : fake::routineVariantName(S.fullVariant).c_str());
			std::printf("  %-18s %6s | pooled median    p95 | medians: hips knees ankles should elbows wrists  head | stature err %%: median   max\n",
				    "clip", "frames");
			solve::GroupErrors all;
			std::vector<double> allStature;
			json += std::string(m ? "," : "") + "\"" + S.modes[m] + "\":{\"clips\":{";
			auto row = [&](const std::string &name, const solve::GroupErrors &e, const std::vector<double> &st) {
				std::printf("  %-18s %6zu |        %6.2f %6.2f |         ", name.c_str(), e.frames(),
					    e.pooled().median * 100, e.pooled().p95 * 100);
				for (int g = 0; g < solve::kJointGroupCount; ++g)
					std::printf(" %5.2f", e.group(static_cast<solve::JointGroup>(g)).median * 100);
				std::vector<double> absSt;
				for (double v : st)
					absSt.push_back(std::abs(v));
				std::printf(" |                %6.2f %5.2f\n", quantileOf(absSt, 0.5),
					    absSt.empty() ? std::nan("") : *std::max_element(absSt.begin(), absSt.end()));
			};
			for (int c = 0; c < static_cast<int>(S.clips.size()); ++c) {
				solve::GroupErrors clipErr;
				std::vector<double> st;
				for (const auto &r : runs) {
					if (r.mode != m || r.clip != c || !r.ok)
						continue;
					clipErr.merge(r.errors);
					const double pct = 100.0 * (r.solvedStature - r.trueStature) / r.trueStature;
					st.push_back(pct);
					if (args.has("--per-body")) {
						char label[64];
						std::snprintf(label, sizeof label, "  %s", S.bodies[r.body].name.c_str());
						row(label, r.errors, {pct});
					}
					if (!quick && S.gated[c] && args.has("--max-stature-pct") && !(std::abs(pct) <= maxStature))
						gateFailures.push_back("stature of " + S.bodies[r.body].name + " on " + S.clipNames[c] +
								       (std::isnan(pct) ? " not reported by the solver"
										       : " off by " + std::to_string(pct) + " %"));
				}
				row(S.clipNames[c] + (S.gated[c] ? "" : "*"), clipErr, st);
				json += std::string(c ? "," : "") + "\"" + S.clipNames[c] + "\":" + jsonFigures(clipErr);
				if (S.gated[c]) {
					all.merge(clipErr);
					allStature.insert(allStature.end(), st.begin(), st.end());
				}
			}
			row("gated", all, allStature);
			{
				int runsWith = 0, skipped = 0, named = 0, wrong = 0;
				for (const auto &r : runs)
					if (r.mode == m && r.ok && r.haveMissed) {
						++runsWith;
						skipped += r.skipped;
						named += r.skippedReported;
						wrong += r.performedReported;
					}
				if (runsWith)
					std::printf("  missed steps: the reports of %d runs name %d of the %d steps skipped, and %d "
						    "steps performed\n",
						    runsWith, named, skipped, wrong);
			}
			std::printf("  (* reported, not pooled or gated; stature error: solved - true, %% of true)\n");
			std::printf("  joint groups over the gated clips:\n%s", all.table("    ").c_str());
			json += "},\"gated\":" + jsonFigures(all) + "}";
			const double med = all.pooled().median * 100, p95 = all.pooled().p95 * 100;
			if (all.frames() == 0) {
				gateFailures.push_back(S.modes[m] + ": no frames scored");
				continue;
			}
			if (quick) {
				if (med > quickMaxMedian || p95 > quickMaxP95)
					gateFailures.push_back("quick start pooled median/p95 " + std::to_string(med) + "/" +
							       std::to_string(p95) + " cm");
			} else {
				if (med > maxMedian || p95 > maxP95)
					gateFailures.push_back("full routine pooled median/p95 " + std::to_string(med) + "/" +
							       std::to_string(p95) + " cm");
				for (int g = 0; g < solve::kJointGroupCount; ++g) {
					const double gm = all.group(static_cast<solve::JointGroup>(g)).median * 100;
					if (gm > maxGroupMedian)
						gateFailures.push_back(std::string("full routine ") +
								       solve::jointGroupName(static_cast<solve::JointGroup>(g)) +
								       " median " + std::to_string(gm) + " cm");
				}
			}
		}
		json += "},\"runs\":[";
		for (size_t i = 0; i < runs.size(); ++i) {
			const Run &r = runs[i];
			char buf[512];
			std::snprintf(buf, sizeof buf,
				      "%s{\"mode\":\"%s\",\"variant\":\"%s\",\"clip\":\"%s\",\"body\":\"%s\",\"ok\":%s,"
				      "\"stature_true\":%.4f,\"stature_solved\":",
				      i ? "," : "", S.modes[r.mode].c_str(), r.variant.c_str(), S.clipNames[r.clip].c_str(),
				      S.bodies[r.body].name.c_str(), r.ok ? "true" : "false", r.trueStature);
			json += buf;
			if (std::isnan(r.solvedStature))
				json += "null";
			else {
				std::snprintf(buf, sizeof buf, "%.4f", r.solvedStature);
				json += buf;
			}
			json += ",\"errors\":" + jsonFigures(r.errors) + "}";
		}
		json += "]}\n";
		if (args.has("--json")) {
			io::OutputFile f(args.str("--json", ""));
			f.stream() << json;
			f.commit();
		}
		if (std::fflush(stdout) != 0 || std::ferror(stdout))
			throw io::InputError("standard output: write error");
		for (const auto &g : gateFailures)
			std::fprintf(stderr, "doppel-eval-calibration: over the gate: %s\n", g.c_str());
		if (status == 0 && !gateFailures.empty())
			status = 3;
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-eval-calibration: %s\n", e.what());
		return 1;
	} catch (const std::invalid_argument &e) {
		std::fprintf(stderr, "doppel-eval-calibration: %s\n", e.what());
		return 1;
	}
	return status;
}
