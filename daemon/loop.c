/* The real-time loop: see loop.h. */
#include "daemon/loop.h"

#include <alloca.h>
#include <errno.h>
#include <stdarg.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "drivers/busload.h"
#include "drivers/candump.h"

static int64_t ms_to_ticks(double ms, double rate_hz)
{
	int64_t t = (int64_t)ceil(ms * 1e-3 * rate_hz);
	return t < 1 ? 1 : t;
}

static int fail(char *err, size_t errlen, int rc, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));
static int fail(char *err, size_t errlen, int rc, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	if (err && errlen)
		vsnprintf(err, errlen, fmt, ap);
	va_end(ap);
	return rc;
}

int cdd_loop_init(cdd_loop *L, const cdd_config *cfg, const cd_model *model, bool live,
		  char *err, size_t errlen)
{
	int rc;
	char derr[512];
	memset(L, 0, sizeof(*L));
	L->cfg = cfg;
	L->model = model;
	L->live = live;
	L->tare_sensor = -1;
	L->rate_hz = cd_model_rate_hz(model);
	if (!(L->rate_hz > 0 && L->rate_hz <= 100000))
		return fail(err, errlen, -EINVAL, "%s: observer.rate_hz %g is not usable", cfg->path, L->rate_hz);
	L->period_ns = 1e9 / L->rate_hz;
	L->njoints = cd_model_joint_count(model);
	L->nsensors = cd_model_sensor_count(model);

	rc = cd_dbc_load(&L->dbc, cfg->dbc_path, derr, sizeof derr);
	if (rc)
		return fail(err, errlen, rc, "%s", derr);

	/* Every configured bus message must exist in the DBC. */
	for (int b = 0; b < cfg->nbuses; b++)
		for (int m = 0; m < cfg->bus[b].nmsgs; m++)
			if (!cd_dbc_find_message(&L->dbc, cfg->bus[b].msg[m].name)) {
				rc = fail(err, errlen, -EINVAL,
					  "%s:%d: key 'buses[%d].messages': expected a message of %s, got '%s'",
					  cfg->path, cfg->bus[b].msg[m].line, b, cfg->dbc_path,
					  cfg->bus[b].msg[m].name);
				goto fail_dbc;
			}

	rc = cd_devset_init(&L->ds, &L->dbc, cfg->joint, (unsigned)cfg->njoints, cfg->ft,
			    (unsigned)cfg->nft, cfg->torque, (unsigned)cfg->ntorque, derr, sizeof derr);
	if (rc) {
		rc = fail(err, errlen, rc, "%s: devices: %s", cfg->path, derr);
		goto fail_dbc;
	}

	/* Model joints and sensors find their devices by name. */
	for (int j = 0; j < L->njoints; j++) {
		L->joint_dev[j] = cd_devset_find(L->ds, 'j', cd_model_joint_name(model, j));
		if (L->joint_dev[j] < 0) {
			rc = fail(err, errlen, -EINVAL,
				  "%s: key 'devices.joints': expected a joint module named '%s' (model.joints[%d]), got none",
				  cfg->path, cd_model_joint_name(model, j), j);
			goto fail_ds;
		}
	}
	for (int s = 0; s < L->nsensors; s++) {
		const char *name = cd_model_sensor_name(model, s);
		int kind = cd_model_sensor_kind(model, s);
		L->sensor_kind[s] = kind == CD_SENSOR_FT6 ? 'f' : 't';
		L->sensor_dev[s] = cd_devset_find(L->ds, L->sensor_kind[s], name);
		if (L->sensor_dev[s] < 0) {
			rc = fail(err, errlen, -EINVAL,
				  "%s: key 'devices.%s': expected a device named '%s' for model sensor %d (%s), got none",
				  cfg->path, kind == CD_SENSOR_FT6 ? "ft" : "torque", name, s,
				  kind == CD_SENSOR_FT6 ? "ft6" : "torque1");
			goto fail_ds;
		}
	}
	/* A device nothing in the model uses is a configuration mistake. */
	if ((int)cd_devset_n_joints(L->ds) != L->njoints) {
		rc = fail(err, errlen, -EINVAL, "%s: key 'devices.joints': expected %d joint modules (model.joints), got %u",
			  cfg->path, L->njoints, cd_devset_n_joints(L->ds));
		goto fail_ds;
	}
	if ((int)(cd_devset_n_fts(L->ds) + cd_devset_n_torques(L->ds)) != L->nsensors) {
		rc = fail(err, errlen, -EINVAL, "%s: key 'devices': expected %d sensor devices (model.sensors), got %u",
			  cfg->path, L->nsensors, cd_devset_n_fts(L->ds) + cd_devset_n_torques(L->ds));
		goto fail_ds;
	}

	/* Health limits: each device's own max age. */
	cdd_health_cfg hc;
	memset(&hc, 0, sizeof hc);
	hc.njoints = L->njoints;
	hc.nsensors = L->nsensors;
	for (int j = 0; j < L->njoints; j++)
		hc.joint_max_age_ns[j] = cfg->joint[L->joint_dev[j]].pos.max_age_ns;
	for (int s = 0; s < L->nsensors; s++)
		hc.sensor_max_age_ns[s] = L->sensor_kind[s] == 'f'
			? cfg->ft[L->sensor_dev[s]].gauge[0].max_age_ns
			: cfg->torque[L->sensor_dev[s]].tau.max_age_ns;
	hc.recover_ticks = ms_to_ticks(cfg->health.recover_ms, L->rate_hz);
	hc.sensor_settle_ticks = ms_to_ticks(cfg->health.sensor_settle_ms, L->rate_hz);
	hc.init_grace_ticks = ms_to_ticks(cfg->health.init_grace_ms, L->rate_hz);
	hc.init_timeout_ticks = ms_to_ticks(cfg->health.init_timeout_ms, L->rate_hz);
	rc = cdd_health_init(&L->health, &hc);
	if (rc) {
		rc = fail(err, errlen, rc, "%s: health limits out of range", cfg->path);
		goto fail_ds;
	}

	L->ws = cd_ws_new(model);
	if (!L->ws) {
		rc = fail(err, errlen, -ENOMEM, "out of memory for the observer workspace");
		goto fail_ds;
	}
	L->fbuf_len = cfg->rt.max_frames_per_tick;
	L->fbuf = calloc((size_t)L->fbuf_len, sizeof(cd_frame));
	if (!L->fbuf) {
		rc = fail(err, errlen, -ENOMEM, "out of memory for the frame buffer");
		goto fail_ws;
	}
	if ((rc = cdd_ring_init(&L->ring, (size_t)cfg->rt.ring_capacity, sizeof(cdd_record)))) {
		fail(err, errlen, rc, "cannot allocate the record ring (%d records)", cfg->rt.ring_capacity);
		goto fail_fbuf;
	}
	if ((rc = cdd_ring_init(&L->cmd, 64, sizeof(cdd_command)))) {
		fail(err, errlen, rc, "cannot allocate the command ring");
		goto fail_ring;
	}
	if ((rc = cdd_ring_init(&L->tare, 64, sizeof(cdd_tare_result)))) {
		fail(err, errlen, rc, "cannot allocate the tare ring");
		goto fail_cmd;
	}

	L->nbuses = cfg->nbuses;
	for (int b = 0; b < cfg->nbuses; b++) {
		cd_bus_config bcfg;
		memset(&bcfg, 0, sizeof bcfg);
		snprintf(bcfg.ifname, sizeof bcfg.ifname, "%s", cfg->bus[b].iface);
		bcfg.fd = cfg->bus[b].fd;
		bcfg.error_frames = true;
		bcfg.bus_index = (uint8_t)b;
		bcfg.n_ids = (uint16_t)cfg->bus[b].nmsgs;
		for (int m = 0; m < cfg->bus[b].nmsgs; m++) {
			const cd_dbc_message *dm = cd_dbc_find_message(&L->dbc, cfg->bus[b].msg[m].name);
			bcfg.ids[m] = dm->id;
			bcfg.ids_ext[m] = dm->ext;
			if (dm->fd && !cfg->bus[b].fd) {
				rc = fail(err, errlen, -EINVAL,
					  "%s:%d: key 'buses[%d].fd': expected true for CAN FD message '%s', got false",
					  cfg->path, cfg->bus[b].line, b, dm->name);
				goto fail_tare;
			}
		}
		bcfg.rcvbuf_bytes = 1 << 20;
		if ((rc = cd_bus_init(&L->bus[b], &bcfg))) {
			fail(err, errlen, rc, "%s:%d: bus '%s': invalid bus settings", cfg->path,
			     cfg->bus[b].line, cfg->bus[b].name);
			goto fail_tare;
		}
		L->bc[b].state = live ? (int8_t)CD_BUS_CLOSED : -1;
	}
	cdd_hist_reset(&L->wake_hist);
	cdd_hist_reset(&L->compute_hist);
	atomic_init(&L->tick_pub, 0);
	atomic_init(&L->stop, 0);
	return 0;

fail_tare:
	cdd_ring_free(&L->tare);
fail_cmd:
	cdd_ring_free(&L->cmd);
fail_ring:
	cdd_ring_free(&L->ring);
fail_fbuf:
	free(L->fbuf);
	L->fbuf = NULL;
fail_ws:
	cd_ws_free(L->ws);
	L->ws = NULL;
fail_ds:
	cd_devset_free(L->ds);
	L->ds = NULL;
fail_dbc:
	cd_dbc_free(&L->dbc);
	return rc;
}

