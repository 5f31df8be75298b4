/* control.c - authentication, replay guard and command bodies of the
 * control channel (see control.h). */
#include "app/control.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *const command_names[] = {
	[CONTROL_STATUS] = "status",
	[CONTROL_SET_EXPOSURE] = "set-exposure",
	[CONTROL_SET_THRESHOLD] = "set-threshold",
	[CONTROL_SET_FPS] = "set-fps",
	[CONTROL_SNAPSHOT] = "snapshot",
	[CONTROL_UPLOAD_CALIBRATION] = "upload-calibration",
	[CONTROL_RECORD_START] = "record-start",
	[CONTROL_RECORD_STOP] = "record-stop",
	[CONTROL_LEARN_MASK] = "learn-mask",
};

const char *control_command_name(int cmd)
{
	return cmd >= 1 && cmd <= CONTROL_COMMAND_MAX ? command_names[cmd] : "unknown";
}

const char *control_status_name(int status)
{
	switch (status) {
	case CONTROL_OK: return "ok";
	case CONTROL_E_AUTH: return "authentication failed";
	case CONTROL_E_REPLAY: return "replayed or stale request";
	case CONTROL_E_MALFORMED: return "malformed request";
	case CONTROL_E_COMMAND: return "unknown command";
	case CONTROL_E_VALUE: return "invalid value";
	case CONTROL_E_FAILED: return "failed";
	case CONTROL_E_BUSY: return "busy";
	}
	return "unknown status";
}

int control_key_load(struct control_key *k, const char *path, char *err, size_t errlen)
{
	struct stat st;
	ssize_t n;
	int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
	int rc;

	if (fd < 0) {
		rc = -errno;
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		return rc;
	}
	if (fstat(fd, &st) || !S_ISREG(st.st_mode)) {
		snprintf(err, errlen, "%s: not a regular file", path);
		close(fd);
		return -EINVAL;
	}
	if (st.st_mode & 077) {
		snprintf(err, errlen, "%s: mode %04o lets others read the key; chmod 600 it", path,
			 (unsigned)(st.st_mode & 07777));
		close(fd);
		return -EPERM;
	}
	n = read(fd, k->key, sizeof(k->key));
	if (n >= 0 && (size_t)n == sizeof(k->key)) {
		uint8_t extra;
		if (read(fd, &extra, 1) > 0)
			n = (ssize_t)sizeof(k->key) + 1;
	}
	close(fd);
	if (n < CONTROL_KEY_MIN || n > CONTROL_KEY_MAX) {
		snprintf(err, errlen, "%s: key of %zd bytes, must be %d..%d bytes", path, n, CONTROL_KEY_MIN,
			 CONTROL_KEY_MAX);
		sodium_memzero(k, sizeof(*k));
		return -EINVAL;
	}
	k->len = (size_t)n;
	return 0;
}

static void hmac(const struct control_key *k, const uint8_t *msg, size_t len, uint8_t out[32])
{
	crypto_auth_hmacsha256_state st;
	static const uint8_t zero[DOPPEL_WIRE_TAG_SIZE];
	/* The tag covers the message with the CRC (20..23) and the tag zeroed. */
	crypto_auth_hmacsha256_init(&st, k->key, k->len);
	crypto_auth_hmacsha256_update(&st, msg, 20);
	crypto_auth_hmacsha256_update(&st, zero, 4);
	crypto_auth_hmacsha256_update(&st, msg + 24, DOPPEL_WIRE_CONTROL_TAG_OFFSET - 24);
	crypto_auth_hmacsha256_update(&st, zero, DOPPEL_WIRE_TAG_SIZE);
	crypto_auth_hmacsha256_update(&st, msg + DOPPEL_WIRE_CONTROL_TAG_OFFSET + DOPPEL_WIRE_TAG_SIZE,
				      len - DOPPEL_WIRE_CONTROL_TAG_OFFSET - DOPPEL_WIRE_TAG_SIZE);
	crypto_auth_hmacsha256_final(&st, out);
}

