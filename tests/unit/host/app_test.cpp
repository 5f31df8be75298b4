// host/src/app: the bounded hand-off, the fixed-step clock, the keyboard
// map, the box panel and HostSession (calibration, stepping, actions,
// render frames), and headless screenshots of the session through the
// renderer and of the doppel-host binary.
#include <gtest/gtest.h>

#include <GLFW/glfw3.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "app/box_monitor.hpp"
#include "app/fixed_step.hpp"
#include "app/handoff.hpp"
#include "app/keys.hpp"
#include "app/log_line.hpp"
#include "app/session.hpp"
#include "control/library_files.hpp"
#include "fake/marker_synth.hpp"
#include "fake/scripted_performer.hpp"
#include "io/marker_set_file.hpp"
#include "render/camera_math.hpp"
#include "render/follow_camera.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"

#ifndef DOPPEL_DATA_DIR
#define DOPPEL_DATA_DIR "data"
#endif

using namespace doppel;

namespace {

std::string data(const std::string &rel) { return std::string(DOPPEL_DATA_DIR) + "/" + rel; }

const solve::MarkerSet &markerSet()
{
	static const solve::MarkerSet s = io::loadMarkerSet(data("markersets/booth13.json"));
	return s;
}

// Marker frames of a scripted performer (a body other than the prior's:
// 1.82 m), 100 Hz, 1 mm noise.
std::vector<solve::MarkerFrame> performerFrames(fake::Script script, double seconds, uint64_t seed = 7)
{
	fake::ScriptOptions so;
	so.body.stature = 1.82;
	fake::ScriptedPerformer perf(script, so);
	fake::SynthOptions syn;
	syn.noiseMm = 1.0;
	syn.seed = seed;
	fake::MarkerSynth synth(solve::placedOnBody(markerSet(), perf.skeleton()), syn); // the cap on this head
	std::vector<solve::MarkerFrame> out;
	for (int i = 0; i < int(seconds * 100); ++i)
		out.push_back(synth.frame(model::forwardKinematics(perf.skeleton(), perf.posture(i / 100.0)), i, i / 100.0));
	return out;
}

// The opponent's boxing clip, loaded once.
const control::MotionClip &boxing()
{
	static const control::MotionClip c =
		control::loadMappedClip(data("motions/cmu/13_18.bvh"), data("jointmaps/cmu.json"));
	return c;
}

app::SessionLibrary library(bool opponent)
{
	app::SessionLibrary lib;
	if (opponent)
		lib.opponentClip = std::make_unique<control::MotionClip>(boxing());
	return lib;
}

} // namespace

// --- hand-off -------------------------------------------------------------

TEST(AppHandoff, FullQueueDropsTheOldestAndCountsIt)
{
	app::BoundedQueue<int> q(3);
	for (int i = 1; i <= 5; ++i)
		q.push(i);
	EXPECT_EQ(q.pushed(), 5u);
	EXPECT_EQ(q.dropped(), 2u);
	std::vector<int> got = q.drain();
	EXPECT_EQ(got, (std::vector<int>{3, 4, 5}));
	EXPECT_FALSE(q.tryPop());
}

TEST(AppHandoff, CapacityOneIsALatestValueMailbox)
{
	app::BoundedQueue<std::string> box(1);
	EXPECT_TRUE(box.push("a"));
	EXPECT_FALSE(box.push("b")); // "a" was never taken: dropped
	EXPECT_FALSE(box.push("c"));
	EXPECT_EQ(box.dropped(), 2u);
	EXPECT_EQ(*box.tryPop(), "c");
	EXPECT_THROW(app::BoundedQueue<int>(0), std::invalid_argument);
}

