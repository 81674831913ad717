/*
 * core/contactd_core.h - public C API of the contactd core: robot model,
 * O(n̄) dynamics and the extended momentum observer.
 *
 * Two objects:
 *  - cd_model: loaded once from the YAML configuration (sections `model:`,
 *    `observer:`, `contact:`) and the URDF it names; immutable afterwards, so
 *    it may be shared by any number of threads.
 *  - cd_ws: a workspace for one observer instance, allocated at load time
 *    (cd_ws_new). cd_step() uses nothing else: it allocates no heap memory,
 *    takes no lock, prints nothing and never blocks.
 *
 * Conventions (docs/design.md): twists [linear; angular], wrenches
 * [force; moment about the frame's origin], SI units (m, kg, s, N, N·m, rad).
 * The base frame is the URDF root link's frame (the rig mount, fixed in the
 * world). Rotations are 3x3 row-major arrays of 9 doubles.
 *
 * Generalized coordinates: the n real joints in the order of `model.joints`,
 * followed by every sensor's virtual joint (6 coordinates for a 6-axis F/T
 * sensor, 1 for a 1-axis torque sensor) in the order of `model.sensors`.
 *
 * Sensor wrench conventions: a sensor's virtual-joint force τ_s is the wrench
 * that the proximal body P exerts on the distal subtree D through the sensor,
 * in the sensor (joint) frame. A physical F/T sensor usually reports the
 * wrench the tool side applies to the sensor (= −τ_s, config `reports:
 * tool_on_sensor`), in its own device frame (config `rotation_rpy:`, the
 * device frame in the sensor-joint frame). cd_step converts.
 *
 * Every function returning int returns 0 on success or one of the negative
 * CD_E* codes below.
 */
#ifndef CONTACTD_CORE_H
#define CONTACTD_CORE_H

#include <stddef.h>
#include "core/shapes.h"
#include "core/contact.h"
#include "common/limits.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The number of joints has no bound: the model takes it at load, the
 * workspace is sized by it then, and the joint arrays of cd_input and
 * cd_output are the caller's (n doubles each). Sensors are bounded: the
 * contact step keeps its segments in fixed arrays and bit masks. */
#define CD_MAX_SENSORS  8             /* F/T or torque sensors (virtual joints) */
#define CD_MAX_LINKS    1024          /* links, root included (no array is sized by it) */
#define CD_MAX_SEGMENTS CD_MAX_SENSORS /* one segment per sensor */
/* CD_NAME_MAX (common/limits.h): names of that length or longer are rejected. */

/* Error codes (negative), below -4095: outside the range of negated errno
 * values (-4095..-1, as Linux returns them), so a code cannot be mistaken for
 * one or printed with strerror; cd_strerror names it. */
#define CD_EINVAL  (-5001)  /* bad argument: NULL pointer, index out of range, bad dt */
#define CD_ENOENT  (-5002)  /* a file (YAML, URDF, mesh) cannot be opened */
#define CD_EPARSE  (-5003)  /* YAML syntax error, unknown/missing key, wrong value type */
#define CD_EMODEL  (-5004)  /* URDF invalid or inconsistent with the config: unknown
                               joint/link, sensor joint not fixed, movable joint neither
                               actuated nor locked, non-positive mass, non-physical
                               inertia, kinematic loop, unsupported joint type */
#define CD_ERANGE  (-5005)  /* a fixed maximum (CD_MAX_*) exceeded */
#define CD_ENOMEM  (-5006)  /* allocation failed (load time only) */
#define CD_ENUM    (-5007)  /* non-finite input or result in cd_step (input NaN/Inf) */

/* Sensor kinds (the value is the number of virtual coordinates). */
typedef enum {
    CD_SENSOR_TORQUE1 = 1, /* 1-axis torque sensor about `axis` (sensor frame) */
    CD_SENSOR_FT6 = 6      /* 6-axis force/torque sensor */
} cd_sensor_kind;

