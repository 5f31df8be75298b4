/* config.c - the configuration table and its INI reader (see config.h). */
#include "app/config.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define F(field) offsetof(struct capd_config, field), sizeof(((struct capd_config *)0)->field)

/* The one list of keys. The default file (config_write_default) and the
 * docs come from it; tests check firmware/capd.conf against it. */
static const struct config_key keys[] = {
	{ "camera.backend", CONFIG_STRING, "sim", 1, 31, NULL,
	  "camera backend: sim, images (frame folder), replay (a recording) or a hardware one (--list-backends)",
	  F(camera_backend), 0 },
	{ "camera.fps", CONFIG_INT, "100", 1, 250, NULL, "frame rate, Hz", F(camera_fps), 1 },
	{ "camera.exposure_us", CONFIG_INT, "2000", 50, 20000, NULL, "exposure time, microseconds",
	  F(camera_exposure_us), 1 },
	{ "camera.threshold", CONFIG_INT, "32", 1, 254, NULL, "blob threshold, DN", F(camera_threshold), 1 },
	{ "camera.payload", CONFIG_ENUM, "image", 0, 0, "image|stripes",
	  "what the cameras send: whole images or thresholded stripes", F(camera_payload), 0 },
	{ "camera.source", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "images: the frame folder (DIR/camN/NNNNNN.pgm); replay: the recording", F(camera_source), 0 },
	{ "camera.script", CONFIG_ENUM, "perform", 0, 0, "perform|idle|punches|walk|turn|dodge|step|demo",
	  "sim: the performer's script", F(camera_script), 0 },
	{ "camera.cadence_hz", CONFIG_DOUBLE, "1.8", 0.5, 3.0, NULL, "sim: steps per second of the walk script",
	  F(camera_cadence_hz), 0 },
	{ "camera.seed", CONFIG_INT, "1", 0, 2147483647, NULL, "sim: noise and stray seed", F(camera_seed), 0 },
	{ "camera.strays", CONFIG_INT, "0", 0, 32, NULL, "sim: stray reflections per camera", F(camera_strays), 0 },
	{ "camera.loop", CONFIG_INT, "0", 0, 1, NULL, "images: start over at the end of the folder",
	  F(camera_loop), 0 },
	{ "camera.faults", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "sim: injected faults, ';'-separated stop:CAM:START_S:LEN_S or late:CAM:START_S:LEN_S:DELAY_MS",
	  F(camera_faults), 0 },
	{ "sync.backend", CONFIG_STRING, "sim", 1, 31, NULL, "sync/strobe backend: sim or gpiod",
	  F(sync_backend), 0 },
	{ "sync.role", CONFIG_ENUM, "master", 0, 0, "master|slave",
	  "master generates the sync pulses, slave timestamps external ones", F(sync_role), 0 },
	{ "sync.jitter_us", CONFIG_DOUBLE, "0", 0, 1000, NULL, "sim: RMS jitter of the pulse times, microseconds",
	  F(sync_jitter_us), 0 },
	{ "sync.chip", CONFIG_STRING, "gpiochip0", 1, 63, NULL, "gpiod: the GPIO chip (gpiochipN or a /dev path)",
	  F(sync_chip), 0 },
	{ "sync.sync_line", CONFIG_INT, "0", 0, 1023, NULL,
	  "gpiod: the sync line (an output on the master, the input on a slave)", F(sync_line), 0 },
	{ "sync.strobe_line", CONFIG_INT, "-1", -1, 1023, NULL,
	  "gpiod: the strobe-enable output line; -1 = no strobe line", F(sync_strobe_line), 0 },
	{ "sync.strobe_lead_us", CONFIG_INT, "100", 0, 10000, NULL,
	  "strobe-enable goes on this long before the sync edge, microseconds", F(sync_strobe_lead_us), 0 },
	{ "frames.deadline_us", CONFIG_INT, "6000", 200, 50000, NULL,
	  "a frame group is published (partial, flagged) this long after its sync edge at the latest",
	  F(frames_deadline_us), 1 },
	{ "frames.realtime_priority", CONFIG_INT, "0", 0, 99, NULL,
	  "SCHED_FIFO priority of the daemon's loop (needs CAP_SYS_NICE); 0 = normal scheduling",
	  F(frames_realtime_priority), 0 },
	{ "vision.calibration", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "calibration.json of the rig; empty with the sim camera = the simulated rig's own",
	  F(vision_calibration), 1 },
	{ "vision.markerset", CONFIG_STRING, "booth13.json", 1, CONFIG_STR_MAX - 1, NULL,
	  "marker-set file (a bare name is looked up in the data folder)", F(vision_markerset), 0 },
	{ "network.dest", CONFIG_STRING, "127.0.0.1:41000", 1, CONFIG_STR_MAX - 1, NULL,
	  "where marker frames and status go: HOST:PORT, unicast or multicast (224.0.0.0/4)",
	  F(network_dest), 1 },
	{ "network.status_dest", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "where STATUS goes if not to network.dest (HOST:PORT; empty = network.dest)", F(network_status_dest), 1 },
	{ "network.ttl", CONFIG_INT, "1", 1, 255, NULL, "multicast TTL", F(network_ttl), 1 },
	{ "network.multicast_if", CONFIG_STRING, "", 0, 63, NULL,
	  "multicast: the IPv4 address of the interface to send on; empty = the kernel's choice",
	  F(network_multicast_if), 1 },
	{ "network.box_id", CONFIG_INT, "1", 0, 65535, NULL, "box id in every message header",
	  F(network_box_id), 1 },
	{ "network.status_hz", CONFIG_INT, "1", 1, 10, NULL, "STATUS messages per second", F(network_status_hz), 1 },
	{ "control.listen", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "TCP control channel address HOST:PORT; empty = no control channel", F(control_listen), 0 },
	{ "control.key_file", CONFIG_STRING, "/etc/doppel/capd.key", 1, CONFIG_STR_MAX - 1, NULL,
	  "pre-shared HMAC-SHA-256 key (32 bytes or more, mode 0600)", F(control_key_file), 0 },
	{ "control.max_clients", CONFIG_INT, "4", 1, 16, NULL, "control connections at once",
	  F(control_max_clients), 0 },
	{ "bus.backend", CONFIG_STRING, "", 0, 31, NULL,
	  "booth CAN bus backend: socketcan, sim, or empty for no booth bus", F(bus_backend), 0 },
	{ "bus.ifname", CONFIG_STRING, "can0", 1, 127, NULL,
	  "socketcan: the interface; sim: a peer name, or replay:FILE to play a candump log", F(bus_ifname), 0 },
	{ "bus.record", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "write the booth bus traffic to this candump log; empty = no log", F(bus_record), 0 },
	{ "record.file", CONFIG_STRING, "", 0, CONFIG_STR_MAX - 1, NULL,
	  "record every raw input to this file from the start; empty = no recording (recordings started over "
	  "the control channel go in this file's folder, or /var/lib/doppel)", F(record_file), 0 },
	{ "record.notes", CONFIG_STRING, "", 0, 200, NULL, "free text in the recording's header",
	  F(record_notes), 0 },
	{ "log.level", CONFIG_ENUM, "info", 0, 0, "error|warn|info|debug", "messages at or above this level",
	  F(log_level), 1 },
	{ "log.frame_rate", CONFIG_INT, "5", 1, 1000, NULL, "per-frame messages allowed per second (per kind)",
	  F(log_frame_rate), 1 },
};

