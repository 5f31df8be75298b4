// render/renderer.cpp - see renderer.hpp. The GL side: shaders, buffers,
// the shadow pass and the main pass. What to draw comes from
// buildSceneGeometry() (pure) and the HUD from hud.cpp.
#include "render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "render/camera_math.hpp"
#include "render/context.hpp"
#include "render/gl.hpp"
#include "render/hud.hpp"
#include "render/render_error.hpp"
#include "render/scene_geometry.hpp"

namespace doppel::render {

namespace {

// ---- shaders ---------------------------------------------------------------

const char *kCapsuleVs = R"(#version 330 core
layout(location = 0) in vec3 a_dir;
layout(location = 1) in float a_end;
layout(location = 2) in vec3 i_a;
layout(location = 3) in vec3 i_b;
layout(location = 4) in float i_radius;
layout(location = 5) in vec4 i_colour;
uniform mat4 u_viewProj;
uniform mat4 u_lightViewProj;
out vec3 v_world;
out vec3 v_normal;
out vec4 v_colour;
out vec4 v_light;
void main() {
	vec3 axis = i_b - i_a;
	float len = length(axis);
	vec3 y = len > 1e-6 ? axis / len : vec3(0.0, 1.0, 0.0);
	vec3 h = abs(y.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
	vec3 x = normalize(cross(h, y));
	vec3 z = cross(x, y);
	vec3 n = x * a_dir.x + y * a_dir.y + z * a_dir.z;
	vec3 p = mix(i_a, i_b, a_end) + i_radius * n;
	v_world = p;
	v_normal = n;
	v_colour = i_colour;
	v_light = u_lightViewProj * vec4(p, 1.0);
	gl_Position = u_viewProj * vec4(p, 1.0);
}
)";

// Shared by the lit fragment shaders: soft shadow lookup (4 hardware-PCF
// taps, each a bilinear 2x2 comparison, so 16 texels in a 4-texel-wide
// footprint) and distance fog into the horizon colour.
const char *kLightingGlsl = R"(
uniform sampler2DShadow u_shadow;
uniform float u_shadowTexel;
uniform vec3 u_lightDir;
uniform vec3 u_eye;
uniform vec3 u_horizon;
uniform float u_fogDensity;
// lp: the point in the light's clip space. The light's projection is
// orthographic (w = 1), so there is no divide.
float shadowAt(vec4 lp, float bias) {
	vec3 p = lp.xyz * 0.5 + 0.5;
	if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0 || p.z >= 1.0)
		return 1.0;
	float o = 1.5 * u_shadowTexel;
	float z = p.z - bias;
	float s = texture(u_shadow, vec3(p.xy + vec2(-o, -o), z)) + texture(u_shadow, vec3(p.xy + vec2(o, -o), z)) +
		  texture(u_shadow, vec3(p.xy + vec2(-o, o), z)) + texture(u_shadow, vec3(p.xy + vec2(o, o), z));
	return s * 0.25;
}
// One bilinear PCF tap: for the bodies, whose own shadows are small on screen.
float shadowAt1(vec4 lp, float bias) {
	vec3 p = lp.xyz * 0.5 + 0.5;
	if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0 || p.z >= 1.0)
		return 1.0;
	return texture(u_shadow, vec3(p.xy, p.z - bias));
}
// Costs are per pixel on a software rasteriser: no exp() or pow() here.
vec3 fogged(vec3 c, vec3 world) {
	vec3 d = world - u_eye;
	float k = u_fogDensity * dot(d, d);
	return mix(c, u_horizon, k / (1.0 + k));
}
// Gamma 2 (sqrt) instead of the sRGB curve: within a few levels of it and a
// fraction of the cost.
vec4 toScreen(vec3 c, float alpha) { return vec4(sqrt(clamp(c, 0.0, 1.0)), alpha); }
)";

const char *kCapsuleFsHead = R"(#version 330 core
in vec3 v_world;
in vec3 v_normal;
in vec4 v_colour;
in vec4 v_light;
uniform float u_alpha;
out vec4 o_colour;
)";

