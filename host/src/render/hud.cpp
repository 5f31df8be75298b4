// render/hud.cpp - see hud.hpp.
#include "render/hud.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <utility>
#include <vector>

#include <imgui.h>
#include <backends/imgui_impl_opengl3.h>

#include "render/camera_math.hpp"
#include "render/gl.hpp"
#include "render/render_error.hpp"

namespace doppel::render {

namespace {

ImU32 rgb(const uint8_t c[3], int a = 255) { return IM_COL32(c[0], c[1], c[2], a); }

const char *orDash(const std::string &s) { return s.empty() ? "-" : s.c_str(); }

const ImVec4 kGood(0.40f, 0.90f, 0.50f, 1.0f);
const ImVec4 kBad(1.00f, 0.42f, 0.40f, 1.0f);
const ImVec4 kDim(0.75f, 0.78f, 0.82f, 1.0f);

constexpr ImGuiWindowFlags kPanel = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs |
				    ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
				    ImGuiWindowFlags_NoNav | ImGuiWindowFlags_AlwaysAutoResize;

// A scoped ImGui context switch: the Renderer's context is made current
// only while it draws, so an application's own ImGui is left alone.
struct ContextScope {
	ImGuiContext *prev;
	explicit ContextScope(ImGuiContext *c) : prev(ImGui::GetCurrentContext()) { ImGui::SetCurrentContext(c); }
	~ContextScope() { ImGui::SetCurrentContext(prev); }
};

// The backend's shaders (imgui_impl_opengl3, GLSL 330), and the same
// without the texture for triangles that only use the white texel.
const char *kHudVs = R"(#version 330 core
layout(location = 0) in vec2 Position;
layout(location = 1) in vec2 UV;
layout(location = 2) in vec4 Color;
uniform mat4 ProjMtx;
out vec2 Frag_UV;
out vec4 Frag_Color;
void main() {
	Frag_UV = UV;
	Frag_Color = Color;
	gl_Position = ProjMtx * vec4(Position.xy, 0, 1);
}
)";
const char *kHudTexturedFs = R"(#version 330 core
in vec2 Frag_UV;
in vec4 Frag_Color;
uniform sampler2D Texture;
layout(location = 0) out vec4 Out_Color;
void main() { Out_Color = Frag_Color * texture(Texture, Frag_UV.st); }
)";
const char *kHudSolidFs = R"(#version 330 core
in vec4 Frag_Color;
layout(location = 0) out vec4 Out_Color;
void main() { Out_Color = Frag_Color; }
)";

GLuint hudProgram(const char *fs, const char *name)
{
	GLuint p = glCreateProgram();
	for (auto [type, src] : {std::pair{GLenum(GL_VERTEX_SHADER), kHudVs}, std::pair{GLenum(GL_FRAGMENT_SHADER), fs}}) {
		GLuint sh = glCreateShader(type);
		glShaderSource(sh, 1, &src, nullptr);
		glCompileShader(sh);
		glAttachShader(p, sh);
		glDeleteShader(sh);
	}
	glLinkProgram(p);
	GLint ok = 0;
	glGetProgramiv(p, GL_LINK_STATUS, &ok);
	if (!ok) {
		char log[1024] = {};
		glGetProgramInfoLog(p, sizeof log - 1, nullptr, log);
		glDeleteProgram(p);
		throw RenderError(std::string("hud: program ") + name + ": " + log);
	}
	return p;
}

struct Box {
	float x0, y0, x1, y1;
	bool overlaps(const Box &o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};

} // namespace

