/* Daemon configuration parser: see config.h. */
#include "daemon/config.h"

#include <arpa/inet.h>
#include <errno.h>
#include <libgen.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon/yconf.h"

void cdd_config_warn(cdd_config *c, const char *fmt, ...)
{
	size_t used = strlen(c->warnings);
	if (used + 2 >= sizeof c->warnings)
		return;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(c->warnings + used, sizeof c->warnings - used - 1, fmt, ap);
	va_end(ap);
	used = strlen(c->warnings);
	c->warnings[used] = '\n';
	c->warnings[used + 1] = 0;
}

static int opt_double(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key,
		      double lo, double hi, double *out);
static int opt_bool(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key, bool *out);

void cdd_config_defaults(cdd_config *c)
{
	memset(c, 0, sizeof(*c));
	c->rt.priority = 80;
	c->rt.cpu = -1;
	c->rt.require = false;
	c->rt.lock_memory = true;
	c->rt.prefault_stack_kb = 256;
	c->rt.ring_capacity = 4096;
	c->rt.max_frames_per_tick = 64;
	snprintf(c->lcm.url, sizeof c->lcm.url, "%s", CDD_DEFAULT_LCM_URL);
	snprintf(c->lcm.ch_residual, CDD_CHANNEL_MAX, "CONTACTD_RESIDUAL");
	snprintf(c->lcm.ch_contacts, CDD_CHANNEL_MAX, "CONTACTD_CONTACTS");
	snprintf(c->lcm.ch_status, CDD_CHANNEL_MAX, "CONTACTD_STATUS");
	snprintf(c->lcm.ch_command, CDD_CHANNEL_MAX, "CONTACTD_COMMAND");
	snprintf(c->lcm.ch_ack, CDD_CHANNEL_MAX, "CONTACTD_ACK");
	snprintf(c->lcm.ch_events, CDD_CHANNEL_MAX, "CONTACTD_EVENTS");
	c->lcm.residual_decimation = 1;
	c->lcm.status_hz = 10;
	c->lcm.contacts_hz = 200;
	c->health.recover_ms = 1;
	c->health.sensor_settle_ms = 100;
	c->health.cross_check = true;
	c->health.init_grace_ms = 100;
	c->health.init_timeout_ms = 2000;
	c->commands.enabled = false;
	c->commands.max_skew_ms = 2000;
	c->commands.rate_hz = 5;
	c->commands.burst = 5;
	c->commands.reset_min_interval_ms = 1000;
	c->commands.force_on_min = 2;
	c->commands.force_on_max = 60;
	c->commands.moment_on_min = 0.5;
	c->commands.moment_on_max = 20;
	c->commands.tare_max_qd = 0.01;
	c->commands.tare_ms = 100;
	c->commands.tare_max_joint_residual = 2.0;
	c->commands.tare_max_change_n = 1.0;
	c->commands.tare_max_change_nm = 0.1;
	c->commands.payload_max_qd = 0.05;
	c->commands.identify_ms = 200;
	c->ft_bias.mode = CDD_BIAS_CONFIG;
	c->ft_bias.duration_ms = 200;
	c->ft_bias.max_qd = 0.01;
}

/* "MESSAGE.SIGNAL" into a cd_sig_cfg. */
static int sigref(cdd_yaml *y, yaml_node_t *n, const char *path, int64_t max_age,
		  cd_sig_cfg *out)
{
	char buf[2 * CD_DBC_NAME_MAX];
	if (cdd_yaml_str(y, n, path, buf, sizeof buf))
		return -EINVAL;
	char *dot = strchr(buf, '.');
	if (!dot || dot == buf || !dot[1] || strchr(dot + 1, '.') ||
	    (size_t)(dot - buf) >= CD_DBC_NAME_MAX || strlen(dot + 1) >= CD_DBC_NAME_MAX)
		return cdd_yaml_error(y, n, path, "expected MESSAGE.SIGNAL, got '%s'", buf);
	*dot = 0;
	memset(out, 0, sizeof(*out));
	memcpy(out->message, buf, (size_t)(dot - buf) + 1);
	memcpy(out->signal, dot + 1, strlen(dot + 1) + 1);
	out->max_age_ns = max_age;
	return 0;
}

static int max_age(cdd_yaml *y, yaml_node_t *map, const char *path, int64_t *out)
{
	char p[128];
	snprintf(p, sizeof p, "%s.max_age_us", path);
	yaml_node_t *n = cdd_yaml_get(y, map, "max_age_us");
	if (!n)
		return cdd_yaml_error(y, map, p, "expected a maximum sample age in microseconds, got nothing");
	double us;
	/* Beyond a second the staleness check would not deserve its name. */
	if (cdd_yaml_double(y, n, p, 1, 1e6, &us))
		return -EINVAL;
	*out = (int64_t)llround(us * 1000.0);
	return 0;
}

/* The data checks of one device (status bits, saturation, stuck gauges,
 * position/velocity) of a device of a kind. Defaults: on. */
static int parse_checks(cdd_yaml *y, yaml_node_t *map, const char *path, cd_dev_kind kind, int64_t age,
			cdd_config *c, cd_dev_checks *k)
{
	char p[128];
	yaml_node_t *v;
	memset(k, 0, sizeof *k);
	k->saturation = true;
	if (kind == CD_DEV_JOINT) {
		k->pv_tolerance = 0.002;
		k->pv_window_ns = 10000000;
		k->accel_limit = 2000;
	}
	if (kind == CD_DEV_FT)
		k->stuck_ns = 20000000;
	if ((v = cdd_yaml_get(y, map, "status"))) {
		snprintf(p, sizeof p, "%s.status", path);
		if (sigref(y, v, p, age, &k->status))
			return -EINVAL;
		snprintf(p, sizeof p, "%s.fault_bits", path);
		yaml_node_t *b = cdd_yaml_get(y, map, "fault_bits");
		long long bits;
		if (!b)
			return cdd_yaml_error(y, map, p, "expected the status bits that mean a fault (e.g. 0x81), got nothing");
		if (cdd_yaml_int(y, b, p, 1, 0xFFFFFFFFLL, &bits))
			return -EINVAL;
		k->fault_mask = (uint32_t)bits;
	} else if ((v = cdd_yaml_get(y, map, "fault_bits"))) {
		snprintf(p, sizeof p, "%s.fault_bits", path);
		return cdd_yaml_error(y, v, p, "expected %s.status (the signal the bits are in) with it, got none", path);
	}
	if ((v = cdd_yaml_get(y, map, "id_fault_bits"))) {
		long long bits;
		snprintf(p, sizeof p, "%s.id_fault_bits", path);
		if (cdd_yaml_int(y, v, p, 1, 0x1FFFFFFF, &bits))
			return -EINVAL;
		k->id_fault_mask = (uint32_t)bits;
	}
	if (opt_bool(y, map, path, "saturation", &k->saturation) ||
	    opt_double(y, map, path, "saturation_margin", 0, 1e6, &k->sat_margin))
		return -EINVAL;
	if (!k->saturation)
		cdd_config_warn(c, "%s: saturation check off: a sensor at its rail would be trusted", path);
	if (kind == CD_DEV_FT) {
		double ms = 20;
		if (opt_double(y, map, path, "stuck_ms", 0, 10000, &ms))
			return -EINVAL;
		k->stuck_ns = (int64_t)llround(ms * 1e6);
		if (ms == 0)
			cdd_config_warn(c, "%s.stuck_ms: 0: frozen gauges would not be noticed", path);
		else if (ms > 500)
			cdd_config_warn(c, "%s.stuck_ms: %g ms: frozen gauges would be trusted that long", path, ms);
		if (opt_double(y, map, path, "gauge_limit", 0, 1e7, &k->gauge_limit))
			return -EINVAL;
	}
	if (kind == CD_DEV_JOINT) {
		double tol = k->pv_tolerance, ms = 10;
		if (opt_double(y, map, path, "pv_tolerance", 0, 1, &tol) ||
		    opt_double(y, map, path, "pv_window_ms", 1, 1000, &ms) ||
		    opt_double(y, map, path, "accel_limit", 0, 1e6, &k->accel_limit))
			return -EINVAL;
		if (k->accel_limit == 0)
			cdd_config_warn(c, "%s.accel_limit: 0: a velocity that jumps between two samples would be trusted",
					path);
		else if (k->accel_limit < 100)
			cdd_config_warn(c, "%s.accel_limit: %g: below what an impact can give; real contacts would fault",
					path, k->accel_limit);
		k->pv_tolerance = tol;
		k->pv_window_ns = (int64_t)llround(ms * 1e6);
		if (tol == 0)
			cdd_config_warn(c, "%s.pv_tolerance: 0: position/velocity disagreement would not be noticed", path);
		else if (tol > 0.05)
			cdd_config_warn(c, "%s.pv_tolerance: %g: a velocity error of %g rad/s would pass", path, tol,
					tol / (ms * 1e-3));
	}
	return 0;
}

static void warn_age(cdd_config *c, const char *path, int64_t age_ns)
{
	if (age_ns > 10000000)
		cdd_config_warn(c, "%s.max_age_us: %lld us: data that old is still used as fresh", path,
				(long long)(age_ns / 1000));
}

