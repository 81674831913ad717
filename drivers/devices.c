/* contactd drivers: joint modules, 6-axis F/T sensors, 1-axis torque sensors;
 * samples spanning frames, packets, CANopen nodes, the SYNC time base.
 * Set-up (cd_devset_init) allocates; the feed/update/read path does not. */
#include "drivers/devices.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MSG_MAX_SUBS 16

typedef struct sigref {
	int32_t  msg; /* index into db->messages, -1 = unused */
	uint32_t sig; /* index within the message */
	double   si;  /* SI factor from the unit */
	int64_t  max_age;
	bool     sat;    /* saturation checked: a decoded value outside (lo, hi) */
	double   lo, hi; /* decoded units: range ends moved inwards by the margin */
} sigref;

/* The checks a device shares (status signal, saturation, see cd_dev_checks). */
typedef struct checks {
	sigref   status; /* msg -1: no status signal */
	uint32_t fault_mask;
	uint32_t id_mask;     /* fault bits in the frame's identifier */
	uint32_t status_bits; /* fault bits of the last status seen (signal and id) */
	bool     sat_now;     /* the newest sample had a saturated value */
	uint8_t  problem;     /* CD_DEV_* as of the last update */
	uint32_t problem_bits; /* what the problem carries: fault bits, EMCY code, NMT state */
} checks;

typedef struct sub {
	uint8_t  kind; /* cd_dev_kind */
	uint16_t dev;
} sub;

typedef struct msgslot {
	int16_t  packet;  /* the packet this message is a part of, -1 none */
	uint8_t  min_len; /* shorter frames taken down to this (0: the DBC length only) */
	bool     on_sync; /* sample time = its bus's SYNC */
	int64_t  sync_window;
	int32_t  seq_sig; /* counter signal index within the message, -1 none */
	uint8_t  seq_bits;
	bool     have_seq;
	uint64_t last_seq;
	uint64_t cur_seq;    /* counter of the frame being fed */
	uint64_t cur_cycles; /* cycles it advanced since the previous frame (1 without a counter) */
	uint64_t gaps, repeats;
	uint16_t n_subs;
	sub      subs[MSG_MAX_SUBS];
} msgslot;

/* What every device has, whatever its kind: the first member of each kind's
 * struct. */
typedef struct dev_head {
	char         name[CD_NAME_MAX];
	checks       ck;
	cd_dev_stats st;
	/* The messages whose counters it reports (a message's counter covers
	 * every device in it, whoever named it). */
	int32_t  seq_msg[CD_FT_MAX_PARTS];
	unsigned n_seq_msg;
	int16_t  node;  /* its CANopen node (index into cd_devset.node), -1 none */
	bool     stale; /* as of the last update */
} dev_head;

typedef struct joint {
	dev_head h;
	sigref   r[3]; /* pos, vel, tau */
	cd_value v[3];
	uint8_t  stale;
	bool     sat_k[3]; /* newest vel/tau value saturated */
	/* position/velocity agreement: leaky sum of (dq - trapezoid of v dt) */
	double  pv_tol, pv_tau_s;
	double  acc_lim; /* |Δv|/Δt beyond this is no motion (0 off) */
	double  acc_v;   /* the last velocity that passed that check, */
	double  acc_dt;  /* and the time since it, s */
	bool    pv_have, pv_bad;
	double  pv_q, pv_v, pv_e;
	int64_t pv_t;
	double  pv_decay_dt, pv_decay; /* exp(-dt/pv_tau_s) for the last dt (0: none) */
	int64_t period_ns; /* the sender's period (0: unknown, the stamps time its samples) */
	int64_t clock_ns;  /* the sender's clock at the newest sample (cd_joint_sample.clock_ns) */
	/* A sample whose signals come in several messages: its parts so far. */
	int64_t  window;   /* 0: signals taken one by one */
	uint8_t  need;     /* bit k: signal k is configured */
	uint8_t  pend;     /* bit k: signal k of the sample being assembled */
	int64_t  pend_t0;
	cd_value pv[3];
	bool     pend_sat[3];
} joint;

typedef struct ft_part {
	int32_t msg;
	uint8_t gauges; /* bit k: gauge k comes in this message */
} ft_part;

typedef struct ft {
	dev_head h;
	sigref   g[6];
	ft_part  part[CD_FT_MAX_PARTS];
	unsigned n_parts;
	double   C[6][6], zero[6], bias[6];
	int64_t  max_age;
	/* pairing */
	uint8_t  have; /* bit p: part p received for pending_seq */
	uint64_t pending_seq;
	double   pg[6];
	int64_t  pt, pt0;  /* latest and first receive time of the parts */
	int64_t  window;   /* parts of one sample within this (0: by counters only) */
	bool     pend_seq_set; /* pending_seq is a part's counter */
	/* output */
	cd_ft_sample out;
	/* tare */
	unsigned tare_n, tare_k;
	double   tare_sum[6];
	/* stuck: the raw gauges of the newest sample and when they last changed */
	int64_t  stuck_ns;
	bool     have_g;
	double   last_g[6];
	int64_t  changed_t;
	uint64_t same_samples;
	/* rated range: the gauge limit (0 off) and whether the newest sample is beyond it */
	double gauge_limit;
	bool   over_now;
} ft;

typedef struct torque {
	dev_head         h;
	sigref           r;
	double           scale, bias;
	cd_torque_sample out;
} torque;

/* A packet being reassembled from its parts (cd_packet_cfg). */
typedef struct packet {
	int32_t     msg;  /* the packet's DBC message */
	int32_t     part[CD_PACKET_MAX_PARTS];
	uint8_t     off[CD_PACKET_MAX_PARTS]; /* byte offset of each part in the packet */
	unsigned    n_parts;
	uint8_t     header[CD_PACKET_MAX_HEADER];
	unsigned    n_header;
	cd_checksum csum;
	int64_t     window;
	unsigned    next; /* the part expected next */
	int64_t     t0;   /* receive time of its first part */
	cd_frame    buf;
} packet;

/* A CANopen node and the device it is. */
typedef struct node {
	uint8_t       bus, id;
	uint8_t       kind;
	uint16_t      dev;
	int64_t       hb_period;
	cd_node_state s;
} node;

/* A message matched by an identifier mask. */
typedef struct masked {
	int32_t  msg;
	uint32_t mask, want;
	bool     ext;
} masked;

struct cd_devset {
	const cd_dbc   *db;
	double         *val; /* per DBC signal (global index) */
	uint8_t        *vst;
	msgslot        *ms;                /* per DBC message */
	char           *dev[CD_DEV_KINDS]; /* n[kind] devices of the kind's struct */
	unsigned        n[CD_DEV_KINDS];
	packet         *pk;
	unsigned        n_pk;
	node           *node;
	unsigned        n_node;
	int16_t         node_of[CD_DEVSET_MAX_BUSES][128]; /* bus, node id -> node index, -1 */
	masked         *mk;
	unsigned        n_mk;
	uint32_t        sync_id[CD_DEVSET_MAX_BUSES];
	int64_t         sync_t[CD_DEVSET_MAX_BUSES];       /* time of the latest SYNC (0: none) */
	uint32_t        cur_id;                            /* identifier of the frame being fed */
	cd_devset_stats st;
};

/* One row per kind (the table is at the end of the set-up section). */
typedef struct kind_ops {
	const char *name;     /* in messages, cd_dev_kind_name */
	size_t      size;     /* of the kind's device struct, which starts with a dev_head */
	size_t      cfg_size; /* of its configuration struct */
	/* Builds device i from its configuration (not RT). */
	int (*init)(cd_devset *ds, dev_head *d, const void *cfg, unsigned i, char *err, size_t errsz);
	/* Takes the decoded frame of a message the device subscribed to: its
	 * signals are at ds->val/vst + first (RT). */
	void (*feed)(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first);
	/* Once per tick: staleness at now; returns the kind's own data problem
	 * (CD_DEV_*: stuck, position/velocity) or CD_DEV_OK (RT). */
	uint8_t (*update)(dev_head *d, int64_t now);
} kind_ops;

static const kind_ops kinds[CD_DEV_KINDS];

static dev_head *dev_at(const cd_devset *ds, unsigned kind, unsigned i)
{
	return (dev_head *)(ds->dev[kind] + (size_t)i * kinds[kind].size);
}

/* ---------------------------------------------------------------- units */

typedef struct unit_entry {
	const char *u;
	cd_quantity q;
	double      f;
} unit_entry;

/* Units as cantools reads them: a DBC's bytes as cp1252, so "·" is 0xB7,
 * "°" 0xB0 and "µ" 0xB5; the UTF-8 spellings of those are taken as well (a
 * file saved as UTF-8 carries them). The first spelling of each is the one
 * messages list. */
