/* The transmit lists: what a configuration makes contactd send, refused
 * where it could command an actuator, listed for --check, counted in the bus
 * load, and the transmit phase on a bus whose CAN socket is a socketpair
 * stand-in: frames at start, at a boot-up, on silence and every retry while
 * silent, periodically, never waiting on a full queue, allocating nothing.
 * Expected bytes and times follow from the configuration written here. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <linux/can.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "daemon/config.h"
#include "daemon/transmit.h"
#include "drivers/busload.h"
#include "suites.h"

static char dir[64];

static const char *TX_DBC =
    "BO_ 387 TPDO1_3: 8 N3\n"
    " SG_ POS : 0|32@1- (1E-06,0) [0|0] \"rev\" C\n"
    " SG_ VEL : 32|16@1- (1,0) [0|0] \"rpm\" C\n"
    " SG_ TAU : 48|16@1- (1,0) [0|0] \"mNm\" C\n"
    "BO_ 1 SENSOR_DATA: 8 S\n"
    " SG_ X : 0|16@1- (1,0) [0|0] \"\" C\n"
    "BO_ 2 ACTUATOR_CMD: 8 C\n"
    " SG_ TARGET : 0|32@1- (1,0) [0|0] \"rev\" N3\n";

static const char *BASE =
    "dbc: t.dbc\n"
    "buses:\n"
    "  - name: b0\n"
    "    iface: vcanX\n"
    "    bitrate: 1000000\n"
    "    messages: {TPDO1_3: {rate_hz: 1000, on_sync: true}, SENSOR_DATA: 100}\n"
    "    canopen:\n"
    "      role: master\n"
    "      nodes: [{id: 3, device: j1, heartbeat_ms: 100}]\n"
    "    transmit:\n"
    "      - {name: wake, id: 0x64, data: [0x0B, 0, 0, 0, 0, 0, 0, 0], when: [start, silence], device: j1,\n"
    "         retry_ms: 50}\n"
    "      - {name: poll, id: 1, rtr: true, len: 8, rate_hz: 500}\n"
    "      - {name: slow, id: 0x65, data: [1], every_ticks: 4}\n"
    "devices:\n"
    "  joints:\n"
    "    - {name: j1, position: TPDO1_3.POS, velocity: TPDO1_3.VEL, torque: TPDO1_3.TAU, max_age_us: 2500}\n";

static void setup(void)
{
	snprintf(dir, sizeof dir, "/tmp/cdd-tx-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char p[128];
	snprintf(p, sizeof p, "%s/t.dbc", dir);
	FILE *f = fopen(p, "w");
	fputs(TX_DBC, f);
	fclose(f);
}

static void teardown(void)
{
	char cmd[128];
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	if (system(cmd) != 0)
		perror("rm");
}

/* BASE with `from` replaced by `to`, loaded; returns cdd_config_load's code. */
static int load(const char *from, const char *to, cdd_config *c, char *err, size_t errlen)
{
	char path[128], text[4096];
	const char *p = from ? strstr(BASE, from) : NULL;
	if (from)
		ck_assert_msg(p != NULL, "'%s' not in the base", from);
	if (p)
		snprintf(text, sizeof text, "%.*s%s%s", (int)(p - BASE), BASE, to, p + strlen(from));
	else
		snprintf(text, sizeof text, "%s", BASE);
	snprintf(path, sizeof path, "%s/c.yaml", dir);
	FILE *f = fopen(path, "w");
	fputs(text, f);
	fclose(f);
	return cdd_config_load(path, c, err, errlen);
}

static cdd_config cfg;
static cd_dbc db;
static cd_devset *ds;

