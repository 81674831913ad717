/* Devices: SI conversion, calibration, pairing by counter, staleness, gaps,
 * tare, bad input.  Expected values come from the analytic inputs (units,
 * a permutation-structured calibration), not from the code under test. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "drivers/devices.h"
#include "suites.h"

static const char *DEV_DBC =
    "BO_ 16 JM: 12 J\n"
    " SG_ SEQ : 0|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ POS : 8|32@1- (0.001,0) [-360|360] \"deg\" C\n"
    " SG_ VEL : 40|16@1- (1,0) [-6000|6000] \"rpm\" C\n"
    " SG_ TAU : 56|16@1- (1,0) [-30000|30000] \"mNm\" C\n"
    "BO_ 32 FTA: 8 S\n"
    " SG_ SA : 0|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ G0 : 8|16@1- (1,0) [-30000|30000] \"\" C\n"
    " SG_ G1 : 24|16@1- (1,0) [-30000|30000] \"\" C\n"
    " SG_ G2 : 40|16@1- (1,0) [-30000|30000] \"\" C\n"
    "BO_ 33 FTB: 8 S\n"
    " SG_ SB : 0|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ G3 : 8|16@1- (1,0) [-30000|30000] \"\" C\n"
    " SG_ G4 : 24|16@1- (1,0) [-30000|30000] \"\" C\n"
    " SG_ G5 : 40|16@1- (1,0) [-30000|30000] \"\" C\n"
    "BO_ 48 TQ: 4 T\n"
    " SG_ T : 0|32@1- (2,0) [0|0] \"Nm\" C\n"
    "BO_ 64 UNUSED: 1 X\n"
    " SG_ U : 0|8@1+ (1,0) [0|0] \"\" C\n"
    "BO_ 80 DEAD: 2 X\n"
    " SG_ NT m1 : 8|8@1+ (1,0) [0|0] \"Nm\" C\n"
    "SIG_VALTYPE_ 48 T : 1;\n"
    "SG_MUL_VAL_ 80 NT nobody 1-1;\n";

static cd_dbc db;
static cd_devset *ds;
static const int P[6] = {2, 0, 1, 5, 3, 4};      /* w_r = d_r * g_P[r] */
static const double D[6] = {0.5, -0.25, 2.0, 0.01, 0.02, -0.03};

static void set(cd_sig_cfg *c, const char *m, const char *s, int64_t age)
{
	memset(c, 0, sizeof *c);
	strcpy(c->message, m);
	strcpy(c->signal, s);
	c->max_age_ns = age;
}

static void configs(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	memset(j, 0, sizeof *j);
	strcpy(j->name, "j1");
	set(&j->pos, "JM", "POS", 1000000);
	set(&j->vel, "JM", "VEL", 1000000);
	set(&j->tau, "JM", "TAU", 1000000);
	set(&j->seq, "JM", "SEQ", 0);
	memset(f, 0, sizeof *f);
	strcpy(f->name, "ft");
	const char *gm[6] = {"FTA", "FTA", "FTA", "FTB", "FTB", "FTB"};
	for (int k = 0; k < 6; k++) {
		char n[4] = {'G', (char)('0' + k), 0};
		set(&f->gauge[k], gm[k], n, 1000000);
		f->calib[k][P[k]] = D[k];
		f->bias[k] = 0.1 * k;
		f->zero[k] = 0;
	}
	f->zero[1] = 100; /* gauge 1 has an offset */
	set(&f->seq[0], "FTA", "SA", 0);
	set(&f->seq[1], "FTB", "SB", 0);
	memset(t, 0, sizeof *t);
	strcpy(t->name, "tq");
	set(&t->tau, "TQ", "T", 1000000);
	t->scale = -1;
	t->bias = 0.5;
}

static void setup(void)
{
	char err[256];
	ck_assert_int_eq(cd_dbc_parse(&db, DEV_DBC, strlen(DEV_DBC), "dev.dbc", err, sizeof err), 0);
	cd_joint_config j;
	cd_ft_config f;
	cd_torque_config t;
	configs(&j, &f, &t);
	const cd_devset_config dc = {.joint = &j, .n_joint = 1, .ft = &f, .n_ft = 1, .torque = &t, .n_torque = 1};
	int rc = cd_devset_init(&ds, &db, &dc, err, sizeof err);
	ck_assert_msg(rc == 0, "%s", err);
}

static void teardown(void)
{
	cd_devset_free(ds);
	cd_dbc_free(&db);
}

