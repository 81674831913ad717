/* Synthesized rig traffic: see synth.h. */
#include "synth.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
	o.step_tick = o.silent_msg = o.late_msg = -1;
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

/* How a force on sensor s's link (at its origin, base frame) loads every
 * sensor and joint of the robot at rest at q, as the core's own model says:
 * for each base axis i, the model with gravity 50 m/s² along i holding a
 * 1 kg point mass at that link's origin, minus the same model without it.
 * A[t][k][i]: sensor t's reading k (device frame) per newton along i; B[j][i]:
 * joint j's holding torque per newton. A push then loads the sensors above
 * it and the joints as a real one does, not only the sensor it is on. */
static int force_maps(int s, const double *q, double A[3][6][3], double B[7][3], char *err, size_t errlen)
{
	static const char *axes[3] = { "[50, 0, 0]", "[0, 50, 0]", "[0, 0, 50]" };
	char cwd[1024], dir[] = "/tmp/cdd-synth-XXXXXX", path[1100];
	int rc = 0;
	if (!getcwd(cwd, sizeof cwd) || !mkdtemp(dir)) {
		snprintf(err, errlen, "synth: no temporary directory: %s", strerror(errno));
		return -errno;
	}
	snprintf(path, sizeof path, "%s/rig.yaml", dir);
	for (int i = 0; i < 3 && !rc; i++) {
		FILE *in = fopen("config/rig.yaml", "r"), *out = fopen(path, "w");
		char line[4096];
		if (!in || !out) {
			if (in) fclose(in);
			if (out) fclose(out);
			snprintf(err, errlen, "synth: cannot copy config/rig.yaml to %s", path);
			rc = -EIO;
			break;
		}
		while (fgets(line, sizeof line, in)) {
			if (strncmp(line, "  gravity:", 10) == 0)
				fprintf(out, "  gravity: %s\n", axes[i]);
			else if (strncmp(line, "  urdf:", 7) == 0)
				fprintf(out, "  urdf: %s/config/rig.urdf\n", cwd);
			else
				fputs(line, out);
		}
		fclose(in);
		fclose(out);
		cd_model *m = NULL;
		cd_ws *ws = NULL;
		if ((rc = cd_model_load(path, &m, err, errlen)))
			break;
		double w0[3][6], g0[7], w1[3][6], g1[7];
		cd_payload p = { .link = cd_model_sensor_link(m, s), .mass = 1.0 };
		cd_payload_prepared pp;
		ws = cd_ws_new(m);
		rc = !ws || cd_gravity(m, ws, q, g0) != 0;
		for (int t = 0; t < 3 && !rc; t++)
			rc = cd_sensor_rest_reading(m, ws, q, t, w0[t]) != 0;
		rc = rc || cd_payload_prepare(m, &p, &pp, err, errlen) != 0 || cd_ws_apply_payload(ws, &pp) != 0 ||
		     cd_gravity(m, ws, q, g1) != 0;
		for (int t = 0; t < 3 && !rc; t++)
			rc = cd_sensor_rest_reading(m, ws, q, t, w1[t]) != 0;
		if (rc) {
			snprintf(err, errlen, "synth: cannot compute the push's loads");
			rc = -EINVAL;
		}
		for (int t = 0; t < 3 && !rc; t++)
			for (int k = 0; k < 6; k++)
				A[t][k][i] = (w1[t][k] - w0[t][k]) / 50.0;
		for (int j = 0; j < 7 && !rc; j++)
			B[j][i] = (g1[j] - g0[j]) / 50.0;
		cd_ws_free(ws);
		cd_model_free(m);
	}
	unlink(path);
	rmdir(dir);
	return rc;
}

/* The push o->push_w (its force, device frame of the sensor it is on) as the
 * load it puts on every sensor (dw, device frames) and joint (dtau). */