void cdd_loop_free(cdd_loop *L)
{
	for (int b = 0; b < L->nbuses; b++)
		cd_bus_close(&L->bus[b]);
	cdd_ring_free(&L->tare);
	cdd_ring_free(&L->cmd);
	cdd_ring_free(&L->ring);
	free((void *)L->log);
	L->log = NULL;
	free(L->fbuf);
	L->fbuf = NULL;
	cd_ws_free(L->ws);
	L->ws = NULL;
	cd_devset_free(L->ds);
	L->ds = NULL;
	cd_dbc_free(&L->dbc);
}

int cdd_loop_busload(cdd_loop *L, char *report, size_t replen, char *err, size_t errlen)
{
	const cdd_config *c = L->cfg;
	size_t used = 0;
	if (replen)
		report[0] = 0;
	for (int b = 0; b < c->nbuses; b++) {
		cd_busload_msg msgs[CDD_BUS_MAX_MSGS];
		for (int m = 0; m < c->bus[b].nmsgs; m++)
			cd_busload_from_dbc(cd_dbc_find_message(&L->dbc, c->bus[b].msg[m].name),
					    c->bus[b].msg[m].rate_hz, &msgs[m]);
		double load = cd_busload(msgs, (size_t)c->bus[b].nmsgs, c->bus[b].bitrate,
					 c->bus[b].data_bitrate);
		L->bus_load[b] = load;
		char line[256];
		int rc = cd_busload_check(c->bus[b].name, load, c->bus[b].bitrate,
					  c->bus[b].data_bitrate, c->bus[b].force_load, line, sizeof line);
		if (used < replen)
			used += (size_t)snprintf(report + used, replen - used, "%s%s\n",
						 rc ? "warning: " : "", line);
		if (rc < 0)
			return fail(err, errlen, rc, "%s:%d: bus '%s': %s; refusing to start (set force_load: true to override)",
				    c->path, c->bus[b].line, c->bus[b].name, line);
	}
	return 0;
}

