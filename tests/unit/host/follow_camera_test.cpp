// Pure parts of doppel::render: FollowCamera, the projection helper and the
// scene geometry (no GL context needed).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "render/camera_math.hpp"
#include "render/follow_camera.hpp"
#include "render/posture_scene.hpp"
#include "render/scene_geometry.hpp"

using namespace doppel;
using render::Vec3;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A character standing at (x, z) facing heading, of a given stature, with a
// few joints bent so the capsules are not all axis-aligned.
render::Character standing(double x, double z, double heading, double stature, double armDown = 1.2)
{
	model::Proportions p;
	p.stature = stature;
	render::Character c;
	c.skeleton = model::makeSkeleton(p);
	model::Posture m;
	m.rootPosition = Vec3(x, 0.93 * stature / 1.7, z);
	m.rootRotation = Vec3(0.0, heading, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kLUpperArm))] = Vec3(0.0, 0.0, -armDown);
	m.joints[size_t(model::jointOfSegment(model::kRUpperArm))] = Vec3(0.0, 0.0, armDown);
	c.pose = model::forwardKinematics(c.skeleton, m);
	return c;
}

bool inPicture(const render::CameraView &v, int w, int h, const Vec3 &p)
{
	auto px = render::projectToPixel(v, w, h, p);
	return px && px->x >= -0.5 && px->x <= w - 0.5 && px->y >= -0.5 && px->y <= h - 0.5;
}

render::CameraView settle(render::FollowCamera &cam, const render::FollowSubject &s, double seconds, double dt)
{
	render::CameraView v;
	for (double t = 0.0; t < seconds; t += dt)
		v = cam.update(s, dt);
	return v;
}

} // namespace

TEST(ProjectToPixel, CentreAndEdges)
{
	render::CameraView v;
	v.eye = Vec3(0.0, 1.0, -5.0);
	v.target = Vec3(0.0, 1.0, 0.0);
	v.fovYDeg = 90.0;
	// The look target is the picture's centre; 45 deg up is the top edge.
	auto c = render::projectToPixel(v, 200, 100, v.target);
	ASSERT_TRUE(c);
	EXPECT_NEAR(c->x, 99.5, 1e-9);
	EXPECT_NEAR(c->y, 49.5, 1e-9);
	auto top = render::projectToPixel(v, 200, 100, Vec3(0.0, 6.0, 0.0));
	ASSERT_TRUE(top);
	EXPECT_NEAR(top->y, -0.5, 1e-9);
	// Looking along +Z with +Y up (from behind the player), +X, the
	// performer's left, is on the picture's left.
	auto left = render::projectToPixel(v, 200, 100, Vec3(1.0, 1.0, 0.0));
	ASSERT_TRUE(left);
	EXPECT_LT(left->x, 99.5);
	EXPECT_FALSE(render::projectToPixel(v, 200, 100, Vec3(0.0, 1.0, -6.0))); // behind the eye
}

TEST(ProjectToPixel, DegenerateViewsStayFinite)
{
	// Legend: eye on the target; up along the view; zero field of view and
	// far before near. Each must still map a point to finite pixels or none.
	render::CameraView a, b, c;
	a.target = a.eye;
	b.eye = Vec3(0.0, 5.0, 0.0);
	b.target = Vec3(0.0, 0.0, 0.0);
	b.up = Vec3(0.0, 1.0, 0.0);
	c.fovYDeg = 0.0;
	c.nearPlane = 2.0;
	c.farPlane = 1.0;
	for (const render::CameraView &v : {a, b, c}) {
		glm::dmat4 m = render::projectionMatrix(v, 1.5) * render::viewMatrix(v);
		for (int i = 0; i < 4; ++i)
			for (int j = 0; j < 4; ++j)
				EXPECT_TRUE(std::isfinite(m[i][j]));
	}
	auto p = render::projectToPixel(b, 100, 100, Vec3(0.0, 0.0, 0.0));
	ASSERT_TRUE(p);
	EXPECT_NEAR(p->x, 49.5, 1e-6);
}

