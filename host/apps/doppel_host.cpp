// doppel-host: the avatar host. Headless runs take marker JSONL (through
// performer calibration and the solver, as doppel-solve) or a scripted
// performer (fake:SCENARIO, through marker synthesis and the solver), run
// the avatar controller and the opponent at a fixed rate and write the
// evaluation log (host/src/control/README.md). `doppel-host build-db`
// computes the reaction database's keys and keytimes.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "control/coordinator.hpp"
#include "control/input_buffer.hpp"
#include "control/library_files.hpp"
#include "control/opponent.hpp"
#include "walk/walk_detector.hpp"
#include "fake/marker_synth.hpp"
#include "fake/scripted_performer.hpp"
#include "fake/takes.hpp"
#include "io/input_error.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "solve/sequence.hpp"

using namespace doppel;
namespace fs = std::filesystem;

namespace {

const char *kHelp =
	"usage: doppel-host --headless --input FILE.jsonl|fake:SCENARIO --log-json OUT.jsonl [options]\n"
	"       doppel-host build-db CLIP.bvh... [--out INDEX.json]\n"
	"Drive the avatar from the player's markers: tracking control, the opponent,\n"
	"reactions to impacts (M. Oshita, ACE 2006). Headless runs write one log line\n"
	"per controller step (fields: host/src/control/README.md).\n"
	"\n"
	"  --headless           run without the renderer (required: this build has none)\n"
	"  --markerset FILE     marker set (default data/markersets/booth13.json)\n"
	"  --input SRC          marker JSONL file, or fake:SCENARIO with a scripted\n"
	"                       performer (idle, sway, punches, walk, turn, squat, step,\n"
	"                       arms) or a seeded take (walk-1hz, walk-1.5hz, walk-2hz,\n"
	"                       walk-3hz, walk-turn, walk-hesitant, walk-backward,\n"
	"                       walk-dropout, mixed: host/src/fake/takes.hpp; its own\n"
	"                       length, noise and dropouts) through marker synthesis\n"
	"  --hits FILE          scripted hits, JSONL {\"t\",\"segment\",\"direction\",\"impulse\"}\n"
	"  --seed N             opponent's random choices and fake marker noise (default 1)\n"
	"  --log-json FILE      evaluation log, JSONL (written atomically)\n"
	"  --seconds S          fake scripted performers: length (default 10)\n"
	"  --noise-mm S         fake scripted performers: marker noise sigma (default 1)\n"
	"  --calib-seconds S    performer calibration window (default 2)\n"
	"  --height M           prior stature (default 1.70)\n"
	"  --rate HZ            controller rate, 100 .. 1000 (default 100)\n"
	"  --motions DIR        motion library folder (default data/motions): cmu/13_18.bvh\n"
	"                       (opponent), cmu/140_03.bvh (stand-up), reactions/\n"
	"  --reactions FILE     reaction index from build-db (default DIR/reactions/index.json\n"
	"                       if present, else every reactions/*.bvh with its sidecar)\n"
	"  --no-opponent        no opponent\n"
	"  --no-walk            no walking in place (the walking motion is built from\n"
	"                       DIR/cmu/16_47, 08_04, 132_17, 16_27, 16_20, 09_01, 16_36)\n"
	"  --no-player-recovery the player's step never turns a fall into a recovery\n"
	"  --quiet              no calibration or run summary on stderr\n"
	"build-db:\n"
	"  CLIP.bvh...          reaction clips (io::writeBvh format) with NAME.json sidecars\n"
	"  --out FILE           index to write (default: index.json beside the first clip)\n";

std::string jsonStr(const std::string &s)
{
	std::string o = "\"";
	for (char c : s) {
		if (c == '"' || c == '\\')
			o += '\\';
		if (static_cast<unsigned char>(c) < 0x20)
			continue;
		o += c;
	}
	return o + "\"";
}

void num(std::string &o, double v)
{
	char b[32];
	if (!std::isfinite(v))
		v = 0.0;
	std::snprintf(b, sizeof b, "%.4f", v);
	if (std::strcmp(b, "-0.0000") == 0)
		std::strcpy(b, "0.0000");
	o += b;
}

void vec(std::string &o, const model::Vec3 &v)
{
	o += '[';
	num(o, v.x);
	o += ',';
	num(o, v.y);
	o += ',';
	num(o, v.z);
	o += ']';
}

void segments(std::string &o, const model::Pose &p)
{
	o += '{';
	for (int s = 0; s < model::kSegmentCount; ++s) {
		if (s)
			o += ',';
		o += '"';
		o += model::segmentName(s);
		o += "\":";
		vec(o, p.position[static_cast<size_t>(s)]);
	}
	o += '}';
}

void weights(std::string &o, const control::PartWeights &w)
{
	o += '{';
	for (int p = 0; p < control::kPartCount; ++p) {
		if (p)
			o += ',';
		o += '"';
		o += control::partName(p);
		o += "\":";
		num(o, w[static_cast<size_t>(p)]);
	}
	o += '}';
}

const char *opponentMode(control::Opponent::Mode m)
{
	switch (m) {
	case control::Opponent::Mode::kApproach:
		return "approach";
	case control::Opponent::Mode::kAttack:
		return "attack";
	case control::Opponent::Mode::kWait:
		return "wait";
	}
	return "wait";
}

// One log line per controller step (the contract of issue 11).
std::string logLine(const control::AvatarStatus &s, const control::MotionLibrary &lib,
		    const control::Opponent *opp, int hitsApplied)
{
	std::string o;
	o.reserve(2600);
	o += "{\"t\":";
	num(o, s.t);
	o += ",\"walk\":{\"state\":\"";
	o += walk::walkStateName(s.walk.state);
	o += "\",\"speed\":";
	num(o, s.walking ? s.walk.speed : 0.0);
	o += ",\"turn\":";
	num(o, s.walking ? s.walk.turn : 0.0);
	o += ",\"walking\":";
	o += s.walking ? "true" : "false";
	o += '}';
	o += ",\"reaction\":{\"phase\":\"";
	o += control::phaseName(s.phase);
	o += "\",\"type\":";
	const char *type = control::reactionTypeName(s.type);
	o += type ? std::string("\"") + type + "\"" : std::string("null");
	o += ",\"clip\":";
	if (s.standingUp && lib.standUp)
		o += jsonStr(lib.standUp->name);
	else if (s.clip >= 0)
		o += jsonStr(lib.reactions[static_cast<size_t>(s.clip)].motion.name);
	else
		o += "null";
	o += ",\"recovered_by_player\":";
	o += s.recoveredByPlayer ? "true" : "false";
	o += "},\"balance\":{\"xcom\":[";
	num(o, s.balance.xcom.x);
	o += ',';
	num(o, s.balance.xcom.z);
	o += "],\"inside\":";
	o += s.balance.inside ? "true" : "false";
	o += "},\"weights\":";
	weights(o, s.input);
	o += ",\"system_weights\":";
	weights(o, s.system);
	o += ",\"root\":";
	vec(o, s.pose.position[model::kPelvis]);
	o += ",\"heading\":";
	num(o, s.heading);
	o += ",\"segments\":";
	segments(o, s.pose);
	o += ",\"input_segments\":";
	segments(o, s.inputPose);
	o += ",\"feet_locked\":[";
	o += s.footLocked[0] ? "true," : "false,";
	o += s.footLocked[1] ? "true]" : "false]";
	o += ",\"impacts\":" + std::to_string(hitsApplied);
	if (opp) {
		o += ",\"opponent\":{\"root\":";
		vec(o, opp->pose().position[model::kPelvis]);
		o += ",\"mode\":\"";
		o += opponentMode(opp->mode());
		o += "\",\"segments\":";
		segments(o, opp->pose());
		o += '}';
	}
	o += "}\n";
	return o;
}

// An output file written to a temporary beside it and renamed into place
// only when everything was written.
class AtomicOut {
public:
	explicit AtomicOut(std::string path) : path_(std::move(path)), tmp_(path_ + ".tmp")
	{
		f_ = std::fopen(tmp_.c_str(), "wb");
		if (!f_)
			throw io::InputError(path_ + ": cannot create file (" + std::strerror(errno) + ")");
	}
	~AtomicOut()
	{
		if (f_) {
			std::fclose(f_);
			std::remove(tmp_.c_str());
		}
	}
	void write(const std::string &s)
	{
		if (std::fwrite(s.data(), 1, s.size(), f_) != s.size())
			ok_ = false;
	}
	void commit()
	{
		const bool closed = std::fclose(f_) == 0;
		f_ = nullptr;
		if (!ok_ || !closed) {
			std::remove(tmp_.c_str());
			throw io::InputError(path_ + ": write error");
		}
		if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
			std::remove(tmp_.c_str());
			throw io::InputError(path_ + ": cannot replace file (" + std::strerror(errno) + ")");
		}
	}

private:
	std::string path_, tmp_;
	std::FILE *f_ = nullptr;
	bool ok_ = true;
};

