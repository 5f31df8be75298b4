// doppel-render: draw recorded postures (posture JSONL of doppel-solve or
// doppel-fake --truth) with the booth renderer: a screenshot, a video, a
// frame strip, or an interactive window.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <thread>

#include <GLFW/glfw3.h>

#include "cli.hpp"
#include "io/input_error.hpp"
#include "io/marker_jsonl.hpp"
#include "io/marker_set_file.hpp"
#include "io/posture_jsonl.hpp"
#include "render/context.hpp"
#include "render/follow_camera.hpp"
#include "render/posture_scene.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"
#include "render/video_writer.hpp"

using namespace doppel;

namespace {

const char *kHelp =
	"usage: doppel-render --postures FILE.jsonl [--out shot.png] [--video out.mp4]\n"
	"                     [--strip strip.png] [--window] [options]\n"
	"Draws recorded postures (posture JSONL from doppel-solve or doppel-fake --truth)\n"
	"with the booth renderer, headless (EGL, no display needed) unless --window.\n"
	"At least one of --out, --video, --strip, --window.\n"
	"\n"
	"  --out FILE.png        screenshot of one frame (--frame)\n"
	"  --frame N             record index for --out (0-based; default: the middle)\n"
	"  --video FILE.mp4      every frame as a video (.mp4, .mkv, .mov; needs ffmpeg)\n"
	"  --fps X               video frame rate (default: from the records' times)\n"
	"  --strip FILE.png      a frame strip: --strip-count frames, evenly spaced\n"
	"  --strip-count N       frames in the strip (default 8, 1..64)\n"
	"  --window              play the recording in a window (keys below)\n"
	"  --msaa N              window: multisample anti-aliasing samples (default 0;\n"
	"                        4 is cheap on a GPU, expensive on llvmpipe)\n"
	"  --width W --height H  picture size (default 1280 x 720)\n"
	"  --view third|first    camera (default third)\n"
	"  --overlays LIST       comma list of markers,balance,contacts,weights\n"
	"  --no-hud              no HUD\n"
	"  --opponent guard|none a standing opponent 1.7 m in front (default guard)\n"
	"  --markers FILE.jsonl  marker JSONL to show with the markers overlay\n"
	"                        (matched by frame number; --markerset, default booth13)\n"
	"  --markerset FILE      marker set of --markers\n"
	"  --calibration-seconds S  show the booth calibration prompts for the\n"
	"                        first S seconds (default 0: none)\n"
	"\n"
	"Posture files carry no blending weights, contacts or balance state: the\n"
	"weights overlay shows the solver's per-part confidence (when present), and\n"
	"the balance and contacts overlays show this tool's estimate: the CoM, the\n"
	"XcoM (CoM + velocity / sqrt(g / leg length)), and the convex hull of the\n"
	"foot and toe points within 4 cm of the floor.\n"
	"\n"
	"Window keys: space pause, left/right step, V view, M markers, B balance,\n"
	"C contacts, W weights, H HUD, R restart, Q or Esc quit.\n"
	"Exit status: 0 ok, 1 bad input or rendering failure, 2 bad options.\n";

struct Options {
	int width = 1280, height = 720;
	render::CameraMode mode = render::CameraMode::ThirdPerson;
	render::ViewOptions view;
	bool opponent = true;
	double calibrationSeconds = 0.0;
	int msaa = 0;
};

// The booth calibration routine (DESIGN.md), in order, with durations.
struct Step {
	const char *text;
	double seconds;
};
const Step kRoutine[] = {
	{"stand still, arms relaxed", 2.0},      {"nod and turn the head", 3.0},
	{"bend forward and sideways, twist the trunk", 3.0}, {"straight-arm circles, changing size", 4.0},
	{"swing the left leg: forward, back and out", 3.0}, {"swing the right leg: forward, back and out", 3.0},
	{"one slow squat", 2.0},
};

void calibrationPrompt(double t, double total, render::HudValues &h)
{
	if (t < 0.0 || t >= total)
		return;
	double start = 0.0;
	for (const Step &s : kRoutine) {
		double end = std::min(start + s.seconds, total);
		if (t < end || &s == &kRoutine[std::size(kRoutine) - 1]) {
			h.calibrationPrompt = s.text;
			h.calibrationProgress = float(std::clamp(t / total, 0.0, 1.0));
			return;
		}
		start = end;
	}
}

std::vector<model::Vec3> convexHullXZ(std::vector<model::Vec3> p)
{
	std::sort(p.begin(), p.end(), [](const model::Vec3 &a, const model::Vec3 &b) {
		return a.x < b.x || (a.x == b.x && a.z < b.z);
	});
	if (p.size() < 3)
		return p;
	auto cross = [](const model::Vec3 &o, const model::Vec3 &a, const model::Vec3 &b) {
		return (a.x - o.x) * (b.z - o.z) - (a.z - o.z) * (b.x - o.x);
	};
	std::vector<model::Vec3> h(2 * p.size());
	size_t k = 0;
	for (size_t i = 0; i < p.size(); ++i) {
		while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0.0)
			--k;
		h[k++] = p[i];
	}
	for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
		while (k >= t && cross(h[k - 2], h[k - 1], p[i]) <= 0.0)
			--k;
		h[k++] = p[i];
	}
	h.resize(k - 1);
	return h;
}

