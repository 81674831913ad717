/* Bad sensor data must never become a contact while the
 * state says RUNNING. Each case replays a robot at rest whose F/T gauges carry
 * their load (synth.h, loaded) until one fault is injected at tick 2000:
 *   - the tool hub reports every fault bit (0xFF) and zeroed gauges;
 *   - the tool hub freezes (gauges stuck, counter advancing);
 *   - a flange gauge sits at its 20-bit rail;
 *   - joint 4 reports 4.9 rad/s for 10 ms while its position does not move;
 *   - a flange gauge off by 20 000 counts for two frames (the detection
 *     path's median of three removes one bad sample, not two);
 *   - a flange (or base) gauge near its rail, 600 counts short of it: outside
 *     saturation_margin, far beyond what any rated load gives.
 * Each is first run with its check switched off in the configuration (the
 * negative control: a phantom contact, or a blind sensor, while RUNNING, as
 * before the checks existed), then with config/rig.yaml as it is: the sensor
 * or joint is invalid, the state leaves RUNNING naming it, and no contact is
 * reported on what it feeds. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "suites.h"
#include "synth.h"

typedef struct {
	cdd_loop *L;
	int ntr;
	cdd_transition tr[16];
	int8_t state[6000];
	uint32_t active[6000];
	double fmax_ee_running;      /* largest ee_ft contact force reported while RUNNING, after the fault */
	int contacts_running_after;  /* ticks after the fault with a contact reported in RUNNING */
	int fault_tick;
	int onset_ee;                /* first tick from the fault on with a contact on ee_ft (-1 none) */
	int seg_active_after;        /* segments with a contact reported at some tick after the fault */
	uint64_t held;               /* ticks the cross-check held segments (a parent lagging) */
} capture;

static void drain(void *arg)
{
	capture *c = arg;
	const cdd_record *r;
	while ((r = cdd_ring_peek(&c->L->ring))) {
		if (r->tick < 6000) {
			c->state[r->tick] = r->state;
			c->active[r->tick] = r->contacts_active;
		}
		if (r->has_transition && c->ntr < 16)
			c->tr[c->ntr++] = r->tr;
		if (r->tick >= c->fault_tick) {
			c->seg_active_after |= (int)r->contacts_active;
			if (c->onset_ee < 0 && (r->contacts_active & (1u << 2)))
				c->onset_ee = (int)r->tick;
		}
		if (r->tick >= c->fault_tick && r->state == CDD_STATE_RUNNING && r->contacts_active) {
			c->contacts_running_after++;
			if (r->contacts_active & (1u << 2)) {
				const double *w = r->out.contacts.contact[2].wrench;
				double f = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
				if (f > c->fmax_ee_running)
					c->fmax_ee_running = f;
			}
		}
		cdd_ring_release(&c->L->ring);
	}
	/* Events too, so the ring never fills (they are checked elsewhere). */
	cdd_event e;
	while (cdd_ring_pop(&c->L->ev, &e) == 0)
		;
}

/* config/rig.yaml with each edit {from, to, ..., NULL} applied to every
 * occurrence of `from` (NULL: as it is). */
