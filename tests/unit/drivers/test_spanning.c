/* Samples that span frames: a joint whose torque comes in a second message,
 * F/T gauges in two frames without a counter (or with one on the last frame
 * only), packets split over frames (two identifiers; one identifier twice,
 * with a header and a checksum), shorter frames, identifiers matched under a
 * mask with state bits, and the units real devices' DBCs use.  Every
 * expected value is computed by hand from the frames' bytes. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "drivers/devices.h"
#include "suites.h"

/* 0x101: position (int32, 1e-6 rev) and velocity (int16, 1 rpm); 0x102:
 * torque (int16, 1 mN·m, the unit in cp1252 as cantools reads it) and a
 * status byte; a 29-bit message whose bits 16..23 carry state; a 16-byte
 * packet in two frames on 0x1A/0x1B; a 16-byte packet in two frames on 0x1C
 * with a header and a 16-bit sum. */
static const char *SPAN_DBC =
    "BO_ 257 PDO1: 6 D\n"
    " SG_ POS : 0|32@1- (1E-06,0) [0|0] \"rev\" C\n"
    " SG_ VEL : 32|16@1- (1,0) [0|0] \"rpm\" C\n"
    "BO_ 258 PDO2: 3 D\n"
    " SG_ TAU : 0|16@1- (1,0) [0|0] \"mN\xB7m\" C\n"
    " SG_ ST : 16|8@1+ (1,0) [0|0] \"\" C\n"
    "BO_ 2147483652 STATEFUL: 8 D\n"
    " SG_ ANG : 0|16@1- (0.01,0) [0|0] \"deg\" C\n"
    " SG_ AVEL : 16|16@1- (0.1,0) [0|0] \"deg/s\" C\n"
    " SG_ ATAU : 32|16@1- (0.01,0) [0|0] \"Nm\" C\n"
    "BO_ 768 GA: 6 S\n"
    " SG_ G0 : 7|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ G2 : 23|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ G4 : 39|16@0- (1,0) [0|0] \"\" C\n"
    "BO_ 769 GB: 7 S\n"
    " SG_ G1 : 7|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ G3 : 23|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ G5 : 39|16@0- (1,0) [0|0] \"\" C\n"
    " SG_ NUM : 48|8@1+ (1,0) [0|255] \"\" C\n"
    "BO_ 26 PK_A: 8 S\n"
    "BO_ 27 PK_B: 8 S\n"
    "BO_ 2147483904 PK: 16 S\n"
    " SG_ PK_HDR : 0|8@1+ (1,0) [0|0] \"\" C\n"
    " SG_ FX : 15|16@0- (0.02,0) [0|0] \"N\" C\n"
    " SG_ FY : 31|16@0- (0.02,0) [0|0] \"N\" C\n"
    " SG_ FZ : 47|16@0- (0.02,0) [0|0] \"N\" C\n"
    " SG_ TX : 63|16@0- (0.0005,0) [0|0] \"N\xB7m\" C\n"
    " SG_ TY : 79|16@0- (0.0005,0) [0|0] \"Nm\" C\n"
    " SG_ TZ : 95|16@0- (0.0005,0) [0|0] \"Nm\" C\n"
    "BO_ 28 OPTO_HALF: 8 S\n"
    "BO_ 2147483905 OPTO: 16 S\n"
    " SG_ OCNT : 39|16@0+ (1,0) [0|0] \"\" C\n"
    " SG_ OFX : 71|16@0- (0.1,0) [0|0] \"N\" C\n"
    " SG_ OFY : 87|16@0- (0.1,0) [0|0] \"N\" C\n"
    " SG_ OFZ : 103|16@0- (0.1,0) [0|0] \"N\" C\n";

static cd_dbc db;

static void set(cd_sig_cfg *c, const char *m, const char *s, int64_t age)
{
	memset(c, 0, sizeof *c);
	strcpy(c->message, m);
	strcpy(c->signal, s);
	c->max_age_ns = age;
}

