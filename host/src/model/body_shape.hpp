// model/body_shape.hpp - a body's shape as fractions of stature: where the
// joints sit in the neutral pose, independent of size. The performer
// calibration falls back on it where the markers cannot measure (the
// shoulder and hip joint centres, the limb splits), and the scripted
// performers are built from it.
//
// Two shapes ship:
//  - cmuMeanBodyShape(): the mean of the skeletons of the CMU Graphics Lab
//    motion-capture subjects in data/skeletons/cmu/ (see its README). The
//    clips the avatar plays and the accuracy tests use are CMU clips, so
//    their joint-centre conventions (where Vicon's fit put the shoulder and
//    hip joints) are the ones the calibration should reproduce. The subjects
//    of the test clips are not among those averaged.
//  - publishedBodyShape(): the published anthropometry of
//    model/anthropometry.hpp (Winter, de Leva, Hara), for comparison.
// The default is the CMU mean (Proportions::body).
#pragma once

#include <string>
#include <vector>

#include "model/rotvec.hpp"

namespace doppel::model {

struct Skeleton;

// All lengths per metre of stature; vectors in the frames of the human model
// (neutral pose, +X left, +Y up, +Z forward), left side (the right side is the
// mirror image in X).
struct BodyShape {
	Vec3 chest{0.0};    // chest origin in the pelvis frame
	Vec3 neck{0.0};     // head origin in the chest frame
	Vec3 shoulder{0.0}; // left shoulder joint centre minus the head origin (chest frame)
	Vec3 hip{0.0};      // left hip joint centre in the pelvis frame
	double upperArm = 0.0, forearm = 0.0, hand = 0.0; // joint to joint; hand to fingertip
	double thigh = 0.0, shin = 0.0;                   // hip to knee, knee to ankle
	Vec3 toe{0.0};       // left toe (MTP) joint in the foot frame
	double toeTip = 0.0; // toe joint to the tip of the toes
	double headTip = 0.0; // head origin to the vertex
	// Height of the head origin above the ankle joints standing in the
	// neutral pose: what the calibration measures stature with.
	double neckAboveAnkle = 0.0;
};

BodyShape cmuMeanBodyShape();
BodyShape publishedBodyShape();

// The shape of a skeleton (e.g. a BVH subject mapped onto the model) and its
// stature: the vertex above the toe joints plus the toe joints' published
// height (kMtpHeightPerH; a BVH has no floor). Lengths are symmetrised (left
// and mirrored right averaged). Throws std::invalid_argument when the
// skeleton is degenerate (no height).
BodyShape bodyShapeOf(const Skeleton &skeleton, double *stature = nullptr);
// Component-wise mean of shapes.
BodyShape meanBodyShape(const std::vector<BodyShape> &shapes);
// Largest distance, scaled to stature h, between two shapes' joint centres
// (shoulder, hip, neck, chest), for reports.
double jointCentreDistance(const BodyShape &a, const BodyShape &b, double h);
// C++ initialiser text of a shape (the generator of cmuMeanBodyShape()).
std::string bodyShapeInitializer(const BodyShape &shape);

} // namespace doppel::model