int cdd_loop_open_buses(cdd_loop *L, char *report, size_t replen)
{
	size_t used = 0;
	int nocan = 0;
	if (replen)
		report[0] = 0;
	for (int b = 0; b < L->nbuses; b++) {
		int rc = cd_bus_open(&L->bus[b]);
		L->bc[b].state = (int8_t)L->bus[b].stats.state;
		if (rc == -EAFNOSUPPORT)
			nocan = 1;
		if (rc && used < replen)
			used += (size_t)snprintf(report + used, replen - used,
						 "warning: bus %s (%s): %s; will retry\n",
						 L->cfg->bus[b].name, L->cfg->bus[b].iface, strerror(-rc));
	}
	return nocan ? -EAFNOSUPPORT : 0;
}

static int cmp_frames(const void *a, const void *b)
{
	const cd_frame *x = a, *y = b;
	return (x->t_ns > y->t_ns) - (x->t_ns < y->t_ns);
}

int cdd_loop_load_log(cdd_loop *L, const char *path, char *err, size_t errlen)
{
	FILE *f = fopen(path, "r");
	if (!f)
		return fail(err, errlen, -ENOENT, "%s: cannot open log: %s", path, strerror(errno));
	size_t cap = 1 << 16, n = 0;
	cd_frame *frames = malloc(cap * sizeof(cd_frame));
	char *line = NULL;
	size_t lcap = 0;
	ssize_t len;
	int lineno = 0, rc = 0, sorted = 1;
	if (!frames) {
		rc = fail(err, errlen, -ENOMEM, "out of memory reading %s", path);
		goto out;
	}
	while ((len = getline(&line, &lcap, f)) >= 0) {
		lineno++;
		cd_candump_rec rec;
		char perr[160];
		int r = cd_candump_parse(line, (size_t)len, &rec, perr, sizeof perr);
		if (r == 1)
			continue;
		if (r < 0) {
			rc = fail(err, errlen, -EINVAL, "%s:%d: %s", path, lineno, perr);
			goto out;
		}
		int bus = -1;
		for (int b = 0; b < L->cfg->nbuses; b++)
			if (!strcmp(rec.iface, L->cfg->bus[b].iface))
				bus = b;
		if (bus < 0) {
			L->unmapped++;
			continue;
		}
		if (n == cap) {
			cd_frame *nf = realloc(frames, 2 * cap * sizeof(cd_frame));
			if (!nf) {
				rc = fail(err, errlen, -ENOMEM, "out of memory reading %s", path);
				goto out;
			}
			frames = nf;
			cap *= 2;
		}
		rec.frame.bus = (uint8_t)bus;
		if (n && rec.frame.t_ns < frames[n - 1].t_ns)
			sorted = 0;
		frames[n++] = rec.frame;
	}
	if (n == 0) {
		rc = fail(err, errlen, -EINVAL, "%s: no frames on the configured interfaces (%llu on others)",
			  path, (unsigned long long)L->unmapped);
		goto out;
	}
	if (!sorted)   /* a merged log; qsort may swap frames with equal stamps */
		qsort(frames, n, sizeof(cd_frame), cmp_frames);
	free((void *)L->log);
	L->log = frames;
	L->nlog = n;
	L->logpos = 0;
	frames = NULL;
out:
	free(frames);
	free(line);
	fclose(f);
	return rc;
}

