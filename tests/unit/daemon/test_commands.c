/* The command channel, offline and in process: each command answered by exactly
 * one ack with its seq and client, refusals with their reason (disabled, unknown,
 * not RUNNING, moving, external force, unknown sensor or segment, bad thresholds),
 * a tare that does what it says (the residual of a sensor reading zero returns to
 * zero) and thresholds that do (a contact below the new levels is released).
 * Then what an attacker on the group tries: unsigned and wrongly
 * signed commands, replays, stale and future ones, thresholds of 1e300, a
 * reset at 200 Hz to keep a 12 N push from ever being reported, and a tare
 * started just before a press ramps in. */
#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <time.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/contactd_core.h"
#include "daemon/cmdauth.h"
#include "daemon/commands.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "suites.h"
#include "synth.h"

static char yaml[128], keypath[128];
static const char KEY_HEX[] = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
static const char *extra_commands = "";   /* more keys for the commands: section */

/* config/rig.yaml with commands enabled (or not), in a directory of its own,
 * with a key file readable by this user only. */
static void write_config(int enabled)
{
	char cwd[PATH_MAX], a[PATH_MAX + 64], b[128], line[512];
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	char dir[] = "/tmp/cdd-cmd-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(yaml, sizeof yaml, "%s/rig.yaml", dir);
	snprintf(keypath, sizeof keypath, "%s/cmd.key", dir);
	int kfd = open(keypath, O_WRONLY | O_CREAT | O_TRUNC, 0600);
	ck_assert_int_ge(kfd, 0);
	ck_assert_int_eq(write(kfd, KEY_HEX, strlen(KEY_HEX)), (int)strlen(KEY_HEX));
	close(kfd);
	FILE *in = fopen("config/rig.yaml", "r"), *out = fopen(yaml, "w");
	int extra_done = 0;
	while (fgets(line, sizeof line, in)) {
		if (enabled && !strcmp(line, "  enabled: false\n")) {
			fputs("  enabled: true\n  key_file: cmd.key\n", out);
			continue;
		}
		/* Replacements for keys of the commands: section: each line of a
		 * key they set goes, and they come in at the first. */
		size_t kl = strcspn(line, ":");
		if (extra_commands[0] && line[kl] == ':' && kl < 60 && !strncmp(line, "  ", 2) && line[2] != ' ') {
			char key[64];
			snprintf(key, sizeof key, "%.*s:", (int)kl, line);
			if (strstr(extra_commands, key)) {
				if (!extra_done)
					fputs(extra_commands, out);
				extra_done = 1;
				continue;
			}
		}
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
static cdd_key key;
static int64_t mono = 1000000000;   /* the channel's rate clock: 1 s per command unless a test says */
static int64_t mono_step = 1000000000;

static int64_t real_now(void)
{
	struct timespec t;
	clock_gettime(CLOCK_REALTIME, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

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
	ck_assert_msg(cdd_commands_init(&C, &P, real_now() - 1000000000LL, err, sizeof err) == 0, "%s", err);
	char kerr[256];
	ck_assert_msg(cdd_key_load(keypath, &key, kerr, sizeof kerr) == 0, "%s", kerr);
	mono_step = 1000000000;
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

/* A command as a client would build it: now, signed with the key. */
static void fill(contactd_command_t *m, unsigned char *mac, int64_t seq, const char *client, const char *command,
		 const char *target, int n, double *params)
{
	memset(m, 0, sizeof *m);
	m->utime = real_now() / 1000;
	m->seq = seq;
	m->client = (char *)client;
	m->command = (char *)command;
	m->target = (char *)target;
	m->nparams = n;
	m->params = params;
	ck_assert_int_eq(cdd_cmd_mac(&key, m, mac), 0);
	m->nmac = CDD_MAC_BYTES;
	m->mac = (uint8_t *)mac;
}

static int handle(const contactd_command_t *m)
{
	mono += mono_step;
	return cdd_commands_handle(&C, m, real_now(), mono);
}

static void send_cmd(int64_t seq, const char *command, const char *target)
{
	contactd_command_t m;
	unsigned char mac[CDD_MAC_BYTES];
	fill(&m, mac, seq, "test", command, target, 0, NULL);
	handle(&m);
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
	unsigned char mac[CDD_MAC_BYTES];
	fill(&m, mac, seq, "test", "set_thresholds", segment, 4, p);
	handle(&m);
}

static synth_opts pushed(int ticks, int from, double newtons);
static int ee_active(void);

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
	ck_assert_int_eq(P.cmd.rejected, 1);
	ck_assert(!P.cmd.enabled);
	stop();
}
END_TEST

START_TEST(t_refusals_and_reset)
{
	write_config(1);
	/* Still robot, then joint 3 loaded by an external 5 N m from tick 3000 and
	 * a 12 N push on the tool from tick 4000. */
	synth_opts o = pushed(5000, 4000, 12.0);
	o.step_tick = 3000;
	start(&o);
	run_to(2);
	send_cmd(10, "tare", "");                    /* before RUNNING */
	run_to(100);
	expect_ack(10, 0, "not RUNNING");
	send_cmd(11, "tare", "nosuch_ft");
	send_cmd(12, "set_thresholds", "ee_ft");   /* no params */
	send_cmd(13, "dance", "");
	{	/* older than the client's last command: a replay */
		contactd_command_t m;
		unsigned char mac[CDD_MAC_BYTES];
		fill(&m, mac, 4, "test", "tare", "", 0, NULL);
		m.utime -= 200000;
		ck_assert_int_eq(cdd_cmd_mac(&key, &m, mac), 0);
		handle(&m);
	}
	send_cmd(15, "reset_observer", "ee_ft");
	run_to(110);
	expect_ack(11, 0, "unknown sensor 'nosuch_ft'");
	expect_ack(12, 0, "expected params [force_on, force_off, moment_on, moment_off]");
	expect_ack(13, 0, "unknown command 'dance'");
	expect_ack(4, 0, "not after the client's last command");
	expect_ack(15, 0, "takes no target");
	uint64_t resets = L.resets;
	send_cmd(16, "reset_observer", "");
	run_to(120);
	expect_ack(16, 1, "ok");
	ck_assert_uint_eq(L.resets, resets + 1);
	run_to(3990);   /* before the push, which loads the joints too */
	ck_assert_msg(fabs(L.out->r_joint[2] - 5.0) < 0.05, "r3 %g", L.out->r_joint[2]);
	run_to(4500);
	send_cmd(17, "tare", "");                    /* joint residual 5 N m: an external force */
	run_to(4510);
	expect_ack(17, 0, "joint residuals indicate an external force");
	/* The push on the tool is a contact a tare of the base sensor cannot
	 * explain: refused. */
	ck_assert(ee_active());
	send_cmd(18, "tare", "base_ft");
	run_to(4520);
	expect_ack(18, 0, "contact active");
	/* A reset while a contact is shown would hide it: refused. */
	send_cmd(19, "reset_observer", "");
	run_to(4530);
	expect_ack(19, 0, "contact active");
	ck_assert_uint_eq(L.resets, resets + 1);
	ck_assert_int_eq(P.cmd.received, 10);
	ck_assert_int_eq(P.cmd.rejected, 9);     /* all but the first reset */
	ck_assert_int_eq(P.cmd.replayed, 1);
	ck_assert(strstr(P.cmd.last_refused, "test 19 reset_observer: refused: contact active"));
	ck_assert_str_eq(P.cmd.last_accepted, "test 16 reset_observer");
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
	ck_assert(fabs(L.out->r_sensor_base[0][2] - W) < 1e-3 * W);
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
			ck_assert_msg(fabs(L.out->r_sensor[s][k]) < 1e-3, "sensor %d residual[%d] %g after tare",
				      s, k, L.out->r_sensor[s][k]);
	ck_assert_uint_eq(L.prev_contacts_sig, 0);   /* the phantom contacts are gone */
	stop();
}
END_TEST

/* A 12 N push on the tool (flange sensor, device z), ramped in over 10 ms. */
static synth_opts pushed(int ticks, int from, double newtons)
{
	synth_opts o = synth_defaults(ticks);
	o.loaded = 1;
	o.push_from = from;
	o.push_ramp = 80;
	o.push_w[2] = newtons;
	return o;
}

static int ee_active(void)
{
	int ee = 2;   /* segment ee_ft */
	return (L.prev_contacts_sig >> ee) & 1;
}

START_TEST(t_thresholds)
{
	write_config(1);
	synth_opts o = pushed(4000, 1000, 12.0);
	start(&o);
	run_to(500);
	send_thresholds(40, "ee_ft", 5.0, 6.0, 1.0, 0.5);      /* off above on */
	send_thresholds(41, "nosuch", 10, 5, 1, 0.5);
	send_thresholds(42, "ee_ft", 1e300, 4000.0, 3000.0, 2000.0);   /* switch detection off */
	send_thresholds(43, "ee_ft", 30.0, 15.0, 5.0, 3.0);
	run_to(510);
	expect_ack(40, 0, "on > off >= 0");
	expect_ack(41, 0, "unknown segment 'nosuch'");
	expect_ack(42, 0, "force_on 1e+300 N outside commands.force_on [2, 60] N");
	expect_ack(43, 1, "ok");
	double t[4];
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 2, t), 0);
	ck_assert(t[0] == 30.0 && t[1] == 15.0 && t[2] == 5.0 && t[3] == 3.0);
	/* The status carries the levels in force. */
	ck_assert(P.last.thresholds[2][0] == 30.0 && P.last.thresholds[2][3] == 3.0);
	/* The 12 N push from tick 1000 is below the new level of 30 N. */
	run_to(2000);
	ck_assert(!ee_active());
	/* base_ft sees the push too, and the joints carry it: no contact on the
	 * arm either. The tool's levels back: the push is a contact again, and
	 * new levels are refused while it lasts, whichever segment they are for. */
	ck_assert_uint_eq(L.prev_contacts_sig, 0);
	send_thresholds(44, "ee_ft", 5.0, 3.0, 0.8, 0.48);
	run_to(2100);
	expect_ack(44, 1, "ok");
	ck_assert(ee_active());
	send_thresholds(45, "ui_ft", 30.0, 15.0, 5.0, 3.0);
	run_to(2500);
	expect_ack(45, 0, "contact active");
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 1, t), 0);
	ck_assert(t[0] != 30.0);
	ck_assert(ee_active());
	stop();
}
END_TEST

