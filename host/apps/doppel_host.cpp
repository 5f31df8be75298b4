// doppel-host: the avatar host. Marker frames come from the box (UDP), a
// marker JSONL file, a BVH clip or a scripted performer (both through marker
// synthesis); the performer is calibrated, every frame solved, and the
// avatar controller and the opponent run at a fixed step
// (host/src/app/session.hpp). The booth view is drawn in a window, or
// headless through EGL into screenshots, a video or a frame strip; headless
// runs without any picture write the evaluation log only
// (host/src/control/README.md) and need no GL. `doppel-host build-db`
// computes the reaction database's keys and keytimes.
//
// Threads (live and window runs): reception on its own thread, solve and
// control on a fixed-step thread, rendering on the main thread (it owns the
// GL context). Marker frames and render frames pass through bounded queues
// that drop their oldest item when full and count it, so a slow renderer
// never stalls reception. Headless runs of files and fake performers run
// the same session in lockstep instead, so their logs and pictures are
// reproducible.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <GLFW/glfw3.h>

#include "app/box_monitor.hpp"
#include "app/fixed_step.hpp"
#include "app/handoff.hpp"
#include "app/keys.hpp"
#include "app/session.hpp"
#include "cli.hpp"
#include "control/library_files.hpp"
#include "fake/marker_synth.hpp"
#include "fake/scripted_performer.hpp"
#include "fake/takes.hpp"
#include "io/bvh.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "io/output_file.hpp"
#include "io/receiver.hpp"
#include "render/context.hpp"
#include "render/follow_camera.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"
#include "render/video_writer.hpp"

using namespace doppel;
namespace fs = std::filesystem;