static void load(void)
{
	char err[256];
	ck_assert_msg(cd_dbc_parse(&db, SPAN_DBC, strlen(SPAN_DBC), "span.dbc", err, sizeof err) == 0, "%s", err);
}

static void unload(void)
{
	cd_dbc_free(&db);
}

static cd_frame frame(uint32_t id, const uint8_t *d, uint8_t len, int64_t t)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = id & 0x1FFFFFFF;
	if (id > 0x7FF)
		f.flags = CD_FRAME_EFF;
	f.len = len;
	memcpy(f.data, d, len);
	f.t_ns = t;
	return f;
}

/* PDO1: position p (1e-6 rev), velocity v (rpm), little-endian. */
static cd_frame pdo1(int32_t p, int16_t v, int64_t t)
{
	uint8_t d[6];
	for (int k = 0; k < 4; k++)
		d[k] = (uint8_t)((uint32_t)p >> (8 * k));
	d[4] = (uint8_t)v;
	d[5] = (uint8_t)((uint16_t)v >> 8);
	return frame(257, d, 6, t);
}

static cd_frame pdo2(int16_t tau_mnm, int64_t t)
{
	uint8_t d[3] = { (uint8_t)tau_mnm, (uint8_t)((uint16_t)tau_mnm >> 8), 0 };
	return frame(258, d, 3, t);
}

static cd_devset *joint_set(int64_t window, const cd_msg_opts *mo, unsigned nmo)
{
	cd_joint_config j;
	memset(&j, 0, sizeof j);
	strcpy(j.name, "drive");
	set(&j.pos, "PDO1", "POS", 5000000);
	set(&j.vel, "PDO1", "VEL", 5000000);
	set(&j.tau, "PDO2", "TAU", 5000000);
	j.window_ns = window;
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = &j;
	dc.n_joint = 1;
	dc.msg = mo;
	dc.n_msg = nmo;
	cd_devset *ds = NULL;
	char err[512];
	ck_assert_msg(cd_devset_init(&ds, &db, &dc, err, sizeof err) == 0, "%s", err);
	return ds;
}

/* A joint's torque in a second message: the sample is taken when both
 * arrived within one period; a part twice or late tears it. */
START_TEST(joint_two_messages)
{
	load();
	cd_devset *ds = joint_set(1000000, NULL, 0);
	cd_joint_sample s;
	cd_dev_stats st;
	cd_frame f = pdo1(250000, 600, 1000000); /* 0.25 rev, 600 rpm */
	cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(s.q.t_ns == 0); /* half a sample is none */
	f = pdo2(-1500, 1200000);
	cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.q.v - 0.25 * 2 * M_PI) < 1e-12);
	ck_assert(fabs(s.dq.v - 600 * 2 * M_PI / 60) < 1e-12);
	ck_assert(fabs(s.tau.v + 1.5) < 1e-12);
	ck_assert(s.q.t_ns == 1000000 && s.tau.t_ns == 1200000);
	/* The torque frame first, then the position: one sample too. */
	f = pdo2(200, 2000000), cd_devset_feed(ds, &f);
	f = pdo1(-500000, -60, 2100000), cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.q.v + M_PI) < 1e-12 && fabs(s.tau.v - 0.2) < 1e-12);
	/* A position twice without its torque: the first is torn, never
	 * mixed with the torque of the next cycle. */
	f = pdo1(100000, 0, 3000000), cd_devset_feed(ds, &f);
	f = pdo1(200000, 0, 4000000), cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.q.v + M_PI) < 1e-12); /* still the complete one */
	f = pdo2(300, 4100000), cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.q.v - 0.2 * 2 * M_PI) < 1e-12 && fabs(s.tau.v - 0.3) < 1e-12);
	/* A torque later than one period after its position: torn. */
	f = pdo1(300000, 0, 5000000), cd_devset_feed(ds, &f);
	f = pdo2(400, 6000001), cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.tau.v - 0.3) < 1e-12);
	cd_devset_dev_stats(ds, CD_DEV_JOINT, 0, &st);
	ck_assert_uint_eq(st.torn, 2);
	ck_assert_uint_eq(st.samples, 3);
	cd_devset_free(ds);
	unload();
}
END_TEST