class Scene {
public:
	Scene(std::vector<io::PostureRecord> recs, const Options &o) : recs_(std::move(recs)), opt_(o)
	{
		if (o.opponent && !recs_.empty()) {
			// Facing the avatar's first heading, 1.7 m beyond the furthest
			// point the recording reaches that way, so a walk stops short of it.
			const render::Character a = character(0);
			double h = render::headingOf(a.pose);
			model::Vec3 p = a.pose.position[model::kPelvis], fwd(std::sin(h), 0.0, std::cos(h));
			double reach = 0.0;
			for (const io::PostureRecord &r : recs_)
				reach = std::max(reach, glm::dot(r.origins[model::kPelvis] - p, fwd));
			// Half a metre to the avatar's right, so the camera behind the
			// avatar sees it past the avatar's shoulder.
			model::Vec3 right(-fwd.z, 0.0, fwd.x); // +X is the performer's left
			model::Vec3 at = p + fwd * (reach + 1.7) + right * 0.5;
			opponent_ = render::guardOpponent(1.80, at.x, at.z, h + 3.14159265358979323846);
		}
	}

	void setMarkers(std::map<int64_t, std::vector<render::Marker>> m) { markers_ = std::move(m); }
	size_t size() const { return recs_.size(); }
	double time(size_t i) const { return recs_[i].t; }

	render::Frame frame(size_t i, const render::CameraView &cam, const Options &o) const
	{
		render::Frame f;
		f.avatar = character(i);
		if (opponent_)
			f.opponent = *opponent_;
		f.camera = cam;
		f.view = o.view;
		auto it = markers_.find(recs_[i].frame);
		if (it != markers_.end())
			f.markers = it->second;
		balance(i, f.overlays);
		weights(i, f.overlays);
		f.hud.walkState = "";
		f.hud.reactionPhase = "";
		char note[160];
		std::snprintf(note, sizeof note, "playback: frame %lld (%zu/%zu)  t %.2f s", (long long)recs_[i].frame,
			      i + 1, recs_.size(), recs_[i].t);
		f.hud.notes.push_back(note);
		calibrationPrompt(recs_[i].t - recs_[0].t, o.calibrationSeconds, f.hud);
		return f;
	}

	render::FollowSubject subject(size_t i) const
	{
		return render::subjectOf(character(i), opponent_ ? &*opponent_ : nullptr);
	}

private:
	// Characters are made when drawn (two FK passes), not held for the
	// whole recording.
	render::Character character(size_t i) const { return render::characterFromRecord(recs_[i]); }

	model::Vec3 com(size_t i) const
	{
		render::Character c = character(i);
		return model::centreOfMass(c.skeleton, c.pose);
	}

