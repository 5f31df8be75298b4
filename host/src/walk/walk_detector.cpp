#include "walk/walk_detector.hpp"

#include <algorithm>
#include <cmath>

namespace doppel::walk {

using namespace model;

namespace {

const char *const kStateNames[] = {"none", "right_leg_up", "right_leg_down", "left_leg_up", "left_leg_down"};

enum Point { kPelvisP = 0, kLFootP, kRFootP, kLHandP, kRHandP };
constexpr int kPointSegment[5] = {kPelvis, kLFoot, kRFoot, kLHand, kRHand};

constexpr double kMaxGap = 0.25; // s between frames before the velocity estimate restarts

double wrapAngle(double a)
{
	a = std::fmod(a + M_PI, 2.0 * M_PI);
	if (a < 0.0)
		a += 2.0 * M_PI;
	return a - M_PI;
}

// Quarter-stride index of a state: left_leg_up 0 .. right_leg_down 3.
int quarterOf(WalkState s)
{
	switch (s) {
	case WalkState::kLeftLegUp: return 0;
	case WalkState::kLeftLegDown: return 1;
	case WalkState::kRightLegUp: return 2;
	case WalkState::kRightLegDown: return 3;
	case WalkState::kNone: break;
	}
	return 0;
}

bool isUp(WalkState s) { return s == WalkState::kRightLegUp || s == WalkState::kLeftLegUp; }
bool isRightSwing(WalkState s) { return s == WalkState::kRightLegUp || s == WalkState::kRightLegDown; }

} // namespace

std::string_view walkStateName(WalkState state)
{
	int i = static_cast<int>(state);
	return i >= 0 && i < 5 ? kStateNames[i] : "none";
}

std::optional<WalkState> walkStateFromName(std::string_view name)
{
	for (int i = 0; i < 5; ++i)
		if (name == kStateNames[i])
			return static_cast<WalkState>(i);
	return std::nullopt;
}

WalkState nextWalkState(WalkState state)
{
	switch (state) {
	case WalkState::kRightLegUp: return WalkState::kRightLegDown;
	case WalkState::kRightLegDown: return WalkState::kLeftLegUp;
	case WalkState::kLeftLegUp: return WalkState::kLeftLegDown;
	case WalkState::kLeftLegDown: return WalkState::kRightLegUp;
	case WalkState::kNone: break;
	}
	return WalkState::kNone;
}

double stateGenericTime(WalkState state)
{
	return state == WalkState::kNone ? 0.0 : 0.25 * quarterOf(state);
}

double Membership::operator()(double v) const
{
	if (!std::isfinite(v))
		return 0.0;
	double d = v - mean;
	if ((oneSided > 0 && d >= 0.0) || (oneSided < 0 && d <= 0.0))
		return 1.0;
	double e = 1.0 - std::abs(d) / spread;
	return e > 0.0 ? e : 0.0;
}

WalkDetector::WalkDetector(DetectorOptions options) : options_(std::move(options))
{
	std::sort(options_.speedForCadence.begin(), options_.speedForCadence.end());
}

void WalkDetector::reset()
{
	DetectorOptions o = std::move(options_);
	*this = WalkDetector(std::move(o));
}

double WalkDetector::speedFor(double cadence) const
{
	const auto &tab = options_.speedForCadence;
	if (tab.empty())
		return 0.0;
	if (cadence <= tab.front()[0])
		return tab.front()[1];
	for (size_t i = 0; i + 1 < tab.size(); ++i) {
		const auto &a = tab[i], &b = tab[i + 1];
		if (cadence <= b[0])
			return b[0] > a[0] ? a[1] + (b[1] - a[1]) * (cadence - a[0]) / (b[0] - a[0]) : b[1];
	}
	return tab.back()[1];
}

void WalkDetector::estimateVelocities(double t, const Pose &pose)
{
	Sample s;
	s.t = t;
	for (int k = 0; k < 5; ++k)
		s.p[k] = pose.position[kPointSegment[k]];
	history_.push_back(s);
	// Keep the newest sample at least the longer span old, and the ones after it.
	const double keep = std::max({options_.velocitySpan, options_.pelvisSpan, options_.startPelvisSpan});
	while (history_.size() > 2 && t - history_[1].t >= keep)
		history_.erase(history_.begin());
	// The newest sample at least @span old (the oldest kept if none is).
	auto before = [&](double span) -> const Sample & {
		for (size_t i = history_.size(); i-- > 0;)
			if (t - history_[i].t >= span)
				return history_[i];
		return history_.front();
	};
	const Sample &old = before(options_.velocitySpan);
	double span = t - old.t;
	if (span < 0.5 * options_.velocitySpan || span <= 0.0)
		return; // not enough history yet
	const Quat toHeading = glm::angleAxis(-yaw_, Vec3(0.0, 1.0, 0.0));
	const double dt = t - lastT_;
	const double a = haveVelocity_ ? 1.0 - std::exp(-dt / std::max(1e-6, options_.velocityTau)) : 1.0;
	for (int k = 0; k < 5; ++k) {
		Vec3 v = toHeading * ((s.p[k] - old.p[k]) / span);
		velocity_[k] += (v - velocity_[k]) * a;
	}
	auto travel = [&](double span) {
		const Sample &far = before(span);
		Vec3 d = s.p[kPelvisP] - far.p[kPelvisP];
		return t > far.t ? std::hypot(d.x, d.z) / (t - far.t) : 0.0;
	};
	pelvisSpeed_ = travel(options_.pelvisSpan);
	startPelvisSpeed_ = travel(options_.startPelvisSpan);
	// Each foot's floor: its lowest height, rising at floorLeak while the
	// foot is higher (a floor that is never revisited is forgotten).
	for (int k = 0; k < 2; ++k) {
		double y = s.p[kLFootP + k].y;
		floor_[k] = haveFloor_ ? std::min(floor_[k] + options_.floorLeak * dt, y) : y;
		footHeight_[k] = y - floor_[k];
	}
	haveFloor_ = true;
	haveVelocity_ = true;
}

WalkScores WalkDetector::score() const
{
	const DetectorOptions &o = options_;
	WalkScores sc;
	const double pelvis = o.pelvisStill(pelvisSpeed_);
	const double lFoot = velocity_[kLFootP].y, rFoot = velocity_[kRFootP].y;
	const double lHand = velocity_[kLHandP].z, rHand = velocity_[kRHandP].z;
	sc.pelvisSpeed = pelvisSpeed_;
	sc.footVy = {lFoot, rFoot};
	sc.handVz = {lHand, rHand};
	using S = WalkState;
	auto idx = [](S s) { return static_cast<size_t>(s); };
	sc.lower[idx(S::kRightLegUp)] = std::min({o.footRising(rFoot), o.footStill(lFoot), pelvis});
	sc.lower[idx(S::kRightLegDown)] = std::min({o.footFalling(rFoot), o.footStill(lFoot), pelvis});
	sc.lower[idx(S::kLeftLegUp)] = std::min({o.footRising(lFoot), o.footStill(rFoot), pelvis});
	sc.lower[idx(S::kLeftLegDown)] = std::min({o.footFalling(lFoot), o.footStill(rFoot), pelvis});
	// Eq. 8 with the standing foot's term of eq. 9 added: a hop with both
	// feet is not a step.
	const double armsRight = std::min(o.handForward(lHand), o.handBackward(rHand));
	const double armsLeft = std::min(o.handForward(rHand), o.handBackward(lHand));
	// The start asks more than eq. 8 (see DetectorOptions): the pelvis
	// still over the longer span, the standing foot on the floor and the
	// lifted foot going up rather than forwards.
	const double startPelvis = o.startPelvisStill(startPelvisSpeed_);
	const Vec3 &vl = velocity_[kLFootP], &vr = velocity_[kRFootP];
	const double lDown = o.footDown(footHeight_[0]), rDown = o.footDown(footHeight_[1]);
	const double lInPlace = o.footInPlace(vl.z), rInPlace = o.footInPlace(vr.z);
	sc.fullRightUp = std::min({sc.lower[idx(S::kRightLegUp)], armsRight, startPelvis, lDown, rInPlace});
	sc.fullLeftUp = std::min({sc.lower[idx(S::kLeftLegUp)], armsLeft, startPelvis, rDown, lInPlace});
	if (status_.walking)
		sc.armSwing = isRightSwing(status_.state) ? armsRight : armsLeft;
	else
		sc.armSwing = std::max(armsRight, armsLeft);
	return sc;
}

void WalkDetector::enterState(double t, WalkState s)
{
	// Leaving an "up" state: where its lifted foot went (forwards or back).
	if (isUp(status_.state) && upForwardCount_ > 0) {
		upForward_[1] = upForward_[0];
		upForward_[0] = upForwardSum_ / upForwardCount_;
		++upStates_;
		if (upStates_ >= 2) {
			const double a = upForward_[0], b = upForward_[1];
			if (a < -options_.backwardFootSpeed && b < -options_.backwardFootSpeed)
				status_.backward = true;
			else if (a > -options_.forwardFootSpeed && b > -options_.forwardFootSpeed)
				status_.backward = false;
		}
	}
	upForwardSum_ = 0.0;
	upForwardCount_ = 0;
	int advance = 0;
	if (status_.state != WalkState::kNone)
		advance = ((quarterOf(s) - quarterOf(status_.state)) % 4 + 4) % 4;
	quarter_ += advance;
	status_.state = s;
	stateSince_ = t;
	unseenTime_ = 0.0;
	transitions_.push_back({t, quarter_});
	while (transitions_.size() > 9)
		transitions_.erase(transitions_.begin());
	// Step period from the transitions of the last two strides: between the
	// newest and the oldest one an even number of quarters before it (up
	// to up, down to down: the up and down phases differ in length).
	const Transition &last = transitions_.back();
	for (const Transition &tr : transitions_) {
		int dq = last.quarter - tr.quarter;
		if (dq >= 2 && dq % 2 == 0 && last.t > tr.t) {
			double period = 2.0 * (last.t - tr.t) / dq;
			cadence_ = std::clamp(1.0 / period, options_.minCadence, options_.maxCadence);
			break;
		}
	}
}

WalkStatus WalkDetector::update(double t, const Pose &pose, const std::array<double, kSegmentCount> *confidence)
{
	const DetectorOptions &o = options_;
	status_.started = false;
	status_.stopped = false;
	double dt = haveLast_ ? t - lastT_ : 0.0;
	bool finite = std::isfinite(t);
	for (int k = 0; k < 5 && finite; ++k) {
		const Vec3 &p = pose.position[kPointSegment[k]];
		finite = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
	}
	const Quat &pr = pose.rotation[kPelvis];
	finite = finite && std::isfinite(pr.w) && std::isfinite(pr.x) && std::isfinite(pr.y) && std::isfinite(pr.z);
	if (!finite)
		return status_; // unusable frame: nothing changes
	if (!haveLast_ || dt <= 0.0 || dt > kMaxGap) {
		history_.clear();
		haveVelocity_ = false;
		velocity_ = {};
		dt = 0.0;
	}
	// Heading: the pelvis yaw, low-passed on the circle.
	{
		Vec3 f = pr * Vec3(0.0, 0.0, 1.0);
		double raw = std::hypot(f.x, f.z) > 1e-6 ? std::atan2(f.x, f.z) : yaw_;
		if (!haveYaw_) {
			yaw_ = raw;
			haveYaw_ = true;
		} else {
			yaw_ = wrapAngle(yaw_ + wrapAngle(raw - yaw_) * (1.0 - std::exp(-dt / std::max(1e-6, o.yawTau))));
		}
	}
	estimateVelocities(t, pose);
	lastT_ = t;
	haveLast_ = true;
	status_.pelvisYaw = yaw_;

	auto conf = [&](int segment) { return confidence ? (*confidence)[segment] : 1.0; };
	const bool feetSeen = haveVelocity_ && conf(kLFoot) >= o.minConfidence && conf(kRFoot) >= o.minConfidence &&
			      conf(kPelvis) >= o.minConfidence;
	const bool allSeen = feetSeen && conf(kLHand) >= o.minConfidence && conf(kRHand) >= o.minConfidence;
	status_.scores = haveVelocity_ ? score() : WalkScores{};
	const WalkScores &sc = status_.scores;
	const auto lower = [&](WalkState s) { return sc.lower[static_cast<size_t>(s)]; };

	if (!status_.walking) {
		WalkState cand = WalkState::kNone;
		if (allSeen) {
			double best = std::max(sc.fullRightUp, sc.fullLeftUp);
			if (best > o.startThreshold)
				cand = sc.fullRightUp >= sc.fullLeftUp ? WalkState::kRightLegUp : WalkState::kLeftLegUp;
		}
		if (cand == WalkState::kNone) {
			startHeld_ = 0.0;
		} else {
			startHeld_ = cand == startCandidate_ ? startHeld_ + dt : 0.0;
			if (startHeld_ + 1e-9 >= o.startHoldSeconds) {
				status_.walking = true;
				status_.started = true;
				++starts_;
				transitions_.clear();
				quarter_ = 0;
				status_.state = WalkState::kNone;
				cadence_ = std::clamp(o.initialCadence, o.minCadence, o.maxCadence);
				upStates_ = 0;
				status_.backward = false;
				enterState(t, cand);
				status_.genericTime = stateGenericTime(cand);
				stillTime_ = 0.0;
				blindTime_ = 0.0;
				pauseEstimate_ = o.initialPause;
				lastStillRun_ = 0.0;
				status_.speed = 0.0;
			}
		}
		startCandidate_ = cand;
	} else {
		status_.coasting = false;
		bool stop = false;
		if (!feetSeen) {
			// A dropout the solver is bridging: coast, and count it for
			// neither stop rule, up to the longest allowed gap.
			status_.coasting = true;
			blindTime_ += dt;
			stop = blindTime_ > o.maxMissedSeconds;
		} else {
			blindTime_ = 0.0;
			WalkState s1 = nextWalkState(status_.state), s2 = nextWalkState(s1);
			WalkState to = WalkState::kNone;
			WalkState cand = WalkState::kNone;
			if (t - stateSince_ >= o.minStateSeconds) {
				if (lower(s1) > o.stepThreshold)
					cand = s1;
				else if (lower(s2) > o.skipThreshold)
					cand = s2; // one state went unrecognised
				else if (unseenTime_ > o.resyncPeriods / cadence_) {
					// Lost the phase (a step too small to see): take up the
					// walk again at whichever foot rises.
					for (WalkState up : {WalkState::kRightLegUp, WalkState::kLeftLegUp})
						if (up != status_.state && lower(up) > o.skipThreshold)
							cand = up;
				}
			}
			stepHeld_ = cand != WalkState::kNone && cand == stepCandidate_ ? stepHeld_ + dt : 0.0;
			stepCandidate_ = cand;
			if (cand != WalkState::kNone && stepHeld_ + 1e-9 >= o.stepHoldSeconds)
				to = cand;
			if (isUp(status_.state)) {
				upForwardSum_ += velocity_[status_.state == WalkState::kRightLegUp ? kRFootP : kLFootP].z;
				++upForwardCount_;
			}
			const bool still = glm::length(velocity_[kLFootP]) < o.stillSpeed &&
					   glm::length(velocity_[kRFootP]) < o.stillSpeed;
			if (to != WalkState::kNone) {
				if (isUp(to)) // the pause before this lift: the last still run
					pauseEstimate_ = std::max(0.7 * pauseEstimate_, std::max(stillTime_, lastStillRun_));
				lastStillRun_ = 0.0;
				enterState(t, to);
				stillTime_ = 0.0;
				stepHeld_ = 0.0;
				stepCandidate_ = WalkState::kNone;
			} else {
				unseenTime_ += dt;
				if (still) {
					stillTime_ += dt;
				} else if (stillTime_ > 0.0) {
					lastStillRun_ = stillTime_;
					stillTime_ = 0.0;
				}
				status_.coasting = unseenTime_ > 0.5 / cadence_;
			}
			// Feet still longer than the pauses between this player's steps
			// (bounded), or no state for too long: the walk has ended.
			const double stillLimit =
				std::clamp(o.stillGain * pauseEstimate_ + o.stillMargin, o.stillSeconds, o.maxStillSeconds);
			const double missedLimit = std::min(o.maxMissedSeconds, o.missedStepPeriods / cadence_);
			stop = stillTime_ >= stillLimit || unseenTime_ > missedLimit;
		}
		if (stop) {
			status_.walking = false;
			status_.stopped = true;
			status_.coasting = false;
			status_.state = WalkState::kNone;
			status_.speed = 0.0;
			status_.cadence = 0.0;
			status_.turn = 0.0;
			status_.backward = false;
			startHeld_ = 0.0;
			startCandidate_ = WalkState::kNone;
		}
	}

	if (status_.walking) {
		status_.cadence = cadence_;
		// Generic time: advance at the stride rate, pulled towards the phase
		// the current state and the time spent in it imply (never past the
		// next state's start, never backwards).
		const double rate = cadence_ / 2.0;
		double g = status_.genericTime;
		if (!status_.coasting) {
			const double quarter = 0.5 / cadence_; // seconds per state at this cadence
			double into = std::min(0.95, (t - stateSince_) / quarter);
			double target = stateGenericTime(status_.state) + 0.25 * into;
			double err = wrapAngle(2.0 * M_PI * (target - g)) / (2.0 * M_PI);
			double factor = std::clamp(1.0 + 4.0 * err, 0.0, 3.0);
			if (status_.started)
				factor = 0.0;
			g += dt * rate * factor;
		} else {
			g += dt * rate;
		}
		status_.genericTime = g - std::floor(g);
		// Speed: ramps towards the cadence's speed.
		double target = status_.backward ? -o.backwardSpeedScale * speedFor(cadence_) : speedFor(cadence_);
		double step = o.speedRate * dt;
		status_.speed += std::clamp(target - status_.speed, -step, step);
		// Turn: pelvis yaw beyond the dead zone.
		double mag = std::min(o.maxTurnRate, o.turnGain * std::max(0.0, std::abs(yaw_) - o.turnDeadZone));
		status_.turn = yaw_ >= 0.0 ? mag : -mag;
	}
	return status_;
}

} // namespace doppel::walk