/* The SYNC time base: a synchronous PDO's sample time is its SYNC's; one
 * without a SYNC within its period keeps its stamp and is counted. */
START_TEST(sync_time_base)
{
	load();
	cd_msg_opts mo[2];
	memset(mo, 0, sizeof mo);
	strcpy(mo[0].message, "PDO1");
	strcpy(mo[1].message, "PDO2");
	mo[0].bus = mo[1].bus = 1;
	mo[0].on_sync = mo[1].on_sync = true;
	mo[0].window_ns = mo[1].window_ns = 1000000;
	cd_joint_config j;
	memset(&j, 0, sizeof j);
	strcpy(j.name, "drive");
	set(&j.pos, "PDO1", "POS", 5000000);
	set(&j.vel, "PDO1", "VEL", 5000000);
	set(&j.tau, "PDO2", "TAU", 5000000);
	j.window_ns = 1000000;
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = &j;
	dc.n_joint = 1;
	dc.msg = mo;
	dc.n_msg = 2;
	dc.sync_id[1] = 0x80;
	cd_devset *ds = NULL;
	char err[512];
	ck_assert_msg(cd_devset_init(&ds, &db, &dc, err, sizeof err) == 0, "%s", err);
	cd_frame sync = frame(0x80, NULL, 0, 10000000);
	sync.bus = 1;
	ck_assert_int_eq(cd_devset_feed(ds, &sync), 1);
	cd_frame f = pdo1(1000, 1, 10300000);
	f.bus = 1;
	cd_devset_feed(ds, &f);
	f = pdo2(10, 10450000);
	f.bus = 1;
	cd_devset_feed(ds, &f);
	cd_joint_sample s;
	cd_devset_joint(ds, 0, &s);
	ck_assert(s.q.t_ns == 10000000 && s.tau.t_ns == 10000000);
	/* No SYNC for 2 ms: the frames keep their own stamps, counted. */
	f = pdo1(2000, 1, 12000000);
	f.bus = 1;
	cd_devset_feed(ds, &f);
	f = pdo2(20, 12100000);
	f.bus = 1;
	cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(s.q.t_ns == 12000000 && s.tau.t_ns == 12100000);
	/* A SYNC this daemon produced (not received) does the same. */
	cd_devset_sync(ds, 1, 13000000);
	f = pdo1(3000, 1, 13200000);
	f.bus = 1;
	cd_devset_feed(ds, &f);
	f = pdo2(30, 13300000);
	f.bus = 1;
	cd_devset_feed(ds, &f);
	cd_devset_joint(ds, 0, &s);
	ck_assert(s.q.t_ns == 13000000 && fabs(s.tau.v - 0.03) < 1e-12);
	cd_devset_stats dst;
	cd_devset_stats_get(ds, &dst);
	ck_assert_uint_eq(dst.syncs, 2);
	ck_assert_uint_eq(dst.late_sync, 2);
	cd_devset_free(ds);
	unload();
}
END_TEST

static cd_frame gauges(uint32_t id, const int g[3], int num, int64_t t)
{
	uint8_t d[7] = { 0 };
	for (int k = 0; k < 3; k++) {
		d[2 * k] = (uint8_t)((uint16_t)g[k] >> 8);
		d[2 * k + 1] = (uint8_t)g[k];
	}
	d[6] = (uint8_t)num;
	return frame(id, d, id == 768 ? 6 : 7, t);
}

