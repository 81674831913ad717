/* contactd drivers: devices -- joint modules, 6-axis strain-gauge F/T sensors
 * and 1-axis torque sensors -- fed from decoded CAN frames.
 *
 * Model: the daemon fills plain configuration structs (from YAML), calls
 * cd_devset_init once (allocates; resolves signal names against the DBC,
 * checks units and calibrations), then in the RT loop hands every received
 * frame to cd_devset_feed and calls cd_devset_update(now) once per tick before
 * reading samples.  feed/update/read/tare allocate nothing, lock nothing,
 * print nothing; every problem goes into a counter.
 *
 * Kinds: each kind of device (cd_dev_kind) has its configuration struct, its
 * sample and, in devices.c, one row of the kind table: its init, its feed (a
 * frame of a message it uses) and its update (once per tick).  Adding a kind
 * is adding those (CONTRIBUTING.md, "Adding a device").
 *
 * Time: frame t_ns and now_ns are in one clock, whichever the caller stamps
 * frames with (the daemon: CLOCK_MONOTONIC, see can_frame.h).  Each signal
 * carries the receive time of the frame it came from and a maximum age from
 * its configuration; a signal older than that at cd_devset_update time is
 * stale.
 *
 * Data problems (cd_*_sample.problem, CD_DEV_*): a device is not to be trusted
 * when its status signal has a configured fault bit set, when a value sits
 * at (or within a margin of) the end of its signal's range (a saturated ADC
 * reads its rail), when an F/T sensor's gauges stop changing (a frozen hub
 * keeps sending the same counts: real strain gauges always show noise), or
 * when a joint's position and velocity disagree (the position does not move
 * as the integral of the velocity says), or when an F/T gauge reads more
 * counts than any load within the sensor's rating gives (a broken bridge or
 * a drifted offset sitting short of the rail).  A frame whose counter repeats the
 * previous one carries no new sample: it is counted and not used, so a hub
 * that repeats itself goes stale.  The daemon's health machine turns each
 * problem into an invalid joint or sensor.
 *
 * Units: values are SI (rad, rad/s, N m, N).  A signal's DBC unit, as
 * cantools reads it (the file's bytes as cp1252), selects the conversion,
 * computed once at cd_devset_init: angle rad, deg, rev, ...; angular
 * velocity rad/s, deg/s, rev/s, rpm, ...; torque Nm, N.m, mN·m, Ncm, ...;
 * force N, mN, kN; gauges any unit (raw counts are used as decoded).  The
 * full list is cd_unit_si's table (docs/devices.md).  An unknown unit
 * refuses the configuration, naming the DBC file and line of the signal.
 *
 * Samples that span frames: a device whose signals come in several messages
 * (a joint's torque in a second PDO, an F/T's gauges in two response
 * frames) takes a sample only when every part has arrived within one sample
 * period of the first (window_ns), or, with counters, when the parts carry
 * one counter value; anything else is a torn sample, counted and dropped,
 * never mixed with the previous one.  A packet split over several frames
 * (cd_packet_cfg) is reassembled, its header and checksum checked, then
 * decoded as one DBC message.
 *
 * Receive options per message (cd_msg_opts): an identifier mask for devices
 * that carry state in the identifier, shorter frames for devices whose
 * length varies, and the SYNC time base: the sample time of a synchronous
 * PDO is the SYNC that triggered it, not its own receive stamp.
 *
 * CANopen nodes (cd_node_cfg): a device may be a node; its boot-up,
 * heartbeat and EMCY frames are read here: an EMCY is a device fault with
 * its error code (cleared by the EMCY "no error" or a boot-up), a node not
 * operational or whose heartbeat stopped is not trusted, and boot-ups are
 * counted so that the daemon re-sends the node's start.
 *
 * F/T output is the wrench [Fx Fy Fz Mx My Mz] in the sensor's own frame and
 * sign convention: w = C (g - g0) - b, with C the 6x6 calibration matrix
 * (wrench per gauge unit), g0 a per-gauge zero (config), b the tare bias
 * (config, or measured by cd_devset_ft_tare).  Mounting rotation and sign
 * convention are applied by core, not here.
 */
