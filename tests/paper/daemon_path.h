/* make paper's path through the daemon: the rig's configuration loaded as
 * contactd loads it, its real-time loop ticked offline on frames handed over
 * tick by tick (an in-process simulation's CAN traffic: no log file), so the
 * figures of a rig whose devices differ from the simulator's ticks (rig_cots:
 * 1 kHz drives on SYNC, an ATI polled every other millisecond) come through
 * its devices, its health machine and its time base. C, for the daemon's
 * headers. */
#ifndef CONTACTD_TESTS_PAPER_DAEMON_PATH_H
#define CONTACTD_TESTS_PAPER_DAEMON_PATH_H

#include <stddef.h>
#include <stdint.h>

#include "core/contactd_core.h"
#include "drivers/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cdp cdp;

/* Loads RIG.yaml (daemon sections and model) and prepares the loop offline.
 * Returns 0 or a negative errno with a message in err. */
int cdp_open(cdp **out, const char *rig_yaml, char *err, size_t errlen);

/* The loop's rate, Hz. */
double cdp_rate_hz(const cdp *P);

/* One loop tick at t_ns (the frames' clock): drains those of f[0..n)
 * stamped up to t_ns (*taken says how many), steps, and returns the tick's
 * output (valid until the next call), or NULL when the observer did not run
 * (INIT, FAULT). *state gets the health state. */
const cd_output *cdp_tick(cdp *P, const cd_frame *f, size_t n, int64_t t_ns, size_t *taken, int *state);

/* The loop's workspace and model (for the detectors' state). */
cd_ws *cdp_ws(cdp *P);
const cd_model *cdp_model(const cdp *P);

void cdp_close(cdp *P);

#ifdef __cplusplus
}
#endif
#endif
