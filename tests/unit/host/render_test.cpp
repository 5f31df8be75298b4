// Headless screenshot tests of doppel::render (EGL; Mesa llvmpipe here).
// Every test skips, saying why, when EGL cannot give an OpenGL 3.3 core
// context at all; any other failure is a failure.
//
// The golden image: tests/fixtures/host/render/golden_booth.png, compared
// within the tolerance stated at GoldenDiff below.
// Regenerate it with tests/fixtures/host/render/regenerate.sh.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <tuple>

#include <unistd.h>

#include "render/camera_math.hpp"
#include "render/follow_camera.hpp"
#include "render/posture_scene.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"
#include "render/scene_geometry.hpp"
#include "render/video_writer.hpp"

using namespace doppel;
using render::Vec3;

namespace {

constexpr double kPi = 3.14159265358979323846;
const char *kGolden = "tests/fixtures/host/render/golden_booth.png";

// One headless renderer per size for the whole test program.
render::HeadlessRenderer *headless(int w, int h, std::string *why)
{
	static std::map<std::pair<int, int>, std::unique_ptr<render::HeadlessRenderer>> cache;
	static std::string failure;
	if (!failure.empty()) {
		*why = failure;
		return nullptr;
	}
	auto &r = cache[{w, h}];
	if (!r) {
		try {
			r = std::make_unique<render::HeadlessRenderer>(w, h);
		} catch (const render::RenderError &e) {
			failure = e.what();
			*why = failure;
			return nullptr;
		}
	}
	return r.get();
}

#define HEADLESS_OR_SKIP(var, w, h)                                                                \
	std::string why_;                                                                          \
	render::HeadlessRenderer *var = headless(w, h, &why_);                                     \
	if (!var)                                                                                  \
	GTEST_SKIP() << "no headless OpenGL 3.3 core context through EGL: " << why_

render::Character pose(double x, double z, double heading, double stature, double armDown, double elbow,
		       double hipFlex)
{
	model::Proportions p;
	p.stature = stature;
	render::Character c;
	c.skeleton = model::makeSkeleton(p);
	model::Posture m;
	m.rootPosition = Vec3(x, 0.95 * stature / 1.7, z);
	m.rootRotation = Vec3(0.0, heading, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kLUpperArm))] = Vec3(0.0, 0.0, -armDown);
	m.joints[size_t(model::jointOfSegment(model::kRUpperArm))] = Vec3(0.0, 0.0, armDown);
	m.joints[size_t(model::jointOfSegment(model::kLForearm))] = Vec3(0.0, -elbow, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kRForearm))] = Vec3(0.0, elbow, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kLThigh))] = Vec3(-hipFlex, 0.0, 0.0);
	m.joints[size_t(model::jointOfSegment(model::kLShin))] = Vec3(hipFlex, 0.0, 0.0);
	c.pose = model::forwardKinematics(c.skeleton, m);
	// Stand on the floor: the lowest capsule surface at y = 0.
	double low = 1e9;
	for (const model::Capsule &k : model::collisionCapsules(c.skeleton, c.pose))
		low = std::min({low, k.a.y - k.radius, k.b.y - k.radius});
	m.rootPosition.y -= low;
	c.pose = model::forwardKinematics(c.skeleton, m);
	return c;
}

// Pixel classes by hue, for saturated character colours.
bool greenish(const uint8_t *p) { return p[1] > p[0] + 40 && p[1] > p[2] + 40; }
bool reddish(const uint8_t *p) { return p[0] > p[1] + 30 && p[0] > p[2] + 30; }

// The capsules projected analytically (CPU): end points and the radius in
// pixels at each end (from that end's depth).
struct Projected {
	glm::dvec2 a, b;
	double ra, rb;
};

// Signed distance from pixel p to a projected capsule's outline (negative
// inside): the radius varies linearly between the ends.
double outlineDistance(glm::dvec2 p, const Projected &c)
{
	glm::dvec2 ab = c.b - c.a;
	double t = glm::dot(ab, ab) > 1e-12 ? std::clamp(glm::dot(p - c.a, ab) / glm::dot(ab, ab), 0.0, 1.0) : 0.0;
	return glm::length(p - (c.a + t * ab)) - (c.ra + (c.rb - c.ra) * t);
}

double outlineDistance(glm::dvec2 p, const std::vector<Projected> &caps)
{
	double m = 1e9;
	for (const Projected &c : caps)
		m = std::min(m, outlineDistance(p, c));
	return m;
}
std::vector<Projected> projectCapsules(const render::Character &c, const render::CameraView &v, int w, int h)
{
	std::vector<Projected> out;
	double f = (h * 0.5) / std::tan(v.fovYDeg * kPi / 360.0);
	Vec3 fwd = glm::normalize(v.target - v.eye);
	for (const model::Capsule &k : model::collisionCapsules(c.skeleton, c.pose)) {
		auto pa = render::projectToPixel(v, w, h, k.a), pb = render::projectToPixel(v, w, h, k.b);
		if (!pa || !pb)
			continue;
		double za = glm::dot(k.a - v.eye, fwd), zb = glm::dot(k.b - v.eye, fwd);
		out.push_back(Projected{*pa, *pb, k.radius * f / za, k.radius * f / zb});
	}
	return out;
}

