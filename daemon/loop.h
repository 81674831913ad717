/* The real-time loop of contactd: one tick = drain the buses (or the offline log),
 * feed the devices, assemble the newest samples with their ages, check health, run
 * the core step, and hand a fixed-size record to the LCM thread through an SPSC ring.
 *
 * Everything is allocated by cdd_loop_init(); cdd_loop_tick() allocates nothing,
 * takes no lock, prints nothing and never blocks (live: the only system calls are
 * the buses' non-blocking recvmmsg and, while a bus is down, its reopen attempt).
 * Live and offline (replay) mode share cdd_loop_tick(); they differ only in where
 * frames come from and what clock drives the ticks.
 *
 * Two clocks: sample ages and the observer's dt use the age clock (live:
 * CLOCK_MONOTONIC, to which the buses map the kernel's receive stamps; offline:
 * the log's stamps), which no wall-clock step moves; the messages' utime uses
 * the output clock (live: CLOCK_REALTIME; offline: the log's stamps).
 *
 * Events (contact onset, release, suspension; health transitions; command
 * results) leave the loop on a ring of their own, never dropped: when it is
 * full they wait in a fixed latch, merged per segment and per kind with a
 * count, and go out as soon as there is room. The record ring may drop
 * records when the LCM thread falls behind (counted); no event is lost then.
 */
#ifndef CONTACTD_DAEMON_LOOP_H
#define CONTACTD_DAEMON_LOOP_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/cross_check.h"
#include "daemon/health.h"
#include "daemon/hist.h"
#include "daemon/ring.h"
#include "daemon/transmit.h"
#include "drivers/can_bus.h"
#include "drivers/candump.h"
#include "drivers/dbc.h"
#include "drivers/devices.h"

/* Per-bus counters carried in every record. */
typedef struct {
	uint64_t frames;        /* frames handed to the devices */
	uint64_t drops;         /* kernel queue overflows */
	uint64_t errors;        /* error frames + read errors */
	uint64_t bad;           /* frames the devices refused (length, kind) */
	uint64_t tx_frames;     /* frames sent (the transmit phase) */
	uint64_t tx_unsent;     /* frames that could not be sent, any reason */
	uint64_t tx_full;       /* ... of which because the queue was full */
	uint64_t wrong;         /* frames of a message this bus does not carry (refused) */
	uint64_t refuted;       /* bus-off reports the bus's own traffic contradicted */
	int8_t state;           /* cd_bus_state, or -1 offline */
} cdd_bus_counters;

/* What the observer was given (wrench: device frame, bias removed), as plain
 * data: a copy of the loop's cd_input with its joint arrays. */
typedef struct {
	double q[CD_MAX_JOINTS], qd[CD_MAX_JOINTS], tau[CD_MAX_JOINTS];
	double wrench[CD_MAX_SENSORS][6];
	double dt;
} cdd_input;

