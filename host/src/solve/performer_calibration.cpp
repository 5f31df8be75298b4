#include "solve/performer_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "model/anthropometry.hpp"
#include "model/body_shape.hpp"
#include "solve/percentile.hpp"
#include "solve/score.hpp"
#include "solve/shoulder_fit.hpp"

namespace doppel::solve {

using namespace model;
using CF = CalibrationFrame;

namespace {

// The crown of the head as a sphere (metres per metre of stature): a cap
// worn off the vertex sits lower and tilts with the scalp. About 9.5 cm for
// 1.73 m (head breadth 0.087 H and length 0.11 H, Winter 2009 / de Leva
// 1996 proportions, rounded to the crown's curvature).
constexpr double kCrownRadiusPerH = 0.055;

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

Vec3 inFrame(const RigidPose &p, const Vec3 &world) { return glm::conjugate(p.rotation) * (world - p.position); }
Vec3 toWorld(const RigidPose &p, const Vec3 &local) { return p.rotation * local + p.position; }

// Inverse-variance combination of two estimates, per axis.
PointEstimate fuse(const PointEstimate &a, const PointEstimate &b)
{
	PointEstimate r;
	for (int i = 0; i < 3; ++i) {
		const double sa = std::max(a.sigma[i], 1e-4), sb = std::max(b.sigma[i], 1e-4);
		const double wa = 1.0 / (sa * sa), wb = 1.0 / (sb * sb);
		r.value[i] = (wa * a.value[i] + wb * b.value[i]) / (wa + wb);
		r.sigma[i] = 1.0 / std::sqrt(wa + wb);
	}
	r.source = a.source == b.source ? a.source : EstimateSource::Combined;
	return r;
}

Estimate fuse(const Estimate &a, const Estimate &b)
{
	const double sa = std::max(a.sigma, 1e-4), sb = std::max(b.sigma, 1e-4);
	const double wa = 1.0 / (sa * sa), wb = 1.0 / (sb * sb);
	Estimate r;
	r.value = (wa * a.value + wb * b.value) / (wa + wb);
	r.sigma = 1.0 / std::sqrt(wa + wb);
	r.source = a.source == b.source ? a.source : EstimateSource::Combined;
	return r;
}

PointEstimate point(const Vec3 &v, double sigma, EstimateSource s) { return {v, Vec3(sigma), s}; }
PointEstimate point(const Vec3 &v, const Vec3 &sigma, EstimateSource s) { return {v, sigma, s}; }
Vec3 hypot3(const Vec3 &a, double b) { return glm::sqrt(a * a + Vec3(b * b)); }

// A uniform spread over +-range has standard deviation range / sqrt(3).
double uniformSigma(double range) { return range / std::sqrt(3.0); }

int stepIndex(RoutineStep s) { return static_cast<int>(s); }

} // namespace

const char *sourceName(EstimateSource s)
{
	switch (s) {
	case EstimateSource::Measured:
		return "measured";
	case EstimateSource::Combined:
		return "combined";
	case EstimateSource::Prior:
		break;
	}
	return "prior";
}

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
	ss << "; neck " << (neckMeasured ? "measured" : "prior") << " (" << static_cast<int>(neckRangeDegrees)
	   << " deg), hips " << sourceName(hip[0].source) << "/" << sourceName(hip[1].source);
	ss << "; steps used:";
	bool any = false;
	for (const StepReport &s : steps)
		if (s.used) {
			ss << " " << routineStep(s.step).name;
			any = true;
		}
	if (!any)
		ss << " none";
	if (quickStart)
		ss << " (quick start)";
	return ss.str();
}

std::vector<std::string> CalibrationReport::missed() const
{
	std::vector<std::string> out;
	for (const StepReport &s : steps)
		if (!s.used)
			out.push_back(std::string(routineStep(s.step).name) + ": " + s.note);
	return out;
}

CalibrationFrame calibrationFrame(const MarkerFrame &f, const MarkerSet &set)
{
	CalibrationFrame c;
	c.t = f.t;
	const int segs[3] = {kPelvis, kChest, kHead};
	for (int i = 0; i < 3; ++i) {
		auto ci = set.clusterOn(segs[i]);
		if (!ci)
			continue;
		if (auto sp = clusterSegmentPose(f, set, *ci)) {
			c.cluster[i].rotation = sp->rotation;
			c.cluster[i].position = sp->position + sp->rotation * set.clusters[*ci].originInSegment;
			c.hasCluster[i] = true;
		}
	}
	const int ends[4] = {kLHand, kRHand, kLFoot, kRFoot};
	for (int i = 0; i < 4; ++i) {
		auto mi = set.singleMarkerOn(ends[i]);
		if (!mi)
			continue;
		if (const ObservedMarker *om = findMarker(f, *mi)) {
			c.marker[i] = om->position;
			c.hasMarker[i] = true;
		}
	}
	return c;
}

PerformerCalibrator::PerformerCalibrator(MarkerSet set, CalibrationOptions options)
    : set_(std::move(set)), options_(std::move(options))
{
}

void PerformerCalibrator::add(const MarkerFrame &frame)
{
	if (skipped_ + 1 < thin_) {
		++skipped_;
		return;
	}
	skipped_ = 0;
	frames_.push_back(calibrationFrame(frame, set_));
	if (static_cast<int>(frames_.size()) > std::max(100, options_.maxFrames)) {
		// Bounded: drop every other frame and keep one in twice as many
		// from now on.
		size_t k = 0;
		for (size_t i = 0; i < frames_.size(); i += 2)
			frames_[k++] = frames_[i];
		frames_.resize(k);
		thin_ *= 2;
	}
}

