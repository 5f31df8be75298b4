#include "model/human_model.hpp"

#include <cassert>

#include "model/anthropometry.hpp"
#include "model/body_shape.hpp"

namespace doppel::model {

namespace {

constexpr std::array<std::string_view, kSegmentCount> kNames = {
	"pelvis", "abdomen", "chest", "head",
	"lclavicle", "lupperarm", "lforearm", "lhand",
	"rclavicle", "rupperarm", "rforearm", "rhand",
	"lthigh", "lshin", "lfoot", "ltoe",
	"rthigh", "rshin", "rfoot", "rtoe",
};

constexpr std::array<int, kSegmentCount> kParents = {
	-1, kPelvis, kAbdomen, kChest,
	kChest, kLClavicle, kLUpperArm, kLForearm,
	kChest, kRClavicle, kRUpperArm, kRForearm,
	kPelvis, kLThigh, kLShin, kLFoot,
	kPelvis, kRThigh, kRShin, kRFoot,
};

// de Leva (1996) table 4, male: mass fraction and centre-of-mass position as
// a fraction of the way from the proximal joint to the distal end.
struct MassEntry {
	double fraction;
	double com;
};
constexpr std::array<MassEntry, kSegmentCount> kMass = {{
	{0.1117, 0.6115}, // pelvis: lower trunk (measured from the top down)
	{0.1633, 0.4502}, // abdomen: middle trunk
	{0.1596, 0.2999}, // chest: upper trunk
	{0.0694, 0.5002}, // head + neck
	{0.0, 0.5}, {0.0271, 0.5772}, {0.0162, 0.4574}, {0.0061, 0.7900},
	{0.0, 0.5}, {0.0271, 0.5772}, {0.0162, 0.4574}, {0.0061, 0.7900},
	{0.1416, 0.4095}, {0.0433, 0.4459}, {0.0137, 0.4415}, {0.0, 0.5},
	{0.1416, 0.4095}, {0.0433, 0.4459}, {0.0137, 0.4415}, {0.0, 0.5},
}};

// Capsule radius as a fraction of stature.
constexpr std::array<double, kSegmentCount> kRadius = {
	0.075, 0.075, 0.085, 0.055,
	0.025, 0.028, 0.024, 0.022,
	0.025, 0.028, 0.024, 0.022,
	0.040, 0.030, 0.022, 0.018,
	0.040, 0.030, 0.022, 0.018,
};

} // namespace

std::string_view segmentName(int segment)
{
	assert(segment >= 0 && segment < kSegmentCount);
	return kNames[segment];
}

std::optional<int> segmentFromName(std::string_view name)
{
	for (int i = 0; i < kSegmentCount; ++i)
		if (kNames[i] == name)
			return i;
	return std::nullopt;
}

int segmentParent(int segment)
{
	assert(segment >= 0 && segment < kSegmentCount);
	return kParents[segment];
}

double massFraction(int segment)
{
	assert(segment >= 0 && segment < kSegmentCount);
	return kMass[segment].fraction;
}

Skeleton makeSkeleton(const Proportions &p)
{
	const BodyShape b = p.body == BodyModel::Published ? publishedBodyShape() : cmuMeanBodyShape();
	const double h = p.stature;
	const double t = h * p.torsoScale, a = h * p.armScale, l = h * p.legScale, w = h * p.widthScale;
	Skeleton s;
	s.mass = p.mass;
	auto &o = s.offset;
	o[kAbdomen] = Vec3(0.0, 0.0, 0.0); // lumbar pivot at the pelvis origin
	o[kChest] = b.chest * t;
	o[kHead] = b.neck * t;
	// Clavicles start at the head origin (the sternoclavicular joints flank
	// the suprasternal notch; CMU's clavicles start at its neck joint).
	o[kLClavicle] = o[kHead];
	o[kRClavicle] = o[kHead];
	const Vec3 shoulder(b.shoulder.x * w, b.shoulder.y * t, b.shoulder.z * h);
	o[kLUpperArm] = shoulder;
	o[kRUpperArm] = mirrorX(shoulder);
	o[kLForearm] = Vec3(b.upperArm * a, 0.0, 0.0);
	o[kRForearm] = Vec3(-b.upperArm * a, 0.0, 0.0);
	o[kLHand] = Vec3(b.forearm * a, 0.0, 0.0);
	o[kRHand] = Vec3(-b.forearm * a, 0.0, 0.0);
	const Vec3 hip(b.hip.x * w, b.hip.y * h, b.hip.z * h);
	o[kLThigh] = hip;
	o[kRThigh] = mirrorX(hip);
	o[kLShin] = Vec3(0.0, -b.thigh * l, 0.0);
	o[kRShin] = Vec3(0.0, -b.thigh * l, 0.0);
	o[kLFoot] = Vec3(0.0, -b.shin * l, 0.0);
	o[kRFoot] = Vec3(0.0, -b.shin * l, 0.0);
	o[kLToe] = b.toe * h;
	o[kRToe] = mirrorX(b.toe * h);
	// Tips: children's origins, or the ends of leaf segments.
	for (int i = 1; i < kSegmentCount; ++i)
		s.tip[kParents[i]] = o[i];
	s.tip[kChest] = o[kHead];
	s.tip[kHead] = Vec3(0.0, b.headTip * t, 0.0);
	s.tip[kLHand] = Vec3(b.hand * a, 0.0, 0.0);
	s.tip[kRHand] = Vec3(-b.hand * a, 0.0, 0.0);
	s.tip[kLToe] = Vec3(0.0, 0.0, b.toeTip * h);
	s.tip[kRToe] = s.tip[kLToe];
	s.tip[kPelvis] = o[kLThigh] * Vec3(0.0, 1.0, 1.0); // midway between the hips
	s.tip[kAbdomen] = o[kChest];
	return s;
}

Pose forwardKinematics(const Skeleton &skel, const Posture &m)
{
	Pose pose;
	pose.position[kPelvis] = m.rootPosition;
	pose.rotation[kPelvis] = rotvecToQuat(m.rootRotation);
	// Parents precede children in the segment order, so one pass suffices.
	for (int i = 1; i < kSegmentCount; ++i) {
		int parent = kParents[i];
		const Quat &pr = pose.rotation[parent];
		pose.position[i] = pose.position[parent] + pr * skel.offset[i];
		pose.rotation[i] = glm::normalize(pr * rotvecToQuat(m.joints[i - 1]));
	}
	return pose;
}

Posture postureFromPose(const Pose &pose)
{
	Posture m;
	m.rootPosition = pose.position[kPelvis];
	m.rootRotation = quatToRotvec(pose.rotation[kPelvis]);
	for (int i = 1; i < kSegmentCount; ++i)
		m.joints[i - 1] =
			quatToRotvec(glm::conjugate(pose.rotation[kParents[i]]) * pose.rotation[i]);
	return m;
}

Posture postureVelocity(const Posture &a, const Posture &b, double dt)
{
	assert(dt > 0.0);
	Posture v;
	v.rootPosition = (b.rootPosition - a.rootPosition) / dt;
	v.rootRotation = rotvecCompose(b.rootRotation, -a.rootRotation) / dt;
	for (int j = 0; j < kJointCount; ++j)
		v.joints[j] = rotvecCompose(b.joints[j], -a.joints[j]) / dt;
	return v;
}

Posture integratePosture(const Posture &m, const Posture &v, double dt)
{
	Posture out;
	out.rootPosition = m.rootPosition + v.rootPosition * dt;
	out.rootRotation = rotvecCompose(v.rootRotation * dt, m.rootRotation);
	for (int j = 0; j < kJointCount; ++j)
		out.joints[j] = rotvecCompose(v.joints[j] * dt, m.joints[j]);
	return out;
}

Vec3 centreOfMass(const Skeleton &skel, const Pose &pose)
{
	Vec3 sum(0.0);
	double total = 0.0;
	for (int i = 0; i < kSegmentCount; ++i) {
		double f = kMass[i].fraction;
		if (f <= 0.0)
			continue;
		Vec3 local = skel.tip[i] * kMass[i].com;
		sum += f * (pose.position[i] + pose.rotation[i] * local);
		total += f;
	}
	return sum / total;
}

std::array<Capsule, kSegmentCount> collisionCapsules(const Skeleton &skel, const Pose &pose)
{
	// Stature estimate: neutral height from the feet to the top of the head.
	double legs = -(skel.offset[kLThigh].y + skel.offset[kLShin].y + skel.offset[kLFoot].y +
			skel.offset[kLToe].y);
	double torso = skel.offset[kChest].y + skel.offset[kHead].y + skel.tip[kHead].y;
	double stature = legs + torso;
	std::array<Capsule, kSegmentCount> out;
	for (int i = 0; i < kSegmentCount; ++i) {
		out[i].a = pose.position[i];
		out[i].b = pose.position[i] + pose.rotation[i] * skel.tip[i];
		out[i].radius = kRadius[i] * stature;
	}
	return out;
}

} // namespace doppel::model
