// model/human_model.hpp - the 20-segment, 19-joint human model (DESIGN.md,
// Oshita 2006 section 3.1): skeleton, posture, forward kinematics, centre of
// mass and collision capsules.
//
// Frames. Every segment frame has its origin at the segment's proximal joint.
// In the neutral posture (all rotation vectors zero) every segment frame is
// aligned with the world: +X = the performer's left, +Y up, +Z forward, arms
// straight out sideways (T-pose), legs straight down. Joint i (0..18) connects
// segment i + 1 to its parent; its rotation vector is expressed in the parent's
// frame. Units: metres, radians.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "model/rotvec.hpp"

namespace doppel::model {

constexpr int kSegmentCount = 20;
constexpr int kJointCount = 19;

// Segment ids. The order is the "human_segments" list of the marker-set file.
enum Segment : int {
	kPelvis = 0, kAbdomen, kChest, kHead,
	kLClavicle, kLUpperArm, kLForearm, kLHand,
	kRClavicle, kRUpperArm, kRForearm, kRHand,
	kLThigh, kLShin, kLFoot, kLToe,
	kRThigh, kRShin, kRFoot, kRToe,
};

// "pelvis", "abdomen", ... (the contract names).
std::string_view segmentName(int segment);
// Inverse of segmentName(); nullopt for an unknown name.
std::optional<int> segmentFromName(std::string_view name);
// Parent segment, or -1 for the pelvis.
int segmentParent(int segment);
// Joint index that moves a segment relative to its parent (segment - 1).
inline int jointOfSegment(int segment) { return segment - 1; }
// The right side's counterpart of a left-side vector in the model frames
// (+X is the performer's left), and back.
inline Vec3 mirrorX(const Vec3 &v) { return Vec3(-v.x, v.y, v.z); }

// Posture M = {p_root, q_root, q_0 .. q_18}. Velocities use the same type
// (linear velocity of the root, angular velocities as rotation-vector rates).
struct Posture {
	Vec3 rootPosition{0.0};
	Vec3 rootRotation{0.0};              // world frame
	std::array<Vec3, kJointCount> joints{}; // each in its parent segment's frame
};

// Velocity between two postures dt apart, in the same representation: root
// linear velocity (world), and for the root and every joint the angular
// velocity as a rotation-vector rate in the parent's frame (world for the
// root): w = log(R_b * R_a^T) / dt, the short way round.
Posture postureVelocity(const Posture &a, const Posture &b, double dt);
// Advance a posture by a velocity for dt (inverse of postureVelocity).
Posture integratePosture(const Posture &m, const Posture &velocity, double dt);

// Body dimensions. offset[s] is segment s's origin in its parent's frame
// (neutral posture); offset[kPelvis] is unused. tip[s] is the distal end of
// segment s in its own frame: the child's origin for chain segments, the
// end point (top of head, finger tip, toe tip) for leaves.
struct Skeleton {
	std::array<Vec3, kSegmentCount> offset{};
	std::array<Vec3, kSegmentCount> tip{};
	double mass = 70.0; // kg, whole body
};

// Which body shape (model/body_shape.hpp) the proportions scale.
enum class BodyModel {
	CmuMean,   // mean of the CMU motion-capture subjects' skeletons (default)
	Published, // published anthropometry (Winter, de Leva, Hara)
};

// A generic adult of the given stature (metres; sane range 1.0 .. 2.3): a
// body shape (by default the CMU mean of model/body_shape.hpp, or the
// published proportions of model/anthropometry.hpp) scaled to the stature.
// Used as the prior for performer calibration and by the scripted
// performers. Optional per-part scales change the proportions.
struct Proportions {
	double stature = 1.70;
	double armScale = 1.0;   // upper arm, forearm, hand
	double legScale = 1.0;   // thigh, shin
	double torsoScale = 1.0; // spine and head
	double widthScale = 1.0; // shoulder and hip width
	double mass = 70.0;
	BodyModel body = BodyModel::CmuMean;
};
Skeleton makeSkeleton(const Proportions &p);

// World transforms of all segments.
struct Pose {
	std::array<Vec3, kSegmentCount> position; // segment origins, world
	std::array<Quat, kSegmentCount> rotation; // segment frame -> world
};

// Forward kinematics.
Pose forwardKinematics(const Skeleton &skel, const Posture &m);
// Inverse of the rotation part of forwardKinematics(): the posture whose
// segment rotations are pose.rotation and whose root is pose.position[pelvis].
// Segment positions other than the root are not used.
Posture postureFromPose(const Pose &pose);

// Centre of mass (world) of a posed skeleton. Mass fractions and centre
// positions along each segment follow de Leva (1996), "Adjustments to
// Zatsiorsky-Seluyanov's segment inertia parameters", J. Biomech. 29(9),
// table 4 (male); the trunk is split upper/middle/lower into chest, abdomen
// and pelvis; clavicles carry no mass; the foot's mass includes the toes.
Vec3 centreOfMass(const Skeleton &skel, const Pose &pose);
// Mass fraction of a segment (sums to 1 over all segments).
double massFraction(int segment);

// Collision capsule in world coordinates: the segment from a to b, swept by
// a sphere of radius r.
struct Capsule {
	Vec3 a, b;
	double radius;
};
// One capsule per segment, from origin to tip, radius proportional to the
// stature implied by the skeleton (pelvis-to-head height).
std::array<Capsule, kSegmentCount> collisionCapsules(const Skeleton &skel, const Pose &pose);

} // namespace doppel::model
