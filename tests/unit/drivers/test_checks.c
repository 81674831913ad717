/* Device data checks (devices.h, "Data problems"): a status signal's fault
 * bits, values at their range ends, F/T gauges beyond their rated range,
 * frozen F/T gauges, joint position and
 * velocity that disagree, and a repeated counter that must not refresh a
 * sample. Each case is built from frames whose content says the answer (a set
 * bit, a rail value, identical gauges, a velocity with no motion). */
#include <math.h>
#include <string.h>

#include "drivers/can_bus.h"
#include "drivers/devices.h"
#include "suites.h"

/* One hub frame like the rig's: counter, status, a joint, six 20-bit gauges. */
static const char *HUB_DBC =
    "BO_ 256 HUB: 32 H\n"
    " SG_ SEQ : 0|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ STATUS : 8|8@1+ (1,0) [0|255] \"\" C\n"
    " SG_ POS : 16|32@1- (1E-07,0) [-4|4] \"rad\" C\n"
    " SG_ VEL : 48|24@1- (1E-06,0) [-5|5] \"rad/s\" C\n"
    " SG_ TAU : 72|24@1- (0.0001,0) [-200|200] \"Nm\" C\n"
    " SG_ G0 : 103|20@0- (1,0) [-524288|524287] \"\" C\n"
    " SG_ G1 : 115|20@0- (1,0) [-524288|524287] \"\" C\n"
    " SG_ G2 : 143|20@0- (1,0) [-524288|524287] \"\" C\n"
    " SG_ G3 : 155|20@0- (1,0) [-524288|524287] \"\" C\n"
    " SG_ G4 : 183|20@0- (1,0) [-524288|524287] \"\" C\n"
    " SG_ G5 : 195|20@0- (1,0) [-524288|524287] \"\" C\n";

static cd_dbc db;
static cd_devset *ds;
static const cd_dbc_message *hub;

static void sig(cd_sig_cfg *c, const char *s, int64_t age)
{
	memset(c, 0, sizeof *c);
	strcpy(c->message, "HUB");
	strcpy(c->signal, s);
	c->max_age_ns = age;
}

/* Joint and F/T on one hub with every check on: fault bit 0 for the joint,
 * bit 1 for the sensor, bit 7 (hub lost sync) for both; gauges saturated
 * within 100 counts of their rail, beyond their rated range past 300 000
 * counts; stuck after 20 ms; position/velocity
 * tolerance 5 mrad over a 10 ms memory. */
static void setup(void)
{
	char err[256];
	ck_assert_int_eq(cd_dbc_parse(&db, HUB_DBC, strlen(HUB_DBC), "hub.dbc", err, sizeof err), 0);
	hub = cd_dbc_find_message(&db, "HUB");
	cd_joint_config j;
	memset(&j, 0, sizeof j);
	strcpy(j.name, "j1");
	sig(&j.pos, "POS", 1000000);
	sig(&j.vel, "VEL", 1000000);
	sig(&j.tau, "TAU", 1000000);
	sig(&j.seq, "SEQ", 0);
	sig(&j.chk.status, "STATUS", 0);
	j.chk.fault_mask = 0x81;
	j.chk.saturation = true;
	j.chk.pv_tolerance = 0.005;
	j.chk.pv_window_ns = 10000000;
	j.chk.pv_period_ns = 125000;   /* the hub's 8 kHz */
	cd_ft_config f;
	memset(&f, 0, sizeof f);
	strcpy(f.name, "ft");
	for (int k = 0; k < 6; k++) {
		char n[4] = { 'G', (char)('0' + k), 0 };
		sig(&f.gauge[k], n, 1000000);
		f.calib[k][k] = 0.01;
	}
	sig(&f.chk.status, "STATUS", 0);
	f.chk.fault_mask = 0x82;
	f.chk.saturation = true;
	f.chk.sat_margin = 100;
	f.chk.stuck_ns = 20000000;
	f.chk.gauge_limit = 300000;
	const cd_devset_config dc = {.joint = &j, .n_joint = 1, .ft = &f, .n_ft = 1};
	int rc = cd_devset_init(&ds, &db, &dc, err, sizeof err);
	ck_assert_msg(rc == 0, "%s", err);
}

static void teardown(void)
{
	cd_devset_free(ds);
	cd_dbc_free(&db);
}

