// solve/pose_solver.hpp - marker frame -> full posture, analytically, after
// Oshita 2006 section 3.2:
//   root from the pelvis cluster; spine (abdomen, chest) from the chest
//   cluster; head from the head cluster; arms by two-bone IK from the
//   shoulder (carried by the chest) to the wrist behind the hand marker,
//   with the swivel (where the elbow points) carried by the arm's direction
//   in the chest frame (Swivel) and the hand orientation estimated from the
//   elbow angle; legs by two-bone IK from the hip to the ankle behind the
//   foot marker, the knee's swivel carried the same way in the pelvis frame,
//   feet kept level.
// Joint limits are applied. Missing inputs are predicted (constant velocity
// for markers, held pose for clusters) for up to holdSeconds, with a
// confidence per segment that decays while they are missing.
#pragma once

#include <array>
#include <optional>

#include "model/human_model.hpp"
#include "solve/marker_frame.hpp"
#include "solve/marker_set.hpp"

namespace doppel::solve {

// Swivel of an elbow or knee: where the middle joint points, as a function
// of where the limb (root to end joint) points, both in the parent frame
// (chest for arms, pelvis for legs). While the limb points along
// restDirection the joint points to restPole; for any other direction the
// rest pole is carried by the smallest rotation that takes restDirection
// onto it. So a knee that points forward while the leg hangs points up when
// the thigh is raised in front, as a knee does, where a constant direction
// would put it on the wrong side (or leave it undefined) once the leg points
// along it. The carried pole is undefined for a limb pointing exactly
// opposite restDirection and turns fast near it: up to 1 / cos(theta / 2)
// times as fast as the limb at theta from restDirection (any continuous
// choice of a perpendicular direction must fail somewhere on the sphere: the
// hairy-ball theorem). So restDirection is chosen with its opposite where
// limbs rarely point: up and back 45 degrees for the elbows (a hand reaching
// behind the head), straight up in the pelvis frame for the knees.
struct Swivel {
	Vec3 restDirection{0.0, -1.0, 0.0};
	Vec3 restPole{0.0, 0.0, 1.0};
};
// The pole (parent frame) for a limb pointing along limbDirection (parent
// frame, any length; zero gives the rest pole).
Vec3 swivelPole(const Swivel &swivel, const Vec3 &limbDirection);

// Everything the solver knows about one performer.
struct PerformerModel {
	model::Skeleton skeleton;
	MarkerSet markerSet; // marker offsets used by the solver
	// Swivels, index 0 = left, 1 = right. Elbows: with the arm hanging
	// 45 degrees forward the elbow points back, down and 12 degrees out (the
	// relaxed arm of walking; the same rule then turns the elbow down and out
	// for hands raised in front, a running arm or a guard). Knees: with the
	// leg straight down the knee points straight ahead of the pelvis.
	// Measured on the CMU clips with their own skeletons
	// (host_accuracy_test): against a constant elbow direction (down, back,
	// out) the carried elbow lowered the p95 on all nine clips (e.g. 12.3
	// instead of 14.6 cm on 140_03, 6.2 instead of 6.35 on 09_01). The CMU
	// knees point 6-9 degrees further in than the 5.7 degrees out assumed
	// before; straight ahead lowered the p95 on seven clips (boxing 6.2 ->
	// 5.2 cm) and raised it on the run (+0.1) and on the floor (140_03, +0.9).
	std::array<Swivel, 2> elbow{Swivel{Vec3(0.0, -M_SQRT1_2, M_SQRT1_2), Vec3(0.15, 0.0, -1.0)},
				    Swivel{Vec3(0.0, -M_SQRT1_2, M_SQRT1_2), Vec3(-0.15, 0.0, -1.0)}};
	std::array<Swivel, 2> knee{Swivel{Vec3(0.0, -1.0, 0.0), Vec3(0.0, 0.0, 1.0)},
				   Swivel{Vec3(0.0, -1.0, 0.0), Vec3(0.0, 0.0, 1.0)}};
	// Relative uncertainty of each limb's reach (TwoBoneChain::lengthSigma):
	// the leg measured to about +-3 cm of 1 m plus the ankle estimated 1-3 cm
	// off behind the foot marker; the arm from a prior with 4.5 %
	// subject-to-subject scatter (CMU subjects) or a reach. A known skeleton
	// leaves the end estimate only (3 %). Measured on the CMU clips
	// (host_accuracy_test, markers-only calibration): p95 lower on eight of
	// nine clips than with exact IK (e.g. 08_04 6.18 -> 5.3 cm), boxing
	// (13_18) 0.3 cm higher.
	double legLengthSigma = 0.04;
	double armLengthSigma = 0.05;
	// Hand orientation from the elbow angle: the hand continues the forearm,
	// flexed about the elbow's hinge axis by this many radians per radian of
	// elbow flexion. 0 (a straight wrist) fits the CMU clips best: the hand
	// origin errors were lowest at 0 among -0.4 .. 0.4.
	double wristPerElbow = 0.0;
	// Height (world y) of each foot marker when the foot is flat on the
	// floor. At this height the foot is taken as level; from there up to
	// footLiftBlend higher it turns towards the shin's orientation (neutral
	// ankle), which is how a foot swings.
	std::array<double, 2> footFlatHeight{0.0, 0.0};
	double footLiftBlend = 0.05;
};

// Pose of a segment in the world.
struct SegmentPose {
	Vec3 position{0.0};
	Quat rotation{1.0, 0.0, 0.0, 0.0};
};

// Segment pose of one cluster from a frame: the box's segment pose when
// present, else a fit to three or more of its labelled markers. nullopt when
// neither is available.
std::optional<SegmentPose> clusterSegmentPose(const MarkerFrame &frame, const MarkerSet &set,
					      int cluster);

struct SolverOptions {
	double holdSeconds = 0.5;     // how long missing inputs are predicted
	double halfLifeSeconds = 0.1; // confidence half-life while predicting
};

struct SolveResult {
	model::Posture posture;
	model::Pose pose;
	std::array<double, model::kSegmentCount> confidence{}; // 0 .. 1
	bool valid = false; // false until the pelvis has been seen once
};

class PoseSolver {
public:
	explicit PoseSolver(PerformerModel performer, SolverOptions options = {});

