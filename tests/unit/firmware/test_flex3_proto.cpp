// flex3_proto: command bytes as the public sources give them, and the
// bulk-in decoder on constructed byte streams (table-driven: good streams
// with the stripes they must give, malformed ones with the error each must
// name), plus one real TrackIR 5 frame recorded by the linuxtrack project.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include "hal/flex3_proto.h"
#include "vision/blob.h"
}

namespace {

using Bytes = std::vector<uint8_t>;

// Independent encoders, written from the layout descriptions (not from the
// decoder's tables). 4-byte record: line, start, last pixel, then a byte of
// high bits: 0x20 line bit 8, 0x80 start bit 8, 0x10 start bit 9, 0x40 last
// bit 8, 0x08 last bit 9.
void rec4(Bytes &b, int y, int x0, int xlast)
{
	b.push_back((uint8_t)(y & 0xff));
	b.push_back((uint8_t)(x0 & 0xff));
	b.push_back((uint8_t)(xlast & 0xff));
	uint8_t hi = 0;
	if (y & 0x100)
		hi |= 0x20;
	if (x0 & 0x100)
		hi |= 0x80;
	if (x0 & 0x200)
		hi |= 0x10;
	if (xlast & 0x100)
		hi |= 0x40;
	if (xlast & 0x200)
		hi |= 0x08;
	b.push_back(hi);
}

// 8-byte record, a 64-bit big-endian word, from the top bit down: start 10
// bits, line 9, length 10, sum_x 20 (intensity * (x - start)), sum 15.
void rec8(Bytes &b, int y, int x0, int len, uint32_t sum_x, uint32_t sum)
{
	uint64_t w = (uint64_t)x0 << 54 | (uint64_t)y << 45 | (uint64_t)len << 35 |
		     (uint64_t)sum_x << 15 | sum;
	for (int i = 7; i >= 0; i--)
		b.push_back((uint8_t)(w >> (8 * i)));
}

Bytes pkt4(const Bytes &records)
{
	Bytes b{(uint8_t)(records.size() + 2), 0x1c};
	b.insert(b.end(), records.begin(), records.end());
	return b;
}

Bytes framed(uint8_t fmt, const Bytes &payload, uint8_t counter = 0x05)
{
	Bytes b{counter, 0x10, fmt, 0};
	b[3] = (uint8_t)(0xaa ^ b[0] ^ b[1] ^ b[2]);
	b.insert(b.end(), payload.begin(), payload.end());
	uint32_t n = (uint32_t)payload.size();
	b.push_back((uint8_t)(n >> 24));
	b.push_back((uint8_t)(n >> 16));
	b.push_back((uint8_t)(n >> 8));
	b.push_back((uint8_t)n);
	return b;
}

struct Sink {
	std::vector<std::vector<blob_stripe>> frames;
	std::vector<flex3_status> status;
	std::vector<flex3_info> info;
};

flex3_callbacks callbacks(Sink &s)
{
	flex3_callbacks cb{};
	cb.user = &s;
	cb.frame = [](void *u, const blob_stripe *st, size_t n, uint32_t) {
		static_cast<Sink *>(u)->frames.emplace_back(st, st + n);
	};
	cb.status = [](void *u, const flex3_status *st) { static_cast<Sink *>(u)->status.push_back(*st); };
	cb.info = [](void *u, const flex3_info *in) { static_cast<Sink *>(u)->info.push_back(*in); };
	return cb;
}

TEST(Flex3Proto, Commands)
{
	uint8_t b[64];
	const flex3_model *m = flex3_model_fallback();
	// Echtler: LED {0x10, a, b}, start 0x12, stop 0x13, reset {0x14, 1}, info 0x17.
	ASSERT_EQ(flex3_cmd_led(b, sizeof(b), FLEX3_LED_IR, FLEX3_LED_IR), 3);
	EXPECT_EQ(Bytes(b, b + 3), (Bytes{0x10, 0x80, 0x80}));
	EXPECT_EQ(flex3_cmd_led(b, sizeof(b), 0x01, 0x01), -ERANGE);
	ASSERT_EQ(flex3_cmd_simple(b, sizeof(b), FLEX3_OP_STOP), 1);
	EXPECT_EQ(b[0], 0x13);
	ASSERT_EQ(flex3_cmd_simple(b, sizeof(b), FLEX3_OP_GET_CONF), 1);
	EXPECT_EQ(b[0], 0x17);
	EXPECT_EQ(flex3_cmd_simple(b, sizeof(b), FLEX3_OP_LED), -ERANGE) << "LED takes arguments";
	EXPECT_EQ(flex3_cmd_simple(b, 0, FLEX3_OP_STOP), -ENOSPC);
	ASSERT_EQ(flex3_cmd_video(b, sizeof(b), 0), 2);
	EXPECT_EQ(Bytes(b, b + 2), (Bytes{0x14, 0x01}));
	ASSERT_EQ(flex3_cmd_video(b, sizeof(b), 1), 2);
	EXPECT_EQ(Bytes(b, b + 2), (Bytes{0x14, 0x00}));
	// linuxtrack: {0x15, value, 0x01, 0x00}, value 30..253.
	ASSERT_EQ(flex3_cmd_threshold(b, sizeof(b), m, 0x82), 4);
	EXPECT_EQ(Bytes(b, b + 4), (Bytes{0x15, 0x82, 0x01, 0x00}));
	EXPECT_EQ(flex3_cmd_threshold(b, sizeof(b), m, 29), -ERANGE);
	EXPECT_EQ(flex3_cmd_threshold(b, sizeof(b), m, 254), -ERANGE);
	const uint8_t fw[3] = {0xde, 0xad, 0x01};
	ASSERT_EQ(flex3_cmd_fw_data(b, sizeof(b), fw, 3), 5);
	EXPECT_EQ(Bytes(b, b + 5), (Bytes{0x1c, 0x03, 0xde, 0xad, 0x01}));
	uint8_t big[61] = {};
	EXPECT_EQ(flex3_cmd_fw_data(b, sizeof(b), big, 61), -ERANGE);
	EXPECT_EQ(flex3_cmd_fw_data(b, sizeof(b), big, 0), -ERANGE);
	EXPECT_EQ(flex3_cmd_fw_data(b, 10, big, 60), -ENOSPC);
}

TEST(Flex3Proto, FirmwareChecksum)
{
	// By hand: {1, 2}: 0+1 = 1, ^0x10 = 0x11, +2 = 0x13, ^0x20 = 0x33.
	const uint8_t a[] = {1, 2};
	EXPECT_EQ(flex3_fw_checksum(a, 2), 0x33);
	// {0xff}: 0xff ^ 0xff0 = 0xf0f.
	const uint8_t b[] = {0xff};
	EXPECT_EQ(flex3_fw_checksum(b, 1), 0xf0f);
	EXPECT_EQ(flex3_fw_checksum(nullptr, 0), 0);
	// It is a 16-bit value: 20000 bytes of 0xff must wrap.
	std::vector<uint8_t> many(20000, 0xff);
	unsigned ref = 0;
	for (uint8_t v : many) {
		ref += v;
		ref ^= (unsigned)v << 4;
	}
	EXPECT_EQ(flex3_fw_checksum(many.data(), many.size()), ref & 0xffff);
}

TEST(Flex3Proto, Models)
{
	const flex3_model *t4 = flex3_model_find(0x0156);
	ASSERT_NE(t4, nullptr);
	EXPECT_EQ(t4->stripes, FLEX3_STRIPES_4);
	const flex3_model *t5 = flex3_model_find(0x0157);
	ASSERT_NE(t5, nullptr);
	EXPECT_EQ(t5->width, 640);
	EXPECT_EQ(flex3_model_find(0xbeef), nullptr);
	EXPECT_EQ(flex3_model_fallback()->verified, 0) << "FLEX3 is unverified";
	EXPECT_NE(flex3_model_find(0x0125), nullptr) << "Echtler's OptiTrack camera";
}

struct GoodCase {
	const char *legend;
	uint16_t product; // 0 = the FLEX3 fallback
	std::vector<Bytes> transfers;
	std::vector<std::vector<std::array<int, 3>>> frames; // {y, x0, x1} per stripe
};

std::vector<GoodCase> good_cases()
{
	std::vector<GoodCase> c;
	{ // TrackIR 4: coordinates offset by 82 (x) and 12 (y).
		Bytes r;
		rec4(r, 12 + 10, 82 + 100, 82 + 104);
		rec4(r, 12 + 11, 82 + 99, 82 + 105);
		rec4(r, 12 + 11, 82 + 300, 82 + 300);
		rec4(r, 0, 0, 0); // end of frame
		c.push_back({"TrackIR 4, one frame, offsets applied", 0x0156, {pkt4(r)},
			     {{{10, 100, 105}, {11, 99, 106}, {11, 300, 301}}}});
	}
	{ // High bits: line 260 (bit 8), x 600..700 (bits 8 and 9) after offsets.
		Bytes r;
		rec4(r, 12 + 260, 82 + 600, 82 + 627);
		rec4(r, 0, 0, 0);
		c.push_back({"TrackIR 4, high coordinate bits", 0x0156, {pkt4(r)}, {{{260, 600, 628}}}});
	}
	{ // A frame spanning two transfers, then a second frame in the second.
		Bytes a, b;
		rec4(a, 12 + 1, 82 + 5, 82 + 9);
		rec4(b, 12 + 2, 82 + 6, 82 + 8);
		rec4(b, 0, 0, 0);
		rec4(b, 12 + 40, 82 + 1, 82 + 1);
		rec4(b, 0, 0, 0);
		c.push_back({"frame across transfers, two frames in one packet", 0x0156,
			     {pkt4(a), pkt4(b)},
			     {{{1, 5, 10}, {2, 6, 9}}, {{40, 1, 2}}}});
	}
	{ // Empty frame: just the terminator; status/nop packets around it.
		Bytes r;
		rec4(r, 0, 0, 0);
		Bytes t = pkt4(r);
		Bytes nop{0x02, 0x7e};
		t.insert(t.begin(), nop.begin(), nop.end());
		c.push_back({"empty frame after a no-op packet", 0x0156, {t}, {{}}});
	}
	{ // FLEX3 fallback: one framed 8-byte-stripe packet.
		Bytes p;
		rec8(p, 200, 320, 4, 3 * 50, 200); // centre at 320 + 150/200 = 320.75
		rec8(p, 201, 319, 6, 2 * 400, 400);
		rec8(p, 479, 630, 10, 0, 1); // bottom-right corner, all weight on the first pixel
		c.push_back({"FLEX3 framed 8-byte stripes", 0, {framed(5, p)},
			     {{{200, 320, 324}, {201, 319, 325}, {479, 630, 640}}}});
	}
	{ // Framed packet in the 4-byte format (TrackIR 5 firmware can send it).
		Bytes p;
		rec4(p, 7, 8, 9);
		c.push_back({"framed 4-byte stripes", 0x0157, {framed(0, p)}, {{{7, 8, 10}}}});
	}
	return c;
}

TEST(Flex3Proto, GoodStreams)
{
	for (const auto &gc : good_cases()) {
		SCOPED_TRACE(gc.legend);
		const flex3_model *m = gc.product ? flex3_model_find(gc.product) : flex3_model_fallback();
		ASSERT_NE(m, nullptr);
		Sink sink;
		flex3_callbacks cb = callbacks(sink);
		std::vector<blob_stripe> buf(64);
		flex3_decoder d;
		flex3_decoder_init(&d, m, buf.data(), buf.size(), &cb);
		int total = 0;
		for (const auto &t : gc.transfers) {
			int rc = flex3_decoder_feed(&d, t.data(), t.size());
			ASSERT_GE(rc, 0) << flex3_decoder_error(&d);
			total += rc;
		}
		ASSERT_EQ((size_t)total, gc.frames.size());
		ASSERT_EQ(sink.frames.size(), gc.frames.size());
		for (size_t f = 0; f < gc.frames.size(); f++) {
			ASSERT_EQ(sink.frames[f].size(), gc.frames[f].size()) << "frame " << f;
			for (size_t i = 0; i < gc.frames[f].size(); i++) {
				EXPECT_EQ(sink.frames[f][i].y, gc.frames[f][i][0]);
				EXPECT_EQ(sink.frames[f][i].x0, gc.frames[f][i][1]);
				EXPECT_EQ(sink.frames[f][i].x1, gc.frames[f][i][2]);
			}
		}
	}
}

TEST(Flex3Proto, SumsBecomeBlobWeights)
{
	Bytes p;
	rec8(p, 100, 50, 4, 150, 200); // weighted x = 50 + 150/200 = 50.75
	rec8(p, 101, 50, 4, 250, 200); // 50 + 1.25
	Bytes t = framed(5, p);
	Sink sink;
	flex3_callbacks cb = callbacks(sink);
	std::vector<blob_stripe> buf(8);
	flex3_decoder d;
	flex3_decoder_init(&d, flex3_model_fallback(), buf.data(), buf.size(), &cb);
	ASSERT_EQ(flex3_decoder_feed(&d, t.data(), t.size()), 1) << flex3_decoder_error(&d);
	ASSERT_EQ(sink.frames.size(), 1u);
	ASSERT_EQ(sink.frames[0].size(), 2u);
	EXPECT_EQ(sink.frames[0][0].weight, 200u);
	EXPECT_EQ(sink.frames[0][0].weight_x, 200u * 50 + 150);
	blob_params bp;
	blob_params_default(&bp);
	bp.min_roundness = 0;
	blob_extractor *ex;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, 640, 480), 0);
	blob out[4];
	int n = blob_extract_stripes(ex, sink.frames[0].data(), sink.frames[0].size(), out, 4);
	ASSERT_EQ(n, 1);
	EXPECT_NEAR(out[0].x, 51.0, 1e-9); // (200*50.75 + 200*51.25) / 400
	EXPECT_NEAR(out[0].y, 100.5, 1e-9);
	blob_extractor_destroy(ex);
}

