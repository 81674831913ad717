/* libFuzzer target: candump line parser; what it accepts must format back
 * to a line that parses to the same frame. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/candump.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	cd_candump_rec a, b;
	char err[160], line[CD_CANDUMP_LINE_MAX];
	int rc = cd_candump_parse((const char *)data, size, &a, err, sizeof err);
	if (rc < 0 && err[0] == '\0')
		abort();
	if (rc != 0)
		return 0;
	/* Formatting keeps microseconds only. */
	a.frame.t_ns -= a.frame.t_ns % 1000;
	int n = cd_candump_format(&a.frame, a.iface, line, sizeof line);
	if (n < 0)
		abort();
	if (cd_candump_parse(line, (size_t)n, &b, err, sizeof err) != 0)
		abort();
	if (a.frame.id != b.frame.id || a.frame.len != b.frame.len || a.frame.flags != b.frame.flags ||
	    a.frame.t_ns != b.frame.t_ns || strcmp(a.iface, b.iface) != 0 ||
	    (!(a.frame.flags & CD_FRAME_RTR) && memcmp(a.frame.data, b.frame.data, a.frame.len) != 0))
		abort();
	return 0;
}