#define MID_CP "\xB7"    /* · in cp1252 */
#define MID_U8 "\xC2\xB7" /* · in UTF-8 */
#define DEG_CP "\xB0"
#define DEG_U8 "\xC2\xB0"
#define MU_CP  "\xB5"
#define MU_U8  "\xC2\xB5"
#define TWO_PI (2.0 * M_PI)
static const unit_entry units[] = {
	{ "rad", CD_Q_ANGLE, 1.0 },
	{ "mrad", CD_Q_ANGLE, 1e-3 },
	{ "urad", CD_Q_ANGLE, 1e-6 },
	{ MU_CP "rad", CD_Q_ANGLE, 1e-6 },
	{ MU_U8 "rad", CD_Q_ANGLE, 1e-6 },
	{ "deg", CD_Q_ANGLE, M_PI / 180.0 },
	{ "degree", CD_Q_ANGLE, M_PI / 180.0 },
	{ "degrees", CD_Q_ANGLE, M_PI / 180.0 },
	{ DEG_CP, CD_Q_ANGLE, M_PI / 180.0 },
	{ DEG_U8, CD_Q_ANGLE, M_PI / 180.0 },
	{ "rev", CD_Q_ANGLE, TWO_PI },
	{ "turn", CD_Q_ANGLE, TWO_PI },
	{ "turns", CD_Q_ANGLE, TWO_PI },
	{ "rad/s", CD_Q_ANG_VEL, 1.0 },
	{ "mrad/s", CD_Q_ANG_VEL, 1e-3 },
	{ "deg/s", CD_Q_ANG_VEL, M_PI / 180.0 },
	{ DEG_CP "/s", CD_Q_ANG_VEL, M_PI / 180.0 },
	{ DEG_U8 "/s", CD_Q_ANG_VEL, M_PI / 180.0 },
	{ "rev/s", CD_Q_ANG_VEL, TWO_PI },
	{ "rps", CD_Q_ANG_VEL, TWO_PI },
	{ "rpm", CD_Q_ANG_VEL, TWO_PI / 60.0 },
	{ "rev/min", CD_Q_ANG_VEL, TWO_PI / 60.0 },
	{ "r/min", CD_Q_ANG_VEL, TWO_PI / 60.0 },
	{ "1/min", CD_Q_ANG_VEL, TWO_PI / 60.0 },
	{ "Nm", CD_Q_TORQUE, 1.0 },
	{ "N.m", CD_Q_TORQUE, 1.0 },
	{ "N*m", CD_Q_TORQUE, 1.0 },
	{ "N m", CD_Q_TORQUE, 1.0 },
	{ "N" MID_CP "m", CD_Q_TORQUE, 1.0 },
	{ "N" MID_U8 "m", CD_Q_TORQUE, 1.0 },
	{ "mNm", CD_Q_TORQUE, 1e-3 },
	{ "mN.m", CD_Q_TORQUE, 1e-3 },
	{ "mN*m", CD_Q_TORQUE, 1e-3 },
	{ "mN m", CD_Q_TORQUE, 1e-3 },
	{ "mN" MID_CP "m", CD_Q_TORQUE, 1e-3 },
	{ "mN" MID_U8 "m", CD_Q_TORQUE, 1e-3 },
	{ "cNm", CD_Q_TORQUE, 1e-2 },
	{ "Ncm", CD_Q_TORQUE, 1e-2 },
	{ "N.cm", CD_Q_TORQUE, 1e-2 },
	{ "N" MID_CP "cm", CD_Q_TORQUE, 1e-2 },
	{ "N" MID_U8 "cm", CD_Q_TORQUE, 1e-2 },
	{ "Nmm", CD_Q_TORQUE, 1e-3 },
	{ "N.mm", CD_Q_TORQUE, 1e-3 },
	{ "kNm", CD_Q_TORQUE, 1e3 },
	{ "kN.m", CD_Q_TORQUE, 1e3 },
	{ "kN" MID_CP "m", CD_Q_TORQUE, 1e3 },
	{ "kN" MID_U8 "m", CD_Q_TORQUE, 1e3 },
	{ "N", CD_Q_FORCE, 1.0 },
	{ "mN", CD_Q_FORCE, 1e-3 },
	{ "cN", CD_Q_FORCE, 1e-2 },
	{ "kN", CD_Q_FORCE, 1e3 },
};

double cd_unit_si(const char *unit, cd_quantity quantity)
{
	if (quantity == CD_Q_GAUGE)
		return 1.0;
	for (size_t k = 0; k < sizeof units / sizeof units[0]; k++)
		if (units[k].q == quantity && strcmp(units[k].u, unit) == 0)
			return units[k].f;
	return 0.0;
}

/* Messages are read on UTF-8 terminals: they list the ASCII and UTF-8
 * spellings (the cp1252 ones are the same units in a DBC's bytes). */
static bool cp1252_spelling(const char *u)
{
	for (const unsigned char *p = (const unsigned char *)u; *p; p++)
		if (*p >= 0x80 && (p == (const unsigned char *)u || p[-1] != 0xC2) && *p != 0xC2)
			return true;
	return false;
}

/* A DBC's unit for a message: as it is when it is UTF-8 (or ASCII), else
 * its cp1252 bytes of U+00A0..U+00FF as UTF-8, others as '?'. */
static const char *unit_text(const char *u, char *buf, size_t size)
{
	size_t o = 0;
	bool   utf8 = true;
	for (const unsigned char *p = (const unsigned char *)u; *p; p++)
		if (*p >= 0x80) {
			int n = (*p & 0xE0) == 0xC0 ? 1 : (*p & 0xF0) == 0xE0 ? 2 : (*p & 0xF8) == 0xF0 ? 3 : -1;
			for (int k = 1; n > 0 && k <= n; k++)
				if ((p[k] & 0xC0) != 0x80)
					n = -1;
			if (n < 0) {
				utf8 = false;
				break;
			}
			p += n;
		}
	if (utf8)
		return u;
	for (const unsigned char *p = (const unsigned char *)u; *p && o + 3 < size; p++) {
		if (*p < 0x80)
			buf[o++] = (char)*p;
		else if (*p >= 0xA0) {
			buf[o++] = (char)(0xC0 | (*p >> 6));
			buf[o++] = (char)(0x80 | (*p & 0x3F));
		} else
			buf[o++] = '?';
	}
	buf[o] = '\0';
	return buf;
}

const char *cd_unit_list(cd_quantity q, char *buf, size_t size)
{
	size_t o = 0;
	if (size)
		buf[0] = '\0';
	if (q == CD_Q_GAUGE) {
		snprintf(buf, size, "any (used as decoded)");
		return buf;
	}
	for (size_t k = 0; k < sizeof units / sizeof units[0] && o < size; k++)
		if (units[k].q == q && !cp1252_spelling(units[k].u)) {
			int n = snprintf(buf + o, size - o, "%s%s", o ? ", " : "", units[k].u);
			if (n < 0)
				break;
			o += (size_t)n;
		}
	return buf;
}

/* What a signal reference is to carry: a quantity with a unit, or a plain
 * integer (a counter, a status word). */
enum { SIG_COUNTER = CD_Q_GAUGE + 1, SIG_STATUS };

/* ---------------------------------------------------------------- set-up */

static int cfgerr(char *err, size_t errsz, const char *fmt, ...)
{
	if (errsz) {
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(err, errsz, fmt, ap);
		va_end(ap);
	}
	return -EINVAL;
}

/* Resolves a signal reference of device dev (field names it in messages);
 * q is a cd_quantity, SIG_COUNTER or SIG_STATUS. */
static int resolve(cd_devset *ds, const cd_sig_cfg *c, int q, bool need_age, const char *dev,
                   const char *field, sigref *r, char *err, size_t errsz)
{
	r->msg = -1;
	if (c->message[0] == '\0')
		return 0;
	const cd_dbc_message *m = cd_dbc_find_message(ds->db, c->message);
	if (!m)
		return cfgerr(err, errsz, "%s: %s: message '%s' not in %s", dev, field, c->message,
		              ds->db->source);
	const cd_dbc_signal *s = cd_dbc_find_signal(ds->db, m, c->signal);
	if (!s)
		return cfgerr(err, errsz, "%s: %s: signal '%s' not in message '%s'", dev, field, c->signal,
		              c->message);
	/* A signal the DBC never lets a frame carry would leave the device
	 * stale for ever: refuse it here, where the cause can be named. */
	if (s->flags & CD_SIGF_NEVER)
		return cfgerr(err, errsz,
		              "%s: %s: signal '%s' of message '%s' is never decoded (%s: "
		              "see contactd-dbc show)",
		              dev, field, c->signal, c->message, cd_dbc_msg_source(ds->db, m));
	if (q == SIG_COUNTER || q == SIG_STATUS) {
		if (s->val_type != CD_VAL_INT || s->mux != CD_MUX_NONE)
			return cfgerr(err, errsz, "%s: %s: %s '%s' must be a plain integer signal", dev,
			              field, q == SIG_COUNTER ? "counter" : "status", c->signal);
		r->si = 1.0;
	} else {
		r->si = cd_unit_si(s->unit, (cd_quantity)q);
		if (r->si == 0.0) {
			static const char *const what[] = { "an angle", "an angular velocity", "a torque",
				                            "a force", "a gauge" };
			char list[400], ut[64];
			return cfgerr(err, errsz,
			              "%s: %s: %s:%u: signal '%s' of message '%s' has unit '%s', which is not "
			              "%s contactd converts; expected one of: %s",
			              dev, field, cd_dbc_msg_source(ds->db, m), s->line, c->signal, c->message,
			              unit_text(s->unit, ut, sizeof ut),
			              what[q], cd_unit_list((cd_quantity)q, list, sizeof list));
		}
	}
	if (need_age && c->max_age_ns <= 0)
		return cfgerr(err, errsz, "%s: %s: max age must be > 0 ns, got %lld", dev, field,
		              (long long)c->max_age_ns);
	r->msg = (int32_t)(m - ds->db->messages);
	r->sig = (uint32_t)(s - cd_dbc_signals(ds->db, m));
	r->max_age = c->max_age_ns;
	r->sat = false;
	return 0;
}

/* Saturation limits of a resolved signal: the ends of what its bits can carry
 * (integers) and of its DBC range, whichever is narrower, moved inwards by
 * `margin` raw counts. */
static int set_saturation(cd_devset *ds, sigref *r, const cd_dev_checks *k, const char *dev,
                          const char *field, char *err, size_t errsz)
{
	if (r->msg < 0 || !k->saturation)
		return 0;
	if (!isfinite(k->sat_margin) || k->sat_margin < 0)
		return cfgerr(err, errsz, "%s: %s: saturation margin must be finite and >= 0", dev, field);
	const cd_dbc_signal *s = &ds->db->signals[ds->db->messages[r->msg].first_signal + r->sig];
	double               lo = -INFINITY, hi = INFINITY;
	if (s->val_type == CD_VAL_INT) {
		double rmin = s->is_signed ? -ldexp(1.0, s->length - 1) : 0.0;
		double rmax = s->is_signed ? ldexp(1.0, s->length - 1) - 1.0 : ldexp(1.0, s->length) - 1.0;
		double a = rmin * s->factor + s->offset, b = rmax * s->factor + s->offset;
		lo = a < b ? a : b;
		hi = a < b ? b : a;
	}
	if (s->min != 0.0 || s->max != 0.0) {
		if (s->min > lo)
			lo = s->min;
		if (s->max < hi)
			hi = s->max;
	}
	double m = k->sat_margin * fabs(s->factor);
	r->lo = lo + m;
	r->hi = hi - m;
	if (!(r->lo < r->hi))
		return cfgerr(err, errsz,
		              "%s: %s: saturation margin %g leaves nothing of signal '%s''s range", dev,
		              field, k->sat_margin, s->name);
	r->sat = true;
	return 0;
}

