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

#include "core/regular_file.h"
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

/* ":LINE: devices" of the device an error of the devices names first
 * ("NAME: ..."), else ": devices". */
static const char *device_line(const cdd_config *cfg, const char *derr)
{
	static char buf[32];
	size_t l = strcspn(derr, ":");
	int line = 0;
	for (int i = 0; i < cfg->njoints && !line; i++)
		if (strlen(cfg->joint[i].name) == l && !strncmp(cfg->joint[i].name, derr, l))
			line = cfg->joint_line[i];
	for (int i = 0; i < cfg->nft && !line; i++)
		if (strlen(cfg->ft[i].name) == l && !strncmp(cfg->ft[i].name, derr, l))
			line = cfg->ft_line[i];
	for (int i = 0; i < cfg->ntorque && !line; i++)
		if (strlen(cfg->torque[i].name) == l && !strncmp(cfg->torque[i].name, derr, l))
			line = cfg->torque_line[i];
	if (line)
		snprintf(buf, sizeof buf, ":%d: devices", line);
	else
		snprintf(buf, sizeof buf, ": devices");
	return buf;
}

/* The devices with how their buses deliver them: receive options per
 * message, packets, CANopen nodes (bus by bus, in configuration order: the
 * transmit phase finds a device's node by that order), SYNC ids. */