#ifndef CONTACTD_DRIVERS_DEVICES_H
#define CONTACTD_DRIVERS_DEVICES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "common/limits.h"
#include "drivers/can_frame.h"
#include "drivers/dbc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Joints a device set carries, and with it the daemon's fixed-size records
 * (the core has no joint bound: cd_model_load takes any number). A G1
 * humanoid has 29, a dual-arm cell 14; 64 leaves room for hands. */
#define CD_MAX_JOINTS        64
#define CD_FT_MAX_PARTS      6 /* messages one F/T sensor's gauges may span */
#define CD_PACKET_MAX_PARTS  8 /* frames one packet may span */
#define CD_PACKET_MAX_HEADER 8 /* header bytes a packet may require */
#define CD_DEVSET_MAX_BUSES  8 /* cd_frame.bus values the set tells apart */

/* The kinds of device.  A device's name (CD_NAME_MAX, common/limits.h) is
 * unique across every kind. */
typedef enum cd_dev_kind {
	CD_DEV_JOINT,  /* joint module: position, velocity, optional torque (cd_joint_config) */
	CD_DEV_FT,     /* 6-axis strain-gauge F/T sensor (cd_ft_config) */
	CD_DEV_TORQUE, /* 1-axis torque sensor (cd_torque_config) */
	CD_DEV_KINDS   /* how many kinds there are */
} cd_dev_kind;

/* "joint", "ft", "torque"; "?" for a value that is no kind. */
const char *cd_dev_kind_name(cd_dev_kind kind);

/* A reference to one DBC signal.  message[0] == '\0' means "not used". */
typedef struct cd_sig_cfg {
	char    message[CD_DBC_NAME_MAX];
	char    signal[CD_DBC_NAME_MAX];
	int64_t max_age_ns; /* > 0 for data signals; ignored for counters */
} cd_sig_cfg;

/* What makes a device's data untrustworthy; every field 0 = check off. */
typedef struct cd_dev_checks {
	cd_sig_cfg status;       /* optional status signal (integer) */
	uint32_t   fault_mask;   /* its bits that mean "fault" */
	bool       saturation;   /* check values against their range ends */
	double     sat_margin;   /* raw counts from the end that count as saturated */
	int64_t    stuck_ns;     /* F/T: gauges unchanged this long = stuck (0 off) */
	double     pv_tolerance; /* joint: |position - integral of velocity| limit, rad or m (0 off) */
	int64_t    pv_window_ns; /* joint: memory of that comparison (leaky sum time constant) */
	int64_t    pv_period_ns; /* joint: the sender's sampling period (0: from the stamps) */
	double accel_limit; /* joint: largest plausible |Δv|/Δt between samples, rad/s² or m/s² (0 off) */
	uint32_t   id_fault_mask; /* bits of the received frame's identifier that mean a fault
	                             (devices that carry their state in the id; 0 off) */
	double gauge_limit; /* F/T: |gauge - zero| beyond this (raw counts) is beyond the sensor's
	                       rated range: no load it is calibrated for gives it (0 off) */
} cd_dev_checks;

/* cd_*_sample.problem */
enum {
	CD_DEV_OK = 0,
	CD_DEV_FAULT_BITS = 1,  /* status signal & fault_mask != 0 (bits in status_bits) */
	CD_DEV_SATURATED = 2,   /* a value at or near its range end */
	CD_DEV_STUCK = 3,       /* F/T gauges frozen */
	CD_DEV_PV_MISMATCH = 4, /* joint position and velocity disagree */
	CD_DEV_EMCY = 5,        /* CANopen EMCY: status_bits = error code << 8 | error register */
	CD_DEV_NOT_OPERATIONAL = 6, /* CANopen node not in NMT operational (status_bits = its state) */
	CD_DEV_HEARTBEAT = 7,   /* CANopen node's heartbeat stopped */
	CD_DEV_OVER_RANGE = 8,  /* F/T gauge beyond its rated range (gauge_limit) */
};