static void build(void)
{
	char err[1024];
	ck_assert_msg(load(NULL, NULL, &cfg, err, sizeof err) == 0, "%s", err);
	char p[128];
	snprintf(p, sizeof p, "%s/t.dbc", dir);
	ck_assert_int_eq(cd_dbc_load(&db, p, err, sizeof err), 0);
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = cfg.joint;
	dc.n_joint = 1;
	cd_node_cfg n = { .bus = 0, .node = 3, .heartbeat_ns = 100000000 };
	strcpy(n.device, "j1");
	dc.node = &n;
	dc.n_node = 1;
	ck_assert_msg(cd_devset_init(&ds, &db, &dc, err, sizeof err) == 0, "%s", err);
}

static void unbuild(void)
{
	cd_devset_free(ds);
	cd_dbc_free(&db);
}

/* canopen: master makes each node's NMT start and the SYNC; --check lists
 * every frame with when it goes. */
START_TEST(t_listed)
{
	build();
	ck_assert_int_eq(cfg.bus[0].ntx, 5);
	char buf[4096];
	cdd_tx_describe(&cfg, 0, 1000, buf, sizeof buf);
	const char *want[] = {
		"bus b0 (vcanX) sends:",
		"wake           id 0x064  [0B 00 00 00 00 00 00 00]",
		"at start, when j1 falls silent and every 50 ms while it is",
		"poll           id 0x001  RTR len 8",
		"at 500 Hz",
		"slow           id 0x065  [01]",
		"every 4 ticks (250 Hz)",
		"nmt_start_3    id 0x000  [01 03]",
		"at start, after the bus reopens, at a boot-up of j1, when j1 falls silent and every 100 ms while it is",
		"canopen NMT master",
		"sync           id 0x080  []",
		"every tick (1000 Hz)",
	};
	for (size_t k = 0; k < sizeof want / sizeof want[0]; k++)
		ck_assert_msg(strstr(buf, want[k]) != NULL, "'%s' not in:\n%s", want[k], buf);
	/* The bus load counts them: sync 55 bits at 1 kHz, NMT 75 bits at
	 * 10 Hz, wake 135 at 20 Hz, poll 55 at 500 Hz, slow 65 at 250 Hz. */
	double r = 0;
	for (int k = 0; k < cfg.bus[0].ntx; k++) {
		const cdd_tx_cfg *t = &cfg.bus[0].tx[k];
		cd_busload_msg m = { .ext = t->ext, .len = t->rtr ? 0 : t->len, .rate_hz = cdd_tx_rate_hz(t, 1000) };
		r += cd_busload(&m, 1, 1e6, 1e6);
	}
	double want_load = (55 * 1000 + 75 * 10 + 135 * 20 + 55 * 500 + 65 * 250) * 1e-6;
	ck_assert_msg(fabs(r - want_load) < 1e-12, "load %g, want %g", r, want_load);
	unbuild();
}
END_TEST

static void refused(const char *from, const char *to, const char *want)
{
	char err[1024];
	int rc = load(from, to, &cfg, err, sizeof err);
	if (rc == 0) {
		/* Refused where the DBC is known: at the transmit table. */
		char p[128];
		snprintf(p, sizeof p, "%s/t.dbc", dir);
		ck_assert_int_eq(cd_dbc_load(&db, p, err, sizeof err), 0);
		rc = 0;
		for (int k = 0; k < cfg.bus[0].ntx && rc == 0; k++)
			rc = cdd_tx_check(&cfg, &db, 0, &cfg.bus[0].tx[k], err, sizeof err);
		cd_dbc_free(&db);
	}
	ck_assert_msg(rc == -EINVAL, "accepted: %s", to);
	ck_assert_msg(strstr(err, want) != NULL, "got \"%s\", want \"%s\"", err, want);
}

/* What could command an actuator or pass for a device's data is refused,
 * with the line of the frame. */
