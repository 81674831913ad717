/*
 * core/contact_config.cpp - parser of the YAML `contact:` section (libyaml
 * document, line numbers from its marks). See contact_config.h.
 */
#include "core/contact_config.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/contactd_core.h"

static_assert(CD_CONTACT_MAX_SEGMENTS == CD_MAX_SEGMENTS, "contact.h and contactd_core.h disagree");

namespace {

struct P {
    const char *file;
    yaml_document_t *doc;
    char *err;
    size_t errlen;
    int rc;
};

int line_of(const yaml_node_t *n) { return (int)n->start_mark.line + 1; }

int vfail(P &p, int code, int line, const char *fmt, va_list ap)
{
    if (p.err && p.errlen) {
        int k = snprintf(p.err, p.errlen, "%s:%d: ", p.file, line);
        if (k >= 0 && (size_t)k < p.errlen)
            vsnprintf(p.err + k, p.errlen - k, fmt, ap);
    }
    p.rc = code;
    return code;
}

int failf(P &p, int code, const yaml_node_t *n, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
int failf(P &p, int code, const yaml_node_t *n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfail(p, code, n ? line_of(n) : 0, fmt, ap);
    va_end(ap);
    return code;
}

int fail_line(P &p, int code, int line, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
int fail_line(P &p, int code, int line, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfail(p, code, line, fmt, ap);
    va_end(ap);
    return code;
}

/* Text of a scalar, or a short description of another node, for messages. */
void describe(const yaml_node_t *n, char *buf, size_t len)
{
    if (n->type == YAML_SCALAR_NODE)
        snprintf(buf, len, "'%.*s'", (int)std::min<size_t>(n->data.scalar.length, 80),
                 (const char *)n->data.scalar.value);
    else if (n->type == YAML_MAPPING_NODE)
        snprintf(buf, len, "a mapping");
    else if (n->type == YAML_SEQUENCE_NODE)
        snprintf(buf, len, "a list");
    else
        snprintf(buf, len, "nothing");
}

bool is_scalar(const yaml_node_t *n, const char *s)
{
    return n->type == YAML_SCALAR_NODE && n->data.scalar.length == strlen(s) &&
           memcmp(n->data.scalar.value, s, n->data.scalar.length) == 0;
}

int get_number(P &p, const yaml_node_t *n, const char *key, double *out)
{
    char d[100];
    if (n->type == YAML_SCALAR_NODE && n->data.scalar.length > 0 && n->data.scalar.length < 64) {
        char buf[64];
        memcpy(buf, n->data.scalar.value, n->data.scalar.length);
        buf[n->data.scalar.length] = 0;
        char *end;
        errno = 0;
        double v = strtod(buf, &end);
        if (*end == 0 && errno == 0 && std::isfinite(v)) {
            *out = v;
            return 0;
        }
    }
    describe(n, d, sizeof d);
    return failf(p, CD_EPARSE, n, "key '%s': expected a number, got %s", key, d);
}

int get_positive(P &p, const yaml_node_t *n, const char *key, const char *unit, double *out)
{
    double v;
    if (get_number(p, n, key, &v))
        return p.rc;
    // No force, moment or length of a cobot's contact is near 1e4 (N, N*m, m).
    if (!(v > 0) || v > 1e4) {
        char d[100];
        describe(n, d, sizeof d);
        return failf(p, CD_EPARSE, n, "key '%s': expected a positive number (%s) up to 10000, got %s", key, unit, d);
    }
    *out = v;
    return 0;
}

int get_ticks(P &p, const yaml_node_t *n, const char *key, int *out)
{
    double v;
    if (get_number(p, n, key, &v))
        return p.rc;
    if (v < 1 || v > 1e7 || v != std::floor(v)) {
        char d[100];
        describe(n, d, sizeof d);
        return failf(p, CD_EPARSE, n, "key '%s': expected a whole number of ticks >= 1, got %s", key, d);
    }
    *out = (int)v;
    return 0;
}

int expect_map(P &p, const yaml_node_t *n, const char *key)
{
    if (n->type == YAML_MAPPING_NODE)
        return 0;
    char d[100];
    describe(n, d, sizeof d);
    return failf(p, CD_EPARSE, n, "key '%s': expected a mapping, got %s", key, d);
}

/* Iterate a mapping: calls f(key_node, value_node) for each pair. */
template <class F> int each_pair(P &p, yaml_node_t *map, const char *key, F f)
{
    if (expect_map(p, map, key))
        return p.rc;
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *k = yaml_document_get_node(p.doc, pr->key);
        yaml_node_t *v = yaml_document_get_node(p.doc, pr->value);
        if (!k || !v)
            return failf(p, CD_EPARSE, map, "key '%s': malformed mapping", key);
        if (k->type != YAML_SCALAR_NODE)
            return failf(p, CD_EPARSE, k, "key '%s': expected scalar keys, got a %s", key,
                         k->type == YAML_MAPPING_NODE ? "mapping" : "list");
        if (f(k, v))
            return p.rc;
    }
    return 0;
}

/* Fields of a segment threshold block; `have` tracks which were given so a
 * segment override inherits the rest from the defaults. */
struct SegBlock {
    cd_segment_contact_cfg v;
    unsigned have;
    int line_force_on, line_force_off, line_moment_on, line_moment_off;
};

enum {
    H_FON = 1, H_FOFF = 2, H_MON = 4, H_MOFF = 8, H_ONT = 16, H_OFFT = 32, H_MINF = 64, H_MTOL = 128,
    H_DET = 1 << 8, H_CH = 1 << 9, H_CS = 1 << 10, H_AON = 1 << 11, H_AOFF = 1 << 12, H_SETTLE = 1 << 13,
    H_NF = 1 << 14, H_NM = 1 << 15
};

int parse_seg_block(P &p, yaml_node_t *n, const char *prefix, SegBlock *b)
{
    return each_pair(p, n, prefix, [&](yaml_node_t *k, yaml_node_t *v) {
        char key[200];
        snprintf(key, sizeof key, "%s.%.*s", prefix, (int)std::min<size_t>(k->data.scalar.length, 64),
                 (const char *)k->data.scalar.value);
        if (is_scalar(k, "force_on")) {
            b->have |= H_FON;
            b->line_force_on = line_of(v);
            return get_positive(p, v, key, "N", &b->v.force_on);
        } else if (is_scalar(k, "force_off")) {
            b->have |= H_FOFF;
            b->line_force_off = line_of(v);
            return get_positive(p, v, key, "N", &b->v.force_off);
        } else if (is_scalar(k, "moment_on")) {
            b->have |= H_MON;
            b->line_moment_on = line_of(v);
            return get_positive(p, v, key, "N*m", &b->v.moment_on);
        } else if (is_scalar(k, "moment_off")) {
            b->have |= H_MOFF;
            b->line_moment_off = line_of(v);
            return get_positive(p, v, key, "N*m", &b->v.moment_off);
        } else if (is_scalar(k, "on_ticks")) {
            b->have |= H_ONT;
            return get_ticks(p, v, key, &b->v.on_ticks);
        } else if (is_scalar(k, "off_ticks")) {
            b->have |= H_OFFT;
            return get_ticks(p, v, key, &b->v.off_ticks);
        } else if (is_scalar(k, "min_force")) {
            b->have |= H_MINF;
            return get_positive(p, v, key, "N", &b->v.min_force);
        } else if (is_scalar(k, "moment_tol")) {
            b->have |= H_MTOL;
            return get_positive(p, v, key, "N*m", &b->v.moment_tol);
        } else if (is_scalar(k, "detector")) {
            b->have |= H_DET;
            if (is_scalar(v, "debounce"))
                b->v.detector = CD_DETECTOR_DEBOUNCE;
            else if (is_scalar(v, "cusum"))
                b->v.detector = CD_DETECTOR_CUSUM;
            else {
                char d[100];
                describe(v, d, sizeof d);
                return failf(p, CD_EPARSE, v, "key '%s': expected debounce or cusum, got %s", key, d);
            }
            return 0;
        } else if (is_scalar(k, "cusum_h")) {
            b->have |= H_CH;
            return get_positive(p, v, key, "threshold-ticks", &b->v.cusum_h);
        } else if (is_scalar(k, "cusum_step")) {
            b->have |= H_CS;
            return get_positive(p, v, key, "threshold-ticks", &b->v.cusum_step);
        } else if (is_scalar(k, "axis_on")) {
            b->have |= H_AON;
            return get_positive(p, v, key, "N*m", &b->v.axis_on);
        } else if (is_scalar(k, "axis_off")) {
            b->have |= H_AOFF;
            return get_positive(p, v, key, "N*m", &b->v.axis_off);
        } else if (is_scalar(k, "settle_fraction")) {
            b->have |= H_SETTLE;
            if (get_positive(p, v, key, "share", &b->v.settle_fraction))
                return p.rc;
            if (b->v.settle_fraction > 1) {
                char d[100];
                describe(v, d, sizeof d);
                return failf(p, CD_EPARSE, v, "key '%s': expected a share in (0, 1], got %s", key, d);
            }
            return 0;
        } else if (is_scalar(k, "noise_force")) {
            b->have |= H_NF;
            return get_positive(p, v, key, "N", &b->v.noise_force);
        } else if (is_scalar(k, "noise_moment")) {
            b->have |= H_NM;
            return get_positive(p, v, key, "N*m", &b->v.noise_moment);
        }
        return failf(p, CD_EPARSE, k,
                     "key '%s': expected one of force_on, force_off, moment_on, moment_off, on_ticks, "
                     "off_ticks, min_force, moment_tol, detector, cusum_h, cusum_step, axis_on, axis_off, "
                     "settle_fraction, noise_force, noise_moment, got an unknown key",
                     key);
    });
}

void merge(cd_segment_contact_cfg *dst, const SegBlock &b)
{
    if (b.have & H_FON) dst->force_on = b.v.force_on;
    if (b.have & H_FOFF) dst->force_off = b.v.force_off;
    if (b.have & H_MON) dst->moment_on = b.v.moment_on;
    if (b.have & H_MOFF) dst->moment_off = b.v.moment_off;
    if (b.have & H_ONT) dst->on_ticks = b.v.on_ticks;
    if (b.have & H_OFFT) dst->off_ticks = b.v.off_ticks;
    if (b.have & H_MINF) dst->min_force = b.v.min_force;
    if (b.have & H_MTOL) dst->moment_tol = b.v.moment_tol;
    if (b.have & H_DET) dst->detector = b.v.detector;
    if (b.have & H_CH) dst->cusum_h = b.v.cusum_h;
    if (b.have & H_CS) dst->cusum_step = b.v.cusum_step;
    if (b.have & H_AON) dst->axis_on = b.v.axis_on;
    if (b.have & H_AOFF) dst->axis_off = b.v.axis_off;
    if (b.have & H_SETTLE) dst->settle_fraction = b.v.settle_fraction;
    if (b.have & H_NF) dst->noise_force = b.v.noise_force;
    if (b.have & H_NM) dst->noise_moment = b.v.noise_moment;
}

/* Hysteresis needs off <= on; say which segment and where: at the value of
 * the block that gave the off level, else its on level, else the block. */
int check_seg(P &p, const cd_segment_contact_cfg &s, const char *prefix, const SegBlock &b, const yaml_node_t *at)
{
    int base = at ? line_of(at) : 0;
    if (s.force_off > s.force_on)
        return fail_line(p, CD_EPARSE, b.line_force_off ? b.line_force_off : b.line_force_on ? b.line_force_on : base,
                         "key '%s.force_off': expected at most force_on (%g N), got %g N", prefix, s.force_on,
                         s.force_off);
    if (s.moment_off > s.moment_on)
        return fail_line(p, CD_EPARSE,
                         b.line_moment_off ? b.line_moment_off : b.line_moment_on ? b.line_moment_on : base,
                         "key '%s.moment_off': expected at most moment_on (%g N*m), got %g N*m", prefix, s.moment_on,
                         s.moment_off);
    if (s.axis_off > s.axis_on)
        return fail_line(p, CD_EPARSE, base, "key '%s.axis_off': expected at most axis_on (%g N*m), got %g N*m", prefix,
                         s.axis_on, s.axis_off);
    if (s.detector == CD_DETECTOR_CUSUM && !(s.cusum_step < s.cusum_h))
        return fail_line(p, CD_EPARSE, base,
                         "key '%s.cusum_step': expected less than cusum_h (%g) so that one tick cannot detect, got %g",
                         prefix, s.cusum_h, s.cusum_step);
    return 0;
}

} // namespace

extern "C" void cd_contact_config_defaults(cd_contact_config *cfg, int nsegments, int njoints)
{
    *cfg = cd_contact_config();
    cfg->nsegments = nsegments < 0 ? 0 : nsegments > CD_CONTACT_MAX_SEGMENTS ? CD_CONTACT_MAX_SEGMENTS : nsegments;
    cfg->njoints = njoints < 0 ? 0 : njoints;
    for (int s = 0; s < CD_CONTACT_MAX_SEGMENTS; s++) {
        cd_segment_contact_cfg &c = cfg->seg[s];
        c.force_on = 10.0;
        c.force_off = 6.0;
        c.moment_on = 3.0;
        c.moment_off = 2.0;
        c.on_ticks = 4;
        c.off_ticks = 80;
        c.min_force = 3.0;
        c.moment_tol = 0.5;
        c.detector = CD_DETECTOR_DEBOUNCE;
        c.cusum_h = 1.0;
        c.cusum_step = 0.5;
        c.axis_on = 0.3;
        c.axis_off = 0.2;
        c.settle_fraction = 0.9;
        c.noise_force = 1.0;
        c.noise_moment = 0.2;
    }
    cfg->joint_threshold.assign(cfg->njoints, 2.0);
    cfg->graze_chord = 0.002;
    cfg->probe_offset = 0.001;
    cfg->probe_spread = 0.005;
    cfg->ccd_tolerance = 1e-5;
    cfg->engine = CD_CONTACT_ENGINE_AUTO;
}

extern "C" int cd_contact_config_parse(const struct cd_model *m, const char *yaml_path, yaml_document_t *doc,
                                       yaml_node_t *node, cd_contact_config *out, char *err, size_t errlen)
{
    if (!m || !out || (node && !doc))
        return CD_EINVAL;
    P p{yaml_path ? yaml_path : "(config)", doc, err, errlen, 0};
    int nseg = cd_model_segment_count(m), nj = cd_model_joint_count(m);
    if (nseg > CD_CONTACT_MAX_SEGMENTS)
        return failf(p, CD_ERANGE, node, "key 'contact': the model has %d segments, at most %d are supported", nseg,
                     CD_CONTACT_MAX_SEGMENTS);
    cd_contact_config cfg;
    cd_contact_config_defaults(&cfg, nseg, nj);
    if (!node) {
        *out = cfg;
        return 0;
    }
    SegBlock defaults{};
    yaml_node_t *defaults_node = nullptr;
    yaml_node_t *segments_node = nullptr;
    yaml_node_t *joints_node = nullptr;
    /* Null value ("contact:" with nothing under it) means defaults. */
    if (node->type == YAML_SCALAR_NODE && node->data.scalar.length == 0) {
        *out = cfg;
        return 0;
    }
    if (each_pair(p, node, "contact", [&](yaml_node_t *k, yaml_node_t *v) {
            if (is_scalar(k, "defaults")) {
                defaults_node = v;
                return parse_seg_block(p, v, "contact.defaults", &defaults);
            } else if (is_scalar(k, "segments")) {
                segments_node = v;
                return expect_map(p, v, "contact.segments");
            } else if (is_scalar(k, "joints")) {
                joints_node = v;
                return expect_map(p, v, "contact.joints");
            } else if (is_scalar(k, "graze_chord")) {
                return get_positive(p, v, "contact.graze_chord", "m", &cfg.graze_chord);
            } else if (is_scalar(k, "probe_offset")) {
                if (get_number(p, v, "contact.probe_offset", &cfg.probe_offset))
                    return p.rc;
                if (cfg.probe_offset < 0 || cfg.probe_offset > 0.05) {
                    char d[100];
                    describe(v, d, sizeof d);
                    return failf(p, CD_EPARSE, v, "key 'contact.probe_offset': expected 0 (off) to 0.05 m, got %s", d);
                }
                return 0;
            } else if (is_scalar(k, "probe_spread")) {
                return get_positive(p, v, "contact.probe_spread", "m", &cfg.probe_spread);
            } else if (is_scalar(k, "ccd_tolerance")) {
                if (get_positive(p, v, "contact.ccd_tolerance", "m", &cfg.ccd_tolerance))
                    return p.rc;
                if (cfg.ccd_tolerance > 1e-3) {
                    char d[100];
                    describe(v, d, sizeof d);
                    return failf(p, CD_EPARSE, v, "key 'contact.ccd_tolerance': expected at most 0.001 m, got %s", d);
                }
                return 0;
            } else if (is_scalar(k, "engine")) {
                if (is_scalar(v, "auto"))
                    cfg.engine = CD_CONTACT_ENGINE_AUTO;
                else if (is_scalar(v, "closed_form"))
                    cfg.engine = CD_CONTACT_ENGINE_CLOSED_FORM;
                else if (is_scalar(v, "ccd"))
                    cfg.engine = CD_CONTACT_ENGINE_CCD;
                else {
                    char d[100];
                    describe(v, d, sizeof d);
                    return failf(p, CD_EPARSE, v, "key 'contact.engine': expected auto, closed_form or ccd, got %s", d);
                }
                return 0;
            }
            char key[100];
            snprintf(key, sizeof key, "contact.%.*s", (int)std::min<size_t>(k->data.scalar.length, 64),
                     (const char *)k->data.scalar.value);
            return failf(p, CD_EPARSE, k,
                         "key '%s': expected one of defaults, segments, joints, graze_chord, probe_offset, "
                         "probe_spread, ccd_tolerance, engine, got an unknown key",
                         key);
        }))
        return p.rc;

    for (int s = 0; s < CD_CONTACT_MAX_SEGMENTS; s++)
        merge(&cfg.seg[s], defaults);
    if (check_seg(p, cfg.seg[0], "contact.defaults", defaults, defaults_node))
        return p.rc;

    if (segments_node &&
        each_pair(p, segments_node, "contact.segments", [&](yaml_node_t *k, yaml_node_t *v) {
            char name[CD_NAME_MAX + 1];
            snprintf(name, sizeof name, "%.*s", (int)std::min<size_t>(k->data.scalar.length, CD_NAME_MAX),
                     (const char *)k->data.scalar.value);
            int idx = -1;
            for (int s = 0; s < nseg; s++)
                if (strcmp(cd_model_segment_name(m, s), name) == 0)
                    idx = s;
            if (idx < 0) {
                char names[400] = "";
                for (int s = 0; s < nseg; s++) {
                    size_t l = strlen(names);
                    snprintf(names + l, sizeof names - l, "%s%s", s ? ", " : "", cd_model_segment_name(m, s));
                }
                return failf(p, CD_EPARSE, k, "key 'contact.segments.%s': expected a segment name (%s), got '%s'",
                             name, names, name);
            }
            char prefix[120];
            snprintf(prefix, sizeof prefix, "contact.segments.%s", name);
            SegBlock b{};
            if (parse_seg_block(p, v, prefix, &b))
                return p.rc;
            merge(&cfg.seg[idx], b);
            return check_seg(p, cfg.seg[idx], prefix, b, v);
        }))
        return p.rc;

    if (joints_node) {
        /* `default` first, so named joints override it wherever they appear. */
        if (each_pair(p, joints_node, "contact.joints", [&](yaml_node_t *k, yaml_node_t *v) {
                if (!is_scalar(k, "default"))
                    return 0;
                double t;
                if (get_positive(p, v, "contact.joints.default", "N*m or N", &t))
                    return p.rc;
                for (double &x : cfg.joint_threshold)
                    x = t;
                return 0;
            }))
            return p.rc;
        if (each_pair(p, joints_node, "contact.joints", [&](yaml_node_t *k, yaml_node_t *v) {
                if (is_scalar(k, "default"))
                    return 0;
                char name[CD_NAME_MAX + 1], key[120];
                snprintf(name, sizeof name, "%.*s", (int)std::min<size_t>(k->data.scalar.length, CD_NAME_MAX),
                         (const char *)k->data.scalar.value);
                snprintf(key, sizeof key, "contact.joints.%s", name);
                int idx = -1;
                for (int j = 0; j < nj; j++)
                    if (strcmp(cd_model_joint_name(m, j), name) == 0)
                        idx = j;
                if (idx < 0)
                    return failf(p, CD_EPARSE, k, "key '%s': expected 'default' or an actuated joint of model.joints, "
                                 "got '%s'", key, name);
                return get_positive(p, v, key, "N*m or N", &cfg.joint_threshold[idx]);
            }))
            return p.rc;
    }
    *out = cfg;
    return 0;
}