static void config(const char *const *edits, char *yaml, size_t len)
{
	char cwd[PATH_MAX], a[PATH_MAX + 64], b[PATH_MAX], dir[] = "/tmp/cdd-bad-XXXXXX";
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(yaml, len, "%s/rig.yaml", dir);
	FILE *in = fopen("config/rig.yaml", "r");
	fseek(in, 0, SEEK_END);
	long n = ftell(in);
	rewind(in);
	char *text = malloc((size_t)n + 1);
	ck_assert_int_eq(fread(text, 1, (size_t)n, in), (size_t)n);
	text[n] = 0;
	fclose(in);
	for (int e = 0; edits && edits[e]; e += 2) {
		ck_assert_msg(strstr(text, edits[e]), "'%s' not in rig.yaml", edits[e]);
		char *q;
		size_t from = 0;
		while ((q = strstr(text + from, edits[e]))) {
			size_t a = (size_t)(q - text), fl = strlen(edits[e]), tl = strlen(edits[e + 1]);
			char *t = malloc(strlen(text) - fl + tl + 1);
			memcpy(t, text, a);
			memcpy(t + a, edits[e + 1], tl);
			strcpy(t + a + tl, q + fl);
			free(text);
			text = t;
			from = a + tl;   /* the replacement may contain what it replaced */
		}
	}
	FILE *out = fopen(yaml, "w");
	fputs(text, out);
	fclose(out);
	free(text);
	const char *f[] = { "rig.urdf", "rig.dbc" };
	for (int i = 0; i < 2; i++) {
		snprintf(a, sizeof a, "%s/config/%s", cwd, f[i]);
		snprintf(b, sizeof b, "%s/%s", dir, f[i]);
		ck_assert_int_eq(symlink(a, b), 0);
	}
}

static capture cap;
/* The negative control of the cross-check's wait for a lagging parent: every
 * tick counts, the parent's sample however old (what the check did before
 * it waited). */
static int unwindowed;

static void run(const synth_opts *o, const char *const *edits)
{
	char yaml[128], err[1024];
	config(edits, yaml, sizeof yaml);
	ck_assert_msg(synth_log("/tmp/cdd-bad.log", o, err, sizeof err) == 0, "%s", err);
	static cdd_config cfg;
	static cdd_loop L;
	cd_model *model = NULL;
	ck_assert_msg(cdd_config_load(yaml, &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load(yaml, &model, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0, "%s", err);
	if (unwindowed)
		L.cross.lag_ns = INT64_MAX / 2;
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-bad.log", err, sizeof err) == 0, "%s", err);
	memset(&cap, 0, sizeof cap);
	cap.L = &L;
	cap.fault_tick = 2000;
	cap.onset_ee = -1;
	cdd_loop_run_offline(&L, drain, &cap);
	cap.held = L.cross_held;
	cdd_loop_free(&L);
	cd_model_free(model);
	/* Before the fault: RUNNING, nothing in contact (the gauges carry their load). */
	for (int k = 100; k < 2000; k++) {
		ck_assert_msg(cap.state[k] == CDD_STATE_RUNNING, "tick %d: state %d before the fault", k, cap.state[k]);
		ck_assert_msg(cap.active[k] == 0, "tick %d: contacts 0x%x before the fault", k, cap.active[k]);
	}
}

/* The first transition after the fault. */
static const cdd_transition *after_fault(void)
{
	for (int i = 0; i < cap.ntr; i++)
		if (cap.tr[i].tick >= 2000)
			return &cap.tr[i];
	return NULL;
}

static synth_opts base(void)
{
	synth_opts o = synth_defaults(4000);
	o.loaded = 1;
	return o;
}

START_TEST(t_fault_bits_real)
{
	synth_opts o = base();
	o.status_from = 2000;
	o.tool_status = 0xFF;
	o.zero_from = 2000;
	const char *const off[] = { "      status: TOOL_HUB.TOOL_STATUS\n      fault_bits: 0x82\n", "",
				    "      status: TOOL_HUB.TOOL_STATUS\n      fault_bits: 0x81\n", "",
				    /* zeroed gauges are also frozen: that check would catch them in 20 ms;
				       and base_ft does not see their change */
				    "      stuck_ms: 20\n", "      stuck_ms: 0\n", "  cross_check: true\n", "  cross_check: false\n",
				    NULL };
	run(&o, off);
	ck_assert_msg(cap.contacts_running_after > 0 && cap.fmax_ee_running > 3.0,
		      "negative control: zeroed gauges with fault bits give a %.1f N contact in RUNNING", cap.fmax_ee_running);
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->cause == CDD_CAUSE_SENSOR_FAULT &&
		      t->problem == CDD_PROB_FAULT_BITS && t->tick <= 2001, "DEGRADED at once, naming the fault bits");
	ck_assert_int_eq(cap.contacts_running_after, 0);
	for (int k = 2000; k < 4000; k++)
		ck_assert_msg(!(cap.active[k] & ((1u << 1) | (1u << 2))), "tick %d: contact on the tool hub's segments", k);
}
END_TEST

START_TEST(t_frozen)
{
	synth_opts o = base();
	o.freeze_from = 2000;
	const char *const off[] = { "      stuck_ms: 20\n", "      stuck_ms: 0\n", NULL };
	run(&o, off);
	ck_assert_msg(cap.state[3999] == CDD_STATE_RUNNING && after_fault() == NULL,
		      "negative control: a frozen hub passes for RUNNING");
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	/* 20 ms of identical gauges, then DEGRADED. */
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_STUCK, "DEGRADED naming the stuck sensor");
	ck_assert_msg(t->tick >= 2000 + 159 && t->tick <= 2000 + 170, "stuck after 20 ms (tick %lld)", (long long)t->tick);
	for (int k = (int)t->tick; k < 4000; k++)
		ck_assert_int_ne(cap.state[k], CDD_STATE_RUNNING);
}
END_TEST

