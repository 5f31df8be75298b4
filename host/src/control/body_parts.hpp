// control/body_parts.hpp - the body parts whose tracking weights the
// coordinator sets (Oshita 2006 section 3): lower body with the pelvis,
// upper body (abdomen, chest), each arm (clavicle to hand) and the head.
#pragma once

#include <array>
#include <string_view>

#include "model/human_model.hpp"

namespace doppel::control {

enum Part : int { kPartLower = 0, kPartUpper, kPartLeftArm, kPartRightArm, kPartHead };
constexpr int kPartCount = 5;

// Weight per part, 0 .. 1.
using PartWeights = std::array<double, kPartCount>;
constexpr PartWeights kAllOne{1.0, 1.0, 1.0, 1.0, 1.0};
constexpr PartWeights kAllZero{0.0, 0.0, 0.0, 0.0, 0.0};

// "lower", "upper", "left_arm", "right_arm", "head" (the log's keys).
inline std::string_view partName(int part)
{
	constexpr std::array<std::string_view, kPartCount> names{"lower", "upper", "left_arm", "right_arm", "head"};
	return names[static_cast<size_t>(part)];
}

// The part a segment belongs to (the root and the legs are the lower body).
inline Part partOfSegment(int segment)
{
	using model::kAbdomen, model::kChest, model::kHead, model::kLClavicle, model::kLUpperArm, model::kLForearm,
		model::kLHand, model::kRClavicle, model::kRUpperArm, model::kRForearm, model::kRHand;
	switch (segment) {
	case kAbdomen:
	case kChest:
		return kPartUpper;
	case kHead:
		return kPartHead;
	case kLClavicle:
	case kLUpperArm:
	case kLForearm:
	case kLHand:
		return kPartLeftArm;
	case kRClavicle:
	case kRUpperArm:
	case kRForearm:
	case kRHand:
		return kPartRightArm;
	default:
		return kPartLower;
	}
}

} // namespace doppel::control
