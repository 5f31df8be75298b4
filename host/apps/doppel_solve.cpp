// doppel-solve: marker JSONL in, posture JSONL out. Calibrates the performer
// on the first seconds, then solves every frame analytically.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include "io/bvh.hpp"
#include "io/calibration_report_file.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"
#include "io/output_file.hpp"
#include "io/receiver.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "io/posture_jsonl.hpp"
#include "solve/sequence.hpp"

using namespace doppel;

namespace {

// One frame time for the BVH (a fixed rate): the median step between the
// solved frames' times, so that a pause or a repeated time in the input
// does not stretch or squash the whole take; 1/120 s if none is positive.
double bvhFrameTime(const std::vector<double> &times)
{
	std::vector<double> steps;
	for (size_t i = 1; i < times.size(); ++i)
		if (times[i] - times[i - 1] > 0.0)
			steps.push_back(times[i] - times[i - 1]);
	if (steps.empty())
		return 1.0 / 120.0;
	std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
	return std::clamp(steps[steps.size() / 2], 1e-4, 10.0);
}

const char *kHelp =
	"usage: doppel-solve [--markerset FILE] --in markers.jsonl --out posture.jsonl [options]\n"
	"Solve full-body postures from marker frames (marker JSONL, DESIGN.md).\n"
	"\n"
	"  --markerset FILE     marker set (default data/markersets/booth13.json)\n"
	"  --in FILE            marker JSONL ('-' = stdin, the default)\n"
	"  --out FILE           posture JSONL ('-' = stdout, the default)\n"
	"  --calib-seconds S    calibrate the performer on the first S seconds (default 2):\n"
	"                       any pose; standing still measures the legs, and big\n"
	"                       straight-arm circles of changing size locate the shoulders\n"
	"                       and measure the arms (doppel-fake --performer arms)\n"
	"  --height M           prior stature in metres where nothing is measured (default 1.70)\n"
	"  --refine-seconds S   refine the calibration every S seconds on every frame seen\n"
	"                       so far (online, during play; default 0 = calibrate once)\n"
	"  --calibration-report FILE  write the measured player as JSON: stature, bone\n"
	"                       lengths, joint centres, marker offsets, each with its\n"
	"                       uncertainty and source (measured, prior, combined), and\n"
	"                       the routine steps seen, used and missed (the last\n"
	"                       calibration of the run)\n"
	"  --bvh-out FILE       also write the solved motion as BVH (opens in Blender)\n"
	"  --skeleton-bvh FILE  take the bone lengths from this BVH's skeleton (e.g. the\n"
	"                       performer's calibration capture) instead of estimating them\n"
	"  --jointmap FILE      joint map for --skeleton-bvh (default data/jointmaps/cmu.json)\n"
	"  --scale M            metres per unit for --skeleton-bvh (default: the joint map's)\n"
	"  --listen A.B.C.D:PORT  read MARKER_FRAME datagrams (doppel-capd, doppel-fake\n"
	"                       --udp) instead of --in, live: after the calibration window\n"
	"                       each frame is written as it arrives; stops after --idle-ms\n"
	"                       without data\n"
	"  --allow LIST         comma-separated sources to accept (A.B.C.D or A.B.C.D:PORT;\n"
	"                       default 127.0.0.1)\n"
	"  --idle-ms N          end of stream after N ms without datagrams (default 1000;\n"
	"                       before the first datagram it waits 10 times as long)\n"
	"  --quiet              no calibration or receiver summary on stderr\n";

// Receive marker frames over UDP until the stream goes idle, handing each
// to @onFrame in sequence order as soon as the jitter buffer releases it
// (with its arrival time on the host clock).
void receiveFrames(const cli::Args &args, const solve::MarkerSet &set, double idleMs,
		   const std::function<void(const solve::MarkerFrame &, int64_t)> &onFrame)
{
	std::string listen = args.str("--listen", "");
	auto ep = io::parseEndpoint(listen);
	if (!ep || ep->port == 0)
		throw io::InputError("--listen: '" + listen + "': expected A.B.C.D:PORT");
	io::ReceiverOptions ro;
	ro.knownLabels = io::wireLabels(set);
	std::string allow = args.str("--allow", "127.0.0.1");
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
	std::string host = listen.substr(0, listen.find(':'));
	io::UdpReceiver rx(host, ep->port, ro);
	bool any = false;
	int64_t last = io::monotonicNs();
	for (;;) {
		int n = rx.poll(50);
		int64_t now = io::monotonicNs();
		if (n > 0) {
			last = now;
			any = true;
		}
		while (auto f = rx.core().pop())
			onFrame(io::toMarkerFrame(*f->frame, set), f->arrivalNs);
		// Wait longer for the first datagram than between datagrams.
		if (static_cast<double>(now - last) * 1e-6 > (any ? idleMs : 10.0 * idleMs))
			break;
	}
	while (auto f = rx.core().flush())
		onFrame(io::toMarkerFrame(*f->frame, set), f->arrivalNs);
	io::ReceiverStats st = rx.core().stats();
	if (!args.has("--quiet")) {
		std::fprintf(stderr,
			     "doppel-solve: received %llu frames, %llu lost, %llu late, %llu duplicates, %llu bad, %llu rejected; "
			     "%llu frames out of range or time, %llu from other boxes, %llu restarts "
			     "(%llu datagrams of unconfirmed ones dropped), %llu unknown labels, "
			     "%llu frames with a label twice, %llu overflow; box-to-host latency p50 %.2f ms p99 %.2f ms\n",
			     static_cast<unsigned long long>(st.frames), static_cast<unsigned long long>(st.lost),
			     static_cast<unsigned long long>(st.late), static_cast<unsigned long long>(st.duplicates),
			     static_cast<unsigned long long>(st.badPackets),
			     static_cast<unsigned long long>(st.rejectedSource), static_cast<unsigned long long>(st.badFrames),
			     static_cast<unsigned long long>(st.otherBox),
			     static_cast<unsigned long long>(st.restarts),
			     static_cast<unsigned long long>(st.rejectedRestarts),
			     static_cast<unsigned long long>(st.badLabels),
			     static_cast<unsigned long long>(st.duplicateLabels),
			     static_cast<unsigned long long>(st.overflow), st.latencyP50Ms, st.latencyP99Ms);
		if (!st.lastError.empty())
			std::fprintf(stderr, "doppel-solve: last receive error: %s\n", st.lastError.c_str());
	}
}

} // namespace