const char *kCapsuleFsBody = R"(
void main() {
	vec3 n = normalize(v_normal);
	vec3 v = normalize(u_eye - v_world);
	float ndl = dot(n, u_lightDir);
	float sh = ndl > 0.0 ? shadowAt1(v_light, 0.0015) : 0.0;
	vec3 base = v_colour.rgb;
	vec3 ambient = mix(vec3(0.20, 0.19, 0.18), vec3(0.42, 0.46, 0.55), n.y * 0.5 + 0.5);
	vec3 h = normalize(u_lightDir + v);
	float sp = max(dot(n, h), 0.0);
	sp *= sp; sp *= sp; sp *= sp; sp *= sp; sp *= sp; // ^32
	float spec = sp * 0.35;
	float ri = 1.0 - max(dot(n, v), 0.0);
	float rim = ri * ri * ri * 0.30;
	vec3 lit = base * (ambient + vec3(1.0, 0.96, 0.90) * max(ndl, 0.0) * sh) + vec3(spec * sh) + base * rim;
	vec3 c = mix(lit, base * 1.1, v_colour.a);
	o_colour = toScreen(fogged(c, v_world), u_alpha);
}
)";

const char *kDepthFs = R"(#version 330 core
void main() {}
)";

const char *kFloorVs = R"(#version 330 core
layout(location = 0) in vec2 a_xz;
uniform mat4 u_viewProj;
uniform float u_y;
uniform vec4 u_maskMap; // floor x, z -> shadow-mask texture coordinates: xz * map.xy + map.zw
out vec3 v_world;
out vec2 v_mask;
void main() {
	vec3 p = vec3(a_xz.x, u_y, a_xz.y);
	v_world = p;
	v_mask = a_xz * u_maskMap.xy + u_maskMap.zw;
	gl_Position = u_viewProj * vec4(p, 1.0);
}
)";

// The floor's shadow mask: one texel per mask cell of the floor rectangle
// that can hold shadows, the 4-tap lookup of the shadow map at the floor
// point of the cell's centre (the viewport is the mask's cells).
const char *kMaskVs = R"(#version 330 core
void main() {
	vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
	gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

const char *kMaskFsHead = R"(#version 330 core
uniform mat4 u_lightViewProj;
uniform vec4 u_cellMap; // mask cell (x, y) -> floor x, z: cell * map.xy + map.zw
out vec4 o_colour;
)";

const char *kMaskFsBody = R"(
void main() {
	vec2 xz = (gl_FragCoord.xy - 0.5) * u_cellMap.xy + u_cellMap.zw;
	o_colour = vec4(shadowAt(u_lightViewProj * vec4(xz.x, 0.0, xz.y, 1.0), 0.0008));
}
)";

// Compiled three times: with FLOOR_SHADOWS 1 for the floor under the
// characters, 0 for the rest, where no shadow can fall, and FLOOR_TINT 1 for
// translucent flat colour on the floor (the support polygon). A software
// rasteriser runs both sides of a branch, so each variant has only its own.
const char *kFloorFsHead = R"(
in vec3 v_world;
in vec2 v_mask;
uniform vec4 u_tint;
uniform sampler2D u_mask;
out vec4 o_colour;
// Anti-aliased grid lines; ifw = 1 / fwidth(p), worked out once per pixel.
float gridLine(vec2 p, vec2 ifw, float cell, float width) {
	vec2 d = abs(fract(p * (1.0 / cell) - 0.5) - 0.5) * cell * ifw;
	return 1.0 - clamp(min(d.x, d.y) - width, 0.0, 1.0);
}
)";

const char *kFloorFsBody = R"(
void main() {
#if FLOOR_TINT
	o_colour = toScreen(u_tint.rgb, u_tint.a);
#else
	vec2 p = v_world.xz;
	vec3 c = vec3(0.38, 0.40, 0.42);
	// Fine lines every 0.5 m, strong ones every metre, the axes through the
	// capture-area centre tinted (x red, z blue).
	vec2 ifw = 1.0 / max(fwidth(p), vec2(1e-6));
	c = mix(c, vec3(0.36, 0.37, 0.39), gridLine(p, ifw, 0.5, 0.0) * 0.6);
	c = mix(c, vec3(0.25, 0.26, 0.28), gridLine(p, ifw, 1.0, 0.5));
	float ax = 1.0 - clamp(abs(p.y) * ifw.y - 0.8, 0.0, 1.0);
	float az = 1.0 - clamp(abs(p.x) * ifw.x - 0.8, 0.0, 1.0);
	c = mix(c, vec3(0.62, 0.20, 0.18), ax);
	c = mix(c, vec3(0.18, 0.28, 0.62), az);
#if FLOOR_SHADOWS
	float sh = texture(u_mask, v_mask).r;
#else
	float sh = 1.0;
#endif
	vec3 lit = c * (vec3(0.42, 0.44, 0.50) + vec3(1.0, 0.96, 0.90) * u_lightDir.y * sh * 0.85);
	o_colour = toScreen(fogged(lit, v_world), 1.0);
#endif
}
)";