static bool saturated(const sigref *r, double decoded)
{
	return r->sat && !(decoded > r->lo && decoded < r->hi);
}

/* Device i of a kind gets the frames of message msg (-1: nothing to do). */
static int subscribe(cd_devset *ds, int32_t msg, cd_dev_kind kind, unsigned i, char *err, size_t errsz)
{
	if (msg < 0)
		return 0;
	msgslot *m = &ds->ms[msg];
	for (unsigned k = 0; k < m->n_subs; k++)
		if (m->subs[k].kind == kind && m->subs[k].dev == i)
			return 0;
	if (m->n_subs >= MSG_MAX_SUBS)
		return cfgerr(err, errsz, "%s: message '%s' already feeds %d devices",
		              dev_at(ds, kind, i)->name, ds->db->messages[msg].name, MSG_MAX_SUBS);
	m->subs[m->n_subs].kind = (uint8_t)kind;
	m->subs[m->n_subs].dev = (uint16_t)i;
	m->n_subs++;
	return 0;
}

/* The status signal and fault mask of device i of a kind. */
static int set_checks(cd_devset *ds, const cd_dev_checks *k, cd_dev_kind kind, unsigned i, char *err,
                      size_t errsz)
{
	dev_head *d = dev_at(ds, kind, i);
	int       rc;
	d->ck.status.msg = -1;
	d->ck.fault_mask = k->fault_mask;
	d->ck.id_mask = k->id_fault_mask;
	if (k->status.message[0] == '\0') {
		if (k->fault_mask)
			return cfgerr(err, errsz, "%s: fault bits given without a status signal", d->name);
		return 0;
	}
	if ((rc = resolve(ds, &k->status, SIG_STATUS, false, d->name, "status", &d->ck.status, err, errsz)))
		return rc;
	if (!k->fault_mask)
		return cfgerr(err, errsz, "%s: status signal '%s' without fault bits", d->name,
		              k->status.signal);
	return subscribe(ds, d->ck.status.msg, kind, i, err, errsz);
}

/* Registers a counter signal for its message; all users must agree. */
static int set_counter(cd_devset *ds, const sigref *r, const char *dev, char *err, size_t errsz)
{
	msgslot *m = &ds->ms[r->msg];
	if (m->seq_sig >= 0 && (uint32_t)m->seq_sig != r->sig)
		return cfgerr(err, errsz, "%s: message '%s' already has counter '%s'", dev,
		              ds->db->messages[r->msg].name,
		              cd_dbc_signals(ds->db, &ds->db->messages[r->msg])[m->seq_sig].name);
	m->seq_sig = (int32_t)r->sig;
	m->seq_bits = cd_dbc_signals(ds->db, &ds->db->messages[r->msg])[r->sig].length;
	return 0;
}

/* The counter of device d (optional): seq names it, data is the message
 * whose counter d reports when seq names none. */
static int set_device_counter(cd_devset *ds, dev_head *d, const cd_sig_cfg *seq, int32_t data, char *err,
                              size_t errsz)
{
	sigref sq;
	int    rc = resolve(ds, seq, SIG_COUNTER, false, d->name, "seq", &sq, err, errsz);
	if (rc)
		return rc;
	if (sq.msg >= 0 && (rc = set_counter(ds, &sq, d->name, err, errsz)))
		return rc;
	d->seq_msg[0] = sq.msg >= 0 ? sq.msg : data;
	d->n_seq_msg = d->seq_msg[0] >= 0;
	return 0;
}

/* Names device i of a kind after checking the name: non-empty, short
 * enough, unique across every kind. */
static int set_name(cd_devset *ds, cd_dev_kind kind, unsigned i, const char *name, char *err, size_t errsz)
{
	size_t l = strnlen(name, CD_NAME_MAX);
	if (l == 0)
		return cfgerr(err, errsz, "%s %u: empty name", kinds[kind].name, i);
	if (l >= CD_NAME_MAX)
		return cfgerr(err, errsz, "%s %u: name longer than %d characters", kinds[kind].name, i,
		              CD_NAME_MAX - 1);
	for (unsigned k = 0; k < CD_DEV_KINDS; k++)
		if (cd_devset_find(ds, (cd_dev_kind)k, name) >= 0)
			return cfgerr(err, errsz, "%s: device name used twice", name);
	memcpy(dev_at(ds, kind, i)->name, name, l + 1);
	return 0;
}

/* Determinant of a 6x6 matrix by Gaussian elimination with partial pivoting. */
static double det6(const double a[6][6])
{
	double m[6][6];
	memcpy(m, a, sizeof m);
	double det = 1.0;
	for (int c = 0; c < 6; c++) {
		int piv = c;
		for (int r = c + 1; r < 6; r++)
			if (fabs(m[r][c]) > fabs(m[piv][c]))
				piv = r;
		if (m[piv][c] == 0.0)
			return 0.0;
		if (piv != c) {
			for (int k = 0; k < 6; k++) {
				double t = m[c][k];
				m[c][k] = m[piv][k];
				m[piv][k] = t;
			}
			det = -det;
		}
		det *= m[c][c];
		for (int r = c + 1; r < 6; r++) {
			double f = m[r][c] / m[c][c];
			for (int k = c; k < 6; k++)
				m[r][k] -= f * m[c][k];
		}
	}
	return det;
}

static int check_calib(const cd_ft_config *c, char *err, size_t errsz)
{
	double mx = 0.0;
	for (int r = 0; r < 6; r++) {
		double rowmax = 0.0;
		for (int k = 0; k < 6; k++) {
			if (!isfinite(c->calib[r][k]))
				return cfgerr(err, errsz, "%s: calibration[%d][%d] is not finite", c->name, r,
				              k);
			if (fabs(c->calib[r][k]) > rowmax)
				rowmax = fabs(c->calib[r][k]);
		}
		if (rowmax == 0.0)
			return cfgerr(err, errsz, "%s: calibration row %d is all zero", c->name, r);
		if (rowmax > mx)
			mx = rowmax;
	}
	for (int k = 0; k < 6; k++)
		if (!isfinite(c->zero[k]) || !isfinite(c->bias[k]))
			return cfgerr(err, errsz, "%s: zero[%d]/bias[%d] is not finite", c->name, k, k);
	double d = det6(c->calib);
	if (!(fabs(d) > 1e-12 * pow(mx, 6)))
		return cfgerr(err, errsz, "%s: calibration matrix is singular (det %g)", c->name, d);
	return 0;
}

/* ---- joint modules */

static int joint_init(cd_devset *ds, dev_head *d, const void *cfg, unsigned i, char *err, size_t errsz)
{
	static const char *const field[3] = { "pos", "vel", "tau" };
	static const cd_quantity q[3] = { CD_Q_ANGLE, CD_Q_ANG_VEL, CD_Q_TORQUE };
	const cd_joint_config   *c = cfg;
	joint                   *J = (joint *)d;
	int                      rc;
	if ((rc = set_name(ds, CD_DEV_JOINT, i, c->name, err, errsz)))
		return rc;
	const cd_sig_cfg *sc[3] = { &c->pos, &c->vel, &c->tau };
	for (int k = 0; k < 3; k++) {
		if (k < 2 && sc[k]->message[0] == '\0')
			return cfgerr(err, errsz, "%s: %s: signal required", c->name, field[k]);
		if ((rc = resolve(ds, sc[k], q[k], true, c->name, field[k], &J->r[k], err, errsz)) ||
		    (rc = subscribe(ds, J->r[k].msg, CD_DEV_JOINT, i, err, errsz)))
			return rc;
	}
	if ((rc = set_device_counter(ds, d, &c->seq, J->r[0].msg, err, errsz)))
		return rc;
	/* Saturation of velocity and torque: positions beyond their range are
	 * already refused as out of range, and an encoder has no rail. */
	if ((rc = set_saturation(ds, &J->r[1], &c->chk, c->name, "vel", err, errsz)) ||
	    (rc = set_saturation(ds, &J->r[2], &c->chk, c->name, "tau", err, errsz)) ||
	    (rc = set_checks(ds, &c->chk, CD_DEV_JOINT, i, err, errsz)))
		return rc;
	if (!isfinite(c->chk.pv_tolerance) || c->chk.pv_tolerance < 0 ||
	    (c->chk.pv_tolerance > 0 && c->chk.pv_window_ns <= 0))
		return cfgerr(err, errsz,
		              "%s: position/velocity check needs a tolerance >= 0 and a window > 0", c->name);
	if (!isfinite(c->gear) || c->gear < 0)
		return cfgerr(err, errsz, "%s: gear ratio must be finite and > 0 (0: none)", c->name);
	if (c->gear > 0 && c->gear != 1) {
		/* Converted once: the SI factors carry the gear. */
		J->r[0].si /= c->gear;
		J->r[1].si /= c->gear;
		J->r[2].si *= c->gear;
	}
	if (!isfinite(c->chk.accel_limit) || c->chk.accel_limit < 0)
		return cfgerr(err, errsz, "%s: accel_limit must be >= 0 (0: off)", c->name);
	if (c->chk.pv_period_ns < 0)
		return cfgerr(err, errsz, "%s: position/velocity period must be >= 0", c->name);
	J->acc_lim = c->chk.accel_limit;
	J->pv_tol = c->chk.pv_tolerance;
	J->pv_tau_s = (double)c->chk.pv_window_ns * 1e-9;
	J->period_ns = c->chk.pv_period_ns;
	J->stale = 7;
	J->need = 0;
	bool several = false;
	for (int k = 0; k < 3; k++)
		if (J->r[k].msg >= 0) {
			J->need |= (uint8_t)(1u << k);
			several = several || J->r[k].msg != J->r[0].msg;
		}
	if (c->window_ns < 0)
		return cfgerr(err, errsz, "%s: sample window must be >= 0", c->name);
	/* Signals in one message arrive together: nothing to assemble. */
	J->window = several ? c->window_ns : 0;
	if (several && c->window_ns == 0)
		return cfgerr(err, errsz,
		              "%s: its signals come in several messages, so a sample window is needed "
		              "(the rate of message %s on its bus)",
		              c->name, ds->db->messages[J->r[0].msg].name);
	return 0;
}