START_TEST(t_saturated)
{
	synth_opts o = base();
	o.rail_from = 2000;
	/* The rail is also beyond the rated range, and base_ft does not see it:
	 * those checks off too. */
	const char *const off[] = { "      fault_bits: 0x81\n      saturation_margin: 500\n",
				    "      fault_bits: 0x81\n      saturation: false\n",
				    "      gauge_limit: 375000\n", "", "  cross_check: true\n", "  cross_check: false\n", NULL };
	run(&o, off);
	ck_assert_msg(cap.fmax_ee_running > 500, "negative control: a gauge at its rail gives a %.0f N contact in RUNNING",
		      cap.fmax_ee_running);
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_SATURATED && t->tick <= 2001,
		      "DEGRADED at once, naming the saturation");
	ck_assert_int_eq(cap.contacts_running_after, 0);
	ck_assert(cap.fmax_ee_running == 0);
}
END_TEST

START_TEST(t_velocity_glitch)
{
	synth_opts o = base();
	o.glitch_from = 2000;
	o.glitch_ticks = 80;
	o.glitch_qd = 4.9;
	const char *const off[] = { "torque: SHOULDER_HUB.J4_TAU, max_age_us: 375,",
				    "torque: SHOULDER_HUB.J4_TAU, max_age_us: 375, pv_tolerance: 0, accel_limit: 0,",
				    NULL };
	run(&o, off);
	ck_assert_msg(cap.contacts_running_after > 0, "negative control: the velocity glitch gives a contact in RUNNING");
	/* The leaky sum alone needs a few samples; the detection residuals see
	 * the glitch within one tick. */
	const char *const sum_only[] = { "torque: SHOULDER_HUB.J4_TAU, max_age_us: 375,",
					 "torque: SHOULDER_HUB.J4_TAU, max_age_us: 375, accel_limit: 0,", NULL };
	run(&o, sum_only);
	ck_assert_msg(after_fault() && after_fault()->to == CDD_STATE_FAULT, "the sum alone faults");
	ck_assert_msg(cap.contacts_running_after > 0, "the sum alone is too slow for the detection residuals");
	/* The acceleration limit alone catches it at its first sample. */
	const char *const acc_only[] = { "torque: SHOULDER_HUB.J4_TAU, max_age_us: 375,",
					 "torque: SHOULDER_HUB.J4_TAU, max_age_us: 375, pv_tolerance: 0,", NULL };
	run(&o, acc_only);
	ck_assert_msg(after_fault() && after_fault()->problem == CDD_PROB_PV && after_fault()->tick <= 2001,
		      "the acceleration limit alone faults at the glitch's first sample");
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_FAULT && t->cause == CDD_CAUSE_JOINT_FAULT && t->problem == CDD_PROB_PV &&
		      t->index == 3, "FAULT naming panda_joint4's position/velocity");
	ck_assert_msg(t->tick <= 2001, "at the glitch's first sample (tick %lld)", (long long)t->tick);
	ck_assert_int_eq(cap.contacts_running_after, 0);
}
END_TEST


