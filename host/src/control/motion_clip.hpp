// control/motion_clip.hpp - a system-generated motion: postures of our
// model at a fixed frame time, with the skeleton they were captured on,
// and how a clip is placed in the world to become a target.
#pragma once

#include <string>
#include <vector>

#include "control/tracking.hpp"

namespace doppel::control {

struct MotionClip {
	std::string name;
	double frameTime = 1.0 / 120.0;
	model::Skeleton skeleton;
	std::vector<Posture> frames;
	double duration() const { return frames.empty() ? 0.0 : frameTime * static_cast<double>(frames.size() - 1); }
	// Posture at time t (clamped to the clip), interpolated between frames.
	Posture posture(double t) const;
	// Posture and velocity at t (velocity zero outside the clip).
	Target sample(double t) const;
};

// A horizontal placement: world = Ry(yaw) * (p - from) * scale + to, for the
// root position (from, to on the floor: y is scaled, not shifted); the root
// orientation is turned by yaw. Joint rotations are unchanged.
struct Placement {
	double yaw = 0.0;
	Vec3 from{0.0}, to{0.0};
	double scale = 1.0;
	Vec3 point(const Vec3 &p) const;
	Vec3 vector(const Vec3 &v) const; // rotate and scale
	Target apply(const Target &t) const;
	Posture apply(const Posture &m) const;
};

// Placement taking a clip posture (feet/pelvis reference point and
// heading) onto a character's: reference point = pelvis on the floor.
Placement alignPostures(const model::Skeleton &clipSkel, const Posture &clipPosture,
			const model::Skeleton &charSkel, const Posture &charPosture);

// Rotation about +Y as a rotation vector.
inline Vec3 yawRotvec(double yaw) { return Vec3(0.0, yaw, 0.0); }

} // namespace doppel::control
