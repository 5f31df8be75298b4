#include "io/receiver.hpp"

#include <algorithm>
#include <arpa/inet.h>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "doppel/wire.hpp"
#include "io/input_error.hpp"
#include "io/json_util.hpp"
#include "solve/frame_limits.hpp"

namespace doppel::io {

using json_util::shortNumber;

namespace {
constexpr int32_t kRestartGap = 1000;      // sequence jump that may be a restart
constexpr uint32_t kRestartMaxStep = 3;    // gap allowed between restart candidates
constexpr size_t kReleasedMemory = 4096;   // released sequences remembered (duplicate vs late)
constexpr uint64_t kNoSequence = UINT64_MAX;
constexpr uint64_t kMaxTimeNs = static_cast<uint64_t>(solve::kMaxFrameTime * 1e9);
// Exposure-time step a frame may take per sequence number (a box runs at
// 1 fps or faster), and on top of it a pause of the stream.
constexpr uint64_t kMaxPeriodNs = 1'000'000'000;
constexpr uint64_t kMaxPauseNs = 60'000'000'000;
} // namespace

std::vector<int> wireLabels(const solve::MarkerSet &set)
{
	std::vector<int> ids;
	for (const auto &m : set.markers)
		if (m.wireId >= 0)
			ids.push_back(m.wireId);
	return ids;
}

std::optional<Endpoint> parseEndpoint(const std::string &s)
{
	std::string host = s, port;
	size_t colon = s.find(':');
	if (colon != std::string::npos) {
		host = s.substr(0, colon);
		port = s.substr(colon + 1);
	}
	in_addr a{};
	if (inet_pton(AF_INET, host.c_str(), &a) != 1)
		return std::nullopt;
	Endpoint e;
	e.address = ntohl(a.s_addr);
	if (!port.empty()) {
		char *end = nullptr;
		long p = std::strtol(port.c_str(), &end, 10);
		if (*end != '\0' || p < 1 || p > 65535)
			return std::nullopt;
		e.port = static_cast<uint16_t>(p);
	}
	return e;
}

std::string formatEndpoint(const Endpoint &e)
{
	in_addr a{};
	a.s_addr = htonl(e.address);
	char buf[INET_ADDRSTRLEN] = {};
	inet_ntop(AF_INET, &a, buf, sizeof buf);
	return std::string(buf) + ":" + std::to_string(e.port);
}

ReceiverCore::ReceiverCore(ReceiverOptions options) : options_(std::move(options))
{
	options_.jitterFrames = std::max(0, options_.jitterFrames);
	options_.offsetWindow = std::max(1, options_.offsetWindow);
	options_.latencyWindow = std::max(1, options_.latencyWindow);
	options_.restartConfirm = std::max(1, options_.restartConfirm);
	options_.maxBuffered = std::max(1, options_.maxBuffered);
	boxId_ = options_.boxId;
	released_.assign(kReleasedMemory, kNoSequence);
}

bool ReceiverCore::allowed(const Endpoint &from) const
{
	for (const Endpoint &e : options_.allowed)
		if (e.address == from.address && (e.port == 0 || e.port == from.port))
			return true;
	return false;
}

std::string ReceiverCore::checkFrame(const doppel_marker_frame &f)
{
	using solve::kMaxCoordinate;
	using solve::kMaxResidualMm;
	using solve::withinRange;
	if (f.t_exposure_ns > kMaxTimeNs)
		return "t_exposure_ns " + std::to_string(f.t_exposure_ns) + " beyond the " +
		       std::to_string(kMaxTimeNs) + " ns the readers accept";
	auto position = [&](const float *p, const std::string &what) -> std::string {
		for (int k = 0; k < 3; ++k)
			if (!withinRange(p[k], -kMaxCoordinate, kMaxCoordinate))
				return what + ".p[" + std::to_string(k) + "] " + shortNumber(p[k]) +
				       " outside +-" + shortNumber(kMaxCoordinate) + " m";
		return "";
	};
	int nm = std::min<int>(f.marker_count, DOPPEL_WIRE_MAX_MARKERS);
	for (int i = 0; i < nm; ++i) {
		std::string what = "markers[" + std::to_string(i) + "]";
		std::string p = position(f.markers[i].position, what);
		if (!p.empty())
			return p;
		if (!withinRange(f.markers[i].residual_mm, 0.0, kMaxResidualMm))
			return what + ".residual_mm " + shortNumber(f.markers[i].residual_mm) + " out of range";
	}
	int ns = std::min<int>(f.segment_count, DOPPEL_WIRE_MAX_SEGMENTS);
	for (int i = 0; i < ns; ++i) {
		std::string p = position(f.segments[i].position, "segments[" + std::to_string(i) + "]");
		if (!p.empty())
			return p;
	}
	return "";
}

void ReceiverCore::countLabels(const doppel_marker_frame &f)
{
	if (options_.knownLabels.empty())
		return;
	int nm = std::min<int>(f.marker_count, DOPPEL_WIRE_MAX_MARKERS);
	bool duplicate = false;
	for (int i = 0; i < nm; ++i) {
		int l = f.markers[i].label;
		if (l == DOPPEL_WIRE_LABEL_NONE)
			continue;
		if (std::find(options_.knownLabels.begin(), options_.knownLabels.end(), l) ==
		    options_.knownLabels.end())
			++stats_.badLabels;
		for (int j = 0; j < i; ++j)
			duplicate = duplicate || f.markers[j].label == l;
	}
	if (duplicate)
		++stats_.duplicateLabels;
}

bool ReceiverCore::feed(const uint8_t *data, size_t len, const Endpoint &from, int64_t arrivalNs)
{
	++stats_.datagrams;
	if (!allowed(from)) {
		++stats_.rejectedSource;
		stats_.lastError = "receiver: datagram from " + formatEndpoint(from) + " rejected: source not allowed";
		return false;
	}
	auto msg = std::make_unique<wire::Message<doppel_marker_frame>>();
	wire::DecodeError err = wire::decode(data, len, *msg);
	if (err) {
		++stats_.badPackets;
		stats_.lastError = "receiver: bad packet from " + formatEndpoint(from) + ": " + err.describe();
		return false;
	}
	const uint32_t seq = msg->header.sequence;
	const uint64_t t = msg->body.t_exposure_ns;
	const std::string at = "receiver: frame " + std::to_string(seq) + " from box " +
			       std::to_string(msg->header.box_id) + " dropped: ";
	if (boxId_ >= 0 && msg->header.box_id != boxId_) {
		++stats_.otherBox;
		stats_.lastError = at + "following box " + std::to_string(boxId_);
		return false;
	}
	std::string problem = checkFrame(msg->body);
	if (!problem.empty()) {
		++stats_.badFrames;
		stats_.lastError = at + problem;
		return false;
	}
	ReceivedFrame rf;
	rf.header = msg->header;
	rf.frame = std::make_unique<doppel_marker_frame>(msg->body);
	rf.arrivalNs = arrivalNs;
	if (!started_) {
		started_ = true;
		boxId_ = msg->header.box_id;
		nextSeq_ = newestSeq_ = seq;
		newestTime_ = t;
		accept(std::move(rf));
		return true;
	}
	// Sequence arithmetic modulo 2^32: "before" means within 2^31 behind.
	int32_t pastNewest = static_cast<int32_t>(seq - newestSeq_);
	int32_t ahead = static_cast<int32_t>(seq - nextSeq_);
	if (pastNewest > kRestartGap || ahead < -kRestartGap)
		return considerRestart(std::move(rf));
	// A number behind the newest with a later exposure time is not a late
	// packet but a sender counting again from a lower number on the same
	// clock (doppel-capd restarted: its sequence starts at 0). Believed only
	// as a confirmed restart, like a far jump.
	if (pastNewest < 0 && t > newestTime_)
		return considerRestart(std::move(rf));
	if (!candidates_.empty()) {
		// The old sequence goes on: what looked like a new one was not.
		stats_.rejectedRestarts += candidates_.size();
		candidates_.clear();
		stats_.lastError = "receiver: box " + std::to_string(boxId_) +
				   ": datagrams far off the sequence ignored, the stream goes on";
	}
	// The exposure time must fit the sequence: later numbers, later times,
	// and not further on than the box's slowest frame rate and a pause.
	bool timeFits = pastNewest > 0 ? t > newestTime_ &&
						 t - newestTime_ <= static_cast<uint64_t>(pastNewest) * kMaxPeriodNs + kMaxPauseNs
			: pastNewest < 0       ? t < newestTime_
					       : t == newestTime_;
	if (!timeFits) {
		++stats_.badFrames;
		stats_.lastError = at + "t_exposure_ns " + std::to_string(t) + " does not fit frame " +
				   std::to_string(newestSeq_) + "'s " + std::to_string(newestTime_);
		return false;
	}
	if (ahead < 0) {
		if (released_[seq % kReleasedMemory] == seq)
			++stats_.duplicates;
		else
			++stats_.late;
		return false;
	}
	if (buffer_.count(seq)) {
		++stats_.duplicates;
		return false;
	}
	if (static_cast<int>(buffer_.size()) >= options_.maxBuffered) {
		++stats_.overflow;
		stats_.lastError = at + std::to_string(buffer_.size()) + " frames unreleased (pop() not called)";
		return false;
	}
	if (pastNewest > 0) {
		newestSeq_ = seq;
		newestTime_ = t;
	}
	accept(std::move(rf));
	return true;
}

bool ReceiverCore::considerRestart(ReceivedFrame &&rf)
{
	if (!candidates_.empty()) {
		const ReceivedFrame &last = candidates_.back();
		uint32_t step = rf.header.sequence - last.header.sequence;
		uint64_t t = rf.frame->t_exposure_ns, lastT = last.frame->t_exposure_ns;
		bool continues = step >= 1 && step <= kRestartMaxStep && t > lastT &&
				 t - lastT <= static_cast<uint64_t>(step) * kMaxPeriodNs;
		if (!continues) {
			stats_.rejectedRestarts += candidates_.size();
			candidates_.clear();
		}
	}
	candidates_.push_back(std::move(rf));
	if (static_cast<int>(candidates_.size()) < options_.restartConfirm)
		return false;
	// Confirmed: the old sequence fell silent while a new one went on. What
	// the old stream still holds is released first, then the new one starts.
	++stats_.restarts;
	stats_.lastError = "receiver: box " + std::to_string(boxId_) + " restarted: sequence " +
			   std::to_string(newestSeq_) + " -> " + std::to_string(candidates_.front().header.sequence);
	while (!buffer_.empty())
		ready_.push_back(release(oldest()));
	offsets_.clear(); // a new sequence may come with a new box clock
	released_.assign(kReleasedMemory, kNoSequence);
	nextSeq_ = candidates_.front().header.sequence;
	newestSeq_ = candidates_.back().header.sequence;
	newestTime_ = candidates_.back().frame->t_exposure_ns;
	for (ReceivedFrame &c : candidates_)
		accept(std::move(c));
	candidates_.clear();
	return true;
}

void ReceiverCore::accept(ReceivedFrame &&rf)
{
	countLabels(*rf.frame);
	++stats_.frames;
	// Clock offset: arrival - t_sent is offset + network delay; the minimum
	// over a window removes most of the delay.
	int64_t off = rf.arrivalNs - static_cast<int64_t>(rf.frame->t_sent_ns);
	offsets_.push_back(off);
	if (static_cast<int>(offsets_.size()) > options_.offsetWindow)
		offsets_.pop_front();
	stats_.clockOffsetNs = *std::min_element(offsets_.begin(), offsets_.end());
	stats_.haveOffset = true;
	double latMs = static_cast<double>(rf.arrivalNs - stats_.clockOffsetNs -
					   static_cast<int64_t>(rf.frame->t_exposure_ns)) * 1e-6;
	latencies_.push_back(latMs);
	if (static_cast<int>(latencies_.size()) > options_.latencyWindow)
		latencies_.pop_front();
	latencySum_ += latMs;
	++latencyCount_;
	stats_.latencyMaxMs = std::max(stats_.latencyMaxMs, latMs);
	uint32_t seq = rf.header.sequence;
	buffer_.emplace(seq, std::move(rf));
}

std::map<uint32_t, ReceivedFrame>::iterator ReceiverCore::oldest()
{
	// Oldest = nearest ahead of nextSeq_ modulo 2^32 (map order is numeric,
	// which is wrong when the sequence wraps inside the buffer).
	auto best = buffer_.begin();
	for (auto it = buffer_.begin(); it != buffer_.end(); ++it)
		if (static_cast<uint32_t>(it->first - nextSeq_) < static_cast<uint32_t>(best->first - nextSeq_))
			best = it;
	return best;
}

ReceivedFrame ReceiverCore::release(std::map<uint32_t, ReceivedFrame>::iterator it)
{
	// Everything between the expected sequence and this one never came.
	stats_.lost += static_cast<uint32_t>(it->first - nextSeq_);
	ReceivedFrame out = std::move(it->second);
	nextSeq_ = it->first + 1;
	released_[it->first % kReleasedMemory] = it->first;
	buffer_.erase(it);
	return out;
}

std::optional<ReceivedFrame> ReceiverCore::pop()
{
	if (!ready_.empty()) {
		ReceivedFrame out = std::move(ready_.front());
		ready_.pop_front();
		return out;
	}
	if (buffer_.empty())
		return std::nullopt;
	auto it = buffer_.find(nextSeq_);
	if (it == buffer_.end()) {
		if (static_cast<int>(buffer_.size()) <= options_.jitterFrames)
			return std::nullopt; // wait: the missing one may still come
		it = oldest();           // give up on the gap
	}
	// The expected frame is released at once: buffering only costs latency
	// when there is a gap.
	return release(it);
}

std::optional<ReceivedFrame> ReceiverCore::flush()
{
	if (!ready_.empty())
		return pop();
	if (buffer_.empty()) {
		// Unconfirmed restart candidates at the end of the stream are dropped.
		stats_.rejectedRestarts += candidates_.size();
		candidates_.clear();
		return std::nullopt;
	}
	return release(oldest());
}

ReceiverStats ReceiverCore::stats() const
{
	ReceiverStats s = stats_;
	if (!latencies_.empty()) {
		std::vector<double> v(latencies_.begin(), latencies_.end());
		std::sort(v.begin(), v.end());
		s.latencyP50Ms = v[v.size() / 2];
		s.latencyP99Ms = v[std::min(v.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(v.size())))];
		s.latencyMeanMs = latencySum_ / static_cast<double>(latencyCount_);
	}
	return s;
}