START_TEST(t_refused)
{
	const char *slow = "{name: slow, id: 0x65, data: [1], every_ticks: 4}";
	refused(slow, "{name: sdo, id: 0x603, data: [0x2B, 0x40, 0x60, 0, 0x0F, 0, 0, 0], when: [start]}",
		"c.yaml:14: key 'buses[0].transmit 'sdo'': expected a frame that cannot command an actuator "
		"(docs/safety.md), got id 0x603: a CANopen SDO request");
	refused(slow, "{name: rpdo, id: 0x203, data: [0x0F, 0], every_ticks: 1}", "got id 0x203: a CANopen RPDO");
	refused(slow, "{name: stop, id: 0, data: [0x02, 3], when: [start]}",
		"got id 0x0: an NMT command other than start remote node");
	refused(slow, "{name: cmd, id: 2, data: [0, 0, 0, 0, 0, 0, 0, 0], when: [start]}",
		"got id 0x2 = message 'ACTUATOR_CMD' of");
	refused(slow, "{name: fake, id: 1, data: [1, 2], when: [start]}",
		"got id 0x1 = message 'SENSOR_DATA' of");
	refused(slow, "{name: ask, id: 2, rtr: true, len: 8, when: [start]}",
		"a remote request for a DBC message contactd does not receive");
	refused("role: master", "role: passive",
		"key 'buses[0].transmit': expected nothing to send on a bus whose CANopen role is passive, got 3 frames");
	refused(slow, "{name: slow, id: 0x65, data: [1]}",
		"c.yaml:14: key 'buses[0].transmit[2]': expected when to send it (when: [...], every_ticks or rate_hz), got nothing");
	refused(slow, "{name: slow, id: 0x65, data: [1], when: [boot]}",
		"key 'buses[0].transmit[2].device': expected the device whose boot-up or silence sends it, got nothing");
	refused("device: j1, heartbeat", "device: j9, heartbeat", "key 'buses[0].canopen.nodes[0].device': expected a device of devices:, got 'j9'");
}
END_TEST

static int peer;
static cd_bus bus;

static void stand_in_bus(void)
{
	int sp[2];
	ck_assert_int_eq(socketpair(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0, sp), 0);
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	strcpy(c.ifname, "stand0");
	ck_assert_int_eq(cd_bus_init(&bus, &c), 0);
	bus.sock = sp[1];
	bus.stats.state = CD_BUS_ERROR_ACTIVE;
	peer = sp[0];
}

/* The frames the phase sent since the last call: "name" per frame by id. */
static int sent(uint32_t *ids, int max)
{
	int n = 0;
	struct can_frame cf;
	while (n < max && recv(peer, &cf, sizeof cf, MSG_DONTWAIT) == (ssize_t)sizeof cf)
		ids[n++] = cf.can_id;
	return n;
}

static int count(const uint32_t *ids, int n, uint32_t id)
{
	int c = 0;
	for (int k = 0; k < n; k++)
		c += ids[k] == id;
	return c;
}

static cd_frame heartbeat(uint8_t state, int64_t t)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = 0x703;
	f.len = 1;
	f.data[0] = state;
	f.t_ns = t;
	return f;
}