int control_sign(const struct control_key *k, uint8_t *msg, size_t len)
{
	if (len < DOPPEL_WIRE_CONTROL_TAG_OFFSET + DOPPEL_WIRE_TAG_SIZE)
		return -EINVAL;
	hmac(k, msg, len, msg + DOPPEL_WIRE_CONTROL_TAG_OFFSET);
	return doppel_wire_reseal(msg, len) ? -EINVAL : 0;
}

int control_tag_ok(const struct control_key *k, const uint8_t *msg, size_t len)
{
	uint8_t t[32];
	if (len < DOPPEL_WIRE_CONTROL_TAG_OFFSET + DOPPEL_WIRE_TAG_SIZE)
		return 0;
	hmac(k, msg, len, t);
	return sodium_memcmp(t, msg + DOPPEL_WIRE_CONTROL_TAG_OFFSET, 32) == 0;
}

int control_check(struct control_guard *g, const struct control_key *k, const uint8_t *buf, size_t len,
		  struct doppel_control *msg, char *reason, size_t rlen)
{
	struct doppel_header hdr;
	struct doppel_wire_diag diag;
	char dummy[8];

	if (!reason) {
		reason = dummy;
		rlen = sizeof(dummy);
	}
	if (doppel_wire_decode_control(buf, len, &hdr, msg, &diag)) {
		snprintf(reason, rlen, "%s: %s", diag.field, diag.message);
		return CONTROL_E_MALFORMED;
	}
	if (hdr.type != DOPPEL_MSG_CONTROL_REQUEST) {
		snprintf(reason, rlen, "a %s where a CONTROL_REQUEST belongs", doppel_wire_type_name(hdr.type));
		return CONTROL_E_MALFORMED;
	}
	if (hdr.payload_length + DOPPEL_WIRE_HEADER_SIZE != len) {
		snprintf(reason, rlen, "trailing bytes after the message");
		return CONTROL_E_MALFORMED;
	}
	if (!control_tag_ok(k, buf, len)) {
		snprintf(reason, rlen, "HMAC tag does not match (wrong key or altered message)");
		return CONTROL_E_AUTH;
	}
	if (g->have_counter && (int64_t)msg->request_id <= (int64_t)g->last_counter) {
		snprintf(reason, rlen, "counter %u is not above the last accepted %u", msg->request_id,
			 g->last_counter);
		return CONTROL_E_REPLAY;
	}
	for (int i = 0; i < g->nnonces; i++)
		if (!memcmp(g->nonces[i], msg->nonce, DOPPEL_WIRE_NONCE_SIZE)) {
			snprintf(reason, rlen, "nonce seen before");
			return CONTROL_E_REPLAY;
		}
	g->have_counter = 1;
	g->last_counter = msg->request_id;
	memcpy(g->nonces[g->next_nonce], msg->nonce, DOPPEL_WIRE_NONCE_SIZE);
	g->next_nonce = (g->next_nonce + 1) % CONTROL_NONCES;
	if (g->nnonces < CONTROL_NONCES)
		g->nnonces++;
	return CONTROL_OK;
}

uint32_t control_next_counter(const struct control_guard *g)
{
	return g->have_counter ? g->last_counter + 1 : 1;
}

/* Ranges of the numeric commands. */
static int value_range(int cmd, int64_t *lo, int64_t *hi)
{
	switch (cmd) {
	case CONTROL_SET_EXPOSURE: *lo = 50; *hi = 20000; return 1;
	case CONTROL_SET_THRESHOLD: *lo = 1; *hi = 254; return 1;
	case CONTROL_SET_FPS: *lo = 1; *hi = 250; return 1;
	case CONTROL_LEARN_MASK: *lo = 1; *hi = 1000; return 1;
	}
	return 0;
}

