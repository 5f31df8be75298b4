// control/reaction_weights.cpp - Fig. 7 weight curves, eq. 6.
#include "control/reaction_weights.hpp"

#include <algorithm>

namespace doppel::control {

namespace {

// 0 before a, 1 after b, linear between (a step at a when b <= a).
double ramp(double t, double a, double b)
{
	if (b <= a)
		return t >= a ? 1.0 : 0.0;
	return std::clamp((t - a) / (b - a), 0.0, 1.0);
}

} // namespace

WeightPair reactionWeights(ReactionType type, const WeightOptions &o, double t, double t0, double p3, double end)
{
	WeightPair w;
	switch (type) {
	case ReactionType::kNone:
		return w;
	case ReactionType::kA:
		w.input = o.wLow + (1.0 - o.wLow) * ramp(t, t0, t0 + o.aDuration);
		w.reactive = 0.0;
		return w;
	case ReactionType::kB: {
		const double up = ramp(t, p3 - o.blend, p3);
		w.input = o.wLow + (1.0 - o.wLow) * up;
		w.reactive = ramp(t, t0, t0 + o.blend) * (1.0 - up);
		return w;
	}
	case ReactionType::kC:
		w.input = t >= end ? 0.0 : o.wLow * (1.0 - ramp(t, p3 - o.blend, p3));
		w.reactive = ramp(t, t0, t0 + o.blend);
		return w;
	}
	return w;
}

WeightPair transitionWeights(const WeightOptions &o, double t, double s1)
{
	const double up = ramp(t, s1 - o.blend, s1);
	return WeightPair{up, 1.0 - up};
}

double eq6(double f, double speedSum, double threshold)
{
	if (threshold <= 0.0 || speedSum > threshold)
		return f;
	return f * speedSum / threshold;
}

} // namespace doppel::control
