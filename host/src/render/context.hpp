// render/context.hpp - where the pictures go: a headless EGL context (no
// display needed) or a GLFW window. Both give an OpenGL 3.3 core context
// current on the calling thread; the Renderer draws the same way into
// either (into an OffscreenTarget, or into the window's framebuffer 0).
#pragma once

#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace doppel::render {

// An OpenGL 3.3 core context without any window, through EGL: Mesa's
// surfaceless platform first, then an EGL device, then the default display.
// Make it on the thread that renders; it is current there after create().
class HeadlessContext {
public:
	// Throws RenderError naming the step that failed (no EGL display, no
	// OpenGL 3.3 core context, ...).
	static std::unique_ptr<HeadlessContext> create();
	~HeadlessContext();
	HeadlessContext(const HeadlessContext &) = delete;
	HeadlessContext &operator=(const HeadlessContext &) = delete;

	void makeCurrent();
	// "EGL surfaceless: llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6"
	const std::string &description() const { return description_; }

private:
	HeadlessContext() = default;
	void *display_ = nullptr;
	void *context_ = nullptr;
	void *surface_ = nullptr; // a 1x1 pbuffer when surfaceless contexts are not supported
	std::string description_;
};

// A key press from a Window (GLFW key codes, GLFW_KEY_*).
struct KeyPress {
	int key = 0;
	int mods = 0;
};

// A GLFW window with an OpenGL 3.3 core context, current after create().
// One at a time per process (it initialises and terminates GLFW), on the
// main thread (GLFW's rule for windows and events).
class Window {
public:
	// samples: multisample anti-aliasing of the window's framebuffer; 0 (no
	// MSAA, as headless) by default: on llvmpipe 4x costs about 4x the
	// per-pixel work, on a GPU 4 is cheap and smooths the capsule edges.
	// Throws RenderError when there is no display or no such context.
	static std::unique_ptr<Window> create(int width, int height, const std::string &title, bool vsync = true,
					      int samples = 0);
	~Window();
	Window(const Window &) = delete;
	Window &operator=(const Window &) = delete;

	bool shouldClose() const;
	void requestClose();
	// Processes window events; key presses are queued for takeKeys().
	void pollEvents();
	std::vector<KeyPress> takeKeys();
	void swapBuffers();
	// Framebuffer size in pixels (what the Renderer draws into).
	void framebufferSize(int *width, int *height) const;
	GLFWwindow *handle() { return window_; }

private:
	Window() = default;
	static void onKey(GLFWwindow *w, int key, int scancode, int action, int mods);
	GLFWwindow *window_ = nullptr;
	std::vector<KeyPress> keys_;
};

} // namespace doppel::render