TEST(AppHandoff, ASlowConsumerNeverStallsTheProducer)
{
	// The producer pushes 20000 items while the consumer takes one every
	// millisecond: the producer finishes long before the consumer could
	// have taken them all, and every item is either taken, queued or
	// counted as dropped.
	app::BoundedQueue<int> q(16);
	std::atomic<bool> done{false};
	std::atomic<int> taken{0};
	std::thread consumer([&] {
		while (!done || q.size()) {
			if (q.popFor(std::chrono::milliseconds(5)))
				++taken;
			std::this_thread::sleep_for(std::chrono::milliseconds(1));
		}
	});
	const auto t0 = std::chrono::steady_clock::now();
	for (int i = 0; i < 20000; ++i)
		q.push(i);
	const double producerSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
	done = true;
	consumer.join();
	EXPECT_LT(producerSeconds, 5.0);
	EXPECT_GT(q.dropped(), 0u);
	EXPECT_EQ(uint64_t(taken) + q.dropped() + q.size(), 20000u);
}

TEST(AppHandoff, CloseWakesAWaitingConsumer)
{
	app::BoundedQueue<int> q(4);
	std::thread t([&] {
		std::this_thread::sleep_for(std::chrono::milliseconds(20));
		q.close();
	});
	const auto t0 = std::chrono::steady_clock::now();
	EXPECT_FALSE(q.popFor(std::chrono::seconds(10)));
	EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
	t.join();
	q.push(1); // ignored after close
	EXPECT_EQ(q.size(), 0u);
}

// --- fixed step -----------------------------------------------------------

TEST(AppFixedStep, TicksOnScheduleCatchesUpBoundedAndCountsSkips)
{
	const int64_t ms = 1000000;
	app::FixedStepClock c(10 * ms, 100 * ms, 4);
	struct Case {
		const char *legend;
		int64_t now;
		int want;
		uint64_t skipped;
		int64_t next;
	};
	const Case cases[] = {
		{"before the first tick", 99 * ms, 0, 0, 100 * ms},
		{"the first tick", 100 * ms, 1, 0, 110 * ms},
		{"3 ms late: one tick", 113 * ms, 1, 0, 120 * ms},
		{"35 ms late: 4 ticks", 155 * ms, 4, 0, 160 * ms},
		{"a 100 ms stall (10 due): 4 run, 6 skipped", 259 * ms, 4, 6, 260 * ms},
		{"on time again", 260 * ms, 1, 6, 270 * ms},
	};
	for (const Case &k : cases) {
		EXPECT_EQ(c.due(k.now), k.want) << k.legend;
		EXPECT_EQ(c.skipped(), k.skipped) << k.legend;
		EXPECT_EQ(c.nextNs(), k.next) << k.legend;
	}
	EXPECT_EQ(c.ticks(), 11u);
	EXPECT_THROW(app::FixedStepClock(0, 0), std::invalid_argument);
}

// --- keyboard ---------------------------------------------------------------

TEST(AppKeys, KeysMapToActions)
{
	struct Case {
		int key, mods;
		app::Action want;
	};
	const Case cases[] = {
		{GLFW_KEY_Q, 0, app::Action::kQuit},
		{GLFW_KEY_ESCAPE, 0, app::Action::kQuit},
		{GLFW_KEY_V, 0, app::Action::kToggleView},
		{GLFW_KEY_M, 0, app::Action::kToggleMarkers},
		{GLFW_KEY_B, 0, app::Action::kToggleBalance},
		{GLFW_KEY_C, 0, app::Action::kToggleContacts},
		{GLFW_KEY_W, 0, app::Action::kToggleWeights},
		{GLFW_KEY_H, 0, app::Action::kToggleHud},
		{GLFW_KEY_T, 0, app::Action::kTestHit},
		{GLFW_KEY_T, GLFW_MOD_SHIFT, app::Action::kBigHit},
		{GLFW_KEY_R, 0, app::Action::kReset},
		{GLFW_KEY_LEFT, 0, app::Action::kOpponentLeft},
		{GLFW_KEY_RIGHT, 0, app::Action::kOpponentRight},
		{GLFW_KEY_UP, 0, app::Action::kOpponentCloser},
		{GLFW_KEY_DOWN, 0, app::Action::kOpponentFarther},
		{GLFW_KEY_P, 0, app::Action::kOpponentPause},
		{GLFW_KEY_X, 0, app::Action::kNone},
		{GLFW_KEY_SPACE, 0, app::Action::kNone},
	};
	for (const Case &k : cases)
		EXPECT_EQ(app::actionForKey(k.key, k.mods), k.want) << "key " << k.key << " mods " << k.mods;
}

