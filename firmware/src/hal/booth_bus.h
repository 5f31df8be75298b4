/* booth_bus.h - the booth bus messages (CAN 2.0A, 11-bit ids, classic 8-byte
 * frames) between the capture box and the booth controller.
 *
 * Box -> booth: HEARTBEAT (5 Hz) and STATUS (1 Hz).
 * Booth -> box: GAME (start/stop), ILLUMINATOR (IR level), TEST_PATTERN.
 *
 * firmware/doppel_booth.dbc describes the same messages; the table returned
 * by booth_bus_messages() is checked against it by a test, so the two never
 * disagree. Signals are little-endian (Intel), unsigned, physical value =
 * raw * factor + offset.
 *
 * Pure: no I/O, no allocation. Frames are hal/bus.h's struct bus_frame
 * (t_ns is neither read nor written here); the transports that move them
 * (SocketCAN, the socketpair twin, candump replay) are the bus.h backends.
 */
#ifndef DOPPEL_HAL_BOOTH_BUS_H
#define DOPPEL_HAL_BOOTH_BUS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal/bus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Message identifiers (standard frames). */
enum booth_msg_id {
	BOOTH_MSG_HEARTBEAT = 0x100,    /* box -> booth, every 200 ms */
	BOOTH_MSG_STATUS = 0x101,       /* box -> booth, every second */
	BOOTH_MSG_GAME = 0x200,         /* booth -> box */
	BOOTH_MSG_ILLUMINATOR = 0x201,  /* booth -> box */
	BOOTH_MSG_TEST_PATTERN = 0x202, /* booth -> box */
};

/* Nominal periods of the box's outgoing messages, nanoseconds. */
#define BOOTH_HEARTBEAT_PERIOD_NS 200000000ull
#define BOOTH_STATUS_PERIOD_NS 1000000000ull

/* Version of this message set, sent in every heartbeat. */
#define BOOTH_BUS_PROTO_VERSION 1

enum booth_box_state {
	BOOTH_BOX_STARTING = 0,  /* daemon up, cameras not streaming yet */
	BOOTH_BOX_READY = 1,     /* cameras streaming, no game running */
	BOOTH_BOX_IN_GAME = 2,   /* a game was started and not stopped */
	BOOTH_BOX_FAULT = 3,     /* a camera or the sync line is missing */
};

enum booth_tracking_state {
	BOOTH_TRACK_NO_PLAYER = 0,   /* no markers in the capture area */
	BOOTH_TRACK_SEARCHING = 1,   /* markers seen, clusters not labelled yet */
	BOOTH_TRACK_TRACKING = 2,    /* all three clusters labelled */
	BOOTH_TRACK_PARTIAL = 3,     /* some clusters or limbs hidden */
	BOOTH_TRACK_LOST = 4,        /* was tracking, lost everything < 2 s ago */
};

enum booth_test_pattern {
	BOOTH_PATTERN_OFF = 0,         /* normal capture */
	BOOTH_PATTERN_SIM_PERFORMER = 1, /* stream the scripted sim performer (checks the screen chain) */
	BOOTH_PATTERN_STROBE_BLINK = 2,  /* illuminators blink at 1 Hz (checks the strobe wiring) */
	BOOTH_PATTERN_CAMERA_ID = 3,     /* each camera blinks its LED id times (checks the cabling order) */
};

struct booth_heartbeat {
	uint8_t counter;       /* increments per heartbeat, wraps */
	uint8_t state;         /* enum booth_box_state */
	uint32_t uptime_s;     /* seconds since the daemon started */
	uint8_t proto_version; /* BOOTH_BUS_PROTO_VERSION */
};

struct booth_status {
	double fps;            /* marker frames per second sent, 0..655.35 (0.01 steps) */
	uint8_t cameras_ok;    /* bit i set: camera i delivered the last second's frames */
	uint8_t cameras_total; /* cameras configured, 0..8 */
	bool player_present;
	uint8_t tracking;      /* enum booth_tracking_state */
	uint8_t markers;       /* markers in the last frame (saturates at 255) */
	uint8_t drops;         /* frame groups dropped or partial in the last second (saturates) */
	double latency_p99_ms; /* sync edge -> datagram sent, p99 over the last second, 0..655.35 */
};