static int push_loads(const synth_opts *o, const double *q, double dw[3][6], double dtau[7], char *err,
		      size_t errlen)
{
	/* The maps at synth_q0 for each sensor a push can be on, made once per
	 * process (three model loads each: the tests push many times). */
	static double A_at[2][3][6][3], B_at[2][7][3];
	static int have[2];
	double A[3][6][3], B[7][3], M[3][3], f[3];
	int s = o->push_ui ? 1 : 2, c = s - 1;
	if (q != synth_q0 || !have[c]) {
		int rc = force_maps(s, q, A, B, err, errlen);
		if (rc)
			return rc;
		if (q == synth_q0) {
			memcpy(A_at[c], A, sizeof A);
			memcpy(B_at[c], B, sizeof B);
			have[c] = 1;
		}
	} else {
		memcpy(A, A_at[c], sizeof A);
		memcpy(B, B_at[c], sizeof B);
	}
	for (int k = 3; k < 6; k++)
		if (o->push_w[k] != 0) {
			snprintf(err, errlen, "synth: a push is a force at the sensor's origin (no moment)");
			return -EINVAL;
		}
	/* The base-frame force that gives the sensor's reading push_w[0..2]. */
	double b[3] = { o->push_w[0], o->push_w[1], o->push_w[2] };
	for (int r = 0; r < 3; r++)
		for (int i = 0; i < 3; i++)
			M[r][i] = A[s][r][i];
	/* Cramer's rule: M is a rotation here (the sensor's device frame). */
	double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
		     M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
		     M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
	for (int c = 0; c < 3; c++) {
		double T[3][3];
		memcpy(T, M, sizeof T);
		for (int r = 0; r < 3; r++)
			T[r][c] = b[r];
		f[c] = (T[0][0] * (T[1][1] * T[2][2] - T[1][2] * T[2][1]) - T[0][1] * (T[1][0] * T[2][2] - T[1][2] * T[2][0]) +
			T[0][2] * (T[1][0] * T[2][1] - T[1][1] * T[2][0])) / det;
	}
	for (int t = 0; t < 3; t++)
		for (int k = 0; k < 6; k++)
			dw[t][k] = A[t][k][0] * f[0] + A[t][k][1] * f[1] + A[t][k][2] * f[2];
	for (int j = 0; j < 7; j++)
		dtau[j] = B[j][0] * f[0] + B[j][1] * f[1] + B[j][2] * f[2];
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
	double push_dw[3][6] = { { 0 } }, push_dtau[7] = { 0 };
	if (o->push_from > 0 && (rc = push_loads(o, synth_q0, push_dw, push_dtau, err, errlen)))
		goto out;
	int64_t t0 = o->t0_ns ? o->t0_ns : (1700000000000000LL + 100) * 1000;
	static cd_frame late[16];
	int nlate = 0;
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
		double push_a = 0;
		if (o->push_from > 0 && k >= o->push_from)
			push_a = o->push_ramp > 0 && k - o->push_from < o->push_ramp
					 ? (double)(k - o->push_from) / o->push_ramp : 1.0;
		for (int j = 0; j < 7; j++)
			tau[j] += push_a * push_dtau[j];
		/* Gauges: the load at rest (or none) and the push; the dither below. */
		for (int s = 0; s < 3; s++) {
			double w[6] = { 0 }, C[6][6];
			if (o->loaded) {
				if (k == 0 || o->qd != 0 || changed)
					cd_sensor_rest_reading(model, ws, q, s, rest[s]);
				memcpy(w, rest[s], sizeof w);
			}
			for (int i = 0; i < 6; i++)
				w[i] += push_a * push_dw[s][i];
			memcpy(C, cfg.ft[s].calib, sizeof C);
			solve6(C, w, gauges[s]);
		}
		/* A held-back hub's frames, delivered at the end of its span. */
		if (o->late_msg >= 0 && k == o->late_from + o->late_ticks)
			for (int i = 0; i < nlate; i++) {
				late[i].t_ns = t0 + 125000LL * k - (nlate - i); /* just before the tick's own */
				if ((rc = emit(arg, &late[i], 0)))
					goto out;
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
					if (s == (o->rail_base ? 0 : 2) && i == 2 && o->rail_from > 0 && k >= o->rail_from)
						v = o->rail_value ? o->rail_value : 524287;
					if (s == 2 && i == o->gauge_glitch && o->gglitch_from > 0 && k >= o->gglitch_from &&
					    k < o->gglitch_from + o->gglitch_ticks)
						v += o->gglitch_counts;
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
			if (mi == o->late_msg && k >= o->late_from && k < o->late_from + o->late_ticks) {
				if (nlate == (int)(sizeof late / sizeof late[0])) {
					snprintf(err, errlen, "synth: at most %d ticks held back", nlate);
					rc = -EINVAL;
					goto out;
				}
				late[nlate++] = fr;
				continue;
			}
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