TEST(FollowCamera, BehindAndAboveTheAvatarForAnyHeading)
{
	// Legend: heading of the avatar; no opponent. The camera must sit
	// behind (against the facing direction) and above the head.
	for (double heading : {0.0, 0.7, -1.9, 3.0, -3.1}) {
		render::Character a = standing(0.4, -0.3, heading, 1.75);
		render::FollowCamera cam;
		render::CameraView v = settle(cam, render::subjectOf(a, nullptr), 3.0, 1.0 / 60.0);
		Vec3 fwd(std::sin(heading), 0.0, std::cos(heading));
		Vec3 rel = v.eye - a.pose.position[model::kPelvis];
		EXPECT_LT(glm::dot(rel, fwd), -2.0) << "heading " << heading;
		EXPECT_GT(v.eye.y, a.pose.position[model::kHead].y) << "heading " << heading;
		EXPECT_NEAR(render::headingOf(a.pose), heading, 1e-9);
		EXPECT_FALSE(v.firstPerson);
	}
}

TEST(FollowCamera, KeepsBothCharactersInThePicture)
{
	// Legend: where the opponent stands relative to the avatar (metres,
	// in the avatar's frame: x left, z ahead), for random avatar headings
	// and statures. Held out: the camera's constants were set by looking at
	// a 1.7 m opponent ahead; these place it beside, behind and far away.
	struct Case {
		const char *what;
		double x, z;
	} cases[] = {
		{"ahead, close", 0.0, 1.2}, {"ahead, far", 0.3, 7.0},  {"left", 2.5, 0.0},
		{"right", -3.0, 0.5},      {"behind", 0.0, -2.5},     {"far diagonal", 5.0, 5.0},
		{"on top of the avatar", 0.0, 0.0},
	};
	std::mt19937 rng(7);
	std::uniform_real_distribution<double> head(-kPi, kPi), stat(1.5, 2.0);
	const int w = 1280, h = 720;
	for (const Case &c : cases)
		for (int k = 0; k < 6; ++k) {
			double hd = head(rng);
			Vec3 fwd(std::sin(hd), 0.0, std::cos(hd)), left(std::cos(hd), 0.0, -std::sin(hd));
			render::Character a = standing(1.0, 2.0, hd, stat(rng));
			Vec3 op = Vec3(1.0, 0.0, 2.0) + left * c.x + fwd * c.z;
			render::Character o = standing(op.x, op.z, hd + kPi, stat(rng), 0.3);
			render::FollowCameraConfig cfg;
			cfg.aspect = double(w) / h;
			render::FollowCamera cam(cfg);
			render::FollowSubject s = render::subjectOf(a, &o);
			render::CameraView v = settle(cam, s, 4.0, 1.0 / 60.0);
			for (const model::Capsule &cap : model::collisionCapsules(o.skeleton, o.pose))
				EXPECT_TRUE(inPicture(v, w, h, cap.b)) << c.what << " opponent, heading " << hd;
			for (const model::Capsule &cap : model::collisionCapsules(a.skeleton, a.pose))
				EXPECT_TRUE(inPicture(v, w, h, cap.b)) << c.what << " avatar, heading " << hd;
		}
}