solve::MarkerFrame toMarkerFrame(const doppel_marker_frame &w, const solve::MarkerSet &set)
{
	solve::MarkerFrame f;
	f.frame = w.frame_number;
	f.t = static_cast<double>(w.t_exposure_ns) * 1e-9;
	int nm = std::min<int>(w.marker_count, DOPPEL_WIRE_MAX_MARKERS);
	for (int i = 0; i < nm; ++i) {
		const doppel_marker &m = w.markers[i];
		solve::ObservedMarker om;
		om.trackId = m.track_id;
		if (m.label != DOPPEL_WIRE_LABEL_NONE)
			om.marker = set.findWireId(m.label).value_or(-1);
		om.position = model::Vec3(m.position[0], m.position[1], m.position[2]);
		om.cameras = m.camera_count;
		om.residualMm = m.residual_mm;
		f.markers.push_back(om);
	}
	// A label on two markers: neither can be trusted.
	for (int dup = solve::duplicateLabel(f); dup >= 0; dup = solve::duplicateLabel(f))
		for (auto &m : f.markers)
			if (m.marker == dup)
				m.marker = -1;
	int ns = std::min<int>(w.segment_count, DOPPEL_WIRE_MAX_SEGMENTS);
	for (int i = 0; i < ns; ++i) {
		const doppel_segment_pose &s = w.segments[i];
		if (s.label >= set.clusters.size())
			continue;
		solve::ObservedSegment os;
		os.cluster = s.label;
		os.position = model::Vec3(s.position[0], s.position[1], s.position[2]);
		os.rotation = model::Quat(s.orientation[3], s.orientation[0], s.orientation[1], s.orientation[2]);
		os.errorMm = s.error_mm;
		f.segments.push_back(os);
	}
	return f;
}

