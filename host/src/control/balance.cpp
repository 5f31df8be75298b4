// control/balance.cpp - XcoM, XEE, support polygon, balance key.
#include "control/balance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace doppel::control {

using namespace model;

namespace {

double cross(const Point2 &o, const Point2 &a, const Point2 &b)
{
	return (a.x - o.x) * (b.z - o.z) - (a.z - o.z) * (b.x - o.x);
}

} // namespace

Vec3 toHeadingFrame(double heading, const Vec3 &v)
{
	const double c = std::cos(heading), s = std::sin(heading);
	// Heading h rotates +Z to (sin h, 0, cos h); the inverse rotation.
	return Vec3(c * v.x - s * v.z, v.y, s * v.x + c * v.z);
}

double legLength(const Skeleton &skel)
{
	Pose p = forwardKinematics(skel, Posture{});
	auto caps = collisionCapsules(skel, p);
	double sole = 1e9;
	for (int s : {kLFoot, kLToe})
		sole = std::min({sole, caps[s].a.y - caps[s].radius, caps[s].b.y - caps[s].radius});
	return p.position[kLThigh].y - sole;
}

double headingOf(const Quat &pelvis)
{
	Vec3 f = pelvis * Vec3(0.0, 0.0, 1.0);
	if (f.x * f.x + f.z * f.z < 1e-4) { // facing straight up or down: use the left axis
		Vec3 l = pelvis * Vec3(1.0, 0.0, 0.0);
		return std::atan2(l.x, l.z) - M_PI / 2.0;
	}
	return std::atan2(f.x, f.z);
}

std::vector<Point2> convexHull(std::vector<Point2> pts)
{
	std::sort(pts.begin(), pts.end(),
		  [](const Point2 &a, const Point2 &b) { return a.x < b.x || (a.x == b.x && a.z < b.z); });
	pts.erase(std::unique(pts.begin(), pts.end(),
			      [](const Point2 &a, const Point2 &b) { return a.x == b.x && a.z == b.z; }),
		  pts.end());
	if (pts.size() < 3)
		return pts;
	std::vector<Point2> h(2 * pts.size());
	size_t k = 0;
	for (size_t i = 0; i < pts.size(); ++i) { // lower hull
		while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0.0)
			--k;
		h[k++] = pts[i];
	}
	for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) { // upper hull
		while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0.0)
			--k;
		h[k++] = pts[i];
	}
	h.resize(k - 1);
	return h;
}

bool insideConvex(const std::vector<Point2> &hull, Point2 p)
{
	if (hull.size() < 3)
		return false;
	for (size_t i = 0; i < hull.size(); ++i)
		if (cross(hull[i], hull[(i + 1) % hull.size()], p) < 0.0)
			return false;
	return true;
}

double outsideDistance(const std::vector<Point2> &hull, Point2 p)
{
	if (hull.empty())
		return std::numeric_limits<double>::infinity();
	if (insideConvex(hull, p))
		return 0.0;
	auto toSegment = [&](Point2 a, Point2 b) {
		const double dx = b.x - a.x, dz = b.z - a.z, len2 = dx * dx + dz * dz;
		const double u = len2 > 0.0 ? std::clamp(((p.x - a.x) * dx + (p.z - a.z) * dz) / len2, 0.0, 1.0) : 0.0;
		return std::hypot(p.x - (a.x + u * dx), p.z - (a.z + u * dz));
	};
	double d = toSegment(hull[0], hull[0]);
	for (size_t i = 0; i < hull.size(); ++i)
		d = std::min(d, toSegment(hull[i], hull[(i + 1) % hull.size()]));
	return d;
}

