// The window path: a GLFW window draws the same Frame to the same pixels as
// the headless EGL path (same Renderer code, a different context and
// framebuffer). Needs an X display: ctest runs it under xvfb-run when that
// is installed; without a display it skips (exit 77 in ctest terms).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "render/context.hpp"
#include "render/follow_camera.hpp"
#include "render/gl.hpp"
#include "render/posture_scene.hpp"
#include "render/render_error.hpp"
#include "render/renderer.hpp"

using namespace doppel;

namespace {

render::Frame scene(int w, int h)
{
	render::Frame f;
	f.avatar = render::guardOpponent(1.72, 0.0, 0.0, 0.3);
	f.opponent = render::guardOpponent(1.80, 0.6, 1.8, 0.3 + 3.14159265358979323846);
	render::FollowCameraConfig cfg;
	cfg.aspect = double(w) / h;
	render::FollowCamera cam(cfg);
	f.camera = cam.update(render::subjectOf(f.avatar, &*f.opponent), 0.0);
	f.overlays.weights = {{"lower body", 0.6f, {}}};
	f.hud.walkState = "none";
	return f;
}

} // namespace

TEST(RenderWindow, SamePixelsAsHeadless)
{
	const char *display = std::getenv("DISPLAY");
	if (!display || !*display)
		GTEST_SKIP() << "no X display (DISPLAY unset); ctest runs this under xvfb-run when installed";
	const int w = 320, h = 180;
	render::Image windowed(w, h);
	{
		std::unique_ptr<render::Window> win;
		try {
			win = render::Window::create(w, h, "doppel render test", false, 0);
		} catch (const render::RenderError &e) {
			GTEST_SKIP() << "no OpenGL 3.3 window: " << e.what();
		}
		int fw = 0, fh = 0;
		win->framebufferSize(&fw, &fh);
		ASSERT_EQ(fw, w);
		ASSERT_EQ(fh, h);
		render::Renderer r;
		render::Frame f = scene(w, h);
		// Draw a few frames as an application would, then read the back
		// buffer of the last before swapping it.
		for (int i = 0; i < 3; ++i) {
			win->pollEvents();
			r.draw(f, render::RenderTarget{0, w, h});
			if (i < 2)
				win->swapBuffers();
		}
		std::vector<uint8_t> rows(windowed.rgba.size());
		glReadBuffer(GL_BACK);
		glPixelStorei(GL_PACK_ALIGNMENT, 1);
		glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
		for (int y = 0; y < h; ++y)
			std::copy_n(rows.data() + size_t(h - 1 - y) * size_t(w) * 4, size_t(w) * 4, windowed.at(0, y));
		EXPECT_TRUE(win->takeKeys().empty());
	}
	std::unique_ptr<render::HeadlessRenderer> hr;
	try {
		hr = std::make_unique<render::HeadlessRenderer>(w, h);
	} catch (const render::RenderError &e) {
		GTEST_SKIP() << "no headless context to compare with: " << e.what();
	}
	render::Image headless = hr->render(scene(w, h));
	int differ = 0;
	for (size_t i = 0; i < headless.rgba.size(); i += 4)
		for (int c = 0; c < 3; ++c)
			if (std::abs(int(headless.rgba[i + size_t(c)]) - int(windowed.rgba[i + size_t(c)])) > 2) {
				++differ;
				break;
			}
	std::printf("window vs headless: %d of %d pixels differ by > 2 levels\n", differ, w * h);
	// Both are llvmpipe here; allow 0.2 % for a different driver behind GLX.
	EXPECT_LE(differ, w * h / 500) << differ << " pixels differ";
}