/* ---- 6-axis F/T sensors */

static int ft_init(cd_devset *ds, dev_head *d, const void *cfg, unsigned i, char *err, size_t errsz)
{
	const cd_ft_config *c = cfg;
	ft                 *F = (ft *)d;
	char                field[32];
	int                 rc;
	if ((rc = set_name(ds, CD_DEV_FT, i, c->name, err, errsz)) || (rc = check_calib(c, err, errsz)))
		return rc;
	F->max_age = INT64_MAX;
	for (int k = 0; k < 6; k++) {
		snprintf(field, sizeof field, "gauge[%d]", k);
		if (c->gauge[k].message[0] == '\0')
			return cfgerr(err, errsz, "%s: %s: signal required", c->name, field);
		if ((rc = resolve(ds, &c->gauge[k], CD_Q_GAUGE, true, c->name, field, &F->g[k], err, errsz)))
			return rc;
		if (F->g[k].max_age < F->max_age)
			F->max_age = F->g[k].max_age;
		unsigned p;
		for (p = 0; p < F->n_parts; p++)
			if (F->part[p].msg == F->g[k].msg)
				break;
		if (p == F->n_parts) {
			F->part[p].msg = F->g[k].msg;
			F->n_parts++;
		}
		F->part[p].gauges |= (uint8_t)(1u << k);
		if ((rc = subscribe(ds, F->g[k].msg, CD_DEV_FT, i, err, errsz)))
			return rc;
	}
	/* Counters: one per part when the gauges span several messages. */
	bool has_seq[CD_FT_MAX_PARTS] = { false };
	for (int k = 0; k < CD_FT_MAX_PARTS; k++) {
		sigref sq;
		snprintf(field, sizeof field, "seq[%d]", k);
		if ((rc = resolve(ds, &c->seq[k], SIG_COUNTER, false, c->name, field, &sq, err, errsz)))
			return rc;
		if (sq.msg < 0)
			continue;
		unsigned p;
		for (p = 0; p < F->n_parts; p++)
			if (F->part[p].msg == sq.msg)
				break;
		if (p == F->n_parts)
			return cfgerr(err, errsz, "%s: %s: message '%s' carries none of its gauges", c->name,
			              field, c->seq[k].message);
		if (has_seq[p])
			return cfgerr(err, errsz, "%s: %s: second counter for message '%s'", c->name, field,
			              c->seq[k].message);
		has_seq[p] = true;
		if ((rc = set_counter(ds, &sq, c->name, err, errsz)))
			return rc;
	}
	/* Several messages: the parts of one sample are those of one counter
	 * value where every part has a counter, else those within one sample
	 * period of the first. */
	bool all_seq = true;
	for (unsigned p = 0; p < F->n_parts; p++) {
		all_seq = all_seq && has_seq[p];
		if (has_seq[p])
			d->seq_msg[d->n_seq_msg++] = F->part[p].msg;
	}
	if (c->window_ns < 0)
		return cfgerr(err, errsz, "%s: sample window must be >= 0", c->name);
	F->window = F->n_parts > 1 ? c->window_ns : 0;
	if (F->n_parts > 1 && !all_seq && c->window_ns == 0)
		return cfgerr(err, errsz,
		              "%s: gauges span %u messages without a counter in each, so a sample window "
		              "is needed (the rate of message %s on its bus)",
		              c->name, F->n_parts, ds->db->messages[F->part[0].msg].name);
	for (int k = 0; k < 6; k++) {
		snprintf(field, sizeof field, "gauge[%d]", k);
		if ((rc = set_saturation(ds, &F->g[k], &c->chk, c->name, field, err, errsz)))
			return rc;
	}
	if ((rc = set_checks(ds, &c->chk, CD_DEV_FT, i, err, errsz)))
		return rc;
	if (c->chk.stuck_ns < 0)
		return cfgerr(err, errsz, "%s: stuck time must be >= 0", c->name);
	F->stuck_ns = c->chk.stuck_ns;
	if (!isfinite(c->chk.gauge_limit) || c->chk.gauge_limit < 0)
		return cfgerr(err, errsz, "%s: gauge limit must be finite and >= 0 (0: off)", c->name);
	F->gauge_limit = c->chk.gauge_limit;
	memcpy(F->C, c->calib, sizeof F->C);
	memcpy(F->zero, c->zero, sizeof F->zero);
	memcpy(F->bias, c->bias, sizeof F->bias);
	F->out.stale = true;
	return 0;
}

/* ---- 1-axis torque sensors */

static int torque_init(cd_devset *ds, dev_head *d, const void *cfg, unsigned i, char *err, size_t errsz)
{
	const cd_torque_config *c = cfg;
	torque                 *T = (torque *)d;
	int                     rc;
	if ((rc = set_name(ds, CD_DEV_TORQUE, i, c->name, err, errsz)))
		return rc;
	if (c->tau.message[0] == '\0')
		return cfgerr(err, errsz, "%s: tau: signal required", c->name);
	if ((rc = resolve(ds, &c->tau, CD_Q_TORQUE, true, c->name, "tau", &T->r, err, errsz)) ||
	    (rc = subscribe(ds, T->r.msg, CD_DEV_TORQUE, i, err, errsz)) ||
	    (rc = set_device_counter(ds, d, &c->seq, T->r.msg, err, errsz)))
		return rc;
	if (!isfinite(c->scale) || !isfinite(c->bias))
		return cfgerr(err, errsz, "%s: scale/bias must be finite", c->name);
	if ((rc = set_saturation(ds, &T->r, &c->chk, c->name, "tau", err, errsz)) ||
	    (rc = set_checks(ds, &c->chk, CD_DEV_TORQUE, i, err, errsz)))
		return rc;
	T->scale = c->scale == 0.0 ? 1.0 : c->scale;
	T->bias = c->bias;
	T->out.stale = true;
	return 0;
}

/* ---- the set */

static void    joint_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first);
static void    ft_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first);
static void    torque_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first);
static uint8_t joint_update(dev_head *d, int64_t now);
static uint8_t ft_update(dev_head *d, int64_t now);
static uint8_t torque_update(dev_head *d, int64_t now);

static const kind_ops kinds[CD_DEV_KINDS] = {
	[CD_DEV_JOINT] = { "joint", sizeof(joint), sizeof(cd_joint_config), joint_init, joint_feed,
	                   joint_update },
	[CD_DEV_FT] = { "ft", sizeof(ft), sizeof(cd_ft_config), ft_init, ft_feed, ft_update },
	[CD_DEV_TORQUE] = { "torque", sizeof(torque), sizeof(cd_torque_config), torque_init, torque_feed,
	                    torque_update },
};

const char *cd_dev_kind_name(cd_dev_kind kind)
{
	return (unsigned)kind < CD_DEV_KINDS ? kinds[kind].name : "?";
}

void cd_devset_config_init(cd_devset_config *cfg)
{
	memset(cfg, 0, sizeof *cfg);
}

static int32_t msg_index(const cd_devset *ds, const char *name)
{
	const cd_dbc_message *m = cd_dbc_find_message(ds->db, name);
	return m ? (int32_t)(m - ds->db->messages) : -1;
}

/* Receive options per message: masks, shorter frames, the SYNC time base. */
static int setup_messages(cd_devset *ds, const cd_devset_config *cfg, char *err, size_t errsz)
{
	unsigned nmask = 0;
	for (unsigned k = 0; k < cfg->n_msg; k++)
		nmask += cfg->msg[k].id_mask != 0;
	if (nmask && !(ds->mk = calloc(nmask, sizeof *ds->mk)))
		return -ENOMEM;
	for (unsigned k = 0; k < cfg->n_msg; k++) {
		const cd_msg_opts *o = &cfg->msg[k];
		int32_t            mi = msg_index(ds, o->message);
		if (mi < 0)
			return cfgerr(err, errsz, "message '%s' not in %s", o->message, ds->db->source);
		const cd_dbc_message *m = &ds->db->messages[mi];
		msgslot              *sl = &ds->ms[mi];
		if (o->bus >= CD_DEVSET_MAX_BUSES)
			return cfgerr(err, errsz, "message '%s': bus %u beyond %d", o->message, o->bus,
			              CD_DEVSET_MAX_BUSES - 1);
		if (o->min_len > m->len)
			return cfgerr(err, errsz, "message '%s': shortest length %u above its DBC length %u",
			              o->message, o->min_len, m->len);
		sl->min_len = o->min_len < m->len ? o->min_len : 0;
		if (o->on_sync && o->window_ns <= 0)
			return cfgerr(err, errsz, "message '%s': sampled on SYNC needs its period (> 0)",
			              o->message);
		sl->on_sync = o->on_sync;
		sl->sync_window = o->window_ns;
		if (o->id_mask) {
			uint32_t full = m->ext ? CD_EFF_MASK : CD_SFF_MASK;
			if ((o->id_mask & ~full) || (m->id & ~o->id_mask & full) != 0)
				return cfgerr(err, errsz,
				              "message '%s': id mask 0x%X must be within the id's bits and keep "
				              "every bit set in its id 0x%X",
				              o->message, o->id_mask, m->id);
			ds->mk[ds->n_mk++] = (masked){ mi, o->id_mask, m->id & o->id_mask, m->ext };
		}
	}
	return 0;
}