static int name_into(cdd_yaml *y, yaml_node_t *map, const char *path, char *out, size_t cap)
{
	char p[128];
	snprintf(p, sizeof p, "%s.name", path);
	yaml_node_t *n = cdd_yaml_get(y, map, "name");
	if (!n)
		return cdd_yaml_error(y, map, p, "expected a name, got nothing");
	return cdd_yaml_str(y, n, p, out, cap);
}

/* One message of buses[].messages written as a mapping: NAME: rate_hz, or
 * NAME: {rate_hz, id_mask, min_len, on_sync}. */
static int parse_msg_opts(cdd_yaml *y, yaml_node_t *v, const char *pk, cdd_msg_cfg *m)
{
	static const char *const keys[] = { "rate_hz", "id_mask", "min_len", "on_sync", NULL };
	if (v->type != YAML_MAPPING_NODE)
		return cdd_yaml_double(y, v, pk, 0.001, 100000, &m->rate_hz);
	if (cdd_yaml_check_keys(y, v, pk, keys))
		return -EINVAL;
	char p[200];
	yaml_node_t *r = cdd_yaml_get(y, v, "rate_hz");
	snprintf(p, sizeof p, "%s.rate_hz", pk);
	if (!r)
		return cdd_yaml_error(y, v, p, "expected the message's rate in Hz, got nothing");
	if (cdd_yaml_double(y, r, p, 0.001, 100000, &m->rate_hz))
		return -EINVAL;
	long long x;
	if ((r = cdd_yaml_get(y, v, "id_mask"))) {
		snprintf(p, sizeof p, "%s.id_mask", pk);
		if (cdd_yaml_int(y, r, p, 1, 0x1FFFFFFF, &x))
			return -EINVAL;
		m->id_mask = (uint32_t)x;
	}
	if ((r = cdd_yaml_get(y, v, "min_len"))) {
		snprintf(p, sizeof p, "%s.min_len", pk);
		if (cdd_yaml_int(y, r, p, 1, 64, &x))
			return -EINVAL;
		m->min_len = (int)x;
	}
	if ((r = cdd_yaml_get(y, v, "on_sync"))) {
		snprintf(p, sizeof p, "%s.on_sync", pk);
		if (cdd_yaml_bool(y, r, p, &m->on_sync))
			return -EINVAL;
	}
	return 0;
}

/* A list of bytes 0..255, at most `max`. */
static int parse_bytes(cdd_yaml *y, yaml_node_t *v, const char *p, int max, uint8_t *out, int *n)
{
	int len = cdd_yaml_seq_len(v);
	if (len < 0 || len > max)
		return cdd_yaml_error(y, v, p, "expected a list of 0..%d bytes, got %s", max,
				      len < 0 ? "no list" : "more");
	for (int k = 0; k < len; k++) {
		char pk[200];
		long long b;
		snprintf(pk, sizeof pk, "%s[%d]", p, k);
		if (cdd_yaml_int(y, cdd_yaml_seq_item(y, v, k), pk, 0, 255, &b))
			return -EINVAL;
		out[k] = (uint8_t)b;
	}
	*n = len;
	return 0;
}

static int parse_transmit(cdd_yaml *y, yaml_node_t *v, const char *path, cdd_bus_cfg *bc)
{
	static const char *const keys[] = { "name", "id", "ext", "rtr", "len", "data", "when", "device",
		"retry_ms", "every_ticks", "rate_hz", NULL };
	static const char *const events[] = { "start", "reopen", "boot", "silence", NULL };
	int len = cdd_yaml_seq_len(v);
	char p[160], pk[200];
	snprintf(p, sizeof p, "%s.transmit", path);
	if (len < 0 || len > CDD_BUS_MAX_TX)
		return cdd_yaml_error(y, v, p, "expected a list of 0..%d frames, got %s", CDD_BUS_MAX_TX,
				      len < 0 ? "no list" : "more");
	for (int i = 0; i < len; i++) {
		yaml_node_t *t = cdd_yaml_seq_item(y, v, i), *x;
		cdd_tx_cfg *tx = &bc->tx[bc->ntx];
		char tp[180];
		memset(tx, 0, sizeof *tx);
		snprintf(tp, sizeof tp, "%s[%d]", p, i);
		if (cdd_yaml_check_keys(y, t, tp, keys))
			return -EINVAL;
		tx->line = cdd_yaml_line(t);
		tx->origin = CDD_TXO_CONFIG;
		snprintf(pk, sizeof pk, "%s.name", tp);
		if (!(x = cdd_yaml_get(y, t, "name")))
			return cdd_yaml_error(y, t, pk, "expected a name for the frame, got nothing");
		if (cdd_yaml_str(y, x, pk, tx->name, sizeof tx->name))
			return -EINVAL;
		for (int k = 0; k < bc->ntx; k++)
			if (!strcmp(bc->tx[k].name, tx->name))
				return cdd_yaml_error(y, x, pk, "expected a name unique on the bus, got '%s' twice", tx->name);
		if ((x = cdd_yaml_get(y, t, "ext"))) {
			snprintf(pk, sizeof pk, "%s.ext", tp);
			if (cdd_yaml_bool(y, x, pk, &tx->ext))
				return -EINVAL;
		}
		snprintf(pk, sizeof pk, "%s.id", tp);
		if (!(x = cdd_yaml_get(y, t, "id")))
			return cdd_yaml_error(y, t, pk, "expected the frame's identifier, got nothing");
		long long id, l;
		if (cdd_yaml_int(y, x, pk, 0, tx->ext ? 0x1FFFFFFF : 0x7FF, &id))
			return -EINVAL;
		tx->id = (uint32_t)id;
		if ((x = cdd_yaml_get(y, t, "rtr"))) {
			snprintf(pk, sizeof pk, "%s.rtr", tp);
			if (cdd_yaml_bool(y, x, pk, &tx->rtr))
				return -EINVAL;
		}
		yaml_node_t *d = cdd_yaml_get(y, t, "data"), *ln = cdd_yaml_get(y, t, "len");
		snprintf(pk, sizeof pk, "%s.data", tp);
		if (tx->rtr) {
			if (d)
				return cdd_yaml_error(y, d, pk, "expected no data in a remote request (rtr: true), got some");
			snprintf(pk, sizeof pk, "%s.len", tp);
			if (!ln)
				return cdd_yaml_error(y, t, pk, "expected the length the remote request asks for, got nothing");
			if (cdd_yaml_int(y, ln, pk, 0, 8, &l))
				return -EINVAL;
			tx->len = (uint8_t)l;
		} else {
			int nb = 0;
			if (!d)
				return cdd_yaml_error(y, t, pk, "expected the frame's bytes (a list, [] for none), got nothing");
			if (parse_bytes(y, d, pk, 8, tx->data, &nb))
				return -EINVAL;
			tx->len = (uint8_t)nb;
			if (ln) {
				snprintf(pk, sizeof pk, "%s.len", tp);
				return cdd_yaml_error(y, ln, pk, "expected no len with data (its length is the data's), got one");
			}
		}
		if ((x = cdd_yaml_get(y, t, "when"))) {
			snprintf(pk, sizeof pk, "%s.when", tp);
			int ne = cdd_yaml_seq_len(x);
			if (ne < 1)
				return cdd_yaml_error(y, x, pk, "expected a list of start | reopen | boot | silence, got %s",
						      ne < 0 ? "no list" : "an empty one");
			for (int k = 0; k < ne; k++) {
				int e;
				char pe[220];
				snprintf(pe, sizeof pe, "%s[%d]", pk, k);
				if (cdd_yaml_enum(y, cdd_yaml_seq_item(y, x, k), pe, events, &e))
					return -EINVAL;
				tx->on |= 1u << e;
			}
		}
		if ((x = cdd_yaml_get(y, t, "device"))) {
			snprintf(pk, sizeof pk, "%s.device", tp);
			if (cdd_yaml_str(y, x, pk, tx->device, sizeof tx->device))
				return -EINVAL;
		}
		if ((tx->on & (CDD_TX_BOOT | CDD_TX_SILENCE)) && !tx->device[0]) {
			snprintf(pk, sizeof pk, "%s.device", tp);
			return cdd_yaml_error(y, t, pk, "expected the device whose boot-up or silence sends it, got nothing");
		}
		if ((x = cdd_yaml_get(y, t, "retry_ms"))) {
			snprintf(pk, sizeof pk, "%s.retry_ms", tp);
			if (!(tx->on & CDD_TX_SILENCE))
				return cdd_yaml_error(y, x, pk, "expected retry_ms only with when: [silence], got it without");
			if (cdd_yaml_double(y, x, pk, 1, 60000, &tx->retry_ms))
				return -EINVAL;
		}
		long long every;
		if ((x = cdd_yaml_get(y, t, "every_ticks"))) {
			snprintf(pk, sizeof pk, "%s.every_ticks", tp);
			if (cdd_yaml_int(y, x, pk, 1, 1000000, &every))
				return -EINVAL;
			tx->every_ticks = (int)every;
		}
		if ((x = cdd_yaml_get(y, t, "rate_hz"))) {
			snprintf(pk, sizeof pk, "%s.rate_hz", tp);
			if (tx->every_ticks)
				return cdd_yaml_error(y, x, pk, "expected every_ticks or rate_hz, got both");
			if (cdd_yaml_double(y, x, pk, 0.001, 100000, &tx->rate_hz))
				return -EINVAL;
		}
		if (!tx->on && !tx->every_ticks && tx->rate_hz == 0)
			return cdd_yaml_error(y, t, tp, "expected when to send it (when: [...], every_ticks or rate_hz), got nothing");
		bc->ntx++;
	}
	return 0;
}