/* A hub frame received at t; its counter advances by one per frame. */
static int counter;
static void feed(int64_t t, int status, double q, double qd, const double g[6])
{
	double v[11] = { (double)(counter++ % 256), status, q, qd, 1.0 };
	for (int k = 0; k < 6; k++)
		v[5 + k] = g[k];
	cd_frame f;
	ck_assert_int_eq(cd_dbc_encode(hub, &db, v, true, &f), 0);
	f.t_ns = t;
	ck_assert_int_eq(cd_devset_feed(ds, &f), 1);
	cd_devset_update(ds, t);
}

static cd_joint_sample J(void)
{
	cd_joint_sample s;
	cd_devset_joint(ds, 0, &s);
	return s;
}

static cd_ft_sample F(void)
{
	cd_ft_sample s;
	cd_devset_ft(ds, 0, &s);
	return s;
}

/* Gauges with noise of a few counts (a real sensor's floor). */
static void noisy(int k, double g[6])
{
	for (int i = 0; i < 6; i++)
		g[i] = 1000.0 * i + (double)((k * 7 + i * 3) % 5) - 2.0;
}

START_TEST(status_bits)
{
	double g[6];
	noisy(0, g);
	feed(1000000000, 0x00, 0.1, 0, g);
	ck_assert_uint_eq(J().problem, CD_DEV_OK);
	ck_assert_uint_eq(F().problem, CD_DEV_OK);
	/* Bit 1: the sensor's fault, not the joint's. */
	noisy(1, g);
	feed(1000125000, 0x02, 0.1, 0, g);
	ck_assert_uint_eq(J().problem, CD_DEV_OK);
	ck_assert_uint_eq(F().problem, CD_DEV_FAULT_BITS);
	ck_assert_uint_eq(F().status_bits, 0x02);
	/* Every bit (a hub reporting 0xFF): both, with only their own bits. */
	noisy(2, g);
	feed(1000250000, 0xFF, 0.1, 0, g);
	ck_assert_uint_eq(J().problem, CD_DEV_FAULT_BITS);
	ck_assert_uint_eq(J().status_bits, 0x81);
	ck_assert_uint_eq(F().status_bits, 0x82);
	/* Clear again; the joint's bit 2 belongs to nobody here. */
	noisy(3, g);
	feed(1000375000, 0x04, 0.1, 0, g);
	ck_assert_uint_eq(J().problem, CD_DEV_OK);
	ck_assert_uint_eq(F().problem, CD_DEV_OK);
	cd_dev_stats st;
	cd_devset_dev_stats(ds, CD_DEV_FT, 0, &st);
	ck_assert_uint_eq(st.fault_events, 1);
}
END_TEST

START_TEST(saturation)
{
	double g[6];
	noisy(0, g);
	feed(1000000000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OK);
	/* At the 20-bit rail, and within the 100-count margin of the other one. */
	g[3] = 524287;
	feed(1000125000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_SATURATED);
	noisy(2, g);
	g[0] = -524288 + 99;
	feed(1000250000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_SATURATED);
	/* Outside the margin: not saturated, though far beyond the rated range. */
	g[0] = -524288 + 101;
	feed(1000375000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OVER_RANGE);
	/* The joint's velocity at the end of its DBC range (no margin for it). */
	feed(1000500000, 0, 0.1, 5.0, g);
	ck_assert_uint_eq(J().problem, CD_DEV_SATURATED);
	feed(1000625000, 0, 0.1 + 5.0 * 125e-6, 4.99, g);
	ck_assert_uint_eq(J().problem, CD_DEV_OK);
}
END_TEST

/* A gauge past the counts a rated load gives, short of the rail: beyond its
 * rated range at that sample, whichever way; back within it, fine again. */
START_TEST(rated_range)
{
	double g[6];
	noisy(0, g);
	g[2] = 300000;   /* at the limit: still a load the sensor is rated for */
	feed(1000000000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OK);
	g[2] = 524287 - 600;   /* outside the 100-count saturation margin */
	feed(1000125000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OVER_RANGE);
	noisy(2, g);
	g[5] = -300001;
	feed(1000250000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OVER_RANGE);
	/* At the rail it is saturation, the more telling of the two. */
	g[5] = -524288;
	feed(1000375000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_SATURATED);
	noisy(4, g);
	feed(1000500000, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OK);
	cd_dev_stats st;
	cd_devset_dev_stats(ds, CD_DEV_FT, 0, &st);
	ck_assert_uint_eq(st.fault_events, 1);
	ck_assert_uint_eq(J().problem, CD_DEV_OK);
}
END_TEST

