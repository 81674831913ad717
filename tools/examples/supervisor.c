/* contactd-supervisor-example: the shape of a process that consumes contactd.
 *
 *   contactd-supervisor-example [--config FILE] [--url URL] [--network] [--channel C]
 *                               [--rule SEG=COMPLY_BELOW,STOP_AT]... [--json]
 *                               [--every] [--count N] [--heartbeat-ms MS]
 *
 * Subscribes to the contacts channel, decides STOP / RETRACT / COMPLY / NONE
 * for every message with the policy of policy.h, and prints each decision that
 * differs from the previous one (every decision with --every). contacts_t is
 * the daemon's heartbeat: with none for --heartbeat-ms (default 50, ten
 * periods of the daemon's 200 Hz) the decision is STOP until messages come
 * again; that includes the start. Datagrams come through contactd's own
 * receiver (wire/wire.h: every length checked before a copy; loopback only
 * unless lcm.network or --network) and messages are decoded checked
 * (lcm_types/lcm_check.h): a malformed datagram is counted, never decoded.
 * A real supervisor would command the robot controller here instead of
 * printing. "ready" goes to stderr once it is subscribed.
 *
 * It believes only contactd (docs/safety.md, "Outputs"): every contacts_t and
 * ack_t must carry contactd's signature (wire/sign.h), checked with the public
 * key (--pubkey FILE, else the configuration's lcm.public_key), be fresh
 * (utime within --max-skew-ms, default 1000, of this host's clock) and, for
 * contacts_t, come after the last one taken from the same daemon instance.
 * Anything else on those channels is somebody speaking for contactd: STOP,
 * held for --distrust-ms (default 1000) after the last such message, and it
 * feeds no heartbeat. --unsigned takes messages as they come (log replays,
 * development; never a cell).
 *
 * The payload at grasp and release (docs/supervisor.md): with --key FILE the
 * cell program's gripper events come as lines on stdin, and each becomes a
 * signed command (daemon/cmdauth.h) before the robot moves on:
 *   grasp PRESET           set_payload PRESET
 *   grasp MASS CX CY CZ    set_payload with values (kg, m, payloads.link frame)
 *   release                clear_payload
 *   weigh [more]           identify_payload (more: with the earlier poses)
 * Each ack is printed ("payload ok: ..." with the values applied, or "payload
 * REFUSED: ..."); a refused set_payload or clear_payload is a STOP: the cell
 * would otherwise carry a part contactd takes for a contact.
 */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <lcm/lcm.h>

#include <sys/select.h>
#include <unistd.h>

#include "daemon/cmdauth.h"
#include "wire/sign.h"
#include "lcmtypes/contactd_checked.h"
#include "tools/examples/policy.h"
#include "tools/monitor/lcmconf.h"
#include "tools/monitor/view.h"

struct sup {
	sup_policy policy;
	int json, every;
	long count, seen;
	int have_last;
	sup_action last;
	double heartbeat_s;     /* STOP after this long without a contacts_t */
	double last_rx;         /* CLOCK_MONOTONIC of the last one (0: none yet) */
	int lost;               /* the heartbeat-lost STOP has been printed */
	int64_t last_tick, last_seq, seq_gaps;
	/* Only contactd's messages (wire/sign.h). */
	int verify;
	cdw_verifier ver;
	cdw_fresh fresh;
	double distrust_s, distrust_until;
	long spoofs;
	/* Payload commands (--key). */
	lcm_t *lcm;
	const char *ch_command;
	cdd_key key;
	int have_key;
	char client[64];
	int64_t cmd_seq;
	struct {
		int64_t seq;
		char command[24], target[64];
	} pending[16];
};

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static void print_decision(struct sup *s, int64_t tick, const sup_decision *d, const contactd_contact_t *k)
{
	if (s->json) {
		printf("{\"tick\":%lld,\"decision\":\"%s\",\"segment\":", (long long)tick, sup_action_name(d->action));
		cdt_json_string(stdout, k ? k->segment : "");
		fputs(",\"link\":", stdout);
		cdt_json_string(stdout, k ? k->link : "");
		printf(",\"force\":%.9g,\"direction\":[%.9g,%.9g,%.9g],\"reason\":", d->force, d->direction[0],
		       d->direction[1], d->direction[2]);
		cdt_json_string(stdout, d->reason);
		fputs("}\n", stdout);
	} else {
		printf("tick %lld %-7s", (long long)tick, sup_action_name(d->action));
		if (k)
			printf(" segment %s link %s |f| %.1f N", k->segment, k->link[0] ? k->link : "-", d->force);
		if (d->action == SUP_RETRACT)
			printf(" retract along [%.2f %.2f %.2f]", d->direction[0], d->direction[1], d->direction[2]);
		printf("  (%s)\n", d->reason);
	}
	fflush(stdout);
}