/* Observer modes. */
typedef enum {
    CD_MODE_EXTENDED = 0,  /* momentum observer on all n̄ coordinates (default) */
    CD_MODE_CLASSICAL = 1, /* joint-level momentum observer only; sensor residuals 0 */
    CD_MODE_BASELINE = 2   /* classical joint observer, plus the acceleration-based
                              sensor estimate: q̈̂ = M⁻¹(τ − Cq̇ − g + r) fed to
                              Newton–Euler to predict each sensor's wrench; the
                              sensor residual is prediction − measurement */
} cd_mode;

/* Discretizations of the observer update (observer.discretization). */
typedef enum {
    CD_DISCRETE_ZOH = 0,       /* the joint torques are held from their tick to the next
                                  (zero-order-held actuation): exact for held inputs;
                                  see core/observer.cpp (default) */
    CD_DISCRETE_TRAPEZOID = 1  /* every input a sample of a smooth signal: trapezoidal
                                  rule, the Tustin filter (second order in Δt) */
} cd_discretization;

typedef struct cd_model cd_model;
typedef struct cd_ws cd_ws;

/* ---- loading ------------------------------------------------------------ */

/*
 * Load the model and observer configuration.
 * yaml_path: the configuration file; its `model.urdf` is resolved relative to
 *   the YAML file's directory unless absolute.
 * out: receives the model on success (NULL on failure).
 * err, errlen: on failure, a NUL-terminated message "FILE:LINE: ..." naming the
 *   offending key or URDF element (err may be NULL if errlen is 0).
 * Returns 0 or CD_EINVAL, CD_ENOENT, CD_EPARSE, CD_EMODEL, CD_ERANGE, CD_ENOMEM.
 * Not real-time (allocates, reads files).
 */
int cd_model_load(const char *yaml_path, cd_model **out, char *err, size_t errlen);

/* Free a model (NULL is ignored). Free its workspaces first. */
void cd_model_free(cd_model *m);

/* ---- model accessors (all O(1), valid indices assumed checked: an index
 * out of range returns -1 / NULL / NaN) ------------------------------------ */

int cd_model_joint_count(const cd_model *m);            /* n */
const char *cd_model_joint_name(const cd_model *m, int j);
int cd_model_coord_count(const cd_model *m);            /* n̄ = n + Σ sensor dof */

int cd_model_locked_count(const cd_model *m);
const char *cd_model_locked_name(const cd_model *m, int i);
double cd_model_locked_value(const cd_model *m, int i); /* rad or m */

int cd_model_sensor_count(const cd_model *m);
const char *cd_model_sensor_name(const cd_model *m, int s);
const char *cd_model_sensor_joint(const cd_model *m, int s); /* URDF fixed joint */
int cd_model_sensor_kind(const cd_model *m, int s);     /* cd_sensor_kind */
int cd_model_sensor_dof(const cd_model *m, int s);      /* 6 or 1 */
int cd_model_sensor_coord(const cd_model *m, int s);    /* first coordinate index in n̄ */
int cd_model_sensor_parent(const cd_model *m, int s);   /* nearest proximal sensor or -1 */
int cd_model_sensor_link(const cd_model *m, int s);     /* the sensor joint's child link */
/* 1-axis sensors: the unit sensing axis in the sensor frame; 6-axis: zeros. */
int cd_model_sensor_axis(const cd_model *m, int s, double axis[3]);

int cd_model_link_count(const cd_model *m);             /* URDF links incl. root */
const char *cd_model_link_name(const cd_model *m, int l);
int cd_model_link_index(const cd_model *m, const char *name); /* -1 if unknown */
int cd_model_link_parent(const cd_model *m, int l);     /* -1 for the root */
double cd_model_link_mass(const cd_model *m, int l);    /* kg (root: its URDF mass) */
/* Segment of a link: the nearest sensor proximal to it (the sensor index);
 * -1 for links proximal to every sensor (e.g. the fixed mount). */
