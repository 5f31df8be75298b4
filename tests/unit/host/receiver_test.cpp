// Receiver: pure core (sources, bad packets, sequence, jitter buffer, clock
// offset, latency) and the UDP edge on loopback (127.0.0.1 only).
#include <gtest/gtest.h>

#include "doppel/wire.hpp"
#include "io/input_error.hpp"
#include "io/marker_set_file.hpp"
#include "io/receiver.hpp"
#include "io/udp_sender.hpp"

using namespace doppel;

namespace {

const io::Endpoint kBox{0x7f000001, 5000};

std::vector<uint8_t> packet(uint32_t seq, uint64_t tExposure, uint64_t tSent)
{
	doppel_marker_frame f{};
	f.frame_number = seq;
	f.t_exposure_ns = tExposure;
	f.t_processed_ns = tExposure;
	f.t_sent_ns = tSent;
	f.camera_count = 3;
	f.marker_count = 1;
	f.markers[0].track_id = 7;
	f.markers[0].label = 9; // lhand in booth13
	f.markers[0].position[1] = 1.0f;
	f.markers[0].camera_count = 3;
	f.segment_count = 1;
	f.segments[0].label = 2; // pelvis
	f.segments[0].orientation[3] = 1.0f;
	doppel_header h{};
	h.box_id = 1;
	h.sequence = seq;
	std::vector<uint8_t> out;
	EXPECT_EQ(wire::encode(h, f, out), 0);
	return out;
}

io::ReceiverOptions options(int jitter = 2)
{
	io::ReceiverOptions o;
	o.allowed.push_back({0x7f000001, 0}); // 127.0.0.1, any port
	o.jitterFrames = jitter;
	return o;
}

std::vector<uint32_t> drain(io::ReceiverCore &rc)
{
	std::vector<uint32_t> seqs;
	while (auto f = rc.pop())
		seqs.push_back(f->header.sequence);
	return seqs;
}

} // namespace

TEST(ReceiverCore, RejectsUnknownSourcesAndBadPackets)
{
	io::ReceiverCore rc(options());
	auto p = packet(1, 1000, 2000);
	// legend: source, bytes, accepted
	EXPECT_FALSE(rc.feed(p.data(), p.size(), {0x0a000001, 5000}, 0)); // 10.0.0.1
	EXPECT_EQ(rc.stats().rejectedSource, 1u);
	EXPECT_NE(rc.stats().lastError.find("10.0.0.1:5000"), std::string::npos);
	auto corrupt = p;
	corrupt[corrupt.size() - 3] ^= 0x40;
	EXPECT_FALSE(rc.feed(corrupt.data(), corrupt.size(), kBox, 0));
	EXPECT_NE(rc.stats().lastError.find("CRC"), std::string::npos) << rc.stats().lastError;
	const uint8_t junk[] = {1, 2, 3};
	EXPECT_FALSE(rc.feed(junk, sizeof junk, kBox, 0));
	EXPECT_FALSE(rc.feed(p.data(), 10, kBox, 0)); // truncated
	EXPECT_EQ(rc.stats().badPackets, 3u);
	EXPECT_EQ(rc.stats().lastError.find('\n'), std::string::npos);
	EXPECT_TRUE(rc.feed(p.data(), p.size(), kBox, 5000));
	EXPECT_EQ(rc.stats().frames, 1u);
	// Port-specific allow entries.
	io::ReceiverOptions strict;
	strict.allowed.push_back({0x7f000001, 6000});
	io::ReceiverCore rs(strict);
	EXPECT_FALSE(rs.feed(p.data(), p.size(), kBox, 0));
	EXPECT_TRUE(rs.feed(p.data(), p.size(), {0x7f000001, 6000}, 0));
}

