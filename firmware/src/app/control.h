/* control.h - the control channel's pure part: authentication of
 * CONTROL_REQUEST messages (HMAC-SHA-256 with a pre-shared key, libsodium),
 * replay protection (a fresh nonce and a strictly increasing counter, the
 * request_id), the command table and the parsing of command bodies. The
 * daemon applies accepted commands; nothing here touches sockets.
 *
 * Authentication: the tag is HMAC-SHA-256 over the whole encoded message
 * with the CRC field and the tag set to zero (common/PROTOCOL.md). A
 * request is accepted only if its CRC and tag are right, its request_id is
 * greater than every request_id accepted before (over the daemon's
 * lifetime; the status command reports the next one to use) and its nonce
 * is not among the last CONTROL_NONCES accepted.
 */
#ifndef DOPPEL_APP_CONTROL_H
#define DOPPEL_APP_CONTROL_H

#include <stddef.h>
#include <stdint.h>

#include "doppel/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CONTROL_KEY_MIN 32
#define CONTROL_KEY_MAX 256
#define CONTROL_NONCES 256

enum control_command {
	CONTROL_STATUS = 1,         /* -> JSON status */
	CONTROL_SET_EXPOSURE = 2,   /* {"value": microseconds} */
	CONTROL_SET_THRESHOLD = 3,  /* {"value": DN} */
	CONTROL_SET_FPS = 4,        /* {"value": Hz} */
	CONTROL_SNAPSHOT = 5,       /* -> IMAGE_CHUNKs of the next full group, then the response */
	CONTROL_UPLOAD_CALIBRATION = 6, /* body: calibration.json text */
	CONTROL_RECORD_START = 7,   /* {"name": "file.rec"} in record.dir */
	CONTROL_RECORD_STOP = 8,
	CONTROL_LEARN_MASK = 9,     /* {"value": groups} */
	CONTROL_COMMAND_MAX = 9,
};

/* Response status codes. */
enum control_status {
	CONTROL_OK = 0,
	CONTROL_E_AUTH = 1,      /* bad or missing tag */
	CONTROL_E_REPLAY = 2,    /* counter not increasing or nonce seen */
	CONTROL_E_MALFORMED = 3, /* not a valid CONTROL_REQUEST / body */
	CONTROL_E_COMMAND = 4,   /* unknown command */
	CONTROL_E_VALUE = 5,     /* value out of range / invalid file */
	CONTROL_E_FAILED = 6,    /* valid, but applying it failed */
	CONTROL_E_BUSY = 7,      /* e.g. already recording */
};

const char *control_command_name(int cmd);
const char *control_status_name(int status);

struct control_key {
	uint8_t key[CONTROL_KEY_MAX];
	size_t len;
};

/* Reads the key file: it must be a regular file of mode 0600 or stricter
 * (no group/other bits) holding CONTROL_KEY_MIN..MAX bytes. 0 or -errno /
 * -EPERM / -EINVAL with "FILE: reason" in err. */
int control_key_load(struct control_key *k, const char *path, char *err, size_t errlen);

/* Computes the tag of an encoded control message in place and refreshes its
 * CRC (the sender's side). 0 or -EINVAL. */
int control_sign(const struct control_key *k, uint8_t *msg, size_t len);

/* 1 if the tag of the encoded message is right (constant-time compare). */
int control_tag_ok(const struct control_key *k, const uint8_t *msg, size_t len);

struct control_guard {
	int have_counter;
	uint32_t last_counter;
	uint8_t nonces[CONTROL_NONCES][DOPPEL_WIRE_NONCE_SIZE];
	int nnonces, next_nonce;
};

/* Checks one received message: CRC and format, type REQUEST, tag, then the
 * counter and nonce. On CONTROL_OK the counter and nonce are remembered and
 * *msg is filled (body points into buf). Otherwise nothing is remembered and
 * reason (if not NULL) gets one line. Returns an enum control_status. */
int control_check(struct control_guard *g, const struct control_key *k, const uint8_t *buf, size_t len,
		  struct doppel_control *msg, char *reason, size_t rlen);

/* The next counter value a client should use. */
uint32_t control_next_counter(const struct control_guard *g);

/* A parsed command body. */
struct control_args {
	int64_t value;          /* SET_*, LEARN_MASK */
	char name[128];         /* RECORD_START */
};

/* Parses and range-checks the body of an authenticated command. Returns
 * CONTROL_OK, CONTROL_E_COMMAND or CONTROL_E_MALFORMED / CONTROL_E_VALUE
 * with one line in reason. */
int control_parse(int cmd, const uint8_t *body, uint32_t len, struct control_args *out, char *reason,
		  size_t rlen);

/* Encodes and signs a message (request or response) into out. Returns the
 * size or a negative DOPPEL_WIRE_E_* code. The nonce is drawn fresh. */
int control_encode(const struct control_key *k, uint8_t *out, size_t cap, int type, uint16_t box_id,
		   uint32_t sequence, uint16_t command, uint16_t status, uint32_t request_id, const void *body,
		   uint32_t body_len);

#ifdef __cplusplus
}
#endif
#endif
