// render/scene_geometry.cpp - see scene_geometry.hpp.
#include "render/scene_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace doppel::render {

namespace {

constexpr double kPi = 3.14159265358979323846;

CapsuleInstance instance(const Vec3 &a, const Vec3 &b, double radius, Colour c, float emissive)
{
	CapsuleInstance k;
	k.a[0] = float(a.x), k.a[1] = float(a.y), k.a[2] = float(a.z);
	k.b[0] = float(b.x), k.b[1] = float(b.y), k.b[2] = float(b.z);
	k.radius = float(radius);
	k.colour[0] = c.r, k.colour[1] = c.g, k.colour[2] = c.b;
	k.emissive = emissive;
	return k;
}

Colour scale(Colour c, float s) { return Colour{std::min(1.0f, c.r * s), std::min(1.0f, c.g * s), std::min(1.0f, c.b * s)}; }

Colour mix(Colour a, Colour b, float t)
{
	return Colour{a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

bool isLeft(int s)
{
	return (s >= model::kLClavicle && s <= model::kLHand) || (s >= model::kLThigh && s <= model::kLToe);
}

bool isRight(int s)
{
	return (s >= model::kRClavicle && s <= model::kRHand) || (s >= model::kRThigh && s <= model::kRToe);
}

void addCharacter(SceneGeometry &g, const Character &c, Colour fallback, bool hideHead,
		  const std::vector<PartWeight> *weights)
{
	std::array<model::Capsule, model::kSegmentCount> caps = model::collisionCapsules(c.skeleton, c.pose);
	std::array<float, model::kSegmentCount> w;
	w.fill(-1.0f);
	if (weights)
		for (const PartWeight &p : *weights)
			for (int s : p.segments)
				if (s >= 0 && s < model::kSegmentCount)
					w[size_t(s)] = std::clamp(p.value, 0.0f, 1.0f);
	for (int s = 0; s < model::kSegmentCount; ++s) {
		if (hideHead && s == model::kHead)
			continue;
		Colour col = c.colour.value_or(fallback);
		if (isLeft(s))
			col = scale(col, 1.22f);
		else if (isRight(s))
			col = scale(col, 0.86f);
		else if (s == model::kHead)
			col = scale(col, 1.12f);
		if (w[size_t(s)] >= 0.0f)
			col = mix(col, weightColour(w[size_t(s)]), 0.8f);
		const model::Capsule &k = caps[size_t(s)];
		g.bodies.push_back(instance(k.a, k.b, k.radius, col, 0.0f));
	}
	if (!hideHead) {
		// A dark visor band across the front of the head, so which way a
		// character looks reads from any side.
		const model::Capsule &h = caps[model::kHead];
		const model::Quat &q = c.pose.rotation[model::kHead];
		double up = 0.55 * glm::length(c.skeleton.tip[model::kHead]), r = h.radius;
		Vec3 centre = c.pose.position[model::kHead] + q * Vec3(0.0, up, 0.78 * r);
		Vec3 half = q * Vec3(0.42 * r, 0.0, 0.0);
		g.bodies.push_back(instance(centre - half, centre + half, 0.28 * r, Colour{0.06f, 0.07f, 0.09f}, 0.0f));
	}
}

Vec3 onFloor(const Vec3 &p, double y) { return Vec3(p.x, y, p.z); }

} // namespace

CapsuleMesh makeCapsuleMesh(int slices, int stacks)
{
	slices = std::max(3, slices);
	stacks = std::max(1, stacks);
	CapsuleMesh m;
	// Rings from the bottom pole (end 0) to the equator, the same equator
	// again at end 1 (the cylinder between), then up to the top pole.
	int rings = 2 * (stacks + 1);
	for (int r = 0; r < rings; ++r) {
		bool top = r > stacks;
		int k = top ? r - (stacks + 1) : r;       // 0..stacks within the half
		double lat = top ? (double(k) / stacks) * (kPi / 2) : -(kPi / 2) + (double(k) / stacks) * (kPi / 2);
		double y = std::sin(lat), rr = std::cos(lat);
		for (int s = 0; s <= slices; ++s) {
			double lon = 2.0 * kPi * double(s) / slices;
			CapsuleMesh::Vertex v;
			v.dir[0] = float(rr * std::cos(lon));
			v.dir[1] = float(y);
			v.dir[2] = float(-rr * std::sin(lon));
			v.end = top ? 1.0f : 0.0f;
			m.vertices.push_back(v);
		}
	}
	uint32_t row = uint32_t(slices + 1);
	for (int r = 0; r + 1 < rings; ++r)
		for (int s = 0; s < slices; ++s) {
			uint32_t i0 = uint32_t(r) * row + uint32_t(s), i1 = i0 + 1, i2 = i0 + row, i3 = i2 + 1;
			// Ring r is below ring r + 1; longitude grows counter-clockwise
			// seen from +Y, so (i0, i1, i3) faces outwards.
			m.indices.insert(m.indices.end(), {i0, i1, i3, i0, i3, i2});
		}
	return m;
}

int capsuleLevel(const CapsuleInstance &k, const CameraView &camera, int height)
{
	Vec3 fwd = camera.target - camera.eye;
	double len = glm::length(fwd);
	if (!(len > 1e-9) || !std::isfinite(camera.fovYDeg))
		return kCapsuleLevelCount - 1;
	fwd /= len;
	double fov = std::clamp(camera.fovYDeg, 1.0, 170.0);
	double focal = 0.5 * double(height) / std::tan(fov * kPi / 360.0);
	double nearest = std::min(glm::dot(Vec3(k.a[0], k.a[1], k.a[2]) - camera.eye, fwd),
				  glm::dot(Vec3(k.b[0], k.b[1], k.b[2]) - camera.eye, fwd));
	if (!(nearest > 1e-3))
		return kCapsuleLevelCount - 1;
	double pixels = double(k.radius) * focal / nearest;
	for (int i = 0; i < kCapsuleLevelCount; ++i)
		if (pixels <= double(kCapsuleLevels[i].maxPixels))
			return i;
	return kCapsuleLevelCount - 1;
}

Colour weightColour(float w)
{
	w = std::clamp(w, 0.0f, 1.0f);
	return mix(Colour{0.55f, 0.58f, 0.62f}, Colour{1.0f, 0.62f, 0.10f}, w);
}

SceneGeometry buildSceneGeometry(const Frame &f)
{
	SceneGeometry g;
	const ViewOptions &v = f.view;
	addCharacter(g, f.avatar, avatarColour(), f.camera.firstPerson, v.weights ? &f.overlays.weights : nullptr);
	if (f.opponent)
		addCharacter(g, *f.opponent, opponentColour(), false, nullptr);

	if (v.markers)
		for (const Marker &m : f.markers) {
			if (!m.hasPosition)
				continue;
			if (m.visible)
				g.overlays.push_back(instance(m.p, m.p, 0.022, Colour{1.0f, 0.92f, 0.15f}, 0.75f));
			else
				g.overlays.push_back(instance(m.p, m.p, 0.015, Colour{0.45f, 0.45f, 0.48f}, 0.6f));
		}
	if (v.balance) {
		const Overlays &o = f.overlays;
		const double y = 0.004;
		if (o.supportPolygon.size() >= 2) {
			Colour edge = o.xcomInside ? Colour{0.15f, 0.85f, 0.35f} : Colour{0.95f, 0.22f, 0.18f};
			size_t n = o.supportPolygon.size();
			for (size_t i = 0; i < n; ++i)
				g.overlays.push_back(instance(onFloor(o.supportPolygon[i], y),
							      onFloor(o.supportPolygon[(i + 1) % n], y), 0.008, edge, 0.8f));
			if (n >= 3) {
				Vec3 p0 = onFloor(o.supportPolygon[0], y);
				for (size_t i = 1; i + 1 < n; ++i) {
					Vec3 p1 = onFloor(o.supportPolygon[i], y), p2 = onFloor(o.supportPolygon[i + 1], y);
					for (const Vec3 &p : {p0, p1, p2}) {
						g.floorTriangles.push_back(float(p.x));
						g.floorTriangles.push_back(float(p.y));
						g.floorTriangles.push_back(float(p.z));
					}
				}
				g.floorColour[0] = edge.r, g.floorColour[1] = edge.g, g.floorColour[2] = edge.b;
				g.floorColour[3] = 0.28f;
			}
		}
		if (o.com) {
			Vec3 c = *o.com;
			g.overlays.push_back(instance(c, c, 0.035, Colour{0.95f, 0.95f, 0.95f}, 0.7f));
			g.overlays.push_back(instance(c, onFloor(c, y), 0.006, Colour{0.95f, 0.95f, 0.95f}, 0.7f));
		}
		if (o.xcom) {
			Vec3 x = onFloor(*o.xcom, 0.02);
			g.overlays.push_back(instance(x, x, 0.03, Colour{0.95f, 0.20f, 0.85f}, 0.8f));
			if (o.com)
				g.overlays.push_back(instance(onFloor(*o.com, y), onFloor(*o.xcom, y), 0.006,
							      Colour{0.95f, 0.20f, 0.85f}, 0.8f));
		}
	}
	if (v.contacts)
		for (const Contact &c : f.overlays.contacts) {
			double len = c.force > 0.0 ? std::clamp(c.force / 1500.0, 0.05, 0.6) : 0.15;
			Vec3 n = c.normal;
			double nl = glm::length(n);
			n = nl > 1e-9 ? n / nl : Vec3(0.0, 1.0, 0.0);
			g.overlays.push_back(instance(c.p, c.p, 0.025, Colour{0.10f, 0.85f, 0.95f}, 0.8f));
			g.overlays.push_back(instance(c.p, c.p + n * len, 0.008, Colour{0.10f, 0.85f, 0.95f}, 0.8f));
		}

	// Non-finite input (a diverged simulation, a bad file) is dropped here
	// rather than poisoning the shadow fit and the floor for the whole frame.
	auto bad = [](const CapsuleInstance &k) {
		return !(std::isfinite(k.a[0]) && std::isfinite(k.a[1]) && std::isfinite(k.a[2]) && std::isfinite(k.b[0]) &&
			 std::isfinite(k.b[1]) && std::isfinite(k.b[2]) && std::isfinite(k.radius) && k.radius >= 0.0f);
	};
	g.bodies.erase(std::remove_if(g.bodies.begin(), g.bodies.end(), bad), g.bodies.end());
	g.overlays.erase(std::remove_if(g.overlays.begin(), g.overlays.end(), bad), g.overlays.end());
	for (float v : g.floorTriangles)
		if (!std::isfinite(v)) {
			g.floorTriangles.clear();
			break;
		}

	// Shadow footprint: every body end point and where the light ray
	// through it meets the floor, padded by its radius and the blur.
	float lo[2] = {1e9f, 1e9f}, hi[2] = {-1e9f, -1e9f};
	for (const CapsuleInstance &k : g.bodies)
		for (const float *p : {k.a, k.b}) {
			float t = std::max(0.0f, p[1]) / kLightDir[1];
			float pts[2][2] = {{p[0], p[2]}, {p[0] - kLightDir[0] * t, p[2] - kLightDir[2] * t}};
			for (auto &q : pts)
				for (int c = 0; c < 2; ++c) {
					lo[c] = std::min(lo[c], q[c] - k.radius);
					hi[c] = std::max(hi[c], q[c] + k.radius);
				}
		}
	if (g.bodies.empty())
		lo[0] = lo[1] = -1.0f, hi[0] = hi[1] = 1.0f;
	const float margin = 0.3f, limit = 39.0f;
	g.shadowRect[0] = std::clamp(lo[0] - margin, -limit, limit - 0.1f);
	g.shadowRect[1] = std::clamp(lo[1] - margin, -limit, limit - 0.1f);
	g.shadowRect[2] = std::clamp(hi[0] + margin, g.shadowRect[0] + 0.1f, limit);
	g.shadowRect[3] = std::clamp(hi[1] + margin, g.shadowRect[1] + 0.1f, limit);
	return g;
}

} // namespace doppel::render
