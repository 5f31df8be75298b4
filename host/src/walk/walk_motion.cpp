#include "walk/walk_motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace doppel::walk {

using namespace model;

namespace {

Quat yawQuat(double yaw) { return glm::angleAxis(yaw, Vec3(0.0, 1.0, 0.0)); }

// Heading of a rotation: the yaw of its forward (+Z) axis about +Y.
double yawOf(const Quat &q)
{
	Vec3 f = q * Vec3(0.0, 0.0, 1.0);
	return std::atan2(f.x, f.z);
}

double wrapAngle(double a)
{
	a = std::fmod(a + M_PI, 2.0 * M_PI);
	if (a < 0.0)
		a += 2.0 * M_PI;
	return a - M_PI;
}

[[noreturn]] void fail(const std::string &clip, const std::string &problem)
{
	throw std::invalid_argument("walk: " + clip + ": " + problem);
}

// Hip joint height above the ankle plus the ankle's height above the toe
// base: the standing leg of a skeleton.
double standingLegLength(const Skeleton &sk)
{
	double l = 0.0;
	for (int s : {kLShin, kLFoot})
		l += glm::length(sk.offset[s]);
	return l + std::max(0.0, -sk.offset[kLToe].y);
}

Posture lerpPosture(const Posture &a, const Posture &b, double u)
{
	Posture m;
	m.rootPosition = a.rootPosition + (b.rootPosition - a.rootPosition) * u;
	m.rootRotation = rotvecSlerp(a.rootRotation, b.rootRotation, u);
	for (int j = 0; j < kJointCount; ++j)
		m.joints[j] = rotvecSlerp(a.joints[j], b.joints[j], u);
	return m;
}

} // namespace

std::vector<std::string> defaultExampleNames()
{
	return {"16_47", "08_04", "132_17", "16_27", "16_20", "09_01", "16_36"};
}

std::array<std::vector<Contact>, 2> detectFootContacts(const Skeleton &skeleton,
						       const std::vector<Posture> &frames, double frameTime,
						       const ContactOptions &options)
{
	std::array<std::vector<Contact>, 2> out;
	const int n = static_cast<int>(frames.size());
	if (n < 2 || !(frameTime > 0.0))
		return out;
	std::vector<Pose> poses;
	poses.reserve(frames.size());
	for (const Posture &m : frames)
		poses.push_back(forwardKinematics(skeleton, m));
	for (int side = 0; side < 2; ++side) {
		const int ankle = side == 0 ? kLFoot : kRFoot;
		const int toe = side == 0 ? kLToe : kRToe;
		// The floor under each point: its lowest height within floorWindow
		// (captures drift in height over a take, and floors are not level).
		const int w = std::max(1, static_cast<int>(std::lround(options.floorWindow / frameTime)));
		auto localFloor = [&](int seg, int i) {
			double lo = 1e9;
			for (int k = std::max(0, i - w); k <= std::min(n - 1, i + w); ++k)
				lo = std::min(lo, poses[k].position[seg].y);
			return lo;
		};
		std::vector<char> down(frames.size(), 0);
		for (int i = 0; i < n; ++i) {
			// Central difference (one-sided at the ends).
			int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
			auto hspeed = [&](int seg) {
				Vec3 d = poses[b].position[seg] - poses[a].position[seg];
				return std::hypot(d.x, d.z) / ((b - a) * frameTime);
			};
			bool heel = poses[i].position[ankle].y < localFloor(ankle, i) + options.heightMargin &&
				    hspeed(ankle) < options.maxSpeed;
			bool ball = poses[i].position[toe].y < localFloor(toe, i) + options.heightMargin &&
				    hspeed(toe) < options.maxSpeed;
			down[i] = heel || ball;
		}
		// Runs of contact, then close short gaps and drop short contacts.
		std::vector<Contact> runs;
		for (int i = 0; i < n;) {
			if (!down[i]) {
				++i;
				continue;
			}
			int j = i;
			while (j < n && down[j])
				++j;
			runs.push_back({i * frameTime, j * frameTime});
			i = j;
		}
		std::vector<Contact> merged;
		for (const Contact &c : runs) {
			if (!merged.empty() && c.begin - merged.back().end < options.minGapSeconds)
				merged.back().end = c.end;
			else
				merged.push_back(c);
		}
		for (const Contact &c : merged)
			if (c.end - c.begin >= options.minContactSeconds)
				out[side].push_back(c);
	}
	return out;
}

