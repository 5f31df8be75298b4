// physics/collision.hpp - collision between two characters of the human
// model (Oshita 2006 section 3.1, issue 11 item 2): capsule-capsule contact
// detection and the impulse response after Moore & Wilhelms 1988 (paper
// ref. 9).
//
// Bodies. At the instant of an impact each character is treated as one rigid
// body, the "effective body" of the struck segment (EffectiveBody): for a
// limb segment (clavicle, upper arm .. hand, thigh .. toe) the whole limb
// from its root segment to its tip, locked rigid (an arm weighs ~5 %, a leg
// ~20 % of the body); for the pelvis, abdomen, chest and head the whole
// body, locked rigid. Its mass is the sum of the segments' de Leva mass
// fractions times Skeleton::mass, its centre the mass-weighted centre, its
// inertia the sum of each segment's inertia (a uniform solid cylinder
// along the segment's capsule axis, radius = the capsule radius) moved to
// that centre by the parallel-axis theorem.
//
// Response. Moore & Wilhelms write the impact of two rigid bodies as 15
// linear equations in 15 unknowns: the impulse R (3) and the changes of the
// linear and angular velocities of both bodies (4 x 3), from linear and
// angular momentum (m dv = R, I dw = r x R for body A, the negatives for B)
// and three contact conditions on the relative velocity of the contact
// points afterwards (normal part = -e times before; tangential part zero,
// no slip). Eliminating the 12 velocity changes leaves the 3x3 system
// K R = du with K = (1/mA + 1/mB) 1 - [rA]x IA^-1 [rA]x - [rB]x IB^-1 [rB]x,
// which is what respond() solves. When the no-slip impulse lies outside
// the friction cone (|R_t| > mu R_n) the contact slides instead: R =
// j (n - mu t), t the direction of the sliding velocity, j from the
// normal condition alone. A contact whose points are not approaching
// (relative normal velocity >= 0) gets no impulse.
//
// Units: metres, seconds, kilograms; impulses in N*s. All functions are pure.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::physics {

using model::Mat3;
using model::Vec3;

// Closest points of the segments p0-p1 and q0-q1: onP = p0 + s (p1 - p0),
// onQ = q0 + t (q1 - q0), s and t in [0, 1]. Degenerate segments (zero
// length) are points. For parallel segments the pair chosen is the one at
// the middle of the overlap of their projections (so a contact point is
// centred on the touching region, not at an end).
struct SegmentClosest {
	Vec3 onP, onQ;
	double s = 0.0, t = 0.0;
	double distance = 0.0;
};
SegmentClosest closestPoints(const Vec3 &p0, const Vec3 &p1, const Vec3 &q0, const Vec3 &q1);

// One contact between capsule a (of character A) and capsule b (of
// character B).
struct Contact {
	int segmentA = -1, segmentB = -1; // model::Segment ids (-1 when unknown)
	Vec3 pointA{0.0};  // surface point of capsule a deepest in b, world
	Vec3 pointB{0.0};  // surface point of capsule b deepest in a, world
	Vec3 point{0.0};   // contact point: midway between pointA and pointB
	Vec3 normal{0.0};  // unit, from A towards B
	double depth = 0.0; // penetration, m (> 0 overlapping, 0 touching)
};

// Contact of two capsules, or nullopt when they are separated (distance of
// the axes > ra + rb). Touching (distance == ra + rb) counts as a contact
// with depth 0. When the axes intersect (normal undefined) the normal is
// the one perpendicular to both axes pointing from a's centre to b's
// centre side, or, for parallel / point axes, the direction between the
// capsule centres, or +Z as the last resort; it is always unit.
std::optional<Contact> capsuleContact(const model::Capsule &a, const model::Capsule &b,
				      int segmentA = -1, int segmentB = -1);

// All contacts between the capsules of two characters (20 x 20 pairs),
// deepest first (ties by segmentA then segmentB). Clears and fills @out
// (reuse it to avoid allocation).
using Capsules = std::array<model::Capsule, model::kSegmentCount>;
void detectContacts(const Capsules &a, const Capsules &b, std::vector<Contact> &out);

