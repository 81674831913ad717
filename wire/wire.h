/* LCM's UDP multicast wire, received by contactd's own code.
 *
 * Every contactd program that listens (the daemon's command channel, the
 * monitor, the example supervisors, the command clients, the logger) takes
 * its datagrams through this layer instead of liblcm's udpm provider, whose
 * reassembly trusts the lengths a datagram states (docs/safety.md, "No
 * datagram crashes it"). Sending stays with liblcm: it parses nothing.
 *
 * The wire format (what liblcm 1.3 sends; big-endian):
 *   short message: u32 magic "LC02", u32 sequence, channel NUL, payload
 *   fragment:      u32 magic "LC03", u32 sequence, u32 message size,
 *                  u32 offset of this fragment's bytes in the payload,
 *                  u16 fragment number, u16 fragments in the message,
 *                  then (fragment 0 only) channel NUL, then payload bytes.
 *
 * Here every length is checked against the bytes that arrived before
 * anything is copied, in 64-bit arithmetic: the channel's NUL within the
 * datagram and at most CDW_CHANNEL_MAX characters; a message's size within
 * the receiver's own cap; each fragment inside its message, received once,
 * numbered below the count it announced; a message handed on only when every
 * fragment came and their bytes add up to its size. Memory is fixed at open.
 * Whatever fails is counted by reason and dropped.
 */
#ifndef CONTACTD_WIRE_H
#define CONTACTD_WIRE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <netinet/in.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CDW_MAGIC_SHORT 0x4c433032u   /* "LC02" */
#define CDW_MAGIC_FRAG  0x4c433033u   /* "LC03" */
#define CDW_SHORT_HDR   8
#define CDW_FRAG_HDR    20
#define CDW_CHANNEL_MAX 63            /* as LCM: longer names are refused */
#define CDW_DGRAM_MAX   65536
#define CDW_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

/* ---- the URL ---------------------------------------------------------- */

typedef struct {
	char group[INET_ADDRSTRLEN];  /* dotted quad, a multicast address */
	struct in_addr addr;
	uint16_t port;
	int ttl;                      /* 0..255 */
	int recv_buf_size;            /* bytes, 0 = the default */
} cdw_url;

/* Parses udpm://GROUP:PORT[?ttl=N&recv_buf_size=N&transmit_only=B]. NULL or
 * "" is LCM's default ($LCM_DEFAULT_URL, else CDW_DEFAULT_URL). Returns 0, or
 * -EINVAL with "URL 'x': expected ..." in err (another provider than udpm
 * included: nothing else can be received from another process). */
int cdw_url_parse(const char *url, cdw_url *u, char *err, size_t errlen);

/* ---- reassembly: datagrams in, whole messages out (no sockets) --------- */

/* Why datagrams were dropped: one counter each. */
typedef enum {
	CDW_DROP_SHORT_HEADER,     /* fewer bytes than a header */
	CDW_DROP_MAGIC,            /* neither LC02 nor LC03 */
	CDW_DROP_CHANNEL,          /* no NUL within the datagram, empty, or too long */
	CDW_DROP_TOO_BIG,          /* message size 0 or above the receiver's cap */
	CDW_DROP_FRAG_HEADER,      /* count 0, number >= count, fragment 0 not at offset 0 */
	CDW_DROP_FRAG_BOUNDS,      /* offset + length beyond the message */
	CDW_DROP_FRAG_ORPHAN,      /* a later fragment without its fragment 0 */
	CDW_DROP_FRAG_REPEAT,      /* a fragment number received twice */
	CDW_DROP_FRAG_SIZE,        /* every fragment came, their bytes do not add up */
	CDW_DROP_INCOMPLETE,       /* a message left unfinished (replaced, expired, evicted) */
	CDW_DROP_UNSUBSCRIBED,     /* a whole message nobody here listens to (not an error) */
	CDW_DROP_N
} cdw_drop;

const char *cdw_drop_name(cdw_drop d);

typedef struct {
	uint64_t datagrams;        /* read from the socket / fed */
	uint64_t messages;         /* whole messages handed on */
	uint64_t drops[CDW_DROP_N];
} cdw_stats;

