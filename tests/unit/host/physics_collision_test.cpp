// physics/collision: closest points, capsule contacts, effective bodies and
// the Moore & Wilhelms impulse. Expected values are worked out by hand from
// the geometry (not from the code's formulas); conservation laws are checked
// on random bodies and contacts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <random>

#include "physics/collision.hpp"

using namespace doppel;
using namespace doppel::physics;
using model::Capsule;

namespace {

void expectNear(const Vec3 &a, const Vec3 &b, double tol, const char *what)
{
	EXPECT_NEAR(a.x, b.x, tol) << what;
	EXPECT_NEAR(a.y, b.y, tol) << what;
	EXPECT_NEAR(a.z, b.z, tol) << what;
}

Mat3 skewFree(double a, double b, double c) { return Mat3(Vec3(a, 0, 0), Vec3(0, b, 0), Vec3(0, 0, c)); }

} // namespace

TEST(ClosestPoints, Table)
{
	// legend: p0 p1 q0 q1, expected onP onQ distance
	struct Case {
		const char *legend;
		Vec3 p0, p1, q0, q1;
		Vec3 onP, onQ;
		double distance;
	} cases[] = {
		{"crossing at right angles, 1 apart in y", {-1, 0, 0}, {1, 0, 0}, {0, 1, -1}, {0, 1, 1},
		 {0, 0, 0}, {0, 1, 0}, 1.0},
		{"skew, closest inside both", {0, 0, 0}, {2, 0, 0}, {1, 0.5, -1}, {1, 0.5, 1},
		 {1, 0, 0}, {1, 0.5, 0}, 0.5},
		{"parallel, overlap [1,2]: middle", {0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {3, 1, 0},
		 {1.5, 0, 0}, {1.5, 1, 0}, 1.0},
		{"parallel, opposite direction", {0, 0, 0}, {2, 0, 0}, {3, 1, 0}, {1, 1, 0},
		 {1.5, 0, 0}, {1.5, 1, 0}, 1.0},
		{"collinear, disjoint: facing ends", {0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {4, 0, 0},
		 {1, 0, 0}, {3, 0, 0}, 2.0},
		{"end to middle", {0, 0, 0}, {0, 1, 0}, {-1, 2, 0}, {1, 2, 0},
		 {0, 1, 0}, {0, 2, 0}, 1.0},
		{"clamped at both ends", {0, 0, 0}, {1, 0, 0}, {2, 1, 0}, {2, 3, 0},
		 {1, 0, 0}, {2, 1, 0}, std::sqrt(2.0)},
		{"point vs segment", {0.5, 1, 0}, {0.5, 1, 0}, {0, 0, 0}, {1, 0, 0},
		 {0.5, 1, 0}, {0.5, 0, 0}, 1.0},
		{"segment vs point beyond its end", {0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {3, 0, 0},
		 {1, 0, 0}, {3, 0, 0}, 2.0},
		{"point vs point", {1, 2, 3}, {1, 2, 3}, {1, 2, 5}, {1, 2, 5},
		 {1, 2, 3}, {1, 2, 5}, 2.0},
		{"intersecting", {-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0},
		 {0, 0, 0}, {0, 0, 0}, 0.0},
	};
	for (const Case &c : cases) {
		SCOPED_TRACE(c.legend);
		SegmentClosest r = closestPoints(c.p0, c.p1, c.q0, c.q1);
		expectNear(r.onP, c.onP, 1e-9, "onP");
		expectNear(r.onQ, c.onQ, 1e-9, "onQ");
		EXPECT_NEAR(r.distance, c.distance, 1e-9);
		EXPECT_GE(r.s, 0.0);
		EXPECT_LE(r.s, 1.0);
		EXPECT_GE(r.t, 0.0);
		EXPECT_LE(r.t, 1.0);
	}
}

TEST(ClosestPoints, NeverFartherThanSampledPairs)
{
	std::mt19937 rng(7);
	std::uniform_real_distribution<double> u(-1.0, 1.0);
	for (int k = 0; k < 300; ++k) {
		Vec3 p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng));
		Vec3 q0(u(rng), u(rng), u(rng)), q1(u(rng), u(rng), u(rng));
		if (k % 10 == 0)
			q1 = q0 + (p1 - p0) * 0.7; // parallel
		SegmentClosest r = closestPoints(p0, p1, q0, q1);
		double best = 1e9;
		for (int i = 0; i <= 50; ++i)
			for (int j = 0; j <= 50; ++j)
				best = std::min(best, glm::length(p0 + (p1 - p0) * (i / 50.0) -
								  q0 - (q1 - q0) * (j / 50.0)));
		EXPECT_LE(r.distance, best + 1e-12) << k;
		EXPECT_GE(r.distance, best - 0.05) << k; // grid spacing bound
	}
}

TEST(CapsuleContact, Table)
{
	// legend: capsules, contact?, depth, normal, point
	struct Case {
		const char *legend;
		Capsule a, b;
		bool touching;
		double depth;
		Vec3 normal, point;
	} cases[] = {
		{"parallel overlapping by 0.05", {{0, 0, 0}, {0, 1, 0}, 0.1}, {{0.15, 0.5, 0}, {0.15, 1.5, 0}, 0.1},
		 true, 0.05, {1, 0, 0}, {0.075, 0.75, 0}},
		{"crossing, 0.1 deep", {{-1, 0, 0}, {1, 0, 0}, 0.1}, {{0, 0.1, -1}, {0, 0.1, 1}, 0.1},
		 true, 0.1, {0, 1, 0}, {0, 0.05, 0}},
		{"touching exactly", {{0, 0, 0}, {1, 0, 0}, 0.25}, {{0, 0.5, 0}, {1, 0.5, 0}, 0.25},
		 true, 0.0, {0, 1, 0}, {0.5, 0.25, 0}},
		{"separated by 1 mm", {{0, 0, 0}, {1, 0, 0}, 0.25}, {{0, 0.501, 0}, {1, 0.501, 0}, 0.25},
		 false, 0, {}, {}},
		{"end caps meeting", {{0, 0, 0}, {0, 1, 0}, 0.1}, {{0, 1.15, 0}, {0, 2, 0}, 0.1},
		 true, 0.05, {0, 1, 0}, {0, 1.075, 0}},
		{"degenerate sphere in capsule", {{0, 0, 0}, {0, 0, 0}, 0.2}, {{-1, 0.3, 0}, {1, 0.3, 0}, 0.2},
		 true, 0.1, {0, 1, 0}, {0, 0.15, 0}},
		{"axes intersect: normal from the perpendicular", {{-1, 0, 0}, {1, 0, 0}, 0.1},
		 {{0, -1, 0.01}, {0, 1, -0.01}, 0.1}, true, 0.2, {0, 0, 1}, {0, 0, 0}},
	};
	for (const Case &c : cases) {
		SCOPED_TRACE(c.legend);
		auto r = capsuleContact(c.a, c.b, 3, 7);
		ASSERT_EQ(r.has_value(), c.touching);
		if (!r)
			continue;
		EXPECT_EQ(r->segmentA, 3);
		EXPECT_EQ(r->segmentB, 7);
		EXPECT_NEAR(r->depth, c.depth, 1e-9);
		EXPECT_NEAR(glm::length(r->normal), 1.0, 1e-12);
		if (c.legend[0] == 'a') {
			// The perpendicular of the axes is +-Z; it must point from a's
			// centre towards b's side (b's centre is at z = 0 too, so
			// either is fine, but it must be along Z).
			EXPECT_NEAR(std::abs(r->normal.z), 1.0, 1e-3);
		} else {
			expectNear(r->normal, c.normal, 1e-9, "normal");
			expectNear(r->point, c.point, 1e-9, "point");
		}
	}
}

TEST(CapsuleContact, CoincidentAxesStillGiveAUnitNormal)
{
	Capsule a{{0, 0, 0}, {0, 1, 0}, 0.1};
	auto r = capsuleContact(a, a);
	ASSERT_TRUE(r);
	EXPECT_NEAR(glm::length(r->normal), 1.0, 1e-12);
	EXPECT_NEAR(r->depth, 0.2, 1e-12);
}

namespace {

model::Skeleton body(double stature, double mass)
{
	model::Proportions p;
	p.stature = stature;
	p.mass = mass;
	return model::makeSkeleton(p);
}

model::Pose standing(const model::Skeleton &s, Vec3 at, double yaw)
{
	model::Posture m;
	m.rootPosition = at;
	m.rootRotation = Vec3(0, yaw, 0);
	m.joints[model::jointOfSegment(model::kLUpperArm)] = Vec3(0, 0, -1.3); // arms down
	m.joints[model::jointOfSegment(model::kRUpperArm)] = Vec3(0, 0, 1.3);
	return model::forwardKinematics(s, m);
}

} // namespace

TEST(DetectContacts, TwoCharacters)
{
	auto sa = body(1.75, 75), sb = body(1.62, 55);
	// Facing each other (B turned 180 degrees) 2 m apart: nothing touches.
	std::vector<Contact> out;
	detectContacts(model::collisionCapsules(sa, standing(sa, {0, 1, 0}, 0)),
		       model::collisionCapsules(sb, standing(sb, {0, 0.95, 2.0}, M_PI)), out);
	EXPECT_TRUE(out.empty());
	// 0.3 m apart: the trunks overlap; deepest first.
	detectContacts(model::collisionCapsules(sa, standing(sa, {0, 1, 0}, 0)),
		       model::collisionCapsules(sb, standing(sb, {0, 0.95, 0.3}, M_PI)), out);
	ASSERT_FALSE(out.empty());
	for (size_t i = 1; i < out.size(); ++i)
		EXPECT_GE(out[i - 1].depth, out[i].depth);
	bool chests = false;
	for (const Contact &c : out) {
		EXPECT_GE(c.depth, 0.0);
		EXPECT_NEAR(glm::length(c.normal), 1.0, 1e-12);
		if (c.segmentA <= model::kChest && c.segmentB <= model::kChest) {
			chests = true;
			EXPECT_GT(c.normal.z, 0.9) << "A is behind B along +Z";
		}
	}
	EXPECT_TRUE(chests);
}

TEST(EffectiveBody, MassesAndInertia)
{
	auto s = body(1.80, 80);
	model::Pose p = standing(s, {0, 1, 0}, 0);
	// Whole body for trunk segments; a limb for limb segments.
	EXPECT_NEAR(effectiveBody(s, p, model::kChest).mass, 80.0, 1e-9);
	EXPECT_NEAR(effectiveBody(s, p, model::kHead).mass, 80.0, 1e-9);
	double arm = (0.0271 + 0.0162 + 0.0061) * 80;
	EXPECT_NEAR(effectiveBody(s, p, model::kRHand).mass, arm, 1e-9);
	EXPECT_NEAR(effectiveBody(s, p, model::kLClavicle).mass, arm, 1e-9);
	double leg = (0.1416 + 0.0433 + 0.0137) * 80;
	EXPECT_NEAR(effectiveBody(s, p, model::kLShin).mass, leg, 1e-9);
	// The whole body's centre is model::centreOfMass.
	RigidBody whole = effectiveBody(s, p, model::kPelvis);
	Vec3 com = model::centreOfMass(s, p);
	expectNear(whole.centre, com, 1e-9, "centre");
	// A standing body: tall and thin, so the inertia about the vertical is
	// far smaller than about the horizontals; symmetric positive definite.
	EXPECT_LT(whole.inertia[1][1], 0.3 * whole.inertia[0][0]);
	EXPECT_GT(whole.inertia[1][1], 0.0);
	EXPECT_NEAR(whole.inertia[0][1], whole.inertia[1][0], 1e-12);
	// Rough magnitude: a 1.8 m, 80 kg person about a horizontal axis
	// through the CoM is 10-20 kg m^2 (Zatsiorsky).
	EXPECT_GT(whole.inertia[0][0], 8.0);
	EXPECT_LT(whole.inertia[0][0], 22.0);
	// No massive segment: mass 0.
	std::array<bool, model::kSegmentCount> none{};
	none[model::kLClavicle] = true;
	EXPECT_EQ(lockedBody(s, p, none).mass, 0.0);
}

TEST(Respond, HeadOnPointMassesMatchTheTextbook)
{
	// Two spheres (tiny inertia cannot matter: r = 0 through the centres),
	// masses 2 and 6, closing at 4 m/s along x, e = 0.5: the impulse is
	// (1 + e) mu v = 1.5 * 1.5 * 4 = 9 N s.
	RigidBody a{2.0, {0, 0, 0}, skewFree(1, 1, 1)}, b{6.0, {1, 0, 0}, skewFree(1, 1, 1)};
	Contact c;
	c.point = {0.5, 0, 0};
	c.normal = {1, 0, 0};
	c.segmentA = 1;
	c.segmentB = 2;
	// Contact points on the line of centres: r x n = 0, rotation cannot enter.
	auto r = respond(c, a, b, {3, 0, 0}, {-1, 0, 0}, {0.5, 0.5});
	ASSERT_TRUE(r);
	expectNear(r->impulseOnA, {-9, 0, 0}, 1e-9, "impulse");
	expectNear(r->dvA, {-4.5, 0, 0}, 1e-9, "dvA");
	expectNear(r->dvB, {1.5, 0, 0}, 1e-9, "dvB");
	EXPECT_NEAR(r->approachSpeed, 4.0, 1e-12);
	EXPECT_EQ(r->onA.segment, 1);
	EXPECT_EQ(r->onB.segment, 2);
	EXPECT_NEAR(r->onA.impulse, 9.0, 1e-9);
	expectNear(r->onA.direction, {-1, 0, 0}, 1e-12, "direction A");
	expectNear(r->onB.direction, {1, 0, 0}, 1e-12, "direction B");
	// Separating (or resting) contacts get nothing.
	EXPECT_FALSE(respond(c, a, b, {-1, 0, 0}, {1, 0, 0}));
	EXPECT_FALSE(respond(c, a, b, {0, 1, 0}, {0, 1, 0}));
	// Both immovable: nothing.
	RigidBody wall{0.0, {}, Mat3(0.0)};
	EXPECT_FALSE(respond(c, wall, wall, {3, 0, 0}, {-1, 0, 0}));
}

TEST(Respond, AgainstAWallReversesTheNormalVelocity)
{
	RigidBody wall{0.0, {}, Mat3(0.0)};
	RigidBody ball{3.0, {0, 1.2, 0}, skewFree(0.05, 0.05, 0.05)};
	Contact c;
	c.point = {0, 1, 0};
	c.normal = {0, 1, 0}; // from the wall (A) to the ball (B)
	auto r = respond(c, wall, ball, {0, 0, 0}, {0, -2, 0}, {0.8, 0.0});
	ASSERT_TRUE(r);
	expectNear(r->dvB, {0, 3.6, 0}, 1e-9, "ball bounces at 0.8 * 2 m/s");
	expectNear(r->dvA, {0, 0, 0}, 0, "wall");
}

TEST(Respond, ConservesMomentumAndMeetsTheContactConditions)
{
	std::mt19937 rng(11);
	std::uniform_real_distribution<double> u(-1.0, 1.0);
	int checked = 0, sliding = 0;
	for (int k = 0; k < 200; ++k) {
		auto inertia = [&] {
			Mat3 l(u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng));
			return l * glm::transpose(l) + Mat3(0.2);
		};
		RigidBody a{5 + 60 * (u(rng) + 1), {u(rng), u(rng), u(rng)}, inertia()};
		RigidBody b{2 + 40 * (u(rng) + 1), {u(rng), u(rng), u(rng)}, inertia()};
		Contact c;
		c.point = {u(rng), u(rng), u(rng)};
		c.normal = glm::normalize(Vec3(u(rng), u(rng), u(rng)));
		Vec3 va(u(rng), u(rng), u(rng)), vb(u(rng), u(rng), u(rng));
		ResponseParams params{0.5 * (u(rng) + 1), k % 2 ? 0.3 : 5.0};
		auto r = respond(c, a, b, va, vb, params);
		double vn = glm::dot(vb - va, c.normal);
		ASSERT_EQ(r.has_value(), vn < 0.0) << k;
		if (!r)
			continue;
		++checked;
		sliding += r->sliding;
		// Linear momentum: mA dvA + mB dvB = 0.
		expectNear(a.mass * r->dvA + b.mass * r->dvB, Vec3(0), 1e-9, "linear momentum");
		// Angular momentum about the origin: sum of m c x dv + I dw = 0.
		Vec3 L = a.mass * glm::cross(a.centre, r->dvA) + a.inertia * r->dwA +
			 b.mass * glm::cross(b.centre, r->dvB) + b.inertia * r->dwB;
		expectNear(L, Vec3(0), 1e-9, "angular momentum");
		// Post-impact relative velocity of the contact points.
		Vec3 ra = c.point - a.centre, rb = c.point - b.centre;
		Vec3 va2 = va + r->dvA + glm::cross(r->dwA, ra);
		Vec3 vb2 = vb + r->dvB + glm::cross(r->dwB, rb);
		Vec3 rel = vb2 - va2;
		EXPECT_NEAR(glm::dot(rel, c.normal), -params.restitution * vn, 1e-9) << k;
		// Impulse inside the friction cone and pushing A away from B.
		double jn = -glm::dot(r->impulseOnA, c.normal);
		EXPECT_GT(jn, 0.0);
		Vec3 jt = -r->impulseOnA - jn * c.normal;
		EXPECT_LE(glm::length(jt), params.friction * jn + 1e-9) << k;
		if (!r->sliding) {
			Vec3 t = rel - glm::dot(rel, c.normal) * c.normal;
			EXPECT_NEAR(glm::length(t), 0.0, 1e-9) << "no slip";
		}
	}
	EXPECT_GT(checked, 60);
	EXPECT_GT(sliding, 5);
	EXPECT_LT(sliding, checked);
}

