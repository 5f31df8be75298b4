#include "fake/takes.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace doppel::fake {

using namespace model;

namespace {

double smoothstep(double x)
{
	x = std::clamp(x, 0.0, 1.0);
	return x * x * (3.0 - 2.0 * x);
}

double sin2(double u) // raised sine over u in [0, 1], 0 outside
{
	if (u <= 0.0 || u >= 1.0)
		return 0.0;
	double s = std::sin(M_PI * u);
	return s * s;
}

Script scriptOf(Activity a)
{
	switch (a) {
	case Activity::kSway: return Script::kSway;
	case Activity::kPunches: return Script::kPunches;
	case Activity::kSquat: return Script::kSquat;
	case Activity::kStepAround: return Script::kStep;
	case Activity::kIdle:
	case Activity::kWalkInPlace: break;
	}
	return Script::kIdle;
}

Posture blend(const Posture &a, const Posture &b, double u)
{
	Posture m;
	m.rootPosition = a.rootPosition + (b.rootPosition - a.rootPosition) * u;
	m.rootRotation = rotvecSlerp(a.rootRotation, b.rootRotation, u);
	for (int j = 0; j < kJointCount; ++j)
		m.joints[j] = rotvecSlerp(a.joints[j], b.joints[j], u);
	return m;
}

// Stepping around at the script's 0.3 m/s: seconds of script time per lap.
double lapScriptSeconds(double radius) { return 2.0 * M_PI * radius / 0.3; }

} // namespace

Style drawStyle(uint64_t seed)
{
	std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 0x5851F42D4C957F2Dull);
	auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
	Style s;
	s.body.stature = u(1.4, 2.0);
	s.body.armScale = u(0.92, 1.08);
	s.body.legScale = u(0.92, 1.08);
	s.body.torsoScale = u(0.92, 1.08);
	s.body.widthScale = u(0.92, 1.08);
	s.body.mass = 70.0 * std::pow(s.body.stature / 1.7, 3.0);
	s.lift = u(0.07, 0.16) * s.body.stature / 1.7;
	s.duty = u(0.70, 0.90);
	s.kneeForward = u(0.0, 0.06);
	s.armSwing = u(0.05, 0.15);
	s.armLag = u(-0.05, 0.15);
	s.cadenceJitter = u(0.02, 0.06);
	s.bob = u(0.005, 0.02);
	s.shift = u(0.005, 0.025);
	s.rightFirst = u(0.0, 1.0) < 0.5;
	s.noiseMm = u(0.5, 3.0);
	// Drawn last so that the styles drawn before it stay as they were.
	s.heelBack = u(0.12, 0.25);
	return s;
}

Take::Take(std::vector<Segment> segments, Style style, uint64_t seed)
    : style_(style), performer_(Script::kIdle, ScriptOptions{style.body})
{
	const Skeleton &sk = performer_.skeleton();
	legLength_ = glm::length(sk.offset[kLShin]) + glm::length(sk.offset[kLFoot]);
	armLength_ = glm::length(sk.offset[kLForearm]) + glm::length(sk.offset[kLHand]);
	standY_ = -sk.offset[kLThigh].y + legLength_ * 0.995 - sk.offset[kLToe].y;
	std::mt19937_64 rng(seed ^ 0xD1B54A32D192ED03ull);
	std::normal_distribution<double> normal(0.0, 1.0);
	double t = 0.0, yaw = 0.0;
	for (const Segment &seg : segments) {
		Placed p;
		p.segment = seg;
		p.segment.seconds = std::max(0.0, seg.seconds);
		p.begin = t;
		p.startYaw = yaw;
		ScriptOptions so{style.body};
		so.cadence = 60.0 * seg.cadence;
		so.areaRadius = seg.areaRadius;
		scripts_.emplace_back(scriptOf(seg.activity), so);
		if (seg.activity == Activity::kWalkInPlace && seg.cadence > 0.0) {
			// Steps begin once the cross-fade from the previous activity is over.
			double at = placed_.empty() ? 0.0 : blendSeconds;
			int foot = style.rightFirst ? 1 : 0;
			for (int k = 0;; ++k) {
				double jitter = std::clamp(normal(rng), -2.5, 2.5) * style.cadenceJitter;
				double length = (1.0 + jitter) / seg.cadence;
				double lift = style.lift * (1.0 + 0.1 * std::clamp(normal(rng), -2.0, 2.0));
				if (k == seg.hesitantStep) {
					length *= seg.hesitantStretch;
					lift *= seg.hesitantLift;
				}
				if (at + length > p.segment.seconds)
					break;
				const bool back = seg.backwardAt >= 0.0 && at >= seg.backwardAt;
				p.steps.push_back({at, length, lift, foot, back});
				at += length;
				foot = 1 - foot;
			}
			if (!p.steps.empty()) {
				const Step &last = p.steps.back();
				walks_.push_back({t + p.steps.front().start, t + last.start + style.duty * last.length,
						  seg.cadence});
			}
		}
		if (seg.activity == Activity::kWalkInPlace)
			yaw = seg.yaw; // the other activities keep the yaw they start with
		t += p.segment.seconds;
		placed_.push_back(std::move(p));
	}
	duration_ = t;
}

