/*
 * core/contact.h - contacts found by isolation, detection and localization,
 * as plain C structs (part of cd_output, see contactd_core.h).
 *
 * Frames and units: the base frame (URDF root link), SI units. A segment is
 * the set of links distal to one sensor and not distal to a deeper sensor;
 * segment s is sensor s (cd_model_segment_name).
 *
 * What each contact means (docs/design.md):
 *  - wrench: the external wrench on the segment, [f; m about the base
 *    origin]: the segment's sensor residual minus those of the sensors
 *    directly below it, all mapped to the base frame.
 *  - Detection (CD_CONTACT_ACTIVE) on the detection residuals (the fast
 *    bandwidth, observer.detect_gain): force and moment thresholds, a CUSUM
 *    of the excess over them (or a fixed debounce) to detect, hysteresis and
 *    off_ticks to release; detection and release are events. Localization
 *    and the joint check run on the identification residuals once they have
 *    settled (|f| within settle_fraction of the detection estimate's, or as
 *    long after detection as a step takes to get there);
 *    before that the contact carries the detection estimate's wrench and
 *    point, flagged SETTLING.
 *  - 1-axis sensors (core/isolation.hpp): a region's wrench is attributed
 *    to the deepest 1-axis segment whose axis moment is significant
 *    (ATTRIBUTED); a segment that knows only its axis moment is detected on
 *    it and not localized (PARTIAL_WRENCH).
 *  - Localization assumes one pure force with no adhesion: the line of action
 *    x = (f × m)/|f|², l(α) = x + α f/|f| is intersected with the segment's
 *    collision shapes at the current pose, and the entry with the smallest α
 *    is the point, since a pushing force points into the surface where its
 *    line enters. The cases and their answers:
 *      pushing force          point = first entry            LOCALIZED
 *      pulling (adhesive)     the same line: point = first   LOCALIZED; the
 *                             entry, on the far side;        pulling point is
 *                             exit_point = last exit, where  exit_point
 *                             a pulling force would act
 *      oblique / tangential   first entry; a nearly tangent  LOCALIZED|GRAZING
 *                             line crosses a short chord,    when chord <
 *                             or runs along the surface: the graze_chord or
 *                             point then moves far (or the   spread >
 *                             line misses) when the line is  probe_spread
 *                             shifted by probe_offset; if
 *                             the line enters another shape
 *                             cleanly first, that entry is
 *                             the answer (the wrench alone
 *                             cannot tell them apart)
 *      line misses geometry   no point (not snapped)         LINE_MISSES
 *      m·f̂ beyond tolerance   no point: no single pure       NOT_PURE_FORCE
 *                             force explains the wrench
 *      |f| below min_force    no point (pure moment, or too  NO_FORCE
 *                             weak for a line)
 *      segment inactive       no localization in the step    (flags 0)
 */
#ifndef CONTACTD_CORE_CONTACT_H
#define CONTACTD_CORE_CONTACT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CD_CONTACT_MAX_SEGMENTS 8   /* = CD_MAX_SEGMENTS */
#define CD_CONTACT_MAX_EVENTS   16  /* events reported per step (2 per segment) */

/* cd_contact.flags */
#define CD_CONTACT_ACTIVE          (1u << 0) /* detected (hysteresis state on) */
#define CD_CONTACT_LOCALIZED       (1u << 1) /* point, link, alpha are valid */
#define CD_CONTACT_NOT_PURE_FORCE  (1u << 2) /* |m·f̂| > moment_tol: no point */
#define CD_CONTACT_NO_FORCE        (1u << 3) /* |f| < min_force: no line of action */
#define CD_CONTACT_LINE_MISSES     (1u << 4) /* the line misses every shape of the segment */
#define CD_CONTACT_GRAZING         (1u << 5) /* chord inside the geometry < graze_chord, or
                                                spread > probe_spread: the point is
                                                ill-conditioned (nearly tangent line) */
#define CD_CONTACT_JOINT_CHECKED   (1u << 6) /* the joint-residual check was made */
#define CD_CONTACT_JOINT_MISMATCH  (1u << 7) /* ... and disagrees with the chosen link */
#define CD_CONTACT_NO_GEOMETRY     (1u << 8) /* the segment has no collision shapes */
#define CD_CONTACT_PARTIAL_WRENCH  (1u << 9) /* only the segment's 1-axis torque is known
                                                (axis_moment): no wrench, no localization */
