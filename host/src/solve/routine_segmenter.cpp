#include "solve/routine_segmenter.hpp"

#include <algorithm>
#include <cmath>

#include "solve/percentile.hpp"

namespace doppel::solve {

using model::Quat;
using model::Vec3;

namespace {

constexpr double kDeg = 180.0 / M_PI;

double angleDegrees(const Quat &a, const Quat &b)
{
	const double w = std::min(1.0, std::abs(glm::dot(glm::normalize(a), glm::normalize(b))));
	return 2.0 * std::acos(w) * kDeg;
}

// Mean of unit quaternions (sign-aligned to the first), normalised; the
// identity for none.
Quat meanRotation(const std::vector<Quat> &qs)
{
	if (qs.empty())
		return Quat(1.0, 0.0, 0.0, 0.0);
	Quat m(0.0, 0.0, 0.0, 0.0);
	for (const Quat &q : qs)
		m += glm::dot(q, qs.front()) < 0.0 ? -q : q;
	return glm::length(m) > 1e-12 ? glm::normalize(m) : qs.front();
}

} // namespace

std::vector<int> RoutineDetection::framesOf(RoutineStep s) const
{
	std::vector<int> out;
	for (size_t i = 0; i < label.size(); ++i)
		if (label[i] == static_cast<int>(s))
			out.push_back(static_cast<int>(i));
	return out;
}

RoutineDetection detectRoutine(const std::vector<CalibrationFrame> &fr, const RoutineOptions &o)
{
	RoutineDetection d;
	const size_t n = fr.size();
	d.label.assign(n, -1);
	for (int s = 0; s < kRoutineStepCount; ++s)
		d.steps[s].step = static_cast<RoutineStep>(s);
	if (n == 0)
		return d;
	using CF = CalibrationFrame;

	// Flat heights of the feet: their lowest (5th percentile).
	for (int side = 0; side < 2; ++side) {
		std::vector<double> y;
		for (const CF &f : fr)
			if (f.hasMarker[CF::kLFootMarker + side])
				y.push_back(f.marker[CF::kLFootMarker + side].y);
		d.footFlatHeight[side] = percentileOf(y, 0.05);
	}
	auto footFlat = [&](const CF &f, int side) {
		const int m = CF::kLFootMarker + side;
		return !f.hasMarker[m] || f.marker[m].y <= d.footFlatHeight[side] + o.footFlat;
	};
	auto footUp = [&](const CF &f, int side) {
		const int m = CF::kLFootMarker + side;
		return f.hasMarker[m] && f.marker[m].y >= d.footFlatHeight[side] + o.footUp;
	};

	// Speeds: the fastest tracked point, by differences over +-speedWindow.
	std::vector<double> speed(n, 0.0), trunkRate(n, 0.0), headRate(n, 0.0);
	std::vector<std::array<double, 2>> footSpeed(n, {0.0, 0.0});
	std::vector<Quat> trunkRel(n), headRel(n);
	std::vector<bool> hasTrunk(n, false), hasHead(n, false);
	for (size_t i = 0; i < n; ++i) {
		const CF &f = fr[i];
		if (f.hasCluster[CF::kPelvisCluster] && f.hasCluster[CF::kChestCluster]) {
			trunkRel[i] = glm::conjugate(f.cluster[CF::kPelvisCluster].rotation) * f.cluster[CF::kChestCluster].rotation;
			hasTrunk[i] = true;
		}
		if (f.hasCluster[CF::kChestCluster] && f.hasCluster[CF::kHeadCluster]) {
			headRel[i] = glm::conjugate(f.cluster[CF::kChestCluster].rotation) * f.cluster[CF::kHeadCluster].rotation;
			hasHead[i] = true;
		}
	}
	size_t lo = 0, hi = 0;
	for (size_t i = 0; i < n; ++i) {
		while (lo < i && fr[i].t - fr[lo].t > o.speedWindow)
			++lo;
		if (hi < i)
			hi = i;
		while (hi + 1 < n && fr[hi + 1].t - fr[i].t <= o.speedWindow)
			++hi;
		const double dt = fr[hi].t - fr[lo].t;
		if (!(dt > 0.0))
			continue;
		const CF &a = fr[lo], &b = fr[hi];
		double v = 0.0;
		for (int c = 0; c < 3; ++c)
			if (a.hasCluster[c] && b.hasCluster[c])
				v = std::max(v, glm::length(b.cluster[c].position - a.cluster[c].position) / dt);
		for (int m = 0; m < 4; ++m)
			if (a.hasMarker[m] && b.hasMarker[m]) {
				const double vm = glm::length(b.marker[m] - a.marker[m]) / dt;
				v = std::max(v, vm);
				if (m >= CF::kLFootMarker)
					footSpeed[i][static_cast<size_t>(m - CF::kLFootMarker)] = vm;
			}
		speed[i] = v;
		if (hasTrunk[lo] && hasTrunk[hi])
			trunkRate[i] = angleDegrees(trunkRel[lo], trunkRel[hi]) / dt;
		if (hasHead[lo] && hasHead[hi])
			headRate[i] = angleDegrees(headRel[lo], headRel[hi]) / dt;
	}

	// A leg swings: its foot raised or moving while the other stands flat
	// and still (a straight leg's foot skims the floor at the bottom of a
	// swing).
	auto swinging = [&](size_t i, int side) {
		const int other = 1 - side;
		const bool moving = footUp(fr[i], side) || footSpeed[i][static_cast<size_t>(side)] >= o.swingSpeed;
		return moving && fr[i].hasMarker[CF::kLFootMarker + other] && footFlat(fr[i], other) &&
		       footSpeed[i][static_cast<size_t>(other)] < o.stillSpeed;
	};
	// Rest: still frames with both feet flat; all frames when none.
	std::vector<size_t> still;
	for (size_t i = 0; i < n; ++i)
		if (speed[i] < o.stillSpeed && footFlat(fr[i], 0) && footFlat(fr[i], 1))
			still.push_back(i);
	std::vector<size_t> restFrames = still;
	if (restFrames.empty())
		for (size_t i = 0; i < n; ++i)
			restFrames.push_back(i);
	std::vector<Quat> tq, hq;
	std::vector<double> pelvisY;
	for (size_t i : restFrames) {
		if (hasTrunk[i])
			tq.push_back(trunkRel[i]);
		if (hasHead[i])
			hq.push_back(headRel[i]);
		if (fr[i].hasCluster[CF::kPelvisCluster])
			pelvisY.push_back(fr[i].cluster[CF::kPelvisCluster].position.y);
	}
	const Quat trunkRest = meanRotation(tq), headRest = meanRotation(hq);
	// The relaxed hands relative to the chest cluster (world axes: a bent
	// trunk carries the shoulders and the hanging hands together).
	std::array<bool, 2> haveRelaxed{false, false};
	std::array<Vec3, 2> relaxedHand{Vec3(0.0), Vec3(0.0)};
	for (int side = 0; side < 2 && !still.empty(); ++side) {
		std::vector<double> c[3];
		for (size_t i : still) {
			const CF &f = fr[i];
			if (!f.hasCluster[CF::kChestCluster] || !f.hasMarker[CF::kLHandMarker + side])
				continue;
			const Vec3 rel = f.marker[CF::kLHandMarker + side] - f.cluster[CF::kChestCluster].position;
			for (int k = 0; k < 3; ++k)
				c[k].push_back(rel[k]);
		}
		if (c[0].size() >= 10) {
			haveRelaxed[static_cast<size_t>(side)] = true;
			relaxedHand[static_cast<size_t>(side)] = Vec3(percentileOf(c[0], 0.5), percentileOf(c[1], 0.5), percentileOf(c[2], 0.5));
		}
	}
	d.standingPelvisHeight = still.empty() ? percentileOf(pelvisY, 0.9) : percentileOf(pelvisY, 0.5);

	std::vector<double> steps;
	for (size_t i = 1; i < n; ++i)
		if (fr[i].t > fr[i - 1].t)
			steps.push_back(fr[i].t - fr[i - 1].t);
	const double frameStep = steps.empty() ? 0.0 : percentileOf(steps, 0.5);

	// Per-step range trackers.
	double headRange = 0.0, trunkRange = 0.0, squatDrop = 0.0;
	double armElev[2][2] = {{1e9, -1e9}, {1e9, -1e9}}; // min, max elevation (deg)
	double legSwing[2] = {0.0, 0.0};

	for (size_t i = 0; i < n; ++i) {
		const CF &f = fr[i];
		const bool flat = footFlat(f, 0) && footFlat(f, 1);
		const bool pelvis = f.hasCluster[CF::kPelvisCluster], chest = f.hasCluster[CF::kChestCluster];
		const double drop = pelvis ? d.standingPelvisHeight - f.cluster[CF::kPelvisCluster].position.y : 0.0;
		const double trunkTurn = hasTrunk[i] ? angleDegrees(trunkRel[i], trunkRest) : 0.0;
		const double headTurn = hasHead[i] ? angleDegrees(headRel[i], headRest) : 0.0;
		// Upright: the chest cluster within 45 deg of straight above the
		// pelvis cluster (60 for the trunk step's bends); the routine is done
		// standing, and lying or crawling must not look like it.
		double upCos = -1.0;
		if (pelvis && chest) {
			const Vec3 tr = f.cluster[CF::kChestCluster].position - f.cluster[CF::kPelvisCluster].position;
			upCos = tr.y / std::max(glm::length(tr), 1e-9);
		}
		const bool upright = upCos >= std::sqrt(0.5), bentUpright = upCos >= 0.5;
		int label = -1;
		bool armsOut = false;
		if (chest) {
			const RigidPose &c = f.cluster[CF::kChestCluster];
			for (int side = 0; side < 2; ++side) {
				const int m = CF::kLHandMarker + side;
				if (!f.hasMarker[m])
					continue;
				const Vec3 rel = f.marker[m] - c.position;
				if (haveRelaxed[static_cast<size_t>(side)] ? glm::length(rel - relaxedHand[static_cast<size_t>(side)]) >= o.armLift
									     : glm::length(rel) >= o.armReach && rel.y >= -o.armBelowChest)
					armsOut = true;
			}
		}
		if (!bentUpright) {
			label = -1;
		} else if (pelvis && flat && drop >= o.squatDrop && upright) {
			label = static_cast<int>(RoutineStep::Squat);
			squatDrop = std::max(squatDrop, drop);
		} else if (pelvis && upright && drop < o.squatDrop && (swinging(i, 0) != swinging(i, 1))) {
			const int side = swinging(i, 0) ? 0 : 1;
			label = static_cast<int>(side == 0 ? RoutineStep::LeftLeg : RoutineStep::RightLeg);
			// Swing about the hip, approximately: the foot's distance from
			// its flat place over the pelvis cluster's standing height.
			const double lever = std::max(0.3, d.standingPelvisHeight - d.footFlatHeight[side]);
			const Vec3 fp = f.marker[CF::kLFootMarker + side];
			const double up = fp.y - d.footFlatHeight[side];
			const Vec3 p = f.cluster[CF::kPelvisCluster].position;
			const double horiz = std::hypot(fp.x - p.x, fp.z - p.z);
			const double swing = std::atan2(std::max(horiz, 1e-9), std::max(lever - up, 1e-9)) * kDeg;
			legSwing[side] = std::max(legSwing[side], swing);
		} else if (chest && flat && upright && armsOut) {
			label = static_cast<int>(RoutineStep::Arms);
			const RigidPose &c = f.cluster[CF::kChestCluster];
			for (int side = 0; side < 2; ++side) {
				const int m = CF::kLHandMarker + side;
				if (!f.hasMarker[m])
					continue;
				const Vec3 rel = f.marker[m] - c.position;
				const double el = std::asin(std::clamp(rel.y / std::max(glm::length(rel), 1e-9), -1.0, 1.0)) * kDeg;
				armElev[side][0] = std::min(armElev[side][0], el);
				armElev[side][1] = std::max(armElev[side][1], el);
			}
		} else if (hasTrunk[i] && flat && (trunkTurn >= o.turnDegrees || trunkRate[i] >= o.turnSpeed)) {
			label = static_cast<int>(RoutineStep::Trunk);
			trunkRange = std::max(trunkRange, trunkTurn);
		} else if (hasHead[i] && flat && upright && trunkTurn < o.restDegrees &&
			   (headTurn >= o.turnDegrees || headRate[i] >= o.turnSpeed)) {
			label = static_cast<int>(RoutineStep::Head);
			headRange = std::max(headRange, headTurn);
		} else if (flat && upright && speed[i] < o.stillSpeed && trunkTurn < o.restDegrees && headTurn < o.turnDegrees) {
			label = static_cast<int>(RoutineStep::StandStill);
		}
		d.label[i] = label;
	}
	// Majority over +-smoothWindow (a sliding histogram).
	{
		std::vector<int> smooth(n, -1);
		std::array<int, kRoutineStepCount + 1> count{};
		size_t a = 0, b = 0; // window [a, b)
		for (size_t i = 0; i < n; ++i) {
			while (b < n && fr[b].t - fr[i].t <= o.smoothWindow)
				++count[static_cast<size_t>(d.label[b++] + 1)];
			while (a < i && fr[i].t - fr[a].t > o.smoothWindow)
				--count[static_cast<size_t>(d.label[a++] + 1)];
			int best = d.label[i] + 1;
			for (int k = 0; k <= kRoutineStepCount; ++k)
				if (count[static_cast<size_t>(k)] > count[static_cast<size_t>(best)])
					best = k;
			smooth[i] = best - 1;
		}
		d.label.swap(smooth);
	}
	for (size_t i = 0; i < n; ++i) {
		const int label = d.label[i];
		if (label >= 0) {
			StepSeen &s = d.steps[label];
			if (s.frames == 0)
				s.first = fr[i].t;
			s.last = fr[i].t;
			++s.frames;
			s.seconds += frameStep;
		}
	}
	d.steps[static_cast<int>(RoutineStep::StandStill)].range = d.steps[static_cast<int>(RoutineStep::StandStill)].seconds;
	d.steps[static_cast<int>(RoutineStep::Head)].range = headRange;
	d.steps[static_cast<int>(RoutineStep::Trunk)].range = trunkRange;
	double arms = 0.0;
	for (int side = 0; side < 2; ++side)
		if (armElev[side][1] > armElev[side][0])
			arms = std::max(arms, armElev[side][1] - armElev[side][0]);
	d.steps[static_cast<int>(RoutineStep::Arms)].range = arms;
	d.steps[static_cast<int>(RoutineStep::LeftLeg)].range = legSwing[0];
	d.steps[static_cast<int>(RoutineStep::RightLeg)].range = legSwing[1];
	d.steps[static_cast<int>(RoutineStep::Squat)].range = squatDrop;
	return d;
}

} // namespace doppel::solve
