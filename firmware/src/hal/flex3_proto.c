/* flex3_proto.c - TrackIR-family protocol tables and decoder (see
 * flex3_proto.h). Every protocol fact lives in the tables at the top of
 * this file; a capture from a real FLEX3 corrects them here. */
#include "hal/flex3_proto.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define N(a) (sizeof(a) / sizeof((a)[0]))

/* ---- tables --------------------------------------------------------- */

/* Models. Product ids: linuxtrack (TrackIR 2-5, SmartNav 3/4), Echtler
 * (OptiTrack 0x0125). Image sizes and window offsets: linuxtrack (TrackIR 4
 * reports coordinates offset by 82/12 in a 710x288 field; TrackIR 5
 * 640x480). Threshold range: linuxtrack clamps to 30..253. The OptiTrack
 * 0x0125 and the SmartNavs are listed with the TrackIR 4 layout, which
 * nobody has checked on them. */
static const struct flex3_model models[] = {
	{0x0150, "TrackIR 2", FLEX3_STRIPES_4, 710, 288, 82, 12, 40, 253, 0},
	{0x0155, "TrackIR 3", FLEX3_STRIPES_4, 710, 288, 82, 12, 30, 253, 0},
	{0x0156, "TrackIR 4", FLEX3_STRIPES_4, 710, 288, 82, 12, 30, 253, 1},
	{0x0157, "TrackIR 5", FLEX3_STRIPES_8, 640, 480, 0, 0, 30, 253, 1},
	{0x0158, "TrackIR 5 v2", FLEX3_STRIPES_8, 640, 480, 0, 0, 30, 253, 1},
	{0x0159, "TrackIR 5 v3", FLEX3_STRIPES_8, 640, 480, 0, 0, 30, 253, 0},
	{0x0105, "SmartNav 3", FLEX3_STRIPES_4, 710, 288, 82, 12, 30, 253, 0},
	{0x0106, "SmartNav 4", FLEX3_STRIPES_4, 710, 288, 82, 12, 30, 253, 0},
	{0x0125, "OptiTrack (2008)", FLEX3_STRIPES_4, 710, 288, 82, 12, 30, 253, 0},
};

/* A FLEX3 is a 640x480 sensor at 100 fps; its stripe format is assumed to
 * be the TrackIR 5's (the newest of the family). */
static const struct flex3_model fallback = {
	0, "FLEX3 (assumed TrackIR 5 layout)", FLEX3_STRIPES_8, 640, 480, 0, 0, 30, 253, 0,
};

/* Command lengths (linuxtrack's and Echtler's messages). */
static const struct {
	uint8_t op, len;
} simple_cmds[] = {
	{FLEX3_OP_FIFO_FLUSH, 1}, {FLEX3_OP_STOP, 1},      {FLEX3_OP_GET_CONF, 1},
	{FLEX3_OP_FPGA_INIT, 1},  {FLEX3_OP_GET_STATUS, 1}, {FLEX3_OP_CFG_RELOAD, 1},
};

/* Inbound packet types (byte 1 of a packet; byte 0 is its length except
 * for framed packets, which fill the transfer). */
enum {
	PKT_FRAMED = 0x10,
	PKT_STRIPES4 = 0x1c,
	PKT_STATUS = 0x20,
	PKT_INFO = 0x40,
	PKT_NOP = 0x7e,
};
#define FRAMED_XOR 0xaa      /* bytes 0..3 of a framed packet XOR to this */
#define FRAMED_FMT_STRIPES4 0 /* format byte (byte 2) of a framed packet */
#define FRAMED_FMT_STRIPES8 5
#define FRAMED_FMT_GRAY 3     /* raw grayscale: seen, layout unknown */
#define STATUS_MIN_LEN 7

/* Stripe record layouts as bit pieces: value |= (rec[byte] & mask) shifted
 * left by shift (right if negative). */
struct piece {
	uint8_t byte, mask;
	int8_t shift;
};
struct field {
	struct piece p[4];
	uint8_t n;
};
struct stripe_layout {
	uint8_t size;
	struct field y, x0, xe; /* xe: the last pixel, or the run's length if xe_is_length */
	int xe_is_length;      /* x1 (exclusive) = x0 + xe */
	int has_sums;
	struct field sum, sum_x; /* intensity sum; sum of intensity * (x - x0) */
	uint8_t reserved_byte, reserved_mask; /* bits that must be zero */
};

