/* Offline replay through the whole daemon path (candump log -> devices -> health
 * -> core step -> ring -> publisher), on logs synthesized here with the rig's DBC:
 *  - a robot held still at q0 with the measured torques equal to gravity g(q0) and
 *    F/T readings of zero; then a 5 N m step in joint 3's torque. The references
 *    are analytic: joint residuals 0, then 5 (1 - exp(-K t)); the base sensor,
 *    reading nothing, shows the whole weight below it (total URDF mass x 9.81).
 *  - auto bias: the same readings with ft_bias.mode auto end with every sensor
 *    residual at zero (the predicted load taken back through the device frame).
 *  - sensor and joint buses falling silent: DEGRADED / FAULT and recovery.
 *  - determinism: two runs write byte-identical JSON lines and LCM logs.
 *  - the loop body allocates nothing (malloc counter) and makes no system call
 *    at all in offline mode (seccomp strict mode kills it on the first one).
 */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>
#include <linux/seccomp.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "drivers/candump.h"
#include "drivers/dbc.h"
#include "lcmtypes/contactd_residual_t.h"
#include "lcmtypes/contactd_status_t.h"
#include "suites.h"
#include "synth.h"

#define RIG "config/rig.yaml"

typedef synth_opts gen_opts;

static void gen_log(const char *path, const gen_opts *o)
{
	char err[512];
	ck_assert_msg(synth_log(path, o, err, sizeof err) == 0, "%s", err);
}

/* A run: what the records said at each tick. */
typedef struct {
	int n;
	double rj[8000][7];
	double rs_base[8000][3][6];
	uint8_t sv[8000][3];
	int8_t state[8000];
	int ntr;
	cdd_transition tr[32];
	uint32_t supp[8000];
	uint64_t bad0, unmapped, resets;
	cdd_loop *L;
} capture;

static capture cap;

static void capture_drain(void *arg)
{
	capture *c = arg;
	const cdd_record *r;
	while ((r = cdd_ring_peek(&c->L->ring))) {
		if (r->tick < 8000) {
			int k = (int)r->tick;
			for (int j = 0; j < 7; j++)
				c->rj[k][j] = r->r_joint[j];
			for (int s = 0; s < 3; s++) {
				memcpy(c->rs_base[k][s], r->out.r_sensor_base[s], sizeof c->rs_base[k][s]);
				c->sv[k][s] = r->sensor_valid[s];
			}
			c->state[k] = r->state;
			c->supp[k] = r->suppressed;
			c->n = k + 1;
		}
		if (r->has_transition && c->ntr < 32)
			c->tr[c->ntr++] = r->tr;
		c->bad0 = r->bus[0].bad;
		c->unmapped = r->unmapped_frames;
		c->resets = r->observer_resets;
		cdd_ring_release(&c->L->ring);
	}
}

static void pub_drain(void *p)
{
	cdd_pub_consume(p);
}

static cdd_config cfg;
static cdd_loop L;
static cd_model *model;

