#include "physics/collision.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace doppel::physics {

using model::kSegmentCount;
using model::Quat;

namespace {

constexpr double kEps = 1e-12;

double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

Mat3 cross(const Vec3 &r)
{
	// [r]x with [r]x v = r x v (glm is column-major: m[col][row]).
	Mat3 m(0.0);
	m[1][0] = -r.z; m[2][0] = r.y;
	m[0][1] = r.z;  m[2][1] = -r.x;
	m[0][2] = -r.y; m[1][2] = r.x;
	return m;
}

Vec3 unitOr(const Vec3 &v, const Vec3 &fallback)
{
	double l = glm::length(v);
	return l > kEps ? v / l : fallback;
}

// Where model::centreOfMass puts each segment's centre, as a fraction of the
// way from its origin to its tip. Read back from centreOfMass itself (it is
// linear in each segment's tip vector) so the de Leva table has one home.
const std::array<double, kSegmentCount> &centreFractions()
{
	static const std::array<double, kSegmentCount> table = [] {
		std::array<double, kSegmentCount> out{};
		model::Skeleton unit;
		model::Pose pose;
		for (int i = 0; i < kSegmentCount; ++i) {
			unit.tip[i] = Vec3(1.0, 0.0, 0.0);
			pose.position[i] = Vec3(0.0);
			pose.rotation[i] = Quat(1.0, 0.0, 0.0, 0.0);
		}
		const Vec3 c0 = model::centreOfMass(unit, pose);
		double total = 0.0;
		for (int i = 0; i < kSegmentCount; ++i)
			total += model::massFraction(i);
		for (int i = 0; i < kSegmentCount; ++i) {
			double f = model::massFraction(i);
			if (f <= 0.0) {
				out[i] = 0.5;
				continue;
			}
			// Turning segment i's tip to -X moves the centre by 2 f c / total.
			model::Pose turned = pose;
			turned.rotation[i] = Quat(0.0, 0.0, 0.0, 1.0);
			const Vec3 c1 = model::centreOfMass(unit, turned);
			out[i] = (c0.x - c1.x) * total / (2.0 * f);
		}
		return out;
	}();
	return table;
}

} // namespace

SegmentClosest closestPoints(const Vec3 &p0, const Vec3 &p1, const Vec3 &q0, const Vec3 &q1)
{
	// Ericson, Real-Time Collision Detection, 5.1.9, with parallel segments
	// resolved at the middle of their overlap.
	const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
	const double a = glm::dot(d1, d1), e = glm::dot(d2, d2), f = glm::dot(d2, r);
	double s = 0.0, t = 0.0;
	if (a <= kEps && e <= kEps) {
		s = t = 0.0;
	} else if (a <= kEps) {
		s = 0.0;
		t = clamp01(f / e);
	} else {
		const double c = glm::dot(d1, r);
		if (e <= kEps) {
			t = 0.0;
			s = clamp01(-c / a);
		} else {
			const double b = glm::dot(d1, d2);
			const double denom = a * e - b * b;
			if (denom > 1e-10 * a * e) {
				s = clamp01((b * f - c * e) / denom);
				t = (b * s + f) / e;
				if (t < 0.0) {
					t = 0.0;
					s = clamp01(-c / a);
				} else if (t > 1.0) {
					t = 1.0;
					s = clamp01((b - c) / a);
				}
			} else {
				// Parallel: project q's ends onto p's parameter.
				double sq0 = glm::dot(q0 - p0, d1) / a, sq1 = glm::dot(q1 - p0, d1) / a;
				double lo = std::max(0.0, std::min(sq0, sq1));
				double hi = std::min(1.0, std::max(sq0, sq1));
				if (lo <= hi)
					s = 0.5 * (lo + hi);
				else
					s = std::max(sq0, sq1) < 0.0 ? 0.0 : 1.0;
				t = clamp01(glm::dot(p0 + s * d1 - q0, d2) / e);
				s = clamp01(glm::dot(q0 + t * d2 - p0, d1) / a);
			}
		}
	}
	SegmentClosest out;
	out.s = s;
	out.t = t;
	out.onP = p0 + s * d1;
	out.onQ = q0 + t * d2;
	out.distance = glm::length(out.onQ - out.onP);
	return out;
}

std::optional<Contact> capsuleContact(const model::Capsule &a, const model::Capsule &b, int segmentA,
				      int segmentB)
{
	const SegmentClosest cp = closestPoints(a.a, a.b, b.a, b.b);
	const double reach = a.radius + b.radius;
	if (!(cp.distance <= reach))
		return std::nullopt;
	const Vec3 centreA = 0.5 * (a.a + a.b), centreB = 0.5 * (b.a + b.b);
	Vec3 n;
	if (cp.distance > 1e-9 * std::max(reach, 1e-3)) {
		n = (cp.onQ - cp.onP) / cp.distance;
	} else {
		// Axes meet: take the common perpendicular, turned towards b.
		Vec3 perp = glm::cross(a.b - a.a, b.b - b.a);
		Vec3 between = centreB - centreA;
		if (glm::length(perp) > 1e-9) {
			n = glm::normalize(perp);
			if (glm::dot(n, between) < 0.0)
				n = -n;
		} else {
			n = unitOr(between, Vec3(0.0, 0.0, 1.0));
		}
	}
	Contact c;
	c.segmentA = segmentA;
	c.segmentB = segmentB;
	c.normal = n;
	c.pointA = cp.onP + n * a.radius;
	c.pointB = cp.onQ - n * b.radius;
	c.point = 0.5 * (c.pointA + c.pointB);
	c.depth = reach - cp.distance;
	return c;
}

