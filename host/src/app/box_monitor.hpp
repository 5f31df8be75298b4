// app/box_monitor.hpp - the HUD's box panel from what the receiver sees:
// marker frames per second, frames lost (the receiver's sequence gaps plus
// frames dropped in doppel-host's own hand-off), latency percentiles, and
// each camera's health from the per-camera status the box puts in every
// marker frame. Pure: fed frame times and statuses, asked for a status.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "io/receiver.hpp"
#include "render/frame.hpp"

namespace doppel::app {

// What one marker frame says about the cameras (wire enum
// doppel_cam_status per camera, blob counts).
struct CameraReport {
	std::vector<uint8_t> status;
	std::vector<uint8_t> blobs;
};

// The per-camera part of a wire marker frame.
CameraReport cameraReport(const doppel_marker_frame &f);

class BoxMonitor {
public:
	// windowSeconds: the span the rates are measured over.
	explicit BoxMonitor(double windowSeconds = 1.0) : window_(windowSeconds) {}

	// A marker frame arrived at host time arrivalNs.
	void frame(int64_t arrivalNs, const CameraReport &cams);
	// The box panel at host time nowNs: receiver statistics plus frames
	// dropped after the receiver (handoffDrops). A camera is ok when it
	// contributed to at least half the frames of the window.
	render::BoxStatus status(int64_t nowNs, const io::ReceiverStats &rx, uint64_t handoffDrops) const;

private:
	struct Sample {
		int64_t t;
		CameraReport cams;
	};
	double window_;
	std::deque<Sample> samples_;
};

} // namespace doppel::app
