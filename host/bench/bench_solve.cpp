// Pose-solver benchmarks: one marker frame -> full posture (budget 20 us,
#include <map>
// DESIGN.md). Frames come from a CMU clip through the marker synthesiser,
// so the solver sees realistic, varying input; the clip is read once before
// timing starts.
#include <benchmark/benchmark.h>

#include "fake/bodies.hpp"
#include "fake/marker_synth.hpp"
#include "fake/placement.hpp"
#include "fake/routine_take.hpp"
#include "io/joint_map.hpp"
#include "io/marker_set_file.hpp"
#include "solve/performer_calibration.hpp"
#include "solve/pose_solver.hpp"

using namespace doppel;

namespace {

struct Fixture {
	solve::MarkerSet set;
	std::vector<solve::MarkerFrame> frames;
	solve::PerformerModel performer;
};

const Fixture &fixture(double noiseMm, double dropout)
{
	static std::map<std::pair<double, double>, Fixture> cache;
	auto key = std::make_pair(noiseMm, dropout);
	auto it = cache.find(key);
	if (it != cache.end())
		return it->second;
	Fixture f;
	f.set = io::loadMarkerSet(DOPPEL_DATA_DIR "/markersets/booth13.json");
	io::JointMap map = io::loadJointMap(DOPPEL_DATA_DIR "/jointmaps/cmu.json");
	io::MappedClip clip(io::loadBvh(DOPPEL_DATA_DIR "/motions/cmu/16_47.bvh"), map, "16_47");
	fake::SynthOptions so;
	so.noiseMm = noiseMm;
	so.dropout = dropout;
	fake::MarkerSynth synth(f.set, so);
	for (int i = 0; i < clip.frameCount(); ++i)
		f.frames.push_back(synth.frame(clip.pose(i), i, i * clip.frameTime()));
	f.performer = solve::calibratePerformer(f.frames, f.set);
	return cache.emplace(key, std::move(f)).first->second;
}

void solveFrames(benchmark::State &state, double noiseMm, double dropout)
{
	const Fixture &f = fixture(noiseMm, dropout);
	solve::PoseSolver solver(f.performer);
	size_t i = 0;
	for (auto _ : state) {
		solve::SolveResult r = solver.solve(f.frames[i]);
		benchmark::DoNotOptimize(r);
		if (++i == f.frames.size()) {
			i = 0;
			state.PauseTiming();
			solver.reset();
			state.ResumeTiming();
		}
	}
	state.SetItemsProcessed(state.iterations());
}

void BM_PoseSolveClean(benchmark::State &s) { solveFrames(s, 0.0, 0.0); }
// Noisy frames with dropouts: clusters with a missing marker have no segment
// pose, so the solver also runs its rigid fits and predictions.
void BM_PoseSolveNoisyDropouts(benchmark::State &s) { solveFrames(s, 2.0, 0.05); }

void BM_Calibrate2s(benchmark::State &state)
{
	const Fixture &f = fixture(0.0, 0.0);
	std::vector<solve::MarkerFrame> window(f.frames.begin(), f.frames.begin() + 240);
	for (auto _ : state) {
		solve::PerformerModel pm = solve::calibratePerformer(window, f.set);
		benchmark::DoNotOptimize(pm);
	}
}

// The whole booth routine (issue 12: budget 50 ms): a synthetic body doing
// the full routine (about 25 s at 100 Hz) with drawn marker placements and
// 1 mm noise; the calibration from the frames (segmenting the steps, SCoRE,
// sphere fits, fusion), and the quick start (the standing step alone).
struct RoutineFixture {
	solve::MarkerSet set;
	std::vector<solve::MarkerFrame> full, quick;
};

const RoutineFixture &routineFixture()
{
	static RoutineFixture f = [] {
		RoutineFixture r;
		r.set = io::loadMarkerSet(DOPPEL_DATA_DIR "/markersets/booth13.json");
		const fake::Body body = fake::syntheticBody(7);
		const solve::MarkerSet worn = fake::wornMarkerSet(r.set, fake::drawPlacement(body.skeleton, r.set, 7));
		for (int quick = 0; quick < 2; ++quick) {
			fake::RoutineTake take(body.skeleton, fake::parseRoutineVariant(quick ? "quick" : "full"), 7, nullptr, 100.0);
			fake::SynthOptions so;
			so.noiseMm = 1.0;
			so.seed = 7;
			fake::MarkerSynth synth(worn, so);
			auto &out = quick ? r.quick : r.full;
			for (int i = 0; i < take.frameCount(); ++i)
				out.push_back(synth.frame(model::forwardKinematics(take.skeleton(), take.posture(i)), i,
							  i * take.frameTime()));
		}
		return r;
	}();
	return f;
}

void BM_CalibrateRoutine(benchmark::State &state)
{
	const RoutineFixture &f = routineFixture();
	for (auto _ : state) {
		solve::PerformerModel pm = solve::calibratePerformer(f.full, f.set);
		benchmark::DoNotOptimize(pm);
	}
	state.counters["frames"] = static_cast<double>(f.full.size());
}

void BM_CalibrateQuickStart(benchmark::State &state)
{
	const RoutineFixture &f = routineFixture();
	for (auto _ : state) {
		solve::PerformerModel pm = solve::calibratePerformer(f.quick, f.set);
		benchmark::DoNotOptimize(pm);
	}
	state.counters["frames"] = static_cast<double>(f.quick.size());
}

} // namespace

BENCHMARK(BM_PoseSolveClean);
BENCHMARK(BM_PoseSolveNoisyDropouts);
BENCHMARK(BM_Calibrate2s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CalibrateRoutine)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CalibrateQuickStart)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
