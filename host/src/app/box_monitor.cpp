#include "app/box_monitor.hpp"

#include <algorithm>

namespace doppel::app {

CameraReport cameraReport(const doppel_marker_frame &f)
{
	CameraReport r;
	const int n = std::min<int>(f.camera_count, DOPPEL_WIRE_MAX_CAMERAS);
	r.status.assign(f.camera_status, f.camera_status + n);
	r.blobs.assign(f.camera_blob_count, f.camera_blob_count + n);
	return r;
}

void BoxMonitor::frame(int64_t arrivalNs, const CameraReport &cams)
{
	samples_.push_back(Sample{arrivalNs, cams});
	const int64_t keep = static_cast<int64_t>(window_ * 1e9);
	while (!samples_.empty() && samples_.front().t < arrivalNs - keep)
		samples_.pop_front();
}

render::BoxStatus BoxMonitor::status(int64_t nowNs, const io::ReceiverStats &rx, uint64_t handoffDrops) const
{
	render::BoxStatus b;
	const int64_t from = nowNs - static_cast<int64_t>(window_ * 1e9);
	size_t cams = 0, inWindow = 0;
	for (const Sample &s : samples_)
		if (s.t >= from) {
			++inWindow;
			cams = std::max(cams, s.cams.status.size());
		}
	b.connected = inWindow > 0;
	b.fps = static_cast<double>(inWindow) / window_;
	b.drops = rx.lost + rx.overflow + handoffDrops;
	b.latencyP50Ms = rx.latencyP50Ms;
	b.latencyP99Ms = rx.latencyP99Ms;
	for (size_t c = 0; c < cams; ++c) {
		render::CameraStatus cs;
		cs.id = static_cast<int>(c);
		size_t used = 0;
		for (const Sample &s : samples_) {
			if (s.t < from || c >= s.cams.status.size())
				continue;
			if (s.cams.status[c] == DOPPEL_CAM_CONTRIBUTED)
				++used;
			cs.blobs = s.cams.blobs[c];
		}
		cs.fps = static_cast<double>(used) / window_;
		cs.ok = inWindow > 0 && 2 * used >= inWindow;
		b.cameras.push_back(cs);
	}
	return b;
}

} // namespace doppel::app