Hud::Hud(const std::string &fontPath) : fontPath_(fontPath)
{
	IMGUI_CHECKVERSION();
	context_ = ImGui::CreateContext();
	ContextScope scope(context_);
	ImGuiIO &io = ImGui::GetIO();
	io.IniFilename = nullptr;
	io.LogFilename = nullptr;
	ImGui::StyleColorsDark();
	ImGuiStyle &st = ImGui::GetStyle();
	st.WindowRounding = 6.0f;
	st.WindowBorderSize = 0.0f;
	st.Colors[ImGuiCol_WindowBg] = ImVec4(0.06f, 0.07f, 0.09f, 0.62f);
	if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
		ImGui::DestroyContext(context_);
		context_ = nullptr;
		throw RenderError("hud: the Dear ImGui OpenGL 3 backend did not start");
	}
	try {
		texturedProg_ = hudProgram(kHudTexturedFs, "textured");
		solidProg_ = hudProgram(kHudSolidFs, "solid");
	} catch (...) {
		glDeleteProgram(texturedProg_);
		ImGui_ImplOpenGL3_Shutdown();
		ImGui::DestroyContext(context_);
		context_ = nullptr;
		throw;
	}
	glGenVertexArrays(1, &vao_);
	glGenBuffers(1, &vbo_);
	glGenBuffers(1, &ibo_);
	glBindVertexArray(vao_);
	glBindBuffer(GL_ARRAY_BUFFER, vbo_);
	glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
	glEnableVertexAttribArray(0);
	glEnableVertexAttribArray(1);
	glEnableVertexAttribArray(2);
	glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert), reinterpret_cast<void *>(offsetof(ImDrawVert, pos)));
	glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert), reinterpret_cast<void *>(offsetof(ImDrawVert, uv)));
	glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(ImDrawVert),
			      reinterpret_cast<void *>(offsetof(ImDrawVert, col)));
	glBindVertexArray(0);
}

Hud::~Hud()
{
	if (!context_)
		return;
	ContextScope scope(context_);
	glDeleteProgram(texturedProg_);
	glDeleteProgram(solidProg_);
	glDeleteVertexArrays(1, &vao_);
	GLuint buffers[] = {vbo_, ibo_};
	glDeleteBuffers(2, buffers);
	ImGui_ImplOpenGL3_Shutdown();
	ImGui::DestroyContext(context_);
	// The scope would restore the destroyed context when it was current.
	if (scope.prev == context_)
		scope.prev = nullptr;
}

void Hud::buildFont(float pixels)
{
	ImGuiIO &io = ImGui::GetIO();
	io.Fonts->Clear();
	bool loaded = false;
	if (!fontPath_.empty() && std::ifstream(fontPath_).good())
		loaded = io.Fonts->AddFontFromFileTTF(fontPath_.c_str(), pixels) != nullptr;
	if (!loaded) {
		ImFontConfig cfg;
		cfg.SizePixels = std::round(pixels / 13.0f) * 13.0f; // the built-in font is crisp at 13 px multiples
		io.Fonts->AddFontDefault(&cfg);
	}
	ImGui_ImplOpenGL3_DestroyFontsTexture();
	ImGui_ImplOpenGL3_CreateFontsTexture();
	fontPixels_ = pixels;
}