const struct config_key *config_keys(int *n)
{
	*n = (int)(sizeof(keys) / sizeof(keys[0]));
	return keys;
}

static const struct config_key *find_key(const char *name)
{
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++)
		if (!strcmp(keys[i].name, name))
			return &keys[i];
	return NULL;
}

static void range_text(const struct config_key *k, char *buf, size_t len)
{
	switch (k->type) {
	case CONFIG_INT:
		snprintf(buf, len, "an integer %.0f..%.0f", k->min, k->max);
		break;
	case CONFIG_DOUBLE:
		snprintf(buf, len, "a number %g..%g", k->min, k->max);
		break;
	case CONFIG_ENUM:
		snprintf(buf, len, "one of %s", k->choices);
		break;
	case CONFIG_STRING:
		snprintf(buf, len, "text of %.0f..%.0f characters", k->min, k->max);
		break;
	}
}

static int enum_has(const char *choices, const char *v)
{
	size_t n = strlen(v);
	const char *p = choices;
	if (!n)
		return 0;
	while (*p) {
		const char *e = strchr(p, '|');
		size_t l = e ? (size_t)(e - p) : strlen(p);
		if (l == n && !strncmp(p, v, n))
			return 1;
		if (!e)
			break;
		p = e + 1;
	}
	return 0;
}