namespace {

const char *kUsage =
	"usage: doppel-host --input SRC [options]                   (a window)\n"
	"       doppel-host --headless --input SRC --log-json OUT.jsonl [options]\n"
	"       doppel-host --headless --input SRC --frames N --screenshot OUT.png [options]\n"
	"       doppel-host build-db CLIP.bvh... [--out INDEX.json]\n"
	"Drive the avatar from the player's markers: performer calibration, the pose\n"
	"solver, tracking control, the opponent, reactions to impacts and walking in\n"
	"place (M. Oshita, ACE 2006), drawn in the booth's third-person view.\n"
	"\n"
	"Input:\n"
	"  --input SRC          udp://A.B.C.D:PORT: live MARKER_FRAME datagrams from\n"
	"                       doppel-capd (or doppel-fake --udp), bound to that address;\n"
	"                       FILE.jsonl: marker JSONL; FILE.bvh: a BVH clip through\n"
	"                       marker synthesis (--jointmap, --noise-mm, --seed);\n"
	"                       fake:SCENARIO: a scripted performer (idle, sway, punches,\n"
	"                       walk, turn, squat, step, arms) or a seeded take (walk-1hz,\n"
	"                       walk-1.5hz, walk-2hz, walk-3hz, walk-turn, walk-hesitant,\n"
	"                       walk-backward, walk-dropout, mixed: host/src/fake/takes.hpp;\n"
	"                       its own length, noise and dropouts) through marker synthesis\n"
	"  --allow LIST         udp: comma-separated sources to accept (A.B.C.D or\n"
	"                       A.B.C.D:PORT; default 127.0.0.1)\n"
	"  --idle-ms N          udp, headless: end of stream after N ms without datagrams\n"
	"                       (default 2000; before the first one it waits 10 times as long)\n"
	"  --markerset FILE     marker set (default data/markersets/booth13.json)\n"
	"  --jointmap FILE      joint map of a BVH input (default data/jointmaps/cmu.json)\n"
	"  --seconds S          fake scripted performers: length (default 10)\n"
	"  --noise-mm S         fake performers and BVH input: marker noise sigma (default 1)\n"
	"  --calib-seconds S    performer calibration window (default 2: the quick start,\n"
	"                       'stand still, arms relaxed', prompted on the HUD)\n"
	"  --height M           prior stature (default 1.70)\n"
	"Control:\n"
	"  --hits FILE          scripted hits, JSONL {\"t\",\"segment\",\"direction\",\"impulse\"}\n"
	"                       (t: seconds on the input file's clock; for udp:// input,\n"
	"                       seconds from the first frame received)\n"
	"  --seed N             opponent's random choices and fake marker noise (default 1)\n"
	"  --rate HZ            controller rate, 100 .. 1000 (default 100)\n"
	"  --motions DIR        motion library folder (default data/motions): cmu/13_18.bvh\n"
	"                       (opponent), cmu/140_03.bvh (stand-up), reactions/\n"
	"  --reactions FILE     reaction index from build-db (default DIR/reactions/index.json\n"
	"                       if present, else every reactions/*.bvh with its sidecar)\n"
	"  --no-opponent        no opponent\n"
	"  --opponent-distance M  the opponent starts M in front of the avatar (default 2.5)\n"
	"  --opponent-side M    ... and M to its right (default 0.5: the camera behind the\n"
	"                       avatar sees it past the shoulder; 0: straight ahead, as before)\n"
	"  --no-walk            no walking in place (the walking motion is built from\n"
	"                       DIR/cmu/16_47, 08_04, 132_17, 16_27, 16_20, 09_01, 16_36)\n"
	"  --no-player-recovery the player's step never turns a fall into a recovery\n"
	"Output:\n"
	"  --headless           no window; with none of --screenshot, --video, --strip no\n"
	"                       GL either (the evaluation log alone)\n"
	"  --log-json FILE      evaluation log, one line per controller step (atomic)\n"
	"  --record-bvh FILE    the avatar's motion as BVH (opens in Blender; atomic)\n"
	"  --frames N           headless: stop after N rendered frames (default: the input's end)\n"
	"  --fps X              headless: rendered frames per second of input time (default 30)\n"
	"  --screenshot FILE    headless: PNG of the last rendered frame\n"
	"  --screenshot-every K headless: also FILE-NNNNNN.png every K rendered frames\n"
	"  --video FILE         headless: every rendered frame, H.264 (.mp4/.mkv/.mov, ffmpeg)\n"
	"  --strip FILE         headless: contact sheet of the frames every K (default 30),\n"
	"                       the last 16\n"
	"  --size WxH           picture size (default 1280x720; window: its first size)\n"
	"  --view third|first   camera (default third)\n"
	"  --overlays LIST      comma list of markers,balance,contacts,weights\n"
	"  --no-hud             no HUD\n"
	"  --msaa N             window: multisample anti-aliasing samples (default 0)\n"
	"  --quiet              no calibration, event or run summary on stderr\n"
	"build-db:\n"
	"  CLIP.bvh...          reaction clips (io::writeBvh format) with NAME.json sidecars\n"
	"  --out FILE           index to write (default: index.json beside the first clip)\n"
	"\n"
	"Window keys:\n";

// SIGINT / SIGTERM: end the run as if the input had ended (outputs are
// still written).
std::atomic<bool> gInterrupted{false};
extern "C" void onSignal(int) { gInterrupted = true; }

std::string helpText()
{
	return std::string(kUsage) + app::keyHelpText() +
	       "Exit status: 0 ok, 1 bad input, a failed output or rendering failure, 2 bad options.\n";
}

int buildDb(int argc, char **argv)
{
	std::vector<std::string> clips;
	std::string out;
	for (int i = 2; i < argc; ++i) {
		std::string a = argv[i];
		if (a == "-h" || a == "--help") {
			std::fputs(helpText().c_str(), stdout);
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


struct Options {
	std::string input;
	int width = 1280, height = 720;
	bool headless = false;
	bool quiet = false;
	double fps = 30.0;
	long frames = 0; // 0 = until the input ends
	std::string screenshot, video, strip, logJson, recordBvh;
	int every = 0; // --screenshot-every
	int msaa = 0;
	double idleMs = 2000.0;
	render::ViewOptions view;
	render::CameraMode mode = render::CameraMode::ThirdPerson;
	bool pictures() const { return !screenshot.empty() || !video.empty() || !strip.empty(); }
};

// Marker frames of a file or a fake performer, all at once (offline input).
std::vector<solve::MarkerFrame> offlineFrames(const std::string &input, const solve::MarkerSet &set,
					      const cli::Args &args, double seconds, double noiseMm, uint64_t seed)
{
	std::vector<solve::MarkerFrame> frames;
	fake::SynthOptions syn;
	syn.noiseMm = noiseMm;
	syn.seed = seed;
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
		if (take) { // a take brings its body, noise, length and dropouts
			syn.noiseMm = take->style().noiseMm;
			syn.blackouts = take->blackouts();
			seconds = take->duration();
		}
		// The markers at their nominal places on this body (the cap on the
		// top of its head).
		fake::MarkerSynth synth(solve::placedOnBody(set, take ? take->skeleton() : perf.skeleton()), syn);
		const double fps = 100.0;
		const int n = std::max(1, static_cast<int>(seconds * fps));
		for (int i = 0; i < n; ++i) {
			const double t = i / fps;
			const model::Pose pose = take ? model::forwardKinematics(take->skeleton(), take->posture(t))
						      : model::forwardKinematics(perf.skeleton(), perf.posture(t));
			frames.push_back(synth.frame(pose, i, t));
		}
		return frames;
	}
	std::string ext = fs::path(input).extension().string();
	std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
	if (ext == ".bvh") {
		io::JointMap map = io::loadJointMap(args.str("--jointmap", cli::dataPath("jointmaps/cmu.json")));
		io::MappedClip clip(io::loadBvh(input), map, input);
		fake::MarkerSynth synth(solve::placedOnBody(set, clip.skeleton()), syn);
		for (int i = 0; i < clip.frameCount(); ++i)
			frames.push_back(synth.frame(clip.pose(i), i, i * clip.frameTime()));
		if (frames.empty())
			throw io::InputError(input + ": no frames");
		return frames;
	}
	std::ifstream in = io::openInputFile(input);
	frames = io::readMarkerJsonl(in, set, input);
	if (frames.empty())
		throw io::InputError(input + ": no marker frames");
	for (size_t i = 1; i < frames.size(); ++i)
		if (!(frames[i].t >= frames[i - 1].t))
			throw io::InputError(input + ": frame " + std::to_string(frames[i].frame) + ": t goes backwards");
	return frames;
}

io::ReceiverOptions receiverOptions(const std::string &allow, const solve::MarkerSet &set)
{
	io::ReceiverOptions ro;
	ro.knownLabels = io::wireLabels(set);
	size_t start = 0;
	while (start <= allow.size()) {
		size_t comma = allow.find(',', start);
		std::string item = allow.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
		auto a = io::parseEndpoint(item);
		if (!a)
			throw io::InputError("--allow: '" + item + "': expected A.B.C.D or A.B.C.D:PORT");
		ro.allowed.push_back(*a);
		if (comma == std::string::npos)
			break;
		start = comma + 1;
	}
	return ro;
}

// A marker frame handed from the input thread to the step thread.
struct InFrame {
	solve::MarkerFrame frame;
	int64_t arrivalNs = 0;
	app::CameraReport cams;
	bool live = false; // from the receiver (counts for the box panel)
};

// A picture's content handed from the step thread to the renderer.
struct OutFrame {
	render::Frame frame;
	double t = 0.0; // controller time
};

// The statistics the receiver thread publishes.
struct SharedStats {
	std::mutex m;
	io::ReceiverStats rx;
	bool haveRx = false;
};

// Everything written per controller step: the log and the BVH motion.
class StepOutputs {
public:
	explicit StepOutputs(const Options &o)
	{
		if (!o.logJson.empty())
			log_ = std::make_unique<io::OutputFile>(o.logJson);
		if (!o.recordBvh.empty())
			bvh_ = std::make_unique<io::OutputFile>(o.recordBvh);
	}
	void step(const app::HostSession &s)
	{
		++steps_;
		if (log_)
			log_->stream() << s.logLine();
		if (bvh_)
			motion_.push_back(s.status().state.posture);
	}
	void commit(const app::HostSession &s)
	{
		if (log_)
			log_->commit();
		if (bvh_) {
			if (motion_.empty())
				throw io::InputError(bvh_->path() + ": no controller step to record");
			io::writeBvh(bvh_->stream(), s.avatarSkeleton(), motion_, s.dt());
			bvh_->commit();
		}
	}
	long steps() const { return steps_; }

private:
	std::unique_ptr<io::OutputFile> log_, bvh_;
	std::vector<model::Posture> motion_;
	long steps_ = 0;
};

// The headless pictures: screenshots, a video, a strip, from rendered frames.
class PictureOutputs {
public:
	PictureOutputs(const Options &o, render::HeadlessRenderer &r) : o_(o), r_(r)
	{
		if (!o.video.empty())
			video_ = std::make_unique<render::VideoWriter>(o.video, o.width, o.height, o.fps);
		if (!o.strip.empty() && o_.every == 0)
			stripEvery_ = 30;
		else
			stripEvery_ = o_.every;
	}
	// Render one frame of input time t. Returns false once --frames frames
	// are done. The video keeps the input's timeline: a picture dropped
	// before the renderer is filled in by repeating the next one.
	bool add(const render::Frame &f, double t)
	{
		const auto c0 = std::chrono::steady_clock::now();
		r_.render(f, img_);
		renderSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
		++count_;
		if (count_ == 1)
			t0_ = t;
		if (video_) {
			const long due = std::lround((t - t0_) * o_.fps) + 1;
			for (long n = std::max(1L, due - video_->frames()); n > 0; --n)
				video_->write(img_);
		}
		if (o_.every > 0 && count_ % o_.every == 0 && !o_.screenshot.empty())
			writeShot(numbered(count_));
		if (!o_.strip.empty() && (count_ - 1) % stripEvery_ == 0) {
			strip_.push_back(img_);
			if (strip_.size() > 16)
				strip_.erase(strip_.begin());
		}
		return o_.frames == 0 || count_ < o_.frames;
	}
	void finish()
	{
		if (count_ == 0)
			throw io::InputError("nothing was rendered (the input ended before the controller started)");
		if (!o_.screenshot.empty())
			writeShot(o_.screenshot);
		if (!o_.strip.empty())
			render::writePng(render::contactSheet(strip_, 4, std::max(64, std::min(480, o_.width / 2))),
					 o_.strip);
		if (video_)
			video_->finish();
	}
	long count() const { return count_; }
	int videoFrames() const { return video_ ? video_->frames() : 0; }
	double renderSeconds() const { return renderSeconds_; }
	const std::vector<std::string> &written() const { return written_; }

private:
	std::string numbered(long n) const
	{
		fs::path p(o_.screenshot);
		char num[32];
		std::snprintf(num, sizeof num, "-%06ld", n);
		return (p.parent_path() / (p.stem().string() + num + p.extension().string())).string();
	}
	void writeShot(const std::string &path)
	{
		render::writePng(img_, path);
		written_.push_back(path);
	}
	const Options &o_;
	render::HeadlessRenderer &r_;
	std::unique_ptr<render::VideoWriter> video_;
	render::Image img_;
	std::vector<render::Image> strip_;
	std::vector<std::string> written_;
	int stripEvery_ = 30;
	long count_ = 0;
	double t0_ = 0.0;
	double renderSeconds_ = 0.0;
};

// The camera for a stream of frames: the follow camera advanced by the
// frames' time steps, the view toggles applied.
render::Frame viewed(const OutFrame &f, render::FollowCamera &cam, const render::ViewOptions &view, double dt)
{
	render::Frame fr = f.frame;
	fr.view = view;
	fr.camera = cam.update(render::subjectOf(fr.avatar, fr.opponent ? &*fr.opponent : nullptr), std::max(0.0, dt));
	return fr;
}

void printEvents(const app::HostSession &s)
{
	for (const app::SessionEvent &e : s.events()) {
		if (e.kind == "calibrated")
			continue; // printed as the calibration line
		std::fprintf(stderr, "doppel-host: event %.2f s: %s%s%s\n", e.t - s.firstInputTime(), e.kind.c_str(),
			     e.detail.empty() ? "" : ": ", e.detail.c_str());
	}
}

// The threads' shared state.
struct Pipeline {
	app::BoundedQueue<InFrame> in{1024};
	app::BoundedQueue<OutFrame> out;
	app::BoundedQueue<app::Action> actions{64};
	SharedStats stats;
	std::atomic<bool> stop{false};
	std::mutex errorMutex;
	std::string error;
	uint64_t skippedTicks = 0;
	explicit Pipeline(size_t outCapacity) : out(outCapacity) {}
	void fail(const std::string &e)
	{
		{
			std::lock_guard<std::mutex> l(errorMutex);
			if (error.empty())
				error = e;
		}
		stop = true;
		in.close();
		out.close();
	}
};

// Reception: datagrams -> ReceiverCore -> marker frames, until stopped or
// (endOnIdle) the stream goes quiet.
void receiveLoop(Pipeline &p, io::UdpReceiver &rx, const solve::MarkerSet &set, double idleMs, bool endOnIdle)
{
	try {
		bool any = false;
		int64_t last = io::monotonicNs();
		auto push = [&](io::ReceivedFrame &f) {
			p.in.push(InFrame{io::toMarkerFrame(*f.frame, set), f.arrivalNs, app::cameraReport(*f.frame), true});
		};
		while (!p.stop && !gInterrupted) {
			const int n = rx.poll(20);
			const int64_t now = io::monotonicNs();
			if (n > 0) {
				last = now;
				any = true;
			}
			while (auto f = rx.core().pop())
				push(*f);
			{
				std::lock_guard<std::mutex> l(p.stats.m);
				p.stats.rx = rx.core().stats();
				p.stats.haveRx = true;
			}
			if (endOnIdle && static_cast<double>(now - last) * 1e-6 > (any ? idleMs : 10.0 * idleMs))
				break;
		}
		while (auto f = rx.core().flush())
			push(*f);
		std::lock_guard<std::mutex> l(p.stats.m);
		p.stats.rx = rx.core().stats();
	} catch (const std::exception &e) {
		p.fail(std::string("receiver: ") + e.what());
	}
	p.in.close();
}

// A recorded or fake input played at its own pace (window runs).
void replayLoop(Pipeline &p, const std::vector<solve::MarkerFrame> &frames)
{
	const int64_t start = io::monotonicNs();
	const double t0 = frames.front().t;
	for (const solve::MarkerFrame &f : frames) {
		const int64_t due = start + static_cast<int64_t>((f.t - t0) * 1e9);
		for (int64_t now = io::monotonicNs(); now < due && !p.stop; now = io::monotonicNs())
			std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(due - now, 50000000)));
		if (p.stop || gInterrupted)
			break;
		p.in.push(InFrame{f, io::monotonicNs(), {}, false});
	}
	p.in.close();
}

struct StepLoopOptions {
	bool endWithInput = true; // headless: done when the input ends; window: go on holding the input
	bool live = false;        // udp input: fill the box panel
	double picturePeriod = 0; // headless: stream seconds between pictures; 0: one per tick (window)
	double margin = 0.02;     // s the controller stays behind the newest frame (jitter)
	double maxHold = 0.0;     // s it may run past the newest frame; 0 = no limit
};

// Solve and control at the fixed step: take the frames that came, step the
// controller up to the newest frame's time (carried on by the wall clock
// since it arrived, less a margin), write the step outputs, publish pictures.
void stepLoop(Pipeline &p, app::HostSession &s, StepOutputs &outs, app::BoxMonitor &mon, const StepLoopOptions &o,
	      const std::string &input)
{
	try {
		app::FixedStepClock clock(static_cast<int64_t>(1e9 / 100.0), io::monotonicNs());
		double lastT = 0.0;
		int64_t lastArrival = 0;
		bool haveFrame = false, inputDone = false;
		double nextPicture = -1e300;
		auto publish = [&](double t) {
			if (o.live) {
				io::ReceiverStats rx;
				{
					std::lock_guard<std::mutex> l(p.stats.m);
					rx = p.stats.rx;
				}
				s.setBoxStatus(mon.status(io::monotonicNs(), rx, p.in.dropped()));
			}
			p.out.push(OutFrame{s.frame(), t});
		};
		while (!p.stop) {
			std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(clock.nextNs())));
			clock.due(io::monotonicNs());
			for (app::Action a : p.actions.drain())
				s.apply(a);
			const bool closed = p.in.closed();
			for (InFrame &f : p.in.drain()) {
				s.pushFrame(f.frame);
				if (f.live)
					mon.frame(f.arrivalNs, f.cams);
				lastT = f.frame.t;
				lastArrival = f.arrivalNs;
				haveFrame = true;
			}
			if (closed && !inputDone) {
				inputDone = true;
				s.finishInput();
				if (!s.started())
					throw io::InputError(input + (haveFrame ? ": no frame shows the pelvis" : ": no marker frames received"));
			}
			if (!haveFrame) {
				if (o.picturePeriod <= 0.0) // the window: "waiting for marker frames"
					publish(0.0);
				continue;
			}
			const int64_t now = io::monotonicNs();
			// Past the newest frame the input is held; headless runs hold it
			// at most maxHold (a stream that ended is not stepped on).
			double horizon = lastT + static_cast<double>(now - lastArrival) * 1e-9 - o.margin;
			if (o.maxHold > 0.0)
				horizon = std::min(horizon, lastT + o.maxHold);
			if (inputDone && o.endWithInput)
				horizon = s.lastSolvedTime();
			s.advance(horizon, [&] {
				outs.step(s);
				if (o.picturePeriod > 0.0 && s.time() >= nextPicture - 1e-9) {
					publish(s.time());
					nextPicture = s.time() + o.picturePeriod;
				}
			});
			if (o.picturePeriod <= 0.0 || (!s.started() && lastT >= nextPicture)) {
				publish(s.started() ? s.time() : lastT);
				if (!s.started())
					nextPicture = lastT + o.picturePeriod;
			}
			if (inputDone && o.endWithInput)
				break;
		}
		p.skippedTicks = clock.skipped();
	} catch (const io::InputError &e) {
		p.fail(e.what());
	} catch (const std::exception &e) {
		p.fail(input + ": " + e.what());
	}
	p.out.close();
}

