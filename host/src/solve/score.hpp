// solve/score.hpp - the symmetrical centre-of-rotation estimate (SCoRE,
// R. M. Ehrig, W. R. Taylor, G. N. Duda, M. O. Heller, A survey of formal
// methods for determining the centre of rotation of ball joints, J. Biomech.
// 39 (2006) 2798-2809): the point fixed in both of two rigid frames that move
// about a ball joint. Pure.
//
// For frames i with poses (R_a, t_a) and (R_b, t_b) (frame -> world), find
// c_a (in frame a) and c_b (in frame b) minimising
//   sum_i | R_a,i c_a + t_a,i - R_b,i c_b - t_b,i |^2,
// a linear least-squares problem in the six unknowns, solved in closed form.
// Neither frame needs to be still: only their relative motion matters.
// The estimate is defined only when the relative rotation spans at least two
// axes (one axis leaves the centre free along it); sigma, from the residuals
// and the normal matrix, says how well the motion pinned it down.
#pragma once

#include <optional>
#include <vector>

#include "model/rotvec.hpp"

namespace doppel::solve {

struct RigidPose {
	model::Vec3 position{0.0};
	model::Quat rotation{1.0, 0.0, 0.0, 0.0}; // frame -> world
};

struct CentreOfRotation {
	model::Vec3 inA{0.0}, inB{0.0}; // the centre in each frame
	double rms = 0.0;      // metres: RMS distance between the two mapped centres
	// Standard deviation (metres) of the centre along its worst-determined
	// direction in either frame, from the sandwich (robust) covariance of
	// the least-squares estimate. On noisy clusters the error reaches up to
	// about 3 sigma (tests/unit/host/calibration_test.cpp): users weight it
	// as 2 sigma.
	double sigma = 0.0;
	double rangeDegrees = 0.0; // relative rotation from the mean one, 90th percentile
	int frames = 0;
};

// nullopt for fewer than minFrames pose pairs, non-finite input, or a
// relative motion that leaves the centre undetermined (normal matrix
// singular).
std::optional<CentreOfRotation> scoreCentre(const std::vector<RigidPose> &a, const std::vector<RigidPose> &b,
					    int minFrames = 10);

} // namespace doppel::solve
