/* contactd drivers: one SocketCAN bus (a CAN_RAW socket on one interface).
 *
 * Thread and real-time rules (who may call what):
 *   cd_bus_init            any thread, before use; no system calls
 *   cd_bus_open/close      set-up/tear-down, NOT for the RT loop (they make
 *                          several system calls, though none blocks or allocates)
 *   cd_bus_drain           RT-safe: no allocation, no locks, no printing,
 *                          never blocks (recvmmsg with MSG_DONTWAIT, bounded)
 *   cd_bus_send            RT-safe: one non-blocking send; failures are counted
 *   cd_bus_service         RT-tolerable: returns at once unless the bus is down
 *                          and its back-off deadline has passed; then makes one
 *                          non-blocking reopen attempt (socket/ioctl/bind/
 *                          setsockopt, a few microseconds, no allocation).  The
 *                          daemon may call it every tick, or from a supervisor
 *                          thread provided that thread owns the cd_bus (no
 *                          concurrent drain/send on the same cd_bus).  While
 *                          the bus is open it checks the link flags and syncs
 *                          the drop count (two system calls) once per
 *                          backoff_min_ns.
 *   cd_bus_sync_drops      RT-safe: one getsockopt
 *   cd_bus_send_blocking   NOT RT: waits (poll) for room in the socket buffer;
 *                          for the replayer and tests
 * A cd_bus is used by one thread at a time; nothing inside is locked.
 *
 * An interface that goes down or disappears never makes these functions fail
 * permanently: the socket is closed, state becomes CD_BUS_DOWN, and
 * cd_bus_service reopens it with exponential back-off once the interface
 * exists and is up again.
 */
#ifndef CONTACTD_DRIVERS_CAN_BUS_H
#define CONTACTD_DRIVERS_CAN_BUS_H

#include <stdbool.h>
#include <stdint.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include "drivers/can_frame.h"
#include "drivers/candump.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CD_BUS_MAX_IDS 64 /* kernel filters per bus */

/* Receive stamps on CLOCK_MONOTONIC.  The kernel stamps frames with
 * CLOCK_REALTIME, which jumps when the wall clock is set; sample ages must
 * not (a step backwards would make old samples look fresh).  The offset
 * realtime - monotonic is read with both clocks at every drain and compared
 * with the one in use: a change beyond CD_CLOCK_STEP_NS is a wall-clock step
 * (counted; the new offset is used from then on).  A stamp that maps later
 * than now (a frame stamped before a backwards step, or a bad stamp) is
 * counted and taken as received now. */
#define CD_CLOCK_STEP_NS 1000000
typedef struct cd_clockmap {
	int64_t  offset_ns;   /* realtime - monotonic in use */
	bool     valid;
	uint64_t steps;       /* wall-clock steps seen */
	uint64_t future;      /* stamps found later than now */
} cd_clockmap;

/* Takes a (realtime, monotonic) pair read together: sets the offset the
 * first time, counts a step and adopts the new offset when it moved by more
 * than CD_CLOCK_STEP_NS (NTP's slewing moves it by microseconds per second).
 * Returns 1 on a step, else 0.  RT-safe, pure. */
int cd_clockmap_check(cd_clockmap *m, int64_t now_real, int64_t now_mono);

/* A realtime stamp as CLOCK_MONOTONIC: stamp - offset, or now_mono (counted
 * in m->future) when that lies after now_mono.  RT-safe, pure. */
int64_t cd_clockmap_to_mono(cd_clockmap *m, int64_t stamp_real, int64_t now_mono);
#define CD_BUS_BATCH   32 /* frames per recvmmsg call */

typedef enum cd_bus_state {
	CD_BUS_CLOSED = 0,      /* never opened, or closed by cd_bus_close */
	CD_BUS_ERROR_ACTIVE,    /* normal operation */
	CD_BUS_ERROR_WARNING,   /* a controller error counter reached 96 */
	CD_BUS_ERROR_PASSIVE,   /* a controller error counter reached 128 */
	CD_BUS_OFF,             /* controller bus-off (until a restart is reported) */
	CD_BUS_DOWN,            /* interface down or missing; reopen pending */
} cd_bus_state;

/* Name of a state ("error-active", "bus-off", ...); static storage. */
const char *cd_bus_state_name(cd_bus_state s);