static int build_devset(cdd_loop *L, const cdd_config *cfg, char *derr, size_t dlen)
{
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = cfg->joint;
	dc.n_joint = (unsigned)cfg->njoints;
	dc.ft = cfg->ft;
	dc.n_ft = (unsigned)cfg->nft;
	dc.torque = cfg->torque;
	dc.n_torque = (unsigned)cfg->ntorque;
	cd_msg_opts *mo = calloc((size_t)cfg->nbuses * CDD_BUS_MAX_MSGS + 1, sizeof *mo);
	cd_packet_cfg *pk = calloc((size_t)cfg->nbuses * CDD_BUS_MAX_PACKETS + 1, sizeof *pk);
	cd_node_cfg *nd = calloc((size_t)cfg->nbuses * CDD_BUS_MAX_NODES + 1, sizeof *nd);
	int rc = -ENOMEM;
	if (!mo || !pk || !nd)
		goto out;
	for (int b = 0; b < cfg->nbuses; b++) {
		const cdd_bus_cfg *bc = &cfg->bus[b];
		for (int m = 0; m < bc->nmsgs; m++) {
			const cdd_msg_cfg *c = &bc->msg[m];
			if (!c->id_mask && !c->min_len && !c->on_sync)
				continue;
			cd_msg_opts *o = &mo[dc.n_msg++];
			snprintf(o->message, sizeof o->message, "%s", c->name);
			o->bus = (uint8_t)b;
			o->id_mask = c->id_mask;
			o->min_len = (uint8_t)c->min_len;
			o->on_sync = c->on_sync;
			o->window_ns = (int64_t)llround(1e9 / c->rate_hz);
		}
		for (int k = 0; k < bc->npackets; k++)
			pk[dc.n_packet++] = bc->packet[k].p;
		if (bc->canopen.enabled) {
			dc.sync_id[b] = bc->canopen.sync_id;
			for (int k = 0; k < bc->canopen.nnodes; k++) {
				cd_node_cfg *n = &nd[dc.n_node++];
				n->bus = (uint8_t)b;
				n->node = (uint8_t)bc->canopen.node[k].id;
				snprintf(n->device, sizeof n->device, "%s", bc->canopen.node[k].device);
				n->heartbeat_ns = (int64_t)llround(bc->canopen.node[k].heartbeat_ms * 1e6);
			}
		}
	}
	dc.msg = mo;
	dc.packet = pk;
	dc.node = nd;
	rc = cd_devset_init(&L->ds, &L->dbc, &dc, derr, dlen);
out:
	free(mo);
	free(pk);
	free(nd);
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

	{
		const char *paths[CD_DBC_MAX_FILES];
		for (int k = 0; k < cfg->ndbc; k++)
			paths[k] = cfg->dbc_paths[k];
		rc = cd_dbc_load_files(&L->dbc, paths, (unsigned)cfg->ndbc, derr, sizeof derr);
	}
	if (rc)
		return fail(err, errlen, rc, "%s", derr);

	/* Every configured bus message must exist in the DBC. */
	for (int b = 0; b < cfg->nbuses; b++)
		for (int m = 0; m < cfg->bus[b].nmsgs; m++)
			if (!cd_dbc_find_message(&L->dbc, cfg->bus[b].msg[m].name)) {
				rc = fail(err, errlen, -EINVAL,
					  "%s:%d: key 'buses[%d].messages': expected a message of %s, got '%s'",
					  cfg->path, cfg->bus[b].msg[m].line, b, L->dbc.source,
					  cfg->bus[b].msg[m].name);
				goto fail_dbc;
			}

	rc = build_devset(L, cfg, derr, sizeof derr);
	if (rc) {
		rc = fail(err, errlen, rc, "%s%s: %s", cfg->path, device_line(cfg, derr), derr);
		goto fail_dbc;
	}

	/* Model joints and sensors find their devices by name. */
	for (int j = 0; j < L->njoints; j++) {
		L->joint_dev[j] = cd_devset_find(L->ds, CD_DEV_JOINT, cd_model_joint_name(model, j));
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
		L->sensor_kind[s] = kind == CD_SENSOR_FT6 ? CD_DEV_FT : CD_DEV_TORQUE;
		L->sensor_dev[s] = cd_devset_find(L->ds, L->sensor_kind[s], name);
		if (L->sensor_dev[s] < 0) {
			rc = fail(err, errlen, -EINVAL,
				  "%s: key 'devices.%s': expected a device named '%s' for model sensor %d (%s), got none",
				  cfg->path, cd_dev_kind_name(L->sensor_kind[s]), name, s,
				  kind == CD_SENSOR_FT6 ? "ft6" : "torque1");
			goto fail_ds;
		}
	}
	/* Counters time the steps only where every joint's frames have one. */
	if (cfg->rt.step_on_counters)
		for (int j = 0; j < L->njoints; j++)
			if (!cd_devset_joint_clocked(L->ds, (unsigned)L->joint_dev[j])) {
				rc = fail(err, errlen, -EINVAL,
					  "%s:%d: key 'rt.timebase': expected a frame counter and a message rate for "
					  "every joint with 'counters', got none for '%s' (its position message needs "
					  "a counter in devices.joints and a rate_hz in buses[].messages)",
					  cfg->path, cfg->rt.timebase_line, cd_model_joint_name(model, j));
				goto fail_ds;
			}
	/* A device nothing in the model uses is a configuration mistake. */
	if ((int)cd_devset_count(L->ds, CD_DEV_JOINT) != L->njoints) {
		rc = fail(err, errlen, -EINVAL, "%s: key 'devices.joints': expected %d joint modules (model.joints), got %u",
			  cfg->path, L->njoints, cd_devset_count(L->ds, CD_DEV_JOINT));
		goto fail_ds;
	}
	unsigned nsensor_devs = cd_devset_count(L->ds, CD_DEV_FT) + cd_devset_count(L->ds, CD_DEV_TORQUE);
	if ((int)nsensor_devs != L->nsensors) {
		rc = fail(err, errlen, -EINVAL, "%s: key 'devices': expected %d sensor devices (model.sensors), got %u",
			  cfg->path, L->nsensors, nsensor_devs);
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
		hc.sensor_max_age_ns[s] = L->sensor_kind[s] == CD_DEV_FT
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
	/* Locked memory (mlockall) that a typo could make gigabytes. */
	if ((double)cfg->rt.ring_capacity * (double)sizeof(cdd_record) > 512.0 * 1024 * 1024) {
		rc = fail(err, errlen, -E2BIG, "%s: key 'rt.ring_capacity': expected at most %zu records (512 MiB), got %d",
			  cfg->path, (size_t)(512.0 * 1024 * 1024 / sizeof(cdd_record)), cfg->rt.ring_capacity);
		goto fail_fbuf;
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
	if ((rc = cdd_ring_init(&L->ev, CDD_EV_RING, sizeof(cdd_event)))) {
		fail(err, errlen, rc, "cannot allocate the event ring");
		cdd_ring_free(&L->tare);
		goto fail_cmd;
	}
	for (int g = 0; g < cd_model_segment_count(model) && g < CD_MAX_SEGMENTS; g++)
		cd_ws_contact_thresholds(L->ws, g, L->thresholds[g]);
	cdd_cross_check_init(&L->cross, model, (int64_t)L->period_ns);
	L->unseen = 0;
	L->cross_held = 0;
	L->prev_state = CDD_STATE_INIT;
	L->in.q = L->in_q;
	L->in.qd = L->in_qd;
	L->in.tau = L->in_tau;
	L->out_scratch.r_joint = L->scratch_rj;
	L->out_scratch.r_joint_detect = L->scratch_rjd;
	L->out_held.r_joint = L->held_rj;
	L->out_held.r_joint_detect = L->held_rjd;
	L->out = &L->out_scratch;
	/* The workspace starts with payloads.active (cd_ws_new). */
	L->payload_source = cd_model_payload_startup(model) >= 0 ? CDD_PAYLOAD_PRESET : CDD_PAYLOAD_NONE;
	L->payload_tick = -1;

	L->nbuses = cfg->nbuses;
	for (int b = 0; b < cfg->nbuses; b++) {
		cd_bus_config bcfg;
		memset(&bcfg, 0, sizeof bcfg);
		snprintf(bcfg.ifname, sizeof bcfg.ifname, "%s", cfg->bus[b].iface);
		bcfg.fd = cfg->bus[b].fd;
		bcfg.error_frames = true;
		bcfg.bus_index = (uint8_t)b;
		bcfg.mono_stamps = true;   /* ages on CLOCK_MONOTONIC (loop.h) */
		const cdd_bus_cfg *bc = &cfg->bus[b];
		int nid = bc->nmsgs + 2 * bc->canopen.nnodes + (bc->canopen.enabled && !bc->canopen.master);
		if (nid > CD_BUS_MAX_IDS) {
			rc = fail(err, errlen, -EINVAL,
				  "%s:%d: key 'buses[%d]': expected at most %d identifiers to receive (messages, and "
				  "per CANopen node its heartbeat and EMCY), got %d",
				  cfg->path, bc->line, b, CD_BUS_MAX_IDS, nid);
			goto fail_tare;
		}
		bcfg.n_ids = 0;
		for (int m = 0; m < bc->nmsgs; m++) {
			const cd_dbc_message *dm = cd_dbc_find_message(&L->dbc, bc->msg[m].name);
			bcfg.ids[bcfg.n_ids] = dm->id;
			bcfg.ids_ext[bcfg.n_ids] = dm->ext;
			bcfg.id_masks[bcfg.n_ids++] = bc->msg[m].id_mask;
			if (dm->fd && !bc->fd) {
				rc = fail(err, errlen, -EINVAL,
					  "%s:%d: key 'buses[%d].fd': expected true for CAN FD message '%s', got false",
					  cfg->path, bc->line, b, dm->name);
				goto fail_tare;
			}
		}
		/* CANopen: each node's boot-up/heartbeat and EMCY; a passive
		 * listener takes the master's SYNC (a master's own is not
		 * received). */
		for (int k = 0; k < bc->canopen.nnodes; k++) {
			bcfg.ids[bcfg.n_ids++] = 0x700u + (uint32_t)bc->canopen.node[k].id;
			bcfg.ids[bcfg.n_ids++] = 0x080u + (uint32_t)bc->canopen.node[k].id;
		}
		if (bc->canopen.enabled && !bc->canopen.master)
			bcfg.ids[bcfg.n_ids++] = bc->canopen.sync_id;
		bcfg.rcvbuf_bytes = 1 << 20;
		if ((rc = cd_bus_init(&L->bus[b], &bcfg))) {
			fail(err, errlen, rc, "%s:%d: bus '%s': invalid bus settings", cfg->path,
			     cfg->bus[b].line, cfg->bus[b].name);
			goto fail_tare;
		}
		L->bc[b].state = live ? (int8_t)CD_BUS_CLOSED : -1;
	}
	if ((rc = cdd_tx_init(&L->tx, cfg, &L->dbc, L->ds, L->rate_hz, err, errlen)))
		goto fail_buses;
	cdd_hist_reset(&L->wake_hist);
	cdd_hist_reset(&L->compute_hist);
	atomic_init(&L->tick_pub, 0);
	atomic_init(&L->stop, 0);
	return 0;

fail_buses:
	for (int b = 0; b < L->nbuses; b++)
		cd_bus_close(&L->bus[b]);
fail_tare:
	cdd_ring_free(&L->ev);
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
	cdd_ring_free(&L->ev);
	cdd_ring_free(&L->tare);
	cdd_ring_free(&L->cmd);
	cdd_ring_free(&L->ring);
	if (!L->log_borrowed)
		free((void *)L->log);
	L->log = NULL;
	free(L->logrep);
	L->logrep = NULL;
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
		cd_busload_msg msgs[CDD_BUS_MAX_MSGS + CDD_BUS_MAX_TX];
		int nm = 0;
		for (int m = 0; m < c->bus[b].nmsgs; m++)
			cd_busload_from_dbc(cd_dbc_find_message(&L->dbc, c->bus[b].msg[m].name),
					    c->bus[b].msg[m].rate_hz, &msgs[nm++]);
		/* What contactd sends takes bus time too. */
		for (int k = 0; k < c->bus[b].ntx; k++) {
			const cdd_tx_cfg *t = &c->bus[b].tx[k];
			msgs[nm++] = (cd_busload_msg){ .ext = t->ext, .len = t->rtr ? 0 : t->len,
						       .rate_hz = cdd_tx_rate_hz(t, L->rate_hz) };
		}
		double load = cd_busload(msgs, (size_t)nm, c->bus[b].bitrate, c->bus[b].data_bitrate);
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

int cdd_loop_load_log(cdd_loop *L, const char *path, char *err, size_t errlen)
{
	char why[512];
	FILE *f = cd_open_regular(path, CD_CAP_LOG, "the log", why, sizeof why);
	if (!f)
		return fail(err, errlen, errno == ENOENT ? -ENOENT : -EINVAL, "%s", why);
	cd_candump_report *rep = calloc(1, sizeof *rep);
	if (!rep) {
		fclose(f);
		return fail(err, errlen, -ENOMEM, "out of memory reading %s", path);
	}
	const char *ifaces[CDD_MAX_BUSES];
	for (int b = 0; b < L->cfg->nbuses; b++)
		ifaces[b] = L->cfg->bus[b].iface;
	cd_frame *frames;
	size_t n;
	/* Silences over 100 ms are reported; a step back over 10 ms (more than a
	 * merge of per-interface logs ever shows) starts a new run. */
	int rc = cd_candump_load(f, path, ifaces, L->cfg->nbuses, 100000000, 10000000, &frames, &n, rep, err,
				 errlen);
	fclose(f);
	if (rc) {
		free(rep);
		return rc;
	}
	if (!L->log_borrowed)
		free((void *)L->log);
	L->log_borrowed = false;
	free(L->logrep);
	L->log = frames;
	L->nlog = n;
	L->logpos = 0;
	L->logend = n;   /* a caller ticking by hand takes the log as one run */
	L->logrep = rep;
	L->unmapped = rep->unmapped;
	return 0;
}

void cdd_loop_set_frames(cdd_loop *L, const cd_frame *f, size_t n)
{
	if (!L->log_borrowed)
		free((void *)L->log);
	L->log = f;
	L->log_borrowed = true;
	L->nlog = n;
	L->logpos = 0;
	L->logend = n;
}

size_t cdd_loop_frames_taken(const cdd_loop *L)
{
	return L->logpos;
}

/* ---- the tick ----------------------------------------------------------- */

/* Whether a frame's message is one its bus carries (buses[].messages, under
 * their id_mask; its CANopen nodes' heartbeats and EMCYs, another master's
 * SYNC), or one contactd sends on it (transmit: and canopen:, which a log
 * recorded on the bus holds, the SYNC a master's PDOs are stamped by among
 * them). A live socket's kernel filter already keeps others out; a log has
 * none, so a device's frames recorded (or forged) on another bus would be
 * taken for that device's. */
static bool on_its_bus(const cdd_loop *L, int b, const cd_frame *f)
{
	const cd_bus_config *c = &L->bus[b].cfg;
	if (c->accept_all)
		return true;
	bool ext = (f->flags & CD_FRAME_EFF) != 0;
	uint32_t full = ext ? CD_EFF_MASK : CD_SFF_MASK;
	for (int k = 0; k < c->n_ids; k++) {
		uint32_t m = c->id_masks[k] ? c->id_masks[k] : full;
		if (c->ids_ext[k] == ext && ((c->ids[k] ^ f->id) & m) == 0)
			return true;
	}
	const cdd_bus_cfg *bc = &L->cfg->bus[b];
	for (int k = 0; k < bc->ntx; k++)
		if (bc->tx[k].id == f->id && bc->tx[k].ext == ext)
			return true;
	return false;
}

static void feed(cdd_loop *L, int b, const cd_frame *f, int n)
{
	for (int i = 0; i < n; i++) {
		if (!on_its_bus(L, b, &f[i])) {
			L->bc[b].wrong++;
			continue;
		}
		int r = cd_devset_feed(L->ds, &f[i]);
		L->bc[b].frames++;
		if (r < 0)
			L->bc[b].bad++;
	}
}

static void drain(cdd_loop *L, int64_t age_ns)
{
	if (L->live) {
		for (int b = 0; b < L->nbuses; b++) {
			cd_bus *bus = &L->bus[b];
			cd_bus_service(bus, age_ns);
			/* The tick's own clock pair (wall time, wake-up): no clock
			 * reads per bus. */
			cd_bus_clock_hint(bus, L->t_out, age_ns);
			int n = cd_bus_drain(bus, L->fbuf, L->fbuf_len);
			if (n > 0)
				feed(L, b, L->fbuf, n);
			L->bc[b].drops = bus->stats.rx_drops;
			L->bc[b].errors = bus->stats.err_frames + bus->stats.rx_bad;
			L->bc[b].refuted = bus->stats.err_bus_off_refuted;
			L->bc[b].state = (int8_t)bus->stats.state;
			L->bc[b].tx_frames = bus->stats.tx_frames;
			L->bc[b].tx_unsent = bus->stats.tx_unsent;
			L->bc[b].tx_full = bus->stats.tx_enobufs;
		}
		return;
	}
	while (L->logpos < L->logend && L->log[L->logpos].t_ns <= age_ns) {
		const cd_frame *f = &L->log[L->logpos++];
		feed(L, f->bus, f, 1);
	}
}

/* Age of a sample received at t (0: never) at tick time now (age clock).
 * A stamp after the tick is not an age of 0: nothing can be received later
 * than it is used (live stamps are mapped and clamped by the buses), so it
 * is a bad stamp and the sample is not trusted. */
static int64_t mono_now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);   /* vDSO: no system call */
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static int64_t age_of(cdd_loop *L, int64_t t, int64_t now)
{
	if (t <= 0)
		return -1;
	if (t > now) {
		L->future_ages++;
		return CDD_AGE_FUTURE;
	}
	return now - t;
}

static int finite6(const double *w, int n)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(w[i]))
			return 0;
	return 1;
}

