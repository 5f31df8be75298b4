// io/receiver.hpp - receive MARKER_FRAME datagrams from doppel-capd or
// doppel-fake.
//
// ReceiverCore is pure (no sockets, no clocks): feed it datagrams with their
// source and arrival time and pop frames in sequence order. It
//  - rejects datagrams from sources it was not told to accept, and from a
//    box other than the one it follows (the first it hears, or the one set);
//  - decodes with the common/ codec and counts bad packets, keeping the
//    last error as one line;
//  - drops and counts frames whose values are out of the shared ranges
//    (solve/frame_limits.hpp) or whose exposure time does not fit the
//    stream (not after an earlier sequence number's, or absurdly far on);
//  - counts labels the marker set does not define and labels used twice;
//  - tracks sequence numbers: losses, duplicates, late (reordered) packets,
//    and sender restarts: a jump of more than 1000 past the newest frame,
//    or a number behind it with a later exposure time (a sender counting
//    from 0 again on the same clock), is believed only when restartConfirm
//    datagrams continue the new sequence with rising times and the old
//    sequence has fallen silent meanwhile, so a forged or stray datagram
//    cannot reset the stream;
//  - holds frames in a small jitter buffer and releases them in order;
//  - estimates the box-to-host clock offset (minimum of arrival - t_sent
//    over a sliding window, i.e. the offset seen by the fastest packets);
//  - keeps latency statistics (exposure on the box to arrival on the host).
// UdpReceiver is the thin socket edge around it.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "doppel/wire.h"
#include "solve/marker_frame.hpp"
#include "solve/marker_set.hpp"

namespace doppel::io {

// An IPv4 source: address in host byte order; port 0 = any port.
struct Endpoint {
	uint32_t address = 0;
	uint16_t port = 0;
};
// Parse "A.B.C.D" or "A.B.C.D:PORT". Returns nullopt when malformed.
std::optional<Endpoint> parseEndpoint(const std::string &s);
std::string formatEndpoint(const Endpoint &e);

// The wire label ids of a marker set (ReceiverOptions::knownLabels).
std::vector<int> wireLabels(const solve::MarkerSet &set);

struct ReceiverOptions {
	std::vector<Endpoint> allowed;   // empty = accept nothing
	int boxId = -1;                  // box to follow; -1 = the first one heard
	std::vector<int> knownLabels;    // wire label ids of the marker set; empty = unchecked
	int jitterFrames = 2;            // frames held back to reorder
	int restartConfirm = 3;          // datagrams of a new sequence needed to believe a restart
	int maxBuffered = 4096;          // frames held unreleased at most (then dropped, counted)
	int offsetWindow = 256;          // samples in the clock-offset minimum
	int latencyWindow = 1024;        // samples kept for latency percentiles
};

struct ReceiverStats {
	uint64_t datagrams = 0;     // everything fed in
	uint64_t rejectedSource = 0;
	uint64_t badPackets = 0;    // failed to decode or not a marker frame
	uint64_t frames = 0;        // good marker frames accepted
	uint64_t lost = 0;          // sequence numbers never received
	uint64_t duplicates = 0;
	uint64_t late = 0;          // arrived after their slot was released
	uint64_t restarts = 0;      // confirmed sender restarts (new sequence, old one silent)
	uint64_t rejectedRestarts = 0; // far-off datagrams not confirmed as a restart (dropped)
	uint64_t otherBox = 0;      // valid frames from a box id other than the one followed
	uint64_t badFrames = 0;     // decoded, but out of range or with a time that does not fit
	uint64_t badLabels = 0;     // markers with a label the marker set does not define
	uint64_t duplicateLabels = 0; // frames with a label on two markers (both unlabelled)
	uint64_t overflow = 0;      // dropped because maxBuffered frames were unreleased
	std::string lastError;      // one line, empty if none
	bool haveOffset = false;
	int64_t clockOffsetNs = 0;  // host clock - box clock
	double latencyMeanMs = 0.0, latencyP50Ms = 0.0, latencyP99Ms = 0.0, latencyMaxMs = 0.0;
};

struct ReceivedFrame {
	doppel_header header{};
	std::unique_ptr<doppel_marker_frame> frame; // owner (the struct is ~2.5 kB)
	int64_t arrivalNs = 0;                      // host clock
};

class ReceiverCore {
public:
	explicit ReceiverCore(ReceiverOptions options);