int buildDb(int argc, char **argv)
{
	std::vector<std::string> clips;
	std::string out;
	for (int i = 2; i < argc; ++i) {
		std::string a = argv[i];
		if (a == "-h" || a == "--help") {
			std::fputs(kHelp, stdout);
			return 0;
		}
		if (a == "--out") {
			if (i + 1 >= argc) {
				std::fprintf(stderr, "doppel-host build-db: --out: needs a value\n");
				return 2;
			}
			out = argv[++i];
		} else if (a.size() > 1 && a[0] == '-') {
			std::fprintf(stderr, "doppel-host build-db: %s: unknown option (see --help)\n", a.c_str());
			return 2;
		} else {
			clips.push_back(a);
		}
	}
	if (clips.empty()) {
		std::fprintf(stderr, "doppel-host build-db: no clips given (see --help)\n");
		return 2;
	}
	if (out.empty())
		out = (fs::path(clips.front()).parent_path() / "index.json").string();
	try {
		std::vector<control::ReactionClip> loaded;
		std::vector<std::string> files;
		const fs::path base = fs::absolute(fs::path(out).parent_path().empty() ? fs::path(".")
										       : fs::path(out).parent_path());
		for (const std::string &c : clips) {
			control::ReactionClip rc = control::loadReactionClip(c);
			const control::Keytimes &k = rc.keytimes;
			std::printf("%s: %s, key at %.3f s (|XcoM| %.3f leg lengths), impact %.3f, phase2 %.3f, phase3 %.3f, end %.3f s\n",
				    c.c_str(), control::outcomeName(rc.outcome), k.key,
				    std::hypot(rc.key[0], rc.key[2]), k.impact, k.phase2, k.phase3, k.end);
			files.push_back(fs::absolute(c).lexically_relative(base).string());
			loaded.push_back(std::move(rc));
		}
		control::writeReactionIndex(out, files, loaded);
		std::printf("doppel-host build-db: %zu clips -> %s\n", loaded.size(), out.c_str());
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-host build-db: %s\n", e.what());
		return 1;
	}
	return 0;
}

