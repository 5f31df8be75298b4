#include "solve/pose_solver.hpp"

#include <algorithm>
#include <cmath>

#include "solve/rigid_fit.hpp"
#include "solve/two_bone_ik.hpp"

namespace doppel::solve {

using namespace model;

namespace {

constexpr std::array<double, kJointCount> kLimits = {
	0.8, 0.8, 1.4,            // abdomen, chest, head
	0.6, M_PI, 2.8, 1.6,      // left clavicle, upper arm, forearm, hand
	0.6, M_PI, 2.8, 1.6,      // right
	2.6, 2.8, 1.2, 1.0,       // left thigh, shin, foot, toe
	2.6, 2.8, 1.2, 1.0,       // right
};
constexpr double kMaxFlex = 2.6; // elbows and knees, radians

bool finite(const Vec3 &v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const Quat &q)
{
	return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w) &&
	       glm::length(q) > 0.5;
}

double levelYaw(const Vec3 &hingeAxisWorld, const Quat &fallback)
{
	Vec3 fwd = glm::cross(hingeAxisWorld, Vec3(0, 1, 0));
	fwd.y = 0.0;
	if (glm::length(fwd) < 1e-6)
		fwd = fallback * Vec3(0, 0, 1);
	return std::atan2(fwd.x, fwd.z);
}

} // namespace

Vec3 swivelPole(const Swivel &swivel, const Vec3 &limbDirection)
{
	const Vec3 rest = glm::normalize(swivel.restDirection);
	// The rest pole's part across the rest direction (the part along it
	// does not choose a side).
	Vec3 pole = swivel.restPole - glm::dot(swivel.restPole, rest) * rest;
	double len = glm::length(limbDirection);
	if (len < 1e-9)
		return pole;
	Vec3 d = limbDirection / len;
	Vec3 axis = glm::cross(rest, d);
	double s = glm::length(axis), c = glm::dot(rest, d);
	if (s < 1e-9)
		return c > 0.0 ? pole : -pole;
	return glm::angleAxis(std::atan2(s, c), axis / s) * pole;
}

double jointLimit(int joint) { return kLimits[joint]; }

Quat levelFoot(const Quat &thighWorld, const Vec3 &thighBone, const Quat &pelvisWorld)
{
	// Both hinge axes point to the performer's left: (-Y) x (-Z) = +X.
	Vec3 hinge = thighWorld * glm::normalize(glm::cross(glm::normalize(thighBone), Vec3(0, 0, -1)));
	return glm::angleAxis(levelYaw(hinge, pelvisWorld), Vec3(0, 1, 0));
}

Vec3 clampJoint(int joint, const Vec3 &rv)
{
	double a = glm::length(rv);
	double lim = kLimits[joint];
	return a > lim ? rv * (lim / a) : rv;
}

std::optional<SegmentPose> clusterSegmentPose(const MarkerFrame &frame, const MarkerSet &set,
					      int cluster)
{
	const Cluster &cl = set.clusters[cluster];
	SegmentPose sp;
	bool have = false;
	for (const ObservedSegment &s : frame.segments) {
		if (s.cluster != cluster || !finite(s.position) || !finite(s.rotation))
			continue;
		sp.rotation = glm::normalize(s.rotation);
		sp.position = s.position;
		have = true;
		break;
	}
	if (!have) {
		// Least-squares fit to the labelled markers of this cluster.
		Vec3 local[16], world[16];
		size_t n = 0;
		for (int mi : cl.markers) {
			for (const ObservedMarker &om : frame.markers) {
				if (om.marker == mi && finite(om.position)) {
					local[n] = set.markers[mi].inCluster;
					world[n] = om.position;
					++n;
					break;
				}
			}
			if (n == 16)
				break;
		}
		if (!fitRigid(local, world, n, &sp.rotation, &sp.position))
			return std::nullopt;
	}
	sp.position -= sp.rotation * cl.originInSegment;
	return sp;
}