/* F/T gauges in two frames: without counters the parts of a sample are
 * those within one period; a counter on the last frame only (as a device
 * numbering its samples there) counts gaps without tearing. */
START_TEST(ft_two_frames)
{
	load();
	for (int with_num = 0; with_num < 2; with_num++) {
		cd_ft_config f;
		memset(&f, 0, sizeof f);
		strcpy(f.name, "ft");
		const char *gm[6] = { "GA", "GB", "GA", "GB", "GA", "GB" };
		for (int k = 0; k < 6; k++) {
			char n[3] = { 'G', (char)('0' + k), 0 };
			set(&f.gauge[k], gm[k], n, 5000000);
			f.calib[k][k] = k + 1.0; /* w_k = (k+1) g_k */
		}
		if (with_num)
			set(&f.seq[0], "GB", "NUM", 0);
		f.window_ns = 1000000;
		cd_devset_config dc;
		cd_devset_config_init(&dc);
		dc.ft = &f;
		dc.n_ft = 1;
		cd_devset *ds = NULL;
		char err[512];
		ck_assert_msg(cd_devset_init(&ds, &db, &dc, err, sizeof err) == 0, "%s", err);
		const int a[3] = { 10, 30, 50 }, b[3] = { 20, 40, 60 }, c[3] = { -1, -3, -5 };
		cd_frame x = gauges(768, a, 0, 1000000);
		cd_devset_feed(ds, &x);
		x = gauges(769, b, 7, 1100000);
		cd_devset_feed(ds, &x);
		cd_ft_sample s;
		cd_devset_ft(ds, 0, &s);
		for (int k = 0; k < 6; k++)
			ck_assert(fabs(s.w[k] - (k + 1.0) * 10 * (k + 1)) < 1e-12);
		ck_assert(s.t_ns == 1100000);
		/* A part twice: torn; then the second part too late: torn, and,
		 * not being the first part, it starts nothing. */
		x = gauges(768, c, 0, 2000000), cd_devset_feed(ds, &x);
		x = gauges(768, a, 0, 3000000), cd_devset_feed(ds, &x);
		x = gauges(769, b, 9, 4000001), cd_devset_feed(ds, &x);
		cd_devset_ft(ds, 0, &s);
		ck_assert(s.t_ns == 1100000);
		x = gauges(768, c, 0, 5000000), cd_devset_feed(ds, &x);
		x = gauges(769, c, 10, 5500000), cd_devset_feed(ds, &x);
		cd_devset_ft(ds, 0, &s);
		ck_assert(fabs(s.w[0] + 1) < 1e-12 && fabs(s.w[1] + 2) < 1e-12 && s.t_ns == 5500000);
		cd_dev_stats st;
		cd_devset_dev_stats(ds, CD_DEV_FT, 0, &st);
		ck_assert_uint_eq(st.torn, 2);
		ck_assert_uint_eq(st.samples, 2);
		/* The counter (7, 9, 10) skipped 8. */
		ck_assert_uint_eq(st.seq_gaps, with_num ? 1 : 0);
		cd_devset_free(ds);
	}
	unload();
}
END_TEST

static cd_devset *packet_set(cd_checksum csum)
{
	static cd_ft_config f;
	static cd_packet_cfg p[2];
	memset(&f, 0, sizeof f);
	memset(p, 0, sizeof p);
	strcpy(f.name, "rft");
	const char *sg[6] = { "FX", "FY", "FZ", "TX", "TY", "TZ" };
	for (int k = 0; k < 6; k++) {
		set(&f.gauge[k], "PK", sg[k], 5000000);
		f.calib[k][k] = 1.0;
	}
	strcpy(p[0].message, "PK");
	strcpy(p[0].part[0], "PK_A");
	strcpy(p[0].part[1], "PK_B");
	p[0].n_parts = 2;
	p[0].header[0] = 0x0B;
	p[0].n_header = 1;
	p[0].window_ns = 1000000;
	strcpy(p[1].message, "OPTO");
	strcpy(p[1].part[0], "OPTO_HALF");
	strcpy(p[1].part[1], "OPTO_HALF");
	p[1].n_parts = 2;
	memcpy(p[1].header, "\xAA\x07\x08\x0A", 4);
	p[1].n_header = 4;
	p[1].checksum = csum;
	p[1].window_ns = 1000000;
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.ft = &f;
	dc.n_ft = 1;
	dc.packet = p;
	dc.n_packet = 2;
	cd_devset *ds = NULL;
	char err[512];
	ck_assert_msg(cd_devset_init(&ds, &db, &dc, err, sizeof err) == 0, "%s", err);
	return ds;
}