int cd_model_link_segment(const cd_model *m, int l);

int cd_model_segment_count(const cd_model *m);          /* = sensor count */
const char *cd_model_segment_name(const cd_model *m, int seg); /* = sensor name */
double cd_model_segment_mass(const cd_model *m, int seg); /* kg of the segment's links */

/* Total mass of the moving/weighing system: all links except the world-fixed
 * root link, kg. */
double cd_model_total_mass(const cd_model *m);
void cd_model_gravity_vector(const cd_model *m, double g[3]); /* base frame */

double cd_model_rate_hz(const cd_model *m);             /* observer.rate_hz */
int cd_model_mode(const cd_model *m);                   /* observer.mode */
/* Observer gain of coordinate c (0 <= c < n̄), 1/s: the identification
 * residuals (r_joint, r_sensor, localization). */
double cd_model_gain(const cd_model *m, int c);
/* Gain of coordinate c's detection residual (observer.detect_gain; equal to
 * cd_model_gain when not configured), 1/s. */
double cd_model_detect_gain(const cd_model *m, int c);
int cd_model_discretization(const cd_model *m);         /* cd_discretization */
/* observer.velocity_filter as the biquad the detection path applies:
 * y = b0 x + b1 x' + b2 x'' − a1 y' − a2 y'' (b = {1, 0, 0}, a = {0, 0}
 * without one). Returns 0 or CD_EINVAL. */
int cd_model_velocity_filter(const cd_model *m, double b[3], double a[2]);

/* The link's own inertial: mass (returned, kg), centre of mass com[3] and
 * rotational inertia about it I[9] (row-major), link frame. A link without
 * one gives 0 and zeros. NaN for an index out of range. */
double cd_model_link_inertial(const cd_model *m, int l, double com[3], double I[9]);
/* 1 when the link was added by the configuration (model.mount, model.attach,
 * a sensor's body), 0 when it comes from the URDF, -1 out of range. */
int cd_model_link_from_config(const cd_model *m, int l);

/* Collision shapes (all links); *count receives the number. */
const cd_shape *cd_model_shapes(const cd_model *m, int *count);
/* Shape i: the mesh file it was read from ("" for a primitive), and where
 * it was declared ("FILE:LINE"); NULL out of range. */
const char *cd_model_shape_file(const cd_model *m, int i);
const char *cd_model_shape_declared(const cd_model *m, int i);

/* What the load ignored or assumed: warnings (something the model may get
 * wrong: an unknown element, a mimic joint not enforced, friction not
 * modelled, a joint that moves no mass; `--strict` refuses them) and notes
 * (standard URDF elements contactd does not use). Each is one line
 * "FILE:LINE: warning: ..." / "FILE:LINE: note: ...". NULL out of range. */
int cd_model_warning_count(const cd_model *m);
const char *cd_model_warning(const cd_model *m, int i);
int cd_model_note_count(const cd_model *m);
const char *cd_model_note(const cd_model *m, int i);

/* ---- workspace and real-time step -------------------------------------- */

/* Allocate a workspace for m (not real-time). NULL on allocation failure.
 * The observer starts in the model's configured mode, uninitialised. */
cd_ws *cd_ws_new(const cd_model *m);
void cd_ws_free(cd_ws *ws);

/* Forget the observer state; the next cd_step re-initialises p̄(0). RT-safe. */
void cd_observer_reset(cd_ws *ws);

/* Select the observer mode (cd_mode) and reset the observer. RT-safe.
 * Returns 0 or CD_EINVAL for an unknown mode. */
int cd_ws_set_mode(cd_ws *ws, int mode);
int cd_ws_mode(const cd_ws *ws);

/* Select the discretization (cd_discretization) for this workspace and reset
 * the observer; the model's observer.discretization until then. RT-safe.
 * Returns 0 or CD_EINVAL. */