/* The glitch: ee_ft's gauge 2 off by 20 000 counts for two frames, a 49 N
 * step in its reading that base_ft, above it, and the joints never see. */
static synth_opts gauge_glitch(void)
{
	synth_opts o = base();
	o.gglitch_from = 2000;
	o.gglitch_ticks = 2;
	o.gauge_glitch = 2;
	o.gglitch_counts = 20000;
	return o;
}

static const char *const no_cross[] = { "  cross_check: true\n", "  cross_check: false\n", NULL };
static const char *const no_limit[] = { "      gauge_limit: 375000\n", "", NULL };
static const char *const no_checks[] = { "  cross_check: true\n", "  cross_check: false\n",
					 "      gauge_limit: 375000\n", "", NULL };

/* A real push on the tool the size of the phantom, a step at the fault's
 * tick, as the model says it loads ee_ft, base_ft and the joints: detected
 * at the same tick with the checks as without them (edits: what turns them
 * off), the state RUNNING throughout. */
static void real_push_unchanged(double newtons, const char *const *off)
{
	synth_opts o = base();
	o.push_from = 2000;
	o.push_w[2] = newtons;
	run(&o, off);
	int onset_off = cap.onset_ee;
	ck_assert_msg(onset_off >= 2000 && onset_off <= 2010, "the %.0f N push is detected without the checks (tick %d)",
		      newtons, onset_off);
	run(&o, NULL);
	ck_assert_msg(cap.onset_ee == onset_off, "the push detected at tick %d with the checks, %d without", cap.onset_ee,
		      onset_off);
	ck_assert_msg(after_fault() == NULL && cap.state[3999] == CDD_STATE_RUNNING, "RUNNING throughout the push");
	ck_assert_msg(!(cap.seg_active_after & 1), "the push is on the tool, not on the arm");
	ck_assert_msg(cap.fmax_ee_running > 0.8 * newtons && cap.fmax_ee_running < 1.2 * newtons,
		      "the push reported as %.1f N", cap.fmax_ee_running);
}

START_TEST(t_gauge_glitch)
{
	synth_opts o = gauge_glitch();
	run(&o, no_cross);
	ck_assert_msg(cap.contacts_running_after > 0 && cap.fmax_ee_running > 5,
		      "negative control: the two-frame glitch gives a %.1f N contact in RUNNING", cap.fmax_ee_running);
	ck_assert_msg(cap.seg_active_after & 1, "negative control: and its mirror image on the arm");
	int onset = cap.onset_ee;
	fprintf(stderr, "badsensor: two-frame glitch without the cross-check: %.1f N on ee_ft from tick %d, segments 0x%x\n",
		cap.fmax_ee_running, onset, (unsigned)cap.seg_active_after);
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->cause == CDD_CAUSE_SENSOR_FAULT &&
		      t->problem == CDD_PROB_UNSEEN && t->index == 2,
		      "DEGRADED naming ee_ft as not seen by the sensor above it");
	/* Flagged at the step the phantom would have been detected (its
	 * segments suppressed from then on), DEGRADED at the next tick. */
	ck_assert_msg(t->tick <= onset + 1, "DEGRADED at tick %lld, the phantom was detected at %d", (long long)t->tick,
		      onset);
	ck_assert_int_eq(cap.contacts_running_after, 0);
	ck_assert_int_eq(cap.seg_active_after, 0);
	/* Valid again after sensor_settle_ms of agreement. */
	ck_assert_msg(cap.state[3999] == CDD_STATE_RUNNING, "RUNNING again after the glitch");
}
END_TEST

START_TEST(t_gauge_glitch_real_push)
{
	real_push_unchanged(49.0, no_cross);
}
END_TEST

