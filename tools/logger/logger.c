/* contactd-logger: records every message on the LCM group into an LCM event
 * log (the format lcm-logger writes and every LCM log reader reads).
 *
 *   contactd-logger [--config FILE] [--url URL] [--network] [--force]
 *                   [--quiet] OUT.lcm
 *
 * It receives through contactd's own receiver (wire/wire.h), so a crafted
 * datagram is counted and dropped instead of ending the recording, and
 * takes datagrams from loopback only unless lcm.network or --network. Each
 * event's timestamp is the kernel's receive time of its last datagram.
 * SIGINT or SIGTERM ends it: the log is flushed, the counts go to stderr.
 * Exit status: 0, 1 when the log cannot be opened or written.
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <lcm/eventlog.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tools/monitor/lcmconf.h"
#include "wire/wire.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

typedef struct {
	lcm_eventlog_t *log;
	int64_t events;
	int failed;
} rec;

static void on_msg(const cdw_msg *m, void *u)
{
	rec *r = u;
	if (r->failed)
		return;
	lcm_eventlog_event_t ev = {
		.eventnum = r->events,
		.timestamp = m->recv_utime,
		.channellen = (int32_t)strlen(m->channel),
		.datalen = (int32_t)m->len,
		.channel = (char *)m->channel,
		.data = (void *)m->data,
	};
	if (lcm_eventlog_write_event(r->log, &ev) != 0)
		r->failed = errno ? errno : EIO;
	else
		r->events++;
}

static void usage(FILE *out)
{
	fputs("usage: contactd-logger [--config FILE] [--url URL] [--network] [--force] [--quiet] OUT.lcm\n"
	      "  records every message on the LCM group as an LCM event log\n"
	      "  --config FILE  the configuration whose lcm: section to use (default: as contactd-monitor)\n"
	      "  --url URL      LCM URL (default: the configuration's, else $LCM_DEFAULT_URL)\n"
	      "  --network      take datagrams from other hosts too (default: lcm.network; else loopback only)\n"
	      "  --force        overwrite OUT.lcm if it exists\n"
	      "  --quiet        no counts at the end\n", out);
}

int main(int argc, char **argv)
{
	enum { O_CONFIG = 256, O_URL, O_NET, O_FORCE, O_QUIET };
	static const struct option opts[] = {
		{ "config", required_argument, 0, O_CONFIG }, { "url", required_argument, 0, O_URL },
		{ "network", no_argument, 0, O_NET },          { "force", no_argument, 0, O_FORCE },
		{ "quiet", no_argument, 0, O_QUIET },          { "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	const char *config = NULL, *url = NULL;
	int network = 0, force = 0, quiet = 0, o;
	while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (o) {
		case O_CONFIG: config = optarg; break;
		case O_URL: url = optarg; break;
		case O_NET: network = 1; break;
		case O_FORCE: force = 1; break;
		case O_QUIET: quiet = 1; break;
		case 'h': usage(stdout); return 0;
		default: usage(stderr); return 1;
		}
	}
	if (optind != argc - 1) {
		usage(stderr);
		return 1;
	}
	const char *out = argv[optind];
	cdt_lcmconf lc;
	cdt_lcmconf_defaults(&lc);
	char path[4096], err[512];
	if (config)
		snprintf(path, sizeof path, "%s", config);
	else if (cdt_default_config(argv[0], path, sizeof path) != 0)
		path[0] = 0;
	if (path[0] && cdt_lcmconf_load(path, &lc, err, sizeof err) != 0) {
		fprintf(stderr, "contactd-logger: %s\n", err);
		return 1;
	}
	if (url)
		snprintf(lc.url, sizeof lc.url, "%s", url);
	struct stat st;
	if (!force && stat(out, &st) == 0) {
		fprintf(stderr, "contactd-logger: %s exists (--force overwrites it)\n", out);
		return 1;
	}
	cdw_rx_opts ro = { .local_only = !(network || cdt_lcmconf_network(&lc)) };
	cdw_rx *rx = cdw_rx_open(lc.url[0] ? lc.url : NULL, &ro, err, sizeof err);
	if (!rx) {
		fprintf(stderr, "contactd-logger: %s\n", err);
		return 1;
	}
	rec r = { .log = lcm_eventlog_create(out, "w") };
	if (!r.log) {
		fprintf(stderr, "contactd-logger: %s: cannot write: %s\n", out, strerror(errno));
		cdw_rx_close(rx);
		return 1;
	}
	cdw_rx_subscribe(rx, NULL, on_msg, &r);
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	if (!quiet)
		fprintf(stderr, "contactd-logger: recording %s into %s\n", lc.url[0] ? lc.url : "LCM's default URL", out);
	int rc = 0;
	while (!stop_requested && !r.failed) {
		int n = cdw_rx_handle_timeout(rx, 100);
		if (n < 0) {
			fprintf(stderr, "contactd-logger: receiving failed: %s\n", strerror(-n));
			rc = 1;
			break;
		}
	}
	if (r.failed) {
		fprintf(stderr, "contactd-logger: %s: write failed after %" PRId64 " events: %s\n", out, r.events,
			strerror(r.failed));
		rc = 1;
	}
	lcm_eventlog_destroy(r.log);
	const cdw_stats *s = cdw_rx_stats(rx);
	if (!quiet)
		fprintf(stderr, "contactd-logger: %" PRId64 " messages recorded, %" PRIu64 " datagrams refused (not valid LCM)\n",
			r.events, cdw_stats_bad(s));
	cdw_rx_close(rx);
	return rc;
}