/* Packets: their parts, offsets, header and checksum. */
static int setup_packets(cd_devset *ds, const cd_devset_config *cfg, char *err, size_t errsz)
{
	if (!cfg->n_packet)
		return 0;
	if (cfg->n_packet > INT16_MAX || !(ds->pk = calloc(cfg->n_packet, sizeof *ds->pk)))
		return -ENOMEM;
	for (unsigned k = 0; k < cfg->n_packet; k++) {
		const cd_packet_cfg *c = &cfg->packet[k];
		packet              *P = &ds->pk[k];
		P->msg = msg_index(ds, c->message);
		if (P->msg < 0)
			return cfgerr(err, errsz, "packet '%s': message not in %s", c->message, ds->db->source);
		if (c->n_parts < 1 || c->n_parts > CD_PACKET_MAX_PARTS)
			return cfgerr(err, errsz, "packet '%s': 1..%d parts, got %u", c->message,
			              CD_PACKET_MAX_PARTS, c->n_parts);
		if (c->n_header > CD_PACKET_MAX_HEADER || c->window_ns <= 0)
			return cfgerr(err, errsz, "packet '%s': at most %d header bytes and a window > 0",
			              c->message, CD_PACKET_MAX_HEADER);
		unsigned off = 0;
		for (unsigned p = 0; p < c->n_parts; p++) {
			int32_t mi = msg_index(ds, c->part[p]);
			if (mi < 0)
				return cfgerr(err, errsz, "packet '%s': part '%s' not in %s", c->message,
				              c->part[p], ds->db->source);
			if (mi == P->msg)
				return cfgerr(err, errsz, "packet '%s': a part of itself", c->message);
			if (ds->ms[mi].packet >= 0 && ds->ms[mi].packet != (int16_t)k)
				return cfgerr(err, errsz, "packet '%s': message '%s' is already a part of packet '%s'",
				              c->message, c->part[p],
				              ds->db->messages[ds->pk[ds->ms[mi].packet].msg].name);
			ds->ms[mi].packet = (int16_t)k;
			P->part[p] = mi;
			P->off[p] = (uint8_t)off;
			off += ds->db->messages[mi].len;
		}
		const cd_dbc_message *m = &ds->db->messages[P->msg];
		if (off != m->len)
			return cfgerr(err, errsz, "packet '%s': its parts have %u bytes, its DBC message %u",
			              c->message, off, m->len);
		unsigned csum_len = c->checksum == CD_CSUM_SUM16BE || c->checksum == CD_CSUM_SUM16LE ? 2
		                    : c->checksum != CD_CSUM_NONE                                 ? 1
		                                                                                  : 0;
		if (c->n_header + csum_len > off || c->n_header > ds->db->messages[P->part[0]].len)
			return cfgerr(err, errsz, "packet '%s': header and checksum do not fit", c->message);
		P->n_parts = c->n_parts;
		memcpy(P->header, c->header, c->n_header);
		P->n_header = c->n_header;
		P->csum = c->checksum;
		P->window = c->window_ns;
		P->buf.id = m->id;
		P->buf.len = m->len;
		P->buf.flags = (uint8_t)((m->ext ? CD_FRAME_EFF : 0) | (m->fd ? CD_FRAME_FD : 0));
		ds->n_pk++;
	}
	return 0;
}

/* CANopen nodes: the devices they are (after the devices). */
static int setup_nodes(cd_devset *ds, const cd_devset_config *cfg, char *err, size_t errsz)
{
	for (unsigned b = 0; b < CD_DEVSET_MAX_BUSES; b++) {
		ds->sync_id[b] = cfg->sync_id[b];
		if (cfg->sync_id[b] > CD_SFF_MASK)
			return cfgerr(err, errsz, "bus %u: SYNC id 0x%X beyond 11 bits", b, cfg->sync_id[b]);
		for (unsigned i = 0; i < 128; i++)
			ds->node_of[b][i] = -1;
	}
	if (!cfg->n_node)
		return 0;
	if (cfg->n_node > 1024 || !(ds->node = calloc(cfg->n_node, sizeof *ds->node)))
		return -ENOMEM;
	for (unsigned k = 0; k < cfg->n_node; k++) {
		const cd_node_cfg *c = &cfg->node[k];
		node              *N = &ds->node[k];
		cd_dev_kind        kind;
		unsigned           i;
		if (c->bus >= CD_DEVSET_MAX_BUSES || c->node < 1 || c->node > 127)
			return cfgerr(err, errsz, "node %u on bus %u: expected node 1..127 on bus 0..%d", c->node,
			              c->bus, CD_DEVSET_MAX_BUSES - 1);
		if (ds->node_of[c->bus][c->node] >= 0)
			return cfgerr(err, errsz, "node %u on bus %u given twice", c->node, c->bus);
		if (cd_devset_lookup(ds, c->device, &kind, &i) < 0)
			return cfgerr(err, errsz, "node %u: device '%s' is not configured", c->node, c->device);
		dev_head *d = dev_at(ds, kind, i);
		if (d->node >= 0)
			return cfgerr(err, errsz, "%s: two CANopen nodes", d->name);
		if (c->heartbeat_ns < 0)
			return cfgerr(err, errsz, "%s: heartbeat period must be >= 0", d->name);
		d->node = (int16_t)k;
		N->bus = c->bus;
		N->id = c->node;
		N->kind = (uint8_t)kind;
		N->dev = (uint16_t)i;
		N->hb_period = c->heartbeat_ns;
		N->s.state = 255;
		ds->node_of[c->bus][c->node] = (int16_t)k;
		ds->n_node++;
	}
	return 0;
}

int cd_devset_init(cd_devset **out, const cd_dbc *db, const cd_devset_config *cfg, char *err, size_t errsz)
{
	/* The configuration's arrays, by kind. */
	const void *const cfgs[CD_DEV_KINDS] = {
		[CD_DEV_JOINT] = cfg->joint,
		[CD_DEV_FT] = cfg->ft,
		[CD_DEV_TORQUE] = cfg->torque,
	};
	const unsigned n[CD_DEV_KINDS] = {
		[CD_DEV_JOINT] = cfg->n_joint,
		[CD_DEV_FT] = cfg->n_ft,
		[CD_DEV_TORQUE] = cfg->n_torque,
	};
	int rc = 0;
	*out = NULL;
	if (errsz)
		err[0] = '\0';
	cd_devset *ds = calloc(1, sizeof *ds);
	if (!ds)
		return -ENOMEM;
	ds->db = db;
	ds->val = calloc(db->n_signals ? db->n_signals : 1, sizeof *ds->val);
	ds->vst = calloc(db->n_signals ? db->n_signals : 1, sizeof *ds->vst);
	ds->ms = calloc(db->n_messages ? db->n_messages : 1, sizeof *ds->ms);
	if (!ds->val || !ds->vst || !ds->ms) {
		rc = -ENOMEM;
		goto fail;
	}
	for (uint32_t k = 0; k < db->n_messages; k++) {
		ds->ms[k].seq_sig = -1;
		ds->ms[k].packet = -1;
	}
	if ((rc = setup_messages(ds, cfg, err, errsz)) || (rc = setup_packets(ds, cfg, err, errsz)))
		goto fail;
	for (unsigned k = 0; k < CD_DEV_KINDS; k++) {
		if (n[k] > UINT16_MAX || (n[k] && !cfgs[k])) {
			rc = cfgerr(err, errsz, "%u %s devices given (at most %u, and a list)", n[k],
			            kinds[k].name, UINT16_MAX);
			goto fail;
		}
		if (!(ds->dev[k] = calloc(n[k] ? n[k] : 1, kinds[k].size))) {
			rc = -ENOMEM;
			goto fail;
		}
		for (unsigned i = 0; i < n[k]; i++) {
			const char *c = (const char *)cfgs[k] + (size_t)i * kinds[k].cfg_size;
			dev_at(ds, k, i)->node = -1;
			dev_at(ds, k, i)->stale = true;
			if ((rc = kinds[k].init(ds, dev_at(ds, k, i), c, i, err, errsz)))
				goto fail;
			ds->n[k]++;
		}
	}
	/* A part's frames go to its packet only. */
	for (uint32_t k = 0; k < db->n_messages; k++)
		if (ds->ms[k].packet >= 0 && ds->ms[k].n_subs) {
			rc = cfgerr(err, errsz, "%s: message '%s' is a part of packet '%s': use the packet's signals",
			            dev_at(ds, ds->ms[k].subs[0].kind, ds->ms[k].subs[0].dev)->name,
			            db->messages[k].name, db->messages[ds->pk[ds->ms[k].packet].msg].name);
			goto fail;
		}
	if ((rc = setup_nodes(ds, cfg, err, errsz)))
		goto fail;
	*out = ds;
	return 0;
fail:
	cd_devset_free(ds);
	return rc;
}

void cd_devset_free(cd_devset *ds)
{
	if (!ds)
		return;
	for (unsigned k = 0; k < CD_DEV_KINDS; k++)
		free(ds->dev[k]);
	free(ds->val);
	free(ds->vst);
	free(ds->ms);
	free(ds->pk);
	free(ds->node);
	free(ds->mk);
	free(ds);
}

/* ------------------------------------------------------------- RT path */

/* Reads the status signal of a device from the frame being fed. */
static void feed_status(cd_devset *ds, checks *ck, int32_t msg, uint32_t first)
{
	/* State in the identifier: the frame's own bits, every frame. */
	uint32_t idbits = ds->cur_id & ck->id_mask;
	if (ck->status.msg != msg) {
		if (ck->id_mask)
			ck->status_bits = (ck->status_bits & ck->fault_mask) | idbits;
		return;
	}
	uint32_t gi = first + ck->status.sig;
	if (!(ds->vst[gi] & CD_SIG_PRESENT))
		return;
	double   v = ds->val[gi];
	uint64_t raw = v >= 0 && v < 18446744073709551616.0 ? (uint64_t)v : ~0ull;
	ck->status_bits = (uint32_t)(raw & ck->fault_mask) | idbits;
}

/* Position against the integral of velocity: d = Δq - (v_prev + v)/2 Δt per
 * position sample, summed with a memory of pv_tau_s (e <- e exp(-Δt/τ) + d),
 * so a steady velocity error v_err settles at about v_err τ. Quantization of
 * q telescopes out of the sum; a gap longer than 100 ms restarts it.
 * Δt is the sender's sampling period times the cycles the frame's counter
 * advanced (1 without a counter), not the spacing of the receive stamps:
 * stamps jitter (a delayed softirq, a busy host) and frames that queued up
 * arrive in a burst, while their content keeps the sender's timing. Without
 * a configured period the stamps are used. */