TEST(AppKeys, ViewActionsToggleTheViewAndCameraOnly)
{
	render::ViewOptions v;
	render::FollowCamera cam;
	EXPECT_TRUE(app::applyViewAction(app::Action::kToggleMarkers, v, cam));
	EXPECT_TRUE(v.markers);
	EXPECT_TRUE(app::applyViewAction(app::Action::kToggleHud, v, cam));
	EXPECT_FALSE(v.hud);
	EXPECT_TRUE(app::applyViewAction(app::Action::kToggleBalance, v, cam));
	EXPECT_TRUE(app::applyViewAction(app::Action::kToggleContacts, v, cam));
	EXPECT_TRUE(app::applyViewAction(app::Action::kToggleWeights, v, cam));
	EXPECT_TRUE(v.balance && v.contacts && v.weights);
	EXPECT_TRUE(app::applyViewAction(app::Action::kToggleView, v, cam));
	EXPECT_EQ(cam.mode(), render::CameraMode::FirstPerson);
	EXPECT_FALSE(app::applyViewAction(app::Action::kTestHit, v, cam));
	EXPECT_FALSE(app::isViewAction(app::Action::kReset));
	EXPECT_TRUE(app::isViewAction(app::Action::kToggleView));
	// Every binding is in --help.
	const std::string help = app::keyHelpText();
	for (const app::KeyHelp &k : app::keyBindings())
		EXPECT_NE(help.find(k.keys), std::string::npos) << k.keys;
	EXPECT_GE(app::keyHelpNotes().size(), 2u);
}

// --- box panel ----------------------------------------------------------------

TEST(AppBoxMonitor, RatesDropsAndCameraHealth)
{
	app::BoxMonitor mon(1.0);
	const int64_t s = 1000000000;
	// 2 s of 100 Hz frames; camera 2 contributes to 30 % of them in the
	// second second only, camera 1 to every frame, camera 0 to 60 %.
	for (int i = 0; i < 200; ++i) {
		app::CameraReport r;
		r.status = {uint8_t(i % 10 < 6 ? DOPPEL_CAM_CONTRIBUTED : DOPPEL_CAM_LATE), DOPPEL_CAM_CONTRIBUTED,
			    uint8_t(i >= 100 && i % 10 < 3 ? DOPPEL_CAM_CONTRIBUTED : DOPPEL_CAM_DROPPED)};
		r.blobs = {13, 12, uint8_t(i % 10 < 3 ? 9 : 0)};
		mon.frame(10 * s + i * s / 100, r);
	}
	io::ReceiverStats rx;
	rx.lost = 3;
	rx.overflow = 1;
	rx.latencyP50Ms = 1.5;
	rx.latencyP99Ms = 4.0;
	render::BoxStatus b = mon.status(12 * s, rx, 2);
	EXPECT_TRUE(b.connected);
	EXPECT_NEAR(b.fps, 100.0, 1.5);
	EXPECT_EQ(b.drops, 6u);
	EXPECT_EQ(b.latencyP99Ms, 4.0);
	ASSERT_EQ(b.cameras.size(), 3u);
	EXPECT_TRUE(b.cameras[0].ok);
	EXPECT_NEAR(b.cameras[0].fps, 60.0, 2.0);
	EXPECT_TRUE(b.cameras[1].ok);
	EXPECT_FALSE(b.cameras[2].ok);
	EXPECT_NEAR(b.cameras[2].fps, 30.0, 2.0);
	EXPECT_EQ(b.cameras[1].blobs, 12);
	// Two seconds of silence: not connected, no rate.
	b = mon.status(14 * s, rx, 0);
	EXPECT_FALSE(b.connected);
	EXPECT_EQ(b.fps, 0.0);
}

// --- the session ----------------------------------------------------------------

