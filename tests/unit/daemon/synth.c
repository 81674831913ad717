/* Synthesized rig traffic: see synth.h. */
#include "synth.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "drivers/candump.h"
#include "drivers/dbc.h"

const double synth_q0[7] = { 0.1, -0.5, 0.2, -2.0, 0.1, 1.7, 0.6 };

synth_opts synth_defaults(int ticks)
{
	synth_opts o;
	memset(&o, 0, sizeof o);
	o.ticks = ticks;
	o.step_tick = o.silent_msg = -1;
	return o;
}

/* Solves A x = b (6x6, partial pivoting). */
static void solve6(double A[6][6], double b[6], double x[6])
{
	for (int c = 0; c < 6; c++) {
		int p = c;
		for (int r = c + 1; r < 6; r++)
			if (fabs(A[r][c]) > fabs(A[p][c]))
				p = r;
		for (int k = 0; k < 6; k++) {
			double t = A[c][k];
			A[c][k] = A[p][k];
			A[p][k] = t;
		}
		double t = b[c];
		b[c] = b[p];
		b[p] = t;
		for (int r = c + 1; r < 6; r++) {
			double f = A[r][c] / A[c][c];
			for (int k = c; k < 6; k++)
				A[r][k] -= f * A[c][k];
			b[r] -= f * b[c];
		}
	}
	for (int r = 5; r >= 0; r--) {
		double v = b[r];
		for (int k = r + 1; k < 6; k++)
			v -= A[r][k] * x[k];
		x[r] = v / A[r][r];
	}
}

static const char *msgs[4] = { "BASE_HUB", "SHOULDER_HUB", "WRIST_HUB", "TOOL_HUB" };
static const char *seqn[4] = { "BASE_SEQ", "SHOULDER_SEQ", "WRIST_SEQ", "TOOL_SEQ" };
static const int first[4] = { 1, 2, 5, 0 }, count[4] = { 1, 3, 3, 0 };

static int set_sig(const cd_dbc *db, const cd_dbc_message *m, double *vals, const char *name, double v)
{
	const cd_dbc_signal *s = cd_dbc_find_signal(db, m, name);
	if (!s)
		return -ENOENT;
	vals[s - cd_dbc_signals(db, m)] = v;
	return 0;
}

