/* candump.c - candump log line parser and formatter (pure; see candump.h). */
#include "hal/candump.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static int bad(char *err, size_t errlen, size_t col, const char *fmt, ...)
{
	if (err && errlen) {
		va_list ap;
		int n = snprintf(err, errlen, "column %zu: ", col + 1);
		va_start(ap, fmt);
		if (n >= 0 && (size_t)n < errlen)
			vsnprintf(err + n, errlen - (size_t)n, fmt, ap);
		va_end(ap);
	}
	return -EINVAL;
}

static int hexval(char c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	if (c >= 'a' && c <= 'f')
		return c - 'a' + 10;
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	return -1;
}

static int is_end(char c)
{
	return c == '\0' || c == '\n' || c == '\r';
}

int candump_parse(const char *line, struct candump_record *out, char *err, size_t errlen)
{
	struct candump_record r;
	const char *p = line;
	uint64_t sec = 0, frac = 0;
	int digits = 0, fdigits = 0;
	size_t n;

	while (*p == ' ' || *p == '\t')
		p++;
	if (is_end(*p) || *p == '#')
		return 0;
	memset(&r, 0, sizeof(r));
	if (*p != '(')
		return bad(err, errlen, (size_t)(p - line), "expected '(' before the timestamp");
	p++;
	for (; *p >= '0' && *p <= '9'; p++, digits++) {
		if (digits == 10)
			return bad(err, errlen, (size_t)(p - line),
				   "timestamp seconds longer than 10 digits");
		sec = sec * 10 + (uint64_t)(*p - '0');
	}
	if (!digits)
		return bad(err, errlen, (size_t)(p - line), "timestamp seconds missing");
	if (*p != '.')
		return bad(err, errlen, (size_t)(p - line), "expected '.' in the timestamp");
	p++;
	for (; *p >= '0' && *p <= '9'; p++, fdigits++) {
		if (fdigits == 9)
			return bad(err, errlen, (size_t)(p - line),
				   "timestamp fraction longer than 9 digits");
		frac = frac * 10 + (uint64_t)(*p - '0');
	}
	if (!fdigits)
		return bad(err, errlen, (size_t)(p - line), "timestamp fraction missing");
	for (int i = fdigits; i < 9; i++)
		frac *= 10;
	if (*p != ')')
		return bad(err, errlen, (size_t)(p - line), "expected ')' after the timestamp");
	p++;
	r.t_ns = sec * 1000000000ull + frac;
	if (*p != ' ')
		return bad(err, errlen, (size_t)(p - line), "expected a space before the interface");
	p++;
	for (n = 0; *p > ' ' && *p < 127; p++, n++) {
		if (n == CANDUMP_IFACE_MAX)
			return bad(err, errlen, (size_t)(p - line),
				   "interface name longer than %d characters", CANDUMP_IFACE_MAX);
		r.iface[n] = *p;
	}
	if (!n)
		return bad(err, errlen, (size_t)(p - line), "interface name missing");
	if (*p != ' ')
		return bad(err, errlen, (size_t)(p - line), "expected a space after the interface");
	p++;

	/* identifier */
	{
		const char *id0 = p;
		uint32_t id = 0;
		int h;
		while ((h = hexval(*p)) >= 0) {
			if (p - id0 == 8)
				return bad(err, errlen, (size_t)(p - line),
					   "identifier longer than 8 hex digits");
			id = (id << 4) | (uint32_t)h;
			p++;
		}
		if (*p != '#')
			return bad(err, errlen, (size_t)(p - line),
				   is_end(*p) ? "expected '#' after the identifier"
					      : "identifier is not hexadecimal");
		if (p - id0 == 3) {
			if (id > 0x7ff)
				return bad(err, errlen, (size_t)(id0 - line),
					   "standard identifier 0x%x above 0x7ff", (unsigned)id);
		} else if (p - id0 == 8) {
			if (id & 0x20000000u)
				return bad(err, errlen, (size_t)(id0 - line),
					   "error frames are not supported");
			if (id > 0x1fffffffu)
				return bad(err, errlen, (size_t)(id0 - line),
					   "extended identifier 0x%x above 0x1fffffff",
					   (unsigned)id);
			r.frame.flags |= BUS_FRAME_EXTENDED;
		} else {
			return bad(err, errlen, (size_t)(id0 - line),
				   "identifier must have 3 (standard) or 8 (extended) hex digits, "
				   "not %d",
				   (int)(p - id0));
		}
		r.frame.id = id;
	}
	p++; /* '#' */
	if (*p == '#')
		return bad(err, errlen, (size_t)(p - line), "CAN FD frames are not supported");
	if (*p == 'R' || *p == 'r') {
		r.frame.flags |= BUS_FRAME_RTR;
		p++;
		if (*p >= '0' && *p <= '8') {
			r.frame.dlc = (uint8_t)(*p - '0');
			p++;
		}
	} else {
		while (!is_end(*p) && *p != ' ') {
			int hi = hexval(p[0]), lo = hi >= 0 ? hexval(p[1]) : -1;
			if (*p == '.') { /* candump -l never writes separators; cansend accepts them */
				p++;
				continue;
			}
			if (hi < 0 || lo < 0)
				return bad(err, errlen, (size_t)(p - line),
					   lo < 0 && hi >= 0 && is_end(p[1])
						   ? "odd number of data hex digits"
						   : "data is not hexadecimal");
			if (r.frame.dlc == 8)
				return bad(err, errlen, (size_t)(p - line),
					   "more than 8 data bytes");
			r.frame.data[r.frame.dlc++] = (uint8_t)(hi << 4 | lo);
			p += 2;
		}
	}
	while (*p == ' ' || *p == '\t')
		p++;
	if (*p == '\r')
		p++;
	if (*p == '\n')
		p++;
	if (*p != '\0')
		return bad(err, errlen, (size_t)(p - line), "unexpected text after the frame");
	*out = r;
	return 1;
}

