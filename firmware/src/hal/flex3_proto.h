/* flex3_proto.h - the TrackIR-family USB protocol as far as it is publicly
 * known, for the flex3 camera backend: model table, command encoders, the
 * firmware checksum, and a decoder from bulk-in transfers to stripes
 * (struct blob_stripe, which blob_extract_stripes() consumes).
 *
 * EXPERIMENTAL, UNVERIFIED ON FLEX3 HARDWARE. The command bytes and stripe
 * layouts come from public sources about NaturalPoint's older cameras:
 * linuxtrack's TrackIR 2-5 / SmartNav support and F. Echtler's 2008 kernel
 * driver for the OptiTrack camera 0x131d:0x0125 (see firmware/src/hal/README.md).
 * Whether a FLEX3 speaks this protocol is not known; every table that a
 * capture from a real FLEX3 could correct is in flex3_proto.c, and only there.
 *
 * Pure: no libusb, no I/O, no allocation.
 */
#ifndef DOPPEL_HAL_FLEX3_PROTO_H
#define DOPPEL_HAL_FLEX3_PROTO_H

#include <stddef.h>
#include <stdint.h>

#include "vision/blob.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FLEX3_VENDOR_ID 0x131d /* NaturalPoint */

/* Command opcodes (first byte of a bulk-out message). */
enum flex3_op {
	FLEX3_OP_LED = 0x10,         /* {0x10, on_bits, mask} */
	FLEX3_OP_FIFO_FLUSH = 0x12,  /* {0x12}; Echtler: "start" */
	FLEX3_OP_STOP = 0x13,        /* {0x13} */
	FLEX3_OP_VIDEO = 0x14,       /* {0x14, 0 = on / 1 = off}; Echtler: "reset" */
	FLEX3_OP_THRESHOLD = 0x15,   /* {0x15, value, 0x01, 0x00} */
	FLEX3_OP_GET_CONF = 0x17,    /* {0x17}: device-info packet (type 0x40) follows; Echtler: "info" */
	FLEX3_OP_FPGA_INIT = 0x1b,   /* {0x1b}: before a firmware upload */
	FLEX3_OP_FW_DATA = 0x1c,     /* {0x1c, n, n bytes (n <= 60)} */
	FLEX3_OP_GET_STATUS = 0x1d,  /* {0x1d}: status packet (type 0x20) follows */
	FLEX3_OP_CFG_RELOAD = 0x20,  /* {0x20} */
};

/* LED bits of FLEX3_OP_LED (upper nibble; linuxtrack's TIR_LED_*). */
enum flex3_led {
	FLEX3_LED_IR = 0x80,
	FLEX3_LED_GREEN = 0x20,
	FLEX3_LED_RED = 0x10,
	FLEX3_LED_BLUE = 0x40,
};

/* Stripe record layouts seen in the TrackIR family. */
enum flex3_stripe_format {
	FLEX3_STRIPES_4 = 0, /* 4-byte records: line, start, end (+ high bits); no sums */
	FLEX3_STRIPES_8 = 1, /* 8-byte records: start, line, width, sum x, sum */
};

struct flex3_model {
	uint16_t product_id;     /* 0 = the fallback for unknown products */
	const char *name;
	enum flex3_stripe_format stripes;
	int width, height;       /* image size after the offsets */
	int x_offset, y_offset;  /* subtracted from the coordinates the camera sends */
	int threshold_min, threshold_max; /* FLEX3_OP_THRESHOLD range */
	int verified;            /* 0: layout assumed, never checked on this model */
};

/* The known model with this product id, or NULL. */
const struct flex3_model *flex3_model_find(uint16_t product_id);
/* What an unknown 0x131d product (a FLEX3 among them) is assumed to be:
 * 640x480, 8-byte stripes in framed packets. Never NULL. */
const struct flex3_model *flex3_model_fallback(void);

/* Command encoders: write one command into buf (cap bytes) and return its
 * length, -ENOSPC if cap is too small or -ERANGE for a bad argument. */
int flex3_cmd_simple(uint8_t *buf, size_t cap, enum flex3_op op); /* 0x12 0x13 0x17 0x1b 0x1d 0x20 */
int flex3_cmd_led(uint8_t *buf, size_t cap, uint8_t on_bits, uint8_t mask);
int flex3_cmd_video(uint8_t *buf, size_t cap, int on);
int flex3_cmd_threshold(uint8_t *buf, size_t cap, const struct flex3_model *m, int value);
int flex3_cmd_fw_data(uint8_t *buf, size_t cap, const uint8_t *data, size_t n);

#define FLEX3_FW_CHUNK 60 /* firmware bytes per FLEX3_OP_FW_DATA message */

/* The 16-bit firmware checksum the camera reports in its status packet
 * (linuxtrack's: per byte, sum += b; sum ^= b << 4; result & 0xffff). */
uint16_t flex3_fw_checksum(const uint8_t *data, size_t n);

/* Status packet (type 0x20). */
struct flex3_status {
	int fw_loaded;        /* byte 3 == 1 */
	uint16_t fw_checksum; /* bytes 4-5, big-endian */
	uint8_t cfg_flag;     /* byte 6: 1 = needs FLEX3_OP_CFG_RELOAD, 2 = configured */
};

/* Device-info packet (type 0x40). */
struct flex3_info {
	uint8_t raw[64];
	size_t len;
	uint16_t serial; /* bytes 5-6, big-endian (Echtler's 9-byte reply) */
};

/* Called by flex3_decoder_feed() for each complete frame (stripes sorted,
 * validated, in image coordinates; borrowed until the call returns), each
 * status and each info packet. Any may be NULL. */
struct flex3_callbacks {
	void (*frame)(void *user, const struct blob_stripe *s, size_t n, uint32_t frame_no);
	void (*status)(void *user, const struct flex3_status *st);
	void (*info)(void *user, const struct flex3_info *info);
	void *user;
};

/* Bulk-in decoder state. Fields are private; it lives wherever the caller
 * puts it (no allocation). */
struct flex3_decoder {
	const struct flex3_model *model;
	struct flex3_callbacks cb;
	struct blob_stripe *stripes;
	size_t cap, n;
	int last_y, last_x1;
	uint32_t frames, errors;
	char err[160];
};

/* stripes (cap entries, borrowed) receives the frame being assembled. */
void flex3_decoder_init(struct flex3_decoder *d, const struct flex3_model *m,
			struct blob_stripe *stripes, size_t cap, const struct flex3_callbacks *cb);

/* Decodes one bulk-in transfer: packets of type 0x1c (4-byte stripes, an
 * all-zero record ends the frame; a frame may span transfers), 0x10 (a
 * framed packet: 4-byte header whose bytes XOR to 0xaa, format byte 0 or 5,
 * stripes, 4-byte big-endian payload length; one whole frame), 0x20 status,
 * 0x40 device info and 0x7e no-op. Returns the number of frames completed,
 * or -EBADMSG (malformed packet or stripe), -EPROTO (unknown packet type or
 * frame format), -ENOBUFS (more stripes than cap): then
 * flex3_decoder_error() says what and where, the frame being assembled is
 * dropped and the next transfer starts afresh. */
int flex3_decoder_feed(struct flex3_decoder *d, const uint8_t *data, size_t n);

/* Drops a partly assembled frame (after a USB error or a stop). */
void flex3_decoder_reset(struct flex3_decoder *d);

/* The last error, "" if none. */
const char *flex3_decoder_error(const struct flex3_decoder *d);

#ifdef __cplusplus
}
#endif
#endif
