/* The real-time loop of contactd: one tick = drain the buses (or the offline log),
 * feed the devices, assemble the newest samples with their ages, check health, run
 * the core step, and hand a fixed-size record to the LCM thread through an SPSC ring.
 *
 * Everything is allocated by cdd_loop_init(); cdd_loop_tick() allocates nothing,
 * takes no lock, prints nothing and never blocks (live: the only system calls are
 * the buses' non-blocking recvmmsg and, while a bus is down, its reopen attempt).
 * Live and offline (replay) mode share cdd_loop_tick(); they differ only in where
 * frames come from and what clock drives the ticks.
 */
#ifndef CONTACTD_DAEMON_LOOP_H
#define CONTACTD_DAEMON_LOOP_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/health.h"
#include "daemon/hist.h"
#include "daemon/ring.h"
#include "drivers/can_bus.h"
#include "drivers/dbc.h"
#include "drivers/devices.h"

/* Per-bus counters carried in every record. */
typedef struct {
	uint64_t frames;        /* frames handed to the devices */
	uint64_t drops;         /* kernel queue overflows */
	uint64_t errors;        /* error frames + read errors */
	uint64_t bad;           /* frames the devices refused (length, kind) */
	int8_t state;           /* cd_bus_state, or -1 offline */
} cdd_bus_counters;

/* One tick's result, handed to the LCM thread. Fixed size, plain data. */
typedef struct {
	int64_t tick;
	int64_t t_ns;           /* tick time in the frames' clock (CLOCK_REALTIME / log) */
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
	cd_input in;            /* what the observer was given (wrench: device frame, bias removed) */
	cd_output out;
	int64_t wake_ns;        /* live: wake-up latency of this tick */
	int64_t compute_ns;     /* live: work time of the previous tick */
	uint64_t overruns;
	uint64_t observer_resets;
	uint64_t step_errors;
	uint64_t unmapped_frames; /* offline: log frames on interfaces not configured */
	cdd_bus_counters bus[CDD_MAX_BUSES];
	/* A command result (ack), when cmd_seq >= 0. */
	int64_t cmd_seq;
	int8_t cmd_code;        /* 0 ok, else a CDD_CMD_E* reason */
	int8_t cmd_kind;
} cdd_record;

/* Commands from the LCM thread to the loop (through a second SPSC ring). */
#define CDD_SEQ_AUTO (-2)   /* seq of the start-up auto-bias tare */
enum { CDD_CMD_RESET = 1, CDD_CMD_TARE = 2, CDD_CMD_SET_OFFSET = 3, CDD_CMD_THRESHOLDS = 4 };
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
};
typedef struct {
	int64_t seq;
	int8_t kind;
	int8_t sensor;          /* -1: all (CDD_CMD_THRESHOLDS: the segment) */
	double offset[6];       /* CDD_CMD_SET_OFFSET: device-frame correction added;
	                           CDD_CMD_THRESHOLDS: force_on, force_off, moment_on, moment_off */
} cdd_command;

/* A tare result the non-RT side turns into an offset (bias = mean - expected). */
typedef struct {
	int64_t seq;            /* command seq, CDD_SEQ_AUTO for the start-up auto bias */
	int8_t sensor;
	uint8_t last;           /* the final result of this tare (ack it now) */
	int64_t samples;
	double mean_w[6];       /* mean device wrench over the window (bias removed so far) */
	double mean_q[CD_MAX_JOINTS];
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
	char sensor_kind[CD_MAX_SENSORS];  /* 'f' F/T, 't' torque */
	double offset[CD_MAX_SENSORS][6];  /* device-frame correction (auto bias) */
	double period_ns;
	double rate_hz;

	/* Frame sources. */
	bool live;
	int nbuses;
	cd_bus bus[CDD_MAX_BUSES];
	double bus_load[CDD_MAX_BUSES];    /* worst-case load fraction (cdd_loop_busload) */
	cd_frame *fbuf;                    /* max_frames_per_tick frames */
	int fbuf_len;
	const cd_frame *log;               /* offline: frames sorted by time */
	size_t nlog, logpos;
	uint64_t unmapped;

	/* State. */
	cdd_health health;
	cd_input in;
	cd_output out;
	int64_t tick;
	int64_t last_step_mono;
	bool stepped_before;
	uint64_t overruns, resets, step_errors;
	cdd_bus_counters bc[CDD_MAX_BUSES];
	int64_t last_wake_ns, last_compute_ns;
	uint32_t prev_contacts_sig;

	/* Tare in progress (RT-local sums). */
	int tare_sensor;                   /* -1 none, CD_MAX_SENSORS = all */
	int64_t tare_seq, tare_left, tare_n;
	double tare_sum_w[CD_MAX_SENSORS][6];
	double tare_sum_q[CD_MAX_JOINTS];

	/* Hand-off. */
	cdd_ring ring;                     /* cdd_record, loop -> LCM thread */
	cdd_ring cmd;                      /* cdd_command, LCM thread -> loop */
	cdd_ring tare;                     /* cdd_tare_result, loop -> LCM thread */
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

/* Offline mode: reads a candump log into memory (frames on interfaces the config
 * names; others counted as unmapped). Bad lines refuse with "FILE:LINE: ...".
 * Returns 0 or a negative errno. Not real-time. The frames are owned by L. */
int cdd_loop_load_log(cdd_loop *L, const char *path, char *err, size_t errlen);

/* One tick at time t_ns (frames' clock: ages) and mono_ns (step dt). Live: drains
 * the buses; offline: takes the log frames with t_ns up to the tick time. RT-safe. */
void cdd_loop_tick(cdd_loop *L, int64_t t_ns, int64_t mono_ns);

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
 * dropped and the output (commands and tare results included) is deterministic. */
void cdd_loop_run_offline(cdd_loop *L, void (*drain)(void *), void *arg);

/* Ends cdd_loop_run_live from another thread or a signal handler. */
static inline void cdd_loop_request_stop(cdd_loop *L) { atomic_store(&L->stop, 1); }

#endif