/* ---- events ------------------------------------------------------------- */

static int latch_empty(const cdd_loop *L)
{
	const cdd_ev_latch *l = &L->latch;
	if (l->tr_pending || l->ncmd)
		return 0;
	for (int s = 0; s < CD_MAX_SEGMENTS; s++)
		if (l->seg_pending[s])
			return 0;
	return 1;
}

/* Merges e into the latch: per segment and for transitions the newest wins
 * with a count of what it replaced; command results are kept one by one. */
static void latch_put(cdd_loop *L, const cdd_event *e)
{
	cdd_ev_latch *l = &L->latch;
	cdd_event *slot = NULL;
	uint8_t *pending = NULL;
	if (e->kind == CDD_EV_COMMAND) {
		if (l->ncmd < CDD_EV_LATCH_CMDS)
			l->cmd[l->ncmd++] = *e;
		else
			l->lost++;
		return;
	}
	if (e->kind == CDD_EV_TRANSITION) {
		slot = &l->tr;
		pending = &l->tr_pending;
	} else {
		int g = e->u.contact.segment;
		slot = &l->seg[g];
		pending = &l->seg_pending[g];
	}
	if (*pending) {
		int32_t n = slot->coalesced + 1 + e->coalesced;
		int8_t from = slot->u.tr.from;
		*slot = *e;
		slot->coalesced = n;
		if (e->kind == CDD_EV_TRANSITION)
			slot->u.tr.from = from;   /* from the first state to the last */
		l->coalesced++;
	} else {
		*slot = *e;
		*pending = 1;
	}
}

