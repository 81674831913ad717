/* Health state machine of the real-time loop.
 *
 *   INIT ──(joints fresh for recover ticks; sensors valid, or init grace over)──► RUNNING/DEGRADED
 *   RUNNING ──(an F/T sensor stale, non-finite or faulted)──► DEGRADED ──(all valid again)──► RUNNING
 *   any ──(a joint stale, non-finite or faulted)──► FAULT ──(joints fresh for recover ticks)──► RUNNING/DEGRADED
 *   INIT ──(no complete joint data within init timeout)──► FAULT
 *
 * A sensor that went stale while the observer ran becomes valid only after it has
 * been fresh for `sensor_settle_ticks` consecutive ticks, so its residual has
 * settled after the gap (the observer is a first-order filter; the error decays
 * with its gain). In INIT and FAULT, which end with an observer reset,
 * `recover_ticks` of fresh data suffice. The observer must be reset when
 * cdd_health_update() reports `reset_observer` (leaving INIT or FAULT).
 * "Faulted" is a data problem the drivers found (drivers/devices.h: status
 * bits, saturation, stuck gauges, position/velocity disagreement); a sample
 * stamped in the future of the tick (age CDD_AGE_FUTURE) is not trusted either.
 * Pure logic on caller-owned structs: real-time safe. Causes are codes plus an index
 * and an age, turned into text by cdd_health_cause_text() outside the loop.
 */
#ifndef CONTACTD_DAEMON_HEALTH_H
#define CONTACTD_DAEMON_HEALTH_H

#include <stddef.h>
#include <stdint.h>
#include "core/contactd_core.h"
#include "drivers/devices.h"

typedef enum {
	CDD_STATE_INIT = 0,      /* values equal status_t.STATE_* */
	CDD_STATE_RUNNING = 1,
	CDD_STATE_DEGRADED = 2,
	CDD_STATE_FAULT = 3,
	CDD_STATE_STOPPED = 4,
} cdd_state;

typedef enum {
	CDD_CAUSE_NONE = 0,
	CDD_CAUSE_STARTED,            /* all joint and sensor data fresh */
	CDD_CAUSE_STARTED_DEGRADED,   /* joints fresh, sensor `index` not (init grace over) */
	CDD_CAUSE_SENSOR_STALE,       /* sensor `index` older than its max age (age_ns) */
	CDD_CAUSE_SENSOR_NONFINITE,   /* sensor `index` produced NaN/Inf */
	CDD_CAUSE_SENSORS_RECOVERED,  /* every sensor valid again */
	CDD_CAUSE_JOINT_STALE,        /* joint `index` older than its max age (age_ns; -1 never) */
	CDD_CAUSE_JOINT_NONFINITE,    /* joint `index` produced NaN/Inf */
	CDD_CAUSE_JOINTS_RECOVERED,   /* joint data fresh again; observer reset */
	CDD_CAUSE_NO_JOINT_DATA,      /* INIT timed out waiting for joint `index` */
	CDD_CAUSE_STEP_ERROR,         /* the core step rejected the input */
	CDD_CAUSE_SHUTDOWN,           /* daemon stopping */
	CDD_CAUSE_SENSOR_FAULT,       /* sensor `index` has a data problem (detail) */
	CDD_CAUSE_JOINT_FAULT,        /* joint `index` has a data problem (detail) */
} cdd_cause;

/* Age of a sample stamped later than the tick it is used at. */
#define CDD_AGE_FUTURE (-2)

/* Why a joint or sensor is not valid at a tick (status_t.*_problem). */
typedef enum {
	CDD_PROB_NONE = 0,
	CDD_PROB_STALE,               /* older than its max age, or never received */
	CDD_PROB_NONFINITE,
	CDD_PROB_FUTURE,              /* stamped after the tick */
	CDD_PROB_FAULT_BITS,          /* drivers: CD_DEV_FAULT_BITS (bits in detail) */
	CDD_PROB_SATURATED,
	CDD_PROB_STUCK,
	CDD_PROB_PV,                  /* joint position and velocity disagree */
	CDD_PROB_SETTLING,            /* fresh again, not yet valid (sensor_settle_ms) */
	CDD_PROB_EMCY,                /* drivers: CD_DEV_EMCY (code << 8 | register in detail) */
	CDD_PROB_NMT,                 /* drivers: CD_DEV_NOT_OPERATIONAL (NMT state in detail) */
	CDD_PROB_HEARTBEAT,           /* drivers: CD_DEV_HEARTBEAT */
	CDD_PROB_OVER_RANGE,          /* drivers: CD_DEV_OVER_RANGE (a gauge beyond the rated range) */
	CDD_PROB_UNSEEN,              /* its wrench not seen by the sensor above it (cross_check.h) */
} cdd_problem;