static int parse_packets(cdd_yaml *y, yaml_node_t *v, const char *path, cdd_bus_cfg *bc)
{
	static const char *const keys[] = { "message", "parts", "header", "checksum", NULL };
	static const char *const sums[] = { "none", "sum16be", "sum16le", "sum8", "xor8", NULL };
	int len = cdd_yaml_seq_len(v);
	char p[160], pk[200];
	snprintf(p, sizeof p, "%s.packets", path);
	if (len < 0 || len > CDD_BUS_MAX_PACKETS)
		return cdd_yaml_error(y, v, p, "expected a list of 0..%d packets, got %s", CDD_BUS_MAX_PACKETS,
				      len < 0 ? "no list" : "more");
	for (int i = 0; i < len; i++) {
		yaml_node_t *t = cdd_yaml_seq_item(y, v, i), *x;
		cdd_packet_cfg *pc = &bc->packet[i];
		char tp[180];
		memset(pc, 0, sizeof *pc);
		snprintf(tp, sizeof tp, "%s[%d]", p, i);
		if (cdd_yaml_check_keys(y, t, tp, keys))
			return -EINVAL;
		pc->line = cdd_yaml_line(t);
		snprintf(pk, sizeof pk, "%s.message", tp);
		if (!(x = cdd_yaml_get(y, t, "message")))
			return cdd_yaml_error(y, t, pk, "expected the DBC message of the whole packet, got nothing");
		if (cdd_yaml_str(y, x, pk, pc->p.message, sizeof pc->p.message))
			return -EINVAL;
		snprintf(pk, sizeof pk, "%s.parts", tp);
		x = cdd_yaml_get(y, t, "parts");
		int np = x ? cdd_yaml_seq_len(x) : -1;
		if (np < 1 || np > CD_PACKET_MAX_PARTS)
			return cdd_yaml_error(y, x ? x : t, pk, "expected the list of 1..%d messages the packet comes in, in order, got %s",
					      CD_PACKET_MAX_PARTS, np < 0 ? "none" : "another length");
		for (int k = 0; k < np; k++) {
			char pe[220];
			snprintf(pe, sizeof pe, "%s[%d]", pk, k);
			if (cdd_yaml_str(y, cdd_yaml_seq_item(y, x, k), pe, pc->p.part[k], CD_DBC_NAME_MAX))
				return -EINVAL;
		}
		pc->p.n_parts = (unsigned)np;
		if ((x = cdd_yaml_get(y, t, "header"))) {
			int nh = 0;
			snprintf(pk, sizeof pk, "%s.header", tp);
			if (parse_bytes(y, x, pk, CD_PACKET_MAX_HEADER, pc->p.header, &nh))
				return -EINVAL;
			pc->p.n_header = (unsigned)nh;
		}
		if ((x = cdd_yaml_get(y, t, "checksum"))) {
			int e;
			snprintf(pk, sizeof pk, "%s.checksum", tp);
			if (cdd_yaml_enum(y, x, pk, sums, &e))
				return -EINVAL;
			pc->p.checksum = (cd_checksum)e;
		}
	}
	bc->npackets = len;
	return 0;
}

static int parse_canopen(cdd_yaml *y, yaml_node_t *v, const char *path, cdd_bus_cfg *bc)
{
	static const char *const keys[] = { "role", "sync_id", "sync_every_ticks", "nmt_retry_ms", "nodes", NULL };
	static const char *const nkeys[] = { "id", "device", "heartbeat_ms", NULL };
	static const char *const roles[] = { "master", "passive", NULL };
	char p[160], pk[200];
	cdd_canopen_cfg *co = &bc->canopen;
	snprintf(p, sizeof p, "%s.canopen", path);
	if (cdd_yaml_check_keys(y, v, p, keys))
		return -EINVAL;
	co->enabled = true;
	co->line = cdd_yaml_line(v);
	co->sync_id = 0x080;
	co->sync_every_ticks = 1;
	co->nmt_retry_ms = 100;
	yaml_node_t *x;
	int role;
	snprintf(pk, sizeof pk, "%s.role", p);
	if (!(x = cdd_yaml_get(y, v, "role")))
		return cdd_yaml_error(y, v, pk, "expected master (contactd starts the nodes and produces SYNC) or passive "
				      "(another process does; contactd only listens), got nothing");
	if (cdd_yaml_enum(y, x, pk, roles, &role))
		return -EINVAL;
	co->master = role == 0;
	long long id;
	if ((x = cdd_yaml_get(y, v, "sync_id"))) {
		snprintf(pk, sizeof pk, "%s.sync_id", p);
		if (cdd_yaml_int(y, x, pk, 1, 0x7FF, &id))
			return -EINVAL;
		co->sync_id = (uint32_t)id;
	}
	if ((x = cdd_yaml_get(y, v, "sync_every_ticks"))) {
		snprintf(pk, sizeof pk, "%s.sync_every_ticks", p);
		if (!co->master)
			return cdd_yaml_error(y, x, pk, "expected no SYNC period in passive mode (the master produces it), got one");
		if (cdd_yaml_int(y, x, pk, 1, 100000, &id))
			return -EINVAL;
		co->sync_every_ticks = (int)id;
	}
	if ((x = cdd_yaml_get(y, v, "nmt_retry_ms"))) {
		snprintf(pk, sizeof pk, "%s.nmt_retry_ms", p);
		if (!co->master)
			return cdd_yaml_error(y, x, pk, "expected no NMT in passive mode, got nmt_retry_ms");
		if (cdd_yaml_double(y, x, pk, 1, 60000, &co->nmt_retry_ms))
			return -EINVAL;
	}
	snprintf(pk, sizeof pk, "%s.nodes", p);
	x = cdd_yaml_get(y, v, "nodes");
	int nn = x ? cdd_yaml_seq_len(x) : -1;
	if (nn < 1 || nn > CDD_BUS_MAX_NODES)
		return cdd_yaml_error(y, x ? x : v, pk, "expected a list of 1..%d nodes {id, device}, got %s",
				      CDD_BUS_MAX_NODES, nn < 0 ? "none" : "more");
	for (int i = 0; i < nn; i++) {
		yaml_node_t *e = cdd_yaml_seq_item(y, x, i), *f;
		char np[220], ne[240];
		snprintf(np, sizeof np, "%s[%d]", pk, i);
		if (cdd_yaml_check_keys(y, e, np, nkeys))
			return -EINVAL;
		co->node[i].line = cdd_yaml_line(e);
		snprintf(ne, sizeof ne, "%s.id", np);
		if (!(f = cdd_yaml_get(y, e, "id")))
			return cdd_yaml_error(y, e, ne, "expected the node id 1..127, got nothing");
		if (cdd_yaml_int(y, f, ne, 1, 127, &id))
			return -EINVAL;
		co->node[i].id = (int)id;
		for (int k = 0; k < i; k++)
			if (co->node[k].id == co->node[i].id)
				return cdd_yaml_error(y, f, ne, "expected each node id once on the bus, got %d twice", (int)id);
		snprintf(ne, sizeof ne, "%s.device", np);
		if (!(f = cdd_yaml_get(y, e, "device")))
			return cdd_yaml_error(y, e, ne, "expected the device (devices: name) the node is, got nothing");
		if (cdd_yaml_str(y, f, ne, co->node[i].device, sizeof co->node[i].device))
			return -EINVAL;
		if ((f = cdd_yaml_get(y, e, "heartbeat_ms"))) {
			snprintf(ne, sizeof ne, "%s.heartbeat_ms", np);
			if (cdd_yaml_double(y, f, ne, 1, 65535, &co->node[i].heartbeat_ms))
				return -EINVAL;
		}
	}
	co->nnodes = nn;
	return 0;
}

/* What canopen: makes contactd send as the master: each node's NMT start
 * (start, reopen, its boot-up, its silence) and the SYNC. */
static int canopen_transmit(cdd_yaml *y, yaml_node_t *b, const char *path, cdd_bus_cfg *bc)
{
	cdd_canopen_cfg *co = &bc->canopen;
	if (!co->master)
		return 0;
	if (bc->ntx + co->nnodes + 1 > CDD_BUS_MAX_TX)
		return cdd_yaml_error(y, b, path, "expected at most %d frames to send with the CANopen master's, got more",
				      CDD_BUS_MAX_TX);
	for (int i = 0; i < co->nnodes; i++) {
		cdd_tx_cfg *tx = &bc->tx[bc->ntx++];
		memset(tx, 0, sizeof *tx);
		snprintf(tx->name, sizeof tx->name, "nmt_start_%d", co->node[i].id);
		tx->id = 0x000;
		tx->len = 2;
		tx->data[0] = 0x01;   /* CiA 301 NMT: start remote node */
		tx->data[1] = (uint8_t)co->node[i].id;
		tx->on = CDD_TX_START | CDD_TX_REOPEN | CDD_TX_BOOT | CDD_TX_SILENCE;
		snprintf(tx->device, sizeof tx->device, "%s", co->node[i].device);
		tx->retry_ms = co->nmt_retry_ms;
		tx->origin = CDD_TXO_NMT;
		tx->line = co->node[i].line;
	}
	cdd_tx_cfg *tx = &bc->tx[bc->ntx++];
	memset(tx, 0, sizeof *tx);
	snprintf(tx->name, sizeof tx->name, "sync");
	tx->id = co->sync_id;
	tx->len = 0;
	tx->every_ticks = co->sync_every_ticks;
	tx->origin = CDD_TXO_SYNC;
	tx->line = co->line;
	return 0;
}