/* What anyone on the group could do before commands were signed. */
START_TEST(t_attacker)
{
	write_config(1);
	synth_opts o = pushed(3000, 1000, 12.0);
	start(&o);
	run_to(2000);
	ck_assert(ee_active());
	double t0[4];
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 2, t0), 0);
	double big[4] = { 1e300, 1e299, 1e300, 1e299 };
	contactd_command_t m;
	unsigned char mac[CDD_MAC_BYTES];
	/* Unsigned, as an attacker without the key would send it. */
	fill(&m, mac, 50, "attacker", "set_thresholds", "ee_ft", 4, big);
	m.nmac = 0;
	m.mac = NULL;
	ck_assert_int_eq(handle(&m), 1);
	expect_ack(50, 0, "not authenticated");
	/* Signed with another key. */
	cdd_key other = key;
	other.key[0] ^= 1;
	fill(&m, mac, 51, "attacker", "set_thresholds", "ee_ft", 4, big);
	ck_assert_int_eq(cdd_cmd_mac(&other, &m, mac), 0);
	handle(&m);
	expect_ack(51, 0, "wrong mac");
	/* A genuine command changed on the way (its target). */
	double ok[4] = { 20, 12, 5, 3 };
	fill(&m, mac, 52, "tool", "set_thresholds", "ee_ft", 4, ok);
	m.target = (char *)"base_ft";
	handle(&m);
	expect_ack(52, 0, "wrong mac");
	ck_assert_int_eq(P.cmd.unauthenticated, 3);
	/* Recorded and sent again: the genuine one is taken, the copy refused
	 * without a second answer. */
	fill(&m, mac, 53, "tool", "tare", "nosuch", 0, NULL);
	ck_assert_int_eq(handle(&m), 1);
	ck_assert_int_eq(P.cmd.replayed, 0);
	ck_assert_int_eq(handle(&m), 2);
	ck_assert_int_eq(P.cmd.replayed, 1);
	run_to((int)L.tick + 5);
	expect_ack(53, 0, "unknown sensor");   /* once (ack() fails on two) */
	/* Too old, from the future, from before the daemon started. */
	fill(&m, mac, 60, "tool", "tare", "", 0, NULL);
	m.utime -= 10000000;
	ck_assert_int_eq(cdd_cmd_mac(&key, &m, mac), 0);
	handle(&m);
	expect_ack(60, 0, "too old");
	fill(&m, mac, 61, "tool", "tare", "", 0, NULL);
	m.utime += 10000000;
	ck_assert_int_eq(cdd_cmd_mac(&key, &m, mac), 0);
	handle(&m);
	expect_ack(61, 0, "in the future");
	/* The daemon started half a second ago (start() said a second before
	 * it; on a loaded host the ticks since can take longer than the skew
	 * allows, and the command would then be too old instead). */
	C.auth.start_us = real_now() / 1000 - 500000;
	fill(&m, mac, 62, "tool", "tare", "", 0, NULL);
	m.utime = C.auth.start_us - 1000;
	ck_assert_int_eq(cdd_cmd_mac(&key, &m, mac), 0);
	handle(&m);
	expect_ack(62, 0, "before the daemon started");
	/* Nothing the attacker sent changed the levels. */
	double t[4];
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 2, t), 0);
	ck_assert(t[0] == t0[0] && t[1] == t0[1] && t[2] == t0[2] && t[3] == t0[3]);
	ck_assert(ee_active());
	stop();
}
END_TEST


