// Collision benchmarks: two full characters (20 x 20 capsules), contact
// detection and the Moore & Wilhelms response, as the controller runs them
// once per step. The poses are varied (seeded random joint angles about a
// fighting stance) and precomputed before timing; each iteration takes the
// next pair.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "physics/collision.hpp"

using namespace doppel;

namespace {

struct Pair {
	physics::CharacterState a, b;
	physics::Capsules capsA, capsB;
};

// @gap: distance between the two pelvises (m); 0.45 m overlaps arms and
// trunks, 3 m touches nothing.
const std::vector<Pair> &pairs(double gap)
{
	static model::Skeleton sa = model::makeSkeleton({1.78, 1.0, 1.0, 1.0, 1.0, 80.0});
	static model::Skeleton sb = model::makeSkeleton({1.65, 1.0, 1.0, 1.0, 1.0, 60.0});
	static std::vector<Pair> near, far;
	std::vector<Pair> &out = gap < 1.0 ? near : far;
	if (!out.empty())
		return out;
	std::mt19937 rng(3);
	std::normal_distribution<double> n(0.0, 0.35);
	auto posture = [&](double z, double yaw) {
		model::Posture m;
		m.rootPosition = model::Vec3(0.0, 1.0, z);
		m.rootRotation = model::Vec3(0.0, yaw, 0.0);
		for (auto &j : m.joints)
			j = model::Vec3(n(rng), n(rng), n(rng));
		m.joints[model::jointOfSegment(model::kLUpperArm)] += model::Vec3(0, -0.8, -0.8);
		m.joints[model::jointOfSegment(model::kRUpperArm)] += model::Vec3(0, 0.8, 0.8);
		return m;
	};
	for (int i = 0; i < 256; ++i) {
		model::Posture ma = posture(0.0, 0.0), mb = posture(gap, M_PI);
		model::Posture mbPrev = mb;
		mbPrev.rootPosition.z += 0.03; // B moving towards A at 3 m/s
		Pair p;
		model::Pose pa = model::forwardKinematics(sa, ma);
		p.a = physics::characterState(sa, pa, pa, 0.01);
		p.b = physics::characterState(sb, model::forwardKinematics(sb, mbPrev), model::forwardKinematics(sb, mb),
					      0.01);
		p.capsA = model::collisionCapsules(sa, p.a.pose);
		p.capsB = model::collisionCapsules(sb, p.b.pose);
		out.push_back(p);
	}
	return out;
}

void BM_DetectContacts(benchmark::State &state)
{
	const auto &ps = pairs(state.range(0) / 100.0);
	std::vector<physics::Contact> contacts;
	size_t i = 0, total = 0;
	for (auto _ : state) {
		const Pair &p = ps[i++ % ps.size()];
		physics::detectContacts(p.capsA, p.capsB, contacts);
		total += contacts.size();
		benchmark::DoNotOptimize(contacts.data());
	}
	state.counters["contacts"] = benchmark::Counter(static_cast<double>(total) / state.iterations());
}
BENCHMARK(BM_DetectContacts)->Arg(45)->Arg(300);

// Capsules from the poses, detection, the deepest approaching contact's
// effective bodies and impulse: the whole per-step cost.
void BM_Collide(benchmark::State &state)
{
	const auto &ps = pairs(state.range(0) / 100.0);
	std::vector<physics::Contact> scratch;
	size_t i = 0, hits = 0;
	for (auto _ : state) {
		const Pair &p = ps[i++ % ps.size()];
		auto c = physics::collide(p.a, p.b, scratch);
		hits += c.has_value();
		benchmark::DoNotOptimize(c);
	}
	state.counters["hit_rate"] = benchmark::Counter(static_cast<double>(hits) / state.iterations());
}
BENCHMARK(BM_Collide)->Arg(45)->Arg(300);

} // namespace

BENCHMARK_MAIN();
