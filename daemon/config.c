/* Daemon configuration parser: see config.h. */
#include "daemon/config.h"

#include <errno.h>
#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon/yconf.h"

#ifndef CONTACTD_PREFIX
#define CONTACTD_PREFIX "/usr/local"
#endif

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
	c->lcm.residual_decimation = 1;
	c->lcm.status_hz = 10;
	c->health.recover_ms = 1;
	c->health.sensor_settle_ms = 100;
	c->health.init_grace_ms = 100;
	c->health.init_timeout_ms = 2000;
	c->commands.enabled = false;
	c->commands.tare_max_qd = 0.01;
	c->commands.tare_ms = 100;
	c->commands.tare_max_joint_residual = 2.0;
	c->ft_bias.mode = CDD_BIAS_CONFIG;
	c->ft_bias.duration_ms = 200;
	c->ft_bias.max_qd = 0.01;
}

/* "MESSAGE.SIGNAL" into a cd_sig_cfg. */
static int sigref(cdd_yaml *y, yaml_node_t *n, const char *path, int64_t max_age,
		  cd_sig_cfg *out)
{
	char buf[2 * CD_NAME_MAX];
	if (cdd_yaml_str(y, n, path, buf, sizeof buf))
		return -EINVAL;
	char *dot = strchr(buf, '.');
	if (!dot || dot == buf || !dot[1] || strchr(dot + 1, '.') ||
	    (size_t)(dot - buf) >= CD_NAME_MAX || strlen(dot + 1) >= CD_NAME_MAX)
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
	if (cdd_yaml_double(y, n, p, 1, 10e6, &us))
		return -EINVAL;
	*out = (int64_t)llround(us * 1000.0);
	return 0;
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

static int parse_buses(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "iface", "fd", "bitrate", "data_bitrate",
		"rate_hz", "messages", "force_load", NULL };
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
				if (cdd_yaml_str(y, cdd_yaml_seq_item(y, v, k), pk, bc->msg[k].name, CD_NAME_MAX))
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
				if (cdd_yaml_str(y, k, pk, bc->msg[m].name, CD_NAME_MAX) ||
				    cdd_yaml_double(y, val, pk, 0.001, 100000, &bc->msg[m].rate_hz))
					return -EINVAL;
				bc->msg[m].line = cdd_yaml_line(k);
			}
			bc->nmsgs = m;
		} else {
			return cdd_yaml_error(y, v, p, "expected a list of message names or a mapping NAME: rate_hz, got '%s'",
					      cdd_yaml_text(v));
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

static int parse_joints(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "position", "velocity", "torque", "counter",
		"max_age_us", NULL };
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
		"bias", "max_age_us", NULL };
	int len = cdd_yaml_seq_len(n);
	if (len < 0 || len > CD_MAX_FT)
		return cdd_yaml_error(y, n, "devices.ft", "expected a list of 0..%d F/T sensors, got %s",
				      CD_MAX_FT, len < 0 ? "no list" : "too many");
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
	}
	return 0;
}

static int parse_torques(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "name", "torque", "counter", "scale", "bias",
		"max_age_us", NULL };
	int len = cdd_yaml_seq_len(n);
	if (len < 0 || len > CD_MAX_TORQUE)
		return cdd_yaml_error(y, n, "devices.torque", "expected a list of 0..%d torque sensors, got %s",
				      CD_MAX_TORQUE, len < 0 ? "no list" : "too many");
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
	const char *names[CD_MAX_JOINTS + CD_MAX_FT + CD_MAX_TORQUE];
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
		"prefault_stack_kb", "ring_capacity", "max_frames_per_tick", NULL };
	if (cdd_yaml_check_keys(y, n, "rt", keys))
		return -EINVAL;
	if (opt_int(y, n, "rt", "priority", 0, 99, &c->rt.priority) ||
	    opt_int(y, n, "rt", "cpu", -1, 1023, &c->rt.cpu) ||
	    opt_bool(y, n, "rt", "require", &c->rt.require) ||
	    opt_bool(y, n, "rt", "lock_memory", &c->rt.lock_memory) ||
	    opt_int(y, n, "rt", "prefault_stack_kb", 0, 65536, &c->rt.prefault_stack_kb) ||
	    opt_int(y, n, "rt", "ring_capacity", 2, 1 << 20, &c->rt.ring_capacity) ||
	    opt_int(y, n, "rt", "max_frames_per_tick", 1, 4096, &c->rt.max_frames_per_tick))
		return -EINVAL;
	if (c->rt.priority == 0 && c->rt.require)
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "require"), "rt.require",
				      "expected false with rt.priority: 0 (no real-time scheduling), got true");
	int rc = c->rt.ring_capacity;
	if (rc & (rc - 1))
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "ring_capacity"), "rt.ring_capacity",
				      "expected a power of two, got %d", rc);
	return 0;
}