int main(int argc, char **argv)
{
	cli::Args args(argc, argv, {"--markerset", "--in", "--out", "--calib-seconds", "--height", "--bvh-out",
			"--skeleton-bvh", "--jointmap", "--scale", "--listen", "--allow", "--idle-ms",
			"--refine-seconds", "--calibration-report"},
		       {"--quiet"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	double calibSeconds = args.num("--calib-seconds", 2.0, 0.1, 600.0);
	double height = args.num("--height", 1.70, 1.0, 2.3);
	double scale = args.num("--scale", 0.0, 1e-6, 1e3);
	double idleMs = args.num("--idle-ms", 1000.0, 10.0, 3.6e6);
	double refineSeconds = args.num("--refine-seconds", 0.0, 0.0, 3600.0);
	if (!args.error().empty()) {
		std::fprintf(stderr, "doppel-solve: %s\n", args.error().c_str());
		return 2;
	}
	try {
		solve::MarkerSet set =
			io::loadMarkerSet(args.str("--markerset", cli::dataPath("markersets/booth13.json")));
		std::string inPath = args.str("--in", "-");
		solve::SequenceOptions so;
		so.calibrationSeconds = calibSeconds;
		so.refineSeconds = refineSeconds;
		so.calibration.prior.stature = height;
		if (args.has("--skeleton-bvh")) {
			io::JointMap map =
				io::loadJointMap(args.str("--jointmap", cli::dataPath("jointmaps/cmu.json")));
			if (scale > 0.0)
				map.scale = scale;
			std::string p = args.str("--skeleton-bvh", "");
			so.calibration.skeleton = io::MappedClip(io::loadBvh(p), map, p).skeleton();
		}
		std::string outPath = args.str("--out", "-");
		std::string bvhPath = args.str("--bvh-out", "");
		std::string reportPath = args.str("--calibration-report", "");
		if (args.has("--calibration-report") && reportPath.empty())
			throw io::InputError("--calibration-report: expected a file name");
		for (const std::string &o : {outPath, bvhPath, reportPath})
			if (!args.has("--listen") && io::sameFile(inPath, o))
				throw io::InputError(o + ": the output would overwrite the input --in " + inPath);
		if (!bvhPath.empty() && (bvhPath == outPath || io::sameFile(outPath, bvhPath)))
			throw io::InputError(bvhPath + ": --bvh-out and --out name the same file");
		if (!reportPath.empty() && (reportPath == outPath || reportPath == bvhPath || io::sameFile(outPath, reportPath) ||
					    io::sameFile(bvhPath, reportPath)))
			throw io::InputError(reportPath + ": --calibration-report names the same file as --out or --bvh-out");
		// Created (and checked writable) before the solve; committed at the end.
		std::unique_ptr<io::OutputFile> reportFile;
		if (!reportPath.empty())
			reportFile = std::make_unique<io::OutputFile>(reportPath);
		// Written atomically: a failed run leaves an existing output as it was.
		io::OutputFile outFile(outPath);
		std::ostream *out = &outFile.stream();
		std::vector<model::Posture> solved;
		std::vector<double> frameTimes;
		auto write = [&](const solve::MarkerFrame &f, const solve::SolveResult &r) {
			io::PostureRecord rec;
			rec.frame = f.frame;
			rec.t = f.t;
			rec.origins = r.pose.position;
			rec.posture = r.posture;
			rec.confidence = r.confidence;
			*out << io::formatPostureLine(rec) << '\n';
			if (!bvhPath.empty()) { // kept only for the BVH: a live run must not grow
				solved.push_back(r.posture);
				frameTimes.push_back(f.t);
			}
		};
		solve::CalibrationReport rep;
		solve::PerformerModel pm;
		solve::PerformerCalibrator calibrator(set, so.calibration);
		auto calibrate = [&](const std::string &where) {
			try {
				pm = calibrator.calibrate(&rep);
			} catch (const std::invalid_argument &e) {
				throw io::InputError(where + ": " + e.what());
			}
			if (!args.has("--quiet"))
				std::fprintf(stderr, "doppel-solve: %s\n", rep.summary().c_str());
		};
		if (args.has("--listen")) {
			// Live: buffer the calibration window, then solve each frame as it
			// is released and write it at once.
			inPath = args.str("--listen", "");
			std::vector<solve::MarkerFrame> window;
			std::unique_ptr<solve::PoseSolver> solver;
			// Arrival -> posture written, 1 us bins up to 100 ms (the last bin
			// takes the rest): constant memory however long the stream.
			std::vector<uint32_t> solveHist(100001, 0);
			uint64_t solveCount = 0;
			double nextRefine = 0.0;
			receiveFrames(args, set, idleMs, [&](const solve::MarkerFrame &f, int64_t arrivalNs) {
				calibrator.add(f);
				if (!solver) {
					window.push_back(f);
					if (f.t - window.front().t < calibSeconds)
						return;
					calibrate(inPath);
					solver = std::make_unique<solve::PoseSolver>(pm, so.solver);
					for (const auto &w : window)
						write(w, solver->solve(w));
					window.clear();
					out->flush();
					nextRefine = f.t + refineSeconds;
					return;
				}
				if (refineSeconds > 0.0 && f.t >= nextRefine) {
					// Online refinement: everything seen so far.
					calibrate(inPath);
					solver->setPerformer(pm);
					nextRefine = f.t + refineSeconds;
				}
				write(f, solver->solve(f));
				out->flush();
				int64_t us = (io::monotonicNs() - arrivalNs) / 1000;
				++solveHist[static_cast<size_t>(std::clamp<int64_t>(us, 0, 100000))];
				++solveCount;
			});
			if (!solver) { // the stream ended inside the calibration window
				if (window.empty())
					throw io::InputError(inPath + ": no marker frames received");
				calibrate(inPath);
				solve::PoseSolver s2(pm, so.solver);
				for (const auto &w : window)
					write(w, s2.solve(w));
			}
			if (solveCount && !args.has("--quiet")) {
				auto pct = [&](double q) { // upper edge of the bin holding the q-quantile, ms
					uint64_t want = std::min<uint64_t>(solveCount - 1, static_cast<uint64_t>(q * solveCount)), acc = 0;
					for (size_t i = 0; i < solveHist.size(); ++i)
						if ((acc += solveHist[i]) > want)
							return static_cast<double>(i + 1) * 1e-3;
					return 100.0;
				};
				std::fprintf(stderr,
					     "doppel-solve: arrival to posture written (live frames): p50 %.3f ms, p99 %.3f ms\n",
					     pct(0.5), pct(0.99));
			}
		} else {
			std::vector<solve::MarkerFrame> frames;
			if (inPath == "-") {
				frames = io::readMarkerJsonl(std::cin, set, "<stdin>");
			} else {
				std::ifstream in = io::openInputFile(inPath);
				frames = io::readMarkerJsonl(in, set, inPath);
			}
			if (frames.empty())
				throw io::InputError(inPath + ": no marker frames");
			std::vector<solve::SolveResult> results;
			try {
				results = solve::solveSequence(frames, set, so, &rep, &pm);
			} catch (const std::invalid_argument &e) {
				throw io::InputError(inPath + ": " + e.what());
			}
			if (!args.has("--quiet"))
				std::fprintf(stderr, "doppel-solve: %s\n", rep.summary().c_str());
			for (size_t i = 0; i < frames.size(); ++i)
				write(frames[i], results[i]);
		}
		if (reportFile) {
			reportFile->stream() << io::calibrationReportJson(rep);
			reportFile->commit();
		}
		if (!bvhPath.empty()) {
			io::OutputFile b(bvhPath);
			io::writeBvh(b.stream(), pm.skeleton, solved, bvhFrameTime(frameTimes));
			b.commit();
		}
		outFile.commit();
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-solve: %s\n", e.what());
		return 1;
	}
	return 0;
}