Posture Take::segmentPosture(const Placed &p, double t) const
{
	const size_t index = static_cast<size_t>(&p - placed_.data());
	const Segment &seg = p.segment;
	const double tau = t - p.begin;
	if (seg.activity != Activity::kWalkInPlace) {
		// Facing where the performer was left facing (a walk that turned).
		Posture m = scripts_[index].posture(std::max(0.0, tau) * seg.rate);
		if (p.startYaw != 0.0) {
			Quat h = glm::angleAxis(p.startYaw, Vec3(0.0, 1.0, 0.0));
			m.rootPosition = h * m.rootPosition;
			m.rootRotation = quatToRotvec(h * rotvecToQuat(m.rootRotation));
		}
		return m;
	}
	BodyTargets bt;
	bt.root = Vec3(0.0, standY_, 0.0);
	const double restZ = 0.04;
	bt.hand[0] = Vec3(0.03, -armLength_ * 0.97, restZ);
	bt.hand[1] = Vec3(-0.03, -armLength_ * 0.97, restZ);
	bt.yaw = p.startYaw + (seg.yaw - p.startYaw) * smoothstep((tau - seg.yawAt) / 0.6);
	if (!p.steps.empty()) {
		const Step *cur = nullptr;
		int k = 0;
		for (; k < static_cast<int>(p.steps.size()); ++k)
			if (tau >= p.steps[k].start && tau < p.steps[k].start + p.steps[k].length) {
				cur = &p.steps[k];
				break;
			}
		const Step &first = p.steps.front(), &last = p.steps.back();
		const double end = last.start + style_.duty * last.length; // last landing
		// Stride phase: 0 when the right foot leaves the floor.
		const double phase0 = style_.rightFirst ? 0.0 : 0.5;
		double phase;
		if (cur)
			phase = phase0 + 0.5 * (k + std::min(1.0, (tau - cur->start) / cur->length));
		else if (tau < first.start)
			phase = phase0;
		else
			phase = phase0 + 0.5 * (static_cast<double>(p.steps.size()) - 1.0 + style_.duty);
		if (cur) {
			double u = (tau - cur->start) / (style_.duty * cur->length);
			double h = sin2(u);
			bt.lift[cur->foot] = cur->lift * h;
			bt.stride[cur->foot] = (cur->back ? -style_.heelBack : style_.kneeForward) * h;
			double us = (tau - cur->start) / cur->length;
			// The pelvis dips while a foot is up (it never rises: the standing
			// leg is already straight).
			bt.root.y -= style_.bob * sin2(us);
			// Over the standing foot (+X is the performer's left).
			bt.sway = (cur->foot == 1 ? 1.0 : -1.0) * style_.shift * std::sin(M_PI * std::clamp(us, 0.0, 1.0));
		}
		// Arms: in with the first step, out after the last landing.
		double env = smoothstep((tau - first.start) / 0.15) * smoothstep((end + 0.3 - tau) / 0.3);
		double swing = style_.armSwing * env * std::sin(2.0 * M_PI * (phase - style_.armLag));
		bt.hand[0].z += swing;
		bt.hand[1].z -= swing;
		// The hand rises a little as it swings forward, as a pendulum does.
		bt.hand[0].y += 0.25 * std::abs(swing) * (swing > 0 ? 1.0 : 0.3);
		bt.hand[1].y += 0.25 * std::abs(swing) * (swing < 0 ? 1.0 : 0.3);
	}
	return posePerformer(performer_.skeleton(), bt);
}

