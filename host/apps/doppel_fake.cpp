// doppel-fake: fake marker frames for host-only runs and tests. Drives a
// body from a BVH clip (through a joint map) and places the marker set on
// it, degrades the markers, and writes marker JSONL and/or the ground-truth
// posture.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include <algorithm>
#include <cassert>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <queue>
#include <random>
#include <thread>

#include "doppel/wire.hpp"
#include "fake/bodies.hpp"
#include "fake/marker_synth.hpp"
#include "fake/placement.hpp"
#include "fake/routine_take.hpp"
#include "fake/scripted_performer.hpp"
#include "fake/takes.hpp"
#include "io/output_file.hpp"
#include "io/receiver.hpp"
#include "io/udp_sender.hpp"
#include "io/bvh.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "io/posture_jsonl.hpp"

#include <nlohmann/json.hpp>

using namespace doppel;

namespace {

const char *kHelp =
	"usage: doppel-fake (--bvh FILE | --performer NAME | --take NAME | --replay FILE) [options]\n"
	"Fake marker frames from a BVH clip or a scripted performer, for host-only\n"
	"runs and tests, or replay recorded ones (marker JSONL) as the box sends them.\n"
	"\n"
	"source (default: --performer idle):\n"
	"  --bvh FILE          BVH clip to perform\n"
	"  --replay FILE       marker JSONL to send as recorded (e.g. doppel-recon's\n"
	"                      output; paced at its frames' times with --realtime);\n"
	"                      no degradation, no truth, no scripted-performer or BVH\n"
	"                      options; frame numbers up to 2^32-1, gaps up to 10 s\n"
	"  --performer NAME    idle, sway, punches, walk, turn, squat, step, arms\n"
	"                      (straight-arm circles) or routine: the booth's\n"
	"                      calibration routine (solve/calibration_routine.hpp),\n"
	"                      its speed, ranges and pauses drawn from --seed\n"
	"  --routine-variant V routine: full (default), quick (stand still only), or a\n"
	"                      comma-separated list of skip=STEP, partial=STEP,\n"
	"                      bent-arms, bent-knees (STEP: stand, head, trunk, arms,\n"
	"                      left-leg, right-leg, squat), or stranger: skips, partial\n"
	"                      steps and bent limbs drawn from --seed (--info says which)\n"
	"  --then CLIP.bvh     routine: then perform this clip, retargeted onto the body\n"
	"                      (its joint rotations, the body's bone lengths); the take\n"
	"                      runs at the clip's frame rate\n"
	"  --body SPEC         routine and --bvh: the body: synthetic:SEED (1.40-2.00 m,\n"
	"                      segments varied +-10 %), cmu:SUBJECT (data/skeletons/cmu),\n"
	"                      cmu-clip:CLIP (a data/motions/cmu clip's subject) or a\n"
	"                      .bvh file's skeleton (default for routine: the generic\n"
	"                      body of --height, the CMU mean shape; with --bvh the\n"
	"                      clip is retargeted onto the body)\n"
	"  --take NAME         a seeded take for the walking tests: walk-1hz, walk-1.5hz,\n"
	"                      walk-2hz, walk-3hz (cadence in steps/s), walk-turn,\n"
	"                      walk-hesitant, walk-backward, walk-dropout or mixed (no\n"
	"                      walking); --seed draws the body and style, whose noise\n"
	"                      is the default --noise-mm (host/src/fake/takes.hpp)\n"
	"  --seconds S         scripted performers: length (default 10)\n"
	"  --fps F             scripted performers and takes: frame rate (default 100)\n"
	"  --height M          scripted performers: stature (default 1.70)\n"
	"  --arm-scale K, --leg-scale K  scripted performers: proportions (default 1)\n"
	"  --cadence N         walk/turn/step: steps per minute (default 110)\n"
	"  --jointmap FILE     BVH-to-model joint map (default data/jointmaps/cmu.json)\n"
	"  --scale M           metres per BVH unit (default: the joint map's, 0.066 for CMU)\n"
	"  --markerset FILE    marker set (default data/markersets/booth13.json)\n"
	"  --placement P       where the markers are worn: file (the marker set's\n"
	"                      offsets, what the solver assumes; default), body (the\n"
	"                      nominal places on this body: cap on top of its head,\n"
	"                      ...) or drawn (body + errors drawn per take: cap, back\n"
	"                      and belt within +-5 cm, gloves and shoes within +-2 cm;\n"
	"                      host/src/fake/placement.hpp). The output never says.\n"
	"  --placement-seed N  seed of the drawn placement (default: --seed)\n"
	"degradation (all off by default):\n"
	"  --noise-mm S        Gaussian marker noise, sigma per axis in mm\n"
	"  --dropout P         probability a marker is missing in a frame (0..1)\n"
	"  --occlusion-rate R  occlusions per marker per second\n"
	"  --occlusion-s S     length of each occlusion in seconds (default 0.2)\n"
	"  --seed N            random seed: noise, the routine's speed, ranges and\n"
	"                      pauses, the drawn placement (default 1)\n"
	"outputs:\n"
	"  --out FILE          marker JSONL (default '-' = stdout)\n"
	"  --truth FILE        ground-truth posture JSONL (segment origins are the\n"
	"                      clip's own joint positions)\n"
	"  --info FILE         JSON: the body (name, stature), the routine's performed\n"
	"                      steps and times, the clip's start, the true placement\n"
	"                      (for the evaluation; never given to the solver)\n"
	"  --udp A.B.C.D:PORT  also send MARKER_FRAME datagrams, as doppel-capd does\n"
	"  --realtime          pace the datagrams at the frame rate\n"
	"  --latency-ms L      box processing latency, exposure to send (default 1)\n"
	"  --jitter-ms J       extra random send delay, 0..J ms (reorders; default 0)\n"
	"  --packet-loss P     probability a datagram is not sent (default 0)\n"
	"  --box-id N          header box id (default 1)\n";

} // namespace