/* Freshness covers a command's bytes: a rate-limited command sent again
 * later is not taken; 2 000 copies of one command get one answer; no seq
 * (INT64_MAX included) holds its client back once time moves on; new
 * thresholds are refused during a contact, as a reset is. */
START_TEST(t_command_freshness)
{
	write_config(1);
	synth_opts o = pushed(6000, 3000, 12.0);
	start(&o);
	run_to(1000);
	double p4[4] = { 30, 20, 6, 4 };
	contactd_command_t m, held;
	unsigned char mac[CDD_MAC_BYTES], hmac[CDD_MAC_BYTES];
	/* Empty the bucket (burst 5), then a command that is rate-limited. */
	mono_step = 0;
	for (int k = 0; k < 5; k++)
		send_cmd(300 + k, "tare", "nosuch");
	p4[0] = 31;
	fill(&held, hmac, 310, "test", "set_thresholds", "ee_ft", 4, p4);
	ck_assert_int_eq(handle(&held), 1);
	run_to(1010);
	expect_ack(310, 0, "rate limit");
	/* 1.5 s later, tokens back: the same bytes are not accepted. */
	mono_step = 1500000000;
	ck_assert_int_eq(handle(&held), 2);
	run_to(1020);
	int ok;
	char why[256];
	ck_assert_int_eq(ack(310, &ok, why, sizeof why), 1);   /* still the one refusal only */
	double t[4];
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 2, t), 0);
	ck_assert(t[0] != 31);
	/* 2 000 copies of one command: one ack. */
	mono_step = 1000;
	fill(&m, mac, 400, "test", "tare", "nosuch", 0, NULL);
	int answered = 0;
	for (int k = 0; k < 2000; k++)
		answered += handle(&m) == 1;
	run_to(1030);
	ck_assert_int_eq(answered, 1);
	ck_assert_int_eq(ack(400, &ok, why, sizeof why), 1);
	/* seq = INT64_MAX, then seq 1 at a later time: taken. */
	mono_step = 1000000000;
	fill(&m, mac, INT64_MAX, "test", "tare", "nosuch", 0, NULL);
	handle(&m);
	run_to(1040);
	expect_ack(INT64_MAX, 0, "unknown sensor");
	usleep(2000);
	send_thresholds(1, "ee_ft", 6, 4, 1, 0.6);
	run_to(1050);
	expect_ack(1, 1, "ok");
	/* A contact on the tool from tick 3000: new levels are refused while it lasts. */
	run_to(3500);
	ck_assert(ee_active());
	usleep(2000);
	send_thresholds(2, "ee_ft", 30, 15, 5, 3);
	run_to(3510);
	expect_ack(2, 0, "contact active");
	ck_assert_int_eq(cd_ws_contact_thresholds(L.ws, 2, t), 0);
	ck_assert(t[0] == 6);
	ck_assert(ee_active());
	stop();
}
END_TEST

