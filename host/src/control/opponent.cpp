// control/opponent.cpp - the autonomous opponent.
#include "control/opponent.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "control/balance.hpp"
#include "model/rotvec.hpp"
#include "physics/collision.hpp"

namespace doppel::control {

using namespace model;

namespace {

// Ping-pong through [a, b] (no jump when a guard loop wraps).
double pingPong(double u, double a, double b)
{
	const double len = b - a;
	if (len <= 0.0)
		return a;
	double m = std::fmod(u, 2.0 * len);
	return a + (m <= len ? m : 2.0 * len - m);
}

double handSpeedRel(const std::vector<Pose> &poses, size_t i, int hand, double h)
{
	const Vec3 a = poses[i - 1].position[hand] - poses[i - 1].position[kPelvis];
	const Vec3 b = poses[i + 1].position[hand] - poses[i + 1].position[kPelvis];
	return glm::length(b - a) / (2.0 * h);
}

} // namespace

std::vector<AttackWindow> findAttacks(const MotionClip &clip, double attackSpeed)
{
	std::vector<AttackWindow> out;
	const size_t n = clip.frames.size();
	if (n < 3)
		return out;
	std::vector<Pose> poses;
	poses.reserve(n);
	for (const Posture &m : clip.frames)
		poses.push_back(forwardKinematics(clip.skeleton, m));
	std::vector<double> speed(n, 0.0);
	for (size_t i = 1; i + 1 < n; ++i)
		speed[i] = std::max(handSpeedRel(poses, i, kLHand, clip.frameTime),
				    handSpeedRel(poses, i, kRHand, clip.frameTime));
	double lastPeak = -1e9;
	for (size_t i = 2; i + 2 < n; ++i) {
		if (speed[i] < attackSpeed || speed[i] < speed[i - 1] || speed[i] < speed[i + 1])
			continue;
		const double t = static_cast<double>(i) * clip.frameTime;
		if (t - lastPeak < 0.5)
			continue;
		lastPeak = t;
		AttackWindow w{std::max(0.0, t - 0.45), std::min(clip.duration(), t + 0.35)};
		if (w.end - w.start > 0.3)
			out.push_back(w);
	}
	return out;
}

Opponent::Opponent(const MotionClip &clip, const Skeleton &skel, OpponentOptions options,
		   const walk::WalkMotion *walk)
	: clip_(clip), skel_(skel), options_(options), attacks_(findAttacks(clip, options.attackSpeed)),
	  rng_(options.seed), walk_(walk)
{
	if (attacks_.empty())
		throw std::invalid_argument("clip '" + clip.name + "' has no attack (no hand faster than " +
					    std::to_string(options.attackSpeed) + " m/s)");
	guard_ = AttackWindow{0.0, std::clamp(attacks_.front().start, 0.3, 1.0)};
	floor_ = Vec3(options_.start.x, 0.0, options_.start.z);
	yaw_ = M_PI; // facing -Z, towards the avatar's start
	Posture first = clip_.posture(guard_.start);
	place_.yaw = yaw_ - headingOf(rotvecToQuat(first.rootRotation));
	place_.from = Vec3(first.rootPosition.x, 0.0, first.rootPosition.z);
	place_.to = floor_;
	place_.scale = legLength(skel_) / legLength(clip_.skeleton);
	state_.posture = place_.apply(first);
	pose_ = forwardKinematics(skel_, state_.posture);
	walkRoot_ = floor_;
	walkHeading_ = yaw_;
	modeEnd_ = 0.0;
}

void Opponent::startMode(Mode m, double t, const Pose &avatarPose)
{
	mode_ = m;
	modeStart_ = t;
	attack_ = -1;
	floor_ = Vec3(pose_.position[kPelvis].x, 0.0, pose_.position[kPelvis].z);
	const Vec3 to = avatarPose.position[kPelvis] - floor_;
	yaw_ = std::atan2(to.x, to.z);
	switch (m) {
	case Mode::kAttack:
		attack_ = static_cast<int>(rng_() % attacks_.size());
		clipStart_ = attacks_[static_cast<size_t>(attack_)].start;
		modeEnd_ = t + attacks_[static_cast<size_t>(attack_)].end - clipStart_;
		break;
	case Mode::kWait: {
		const uint64_t steps = 1000;
		const double u = static_cast<double>(rng_() % (steps + 1)) / static_cast<double>(steps);
		clipStart_ = guard_.start;
		modeEnd_ = t + options_.pauseMin + u * (options_.pauseMax - options_.pauseMin);
		break;
	}
	case Mode::kApproach:
		clipStart_ = guard_.start;
		modeEnd_ = t + 1e9; // until in range
		walkRoot_ = floor_;
		walkHeading_ = headingOf(pose_.rotation[kPelvis]);
		haveWalkPrev_ = false;
		break;
	}
	Posture c = clip_.posture(clipStart_);
	place_.yaw = yaw_ - headingOf(rotvecToQuat(c.rootRotation));
	place_.from = Vec3(c.rootPosition.x, 0.0, c.rootPosition.z);
	place_.to = floor_;
}

std::optional<Impact> Opponent::step(double t, double dt, const Skeleton &avatarSkel, const Pose &avatarPose)
{
	const Vec3 toAvatar = avatarPose.position[kPelvis] - pose_.position[kPelvis];
	const double dist = std::hypot(toAvatar.x, toAvatar.z);
	if (t >= modeEnd_ || (mode_ == Mode::kApproach && dist <= options_.attackRange)) {
		// attack -> wait -> approach (while out of range) -> attack.
		const Mode next = mode_ == Mode::kAttack ? Mode::kWait
				  : dist > options_.attackRange ? Mode::kApproach
								: Mode::kAttack;
		startMode(next, t, avatarPose);
	}
	double clipT = mode_ == Mode::kAttack ? clipStart_ + (t - modeStart_)
					      : pingPong(t - modeStart_, guard_.start, guard_.end);
	if (mode_ == Mode::kApproach && dist > options_.attackRange) {
		// Glide towards the avatar, turning to face it.
		const double stepLen = std::min(options_.walkSpeed * dt, dist - options_.attackRange);
		place_.to += Vec3(toAvatar.x, 0.0, toAvatar.z) / dist * stepLen;
		const double want = std::atan2(toAvatar.x, toAvatar.z);
		double dyaw = std::remainder(want - yaw_, 2.0 * M_PI);
		dyaw = std::clamp(dyaw, -2.0 * dt, 2.0 * dt);
		yaw_ += dyaw;
		place_.yaw += dyaw;
	}
	Target target;
	if (mode_ == Mode::kApproach && walk_ && dist > options_.attackRange) {
		// Walk towards the avatar (the walking motion, section 6.1),
		// steering to face it.
		const double want = std::atan2(toAvatar.x, toAvatar.z);
		const double turn = std::clamp(2.0 * std::remainder(want - walkHeading_, 2.0 * M_PI), -1.2, 1.2);
		const double speed = options_.walkSpeed;
		const walk::RootMotion rm = walk::rootMotion(walkHeading_, speed, turn, dt);
		walkRoot_ += rm.displacement;
		walkHeading_ += rm.headingChange;
		const walk::WalkSample ws = walk_->sample(walkTime_, speed, turn);
		walkTime_ = std::fmod(walkTime_ + dt / std::max(0.2, ws.stridePeriod), 1.0);
		target.posture = walk::placeInWorld(ws.posture, walkRoot_, walkHeading_);
		target.velocity = haveWalkPrev_ ? model::postureVelocity(walkPrev_, target.posture, dt) : Posture{};
		walkPrev_ = target.posture;
		haveWalkPrev_ = true;
	} else {
		target = clip_.sample(clipT);
		if (mode_ != Mode::kAttack) // ping-pong: the sampled velocity may run backwards
			target.velocity = Posture{};
		target = place_.apply(target);
	}
	integrate(state_, trackingAcceleration(state_, target, options_.gains), dt);
	pose_ = forwardKinematics(skel_, state_.posture);

	// Collisions (physics::collide: capsule contacts, Moore & Wilhelms
	// impulse on the effective bodies): the impulse on the avatar is the
	// hit; the opponent takes the opposite one.
	std::optional<Impact> hit;
	if (havePrev_ && t - lastHit_ >= options_.cooldown) {
		const physics::CharacterState me = physics::characterState(skel_, prevPose_, pose_, dt);
		const physics::CharacterState them =
			physics::characterState(avatarSkel, havePrevAvatar_ ? prevAvatar_ : avatarPose, avatarPose, dt);
		if (auto c = physics::collide(me, them, contacts_)) {
			const physics::Impact &on = c->response.onB;
			if (on.impulse >= options_.minImpulse) {
				Impact imp;
				imp.t = t;
				imp.segment = on.segment;
				imp.direction = on.direction;
				imp.impulse = on.impulse;
				hit = imp;
				lastHit_ = t;
				const physics::Impact &back = c->response.onA;
				applyImpact(state_, skel_, Impact{t, back.segment, back.direction, back.impulse});
			}
		}
	}
	prevPose_ = pose_;
	prevAvatar_ = avatarPose;
	havePrevAvatar_ = true;
	havePrev_ = true;
	return hit;
}

} // namespace doppel::control