static void open_loop(const char *yaml, const char *log)
{
	char err[1024];
	ck_assert_msg(cdd_config_load(yaml, &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load(yaml, &model, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0, "%s", err);
	char rep[512];
	ck_assert_int_eq(cdd_loop_busload(&L, rep, sizeof rep, err, sizeof err), 0);
	ck_assert_msg(cdd_loop_load_log(&L, log, err, sizeof err) == 0, "%s", err);
}

static void close_loop(void)
{
	cdd_loop_free(&L);
	cd_model_free(model);
	model = NULL;
}

START_TEST(t_static_step_analytic)
{
	gen_opts o = { .ticks = 4000, .step_tick = 2000, .silent_msg = -1, .bad_frames = 1 };
	gen_log("/tmp/cdd-static.log", &o);
	open_loop(RIG, "/tmp/cdd-static.log");
	/* The synthesized log steps a joint torque while every F/T reading stays
	 * zero: not the physics of a held actuation (the arm would accelerate and
	 * its sensors feel the step, which observer.discretization: zoh expects),
	 * so the trapezoid, which assumes nothing between samples, is the
	 * consistent discretization for it. */
	ck_assert_int_eq(cd_ws_set_discretization(L.ws, CD_DISCRETE_TRAPEZOID), 0);
	memset(&cap, 0, sizeof cap);
	cap.L = &L;
	cdd_loop_run_offline(&L, capture_drain, &cap);
	double K = cd_model_gain(model, 2);
	double dt = 1.0 / cd_model_rate_hz(model);
	ck_assert_int_ge(cap.n, 4000);
	ck_assert_int_ge(cap.ntr, 1);
	ck_assert_int_eq(cap.tr[0].to, CDD_STATE_RUNNING);
	ck_assert_int_lt(cap.tr[0].tick, 20);
	/* Held still with gravity torques: no residual (encoding resolution 1e-4 N m). */
	for (int k = 100; k < 2000; k += 50)
		for (int j = 0; j < 7; j++)
			ck_assert_msg(fabs(cap.rj[k][j]) < 2e-4, "tick %d joint %d r %g", k, j, cap.rj[k][j]);
	/* The step: first-order response on joint 3 only. */
	int ns[] = { 40, 80, 160, 400, 800, 1900 };
	for (int i = 0; i < 6; i++) {
		int k = 2000 + ns[i];
		double want = 5.0 * (1.0 - exp(-K * ns[i] * dt));
		ck_assert_msg(fabs(cap.rj[k][2] - want) < 0.03, "tick %d: r3 %g, analytic %g", k,
			      cap.rj[k][2], want);
		for (int j = 0; j < 7; j++)
			if (j != 2)
				ck_assert_msg(fabs(cap.rj[k][j]) < 2e-4, "joint %d r %g", j, cap.rj[k][j]);
	}
	/* Zero F/T readings: the base sensor's residual rises to the weight it should
	 * carry, W (1 - exp(-K t)) from the observer's start. */
	double W = cd_model_total_mass(model) * 9.81;
	double Ks = cd_model_gain(model, cd_model_sensor_coord(model, 0) + 2);
	int k0 = (int)cap.tr[0].tick;
	int ks[] = { 200, 500, 1000, 2000, 3500 };
	for (int i = 0; i < 5; i++) {
		int k = ks[i];
		const double *w = cap.rs_base[k][0];
		double want = W * (1.0 - exp(-Ks * (k - k0) * dt));
		ck_assert_msg(fabs(w[2] - want) < 0.2, "tick %d: base fz %g, analytic %g (weight %g)", k,
			      w[2], want, W);
		ck_assert_msg(fabs(w[0]) < 1e-6 * W && fabs(w[1]) < 1e-6 * W, "base fx/fy %g %g", w[0], w[1]);
	}
	ck_assert(fabs(cap.rs_base[3500][0][2] - W) < 1e-4 * W);
	/* The bad frames were counted, the foreign interface too, nothing crashed. */
	ck_assert_uint_eq(cap.bad0, 4);
	ck_assert_uint_eq(cap.unmapped, 1);
	close_loop();
}
END_TEST

static void write_auto_config(char *path, size_t len)
{
	char cwd[PATH_MAX];
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	FILE *in = fopen(RIG, "r");
	char dir[] = "/tmp/cdd-auto-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(path, len, "%s/rig.yaml", dir);
	FILE *out = fopen(path, "w");
	char line[512];
	while (fgets(line, sizeof line, in)) {
		if (!strcmp(line, "  mode: config\n"))
			strcpy(line, "  mode: auto\n");
		fputs(line, out);
	}
	fclose(in);
	fclose(out);
	char a[PATH_MAX + 64], b[128];
	snprintf(a, sizeof a, "%s/config/rig.urdf", cwd);
	snprintf(b, sizeof b, "%s/rig.urdf", dir);
	ck_assert_int_eq(symlink(a, b), 0);
	snprintf(a, sizeof a, "%s/config/rig.dbc", cwd);
	snprintf(b, sizeof b, "%s/rig.dbc", dir);
	ck_assert_int_eq(symlink(a, b), 0);
}

START_TEST(t_auto_bias)
{
	gen_opts o = { .ticks = 4000, .step_tick = -1, .silent_msg = -1 };
	gen_log("/tmp/cdd-auto.log", &o);
	char yaml[128];
	write_auto_config(yaml, sizeof yaml);
	open_loop(yaml, "/tmp/cdd-auto.log");
	ck_assert_int_eq(cfg.ft_bias.mode, CDD_BIAS_AUTO);
	FILE *jf = tmpfile();
	cdd_pub P;
	ck_assert_int_eq(cdd_pub_init(&P, &L, NULL, NULL, jf), 0);
	cdd_loop_run_offline(&L, pub_drain, &P);
	for (int s = 0; s < 3; s++)
		ck_assert_str_eq(P.bias_source[s], "auto");
	/* After the bias, every sensor residual is zero (its full load predicted). */
	const cdd_record *r = &P.last;
	for (int s = 0; s < 3; s++)
		for (int k = 0; k < 6; k++)
			ck_assert_msg(fabs(r->out.r_sensor[s][k]) < 1e-3, "sensor %d comp %d: %g", s, k,
				      r->out.r_sensor[s][k]);
	/* And the offsets are the loads: the base sensor reads minus the weight. */
	double W = cd_model_total_mass(model) * 9.81;
	ck_assert_msg(fabs(L.offset[0][2] + W) < 1e-3 * W, "base offset fz %g, weight %g", L.offset[0][2], W);
	cdd_pub_free(&P);
	fclose(jf);
	close_loop();
}
END_TEST

START_TEST(t_silence_degraded_fault)
{
	/* TOOL_HUB (ee_ft, ui_ft) silent 1000..1400, then WRIST_HUB (joints 5-7) 2500..2600. */
	gen_opts o = { .ticks = 4000, .step_tick = -1, .silent_msg = 3, .silent_from = 1000, .silent_to = 1400 };
	gen_log("/tmp/cdd-silent.log", &o);
	open_loop(RIG, "/tmp/cdd-silent.log");
	memset(&cap, 0, sizeof cap);
	cap.L = &L;
	cdd_loop_run_offline(&L, capture_drain, &cap);
	/* INIT->RUNNING, RUNNING->DEGRADED (a tool sensor), DEGRADED->DEGRADED (the
	 * other one), DEGRADED->RUNNING once both settled again. */
	ck_assert_int_eq(cap.ntr, 4);
	ck_assert_int_eq(cap.tr[1].to, CDD_STATE_DEGRADED);
	ck_assert_int_eq(cap.tr[1].cause, CDD_CAUSE_SENSOR_STALE);
	/* The last frame came at tick 999; max age 375 us = 3 ticks. */
	ck_assert_int_eq(cap.tr[1].tick, 1003);
	ck_assert(cap.tr[1].index == 1 || cap.tr[1].index == 2);
	ck_assert_int_eq(cap.tr[2].tick, 1004);         /* one transition per tick */
	ck_assert_int_eq(cap.tr[3].to, CDD_STATE_RUNNING);
	ck_assert_int_eq(cap.tr[3].cause, CDD_CAUSE_SENSORS_RECOVERED);
	int settle = (int)ceil(cfg.health.sensor_settle_ms * 1e-3 * L.rate_hz);
	ck_assert_int_eq(cap.tr[3].tick, 1400 + settle - 1);
	/* While degraded: ui and ee invalid and their segments suppressed, and the
	 * base segment too (its wrench subtracts theirs); base_ft itself valid. */
	ck_assert_int_eq(cap.sv[1200][0], 1);
	ck_assert_int_eq(cap.sv[1200][1], 0);
	ck_assert_int_eq(cap.sv[1200][2], 0);
	ck_assert_uint_eq(cap.supp[1200], 7u);
	ck_assert_uint_eq(cap.supp[900], 0u);
	ck_assert_uint_eq(cap.supp[3000], 0u);
	close_loop();

	gen_opts o2 = { .ticks = 4000, .step_tick = 1000, .silent_msg = 2, .silent_from = 2500, .silent_to = 2600 };
	gen_log("/tmp/cdd-silent2.log", &o2);
	open_loop(RIG, "/tmp/cdd-silent2.log");
	memset(&cap, 0, sizeof cap);
	cap.L = &L;
	cdd_loop_run_offline(&L, capture_drain, &cap);
	ck_assert_int_eq(cap.ntr, 3);
	ck_assert_int_eq(cap.tr[1].to, CDD_STATE_FAULT);
	ck_assert_int_eq(cap.tr[1].cause, CDD_CAUSE_JOINT_STALE);
	ck_assert_int_eq(cap.tr[1].index, 4);          /* panda_joint5, first of the hub */
	ck_assert_int_eq(cap.tr[1].tick, 2503);
	ck_assert_int_eq(cap.tr[2].to, CDD_STATE_RUNNING);
	ck_assert_int_eq(cap.tr[2].cause, CDD_CAUSE_JOINTS_RECOVERED);
	ck_assert_uint_eq(cap.resets, 2);               /* start + FAULT recovery */
	/* The observer restarted: joint 3's residual (5 N m before) starts from zero again. */
	ck_assert(fabs(cap.rj[2490][2] - 5.0) < 0.01);
	int k1 = (int)cap.tr[2].tick;
	ck_assert(fabs(cap.rj[k1][2]) < 0.05);
	ck_assert(fabs(cap.rj[k1 + 800][2] - 5.0 * (1 - exp(-cd_model_gain(model, 2) * 0.1))) < 0.05);
	close_loop();
}
END_TEST

static void run_publish(const char *log, const char *jsonl, const char *lcmlog)
{
	open_loop(RIG, log);
	FILE *jf = fopen(jsonl, "w");
	lcm_eventlog_t *el = lcm_eventlog_create(lcmlog, "w");
	ck_assert_ptr_nonnull(el);
	cdd_pub P;
	ck_assert_int_eq(cdd_pub_init(&P, &L, NULL, el, jf), 0);
	cdd_loop_run_offline(&L, pub_drain, &P);
	cdd_pub_status(&P, P.last.t_ns, CDD_STATUS_FINAL);
	ck_assert_uint_eq(P.publish_errors, 0);
	cdd_pub_free(&P);
	fclose(jf);
	lcm_eventlog_destroy(el);
	close_loop();
}

static int same_file(const char *a, const char *b)
{
	char cmd[256];
	snprintf(cmd, sizeof cmd, "cmp -s %s %s", a, b);
	return system(cmd) == 0;
}

START_TEST(t_deterministic_outputs)
{
	gen_opts o = { .ticks = 3000, .step_tick = 1500, .silent_msg = 3, .silent_from = 2000, .silent_to = 2100 };
	gen_log("/tmp/cdd-det.log", &o);
	run_publish("/tmp/cdd-det.log", "/tmp/cdd-det1.jsonl", "/tmp/cdd-det1.lcm");
	run_publish("/tmp/cdd-det.log", "/tmp/cdd-det2.jsonl", "/tmp/cdd-det2.lcm");
	ck_assert(same_file("/tmp/cdd-det1.jsonl", "/tmp/cdd-det2.jsonl"));
	ck_assert(same_file("/tmp/cdd-det1.lcm", "/tmp/cdd-det2.lcm"));
	/* The LCM log holds decodable residual and status messages on their channels. */
	lcm_eventlog_t *el = lcm_eventlog_create("/tmp/cdd-det1.lcm", "r");
	ck_assert_ptr_nonnull(el);
	lcm_eventlog_event_t *ev;
	int nres = 0, nstat = 0, ntrans = 0;
	while ((ev = lcm_eventlog_read_next_event(el))) {
		if (!strcmp(ev->channel, "CONTACTD_RESIDUAL")) {
			contactd_residual_t m;
			ck_assert_int_eq(contactd_residual_t_decode(ev->data, 0, ev->datalen, &m), ev->datalen);
			ck_assert_int_eq(m.njoints, 7);
			ck_assert_int_eq(m.nsensors, 3);
			ck_assert_int_eq(ev->timestamp, m.utime);
			ck_assert_str_eq(m.sensor_names[2], "ee_ft");
			contactd_residual_t_decode_cleanup(&m);
			nres++;
		} else if (!strcmp(ev->channel, "CONTACTD_STATUS")) {
			contactd_status_t m;
			ck_assert_int_eq(contactd_status_t_decode(ev->data, 0, ev->datalen, &m), ev->datalen);
			ntrans += m.is_transition;
			if (m.state == CDD_STATE_STOPPED)
				ck_assert_str_eq(m.cause, "shutdown");
			ck_assert_int_eq(m.nbuses, 4);
			ck_assert(fabs(m.bus_load_pct[0] - 63.0) < 0.1);
			contactd_status_t_decode_cleanup(&m);
			nstat++;
		}
		lcm_eventlog_free_event(ev);
	}
	lcm_eventlog_destroy(el);
	/* Every tick after INIT publishes residuals (decimation 1). */
	ck_assert_int_ge(nres, 2900);
	ck_assert_int_ge(nstat, 5);
	/* One status per health transition (the JSON-lines output lists them
	 * independently), plus the final STOPPED status. */
	FILE *jf = fopen("/tmp/cdd-det1.jsonl", "r");
	ck_assert_ptr_nonnull(jf);
	char line[8192];
	int njson_trans = 0;
	while (fgets(line, sizeof line, jf))
		njson_trans += strstr(line, "\"type\":\"transition\"") != NULL;
	fclose(jf);
	ck_assert_int_ge(njson_trans, 2);   /* INIT -> RUNNING, RUNNING -> DEGRADED at least */
	ck_assert_int_eq(ntrans, njson_trans + 1);
}
END_TEST

START_TEST(t_loop_allocates_nothing)
{
	gen_opts o = { .ticks = 3000, .step_tick = 1500, .silent_msg = 3, .silent_from = 2000, .silent_to = 2100 };
	gen_log("/tmp/cdd-alloc.log", &o);
	open_loop(RIG, "/tmp/cdd-alloc.log");
	int64_t t0 = L.log[0].t_ns;
	for (int k = 0; k < 10; k++)
		cdd_loop_tick(&L, t0 + 125000LL * k, t0 + 125000LL * k);
	cdd_test_allocs = 0;
	cdd_test_count_allocs = 1;
	for (int k = 10; k < 2900; k++) {
		cdd_loop_tick(&L, t0 + 125000LL * k, t0 + 125000LL * k);
		const void *r;
		while ((r = cdd_ring_peek(&L.ring)))
			cdd_ring_release(&L.ring);
	}
	cdd_test_count_allocs = 0;
	ck_assert_int_eq(cdd_test_allocs, 0);
	ck_assert_int_ge(L.health.transitions, 3);   /* through DEGRADED and back */
	close_loop();
}
END_TEST

/* Payload changes are applied by the loop at tick boundaries: prepared
 * before (here, as the LCM thread does), the swap and every tick after it
 * allocate nothing. */
START_TEST(t_payload_swap_allocates_nothing)
{
	gen_opts o = synth_defaults(3000);
	o.loaded = 1;
	gen_log("/tmp/cdd-palloc.log", &o);
	open_loop(RIG, "/tmp/cdd-palloc.log");
	int64_t t0 = L.log[0].t_ns;
	for (int k = 0; k < 1000; k++)
		cdd_loop_tick(&L, t0 + 125000LL * k, t0 + 125000LL * k);
	cdd_command on, off;
	memset(&on, 0, sizeof on);
	on.kind = CDD_CMD_PAYLOAD;
	on.sensor = -1;
	on.seq = 1;
	on.source = CDD_PAYLOAD_PRESET;
	off = on;
	off.seq = 2;
	cd_payload p;
	cd_model_payload_preset(model, cd_model_payload_find(model, "part_2kg"), &p);
	ck_assert_int_eq(cd_payload_prepare(model, &p, &on.payload, NULL, 0), 0);
	ck_assert_int_eq(cd_payload_prepare(model, NULL, &off.payload, NULL, 0), 0);
	cdd_test_allocs = 0;
	cdd_test_count_allocs = 1;
	for (int k = 1000; k < 2900; k++) {
		if (k % 200 == 0)
			cdd_ring_push(&L.cmd, (k / 200) % 2 ? &on : &off);
		cdd_loop_tick(&L, t0 + 125000LL * k, t0 + 125000LL * k);
		const void *r;
		while ((r = cdd_ring_peek(&L.ring)))
			cdd_ring_release(&L.ring);
		while ((r = cdd_ring_peek(&L.ev)))
			cdd_ring_release(&L.ev);
	}
	cdd_test_count_allocs = 0;
	ck_assert_int_eq(cdd_test_allocs, 0);
	ck_assert_uint_eq(L.payload_changes, 10);   /* every swap was carried out */
	close_loop();
}
END_TEST

/* contactd --replay --commands: each scheduled command through the command
 * layer (validated, acked) and in force from the first tick at or after its
 * time; a bad schedule is refused with its line. */
START_TEST(t_scheduled_commands)
{
	gen_opts o = synth_defaults(8000);
	o.loaded = 1;
	o.payload = "part_2kg";
	o.payload_from = 4000;     /* t = 0.5 s */
	gen_log("/tmp/cdd-sched.log", &o);
	FILE *f = fopen("/tmp/cdd-sched.yaml", "w");
	fputs("commands:\n"
	      "  - {t: 0.5, command: set_payload, target: part_2kg}\n"
	      "  - {t: 0.6, command: set_payload, target: nosuch}\n"
	      "  - {t: 0.7, command: set_payload, params: [1.0, 0, 0, 0.02]}\n"
	      "  - {t: 0.8, command: set_payload, target: part_2kg}\n", f);
	fclose(f);
	ck_assert_int_eq(system("build/bin/contactd --quiet --config " RIG " --replay /tmp/cdd-sched.log "
				"--commands /tmp/cdd-sched.yaml --output /tmp/cdd-sched.jsonl --streams default,status/1"), 0);
	f = fopen("/tmp/cdd-sched.jsonl", "r");
	ck_assert_ptr_nonnull(f);
	char line[16384];
	int acks = 0, ok = 0, contacts = 0, wrong = 0;
	long long first_tick = -1, last_changes = -1;
	/* Every periodic status (status/1): the first one after each change. */
	while (fgets(line, sizeof line, f)) {
		if (!strncmp(line, "{\"type\":\"ack\"", 13)) {
			acks++;
			ok += strstr(line, "\"success\":true") != NULL;
			if (acks == 2)
				ck_assert_msg(strstr(line, "unknown payload preset 'nosuch'"), "%s", line);
		}
		long long et;
		if (!strncmp(line, "{\"type\":\"event\"", 15) && strstr(line, "\"kind\":\"onset\"") &&
		    sscanf(strstr(line, "\"tick\":"), "\"tick\":%lld", &et) == 1) {
			if (et < 5600)
				contacts++;
			else
				wrong++;
		}
		char *p = strstr(line, "\"payload\":{");
		if (!strncmp(line, "{\"type\":\"status\"", 16) && p) {
			long long ch, tk;
			char *c = strstr(p, "\"changes\":");
			ck_assert(c && sscanf(c, "\"changes\":%lld,\"tick\":%lld", &ch, &tk) == 2);
			if (ch >= 1 && first_tick < 0)
				first_tick = tk;
			last_changes = ch;
		}
	}
	fclose(f);
	ck_assert_int_eq(acks, 4);
	ck_assert_int_eq(ok, 3);
	ck_assert_int_eq((int)last_changes, 3);
	/* t = 0.5 s is tick 4000: applied after tick 3999's step, in force from 4000. */
	ck_assert_int_eq((int)first_tick, 3999);
	ck_assert_msg(contacts == 0, "%d contact onsets with the payload set at the grasp", contacts);
	/* From 0.7 s the model holds 1 kg of the 2: the other 9.8 N are a contact. */
	ck_assert_msg(wrong >= 1, "the wrong payload at 0.7 s shows as a contact");
	/* The schedule's own errors, with their line. */
	f = fopen("/tmp/cdd-sched-bad.yaml", "w");
	fputs("commands:\n  - {t: 0.5, command: clear_payload}\n  - {t: 0.4, command: clear_payload}\n", f);
	fclose(f);
	ck_assert_int_ne(system("build/bin/contactd --quiet --config " RIG " --replay /tmp/cdd-sched.log "
				"--commands /tmp/cdd-sched-bad.yaml 2> /tmp/cdd-sched.err"), 0);
	f = fopen("/tmp/cdd-sched.err", "r");
	ck_assert_ptr_nonnull(f);
	ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
	fclose(f);
	ck_assert_msg(strstr(line, "/tmp/cdd-sched-bad.yaml:3: key 'commands[1].t': expected a time not before"),
		      "%s", line);
	ck_assert_int_ne(system("build/bin/contactd --quiet --config " RIG " --commands /tmp/cdd-sched.yaml "
				"2> /dev/null"), 0);   /* --commands needs --replay */
}
END_TEST

START_TEST(t_loop_makes_no_syscalls)
{
	gen_opts o = { .ticks = 3000, .step_tick = 1500, .silent_msg = 2, .silent_from = 2000, .silent_to = 2100 };
	gen_log("/tmp/cdd-sys.log", &o);
	open_loop(RIG, "/tmp/cdd-sys.log");
	int64_t t0 = L.log[0].t_ns;
	for (int k = 0; k < 10; k++)
		cdd_loop_tick(&L, t0 + 125000LL * k, t0 + 125000LL * k);
	fflush(NULL);
	pid_t pid = fork();
	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		/* Only read, write, exit and sigreturn survive strict mode. */
		if (prctl(PR_SET_SECCOMP, SECCOMP_MODE_STRICT) != 0)
			syscall(SYS_exit, 3);
		for (int k = 10; k < 2900; k++) {
			cdd_loop_tick(&L, t0 + 125000LL * k, t0 + 125000LL * k);
			const void *r;
			while ((r = cdd_ring_peek(&L.ring)))
				cdd_ring_release(&L.ring);
		}
		syscall(SYS_exit, L.health.transitions >= 3 ? 0 : 4);
	}
	int st;
	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	ck_assert_msg(WIFEXITED(st), "the loop body was killed by signal %d (a system call)",
		      WIFSIGNALED(st) ? WTERMSIG(st) : 0);
	ck_assert_int_eq(WEXITSTATUS(st), 0);
	close_loop();
}
END_TEST

START_TEST(t_bad_log_refused)
{
	FILE *f = fopen("/tmp/cdd-bad.log", "w");
	fputs("(1700000000.000100) vcan0 100##1", f);
	for (int i = 0; i < 32; i++)
		fputs("00", f);
	fputs("\n", f);
	fputs("(1700000000.000225) vcan0 10G#00\n", f);
	fclose(f);
	char err[1024];
	static cdd_config c;
	ck_assert_int_eq(cdd_config_load(RIG, &c, err, sizeof err), 0);
	cd_model *m;
	ck_assert_int_eq(cd_model_load(RIG, &m, err, sizeof err), 0);
	static cdd_loop l;
	ck_assert_int_eq(cdd_loop_init(&l, &c, m, false, err, sizeof err), 0);
	ck_assert_int_eq(cdd_loop_load_log(&l, "/tmp/cdd-bad.log", err, sizeof err), -EINVAL);
	ck_assert_msg(strncmp(err, "/tmp/cdd-bad.log:2: ", 20) == 0, "%s", err);
	cdd_loop_free(&l);
	cd_model_free(m);
}
END_TEST

Suite *suite_replay(void)
{
	Suite *s = suite_create("replay");
	TCase *tc = tcase_create("replay");
	tcase_add_test(tc, t_static_step_analytic);
	tcase_add_test(tc, t_auto_bias);
	tcase_add_test(tc, t_silence_degraded_fault);
	tcase_add_test(tc, t_deterministic_outputs);
	tcase_add_test(tc, t_loop_allocates_nothing);
	tcase_add_test(tc, t_loop_makes_no_syscalls);
	tcase_add_test(tc, t_payload_swap_allocates_nothing);
	tcase_add_test(tc, t_scheduled_commands);
	tcase_add_test(tc, t_bad_log_refused);
	tcase_set_timeout(tc, 120);
	suite_add_tcase(s, tc);
	return s;
}