void detectContacts(const Capsules &a, const Capsules &b, std::vector<Contact> &out)
{
	out.clear();
	// Bounding spheres first: most of the 400 pairs are far apart.
	std::array<Vec3, kSegmentCount> ca, cb;
	std::array<double, kSegmentCount> ra, rb;
	for (int i = 0; i < kSegmentCount; ++i) {
		ca[i] = 0.5 * (a[i].a + a[i].b);
		ra[i] = 0.5 * glm::length(a[i].b - a[i].a) + a[i].radius;
		cb[i] = 0.5 * (b[i].a + b[i].b);
		rb[i] = 0.5 * glm::length(b[i].b - b[i].a) + b[i].radius;
	}
	for (int i = 0; i < kSegmentCount; ++i)
		for (int j = 0; j < kSegmentCount; ++j) {
			const Vec3 d = cb[j] - ca[i];
			const double reach = ra[i] + rb[j];
			if (glm::dot(d, d) > reach * reach)
				continue;
			if (auto c = capsuleContact(a[i], b[j], i, j))
				out.push_back(*c);
		}
	std::sort(out.begin(), out.end(), [](const Contact &x, const Contact &y) {
		if (x.depth != y.depth)
			return x.depth > y.depth;
		if (x.segmentA != y.segmentA)
			return x.segmentA < y.segmentA;
		return x.segmentB < y.segmentB;
	});
}

std::array<bool, kSegmentCount> effectiveSegments(int segment)
{
	assert(segment >= 0 && segment < kSegmentCount);
	std::array<bool, kSegmentCount> mask{};
	int first = 0, last = kSegmentCount - 1; // trunk and head: everything
	if (segment >= model::kLClavicle) {
		// Limbs are four consecutive ids: clavicle..hand, thigh..toe.
		first = model::kLClavicle + (segment - model::kLClavicle) / 4 * 4;
		last = first + 3;
	}
	for (int i = first; i <= last; ++i)
		mask[i] = true;
	return mask;
}

RigidBody lockedBody(const model::Skeleton &skel, const model::Pose &pose,
		     const std::array<bool, kSegmentCount> &segments)
{
	const auto capsules = model::collisionCapsules(skel, pose);
	const auto &frac = centreFractions();
	struct Part {
		double m;
		Vec3 c, axis;
		double length, radius;
	};
	std::array<Part, kSegmentCount> parts{};
	RigidBody body;
	Vec3 weighted(0.0);
	for (int i = 0; i < kSegmentCount; ++i) {
		double m = segments[i] ? model::massFraction(i) * skel.mass : 0.0;
		if (m <= 0.0)
			continue;
		const Vec3 tipWorld = pose.rotation[i] * skel.tip[i];
		parts[i] = {m, pose.position[i] + tipWorld * frac[i], tipWorld, glm::length(tipWorld),
			    capsules[i].radius};
		body.mass += m;
		weighted += m * parts[i].c;
	}
	if (body.mass <= 0.0) {
		body.mass = 0.0;
		body.inertia = Mat3(0.0);
		return body;
	}
	body.centre = weighted / body.mass;
	Mat3 inertia(0.0);
	const Mat3 one(1.0);
	for (const Part &p : parts) {
		if (p.m <= 0.0)
			continue;
		const Mat3 local = cylinderInertia(p.m, p.axis, p.radius);
		const Vec3 d = p.c - body.centre;
		inertia += local + p.m * (glm::dot(d, d) * one - glm::outerProduct(d, d));
	}
	body.inertia = inertia;
	return body;
}

double segmentCentreFraction(int segment)
{
	assert(segment >= 0 && segment < kSegmentCount);
	return centreFractions()[segment];
}

Mat3 cylinderInertia(double mass, const Vec3 &axis, double radius)
{
	const double r2 = radius * radius, length = glm::length(axis);
	const Mat3 one(1.0);
	if (!(length > 1e-9))
		return (0.4 * mass * r2) * one;
	// Solid cylinder: axial m r^2 / 2, transverse m (3 r^2 + L^2) / 12.
	const Vec3 u = axis / length;
	const Mat3 uu = glm::outerProduct(u, u);
	return (mass * (3.0 * r2 + length * length) / 12.0) * (one - uu) + (0.5 * mass * r2) * uu;
}