static const struct stripe_layout layouts[] = {
	[FLEX3_STRIPES_4] = {
		.size = 4,
		.y = {{{0, 0xff, 0}, {3, 0x20, 3}}, 2},
		.x0 = {{{1, 0xff, 0}, {3, 0x80, 1}, {3, 0x10, 5}}, 3},
		.xe = {{{2, 0xff, 0}, {3, 0x40, 2}, {3, 0x08, 6}}, 3},
		.xe_is_length = 0,
		.has_sums = 0,
		.reserved_byte = 3,
		.reserved_mask = 0x07,
	},
	[FLEX3_STRIPES_8] = {
		.size = 8,
		.x0 = {{{0, 0xff, 2}, {1, 0xc0, -6}}, 2},
		.y = {{{1, 0x3f, 3}, {2, 0xe0, -5}}, 2},
		/* linuxtrack shifts the length's high part by 3, overlapping
		 * the low 5 bits; every run of the recorded frame is shorter
		 * than 32 pixels (high part 0), so it cannot tell. This takes
		 * the reading that uses all 64 bits once: start 10, line 9,
		 * length 10, sum x 20, sum 15. */
		.xe = {{{2, 0x1f, 5}, {3, 0xf8, -3}}, 2},
		/* Length, not last pixel: in linuxtrack's recorded TrackIR 5
		 * packet the weighted centres of symmetric runs of 24 and 26
		 * sit at 11.4-11.5 and 12.6 (middles 11.5 and 12.5). */
		.xe_is_length = 1,
		.has_sums = 1,
		.sum_x = {{{3, 0x07, 17}, {4, 0xff, 9}, {5, 0xff, 1}, {6, 0x80, -7}}, 4},
		.sum = {{{6, 0x7f, 8}, {7, 0xff, 0}}, 2},
		.reserved_byte = 0,
		.reserved_mask = 0,
	},
};

/* ---- models and commands ------------------------------------------- */

const struct flex3_model *flex3_model_find(uint16_t product_id)
{
	for (size_t i = 0; i < N(models); i++)
		if (models[i].product_id == product_id)
			return &models[i];
	return NULL;
}

const struct flex3_model *flex3_model_fallback(void)
{
	return &fallback;
}

static int put(uint8_t *buf, size_t cap, const uint8_t *msg, size_t len)
{
	if (cap < len)
		return -ENOSPC;
	memcpy(buf, msg, len);
	return (int)len;
}

int flex3_cmd_simple(uint8_t *buf, size_t cap, enum flex3_op op)
{
	for (size_t i = 0; i < N(simple_cmds); i++)
		if (simple_cmds[i].op == op) {
			uint8_t msg[1] = {(uint8_t)op};
			return put(buf, cap, msg, simple_cmds[i].len);
		}
	return -ERANGE;
}

int flex3_cmd_led(uint8_t *buf, size_t cap, uint8_t on_bits, uint8_t mask)
{
	uint8_t msg[3] = {FLEX3_OP_LED, on_bits, mask};
	if ((on_bits | mask) & 0x0f)
		return -ERANGE; /* only the upper nibble holds LEDs */
	return put(buf, cap, msg, sizeof(msg));
}

int flex3_cmd_video(uint8_t *buf, size_t cap, int on)
{
	uint8_t msg[2] = {FLEX3_OP_VIDEO, on ? 0x00 : 0x01};
	return put(buf, cap, msg, sizeof(msg));
}

int flex3_cmd_threshold(uint8_t *buf, size_t cap, const struct flex3_model *m, int value)
{
	uint8_t msg[4] = {FLEX3_OP_THRESHOLD, 0, 0x01, 0x00};
	if (value < m->threshold_min || value > m->threshold_max)
		return -ERANGE;
	msg[1] = (uint8_t)value;
	return put(buf, cap, msg, sizeof(msg));
}

int flex3_cmd_fw_data(uint8_t *buf, size_t cap, const uint8_t *data, size_t n)
{
	if (n == 0 || n > FLEX3_FW_CHUNK)
		return -ERANGE;
	if (cap < n + 2)
		return -ENOSPC;
	buf[0] = FLEX3_OP_FW_DATA;
	buf[1] = (uint8_t)n;
	memcpy(buf + 2, data, n);
	return (int)(n + 2);
}

uint16_t flex3_fw_checksum(const uint8_t *data, size_t n)
{
	unsigned sum = 0;
	for (size_t i = 0; i < n; i++) {
		sum += data[i];
		sum ^= (unsigned)data[i] << 4;
	}
	return (uint16_t)(sum & 0xffff);
}

/* ---- decoder --------------------------------------------------------- */

static uint32_t get_field(const struct field *f, const uint8_t *rec)
{
	uint32_t v = 0;
	for (unsigned i = 0; i < f->n; i++) {
		uint32_t b = rec[f->p[i].byte] & f->p[i].mask;
		v |= f->p[i].shift >= 0 ? b << f->p[i].shift : b >> -f->p[i].shift;
	}
	return v;
}

