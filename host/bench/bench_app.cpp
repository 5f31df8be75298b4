// doppel-host's per-frame costs (host/src/app): what the step thread does
// for each 100 Hz marker frame (solve it, one controller step of the avatar
// and the opponent, the log line), building the render frame for a
// picture, and a headless picture at 1280x720 and 1920x1080 (draw + read
// back, as --screenshot/--video do). Marker frames and the motion library
// are made before timing starts.
#include <benchmark/benchmark.h>

#include "app/session.hpp"
#include "control/library_files.hpp"
#include "fake/marker_synth.hpp"
#include "fake/scripted_performer.hpp"
#include "io/marker_set_file.hpp"
#include "render/follow_camera.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"

using namespace doppel;

namespace {

const std::string kData = DOPPEL_DATA_DIR;

struct Fixture {
	solve::MarkerSet set;
	control::MotionClip boxing;
	std::vector<solve::MarkerFrame> frames; // 20 s of punches, 100 Hz
};

Fixture &fixture()
{
	static Fixture *f = [] {
		auto *x = new Fixture;
		x->set = io::loadMarkerSet(kData + "/markersets/booth13.json");
		x->boxing = control::loadMappedClip(kData + "/motions/cmu/13_18.bvh", kData + "/jointmaps/cmu.json");
		fake::ScriptedPerformer perf(fake::Script::kPunches, {});
		fake::MarkerSynth synth(x->set, {});
		for (int i = 0; i < 2000; ++i)
			x->frames.push_back(synth.frame(model::forwardKinematics(perf.skeleton(), perf.posture(i * 0.01)), i,
							i * 0.01));
		return x;
	}();
	return *f;
}

std::unique_ptr<app::HostSession> calibratedSession()
{
	Fixture &f = fixture();
	app::SessionLibrary lib;
	lib.opponentClip = std::make_unique<control::MotionClip>(f.boxing);
	app::SessionConfig cfg;
	cfg.opponentSide = 0.5;
	auto s = std::make_unique<app::HostSession>(f.set, cfg, std::move(lib));
	for (int i = 0; i <= 201; ++i)
		s->pushFrame(f.frames[size_t(i)]);
	s->advance(f.frames[201].t);
	return s;
}

// One marker frame through the step thread: solve, step, log line. The
// take repeats (its times shifted on) when it runs out.
void BM_AppFrame(benchmark::State &state)
{
	Fixture &f = fixture();
	auto s = calibratedSession();
	size_t i = 202;
	double shift = 0.0;
	size_t bytes = 0;
	for (auto _ : state) {
		if (i == f.frames.size()) {
			i = 0;
			shift += f.frames.back().t + 0.01;
		}
		solve::MarkerFrame m = f.frames[i++];
		m.t += shift;
		s->pushFrame(m);
		s->advance(m.t);
		bytes += s->logLine().size();
	}
	benchmark::DoNotOptimize(bytes);
}
BENCHMARK(BM_AppFrame);

// The picture's content: HostSession::frame().
void BM_AppRenderFrame(benchmark::State &state)
{
	auto s = calibratedSession();
	for (auto _ : state) {
		render::Frame fr = s->frame();
		benchmark::DoNotOptimize(fr.avatar.pose.position[0]);
	}
}
BENCHMARK(BM_AppRenderFrame);

// A headless picture as doppel-host makes one: frame(), the follow camera,
// draw, read back.
void BM_AppPicture(benchmark::State &state)
{
	const int w = int(state.range(0)), h = int(state.range(1));
	std::unique_ptr<render::HeadlessRenderer> r;
	try {
		r = std::make_unique<render::HeadlessRenderer>(w, h);
	} catch (const render::RenderError &e) {
		state.SkipWithError(e.what());
		return;
	}
	auto s = calibratedSession();
	render::FollowCamera cam;
	cam.setAspect(double(w) / h);
	render::Image img;
	for (auto _ : state) {
		render::Frame fr = s->frame();
		fr.camera = cam.update(render::subjectOf(fr.avatar, fr.opponent ? &*fr.opponent : nullptr), 1.0 / 30.0);
		r->render(fr, img);
	}
	state.SetLabel(r->description());
}
BENCHMARK(BM_AppPicture)->Args({1280, 720})->Args({1920, 1080})->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();
