/* libFuzzer: doppel-capd's control channel, what an attacker on the booth
 * network can send. The first byte picks what the rest is:
 *   0: a raw message for control_check(): it must be refused (the HMAC
 *      cannot be forged), with a reason, and remember nothing;
 *   1: a command signed with the right key (u16 command, u32 request_id,
 *      u8 byte to alter, body): accepted once, refused as a replay the
 *      second time, refused once any byte is altered; its body then goes
 *      through control_parse();
 *   2: a command body for control_parse() (u8 command, body): parsed or
 *      refused with a reason, never a crash.
 * The nonces are fresh random bytes, as the daemon's own are. */
#include <sodium.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "app/control.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static struct control_key key = { .len = 32 };
static uint8_t msg[70000];

static void parse_body(int cmd, const uint8_t *body, uint32_t len)
{
	struct control_args a;
	char reason[256] = "";
	int rc = control_parse(cmd, body, len, &a, reason, sizeof(reason));
	if (rc != CONTROL_OK && !reason[0])
		abort(); /* every refusal says why */
	if (rc == CONTROL_OK && cmd == CONTROL_RECORD_START && (!a.name[0] || a.name[0] == '.' || strchr(a.name, '/')))
		abort(); /* a recording name must stay inside record.dir */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static int ready;
	struct control_guard *g;
	struct doppel_control m;
	char reason[256] = "";
	if (!ready) {
		if (sodium_init() < 0)
			abort();
		for (int i = 0; i < 32; i++)
			key.key[i] = (uint8_t)(i * 37 + 11);
		ready = 1;
	}
	if (size < 1 || size > 65536)
		return 0;
	g = calloc(1, sizeof(*g));
	if (!g)
		return 0;
	switch (data[0] % 3) {
	case 0: {
		uint8_t *copy = malloc(size - 1 ? size - 1 : 1); /* exact size: ASan sees over-reads */
		memcpy(copy, data + 1, size - 1);
		int rc = control_check(g, &key, copy, size - 1, &m, reason, sizeof(reason));
		if (rc == CONTROL_OK || !reason[0] || g->have_counter || g->nnonces)
			abort();
		free(copy);
		break;
	}
	case 1: {
		if (size < 8)
			break;
		uint16_t cmd = (uint16_t)(data[1] | data[2] << 8);
		uint32_t id = (uint32_t)data[3] | (uint32_t)data[4] << 8 | (uint32_t)data[5] << 16 | (uint32_t)data[6] << 24;
		uint8_t alter = data[7];
		const uint8_t *body = data + 8;
		uint32_t blen = (uint32_t)(size - 8);
		int n = control_encode(&key, msg, sizeof(msg), DOPPEL_MSG_CONTROL_REQUEST, 1, 0, cmd, 0, id, body, blen);
		if (n < 0)
			break;
		if (control_check(g, &key, msg, (size_t)n, &m, reason, sizeof(reason)) != CONTROL_OK)
			abort(); /* a correctly signed fresh request is accepted */
		if (m.command != cmd || m.request_id != id || m.body_length != blen ||
		    (blen && memcmp(m.body, body, blen)))
			abort();
		if (control_check(g, &key, msg, (size_t)n, &m, reason, sizeof(reason)) != CONTROL_E_REPLAY)
			abort(); /* the same bytes twice: a replay */
		parse_body(cmd, m.body, m.body_length);
		/* One byte altered in transit, the CRC made right again. */
		uint8_t *copy = malloc((size_t)n);
		memcpy(copy, msg, (size_t)n);
		copy[(size_t)alter * 257 % (size_t)n] ^= (uint8_t)(alter | 1);
		doppel_wire_reseal(copy, (size_t)n);
		struct control_guard *g2 = calloc(1, sizeof(*g2));
		if (memcmp(copy, msg, (size_t)n) &&
		    control_check(g2, &key, copy, (size_t)n, &m, reason, sizeof(reason)) == CONTROL_OK)
			abort(); /* an altered message passed the HMAC */
		free(g2);
		free(copy);
		break;
	}
	default:
		if (size >= 2)
			parse_body(data[1], data + 2, (uint32_t)(size - 2));
		break;
	}
	free(g);
	return 0;
}