int cd_ws_set_discretization(cd_ws *ws, int discretization);

/* Give every coordinate's detection residual gain K (1/s, > 0) in this
 * workspace instead of the model's observer.detect_gain, and reset the
 * observer (tuning tools try several). Not real-time (computes exp).
 * Returns 0 or CD_EINVAL. */
int cd_ws_set_detect_gain(cd_ws *ws, double K);

/* One step's inputs. The joint arrays are the caller's, n doubles each
 * (cd_model_joint_count), in model.joints order; cd_io_new gives storage
 * for callers that keep none. */
typedef struct {
    double *q;                 /* joint positions, rad or m */
    double *qd;                /* joint velocities */
    double *tau;               /* measured joint torques (motor side of the link) */
    /* As the device reports it: [f; m] in the device frame, in the device's own
     * sign convention; core applies the sensor's `reports:` convention and
     * mounting rotation from the config. A 1-axis sensor reports its single
     * torque in wrench[s][0] (the rest is ignored). */
    double wrench[CD_MAX_SENSORS][6];
    double dt;                 /* time since the previous step, s (> 0) */
} cd_input;

/* One step's outputs. r_joint and r_joint_detect are the caller's arrays of
 * n doubles (cd_step writes them); the rest is held here. */
typedef struct {
    double *r_joint;                       /* [n] joint residuals ≈ filtered τ_ext, N·m or N */
    /* External wrench on the subtree distal to the sensor, sensor frame,
     * [f; m about sensor origin]. 1-axis sensors: only the moment along the
     * sensing axis is observable; it is returned as [0,0,0, r·axis]. */
    double r_sensor[CD_MAX_SENSORS][6];
    double r_sensor_base[CD_MAX_SENSORS][6]; /* same, base frame, moment about base origin */
    double sensor_R[CD_MAX_SENSORS][9], sensor_p[CD_MAX_SENSORS][3]; /* pose in base */
    /* Detection residuals: the same estimates through the detection gains
     * (observer.detect_gain), faster and noisier; what contact detection
     * runs on. Equal to r_joint / r_sensor_base without detect_gain. */
    double *r_joint_detect;                /* [n] */
    double r_sensor_base_detect[CD_MAX_SENSORS][6]; /* base frame, moment about the base origin */
    /* Isolation, detection and localization of this step (core/contact.h):
     * one entry per segment, events with tick stamps. */
    cd_contacts contacts;
} cd_output;

/* Storage for one step's inputs and outputs sized for m: in.q, in.qd,
 * in.tau, out.r_joint and out.r_joint_detect point into the same block (n
 * doubles each); everything is zero, in.dt 1/observer.rate_hz. NULL on
 * allocation failure. Not real-time (allocates); free with cd_io_free. */
typedef struct {
    cd_input in;
    cd_output out;
} cd_io;
cd_io *cd_io_new(const cd_model *m);
void cd_io_free(cd_io *io);

/*
 * One observer step: forward kinematics, p̄ and n̄ in one forward and one
 * backward pass, the discrete observer update (core/observer.cpp: exact for
 * zero-order-held joint torques, or the trapezoidal rule) at two bandwidths
 * (identification and detection), residuals mapped to the base frame, then
 * the contact step (segment wrenches, detection, localization, joint check).
 * The first call after cd_ws_new/cd_observer_reset/cd_ws_set_mode records
 * p̄(0) and returns zero momentum residuals (the baseline mode's sensor
 * estimate is not a filter state: it is returned from the first call on).
 * Real-time safe: no heap, no locks, no printing, bounded time.
 * Returns 0; CD_EINVAL (NULL argument, dt <= 0 or not finite: state unchanged);
 * CD_ENUM (non-finite input: state unchanged, output zeroed: its joint
 * arrays and every value held in it).
 */