// One frame recorded from a TrackIR 5 and published in linuxtrack's
// tir_img.c (a test vector in a comment): 44 stripes of three markers.
const uint8_t tir5_frame[] = {
	0x05, 0x10, 0x05, 0xBA, 0x4B, 0xDD, 0xA0, 0x28, 0x00, 0xA9, 0x80, 0x93, 0x48, 0x5D, 0xC0, 0xA0,
	0x1A, 0x93, 0x04, 0xB1, 0x48, 0x1D, 0xE0, 0xB0, 0x53, 0x83, 0x0E, 0x95, 0x47, 0xDE, 0x00, 0xC0,
	0x76, 0xCD, 0x94, 0xB6, 0x47, 0xDE, 0x20, 0xC0, 0x7B, 0x9A, 0x15, 0x9E, 0x47, 0xDE, 0x40, 0xC0,
	0x7C, 0x1C, 0x15, 0xC7, 0x47, 0xDE, 0x60, 0xC0, 0x7B, 0xFA, 0x15, 0xC2, 0x47, 0xDE, 0x80, 0xC0,
	0x7A, 0xDE, 0x95, 0x7A, 0x47, 0xDE, 0xA0, 0xC0, 0x76, 0xE2, 0x94, 0xBE, 0x48, 0x1E, 0xC0, 0xB0,
	0x65, 0x4F, 0x13, 0x33, 0x48, 0x5E, 0xE0, 0xA0, 0x4F, 0xA7, 0x90, 0xB7, 0x48, 0x9F, 0x00, 0x90,
	0x2B, 0x58, 0x0A, 0x79, 0x49, 0x1F, 0x20, 0x70, 0x0A, 0x9F, 0x83, 0x71, 0x53, 0xA9, 0x00, 0x28,
	0x00, 0x6E, 0x80, 0x70, 0x43, 0xA9, 0x20, 0x30, 0x01, 0xD6, 0x01, 0x1D, 0x53, 0x69, 0x20, 0x50,
	0x04, 0x25, 0x82, 0x96, 0x57, 0x69, 0x20, 0x28, 0x00, 0x79, 0x00, 0x6E, 0x42, 0xE9, 0x40, 0x50,
	0x0B, 0xAA, 0x83, 0xF4, 0x53, 0x29, 0x40, 0xB8, 0x29, 0x36, 0x09, 0xDB, 0x40, 0x29, 0x60, 0xB0,
	0x40, 0xC0, 0x88, 0xEE, 0x52, 0xE9, 0x60, 0xC8, 0x77, 0x01, 0x93, 0xCA, 0x3F, 0xE9, 0x80, 0xC0,
	0x67, 0x24, 0x90, 0xA4, 0x52, 0xE9, 0x80, 0xD0, 0x8C, 0x25, 0x96, 0x8B, 0x3F, 0xA9, 0xA0, 0xC8,
	0x84, 0x5A, 0x16, 0x95, 0x52, 0xE9, 0xA0, 0xD0, 0x91, 0x23, 0x97, 0x02, 0x3F, 0x69, 0xC0, 0xD0,
	0x91, 0x33, 0x17, 0x60, 0x52, 0xE9, 0xC0, 0xD0, 0x92, 0x6F, 0x97, 0x26, 0x3F, 0x69, 0xE0, 0xD0,
	0x91, 0x0E, 0x97, 0x8D, 0x52, 0xE9, 0xE0, 0xD0, 0x92, 0xC9, 0x97, 0x3B, 0x3F, 0x6A, 0x00, 0xD0,
	0x8F, 0x9A, 0x97, 0x74, 0x52, 0xEA, 0x00, 0xD0, 0x92, 0x96, 0x97, 0x35, 0x3F, 0x6A, 0x20, 0xD0,
	0x8B, 0x3A, 0x96, 0xFE, 0x52, 0xEA, 0x20, 0xD0, 0x90, 0xC1, 0x16, 0xD0, 0x3F, 0x6A, 0x40, 0xC8,
	0x85, 0x94, 0x96, 0x31, 0x53, 0x2A, 0x40, 0xC8, 0x81, 0xB1, 0x15, 0xF7, 0x3F, 0xAA, 0x60, 0xC0,
	0x71, 0xE5, 0x94, 0xC6, 0x53, 0x2A, 0x60, 0xC0, 0x7B, 0x94, 0x94, 0xB0, 0x3F, 0xAA, 0x80, 0xB8,
	0x63, 0x2A, 0x92, 0xCC, 0x53, 0x6A, 0x80, 0xB8, 0x66, 0x33, 0x11, 0xEF, 0x3F, 0xEA, 0xA0, 0xA8,
	0x45, 0x42, 0x0F, 0x39, 0x53, 0xAA, 0xA0, 0xA8, 0x3A, 0x02, 0x0A, 0xC7, 0x40, 0x2A, 0xC0, 0x90,
	0x1F, 0xE1, 0x08, 0x4C, 0x54, 0x6A, 0xC0, 0x80, 0x0D, 0x23, 0x03, 0x64, 0x40, 0xAA, 0xE0, 0x60,
	0x06, 0xA7, 0x02, 0x78, 0x00, 0x00, 0x01, 0x60,
};