typedef struct cd_joint_config {
	char          name[CD_NAME_MAX]; /* e.g. "panda_joint1" */
	cd_sig_cfg    pos, vel, tau;     /* tau optional (message empty) */
	cd_sig_cfg    seq;               /* optional counter of the pos message */
	cd_dev_checks chk;               /* saturation: velocity and torque */
	int64_t       window_ns;         /* signals in several messages: a sample's parts arrive
	                                    within this (the sender's period); 0: taken one by one */
	double        gear;              /* a motor-side drive behind a gear of this ratio: the joint's
	                                    angle and velocity are the motor's / gear, its torque the
	                                    motor's x gear (0 or 1: the signals are the joint's) */
} cd_joint_config;

typedef struct cd_ft_config {
	char          name[CD_NAME_MAX];    /* e.g. "ee_ft" */
	cd_sig_cfg    gauge[6];             /* raw gauge channels g0..g5 */
	cd_sig_cfg    seq[CD_FT_MAX_PARTS]; /* counter of a gauge message (optional) */
	int64_t       window_ns;            /* gauges in several messages: the parts of one
	                                       sample arrive within this; required when they
	                                       span messages without counters */
	double        calib[6][6];          /* row-major: w = calib * (g - zero) - bias */
	double        zero[6];              /* gauge offsets (raw units) */
	double        bias[6];              /* wrench bias (N, N m) */
	cd_dev_checks chk;                  /* saturation: the gauges; stuck */
} cd_ft_config;

typedef struct cd_torque_config {
	char          name[CD_NAME_MAX];
	cd_sig_cfg    tau;
	cd_sig_cfg    seq;   /* optional */
	double        scale; /* multiplies the SI value; 0 means 1 */
	double        bias;  /* N m, subtracted after scaling */
	cd_dev_checks chk;   /* saturation: tau */
} cd_torque_config;

/* A received value. */
typedef struct cd_value {
	double  v;
	int64_t t_ns; /* receive time of the frame it came from; 0 = never */
} cd_value;

typedef struct cd_joint_sample {
	cd_value q, dq, tau;  /* rad, rad/s, N m */
	uint8_t  stale;       /* bit 0 q, bit 1 dq, bit 2 tau: older than max age or never received */
	uint8_t  problem;     /* CD_DEV_*, as of the last cd_devset_update */
	uint32_t status_bits; /* the status signal's fault bits last seen */
	int64_t  clock_ns;    /* the sample's time on the sender's clock: its period times
	                         the cycles its frame counter advanced, summed from its
	                         first sample (which is one period); 0 = never, or the
	                         joint has no counter or no period (see cd_devset_joint_clocked) */
} cd_joint_sample;

typedef struct cd_ft_sample {
	double   w[6];    /* [Fx Fy Fz Mx My Mz], N and N m, device frame */
	double   g[6];    /* the raw gauges it came from (after zero) */
	int64_t  t_ns;    /* latest receive time of its parts; 0 = never */
	uint32_t seq;     /* counter value of the pair/set (0 without counter) */
	bool     stale;   /* older than the gauges' max age, or never */
	uint8_t  problem; /* CD_DEV_* */
	uint32_t status_bits;
} cd_ft_sample;

typedef struct cd_torque_sample {
	cd_value tau; /* N m */
	bool     stale;
	uint8_t  problem; /* CD_DEV_* */
	uint32_t status_bits;
} cd_torque_sample;

