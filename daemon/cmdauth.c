/* Authentication of commands: see cmdauth.h. */
#include "daemon/cmdauth.h"
#include "wire/sign.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <sodium.h>

int cdd_key_load(const char *path, cdd_key *k, char *err, size_t errlen)
{
	memset(k, 0, sizeof *k);
	return cdw_keyfile_read(path, "the command key", true, k->key, CDD_KEY_MIN, CDD_KEY_MAX, &k->len, err, errlen);
}

int cdd_cmd_mac(const cdd_key *k, const contactd_command_t *m, unsigned char mac[CDD_MAC_BYTES])
{
	contactd_command_t c = *m;
	c.nmac = 0;
	c.mac = NULL;
	int n = contactd_command_t_encoded_size(&c);
	if (n <= 0)
		return -EINVAL;
	unsigned char *buf = malloc((size_t)n);
	if (!buf)
		return -ENOMEM;
	int rc = contactd_command_t_encode(buf, 0, n, &c) == n ? 0 : -EINVAL;
	if (rc == 0) {
		crypto_auth_hmacsha256_state st;
		crypto_auth_hmacsha256_init(&st, k->key, k->len);
		crypto_auth_hmacsha256_update(&st, buf, (unsigned long long)n);
		crypto_auth_hmacsha256_final(&st, mac);
		sodium_memzero(&st, sizeof st);
	}
	free(buf);
	return rc;
}

void cdd_auth_init(cdd_auth *a, const cdd_key *k, int64_t start_real_ns, double max_skew_ms,
		   double rate_hz, double burst)
{
	memset(a, 0, sizeof *a);
	a->key = *k;
	a->start_us = start_real_ns / 1000;
	a->max_skew_us = (int64_t)(max_skew_ms * 1000.0);
	a->rate_hz = rate_hz;
	a->burst = burst;
	a->tokens = burst;
	a->refill_ns = INT64_MIN;   /* the first check starts the clock */
}

int cdd_auth_check(cdd_auth *a, const contactd_command_t *m, int64_t now_real_ns, int64_t now_mono_ns)
{
	if (m->nmac != CDD_MAC_BYTES || !m->mac)
		return CDD_AUTH_UNSIGNED;
	unsigned char mac[CDD_MAC_BYTES];
	if (cdd_cmd_mac(&a->key, m, mac) != 0 || sodium_memcmp(mac, m->mac, CDD_MAC_BYTES) != 0)
		return CDD_AUTH_BAD_MAC;
	size_t cl = m->client ? strlen(m->client) : 0;
	if (cl == 0 || cl > CDD_CLIENT_MAX)
		return CDD_AUTH_BAD_CLIENT;
	int64_t now_us = now_real_ns / 1000;
	if (m->utime < now_us - a->max_skew_us)
		return CDD_AUTH_STALE;
	if (m->utime > now_us + a->max_skew_us)
		return CDD_AUTH_FUTURE;
	if (m->utime < a->start_us)
		return CDD_AUTH_BEFORE_START;
	int c;
	for (c = 0; c < a->nclients; c++)
		if (!strcmp(a->client[c].name, m->client))
			break;
	if (c < a->nclients) {
		const cdd_auth_client *k = &a->client[c];
		if (m->utime == k->utime && m->seq == k->seq && !sodium_memcmp(m->mac, k->mac, CDD_MAC_BYTES))
			return CDD_AUTH_DUPLICATE;
		if (m->utime < k->utime || (m->utime == k->utime && m->seq <= k->seq))
			return CDD_AUTH_REPLAY;
	}
	if (c == a->nclients && a->nclients == CDD_AUTH_MAX_CLIENTS)
		return CDD_AUTH_CLIENTS;
	/* An authentic, fresh command uses up its place in the order whatever
	 * happens to it next (rate limit, bad target, robot moving): the same
	 * bytes cannot be accepted later. */
	if (c == a->nclients) {
		memcpy(a->client[c].name, m->client, cl + 1);
		a->nclients++;
	}
	a->client[c].utime = m->utime;
	a->client[c].seq = m->seq;
	memcpy(a->client[c].mac, m->mac, CDD_MAC_BYTES);
	/* Refill, then take a token. */
	if (a->refill_ns == INT64_MIN)
		a->refill_ns = now_mono_ns;
	double dt = (double)(now_mono_ns - a->refill_ns) * 1e-9;
	if (dt > 0) {
		a->tokens += dt * a->rate_hz;
		if (a->tokens > a->burst)
			a->tokens = a->burst;
		a->refill_ns = now_mono_ns;
	}
	if (a->tokens < 1.0)
		return CDD_AUTH_RATE;
	a->tokens -= 1.0;
	return CDD_AUTH_OK;
}

const char *cdd_auth_reason(int r)
{
	switch (r) {
	case CDD_AUTH_OK: return "ok";
	case CDD_AUTH_UNSIGNED: return "refused: not authenticated (no 32-byte mac; docs/lcm.md, \"Signing a command\")";
	case CDD_AUTH_BAD_MAC: return "refused: not authenticated (wrong mac)";
	case CDD_AUTH_BAD_CLIENT: return "refused: client name must be 1..63 characters";
	case CDD_AUTH_STALE: return "refused: too old (utime outside commands.max_skew_ms)";
	case CDD_AUTH_FUTURE: return "refused: utime in the future (outside commands.max_skew_ms)";
	case CDD_AUTH_BEFORE_START: return "refused: signed before the daemon started";
	case CDD_AUTH_REPLAY: return "refused: not after the client's last command (utime, seq): a replay?";
	case CDD_AUTH_DUPLICATE: return "refused: a duplicate of the client's last command (already answered)";
	case CDD_AUTH_CLIENTS: return "refused: too many clients";
	case CDD_AUTH_RATE: return "refused: rate limit (commands.rate_hz)";
	default: return "refused";
	}
}