/* A whole message: valid until the next call that feeds the same receiver. */
typedef struct {
	const char *channel;
	const uint8_t *data;
	size_t len;
	int64_t recv_utime;        /* CLOCK_REALTIME µs of its last datagram */
} cdw_msg;

#define CDW_REASM_SLOTS 8          /* messages being reassembled at once */

typedef struct cdw_reasm cdw_reasm;

/* A reassembler whose messages are at most max_msg bytes (>= 1; the memory,
 * about CDW_REASM_SLOTS * (max_msg + 8 KiB), is reserved here; pages are
 * touched only when a fragmented message uses them). NULL on ENOMEM. */
cdw_reasm *cdw_reasm_new(size_t max_msg);
void cdw_reasm_free(cdw_reasm *r);

/* Takes one datagram from (addr, port) at recv_utime. Returns 1 with *out
 * set when it completes a message (a short message does at once; out->data
 * may then point into dgram), 0 when it was stored or dropped (counted in
 * the stats). `wanted`, when not NULL, says whether a channel is listened to:
 * fragments of others are not stored. Never reads dgram[len..). */
int cdw_reasm_feed(cdw_reasm *r, const uint8_t *dgram, size_t len, uint32_t addr, uint16_t port,
		   int64_t recv_utime, bool (*wanted)(const char *channel, void *user), void *user,
		   cdw_msg *out);

/* Partial messages older than max_age_us (by recv_utime) are dropped. */
void cdw_reasm_expire(cdw_reasm *r, int64_t now_utime, int64_t max_age_us);

const cdw_stats *cdw_reasm_stats(const cdw_reasm *r);
cdw_stats *cdw_reasm_stats_mut(cdw_reasm *r);

/* ---- the receiver: a socket on the group ------------------------------- */

typedef void (*cdw_handler)(const cdw_msg *m, void *user);

typedef struct {
	bool local_only;           /* drop what did not arrive on loopback (default true) */
	size_t max_msg;            /* 0: CDW_DEFAULT_MAX_MSG */
	int recv_buf_size;         /* 0: the URL's, else 2 MiB as LCM */
	int batch;                 /* datagrams read per cdw_rx_handle at most; 0: 256 */
} cdw_rx_opts;

#define CDW_DEFAULT_MAX_MSG (1u << 20)
#define CDW_MAX_SUBS 16

typedef struct cdw_rx cdw_rx;

/* Opens a receive socket on the URL's group and port (SO_REUSEADDR, as LCM,
 * so it shares the port with every other subscriber), joins the group and,
 * with local_only, attaches a socket filter that keeps only datagrams that
 * arrived on the loopback device. NULL with the reason in err. */
cdw_rx *cdw_rx_open(const char *url, const cdw_rx_opts *o, char *err, size_t errlen);
void cdw_rx_close(cdw_rx *rx);

/* Hands every whole message on `channel` (an exact name; NULL: every
 * channel) to h. 0, or -ENOSPC past CDW_MAX_SUBS, -EINVAL for a name LCM
 * could not carry. */
int cdw_rx_subscribe(cdw_rx *rx, const char *channel, cdw_handler h, void *user);
/* Removes the subscriptions with this handler and user. */
void cdw_rx_unsubscribe(cdw_rx *rx, cdw_handler h, void *user);

/* The socket, for poll(). */
int cdw_rx_fd(const cdw_rx *rx);

/* Reads what is pending (at most opts.batch datagrams, never blocking) and
 * dispatches whole messages. Returns the messages dispatched, or -errno. */
int cdw_rx_handle(cdw_rx *rx);

/* Waits up to timeout_ms for a datagram, then cdw_rx_handle. 0 on timeout. */
int cdw_rx_handle_timeout(cdw_rx *rx, int timeout_ms);

const cdw_stats *cdw_rx_stats(const cdw_rx *rx);

/* Attaches the loopback-only socket filter to any socket (classic BPF, no
 * privilege needed; locked). 0 or -errno. */
int cdw_filter_loopback(int fd);

/* The sum of the drop counters other than CDW_DROP_UNSUBSCRIBED: datagrams
 * that were not valid LCM (or not from this host). */
uint64_t cdw_stats_bad(const cdw_stats *s);

#ifdef __cplusplus
}
#endif
#endif