static int64_t now_us(void);

/* A message on contactd's channels that contactd did not send (or not now):
 * STOP, held for distrust_s. */
static void spoofed(struct sup *s, const char *what)
{
	s->spoofs++;
	s->distrust_until = now_s() + s->distrust_s;
	sup_decision d;
	memset(&d, 0, sizeof d);
	d.action = SUP_STOP;
	d.contact = -1;
	snprintf(d.reason, sizeof d.reason, "not from contactd: %s", what);
	if (!s->every && s->have_last && s->last == SUP_STOP && s->spoofs > 1)
		return;
	s->have_last = 1;
	s->last = SUP_STOP;
	print_decision(s, s->last_tick, &d, NULL);
}

/* Whether a message is contactd's: its signature, its age. */
static int authentic(struct sup *s, const cdw_msg *raw, int16_t nsig, int64_t utime, const char *type)
{
	if (!s->verify)
		return 1;
	char why[160];
	cdw_sig_result r = cdw_verify(&s->ver, raw->channel, raw->data, raw->len);
	if (r != CDW_SIG_OK || nsig != CDW_SIG_BYTES) {
		snprintf(why, sizeof why, "%s %s", type, r == CDW_SIG_OK ? "signature not where it belongs" : cdw_sig_name(r));
		spoofed(s, why);
		return 0;
	}
	cdw_fresh_result f = cdw_fresh_time(&s->fresh, utime, now_us());
	if (f != CDW_FRESH_OK) {
		snprintf(why, sizeof why, "%s %s (utime %lld)", type, cdw_fresh_name(f), (long long)utime);
		spoofed(s, why);
		return 0;
	}
	return 1;
}

/* No heartbeat for too long (or none yet): STOP, printed once per loss. */
static void check_heartbeat(struct sup *s, double t0)
{
	double since = now_s() - (s->last_rx > 0 ? s->last_rx : t0);
	if (s->lost || since < s->heartbeat_s)
		return;
	sup_decision d;
	memset(&d, 0, sizeof d);
	d.action = SUP_STOP;
	d.contact = -1;
	if (s->last_rx > 0)
		snprintf(d.reason, sizeof d.reason, "no contacts_t for %.0f ms (heartbeat lost)", since * 1e3);
	else
		snprintf(d.reason, sizeof d.reason, "no contacts_t yet (no heartbeat)");
	s->lost = 1;
	s->have_last = 1;
	s->last = SUP_STOP;
	print_decision(s, s->last_rx > 0 ? s->last_tick : -1, &d, NULL);
}

static int64_t now_us(void)
{
	struct timespec t;
	clock_gettime(CLOCK_REALTIME, &t);
	return (int64_t)t.tv_sec * 1000000 + t.tv_nsec / 1000;
}

/* One gripper event of the cell program -> a signed command. Returns 0, or
 * -1 when the line is not an event (the reason printed). */
static int send_event(struct sup *s, const char *line)
{
	char w[5][64];
	double p[4];
	int n = sscanf(line, "%63s %63s %63s %63s %63s", w[0], w[1], w[2], w[3], w[4]);
	const char *cmd = NULL, *target = "";
	int np = 0;
	if (n == 2 && !strcmp(w[0], "grasp")) {
		cmd = "set_payload";
		target = w[1];
	} else if (n == 5 && !strcmp(w[0], "grasp")) {
		cmd = "set_payload";
		for (np = 0; np < 4; np++) {
			char *end;
			p[np] = strtod(w[np + 1], &end);
			if (*end)
				cmd = NULL;
		}
	} else if (n == 1 && !strcmp(w[0], "release")) {
		cmd = "clear_payload";
	} else if (n == 1 && !strcmp(w[0], "weigh")) {
		cmd = "identify_payload";
	} else if (n == 2 && !strcmp(w[0], "weigh") && !strcmp(w[1], "more")) {
		cmd = "identify_payload";
		p[0] = 1;
		np = 1;
	}
	if (!cmd) {
		fprintf(stderr, "contactd-supervisor-example: stdin: '%s': expected grasp PRESET | grasp MASS CX CY CZ | "
				"release | weigh [more]\n", line);
		return -1;
	}
	contactd_command_t m;
	memset(&m, 0, sizeof m);
	m.utime = now_us();
	s->cmd_seq = m.utime > s->cmd_seq ? m.utime : s->cmd_seq + 1;
	m.seq = s->cmd_seq;
	m.client = s->client;
	m.command = (char *)cmd;
	m.target = (char *)target;
	m.nparams = np;
	m.params = p;
	unsigned char mac[CDD_MAC_BYTES];
	if (cdd_cmd_mac(&s->key, &m, mac))
		return -1;
	m.nmac = CDD_MAC_BYTES;
	m.mac = (uint8_t *)mac;
	for (int i = 0; i < 16; i++)
		if (!s->pending[i].seq) {
			s->pending[i].seq = m.seq;
			snprintf(s->pending[i].command, sizeof s->pending[i].command, "%s", cmd);
			snprintf(s->pending[i].target, sizeof s->pending[i].target, "%s", target);
			break;
		}
	contactd_command_t_publish(s->lcm, s->ch_command, &m);
	return 0;
}