struct SilhouetteScore {
	int inside = 0, insideMissed = 0; // pixels well inside a capsule, and how many were not avatar-coloured
	int outside = 0, outsideHit = 0;  // pixels well outside all, and how many were avatar-coloured
};

SilhouetteScore scoreSilhouette(const render::Image &img, const std::vector<Projected> &caps)
{
	SilhouetteScore s;
	for (int y = 0; y < img.height; ++y)
		for (int x = 0; x < img.width; ++x) {
			double margin = outlineDistance(glm::dvec2(x, y), caps);
			bool g = greenish(img.at(x, y));
			if (margin < -2.0) {
				++s.inside;
				s.insideMissed += g ? 0 : 1;
			} else if (margin > 3.0) {
				++s.outside;
				s.outsideHit += g ? 1 : 0;
			}
		}
	return s;
}

render::CameraView fixedCamera()
{
	render::CameraView v;
	v.eye = Vec3(0.4, 1.6, -3.2);
	v.target = Vec3(0.0, 0.95, 0.3);
	v.fovYDeg = 50.0;
	return v;
}

std::string outDir()
{
	std::string d = std::filesystem::temp_directory_path() / "doppel_render_test";
	std::filesystem::create_directories(d);
	return d;
}

} // namespace

TEST(RenderSilhouette, KnownPosesLandWhereTheGeometrySaysTheyShould)
{
	// Legend: pose (arms down by, elbow bend, left hip flexion, radians),
	// place, heading and stature. For each, every pixel more than 2 px inside
	// a capsule's analytic projection must be avatar-coloured and every pixel
	// more than 3 px outside all of them must not be (a few % slack for the
	// nearer-end radius approximation and the shading of grazing edges).
	struct Case {
		const char *what;
		double armDown, elbow, hip, x, z, heading, stature;
	} cases[] = {
		{"T-pose from behind", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.70},
		{"arms down, turned", 1.3, 0.2, 0.0, 0.3, 0.5, 0.6, 1.85},
		{"guard, knee up, facing the camera", 1.1, 1.6, 1.2, -0.2, 0.8, kPi, 1.55},
		{"side on, elbows bent", 0.6, 1.0, 0.4, 0.5, 0.2, -kPi / 2, 1.75},
	};
	const int w = 320, h = 240;
	HEADLESS_OR_SKIP(r, w, h);
	for (const Case &c : cases) {
		render::Frame f;
		f.avatar = pose(c.x, c.z, c.heading, c.stature, c.armDown, c.elbow, c.hip);
		f.avatar.colour = render::Colour{0.08f, 0.75f, 0.10f};
		f.camera = fixedCamera();
		f.view.hud = false;
		render::Image img = r->render(f);
		SilhouetteScore s = scoreSilhouette(img, projectCapsules(f.avatar, f.camera, w, h));
		EXPECT_GT(s.inside, 600) << c.what;
		EXPECT_LT(s.insideMissed, s.inside / 50 + 5) << c.what << ": " << s.insideMissed << " of " << s.inside;
		EXPECT_LT(s.outsideHit, 10) << c.what << ": " << s.outsideHit << " of " << s.outside;
		// Kept for looking at (and for the report): one picture per case.
		render::writePng(img, outDir() + "/silhouette_" + std::to_string(&c - cases) + ".png");
	}
}

TEST(RenderSilhouette, OpponentIsVisibleAndDifferent)
{
	// The booth framing: FollowCamera behind the avatar, the opponent ahead
	// and to one side, facing it. The opponent's pixels are those that
	// turn red when it is added (the floor's red x axis is red without it,
	// and the opponent's presence moves the shadow map's fit, so shadows
	// over that axis may change by a level); they must cover its projection,
	// and the avatar must stay blue.
	const int w = 320, h = 180;
	HEADLESS_OR_SKIP(r, w, h);
	render::Frame f;
	f.avatar = pose(0.0, 0.0, 0.2, 1.72, 1.2, 0.3, 0.0);
	f.opponent = render::guardOpponent(1.80, 1.0, 1.9, 0.2 + kPi);
	render::FollowCameraConfig cfg;
	cfg.aspect = double(w) / h;
	render::FollowCamera cam(cfg);
	f.camera = cam.update(render::subjectOf(f.avatar, &*f.opponent), 0.0);
	f.view.hud = false;
	render::Image img = r->render(f);
	render::writePng(img, outDir() + "/opponent.png");
	render::Frame alone = f;
	alone.opponent.reset();
	render::Image without = r->render(alone);
	auto opp = projectCapsules(*f.opponent, f.camera, w, h);
	auto av = projectCapsules(f.avatar, f.camera, w, h);
	int oppInside = 0, oppFound = 0, strayRed = 0, avInside = 0, avBlue = 0;
	for (int y = 0; y < h; ++y)
		for (int x = 0; x < w; ++x) {
			double mo = outlineDistance(glm::dvec2(x, y), opp), ma = outlineDistance(glm::dvec2(x, y), av);
			const uint8_t *p = img.at(x, y);
			bool opponentPixel = std::memcmp(p, without.at(x, y), 3) != 0 && reddish(p) && !reddish(without.at(x, y));
			if (mo < -2.0 && ma > 2.0) { // inside the opponent and not behind the avatar
				++oppInside;
				oppFound += opponentPixel;
			}
			if (opponentPixel && mo > 3.0)
				++strayRed;
			if (ma < -2.0) {
				++avInside;
				avBlue += p[2] > p[0] + 40;
			}
		}
	EXPECT_GT(oppInside, 150);
	EXPECT_GT(oppFound, oppInside * 95 / 100) << oppFound << " of " << oppInside;
	EXPECT_LT(strayRed, 10);
	EXPECT_GT(avInside, 300);
	EXPECT_GT(avBlue, avInside * 97 / 100) << avBlue << " of " << avInside;
	// Both characters inside the picture.
	for (const auto *cs : {&opp, &av})
		for (const Projected &c : *cs)
			for (glm::dvec2 p : {c.a, c.b}) {
				EXPECT_GE(p.x, 0.0);
				EXPECT_LE(p.x, w - 1.0);
				EXPECT_GE(p.y, 0.0);
				EXPECT_LE(p.y, h - 1.0);
			}
}