START_TEST(t_rate_limit)
{
	write_config(1);
	synth_opts o = synth_defaults(2000);
	o.loaded = 1;
	start(&o);
	run_to(1000);
	mono_step = 0;   /* all at once */
	for (int k = 0; k < 7; k++)
		send_cmd(70 + k, "tare", "nosuch");
	run_to(1010);
	for (int k = 0; k < 5; k++)
		expect_ack(70 + k, 0, "unknown sensor");      /* the burst of 5 */
	expect_ack(75, 0, "rate limit");
	expect_ack(76, 0, "rate limit");
	ck_assert_int_eq(P.cmd.rate_limited, 2);
	mono_step = 1000000000;
	send_cmd(77, "tare", "nosuch");                      /* a second later: a token again */
	run_to(1020);
	expect_ack(77, 0, "unknown sensor");
	stop();
}
END_TEST

/* reset_observer at 4 kHz during a 12 N push: each reset restarts the
 * residuals at zero, and even the detection residual (1500/s) needs more
 * than two ticks to reach ee_ft's level and its debounce. Handed to
 * the loop directly (no command layer), as the daemon did with every reset,
 * the contact is never declared; through the command layer it is. */
static int pushes_declared(int guarded)
{
	synth_opts o = pushed(6000, 1000, 12.0);
	start(&o);
	int declared = 0;
	mono_step = 250000;   /* 0.25 ms between resets */
	for (int64_t seq = 100; L.tick < 5000; seq++) {
		run_to((int)L.tick + 2);
		if (guarded) {
			send_cmd(seq, "reset_observer", "");
		} else {
			cdd_command c = { .seq = -1000 - seq, .kind = CDD_CMD_RESET, .sensor = -1 };
			cdd_ring_push(&L.cmd, &c);
		}
		declared |= ee_active();
	}
	stop();
	return declared;
}