GLuint compile(GLenum type, const std::string &src, const char *name)
{
	GLuint s = glCreateShader(type);
	const char *p = src.c_str();
	glShaderSource(s, 1, &p, nullptr);
	glCompileShader(s);
	GLint ok = 0;
	glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
	if (!ok) {
		char log[2048] = {};
		glGetShaderInfoLog(s, sizeof log - 1, nullptr, log);
		glDeleteShader(s);
		for (char *c = log; *c; ++c)
			if (*c == '\n')
				*c = ' ';
		throw RenderError(std::string("shader ") + name + ": " + log);
	}
	return s;
}

GLuint link(const std::string &vs, const std::string &fs, const char *name)
{
	GLuint v = compile(GL_VERTEX_SHADER, vs, name);
	GLuint f = compile(GL_FRAGMENT_SHADER, fs, name);
	GLuint p = glCreateProgram();
	glAttachShader(p, v);
	glAttachShader(p, f);
	glLinkProgram(p);
	glDeleteShader(v);
	glDeleteShader(f);
	GLint ok = 0;
	glGetProgramiv(p, GL_LINK_STATUS, &ok);
	if (!ok) {
		char log[2048] = {};
		glGetProgramInfoLog(p, sizeof log - 1, nullptr, log);
		glDeleteProgram(p);
		throw RenderError(std::string("program ") + name + ": " + log);
	}
	return p;
}

void setMat(GLuint prog, const char *name, const glm::mat4 &m)
{
	glUniformMatrix4fv(glGetUniformLocation(prog, name), 1, GL_FALSE, glm::value_ptr(m));
}

void setVec3(GLuint prog, const char *name, const glm::vec3 &v)
{
	glUniform3f(glGetUniformLocation(prog, name), v.x, v.y, v.z);
}

std::string hex(unsigned v)
{
	char b[16];
	std::snprintf(b, sizeof b, "0x%04x", v);
	return b;
}

void setFloat(GLuint prog, const char *name, float v) { glUniform1f(glGetUniformLocation(prog, name), v); }

// The sky is the clear colour (a gradient pass cost 10 % of a frame on
// llvmpipe); distance fog fades the floor into it.
const glm::vec3 kHorizon(0.50f, 0.58f, 0.68f);
const float kFloorHalf = 40.0f;
// The floor's shadow mask: at most kMaskSize cells a side, one cell per
// kMaskCellTexels shadow-map texels (the 4-tap lookup's footprint).
const int kMaskSize = 512;
const float kMaskCellTexels = 4.0f;

} // namespace

struct Renderer::Impl {
	RendererOptions options;
	GLuint capsuleProg = 0, depthProg = 0, floorProg = 0, floorPlainProg = 0, floorTintProg = 0;
	GLuint capsuleVao = 0, capsuleVbo = 0, capsuleIbo = 0, instanceVbo = 0;
	// The capsule mesh's levels of detail (kCapsuleLevels) in one buffer;
	// the coarsest also draws the shadow map (shadow outlines are soft).
	GLsizei levelIndexCount[kCapsuleLevelCount] = {};
	size_t levelIndexOffset[kCapsuleLevelCount] = {};
	GLuint floorVao = 0, floorVbo = 0;
	GLuint polyVao = 0, polyVbo = 0;
	GLuint shadowTex = 0, shadowFbo = 0;
	GLuint maskProg = 0, maskTex = 0, maskFbo = 0, emptyVao = 0;
	std::unique_ptr<Hud> hud;

