/*
 * core/contact_config.h - the `contact:` section of the YAML configuration:
 * detection thresholds per segment, joint-residual thresholds, and the
 * localization tolerances.
 *
 *   contact:
 *     defaults:              # every key optional; applies to all segments
 *       force_on: 10.0       # N: |f| above it (for on_ticks ticks) detects
 *       force_off: 6.0       # N: |f| below it (and the moment below moment_off,
 *                            #    for off_ticks ticks) releases
 *       moment_on: 3.0       # N·m: |m| about the segment's sensor origin
 *       moment_off: 2.0      # N·m
 *       on_ticks: 4          # consecutive ticks above to detect (>= 1)
 *       off_ticks: 80        # consecutive ticks below to release (>= 1)
 *       min_force: 3.0       # N: below it no line of action is computed
 *       moment_tol: 0.5      # N·m: |m·f/|f|| above it ⇒ not a pure force
 *       detector: debounce   # debounce (on_ticks ticks above a level) | cusum:
 *                            #   g = max(0, g + min(x, 1 + cusum_step) − 1),
 *                            #   x = max(|f|/force_on, |m|/moment_on); detect at
 *                            #   g >= cusum_h (one tick adds at most cusum_step)
 *       cusum_h: 1.0         # threshold-ticks of accumulated excess
 *       cusum_step: 0.5      # largest excess one tick may add (< cusum_h: a
 *                            #   single tick never detects)
 *       axis_on: 0.3         # N·m: a 1-axis sensor's axis moment above it is
 *       axis_off: 0.2        #   significant (attribution, core/isolation.hpp);
 *                            #   above axis_off while its segment is active
 *       settle_fraction: 0.9 # the identification estimate takes over when its
 *                            #   |f| (|m| without force) reaches this share of the
 *                            #   detection estimate's
 *       noise_force: 1.0     # N: free-motion level (noise + model error) of the
 *       noise_moment: 0.2    #   identification wrench, for the joint check
 *     segments:              # per-segment overrides, by segment (sensor) name
 *       base_ft: {force_on: 20.0, force_off: 12.0}
 *     joints:                # joint-residual levels (noise + model error in free
 *                            # motion), N·m (N for prismatic): significance and the
 *                            # joint check's tolerance
 *       default: 2.0
 *       panda_joint7: 1.0
 *     graze_chord: 0.002     # m: chord below it ⇒ GRAZING
 *     probe_offset: 0.001    # m: the line is also shifted sideways by this much
 *                            #    (4 ways); 0 turns the probe off
 *     probe_spread: 0.005    # m: a shifted entry moving more (or missing) ⇒ GRAZING
 *     ccd_tolerance: 1.0e-5  # m: libccd bisection bracket
 *     engine: auto           # auto | closed_form | ccd (auto: closed form for
 *                            # primitives, libccd for meshes)
 *
 * The whole section is optional; missing keys take the defaults above.
 * Unknown keys, wrong types, unknown segment or joint names, and
 * inconsistent values (off above on, non-positive values) are errors:
 * "FILE:LINE: key 'contact.x.y': expected ..., got ...".
 */
#ifndef CONTACTD_CORE_CONTACT_CONFIG_H
#define CONTACTD_CORE_CONTACT_CONFIG_H

#include <stddef.h>
#include <yaml.h>

#include <vector>

#include "core/contact.h"

#ifdef __cplusplus
extern "C" {
#endif

struct cd_model;

#define CD_CONTACT_ENGINE_AUTO        0
#define CD_CONTACT_ENGINE_CLOSED_FORM 1
#define CD_CONTACT_ENGINE_CCD         2

typedef struct {
    double force_on, force_off;   /* N */
    double moment_on, moment_off; /* N·m, about the segment's sensor origin */
    int on_ticks, off_ticks;      /* debounce, ticks (>= 1) */
    double min_force;             /* N */
    double moment_tol;            /* N·m */
    int detector;                 /* CD_DETECTOR_* */
    double cusum_h, cusum_step;   /* threshold-ticks */
    double axis_on, axis_off;     /* N·m, 1-axis sensors' significance */
    double settle_fraction;       /* (0, 1] */
    double noise_force;           /* N */
    double noise_moment;          /* N·m */
} cd_segment_contact_cfg;

typedef struct {
    int nsegments;                                     /* = cd_model_segment_count */
    cd_segment_contact_cfg seg[CD_CONTACT_MAX_SEGMENTS]; /* by segment index, defaults applied */
    int njoints;                                       /* = cd_model_joint_count */
    std::vector<double> joint_threshold;               /* by joint index (njoints) */
    double graze_chord;                                /* m */
    double probe_offset;                               /* m, 0 = no probe */
    double probe_spread;                               /* m */
    double ccd_tolerance;                              /* m */
    int engine;                                        /* CD_CONTACT_ENGINE_* */
} cd_contact_config;

/* The built-in values (the comment above), for nsegments segments (clamped
 * to CD_CONTACT_MAX_SEGMENTS) and njoints joints. Load time (allocates). */
void cd_contact_config_defaults(cd_contact_config *cfg, int nsegments, int njoints);

/*
 * Parse the `contact:` mapping `node` of the loaded document `doc` (node may
 * be NULL: no section, defaults only) for model m, whose segments and joints
 * name the keys of `segments:` and `joints:`. yaml_path names the file in
 * messages. On success fills *out and returns 0. On error returns
 * CD_EPARSE (or CD_ERANGE for too many segments, CD_EINVAL for NULL
 * arguments) and writes "FILE:LINE: key 'contact...': expected ..., got ..."
 * into err (errlen bytes; err may be NULL when errlen is 0).
 * Load time only (allocates nothing itself, not real-time).
 */
int cd_contact_config_parse(const struct cd_model *m, const char *yaml_path, yaml_document_t *doc,
                            yaml_node_t *node, cd_contact_config *out, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