/* ---- the tick ----------------------------------------------------------- */

static void feed(cdd_loop *L, int b, const cd_frame *f, int n)
{
	for (int i = 0; i < n; i++) {
		int r = cd_devset_feed(L->ds, &f[i]);
		L->bc[b].frames++;
		if (r < 0)
			L->bc[b].bad++;
	}
}

static void drain(cdd_loop *L, int64_t t_ns, int64_t mono_ns)
{
	if (L->live) {
		for (int b = 0; b < L->nbuses; b++) {
			cd_bus *bus = &L->bus[b];
			cd_bus_service(bus, mono_ns);
			int n = cd_bus_drain(bus, L->fbuf, L->fbuf_len);
			if (n > 0)
				feed(L, b, L->fbuf, n);
			L->bc[b].drops = bus->stats.rx_drops;
			L->bc[b].errors = bus->stats.err_frames + bus->stats.rx_bad;
			L->bc[b].state = (int8_t)bus->stats.state;
		}
		return;
	}
	while (L->logpos < L->nlog && L->log[L->logpos].t_ns <= t_ns) {
		const cd_frame *f = &L->log[L->logpos++];
		feed(L, f->bus, f, 1);
	}
}

/* Age of a sample received at t (0: never) at tick time now. A frame that
 * arrived between reading the clock and draining its socket is newer than the
 * tick: it is fresh, age 0. */
static int64_t age_of(int64_t t, int64_t now)
{
	if (t <= 0)
		return -1;
	return t > now ? 0 : now - t;
}