namespace {

// The golden scene: both characters, every overlay, the HUD's box, avatar,
// weights and marker panels (the calibration prompt has its own test).
render::Frame goldenFrame(int w, int h)
{
	render::Frame f;
	f.avatar = pose(0.0, 0.0, 0.15, 1.72, 1.1, 1.4, 0.5);
	f.opponent = render::guardOpponent(1.80, 0.4, 1.7, 0.15 + kPi);
	render::FollowCameraConfig cfg;
	cfg.aspect = double(w) / h;
	render::FollowCamera cam(cfg);
	f.camera = cam.update(render::subjectOf(f.avatar, &*f.opponent), 0.0);
	render::BoxStatus box;
	box.connected = true;
	box.fps = 100;
	box.drops = 3;
	box.latencyP50Ms = 0.9;
	box.latencyP99Ms = 1.7;
	box.cameras = {{0, true, 100, 13}, {1, true, 100, 12}, {2, false, 0, 0}};
	f.hud.box = box;
	f.hud.walkState = "left_leg_up";
	f.hud.walkSpeed = 1.25;
	f.hud.reactionPhase = "1";
	f.hud.reactionClip = "push_back_small";
	f.overlays.weights = {{"lower body", 0.9f, {0, 12, 13, 14, 15, 16, 17, 18, 19}},
			      {"left arm", 0.3f, {4, 5, 6, 7}}};
	f.view.markers = f.view.balance = f.view.contacts = f.view.weights = true;
	const model::Pose &p = f.avatar.pose;
	f.markers = {{"head_a", p.position[model::kHead] + Vec3(0, 0.2, 0), true, true},
		     {"lhand", p.position[model::kLHand], true, true},
		     {"rhand", p.position[model::kRHand], false, true}};
	f.overlays.com = model::centreOfMass(f.avatar.skeleton, p);
	f.overlays.xcom = *f.overlays.com + Vec3(0.0, 0.0, 0.12);
	f.overlays.supportPolygon = {{-0.15, 0, -0.1}, {0.15, 0, -0.1}, {0.15, 0, 0.15}, {-0.15, 0, 0.15}};
	f.overlays.contacts = {{Vec3(-0.1, 0, 0), Vec3(0, 1, 0), 500}};
	return f;
}

} // namespace

// The golden tolerance: at most 0.1 % of pixels may differ by more than 24
// levels in any channel, and the mean absolute difference must stay under
// 0.15 levels. That leaves room for rounding differences between Mesa builds
// and CPUs (llvmpipe's vector width; here the difference is 0); SameFramePixels
// checks that an elbow bent 50 degrees more (356 pixels, mean 0.24), the
// opponent gone and the box panel gone each fall outside it.
struct GoldenDiff {
	int bad = 0;       // pixels off by more than 24 levels
	double mean = 0.0; // mean absolute difference per channel
	bool within(int w, int h) const { return bad <= w * h / 1000 && mean < 0.15; }
};

GoldenDiff goldenDiff(const render::Image &a, const render::Image &b)
{
	GoldenDiff d;
	double sum = 0.0;
	for (size_t i = 0; i < a.rgba.size(); i += 4) {
		int worst = 0;
		for (int c = 0; c < 3; ++c) {
			int v = std::abs(int(a.rgba[i + size_t(c)]) - int(b.rgba[i + size_t(c)]));
			worst = std::max(worst, v);
			sum += v;
		}
		d.bad += worst > 24;
	}
	d.mean = sum / (double(a.width) * a.height * 3);
	return d;
}

