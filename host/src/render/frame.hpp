// render/frame.hpp - everything the renderer draws, as plain data.
//
// The caller (doppel-host, doppel-render, the tests) fills one Frame per
// picture; Renderer::draw() turns it into pixels. Nothing here has
// behaviour: the renderer owns no game logic, no clocks and no state that
// changes what a frame shows. Units and frames follow DESIGN.md: metres,
// world frame right-handed, +Y up, floor at y = 0.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "model/human_model.hpp"

namespace doppel::render {

using model::Vec3;

// Linear RGB in [0, 1].
struct Colour {
	float r = 1.0f, g = 1.0f, b = 1.0f;
};

// One character: the skeleton's dimensions and the posed segments
// (model::forwardKinematics). It is drawn from model::collisionCapsules(),
// in its colour, or when it has none in avatarColour() / opponentColour()
// (blue and warm red: the two always look different unless told otherwise).
struct Character {
	model::Skeleton skeleton;
	model::Pose pose;
	std::optional<Colour> colour;
};

// A labelled marker as the box saw it. visible = seen in this frame;
// otherwise p is where it was last seen (drawn faint, or hidden when the
// caller has no position: set visible = false and hasPosition = false).
struct Marker {
	std::string label;
	Vec3 p{0.0};
	bool visible = true;
	bool hasPosition = true;
};

// A ground or body contact: point, unit normal and the normal force (N;
// 0 when unknown, which draws a short fixed-length arrow).
struct Contact {
	Vec3 p{0.0};
	Vec3 normal{0.0, 1.0, 0.0};
	double force = 0.0;
};

// A body part's blending weight, in [0, 1] (values outside are clamped
// when drawn). segments lists the model segments the part covers; the
// weights overlay tints them, the HUD draws one bar per part, in order.
struct PartWeight {
	std::string name;
	float value = 0.0f;
	std::vector<int> segments;
};

// Debug overlay data. Each kind is drawn only when its toggle in
// ViewOptions is on and its data is present.
struct Overlays {
	std::optional<Vec3> com;            // centre of mass, world
	std::optional<Vec3> xcom;           // extrapolated CoM; drawn on the floor (y ignored)
	std::vector<Vec3> supportPolygon;   // convex, on the floor (y ignored), either winding
	bool xcomInside = true;             // colours the polygon (green inside, red outside)
	std::vector<Contact> contacts;
	std::vector<PartWeight> weights;
};

// Health of one capture camera, as the box reports it.
struct CameraStatus {
	int id = 0;
	bool ok = false;       // streaming frames
	double fps = 0.0;
	int blobs = 0;         // blobs in the last frame
};

// Status of the capture box and the receiver.
struct BoxStatus {
	bool connected = false;
	double fps = 0.0;           // marker frames received per second
	uint64_t drops = 0;         // marker frames lost
	double latencyP50Ms = 0.0;  // box frame -> host, milliseconds
	double latencyP99Ms = 0.0;
	std::vector<CameraStatus> cameras;
};

// What the HUD shows. Strings are shown as given; empty ones are shown as "-".
struct HudValues {
	std::optional<BoxStatus> box; // no box panel when absent (playback)
	std::string walkState;      // e.g. "none", "right_leg_up"
	double walkSpeed = 0.0;     // m/s
	std::string reactionPhase;  // e.g. "none", "1", "transition"
	std::string reactionClip;   // clip name, empty when none
	// Performer calibration in progress: the step to show ("stand still,
	// arms relaxed") and its progress in [0, 1]. No prompt when absent.
	std::optional<std::string> calibrationPrompt;
	float calibrationProgress = 0.0f;
	// Lines added at the bottom of the HUD (key help, messages).
	std::vector<std::string> notes;
};

// Where the picture is taken from. FollowCamera (follow_camera.hpp) makes
// these; any other source works too.
struct CameraView {
	Vec3 eye{0.0, 2.2, -3.5};
	Vec3 target{0.0, 1.0, 0.0};
	Vec3 up{0.0, 1.0, 0.0};
	double fovYDeg = 50.0;
	double nearPlane = 0.05;
	double farPlane = 80.0;
	bool firstPerson = false; // hides the avatar's head
};

// Toggles. All overlays start off; the HUD starts on.
struct ViewOptions {
	bool markers = false;
	bool balance = false;  // XcoM, CoM and the support polygon
	bool contacts = false;
	bool weights = false;  // tint the avatar's parts by their weights
	bool hud = true;
	bool markerLabels = true; // with the markers overlay: their labels
};

// One picture.
struct Frame {
	Character avatar;
	std::optional<Character> opponent;
	std::vector<Marker> markers;
	Overlays overlays;
	HudValues hud;
	CameraView camera;
	ViewOptions view;
};

// The default colours of the avatar (blue) and of the opponent (warm red).
inline Colour avatarColour() { return Colour{0.22f, 0.50f, 0.92f}; }
inline Colour opponentColour() { return Colour{0.88f, 0.30f, 0.20f}; }

} // namespace doppel::render