static int fail(struct flex3_decoder *d, int rc, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(d->err, sizeof(d->err), fmt, ap);
	va_end(ap);
	d->errors++;
	flex3_decoder_reset(d);
	return rc;
}

void flex3_decoder_init(struct flex3_decoder *d, const struct flex3_model *m,
			struct blob_stripe *stripes, size_t cap, const struct flex3_callbacks *cb)
{
	memset(d, 0, sizeof(*d));
	d->model = m;
	d->stripes = stripes;
	d->cap = cap;
	if (cb)
		d->cb = *cb;
	d->last_y = -1;
}

void flex3_decoder_reset(struct flex3_decoder *d)
{
	d->n = 0;
	d->last_y = -1;
	d->last_x1 = 0;
}

const char *flex3_decoder_error(const struct flex3_decoder *d)
{
	return d->err;
}

static void end_frame(struct flex3_decoder *d)
{
	if (d->cb.frame)
		d->cb.frame(d->cb.user, d->stripes, d->n, d->frames);
	d->frames++;
	flex3_decoder_reset(d);
}

/* Decodes one record at byte offset off of the transfer into the frame. */
static int add_record(struct flex3_decoder *d, const struct stripe_layout *L, const uint8_t *rec,
		      size_t off)
{
	const struct flex3_model *m = d->model;
	int y, x0, x1;
	struct blob_stripe *s;

	if (rec[L->reserved_byte] & L->reserved_mask)
		return fail(d, -EBADMSG, "byte %zu: stripe record has reserved bits 0x%02x set", off,
			    rec[L->reserved_byte] & L->reserved_mask);
	y = (int)get_field(&L->y, rec) - m->y_offset;
	x0 = (int)get_field(&L->x0, rec) - m->x_offset;
	x1 = (int)get_field(&L->xe, rec);
	x1 = L->xe_is_length ? x0 + x1 : x1 - m->x_offset + 1;
	if (x1 <= x0)
		return fail(d, -EBADMSG, "byte %zu: stripe on line %d is empty (x %d..%d)", off, y,
			    x0, x1 - 1);
	if (y < 0 || y >= m->height || x0 < 0 || x1 > m->width)
		return fail(d, -EBADMSG,
			    "byte %zu: stripe line %d, x %d..%d outside the %dx%d image", off, y, x0,
			    x1 - 1, m->width, m->height);
	if (y < d->last_y)
		return fail(d, -EBADMSG, "byte %zu: stripe on line %d after line %d (must be sorted)",
			    off, y, d->last_y);
	if (y == d->last_y && x0 <= d->last_x1)
		return fail(d, -EBADMSG,
			    "byte %zu: stripe on line %d at x %d overlaps or touches the previous one "
			    "(ends at %d)",
			    off, y, x0, d->last_x1 - 1);
	if (d->n == d->cap)
		return fail(d, -ENOBUFS, "byte %zu: more than %zu stripes in one frame", off, d->cap);
	s = &d->stripes[d->n];
	memset(s, 0, sizeof(*s));
	s->y = (uint16_t)y;
	s->x0 = (uint16_t)x0;
	s->x1 = (uint16_t)x1;
	if (L->has_sums) {
		uint32_t sum = get_field(&L->sum, rec), sum_x = get_field(&L->sum_x, rec);
		if (sum == 0)
			return fail(d, -EBADMSG, "byte %zu: stripe on line %d has a zero intensity sum",
				    off, y);
		if ((uint64_t)sum_x > (uint64_t)sum * (uint64_t)(x1 - 1 - x0))
			return fail(d, -EBADMSG,
				    "byte %zu: stripe on line %d: weighted x sum %u puts its centre "
				    "beyond its %d pixels",
				    off, y, (unsigned)sum_x, x1 - x0);
		s->weight = sum;
		s->weight_x = (uint64_t)sum * (uint64_t)x0 + sum_x;
		/* weight_x is 0 only for all weight on x 0, which blob.h reads
		 * as "the run's middle": such a run touches the image border,
		 * and blob_extract_stripes() flags its blob BLOB_EDGE anyway. */
	}
	d->n++;
	d->last_y = y;
	d->last_x1 = x1;
	return 0;
}

static int is_zero_record(const uint8_t *rec, size_t size)
{
	for (size_t i = 0; i < size; i++)
		if (rec[i])
			return 0;
	return 1;
}

