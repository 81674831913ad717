/* Benchmark of the daemon (make bench): prints its figures and writes
 * DIR/daemon.json.
 *
 *  1. The live loop at the configured rate (8 kHz) for 10 s under SCHED_FIFO
 *     with mlockall, on the host: wake-up latency (actual wake minus deadline)
 *     p50/p99/p99.9/max, overruns, and the work time per tick. The buses are
 *     replaced by the rig's traffic synthesized in memory and time-shifted to
 *     the wall clock, so every tick decodes four hub frames and runs the full
 *     core step, as on the robot (no CAN needed).
 *  2. Compute time per tick offline (the same tick body back to back): median
 *     and p99, and the ratio of the p99 to the 125 us period.
 *  3. Offline replay throughput: ticks per second through the loop and the
 *     publisher (JSON lines and LCM event log written to /dev/null).
 * BENCH_SECONDS overrides the 10 s of part 1.
 */
#include <errno.h>
#include <inttypes.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/hist.h"
#include "daemon/loop.h"
#include "daemon/publish.h"
#include "daemon/streams.h"
#include "tests/unit/daemon/synth.h"
#include "lcmtypes/contactd_checked.h"

static int64_t now_ns(clockid_t c)
{
	struct timespec t;
	clock_gettime(c, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

static cdd_config cfg;
static cd_model *model;

static int open_loop(cdd_loop *L, const cd_frame *frames, size_t n)
{
	char err[1024];
	if (cdd_loop_init(L, &cfg, model, false, err, sizeof err)) {
		fprintf(stderr, "bench_daemon: %s\n", err);
		return -1;
	}
	cd_frame *copy = malloc(n * sizeof *copy);
	if (!copy)
		return -1;
	memcpy(copy, frames, n * sizeof *copy);
	L->log = copy;
	L->nlog = n;
	L->logend = n;   /* ticked by hand: the log is one run */
	return 0;
}

static uint64_t seen_records, stepped_records;

static void drop_records(void *arg)
{
	cdd_loop *L = arg;
	const cdd_record *r;
	while ((r = cdd_ring_peek(&L->ring))) {
		seen_records++;
		stepped_records += r->stepped;
		cdd_ring_release(&L->ring);
	}
}

static void pub_drain(void *p)
{
	cdd_pub_consume(p);
}

/* ---- --e2e: the daemon's threads on the host with a C subscriber ------------ */

#define AGE_SLOTS 65536
static struct { int64_t tick, age_us; } ages[AGE_SLOTS];
static cdd_hist e2e_hist, handoff_hist;
static _Atomic int e2e_stop;

static void on_residual(const cdw_msg *rb, const contactd_residual_t *m, void *u)
{
	(void)rb, (void)u;
	ages[m->tick % AGE_SLOTS].tick = m->tick;
	ages[m->tick % AGE_SLOTS].age_us = m->sensor_age_us[2];
}

static void on_contacts(const cdw_msg *rb, const contactd_contacts_t *m, void *u)
{
	(void)rb, (void)u;
	int64_t now_us = now_ns(CLOCK_REALTIME) / 1000;
	if (m->ncontacts == 0)
		return;
	cdd_hist_add(&handoff_hist, (now_us - m->utime) * 1000);
	if (ages[m->tick % AGE_SLOTS].tick == m->tick)
		cdd_hist_add(&e2e_hist, (now_us - m->utime + ages[m->tick % AGE_SLOTS].age_us) * 1000);
}

static void *sub_thread(void *p)
{
	cdw_rx *rx = p;
	while (!atomic_load(&e2e_stop))
		cdw_rx_handle_timeout(rx, 20);
	return NULL;
}

typedef struct {
	cdd_loop *L;
	cdd_pub *P;
	int64_t ticks;
} e2e_arg;

static void *rt_thread(void *p)
{
	e2e_arg *a = p;
	char rep[512];
	cdd_rt_setup(a->L, rep, sizeof rep);
	cdd_loop_run_live(a->L, a->ticks);
	return NULL;
}

/* The daemon's LCM thread as in main.c: records handed on within ~100 us. */
static void *pub_thread(void *p)
{
	e2e_arg *a = p;
	while (!atomic_load(&e2e_stop)) {
		if (cdd_pub_consume(a->P) == 0) {
			struct timespec ts = { 0, 100000 };
			nanosleep(&ts, NULL);
		}
	}
	cdd_pub_consume(a->P);
	return NULL;
}

/* Frame receive time (its stamp in the synthesized traffic) -> contact message
 * decoded by a subscriber in another LCM instance, over udpm with ttl=0 (run it
 * in a private network namespace). No CAN: the kernel's CAN receive path is the
 * one part not included. The zero F/T readings of the synthesized traffic show
 * the sensors' loads as contacts on every tick, so every tick publishes one. */
static int run_e2e(const char *dir, double seconds)
{
	char err[1024];
	const char *url = getenv("LCM_DEFAULT_URL") ? getenv("LCM_DEFAULT_URL") : CDD_DEFAULT_LCM_URL;
	if (!strstr(url, "ttl=0")) {
		fprintf(stderr, "bench_daemon --e2e: LCM URL must carry ttl=0\n");
		return 1;
	}
	static cdd_loop L;
	cd_frame *frames;
	size_t nframes;
	double rate = cd_model_rate_hz(model);
	int64_t ticks = (int64_t)(seconds * rate);
	synth_opts so = { .ticks = (int)(ticks + ticks / 4 + 8000), .step_tick = -1, .silent_msg = -1,
			  .t0_ns = now_ns(CLOCK_MONOTONIC) + 50000000 };   /* the age clock (loop.h) */
	if (synth_frames(&so, &frames, &nframes, err, sizeof err) || open_loop(&L, frames, nframes))
		return 1;
	/* The subscriber receives as contactd's tools do (wire/wire.h, checked decoding). */
	lcm_t *pub = lcm_create(url);
	cdw_rx *sub = cdw_rx_open(url, NULL, err, sizeof err);
	if (!pub || !sub) {
		fprintf(stderr, "bench_daemon --e2e: cannot open LCM on %s: %s\n", url, sub ? "" : err);
		return 1;
	}
	cdd_pub P;
	if (cdd_pub_init(&P, &L, pub, NULL, NULL))
		return 1;
	contactd_residual_t_checked_sub *s1 = contactd_residual_t_subscribe_checked(sub, cfg.lcm.ch_residual, on_residual, NULL);
	contactd_contacts_t_checked_sub *s2 = contactd_contacts_t_subscribe_checked(sub, cfg.lcm.ch_contacts, on_contacts, NULL);
	cdd_hist_reset(&e2e_hist);
	cdd_hist_reset(&handoff_hist);
	e2e_arg a = { &L, &P, ticks };
	pthread_t ts, tp, tr;
	pthread_create(&ts, NULL, sub_thread, sub);
	pthread_create(&tp, NULL, pub_thread, &a);
	pthread_create(&tr, NULL, rt_thread, &a);
	pthread_join(tr, NULL);
	struct timespec w = { 0, 200000000 };
	nanosleep(&w, NULL);
	atomic_store(&e2e_stop, 1);
	pthread_join(tp, NULL);
	pthread_join(ts, NULL);
	printf("end-to-end on the host (frame receive stamp -> contact message decoded by a subscriber, "
	       "udpm ttl=0 loopback, %" PRIu64 " messages): p50 %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us\n",
	       e2e_hist.count, cdd_hist_quantile(&e2e_hist, 0.5) / 1e3, cdd_hist_quantile(&e2e_hist, 0.99) / 1e3,
	       cdd_hist_quantile(&e2e_hist, 0.999) / 1e3, e2e_hist.max / 1e3);
	printf("  of which tick -> subscriber: p50 %.1f us, p99 %.1f us; ring drops %" PRIu64 ", overruns %" PRIu64 "\n",
	       cdd_hist_quantile(&handoff_hist, 0.5) / 1e3, cdd_hist_quantile(&handoff_hist, 0.99) / 1e3,
	       cdd_ring_drops(&L.ring), L.overruns);
	char path[4096];
	snprintf(path, sizeof path, "%s/daemon_e2e_host.json", dir);
	FILE *f = fopen(path, "w");
	if (f) {
		fprintf(f, "{\"where\":\"host, no CAN (synthesized frames), udpm ttl=0 loopback\",\"messages\":%" PRIu64
			",\"e2e_p50_us\":%.2f,\"e2e_p99_us\":%.2f,\"e2e_p999_us\":%.2f,\"e2e_max_us\":%.2f,"
			"\"tick_to_subscriber_p50_us\":%.2f,\"tick_to_subscriber_p99_us\":%.2f,\"ring_drops\":%" PRIu64 "}\n",
			e2e_hist.count, cdd_hist_quantile(&e2e_hist, 0.5) / 1e3, cdd_hist_quantile(&e2e_hist, 0.99) / 1e3,
			cdd_hist_quantile(&e2e_hist, 0.999) / 1e3, e2e_hist.max / 1e3,
			cdd_hist_quantile(&handoff_hist, 0.5) / 1e3, cdd_hist_quantile(&handoff_hist, 0.99) / 1e3,
			cdd_ring_drops(&L.ring));
		fclose(f);
		printf("wrote %s\n", path);
	}
	cdd_pub_free(&P);
	contactd_residual_t_unsubscribe_checked(sub, s1);
	contactd_contacts_t_unsubscribe_checked(sub, s2);
	cdw_rx_close(sub);
	lcm_destroy(pub);
	cdd_loop_free(&L);
	free(frames);
	return e2e_hist.count > 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
	bool e2e = argc > 1 && !strcmp(argv[1], "--e2e");
	if (e2e)
		argv++, argc--;
	const char *dir = argc > 1 ? argv[1] : "build/bench";
	double seconds = getenv("BENCH_SECONDS") ? atof(getenv("BENCH_SECONDS")) : 10.0;
	char err[1024];
	if (cdd_config_load("config/rig.yaml", &cfg, err, sizeof err) ||
	    cd_model_load("config/rig.yaml", &model, err, sizeof err)) {
		fprintf(stderr, "bench_daemon: %s\n", err);
		return 1;
	}
	if (e2e)
		return run_e2e(dir, seconds < 5 ? seconds : 5);
	double rate = cd_model_rate_hz(model);
	int live_ticks = (int)(seconds * rate);

	/* 1. Live loop, synthesized traffic shifted to the wall clock. */
	static cdd_loop L;
	cd_frame *frames;
	size_t nframes;
	/* Frames from 50 ms ahead, stamped on the age clock (CLOCK_MONOTONIC
	 * live, loop.h) as the buses stamp them. */
	int64_t start_rt = now_ns(CLOCK_MONOTONIC) + 50000000;
	/* Traffic for longer than the run: overruns stretch the wall time. */
	synth_opts so = { .ticks = live_ticks + live_ticks / 4 + 8000, .step_tick = -1, .silent_msg = -1,
			  .t0_ns = start_rt };
	if (synth_frames(&so, &frames, &nframes, err, sizeof err)) {
		fprintf(stderr, "bench_daemon: %s\n", err);
		return 1;
	}
	if (open_loop(&L, frames, nframes))
		return 1;
	char rep[1024];
	int rc = cdd_rt_setup(&L, rep, sizeof rep);
	if (rep[0])
		fputs(rep, stdout);
	(void)rc;
	/* A consumer is not needed: records are released after every tick by a
	 * low-cost drop so the ring never fills (the LCM thread's cost is not part
	 * of the loop). */
	cdd_loop_run_live(&L, 1);   /* first tick: page in everything */
	drop_records(&L);
	seen_records = stepped_records = 0;
	cdd_hist_reset(&L.wake_hist);
	cdd_hist_reset(&L.compute_hist);
	L.overruns = 0;
	int64_t t_begin = now_ns(CLOCK_MONOTONIC);
	int64_t done = 1;
	while (done < live_ticks) {
		int64_t chunk = done + 800 < live_ticks ? done + 800 : live_ticks;
		cdd_loop_run_live(&L, chunk);
		drop_records(&L);
		done = L.tick;
	}
	int64_t t_end = now_ns(CLOCK_MONOTONIC);
	double stepped_pct = seen_records ? 100.0 * (double)stepped_records / (double)seen_records : 0;
	cdd_hist wake = L.wake_hist, comp = L.compute_hist;
	uint64_t overruns = L.overruns;
	bool rt = L.rt_active, locked = L.mem_locked;
	int64_t live_done = L.tick;
	cdd_loop_free(&L);
	free(frames);

	printf("live loop: %" PRId64 " ticks at %.0f Hz in %.2f s, %s%s; the full core step ran in %.1f %% of the ticks\n",
	       live_done, rate, (double)(t_end - t_begin) * 1e-9, rt ? "SCHED_FIFO" : "no SCHED_FIFO",
	       locked ? " + mlockall" : "", stepped_pct);
	printf("  wake-up latency: p50 %.2f us, p99 %.2f us, p99.9 %.2f us, max %.2f us; overruns %" PRIu64 "\n",
	       cdd_hist_quantile(&wake, 0.5) / 1e3, cdd_hist_quantile(&wake, 0.99) / 1e3,
	       cdd_hist_quantile(&wake, 0.999) / 1e3, wake.max / 1e3, overruns);
	printf("  work per tick (drain + decode + health + step + hand-off): p50 %.2f us, p99 %.2f us, max %.2f us\n",
	       cdd_hist_quantile(&comp, 0.5) / 1e3, cdd_hist_quantile(&comp, 0.99) / 1e3, comp.max / 1e3);

	/* 2. Offline tick body back to back. */
	static cdd_loop O;
	/* The gauges carry the load at rest (zero gauges would read the arm's
	 * weight as a contact on every segment, the bias being the publisher's
	 * to find): no contact in the first half, then joint 3's torque step. */
	synth_opts so2 = { .ticks = 40000, .step_tick = 20000, .silent_msg = -1, .loaded = 1 };
	/* Offline as contactd --replay runs it: the replay's small record ring. */
	if (cfg.rt.ring_capacity > CDD_REPLAY_RING)
		cfg.rt.ring_capacity = CDD_REPLAY_RING;
	if (synth_frames(&so2, &frames, &nframes, err, sizeof err) || open_loop(&O, frames, nframes))
		return 1;
	/* A twin workspace steps on each tick's input right after the tick: the
	 * same work as the step inside it (same state, same contacts), timed in
	 * the same run, so the tick's cost beyond its own step is measured, not
	 * inferred from bench_core's step on other inputs. */
	cd_ws *twin = cd_ws_new(model);
	cd_io *twin_io = cd_io_new(model);
	if (!twin || !twin_io)
		return 1;
	cd_output twin_out = twin_io->out;
	cdd_hist tick, tstep, tover, tnc, tc;
	cdd_hist_reset(&tick);
	cdd_hist_reset(&tstep);
	cdd_hist_reset(&tover);
	cdd_hist_reset(&tnc);
	cdd_hist_reset(&tc);
	uint64_t resets = O.resets, active[2] = { 0, 0 };
	int64_t t0 = O.log[0].t_ns;
	for (int k = 0; k < 40000; k++) {
		int64_t t = t0 + 125000LL * k;
		int64_t a = now_ns(CLOCK_MONOTONIC);
		cdd_loop_tick(&O, t, t);
		int64_t b = now_ns(CLOCK_MONOTONIC);
		if (O.resets != resets) {
			cd_observer_reset(twin);
			resets = O.resets;
		}
		int64_t st = -1;
		if (O.stepped_before && O.last_step_mono == t) {
			int64_t c = now_ns(CLOCK_MONOTONIC);
			cd_step(model, twin, &O.in, &twin_out);
			st = now_ns(CLOCK_MONOTONIC) - c;
			active[k >= so2.step_tick] += twin_out.contacts.nactive > 0;
		}
		if (k >= 1000) {
			cdd_hist_add(&tick, b - a);
			cdd_hist_add(k < so2.step_tick ? &tnc : &tc, b - a);
			if (st >= 0) {
				cdd_hist_add(&tstep, st);
				cdd_hist_add(&tover, b - a > st ? b - a - st : 0);
			}
		}
		drop_records(&O);
	}
	cd_io_free(twin_io);
	cd_ws_free(twin);
	double period_us = 1e6 / rate;
	double p50 = cdd_hist_quantile(&tick, 0.5) / 1e3, p99 = cdd_hist_quantile(&tick, 0.99) / 1e3;
	double sp50 = cdd_hist_quantile(&tstep, 0.5) / 1e3, op50 = cdd_hist_quantile(&tover, 0.5) / 1e3;
	double ncp50 = cdd_hist_quantile(&tnc, 0.5) / 1e3, cp50 = cdd_hist_quantile(&tc, 0.5) / 1e3;
	printf("tick body offline (%" PRIu64 " ticks): p50 %.2f us, p99 %.2f us, max %.2f us; p99 = %.1f %% of the %.0f us period\n",
	       tick.count, p50, p99, tick.max / 1e3, 100 * p99 / period_us, period_us);
	printf("  its own step (cd_step on the tick's input, twin workspace): p50 %.2f us; beyond the step p50 %.2f us; "
	       "body / own step %.2f\n", sp50, op50, sp50 > 0 ? p50 / sp50 : 0.0);
	printf("  tick body p50 before the joint-3 torque step %.2f us (a contact active in %.1f %% of those ticks), "
	       "after it %.2f us (%.1f %%)\n", ncp50, 100.0 * (double)active[0] / so2.step_tick, cp50,
	       100.0 * (double)active[1] / (40000 - so2.step_tick));
	cdd_loop_free(&O);

	/* 3. Replay throughput through loop + publisher: every stream at full
	 * rate (the most a user can ask), then the default streams that
	 * contactd --replay --output --lcm-log writes. */
	double tps = 0, tpsd = 0;
	for (int pass = 0; pass < 2; pass++) {
		static cdd_loop Rs[2];
		cdd_loop *R = &Rs[pass];
		if (open_loop(R, frames, nframes))
			return 1;
		FILE *jf = fopen("/dev/null", "w");
		lcm_eventlog_t *el = lcm_eventlog_create("/dev/null", "w");
		cdd_pub P;
		if (!jf || !el || cdd_pub_init(&P, R, NULL, el, jf))
			return 1;
		if (pass == 1)
			cdd_streams_default(&P.streams, R->rate_hz, cfg.lcm.status_hz);
		int64_t r0 = now_ns(CLOCK_MONOTONIC);
		cdd_loop_run_offline(R, pub_drain, &P);
		int64_t r1 = now_ns(CLOCK_MONOTONIC);
		double v = (double)R->tick / ((double)(r1 - r0) * 1e-9);
		char st[160];
		cdd_streams_text(&P.streams, st, sizeof st);
		printf("offline replay with JSON lines (%s) + LCM log output: %" PRId64 " ticks in %.3f s = %.0f ticks/s "
		       "(%.1fx real time)\n", pass ? st : "all streams, full rate", R->tick, (double)(r1 - r0) * 1e-9, v,
		       v / rate);
		*(pass ? &tpsd : &tps) = v;
		cdd_pub_free(&P);
		fclose(jf);
		lcm_eventlog_destroy(el);
		cdd_loop_free(R);
	}
	/* Without outputs: the loop alone. */
	static cdd_loop R2;
	if (open_loop(&R2, frames, nframes))
		return 1;
	int64_t r0 = now_ns(CLOCK_MONOTONIC);
	cdd_loop_run_offline(&R2, drop_records, &R2);
	int64_t r1 = now_ns(CLOCK_MONOTONIC);
	double tps2 = (double)R2.tick / ((double)(r1 - r0) * 1e-9);
	printf("offline replay, loop only: %.0f ticks/s (%.1fx real time)\n", tps2, tps2 / rate);
	cdd_loop_free(&R2);
	free(frames);

	char path[4096];
	snprintf(path, sizeof path, "%s/daemon.json", dir);
	FILE *f = fopen(path, "w");
	if (!f) {
		fprintf(stderr, "bench_daemon: %s: %s\n", path, strerror(errno));
		return 1;
	}
	fprintf(f, "{\"live\":{\"rate_hz\":%.0f,\"seconds\":%.3f,\"ticks\":%" PRId64 ",\"sched_fifo\":%s,"
		"\"mlockall\":%s,\"wake_p50_us\":%.3f,\"wake_p99_us\":%.3f,\"wake_p999_us\":%.3f,"
		"\"wake_max_us\":%.3f,\"overruns\":%" PRIu64 ",\"work_p50_us\":%.3f,\"work_p99_us\":%.3f,"
		"\"work_max_us\":%.3f,\"stepped_pct\":%.2f},\"tick_offline\":{\"p50_us\":%.3f,\"p99_us\":%.3f,\"max_us\":%.3f,"
		"\"p99_fraction_of_period\":%.4f,\"own_step_p50_us\":%.3f,\"beyond_step_p50_us\":%.3f,"
		"\"body_over_own_step\":%.4f,\"no_contact_p50_us\":%.3f,\"contact_p50_us\":%.3f},\"replay\":{\"ticks_per_s_with_outputs\":%.0f,"
		"\"ticks_per_s_default_outputs\":%.0f,\"ticks_per_s_loop_only\":%.0f}}\n",
		rate, (double)(t_end - t_begin) * 1e-9, live_done, rt ? "true" : "false",
		locked ? "true" : "false", cdd_hist_quantile(&wake, 0.5) / 1e3,
		cdd_hist_quantile(&wake, 0.99) / 1e3, cdd_hist_quantile(&wake, 0.999) / 1e3,
		wake.max / 1e3, overruns, cdd_hist_quantile(&comp, 0.5) / 1e3,
		cdd_hist_quantile(&comp, 0.99) / 1e3, comp.max / 1e3, stepped_pct, p50, p99, tick.max / 1e3,
		p99 / period_us, sp50, op50, sp50 > 0 ? p50 / sp50 : 0.0, ncp50, cp50, tps, tpsd, tps2);
	fclose(f);
	printf("wrote %s\n", path);
	cd_model_free(model);
	return 0;
}
