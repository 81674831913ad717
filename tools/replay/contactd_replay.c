/* contactd-replay: plays a candump log onto SocketCAN interfaces with the
 * log's own spacing, paced by absolute clock_nanosleep deadlines so 125 us
 * gaps hold over long runs (can-utils' canplayer polls and cannot).
 *
 *   contactd-replay LOG [logif=iface ...] [--speed X] [--loops N]
 *                   [--send-timeout-us U] [--rt PRIO] [--json FILE] [--quiet] [--dry-run]
 *
 * --dry-run paces the log exactly the same way but opens no socket and sends
 * nothing: it measures the pacing alone, on hosts without CAN.
 * Frames of a log interface with no mapping are skipped (and counted) when any
 * mapping is given; with none, each goes to the interface of the same name.
 * A full socket queue (ENOBUFS) is retried until the send timeout (default:
 * half the gap to the next frame, at least 20 us); a frame still refused is
 * counted as unsent and the replay goes on; so is every frame for an
 * interface that is down (reopened with back-off when it returns).
 * Exit status: 0 all sent, 3 some frames unsent, 1 error, 2 usage.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include "drivers/can_bus.h"
#include "drivers/candump.h"

#define MAX_MAP 16

struct rec {
	cd_frame f;
	int out; /* index into outs[], -1 = unmapped */
};

struct out {
	char logif[CD_IFNAME_MAX], ifname[CD_IFNAME_MAX];
	bool fd;
	cd_bus bus;
	uint64_t total, sent, unsent, enobufs_retried;
};

static int64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static int cmp_i64(const void *a, const void *b)
{
	int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
	return x < y ? -1 : x > y;
}

static void usage(void)
{
	fprintf(stderr, "usage: contactd-replay LOG [logif=iface ...] [--speed X] [--loops N]\n"
	                "       [--send-timeout-us U] [--rt PRIO] [--json FILE] [--quiet] [--dry-run]\n"
	                "exit status: 0 all sent, 3 some frames unsent, 1 error, 2 usage\n");
}

/* Reads the log; returns the record count or -1 with a message printed. */
static long load_log(const char *path, struct rec **out_recs, struct out *outs, int *n_outs,
		     bool mapped, long *skipped)
{
	FILE *f = fopen(path, "r");
	if (!f) {
		fprintf(stderr, "contactd-replay: %s: %s\n", path, strerror(errno));
		return -1;
	}
	size_t cap = 1 << 16, n = 0;
	struct rec *r = malloc(cap * sizeof *r);
	char *line = NULL;
	size_t lcap = 0;
	ssize_t len;
	long lineno = 0;
	if (!r)
		goto oom;
	while ((len = getline(&line, &lcap, f)) >= 0) {
		cd_candump_rec cr;
		char err[128];
		lineno++;
		int rc = cd_candump_parse(line, (size_t)len, &cr, err, sizeof err);
		if (rc == 1)
			continue;
		if (rc < 0) {
			fprintf(stderr, "contactd-replay: %s:%ld: %s\n", path, lineno, err);
			goto fail;
		}
		int o;
		for (o = 0; o < *n_outs; o++)
			if (!strcmp(outs[o].logif, cr.iface))
				break;
		if (o == *n_outs) {
			if (mapped) {
				(*skipped)++;
				continue;
			}
			if (*n_outs == MAX_MAP) {
				fprintf(stderr, "contactd-replay: %s:%ld: more than %d interfaces\n", path, lineno, MAX_MAP);
				goto fail;
			}
			memset(&outs[o], 0, sizeof outs[o]);
			snprintf(outs[o].logif, sizeof outs[o].logif, "%s", cr.iface);
			snprintf(outs[o].ifname, sizeof outs[o].ifname, "%s", cr.iface);
			(*n_outs)++;
		}
		if (n && cr.frame.t_ns < r[n - 1].f.t_ns) {
			fprintf(stderr, "contactd-replay: %s:%ld: timestamp goes backwards\n", path, lineno);
			goto fail;
		}
		if (cr.frame.flags & CD_FRAME_FD)
			outs[o].fd = true;
		if (n == cap) {
			struct rec *nr = realloc(r, 2 * cap * sizeof *r);
			if (!nr)
				goto oom;
			r = nr;
			cap *= 2;
		}
		r[n].f = cr.frame;
		r[n].out = o;
		outs[o].total++;
		n++;
	}
	free(line);
	fclose(f);
	*out_recs = r;
	return (long)n;
oom:
	fprintf(stderr, "contactd-replay: out of memory reading %s\n", path);
fail:
	free(line);
	free(r);
	fclose(f);
	return -1;
}