	void balance(size_t i, render::Overlays &o) const
	{
		model::Vec3 c = com(i);
		o.com = c;
		size_t a = i > 0 ? i - 1 : i, b = i + 1 < recs_.size() ? i + 1 : i;
		double dt = recs_[b].t - recs_[a].t;
		model::Vec3 v = dt > 1e-6 ? (com(b) - com(a)) / dt : model::Vec3(0.0);
		const render::Character ch = character(i);
		const model::Skeleton &s = ch.skeleton;
		double leg = glm::length(s.offset[model::kLShin]) + glm::length(s.offset[model::kLFoot]) + 0.05;
		double w0 = std::sqrt(9.81 / std::max(0.3, leg));
		o.xcom = model::Vec3(c.x + v.x / w0, 0.0, c.z + v.z / w0);
		std::vector<model::Vec3> low;
		auto caps = model::collisionCapsules(s, ch.pose);
		for (int seg : {model::kLFoot, model::kLToe, model::kRFoot, model::kRToe})
			for (const model::Vec3 &p : {caps[size_t(seg)].a, caps[size_t(seg)].b})
				if (p.y - caps[size_t(seg)].radius < 0.04) {
					low.push_back(model::Vec3(p.x, 0.0, p.z));
					o.contacts.push_back(render::Contact{model::Vec3(p.x, 0.0, p.z), model::Vec3(0, 1, 0), 0.0});
				}
		o.supportPolygon = convexHullXZ(low);
		o.xcomInside = insideXZ(o.supportPolygon, *o.xcom);
	}

	static bool insideXZ(const std::vector<model::Vec3> &poly, const model::Vec3 &p)
	{
		if (poly.size() < 3)
			return false;
		for (size_t i = 0; i < poly.size(); ++i) {
			const model::Vec3 &a = poly[i], &b = poly[(i + 1) % poly.size()];
			if ((b.x - a.x) * (p.z - a.z) - (b.z - a.z) * (p.x - a.x) < 0.0)
				return false;
		}
		return true;
	}

	void weights(size_t i, render::Overlays &o) const
	{
		if (!recs_[i].confidence)
			return;
		const auto &c = *recs_[i].confidence;
		struct Part {
			const char *name;
			std::vector<int> segs;
		};
		using namespace model;
		const Part parts[] = {
			{"lower body", {kPelvis, kLThigh, kLShin, kLFoot, kLToe, kRThigh, kRShin, kRFoot, kRToe}},
			{"upper body", {kAbdomen, kChest}},
			{"left arm", {kLClavicle, kLUpperArm, kLForearm, kLHand}},
			{"right arm", {kRClavicle, kRUpperArm, kRForearm, kRHand}},
			{"head", {kHead}},
		};
		for (const Part &p : parts) {
			double sum = 0.0;
			for (int s : p.segs)
				sum += c[size_t(s)];
			o.weights.push_back(render::PartWeight{std::string("conf ") + p.name, float(sum / double(p.segs.size())), p.segs});
		}
	}

	std::vector<io::PostureRecord> recs_;
	Options opt_;
	std::optional<render::Character> opponent_;
	std::map<int64_t, std::vector<render::Marker>> markers_;
};

std::map<int64_t, std::vector<render::Marker>> loadMarkers(const std::string &path, const std::string &setPath)
{
	solve::MarkerSet set = io::loadMarkerSet(setPath);
	std::ifstream in = io::openInputFile(path);
	std::map<int64_t, std::vector<render::Marker>> out;
	std::vector<model::Vec3> last(set.markers.size(), model::Vec3(0.0));
	std::vector<bool> have(set.markers.size(), false);
	for (const solve::MarkerFrame &f : io::readMarkerJsonl(in, set, path)) {
		std::vector<render::Marker> ms(set.markers.size());
		for (size_t k = 0; k < set.markers.size(); ++k) {
			ms[k].label = set.markers[k].label;
			ms[k].visible = false;
			ms[k].p = last[k];
			ms[k].hasPosition = have[k];
		}
		for (const solve::ObservedMarker &m : f.markers)
			if (m.marker >= 0 && size_t(m.marker) < ms.size()) {
				ms[size_t(m.marker)].p = m.position;
				ms[size_t(m.marker)].visible = true;
				ms[size_t(m.marker)].hasPosition = true;
				last[size_t(m.marker)] = m.position;
				have[size_t(m.marker)] = true;
			}
		out[f.frame] = std::move(ms);
	}
	return out;
}

// Camera views for every record: the follow camera run through the
// recording in order, so a screenshot of frame N sees what playback would.
std::vector<render::CameraView> cameraPath(const Scene &sc, const Options &o)
{
	render::FollowCameraConfig cfg;
	cfg.aspect = double(o.width) / double(o.height);
	render::FollowCamera cam(cfg);
	cam.setMode(o.mode);
	std::vector<render::CameraView> views;
	for (size_t i = 0; i < sc.size(); ++i)
		views.push_back(cam.update(sc.subject(i), i == 0 ? 0.0 : sc.time(i) - sc.time(i - 1)));
	return views;
}