Posture retargetPosture(const Posture &m, const Skeleton &from, const Skeleton &to)
{
	// The bone that gives each segment its direction: the child's offset,
	// the tip for leaves, none for the pelvis and chest (several children).
	static constexpr int kBoneChild[kSegmentCount] = {
		-1, kChest, -1, -2, kLUpperArm, kLForearm, kLHand, -2, kRUpperArm, kRForearm, kRHand, -2,
		kLShin, kLFoot, kLToe, -2, kRShin, kRFoot, kRToe, -2};
	const Pose pf = forwardKinematics(from, m);
	std::array<Quat, kSegmentCount> world;
	for (int s = 0; s < kSegmentCount; ++s) {
		Vec3 a(0.0), b(0.0); // the bone in @to, in @from (segment frames)
		if (kBoneChild[s] >= 0) {
			a = to.offset[kBoneChild[s]];
			b = from.offset[kBoneChild[s]];
		} else if (kBoneChild[s] == -2) {
			a = to.tip[s];
			b = from.tip[s];
		}
		Quat c(1.0, 0.0, 0.0, 0.0);
		if (glm::length(a) > 1e-9 && glm::length(b) > 1e-9)
			c = rotationBetween(glm::normalize(a), glm::normalize(b));
		world[s] = pf.rotation[s] * c;
	}
	Posture out = m;
	for (int s = 1; s < kSegmentCount; ++s)
		out.joints[jointOfSegment(s)] = quatToRotvec(glm::conjugate(world[segmentParent(s)]) * world[s]);
	return out;
}

RootMotion rootMotion(double heading, double speed, double turn, double dt)
{
	RootMotion r;
	r.headingChange = turn * dt;
	const double h1 = heading + r.headingChange;
	if (std::abs(r.headingChange) < 1e-9) {
		r.displacement = Vec3(std::sin(heading), 0.0, std::cos(heading)) * (speed * dt);
	} else {
		const double radius = speed / turn;
		r.displacement = Vec3(radius * (std::cos(heading) - std::cos(h1)), 0.0,
				      radius * (std::sin(h1) - std::sin(heading)));
	}
	return r;
}

Posture placeInWorld(const Posture &local, const Vec3 &root, double heading)
{
	Posture m = local;
	const Quat h = yawQuat(heading);
	Vec3 sway = h * Vec3(local.rootPosition.x, 0.0, local.rootPosition.z);
	m.rootPosition = Vec3(root.x + sway.x, local.rootPosition.y, root.z + sway.z);
	m.rootRotation = quatToRotvec(h * rotvecToQuat(local.rootRotation));
	return m;
}