// The solved player motion: (t, posture) per input frame, and the body.
struct Solved {
	std::vector<double> t;
	std::vector<model::Posture> postures;
	std::vector<std::array<double, model::kSegmentCount>> confidence;
	model::Skeleton skeleton;
	std::string summary;
};

Solved solveInput(const std::string &input, const solve::MarkerSet &set, const solve::SequenceOptions &so,
		  double seconds, double noiseMm, uint64_t seed)
{
	std::vector<solve::MarkerFrame> frames;
	if (input.rfind("fake:", 0) == 0) {
		const std::string name = input.substr(5);
		auto script = fake::scriptFromName(name);
		std::optional<fake::Take> take;
		if (!script)
			take = fake::namedTake(name, seed);
		if (!script && !take) {
			std::string all;
			for (const auto &n : fake::scriptNames())
				all += (all.empty() ? "" : ", ") + n;
			for (const auto &n : fake::takeNames())
				all += ", " + n;
			throw io::InputError("--input: '" + name + "' is not a scenario (" + all + ")");
		}
		fake::ScriptOptions sc;
		fake::ScriptedPerformer perf(script ? *script : fake::Script::kIdle, sc);
		fake::SynthOptions syn;
		syn.noiseMm = noiseMm;
		syn.seed = seed;
		if (take) { // a take brings its body, noise, length and dropouts
			syn.noiseMm = take->style().noiseMm;
			syn.blackouts = take->blackouts();
			seconds = take->duration();
		}
		fake::MarkerSynth synth(set, syn);
		const double fps = 100.0;
		const int n = std::max(1, static_cast<int>(seconds * fps));
		for (int i = 0; i < n; ++i) {
			const double t = i / fps;
			const model::Pose pose = take ? model::forwardKinematics(take->skeleton(), take->posture(t))
						      : model::forwardKinematics(perf.skeleton(), perf.posture(t));
			frames.push_back(synth.frame(pose, i, t));
		}
	} else {
		std::ifstream in = io::openInputFile(input);
		frames = io::readMarkerJsonl(in, set, input);
		if (frames.empty())
			throw io::InputError(input + ": no marker frames");
		for (size_t i = 1; i < frames.size(); ++i)
			if (!(frames[i].t >= frames[i - 1].t))
				throw io::InputError(input + ": frame " + std::to_string(frames[i].frame) + ": t goes backwards");
	}
	Solved out;
	solve::CalibrationReport rep;
	solve::PerformerModel pm;
	std::vector<solve::SolveResult> res;
	try {
		res = solve::solveSequence(frames, set, so, &rep, &pm);
	} catch (const std::invalid_argument &e) {
		throw io::InputError(input + ": " + e.what());
	}
	out.skeleton = pm.skeleton;
	out.summary = rep.summary();
	for (size_t i = 0; i < frames.size(); ++i) {
		if (!res[i].valid)
			continue;
		out.t.push_back(frames[i].t);
		out.postures.push_back(res[i].posture);
		out.confidence.push_back(res[i].confidence);
	}
	if (out.t.empty())
		throw io::InputError(input + ": no frame shows the pelvis");
	return out;
}