/* Counters.  Per device ... */
typedef struct cd_dev_stats {
	uint64_t samples;      /* complete samples produced */
	uint64_t stale_events; /* transitions fresh -> stale (any signal) */
	uint64_t seq_gaps;     /* counter values skipped (sum of gap sizes) in the
	                             messages it uses, whichever device named the counter */
	uint64_t seq_repeats;  /* counter did not advance (the frame is not used) */
	uint64_t torn;         /* samples dropped incomplete: parts of different cycles
	                          (counters differ, a part twice, parts beyond one period) */
	uint64_t out_of_range; /* values outside DBC [min,max], dropped */
	uint64_t non_finite;   /* computed values that were NaN/inf, dropped */
	uint64_t fault_events; /* transitions into a problem (CD_DEV_*) */
	uint64_t boots;        /* CANopen boot-ups seen */
	uint64_t emcy;         /* CANopen EMCY frames (error and reset) */
} cd_dev_stats;

/* ... and for the whole set. */
typedef struct cd_devset_stats {
	uint64_t frames;     /* frames offered to cd_devset_feed */
	uint64_t used;       /* frames of a message some device uses */
	uint64_t unknown_id; /* id not in the DBC */
	uint64_t unused_id;  /* in the DBC but no device uses it */
	uint64_t bad_len;    /* wrong length (DLC) or truncated */
	uint64_t bad_kind;   /* RTR, error frame, FD-ness mismatch */
	uint64_t torn_packets; /* packets dropped: a part out of order or beyond the window */
	uint64_t bad_packets;  /* packets dropped: header or checksum wrong */
	uint64_t syncs;      /* SYNC frames taken as the time base */
	uint64_t late_sync;  /* on-SYNC frames with no SYNC within one window before them */
} cd_devset_stats;

typedef struct cd_devset cd_devset; /* opaque; allocated by cd_devset_init */

/* How a message is received (the daemon's buses[].messages options). */
typedef struct cd_msg_opts {
	char     message[CD_DBC_NAME_MAX];
	uint8_t  bus;       /* the bus carrying it (cd_frame.bus) */
	uint32_t id_mask;   /* 0: its id exactly; else a frame whose id matches the message's
	                       under the mask is this message (the other bits: state) */
	uint8_t  min_len;   /* 0: the DBC length exactly; else frames of min_len.. bytes are
	                       taken, signals beyond the frame's end absent */
	bool     on_sync;   /* sampled at its bus's SYNC: its sample time is the SYNC's */
	int64_t  window_ns; /* on_sync: a SYNC older than this is not this frame's */
} cd_msg_opts;

/* Checksum of a reassembled packet. */
typedef enum cd_checksum {
	CD_CSUM_NONE = 0,
	CD_CSUM_SUM16BE, /* last 2 bytes: sum of the bytes before them, 16 bits, big-endian */
	CD_CSUM_SUM16LE, /* ... little-endian */
	CD_CSUM_SUM8,    /* last byte: sum of the bytes before it, 8 bits */
	CD_CSUM_XOR8,    /* last byte: xor of the bytes before it */
} cd_checksum;

/* A packet split over frames: the parts (DBC messages received on the
 * buses, one may repeat) in order, concatenated into the packet message (a
 * DBC message no bus carries, of the parts' total length), which the devices
 * then use like any other.  The first part must start with `header`. */
typedef struct cd_packet_cfg {
	char        message[CD_DBC_NAME_MAX];
	char        part[CD_PACKET_MAX_PARTS][CD_DBC_NAME_MAX];
	unsigned    n_parts;
	uint8_t     header[CD_PACKET_MAX_HEADER];
	unsigned    n_header;
	cd_checksum checksum;
	int64_t     window_ns; /* every part within this of the first (> 0) */
} cd_packet_cfg;

/* A CANopen node: which device it is, on which bus. */
typedef struct cd_node_cfg {
	uint8_t bus;
	uint8_t node;                /* 1..127 */
	char    device[CD_NAME_MAX];
	int64_t heartbeat_ns;        /* its heartbeat period (0: not monitored); silent
	                                for 3 periods is CD_DEV_HEARTBEAT */
} cd_node_cfg;

