/* contactd: CAN in, extended momentum observer at 8 kHz, contacts out on LCM.
 *
 *   contactd [--config FILE] [--check [--json]] [--strict] [--quiet]
 *   contactd --config FILE --replay LOG [--output out.jsonl [--streams LIST]] [--lcm-log out.lcm]
 *                  [--commands FILE]
 *
 * Live: validate everything, compute bus loads, open the buses, start the RT loop
 * (SCHED_FIFO, mlockall) and the LCM thread, sd_notify READY=1, feed the watchdog
 * while the loop advances, stop on SIGTERM/SIGINT with a final status (exit 0).
 * SIGHUP asks for a restart with the configuration as it now is on disk: it is
 * validated first; if valid, contactd stops as on SIGTERM and exits with
 * status 75 (EX_TEMPFAIL), which the unit's Restart=on-failure restarts; if
 * not, it says why and keeps running with the configuration it has.
 * Replay: the same loop fed from a candump log, timed by its timestamps;
 * SIGTERM/SIGINT end it after the current tick with everything written, the
 * final status and the summary (exit 0).
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "daemon/cmdauth.h"
#include "daemon/commands.h"
#include "daemon/config.h"
#include "daemon/lcmnet.h"
#include "daemon/outsign.h"
#include "daemon/loop.h"
#include "daemon/notify.h"
#include "daemon/publish.h"
#include "daemon/schedule.h"

#define CDD_EXIT_RESTART 75   /* EX_TEMPFAIL: SIGHUP, restart me with the new configuration */

/* Where make install puts contactd (its default configuration is under
 * PREFIX/share/contactd). daemon/module.mk rebuilds this file whenever PREFIX
 * changes, so an installed daemon always looks in its own prefix. */
#ifndef CONTACTD_PREFIX
#define CONTACTD_PREFIX "/usr/local"
#endif

static void usage(FILE *f)
{
	fputs("usage: contactd [--config FILE] [--check [--json]] [--strict] [--quiet]\n"
	      "       contactd [--config FILE] --replay LOG [--output OUT.jsonl [--streams LIST]]\n"
	      "                [--lcm-log OUT.lcm] [--commands FILE]\n"
	      "  --config FILE   configuration (default: $CONTACTD_CONFIG, else config/rig.yaml\n"
	      "                  of this build tree, else /etc/contactd/contactd.yaml, else\n"
	      "                  " CONTACTD_PREFIX "/share/contactd/rig.yaml)\n"
	      "  --check         validate the configuration and bus loads, list what the model\n"
	      "                  load ignored (warnings, notes), then exit\n"
	      "  --json          with --check: the daemon's reading of the configuration as\n"
	      "                  JSON on stdout (LCM URL and channels, rates, buses, names)\n"
	      "  --strict        refuse a configuration whose model load gave warnings\n"
	      "  --replay LOG    offline: process a candump log through the same loop, as fast\n"
	      "                  as possible, timed by the log's timestamps (no CAN, no root)\n"
	      "  --output FILE   offline: JSON lines of what --streams selects (docs/replay.md)\n"
	      "  --streams LIST  what --output keeps, comma-separated, applied in order:\n"
	      "                  residuals[/N] inputs[/N] contacts[/N] status[/N] heartbeat\n"
	      "                  events, all, default, none (/N: every Nth; /0: off); default:\n"
	      "                  residuals 100 Hz, contacts 100 Hz in contact and at every\n"
	      "                  change, status 1 Hz and at transitions, every event\n"
	      "  --lcm-log FILE  offline: every LCM message at full rate, as an LCM event log\n"
	      "  --commands FILE offline: commands at log times, as a cell controller sent them\n"
	      "                  live (set_payload at a grasp, ...; daemon/schedule.h)\n"
	      "  --quiet         no start-up report on stderr\n", f);
}