static void pv_update(joint *J, double q, double v, int64_t t, uint64_t cycles)
{
	if (J->pv_tol <= 0 && J->acc_lim <= 0)
		return;
	/* With the sender's period the frame counter says how far apart two
	 * samples are, whatever their stamps: frames drained in a burst can
	 * share one (a coarse or clamped receive stamp), and skipping them
	 * would compare the next sample over several periods with one period's
	 * Δt. Without it the stamps are the only clock: the same instant again
	 * has nothing to compare. */
	const bool by_period = J->period_ns > 0;
	if (!by_period && J->pv_have && t == J->pv_t)
		return;
	if (J->pv_have && (by_period ? t >= J->pv_t : t > J->pv_t) && t - J->pv_t < 100000000) {
		double dt = by_period ? (double)J->period_ns * 1e-9 * (double)(cycles ? cycles : 1)
		                 : (double)(t - J->pv_t) * 1e-9;
		bool   bad = false;
		if (J->pv_tol > 0) {
			double d = (q - J->pv_q) - 0.5 * (v + J->pv_v) * dt;
			/* dt is the sender's period nearly always: its decay is kept. */
			if (dt != J->pv_decay_dt) {
				J->pv_decay_dt = dt;
				J->pv_decay = exp(-dt / J->pv_tau_s);
			}
			J->pv_e = J->pv_e * J->pv_decay + d;
			bad = fabs(J->pv_e) > J->pv_tol || (J->pv_bad && fabs(J->pv_e) >= 0.5 * J->pv_tol);
		}
		/* The leaky sum needs a few samples to pass its tolerance; the
		 * detection residuals see a velocity glitch within one tick (the
		 * momentum M q̇ jumps). A departure from the last plausible
		 * velocity faster than any motor or impact gives is caught at its
		 * first sample, before the step uses it, and held until the
		 * velocity is plausible again (by then the sum has its say).
		 * Only with the sender's period: receive stamps bunch up in a
		 * burst, and Δv over a microsecond would look like a glitch. */
		if (J->acc_lim > 0 && by_period) {
			J->acc_dt += dt;
			if (fabs(v - J->acc_v) > J->acc_lim * J->acc_dt) {
				bad = true;
			} else {
				J->acc_v = v;
				J->acc_dt = 0;
			}
		}
		J->pv_bad = bad;
	} else {
		/* First sample, a gap, or time going backwards (a replayed log's
		 * next run): start comparing afresh. */
		J->pv_e = 0;
		J->pv_bad = false;
		J->acc_v = v;
		J->acc_dt = 0;
	}
	J->pv_have = true;
	J->pv_q = q;
	J->pv_v = v;
	J->pv_t = t;
}

/* The sender's clock advances by its period for every cycle the counter
 * moved: frames that queued up and arrive in a burst, or a sender that fell
 * behind and catches up, keep the spacing they were sampled with, which
 * their receive stamps lose. */
static void clock_advance(const cd_devset *ds, joint *J)
{
	const msgslot *m = &ds->ms[J->r[0].msg];
	if (m->seq_sig < 0 || J->period_ns <= 0)
		return;
	J->clock_ns += J->period_ns * (int64_t)(J->clock_ns && m->cur_cycles ? m->cur_cycles : 1);
}

static void joint_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first)
{
	joint *J = (joint *)d;
	double v[3];
	bool   sat[3] = { false, false, false };
	uint8_t got = 0;
	for (int k = 0; k < 3; k++) {
		if (J->r[k].msg != msg)
			continue;
		uint32_t gi = first + J->r[k].sig;
		uint8_t  st = ds->vst[gi];
		if (!(st & CD_SIG_PRESENT))
			continue;
		if (st & CD_SIG_OUT_RANGE) {
			J->h.st.out_of_range++;
			J->pend = 0; /* this sample cannot complete */
			continue;
		}
		v[k] = ds->val[gi] * J->r[k].si;
		if (!isfinite(v[k])) {
			J->h.st.non_finite++;
			J->pend = 0;
			continue;
		}
		if (k > 0)
			sat[k] = saturated(&J->r[k], ds->val[gi]);
		got |= (uint8_t)(1u << k);
	}
	if (!got)
		return;
	if (!J->window) {
		/* One message: its signals are one sample. */
		for (int k = 0; k < 3; k++)
			if (got & (1u << k)) {
				J->v[k].v = v[k];
				J->v[k].t_ns = t;
				if (k > 0)
					J->sat_k[k] = sat[k];
			}
		J->h.ck.sat_now = J->sat_k[1] || J->sat_k[2];
		if (got & 1u) {
			J->h.st.samples++;
			pv_update(J, J->v[0].v, J->v[1].v, t, ds->ms[msg].cur_cycles);
			clock_advance(ds, J);
		}
		return;
	}
	/* Several messages: a sample is its parts within one window, each
	 * once; a part twice or too late tears the one being assembled. */
	if (J->pend && ((J->pend & got) || t - J->pend_t0 > J->window || t < J->pend_t0)) {
		J->h.st.torn++;
		J->pend = 0;
	}
	if (!J->pend)
		J->pend_t0 = t;
	for (int k = 0; k < 3; k++)
		if (got & (1u << k)) {
			J->pv[k].v = v[k];
			J->pv[k].t_ns = t;
			J->pend_sat[k] = sat[k];
		}
	J->pend |= got;
	if (J->pend != J->need)
		return;
	for (int k = 0; k < 3; k++)
		if (J->need & (1u << k)) {
			J->v[k] = J->pv[k];
			if (k > 0)
				J->sat_k[k] = J->pend_sat[k];
		}
	J->pend = 0;
	J->h.ck.sat_now = J->sat_k[1] || J->sat_k[2];
	J->h.st.samples++;
	pv_update(J, J->v[0].v, J->v[1].v, J->v[0].t_ns, ds->ms[J->r[0].msg].cur_cycles);
	clock_advance(ds, J);
}

/* Rated range: the gains are chosen so that a full-scale load uses a known
 * share of the ADC's counts (the reference rig: at most about 250 000 of
 * ±524 287, any single axis); a gauge reading far beyond that is no load the
 * calibration covers: a broken bridge or a drifted offset sitting short of
 * the rail, where the saturation check does not look. gz: after the zero. */
static bool ft_beyond_rated(const ft *F, const double gz[6])
{
	if (F->gauge_limit <= 0)
		return false;
	for (int k = 0; k < 6; k++)
		if (!(fabs(gz[k]) <= F->gauge_limit))
			return true;
	return false;
}

static void ft_complete(ft *F, const double g[6], int64_t t, uint64_t seq)
{
	double gz[6], w[6];
	bool   same = F->have_g, sat = false;
	for (int k = 0; k < 6; k++) {
		if (g[k] != F->last_g[k])
			same = false;
		F->last_g[k] = g[k];
		sat = sat || saturated(&F->g[k], g[k] / F->g[k].si);
	}
	F->h.ck.sat_now = sat;
	if (!same) {
		F->changed_t = t;
		F->same_samples = 0;
	} else {
		F->same_samples++;
	}
	F->have_g = true;
	for (int k = 0; k < 6; k++)
		gz[k] = g[k] - F->zero[k];
	F->over_now = ft_beyond_rated(F, gz);
	for (int r = 0; r < 6; r++) {
		double a = 0.0;
		for (int k = 0; k < 6; k++)
			a += F->C[r][k] * gz[k];
		w[r] = a;
	}
	for (int r = 0; r < 6; r++)
		if (!isfinite(w[r])) {
			F->h.st.non_finite++;
			return;
		}
	if (F->tare_n) {
		for (int r = 0; r < 6; r++)
			F->tare_sum[r] += w[r];
		if (++F->tare_k >= F->tare_n) {
			for (int r = 0; r < 6; r++)
				F->bias[r] = F->tare_sum[r] / F->tare_k;
			F->tare_n = F->tare_k = 0;
		}
	}
	for (int r = 0; r < 6; r++) {
		F->out.w[r] = w[r] - F->bias[r];
		F->out.g[r] = gz[r];
	}
	F->out.t_ns = t;
	F->out.seq = (uint32_t)seq;
	F->h.st.samples++;
}

static void ft_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first)
{
	ft      *F = (ft *)d;
	unsigned p;
	for (p = 0; p < F->n_parts; p++)
		if (F->part[p].msg == msg)
			break;
	if (p == F->n_parts)
		return;
	uint8_t mask = F->part[p].gauges;
	double  g[6];
	for (int k = 0; k < 6; k++) {
		if (!(mask & (1u << k)))
			continue;
		uint32_t gi = first + F->g[k].sig;
		uint8_t  st = ds->vst[gi];
		if (!(st & CD_SIG_PRESENT))
			return; /* muxed away: this frame does not carry the gauges */
		if (st & CD_SIG_OUT_RANGE) {
			F->h.st.out_of_range++;
			F->have = 0; /* the set cannot complete */
			return;
		}
		g[k] = ds->val[gi] * F->g[k].si;
	}
	const msgslot *m = &ds->ms[msg];
	const bool     part_seq = m->seq_sig >= 0;
	uint64_t       seq = part_seq ? m->cur_seq : 0;
	if (F->n_parts == 1) {
		ft_complete(F, g, t, seq);
		return;
	}
	/* Counters compare where both sides have one (a device may number
	 * only its last frame); the window holds for every part. */
	bool other_cycle = part_seq && F->pend_seq_set && seq != F->pending_seq;
	bool too_late = F->window && (t - F->pt0 > F->window || t < F->pt0);
	bool dropped = F->have != 0;
	if (F->have && (other_cycle || too_late)) {
		/* Parts of different cycles: drop what was collected, never mix. */
		F->h.st.torn++;
		F->have = 0;
	} else if (F->have & (1u << p)) {
		/* The same part twice for one set: it is ambiguous. */
		F->h.st.torn++;
		F->have = 0;
	} else {
		dropped = false;
	}
	/* Paired by time, a set begins with its first part (the response's
	 * first frame): a later part alone belongs to a set already lost. */
	if (!F->have && p != 0 && F->window) {
		if (!dropped)
			F->h.st.torn++;
		return;
	}
	if (!F->have) {
		F->pend_seq_set = false;
		F->pending_seq = 0;
		F->pt = F->pt0 = t;
	}
	if (part_seq && !F->pend_seq_set) {
		F->pending_seq = seq;
		F->pend_seq_set = true;
	}
	F->have |= (uint8_t)(1u << p);
	for (int k = 0; k < 6; k++)
		if (mask & (1u << k))
			F->pg[k] = g[k];
	if (t > F->pt)
		F->pt = t;
	if (F->have == (uint8_t)((1u << F->n_parts) - 1)) {
		ft_complete(F, F->pg, F->pt, F->pending_seq);
		F->have = 0;
	}
}

