// render/camera_math.cpp - see camera_math.hpp.
#include "render/camera_math.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace doppel::render {

glm::dmat4 viewMatrix(const CameraView &c)
{
	// A degenerate view (target on the eye, up along the view) would give
	// NaNs: look along +Z, and pick another up.
	Vec3 dir = c.target - c.eye;
	if (!(glm::length(dir) > 1e-9))
		dir = Vec3(0.0, 0.0, 1.0);
	dir = glm::normalize(dir);
	Vec3 up = c.up;
	if (!(glm::length(glm::cross(dir, up)) > 1e-6 * std::max(1.0, glm::length(up))))
		up = std::abs(dir.y) < 0.9 ? Vec3(0.0, 1.0, 0.0) : Vec3(0.0, 0.0, 1.0);
	return glm::lookAt(c.eye, c.eye + dir, up);
}

glm::dmat4 projectionMatrix(const CameraView &c, double aspect)
{
	// Out-of-range values are clamped to something drawable.
	double fov = std::clamp(std::isfinite(c.fovYDeg) ? c.fovYDeg : 50.0, 1.0, 170.0);
	double n = std::isfinite(c.nearPlane) && c.nearPlane > 1e-4 ? c.nearPlane : 1e-4;
	double f = std::isfinite(c.farPlane) && c.farPlane > n * 1.001 ? c.farPlane : n * 1e5;
	return glm::perspective(glm::radians(fov), aspect, n, f);
}

std::optional<glm::dvec2> projectToPixel(const CameraView &c, int width, int height, const Vec3 &world)
{
	glm::dvec4 clip = projectionMatrix(c, double(width) / double(height)) * viewMatrix(c) * glm::dvec4(world, 1.0);
	if (!(clip.w > 0.0))
		return std::nullopt;
	glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
	if (ndc.z < -1.0 || ndc.z > 1.0)
		return std::nullopt;
	// NDC x = -1 is the left edge of pixel 0, +1 the right edge of the last.
	double px = (ndc.x * 0.5 + 0.5) * width - 0.5;
	double py = (0.5 - ndc.y * 0.5) * height - 0.5;
	return glm::dvec2(px, py);
}

} // namespace doppel::render