static void on_ack(const cdw_msg *rb, const contactd_ack_t *a, void *u)
{
	(void)rb;
	struct sup *s = u;
	if (strcmp(a->client, s->client))
		return;
	int i = 0;
	while (i < 16 && s->pending[i].seq != a->seq)
		i++;
	if (i == 16)
		return;
	/* A forged ack must not decide for the daemon: the command stays pending. */
	if (!authentic(s, rb, a->nsig, a->utime, "ack_t"))
		return;
	if (s->json) {
		printf("{\"tick\":%lld,\"payload\":\"%s\",\"target\":", (long long)s->last_tick, s->pending[i].command);
		cdt_json_string(stdout, s->pending[i].target);
		printf(",\"success\":%s,\"reason\":", a->success ? "true" : "false");
		cdt_json_string(stdout, a->reason);
		fputs(",\"values\":[", stdout);
		for (int k = 0; k < a->nvalues; k++)
			printf("%s%.9g", k ? "," : "", a->values[k]);
		fputs("]}\n", stdout);
	} else {
		printf("payload %s: %s %s -> %s\n", a->success ? "ok" : "REFUSED", s->pending[i].command,
		       s->pending[i].target, a->reason);
	}
	fflush(stdout);
	/* Refused: the daemon's model and the gripper disagree; stop the cell. */
	if (!a->success && strcmp(s->pending[i].command, "identify_payload")) {
		sup_decision d;
		memset(&d, 0, sizeof d);
		d.action = SUP_STOP;
		d.contact = -1;
		snprintf(d.reason, sizeof d.reason, "%s refused: %.60s", s->pending[i].command, a->reason);
		s->have_last = 1;
		s->last = SUP_STOP;
		print_decision(s, s->last_tick, &d, NULL);
	}
	s->pending[i].seq = 0;
}

/* Gripper events waiting on stdin; returns 0 at its end. */
static int read_events(struct sup *s)
{
	for (;;) {
		fd_set r;
		FD_ZERO(&r);
		FD_SET(0, &r);
		struct timeval tv = { 0, 0 };
		if (select(1, &r, NULL, NULL, &tv) <= 0)
			return 1;
		char line[256];
		if (!fgets(line, sizeof line, stdin))
			return 0;
		line[strcspn(line, "\n")] = 0;
		if (line[0])
			send_event(s, line);
	}
}

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
	(void)sig;
	stop_requested = 1;
}

static void on_contacts(const cdw_msg *rb, const contactd_contacts_t *m, void *u)
{
	(void)rb;
	struct sup *s = u;
	if (!authentic(s, rb, m->nsig, m->utime, "contacts_t"))
		return;
	if (s->verify) {
		cdw_fresh_result f = cdw_fresh_take(&s->fresh, m->instance, m->seq, m->utime, now_us());
		if (f != CDW_FRESH_OK) {
			char why[160];
			snprintf(why, sizeof why, "contacts_t %s (seq %lld)", cdw_fresh_name(f), (long long)m->seq);
			spoofed(s, why);
			return;
		}
	}
	sup_decision d;
	sup_decide(&s->policy, m, &d);
	if (now_s() < s->distrust_until && d.action < SUP_STOP) {
		memset(&d, 0, sizeof d);
		d.action = SUP_STOP;
		d.contact = -1;
		snprintf(d.reason, sizeof d.reason, "a message not from contactd within the last %.0f ms",
			 s->distrust_s * 1e3);
	}
	s->seen++;
	s->last_rx = now_s();
	s->lost = 0;
	if (s->last_seq && m->seq > s->last_seq + 1)
		s->seq_gaps += m->seq - s->last_seq - 1;
	s->last_seq = m->seq;
	s->last_tick = m->tick;
	if (!s->every && s->have_last && d.action == s->last)
		return;
	s->have_last = 1;
	s->last = d.action;
	print_decision(s, m->tick, &d, d.contact >= 0 ? &m->contacts[d.contact] : NULL);
}