TEST(ReceiverCore, SequenceLossReorderAndDuplicates)
{
	io::ReceiverCore rc(options(2));
	auto feed = [&](uint32_t s) {
		auto p = packet(s, s * 10'000'000ull, s * 10'000'000ull + 1'000'000);
		return rc.feed(p.data(), p.size(), kBox, static_cast<int64_t>(s) * 10'000'000 + 3'000'000);
	};
	// 10, 12, 11 (reordered), 11 again (duplicate), 15, 16, 17 (13 and 14 lost).
	EXPECT_TRUE(feed(10));
	EXPECT_EQ(drain(rc), (std::vector<uint32_t>{10}));
	EXPECT_TRUE(feed(12));
	EXPECT_TRUE(drain(rc).empty()); // 11 may still come
	EXPECT_TRUE(feed(11));
	EXPECT_FALSE(feed(11));
	EXPECT_EQ(drain(rc), (std::vector<uint32_t>{11, 12}));
	EXPECT_FALSE(feed(11)); // a repeat of a released frame: a duplicate, not late
	EXPECT_TRUE(feed(15));
	EXPECT_TRUE(feed(16));
	EXPECT_TRUE(drain(rc).empty()); // buffer holds 2
	EXPECT_TRUE(feed(17));
	EXPECT_EQ(drain(rc), (std::vector<uint32_t>{15, 16, 17}));
	EXPECT_FALSE(feed(13)); // given up on: late
	io::ReceiverStats st = rc.stats();
	EXPECT_EQ(st.lost, 2u);
	EXPECT_EQ(st.duplicates, 2u);
	EXPECT_EQ(st.late, 1u);
	EXPECT_EQ(st.frames, 6u);
	// Clock offset: arrival - t_sent = 2 ms for every packet.
	EXPECT_TRUE(st.haveOffset);
	EXPECT_EQ(st.clockOffsetNs, 2'000'000);
	// Latency: exposure to arrival on the box clock = 1 ms (sent) + 0 extra.
	EXPECT_NEAR(st.latencyP50Ms, 1.0, 1e-9);
	EXPECT_NEAR(st.latencyMaxMs, 1.0, 1e-9);
}

// Frames at 100 Hz: sequence s exposed at s * 10 ms (+ base).
std::vector<uint8_t> frameAt(uint32_t seq, uint64_t baseNs = 0)
{
	uint64_t t = baseNs + static_cast<uint64_t>(seq) * 10'000'000ull;
	return packet(seq, t, t);
}