int cd_step(const cd_model *m, cd_ws *ws, const cd_input *in, cd_output *out);

/*
 * Localize one wrench on one segment at configuration q, as the step does
 * for an active segment (core/contact.h lists the answers), without the
 * detection thresholds and the joint check. wrench: [f; m about the base
 * origin], base frame. Uses ws as scratch (its kinematics), not its observer
 * or detection state. Returns 0 (see out->flags), or CD_EINVAL (NULL
 * argument, segment out of range), CD_ENUM (non-finite q or wrench).
 * Not real-time (it runs the forward kinematics; allocation-free though).
 */
int cd_localize(const cd_model *m, cd_ws *ws, const double *q, int segment, const double wrench[6],
                cd_contact *out);

/*
 * Change segment `segment`'s detection thresholds for this workspace (the
 * `contact:` configuration's until then): force in N, moments in N·m about
 * the segment's sensor origin; each finite with on > off >= 0. The detection
 * state (active or not, counters) is kept; the new levels apply from the next
 * cd_step. Call from the thread that runs cd_step (plain stores, RT-safe).
 * Returns 0, or CD_EINVAL (NULL ws, segment out of range, bad values: nothing
 * changed). cd_ws_contact_thresholds reads them back into t[4] in the same
 * order.
 */
int cd_ws_set_contact_thresholds(cd_ws *ws, int segment, double force_on, double force_off, double moment_on,
                                 double moment_off);
int cd_ws_contact_thresholds(const cd_ws *ws, int segment, double t[4]);

/* Segment seg's configured detector (contact: section, core/contact_config.h):
 * *detector CD_DETECTOR_DEBOUNCE or CD_DETECTOR_CUSUM, *on_ticks, *cusum_h,
 * *cusum_step (any pointer may be NULL). Returns 0 or CD_EINVAL. */
int cd_model_segment_detector(const cd_model *m, int seg, int *detector, int *on_ticks, double *cusum_h,
                              double *cusum_step);

/* ---- payloads ------------------------------------------------------------
 *
 * A payload is a rigid body held by the robot (a grasped part, a tool
 * changed at run time): mass, centre of mass and rotational inertia about
 * the centre of mass, in the frame of the link it is attached to. It enters
 * the dynamics exactly as a link's own inertial does (added to the inertia
 * of the tree node the link hangs on), so every coordinate's p̄ and n̄ carry
 * it: the F/T sensors proximal to it expect its weight and its inertial
 * wrench, and only unexpected forces remain as residuals.
 *
 * The model holds the configuration's presets (`payloads.presets`), the link
 * a payload goes on by default (`payloads.link`, else the last link of the
 * tool segment), the limits every payload must keep (`payloads.max_mass`,
 * `payloads.max_com_radius`) and the preset active at start-up
 * (`payloads.active`). A workspace holds the payload in use: cd_ws_new
 * starts it with the start-up preset; cd_ws_apply_payload changes it
 * between two steps.
 *
 * The change is made in two parts so the real-time thread does no work
 * beyond the swap: cd_payload_prepare (any thread, not real-time) validates
 * the payload and computes the node inertia it gives; cd_ws_apply_payload
 * (the thread that runs cd_step, real-time safe) swaps that inertia in and
 * re-bases the observer so that no residual jumps at the change
 * (core/observer.cpp derives it).
 */
typedef struct {
    char name[CD_NAME_MAX];  /* preset name or the caller's label ("" allowed) */
    int link;                /* link it is attached to (cd_model_link_index) */
    double mass;             /* kg (> 0; 0 only for "no payload") */
    double com[3];           /* centre of mass, link frame, m */
    double inertia[6];       /* about the centre of mass, link axes, kg m^2:
                                ixx, ixy, ixz, iyy, iyz, izz (zeros: a point mass) */
} cd_payload;

/* A validated payload with the node inertia it gives (cd_payload_prepare).
 * Plain data: copy it through a ring to the real-time thread. The fields
 * after `payload` are the core's; do not fill them by hand. */