int control_parse(int cmd, const uint8_t *body, uint32_t len, struct control_args *out, char *reason,
		  size_t rlen)
{
	int64_t lo, hi;
	cJSON *j = NULL, *v;
	int rc = CONTROL_OK;

	memset(out, 0, sizeof(*out));
	if (cmd < 1 || cmd > CONTROL_COMMAND_MAX) {
		snprintf(reason, rlen, "command %d is not one of 1..%d", cmd, CONTROL_COMMAND_MAX);
		return CONTROL_E_COMMAND;
	}
	if (cmd == CONTROL_UPLOAD_CALIBRATION)
		return len ? CONTROL_OK : (snprintf(reason, rlen, "upload-calibration: empty body"), CONTROL_E_MALFORMED);
	if (cmd == CONTROL_STATUS || cmd == CONTROL_SNAPSHOT || cmd == CONTROL_RECORD_STOP) {
		if (len) {
			snprintf(reason, rlen, "%s takes no body", control_command_name(cmd));
			return CONTROL_E_MALFORMED;
		}
		return CONTROL_OK;
	}
	if (!len || memchr(body, 0, len)) {
		snprintf(reason, rlen, "%s: the body must be a JSON object", control_command_name(cmd));
		return CONTROL_E_MALFORMED;
	}
	j = cJSON_ParseWithLength((const char *)body, len);
	if (!j || !cJSON_IsObject(j)) {
		snprintf(reason, rlen, "%s: the body is not a JSON object", control_command_name(cmd));
		rc = CONTROL_E_MALFORMED;
		goto out;
	}
	if (value_range(cmd, &lo, &hi)) {
		v = cJSON_GetObjectItemCaseSensitive(j, "value");
		if (!cJSON_IsNumber(v) || v->valuedouble != floor(v->valuedouble) || v->valuedouble < (double)lo ||
		    v->valuedouble > (double)hi) {
			snprintf(reason, rlen, "%s: \"value\" must be an integer %lld..%lld", control_command_name(cmd),
				 (long long)lo, (long long)hi);
			rc = CONTROL_E_VALUE;
			goto out;
		}
		out->value = (int64_t)v->valuedouble;
	} else if (cmd == CONTROL_RECORD_START) {
		v = cJSON_GetObjectItemCaseSensitive(j, "name");
		size_t n = cJSON_IsString(v) ? strlen(v->valuestring) : 0;
		int ok = n > 0 && n < sizeof(out->name) && v->valuestring[0] != '.';
		for (size_t i = 0; ok && i < n; i++) {
			char ch = v->valuestring[i];
			ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
			     ch == '_' || ch == '-' || ch == '.';
		}
		if (!ok) {
			snprintf(reason, rlen, "record-start: \"name\" must be a file name of 1..%zu characters "
				 "[A-Za-z0-9_.-], not starting with '.'", sizeof(out->name) - 1);
			rc = CONTROL_E_VALUE;
			goto out;
		}
		memcpy(out->name, v->valuestring, n + 1);
	}
out:
	cJSON_Delete(j);
	return rc;
}

int control_encode(const struct control_key *k, uint8_t *out, size_t cap, int type, uint16_t box_id,
		   uint32_t sequence, uint16_t command, uint16_t status, uint32_t request_id, const void *body,
		   uint32_t body_len)
{
	struct doppel_header hdr = { 0 };
	struct doppel_control m = { 0 };
	int n;

	hdr.box_id = box_id;
	hdr.sequence = sequence;
	m.command = command;
	m.status = status;
	m.request_id = request_id;
	randombytes_buf(m.nonce, sizeof(m.nonce));
	m.body = body;
	m.body_length = body_len;
	n = doppel_wire_encode_control(out, cap, &hdr, type, &m);
	if (n < 0)
		return n;
	if (control_sign(k, out, (size_t)n))
		return DOPPEL_WIRE_E_INVAL;
	return n;
}
