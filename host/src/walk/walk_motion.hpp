// walk/walk_motion.hpp - the walking motion of Oshita 2006 section 6.1: a
// walk or run blended from example clips, time-warped to a generic time
// (Park, Shin & Shin 2002) and parameterised by speed and turn rate.
//
// Keytimes are not set by hand: detectFootContacts() finds each foot's
// ground contacts in a clip (foot low and slow, relative to the clip's own
// floor), and the example's cycle runs from one foot's strike to its next,
// with the other foot's strike between them. Generic time g in [0, 1) maps
// piecewise linearly onto each example's cycle: g = 0 right strike, g = 0.5
// left strike, g = 1 the next right strike (a cycle that begins with the
// left foot begins at g = 0.5 and wraps). Walks and runs share these two
// keytimes (their other events, toe-offs, come in a different order), so
// they blend in phase.
//
// The examples are retargeted to the avatar's skeleton (retargetPosture).
// Each example's speed (horizontal root travel over the cycle / its
// duration, scaled by the avatar's leg over the clip's), turn rate
// (heading change / duration) and cadence are measured when the WalkMotion
// is built. Its postures are stored in the example's moving heading frame:
// the pelvis at x = z = 0 facing +Z apart from the stride's own sway and
// twist, the hip joints' height as a fraction of the clip's leg length;
// the small mismatch between the cycle's two ends is spread over it so the
// loop closes.
//
// Blending: the straight examples (|turn| below turnExampleMin) sorted by
// speed, linear between the two that bracket the requested speed (clamped
// at the slowest and fastest); then the turning example on the requested
// side mixed in by |turn| / its turn rate (at most 1), faded out as the
// speed moves away from the turning example's speed (turnSpeedBand).
// Rotations are blended as normalised, sign-aligned quaternion sums.
//
// The avatar's travel is not taken from the clips: rootMotion() moves it
// by exactly the requested speed and turn, so the avatar goes where the
// detector says.
//
// Pure: the clips come in as postures (load them with io::MappedClip; see
// README.md). Construction validates them and throws std::invalid_argument
// naming the clip and the problem.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::walk {

using model::Vec3;

// One example clip: postures of its own skeleton at a fixed frame time.
struct ExampleClip {
	std::string name;
	double frameTime = 1.0 / 120.0; // seconds
	model::Skeleton skeleton;
	std::vector<model::Posture> frames;
};

// The example clips Doppel ships (data/motions/cmu/NAME.bvh, CMU Graphics
// Lab Motion Capture Database, mocap.cs.cmu.edu): walks 16_47, 08_04,
// 132_17, the left turn 16_27, the right turn 16_20, the runs 09_01 and
// 16_36.
std::vector<std::string> defaultExampleNames();

// A foot's ground contact, [begin, end) in seconds from the clip start.
struct Contact {
	double begin = 0.0, end = 0.0;
};

struct ContactOptions {
	double heightMargin = 0.04;  // m above the point's local floor
	double floorWindow = 0.75;   // s either side: the local floor is the lowest height in it
	double maxSpeed = 0.6;       // m/s, horizontal speed of the foot
	double minContactSeconds = 0.06; // shorter contacts are dropped
	double minGapSeconds = 0.06;     // shorter gaps are closed
};

// Contacts of the left (index 0) and right (index 1) foot. A foot is on
// the ground while its ankle or its toe base is within heightMargin of that
// point's lowest height within floorWindow and moves horizontally slower
// than maxSpeed (a local floor: takes drift in height, floors slope).
std::array<std::vector<Contact>, 2> detectFootContacts(const model::Skeleton &skeleton,
						       const std::vector<model::Posture> &frames,
						       double frameTime, const ContactOptions &options = {});

// What was measured on one example.
struct ExampleInfo {
	std::string name;
	int firstFoot = 1;    // the cycle runs from this foot's strike (0 left, 1 right)
	double cycleBegin = 0.0, cycleEnd = 0.0; // ... to its next strike, s from the clip start
	double middleStrike = 0.0;                // the other foot's strike between, s
	double speed = 0.0;   // m/s, scaled to the avatar's legs (x avatar leg / clip leg)
	double turn = 0.0;    // rad/s, + = left
	double cadence = 0.0; // steps/s (2 / cycle duration)
	bool running = false; // a flight phase: both feet off the ground in the cycle
	double legLength = 0.0; // hip height of the clip's skeleton standing, m
};

