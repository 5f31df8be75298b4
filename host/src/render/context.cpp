// render/context.cpp - see context.hpp.
#include "render/context.hpp"

#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLFW/glfw3.h>

#include "render/gl.hpp"
#include "render/render_error.hpp"

namespace doppel::render {

namespace {

bool hasExtension(const char *list, const char *name)
{
	if (!list)
		return false;
	size_t n = std::strlen(name);
	for (const char *p = list; (p = std::strstr(p, name)) != nullptr; p += n)
		if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0'))
			return true;
	return false;
}

std::string eglErrorText(const char *what)
{
	char b[96];
	std::snprintf(b, sizeof b, "%s failed (EGL error 0x%04x)", what, unsigned(eglGetError()));
	return b;
}

// EGL hands out one EGLDisplay per platform and device, and eglTerminate()
// ends every context on it: terminate only when the last context made here
// is gone.
std::mutex displayMutex;
std::map<void *, int> displayUsers;

void displayAcquire(void *d)
{
	std::lock_guard<std::mutex> lock(displayMutex);
	++displayUsers[d];
}

bool displayRelease(void *d)
{
	std::lock_guard<std::mutex> lock(displayMutex);
	auto it = displayUsers.find(d);
	if (it == displayUsers.end() || --it->second > 0)
		return false;
	displayUsers.erase(it);
	return true;
}

std::string glDescription()
{
	const char *renderer = reinterpret_cast<const char *>(glGetString(GL_RENDERER));
	const char *version = reinterpret_cast<const char *>(glGetString(GL_VERSION));
	return std::string(renderer ? renderer : "?") + ", OpenGL " + (version ? version : "?");
}

void checkVersion(const char *where)
{
	GLint major = 0, minor = 0;
	glGetIntegerv(GL_MAJOR_VERSION, &major);
	glGetIntegerv(GL_MINOR_VERSION, &minor);
	if (major * 10 + minor < 33)
		throw RenderError(std::string(where) + ": OpenGL " + std::to_string(major) + "." +
				  std::to_string(minor) + " context, 3.3 core needed");
}

} // namespace

std::unique_ptr<HeadlessContext> HeadlessContext::create()
{
	std::unique_ptr<HeadlessContext> c(new HeadlessContext());
	const char *clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
	auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
		eglGetProcAddress("eglGetPlatformDisplayEXT"));
	EGLDisplay dpy = EGL_NO_DISPLAY;
	std::string platform;
	if (getPlatformDisplay && hasExtension(clientExt, "EGL_MESA_platform_surfaceless")) {
		dpy = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
		platform = "EGL surfaceless";
	}
	if (dpy == EGL_NO_DISPLAY && getPlatformDisplay && hasExtension(clientExt, "EGL_EXT_platform_device")) {
		auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
		EGLDeviceEXT devices[8];
		EGLint n = 0;
		if (queryDevices && queryDevices(8, devices, &n) && n > 0) {
			dpy = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[0], nullptr);
			platform = "EGL device";
		}
	}
	if (dpy == EGL_NO_DISPLAY) {
		dpy = eglGetDisplay(EGL_DEFAULT_DISPLAY);
		platform = "EGL default display";
	}
	if (dpy == EGL_NO_DISPLAY)
		throw RenderError("headless: no EGL display (surfaceless, device and default all failed)");
	EGLint major = 0, minor = 0;
	if (!eglInitialize(dpy, &major, &minor))
		throw RenderError("headless: " + eglErrorText("eglInitialize"));
	displayAcquire(dpy);
	c->display_ = dpy;
	if (!eglBindAPI(EGL_OPENGL_API))
		throw RenderError("headless: " + eglErrorText("eglBindAPI(OpenGL)"));
	const char *dpyExt = eglQueryString(dpy, EGL_EXTENSIONS);
	bool surfaceless = hasExtension(dpyExt, "EGL_KHR_surfaceless_context");
	const EGLint configAttribs[] = {
		EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
		EGL_SURFACE_TYPE, surfaceless ? 0 : EGL_PBUFFER_BIT,
		EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
		EGL_NONE,
	};
	EGLConfig config = nullptr;
	EGLint count = 0;
	if (!eglChooseConfig(dpy, configAttribs, &config, 1, &count) || count < 1)
		throw RenderError("headless: " + platform + ": no EGL config for OpenGL rendering");
	const EGLint contextAttribs[] = {
		EGL_CONTEXT_MAJOR_VERSION, 3,
		EGL_CONTEXT_MINOR_VERSION, 3,
		EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
		EGL_NONE,
	};
	EGLContext ctx = eglCreateContext(dpy, config, EGL_NO_CONTEXT, contextAttribs);
	if (ctx == EGL_NO_CONTEXT)
		throw RenderError("headless: " + platform + ": " + eglErrorText("eglCreateContext(OpenGL 3.3 core)"));
	c->context_ = ctx;
	if (!surfaceless) {
		const EGLint pbufferAttribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
		EGLSurface s = eglCreatePbufferSurface(dpy, config, pbufferAttribs);
		if (s == EGL_NO_SURFACE)
			throw RenderError("headless: " + platform + ": " + eglErrorText("eglCreatePbufferSurface"));
		c->surface_ = s;
	}
	c->makeCurrent();
	checkVersion("headless");
	c->description_ = platform + ": " + glDescription();
	return c;
}

