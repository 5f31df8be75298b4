// render/renderer.hpp - draws a Frame (frame.hpp) with OpenGL 3.3 core: the
// floor with its grid and soft shadows, both characters from their capsules,
// the debug overlays and the HUD.
//
// Threading and ownership: a Renderer needs an OpenGL 3.3 core context
// (HeadlessContext or Window, context.hpp), the one it was created in,
// current on the thread that creates, uses and destroys it; it owns its GL
// objects and its Dear ImGui context. It has no other state that changes a
// picture: the same Frame draws the same pixels.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "render/frame.hpp"
#include "render/image.hpp"

namespace doppel::render {

struct RendererOptions {
	int shadowMapSize = 512;  // texels per side, 256 .. 4096, fitted to the bodies as the light sees them
	// TTF font for the HUD; when empty or unreadable the built-in ImGui font.
	std::string fontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
};

// A framebuffer to draw into. framebuffer 0 is a window's.
struct RenderTarget {
	unsigned framebuffer = 0;
	int width = 0;
	int height = 0;
};

// Where the HUD put things, in pixels of the target (x, y = top left, y down):
// tests read the pixels back there.
struct HudRect {
	float x = 0, y = 0, w = 0, h = 0;
};
struct HudLayout {
	std::vector<HudRect> weightBars;   // the full bar of each PartWeight, in order
	std::vector<HudRect> markerCells;  // one per Frame::markers entry, in order
	HudRect calibrationBar;            // the progress bar (w = 0 without a prompt)
};

// Colours the HUD fills with (sRGB bytes), for anyone reading pixels back.
struct HudColours {
	static constexpr uint8_t weightFill[3] = {255, 158, 27};
	static constexpr uint8_t weightEmpty[3] = {52, 55, 62};
	static constexpr uint8_t markerSeen[3] = {46, 204, 96};
	static constexpr uint8_t markerMissing[3] = {214, 48, 49};
};

class Renderer {
public:
	// Compiles the shaders and makes the GL objects. Throws RenderError.
	explicit Renderer(const RendererOptions &options = {});
	~Renderer();
	Renderer(const Renderer &) = delete;
	Renderer &operator=(const Renderer &) = delete;

	// Draws the frame into the target (viewport = the whole target). Throws
	// RenderError for a target without pixels.
	HudLayout draw(const Frame &frame, const RenderTarget &target);

private:
	struct Impl;
	std::unique_ptr<Impl> impl_;
};

// An offscreen colour + depth framebuffer of a fixed size. Needs a current
// context, like Renderer.
class OffscreenTarget {
public:
	// Throws RenderError for a size outside 1 .. 8192 or an incomplete framebuffer.
	OffscreenTarget(int width, int height);
	~OffscreenTarget();
	OffscreenTarget(const OffscreenTarget &) = delete;
	OffscreenTarget &operator=(const OffscreenTarget &) = delete;

	RenderTarget target() const { return RenderTarget{fbo_, width_, height_}; }
	// Waits for the drawing to finish and returns the pixels, top row first.
	Image read() const;
	// The same into an existing image, reusing its memory when the size fits.
	void read(Image &into) const;

private:
	unsigned fbo_ = 0, colour_ = 0, depth_ = 0;
	int width_ = 0, height_ = 0;
};

class HeadlessContext;

// A context, a Renderer and an OffscreenTarget together: Frame in, Image
// out, with no display. Each call makes its own context current, so several
// may share a thread; one thread at a time.
class HeadlessRenderer {
public:
	// Throws RenderError when EGL cannot give a context (see HeadlessContext).
	HeadlessRenderer(int width, int height, const RendererOptions &options = {});
	~HeadlessRenderer();

	Image render(const Frame &frame, HudLayout *layout = nullptr);
	// The same into an existing image (no allocation per frame when the
	// size fits: for videos).
	void render(const Frame &frame, Image &into, HudLayout *layout = nullptr);
	// Draws without reading the pixels back (glFinish only), for benchmarks.
	void drawOnly(const Frame &frame);
	const std::string &description() const;
	int width() const { return width_; }
	int height() const { return height_; }

private:
	int width_, height_;
	std::unique_ptr<HeadlessContext> context_;
	std::unique_ptr<Renderer> renderer_;
	std::unique_ptr<OffscreenTarget> target_;
};

} // namespace doppel::render