/* Oldest waiting events first, while the ring has room. */
static void latch_flush(cdd_loop *L)
{
	cdd_ev_latch *l = &L->latch;
	for (;;) {
		const cdd_event *best = NULL;
		int which = -2;
		if (l->ncmd) {
			best = &l->cmd[0];
			which = -3;
		}
		if (l->tr_pending && (!best || l->tr.tick < best->tick))
			best = &l->tr, which = -1;
		for (int g = 0; g < CD_MAX_SEGMENTS; g++)
			if (l->seg_pending[g] && (!best || l->seg[g].tick < best->tick))
				best = &l->seg[g], which = g;
		if (!best)
			return;
		cdd_event *slot = cdd_ring_reserve(&L->ev);
		if (!slot)
			return;   /* still full: it stays in the latch */
		*slot = *best;
		cdd_ring_commit(&L->ev);
		if (which == -3)
			memmove(&l->cmd[0], &l->cmd[1], (size_t)(--l->ncmd) * sizeof l->cmd[0]);
		else if (which == -1)
			l->tr_pending = 0;
		else
			l->seg_pending[which] = 0;
	}
}

static void emit(cdd_loop *L, const cdd_event *e)
{
	L->events++;
	/* Behind what already waits, so the order holds per segment and kind. */
	cdd_event *slot = latch_empty(L) ? cdd_ring_reserve(&L->ev) : NULL;
	if (slot) {
		*slot = *e;
		cdd_ring_commit(&L->ev);
		return;
	}
	latch_put(L, e);
}

static void emit_command(cdd_loop *L, int64_t id, int kind, int code)
{
	cdd_event e;
	memset(&e, 0, sizeof e);
	e.tick = L->tick;
	e.t_ns = L->t_out;
	e.kind = CDD_EV_COMMAND;
	e.state = L->health.state;
	e.u.cmd.id = id;
	e.u.cmd.kind = (int8_t)kind;
	e.u.cmd.code = (int8_t)code;
	emit(L, &e);
}

static void emit_contact(cdd_loop *L, int kind, int g, const cd_contact *k)
{
	cdd_event e;
	memset(&e, 0, sizeof e);
	e.tick = L->tick;
	e.t_ns = L->t_out;
	e.kind = (int8_t)kind;
	e.state = L->health.state;
	e.u.contact.segment = (int8_t)g;
	e.u.contact.link = (int16_t)k->link;
	e.u.contact.flags = k->flags;
	for (int i = 0; i < 3; i++) {
		e.u.contact.force[i] = k->wrench[i];
		e.u.contact.point[i] = k->point[i];
	}
	emit(L, &e);
}

/* ---- commands and tares ------------------------------------------------- */

static void start_tare(cdd_loop *L, int64_t seq, int sensor, int64_t ticks)
{
	L->tare_sensor = sensor < 0 ? CD_MAX_SENSORS : sensor;
	L->tare_identify = false;
	L->tare_add = false;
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
		if (fabs(L->out->r_joint[j]) > L->cfg->commands.tare_max_joint_residual)
			return 1;
	return 0;
}

/* Why a tare cannot start (or go on) now, CDD_CMD_OK if it can. */
static int tare_blocked(const cdd_loop *L, int64_t seq, int target)
{
	if (L->health.state != CDD_STATE_RUNNING)
		return CDD_CMD_ESTATE;
	if (moving(L, tare_max_qd(L, seq)))
		return CDD_CMD_EMOVING;
	if (L->prev_contacts_sig & ~bias_affected(L, target))
		return CDD_CMD_ECONTACT;
	if (joint_residual_high(L))
		return CDD_CMD_ERESIDUAL;
	return CDD_CMD_OK;
}