/* CANopen node state (cd_devset_node). */
typedef struct cd_node_state {
	uint8_t  state;       /* NMT state of its last heartbeat: 0 boot-up, 4 stopped,
	                         5 operational, 127 pre-operational; 255 never heard */
	uint64_t boots;       /* boot-ups seen */
	uint64_t heartbeats;
	uint16_t emcy_code;   /* last EMCY error code (0: none or reset) */
	uint8_t  emcy_reg;    /* its error register */
	int64_t  last_hb_ns;  /* receive time of the last heartbeat (0: never) */
} cd_node_state;

/* What cd_devset_init builds: the devices of every kind (NULL with a count
 * of 0 for a kind not used). */
typedef struct cd_devset_config {
	const cd_joint_config  *joint;
	unsigned                n_joint;
	const cd_ft_config     *ft;
	unsigned                n_ft;
	const cd_torque_config *torque;
	unsigned                n_torque;
	const cd_msg_opts      *msg;      /* receive options, per message (none: exact, DBC length) */
	unsigned                n_msg;
	const cd_packet_cfg    *packet;   /* packets reassembled from frames */
	unsigned                n_packet;
	const cd_node_cfg      *node;     /* CANopen nodes */
	unsigned                n_node;
	uint32_t sync_id[CD_DEVSET_MAX_BUSES]; /* per bus: the SYNC's 11-bit id taken as the time
	                                          base, 0 none (a SYNC is never id 0, the NMT's) */
} cd_devset_config;

/* Zeroes a configuration: no devices, no SYNC on any bus. */
void cd_devset_config_init(cd_devset_config *cfg);

/* Builds the device set.  Resolves every signal against db (which must
 * outlive the set), checks: device names unique and non-empty; every
 * referenced message/signal exists; a joint has pos and vel (tau optional),
 * an F/T all six gauges, a torque sensor its tau; units known for the
 * quantity; max ages > 0; counters are plain integer signals and one message
 * has at most one counter; a status signal is a plain integer signal, the
 * check limits finite and >= 0; calibration, zero and bias finite, no all-zero
 * row, non-singular (|det| > 1e-12 * max|c|^6); an F/T whose gauges span
 * several messages has one counter in each of them.  Returns 0 and
 * *out, or a negative errno (-EINVAL, -ENOMEM) with a message naming the device
 * and field ("ee_ft: gauge[3]: signal 'G3' not in message 'TOOL_HUB'") in err.
 * Not RT. */
int cd_devset_init(cd_devset **out, const cd_dbc *db, const cd_devset_config *cfg, char *err, size_t errsz);

/* Frees the set (NULL allowed).  Not RT. */
void cd_devset_free(cd_devset *ds);

/* Takes one received frame: looks up its message, decodes it once, updates
 * every device that uses it, tracks its counters.  Bad frames are counted and
 * dropped.  Returns 1 if used, 0 if ignored (unknown/unused id), or a negative
 * errno for a bad frame (-EMSGSIZE length, -EPROTO kind).  RT-safe. */
int cd_devset_feed(cd_devset *ds, const cd_frame *f);

/* The SYNC of bus `bus` at t_ns: on-SYNC frames after it take its time.  The
 * daemon calls it for the SYNC it produced (its own frames are not received);
 * a received SYNC is taken by cd_devset_feed.  RT-safe. */
void cd_devset_sync(cd_devset *ds, unsigned bus, int64_t t_ns);

/* Recomputes staleness and the data problems (stuck, the latched ones) at
 * now_ns and counts fresh->stale and ok->problem transitions.  Call once per
 * tick after feeding.  RT-safe. */
void cd_devset_update(cd_devset *ds, int64_t now_ns);

/* How many devices of a kind the set has (0 for a value that is no kind). */
unsigned cd_devset_count(const cd_devset *ds, cd_dev_kind kind);

/* Latest samples (copies).  i must be below the corresponding count; returns
 * -EINVAL otherwise.  Staleness is as of the last cd_devset_update.  RT-safe. */