double medianStep(const Scene &sc)
{
	std::vector<double> d;
	for (size_t i = 1; i < sc.size(); ++i)
		d.push_back(sc.time(i) - sc.time(i - 1));
	if (d.empty())
		return 0.01;
	std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
	return d[d.size() / 2] > 1e-6 ? d[d.size() / 2] : 0.01;
}

int runWindow(Scene &sc, Options o)
{
	auto win = render::Window::create(o.width, o.height, "doppel-render", true, o.msaa);
	render::Renderer renderer;
	render::FollowCameraConfig cfg;
	render::FollowCamera cam(cfg);
	cam.setMode(o.mode);
	double step = medianStep(sc);
	size_t i = 0;
	bool paused = false;
	auto last = std::chrono::steady_clock::now();
	double acc = 0.0;
	while (!win->shouldClose()) {
		win->pollEvents();
		for (const render::KeyPress &k : win->takeKeys()) {
			switch (k.key) {
			case GLFW_KEY_ESCAPE:
			case GLFW_KEY_Q: win->requestClose(); break;
			case GLFW_KEY_SPACE: paused = !paused; break;
			case GLFW_KEY_RIGHT: i = std::min(i + 1, sc.size() - 1); break;
			case GLFW_KEY_LEFT: i = i > 0 ? i - 1 : 0; break;
			case GLFW_KEY_V: cam.toggleMode(); break;
			case GLFW_KEY_M: o.view.markers = !o.view.markers; break;
			case GLFW_KEY_B: o.view.balance = !o.view.balance; break;
			case GLFW_KEY_C: o.view.contacts = !o.view.contacts; break;
			case GLFW_KEY_W: o.view.weights = !o.view.weights; break;
			case GLFW_KEY_H: o.view.hud = !o.view.hud; break;
			case GLFW_KEY_R: i = 0, cam.reset(); break;
			default: break;
			}
		}
		auto now = std::chrono::steady_clock::now();
		double dt = std::chrono::duration<double>(now - last).count();
		last = now;
		if (!paused) {
			acc += dt;
			while (acc >= step) {
				acc -= step;
				i = i + 1 < sc.size() ? i + 1 : 0;
			}
		}
		int w = 0, h = 0;
		win->framebufferSize(&w, &h);
		if (w < 1 || h < 1) {
			std::this_thread::sleep_for(std::chrono::milliseconds(20));
			continue;
		}
		cam.setAspect(double(w) / double(h));
		render::Frame f = sc.frame(i, cam.update(sc.subject(i), dt), o);
		f.hud.notes.push_back("space pause  <- -> step  V view  M B C W overlays  H HUD  Q quit");
		renderer.draw(f, render::RenderTarget{0, w, h});
		win->swapBuffers();
	}
	return 0;
}

} // namespace

