// solve/performer_calibration.hpp - estimate a performer's bone lengths from
// a few seconds of live marker frames in any standing or moving pose (no
// T-pose needed).
//
// What is measured, and how (the body shape is the prior's, by default the
// CMU mean of model/body_shape.hpp):
//  - spine: the chest origin in the pelvis frame and the head origin in the
//    chest frame, averaged over the window (both come straight from the
//    cluster poses and the marker set's nominal cluster offsets);
//  - stature: the head origin's height above the flat feet while standing
//    (from the head cluster pose) over the body shape's (neckAboveAnkle);
//    if the window never shows the performer upright, the trunk's length
//    (pelvis to chest to head origins) over the body shape's, or the prior's
//    stature without a head cluster. Stature scales the body shape where no
//    marker measures: the shoulder joint centres (placed from the measured
//    head origin, the landmark nearest to them), the hip joint centres, the
//    limb splits and the toes;
//  - leg length (hip to ankle): the longest hip-to-ankle distance seen while
//    the foot is flat on the floor (legs are near straight then in standing
//    and walking), plus legBentCorrection, but never shorter than the body
//    shape's leg for a stature measured upright or from the trunk (a knee
//    that stays bent, running, in a boxing stance or lying curled up, only
//    makes the distance short); with the published body shape the
//    hip joint centre follows from the leg length (Hara et al. 2016
//    regression), so the two are iterated;
//  - shoulder joint centres and arm lengths, when the window shows a
//    straight-arm range of motion (arm circles out to the sides, about
//    30 degrees around the horizontal; doppel-fake --performer arms): a
//    sphere fit to the straight-arm hand positions in the chest frame
//    (solve/shoulder_fit.hpp). A walking swing (one arc) does not qualify;
//  - otherwise arm length (shoulder to wrist): the body shape's arm/stature ratio, or
//    the longest shoulder-to-wrist distance seen when that shows a
//    near-straight arm (straightArmReach), at most 4.5 % below the prior
//    (shortestArmOfPrior).
// Nothing is fitted to the motion clips the tests use: the CMU mean body
// shape is averaged over other subjects (data/skeletons/cmu/README.md).
// Marker offsets are taken from the marker set as given.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "model/anthropometry.hpp"
#include "model/human_model.hpp"
#include "solve/marker_frame.hpp"
#include "solve/pose_solver.hpp"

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
	std::string summary() const;     // one line
};

// Returns the performer model; throws std::invalid_argument when fewer than
// 10 frames show the pelvis and chest clusters (calibration impossible).
PerformerModel calibratePerformer(const std::vector<MarkerFrame> &frames, const MarkerSet &set,
				  const CalibrationOptions &options = {},
				  CalibrationReport *report = nullptr);

} // namespace doppel::solve
