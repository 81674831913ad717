/*
 * core/detect.hpp - contact detection per segment: force and moment
 * thresholds with hysteresis, a debounce or a CUSUM to detect, and
 * joint-residual thresholds.
 *
 * Per tick the detector sees x = max(|f| / force_on, |m_s| / moment_on), m_s
 * the moment about the segment's sensor origin (the moment the sensor itself
 * feels, independent of where the base is); x > 1 is above the detection
 * level.
 *
 *  - debounce: detected after on_ticks consecutive ticks with x > 1.
 *  - cusum: the accumulated excess g = max(0, g + min(x, 1 + cusum_step) − 1)
 *    detects at g >= cusum_h. A strong contact detects in a couple of ticks,
 *    an excursion just above the level needs many (noise near the threshold
 *    rarely persists), and since one tick adds at most cusum_step < cusum_h a
 *    single-tick spike never detects.
 *
 * Released after off_ticks consecutive ticks with |f| < force_off and |m_s| <
 * moment_off; ticks between the bands leave the state and reset the release
 * count. Each transition is an event stamped with the tick it happened on.
 * Allocation-free; state is a plain struct.
 */
#ifndef CONTACTD_CORE_DETECT_HPP
#define CONTACTD_CORE_DETECT_HPP

#include <stdint.h>

#include "core/contact.h"
#include "core/contact_config.h"

namespace cd {
namespace det {

struct SegmentState {
    bool active;
    int count;           /* debounce: ticks above; active: ticks below the off band */
    double g;            /* CUSUM statistic (threshold-ticks) */
    uint64_t since_tick; /* detection tick while active */
    bool settled;        /* the identification estimate has taken over (active only) */
};

inline void reset(SegmentState *s)
{
    s->active = false;
    s->count = 0;
    s->g = 0;
    s->since_tick = 0;
    s->settled = false;
}

/* The detector's input x for a wrench's magnitudes (see above). */
inline double level(const cd_segment_contact_cfg &cfg, double force_norm, double moment_norm)
{
    double a = force_norm / cfg.force_on, b = moment_norm / cfg.moment_on;
    return a > b ? a : b;
}

/*
 * Advance one segment by one tick.
 * force_norm = |f| (N), moment_norm = |m_s| (N·m) of this tick; tick is the
 * step counter. When the state changes, fills *ev (segment, kind, tick and
 * the magnitudes) and returns true; otherwise returns false and leaves *ev.
 * Non-finite magnitudes count as "between the bands" (no transition, the
 * CUSUM unchanged).
 */
bool update(const cd_segment_contact_cfg &cfg, SegmentState *s, int segment, double force_norm,
            double moment_norm, uint64_t tick, cd_contact_event *ev);

/* Bit j set when |r[j]| > threshold[j], for n joints (n <= 32). */
uint64_t significant_joints(int n, const double *r, const double *threshold);

} // namespace det
} // namespace cd

#endif
