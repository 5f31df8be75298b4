// Walking in place, end to end as the product runs it: a performer drawn
// from a seed (fake::Take) -> virtual markers with noise and dropouts
// (fake::MarkerSynth) -> performer calibration on the first 2.5 s (idle) ->
// pose solver -> walk::WalkDetector. The detector is never told the body,
// the cadence or the style.
//
// Tuning and held-out data: the thresholds in walk::DetectorOptions were
// chosen on takes of seeds 1 - 8 (kTuneSeeds). These tests run on seeds
// 101 - 112 (kHeldOutSeeds), which were not looked at while tuning; the
// no-false-start test uses its own seeds 201 - 210. Set DOPPEL_WALK_REPORT=1
// to print the figures of every take.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "fake/marker_synth.hpp"
#include "fake/takes.hpp"
#include "io/marker_set_file.hpp"
#include "solve/performer_calibration.hpp"
#include "solve/pose_solver.hpp"
#include "walk/walk_detector.hpp"

using namespace doppel;

namespace {

constexpr double kFps = 100.0;
const std::vector<uint64_t> kHeldOutSeeds = {101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112};

bool report() { return std::getenv("DOPPEL_WALK_REPORT") != nullptr; }

std::vector<uint64_t> seeds()
{
	// DOPPEL_WALK_SEEDS=1-8 runs the tuning seeds instead.
	const char *s = std::getenv("DOPPEL_WALK_SEEDS");
	if (!s)
		return kHeldOutSeeds;
	unsigned a = 0, b = 0;
	if (std::sscanf(s, "%u-%u", &a, &b) != 2 || b < a)
		return kHeldOutSeeds;
	std::vector<uint64_t> out;
	for (unsigned k = a; k <= b; ++k)
		out.push_back(k);
	return out;
}

struct Frame {
	double t;
	walk::WalkStatus status;
};

// The take through markers, calibration, solver and detector.
std::vector<Frame> run(const fake::Take &take, uint64_t seed, std::vector<std::array<double, 2>> blackouts = {},
		       walk::WalkDetector *detectorOut = nullptr)
{
	static const solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	fake::SynthOptions so;
	so.noiseMm = take.style().noiseMm;
	so.dropout = 0.01;
	so.occlusionRate = 0.05;
	so.seed = seed;
	so.blackouts = std::move(blackouts);
	fake::MarkerSynth synth(ms, so);
	const int n = static_cast<int>(take.duration() * kFps);
	std::vector<solve::MarkerFrame> frames;
	frames.reserve(n);
	for (int i = 0; i < n; ++i) {
		double t = i / kFps;
		frames.push_back(synth.frame(model::forwardKinematics(take.skeleton(), take.posture(t)), i, t));
	}
	std::vector<solve::MarkerFrame> calib(frames.begin(), frames.begin() + static_cast<int>(2.5 * kFps));
	solve::PoseSolver solver(solve::calibratePerformer(calib, ms));
	walk::WalkDetector local;
	walk::WalkDetector &det = detectorOut ? *detectorOut : local;
	std::vector<Frame> out;
	out.reserve(n);
	for (const auto &f : frames) {
		solve::SolveResult r = solver.solve(f);
		if (!r.valid)
			continue;
		out.push_back({f.t, det.update(f.t, r.pose, &r.confidence)});
	}
	return out;
}

struct WalkFigures {
	int starts = 0, stops = 0;
	int earlyStarts = 0;      // before the gesture
	int stopsInside = 0;      // stops while the gesture goes on
	double startLatency = 1e9; // first start - gesture start
	double stopLatency = 1e9;  // first stop after the gesture end - gesture end
	double speed = 0.0;        // mean over the gesture's last 3 s
	double turn = 0.0;         // mean over the gesture's last 3 s
	double cadence = 0.0;
};

WalkFigures measure(const std::vector<Frame> &frames, const fake::Take::Gesture &g)
{
	WalkFigures w;
	bool started = false;
	double sumSpeed = 0, sumTurn = 0, sumCad = 0;
	int count = 0;
	for (const Frame &f : frames) {
		if (f.status.started) {
			++w.starts;
			if (f.t < g.start)
				++w.earlyStarts;
			else if (!started)
				w.startLatency = f.t - g.start;
			started = true;
		}
		if (f.status.stopped) {
			++w.stops;
			if (f.t >= g.start && f.t < g.end)
				++w.stopsInside;
			if (f.t >= g.end && w.stopLatency > 1e8)
				w.stopLatency = f.t - g.end;
		}
		if (f.t >= g.end - 3.0 && f.t < g.end) {
			sumSpeed += f.status.speed;
			sumTurn += f.status.turn;
			sumCad += f.status.cadence;
			++count;
		}
	}
	if (count) {
		w.speed = sumSpeed / count;
		w.turn = sumTurn / count;
		w.cadence = sumCad / count;
	}
	return w;
}

void print(const char *what, uint64_t seed, const fake::Take &take, const WalkFigures &w)
{
	if (!report())
		return;
	const auto &st = take.style();
	std::printf("%-10s seed %3llu  H %.2f lift %.3f duty %.2f arm %.3f lag %+.2f noise %.1f | starts %d (early %d) "
		    "start +%.2f s  stop +%.2f s  stops inside %d  cadence %.2f  speed %.2f  turn %+.2f\n",
		    what, static_cast<unsigned long long>(seed), st.body.stature, st.lift, st.duty, st.armSwing,
		    st.armLag, st.noiseMm, w.starts, w.earlyStarts, w.startLatency, w.stopLatency, w.stopsInside,
		    w.cadence, w.speed, w.turn);
}

const char *takeFor(double cadence)
{
	return cadence < 1.2 ? "walk-1hz" : cadence < 1.7 ? "walk-1.5hz" : cadence < 2.5 ? "walk-2hz" : "walk-3hz";
}

} // namespace

// legend: cadence (steps/s) of the take; each held-out seed draws its own
// body, lift, duty, arm swing, lag, jitter and noise.
TEST(WalkAcceptance, StartsStopsAndSpeedRisesWithCadence)
{
	const double cadences[] = {1.0, 1.5, 2.0};
	double worstStart = 0, worstStop = 0;
	for (uint64_t seed : seeds()) {
		double speed[3];
		for (int c = 0; c < 3; ++c) {
			fake::Take take = *fake::namedTake(takeFor(cadences[c]), seed);
			ASSERT_EQ(take.walks().size(), 1u);
			const auto &g = take.walks()[0];
			WalkFigures w = measure(run(take, seed), g);
			print(takeFor(cadences[c]), seed, take, w);
			SCOPED_TRACE(testing::Message() << "seed " << seed << " cadence " << cadences[c]);
			EXPECT_EQ(w.starts, 1);
			EXPECT_EQ(w.earlyStarts, 0);
			EXPECT_LE(w.startLatency, 0.5);
			EXPECT_EQ(w.stopsInside, 0);
			EXPECT_LE(w.stopLatency, 0.6);
			EXPECT_NEAR(w.cadence, cadences[c], 0.15 * cadences[c]);
			speed[c] = w.speed;
			worstStart = std::max(worstStart, w.startLatency);
			worstStop = std::max(worstStop, w.stopLatency);
		}
		EXPECT_LT(speed[0] + 0.2, speed[1]) << "seed " << seed;
		EXPECT_LT(speed[1] + 0.2, speed[2]) << "seed " << seed;
	}
	if (report())
		std::printf("worst start latency %.2f s, worst stop latency %.2f s\n", worstStart, worstStop);
}