TEST(AppSession, CalibratesOnTheWindowThenStepsAtTheFixedRate)
{
	app::SessionConfig cfg;
	app::HostSession s(markerSet(), cfg, library(false));
	const auto frames = performerFrames(fake::Script::kIdle, 4.0);
	for (size_t i = 0; i <= 200; ++i) { // t = 0 .. 2.00 s: the window
		s.pushFrame(frames[i]);
		ASSERT_FALSE(s.calibrated()) << i;
		const render::Frame f = s.frame();
		ASSERT_TRUE(f.hud.calibrationPrompt) << i;
		EXPECT_EQ(*f.hud.calibrationPrompt, "Stand still, arms relaxed");
		EXPECT_NEAR(f.hud.calibrationProgress, frames[i].t / 2.0, 1e-6);
	}
	EXPECT_EQ(s.advance(10.0), 0); // nothing to step before calibration
	s.pushFrame(frames[201]);
	ASSERT_TRUE(s.calibrated());
	ASSERT_TRUE(s.started());
	EXPECT_NEAR(s.calibrationReport().stature, 1.82, 0.05);
	EXPECT_FALSE(s.frame().hud.calibrationPrompt);
	EXPECT_DOUBLE_EQ(s.time(), 0.0);
	// The controller runs from the first frame at 100 Hz, up to any time.
	EXPECT_EQ(s.advance(1.0), 100);
	EXPECT_NEAR(s.time(), 1.0, 1e-9);
	EXPECT_NEAR(s.dt(), 0.01, 1e-12);
	EXPECT_EQ(s.advance(1.0), 0);
	EXPECT_EQ(s.advance(1.255), 25);
	// Frames older than the newest are counted and ignored.
	s.pushFrame(frames[10]);
	EXPECT_EQ(s.framesOutOfOrder(), 1u);
	ASSERT_EQ(s.events().size(), 1u);
	EXPECT_EQ(s.events()[0].kind, "calibrated");
}

TEST(AppSession, LogMatchesTheBatchPipeline)
{
	// The session, fed frame by frame, against what doppel-host did before
	// it existed: solve::solveSequence over the whole take, then the
	// controller stepping over the solved span.
	const auto frames = performerFrames(fake::Script::kPunches, 4.0, 11);
	const std::vector<control::Impact> hits = {{2.5, model::kChest, {0.0, 0.0, -1.0}, 45.0}};
	app::SessionConfig cfg;
	app::HostSession s(markerSet(), cfg, library(false), hits);
	for (const auto &f : frames)
		s.pushFrame(f);
	s.finishInput();
	ASSERT_TRUE(s.started());

	solve::PerformerModel pm;
	const auto res = solve::solveSequence(frames, markerSet(), cfg.sequence, nullptr, &pm);
	control::MotionLibrary lib;
	control::AvatarController ref(pm.skeleton, lib, cfg.controller);
	control::InputBuffer buf;
	std::vector<size_t> valid;
	for (size_t i = 0; i < frames.size(); ++i)
		if (res[i].valid)
			valid.push_back(i);
	size_t next = 0;
	auto feed = [&](double until) {
		while (next < valid.size() && frames[valid[next]].t <= until + 1e-9) {
			buf.push(frames[valid[next]].t, res[valid[next]].posture);
			++next;
		}
	};
	const double t0 = frames[valid.front()].t, t1 = frames[valid.back()].t;
	feed(t0);
	ref.reset(t0, buf.sample(t0));
	const long steps = std::lround(std::floor((t1 - t0) / ref.dt() + 1e-9));
	size_t nextHit = 0;
	int applied = 0;
	for (long i = 0; i < steps; ++i) {
		const double t = ref.nextTime();
		while (nextHit < hits.size() && hits[nextHit].t <= t + 1e-9) {
			ref.impact(hits[nextHit++]);
			++applied;
		}
		feed(t);
		const auto &want = ref.step(buf.sample(t), &res[valid[next - 1]].confidence);
		s.step();
		ASSERT_EQ(s.logLine(), app::logLine(want, lib, nullptr, applied)) << "step " << i;
	}
	EXPECT_EQ(s.impactsApplied(), 1);
}

