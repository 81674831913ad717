/* contactd-monitor: a live terminal view of a running contactd, from LCM.
 *
 *   contactd-monitor [--config FILE] [--url URL] [--network] [--json] [--once]
 *                    [--interval S] [--timeout S] [--count N]
 *                    [--status-channel C] [--residual-channel C] [--contacts-channel C]
 *
 * Channels and URL come from the configuration's `lcm:` section (the same file
 * the daemon reads), overridden by the options. Every --interval seconds it
 * prints the newest status, residuals and contacts: redrawn in place on a
 * terminal, as successive blocks (or JSON lines) on a pipe or a log file.
 *
 * It receives through contactd's own LCM receiver (wire/wire.h): every
 * length checked before a copy, and datagrams from loopback only unless
 * lcm.network or --network.
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>
#include <unistd.h>
#include "lcmtypes/contactd_checked.h"
#include "tools/monitor/lcmconf.h"
#include "tools/monitor/view.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* The residuals arrive at up to 8 kHz, possibly on the robot PC that runs the
 * real-time loop: the handlers only keep the newest raw message (one memcpy,
 * no allocation once the buffer has grown); decoding happens at display rate.
 * Each message is checked (cdl_check, a bounds walk that allocates nothing)
 * as it arrives, so one that does not check is counted even when a good one
 * follows before the next display, and never replaces the last good one. */
typedef struct {
	const cdl_type *type;
	void *buf;
	size_t len, cap;
	int64_t count;    /* messages received */
	int64_t good;     /* of them, the ones that checked; buf holds the newest */
	double t;
	int64_t taken;    /* good at the last decode */
	long bad;         /* messages that did not check */
	char why[160];    /* the last one's reason */
} raw_slot;

static void on_raw(const cdw_msg *rb, void *u)
{
	raw_slot *r = u;
	r->count++;
	char why[sizeof r->why];   /* cdl_check clears it: a good message must not erase the last reason */
	if (cdl_check(r->type, rb->data, rb->len, why, sizeof why) != 0) {
		r->bad++;
		memcpy(r->why, why, sizeof why);
		return;
	}
	if (rb->len > r->cap) {
		void *nb = realloc(r->buf, rb->len);
		if (!nb)
			return;
		r->buf = nb;
		r->cap = rb->len;
	}
	memcpy(r->buf, rb->data, rb->len);
	r->len = rb->len;
	r->good++;
	r->t = now_s();
}

/* Decodes what arrived since the last call into the view, checked again
 * (lcm_types/lcm_check.h: a crafted length cannot reach the decoder). */
static void take(cdt_view *v, raw_slot *st, raw_slot *re, raw_slot *co, long *bad)
{
	char why[160];
	if (st->good != st->taken) {
		contactd_status_t m;
		if (contactd_status_t_decode_checked(st->buf, (int)st->len, &m, why, sizeof why) == 0) {
			cdt_view_put_status(v, &m, st->t);
			contactd_status_t_decode_cleanup(&m);
		} else {
			(*bad)++;
		}
		st->taken = st->good;
	}
	if (re->good != re->taken) {
		contactd_residual_t m;
		if (contactd_residual_t_decode_checked(re->buf, (int)re->len, &m, why, sizeof why) == 0) {
			cdt_view_put_residual(v, &m, re->t);
			contactd_residual_t_decode_cleanup(&m);
		} else {
			(*bad)++;
		}
		re->taken = re->good;
	}
	if (co->good != co->taken) {
		contactd_contacts_t m;
		if (contactd_contacts_t_decode_checked(co->buf, (int)co->len, &m, why, sizeof why) == 0) {
			cdt_view_put_contacts(v, &m, co->t);
			contactd_contacts_t_decode_cleanup(&m);
		} else {
			(*bad)++;
		}
		co->taken = co->good;
	}
	/* counts are messages received, not messages decoded */
	v->n_status = st->count;
	v->n_residual = re->count;
	v->n_contacts = co->count;
}