int cd_devset_joint(const cd_devset *ds, unsigned i, cd_joint_sample *out);
/* Whether joint i's samples carry the sender's clock: its position message
 * has a counter signal and a known period.  Not for the loop (set at init). */
bool cd_devset_joint_clocked(const cd_devset *ds, unsigned i);
/* The time joint i's counter takes to wrap (its period times 2^bits), or 0
 * when it is not clocked or the counter is 62 bits or wider.  Not for the loop. */
int64_t cd_devset_joint_clock_wrap_ns(const cd_devset *ds, unsigned i);
int cd_devset_ft(const cd_devset *ds, unsigned i, cd_ft_sample *out);
int cd_devset_torque(const cd_devset *ds, unsigned i, cd_torque_sample *out);

/* Per-device counters and set counters.  Return -EINVAL for a bad
 * kind/index.  RT-safe. */
int  cd_devset_dev_stats(const cd_devset *ds, cd_dev_kind kind, unsigned i, cd_dev_stats *out);
void cd_devset_stats_get(const cd_devset *ds, cd_devset_stats *out);

/* Index of a device of a kind by name, or -1.  Not RT (string compare), cheap. */
int cd_devset_find(const cd_devset *ds, cd_dev_kind kind, const char *name);

/* Kind and index of a device by name, whatever its kind: 0, or -1 (none).
 * Not RT. */
int cd_devset_lookup(const cd_devset *ds, const char *name, cd_dev_kind *kind, unsigned *index);

/* Whether device i of a kind is stale (any of its data signals older than its
 * maximum age, or never received) as of the last cd_devset_update.  RT-safe. */
bool cd_devset_dev_stale(const cd_devset *ds, cd_dev_kind kind, unsigned i);

/* Problem code (CD_DEV_*) of device i as of the last update, its bits in
 * *bits (may be NULL).  RT-safe. */
uint8_t cd_devset_dev_problem(const cd_devset *ds, cd_dev_kind kind, unsigned i, uint32_t *bits);

/* CANopen node k (configuration order): its state.  -EINVAL for a bad k.
 * RT-safe. */
int cd_devset_node(const cd_devset *ds, unsigned k, cd_node_state *out);
unsigned cd_devset_node_count(const cd_devset *ds);

/* Tare: averages the next n (>= 1) complete samples of F/T sensor i and then
 * sets its bias so that the averaged wrench reads zero (bias is in wrench
 * units, so w = C (g - zero) - bias).  While taring, samples keep coming with
 * the old bias.  Returns 0 or -EINVAL.  RT-safe. */
int cd_devset_ft_tare(cd_devset *ds, unsigned i, unsigned n);

/* True while a tare of sensor i is in progress. */
bool cd_devset_ft_taring(const cd_devset *ds, unsigned i);

/* Current bias of sensor i (config value or last tare) into bias[6]. */
int cd_devset_ft_bias(const cd_devset *ds, unsigned i, double bias[6]);

/* What a signal measures, for its unit's conversion to SI. */
typedef enum cd_quantity {
	CD_Q_ANGLE,   /* rad, deg, rev, ... */
	CD_Q_ANG_VEL, /* rad/s, deg/s, rev/s, rpm, ... */
	CD_Q_TORQUE,  /* Nm, N.m, mN·m, Ncm, ... */
	CD_Q_FORCE,   /* N, mN, kN */
	CD_Q_GAUGE,   /* raw counts, or a reading already calibrated: any unit, factor 1 */
} cd_quantity;

/* SI factor for a DBC unit string (its bytes as the DBC has them, read as
 * cp1252 like cantools does; UTF-8 is taken too) and quantity.  Returns the
 * factor (> 0), or 0 when the unit is not known for that quantity. */
double cd_unit_si(const char *unit, cd_quantity quantity);

/* The units a quantity accepts, comma-separated, into buf (for messages and
 * docs).  Returns buf. */
const char *cd_unit_list(cd_quantity quantity, char *buf, size_t size);

#ifdef __cplusplus
}
#endif
#endif