int runWindow(Pipeline &p, const Options &o)
{
	auto win = render::Window::create(o.width, o.height, "doppel-host", true, o.msaa);
	render::Renderer renderer;
	render::FollowCamera cam;
	cam.setMode(o.mode);
	render::ViewOptions view = o.view;
	std::optional<OutFrame> latest;
	auto last = std::chrono::steady_clock::now();
	while (!win->shouldClose() && !p.stop) {
		win->pollEvents();
		if (gInterrupted)
			win->requestClose();
		for (const render::KeyPress &k : win->takeKeys()) {
			const app::Action a = app::actionForKey(k.key, k.mods);
			if (a == app::Action::kQuit)
				win->requestClose();
			else if (a == app::Action::kReset)
				cam.reset(), p.actions.push(a);
			else if (!app::applyViewAction(a, view, cam) && a != app::Action::kNone)
				p.actions.push(a);
		}
		while (auto f = p.out.tryPop())
			latest = std::move(f);
		int w = 0, h = 0;
		win->framebufferSize(&w, &h);
		if (!latest || w < 1 || h < 1) {
			std::this_thread::sleep_for(std::chrono::milliseconds(10));
			continue;
		}
		const auto now = std::chrono::steady_clock::now();
		const double dt = std::chrono::duration<double>(now - last).count();
		last = now;
		cam.setAspect(double(w) / double(h));
		renderer.draw(viewed(*latest, cam, view, dt), render::RenderTarget{0, w, h});
		win->swapBuffers();
	}
	p.stop = true;
	return 0;
}

