// Avatar-control benchmarks (budgets in DESIGN.md): one controller step of
// the avatar plus the opponent (<= 100 us), walking and standing, and the
// reaction search (eq. 5) over 1,000 clips (<= 20 us). Clips are read and
// the input postures made before timing starts.
#include <benchmark/benchmark.h>

#include <random>

#include "control/coordinator.hpp"
#include "control/library_files.hpp"
#include "control/opponent.hpp"
#include "control/reaction_db.hpp"
#include "fake/scripted_performer.hpp"

using namespace doppel;
using namespace doppel::control;

namespace {

const std::string kData = DOPPEL_DATA_DIR;

struct Fixture {
	MotionLibrary lib;
	MotionClip boxing;
	std::unique_ptr<walk::WalkMotion> opponentWalk;
	std::vector<Posture> punches, walking;
};

Fixture &fixture()
{
	static Fixture *f = [] {
		auto *x = new Fixture;
		const std::string map = kData + "/jointmaps/cmu.json";
		x->boxing = loadMappedClip(kData + "/motions/cmu/13_18.bvh", map);
		x->lib.setStandUp(loadMappedClip(kData + "/motions/cmu/140_03.bvh", map));
		x->opponentWalk = loadWalkMotion(kData + "/motions/cmu", map, x->boxing.skeleton);
		fake::ScriptedPerformer perf(fake::Script::kPunches, {});
		x->lib.walk = loadWalkMotion(kData + "/motions/cmu", map, perf.skeleton());
		fake::ScriptedPerformer walker(fake::Script::kWalk, {});
		for (int i = 0; i < 1000; ++i) {
			x->punches.push_back(perf.posture(i * 0.01));
			x->walking.push_back(walker.posture(i * 0.01));
		}
		return x;
	}();
	return *f;
}

void controllerStep(benchmark::State &state, bool walking)
{
	Fixture &f = fixture();
	const std::vector<Posture> &input = walking ? f.walking : f.punches;
	fake::ScriptedPerformer perf(fake::Script::kPunches, {});
	AvatarController avatar(perf.skeleton(), f.lib);
	Opponent opponent(f.boxing, f.boxing.skeleton, {}, f.opponentWalk.get());
	Target t;
	t.posture = input[0];
	avatar.reset(0.0, t);
	size_t i = 1;
	int walkingSteps = 0;
	for (auto _ : state) {
		Target in;
		in.posture = input[i % input.size()];
		in.velocity = model::postureVelocity(input[(i - 1) % input.size()], in.posture, 0.01);
		const AvatarStatus &s = avatar.step(in);
		auto hit = opponent.step(s.t, avatar.dt(), avatar.skeleton(), s.pose);
		if (hit)
			avatar.impact(*hit);
		walkingSteps += s.walking ? 1 : 0;
		benchmark::DoNotOptimize(s.pose);
		++i;
		if (i % input.size() == 0) { // start over so the walk keeps starting the same way
			state.PauseTiming();
			avatar.reset(0.0, t);
			i = 1;
			state.ResumeTiming();
		}
	}
	state.counters["walking_share"] = static_cast<double>(walkingSteps) / static_cast<double>(state.iterations());
}

void BM_ControllerStepPunches(benchmark::State &state) { controllerStep(state, false); }
void BM_ControllerStepWalking(benchmark::State &state) { controllerStep(state, true); }
BENCHMARK(BM_ControllerStepPunches)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ControllerStepWalking)->Unit(benchmark::kMicrosecond);

// 1,000 keys: balance states of CMU clips (boxing, walk, run, get-up) at
// many times, with seeded noise, queried with other perturbed states.
void BM_ReactionSearch(benchmark::State &state)
{
	const std::string map = kData + "/jointmaps/cmu.json";
	std::vector<BalanceKey> keys;
	for (const char *name : {"13_18", "16_47", "09_01", "140_03"}) {
		auto bal = clipBalance(loadMappedClip(kData + "/motions/cmu/" + std::string(name) + ".bvh", map));
		for (size_t i = 3; i < bal.size(); i += 2)
			keys.push_back(bal[i].key);
	}
	std::mt19937_64 rng(3);
	std::normal_distribution<float> n(0.0f, 0.05f);
	ReactionIndex idx;
	const size_t clips = static_cast<size_t>(state.range(0));
	for (size_t i = 0; i < clips; ++i) {
		BalanceKey k = keys[i % keys.size()];
		for (float &v : k)
			v += n(rng);
		idx.add(k);
	}
	std::vector<BalanceKey> queries;
	for (int q = 0; q < 64; ++q) {
		BalanceKey k = keys[rng() % keys.size()];
		for (float &v : k)
			v += n(rng);
		queries.push_back(k);
	}
	size_t q = 0;
	for (auto _ : state)
		benchmark::DoNotOptimize(idx.nearest(queries[q++ % queries.size()]));
}
BENCHMARK(BM_ReactionSearch)->Arg(48)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

} // namespace

BENCHMARK_MAIN();