// A rigid body at the moment of impact.
struct RigidBody {
	double mass = 0.0;   // kg, > 0
	Vec3 centre{0.0};    // centre of mass, world
	Mat3 inertia{1.0};   // about the centre, world axes, kg m^2, symmetric positive definite
};
// The segments that make up a segment's effective body (see the top of this
// file): the limb, or the whole body for trunk and head. Returns a mask.
std::array<bool, model::kSegmentCount> effectiveSegments(int segment);
// Mass, centre and inertia of the given segments of a posed skeleton,
// locked rigid. Segments with zero mass fraction (clavicles, toes) add no
// mass. With no massive segment the result has mass 0 (respond() then
// treats that character as immovable).
RigidBody lockedBody(const model::Skeleton &skel, const model::Pose &pose,
		     const std::array<bool, model::kSegmentCount> &segments);
// Where model::centreOfMass puts segment s's centre of mass: this fraction
// of the way from the segment origin to its tip.
double segmentCentreFraction(int segment);
// Inertia about its centre of a uniform solid cylinder of @mass along
// @axis (its full length vector, any frame) with @radius; a sphere of that
// radius for a zero-length axis. Same frame as @axis.
Mat3 cylinderInertia(double mass, const Vec3 &axis, double radius);
// lockedBody(skel, pose, effectiveSegments(segment)).
RigidBody effectiveBody(const model::Skeleton &skel, const model::Pose &pose, int segment);

struct ResponseParams {
	double restitution = 0.2; // e in [0, 1]: human bodies are soft
	double friction = 0.5;    // mu >= 0 (tangential impulse limit)
};

// The impact one character receives: an impulse at a point of a segment.
// Matches the HITS.jsonl line {"segment", "direction", "impulse"}.
struct Impact {
	int segment = -1;       // model::Segment
	Vec3 point{0.0};        // world
	Vec3 direction{0.0};    // unit, world: the direction of the impulse on this body
	double impulse = 0.0;   // N*s, >= 0
};

// The result of respond(): the impulse on A (B receives -R) and the
// velocity changes of both effective bodies.
struct Response {
	Vec3 impulseOnA{0.0};             // R applied to A at the contact point, N*s
	Vec3 dvA{0.0}, dwA{0.0};          // change of A's linear (m/s) and angular (rad/s) velocity
	Vec3 dvB{0.0}, dwB{0.0};
	bool sliding = false;             // the friction limit was hit
	double approachSpeed = 0.0;       // -(relative normal velocity) before, m/s, > 0
	Impact onA, onB;
};

// Impulse for one contact of two rigid bodies. @velA / @velB: velocity of
// the contact point as part of A / B before the impact (world, m/s). Returns
// nullopt when the points are not approaching (relative normal velocity
// (velB - velA) . normal >= 0) or both bodies are immovable (mass 0). A
// body with mass 0 is immovable (infinite mass; its velocity changes are 0).
std::optional<Response> respond(const Contact &contact, const RigidBody &a, const RigidBody &b,
				const Vec3 &velA, const Vec3 &velB, const ResponseParams &params = {});

// The state of one character needed by collide(): its skeleton, pose and
// per-segment velocities (world): the linear velocity of each segment
// origin and each segment's angular velocity.
struct CharacterState {
	const model::Skeleton *skeleton = nullptr; // borrowed, not null
	model::Pose pose;
	std::array<Vec3, model::kSegmentCount> linearVelocity{};
	std::array<Vec3, model::kSegmentCount> angularVelocity{};
};
// Segment velocities by finite difference of two poses dt apart (dt > 0),
// state at @current.
CharacterState characterState(const model::Skeleton &skel, const model::Pose &previous,
			      const model::Pose &current, double dt);
// Velocity of a world point moving with segment s.
Vec3 pointVelocity(const CharacterState &c, int segment, const Vec3 &point);

// Full detection and response between two characters: of the contacts whose
// points approach each other, the deepest one (one impact per call, i.e.
// per controller step) gets the impulse of respond() on the effective
// bodies of its two segments. nullopt when nothing touches or every contact
// is separating. @scratch is reused for the contact list.
struct Collision {
	Contact contact;
	Response response;
};
std::optional<Collision> collide(const CharacterState &a, const CharacterState &b,
				 std::vector<Contact> &scratch, const ResponseParams &params = {});

} // namespace doppel::physics
