// bench_capd - doppel-capd's latency, the daemon run in-process with the sim
// camera streaming to a loopback UDP port (nobody reads it; the kernel drops
// what does not fit). One iteration = one run of N frames; the counters are
// the run's percentiles:
//   ready_*: the group's frames available (the latest camera's
//            t_available; a partial group's deadline) -> datagram handed to
//            the kernel: what the daemon adds (assembly, blobs,
//            reconstruction, labelling, encode, send);
//   sync_*:  the sync edge -> the same, which adds the exposure (2 ms: the
//            sim camera's frames are available when their exposure ends).
// The sim renders frames ahead in a thread (standing in for the cameras' own
// hardware): the render time is in neither figure, unless the render falls
// behind, which then shows as late frames.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

extern "C" {
#include "app/daemon.h"
}

namespace {

void runDaemon(benchmark::State &state, std::vector<std::string> extra)
{
	std::vector<std::string> args = { "doppel-capd", "--camera", "sim", "--dest", "127.0.0.1:9",
					  "--max-frames", std::to_string(state.range(0)), "--log-level", "error" };
	args.insert(args.end(), extra.begin(), extra.end());
	daemon_report rep{};
	for (auto _ : state) {
		std::vector<char *> argv;
		for (auto &a : args)
			argv.push_back(a.data());
		argv.push_back(nullptr);
		int rc = daemon_run(static_cast<int>(args.size()), argv.data(), &rep);
		if (rc != 0)
			state.SkipWithError("doppel-capd run failed");
	}
	state.counters["frames"] = static_cast<double>(rep.frames);
	state.counters["partial"] = static_cast<double>(rep.partial);
	state.counters["ready_p50_us"] = rep.ready_p50_us;
	state.counters["ready_p99_us"] = rep.ready_p99_us;
	state.counters["ready_max_us"] = rep.ready_max_us;
	state.counters["sync_p50_us"] = rep.sync_p50_us;
	state.counters["sync_p99_us"] = rep.sync_p99_us;
}

// Images (3 x 640x480 per group), normal scheduling.
void BM_CapdLatency_Images(benchmark::State &state) { runDaemon(state, {}); }
// The same with the loop on SCHED_FIFO (frames.realtime_priority; the booth
// unit grants it), so the other load on the machine cannot preempt it.
void BM_CapdLatency_Images_Realtime(benchmark::State &state)
{
	runDaemon(state, { "--set", "frames.realtime_priority=50" });
}
// Stripes (what TrackIR-family cameras send), normal scheduling.
void BM_CapdLatency_Stripes(benchmark::State &state) { runDaemon(state, { "--set", "camera.payload=stripes" }); }
void BM_CapdLatency_Stripes_Realtime(benchmark::State &state)
{
	runDaemon(state, { "--set", "camera.payload=stripes", "--set", "frames.realtime_priority=50" });
}

// Stripes with a 200 us exposure (strobed IR markers need little light):
// sync edge -> sent is then the daemon's part plus 0.2 ms.
void BM_CapdLatency_Stripes_Exposure200(benchmark::State &state)
{
	runDaemon(state, { "--set", "camera.payload=stripes", "--set", "camera.exposure_us=200" });
}
void BM_CapdLatency_Stripes_Realtime_Exposure200(benchmark::State &state)
{
	runDaemon(state, { "--set", "camera.payload=stripes", "--set", "camera.exposure_us=200", "--set",
			   "frames.realtime_priority=50" });
}
void BM_CapdLatency_Images_Realtime_Exposure200(benchmark::State &state)
{
	runDaemon(state, { "--set", "camera.exposure_us=200", "--set", "frames.realtime_priority=50" });
}

} // namespace

BENCHMARK(BM_CapdLatency_Images)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CapdLatency_Images_Realtime)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CapdLatency_Stripes)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CapdLatency_Stripes_Realtime)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CapdLatency_Stripes_Exposure200)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CapdLatency_Stripes_Realtime_Exposure200)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CapdLatency_Images_Realtime_Exposure200)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
