/* The C reassembler as a filter, for tests/unit/wire/check_wire.py, which
 * feeds the Python one (wire/lcmwire.py) the same datagrams and compares.
 *
 *   wire-feed MAX_MSG [PREFIX] < records
 *
 * Channels that begin with PREFIX are not listened to.
 * Records on stdin: 'D' u16 port u32 length, the datagram's bytes (fed at
 * time = its index, µs); 'X' u32 max age (expire at the current time); 'R'
 * (the counters line, then a new reassembler). Output: "M port channel-hex
 * length data-hex" per message, "S datagrams messages drop..." per R and at the
 * end. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wire/wire.h"

static int get(void *p, size_t n)
{
	return fread(p, 1, n, stdin) == n ? 0 : -1;
}

static const char *prefix;

static bool wanted(const char *ch, void *u)
{
	(void)u;
	return !prefix || strncmp(ch, prefix, strlen(prefix));
}

static void counters(const cdw_reasm *r)
{
	const cdw_stats *s = cdw_reasm_stats(r);
	printf("S %llu %llu", (unsigned long long)s->datagrams, (unsigned long long)s->messages);
	for (int i = 0; i < CDW_DROP_N; i++)
		printf(" %llu", (unsigned long long)s->drops[i]);
	printf("\n");
}

int main(int argc, char **argv)
{
	if (argc != 2 && argc != 3) {
		fprintf(stderr, "usage: wire-feed MAX_MSG [PREFIX] < records\n");
		return 2;
	}
	prefix = argc == 3 ? argv[2] : NULL;
	size_t max = (size_t)strtoul(argv[1], NULL, 10);
	cdw_reasm *r = cdw_reasm_new(max);
	if (!r) {
		fprintf(stderr, "wire-feed: cannot make a reassembler of %zu bytes\n", max);
		return 1;
	}
	static uint8_t buf[CDW_DGRAM_MAX];
	int64_t t = 0;
	int op;
	while ((op = getchar()) != EOF) {
		if (op == 'R') {
			counters(r);
			cdw_reasm_free(r);
			r = cdw_reasm_new(max);
			t = 0;
			continue;
		}
		if (op == 'X') {
			uint8_t a[4];
			if (get(a, 4))
				break;
			cdw_reasm_expire(r, t, (int64_t)((uint32_t)a[0] << 24 | a[1] << 16 | a[2] << 8 | a[3]));
			continue;
		}
		uint8_t h[6];
		if (op != 'D' || get(h, 6))
			break;
		unsigned port = (unsigned)(h[0] << 8 | h[1]);
		size_t len = (size_t)h[2] << 24 | (size_t)h[3] << 16 | (size_t)h[4] << 8 | h[5];
		if (len > sizeof buf || get(buf, len))
			break;
		cdw_msg m;
		if (cdw_reasm_feed(r, buf, len, 0x7f000001, (uint16_t)port, ++t, wanted, NULL, &m) == 1) {
			printf("M %u ", port);
			for (const char *c = m.channel; *c; c++)
				printf("%02x", (uint8_t)*c);
			printf(" %zu ", m.len);
			for (size_t i = 0; i < m.len; i++)
				printf("%02x", m.data[i]);
			printf("\n");
		}
	}
	counters(r);
	cdw_reasm_free(r);
	return 0;
}
