/* contactd-command: sends one signed command to contactd and waits for its ack
 * (docs/lcm.md, "Signing a command").
 *
 *   contactd-command --key FILE [--config FILE] [--url URL] [--client NAME]
 *                    [--seq N] [--timeout S] COMMAND [TARGET] [PARAM...]
 *
 * The key file and the mac are the daemon's own (daemon/cmdauth.h: the key is
 * refused when others may read it). utime is now (CLOCK_REALTIME, µs); seq
 * defaults to it, so it grows from one call to the next. TARGET '' for none
 * (set_payload with values: contactd-command --key K set_payload '' 2.0 0 0
 * 0.025). Prints the ack's reason, then "values ..." when the ack carries the
 * values the command put in force. Exit status: 0 acked ok, 1 refused, 2 no
 * ack in time, 3 bad arguments.
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <lcm/lcm.h>

#include "daemon/cmdauth.h"
#include "lcmtypes/contactd_checked.h"
#include "tools/monitor/lcmconf.h"
#include "wire/sign.h"

typedef struct {
	int64_t seq;
	const char *client;
	int done, success;
	char reason[512];
	int nvalues;
	double values[16];
	const cdw_verifier *ver;    /* NULL: acks are not checked */
	int forged;                 /* acks for this command contactd did not sign */
} waiter;

static void on_ack(const cdw_msg *rb, const contactd_ack_t *a, void *u)
{
	waiter *w = u;
	if (a->seq != w->seq || strcmp(a->client, w->client))
		return;
	/* Only contactd's answer counts: a forged one is reported and ignored. */
	if (w->ver && (a->nsig != CDW_SIG_BYTES || cdw_verify(w->ver, rb->channel, rb->data, rb->len) != CDW_SIG_OK)) {
		w->forged++;
		return;
	}
	w->done = 1;
	w->success = a->success;
	snprintf(w->reason, sizeof w->reason, "%s", a->reason);
	w->nvalues = a->nvalues < 16 ? a->nvalues : 16;
	for (int i = 0; i < w->nvalues; i++)
		w->values[i] = a->values[i];
}

static int64_t now_us(void)
{
	struct timespec t;
	clock_gettime(CLOCK_REALTIME, &t);
	return (int64_t)t.tv_sec * 1000000 + t.tv_nsec / 1000;
}

