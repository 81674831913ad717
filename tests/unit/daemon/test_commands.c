/* The command channel, offline and in process: each command answered by exactly
 * one ack with its seq and client, refusals with their reason (disabled, unknown,
 * not RUNNING, moving, external force, unknown sensor or segment, bad thresholds),
 * a tare that does what it says (the residual of a sensor reading zero returns to
 * zero) and thresholds that do (a contact below the new levels is released). */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/contactd_core.h"
#include "daemon/commands.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "suites.h"
#include "synth.h"

static char yaml[128];

/* config/rig.yaml with commands enabled (or not), in a directory of its own. */
static void write_config(int enabled)
{
	char cwd[PATH_MAX], a[PATH_MAX + 64], b[128], line[512];
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	char dir[] = "/tmp/cdd-cmd-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(yaml, sizeof yaml, "%s/rig.yaml", dir);
	FILE *in = fopen("config/rig.yaml", "r"), *out = fopen(yaml, "w");
	while (fgets(line, sizeof line, in)) {
		if (enabled && !strcmp(line, "  enabled: false\n"))
			strcpy(line, "  enabled: true\n");
		fputs(line, out);
	}
	fclose(in);
	fclose(out);
	const char *f[] = { "rig.urdf", "rig.dbc" };
	for (int i = 0; i < 2; i++) {
		snprintf(a, sizeof a, "%s/config/%s", cwd, f[i]);
		snprintf(b, sizeof b, "%s/%s", dir, f[i]);
		ck_assert_int_eq(symlink(a, b), 0);
	}
}

static cdd_config cfg;
static cdd_loop L;
static cd_model *model;
static cdd_pub P;
static cdd_commands C;
static FILE *jf;
static char jpath[64];

