/* recording.h - the recording format of doppel-capd --record: every input of
 * the core (sync edges, camera frames or stripes, deadline expiries,
 * parameter changes, CAN frames) with the time it reached the core, so a
 * replay through the same core gives the same marker frames bit for bit.
 *
 * File layout (little-endian; versioned like Box2D's recordings):
 *   header, 32 bytes: magic "DPPLREC\0", u16 major (1), u16 minor (0),
 *     u32 metadata length (<= 1 MiB), u32 CRC32C of the metadata, 12 bytes 0
 *   metadata: JSON object, UTF-8: format "doppel-capd-recording", rig,
 *     date, notes, box_id, fps, deadline_us, threshold, exposure_us,
 *     calibration (calibration.json text), markerset (marker-set JSON text)
 *   records, each a 24-byte header: u8 type, 3 bytes 0, u32 payload length,
 *     u64 t_ns (core time), u32 CRC32C over header (CRC bytes zero) and
 *     payload, 4 bytes 0; then the payload:
 *     SYNC   16: u32 sync_id, u32 0, u64 edge t_ns
 *     FRAME  40 + data: u16 cam, u8 payload, u8 0, u32 flags, u32 sync_id,
 *            u16 width, u16 height, u64 t_exposure, u64 t_available,
 *            u32 count (pixels: width*height; stripes: n), u32 0; data =
 *            the pixels row-major, or n stripes of 20 bytes (u16 y, x0, x1,
 *            u8 peak, u8 0, u32 weight, u64 weight_x)
 *     EXPIRE 0
 *     PARAM  16 + text: u32 key (enum rec_param), u32 text length, i64 value
 *     CAN    24: u32 id, u8 flags, u8 dlc, u16 0, 8 data, u64 t_ns
 * A reader of the same major version skips record types it does not know.
 */
#ifndef DOPPEL_APP_RECORDING_H
#define DOPPEL_APP_RECORDING_H

#include <stddef.h>
#include <stdint.h>

#include "hal/bus.h"
#include "hal/cam.h"
#include "hal/sync.h"

#ifdef __cplusplus
extern "C" {
#endif

#define REC_MAJOR 1
#define REC_MINOR 0
#define REC_MAX_METADATA (1u << 20)
#define REC_MAX_STRIPES 65536u

enum rec_type { REC_SYNC = 1, REC_FRAME = 2, REC_EXPIRE = 3, REC_PARAM = 4, REC_CAN = 5 };

enum rec_param {
	REC_PARAM_THRESHOLD = 1,   /* value */
	REC_PARAM_DEADLINE_NS = 2, /* value */
	REC_PARAM_CALIBRATION = 3, /* text: calibration.json */
	REC_PARAM_LEARN_MASK = 4,  /* value: groups */
	REC_PARAM_EXPOSURE_US = 5, /* value */
	REC_PARAM_RESET = 6,       /* core_reset() */
};

struct rec_record {
	enum rec_type type;
	uint64_t t_ns;
	struct sync_event sync;   /* REC_SYNC */
	struct cam_frame frame;   /* REC_FRAME; data points into the reader */
	int param;                /* REC_PARAM */
	int64_t value;
	const char *text;         /* REC_PARAM, NUL-terminated, in the reader */
	size_t text_len;
	struct bus_frame can;     /* REC_CAN */
};

struct rec_writer;
struct rec_reader;

/* Creates path (written as path.tmpPID, renamed into place by
 * rec_writer_close). metadata is a JSON object text. 0 or -errno, with a
 * one-line reason in err. */
int rec_writer_create(struct rec_writer **out, const char *path, const char *metadata, char *err,
		      size_t errlen);
int rec_write_sync(struct rec_writer *w, uint64_t t_ns, const struct sync_event *ev);
int rec_write_frame(struct rec_writer *w, uint64_t t_ns, const struct cam_frame *f);
int rec_write_expire(struct rec_writer *w, uint64_t t_ns);
int rec_write_param(struct rec_writer *w, uint64_t t_ns, int param, int64_t value, const char *text);
int rec_write_can(struct rec_writer *w, uint64_t t_ns, const struct bus_frame *f);
/* Flushes, closes and renames into place; on any earlier write error the
 * file is removed instead and the error returned. Frees w. */
int rec_writer_close(struct rec_writer *w, char *err, size_t errlen);

/* Opens and checks the header and metadata. 0, or -errno / -EINVAL with
 * "FILE: reason" in err. */
int rec_reader_open(struct rec_reader **out, const char *path, char *err, size_t errlen);
void rec_reader_close(struct rec_reader *r);
/* The metadata text (NUL-terminated) and the format version. */
const char *rec_reader_metadata(const struct rec_reader *r);
void rec_reader_version(const struct rec_reader *r, int *major, int *minor);
/* Reads the next record. 1, 0 at the clean end of the file, or -EINVAL /
 * -EIO with "FILE: record N at byte B: reason" in err. Pointers in *out
 * are valid until the next call. */
int rec_reader_next(struct rec_reader *r, struct rec_record *out, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