	// Solve one frame. Frames must come in time order; call reset() after a
	// gap or a change of performer. Never throws; non-finite inputs are
	// treated as missing.
	SolveResult solve(const MarkerFrame &frame);
	void reset();

	const PerformerModel &performer() const { return performer_; }
	// Swap in a refined model of the same performer (same marker set)
	// between frames; tracked markers and held poses are kept.
	void setPerformer(PerformerModel performer);

private:
	struct TrackedPoint {
		bool seen = false;
		double t = 0.0;
		Vec3 p{0.0}, v{0.0};
	};
	struct TrackedPose {
		bool seen = false;
		double t = 0.0;
		SegmentPose pose;
	};
	// Current estimate of a marker / cluster with its confidence.
	// The hold rule both share: whether an input last seen at seenAt is
	// still held at t, with its age and decayed confidence.
	bool held(bool seen, double seenAt, double t, double *age, double *conf) const;
	bool markerEstimate(int marker, double t, Vec3 *p, double *conf) const;
	bool clusterEstimate(int cluster, double t, SegmentPose *pose, double *conf) const;
	void solveArm(int side, model::Pose &pose, model::Posture &m, double t, double *conf);
	void solveLeg(int side, model::Pose &pose, model::Posture &m, double t, double *conf);

	PerformerModel performer_;
	SolverOptions options_;
	std::vector<TrackedPoint> markers_;
	std::vector<TrackedPose> clusters_;
	std::array<int, 3> spineCluster_{-1, -1, -1}; // pelvis, chest, head
	std::array<int, 4> endMarker_{-1, -1, -1, -1}; // lhand, rhand, lfoot, rfoot
	std::array<Quat, 4> lastEndRotation_{}; // hands, feet (world)
	bool haveLast_ = false;
	model::Posture lastPosture_;
};

// A level foot (flat on the floor) heading where the knee points: forward
// is the knee hinge axis (thigh frame bone x bend direction) crossed with up.
Quat levelFoot(const Quat &thighWorld, const Vec3 &thighBone, const Quat &pelvisWorld);

// Joint limits: the largest rotation angle (radians) allowed at each joint.
// Hinge joints (elbows, knees) are limited inside the IK.
double jointLimit(int joint);
// Clamp a joint rotation vector to its limit.
Vec3 clampJoint(int joint, const Vec3 &rv);

} // namespace doppel::solve
