/* Signatures on contactd's outputs (docs/safety.md, "Outputs: who can make a
 * supervisor believe what").
 *
 * The daemon signs every contacts_t, status_t, event_t and ack_t it
 * publishes with an Ed25519 key only it holds; a supervisor verifies them
 * with the public half, which lets it check contactd without being able to
 * speak for it. The signed types end with
 *     int16_t nsig; byte sig[nsig];
 * and the signature is over
 *     "contactd-out-v1\0" || channel || "\0" || BLAKE2b-256(M0)
 * where M0 is the message encoded with nsig = 0 (its last two bytes zero):
 * the channel is bound (a status cannot pass for another daemon's, or on
 * another channel), and the type by the fingerprint M0 starts with. A
 * signature says who sent a message, not when: freshness (utime against
 * the receiver's clock, the daemon's instance and seq) is the receiver's
 * check (cdw_fresh).
 *
 * Key files are hexadecimal text (white space ignored): the signing key is
 * the 32-byte Ed25519 seed, readable by its owner only; the public key is
 * 32 bytes, anyone may read it. contactd-keygen writes a pair.
 */
#ifndef CONTACTD_WIRE_SIGN_H
#define CONTACTD_WIRE_SIGN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CDW_SIG_BYTES 64
#define CDW_SIG_TRAILER (2 + CDW_SIG_BYTES)   /* nsig and sig at a signed message's end */
#define CDW_SIG_DOMAIN "contactd-out-v1"

/* A key file of hexadecimal digits into out[0..*len) (min..max bytes).
 * secret: refused unless readable and writable by its owner only and owned
 * by this process's user. Only a regular file is opened (never blocking on a
 * FIFO or a device), at most 4 KiB. Returns 0, or -ENOENT / -EACCES / -EPERM
 * / -EINVAL with "PATH: ..." naming `what` in err. */
int cdw_keyfile_read(const char *path, const char *what, bool secret, unsigned char *out, size_t min, size_t max,
		     size_t *len, char *err, size_t errlen);

typedef struct {
	unsigned char sk[64];          /* libsodium's secret key: seed and public key */
	unsigned char pk[32];
} cdw_signer;

typedef struct {
	unsigned char pk[32];
} cdw_verifier;

/* Loads the signing key (a seed file). 0 or a negative errno with err set. */
int cdw_signer_load(const char *path, cdw_signer *s, char *err, size_t errlen);
/* Loads a public key. 0 or a negative errno with err set. */
int cdw_verifier_load(const char *path, cdw_verifier *v, char *err, size_t errlen);
/* The public half of a signer, as a verifier. */
void cdw_signer_public(const cdw_signer *s, cdw_verifier *v);

/* Signs the message buf[0..len), encoded with nsig = 0 (so ending in two
 * zero bytes), in place: nsig becomes 64 and the signature is appended.
 * Returns the new length (len + 64), or -1 when buf does not end in a zero
 * nsig or cap is too small. */
int cdw_sign(const cdw_signer *s, const char *channel, uint8_t *buf, size_t len, size_t cap);

typedef enum {
	CDW_SIG_OK = 0,
	CDW_SIG_UNSIGNED,       /* nsig 0, or too short to carry one */
	CDW_SIG_BAD,            /* a signature, not contactd's (or not over these bytes) */
} cdw_sig_result;

/* Checks the signature of a whole received message on channel. */
cdw_sig_result cdw_verify(const cdw_verifier *v, const char *channel, const uint8_t *buf, size_t len);
const char *cdw_sig_name(cdw_sig_result r);

/* Freshness of signed messages from one daemon: a message is taken when its
 * utime is within max_skew_us of the receiver's clock and it comes after the
 * last one taken from the same instance (seq higher); a new instance (the
 * daemon restarted) starts over. */
typedef struct {
	int64_t max_skew_us;
	bool have;
	int64_t instance, seq;
} cdw_fresh;

typedef enum {
	CDW_FRESH_OK = 0,
	CDW_FRESH_STALE,        /* utime older than max_skew */
	CDW_FRESH_FUTURE,       /* utime later than max_skew */
	CDW_FRESH_REPLAY,       /* seq not above the last taken from this instance */
} cdw_fresh_result;

void cdw_fresh_init(cdw_fresh *f, int64_t max_skew_us);
/* Judges (and, when OK, takes) a message; now_us: CLOCK_REALTIME µs. */
cdw_fresh_result cdw_fresh_take(cdw_fresh *f, int64_t instance, int64_t seq, int64_t utime, int64_t now_us);
/* Judges the time alone (messages without an order of their own: acks). */
cdw_fresh_result cdw_fresh_time(const cdw_fresh *f, int64_t utime, int64_t now_us);
const char *cdw_fresh_name(cdw_fresh_result r);

#ifdef __cplusplus
}
#endif
#endif