TEST(RenderGolden, BoothSceneMatchesTheGoldenImage)
{
	const int w = 400, h = 225;
	HEADLESS_OR_SKIP(r, w, h);
	render::Image img = r->render(goldenFrame(w, h));
	if (const char *regen = std::getenv("DOPPEL_REGENERATE_GOLDEN"); regen && *regen == '1') {
		render::writePng(img, kGolden);
		std::printf("wrote %s\n", kGolden);
		return;
	}
	render::Image golden;
	try {
		golden = render::readPng(kGolden);
	} catch (const render::RenderError &e) {
		FAIL() << e.what() << " (regenerate: tests/fixtures/host/render/regenerate.sh)";
	}
	ASSERT_EQ(golden.width, w);
	ASSERT_EQ(golden.height, h);
	GoldenDiff d = goldenDiff(img, golden);
	std::printf("golden: %d pixels off by > 24 levels (limit %d), mean difference %.3f levels (limit 0.15)\n",
		    d.bad, w * h / 1000, d.mean);
	std::string saved = outDir() + "/golden_booth_actual.png";
	if (!d.within(w, h))
		render::writePng(img, saved);
	EXPECT_TRUE(d.within(w, h)) << "this run's picture: " << saved;
}

TEST(RenderGolden, SameFramePixels)
{
	// The same frame twice gives identical pixels; each of these changes
	// falls outside the golden tolerance: an elbow bent 50 degrees more, the
	// opponent gone, the box panel gone.
	const int w = 400, h = 225;
	HEADLESS_OR_SKIP(r, w, h);
	render::Frame f = goldenFrame(w, h);
	render::Image a = r->render(f), b = r->render(f);
	EXPECT_EQ(a.rgba, b.rgba);
	render::Frame g = f;
	g.avatar = pose(0.0, 0.0, 0.15, 1.72, 1.1, 1.4 - 0.87, 0.5);
	GoldenDiff elbow = goldenDiff(r->render(g), a);
	g = f;
	g.opponent.reset();
	GoldenDiff opponent = goldenDiff(r->render(g), a);
	g = f;
	g.hud.box.reset();
	GoldenDiff box = goldenDiff(r->render(g), a);
	std::printf("elbow: %d px, mean %.2f; opponent: %d px, mean %.2f; box panel: %d px, mean %.2f\n", elbow.bad,
		    elbow.mean, opponent.bad, opponent.mean, box.bad, box.mean);
	EXPECT_FALSE(elbow.within(w, h));
	EXPECT_FALSE(opponent.within(w, h));
	EXPECT_FALSE(box.within(w, h));
}

namespace {

bool near(const uint8_t *p, const uint8_t c[3], int tol)
{
	return std::abs(p[0] - c[0]) <= tol && std::abs(p[1] - c[1]) <= tol && std::abs(p[2] - c[2]) <= tol;
}

} // namespace

TEST(RenderHud, ShowsTheValuesItWasGiven)
{
	// Legend: weight bars of 0, 0.25, 0.5, 0.8 and 1 (and 1.7, clamped), and
	// a marker strip of 7 markers, 3 missing. Read the pixels back: each bar's
	// filled length is its value times the bar width (+-1 px), each marker
	// cell has its visibility's colour. At two picture sizes (the HUD scales).
	for (auto [w, h] : {std::pair{1280, 720}, std::pair{640, 360}}) {
		HEADLESS_OR_SKIP(r, w, h);
		render::Frame f;
		f.avatar = pose(0.0, 0.0, 0.0, 1.7, 1.2, 0.0, 0.0);
		f.camera = fixedCamera();
		const float values[] = {0.0f, 0.25f, 0.5f, 0.8f, 1.0f, 1.7f};
		for (float v : values)
			f.overlays.weights.push_back(render::PartWeight{"part " + std::to_string(v), v, {}});
		const bool seen[] = {true, false, true, true, false, false, true};
		for (bool s : seen)
			f.markers.push_back(render::Marker{"m", Vec3(0.0), s, true});
		f.hud.calibrationPrompt = "stand still, arms relaxed";
		f.hud.calibrationProgress = 0.3f;
		render::HudLayout layout;
		render::Image img = r->render(f, &layout);
		ASSERT_EQ(layout.weightBars.size(), std::size(values));
		ASSERT_EQ(layout.markerCells.size(), std::size(seen));
		for (size_t i = 0; i < std::size(values); ++i) {
			const render::HudRect &b = layout.weightBars[i];
			int y = int(b.y + b.h / 2), x0 = int(b.x), x1 = int(b.x + b.w);
			ASSERT_TRUE(x0 >= 0 && x1 <= w && y >= 0 && y < h);
			EXPECT_LT(b.x, w / 2) << "weights are on the left";
			EXPECT_GT(b.y, h / 2) << "weights are at the bottom";
			int fill = 0, empty = 0;
			for (int x = x0; x < x1; ++x) {
				fill += near(img.at(x, y), render::HudColours::weightFill, 6);
				empty += near(img.at(x, y), render::HudColours::weightEmpty, 6);
			}
			double want = std::clamp(double(values[i]), 0.0, 1.0) * b.w;
			EXPECT_NEAR(fill, want, 1.5) << w << "x" << h << " bar " << i;
			EXPECT_NEAR(empty, b.w - want, 1.5) << w << "x" << h << " bar " << i;
		}
		for (size_t i = 0; i < std::size(seen); ++i) {
			const render::HudRect &c = layout.markerCells[i];
			const uint8_t *corner = img.at(int(c.x + 1), int(c.y + 1));
			EXPECT_TRUE(near(corner, seen[i] ? render::HudColours::markerSeen : render::HudColours::markerMissing, 6))
				<< w << "x" << h << " marker cell " << i;
		}
		// The calibration prompt's bar is 30 % filled (ImGui's progress colour).
		const render::HudRect &cb = layout.calibrationBar;
		ASSERT_GT(cb.w, 0.0f);
		int y = int(cb.y + cb.h / 2), filled = 0;
		const uint8_t progress[3] = {230, 179, 0};
		for (int x = int(cb.x); x < int(cb.x + cb.w); ++x)
			filled += near(img.at(x, y), progress, 30);
		EXPECT_NEAR(filled / double(cb.w), 0.3, 0.04) << w << "x" << h;
		if (HasFailure())
			render::writePng(img, outDir() + "/hud_failed.png");
	}
}

