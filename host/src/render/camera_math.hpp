// render/camera_math.hpp - view and projection matrices of a CameraView and
// the world-to-pixel mapping the renderer uses. Pure functions.
//
// Pixels: (0, 0) is the top-left pixel's centre, x to the right, y down, as
// in the images Renderer reads back.
#pragma once

#include <optional>

#include <glm/glm.hpp>

#include "render/frame.hpp"

namespace doppel::render {

// A degenerate view (target on the eye, up along the view direction) looks
// along +Z with another up instead of giving NaNs.
glm::dmat4 viewMatrix(const CameraView &c);
// OpenGL clip space (z in [-1, 1]); aspect = width / height. The field of
// view is clamped to 1..170 degrees, the planes to 0.1 mm < near < far.
glm::dmat4 projectionMatrix(const CameraView &c, double aspect);

// Pixel position of a world point in a width x height picture, or nullopt
// when the point is behind the eye or outside the near/far range. The
// result can lie outside the picture.
std::optional<glm::dvec2> projectToPixel(const CameraView &c, int width, int height, const Vec3 &world);

} // namespace doppel::render