TEST(AppSession, KeyActionsHitResetAndShoveTheOpponent)
{
	app::SessionConfig cfg;
	app::HostSession s(markerSet(), cfg, library(true));
	for (const auto &f : performerFrames(fake::Script::kIdle, 3.0))
		s.pushFrame(f);
	ASSERT_TRUE(s.started());
	ASSERT_TRUE(s.hasOpponent());
	s.advance(0.5);
	s.apply(app::Action::kTestHit);
	s.step();
	EXPECT_EQ(s.impactsApplied(), 1);
	EXPECT_EQ(s.events().back().kind, "reaction");
	bool sawHit = false;
	for (const auto &e : s.events())
		sawHit |= e.kind == "hit" && e.detail == "chest 45.0 N s (key)";
	EXPECT_TRUE(sawHit);
	s.apply(app::Action::kBigHit);
	s.step();
	EXPECT_EQ(s.impactsApplied(), 2);

	// Shoves move the drawn and logged opponent by 0.3 m in the avatar's
	// frame (heading ~0: left = +X, closer = -Z).
	const model::Vec3 before = s.opponentPose().position[model::kPelvis];
	s.apply(app::Action::kOpponentPause); // holds its own motion still
	s.step();
	EXPECT_TRUE(s.opponentPaused());
	const model::Vec3 still = s.opponentPose().position[model::kPelvis];
	EXPECT_LT(glm::length(still - before), 0.1);
	s.apply(app::Action::kOpponentLeft);
	s.apply(app::Action::kOpponentCloser);
	s.step();
	const model::Vec3 moved = s.opponentPose().position[model::kPelvis];
	EXPECT_NEAR(glm::length(moved - still), 0.3 * std::sqrt(2.0), 0.02);
	EXPECT_GT(moved.x - still.x, 0.25);
	EXPECT_LT(moved.z - still.z, -0.25);
	const render::Frame f = s.frame();
	ASSERT_TRUE(f.opponent);
	EXPECT_NEAR(glm::length(f.opponent->pose.position[model::kPelvis] - moved), 0.0, 1e-9);
	EXPECT_NE(s.logLine().find("\"opponent\":{\"root\":"), std::string::npos);

	// Reset: the avatar back on the input, the opponent restarted.
	s.apply(app::Action::kReset);
	s.step();
	EXPECT_TRUE(std::any_of(s.events().begin(), s.events().end(), [](const auto &e) { return e.kind == "reset"; }));
	EXPECT_FALSE(s.opponentPaused());
	EXPECT_EQ(glm::length(s.opponentShove()), 0.0);
}

TEST(AppSession, FrameCarriesTheHudAndOverlayValues)
{
	app::SessionConfig cfg;
	app::HostSession s(markerSet(), cfg, library(false));
	for (const auto &f : performerFrames(fake::Script::kIdle, 3.0))
		s.pushFrame(f);
	s.setNotes({"keys"});
	render::BoxStatus box;
	box.fps = 99;
	s.setBoxStatus(box);
	s.advance(1.0);
	const render::Frame f = s.frame();
	EXPECT_EQ(f.hud.walkState, "none");
	EXPECT_EQ(f.hud.reactionPhase, "none");
	ASSERT_TRUE(f.hud.box);
	EXPECT_EQ(f.hud.box->fps, 99);
	EXPECT_EQ(f.hud.notes.front(), "keys");
	ASSERT_EQ(f.overlays.weights.size(), 5u);
	size_t segs = 0;
	for (const auto &w : f.overlays.weights) {
		EXPECT_FLOAT_EQ(w.value, 1.0f) << w.name;
		segs += w.segments.size();
	}
	EXPECT_EQ(segs, size_t(model::kSegmentCount));
	EXPECT_FALSE(f.opponent);
	ASSERT_EQ(f.markers.size(), 13u);
	// Markers are drawn where the avatar is: the pelvis cluster near its pelvis.
	for (const auto &m : f.markers) {
		EXPECT_TRUE(m.visible) << m.label;
		if (m.label.rfind("pelvis_", 0) == 0) {
			EXPECT_LT(glm::length(m.p - f.avatar.pose.position[model::kPelvis]), 0.3) << m.label;
		}
	}
	ASSERT_TRUE(f.overlays.xcom);
	EXPECT_GE(f.overlays.supportPolygon.size(), 3u);
	EXPECT_TRUE(f.overlays.xcomInside);
}