/* cdd_problem of a drivers CD_DEV_* code. */
int cdd_problem_of_dev(int dev_problem);

/* Text of a problem ("" for none); bits: the fault bits for FAULT_BITS. */
void cdd_problem_text(int problem, uint32_t bits, char *buf, size_t len);

typedef struct {
	int8_t from, to;              /* cdd_state */
	int8_t cause;                 /* cdd_cause */
	int16_t index;                /* joint or sensor index, -1 if none */
	int64_t age_ns;               /* age behind the cause, -1 never received, CDD_AGE_FUTURE */
	int64_t tick;                 /* tick of the transition */
	int8_t problem;               /* *_FAULT causes: cdd_problem */
	uint32_t bits;                /* ... and the fault bits */
} cdd_transition;

typedef struct {
	int njoints, nsensors;
	int64_t joint_max_age_ns[CD_MAX_JOINTS];
	int64_t sensor_max_age_ns[CD_MAX_SENSORS];
	int64_t recover_ticks;        /* joints fresh this long before leaving INIT/FAULT (>= 1) */
	int64_t sensor_settle_ticks;  /* sensor fresh this long before it is valid (>= 1) */
	int64_t init_grace_ticks;     /* INIT waits this long for every sensor */
	int64_t init_timeout_ticks;   /* INIT gives up (FAULT) after this long without joints */
} cdd_health_cfg;

/* Per-tick evidence: ages relative to the tick time (-1: never received). */
typedef struct {
	int64_t joint_age_ns[CD_MAX_JOINTS];
	uint8_t joint_finite[CD_MAX_JOINTS];
	uint8_t joint_problem[CD_MAX_JOINTS];   /* cdd_problem of a data check, 0 none */
	uint32_t joint_bits[CD_MAX_JOINTS];
	int64_t sensor_age_ns[CD_MAX_SENSORS];
	uint8_t sensor_finite[CD_MAX_SENSORS];
	uint8_t sensor_problem[CD_MAX_SENSORS];
	uint32_t sensor_bits[CD_MAX_SENSORS];
} cdd_health_in;

typedef struct {
	cdd_health_cfg cfg;
	int8_t state;
	int64_t ticks;                /* updates so far */
	int64_t joint_run;            /* consecutive ticks with all joints good */
	int64_t sensor_run[CD_MAX_SENSORS];
	uint8_t sensor_valid[CD_MAX_SENSORS];
	uint8_t joint_valid[CD_MAX_JOINTS];
	uint8_t sensor_reported[CD_MAX_SENSORS]; /* staleness already announced */
	uint8_t sensor_problem[CD_MAX_SENSORS];  /* cdd_problem now (SETTLING while settling) */
	uint8_t joint_problem[CD_MAX_JOINTS];
	int64_t transitions;
	cdd_transition last;
} cdd_health;

/* Initialises h in INIT with a copy of cfg. Returns 0, or -EINVAL when the counts
 * exceed the CD_MAX_* limits or a tick count is < 1. */
int cdd_health_init(cdd_health *h, const cdd_health_cfg *cfg);

/* Result of one update. */
typedef struct {
	int transition;               /* 1 when tr holds a transition made at this tick */
	int reset_observer;           /* 1: reset the observer before this tick's step */
	int run_observer;             /* 1: state RUNNING or DEGRADED, step the observer */
	cdd_transition tr;
} cdd_health_out;

/* Advances the state machine by one tick with the given evidence. At most one
 * transition per tick (the most severe). Real-time safe. */
void cdd_health_update(cdd_health *h, const cdd_health_in *in, int64_t tick,
		       cdd_health_out *out);

/* Forces a transition to FAULT with `cause` (e.g. a step error). Real-time safe. */
void cdd_health_fault(cdd_health *h, int cause, int index, int64_t tick,
		      cdd_health_out *out);

/* State name ("INIT", "RUNNING", ...) and a text for a transition's cause using the
 * joint/sensor names (names may be NULL). Not real-time (formats text). */
const char *cdd_state_name(int state);
void cdd_health_cause_text(const cdd_transition *tr, const char *const *joint_names,
			   const char *const *sensor_names, char *buf, size_t len);

#endif
