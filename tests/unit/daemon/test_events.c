/* A supervisor must tell "unhealthy" from "no contact",
 * and no event may be lost.
 *  - contacts_t is a heartbeat: every lcm.contacts_hz period whatever the
 *    state (INIT and FAULT included), numbered without a gap, carrying the
 *    state; in FAULT every segment is listed as suppressed;
 *  - a FAULT during a contact is a suspension of it (event), never a release;
 *  - with the record ring overflowing (the LCM thread stalled), every onset,
 *    suspension and transition still arrives, in order; with the event ring
 *    itself full, they wait in the latch and arrive merged with a count. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "suites.h"
#include "synth.h"

static cdd_config cfg;
static cdd_loop L;
static cd_model *model;

static void open_loop(const char *yaml, const synth_opts *o)
{
	char err[1024];
	ck_assert_msg(synth_log("/tmp/cdd-ev.log", o, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_config_load(yaml, &cfg, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cd_model_load(yaml, &model, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_init(&L, &cfg, model, false, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(cdd_loop_load_log(&L, "/tmp/cdd-ev.log", err, sizeof err) == 0, "%s", err);
}

static void close_loop(void)
{
	cdd_loop_free(&L);
	cd_model_free(model);
}

/* A push on the tool from tick 1000; the base hub (joint 1) silent in [2000, 2100). */
static synth_opts scenario(void)
{
	synth_opts o = synth_defaults(4000);
	o.loaded = 1;
	o.push_from = 1000;
	o.push_ramp = 80;
	o.push_w[2] = 12.0;
	o.silent_msg = 0;
	o.silent_from = 2000;
	o.silent_to = 2100;
	return o;
}

static void pub_drain(void *p)
{
	cdd_pub_consume(p);
}

START_TEST(t_heartbeat)
{
	synth_opts o = scenario();
	open_loop("config/rig.yaml", &o);
	char path[64];
	snprintf(path, sizeof path, "/tmp/cdd-ev-%d.jsonl", (int)getpid());
	FILE *jf = fopen(path, "w+");
	static cdd_pub P;
	ck_assert_int_eq(cdd_pub_init(&P, &L, NULL, NULL, jf), 0);
	cdd_loop_run_offline(&L, pub_drain, &P);
	fflush(jf);
	rewind(jf);
	char line[8192];
	long prev_tick = -1, prev_seq = 0, gaps_max = 0, n = 0, in_fault = 0, fault_all = 0, init = 0;
	while (fgets(line, sizeof line, jf)) {
		if (strncmp(line, "{\"type\":\"contacts\"", 18))
			continue;
		long tick, seq;
		char state[16];
		ck_assert_int_eq(sscanf(strstr(line, "\"tick\":"), "\"tick\":%ld,\"seq\":%ld,\"state\":\"%15[A-Z]", &tick,
					&seq, state), 3);
		ck_assert_msg(seq == prev_seq + 1, "contacts seq %ld after %ld", seq, prev_seq);
		if (prev_tick >= 0 && tick - prev_tick > gaps_max)
			gaps_max = tick - prev_tick;
		prev_tick = tick;
		prev_seq = seq;
		n++;
		init += !strcmp(state, "INIT");
		if (!strcmp(state, "FAULT")) {
			in_fault++;
			fault_all += strstr(line, "\"suppressed\":[\"base_ft\",\"ui_ft\",\"ee_ft\"]") != NULL;
		}
	}
	/* 200 Hz at 8 kHz: at most 40 ticks between two messages, whatever the state. */
	ck_assert_msg(gaps_max <= 40, "%ld ticks without a contacts message", gaps_max);
	ck_assert_msg(n >= 4000 / 40, "%ld contacts messages", n);
	ck_assert_msg(init >= 1, "the heartbeat runs in INIT");
	ck_assert_msg(in_fault >= 2 && fault_all == in_fault, "in FAULT every segment is suppressed (%ld of %ld)",
		      fault_all, in_fault);
	ck_assert_int_eq(P.contacts_seq, n);
	cdd_pub_free(&P);
	fclose(jf);
	unlink(path);
	close_loop();
}
END_TEST

/* The events of a run, from the event ring (after everything ran). */
typedef struct {
	int n;
	cdd_event e[256];
} evlist;

static void take_events(evlist *l)
{
	cdd_event e;
	while (cdd_ring_pop(&L.ev, &e) == 0)
		if (e.kind && l->n < 256)
			l->e[l->n++] = e;
}

/* Ticks through the scenario without consuming a record (the LCM thread
 * stalled); the record ring holds 2. */
static void run_stalled(evlist *l, int take_every)
{
	int64_t t0 = L.log[0].t_ns;
	for (int k = 0; k < 4000; k++) {
		int64_t t = t0 + 125000LL * k;
		cdd_loop_tick(&L, t, t);
		if (take_every && k % take_every == 0)
			take_events(l);
	}
	take_events(l);
}

static char yaml[128];

