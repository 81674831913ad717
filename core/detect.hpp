/*
 * core/detect.hpp - contact detection per segment: force and moment
 * thresholds with hysteresis and debounce, and joint-residual thresholds.
 *
 * A segment is detected after on_ticks consecutive ticks with
 *     |f| > force_on  or  |m_s| > moment_on
 * and released after off_ticks consecutive ticks with
 *     |f| < force_off and |m_s| < moment_off,
 * where m_s is the moment about the segment's sensor origin (the moment the
 * sensor itself feels, independent of where the base is). Ticks between the
 * two bands leave the state and reset both counters, so noise around one
 * level cannot toggle it. Each transition is an event stamped with the
 * tick it happened on. Allocation-free; state is a plain struct.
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
    int count;           /* consecutive ticks towards the other state */
    uint64_t since_tick; /* detection tick while active */
};

inline void reset(SegmentState *s)
{
    s->active = false;
    s->count = 0;
    s->since_tick = 0;
}

/*
 * Advance one segment by one tick.
 * force_norm = |f| (N), moment_norm = |m_s| (N·m) of this tick; tick is the
 * step counter. When the state changes, fills *ev (segment, kind, tick and
 * the magnitudes) and returns true; otherwise returns false and leaves *ev.
 * Non-finite magnitudes count as "between the bands" (no transition).
 */
bool update(const cd_segment_contact_cfg &cfg, SegmentState *s, int segment, double force_norm,
            double moment_norm, uint64_t tick, cd_contact_event *ev);

/* Bit j set when |r[j]| > threshold[j], for n joints (n <= 32). */
uint32_t significant_joints(int n, const double *r, const double *threshold);

} // namespace det
} // namespace cd

#endif