/* A real 49 N push on the tool while the base hub's bus lags: its frames of
 * the push's first two ticks come together at the third (still within
 * max_age_us, so fresh). Until then base_ft, above ee_ft, has not seen the
 * push, and its segment shows the mirror image of ee_ft's exactly as for a
 * fault of ee_ft. The cross-check waits for the parent to catch up: the push
 * is a contact on the tool a hold's few ticks later than without the lag,
 * the state RUNNING throughout, and the segments reported are those
 * reported with the check off (the lag's own mirror on the arm included:
 * the check neither adds nor hides a contact). The negative control counts every tick, however old the
 * parent's sample: the push is taken for ee_ft's fault. */
static synth_opts push_parent_late(void)
{
	synth_opts o = base();
	o.push_from = 2000;
	o.push_w[2] = 49.0;
	o.late_msg = 0;
	o.late_from = 2000;
	o.late_ticks = 2;
	return o;
}

START_TEST(t_cross_check_waits_for_a_late_parent)
{
	synth_opts o = push_parent_late();
	unwindowed = 1;
	run(&o, NULL);
	unwindowed = 0;
	const cdd_transition *t = after_fault();
	fprintf(stderr, "badsensor: push with base_ft 2 ticks late, every tick counted: %s at tick %lld\n",
		t && t->problem == CDD_PROB_UNSEEN ? "ee_ft taken for a fault" : "no fault",
		t ? (long long)t->tick : -1LL);
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_UNSEEN && t->index == 2,
		      "negative control: counting the ticks the parent had not reported takes the push for ee_ft's fault");
	synth_opts on_time = o;
	on_time.late_msg = -1;
	run(&on_time, NULL);
	int onset_on_time = cap.onset_ee;
	/* The lag alone (the check off): base_ft's segment shows the mirror of
	 * the push until its residual catches up, a contact there too. */
	run(&o, no_cross);
	int segs_unchecked = cap.seg_active_after;
	run(&o, NULL);
	fprintf(stderr,
		"badsensor: push with base_ft 2 ticks late: contact on ee_ft from tick %d (%d on time), %.1f N, %llu ticks held\n",
		cap.onset_ee, onset_on_time, cap.fmax_ee_running, (unsigned long long)cap.held);
	ck_assert_msg(cap.held > 0, "the pair was held while base_ft lagged");
	ck_assert_msg(cap.seg_active_after == segs_unchecked, "segments 0x%x reported, 0x%x with the check off",
		      (unsigned)cap.seg_active_after, (unsigned)segs_unchecked);
	ck_assert_msg(after_fault() == NULL && cap.state[3999] == CDD_STATE_RUNNING, "RUNNING throughout the push");
	ck_assert_msg(cap.onset_ee >= 2000 && cap.onset_ee <= onset_on_time + 16,
		      "the push detected at tick %d, on time at %d", cap.onset_ee, onset_on_time);
	ck_assert_msg(cap.fmax_ee_running > 0.8 * 49 && cap.fmax_ee_running < 1.2 * 49, "the push reported as %.1f N",
		      cap.fmax_ee_running);
}
END_TEST

/* The two-frame glitch while the parent lags the same way: flagged once the
 * parent's late samples show it did not see the glitch. */
START_TEST(t_gauge_glitch_parent_late)
{
	synth_opts o = gauge_glitch();
	o.late_msg = 0;
	o.late_from = 2000;
	o.late_ticks = 2;
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	fprintf(stderr,
		"badsensor: glitch with base_ft 2 ticks late: %s at tick %lld, %d ticks of contact in RUNNING (%.1f N), "
		"%llu ticks held\n",
		t && t->problem == CDD_PROB_UNSEEN ? "ee_ft flagged" : "not flagged", t ? (long long)t->tick : -1LL,
		cap.contacts_running_after, cap.fmax_ee_running, (unsigned long long)cap.held);
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_UNSEEN && t->index == 2,
		      "DEGRADED naming ee_ft");
	ck_assert_int_eq(cap.contacts_running_after, 0);
}
END_TEST

