// control/reaction_db.hpp - the reaction database (Oshita 2006 section 5.1):
// reactive motions with their outcome, phase keytimes and index key, and the
// search of eq. 5.
//
// Keytimes (seconds from the clip's start), computed from the motion by
// analyzeReaction() unless given:
//   impact  - the first keytime: when the impact is applied (from the
//             clip's sidecar);
//   key     - where the index key is taken, by the procedure the live
//             search uses (coordinator.hpp), so that clip keys and search
//             keys describe the same moment of a reaction: from the first
//             frame after the impact whose XcoM is outside the support
//             polygon (the loss of balance), the largest balance value
//             |XcoM| (BalanceState::magnitude) over the next searchWindow
//             seconds, all within the paper's [impact, impact + 0.2 s]; a
//             clip that does not lose its balance in that range takes the
//             largest |XcoM| in it (the paper's rule);
//   phase2  - start of the active control with protective steps: the first
//             lift-off of a foot after the impact (ankle 3 cm above its
//             height at the impact); key + 0.3 s if no foot lifts;
//   phase3  - "recover"/"step": when the motion has settled (last time the
//             CoM moves faster than 0.15 m/s, at least phase2); "fall": the
//             start of the passive phase, when the pelvis has dropped to 75 %
//             of its height at the impact;
//   end     - end of the clip.
// Reaction type: "step" is type (b), "fall" type (c); a "recover" clip
// (no step) keeps type (a) (coordinator.hpp).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "control/balance.hpp"
#include "control/motion_clip.hpp"

namespace doppel::control {

enum class Outcome { kRecover, kStep, kFall };
// "recover", "step", "fall"; nullopt for anything else.
std::optional<Outcome> outcomeFromName(const std::string &name);
const char *outcomeName(Outcome o);

// Seconds of balance watched after it is lost, by the live search
// (ControllerOptions::searchWindow) and by the clip keys.
constexpr double kSearchWindow = 0.1;
// The range after a clip's impact where its key is looked for (section 5.1).
constexpr double kKeyRange = 0.2;

struct Keytimes {
	double impact = 0.0, key = 0.0, phase2 = 0.0, phase3 = 0.0, end = 0.0;
};

struct ReactionClip {
	MotionClip motion;
	Outcome outcome = Outcome::kRecover;
	Keytimes keytimes;
	BalanceKey key{};
};

// Keytimes and index key of a clip from its motion and the impact time.
// Throws std::invalid_argument when the clip is shorter than 3 frames or the
// impact time lies outside it.
void analyzeReaction(ReactionClip &clip, double impactTime, double searchWindow = kSearchWindow);

// The balance states of a clip, one per frame (velocities by finite
// differences, the first frame's zero).
std::vector<BalanceState> clipBalance(const MotionClip &clip);

// Keys in structure-of-arrays layout for a fast linear scan of eq. 5.
class ReactionIndex {
public:
	void clear();
	void add(const BalanceKey &key);
	size_t size() const { return count_; }
	// Index of the key nearest to @query by eq. 5 (w_XcoM = 5, w_j = 1),
	// among those with allowed[i] (all when @allowed is empty); -1 when
	// none. Ties go to the lower index.
	int nearest(const BalanceKey &query, const std::vector<bool> &allowed = {}) const;

private:
	size_t count_ = 0;
	std::vector<float> dims_[kKeySize];
	mutable std::vector<float> dist_;
};

} // namespace doppel::control