static int parse_buses(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "iface", "fd", "bitrate", "data_bitrate",
		"rate_hz", "messages", "force_load", "transmit", "packets", "canopen", NULL };
	int len = cdd_yaml_seq_len(n);
	if (len < 1 || len > CDD_MAX_BUSES)
		return cdd_yaml_error(y, n, "buses", "expected a list of 1..%d buses, got %s",
				      CDD_MAX_BUSES, len < 0 ? "no list" : "too many");
	c->nbuses = len;
	for (int i = 0; i < len; i++) {
		yaml_node_t *b = cdd_yaml_seq_item(y, n, i);
		cdd_bus_cfg *bc = &c->bus[i];
		char path[64], p[128];
		snprintf(path, sizeof path, "buses[%d]", i);
		if (cdd_yaml_check_keys(y, b, path, keys))
			return -EINVAL;
		bc->line = cdd_yaml_line(b);
		if (name_into(y, b, path, bc->name, sizeof bc->name))
			return -EINVAL;
		for (int k = 0; k < i; k++)
			if (!strcmp(c->bus[k].name, bc->name)) {
				snprintf(p, sizeof p, "%s.name", path);
				return cdd_yaml_error(y, b, p, "expected a unique bus name, got '%s' twice",
						      bc->name);
			}
		snprintf(p, sizeof p, "%s.iface", path);
		yaml_node_t *v = cdd_yaml_get(y, b, "iface");
		if (!v)
			return cdd_yaml_error(y, b, p, "expected an interface name, got nothing");
		if (cdd_yaml_str(y, v, p, bc->iface, sizeof bc->iface))
			return -EINVAL;
		for (int k = 0; k < i; k++)
			if (!strcmp(c->bus[k].iface, bc->iface))
				return cdd_yaml_error(y, v, p, "expected each interface once, got '%s' twice",
						      bc->iface);
		bc->fd = false;
		if ((v = cdd_yaml_get(y, b, "fd"))) {
			snprintf(p, sizeof p, "%s.fd", path);
			if (cdd_yaml_bool(y, v, p, &bc->fd))
				return -EINVAL;
		}
		long long br = 1000000, dbr = 0;
		if ((v = cdd_yaml_get(y, b, "bitrate"))) {
			snprintf(p, sizeof p, "%s.bitrate", path);
			if (cdd_yaml_int(y, v, p, 10000, 1000000, &br))
				return -EINVAL;
		}
		dbr = br;
		if ((v = cdd_yaml_get(y, b, "data_bitrate"))) {
			snprintf(p, sizeof p, "%s.data_bitrate", path);
			if (!bc->fd)
				return cdd_yaml_error(y, v, p, "expected no data bit rate on a classic bus (fd: false), got one");
			if (cdd_yaml_int(y, v, p, br, 16000000, &dbr))
				return -EINVAL;
		}
		bc->bitrate = (uint32_t)br;
		bc->data_bitrate = (uint32_t)dbr;
		double rate = 0;
		if ((v = cdd_yaml_get(y, b, "rate_hz"))) {
			snprintf(p, sizeof p, "%s.rate_hz", path);
			if (cdd_yaml_double(y, v, p, 0.001, 100000, &rate))
				return -EINVAL;
		}
		if ((v = cdd_yaml_get(y, b, "force_load"))) {
			snprintf(p, sizeof p, "%s.force_load", path);
			if (cdd_yaml_bool(y, v, p, &bc->force_load))
				return -EINVAL;
		}
		snprintf(p, sizeof p, "%s.messages", path);
		v = cdd_yaml_get(y, b, "messages");
		if (!v)
			return cdd_yaml_error(y, b, p, "expected the DBC messages this bus carries, got nothing");
		if (v->type == YAML_SEQUENCE_NODE) {
			int m = cdd_yaml_seq_len(v);
			if (m < 1 || m > CDD_BUS_MAX_MSGS)
				return cdd_yaml_error(y, v, p, "expected 1..%d message names, got %d",
						      CDD_BUS_MAX_MSGS, m);
			if (rate <= 0)
				return cdd_yaml_error(y, v, p, "expected %s.rate_hz with a list of messages (or a mapping NAME: rate_hz), got no rate", path);
			for (int k = 0; k < m; k++) {
				char pk[160];
				snprintf(pk, sizeof pk, "%s[%d]", p, k);
				if (cdd_yaml_str(y, cdd_yaml_seq_item(y, v, k), pk, bc->msg[k].name, CD_DBC_NAME_MAX))
					return -EINVAL;
				bc->msg[k].rate_hz = rate;
				bc->msg[k].line = cdd_yaml_line(cdd_yaml_seq_item(y, v, k));
			}
			bc->nmsgs = m;
		} else if (v->type == YAML_MAPPING_NODE) {
			int m = 0;
			for (yaml_node_pair_t *pr = v->data.mapping.pairs.start;
			     pr < v->data.mapping.pairs.top; pr++, m++) {
				if (m >= CDD_BUS_MAX_MSGS)
					return cdd_yaml_error(y, v, p, "expected at most %d messages, got more",
							      CDD_BUS_MAX_MSGS);
				yaml_node_t *k = yaml_document_get_node(&y->doc, pr->key);
				yaml_node_t *val = yaml_document_get_node(&y->doc, pr->value);
				char pk[160];
				snprintf(pk, sizeof pk, "%s.%s", p, cdd_yaml_text(k));
				if (cdd_yaml_str(y, k, pk, bc->msg[m].name, CD_DBC_NAME_MAX) ||
				    parse_msg_opts(y, val, pk, &bc->msg[m]))
					return -EINVAL;
				bc->msg[m].line = cdd_yaml_line(k);
			}
			bc->nmsgs = m;
		} else {
			return cdd_yaml_error(y, v, p, "expected a list of message names or a mapping NAME: rate_hz, got '%s'",
					      cdd_yaml_text(v));
		}
		if ((v = cdd_yaml_get(y, b, "transmit")) && parse_transmit(y, v, path, bc))
			return -EINVAL;
		if ((v = cdd_yaml_get(y, b, "packets")) && parse_packets(y, v, path, bc))
			return -EINVAL;
		if ((v = cdd_yaml_get(y, b, "canopen"))) {
			if (parse_canopen(y, v, path, bc))
				return -EINVAL;
			/* Passive: another master runs the network; contactd sends nothing on it. */
			if (!bc->canopen.master && bc->ntx) {
				snprintf(p, sizeof p, "%s.transmit", path);
				return cdd_yaml_error(y, cdd_yaml_get(y, b, "transmit"), p,
						      "expected nothing to send on a bus whose CANopen role is passive, got %d frames",
						      bc->ntx);
			}
			if (canopen_transmit(y, b, path, bc))
				return -EINVAL;
		}
		/* A message on two buses would be decoded twice. */
		for (int k = 0; k < bc->nmsgs; k++)
			for (int o = 0; o <= i; o++)
				for (int l = 0; l < (o == i ? k : c->bus[o].nmsgs); l++)
					if (!strcmp(c->bus[o].msg[l].name, bc->msg[k].name))
						return cdd_yaml_error(y, v, p, "expected each message on one bus once, got '%s' twice",
								      bc->msg[k].name);
	}
	return 0;
}

/* The period of a message at its configured rate, ns (0: no bus carries it;
 * a packet: its first part's). */
static int64_t msg_period_ns(const cdd_config *c, const char *name)
{
	for (int b = 0; b < c->nbuses; b++) {
		for (int m = 0; m < c->bus[b].nmsgs; m++)
			if (!strcmp(c->bus[b].msg[m].name, name))
				return (int64_t)llround(1e9 / c->bus[b].msg[m].rate_hz);
		for (int k = 0; k < c->bus[b].npackets; k++)
			if (!strcmp(c->bus[b].packet[k].p.message, name))
				return msg_period_ns(c, c->bus[b].packet[k].p.part[0]);
	}
	return 0;
}

