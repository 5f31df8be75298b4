/* candump.h - the candump log format of can-utils (candump -l, canplayer):
 *
 *   (1436509052.249713) can0 123#DEADBEEF
 *   (1436509052.250000) can0 12345678#0102      extended id: 8 hex digits
 *   (1436509052.260000) can0 123#R              remote request (optionally #R<len>)
 *
 * One frame per line: the timestamp in seconds with 1..9 fractional digits,
 * the interface name (1..16 printable characters), the id (3 hex digits for
 * a standard frame, 8 for an extended one), '#', then 0..8 data bytes as
 * hex pairs. Blank lines and lines starting with '#' are skipped. CAN FD
 * ("##") and error frames are rejected: the booth bus is classic CAN.
 *
 * Parsing and formatting are pure; the reader and writer at the end do the
 * file I/O (the writer atomically: temp file, then rename on close).
 */
#ifndef DOPPEL_HAL_CANDUMP_H
#define DOPPEL_HAL_CANDUMP_H

#include <stddef.h>
#include <stdint.h>

#include "hal/booth_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CANDUMP_IFACE_MAX 16
#define CANDUMP_LINE_MAX 128 /* longest valid line is 56 characters */

struct candump_record {
	uint64_t t_ns; /* timestamp, nanoseconds (of the log's clock) */
	char iface[CANDUMP_IFACE_MAX + 1];
	struct bus_frame frame;
};

/* Parses one line (without or with its trailing newline). Returns 1 for a
 * record, 0 for a blank or comment line (out untouched), -EINVAL for a bad
 * line (err says what is wrong and at which column). err may be NULL. */
int candump_parse(const char *line, struct candump_record *out, char *err, size_t errlen);

/* Formats one record as a line with its newline. Returns the length, or
 * -EINVAL (bad record: empty or too long interface name, id too large,
 * len > 8) or -ENOSPC (cap too small; CANDUMP_LINE_MAX always suffices). */
int candump_format(const struct candump_record *r, char *buf, size_t cap);

/* Reads a log line by line. open: 0, or -errno (err names the file).
 * next: 1 (a record in *out), 0 at the end, or -EINVAL/-EIO with err as
 * "file:line: problem"; lines longer than CANDUMP_LINE_MAX are errors. */
struct candump_reader;
int candump_reader_open(struct candump_reader **out, const char *path, char *err, size_t errlen);
int candump_reader_next(struct candump_reader *r, struct candump_record *out, char *err,
			size_t errlen);
void candump_reader_close(struct candump_reader *r);

/* Writes a log atomically: records go to a temporary file beside path;
 * candump_writer_close() flushes, syncs and renames it into place and
 * returns 0 or -errno (then path is untouched). candump_writer_abort()
 * removes the temporary file. write: 0 or -errno. */
struct candump_writer;
int candump_writer_open(struct candump_writer **out, const char *path, char *err, size_t errlen);
int candump_writer_write(struct candump_writer *w, const struct candump_record *r);
int candump_writer_close(struct candump_writer *w, char *err, size_t errlen);
void candump_writer_abort(struct candump_writer *w);

#ifdef __cplusplus
}
#endif
#endif
