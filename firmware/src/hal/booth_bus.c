/* booth_bus.c - booth bus message table and codec (see booth_bus.h). */
#include "hal/booth_bus.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define N(a) (sizeof(a) / sizeof((a)[0]))

static const struct booth_value_name box_state_names[] = {
	{0, "starting"}, {1, "ready"}, {2, "in_game"}, {3, "fault"},
};
static const struct booth_value_name tracking_names[] = {
	{0, "no_player"}, {1, "searching"}, {2, "tracking"}, {3, "partial"}, {4, "lost"},
};
static const struct booth_value_name game_names[] = {
	{0, "stop"}, {1, "start"},
};
static const struct booth_value_name pattern_names[] = {
	{0, "off"}, {1, "sim_performer"}, {2, "strobe_blink"}, {3, "camera_id"},
};

/* The message table: firmware/doppel_booth.dbc must say the same (a test
 * checks it). Signal order = the order of the values[] arrays. */
static const struct booth_signal heartbeat_sig[] = {
	{"counter", 0, 8, 1, 0, 0, 255, "", NULL, 0},
	{"box_state", 8, 8, 1, 0, 0, 3, "", box_state_names, N(box_state_names)},
	{"uptime", 16, 32, 1, 0, 0, 4294967295.0, "s", NULL, 0},
	{"proto_version", 48, 8, 1, 0, 0, 255, "", NULL, 0},
};
static const struct booth_signal status_sig[] = {
	{"fps", 0, 16, 0.01, 0, 0, 655.35, "Hz", NULL, 0},
	{"cameras_ok", 16, 8, 1, 0, 0, 255, "", NULL, 0},
	{"cameras_total", 24, 4, 1, 0, 0, 8, "", NULL, 0},
	{"player_present", 28, 1, 1, 0, 0, 1, "", NULL, 0},
	{"tracking_state", 29, 3, 1, 0, 0, 4, "", tracking_names, N(tracking_names)},
	{"markers", 32, 8, 1, 0, 0, 255, "", NULL, 0},
	{"drops", 40, 8, 1, 0, 0, 255, "", NULL, 0},
	{"latency_p99", 48, 16, 0.01, 0, 0, 655.35, "ms", NULL, 0},
};
static const struct booth_signal game_sig[] = {
	{"command", 0, 8, 1, 0, 0, 1, "", game_names, N(game_names)},
	{"mode", 8, 8, 1, 0, 0, 255, "", NULL, 0},
};
static const struct booth_signal illum_sig[] = {
	{"level", 0, 8, 1, 0, 0, 100, "%", NULL, 0},
	{"camera_mask", 8, 8, 1, 0, 0, 255, "", NULL, 0},
};
static const struct booth_signal pattern_sig[] = {
	{"pattern", 0, 8, 1, 0, 0, 3, "", pattern_names, N(pattern_names)},
	{"camera_mask", 8, 8, 1, 0, 0, 255, "", NULL, 0},
};

static const struct booth_message messages[] = {
	{BOOTH_MSG_HEARTBEAT, "DOPPEL_HEARTBEAT", 7, "DOPPEL_BOX", heartbeat_sig, N(heartbeat_sig)},
	{BOOTH_MSG_STATUS, "DOPPEL_STATUS", 8, "DOPPEL_BOX", status_sig, N(status_sig)},
	{BOOTH_MSG_GAME, "BOOTH_GAME", 2, "BOOTH_CTRL", game_sig, N(game_sig)},
	{BOOTH_MSG_ILLUMINATOR, "BOOTH_ILLUMINATOR", 2, "BOOTH_CTRL", illum_sig, N(illum_sig)},
	{BOOTH_MSG_TEST_PATTERN, "BOOTH_TEST_PATTERN", 2, "BOOTH_CTRL", pattern_sig,
	 N(pattern_sig)},
};

static const uint32_t rx_ids[] = {BOOTH_MSG_GAME, BOOTH_MSG_ILLUMINATOR, BOOTH_MSG_TEST_PATTERN};

const struct booth_message *booth_bus_messages(size_t *n)
{
	*n = N(messages);
	return messages;
}

const struct booth_message *booth_bus_message(uint32_t id)
{
	for (size_t i = 0; i < N(messages); i++)
		if (messages[i].id == id)
			return &messages[i];
	return NULL;
}

const uint32_t *booth_bus_rx_ids(size_t *n)
{
	*n = N(rx_ids);
	return rx_ids;
}

static int fail(int rc, char *err, size_t errlen, const char *fmt, ...)
{
	if (err && errlen) {
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(err, errlen, fmt, ap);
		va_end(ap);
	}
	return rc;
}

static uint64_t load_le64(const struct bus_frame *f)
{
	uint64_t v = 0;
	for (int i = f->dlc - 1; i >= 0; i--)
		v = (v << 8) | f->data[i];
	return v;
}