static void put16(uint8_t *d, int v)
{
	d[0] = (uint8_t)(v & 0xFF);
	d[1] = (uint8_t)((v >> 8) & 0xFF);
}

static cd_frame joint_frame(uint8_t seq, int32_t pos_mdeg, int16_t vel_rpm, int16_t tau_mnm, int64_t t)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = 16;
	f.len = 12;
	f.flags = CD_FRAME_FD | CD_FRAME_BRS;
	f.t_ns = t;
	f.data[0] = seq;
	uint32_t p = (uint32_t)pos_mdeg;
	for (int k = 0; k < 4; k++)
		f.data[1 + k] = (uint8_t)(p >> (8 * k));
	put16(f.data + 5, vel_rpm);
	put16(f.data + 7, tau_mnm);
	return f;
}

static cd_frame ft_frame(int part, uint8_t seq, const int g[3], int64_t t)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = part ? 33 : 32;
	f.len = 8;
	f.t_ns = t;
	f.data[0] = seq;
	for (int k = 0; k < 3; k++)
		put16(f.data + 1 + 2 * k, g[k]);
	return f;
}

START_TEST(joint_si)
{
	cd_frame f = joint_frame(1, 90000, 60, 1500, 1000000);
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_devset_update(ds, 1000000);
	cd_joint_sample s;
	ck_assert_int_eq(cd_devset_joint(ds, 0, &s), 0);
	ck_assert(fabs(s.q.v - M_PI / 2) < 1e-12);
	ck_assert(fabs(s.dq.v - 2 * M_PI) < 1e-12);
	ck_assert(fabs(s.tau.v - 1.5) < 1e-12);
	ck_assert(s.q.t_ns == 1000000);
	ck_assert_uint_eq(s.stale, 0);
	/* Out of range position (400 deg) is dropped and counted. */
	f = joint_frame(2, 400000, -60, -1500, 1100000);
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_devset_joint(ds, 0, &s);
	ck_assert(fabs(s.q.v - M_PI / 2) < 1e-12);
	ck_assert(fabs(s.dq.v + 2 * M_PI) < 1e-12);
	cd_dev_stats st;
	cd_devset_dev_stats(ds, CD_DEV_JOINT, 0, &st);
	ck_assert_uint_eq(st.out_of_range, 1);
	ck_assert_uint_eq(st.samples, 1);
}
END_TEST

START_TEST(staleness_and_gaps)
{
	cd_joint_sample s;
	cd_devset_update(ds, 500000);
	cd_devset_joint(ds, 0, &s);
	ck_assert_uint_eq(s.stale, 7); /* never received */
	cd_frame f = joint_frame(250, 1000, 1, 1, 1000000);
	cd_devset_feed(ds, &f);
	cd_devset_update(ds, 1900000);
	cd_devset_joint(ds, 0, &s);
	ck_assert_uint_eq(s.stale, 0);
	cd_devset_update(ds, 2000001); /* 1 ms + 1 ns old */
	cd_devset_joint(ds, 0, &s);
	ck_assert_uint_eq(s.stale, 7);
	cd_dev_stats st;
	cd_devset_dev_stats(ds, CD_DEV_JOINT, 0, &st);
	ck_assert_uint_eq(st.stale_events, 1);
	/* counters: 250 -> 252 (1 lost) -> 252 (repeat) -> 255 (2 lost) -> 0 (wrap) */
	const uint8_t seqs[4] = {252, 252, 255, 0};
	for (int k = 0; k < 4; k++) {
		f = joint_frame(seqs[k], 1000, 1, 1, 2100000 + k);
		cd_devset_feed(ds, &f);
	}
	cd_devset_update(ds, 2200000);
	cd_devset_joint(ds, 0, &s);
	ck_assert_uint_eq(s.stale, 0);
	cd_devset_dev_stats(ds, CD_DEV_JOINT, 0, &st);
	ck_assert_uint_eq(st.seq_gaps, 3);
	ck_assert_uint_eq(st.seq_repeats, 1);
}
END_TEST

static void expect_wrench(const cd_ft_sample *s, const int g[6], const double bias[6])
{
	const double zero[6] = {0, 100, 0, 0, 0, 0};
	for (int r = 0; r < 6; r++) {
		double want = D[r] * (g[P[r]] - zero[P[r]]) - bias[r];
		ck_assert_msg(fabs(s->w[r] - want) < 1e-9, "w[%d] = %.12g, want %.12g", r, s->w[r], want);
	}
}