TEST(ReceiverCore, SenderRestartStartsOver)
{
	io::ReceiverCore rc(options(0));
	auto feed = [&](uint32_t s, uint64_t base) {
		auto p = frameAt(s, base);
		return rc.feed(p.data(), p.size(), kBox, 0);
	};
	for (uint32_t s = 5000; s < 5010; ++s)
		EXPECT_TRUE(feed(s, 0));
	EXPECT_EQ(drain(rc).size(), 10u);
	// The box reboots and counts from 0 again, with a new clock. Believed
	// after restartConfirm (3) datagrams of the new sequence, then all three
	// are delivered: not "late", not 4990 lost.
	EXPECT_FALSE(feed(0, 7'000'000'000));
	EXPECT_FALSE(feed(1, 7'000'000'000));
	EXPECT_TRUE(drain(rc).empty());
	EXPECT_TRUE(feed(2, 7'000'000'000));
	EXPECT_TRUE(feed(3, 7'000'000'000));
	EXPECT_EQ(drain(rc), (std::vector<uint32_t>{0, 1, 2, 3}));
	EXPECT_EQ(rc.stats().restarts, 1u);
	EXPECT_EQ(rc.stats().rejectedRestarts, 0u);
	EXPECT_EQ(rc.stats().lost, 0u);
	EXPECT_EQ(rc.stats().late, 0u);
	EXPECT_NE(rc.stats().lastError.find("restarted"), std::string::npos);
	// Wrap-around of the 32-bit sequence is not a restart.
	io::ReceiverCore wrap(options(0));
	uint64_t t = 1'000'000'000;
	for (uint32_t s : {0xFFFFFFFEu, 0xFFFFFFFFu, 0u, 1u}) {
		auto p = packet(s, t, t);
		t += 10'000'000;
		EXPECT_TRUE(wrap.feed(p.data(), p.size(), kBox, 0));
		EXPECT_TRUE(wrap.pop());
	}
	EXPECT_EQ(wrap.stats().restarts, 0u);
	EXPECT_EQ(wrap.stats().lost, 0u);
	// A gap that straddles the wrap is released in sequence order.
	io::ReceiverCore gap(options(1));
	t = 1'000'000'000;
	for (uint32_t s : {0xFFFFFFFDu, 0xFFFFFFFFu, 0u}) { // 0xFFFFFFFE lost
		auto p = packet(s, t, t);
		t += 20'000'000;
		EXPECT_TRUE(gap.feed(p.data(), p.size(), kBox, 0));
	}
	EXPECT_EQ(drain(gap), (std::vector<uint32_t>{0xFFFFFFFDu, 0xFFFFFFFFu, 0u}));
	EXPECT_FALSE(gap.flush());
	EXPECT_EQ(gap.stats().lost, 1u);
}

// Issue 14: doppel-capd killed after 3 s (300 frames) and started again
// counts from 0 on the same (monotonic) clock: numbers behind, times ahead.
// That is a restart once three datagrams confirm it, not 300 frames of
// "out of range or time"; a single such datagram while the old sequence
// goes on is not believed, and a truly late packet is still late.
TEST(ReceiverCore, ProcessRestartOnTheSameClock)
{
	io::ReceiverCore rc(options(2));
	for (uint32_t s = 0; s < 300; ++s) {
		auto p = frameAt(s);
		EXPECT_TRUE(rc.feed(p.data(), p.size(), kBox, 0));
		drain(rc);
	}
	auto stray = frameAt(5, 4'000'000'000); // behind, later time
	EXPECT_FALSE(rc.feed(stray.data(), stray.size(), kBox, 0));
	auto more = frameAt(300);
	EXPECT_TRUE(rc.feed(more.data(), more.size(), kBox, 0)); // the old sequence goes on
	auto late = frameAt(298);
	EXPECT_FALSE(rc.feed(late.data(), late.size(), kBox, 0));
	EXPECT_EQ(rc.stats().duplicates + rc.stats().late, 1u);
	EXPECT_EQ(rc.stats().rejectedRestarts, 1u);
	EXPECT_EQ(rc.stats().restarts, 0u);
	drain(rc);
	const uint64_t restartNs = 3'500'000'000; // 0.5 s after the old run's last frame
	std::vector<uint32_t> out;
	for (uint32_t s = 0; s < 10; ++s) {
		auto p = frameAt(s, restartNs);
		rc.feed(p.data(), p.size(), kBox, 0);
		for (uint32_t q : drain(rc))
			out.push_back(q);
	}
	while (auto f = rc.flush())
		out.push_back(f->header.sequence);
	EXPECT_EQ(out, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
	EXPECT_EQ(rc.stats().restarts, 1u);
	EXPECT_EQ(rc.stats().badFrames, 0u);
	EXPECT_EQ(rc.stats().lost, 0u);
}

// Issue 16, bad case 3: a copy of frame 0 with sequence 100000 + i injected
// every 5th frame must not be taken as a restart, and the stream goes on.
TEST(ReceiverCore, ForgedRestartsAreNotBelieved)
{
	io::ReceiverCore rc(options(2));
	std::vector<uint32_t> out;
	for (uint32_t s = 0; s < 300; ++s) {
		auto p = frameAt(s);
		EXPECT_TRUE(rc.feed(p.data(), p.size(), kBox, 0));
		if (s % 5 == 4) {
			auto forged = packet(100000 + s / 5, 0, 0); // frame 0's time
			EXPECT_FALSE(rc.feed(forged.data(), forged.size(), kBox, 0));
		}
		for (uint32_t q : drain(rc))
			out.push_back(q);
	}
	while (auto f = rc.flush())
		out.push_back(f->header.sequence);
	ASSERT_EQ(out.size(), 300u);
	for (uint32_t i = 0; i < out.size(); ++i)
		EXPECT_EQ(out[i], i); // in order, none repeated, time never goes back
	io::ReceiverStats st = rc.stats();
	EXPECT_EQ(st.restarts, 0u);
	EXPECT_EQ(st.rejectedRestarts, 60u);
	EXPECT_EQ(st.lost, 0u);
	// Even a run of consecutive forged sequence numbers with rising times is
	// not believed while the real sequence keeps coming.
	io::ReceiverCore run(options(0));
	for (uint32_t s = 0; s < 30; ++s) {
		auto p = frameAt(s);
		run.feed(p.data(), p.size(), kBox, 0);
		auto f = frameAt(200000 + s);
		run.feed(f.data(), f.size(), kBox, 0);
		drain(run);
	}
	EXPECT_EQ(run.stats().restarts, 0u);
	EXPECT_EQ(run.stats().frames, 30u);
}

// Issue 16, bad case 1: more than 1000 datagrams read before the first pop
// is a burst, not a restart, and nothing is thrown away.
TEST(ReceiverCore, BurstIsNotARestart)
{
	io::ReceiverCore rc(options(2));
	for (uint32_t s = 0; s < 1500; ++s) {
		auto p = frameAt(s);
		EXPECT_TRUE(rc.feed(p.data(), p.size(), kBox, 0));
	}
	std::vector<uint32_t> out = drain(rc);
	while (auto f = rc.flush())
		out.push_back(f->header.sequence);
	EXPECT_EQ(out.size(), 1500u);
	EXPECT_EQ(rc.stats().restarts, 0u);
	EXPECT_EQ(rc.stats().lost, 0u);
	// A consumer that never pops cannot make the buffer grow without bound.
	io::ReceiverOptions o = options(2);
	o.maxBuffered = 100;
	io::ReceiverCore small(o);
	for (uint32_t s = 0; s < 150; ++s) {
		auto p = frameAt(s);
		small.feed(p.data(), p.size(), kBox, 0);
	}
	EXPECT_EQ(small.stats().frames, 100u);
	EXPECT_EQ(small.stats().overflow, 50u);
}

// Issue 16, bad cases 2 and 4: one absurd time or position is dropped and
// counted, and the stream goes on.
TEST(ReceiverCore, OutOfRangeFramesAreDroppedAndCounted)
{
	io::ReceiverCore rc(options(0));
	auto feedRaw = [&](uint32_t seq, uint64_t t, float x) {
		doppel_marker_frame f{};
		f.frame_number = seq;
		f.t_exposure_ns = f.t_processed_ns = f.t_sent_ns = t;
		f.camera_count = 3;
		f.marker_count = 1;
		f.markers[0].label = 9;
		f.markers[0].position[0] = x;
		f.markers[0].position[1] = 1.0f;
		doppel_header h{};
		h.box_id = 1;
		h.sequence = seq;
		std::vector<uint8_t> out;
		EXPECT_EQ(wire::encode(h, f, out), 0);
		return rc.feed(out.data(), out.size(), kBox, 0);
	};
	struct Case {
		const char *legend;
		uint64_t t;
		float x;
	};
	const Case bad[] = {
		{"time 2^64 - 1", UINT64_MAX, 0.0f},
		{"time 2^63", 1ull << 63, 0.0f},
		{"time 10 years on", 10ull * 365 * 86400 * 1'000'000'000ull, 0.0f},
		{"time before the previous frame", 0, 0.0f},
		{"marker at 1e30 m", 0, 1e30f},
		{"marker at 200 m", 0, 200.0f},
	};
	ASSERT_TRUE(feedRaw(0, 1'000'000'000, 0.0f));
	uint32_t seq = 1;
	uint64_t good = 1'000'000'000;
	for (const Case &c : bad) {
		good += 10'000'000;
		uint64_t t = c.t ? c.t : (c.x != 0.0f ? good : 500'000'000);
		EXPECT_FALSE(feedRaw(seq, t, c.x)) << c.legend;
		++seq;
		good += 10'000'000;
		EXPECT_TRUE(feedRaw(seq, good, 0.0f)) << "the frame after " << c.legend;
		++seq;
	}
	drain(rc);
	EXPECT_EQ(rc.stats().badFrames, 6u);
	EXPECT_EQ(rc.stats().frames, 7u);
	EXPECT_EQ(rc.stats().restarts, 0u);
}

// Issue 16, weak class "receiver counts": a second box is counted apart,
// labels outside the marker set and a label used twice are counted, and
// the converted frame trusts neither marker of a doubled label.
TEST(ReceiverCore, OtherBoxesAndBadLabelsAreCounted)
{
	io::ReceiverOptions o = options(0);
	o.knownLabels = {0, 1, 2, 9};
	io::ReceiverCore rc(o);
	auto feed = [&](uint16_t box, uint32_t seq, std::vector<uint8_t> labels) {
		doppel_marker_frame f{};
		f.frame_number = seq;
		f.t_exposure_ns = f.t_processed_ns = f.t_sent_ns = 1'000'000'000ull + seq * 10'000'000ull;
		f.camera_count = 3;
		f.marker_count = static_cast<uint8_t>(labels.size());
		for (size_t i = 0; i < labels.size(); ++i) {
			f.markers[i].label = labels[i];
			f.markers[i].position[0] = 0.5f * static_cast<float>(i);
			f.markers[i].position[1] = 1.0f;
		}
		doppel_header h{};
		h.box_id = box;
		h.sequence = seq;
		std::vector<uint8_t> out;
		EXPECT_EQ(wire::encode(h, f, out), 0);
		return rc.feed(out.data(), out.size(), kBox, 0);
	};
	EXPECT_TRUE(feed(1, 0, {9}));
	EXPECT_FALSE(feed(2, 0, {9})); // another box
	EXPECT_FALSE(feed(2, 1, {9}));
	EXPECT_TRUE(feed(1, 1, {9, 40}));  // 40 is not in the set
	EXPECT_TRUE(feed(1, 2, {9, 9, 1})); // lhand twice: a decoy
	io::ReceiverStats st = rc.stats();
	EXPECT_EQ(st.otherBox, 2u);
	EXPECT_EQ(st.late, 0u);
	EXPECT_EQ(st.badLabels, 1u);
	EXPECT_EQ(st.duplicateLabels, 1u);
	solve::MarkerSet set = io::loadMarkerSet("data/markersets/booth13.json");
	rc.pop();
	rc.pop();
	auto f = rc.pop();
	ASSERT_TRUE(f);
	solve::MarkerFrame mf = io::toMarkerFrame(*f->frame, set);
	ASSERT_EQ(mf.markers.size(), 3u);
	EXPECT_EQ(mf.markers[0].marker, -1);
	EXPECT_EQ(mf.markers[1].marker, -1);
	EXPECT_EQ(mf.markers[2].marker, set.findWireId(1).value_or(-2));
}

TEST(ReceiverCore, ClockOffsetUsesFastestPackets)
{
	io::ReceiverCore rc(options(0));
	const int64_t offset = 5'000'000'000; // host clock is 5 s ahead
	const int64_t delays[] = {300'000, 2'000'000, 150'000, 900'000};
	for (uint32_t i = 0; i < 4; ++i) {
		uint64_t sent = 1'000'000'000ull + i * 10'000'000ull;
		auto p = packet(i, sent - 500'000, sent);
		rc.feed(p.data(), p.size(), kBox, static_cast<int64_t>(sent) + offset + delays[i]);
	}
	EXPECT_EQ(rc.stats().clockOffsetNs, offset + 150'000);
	EXPECT_NEAR(rc.stats().latencyMaxMs, 0.5 + (2.0 - 0.3), 1e-6); // first sample used offset+0.3ms
}

TEST(ReceiverCore, ConvertsToMarkerFrames)
{
	solve::MarkerSet ms = io::loadMarkerSet("data/markersets/booth13.json");
	io::ReceiverCore rc(options(0));
	auto p = packet(3, 1'500'000'000ull, 1'501'000'000ull);
	ASSERT_TRUE(rc.feed(p.data(), p.size(), kBox, 0));
	auto f = rc.pop();
	ASSERT_TRUE(f);
	solve::MarkerFrame mf = io::toMarkerFrame(*f->frame, ms);
	EXPECT_EQ(mf.frame, 3);
	EXPECT_DOUBLE_EQ(mf.t, 1.5);
	ASSERT_EQ(mf.markers.size(), 1u);
	EXPECT_EQ(mf.markers[0].marker, *ms.findLabel("lhand"));
	ASSERT_EQ(mf.segments.size(), 1u);
	EXPECT_EQ(mf.segments[0].cluster, *ms.findCluster("pelvis"));
	// And back.
	doppel_marker_frame w = io::toWireFrame(mf, ms, 42);
	EXPECT_EQ(w.markers[0].label, 9);
	EXPECT_EQ(w.t_exposure_ns, 42u);
}

TEST(UdpReceiver, LoopbackDeliversAndRejects)
{
	io::UdpReceiver rx("127.0.0.1", 0, options(1));
	ASSERT_NE(rx.port(), 0);
	io::UdpSender tx("127.0.0.1:" + std::to_string(rx.port()));
	for (uint32_t s = 0; s < 20; ++s) {
		if (s == 7)
			continue; // lost on the way
		ASSERT_EQ(tx.send(packet(s, s, s)), 0);
	}
	std::vector<uint8_t> junk(40, 0xAB);
	ASSERT_EQ(tx.send(junk), 0);
	int got = 0;
	for (int i = 0; i < 100 && got < 20; ++i)
		got += rx.poll(20);
	EXPECT_EQ(got, 20);
	std::vector<uint32_t> seqs = drain(rx.core());
	while (auto f = rx.core().flush())
		seqs.push_back(f->header.sequence);
	EXPECT_EQ(seqs.size(), 19u);
	io::ReceiverStats st = rx.core().stats();
	EXPECT_EQ(st.lost, 1u);
	EXPECT_EQ(st.badPackets, 1u);
	EXPECT_TRUE(st.haveOffset);

	// A receiver that only accepts another port rejects this sender.
	io::ReceiverOptions only;
	only.allowed.push_back({0x7f000001, static_cast<uint16_t>(tx.localPort() == 1 ? 2 : 1)});
	io::UdpReceiver rx2("127.0.0.1", 0, only);
	io::UdpSender tx2("127.0.0.1:" + std::to_string(rx2.port()));
	ASSERT_EQ(tx2.send(packet(0, 0, 0)), 0);
	for (int i = 0; i < 50 && rx2.core().stats().datagrams == 0; ++i)
		rx2.poll(20);
	EXPECT_EQ(rx2.core().stats().rejectedSource, 1u);
	EXPECT_FALSE(rx2.core().pop());
}

TEST(UdpReceiver, BadAddressesFailClearly)
{
	EXPECT_THROW(io::UdpReceiver("not-an-ip", 0, options()), io::InputError);
	EXPECT_THROW(io::UdpSender("127.0.0.1"), io::InputError);
	EXPECT_THROW(io::UdpSender("127.0.0.1:99999"), io::InputError);
	EXPECT_FALSE(io::parseEndpoint("1.2.3"));
	EXPECT_EQ(io::parseEndpoint("127.0.0.1:80")->port, 80);
}