static void usage(FILE *out)
{
	fputs("usage: contactd-monitor [options]\n"
	      "  --config FILE          contactd configuration to take the LCM URL and channels from\n"
	      "                         (default: $CONTACTD_CONFIG, the repository's config/rig.yaml,\n"
	      "                         /etc/contactd/contactd.yaml, or the installed rig.yaml)\n"
	      "  --url URL              LCM URL (default: the configuration's, else $LCM_DEFAULT_URL)\n"
	      "  --network              take datagrams from other hosts too (default: the configuration's\n"
	      "                         lcm.network; otherwise loopback only)\n"
	      "  --json                 one JSON object per update instead of the text view\n"
	      "  --once                 print one complete snapshot (status and residuals received) and exit\n"
	      "  --interval S           seconds between updates (default 0.5)\n"
	      "  --timeout S            with --once: give up after S seconds (default 5), exit status 2\n"
	      "  --count N              exit after N updates\n"
	      "  --status-channel C, --residual-channel C, --contacts-channel C\n"
	      "                         channel names (default: the configuration's, else CONTACTD_STATUS,\n"
	      "                         CONTACTD_RESIDUAL, CONTACTD_CONTACTS)\n", out);
}

static int parse_positive(const char *opt, const char *s, double *out)
{
	char *end;
	errno = 0;
	double x = strtod(s, &end);
	if (errno || end == s || *end || !(x > 0) || !isfinite(x)) {
		fprintf(stderr, "contactd-monitor: %s: expected a positive number of seconds, got '%s'\n", opt, s);
		return -1;
	}
	*out = x;
	return 0;
}

/* What was refused so far: messages that are not their channel's type, and
 * datagrams that were not valid LCM (by reason). */
static long slots_bad(const raw_slot *st, const raw_slot *re, const raw_slot *co, long bad)
{
	return bad + st->bad + re->bad + co->bad;
}

static void report_bad(const cdw_rx *rx, const raw_slot *st, const raw_slot *re, const raw_slot *co,
		       const cdt_lcmconf *lc, long bad)
{
	const cdw_stats *s = cdw_rx_stats(rx);
	uint64_t wb = cdw_stats_bad(s);
	long nb = slots_bad(st, re, co, bad);
	if (!nb && !wb)
		return;
	fprintf(stderr, "contactd-monitor: %ld messages did not decode (another type on these channels?), "
		"%llu datagrams were not valid LCM", nb, (unsigned long long)wb);
	const char *sep = " (";
	for (int i = 0; i < CDW_DROP_N; i++)
		if (i != CDW_DROP_UNSUBSCRIBED && s->drops[i]) {
			fprintf(stderr, "%s%s: %llu", sep, cdw_drop_name((cdw_drop)i), (unsigned long long)s->drops[i]);
			sep = "; ";
		}
	fprintf(stderr, "%s\n", *sep == ';' ? ")" : "");
	const raw_slot *sl[3] = { st, re, co };
	const char *ch[3] = { lc->status, lc->residual, lc->contacts };
	for (int i = 0; i < 3; i++)
		if (sl[i]->bad)
			fprintf(stderr, "contactd-monitor: %s: %ld refused, the last: %s\n", ch[i], sl[i]->bad, sl[i]->why);
}