namespace {

// One line of HUD text read back: its ink as coverage in [0, 1] over its
// bounding box (luminance between the panel's background and the line's
// brightest pixel), so lines drawn in different colours compare.
struct TextLine {
	int x0 = 0, y0 = 0, w = 0, h = 0;
	std::vector<double> cover;
};

double luminance(const uint8_t *p) { return (p[0] + p[1] + p[2]) / 3.0; }

// The text lines of the panel in [x0, x1) x [y0, y1): panel pixels are those
// that are not the sky's colour; ink is what is 30 % of the way from the
// panel's darkest to its brightest pixel, searched 6 px inside the panel's
// box (clear of its rounded, anti-aliased corners; text sits 8 px inside).
std::vector<TextLine> textLines(const render::Image &img, int x0, int y0, int x1, int y1, const uint8_t *sky)
{
	int px0 = x1, py0 = y1, px1 = x0, py1 = y0;
	double bg = 1e9;
	for (int y = y0; y < y1; ++y)
		for (int x = x0; x < x1; ++x)
			if (std::memcmp(img.at(x, y), sky, 3) != 0) {
				px0 = std::min(px0, x), py0 = std::min(py0, y), px1 = std::max(px1, x + 1), py1 = std::max(py1, y + 1);
				bg = std::min(bg, luminance(img.at(x, y)));
			}
	px0 += 6, py0 += 6, px1 -= 6, py1 -= 6;
	double brightest = bg;
	for (int y = py0; y < py1; ++y)
		for (int x = px0; x < px1; ++x)
			brightest = std::max(brightest, luminance(img.at(x, y)));
	auto ink = [&](int x, int y) { return luminance(img.at(x, y)) > bg + 0.3 * (brightest - bg); };
	std::vector<TextLine> lines;
	for (int y = py0; y < py1;) {
		auto rowHasInk = [&](int yy) {
			for (int x = px0; x < px1; ++x)
				if (ink(x, yy))
					return true;
			return false;
		};
		if (!rowHasInk(y)) {
			++y;
			continue;
		}
		int ya = y;
		while (y < py1 && rowHasInk(y))
			++y;
		// The line's box: rows with ink, columns with ink (one row above and
		// below for the anti-aliasing).
		TextLine t;
		t.y0 = ya - 1;
		t.h = y - ya + 2;
		int xa = px1, xb = px0;
		double top = 0.0;
		for (int yy = ya; yy < y; ++yy)
			for (int x = px0; x < px1; ++x)
				if (ink(x, yy)) {
					xa = std::min(xa, x), xb = std::max(xb, x + 1);
					top = std::max(top, luminance(img.at(x, yy)));
				}
		t.x0 = xa - 1;
		t.w = xb - xa + 2;
		for (int yy = t.y0; yy < t.y0 + t.h; ++yy)
			for (int x = t.x0; x < t.x0 + t.w; ++x)
				t.cover.push_back(std::clamp((luminance(img.at(x, yy)) - bg) / (top - bg), 0.0, 1.0));
		lines.push_back(t);
	}
	return lines;
}

// Same glyphs: same box size and coverage within 0.12 everywhere.
bool sameText(const TextLine &a, const TextLine &b)
{
	if (a.w != b.w || a.h != b.h)
		return false;
	for (size_t i = 0; i < a.cover.size(); ++i)
		if (std::abs(a.cover[i] - b.cover[i]) > 0.12)
			return false;
	return true;
}

} // namespace