static void small_ring_config(void)
{
	char cwd[PATH_MAX], a[PATH_MAX + 64], b[128], line[512];
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	char dir[] = "/tmp/cdd-ev-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	snprintf(yaml, sizeof yaml, "%s/rig.yaml", dir);
	FILE *in = fopen("config/rig.yaml", "r"), *out = fopen(yaml, "w");
	while (fgets(line, sizeof line, in)) {
		if (strstr(line, "ring_capacity: 4096"))
			strcpy(line, "  ring_capacity: 2\n");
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

START_TEST(t_overflow)
{
	small_ring_config();
	synth_opts o = scenario();
	open_loop(yaml, &o);
	static evlist l;
	memset(&l, 0, sizeof l);
	run_stalled(&l, 0);
	/* Records were dropped by the thousand, and with them the transitions
	 * they carried (what a subscriber of records alone would have seen). */
	ck_assert_uint_gt(cdd_ring_drops(&L.ring), 3900);
	/* The events: ee contact on, FAULT (joint data gone: the contact is
	 * suspended, not released), recovery, the contact seen again. */
	int kinds[16], segs[16], n = 0;
	for (int i = 0; i < l.n && n < 16; i++) {
		if (l.e[i].kind == CDD_EV_TRANSITION && l.e[i].u.tr.from == CDD_STATE_INIT)
			continue;
		if (l.e[i].kind != CDD_EV_TRANSITION && l.e[i].u.contact.segment != 2)
			continue;   /* the parent segment follows the same pattern */
		kinds[n] = l.e[i].kind;
		segs[n++] = l.e[i].kind == CDD_EV_TRANSITION ? l.e[i].u.tr.to : 2;
		ck_assert_int_eq(l.e[i].coalesced, 0);
	}
	ck_assert_int_ge(n, 5);
	ck_assert_int_eq(kinds[0], CDD_EV_ONSET);
	ck_assert_int_eq(kinds[1], CDD_EV_TRANSITION);
	ck_assert_int_eq(segs[1], CDD_STATE_FAULT);
	ck_assert_int_eq(kinds[2], CDD_EV_SUSPENDED);
	ck_assert_int_eq(kinds[3], CDD_EV_TRANSITION);
	ck_assert_int_eq(segs[3], CDD_STATE_RUNNING);
	ck_assert_int_eq(kinds[4], CDD_EV_ONSET);
	for (int i = 0; i < l.n; i++)
		ck_assert_msg(l.e[i].kind != CDD_EV_RELEASE, "a FAULT during a contact is no release");
	close_loop();
}
END_TEST

START_TEST(t_event_ring_full)
{
	synth_opts o = scenario();
	open_loop("config/rig.yaml", &o);
	/* The consumer stalled long enough for the event ring itself to fill. */
	cdd_event junk;
	memset(&junk, 0, sizeof junk);
	while (cdd_ring_push(&L.ev, &junk) == 0)
		;
	int64_t t0 = L.log[0].t_ns;
	for (int k = 0; k < 4000; k++) {
		int64_t t = t0 + 125000LL * k;
		cdd_loop_tick(&L, t, t);
	}
	ck_assert(!L.latch.seg_pending[0] || L.latch.seg[0].kind);   /* waiting, not dropped */
	ck_assert_int_eq(L.latch.tr_pending, 1);
	/* The consumer comes back: the next tick flushes the latch. */
	static evlist l;
	memset(&l, 0, sizeof l);
	take_events(&l);
	cdd_loop_tick(&L, t0 + 125000LL * 4000, t0 + 125000LL * 4000);
	take_events(&l);
	int transitions = 0, ee = 0;
	for (int i = 0; i < l.n; i++) {
		if (l.e[i].kind == CDD_EV_TRANSITION) {
			transitions += 1 + l.e[i].coalesced;
			/* Merged from the first state to the last. */
			ck_assert_int_eq(l.e[i].u.tr.from, CDD_STATE_INIT);
			ck_assert_int_eq(l.e[i].u.tr.to, CDD_STATE_RUNNING);
		} else if (l.e[i].u.contact.segment == 2) {
			ee += 1 + l.e[i].coalesced;
			ck_assert_int_eq(l.e[i].kind, CDD_EV_ONSET);   /* the newest: in contact again */
		}
	}
	/* INIT->RUNNING, RUNNING->FAULT, FAULT->RUNNING; onset, suspension, onset. */
	ck_assert_int_eq(transitions, 3);
	ck_assert_int_eq(ee, 3);
	ck_assert_uint_eq(L.events, L.latch.coalesced + (uint64_t)l.n);
	close_loop();
}
END_TEST

Suite *suite_events(void)
{
	Suite *s = suite_create("events");
	TCase *tc = tcase_create("events");
	tcase_add_test(tc, t_heartbeat);
	tcase_add_test(tc, t_overflow);
	tcase_add_test(tc, t_event_ring_full);
	tcase_set_timeout(tc, 120);
	suite_add_tcase(s, tc);
	return s;
}
