/*
 * The event index of an LCM log (the format lcm-logger, contactd-logger and
 * `contactd --replay --lcm-log` write): the one reader of that format for
 * contactd's Python programs (wire/lcmlog.py loads this through ctypes). A
 * 30 s log holds 260 000 events, which a loop in Python walks in a second;
 * this walks them in milliseconds and the tools look at the events they
 * need only.
 *
 * An event is: sync word 0xEDA1DA01, event number (int64), timestamp
 * (int64, µs), channel length (int32), data length (int32), the channel's
 * bytes, the data's bytes; all big-endian. Every length is checked against
 * the bytes that remain before anything is read (a channel of 1..255
 * bytes, data of at most 64 MiB); a damaged event is skipped by looking for
 * the next sync word (as LCM's own reader does) and counted, never read past
 * the end; what was wrong at the first damage is kept for the message.
 * Nothing here allocates.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define LCMLOG_SYNC 0xEDA1DA01u
#define LCMLOG_HEADER 28
#define LCMLOG_MAX_CHANNEL 255     /* LCM's own limit is 63 bytes; a longer one is damage */
#define LCMLOG_MAX_DATA (64u << 20) /* contactd's messages are a few kB; more is damage */

/* What was wrong where the first damage is (lcmlog_stats.first_why). */
enum { LCMLOG_OK, LCMLOG_BAD_SYNC, LCMLOG_BAD_CHANNEL_LEN, LCMLOG_BAD_DATA_LEN, LCMLOG_PAST_END };

static uint32_t be32(const uint8_t *p)
{
	return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static uint64_t be64(const uint8_t *p)
{
	return (uint64_t)be32(p) << 32 | be32(p + 4);
}

/* What a scan found beyond the events themselves. */
typedef struct {
	int64_t skipped_bytes;    /* bytes between events that were not an event (damage) */
	int64_t damaged;          /* places where an event header did not check */
	int64_t truncated_at;     /* offset of an incomplete last event, -1 if none */
	int64_t first_damage;     /* offset of the first damaged region, -1 if none */
	int64_t first_value;      /* the length or sync word found there */
	int32_t first_why;        /* LCMLOG_BAD_SYNC ... LCMLOG_PAST_END */
	int32_t nchannels;        /* distinct channel names */
	int32_t channels_full;    /* more distinct channels than the table holds */
} lcmlog_stats;

/* The next sync word at or after off, or len. */
static size_t next_sync(const uint8_t *buf, size_t len, size_t off)
{
	while (off + 4 <= len) {
		const uint8_t *p = memchr(buf + off, 0xED, len - off - 3);
		if (!p)
			return len;
		off = (size_t)(p - buf);
		if (be32(p) == LCMLOG_SYNC)
			return off;
		off++;
	}
	return len;
}

/*
 * Indexes the events of buf[0..len). With cap == 0 it only counts. Else it
 * writes, for at most cap events, the event's timestamp, the channel's
 * number in the channel table (chan_off/chan_len: where the name is in
 * buf, nchan_cap entries at most; an event on a channel beyond the table
 * gets -1), the data's offset and length. Returns the number of events.
 */
long lcmlog_index(const uint8_t *buf, size_t len, long cap, int64_t *ts, int32_t *chan, int64_t *data_off,
		   int32_t *data_len, int64_t *chan_off, int32_t *chan_len, int32_t nchan_cap, lcmlog_stats *st)
{
	long n = 0;
	size_t off = 0;
	memset(st, 0, sizeof *st);
	st->truncated_at = -1;
	st->first_damage = -1;
	while (off < len) {
		if (len - off < LCMLOG_HEADER) {
			st->truncated_at = (int64_t)off;
			break;
		}
		const uint8_t *h = buf + off;
		uint32_t sync = be32(h), clen = be32(h + 20), dlen = be32(h + 24);
		int32_t why = sync != LCMLOG_SYNC ? LCMLOG_BAD_SYNC
			      : clen == 0 || clen > LCMLOG_MAX_CHANNEL ? LCMLOG_BAD_CHANNEL_LEN
			      : dlen > LCMLOG_MAX_DATA ? LCMLOG_BAD_DATA_LEN : LCMLOG_OK;
		if (why != LCMLOG_OK) {
			size_t nx = next_sync(buf, len, off + 1);
			if (st->first_damage < 0) {
				st->first_damage = (int64_t)off;
				st->first_why = why;
				/* A length as the writer's int32, the sync word as found. */
				st->first_value = why == LCMLOG_BAD_SYNC ? (int64_t)sync
						  : why == LCMLOG_BAD_CHANNEL_LEN ? (int64_t)(int32_t)clen
						  : (int64_t)(int32_t)dlen;
			}
			st->damaged++;
			st->skipped_bytes += (int64_t)(nx - off);
			off = nx;
			continue;
		}
		if ((uint64_t)clen + dlen > len - off - LCMLOG_HEADER) {
			/* Incomplete: the end of a log whose writer stopped, or damage
			 * with a later sync word. */
			size_t nx = next_sync(buf, len, off + 1);
			if (nx == len) {
				st->truncated_at = (int64_t)off;
				break;
			}
			if (st->first_damage < 0) {
				st->first_damage = (int64_t)off;
				st->first_why = LCMLOG_PAST_END;
				st->first_value = (int64_t)clen + dlen;
			}
			st->damaged++;
			st->skipped_bytes += (int64_t)(nx - off);
			off = nx;
			continue;
		}
		if (cap) {
			if (n >= cap)
				break;
			int32_t id = -1;
			for (int32_t c = 0; c < st->nchannels; c++)
				if (chan_len[c] == (int32_t)clen && !memcmp(buf + chan_off[c], h + LCMLOG_HEADER, clen)) {
					id = c;
					break;
				}
			if (id < 0) {
				if (st->nchannels < nchan_cap) {
					id = st->nchannels++;
					chan_off[id] = (int64_t)(off + LCMLOG_HEADER);
					chan_len[id] = (int32_t)clen;
				} else {
					st->channels_full = 1;
				}
			}
			ts[n] = (int64_t)be64(h + 12);
			chan[n] = id;
			data_off[n] = (int64_t)(off + LCMLOG_HEADER + clen);
			data_len[n] = (int32_t)dlen;
		}
		n++;
		off += LCMLOG_HEADER + clen + dlen;
	}
	return n;
}