START_TEST(ft_pairing)
{
	const double bias[6] = {0, 0.1, 0.2, 0.3, 0.4, 0.5};
	int g5[6] = {100, -200, 300, -400, 500, -600};
	int g7[6] = {7, 17, 27, 37, 47, 57};
	int g9[6] = {9000, 9100, 9200, 9300, 9400, 9500};
	cd_frame f;
	cd_ft_sample s;
	cd_dev_stats st;

	f = ft_frame(0, 5, g5, 1000), cd_devset_feed(ds, &f);
	cd_devset_ft(ds, 0, &s);
	ck_assert(s.t_ns == 0); /* half a pair is no sample */
	f = ft_frame(1, 5, g5 + 3, 2000), cd_devset_feed(ds, &f);
	cd_devset_ft(ds, 0, &s);
	ck_assert(s.t_ns == 2000);
	ck_assert_uint_eq(s.seq, 5);
	expect_wrench(&s, g5, bias);

	/* B(6) lost: A(6) is dropped when A(7) arrives, then A(7)+B(7) pair. */
	int junk[3] = {-1, -1, -1};
	f = ft_frame(0, 6, junk, 3000), cd_devset_feed(ds, &f);
	f = ft_frame(0, 7, g7, 4000), cd_devset_feed(ds, &f);
	f = ft_frame(1, 7, g7 + 3, 5000), cd_devset_feed(ds, &f);
	cd_devset_ft(ds, 0, &s);
	ck_assert_uint_eq(s.seq, 7);
	expect_wrench(&s, g7, bias);
	cd_devset_dev_stats(ds, CD_DEV_FT, 0, &st);
	ck_assert_uint_eq(st.torn, 1);
	ck_assert_uint_eq(st.samples, 2);

	/* A(8) lost: B(8) then A(9) do not mix; A(9)+B(9) pair. */
	f = ft_frame(1, 8, junk, 6000), cd_devset_feed(ds, &f);
	f = ft_frame(0, 9, g9, 7000), cd_devset_feed(ds, &f);
	cd_devset_ft(ds, 0, &s);
	ck_assert_uint_eq(s.seq, 7); /* still the old sample */
	f = ft_frame(1, 9, g9 + 3, 8000), cd_devset_feed(ds, &f);
	cd_devset_ft(ds, 0, &s);
	ck_assert_uint_eq(s.seq, 9);
	expect_wrench(&s, g9, bias);
	cd_devset_dev_stats(ds, CD_DEV_FT, 0, &st);
	ck_assert_uint_eq(st.torn, 2);
	ck_assert_uint_eq(st.samples, 3);
	ck_assert_uint_eq(st.seq_gaps, 2); /* 8 on FTA, 6 on FTB */
}
END_TEST

START_TEST(ft_tare)
{
	int g[6] = {1000, 2000, 3000, 4000, 5000, 6000};
	cd_frame f;
	cd_ft_sample s;
	ck_assert_int_eq(cd_devset_ft_tare(ds, 0, 3), 0);
	ck_assert(cd_devset_ft_taring(ds, 0));
	for (int k = 0; k < 3; k++) {
		f = ft_frame(0, (uint8_t)k, g, 1000 * k), cd_devset_feed(ds, &f);
		f = ft_frame(1, (uint8_t)k, g + 3, 1000 * k + 1), cd_devset_feed(ds, &f);
	}
	ck_assert(!cd_devset_ft_taring(ds, 0));
	double b[6];
	cd_devset_ft_bias(ds, 0, b);
	const double zero[6] = {0, 100, 0, 0, 0, 0};
	for (int r = 0; r < 6; r++)
		ck_assert(fabs(b[r] - D[r] * (g[P[r]] - zero[P[r]])) < 1e-9);
	f = ft_frame(0, 3, g, 5000), cd_devset_feed(ds, &f);
	f = ft_frame(1, 3, g + 3, 5001), cd_devset_feed(ds, &f);
	cd_devset_ft(ds, 0, &s);
	for (int r = 0; r < 6; r++)
		ck_assert(fabs(s.w[r]) < 1e-9);
}
END_TEST

START_TEST(torque_float_nan)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = 48;
	f.len = 4;
	f.t_ns = 10;
	float x = 1.25f;
	memcpy(f.data, &x, 4); /* little-endian host, Intel signal */
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_torque_sample s;
	cd_devset_torque(ds, 0, &s);
	ck_assert(fabs(s.tau.v - (-(1.25 * 2) - 0.5)) < 1e-12);
	x = NAN;
	memcpy(f.data, &x, 4);
	f.t_ns = 20;
	cd_devset_feed(ds, &f);
	cd_devset_torque(ds, 0, &s);
	ck_assert(s.tau.t_ns == 10); /* NaN dropped */
	cd_dev_stats st;
	cd_devset_dev_stats(ds, CD_DEV_TORQUE, 0, &st);
	ck_assert_uint_eq(st.non_finite, 1);
}
END_TEST

