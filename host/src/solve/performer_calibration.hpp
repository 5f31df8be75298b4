// solve/performer_calibration.hpp - measure the player: bone lengths, joint
// centres and where the markers are worn, from marker frames of the booth
// calibration routine (calibration_routine.hpp), of the quick start (standing
// still only) or of any play; the more frames, the better (a
// PerformerCalibrator accepts more later: online refinement).
//
// Every estimate carries an uncertainty (one standard deviation) and its
// source: measured, prior (anthropometry or the marker set's nominal place,
// whose uncertainty is the stated placement range as a uniform spread), or
// both combined by inverse-variance weighting. Everything is first found in
// the clusters' own frames (the markers' centroid and axes), which need no
// assumption about where a cluster sits on its segment:
//  - the steps shown: solve/routine_segmenter.hpp labels each frame from its
//    motion; the report lists each step seen, how much of it, and what was
//    missed;
//  - stature: the cap's standing height above the floor (world y = 0) less
//    its height over the vertex (a cap worn on the head, MarkerSet
//    aboveVertex); for other head clusters the head origin's height over the
//    body shape's;
//  - neck (head origin): SCoRE (solve/score.hpp) of the head cluster about
//    the chest cluster over all frames (the head step turns it most), which
//    places the head cluster on the head; else the cap's nominal place on
//    the vertex for the measured stature;
//  - lumbar pivot: SCoRE of the chest cluster about the pelvis cluster,
//    reported (the model's spine has two joints; the chest origin is placed
//    from the neck and the shoulders below);
//  - shoulders: sphere fits of the hand markers in the chest cluster frame
//    during straight-arm circles (solve/shoulder_fit.hpp); the chest
//    origin follows from the measured neck and shoulders and the body shape;
//  - hips: sphere fits of the foot markers in the pelvis cluster frame during
//    the straight-leg swings (bent-leg samples rejected); standing still, the
//    ankles under the hips; the pelvis origin follows from the hips;
//  - leg length: the hip sphere's radius, the hip-to-ankle distance standing
//    still, or (play only) the longest flat-foot hip-to-ankle distance;
//    arm length: the shoulder sphere's radius or the longest straight reach;
//  - priors: the split of each limb between its two bones from published
//    anthropometry (Winter 2009: thigh 0.499 of the leg, upper arm 0.560 of
//    the arm) once the routine was seen (its standing step; routineSplits),
//    else, like the toes and the spine, from the prior's body shape (the
//    CMU mean by default, or published with prior.body = Published). Why
//    two: on the tuning bodies of the routine evaluation (CMU subjects and
//    synthetic bodies blended between both shapes) Winter's splits lowered
//    the knees' median 4.28 -> 3.63 cm and the elbows' 4.74 -> 4.22 cm,
//    while on the CMU clips calibrated from play alone (host_accuracy_test)
//    they raised the p95 by up to 0.9 cm (09_01). The hand and foot
//    markers' offsets from the wrist and ankle: the marker set's nominal
//    ones, with its placement range as their uncertainty.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "model/anthropometry.hpp"
#include "model/human_model.hpp"
#include "solve/marker_frame.hpp"
#include "solve/pose_solver.hpp"
#include "solve/routine_segmenter.hpp"

