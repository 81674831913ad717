/*
 * core/detect.cpp - detection per segment: debounce or CUSUM, hysteresis.
 */
#include "core/detect.hpp"

#include <cmath>

namespace cd {
namespace det {

bool update(const cd_segment_contact_cfg &cfg, SegmentState *s, int segment, double force_norm,
            double moment_norm, uint64_t tick, cd_contact_event *ev)
{
    if (!std::isfinite(force_norm) || !std::isfinite(moment_norm)) {
        /* Between the bands: nothing moves towards either state. */
        s->count = 0;
        return false;
    }
    const bool above = force_norm > cfg.force_on || moment_norm > cfg.moment_on;
    const bool below = force_norm < cfg.force_off && moment_norm < cfg.moment_off;
    bool changed = false;
    if (!s->active) {
        bool detect;
        if (cfg.detector == CD_DETECTOR_CUSUM) {
            double x = level(cfg, force_norm, moment_norm);
            double inc = (x < 1 + cfg.cusum_step ? x : 1 + cfg.cusum_step) - 1;
            s->g = s->g + inc > 0 ? s->g + inc : 0;
            detect = s->g >= cfg.cusum_h;
        } else {
            s->count = above ? s->count + 1 : 0;
            detect = s->count >= cfg.on_ticks;
        }
        if (detect) {
            s->active = true;
            s->count = 0;
            s->g = 0;
            s->since_tick = tick;
            s->settled = false;
            changed = true;
        }
    } else {
        s->count = below ? s->count + 1 : 0;
        if (s->count >= cfg.off_ticks) {
            s->active = false;
            s->count = 0;
            s->g = 0;
            s->settled = false;
            changed = true;
        }
    }
    if (changed) {
        ev->tick = tick;
        ev->segment = segment;
        ev->kind = s->active ? CD_CONTACT_EVENT_DETECT : CD_CONTACT_EVENT_RELEASE;
        ev->force_norm = force_norm;
        ev->moment_sensor_norm = moment_norm;
    }
    return changed;
}

uint64_t significant_joints(int n, const double *r, const double *threshold)
{
    uint64_t mask = 0;
    for (int j = 0; j < n && j < 64; j++)
        if (std::fabs(r[j]) > threshold[j])
            mask |= (uint64_t)1 << j;
    return mask;
}

} // namespace det
} // namespace cd