static void torque_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first)
{
	torque *T = (torque *)d;
	if (T->r.msg != msg)
		return;
	uint32_t gi = first + T->r.sig;
	uint8_t  st = ds->vst[gi];
	if (!(st & CD_SIG_PRESENT))
		return;
	if (st & CD_SIG_OUT_RANGE) {
		T->h.st.out_of_range++;
		return;
	}
	double v = ds->val[gi] * T->r.si * T->scale - T->bias;
	if (!isfinite(v)) {
		T->h.st.non_finite++;
		return;
	}
	T->h.ck.sat_now = saturated(&T->r, ds->val[gi]);
	T->out.tau.v = v;
	T->out.tau.t_ns = t;
	T->h.st.samples++;
}

/* Boot-up, heartbeat and EMCY of a configured CANopen node (CiA 301: COB-ID
 * 0x700 + node carries the NMT state, 0 = boot-up; 0x080 + node the EMCY:
 * error code, little-endian, then the error register). Returns true when
 * the frame was one. */
static bool node_frame(cd_devset *ds, const cd_frame *f)
{
	uint32_t fn = f->id & 0x780, nid = f->id & 0x7F;
	if ((fn != 0x700 && fn != 0x080) || nid == 0)
		return false;
	int16_t k = ds->node_of[f->bus][nid];
	if (k < 0)
		return false;
	node *N = &ds->node[k];
	if (fn == 0x700) {
		if (f->len < 1)
			return false;
		uint8_t st = f->data[0] & 0x7F;
		N->s.state = st;
		N->s.heartbeats++;
		N->s.last_hb_ns = f->t_ns;
		if (st == 0) {
			/* A node that boots has forgotten its faults and its start. */
			N->s.boots++;
			N->s.emcy_code = 0;
			N->s.emcy_reg = 0;
			dev_at(ds, N->kind, N->dev)->st.boots++;
		}
		return true;
	}
	if (f->len < 3)
		return false;
	N->s.emcy_code = (uint16_t)(f->data[0] | (f->data[1] << 8));
	N->s.emcy_reg = f->data[2];
	dev_at(ds, N->kind, N->dev)->st.emcy++;
	return true;
}

/* The last byte a signal occupies (its bits are contiguous in the codec's
 * linear numbering, whatever its byte order). */
static unsigned last_byte(const cd_dbc_signal *g)
{
	return (unsigned)(g->lin_first + g->length - 1u) >> 3;
}

static int feed_message(cd_devset *ds, const cd_dbc_message *m, const cd_frame *f);

/* A frame of a packet's part: appended in order; the complete packet, its
 * header and checksum right, is fed as its own message. */
static int packet_feed(cd_devset *ds, packet *P, int32_t mi, const cd_frame *f)
{
	const cd_dbc_message *pm = &ds->db->messages[mi];
	if (f->len != pm->len || (f->flags & CD_FRAME_RTR) || !(f->flags & CD_FRAME_FD) != !pm->fd) {
		if (f->len != pm->len)
			ds->st.bad_len++;
		else
			ds->st.bad_kind++;
		return f->len != pm->len ? -EMSGSIZE : -EPROTO;
	}
	ds->st.used++;
	if (P->next && (P->part[P->next] != mi || f->t_ns - P->t0 > P->window || f->t_ns < P->t0)) {
		ds->st.torn_packets++; /* a part missing, late, or out of order */
		P->next = 0;
	}
	if (P->next == 0) {
		if (P->part[0] != mi || memcmp(f->data, P->header, P->n_header) != 0) {
			ds->st.torn_packets++; /* the middle of a packet whose start was not seen */
			return 1;
		}
		P->t0 = f->t_ns;
	}
	memcpy(P->buf.data + P->off[P->next], f->data, f->len);
	if (++P->next < P->n_parts)
		return 1;
	P->next = 0;
	const unsigned n = P->buf.len;
	const uint8_t *d = P->buf.data;
	bool           ok = true;
	uint32_t       sum = 0;
	switch (P->csum) {
	case CD_CSUM_NONE:
		break;
	case CD_CSUM_SUM16BE:
	case CD_CSUM_SUM16LE:
		for (unsigned i = 0; i + 2 < n; i++)
			sum += d[i];
		ok = (sum & 0xFFFF) == (P->csum == CD_CSUM_SUM16BE ? (uint32_t)(d[n - 2] << 8 | d[n - 1])
		                                                   : (uint32_t)(d[n - 1] << 8 | d[n - 2]));
		break;
	case CD_CSUM_SUM8:
		for (unsigned i = 0; i + 1 < n; i++)
			sum += d[i];
		ok = (sum & 0xFF) == d[n - 1];
		break;
	case CD_CSUM_XOR8:
		for (unsigned i = 0; i + 1 < n; i++)
			sum ^= d[i];
		ok = sum == d[n - 1];
		break;
	}
	if (!ok) {
		ds->st.bad_packets++;
		return -EBADMSG;
	}
	/* The packet's time is its first part's: the sample was taken before
	 * any of it was sent. */
	P->buf.t_ns = P->t0;
	P->buf.bus = f->bus;
	return feed_message(ds, &ds->db->messages[P->msg], &P->buf);
}

int cd_devset_feed(cd_devset *ds, const cd_frame *f)
{
	ds->st.frames++;
	if (f->flags & CD_FRAME_ERR) {
		ds->st.bad_kind++;
		return -EPROTO;
	}
	/* The CANopen protocol's own frames come before the DBC's messages. */
	if (!(f->flags & (CD_FRAME_EFF | CD_FRAME_FD | CD_FRAME_RTR)) && f->bus < CD_DEVSET_MAX_BUSES) {
		if (f->id == ds->sync_id[f->bus] && f->id) {
			ds->sync_t[f->bus] = f->t_ns;
			ds->st.syncs++;
			ds->st.used++;
			return 1;
		}
		if (ds->n_node && node_frame(ds, f)) {
			ds->st.used++;
			return 1;
		}
	}
	const bool            ext = (f->flags & CD_FRAME_EFF) != 0;
	const cd_dbc_message *m = cd_dbc_find(ds->db, f->id, ext);
	for (unsigned k = 0; !m && k < ds->n_mk; k++)
		if (ds->mk[k].ext == ext && (f->id & ds->mk[k].mask) == ds->mk[k].want)
			m = &ds->db->messages[ds->mk[k].msg];
	if (!m) {
		ds->st.unknown_id++;
		return 0;
	}
	int32_t mi = (int32_t)(m - ds->db->messages);
	if (ds->ms[mi].packet >= 0)
		return packet_feed(ds, &ds->pk[ds->ms[mi].packet], mi, f);
	if (ds->ms[mi].n_subs == 0) {
		ds->st.unused_id++;
		return 0;
	}
	return feed_message(ds, m, f);
}

/* Decodes a frame of message m once and hands it to every device using it. */
static int feed_message(cd_devset *ds, const cd_dbc_message *m, const cd_frame *f)
{
	int32_t  mi = (int32_t)(m - ds->db->messages);
	msgslot *slot = &ds->ms[mi];
	int      n;
	if (f->len < m->len && slot->min_len && f->len >= slot->min_len) {
		/* A shorter frame: what it carries is decoded, the rest absent. */
		cd_frame pad = *f;
		memset(pad.data + f->len, 0, sizeof pad.data - f->len);
		pad.len = m->len;
		n = cd_dbc_decode(m, ds->db, &pad, ds->val + m->first_signal, ds->vst + m->first_signal, NULL);
		const cd_dbc_signal *sg = cd_dbc_signals(ds->db, m);
		for (uint32_t k = 0; n >= 0 && k < m->n_signals; k++)
			if (last_byte(&sg[k]) >= f->len)
				ds->vst[m->first_signal + k] = 0;
	} else {
		n = cd_dbc_decode(m, ds->db, f, ds->val + m->first_signal, ds->vst + m->first_signal, NULL);
	}
	if (n < 0) {
		if (n == -EMSGSIZE)
			ds->st.bad_len++;
		else
			ds->st.bad_kind++;
		return n;
	}
	ds->st.used++;
	if (slot->seq_sig >= 0) {
		uint64_t raw = 0;
		if (ds->vst[m->first_signal + slot->seq_sig] & CD_SIG_PRESENT)
			cd_signal_raw(&ds->db->signals[m->first_signal + slot->seq_sig], f->data, f->len, &raw);
		uint64_t mask = slot->seq_bits >= 64 ? ~0ull : ((1ull << slot->seq_bits) - 1);
		raw &= mask;
		bool repeat = false;
		slot->cur_cycles = 1;
		if (slot->have_seq) {
			uint64_t d = (raw - slot->last_seq) & mask;
			if (d == 0)
				slot->repeats++, repeat = true;
			else if (d > 1)
				slot->gaps += d - 1;
			slot->cur_cycles = d ? d : 1;
		}
		slot->have_seq = true;
		slot->last_seq = raw;
		slot->cur_seq = raw;
		/* The same counter again is the previous sample again (a hub
		 * repeating itself): not new data, so it must not look fresh. */
		if (repeat)
			return 1;
	}
	/* A synchronous PDO was sampled at its SYNC, not when it arrived. */
	int64_t t = f->t_ns;
	if (slot->on_sync) {
		int64_t ts = f->bus < CD_DEVSET_MAX_BUSES ? ds->sync_t[f->bus] : 0;
		if (ts > 0 && t >= ts && t - ts <= slot->sync_window)
			t = ts;
		else
			ds->st.late_sync++;
	}
	ds->cur_id = f->id;
	for (unsigned k = 0; k < slot->n_subs; k++) {
		const sub *s = &slot->subs[k];
		dev_head  *d = dev_at(ds, s->kind, s->dev);
		feed_status(ds, &d->ck, mi, m->first_signal);
		kinds[s->kind].feed(ds, d, mi, t, m->first_signal);
	}
	return 1;
}