START_TEST(bad_frames_counted)
{
	cd_frame f = joint_frame(1, 0, 0, 0, 1);
	f.len = 8;
	f.flags = 0;
	ck_assert_int_eq(cd_devset_feed(ds, &f), -EPROTO); /* classic frame for an FD message */
	f.flags = CD_FRAME_FD;
	ck_assert_int_eq(cd_devset_feed(ds, &f), -EMSGSIZE); /* 8 of 12 bytes */
	f.id = 0x7F0;
	ck_assert_int_eq(cd_devset_feed(ds, &f), 0);
	f.id = 64;
	f.len = 1;
	f.flags = 0;
	ck_assert_int_eq(cd_devset_feed(ds, &f), 0);
	f.flags = CD_FRAME_ERR;
	ck_assert_int_eq(cd_devset_feed(ds, &f), -EPROTO);
	f.id = 32;
	f.flags = CD_FRAME_RTR;
	f.len = 8;
	ck_assert_int_eq(cd_devset_feed(ds, &f), -EPROTO);
	cd_devset_stats st;
	cd_devset_stats_get(ds, &st);
	ck_assert_uint_eq(st.frames, 6);
	ck_assert_uint_eq(st.bad_kind, 3);
	ck_assert_uint_eq(st.bad_len, 1);
	ck_assert_uint_eq(st.unknown_id, 1);
	ck_assert_uint_eq(st.unused_id, 1);
	ck_assert_uint_eq(st.used, 0);
	cd_joint_sample s;
	cd_devset_joint(ds, 0, &s);
	ck_assert(s.q.t_ns == 0);
}
END_TEST

static void init_fails(void (*mutate)(cd_joint_config *, cd_ft_config *, cd_torque_config *),
                       const char *want)
{
	cd_joint_config j;
	cd_ft_config f;
	cd_torque_config t;
	configs(&j, &f, &t);
	mutate(&j, &f, &t);
	cd_devset *x = NULL;
	char err[256];
	const cd_devset_config dc = {.joint = &j, .n_joint = 1, .ft = &f, .n_ft = 1, .torque = &t, .n_torque = 1};
	ck_assert_int_eq(cd_devset_init(&x, &db, &dc, err, sizeof err), -EINVAL);
	ck_assert_ptr_null(x);
	ck_assert_msg(strstr(err, want) != NULL, "got \"%s\", want \"%s\"", err, want);
}

static void m_nan(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)j, (void)t;
	f->calib[0][1] = NAN;
}
static void m_singular(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)j, (void)t;
	for (int k = 0; k < 6; k++)
		f->calib[5][k] = f->calib[4][k] = 0.0, f->calib[5][k] = 0.0;
	f->calib[5][P[4]] = 1.0;
	f->calib[4][P[4]] = 2.0; /* rows 4 and 5 parallel */
}
static void m_zero_row(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)j, (void)t;
	memset(f->calib[3], 0, sizeof f->calib[3]);
}
static void m_unit(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)f, (void)t;
	set(&j->pos, "JM", "VEL", 1000); /* rpm is not an angle */
}
static void m_signal(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)j, (void)t;
	set(&f->gauge[3], "FTB", "G9", 1000);
}
static void m_message(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)f, (void)t;
	set(&j->vel, "NOPE", "VEL", 1000);
}
static void m_age(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)f, (void)t;
	j->tau.max_age_ns = 0;
}
static void m_noseq(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)j, (void)t;
	memset(&f->seq[1], 0, sizeof f->seq[1]);
}
static void m_never(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)j, (void)f;
	set(&t->tau, "DEAD", "NT", 1000); /* its switch is not in the message */
}
static void m_dup(cd_joint_config *j, cd_ft_config *f, cd_torque_config *t)
{
	(void)f;
	strcpy(t->name, j->name);
}