TEST(RenderHud, TextShowsTheValuesItWasGiven)
{
	// Legend: the HUD's box and avatar panels over a plain sky (camera
	// looking up, nothing else drawn), read back line by line, against the
	// same strings drawn as notes (another panel, colour and background) in
	// a second picture: each value's line must match its expected string,
	// and a string with one digit changed must match nothing.
	const int w = 1280, h = 720;
	HEADLESS_OR_SKIP(r, w, h);
	render::Frame f;
	f.avatar = pose(0.0, -30.0, 0.0, 1.7, 1.2, 0.0, 0.0); // behind the camera
	f.camera.eye = Vec3(0.0, 1.6, -3.0);
	f.camera.target = Vec3(0.0, 12.0, 20.0);
	f.camera.fovYDeg = 50.0;
	render::BoxStatus box;
	box.connected = true;
	box.fps = 97.0;
	box.drops = 14;
	box.latencyP50Ms = 0.86;
	box.latencyP99Ms = 2.34;
	f.hud.box = box;
	f.hud.walkState = "left_leg_up";
	f.hud.walkSpeed = 1.37;
	f.hud.reactionPhase = "hit";
	f.hud.reactionClip = "push_back_small";
	render::Image img = r->render(f);
	uint8_t sky[3];
	std::memcpy(sky, img.at(w / 2, h / 2), 3);

	const std::vector<std::string> expected = {"97 fps   14 dropped", "latency 0.9 ms (p99 2.3)",
						   "walk      left_leg_up   1.37 m/s", "reaction  hit",
						   "clip      push_back_small"};
	const std::vector<std::string> wrong = {"97 fps   15 dropped", "walk      left_leg_up   1.38 m/s"};
	render::Frame g = f;
	g.hud.box.reset();
	g.hud.walkState.clear();
	g.hud.notes = expected;
	g.hud.notes.insert(g.hud.notes.end(), wrong.begin(), wrong.end());
	render::Image notesImg = r->render(g);
	std::vector<TextLine> templates = textLines(notesImg, w / 2, h / 2, w, h, sky);
	ASSERT_EQ(templates.size(), expected.size() + wrong.size()) << "note lines found";

	std::vector<TextLine> shown = textLines(img, 0, 0, w / 2, h / 2, sky); // box panel
	std::vector<TextLine> avatar = textLines(img, w / 2, 0, w, h / 2, sky);
	shown.insert(shown.end(), avatar.begin(), avatar.end());
	ASSERT_EQ(shown.size(), 7u) << "box panel (3 lines, no cameras) and avatar panel (4 lines)";
	auto found = [&](const TextLine &t) {
		for (const TextLine &l : shown)
			if (sameText(l, t))
				return true;
		return false;
	};
	for (size_t i = 0; i < expected.size(); ++i)
		EXPECT_TRUE(found(templates[i])) << "'" << expected[i] << "' is not on the HUD";
	for (size_t i = 0; i < wrong.size(); ++i)
		EXPECT_FALSE(found(templates[expected.size() + i])) << "'" << wrong[i] << "' matched a HUD line";
	if (HasFailure()) {
		render::writePng(img, outDir() + "/hud_text_failed.png");
		render::writePng(notesImg, outDir() + "/hud_text_notes.png");
	}
}

TEST(RenderHud, PanelsComeAndGoWithTheirData)
{
	const int w = 640, h = 360;
	HEADLESS_OR_SKIP(r, w, h);
	render::Frame f;
	f.avatar = pose(0.0, 0.0, 0.0, 1.7, 1.2, 0.0, 0.0);
	f.camera = fixedCamera();
	render::HudLayout layout;
	render::Image bare = r->render(f, &layout);
	EXPECT_TRUE(layout.weightBars.empty());
	EXPECT_TRUE(layout.markerCells.empty());
	EXPECT_EQ(layout.calibrationBar.w, 0.0f);
	// The HUD off draws no panel at all: top-left pixels are the sky's.
	f.view.hud = false;
	render::Image none = r->render(f);
	f.view.hud = true;
	f.hud.box = render::BoxStatus{};
	render::Image box = r->render(f);
	auto diff = [&](const render::Image &a, const render::Image &b, int x0, int y0, int x1, int y1) {
		int n = 0;
		for (int y = y0; y < y1; ++y)
			for (int x = x0; x < x1; ++x)
				n += std::memcmp(a.at(x, y), b.at(x, y), 3) != 0;
		return n;
	};
	EXPECT_EQ(diff(bare, none, 0, 0, 120, 60), 0) << "no box data, no box panel";
	EXPECT_GT(diff(box, none, 0, 0, 120, 60), 500) << "the box panel";
	EXPECT_GT(diff(bare, none, w - 150, 0, w, 60), 500) << "the avatar-state panel";
}

TEST(RenderOutput, PngRoundTripAndErrors)
{
	render::Image img(7, 5);
	for (size_t i = 0; i < img.rgba.size(); ++i)
		img.rgba[i] = uint8_t(i % 4 == 3 ? 255 : (i * 37) & 0xff);
	// A folder of its own: other test processes write into outDir() at the
	// same time, and this test checks that no temporary file is left.
	std::string dir = outDir() + "/png_" + std::to_string(::getpid());
	std::filesystem::create_directories(dir);
	std::string p = dir + "/roundtrip.png";
	render::writePng(img, p);
	render::Image back = render::readPng(p);
	EXPECT_EQ(back.width, 7);
	EXPECT_EQ(back.height, 5);
	EXPECT_EQ(back.rgba, img.rgba);
	EXPECT_THROW(render::writePng(img, dir + "/no/such/dir/x.png"), render::RenderError);
	EXPECT_THROW(render::readPng(dir + "/missing.png"), render::RenderError);
	std::ofstream(dir + "/not.png") << "hello";
	try {
		render::readPng(dir + "/not.png");
		ADD_FAILURE() << "read a text file as PNG";
	} catch (const render::RenderError &e) {
		EXPECT_NE(std::string(e.what()).find("not a PNG"), std::string::npos) << e.what();
	}
	// No temporary file left behind by the failed or the good writes.
	for (const auto &e : std::filesystem::directory_iterator(dir))
		EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
	std::filesystem::remove_all(dir);
	render::Image sheet = render::contactSheet({img, img, img}, 2, 14);
	EXPECT_EQ(sheet.width, 28);
	EXPECT_EQ(sheet.height, 20);
}

