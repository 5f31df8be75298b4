/* test_capd_config.c - the daemon's configuration table and INI reader:
 * defaults, every bad-file case with the message it must give (file, line,
 * key, range), and the shipped firmware/capd.conf against the table. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/config.h"
#include "capd_check.h"

static const char *write_tmp(const char *name, const char *text)
{
	static char path[256];
	FILE *f;
	snprintf(path, sizeof(path), "/tmp/capd_config_test_%ld_%s", (long)getpid(), name);
	f = fopen(path, "w");
	if (!f)
		abort();
	fputs(text, f);
	fclose(f);
	return path;
}

int main(void)
{
	struct capd_config c, d;
	char err[CONFIG_ERR_MAX];
	int n;
	const struct config_key *keys = config_keys(&n);

	config_default(&c);
	CHECK_EQ(c.camera_fps, 100, "default fps");
	CHECK(!strcmp(c.camera_backend, "sim"), "default backend sim");
	CHECK_EQ(config_validate(&c, err, sizeof(err)), 0, "defaults validate");

	/* Every key: its default parses, min and max are accepted, one past is not. */
	for (int i = 0; i < n; i++) {
		char v[64];
		config_default(&d);
		CHECK(config_set(&d, keys[i].name, keys[i].def, err, sizeof(err)) == 0, "%s default: %s", keys[i].name, err);
		if (keys[i].type == CONFIG_INT) {
			snprintf(v, sizeof(v), "%.0f", keys[i].max + 1);
			CHECK(config_set(&d, keys[i].name, v, err, sizeof(err)) == -EINVAL, "%s: max+1 accepted", keys[i].name);
			CHECK_HAS(err, keys[i].name, "range error names the key");
			snprintf(v, sizeof(v), "%.0f", keys[i].min);
			CHECK(config_set(&d, keys[i].name, v, err, sizeof(err)) == 0, "%s: min refused", keys[i].name);
		}
	}

	/* Legend, file text, what the one-line error must contain. */
	static const struct { const char *legend, *text, *want[3]; } bad[] = {
		{ "out of range", "[camera]\nfps = 500\n", { ":2:", "camera.fps", "1..250" } },
		{ "not a number", "[camera]\n\nexposure_us = fast\n", { ":3:", "camera.exposure_us", "50..20000" } },
		{ "trailing junk in a number", "[camera]\nfps = 100x\n", { ":2:", "camera.fps", "integer" } },
		{ "unknown key", "[camera]\nfsp = 100\n", { ":2:", "camera.fsp", "unknown key" } },
		{ "unknown section", "[camra]\nfps = 100\n", { ":2:", "camra.fps", "unknown" } },
		{ "key outside a section", "fps = 100\n", { ":1:", "fps", "section" } },
		{ "duplicate key", "[camera]\nfps = 100\nfps = 90\n", { ":3:", "camera.fps", "twice" } },
		{ "bad enum", "[camera]\npayload = jpeg\n", { ":2:", "camera.payload", "image|stripes" } },
		{ "not INI", "[camera\nfps = 100\n", { ":1:", "INI", "" } },
		{ "double out of range", "[sync]\njitter_us = -1\n", { ":2:", "sync.jitter_us", "0..1000" } },
		{ "string too long", "[camera]\nscript = aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\n", { ":2:", "camera.script", "one of" } },
		{ "control byte (a binary file)", "[camera]\nfps = 1\00100\n", { ":2:", "0x01", "not text" } },
		{ "a line inih would split", "[camera]\nsource = "
		  "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx"
		  "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx\n",
		  { ":2:", "longer than", "characters" } },
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		const char *path = write_tmp("bad.conf", bad[i].text);
		config_default(&c);
		d = c;
		err[0] = '\0';
		CHECK(config_load(&c, path, err, sizeof(err)) == -EINVAL, "%s: not refused", bad[i].legend);
		CHECK(!strchr(err, '\n'), "%s: message is one line", bad[i].legend);
		CHECK_HAS(err, path, bad[i].legend);
		for (int k = 0; k < 3; k++)
			CHECK_HAS(err, bad[i].want[k], bad[i].legend);
		CHECK(!memcmp(&c, &d, sizeof(c)), "%s: a refused file changed the config", bad[i].legend);
		unlink(path);
	}
	config_default(&c);
	CHECK(config_load(&c, "/nonexistent/capd.conf", err, sizeof(err)) == -ENOENT, "missing file");
	CHECK_HAS(err, "/nonexistent/capd.conf", "missing file named");

	/* A good file overrides only what it sets. */
	{
		const char *path = write_tmp("good.conf", "# comment\n[camera]\nfps = 120\n[network]\ndest = 10.0.0.2:5000\n");
		config_default(&c);
		CHECK_EQ(config_load(&c, path, err, sizeof(err)), 0, "good file loads");
		CHECK_EQ(c.camera_fps, 120, "fps from the file");
		CHECK(!strcmp(c.network_dest, "10.0.0.2:5000"), "dest from the file");
		CHECK_EQ(c.camera_threshold, 32, "untouched key keeps its default");
		unlink(path);
	}

	/* Cross-key rules. */
	config_default(&c);
	config_set(&c, "camera.backend", "images", err, sizeof(err));
	CHECK(config_validate(&c, err, sizeof(err)) == -EINVAL, "images without a source");
	CHECK_HAS(err, "camera.source", "names the missing key");
	config_default(&c);
	config_set(&c, "camera.fps", "250", err, sizeof(err));
	config_set(&c, "camera.exposure_us", "5000", err, sizeof(err));
	CHECK(config_validate(&c, err, sizeof(err)) == -EINVAL, "exposure longer than the period");

	/* Reload rules: restart-only keys are named. */
	config_default(&c);
	d = c;
	config_set(&d, "camera.backend", "images", err, sizeof(err));
	config_set(&d, "camera.threshold", "40", err, sizeof(err));
	char keysbuf[256];
	CHECK_EQ(config_restart_needed(&c, &d, keysbuf, sizeof(keysbuf)), 1, "one restart-only change");
	CHECK_HAS(keysbuf, "camera.backend", "restart key named");

	/* The shipped default file is the table's (regenerate with
	 * doppel-capd --print-config > firmware/capd.conf), and it loads. */
	{
		char *gen = NULL, *file;
		size_t glen = 0, flen;
		FILE *g = open_memstream(&gen, &glen);
		config_write_default(g);
		fclose(g);
		FILE *f = fopen("firmware/capd.conf", "r");
		CHECK(f != NULL, "firmware/capd.conf exists (run from the project root)");
		if (f) {
			file = calloc(1, 1 << 16);
			flen = fread(file, 1, (1 << 16) - 1, f);
			fclose(f);
			CHECK(flen == glen && !memcmp(file, gen, glen),
			      "firmware/capd.conf differs from doppel-capd --print-config (regenerate it)");
			free(file);
		}
		config_default(&c);
		CHECK_EQ(config_load(&c, "firmware/capd.conf", err, sizeof(err)), 0, "shipped config loads");
		config_default(&d);
		CHECK(!memcmp(&c, &d, sizeof(c)), "shipped config = the defaults");
		free(gen);
	}
	CHECK_DONE();
}
