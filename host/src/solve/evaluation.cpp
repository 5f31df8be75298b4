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

const char *jointGroupName(JointGroup g)
{
	static const char *const kNames[kJointGroupCount] = {"hips",   "knees",  "ankles", "shoulders",
							     "elbows", "wrists", "head"};
	return kNames[static_cast<int>(g)];
}

std::vector<int> jointGroupSegments(JointGroup g)
{
	using namespace model;
	switch (g) {
	case JointGroup::Hips:
		return {kLThigh, kRThigh};
	case JointGroup::Knees:
		return {kLShin, kRShin};
	case JointGroup::Ankles:
		return {kLFoot, kRFoot};
	case JointGroup::Shoulders:
		return {kLUpperArm, kRUpperArm};
	case JointGroup::Elbows:
		return {kLForearm, kRForearm};
	case JointGroup::Wrists:
		return {kLHand, kRHand};
	case JointGroup::Head:
		return {kHead};
	}
	return {};
}

void GroupErrors::add(const Origins &truth, const Origins &solved)
{
	++frames_;
	for (int s = 0; s < model::kSegmentCount; ++s)
		pooled_.push_back(static_cast<float>(glm::length(truth[s] - solved[s])));
	for (int g = 0; g < kJointGroupCount; ++g)
		for (int s : jointGroupSegments(static_cast<JointGroup>(g)))
			groups_[g].push_back(static_cast<float>(glm::length(truth[s] - solved[s])));
}

void GroupErrors::add(const std::vector<Origins> &truth, const std::vector<Origins> &solved)
{
	assert(truth.size() == solved.size());
	for (size_t i = 0; i < truth.size(); ++i)
		add(truth[i], solved[i]);
}

void GroupErrors::merge(const GroupErrors &o)
{
	frames_ += o.frames_;
	pooled_.insert(pooled_.end(), o.pooled_.begin(), o.pooled_.end());
	for (int g = 0; g < kJointGroupCount; ++g)
		groups_[g].insert(groups_[g].end(), o.groups_[g].begin(), o.groups_[g].end());
}

namespace {

GroupFigures figuresOf(const std::vector<float> &errors)
{
	GroupFigures f;
	std::vector<double> v(errors.begin(), errors.end());
	f.count = v.size();
	f.median = quantile(v, 0.5);
	f.p95 = quantile(v, 0.95);
	return f;
}

} // namespace

GroupFigures GroupErrors::group(JointGroup g) const { return figuresOf(groups_[static_cast<int>(g)]); }
GroupFigures GroupErrors::pooled() const { return figuresOf(pooled_); }

std::string GroupErrors::table(const std::string &indent) const
{
	std::string out;
	char buf[160];
	for (int g = 0; g < kJointGroupCount; ++g) {
		GroupFigures f = group(static_cast<JointGroup>(g));
		std::snprintf(buf, sizeof buf, "%s%-10s median %6.2f cm  p95 %6.2f cm\n", indent.c_str(),
			      jointGroupName(static_cast<JointGroup>(g)), f.median * 100.0, f.p95 * 100.0);
		out += buf;
	}
	GroupFigures f = pooled();
	std::snprintf(buf, sizeof buf, "%s%-10s median %6.2f cm  p95 %6.2f cm  (all 20 segment origins)\n",
		      indent.c_str(), "pooled", f.median * 100.0, f.p95 * 100.0);
	out += buf;
	return out;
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
