// solve/evaluation.hpp - accuracy of solved segment origins against ground
// truth (pure). Used by doppel-eval and the accuracy tests.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::solve {

using Origins = std::array<model::Vec3, model::kSegmentCount>;

struct ErrorStats {
	size_t count = 0;
	double median = 0.0, p95 = 0.0, max = 0.0, mean = 0.0; // metres
	std::array<double, model::kSegmentCount> segmentMedian{};
	std::array<double, model::kSegmentCount> segmentP95{};
	std::string summary() const; // one line, centimetres
};

// Pools |truth - solved| over all frames and all 20 segments.
ErrorStats originErrors(const std::vector<Origins> &truth, const std::vector<Origins> &solved);

// Joint groups of the calibration report (issue 12), each the segment
// origins that are those joint centres: hips (thigh origins), knees (shin),
// ankles (foot), shoulders (upper arm), elbows (forearm), wrists (hand),
// head (the head origin: the neck joint the head turns about).
enum class JointGroup { Hips, Knees, Ankles, Shoulders, Elbows, Wrists, Head };
constexpr int kJointGroupCount = 7;
const char *jointGroupName(JointGroup g);
std::vector<int> jointGroupSegments(JointGroup g);

struct GroupFigures {
	size_t count = 0;
	double median = 0.0, p95 = 0.0; // metres
};

// Errors pooled over frames (and over takes: add() any number of them) per
// joint group and over all 20 segment origins ("pooled", as originErrors).
class GroupErrors {
public:
	void add(const Origins &truth, const Origins &solved);
	void add(const std::vector<Origins> &truth, const std::vector<Origins> &solved);
	void merge(const GroupErrors &other);
	size_t frames() const { return frames_; }
	GroupFigures group(JointGroup g) const;
	GroupFigures pooled() const;
	// Lines of a table, centimetres: one per group, then "pooled".
	std::string table(const std::string &indent = "  ") const;

private:
	std::array<std::vector<float>, kJointGroupCount> groups_;
	std::vector<float> pooled_;
	size_t frames_ = 0;
};

// The solved origins with each elbow and knee turned about its limb's
// solved axis (shoulder to wrist, hip to ankle) to the swivel angle nearest
// the true elbow or knee: the swivel, which no booth13 marker observes,
// made right while everything else stays as solved. The error of these is
// the least a better swivel rule could give at the elbows and knees with
// the rest of the solve unchanged (in the solver the swivel also moves the
// estimated ankle and wrist a little; that part is not counted).
Origins withTrueSwivel(const Origins &truth, const Origins &solved);

} // namespace doppel::solve