PoseSolver::PoseSolver(PerformerModel performer, SolverOptions options)
    : performer_(std::move(performer)), options_(options)
{
	const MarkerSet &ms = performer_.markerSet;
	markers_.resize(ms.markers.size());
	clusters_.resize(ms.clusters.size());
	const int spine[3] = {kPelvis, kChest, kHead};
	for (int i = 0; i < 3; ++i)
		spineCluster_[i] = ms.clusterOn(spine[i]).value_or(-1);
	const int ends[4] = {kLHand, kRHand, kLFoot, kRFoot};
	for (int i = 0; i < 4; ++i)
		endMarker_[i] = ms.singleMarkerOn(ends[i]).value_or(-1);
	reset();
}

void PoseSolver::setPerformer(PerformerModel performer)
{
	// Same marker set, so the trackers and their indices stay valid.
	performer_ = std::move(performer);
}

void PoseSolver::reset()
{
	for (auto &m : markers_)
		m = TrackedPoint{};
	for (auto &c : clusters_)
		c = TrackedPose{};
	lastEndRotation_.fill(Quat(1.0, 0.0, 0.0, 0.0));
	haveLast_ = false;
	lastPosture_ = Posture{};
}

bool PoseSolver::held(bool seen, double seenAt, double t, double *age, double *conf) const
{
	*age = t - seenAt;
	if (!seen || *age > options_.holdSeconds || *age < 0.0)
		return false;
	*conf = std::pow(0.5, *age / options_.halfLifeSeconds);
	return true;
}

bool PoseSolver::markerEstimate(int marker, double t, Vec3 *p, double *conf) const
{
	if (marker < 0)
		return false;
	const TrackedPoint &tp = markers_[marker];
	double age;
	if (!held(tp.seen, tp.t, t, &age, conf))
		return false;
	// Constant-velocity prediction for a short gap, then hold.
	*p = tp.p + tp.v * std::min(age, 0.1);
	return true;
}

bool PoseSolver::clusterEstimate(int cluster, double t, SegmentPose *pose, double *conf) const
{
	if (cluster < 0)
		return false;
	const TrackedPose &tp = clusters_[cluster];
	double age;
	if (!held(tp.seen, tp.t, t, &age, conf))
		return false;
	*pose = tp.pose;
	return true;
}

