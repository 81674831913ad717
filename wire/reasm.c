/* Datagrams in, whole LCM messages out, every length checked first
 * (wire/wire.h). No sockets here, so the fuzzers feed it directly. */
#include "wire/wire.h"

#include <stdlib.h>
#include <string.h>

#define FRAG_BITMAP (65536 / 8)

typedef struct {
	bool used, ignore;            /* ignore: nobody listens; its fragments are only counted */
	uint32_t addr;
	uint16_t port;
	uint32_t seqno, size;
	uint16_t nfrag;
	uint32_t got;                 /* fragments received */
	uint64_t bytes;               /* payload bytes received */
	int64_t last_utime;
	char channel[CDW_CHANNEL_MAX + 1];
	uint8_t seen[FRAG_BITMAP];
	uint8_t *data;                /* max_msg bytes of the arena */
} slot;

struct cdw_reasm {
	size_t max_msg;
	cdw_stats st;
	uint8_t *arena;
	slot slots[CDW_REASM_SLOTS];
};

static const char *const drop_names[CDW_DROP_N] = {
	[CDW_DROP_SHORT_HEADER] = "shorter than a header",
	[CDW_DROP_MAGIC] = "not LCM (magic)",
	[CDW_DROP_CHANNEL] = "channel name unterminated, empty or too long",
	[CDW_DROP_TOO_BIG] = "message size 0 or above the cap",
	[CDW_DROP_FRAG_HEADER] = "fragment header inconsistent",
	[CDW_DROP_FRAG_BOUNDS] = "fragment outside its message",
	[CDW_DROP_FRAG_ORPHAN] = "fragment without its first",
	[CDW_DROP_FRAG_REPEAT] = "fragment received twice",
	[CDW_DROP_FRAG_SIZE] = "fragments do not add up to the message",
	[CDW_DROP_INCOMPLETE] = "message left incomplete",
	[CDW_DROP_UNSUBSCRIBED] = "channel not subscribed",
};

const char *cdw_drop_name(cdw_drop d)
{
	return (unsigned)d < CDW_DROP_N ? drop_names[d] : "?";
}

uint64_t cdw_stats_bad(const cdw_stats *s)
{
	uint64_t n = 0;
	for (int i = 0; i < CDW_DROP_N; i++)
		if (i != CDW_DROP_UNSUBSCRIBED)
			n += s->drops[i];
	return n;
}

cdw_reasm *cdw_reasm_new(size_t max_msg)
{
	if (max_msg < 1 || max_msg > (1u << 28))
		return NULL;
	cdw_reasm *r = calloc(1, sizeof *r);
	if (!r)
		return NULL;
	/* calloc of this size maps zero pages: only what a message uses is touched. */
	r->arena = calloc(CDW_REASM_SLOTS, max_msg);
	if (!r->arena) {
		free(r);
		return NULL;
	}
	r->max_msg = max_msg;
	for (int i = 0; i < CDW_REASM_SLOTS; i++)
		r->slots[i].data = r->arena + (size_t)i * max_msg;
	return r;
}

void cdw_reasm_free(cdw_reasm *r)
{
	if (!r)
		return;
	free(r->arena);
	free(r);
}

const cdw_stats *cdw_reasm_stats(const cdw_reasm *r)
{
	return &r->st;
}

cdw_stats *cdw_reasm_stats_mut(cdw_reasm *r)
{
	return &r->st;
}

