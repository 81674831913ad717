/* The cross-check of nested sensors: a 6-axis sensor's wrench that the
 * sensor above it does not see is the sensor's, not a contact's.
 *
 * Physics. A sensor measures everything distal to it, so a sensor p above a
 * sensor s carries every external load that s carries. A segment's wrench is
 * its sensor's residual minus those of the sensors directly below it, so
 *   a real contact beyond s:  seg(s) = x,  seg(p) = 0   (p sees x too);
 *   a wrong reading of s:     seg(s) = x,  seg(p) = -x  (p does not).
 * The sum seg(s) + seg(p) is what p and the other sensors say without s
 * (s's residual cancels out of it): x for a real load, nothing for a reading
 * only s has. It is checked on the detection residuals, the ones contact
 * detection runs on, at every tick, so a glitch is caught at the tick it
 * would be detected; both wrenches are in the base frame, moments about the
 * base origin, and compared with p's thresholds, moments about p's origin.
 *
 * Sensor s is flagged when, at two ticks in a row that count, its segment
 * or p's is at its detection level (a detector needs at least two ticks
 * above it: cusum_step < cusum_h, or on_ticks >= 2; so the flag comes no
 * later than the detection, and the contact is never published), the sum
 * is below p's off level, and no joint residual is significant
 * (the joint torques carry every real load on the arm). A real contact x
 * beyond s gives a sum of x plus p's noise: to pass for unseen, the noise
 * would have to take away all but p's off level of it. Above 1 + off/on
 * times p's on levels (the reference rig's base_ft: 12.8 N, or 6.4 N m about
 * its origin) that takes noise beyond p's on level, a false alarm of p's own
 * detector; below, p's noise can make a small real contact look unseen, and
 * it is then reported as the sensor's fault. Loads that cancel across s
 * (something squeezed between the tool and its own arm: net zero on the
 * robot) are flagged until the joints carry them. Either way the state is
 * DEGRADED, a STOP for every supervisor, never RUNNING without a contact.
 *
 * A parent that lags. The two sensors are sampled apart, often on different
 * buses: a real load reaches s's sample first and p's later, and until p's
 * detection residual has caught up seg(p) is -x exactly as for a fault of
 * s. One period of that is covered by the two ticks; a bus that is held
 * back (a burst, late frames, a slow bus) is not. So whenever p's newest
 * sample is older than s's by more than one loop period, the pair is
 * "behind" for that lag plus the detection residuals' memory (two time
 * constants of detect_gain) after p has caught up. While behind, no tick
 * counts: a wrench that looks unseen makes the pair pending, and both
 * segments are held (their contacts not reported; the core's detectors run
 * on, so a real contact is reported as soon as the hold ends). Seen before
 * the pair is caught up, the lag was all it was and the hold ends; still
 * unseen when it is caught up, s is flagged. The tick before a flag holds
 * the segments too, so a contact the flag would have suppressed is never
 * reported for one tick. A hold costs a real contact on the two segments at
 * most the lag plus the memory (1.9 ms for a 2-tick lag at 8 kHz, 1500/s)
 * of delay, and only while a bus lags.
 *
 * Pure arithmetic on the step's output: real-time safe. */
#ifndef CONTACTD_DAEMON_CROSS_CHECK_H
#define CONTACTD_DAEMON_CROSS_CHECK_H

#include <stdint.h>
#include "core/contactd_core.h"

typedef struct {
	int nsensors;
	int parent[CD_MAX_SENSORS]; /* the 6-axis sensor directly above s, -1: none (not checked) */
	uint8_t run[CD_MAX_SENSORS]; /* detection-level ticks in a row its parent did not see (to 2) */
	int32_t behind[CD_MAX_SENSORS]; /* ticks the pair still counts as behind (p lagging s) */
	uint8_t pending[CD_MAX_SENSORS]; /* unseen while behind, not yet seen: held, judged when caught up */
	int64_t lag_ns;              /* how much older p's sample may be than s's: a loop period */
	int memory_ticks;            /* the detection residuals' memory, ticks */
} cdd_cross_check;

/* From the model: every 6-axis sensor with a 6-axis sensor above it;
 * period_ns: the loop's period. */
void cdd_cross_check_init(cdd_cross_check *x, const cd_model *m, int64_t period_ns);

/* After each step: bit s, sensor s's segment carries a wrench its parent
 * has not seen at two detection-level ticks in a row (this one included).
 * thresholds[g]: segment g's {force_on, force_off, moment_on, moment_off};
 * stamp[s]: the receive stamp of sensor s's newest sample (0: none).
 * *held: bit s, s's segment and its parent's are to be held this tick. */
uint32_t cdd_cross_check_step(cdd_cross_check *x, const cd_output *out,
			      const double (*thresholds)[4], const int64_t *stamp, uint32_t *held);

#endif