/* Big-endian int16 at byte o. */
static void be16(uint8_t *d, int o, int v)
{
	d[o] = (uint8_t)((uint16_t)v >> 8);
	d[o + 1] = (uint8_t)v;
}

/* A 16-byte packet over two identifiers (the Robotous layout: a value
 * straddles the frames), and one over two frames of one identifier with a
 * header and a checksum (the OptoForce layout). */
START_TEST(packets)
{
	load();
	cd_devset *ds = packet_set(CD_CSUM_SUM16BE);
	uint8_t pk[16] = { 0x0B };
	const int raw[6] = { 500, -250, 1000, 2000, -4000, 3 };
	for (int k = 0; k < 6; k++)
		be16(pk, 1 + 2 * k, raw[k]);
	cd_frame a = frame(26, pk, 8, 1000000), b = frame(27, pk + 8, 8, 1400000);
	cd_devset_feed(ds, &a);
	cd_devset_feed(ds, &b);
	cd_ft_sample s;
	cd_devset_ft(ds, 0, &s);
	const double want[6] = { 10, -5, 20, 1, -2, 0.0015 };
	for (int k = 0; k < 6; k++)
		ck_assert_msg(fabs(s.w[k] - want[k]) < 1e-12, "w[%d] = %g", k, s.w[k]);
	ck_assert(s.t_ns == 1000000); /* the packet's first frame */
	/* Out of order, a wrong header, a second half alone: torn, nothing decoded. */
	cd_devset_feed(ds, &b);
	uint8_t bad[8] = { 0x0C };
	cd_frame c = frame(26, bad, 8, 2000000);
	cd_devset_feed(ds, &c);
	a.t_ns = 3000000;
	cd_devset_feed(ds, &a);
	b.t_ns = 4100000; /* beyond the window */
	cd_devset_feed(ds, &b);
	cd_devset_ft(ds, 0, &s);
	ck_assert(s.t_ns == 1000000);
	cd_devset_stats st;
	cd_devset_stats_get(ds, &st);
	ck_assert_uint_eq(st.torn_packets, 4);

	/* OptoForce: header, counter, status, Fx Fy Fz, sum of bytes 0..13. */
	uint8_t o[16] = { 0xAA, 0x07, 0x08, 0x0A };
	be16(o, 4, 4242);
	be16(o, 8, -123);
	be16(o, 10, 456);
	be16(o, 12, -789);
	unsigned sum = 0;
	for (int k = 0; k < 14; k++)
		sum += o[k];
	be16(o, 14, (int)(sum & 0xFFFF));
	cd_frame h1 = frame(28, o, 8, 5000000), h2 = frame(28, o + 8, 8, 5000100);
	/* It starts mid-stream: a second half first is dropped, then in step. */
	cd_devset_feed(ds, &h2);
	ck_assert_int_eq(cd_devset_feed(ds, &h1), 1);
	ck_assert_int_eq(cd_devset_feed(ds, &h2), 1);
	o[15] ^= 1;
	h2 = frame(28, o + 8, 8, 5000200);
	cd_devset_feed(ds, &h1);
	ck_assert_int_eq(cd_devset_feed(ds, &h2), -EBADMSG);
	cd_devset_stats_get(ds, &st);
	ck_assert_uint_eq(st.bad_packets, 1);
	ck_assert_uint_eq(st.torn_packets, 5);
	cd_devset_free(ds);
	unload();
}
END_TEST