typedef struct cd_bus_config {
	char     ifname[CD_IFNAME_MAX]; /* e.g. "can0", "vcan2" */
	bool     fd;                    /* enable CAN_RAW_FD_FRAMES */
	bool     accept_all;            /* no id filter (tools, tests); else ids[] */
	uint16_t n_ids;                 /* 0..CD_BUS_MAX_IDS */
	uint32_t ids[CD_BUS_MAX_IDS];   /* bare ids to receive */
	bool     ids_ext[CD_BUS_MAX_IDS]; /* ids[k] is a 29-bit id */
	uint32_t id_masks[CD_BUS_MAX_IDS]; /* 0: ids[k] exactly; else ids matching it under the mask */
	bool     error_frames;          /* subscribe to all error frames (true in the daemon) */
	uint8_t  bus_index;             /* copied into cd_frame.bus of received frames */
	int64_t  backoff_min_ns;        /* first reopen delay; 0 = 10 ms */
	int64_t  backoff_max_ns;        /* delay cap; 0 = 1 s */
	int      rcvbuf_bytes;          /* SO_RCVBUF request; 0 = kernel default */
	bool     mono_stamps;           /* cd_frame.t_ns on CLOCK_MONOTONIC (cd_clockmap)
	                                   instead of the kernel's CLOCK_REALTIME */
} cd_bus_config;

typedef struct cd_bus_stats {
	uint64_t rx_frames;       /* data/remote frames delivered by cd_bus_drain */
	uint64_t rx_bytes;        /* their payload bytes */
	uint64_t rx_drops;        /* frames the kernel dropped for a full socket queue
	                             (SO_RXQ_OVFL, brought up to date by cd_bus_sync_drops) */
	uint64_t rx_bad;          /* datagrams with an unexpected size (never delivered) */
	uint64_t tx_frames;       /* frames accepted by the kernel */
	uint64_t tx_bytes;
	uint64_t tx_unsent;       /* frames cd_bus_send could not hand over (any reason) */
	uint64_t tx_enobufs;      /* ... of which because of ENOBUFS/EAGAIN (queue full) */
	uint64_t err_frames;      /* error frames received */
	uint64_t err_bus_off;     /* transitions into bus-off */
	uint64_t err_passive;     /* error-passive reports */
	uint64_t err_warning;     /* error-warning reports */
	uint64_t err_restarted;   /* controller restarts */
	uint64_t err_bus_off_refuted; /* bus-off reports a data frame after them contradicted
	                             (a bus-off controller receives nothing: the report
	                             was forged, e.g. written to the socket by a process) */
	uint64_t err_protocol;    /* protocol violation reports */
	uint64_t err_lost_arb;    /* lost arbitration reports */
	uint64_t err_ack;         /* no-ACK reports */
	uint64_t err_ctrl_overflow; /* controller rx/tx buffer overflow reports */
	uint64_t down_events;     /* times the interface was found down/missing */
	uint64_t reopen_attempts; /* cd_bus_service attempts */
	uint64_t reopens;         /* successful reopens after a down event */
	uint8_t  tx_err_counter;  /* last TEC/REC from an error frame (0 if never) */
	uint8_t  rx_err_counter;
	cd_bus_state state;
	int      last_errno;      /* last failure seen (positive errno), 0 if none */
	uint64_t clock_steps;     /* mono_stamps: wall-clock steps seen (cd_clockmap) */
	uint64_t future_stamps;   /* mono_stamps: stamps later than the drain */
} cd_bus_stats;

typedef struct cd_bus {
	cd_bus_config cfg;
	cd_bus_stats  stats;
	int      sock;            /* -1 when closed */
	int      ifindex;
	uint32_t ovfl_last;       /* last SO_RXQ_OVFL value seen on this socket */
	int64_t  backoff_ns;
	int64_t  next_try_ns;     /* CLOCK_MONOTONIC deadline of the next reopen attempt */
	int64_t  next_check_ns;   /* CLOCK_MONOTONIC time of the next link-flags check */
	cd_clockmap clock;        /* mono_stamps: realtime -> monotonic */
	bool     hint_valid;      /* cd_bus_clock_hint: the next drain's clocks */
	int64_t  hint_real, hint_mono;
	/* Receive batch: preallocated so that cd_bus_drain allocates nothing. */
	struct mmsghdr msgs[CD_BUS_BATCH];
	struct iovec   iov[CD_BUS_BATCH];
	uint8_t        raw[CD_BUS_BATCH][72];     /* struct canfd_frame */
	uint8_t        ctrl[CD_BUS_BATCH][64];    /* cmsg space: timestamp + overflow */
} cd_bus;

/* Copies cfg into b, validates it and leaves the bus CLOSED (no socket).
 * Returns 0, or -EINVAL (empty/too long ifname, n_ids > CD_BUS_MAX_IDS, an
 * id beyond its mask, negative back-off).  Must precede every other call. */
int cd_bus_init(cd_bus *b, const cd_bus_config *cfg);

