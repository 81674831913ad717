/* Signatures on contactd's outputs and the key files they need (wire/sign.h). */
#include "wire/sign.h"

#include <errno.h>
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define KEYFILE_MAX 4096

static int hexval(int c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	if (c >= 'a' && c <= 'f')
		return c - 'a' + 10;
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	return -1;
}

int cdw_keyfile_read(const char *path, const char *what, bool secret, unsigned char *out, size_t min, size_t max,
		     size_t *len, char *err, size_t errlen)
{
	*len = 0;
	/* O_NONBLOCK: a FIFO or a device given as the key must not hang the open. */
	int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
	if (fd < 0) {
		int e = errno;
		snprintf(err, errlen, "%s: cannot open %s: %s", path, what, strerror(e));
		return e == ENOENT ? -ENOENT : -EACCES;
	}
	struct stat st;
	int rc = 0;
	char text[KEYFILE_MAX + 1];
	ssize_t n = 0;
	if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
		snprintf(err, errlen, "%s: expected a regular file for %s", path, what);
		rc = -EINVAL;
		goto out;
	}
	if (st.st_size > KEYFILE_MAX) {
		snprintf(err, errlen, "%s: expected %s of at most %d bytes, the file has %lld", path, what, KEYFILE_MAX,
			 (long long)st.st_size);
		rc = -EINVAL;
		goto out;
	}
	/* A key others can read is a key others have. */
	if (secret && (st.st_mode & (S_IRWXG | S_IRWXO))) {
		snprintf(err, errlen, "%s: expected %s readable by its owner only (mode 0600 or 0400), got mode %04o; "
			 "chmod 600 it", path, what, (unsigned)(st.st_mode & 07777));
		rc = -EPERM;
		goto out;
	}
	if (secret && st.st_uid != geteuid()) {
		snprintf(err, errlen, "%s: expected %s owned by the user that reads it (uid %u), got uid %u", path, what,
			 (unsigned)geteuid(), (unsigned)st.st_uid);
		rc = -EPERM;
		goto out;
	}
	n = read(fd, text, KEYFILE_MAX);
	if (n < 0) {
		snprintf(err, errlen, "%s: cannot read %s: %s", path, what, strerror(errno));
		rc = -EACCES;
		goto out;
	}
	size_t digits = 0;
	int hi = -1;
	for (ssize_t i = 0; i < n; i++) {
		int c = (unsigned char)text[i];
		if (c == ' ' || c == '\t' || c == '\n' || c == '\r')
			continue;
		int v = hexval(c);
		if (v < 0 || digits / 2 >= max) {
			if (min == max)
				snprintf(err, errlen, "%s: expected %zu hexadecimal digits for %s, got %s", path, 2 * min,
					 what, v < 0 ? "another character" : "more");
			else
				snprintf(err, errlen, "%s: expected %zu..%zu hexadecimal digits for %s, got %s", path,
					 2 * min, 2 * max, what, v < 0 ? "another character" : "more");
			rc = -EINVAL;
			goto out;
		}
		if (hi < 0) {
			hi = v;
		} else {
			out[digits / 2] = (unsigned char)(hi << 4 | v);
			hi = -1;
		}
		digits++;
	}
	if (hi >= 0 || digits / 2 < min) {
		if (min == max)
			snprintf(err, errlen, "%s: expected %zu hexadecimal digits for %s, got %zu", path, 2 * min, what,
				 digits);
		else
			snprintf(err, errlen, "%s: expected %zu..%zu hexadecimal digits (an even number) for %s, got %zu",
				 path, 2 * min, 2 * max, what, digits);
		rc = -EINVAL;
		goto out;
	}
	*len = digits / 2;
out:
	sodium_memzero(text, sizeof text);
	close(fd);
	if (rc)
		sodium_memzero(out, max);
	return rc;
}

int cdw_signer_load(const char *path, cdw_signer *s, char *err, size_t errlen)
{
	unsigned char seed[32];
	size_t n;
	int rc = cdw_keyfile_read(path, "the output signing key", true, seed, 32, 32, &n, err, errlen);
	if (rc == 0) {
		if (sodium_init() < 0 || crypto_sign_seed_keypair(s->pk, s->sk, seed) != 0) {
			snprintf(err, errlen, "%s: libsodium cannot make a key pair", path);
			rc = -EINVAL;
		}
	}
	sodium_memzero(seed, sizeof seed);
	return rc;
}

