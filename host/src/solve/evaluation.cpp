#include "solve/evaluation.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>

namespace doppel::solve {

namespace {

double quantile(std::vector<double> &v, double q)
{
	if (v.empty())
		return 0.0;
	std::sort(v.begin(), v.end());
	double pos = q * static_cast<double>(v.size() - 1);
	size_t i = static_cast<size_t>(pos);
	double f = pos - static_cast<double>(i);
	return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

} // namespace

std::string ErrorStats::summary() const
{
	char buf[160];
	std::snprintf(buf, sizeof buf, "%zu errors: median %.2f cm, p95 %.2f cm, mean %.2f cm, max %.2f cm",
		      count, median * 100.0, p95 * 100.0, mean * 100.0, max * 100.0);
	return buf;
}

ErrorStats originErrors(const std::vector<Origins> &truth, const std::vector<Origins> &solved)
{
	assert(truth.size() == solved.size());
	ErrorStats st;
	std::vector<double> all;
	std::array<std::vector<double>, model::kSegmentCount> per;
	double sum = 0.0;
	for (size_t f = 0; f < truth.size(); ++f)
		for (int s = 0; s < model::kSegmentCount; ++s) {
			double e = glm::length(truth[f][s] - solved[f][s]);
			all.push_back(e);
			per[s].push_back(e);
			sum += e;
		}
	st.count = all.size();
	if (all.empty())
		return st;
	st.mean = sum / static_cast<double>(all.size());
	st.max = *std::max_element(all.begin(), all.end());
	st.median = quantile(all, 0.5);
	st.p95 = quantile(all, 0.95);
	for (int s = 0; s < model::kSegmentCount; ++s) {
		st.segmentMedian[s] = quantile(per[s], 0.5);
		st.segmentP95[s] = quantile(per[s], 0.95);
	}
	return st;
}

Origins withTrueSwivel(const Origins &truth, const Origins &solved)
{
	using namespace model;
	// Limbs as (root, middle, end) segment origins.
	constexpr int kLimbs[4][3] = {{kLUpperArm, kLForearm, kLHand},
				      {kRUpperArm, kRForearm, kRHand},
				      {kLThigh, kLShin, kLFoot},
				      {kRThigh, kRShin, kRFoot}};
	Origins out = solved;
	for (const auto &limb : kLimbs) {
		const Vec3 root = solved[limb[0]], end = solved[limb[2]];
		const double reach = glm::length(end - root);
		if (reach < 1e-9)
			continue;
		const Vec3 axis = (end - root) / reach;
		// Turning the solved middle joint about the solved axis keeps its
		// bone lengths; its distance to the true middle joint is least at
		// the angle where both lie on the same side of the axis (their
		// parts across it, from the solved root, point the same way).
		auto across = [&](const Vec3 &p) {
			Vec3 d = p - root;
			return d - glm::dot(d, axis) * axis;
		};
		Vec3 have = across(solved[limb[1]]), want = across(truth[limb[1]]);
		if (glm::length(have) < 1e-9 || glm::length(want) < 1e-9)
			continue; // on the axis: no swivel to take
		have = glm::normalize(have);
		want = glm::normalize(want);
		const double angle = std::atan2(glm::dot(glm::cross(have, want), axis), glm::dot(have, want));
		out[limb[1]] = root + glm::angleAxis(angle, axis) * (solved[limb[1]] - root);
	}
	return out;
}

} // namespace doppel::solve