START_TEST(stuck_gauges)
{
	double g[6];
	int64_t t = 1000000000;
	/* 100 ms of noisy gauges: never stuck. */
	for (int k = 0; k < 800; k++, t += 125000) {
		noisy(k, g);
		feed(t, 0, 0.1, 0, g);
		ck_assert_uint_eq(F().problem, CD_DEV_OK);
	}
	/* The hub freezes: same counts, counter still advancing. */
	int first = -1;
	for (int k = 0; k < 400; k++, t += 125000) {
		feed(t, 0, 0.1, 0, g);
		if (first < 0 && F().problem == CD_DEV_STUCK)
			first = k;
	}
	/* Declared once 20 ms have passed since the last change (the 160th
	 * identical sample), not before. */
	ck_assert_int_eq(first, 159);
	noisy(1, g);
	feed(t, 0, 0.1, 0, g);
	ck_assert_uint_eq(F().problem, CD_DEV_OK);
}
END_TEST

START_TEST(position_velocity)
{
	double g[6];
	int64_t t = 1000000000;
	double q = -1.0;
	/* 1 s of consistent motion: q integrates qd (a sine in velocity). */
	for (int k = 0; k < 8000; k++, t += 125000) {
		double tt = k * 125e-6, qd = 2.0 * sin(6.0 * tt);
		q = -1.0 + (2.0 / 6.0) * (1.0 - cos(6.0 * tt));
		noisy(k, g);
		feed(t, 0, q, qd, g);
		ck_assert_msg(J().problem == CD_DEV_OK, "tick %d: problem %d", k, J().problem);
	}
	/* A velocity of 4.9 rad/s while the position does not move. */
	int first = -1;
	for (int k = 0; k < 80; k++, t += 125000) {
		noisy(k, g);
		feed(t, 0, q, 4.9, g);
		if (first < 0 && J().problem == CD_DEV_PV_MISMATCH)
			first = k;
	}
	/* 5 mrad of disagreement builds up in about 1 ms at 4.9 rad/s. */
	ck_assert_msg(first >= 4 && first <= 12, "mismatch after %d samples", first);
	/* Consistent again: cleared once the memory has decayed below half. */
	for (int k = 0; k < 800; k++, t += 125000) {
		noisy(k, g);
		feed(t, 0, q, 0.0, g);
	}
	ck_assert_uint_eq(J().problem, CD_DEV_OK);
}
END_TEST

/* Receive stamps that jitter by up to 1 ms, a 50 ms stall after which the
 * queued frames arrive 1 us apart, and one after which they share a stamp
 * (the user-mode kernel's bed does this): the data is consistent, so no
 * disagreement (the period is the sender's, counted by the frame counter). */
START_TEST(position_velocity_jitter)
{
	double g[6];
	int64_t t0 = 1000000000;
	for (int k = 0; k < 16000; k++) {
		double tt = k * 125e-6, qd = 2.6 * sin(3.0 * tt);
		double q = -1.0 + (2.6 / 3.0) * (1.0 - cos(3.0 * tt));
		int64_t stamp = t0 + 125000LL * k + ((k * 7919) % 2001 - 1000) * 1000LL;
		if (k >= 8000 && k < 8400)   /* delivered late, in one burst */
			stamp = t0 + 125000LL * 8400 + (k - 8000) * 1000LL;
		if (k >= 12000 && k < 12400) /* a burst that shares one stamp (a coarse clock) */
			stamp = t0 + 125000LL * 12400 - 2000000;
		noisy(k, g);
		feed(stamp, 0, q, qd, g);
		ck_assert_msg(J().problem == CD_DEV_OK, "sample %d: problem %d", k, J().problem);
	}
}
END_TEST