int main(int argc, char **argv)
{
	enum { O_CONFIG = 256, O_URL, O_NET, O_JSON, O_ONCE, O_INTERVAL, O_TIMEOUT, O_COUNT, O_CH_S, O_CH_R, O_CH_C };
	static const struct option opts[] = {
		{ "config", required_argument, 0, O_CONFIG },
		{ "url", required_argument, 0, O_URL },
		{ "network", no_argument, 0, O_NET },
		{ "json", no_argument, 0, O_JSON },
		{ "once", no_argument, 0, O_ONCE },
		{ "interval", required_argument, 0, O_INTERVAL },
		{ "timeout", required_argument, 0, O_TIMEOUT },
		{ "count", required_argument, 0, O_COUNT },
		{ "status-channel", required_argument, 0, O_CH_S },
		{ "residual-channel", required_argument, 0, O_CH_R },
		{ "contacts-channel", required_argument, 0, O_CH_C },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	const char *config = NULL, *url = NULL, *chs = NULL, *chr = NULL, *chc = NULL;
	int json = 0, once = 0, network = 0;
	long count = 0;
	double interval = 0.5, timeout = 5.0;
	int o;
	while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (o) {
		case O_CONFIG: config = optarg; break;
		case O_URL: url = optarg; break;
		case O_NET: network = 1; break;
		case O_JSON: json = 1; break;
		case O_ONCE: once = 1; break;
		case O_INTERVAL: if (parse_positive("--interval", optarg, &interval)) return 1; break;
		case O_TIMEOUT: if (parse_positive("--timeout", optarg, &timeout)) return 1; break;
		case O_COUNT: {
			char *end;
			count = strtol(optarg, &end, 10);
			if (*end || count <= 0) {
				fprintf(stderr, "contactd-monitor: --count: expected a positive integer, got '%s'\n", optarg);
				return 1;
			}
			break;
		}
		case O_CH_S: chs = optarg; break;
		case O_CH_R: chr = optarg; break;
		case O_CH_C: chc = optarg; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 1;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "contactd-monitor: unexpected argument '%s'\n", argv[optind]);
		usage(stderr);
		return 1;
	}

	cdt_lcmconf lc;
	cdt_lcmconf_defaults(&lc);
	char path[4096], err[512];
	if (config) {
		snprintf(path, sizeof path, "%s", config);
	} else if (cdt_default_config(argv[0], path, sizeof path) != 0) {
		path[0] = 0;      /* no configuration anywhere: the defaults hold */
	}
	if (path[0] && cdt_lcmconf_load(path, &lc, err, sizeof err) != 0) {
		fprintf(stderr, "contactd-monitor: %s\n", err);
		return 1;
	}
	if (url)
		snprintf(lc.url, sizeof lc.url, "%s", url);
	if (chs)
		snprintf(lc.status, sizeof lc.status, "%s", chs);
	if (chr)
		snprintf(lc.residual, sizeof lc.residual, "%s", chr);
	if (chc)
		snprintf(lc.contacts, sizeof lc.contacts, "%s", chc);

	cdw_rx_opts ro = { .local_only = !(network || cdt_lcmconf_network(&lc)) };
	cdw_rx *rx = cdw_rx_open(lc.url[0] ? lc.url : NULL, &ro, err, sizeof err);
	if (!rx) {
		fprintf(stderr, "contactd-monitor: %s\n", err);
		return 1;
	}
	cdt_view v;
	cdt_view_init(&v);
	snprintf(v.url, sizeof v.url, "%s", lc.url[0] ? lc.url : getenv("LCM_DEFAULT_URL") ? getenv("LCM_DEFAULT_URL") : "");
	snprintf(v.ch_status, sizeof v.ch_status, "%s", lc.status);
	snprintf(v.ch_residual, sizeof v.ch_residual, "%s", lc.residual);
	snprintf(v.ch_contacts, sizeof v.ch_contacts, "%s", lc.contacts);
	raw_slot st = { .type = &cdl_contactd_status_t }, re = { .type = &cdl_contactd_residual_t },
		 co = { .type = &cdl_contactd_contacts_t };
	long bad = 0, bad_reported = 0;
	if (cdw_rx_subscribe(rx, lc.status, on_raw, &st) || cdw_rx_subscribe(rx, lc.residual, on_raw, &re) ||
	    cdw_rx_subscribe(rx, lc.contacts, on_raw, &co)) {
		fprintf(stderr, "contactd-monitor: a channel name LCM cannot carry (1 to %d characters)\n", CDW_CHANNEL_MAX);
		cdw_rx_close(rx);
		return 1;
	}
	if (!once)
		fprintf(stderr, "contactd-monitor: listening on %s (%s, %s, %s)\n",
			v.url[0] ? v.url : "(LCM default URL)", lc.status, lc.residual, lc.contacts);

	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	signal(SIGPIPE, SIG_IGN);

	int tty = !json && isatty(STDOUT_FILENO);
	int fd = cdw_rx_fd(rx);
	double t0 = now_s(), next = t0 + interval, complete_at = 0;
	long updates = 0;
	int rc = 0;
	int64_t st_seen = 0;
	int last_state = -1;
	cdt_view_tick_rate(&v, t0);
	while (!stop_requested) {
		double now = now_s();
		double wait = next - now;
		if (wait < 0)
			wait = 0;
		fd_set fds;
		FD_ZERO(&fds);
		FD_SET(fd, &fds);
		struct timeval tv = { (time_t)wait, (suseconds_t)((wait - floor(wait)) * 1e6) };
		int n = select(fd + 1, &fds, NULL, NULL, &tv);
		if (n < 0 && errno != EINTR) {
			perror("contactd-monitor: select");
			rc = 1;
			break;
		}
		int hr;
		if (n > 0 && (hr = cdw_rx_handle(rx)) < 0) {
			fprintf(stderr, "contactd-monitor: receiving from LCM failed: %s\n", strerror(-hr));
			rc = 1;
			break;
		}
		now = now_s();
		if (once) {
			/* Complete: status and residuals seen; contacts only flow while a
			 * contact is active or at a change, so wait one interval more for them. */
			/* No residuals come in INIT or FAULT (the observer is not
			 * stepping) nor after STOPPED: the status alone is then complete. */
			if (st.good != st_seen) {
				contactd_status_t m;
				char why[160];
				if (contactd_status_t_decode_checked(st.buf, (int)st.len, &m, why, sizeof why) == 0) {
					last_state = m.state;
					contactd_status_t_decode_cleanup(&m);
				}
				st_seen = st.good;
			}
			int no_residuals_expected = last_state == CONTACTD_STATUS_T_STATE_INIT ||
				last_state == CONTACTD_STATUS_T_STATE_FAULT ||
				last_state == CONTACTD_STATUS_T_STATE_STOPPED;
			if (!complete_at && st.count && (re.count || no_residuals_expected))
				complete_at = now;
			int done = complete_at && (co.count || now - complete_at >= interval);
			if (!done && now - t0 < timeout)
				continue;
			take(&v, &st, &re, &co, &bad);
			report_bad(rx, &st, &re, &co, &lc, bad);
			cdt_view_tick_rate(&v, now);
			if (json)
				cdt_view_json(stdout, &v, now);
			else
				cdt_view_text(stdout, &v, now);
			fflush(stdout);
			if (!done) {
				fprintf(stderr, "contactd-monitor: no complete snapshot within %.1f s:%s%s on %s\n",
					timeout, v.n_status ? "" : " no status", v.n_residual ? "" : " no residuals",
					v.url[0] ? v.url : "(LCM default URL)");
				rc = 2;
			}
			break;
		}
		if (now < next)
			continue;
		next += interval;
		if (next < now)
			next = now + interval;
		take(&v, &st, &re, &co, &bad);
		long nb = slots_bad(&st, &re, &co, bad) + (long)cdw_stats_bad(cdw_rx_stats(rx));
		if (nb != bad_reported) {
			report_bad(rx, &st, &re, &co, &lc, bad);
			bad_reported = nb;
		}
		cdt_view_tick_rate(&v, now);
		if (json) {
			cdt_view_json(stdout, &v, now);
		} else {
			if (tty)
				fputs("\033[H\033[2J", stdout);
			cdt_view_text(stdout, &v, now);
			if (!tty)
				fputc('\n', stdout);
		}
		if (fflush(stdout) != 0 || ferror(stdout))
			break;      /* reader gone */
		if (count && ++updates >= count)
			break;
	}
	cdt_view_free(&v);
	cdw_rx_close(rx);
	free(st.buf);
	free(re.buf);
	free(co.buf);
	return rc;
}
