/* The transmit phase: see transmit.h. */
#include "daemon/transmit.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

static int txerr(char *err, size_t errlen, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int txerr(char *err, size_t errlen, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	if (err && errlen)
		vsnprintf(err, errlen, fmt, ap);
	va_end(ap);
	return -EINVAL;
}

static bool received(const cdd_config *cfg, const char *name)
{
	for (int b = 0; b < cfg->nbuses; b++)
		for (int m = 0; m < cfg->bus[b].nmsgs; m++)
			if (!strcmp(cfg->bus[b].msg[m].name, name))
				return true;
	return false;
}

int cdd_tx_check(const cdd_config *cfg, const cd_dbc *db, int bus, const cdd_tx_cfg *tx, char *err,
		 size_t errlen)
{
	char key[96];
	if (tx->origin == CDD_TXO_CONFIG)
		snprintf(key, sizeof key, "buses[%d].transmit '%s'", bus, tx->name);
	else
		snprintf(key, sizeof key, "buses[%d].canopen (%s)", bus, tx->name);
	const char *why = NULL;
	if (!tx->ext) {
		uint32_t fn = tx->id & 0x780, nid = tx->id & 0x7F;
		/* CiA 301: RPDO1..4 are 0x200/0x300/0x400/0x500 + node, SDO
		 * requests 0x600 + node: a drive's controlword, its targets. */
		if ((fn == 0x200 || fn == 0x300 || fn == 0x400 || fn == 0x500) && nid)
			why = "a CANopen RPDO, which a drive takes as process data (controlword, targets)";
		else if (fn == 0x600 && nid)
			why = "a CANopen SDO request, which can write any object of a drive, its controlword too";
		else if (tx->id == 0 && !(tx->len == 2 && !tx->rtr && tx->data[0] == 0x01))
			why = "an NMT command other than start remote node [0x01, node] (stop, reset, pre-operational "
			      "change a node under the motion controller's feet)";
	}
	const cd_dbc_message *m = why ? NULL : cd_dbc_find(db, tx->id, tx->ext);
	if (m) {
		bool rx = received(cfg, m->name);
		if (tx->rtr && !rx)
			why = "a remote request for a DBC message contactd does not receive";
		else if (!tx->rtr && !(rx && tx->len == 0))
			why = rx ? "the identifier of a message contactd receives, with data: other listeners would take "
				   "it for that device's data (a request carries no data)"
				 : "the identifier of a DBC message another node receives or sends: to an actuator that is "
				   "a command";
		if (why)
			return txerr(err, errlen, "%s:%d: key '%s': expected a frame that cannot command an actuator "
				     "(docs/safety.md), got id 0x%X = message '%s' of %s: %s",
				     cfg->path, tx->line, key, tx->id, m->name, db->source, why);
	}
	if (why)
		return txerr(err, errlen, "%s:%d: key '%s': expected a frame that cannot command an actuator "
			     "(docs/safety.md), got id 0x%X: %s", cfg->path, tx->line, key, tx->id, why);
	if (cfg->bus[bus].canopen.enabled && !cfg->bus[bus].canopen.master)
		return txerr(err, errlen, "%s:%d: key '%s': expected nothing sent on a passive CANopen bus, got a frame",
			     cfg->path, tx->line, key);
	return 0;
}

double cdd_tx_rate_hz(const cdd_tx_cfg *tx, double loop_rate_hz)
{
	if (tx->every_ticks)
		return loop_rate_hz / tx->every_ticks;
	if (tx->rate_hz > 0)
		return tx->rate_hz;
	if ((tx->on & CDD_TX_SILENCE) && tx->retry_ms > 0)
		return 1000.0 / tx->retry_ms;
	return 1.0;
}

int cdd_tx_init(cdd_tx *T, const cdd_config *cfg, const cd_dbc *db, const cd_devset *ds, double loop_rate_hz,
		char *err, size_t errlen)
{
	int rc;
	memset(T, 0, sizeof *T);
	T->rate_hz = loop_rate_hz;
	for (int b = 0; b < cfg->nbuses && b < CDD_MAX_BUSES; b++) {
		const cdd_bus_cfg *bc = &cfg->bus[b];
		T->sync_tx[b] = 0x800;
		for (int k = 0; k < bc->ntx; k++) {
			const cdd_tx_cfg *tx = &bc->tx[k];
			if ((rc = cdd_tx_check(cfg, db, b, tx, err, errlen)))
				return rc;
			if (T->n >= CDD_TX_MAX)
				return txerr(err, errlen, "%s: more than %d frames to send", cfg->path, CDD_TX_MAX);
			cdd_tx_entry *e = &T->e[T->n++];
			e->cfg = tx;
			e->bus = b;
			e->f.id = tx->id;
			e->f.len = tx->len;
			e->f.flags = (uint8_t)((tx->ext ? CD_FRAME_EFF : 0) | (tx->rtr ? CD_FRAME_RTR : 0));
			e->f.bus = (uint8_t)b;
			memcpy(e->f.data, tx->data, tx->rtr ? 0 : tx->len);
			e->dev_kind = -1;
			e->node = -1;
			if (tx->device[0]) {
				cd_dev_kind kind;
				unsigned i;
				if (cd_devset_lookup(ds, tx->device, &kind, &i))
					return txerr(err, errlen, "%s:%d: key 'buses[%d].transmit': expected a device, got '%s'",
						     cfg->path, tx->line, b, tx->device);
				e->dev_kind = (int8_t)kind;
				e->dev = (uint16_t)i;
				/* Its CANopen node, for the boot-ups. */
				for (unsigned n = 0, c = 0; n < (unsigned)cfg->nbuses; n++)
					for (int q = 0; q < cfg->bus[n].canopen.nnodes; q++, c++)
						if (!strcmp(cfg->bus[n].canopen.node[q].device, tx->device))
							e->node = (int16_t)c;
			}
			if ((tx->on & CDD_TX_BOOT) && e->node < 0)
				return txerr(err, errlen, "%s:%d: key 'buses[%d].transmit': expected on: boot only for a "
					     "device that is a CANopen node (canopen.nodes), got '%s'",
					     cfg->path, tx->line, b, tx->device);
			e->period_ns = tx->rate_hz > 0 ? (int64_t)llround(1e9 / tx->rate_hz) : 0;
			e->retry_ns = (int64_t)llround(tx->retry_ms * 1e6);
			e->silent = true;   /* never heard: the start covers it */
			if (tx->origin == CDD_TXO_SYNC)
				T->sync_tx[b] = tx->id;
		}
	}
	return 0;
}

static int64_t mono(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);   /* vDSO where there is one */
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

void cdd_tx_phase(cdd_tx *T, cd_bus *buses, int nbuses, cd_devset *ds, int64_t tick, int64_t now)
{
	bool open[CDD_MAX_BUSES], reopened[CDD_MAX_BUSES], first[CDD_MAX_BUSES];
	for (int b = 0; b < nbuses && b < CDD_MAX_BUSES; b++) {
		cd_bus_state st = buses[b].stats.state;
		open[b] = st != CD_BUS_CLOSED && st != CD_BUS_DOWN;
		reopened[b] = buses[b].stats.reopens != T->reopens_seen[b];
		T->reopens_seen[b] = buses[b].stats.reopens;
		first[b] = open[b] && !T->started[b];
		if (first[b])
			T->started[b] = true;
	}
	for (int k = 0; k < T->n; k++) {
		cdd_tx_entry *e = &T->e[k];
		const cdd_tx_cfg *c = e->cfg;
		bool send = false;
		if (((c->on & CDD_TX_START) && first[e->bus]) || ((c->on & CDD_TX_REOPEN) && reopened[e->bus]))
			e->due = true;
		if ((c->on & CDD_TX_BOOT) && e->node >= 0) {
			cd_node_state ns;
			if (cd_devset_node(ds, (unsigned)e->node, &ns) == 0 && ns.boots != e->boots_seen) {
				e->boots_seen = ns.boots;
				e->due = true;
			}
		}
		if ((c->on & CDD_TX_SILENCE) && e->dev_kind >= 0) {
			bool silent = cd_devset_dev_stale(ds, (cd_dev_kind)e->dev_kind, e->dev);
			if (silent && !e->silent) {
				e->due = true;
				e->next_ns = now + e->retry_ns;
			} else if (silent && e->retry_ns && now >= e->next_ns) {
				e->due = true;
				e->next_ns = now + e->retry_ns;
			}
			e->silent = silent;
		}
		if (c->every_ticks && tick % c->every_ticks == 0)
			send = true;
		if (e->period_ns && now >= e->next_ns) {
			send = true;
			e->next_ns = now - e->next_ns > e->period_ns ? now + e->period_ns : e->next_ns + e->period_ns;
		}
		if (!(send || e->due) || !open[e->bus])
			continue;
		if (cd_bus_send(&buses[e->bus], &e->f) == 0) {
			e->sent++;
			e->due = false;
			/* The SYNC this master produced: its PDOs were sampled now. */
			if (T->sync_tx[e->bus] == e->f.id && c->origin == CDD_TXO_SYNC)
				cd_devset_sync(ds, (unsigned)e->bus, mono());
		} else {
			e->unsent++;   /* counted by the bus too; an event stays due */
		}
	}
}

static size_t put(char *buf, size_t len, size_t o, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static size_t put(char *buf, size_t len, size_t o, const char *fmt, ...)
{
	if (o >= len)
		return o;
	va_list ap;
	va_start(ap, fmt);
	int n = vsnprintf(buf + o, len - o, fmt, ap);
	va_end(ap);
	return n < 0 ? o : o + (size_t)n;
}

size_t cdd_tx_describe(const cdd_config *cfg, int bus, double loop_rate_hz, char *buf, size_t len)
{
	const cdd_bus_cfg *bc = &cfg->bus[bus];
	size_t o = 0;
	if (len)
		buf[0] = 0;
	if (!bc->ntx)
		return put(buf, len, o, "bus %s (%s) sends nothing%s\n", bc->name, bc->iface,
			   bc->canopen.enabled && !bc->canopen.master ? " (CANopen passive: another master runs it)" : "");
	o = put(buf, len, o, "bus %s (%s) sends:\n", bc->name, bc->iface);
	for (int k = 0; k < bc->ntx; k++) {
		const cdd_tx_cfg *t = &bc->tx[k];
		char bytes[40] = "", when[256] = "";
		size_t w = 0;
		if (t->rtr)
			snprintf(bytes, sizeof bytes, "RTR len %u", t->len);
		else {
			size_t q = put(bytes, sizeof bytes, 0, "[");
			for (int i = 0; i < t->len; i++)
				q = put(bytes, sizeof bytes, q, "%s%02X", i ? " " : "", t->data[i]);
			put(bytes, sizeof bytes, q, "]");
		}
		if (t->on & CDD_TX_START)
			w = put(when, sizeof when, w, "at start");
		if (t->on & CDD_TX_REOPEN)
			w = put(when, sizeof when, w, "%safter the bus reopens", w ? ", " : "");
		if (t->on & CDD_TX_BOOT)
			w = put(when, sizeof when, w, "%sat a boot-up of %s", w ? ", " : "", t->device);
		if (t->on & CDD_TX_SILENCE) {
			w = put(when, sizeof when, w, "%swhen %s falls silent", w ? ", " : "", t->device);
			if (t->retry_ms > 0)
				w = put(when, sizeof when, w, " and every %g ms while it is", t->retry_ms);
		}
		if (t->every_ticks == 1)
			w = put(when, sizeof when, w, "%severy tick (%g Hz)", w ? ", " : "", loop_rate_hz);
		else if (t->every_ticks)
			w = put(when, sizeof when, w, "%severy %d ticks (%g Hz)", w ? ", " : "", t->every_ticks,
				loop_rate_hz / t->every_ticks);
		if (t->rate_hz > 0)
			w = put(when, sizeof when, w, "%sat %g Hz", w ? ", " : "", t->rate_hz);
		o = put(buf, len, o, "  %-14s id 0x%0*X%s  %-26s %s  (%s:%d%s)\n", t->name, t->ext ? 8 : 3, t->id,
			t->ext ? " ext" : "", bytes, when, cfg->path, t->line,
			t->origin == CDD_TXO_NMT ? ", canopen NMT master" : t->origin == CDD_TXO_SYNC ? ", canopen SYNC producer" : "");
	}
	return o;
}