TEST(Flex3Proto, RecordedTrackIr5Frame)
{
	Sink sink;
	flex3_callbacks cb = callbacks(sink);
	std::vector<blob_stripe> buf(256);
	flex3_decoder d;
	flex3_decoder_init(&d, flex3_model_find(0x0157), buf.data(), buf.size(), &cb);
	ASSERT_EQ(flex3_decoder_feed(&d, tir5_frame, sizeof(tir5_frame)), 1) << flex3_decoder_error(&d);
	ASSERT_EQ(sink.frames.size(), 1u);
	const auto &s = sink.frames[0];
	ASSERT_EQ(s.size(), 44u);
	// The decoder's checks (sorted, inside 640x480, centres inside their
	// runs) all pass on a real frame: evidence for the bit layout. First
	// stripe, decoded by hand: start 303, line 237, length 5.
	EXPECT_EQ(s[0].y, 237);
	EXPECT_EQ(s[0].x0, 303);
	EXPECT_EQ(s[0].x1, 308);
	blob_params bp;
	blob_params_default(&bp);
	bp.min_roundness = 0;
	blob_extractor *ex;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, 640, 480), 0);
	blob out[8];
	int n = blob_extract_stripes(ex, s.data(), s.size(), out, 8);
	EXPECT_EQ(n, 3) << "three markers";
	for (int i = 0; i < n; i++) {
		EXPECT_GE(out[i].x, out[i].x0);
		EXPECT_LE(out[i].x, out[i].x1);
		// All three are about twice as wide as tall (aspect 1.9-2.1):
		// the recorded markers or the model's x scale; a capture from a
		// FLEX3 will tell (firmware/src/hal/README.md).
		EXPECT_GT(out[i].aspect, 1.5f) << "blob " << i;
		EXPECT_LT(out[i].aspect, 2.5f) << "blob " << i;
	}
	blob_extractor_destroy(ex);
}