/* A 29-bit identifier with state in bits 16..23, matched under a mask: the
 * frames decode whatever the state, and the state's fault bits make the
 * device's problem; a frame shorter than the DBC's (its length varies)
 * decodes what it carries. */
START_TEST(masks_and_lengths)
{
	load();
	cd_msg_opts mo[2];
	memset(mo, 0, sizeof mo);
	strcpy(mo[0].message, "STATEFUL");
	mo[0].id_mask = 0x1F00FFFF;
	strcpy(mo[1].message, "PDO1");
	mo[1].min_len = 4;
	cd_joint_config j[2];
	memset(j, 0, sizeof j);
	strcpy(j[0].name, "rs");
	set(&j[0].pos, "STATEFUL", "ANG", 5000000);
	set(&j[0].vel, "STATEFUL", "AVEL", 5000000);
	set(&j[0].tau, "STATEFUL", "ATAU", 5000000);
	j[0].chk.id_fault_mask = 0x00800000; /* bit 23: a fault */
	strcpy(j[1].name, "short");
	set(&j[1].pos, "PDO1", "POS", 5000000);
	set(&j[1].vel, "PDO1", "VEL", 5000000);
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = j;
	dc.n_joint = 2;
	dc.msg = mo;
	dc.n_msg = 2;
	cd_devset *ds = NULL;
	char err[512];
	ck_assert_msg(cd_devset_init(&ds, &db, &dc, err, sizeof err) == 0, "%s", err);
	uint8_t d[8] = { 0x10, 0x27, 0xE8, 0x03, 0x64, 0x00, 0, 0 }; /* 100 deg, 100 deg/s, 1 Nm */
	cd_frame f = frame(0x80000004u | 0x00020000u, d, 8, 1000000); /* state bits 0x02 */
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_devset_update(ds, 1000000);
	cd_joint_sample s;
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.q.v - 100 * M_PI / 180) < 1e-12 && fabs(s.dq.v - 100 * M_PI / 180) < 1e-12);
	ck_assert(fabs(s.tau.v - 1) < 1e-12);
	ck_assert_uint_eq(s.problem, CD_DEV_OK);
	f = frame(0x80000004u | 0x00820000u, d, 8, 1100000); /* bit 23: fault */
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_devset_update(ds, 1100000);
	cd_devset_joint(ds, 0, &s);
	ck_assert_uint_eq(s.problem, CD_DEV_FAULT_BITS);
	ck_assert_uint_eq(s.status_bits, 0x00800000);
	f = frame(0x80000005u, d, 8, 1200000); /* another message's bits: unknown */
	ck_assert_int_eq(cd_devset_feed(ds, &f), 0);
	/* PDO1 in 4 bytes: the position, no velocity. */
	f = pdo1(125000, 77, 2000000);
	f.len = 4;
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_devset_joint(ds, 1, &s);
	ck_assert(fabs(s.q.v - 0.125 * 2 * M_PI) < 1e-12);
	ck_assert(s.dq.t_ns == 0);
	f.len = 3; /* below min_len */
	ck_assert_int_eq(cd_devset_feed(ds, &f), -EMSGSIZE);
	cd_devset_free(ds);
	unload();
}
END_TEST