/* A gauge 600 counts short of its rail: outside saturation_margin (500). */
static synth_opts near_rail(int on_base)
{
	synth_opts o = base();
	o.rail_from = 2000;
	o.rail_value = 524287 - 600;
	o.rail_base = on_base;
	return o;
}

START_TEST(t_near_rail)
{
	synth_opts o = near_rail(0);
	run(&o, no_checks);
	ck_assert_msg(cap.contacts_running_after > 0 && cap.fmax_ee_running > 20,
		      "negative control: a gauge near its rail gives a %.0f N contact in RUNNING", cap.fmax_ee_running);
	fprintf(stderr, "badsensor: ee_ft gauge near its rail without the checks: %.0f N on ee_ft, segments 0x%x\n",
		cap.fmax_ee_running, (unsigned)cap.seg_active_after);
	/* Each check alone catches it: the rated range at once, ... */
	run(&o, no_cross);
	const cdd_transition *t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_OVER_RANGE && t->index == 2 &&
		      t->tick <= 2001, "DEGRADED at once, naming ee_ft beyond its rated range");
	ck_assert_int_eq(cap.seg_active_after, 0);
	/* ... base_ft's view of the same load at the tick it would be detected. */
	run(&o, no_limit);
	t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_UNSEEN && t->index == 2 &&
		      t->tick <= 2004, "DEGRADED naming ee_ft as not seen by the sensor above it");
	ck_assert_int_eq(cap.seg_active_after, 0);
	run(&o, NULL);
	t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_OVER_RANGE && t->tick <= 2001,
		      "DEGRADED at once with both");
	ck_assert_int_eq(cap.contacts_running_after, 0);
	ck_assert_int_eq(cap.seg_active_after, 0);
	for (int k = (int)t->tick; k < 4000; k++)
		ck_assert_msg(cap.state[k] != CDD_STATE_RUNNING, "tick %d: RUNNING while the gauge sits near its rail", k);
}
END_TEST

/* base_ft has no sensor above it: the rated range alone tells. */
START_TEST(t_near_rail_base)
{
	synth_opts o = near_rail(1);
	run(&o, no_limit);
	ck_assert_msg(cap.contacts_running_after > 0 && (cap.seg_active_after & 1),
		      "negative control: base_ft's gauge near its rail gives a contact on the arm in RUNNING");
	run(&o, NULL);
	const cdd_transition *t = after_fault();
	ck_assert_msg(t && t->to == CDD_STATE_DEGRADED && t->problem == CDD_PROB_OVER_RANGE && t->index == 0 &&
		      t->tick <= 2001, "DEGRADED at once, naming base_ft beyond its rated range");
	ck_assert_int_eq(cap.contacts_running_after, 0);
	ck_assert_int_eq(cap.seg_active_after, 0);
}
END_TEST

START_TEST(t_near_rail_real_push)
{
	real_push_unchanged(49.0, no_checks);
}
END_TEST

Suite *suite_badsensor(void)
{
	Suite *s = suite_create("badsensor");
	TCase *tc = tcase_create("badsensor");
	tcase_add_test(tc, t_fault_bits_real);
	tcase_add_test(tc, t_frozen);
	tcase_add_test(tc, t_saturated);
	tcase_add_test(tc, t_velocity_glitch);
	tcase_add_test(tc, t_gauge_glitch);
	tcase_add_test(tc, t_gauge_glitch_real_push);
	tcase_add_test(tc, t_cross_check_waits_for_a_late_parent);
	tcase_add_test(tc, t_gauge_glitch_parent_late);
	tcase_add_test(tc, t_near_rail);
	tcase_add_test(tc, t_near_rail_base);
	tcase_add_test(tc, t_near_rail_real_push);
	tcase_set_timeout(tc, 120);
	suite_add_tcase(s, tc);
	return s;
}