/* Calls emit(frame, hub, bad) for every frame in time order. */
static int generate(const synth_opts *o, int (*emit)(void *, const cd_frame *, int), void *arg,
		    char *err, size_t errlen)
{
	cd_dbc db;
	cd_model *model = NULL;
	cd_ws *ws = NULL;
	static cdd_config cfg;
	double g[7], q[7];
	double gauges[3][6] = { { 0 } }, frozen[3][6] = { { 0 } }, rest[3][6] = { { 0 } };
	int rc = cd_dbc_load(&db, "config/rig.dbc", err, errlen);
	if (rc)
		return rc;
	rc = cd_model_load("config/rig.yaml", &model, err, errlen);
	if (rc)
		goto out_dbc;
	rc = cdd_config_load("config/rig.yaml", &cfg, err, errlen);
	if (rc)
		goto out;
	ws = cd_ws_new(model);
	if (!ws || cd_gravity(model, ws, synth_q0, g) != 0) {
		rc = -ENOMEM;
		goto out;
	}
	int64_t t0 = o->t0_ns ? o->t0_ns : (1700000000000000LL + 100) * 1000;
	for (int k = 0; k < o->ticks; k++) {
		double tau[7];
		int changed = 0;
		if (o->payload && o->payload_from > 0 && (k == o->payload_from || k == o->payload_to)) {
			cd_payload p;
			cd_payload_prepared pp;
			int i = cd_model_payload_find(model, o->payload);
			if (i < 0 || cd_model_payload_preset(model, i, &p) != 0) {
				snprintf(err, errlen, "synth: unknown payload preset '%s'", o->payload);
				rc = -EINVAL;
				goto out;
			}
			for (int a = 0; a < 3; a++)
				p.com[a] += o->com_shift[a];
			if (cd_payload_prepare(model, k == o->payload_from ? &p : NULL, &pp, err, errlen) != 0 ||
			    cd_ws_apply_payload(ws, &pp) != 0) {
				rc = -EINVAL;
				goto out;
			}
			cd_gravity(model, ws, synth_q0, g);
			changed = 1;
		}
		memcpy(q, synth_q0, sizeof q);
		if (o->qd != 0) {
			for (int j = 0; j < 7; j++)
				q[j] += o->qd * 125e-6 * k;
			cd_gravity(model, ws, q, g);
		}
		memcpy(tau, g, sizeof tau);
		if (o->step_tick >= 0 && k >= o->step_tick)
			tau[2] -= 5.0;
		/* Gauges: the load at rest (or none) and the push; the dither below. */
		for (int s = 0; s < 3; s++) {
			double w[6] = { 0 }, C[6][6];
			if (o->loaded) {
				if (k == 0 || o->qd != 0 || changed)
					cd_sensor_rest_reading(model, ws, q, s, rest[s]);
				memcpy(w, rest[s], sizeof w);
			}
			if (s == (o->push_ui ? 1 : 2) && o->push_from > 0 && k >= o->push_from) {
				double a = o->push_ramp > 0 && k - o->push_from < o->push_ramp
						   ? (double)(k - o->push_from) / o->push_ramp : 1.0;
				for (int i = 0; i < 6; i++)
					w[i] += a * o->push_w[i];
			}
			memcpy(C, cfg.ft[s].calib, sizeof C);
			solve6(C, w, gauges[s]);
		}
		for (int mi = 0; mi < 4; mi++) {
			if (mi == o->silent_msg && k >= o->silent_from && k < o->silent_to)
				continue;
			const cd_dbc_message *m = cd_dbc_find_message(&db, msgs[mi]);
			double vals[64] = { 0 };
			char nm[32];
			rc = set_sig(&db, m, vals, seqn[mi], k % 256);
			for (int j = first[mi]; j < first[mi] + count[mi] && !rc; j++) {
				double qd = o->qd, qj = q[j - 1];
				if (j == 4 && o->glitch_from > 0 && k >= o->glitch_from && k < o->glitch_from + o->glitch_ticks)
					qd = o->glitch_qd;
				snprintf(nm, sizeof nm, "J%d_POS", j);
				rc |= set_sig(&db, m, vals, nm, qj);
				snprintf(nm, sizeof nm, "J%d_VEL", j);
				rc |= set_sig(&db, m, vals, nm, qd);
				snprintf(nm, sizeof nm, "J%d_TAU", j);
				rc |= set_sig(&db, m, vals, nm, tau[j - 1]);
			}
			/* F/T gauges of this hub (base on BASE_HUB, ee and ui on TOOL_HUB). */
			for (int s = 0; s < 3 && !rc; s++) {
				if (strcmp(cfg.ft[s].gauge[0].message, msgs[mi]))
					continue;
				for (int i = 0; i < 6; i++) {
					double v = round(gauges[s][i]) + (double)((k * 7 + i * 3 + s) % 3) - 1.0;
					if (mi == 3 && o->zero_from > 0 && k >= o->zero_from)
						v = 0;
					if (mi == 3 && o->freeze_from > 0 && k == o->freeze_from)
						frozen[s][i] = v;
					if (mi == 3 && o->freeze_from > 0 && k >= o->freeze_from)
						v = frozen[s][i];
					if (s == 2 && i == 2 && o->rail_from > 0 && k >= o->rail_from)
						v = 524287;
					rc |= set_sig(&db, m, vals, cfg.ft[s].gauge[i].signal, v);
				}
			}
			if (mi == 3 && o->status_from > 0 && k >= o->status_from)
				rc |= set_sig(&db, m, vals, "TOOL_STATUS", o->tool_status);
			cd_frame fr;
			if (rc || cd_dbc_encode(m, &db, vals, true, &fr) != 0) {
				snprintf(err, errlen, "cannot encode %s", msgs[mi]);
				rc = -EINVAL;
				goto out;
			}
			fr.t_ns = t0 + 125000LL * k;
			fr.bus = (uint8_t)mi;
			if ((rc = emit(arg, &fr, 0)))
				goto out;
			if (o->bad_frames && k % 1000 == 500 && mi == 0) {
				fr.len = 8;      /* wrong DLC for a 32-byte message */
				fr.flags &= (uint8_t)~(CD_FRAME_FD | CD_FRAME_BRS);
				if ((rc = emit(arg, &fr, 1)))
					goto out;
			}
		}
	}
	rc = 0;
out:
	cd_ws_free(ws);
	cd_model_free(model);
out_dbc:
	cd_dbc_free(&db);
	return rc;
}

typedef struct {
	FILE *f;
	int n;
} file_ctx;

static int emit_file(void *p, const cd_frame *fr, int bad)
{
	static const char *ifaces[4] = { "vcan0", "vcan1", "vcan2", "vcan3" };
	file_ctx *c = p;
	char line[CD_CANDUMP_LINE_MAX];
	(void)bad;
	if (cd_candump_format(fr, ifaces[fr->bus], line, sizeof line) < 0)
		return -EINVAL;
	fputs(line, c->f);
	/* A frame from a bus the configuration does not name. */
	if (++c->n == 41)
		fputs("(1700000000.001000) vcan9 100##1000000\n", c->f);
	return 0;
}

int synth_log(const char *path, const synth_opts *o, char *err, size_t errlen)
{
	file_ctx c = { fopen(path, "w"), 0 };
	if (!c.f) {
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		return -errno;
	}
	int rc = generate(o, emit_file, &c, err, errlen);
	if (fclose(c.f) != 0 && rc == 0)
		rc = -EIO;
	return rc;
}

typedef struct {
	cd_frame *v;
	size_t n, cap;
} mem_ctx;

static int emit_mem(void *p, const cd_frame *fr, int bad)
{
	mem_ctx *c = p;
	(void)bad;
	if (c->n == c->cap) {
		size_t cap = c->cap ? 2 * c->cap : 4096;
		cd_frame *v = realloc(c->v, cap * sizeof *v);
		if (!v)
			return -ENOMEM;
		c->v = v;
		c->cap = cap;
	}
	c->v[c->n++] = *fr;
	return 0;
}

int synth_frames(const synth_opts *o, cd_frame **out, size_t *n, char *err, size_t errlen)
{
	mem_ctx c = { 0 };
	int rc = generate(o, emit_mem, &c, err, errlen);
	if (rc) {
		free(c.v);
		return rc;
	}
	*out = c.v;
	*n = c.n;
	return 0;
}