static uint64_t field_mask(unsigned length)
{
	return length >= 64 ? ~0ull : ((1ull << length) - 1);
}

int booth_bus_pack(const struct booth_message *m, const double *values, struct bus_frame *out,
		   char *err, size_t errlen)
{
	uint64_t word = 0;

	for (size_t i = 0; i < m->nsignals; i++) {
		const struct booth_signal *s = &m->signals[i];
		double v = values[i];
		double raw;

		if (!(v >= s->min && v <= s->max)) /* also catches NaN */
			return fail(-ERANGE, err, errlen, "%s.%s: %g outside %g..%g", m->name,
				    s->name, v, s->min, s->max);
		raw = (v - s->offset) / s->factor;
		if (fabs(raw - nearbyint(raw)) > 1e-6 * (1 + fabs(raw)))
			return fail(-ERANGE, err, errlen, "%s.%s: %g is not a multiple of %g",
				    m->name, s->name, v, s->factor);
		raw = nearbyint(raw);
		if (raw < 0 || raw > (double)field_mask(s->length))
			return fail(-ERANGE, err, errlen, "%s.%s: %g does not fit %u bits", m->name,
				    s->name, v, (unsigned)s->length);
		word |= ((uint64_t)raw & field_mask(s->length)) << s->start_bit;
	}
	memset(out, 0, sizeof(*out));
	out->id = m->id;
	out->dlc = m->dlc;
	for (unsigned i = 0; i < m->dlc; i++)
		out->data[i] = (uint8_t)(word >> (8 * i));
	return 0;
}

int booth_bus_unpack(const struct booth_message *m, const struct bus_frame *f, double *values,
		     char *err, size_t errlen)
{
	uint64_t word, used = 0;

	if (f->id != m->id || (f->flags & (BUS_FRAME_EXTENDED | BUS_FRAME_ERROR)))
		return fail(-ENOMSG, err, errlen, "frame 0x%x is not %s", (unsigned)f->id, m->name);
	if (f->flags & BUS_FRAME_RTR)
		return fail(-EBADMSG, err, errlen, "%s: remote request frame, data expected",
			    m->name);
	if (f->dlc != m->dlc)
		return fail(-EBADMSG, err, errlen, "%s: %u data bytes, expected %u", m->name,
			    (unsigned)f->dlc, (unsigned)m->dlc);
	word = load_le64(f);
	for (size_t i = 0; i < m->nsignals; i++) {
		const struct booth_signal *s = &m->signals[i];
		uint64_t raw = (word >> s->start_bit) & field_mask(s->length);
		double v = (double)raw * s->factor + s->offset;

		used |= field_mask(s->length) << s->start_bit;
		/* The range check allows for the factor's rounding (0.01 steps). */
		if (v < s->min - 1e-9 * (1 + fabs(s->min)) || v > s->max + 1e-9 * (1 + fabs(s->max)))
			return fail(-EBADMSG, err, errlen, "%s.%s: %g outside %g..%g", m->name,
				    s->name, v, s->min, s->max);
		values[i] = v;
	}
	if (word & ~used & field_mask(8u * m->dlc))
		return fail(-EBADMSG, err, errlen, "%s: reserved bits set (0x%016llx)", m->name,
			    (unsigned long long)(word & ~used & field_mask(8u * m->dlc)));
	return 0;
}

int booth_bus_encode_heartbeat(const struct booth_heartbeat *h, struct bus_frame *out,
			       char *err, size_t errlen)
{
	double v[] = {h->counter, h->state, h->uptime_s, h->proto_version};
	return booth_bus_pack(booth_bus_message(BOOTH_MSG_HEARTBEAT), v, out, err, errlen);
}

int booth_bus_decode_heartbeat(const struct bus_frame *f, struct booth_heartbeat *out,
			       char *err, size_t errlen)
{
	double v[4];
	int rc = booth_bus_unpack(booth_bus_message(BOOTH_MSG_HEARTBEAT), f, v, err, errlen);
	if (rc)
		return rc;
	out->counter = (uint8_t)v[0];
	out->state = (uint8_t)v[1];
	out->uptime_s = (uint32_t)v[2];
	out->proto_version = (uint8_t)v[3];
	return 0;
}

int booth_bus_encode_status(const struct booth_status *s, struct bus_frame *out, char *err,
			    size_t errlen)
{
	/* fps and latency are measurements: round them to the 0.01 step
	 * (and clamp at the top) instead of refusing them. */
	double fps = nearbyint((s->fps > 655.35 ? 655.35 : s->fps) * 100) / 100;
	double lat = nearbyint((s->latency_p99_ms > 655.35 ? 655.35 : s->latency_p99_ms) * 100) /
		     100;
	double v[] = {fps, s->cameras_ok, s->cameras_total, s->player_present ? 1 : 0,
		      s->tracking, s->markers, s->drops, lat};
	return booth_bus_pack(booth_bus_message(BOOTH_MSG_STATUS), v, out, err, errlen);
}