START_TEST(repeated_counter_is_not_fresh)
{
	double g[6];
	noisy(0, g);
	double v[11] = { 7, 0, 0.1, 0, 1.0 };
	cd_frame f;
	ck_assert_int_eq(cd_dbc_encode(hub, &db, v, true, &f), 0);
	f.t_ns = 1000000000;
	cd_devset_feed(ds, &f);
	/* The same frame (counter 7) again and again for 2 ms: the sample's time
	 * stays that of the first, so it goes stale after its 1 ms. */
	for (int k = 1; k <= 16; k++) {
		f.t_ns = 1000000000 + 125000LL * k;
		cd_devset_feed(ds, &f);
	}
	cd_devset_update(ds, 1000000000 + 125000LL * 16);
	ck_assert_uint_eq(J().stale, 7);
	ck_assert(J().q.t_ns == 1000000000);
	cd_dev_stats st;
	cd_devset_dev_stats(ds, CD_DEV_JOINT, 0, &st);
	ck_assert_uint_eq(st.seq_repeats, 16);
}
END_TEST

static void init_fails(void (*mod)(cd_joint_config *), const char *want)
{
	char err[256];
	cd_joint_config j;
	memset(&j, 0, sizeof j);
	strcpy(j.name, "j1");
	sig(&j.pos, "POS", 1000000);
	sig(&j.vel, "VEL", 1000000);
	mod(&j);
	cd_devset *d = NULL;
	ck_assert_int_lt(cd_devset_init(&d, &db, &(cd_devset_config){.joint = &j, .n_joint = 1}, err, sizeof err), 0);
	ck_assert_msg(strstr(err, want), "got '%s', want '%s'", err, want);
}
static void m_mask_only(cd_joint_config *j) { j->chk.fault_mask = 1; }
static void m_no_mask(cd_joint_config *j) { sig(&j->chk.status, "STATUS", 0); }
static void m_pv_window(cd_joint_config *j) { j->chk.pv_tolerance = 0.01; }
static void m_margin(cd_joint_config *j) { j->chk.saturation = true, j->chk.sat_margin = 1e9; }

START_TEST(config_errors)
{
	init_fails(m_mask_only, "j1: fault bits given without a status signal");
	init_fails(m_no_mask, "j1: status signal 'STATUS' without fault bits");
	init_fails(m_pv_window, "j1: position/velocity check needs a tolerance >= 0 and a window > 0");
	init_fails(m_margin, "j1: vel: saturation margin 1e+09 leaves nothing");
}
END_TEST

/* Receive stamps onto CLOCK_MONOTONIC, with the clocks injected: a wall-clock
 * step is seen, counted and followed; a stamp from before a backwards step
 * maps to the future and is counted, never to an age the data does not have. */
START_TEST(clock_mapping)
{
	const int64_t S = 1000000000;
	cd_clockmap m = { 0 };
	ck_assert_int_eq(cd_clockmap_check(&m, 1000 * S, 10 * S), 0);
	/* A frame received 1 ms before the drain. */
	ck_assert(cd_clockmap_to_mono(&m, 1000 * S - 1000000, 10 * S) == 10 * S - 1000000);
	/* NTP slewing: 50 us over 1 s is no step. */
	ck_assert_int_eq(cd_clockmap_check(&m, 1001 * S + 50000, 11 * S), 0);
	ck_assert_uint_eq(m.steps, 0);
	/* The wall clock is set 10 s back. */
	ck_assert_int_eq(cd_clockmap_check(&m, 991 * S + 2000000, 11 * S + 2000000), 1);
	ck_assert_uint_eq(m.steps, 1);
	/* New stamps map where they belong ... */
	ck_assert(cd_clockmap_to_mono(&m, 991 * S + 1000000, 11 * S + 2000000) == 11 * S + 1000000);
	/* ... one taken before the step would be 10 s in the future: counted,
	 * and taken as received now, not as older or newer than it can be. */
	ck_assert(cd_clockmap_to_mono(&m, 1001 * S + 1500000, 11 * S + 2000000) == 11 * S + 2000000);
	ck_assert_uint_eq(m.future, 1);
}
END_TEST

Suite *suite_checks(void)
{
	Suite *s = suite_create("checks");
	TCase *tc = tcase_create("checks");
	tcase_add_checked_fixture(tc, setup, teardown);
	tcase_add_test(tc, status_bits);
	tcase_add_test(tc, saturation);
	tcase_add_test(tc, rated_range);
	tcase_add_test(tc, stuck_gauges);
	tcase_add_test(tc, position_velocity);
	tcase_add_test(tc, position_velocity_jitter);
	tcase_add_test(tc, repeated_counter_is_not_fresh);
	tcase_add_test(tc, config_errors);
	tcase_add_test(tc, clock_mapping);
	suite_add_tcase(s, tc);
	return s;
}
