// render/camera_math.cpp - see camera_math.hpp.
#include "render/camera_math.hpp"

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace doppel::render {

glm::dmat4 viewMatrix(const CameraView &c)
{
	return glm::lookAt(c.eye, c.target, c.up);
}

glm::dmat4 projectionMatrix(const CameraView &c, double aspect)
{
	return glm::perspective(glm::radians(c.fovYDeg), aspect, c.nearPlane, c.farPlane);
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