/* Opens the socket: CAN_RAW, FD frames if configured, exact-id filters (or
 * none with accept_all), error-frame mask, SO_TIMESTAMPNS, SO_RXQ_OVFL,
 * non-blocking, bound to the interface.  Returns 0 (state ERROR_ACTIVE) or a
 * negative errno: -EAFNOSUPPORT (no CAN in this kernel), -ENODEV (no such
 * interface), -ENETDOWN (interface exists but is down), -EOPNOTSUPP (FD asked
 * for on a classic-only interface, MTU 16), or what socket/bind/setsockopt
 * returned.  On failure the bus is left DOWN with its back-off armed, so
 * cd_bus_service will retry: a daemon may start with a bus missing.
 * Not for the RT loop. */
int cd_bus_open(cd_bus *b);

/* Closes the socket (if any); state CLOSED.  Statistics are kept. */
void cd_bus_close(cd_bus *b);

/* Drains up to max frames without blocking (max is bounded by the caller;
 * internally at most ceil(max/CD_BUS_BATCH) recvmmsg calls).  Data and remote
 * frames are written to out[0..n-1] with their kernel timestamps (mapped
 * to CLOCK_MONOTONIC with cfg.mono_stamps) and cfg.bus_index; error frames are consumed here (state, counters) and not
 * returned.  Returns n >= 0 (0 when nothing is pending or the bus is not
 * open), or -ENETDOWN when the interface went down or vanished during this
 * call before any frame was taken (state DOWN, socket closed, reopen
 * scheduled; if frames were taken first, their count is returned and the
 * state says DOWN).  Any other receive error is counted in last_errno and the
 * call returns what it has.  RT-safe. */
int cd_bus_drain(cd_bus *b, cd_frame *out, int max);

/* Hands the next cd_bus_drain the caller's reading of both clocks, taken
 * together just before it (the loop reads them once per tick for all its
 * buses), so that the drain reads neither itself: each is a system call
 * where there is no vDSO, as in the user-mode kernel of the test bed.  Used
 * by one drain only.  A frame stamped after the hint (it arrived while the
 * buses were drained) maps up to the drains' duration after now_mono; up to
 * CD_BUS_HINT_SLACK_NS it keeps its time, beyond that it is clamped and
 * counted as a future stamp as without a hint.  RT-safe, pure. */
#define CD_BUS_HINT_SLACK_NS 1000000
void cd_bus_clock_hint(cd_bus *b, int64_t now_real, int64_t now_mono);

/* Sends one frame without blocking.  Returns 0 when the kernel took it;
 * otherwise counts it in tx_unsent and returns -ENOBUFS/-EAGAIN (queue full:
 * tx_enobufs too; the caller may retry later), -ENETDOWN (interface down:
 * state DOWN, reopen scheduled), -EINVAL (frame not valid, or FD frame on a
 * classic bus), -ENOTCONN (bus not open).  RT-safe. */
int cd_bus_send(cd_bus *b, const cd_frame *f);

/* Like cd_bus_send but, on ENOBUFS/EAGAIN, waits for the socket to become
 * writable and retries until timeout_ns (>= 0) has elapsed.  A frame that is
 * finally sent is not counted as unsent; one that times out is counted once.
 * Returns as cd_bus_send, or -ETIMEDOUT.  NOT RT. */
int cd_bus_send_blocking(cd_bus *b, const cd_frame *f, int64_t timeout_ns);

/* Drives recovery.  If the bus is DOWN (or was never opened successfully) and
 * now_mono_ns (CLOCK_MONOTONIC) has reached the back-off deadline, tries to
 * reopen once: success returns 1 (state ERROR_ACTIVE, back-off reset, reopens
 * counted); failure doubles the back-off (capped) and returns the negative
 * errno.  Returns 0 when there was nothing to do.  Also notices an interface
 * that went down while the socket is open but quiet (checked at most every
 * backoff_min_ns through SIOCGIFFLAGS) so a silent bus is reported too. */
int cd_bus_service(cd_bus *b, int64_t now_mono_ns);

/* Brings rx_drops up to date from the socket's own drop counter
 * (SO_MEMINFO).  Frames dropped after the last frame that reached the queue
 * are otherwise only reported with the next frame that arrives; a quiet bus
 * after an overload would hide them.  cd_bus_service calls it at its check
 * interval.  One getsockopt; RT-safe.  Returns 0, -ENOTCONN, or -errno. */
int cd_bus_sync_drops(cd_bus *b);

/* Current state (same as b->stats.state). */
static inline cd_bus_state cd_bus_get_state(const cd_bus *b) { return b->stats.state; }

#ifdef __cplusplus
}
#endif
#endif
