// control/balance.hpp - balance state of a character (Oshita 2006 section
// 5.1-5.2, after Hof et al. 2005): the extrapolated centre of mass (XcoM,
// eq. 4), the extrapolated end effectors (XEE), the support polygon and the
// reaction database's index key.
//
// XcoM = p_CoM + sqrt(l / g) v_CoM, l = the character's leg length
// (legLength()), g = 9.81 m/s^2. XEE applies eq. 4 to an end effector's
// position relative to the root of its limb.
//
// Key layout (17 numbers, the "balance key"; the paper's 15 are XcoM + four
// limbs, but its eq. 5 sums over "hands, feet and head", so the head is
// included here). All in the heading frame: origin on the floor, x = the
// character's left, y = world up, z = the character's front (the pelvis
// +Z axis projected on the floor; its +X when the pelvis faces straight up
// or down).
//   [0..1]   XcoM relative to the midpoint of the ankles, on the floor (x, z);
//            in a reaction's key (reactionKey(), used by the reaction
//            database and the coordinator alike) minus where the CoM itself
//            stood relative to them at the impact (comKey of that moment):
//            the shift the impact caused, so bodies that stand with their
//            weight further forward or back compare. The XcoM height is
//            left out: a falling clip's key already has the CoM dropping,
//            which an avatar searched right after its impact cannot show;
//   [2..4]   XEE of the left wrist relative to the left shoulder;
//   [5..7]   XEE of the right wrist relative to the right shoulder;
//   [8..10]  XEE of the left ankle relative to the left hip;
//   [11..13] XEE of the right ankle relative to the right hip;
//   [14..16] XEE of the top of the head relative to the pelvis origin.
// Every entry is divided by the leg length l, so that keys of bodies of
// different sizes compare (the XcoM then reads p / l + v / sqrt(g l)).
// Velocities are finite differences between consecutive updates of a
// BalanceTracker, so clip keys and the avatar's live keys are computed the
// same way.
//
// Support polygon: the convex hull (on the floor, x-z) of the ground-contact
// faces: every collision capsule end whose sphere reaches below
// contactHeight adds its disc's footprint (4 points at its radius); each
// foot also has a heel, 40 % of its ankle-to-toe length behind the ankle
// (the foot capsule starts at the ankle joint, the sole does not). The
// balance is lost when the XcoM leaves the polygon (or there is none).
#pragma once

#include <array>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::control {

using model::Vec3;

constexpr int kKeySize = 17;
using BalanceKey = std::array<float, kKeySize>;
constexpr double kGravity = 9.81;

struct Point2 {
	double x = 0.0, z = 0.0;
};

// Hip joint height above the soles in the neutral posture (metres).
double legLength(const model::Skeleton &skel);

// Heading (yaw, radians about +Y; 0 = facing +Z) of a pelvis orientation.
double headingOf(const model::Quat &pelvis);

// World vector -> heading frame (x left, y up, z front) of a character
// whose heading is @heading.
Vec3 toHeadingFrame(double heading, const Vec3 &v);

// Convex hull (counter-clockwise, seen from above, no repeated points) of a
// point set; fewer than 3 distinct points give what is left.
std::vector<Point2> convexHull(std::vector<Point2> points);
// Point inside (or on) a convex polygon from convexHull(); false if it has
// fewer than 3 corners.
bool insideConvex(const std::vector<Point2> &hull, Point2 p);
// How far @p lies outside a convex polygon from convexHull(): 0 inside or
// on it, else the distance to its nearest edge (to the segment or the point
// that a degenerate one is); infinity for an empty one (no support at all).
double outsideDistance(const std::vector<Point2> &hull, Point2 p);
// Support polygon of a posed body (see the header comment).
std::vector<Point2> supportPolygon(const model::Skeleton &skel, const model::Pose &pose,
				   double contactHeight = 0.05);

struct BalanceState {
	Vec3 com{0.0}, comVelocity{0.0}, xcom{0.0}; // world
	std::vector<Point2> support;
	bool inside = false;
	BalanceKey key{};
	double heading = 0.0;
	// |horizontal XcoM relative to the ankles' midpoint|: the "balance
	// value" that the search keeps the largest of.
	double magnitude = 0.0;
	// The CoM relative to the ankles' midpoint on the floor (x, z), in the
	// key's units.
	std::array<float, 2> comKey{};
};

// The search and index key of @now for a reaction to an impact whose
// balance state (just before it) was @atImpact: now.key minus
// atImpact.comKey in [0..1] (see the header comment). The reaction
// database and the coordinator both call it.
BalanceKey reactionKey(const BalanceState &now, const BalanceState &atImpact);

// Balance of a character over time (one update per step or clip frame).
class BalanceTracker {
public:
	explicit BalanceTracker(const model::Skeleton &skel, double contactHeight = 0.05);
	// The first update (or the first after reset) has zero velocities.
	const BalanceState &update(const model::Pose &pose, double dt);
	void reset() { have_ = false; }
	const BalanceState &state() const { return state_; }
	double legLength() const { return leg_; }

private:
	model::Skeleton skel_;
	double contactHeight_;
	double leg_, tc_; // leg length, sqrt(l / g)
	bool have_ = false;
	Vec3 prevCom_{0.0};
	std::array<Vec3, 5> prevRel_{}; // end effectors in the heading frame
	BalanceState state_;
};

// Eq. 5: E = w_xcom |XcoM_i - XcoM| + sum_j w_j |XEE_i,j - XEE_j|.
float keyDistance(const BalanceKey &a, const BalanceKey &b, float wXcom = 5.0f, float wJ = 1.0f);

} // namespace doppel::control
