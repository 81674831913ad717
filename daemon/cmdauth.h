/* Authentication of commands (docs/lcm.md "Signing a command", docs/safety.md
 * "The command channel").
 *
 * A command is accepted only when, in this order:
 *   1. it carries a 32-byte mac equal to HMAC-SHA256(key, the command_t encoded
 *      with nmac = 0 and mac empty), the key being the one in
 *      commands.key_file (libsodium's HMAC; compared in constant time);
 *   2. its utime (the sender's CLOCK_REALTIME, µs) is within max_skew of the
 *      daemon's clock, and not before the daemon started (a command recorded
 *      before a restart cannot be replayed after it);
 *   3. it comes after the last command authenticated from the same client,
 *      ordered by (utime, seq): a command is its bytes, and the same bytes
 *      again are a duplicate (not answered), anything at or before the last
 *      a replay. The order is recorded before the rate limit and before the
 *      command's own rules, so a command refused for any reason cannot be
 *      sent again later; and since utime leads, no value of seq holds a
 *      client back beyond the skew window (up to CDD_AUTH_MAX_CLIENTS
 *      clients; only authenticated clients take a slot);
 *   4. the token bucket (rate_hz, burst) has a token left.
 * Each refusal has its own code, so the channel's account (status_t) can say
 * why. Pure logic on caller-owned state: no I/O after cdd_key_load, no LCM.
 * Not real-time (the LCM thread runs it).
 */
#ifndef CONTACTD_DAEMON_CMDAUTH_H
#define CONTACTD_DAEMON_CMDAUTH_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "lcmtypes/contactd_command_t.h"

#define CDD_KEY_MIN 16              /* bytes (32 hex digits) */
#define CDD_KEY_MAX 64
#define CDD_MAC_BYTES 32
#define CDD_AUTH_MAX_CLIENTS 32
#define CDD_CLIENT_MAX 63           /* characters of a client name */

typedef struct {
	unsigned char key[CDD_KEY_MAX];
	size_t len;
} cdd_key;

/* Reads a key file: hexadecimal digits (white space ignored), 16..64 bytes.
 * Refuses a file that is not a regular file, is readable or writable by
 * group or others, or is not owned by the user the daemon runs as. Returns 0,
 * or -ENOENT/-EACCES/-EPERM/-EINVAL with "PATH: ..." in err. */
int cdd_key_load(const char *path, cdd_key *k, char *err, size_t errlen);

/* HMAC-SHA256 of m encoded with nmac = 0 (m's own mac is ignored) into mac.
 * Returns 0, or -ENOMEM / -EINVAL (the message does not encode). */
int cdd_cmd_mac(const cdd_key *k, const contactd_command_t *m, unsigned char mac[CDD_MAC_BYTES]);

typedef enum {
	CDD_AUTH_OK = 0,
	CDD_AUTH_UNSIGNED,          /* no mac, or not 32 bytes */
	CDD_AUTH_BAD_MAC,
	CDD_AUTH_BAD_CLIENT,        /* empty or too long a client name */
	CDD_AUTH_STALE,             /* utime older than max_skew */
	CDD_AUTH_FUTURE,            /* utime later than max_skew */
	CDD_AUTH_BEFORE_START,      /* utime before the daemon started */
	CDD_AUTH_REPLAY,            /* (utime, seq) not after the client's last */
	CDD_AUTH_DUPLICATE,         /* the client's last command again, byte for byte */
	CDD_AUTH_CLIENTS,           /* a new client beyond CDD_AUTH_MAX_CLIENTS */
	CDD_AUTH_RATE,              /* no token left */
} cdd_auth_result;

typedef struct {
	char name[CDD_CLIENT_MAX + 1];
	int64_t utime, seq;         /* the last authenticated command */
	unsigned char mac[CDD_MAC_BYTES];
} cdd_auth_client;

typedef struct {
	cdd_key key;
	int64_t start_us;           /* the daemon's start, CLOCK_REALTIME µs */
	int64_t max_skew_us;
	double rate_hz, burst, tokens;
	int64_t refill_ns;          /* CLOCK_MONOTONIC of the last refill */
	int nclients;
	cdd_auth_client client[CDD_AUTH_MAX_CLIENTS];
} cdd_auth;

/* Sets up a with a loaded key, the daemon's start time (CLOCK_REALTIME ns),
 * the skew window (ms) and the bucket (commands per second, burst; full at
 * the first check). */
void cdd_auth_init(cdd_auth *a, const cdd_key *k, int64_t start_real_ns, double max_skew_ms,
		   double rate_hz, double burst);

/* Checks m (see the top of this file); once it is authenticated and fresh
 * its (utime, seq) is recorded, whatever follows; on CDD_AUTH_OK a token is taken. now_real_ns: CLOCK_REALTIME, now_mono_ns:
 * CLOCK_MONOTONIC (the bucket). */
int cdd_auth_check(cdd_auth *a, const contactd_command_t *m, int64_t now_real_ns, int64_t now_mono_ns);

/* "refused: not authenticated (bad mac)" and so on. */
const char *cdd_auth_reason(int result);

#endif