int main(int argc, char **argv)
{
	enum { O_CONFIG = 256, O_URL, O_NET, O_PUBKEY, O_UNSIGNED, O_SKEW, O_DISTRUST, O_CHANNEL, O_RULE, O_JSON, O_EVERY, O_COUNT, O_HEARTBEAT, O_KEY, O_CLIENT };
	static const struct option opts[] = {
		{ "config", required_argument, 0, O_CONFIG },
		{ "url", required_argument, 0, O_URL },
		{ "network", no_argument, 0, O_NET },
		{ "pubkey", required_argument, 0, O_PUBKEY },
		{ "unsigned", no_argument, 0, O_UNSIGNED },
		{ "max-skew-ms", required_argument, 0, O_SKEW },
		{ "distrust-ms", required_argument, 0, O_DISTRUST },
		{ "channel", required_argument, 0, O_CHANNEL },
		{ "rule", required_argument, 0, O_RULE },
		{ "json", no_argument, 0, O_JSON },
		{ "every", no_argument, 0, O_EVERY },
		{ "count", required_argument, 0, O_COUNT },
		{ "heartbeat-ms", required_argument, 0, O_HEARTBEAT },
		{ "key", required_argument, 0, O_KEY },
		{ "client", required_argument, 0, O_CLIENT },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	struct sup s;
	memset(&s, 0, sizeof s);
	sup_policy_default(&s.policy);
	s.heartbeat_s = 0.050;
	s.distrust_s = 1.0;
	double skew_ms = 1000;
	const char *pubkey = NULL;
	int unsigned_ok = 0;
	const char *config = NULL, *url = NULL, *channel = NULL, *keyfile = NULL;
	snprintf(s.client, sizeof s.client, "cell-%d", (int)getpid());
	char err[512];
	int o, network = 0;
	while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (o) {
		case O_CONFIG: config = optarg; break;
		case O_URL: url = optarg; break;
		case O_NET: network = 1; break;
		case O_PUBKEY: pubkey = optarg; break;
		case O_UNSIGNED: unsigned_ok = 1; break;
		case O_SKEW:
		case O_DISTRUST: {
			char *end;
			double ms = strtod(optarg, &end);
			if (*end || !(ms > 0) || ms > 600000) {
				fprintf(stderr, "contactd-supervisor-example: --%s: expected 0 < MS <= 600000, got '%s'\n",
					o == O_SKEW ? "max-skew-ms" : "distrust-ms", optarg);
				return 1;
			}
			if (o == O_SKEW)
				skew_ms = ms;
			else
				s.distrust_s = ms * 1e-3;
			break;
		}
		case O_CHANNEL: channel = optarg; break;
		case O_RULE:
			if (sup_policy_set(&s.policy, optarg, err, sizeof err)) {
				fprintf(stderr, "contactd-supervisor-example: --rule: %s\n", err);
				return 1;
			}
			break;
		case O_JSON: s.json = 1; break;
		case O_KEY: keyfile = optarg; break;
		case O_CLIENT: snprintf(s.client, sizeof s.client, "%s", optarg); break;
		case O_EVERY: s.every = 1; break;
		case O_COUNT:
			s.count = strtol(optarg, NULL, 10);
			if (s.count <= 0) {
				fprintf(stderr, "contactd-supervisor-example: --count: expected a positive integer, got '%s'\n", optarg);
				return 1;
			}
			break;
		case O_HEARTBEAT: {
			char *end;
			double ms = strtod(optarg, &end);
			if (*end || !(ms > 0) || ms > 600000) {
				fprintf(stderr, "contactd-supervisor-example: --heartbeat-ms: expected 0 < MS <= 600000, got '%s'\n", optarg);
				return 1;
			}
			s.heartbeat_s = ms * 1e-3;
			break;
		}
		case 'h':
			puts("usage: contactd-supervisor-example [--config FILE] [--url URL] [--network] [--channel C]\n"
			     "         [--pubkey FILE | --unsigned] [--max-skew-ms MS] [--distrust-ms MS]\n"
			     "         [--rule SEG=COMPLY_BELOW,STOP_AT]... [--json] [--every] [--count N] [--heartbeat-ms MS]\n"
			     "         [--key FILE [--client NAME]]   (gripper events on stdin: grasp PRESET |\n"
			     "         grasp MASS CX CY CZ | release | weigh [more] -> signed payload commands)\n"
			     "Policy per contact by segment and |f|: below COMPLY_BELOW comply, below STOP_AT\n"
			     "retract along f, else stop; unknown segment, a suppressed segment, a state other\n"
			     "than RUNNING, or no contacts_t for MS ms (default 50): stop.\n"
			     "Defaults: base_ft=0,60 ui_ft=150,150 ee_ft=20,80.\n"
			     "--network: take datagrams from other hosts too (default: lcm.network; else loopback only).\n"
			     "Only messages signed by contactd (--pubkey, default lcm.public_key) and fresh are believed;\n"
			     "anything else on its channels is a STOP held --distrust-ms (1000). --unsigned: no checks.");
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
	if (!pubkey && lc.public_key[0])
		pubkey = lc.public_key;
	cdw_fresh_init(&s.fresh, (int64_t)(skew_ms * 1000));
	if (unsigned_ok) {
		fprintf(stderr, "contactd-supervisor-example: --unsigned: messages are believed unchecked; never on a cell\n");
	} else if (!pubkey) {
		fprintf(stderr, "contactd-supervisor-example: no public key to check contactd's signatures: give --pubkey FILE "
				"or lcm.public_key (contactd-keygen makes a pair; docs/safety.md)\n");
		return 1;
	} else if (cdw_verifier_load(pubkey, &s.ver, err, sizeof err)) {
		fprintf(stderr, "contactd-supervisor-example: --pubkey: %s\n", err);
		return 1;
	} else {
		s.verify = 1;
	}
	if (keyfile) {
		if (cdd_key_load(keyfile, &s.key, err, sizeof err)) {
			fprintf(stderr, "contactd-supervisor-example: --key: %s\n", err);
			return 1;
		}
		s.have_key = 1;
	}

	cdw_rx_opts ro = { .local_only = !(network || cdt_lcmconf_network(&lc)) };
	cdw_rx *rx = cdw_rx_open(lc.url[0] ? lc.url : NULL, &ro, err, sizeof err);
	if (!rx) {
		fprintf(stderr, "contactd-supervisor-example: %s\n", err);
		return 1;
	}
	/* LCM sends the payload commands (sending parses nothing). */
	lcm_t *lcm = s.have_key ? lcm_create(lc.url[0] ? lc.url : NULL) : NULL;
	if (s.have_key && !lcm) {
		fprintf(stderr, "contactd-supervisor-example: cannot open LCM at '%s' to send commands\n", lc.url);
		cdw_rx_close(rx);
		return 1;
	}
	contactd_contacts_t_checked_sub *sub = contactd_contacts_t_subscribe_checked(rx, lc.contacts, on_contacts, &s);
	contactd_ack_t_checked_sub *asub = NULL;
	if (!sub || (s.have_key && !(asub = contactd_ack_t_subscribe_checked(rx, lc.ack, on_ack, &s)))) {
		fprintf(stderr, "contactd-supervisor-example: cannot subscribe to %s and %s\n", lc.contacts, lc.ack);
		cdw_rx_close(rx);
		if (lcm)
			lcm_destroy(lcm);
		return 1;
	}
	s.lcm = lcm;
	s.ch_command = lc.command;
	int events = s.have_key;
	struct sigaction sa;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = on_signal;
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	fprintf(stderr, "ready: contactd-supervisor-example on %s\n", lc.contacts);
	int rc = 0;
	int64_t bad_seen = 0;
	uint64_t wire_seen = 0;
	double t0 = now_s();
	while (!stop_requested && (!s.count || s.seen < s.count)) {
		/* A short wait: the heartbeat is checked between messages too. */
		int n = cdw_rx_handle_timeout(rx, 5);
		if (n < 0 && !stop_requested) {
			fprintf(stderr, "contactd-supervisor-example: receiving from LCM failed: %s\n", strerror(-n));
			rc = 1;
			break;
		}
		check_heartbeat(&s, t0);
		if (events)
			events = read_events(&s);
		if (sub->bad != bad_seen) {
			fprintf(stderr, "contactd-supervisor-example: %s: %lld datagrams refused (%s)\n", lc.contacts,
				(long long)sub->bad, sub->why);
			bad_seen = sub->bad;
		}
		uint64_t wb = cdw_stats_bad(cdw_rx_stats(rx));
		if (wb != wire_seen) {
			fprintf(stderr, "contactd-supervisor-example: %llu datagrams refused: not valid LCM\n",
				(unsigned long long)wb);
			wire_seen = wb;
		}
	}
	contactd_contacts_t_unsubscribe_checked(rx, sub);
	if (asub)
		contactd_ack_t_unsubscribe_checked(rx, asub);
	cdw_rx_close(rx);
	if (lcm)
		lcm_destroy(lcm);
	return rc;
}
