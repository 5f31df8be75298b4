#include "solve/performer_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "model/anthropometry.hpp"
#include "model/body_shape.hpp"
#include "solve/percentile.hpp"
#include "solve/shoulder_fit.hpp"

namespace doppel::solve {

using namespace model;

namespace {

const ObservedMarker *findMarker(const MarkerFrame &f, int marker)
{
	for (const ObservedMarker &m : f.markers)
		if (m.marker == marker && std::isfinite(m.position.x) && std::isfinite(m.position.y) &&
		    std::isfinite(m.position.z))
			return &m;
	return nullptr;
}

Quat levelHeading(const Quat &pelvis)
{
	Vec3 fwd = pelvis * Vec3(0, 0, 1);
	return glm::angleAxis(std::atan2(fwd.x, fwd.z), Vec3(0, 1, 0));
}

struct Sample {
	SegmentPose pelvis, chest;
	const MarkerFrame *frame;
};

// Stature (metres) from how high the head origin (the neck joint, placed by
// the head cluster pose and the marker set's nominal cluster offset) stands
// above the foot markers; 0 when fewer than 10 frames show the head cluster
// with the performer upright, or a foot marker is never seen.
//
// Only standing frames say it: frames where both foot markers are within
// 3 cm of their lowest (flat on the floor; all upright frames when fewer
// than 10 qualify), and of those the 90th
// percentile head height (upright, not nodding or bending; a high percentile
// rather than the maximum so that a few noisy frames do not set it). A flat
// foot's marker sits at the ankle joint's height in the marker set (offset
// along the foot, none up), so the height measured is the neck above the
// ankle: the body shape's neckAboveAnkle (0.776 H for the CMU mean) times the
// stature. The floor's own height is not needed.
//
// Why not the cap's height above the floor less the marker radius (7.5 mm,
// booth13's 15 mm markers) and cap plus hair (~5 mm), as a cap on top of the
// head would give: the marker set places the head cluster a fixed 0.20 m
// above the head origin, while the body shape puts the vertex 0.19 H above it
// (CMU mean; 0.14 H in the published proportions). The cluster then sits a
// stature-dependent distance below the vertex, which would bias that reading
// by several per cent across 1.50-1.90 m. Measured from the head origin, the
// reading rests on the same nominal cluster offset the solver places the
// head with. On a real booth the two agree only if the nominal offset fits
// the player's head.
double statureFromHead(const std::vector<Sample> &samples, const MarkerSet &set, int headCl,
		       const BodyShape &body)
{
	auto lfoot = set.singleMarkerOn(kLFoot), rfoot = set.singleMarkerOn(kRFoot);
	struct Row {
		double head, foot[2];
	};
	// Upright: the pelvis-to-head line within 45 deg of vertical (standing,
	// walking, leaning; not lying on the floor). Scale-free, as the head's
	// height above the pelvis origin differs between skeletons (0.28 m on
	// CMU subject 16, whose Hips joint sits high, 0.5 m in the prior).
	const double kUprightCos = std::sqrt(0.5); // cos 45 deg
	std::vector<Row> rows;
	std::vector<double> footY[2];
	for (const Sample &s : samples) {
		auto h = clusterSegmentPose(*s.frame, set, headCl);
		if (!h)
			continue;
		const Vec3 trunk = h->position - s.pelvis.position;
		if (!(trunk.y > kUprightCos * glm::length(trunk)))
			continue;
		Row r{h->position.y, {NAN, NAN}};
		int side = 0;
		for (auto fm : {lfoot, rfoot}) {
			if (fm) {
				if (const ObservedMarker *om = findMarker(*s.frame, *fm)) {
					r.foot[side] = om->position.y;
					footY[side].push_back(om->position.y);
				}
			}
			++side;
		}
		rows.push_back(r);
	}
	if (rows.size() < 10 || footY[0].empty() || footY[1].empty())
		return 0.0;
	const double flat[2] = {percentileOf(footY[0], 0.05), percentileOf(footY[1], 0.05)};
	std::vector<double> standing, all;
	for (const Row &r : rows) {
		double above = r.head - 0.5 * (flat[0] + flat[1]);
		all.push_back(above);
		if (r.foot[0] <= flat[0] + 0.03 && r.foot[1] <= flat[1] + 0.03)
			standing.push_back(above);
	}
	double neck = percentileOf(standing.size() >= 10 ? standing : all, 0.9);
	return neck / body.neckAboveAnkle;
}

} // namespace

std::string CalibrationReport::summary() const
{
	std::ostringstream ss;
	ss.precision(3);
	ss << "calibration: " << framesUsed << " frames, stature " << stature << " m ("
	   << (statureMeasured ? "measured" : statureFromTrunk ? "from the trunk, never upright" : "prior, never upright") << ", scale " << scale << "), legs "
	   << legLength[0] << "/" << legLength[1] << " m, arms " << armLength[0] << "/"
	   << armLength[1] << " m";
	if (shoulderFitted[0] || shoulderFitted[1]) {
		ss << ", shoulders fitted to straight-arm motion:";
		for (int s = 0; s < 2; ++s)
			ss << (s ? " right " : " left ")
			   << (shoulderFitted[s] ? std::to_string(static_cast<int>(std::lround(shoulderFitRms[s] * 1000.0))) + " mm rms"
						 : std::string("no"));
	}
	return ss.str();
}

PerformerModel calibratePerformer(const std::vector<MarkerFrame> &frames, const MarkerSet &set,
				  const CalibrationOptions &options, CalibrationReport *report)
{
	auto pelvisCl = set.clusterOn(kPelvis), chestCl = set.clusterOn(kChest),
	     headCl = set.clusterOn(kHead);
	if (!pelvisCl || !chestCl)
		throw std::invalid_argument("calibration: marker set '" + set.name +
					    "' has no pelvis or chest cluster");

	std::vector<Sample> samples;
	Vec3 spine(0.0), neck(0.0);
	int nNeck = 0;
	for (const MarkerFrame &f : frames) {
		auto p = clusterSegmentPose(f, set, *pelvisCl);
		auto c = clusterSegmentPose(f, set, *chestCl);
		if (!p || !c)
			continue;
		samples.push_back({*p, *c, &f});
		spine += glm::conjugate(p->rotation) * (c->position - p->position);
		if (headCl) {
			if (auto h = clusterSegmentPose(f, set, *headCl)) {
				neck += glm::conjugate(c->rotation) * (h->position - c->position);
				++nNeck;
			}
		}
	}
	if (samples.size() < 10)
		throw std::invalid_argument("calibration: only " + std::to_string(samples.size()) +
					    " frames show both the pelvis and chest clusters; need 10");
	spine /= static_cast<double>(samples.size());

	// Stature from the standing height of the head origin (see
	// statureFromHead). When the window never shows the performer upright,
	// from the trunk's length against the body shape's: a poorer measure
	// (trunk/stature scatter 6.5 % across the CMU subjects against 1.7 % for
	// the legs) and one that, like the head-height reading, holds only if the
	// marker set's cluster offsets place the pelvis, chest and head origins
	// where the body shape has them (CMU Spine sits about 0.08 H above Hips,
	// the published xiphoid about 0.21 H above the pelvis origin).
	const bool published = options.prior.body == BodyModel::Published;
	const BodyShape body = published ? publishedBodyShape() : cmuMeanBodyShape();
	double stature = headCl ? statureFromHead(samples, set, *headCl, body) : 0.0;
	const bool statureMeasured = stature > 0.0;
	bool statureFromTrunk = false;
	if (!statureMeasured) {
		// Never upright (lying, crawling): the trunk's length, pelvis origin
		// to chest origin to head origin, against the body shape's, when the
		// head cluster was seen; else the prior's stature.
		const double shapeTrunk = glm::length(body.chest) + glm::length(body.neck);
		if (nNeck > 0 && shapeTrunk > 0.0) {
			stature = (glm::length(spine) + glm::length(neck / static_cast<double>(nNeck))) / shapeTrunk;
			statureFromTrunk = true;
		} else {
			stature = options.prior.stature;
		}
	}
	double scale = std::clamp(stature / options.prior.stature, 0.6, 1.5);
	Proportions pr = options.prior;
	pr.stature *= scale;
	PerformerModel pm;
	pm.markerSet = set;
	Skeleton &sk = pm.skeleton;
	sk = makeSkeleton(pr);
	sk.offset[kChest] = spine - sk.offset[kAbdomen];
	sk.tip[kAbdomen] = sk.offset[kChest];
	if (nNeck > 0) {
		sk.offset[kHead] = neck / static_cast<double>(nNeck);
		sk.tip[kChest] = sk.offset[kHead];
		// The clavicles start at the head origin (as in makeSkeleton), and
		// the shoulder joint centres keep the body shape's place relative
		// to it: the measured landmark nearest to them.
		for (int clav : {kLClavicle, kRClavicle})
			sk.offset[clav] = sk.offset[kHead];
	}

	CalibrationReport rep;
	rep.framesUsed = static_cast<int>(samples.size());
	rep.scale = scale;
	rep.stature = pr.stature;
	rep.statureMeasured = statureMeasured;
	rep.statureFromTrunk = statureFromTrunk;
	// Limb lengths from the longest root-to-end distances.
	for (int side = 0; side < 2; ++side) {
		const int thigh = kLThigh + 4 * side, shin = thigh + 1, foot = thigh + 2;
		const int clav = kLClavicle + 4 * side, upper = clav + 1, fore = clav + 2, hand = clav + 3;
		std::vector<double> legD, armD, footY;
		auto footM = set.singleMarkerOn(foot), handM = set.singleMarkerOn(hand);
		for (const Sample &s : samples) {
			if (footM) {
				if (const ObservedMarker *om = findMarker(*s.frame, *footM))
					footY.push_back(om->position.y);
			}
		}
		// Feet are flat on the floor at their lowest; only those frames say
		// where the ankle is (a level foot), so only they measure the leg.
		double flatY = footY.empty() ? 0.0 : percentileOf(footY, 0.05);
		pm.footFlatHeight[side] = flatY;
		auto measureLeg = [&]() {
			legD.clear();
			for (const Sample &s : samples) {
				if (!footM)
					break;
				const ObservedMarker *om = findMarker(*s.frame, *footM);
				if (om && om->position.y <= flatY + 0.01) {
					Vec3 hip = s.pelvis.position + s.pelvis.rotation * sk.offset[thigh];
					Vec3 ankle = om->position - levelHeading(s.pelvis.rotation) *
									 set.markers[*footM].offsetInSegment;
					legD.push_back(glm::length(ankle - hip));
				}
			}
		};
		std::vector<Vec3> handsInChest;
		for (const Sample &s : samples) {
			if (handM) {
				if (const ObservedMarker *om = findMarker(*s.frame, *handM)) {
					handsInChest.push_back(glm::conjugate(s.chest.rotation) *
							       (om->position - s.chest.position));
					armD.push_back(glm::length(handsInChest.back() -
								   (sk.offset[clav] + sk.offset[upper])));
				}
			}
		}
		// A straight-arm range of motion (arm circles) locates the shoulder
		// joint centre and measures the arm: the hand marker then stays on a
		// sphere around the shoulder (shoulder_fit.hpp).
		std::optional<SphereFit> shoulderFit;
		if (handM && options.fitShoulders)
			shoulderFit = fitShoulderCentre(handsInChest, sk.offset[clav] + sk.offset[upper]);
		// Legs: measured directly (the spine says little about leg length).
		// The hip joint centre the distance is measured from depends on the
		// leg length [Ha], so measure, place the hip, and measure again.
		// The CMU body shape places the hip for the stature (makeSkeleton),
		// the published one from the leg length [Ha].
		double leg0 = glm::length(sk.offset[shin]) + glm::length(sk.offset[foot]);
		double leg = leg0;
		for (int iter = 0; iter < (published ? 2 : 1); ++iter) {
			measureLeg();
			if (legD.empty())
				break;
			leg = percentileOf(legD, options.percentile) * options.legBentCorrection;
			// The flat-foot distance only errs short (a knee that stays
			// bent: running, a boxing stance, lying curled up), so a
			// measured stature puts a floor under it: the body shape's leg
			// for that stature (CMU subjects' leg/stature scatter 1.7 %).
			// A performer with legs shorter than that calibrates long by the
			// difference (a scripted performer with legScale 0.93 by about
			// 1.5 %), which the expected-flexion IK's 4 % absorbs.
			if (statureMeasured || statureFromTrunk)
				leg = std::max(leg, (body.thigh + body.shin) * pr.stature * pr.legScale);
			leg = std::clamp(leg, 0.6, 1.3);
			if (published) {
				Vec3 hip = hipJointCentre(leg, pr.stature);
				sk.offset[thigh] = side == 0 ? hip : mirrorX(hip);
			}
		}
		const double thighPerLeg = body.thigh / (body.thigh + body.shin);
		sk.offset[shin] = Vec3(0.0, -thighPerLeg * leg, 0.0);
		sk.offset[foot] = Vec3(0.0, -(1.0 - thighPerLeg) * leg, 0.0);
		sk.tip[kPelvis] = sk.offset[thigh] * Vec3(0.0, 1.0, 1.0);
		sk.tip[thigh] = sk.offset[shin];
		sk.tip[shin] = sk.offset[foot];
		rep.legLength[side] = leg;

		// Arms: the published arm length for the measured stature (not the
		// arm-to-leg ratio: legs vary against stature more than arms do
		// between skeletons; CMU's hip-to-ankle is ~0.59 H where Winter's is
		// 0.49 H, which put the arms 9 cm long), unless the window shows an
		// arm straight enough to measure it. A reach of at least
		// straightArmReach times the prior means the elbow came within about
		// 60 degrees of straight (2 cos 30 = 0.87 for equal halves); the
		// longest reach then is the arm (a prior longer than the reach would
		// bend the elbow where there is no bend).
		const double armPerH = options.armPerH > 0.0 ? options.armPerH : body.upperArm + body.forearm;
		double arm = armPerH * pr.stature * pr.armScale;
		if (shoulderFit) {
			// The marker of a straight arm with a straight wrist sits
			// |offset| from the wrist: along the arm by `along`, across it by
			// `across`, so the sphere's radius is hypot(arm + along, across).
			Vec3 dir = glm::normalize(sk.offset[hand]);
			const Vec3 off = set.markers[*handM].offsetInSegment;
			const double along = glm::dot(off, dir);
			const double across = glm::length(off - along * dir);
			sk.offset[upper] = shoulderFit->centre - sk.offset[clav];
			arm = std::sqrt(std::max(0.0, shoulderFit->radius * shoulderFit->radius - across * across)) - along;
			rep.shoulderFitted[side] = true;
			rep.shoulderFitRms[side] = shoulderFit->rms;
		} else if (!armD.empty()) {
			// A straight arm puts the marker beyond the wrist by the part of
			// its offset that lies along the hand.
			Vec3 along = glm::normalize(sk.offset[hand]);
			double beyond = std::max(0.0, glm::dot(set.markers[*handM].offsetInSegment, along));
			double reach = percentileOf(armD, options.percentile) - beyond;
			const double prior = arm;
			if (reach >= options.straightArmReach * arm)
				arm = reach;
			// A reach still short of the prior may be a bent elbow (a
			// boxing guard): it shortens the arm by at most the CMU
			// subjects' arm/stature scatter (4.5 %). So a reach of 0.87-0.955
			// of the prior gives 0.955 of it while a shorter one keeps the
			// prior: two regimes, not one curve (a reach under 0.87 says the
			// elbow was bent, nothing about the arm). Measured against the
			// single curve max(reach, 0.955 prior) on the CMU clips: that
			// shortened the runners' never-straight arms (09_01 p95 6.96 ->
			// 7.68 cm).
			arm = std::max(arm, options.shortestArmOfPrior * prior);
		}
		arm = std::clamp(arm, 0.35, 0.95);
		const double sx = side == 0 ? 1.0 : -1.0;
		const double upperPerArm = body.upperArm / (body.upperArm + body.forearm);
		sk.offset[fore] = Vec3(sx * upperPerArm * arm, 0.0, 0.0);
		sk.offset[hand] = Vec3(sx * (1.0 - upperPerArm) * arm, 0.0, 0.0);
		sk.tip[upper] = sk.offset[fore];
		sk.tip[fore] = sk.offset[hand];
		rep.armLength[side] = arm;
	}
	if (options.skeleton) {
		sk = *options.skeleton;
		// Known bones: only the end joints behind the markers are uncertain.
		pm.legLengthSigma = 0.03;
		pm.armLengthSigma = 0.03;
		for (int side = 0; side < 2; ++side) {
			const int thigh = kLThigh + 4 * side, upper = kLUpperArm + 4 * side;
			rep.legLength[side] = glm::length(sk.offset[thigh + 1]) + glm::length(sk.offset[thigh + 2]);
			rep.armLength[side] = glm::length(sk.offset[upper + 1]) + glm::length(sk.offset[upper + 2]);
		}
	}
	if (report)
		*report = rep;
	return pm;
}

} // namespace doppel::solve
