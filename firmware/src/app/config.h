/* config.h - the daemon's configuration: one table of every key with its
 * type, default and allowed range (config.c), an INI reader (libinih) that
 * validates each key against it, and a writer of the documented default
 * file. Errors name the file, the line, the key and the allowed range.
 *
 * Keys are "section.key" ("camera.fps"); the same names are accepted by
 * config_set() for command-line overrides.
 */
#ifndef DOPPEL_APP_CONFIG_H
#define DOPPEL_APP_CONFIG_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CONFIG_STR_MAX 256
#define CONFIG_ERR_MAX 4608 /* = LOG_MSG_MAX: a path and a sentence */

struct capd_config {
	/* [camera] */
	char camera_backend[32];
	int camera_fps;
	int camera_exposure_us;
	int camera_threshold;
	char camera_payload[16];     /* image | stripes */
	char camera_source[CONFIG_STR_MAX];
	char camera_script[32];
	double camera_cadence_hz;
	int camera_seed;
	int camera_strays;
	int camera_loop;
	char camera_faults[CONFIG_STR_MAX];
	/* [sync] */
	char sync_backend[32];
	char sync_role[16];          /* master | slave */
	double sync_jitter_us;
	char sync_chip[64];          /* gpiod: "gpiochip0" or a /dev path */
	int sync_line;               /* gpiod: sync output (master) or input (slave) line */
	int sync_strobe_line;        /* gpiod: strobe-enable output line; -1 = none */
	int sync_strobe_lead_us;     /* strobe on this long before the sync edge */
	/* [frames] */
	int frames_deadline_us;
	int frames_realtime_priority;
	/* [vision] */
	char vision_calibration[CONFIG_STR_MAX];
	char vision_markerset[CONFIG_STR_MAX];
	/* [network] */
	char network_dest[CONFIG_STR_MAX];
	char network_status_dest[CONFIG_STR_MAX];
	int network_ttl;
	char network_multicast_if[64];
	int network_box_id;
	int network_status_hz;
	/* [control] */
	char control_listen[CONFIG_STR_MAX];
	char control_key_file[CONFIG_STR_MAX];
	int control_max_clients;
	/* [bus] */
	char bus_backend[32];        /* "" = no booth bus */
	char bus_ifname[CONFIG_STR_MAX];
	char bus_record[CONFIG_STR_MAX];
	/* [record] */
	char record_file[CONFIG_STR_MAX];
	char record_notes[CONFIG_STR_MAX];
	/* [log] */
	char log_level[16];          /* error | warn | info | debug */
	int log_frame_rate;          /* per-frame messages allowed per second */
};

enum config_type { CONFIG_INT, CONFIG_DOUBLE, CONFIG_STRING, CONFIG_ENUM };

struct config_key {
	const char *name;        /* "camera.fps" */
	enum config_type type;
	const char *def;         /* default, as written in the file */
	double min, max;         /* CONFIG_INT/DOUBLE: inclusive; CONFIG_STRING: max length */
	const char *choices;     /* CONFIG_ENUM: "a|b|c" */
	const char *help;        /* one line */
	size_t offset, size;     /* field in struct capd_config */
	int reloadable;          /* may change on SIGHUP without a restart */
};

/* The table; *n gets its length. */
const struct config_key *config_keys(int *n);

/* Fills c with every default. */
void config_default(struct capd_config *c);

/* Sets key (section.key) from text. 0, or -EINVAL / -ENOENT with a
 * one-line reason in err ("camera.fps: 500 is out of range 1..250"). */
int config_set(struct capd_config *c, const char *key, const char *value, char *err, size_t errlen);

/* Reads an INI file over c (keys it lacks keep their value). On error c is
 * unchanged and err holds "FILE:LINE: section.key: reason (range)". 0,
 * -ENOENT (cannot open, reason in err) or -EINVAL. Duplicate keys, unknown
 * sections and keys are errors. */
int config_load(struct capd_config *c, const char *path, char *err, size_t errlen);

/* Checks the cross-key rules (e.g. a replay source given for replay). */
int config_validate(const struct capd_config *c, char *err, size_t errlen);

/* Writes the documented default file (every key, its range and help). */
int config_write_default(FILE *f);

/* Names of keys whose value differs between a and b that cannot change
 * without a restart, comma-separated into buf; 0 if none, else the count. */
int config_restart_needed(const struct capd_config *a, const struct capd_config *b, char *buf, size_t len);

#ifdef __cplusplus
}
#endif
#endif