	// Instances drawn at one level of detail.
	void drawCapsules(const std::vector<CapsuleInstance> &inst, int level)
	{
		if (inst.empty())
			return;
		glBindBuffer(GL_ARRAY_BUFFER, instanceVbo);
		glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(inst.size() * sizeof(CapsuleInstance)), inst.data(), GL_STREAM_DRAW);
		glBindVertexArray(capsuleVao);
		glDrawElementsInstanced(GL_TRIANGLES, levelIndexCount[level], GL_UNSIGNED_INT,
					reinterpret_cast<void *>(levelIndexOffset[level]), GLsizei(inst.size()));
	}
	// Each instance at the level its size on screen needs, in their order
	// within a level (one instanced draw per level).
	void drawCapsules(const std::vector<CapsuleInstance> &inst, const CameraView &camera, int height)
	{
		std::vector<CapsuleInstance> byLevel[kCapsuleLevelCount];
		for (const CapsuleInstance &k : inst)
			byLevel[capsuleLevel(k, camera, height)].push_back(k);
		for (int i = 0; i < kCapsuleLevelCount; ++i)
			drawCapsules(byLevel[i], i);
	}
};

Renderer::Renderer(const RendererOptions &options) : impl_(new Impl())
{
	Impl &m = *impl_;
	m.options = options;
	m.options.shadowMapSize = std::clamp(options.shadowMapSize, 256, 4096);
	std::string lighting = kLightingGlsl;
	m.capsuleProg = link(kCapsuleVs, std::string(kCapsuleFsHead) + lighting + kCapsuleFsBody, "capsule");
	m.depthProg = link(kCapsuleVs, kDepthFs, "shadow depth");
	auto floorVariant = [&](int shadows, int tint, const char *name) {
		return link(kFloorVs,
			    "#version 330 core\n#define FLOOR_SHADOWS " + std::to_string(shadows) + "\n#define FLOOR_TINT " +
				    std::to_string(tint) + "\n" + kFloorFsHead + lighting + kFloorFsBody,
			    name);
	};
	m.floorProg = floorVariant(1, 0, "floor");
	m.floorPlainProg = floorVariant(0, 0, "floor without shadows");
	m.floorTintProg = floorVariant(0, 1, "floor tint");

	m.maskProg = link(kMaskVs, std::string(kMaskFsHead) + lighting + kMaskFsBody, "floor shadow mask");

	CapsuleMesh mesh;
	for (int l = 0; l < kCapsuleLevelCount; ++l) {
		CapsuleMesh one = makeCapsuleMesh(kCapsuleLevels[l].slices, kCapsuleLevels[l].stacks);
		m.levelIndexOffset[l] = mesh.indices.size() * sizeof(uint32_t);
		m.levelIndexCount[l] = GLsizei(one.indices.size());
		for (uint32_t i : one.indices)
			mesh.indices.push_back(i + uint32_t(mesh.vertices.size()));
		mesh.vertices.insert(mesh.vertices.end(), one.vertices.begin(), one.vertices.end());
	}
	glGenVertexArrays(1, &m.capsuleVao);
	glBindVertexArray(m.capsuleVao);
	glGenBuffers(1, &m.capsuleVbo);
	glBindBuffer(GL_ARRAY_BUFFER, m.capsuleVbo);
	glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.vertices.size() * sizeof(CapsuleMesh::Vertex)), mesh.vertices.data(),
		     GL_STATIC_DRAW);
	glEnableVertexAttribArray(0);
	glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(CapsuleMesh::Vertex), nullptr);
	glEnableVertexAttribArray(1);
	glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, sizeof(CapsuleMesh::Vertex),
			      reinterpret_cast<void *>(offsetof(CapsuleMesh::Vertex, end)));
	glGenBuffers(1, &m.capsuleIbo);
	glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.capsuleIbo);
	glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(uint32_t)), mesh.indices.data(),
		     GL_STATIC_DRAW);
	glGenBuffers(1, &m.instanceVbo);
	glBindBuffer(GL_ARRAY_BUFFER, m.instanceVbo);
	const GLsizei stride = sizeof(CapsuleInstance);
	struct Attr {
		GLuint loc;
		GLint n;
		size_t off;
	};
	for (Attr a : {Attr{2, 3, offsetof(CapsuleInstance, a)}, Attr{3, 3, offsetof(CapsuleInstance, b)},
		       Attr{4, 1, offsetof(CapsuleInstance, radius)}, Attr{5, 4, offsetof(CapsuleInstance, colour)}}) {
		glEnableVertexAttribArray(a.loc);
		glVertexAttribPointer(a.loc, a.n, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void *>(a.off));
		glVertexAttribDivisor(a.loc, 1);
	}

	glGenVertexArrays(1, &m.floorVao);
	glBindVertexArray(m.floorVao);
	glGenBuffers(1, &m.floorVbo);
	glBindBuffer(GL_ARRAY_BUFFER, m.floorVbo);
	glEnableVertexAttribArray(0);
	glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);

	// The support polygon goes through the floor's tint program, from
	// x, y, z triangles: only x and z are read.
	glGenVertexArrays(1, &m.polyVao);
	glBindVertexArray(m.polyVao);
	glGenBuffers(1, &m.polyVbo);
	glBindBuffer(GL_ARRAY_BUFFER, m.polyVbo);
	glEnableVertexAttribArray(0);
	glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
	glBindVertexArray(0);

	glGenTextures(1, &m.shadowTex);
	glBindTexture(GL_TEXTURE_2D, m.shadowTex);
	glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT16, m.options.shadowMapSize, m.options.shadowMapSize, 0,
		     GL_DEPTH_COMPONENT, GL_UNSIGNED_SHORT, nullptr);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
	glGenFramebuffers(1, &m.shadowFbo);
	glBindFramebuffer(GL_FRAMEBUFFER, m.shadowFbo);
	glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, m.shadowTex, 0);
	glDrawBuffer(GL_NONE);
	glReadBuffer(GL_NONE);
	if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
		throw RenderError("renderer: shadow-map framebuffer incomplete");

	glGenTextures(1, &m.maskTex);
	glBindTexture(GL_TEXTURE_2D, m.maskTex);
	glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kMaskSize, kMaskSize, 0, GL_RED, GL_UNSIGNED_BYTE, nullptr);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
	glGenFramebuffers(1, &m.maskFbo);
	glBindFramebuffer(GL_FRAMEBUFFER, m.maskFbo);
	glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, m.maskTex, 0);
	if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
		throw RenderError("renderer: shadow-mask framebuffer incomplete");
	glBindFramebuffer(GL_FRAMEBUFFER, 0);
	glGenVertexArrays(1, &m.emptyVao);

	m.hud = std::make_unique<Hud>(m.options.fontPath);
	if (GLenum e = glGetError(); e != GL_NO_ERROR)
		throw RenderError("renderer: GL error " + hex(e) + " while setting up");
}