/* Parses and range-checks one value into the field of k. */
static int set_key(struct capd_config *c, const struct config_key *k, const char *v, char *err, size_t errlen)
{
	char range[128], *end;
	char *field = (char *)c + k->offset;

	range_text(k, range, sizeof(range));
	switch (k->type) {
	case CONFIG_INT: {
		errno = 0;
		long x = strtol(v, &end, 10);
		if (errno || end == v || *end || x < (long)k->min || x > (long)k->max) {
			snprintf(err, errlen, "%s: '%s' is not %s", k->name, v, range);
			return -EINVAL;
		}
		*(int *)field = (int)x;
		return 0;
	}
	case CONFIG_DOUBLE: {
		errno = 0;
		double x = strtod(v, &end);
		if (errno || end == v || *end || !isfinite(x) || x < k->min || x > k->max) {
			snprintf(err, errlen, "%s: '%s' is not %s", k->name, v, range);
			return -EINVAL;
		}
		*(double *)field = x;
		return 0;
	}
	case CONFIG_ENUM:
		if (!enum_has(k->choices, v)) {
			snprintf(err, errlen, "%s: '%s' is not %s", k->name, v, range);
			return -EINVAL;
		}
		break;
	case CONFIG_STRING: {
		size_t n = strlen(v);
		if (n < (size_t)k->min || n > (size_t)k->max || n >= k->size) {
			snprintf(err, errlen, "%s: '%.40s%s' is not %s", k->name, v, n > 40 ? "..." : "", range);
			return -EINVAL;
		}
		break;
	}
	}
	snprintf(field, k->size, "%s", v);
	return 0;
}

void config_default(struct capd_config *c)
{
	char err[CONFIG_ERR_MAX];
	memset(c, 0, sizeof(*c));
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++)
		if (set_key(c, &keys[i], keys[i].def, err, sizeof(err)))
			abort(); /* a default outside its own range is a programming error */
}

int config_set(struct capd_config *c, const char *key, const char *value, char *err, size_t errlen)
{
	const struct config_key *k = find_key(key);
	if (!k) {
		snprintf(err, errlen, "%s: unknown key (see doppel-capd --print-config)", key);
		return -ENOENT;
	}
	return set_key(c, k, value, err, errlen);
}

struct load_ctx {
	struct capd_config tmp;
	unsigned char seen[sizeof(keys) / sizeof(keys[0])];
	char msg[CONFIG_ERR_MAX];
	FILE *f;
	int line;     /* lines read so far */
	int err_line; /* line of the first key error, 0 if none */
	int bad_line; /* line that is not text or too long, 0 if none */
};

/* inih's line reader, counting lines so a key error knows its line, and
 * refusing what is not a text line: a control byte (a binary file) or a
 * line longer than inih's buffer (which would split it silently). */
static char *read_line(char *str, int num, void *stream)
{
	struct load_ctx *ctx = stream;
	int n = 0, c = EOF;

	if (ctx->bad_line)
		return NULL;
	while (n < num - 1 && (c = getc(ctx->f)) != EOF) {
		if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) {
			ctx->bad_line = ctx->line + 1;
			snprintf(ctx->msg, sizeof(ctx->msg), "byte 0x%02x is not text (a binary file?)", c);
			return NULL;
		}
		str[n++] = (char)c;
		if (c == '\n')
			break;
	}
	if (n == 0)
		return NULL;
	if (c != '\n' && c != EOF && n == num - 1) {
		ctx->bad_line = ctx->line + 1;
		snprintf(ctx->msg, sizeof(ctx->msg), "longer than %d characters", num - 2);
		return NULL;
	}
	str[n] = '\0';
	ctx->line++;
	return str;
}

static int on_key(void *user, const char *section, const char *name, const char *value)
{
	struct load_ctx *ctx = user;
	char full[128];
	const struct config_key *k;
	char msg[CONFIG_ERR_MAX];
	int ok;

	if (ctx->err_line)
		return 1; /* only the first error is reported */
	ok = 0;
	msg[0] = '\0';

	snprintf(full, sizeof(full), "%s.%s", section, name);
	k = find_key(full);
	if (!section[0])
		snprintf(msg, sizeof(msg), "%s: a key outside any [section]", name);
	else if (!k)
		snprintf(msg, sizeof(msg), "%s: unknown key", full);
	else if (ctx->seen[k - keys])
		snprintf(msg, sizeof(msg), "%s: given twice", full);
	else
		ok = set_key(&ctx->tmp, k, value, msg, sizeof(msg)) == 0;
	if (k)
		ctx->seen[k - keys] = 1;
	if (!ok) {
		ctx->err_line = ctx->line;
		snprintf(ctx->msg, sizeof(ctx->msg), "%s", msg);
	}
	return ok;
}