struct WalkMotionOptions {
	ContactOptions contacts{};
	double turnExampleMin = 0.25;  // rad/s: examples turning faster are turning examples
	double turnSpeedBand = 1.0;    // m/s: turn examples fade out over this speed difference
	double minFlightSeconds = 0.04; // both feet off the ground this long = a run
	// The avatar the motion is for: strides and the hip height scale with
	// its leg length (thigh + shin + ankle height) and the pelvis sits on
	// its hip joints. Its skeleton if given; else a 1.70 m generic adult
	// (model::makeSkeleton({})) scaled to avatarLegLength if that is
	// above 0, or as it is.
	std::optional<model::Skeleton> avatar;
	double avatarLegLength = 0.0;
};

// A sampled walking posture.
struct WalkSample {
	// Pelvis at x = z = 0, facing +Z up to the stride's sway; every joint
	// blended (the lower body and pelvis are what section 6.3 tracks).
	model::Posture posture;
	double stridePeriod = 0.0; // s, the blended examples' cycle duration
	double runWeight = 0.0;    // 0 = all walking examples .. 1 = all running
	std::vector<double> weights; // per example, sums to 1
};

// The same motion on another skeleton: every bone of @to points where the
// corresponding bone of @from points in @m (segment world rotations turned
// by the fixed rotation between the two skeletons' rest bones: the CMU
// skeletons' legs, for one, rest 20 degrees out from our straight-down
// neutral). The root position and rotation are kept; segments with several
// children (pelvis, chest) keep their orientation.
model::Posture retargetPosture(const model::Posture &m, const model::Skeleton &from, const model::Skeleton &to);

// The avatar's travel over one step.
struct RootMotion {
	Vec3 displacement{0.0}; // world, horizontal
	double headingChange = 0.0; // rad, + = left
};
// Travel at @speed (m/s, along the heading) turning at @turn (rad/s) for
// @dt seconds from @heading (rad about +Y, 0 = facing +Z): an arc.
RootMotion rootMotion(double heading, double speed, double turn, double dt);
// A sampled posture placed in the world: the pelvis moved to
// (root.x, its own height, root.z) plus the sample's sway rotated by
// @heading, and the whole body turned by @heading about +Y.
model::Posture placeInWorld(const model::Posture &local, const Vec3 &root, double heading);

class WalkMotion {
public:
	// Throws std::invalid_argument "walk: CLIP: PROBLEM" when a clip has
	// fewer than 2 frames, a non-positive frame time, or no complete cycle
	// (two strikes of one foot with one of the other between), and when no
	// clip is a straight example.
	explicit WalkMotion(std::vector<ExampleClip> clips, WalkMotionOptions options = {});

	const std::vector<ExampleInfo> &examples() const { return info_; }
	// Blend at generic time @genericTime (wrapped into [0, 1)) for a
	// speed (m/s) and turn rate (rad/s, + = left). A negative speed walks
	// backwards: the walk of that speed played in reverse (generic time
	// 1 - g), so keep the generic time running forwards.
	WalkSample sample(double genericTime, double speed, double turn) const;
	// The speed (m/s) at which the blended stride, taken at @stepsPerSecond
	// (2 steps per stride), covers the ground it travels: use it for
	// DetectorOptions::speedForCadence so the feet do not slide.
	double speedForCadence(double stepsPerSecond) const;
	// Speed range of the straight examples.
	double minSpeed() const { return minSpeed_; }
	double maxSpeed() const { return maxSpeed_; }

private:
	struct Example {
		ExampleInfo info;
		// Heading-frame postures evenly spaced in generic time from g = 0:
		// the pelvis sway scaled to the avatar and the hip joints' height
		// as a fraction of the clip's leg length, and the root and joint
		// rotations as quaternions (index 0 the root, 1 + j joint j), so
		// that a sample is one weighted sum.
		std::vector<Vec3> rootPosition;
		std::vector<std::array<model::Quat, model::kJointCount + 1>> rotation;
	};
	std::vector<double> blendWeights(double speed, double turn) const;

	WalkMotionOptions options_;
	std::vector<Example> examples_;
	std::vector<ExampleInfo> info_;
	std::vector<int> straight_; // indices of the straight examples, by speed
	int leftTurn_ = -1, rightTurn_ = -1;
	double minSpeed_ = 0.0, maxSpeed_ = 0.0;
	double legLength_ = 0.0;
	model::Skeleton avatar_;
	std::array<Vec3, 2> avatarHips_{}; // hip joint offsets in the avatar's pelvis frame
};

} // namespace doppel::walk