RigidBody effectiveBody(const model::Skeleton &skel, const model::Pose &pose, int segment)
{
	return lockedBody(skel, pose, effectiveSegments(segment));
}

std::optional<Response> respond(const Contact &contact, const RigidBody &a, const RigidBody &b,
				const Vec3 &velA, const Vec3 &velB, const ResponseParams &params)
{
	const Vec3 n = contact.normal;
	const Vec3 vrel = velB - velA;
	const double vn = glm::dot(vrel, n);
	if (!(vn < 0.0))
		return std::nullopt;
	const bool movA = a.mass > 0.0, movB = b.mass > 0.0;
	if (!movA && !movB)
		return std::nullopt;
	const Mat3 invIA = movA ? glm::inverse(a.inertia) : Mat3(0.0);
	const Mat3 invIB = movB ? glm::inverse(b.inertia) : Mat3(0.0);
	const double invmA = movA ? 1.0 / a.mass : 0.0, invmB = movB ? 1.0 / b.mass : 0.0;
	const Vec3 rA = contact.point - a.centre, rB = contact.point - b.centre;
	const Mat3 xA = cross(rA), xB = cross(rB);
	// J is the impulse on B (A receives -J); the relative velocity of the
	// contact points changes by K J.
	const Mat3 K = (invmA + invmB) * Mat3(1.0) - xA * invIA * xA - xB * invIB * xB;
	const double e = std::clamp(params.restitution, 0.0, 1.0);
	const double mu = std::max(params.friction, 0.0);
	const Vec3 vt = vrel - vn * n;
	const Vec3 target = -(1.0 + e) * vn * n - vt; // desired change: normal bounce, no slip
	Response out;
	Vec3 J(0.0);
	bool solved = false;
	if (std::abs(glm::determinant(K)) > 1e-18) {
		J = glm::inverse(K) * target;
		const double jn = glm::dot(J, n);
		solved = jn > 0.0 && glm::length(J - jn * n) <= mu * jn;
	}
	if (!solved) {
		// Sliding (or a singular K): impulse along n - mu t, the normal
		// condition alone fixes its size.
		const Vec3 tdir = unitOr(vt, Vec3(0.0));
		Vec3 dir = n - mu * tdir;
		double denom = glm::dot(n, K * dir);
		if (!(denom > 1e-12)) {
			dir = n;
			denom = glm::dot(n, K * n);
		}
		if (!(denom > 1e-12))
			return std::nullopt;
		J = (-(1.0 + e) * vn / denom) * dir;
		out.sliding = glm::length(tdir) > 0.0 && mu > 0.0;
	}
	const Vec3 R = -J;
	out.impulseOnA = R;
	out.dvA = invmA * R;
	out.dwA = invIA * glm::cross(rA, R);
	out.dvB = invmB * J;
	out.dwB = invIB * glm::cross(rB, J);
	out.approachSpeed = -vn;
	const double size = glm::length(R);
	const Vec3 dirA = unitOr(R, -n);
	out.onA = {contact.segmentA, contact.point, dirA, size};
	out.onB = {contact.segmentB, contact.point, -dirA, size};
	return out;
}

CharacterState characterState(const model::Skeleton &skel, const model::Pose &previous,
			      const model::Pose &current, double dt)
{
	assert(dt > 0.0);
	CharacterState c;
	c.skeleton = &skel;
	c.pose = current;
	for (int i = 0; i < kSegmentCount; ++i) {
		c.linearVelocity[i] = (current.position[i] - previous.position[i]) / dt;
		c.angularVelocity[i] =
			model::quatToRotvec(current.rotation[i] * glm::conjugate(previous.rotation[i])) / dt;
	}
	return c;
}

Vec3 pointVelocity(const CharacterState &c, int segment, const Vec3 &point)
{
	assert(segment >= 0 && segment < kSegmentCount);
	return c.linearVelocity[segment] +
	       glm::cross(c.angularVelocity[segment], point - c.pose.position[segment]);
}

std::optional<Collision> collide(const CharacterState &a, const CharacterState &b,
				 std::vector<Contact> &scratch, const ResponseParams &params)
{
	assert(a.skeleton && b.skeleton);
	const auto capsA = model::collisionCapsules(*a.skeleton, a.pose);
	const auto capsB = model::collisionCapsules(*b.skeleton, b.pose);
	detectContacts(capsA, capsB, scratch);
	for (const Contact &c : scratch) {
		const Vec3 va = pointVelocity(a, c.segmentA, c.point);
		const Vec3 vb = pointVelocity(b, c.segmentB, c.point);
		if (!(glm::dot(vb - va, c.normal) < 0.0))
			continue;
		const RigidBody ba = effectiveBody(*a.skeleton, a.pose, c.segmentA);
		const RigidBody bb = effectiveBody(*b.skeleton, b.pose, c.segmentB);
		if (auto r = respond(c, ba, bb, va, vb, params))
			return Collision{c, *r};
	}
	return std::nullopt;
}

} // namespace doppel::physics