int booth_bus_decode_status(const struct bus_frame *f, struct booth_status *out, char *err,
			    size_t errlen)
{
	double v[8];
	int rc = booth_bus_unpack(booth_bus_message(BOOTH_MSG_STATUS), f, v, err, errlen);
	if (rc)
		return rc;
	out->fps = v[0];
	out->cameras_ok = (uint8_t)v[1];
	out->cameras_total = (uint8_t)v[2];
	out->player_present = v[3] != 0;
	out->tracking = (uint8_t)v[4];
	out->markers = (uint8_t)v[5];
	out->drops = (uint8_t)v[6];
	out->latency_p99_ms = v[7];
	return 0;
}

int booth_bus_encode_command(const struct booth_command *c, struct bus_frame *out, char *err,
			     size_t errlen)
{
	double v[2];
	uint32_t id;

	switch (c->kind) {
	case BOOTH_CMD_GAME:
		id = BOOTH_MSG_GAME;
		v[0] = c->u.game.start ? 1 : 0;
		v[1] = c->u.game.mode;
		break;
	case BOOTH_CMD_ILLUMINATOR:
		id = BOOTH_MSG_ILLUMINATOR;
		v[0] = c->u.illuminator.level_pct;
		v[1] = c->u.illuminator.camera_mask;
		break;
	case BOOTH_CMD_TEST_PATTERN:
		id = BOOTH_MSG_TEST_PATTERN;
		v[0] = c->u.test_pattern.pattern;
		v[1] = c->u.test_pattern.camera_mask;
		break;
	default:
		return fail(-ERANGE, err, errlen, "command kind %d unknown", (int)c->kind);
	}
	return booth_bus_pack(booth_bus_message(id), v, out, err, errlen);
}

int booth_bus_decode_command(const struct bus_frame *f, struct booth_command *out, char *err,
			     size_t errlen)
{
	const struct booth_message *m;
	double v[2];
	int rc;

	if (f->flags & (BUS_FRAME_EXTENDED | BUS_FRAME_ERROR))
		return fail(-ENOMSG, err, errlen, "extended or error frame 0x%x is not a command",
			    (unsigned)f->id);
	if (f->id != BOOTH_MSG_GAME && f->id != BOOTH_MSG_ILLUMINATOR &&
	    f->id != BOOTH_MSG_TEST_PATTERN)
		return fail(-ENOMSG, err, errlen, "frame 0x%03x is not a command", (unsigned)f->id);
	m = booth_bus_message(f->id);
	rc = booth_bus_unpack(m, f, v, err, errlen);
	if (rc)
		return rc;
	memset(out, 0, sizeof(*out));
	switch (f->id) {
	case BOOTH_MSG_GAME:
		out->kind = BOOTH_CMD_GAME;
		out->u.game.start = v[0] != 0;
		out->u.game.mode = (uint8_t)v[1];
		break;
	case BOOTH_MSG_ILLUMINATOR:
		out->kind = BOOTH_CMD_ILLUMINATOR;
		out->u.illuminator.level_pct = (uint8_t)v[0];
		out->u.illuminator.camera_mask = (uint8_t)v[1];
		break;
	default:
		out->kind = BOOTH_CMD_TEST_PATTERN;
		out->u.test_pattern.pattern = (uint8_t)v[0];
		out->u.test_pattern.camera_mask = (uint8_t)v[1];
		break;
	}
	return 0;
}

const char *booth_bus_command_str(const struct booth_command *c, char *buf, size_t len)
{
	switch (c->kind) {
	case BOOTH_CMD_GAME:
		snprintf(buf, len, "game %s mode %u", c->u.game.start ? "start" : "stop",
			 (unsigned)c->u.game.mode);
		break;
	case BOOTH_CMD_ILLUMINATOR:
		snprintf(buf, len, "illuminator %u%% cameras 0x%02x",
			 (unsigned)c->u.illuminator.level_pct,
			 (unsigned)c->u.illuminator.camera_mask);
		break;
	case BOOTH_CMD_TEST_PATTERN:
		snprintf(buf, len, "test pattern %s cameras 0x%02x",
			 c->u.test_pattern.pattern < N(pattern_names)
				 ? pattern_names[c->u.test_pattern.pattern].name
				 : "?",
			 (unsigned)c->u.test_pattern.camera_mask);
		break;
	default:
		snprintf(buf, len, "command %d", (int)c->kind);
		break;
	}
	return buf;
}