struct BadCase {
	const char *legend;
	uint16_t product;
	Bytes transfer;
	int rc;
	const char *reason;
};

std::vector<BadCase> bad_cases()
{
	std::vector<BadCase> c;
	c.push_back({"packet length 0 (would never advance)", 0x0156, {0x00, 0x1c}, -EBADMSG,
		     "packet length 0"});
	c.push_back({"length past the transfer", 0x0156, {0x0a, 0x1c, 0, 0, 0, 0}, -EBADMSG,
		     "runs past the transfer"});
	c.push_back({"unknown type", 0x0156, {0x02, 0x33}, -EPROTO, "unknown packet type 0x33"});
	c.push_back({"one stray byte", 0x0156, {0x02, 0x7e, 0x01}, -EBADMSG, "1 byte left"});
	c.push_back({"stripe packet not whole records", 0x0156, {0x05, 0x1c, 1, 2, 3}, -EBADMSG,
		     "whole 4-byte records"});
	{
		Bytes r{12 + 1, 82 + 1, 82 + 2, 0x01};
		c.push_back({"reserved bits", 0x0156, pkt4(r), -EBADMSG, "reserved bits 0x01"});
	}
	{
		Bytes r;
		rec4(r, 12 + 5, 82 + 1, 82 + 2);
		rec4(r, 12 + 4, 82 + 1, 82 + 2);
		c.push_back({"lines out of order", 0x0156, pkt4(r), -EBADMSG, "after line 5"});
	}
	{
		Bytes r;
		rec4(r, 12 + 5, 82 + 1, 82 + 4);
		rec4(r, 12 + 5, 82 + 3, 82 + 8);
		c.push_back({"overlapping stripes", 0x0156, pkt4(r), -EBADMSG, "overlaps or touches"});
	}
	{
		Bytes r;
		rec4(r, 12 + 5, 82 + 4, 82 + 1);
		c.push_back({"end before start", 0x0156, pkt4(r), -EBADMSG, "is empty"});
	}
	{
		Bytes r;
		rec4(r, 5, 82 + 1, 82 + 2); // line 5 - 12 < 0
		c.push_back({"above the sensor window", 0x0156, pkt4(r), -EBADMSG, "outside the 710x288"});
	}
	{
		Bytes p;
		rec8(p, 10, 636, 8, 0, 10); // x 636..643 > 640
		c.push_back({"past the right edge", 0, framed(5, p), -EBADMSG, "outside the 640x480"});
	}
	{
		Bytes p;
		rec8(p, 10, 100, 4, 0, 10);
		Bytes t = framed(5, p);
		t[3] ^= 1;
		c.push_back({"framed header check", 0, t, -EBADMSG, "fails its check"});
	}
	{
		Bytes p;
		rec8(p, 10, 100, 4, 0, 10);
		Bytes t = framed(5, p);
		t.back() = 9;
		c.push_back({"framed length mismatch", 0, t, -EBADMSG, "says 9 payload bytes"});
	}
	{
		Bytes p(12, 1);
		c.push_back({"framed payload not whole records", 0, framed(5, p), -EBADMSG,
			     "whole 8-byte stripe records"});
	}
	c.push_back({"grayscale format", 0, framed(3, Bytes(16, 0)), -EPROTO, "grayscale"});
	c.push_back({"unknown framed format", 0, framed(9, Bytes(8, 0)), -EPROTO, "format 9 unknown"});
	c.push_back({"framed too short", 0, {0x00, 0x10, 0x05}, -EBADMSG, "framed packet of 3 bytes"});
	{
		Bytes p;
		rec8(p, 10, 100, 4, 0, 0);
		c.push_back({"zero intensity sum", 0, framed(5, p), -EBADMSG, "zero intensity sum"});
	}
	{
		Bytes p;
		rec8(p, 10, 100, 4, 4 * 10, 10); // centre at +4 of a 4-pixel run (0..3)
		c.push_back({"centre beyond the run", 0, framed(5, p), -EBADMSG, "beyond its 4 pixels"});
	}
	{
		Bytes p;
		rec8(p, 10, 100, 0, 0, 10);
		c.push_back({"zero-length stripe", 0, framed(5, p), -EBADMSG, "is empty"});
	}
	{
		Bytes p;
		for (int i = 0; i < 9; i++)
			rec8(p, 10 + i, 100, 4, 0, 10);
		c.push_back({"more stripes than the buffer", 0, framed(5, p), -ENOBUFS, "more than 8 stripes"});
	}
	c.push_back({"status too short", 0x0156, {0x04, 0x20, 0, 1}, -EBADMSG, "status packet of 4"});
	return c;
}