TEST(Collide, PunchOnAStandingBody)
{
	auto sa = body(1.75, 75), sb = body(1.70, 70);
	// A stands still; B's right arm is straight forward (towards A), hand
	// in A's chest, moving at 6 m/s towards A.
	model::Pose pa = standing(sa, {0, 1.0, 0}, 0);
	model::Posture mb;
	mb.rootRotation = Vec3(0, M_PI, 0); // facing -Z, towards A
	mb.joints[model::jointOfSegment(model::kRUpperArm)] = Vec3(0, M_PI / 2, 0);
	mb.joints[model::jointOfSegment(model::kLUpperArm)] = Vec3(0, 0, -1.3);
	// Place B so its right hand tip reaches 3 cm into A's chest capsule.
	mb.rootPosition = Vec3(0, 0.9, 1.0);
	model::Pose pb = model::forwardKinematics(sb, mb);
	auto capsA = model::collisionCapsules(sa, pa);
	auto capsB = model::collisionCapsules(sb, pb);
	const Capsule &chest = capsA[model::kChest];
	const Capsule &hand = capsB[model::kRHand];
	double chestFront = chest.a.z + chest.radius;
	double handFront = std::min(hand.a.z, hand.b.z) - hand.radius;
	Vec3 shift(chest.a.x - hand.b.x, (chest.a.y + chest.b.y) / 2 - hand.b.y, chestFront - 0.03 - handFront);
	mb.rootPosition += shift;
	model::Pose pb0 = model::forwardKinematics(sb, mb);
	model::Posture before = mb;
	before.rootPosition.z += 6.0 * 0.01;
	model::Pose pbPrev = model::forwardKinematics(sb, before);
	CharacterState a = characterState(sa, pa, pa, 0.01);
	CharacterState b = characterState(sb, pbPrev, pb0, 0.01);
	std::vector<Contact> scratch;
	auto hit = collide(a, b, scratch);
	ASSERT_TRUE(hit);
	EXPECT_EQ(hit->contact.segmentB, model::kRHand);
	EXPECT_TRUE(hit->contact.segmentA == model::kChest || hit->contact.segmentA == model::kAbdomen);
	// A is pushed backwards (-Z), B's hand forward (+Z) back out.
	EXPECT_LT(hit->response.onA.direction.z, -0.9);
	EXPECT_GT(hit->response.onB.direction.z, 0.9);
	// Arm (3.5 kg) against the whole body (75 kg), closing at 6 m/s,
	// e = 0.2: the impulse is near (1 + e) * 6 * (3.5 * 75 / 78.5) = 24 N s,
	// lower because the arm rotates about its centre.
	std::printf("punch: %s -> %s, %.2f N s\n", std::string(model::segmentName(hit->contact.segmentB)).c_str(),
		    std::string(model::segmentName(hit->contact.segmentA)).c_str(), hit->response.onA.impulse);
	EXPECT_GT(hit->response.onA.impulse, 8.0);
	EXPECT_LT(hit->response.onA.impulse, 26.0);
	// Moving apart again (B's hand withdrawing): no impulse.
	CharacterState bAway = characterState(sb, pb0, pbPrev, 0.01);
	EXPECT_FALSE(collide(a, bAway, scratch));
}
