/* Synthesized rig traffic for the daemon's tests and benchmark: the robot held
 * still at q0 with measured torques equal to gravity g(q0), F/T gauges at zero,
 * encoded through config/rig.dbc exactly as the four hubs send it. */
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
	int bad_frames;         /* also a wrong-length BASE_HUB frame every 1000 ticks */
	int64_t t0_ns;          /* time of tick 0's frames (0: 1700000000 s + 100 us) */
	double qd;              /* joint velocity written for every joint, rad/s */
} synth_opts;

extern const double synth_q0[7];

/* Writes the traffic as a candump log (with one frame on an unconfigured vcan9).
 * Returns 0 or a negative errno; err says why. */
int synth_log(const char *path, const synth_opts *o, char *err, size_t errlen);

/* The same traffic in memory (bus index set, no foreign frame): *out is
 * malloc'd, *n frames, sorted by time. */
int synth_frames(const synth_opts *o, cd_frame **out, size_t *n, char *err, size_t errlen);

#endif