/* Segments a payload on `link` changes: its own only (the segments above it
 * take the difference of their sensor's residual and this one's, where the
 * payload cancels). A contact anywhere else is not the payload. */
static uint32_t payload_affected(const cdd_loop *L, int link)
{
	int g = link >= 0 ? cd_model_link_segment(L->model, link) : -1;
	return g >= 0 && g < 32 ? 1u << g : 0;
}

/* Why a payload cannot change now (set, clear, or the identified one). */
static int payload_blocked(const cdd_loop *L, const cd_payload *next)
{
	cd_payload now;
	cd_ws_payload(L->ws, &now);
	if (!(now.mass > 0) && !(next->mass > 0))
		return CDD_CMD_OK;      /* none to none: nothing changes */
	if (L->health.state != CDD_STATE_RUNNING && L->health.state != CDD_STATE_DEGRADED)
		return CDD_CMD_ESTATE;
	if (L->tare_sensor >= 0)
		return CDD_CMD_EBUSY;   /* a tare's expected load must not change under it */
	if (moving(L, L->cfg->commands.payload_max_qd))
		return CDD_CMD_EMOVING;
	if (L->prev_contacts_sig & ~(payload_affected(L, now.link) | payload_affected(L, next->link)))
		return CDD_CMD_ECONTACT;
	return CDD_CMD_OK;
}

/* Why an identify_payload window cannot start (or go on): at rest as for a
 * tare, and no contact but on the payload's own segment (an unmodelled
 * payload shows as one there). The joint residuals carry the payload's
 * weight: no check on them. */
static int identify_blocked(const cdd_loop *L, int sensor)
{
	if (L->health.state != CDD_STATE_RUNNING)
		return CDD_CMD_ESTATE;
	if (moving(L, L->cfg->commands.tare_max_qd))
		return CDD_CMD_EMOVING;
	if (L->prev_contacts_sig & ~(sensor >= 0 && sensor < 32 ? 1u << sensor : 0u))
		return CDD_CMD_ECONTACT;
	return CDD_CMD_OK;
}

/* The sensor an identify_payload weighs with: the one of the payload link's segment. */
static int identify_sensor(const cdd_loop *L)
{
	int link = cd_model_payload_link(L->model);
	int s = link >= 0 ? cd_model_link_segment(L->model, link) : -1;
	return s >= 0 && cd_model_sensor_kind(L->model, s) == CD_SENSOR_FT6 ? s : -1;
}

/* Commands from the LCM thread; results are events (their acks). */
static void apply_commands(cdd_loop *L)
{
	const cdd_command *c = cdd_ring_peek(&L->cmd);
	if (!c)
		return;
	int code = CDD_CMD_OK;
	int answer = 1;
	switch (c->kind) {
	case CDD_CMD_RESET:
		/* A reset restarts the residuals at zero: a contact present now
		 * would vanish for a filter time constant and more. */
		if (L->prev_contacts_sig) {
			code = CDD_CMD_ECONTACT;
			break;
		}
		cd_observer_reset(L->ws);
		L->stepped_before = false;
		L->resets++;
		break;
	case CDD_CMD_TARE:
		if (c->sensor >= L->nsensors)
			code = CDD_CMD_EINVAL;
		else if (L->tare_sensor >= 0)
			code = CDD_CMD_EBUSY;
		else if ((code = tare_blocked(L, c->seq, c->sensor)) == CDD_CMD_OK) {
			double ms = c->seq == CDD_SEQ_AUTO ? L->cfg->ft_bias.duration_ms
							   : L->cfg->commands.tare_ms;
			start_tare(L, c->seq, c->sensor, ms_to_ticks(ms, L->rate_hz));
			answer = 0;   /* answered when the window closes */
		}
		break;
	case CDD_CMD_THRESHOLDS:
		/* New levels decide a contact present now: raised, they release
		 * it while it lasts (as a reset would hide it). */
		if (L->prev_contacts_sig) {
			code = CDD_CMD_ECONTACT;
			break;
		}
		if (cd_ws_set_contact_thresholds(L->ws, c->sensor, c->offset[0], c->offset[1],
						 c->offset[2], c->offset[3]) != 0)
			code = CDD_CMD_EINVAL;
		else
			cd_ws_contact_thresholds(L->ws, c->sensor, L->thresholds[c->sensor]);
		break;
	case CDD_CMD_PAYLOAD:
		if ((code = payload_blocked(L, &c->payload.payload)) != CDD_CMD_OK)
			break;
		if (cd_ws_apply_payload(L->ws, &c->payload) != 0) {
			code = CDD_CMD_EINVAL;
			break;
		}
		L->payload_source = c->payload.payload.mass > 0 ? c->source : CDD_PAYLOAD_NONE;
		L->payload_changes++;
		L->payload_tick = L->tick;
		break;
	case CDD_CMD_IDENTIFY: {
		int s = identify_sensor(L);
		if (s < 0)
			code = CDD_CMD_EINVAL;
		else if (L->tare_sensor >= 0)
			code = CDD_CMD_EBUSY;
		else if ((code = identify_blocked(L, s)) == CDD_CMD_OK) {
			start_tare(L, c->seq, s, ms_to_ticks(L->cfg->commands.identify_ms, L->rate_hz));
			L->tare_identify = true;
			L->tare_add = c->offset[0] != 0;
			answer = 0;   /* answered once the payload it finds is in the model */
		}
		break;
	}
	case CDD_CMD_SET_OFFSET:
		if (c->sensor >= 0 && c->sensor < L->nsensors) {
			memcpy(L->offset[c->sensor], c->offset, sizeof L->offset[0]);
			/* Restart the residuals from the corrected readings instead of
			 * waiting for the step to decay through the observer. */
			cd_observer_reset(L->ws);
			L->stepped_before = false;
			L->resets++;
			answer = 0;   /* the publisher acks the tare it came from */
		} else {
			code = CDD_CMD_EINVAL;
		}
		break;
	default:
		code = CDD_CMD_EINVAL;
		break;
	}
	if (answer)
		emit_command(L, c->seq, c->kind, code);
	cdd_ring_release(&L->cmd);
}