HudLayout Hud::buildUi(const Frame &f, const RenderTarget &target, float px, float s, float pad)
{
	HudLayout layout;

	const HudValues &h = f.hud;
	const ViewOptions &v = f.view;
	if (v.hud) {
		// Box status, top left.
		if (h.box) {
			const BoxStatus &b = *h.box;
			ImGui::SetNextWindowPos(ImVec2(pad, pad));
			ImGui::SetNextWindowBgAlpha(0.62f);
			ImGui::Begin("box", nullptr, kPanel);
			if (b.connected)
				ImGui::TextColored(kGood, "BOX connected");
			else
				ImGui::TextColored(kBad, "BOX not connected");
			ImGui::Text("%.0f fps   %llu dropped", b.fps, static_cast<unsigned long long>(b.drops));
			ImGui::Text("latency %.1f ms (p99 %.1f)", b.latencyP50Ms, b.latencyP99Ms);
			for (const CameraStatus &c : b.cameras)
				ImGui::TextColored(c.ok ? kGood : kBad, "cam%d %s  %.0f fps  %d blobs", c.id,
						   c.ok ? "ok  " : "DOWN", c.fps, c.blobs);
			ImGui::End();
		}

		// Avatar state, top right.
		ImGui::SetNextWindowPos(ImVec2(float(target.width) - pad, pad), ImGuiCond_Always, ImVec2(1.0f, 0.0f));
		ImGui::SetNextWindowBgAlpha(0.62f);
		ImGui::Begin("avatar", nullptr, kPanel);
		ImGui::Text("walk      %s   %.2f m/s", orDash(h.walkState), h.walkSpeed);
		ImGui::Text("reaction  %s", orDash(h.reactionPhase));
		ImGui::Text("clip      %s", orDash(h.reactionClip));
		ImGui::TextColored(kDim, "view      %s", f.camera.firstPerson ? "first person" : "third person");
		ImGui::End();

		// Blending weights as bars, bottom left. The bars are drawn
		// directly (exact colours and lengths) in space Dummy() reserves.
		const std::vector<PartWeight> &weights = f.overlays.weights;
		if (!weights.empty()) {
			ImGui::SetNextWindowPos(ImVec2(pad, float(target.height) - pad), ImGuiCond_Always, ImVec2(0.0f, 1.0f));
			ImGui::SetNextWindowBgAlpha(0.62f);
			ImGui::Begin("weights", nullptr, kPanel);
			ImGui::TextColored(kDim, "weights");
			float labelW = 0.0f;
			for (const PartWeight &w : weights)
				labelW = std::max(labelW, ImGui::CalcTextSize(w.name.c_str()).x);
			const float barW = 160.0f * s, barH = std::round(px * 0.8f);
			for (const PartWeight &w : weights) {
				ImGui::TextUnformatted(w.name.c_str());
				ImGui::SameLine(labelW + ImGui::GetStyle().WindowPadding.x + 10.0f * s);
				ImVec2 p = ImGui::GetCursorScreenPos();
				p.x = std::round(p.x);
				p.y = std::round(p.y + (ImGui::GetTextLineHeight() - barH) * 0.5f);
				float val = std::clamp(w.value, 0.0f, 1.0f);
				ImDrawList *dl = ImGui::GetWindowDrawList();
				dl->AddRectFilled(p, ImVec2(p.x + barW, p.y + barH), rgb(HudColours::weightEmpty));
				if (val > 0.0f)
					dl->AddRectFilled(p, ImVec2(p.x + std::round(barW * val), p.y + barH),
							  rgb(HudColours::weightFill));
				layout.weightBars.push_back(HudRect{p.x, p.y, barW, barH});
				ImGui::Dummy(ImVec2(barW, ImGui::GetTextLineHeight()));
				ImGui::SameLine();
				ImGui::Text("%.2f", double(w.value));
			}
			ImGui::End();
		}

		// Marker visibility strip, top centre: one cell per marker.
		if (!f.markers.empty()) {
			ImGui::SetNextWindowPos(ImVec2(float(target.width) * 0.5f, pad), ImGuiCond_Always,
						ImVec2(0.5f, 0.0f));
			ImGui::SetNextWindowBgAlpha(0.62f);
			ImGui::Begin("markers", nullptr, kPanel);
			int seen = 0;
			for (const Marker &m : f.markers)
				seen += m.visible ? 1 : 0;
			ImGui::TextColored(kDim, "markers %d/%zu", seen, f.markers.size());
			ImDrawList *dl = ImGui::GetWindowDrawList();
			const float cellH = std::round(px * 1.2f);
			for (size_t i = 0; i < f.markers.size(); ++i) {
				const Marker &m = f.markers[i];
				const char *label = m.label.empty() ? "?" : m.label.c_str();
				float cellW = std::round(std::max(ImGui::CalcTextSize(label).x * 0.8f + 6.0f * s, 22.0f * s));
				if (i > 0)
					ImGui::SameLine(0.0f, std::round(3.0f * s));
				ImVec2 p = ImGui::GetCursorScreenPos();
				p.x = std::round(p.x);
				p.y = std::round(p.y);
				dl->AddRectFilled(p, ImVec2(p.x + cellW, p.y + cellH),
						  rgb(m.visible ? HudColours::markerSeen : HudColours::markerMissing));
				// Labels at 80 % size so 13 markers fit across a 1280 px HUD.
				ImFont *font = ImGui::GetFont();
				float fs = ImGui::GetFontSize() * 0.8f;
				ImVec2 ts = font->CalcTextSizeA(fs, 1e9f, 0.0f, label);
				dl->AddText(font, fs, ImVec2(p.x + (cellW - ts.x) * 0.5f, p.y + (cellH - ts.y) * 0.5f),
					    IM_COL32(255, 255, 255, 255), label);
				layout.markerCells.push_back(HudRect{p.x, p.y, cellW, cellH});
				ImGui::Dummy(ImVec2(cellW, cellH));
			}
			ImGui::End();
		}

		// Calibration prompt, large.
		if (h.calibrationPrompt) {
			// Left of centre, between the box and weights panels: the player
			// must see the avatar copy the pose.
			ImGui::SetNextWindowPos(ImVec2(pad, float(target.height) * 0.40f), ImGuiCond_Always,
						ImVec2(0.0f, 0.0f));
			ImGui::SetNextWindowBgAlpha(0.75f);
			ImGui::Begin("calibration", nullptr, kPanel);
			ImGui::SetWindowFontScale(1.5f);
			ImGui::TextColored(ImVec4(1.0f, 0.85f, 0.30f, 1.0f), "Calibrating");
			ImGui::TextUnformatted(h.calibrationPrompt->c_str());
			ImGui::SetWindowFontScale(1.0f);
			ImVec2 p = ImGui::GetCursorScreenPos();
			float barW = std::max(260.0f * s, ImGui::GetContentRegionAvail().x);
			ImGui::ProgressBar(std::clamp(h.calibrationProgress, 0.0f, 1.0f), ImVec2(barW, 0.0f), "");
			layout.calibrationBar = HudRect{p.x, p.y, barW, ImGui::GetItemRectSize().y};
			ImGui::End();
		}

		// Notes, bottom right.
		if (!h.notes.empty()) {
			ImGui::SetNextWindowPos(ImVec2(float(target.width) - pad, float(target.height) - pad),
						ImGuiCond_Always, ImVec2(1.0f, 1.0f));
			ImGui::SetNextWindowBgAlpha(0.5f);
			ImGui::Begin("notes", nullptr, kPanel);
			for (const std::string &n : h.notes)
				ImGui::TextColored(kDim, "%s", n.c_str());
			ImGui::End();
		}
	}

	// Marker labels next to the markers (with the markers overlay).
	if (v.markers && v.markerLabels) {
		ImDrawList *dl = ImGui::GetBackgroundDrawList();
		for (const Marker &m : f.markers) {
			if (!m.hasPosition || m.label.empty())
				continue;
			auto px2 = projectToPixel(f.camera, target.width, target.height, m.p);
			if (!px2)
				continue;
			ImVec2 at(float(px2->x) + 6.0f * s, float(px2->y) - 6.0f * s);
			dl->AddText(ImVec2(at.x + 1, at.y + 1), IM_COL32(0, 0, 0, 200), m.label.c_str());
			dl->AddText(at, m.visible ? IM_COL32(255, 240, 120, 255) : IM_COL32(170, 170, 175, 255),
				    m.label.c_str());
		}
	}

	return layout;
}