static int finite6(const double *w, int n)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(w[i]))
			return 0;
	return 1;
}

static void start_tare(cdd_loop *L, int64_t seq, int sensor, int64_t ticks)
{
	L->tare_sensor = sensor < 0 ? CD_MAX_SENSORS : sensor;
	L->tare_seq = seq;
	L->tare_left = ticks;
	L->tare_n = 0;
	memset(L->tare_sum_w, 0, sizeof L->tare_sum_w);
	memset(L->tare_sum_q, 0, sizeof L->tare_sum_q);
}

static int moving(const cdd_loop *L, double max_qd)
{
	for (int j = 0; j < L->njoints; j++)
		if (fabs(L->in.qd[j]) > max_qd)
			return 1;
	return 0;
}

/* Segments whose wrench a bias of the target sensor(s) changes: their own and
 * their parents' (which subtract the child's residual). A contact there may be
 * the very bias the tare removes, so only contacts elsewhere, and the joint
 * residuals (which no F/T bias touches), refuse a tare. */
static uint32_t bias_affected(const cdd_loop *L, int target)
{
	uint32_t m = 0;
	for (int s = 0; s < L->nsensors; s++)
		if (target < 0 || target == s) {
			m |= 1u << s;
			int p = cd_model_sensor_parent(L->model, s);
			if (p >= 0)
				m |= 1u << p;
		}
	return m;
}

/* "At rest" for the start-up auto bias (ft_bias) or a commanded tare (commands). */
static double tare_max_qd(const cdd_loop *L, int64_t seq)
{
	return seq == CDD_SEQ_AUTO ? L->cfg->ft_bias.max_qd : L->cfg->commands.tare_max_qd;
}

/* A joint residual above the limit means an external force somewhere: no tare. */
static int joint_residual_high(const cdd_loop *L)
{
	for (int j = 0; j < L->njoints; j++)
		if (fabs(L->out.r_joint[j]) > L->cfg->commands.tare_max_joint_residual)
			return 1;
	return 0;
}

/* Commands from the LCM thread; results go out in the record's cmd_* fields. */
static void apply_commands(cdd_loop *L, cdd_record *rec)
{
	const cdd_command *c = cdd_ring_peek(&L->cmd);
	if (!c)
		return;
	rec->cmd_seq = c->seq;
	rec->cmd_kind = c->kind;
	rec->cmd_code = CDD_CMD_OK;
	switch (c->kind) {
	case CDD_CMD_RESET:
		cd_observer_reset(L->ws);
		L->stepped_before = false;
		L->resets++;
		break;
	case CDD_CMD_TARE:
		if (c->sensor >= L->nsensors)
			rec->cmd_code = CDD_CMD_EINVAL;
		else if (L->tare_sensor >= 0)
			rec->cmd_code = CDD_CMD_EBUSY;
		else if (L->health.state != CDD_STATE_RUNNING)
			rec->cmd_code = CDD_CMD_ESTATE;
		else if (moving(L, tare_max_qd(L, c->seq)))
			rec->cmd_code = CDD_CMD_EMOVING;
		else if (L->prev_contacts_sig & ~bias_affected(L, c->sensor))
			rec->cmd_code = CDD_CMD_ECONTACT;
		else if (joint_residual_high(L))
			rec->cmd_code = CDD_CMD_ERESIDUAL;
		else {
			double ms = c->seq == CDD_SEQ_AUTO ? L->cfg->ft_bias.duration_ms
							   : L->cfg->commands.tare_ms;
			start_tare(L, c->seq, c->sensor, ms_to_ticks(ms, L->rate_hz));
			rec->cmd_seq = -1;   /* answered when the window closes */
		}
		break;
	case CDD_CMD_THRESHOLDS:
		if (cd_ws_set_contact_thresholds(L->ws, c->sensor, c->offset[0], c->offset[1],
						 c->offset[2], c->offset[3]) != 0)
			rec->cmd_code = CDD_CMD_EINVAL;
		break;
	case CDD_CMD_SET_OFFSET:
		if (c->sensor >= 0 && c->sensor < L->nsensors) {
			memcpy(L->offset[c->sensor], c->offset, sizeof L->offset[0]);
			/* Restart the residuals from the corrected readings instead of
			 * waiting for the step to decay through the observer. */
			cd_observer_reset(L->ws);
			L->stepped_before = false;
			L->resets++;
			rec->cmd_seq = -1;
		} else {
			rec->cmd_code = CDD_CMD_EINVAL;
		}
		break;
	default:
		rec->cmd_code = CDD_CMD_EINVAL;
		break;
	}
	cdd_ring_release(&L->cmd);
}