void PerformerCalibrator::add(const std::vector<MarkerFrame> &frames)
{
	for (const MarkerFrame &f : frames)
		add(f);
}

PerformerModel PerformerCalibrator::calibrate(CalibrationReport *report) const
{
	return calibrateFrames(frames_, set_, options_, report);
}

PerformerModel calibratePerformer(const std::vector<MarkerFrame> &frames, const MarkerSet &set,
				  const CalibrationOptions &options, CalibrationReport *report)
{
	std::vector<CalibrationFrame> cf;
	cf.reserve(frames.size());
	for (const MarkerFrame &f : frames)
		cf.push_back(calibrationFrame(f, set));
	return calibrateFrames(cf, set, options, report);
}

PerformerModel calibrateFrames(const std::vector<CalibrationFrame> &frames, const MarkerSet &set,
				  const CalibrationOptions &options, CalibrationReport *report)
{
	const auto pelvisCl = set.clusterOn(kPelvis), chestCl = set.clusterOn(kChest), headCl = set.clusterOn(kHead);
	if (!pelvisCl || !chestCl)
		throw std::invalid_argument("calibration: marker set '" + set.name +
					    "' has no pelvis or chest cluster");
	// Samples: frames with both trunk clusters.
	std::vector<const CF *> samples;
	for (const CF &f : frames)
		if (f.hasCluster[CF::kPelvisCluster] && f.hasCluster[CF::kChestCluster])
			samples.push_back(&f);
	if (samples.size() < 10)
		throw std::invalid_argument("calibration: only " + std::to_string(samples.size()) +
					    " frames show both the pelvis and chest clusters; need 10");

	const RoutineDetection det = detectRoutine(frames);
	CalibrationReport rep;
	rep.framesUsed = static_cast<int>(samples.size());
	for (int s = 0; s < kRoutineStepCount; ++s) {
		rep.steps[s].step = static_cast<RoutineStep>(s);
		// Seen: at least half a second of its motion (a few frames of play
		// between steps can look like any of them).
		rep.steps[s].seen = det.steps[s].seconds >= 0.5;
		rep.steps[s].seconds = det.steps[s].seconds;
		rep.steps[s].range = det.steps[s].range;
	}
	auto stepFrames = [&](RoutineStep s) {
		std::vector<const CF *> out;
		for (int i : det.framesOf(s))
			out.push_back(&frames[static_cast<size_t>(i)]);
		return out;
	};
	auto markStep = [&](RoutineStep s, bool complete, bool used, const std::string &note) {
		StepReport &r = rep.steps[stepIndex(s)];
		r.complete = complete;
		r.used = used;
		r.seen = r.seen || used; // brief but measured
		if (!r.seen)
			r.note = "not seen";
		else if (!used || !complete)
			r.note = note;
	};

	const bool published = options.prior.body == BodyModel::Published;
	const BodyShape body = published ? publishedBodyShape() : cmuMeanBodyShape();
	const Cluster &pelvisC = set.clusters[static_cast<size_t>(*pelvisCl)];
	const Cluster &chestC = set.clusters[static_cast<size_t>(*chestCl)];
	const Cluster *headC = headCl ? &set.clusters[static_cast<size_t>(*headCl)] : nullptr;
	const auto footM = std::array<std::optional<int>, 2>{set.singleMarkerOn(kLFoot), set.singleMarkerOn(kRFoot)};
	const auto handM = std::array<std::optional<int>, 2>{set.singleMarkerOn(kLHand), set.singleMarkerOn(kRHand)};
	const double ankleHeightPerH = kMtpHeightPerH - body.toe.y;

	// ---- Standing frames: the stand step, else upright frames with both
	// feet flat, else upright ones.
	const std::vector<const CF *> stand = stepFrames(RoutineStep::StandStill);
	const bool stood = stand.size() >= 20;
	std::vector<const CF *> upright;
	{
		std::vector<const CF *> flat, any;
		for (const CF *f : samples) {
			if (!headCl || !f->hasCluster[CF::kHeadCluster])
				continue;
			const Vec3 trunk = f->cluster[CF::kHeadCluster].position - f->cluster[CF::kPelvisCluster].position;
			if (!(trunk.y > std::sqrt(0.5) * glm::length(trunk)))
				continue;
			any.push_back(f);
			bool both = true;
			for (int side = 0; side < 2; ++side) {
				const int m = CF::kLFootMarker + side;
				if (!f->hasMarker[m] || f->marker[m].y > det.footFlatHeight[side] + 0.03)
					both = false;
			}
			if (both)
				flat.push_back(f);
		}
		upright = flat.size() >= 10 ? flat : any;
	}
	bool haveFeet[2] = {false, false};
	for (const CF &f : frames)
		for (int side = 0; side < 2; ++side)
			haveFeet[side] = haveFeet[side] || f.hasMarker[CF::kLFootMarker + side];

	// ---- Stature.
	double stature = 0.0;
	double statureSigma = 0.0;
	bool statureFromTrunk = false;
	const double footOffsetY = footM[0] ? set.markers[static_cast<size_t>(*footM[0])].offsetInSegment.y : 0.0;
	double floor = options.floorHeight;
	const bool canMeasure = headCl && upright.size() >= 10 && haveFeet[0] && haveFeet[1];
	if (canMeasure) {
		std::vector<double> capY, headOriginY;
		const std::vector<const CF *> &use = stood ? stand : upright;
		for (const CF *f : use) {
			if (!f->hasCluster[CF::kHeadCluster])
				continue;
			capY.push_back(f->cluster[CF::kHeadCluster].position.y);
			const RigidPose &h = f->cluster[CF::kHeadCluster];
			headOriginY.push_back((h.position - h.rotation * headC->originInSegment).y);
		}
		if (capY.size() >= 10) {
			const double flatMean = 0.5 * (det.footFlatHeight[0] + det.footFlatHeight[1]);
			const double p = stood ? 0.5 : 0.9;
			if (headC->aboveVertex >= 0.0) {
				// The cap over the vertex: stature = its height above the
				// floor less its clearance. A cap worn off the vertex sits
				// lower on the round crown (a sphere of kCrownRadiusPerH H)
				// and tilts with it: at a tilt a from vertical its centroid
				// is (r + lift) cos a - r above the vertex.
				std::vector<double> hs;
				for (const CF *f : use) {
					if (!f->hasCluster[CF::kHeadCluster])
						continue;
					const RigidPose &c = f->cluster[CF::kHeadCluster];
					const double cosA = std::clamp((c.rotation * Vec3(0, 1, 0)).y, 0.5, 1.0);
					hs.push_back((c.position.y - floor - headC->aboveVertex * cosA) /
						     (1.0 + kCrownRadiusPerH * (cosA - 1.0)));
				}
				double h = percentileOf(hs, p);
				const double cap = percentileOf(capY, p);
				if (!(flatMean > floor - 0.01 && flatMean < floor + 0.15)) {
					// The feet are not on a floor at floorHeight (a recording
					// in another frame): the floor from the flat feet, their
					// markers at the ankle's height (ankleHeightPerH H) plus
					// their nominal offset.
					h = (cap - headC->aboveVertex - flatMean + footOffsetY) / (1.0 - ankleHeightPerH);
					floor = flatMean - footOffsetY - ankleHeightPerH * h;
				}
				stature = h;
				// A cap off the vertex sits lower on the curved head (5 cm
				// off: about 1.3 cm), hair; more when never still.
				statureSigma = stood ? 0.01 : 0.02;
			} else {
				const double neck = percentileOf(headOriginY, p) - flatMean;
				stature = neck / body.neckAboveAnkle;
				statureSigma = 0.03 * stature;
			}
		}
	}
	const bool statureMeasured = stature > 0.0;
	if (!statureMeasured) {
		Vec3 spine(0.0), neck(0.0);
		int nNeck = 0;
		for (const CF *f : samples) {
			const RigidPose &P = f->cluster[CF::kPelvisCluster], &C = f->cluster[CF::kChestCluster];
			const Vec3 pOrigin = P.position - P.rotation * pelvisC.originInSegment;
			const Vec3 cOrigin = C.position - C.rotation * chestC.originInSegment;
			spine += glm::conjugate(P.rotation) * (cOrigin - pOrigin);
			if (headC && f->hasCluster[CF::kHeadCluster]) {
				const RigidPose &H = f->cluster[CF::kHeadCluster];
				neck += glm::conjugate(C.rotation) * (H.position - H.rotation * headC->originInSegment - cOrigin);
				++nNeck;
			}
		}
		spine /= static_cast<double>(samples.size());
		const double shapeTrunk = glm::length(body.chest) + glm::length(body.neck);
		if (nNeck > 0 && shapeTrunk > 0.0) {
			stature = (glm::length(spine) + glm::length(neck / static_cast<double>(nNeck))) / shapeTrunk;
			statureFromTrunk = true;
			statureSigma = 0.065 * stature;
		} else {
			stature = options.prior.stature;
			statureSigma = 0.1 * stature;
		}
	}
	const double scale = std::clamp(stature / options.prior.stature, 0.6, 1.5);
	Proportions pr = options.prior;
	pr.stature *= scale;
	const double H = pr.stature;
	PerformerModel pm;
	pm.markerSet = set;
	Skeleton &sk = pm.skeleton;
	sk = makeSkeleton(pr);
	rep.scale = scale;
	rep.stature = H;
	rep.statureMeasured = statureMeasured;
	rep.statureFromTrunk = statureFromTrunk;
	rep.statureEstimate = {H, statureSigma, statureMeasured ? EstimateSource::Measured : EstimateSource::Prior};
	markStep(RoutineStep::StandStill, stood, statureMeasured && stood,
		 stood ? "" : "fewer than 20 still frames: stature from upright frames or the trunk");

	// The nominal places on the body the calibration starts from (the cap
	// over this stature's vertex).
	const MarkerSet nominal = placedOnBody(set, sk);
	const Vec3 pelvisNominal = nominal.clusters[static_cast<size_t>(*pelvisCl)].originInSegment;
	const Vec3 chestNominal = nominal.clusters[static_cast<size_t>(*chestCl)].originInSegment;
	const double pelvisSigma = uniformSigma(pelvisC.placementRange);
	const double chestSigma = uniformSigma(chestC.placementRange);
	const double shapeSigma = 0.015; // joint centres of the body shape vs a player (CMU scatter 1-2 cm)

	// ---- Neck: SCoRE of the head cluster about the chest cluster.
	PointEstimate neckInHead, neckInChest;
	neckInChest = point(-chestNominal + sk.offset[kHead], std::hypot(chestSigma, shapeSigma), EstimateSource::Prior);
	if (headC) {
		const Vec3 headNominal = nominal.clusters[static_cast<size_t>(*headCl)].originInSegment;
		// The vertex of a player differs from the body shape's by the head's
		// scatter (10 %).
		Vec3 sig(uniformSigma(headC->placementRange));
		if (headC->aboveVertex >= 0.0)
			sig.y = std::hypot(sig.y, 0.1 * sk.tip[kHead].y / std::sqrt(3.0));
		neckInHead = point(-headNominal, sig, EstimateSource::Prior);
		// Standing upright, the neck is below the vertex, which is below the
		// cap's centroid by (r + lift) along the cap's tilted axis less r
		// straight up (the round crown): a prior that needs neither the cap's
		// place nor its turn on the head, only a level head.
		if (stood && headC->aboveVertex >= 0.0) {
			const double r = kCrownRadiusPerH * H;
			Vec3 inHead(0.0), inChest(0.0);
			int n = 0;
			for (const CF *f : stand) {
				if (!f->hasCluster[CF::kHeadCluster] || !f->hasCluster[CF::kChestCluster])
					continue;
				const RigidPose &c = f->cluster[CF::kHeadCluster];
				const Vec3 up(0, 1, 0);
				const Vec3 neck = c.position - (r + headC->aboveVertex) * (c.rotation * up) + (r - sk.tip[kHead].y) * up;
				inHead += inFrame(c, neck);
				inChest += inFrame(f->cluster[CF::kChestCluster], neck);
				++n;
			}
			if (n >= 20) {
				const Vec3 sg(0.015, std::hypot(0.1 * sk.tip[kHead].y / std::sqrt(3.0), 0.01), 0.02);
				neckInHead = point(inHead / static_cast<double>(n), sg, EstimateSource::Combined);
				neckInChest = point(inChest / static_cast<double>(n), sg, EstimateSource::Combined);
			}
		}
		// The head step's frames when the step was seen; else every frame
		// (play turns the head too).
		std::vector<RigidPose> a, b;
		const std::vector<const CF *> moves = stepFrames(RoutineStep::Head);
		for (const CF *f : samples) {
			const int li = det.label[static_cast<size_t>(f - frames.data())];
			const bool use = moves.size() < 50 || li == stepIndex(RoutineStep::Head);
			if (use && f->hasCluster[CF::kHeadCluster]) {
				a.push_back(f->cluster[CF::kChestCluster]);
				b.push_back(f->cluster[CF::kHeadCluster]);
			}
		}
		// The head's nominal place carried into the chest frame (the
		// measured relative pose): as good a neck as the cap's placement.
		if (!a.empty() && neckInChest.source == EstimateSource::Prior) {
			Vec3 m(0.0);
			for (size_t i = 0; i < a.size(); ++i)
				m += inFrame(a[i], toWorld(b[i], neckInHead.value));
			m /= static_cast<double>(a.size());
			neckInChest = fuse(neckInChest, point(m, sig, EstimateSource::Prior));
		}
		auto sc = scoreCentre(a, b, 20);
		const bool ok = sc && sc->rangeDegrees >= 25.0 && 2.0 * sc->sigma < 0.02;
		if (sc) {
			rep.neckRangeDegrees = sc->rangeDegrees;
		}
		if (ok) {
			const double s = std::hypot(2.0 * sc->sigma, 0.003);
			neckInChest = fuse(neckInChest, point(sc->inA, s, EstimateSource::Measured));
			neckInHead = fuse(neckInHead, point(sc->inB, s, EstimateSource::Measured));
			rep.neckMeasured = true;
		}
		const bool headSeen = rep.steps[stepIndex(RoutineStep::Head)].seen;
		const bool full = det.steps[stepIndex(RoutineStep::Head)].range >= 20.0;
		markStep(RoutineStep::Head, full, ok && headSeen,
			 !ok ? "the head turned too little about the chest to locate the neck (need 25 deg)" +
				       std::string(sc ? " (" + std::to_string(static_cast<int>(sc->rangeDegrees)) + " deg)" : "")
			     : full ? "" : "a small nod and turn (under 20 deg): the neck located loosely");
		pm.markerSet.setClusterOrigin(*headCl, -neckInHead.value);
	} else {
		markStep(RoutineStep::Head, false, false, "no head cluster in the marker set");
	}
	rep.neckInHead = neckInHead;
	rep.neckInChest = neckInChest;

	// ---- Lumbar pivot: SCoRE of the chest cluster about the pelvis cluster.
	{
		std::vector<RigidPose> a, b;
		const bool moved = det.steps[stepIndex(RoutineStep::Trunk)].frames >= 50;
		for (const CF *f : samples) {
			const int li = det.label[static_cast<size_t>(f - frames.data())];
			if (moved && li != stepIndex(RoutineStep::Trunk) && li != stepIndex(RoutineStep::StandStill))
				continue;
			a.push_back(f->cluster[CF::kPelvisCluster]);
			b.push_back(f->cluster[CF::kChestCluster]);
		}
		auto sc = scoreCentre(a, b, 20);
		const bool ok = sc && sc->rangeDegrees >= 10.0 && 2.0 * sc->sigma < 0.03;
		const Vec3 lumbarPrior = -pelvisNominal + sk.offset[kAbdomen];
		rep.lumbarInPelvis = point(lumbarPrior, std::hypot(pelvisSigma, shapeSigma), EstimateSource::Prior);
		rep.lumbarInChest = point(-chestNominal - sk.offset[kChest], std::hypot(chestSigma, shapeSigma),
					  EstimateSource::Prior);
		if (sc)
			rep.lumbarRangeDegrees = sc->rangeDegrees;
		if (ok) {
			const double s = std::hypot(2.0 * sc->sigma, 0.01);
			rep.lumbarInPelvis = point(sc->inA, s, EstimateSource::Measured);
			rep.lumbarInChest = point(sc->inB, s, EstimateSource::Measured);
			rep.lumbarMeasured = true;
		}
		const bool seen = rep.steps[stepIndex(RoutineStep::Trunk)].seen;
		const bool full = det.steps[stepIndex(RoutineStep::Trunk)].range >= 15.0;
		markStep(RoutineStep::Trunk, full, ok && seen,
			 !ok ? "the trunk bent too little to locate the lumbar pivot"
			     : full ? "" : "a small bend (under 15 deg): the lumbar pivot located loosely");
	}

	// ---- Shoulders: sphere fits of the hand markers in the chest cluster.
	std::optional<SphereFit> shoulderFit[2];
	PointEstimate shoulder[2];
	for (int side = 0; side < 2; ++side) {
		const int upper = kLUpperArm + 4 * side;
		shoulder[side] = point(neckInChest.value + sk.offset[upper], hypot3(neckInChest.sigma, 0.02),
				       neckInChest.source == EstimateSource::Prior ? EstimateSource::Prior : EstimateSource::Combined);
		if (!handM[side] || !options.fitShoulders)
			continue;
		// The arms step's frames when it was seen, else every frame (a
		// straight-arm move during play).
		std::vector<Vec3> hands;
		const bool circled = det.steps[stepIndex(RoutineStep::Arms)].frames >= 50;
		for (const CF *f : samples) {
			const int li = det.label[static_cast<size_t>(f - frames.data())];
			if (circled && li != stepIndex(RoutineStep::Arms))
				continue;
			if (f->hasMarker[CF::kLHandMarker + side])
				hands.push_back(inFrame(f->cluster[CF::kChestCluster], f->marker[CF::kLHandMarker + side]));
		}
		shoulderFit[side] = fitShoulderCentre(hands, shoulder[side].value);
		if (shoulderFit[side]) {
			const double s = std::hypot(2.0 * shoulderFit[side]->rms, 0.004);
			shoulder[side] = fuse(shoulder[side], point(shoulderFit[side]->centre, s, EstimateSource::Measured));
			rep.shoulderFitted[side] = true;
			rep.shoulderFitRms[side] = shoulderFit[side]->rms;
		}
	}
	{
		const bool seen = rep.steps[stepIndex(RoutineStep::Arms)].seen;
		const bool both = rep.shoulderFitted[0] && rep.shoulderFitted[1];
		markStep(RoutineStep::Arms, both, (rep.shoulderFitted[0] || rep.shoulderFitted[1]),
			 both ? ""
			      : rep.shoulderFitted[0] || rep.shoulderFitted[1]
				? std::string("only the ") + (rep.shoulderFitted[0] ? "left" : "right") +
					  " arm's circles located its shoulder"
				: seen ? "the arm circles were too small, bent or all of one size to locate the shoulders"
				       : "not seen");
		if (!seen && (rep.shoulderFitted[0] || rep.shoulderFitted[1]))
			rep.steps[stepIndex(RoutineStep::Arms)].note = "straight-arm motion outside the arms step";
	}

	// ---- Chest origin (chest cluster frame): the nominal place, the neck
	// and the shoulders, each with the body shape between them.
	PointEstimate chestOrigin = point(-chestNominal, chestSigma, EstimateSource::Prior);
	if (rep.neckMeasured)
		chestOrigin = fuse(chestOrigin, point(neckInChest.value - sk.offset[kHead],
						      hypot3(neckInChest.sigma, shapeSigma), EstimateSource::Measured));
	for (int side = 0; side < 2; ++side)
		if (rep.shoulderFitted[side])
			chestOrigin = fuse(chestOrigin,
					   point(shoulder[side].value - sk.offset[kHead] - sk.offset[kLUpperArm + 4 * side],
						 hypot3(shoulder[side].sigma, 0.02), EstimateSource::Measured));
	pm.markerSet.setClusterOrigin(*chestCl, -chestOrigin.value);
	// The head origin and the shoulders, relative to the chest origin.
	sk.offset[kHead] = neckInChest.value - chestOrigin.value;
	sk.tip[kChest] = sk.offset[kHead];
	for (int side = 0; side < 2; ++side) {
		const int clav = kLClavicle + 4 * side;
		sk.offset[clav] = sk.offset[kHead];
		sk.offset[clav + 1] = shoulder[side].value - chestOrigin.value - sk.offset[clav];
		sk.tip[clav] = sk.offset[clav + 1];
		rep.shoulder[side] = shoulder[side];
	}

	// ---- Hips (pelvis cluster frame).
	PointEstimate hip[2];
	double legPrior[2];
	for (int side = 0; side < 2; ++side) {
		const int thigh = kLThigh + 4 * side;
		legPrior[side] = glm::length(sk.offset[thigh + 1]) + glm::length(sk.offset[thigh + 2]);
		hip[side] = point(-pelvisNominal + sk.offset[thigh], std::hypot(pelvisSigma, shapeSigma), EstimateSource::Prior);
	}
	const double legPriorSigma = 0.05; // relative: a player's legs against the stature's
	auto ankleOf = [&](const CF &f, int side) {
		const Vec3 off = set.markers[static_cast<size_t>(*footM[side])].offsetInSegment;
		return f.marker[CF::kLFootMarker + side] - levelHeading(f.cluster[CF::kPelvisCluster].rotation) * off;
	};
	// Standing still, the hips are above the ankles by the leg's length.
	for (int side = 0; side < 2 && stood; ++side) {
		if (!footM[side])
			continue;
		Vec3 m(0.0);
		int n = 0;
		for (const CF *f : stand) {
			if (!f->hasCluster[CF::kPelvisCluster] || !f->hasMarker[CF::kLFootMarker + side])
				continue;
			const RigidPose &P = f->cluster[CF::kPelvisCluster];
			m += inFrame(P, ankleOf(*f, side) + Vec3(0.0, legPrior[side], 0.0));
			++n;
		}
		if (n < 20)
			continue;
		m /= static_cast<double>(n);
		// Feet a little apart or forward of the hips; the leg's prior.
		hip[side] = fuse(hip[side], point(m, Vec3(0.03, legPriorSigma * legPrior[side], 0.025), EstimateSource::Measured));
	}
	// Straight-leg swings: the foot marker on a sphere about the hip.
	std::optional<SphereFit> hipFit[2];
	for (int side = 0; side < 2; ++side) {
		const RoutineStep st = side == 0 ? RoutineStep::LeftLeg : RoutineStep::RightLeg;
		// The ankle behind the foot marker, the foot taken as level and
		// heading with the pelvis (as standing): a swinging foot held level
		// turns the marker about the ankle, not with the leg, which would
		// put the sphere through the marker off the hip.
		std::vector<Vec3> feet;
		if (footM[side])
			for (const CF *f : stepFrames(st))
				if (f->hasCluster[CF::kPelvisCluster] && f->hasMarker[CF::kLFootMarker + side])
					feet.push_back(inFrame(f->cluster[CF::kPelvisCluster], ankleOf(*f, side)));
		hipFit[side] = fitShoulderCentre(feet, hip[side].value, hipFitOptions());
		if (hipFit[side]) {
			// Leg swings cover a narrow cap of the sphere (20-35 deg about
			// straight down), which pins the centre across the leg far
			// better than along it: the fit's own per-axis sigma, doubled
			// (the foot marker also turns with the ankle), at least 5 mm. A
			// fit further than 3 sigma (both combined) from what standing
			// and the belt say is a leg that did not swing straight: dropped.
			const Vec3 fs = glm::max(2.0 * hipFit[side]->centreSigma, Vec3(0.005));
			const Vec3 d = glm::abs(hipFit[side]->centre - hip[side].value);
			const Vec3 lim = 3.0 * glm::sqrt(fs * fs + hip[side].sigma * hip[side].sigma);
			if (d.x <= lim.x && d.y <= lim.y && d.z <= lim.z)
				hip[side] = fuse(hip[side], point(hipFit[side]->centre, fs, EstimateSource::Measured));
			else
				hipFit[side].reset();
		}
		const bool full = det.steps[stepIndex(st)].range >= 20.0;
		markStep(st, full && hipFit[side].has_value(), hipFit[side].has_value(),
			 hipFit[side] ? (full ? "" : "small swings (under 20 deg): the hip located loosely")
				      : "the leg swings were too small, bent or in one plane to locate the hip");
	}
	// The pelvis origin from the hips and the body shape between them.
	PointEstimate pelvisOrigin;
	{
		const Vec3 l = hip[0].value - sk.offset[kLThigh], r = hip[1].value - sk.offset[kRThigh];
		pelvisOrigin = point(0.5 * (l + r), 0.5 * glm::sqrt(hip[0].sigma * hip[0].sigma + hip[1].sigma * hip[1].sigma),
				     hip[0].source == hip[1].source ? hip[0].source : EstimateSource::Combined);
	}
	pm.markerSet.setClusterOrigin(*pelvisCl, -pelvisOrigin.value);
	for (int side = 0; side < 2; ++side) {
		sk.offset[kLThigh + 4 * side] = hip[side].value - pelvisOrigin.value;
		rep.hip[side] = hip[side];
	}
	sk.tip[kPelvis] = 0.5 * (sk.offset[kLThigh] + sk.offset[kRThigh]);

	// ---- Spine: the chest origin in the pelvis frame, through the
	// measured placements.
	{
		const Vec3 pelvisO = pm.markerSet.clusters[static_cast<size_t>(*pelvisCl)].originInSegment;
		const Vec3 chestO = pm.markerSet.clusters[static_cast<size_t>(*chestCl)].originInSegment;
		Vec3 spine(0.0);
		for (const CF *f : samples) {
			const RigidPose &P = f->cluster[CF::kPelvisCluster], &C = f->cluster[CF::kChestCluster];
			spine += glm::conjugate(P.rotation) * ((C.position - C.rotation * chestO) - (P.position - P.rotation * pelvisO));
		}
		spine /= static_cast<double>(samples.size());
		sk.offset[kChest] = spine - sk.offset[kAbdomen];
		sk.tip[kAbdomen] = sk.offset[kChest];
	}

	// ---- Legs.
	// The split between the bones: published anthropometry (Winter 2009)
	// for a player the routine measured (options.routineSplits), the prior
	// body shape's otherwise (see the header).
	const bool anthroSplits = options.routineSplits && stood;
	const double thighPerLeg = anthroSplits ? kThighPerLeg : body.thigh / (body.thigh + body.shin);
	for (int side = 0; side < 2; ++side) {
		const int thigh = kLThigh + 4 * side, shin = thigh + 1, foot = thigh + 2;
		std::vector<double> footY;
		for (const CF &f : frames)
			if (f.hasMarker[CF::kLFootMarker + side])
				footY.push_back(f.marker[CF::kLFootMarker + side].y);
		const double flatY = footY.empty() ? 0.0 : percentileOf(footY, 0.05);
		pm.footFlatHeight[static_cast<size_t>(side)] = flatY;
		const RoutineStep st = side == 0 ? RoutineStep::LeftLeg : RoutineStep::RightLeg;
		Estimate leg{legPrior[side], legPriorSigma * legPrior[side], EstimateSource::Prior};
		auto hipWorld = [&](const CF &f) { return toWorld(f.cluster[CF::kPelvisCluster], hip[side].value); };
		bool functional = false;
		std::optional<Estimate> standLeg;
		if (stood && footM[side]) {
			// Standing still (knees straight): the hip-to-ankle distance
			// (from a hip placed partly by the leg's prior unless the swings
			// located it: then combined).
			std::vector<double> d;
			for (const CF *f : stand)
				if (f->hasMarker[CF::kLFootMarker + side])
					d.push_back(glm::length(ankleOf(*f, side) - hipWorld(*f)));
			// A relaxed stance keeps the knees a little bent (10-15 deg:
			// 0.5-1 % short), and without the leg swings (whose sphere
			// measures the leg) any frame with the foot flat reaching
			// further says so: the longest flat-foot distance (+1.5 %, as
			// for play) is a floor. (A walk after an idle start: the idle
			// knees measured the legs short and the walk detector stopped
			// late.)
			std::vector<double> flatD;
			for (const CF *f : samples)
				if (f->hasMarker[CF::kLFootMarker + side] && f->marker[CF::kLFootMarker + side].y <= flatY + 0.01)
					flatD.push_back(glm::length(ankleOf(*f, side) - hipWorld(*f)));
			if (d.size() >= 20)
				standLeg = Estimate{std::max(percentileOf(d, 0.5) * options.standingKneeCorrection,
							     hipFit[side] ? 0.0 : percentileOf(flatD, options.percentile) * options.legBentCorrection),
						    0.015, hipFit[side] ? EstimateSource::Measured : EstimateSource::Combined};
		}
		if (hipFit[side]) {
			// The sphere runs through the ankles: its radius is the leg,
			// unless clearly shorter than the standing leg (a knee kept bent
			// through the swings still draws a sphere about the hip, of a
			// shorter radius).
			const double r = hipFit[side]->radius;
			if (standLeg && r < standLeg->value - 0.03) {
				rep.steps[stepIndex(st)].complete = false;
				rep.steps[stepIndex(st)].note =
					"the knee stayed bent in the swings: the hip located, the leg measured standing";
			} else {
				leg = fuse(leg, {r, std::max(0.01, 2.0 * hipFit[side]->radiusSigma), EstimateSource::Measured});
			}
			functional = true;
		}
		if (standLeg) {
			leg = fuse(leg, *standLeg);
			functional = true;
		}
		if (!functional && footM[side]) {
			// Play only: the longest hip-to-ankle distance while the foot is
			// flat (+1.5 % for the bent knee), never shorter than the body
			// shape's leg for a measured stature (a knee that stays bent,
			// running, a boxing stance, only makes it short).
			std::vector<double> d;
			for (const CF *f : samples)
				if (f->hasMarker[CF::kLFootMarker + side] && f->marker[CF::kLFootMarker + side].y <= flatY + 0.01)
					d.push_back(glm::length(ankleOf(*f, side) - hipWorld(*f)));
			if (!d.empty()) {
				double l = percentileOf(d, options.percentile) * options.legBentCorrection;
				if (statureMeasured || statureFromTrunk)
					l = std::max(l, (body.thigh + body.shin) * H * pr.legScale);
				leg = {l, 0.04 * l, EstimateSource::Measured};
			}
		}
		leg.value = std::clamp(leg.value, 0.5, 1.3);
		sk.offset[shin] = Vec3(0.0, -thighPerLeg * leg.value, 0.0);
		sk.offset[foot] = Vec3(0.0, -(1.0 - thighPerLeg) * leg.value, 0.0);
		sk.tip[thigh] = sk.offset[shin];
		sk.tip[shin] = sk.offset[foot];
		rep.legLength[side] = leg.value;
		// The split is anthropometry's: a prior on each bone.
		rep.thigh[side] = {thighPerLeg * leg.value, std::hypot(thighPerLeg * leg.sigma, 0.02 * leg.value), EstimateSource::Combined};
		rep.shin[side] = {(1.0 - thighPerLeg) * leg.value, std::hypot((1.0 - thighPerLeg) * leg.sigma, 0.02 * leg.value),
				  EstimateSource::Combined};
		if (leg.source == EstimateSource::Prior) {
			rep.thigh[side].source = EstimateSource::Prior;
			rep.shin[side].source = EstimateSource::Prior;
		}
		(void)st;
	}
	{
		const std::vector<const CF *> squat = stepFrames(RoutineStep::Squat);
		// The squat bends the knees; with no marker on the shins it
		// cannot split the leg, so it is reported but does not measure.
		const bool full = det.steps[stepIndex(RoutineStep::Squat)].range >= 0.2;
		markStep(RoutineStep::Squat, full, false,
			 "seen; no booth13 marker rides on the thighs or shins, so the knee is placed by anthropometry");
	}

	// ---- Arms.
	const double upperPerArm = anthroSplits ? kUpperArmPerArm : body.upperArm / (body.upperArm + body.forearm);
	for (int side = 0; side < 2; ++side) {
		const int clav = kLClavicle + 4 * side, upper = clav + 1, fore = clav + 2, hand = clav + 3;
		const double armPerH = options.armPerH > 0.0 ? options.armPerH : body.upperArm + body.forearm;
		double arm = armPerH * H * pr.armScale;
		Estimate armE{arm, 0.05 * arm, EstimateSource::Prior};
		if (shoulderFit[side]) {
			// A straight arm's marker sits along the arm by `along` and
			// across it by `across`: the radius is hypot(arm + along, across).
			const Vec3 dir = glm::normalize(sk.offset[hand]);
			const Vec3 off = set.markers[static_cast<size_t>(*handM[side])].offsetInSegment;
			const double along = glm::dot(off, dir);
			const double across = glm::length(off - along * dir);
			const double r = shoulderFit[side]->radius;
			arm = std::sqrt(std::max(0.0, r * r - across * across)) - along;
			armE = {arm, std::hypot(2.0 * shoulderFit[side]->rms, 0.01), EstimateSource::Measured};
			// Circles drawn with the elbow kept bent still centre on the
			// shoulder but on a shorter radius: a longer reach elsewhere
			// (the relaxed arms hang nearly straight) measures the arm.
			std::vector<double> reachD;
			for (const CF *f : samples)
				if (f->hasMarker[CF::kLHandMarker + side])
					reachD.push_back(glm::length(inFrame(f->cluster[CF::kChestCluster], f->marker[CF::kLHandMarker + side]) -
								     shoulder[side].value));
			const double reach = reachD.empty() ? 0.0 : percentileOf(reachD, options.percentile) - std::max(0.0, along);
			if (reach > arm + 0.03) {
				arm = reach;
				armE = {arm, 0.03 * arm, EstimateSource::Measured};
				StepReport &ar = rep.steps[stepIndex(RoutineStep::Arms)];
				ar.complete = false;
				ar.note = "the elbows stayed bent in the circles: the shoulders located, the arms measured from the longest reach";
			}
		} else if (handM[side]) {
			std::vector<double> reachD;
			for (const CF *f : samples)
				if (f->hasMarker[CF::kLHandMarker + side])
					reachD.push_back(glm::length(inFrame(f->cluster[CF::kChestCluster], f->marker[CF::kLHandMarker + side]) -
								     shoulder[side].value));
			if (!reachD.empty()) {
				// A straight arm puts the marker beyond the wrist by the
				// part of its offset along the hand; a reach of at least
				// straightArmReach of the prior is a near-straight arm; a
				// shorter one says the elbow was bent, and a reach short of
				// the prior shortens it by at most shortestArmOfPrior.
				const Vec3 alongDir = glm::normalize(sk.offset[hand]);
				const double beyond = std::max(0.0, glm::dot(set.markers[static_cast<size_t>(*handM[side])].offsetInSegment, alongDir));
				const double reach = percentileOf(reachD, options.percentile) - beyond;
				const double prior = arm;
				if (reach >= options.straightArmReach * arm) {
					arm = reach;
					armE = {arm, 0.03 * arm, EstimateSource::Measured};
				}
				arm = std::max(arm, options.shortestArmOfPrior * prior);
				armE.value = arm;
			}
		}
		arm = std::clamp(arm, 0.3, 0.95);
		armE.value = arm;
		const double sx = side == 0 ? 1.0 : -1.0;
		sk.offset[fore] = Vec3(sx * upperPerArm * arm, 0.0, 0.0);
		sk.offset[hand] = Vec3(sx * (1.0 - upperPerArm) * arm, 0.0, 0.0);
		sk.tip[upper] = sk.offset[fore];
		sk.tip[fore] = sk.offset[hand];
		rep.armLength[side] = arm;
		const EstimateSource src = armE.source == EstimateSource::Prior ? EstimateSource::Prior : EstimateSource::Combined;
		rep.upperArm[side] = {upperPerArm * arm, std::hypot(upperPerArm * armE.sigma, 0.02 * arm), src};
		rep.forearm[side] = {(1.0 - upperPerArm) * arm, std::hypot((1.0 - upperPerArm) * armE.sigma, 0.02 * arm), src};
	}

	// ---- Known skeleton: only the end joints behind the markers are uncertain.
	if (options.skeleton) {
		sk = *options.skeleton;
		pm.markerSet = placedOnBody(set, sk);
		pm.legLengthSigma = 0.03;
		pm.armLengthSigma = 0.03;
		for (int side = 0; side < 2; ++side) {
			const int thigh = kLThigh + 4 * side, upper = kLUpperArm + 4 * side;
			rep.legLength[side] = glm::length(sk.offset[thigh + 1]) + glm::length(sk.offset[thigh + 2]);
			rep.armLength[side] = glm::length(sk.offset[upper + 1]) + glm::length(sk.offset[upper + 2]);
		}
	}

	// ---- Marker placement as the solver uses it.
	for (size_t i = 0; i < pm.markerSet.clusters.size(); ++i) {
		const Cluster &c = pm.markerSet.clusters[i];
		rep.clusterNames.push_back(c.name);
		PointEstimate e = point(c.originInSegment, uniformSigma(c.placementRange), EstimateSource::Prior);
		if (static_cast<int>(i) == *pelvisCl)
			e.sigma = pelvisOrigin.sigma, e.source = pelvisOrigin.source;
		else if (static_cast<int>(i) == *chestCl)
			e.sigma = chestOrigin.sigma, e.source = chestOrigin.source;
		else if (headCl && static_cast<int>(i) == *headCl)
			e.sigma = neckInHead.sigma, e.source = neckInHead.source;
		rep.clusterOrigin.push_back(e);
	}
	for (const MarkerDef &m : pm.markerSet.markers) {
		if (m.cluster >= 0)
			continue;
		rep.markerLabels.push_back(m.label);
		rep.markerOffset.push_back(point(m.offsetInSegment, uniformSigma(m.placementRange), EstimateSource::Prior));
	}
	int seenSteps = 0;
	for (const StepReport &s : rep.steps)
		seenSteps += s.seen && s.step != RoutineStep::StandStill ? 1 : 0;
	rep.quickStart = stood && seenSteps == 0;
	if (report)
		*report = rep;
	return pm;
}

} // namespace doppel::solve
