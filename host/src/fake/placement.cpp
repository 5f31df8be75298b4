#include "fake/placement.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "model/body_shape.hpp"

namespace doppel::fake {

using namespace model;

namespace {

constexpr double kDeg = M_PI / 180.0;

double statureOf(const Skeleton &body)
{
	double h = 0.0;
	bodyShapeOf(body, &h);
	return h;
}

Vec3 nominalCluster(const Skeleton &b, int segment, double h)
{
	switch (segment) {
	case kHead:
		return b.tip[kHead] + Vec3(0.0, kCapLift, 0.0);
	case kChest:
		return Vec3(0.0, 0.6 * b.offset[kHead].y, b.offset[kHead].z * 0.6 - 0.07 * h);
	case kPelvis:
		return Vec3(0.0, 0.03 * h, -0.065 * h);
	default:
		throw std::invalid_argument("placement: no nominal place for a cluster on segment " +
					    std::string(segmentName(segment)));
	}
}

Vec3 nominalSingle(const Skeleton &b, int segment)
{
	switch (segment) {
	case kLHand:
	case kRHand:
		return Vec3(0.45 * b.tip[segment].x, 0.02, 0.45 * b.tip[segment].z);
	case kLFoot:
	case kRFoot: {
		const Vec3 toe = b.offset[segment + 1]; // toe joint in the foot frame (below and ahead)
		return Vec3(0.5 * toe.x, 0.2 * toe.y + 0.01, 0.5 * toe.z);
	}
	default:
		throw std::invalid_argument("placement: no nominal place for a single marker on segment " +
					    std::string(segmentName(segment)));
	}
}

Placement nominalOf(const Skeleton &body, const solve::MarkerSet &set)
{
	const double h = statureOf(body);
	Placement p;
	for (const auto &c : set.clusters) {
		ClusterPlacement cp;
		cp.name = c.name;
		cp.segment = c.segment;
		cp.nominal = cp.worn = nominalCluster(body, c.segment, h);
		p.clusters.push_back(cp);
	}
	for (const auto &m : set.markers) {
		if (m.cluster >= 0)
			continue;
		MarkerPlacement mp;
		mp.label = m.label;
		mp.segment = m.segment;
		mp.nominal = mp.worn = nominalSingle(body, m.segment);
		p.markers.push_back(mp);
	}
	return p;
}

} // namespace

Placement nominalPlacement(const Skeleton &body, const solve::MarkerSet &set) { return nominalOf(body, set); }

Placement drawPlacement(const Skeleton &body, const solve::MarkerSet &set, uint64_t seed, const PlacementRanges &r)
{
	Placement p = nominalOf(body, set);
	const double h = statureOf(body);
	std::mt19937_64 rng(seed ^ 0xc2b2ae3d27d4eb4full);
	std::uniform_real_distribution<double> uni(-1.0, 1.0);
	for (auto &c : p.clusters) {
		// Draw the same count of numbers for every cluster, so a change of
		// one range does not reshuffle the others.
		const double a = uni(rng), b = uni(rng), d = uni(rng), tw = uni(rng), t1 = uni(rng), t2 = uni(rng);
		if (c.segment == kHead) {
			// The crown as a sphere under the vertex: the cap slides along it
			// by arc lengths (dx, dz), tilting with the scalp.
			const double radius = 0.055 * h;
			const double dx = a * r.cap, dz = b * r.cap;
			const double arc = std::hypot(dx, dz);
			const Vec3 centre = c.nominal - Vec3(0.0, radius + kCapLift, 0.0);
			Quat tilt(1.0, 0.0, 0.0, 0.0);
			if (arc > 1e-12) {
				const Vec3 axis = glm::normalize(glm::cross(Vec3(0.0, 1.0, 0.0), Vec3(dx, 0.0, dz)));
				// The centroid travels the arc (its sideways and forward
				// shift stays within it).
				tilt = glm::angleAxis(arc / (radius + kCapLift), axis);
			}
			c.worn = centre + tilt * Vec3(0.0, radius + kCapLift, 0.0);
			const double twist = tw * r.capTwistDeg;
			c.rotation = tilt * glm::angleAxis(twist * kDeg, Vec3(0.0, 1.0, 0.0));
			c.surfaceOffset = Vec3(dx, 0.0, dz);
			c.angleDeg = Vec3(twist, 0.0, 0.0);
		} else {
			const bool chest = c.segment == kChest;
			const double range = chest ? r.chest : r.belt;
			const double twist = tw * (chest ? r.chestTwistDeg : r.beltTwistDeg);
			const double tiltX = t1 * (chest ? r.chestTiltDeg : r.beltTiltDeg);
			const double tiltY = t2 * (chest ? r.chestTiltDeg : r.beltTiltDeg);
			c.surfaceOffset = Vec3(a * range, b * range, d * r.depth);
			c.worn = c.nominal + c.surfaceOffset;
			c.rotation = glm::angleAxis(twist * kDeg, Vec3(0.0, 0.0, 1.0)) *
				     glm::angleAxis(tiltX * kDeg, Vec3(1.0, 0.0, 0.0)) *
				     glm::angleAxis(tiltY * kDeg, Vec3(0.0, 1.0, 0.0));
			c.angleDeg = Vec3(twist, tiltX, tiltY);
		}
	}
	for (auto &m : p.markers) {
		const double a = uni(rng), b = uni(rng), n = uni(rng);
		const bool hand = m.segment == kLHand || m.segment == kRHand;
		const double range = hand ? r.hand : r.foot;
		m.worn = m.nominal + Vec3(a * range, n * r.normal, b * range);
	}
	return p;
}

solve::MarkerSet wornMarkerSet(const solve::MarkerSet &set, const Placement &placement)
{
	solve::MarkerSet worn = set;
	if (placement.clusters.size() != set.clusters.size())
		throw std::invalid_argument("placement: cluster count differs from the marker set's");
	for (size_t c = 0; c < set.clusters.size(); ++c) {
		const ClusterPlacement &cp = placement.clusters[c];
		worn.clusters[c].originInSegment = cp.worn;
		for (int mi : set.clusters[c].markers)
			worn.markers[mi].offsetInSegment = cp.worn + cp.rotation * set.markers[mi].inCluster;
	}
	size_t k = 0;
	for (auto &m : worn.markers) {
		if (m.cluster >= 0)
			continue;
		if (k >= placement.markers.size() || placement.markers[k].label != m.label)
			throw std::invalid_argument("placement: single markers differ from the marker set's");
		m.offsetInSegment = placement.markers[k++].worn;
	}
	return worn;
}

std::string placementJson(const Placement &p)
{
	std::string out = "{\"clusters\":[";
	char buf[512];
	auto v3 = [](const Vec3 &v, double k) {
		char b[96];
		std::snprintf(b, sizeof b, "[%.4f,%.4f,%.4f]", v.x * k, v.y * k, v.z * k);
		return std::string(b);
	};
	for (size_t i = 0; i < p.clusters.size(); ++i) {
		const auto &c = p.clusters[i];
		std::snprintf(buf, sizeof buf, "%s{\"name\":\"%s\",\"segment\":\"%s\",\"nominal\":%s,\"worn\":%s,"
					       "\"surface_offset_cm\":%s,\"twist_tilt_deg\":%s}",
			      i ? "," : "", c.name.c_str(), std::string(segmentName(c.segment)).c_str(),
			      v3(c.nominal, 1.0).c_str(), v3(c.worn, 1.0).c_str(), v3(c.surfaceOffset, 100.0).c_str(),
			      v3(c.angleDeg, 1.0).c_str());
		out += buf;
	}
	out += "],\"markers\":[";
	for (size_t i = 0; i < p.markers.size(); ++i) {
		const auto &m = p.markers[i];
		std::snprintf(buf, sizeof buf, "%s{\"label\":\"%s\",\"segment\":\"%s\",\"nominal\":%s,\"worn\":%s,\"offset_cm\":%s}",
			      i ? "," : "", m.label.c_str(), std::string(segmentName(m.segment)).c_str(),
			      v3(m.nominal, 1.0).c_str(), v3(m.worn, 1.0).c_str(), v3(m.worn - m.nominal, 100.0).c_str());
		out += buf;
	}
	out += "]}";
	return out;
}

} // namespace doppel::fake