int main(int argc, char **argv)
{
	const char *log = NULL, *json = NULL;
	double speed = 1.0;
	long loops = 1, send_timeout_us = -1;
	int rt = 0;
	bool quiet = false, dry = false;
	struct out outs[MAX_MAP];
	int n_outs = 0;

	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		char *end;
		if (!strcmp(a, "--speed") && i + 1 < argc) {
			speed = strtod(argv[++i], &end);
			if (*end || !(speed > 0) || !isfinite(speed)) {
				fprintf(stderr, "contactd-replay: --speed: expected a positive number, got '%s'\n", argv[i]);
				return 2;
			}
		} else if (!strcmp(a, "--loops") && i + 1 < argc) {
			loops = strtol(argv[++i], &end, 10);
			if (*end || loops < 1) {
				fprintf(stderr, "contactd-replay: --loops: expected an integer >= 1, got '%s'\n", argv[i]);
				return 2;
			}
		} else if (!strcmp(a, "--send-timeout-us") && i + 1 < argc) {
			send_timeout_us = strtol(argv[++i], &end, 10);
			if (*end || send_timeout_us < 0) {
				fprintf(stderr, "contactd-replay: --send-timeout-us: expected an integer >= 0, got '%s'\n", argv[i]);
				return 2;
			}
		} else if (!strcmp(a, "--rt") && i + 1 < argc) {
			rt = atoi(argv[++i]);
			if (rt < 1 || rt > 99) {
				fprintf(stderr, "contactd-replay: --rt: expected a priority 1..99, got '%s'\n", argv[i]);
				return 2;
			}
		} else if (!strcmp(a, "--json") && i + 1 < argc) {
			json = argv[++i];
		} else if (!strcmp(a, "--quiet")) {
			quiet = true;
		} else if (!strcmp(a, "--dry-run")) {
			dry = true;
		} else if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
			usage();
			return 0;
		} else if (a[0] == '-') {
			fprintf(stderr, "contactd-replay: unknown option '%s'\n", a);
			usage();
			return 2;
		} else if (strchr(a, '=')) {
			const char *eq = strchr(a, '=');
			size_t l = (size_t)(eq - a);
			if (n_outs == MAX_MAP || l == 0 || l >= CD_IFNAME_MAX || !eq[1] || strlen(eq + 1) >= CD_IFNAME_MAX) {
				fprintf(stderr, "contactd-replay: bad mapping '%s': expected logif=iface (names < %d chars, at most %d)\n",
					a, CD_IFNAME_MAX, MAX_MAP);
				return 2;
			}
			memset(&outs[n_outs], 0, sizeof outs[n_outs]);
			memcpy(outs[n_outs].logif, a, l);
			snprintf(outs[n_outs].ifname, sizeof outs[n_outs].ifname, "%s", eq + 1);
			n_outs++;
		} else if (!log) {
			log = a;
		} else {
			usage();
			return 2;
		}
	}
	if (!log) {
		usage();
		return 2;
	}
	bool mapped = n_outs > 0;
	long skipped = 0;
	struct rec *recs = NULL;
	long n = load_log(log, &recs, outs, &n_outs, mapped, &skipped);
	if (n < 0)
		return 1;
	if (n == 0) {
		fprintf(stderr, "contactd-replay: %s: no frames to send\n", log);
		free(recs);
		return 1;
	}

	/* Several log interfaces may map to one target: share one socket. */
	int owner[MAX_MAP];
	for (int o = 0; o < n_outs; o++) {
		owner[o] = o;
		for (int p = 0; p < o; p++)
			if (!strcmp(outs[p].ifname, outs[o].ifname)) {
				owner[o] = p;
				outs[p].fd |= outs[o].fd;
				break;
			}
	}
	for (int o = 0; o < n_outs; o++) {
		if (owner[o] != o || !outs[o].total || dry)
			continue;
		cd_bus_config cfg;
		memset(&cfg, 0, sizeof cfg);
		snprintf(cfg.ifname, sizeof cfg.ifname, "%s", outs[o].ifname);
		cfg.fd = outs[o].fd;
		cfg.n_ids = 0; /* transmit only: receive nothing */
		int rc = cd_bus_init(&outs[o].bus, &cfg);
		if (!rc)
			rc = cd_bus_open(&outs[o].bus);
		if (rc) {
			fprintf(stderr, "contactd-replay: %s: cannot open%s: %s\n", outs[o].ifname,
				cfg.fd ? " for CAN FD" : "", strerror(-rc));
			free(recs);
			return 1;
		}
	}

	/* The default 50 us timer slack would be most of a 125 us gap. */
	prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
	if (rt) {
		struct sched_param sp = { .sched_priority = rt };
		if (mlockall(MCL_CURRENT | MCL_FUTURE))
			fprintf(stderr, "contactd-replay: warning: mlockall: %s\n", strerror(errno));
		if (sched_setscheduler(0, SCHED_FIFO, &sp))
			fprintf(stderr, "contactd-replay: warning: SCHED_FIFO %d: %s (continuing)\n", rt, strerror(errno));
	}

	/* One wake-up per distinct timestamp; frames sharing one go back to back. */
	long groups = 0;
	for (long i = 0; i < n; i++)
		if (i == 0 || recs[i].f.t_ns != recs[i - 1].f.t_ns)
			groups++;
	int64_t *late = malloc((size_t)(groups * loops) * sizeof *late);
	if (!late) {
		fprintf(stderr, "contactd-replay: out of memory\n");
		free(recs);
		return 1;
	}
	int64_t t0 = recs[0].f.t_ns, span = recs[n - 1].f.t_ns - t0;
	/* Loops continue the log's own rhythm: the next pass starts one median
	 * gap after the last frame. */
	int64_t gap = n > 1 ? span / (groups > 1 ? groups - 1 : 1) : 125000;
	int64_t start = mono_ns() + 2000000; /* 2 ms lead so the first deadline is in the future */
	long nl = 0;
	int64_t prev_target = 0;
	for (long L = 0; L < loops; L++) {
		int64_t loop_off = (int64_t)((double)L * (double)(span + gap) / speed);
		for (long i = 0; i < n; i++) {
			int64_t target = start + loop_off + (int64_t)((double)(recs[i].f.t_ns - t0) / speed);
			if (i == 0 || target != prev_target) {
				struct timespec ts = { .tv_sec = target / 1000000000LL, .tv_nsec = target % 1000000000LL };
				while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
					;
				late[nl++] = mono_ns() - target;
				prev_target = target;
			}
			struct out *o = &outs[recs[i].out];
			cd_bus *b = &outs[owner[recs[i].out]].bus;
			if (dry)
				continue;
			int64_t to;
			if (send_timeout_us >= 0) {
				to = send_timeout_us * 1000LL;
			} else {
				int64_t next = i + 1 < n ? (int64_t)((double)(recs[i + 1].f.t_ns - recs[i].f.t_ns) / speed) : gap;
				to = next / 2 > 20000 ? next / 2 : 20000;
			}
			cd_frame f = recs[i].f;
			/* A bus that went down is reopened by the drivers' back-off; until
			 * then its frames count as unsent. */
			if (cd_bus_get_state(b) == CD_BUS_DOWN)
				cd_bus_service(b, mono_ns());
			int rc = cd_bus_send(b, &f);
			if (rc == -ENOBUFS || rc == -EAGAIN) {
				/* cd_bus_send counted it unsent; a later success is ours to
				 * note, the bus statistics keep the attempt. */
				o->enobufs_retried++;
				rc = to > 0 ? cd_bus_send_blocking(b, &f, to) : rc;
			}
			if (rc == 0)
				o->sent++;
			else
				o->unsent++;
		}
	}

	uint64_t total = 0, sent = 0, unsent = 0, retried = 0;
	for (int o = 0; o < n_outs; o++) {
		total += outs[o].total * (uint64_t)loops;
		sent += outs[o].sent;
		unsent += outs[o].unsent;
		retried += outs[o].enobufs_retried;
	}
	qsort(late, (size_t)nl, sizeof *late, cmp_i64);
	double mean = 0;
	for (long i = 0; i < nl; i++)
		mean += (double)late[i];
	mean /= (double)nl;
	int64_t p50 = late[nl / 2], p99 = late[(long)((double)(nl - 1) * 0.99)], mx = late[nl - 1];
	double wall = (double)(mono_ns() - start) / 1e9;

	if (!quiet) {
		printf("contactd-replay: %s: %" PRIu64 " frames, %ld wake-ups (%ld loop(s)), speed %.3g, %.3f s%s\n",
		       log, total, nl, loops, speed, wall, dry ? " (dry run: nothing sent)" : "");
		printf("  timing error (wake-up after deadline): mean %.1f us, p50 %.1f us, p99 %.1f us, max %.1f us\n",
		       mean / 1e3, (double)p50 / 1e3, (double)p99 / 1e3, (double)mx / 1e3);
		printf("  sent %" PRIu64 ", unsent %" PRIu64 ", ENOBUFS retried %" PRIu64 ", skipped (unmapped) %ld\n",
		       sent, unsent, retried, skipped);
		for (int o = 0; o < n_outs; o++)
			if (outs[o].total)
				printf("  %s -> %s: %" PRIu64 " sent, %" PRIu64 " unsent\n", outs[o].logif, outs[o].ifname,
				       outs[o].sent, outs[o].unsent);
	}
	if (json) {
		FILE *jf = fopen(json, "w");
		if (!jf) {
			fprintf(stderr, "contactd-replay: %s: %s\n", json, strerror(errno));
		} else {
			fprintf(jf, "{\"frames\":%" PRIu64 ",\"sent\":%" PRIu64 ",\"unsent\":%" PRIu64
				    ",\"enobufs_retried\":%" PRIu64 ",\"skipped\":%ld,\"wakeups\":%ld,\"loops\":%ld,"
				    "\"speed\":%g,\"dry_run\":%s,\"wall_s\":%.6f,\"late_mean_us\":%.3f,\"late_p50_us\":%.3f,"
				    "\"late_p99_us\":%.3f,\"late_max_us\":%.3f,\"buses\":[",
				total, sent, unsent, retried, skipped, nl, loops, speed, dry ? "true" : "false", wall, mean / 1e3,
				(double)p50 / 1e3, (double)p99 / 1e3, (double)mx / 1e3);
			bool first = true;
			for (int o = 0; o < n_outs; o++) {
				if (!outs[o].total)
					continue;
				fprintf(jf, "%s{\"log\":\"%s\",\"iface\":\"%s\",\"frames\":%" PRIu64 ",\"sent\":%" PRIu64
					    ",\"unsent\":%" PRIu64 "}",
					first ? "" : ",", outs[o].logif, outs[o].ifname, outs[o].total * (uint64_t)loops,
					outs[o].sent, outs[o].unsent);
				first = false;
			}
			fprintf(jf, "]}\n");
			fclose(jf);
		}
	}
	for (int o = 0; o < n_outs; o++)
		if (owner[o] == o && outs[o].total && !dry)
			cd_bus_close(&outs[o].bus);
	free(late);
	free(recs);
	return unsent ? 3 : 0;
}