WalkMotion::WalkMotion(std::vector<ExampleClip> clips, WalkMotionOptions options) : options_(options)
{
	{
		Skeleton av = options_.avatar ? *options_.avatar : makeSkeleton(Proportions{});
		const double own = standingLegLength(av);
		const double scale = !options_.avatar && options_.avatarLegLength > 0.0 && own > 0.0
					     ? options_.avatarLegLength / own
					     : 1.0;
		legLength_ = own * scale;
		for (int k = 0; k < kSegmentCount; ++k) {
			av.offset[k] *= scale;
			av.tip[k] *= scale;
		}
		avatar_ = av;
		avatarHips_ = {av.offset[kLThigh], av.offset[kRThigh]};
		if (!(legLength_ > 0.1) || !std::isfinite(legLength_))
			throw std::invalid_argument("walk: avatar: skeleton has no legs");
	}
	for (ExampleClip &clip : clips) {
		if (clip.frames.size() < 2)
			fail(clip.name, "fewer than 2 frames");
		if (!(clip.frameTime > 0.0) || !std::isfinite(clip.frameTime))
			fail(clip.name, "frame time must be positive");
		const double leg = standingLegLength(clip.skeleton);
		if (!(leg > 0.1) || !std::isfinite(leg))
			fail(clip.name, "skeleton has no legs");
		auto contacts = detectFootContacts(clip.skeleton, clip.frames, clip.frameTime, options_.contacts);
		// Strikes: contact begins after the clip's first frame.
		std::array<std::vector<double>, 2> strikes;
		for (int side = 0; side < 2; ++side)
			for (const Contact &c : contacts[side])
				if (c.begin > 0.0)
					strikes[side].push_back(c.begin);
		const int n = static_cast<int>(clip.frames.size());
		const double dt = clip.frameTime;
		auto frameAt = [&](double t) {
			double f = std::clamp(t / dt, 0.0, n - 1.0);
			int i = std::min(static_cast<int>(f), n - 2);
			return lerpPosture(clip.frames[i], clip.frames[i + 1], f - i);
		};
		// Candidate cycles: one foot's strike, the other's, the first foot's
		// next. The one kept: the fastest-turning for a turning clip, else
		// the one whose speed is nearest the median of the clip's cycles (a
		// steady stride, not the start or the end of the take).
		struct Cycle {
			int foot;
			double b, m, e, speed, turn, chordYaw;
			Vec3 p0, p1;
		};
		std::vector<Cycle> cycles;
		for (int foot = 0; foot < 2; ++foot) {
			const auto &own = strikes[foot], &other = strikes[1 - foot];
			for (size_t i = 0; i + 1 < own.size(); ++i) {
				auto it = std::find_if(other.begin(), other.end(),
						       [&](double l) { return l > own[i] && l < own[i + 1]; });
				if (it == other.end())
					continue;
				Cycle c{foot, own[i], *it, own[i + 1], 0, 0, 0, Vec3(0.0), Vec3(0.0)};
				Posture a = frameAt(c.b), z = frameAt(c.e);
				c.p0 = a.rootPosition;
				c.p1 = z.rootPosition;
				double dur = c.e - c.b;
				Vec3 d = c.p1 - c.p0;
				c.speed = std::hypot(d.x, d.z) / dur;
				c.turn = wrapAngle(yawOf(rotvecToQuat(z.rootRotation)) - yawOf(rotvecToQuat(a.rootRotation))) / dur;
				c.chordYaw = std::atan2(d.x, d.z);
				cycles.push_back(c);
			}
		}
		if (cycles.empty())
			fail(clip.name, "no complete stride (a foot strike, the other foot's, the first foot's again) found");
		const Cycle *best = &cycles[0];
		double maxTurn = 0.0;
		for (const Cycle &c : cycles)
			maxTurn = std::max(maxTurn, std::abs(c.turn));
		if (maxTurn >= options_.turnExampleMin) {
			for (const Cycle &c : cycles)
				if (std::abs(c.turn) > std::abs(best->turn))
					best = &c;
		} else {
			std::vector<double> speeds;
			for (const Cycle &c : cycles)
				speeds.push_back(c.speed);
			std::nth_element(speeds.begin(), speeds.begin() + speeds.size() / 2, speeds.end());
			double median = speeds[speeds.size() / 2];
			for (const Cycle &c : cycles)
				if (std::abs(c.speed - median) < std::abs(best->speed - median) - 1e-9)
					best = &c;
		}
		const Cycle cyc = *best;
		const double dur = cyc.e - cyc.b;
		Example ex;
		ex.info.name = clip.name;
		ex.info.firstFoot = cyc.foot;
		ex.info.cycleBegin = cyc.b;
		ex.info.cycleEnd = cyc.e;
		ex.info.middleStrike = cyc.m;
		ex.info.speed = cyc.speed * legLength_ / leg; // strides scale with the legs
		ex.info.turn = cyc.turn;
		ex.info.cadence = 2.0 / dur;
		ex.info.legLength = leg;
		// Running: a moment in the cycle with neither foot on the ground.
		auto onGround = [&](int side, double t) {
			for (const Contact &c : contacts[side])
				if (t >= c.begin && t < c.end)
					return true;
			return false;
		};
		double flight = 0.0;
		for (double t = cyc.b; t < cyc.e; t += dt) {
			flight = !onGround(0, t) && !onGround(1, t) ? flight + dt : 0.0;
			if (flight >= options_.minFlightSeconds - 1e-9) {
				ex.info.running = true;
				break;
			}
		}
		// The cycle resampled over generic time at about the clip's frame
		// time, in the moving heading frame. u is the time since the cycle's
		// first strike in strides: generic time g = 0 is a right strike, so
		// a cycle that begins with the left foot begins at g = 0.5.
		const int samples = std::max(8, static_cast<int>(std::lround(dur / dt)));
		const double offset = cyc.foot == 1 ? 0.0 : 0.5;
		const double yaw0 = yawOf(rotvecToQuat(frameAt(cyc.b).rootRotation));
		const double yaw1 = yaw0 + cyc.turn * dur;
		// Heading at u: the chord's direction at mid-cycle, turning at the
		// cycle's rate.
		auto heading = [&](double u) { return cyc.chordYaw + (yaw1 - yaw0) * (u - 0.5); };
		auto localAt = [&](double u) {
			double t = u < 0.5 ? cyc.b + (cyc.m - cyc.b) * (u / 0.5) : cyc.m + (cyc.e - cyc.m) * ((u - 0.5) / 0.5);
			Posture m = frameAt(t);
			m.joints = retargetPosture(m, clip.skeleton, avatar_).joints;
			Quat hInv = glm::conjugate(yawQuat(heading(u)));
			Vec3 lin = cyc.p0 + (cyc.p1 - cyc.p0) * u;
			Vec3 off = hInv * Vec3(m.rootPosition.x - lin.x, 0.0, m.rootPosition.z - lin.z);
			// The hip joints' mean height: the pelvis stands on them.
			const Quat pelvis = rotvecToQuat(m.rootRotation);
			const double hipY = m.rootPosition.y + 0.5 * ((pelvis * clip.skeleton.offset[kLThigh]).y +
								      (pelvis * clip.skeleton.offset[kRThigh]).y);
			m.rootPosition = Vec3(off.x * legLength_ / leg, hipY / leg, off.z * legLength_ / leg);
			m.rootRotation = quatToRotvec(hInv * rotvecToQuat(m.rootRotation));
			return m;
		};
		// The small mismatch between the cycle's two ends is spread linearly
		// over it so that the loop closes.
		const Posture first = localAt(0.0), last = localAt(1.0);
		std::vector<Posture> local;
		for (int k = 0; k <= samples; ++k) {
			double g = static_cast<double>(k) / samples;
			double u = g - offset;
			u -= std::floor(u);
			Posture m = localAt(u);
			m.rootPosition -= (last.rootPosition - first.rootPosition) * u;
			m.rootRotation = rotvecCompose(m.rootRotation,
						       -u * rotvecDifference(last.rootRotation, first.rootRotation));
			for (int j = 0; j < kJointCount; ++j)
				m.joints[j] = rotvecCompose(m.joints[j], -u * rotvecDifference(last.joints[j], first.joints[j]));
			local.push_back(m);
		}
		local.pop_back(); // g = 1 is g = 0 again
		for (const Posture &m : local) {
			ex.rootPosition.push_back(m.rootPosition);
			std::array<Quat, kJointCount + 1> q;
			q[0] = rotvecToQuat(m.rootRotation);
			for (int j = 0; j < kJointCount; ++j)
				q[1 + j] = rotvecToQuat(m.joints[j]);
			ex.rotation.push_back(q);
		}
		examples_.push_back(std::move(ex));
	}
	for (int i = 0; i < static_cast<int>(examples_.size()); ++i) {
		const ExampleInfo &e = examples_[i].info;
		info_.push_back(e);
		if (std::abs(e.turn) < options_.turnExampleMin) {
			straight_.push_back(i);
		} else if (e.turn > 0.0) {
			if (leftTurn_ < 0 || e.turn > examples_[leftTurn_].info.turn)
				leftTurn_ = i;
		} else if (rightTurn_ < 0 || e.turn < examples_[rightTurn_].info.turn) {
			rightTurn_ = i;
		}
	}
	if (straight_.empty())
		fail(examples_.empty() ? std::string("(no clips)") : examples_[0].info.name,
		     "no straight example (every clip turns faster than turnExampleMin)");
	std::stable_sort(straight_.begin(), straight_.end(),
			 [&](int a, int b) { return examples_[a].info.speed < examples_[b].info.speed; });
	minSpeed_ = examples_[straight_.front()].info.speed;
	maxSpeed_ = examples_[straight_.back()].info.speed;
}