TEST(Flex3Proto, MalformedStreamsRejected)
{
	for (const auto &bc : bad_cases()) {
		SCOPED_TRACE(bc.legend);
		const flex3_model *m = bc.product ? flex3_model_find(bc.product) : flex3_model_fallback();
		Sink sink;
		flex3_callbacks cb = callbacks(sink);
		std::vector<blob_stripe> buf(8);
		flex3_decoder d;
		flex3_decoder_init(&d, m, buf.data(), buf.size(), &cb);
		int rc = flex3_decoder_feed(&d, bc.transfer.data(), bc.transfer.size());
		EXPECT_EQ(rc, bc.rc) << flex3_decoder_error(&d);
		EXPECT_NE(std::strstr(flex3_decoder_error(&d), bc.reason), nullptr)
			<< "got: " << flex3_decoder_error(&d);
		EXPECT_NE(std::strstr(flex3_decoder_error(&d), "byte "), nullptr) << "names the offset";
		EXPECT_TRUE(sink.frames.empty()) << "no frame from a bad transfer";
		EXPECT_EQ(d.errors, 1u);
		// The decoder recovers: a good transfer afterwards gives its frame.
		Bytes ok;
		if (m->stripes == FLEX3_STRIPES_4) {
			Bytes r;
			rec4(r, m->y_offset + 3, m->x_offset + 3, m->x_offset + 4);
			rec4(r, 0, 0, 0);
			ok = pkt4(r);
		} else {
			Bytes p;
			rec8(p, 3, 3, 2, 0, 5);
			ok = framed(5, p);
		}
		EXPECT_EQ(flex3_decoder_feed(&d, ok.data(), ok.size()), 1) << flex3_decoder_error(&d);
		ASSERT_EQ(sink.frames.size(), 1u);
		EXPECT_EQ(sink.frames[0].size(), 1u);
	}
}