TEST(FollowCamera, FollowsSmoothlyAndSettles)
{
	// The avatar turns 90 degrees and steps 1.5 m sideways at once: the
	// view must move without jumps (per 60 Hz frame: < 12 cm and < 4 deg of
	// heading) and settle within 3 s.
	render::Character a = standing(0.0, 0.0, 0.0, 1.7);
	render::FollowCamera cam;
	settle(cam, render::subjectOf(a, nullptr), 2.0, 1.0 / 60.0);
	render::Character b = standing(1.5, 0.0, kPi / 2, 1.7);
	render::FollowSubject s = render::subjectOf(b, nullptr);
	render::CameraView prev = cam.update(render::subjectOf(a, nullptr), 1.0 / 60.0);
	double maxStep = 0.0, maxTurn = 0.0;
	for (int i = 0; i < 180; ++i) {
		render::CameraView v = cam.update(s, 1.0 / 60.0);
		maxStep = std::max(maxStep, glm::length(v.eye - prev.eye));
		Vec3 d0 = glm::normalize(prev.target - prev.eye), d1 = glm::normalize(v.target - v.eye);
		maxTurn = std::max(maxTurn, std::acos(std::clamp(glm::dot(d0, d1), -1.0, 1.0)));
		prev = v;
	}
	EXPECT_LT(maxStep, 0.12);
	EXPECT_LT(maxTurn, 4.0 * kPi / 180.0);
	render::CameraView want = cam.framing(s);
	EXPECT_LT(glm::length(prev.eye - want.eye), 0.05);
	EXPECT_LT(glm::length(prev.target - want.target), 0.02);
}

TEST(FollowCamera, SameViewAtAnyFrameRate)
{
	// One second of following a sideways walk at 30, 60 and 144 Hz.
	auto run = [](double dt) {
		render::FollowCamera cam;
		render::CameraView v;
		int n = int(std::lround(1.0 / dt));
		for (int i = 0; i <= n; ++i) {
			double t = i * dt;
			render::Character a = standing(1.2 * t, 0.3 * t, 0.8 * t, 1.7);
			v = cam.update(render::subjectOf(a, nullptr), i == 0 ? 0.0 : dt);
		}
		return v;
	};
	render::CameraView a = run(1.0 / 30.0), b = run(1.0 / 60.0), c = run(1.0 / 144.0);
	EXPECT_LT(glm::length(a.eye - c.eye), 0.05);
	EXPECT_LT(glm::length(b.eye - c.eye), 0.03);
}

TEST(FollowCamera, FirstPersonLooksFromTheHead)
{
	render::Character a = standing(0.0, 0.0, 0.5, 1.8);
	render::FollowCamera cam;
	cam.setMode(render::CameraMode::FirstPerson);
	render::CameraView v = cam.update(render::subjectOf(a, nullptr), 0.0);
	EXPECT_TRUE(v.firstPerson);
	EXPECT_LT(glm::length(v.eye - a.pose.position[model::kHead]), 0.2);
	Vec3 d = glm::normalize(v.target - v.eye);
	EXPECT_GT(glm::dot(d, Vec3(std::sin(0.5), 0.0, std::cos(0.5))), 0.95);
	cam.toggleMode();
	EXPECT_EQ(cam.mode(), render::CameraMode::ThirdPerson);
	EXPECT_FALSE(cam.update(render::subjectOf(a, nullptr), 1.0 / 60.0).firstPerson);
}

TEST(FollowCamera, NoNaNsForDegenerateSubjects)
{
	render::FollowSubject s; // no points at all
	render::FollowCamera cam;
	render::CameraView v = cam.update(s, 0.0);
	v = cam.update(s, 0.5);
	for (double x : {v.eye.x, v.eye.y, v.eye.z, v.target.x, v.target.y, v.target.z})
		EXPECT_TRUE(std::isfinite(x));
	v = cam.update(s, -1.0); // a negative step is treated as none
	EXPECT_TRUE(std::isfinite(v.eye.x));
}