SolveResult PoseSolver::solve(const MarkerFrame &frame)
{
	const MarkerSet &ms = performer_.markerSet;
	const Skeleton &sk = performer_.skeleton;
	const double t = frame.t;
	SolveResult res;

	// 1. Update the trackers with what this frame saw.
	for (const ObservedMarker &om : frame.markers) {
		if (om.marker < 0 || om.marker >= static_cast<int>(markers_.size()) || !finite(om.position))
			continue;
		TrackedPoint &tp = markers_[om.marker];
		double dt = t - tp.t;
		if (tp.seen && dt > 0.0 && dt <= 0.1) {
			Vec3 v = (om.position - tp.p) / dt;
			tp.v = 0.5 * (tp.v + v); // light smoothing: noise is amplified by 1/dt
		} else if (!tp.seen || dt != 0.0) {
			tp.v = Vec3(0.0);
		}
		tp.seen = true;
		tp.t = t;
		tp.p = om.position;
	}
	for (size_t c = 0; c < clusters_.size(); ++c) {
		if (auto sp = clusterSegmentPose(frame, ms, static_cast<int>(c))) {
			clusters_[c].seen = true;
			clusters_[c].t = t;
			clusters_[c].pose = *sp;
		}
	}

	// 2. Root.
	SegmentPose pelvis;
	double cPelvis = 0.0;
	if (!clusterEstimate(spineCluster_[0], t, &pelvis, &cPelvis)) {
		res.posture = lastPosture_;
		res.pose = forwardKinematics(sk, lastPosture_);
		res.valid = haveLast_;
		return res; // confidences stay 0
	}
	Posture m = haveLast_ ? lastPosture_ : Posture{};
	Pose pose;
	m.rootPosition = pelvis.position;
	m.rootRotation = quatToRotvec(pelvis.rotation);
	pose.position[kPelvis] = pelvis.position;
	pose.rotation[kPelvis] = pelvis.rotation;
	auto place = [&](int s) {
		int p = segmentParent(s);
		pose.position[s] = pose.position[p] + pose.rotation[p] * sk.offset[s];
		pose.rotation[s] = glm::normalize(pose.rotation[p] * rotvecToQuat(m.joints[s - 1]));
	};
	res.confidence[kPelvis] = cPelvis;

	// 3. Spine: abdomen takes half the pelvis-to-chest rotation, then swings
	// so that its bone points at the chest origin the chest cluster gives.
	SegmentPose chest;
	double cChest = 0.0;
	pose.position[kAbdomen] = pose.position[kPelvis] + pose.rotation[kPelvis] * sk.offset[kAbdomen];
	if (clusterEstimate(spineCluster_[1], t, &chest, &cChest)) {
		Quat rAbd = glm::slerp(pose.rotation[kPelvis], chest.rotation, 0.5);
		Vec3 want = chest.position - pose.position[kAbdomen];
		Vec3 have = rAbd * sk.offset[kChest];
		if (glm::length(want) > 1e-4 && glm::length(have) > 1e-4)
			rAbd = rotationBetween(have, want) * rAbd;
		m.joints[kAbdomen - 1] = clampJoint(kAbdomen - 1,
			quatToRotvec(glm::conjugate(pose.rotation[kPelvis]) * rAbd));
		place(kAbdomen);
		m.joints[kChest - 1] = clampJoint(kChest - 1,
			quatToRotvec(glm::conjugate(pose.rotation[kAbdomen]) * chest.rotation));
		place(kChest);
	} else {
		place(kAbdomen); // hold the spine relative to the pelvis
		place(kChest);
	}
	res.confidence[kAbdomen] = std::min(cPelvis, cChest);
	res.confidence[kChest] = std::min(cPelvis, cChest);

	SegmentPose head;
	double cHead = 0.0;
	if (clusterEstimate(spineCluster_[2], t, &head, &cHead))
		m.joints[kHead - 1] = clampJoint(kHead - 1,
			quatToRotvec(glm::conjugate(pose.rotation[kChest]) * head.rotation));
	place(kHead);
	res.confidence[kHead] = std::min(res.confidence[kChest], cHead);

	// 4. Limbs.
	for (int side = 0; side < 2; ++side) {
		solveArm(side, pose, m, t, res.confidence.data());
		solveLeg(side, pose, m, t, res.confidence.data());
	}

	res.posture = m;
	res.pose = forwardKinematics(sk, m);
	res.valid = true;
	lastPosture_ = m;
	haveLast_ = true;
	return res;
}

void PoseSolver::solveArm(int side, Pose &pose, Posture &m, double t, double *conf)
{
	const Skeleton &sk = performer_.skeleton;
	const int clav = kLClavicle + 4 * side, upper = clav + 1, fore = clav + 2, hand = clav + 3;
	auto place = [&](int s) {
		int p = segmentParent(s);
		pose.position[s] = pose.position[p] + pose.rotation[p] * sk.offset[s];
		pose.rotation[s] = glm::normalize(pose.rotation[p] * rotvecToQuat(m.joints[s - 1]));
	};
	m.joints[clav - 1] = Vec3(0.0); // clavicles follow the chest (no marker)
	place(clav);
	place(upper);
	Vec3 marker;
	double c = 0.0;
	const int mi = endMarker_[side];
	if (!markerEstimate(mi, t, &marker, &c)) {
		place(fore); // hold the arm relative to the chest
		place(hand);
		return;
	}
	const Vec3 h = performer_.markerSet.markers[mi].offsetInSegment;
	TwoBoneChain chain{sk.offset[fore], sk.offset[hand], Vec3(0, 0, 1), kMaxFlex,
			   performer_.armLengthSigma};
	const Vec3 pole = pose.rotation[kChest] *
			  swivelPole(performer_.elbow[side],
				     glm::conjugate(pose.rotation[kChest]) * (marker - pose.position[upper]));
	Quat rHand = haveLast_ ? lastEndRotation_[side] : pose.rotation[kChest];
	TwoBoneResult ik{};
	// The wrist sits behind the marker by the hand's (unknown) orientation:
	// estimate it, solve, re-estimate from the solved forearm, solve again.
	for (int iter = 0; iter < 2; ++iter) {
		Vec3 wrist = marker - rHand * h;
		ik = solveTwoBone(chain, pose.position[upper], wrist, pole);
		Vec3 n = glm::normalize(glm::cross(glm::normalize(chain.bone1), chain.bendDir));
		rHand = glm::normalize(ik.lower * glm::angleAxis(performer_.wristPerElbow * ik.flex, n));
	}
	m.joints[upper - 1] = clampJoint(upper - 1,
		quatToRotvec(glm::conjugate(pose.rotation[clav]) * ik.upper));
	place(upper);
	m.joints[fore - 1] = clampJoint(fore - 1,
		quatToRotvec(glm::conjugate(pose.rotation[upper]) * ik.lower));
	place(fore);
	m.joints[hand - 1] = clampJoint(hand - 1,
		quatToRotvec(glm::conjugate(pose.rotation[fore]) * rHand));
	place(hand);
	lastEndRotation_[side] = pose.rotation[hand];
	double ca = std::min(conf[kChest], c);
	conf[clav] = conf[kChest];
	conf[upper] = conf[fore] = conf[hand] = ca;
}