TEST(RenderOutput, VideoThroughFfmpeg)
{
	if (std::system("ffmpeg -version >/dev/null 2>&1") != 0)
		GTEST_SKIP() << "ffmpeg is not installed";
	const int w = 160, h = 90;
	HEADLESS_OR_SKIP(r, w, h);
	std::string path = outDir() + "/clip.mp4";
	std::filesystem::remove(path);
	{
		render::VideoWriter v(path, w, h, 25.0);
		render::Frame f = goldenFrame(w, h);
		for (int i = 0; i < 10; ++i) {
			f.avatar = pose(0.0, 0.1 * i, 0.15, 1.72, 1.1, 0.1 * i, 0.0);
			v.write(r->render(f));
		}
		EXPECT_THROW(v.write(render::Image(w + 2, h)), render::RenderError);
		v.finish();
		EXPECT_EQ(v.frames(), 10);
	}
	ASSERT_TRUE(std::filesystem::exists(path));
	EXPECT_GT(std::filesystem::file_size(path), 1000u);
	// Abandoned without finish(): nothing under the output name.
	std::string dropped = outDir() + "/dropped.mp4";
	std::filesystem::remove(dropped);
	{
		render::VideoWriter v(dropped, w, h, 25.0);
		v.write(render::Image(w, h));
	}
	EXPECT_FALSE(std::filesystem::exists(dropped));
	EXPECT_THROW(render::VideoWriter(outDir() + "/x.avi", w, h, 25.0), render::RenderError);
	EXPECT_THROW(render::VideoWriter(outDir() + "/x.mp4", 161, 90, 25.0), render::RenderError);
	EXPECT_THROW(render::VideoWriter(outDir() + "/x.mp4", w, h, 25.0, "/nonexistent/ffmpeg"), render::RenderError);
}

TEST(RenderContext, SeveralHeadlessRenderersShareAThread)
{
	// Interleaved use and destruction: each renderer draws with its own
	// context (and its objects), and ending one leaves the other working
	// (EGL's display is shared between them).
	std::string why;
	if (!headless(160, 90, &why))
		GTEST_SKIP() << "no headless OpenGL 3.3 core context through EGL: " << why;
	render::Frame f = goldenFrame(160, 90);
	auto a = std::make_unique<render::HeadlessRenderer>(160, 90);
	render::Image first = a->render(f);
	{
		render::HeadlessRenderer b(200, 100);
		render::Image other = b.render(goldenFrame(200, 100));
		EXPECT_EQ(other.width, 200);
		EXPECT_EQ(a->render(f).rgba, first.rgba);
		EXPECT_EQ(b.render(goldenFrame(200, 100)).rgba, other.rgba);
	}
	EXPECT_EQ(a->render(f).rgba, first.rgba);
}

