// bench_e2e_latency - the booth's latency budget by stage, box frame to
// solved posture, on loopback: doppel-capd run in-process (daemon_run, the
// same code as the binary; sim camera, sim sync at 100 Hz) in a thread,
// streaming to the host receiver (io::UdpReceiver, as doppel-solve --listen
// and doppel-host use it) and the pose solver in this thread, which
// calibrates the performer on the first 2 s and then solves each frame as
// the jitter buffer releases it. One iteration = one run; the counters are
// percentiles (us) over the solved frames after the calibration window.
//
// Box stages come from the daemon's own histograms (daemon_report, 1 us
// bins): mid-exposure -> frames available, available -> processing,
// blobs + reconstruction + labelling, encode + send. Host stages are per
// frame from the wire stamps (t_sent_ns) and this process's clock: sent ->
// received (kernel, loopback, wake-up), received -> released (jitter
// buffer), released -> solved. Box and host share CLOCK_MONOTONIC here, so
// no clock offset is involved. The controller and render stages belong to
// doppel-host and are not measured here.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <pthread.h>
#include <sched.h>
#include <string>
#include <thread>
#include <vector>

#include "io/marker_set_file.hpp"
#include "io/receiver.hpp"
#include "solve/performer_calibration.hpp"
#include "solve/pose_solver.hpp"
#include "solve/sequence.hpp"

extern "C" {
#include "app/daemon.h"
}

using namespace doppel;

namespace {

double pct(std::vector<double> v, double q)
{
	if (v.empty())
		return 0.0;
	std::sort(v.begin(), v.end());
	return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// hostPriority > 0: the receiving and solving thread runs on SCHED_FIFO at
// that priority (the host PC's own booth process would; here it also keeps
// the box's real-time threads from starving it on a shared machine).
void runBooth(benchmark::State &state, std::vector<std::string> extra, int hostPriority = 0)
{
	int oldPolicy = 0;
	sched_param oldParam{};
	pthread_getschedparam(pthread_self(), &oldPolicy, &oldParam);
	if (hostPriority > 0) {
		sched_param sp{};
		sp.sched_priority = hostPriority;
		if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) {
			state.SkipWithError("SCHED_FIFO refused (needs CAP_SYS_NICE or an RLIMIT_RTPRIO)");
			return;
		}
	}
	const solve::MarkerSet set = io::loadMarkerSet(DOPPEL_SOURCE_DIR "/data/markersets/booth13.json");
	io::ReceiverOptions ro;
	ro.allowed.push_back({0x7f000001, 0});
	ro.knownLabels = io::wireLabels(set);
	std::vector<double> sentRx, rxRel, relSolved, sentSolved, expSolved;
	daemon_report rep{};
	uint64_t lost = 0, frames = 0;
	for (auto _ : state) {
		io::UdpReceiver rx("127.0.0.1", 0, ro);
		std::vector<std::string> args = {"doppel-capd", "--camera", "sim", "--dest",
						 "127.0.0.1:" + std::to_string(rx.port()), "--max-frames",
						 std::to_string(state.range(0)), "--log-level", "error", "--set",
						 "network.status_dest=127.0.0.1:9"};
		args.insert(args.end(), extra.begin(), extra.end());
		std::atomic<bool> done{false};
		int rc = 0;
		std::thread box([&] {
			std::vector<char *> argv;
			for (auto &a : args)
				argv.push_back(a.data());
			argv.push_back(nullptr);
			rc = daemon_run(static_cast<int>(args.size()), argv.data(), &rep);
			done = true;
		});
		solve::SequenceOptions so;
		std::vector<solve::MarkerFrame> window;
		std::unique_ptr<solve::PoseSolver> solver;
		int64_t idleSince = io::monotonicNs();
		for (;;) {
			int n = rx.poll(20);
			int64_t now = io::monotonicNs();
			if (n > 0)
				idleSince = now;
			while (auto f = rx.core().pop()) {
				int64_t released = io::monotonicNs();
				solve::MarkerFrame mf = io::toMarkerFrame(*f->frame, set);
				if (!solver) {
					window.push_back(mf);
					if (mf.t - window.front().t >= so.calibrationSeconds) {
						solver = std::make_unique<solve::PoseSolver>(
							solve::calibratePerformer(window, set, so.calibration), so.solver);
					}
					continue;
				}
				(void)solver->solve(mf);
				int64_t solved = io::monotonicNs();
				const double sent = static_cast<double>(f->frame->t_sent_ns);
				const double exposed = static_cast<double>(f->frame->t_exposure_ns);
				sentRx.push_back((static_cast<double>(f->arrivalNs) - sent) * 1e-3);
				rxRel.push_back(static_cast<double>(released - f->arrivalNs) * 1e-3);
				relSolved.push_back(static_cast<double>(solved - released) * 1e-3);
				sentSolved.push_back((static_cast<double>(solved) - sent) * 1e-3);
				expSolved.push_back((static_cast<double>(solved) - exposed) * 1e-3);
			}
			if (done && now - idleSince > 300'000'000)
				break;
		}
		box.join();
		if (rc != 0)
			state.SkipWithError("doppel-capd run failed");
		io::ReceiverStats st = rx.core().stats();
		lost = st.lost;
		frames = st.frames;
	}
	pthread_setschedparam(pthread_self(), oldPolicy, &oldParam);
	const char *box[] = {"exp_avail", "avail_proc", "vision", "send"};
	for (int i = 0; i < 4; ++i) {
		state.counters[std::string(box[i]) + "_p50_us"] = rep.stage_p50_us[i];
		state.counters[std::string(box[i]) + "_p99_us"] = rep.stage_p99_us[i];
	}
	state.counters["sent_rx_p50_us"] = pct(sentRx, 0.5);
	state.counters["sent_rx_p99_us"] = pct(sentRx, 0.99);
	state.counters["rx_rel_p50_us"] = pct(rxRel, 0.5);
	state.counters["rx_rel_p99_us"] = pct(rxRel, 0.99);
	state.counters["solve_p50_us"] = pct(relSolved, 0.5);
	state.counters["solve_p99_us"] = pct(relSolved, 0.99);
	state.counters["sent_solved_p50_us"] = pct(sentSolved, 0.5);
	state.counters["sent_solved_p99_us"] = pct(sentSolved, 0.99);
	state.counters["exp_solved_p50_us"] = pct(expSolved, 0.5);
	state.counters["exp_solved_p99_us"] = pct(expSolved, 0.99);
	state.counters["solved_frames"] = static_cast<double>(sentSolved.size());
	state.counters["received"] = static_cast<double>(frames);
	state.counters["lost"] = static_cast<double>(lost);
}

// The box's configuration: stripes (what the cameras send), the daemon's
// loop on SCHED_FIFO (frames.realtime_priority; the booth unit grants it).
void BM_E2eLatency_Stripes_Realtime(benchmark::State &state)
{
	runBooth(state, {"--set", "camera.payload=stripes", "--set", "frames.realtime_priority=50"});
}
// The same with the host thread on SCHED_FIFO too (below the box's 50).
void BM_E2eLatency_Stripes_Realtime_HostRealtime(benchmark::State &state)
{
	runBooth(state, {"--set", "camera.payload=stripes", "--set", "frames.realtime_priority=50"}, 40);
}
// Full images, normal scheduling (the default configuration).
void BM_E2eLatency_Images(benchmark::State &state) { runBooth(state, {}); }

} // namespace

BENCHMARK(BM_E2eLatency_Stripes_Realtime)->Arg(1200)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_E2eLatency_Stripes_Realtime_HostRealtime)->Arg(1200)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_E2eLatency_Images)->Arg(1200)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