#define CD_CONTACT_SETTLING        (1u << 10) /* wrench and point from the detection
                                                estimate: the identification estimate has
                                                not settled yet (no joint check) */
#define CD_CONTACT_ATTRIBUTED      (1u << 11) /* the wrench is the region's (a 6-axis sensor
                                                minus the 6-axis sensors below it through
                                                1-axis ones), attributed to this segment by
                                                the 1-axis torques (core/isolation.hpp) */

typedef struct {
    int segment;              /* segment index (= sensor index) */
    uint32_t flags;           /* CD_CONTACT_* */
    double wrench[6];         /* segment external wrench, base frame, [f; m about base origin] */
    double force_norm;        /* |f|, N */
    double moment_sensor_norm;/* |m| about the segment's sensor origin, N·m (detection) */
    double moment_along_force;/* m·f/|f|, N·m (the pure-force test) */
    /* Localization (valid with CD_CONTACT_LOCALIZED): */
    int link;                 /* link index (cd_model_link_name), -1 if none */
    double point[3];          /* contact point, base frame, m */
    double point_link[3];     /* the same point in the link frame, m */
    double alpha;             /* line parameter of the point, m */
    double chord;             /* length of the line inside the geometry from the entry, m */
    /* Largest move of the entry point when the line is shifted sideways by
     * probe_offset (four ways), m: an uncertainty of the point for a line
     * known to that accuracy. INFINITY when a shifted line misses; -1 when
     * not computed (probe off, or over 64 candidate shapes). */
    double spread;
    int exit_link;            /* link where the line leaves the geometry last, -1 if none */
    double exit_point[3];     /* that point, base frame: the contact if the force pulls */
    double force[3];          /* the contact force, base frame, N (= wrench f) */
    /* Moment the point force leaves unexplained, base frame, N·m: m − p×f
     * when localized ((m·f̂) f̂ by construction), the whole moment about the
     * base origin otherwise. */
    double moment_unexplained[3];
    /* Joint-residual check (with CD_CONTACT_JOINT_CHECKED, core/contact_check.hpp):
     * the joint torques the located contacts predict, J(point)ᵀ f, against
     * the joint residuals. last_joint: the last joint whose residual the
     * contacts leave unexplained beyond its tolerance (-1: none, the check
     * passes); expected_joint: the last joint this contact loads beyond its
     * tolerance; check_ratio: the largest |unexplained| / tolerance over the
     * joints (> 1 ⇒ CD_CONTACT_JOINT_MISMATCH). */
    int last_joint;
    int expected_joint;
    double check_ratio;
    uint64_t since_tick;      /* tick of the detection event (valid while ACTIVE) */
    /* Detection: the segment's wrench at the detection bandwidth (base frame,
     * moment about the base origin), and the detector's input this tick,
     * max(|f|/force_on, |m|/moment_on) (|axis_moment|/moment_on for a
     * PARTIAL_WRENCH segment). */
    double wrench_detect[6];
    double detect_level;
    /* 1-axis sensor segments: the exact axis moment of the external forces
     * distal to the sensor, net of the 6-axis sensors below it, N·m
     * (identification bandwidth); 0 for 6-axis segments. */
    double axis_moment;
    double axis_moment_detect;  /* the same at the detection bandwidth (attribution) */
} cd_contact;

/* Detectors (contact.*.detector, core/detect.hpp). */
#define CD_DETECTOR_DEBOUNCE 0
#define CD_DETECTOR_CUSUM    1

#define CD_CONTACT_EVENT_DETECT  1
#define CD_CONTACT_EVENT_RELEASE 2

typedef struct {
    uint64_t tick;            /* step counter value when it happened */
    int segment;
    int kind;                 /* CD_CONTACT_EVENT_* */
    double force_norm;        /* |f| at that tick, N */
    double moment_sensor_norm;/* |m| about the sensor origin at that tick, N·m */
} cd_contact_event;

typedef struct {
    uint64_t tick;            /* step counter: 1 on the first step after reset */
    int nsegments;
    int nactive;              /* segments with CD_CONTACT_ACTIVE */
    cd_contact contact[CD_CONTACT_MAX_SEGMENTS]; /* index = segment */
    int nevents;              /* events of this step */
    cd_contact_event event[CD_CONTACT_MAX_EVENTS];
    /* bit j: |r_joint[j]| > the joint's threshold, for the first 64 joints (a
     * summary: cd_output.r_joint holds every joint's residual). */
    uint64_t joint_significant;
} cd_contacts;

#ifdef __cplusplus
}
#endif
#endif
