/* Bad sensor data must never become a contact while the
 * state says RUNNING. Each case replays a robot at rest whose F/T gauges carry
 * their load (synth.h, loaded) until one fault is injected at tick 2000:
 *   - the tool hub reports every fault bit (0xFF) and zeroed gauges;
 *   - the tool hub freezes (gauges stuck, counter advancing);
 *   - a flange gauge sits at its 20-bit rail;
 *   - joint 4 reports 4.9 rad/s for 10 ms while its position does not move.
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
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-bad.log", err, sizeof err) == 0, "%s", err);
	memset(&cap, 0, sizeof cap);
	cap.L = &L;
	cap.fault_tick = 2000;
	cdd_loop_run_offline(&L, drain, &cap);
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
				    /* zeroed gauges are also frozen: that check would catch them in 20 ms */
				    "      stuck_ms: 20\n", "      stuck_ms: 0\n", NULL };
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
	const char *const off[] = { "      fault_bits: 0x81\n      saturation_margin: 500\n",
				    "      fault_bits: 0x81\n      saturation: false\n", NULL };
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

Suite *suite_badsensor(void)
{
	Suite *s = suite_create("badsensor");
	TCase *tc = tcase_create("badsensor");
	tcase_add_test(tc, t_fault_bits_real);
	tcase_add_test(tc, t_frozen);
	tcase_add_test(tc, t_saturated);
	tcase_add_test(tc, t_velocity_glitch);
	tcase_set_timeout(tc, 120);
	suite_add_tcase(s, tc);
	return s;
}