static void start(const synth_opts *o)
{
	char err[1024];
	ck_assert_msg(synth_log("/tmp/cdd-cmd.log", o, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_config_load(yaml, &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load(yaml, &model, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-cmd.log", err, sizeof err) == 0, "%s", err);
	snprintf(jpath, sizeof jpath, "/tmp/cdd-cmd-%d.jsonl", (int)getpid());
	jf = fopen(jpath, "w+");
	ck_assert_int_eq(cdd_pub_init(&P, &L, NULL, NULL, jf), 0);
	cdd_commands_init(&C, &P);
}

static void run_to(int tick)
{
	int64_t t0 = L.log[0].t_ns;
	while (L.tick < tick) {
		int64_t t = t0 + 125000LL * L.tick;
		cdd_loop_tick(&L, t, t);
		cdd_pub_consume(&P);
	}
}

static void send_cmd(int64_t seq, const char *command, const char *target)
{
	contactd_command_t m;
	memset(&m, 0, sizeof m);
	m.seq = seq;
	m.client = (char *)"test";
	m.command = (char *)command;
	m.target = (char *)target;
	m.nparams = 0;
	int64_t t = L.log[0].t_ns + 125000LL * L.tick;
	cdd_commands_handle(&C, &m, t);
}

/* The ack for seq: returns 1 and its success/reason, 0 if none; fails on two. */
static int ack(int64_t seq, int *success, char *reason, size_t len)
{
	fflush(jf);
	rewind(jf);
	char line[4096], want[64];
	int found = 0;
	snprintf(want, sizeof want, "{\"type\":\"ack\",\"t\":");
	while (fgets(line, sizeof line, jf)) {
		if (strncmp(line, want, strlen(want)))
			continue;
		long long s;
		char *p = strstr(line, "\"seq\":");
		if (!p || sscanf(p, "\"seq\":%lld", &s) != 1 || s != seq)
			continue;
		found++;
		*success = strstr(line, "\"success\":true") != NULL;
		char *r = strstr(line, "\"reason\":\"");
		if (r) {
			r += 10;
			char *e = strchr(r, '"');
			snprintf(reason, len, "%.*s", (int)(e - r), r);
		}
	}
	fseek(jf, 0, SEEK_END);
	ck_assert_msg(found <= 1, "seq %lld answered %d times", (long long)seq, found);
	return found;
}

static void expect_ack(int64_t seq, int ok, const char *reason_part)
{
	int s = -1;
	char reason[256] = "";
	ck_assert_msg(ack(seq, &s, reason, sizeof reason) == 1, "no ack for seq %lld", (long long)seq);
	ck_assert_msg(s == ok, "seq %lld: success %d, reason '%s'", (long long)seq, s, reason);
	ck_assert_msg(strstr(reason, reason_part), "seq %lld: reason '%s', expected '%s'", (long long)seq,
		      reason, reason_part);
}

static void send_thresholds(int64_t seq, const char *segment, double fon, double foff, double mon,
			    double moff)
{
	double p[4] = { fon, foff, mon, moff };
	contactd_command_t m;
	memset(&m, 0, sizeof m);
	m.seq = seq;
	m.client = (char *)"test";
	m.command = (char *)"set_thresholds";
	m.target = (char *)segment;
	m.nparams = 4;
	m.params = p;
	cdd_commands_handle(&C, &m, L.log[0].t_ns + 125000LL * L.tick);
}

static void stop(void)
{
	cdd_pub_free(&P);
	fclose(jf);
	unlink(jpath);
	cdd_loop_free(&L);
	cd_model_free(model);
}

START_TEST(t_disabled_by_default)
{
	write_config(0);
	synth_opts o = { .ticks = 400, .step_tick = -1, .silent_msg = -1 };
	start(&o);
	run_to(100);
	send_cmd(1, "reset_observer", "");
	run_to(200);
	expect_ack(1, 0, "commands are disabled");
	ck_assert_int_eq(P.commands_rejected, 1);
	stop();
}
END_TEST

START_TEST(t_refusals_and_reset)
{
	write_config(1);
	/* Still robot, then joint 3 loaded by an external 5 N m from tick 3000. */
	synth_opts o = { .ticks = 5000, .step_tick = 3000, .silent_msg = -1 };
	start(&o);
	run_to(2);
	send_cmd(10, "tare", "");                    /* before RUNNING */
	run_to(100);
	expect_ack(10, 0, "not RUNNING");
	send_cmd(11, "tare", "nosuch_ft");
	send_cmd(12, "set_thresholds", "ee_ft");   /* no params */
	send_cmd(13, "dance", "");
	send_cmd(-4, "tare", "");
	send_cmd(15, "reset_observer", "ee_ft");
	run_to(110);
	expect_ack(11, 0, "unknown sensor 'nosuch_ft'");
	expect_ack(12, 0, "expected params [force_on, force_off, moment_on, moment_off]");
	expect_ack(13, 0, "unknown command 'dance'");
	expect_ack(-4, 0, "seq must be >= 0");
	expect_ack(15, 0, "takes no target");
	uint64_t resets = L.resets;
	send_cmd(16, "reset_observer", "");
	run_to(120);
	expect_ack(16, 1, "ok");
	ck_assert_uint_eq(L.resets, resets + 1);
	run_to(4500);
	ck_assert_msg(fabs(L.out.r_joint[2] - 5.0) < 0.05, "r3 %g", L.out.r_joint[2]);
	send_cmd(17, "tare", "");                    /* joint residual 5 N m: an external force */
	run_to(4510);
	expect_ack(17, 0, "joint residuals indicate an external force");
	/* The flange and handle sensors read zero, so their segments show their
	 * loads as contacts: a tare of the base sensor alone is refused for them. */
	ck_assert(L.prev_contacts_sig & ((1u << 1) | (1u << 2)));
	send_cmd(18, "tare", "base_ft");
	run_to(4520);
	expect_ack(18, 0, "contact active");
	ck_assert_int_eq(P.commands_received, 9);
	ck_assert_int_eq(P.commands_rejected, 8);     /* all but the reset */
	stop();
}
END_TEST

START_TEST(t_moving_refused)
{
	write_config(1);
	synth_opts o = { .ticks = 1000, .step_tick = -1, .silent_msg = -1, .qd = 0.2 };
	start(&o);
	run_to(500);
	send_cmd(20, "tare", "");
	run_to(510);
	expect_ack(20, 0, "robot moving");
	stop();
}
END_TEST

START_TEST(t_tare_zeroes_the_residual)
{
	write_config(1);
	synth_opts o = { .ticks = 6000, .step_tick = -1, .silent_msg = -1 };
	start(&o);
	run_to(3000);
	/* Zero readings: the base sensor's residual is the weight it carries. */
	double W = cd_model_total_mass(model) * 9.81;
	ck_assert(fabs(L.out.r_sensor_base[0][2] - W) < 1e-3 * W);
	send_cmd(30, "tare", "");
	int64_t window = (int64_t)ceil(cfg.commands.tare_ms * 1e-3 * L.rate_hz);
	run_to(3000 + (int)window - 5);
	ck_assert_int_eq(ack(30, &(int){ 0 }, (char[8]){ 0 }, 8), 0);   /* still averaging */
	run_to(3000 + (int)window + 10);
	expect_ack(30, 1, "ok");
	for (int s = 0; s < 3; s++)
		ck_assert_str_eq(P.bias_source[s], "tare");
	run_to(5900);
	for (int s = 0; s < 3; s++)
		for (int k = 0; k < 6; k++)
			ck_assert_msg(fabs(L.out.r_sensor[s][k]) < 1e-3, "sensor %d residual[%d] %g after tare",
				      s, k, L.out.r_sensor[s][k]);
	ck_assert_uint_eq(L.prev_contacts_sig, 0);   /* the phantom contacts are gone */
	stop();
}
END_TEST

START_TEST(t_thresholds)
{
	write_config(1);
	synth_opts o = { .ticks = 4000, .step_tick = -1, .silent_msg = -1 };
	start(&o);
	run_to(2000);
	/* Zero F/T readings: every segment shows its load as a contact. */
	ck_assert_uint_eq(L.prev_contacts_sig & 1u, 1u);
	send_thresholds(40, "base_ft", 5.0, 6.0, 1.0, 0.5);      /* off above on */
	send_thresholds(41, "nosuch", 10, 5, 1, 0.5);
	send_thresholds(42, "base_ft", 5000.0, 4000.0, 3000.0, 2000.0);
	run_to(2010);
	expect_ack(40, 0, "on > off >= 0");
	expect_ack(41, 0, "unknown segment 'nosuch'");
	expect_ack(42, 1, "ok");
	double t[4];
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 0, t), 0);
	ck_assert(t[0] == 5000.0 && t[1] == 4000.0 && t[2] == 3000.0 && t[3] == 2000.0);
	/* Far above the base segment's wrench: its contact is released. */
	run_to(3500);
	ck_assert_uint_eq(L.prev_contacts_sig & 1u, 0u);
	stop();
}
END_TEST

Suite *suite_commands(void)
{
	Suite *s = suite_create("commands");
	TCase *tc = tcase_create("commands");
	tcase_add_test(tc, t_disabled_by_default);
	tcase_add_test(tc, t_refusals_and_reset);
	tcase_add_test(tc, t_moving_refused);
	tcase_add_test(tc, t_tare_zeroes_the_residual);
	tcase_add_test(tc, t_thresholds);
	tcase_set_timeout(tc, 60);
	suite_add_tcase(s, tc);
	return s;
}