START_TEST(t_phase)
{
	build();
	stand_in_bus();
	static cdd_tx T;
	char err[512];
	ck_assert_msg(cdd_tx_init(&T, &cfg, &db, ds, 1000, err, sizeof err) == 0, "%s", err);
	uint32_t ids[64];
	const int64_t ms = 1000000;
	cdd_test_allocs = 0;
	cdd_test_count_allocs = 1;
	/* Tick 0: everything at start, the periodic ones at their first time. */
	cd_devset_update(ds, 0);
	cdd_tx_phase(&T, &bus, 1, ds, 0, 0);
	cdd_test_count_allocs = 0;
	ck_assert_int_eq(cdd_test_allocs, 0);
	int n = sent(ids, 64);
	ck_assert_int_eq(n, 5);
	ck_assert_int_eq(count(ids, n, 0x064), 1);
	ck_assert_int_eq(count(ids, n, 0x000), 1);
	ck_assert_int_eq(count(ids, n, 0x080), 1);
	ck_assert_int_eq(count(ids, n, 0x065), 1);
	ck_assert_int_eq(count(ids, n, 0x001 | CAN_RTR_FLAG), 1);
	/* Ticks 1..99 (1 ms apart) with the joint silent: SYNC each tick, the
	 * poll every 2 ms, slow every 4 ticks, wake every 50 ms, NMT every 100. */
	int total[5] = { 0 };
	for (int k = 1; k < 100; k++) {
		cd_devset_update(ds, k * ms);
		cdd_tx_phase(&T, &bus, 1, ds, k, k * ms);
		n = sent(ids, 64);
		total[0] += count(ids, n, 0x080);
		total[1] += count(ids, n, 0x001 | CAN_RTR_FLAG);
		total[2] += count(ids, n, 0x065);
		total[3] += count(ids, n, 0x064);
		total[4] += count(ids, n, 0x000);
	}
	ck_assert_int_eq(total[0], 99);
	ck_assert_int_eq(total[1], 49);
	ck_assert_int_eq(total[2], 24);
	ck_assert_int_eq(total[3], 1);  /* at 50 ms */
	ck_assert_int_eq(total[4], 0);  /* the first retry is due at 100 ms */
	/* The node boots: its NMT start goes again at once. */
	cd_frame hb = heartbeat(0, 100 * ms);
	ck_assert_int_eq(cd_devset_feed(ds, &hb), 1);
	cd_devset_update(ds, 100 * ms);
	cdd_tx_phase(&T, &bus, 1, ds, 100, 100 * ms);
	n = sent(ids, 64);
	ck_assert_int_eq(count(ids, n, 0x000), 1);
	/* A full queue: nothing waits, the frames are counted unsent and the
	 * event ones stay due until they go. */
	struct can_frame junk = { .can_id = 1 };
	while (send(bus.sock, &junk, sizeof junk, MSG_DONTWAIT) == (ssize_t)sizeof junk)
		;
	uint64_t unsent = bus.stats.tx_unsent;
	cdd_tx_entry *nmt = NULL;
	for (int k = 0; k < T.n; k++)
		if (T.e[k].f.id == 0 && T.e[k].cfg->origin == CDD_TXO_NMT)
			nmt = &T.e[k];
	ck_assert_ptr_nonnull(nmt);
	hb = heartbeat(0, 101 * ms);
	cd_devset_feed(ds, &hb);
	cd_devset_update(ds, 101 * ms);
	cdd_tx_phase(&T, &bus, 1, ds, 101, 101 * ms);
	ck_assert_uint_gt(bus.stats.tx_unsent, unsent);
	ck_assert(bus.stats.tx_enobufs > 0);
	ck_assert(nmt->due);
	while (sent(ids, 64) > 0)
		;
	cdd_tx_phase(&T, &bus, 1, ds, 102, 102 * ms);
	n = sent(ids, 64);
	ck_assert_int_eq(count(ids, n, 0x000), 1);
	ck_assert(!nmt->due);
	/* The bus went down and came back: the start frames again. */
	bus.stats.reopens++;
	cdd_tx_phase(&T, &bus, 1, ds, 103, 103 * ms);
	n = sent(ids, 64);
	ck_assert_int_eq(count(ids, n, 0x000), 1);
	ck_assert_int_eq(count(ids, n, 0x064), 0); /* wake: at start and on silence only */
	/* A bus that is down sends nothing and counts nothing as sent. */
	bus.stats.state = CD_BUS_DOWN;
	uint64_t txf = bus.stats.tx_frames;
	cdd_tx_phase(&T, &bus, 1, ds, 104, 104 * ms);
	ck_assert_uint_eq(bus.stats.tx_frames, txf);
	close(peer);
	cd_bus_close(&bus);
	unbuild();
}
END_TEST

Suite *suite_transmit(void)
{
	Suite *s = suite_create("transmit");
	TCase *tc = tcase_create("core");
	tcase_add_checked_fixture(tc, setup, teardown);
	tcase_add_test(tc, t_listed);
	tcase_add_test(tc, t_refused);
	tcase_add_test(tc, t_phase);
	suite_add_tcase(s, tc);
	return s;
}