int main(int argc, char **argv)
{
	enum { O_KEY = 256, O_CONFIG, O_URL, O_CLIENT, O_SEQ, O_TIMEOUT, O_NET, O_PUBKEY };
	static const struct option opts[] = {
		{ "key", required_argument, 0, O_KEY },       { "config", required_argument, 0, O_CONFIG },
		{ "url", required_argument, 0, O_URL },       { "client", required_argument, 0, O_CLIENT },
		{ "seq", required_argument, 0, O_SEQ },       { "timeout", required_argument, 0, O_TIMEOUT },
		{ "network", no_argument, 0, O_NET },         { "pubkey", required_argument, 0, O_PUBKEY },
		{ "help", no_argument, 0, 'h' },
		{ 0, 0, 0, 0 },
	};
	const char *keyfile = NULL, *config = NULL, *url = NULL, *pubkey = NULL;
	char client[64];
	snprintf(client, sizeof client, "cli-%d", (int)getuid());
	int64_t seq = -1;
	double timeout = 2.0;
	int o, network = 0;
	while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
		switch (o) {
		case O_KEY: keyfile = optarg; break;
		case O_NET: network = 1; break;
		case O_PUBKEY: pubkey = optarg; break;
		case O_CONFIG: config = optarg; break;
		case O_URL: url = optarg; break;
		case O_CLIENT: snprintf(client, sizeof client, "%s", optarg); break;
		case O_SEQ: seq = strtoll(optarg, NULL, 10); break;
		case O_TIMEOUT: timeout = strtod(optarg, NULL); break;
		case 'h':
			puts("usage: contactd-command --key FILE [--config FILE] [--url URL] [--network] [--client NAME]\n"
			     "         [--seq N] [--timeout S] [--pubkey FILE] COMMAND [TARGET] [PARAM...]\n"
			     "--pubkey: contactd's public key, to believe only its ack (default lcm.public_key)\n"
			     "--network: take the ack from other hosts too (default: lcm.network; else loopback only)");
			return 0;
		default: return 3;
		}
	}
	if (!keyfile || optind >= argc) {
		fprintf(stderr, "contactd-command: expected --key FILE and a COMMAND\n");
		return 3;
	}
	cdd_key key;
	char err[512];
	if (cdd_key_load(keyfile, &key, err, sizeof err)) {
		fprintf(stderr, "contactd-command: %s\n", err);
		return 3;
	}
	cdt_lcmconf lc;
	cdt_lcmconf_defaults(&lc);
	char path[4096];
	if (config)
		snprintf(path, sizeof path, "%s", config);
	else if (cdt_default_config(argv[0], path, sizeof path) != 0)
		path[0] = 0;
	if (path[0] && cdt_lcmconf_load(path, &lc, err, sizeof err) != 0) {
		fprintf(stderr, "contactd-command: %s\n", err);
		return 3;
	}
	if (url)
		snprintf(lc.url, sizeof lc.url, "%s", url);
	double params[16];
	int np = 0;
	const char *command = argv[optind++], *target = optind < argc ? argv[optind++] : "";
	for (; optind < argc && np < 16; optind++) {
		char *end;
		params[np++] = strtod(argv[optind], &end);
		if (*end) {
			fprintf(stderr, "contactd-command: expected a number, got '%s'\n", argv[optind]);
			return 3;
		}
	}
	contactd_command_t m;
	memset(&m, 0, sizeof m);
	m.utime = now_us();
	m.seq = seq >= 0 ? seq : m.utime;
	m.client = client;
	m.command = (char *)command;
	m.target = (char *)target;
	m.nparams = np;
	m.params = params;
	unsigned char mac[CDD_MAC_BYTES];
	if (cdd_cmd_mac(&key, &m, mac)) {
		fprintf(stderr, "contactd-command: cannot sign the command\n");
		return 3;
	}
	m.nmac = CDD_MAC_BYTES;
	m.mac = (uint8_t *)mac;
	lcm_t *l = lcm_create(lc.url[0] ? lc.url : NULL);
	if (!l) {
		fprintf(stderr, "contactd-command: cannot open LCM at '%s'\n", lc.url);
		return 3;
	}
	/* The ack comes through contactd's own receiver (wire/wire.h); LCM sends. */
	cdw_rx_opts ro = { .local_only = !(network || cdt_lcmconf_network(&lc)) };
	cdw_rx *rx = cdw_rx_open(lc.url[0] ? lc.url : NULL, &ro, err, sizeof err);
	if (!rx) {
		fprintf(stderr, "contactd-command: %s\n", err);
		lcm_destroy(l);
		return 3;
	}
	waiter w = { .seq = m.seq, .client = client };
	cdw_verifier ver;
	if (!pubkey && lc.public_key[0])
		pubkey = lc.public_key;
	if (pubkey) {
		if (cdw_verifier_load(pubkey, &ver, err, sizeof err)) {
			fprintf(stderr, "contactd-command: --pubkey: %s\n", err);
			cdw_rx_close(rx);
			lcm_destroy(l);
			return 3;
		}
		w.ver = &ver;
	}
	contactd_ack_t_checked_sub *sub = contactd_ack_t_subscribe_checked(rx, lc.ack, on_ack, &w);
	if (!sub) {
		fprintf(stderr, "contactd-command: cannot subscribe to %s\n", lc.ack);
		cdw_rx_close(rx);
		lcm_destroy(l);
		return 3;
	}
	contactd_command_t_publish(l, lc.command, &m);
	struct timespec t0;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		cdw_rx_handle_timeout(rx, 50);
		struct timespec t;
		clock_gettime(CLOCK_MONOTONIC, &t);
		if (w.done || (t.tv_sec - t0.tv_sec) + (t.tv_nsec - t0.tv_nsec) * 1e-9 > timeout)
			break;
	}
	contactd_ack_t_unsubscribe_checked(rx, sub);
	cdw_rx_close(rx);
	lcm_destroy(l);
	if (w.forged)
		fprintf(stderr, "contactd-command: %d acks for this command not signed by contactd were ignored\n", w.forged);
	if (!w.done) {
		fprintf(stderr, "contactd-command: no ack for %s %lld within %g s\n", client, (long long)m.seq, timeout);
		return 2;
	}
	if (!w.ver)
		fprintf(stderr, "contactd-command: the ack is not checked (no public key: --pubkey or lcm.public_key)\n");
	puts(w.reason);
	/* The values the command put in force (ack_t.values): one line, for scripts. */
	if (w.nvalues) {
		fputs("values", stdout);
		for (int i = 0; i < w.nvalues; i++)
			printf(" %.9g", w.values[i]);
		putchar('\n');
	}
	return w.success ? 0 : 1;
}