/* One tick's result, handed to the LCM thread. Fixed size, plain data. */
typedef struct {
	int64_t tick;
	int64_t t_ns;           /* tick time, output clock (CLOCK_REALTIME / log) */
	double dt;              /* observer step, s (0 when not stepped) */
	int8_t state;           /* cdd_state */
	uint8_t stepped;        /* the observer ran at this tick */
	uint8_t has_transition;
	uint8_t contacts_changed; /* set of active contacts differs from the previous tick */
	uint32_t contacts_active; /* bit s: segment s has an active, unsuppressed contact */
	cdd_transition tr;
	uint8_t joint_valid[CD_MAX_JOINTS];
	uint8_t sensor_valid[CD_MAX_SENSORS];
	uint32_t suppressed;    /* bit s: segment s's contacts suppressed (stale sensor) */
	int64_t joint_age_ns[CD_MAX_JOINTS];
	int64_t sensor_age_ns[CD_MAX_SENSORS];
	uint8_t joint_problem[CD_MAX_JOINTS];    /* cdd_problem */
	uint8_t sensor_problem[CD_MAX_SENSORS];
	uint32_t joint_bits[CD_MAX_JOINTS];      /* fault bits of CDD_PROB_FAULT_BITS */
	uint32_t sensor_bits[CD_MAX_SENSORS];
	uint64_t joint_gaps[CD_MAX_JOINTS], joint_repeats[CD_MAX_JOINTS];   /* counter */
	uint64_t sensor_gaps[CD_MAX_SENSORS], sensor_repeats[CD_MAX_SENSORS];
	uint64_t joint_torn[CD_MAX_JOINTS], sensor_torn[CD_MAX_SENSORS];   /* samples dropped incomplete */
	uint64_t joint_boots[CD_MAX_JOINTS], sensor_boots[CD_MAX_SENSORS]; /* CANopen boot-ups */
	uint8_t held;             /* timebase samples: no new joint sample; the last step's output */
	uint64_t held_ticks;      /* ... such ticks so far */
	uint64_t future_stamps, clock_steps;
	uint64_t unknown_frames;  /* frames of ids the DBC does not know (offline: logs) */
	double thresholds[CD_MAX_SEGMENTS][4];   /* detection levels in force (cd_ws_contact_thresholds) */
	uint64_t events;          /* events emitted so far (delivered or waiting in the latch) */
	cd_payload payload;       /* the payload in the model (mass 0: none) */
	int8_t payload_source;    /* cdd_payload_source */
	uint64_t payload_changes;
	int64_t payload_tick;     /* tick of the latest change (-1: none) */
	cdd_input in;           /* what the observer was given (wrench: device frame, bias removed) */
	int64_t wake_ns;        /* live: wake-up latency of this tick */
	int64_t compute_ns;     /* live: work time of the previous tick */
	uint64_t overruns;
	uint64_t observer_resets;
	uint64_t step_errors;
	uint64_t unmapped_frames; /* offline: log frames on interfaces not configured */
	cdd_bus_counters bus[CDD_MAX_BUSES];
	/* The step's joint residuals: out.r_joint and out.r_joint_detect point
	 * here (set by the tick before it steps). */
	double r_joint[CD_MAX_JOINTS], r_joint_detect[CD_MAX_JOINTS];
	/* Last, so that the rest can be copied without it (the publisher keeps
	 * the newest record's health for its status, cdd_pub.last). The step
	 * writes it in place. */
	cd_output out;
} cdd_record;

/* Commands from the LCM thread to the loop (through a second SPSC ring). `id`
 * is the command layer's own number for the command (daemon/commands.h), not
 * the client's seq. */
#define CDD_SEQ_AUTO (-2)   /* id of the start-up auto-bias tare */
enum { CDD_CMD_RESET = 1, CDD_CMD_TARE = 2, CDD_CMD_SET_OFFSET = 3, CDD_CMD_THRESHOLDS = 4,
       CDD_CMD_PAYLOAD = 5,    /* put the prepared payload in the model (set/clear/identified) */
       CDD_CMD_IDENTIFY = 6 }; /* average the payload sensor at rest (a tare-like window) */
/* Where the payload in the model came from (status_t.payload_source). */
typedef enum { CDD_PAYLOAD_NONE = 0, CDD_PAYLOAD_PRESET = 1, CDD_PAYLOAD_COMMANDED = 2,
	       CDD_PAYLOAD_IDENTIFIED = 3 } cdd_payload_source;
enum {
	CDD_CMD_OK = 0,
	CDD_CMD_EMOVING = 1,    /* refused: robot moving */
	CDD_CMD_ECONTACT = 2,   /* refused: contact active on a segment the tare's sensors
	                           cannot explain (not theirs, not their parents') */
	CDD_CMD_ESTATE = 3,     /* refused: not RUNNING */
	CDD_CMD_EBUSY = 4,      /* refused: a tare is already running */
	CDD_CMD_EINVAL = 5,     /* refused: bad target */
	CDD_CMD_EFAILED = 6,    /* tare window ended without valid data */
	CDD_CMD_ERESIDUAL = 7,  /* refused: joint residuals suggest a contact */
	CDD_CMD_ECHANGED = 8,   /* tare aborted: the reading moved during the window */
};
typedef struct {
	int64_t seq;            /* the command's id */
	int8_t kind;
	int8_t sensor;          /* -1: all (CDD_CMD_THRESHOLDS: the segment) */
	double offset[6];       /* CDD_CMD_SET_OFFSET: device-frame correction added;
	                           CDD_CMD_THRESHOLDS: force_on, force_off, moment_on, moment_off;
	                           CDD_CMD_IDENTIFY: [0] 1 = add this pose to the earlier ones */
	int8_t source;          /* CDD_CMD_PAYLOAD: cdd_payload_source of the payload */
	cd_payload_prepared payload; /* CDD_CMD_PAYLOAD: prepared outside the loop */
} cdd_command;