/* Units as real devices' DBCs write them, converted to SI once. */
START_TEST(units_of_devices)
{
	ck_assert(cd_unit_si("rev", CD_Q_ANGLE) == 2 * M_PI);
	ck_assert(cd_unit_si("rev/s", CD_Q_ANG_VEL) == 2 * M_PI);
	ck_assert(cd_unit_si("deg/s", CD_Q_ANG_VEL) == M_PI / 180);
	ck_assert(cd_unit_si("1/min", CD_Q_ANG_VEL) == 2 * M_PI / 60);
	ck_assert(cd_unit_si("mN\xB7m", CD_Q_TORQUE) == 1e-3);
	ck_assert(cd_unit_si("mN\xC2\xB7m", CD_Q_TORQUE) == 1e-3);
	ck_assert(cd_unit_si("Ncm", CD_Q_TORQUE) == 1e-2);
	ck_assert(cd_unit_si("\xB0", CD_Q_ANGLE) == M_PI / 180);
	ck_assert(cd_unit_si("rev", CD_Q_ANG_VEL) == 0);
	ck_assert(cd_unit_si("rev/s^2", CD_Q_ANG_VEL) == 0);
	ck_assert(cd_unit_si("%", CD_Q_TORQUE) == 0);
	char list[400];
	ck_assert_ptr_nonnull(strstr(cd_unit_list(CD_Q_ANGLE, list, sizeof list), "rev"));
	ck_assert_ptr_nonnull(strstr(list, "\xC2\xB0")); /* ° in UTF-8, not its cp1252 byte alone */
	ck_assert_ptr_null(strstr(list, ", \xB0"));
}
END_TEST

/* Refusals, each naming what is wrong and where. */
START_TEST(span_config_errors)
{
	load();
	char err[512];
	cd_devset *ds = NULL;
	cd_joint_config j;
	memset(&j, 0, sizeof j);
	strcpy(j.name, "drive");
	set(&j.pos, "PDO1", "POS", 5000000);
	set(&j.vel, "PDO1", "VEL", 5000000);
	set(&j.tau, "PDO2", "ST", 5000000); /* a status byte is no torque */
	cd_devset_config dc;
	cd_devset_config_init(&dc);
	dc.joint = &j;
	dc.n_joint = 1;
	ck_assert_int_eq(cd_devset_init(&ds, &db, &dc, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "drive: tau: span.dbc:6: signal 'ST' of message 'PDO2' has unit ''") != NULL, "%s",
		      err);
	set(&j.tau, "PDO2", "TAU", 5000000);
	ck_assert_int_eq(cd_devset_init(&ds, &db, &dc, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "drive: its signals come in several messages, so a sample window is needed") != NULL,
		      "%s", err);
	cd_packet_cfg p;
	memset(&p, 0, sizeof p);
	strcpy(p.message, "PK");
	strcpy(p.part[0], "PK_A");
	p.n_parts = 1;
	p.window_ns = 1;
	j.window_ns = 1000000;
	dc.packet = &p;
	dc.n_packet = 1;
	ck_assert_int_eq(cd_devset_init(&ds, &db, &dc, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "packet 'PK': its parts have 8 bytes, its DBC message 16") != NULL, "%s", err);
	cd_msg_opts mo;
	memset(&mo, 0, sizeof mo);
	strcpy(mo.message, "PDO1");
	mo.id_mask = 0x7F0; /* drops bit 0 of its id 0x101 */
	dc.packet = NULL;
	dc.n_packet = 0;
	dc.msg = &mo;
	dc.n_msg = 1;
	ck_assert_int_eq(cd_devset_init(&ds, &db, &dc, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "message 'PDO1': id mask 0x7F0 must be within the id's bits and keep every bit") !=
		          NULL,
		      "%s", err);
	unload();
}
END_TEST

Suite *suite_spanning(void)
{
	Suite *s = suite_create("spanning");
	TCase *tc = tcase_create("core");
	tcase_add_test(tc, joint_two_messages);
	tcase_add_test(tc, sync_time_base);
	tcase_add_test(tc, ft_two_frames);
	tcase_add_test(tc, packets);
	tcase_add_test(tc, masks_and_lengths);
	tcase_add_test(tc, units_of_devices);
	tcase_add_test(tc, span_config_errors);
	suite_add_tcase(s, tc);
	return s;
}
