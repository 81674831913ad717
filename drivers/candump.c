/* contactd drivers: candump log line parser and formatter. */
#include "drivers/candump.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define CAN_ERR_FLAG_BIT 0x20000000u /* as in <linux/can.h>; not included on purpose */

static int fail(char *err, size_t errsz, size_t col, const char *line, size_t len,
                const char *what)
{
	if (errsz) {
		if (col < len)
			snprintf(err, errsz, "column %zu: expected %s, got '%c'", col + 1, what,
			         (line[col] >= 32 && line[col] < 127) ? line[col] : '?');
		else
			snprintf(err, errsz, "column %zu: expected %s, got end of line", col + 1, what);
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

static bool is_space(char c) { return c == ' ' || c == '\t'; }

int cd_candump_parse(const char *line, size_t len, cd_candump_rec *rec, char *err, size_t errsz)
{
	size_t i = 0;
	if (errsz)
		err[0] = '\0';
	/* Strip the newline (and a CR from logs written on other systems). */
	while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r'))
		len--;
	while (i < len && is_space(line[i]))
		i++;
	if (i == len || line[i] == '#')
		return 1;

	memset(rec, 0, sizeof(*rec));
	cd_frame *f = &rec->frame;

	/* (sec.usec) */
	if (line[i] != '(')
		return fail(err, errsz, i, line, len, "'(' starting the timestamp");
	i++;
	uint64_t sec = 0;
	size_t d0 = i;
	while (i < len && line[i] >= '0' && line[i] <= '9') {
		if (i - d0 >= 12)
			return fail(err, errsz, i, line, len, "at most 12 digits of seconds");
		sec = sec * 10 + (uint64_t)(line[i] - '0');
		i++;
	}
	if (i == d0)
		return fail(err, errsz, i, line, len, "seconds digits");
	if (i >= len || line[i] != '.')
		return fail(err, errsz, i, line, len, "'.' between seconds and microseconds");
	i++;
	uint64_t frac = 0;
	size_t nfrac = 0;
	while (i < len && line[i] >= '0' && line[i] <= '9') {
		if (nfrac >= 9)
			return fail(err, errsz, i, line, len, "at most 9 fractional digits");
		frac = frac * 10 + (uint64_t)(line[i] - '0');
		nfrac++;
		i++;
	}
	if (nfrac == 0)
		return fail(err, errsz, i, line, len, "fractional-second digits");
	for (size_t k = nfrac; k < 9; k++)
		frac *= 10;
	if (i >= len || line[i] != ')')
		return fail(err, errsz, i, line, len, "')' closing the timestamp");
	if (sec > 9223372035ull) /* the time in ns must fit an int64 */
		return fail(err, errsz, d0, line, len, "seconds below 9223372036");
	i++;
	f->t_ns = (int64_t)(sec * 1000000000ull + frac);

	/* interface */
	if (i >= len || !is_space(line[i]))
		return fail(err, errsz, i, line, len, "space before the interface name");
	while (i < len && is_space(line[i]))
		i++;
	size_t n0 = i;
	while (i < len && !is_space(line[i])) {
		if (line[i] <= 32 || line[i] >= 127)
			return fail(err, errsz, i, line, len, "a printable interface name character");
		i++;
	}
	if (i == n0)
		return fail(err, errsz, i, line, len, "an interface name");
	if (i - n0 > CD_IFNAME_MAX - 1)
		return fail(err, errsz, n0 + CD_IFNAME_MAX - 1, line, len,
		            "an interface name of at most 15 characters");
	memcpy(rec->iface, line + n0, i - n0);
	rec->iface[i - n0] = '\0';
	while (i < len && is_space(line[i]))
		i++;

	/* id */
	uint32_t id = 0;
	size_t id0 = i;
	int h;
	while (i < len && (h = hexval(line[i])) >= 0) {
		if (i - id0 >= 8)
			return fail(err, errsz, i, line, len, "at most 8 hex digits of CAN id");
		id = (id << 4) | (uint32_t)h;
		i++;
	}
	size_t nid = i - id0;
	if (nid == 0)
		return fail(err, errsz, i, line, len, "hex digits of a CAN id");
	if (i >= len || line[i] != '#')
		return fail(err, errsz, i, line, len, "'#' after the CAN id");
	i++;
	if (nid == 8 || id > CD_SFF_MASK) {
		if (nid == 8 && (id & CAN_ERR_FLAG_BIT)) {
			f->flags |= CD_FRAME_ERR;
			id &= CD_ERR_MASK;
		} else {
			if (id > CD_EFF_MASK)
				return fail(err, errsz, id0, line, len, "a 29-bit id (<= 1FFFFFFF)");
			f->flags |= CD_FRAME_EFF;
		}
	}
	f->id = id;

	bool fd = false;
	if (i < len && line[i] == '#') {
		fd = true;
		f->flags |= CD_FRAME_FD;
		i++;
		if (f->flags & CD_FRAME_ERR)
			return fail(err, errsz, i - 2, line, len, "'#' (error frames are classic)");
		if (i >= len || (h = hexval(line[i])) < 0)
			return fail(err, errsz, i, line, len, "the FD flags hex digit after '##'");
		/* 4 is CANFD_FDF, which newer kernels set on every FD frame: redundant here. */
		if (h & ~7)
			return fail(err, errsz, i, line, len, "FD flags 0..7 (1 = BRS, 2 = ESI, 4 = FDF)");
		if (h & 1)
			f->flags |= CD_FRAME_BRS;
		if (h & 2)
			f->flags |= CD_FRAME_ESI;
		i++;
	} else if (i < len && (line[i] == 'R' || line[i] == 'r')) {
		if (f->flags & CD_FRAME_ERR)
			return fail(err, errsz, i, line, len, "data bytes (error frames are not remote)");
		f->flags |= CD_FRAME_RTR;
		i++;
		if (i < len && line[i] >= '0' && line[i] <= '8') {
			f->len = (uint8_t)(line[i] - '0');
			i++;
		}
		goto tail;
	}

	/* data: hex pairs, optionally separated by '.' */
	{
		unsigned n = 0, max = fd ? 64 : 8;
		while (i < len && !is_space(line[i])) {
			if (line[i] == '.' && n > 0) {
				i++;
				continue;
			}
			int hi = hexval(line[i]);
			if (hi < 0)
				return fail(err, errsz, i, line, len, "a hex data digit");
			if (i + 1 >= len || hexval(line[i + 1]) < 0)
				return fail(err, errsz, i + 1, line, len, "the second hex digit of a data byte");
			if (n >= max)
				return fail(err, errsz, i, line, len,
				            fd ? "at most 64 data bytes" : "at most 8 data bytes (classic frame)");
			f->data[n++] = (uint8_t)(hi << 4 | hexval(line[i + 1]));
			i += 2;
		}
		if (fd && !cd_len_valid((uint8_t)n, true))
			return fail(err, errsz, i, line, len,
			            "an FD length of 0-8, 12, 16, 20, 24, 32, 48 or 64 bytes");
		f->len = (uint8_t)n;
	}

tail:
	while (i < len && is_space(line[i]))
		i++;
	/* Direction marker written by newer candump versions. */
	if (i < len && (line[i] == 'R' || line[i] == 'T') && (i + 1 == len || is_space(line[i + 1]))) {
		i++;
		while (i < len && is_space(line[i]))
			i++;
	}
	if (i != len)
		return fail(err, errsz, i, line, len, "end of line");
	return 0;
}

int cd_candump_format(const cd_frame *f, const char *iface, char *buf, size_t bufsz)
{
	static const char hex[] = "0123456789ABCDEF";
	char tmp[CD_CANDUMP_LINE_MAX];
	size_t n;

	if (!cd_frame_valid(f) || !iface)
		return -EINVAL;
	size_t il = strnlen(iface, CD_IFNAME_MAX);
	if (il == 0 || il >= CD_IFNAME_MAX)
		return -EINVAL;
	int64_t t = f->t_ns < 0 ? 0 : f->t_ns;
	int k;
	if (f->flags & CD_FRAME_ERR)
		k = snprintf(tmp, sizeof tmp, "(%lld.%06lld) %s %08X#", (long long)(t / 1000000000),
		             (long long)(t % 1000000000 / 1000), iface,
		             (unsigned)(f->id | CAN_ERR_FLAG_BIT));
	else if (f->flags & CD_FRAME_EFF)
		k = snprintf(tmp, sizeof tmp, "(%lld.%06lld) %s %08X#", (long long)(t / 1000000000),
		             (long long)(t % 1000000000 / 1000), iface, (unsigned)f->id);
	else
		k = snprintf(tmp, sizeof tmp, "(%lld.%06lld) %s %03X#", (long long)(t / 1000000000),
		             (long long)(t % 1000000000 / 1000), iface, (unsigned)f->id);
	if (k < 0 || (size_t)k >= sizeof tmp)
		return -EINVAL;
	n = (size_t)k;
	if (f->flags & CD_FRAME_FD) {
		tmp[n++] = '#';
		tmp[n++] = hex[((f->flags & CD_FRAME_BRS) ? 1 : 0) | ((f->flags & CD_FRAME_ESI) ? 2 : 0)];
	}
	if (f->flags & CD_FRAME_RTR) {
		tmp[n++] = 'R';
		if (f->len)
			tmp[n++] = (char)('0' + f->len);
	} else {
		for (unsigned j = 0; j < f->len; j++) {
			tmp[n++] = hex[f->data[j] >> 4];
			tmp[n++] = hex[f->data[j] & 15];
		}
	}
	tmp[n++] = '\n';
	if (n + 1 > bufsz)
		return -ENOSPC;
	memcpy(buf, tmp, n);
	buf[n] = '\0';
	return (int)n;
}
