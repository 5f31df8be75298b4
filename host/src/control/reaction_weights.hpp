// control/reaction_weights.hpp - the weight curves of Fig. 7 (Oshita 2006
// section 5.3) and the eq. 6 modulation.
//
// Times are controller times. Phase boundaries: the impact at t0, the
// reaction clip's phase3 keytime mapped to controller time (p3), and for type (a) a fixed phase length. w_low is the input weight
// right after the impact, blend the fixed duration of the linear changes
// before a keytime ("the weights change linearly before a fixed duration
// from the keytime").
//   (a) input: w_low at t0, linear to 1 at t0 + aDuration; reactive: 0.
//   (b) phase 1 [t0, p2]: input w_low; reactive linear 0 -> 1 over the
//       first `blend` seconds. Phase 2 [p2, p3]: input w_low, then linear to
//       1 over [p3 - blend, p3]; reactive 1, then linear to 0 over the same.
//   (c) phase 1 as (b). Phase 2: input w_low, then linear to 0 over
//       [p3 - blend, p3]; reactive 1. Phase 3 [p3, end]: input 0,
//       reactive 1.
//   transition (stand-up, [s0, s1]): input 0 and reactive 1, then input
//       linear 0 -> 1 and reactive 1 -> 0 over [s1 - blend, s1].
// Eq. 6: the input weight of the upper body, the arms and the head is
// multiplied by (|v_rhand| + |v_lhand| + |v_head|) / v when that sum of the
// player's speeds is below v.
#pragma once

namespace doppel::control {

enum class ReactionType { kNone, kA, kB, kC };

struct WeightOptions {
	double wLow = 0.1;       // input weight right after an impact
	double aDuration = 0.8;  // s, type (a) phase 1
	double blend = 0.3;      // s, linear changes before a keytime
	double speedThreshold = 1.5; // v of eq. 6, m/s
};

struct WeightPair {
	double input = 1.0, reactive = 0.0;
};

// Weights at time t of a reaction of @type started at t0 whose passive or
// recovered phase starts at p3 and which ends at @end (type (a) ignores
// both; phase 2 starts at the clip's phase2 keytime, which the curves do
// not need).
WeightPair reactionWeights(ReactionType type, const WeightOptions &o, double t, double t0, double p3, double end);
// Weights at t of a stand-up transition that ends at s1.
WeightPair transitionWeights(const WeightOptions &o, double t, double s1);
// Eq. 6: f(t) scaled by the sum of the player's hand and head speeds.
double eq6(double f, double speedSum, double threshold);

} // namespace doppel::control