namespace {

constexpr double kMaxReplayGap = 10.0; // seconds between replayed frames

struct Packet {
	int64_t due; // host ns
	uint32_t seq;
	solve::MarkerFrame frame;
	// Packets due at the same moment (equal frame times, no jitter) leave in
	// sequence order.
	bool operator>(const Packet &o) const { return due != o.due ? due > o.due : seq > o.seq; }
};

} // namespace

int main(int argc, char **argv)
{
	cli::Args args(argc, argv,
		       {"--bvh", "--performer", "--take", "--replay", "--seconds", "--fps", "--height", "--arm-scale",
			"--leg-scale", "--cadence", "--jointmap", "--scale", "--markerset", "--noise-mm",
			"--dropout", "--occlusion-rate", "--occlusion-s", "--seed", "--out", "--truth",
			"--udp", "--latency-ms", "--jitter-ms", "--packet-loss", "--box-id", "--body",
			"--routine-variant", "--then", "--placement", "--placement-seed", "--info"},
		       {"--realtime"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	fake::SynthOptions so;
	so.noiseMm = args.num("--noise-mm", 0.0, 0.0, 100.0);
	so.dropout = args.num("--dropout", 0.0, 0.0, 1.0);
	so.occlusionRate = args.num("--occlusion-rate", 0.0, 0.0, 100.0);
	so.occlusionSeconds = args.num("--occlusion-s", 0.2, 0.0, 60.0);
	so.seed = static_cast<uint64_t>(args.integer("--seed", 1, 0, 1000000000000000LL));
	double scale = args.num("--scale", 0.0, 1e-6, 1e3);
	fake::ScriptOptions sc;
	sc.body.stature = args.num("--height", 1.70, 1.0, 2.3);
	sc.body.armScale = args.num("--arm-scale", 1.0, 0.7, 1.3);
	sc.body.legScale = args.num("--leg-scale", 1.0, 0.7, 1.3);
	sc.cadence = args.num("--cadence", 110.0, 20.0, 240.0);
	double seconds = args.num("--seconds", 10.0, 0.01, 3600.0);
	double fps = args.num("--fps", 100.0, 1.0, 1000.0);
	double latencyMs = args.num("--latency-ms", 1.0, 0.0, 1000.0);
	double jitterMs = args.num("--jitter-ms", 0.0, 0.0, 1000.0);
	double packetLoss = args.num("--packet-loss", 0.0, 0.0, 1.0);
	int boxId = static_cast<int>(args.integer("--box-id", 1, 0, 65535));
	const uint64_t placementSeed =
		static_cast<uint64_t>(args.integer("--placement-seed", static_cast<long long>(so.seed), 0, 1000000000000000LL));
	if (!args.error().empty()) {
		std::fprintf(stderr, "doppel-fake: %s\n", args.error().c_str());
		return 2;
	}
	const int sources = args.has("--bvh") + args.has("--performer") + args.has("--replay");
	if (sources > 1) {
		std::fprintf(stderr, "doppel-fake: give one of --bvh, --performer and --replay\n");
		return 2;
	}
	if (sources > 0 && args.has("--take")) {
		std::fprintf(stderr, "doppel-fake: --take: not with --bvh, --performer or --replay\n");
		return 2;
	}
	std::optional<fake::Take> take;
	if (args.has("--take")) {
		for (const char *opt : {"--seconds", "--height", "--arm-scale", "--leg-scale", "--cadence", "--jointmap",
					"--scale"}) {
			if (args.has(opt)) {
				std::fprintf(stderr, "doppel-fake: %s: not with --take (the seed draws the body and style)\n",
					     opt);
				return 2;
			}
		}
		std::string name = args.str("--take", "");
		take = fake::namedTake(name, so.seed);
		if (!take) {
			std::string all;
			for (const auto &n : fake::takeNames())
				all += (all.empty() ? "" : ", ") + n;
			std::fprintf(stderr, "doppel-fake: --take: unknown '%s' (one of %s)\n", name.c_str(), all.c_str());
			return 2;
		}
		if (!args.has("--noise-mm"))
			so.noiseMm = take->style().noiseMm;
		so.blackouts = take->blackouts();
	}
	if (args.has("--replay")) {
		for (const char *opt : {"--noise-mm", "--dropout", "--occlusion-rate", "--occlusion-s", "--truth", "--seconds",
					"--fps", "--height", "--arm-scale", "--leg-scale", "--cadence", "--jointmap",
					"--scale"}) {
			if (args.has(opt)) {
				std::fprintf(stderr, "doppel-fake: %s: not with --replay (the frames are sent as recorded)\n",
					     opt);
				return 2;
			}
		}
	}
	const bool routine = args.str("--performer", "") == "routine";
	for (const char *opt : {"--routine-variant", "--then"})
		if (args.has(opt) && !routine) {
			std::fprintf(stderr, "doppel-fake: %s: only with --performer routine\n", opt);
			return 2;
		}
	if (args.has("--body") && !routine && !args.has("--bvh")) {
		std::fprintf(stderr, "doppel-fake: --body: only with --performer routine or --bvh\n");
		return 2;
	}
	if (routine)
		for (const char *opt : {"--arm-scale", "--leg-scale", "--cadence", "--seconds"})
			if (args.has(opt)) {
				std::fprintf(stderr, "doppel-fake: %s: not with --performer routine (its length is the routine's)\n",
					     opt);
				return 2;
			}
	if (routine && args.has("--body") && args.has("--height")) {
		std::fprintf(stderr, "doppel-fake: --height: not with --body (the body has its own)\n");
		return 2;
	}
	const std::string placementMode = args.str("--placement", "file");
	if (placementMode != "file" && placementMode != "body" && placementMode != "drawn") {
		std::fprintf(stderr, "doppel-fake: --placement: '%s': expected file, body or drawn\n", placementMode.c_str());
		return 2;
	}
	if (args.has("--replay"))
		for (const char *opt : {"--placement", "--placement-seed", "--body", "--info"})
			if (args.has(opt)) {
				std::fprintf(stderr, "doppel-fake: %s: not with --replay (the frames are sent as recorded)\n", opt);
				return 2;
			}
	fake::RoutineVariant variant;
	if (args.has("--routine-variant")) {
		try {
			const std::string v = args.str("--routine-variant", "");
			variant = v == "stranger" ? fake::strangerVariant(so.seed) : fake::parseRoutineVariant(v);
		} catch (const std::invalid_argument &e) {
			std::fprintf(stderr, "doppel-fake: %s\n", e.what());
			return 2;
		}
	}
	std::optional<fake::Script> script;
	if (!args.has("--bvh") && !args.has("--replay") && !take && !routine) {
		std::string name = args.str("--performer", "idle");
		script = fake::scriptFromName(name);
		if (!script) {
			std::string all;
			for (const auto &n : fake::scriptNames())
				all += (all.empty() ? "" : ", ") + n;
			std::fprintf(stderr, "doppel-fake: --performer: unknown '%s' (one of %s)\n", name.c_str(),
				     all.c_str());
			return 2;
		}
	}
	try {
		solve::MarkerSet set =
			io::loadMarkerSet(args.str("--markerset", cli::dataPath("markersets/booth13.json")));
		std::unique_ptr<io::MappedClip> clip, thenClip;
		std::unique_ptr<fake::ScriptedPerformer> performer;
		std::unique_ptr<fake::RoutineTake> routineTake;
		std::optional<fake::Body> body;
		std::unique_ptr<fake::RetargetedClip> retargeted;
		const std::string dataDir = cli::dataPath("");
		auto jointMap = [&] {
			io::JointMap map = io::loadJointMap(args.str("--jointmap", cli::dataPath("jointmaps/cmu.json")));
			if (scale > 0.0)
				map.scale = scale;
			return map;
		};
		if (args.has("--body"))
			body = fake::bodyFromSpec(args.str("--body", ""), jointMap(), dataDir.substr(0, dataDir.size() - 1));
		std::vector<solve::MarkerFrame> recorded;
		int frames;
		double dt;
		if (args.has("--replay")) {
			const std::string path = args.str("--replay", "");
			std::ifstream in = io::openInputFile(path);
			recorded = io::readMarkerJsonl(in, set, path);
			if (recorded.empty())
				throw io::InputError(path + ": no marker frames");
			// What the wire and a paced replay can carry: 32-bit frame
			// numbers, time that does not stall the sender (the reader
			// already refuses time that stands still or goes back).
			for (size_t i = 0; i < recorded.size(); ++i) {
				const std::string at = path + ": frame " + std::to_string(recorded[i].frame);
				if (recorded[i].frame > 0xffffffffLL)
					throw io::InputError(at + ": frame number beyond the wire's 32 bits (4294967295)");
				if (i == 0)
					continue;
				const double step = recorded[i].t - recorded[i - 1].t;
				if (step > kMaxReplayGap)
					throw io::InputError(at + ": t jumps " + std::to_string(step) +
							     " s after the previous frame (more than 10 s)");
			}
			frames = static_cast<int>(recorded.size());
			dt = 0.0;
		} else if (take) {
			dt = 1.0 / fps;
			frames = std::max(1, static_cast<int>(take->duration() * fps));
		} else if (routine) {
			if (!body) {
				body.emplace();
				body->name = "generic";
				body->skeleton = model::makeSkeleton(sc.body);
				body->stature = fake::standingStature(body->skeleton);
			}
			if (args.has("--then")) {
				const std::string path = args.str("--then", "");
				thenClip = std::make_unique<io::MappedClip>(io::loadBvh(path), jointMap(), path);
			}
			routineTake = std::make_unique<fake::RoutineTake>(body->skeleton, variant, so.seed, thenClip.get(), fps);
			dt = routineTake->frameTime();
			frames = routineTake->frameCount();
		} else if (script) {
			performer = std::make_unique<fake::ScriptedPerformer>(*script, sc);
			dt = 1.0 / fps;
			frames = std::max(1, static_cast<int>(seconds * fps));
		} else {
			std::string bvhPath = args.str("--bvh", "");
			clip = std::make_unique<io::MappedClip>(io::loadBvh(bvhPath), jointMap(), bvhPath);
			frames = clip->frameCount();
			dt = clip->frameTime();
			if (body)
				retargeted = std::make_unique<fake::RetargetedClip>(*clip, body->skeleton);
		}
		// Replayed frames are paced (and stamped on the box clock) from
		// their first frame's time.
		const double t0 = recorded.empty() ? 0.0 : recorded.front().t;
		auto poseAt = [&](int i) {
			assert(clip || performer || take || routineTake);
			if (routineTake)
				return model::forwardKinematics(routineTake->skeleton(), routineTake->posture(i));
			if (retargeted)
				return model::forwardKinematics(body->skeleton, retargeted->posture(i));
			if (take)
				return model::forwardKinematics(take->skeleton(), take->posture(i * dt));
			return clip ? clip->pose(i)
				    : model::forwardKinematics(performer->skeleton(), performer->posture(i * dt));
		};
		{
			std::string o = args.str("--out", ""), tr = args.str("--truth", ""), rp = args.str("--replay", "");
			if (!o.empty() && o != "-" && (o == tr || io::sameFile(o, tr)))
				throw io::InputError("--out and --truth name the same file " + o);
			for (const std::string &f : {o, tr})
				if (!rp.empty() && io::sameFile(rp, f))
					throw io::InputError(f + ": the output would overwrite the input --replay " + rp);
		}
		// Outputs are written atomically: a failed run leaves old files as they were.
		std::unique_ptr<io::OutputFile> outFile, truthFile;
		std::ostream *out = nullptr;
		if (args.str("--out", args.has("--udp") ? "" : "-") != "") {
			outFile = std::make_unique<io::OutputFile>(args.str("--out", "-"));
			out = &outFile->stream();
		}
		std::ostream *truth = nullptr;
		if (args.has("--truth")) {
			truthFile = std::make_unique<io::OutputFile>(args.str("--truth", ""));
			truth = &truthFile->stream();
		}
		std::unique_ptr<io::UdpSender> udp;
		if (args.has("--udp"))
			udp = std::make_unique<io::UdpSender>(args.str("--udp", ""));
		std::mt19937_64 netRng(so.seed ^ 0x9e3779b97f4a7c15ull);
		std::uniform_real_distribution<double> uni(0.0, 1.0);
		std::priority_queue<Packet, std::vector<Packet>, std::greater<Packet>> queue;
		const int64_t start = io::monotonicNs();
		uint32_t seq = 0;
		uint64_t sendErrors = 0;
		int lastSendError = 0;
		auto sendDue = [&](int64_t until) {
			while (!queue.empty() && queue.top().due <= until) {
				Packet p = queue.top();
				queue.pop();
				if (args.has("--realtime")) {
					int64_t wait = p.due - io::monotonicNs();
					if (wait > 0)
						std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
				} else {
					// As fast as a receiver can drain: 10,000 datagrams/s.
					std::this_thread::sleep_for(std::chrono::microseconds(100));
				}
				uint64_t tExp = static_cast<uint64_t>(start) +
						static_cast<uint64_t>(std::llround((p.frame.t - t0) * 1e9));
				doppel_marker_frame w = io::toWireFrame(p.frame, set, tExp);
				w.t_processed_ns = tExp + static_cast<uint64_t>(latencyMs * 0.8e6);
				// Box clock: the wall clock when paced, else simulated time
				// (exposure + latency + jitter), so timestamps stay ordered.
				w.t_sent_ns = args.has("--realtime") ? static_cast<uint64_t>(io::monotonicNs())
								     : static_cast<uint64_t>(p.due);
				doppel_header h{};
				h.box_id = static_cast<uint16_t>(boxId);
				h.sequence = p.seq;
				h.flags = DOPPEL_HDR_SIMULATED;
				std::vector<uint8_t> bytes;
				if (wire::encode(h, w, bytes) != 0) {
					++sendErrors;
					lastSendError = EINVAL;
				} else if (int rc = udp->send(bytes); rc != 0) {
					++sendErrors;
					lastSendError = -rc;
				}
			}
		};
		// Where the markers are worn (synthesis only; the output names the
		// file's marker set, as a booth's box does).
		std::optional<fake::Placement> placement;
		if (recorded.empty() && placementMode != "file") {
			const model::Skeleton &wearer = routineTake ? routineTake->skeleton()
						       : body	     ? body->skeleton
						       : take	     ? take->skeleton()
						       : performer   ? performer->skeleton()
								     : clip->skeleton();
			placement = placementMode == "drawn" ? fake::drawPlacement(wearer, set, placementSeed)
							     : fake::nominalPlacement(wearer, set);
		}
		std::unique_ptr<io::OutputFile> infoFile;
		if (args.has("--info")) {
			infoFile = std::make_unique<io::OutputFile>(args.str("--info", ""));
			std::ostream &o = infoFile->stream();
			char buf[256];
			o << "{\"format\":\"doppel-fake-info\",\"version\":1";
			if (body) {
				std::snprintf(buf, sizeof buf, ",\"stature\":%.4f}", body->stature);
				o << ",\"body\":{\"name\":" << nlohmann::json(body->name).dump() << buf;
			}
			std::snprintf(buf, sizeof buf, ",\"frame_time\":%.9f,\"frames\":%d", dt, frames);
			o << buf;
			if (routineTake) {
				const fake::RoutinePerformer &r = routineTake->routine();
				std::snprintf(buf, sizeof buf, ",\"routine\":{\"variant\":\"%s\",\"seed\":%llu,\"duration\":%.4f,\"steps\":[",
					      fake::routineVariantName(variant).c_str(), static_cast<unsigned long long>(so.seed),
					      r.duration());
				o << buf;
				for (size_t k = 0; k < r.steps().size(); ++k) {
					const auto &st = r.steps()[k];
					std::snprintf(buf, sizeof buf, "%s{\"step\":\"%s\",\"start\":%.4f,\"end\":%.4f,\"partial\":%s,\"range\":%.3f}",
						      k ? "," : "", std::string(solve::routineStep(st.step).name).c_str(), st.start,
						      st.end, st.partial ? "true" : "false", st.rangeScale);
					o << buf;
				}
				o << "]}";
				if (thenClip) {
					std::snprintf(buf, sizeof buf, ",\"clip\":{\"start\":%.6f,\"first_frame\":%d,\"frames\":%d}",
						      routineTake->clipStart(), routineTake->clipFirstFrame(), thenClip->frameCount());
					o << buf;
				}
			}
			o << ",\"placement\":{\"mode\":\"" << placementMode << "\"";
			if (placement) {
				std::snprintf(buf, sizeof buf, ",\"seed\":%llu,", static_cast<unsigned long long>(placementSeed));
				std::string pj = fake::placementJson(*placement);
				o << buf << pj.substr(1, pj.size() - 2);
			}
			o << "}}\n";
		}
		fake::MarkerSynth synth(placement ? fake::wornMarkerSet(set, *placement) : set, so);
		for (int i = 0; i < frames; ++i) {
			solve::MarkerFrame mf;
			double t;
			if (!recorded.empty()) {
				mf = std::move(recorded[i]);
				t = mf.t - t0; // paced from the first frame
			} else {
				t = i * dt;
				mf = synth.frame(poseAt(i), i, t);
			}
			if (out)
				*out << io::formatMarkerLine(mf, set) << '\n';
			if (truth) {
				model::Pose pose = poseAt(i);
				io::PostureRecord r;
				r.frame = i;
				r.t = t;
				r.origins = pose.position;
				r.posture = model::postureFromPose(pose);
				*truth << io::formatPostureLine(r) << '\n';
			}
			if (udp) {
				uint32_t s = seq++;
				if (uni(netRng) >= packetLoss) {
					int64_t due = start + static_cast<int64_t>((t + latencyMs * 1e-3 +
										   uni(netRng) * jitterMs * 1e-3) * 1e9);
					queue.push(Packet{due, s, std::move(mf)});
				}
				// Send what is due by this frame's exposure (simulated
				// time; --realtime also waits for the wall clock).
				sendDue(start + static_cast<int64_t>(t * 1e9));
			}
		}
		if (udp)
			sendDue(INT64_MAX);
		if (sendErrors) {
			std::fprintf(stderr, "doppel-fake: --udp %s: %llu of %u datagrams failed to send (last error: %s)\n",
				     args.str("--udp", "").c_str(), static_cast<unsigned long long>(sendErrors), seq,
				     std::strerror(lastSendError));
			return 1;
		}
		for (auto [file, option] : {std::pair{outFile.get(), "--out"}, std::pair{truthFile.get(), "--truth"},
					    std::pair{infoFile.get(), "--info"}}) {
			if (!file)
				continue;
			try {
				file->commit();
			} catch (const io::InputError &e) {
				std::fprintf(stderr, "doppel-fake: %s %s\n", option, e.what());
				return 1;
			}
		}
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-fake: %s\n", e.what());
		return 1;
	}
	return 0;
}