int config_load(struct capd_config *c, const char *path, char *err, size_t errlen)
{
	struct load_ctx *ctx = calloc(1, sizeof(*ctx));
	FILE *f;
	int line, rc = 0;

	if (!ctx) {
		snprintf(err, errlen, "%s: out of memory", path);
		return -ENOMEM;
	}
	ctx->tmp = *c;
	f = fopen(path, "r");
	if (!f) {
		rc = -errno;
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		free(ctx);
		return rc == -ENOENT ? -ENOENT : rc;
	}
	ctx->f = f;
	struct stat st;
	if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "%s: is a directory, not a configuration file", path);
		fclose(f);
		free(ctx);
		return -EISDIR;
	}
	line = ini_parse_stream(read_line, ctx, on_key, ctx);
	if (ctx->bad_line) {
		snprintf(err, errlen, "%s:%d: %s", path, ctx->bad_line, ctx->msg);
		rc = -EINVAL;
	} else if (!line && ferror(f)) {
		snprintf(err, errlen, "%s: read error", path);
		rc = -EIO;
	} else if (line > 0) {
		snprintf(err, errlen, "%s:%d: %s", path, line,
			 line == ctx->err_line ? ctx->msg : "not an INI line (key = value or [section])");
		rc = -EINVAL;
	} else if (line < 0) {
		snprintf(err, errlen, "%s: cannot read (%s)", path, line == -2 ? "out of memory" : "open failed");
		rc = -EIO;
	}
	fclose(f);
	if (!rc)
		*c = ctx->tmp;
	free(ctx);
	return rc;
}

int config_validate(const struct capd_config *c, char *err, size_t errlen)
{
	if ((!strcmp(c->camera_backend, "images") || !strcmp(c->camera_backend, "replay")) && !c->camera_source[0]) {
		snprintf(err, errlen, "camera.source: the %s backend needs a source (%s)", c->camera_backend,
			 !strcmp(c->camera_backend, "images") ? "a frame folder" : "a recording file");
		return -EINVAL;
	}
	if (!strcmp(c->camera_backend, "replay") && c->record_file[0]) {
		snprintf(err, errlen, "record.file: a replay cannot be recorded again (it is the recording)");
		return -EINVAL;
	}
	if (1000000 / c->camera_fps <= c->camera_exposure_us) {
		snprintf(err, errlen, "camera.exposure_us: %d us does not fit the %d Hz frame period",
			 c->camera_exposure_us, c->camera_fps);
		return -EINVAL;
	}
	return 0;
}

int config_write_default(FILE *f)
{
	char section[32] = "", range[128];
	fprintf(f, "# doppel-capd configuration (/etc/doppel/capd.conf).\n"
		   "# Generated by `doppel-capd --print-config` from the daemon's key table;\n"
		   "# every key is shown with its default. Flags override the file.\n");
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
		const struct config_key *k = &keys[i];
		const char *dot = strchr(k->name, '.');
		size_t sl = (size_t)(dot - k->name);
		if (strlen(section) != sl || strncmp(section, k->name, sl)) {
			snprintf(section, sizeof(section), "%.*s", (int)sl, k->name);
			fprintf(f, "\n[%s]\n", section);
		}
		range_text(k, range, sizeof(range));
		fprintf(f, "# %s (%s%s)\n%s = %s\n", k->help, range, k->reloadable ? "; SIGHUP reloads it" : "",
			dot + 1, k->def);
	}
	return ferror(f) ? -EIO : 0;
}

int config_restart_needed(const struct capd_config *a, const struct capd_config *b, char *buf, size_t len)
{
	int n = 0;
	size_t used = 0;
	if (len)
		buf[0] = '\0';
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++) {
		const struct config_key *k = &keys[i];
		const char *fa = (const char *)a + k->offset, *fb = (const char *)b + k->offset;
		int same = (k->type == CONFIG_STRING || k->type == CONFIG_ENUM) ? !strncmp(fa, fb, k->size)
										  : !memcmp(fa, fb, k->size);
		if (k->reloadable || same)
			continue;
		if (used < len) {
			int w = snprintf(buf + used, len - used, "%s%s", n ? ", " : "", k->name);
			if (w > 0)
				used += (size_t)w;
		}
		n++;
	}
	return n;
}