TEST(RenderOverlays, EachToggleDrawsItsOverlayWhereItBelongs)
{
	// Legend: one overlay switched on at a time against the picture with
	// all off (HUD off). The pixels that change must exist and lie near what
	// the overlay shows: marker spheres and labels, the balance shapes, the
	// contacts, or the tinted body part.
	const int w = 320, h = 240;
	HEADLESS_OR_SKIP(r, w, h);
	render::Frame f;
	f.avatar = pose(0.0, 0.0, 0.0, 1.72, 1.2, 0.4, 0.0);
	f.camera = fixedCamera();
	f.view.hud = false;
	const model::Pose &p = f.avatar.pose;
	f.markers = {{"lhand", p.position[model::kLHand], true, true}, {"head_a", p.position[model::kHead] + Vec3(0, 0.2, 0), true, true},
		     {"rfoot", p.position[model::kRToe] + Vec3(0.05, 0.0, 0.0), false, true}};
	f.overlays.com = model::centreOfMass(f.avatar.skeleton, p);
	f.overlays.xcom = Vec3(0.05, 0.0, 0.25);
	f.overlays.supportPolygon = {{-0.2, 0, -0.1}, {0.2, 0, -0.1}, {0.2, 0, 0.2}, {-0.2, 0, 0.2}};
	f.overlays.contacts = {{Vec3(0.3, 0.0, 0.4), Vec3(0, 1, 0), 600.0}};
	f.overlays.weights = {{"right arm", 1.0f, {model::kRUpperArm, model::kRForearm}}};
	render::Image base = r->render(f);

	auto changed = [&](const render::Image &img, auto near) {
		int n = 0, stray = 0;
		for (int y = 0; y < h; ++y)
			for (int x = 0; x < w; ++x)
				if (std::memcmp(img.at(x, y), base.at(x, y), 3) != 0) {
					++n;
					stray += near(glm::dvec2(x, y)) ? 0 : 1;
				}
		return std::pair{n, stray};
	};
	auto nearPoints = [&](std::vector<Vec3> pts, double radius) {
		std::vector<glm::dvec2> px;
		for (const Vec3 &q : pts)
			if (auto pp = render::projectToPixel(f.camera, w, h, q))
				px.push_back(*pp);
		return [px, radius](glm::dvec2 q) {
			for (const glm::dvec2 &c : px)
				if (glm::length(q - c) < radius)
					return true;
			return false;
		};
	};

	render::Frame g = f;
	g.view.markers = true;
	render::writePng(r->render(g), outDir() + "/overlay_markers.png");
	std::vector<Vec3> mk;
	for (const render::Marker &m : f.markers)
		mk.push_back(m.p);
	// A marker's sphere, and its label from 6 px to its right (at most
	// 60 px long, one line of text high).
	std::vector<glm::dvec2> mpx;
	for (const Vec3 &q : mk)
		mpx.push_back(*render::projectToPixel(f.camera, w, h, q));
	auto nearMarker = [&](glm::dvec2 q) {
		for (const glm::dvec2 &m : mpx)
			if (q.x > m.x - 8 && q.x < m.x + 66 && q.y > m.y - 14 && q.y < m.y + 10)
				return true;
		return false;
	};
	auto [n, stray] = changed(r->render(g), nearMarker);
	EXPECT_GT(n, 30) << "markers";
	EXPECT_EQ(stray, 0) << "markers";

	g = f;
	g.view.balance = true;
	std::vector<Vec3> bal = f.overlays.supportPolygon;
	bal.push_back(*f.overlays.com);
	bal.push_back(*f.overlays.xcom);
	for (double t = 0.0; t <= 1.0; t += 0.05) { // the plumb line and the polygon's edges
		bal.push_back(Vec3(f.overlays.com->x, f.overlays.com->y * t, f.overlays.com->z));
		for (size_t i = 0; i < 4; ++i)
			bal.push_back(glm::mix(f.overlays.supportPolygon[i], f.overlays.supportPolygon[(i + 1) % 4], t));
	}
	std::tie(n, stray) = changed(r->render(g), nearPoints(bal, 8.0));
	EXPECT_GT(n, 100) << "balance";
	EXPECT_EQ(stray, 0) << "balance";

	g = f;
	g.view.contacts = true;
	Vec3 c = f.overlays.contacts[0].p;
	std::tie(n, stray) = changed(r->render(g), nearPoints({c, c + Vec3(0, 0.2, 0), c + Vec3(0, 0.4, 0)}, 8.0));
	EXPECT_GT(n, 20) << "contacts";
	EXPECT_EQ(stray, 0) << "contacts";

	g = f;
	g.view.weights = true;
	auto arm = projectCapsules(f.avatar, f.camera, w, h);
	std::vector<Projected> tinted = {arm[model::kRUpperArm], arm[model::kRForearm]};
	std::tie(n, stray) = changed(r->render(g), [&](glm::dvec2 q) { return outlineDistance(q, tinted) < 2.0; });
	EXPECT_GT(n, 50) << "weights";
	EXPECT_EQ(stray, 0) << "weights";
}

TEST(RenderGeometry, CapsuleLevelFollowsTheSizeOnScreen)
{
	// Pure: no GL. A 5 cm capsule seen from 0.5 m to 20 m in a 720-line,
	// 50-degree picture: the level never gets coarser as it comes nearer, and
	// every level's outline strays under 0.5 px at the largest radius it is
	// used for (the finest level takes what is left).
	render::CameraView cam = fixedCamera();
	Vec3 fwd = glm::normalize(cam.target - cam.eye);
	const double focal = 360.0 / std::tan(cam.fovYDeg * kPi / 360.0);
	int last = render::kCapsuleLevelCount - 1;
	for (double d = 0.5; d <= 20.0; d *= 1.1) {
		Vec3 c = cam.eye + fwd * d;
		render::CapsuleInstance k{};
		for (int i = 0; i < 3; ++i)
			k.a[i] = float(c[i]), k.b[i] = float(c[i] + (i == 1 ? 0.3 : 0.0));
		k.radius = 0.05f;
		int level = render::capsuleLevel(k, cam, 720);
		EXPECT_LE(level, last) << d << " m";
		last = level;
		double pixels = 0.05 * focal / d;
		const render::CapsuleLevel &l = render::kCapsuleLevels[level];
		if (level + 1 < render::kCapsuleLevelCount) {
			EXPECT_LT(pixels * (1.0 - std::cos(kPi / l.slices)), 0.5) << d << " m";
		}
	}
	EXPECT_EQ(last, 0) << "20 m away: the coarsest level";
	// Behind the eye (or at it): the finest.
	render::CapsuleInstance behind{};
	for (int i = 0; i < 3; ++i)
		behind.a[i] = behind.b[i] = float(cam.eye[i] - fwd[i]);
	behind.radius = 0.05f;
	EXPECT_EQ(render::capsuleLevel(behind, cam, 720), render::kCapsuleLevelCount - 1);
}