std::vector<Point2> supportPolygon(const Skeleton &skel, const Pose &pose, double contactHeight)
{
	auto caps = collisionCapsules(skel, pose);
	std::vector<Point2> pts;
	auto disc = [&](const Vec3 &e, double r) {
		if (e.y - r >= contactHeight)
			return;
		pts.push_back({e.x + r, e.z});
		pts.push_back({e.x - r, e.z});
		pts.push_back({e.x, e.z + r});
		pts.push_back({e.x, e.z - r});
	};
	for (int s = 0; s < kSegmentCount; ++s) {
		const Capsule &c = caps[static_cast<size_t>(s)];
		disc(c.a, c.radius);
		disc(c.b, c.radius);
		if (s == kLFoot || s == kRFoot) {
			// The heel: the foot capsule starts at the ankle, but the sole
			// reaches behind it by about 40 % of the ankle-to-toe length.
			disc(c.a - 0.4 * (c.b - c.a), c.radius);
		}
	}
	return convexHull(std::move(pts));
}

BalanceTracker::BalanceTracker(const Skeleton &skel, double contactHeight)
	: skel_(skel), contactHeight_(contactHeight), leg_(control::legLength(skel)),
	  tc_(std::sqrt(leg_ / kGravity))
{
}

const BalanceState &BalanceTracker::update(const Pose &pose, double dt)
{
	BalanceState &s = state_;
	s.com = centreOfMass(skel_, pose);
	s.comVelocity = have_ && dt > 0.0 ? (s.com - prevCom_) / dt : Vec3(0.0);
	prevCom_ = s.com;
	s.xcom = s.com + tc_ * s.comVelocity;
	s.support = supportPolygon(skel_, pose, contactHeight_);
	s.inside = insideConvex(s.support, Point2{s.xcom.x, s.xcom.z});
	s.heading = headingOf(pose.rotation[kPelvis]);

	const Vec3 ankles = 0.5 * (pose.position[kLFoot] + pose.position[kRFoot]);
	Vec3 x = toHeadingFrame(s.heading, s.xcom - Vec3(ankles.x, 0.0, ankles.z));
	s.magnitude = std::hypot(x.x, x.z);
	const Vec3 headTop = pose.position[kHead] + pose.rotation[kHead] * skel_.tip[kHead];
	const std::array<Vec3, 5> rel = {
		pose.position[kLHand] - pose.position[kLUpperArm], pose.position[kRHand] - pose.position[kRUpperArm],
		pose.position[kLFoot] - pose.position[kLThigh], pose.position[kRFoot] - pose.position[kRThigh],
		headTop - pose.position[kPelvis]};
	// Keys are in leg lengths, so bodies of other sizes compare.
	const double unit = 1.0 / leg_;
	s.key[0] = static_cast<float>(x.x * unit);
	s.key[1] = static_cast<float>(x.z * unit);
	const Vec3 c = toHeadingFrame(s.heading, s.com - Vec3(ankles.x, 0.0, ankles.z));
	s.comKey = {static_cast<float>(c.x * unit), static_cast<float>(c.z * unit)};
	for (size_t j = 0; j < 5; ++j) {
		Vec3 r = toHeadingFrame(s.heading, rel[j]);
		Vec3 v = have_ && dt > 0.0 ? (r - prevRel_[j]) / dt : Vec3(0.0);
		prevRel_[j] = r;
		Vec3 xee = r + tc_ * v;
		for (int i = 0; i < 3; ++i)
			s.key[2 + 3 * j + static_cast<size_t>(i)] = static_cast<float>(xee[i] * unit);
	}
	have_ = true;
	return s;
}

BalanceKey reactionKey(const BalanceState &now, const BalanceState &atImpact)
{
	BalanceKey k = now.key;
	k[0] -= atImpact.comKey[0];
	k[1] -= atImpact.comKey[1];
	return k;
}

float keyDistance(const BalanceKey &a, const BalanceKey &b, float wXcom, float wJ)
{
	float e = wXcom * std::hypot(a[0] - b[0], a[1] - b[1]);
	for (size_t g = 0; g < 5; ++g) {
		const size_t o = 2 + 3 * g;
		float dx = a[o] - b[o], dy = a[o + 1] - b[o + 1], dz = a[o + 2] - b[o + 2];
		e += wJ * std::sqrt(dx * dx + dy * dy + dz * dz);
	}
	return e;
}

} // namespace doppel::control