static int feed_framed(struct flex3_decoder *d, const uint8_t *p, size_t len, size_t base)
{
	const struct stripe_layout *L;
	uint32_t plen;

	if (len < 8)
		return fail(d, -EBADMSG, "byte %zu: framed packet of %zu bytes (at least 8)", base,
			    len);
	if ((p[0] ^ p[1] ^ p[2] ^ p[3]) != FRAMED_XOR)
		return fail(d, -EBADMSG,
			    "byte %zu: framed packet header %02x %02x %02x %02x fails its check "
			    "(XOR 0x%02x, expected 0x%02x)",
			    base, p[0], p[1], p[2], p[3], p[0] ^ p[1] ^ p[2] ^ p[3], FRAMED_XOR);
	plen = (uint32_t)p[len - 4] << 24 | (uint32_t)p[len - 3] << 16 | (uint32_t)p[len - 2] << 8 |
	       p[len - 1];
	if (plen != len - 8)
		return fail(d, -EBADMSG,
			    "byte %zu: framed packet says %u payload bytes, the transfer holds %zu",
			    base, (unsigned)plen, len - 8);
	switch (p[2]) {
	case FRAMED_FMT_STRIPES4:
		L = &layouts[FLEX3_STRIPES_4];
		break;
	case FRAMED_FMT_STRIPES8:
		L = &layouts[FLEX3_STRIPES_8];
		break;
	case FRAMED_FMT_GRAY:
		return fail(d, -EPROTO, "byte %zu: grayscale frames (format 3) are not decoded",
			    base);
	default:
		return fail(d, -EPROTO, "byte %zu: framed packet format %u unknown", base,
			    (unsigned)p[2]);
	}
	if (plen % L->size)
		return fail(d, -EBADMSG,
			    "byte %zu: %u payload bytes are not whole %u-byte stripe records", base,
			    (unsigned)plen, (unsigned)L->size);
	flex3_decoder_reset(d); /* a framed packet is a whole frame */
	for (size_t off = 4; off + L->size <= 4 + plen; off += L->size) {
		int rc = add_record(d, L, p + off, base + off);
		if (rc)
			return rc;
	}
	end_frame(d);
	return 1;
}

int flex3_decoder_feed(struct flex3_decoder *d, const uint8_t *data, size_t n)
{
	size_t pos = 0;
	int frames = 0;

	d->err[0] = '\0';
	while (pos < n) {
		size_t left = n - pos, plen;
		const uint8_t *p = data + pos;
		int rc;

		if (left < 2)
			return fail(d, -EBADMSG, "byte %zu: 1 byte left, a packet header has 2", pos);
		if (p[1] == PKT_FRAMED) {
			rc = feed_framed(d, p, left, pos);
			if (rc < 0)
				return rc;
			return frames + rc;
		}
		plen = p[0];
		if (plen < 2)
			return fail(d, -EBADMSG, "byte %zu: packet length %zu (at least 2)", pos, plen);
		if (plen > left)
			return fail(d, -EBADMSG,
				    "byte %zu: packet of %zu bytes runs past the transfer (%zu left)",
				    pos, plen, left);
		switch (p[1]) {
		case PKT_STRIPES4: {
			const struct stripe_layout *L = &layouts[FLEX3_STRIPES_4];
			if ((plen - 2) % L->size)
				return fail(d, -EBADMSG,
					    "byte %zu: stripe packet of %zu bytes is not a 2-byte "
					    "header plus whole 4-byte records",
					    pos, plen);
			for (size_t off = 2; off < plen; off += L->size) {
				if (is_zero_record(p + off, L->size)) {
					end_frame(d);
					frames++;
					continue;
				}
				rc = add_record(d, L, p + off, pos + off);
				if (rc)
					return rc;
			}
			break;
		}
		case PKT_STATUS:
			if (plen < STATUS_MIN_LEN)
				return fail(d, -EBADMSG,
					    "byte %zu: status packet of %zu bytes (at least %d)", pos,
					    plen, STATUS_MIN_LEN);
			if (d->cb.status) {
				struct flex3_status st;
				st.fw_loaded = p[3] == 1;
				st.fw_checksum = (uint16_t)(p[4] << 8 | p[5]);
				st.cfg_flag = p[6];
				d->cb.status(d->cb.user, &st);
			}
			break;
		case PKT_INFO:
			if (d->cb.info) {
				struct flex3_info info;
				memset(&info, 0, sizeof(info));
				info.len = plen < sizeof(info.raw) ? plen : sizeof(info.raw);
				memcpy(info.raw, p, info.len);
				info.serial = plen >= 7 ? (uint16_t)(p[5] << 8 | p[6]) : 0;
				d->cb.info(d->cb.user, &info);
			}
			break;
		case PKT_NOP:
			break;
		default:
			return fail(d, -EPROTO, "byte %zu: unknown packet type 0x%02x", pos,
				    (unsigned)p[1]);
		}
		pos += plen;
	}
	return frames;
}