static int parse_joints(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "position", "velocity", "torque", "counter",
		"max_age_us", "status", "fault_bits", "saturation", "saturation_margin", "pv_tolerance", "accel_limit",
		"pv_window_ms", "gear_ratio", "id_fault_bits", NULL };
	int len = cdd_yaml_seq_len(n);
	if (len < 1 || len > CD_MAX_JOINTS)
		return cdd_yaml_error(y, n, "devices.joints", "expected a list of 1..%d joint modules, got %s",
				      CD_MAX_JOINTS, len < 0 ? "no list" : "too many");
	c->njoints = len;
	for (int i = 0; i < len; i++) {
		yaml_node_t *j = cdd_yaml_seq_item(y, n, i);
		cd_joint_config *jc = &c->joint[i];
		char path[64], p[128];
		snprintf(path, sizeof path, "devices.joints[%d]", i);
		if (cdd_yaml_check_keys(y, j, path, keys))
			return -EINVAL;
		c->joint_line[i] = cdd_yaml_line(j);
		if (name_into(y, j, path, jc->name, sizeof jc->name))
			return -EINVAL;
		int64_t age;
		if (max_age(y, j, path, &age))
			return -EINVAL;
		static const char *const req[] = { "position", "velocity", "torque" };
		cd_sig_cfg *dst[] = { &jc->pos, &jc->vel, &jc->tau };
		for (int k = 0; k < 3; k++) {
			snprintf(p, sizeof p, "%s.%s", path, req[k]);
			yaml_node_t *v = cdd_yaml_get(y, j, req[k]);
			if (!v)
				return cdd_yaml_error(y, j, p, "expected MESSAGE.SIGNAL, got nothing");
			if (sigref(y, v, p, age, dst[k]))
				return -EINVAL;
		}
		yaml_node_t *v = cdd_yaml_get(y, j, "counter");
		if (v) {
			snprintf(p, sizeof p, "%s.counter", path);
			if (sigref(y, v, p, age, &jc->seq))
				return -EINVAL;
		}
		if (parse_checks(y, j, path, CD_DEV_JOINT, age, c, &jc->chk))
			return -EINVAL;
		if ((v = cdd_yaml_get(y, j, "gear_ratio"))) {
			snprintf(p, sizeof p, "%s.gear_ratio", path);
			if (cdd_yaml_double(y, v, p, 1e-3, 1e4, &jc->gear))
				return -EINVAL;
		}
		/* The sender's period, for the position/velocity check: the rate of
		 * the position's message on its bus. It is also the window in
		 * which a sample's parts arrive when its signals come in several
		 * messages. */
		jc->chk.pv_period_ns = msg_period_ns(c, jc->pos.message);
		jc->window_ns = jc->chk.pv_period_ns;
		if (jc->chk.accel_limit > 0 && jc->chk.pv_period_ns == 0)
			cdd_config_warn(c, "%s.accel_limit: off: it needs the rate of message %s (buses[].messages), "
					"which no bus gives", path, jc->pos.message);
		warn_age(c, path, age);
	}
	return 0;
}

static int parse_matrix6(cdd_yaml *y, yaml_node_t *n, const char *path, double out[6][6])
{
	int len = cdd_yaml_seq_len(n);
	if (len == 36)
		return cdd_yaml_doubles(y, n, path, 36, &out[0][0], NULL);
	if (len != 6)
		return cdd_yaml_error(y, n, path, "expected a 6x6 matrix (6 rows of 6 numbers, or 36 numbers), got %s",
				      len < 0 ? "no list" : "a list of another length");
	for (int r = 0; r < 6; r++) {
		char p[160];
		snprintf(p, sizeof p, "%s[%d]", path, r);
		if (cdd_yaml_doubles(y, cdd_yaml_seq_item(y, n, r), p, 6, out[r], NULL))
			return -EINVAL;
	}
	return 0;
}

static int parse_fts(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "gauges", "counters", "calibration", "zero",
		"bias", "max_age_us", "status", "fault_bits", "saturation", "saturation_margin", "stuck_ms",
		"id_fault_bits", "gauge_limit", NULL };
	int len = cdd_yaml_seq_len(n);
	if (len < 0 || len > CD_MAX_SENSORS)
		return cdd_yaml_error(y, n, "devices.ft", "expected a list of 0..%d F/T sensors, got %s",
				      CD_MAX_SENSORS, len < 0 ? "no list" : "too many");
	c->nft = len;
	for (int i = 0; i < len; i++) {
		yaml_node_t *f = cdd_yaml_seq_item(y, n, i);
		cd_ft_config *fc = &c->ft[i];
		char path[64], p[128];
		snprintf(path, sizeof path, "devices.ft[%d]", i);
		if (cdd_yaml_check_keys(y, f, path, keys))
			return -EINVAL;
		c->ft_line[i] = cdd_yaml_line(f);
		if (name_into(y, f, path, fc->name, sizeof fc->name))
			return -EINVAL;
		int64_t age;
		if (max_age(y, f, path, &age))
			return -EINVAL;
		snprintf(p, sizeof p, "%s.gauges", path);
		yaml_node_t *v = cdd_yaml_get(y, f, "gauges");
		if (cdd_yaml_seq_len(v) != 6)
			return cdd_yaml_error(y, v ? v : f, p, "expected a list of 6 MESSAGE.SIGNAL gauge channels, got %s",
					      v ? "another length" : "nothing");
		for (int k = 0; k < 6; k++) {
			char pk[160];
			snprintf(pk, sizeof pk, "%s[%d]", p, k);
			if (sigref(y, cdd_yaml_seq_item(y, v, k), pk, age, &fc->gauge[k]))
				return -EINVAL;
		}
		if ((v = cdd_yaml_get(y, f, "counters"))) {
			snprintf(p, sizeof p, "%s.counters", path);
			int m = cdd_yaml_seq_len(v);
			if (m < 1 || m > CD_FT_MAX_PARTS)
				return cdd_yaml_error(y, v, p, "expected a list of 1..%d MESSAGE.SIGNAL counters, got %s",
						      CD_FT_MAX_PARTS, m < 0 ? "no list" : "another length");
			for (int k = 0; k < m; k++) {
				char pk[160];
				snprintf(pk, sizeof pk, "%s[%d]", p, k);
				if (sigref(y, cdd_yaml_seq_item(y, v, k), pk, age, &fc->seq[k]))
					return -EINVAL;
			}
		}
		snprintf(p, sizeof p, "%s.calibration", path);
		if (!(v = cdd_yaml_get(y, f, "calibration")))
			return cdd_yaml_error(y, f, p, "expected a 6x6 calibration matrix, got nothing");
		if (parse_matrix6(y, v, p, fc->calib))
			return -EINVAL;
		if ((v = cdd_yaml_get(y, f, "zero"))) {
			snprintf(p, sizeof p, "%s.zero", path);
			if (cdd_yaml_doubles(y, v, p, 6, fc->zero, NULL))
				return -EINVAL;
		}
		if ((v = cdd_yaml_get(y, f, "bias"))) {
			snprintf(p, sizeof p, "%s.bias", path);
			if (cdd_yaml_doubles(y, v, p, 6, fc->bias, NULL))
				return -EINVAL;
			c->ft_bias_given[i] = true;
		}
		/* Numbers no sensor has: a typo, not a calibration. */
		for (int r = 0; r < 6; r++)
			for (int k = 0; k < 6; k++)
				if (fabs(fc->calib[r][k]) > 1e6) {
					snprintf(p, sizeof p, "%s.calibration[%d][%d]", path, r, k);
					return cdd_yaml_error(y, cdd_yaml_get(y, f, "calibration"), p,
							      "expected a magnitude up to 1e6 (N or N m per count), got %g",
							      fc->calib[r][k]);
				}
		for (int k = 0; k < 6; k++)
			if (fabs(fc->zero[k]) > 1e9 || fabs(fc->bias[k]) > 1e6) {
				snprintf(p, sizeof p, "%s.%s[%d]", path, fabs(fc->zero[k]) > 1e9 ? "zero" : "bias", k);
				return cdd_yaml_error(y, f, p, "expected a magnitude up to %s, got %g",
						      fabs(fc->zero[k]) > 1e9 ? "1e9 counts" : "1e6 (N, N m)",
						      fabs(fc->zero[k]) > 1e9 ? fc->zero[k] : fc->bias[k]);
			}
		if (parse_checks(y, f, path, CD_DEV_FT, age, c, &fc->chk))
			return -EINVAL;
		/* Gauges in several messages: the parts of a sample arrive within
		 * the sender's period. */
		fc->window_ns = msg_period_ns(c, fc->gauge[0].message);
		warn_age(c, path, age);
	}
	return 0;
}

static int parse_torques(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "torque", "counter", "scale", "bias",
		"max_age_us", "status", "fault_bits", "saturation", "saturation_margin", "id_fault_bits", NULL };
	int len = cdd_yaml_seq_len(n);
	if (len < 0 || len > CD_MAX_SENSORS)
		return cdd_yaml_error(y, n, "devices.torque", "expected a list of 0..%d torque sensors, got %s",
				      CD_MAX_SENSORS, len < 0 ? "no list" : "too many");
	c->ntorque = len;
	for (int i = 0; i < len; i++) {
		yaml_node_t *t = cdd_yaml_seq_item(y, n, i);
		cd_torque_config *tc = &c->torque[i];
		char path[64], p[128];
		snprintf(path, sizeof path, "devices.torque[%d]", i);
		if (cdd_yaml_check_keys(y, t, path, keys))
			return -EINVAL;
		c->torque_line[i] = cdd_yaml_line(t);
		if (name_into(y, t, path, tc->name, sizeof tc->name))
			return -EINVAL;
		int64_t age;
		if (max_age(y, t, path, &age))
			return -EINVAL;
		snprintf(p, sizeof p, "%s.torque", path);
		yaml_node_t *v = cdd_yaml_get(y, t, "torque");
		if (!v)
			return cdd_yaml_error(y, t, p, "expected MESSAGE.SIGNAL, got nothing");
		if (sigref(y, v, p, age, &tc->tau))
			return -EINVAL;
		if ((v = cdd_yaml_get(y, t, "counter"))) {
			snprintf(p, sizeof p, "%s.counter", path);
			if (sigref(y, v, p, age, &tc->seq))
				return -EINVAL;
		}
		tc->scale = 1;
		if ((v = cdd_yaml_get(y, t, "scale"))) {
			snprintf(p, sizeof p, "%s.scale", path);
			if (cdd_yaml_double(y, v, p, -1e6, 1e6, &tc->scale))
				return -EINVAL;
			if (tc->scale == 0)
				return cdd_yaml_error(y, v, p, "expected a non-zero scale, got 0");
		}
		if ((v = cdd_yaml_get(y, t, "bias"))) {
			snprintf(p, sizeof p, "%s.bias", path);
			if (cdd_yaml_double(y, v, p, -1e6, 1e6, &tc->bias))
				return -EINVAL;
		}
		if (parse_checks(y, t, path, CD_DEV_TORQUE, age, c, &tc->chk))
			return -EINVAL;
		warn_age(c, path, age);
	}
	return 0;
}