/* Events, loop -> LCM thread (see the top of this file). */
typedef enum {
	CDD_EV_ONSET = 1,       /* = event_t.KIND_CONTACT_ONSET */
	CDD_EV_RELEASE = 2,
	CDD_EV_SUSPENDED = 3,   /* contact no longer observed (segment suppressed, FAULT) */
	CDD_EV_TRANSITION = 4,
	CDD_EV_COMMAND = 5,     /* a command's result: its ack */
} cdd_event_kind;

typedef struct {
	int64_t tick;
	int64_t t_ns;           /* output clock */
	int8_t kind;            /* cdd_event_kind */
	int8_t state;           /* health state after it */
	int32_t coalesced;      /* further events merged into this one (latch) */
	union {
		struct {
			int8_t segment;
			int16_t link;            /* -1 not localized */
			uint32_t flags;          /* core flags (CD_CONTACT_*) */
			double force[3], point[3];
		} contact;
		cdd_transition tr;
		struct {
			int64_t id;
			int8_t kind, code;
		} cmd;
	} u;
} cdd_event;

#define CDD_EV_RING 1024
#define CDD_EV_LATCH_CMDS 128

/* Where events wait while the event ring is full. */
typedef struct {
	uint8_t seg_pending[CD_MAX_SEGMENTS];
	cdd_event seg[CD_MAX_SEGMENTS];
	uint8_t tr_pending;
	cdd_event tr;
	int ncmd;
	cdd_event cmd[CDD_EV_LATCH_CMDS];
	uint64_t coalesced;     /* events merged so far */
	uint64_t lost;          /* command results beyond the latch (never seen: it is
	                           larger than every command the rings can hold) */
} cdd_ev_latch;

/* A tare result the non-RT side turns into an offset (bias = mean - expected),
 * or an identify_payload window it turns into a payload. */
typedef struct {
	int64_t seq;            /* command id, CDD_SEQ_AUTO for the start-up auto bias */
	int8_t sensor;
	uint8_t last;           /* the final result of this tare (ack it now) */
	uint8_t identify;       /* an identify_payload window (mean_w: bias removed, as stepped) */
	uint8_t add;            /* identify: add this pose to the earlier ones */
	int64_t samples;
	double mean_w[6];       /* mean device wrench over the window (tare: bias removed so far) */
	double mean_q[CD_MAX_JOINTS];
	cd_payload payload;     /* the payload in the model during the window */
} cdd_tare_result;