enum booth_command_kind {
	BOOTH_CMD_GAME = 1,
	BOOTH_CMD_ILLUMINATOR = 2,
	BOOTH_CMD_TEST_PATTERN = 3,
};

struct booth_command {
	enum booth_command_kind kind;
	union {
		struct {
			bool start;   /* true = start a game, false = stop it */
			uint8_t mode; /* game mode, passed to the host untouched */
		} game;
		struct {
			uint8_t level_pct;   /* 0..100 */
			uint8_t camera_mask; /* bit i = camera i; 0 = all cameras */
		} illuminator;
		struct {
			uint8_t pattern;     /* enum booth_test_pattern */
			uint8_t camera_mask; /* 0 = all cameras */
		} test_pattern;
	} u;
};

/* The message table (mirrors firmware/doppel_booth.dbc). */
struct booth_value_name {
	uint32_t raw;
	const char *name;
};

struct booth_signal {
	const char *name;
	uint8_t start_bit; /* Intel bit numbering: bit 0 = LSB of byte 0 */
	uint8_t length;    /* bits, 1..32 */
	double factor, offset;
	double min, max;   /* physical range; decoding rejects values outside it */
	const char *unit;  /* "" if none */
	const struct booth_value_name *values; /* named values (DBC VAL_), or NULL */
	size_t nvalues;
};

struct booth_message {
	uint32_t id;
	const char *name;
	uint8_t dlc;
	const char *sender; /* DBC node: "DOPPEL_BOX" or "BOOTH_CTRL" */
	const struct booth_signal *signals;
	size_t nsignals;
};

/* All messages; *n receives the count. Static storage, never NULL. */
const struct booth_message *booth_bus_messages(size_t *n);
/* The message with this standard id, or NULL. */
const struct booth_message *booth_bus_message(uint32_t id);

/* The ids the box receives (for CAN_RAW filters); *n receives the count. */
const uint32_t *booth_bus_rx_ids(size_t *n);

/* Generic signal packing. values[i] is the physical value of signal i.
 * pack: 0, or -ERANGE if a value is outside the signal's range or not a
 * whole multiple of its factor (err names the signal). unpack: 0, -ENOMSG
 * if the frame is not this message, -EBADMSG for a wrong length, an RTR or
 * extended frame, set padding bits, or a value outside its range (err says
 * which). err may be NULL. */
int booth_bus_pack(const struct booth_message *m, const double *values, struct bus_frame *out,
		   char *err, size_t errlen);
int booth_bus_unpack(const struct booth_message *m, const struct bus_frame *f, double *values,
		     char *err, size_t errlen);

/* Box side. Encoders: 0 or -ERANGE (a field outside its range; err says
 * which). booth_bus_decode_command: 0, -ENOMSG if the frame is not a
 * command (ignore it), -EBADMSG if it is malformed (err says why). */
int booth_bus_encode_heartbeat(const struct booth_heartbeat *h, struct bus_frame *out,
			       char *err, size_t errlen);
int booth_bus_encode_status(const struct booth_status *s, struct bus_frame *out, char *err,
			    size_t errlen);
int booth_bus_decode_command(const struct bus_frame *f, struct booth_command *out, char *err,
			     size_t errlen);

/* Booth-controller side (the sim peer, tools and tests). Same returns. */
int booth_bus_encode_command(const struct booth_command *c, struct bus_frame *out, char *err,
			     size_t errlen);
int booth_bus_decode_heartbeat(const struct bus_frame *f, struct booth_heartbeat *out,
			       char *err, size_t errlen);
int booth_bus_decode_status(const struct bus_frame *f, struct booth_status *out, char *err,
			    size_t errlen);

/* Short text of a command for logs ("game start mode 2"); returns buf. */
const char *booth_bus_command_str(const struct booth_command *c, char *buf, size_t len);

#ifdef __cplusplus
}
#endif
#endif