namespace doppel::solve {

struct CalibrationOptions {
	model::Proportions prior{};     // proportions assumed where nothing is measured
	// Known bone lengths (e.g. from the performer's BVH skeleton through a
	// joint map): used as they are instead of the measured and prior ones.
	// The markers then only give the feet's flat height.
	std::optional<model::Skeleton> skeleton;
	double percentile = 0.98;       // "longest" distance = this percentile
	// The knee is still a little bent while the foot is flat (about 20 deg
	// at mid-stance), so the longest flat-foot hip-ankle distance is short of
	// the leg by about 1.5 %: 2 cos(10 deg) = 1.97 for two equal bones of 1.
	double legBentCorrection = 1.015;
	// Standing relaxed the knees are still flexed 10-15 deg: the standing
	// hip-to-ankle distance is short of the leg by 0.5-1 %.
	double standingKneeCorrection = 1.0075;
	// Prior arm length (shoulder to wrist joint centres) per stature; 0 =
	// the prior body shape's upper arm + forearm (CMU mean 0.320 H,
	// Winter 0.332 H).
	double armPerH = 0.0;
	// A reach of at least this times the prior arm means the elbow came
	// within about 60 deg of straight (2 cos 30 deg = 1.73 for two equal
	// bones of 1): the longest reach then measures the arm.
	double straightArmReach = 0.87;
	// The measured arm is never shorter than this times the prior: a reach
	// short of the prior may only show a bent elbow (boxing's guard measured
	// 18 % short); 1 - the CMU arm/stature scatter (4.5 %).
	double shortestArmOfPrior = 0.955;
	// Fit the shoulder joint centres (and arm lengths) to straight-arm
	// motion when the window shows it (shoulder_fit.hpp): arm circles out to
	// the sides, the optional calibration move. Otherwise they come from the
	// body shape.
	bool fitShoulders = true;
	// Bone splits from published anthropometry once the routine's standing
	// step was seen (see above).
	bool routineSplits = true;
	// The floor is world y = 0 (DESIGN.md). When the flat feet put the
	// ankles implausibly high or low over it (a recording in another
	// frame), the floor is taken from the foot markers instead.
	double floorHeight = 0.0;
	// Frames kept by a PerformerCalibrator; beyond, every other one is
	// dropped (the oldest first thinned), so memory stays bounded.
	int maxFrames = 12000;
};

enum class EstimateSource { Measured, Prior, Combined };
const char *sourceName(EstimateSource s); // "measured", "prior", "combined"

struct Estimate {
	double value = 0.0;
	double sigma = 0.0; // one standard deviation, same unit
	EstimateSource source = EstimateSource::Prior;
};

struct PointEstimate {
	Vec3 value{0.0};
	Vec3 sigma{0.0}; // per axis of the frame it is given in
	EstimateSource source = EstimateSource::Prior;
};

// How a routine step went.
struct StepReport {
	RoutineStep step = RoutineStep::StandStill;
	bool seen = false;     // at least 0.5 s of frames showed its motion
	bool complete = false; // enough of it to measure what it is for
	bool used = false;     // its measurement entered the calibration
	double seconds = 0.0;
	double range = 0.0;    // StepSeen::range
	std::string note;      // what was missing, when not complete or not used
};

struct CalibrationReport {
	int framesUsed = 0;
	double scale = 1.0;              // stature / prior stature (clamped 0.6-1.5)
	double stature = 0.0;            // metres, = scale * prior stature
	bool statureMeasured = false;    // false: never upright, then
	bool statureFromTrunk = false;   // from the trunk's length, or the prior's
	double legLength[2] = {0, 0};    // thigh + shin, metres
	double armLength[2] = {0, 0};    // upper arm + forearm, metres
	bool shoulderFitted[2] = {false, false}; // from straight-arm motion
	double shoulderFitRms[2] = {0, 0};       // metres
	bool quickStart = false;         // only standing still was seen

	Estimate statureEstimate;        // metres
	Estimate upperArm[2], forearm[2], thigh[2], shin[2]; // metres, 0 = left
	// Joint centres in the cluster frames (the markers' centroid and axes):
	// neck in the head and chest clusters, lumbar pivot in the chest and
	// pelvis clusters, shoulders in the chest cluster, hips in the pelvis
	// cluster.
	PointEstimate neckInHead, neckInChest, lumbarInChest, lumbarInPelvis;
	PointEstimate shoulder[2], hip[2];
	bool neckMeasured = false, lumbarMeasured = false;
	double neckRangeDegrees = 0.0, lumbarRangeDegrees = 0.0;
	// Marker placement: each cluster's origin and each single marker's
	// offset in its segment frame (MarkerSet order), as the solver uses them.
	std::vector<std::string> clusterNames, markerLabels;
	std::vector<PointEstimate> clusterOrigin, markerOffset;
	std::array<StepReport, kRoutineStepCount> steps{};
	std::string summary() const;     // one line
	std::vector<std::string> missed() const; // steps missed or partial, with notes
};

// Accepts frames at any time (the routine, then play) and calibrates on all
// of them kept so far.
class PerformerCalibrator {
public:
	explicit PerformerCalibrator(MarkerSet set, CalibrationOptions options = {});
	void add(const MarkerFrame &frame);
	void add(const std::vector<MarkerFrame> &frames);
	int frames() const { return static_cast<int>(frames_.size()); }
	// Throws std::invalid_argument as calibratePerformer.
	PerformerModel calibrate(CalibrationReport *report = nullptr) const;

private:
	MarkerSet set_;
	CalibrationOptions options_;
	std::vector<CalibrationFrame> frames_;
	int thin_ = 1, skipped_ = 0; // keep one frame in thin_
};

// One frame as the calibration sees it (raw cluster frames, single markers).
CalibrationFrame calibrationFrame(const MarkerFrame &frame, const MarkerSet &set);

// Returns the performer model; throws std::invalid_argument when fewer than
// 10 frames show the pelvis and chest clusters (calibration impossible).
PerformerModel calibrateFrames(const std::vector<CalibrationFrame> &frames, const MarkerSet &set,
				  const CalibrationOptions &options = {}, CalibrationReport *report = nullptr);
PerformerModel calibratePerformer(const std::vector<MarkerFrame> &frames, const MarkerSet &set,
				  const CalibrationOptions &options = {},
				  CalibrationReport *report = nullptr);

} // namespace doppel::solve
