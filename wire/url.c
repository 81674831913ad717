/* LCM's udpm URL, read as liblcm reads it (wire/wire.h). */
#include "wire/wire.h"

#include <arpa/inet.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int bad(char *err, size_t errlen, const char *url, const char *what)
{
	if (errlen)
		snprintf(err, errlen, "URL '%s': %s", url, what);
	return -EINVAL;
}

static int number(const char *s, long lo, long hi, long *out)
{
	char *end;
	errno = 0;
	long v = strtol(s, &end, 10);
	if (!*s || *end || errno || v < lo || v > hi)
		return -1;
	*out = v;
	return 0;
}

int cdw_url_parse(const char *url, cdw_url *u, char *err, size_t errlen)
{
	if (!url || !*url)
		url = getenv("LCM_DEFAULT_URL");
	if (!url || !*url)
		url = CDW_DEFAULT_URL;
	memset(u, 0, sizeof *u);
	u->port = 7667;
	if (strncmp(url, "udpm://", 7))
		return bad(err, errlen, url, "expected udpm://GROUP:PORT (contactd's programs receive only UDP multicast)");
	char buf[256];
	if (strlen(url + 7) >= sizeof buf)
		return bad(err, errlen, url, "longer than 255 characters");
	snprintf(buf, sizeof buf, "%s", url + 7);
	char *q = strchr(buf, '?');
	if (q)
		*q++ = 0;
	char *colon = strchr(buf, ':');
	if (colon) {
		*colon = 0;
		long p;
		if (number(colon + 1, 1, 65535, &p))
			return bad(err, errlen, url, "expected a port 1..65535");
		u->port = (uint16_t)p;
	}
	if (inet_pton(AF_INET, buf, &u->addr) != 1 || (ntohl(u->addr.s_addr) >> 28) != 0xE)
		return bad(err, errlen, url, "expected a multicast group 224.0.0.0..239.255.255.255");
	inet_ntop(AF_INET, &u->addr, u->group, sizeof u->group);
	char *save = NULL;
	for (char *opt = q ? strtok_r(q, "&", &save) : NULL; opt; opt = strtok_r(NULL, "&", &save)) {
		long v;
		if (!strncmp(opt, "ttl=", 4)) {
			if (number(opt + 4, 0, 255, &v))
				return bad(err, errlen, url, "expected ttl=0..255");
			u->ttl = (int)v;
		} else if (!strncmp(opt, "recv_buf_size=", 14)) {
			if (number(opt + 14, 0, 1L << 30, &v))
				return bad(err, errlen, url, "expected recv_buf_size=0..1073741824");
			u->recv_buf_size = (int)v;
		} else if (strncmp(opt, "transmit_only=", 14)) {
			return bad(err, errlen, url, "expected options ttl, recv_buf_size, transmit_only");
		}
	}
	return 0;
}
