/* libFuzzer target for the LCM reassembly (wire/reasm.c): sequences of
 * datagrams, never single ones only. Every datagram is fed from a heap
 * buffer of exactly its length, so any read past it is caught.
 *
 * First byte even: the rest is a raw sequence, each datagram "u16 length,
 * u8 source, bytes". Odd: the rest describes one message (channel length,
 * size, fragment size, seed) cut into fragments as liblcm cuts them, then
 * edits to that sequence (swap, duplicate, remove, a header field set to any
 * 32-bit value, truncation, another source's bytes in between). When the
 * edits leave the message intact (fragment 0 first, each fragment whole at
 * least once, nothing changed, nothing after the last one), it must come out
 * exactly once with its channel and bytes; whatever the sequence, every
 * message handed on must be within the cap with a channel of 1..63
 * characters. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wire/wire.h"

#define MAXM 4096
#define MAXD 4096      /* datagrams per input */

static volatile uint8_t sink;

static void touch(const cdw_msg *m)
{
	size_t cl = strnlen(m->channel, CDW_CHANNEL_MAX + 1);
	if (cl < 1 || cl > CDW_CHANNEL_MAX || m->len > MAXM)
		abort();
	uint8_t s = 0;
	for (size_t i = 0; i < m->len; i++)
		s ^= m->data[i];
	sink = s;
}

static int feed(cdw_reasm *r, const uint8_t *bytes, size_t n, uint16_t port, int64_t t, cdw_msg *m)
{
	uint8_t *d = malloc(n ? n : 1);
	memcpy(d, bytes, n);
	int got = cdw_reasm_feed(r, d, n, 0x7f000001, port, t, NULL, NULL, m);
	if (got == 1) {
		touch(m);
		/* A short message points into its datagram: check it before it goes. */
		if (m->data >= d && m->data <= d + n && m->data + m->len > d + n)
			abort();
	}
	free(d);
	return got;
}

static void raw(const uint8_t *p, size_t n)
{
	cdw_reasm *r = cdw_reasm_new(MAXM);
	int64_t t = 1;
	cdw_msg m;
	for (int k = 0; n >= 3 && k < MAXD; k++) {
		size_t len = (size_t)((p[0] << 8 | p[1]) % 2048);
		uint16_t port = (uint16_t)(1000 + p[2] % 4);
		p += 3, n -= 3;
		if (len > n)
			len = n;
		feed(r, p, len, port, t, &m);
		p += len, n -= len;
		t += 1000;
		if (k % 16 == 15)
			cdw_reasm_expire(r, t, 20000);
	}
	cdw_reasm_free(r);
}

typedef struct {
	uint8_t *b;
	size_t n;
	uint16_t port;
	int frag;        /* fragment number of the message, -1 for another source's bytes */
	int changed;
} dg;

static void put32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

