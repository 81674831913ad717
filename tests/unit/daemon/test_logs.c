/* Offline replay of imperfect logs, its stop, and
 * sample ages that no wall-clock step can make fresh.
 *  - one frame with a stray stamp 30 years ahead: the replay jumps the gap
 *    after the samples went stale instead of ticking through it (bounded
 *    ticks), and says so;
 *  - a step backwards of 600 ms: a second run, reported, not re-sorted into
 *    the first; small disorder (merged interfaces) is sorted and counted;
 *  - a truncated last line: reported and ignored, the rest replayed;
 *  - running out of memory while reading: an error, never the end of the file;
 *  - frames of unknown ids and interfaces: counted in the summary;
 *  - SIGTERM during a replay: exit 0 with every JSON line whole, the LCM log
 *    readable to its last event, a final STOPPED status saying why;
 *  - ages on the age clock: the output clock stepping 10 s back changes the
 *    messages' time, not whether a sample is stale; a sample stamped after
 *    its tick is not trusted. */
#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <lcm/eventlog.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "drivers/candump.h"
#include "suites.h"
#include "synth.h"

#define RIG "config/rig.yaml"

static cdd_config cfg;
static cdd_loop L;
static cd_model *model;
static char err[1024];

static void open_cfg(void)
{
	ck_assert_msg(cdd_config_load(RIG, &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load(RIG, &model, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0, "%s", err);
}

static void close_loop(void)
{
	cdd_loop_free(&L);
	cd_model_free(model);
}

static void drain_all(void *arg)
{
	(void)arg;
	while (cdd_ring_peek(&L.ring))
		cdd_ring_release(&L.ring);
	cdd_event e;
	while (cdd_ring_pop(&L.ev, &e) == 0)
		;
}

/* The synthesized log's lines, edited by `edit` (line index, text, out). */
static void log_with(const char *path, int ticks, void (*edit)(int, const char *, FILE *))
{
	synth_opts o = synth_defaults(ticks);
	o.loaded = 1;
	ck_assert_msg(synth_log("/tmp/cdd-logs-src.log", &o, err, sizeof err) == 0, "%s", err);
	FILE *in = fopen("/tmp/cdd-logs-src.log", "r"), *out = fopen(path, "w");
	char line[512];
	for (int i = 0; fgets(line, sizeof line, in); i++)
		edit(i, line, out);
	fclose(in);
	fclose(out);
}

static void stray(int i, const char *line, FILE *out)
{
	fputs(line, out);
	if (i == 2000)   /* one frame of the tool hub, 30 years later */
		fprintf(out, "(2650000000.000000) vcan3 130##1%064d\n", 0);
}

START_TEST(t_stray_stamp)
{
	log_with("/tmp/cdd-stray.log", 2000, stray);
	open_cfg();
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-stray.log", err, sizeof err) == 0, "%s", err);
	/* A gap of 30 years to the stray frame, and a step back of as much after it. */
	ck_assert_uint_eq(L.logrep->ngaps, 1);
	ck_assert_uint_eq(L.logrep->gap[0].line, 2002);
	ck_assert_uint_eq(L.logrep->njumps, 1);
	ck_assert_uint_eq(L.logrep->jump[0].line, 2003);
	cdd_loop_run_offline(&L, drain_all, NULL);
	/* The log's 2000 ticks, the ticks until the samples went stale before the
	 * jump (11 ms), the stray frame's: not the 10^13 ticks of 30 years. */
	ck_assert_uint_eq(L.skipped_gaps, 1);
	ck_assert_msg(L.tick < 2000 + 100, "%lld ticks", (long long)L.tick);
	ck_assert_int_eq(L.health.state, CDD_STATE_RUNNING);   /* the log goes on after it */
	close_loop();
}
END_TEST

static void backwards(int i, const char *line, FILE *out)
{
	/* From line 4000 on, the stamps are 600 ms earlier (a clock set back). */
	if (i >= 4000) {
		long long s, us;
		char rest[400];
		if (sscanf(line, "(%lld.%lld)%399[^\n]", &s, &us, rest) == 3) {
			long long t = s * 1000000 + us - 600000;
			fprintf(out, "(%lld.%06lld)%s\n", t / 1000000, t % 1000000, rest);
			return;
		}
	}
	/* Two neighbours swapped (merged logs): sorted, counted. */
	static char held[512];
	if (i == 100) {
		snprintf(held, sizeof held, "%s", line);
		return;
	}
	fputs(line, out);
	if (i == 101)
		fputs(held, out);
}

START_TEST(t_backward_jump)
{
	log_with("/tmp/cdd-back.log", 2000, backwards);
	open_cfg();
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-back.log", err, sizeof err) == 0, "%s", err);
	ck_assert_uint_eq(L.logrep->njumps, 1);
	ck_assert_uint_eq(L.logrep->nruns, 2);
	ck_assert_uint_eq(L.logrep->jump[0].line, 4001);
	ck_assert_int_eq(L.logrep->jump[0].from_ns - L.logrep->jump[0].to_ns, 600000000);
	ck_assert_uint_eq(L.logrep->resorted, 1);
	/* Within a run the frames are in time order; the runs in file order. */
	for (size_t i = 1; i < L.nlog; i++)
		if (i != L.logrep->run_start[1])
			ck_assert(L.log[i].t_ns >= L.log[i - 1].t_ns);
	cdd_loop_run_offline(&L, drain_all, NULL);
	/* Both runs replayed: each frame ticked once. */
	ck_assert_uint_eq(L.logpos, L.nlog);
	close_loop();
}
END_TEST

static void truncated(int i, const char *line, FILE *out)
{
	(void)i;
	fputs(line, out);
}

START_TEST(t_truncated_last_line)
{
	log_with("/tmp/cdd-trunc.log", 500, truncated);
	FILE *f = fopen("/tmp/cdd-trunc.log", "a");
	fputs("(1700000000.062600) vcan0 100##1001", f);   /* cut off by a crash, mid-byte */
	fclose(f);
	open_cfg();
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-trunc.log", err, sizeof err) == 0, "%s", err);
	ck_assert(L.logrep->truncated);
	ck_assert_uint_eq(L.logrep->truncated_line, 2002);
	ck_assert_uint_eq(L.nlog, 2000);
	ck_assert_uint_eq(L.logrep->unmapped, 1);
	ck_assert_str_eq(L.logrep->unmapped_ifaces[0], "vcan9");
	close_loop();
	/* The same line in the middle of the log is an error, with its line. */
	f = fopen("/tmp/cdd-trunc.log", "a");
	fputs("\n(1700000000.062700) vcan0 100##1\n", f);
	fclose(f);
	open_cfg();
	ck_assert_int_eq(cdd_loop_load_log(&L, "/tmp/cdd-trunc.log", err, sizeof err), -EINVAL);
	ck_assert_msg(strncmp(err, "/tmp/cdd-trunc.log:2002: ", 25) == 0, "%s", err);
	close_loop();
}
END_TEST

START_TEST(t_out_of_memory)
{
	if (!cdd_test_can_fail_allocs) {
		printf("test_logs: out of memory while loading a log: not run (a sanitizer's malloc cannot be made to fail)\n");
		return;
	}
	log_with("/tmp/cdd-oom.log", 4000, truncated);   /* 16 000 frames: the array grows */
	open_cfg();
	cdd_test_fail_after = 3;
	int rc = cdd_loop_load_log(&L, "/tmp/cdd-oom.log", err, sizeof err);
	cdd_test_fail_after = -1;
	ck_assert_int_eq(rc, -ENOMEM);
	ck_assert_msg(strstr(err, "out of memory after"), "%s", err);
	ck_assert_ptr_null(L.log);
	close_loop();
}
END_TEST

/* The daemon binary on a long log, stopped by SIGTERM half way. */
START_TEST(t_sigterm_replay)
{
	synth_opts o = synth_defaults(120000);   /* 15 s of log: seconds to replay */
	o.loaded = 1;
	ck_assert_msg(synth_log("/tmp/cdd-term.log", &o, err, sizeof err) == 0, "%s", err);
	unlink("/tmp/cdd-term.jsonl");
	unlink("/tmp/cdd-term.lcm");
	pid_t pid = fork();
	ck_assert_int_ge(pid, 0);
	if (pid == 0) {
		freopen("/tmp/cdd-term.err", "w", stderr);
		execl("build/bin/contactd", "contactd", "--config", RIG, "--replay", "/tmp/cdd-term.log", "--output",
		      "/tmp/cdd-term.jsonl", "--streams", "all", "--lcm-log", "/tmp/cdd-term.lcm", "--quiet", (char *)NULL);
		_exit(127);
	}
	/* Until it has written something (the load takes a moment). */
	for (int i = 0; i < 400; i++) {
		FILE *f = fopen("/tmp/cdd-term.jsonl", "r");
		long n = 0;
		if (f) {
			fseek(f, 0, SEEK_END);
			n = ftell(f);
			fclose(f);
		}
		if (n > 1000000)
			break;
		usleep(25000);
	}
	ck_assert_int_eq(kill(pid, SIGTERM), 0);
	int st;
	ck_assert_int_eq(waitpid(pid, &st, 0), pid);
	ck_assert_msg(WIFEXITED(st) && WEXITSTATUS(st) == 0, "exit status %d (signal %d)",
		      WIFEXITED(st) ? WEXITSTATUS(st) : -1, WIFSIGNALED(st) ? WTERMSIG(st) : 0);
	/* Every line whole; the last one the final status, saying why. */
	FILE *f = fopen("/tmp/cdd-term.jsonl", "r");
	static char line[65536], last[65536];
	long lines = 0;
	while (fgets(line, sizeof line, f)) {
		size_t l = strlen(line);
		ck_assert_msg(l && line[l - 1] == '\n' && line[0] == '{' && line[l - 2] == '}', "line %ld cut: %.80s",
			      lines + 1, line);
		memcpy(last, line, l + 1);
		lines++;
	}
	fclose(f);
	ck_assert_msg(strstr(last, "\"type\":\"status\"") && strstr(last, "\"state\":\"STOPPED\"") &&
		      strstr(last, "\"cause\":\"replay stopped by SIGTERM after "), "last line: %.200s", last);
	/* Stopped early: fewer ticks than the log has. */
	long long tick;
	ck_assert_int_eq(sscanf(strstr(last, "\"tick\":"), "\"tick\":%lld", &tick), 1);
	ck_assert_msg(tick > 0 && tick < 120000, "tick %lld", tick);
	/* The LCM log: every event complete, the last one the final status. */
	lcm_eventlog_t *el = lcm_eventlog_create("/tmp/cdd-term.lcm", "r");
	ck_assert_ptr_nonnull(el);
	lcm_eventlog_event_t *ev, *prev = NULL;
	long events = 0;
	while ((ev = lcm_eventlog_read_next_event(el))) {
		if (prev)
			lcm_eventlog_free_event(prev);
		prev = ev;
		events++;
	}
	ck_assert_ptr_nonnull(prev);
	ck_assert_str_eq(prev->channel, "CONTACTD_STATUS");
	lcm_eventlog_free_event(prev);
	lcm_eventlog_destroy(el);
	/* The summary said why it stopped. */
	f = fopen("/tmp/cdd-term.err", "r");
	int said = 0;
	while (fgets(line, sizeof line, f))
		said |= strstr(line, "replay stopped by SIGTERM") != NULL;
	fclose(f);
	ck_assert(said);
	ck_assert_int_gt(events, 100);
}
END_TEST

static void pub_drain(void *p)
{
	cdd_pub_consume(p);
}

static void unknown_ids(int i, const char *line, FILE *out)
{
	fputs(line, out);
	if (i % 100 == 50)
		fputs("(1700000000.000200) vcan0 7FF#00\n", out);   /* no such message in the DBC */
}

START_TEST(t_unknown_frames)
{
	log_with("/tmp/cdd-unk.log", 1000, unknown_ids);
	open_cfg();
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-unk.log", err, sizeof err) == 0, "%s", err);
	static cdd_pub P;
	ck_assert_int_eq(cdd_pub_init(&P, &L, NULL, NULL, NULL), 0);
	cdd_loop_run_offline(&L, pub_drain, &P);
	/* A bus whose messages are listed takes no other frame: in a log, as
	 * the kernel's filter would live, an ID it does not carry is refused
	 * and counted on that bus before any decoding. */
	uint64_t wrong = 0;
	for (int b = 0; b < CDD_MAX_BUSES; b++)
		wrong += P.last.bus[b].wrong;
	ck_assert_uint_eq(wrong, 40);
	ck_assert_uint_eq(P.last.unknown_frames, 0);
	cdd_pub_free(&P);
	close_loop();
}
END_TEST

/* Finding 8, at the loop: the messages' clock steps 10 s back (the wall
 * clock set back) while the age clock goes on; the tool hub falls silent at
 * the same moment. Its sensors go stale 3 ticks later, as without a step. */
START_TEST(t_clock_step)
{
	synth_opts o = synth_defaults(2000);
	o.loaded = 1;
	o.silent_msg = 3;
	o.silent_from = 1000;
	o.silent_to = 2000;
	ck_assert_msg(synth_log("/tmp/cdd-step.log", &o, err, sizeof err) == 0, "%s", err);
	open_cfg();
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-step.log", err, sizeof err) == 0, "%s", err);
	int64_t t0 = L.log[0].t_ns, stale_at = -1;
	for (int k = 0; k < 1100; k++) {
		int64_t age = t0 + 125000LL * k, out = age - (k >= 1000 ? 10000000000LL : 0);
		cdd_loop_tick(&L, out, age);
		const cdd_record *r;
		while ((r = cdd_ring_peek(&L.ring))) {
			if (k >= 1000)
				ck_assert(r->t_ns == out);   /* the messages' time did step */
			if (stale_at < 0 && r->tick >= 1000 && !r->sensor_valid[2])
				stale_at = r->tick;
			cdd_ring_release(&L.ring);
		}
		drain_all(NULL);
	}
	ck_assert_int_eq(stale_at, 1003);
	/* If the age clock itself went back, a sample would be stamped after its
	 * tick: not trusted ("stamped in the future"), never taken as fresh. */
	int64_t back = t0 + 125000LL * 1100 - 10000000000LL;
	for (int k = 0; k < 5; k++)
		cdd_loop_tick(&L, back, back + k);
	drain_all(NULL);
	ck_assert_int_eq(L.health.state, CDD_STATE_FAULT);
	ck_assert_int_eq(L.health.joint_problem[0], CDD_PROB_FUTURE);
	ck_assert_uint_gt(L.future_ages, 0);
	close_loop();
}
END_TEST

Suite *suite_logs(void)
{
	Suite *s = suite_create("logs");
	TCase *tc = tcase_create("logs");
	tcase_add_test(tc, t_stray_stamp);
	tcase_add_test(tc, t_backward_jump);
	tcase_add_test(tc, t_truncated_last_line);
	tcase_add_test(tc, t_out_of_memory);
	tcase_add_test(tc, t_sigterm_replay);
	tcase_add_test(tc, t_unknown_frames);
	tcase_add_test(tc, t_clock_step);
	tcase_set_timeout(tc, 120);
	suite_add_tcase(s, tc);
	return s;
}