/* One tick of a tare window. The conditions that let it start are checked at
 * every tick of it, and the readings must stay where they were: a load that
 * ramps in during the window would otherwise become the bias. */
static void tare_step(cdd_loop *L)
{
	if (L->tare_sensor < 0)
		return;
	int target = L->tare_sensor == CD_MAX_SENSORS ? -1 : L->tare_sensor;
	int code = L->tare_identify ? identify_blocked(L, target) : tare_blocked(L, L->tare_seq, target);
	for (int s = 0; s < L->nsensors && code == CDD_CMD_OK; s++) {
		if (target >= 0 && s != target)
			continue;
		double df = 0, dm = 0;
		for (int k = 0; k < 3; k++) {
			double a = L->in.wrench[s][k] - L->offset[s][k];
			double b = L->in.wrench[s][3 + k] - L->offset[s][3 + k];
			if (L->tare_n == 0) {
				L->tare_first_w[s][k] = a;
				L->tare_first_w[s][3 + k] = b;
			}
			df += (a - L->tare_first_w[s][k]) * (a - L->tare_first_w[s][k]);
			dm += (b - L->tare_first_w[s][3 + k]) * (b - L->tare_first_w[s][3 + k]);
		}
		if (sqrt(df) > L->cfg->commands.tare_max_change_n ||
		    (L->sensor_kind[s] == CD_DEV_FT && sqrt(dm) > L->cfg->commands.tare_max_change_nm))
			code = CDD_CMD_ECHANGED;
	}
	if (code != CDD_CMD_OK) {
		/* Conditions broke during the window: answer and give up. */
		emit_command(L, L->tare_seq, L->tare_identify ? CDD_CMD_IDENTIFY : CDD_CMD_TARE, code);
		L->tare_sensor = -1;
		return;
	}
	/* A tare averages the raw reading (its result replaces the bias); an
	 * identification the reading as stepped (bias removed). */
	for (int s = 0; s < L->nsensors; s++)
		for (int k = 0; k < 6; k++)
			L->tare_sum_w[s][k] += L->in.wrench[s][k] - (L->tare_identify ? 0 : L->offset[s][k]);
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
		t->identify = L->tare_identify;
		t->add = L->tare_add;
		cd_ws_payload(L->ws, &t->payload);
		for (int k = 0; k < 6; k++)
			t->mean_w[k] = L->tare_sum_w[s][k] / (double)L->tare_n;
		for (int j = 0; j < L->njoints; j++)
			t->mean_q[j] = L->tare_sum_q[j] / (double)L->tare_n;
		cdd_ring_commit(&L->tare);
	}
	L->tare_sensor = -1;
}

/* The sampling instant of the joint data in the input: the oldest of
 * every joint's newest sample (with a SYNC time base, their SYNC). */
static int64_t joint_sample_time(const cdd_loop *L)
{
	int64_t t = INT64_MAX;
	for (int j = 0; j < L->njoints; j++) {
		cd_joint_sample js;
		cd_devset_joint(L->ds, (unsigned)L->joint_dev[j], &js);
		int64_t tj = L->cfg->rt.step_on_counters ? js.clock_ns : js.q.t_ns;
		if (tj < t)
			t = tj;
	}
	return t == INT64_MAX ? 0 : t;
}

/* An output of no step: zeros, its joint arrays kept where they are. */
static void clear_output(cd_output *out, int njoints)
{
	double *rj = out->r_joint, *rjd = out->r_joint_detect;
	memset(out, 0, sizeof *out);
	out->r_joint = rj;
	out->r_joint_detect = rjd;
	memset(rj, 0, (size_t)njoints * sizeof(double));
	memset(rjd, 0, (size_t)njoints * sizeof(double));
}

/* dst = src, joint arrays copied into dst's own (the struct holds pointers). */
static void copy_output(cd_output *dst, const cd_output *src, int njoints)
{
	double *rj = dst->r_joint, *rjd = dst->r_joint_detect;
	memcpy(dst, src, sizeof *dst);
	dst->r_joint = rj;
	dst->r_joint_detect = rjd;
	memcpy(rj, src->r_joint, (size_t)njoints * sizeof(double));
	memcpy(rjd, src->r_joint_detect, (size_t)njoints * sizeof(double));
}