Posture Take::posture(double t) const
{
	if (placed_.empty())
		return ScriptedPerformer(Script::kIdle, ScriptOptions{style_.body}).posture(t);
	size_t i = 0;
	while (i + 1 < placed_.size() && t >= placed_[i + 1].begin)
		++i;
	Posture m = segmentPosture(placed_[i], t);
	const double since = t - placed_[i].begin;
	if (i > 0 && since < blendSeconds)
		m = blend(segmentPosture(placed_[i - 1], t), m, smoothstep(since / blendSeconds));
	return m;
}

std::vector<Segment> mixedSegments(double seconds, uint64_t seed)
{
	std::mt19937_64 rng(seed * 0xBF58476D1CE4E5B9ull + 17);
	auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
	std::vector<Segment> out;
	out.push_back({Activity::kIdle, 3.0});
	const Activity kinds[] = {Activity::kIdle, Activity::kPunches, Activity::kSway, Activity::kSquat,
				  Activity::kStepAround};
	double t = 3.0;
	Activity prev = Activity::kIdle;
	while (t < seconds) {
		Activity a;
		do
			a = kinds[std::uniform_int_distribution<int>(0, 4)(rng)];
		while (a == prev);
		prev = a;
		Segment s;
		s.activity = a;
		s.rate = u(0.8, 1.25);
		s.seconds = u(6.0, 15.0);
		if (a == Activity::kStepAround) {
			s.areaRadius = u(0.6, 1.0);
			s.cadence = u(1.5, 2.2); // steps/s
			s.seconds = lapScriptSeconds(s.areaRadius) / s.rate; // one whole lap
		}
		out.push_back(s);
		t += s.seconds;
	}
	return out;
}

std::vector<std::string> takeNames()
{
	return {"walk-1hz", "walk-1.5hz", "walk-2hz", "walk-3hz", "walk-turn",
		"walk-hesitant", "walk-backward", "walk-dropout", "mixed"};
}

std::optional<Take> namedTake(const std::string &name, uint64_t seed)
{
	const Style style = drawStyle(seed);
	auto walk = [&](double cadence) {
		return std::vector<Segment>{{Activity::kIdle, 3.0},
					    {Activity::kWalkInPlace, 6.0, cadence},
					    {Activity::kIdle, 3.0}};
	};
	std::vector<Segment> segs;
	if (name == "walk-1hz")
		segs = walk(1.0);
	else if (name == "walk-1.5hz")
		segs = walk(1.5);
	else if (name == "walk-2hz")
		segs = walk(2.0);
	else if (name == "walk-3hz")
		segs = walk(3.0);
	else if (name == "walk-turn")
		segs = {{Activity::kIdle, 3.0}, {Activity::kWalkInPlace, 9.0, 1.5, 30.0 * M_PI / 180.0, 3.0},
			{Activity::kIdle, 3.0}};
	else if (name == "walk-hesitant") {
		segs = walk(1.5);
		segs[1].hesitantStep = 4;
	} else if (name == "walk-backward") {
		segs = {{Activity::kIdle, 3.0}, {Activity::kWalkInPlace, 10.0, 1.5}, {Activity::kIdle, 3.0}};
		segs[1].backwardAt = 4.0;
	} else if (name == "walk-dropout") {
		segs = walk(1.5);
	} else if (name == "mixed") {
		segs = mixedSegments(63.0, seed);
	} else {
		return std::nullopt;
	}
	Take take(std::move(segs), style, seed);
	if (name == "walk-dropout" && !take.walks().empty()) {
		std::mt19937_64 rng(seed ^ 0x2545F4914F6CDD1Dull);
		double at = take.walks()[0].start + std::uniform_real_distribution<double>(2.0, 3.5)(rng);
		take.setBlackouts({{at, at + 0.150}});
	}
	return take;
}

} // namespace doppel::fake
