// render/follow_camera.hpp - the player's view: a third-person camera behind
// and above the avatar that follows it smoothly and keeps both characters in
// the picture, and a first-person view from the avatar's eyes.
//
// Pure: no GL, no clock. The caller passes the time step; the same inputs
// give the same views. Smoothing is exponential with time constants, exact
// for any step (a step of dt twice equals a step of 2 dt for a still
// subject), so the view does not depend on the frame rate.
#pragma once

#include <optional>
#include <vector>

#include "render/frame.hpp"

namespace doppel::render {

enum class CameraMode { ThirdPerson, FirstPerson };

struct FollowCameraConfig {
	double minDistance = 3.0;     // m from the look target to the eye, at least
	double pitchDeg = 14.0;       // looking down by this much
	double lookHeight = 1.05;     // m above the floor: height of the look target
	double opponentBias = 0.45;   // 0: look at the avatar; 1: at the centre of all kept points
	double fovYDeg = 50.0;
	double aspect = 16.0 / 9.0;   // width / height of the picture
	double margin = 0.85;         // kept points stay within this fraction of the half-extents
	double headingTau = 0.45;     // s, time constant of turning behind the avatar
	double targetTau = 0.20;      // s, of the look target following
	double zoomOutTau = 0.12;     // s, of pulling back to fit (fast: nobody leaves the picture)
	double zoomInTau = 0.90;      // s, of coming back in (slow: no pumping)
	double firstPersonTau = 0.06; // s, of the first-person look direction
};

// What the camera follows, in world coordinates.
struct FollowSubject {
	Vec3 avatarRoot{0.0};       // pelvis
	double avatarHeading = 0.0; // yaw about +Y, 0 = facing +Z, positive turns +Z towards +X
	Vec3 headPosition{0.0, 1.5, 0.0};
	model::Quat headRotation{1.0, 0.0, 0.0, 0.0};
	std::vector<Vec3> keepInView; // points that must stay in the picture (both characters)
};

// Yaw of a pose's pelvis forward axis (+Z of the pelvis frame) in the floor
// plane; 0 when the pelvis faces straight up or down.
double headingOf(const model::Pose &pose);
// The subject for an avatar and an optional opponent: the avatar's pelvis,
// heading and head, and the capsule end points of both (padded by their radii).
FollowSubject subjectOf(const Character &avatar, const Character *opponent);

class FollowCamera {
public:
	explicit FollowCamera(const FollowCameraConfig &config = {});

	CameraMode mode() const { return mode_; }
	void setMode(CameraMode m);
	void toggleMode() { setMode(mode_ == CameraMode::ThirdPerson ? CameraMode::FirstPerson : CameraMode::ThirdPerson); }
	void setAspect(double aspect) { config_.aspect = aspect; }
	const FollowCameraConfig &config() const { return config_; }
	// The next update() jumps to the framing instead of moving towards it.
	void reset() { have_ = false; }

	// Advance by dt seconds (>= 0; 0 changes nothing but the first call)
	// and return the view.
	CameraView update(const FollowSubject &s, double dt);

	// The framing update() moves towards, without smoothing (for tests and
	// for callers that want no lag).
	CameraView framing(const FollowSubject &s) const;

private:
	struct ThirdState {
		double heading;
		Vec3 target;
		double distance;
	};
	ThirdState desiredThird(const FollowSubject &s, double heading) const;
	double fitDistance(const FollowSubject &s, double heading, const Vec3 &target) const;
	CameraView thirdView(const ThirdState &st) const;
	CameraView firstView(const Vec3 &eye, const Vec3 &dir) const;
	static Vec3 firstEye(const FollowSubject &s);
	static Vec3 firstDir(const FollowSubject &s);

	FollowCameraConfig config_;
	CameraMode mode_ = CameraMode::ThirdPerson;
	bool have_ = false;
	ThirdState third_{0.0, Vec3(0.0), 0.0};
	Vec3 fpDir_{0.0, 0.0, 1.0};
};

} // namespace doppel::render
