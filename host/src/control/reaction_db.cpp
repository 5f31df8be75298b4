// control/reaction_db.cpp - keytimes, index keys and the eq. 5 search.
#include "control/reaction_db.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace doppel::control {

using namespace model;

std::optional<Outcome> outcomeFromName(const std::string &name)
{
	if (name == "recover")
		return Outcome::kRecover;
	if (name == "step")
		return Outcome::kStep;
	if (name == "fall")
		return Outcome::kFall;
	return std::nullopt;
}

const char *outcomeName(Outcome o)
{
	switch (o) {
	case Outcome::kRecover:
		return "recover";
	case Outcome::kStep:
		return "step";
	case Outcome::kFall:
		return "fall";
	}
	return "recover";
}

std::vector<BalanceState> clipBalance(const MotionClip &clip)
{
	BalanceTracker tracker(clip.skeleton);
	std::vector<BalanceState> out;
	out.reserve(clip.frames.size());
	for (const Posture &m : clip.frames)
		out.push_back(tracker.update(forwardKinematics(clip.skeleton, m), clip.frameTime));
	return out;
}

void analyzeReaction(ReactionClip &clip, double impactTime, double searchWindow)
{
	const MotionClip &m = clip.motion;
	if (m.frames.size() < 3)
		throw std::invalid_argument("clip has fewer than 3 frames");
	if (!(impactTime >= 0.0 && impactTime < m.duration()))
		throw std::invalid_argument("impact time " + std::to_string(impactTime) + " s is outside the clip (0 .. " +
					    std::to_string(m.duration()) + " s)");
	const std::vector<BalanceState> bal = clipBalance(m);
	const double h = m.frameTime;
	const size_t n = m.frames.size();
	auto frameAt = [&](double t) { return std::min(n - 1, static_cast<size_t>(std::lround(std::max(0.0, t) / h))); };
	const size_t fi = frameAt(impactTime);
	Keytimes k;
	k.impact = impactTime;
	k.end = m.duration();
	// Index key: the live search's procedure (coordinator.hpp) run on the
	// clip, inside the paper's 0.2 s after the impact: from the first
	// frame whose XcoM is outside the support polygon, the largest |XcoM|
	// over the next searchWindow seconds; without a loss of balance in
	// those 0.2 s, the largest |XcoM| in them. The first frame's velocity
	// is zero, so frame 0 never wins by default.
	const size_t keyEnd = frameAt(impactTime + kKeyRange);
	size_t from = std::min(fi + 1, n - 1), to = keyEnd;
	for (size_t i = from; i <= keyEnd; ++i)
		if (!bal[i].inside) {
			from = i;
			to = std::min(keyEnd, frameAt(static_cast<double>(i) * h + searchWindow));
			break;
		}
	size_t best = from;
	for (size_t i = from; i <= to; ++i)
		if (bal[i].magnitude > bal[best].magnitude)
			best = i;
	k.key = static_cast<double>(best) * h;
	clip.key = reactionKey(bal[best], bal[fi]);

	std::vector<Pose> poses;
	poses.reserve(n);
	for (const Posture &p : m.frames)
		poses.push_back(forwardKinematics(m.skeleton, p));
	const double ankle0 = std::min(poses[fi].position[kLFoot].y, poses[fi].position[kRFoot].y);
	k.phase2 = std::min(k.end, k.key + 0.3);
	for (size_t i = fi + 1; i < n; ++i) {
		const double lift = std::max(poses[i].position[kLFoot].y, poses[i].position[kRFoot].y);
		// A foot lifts while the other stays near the floor: a step, not a
		// fall in which both leave it.
		const double low = std::min(poses[i].position[kLFoot].y, poses[i].position[kRFoot].y);
		if (lift > ankle0 + 0.03 && low < ankle0 + 0.03) {
			k.phase2 = std::max(static_cast<double>(i) * h, k.key);
			break;
		}
	}
	k.phase3 = k.end;
	if (clip.outcome == Outcome::kFall) {
		const double pelvis0 = poses[fi].position[kPelvis].y;
		for (size_t i = fi + 1; i < n; ++i)
			if (poses[i].position[kPelvis].y < 0.75 * pelvis0) {
				k.phase3 = static_cast<double>(i) * h;
				break;
			}
	} else {
		size_t last = fi;
		for (size_t i = fi + 1; i < n; ++i)
			if (glm::length(Vec3(bal[i].comVelocity.x, 0.0, bal[i].comVelocity.z)) > 0.15)
				last = i;
		k.phase3 = std::min(k.end, static_cast<double>(last) * h + 0.2);
	}
	k.phase3 = std::clamp(k.phase3, k.phase2, k.end);
	clip.keytimes = k;
}

void ReactionIndex::clear()
{
	count_ = 0;
	for (auto &d : dims_)
		d.clear();
}

void ReactionIndex::add(const BalanceKey &key)
{
	for (size_t i = 0; i < kKeySize; ++i)
		dims_[i].push_back(key[i]);
	++count_;
}

int ReactionIndex::nearest(const BalanceKey &q, const std::vector<bool> &allowed) const
{
	dist_.assign(count_, 0.0f);
	float *e = dist_.data();
	// One pass per key group, vectorisable over the clips.
	{
		const float *x = dims_[0].data(), *z = dims_[1].data();
		const float qx = q[0], qz = q[1];
		for (size_t i = 0; i < count_; ++i) {
			const float dx = x[i] - qx, dz = z[i] - qz;
			e[i] = 5.0f * std::sqrt(dx * dx + dz * dz);
		}
	}
	for (size_t g = 0; g < 5; ++g) {
		const size_t o = 2 + 3 * g;
		const float *x = dims_[o].data(), *y = dims_[o + 1].data(), *z = dims_[o + 2].data();
		const float qx = q[o], qy = q[o + 1], qz = q[o + 2];
		for (size_t i = 0; i < count_; ++i) {
			const float dx = x[i] - qx, dy = y[i] - qy, dz = z[i] - qz;
			e[i] += std::sqrt(dx * dx + dy * dy + dz * dz);
		}
	}
	int best = -1;
	for (size_t i = 0; i < count_; ++i) {
		if (!allowed.empty() && !allowed[i])
			continue;
		if (best < 0 || e[i] < e[best])
			best = static_cast<int>(i);
	}
	return best;
}

} // namespace doppel::control
