/* recording.c - writer and reader of the recording format (see recording.h). */
#include "app/recording.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "doppel/wire.h"
#include "io/atomic_file.h"

static const uint8_t rec_magic[8] = { 'D', 'P', 'P', 'L', 'R', 'E', 'C', 0 };

#define HDR 32
#define RHDR 24
#define STRIPE_BYTES 20
#define MAX_PAYLOAD (64u + 4096u * 4096u)

static void put16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static void put32(uint8_t *p, uint32_t v) { for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i)); }
static void put64(uint8_t *p, uint64_t v) { for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i)); }
static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static uint32_t get32(const uint8_t *p)
{
	return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static uint64_t get64(const uint8_t *p) { return (uint64_t)get32(p) | (uint64_t)get32(p + 4) << 32; }

/* ---- writer ---------------------------------------------------------- */

struct rec_writer {
	struct atomic_file out;
	FILE *f;
	char *path;
	int err;     /* first write error (-errno) */
	uint8_t *buf;
	size_t cap;
};

static int wbuf(struct rec_writer *w, size_t n)
{
	if (n <= w->cap)
		return 0;
	uint8_t *b = realloc(w->buf, n);
	if (!b)
		return -ENOMEM;
	w->buf = b;
	w->cap = n;
	return 0;
}

/* Finishes the record in w->buf (header + payload of len bytes) and writes it. */
static int emit(struct rec_writer *w, enum rec_type type, uint64_t t_ns, size_t len)
{
	uint8_t *h = w->buf;
	if (w->err)
		return w->err;
	memset(h, 0, RHDR);
	h[0] = (uint8_t)type;
	put32(h + 4, (uint32_t)len);
	put64(h + 8, t_ns);
	put32(h + 16, doppel_crc32c(0, h, RHDR + len));
	errno = 0;
	if (fwrite(h, 1, RHDR + len, w->f) != RHDR + len)
		w->err = errno ? -errno : -EIO; /* ENOSPC, EROFS, ...: the cause, for the log */
	return w->err;
}

int rec_writer_create(struct rec_writer **out, const char *path, const char *metadata, char *err,
		      size_t errlen)
{
	struct rec_writer *w = calloc(1, sizeof(*w));
	uint8_t h[HDR] = { 0 };
	size_t mlen = strlen(metadata);
	int rc;

	if (!w)
		return -ENOMEM;
	if (mlen > REC_MAX_METADATA) {
		snprintf(err, errlen, "%s: metadata of %zu bytes is over the %u-byte limit", path, mlen,
			 REC_MAX_METADATA);
		free(w);
		return -EINVAL;
	}
	if (!(w->path = strdup(path)) || wbuf(w, 1 << 16)) {
		rc = -ENOMEM;
		snprintf(err, errlen, "%s: cannot create (%s)", path, strerror(-rc));
		goto err_free;
	}
	if ((rc = atomic_file_open(&w->out, path, ATOMIC_FILE_FSYNC, err, errlen)))
		goto err_free;
	w->f = w->out.f;
	setvbuf(w->f, NULL, _IOFBF, 1 << 20);
	memcpy(h, rec_magic, 8);
	put16(h + 8, REC_MAJOR);
	put16(h + 10, REC_MINOR);
	put32(h + 12, (uint32_t)mlen);
	put32(h + 16, doppel_crc32c(0, metadata, mlen));
	/* Written through at once: a full or failing disk is refused here, with
	 * its cause, rather than later in the middle of the take. */
	errno = 0;
	if (fwrite(h, 1, HDR, w->f) != HDR || fwrite(metadata, 1, mlen, w->f) != mlen || fflush(w->f)) {
		rc = errno ? -errno : -EIO;
		snprintf(err, errlen, "%s: cannot write (%s)", path, strerror(-rc));
		atomic_file_abort(&w->out);
		goto err_free;
	}
	*out = w;
	return 0;
err_free:
	free(w->path);
	free(w->buf);
	free(w);
	return rc;
}

int rec_write_sync(struct rec_writer *w, uint64_t t_ns, const struct sync_event *ev)
{
	uint8_t *p = w->buf + RHDR;
	memset(p, 0, 16);
	put32(p, ev->sync_id);
	put64(p + 8, ev->t_ns);
	return emit(w, REC_SYNC, t_ns, 16);
}

int rec_write_frame(struct rec_writer *w, uint64_t t_ns, const struct cam_frame *f)
{
	size_t count = f->payload == CAM_PAYLOAD_IMAGE ? (size_t)f->width * (size_t)f->height : f->nstripes;
	size_t data = f->payload == CAM_PAYLOAD_IMAGE ? count : count * STRIPE_BYTES;
	uint8_t *p;
	int rc;

	if (f->cam < 0 || f->cam > 0xFFFF || f->width < 0 || f->width > 0xFFFF || f->height < 0 ||
	    f->height > 0xFFFF || 40 + data > MAX_PAYLOAD)
		return -EINVAL;
	if ((rc = wbuf(w, RHDR + 40 + data)))
		return rc;
	p = w->buf + RHDR;
	memset(p, 0, 40);
	put16(p, (uint16_t)f->cam);
	p[2] = (uint8_t)f->payload;
	put32(p + 4, f->flags);
	put32(p + 8, f->sync_id);
	put16(p + 12, (uint16_t)f->width);
	put16(p + 14, (uint16_t)f->height);
	put64(p + 16, f->t_exposure_ns);
	put64(p + 24, f->t_available_ns);
	put32(p + 32, (uint32_t)count);
	p += 40;
	if (f->payload == CAM_PAYLOAD_IMAGE) {
		for (int y = 0; y < f->height; y++)
			memcpy(p + (size_t)y * (size_t)f->width, f->pixels + (size_t)y * f->stride, (size_t)f->width);
	} else {
		for (size_t i = 0; i < count; i++, p += STRIPE_BYTES) {
			const struct blob_stripe *s = &f->stripes[i];
			put16(p, s->y);
			put16(p + 2, s->x0);
			put16(p + 4, s->x1);
			p[6] = s->peak;
			p[7] = 0;
			put32(p + 8, s->weight);
			put64(p + 12, s->weight_x);
		}
	}
	return emit(w, REC_FRAME, t_ns, 40 + data);
}

int rec_write_expire(struct rec_writer *w, uint64_t t_ns)
{
	return emit(w, REC_EXPIRE, t_ns, 0);
}

int rec_write_param(struct rec_writer *w, uint64_t t_ns, int param, int64_t value, const char *text)
{
	size_t tl = text ? strlen(text) : 0;
	int rc;
	if (tl > REC_MAX_METADATA)
		return -EINVAL;
	if ((rc = wbuf(w, RHDR + 16 + tl)))
		return rc;
	uint8_t *p = w->buf + RHDR;
	put32(p, (uint32_t)param);
	put32(p + 4, (uint32_t)tl);
	put64(p + 8, (uint64_t)value);
	if (tl)
		memcpy(p + 16, text, tl);
	return emit(w, REC_PARAM, t_ns, 16 + tl);
}

int rec_write_can(struct rec_writer *w, uint64_t t_ns, const struct bus_frame *f)
{
	uint8_t *p = w->buf + RHDR;
	memset(p, 0, 24);
	put32(p, f->id);
	p[4] = f->flags;
	p[5] = f->dlc;
	memcpy(p + 8, f->data, 8);
	put64(p + 16, f->t_ns);
	return emit(w, REC_CAN, t_ns, 24);
}

int rec_writer_close(struct rec_writer *w, char *err, size_t errlen)
{
	int rc = w->err;

	if (rc)
		atomic_file_abort(&w->out);
	else
		rc = atomic_file_commit(&w->out, err, errlen);
	if (rc)
		snprintf(err, errlen, "%s: recording not written (%s)", w->path, strerror(-rc));
	free(w->path);
	free(w->buf);
	free(w);
	return rc;
}

/* ---- reader ---------------------------------------------------------- */

struct rec_reader {
	FILE *f;
	char *path;
	char *meta;
	int major, minor;
	uint8_t *buf;
	size_t cap;
	struct blob_stripe *stripes;
	size_t stripe_cap;
	long index;
	uint64_t offset;
};

int rec_reader_open(struct rec_reader **out, const char *path, char *err, size_t errlen)
{
	struct rec_reader *r = calloc(1, sizeof(*r));
	uint8_t h[HDR];
	uint32_t mlen;
	int rc = -EINVAL;

	if (!r)
		return -ENOMEM;
	r->path = strdup(path);
	if (!r->path) {
		free(r);
		return -ENOMEM;
	}
	r->f = fopen(path, "rb");
	if (!r->f) {
		rc = -errno;
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		goto err_free;
	}
	struct stat st;
	if (fstat(fileno(r->f), &st) == 0 && S_ISDIR(st.st_mode)) {
		snprintf(err, errlen, "%s: is a directory, not a recording", path);
		rc = -EISDIR;
		goto err_close;
	}
	if (fread(h, 1, HDR, r->f) != HDR) {
		snprintf(err, errlen, "%s: shorter than the %d-byte recording header", path, HDR);
		goto err_close;
	}
	if (memcmp(h, rec_magic, 8)) {
		snprintf(err, errlen, "%s: not a doppel-capd recording (bad magic)", path);
		goto err_close;
	}
	r->major = get16(h + 8);
	r->minor = get16(h + 10);
	if (r->major != REC_MAJOR) {
		snprintf(err, errlen, "%s: recording format %d.%d, this program reads %d.x", path, r->major,
			 r->minor, REC_MAJOR);
		goto err_close;
	}
	mlen = get32(h + 12);
	if (mlen > REC_MAX_METADATA) {
		snprintf(err, errlen, "%s: metadata length %u is over the %u-byte limit", path, mlen, REC_MAX_METADATA);
		goto err_close;
	}
	r->meta = malloc(mlen + 1);
	if (!r->meta) {
		rc = -ENOMEM;
		goto err_close;
	}
	if (fread(r->meta, 1, mlen, r->f) != mlen) {
		snprintf(err, errlen, "%s: file ends inside the metadata", path);
		goto err_close;
	}
	r->meta[mlen] = '\0';
	if (doppel_crc32c(0, r->meta, mlen) != get32(h + 16)) {
		snprintf(err, errlen, "%s: metadata CRC mismatch (corrupt file)", path);
		goto err_close;
	}
	if (strlen(r->meta) != mlen) {
		snprintf(err, errlen, "%s: metadata contains a NUL byte", path);
		goto err_close;
	}
	r->offset = HDR + mlen;
	*out = r;
	return 0;
err_close:
	fclose(r->f);
err_free:
	free(r->meta);
	free(r->path);
	free(r);
	return rc;
}

void rec_reader_close(struct rec_reader *r)
{
	if (!r)
		return;
	fclose(r->f);
	free(r->meta);
	free(r->path);
	free(r->buf);
	free(r->stripes);
	free(r);
}

const char *rec_reader_metadata(const struct rec_reader *r)
{
	return r->meta;
}

void rec_reader_version(const struct rec_reader *r, int *major, int *minor)
{
	*major = r->major;
	*minor = r->minor;
}

#define BAD(...)                                                                                    \
	do {                                                                                        \
		char m_[160];                                                                       \
		snprintf(m_, sizeof(m_), __VA_ARGS__);                                              \
		snprintf(err, errlen, "%s: record %ld at byte %llu: %s", r->path, r->index,        \
			 (unsigned long long)start, m_);                                            \
		return -EINVAL;                                                                     \
	} while (0)

int rec_reader_next(struct rec_reader *r, struct rec_record *out, char *err, size_t errlen)
{
	uint8_t h[RHDR];
	uint64_t start = r->offset;
	size_t got;
	uint32_t len, crc;

	for (;;) {
		start = r->offset;
		got = fread(h, 1, RHDR, r->f);
		if (got == 0 && feof(r->f))
			return 0;
		if (got != RHDR) {
			if (ferror(r->f)) {
				snprintf(err, errlen, "%s: read error at byte %llu", r->path, (unsigned long long)start);
				return -EIO;
			}
			BAD("file ends inside a record header (truncated)");
		}
		len = get32(h + 4);
		if (len > MAX_PAYLOAD)
			BAD("payload length %u is over the limit", len);
		if (RHDR + (size_t)len > r->cap) {
			uint8_t *b = realloc(r->buf, RHDR + (size_t)len + 1);
			if (!b)
				return -ENOMEM;
			r->buf = b;
			r->cap = RHDR + (size_t)len;
		}
		memcpy(r->buf, h, RHDR);
		if (fread(r->buf + RHDR, 1, len, r->f) != len)
			BAD("file ends inside a %u-byte payload (truncated)", len);
		crc = get32(h + 16);
		memset(r->buf + 16, 0, 4);
		if (doppel_crc32c(0, r->buf, RHDR + len) != crc)
			BAD("CRC mismatch (corrupt record)");
		r->offset += RHDR + len;
		r->index++;
		memset(out, 0, sizeof(*out));
		out->type = (enum rec_type)h[0];
		out->t_ns = get64(h + 8);
		const uint8_t *p = r->buf + RHDR;
		switch (h[0]) {
		case REC_SYNC:
			if (len != 16)
				BAD("SYNC payload of %u bytes, expected 16", len);
			out->sync.sync_id = get32(p);
			out->sync.t_ns = get64(p + 8);
			return 1;
		case REC_EXPIRE:
			if (len != 0)
				BAD("EXPIRE with a %u-byte payload", len);
			return 1;
		case REC_FRAME: {
			struct cam_frame *f = &out->frame;
			uint32_t count;
			if (len < 40)
				BAD("FRAME payload of %u bytes, under the 40-byte header", len);
			f->cam = get16(p);
			f->payload = (enum cam_payload)p[2];
			f->flags = get32(p + 4);
			f->sync_id = get32(p + 8);
			f->width = get16(p + 12);
			f->height = get16(p + 14);
			f->t_exposure_ns = get64(p + 16);
			f->t_available_ns = get64(p + 24);
			count = get32(p + 32);
			if (f->cam >= CAM_MAX_CAMERAS)
				BAD("camera %d is outside 0..%d", f->cam, CAM_MAX_CAMERAS - 1);
			if (f->width < 1 || f->height < 1 || f->width > 4096 || f->height > 4096)
				BAD("frame size %dx%d is outside 1..4096", f->width, f->height);
			if (p[2] == CAM_PAYLOAD_IMAGE) {
				if (count != (uint32_t)(f->width * f->height) || len != 40 + count)
					BAD("image of %dx%d with %u pixels in %u bytes", f->width, f->height, count, len);
				f->pixels = p + 40;
				f->stride = (size_t)f->width;
			} else if (p[2] == CAM_PAYLOAD_STRIPES) {
				if (count > REC_MAX_STRIPES || len != 40 + (uint64_t)count * STRIPE_BYTES)
					BAD("%u stripes in %u bytes (at most %u stripes)", count, len, REC_MAX_STRIPES);
				if (count > r->stripe_cap) {
					struct blob_stripe *s = realloc(r->stripes, sizeof(*s) * count);
					if (!s)
						return -ENOMEM;
					r->stripes = s;
					r->stripe_cap = count;
				}
				const uint8_t *q = p + 40;
				for (uint32_t i = 0; i < count; i++, q += STRIPE_BYTES) {
					struct blob_stripe *s = &r->stripes[i];
					s->y = get16(q);
					s->x0 = get16(q + 2);
					s->x1 = get16(q + 4);
					s->peak = q[6];
					s->weight = get32(q + 8);
					s->weight_x = get64(q + 12);
				}
				f->stripes = r->stripes;
				f->nstripes = count;
			} else {
				BAD("unknown frame payload %u", p[2]);
			}
			return 1;
		}
		case REC_PARAM: {
			uint32_t tl;
			if (len < 16)
				BAD("PARAM payload of %u bytes, under 16", len);
			tl = get32(p + 4);
			if (len != 16 + tl)
				BAD("PARAM text of %u bytes in a %u-byte payload", tl, len);
			out->param = (int)get32(p);
			out->value = (int64_t)get64(p + 8);
			r->buf[RHDR + len] = '\0'; /* the buffer has one spare byte */
			out->text = (const char *)p + 16;
			out->text_len = tl;
			if (strlen(out->text) != tl)
				BAD("PARAM text contains a NUL byte");
			return 1;
		}
		case REC_CAN:
			if (len != 24)
				BAD("CAN payload of %u bytes, expected 24", len);
			out->can.id = get32(p);
			out->can.flags = p[4];
			out->can.dlc = p[5];
			if (out->can.dlc > 8)
				BAD("CAN dlc %u is over 8", out->can.dlc);
			memcpy(out->can.data, p + 8, 8);
			out->can.t_ns = get64(p + 16);
			return 1;
		default:
			if (r->minor > REC_MINOR)
				continue; /* a newer minor version's record: skip it */
			BAD("unknown record type %u", h[0]);
		}
	}
}
