// Virtual markers: determinism, noise level, dropout rate, occlusion bursts.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "fake/marker_synth.hpp"
#include "fake/scripted_performer.hpp"
#include "fake/takes.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"

using namespace doppel;

namespace {

std::vector<solve::MarkerFrame> synth(const fake::SynthOptions &so, int frames)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	fake::ScriptedPerformer perf(fake::Script::kWalk, {});
	fake::MarkerSynth s(ms, so);
	std::vector<solve::MarkerFrame> out;
	for (int i = 0; i < frames; ++i)
		out.push_back(s.frame(model::forwardKinematics(perf.skeleton(), perf.posture(i / 120.0)), i, i / 120.0));
	return out;
}

} // namespace

TEST(MarkerSynth, DeterministicForASeed)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	fake::SynthOptions so;
	so.noiseMm = 2;
	so.dropout = 0.1;
	so.occlusionRate = 0.5;
	auto hash = [&](const std::vector<solve::MarkerFrame> &fr) {
		std::string all;
		for (const auto &f : fr)
			all += io::formatMarkerLine(f, ms);
		return std::hash<std::string>{}(all);
	};
	EXPECT_EQ(hash(synth(so, 300)), hash(synth(so, 300)));
	fake::SynthOptions other = so;
	other.seed = 2;
	EXPECT_NE(hash(synth(so, 300)), hash(synth(other, 300)));
}

TEST(MarkerSynth, NoiseDropoutsAndOcclusions)
{
	const int n = 2400;
	auto clean = synth({}, n);
	// legend: option set, then the measured property
	fake::SynthOptions noisy;
	noisy.noiseMm = 2.0;
	auto withNoise = synth(noisy, n);
	double sum2 = 0.0;
	int count = 0;
	for (int i = 0; i < n; ++i) {
		ASSERT_EQ(withNoise[i].markers.size(), 13u);
		EXPECT_EQ(withNoise[i].segments.size(), 3u);
		for (size_t k = 0; k < 13; ++k) {
			model::Vec3 d = withNoise[i].markers[k].position - clean[i].markers[k].position;
			sum2 += glm::dot(d, d);
			count += 3;
		}
	}
	EXPECT_NEAR(std::sqrt(sum2 / count) * 1e3, 2.0, 0.05); // sigma per axis, mm

	fake::SynthOptions drop;
	drop.dropout = 0.05;
	auto withDrop = synth(drop, n);
	size_t seen = 0, segments = 0;
	for (const auto &f : withDrop) {
		seen += f.markers.size();
		segments += f.segments.size();
	}
	double rate = 1.0 - static_cast<double>(seen) / (13.0 * n);
	EXPECT_NEAR(rate, 0.05, 0.006);
	// A cluster pose needs all three markers: 0.95^3 of frames.
	EXPECT_NEAR(static_cast<double>(segments) / (3.0 * n), std::pow(0.95, 3), 0.02);

	fake::SynthOptions occ;
	occ.occlusionRate = 0.5; // per marker per second, 0.2 s each
	auto withOcc = synth(occ, n);
	// Occlusions come in bursts: a missing marker is usually missing next frame too.
	int missing = 0, missingNext = 0;
	for (int i = 0; i + 1 < n; ++i) {
		for (int m = 0; m < 13; ++m) {
			auto has = [&](const solve::MarkerFrame &f) {
				for (const auto &o : f.markers)
					if (o.marker == m)
						return true;
				return false;
			};
			if (!has(withOcc[i])) {
				++missing;
				missingNext += !has(withOcc[i + 1]);
			}
		}
	}
	ASSERT_GT(missing, 100);
	EXPECT_GT(static_cast<double>(missingNext) / missing, 0.9);
}

// Seeded takes (fake/takes.hpp): styles stay in their documented ranges,
// the same seed gives the same motion, and Take::walks() marks the first
// lift-off and the last landing of the true feet.
TEST(Takes, StylesSeedsAndGestureTimes)
{
	for (uint64_t seed = 1; seed <= 40; ++seed) {
		fake::Style s = fake::drawStyle(seed);
		EXPECT_GE(s.body.stature, 1.4);
		EXPECT_LE(s.body.stature, 2.0);
		EXPECT_GE(s.duty, 0.7);
		EXPECT_LE(s.duty, 0.9);
		EXPECT_GE(s.armSwing, 0.05);
		EXPECT_LE(s.armSwing, 0.15);
		EXPECT_GE(s.noiseMm, 0.5);
		EXPECT_LE(s.noiseMm, 3.0);
	}
	EXPECT_NE(fake::drawStyle(1).body.stature, fake::drawStyle(2).body.stature);
	// legend: take name, steps per second asked for
	for (auto [name, cadence] : {std::pair{"walk-1hz", 1.0}, std::pair{"walk-2hz", 2.0}}) {
		fake::Take a = *fake::namedTake(name, 9), b = *fake::namedTake(name, 9);
		ASSERT_EQ(a.walks().size(), 1u);
		const auto &g = a.walks()[0];
		EXPECT_EQ(g.cadence, cadence);
		EXPECT_EQ(a.posture(g.start + 0.3).joints[11], b.posture(g.start + 0.3).joints[11]);
		auto lowest = [&](double t) {
			model::Pose p = model::forwardKinematics(a.skeleton(), a.posture(t));
			return std::max(p.position[model::kLFoot].y, p.position[model::kRFoot].y);
		};
		const double floorY = lowest(1.0);
		EXPECT_NEAR(lowest(g.start - 0.05), floorY, 1e-3) << name;
		EXPECT_GT(lowest(g.start + 0.1), floorY + 0.005) << name;
		EXPECT_NEAR(lowest(g.end + 0.05), floorY, 1e-3) << name;
		EXPECT_GT(lowest(g.end - 0.1), floorY + 0.005) << name;
		// Steps at the cadence: the walk lasts about its step count / cadence.
		EXPECT_GT(g.end - g.start, 4.0);
	}
	EXPECT_FALSE(fake::namedTake("moonwalk", 1));
	fake::Take mixed = *fake::namedTake("mixed", 4);
	EXPECT_TRUE(mixed.walks().empty());
	EXPECT_GE(mixed.duration(), 63.0);
	fake::Take drop = *fake::namedTake("walk-dropout", 4);
	ASSERT_EQ(drop.blackouts().size(), 1u);
	EXPECT_NEAR(drop.blackouts()[0][1] - drop.blackouts()[0][0], 0.150, 1e-12);
	EXPECT_GT(drop.blackouts()[0][0], drop.walks()[0].start + 1.9);
}