int main(int argc, char **argv)
{
	cli::Args args(argc, argv,
		       {"--postures", "--out", "--frame", "--video", "--fps", "--strip", "--strip-count", "--width",
			"--height", "--view", "--overlays", "--opponent", "--markers", "--markerset",
			"--calibration-seconds", "--msaa"},
		       {"--window", "--no-hud"});
	if (args.help()) {
		std::fputs(kHelp, stdout);
		return 0;
	}
	Options o;
	o.width = int(args.num("--width", 1280, 16, 8192));
	o.height = int(args.num("--height", 720, 16, 8192));
	double fps = args.num("--fps", 0, 1, 240);
	int stripCount = int(args.num("--strip-count", 8, 1, 64));
	o.calibrationSeconds = args.num("--calibration-seconds", 0, 0, 60);
	o.msaa = int(args.num("--msaa", 0, 0, 16));
	std::string err = args.error();
	std::string view = args.str("--view", "third");
	if (view == "first")
		o.mode = render::CameraMode::FirstPerson;
	else if (view != "third" && err.empty())
		err = "--view: '" + view + "' is not third or first";
	std::string opp = args.str("--opponent", "guard");
	if (opp == "none")
		o.opponent = false;
	else if (opp != "guard" && err.empty())
		err = "--opponent: '" + opp + "' is not guard or none";
	std::string overlays = args.str("--overlays", "");
	for (size_t pos = 0; pos < overlays.size() && err.empty();) {
		size_t comma = overlays.find(',', pos);
		std::string name = overlays.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
		pos = comma == std::string::npos ? overlays.size() : comma + 1;
		if (name == "markers")
			o.view.markers = true;
		else if (name == "balance")
			o.view.balance = true;
		else if (name == "contacts")
			o.view.contacts = true;
		else if (name == "weights")
			o.view.weights = true;
		else
			err = "--overlays: '" + name + "' is not markers, balance, contacts or weights";
	}
	o.view.hud = !args.has("--no-hud");
	bool any = args.has("--out") || args.has("--video") || args.has("--strip") || args.has("--window");
	if (err.empty() && !args.has("--postures"))
		err = "--postures is required (see --help)";
	if (err.empty() && !any)
		err = "nothing to do: give --out, --video, --strip or --window";
	if (err.empty() && args.has("--video") && (o.width % 2 || o.height % 2))
		err = "--width and --height must be even for --video";
	if (!err.empty()) {
		std::fprintf(stderr, "doppel-render: %s\n", err.c_str());
		return 2;
	}
	try {
		std::string path = args.str("--postures", "");
		std::ifstream in = io::openInputFile(path);
		std::vector<io::PostureRecord> recs = io::readPostureJsonl(in, path);
		if (recs.empty())
			throw io::InputError(path + ": no posture lines");
		Scene sc(std::move(recs), o);
		if (args.has("--markers"))
			sc.setMarkers(loadMarkers(args.str("--markers", ""),
						  args.str("--markerset", cli::dataPath("markersets/booth13.json"))));
		if (args.has("--window"))
			return runWindow(sc, o);

		std::vector<render::CameraView> views = cameraPath(sc, o);
		render::HeadlessRenderer r(o.width, o.height);
		if (args.has("--out")) {
			double n = args.num("--frame", double(sc.size() / 2), 0, double(sc.size() - 1));
			if (!args.error().empty()) {
				std::fprintf(stderr, "doppel-render: %s\n", args.error().c_str());
				return 2;
			}
			size_t i = size_t(n);
			render::writePng(r.render(sc.frame(i, views[i], o)), args.str("--out", ""));
			std::printf("doppel-render: %s: record %zu of %zu (%s)\n", args.str("--out", "").c_str(), i,
				    sc.size(), r.description().c_str());
		}
		if (args.has("--strip")) {
			std::vector<render::Image> shots;
			size_t n = std::min(size_t(stripCount), sc.size());
			for (size_t k = 0; k < n; ++k) {
				size_t i = n == 1 ? 0 : k * (sc.size() - 1) / (n - 1);
				shots.push_back(r.render(sc.frame(i, views[i], o)));
			}
			int cols = int(std::min<size_t>(4, n));
			render::writePng(render::contactSheet(shots, cols, std::max(64, std::min(480, o.width / 2))),
					 args.str("--strip", ""));
			std::printf("doppel-render: %s: %zu frames\n", args.str("--strip", "").c_str(), n);
		}
		if (args.has("--video")) {
			// The records' times carry 6 decimals: 1 / 0.008333 is 120.005 fps.
			double rate = fps > 0.0 ? fps : std::clamp(1.0 / medianStep(sc), 1.0, 240.0);
			if (fps <= 0.0 && std::abs(rate - std::round(rate)) < 0.005 * rate)
				rate = std::round(rate);
			render::VideoWriter video(args.str("--video", ""), o.width, o.height, rate);
			render::Image img;
			for (size_t i = 0; i < sc.size(); ++i) {
				r.render(sc.frame(i, views[i], o), img);
				video.write(img);
			}
			video.finish();
			std::printf("doppel-render: %s: %d frames at %.3g fps\n", args.str("--video", "").c_str(),
				    video.frames(), rate);
		}
	} catch (const io::InputError &e) {
		std::fprintf(stderr, "doppel-render: %s\n", e.what());
		return 1;
	} catch (const render::RenderError &e) {
		std::fprintf(stderr, "doppel-render: %s\n", e.what());
		return 1;
	}
	return 0;
}