static int parse_devices(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "joints", "ft", "torque", NULL };
	if (cdd_yaml_check_keys(y, n, "devices", keys))
		return -EINVAL;
	yaml_node_t *v = cdd_yaml_get(y, n, "joints");
	if (!v)
		return cdd_yaml_error(y, n, "devices.joints", "expected the joint modules, got nothing");
	if (parse_joints(y, v, c))
		return -EINVAL;
	if ((v = cdd_yaml_get(y, n, "ft")) && parse_fts(y, v, c))
		return -EINVAL;
	if ((v = cdd_yaml_get(y, n, "torque")) && parse_torques(y, v, c))
		return -EINVAL;
	/* Device names are how the model's joints and sensors find their data. */
	const char *names[CD_MAX_JOINTS + CD_MAX_SENSORS + CD_MAX_SENSORS];
	int nn = 0;
	for (int i = 0; i < c->njoints; i++)
		names[nn++] = c->joint[i].name;
	for (int i = 0; i < c->nft; i++)
		names[nn++] = c->ft[i].name;
	for (int i = 0; i < c->ntorque; i++)
		names[nn++] = c->torque[i].name;
	for (int i = 0; i < nn; i++)
		for (int k = 0; k < i; k++)
			if (!strcmp(names[i], names[k]))
				return cdd_yaml_error(y, n, "devices", "expected unique device names, got '%s' twice",
						      names[i]);
	return 0;
}

static int opt_double(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key,
		      double lo, double hi, double *out)
{
	yaml_node_t *v = cdd_yaml_get(y, sec, key);
	if (!v)
		return 0;
	char p[128];
	snprintf(p, sizeof p, "%s.%s", sname, key);
	return cdd_yaml_double(y, v, p, lo, hi, out);
}

static int opt_int(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key,
		   long long lo, long long hi, int *out)
{
	yaml_node_t *v = cdd_yaml_get(y, sec, key);
	if (!v)
		return 0;
	char p[128];
	long long x;
	snprintf(p, sizeof p, "%s.%s", sname, key);
	if (cdd_yaml_int(y, v, p, lo, hi, &x))
		return -EINVAL;
	*out = (int)x;
	return 0;
}

static int opt_bool(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key, bool *out)
{
	yaml_node_t *v = cdd_yaml_get(y, sec, key);
	if (!v)
		return 0;
	char p[128];
	snprintf(p, sizeof p, "%s.%s", sname, key);
	return cdd_yaml_bool(y, v, p, out);
}

static int opt_str(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key,
		   char *out, size_t cap)
{
	yaml_node_t *v = cdd_yaml_get(y, sec, key);
	if (!v)
		return 0;
	char p[128];
	snprintf(p, sizeof p, "%s.%s", sname, key);
	return cdd_yaml_str(y, v, p, out, cap);
}

static int parse_rt(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "priority", "cpu", "require", "lock_memory",
		"prefault_stack_kb", "ring_capacity", "max_frames_per_tick", "timebase", NULL };
	static const char *const bases[] = { "loop", "samples", "counters", NULL };
	if (cdd_yaml_check_keys(y, n, "rt", keys))
		return -EINVAL;
	yaml_node_t *tb = cdd_yaml_get(y, n, "timebase");
	if (tb) {
		int b;
		if (cdd_yaml_enum(y, tb, "rt.timebase", bases, &b))
			return -EINVAL;
		c->rt.step_on_samples = b >= 1;
		c->rt.step_on_counters = b == 2;
		c->rt.timebase_line = (int)tb->start_mark.line + 1;
	}
	if (opt_int(y, n, "rt", "priority", 0, 99, &c->rt.priority) ||
	    opt_int(y, n, "rt", "cpu", -1, 1023, &c->rt.cpu) ||
	    opt_bool(y, n, "rt", "require", &c->rt.require) ||
	    opt_bool(y, n, "rt", "lock_memory", &c->rt.lock_memory) ||
	    /* The loop's thread gets a stack of prefault_stack_kb + 256 KiB. */
	    opt_int(y, n, "rt", "prefault_stack_kb", 0, 8192, &c->rt.prefault_stack_kb) ||
	    /* One record is about 6 KiB: 65536 of them are 400 MiB, locked. */
	    opt_int(y, n, "rt", "ring_capacity", 2, 1 << 16, &c->rt.ring_capacity) ||
	    opt_int(y, n, "rt", "max_frames_per_tick", 1, 4096, &c->rt.max_frames_per_tick))
		return -EINVAL;
	if (c->rt.priority == 0 && c->rt.require)
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "require"), "rt.require",
				      "expected false with rt.priority: 0 (no real-time scheduling), got true");
	int rc = c->rt.ring_capacity;
	if (rc & (rc - 1))
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "ring_capacity"), "rt.ring_capacity",
				      "expected a power of two, got %d", rc);
	if (rc > 16384)
		cdd_config_warn(c, "rt.ring_capacity: %d records is over 100 MiB of locked memory", rc);
	if (c->rt.priority == 0)
		cdd_config_warn(c, "rt.priority: 0: the loop runs without real-time scheduling");
	return 0;
}

/* udpm://GROUP:PORT?opt=v&...: the group must be multicast, and unless
 * lcm.network is true the traffic must stay on this host (ttl=0). */
static int check_url(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	yaml_node_t *un = cdd_yaml_get(y, n, "url");
	c->lcm.udpm = false;
	if (strncmp(c->lcm.url, "udpm://", 7))
		return 0;
	char buf[CDD_URL_MAX];
	snprintf(buf, sizeof buf, "%s", c->lcm.url + 7);
	char *q = strchr(buf, '?');
	if (q)
		*q++ = 0;
	char *colon = strchr(buf, ':');
	int port = 7667;
	if (colon) {
		*colon = 0;
		char *end;
		long pv = strtol(colon + 1, &end, 10);
		if (*end || pv < 1 || pv > 65535)
			return cdd_yaml_error(y, un, "lcm.url", "expected a port 1..65535, got '%s'", colon + 1);
		port = (int)pv;
	}
	struct in_addr a;
	if (inet_pton(AF_INET, buf, &a) != 1 || (ntohl(a.s_addr) >> 28) != 0xE)
		return cdd_yaml_error(y, un, "lcm.url", "expected a multicast group 224.0.0.0..239.255.255.255, got '%s'", buf);
	int ttl = 0;
	for (char *opt = q ? strtok(q, "&") : NULL; opt; opt = strtok(NULL, "&")) {
		if (!strncmp(opt, "ttl=", 4)) {
			char *end;
			long t = strtol(opt + 4, &end, 10);
			if (*end || t < 0 || t > 255)
				return cdd_yaml_error(y, un, "lcm.url", "expected ttl=0..255, got '%s'", opt);
			ttl = (int)t;
		} else if (strncmp(opt, "recv_buf_size=", 14) && strncmp(opt, "transmit_only=", 14)) {
			return cdd_yaml_error(y, un, "lcm.url", "expected options ttl, recv_buf_size, transmit_only, got '%s'", opt);
		}
	}
	/* No ttl option: LCM's default, 0. */
	if (ttl > 0 && !c->lcm.network)
		return cdd_yaml_error(y, un, "lcm.url",
				      "expected ttl=0 (this host only), got ttl=%d; set lcm.network: true to open the group to the network deliberately",
				      ttl);
	if (c->lcm.network && ttl > 16)
		return cdd_yaml_error(y, un, "lcm.url", "expected ttl 0..16 with lcm.network, got %d", ttl);
	if (c->lcm.network)
		cdd_config_warn(c, "lcm.network: true: the group (%s:%d, ttl=%d) is reachable from other hosts; "
				"commands still need their key", buf, port, ttl);
	if (ttl > 1)
		cdd_config_warn(c, "lcm.url: ttl=%d: datagrams cross %d routers", ttl, ttl - 1);
	c->lcm.udpm = true;
	inet_ntop(AF_INET, &a, c->lcm.group, sizeof c->lcm.group);
	c->lcm.port = port;
	c->lcm.ttl = ttl;
	return 0;
}

/* A file named in the configuration: absolute, or relative to its directory. */
static int config_path(cdd_yaml *y, yaml_node_t *n, const cdd_config *c, const char *key, const char *path,
		       const char *raw, char *out, size_t outlen)
{
	if (!raw[0])
		return 0;
	if ((raw[0] == '/' ? snprintf(out, outlen, "%s", raw) : snprintf(out, outlen, "%s/%s", c->dir, raw)) >=
	    (int)outlen)
		return cdd_yaml_error(y, cdd_yaml_get(y, n, key), path, "expected a shorter path, got %zu characters",
				      strlen(raw));
	return 0;
}