void loadLibrary(const std::string &dir, const std::string &reactions, control::MotionLibrary &lib,
		 std::unique_ptr<control::MotionClip> &boxing, bool wantOpponent, bool quiet)
{
	const std::string cmuMap = cli::dataPath("jointmaps/cmu.json");
	if (wantOpponent)
		boxing = std::make_unique<control::MotionClip>(control::loadMappedClip(dir + "/cmu/13_18.bvh", cmuMap));
	lib.setStandUp(control::loadMappedClip(dir + "/cmu/140_03.bvh", cmuMap));
	std::string index = reactions;
	if (index.empty() && fs::exists(dir + "/reactions/index.json"))
		index = dir + "/reactions/index.json";
	if (!index.empty()) {
		control::loadReactionIndex(index, lib);
	} else if (fs::is_directory(dir + "/reactions")) {
		std::vector<std::string> clips;
		for (const auto &e : fs::directory_iterator(dir + "/reactions"))
			if (e.path().extension() == ".bvh")
				clips.push_back(e.path().string());
		std::sort(clips.begin(), clips.end());
		for (const std::string &c : clips)
			lib.addReaction(control::loadReactionClip(c));
	}
	if (!quiet && lib.reactions.empty())
		std::fprintf(stderr, "doppel-host: no reaction clips in %s/reactions: every impact stays type (a)\n",
			     dir.c_str());
}

} // namespace