static int parse_lcm(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "url", "channels", "residual_decimation", "status_hz", NULL };
	static const char *const ckeys[] = { "residual", "contacts", "status", "command", "ack", NULL };
	if (cdd_yaml_check_keys(y, n, "lcm", keys))
		return -EINVAL;
	if (opt_str(y, n, "lcm", "url", c->lcm.url, sizeof c->lcm.url) ||
	    opt_int(y, n, "lcm", "residual_decimation", 1, 1000000, &c->lcm.residual_decimation) ||
	    opt_double(y, n, "lcm", "status_hz", 0.1, 1000, &c->lcm.status_hz))
		return -EINVAL;
	if (strncmp(c->lcm.url, "udpm://", 7) && strncmp(c->lcm.url, "memq://", 7) &&
	    strncmp(c->lcm.url, "file://", 7))
		return cdd_yaml_error(y, cdd_yaml_get(y, n, "url"), "lcm.url",
				      "expected an LCM provider URL (udpm://, memq://, file://), got '%s'",
				      c->lcm.url);
	yaml_node_t *ch = cdd_yaml_get(y, n, "channels");
	if (ch) {
		if (cdd_yaml_check_keys(y, ch, "lcm.channels", ckeys))
			return -EINVAL;
		char *dst[] = { c->lcm.ch_residual, c->lcm.ch_contacts, c->lcm.ch_status,
				c->lcm.ch_command, c->lcm.ch_ack };
		for (int i = 0; i < 5; i++)
			if (opt_str(y, ch, "lcm.channels", ckeys[i], dst[i], CDD_CHANNEL_MAX))
				return -EINVAL;
		for (int i = 0; i < 5; i++)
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
		"init_timeout_ms", NULL };
	if (cdd_yaml_check_keys(y, n, "health", keys))
		return -EINVAL;
	if (opt_double(y, n, "health", "recover_ms", 0, 60000, &c->health.recover_ms) ||
	    opt_double(y, n, "health", "sensor_settle_ms", 0, 60000, &c->health.sensor_settle_ms) ||
	    opt_double(y, n, "health", "init_grace_ms", 0, 600000, &c->health.init_grace_ms) ||
	    opt_double(y, n, "health", "init_timeout_ms", 1, 600000, &c->health.init_timeout_ms))
		return -EINVAL;
	return 0;
}

static int parse_commands(cdd_yaml *y, yaml_node_t *n, cdd_config *c)
{
	static const char *const keys[] = { "enabled", "tare_max_qd", "tare_ms",
		"tare_max_joint_residual", NULL };
	if (cdd_yaml_check_keys(y, n, "commands", keys))
		return -EINVAL;
	if (opt_bool(y, n, "commands", "enabled", &c->commands.enabled) ||
	    opt_double(y, n, "commands", "tare_max_qd", 0, 10, &c->commands.tare_max_qd) ||
	    opt_double(y, n, "commands", "tare_ms", 1, 10000, &c->commands.tare_ms) ||
	    opt_double(y, n, "commands", "tare_max_joint_residual", 0, 1000,
		       &c->commands.tare_max_joint_residual))
		return -EINVAL;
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
	    opt_double(y, n, "ft_bias", "max_qd", 0, 10, &c->ft_bias.max_qd))
		return -EINVAL;
	return 0;
}

static void rpy_to_R(const double rpy[3], double R[9])
{
	double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]),
	       cy = cos(rpy[2]), sy = sin(rpy[2]);
	/* URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll). */
	R[0] = cy * cp; R[1] = cy * sp * sr - sy * cr; R[2] = cy * sp * cr + sy * sr;
	R[3] = sy * cp; R[4] = sy * sp * sr + cy * cr; R[5] = sy * sp * cr - cy * sr;
	R[6] = -sp;     R[7] = cp * sr;                R[8] = cp * cr;
}