typedef struct cdd_loop {
	const cdd_config *cfg;
	const cd_model *model;
	cd_ws *ws;
	cd_dbc dbc;
	cd_devset *ds;
	int njoints, nsensors;
	int joint_dev[CD_MAX_JOINTS];      /* model joint -> devset joint index */
	int sensor_dev[CD_MAX_SENSORS];    /* model sensor -> devset F/T or torque index */
	cd_dev_kind sensor_kind[CD_MAX_SENSORS]; /* CD_DEV_FT or CD_DEV_TORQUE */
	double offset[CD_MAX_SENSORS][6];  /* device-frame correction (auto bias) */
	double period_ns;
	double rate_hz;

	/* Frames sent (the transmit phase). */
	cdd_tx tx;

	/* Frame sources. */
	bool live;
	int nbuses;
	cd_bus bus[CDD_MAX_BUSES];
	double bus_load[CDD_MAX_BUSES];    /* worst-case load fraction (cdd_loop_busload) */
	cd_frame *fbuf;                    /* max_frames_per_tick frames */
	int fbuf_len;
	const cd_frame *log;               /* offline: frames, sorted within each run */
	bool log_borrowed;                 /* cdd_loop_set_frames: the caller's, not freed here */
	size_t nlog, logpos, logend;       /* offline: the run being replayed ends at logend */
	uint64_t unmapped;
	uint64_t skipped_gaps;             /* offline: gaps jumped over (CDD_REPLAY_SKIP_NS) */
	int64_t skipped_ns;
	cd_candump_report *logrep;         /* offline: what the loader found (gaps, jumps, ...) */

	/* State. */
	cdd_health health;
	cd_input in;                       /* its joint arrays: in_q, in_qd, in_tau */
	double in_q[CD_MAX_JOINTS], in_qd[CD_MAX_JOINTS], in_tau[CD_MAX_JOINTS];
	const cd_output *out;              /* the output of the tick last run (in its record, or
	                                      out_scratch): valid until the next tick */
	cd_output out_scratch;             /* the output when the record ring is full */
	double scratch_rj[CD_MAX_JOINTS], scratch_rjd[CD_MAX_JOINTS]; /* out_scratch's joint arrays */
	cd_output out_held;                /* timebase samples: the last step's output, for held ticks */
	double held_rj[CD_MAX_JOINTS], held_rjd[CD_MAX_JOINTS];       /* out_held's joint arrays */
	int64_t tick;
	int64_t t_out;                     /* output-clock time of the tick in progress */
	int64_t last_step_mono;
	int64_t last_step_sample;          /* timebase samples: the joint samples' time at the last step */
	uint64_t held_ticks;               /* timebase samples: ticks without a new joint sample */
	bool stepped_before;
	uint64_t overruns, resets, step_errors;
	cdd_bus_counters bc[CDD_MAX_BUSES];
	int64_t last_wake_ns, last_compute_ns;
	uint32_t prev_contacts_sig;
	cd_contact last_contact[CD_MAX_SEGMENTS];  /* newest snapshot of each active contact */
	int8_t prev_state;
	uint64_t future_ages;              /* samples found stamped after the tick */
	double thresholds[CD_MAX_SEGMENTS][4];
	cdd_cross_check cross;             /* nested sensors (health.cross_check) */
	uint32_t unseen;                   /* bit s: sensor s's wrench not seen by its parent, last step */
	int64_t sensor_stamp[CD_MAX_SENSORS]; /* receive stamp of each sensor's newest sample */
	uint64_t cross_held;               /* ticks with segments held by the cross-check (a parent lagging) */

	/* Payload in the model (status), where it came from, changes. */
	int8_t payload_source;
	uint64_t payload_changes;
	int64_t payload_tick;

	/* Tare or identify_payload window in progress (RT-local sums). */
	int tare_sensor;                   /* -1 none, CD_MAX_SENSORS = all */
	bool tare_identify;                /* the window is an identify_payload's */
	bool tare_add;
	int64_t tare_seq, tare_left, tare_n;
	double tare_sum_w[CD_MAX_SENSORS][6];
	double tare_sum_q[CD_MAX_JOINTS];
	double tare_first_w[CD_MAX_SENSORS][6];   /* readings at the window's start */

	/* Hand-off. */
	cdd_ring ring;                     /* cdd_record, loop -> LCM thread */
	cdd_ring cmd;                      /* cdd_command, LCM thread -> loop */
	cdd_ring tare;                     /* cdd_tare_result, loop -> LCM thread */
	cdd_ring ev;                       /* cdd_event, loop -> LCM thread, never dropped */
	cdd_ev_latch latch;                /* events waiting for room in ev */
	uint64_t events;                   /* events emitted */
	_Atomic uint64_t tick_pub;         /* ticks done (watchdog) */
	_Atomic int stop;

	/* Live statistics kept by the loop itself (read after it stopped). */
	cdd_hist wake_hist, compute_hist;
	bool rt_active, mem_locked;
} cdd_loop;

/* Builds everything the loop needs from a validated config and a loaded model: the
 * DBC, the devices (names checked against the model: every model joint needs a
 * joint device of the same name, every model sensor an F/T or torque device), the
 * bus contexts (not opened), the rings, the health machine and the workspace.
 * live=false prepares offline mode (no buses). Returns 0 or a negative errno with
 * a message in err. Not real-time. */
