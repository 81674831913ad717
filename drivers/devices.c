/* contactd drivers: joint modules, 6-axis F/T sensors, 1-axis torque sensors.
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
	uint32_t status_bits; /* fault bits of the last status seen */
	bool     sat_now;     /* the newest sample had a saturated value */
	uint8_t  problem;     /* CD_DEV_* as of the last update */
} checks;

typedef struct sub {
	uint8_t  kind; /* cd_dev_kind */
	uint16_t dev;
} sub;

typedef struct msgslot {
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
	double  pv_period_s;           /* the sender's period (0: use the stamps) */
	double  pv_decay_dt, pv_decay; /* exp(-dt/pv_tau_s) for the last dt (0: none) */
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
	int64_t  pt;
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
} ft;

typedef struct torque {
	dev_head         h;
	sigref           r;
	double           scale, bias;
	cd_torque_sample out;
} torque;

struct cd_devset {
	const cd_dbc   *db;
	double         *val; /* per DBC signal (global index) */
	uint8_t        *vst;
	msgslot        *ms;                /* per DBC message */
	char           *dev[CD_DEV_KINDS]; /* n[kind] devices of the kind's struct */
	unsigned        n[CD_DEV_KINDS];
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

static const unit_entry units[] = {
	{ "rad", CD_Q_ANGLE, 1.0 },
	{ "deg", CD_Q_ANGLE, M_PI / 180.0 },
	{ "mrad", CD_Q_ANGLE, 1e-3 },
	{ "urad", CD_Q_ANGLE, 1e-6 },
	{ "rad/s", CD_Q_ANG_VEL, 1.0 },
	{ "deg/s", CD_Q_ANG_VEL, M_PI / 180.0 },
	{ "rpm", CD_Q_ANG_VEL, 2.0 * M_PI / 60.0 },
	{ "mrad/s", CD_Q_ANG_VEL, 1e-3 },
	{ "Nm", CD_Q_TORQUE, 1.0 },
	{ "N.m", CD_Q_TORQUE, 1.0 },
	{ "N*m", CD_Q_TORQUE, 1.0 },
	{ "N m", CD_Q_TORQUE, 1.0 },
	{ "mNm", CD_Q_TORQUE, 1e-3 },
	{ "N", CD_Q_FORCE, 1.0 },
	{ "mN", CD_Q_FORCE, 1e-3 },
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

/* The units a quantity accepts, for an error message, into buf. */
static const char *quantity_units(cd_quantity q, char *buf, size_t size)
{
	size_t o = 0;
	buf[0] = '\0';
	for (size_t k = 0; k < sizeof units / sizeof units[0] && o < size; k++)
		if (units[k].q == q)
			o += (size_t)snprintf(buf + o, size - o, "%s%s", o ? ", " : "", units[k].u);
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
		              dev, field, c->signal, c->message, ds->db->source);
	if (q == SIG_COUNTER || q == SIG_STATUS) {
		if (s->val_type != CD_VAL_INT || s->mux != CD_MUX_NONE)
			return cfgerr(err, errsz, "%s: %s: %s '%s' must be a plain integer signal", dev,
			              field, q == SIG_COUNTER ? "counter" : "status", c->signal);
		r->si = 1.0;
	} else {
		r->si = cd_unit_si(s->unit, (cd_quantity)q);
		if (r->si == 0.0) {
			char list[96];
			return cfgerr(err, errsz, "%s: %s: signal '%s' has unit '%s', expected one of: %s",
			              dev, field, c->signal, s->unit,
			              quantity_units((cd_quantity)q, list, sizeof list));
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
	if (!isfinite(c->chk.accel_limit) || c->chk.accel_limit < 0)
		return cfgerr(err, errsz, "%s: accel_limit must be >= 0 (0: off)", c->name);
	if (c->chk.pv_period_ns < 0)
		return cfgerr(err, errsz, "%s: position/velocity period must be >= 0", c->name);
	J->acc_lim = c->chk.accel_limit;
	J->pv_tol = c->chk.pv_tolerance;
	J->pv_tau_s = (double)c->chk.pv_window_ns * 1e-9;
	J->pv_period_s = (double)c->chk.pv_period_ns * 1e-9;
	J->stale = 7;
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
	for (unsigned p = 0; p < F->n_parts; p++) {
		if (F->n_parts > 1 && !has_seq[p])
			return cfgerr(err, errsz,
			              "%s: gauges span %u messages, so message '%s' needs a seq counter",
			              c->name, F->n_parts, ds->db->messages[F->part[p].msg].name);
		d->seq_msg[d->n_seq_msg++] = F->part[p].msg;
	}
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
	for (uint32_t k = 0; k < db->n_messages; k++)
		ds->ms[k].seq_sig = -1;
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
			if ((rc = kinds[k].init(ds, dev_at(ds, k, i), c, i, err, errsz)))
				goto fail;
			ds->n[k]++;
		}
	}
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
	free(ds);
}

/* ------------------------------------------------------------- RT path */

/* Reads the status signal of a device from the frame being fed. */
static void feed_status(cd_devset *ds, checks *ck, int32_t msg, uint32_t first)
{
	if (ck->status.msg != msg)
		return;
	uint32_t gi = first + ck->status.sig;
	if (!(ds->vst[gi] & CD_SIG_PRESENT))
		return;
	double   v = ds->val[gi];
	uint64_t raw = v >= 0 && v < 18446744073709551616.0 ? (uint64_t)v : ~0ull;
	ck->status_bits = (uint32_t)(raw & ck->fault_mask);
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
	const bool by_period = J->pv_period_s > 0;
	if (!by_period && J->pv_have && t == J->pv_t)
		return;
	if (J->pv_have && (by_period ? t >= J->pv_t : t > J->pv_t) && t - J->pv_t < 100000000) {
		double dt = J->pv_period_s > 0 ? J->pv_period_s * (double)(cycles ? cycles : 1)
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

static void joint_feed(cd_devset *ds, dev_head *d, int32_t msg, int64_t t, uint32_t first)
{
	joint *J = (joint *)d;
	bool   new_q = false;
	for (int k = 0; k < 3; k++) {
		if (J->r[k].msg != msg)
			continue;
		uint32_t gi = first + J->r[k].sig;
		uint8_t  st = ds->vst[gi];
		if (!(st & CD_SIG_PRESENT))
			continue;
		if (st & CD_SIG_OUT_RANGE) {
			J->h.st.out_of_range++;
			continue;
		}
		double v = ds->val[gi] * J->r[k].si;
		if (!isfinite(v)) {
			J->h.st.non_finite++;
			continue;
		}
		if (k > 0) {
			J->sat_k[k] = saturated(&J->r[k], ds->val[gi]);
			J->h.ck.sat_now = J->sat_k[1] || J->sat_k[2];
		} else {
			new_q = true;
		}
		J->v[k].v = v;
		J->v[k].t_ns = t;
		if (k == 0)
			J->h.st.samples++;
	}
	if (new_q)
		pv_update(J, J->v[0].v, J->v[1].v, t, ds->ms[msg].cur_cycles);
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
	uint64_t       seq = m->seq_sig >= 0 ? m->cur_seq : 0;
	if (F->n_parts == 1) {
		ft_complete(F, g, t, seq);
		return;
	}
	if (F->have && seq != F->pending_seq) {
		/* Parts of different cycles: drop what was collected, never mix. */
		F->h.st.mismatched++;
		F->have = 0;
	} else if (F->have & (1u << p)) {
		/* Same counter twice for one part: the set is ambiguous. */
		F->h.st.mismatched++;
		F->have = 0;
	}
	if (!F->have) {
		F->pending_seq = seq;
		F->pt = t;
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

int cd_devset_feed(cd_devset *ds, const cd_frame *f)
{
	ds->st.frames++;
	if (f->flags & CD_FRAME_ERR) {
		ds->st.bad_kind++;
		return -EPROTO;
	}
	const cd_dbc_message *m = cd_dbc_find(ds->db, f->id, (f->flags & CD_FRAME_EFF) != 0);
	if (!m) {
		ds->st.unknown_id++;
		return 0;
	}
	int32_t  mi = (int32_t)(m - ds->db->messages);
	msgslot *slot = &ds->ms[mi];
	if (slot->n_subs == 0) {
		ds->st.unused_id++;
		return 0;
	}
	int n = cd_dbc_decode(m, ds->db, f, ds->val + m->first_signal, ds->vst + m->first_signal, NULL);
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
	for (unsigned k = 0; k < slot->n_subs; k++) {
		const sub *s = &slot->subs[k];
		dev_head  *d = dev_at(ds, s->kind, s->dev);
		feed_status(ds, &d->ck, mi, m->first_signal);
		kinds[s->kind].feed(ds, d, mi, f->t_ns, m->first_signal);
	}
	return 1;
}

static bool is_stale(const cd_value *v, int64_t max_age, int64_t now)
{
	return v->t_ns == 0 || now - v->t_ns > max_age;
}

/* The most telling problem first: the device's own fault report, then the
 * value at its rail, then frozen gauges, then inconsistent joint data. */
static void set_problem(checks *ck, uint8_t p, cd_dev_stats *st)
{
	if (ck->status_bits)
		p = CD_DEV_FAULT_BITS;
	else if (ck->sat_now)
		p = CD_DEV_SATURATED;
	if (p && !ck->problem)
		st->fault_events++;
	ck->problem = p;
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
	return J->pv_bad ? CD_DEV_PV_MISMATCH : CD_DEV_OK;
}

static uint8_t ft_update(dev_head *d, int64_t now_ns)
{
	ft  *F = (ft *)d;
	bool s = F->out.t_ns == 0 || now_ns - F->out.t_ns > F->max_age;
	if (s && !F->out.stale)
		d->st.stale_events++;
	F->out.stale = s;
	/* Frozen: identical gauges for stuck_ns, over at least two samples. */
	bool stuck =
	    F->stuck_ns > 0 && F->have_g && F->same_samples >= 2 && F->out.t_ns - F->changed_t >= F->stuck_ns;
	return stuck ? CD_DEV_STUCK : CD_DEV_OK;
}

static uint8_t torque_update(dev_head *d, int64_t now_ns)
{
	torque *T = (torque *)d;
	bool    s = is_stale(&T->out.tau, T->r.max_age, now_ns);
	if (s && !T->out.stale)
		d->st.stale_events++;
	T->out.stale = s;
	return CD_DEV_OK;
}

void cd_devset_update(cd_devset *ds, int64_t now_ns)
{
	for (unsigned k = 0; k < CD_DEV_KINDS; k++)
		for (unsigned i = 0; i < ds->n[k]; i++) {
			dev_head *d = dev_at(ds, k, i);
			set_problem(&d->ck, kinds[k].update(d, now_ns), &d->st);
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
	out->status_bits = J->h.ck.status_bits;
	return 0;
}

int cd_devset_ft(const cd_devset *ds, unsigned i, cd_ft_sample *out)
{
	if (i >= ds->n[CD_DEV_FT])
		return -EINVAL;
	const ft *F = (const ft *)dev_at(ds, CD_DEV_FT, i);
	*out = F->out;
	out->problem = F->h.ck.problem;
	out->status_bits = F->h.ck.status_bits;
	return 0;
}

int cd_devset_torque(const cd_devset *ds, unsigned i, cd_torque_sample *out)
{
	if (i >= ds->n[CD_DEV_TORQUE])
		return -EINVAL;
	const torque *T = (const torque *)dev_at(ds, CD_DEV_TORQUE, i);
	*out = T->out;
	out->problem = T->h.ck.problem;
	out->status_bits = T->h.ck.status_bits;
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