// Headless pictures from the step thread's frames, until it closes the queue.
void renderFrames(Pipeline &p, PictureOutputs &pics, const Options &o)
{
	render::FollowCamera cam;
	cam.setMode(o.mode);
	cam.setAspect(double(o.width) / double(o.height));
	double prev = 0.0;
	bool first = true;
	for (;;) {
		std::optional<OutFrame> f = p.out.popFor(std::chrono::milliseconds(100));
		if (!f) {
			if (p.out.closed() && p.out.size() == 0)
				break;
			continue;
		}
		const double dt = first ? 0.0 : f->t - prev;
		first = false;
		prev = f->t;
		if (!pics.add(viewed(*f, cam, o.view, dt), f->t)) {
			p.stop = true;
			break;
		}
	}
}

// The same session in lockstep (headless file and fake runs): every frame
// in, then the controller steps over the input's span, a picture every
// 1 / fps seconds.
void runLockstep(app::HostSession &s, const std::vector<solve::MarkerFrame> &frames, const std::string &input,
		 StepOutputs &outs, PictureOutputs *pics, const Options &o)
{
	try {
		for (const solve::MarkerFrame &f : frames)
			s.pushFrame(f);
		s.finishInput();
	} catch (const std::invalid_argument &e) {
		throw io::InputError(input + ": " + e.what());
	}
	if (!s.started())
		throw io::InputError(input + ": no frame shows the pelvis");
	const double t0 = s.time(), t1 = s.lastSolvedTime();
	const long steps = std::lround(std::floor((t1 - t0) / s.dt() + 1e-9));
	render::FollowCamera cam;
	cam.setMode(o.mode);
	cam.setAspect(double(o.width) / double(o.height));
	double nextPicture = t0, prev = t0;
	for (long i = 0; i < steps && !gInterrupted; ++i) {
		s.step();
		outs.step(s);
		if (pics && s.time() >= nextPicture - 1e-9) {
			const bool more = pics->add(viewed(OutFrame{s.frame(), s.time()}, cam, o.view, s.time() - prev), s.time());
			prev = s.time();
			nextPicture += 1.0 / o.fps;
			if (!more)
				break;
		}
	}
}

} // namespace

