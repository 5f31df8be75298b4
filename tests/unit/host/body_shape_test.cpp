// Body shapes: the shipped CMU mean is what data/skeletons/cmu gives, the
// test clips' subjects are not among those averaged, and makeSkeleton /
// bodyShapeOf invert each other.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "io/body_shapes.hpp"
#include "io/input_error.hpp"
#include "model/anthropometry.hpp"
#include "model/body_shape.hpp"
#include "model/human_model.hpp"

using namespace doppel;
using model::BodyShape;
using model::Vec3;

namespace {

void expectSameShape(const BodyShape &a, const BodyShape &b, double tol)
{
	auto vec = [&](const Vec3 &x, const Vec3 &y, const char *what) {
		EXPECT_NEAR(x.x, y.x, tol) << what;
		EXPECT_NEAR(x.y, y.y, tol) << what;
		EXPECT_NEAR(x.z, y.z, tol) << what;
	};
	vec(a.chest, b.chest, "chest");
	vec(a.neck, b.neck, "neck");
	vec(a.shoulder, b.shoulder, "shoulder");
	vec(a.hip, b.hip, "hip");
	vec(a.toe, b.toe, "toe");
	EXPECT_NEAR(a.upperArm, b.upperArm, tol);
	EXPECT_NEAR(a.forearm, b.forearm, tol);
	EXPECT_NEAR(a.hand, b.hand, tol);
	EXPECT_NEAR(a.thigh, b.thigh, tol);
	EXPECT_NEAR(a.shin, b.shin, tol);
	EXPECT_NEAR(a.toeTip, b.toeTip, tol);
	EXPECT_NEAR(a.headTip, b.headTip, tol);
	EXPECT_NEAR(a.neckAboveAnkle, b.neckAboveAnkle, tol);
}

} // namespace

TEST(BodyShape, ShippedCmuMeanMatchesTheSkeletonData)
{
	io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	auto subjects = io::loadSubjectShapes("data/skeletons/cmu", map);
	ASSERT_GE(subjects.size(), 40u);
	std::vector<BodyShape> shapes;
	std::set<std::string> seen;
	for (const auto &s : subjects) {
		shapes.push_back(s.shape);
		// Adult statures at the map's 0.066 m per unit.
		EXPECT_GT(s.stature, 1.45) << s.name;
		EXPECT_LT(s.stature, 2.0) << s.name;
		seen.insert(s.name.substr(0, s.name.find('_')));
	}
	EXPECT_EQ(seen.size(), subjects.size()) << "one skeleton per subject";
	// The accuracy test's clips (data/motions/cmu) are of other subjects.
	for (const char *test : {"08", "09", "13", "16", "132", "140"})
		EXPECT_EQ(seen.count(test), 0u) << "subject " << test << " is a test subject";
	// cmu_mean_body_shape.inc holds 5 decimals; regenerate it with
	// build/host/doppel-body-shape --inc host/src/model/cmu_mean_body_shape.inc
	expectSameShape(model::meanBodyShape(shapes), model::cmuMeanBodyShape(), 6e-6);
}

TEST(BodyShape, MakeSkeletonAndBodyShapeOfInvertEachOther)
{
	for (double h : {1.5, 1.7, 1.9}) {
		model::Proportions p;
		p.stature = h;
		double measured = 0.0;
		BodyShape s = model::bodyShapeOf(model::makeSkeleton(p), &measured);
		EXPECT_NEAR(measured, h, 1e-4);
		expectSameShape(s, model::cmuMeanBodyShape(), 1e-4);
	}
}

TEST(BodyShape, CmuMeanIsAPlausibleAdult)
{
	const BodyShape c = model::cmuMeanBodyShape(), w = model::publishedBodyShape();
	// Within 25 % of the published segment lengths.
	EXPECT_NEAR(c.upperArm / w.upperArm, 1.0, 0.25);
	EXPECT_NEAR(c.forearm / w.forearm, 1.0, 0.25);
	EXPECT_NEAR(c.thigh / w.thigh, 1.0, 0.25);
	EXPECT_NEAR(c.shin / w.shin, 1.0, 0.25);
	// Shoulders wider than hips, both on the left (+X).
	EXPECT_GT(c.shoulder.x, c.hip.x);
	EXPECT_GT(c.hip.x, 0.0);
	EXPECT_LT(c.hip.y, 0.0);
	EXPECT_NEAR(c.neckAboveAnkle, w.neckAboveAnkle, 0.05);
}

TEST(BodyShape, BadFolderIsAClearError)
{
	io::JointMap map = io::loadJointMap("data/jointmaps/cmu.json");
	try {
		io::loadSubjectShapes("data/no-such-folder", map);
		FAIL() << "no error";
	} catch (const io::InputError &e) {
		EXPECT_NE(std::string(e.what()).find("data/no-such-folder: not a folder"), std::string::npos);
	}
	try {
		io::loadSubjectShapes("data/markersets", map);
		FAIL() << "no error";
	} catch (const io::InputError &e) {
		EXPECT_NE(std::string(e.what()).find("no .bvh files"), std::string::npos);
	}
}

TEST(BodyShape, PublishedBodyKeepsThePublishedProportions)
{
	model::Proportions p;
	p.body = model::BodyModel::Published;
	const double h = 1.70;
	p.stature = h;
	const model::Skeleton sk = model::makeSkeleton(p);
	EXPECT_NEAR(glm::length(sk.offset[model::kLForearm]), model::kUpperArmPerH * h, 1e-9);
	EXPECT_NEAR(glm::length(sk.offset[model::kLHand]), model::kForearmPerH * h, 1e-9);
	EXPECT_NEAR(glm::length(sk.offset[model::kLShin]), model::kThighPerH * h, 1e-9);
	EXPECT_NEAR(glm::length(sk.offset[model::kLFoot]), model::kShankPerH * h, 1e-9);
	// Shoulder joints kShoulderWidthPerH apart, hips where Hara puts them.
	const Vec3 ls = sk.offset[model::kChest] + sk.offset[model::kLClavicle] + sk.offset[model::kLUpperArm];
	const Vec3 rs = sk.offset[model::kChest] + sk.offset[model::kRClavicle] + sk.offset[model::kRUpperArm];
	EXPECT_NEAR(glm::length(ls - rs), model::kShoulderWidthPerH * h, 1e-9);
	const Vec3 hip = model::anthropometry(h).hip;
	EXPECT_LT(glm::length(sk.offset[model::kLThigh] - hip), 1e-9);
	// And it differs from the CMU mean where the conventions differ: the
	// shoulders by several centimetres.
	model::Proportions cmu;
	cmu.stature = h;
	const model::Skeleton c = model::makeSkeleton(cmu);
	const Vec3 cs = c.offset[model::kChest] + c.offset[model::kLClavicle] + c.offset[model::kLUpperArm];
	EXPECT_GT(glm::length(cs - ls), 0.03);
}
