// solve/shoulder_fit.hpp - functional shoulder joint centre: while the arm
// is straight the hand marker stays at one distance from the shoulder, so
// the straight-arm hand positions (chest frame) lie on a sphere around it.
// Used by the performer calibration when the window shows a straight-arm
// range of motion (arm circles, the optional calibration move). Pure.
#pragma once

#include <optional>
#include <vector>

#include "model/rotvec.hpp"

namespace doppel::solve {

struct SphereFit {
	model::Vec3 centre{0.0};
	double radius = 0.0;
	double rms = 0.0; // metres, radial residuals of the points used
	int points = 0;   // points used
	// Standard deviation (metres) of the centre per axis: the residuals'
	// variance times the inverse normal matrix of the geometric fit (radius
	// and centre together: on a narrow cap the centre is poorly pinned
	// along the cap's axis, traded against the radius).
	model::Vec3 centreSigma{0.0};
	double radiusSigma = 0.0;
};

// Least-squares sphere through the points (algebraic fit, then Gauss-Newton
// on the radial residuals). nullopt for fewer than 4 points or coplanar ones.
std::optional<SphereFit> fitSphere(const std::vector<model::Vec3> &points);

struct ShoulderFitOptions {
	// Straight-arm frames: hand reach at least this share of the longest,
	// measured from the fitted centre (firstPassShare from the prior's).
	double straightShare = 0.96;
	double firstPassShare = 0.90;
	// The straight-arm directions must spread at least this far (radians,
	// RMS about their mean) in the narrower of two directions: an arc in one
	// plane (a walking arm swing) does not locate the centre, and a small cap
	// only poorly (noise along its axis grows as 1 / (1 - cos a) for a cap
	// of half-angle a; 2 mm marker noise put a 25-degree cap's centre 5 cm
	// off). Big arm circles (45-60 degrees) spread about 0.6.
	double minSpread = 0.35;
	// And they must not lie in one plane (circles all of one size: a sphere
	// through a circle can be centred anywhere on its axis): RMS distance
	// from their best plane at least this (metres).
	double minDepth = 0.03;
	int minPoints = 30;
	double maxRms = 0.008;       // metres
	double maxFromPrior = 0.12;  // metres: further means the fit is wrong
};

// The options for a hip: the foot marker in the pelvis frame during
// straight-leg swings forward, back and out. Legs swing less far out than
// arms circle (abduction 20-40 deg, and the straightest samples are the
// forward-back ones: narrow spread about 0.07-0.1 rad on the routine
// performer) and the foot marker moves with the ankle (about 1 cm), so a
// narrower spread and a looser fit are accepted.
ShoulderFitOptions hipFitOptions();

// The shoulder joint centre (chest frame) from hand marker positions (chest
// frame, all frames of the window) and the prior's centre; nullopt when the
// window shows no straight-arm motion spread widely enough, or the fit is
// poor. Points well inside the sphere (a bent elbow) are dropped and the
// sphere refitted.
std::optional<SphereFit> fitShoulderCentre(const std::vector<model::Vec3> &handsInChest,
					   const model::Vec3 &priorShoulder,
					   const ShoulderFitOptions &options = {});

} // namespace doppel::solve