static uint32_t be32(const uint8_t *p)
{
	return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static uint16_t be16(const uint8_t *p)
{
	return (uint16_t)(p[0] << 8 | p[1]);
}

static int drop(cdw_reasm *r, cdw_drop why)
{
	r->st.drops[why]++;
	return 0;
}

/* The channel at p[0..n): its length (1..CDW_CHANNEL_MAX) when a NUL ends
 * it within the bytes there, else -1. */
static int channel_len(const uint8_t *p, size_t n)
{
	size_t lim = n < CDW_CHANNEL_MAX + 1 ? n : CDW_CHANNEL_MAX + 1;
	const uint8_t *z = memchr(p, 0, lim);
	if (!z || z == p)
		return -1;
	return (int)(z - p);
}

static void release(slot *s)
{
	s->used = false;
}

void cdw_reasm_expire(cdw_reasm *r, int64_t now_utime, int64_t max_age_us)
{
	for (int i = 0; i < CDW_REASM_SLOTS; i++) {
		slot *s = &r->slots[i];
		if (s->used && now_utime - s->last_utime > max_age_us) {
			if (!s->ignore)
				r->st.drops[CDW_DROP_INCOMPLETE]++;
			release(s);
		}
	}
}

static slot *find(cdw_reasm *r, uint32_t addr, uint16_t port)
{
	for (int i = 0; i < CDW_REASM_SLOTS; i++)
		if (r->slots[i].used && r->slots[i].addr == addr && r->slots[i].port == port)
			return &r->slots[i];
	return NULL;
}

/* A free slot, else the one least recently fed (its message is lost). */
static slot *claim(cdw_reasm *r)
{
	slot *old = NULL;
	for (int i = 0; i < CDW_REASM_SLOTS; i++) {
		slot *s = &r->slots[i];
		if (!s->used)
			return s;
		if (!old || s->last_utime < old->last_utime)
			old = s;
	}
	if (!old->ignore)
		r->st.drops[CDW_DROP_INCOMPLETE]++;
	release(old);
	return old;
}

static int fragment(cdw_reasm *r, const uint8_t *d, size_t len, uint32_t addr, uint16_t port, int64_t t,
		    bool (*wanted)(const char *, void *), void *user, cdw_msg *out)
{
	if (len < CDW_FRAG_HDR)
		return drop(r, CDW_DROP_SHORT_HEADER);
	uint32_t seqno = be32(d + 4), size = be32(d + 8), off = be32(d + 12);
	uint16_t no = be16(d + 16), count = be16(d + 18);
	const uint8_t *p = d + CDW_FRAG_HDR;
	size_t n = len - CDW_FRAG_HDR;
	if (size == 0 || size > r->max_msg)
		return drop(r, CDW_DROP_TOO_BIG);
	if (count == 0 || no >= count || (no == 0 && off != 0))
		return drop(r, CDW_DROP_FRAG_HEADER);
	slot *s = find(r, addr, port);
	if (s && (s->seqno != seqno || s->size != size || s->nfrag != count)) {
		/* The sender has moved on: what it left unfinished is lost. */
		if (!s->ignore)
			r->st.drops[CDW_DROP_INCOMPLETE]++;
		release(s);
		s = NULL;
	}
	if (no == 0) {
		int cl = channel_len(p, n);
		if (cl < 0)
			return drop(r, CDW_DROP_CHANNEL);
		if (s)
			return drop(r, CDW_DROP_FRAG_REPEAT);
		s = claim(r);
		s->used = true;
		s->addr = addr;
		s->port = port;
		s->seqno = seqno;
		s->size = size;
		s->nfrag = count;
		s->got = 0;
		s->bytes = 0;
		s->last_utime = t;
		memcpy(s->channel, p, (size_t)cl + 1);
		s->ignore = wanted && !wanted(s->channel, user);
		memset(s->seen, 0, ((size_t)count + 7) / 8);
		/* Fragments may overlap and leave a hole while their sizes add up:
		 * a hole then reads as zeros, never as an earlier message's bytes. */
		if (!s->ignore)
			memset(s->data, 0, size);
		p += cl + 1;
		n -= (size_t)cl + 1;
	} else if (!s) {
		return drop(r, CDW_DROP_FRAG_ORPHAN);
	}
	if ((uint64_t)off + n > s->size)
		return drop(r, CDW_DROP_FRAG_BOUNDS);
	if (s->seen[no / 8] & (1u << (no % 8)))
		return drop(r, CDW_DROP_FRAG_REPEAT);
	s->seen[no / 8] |= (uint8_t)(1u << (no % 8));
	s->got++;
	s->bytes += n;
	s->last_utime = t;
	if (!s->ignore && n)
		memcpy(s->data + off, p, n);
	if (s->got < s->nfrag)
		return 0;
	release(s);
	if (s->ignore)
		return drop(r, CDW_DROP_UNSUBSCRIBED);
	if (s->bytes != s->size)
		return drop(r, CDW_DROP_FRAG_SIZE);
	out->channel = s->channel;
	out->data = s->data;
	out->len = s->size;
	out->recv_utime = t;
	r->st.messages++;
	return 1;
}

int cdw_reasm_feed(cdw_reasm *r, const uint8_t *d, size_t len, uint32_t addr, uint16_t port, int64_t t,
		   bool (*wanted)(const char *, void *), void *user, cdw_msg *out)
{
	r->st.datagrams++;
	if (len < CDW_SHORT_HDR)
		return drop(r, CDW_DROP_SHORT_HEADER);
	uint32_t magic = be32(d);
	if (magic == CDW_MAGIC_FRAG)
		return fragment(r, d, len, addr, port, t, wanted, user, out);
	if (magic != CDW_MAGIC_SHORT)
		return drop(r, CDW_DROP_MAGIC);
	int cl = channel_len(d + CDW_SHORT_HDR, len - CDW_SHORT_HDR);
	if (cl < 0)
		return drop(r, CDW_DROP_CHANNEL);
	const char *ch = (const char *)d + CDW_SHORT_HDR;
	if (wanted && !wanted(ch, user))
		return drop(r, CDW_DROP_UNSUBSCRIBED);
	size_t at = CDW_SHORT_HDR + (size_t)cl + 1;
	if (len - at > r->max_msg)
		return drop(r, CDW_DROP_TOO_BIG);
	out->channel = ch;
	out->data = d + at;
	out->len = len - at;
	out->recv_utime = t;
	r->st.messages++;
	return 1;
}