START_TEST(t_reset_flood)
{
	write_config(1);
	ck_assert_msg(!pushes_declared(0), "negative control: unguarded resets hide the push");
	write_config(1);
	ck_assert_msg(pushes_declared(1), "a 12 N push is declared despite a reset flood");
	ck_assert_uint_ge(P.cmd.rejected, 100);
}
END_TEST

/* A tare begun just before a press ramps in: the readings must not move. */
static double tare_hides(const char *extra, int *succ, char *why, size_t whylen)
{
	extra_commands = extra;
	write_config(1);
	extra_commands = "";
	synth_opts o = pushed(8000, 3080, 5.0);   /* a 5 N press 10 ms into the tare window */
	o.push_ramp = 400;
	start(&o);
	run_to(3000);
	send_cmd(90, "tare", "ee_ft");
	run_to(4000);
	ck_assert_int_eq(ack(90, succ, why, whylen), 1);
	run_to(7900);
	/* What the ee_ft residual says of the 5 N press now (0 if the tare ate it). */
	double f = sqrt(L.out->r_sensor[2][0] * L.out->r_sensor[2][0] + L.out->r_sensor[2][1] * L.out->r_sensor[2][1] +
			L.out->r_sensor[2][2] * L.out->r_sensor[2][2]);
	stop();
	return f;
}

START_TEST(t_tare_press)
{
	int succ;
	char why[256];
	/* The press loads the joints too: that check off as well. */
	double hidden =
	    5.0 - tare_hides("  tare_max_change: [50, 10]\n  tare_max_joint_residual: 50\n", &succ, why, sizeof why);
	ck_assert_msg(succ && hidden > 0.5, "negative control: without the check the tare hides %.2f N (%s)", hidden,
		      why);
	double seen = tare_hides("", &succ, why, sizeof why);
	ck_assert_msg(!succ && strstr(why, "the load changed during the tare"), "the tare is refused: %s", why);
	ck_assert_msg(fabs(seen - 5.0) < 0.1, "the press still shows as %.2f N (5 N)", seen);
}
END_TEST

/* ---- payloads -------------------------------------------------------------- */

/* The values of seq's ack ("values":[...] of its JSON line); returns their count. */
static int ack_values(int64_t seq, double *v, int max)
{
	fflush(jf);
	rewind(jf);
	char line[4096];
	int n = -1;
	while (fgets(line, sizeof line, jf)) {
		long long s;
		char *p = strstr(line, "\"seq\":");
		if (strncmp(line, "{\"type\":\"ack\"", 13) || !p || sscanf(p, "\"seq\":%lld", &s) != 1 || s != seq)
			continue;
		char *a = strstr(line, "\"values\":[");
		ck_assert_ptr_nonnull(a);
		a += 10;
		n = 0;
		while (*a != ']' && n < max) {
			char *e;
			v[n++] = strtod(a, &e);
			a = *e == ',' ? e + 1 : e;
		}
	}
	fseek(jf, 0, SEEK_END);
	return n;
}

static void send_params(int64_t seq, const char *command, const char *target, int n, double *p)
{
	contactd_command_t m;
	unsigned char mac[CDD_MAC_BYTES];
	fill(&m, mac, seq, "cell", command, target, n, p);
	handle(&m);
}

static double ee_force(void)
{
	const double *r = L.out->r_sensor[2];
	return sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}

/* The still robot takes a 2 kg part at tick 3000 and puts it down at 6000
 * (every sensor and joint torque loaded by it, as a real part would). With
 * the payload set at the grasp and cleared at the release, no contact is
 * ever shown and the tool's residual stays in its noise; the acks carry the
 * values applied and the status the payload and its source. */