doppel_marker_frame toWireFrame(const solve::MarkerFrame &f, const solve::MarkerSet &set,
				uint64_t tExposureNs)
{
	doppel_marker_frame w{};
	w.frame_number = static_cast<uint32_t>(f.frame);
	w.t_exposure_ns = tExposureNs;
	w.t_processed_ns = tExposureNs;
	w.t_sent_ns = tExposureNs;
	w.camera_count = 3;
	for (int c = 0; c < 3; ++c) {
		w.camera_status[c] = DOPPEL_CAM_CONTRIBUTED;
		w.camera_blob_count[c] = static_cast<uint8_t>(std::min<size_t>(255, f.markers.size()));
	}
	for (const auto &m : f.markers) {
		if (w.marker_count >= DOPPEL_WIRE_MAX_MARKERS)
			break;
		doppel_marker &o = w.markers[w.marker_count++];
		o.track_id = static_cast<uint16_t>(m.trackId);
		o.label = m.marker >= 0 ? static_cast<uint8_t>(set.markers[m.marker].wireId) : DOPPEL_WIRE_LABEL_NONE;
		o.flags = 0;
		for (int k = 0; k < 3; ++k)
			o.position[k] = static_cast<float>(m.position[k]);
		o.residual_mm = static_cast<float>(m.residualMm);
		o.camera_count = static_cast<uint8_t>(m.cameras);
	}
	for (const auto &s : f.segments) {
		if (w.segment_count >= DOPPEL_WIRE_MAX_SEGMENTS)
			break;
		doppel_segment_pose &o = w.segments[w.segment_count++];
		o.label = static_cast<uint8_t>(s.cluster);
		o.flags = 0;
		o.error_mm = static_cast<float>(s.errorMm);
		for (int k = 0; k < 3; ++k)
			o.position[k] = static_cast<float>(s.position[k]);
		o.orientation[0] = static_cast<float>(s.rotation.x);
		o.orientation[1] = static_cast<float>(s.rotation.y);
		o.orientation[2] = static_cast<float>(s.rotation.z);
		o.orientation[3] = static_cast<float>(s.rotation.w);
	}
	return w;
}

