// Walking benchmarks: the gesture detector per input frame, a blended walk
// sample per controller step, and both with the root motion (what a
// controller step adds while the avatar walks). Inputs are prepared before
// timing: a walking-in-place take's poses (100 Hz, 12 s, cycled) and the
// seven shipped CMU example clips.
#include <benchmark/benchmark.h>

#include "fake/takes.hpp"
#include "io/joint_map.hpp"
#include "walk/walk_detector.hpp"
#include "walk/walk_motion.hpp"

using namespace doppel;

namespace {

std::vector<walk::ExampleClip> loadClips()
{
	io::JointMap map = io::loadJointMap(DOPPEL_DATA_DIR "/jointmaps/cmu.json");
	std::vector<walk::ExampleClip> clips;
	for (const std::string &name : walk::defaultExampleNames()) {
		io::MappedClip c(io::loadBvh(DOPPEL_DATA_DIR "/motions/cmu/" + name + ".bvh"), map, name);
		walk::ExampleClip e{name, c.frameTime(), c.skeleton(), {}};
		for (int i = 0; i < c.frameCount(); ++i)
			e.frames.push_back(c.posture(i));
		clips.push_back(std::move(e));
	}
	return clips;
}

const std::vector<walk::ExampleClip> &clips()
{
	static const std::vector<walk::ExampleClip> c = loadClips();
	return c;
}

const walk::WalkMotion &motion()
{
	static const walk::WalkMotion m(clips());
	return m;
}

const std::vector<model::Pose> &poses()
{
	static const std::vector<model::Pose> p = [] {
		fake::Take take = *fake::namedTake("walk-1.5hz", 1);
		std::vector<model::Pose> out;
		for (int i = 0; i < static_cast<int>(take.duration() * 100); ++i)
			out.push_back(model::forwardKinematics(take.skeleton(), take.posture(i / 100.0)));
		return out;
	}();
	return p;
}

void BM_WalkDetectorUpdate(benchmark::State &state)
{
	const auto &p = poses();
	walk::WalkDetector det;
	size_t i = 0;
	double t = 0.0;
	for (auto _ : state) {
		walk::WalkStatus s = det.update(t, p[i]);
		benchmark::DoNotOptimize(s);
		t += 0.01;
		if (++i == p.size())
			i = 0; // the take starts and ends standing: the loop is seamless
	}
	state.SetItemsProcessed(state.iterations());
}

void BM_WalkMotionSample(benchmark::State &state)
{
	const walk::WalkMotion &m = motion();
	double g = 0.0, speed = 0.6;
	for (auto _ : state) {
		walk::WalkSample s = m.sample(g, speed, 0.3);
		benchmark::DoNotOptimize(s);
		g += 0.0137;
		speed = speed > 4.0 ? 0.6 : speed + 0.011; // walks, blends and runs
	}
	state.SetItemsProcessed(state.iterations());
}

// Detector update + walk sample + root motion + placing the posture.
void BM_WalkControllerStep(benchmark::State &state)
{
	const auto &p = poses();
	const walk::WalkMotion &m = motion();
	walk::WalkDetector det;
	size_t i = 0;
	double t = 0.0, heading = 0.0;
	model::Vec3 root(0.0);
	for (auto _ : state) {
		walk::WalkStatus s = det.update(t, p[i]);
		walk::WalkSample w = m.sample(s.genericTime, std::max(s.speed, 0.5), s.turn);
		walk::RootMotion r = walk::rootMotion(heading, s.speed, s.turn, 0.01);
		root += r.displacement;
		heading += r.headingChange;
		model::Posture target = walk::placeInWorld(w.posture, root, heading);
		benchmark::DoNotOptimize(target);
		t += 0.01;
		if (++i == p.size())
			i = 0;
	}
	state.SetItemsProcessed(state.iterations());
}

void BM_WalkMotionBuild(benchmark::State &state)
{
	const auto &c = clips();
	for (auto _ : state) {
		walk::WalkMotion m(c);
		benchmark::DoNotOptimize(m);
	}
}

} // namespace

BENCHMARK(BM_WalkDetectorUpdate);
BENCHMARK(BM_WalkMotionSample);
BENCHMARK(BM_WalkControllerStep);
BENCHMARK(BM_WalkMotionBuild)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