// --- screenshots ----------------------------------------------------------------

namespace {

bool avatarBlue(const uint8_t *p) { return p[2] > p[0] + 60 && p[2] > p[1] + 10; }
bool opponentRed(const uint8_t *p) { return p[0] > p[1] + 50 && p[0] > p[2] + 50; }

// Share of pixels within r of (cx, cy) that pass @test.
double share(const render::Image &img, glm::dvec2 c, int r, bool (*test)(const uint8_t *))
{
	int n = 0, hit = 0;
	for (int y = int(c.y) - r; y <= int(c.y) + r; ++y)
		for (int x = int(c.x) - r; x <= int(c.x) + r; ++x) {
			if (x < 0 || y < 0 || x >= img.width || y >= img.height)
				continue;
			++n;
			hit += test(img.at(x, y));
		}
	return n ? double(hit) / n : 0.0;
}

} // namespace

TEST(AppScreenshot, AvatarAndOpponentWhereTheCameraPutsThem)
{
	std::unique_ptr<render::HeadlessRenderer> r;
	try {
		r = std::make_unique<render::HeadlessRenderer>(640, 360);
	} catch (const render::RenderError &e) {
		GTEST_SKIP() << "no headless OpenGL 3.3 core context through EGL: " << e.what();
	}
	app::SessionConfig cfg;
	cfg.opponentSide = 0.5;
	app::HostSession s(markerSet(), cfg, library(true));
	for (const auto &f : performerFrames(fake::Script::kIdle, 4.0))
		s.pushFrame(f);
	render::FollowCamera cam;
	cam.setAspect(640.0 / 360.0);
	render::Frame f;
	s.advance(1.5, [&] {
		f = s.frame();
		f.camera = cam.update(render::subjectOf(f.avatar, &*f.opponent), s.dt());
	});
	f.view.hud = false;
	const render::Image img = r->render(f);
	if (const char *keep = std::getenv("DOPPEL_APP_TEST_PNG"))
		render::writePng(img, keep);
	// The avatar's chest and pelvis, the opponent's head: blue and red
	// around their projections; the sky above the avatar's head is neither.
	const auto chest = render::projectToPixel(f.camera, 640, 360, f.avatar.pose.position[model::kChest]);
	const auto pelvis = render::projectToPixel(f.camera, 640, 360, f.avatar.pose.position[model::kPelvis]);
	// The opponent stands behind the avatar's right shoulder: its head
	// shows above it.
	const auto opp = render::projectToPixel(f.camera, 640, 360,
						f.opponent->pose.position[model::kHead] + model::Vec3(0.0, 0.1, 0.0));
	const auto sky = render::projectToPixel(f.camera, 640, 360,
						f.avatar.pose.position[model::kHead] + model::Vec3(0.0, 0.8, 0.0));
	ASSERT_TRUE(chest && pelvis && opp && sky);
	EXPECT_GT(share(img, *chest, 4, avatarBlue), 0.8) << "avatar chest at " << chest->x << "," << chest->y;
	EXPECT_GT(share(img, *pelvis, 3, avatarBlue), 0.6) << "avatar pelvis";
	EXPECT_GT(share(img, *opp, 3, opponentRed), 0.5) << "opponent head at " << opp->x << "," << opp->y;
	EXPECT_LT(share(img, *sky, 4, avatarBlue) + share(img, *sky, 4, opponentRed), 0.05) << "sky";
	// Third person: the avatar is in the lower middle of the picture.
	EXPECT_GT(chest->x, 160);
	EXPECT_LT(chest->x, 480);
	EXPECT_GT(chest->y, 90);
}