typedef struct {
    cd_payload payload;      /* mass 0: no payload */
    const cd_model *model;   /* the model it was prepared for */
    int node;                /* tree node that carries it (-1: none) */
    double node_inertia[13]; /* that node's inertia with it: m, m·c[3], I_O[9] */
} cd_payload_prepared;

int cd_model_payload_count(const cd_model *m);          /* presets */
/* Preset i into *out (0 or CD_EINVAL out of range). */
int cd_model_payload_preset(const cd_model *m, int i, cd_payload *out);
/* Index of the preset named `name`, -1 if none. */
int cd_model_payload_find(const cd_model *m, const char *name);
/* Index of the preset active at start-up, -1 for none. */
int cd_model_payload_startup(const cd_model *m);
/* The link a payload goes on when none is named (payloads.link or the last
 * link of the tool segment: the deepest link fixed rigidly to the sensor of
 * the segment at the end of the longest actuated chain), -1 when the model
 * has no such link (no sensor, no moving link). */
int cd_model_payload_link(const cd_model *m);
/* payloads.max_mass (kg) and payloads.max_com_radius (m). */
int cd_model_payload_limits(const cd_model *m, double *max_mass, double *max_com_radius);

/*
 * Validate a payload for m: the link exists and moves (a body fixed to the
 * world weighs on no coordinate), mass finite, > 0 and at most
 * payloads.max_mass, centre of mass finite and within payloads.max_com_radius
 * of the link's origin, inertia finite and physically possible (positive
 * semidefinite, each moment at most the sum of the other two). Returns 0, or
 * CD_EINVAL with one line in why (why may be NULL if len is 0) naming the
 * value, what was expected and what was given. Not real-time (formats text).
 */
int cd_payload_check(const cd_model *m, const cd_payload *p, char *why, size_t len);

/*
 * Prepare payload p (NULL, or mass 0 with link -1: no payload) for
 * cd_ws_apply_payload: cd_payload_check, then the node inertia it gives.
 * Returns 0 or CD_EINVAL (why as above). Not real-time.
 */
int cd_payload_prepare(const cd_model *m, const cd_payload *p, cd_payload_prepared *out, char *why,
                       size_t len);

/*
 * Make the prepared payload the one ws uses from its next cd_step on. Call it
 * between two steps from the thread that runs cd_step. The observer state is
 * re-based on the new inertia (the momentum integrator continues as if the
 * observer had run on the new model up to the last step, see
 * core/observer.cpp): the residuals continue from their last values, with no
 * jump, and then follow the new model. Detection state and thresholds are
 * kept. Real-time safe: no heap, no locks, bounded time (one forward and two
 * backward passes). Returns 0, or CD_EINVAL (NULL argument, prepared for
 * another model: nothing changed).
 */
int cd_ws_apply_payload(cd_ws *ws, const cd_payload_prepared *p);

/* The payload ws uses into *out (mass 0, link -1, name "" when none).
 * Returns 0 or CD_EINVAL. RT-safe. */
int cd_ws_payload(const cd_ws *ws, cd_payload *out);

/* One rest pose for the identification: the joint positions and the mean
 * reading of the payload link's F/T sensor there, as cd_input.wrench gives
 * it (device frame and convention, bias removed). */
typedef struct {
    const double *q;         /* n joint positions (the caller's array) */
    double wrench[6];
} cd_payload_pose;

/* How well the poses determined the payload. */
typedef struct {
    int poses;               /* poses used */
    int sensor;              /* the F/T sensor whose readings were used */
    int com_observable;      /* 1: every component of the centre of mass from the
                                poses; 0: the component along gravity (parallel
                                in all poses) taken from the prior: the point
                                nearest the link's origin */
    double spread_deg;       /* largest angle between the poses' gravity directions
                                in the link frame */
    double force_rms;        /* N: payload force measured minus fitted, over the poses */
    double moment_rms;       /* N m: the same for the moment about the sensor */
} cd_payload_fit;

