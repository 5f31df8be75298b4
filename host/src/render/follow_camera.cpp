// render/follow_camera.cpp - see follow_camera.hpp.
#include "render/follow_camera.hpp"

#include <algorithm>
#include <cmath>

namespace doppel::render {

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrapAngle(double a)
{
	a = std::fmod(a + kPi, 2.0 * kPi);
	if (a < 0.0)
		a += 2.0 * kPi;
	return a - kPi;
}

// Fraction of the way to go in dt for time constant tau.
double follow(double dt, double tau)
{
	return tau <= 0.0 ? 1.0 : 1.0 - std::exp(-dt / tau);
}

Vec3 forwardOf(double heading) { return Vec3(std::sin(heading), 0.0, std::cos(heading)); }

// Unit view direction for a heading and a downward pitch.
Vec3 viewDir(double heading, double pitchDeg)
{
	double p = pitchDeg * kPi / 180.0;
	return glm::normalize(forwardOf(heading) * std::cos(p) - Vec3(0.0, std::sin(p), 0.0));
}

} // namespace

double headingOf(const model::Pose &pose)
{
	Vec3 f = pose.rotation[model::kPelvis] * Vec3(0.0, 0.0, 1.0);
	if (f.x * f.x + f.z * f.z < 1e-12)
		return 0.0;
	return std::atan2(f.x, f.z);
}

FollowSubject subjectOf(const Character &avatar, const Character *opponent)
{
	FollowSubject s;
	s.avatarRoot = avatar.pose.position[model::kPelvis];
	s.avatarHeading = headingOf(avatar.pose);
	s.headPosition = avatar.pose.position[model::kHead];
	s.headRotation = avatar.pose.rotation[model::kHead];
	auto add = [&](const Character &c) {
		for (const model::Capsule &k : model::collisionCapsules(c.skeleton, c.pose)) {
			// The top of the head and the feet are what leaves the picture
			// first; pad each end point by the radius upwards and downwards.
			s.keepInView.push_back(k.a + Vec3(0.0, k.radius, 0.0));
			s.keepInView.push_back(k.b + Vec3(0.0, k.radius, 0.0));
			s.keepInView.push_back(k.a - Vec3(0.0, k.radius, 0.0));
			s.keepInView.push_back(k.b - Vec3(0.0, k.radius, 0.0));
		}
	};
	add(avatar);
	if (opponent)
		add(*opponent);
	return s;
}

FollowCamera::FollowCamera(const FollowCameraConfig &config) : config_(config) {}

void FollowCamera::setMode(CameraMode m)
{
	if (m != mode_)
		have_ = false; // a view change is a cut, not a swoop through the head
	mode_ = m;
}

FollowCamera::ThirdState FollowCamera::desiredThird(const FollowSubject &s, double heading) const
{
	ThirdState st;
	st.heading = heading;
	Vec3 centre = s.avatarRoot;
	if (!s.keepInView.empty()) {
		Vec3 sum(0.0);
		for (const Vec3 &p : s.keepInView)
			sum += p;
		centre = sum / double(s.keepInView.size());
	}
	Vec3 t = s.avatarRoot + config_.opponentBias * (centre - s.avatarRoot);
	st.target = Vec3(t.x, config_.lookHeight, t.z);

	st.distance = fitDistance(s, heading, st.target);
	return st;
}

double FollowCamera::fitDistance(const FollowSubject &s, double heading, const Vec3 &target) const
{
	// With the eye at target - d * D, a point at (x, y, z) in the view basis
	// relative to the target is at depth z + D, and fits when
	// |x| <= m tanH (z + D) and |y| <= m tanV (z + D).
	Vec3 d = viewDir(heading, config_.pitchDeg);
	Vec3 r = glm::normalize(glm::cross(d, Vec3(0.0, 1.0, 0.0)));
	Vec3 u = glm::cross(r, d);
	double tanV = std::tan(config_.fovYDeg * kPi / 360.0) * config_.margin;
	double tanH = tanV * config_.aspect;
	double dist = config_.minDistance;
	for (const Vec3 &p : s.keepInView) {
		Vec3 rel = p - target;
		double x = glm::dot(rel, r), y = glm::dot(rel, u), z = glm::dot(rel, d);
		dist = std::max(dist, std::abs(x) / tanH - z);
		dist = std::max(dist, std::abs(y) / tanV - z);
		dist = std::max(dist, 0.6 - z); // nothing closer than 0.6 m to the eye
	}
	return dist;
}

CameraView FollowCamera::thirdView(const ThirdState &st) const
{
	CameraView v;
	v.target = st.target;
	v.eye = st.target - viewDir(st.heading, config_.pitchDeg) * st.distance;
	v.fovYDeg = config_.fovYDeg;
	v.nearPlane = 0.05;
	v.farPlane = 80.0;
	v.firstPerson = false;
	return v;
}

Vec3 FollowCamera::firstEye(const FollowSubject &s)
{
	// The head frame's origin is the neck joint: the eyes are about 11 cm
	// above it and 9 cm in front.
	return s.headPosition + s.headRotation * Vec3(0.0, 0.11, 0.09);
}

Vec3 FollowCamera::firstDir(const FollowSubject &s)
{
	Vec3 f = s.headRotation * Vec3(0.0, 0.0, 1.0);
	double n = glm::length(f);
	return n > 1e-9 ? f / n : Vec3(0.0, 0.0, 1.0);
}

CameraView FollowCamera::firstView(const Vec3 &eye, const Vec3 &dir) const
{
	CameraView v;
	v.eye = eye;
	v.target = eye + dir;
	// Looking straight up or down would make the up vector degenerate.
	v.up = std::abs(dir.y) > 0.98 ? Vec3(0.0, 0.0, 1.0) : Vec3(0.0, 1.0, 0.0);
	v.fovYDeg = config_.fovYDeg + 15.0; // wider: the player sees their own hands
	v.nearPlane = 0.03;
	v.farPlane = 80.0;
	v.firstPerson = true;
	return v;
}

CameraView FollowCamera::framing(const FollowSubject &s) const
{
	if (mode_ == CameraMode::FirstPerson)
		return firstView(firstEye(s), firstDir(s));
	return thirdView(desiredThird(s, s.avatarHeading));
}

CameraView FollowCamera::update(const FollowSubject &s, double dt)
{
	dt = std::max(0.0, dt);
	if (mode_ == CameraMode::FirstPerson) {
		Vec3 want = firstDir(s);
		if (!have_) {
			fpDir_ = want;
		} else {
			Vec3 d = fpDir_ + (want - fpDir_) * follow(dt, config_.firstPersonTau);
			double n = glm::length(d);
			fpDir_ = n > 1e-9 ? d / n : want;
		}
		have_ = true;
		return firstView(firstEye(s), fpDir_);
	}
	if (!have_) {
		third_ = desiredThird(s, s.avatarHeading);
		have_ = true;
		return thirdView(third_);
	}
	third_.heading = wrapAngle(third_.heading +
				   wrapAngle(s.avatarHeading - third_.heading) * follow(dt, config_.headingTau));
	// The distance that fits is worked out for the heading and target the
	// camera has now, so a lagging turn never leaves a character out.
	ThirdState want = desiredThird(s, third_.heading);
	third_.target += (want.target - third_.target) * follow(dt, config_.targetTau);
	want.distance = fitDistance(s, third_.heading, third_.target);
	double tau = want.distance > third_.distance ? config_.zoomOutTau : config_.zoomInTau;
	third_.distance += (want.distance - third_.distance) * follow(dt, tau);
	return thirdView(third_);
}

} // namespace doppel::render