static void tare_step(cdd_loop *L, cdd_record *rec)
{
	if (L->tare_sensor < 0)
		return;
	if (moving(L, tare_max_qd(L, L->tare_seq)) || L->health.state != CDD_STATE_RUNNING) {
		/* Conditions broke during the window: answer and give up. */
		if (L->tare_seq >= 0 || L->tare_seq == CDD_SEQ_AUTO) {
			rec->cmd_seq = L->tare_seq;
			rec->cmd_kind = CDD_CMD_TARE;
			rec->cmd_code = L->health.state != CDD_STATE_RUNNING ? CDD_CMD_ESTATE : CDD_CMD_EMOVING;
		}
		L->tare_sensor = -1;
		return;
	}
	for (int s = 0; s < L->nsensors; s++)
		for (int k = 0; k < 6; k++)
			L->tare_sum_w[s][k] += L->in.wrench[s][k] - L->offset[s][k];
	for (int j = 0; j < L->njoints; j++)
		L->tare_sum_q[j] += L->in.q[j];
	L->tare_n++;
	if (--L->tare_left > 0)
		return;
	int lastsensor = L->tare_sensor == CD_MAX_SENSORS ? L->nsensors - 1 : L->tare_sensor;
	for (int s = 0; s < L->nsensors; s++) {
		if (L->tare_sensor != CD_MAX_SENSORS && L->tare_sensor != s)
			continue;
		cdd_tare_result *t = cdd_ring_reserve(&L->tare);
		if (!t) {
			cdd_ring_drop(&L->tare);
			continue;
		}
		t->seq = L->tare_seq;
		t->sensor = (int8_t)s;
		t->samples = L->tare_n;
		t->last = (uint8_t)(s == lastsensor);
		for (int k = 0; k < 6; k++)
			t->mean_w[k] = L->tare_sum_w[s][k] / (double)L->tare_n;
		for (int j = 0; j < L->njoints; j++)
			t->mean_q[j] = L->tare_sum_q[j] / (double)L->tare_n;
		cdd_ring_commit(&L->tare);
	}
	L->tare_sensor = -1;
}