int candump_format(const struct candump_record *r, char *buf, size_t cap)
{
	const struct bus_frame *f = &r->frame;
	size_t ilen = 0;
	int n;

	while (ilen <= CANDUMP_IFACE_MAX && r->iface[ilen])
		ilen++;
	if (ilen == 0 || ilen > CANDUMP_IFACE_MAX || f->dlc > 8)
		return -EINVAL;
	for (size_t i = 0; i < ilen; i++)
		if (r->iface[i] <= ' ' || r->iface[i] >= 127)
			return -EINVAL;
	if ((f->flags & BUS_FRAME_EXTENDED) ? f->id > 0x1fffffffu : f->id > 0x7ffu)
		return -EINVAL;
	n = snprintf(buf, cap, "(%llu.%06llu) %s %0*X#",
		     (unsigned long long)(r->t_ns / 1000000000ull),
		     (unsigned long long)(r->t_ns % 1000000000ull / 1000ull), r->iface,
		     (f->flags & BUS_FRAME_EXTENDED) ? 8 : 3, (unsigned)f->id);
	if (n < 0 || (size_t)n >= cap)
		return -ENOSPC;
	if (f->flags & BUS_FRAME_RTR) {
		int m = f->dlc ? snprintf(buf + n, cap - (size_t)n, "R%u\n", (unsigned)f->dlc)
			       : snprintf(buf + n, cap - (size_t)n, "R\n");
		if (m < 0 || (size_t)m >= cap - (size_t)n)
			return -ENOSPC;
		return n + m;
	}
	for (unsigned i = 0; i < f->dlc; i++) {
		if ((size_t)n + 3 > cap)
			return -ENOSPC;
		snprintf(buf + n, 3, "%02X", (unsigned)f->data[i]);
		n += 2;
	}
	if ((size_t)n + 2 > cap)
		return -ENOSPC;
	buf[n++] = '\n';
	buf[n] = '\0';
	return n;
}
