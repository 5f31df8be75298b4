// Accuracy on the real CMU clips (data/motions/cmu): clip -> virtual
// booth13 markers (doppel-fake's synthesiser) -> solveSequence (what
// doppel-solve runs) -> error of the 20 segment origins against the clip's
// own joint positions. Prints a table of the figures.
//
// Two calibrations:
//   markers  - performer calibration from the first 2 s of markers only
//              (bone lengths measured where the markers allow, priors
//              elsewhere): what a booth does with a new player;
//   skeleton - bone lengths taken from the clip's own skeleton through the
//              joint map (doppel-solve --skeleton-bvh): isolates the solver.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "fake/marker_synth.hpp"
#include "io/joint_map.hpp"
#include "io/marker_set_file.hpp"
#include "solve/evaluation.hpp"
#include "solve/sequence.hpp"

using namespace doppel;

namespace {

struct Result {
	solve::ErrorStats clean, noisy;
	solve::ErrorStats cleanTrueSwivel; // elbows and knees turned to the truth's side
};

Result measure(const std::string &clipName, bool knownSkeleton)
{
	solve::MarkerSet set = io::loadMarkerSet("data/markersets/booth13.json");
	io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	std::string path = "data/motions/cmu/" + clipName + ".bvh";
	io::MappedClip clip(io::loadBvh(path), map, path);
	std::vector<solve::Origins> truth;
	for (int i = 0; i < clip.frameCount(); ++i)
		truth.push_back(clip.pose(i).position);
	Result r;
	for (int noisy = 0; noisy < 2; ++noisy) {
		fake::SynthOptions so;
		if (noisy) {
			so.noiseMm = 2.0;
			so.dropout = 0.05;
			so.seed = 12345;
		}
		// Markers at their nominal places on this body (the cap on the top
		// of its head); the solver is given the marker set alone.
		fake::MarkerSynth synth(solve::placedOnBody(set, clip.skeleton()), so);
		std::vector<solve::MarkerFrame> frames;
		for (int i = 0; i < clip.frameCount(); ++i)
			frames.push_back(synth.frame(clip.pose(i), i, i * clip.frameTime()));
		solve::SequenceOptions opt;
		if (knownSkeleton)
			opt.calibration.skeleton = clip.skeleton();
		solve::CalibrationReport rep;
		std::vector<solve::SolveResult> res = solve::solveSequence(frames, set, opt, &rep);
		if (std::getenv("DOPPEL_ACCURACY_SEGMENTS"))
			std::printf("%s %s: %s\n", clipName.c_str(), noisy ? "noisy" : "clean", rep.summary().c_str());
		std::vector<solve::Origins> solved, swivelled;
		for (size_t i = 0; i < res.size(); ++i) {
			solved.push_back(res[i].pose.position);
			swivelled.push_back(solve::withTrueSwivel(truth[i], solved.back()));
		}
		(noisy ? r.noisy : r.clean) = solve::originErrors(truth, solved);
		if (!noisy)
			r.cleanTrueSwivel = solve::originErrors(truth, swivelled);
	}
	return r;
}

// legend: clip, and the bounds (cm) this clip is held to where an acceptance
// bar (no noise: median 3, p95 6; 2 mm + 5 % dropouts: median 4) does not
// hold for it; 0 = the bar holds. The looser bounds are the measured figures
// + a small margin (rounded up to 0.5 cm after adding 0.2 cm), regression
// guards for known gaps, not targets. Both medians hold on every clip.
//  - markers p95, 09_01 (7.0), 13_18 (7.4): elbows and knees (forearm and
//    shin origins, p95 8.5-15 cm). The run's arms and the guard never
//    straighten in the first 2 s, so the arms take the body shape's length
//    (subject 9's arms are 6 % longer than the CMU mean for his stature) or,
//    boxing's left arm, a reach 18 % short, floored 4.5 % under the prior;
//    the boxing stance keeps the knees bent at every flat-foot frame, and
//    near full extension a knee moves several times the leg-length error
//    (the expected-flexion IK, TwoBoneChain::lengthSigma, halves that). The
//    shoulder joint centres, which no marker sees, keep the CMU mean body
//    shape's subject-to-subject scatter (upper arm origins 2-5 cm median).
//  - 140_03 (the complete get-up, 1024 frames) lies on the floor for its
//    first half and then stands up: lying is outside what a standing booth
//    solver assumes (level feet, knees forward of the hips): p95 11.5 cm
//    (markers), 11.5 cm (skeleton); its stature comes from the trunk length.
//    Its markers-only median (2.47 cm) is the one closest to the bar. Given
//    the true elbow and knee swivels, which no booth13 marker observes, the
//    p95 would be 6.83 cm (markers) and 4.64 cm (own skeleton): the rest is
//    mostly the right ankle, behind the single marker of a foot lying on its
//    side, placed off by the level-foot rule. (The first 545 frames alone,
//    all lying, gave p95 13.52 / 13.17 cm and 7.10 / 6.35 true swivel.)
struct Clip {
	const char *name;
	double medianMarkers, p95Markers, noisyMedianMarkers, p95Skeleton;
};
const Clip kClips[] = {
	{"16_47", 0, 0, 0, 0},         {"16_20", 0, 0, 0, 0},         {"16_27", 0, 0, 0, 0},
	{"08_04", 0, 0, 0, 0},         {"132_17", 0, 0, 0, 0},        {"09_01", 0, 7.5, 0, 0},
	{"16_36", 0, 0, 0, 0},         {"13_18", 0, 8.0, 0, 0},       {"140_03", 0, 12.0, 0, 11.5},
};

void check(bool knownSkeleton)
{
	// The last column: the no-noise p95 with each elbow and knee turned to
	// the swivel angle nearest the truth (solve::withTrueSwivel): what a
	// perfect swivel rule would give there; no booth13 marker observes it.
	std::printf("%-8s %-8s | no noise: median   p95 | 2 mm + 5%% dropouts: median   p95 | true swivel p95\n",
		    "clip", knownSkeleton ? "skeleton" : "markers");
	for (const Clip &c : kClips) {
		Result r = measure(c.name, knownSkeleton);
		std::printf("%-8s %-8s |          %6.2f %6.2f |                     %6.2f %6.2f |          %6.2f  cm\n",
			    c.name, "", r.clean.median * 100, r.clean.p95 * 100, r.noisy.median * 100,
			    r.noisy.p95 * 100, r.cleanTrueSwivel.p95 * 100);
		// DOPPEL_ACCURACY_SEGMENTS=1: per-segment clean median/p95, to see
		// which origins carry the error.
		if (std::getenv("DOPPEL_ACCURACY_SEGMENTS")) {
			for (int s = 0; s < model::kSegmentCount; ++s)
				std::printf("    %-10s %6.2f %6.2f | noisy %6.2f %6.2f\n", std::string(model::segmentName(s)).c_str(),
					    r.clean.segmentMedian[s] * 100, r.clean.segmentP95[s] * 100, r.noisy.segmentMedian[s] * 100, r.noisy.segmentP95[s] * 100);
		}
		// Acceptance: no noise median <= 3 cm, p95 <= 6 cm; noisy median <= 4 cm.
		double median = knownSkeleton ? 0 : c.medianMarkers;
		EXPECT_LE(r.clean.median * 100, median > 0 ? median : 3.0) << c.name;
		double p95 = knownSkeleton ? c.p95Skeleton : c.p95Markers;
		EXPECT_LE(r.clean.p95 * 100, p95 > 0 ? p95 : 6.0) << c.name;
		double noisyMedian = knownSkeleton ? 0 : c.noisyMedianMarkers;
		EXPECT_LE(r.noisy.median * 100, noisyMedian > 0 ? noisyMedian : 4.0) << c.name;
	}
}

} // namespace

TEST(Accuracy, CmuClipsCalibratedFromMarkers) { check(false); }
TEST(Accuracy, CmuClipsWithKnownSkeleton) { check(true); }