void HeadlessContext::makeCurrent()
{
	EGLSurface s = surface_ ? static_cast<EGLSurface>(surface_) : EGL_NO_SURFACE;
	if (!eglMakeCurrent(static_cast<EGLDisplay>(display_), s, s, static_cast<EGLContext>(context_)))
		throw RenderError("headless: " + eglErrorText("eglMakeCurrent"));
}

HeadlessContext::~HeadlessContext()
{
	EGLDisplay dpy = static_cast<EGLDisplay>(display_);
	if (!dpy)
		return;
	eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
	if (surface_)
		eglDestroySurface(dpy, static_cast<EGLSurface>(surface_));
	if (context_)
		eglDestroyContext(dpy, static_cast<EGLContext>(context_));
	if (displayRelease(dpy))
		eglTerminate(dpy);
}

namespace {

std::string glfwLastError()
{
	const char *d = nullptr;
	glfwGetError(&d);
	return d ? d : "unknown error";
}

} // namespace

std::unique_ptr<Window> Window::create(int width, int height, const std::string &title, bool vsync, int samples)
{
	if (!glfwInit())
		throw RenderError("window: GLFW: " + glfwLastError());
	std::unique_ptr<Window> w(new Window());
	glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
	glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
	glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
	glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
	glfwWindowHint(GLFW_SAMPLES, samples);
	glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
	w->window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
	if (!w->window_) {
		std::string e = glfwLastError();
		glfwTerminate();
		throw RenderError("window: " + e);
	}
	glfwSetWindowUserPointer(w->window_, w.get());
	glfwSetKeyCallback(w->window_, &Window::onKey);
	glfwMakeContextCurrent(w->window_);
	glfwSwapInterval(vsync ? 1 : 0);
	checkVersion("window");
	return w;
}

Window::~Window()
{
	if (window_)
		glfwDestroyWindow(window_);
	glfwTerminate();
}

bool Window::shouldClose() const { return glfwWindowShouldClose(window_); }
void Window::requestClose() { glfwSetWindowShouldClose(window_, GLFW_TRUE); }
void Window::pollEvents() { glfwPollEvents(); }
void Window::swapBuffers() { glfwSwapBuffers(window_); }

std::vector<KeyPress> Window::takeKeys()
{
	std::vector<KeyPress> k;
	k.swap(keys_);
	return k;
}

void Window::framebufferSize(int *width, int *height) const { glfwGetFramebufferSize(window_, width, height); }

void Window::onKey(GLFWwindow *w, int key, int, int action, int mods)
{
	if (action != GLFW_PRESS && action != GLFW_REPEAT)
		return;
	auto *self = static_cast<Window *>(glfwGetWindowUserPointer(w));
	// A window left without polling for a long time would keep queueing.
	if (self && self->keys_.size() < 256)
		self->keys_.push_back(KeyPress{key, mods});
}

} // namespace doppel::render
