// solve/two_bone_ik.hpp - analytic two-bone inverse kinematics (arm, leg)
// with an explicit swivel (pole) direction. Pure functions.
#pragma once

#include "model/rotvec.hpp"

namespace doppel::solve {

using model::Quat;
using model::Vec3;

struct TwoBoneChain {
	Vec3 bone1;      // middle joint in segment-1 frame (shoulder -> elbow)
	Vec3 bone2;      // end joint in segment-2 frame (elbow -> wrist)
	Vec3 bendDir;    // direction (segment-1 frame) the distal bone swings to
	                 // when the middle joint flexes: +Z (forward) for elbows,
	                 // -Z for knees
	double maxFlex;  // joint limit of the middle joint, radians (0 .. pi)
	// Relative uncertainty (one sigma) of the chain's reach against the
	// root-target distance: the bone lengths as calibrated and the target
	// estimated behind a marker. 0 = exact IK. Otherwise the middle joint
	// flexes by the expected flexion over chains scaled by N(1, sigma^2)
	// (7-point Gauss-Hermite), and the end lands on the root-target line at
	// the reach of that flexion. Near full extension, where flexion is most
	// sensitive to the reach, an exact solve bends a straight knee for a leg
	// measured 2 cm long and straightens a bent one for a leg measured short;
	// the expected flexion halves such errors at the price of an end point a
	// little off the target there.
	double lengthSigma = 0.0;
};

struct TwoBoneResult {
	Quat upper;      // world rotation of segment 1
	Quat lower;      // world rotation of segment 2
	double flex;     // middle-joint flexion, radians, in [0, maxFlex]
	Vec3 middle;     // world position of the middle joint
	Vec3 end;        // reached end position (== target when reachable)
	bool reached;    // false when the target was out of reach and clamped (with
	                 // lengthSigma the end may be off a target within reach)
};

// Place segment 1 at root (world) so that the end of the chain lands on
// target. The plane of the chain contains root, target and the pole
// direction (world): the middle joint goes to the pole's side of the
// root-target line (the swivel). The middle joint is a hinge about
// bone1 x bendDir. Out-of-reach targets are approached along the line.
// With lengthSigma > 0 see TwoBoneChain::lengthSigma.
TwoBoneResult solveTwoBone(const TwoBoneChain &chain, const Vec3 &root, const Vec3 &target,
			   const Vec3 &pole);

} // namespace doppel::solve
