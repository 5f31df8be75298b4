/* libFuzzer: candump log lines (recordings, replays: untrusted files) into
 * the parser; every accepted line must format and parse back to itself. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "hal/candump.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	char line[CANDUMP_LINE_MAX + 1], again[CANDUMP_LINE_MAX];
	struct candump_record r, r2;
	char err[128];
	int n;

	if (size > CANDUMP_LINE_MAX)
		return 0;
	memcpy(line, data, size);
	line[size] = '\0';
	if (candump_parse(line, &r, err, sizeof(err)) != 1)
		return 0;
	n = candump_format(&r, again, sizeof(again));
	if (n < 0)
		__builtin_trap();
	if (candump_parse(again, &r2, err, sizeof(err)) != 1 || r2.frame.id != r.frame.id ||
	    r2.frame.dlc != r.frame.dlc || r2.frame.flags != r.frame.flags ||
	    r2.t_ns != r.t_ns / 1000 * 1000 || strcmp(r2.iface, r.iface) != 0 ||
	    memcmp(r2.frame.data, r.frame.data, r.frame.dlc) != 0)
		__builtin_trap();
	return 0;
}