double WalkMotion::speedForCadence(double stepsPerSecond) const
{
	// Speed = stride length x strides per second, with the stride length of
	// the straight examples blended at that speed: the fixed point, found
	// by bisection (the stride grows with speed slower than speed does).
	auto strideAt = [&](double v) {
		std::vector<double> w = blendWeights(v, 0.0);
		double len = 0.0;
		for (size_t k = 0; k < examples_.size(); ++k)
			len += w[k] * examples_[k].info.speed * 2.0 / examples_[k].info.cadence;
		return len;
	};
	const double rate = std::max(0.0, stepsPerSecond) / 2.0;
	double lo = 0.0, hi = 20.0;
	for (int i = 0; i < 60; ++i) {
		double mid = 0.5 * (lo + hi);
		(strideAt(mid) * rate > mid ? lo : hi) = mid;
	}
	return 0.5 * (lo + hi);
}

std::vector<double> WalkMotion::blendWeights(double speed, double turn) const
{
	std::vector<double> w(examples_.size(), 0.0);
	if (!std::isfinite(speed))
		speed = 0.0;
	if (!std::isfinite(turn))
		turn = 0.0;
	// Straight examples, linear in speed between the bracketing two.
	const auto &s = straight_;
	if (speed <= examples_[s.front()].info.speed) {
		w[s.front()] = 1.0;
	} else if (speed >= examples_[s.back()].info.speed) {
		w[s.back()] = 1.0;
	} else {
		for (size_t k = 0; k + 1 < s.size(); ++k) {
			double a = examples_[s[k]].info.speed, b = examples_[s[k + 1]].info.speed;
			if (speed >= a && speed <= b) {
				double u = b > a ? (speed - a) / (b - a) : 0.0;
				w[s[k]] = 1.0 - u;
				w[s[k + 1]] = u;
				break;
			}
		}
	}
	int turner = turn > 0.0 ? leftTurn_ : rightTurn_;
	if (turner >= 0 && turn != 0.0) {
		const ExampleInfo &t = examples_[turner].info;
		double alpha = std::min(1.0, std::abs(turn) / std::abs(t.turn)) *
			       std::max(0.0, 1.0 - std::abs(speed - t.speed) / options_.turnSpeedBand);
		for (double &x : w)
			x *= 1.0 - alpha;
		w[turner] += alpha;
	}
	return w;
}