int main(int argc, char **argv)
{
	if (argc >= 2 && std::string(argv[1]) == "build-db")
		return buildDb(argc, argv);
	cli::Args args(argc, argv,
		       {"--markerset", "--input", "--hits", "--seed", "--log-json", "--seconds", "--noise-mm",
			"--calib-seconds", "--height", "--rate", "--motions", "--reactions"},
		       {"--headless", "--no-opponent", "--no-player-recovery", "--no-walk", "--quiet"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	const double seed = args.num("--seed", 1.0, 0.0, 9.007199254740992e15);
	const double seconds = args.num("--seconds", 10.0, 0.1, 3600.0);
	const double noiseMm = args.num("--noise-mm", 1.0, 0.0, 50.0);
	const double calibSeconds = args.num("--calib-seconds", 2.0, 0.1, 600.0);
	const double height = args.num("--height", 1.70, 1.0, 2.3);
	const double rate = args.num("--rate", 100.0, 100.0, 1000.0);
	if (args.error().empty() && seed != std::floor(seed))
		std::fprintf(stderr, "doppel-host: --seed: '%s' is not a whole number\n", args.str("--seed", "").c_str());
	if (!args.error().empty() || seed != std::floor(seed)) {
		if (!args.error().empty())
			std::fprintf(stderr, "doppel-host: %s\n", args.error().c_str());
		return 2;
	}
	if (!args.has("--headless")) {
		std::fprintf(stderr, "doppel-host: this build has no renderer yet; run with --headless\n");
		return 2;
	}
	for (const char *need : {"--input", "--log-json"})
		if (!args.has(need)) {
			std::fprintf(stderr, "doppel-host: %s is required (see --help)\n", need);
			return 2;
		}
	const bool quiet = args.has("--quiet");
	try {
		const solve::MarkerSet set =
			io::loadMarkerSet(args.str("--markerset", cli::dataPath("markersets/booth13.json")));
		std::vector<control::Impact> hits;
		if (args.has("--hits"))
			hits = control::loadHits(args.str("--hits", ""));
		solve::SequenceOptions so;
		so.calibrationSeconds = calibSeconds;
		so.calibration.prior.stature = height;
		const Solved in = solveInput(args.str("--input", ""), set, so, seconds, noiseMm,
					     static_cast<uint64_t>(seed));
		if (!quiet)
			std::fprintf(stderr, "doppel-host: %s\n", in.summary.c_str());
		control::MotionLibrary lib;
		std::unique_ptr<control::MotionClip> boxing;
		const std::string motions = args.str("--motions", cli::dataPath("motions"));
		loadLibrary(motions, args.str("--reactions", ""), lib, boxing, !args.has("--no-opponent"), quiet);
		if (!args.has("--no-walk"))
			lib.walk = control::loadWalkMotion(motions + "/cmu", cli::dataPath("jointmaps/cmu.json"),
							   in.skeleton);

		control::ControllerOptions co;
		co.rate = rate;
		co.playerRecovery = !args.has("--no-player-recovery");
		control::AvatarController avatar(in.skeleton, lib, co);
		control::InputBuffer buffer;
		size_t next = 0;
		auto feed = [&](double until) {
			while (next < in.t.size() && in.t[next] <= until + 1e-9) {
				buffer.push(in.t[next], in.postures[next]);
				++next;
			}
		};
		const double t0 = in.t.front(), t1 = in.t.back();
		feed(t0);
		avatar.reset(t0, buffer.sample(t0));
		std::unique_ptr<control::Opponent> opponent;
		std::unique_ptr<walk::WalkMotion> opponentWalk;
		if (boxing) {
			if (!args.has("--no-walk"))
				opponentWalk = control::loadWalkMotion(motions + "/cmu", cli::dataPath("jointmaps/cmu.json"),
								       boxing->skeleton);
			control::OpponentOptions oo;
			oo.seed = static_cast<uint64_t>(seed);
			oo.start = model::Vec3(0.0, 0.0, in.postures.front().rootPosition.z + 2.5);
			try {
				opponent = std::make_unique<control::Opponent>(*boxing, boxing->skeleton, oo,
									       opponentWalk.get());
			} catch (const std::invalid_argument &e) {
				throw io::InputError(boxing->name + ": " + e.what());
			}
		}
		// The render hook: fed every step's avatar (and opponent) state.
		std::function<void(const control::AvatarStatus &, const control::Opponent *)> render;

		AtomicOut log(args.str("--log-json", ""));
		size_t nextHit = 0;
		int applied = 0;
		std::optional<control::Impact> opponentHit;
		const long steps = std::lround(std::floor((t1 - t0) / avatar.dt() + 1e-9));
		for (long i = 0; i < steps; ++i) {
			const double t = avatar.nextTime();
			while (nextHit < hits.size() && hits[nextHit].t <= t + 1e-9) {
				avatar.impact(hits[nextHit++]);
				++applied;
			}
			if (opponentHit) {
				avatar.impact(*opponentHit);
				++applied;
				opponentHit.reset();
			}
			feed(t);
			const control::AvatarStatus &s =
				avatar.step(buffer.sample(t), next > 0 ? &in.confidence[next - 1] : nullptr);
			if (opponent)
				opponentHit = opponent->step(t, avatar.dt(), avatar.skeleton(), s.pose);
			if (render)
				render(s, opponent.get());
			log.write(logLine(s, lib, opponent.get(), applied));
		}
		log.commit();
		if (!quiet)
			std::fprintf(stderr, "doppel-host: %ld steps at %.0f Hz, %d impacts, %zu reaction clips -> %s\n",
				     steps, rate, applied, lib.reactions.size(), args.str("--log-json", "").c_str());
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-host: %s\n", e.what());
		return 1;
	} catch (const std::invalid_argument &e) {
		std::fprintf(stderr, "doppel-host: %s\n", e.what());
		return 1;
	}
	return 0;
}