int64_t monotonicNs()
{
	timespec ts{};
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

UdpReceiver::UdpReceiver(const std::string &bindAddress, uint16_t port, ReceiverOptions options)
    : core_(std::move(options))
{
	in_addr a{};
	if (inet_pton(AF_INET, bindAddress.c_str(), &a) != 1)
		throw InputError("receiver: bind address '" + bindAddress + "': not an IPv4 address");
	fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd_ < 0)
		throw InputError(std::string("receiver: socket: ") + std::strerror(errno));
	// Room for bursts (best effort; the kernel caps it at rmem_max).
	int rcvbuf = 4 << 20;
	(void)setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
	sockaddr_in sa{};
	sa.sin_family = AF_INET;
	sa.sin_addr = a;
	sa.sin_port = htons(port);
	if (bind(fd_, reinterpret_cast<sockaddr *>(&sa), sizeof sa) < 0) {
		int e = errno;
		close(fd_);
		fd_ = -1;
		throw InputError("receiver: bind " + bindAddress + ":" + std::to_string(port) + ": " +
				 std::strerror(e));
	}
	socklen_t sl = sizeof sa;
	getsockname(fd_, reinterpret_cast<sockaddr *>(&sa), &sl);
	port_ = ntohs(sa.sin_port);
}

UdpReceiver::~UdpReceiver()
{
	if (fd_ >= 0)
		close(fd_);
}

int UdpReceiver::poll(int timeoutMs)
{
	pollfd p{fd_, POLLIN, 0};
	if (::poll(&p, 1, timeoutMs) <= 0)
		return 0;
	int n = 0;
	uint8_t buf[65536];
	while (n < kMaxBatch) {
		sockaddr_in from{};
		socklen_t fl = sizeof from;
		ssize_t r = recvfrom(fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr *>(&from), &fl);
		if (r < 0)
			break; // EAGAIN: drained
		Endpoint e{ntohl(from.sin_addr.s_addr), ntohs(from.sin_port)};
		core_.feed(buf, static_cast<size_t>(r), e, monotonicNs());
		++n;
	}
	return n;
}

} // namespace doppel::io