void cd_devset_sync(cd_devset *ds, unsigned bus, int64_t t_ns)
{
	if (bus < CD_DEVSET_MAX_BUSES) {
		ds->sync_t[bus] = t_ns;
		ds->st.syncs++;
	}
}

static bool is_stale(const cd_value *v, int64_t max_age, int64_t now)
{
	return v->t_ns == 0 || now - v->t_ns > max_age;
}

/* The most telling problem first: the device's own fault report, then the
 * value at its rail, then frozen gauges, then inconsistent joint data. */
static void set_problem(checks *ck, uint8_t p, uint8_t np, uint32_t nbits, cd_dev_stats *st)
{
	uint32_t bits = 0;
	if (ck->status_bits)
		p = CD_DEV_FAULT_BITS, bits = ck->status_bits;
	else if (np)
		p = np, bits = nbits;
	else if (ck->sat_now)
		p = CD_DEV_SATURATED;
	if (p && !ck->problem)
		st->fault_events++;
	ck->problem = p;
	ck->problem_bits = bits;
}

/* What a CANopen node says of its device: an EMCY in force, an NMT state
 * other than operational, a heartbeat that stopped. */
static uint8_t node_problem(const cd_devset *ds, const dev_head *d, int64_t now, uint32_t *bits)
{
	if (d->node < 0)
		return CD_DEV_OK;
	const node *N = &ds->node[d->node];
	if (N->s.emcy_code) {
		*bits = (uint32_t)N->s.emcy_code << 8 | N->s.emcy_reg;
		return CD_DEV_EMCY;
	}
	if (N->hb_period > 0) {
		if (N->s.last_hb_ns == 0 || now - N->s.last_hb_ns > 3 * N->hb_period)
			return CD_DEV_HEARTBEAT;
		if (N->s.state != 5) {
			*bits = N->s.state;
			return CD_DEV_NOT_OPERATIONAL;
		}
	}
	return CD_DEV_OK;
}

static uint8_t joint_update(dev_head *d, int64_t now_ns)
{
	joint  *J = (joint *)d;
	uint8_t s = 0;
	for (int k = 0; k < 3; k++)
		if (J->r[k].msg >= 0 && is_stale(&J->v[k], J->r[k].max_age, now_ns))
			s |= (uint8_t)(1u << k);
	if (s & ~J->stale)
		d->st.stale_events++;
	J->stale = s;
	d->stale = s != 0;
	return J->pv_bad ? CD_DEV_PV_MISMATCH : CD_DEV_OK;
}

static uint8_t ft_update(dev_head *d, int64_t now_ns)
{
	ft  *F = (ft *)d;
	bool s = F->out.t_ns == 0 || now_ns - F->out.t_ns > F->max_age;
	if (s && !F->out.stale)
		d->st.stale_events++;
	F->out.stale = s;
	d->stale = s;
	/* Frozen: identical gauges for stuck_ns, over at least two samples. */
	bool stuck =
	    F->stuck_ns > 0 && F->have_g && F->same_samples >= 2 && F->out.t_ns - F->changed_t >= F->stuck_ns;
	if (F->over_now)
		return CD_DEV_OVER_RANGE;
	return stuck ? CD_DEV_STUCK : CD_DEV_OK;
}

static uint8_t torque_update(dev_head *d, int64_t now_ns)
{
	torque *T = (torque *)d;
	bool    s = is_stale(&T->out.tau, T->r.max_age, now_ns);
	if (s && !T->out.stale)
		d->st.stale_events++;
	T->out.stale = s;
	d->stale = s;
	return CD_DEV_OK;
}

void cd_devset_update(cd_devset *ds, int64_t now_ns)
{
	for (unsigned k = 0; k < CD_DEV_KINDS; k++)
		for (unsigned i = 0; i < ds->n[k]; i++) {
			dev_head *d = dev_at(ds, k, i);
			uint32_t  nbits = 0;
			uint8_t   p = kinds[k].update(d, now_ns);
			uint8_t   np = node_problem(ds, d, now_ns, &nbits);
			set_problem(&d->ck, p, np, nbits, &d->st);
		}
}

unsigned cd_devset_count(const cd_devset *ds, cd_dev_kind kind)
{
	return (unsigned)kind < CD_DEV_KINDS ? ds->n[kind] : 0;
}

int cd_devset_joint(const cd_devset *ds, unsigned i, cd_joint_sample *out)
{
	if (i >= ds->n[CD_DEV_JOINT])
		return -EINVAL;
	const joint *J = (const joint *)dev_at(ds, CD_DEV_JOINT, i);
	out->q = J->v[0];
	out->dq = J->v[1];
	out->tau = J->v[2];
	out->stale = J->stale;
	out->problem = J->h.ck.problem;
	out->status_bits = J->h.ck.problem_bits;
	out->clock_ns = J->clock_ns;
	return 0;
}

bool cd_devset_joint_clocked(const cd_devset *ds, unsigned i)
{
	if (i >= ds->n[CD_DEV_JOINT])
		return false;
	const joint *J = (const joint *)dev_at(ds, CD_DEV_JOINT, i);
	return ds->ms[J->r[0].msg].seq_sig >= 0 && J->period_ns > 0;
}

int64_t cd_devset_joint_clock_wrap_ns(const cd_devset *ds, unsigned i)
{
	if (!cd_devset_joint_clocked(ds, i))
		return 0;
	const joint *J = (const joint *)dev_at(ds, CD_DEV_JOINT, i);
	unsigned bits = ds->ms[J->r[0].msg].seq_bits;
	if (bits >= 62 || J->period_ns > (INT64_MAX >> bits))
		return 0;
	return J->period_ns << bits;
}

int cd_devset_ft(const cd_devset *ds, unsigned i, cd_ft_sample *out)
{
	if (i >= ds->n[CD_DEV_FT])
		return -EINVAL;
	const ft *F = (const ft *)dev_at(ds, CD_DEV_FT, i);
	*out = F->out;
	out->problem = F->h.ck.problem;
	out->status_bits = F->h.ck.problem_bits;
	return 0;
}

int cd_devset_torque(const cd_devset *ds, unsigned i, cd_torque_sample *out)
{
	if (i >= ds->n[CD_DEV_TORQUE])
		return -EINVAL;
	const torque *T = (const torque *)dev_at(ds, CD_DEV_TORQUE, i);
	*out = T->out;
	out->problem = T->h.ck.problem;
	out->status_bits = T->h.ck.problem_bits;
	return 0;
}

int cd_devset_dev_stats(const cd_devset *ds, cd_dev_kind kind, unsigned i, cd_dev_stats *out)
{
	if ((unsigned)kind >= CD_DEV_KINDS || i >= ds->n[kind])
		return -EINVAL;
	const dev_head *d = dev_at(ds, kind, i);
	*out = d->st;
	/* A message's counter covers every device in it, whoever named it. */
	for (unsigned p = 0; p < d->n_seq_msg; p++) {
		const msgslot *m = &ds->ms[d->seq_msg[p]];
		if (m->seq_sig >= 0) {
			out->seq_gaps += m->gaps;
			out->seq_repeats += m->repeats;
		}
	}
	return 0;
}

void cd_devset_stats_get(const cd_devset *ds, cd_devset_stats *out)
{
	*out = ds->st;
}

int cd_devset_find(const cd_devset *ds, cd_dev_kind kind, const char *name)
{
	if ((unsigned)kind >= CD_DEV_KINDS)
		return -1;
	for (unsigned i = 0; i < ds->n[kind]; i++)
		if (strcmp(dev_at(ds, kind, i)->name, name) == 0)
			return (int)i;
	return -1;
}

int cd_devset_lookup(const cd_devset *ds, const char *name, cd_dev_kind *kind, unsigned *index)
{
	for (unsigned k = 0; k < CD_DEV_KINDS; k++) {
		int i = cd_devset_find(ds, (cd_dev_kind)k, name);
		if (i >= 0) {
			*kind = (cd_dev_kind)k;
			*index = (unsigned)i;
			return 0;
		}
	}
	return -1;
}

bool cd_devset_dev_stale(const cd_devset *ds, cd_dev_kind kind, unsigned i)
{
	if ((unsigned)kind >= CD_DEV_KINDS || i >= ds->n[kind])
		return true;
	return dev_at(ds, kind, i)->stale;
}

uint8_t cd_devset_dev_problem(const cd_devset *ds, cd_dev_kind kind, unsigned i, uint32_t *bits)
{
	if ((unsigned)kind >= CD_DEV_KINDS || i >= ds->n[kind])
		return CD_DEV_OK;
	const dev_head *d = dev_at(ds, kind, i);
	if (bits)
		*bits = d->ck.problem_bits;
	return d->ck.problem;
}

int cd_devset_node(const cd_devset *ds, unsigned k, cd_node_state *out)
{
	if (k >= ds->n_node)
		return -EINVAL;
	*out = ds->node[k].s;
	return 0;
}

unsigned cd_devset_node_count(const cd_devset *ds)
{
	return ds->n_node;
}

int cd_devset_ft_tare(cd_devset *ds, unsigned i, unsigned n)
{
	if (i >= ds->n[CD_DEV_FT] || n == 0)
		return -EINVAL;
	ft *F = (ft *)dev_at(ds, CD_DEV_FT, i);
	F->tare_n = n;
	F->tare_k = 0;
	for (int r = 0; r < 6; r++)
		F->tare_sum[r] = 0.0;
	return 0;
}

bool cd_devset_ft_taring(const cd_devset *ds, unsigned i)
{
	return i < ds->n[CD_DEV_FT] && ((const ft *)dev_at(ds, CD_DEV_FT, i))->tare_n != 0;
}

int cd_devset_ft_bias(const cd_devset *ds, unsigned i, double bias[6])
{
	if (i >= ds->n[CD_DEV_FT])
		return -EINVAL;
	memcpy(bias, ((const ft *)dev_at(ds, CD_DEV_FT, i))->bias, 6 * sizeof(double));
	return 0;
}