static int64_t now_ns(clockid_t c)
{
	struct timespec t;
	clock_gettime(c, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

typedef struct {
	cdd_loop *L;
	char report[1024];
	int setup_rc;
	_Atomic int setup_done;
} rt_arg;

static void *rt_thread(void *p)
{
	rt_arg *a = p;
	pthread_setname_np(pthread_self(), "contactd-rt");
	a->setup_rc = cdd_rt_setup(a->L, a->report, sizeof a->report);
	atomic_store(&a->setup_done, 1);
	if (a->setup_rc == 0)
		cdd_loop_run_live(a->L, 0);
	return NULL;
}

typedef struct {
	cdd_pub *P;
	cdd_commands *C;
	lcm_t *lcm;
	_Atomic int stop;
} lcm_arg;

static void *lcm_thread(void *p)
{
	lcm_arg *a = p;
	pthread_setname_np(pthread_self(), "contactd-lcm");
	/* Without commands nothing is received: there is no receive socket
	 * at all (LCM opens none for publishing alone). */
	int fd = cdd_commands_fd(a->C);
	bool rx = fd >= 0;
	struct pollfd pfd = { .fd = fd, .events = POLLIN };
	while (!atomic_load(&a->stop)) {
		/* Commands when there are any, records as soon as they come: a short
		 * sleep when idle keeps the hand-off latency near 100 us. */
		if (rx && poll(&pfd, 1, 0) > 0)
			cdd_commands_receive(a->C);
		int n = cdd_pub_consume(a->P);
		if (n == 0) {
			struct timespec ts = { 0, 100000 };
			nanosleep(&ts, NULL);
		}
		/* A stalled loop sends no records: keep the status coming from here. */
		if (n == 0) {
			int64_t t = now_ns(CLOCK_REALTIME);
			if (t - a->P->last_status_t_ns >= 3 * a->P->status_period_ns) {
				cdd_pub_status(a->P, t, CDD_STATUS_PERIODIC);
				a->P->last_status_t_ns = t;
			}
		}
	}
	cdd_pub_consume(a->P);
	return NULL;
}

static void drain_offline(void *p)
{
	cdd_pub_consume(p);
}

static cdd_loop *stop_loop;
static volatile sig_atomic_t stop_signal;

static void on_stop_signal(int sig)
{
	stop_signal = sig;
	if (stop_loop)
		cdd_loop_request_stop(stop_loop);   /* a lock-free atomic store */
}

static void ms_text(int64_t ns, char *buf, size_t len)
{
	snprintf(buf, len, "%.3f s", (double)ns * 1e-9);
}

/* What the loader and the replay found: every gap, jump, unknown frame. */
static void replay_summary(const cdd_loop *L, const cdd_pub *P, const char *log)
{
	const cd_candump_report *r = L->logrep;
	char a[32], b[32];
	if (!r)
		return;
	if (r->truncated)
		fprintf(stderr, "contactd: %s:%zu: last line cut off (no newline, not a frame): ignored\n", log,
			r->truncated_line);
	for (size_t i = 0; i < r->ngaps && i < CD_CANDUMP_NOTES; i++) {
		ms_text(r->gap[i].to_ns - r->gap[i].from_ns, a, sizeof a);
		fprintf(stderr, "contactd: %s:%zu: gap of %s without any frame%s\n", log, r->gap[i].line, a,
			r->gap[i].to_ns - r->gap[i].from_ns > CDD_REPLAY_SKIP_NS ? " (jumped over after the samples went stale)" : "");
	}
	if (r->ngaps > CD_CANDUMP_NOTES)
		fprintf(stderr, "contactd: %s: %zu more gaps\n", log, r->ngaps - CD_CANDUMP_NOTES);
	for (size_t i = 0; i < r->njumps && i < CD_CANDUMP_NOTES; i++) {
		ms_text(r->jump[i].from_ns - r->jump[i].to_ns, a, sizeof a);
		fprintf(stderr, "contactd: %s:%zu: time steps back by %s: replayed as a separate run after the one before\n",
			log, r->jump[i].line, a);
	}
	if (r->njumps > CD_CANDUMP_NOTES)
		fprintf(stderr, "contactd: %s: %zu more steps back\n", log, r->njumps - CD_CANDUMP_NOTES);
	if (r->resorted)
		fprintf(stderr, "contactd: %s: %zu frames out of order by less than 10 ms (merged interfaces): sorted\n",
			log, r->resorted);
	if (r->unmapped) {
		fprintf(stderr, "contactd: %s: %zu frames on interfaces the configuration does not name (", log,
			r->unmapped);
		for (int i = 0; i < 4 && r->unmapped_ifaces[i][0]; i++)
			fprintf(stderr, "%s%s", i ? ", " : "", r->unmapped_ifaces[i]);
		fprintf(stderr, "%s)\n", r->unmapped_ifaces[3][0] ? ", ..." : "");
	}
	if (P->have_last && P->last.unknown_frames)
		fprintf(stderr, "contactd: %s: %" PRIu64 " frames with ids the DBC does not know\n", log,
			P->last.unknown_frames);
	if (L->skipped_gaps) {
		ms_text(L->skipped_ns, b, sizeof b);
		fprintf(stderr, "contactd: %s: %" PRIu64 " gaps jumped over (%s of log not ticked through)\n", log,
			L->skipped_gaps, b);
	}
}

static int run_replay(cdd_loop *L, const char *log, const char *out, const cdd_streams *streams,
		      const char *lcmlog, const char *sched, bool quiet)
{
	char err[1024];
	int rc = cdd_loop_load_log(L, log, err, sizeof err);
	if (rc) {
		fprintf(stderr, "contactd: %s\n", err);
		return 1;
	}
	static cdd_schedule S;
	if (sched && (rc = cdd_schedule_load(&S, sched, err, sizeof err))) {
		fprintf(stderr, "contactd: %s\n", err);
		return 1;
	}
	FILE *jf = NULL;
	lcm_eventlog_t *el = NULL;
	if (out && !(jf = fopen(out, "w"))) {
		fprintf(stderr, "contactd: %s: cannot write: %s\n", out, strerror(errno));
		return 1;
	}
	/* Records are written whole by one fwrite each; a large buffer makes few
	 * system calls of them. */
	static char jbuf[1 << 20];
	if (jf)
		setvbuf(jf, jbuf, _IOFBF, sizeof jbuf);
	if (lcmlog && !(el = lcm_eventlog_create(lcmlog, "w"))) {
		fprintf(stderr, "contactd: %s: cannot write the LCM log\n", lcmlog);
		if (jf)
			fclose(jf);
		return 1;
	}
	cdd_pub P;
	if (cdd_pub_init(&P, L, NULL, el, jf)) {
		fprintf(stderr, "contactd: out of memory\n");
		return 1;
	}
	if (cdd_outsign_init(&P, false, err, sizeof err)) {
		fprintf(stderr, "contactd: %s: %s\n", L->cfg->path, err);
		cdd_pub_free(&P);
		return 1;
	}
	P.verbose = !quiet;
	P.streams = *streams;
	cdd_pub_jsonl_header(&P, L->cfg->path, log);
	/* A requested stop ends the replay between two ticks, with every
	 * record written whole, the final status and the summary. */
	stop_loop = L;
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_stop_signal;
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);
	int64_t w0 = now_ns(CLOCK_MONOTONIC);
	if (sched) {
		cdd_schedule_bind(&S, &P);
		cdd_loop_run_offline(L, cdd_schedule_drain, &S);
	} else {
		cdd_loop_run_offline(L, drain_offline, &P);
	}
	int64_t w1 = now_ns(CLOCK_MONOTONIC);
	signal(SIGTERM, SIG_IGN);
	signal(SIGINT, SIG_IGN);
	if (stop_signal)
		snprintf(P.final_cause, sizeof P.final_cause, "replay stopped by %s after %" PRId64 " ticks",
			 stop_signal == SIGINT ? "SIGINT" : "SIGTERM", L->tick);
	cdd_pub_status(&P, P.have_last ? P.last.t_ns + (int64_t)L->period_ns : 0, CDD_STATUS_FINAL);
	if (jf)
		fflush(jf);
	replay_summary(L, &P, log);
	if (stop_signal)
		fprintf(stderr, "contactd: %s\n", P.final_cause);
	if (!quiet)
		fprintf(stderr, "contactd: replayed %zu frames in %" PRId64 " ticks (%.3f s of log) in %.3f s: "
			"%.0f ticks/s; %" PRIu64 " residual messages, final state %s, %" PRIu64 " unmapped frames\n",
			L->nlog, L->tick, (double)L->tick * L->period_ns * 1e-9, (double)(w1 - w0) * 1e-9,
			(double)L->tick / ((double)(w1 - w0) * 1e-9), P.residuals_sent,
			cdd_state_name(P.last.state), L->unmapped);
	int bad = P.publish_errors != 0;
	if (bad)
		fprintf(stderr, "contactd: %" PRIu64 " messages could not be written\n", P.publish_errors);
	cdd_pub_free(&P);
	cdd_schedule_free(&S);
	if (jf && fclose(jf) != 0)
		bad = 1;
	if (el)
		lcm_eventlog_destroy(el);
	return bad;
}

/* SIGHUP: is the configuration on disk now one contactd would start with? */
static int config_ok(const char *path, char *err, size_t errlen)
{
	static cdd_config c;
	if (cdd_config_load(path, &c, err, errlen))
		return 0;
	cd_model *m = NULL;
	if (cd_model_load(path, &m, err, errlen))
		return 0;
	cd_model_free(m);
	return 1;
}

static int run_live(cdd_loop *L, bool quiet)
{
	char report[2048], err[1024];
	if (cdd_lcm_route_check(L->cfg, err, sizeof err)) {
		fprintf(stderr, "contactd: %s\n", err);
		return 1;
	}
	int rc = cdd_loop_open_buses(L, report, sizeof report);
	if (rc == -EAFNOSUPPORT) {
		fprintf(stderr, "contactd: this kernel has no SocketCAN support (PF_CAN: %s); "
			"use --replay LOG for offline processing\n", strerror(-rc));
		return 1;
	}
	if (!quiet && report[0])
		fputs(report, stderr);
	lcm_t *lcm = lcm_create(L->cfg->lcm.url);
	if (!lcm) {
		fprintf(stderr, "contactd: %s: key 'lcm.url': cannot create LCM for '%s'\n",
			L->cfg->path, L->cfg->lcm.url);
		return 1;
	}
	cdd_pub P;
	if (cdd_pub_init(&P, L, lcm, NULL, NULL)) {
		lcm_destroy(lcm);
		return 1;
	}
	P.verbose = !quiet;
	/* Signed outputs: what a supervisor believes (docs/safety.md). */
	if (cdd_outsign_init(&P, true, err, sizeof err)) {
		fprintf(stderr, "contactd: %s: %s\n", L->cfg->path, err);
		cdd_pub_free(&P);
		lcm_destroy(lcm);
		return 1;
	}
	if (!P.sign)
		fprintf(stderr, "contactd: warning: lcm.sign_key is not set: the outputs are not signed, and a supervisor "
			"that checks signatures stops on them (docs/safety.md)\n");
	cdd_commands CMD;
	if (cdd_commands_init(&CMD, &P, now_ns(CLOCK_REALTIME), err, sizeof err)) {
		fprintf(stderr, "contactd: commands.enabled is true and the key cannot be used: %s\n", err);
		cdd_pub_free(&P);
		lcm_destroy(lcm);
		return 1;
	}
	/* Commands off: no receiver, so nothing on the network is read. On,
	 * a receiver of contactd's own takes only loopback's datagrams
	 * (unless lcm.network) and checks every length (wire/wire.h). */
	if (cdd_commands_subscribe(&CMD, err, sizeof err)) {
		fprintf(stderr, "contactd: %s: key 'lcm.url': cannot take commands: %s\n", L->cfg->path, err);
		cdd_pub_free(&P);
		lcm_destroy(lcm);
		return 1;
	}

	/* Signals are taken synchronously by this thread only. */
	sigset_t sigs;
	sigemptyset(&sigs);
	sigaddset(&sigs, SIGTERM);
	sigaddset(&sigs, SIGINT);
	sigaddset(&sigs, SIGHUP);
	pthread_sigmask(SIG_BLOCK, &sigs, NULL);
	signal(SIGPIPE, SIG_IGN);

	rt_arg ra = { .L = L };
	atomic_init(&ra.setup_done, 0);
	lcm_arg la = { .P = &P, .C = &CMD, .lcm = lcm };
	atomic_init(&la.stop, 0);
	pthread_t rt, lt;
	if (pthread_create(&lt, NULL, lcm_thread, &la) != 0) {
		fprintf(stderr, "contactd: cannot start the LCM thread\n");
		return 1;
	}
	/* The loop's stack: what it prefaults plus room for everything it calls. */
	pthread_attr_t attr;
	pthread_attr_init(&attr);
	pthread_attr_setstacksize(&attr, ((size_t)L->cfg->rt.prefault_stack_kb + 512) * 1024);
	int prc = pthread_create(&rt, &attr, rt_thread, &ra);
	pthread_attr_destroy(&attr);
	if (prc != 0) {
		fprintf(stderr, "contactd: cannot start the real-time thread\n");
		atomic_store(&la.stop, 1);
		pthread_join(lt, NULL);
		return 1;
	}
	while (!atomic_load(&ra.setup_done))
		usleep(1000);
	if (ra.report[0] && (!quiet || ra.setup_rc))
		fputs(ra.report, stderr);
	int status = 0;
	if (ra.setup_rc) {
		fprintf(stderr, "contactd: rt.require is true and real-time scheduling is not available; refusing to run\n");
		status = 1;
		pthread_join(rt, NULL);
		goto stop_lcm;
	}
	/* Ready once the loop is ticking. */
	while (atomic_load(&L->tick_pub) == 0)
		usleep(100);
	cdd_notify nt;
	cdd_notify_init(&nt, now_ns(CLOCK_MONOTONIC));
	char st[160];
	snprintf(st, sizeof st, "running at %.0f Hz%s", L->rate_hz,
		 L->rt_active ? " (SCHED_FIFO)" : " (no real-time scheduling)");
	cdd_notify_ready(st);
	if (!quiet)
		fprintf(stderr, "contactd: %s, publishing on %s\n", st, L->cfg->lcm.url);

	struct timespec to = { 0, 10 * 1000 * 1000 };
	for (;;) {
		int sig = sigtimedwait(&sigs, NULL, &to);
		if (sig == SIGTERM || sig == SIGINT)
			break;
		if (sig == SIGHUP) {
			/* Restart only into a configuration that would start. */
			if (config_ok(L->cfg->path, err, sizeof err)) {
				fprintf(stderr, "contactd: SIGHUP: %s is valid; stopping for a restart (exit status %d)\n",
					L->cfg->path, CDD_EXIT_RESTART);
				snprintf(P.final_cause, sizeof P.final_cause, "restart requested (SIGHUP)");
				status = CDD_EXIT_RESTART;
				break;
			}
			fprintf(stderr, "contactd: SIGHUP: the configuration is not valid, keeping the running one: %s\n", err);
		}
		cdd_notify_poll(&nt, now_ns(CLOCK_MONOTONIC), atomic_load(&L->tick_pub));
	}
	cdd_notify_stopping(status == CDD_EXIT_RESTART ? "restarting" : "stopping");
	cdd_loop_request_stop(L);
	pthread_join(rt, NULL);
stop_lcm:
	atomic_store(&la.stop, 1);
	pthread_join(lt, NULL);
	cdd_pub_status(&P, now_ns(CLOCK_REALTIME), CDD_STATUS_FINAL);
	if (!quiet)
		fprintf(stderr, "contactd: stopped after %" PRId64 " ticks; %" PRIu64 " overruns, "
			"wake-up latency p50 %" PRId64 " ns p99 %" PRId64 " ns max %" PRId64 " ns, ring drops %" PRIu64 "\n",
			L->tick, L->overruns, cdd_hist_quantile(&L->wake_hist, 0.5),
			cdd_hist_quantile(&L->wake_hist, 0.99), L->wake_hist.count ? L->wake_hist.max : 0,
			cdd_ring_drops(&L->ring));
	cdd_commands_unsubscribe(&CMD);
	cdd_pub_free(&P);
	lcm_destroy(lcm);
	return status;
}

static void json_str(const char *s)
{
	putchar('"');
	for (; *s; s++) {
		if (*s == '"' || *s == '\\')
			printf("\\%c", *s);
		else if ((unsigned char)*s < 0x20)
			printf("\\u%04x", *s);
		else
			putchar(*s);
	}
	putchar('"');
}

/* --check --json: what the daemon read, for the tools that listen to it
 * (contactd-view --live, the supervisors): they take the URL and channels
 * from here instead of reading the YAML their own way. */
static void print_check_json(const cdd_config *c, const cd_model *m, const char *config, double rate_hz)
{
	printf("{\"config\":");
	json_str(config);
	printf(",\"rate_hz\":%.17g,\"lcm\":{\"url\":", rate_hz);
	json_str(c->lcm.url);
	printf(",\"network\":%s,\"channels\":{\"residual\":", c->lcm.network ? "true" : "false");
	json_str(c->lcm.ch_residual);
	printf(",\"contacts\":");
	json_str(c->lcm.ch_contacts);
	printf(",\"status\":");
	json_str(c->lcm.ch_status);
	printf(",\"events\":");
	json_str(c->lcm.ch_events);
	printf(",\"command\":");
	json_str(c->lcm.ch_command);
	printf(",\"ack\":");
	json_str(c->lcm.ch_ack);
	printf("},\"residual_decimation\":%d,\"status_hz\":%.17g,\"contacts_hz\":%.17g},",
	       c->lcm.residual_decimation, c->lcm.status_hz, c->lcm.contacts_hz);
	printf("\"joints\":[");
	for (int j = 0; j < cd_model_joint_count(m); j++)
		printf("%s", j ? "," : ""), json_str(cd_model_joint_name(m, j));
	printf("],\"sensors\":[");
	for (int s = 0; s < cd_model_sensor_count(m); s++)
		printf("%s", s ? "," : ""), json_str(cd_model_sensor_name(m, s));
	printf("],\"buses\":[");
	for (int b = 0; b < c->nbuses; b++) {
		printf("%s{\"name\":", b ? "," : "");
		json_str(c->bus[b].name);
		printf(",\"iface\":");
		json_str(c->bus[b].iface);
		printf(",\"fd\":%s}", c->bus[b].fd ? "true" : "false");
	}
	printf("],\"commands\":{\"enabled\":%s}}\n", c->commands.enabled ? "true" : "false");
	fflush(stdout);
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "config", required_argument, 0, 'c' },
		{ "replay", required_argument, 0, 'r' },
		{ "output", required_argument, 0, 'o' },
		{ "lcm-log", required_argument, 0, 'l' },
		{ "streams", required_argument, 0, 'S' },
		{ "commands", required_argument, 0, 'C' },
		{ "check", no_argument, 0, 'k' },
		{ "json", no_argument, 0, 'j' },
		{ "strict", no_argument, 0, 's' },
		{ "quiet", no_argument, 0, 'q' },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	const char *config = NULL, *replay = NULL, *out = NULL, *lcmlog = NULL, *streams = NULL, *sched = NULL;
	bool check = false, quiet = false, strict = false, json = false;
	int o;
	while ((o = getopt_long(argc, argv, "c:r:o:l:S:C:ksqhj", opts, NULL)) != -1) {
		switch (o) {
		case 'c': config = optarg; break;
		case 'r': replay = optarg; break;
		case 'o': out = optarg; break;
		case 'l': lcmlog = optarg; break;
		case 'S': streams = optarg; break;
		case 'C': sched = optarg; break;
		case 'k': check = true; break;
		case 'j': json = true; break;
		case 's': strict = true; break;
		case 'q': quiet = true; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 2;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "contactd: unexpected argument '%s'\n", argv[optind]);
		usage(stderr);
		return 2;
	}
	if (json && !check) {
		fprintf(stderr, "contactd: --json goes with --check\n");
		return 2;
	}
	if ((out || lcmlog) && !replay) {
		fprintf(stderr, "contactd: --output and --lcm-log need --replay\n");
		return 2;
	}
	if (streams && !out) {
		fprintf(stderr, "contactd: --streams selects what --output writes: give --output FILE\n");
		return 2;
	}
	if (sched && !replay) {
		fprintf(stderr, "contactd: --commands needs --replay (live, commands come over LCM: docs/supervisor.md)\n");
		return 2;
	}
	char defpath[PATH_MAX];
	if (!config) {
		if (cdd_config_default_path(argv[0], CONTACTD_PREFIX, defpath, sizeof defpath)) {
			fprintf(stderr, "contactd: no configuration given and none found: neither "
				"/etc/contactd/contactd.yaml nor %s is readable (give --config FILE)\n", defpath);
			return 1;
		}
		config = defpath;
	}

	static cdd_config cfg;
	static cdd_loop L;
	char err[1024];
	if (cdd_config_load(config, &cfg, err, sizeof err)) {
		fprintf(stderr, "contactd: %s\n", err);
		return 1;
	}
	cd_model *model = NULL;
	int rc = cd_model_load(config, &model, err, sizeof err);
	if (rc) {
		fprintf(stderr, "contactd: %s\n", err);
		return 1;
	}
	/* What the model load ignored or assumed (core/diag.hpp). */
	for (int i = 0; i < cd_model_warning_count(model); i++)
		fprintf(stderr, "contactd: %s\n", cd_model_warning(model, i));
	for (int i = 0; check && i < cd_model_note_count(model); i++)
		fprintf(stderr, "contactd: %s\n", cd_model_note(model, i));
	if (strict && cd_model_warning_count(model) > 0) {
		fprintf(stderr, "contactd: %s: %d model warning(s) and --strict: refused\n", config,
			cd_model_warning_count(model));
		cd_model_free(model);
		return 1;
	}
	if (replay && cfg.rt.ring_capacity > CDD_REPLAY_RING)
		cfg.rt.ring_capacity = CDD_REPLAY_RING;
	if (cdd_loop_init(&L, &cfg, model, replay == NULL, err, sizeof err)) {
		fprintf(stderr, "contactd: %s\n", err);
		cd_model_free(model);
		return 1;
	}
	char report[2048];
	if (cdd_loop_busload(&L, report, sizeof report, err, sizeof err)) {
		fputs(report, stderr);
		fprintf(stderr, "contactd: %s\n", err);
		cdd_loop_free(&L);
		cd_model_free(model);
		return 1;
	}
	cdd_config_warn_model(&cfg, model, L.ws);
	/* Counters tell a silence shorter than their wrap only: a longer one must
	 * make the joint stale, or it is taken for a step of a few cycles. */
	if (cfg.rt.step_on_counters)
		for (int j = 0; j < L.njoints; j++) {
			int64_t wrap = cd_devset_joint_clock_wrap_ns(L.ds, (unsigned)L.joint_dev[j]);
			const cd_joint_config *jc = &cfg.joint[L.joint_dev[j]];
			if (wrap > 0 && jc->pos.max_age_ns >= wrap)
				cdd_config_warn(&cfg, "%s:%d: rt.timebase counters: joint '%s': max_age_us %lld is not below "
						"its counter's wrap (%lld us): a silence that long is taken for a short one",
						cfg.path, cfg.rt.timebase_line, jc->name, (long long)(jc->pos.max_age_ns / 1000),
						(long long)(wrap / 1000));
		}
	/* What the DBC reader read its own way (it changes decoding). */
	for (uint32_t w = 0; w < L.dbc.n_warnings; w++)
		cdd_config_warn(&cfg, "%s:%u: %s%s",
				L.dbc.warnings[w].source ? L.dbc.warnings[w].source : cfg.dbc_path,
				L.dbc.warnings[w].line, L.dbc.warnings[w].text,
				L.dbc.warnings[w].count > 1 ? " (and more like it)" : "");
	if (!quiet || check) {
		fputs(report, stderr);
		for (const char *w = cfg.warnings; *w;) {
			const char *nl = strchr(w, '\n');
			fprintf(stderr, "warning: %.*s\n", (int)(nl ? nl - w : (long)strlen(w)), w);
			w = nl ? nl + 1 : w + strlen(w);
		}
	}
	int status = 0;
	if (check) {
		/* Every frame contactd will ever send, bus by bus (nothing unless
		 * configured; docs/safety.md); before the checks below, so that a
		 * refusal is the last line. */
		for (int b = 0; b < cfg.nbuses; b++) {
			char tx[4096];
			cdd_tx_describe(&cfg, b, L.rate_hz, tx, sizeof tx);
			fputs(tx, stderr);
		}
	}
	if (check && cfg.commands.enabled) {
		/* The key is part of the configuration: check it as the start would. */
		cdd_key k;
		if (cdd_key_load(cfg.commands.key_file, &k, err, sizeof err)) {
			fprintf(stderr, "contactd: commands.enabled is true and the key cannot be used: %s\n", err);
			status = 1;
		}
		memset(&k, 0, sizeof k);
	}
	if (check && cdd_outsign_check(&cfg, err, sizeof err)) {
		fprintf(stderr, "contactd: %s: %s\n", config, err);
		status = 1;
	}
	if (check) {
		/* Not the configuration's fault, but the start would refuse it. */
		if (cdd_lcm_route_check(&cfg, err, sizeof err))
			fprintf(stderr, "note: on this host the start would be refused: %s\n", err);
		if (!status)
			fprintf(stderr, "contactd: %s: configuration valid (%d joints, %d sensors, %d buses, %.0f Hz)\n",
				config, L.njoints, L.nsensors, L.nbuses, L.rate_hz);
		if (!status && json)
			print_check_json(&cfg, model, config, L.rate_hz);
	} else if (replay) {
		cdd_streams st;
		cdd_streams_default(&st, L.rate_hz, cfg.lcm.status_hz);
		if (streams && cdd_streams_parse(streams, &st, L.rate_hz, cfg.lcm.status_hz, err, sizeof err)) {
			fprintf(stderr, "contactd: %s\n", err);
			status = 2;
		} else {
			status = run_replay(&L, replay, out, &st, lcmlog, sched, quiet);
		}
	}
	else
		status = run_live(&L, quiet);
	cdd_loop_free(&L);
	cd_model_free(model);
	return status;
}
