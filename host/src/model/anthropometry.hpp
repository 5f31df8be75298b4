// model/anthropometry.hpp - published adult body proportions: the body
// shape BodyModel::Published (model/body_shape.hpp) is built from, an
// alternative to the default CMU mean shape. Nothing here is fitted to the
// motion clips the tests use.
//
// Sources:
//  [W]  D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th
//       ed., Wiley 2009, fig. 4.1: segment lengths and joint heights as
//       fractions of stature H (after Drillis & Contini 1966).
//  [dL] P. de Leva, Adjustments to Zatsiorsky-Seluyanov's segment inertia
//       parameters, J. Biomech. 29 (1996) 1223-1230, table 1 (males, stature
//       1741 mm): trunk subdivisions and the head + neck length.
//  [Ha] R. Hara, J. McGinley, C. Briggs, R. Baker, M. Sangeux, Predicting the
//       location of the hip joint centres, impact of age group and sex,
//       Sci. Rep. 6 (2016) 37707: hip joint centre from leg length alone,
//       relative to the mid-point of the anterior superior iliac spines.
// Assumptions (no table gives them for our segment origins; stated so they
// can be revisited): the pelvis origin lies at the ASIS level, midway between
// the ASIS and PSIS mid-points, with a pelvic depth of kPelvicDepthPerH; the
// chest origin is at the xiphoid (de Leva's middle/upper trunk boundary) and
// the shoulder joint centres lie in its frontal plane; the head origin is at
// the suprasternale level, and so are the clavicle origins (the
// sternoclavicular joints flank the suprasternal notch); the ankle is a quarter of the foot length in front
// of the heel and the toe joint (MTP) at 73 % of the foot length, 0.012 H above
// the floor.
#pragma once

#include "model/rotvec.hpp"

namespace doppel::model {

// [W] fractions of stature.
constexpr double kUpperArmPerH = 0.186;  // shoulder to elbow
constexpr double kForearmPerH = 0.146;   // elbow to wrist
constexpr double kHandPerH = 0.108;      // wrist to fingertip
constexpr double kThighPerH = 0.245;     // hip to knee
constexpr double kShankPerH = 0.246;     // knee to ankle
constexpr double kFootPerH = 0.152;      // heel to toe tip
constexpr double kAnkleHeightPerH = 0.039;
constexpr double kHipHeightPerH = 0.530;
constexpr double kShoulderHeightPerH = 0.818;
constexpr double kShoulderWidthPerH = 0.259; // between the shoulder joints
// [dL] males: lower trunk (omphalion to hip joint centres) 145.7 mm, middle
// trunk (omphalion to xiphion) 215.5 mm, upper trunk (xiphion to
// suprasternale) 170.7 mm, head + neck (cervicale to vertex) 242.9 mm.
constexpr double kXiphionAboveHipPerH = (145.7 + 215.5) / 1741.0;
constexpr double kUpperTrunkPerH = 170.7 / 1741.0;
constexpr double kHeadNeckPerH = 242.9 / 1741.0;
// Assumptions (see above).
constexpr double kPelvicDepthPerH = 0.09;
constexpr double kHeelBehindAnklePerH = 0.25 * kFootPerH;
constexpr double kMtpFromHeel = 0.73;
constexpr double kMtpHeightPerH = 0.012;
// Derived: arm (shoulder to wrist) per leg (hip to ankle), 0.676.
constexpr double kArmPerLeg =
	(kUpperArmPerH + kForearmPerH) / (kHipHeightPerH - kAnkleHeightPerH);
// Derived: height of the head origin (suprasternale level) above the floor in
// the neutral pose, 0.836: Winter's hip height plus de Leva's hip-to-xiphion
// and upper trunk (the prior skeleton stacks exactly these). Anthropometric
// surveys put the suprasternale a little lower (about 0.82 H); this value is
// used so that a skeleton built for stature H puts its head origin where the
// calibration measured it.
constexpr double kNeckHeightPerH = kHipHeightPerH + kXiphionAboveHipPerH + kUpperTrunkPerH;
constexpr double kThighPerLeg = kThighPerH / (kThighPerH + kShankPerH);
constexpr double kUpperArmPerArm = kUpperArmPerH / (kUpperArmPerH + kForearmPerH);

// [Ha] hip joint centre (metres) relative to the mid-ASIS, from the leg
// length LL (ASIS to medial malleolus, metres): lateral, inferior and
// posterior distances.
struct HipFromAsis {
	double lateral, inferior, posterior;
};
HipFromAsis hipFromAsis(double asisToAnkle);

// Where the published proportions put the joints of a performer of stature
// h (metres), in the frames of the human model (segment origins, neutral
// pose, +X left, +Y up, +Z forward). legScale stretches the legs.
struct Anthropometry {
	Vec3 hip;              // left hip joint centre in the pelvis frame
	double chestAbovePelvis; // chest origin above the pelvis origin
	double neckAboveChest;   // head origin above the chest origin
	Vec3 shoulder;         // left shoulder joint centre in the chest frame
	Vec3 toe;              // toe (MTP) joint in the foot frame
};
Anthropometry anthropometry(double h, double legScale = 1.0);

// The left hip joint centre in the pelvis frame for a measured leg length
// (hip to ankle joint centres, metres) [Ha], the pelvis origin placed as
// assumed above for a performer of stature h.
Vec3 hipJointCentre(double leg, double h);

} // namespace doppel::model
