// render/scene_geometry.hpp - what the renderer sends to the GPU, worked out
// from a Frame on the CPU: the capsule mesh, one instance per capsule-shaped
// thing (body segments, markers, overlay spheres and sticks) and the floor
// polygons. Pure functions; the GL side (renderer.cpp) only uploads them.
#pragma once

#include <cstdint>
#include <vector>

#include "render/frame.hpp"

namespace doppel::render {

// A unit capsule around +Y: each vertex has a unit direction (the normal)
// and end = 0 (the sphere at a) or 1 (the sphere at b). The vertex shader
// places it at mix(a, b, end) + radius * basis * dir, so one mesh draws
// every capsule and sphere whatever its length and radius.
struct CapsuleMesh {
	struct Vertex {
		float dir[3];
		float end;
	};
	std::vector<Vertex> vertices;
	std::vector<uint32_t> indices; // triangles, counter-clockwise seen from outside
};
// slices around the axis (>= 3), stacks per half-sphere (>= 1).
CapsuleMesh makeCapsuleMesh(int slices, int stacks);

// One capsule to draw. colour is linear RGB; emissive in [0, 1] mixes
// shading towards the flat colour (overlays are drawn mostly flat).
struct CapsuleInstance {
	float a[3];
	float b[3];
	float radius;
	float colour[3];
	float emissive;
};

// Which pass draws an instance: the bodies cast shadows and are depth
// tested; overlays are drawn on top (a faint pass where hidden).
struct SceneGeometry {
	std::vector<CapsuleInstance> bodies;
	std::vector<CapsuleInstance> overlays;
	// Translucent triangles on the floor (support polygon): x, y, z per
	// vertex, three vertices per triangle, one colour.
	std::vector<float> floorTriangles;
	float floorColour[4] = {0, 0, 0, 0};
	// Floor rectangle (x0, z0, x1, z1) where the bodies' shadows can fall,
	// within the +-40 m floor.
	float shadowRect[4] = {-1, -1, 1, 1};
};

// Unit direction towards the key light (from the upper left behind the
// player, who faces +Z).
constexpr float kLightDir[3] = {0.3909f, 0.8687f, -0.3041f};

// Per character: 20 segment capsules and a dark visor across the front of
// the head (none of them for the avatar's head in first person: 19, no
// visor). Segment colour: the base colour, the left side lighter than the
// right, the head a little lighter still, then tinted by the part weights
// when the weights overlay is on.
// Capsules with non-finite ends or radius are left out (and the support
// polygon when any of its points is not finite).
SceneGeometry buildSceneGeometry(const Frame &frame);

// Levels of detail of the capsule mesh, coarsest first: slices around and
// stacks per half-sphere. A level's outline strays from the true capsule by
// radius * (1 - cos(pi / slices)).
struct CapsuleLevel {
	int slices, stacks;
	float maxPixels; // the largest on-screen radius it is used for
};
// 8 x 2 up to 6.5 px of radius, 12 x 3 up to 14.5 px (both stray under
// 0.5 px), 16 x 4 beyond.
constexpr CapsuleLevel kCapsuleLevels[] = {{8, 2, 6.5f}, {12, 3, 14.5f}, {16, 4, 1e30f}};
constexpr int kCapsuleLevelCount = 3;

// The level for a capsule seen by `camera` in a picture `height` pixels
// high: from its radius in pixels at its nearer end. An end at or behind
// the eye gets the finest level.
int capsuleLevel(const CapsuleInstance &k, const CameraView &camera, int height);

// Colour of a weight on the overlay ramp (0: cool grey, 1: orange).
Colour weightColour(float w);

} // namespace doppel::render