START_TEST(config_errors)
{
	init_fails(m_nan, "ft: calibration[0][1] is not finite");
	init_fails(m_singular, "ft: calibration matrix is singular");
	init_fails(m_zero_row, "ft: calibration row 3 is all zero");
	init_fails(m_unit, "j1: pos: dev.dbc:4: signal 'VEL' of message 'JM' has unit 'rpm', which is not an "
	                   "angle contactd converts; expected one of: rad, mrad, urad");
	init_fails(m_signal, "ft: gauge[3]: signal 'G9' not in message 'FTB'");
	init_fails(m_message, "j1: vel: message 'NOPE' not in dev.dbc");
	init_fails(m_age, "j1: tau: max age must be > 0 ns");
	init_fails(m_noseq, "ft: gauges span 2 messages without a counter in each, so a sample window is needed");
	init_fails(m_dup, "j1: device name used twice");
	init_fails(m_never, "signal 'NT' of message 'DEAD' is never decoded (dev.dbc: see contactd-dbc show)");
}
END_TEST

START_TEST(units)
{
	ck_assert(cd_unit_si("deg", CD_Q_ANGLE) == M_PI / 180);
	ck_assert(cd_unit_si("rpm", CD_Q_ANG_VEL) == 2 * M_PI / 60);
	ck_assert(cd_unit_si("kN", CD_Q_FORCE) == 1000);
	ck_assert(cd_unit_si("Nm", CD_Q_ANGLE) == 0);
	ck_assert(cd_unit_si("whatever", CD_Q_GAUGE) == 1);
}
END_TEST

/* The kinds: names, counts and look-ups by kind, a name of another kind not
 * found, a value that is no kind refused. */
START_TEST(kinds)
{
	ck_assert_str_eq(cd_dev_kind_name(CD_DEV_JOINT), "joint");
	ck_assert_str_eq(cd_dev_kind_name(CD_DEV_FT), "ft");
	ck_assert_str_eq(cd_dev_kind_name(CD_DEV_TORQUE), "torque");
	ck_assert_str_eq(cd_dev_kind_name(CD_DEV_KINDS), "?");
	ck_assert_uint_eq(cd_devset_count(ds, CD_DEV_JOINT), 1);
	ck_assert_uint_eq(cd_devset_count(ds, CD_DEV_FT), 1);
	ck_assert_uint_eq(cd_devset_count(ds, CD_DEV_TORQUE), 1);
	ck_assert_uint_eq(cd_devset_count(ds, CD_DEV_KINDS), 0);
	ck_assert_int_eq(cd_devset_find(ds, CD_DEV_JOINT, "j1"), 0);
	ck_assert_int_eq(cd_devset_find(ds, CD_DEV_FT, "ft"), 0);
	ck_assert_int_eq(cd_devset_find(ds, CD_DEV_TORQUE, "tq"), 0);
	ck_assert_int_eq(cd_devset_find(ds, CD_DEV_FT, "j1"), -1);
	ck_assert_int_eq(cd_devset_find(ds, CD_DEV_KINDS, "j1"), -1);
	cd_dev_stats st;
	ck_assert_int_eq(cd_devset_dev_stats(ds, CD_DEV_TORQUE, 0, &st), 0);
	ck_assert_int_eq(cd_devset_dev_stats(ds, CD_DEV_TORQUE, 1, &st), -EINVAL);
	ck_assert_int_eq(cd_devset_dev_stats(ds, CD_DEV_KINDS, 0, &st), -EINVAL);
	/* A name of the longest length the model allows is a device's too. */
	cd_joint_config j;
	cd_ft_config f;
	cd_torque_config t;
	configs(&j, &f, &t);
	memset(j.name, 'a', CD_NAME_MAX - 1);
	j.name[CD_NAME_MAX - 1] = '\0';
	cd_devset *x;
	char err[256];
	const cd_devset_config dc = {.joint = &j, .n_joint = 1};
	ck_assert_msg(cd_devset_init(&x, &db, &dc, err, sizeof err) == 0, "%s", err);
	ck_assert_int_eq(cd_devset_find(x, CD_DEV_JOINT, j.name), 0);
	cd_devset_free(x);
}
END_TEST

Suite *suite_devices(void)
{
	Suite *s = suite_create("devices");
	TCase *tc = tcase_create("core");
	tcase_add_checked_fixture(tc, setup, teardown);
	tcase_add_test(tc, joint_si);
	tcase_add_test(tc, staleness_and_gaps);
	tcase_add_test(tc, ft_pairing);
	tcase_add_test(tc, ft_tare);
	tcase_add_test(tc, torque_float_nan);
	tcase_add_test(tc, bad_frames_counted);
	tcase_add_test(tc, config_errors);
	tcase_add_test(tc, units);
	tcase_add_test(tc, kinds);
	suite_add_tcase(s, tc);
	return s;
}