static void structured(const uint8_t *p, size_t n)
{
	if (n < 6)
		return;
	int cl = 1 + p[0] % CDW_CHANNEL_MAX;
	size_t size = 1 + (size_t)((p[1] << 8 | p[2]) % MAXM);
	size_t fp = (size_t)cl + 1 + (size_t)((p[3] << 8 | p[4]) % 1500);   /* bytes after the header */
	uint8_t seed = p[5];
	p += 6, n -= 6;
	char chan[CDW_CHANNEL_MAX + 1];
	for (int i = 0; i < cl; i++)
		chan[i] = (char)('A' + (i + seed) % 26);
	chan[cl] = 0;
	uint8_t *data = malloc(size);
	for (size_t i = 0; i < size; i++)
		data[i] = (uint8_t)(i * 131 + seed);
	size_t total = (size_t)cl + 1 + size, nf = (total + fp - 1) / fp;
	dg *L = calloc(MAXD, sizeof *L);
	size_t nl = 0;
	size_t off = 0;
	for (size_t k = 0; k < nf && nl < MAXD; k++) {
		size_t head = k == 0 ? (size_t)cl + 1 : 0;
		size_t body = (k == 0 ? fp - head : fp);
		if (off + body > size)
			body = size - off;
		dg *g = &L[nl++];
		g->n = CDW_FRAG_HDR + head + body;
		g->b = malloc(g->n);
		put32(g->b, CDW_MAGIC_FRAG);
		put32(g->b + 4, seed);
		put32(g->b + 8, (uint32_t)size);
		put32(g->b + 12, (uint32_t)off);
		g->b[16] = (uint8_t)(k >> 8), g->b[17] = (uint8_t)k;
		g->b[18] = (uint8_t)(nf >> 8), g->b[19] = (uint8_t)nf;
		memcpy(g->b + CDW_FRAG_HDR, chan, head);
		memcpy(g->b + CDW_FRAG_HDR + head, data + off, body);
		g->port = 1000;
		g->frag = (int)k;
		off += body;
	}
	/* Edits, three bytes each (kind, a, b) and four more for a field value. */
	while (n >= 3 && nl > 0) {
		int kind = p[0] % 6;
		size_t a = p[1] % nl, b = p[2] % (nl + 1);
		p += 3, n -= 3;
		if (kind == 0) {                     /* swap */
			dg t = L[a];
			L[a] = L[b % nl];
			L[b % nl] = t;
		} else if (kind == 1 && nl < MAXD) { /* duplicate a before b */
			dg c = L[a];
			c.b = malloc(c.n ? c.n : 1);
			memcpy(c.b, L[a].b, c.n);
			memmove(&L[b + 1], &L[b], (nl - b) * sizeof *L);
			L[b] = c;
			nl++;
		} else if (kind == 2) {              /* remove */
			free(L[a].b);
			memmove(&L[a], &L[a + 1], (nl - a - 1) * sizeof *L);
			nl--;
		} else if (kind == 3 && n >= 4) {    /* a header field set to any value */
			int field = (int)(b % 5);
			uint32_t v = (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
			p += 4, n -= 4;
			if (L[a].n >= CDW_FRAG_HDR) {
				if (field < 4)
					put32(L[a].b + 4 + 4 * field, v);
				else
					L[a].b[16 + (v & 3)] = (uint8_t)(v >> 8);
				L[a].changed = 1;
			}
		} else if (kind == 4) {              /* truncate */
			if (b < L[a].n) {
				L[a].n = b;
				L[a].changed = 1;
			}
		} else if (kind == 5 && nl < MAXD) { /* another source's bytes */
			size_t len = b < n ? b : n;
			dg g = { malloc(len ? len : 1), len, (uint16_t)(1001 + a % 3), -1, 0 };
			memcpy(g.b, p, len);
			p += len, n -= len;
			memmove(&L[b + 1], &L[b], (nl - b) * sizeof *L);
			L[b] = g;
			nl++;
		}
	}
	/* Intact? Fragment 0 first among the message's datagrams, nothing of it
	 * changed, every fragment at least once, nothing of it after the last. */
	int intact = 1, first = 1;
	size_t covered = 0, done_at = (size_t)-1;
	uint8_t *seen = calloc(nf, 1);
	for (size_t i = 0; i < nl && intact; i++) {
		if (L[i].frag < 0)
			continue;
		if (done_at != (size_t)-1 || L[i].changed || (first && L[i].frag != 0))
			intact = 0;
		first = 0;
		if (!seen[L[i].frag]) {
			seen[L[i].frag] = 1;
			if (++covered == nf)
				done_at = i;
		}
	}
	if (done_at == (size_t)-1)
		intact = 0;
	cdw_reasm *r = cdw_reasm_new(MAXM);
	cdw_msg m;
	int delivered = 0;
	for (size_t i = 0; i < nl; i++) {
		if (feed(r, L[i].b, L[i].n, L[i].port, (int64_t)i + 1, &m) == 1 && L[i].port == 1000) {
			if (intact && (i != done_at || m.len != size || strcmp(m.channel, chan) || memcmp(m.data, data, size)))
				abort();
			delivered++;
		}
	}
	if (intact && delivered != 1)
		abort();
	cdw_reasm_free(r);
	for (size_t i = 0; i < nl; i++)
		free(L[i].b);
	free(L);
	free(seen);
	free(data);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size < 1)
		return 0;
	if (data[0] & 1)
		structured(data + 1, size - 1);
	else
		raw(data + 1, size - 1);
	return 0;
}
