/* Synthesized rig traffic for the daemon's tests and benchmark: the robot held
 * still at q0 (or turning every joint at qd) with measured torques equal to
 * gravity g(q), encoded through config/rig.dbc exactly as the four hubs send
 * it. The F/T gauges read zero, or with `loaded` the load each sensor carries
 * at rest (the model's prediction taken back through calibration and
 * mounting, as config/rig.yaml states them), so no contact shows; both carry a
 * one-count dither, the noise floor every real strain gauge has.
 *
 * A payload may be held for a while (a grasp at rest: everything it loads
 * loads with it). A push on the tool or the handle (a force at its sensor's
 * origin, given as that sensor reads it, ramped in) loads the sensor, the
 * sensors above it and the joint torques as the model says a real push
 * does. Faults to inject, each from a tick > 0 on (0: never): the tool hub's
 * status byte, its gauges zeroed, frozen, at or near the rail or off for a
 * few frames, and a joint velocity that the position does not follow. One
 * hub may be held back for a few ticks and delivered late in a burst. */
#ifndef CONTACTD_TEST_DAEMON_SYNTH_H
#define CONTACTD_TEST_DAEMON_SYNTH_H

#include <stddef.h>
#include <stdint.h>
#include "drivers/can_frame.h"

typedef struct {
	int ticks;
	int step_tick;          /* joint 3's torque 5 N m lower from here (-1: never) */
	int silent_msg;         /* hub 0..3 not sent in [silent_from, silent_to) (-1: none) */
	int silent_from, silent_to;
	int late_msg;           /* hub 0..3 held back in [late_from, late_from + late_ticks): its
	                           frames delivered together at the span's end, stamped then
	                           (a bus that lags; -1: none) */
	int late_from, late_ticks;
	int bad_frames;         /* also a wrong-length BASE_HUB frame every 1000 ticks */
	int64_t t0_ns;          /* time of tick 0's frames (0: 1700000000 s + 100 us) */
	double qd;              /* joint velocity of every joint, rad/s (positions follow) */
	int loaded;             /* gauges carry the load at rest (else zero) */
	int push_from, push_ramp; /* ee_ft: push_w added from push_from, ramped in over push_ramp ticks */
	int push_ui;            /* the push is seen by ui_ft (the handle) instead */
	double push_w[6];       /* force as the sensor reads it, device frame, N (moments 0) */
	int status_from;        /* TOOL_STATUS = tool_status from here */
	int tool_status;
	int zero_from;          /* tool hub gauges (ee_ft, ui_ft) read 0 from here */
	int freeze_from;        /* tool hub gauges frozen from here (counter still advancing) */
	int rail_from;          /* ee_ft gauge 2 at rail_value from here ... */
	int rail_value;         /* ... (0: +524287, the rail) */
	int rail_base;          /* ... base_ft's gauge 2 instead */
	int gglitch_from, gglitch_ticks; /* ee_ft gauge gauge_glitch off by gglitch_counts */
	int gauge_glitch, gglitch_counts;
	int glitch_from, glitch_ticks; /* joint 4 reports glitch_qd rad/s without moving */
	double glitch_qd;
	/* A payload held from payload_from to payload_to (0: to the end): a
	 * preset of config/rig.yaml, moved by com_shift (link frame, m); the
	 * joint torques and (with `loaded`) every gauge carry it, as a grasped
	 * part would load them. */
	const char *payload;
	int payload_from, payload_to;
	double com_shift[3];
} synth_opts;

/* Options with no step, no silence, no fault. */
synth_opts synth_defaults(int ticks);

extern const double synth_q0[7];

/* Writes the traffic as a candump log (with one frame on an unconfigured vcan9).
 * Returns 0 or a negative errno; err says why. */
int synth_log(const char *path, const synth_opts *o, char *err, size_t errlen);

/* The same traffic in memory (bus index set, no foreign frame): *out is
 * malloc'd, *n frames, sorted by time. */
int synth_frames(const synth_opts *o, cd_frame **out, size_t *n, char *err, size_t errlen);

#endif