int main(int argc, char **argv)
{
	if (argc >= 2 && std::string(argv[1]) == "build-db")
		return buildDb(argc, argv);
	cli::Args args(argc, argv,
		       {"--markerset", "--input", "--hits", "--seed", "--log-json", "--seconds", "--noise-mm",
			"--calib-seconds", "--height", "--rate", "--motions", "--reactions", "--allow", "--idle-ms",
			"--jointmap", "--opponent-side", "--opponent-distance", "--frames", "--fps", "--screenshot", "--screenshot-every", "--video", "--strip",
			"--record-bvh", "--size", "--view", "--overlays", "--msaa"},
		       {"--headless", "--no-opponent", "--no-player-recovery", "--no-walk", "--quiet", "--no-hud"});
	if (args.help()) {
		std::fputs(helpText().c_str(), stdout);
		return 0;
	}
	const double seed = args.num("--seed", 1.0, 0.0, 9.007199254740992e15);
	const double seconds = args.num("--seconds", 10.0, 0.1, 3600.0);
	const double noiseMm = args.num("--noise-mm", 1.0, 0.0, 50.0);
	const double calibSeconds = args.num("--calib-seconds", 2.0, 0.1, 600.0);
	const double height = args.num("--height", 1.70, 1.0, 2.3);
	const double rate = args.num("--rate", 100.0, 100.0, 1000.0);
	const double side = args.num("--opponent-side", 0.5, -3.0, 3.0);
	const double distance = args.num("--opponent-distance", 2.5, 0.5, 20.0);
	Options o;
	o.fps = args.num("--fps", 30.0, 1.0, 240.0);
	o.frames = std::lround(args.num("--frames", 0.0, 1.0, 1e7));
	o.every = int(args.num("--screenshot-every", 0.0, 1.0, 1e6));
	o.msaa = int(args.num("--msaa", 0.0, 0.0, 16.0));
	o.idleMs = args.num("--idle-ms", 2000.0, 10.0, 3.6e6);
	std::string err = args.error();
	if (err.empty() && seed != std::floor(seed))
		err = "--seed: '" + args.str("--seed", "") + "' is not a whole number";
	o.headless = args.has("--headless");
	o.quiet = args.has("--quiet");
	o.input = args.str("--input", "");
	o.screenshot = args.str("--screenshot", "");
	o.video = args.str("--video", "");
	o.strip = args.str("--strip", "");
	o.logJson = args.str("--log-json", "");
	o.recordBvh = args.str("--record-bvh", "");
	const std::string size = args.str("--size", "1280x720");
	if (err.empty()) {
		int w = 0, h = 0;
		char tail = 0;
		if (std::sscanf(size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192)
			err = "--size: '" + size + "' is not WxH with both from 16 to 8192";
		o.width = w;
		o.height = h;
	}
	const std::string view = args.str("--view", "third");
	if (view == "first")
		o.mode = render::CameraMode::FirstPerson;
	else if (view != "third" && err.empty())
		err = "--view: '" + view + "' is not third or first";
	const std::string overlays = args.str("--overlays", "");
	for (size_t pos = 0; pos < overlays.size() && err.empty();) {
		size_t comma = overlays.find(',', pos);
		std::string name = overlays.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
		pos = comma == std::string::npos ? overlays.size() : comma + 1;
		if (name == "markers")
			o.view.markers = true;
		else if (name == "balance")
			o.view.balance = true;
		else if (name == "contacts")
			o.view.contacts = true;
		else if (name == "weights")
			o.view.weights = true;
		else
			err = "--overlays: '" + name + "' is not markers, balance, contacts or weights";
	}
	o.view.hud = !args.has("--no-hud");
	const bool udp = o.input.rfind("udp://", 0) == 0;
	if (err.empty() && o.input.empty())
		err = "--input is required (see --help)";
	if (err.empty() && !o.headless) {
		const char *d = std::getenv("DISPLAY"), *wl = std::getenv("WAYLAND_DISPLAY");
		if ((!d || !*d) && (!wl || !*wl))
			err = "no display (DISPLAY and WAYLAND_DISPLAY are unset): run with --headless";
		else if (o.pictures() || args.has("--frames"))
			err = "--screenshot, --video, --strip and --frames are for --headless runs";
	}
	if (err.empty() && o.headless && !o.pictures() && o.logJson.empty() && o.recordBvh.empty())
		err = "nothing to write: --log-json is required without --screenshot, --video, --strip or --record-bvh";
	if (err.empty() && o.every > 0 && o.screenshot.empty() && o.strip.empty())
		err = "--screenshot-every needs --screenshot (the numbered files are named after it) or --strip";
	if (err.empty() && !o.video.empty() && (o.width % 2 || o.height % 2))
		err = "--size must be even in both for --video";
	{
		std::vector<std::string> outs;
		for (const std::string *f : {&o.logJson, &o.recordBvh, &o.screenshot, &o.video, &o.strip})
			if (!f->empty()) {
				if (err.empty() && std::find(outs.begin(), outs.end(), *f) != outs.end())
					err = *f + ": named by two outputs";
				if (err.empty() && !udp && io::sameFile(*f, o.input))
					err = *f + ": the output would overwrite the input " + o.input;
				outs.push_back(*f);
			}
	}
	if (!err.empty()) {
		std::fprintf(stderr, "doppel-host: %s\n", err.c_str());
		return 2;
	}
	const bool quiet = o.quiet;
	std::signal(SIGINT, onSignal);
	std::signal(SIGTERM, onSignal);
	try {
		const solve::MarkerSet set =
			io::loadMarkerSet(args.str("--markerset", cli::dataPath("markersets/booth13.json")));
		std::vector<control::Impact> hits;
		if (args.has("--hits"))
			hits = control::loadHits(args.str("--hits", ""));
		// Pictures are written at the end: a missing folder fails now, not
		// after the run.
		for (const std::string *f : {&o.screenshot, &o.strip})
			if (!f->empty()) {
				const fs::path dir = fs::path(*f).parent_path();
				std::error_code ec;
				if (!fs::is_directory(dir.empty() ? fs::path(".") : dir, ec))
					throw io::InputError(*f + ": cannot create file: no folder " + dir.string());
			}
		app::SessionConfig cfg;
		cfg.sequence.calibrationSeconds = calibSeconds;
		cfg.sequence.calibration.prior.stature = height;
		cfg.controller.rate = rate;
		cfg.controller.playerRecovery = !args.has("--no-player-recovery");
		cfg.opponent.seed = static_cast<uint64_t>(seed);
		cfg.hitsFromFirstFrame = udp;
		cfg.opponentSide = side;
		cfg.opponentDistance = distance;

		// The live socket first: a bad address fails before the library loads.
		std::unique_ptr<io::UdpReceiver> rx;
		std::vector<solve::MarkerFrame> frames;
		if (udp) {
			const std::string addr = o.input.substr(6);
			auto ep = io::parseEndpoint(addr);
			if (!ep || ep->port == 0)
				throw io::InputError("--input: '" + o.input + "': expected udp://A.B.C.D:PORT");
			rx = std::make_unique<io::UdpReceiver>(addr.substr(0, addr.find(':')), ep->port,
							       receiverOptions(args.str("--allow", "127.0.0.1"), set));
		} else {
			frames = offlineFrames(o.input, set, args, seconds, noiseMm, static_cast<uint64_t>(seed));
		}

		app::SessionLibrary lib;
		const std::string motions = args.str("--motions", cli::dataPath("motions"));
		loadLibrary(motions, args.str("--reactions", ""), lib.motions, lib.opponentClip, !args.has("--no-opponent"),
			    quiet);
		if (!args.has("--no-walk")) {
			const std::string cmu = motions + "/cmu", map = cli::dataPath("jointmaps/cmu.json");
			lib.walkFor = [cmu, map](const model::Skeleton &s) { return control::loadWalkMotion(cmu, map, s); };
			if (lib.opponentClip)
				lib.opponentWalk = control::loadWalkMotion(cmu, map, lib.opponentClip->skeleton);
		}
		if (lib.opponentClip) // fails here, not when the controller starts
			control::Opponent check(*lib.opponentClip, lib.opponentClip->skeleton, cfg.opponent);
		app::HostSession session(set, cfg, std::move(lib), std::move(hits));
		session.setNotes(app::keyHelpNotes());
		StepOutputs outs(o);

		std::unique_ptr<render::HeadlessRenderer> renderer;
		std::unique_ptr<PictureOutputs> pics;
		if (o.headless && o.pictures()) {
			renderer = std::make_unique<render::HeadlessRenderer>(o.width, o.height);
			pics = std::make_unique<PictureOutputs>(o, *renderer);
		}
		app::BoxMonitor monitor;
		const auto wall0 = std::chrono::steady_clock::now();
		uint64_t inDropped = 0, outDropped = 0, skipped = 0;
		if (o.headless && !udp) {
			runLockstep(session, frames, o.input, outs, pics.get(), o);
		} else {
			Pipeline p(o.headless ? 8 : 1);
			StepLoopOptions so;
			so.endWithInput = o.headless;
			so.live = udp;
			so.picturePeriod = o.headless ? 1.0 / o.fps : 0.0;
			so.maxHold = o.headless ? 0.25 : 0.0;
			std::thread input;
			if (udp)
				input = std::thread(receiveLoop, std::ref(p), std::ref(*rx), std::cref(set), o.idleMs, o.headless);
			else
				input = std::thread(replayLoop, std::ref(p), std::cref(frames));
			std::thread stepper(stepLoop, std::ref(p), std::ref(session), std::ref(outs), std::ref(monitor),
					    std::cref(so), std::cref(o.input));
			try {
				if (!o.headless)
					runWindow(p, o);
				else if (pics)
					renderFrames(p, *pics, o);
			} catch (...) {
				p.stop = true;
				p.in.close();
				input.join();
				stepper.join();
				throw;
			}
			stepper.join();
			p.stop = true;
			input.join();
			if (!p.error.empty())
				throw io::InputError(p.error);
			inDropped = p.in.dropped();
			outDropped = p.out.dropped();
			skipped = p.skippedTicks;
			if (rx && !quiet) {
				const io::ReceiverStats st = rx->core().stats();
				std::fprintf(stderr,
					     "doppel-host: received %llu frames, %llu lost, %llu late, %llu duplicates, %llu bad, "
					     "%llu rejected, %llu overflow; box-to-host latency p50 %.2f ms p99 %.2f ms\n",
					     (unsigned long long)st.frames, (unsigned long long)st.lost,
					     (unsigned long long)st.late, (unsigned long long)st.duplicates,
					     (unsigned long long)st.badPackets, (unsigned long long)st.rejectedSource,
					     (unsigned long long)st.overflow, st.latencyP50Ms, st.latencyP99Ms);
				if (!st.lastError.empty())
					std::fprintf(stderr, "doppel-host: last receive error: %s\n", st.lastError.c_str());
			}
		}
		const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
		if (pics)
			pics->finish();
		if (!session.started())
			throw io::InputError(o.input + ": the controller never started (no frame shows the pelvis)");
		outs.commit(session);
		if (!quiet) {
			if (session.calibrated())
				std::fprintf(stderr, "doppel-host: %s\n", session.calibrationReport().summary().c_str());
			printEvents(session);
			std::fprintf(stderr, "doppel-host: %ld steps at %.0f Hz, %d impacts, %zu reaction clips%s%s\n",
				     outs.steps(), rate, session.impactsApplied(), session.library().reactions.size(),
				     o.logJson.empty() ? "" : " -> ", o.logJson.c_str());
			if (!(o.headless && !udp))
				std::fprintf(stderr,
					     "doppel-host: hand-off: %llu marker frames dropped before the step thread, "
					     "%llu pictures dropped before the renderer, %llu step ticks skipped\n",
					     (unsigned long long)inDropped, (unsigned long long)outDropped,
					     (unsigned long long)skipped);
			if (pics)
				std::fprintf(stderr,
					     "doppel-host: rendered %ld frames at %dx%d: %.1f frames/s drawing and reading back "
					     "(%.1f s wall in all; %s)\n",
					     pics->count(), o.width, o.height,
					     pics->renderSeconds() > 0 ? double(pics->count()) / pics->renderSeconds() : 0.0,
					     wall, renderer->description().c_str());
			if (pics && !o.video.empty())
				std::fprintf(stderr, "doppel-host: wrote %s: %d frames at %.3g fps\n", o.video.c_str(),
					     pics->videoFrames(), o.fps);
			if (pics)
				for (const std::string &w : pics->written())
					std::fprintf(stderr, "doppel-host: wrote %s\n", w.c_str());
		}
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-host: %s\n", e.what());
		return 1;
	} catch (const render::RenderError &e) {
		std::fprintf(stderr, "doppel-host: %s\n", e.what());
		return 1;
	} catch (const std::invalid_argument &e) {
		std::fprintf(stderr, "doppel-host: %s\n", e.what());
		return 1;
	}
	return 0;
}