int cdw_verifier_load(const char *path, cdw_verifier *v, char *err, size_t errlen)
{
	size_t n;
	if (sodium_init() < 0) {
		snprintf(err, errlen, "libsodium does not start");
		return -EINVAL;
	}
	return cdw_keyfile_read(path, "contactd's public key", false, v->pk, 32, 32, &n, err, errlen);
}

void cdw_signer_public(const cdw_signer *s, cdw_verifier *v)
{
	memcpy(v->pk, s->pk, sizeof v->pk);
}

/* What the signature covers: domain, channel, BLAKE2b-256 of the message
 * with nsig = 0. n0 bytes of buf, then two zero bytes. */
static size_t signed_bytes(unsigned char *out, const char *channel, const uint8_t *buf, size_t n0)
{
	size_t dl = sizeof CDW_SIG_DOMAIN, cl = strlen(channel) + 1;
	memcpy(out, CDW_SIG_DOMAIN, dl);
	memcpy(out + dl, channel, cl);
	crypto_generichash_state h;
	static const uint8_t zero[2] = { 0, 0 };
	crypto_generichash_init(&h, NULL, 0, 32);
	crypto_generichash_update(&h, buf, n0);
	crypto_generichash_update(&h, zero, 2);
	crypto_generichash_final(&h, out + dl + cl, 32);
	return dl + cl + 32;
}

int cdw_sign(const cdw_signer *s, const char *channel, uint8_t *buf, size_t len, size_t cap)
{
	if (len < 2 || buf[len - 2] || buf[len - 1] || cap < len + CDW_SIG_BYTES || strlen(channel) > 255)
		return -1;
	unsigned char m[sizeof CDW_SIG_DOMAIN + 256 + 32];
	size_t mlen = signed_bytes(m, channel, buf, len - 2);
	crypto_sign_detached(buf + len, NULL, m, mlen, s->sk);
	buf[len - 2] = 0;
	buf[len - 1] = CDW_SIG_BYTES;
	return (int)(len + CDW_SIG_BYTES);
}

cdw_sig_result cdw_verify(const cdw_verifier *v, const char *channel, const uint8_t *buf, size_t len)
{
	if (len < CDW_SIG_TRAILER)
		return CDW_SIG_UNSIGNED;
	size_t at = len - CDW_SIG_TRAILER;
	if (buf[at] != 0 || buf[at + 1] != CDW_SIG_BYTES)
		return buf[len - 2] == 0 && buf[len - 1] == 0 ? CDW_SIG_UNSIGNED : CDW_SIG_BAD;
	if (strlen(channel) > 255)
		return CDW_SIG_BAD;
	unsigned char m[sizeof CDW_SIG_DOMAIN + 256 + 32];
	size_t mlen = signed_bytes(m, channel, buf, at);
	return crypto_sign_verify_detached(buf + at + 2, m, mlen, v->pk) == 0 ? CDW_SIG_OK : CDW_SIG_BAD;
}

const char *cdw_sig_name(cdw_sig_result r)
{
	switch (r) {
	case CDW_SIG_OK: return "signed by contactd";
	case CDW_SIG_UNSIGNED: return "not signed";
	default: return "signature not contactd's";
	}
}

void cdw_fresh_init(cdw_fresh *f, int64_t max_skew_us)
{
	memset(f, 0, sizeof *f);
	f->max_skew_us = max_skew_us;
}

cdw_fresh_result cdw_fresh_time(const cdw_fresh *f, int64_t utime, int64_t now_us)
{
	if (utime < now_us - f->max_skew_us)
		return CDW_FRESH_STALE;
	if (utime > now_us + f->max_skew_us)
		return CDW_FRESH_FUTURE;
	return CDW_FRESH_OK;
}

cdw_fresh_result cdw_fresh_take(cdw_fresh *f, int64_t instance, int64_t seq, int64_t utime, int64_t now_us)
{
	cdw_fresh_result r = cdw_fresh_time(f, utime, now_us);
	if (r != CDW_FRESH_OK)
		return r;
	if (f->have && instance == f->instance && seq <= f->seq)
		return CDW_FRESH_REPLAY;
	f->have = true;
	f->instance = instance;
	f->seq = seq;
	return CDW_FRESH_OK;
}

const char *cdw_fresh_name(cdw_fresh_result r)
{
	switch (r) {
	case CDW_FRESH_OK: return "fresh";
	case CDW_FRESH_STALE: return "too old";
	case CDW_FRESH_FUTURE: return "from the future";
	default: return "replayed (seq not above the last)";
	}
}