HudLayout Hud::draw(const Frame &f, const RenderTarget &target)
{
	ContextScope scope(context_);
	HudLayout layout;
	ImGuiIO &io = ImGui::GetIO();
	io.DisplaySize = ImVec2(float(target.width), float(target.height));
	io.DeltaTime = 1.0f / 60.0f; // no animation depends on it: the HUD has no clock
	// Font size follows the picture height: 17 px at 720 lines.
	float px = std::clamp(std::round(17.0f * float(target.height) / 720.0f), 9.0f, 48.0f);
	if (px != fontPixels_)
		buildFont(px);
	const float s = px / 17.0f; // layout scale
	const float pad = 12.0f * s;

	ImGui_ImplOpenGL3_NewFrame();
	// Auto-sized panels learn their size from the frame they are drawn in
	// and show it one frame later: lay everything out once, throw that
	// away, then draw. A picture then depends on this Frame alone.
	ImGui::NewFrame();
	buildUi(f, target, px, s, pad);
	ImGui::EndFrame();
	ImGui::NewFrame();
	layout = buildUi(f, target, px, s, pad);
	ImGui::Render();
	glBindFramebuffer(GL_FRAMEBUFFER, target.framebuffer);
	glViewport(0, 0, target.width, target.height);
	renderDrawData(*ImGui::GetDrawData(), target);
	return layout;
}