Renderer::~Renderer()
{
	Impl &m = *impl_;
	m.hud.reset();
	glDeleteProgram(m.capsuleProg);
	glDeleteProgram(m.depthProg);
	glDeleteProgram(m.floorProg);
	glDeleteProgram(m.floorPlainProg);
	glDeleteProgram(m.floorTintProg);
	glDeleteProgram(m.maskProg);
	GLuint buffers[] = {m.capsuleVbo, m.capsuleIbo, m.instanceVbo, m.floorVbo, m.polyVbo};
	glDeleteBuffers(5, buffers);
	GLuint vaos[] = {m.capsuleVao, m.floorVao, m.polyVao, m.emptyVao};
	glDeleteVertexArrays(4, vaos);
	GLuint fbos[] = {m.shadowFbo, m.maskFbo};
	glDeleteFramebuffers(2, fbos);
	GLuint textures[] = {m.shadowTex, m.maskTex};
	glDeleteTextures(2, textures);
}

HudLayout Renderer::draw(const Frame &frame, const RenderTarget &target)
{
	Impl &m = *impl_;
	if (target.width < 1 || target.height < 1)
		throw RenderError("renderer: empty render target");
	SceneGeometry geo = buildSceneGeometry(frame);

	// Light: from the upper left behind the player, fitted to the bodies.
	const glm::vec3 lightDir(kLightDir[0], kLightDir[1], kLightDir[2]);
	glm::vec3 lo(1e9f), hi(-1e9f);
	for (const CapsuleInstance &k : geo.bodies)
		for (const float *p : {k.a, k.b}) {
			glm::vec3 v(p[0], p[1], p[2]);
			lo = glm::min(lo, v - k.radius);
			hi = glm::max(hi, v + k.radius);
		}
	if (geo.bodies.empty())
		lo = glm::vec3(-1.0f), hi = glm::vec3(1.0f);
	glm::vec3 centre = (lo + hi) * 0.5f;
	float radius = glm::length(hi - lo) * 0.5f + 0.25f;
	glm::mat4 lightView = glm::lookAt(centre + lightDir * (radius + 10.0f), centre, glm::vec3(0.0f, 1.0f, 0.0f));
	// The map covers the bodies as the light sees them (a directional light:
	// a shadow on the floor lies at its caster's x, y in light space), plus
	// a few texels for the lookups' footprint.
	glm::vec2 llo(1e9f), lhi(-1e9f);
	for (const CapsuleInstance &k : geo.bodies)
		for (const float *p : {k.a, k.b}) {
			glm::vec2 q(lightView * glm::vec4(p[0], p[1], p[2], 1.0f));
			llo = glm::min(llo, q - k.radius);
			lhi = glm::max(lhi, q + k.radius);
		}
	if (geo.bodies.empty())
		llo = glm::vec2(-1.0f), lhi = glm::vec2(1.0f);
	const glm::vec2 pad = (lhi - llo) * (4.0f / float(m.options.shadowMapSize)) + 0.02f;
	llo -= pad, lhi += pad;
	glm::mat4 lightProj = glm::ortho(llo.x, lhi.x, llo.y, lhi.y, 0.1f, 2.0f * radius + 30.0f);
	glm::mat4 lightViewProj = lightProj * lightView;
	const float shadowTexelWorld = std::max(lhi.x - llo.x, lhi.y - llo.y) / float(m.options.shadowMapSize);

	const double aspect = double(target.width) / double(target.height);
	glm::mat4 viewProj = glm::mat4(projectionMatrix(frame.camera, aspect) * viewMatrix(frame.camera));
	glm::vec3 eye = glm::vec3(frame.camera.eye);

	// Shadow pass.
	glBindFramebuffer(GL_FRAMEBUFFER, m.shadowFbo);
	glViewport(0, 0, m.options.shadowMapSize, m.options.shadowMapSize);
	glEnable(GL_DEPTH_TEST);
	glDepthMask(GL_TRUE);
	glDepthFunc(GL_LESS);
	glDisable(GL_BLEND);
	glDisable(GL_SCISSOR_TEST);
	glClear(GL_DEPTH_BUFFER_BIT);
	glEnable(GL_CULL_FACE);
	glCullFace(GL_BACK);
	glEnable(GL_POLYGON_OFFSET_FILL);
	glPolygonOffset(1.5f, 3.0f);
	glUseProgram(m.depthProg);
	setMat(m.depthProg, "u_viewProj", lightViewProj);
	setMat(m.depthProg, "u_lightViewProj", lightViewProj);
	m.drawCapsules(geo.bodies, 0);
	glDisable(GL_POLYGON_OFFSET_FILL);
	glDisable(GL_CULL_FACE);

	// Floor shadow mask: the shadow map's 4-tap lookups at the cells of the
	// floor rectangle, so the floor pays one bilinear lookup per pixel
	// whatever the picture's size. The whole texture is cleared to lit
	// first: a lookup at the last cells' edge then never reads a previous
	// frame's texels.
	const float rectW = geo.shadowRect[2] - geo.shadowRect[0], rectD = geo.shadowRect[3] - geo.shadowRect[1];
	const float cellWanted = kMaskCellTexels * shadowTexelWorld;
	auto cells = [&](float side) { return std::clamp(int(std::ceil(side / cellWanted)) + 1, 2, kMaskSize); };
	const int cellsX = cells(rectW), cellsZ = cells(rectD);
	const float stepX = rectW / float(cellsX - 1), stepZ = rectD / float(cellsZ - 1);
	glBindFramebuffer(GL_FRAMEBUFFER, m.maskFbo);
	glViewport(0, 0, kMaskSize, kMaskSize);
	glDisable(GL_DEPTH_TEST);
	glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
	glClear(GL_COLOR_BUFFER_BIT);
	glViewport(0, 0, cellsX, cellsZ);
	glActiveTexture(GL_TEXTURE0);
	glBindTexture(GL_TEXTURE_2D, m.shadowTex);
	glUseProgram(m.maskProg);
	setMat(m.maskProg, "u_lightViewProj", lightViewProj);
	glUniform1i(glGetUniformLocation(m.maskProg, "u_shadow"), 0);
	setFloat(m.maskProg, "u_shadowTexel", 1.0f / float(m.options.shadowMapSize));
	glUniform4f(glGetUniformLocation(m.maskProg, "u_cellMap"), stepX, stepZ, geo.shadowRect[0], geo.shadowRect[1]);
	glBindVertexArray(m.emptyVao);
	glDrawArrays(GL_TRIANGLES, 0, 3);
	glEnable(GL_DEPTH_TEST);
	glEnable(GL_CULL_FACE);
	// Floor x, z -> mask texture coordinates (cell i's centre at (i + 0.5) / size).
	const float maskMap[4] = {1.0f / (stepX * kMaskSize), 1.0f / (stepZ * kMaskSize),
				  (0.5f - geo.shadowRect[0] / stepX) / kMaskSize, (0.5f - geo.shadowRect[1] / stepZ) / kMaskSize};

	// Main pass.
	glBindFramebuffer(GL_FRAMEBUFFER, target.framebuffer);
	glViewport(0, 0, target.width, target.height);
	glClearColor(std::sqrt(kHorizon.r), std::sqrt(kHorizon.g), std::sqrt(kHorizon.b), 1.0f);
	glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
	glActiveTexture(GL_TEXTURE1);
	glBindTexture(GL_TEXTURE_2D, m.maskTex);
	glActiveTexture(GL_TEXTURE0);

	auto setLighting = [&](GLuint prog) {
		glUseProgram(prog);
		setMat(prog, "u_viewProj", viewProj);
		setMat(prog, "u_lightViewProj", lightViewProj);
		glUniform1i(glGetUniformLocation(prog, "u_shadow"), 0);
		setFloat(prog, "u_shadowTexel", 1.0f / float(m.options.shadowMapSize));
		setVec3(prog, "u_lightDir", lightDir);
		setVec3(prog, "u_eye", eye);
		setVec3(prog, "u_horizon", kHorizon);
		setFloat(prog, "u_fogDensity", 0.0009f);
		glUniform1i(glGetUniformLocation(prog, "u_mask"), 1);
		glUniform4fv(glGetUniformLocation(prog, "u_maskMap"), 1, maskMap);
	};

	// Bodies first: they cover the floor behind them, which then costs no
	// shading (the floor is the most expensive thing per pixel); the sky is
	// what nothing covers (the clear colour).
	setLighting(m.capsuleProg);
	setFloat(m.capsuleProg, "u_alpha", 1.0f);
	m.drawCapsules(geo.bodies, frame.camera, target.height);

	glDisable(GL_CULL_FACE);
	// The floor as a 3 x 3 grid of rectangles with shared corners (no
	// T-junctions, so no cracks): the centre one under the characters gets
	// shadows, the other eight do not.
	{
		const float xs[4] = {-kFloorHalf, geo.shadowRect[0], geo.shadowRect[2], kFloorHalf};
		const float zs[4] = {-kFloorHalf, geo.shadowRect[1], geo.shadowRect[3], kFloorHalf};
		float cells[9 * 12];
		int n = 0;
		auto cell = [&](int i, int j) {
			const float q[12] = {xs[i], zs[j], xs[i + 1], zs[j], xs[i + 1], zs[j + 1],
					     xs[i], zs[j], xs[i + 1], zs[j + 1], xs[i], zs[j + 1]};
			std::memcpy(cells + n * 12, q, sizeof q);
			++n;
		};
		cell(1, 1);
		for (int j = 0; j < 3; ++j)
			for (int i = 0; i < 3; ++i)
				if (i != 1 || j != 1)
					cell(i, j);
		glBindBuffer(GL_ARRAY_BUFFER, m.floorVbo);
		glBufferData(GL_ARRAY_BUFFER, sizeof cells, cells, GL_STREAM_DRAW);
		glBindVertexArray(m.floorVao);
		setLighting(m.floorProg);
		setFloat(m.floorProg, "u_y", 0.0f);
		glDrawArrays(GL_TRIANGLES, 0, 6);
		setLighting(m.floorPlainProg);
		setFloat(m.floorPlainProg, "u_y", 0.0f);
		glDrawArrays(GL_TRIANGLES, 6, 48);
	}


	glEnable(GL_BLEND);
	glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
	if (!geo.floorTriangles.empty()) {
		glDepthMask(GL_FALSE);
		setLighting(m.floorTintProg);
		setFloat(m.floorTintProg, "u_y", 0.003f);
		glUniform4fv(glGetUniformLocation(m.floorTintProg, "u_tint"), 1, geo.floorColour);
		glBindBuffer(GL_ARRAY_BUFFER, m.polyVbo);
		glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(geo.floorTriangles.size() * sizeof(float)),
			     geo.floorTriangles.data(), GL_STREAM_DRAW);
		glBindVertexArray(m.polyVao);
		glDrawArrays(GL_TRIANGLES, 0, GLsizei(geo.floorTriangles.size() / 3));
		glDepthMask(GL_TRUE);
	}
	if (!geo.overlays.empty()) {
		// Overlays show through the bodies: faint where hidden, then solid
		// where in front.
		glEnable(GL_CULL_FACE);
		setLighting(m.capsuleProg);
		glDepthMask(GL_FALSE);
		glDepthFunc(GL_GREATER);
		setFloat(m.capsuleProg, "u_alpha", 0.35f);
		m.drawCapsules(geo.overlays, frame.camera, target.height);
		glDepthMask(GL_TRUE);
		glDepthFunc(GL_LESS);
		setFloat(m.capsuleProg, "u_alpha", 1.0f);
		m.drawCapsules(geo.overlays, frame.camera, target.height);
	}
	glDisable(GL_BLEND);
	glDisable(GL_CULL_FACE);
	glBindVertexArray(0);

	HudLayout layout = m.hud->draw(frame, target);
	glBindFramebuffer(GL_FRAMEBUFFER, target.framebuffer);
	return layout;
}

