/* Health state machine: each transition with its cause, against hand-written
 * sequences of evidence. */
#include <string.h>
#include "daemon/health.h"
#include "suites.h"

#define MAXAGE 375000

static cdd_health h;
static cdd_health_in in;

static void setup(void)
{
	cdd_health_cfg c;
	memset(&c, 0, sizeof c);
	c.njoints = 2;
	c.nsensors = 2;
	for (int i = 0; i < 2; i++) {
		c.joint_max_age_ns[i] = MAXAGE;
		c.sensor_max_age_ns[i] = MAXAGE;
	}
	c.recover_ticks = 3;
	c.sensor_settle_ticks = 10;
	c.init_grace_ticks = 20;
	c.init_timeout_ticks = 100;
	ck_assert_int_eq(cdd_health_init(&h, &c), 0);
	for (int i = 0; i < 2; i++) {
		in.joint_age_ns[i] = -1;
		in.joint_finite[i] = 1;
		in.sensor_age_ns[i] = -1;
		in.sensor_finite[i] = 1;
	}
}

static void fresh(void)
{
	for (int i = 0; i < 2; i++) {
		in.joint_age_ns[i] = 1000;
		in.sensor_age_ns[i] = 1000;
		in.joint_finite[i] = in.sensor_finite[i] = 1;
	}
}

/* Runs n ticks; returns the number of transitions and the last one in *last. */
static int run(int n, int64_t *tick, cdd_health_out *last)
{
	int tr = 0;
	for (int i = 0; i < n; i++) {
		cdd_health_out o;
		cdd_health_update(&h, &in, (*tick)++, &o);
		if (o.transition) {
			tr++;
			*last = o;
		}
	}
	return tr;
}

START_TEST(t_init_running_degraded_recover)
{
	setup();
	int64_t t = 0;
	cdd_health_out o;
	ck_assert_int_eq(run(10, &t, &o), 0);
	ck_assert_int_eq(h.state, CDD_STATE_INIT);
	fresh();
	ck_assert_int_eq(run(2, &t, &o), 0);             /* recover_ticks = 3 */
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.from, CDD_STATE_INIT);
	ck_assert_int_eq(o.tr.to, CDD_STATE_RUNNING);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_STARTED);
	ck_assert_int_eq(o.reset_observer, 1);
	ck_assert_int_eq(o.run_observer, 1);
	/* Sensor 1 falls silent. */
	in.sensor_age_ns[1] = MAXAGE + 1;
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_DEGRADED);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_SENSOR_STALE);
	ck_assert_int_eq(o.tr.index, 1);
	ck_assert_int_eq(o.tr.age_ns, MAXAGE + 1);
	ck_assert_int_eq(o.reset_observer, 0);
	ck_assert_int_eq(h.sensor_valid[1], 0);
	ck_assert_int_eq(h.sensor_valid[0], 1);
	ck_assert_int_eq(run(50, &t, &o), 0);             /* announced once */
	/* Sensor 0 too: announced while already DEGRADED. */
	in.sensor_finite[0] = 0;
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.from, CDD_STATE_DEGRADED);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_SENSOR_NONFINITE);
	ck_assert_int_eq(o.tr.index, 0);
	/* Both return: valid only after settling (10 ticks). */
	fresh();
	ck_assert_int_eq(run(9, &t, &o), 0);
	ck_assert_int_eq(h.state, CDD_STATE_DEGRADED);
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_RUNNING);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_SENSORS_RECOVERED);
	ck_assert_int_eq(h.transitions, 4);
}
END_TEST

START_TEST(t_fault_and_recovery)
{
	setup();
	int64_t t = 0;
	cdd_health_out o;
	fresh();
	run(5, &t, &o);
	ck_assert_int_eq(h.state, CDD_STATE_RUNNING);
	in.joint_age_ns[0] = MAXAGE * 2;
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_FAULT);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_JOINT_STALE);
	ck_assert_int_eq(o.tr.index, 0);
	ck_assert_int_eq(o.run_observer, 0);
	ck_assert_int_eq(run(20, &t, &o), 0);
	/* Non-finite joint data keeps it in FAULT. */
	fresh();
	in.joint_finite[1] = 0;
	ck_assert_int_eq(run(20, &t, &o), 0);
	ck_assert_int_eq(h.state, CDD_STATE_FAULT);
	fresh();
	ck_assert_int_eq(run(2, &t, &o), 0);
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_RUNNING);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_JOINTS_RECOVERED);
	ck_assert_int_eq(o.reset_observer, 1);
	/* A non-finite joint in DEGRADED goes to FAULT too, naming the joint. */
	in.sensor_age_ns[0] = -1;
	run(1, &t, &o);
	ck_assert_int_eq(h.state, CDD_STATE_DEGRADED);
	in.joint_finite[1] = 0;
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_JOINT_NONFINITE);
	ck_assert_int_eq(o.tr.index, 1);
	/* Back with sensor 0 still missing: FAULT -> DEGRADED. */
	in.joint_finite[1] = 1;
	ck_assert_int_eq(run(3, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_DEGRADED);
	ck_assert_int_eq(o.tr.index, 0);
}
END_TEST

START_TEST(t_init_timeouts)
{
	setup();
	int64_t t = 0;
	cdd_health_out o;
	/* Joints fresh, sensor 1 never: DEGRADED after the grace period. */
	fresh();
	in.sensor_age_ns[1] = -1;
	ck_assert_int_eq(run(19, &t, &o), 0);
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_DEGRADED);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_STARTED_DEGRADED);
	ck_assert_int_eq(o.tr.index, 1);
	ck_assert_int_eq(o.tr.age_ns, -1);
	/* No joint data at all: FAULT at the init timeout. */
	setup();
	t = 0;
	ck_assert_int_eq(run(99, &t, &o), 0);
	ck_assert_int_eq(run(1, &t, &o), 1);
	ck_assert_int_eq(o.tr.to, CDD_STATE_FAULT);
	ck_assert_int_eq(o.tr.cause, CDD_CAUSE_NO_JOINT_DATA);
	char buf[128];
	const char *jn[] = { "j1", "j2" };
	cdd_health_cause_text(&o.tr, jn, NULL, buf, sizeof buf);
	ck_assert_str_eq(buf, "no joint data for joint j1 within the init timeout (never received)");
}
END_TEST

START_TEST(t_cause_texts)
{
	cdd_transition tr = { .from = 1, .to = 2, .cause = CDD_CAUSE_SENSOR_STALE, .index = 2,
			      .age_ns = 2100000, .tick = 5 };
	const char *sn[] = { "base_ft", "ui_ft", "ee_ft" };
	char buf[128];
	cdd_health_cause_text(&tr, NULL, sn, buf, sizeof buf);
	ck_assert_str_eq(buf, "sensor ee_ft stale (age 2100 us)");
	ck_assert_str_eq(cdd_state_name(CDD_STATE_DEGRADED), "DEGRADED");
}
END_TEST

Suite *suite_health(void)
{
	Suite *s = suite_create("health");
	TCase *tc = tcase_create("health");
	tcase_add_test(tc, t_init_running_degraded_recover);
	tcase_add_test(tc, t_fault_and_recovery);
	tcase_add_test(tc, t_init_timeouts);
	tcase_add_test(tc, t_cause_texts);
	suite_add_tcase(s, tc);
	return s;
}