TEST(Flex3Proto, StatusAndInfoPackets)
{
	Sink sink;
	flex3_callbacks cb = callbacks(sink);
	std::vector<blob_stripe> buf(8);
	flex3_decoder d;
	flex3_decoder_init(&d, flex3_model_fallback(), buf.data(), buf.size(), &cb);
	// linuxtrack: status {0x07, 0x20, ?, loaded, cksum hi, cksum lo, cfg};
	// Echtler: a 9-byte info reply with the serial in bytes 5-6.
	Bytes t{0x07, 0x20, 0x00, 0x01, 0xbe, 0xef, 0x02, 0x09, 0x40, 0, 0, 0, 0x30, 0x39, 0, 0};
	ASSERT_EQ(flex3_decoder_feed(&d, t.data(), t.size()), 0) << flex3_decoder_error(&d);
	ASSERT_EQ(sink.status.size(), 1u);
	EXPECT_EQ(sink.status[0].fw_loaded, 1);
	EXPECT_EQ(sink.status[0].fw_checksum, 0xbeef);
	EXPECT_EQ(sink.status[0].cfg_flag, 2);
	ASSERT_EQ(sink.info.size(), 1u);
	EXPECT_EQ(sink.info[0].serial, 12345);
	EXPECT_EQ(sink.info[0].len, 9u);
}

} // namespace
