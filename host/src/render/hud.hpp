// render/hud.hpp - the head-up display, drawn with Dear ImGui over the 3D
// picture: box status, walking, reaction, weights, the marker strip, the
// calibration prompt and the marker labels. Internal to Renderer (it owns
// one); it takes no input: the HUD shows values, it has no widgets to click.
#pragma once

#include <string>

#include "render/frame.hpp"
#include "render/renderer.hpp"

struct ImGuiContext;
struct ImDrawData;

namespace doppel::render {

class Hud {
public:
	// Needs a current GL context. fontPath: TTF file, or the built-in font
	// when empty or unreadable.
	explicit Hud(const std::string &fontPath);
	~Hud();
	Hud(const Hud &) = delete;
	Hud &operator=(const Hud &) = delete;

	// Draws into the bound target (framebuffer already bound by the caller).
	HudLayout draw(const Frame &frame, const RenderTarget &target);

private:
	void buildFont(float pixels);
	HudLayout buildUi(const Frame &frame, const RenderTarget &target, float px, float scale, float pad);
	void renderDrawData(const ImDrawData &data, const RenderTarget &target);
	ImGuiContext *context_ = nullptr;
	// Our own draw of ImGui's triangles (the backend's shader samples the
	// font texture for every pixel, panels included): two programs, one
	// that samples and one for the triangles that only use the atlas's
	// white texel, which gives the same pixels.
	unsigned texturedProg_ = 0, solidProg_ = 0, vao_ = 0, vbo_ = 0, ibo_ = 0;
	std::string fontPath_;
	float fontPixels_ = 0.0f;
};

} // namespace doppel::render