static int parse_lcm(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "url", "channels", "residual_decimation", "status_hz",
		"contacts_hz", "network", "sign_key", "public_key", NULL };
	char sk[PATH_MAX] = "", pk[PATH_MAX] = "";
	static const char *const ckeys[] = { "residual", "contacts", "status", "command", "ack", "events", NULL };
	if (cdd_yaml_check_keys(y, n, "lcm", keys))
		return -EINVAL;
	if (opt_str(y, n, "lcm", "url", c->lcm.url, sizeof c->lcm.url) ||
	    opt_int(y, n, "lcm", "residual_decimation", 1, 1000000, &c->lcm.residual_decimation) ||
	    opt_double(y, n, "lcm", "status_hz", 0.1, 1000, &c->lcm.status_hz) ||
	    opt_double(y, n, "lcm", "contacts_hz", 10, 10000, &c->lcm.contacts_hz) ||
	    opt_bool(y, n, "lcm", "network", &c->lcm.network) ||
	    opt_str(y, n, "lcm", "sign_key", sk, sizeof sk) || opt_str(y, n, "lcm", "public_key", pk, sizeof pk) ||
	    config_path(y, n, c, "sign_key", "lcm.sign_key", sk, c->lcm.sign_key, sizeof c->lcm.sign_key) ||
	    config_path(y, n, c, "public_key", "lcm.public_key", pk, c->lcm.public_key, sizeof c->lcm.public_key))
		return -EINVAL;
	if (c->lcm.public_key[0] && !c->lcm.sign_key[0])
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "public_key"), "lcm.public_key",
				      "expected lcm.sign_key beside it (the key the outputs are signed with), got none");
	if (strncmp(c->lcm.url, "udpm://", 7) && strncmp(c->lcm.url, "memq://", 7) &&
	    strncmp(c->lcm.url, "file://", 7))
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "url"), "lcm.url",
				      "expected an LCM provider URL (udpm://, memq://, file://), got '%s'",
				      c->lcm.url);
	if (check_url(y, n, c))
		return -EINVAL;
	if (c->lcm.contacts_hz < 50)
		cdd_config_warn(c, "lcm.contacts_hz: %g: a supervisor learns of a dead daemon only after several %g ms periods",
				c->lcm.contacts_hz, 1000 / c->lcm.contacts_hz);
	yaml_node_t *ch = cdd_yaml_get(y, n, "channels");
	if (ch) {
		if (cdd_yaml_check_keys(y, ch, "lcm.channels", ckeys))
			return -EINVAL;
		char *dst[] = { c->lcm.ch_residual, c->lcm.ch_contacts, c->lcm.ch_status,
				c->lcm.ch_command, c->lcm.ch_ack, c->lcm.ch_events };
		for (int i = 0; i < 6; i++)
			if (opt_str(y, ch, "lcm.channels", ckeys[i], dst[i], CDD_CHANNEL_MAX))
				return -EINVAL;
		for (int i = 0; i < 6; i++)
			for (int k = 0; k < i; k++)
				if (!strcmp(dst[i], dst[k]))
					return cdd_yaml_error(y, ch, "lcm.channels",
							      "expected distinct channel names, got '%s' for %s and %s",
							      dst[i], ckeys[k], ckeys[i]);
	}
	return 0;
}

static int parse_health(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "recover_ms", "sensor_settle_ms", "init_grace_ms",
		"init_timeout_ms", "cross_check", NULL };
	if (cdd_yaml_check_keys(y, n, "health", keys))
		return -EINVAL;
	if (opt_double(y, n, "health", "recover_ms", 0, 60000, &c->health.recover_ms) ||
	    opt_double(y, n, "health", "sensor_settle_ms", 0, 60000, &c->health.sensor_settle_ms) ||
	    opt_double(y, n, "health", "init_grace_ms", 0, 600000, &c->health.init_grace_ms) ||
	    opt_double(y, n, "health", "init_timeout_ms", 1, 600000, &c->health.init_timeout_ms) ||
	    opt_bool(y, n, "health", "cross_check", &c->health.cross_check))
		return -EINVAL;
	if (!c->health.cross_check)
		cdd_config_warn(c, "health.cross_check: false: a sensor reading its parent does not see "
				"would be taken for a contact");
	if (c->health.sensor_settle_ms > 1000)
		cdd_config_warn(c, "health.sensor_settle_ms: %g ms before a sensor that came back is used", c->health.sensor_settle_ms);
	return 0;
}

/* A [min, max] pair of numbers within [lo, hi]. */
static int opt_range(cdd_yaml *y, yaml_node_t *sec, const char *sname, const char *key, double lo,
		     double hi, double *mn, double *mx)
{
	yaml_node_t *v = cdd_yaml_get(y, sec, key);
	if (!v)
		return 0;
	char p[128];
	double r[2];
	snprintf(p, sizeof p, "%s.%s", sname, key);
	if (cdd_yaml_doubles(y, v, p, 2, r, NULL))
		return -EINVAL;
	if (!(r[0] >= lo && r[1] <= hi && r[0] < r[1]))
		return cdd_yaml_error(y, v, p, "expected [min, max] with %g <= min < max <= %g, got [%g, %g]", lo, hi,
				      r[0], r[1]);
	*mn = r[0];
	*mx = r[1];
	return 0;
}

static int parse_commands(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "enabled", "key_file", "max_skew_ms", "rate_hz", "burst",
		"reset_min_interval_ms", "force_on", "moment_on", "tare_max_qd", "tare_ms",
		"tare_max_joint_residual", "tare_max_change", "payload_max_qd", "identify_ms", NULL };
	if (cdd_yaml_check_keys(y, n, "commands", keys))
		return -EINVAL;
	char key[PATH_MAX] = "";
	if (opt_bool(y, n, "commands", "enabled", &c->commands.enabled) ||
	    opt_str(y, n, "commands", "key_file", key, sizeof key) ||
	    opt_double(y, n, "commands", "max_skew_ms", 10, 60000, &c->commands.max_skew_ms) ||
	    opt_double(y, n, "commands", "rate_hz", 0.01, 100, &c->commands.rate_hz) ||
	    opt_double(y, n, "commands", "burst", 1, 100, &c->commands.burst) ||
	    opt_double(y, n, "commands", "reset_min_interval_ms", 100, 600000,
		       &c->commands.reset_min_interval_ms) ||
	    opt_range(y, n, "commands", "force_on", 0.1, CDD_CEILING_FORCE_N, &c->commands.force_on_min,
		      &c->commands.force_on_max) ||
	    opt_range(y, n, "commands", "moment_on", 0.01, CDD_CEILING_MOMENT_NM, &c->commands.moment_on_min,
		      &c->commands.moment_on_max) ||
	    /* Tares at rest: beyond 0.1 rad/s the inertial load is a bias too. */
	    opt_double(y, n, "commands", "tare_max_qd", 0, 0.1, &c->commands.tare_max_qd) ||
	    opt_double(y, n, "commands", "tare_ms", 1, 10000, &c->commands.tare_ms) ||
	    opt_double(y, n, "commands", "tare_max_joint_residual", 0, 50,
		       &c->commands.tare_max_joint_residual) ||
	    /* A grasp or a release happens with the arm still: a payload change
	     * while it moves is a cell controller out of step with its gripper. */
	    opt_double(y, n, "commands", "payload_max_qd", 0, 0.5, &c->commands.payload_max_qd) ||
	    opt_double(y, n, "commands", "identify_ms", 1, 10000, &c->commands.identify_ms))
		return -EINVAL;
	yaml_node_t *v = cdd_yaml_get(y, n, "tare_max_change");
	if (v) {
		double r[2];
		if (cdd_yaml_doubles(y, v, "commands.tare_max_change", 2, r, NULL))
			return -EINVAL;
		if (!(r[0] > 0 && r[0] <= 50 && r[1] > 0 && r[1] <= 10))
			return cdd_yaml_error(y, v, "commands.tare_max_change",
					      "expected [N, N m] with 0 < N <= 50 and 0 < N m <= 10, got [%g, %g]", r[0], r[1]);
		c->commands.tare_max_change_n = r[0];
		c->commands.tare_max_change_nm = r[1];
	}
	if (key[0]) {
		if (key[0] == '/')
			snprintf(c->commands.key_file, sizeof c->commands.key_file, "%s", key);
		else if (snprintf(c->commands.key_file, sizeof c->commands.key_file, "%s/%s", c->dir, key) >=
			 (int)sizeof c->commands.key_file)
			return cdd_yaml_error(y, cdd_yaml_get(y, n, "key_file"), "commands.key_file",
					      "expected a shorter path, got %zu characters", strlen(key));
	}
	if (c->commands.enabled && !c->commands.key_file[0])
		return cdd_yaml_error(y, n, "commands.key_file",
				      "expected the HMAC key file with commands.enabled: true (docs/lcm.md, \"Signing a command\"), got nothing");
	if (c->commands.tare_max_qd > 0.05)
		cdd_config_warn(c, "commands.tare_max_qd: %g rad/s counts as at rest for a tare", c->commands.tare_max_qd);
	if (c->commands.enabled && c->lcm.network)
		cdd_config_warn(c, "commands.enabled with lcm.network: commands from other hosts are accepted when signed");
	return 0;
}