static int grasp(int commanded, double *worst, double *worst_detect)
{
	synth_opts o = synth_defaults(8000);
	o.loaded = 1;
	o.payload = "part_2kg";
	o.payload_from = 3000;
	o.payload_to = 6000;
	start(&o);
	run_to(2999);
	if (commanded)
		send_cmd(200, "set_payload", "part_2kg");   /* in force from tick 3000 */
	int contact = 0;
	*worst = *worst_detect = 0;
	while (L.tick < 7900) {
		if (commanded && L.tick == 5999)
			send_cmd(201, "clear_payload", "");       /* in force from tick 6000 */
		run_to((int)L.tick + 1);
		contact |= ee_active();
		if (L.tick > 2000) {
			*worst = fmax(*worst, ee_force());
			const double *d = L.out->r_sensor_base_detect[2];
			*worst_detect = fmax(*worst_detect, sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
		}
	}
	return contact;
}

START_TEST(t_payload_grasp)
{
	write_config(1);
	double worst, worst_d;
	ck_assert_msg(grasp(0, &worst, &worst_d), "negative control: the unmodelled part is reported as a contact");
	printf("grasp without set_payload: tool residual up to %.2f N\n", worst);
	ck_assert_msg(worst > 15, "the part shows as %.2f N", worst);
	stop();
	write_config(1);
	ck_assert_msg(!grasp(1, &worst, &worst_d), "no contact with the payload set at the grasp");
	printf("grasp with set_payload: tool residual up to %.3f N, its detection residual up to %.3f N\n", worst,
	       worst_d);
	ck_assert_msg(worst < 0.5, "tool residual %.3f N with the payload set", worst);
	/* The fast residual too: the payload's load reaches n̄ at the swap and
	 * the filtered readings a few ticks later; the observer puts it through
	 * the same filter (core/observer.cpp). Without that it shows the part's
	 * weight at the grasp and the release, several newtons. */
	ck_assert_msg(worst_d < 1.0, "tool detection residual %.3f N with the payload set", worst_d);
	expect_ack(200, 1, "ok: preset part_2kg on panda_hand_tcp: 2.0000 kg, com [0.0000, 0.0000, 0.0250] m");
	double v[16];
	ck_assert_int_eq(ack_values(200, v, 16), 10);
	ck_assert(v[0] == 2.0 && v[3] == 0.025 && v[4] == 0.002417 && v[9] == 0.002733);
	expect_ack(201, 1, "ok: no payload");
	ck_assert_int_eq(ack_values(201, v, 16), 1);
	ck_assert(v[0] == 0);
	/* What status_t says, as the record carries it. */
	ck_assert(P.last.payload.mass == 0 && P.last.payload_source == CDD_PAYLOAD_NONE);
	ck_assert_int_eq((int)P.last.payload_changes, 2);
	ck_assert_int_eq((int)P.last.payload_tick, 5999);   /* applied after tick 5999's step */
	stop();
}
END_TEST

START_TEST(t_payload_status)
{
	write_config(1);
	synth_opts o = synth_defaults(3000);
	o.loaded = 1;
	start(&o);
	run_to(2000);
	double pt[4] = { 1.2, 0.01, -0.02, 0.03 };
	send_params(210, "set_payload", "", 4, pt);
	run_to(2010);
	expect_ack(210, 1, "ok: payload commanded on panda_hand_tcp: 1.2000 kg, com [0.0100, -0.0200, 0.0300] m, a point mass");
	ck_assert_int_eq(P.last.payload_source, CDD_PAYLOAD_COMMANDED);
	cdd_pub_status(&P, P.last.t_ns, CDD_STATUS_PERIODIC);
	fflush(jf);
	rewind(jf);
	char line[16384];
	int found = 0;
	while (fgets(line, sizeof line, jf))
		if (!strncmp(line, "{\"type\":\"status\"", 16) &&
		    strstr(line, "\"payload\":{\"name\":\"commanded\",\"source\":\"commanded\",\"link\":\"panda_hand_tcp\","
				 "\"mass\":1.2,\"com\":[0.01,-0.02,0.03],\"inertia\":[0,0,0,0,0,0],\"changes\":1,"))
			found = 1;
	fseek(jf, 0, SEEK_END);
	ck_assert_msg(found, "the status line carries the payload");
	stop();
}
END_TEST

START_TEST(t_payload_validation)
{
	write_config(1);
	synth_opts o = synth_defaults(3000);
	o.loaded = 1;
	start(&o);
	run_to(2000);
	double heavy[4] = { 4.0, 0, 0, 0.02 }, far[4] = { 1.0, 0, 0, 0.3 }, three[3] = { 1, 0, 0 };
	double bad_i[10] = { 1.0, 0, 0, 0.02, 0.001, 0, 0, 0.001, 0, 0.005 };
	double nan4[4] = { NAN, 0, 0, 0 }, two = 2, one = 1;
	send_cmd(220, "set_payload", "nosuch");
	send_params(221, "set_payload", "", 4, heavy);
	send_params(222, "set_payload", "", 4, far);
	send_params(223, "set_payload", "", 3, three);
	send_params(224, "set_payload", "", 10, bad_i);
	send_params(225, "set_payload", "part_2kg", 1, &one);
	send_params(226, "set_payload", "", 4, nan4);
	send_cmd(227, "clear_payload", "ee_ft");
	send_params(228, "identify_payload", "", 1, &two);
	send_cmd(229, "set_payload", "");
	run_to(2010);
	expect_ack(220, 0, "refused: unknown payload preset 'nosuch'");
	expect_ack(221, 0, "refused: mass 4 kg: expected more than 0 and at most payloads.max_mass (3 kg)");
	expect_ack(222, 0, "expected at most payloads.max_com_radius (0.2 m)");
	expect_ack(223, 0, "expected a preset as target, or params [mass kg, com x, y, z m]");
	expect_ack(224, 0, "violate the triangle inequality");
	expect_ack(225, 0, "set_payload with a preset takes no params");
	expect_ack(226, 0, "params must be finite");
	expect_ack(227, 0, "clear_payload takes no target");
	expect_ack(228, 0, "expected no params (this pose alone) or [1]");
	expect_ack(229, 0, "got 0 params");
	/* Nothing changed. */
	cd_payload now;
	cd_ws_payload(L.ws, &now);
	ck_assert(now.mass == 0);
	ck_assert_int_eq((int)P.last.payload_changes, 0);
	ck_assert_int_eq((int)P.cmd.rejected, 10);
	stop();
}
END_TEST

START_TEST(t_payload_refused_moving_or_in_contact)
{
	write_config(1);
	synth_opts o = { .ticks = 1000, .step_tick = -1, .silent_msg = -1, .qd = 0.2 };
	start(&o);
	run_to(500);
	send_cmd(230, "set_payload", "part_2kg");
	send_cmd(231, "clear_payload", "");
	send_cmd(232, "identify_payload", "");
	run_to(510);
	expect_ack(230, 0, "robot moving");
	expect_ack(231, 1, "ok: no payload");   /* nothing to clear: changes nothing, so taken while moving */
	expect_ack(232, 0, "robot moving");
	stop();
	/* A contact on the handle is not the payload's: refused. One on the
	 * tool may be the unmodelled part itself: the remedy, accepted. */
	write_config(1);
	o = pushed(4000, 1000, 8.0);
	o.push_ui = 1;
	start(&o);
	run_to(2000);
	ck_assert_msg((L.prev_contacts_sig >> 1) & 1, "the 8 N push shows on ui_ft");
	send_cmd(233, "set_payload", "part_2kg");
	send_cmd(234, "identify_payload", "");
	run_to(2010);
	expect_ack(233, 0, "contact active");
	expect_ack(234, 0, "contact active");
	stop();
	write_config(1);
	o = synth_defaults(5000);
	o.loaded = 1;
	o.payload = "part_2kg";
	o.payload_from = 1000;
	start(&o);
	run_to(2000);
	ck_assert_msg(L.prev_contacts_sig == 4u, "contacts 0x%x: the part on the tool alone", L.prev_contacts_sig);
	send_cmd(235, "set_payload", "part_2kg");
	run_to(2010);
	expect_ack(235, 1, "ok: preset part_2kg");
	/* A tare's window in progress: its expected load must not change. */
	run_to(3500);
	ck_assert_uint_eq(L.prev_contacts_sig, 0);
	send_cmd(236, "tare", "base_ft");
	send_cmd(237, "clear_payload", "");
	run_to(3510);
	expect_ack(237, 0, "a tare or identify_payload window is in progress");
	run_to(4400);
	expect_ack(236, 1, "ok");
	/* The tare expected the payload's weight too: nothing to correct. */
	for (int k = 0; k < 6; k++)
		ck_assert_msg(fabs(L.offset[0][k]) < 0.05, "base_ft offset[%d] %g after a tare with the payload", k,
			      L.offset[0][k]);
	stop();
}
END_TEST

/* The part, 2 kg with its centre of mass 10/-20 mm off the preset's, is
 * held from tick 3000 without the model knowing: a contact on the tool.
 * identify_payload at rest weighs it from the tool sensor and puts it in
 * the model: the contact ends. */
START_TEST(t_identify_payload)
{
	write_config(1);
	synth_opts o = synth_defaults(9000);
	o.loaded = 1;
	o.payload = "part_2kg";
	o.payload_from = 3000;
	o.com_shift[0] = 0.01;
	o.com_shift[1] = -0.02;
	start(&o);
	run_to(4000);
	ck_assert_msg(ee_active(), "the unmodelled part shows as a contact");
	send_cmd(240, "identify_payload", "");
	send_cmd(241, "set_payload", "part_2kg");           /* during the window */
	int window = (int)ceil(cfg.commands.identify_ms * 1e-3 * L.rate_hz);
	run_to(4000 + window - 10);
	expect_ack(241, 0, "a tare or identify_payload window is in progress");
	ck_assert_int_eq(ack(240, &(int){ 0 }, (char[8]){ 0 }, 8), 0);   /* still weighing */
	run_to(4000 + window + 10);
	int ok;
	char why[400];
	ck_assert_int_eq(ack(240, &ok, why, sizeof why), 1);
	printf("identify_payload: %s\n", why);
	ck_assert_msg(ok && strstr(why, "ok: identified on panda_hand_tcp") &&
		      strstr(why, "from 1 pose"), "%s", why);
	double v[16];
	ck_assert_int_eq(ack_values(240, v, 16), 10);
	ck_assert_msg(fabs(v[0] - 2.0) < 0.01, "mass %.4f kg (2 kg)", v[0]);
	ck_assert_int_eq(P.last.payload_source, CDD_PAYLOAD_IDENTIFIED);
	/* The centre of mass across gravity is the part's (along gravity it is
	 * not observable from one pose). */
	double R[9], p[3];
	cd_ws_link_pose(L.ws, cd_model_payload_link(model), R, p);
	double gl[3] = { -R[2], -R[5], -R[8] };   /* gravity (-z base) in the link frame */
	double c_true[3] = { 0.01, -0.02, 0.025 }, c_id[3] = { v[1], v[2], v[3] };
	double dt = 0, di = 0, e = 0;
	for (int a = 0; a < 3; a++) {
		dt += gl[a] * c_true[a];
		di += gl[a] * c_id[a];
	}
	for (int a = 0; a < 3; a++) {
		double x = (c_true[a] - dt * gl[a]) - (c_id[a] - di * gl[a]);
		e += x * x;
	}
	printf("identify_payload: com across gravity off by %.2f mm\n", 1e3 * sqrt(e));
	ck_assert_msg(sqrt(e) < 2e-3, "com across gravity off by %.2f mm", 1e3 * sqrt(e));
	run_to(8900);
	ck_assert_msg(!ee_active(), "the contact ended with the part in the model");
	ck_assert_msg(ee_force() < 0.5, "tool residual %.3f N", ee_force());
	stop();
}
END_TEST

START_TEST(t_key_file)
{
	write_config(1);
	/* Readable by the group: refused before anything starts. */
	ck_assert_int_eq(chmod(keypath, 0640), 0);
	char err[1024];
	ck_assert_msg(cdd_config_load(yaml, &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load(yaml, &model, err, sizeof err) == 0, "%s", err);
	synth_opts o = synth_defaults(100);
	ck_assert(synth_log("/tmp/cdd-cmd.log", &o, err, sizeof err) == 0);
	ck_assert(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0);
	ck_assert_int_eq(cdd_pub_init(&P, &L, NULL, NULL, NULL), 0);
	ck_assert_int_ne(cdd_commands_init(&C, &P, real_now(), err, sizeof err), 0);
	ck_assert_msg(strstr(err, "readable by its owner only") && strstr(err, "0640"), "%s", err);
	/* And contactd --check says so, exit status 1, before anything starts. */
	char cmd[512];
	snprintf(cmd, sizeof cmd, "build/bin/contactd --check --quiet --config %s 2>&1 | grep -q 'the key cannot be used:.*0640'"
		 " && ! build/bin/contactd --check --quiet --config %s >/dev/null 2>&1", yaml, yaml);
	ck_assert_msg(system(cmd) == 0, "contactd --check accepts a group-readable key");
	/* Too short a key. */
	ck_assert_int_eq(chmod(keypath, 0600), 0);
	FILE *f = fopen(keypath, "w");
	fputs("00112233", f);
	fclose(f);
	ck_assert_int_ne(cdd_commands_init(&C, &P, real_now(), err, sizeof err), 0);
	ck_assert_msg(strstr(err, "hexadecimal digits"), "%s", err);
	cdd_pub_free(&P);
	cdd_loop_free(&L);
	cd_model_free(model);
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
	tcase_add_test(tc, t_attacker);
	tcase_add_test(tc, t_command_freshness);
	tcase_add_test(tc, t_rate_limit);
	tcase_add_test(tc, t_reset_flood);
	tcase_add_test(tc, t_tare_press);
	tcase_add_test(tc, t_key_file);
	tcase_add_test(tc, t_payload_grasp);
	tcase_add_test(tc, t_payload_status);
	tcase_add_test(tc, t_payload_validation);
	tcase_add_test(tc, t_payload_refused_moving_or_in_contact);
	tcase_add_test(tc, t_identify_payload);
	tcase_set_timeout(tc, 120);
	suite_add_tcase(s, tc);
	return s;
}