WalkSample WalkMotion::sample(double genericTime, double speed, double turn) const
{
	WalkSample out;
	double g = std::isfinite(genericTime) ? genericTime - std::floor(genericTime) : 0.0;
	// Backwards: the walk at that speed played in reverse.
	if (speed < 0.0) {
		speed = -speed;
		g = g > 0.0 ? 1.0 - g : 0.0;
	}
	out.weights = blendWeights(speed, turn);
	// One weighted sum over the examples and the two stored frames around g
	// (linear interpolation between frames 1/120 s apart), quaternions
	// flipped to the first one's hemisphere, then normalised: a
	// weighted mean of the rotations.
	std::array<Quat, kJointCount + 1> sum;
	sum.fill(Quat(0.0, 0.0, 0.0, 0.0));
	const std::array<Quat, kJointCount + 1> *ref = nullptr;
	Vec3 pos(0.0);
	for (size_t k = 0; k < examples_.size(); ++k) {
		const double w = out.weights[k];
		if (w <= 0.0)
			continue;
		const Example &e = examples_[k];
		const int n = static_cast<int>(e.rotation.size());
		const double f = g * n;
		const int i0 = std::min(static_cast<int>(f), n - 1), i1 = (i0 + 1) % n;
		const double u = f - i0;
		for (int side = 0; side < 2; ++side) {
			const int i = side == 0 ? i0 : i1;
			const double wi = w * (side == 0 ? 1.0 - u : u);
			if (wi <= 0.0)
				continue;
			if (!ref)
				ref = &e.rotation[i];
			pos += wi * e.rootPosition[i];
			for (int j = 0; j <= kJointCount; ++j) {
				const Quat &q = e.rotation[i][j];
				const double s = glm::dot(q, (*ref)[j]) < 0.0 ? -wi : wi;
				sum[j] = Quat(sum[j].w + s * q.w, sum[j].x + s * q.x, sum[j].y + s * q.y, sum[j].z + s * q.z);
			}
		}
		out.stridePeriod += w * (e.info.cycleEnd - e.info.cycleBegin);
		if (e.info.running)
			out.runWeight += w;
	}
	const Quat pelvis = glm::normalize(sum[0]);
	const double hipDrop = 0.5 * ((pelvis * avatarHips_[0]).y + (pelvis * avatarHips_[1]).y);
	out.posture.rootPosition = Vec3(pos.x, pos.y * legLength_ - hipDrop, pos.z);
	out.posture.rootRotation = quatToRotvec(pelvis);
	for (int j = 0; j < kJointCount; ++j)
		out.posture.joints[j] = quatToRotvec(sum[1 + j]);
	return out;
}

} // namespace doppel::walk