void cdd_loop_tick(cdd_loop *L, int64_t t_ns, int64_t mono_ns)
{
	cdd_record *rec = cdd_ring_reserve(&L->ring);
	cdd_record scratch;
	if (!rec)
		rec = &scratch;      /* still run the tick; the record is dropped below */

	drain(L, t_ns, mono_ns);
	cd_devset_update(L->ds, t_ns);

	cdd_health_in hin;
	for (int j = 0; j < L->njoints; j++) {
		cd_joint_sample js;
		cd_devset_joint(L->ds, (unsigned)L->joint_dev[j], &js);
		int64_t t = js.q.t_ns;
		if (js.dq.t_ns < t)
			t = js.dq.t_ns;
		if (js.tau.t_ns < t)
			t = js.tau.t_ns;
		hin.joint_age_ns[j] = age_of(t, t_ns);
		hin.joint_finite[j] = isfinite(js.q.v) && isfinite(js.dq.v) && isfinite(js.tau.v);
		L->in.q[j] = js.q.v;
		L->in.qd[j] = js.dq.v;
		L->in.tau[j] = js.tau.v;
	}
	for (int s = 0; s < L->nsensors; s++) {
		int64_t t;
		if (L->sensor_kind[s] == 'f') {
			cd_ft_sample fs;
			cd_devset_ft(L->ds, (unsigned)L->sensor_dev[s], &fs);
			t = fs.t_ns;
			for (int k = 0; k < 6; k++)
				L->in.wrench[s][k] = fs.w[k] + L->offset[s][k];
		} else {
			cd_torque_sample ts;
			cd_devset_torque(L->ds, (unsigned)L->sensor_dev[s], &ts);
			t = ts.tau.t_ns;
			L->in.wrench[s][0] = ts.tau.v + L->offset[s][0];
		}
		hin.sensor_age_ns[s] = age_of(t, t_ns);
		hin.sensor_finite[s] = (uint8_t)finite6(L->in.wrench[s], 6);
	}

	cdd_health_out ho;
	cdd_health_update(&L->health, &hin, L->tick, &ho);
	if (ho.reset_observer) {
		cd_observer_reset(L->ws);
		L->stepped_before = false;
		L->resets++;
	}
	rec->stepped = 0;
	rec->dt = 0;
	if (ho.run_observer) {
		double dt = L->stepped_before ? (double)(mono_ns - L->last_step_mono) * 1e-9
					      : L->period_ns * 1e-9;
		if (!(dt > 0))
			dt = L->period_ns * 1e-9;
		L->in.dt = dt;
		int rc = cd_step(L->model, L->ws, &L->in, &L->out);
		if (rc == 0) {
			L->stepped_before = true;
			L->last_step_mono = mono_ns;
			rec->stepped = 1;
			rec->dt = dt;
		} else {
			L->step_errors++;
			cdd_health_out hf;
			cdd_health_fault(&L->health, CDD_CAUSE_STEP_ERROR, -1, L->tick, &hf);
			if (hf.transition && !ho.transition)
				ho = hf;
			memset(&L->out, 0, sizeof L->out);
		}
	} else {
		memset(&L->out, 0, sizeof L->out);
	}

	/* A stale sensor invalidates its segment and the one above it, whose wrench
	 * is its own residual minus this sensor's. */
	uint32_t supp = 0;
	for (int s = 0; s < L->nsensors; s++)
		if (!L->health.sensor_valid[s]) {
			supp |= 1u << s;
			int p = cd_model_sensor_parent(L->model, s);
			if (p >= 0)
				supp |= 1u << p;
		}

	rec->tick = L->tick;
	rec->t_ns = t_ns;
	rec->state = L->health.state;
	rec->has_transition = (uint8_t)ho.transition;
	rec->tr = ho.tr;
	/* Contacts of suppressed segments are not reported (their wrench relies on
	 * a stale sensor); the set's changes are events for the publisher. */
	uint32_t active = 0;
	if (rec->stepped)
		for (int s = 0; s < L->out.contacts.nsegments && s < 32; s++)
			if ((L->out.contacts.contact[s].flags & CD_CONTACT_ACTIVE) && !(supp & (1u << s)))
				active |= 1u << s;
	rec->contacts_active = active;
	rec->contacts_changed = active != L->prev_contacts_sig;
	L->prev_contacts_sig = active;
	memcpy(rec->joint_valid, L->health.joint_valid, sizeof rec->joint_valid);
	memcpy(rec->sensor_valid, L->health.sensor_valid, sizeof rec->sensor_valid);
	rec->suppressed = supp;
	memcpy(rec->joint_age_ns, hin.joint_age_ns, sizeof rec->joint_age_ns);
	memcpy(rec->sensor_age_ns, hin.sensor_age_ns, sizeof rec->sensor_age_ns);
	rec->in = L->in;
	rec->out = L->out;
	rec->wake_ns = L->last_wake_ns;
	rec->compute_ns = L->last_compute_ns;
	rec->overruns = L->overruns;
	rec->observer_resets = L->resets;
	rec->step_errors = L->step_errors;
	rec->unmapped_frames = L->unmapped;
	memcpy(rec->bus, L->bc, sizeof rec->bus);
	rec->cmd_seq = -1;
	apply_commands(L, rec);
	tare_step(L, rec);

	if (rec == &scratch)
		cdd_ring_drop(&L->ring);
	else
		cdd_ring_commit(&L->ring);
	L->tick++;
	atomic_store_explicit(&L->tick_pub, (uint64_t)L->tick, memory_order_release);
}

/* ---- live and offline drivers ------------------------------------------ */