TEST(CapsuleMesh, ClosedUnitSurfaceFacingOutwards)
{
	render::CapsuleMesh m = render::makeCapsuleMesh(12, 4);
	ASSERT_FALSE(m.indices.empty());
	EXPECT_EQ(m.indices.size() % 3, 0u);
	for (const auto &v : m.vertices) {
		EXPECT_NEAR(std::sqrt(v.dir[0] * v.dir[0] + v.dir[1] * v.dir[1] + v.dir[2] * v.dir[2]), 1.0, 1e-6);
		// The half-sphere at a points down, the one at b up.
		if (v.end == 0.0f)
			EXPECT_LE(v.dir[1], 1e-6f);
		else
			EXPECT_GE(v.dir[1], -1e-6f);
	}
	// Place it as the shader does (a = origin, b = 1 m up, r = 0.2) and
	// check every non-degenerate triangle faces away from the axis.
	int faced = 0;
	for (size_t i = 0; i < m.indices.size(); i += 3) {
		Vec3 p[3];
		for (int k = 0; k < 3; ++k) {
			const auto &v = m.vertices[m.indices[i + size_t(k)]];
			p[k] = Vec3(0.0, v.end, 0.0) + 0.2 * Vec3(v.dir[0], v.dir[1], v.dir[2]);
		}
		Vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
		if (glm::length(n) < 1e-9)
			continue;
		Vec3 c = (p[0] + p[1] + p[2]) / 3.0;
		Vec3 out = c - Vec3(0.0, std::clamp(c.y, 0.0, 1.0), 0.0);
		EXPECT_GT(glm::dot(n, out), 0.0);
		++faced;
	}
	EXPECT_GT(faced, 12 * 9);
}

TEST(SceneGeometry, BodiesOverlaysAndToggles)
{
	render::Frame f;
	f.avatar = standing(0.0, 0.0, 0.0, 1.7);
	f.opponent = standing(0.0, 1.7, kPi, 1.8);
	f.markers = {{"lhand", Vec3(0.3, 1.0, 0.0), true, true}, {"rhand", Vec3(-0.3, 1.0, 0.0), false, true},
		     {"lfoot", Vec3(0.0), false, false}};
	f.overlays.xcom = Vec3(0.1, 0.5, 0.2);
	f.overlays.com = Vec3(0.0, 0.9, 0.0);
	f.overlays.supportPolygon = {{-0.1, 0.0, -0.1}, {0.1, 0.0, -0.1}, {0.1, 0.0, 0.1}, {-0.1, 0.0, 0.1}};
	f.overlays.contacts = {{Vec3(0.1, 0.0, 0.0), Vec3(0, 1, 0), 0.0}};
	f.overlays.weights = {{"left arm", 1.0f, {model::kLUpperArm}}};

	// Everything off: 20 capsules and a visor per character, no overlays.
	render::SceneGeometry g = render::buildSceneGeometry(f);
	EXPECT_EQ(g.bodies.size(), 42u);
	EXPECT_TRUE(g.overlays.empty());
	EXPECT_TRUE(g.floorTriangles.empty());
	render::SceneGeometry plain = g;
	// Neither character has a colour: avatar blue, opponent red.
	EXPECT_GT(g.bodies[0].colour[2], g.bodies[0].colour[0] + 0.3f);
	EXPECT_GT(g.bodies[21].colour[0], g.bodies[21].colour[2] + 0.3f);

	// Markers: the two with positions (one seen, one faint); balance: 4
	// edges + CoM sphere and stick + XcoM sphere and stick + the polygon
	// (2 triangles); contacts: sphere + arrow.
	f.view.markers = true;
	EXPECT_EQ(render::buildSceneGeometry(f).overlays.size(), 2u);
	f.view.markers = false;
	f.view.balance = true;
	g = render::buildSceneGeometry(f);
	EXPECT_EQ(g.overlays.size(), 8u);
	EXPECT_EQ(g.floorTriangles.size(), 2u * 9u);
	for (size_t i = 1; i < g.floorTriangles.size(); i += 3)
		EXPECT_NEAR(g.floorTriangles[i], 0.004f, 1e-6f); // on the floor whatever y was given
	f.view.balance = false;
	f.view.contacts = true;
	EXPECT_EQ(render::buildSceneGeometry(f).overlays.size(), 2u);
	f.view.contacts = false;

	// Weights tint only the listed segment of the avatar.
	f.view.weights = true;
	g = render::buildSceneGeometry(f);
	for (size_t s = 0; s < 42; ++s) {
		bool same = g.bodies[s].colour[0] == plain.bodies[s].colour[0] &&
			    g.bodies[s].colour[2] == plain.bodies[s].colour[2];
		EXPECT_EQ(same, s != size_t(model::kLUpperArm)) << "segment " << s;
	}

	// First person hides the avatar's head and visor, nothing else.
	f.view.weights = false;
	f.camera.firstPerson = true;
	EXPECT_EQ(render::buildSceneGeometry(f).bodies.size(), 40u);
}

