/* test_capd_control.c - control-channel authentication and replay guard:
 * a signed request passes once; a wrong key, an altered byte, a repeated
 * counter or nonce, a response, trailing bytes and garbage are rejected and
 * leave the guard as it was; command bodies are range-checked; the key
 * file must be private. */
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "app/control.h"
#include "capd_check.h"

static struct control_key key_of(uint8_t fill)
{
	struct control_key k;
	memset(&k, 0, sizeof(k));
	memset(k.key, fill, 32);
	k.len = 32;
	return k;
}

static int enc(const struct control_key *k, uint8_t *buf, size_t cap, int type, uint16_t cmd, uint32_t counter,
	       const char *body)
{
	return control_encode(k, buf, cap, type, 1, 0, cmd, 0, counter, body, body ? (uint32_t)strlen(body) : 0);
}

int main(void)
{
	struct control_key k = key_of(0x5a), wrong = key_of(0x5b);
	struct control_guard g, before;
	struct doppel_control msg;
	uint8_t buf[512], copy[512];
	char reason[256];
	int n;

	if (sodium_init() < 0)
		return 1;
	memset(&g, 0, sizeof(g));
	n = enc(&k, buf, sizeof(buf), DOPPEL_MSG_CONTROL_REQUEST, CONTROL_SET_THRESHOLD, 5, "{\"value\":40}");
	CHECK(n > 0, "encode");
	CHECK_EQ(control_check(&g, &k, buf, (size_t)n, &msg, reason, sizeof(reason)), CONTROL_OK, "signed request passes");
	CHECK_EQ(msg.command, CONTROL_SET_THRESHOLD, "command decoded");
	CHECK_EQ(control_next_counter(&g), 6, "next counter");
	CHECK_EQ(control_check(&g, &k, buf, (size_t)n, &msg, reason, sizeof(reason)), CONTROL_E_REPLAY,
		 "the same message again is a replay");

	/* Legend: each case must be rejected with its status and leave the guard unchanged. */
	struct { const char *legend; int want; } cases[] = {
		{ "wrong key", CONTROL_E_AUTH },
		{ "altered body byte, CRC refreshed", CONTROL_E_AUTH },
		{ "altered byte, CRC not refreshed", CONTROL_E_MALFORMED },
		{ "counter not above the last", CONTROL_E_REPLAY },
		{ "a response instead of a request", CONTROL_E_MALFORMED },
		{ "trailing byte", CONTROL_E_MALFORMED },
		{ "truncated", CONTROL_E_MALFORMED },
		{ "zero tag (unauthenticated)", CONTROL_E_AUTH },
		{ "nonce seen before with a new counter", CONTROL_E_REPLAY },
	};
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		size_t len;
		n = enc(i == 0 ? &wrong : &k, buf, sizeof(buf),
			i == 4 ? DOPPEL_MSG_CONTROL_RESPONSE : DOPPEL_MSG_CONTROL_REQUEST, CONTROL_SET_THRESHOLD,
			i == 3 ? 5 : 100 + (uint32_t)i, "{\"value\":41}");
		len = (size_t)n;
		switch (i) {
		case 1: buf[len - 3] ^= 1; doppel_wire_reseal(buf, len); break;
		case 2: buf[len - 3] ^= 1; break;
		case 5: buf[len] = 0; len++; break;
		case 6: len -= 5; break;
		case 7: memset(buf + DOPPEL_WIRE_CONTROL_TAG_OFFSET, 0, 32); doppel_wire_reseal(buf, len); break;
		case 8: {
			/* Re-sign the first accepted message's nonce with a fresh counter. */
			uint8_t first[512];
			int m = enc(&k, first, sizeof(first), DOPPEL_MSG_CONTROL_REQUEST, CONTROL_STATUS, 200, NULL);
			CHECK_EQ(control_check(&g, &k, first, (size_t)m, &msg, reason, sizeof(reason)), CONTROL_OK, "fresh status");
			memcpy(copy, first, (size_t)m);
			copy[DOPPEL_WIRE_HEADER_SIZE + 8] = 201; /* request_id low byte */
			control_sign(&k, copy, (size_t)m);
			memcpy(buf, copy, (size_t)m);
			len = (size_t)m;
			break;
		}
		}
		before = g;
		int st = control_check(&g, &k, buf, len, &msg, reason, sizeof(reason));
		CHECK(st == cases[i].want, "%s: status %d, want %d (%s)", cases[i].legend, st, cases[i].want, reason);
		CHECK(!memcmp(&before, &g, sizeof(g)), "%s: a rejected message changed the guard", cases[i].legend);
	}
	/* Garbage of every length up to 200 bytes never passes. */
	for (size_t len = 0; len < 200; len++) {
		randombytes_buf(buf, len);
		CHECK(control_check(&g, &k, buf, len, &msg, reason, sizeof(reason)) != CONTROL_OK, "garbage of %zu bytes", len);
	}

	/* Bodies: legend, command, body, expected status. */
	struct { const char *legend; int cmd; const char *body; int want; } bodies[] = {
		{ "threshold in range", CONTROL_SET_THRESHOLD, "{\"value\":40}", CONTROL_OK },
		{ "threshold 0", CONTROL_SET_THRESHOLD, "{\"value\":0}", CONTROL_E_VALUE },
		{ "threshold not an integer", CONTROL_SET_THRESHOLD, "{\"value\":40.5}", CONTROL_E_VALUE },
		{ "threshold as text", CONTROL_SET_THRESHOLD, "{\"value\":\"40\"}", CONTROL_E_VALUE },
		{ "fps too high", CONTROL_SET_FPS, "{\"value\":1000}", CONTROL_E_VALUE },
		{ "exposure ok", CONTROL_SET_EXPOSURE, "{\"value\":1500}", CONTROL_OK },
		{ "not JSON", CONTROL_SET_EXPOSURE, "value=3", CONTROL_E_MALFORMED },
		{ "JSON array", CONTROL_SET_EXPOSURE, "[1]", CONTROL_E_MALFORMED },
		{ "status with a body", CONTROL_STATUS, "{}", CONTROL_E_MALFORMED },
		{ "status", CONTROL_STATUS, "", CONTROL_OK },
		{ "record name ok", CONTROL_RECORD_START, "{\"name\":\"take_1.rec\"}", CONTROL_OK },
		{ "record name with a slash", CONTROL_RECORD_START, "{\"name\":\"../etc/passwd\"}", CONTROL_E_VALUE },
		{ "record name hidden", CONTROL_RECORD_START, "{\"name\":\".x\"}", CONTROL_E_VALUE },
		{ "learn mask ok", CONTROL_LEARN_MASK, "{\"value\":30}", CONTROL_OK },
		{ "unknown command", 77, "", CONTROL_E_COMMAND },
		{ "empty calibration", CONTROL_UPLOAD_CALIBRATION, "", CONTROL_E_MALFORMED },
	};
	for (size_t i = 0; i < sizeof(bodies) / sizeof(bodies[0]); i++) {
		struct control_args a;
		int st = control_parse(bodies[i].cmd, (const uint8_t *)bodies[i].body, (uint32_t)strlen(bodies[i].body), &a,
				       reason, sizeof(reason));
		CHECK(st == bodies[i].want, "%s: status %d, want %d (%s)", bodies[i].legend, st, bodies[i].want, reason);
	}

	/* Key files: private and 32..256 bytes. */
	{
		char path[128];
		struct control_key lk;
		char err[256];
		snprintf(path, sizeof(path), "/tmp/capd_key_test_%ld", (long)getpid());
		int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
		CHECK(fd >= 0 && write(fd, k.key, 32) == 32, "write key");
		close(fd);
		CHECK_EQ(control_key_load(&lk, path, err, sizeof(err)), 0, "0600 key loads");
		CHECK(lk.len == 32 && !memcmp(lk.key, k.key, 32), "key content");
		chmod(path, 0644);
		CHECK(control_key_load(&lk, path, err, sizeof(err)) == -EPERM, "0644 key refused");
		CHECK_HAS(err, "chmod 600", "says how to fix");
		chmod(path, 0600);
		fd = open(path, O_WRONLY | O_TRUNC);
		CHECK(write(fd, "short", 5) == 5, "write short key");
		close(fd);
		CHECK(control_key_load(&lk, path, err, sizeof(err)) == -EINVAL, "5-byte key refused");
		CHECK_HAS(err, "32..256", "names the size range");
		unlink(path);
	}
	CHECK_DONE();
}