OffscreenTarget::OffscreenTarget(int width, int height) : width_(width), height_(height)
{
	if (width < 1 || height < 1 || width > 8192 || height > 8192)
		throw RenderError("offscreen target: size " + std::to_string(width) + "x" + std::to_string(height) +
				  " outside 1..8192");
	glGenFramebuffers(1, &fbo_);
	glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
	glGenRenderbuffers(1, &colour_);
	glBindRenderbuffer(GL_RENDERBUFFER, colour_);
	glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
	glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_);
	glGenRenderbuffers(1, &depth_);
	glBindRenderbuffer(GL_RENDERBUFFER, depth_);
	glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
	glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
	GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
	glBindFramebuffer(GL_FRAMEBUFFER, 0);
	if (status != GL_FRAMEBUFFER_COMPLETE)
		throw RenderError("offscreen target: framebuffer incomplete (status " + hex(status) + ")");
}

OffscreenTarget::~OffscreenTarget()
{
	glDeleteFramebuffers(1, &fbo_);
	glDeleteRenderbuffers(1, &colour_);
	glDeleteRenderbuffers(1, &depth_);
}

Image OffscreenTarget::read() const
{
	Image img;
	read(img);
	return img;
}

void OffscreenTarget::read(Image &img) const
{
	if (img.width != width_ || img.height != height_ || img.rgba.size() != size_t(width_) * size_t(height_) * 4)
		img = Image(width_, height_);
	glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
	glReadBuffer(GL_COLOR_ATTACHMENT0);
	glPixelStorei(GL_PACK_ALIGNMENT, 1);
	glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
	// GL's rows run bottom to top: swap them in place.
	size_t row = size_t(width_) * 4;
	std::vector<uint8_t> tmp(row);
	for (int y = 0; y < height_ / 2; ++y) {
		uint8_t *a = img.at(0, y), *b = img.at(0, height_ - 1 - y);
		std::memcpy(tmp.data(), a, row);
		std::memcpy(a, b, row);
		std::memcpy(b, tmp.data(), row);
	}
}

HeadlessRenderer::HeadlessRenderer(int width, int height, const RendererOptions &options)
	: width_(width), height_(height)
{
	context_ = HeadlessContext::create();
	renderer_ = std::make_unique<Renderer>(options);
	target_ = std::make_unique<OffscreenTarget>(width, height);
}

HeadlessRenderer::~HeadlessRenderer()
{
	// GL objects go before the context that holds them, with it current.
	if (context_)
		context_->makeCurrent();
	target_.reset();
	renderer_.reset();
	context_.reset();
}

Image HeadlessRenderer::render(const Frame &frame, HudLayout *layout)
{
	Image img;
	render(frame, img, layout);
	return img;
}

void HeadlessRenderer::render(const Frame &frame, Image &into, HudLayout *layout)
{
	context_->makeCurrent(); // another HeadlessRenderer on this thread may have taken it
	HudLayout l = renderer_->draw(frame, target_->target());
	if (layout)
		*layout = l;
	target_->read(into);
}

void HeadlessRenderer::drawOnly(const Frame &frame)
{
	context_->makeCurrent();
	renderer_->draw(frame, target_->target());
	glFinish();
}

const std::string &HeadlessRenderer::description() const { return context_->description(); }

} // namespace doppel::render