/* A number, or pi / -pi / pi/N as the core's loader accepts them. */
static double angle_value(const char *s)
{
	double sign = 1;
	if (*s == '-' || *s == '+')
		sign = *s++ == '-' ? -1 : 1;
	if (!strncmp(s, "pi", 2)) {
		if (!s[2])
			return sign * M_PI;
		if (s[2] == '/')
			return sign * M_PI / strtod(s + 3, NULL);
	}
	return sign * strtod(s, NULL);
}

/* The core validates model.sensors; only the device convention is picked up here. */
static void read_sensor_conventions(cdd_yaml *y, yaml_node_t *root, cdd_config *c)
{
	yaml_node_t *sens = cdd_yaml_get(y, cdd_yaml_get(y, root, "model"), "sensors");
	int len = cdd_yaml_seq_len(sens);
	for (int i = 0; i < len && c->nsensor_conv < CD_MAX_SENSORS; i++) {
		yaml_node_t *s = cdd_yaml_seq_item(y, sens, i);
		const char *name = cdd_yaml_text(cdd_yaml_get(y, s, "name"));
		if (!name[0] || strlen(name) >= CD_NAME_MAX)
			continue;
		int k = c->nsensor_conv++;
		snprintf(c->sensor_conv[k].name, CD_NAME_MAX, "%s", name);
		const char *rep = cdd_yaml_text(cdd_yaml_get(y, s, "reports"));
		c->sensor_conv[k].sign = strcmp(rep, "sensor_on_tool") == 0 ? 1 : -1;
		double rpy[3] = { 0, 0, 0 };
		yaml_node_t *r = cdd_yaml_get(y, s, "rotation_rpy");
		if (cdd_yaml_seq_len(r) == 3)
			for (int a = 0; a < 3; a++)
				rpy[a] = angle_value(cdd_yaml_text(cdd_yaml_seq_item(y, r, a)));
		rpy_to_R(rpy, c->sensor_conv[k].R);
	}
}

int cdd_config_load(const char *path, cdd_config *c, char *err, size_t errlen)
{
	static const char *const top[] = { "model", "observer", "contact", "dbc", "buses",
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
	char dbc[PATH_MAX];
	if (cdd_yaml_str(&y, v, "dbc", dbc, sizeof dbc))
		goto out;
	if (dbc[0] == '/')
		snprintf(c->dbc_path, sizeof c->dbc_path, "%s", dbc);
	else if (snprintf(c->dbc_path, sizeof c->dbc_path, "%s/%s", c->dir, dbc) >= (int)sizeof c->dbc_path) {
		cdd_yaml_error(&y, v, "dbc", "expected a shorter path, got %zu characters", strlen(dbc));
		goto out;
	}
	if (access(c->dbc_path, R_OK) != 0) {
		cdd_yaml_error(&y, v, "dbc", "expected a readable DBC file, got '%s' (%s)", c->dbc_path,
			       strerror(errno));
		goto out;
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
	read_sensor_conventions(&y, root, c);
	rc = 0;
out:
	cdd_yaml_free(&y);
	return rc;
}

int cdd_config_default_path(const char *argv0, char *out, size_t len)
{
	const char *env = getenv("CONTACTD_CONFIG");
	if (env && *env) {
		snprintf(out, len, "%s", env);
		return access(out, R_OK) == 0 ? 0 : -ENOENT;
	}
	/* A build tree first (build/bin/contactd -> config/rig.yaml), then the
	 * machine's own configuration, then the installed reference rig. */
	char exe[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
	if (n <= 0 && argv0)
		n = (ssize_t)snprintf(exe, sizeof exe, "%s", argv0);
	if (n > 0) {
		exe[n] = 0;
		char *d = dirname(exe);
		snprintf(out, len, "%s/../../config/rig.yaml", d);
		if (access(out, R_OK) == 0)
			return 0;
	}
	snprintf(out, len, "/etc/contactd/contactd.yaml");
	if (access(out, R_OK) == 0)
		return 0;
	snprintf(out, len, "%s/share/contactd/rig.yaml", CONTACTD_PREFIX);
	return access(out, R_OK) == 0 ? 0 : -ENOENT;
}
