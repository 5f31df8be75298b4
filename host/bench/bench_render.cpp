// bench_render: frame time of the booth renderer, headless (EGL; llvmpipe on
// the development machine). Wall-clock time: llvmpipe rasterises on its own
// threads, so the calling thread's CPU time would understate a frame; the
// work_ms counter is the whole process's CPU time per frame (every llvmpipe
// thread), which the machine's other load disturbs far less than the wall.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>

#include "render/follow_camera.hpp"
#include "render/posture_scene.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"

using namespace doppel;

namespace {

// The booth view: avatar and opponent, HUD with box status, weights and the
// 13-marker strip; overlays = true adds every debug overlay.
render::Frame boothFrame(int width, int height, bool overlays)
{
	render::Frame f;
	f.avatar = render::guardOpponent(1.72, 0.0, 0.0, 0.0);
	f.opponent = render::guardOpponent(1.80, 0.2, 1.7, 3.14159265358979323846);
	render::FollowCameraConfig cfg;
	cfg.aspect = double(width) / double(height);
	render::FollowCamera cam(cfg);
	f.camera = cam.update(render::subjectOf(f.avatar, &*f.opponent), 0.0);
	render::BoxStatus box;
	box.connected = true;
	box.fps = 100;
	box.latencyP50Ms = 0.8;
	box.latencyP99Ms = 1.6;
	for (int i = 0; i < 3; ++i)
		box.cameras.push_back(render::CameraStatus{i, true, 100.0, 12});
	f.hud.box = box;
	f.hud.walkState = "right_leg_up";
	f.hud.walkSpeed = 1.2;
	f.hud.reactionPhase = "none";
	const char *parts[] = {"lower body", "upper body", "left arm", "right arm", "head"};
	for (int i = 0; i < 5; ++i)
		f.overlays.weights.push_back(render::PartWeight{parts[i], 0.2f * float(i + 1), {}});
	const char *labels[] = {"head_a", "head_b", "head_c", "chest_a", "chest_b", "chest_c", "pelvis_a",
				"pelvis_b", "pelvis_c", "lhand", "rhand", "lfoot", "rfoot"};
	int k = 0;
	for (const char *l : labels) {
		int seg = k % model::kSegmentCount;
		f.markers.push_back(render::Marker{l, f.avatar.pose.position[size_t(seg)], k != 4, true});
		++k;
	}
	if (overlays) {
		f.view.markers = f.view.balance = f.view.contacts = f.view.weights = true;
		f.overlays.com = model::centreOfMass(f.avatar.skeleton, f.avatar.pose);
		f.overlays.xcom = *f.overlays.com + model::Vec3(0.05, 0.0, 0.1);
		f.overlays.supportPolygon = {{-0.2, 0, -0.1}, {0.2, 0, -0.1}, {0.2, 0, 0.2}, {-0.2, 0, 0.2}};
		f.overlays.contacts = {{{-0.1, 0, 0}, {0, 1, 0}, 400}, {{0.1, 0, 0}, {0, 1, 0}, 300}};
	}
	return f;
}

render::HeadlessRenderer *rendererFor(int w, int h)
{
	// One EGL context per size for the whole run; created lazily so that
	// --benchmark_filter does not pay for sizes it skips.
	static std::map<std::pair<int, int>, std::unique_ptr<render::HeadlessRenderer>> cache;
	auto &r = cache[{w, h}];
	if (!r)
		r = std::make_unique<render::HeadlessRenderer>(w, h);
	return r.get();
}

void run(benchmark::State &state, bool overlays, bool readBack)
{
	int w = int(state.range(0)), h = int(state.range(1));
	render::HeadlessRenderer *r = nullptr;
	try {
		r = rendererFor(w, h);
	} catch (const render::RenderError &e) {
		state.SkipWithError(e.what());
		return;
	}
	render::Frame f = boothFrame(w, h, overlays);
	render::Image img;
	auto processCpu = [] {
		timespec ts{};
		clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
		return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
	};
	const double cpu0 = processCpu();
	for (auto _ : state) {
		if (readBack) {
			r->render(f, img);
			benchmark::DoNotOptimize(img.rgba.data());
		}
		else {
			r->drawOnly(f);
		}
	}
	state.counters["fps"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
	state.counters["work_ms"] = 1e3 * (processCpu() - cpu0) / double(std::max<benchmark::IterationCount>(1, state.iterations()));
	state.SetLabel(r->description());
}

void BM_Frame(benchmark::State &s) { run(s, false, false); }
void BM_FrameOverlays(benchmark::State &s) { run(s, true, false); }
void BM_FrameReadBack(benchmark::State &s) { run(s, false, true); }

} // namespace

// With --benchmark_repetitions=N the "min" row is the least disturbed run:
// on a shared machine the other users' load only ever adds time.
double minOf(const std::vector<double> &v) { return *std::min_element(v.begin(), v.end()); }

BENCHMARK(BM_Frame)->Args({1280, 720})->Args({1920, 1080})->UseRealTime()->Unit(benchmark::kMillisecond)
	->ComputeStatistics("min", minOf);
BENCHMARK(BM_FrameOverlays)->Args({1280, 720})->Args({1920, 1080})->UseRealTime()->Unit(benchmark::kMillisecond)
	->ComputeStatistics("min", minOf);
BENCHMARK(BM_FrameReadBack)->Args({1280, 720})->Args({1920, 1080})->UseRealTime()->Unit(benchmark::kMillisecond)
	->ComputeStatistics("min", minOf);

BENCHMARK_MAIN();