void Hud::renderDrawData(const ImDrawData &dd, const RenderTarget &target)
{
	// ImGui's blending and state (imgui_impl_opengl3); what it changes is
	// put back afterwards, as the backend does.
	GLint lastProgram = 0, lastTexture = 0, lastVao = 0, lastArray = 0, lastActive = 0;
	GLint lastBlend[6] = {};
	glGetIntegerv(GL_CURRENT_PROGRAM, &lastProgram);
	glGetIntegerv(GL_ACTIVE_TEXTURE, &lastActive);
	glActiveTexture(GL_TEXTURE0);
	glGetIntegerv(GL_TEXTURE_BINDING_2D, &lastTexture);
	glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &lastVao);
	glGetIntegerv(GL_ARRAY_BUFFER_BINDING, &lastArray);
	glGetIntegerv(GL_BLEND_SRC_RGB, &lastBlend[0]);
	glGetIntegerv(GL_BLEND_DST_RGB, &lastBlend[1]);
	glGetIntegerv(GL_BLEND_SRC_ALPHA, &lastBlend[2]);
	glGetIntegerv(GL_BLEND_DST_ALPHA, &lastBlend[3]);
	glGetIntegerv(GL_BLEND_EQUATION_RGB, &lastBlend[4]);
	glGetIntegerv(GL_BLEND_EQUATION_ALPHA, &lastBlend[5]);
	const GLenum caps[] = {GL_BLEND, GL_CULL_FACE, GL_DEPTH_TEST, GL_STENCIL_TEST, GL_SCISSOR_TEST};
	GLboolean lastEnabled[5];
	for (size_t i = 0; i < 5; ++i)
		lastEnabled[i] = glIsEnabled(caps[i]);
	glEnable(GL_BLEND);
	glBlendEquation(GL_FUNC_ADD);
	glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
	glDisable(GL_CULL_FACE);
	glDisable(GL_DEPTH_TEST);
	glDisable(GL_STENCIL_TEST);
	glEnable(GL_SCISSOR_TEST);
	const float l = dd.DisplayPos.x, r = dd.DisplayPos.x + dd.DisplaySize.x;
	const float t = dd.DisplayPos.y, b = dd.DisplayPos.y + dd.DisplaySize.y;
	const float proj[16] = {2.0f / (r - l), 0, 0, 0, 0, 2.0f / (t - b), 0, 0, 0, 0, -1, 0,
				(r + l) / (l - r), (t + b) / (b - t), 0, 1};
	for (GLuint p : {texturedProg_, solidProg_}) {
		glUseProgram(p);
		glUniformMatrix4fv(glGetUniformLocation(p, "ProjMtx"), 1, GL_FALSE, proj);
	}
	glUseProgram(texturedProg_);
	glUniform1i(glGetUniformLocation(texturedProg_, "Texture"), 0);
	glBindVertexArray(vao_);
	glBindBuffer(GL_ARRAY_BUFFER, vbo_);
	glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
	const ImVec2 white = ImGui::GetIO().Fonts->TexUvWhitePixel;

	// Per command, the white-texel ("solid") triangles go to the solid
	// program and the others to the textured one. Triangles are regrouped
	// as solid-then-textured batches; a solid triangle may move ahead of a
	// textured one only when their bounding boxes do not overlap, so every
	// pixel still sees its triangles in ImGui's order.
	struct Draw {
		size_t offset, count;
		bool textured;
	};
	std::vector<ImDrawIdx> order;
	std::vector<Draw> draws;
	std::vector<Box> pendingTextured;
	for (int n = 0; n < dd.CmdListsCount; ++n) {
		const ImDrawList *list = dd.CmdLists[n];
		glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(list->VtxBuffer.Size) * GLsizeiptr(sizeof(ImDrawVert)),
			     list->VtxBuffer.Data, GL_STREAM_DRAW);
		for (const ImDrawCmd &cmd : list->CmdBuffer) {
			if (cmd.UserCallback)
				continue; // the HUD adds none
			const ImVec2 cmin(cmd.ClipRect.x - l, cmd.ClipRect.y - t), cmax(cmd.ClipRect.z - l, cmd.ClipRect.w - t);
			if (cmax.x <= cmin.x || cmax.y <= cmin.y || cmd.ElemCount == 0)
				continue;
			order.clear();
			draws.clear();
			pendingTextured.clear();
			std::vector<ImDrawIdx> solid, textured;
			auto flush = [&]() {
				for (auto [v, tex] : {std::pair{&solid, false}, std::pair{&textured, true}})
					if (!v->empty()) {
						draws.push_back(Draw{order.size(), v->size(), tex});
						order.insert(order.end(), v->begin(), v->end());
						v->clear();
					}
				pendingTextured.clear();
			};
			const ImDrawIdx *idx = list->IdxBuffer.Data + cmd.IdxOffset;
			const ImDrawVert *vtx = list->VtxBuffer.Data + cmd.VtxOffset;
			for (unsigned i = 0; i + 2 < cmd.ElemCount; i += 3) {
				const ImDrawVert *v[3] = {&vtx[idx[i]], &vtx[idx[i + 1]], &vtx[idx[i + 2]]};
				bool isSolid = true;
				Box box{1e30f, 1e30f, -1e30f, -1e30f};
				for (const ImDrawVert *p : v) {
					isSolid = isSolid && p->uv.x == white.x && p->uv.y == white.y;
					box.x0 = std::min(box.x0, p->pos.x), box.y0 = std::min(box.y0, p->pos.y);
					box.x1 = std::max(box.x1, p->pos.x), box.y1 = std::max(box.y1, p->pos.y);
				}
				if (isSolid) {
					bool conflict = false;
					for (const Box &o : pendingTextured)
						if (box.overlaps(o)) {
							conflict = true;
							break;
						}
					if (conflict)
						flush();
					solid.insert(solid.end(), {idx[i], idx[i + 1], idx[i + 2]});
				} else {
					textured.insert(textured.end(), {idx[i], idx[i + 1], idx[i + 2]});
					pendingTextured.push_back(box);
				}
			}
			flush();
			glScissor(int(cmin.x), int(float(target.height) - cmax.y), int(cmax.x - cmin.x), int(cmax.y - cmin.y));
			glBindTexture(GL_TEXTURE_2D, GLuint(reinterpret_cast<intptr_t>(cmd.GetTexID())));
			glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(order.size() * sizeof(ImDrawIdx)), order.data(),
				     GL_STREAM_DRAW);
			for (const Draw &d : draws) {
				glUseProgram(d.textured ? texturedProg_ : solidProg_);
				glDrawElementsBaseVertex(GL_TRIANGLES, GLsizei(d.count),
							 sizeof(ImDrawIdx) == 2 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_INT,
							 reinterpret_cast<void *>(d.offset * sizeof(ImDrawIdx)), GLint(cmd.VtxOffset));
			}
		}
	}
	glUseProgram(GLuint(lastProgram));
	glBindTexture(GL_TEXTURE_2D, GLuint(lastTexture));
	glActiveTexture(GLenum(lastActive));
	glBindVertexArray(GLuint(lastVao));
	glBindBuffer(GL_ARRAY_BUFFER, GLuint(lastArray));
	glBlendEquationSeparate(GLenum(lastBlend[4]), GLenum(lastBlend[5]));
	glBlendFuncSeparate(GLenum(lastBlend[0]), GLenum(lastBlend[1]), GLenum(lastBlend[2]), GLenum(lastBlend[3]));
	for (size_t i = 0; i < 5; ++i)
		(lastEnabled[i] ? glEnable : glDisable)(caps[i]);
}

} // namespace doppel::render