TEST(SceneGeometry, NonFiniteInputIsLeftOut)
{
	render::Frame f;
	f.avatar = standing(0.0, 0.0, 0.0, 1.7);
	f.avatar.pose.position[model::kLHand].x = std::nan("");
	f.view.balance = true;
	f.overlays.supportPolygon = {{0, 0, 0}, {0.1, 0, 0}, {0.1, 0, std::numeric_limits<double>::infinity()}};
	render::SceneGeometry g = render::buildSceneGeometry(f);
	EXPECT_EQ(g.bodies.size(), 20u); // the hand capsule gone, the visor kept
	EXPECT_TRUE(g.floorTriangles.empty());
	for (float v : g.shadowRect)
		EXPECT_TRUE(std::isfinite(v));
}

TEST(SceneGeometry, ShadowRectangleHoldsEveryShadow)
{
	// Each body end point's shadow (its light ray meeting the floor) must
	// lie inside the rectangle that gets shadow lookups.
	render::Frame f;
	f.avatar = standing(-2.0, 3.0, 1.0, 1.9);
	f.opponent = standing(1.0, 4.0, -2.0, 1.6);
	render::SceneGeometry g = render::buildSceneGeometry(f);
	const float *L = render::kLightDir;
	EXPECT_NEAR(L[0] * L[0] + L[1] * L[1] + L[2] * L[2], 1.0f, 1e-4f);
	for (const auto &k : g.bodies)
		for (const float *p : {k.a, k.b}) {
			float t = p[1] / L[1];
			float x = p[0] - L[0] * t, z = p[2] - L[2] * t;
			EXPECT_GT(x, g.shadowRect[0]);
			EXPECT_LT(x, g.shadowRect[2]);
			EXPECT_GT(z, g.shadowRect[1]);
			EXPECT_LT(z, g.shadowRect[3]);
		}
}

TEST(PostureScene, SkeletonFromRecordReproducesTheOrigins)
{
	// A record made from a different body (taller, long arms) and a bent
	// posture: the rebuilt skeleton must put every origin back.
	model::Proportions p;
	p.stature = 1.93;
	p.armScale = 1.08;
	model::Skeleton truth = model::makeSkeleton(p);
	model::Posture m;
	m.rootPosition = Vec3(0.3, 1.05, -0.7);
	m.rootRotation = Vec3(0.1, 2.0, -0.05);
	std::mt19937 rng(3);
	std::uniform_real_distribution<double> ang(-0.6, 0.6);
	for (auto &j : m.joints)
		j = Vec3(ang(rng), ang(rng), ang(rng));
	model::Pose pose = model::forwardKinematics(truth, m);
	io::PostureRecord r;
	r.posture = m;
	r.origins = pose.position;
	render::Character c = render::characterFromRecord(r);
	for (int s = 0; s < model::kSegmentCount; ++s)
		EXPECT_LT(glm::length(c.pose.position[size_t(s)] - pose.position[size_t(s)]), 1e-9) << s;
	// Leaf ends are scaled to the body: the head tip within 15 % of the truth.
	double tipTruth = glm::length(truth.tip[model::kHead]), tip = glm::length(c.skeleton.tip[model::kHead]);
	EXPECT_NEAR(tip, tipTruth, 0.15 * tipTruth);
}