	// Feed one datagram. Returns true if it was a new, good marker frame.
	bool feed(const uint8_t *data, size_t len, const Endpoint &from, int64_t arrivalNs);
	// Next frame in sequence order, once it is due (the jitter buffer holds
	// jitterFrames frames; a gap is declared lost when the buffer is full).
	std::optional<ReceivedFrame> pop();
	// Release everything still buffered (end of stream).
	std::optional<ReceivedFrame> flush();
	ReceiverStats stats() const;

private:
	bool allowed(const Endpoint &from) const;
	// Empty when the frame's values are usable, else the problem.
	std::string checkFrame(const doppel_marker_frame &f);
	// A datagram far outside the window: a restart candidate. Returns true
	// when it confirms a restart (the candidates then start the new stream).
	bool considerRestart(ReceivedFrame &&rf);
	void accept(ReceivedFrame &&rf);
	void countLabels(const doppel_marker_frame &f);
	std::map<uint32_t, ReceivedFrame>::iterator oldest();
	ReceivedFrame release(std::map<uint32_t, ReceivedFrame>::iterator it);
	ReceiverOptions options_;
	ReceiverStats stats_;
	std::map<uint32_t, ReceivedFrame> buffer_; // by sequence
	std::deque<ReceivedFrame> ready_;          // released by a restart, popped first
	std::vector<ReceivedFrame> candidates_;    // a possible new sequence, oldest first
	std::vector<uint64_t> released_;           // recently released sequences, by seq % size
	bool started_ = false;
	int boxId_ = -1;
	uint32_t nextSeq_ = 0;
	uint32_t newestSeq_ = 0;  // highest sequence accepted (modulo 2^32)
	uint64_t newestTime_ = 0; // its t_exposure_ns
	std::deque<int64_t> offsets_;
	std::deque<double> latencies_; // ms, arrival - exposure (host clock)
	double latencySum_ = 0.0;
	uint64_t latencyCount_ = 0;
};

// Convert a wire frame to the solver's frame. Wire labels are marker-set
// wire ids; segment labels are cluster indices. Unknown labels, and a label
// that two markers carry (both of them), become unlabelled markers; unknown
// segments are dropped. t = t_exposure_ns in seconds.
solve::MarkerFrame toMarkerFrame(const doppel_marker_frame &w, const solve::MarkerSet &set);
// The reverse, for doppel-fake. Positions outside float range are clamped by
// the encoder's validation (it rejects them).
doppel_marker_frame toWireFrame(const solve::MarkerFrame &f, const solve::MarkerSet &set,
				uint64_t tExposureNs);

// Non-blocking UDP socket bound to an address, feeding a ReceiverCore.
class UdpReceiver {
public:
	static constexpr int kMaxBatch = 256;
	// Binds bindAddress:port (port 0 = ephemeral). Throws InputError with
	// the errno text on failure.
	UdpReceiver(const std::string &bindAddress, uint16_t port, ReceiverOptions options);
	~UdpReceiver();
	UdpReceiver(const UdpReceiver &) = delete;
	UdpReceiver &operator=(const UdpReceiver &) = delete;

	uint16_t port() const { return port_; }
	// Wait up to timeoutMs for datagrams and feed those pending, at most
	// kMaxBatch per call so that the caller pops between bursts. Returns the
	// number fed.
	int poll(int timeoutMs);
	ReceiverCore &core() { return core_; }

private:
	int fd_ = -1;
	uint16_t port_ = 0;
	ReceiverCore core_;
};

// Host monotonic clock in nanoseconds.
int64_t monotonicNs();

} // namespace doppel::io