void PoseSolver::solveLeg(int side, Pose &pose, Posture &m, double t, double *conf)
{
	const Skeleton &sk = performer_.skeleton;
	const int thigh = kLThigh + 4 * side, shin = thigh + 1, foot = thigh + 2, toe = thigh + 3;
	auto place = [&](int s) {
		int p = segmentParent(s);
		pose.position[s] = pose.position[p] + pose.rotation[p] * sk.offset[s];
		pose.rotation[s] = glm::normalize(pose.rotation[p] * rotvecToQuat(m.joints[s - 1]));
	};
	place(thigh);
	Vec3 marker;
	double c = 0.0;
	const int mi = endMarker_[2 + side];
	m.joints[toe - 1] = Vec3(0.0);
	if (!markerEstimate(mi, t, &marker, &c)) {
		place(shin);
		place(foot);
		place(toe);
		return;
	}
	const Vec3 f = performer_.markerSet.markers[mi].offsetInSegment;
	TwoBoneChain chain{sk.offset[shin], sk.offset[foot], Vec3(0, 0, -1), kMaxFlex,
			   performer_.legLengthSigma};
	const Vec3 pole = pose.rotation[kPelvis] *
			  swivelPole(performer_.knee[side],
				     glm::conjugate(pose.rotation[kPelvis]) * (marker - pose.position[thigh]));
	Quat rFoot = haveLast_ ? lastEndRotation_[2 + side]
			       : glm::angleAxis(levelYaw(pose.rotation[kPelvis] * Vec3(1, 0, 0),
							 pose.rotation[kPelvis]), Vec3(0, 1, 0));
	TwoBoneResult ik{};
	for (int iter = 0; iter < 2; ++iter) {
		Vec3 ankle = marker - rFoot * f;
		ik = solveTwoBone(chain, pose.position[thigh], ankle, pole);
		Quat level = levelFoot(ik.upper, chain.bone1, pose.rotation[kPelvis]);
		// Lifted feet turn towards a neutral ankle (foot following the shin).
		double w = std::clamp((marker.y - performer_.footFlatHeight[side]) / performer_.footLiftBlend,
				      0.0, 1.0);
		rFoot = w > 0.0 ? glm::normalize(glm::slerp(level, ik.lower, w)) : level;
	}
	m.joints[thigh - 1] = clampJoint(thigh - 1,
		quatToRotvec(glm::conjugate(pose.rotation[kPelvis]) * ik.upper));
	place(thigh);
	m.joints[shin - 1] = clampJoint(shin - 1,
		quatToRotvec(glm::conjugate(pose.rotation[thigh]) * ik.lower));
	place(shin);
	m.joints[foot - 1] = clampJoint(foot - 1,
		quatToRotvec(glm::conjugate(pose.rotation[shin]) * rFoot));
	place(foot);
	place(toe);
	lastEndRotation_[2 + side] = pose.rotation[foot];
	double cl = std::min(conf[kPelvis], c);
	conf[thigh] = conf[shin] = conf[foot] = conf[toe] = cl;
}

} // namespace doppel::solve