void cdd_loop_tick(cdd_loop *L, int64_t t_ns, int64_t age_ns)
{
	cdd_record *rec = cdd_ring_reserve(&L->ring);
	cdd_record scratch;
	if (!rec)
		rec = &scratch;      /* still run the tick; the record is dropped below */
	/* The step's output goes straight into the record (4 KB not copied). */
	cd_output *out = rec == &scratch ? &L->out_scratch : &rec->out;
	if (out == &rec->out) {
		out->r_joint = rec->r_joint;
		out->r_joint_detect = rec->r_joint_detect;
	}
	L->out = out;
	L->t_out = t_ns;
	latch_flush(L);

	drain(L, age_ns);
	/* Live, the frames were stamped up to the drain, which comes after the
	 * wake-up: ages are taken from now (the buses clamp a stamp to the
	 * moment they map it, so nothing drained is later than this). */
	if (L->live)
		age_ns = mono_now();
	cd_devset_update(L->ds, age_ns);
	/* Transmit phase: what the configuration sends (starts, polls, SYNC). */
	if (L->live)
		cdd_tx_phase(&L->tx, L->bus, L->nbuses, L->ds, L->tick, age_ns);

	cdd_health_in hin;
	memset(&hin, 0, sizeof hin);
	for (int j = 0; j < L->njoints; j++) {
		cd_joint_sample js;
		cd_devset_joint(L->ds, (unsigned)L->joint_dev[j], &js);
		int64_t t = js.q.t_ns;
		if (js.dq.t_ns < t)
			t = js.dq.t_ns;
		if (js.tau.t_ns < t)
			t = js.tau.t_ns;
		hin.joint_age_ns[j] = age_of(L, t, age_ns);
		hin.joint_finite[j] = isfinite(js.q.v) && isfinite(js.dq.v) && isfinite(js.tau.v);
		hin.joint_problem[j] = (uint8_t)cdd_problem_of_dev(js.problem);
		hin.joint_bits[j] = js.status_bits;
		L->in.q[j] = js.q.v;
		L->in.qd[j] = js.dq.v;
		L->in.tau[j] = js.tau.v;
	}
	for (int s = 0; s < L->nsensors; s++) {
		int64_t t;
		if (L->sensor_kind[s] == CD_DEV_FT) {
			cd_ft_sample fs;
			cd_devset_ft(L->ds, (unsigned)L->sensor_dev[s], &fs);
			t = fs.t_ns;
			for (int k = 0; k < 6; k++)
				L->in.wrench[s][k] = fs.w[k] + L->offset[s][k];
			hin.sensor_problem[s] = (uint8_t)cdd_problem_of_dev(fs.problem);
			hin.sensor_bits[s] = fs.status_bits;
		} else {
			cd_torque_sample ts;
			cd_devset_torque(L->ds, (unsigned)L->sensor_dev[s], &ts);
			t = ts.tau.t_ns;
			L->in.wrench[s][0] = ts.tau.v + L->offset[s][0];
			hin.sensor_problem[s] = (uint8_t)cdd_problem_of_dev(ts.problem);
			hin.sensor_bits[s] = ts.status_bits;
		}
		hin.sensor_age_ns[s] = age_of(L, t, age_ns);
		L->sensor_stamp[s] = t;
		hin.sensor_finite[s] = (uint8_t)finite6(L->in.wrench[s], 6);
		/* The last step's cross-check (its segment was suppressed at once). */
		if (!hin.sensor_problem[s] && (L->unseen >> s) & 1u)
			hin.sensor_problem[s] = CDD_PROB_UNSEEN;
	}

	cdd_health_out ho;
	cdd_health_update(&L->health, &hin, L->tick, &ho);
	if (ho.reset_observer) {
		cd_observer_reset(L->ws);
		L->stepped_before = false;
		L->resets++;
	}
	rec->stepped = 0;
	rec->held = 0;
	rec->dt = 0;
	/* timebase samples: the joints' sampling instant times the step (the
	 * SYNC where there is one; with counters, the senders' own clock); a
	 * tick without a new joint sample keeps the last step's output. */
	int64_t sample_t = 0;
	if (L->cfg->rt.step_on_samples)
		sample_t = joint_sample_time(L);
	bool hold = L->cfg->rt.step_on_samples && L->stepped_before && ho.run_observer && !ho.reset_observer &&
		    sample_t <= L->last_step_sample;
	if (hold) {
		copy_output(out, &L->out_held, L->njoints);
		rec->stepped = 1;
		rec->held = 1;
		L->held_ticks++;
	} else if (ho.run_observer) {
		double dt = L->stepped_before ? (double)(age_ns - L->last_step_mono) * 1e-9
					      : L->period_ns * 1e-9;
		if (L->cfg->rt.step_on_samples && L->stepped_before)
			dt = (double)(sample_t - L->last_step_sample) * 1e-9;
		if (!(dt > 0))
			dt = L->period_ns * 1e-9;
		L->in.dt = dt;
		int rc = cd_step(L->model, L->ws, &L->in, out);
		if (rc == 0) {
			L->stepped_before = true;
			L->last_step_mono = age_ns;
			L->last_step_sample = sample_t;
			rec->stepped = 1;
			rec->dt = dt;
			if (L->cfg->rt.step_on_samples)
				copy_output(&L->out_held, out, L->njoints);
		} else {
			L->step_errors++;
			cdd_health_out hf;
			cdd_health_fault(&L->health, CDD_CAUSE_STEP_ERROR, -1, L->tick, &hf);
			if (hf.transition && !ho.transition)
				ho = hf;
			clear_output(out, L->njoints);
		}
	} else {
		clear_output(out, L->njoints);
	}

	/* An invalid sensor invalidates its segment and the one above it, whose
	 * wrench is its own residual minus this sensor's; without a step (INIT,
	 * FAULT) nothing is observed. */
	uint32_t supp = 0;
	int nseg = cd_model_segment_count(L->model);
	for (int s = 0; s < L->nsensors; s++)
		if (!L->health.sensor_valid[s]) {
			supp |= 1u << s;
			int p = cd_model_sensor_parent(L->model, s);
			if (p >= 0)
				supp |= 1u << p;
		}
	/* A wrench the sensor above does not see is the sensor's own: its
	 * segment and the one above are suppressed from this step on (the
	 * health machine hears of it at the next tick). Held: not yet known
	 * (the parent lags), not reported either way. */
	uint32_t held = 0;
	L->unseen = rec->stepped && L->cfg->health.cross_check
			    ? cdd_cross_check_step(&L->cross, out, (const double (*)[4])L->thresholds,
						   L->sensor_stamp, &held)
			    : 0;
	L->cross_held += held != 0;
	for (int s = 0; s < L->nsensors; s++)
		if (((L->unseen | held) >> s) & 1u) {
			supp |= 1u << s;
			int p = cd_model_sensor_parent(L->model, s);
			if (p >= 0)
				supp |= 1u << p;
		}
	if (!rec->stepped)
		supp = nseg >= 32 ? ~0u : (1u << nseg) - 1;

	rec->tick = L->tick;
	rec->t_ns = t_ns;
	rec->state = L->health.state;
	rec->has_transition = (uint8_t)ho.transition;
	rec->tr = ho.tr;
	if (ho.transition) {
		cdd_event e;
		memset(&e, 0, sizeof e);
		e.tick = L->tick;
		e.t_ns = t_ns;
		e.kind = CDD_EV_TRANSITION;
		e.state = L->health.state;
		e.u.tr = ho.tr;
		emit(L, &e);
	}
	/* Contacts of suppressed segments are not reported (their wrench relies on
	 * an invalid sensor); the set's changes are events: a contact that ends
	 * while observed is released, one whose segment stops being observed is
	 * suspended (its fate is unknown). */
	uint32_t active = 0;
	if (rec->stepped)
		for (int s = 0; s < out->contacts.nsegments && s < 32; s++)
			if ((out->contacts.contact[s].flags & CD_CONTACT_ACTIVE) && !(supp & (1u << s)))
				active |= 1u << s;
	uint32_t on = active & ~L->prev_contacts_sig, off = L->prev_contacts_sig & ~active;
	for (int g = 0; g < nseg && g < CD_MAX_SEGMENTS; g++) {
		if (active & (1u << g))
			L->last_contact[g] = out->contacts.contact[g];
		if (on & (1u << g))
			emit_contact(L, CDD_EV_ONSET, g, &L->last_contact[g]);
		else if (off & (1u << g))
			emit_contact(L, (supp & (1u << g)) ? CDD_EV_SUSPENDED : CDD_EV_RELEASE, g, &L->last_contact[g]);
	}
	rec->contacts_active = active;
	rec->contacts_changed = active != L->prev_contacts_sig || L->health.state != L->prev_state;
	L->prev_contacts_sig = active;
	L->prev_state = L->health.state;
	memcpy(rec->joint_valid, L->health.joint_valid, sizeof rec->joint_valid);
	memcpy(rec->sensor_valid, L->health.sensor_valid, sizeof rec->sensor_valid);
	rec->suppressed = supp;
	memcpy(rec->joint_age_ns, hin.joint_age_ns, sizeof rec->joint_age_ns);
	memcpy(rec->sensor_age_ns, hin.sensor_age_ns, sizeof rec->sensor_age_ns);
	memcpy(rec->joint_problem, L->health.joint_problem, sizeof rec->joint_problem);
	memcpy(rec->sensor_problem, L->health.sensor_problem, sizeof rec->sensor_problem);
	memcpy(rec->joint_bits, hin.joint_bits, sizeof rec->joint_bits);
	memcpy(rec->sensor_bits, hin.sensor_bits, sizeof rec->sensor_bits);
	for (int j = 0; j < L->njoints; j++) {
		cd_dev_stats st;
		cd_devset_dev_stats(L->ds, CD_DEV_JOINT, (unsigned)L->joint_dev[j], &st);
		rec->joint_gaps[j] = st.seq_gaps;
		rec->joint_repeats[j] = st.seq_repeats;
		rec->joint_torn[j] = st.torn;
		rec->joint_boots[j] = st.boots;
	}
	for (int s = 0; s < L->nsensors; s++) {
		cd_dev_stats st;
		cd_devset_dev_stats(L->ds, L->sensor_kind[s], (unsigned)L->sensor_dev[s], &st);
		rec->sensor_gaps[s] = st.seq_gaps;
		rec->sensor_repeats[s] = st.seq_repeats;
		rec->sensor_torn[s] = st.torn;
		rec->sensor_boots[s] = st.boots;
	}
	uint64_t fut = L->future_ages, steps = 0;
	for (int b = 0; b < L->nbuses; b++) {
		fut += L->bus[b].stats.future_stamps;
		steps += L->bus[b].stats.clock_steps;
	}
	rec->future_stamps = fut;
	rec->clock_steps = steps;
	cd_devset_stats dst;
	cd_devset_stats_get(L->ds, &dst);
	rec->unknown_frames = dst.unknown_id;
	memcpy(rec->thresholds, L->thresholds, sizeof rec->thresholds);
	memcpy(rec->in.q, L->in.q, (size_t)L->njoints * sizeof(double));
	memcpy(rec->in.qd, L->in.qd, (size_t)L->njoints * sizeof(double));
	memcpy(rec->in.tau, L->in.tau, (size_t)L->njoints * sizeof(double));
	memcpy(rec->in.wrench, L->in.wrench, sizeof rec->in.wrench);
	rec->in.dt = L->in.dt;
	rec->wake_ns = L->last_wake_ns;
	rec->compute_ns = L->last_compute_ns;
	rec->overruns = L->overruns;
	rec->observer_resets = L->resets;
	rec->step_errors = L->step_errors;
	rec->unmapped_frames = L->unmapped;
	rec->held_ticks = L->held_ticks;
	memcpy(rec->bus, L->bc, sizeof rec->bus);
	apply_commands(L);
	tare_step(L);
	rec->events = L->events;
	/* The payload the next step uses (a change above is in force from it). */
	cd_ws_payload(L->ws, &rec->payload);
	rec->payload_source = L->payload_source;
	rec->payload_changes = L->payload_changes;
	rec->payload_tick = L->payload_tick;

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
	const cd_candump_report *rep = L->logrep;
	size_t nruns = rep && rep->nruns ? rep->nruns : 1;
	/* Before jumping over a gap, tick until every sample has gone stale, so
	 * the health machine sees the gap as it would live. */
	int64_t horizon = 10000000;
	for (int j = 0; j < L->health.cfg.njoints; j++)
		if (2 * L->health.cfg.joint_max_age_ns[j] + 10000000 > horizon)
			horizon = 2 * L->health.cfg.joint_max_age_ns[j] + 10000000;
	for (int s = 0; s < L->health.cfg.nsensors; s++)
		if (2 * L->health.cfg.sensor_max_age_ns[s] + 10000000 > horizon)
			horizon = 2 * L->health.cfg.sensor_max_age_ns[s] + 10000000;
	for (size_t r = 0; r < nruns && !atomic_load(&L->stop); r++) {
		size_t a = rep && rep->nruns ? rep->run_start[r] : 0;
		size_t b = rep && r + 1 < nruns ? rep->run_start[r + 1] : L->nlog;
		L->logpos = a;
		L->logend = b;
		int64_t base = L->log[a].t_ns, tend = L->log[b - 1].t_ns + (int64_t)L->period_ns;
		int64_t last_frame = base;
		for (int64_t k = 0; !atomic_load(&L->stop);) {
			int64_t t = base + (int64_t)llround((double)k * L->period_ns);
			if (t > tend)
				break;
			if (L->logpos > a)
				last_frame = L->log[L->logpos - 1].t_ns;
			if (L->logpos < b && L->log[L->logpos].t_ns - t > CDD_REPLAY_SKIP_NS &&
			    t - last_frame > horizon) {
				L->skipped_gaps++;
				L->skipped_ns += L->log[L->logpos].t_ns - t;
				base = L->log[L->logpos].t_ns;
				k = 0;
				continue;
			}
			cdd_loop_tick(L, t, t);
			/* Consumed after every tick, as the LCM thread would: commands and
			 * tare results act at the same ticks in every run. */
			drain_fn(arg);
			k++;
		}
	}
	drain_fn(arg);
}
