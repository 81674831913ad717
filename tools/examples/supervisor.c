/* contactd-supervisor-example: the shape of a process that consumes contactd.
 *
 *   contactd-supervisor-example [--config FILE] [--url URL] [--channel C]
 *                               [--rule SEG=COMPLY_BELOW,STOP_AT]... [--json]
 *                               [--every] [--count N]
 *
 * Subscribes to the contacts channel, decides STOP / RETRACT / COMPLY / NONE
 * for every message with the policy of policy.h, and prints each decision that
 * differs from the previous one (every decision with --every). A real
 * supervisor would command the robot controller here instead of printing.
 * "ready" goes to stderr once it is subscribed.
 */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <lcm/lcm.h>

#include "tools/examples/policy.h"
#include "tools/monitor/lcmconf.h"
#include "tools/monitor/view.h"

struct sup {
	sup_policy policy;
	int json, every;
	long count, seen;
	int have_last;
	sup_action last;
};

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static void on_contacts(const lcm_recv_buf_t *rb, const char *ch, const contactd_contacts_t *m, void *u)
{
	(void)rb;
	(void)ch;
	struct sup *s = u;
	sup_decision d;
	sup_decide(&s->policy, m, &d);
	s->seen++;
	if (!s->every && s->have_last && d.action == s->last)
		return;
	s->have_last = 1;
	s->last = d.action;
	const contactd_contact_t *k = d.contact >= 0 ? &m->contacts[d.contact] : NULL;
	if (s->json) {
		printf("{\"tick\":%lld,\"decision\":\"%s\",\"segment\":", (long long)m->tick, sup_action_name(d.action));
		cdt_json_string(stdout, k ? k->segment : "");
		fputs(",\"link\":", stdout);
		cdt_json_string(stdout, k ? k->link : "");
		printf(",\"force\":%.9g,\"direction\":[%.9g,%.9g,%.9g],\"reason\":", d.force, d.direction[0],
		       d.direction[1], d.direction[2]);
		cdt_json_string(stdout, d.reason);
		fputs("}\n", stdout);
	} else {
		printf("tick %lld %-7s", (long long)m->tick, sup_action_name(d.action));
		if (k)
			printf(" segment %s link %s |f| %.1f N", k->segment, k->link[0] ? k->link : "-", d.force);
		if (d.action == SUP_RETRACT)
			printf(" retract along [%.2f %.2f %.2f]", d.direction[0], d.direction[1], d.direction[2]);
		printf("  (%s)\n", d.reason);
	}
	fflush(stdout);
}

int main(int argc, char **argv)
{
	enum { O_CONFIG = 256, O_URL, O_CHANNEL, O_RULE, O_JSON, O_EVERY, O_COUNT };
	static const struct option opts[] = {
		{ "config", required_argument, 0, O_CONFIG },
		{ "url", required_argument, 0, O_URL },
		{ "channel", required_argument, 0, O_CHANNEL },
		{ "rule", required_argument, 0, O_RULE },
		{ "json", no_argument, 0, O_JSON },
		{ "every", no_argument, 0, O_EVERY },
		{ "count", required_argument, 0, O_COUNT },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	struct sup s;
	memset(&s, 0, sizeof s);
	sup_policy_default(&s.policy);
	const char *config = NULL, *url = NULL, *channel = NULL;
	char err[512];
	int o;
	while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (o) {
		case O_CONFIG: config = optarg; break;
		case O_URL: url = optarg; break;
		case O_CHANNEL: channel = optarg; break;
		case O_RULE:
			if (sup_policy_set(&s.policy, optarg, err, sizeof err)) {
				fprintf(stderr, "contactd-supervisor-example: --rule: %s\n", err);
				return 1;
			}
			break;
		case O_JSON: s.json = 1; break;
		case O_EVERY: s.every = 1; break;
		case O_COUNT:
			s.count = strtol(optarg, NULL, 10);
			if (s.count <= 0) {
				fprintf(stderr, "contactd-supervisor-example: --count: expected a positive integer, got '%s'\n", optarg);
				return 1;
			}
			break;
		case 'h':
			puts("usage: contactd-supervisor-example [--config FILE] [--url URL] [--channel C]\n"
			     "         [--rule SEG=COMPLY_BELOW,STOP_AT]... [--json] [--every] [--count N]\n"
			     "Policy per contact by segment and |f|: below COMPLY_BELOW comply, below STOP_AT\n"
			     "retract along f, else stop; unknown segment, FAULT or a suppressed segment: stop.\n"
			     "Defaults: base_ft=0,60 ui_ft=150,150 ee_ft=20,80.");
			return 0;
		default:
			return 1;
		}
	}
	cdt_lcmconf lc;
	cdt_lcmconf_defaults(&lc);
	char path[4096];
	if (config)
		snprintf(path, sizeof path, "%s", config);
	else if (cdt_default_config(argv[0], path, sizeof path) != 0)
		path[0] = 0;
	if (path[0] && cdt_lcmconf_load(path, &lc, err, sizeof err) != 0) {
		fprintf(stderr, "contactd-supervisor-example: %s\n", err);
		return 1;
	}
	if (url)
		snprintf(lc.url, sizeof lc.url, "%s", url);
	if (channel)
		snprintf(lc.contacts, sizeof lc.contacts, "%s", channel);

	lcm_t *lcm = lcm_create(lc.url[0] ? lc.url : NULL);
	if (!lcm) {
		fprintf(stderr, "contactd-supervisor-example: cannot open LCM at '%s'\n", lc.url);
		return 1;
	}
	contactd_contacts_t_subscribe(lcm, lc.contacts, on_contacts, &s);
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	fprintf(stderr, "ready: contactd-supervisor-example on %s\n", lc.contacts);
	int rc = 0;
	while (!stop_requested && (!s.count || s.seen < s.count)) {
		int n = lcm_handle_timeout(lcm, 200);
		if (n < 0 && !stop_requested) {
			fprintf(stderr, "contactd-supervisor-example: lcm_handle failed\n");
			rc = 1;
			break;
		}
	}
	lcm_destroy(lcm);
	return rc;
}
