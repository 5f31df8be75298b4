// control/coordinator.cpp - the avatar controller.
#include "control/coordinator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include "model/rotvec.hpp"
#include "solve/two_bone_ik.hpp"

namespace doppel::control {

using namespace model;

void MotionLibrary::addReaction(ReactionClip clip)
{
	index.add(clip.key);
	reactions.push_back(std::move(clip));
}

void MotionLibrary::setStandUp(MotionClip clip)
{
	std::tie(standUpStart, standUpEnd) = standUpSpan(clip);
	standUp = std::move(clip);
}

std::pair<double, double> standUpSpan(const MotionClip &clip)
{
	if (clip.frames.empty())
		return {0.0, 0.0};
	std::vector<double> h;
	h.reserve(clip.frames.size());
	double top = -1e9, low = 1e9;
	for (const Posture &m : clip.frames) {
		h.push_back(m.rootPosition.y);
		top = std::max(top, m.rootPosition.y);
		low = std::min(low, m.rootPosition.y);
	}
	size_t up = h.size() - 1;
	while (up > 0 && h[up - 1] >= 0.85 * top)
		--up;
	size_t rise = 0;
	while (rise < up && h[rise] < low + 0.1 * (top - low))
		++rise;
	const double ft = clip.frameTime;
	return {std::max(0.0, static_cast<double>(rise) * ft - 1.0),
		std::min(clip.duration(), static_cast<double>(up) * ft + 0.5)};
}

const char *phaseName(Phase p)
{
	switch (p) {
	case Phase::kNone:
		return "none";
	case Phase::k1:
		return "1";
	case Phase::k2:
		return "2";
	case Phase::k3:
		return "3";
	case Phase::kTransition:
		return "transition";
	}
	return "none";
}

const char *reactionTypeName(ReactionType t)
{
	switch (t) {
	case ReactionType::kNone:
		return nullptr;
	case ReactionType::kA:
		return "a";
	case ReactionType::kB:
		return "b";
	case ReactionType::kC:
		return "c";
	}
	return nullptr;
}

namespace {

// The detector's speed table from the walking motion in use, so that the
// avatar's feet cover the ground its stride does (walk_detector.hpp).
walk::DetectorOptions detectorOptions(const MotionLibrary &lib)
{
	walk::DetectorOptions o;
	if (lib.walk) {
		o.speedForCadence.clear();
		for (double c : {0.8, 1.0, 1.5, 2.0, 2.5, 2.8})
			o.speedForCadence.push_back({c, lib.walk->speedForCadence(c)});
	}
	return o;
}

} // namespace

AvatarController::AvatarController(const Skeleton &skel, const MotionLibrary &library, ControllerOptions options)
	: skel_(skel), lib_(library), opt_(options), dt_(1.0 / options.rate), leg_(legLength(skel)),
	  balance_(skel, options.contactHeight), detector_(detectorOptions(library))
{
	if (!(options.rate >= 100.0 && options.rate <= 10000.0))
		throw std::invalid_argument("controller rate must be 100 .. 10000 Hz");
	// Ankle above the soles in the neutral posture: leg length minus the
	// hip-to-ankle drop.
	{
		Pose p = forwardKinematics(skel_, Posture{});
		ankleHeight_ = leg_ - (p.position[kLThigh].y - p.position[kLFoot].y);
	}
}

void AvatarController::reset(double t, const Target &input)
{
	status_ = AvatarStatus{};
	r_ = Reaction{};
	anchorYaw_ = 0.0;
	anchorOffset_ = Vec3(0.0);
	havePrevInput_ = false;
	locked_ = {false, false};
	status_.t = t;
	status_.state.posture = input.posture;
	status_.state.velocity = Posture{};
	status_.pose = forwardKinematics(skel_, input.posture);
	status_.inputPose = status_.pose;
	balance_.reset();
	status_.balance = balance_.update(status_.pose, dt_);
	status_.heading = status_.balance.heading;
	lastCapture_ = input;
	detector_.reset();
	havePrevWalk_ = false;
}

void AvatarController::impact(const Impact &hit)
{
	applyImpact(status_.state, skel_, hit);
	// What the impact alone does to the XcoM: eq. 4 on the CoM's velocity
	// change, which for any impulse on a free body is J / m (the response
	// model's own velocity change of a light limb can be far larger);
	// balanceLost() judges against it.
	const Vec3 dv = hit.direction * (hit.impulse / skel_.mass);
	const Vec3 shift = Vec3(dv.x, 0.0, dv.z) * std::sqrt(leg_ / kGravity);
	impactShift_ = r_.type == ReactionType::kA ? impactShift_ + shift : shift;
	++status_.impacts;
	if (status_.walking) { // an impact ends the walk; track the player from here
		status_.walking = false;
		status_.walkBlend = 0.0;
		havePrevWalk_ = false;
		reanchor(lastCapture_, false);
	}
	if (r_.type == ReactionType::kNone || r_.type == ReactionType::kA) {
		r_ = Reaction{};
		r_.type = ReactionType::kA;
		r_.t0 = status_.t;
		// References for the player-recovery test: where avatar and
		// player stood at the impact.
		const Pose &a = status_.pose, &in = status_.inputPose;
		avatarRef_ = 0.5 * (a.position[kLFoot] + a.position[kRFoot]);
		inputRef_ = 0.5 * (in.position[kLFoot] + in.position[kRFoot]);
		avatarRefHeading_ = headingOf(a.rotation[kPelvis]);
		inputRefHeading_ = headingOf(in.rotation[kPelvis]);
		inputRefSupport_ = playerSupport(in);
		impactBalance_ = status_.balance;
	}
}

Target AvatarController::placeInput(const Target &capture) const
{
	Placement p;
	p.yaw = anchorYaw_;
	p.to = anchorOffset_;
	return p.apply(capture);
}

void AvatarController::reanchor(const Target &capture, bool releaseFeet)
{
	const Posture &a = status_.state.posture;
	const double ha = headingOf(rotvecToQuat(a.rootRotation));
	const double hi = headingOf(rotvecToQuat(capture.posture.rootRotation));
	anchorYaw_ = std::remainder(ha - hi, 2.0 * M_PI);
	const Vec3 turned = rotvecRotate(yawRotvec(anchorYaw_), capture.posture.rootPosition);
	anchorOffset_ = Vec3(a.rootPosition.x - turned.x, 0.0, a.rootPosition.z - turned.z);
	if (releaseFeet)
		locked_ = {false, false};
}

std::vector<Point2> AvatarController::playerSupport(const Pose &inputPose) const
{
	std::vector<Point2> hull = supportPolygon(skel_, inputPose, opt_.contactHeight);
	for (Point2 &p : hull) {
		Vec3 r = toHeadingFrame(inputRefHeading_, Vec3(p.x - inputRef_.x, 0.0, p.z - inputRef_.z));
		p = Point2{r.x, r.z};
	}
	return convexHull(std::move(hull));
}

bool AvatarController::playerSupportsXcom(const Pose &inputPose) const
{
	// The XcoM at the loss of balance (the search key's state): Hof's
	// capture point, where a step stops the fall. The avatar's current
	// XcoM follows the fall clip and runs away from any step.
	const Vec3 &x = r_.best.xcom;
	const Vec3 r = toHeadingFrame(avatarRefHeading_, Vec3(x.x - avatarRef_.x, 0.0, x.z - avatarRef_.z));
	const Point2 p{r.x, r.z};
	// The player's own movement must make the difference: the XcoM is
	// outside the base the player stood on at the impact and inside the
	// one the player stands on now.
	return !insideConvex(inputRefSupport_, p) && insideConvex(playerSupport(inputPose), p);
}

bool AvatarController::balanceLost() const
{
	const BalanceState &b = status_.balance;
	if (b.inside)
		return false;
	// Against where the XcoM would be without the impact: out by more than
	// that, by lostMargin. A walk's own momentum (the XcoM runs ahead of the
	// stance foot, and on when a hit stops the walk) is no loss of balance,
	// nor is a push too small to move the XcoM past the feet's margin.
	const Point2 x{b.xcom.x, b.xcom.z}, undisturbed{x.x - impactShift_.x, x.z - impactShift_.z};
	return outsideDistance(b.support, x) > outsideDistance(b.support, undisturbed) + opt_.lostMargin;
}

// Play reaction clip @clip from now (@t) on, its key frame at @atTime.
void AvatarController::startClip(int clip, double t, double atTime)
{
	const ReactionClip &c = lib_.reactions[static_cast<size_t>(clip)];
	r_.clip = clip;
	r_.clipOffset = c.keytimes.key - atTime;
	r_.clipStart = t;
	r_.place = alignPostures(c.motion.skeleton, c.motion.posture(t + r_.clipOffset), skel_, status_.state.posture);
	r_.p2 = c.keytimes.phase2 - r_.clipOffset;
	r_.p3 = c.keytimes.phase3 - r_.clipOffset;
	r_.end = c.keytimes.end - r_.clipOffset;
	r_.type = c.outcome == Outcome::kFall ? ReactionType::kC : ReactionType::kB;
	r_.searching = false;
}

void AvatarController::updateReaction(double t, const Target &capture)
{
	const WeightOptions &wo = opt_.weights;
	WeightPair w;
	Phase phase = Phase::kNone;
	switch (r_.type) {
	case ReactionType::kNone:
		break;
	case ReactionType::kA: {
		const BalanceState &b = status_.balance;
		if (!r_.searching && !r_.searched && balanceLost() && t - r_.t0 <= wo.aDuration && lib_.index.size() > 0) {
			r_.searching = true;
			r_.searchStart = status_.t;
			r_.best = b;
			r_.bestTime = status_.t;
		}
		if (r_.searching) {
			if (b.magnitude > r_.best.magnitude) {
				r_.best = b;
				r_.bestTime = status_.t;
			}
			if (t - r_.searchStart >= opt_.searchWindow) {
				const BalanceKey query = reactionKey(r_.best, impactBalance_);
				const int found = lib_.index.nearest(query);
				// A clip that recovers without a step says this impact is
				// recovered in the active control phase: type (a) goes on
				// without a reactive motion (section 5: (a) uses none).
				if (found >= 0 && lib_.reactions[static_cast<size_t>(found)].outcome != Outcome::kRecover)
					startClip(found, t, r_.bestTime);
				r_.searching = false;
				r_.searched = true;
			}
		}
		if (r_.type == ReactionType::kA) {
			if (t - r_.t0 >= wo.aDuration && !r_.searching) {
				r_ = Reaction{};
				break;
			}
			w = reactionWeights(ReactionType::kA, wo, t, r_.t0, 0.0, 0.0);
			phase = Phase::k1;
			break;
		}
		[[fallthrough]];
	}
	case ReactionType::kB:
	case ReactionType::kC: {
		if (r_.type == ReactionType::kC && opt_.playerRecovery && !r_.recovered && t < r_.p3) {
			r_.recoveryFor = playerSupportsXcom(status_.inputPose) ? r_.recoveryFor + dt_ : 0.0;
			if (r_.recoveryFor >= opt_.recoveryHold) {
				// The player stepped under the avatar's XcoM: recover from
				// here, blending back to the input.
				r_.recovered = true;
				r_.type = ReactionType::kB;
				r_.p3 = t + wo.blend;
				r_.p2 = std::min(r_.p2, t);
			}
		}
		if (r_.type == ReactionType::kB && !r_.reanchored && t >= r_.p3 - wo.blend) {
			reanchor(capture);
			r_.reanchored = true;
		}
		if (r_.type == ReactionType::kB && t >= r_.p3) {
			r_ = Reaction{};
			break;
		}
		if (r_.type == ReactionType::kC && t >= r_.end) {
			if (lib_.standUp) {
				r_.standingUp = true;
				r_.s1 = t + lib_.standUpEnd - lib_.standUpStart;
				r_.standOffset = lib_.standUpStart - t;
				r_.standPlace = alignPostures(lib_.standUp->skeleton, lib_.standUp->posture(lib_.standUpStart),
							      skel_, status_.state.posture);
				r_.type = ReactionType::kNone;
				r_.clip = -1;
			} else { // no stand-up clip: back to the input from where it lies
				reanchor(capture);
				r_ = Reaction{};
				break;
			}
		} else {
			w = reactionWeights(r_.type, wo, t, r_.clipStart, r_.p3, r_.end);
			phase = t < r_.p2 ? Phase::k1 : t < r_.p3 ? Phase::k2 : Phase::k3;
			break;
		}
	}
	}
	if (r_.standingUp) {
		if (!r_.reanchored && t >= r_.s1 - wo.blend) {
			reanchor(capture);
			r_.reanchored = true;
		}
		if (t >= r_.s1) {
			r_ = Reaction{};
			w = WeightPair{};
			phase = Phase::kNone;
		} else {
			w = transitionWeights(wo, t, r_.s1);
			phase = Phase::kTransition;
		}
	}
	status_.phase = phase;
	// The stand-up is the end of a type (c) reaction.
	status_.type = r_.standingUp ? ReactionType::kC : r_.type;
	status_.clip = r_.clip;
	status_.standingUp = r_.standingUp;
	status_.recoveredByPlayer = r_.recovered;
	for (int p = 0; p < kPartCount; ++p) {
		double wi = w.input;
		if (p != kPartLower && (phase == Phase::k1 || phase == Phase::k2 || phase == Phase::k3))
			wi = eq6(wi, inputSpeedSum_, wo.speedThreshold);
		if (p == kPartLower && r_.recovered)
			wi = 1.0;
		status_.input[static_cast<size_t>(p)] = wi;
		status_.system[static_cast<size_t>(p)] = (r_.clip >= 0 || r_.standingUp) ? w.reactive : 0.0;
	}
}

void AvatarController::lockFeet(const Posture &target, const Posture &before)
{
	const Pose tp = forwardKinematics(skel_, target);
	Pose &pose = status_.pose;
	Posture &m = status_.state.posture;
	const std::array<int, 2> thigh{kLThigh, kRThigh};
	for (size_t side = 0; side < 2; ++side) {
		const int th = thigh[side], sh = th + 1, ft = th + 2;
		const Vec3 a = pose.position[ft], ta = tp.position[ft];
		const Vec3 tv = (ta - prevTargetAnkle_[side]) / dt_;
		const bool first = !haveTargetAnkle_;
		prevTargetAnkle_[side] = ta;
		// The target foot's local floor: its lowest height lately (rising
		// at footFloorRise), never below the standing ankle height. A
		// target whose stance foot does not reach the floor (a blended
		// walk) still has its stance locked.
		footFloor_[side] = first ? std::max(ta.y, ankleHeight_)
					 : std::max(ankleHeight_, std::min(ta.y, footFloor_[side] + opt_.footFloorRise * dt_));
		const double lift = footFloor_[side] + opt_.footContactLift;
		if (locked_[side]) {
			if (ta.y > lift || glm::length(ta - lockAt_[side]) > opt_.footReleaseDistance) {
				locked_[side] = false;
			} else if (!status_.walking) {
				// A lock taken while the target was still blending creeps
				// to where the target foot now stands (at footCreep), so
				// the leg ends on the target's angles.
				const Vec3 off = ta - lockAt_[side];
				const double len = glm::length(off), step = opt_.footCreep * dt_;
				lockAt_[side] += len > step ? off * (step / len) : off;
				lockRot_[side] = glm::slerp(lockRot_[side], tp.rotation[ft], std::min(1.0, 4.0 * dt_));
			}
		} else if (!first && a.y < lift && ta.y < lift && std::hypot(tv.x, tv.z) < opt_.footContactSpeed &&
			   glm::length(a - ta) < opt_.footLockReach) {
			// Lock where the target foot stands, so that the leg ends up
			// on the input's joint angles, not on wherever the avatar's
			// foot happened to touch down.
			locked_[side] = true;
			lockAt_[side] = ta;
			lockRot_[side] = tp.rotation[ft];
		}
		if (!locked_[side])
			continue;
		solve::TwoBoneChain chain{skel_.offset[sh], skel_.offset[ft], Vec3(0.0, 0.0, -1.0), 2.6};
		const Vec3 hip = pose.position[th];
		// The knee points where the target's knee points, so the leg
		// converges on the target's swivel instead of keeping its own.
		const Vec3 pole = tp.position[sh] - 0.5 * (tp.position[th] + tp.position[ft]);
		const solve::TwoBoneResult res = solve::solveTwoBone(chain, hip, lockAt_[side], pole);
		if (!res.reached) {
			locked_[side] = false;
			continue;
		}
		const Quat footWorld = lockRot_[side]; // the sole stays where it stands
		const int jt = jointOfSegment(th), js = jointOfSegment(sh), jf = jointOfSegment(ft);
		m.joints[jt] = quatToRotvec(glm::inverse(pose.rotation[kPelvis]) * res.upper);
		m.joints[js] = quatToRotvec(glm::inverse(res.upper) * res.lower);
		m.joints[jf] = quatToRotvec(glm::inverse(res.lower) * footWorld);
		for (int j : {jt, js, jf})
			status_.state.velocity.joints[j] = rotvecCompose(m.joints[j], -before.joints[j]) / dt_;
		pose = forwardKinematics(skel_, m);
	}
	haveTargetAnkle_ = true;
	status_.footLocked = locked_;
}

bool AvatarController::updateWalk(const Target &capture, Target *walkTarget)
{
	const walk::WalkStatus &ws = status_.walk;
	const bool free = r_.type == ReactionType::kNone && !r_.standingUp;
	if (!lib_.walk || !free) {
		status_.walking = false;
		status_.walkBlend = 0.0;
		havePrevWalk_ = false;
		return false;
	}
	if (ws.walking && !status_.walking) {
		status_.walking = true;
		walkRoot_ = Vec3(status_.state.posture.rootPosition.x, 0.0, status_.state.posture.rootPosition.z);
		walkHeading_ = status_.heading;
		havePrevWalk_ = false;
	}
	if (!status_.walking)
		return false;
	const double rate = dt_ / opt_.walkBlend;
	status_.walkBlend = ws.walking ? std::min(1.0, status_.walkBlend + rate) : std::max(0.0, status_.walkBlend - rate);
	if (status_.walkBlend <= 0.0 && !ws.walking) {
		status_.walking = false;
		havePrevWalk_ = false;
		reanchor(capture, false);
		return false;
	}
	const double speed = ws.walking ? ws.speed : ws.speed * status_.walkBlend;
	const walk::RootMotion rm = walk::rootMotion(walkHeading_, speed, ws.turn, dt_);
	walkRoot_ += rm.displacement;
	walkHeading_ += rm.headingChange;
	const walk::WalkSample sample = lib_.walk->sample(ws.genericTime, speed, ws.turn);
	walkTarget->posture = walk::placeInWorld(sample.posture, walkRoot_, walkHeading_);
	walkTarget->velocity = havePrevWalk_ ? model::postureVelocity(prevWalkTarget_, walkTarget->posture, dt_)
					     : Posture{};
	prevWalkTarget_ = walkTarget->posture;
	havePrevWalk_ = true;
	// The player is tracked from where the avatar walks.
	reanchor(capture, false);
	return true;
}

const AvatarStatus &AvatarController::step(const Target &capture,
					   const std::array<double, kSegmentCount> *confidence)
{
	const double t = status_.t + dt_;
	status_.walk = detector_.update(t, forwardKinematics(skel_, capture.posture), confidence);
	lastCapture_ = capture;
	Target in = placeInput(capture);
	status_.inputPose = forwardKinematics(skel_, in.posture);
	{
		const Pose &ip = status_.inputPose;
		const std::array<Vec3, 3> ends{ip.position[kLHand], ip.position[kRHand], ip.position[kHead]};
		double sum = 0.0;
		for (size_t i = 0; i < 3; ++i) {
			if (havePrevInput_)
				sum += glm::length(ends[i] - prevInputEnd_[i]) / dt_;
			prevInputEnd_[i] = ends[i];
		}
		// Low-passed (time constant speedSmoothing): the finite
		// differences of a solved posture carry the marker noise.
		const double a = havePrevInput_ ? std::min(1.0, dt_ / opt_.speedSmoothing) : 1.0;
		inputSpeedSum_ += a * (sum - inputSpeedSum_);
		havePrevInput_ = true;
	}
	const double yaw0 = anchorYaw_;
	const Vec3 off0 = anchorOffset_;
	updateReaction(t, capture);
	if (anchorYaw_ != yaw0 || anchorOffset_ != off0) {
		in = placeInput(capture);
		status_.inputPose = forwardKinematics(skel_, in.posture);
	}

	Target sys;
	bool haveSys = false;
	if (updateWalk(capture, &sys)) {
		haveSys = true;
		in = placeInput(capture);
		status_.inputPose = forwardKinematics(skel_, in.posture);
		const double b = status_.walkBlend;
		const double g = eq6(1.0 - status_.walk.scores.armSwing, inputSpeedSum_, opt_.weights.speedThreshold);
		for (int p = 0; p < kPartCount; ++p) {
			const double wi = p == kPartLower ? 1.0 - b : 1.0 - b * (1.0 - g);
			status_.input[static_cast<size_t>(p)] = wi;
			status_.system[static_cast<size_t>(p)] = 1.0 - wi;
		}
	} else if (r_.standingUp && lib_.standUp) {
		sys = r_.standPlace.apply(lib_.standUp->sample(t + r_.standOffset));
		haveSys = true;
	} else if (r_.clip >= 0) {
		const ReactionClip &c = lib_.reactions[static_cast<size_t>(r_.clip)];
		sys = r_.place.apply(c.motion.sample(t + r_.clipOffset));
		haveSys = true;
	}
	const Posture before = status_.state.posture;
	const Posture aIn = trackingAcceleration(status_.state, in, opt_.gains);
	const Posture aSys = haveSys ? trackingAcceleration(status_.state, sys, opt_.gains) : Posture{};
	integrate(status_.state, blendAccelerations(aIn, status_.input, aSys, status_.system), dt_);
	status_.t = t;
	status_.pose = forwardKinematics(skel_, status_.state.posture);

	// The blended target, for the feet: each part's targets weighted by
	// the controllers' shares.
	PartWeights share{};
	for (size_t p = 0; p < kPartCount; ++p) {
		const double s = status_.input[p] + status_.system[p];
		share[p] = haveSys && s > 1e-9 ? status_.system[p] / s : 0.0;
	}
	lockFeet(haveSys ? blendPostures(in.posture, sys.posture, share) : in.posture, before);

	status_.balance = balance_.update(status_.pose, dt_);
	status_.heading = status_.balance.heading;
	return status_;
}

} // namespace doppel::control
