#include "solve/two_bone_ik.hpp"

#include <algorithm>
#include <cmath>

namespace doppel::solve {

namespace {

// Rotation whose columns map the local orthonormal frame (a, b, a x b) onto
// the world frame (A, B, A x B).
Quat frameToFrame(const Vec3 &a, const Vec3 &b, const Vec3 &A, const Vec3 &B)
{
	model::Mat3 local(a, b, glm::cross(a, b));
	model::Mat3 world(A, B, glm::cross(A, B));
	return model::matrixToQuat(world * glm::transpose(local));
}

Vec3 anyPerpendicular(const Vec3 &u)
{
	Vec3 p = std::abs(u.y) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
	return glm::normalize(p - glm::dot(p, u) * u);
}

// Expected flexion (radians) of chains l1, l2 scaled by N(1, sigma^2)
// reaching for a target dist away, each clamped to its own reach.
double expectedFlex(double l1, double l2, double dist, double sigma)
{
	// Gauss-Hermite nodes and weights (physicists'), 7 points.
	static constexpr double kNode[7] = {-2.651961356835233, -1.673551628767471, -0.816287882858965, 0.0,
					    0.816287882858965,  1.673551628767471,  2.651961356835233};
	static constexpr double kWeight[7] = {0.000971781245100, 0.054515582819127, 0.425607252610128,
					      0.810264617556808, 0.425607252610128, 0.054515582819127,
					      0.000971781245100};
	double sum = 0.0, weights = 0.0;
	for (int k = 0; k < 7; ++k) {
		const double scale = std::max(0.5, 1.0 + std::sqrt(2.0) * sigma * kNode[k]);
		const double a = l1 * scale, b = l2 * scale;
		const double d = std::clamp(dist, 1e-6, a + b);
		sum += kWeight[k] * std::acos(std::clamp((d * d - a * a - b * b) / (2.0 * a * b), -1.0, 1.0));
		weights += kWeight[k];
	}
	return sum / weights;
}

} // namespace

TwoBoneResult solveTwoBone(const TwoBoneChain &c, const Vec3 &root, const Vec3 &target,
			   const Vec3 &pole)
{
	TwoBoneResult r;
	double l1 = glm::length(c.bone1), l2 = glm::length(c.bone2);
	Vec3 d = target - root;
	double dist = glm::length(d);
	Vec3 u = dist > 1e-9 ? d / dist : Vec3(0, -1, 0);
	// Reachable distances given the flexion limit.
	double minDist = std::sqrt(std::max(0.0, l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * std::cos(c.maxFlex)));
	double maxDist = l1 + l2;
	double dd = std::clamp(dist, std::max(minDist, 1e-6), maxDist);
	r.reached = std::abs(dd - dist) < 1e-9; // the target is within reach
	if (c.lengthSigma > 0.0 && l1 > 1e-9 && l2 > 1e-9) {
		// The reach of the expected flexion (see TwoBoneChain::lengthSigma).
		const double flex = std::min(expectedFlex(l1, l2, dist, c.lengthSigma), c.maxFlex);
		dd = std::clamp(std::sqrt(std::max(0.0, l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * std::cos(flex))),
				std::max(minDist, 1e-6), maxDist);
	}
	// Swivel plane: v is the unit direction from the root-target line
	// towards the middle joint.
	Vec3 v = pole - glm::dot(pole, u) * u;
	v = glm::length(v) > 1e-9 ? glm::normalize(v) : anyPerpendicular(u);
	// Law of cosines: angle at the root between the line and bone 1.
	double cosA = std::clamp((l1 * l1 + dd * dd - l2 * l2) / (2.0 * l1 * dd), -1.0, 1.0);
	double sinA = std::sqrt(std::max(0.0, 1.0 - cosA * cosA));
	Vec3 e1 = cosA * u + sinA * v;
	r.middle = root + l1 * e1;
	r.end = root + dd * u;
	double cosFlex = std::clamp((dd * dd - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0);
	r.flex = std::acos(cosFlex);
	// Hinge axis: local n = b1 x bendDir; world: the distal bone swings from
	// e1 towards -v, so the world hinge axis is e1 x (-v) direction.
	Vec3 b1 = glm::normalize(c.bone1);
	Vec3 n = glm::cross(b1, c.bendDir);
	n = glm::length(n) > 1e-9 ? glm::normalize(n) : anyPerpendicular(b1);
	Vec3 nWorld = glm::normalize(glm::cross(e1, -v));
	r.upper = frameToFrame(b1, n, e1, nWorld);
	// bone2's direction need not equal bone1's (bent rest poses); align the
	// lower segment so that its bone points from the middle joint to the end.
	Quat hinge = glm::angleAxis(r.flex, n);
	Quat lower = r.upper * hinge;
	Vec3 want = r.end - r.middle;
	if (glm::length(want) > 1e-9) {
		Vec3 have = lower * c.bone2;
		lower = model::rotationBetween(have, want) * lower;
	}
	r.lower = glm::normalize(lower);
	return r;
}

} // namespace doppel::solve
