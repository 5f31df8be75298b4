// Body shapes: the shipped CMU mean is what data/skeletons/cmu gives, the
// test clips' subjects are not among those averaged, and makeSkeleton /
// bodyShapeOf invert each other.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "io/body_shapes.hpp"
#include "io/input_error.hpp"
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