int cdd_loop_init(cdd_loop *L, const cdd_config *cfg, const cd_model *model, bool live,
		  char *err, size_t errlen);
void cdd_loop_free(cdd_loop *L);

/* Computes each bus's worst-case load from the DBC and the configured rates and
 * checks it (warning above 80 %, refusal above 100 % unless force_load). Writes one
 * line per bus into report. Returns 0, or -E2BIG on refusal (err says which bus). */
int cdd_loop_busload(cdd_loop *L, char *report, size_t replen, char *err, size_t errlen);

/* Opens every bus (live mode). A bus that cannot be opened yet is left for the
 * loop to reopen; the reasons go into report. Returns 0, or -EAFNOSUPPORT when the
 * kernel has no CAN at all. Not real-time. */
int cdd_loop_open_buses(cdd_loop *L, char *report, size_t replen);

/* Offline mode: reads a candump log into memory (drivers/candump.h's loader:
 * frames on interfaces the config names, others counted as unmapped; gaps,
 * backward jumps, a truncated last line reported in L->logrep). Bad lines
 * refuse with "FILE:LINE: ...", running out of memory with -ENOMEM. Returns 0
 * or a negative errno. Not real-time. The frames are owned by L. */
int cdd_loop_load_log(cdd_loop *L, const char *path, char *err, size_t errlen);

/* Offline, frames handed over as they come (an in-process simulation rather
 * than a log): the next cdd_loop_tick drains those of f[0..n) stamped up to
 * its time, in order; the rest wait for the next call. f is borrowed, not
 * owned, and must stay valid until then. Replaces a loaded log. Not RT. */
void cdd_loop_set_frames(cdd_loop *L, const cd_frame *f, size_t n);

/* How many frames of the last cdd_loop_set_frames the ticks have drained. */
size_t cdd_loop_frames_taken(const cdd_loop *L);

/* One tick: t_ns is the output clock (messages' utime), age_ns the age clock
 * (sample ages, the observer's dt; see the top of this file). Live: drains the
 * buses; offline: takes the log frames stamped up to age_ns. RT-safe. */
void cdd_loop_tick(cdd_loop *L, int64_t t_ns, int64_t age_ns);

/* Real-time setup for the calling thread: mlockall, stack prefault, CPU affinity,
 * SCHED_FIFO. A failure is a warning written to report unless cfg->rt.require,
 * then -EPERM. Sets rt_active / mem_locked. Not real-time. */
int cdd_rt_setup(cdd_loop *L, char *report, size_t replen);

/* Live loop: ticks at rate_hz with clock_nanosleep(TIMER_ABSTIME) until
 * atomic stop is set (or max_ticks > 0 ticks ran). Records wake-up latency and work
 * time, counts overruns (work ending after the next deadline: that deadline is
 * skipped, not queued). */
void cdd_loop_run_live(cdd_loop *L, int64_t max_ticks);

/* Offline: ticks from the first log frame to one period past the last, as fast as
 * the consumer keeps up: `drain` is called after every tick, so no record is
 * dropped and the output (commands and tare results included) is deterministic.
 * A gap in the log longer than CDD_REPLAY_SKIP_NS (the loader's runs) is not
 * ticked through: the loop ticks until every sample is stale, then jumps to
 * the next frame, so one stray stamp cannot make a replay run for days.
 * Stops early when cdd_loop_request_stop() is called (a signal). */
#define CDD_REPLAY_SKIP_NS 1000000000LL
/* Record ring capacity for a replay (contactd --replay takes the smaller of
 * this and rt.ring_capacity): with a drain after every tick at most one
 * record waits, and a small ring stays in cache where the live one (4096
 * records of 7.6 KB) would make every tick write a cold slot. */
#define CDD_REPLAY_RING 16
void cdd_loop_run_offline(cdd_loop *L, void (*drain)(void *), void *arg);

/* Ends cdd_loop_run_live from another thread or a signal handler. */
static inline void cdd_loop_request_stop(cdd_loop *L) { atomic_store(&L->stop, 1); }

#endif