static int parse_ft_bias(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "mode", "duration_ms", "max_qd", NULL };
	static const char *const modes[] = { "config", "auto", "none", NULL };
	if (cdd_yaml_check_keys(y, n, "ft_bias", keys))
		return -EINVAL;
	yaml_node_t *v = cdd_yaml_get(y, n, "mode");
	if (!v)
		return cdd_yaml_error(y, n, "ft_bias.mode", "expected config | auto | none, got nothing");
	int m;
	if (cdd_yaml_enum(y, v, "ft_bias.mode", modes, &m))
		return -EINVAL;
	c->ft_bias.mode = (cdd_bias_mode)m;
	if (opt_double(y, n, "ft_bias", "duration_ms", 1, 60000, &c->ft_bias.duration_ms) ||
	    opt_double(y, n, "ft_bias", "max_qd", 0, 0.1, &c->ft_bias.max_qd))
		return -EINVAL;
	if (c->ft_bias.max_qd > 0.05)
		cdd_config_warn(c, "ft_bias.max_qd: %g rad/s counts as at rest for the auto bias", c->ft_bias.max_qd);
	return 0;
}

static bool device_named(const cdd_config *c, const char *name)
{
	for (int i = 0; i < c->njoints; i++)
		if (!strcmp(c->joint[i].name, name))
			return true;
	for (int i = 0; i < c->nft; i++)
		if (!strcmp(c->ft[i].name, name))
			return true;
	for (int i = 0; i < c->ntorque; i++)
		if (!strcmp(c->torque[i].name, name))
			return true;
	return false;
}

/* Frames sent for a device and CANopen nodes name configured devices; a
 * packet's window is its first part's period. */
static int check_device_refs(cdd_yaml *y, yaml_node_t *root, cdd_config *c)
{
	yaml_node_t *buses = cdd_yaml_get(y, root, "buses");
	for (int b = 0; b < c->nbuses; b++) {
		cdd_bus_cfg *bc = &c->bus[b];
		yaml_node_t *bn = cdd_yaml_seq_item(y, buses, b);
		char p[128];
		for (int k = 0; k < bc->canopen.nnodes; k++)
			if (!device_named(c, bc->canopen.node[k].device)) {
				snprintf(p, sizeof p, "buses[%d].canopen.nodes[%d].device", b, k);
				return cdd_yaml_error(y, bn, p, "expected a device of devices:, got '%s'",
						      bc->canopen.node[k].device);
			}
		for (int k = 0; k < bc->ntx; k++)
			if (bc->tx[k].device[0] && !device_named(c, bc->tx[k].device)) {
				snprintf(p, sizeof p, "buses[%d].transmit[%d].device", b, k);
				return cdd_yaml_error(y, bn, p, "expected a device of devices:, got '%s'", bc->tx[k].device);
			}
		for (int k = 0; k < bc->npackets; k++) {
			cd_packet_cfg *pk = &bc->packet[k].p;
			pk->window_ns = msg_period_ns(c, pk->part[0]);
			if (pk->window_ns == 0) {
				snprintf(p, sizeof p, "buses[%d].packets[%d].parts[0]", b, k);
				return cdd_yaml_error(y, bn, p, "expected a message of buses[%d].messages (its rate is the packet's), got '%s'",
						      b, pk->part[0]);
			}
		}
	}
	return 0;
}

int cdd_config_load(const char *path, cdd_config *c, char *err, size_t errlen)
{
	static const char *const top[] = { "model", "observer", "contact", "payloads", "dbc", "buses",
		"devices", "rt", "lcm", "health", "commands", "ft_bias", NULL };
	cdd_yaml y;
	cdd_config_defaults(c);
	int rc = cdd_yaml_load(&y, path, err, errlen);
	if (rc)
		goto out;
	snprintf(c->path, sizeof c->path, "%s", path);
	{
		char tmp[PATH_MAX];
		snprintf(tmp, sizeof tmp, "%s", path);
		snprintf(c->dir, sizeof c->dir, "%s", dirname(tmp));
	}
	yaml_node_t *root = cdd_yaml_root(&y), *v;
	rc = -EINVAL;
	if (cdd_yaml_check_keys(&y, root, "(top level)", top))
		goto out;
	v = cdd_yaml_get(&y, root, "dbc");
	if (!v) {
		cdd_yaml_error(&y, root, "dbc", "expected the DBC file describing the buses, got nothing");
		goto out;
	}
	/* One file, or a list: devices of several vendors, each DBC as published. */
	{
		int nd = v->type == YAML_SEQUENCE_NODE ? cdd_yaml_seq_len(v) : 1;
		if (nd < 1 || nd > CD_DBC_MAX_FILES) {
			cdd_yaml_error(&y, v, "dbc", "expected a DBC file or a list of 1..%d, got %d", CD_DBC_MAX_FILES, nd);
			goto out;
		}
		for (int k = 0; k < nd; k++) {
			yaml_node_t *e = v->type == YAML_SEQUENCE_NODE ? cdd_yaml_seq_item(&y, v, k) : v;
			char dbc[PATH_MAX], key[32];
			char *dst = c->dbc_paths[k];
			snprintf(key, sizeof key, v->type == YAML_SEQUENCE_NODE ? "dbc[%d]" : "dbc", k);
			if (cdd_yaml_str(&y, e, key, dbc, sizeof dbc))
				goto out;
			if (dbc[0] == '/')
				snprintf(dst, PATH_MAX, "%s", dbc);
			else if (snprintf(dst, PATH_MAX, "%s/%s", c->dir, dbc) >= PATH_MAX) {
				cdd_yaml_error(&y, e, key, "expected a shorter path, got %zu characters", strlen(dbc));
				goto out;
			}
			if (access(dst, R_OK) != 0) {
				cdd_yaml_error(&y, e, key, "expected a readable DBC file, got '%s' (%s)", dst, strerror(errno));
				goto out;
			}
		}
		c->ndbc = nd;
		snprintf(c->dbc_path, sizeof c->dbc_path, "%s", c->dbc_paths[0]);
	}
	v = cdd_yaml_get(&y, root, "buses");
	if (!v) {
		cdd_yaml_error(&y, root, "buses", "expected a list of CAN buses, got nothing");
		goto out;
	}
	if (parse_buses(&y, v, c))
		goto out;
	v = cdd_yaml_get(&y, root, "devices");
	if (!v) {
		cdd_yaml_error(&y, root, "devices", "expected the joint and sensor devices, got nothing");
		goto out;
	}
	if (parse_devices(&y, v, c))
		goto out;
	if ((v = cdd_yaml_get(&y, root, "rt")) && parse_rt(&y, v, c))
		goto out;
	if ((v = cdd_yaml_get(&y, root, "lcm")) && parse_lcm(&y, v, c))
		goto out;
	if ((v = cdd_yaml_get(&y, root, "health")) && parse_health(&y, v, c))
		goto out;
	if ((v = cdd_yaml_get(&y, root, "commands")) && parse_commands(&y, v, c))
		goto out;
	if ((v = cdd_yaml_get(&y, root, "ft_bias")) && parse_ft_bias(&y, v, c))
		goto out;
	if (check_device_refs(&y, root, c))
		goto out;
	if (c->ft_bias.mode == CDD_BIAS_CONFIG)
		for (int i = 0; i < c->nft; i++)
			if (!c->ft_bias_given[i]) {
				char p[64];
				snprintf(p, sizeof p, "devices.ft[%d].bias", i);
				cdd_yaml_error(&y, cdd_yaml_seq_item(&y, cdd_yaml_get(&y, cdd_yaml_get(&y, root, "devices"), "ft"), i),
					       p, "expected a bias (6 numbers) with ft_bias.mode: config, got nothing "
					       "(set ft_bias.mode: auto to measure it at rest, or none to run without)");
				goto out;
			}
	rc = 0;
out:
	cdd_yaml_free(&y);
	return rc;
}

int cdd_config_default_path(const char *argv0, const char *prefix, char *out, size_t len)
{
	const char *env = getenv("CONTACTD_CONFIG");
	if (env && *env) {
		snprintf(out, len, "%s", env);
		return access(out, R_OK) == 0 ? 0 : -ENOENT;
	}
	/* A build tree first (build/bin/contactd -> config/rig.yaml), unless this
	 * is the installed daemon (PREFIX/bin/contactd): an installed daemon
	 * never takes a file from wherever ../../config happens to be. */
	char exe[PATH_MAX], bin[PATH_MAX], real[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
	if (n <= 0 && argv0)
		n = (ssize_t)snprintf(exe, sizeof exe, "%s", argv0);
	if (n > 0) {
		exe[n] = 0;
		char *d = dirname(exe);
		snprintf(bin, sizeof bin, "%s/bin", prefix);
		bool installed = realpath(bin, real) && strcmp(real, d) == 0;
		snprintf(out, len, "%s/../../config/rig.yaml", d);
		if (!installed && access(out, R_OK) == 0)
			return 0;
	}
	snprintf(out, len, "/etc/contactd/contactd.yaml");
	if (access(out, R_OK) == 0)
		return 0;
	snprintf(out, len, "%s/share/contactd/rig.yaml", prefix);
	return access(out, R_OK) == 0 ? 0 : -ENOENT;
}