static int64_t ts_ns(const struct timespec *t)
{
	return (int64_t)t->tv_sec * 1000000000LL + t->tv_nsec;
}

static int64_t now_ns(clockid_t c)
{
	struct timespec t;
	clock_gettime(c, &t);
	return ts_ns(&t);
}

static void prefault_stack(int kb)
{
	if (kb <= 0)
		return;
	volatile unsigned char *buf = alloca((size_t)kb * 1024);
	for (int i = 0; i < kb * 1024; i += 4096)
		buf[i] = 0;
}

int cdd_rt_setup(cdd_loop *L, char *report, size_t replen)
{
	const cdd_config *c = L->cfg;
	size_t used = 0;
	int bad = 0;
	if (replen)
		report[0] = 0;
#define NOTE(...) do { if (used < replen) used += (size_t)snprintf(report + used, replen - used, __VA_ARGS__); } while (0)
	L->mem_locked = false;
	if (c->rt.lock_memory) {
		if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
			L->mem_locked = true;
		else {
			NOTE("warning: mlockall failed (%s): page faults may delay the loop\n", strerror(errno));
			bad = 1;
		}
	}
	prefault_stack(c->rt.prefault_stack_kb);
	if (c->rt.cpu >= 0) {
		cpu_set_t set;
		CPU_ZERO(&set);
		CPU_SET(c->rt.cpu, &set);
		int r = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
		if (r) {
			NOTE("warning: cannot pin the loop to CPU %d (%s)\n", c->rt.cpu, strerror(r));
			bad = 1;
		}
	}
	if (c->rt.priority == 0) {
		NOTE("note: rt.priority is 0: the loop runs without real-time scheduling\n");
		L->rt_active = false;
		return bad && c->rt.require ? -EPERM : 0;
	}
	struct sched_param sp = { .sched_priority = c->rt.priority };
	int r = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
	L->rt_active = r == 0;
	if (r) {
		NOTE("warning: SCHED_FIFO priority %d not permitted (%s): running without real-time scheduling\n",
		     c->rt.priority, strerror(r));
		bad = 1;
	}
#undef NOTE
	if (bad && c->rt.require)
		return -EPERM;
	return 0;
}

void cdd_loop_run_live(cdd_loop *L, int64_t max_ticks)
{
	struct timespec next;
	clock_gettime(CLOCK_MONOTONIC, &next);
	int64_t period = (int64_t)llround(L->period_ns);
	int64_t deadline = ts_ns(&next) + period;
	while (!atomic_load_explicit(&L->stop, memory_order_relaxed) &&
	       (max_ticks <= 0 || L->tick < max_ticks)) {
		next.tv_sec = deadline / 1000000000LL;
		next.tv_nsec = deadline % 1000000000LL;
		while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR)
			;
		int64_t woke = now_ns(CLOCK_MONOTONIC);
		L->last_wake_ns = woke - deadline;
		cdd_hist_add(&L->wake_hist, L->last_wake_ns);
		cdd_loop_tick(L, now_ns(CLOCK_REALTIME), woke);
		int64_t done = now_ns(CLOCK_MONOTONIC);
		L->last_compute_ns = done - woke;
		cdd_hist_add(&L->compute_hist, L->last_compute_ns);
		deadline += period;
		/* Work past the next deadline: skip the missed deadlines, count them. */
		while (done > deadline) {
			L->overruns++;
			deadline += period;
		}
	}
}

void cdd_loop_run_offline(cdd_loop *L, void (*drain_fn)(void *), void *arg)
{
	if (L->nlog == 0)
		return;
	int64_t t0 = L->log[0].t_ns;
	int64_t tend = L->log[L->nlog - 1].t_ns + (int64_t)L->period_ns;
	for (int64_t k = 0; !atomic_load(&L->stop); k++) {
		int64_t t = t0 + (int64_t)llround((double)k * L->period_ns);
		if (t > tend)
			break;
		cdd_loop_tick(L, t, t);
		/* Consumed after every tick, as the LCM thread would: commands and
		 * tare results act at the same ticks in every run. */
		drain_fn(arg);
	}
	drain_fn(arg);
}