/*
 * Static identification of the payload on `link` from rest poses: what the
 * link's F/T sensor reads beyond the model without any payload is the
 * payload's weight: f = m g_s, moment c × f (g_s gravity in the sensor
 * frame). Mass by least squares over the poses, the centre of mass (link
 * frame) by least squares over the moments; one pose (or poses whose gravity
 * directions lie within about 3 degrees) leaves the component along gravity
 * unobservable, taken as the point of the line nearest the link's origin.
 * The rotational inertia is not observable at rest: out->inertia is zero (a
 * point mass). The readings must be free of bias (a tare without the
 * payload) and of contact. ws: a workspace of m used as scratch (kinematics);
 * its payload and observer state are left as they were.
 * Returns 0 (out filled, not yet checked against the limits: see
 * cd_payload_check), or CD_EINVAL (NULL argument, n < 1, link without a
 * 6-axis F/T sensor proximal to it, gravity zero, a non-finite pose; why
 * says which). Not real-time.
 */
int cd_payload_identify(const cd_model *m, cd_ws *ws, int link, const cd_payload_pose *poses, int n,
                        cd_payload *out, cd_payload_fit *fit, char *why, size_t len);

/* Pose of link l (0 <= l < cd_model_link_count) in the base frame from the
 * last forward kinematics run on ws (cd_step, or an inspection function
 * below); identity/zero before the first.
 * Returns 0 or CD_EINVAL. RT-safe. */
int cd_ws_link_pose(const cd_ws *ws, int link, double R[9], double p[3]);

/* ---- on-demand inspection (NOT real-time; uses ws as scratch, does not touch
 * the observer state; the workspace's payload is part of the model they
 * compute). q, qd: n joint values. Outputs are dense. ----------------------- */

/* Joint-space mass matrix M(q) (n×n, row-major), composite rigid bodies. */
int cd_mass_matrix(const cd_model *m, cd_ws *ws, const double *q, double *M);
/* Gravity torque g(q) (n). */
int cd_gravity(const cd_model *m, cd_ws *ws, const double *q, double *g);
/* Full Coriolis matrix C(q,qd) (n×n, row-major) satisfying Ṁ = C + Cᵀ. */
int cd_coriolis_matrix(const cd_model *m, cd_ws *ws, const double *q,
                       const double *qd, double *C);
/* Cᵀ(q,qd) qd (n), from the full Coriolis matrix. */
int cd_coriolis_transpose_qd(const cd_model *m, cd_ws *ws, const double *q,
                             const double *qd, double *ctqd);
/* Generalized momentum p̄ (n̄) of all coordinates (sensor coordinates in the
 * sensor frame, [f; m] order for 6-axis). */
int cd_momentum(const cd_model *m, cd_ws *ws, const double *q, const double *qd,
                double *pbar);
/* n̄(q, qd) (n̄): ṗ̄ = τ̄ − n̄ + τ̄_ext. For real joints n = g − Cᵀqd. */
int cd_nbar(const cd_model *m, cd_ws *ws, const double *q, const double *qd,
            double *nbar);

/* What sensor s reads at rest at q with nothing touching the robot: the
 * wrench it carries (its n̄ at q, q̇ = 0, with the payload ws holds) as the
 * device reports it, i.e. as cd_input.wrench takes it (device frame and sign
 * convention, bias removed; a 1-axis sensor's value in w[0], the rest 0).
 * The tare and the automatic bias compare a reading with it. Not real-time. */
int cd_sensor_rest_reading(const cd_model *m, cd_ws *ws, const double *q, int s, double w[6]);

/* Human-readable text for a CD_E* code (static string). */
const char *cd_strerror(int err);

#ifdef __cplusplus
}
#endif
#endif