TEST(AppScreenshot, TheDoppelHostBinaryDrawsBothCharacters)
{
#ifndef DOPPEL_HOST_BINARY
	GTEST_SKIP() << "built without the doppel-host path";
#else
	const std::string dir = testing::TempDir() + "/app_shot";
	std::filesystem::create_directories(dir);
	const std::string png = dir + "/host.png";
	std::filesystem::remove(png);
	const std::string cmd = std::string(DOPPEL_HOST_BINARY) +
				" --headless --quiet --input fake:idle --seconds 4 --no-walk --size 640x360 --frames 45"
				" --screenshot " + png + " 2>" + dir + "/err.txt";
	const int rc = std::system(cmd.c_str());
	if (rc != 0) {
		std::string err;
		if (FILE *e = std::fopen((dir + "/err.txt").c_str(), "r")) {
			char b[512];
			while (std::fgets(b, sizeof b, e))
				err += b;
			std::fclose(e);
		}
		if (err.find("EGL") != std::string::npos || err.find("OpenGL") != std::string::npos)
			GTEST_SKIP() << "no headless GL: " << err;
		FAIL() << cmd << " exited " << rc << ": " << err;
	}
	const render::Image img = render::readPng(png);
	ASSERT_EQ(img.width, 640);
	ASSERT_EQ(img.height, 360);
	// Both characters are on screen, in the middle band (below the HUD's
	// top panels, above its bottom ones), the avatar a sizeable figure.
	long blue = 0, red = 0;
	for (int y = 80; y < 300; ++y)
		for (int x = 120; x < 520; ++x) {
			blue += avatarBlue(img.at(x, y));
			red += opponentRed(img.at(x, y));
		}
	EXPECT_GT(blue, 3000) << "avatar pixels";
	EXPECT_GT(red, 800) << "opponent pixels";
#endif
}

TEST(AppScreenshot, CalibrationPromptAndMarkerStripOnScreen)
{
	std::unique_ptr<render::HeadlessRenderer> r;
	try {
		r = std::make_unique<render::HeadlessRenderer>(640, 360);
	} catch (const render::RenderError &e) {
		GTEST_SKIP() << "no headless OpenGL 3.3 core context through EGL: " << e.what();
	}
	app::SessionConfig cfg;
	app::HostSession s(markerSet(), cfg, library(false));
	auto frames = performerFrames(fake::Script::kIdle, 1.0);
	// lfoot hidden in the last frame: its cell must turn red.
	const int lfoot = *markerSet().findLabel("lfoot");
	auto &last = frames.back().markers;
	last.erase(std::remove_if(last.begin(), last.end(), [&](const auto &m) { return m.marker == lfoot; }), last.end());
	for (const auto &f : frames)
		s.pushFrame(f);
	ASSERT_FALSE(s.calibrated());
	render::Frame f = s.frame();
	render::FollowCamera cam;
	cam.setAspect(640.0 / 360.0);
	f.camera = cam.update(render::subjectOf(f.avatar, nullptr), 0.0);
	render::HudLayout layout;
	const render::Image img = r->render(f, &layout);
	// Half the 2 s window has come: the bar is about half filled.
	ASSERT_GT(layout.calibrationBar.w, 10.0f);
	const auto &bar = layout.calibrationBar;
	// The filled quarter and the empty one differ clearly; the two filled
	// points (10 % and 40 %) look alike.
	auto px = [&](float u) { return img.at(int(bar.x + u * bar.w), int(bar.y + bar.h / 2)); };
	auto diff = [](const uint8_t *a, const uint8_t *b) {
		return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
	};
	EXPECT_GT(diff(px(0.25f), px(0.75f)), 90);
	EXPECT_LT(diff(px(0.10f), px(0.40f)), 30);
	ASSERT_EQ(layout.markerCells.size(), 13u);
	for (size_t k = 0; k < 13; ++k) {
		const auto &c = layout.markerCells[k];
		const uint8_t *p = img.at(int(c.x + 2), int(c.y + 2)); // a corner: the label is in the middle
		const bool red = p[0] > 150 && p[1] < 100, green = p[1] > 150 && p[0] < 100;
		if (int(k) == lfoot)
			EXPECT_TRUE(red) << f.markers[k].label;
		else
			EXPECT_TRUE(green) << f.markers[k].label;
	}
}
