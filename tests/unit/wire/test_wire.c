/* The LCM receive layer (wire/): the URL, reassembly of crafted and valid
 * fragment sequences, reception of what liblcm itself sends (an independent
 * sender: short messages, the largest short one, fragmented ones up to the
 * cap) in a private network namespace, the Python module against the C one
 * on the same datagrams (the fuzzer's smoke run is tests/unit/daemon/test_fuzz.c's). */
#include <check.h>
#include <errno.h>
#include <limits.h>
#include <lcm/lcm.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "wire/wire.h"
#include "wire/sign.h"
#include <sodium.h>
#include <sys/stat.h>

static void be32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

/* A fragment datagram: header, then (fragment 0) the channel, then bytes. */
static size_t frag(uint8_t *out, uint32_t seq, uint32_t size, uint32_t off, uint16_t no, uint16_t count,
		   const char *channel, const uint8_t *bytes, size_t n)
{
	be32(out, CDW_MAGIC_FRAG);
	be32(out + 4, seq);
	be32(out + 8, size);
	be32(out + 12, off);
	out[16] = (uint8_t)(no >> 8), out[17] = (uint8_t)no;
	out[18] = (uint8_t)(count >> 8), out[19] = (uint8_t)count;
	size_t at = CDW_FRAG_HDR;
	if (channel) {
		size_t cl = strlen(channel) + 1;
		memcpy(out + at, channel, cl);
		at += cl;
	}
	memcpy(out + at, bytes, n);
	return at + n;
}

static size_t shortmsg(uint8_t *out, const char *channel, const uint8_t *bytes, size_t n)
{
	be32(out, CDW_MAGIC_SHORT);
	be32(out + 4, 7);
	size_t cl = strlen(channel) + 1;
	memcpy(out + 8, channel, cl);
	memcpy(out + 8 + cl, bytes, n);
	return 8 + cl + n;
}

START_TEST(t_url)
{
	cdw_url u;
	char err[256];
	ck_assert_int_eq(cdw_url_parse("udpm://239.255.76.67:7667?ttl=0", &u, err, sizeof err), 0);
	ck_assert_str_eq(u.group, "239.255.76.67");
	ck_assert_int_eq(u.port, 7667);
	ck_assert_int_eq(u.ttl, 0);
	ck_assert_int_eq(cdw_url_parse("udpm://224.1.2.3:9?ttl=1&recv_buf_size=4194304", &u, err, sizeof err), 0);
	ck_assert_int_eq(u.port, 9);
	ck_assert_int_eq(u.ttl, 1);
	ck_assert_int_eq(u.recv_buf_size, 4194304);
	ck_assert_int_eq(cdw_url_parse("udpm://239.0.0.1", &u, err, sizeof err), 0);
	ck_assert_int_eq(u.port, 7667);
	/* The default: $LCM_DEFAULT_URL, else LCM's own. */
	unsetenv("LCM_DEFAULT_URL");
	ck_assert_int_eq(cdw_url_parse(NULL, &u, err, sizeof err), 0);
	ck_assert_str_eq(u.group, "239.255.76.67");
	setenv("LCM_DEFAULT_URL", "udpm://239.1.1.1:1234?ttl=0", 1);
	ck_assert_int_eq(cdw_url_parse("", &u, err, sizeof err), 0);
	ck_assert_int_eq(u.port, 1234);
	unsetenv("LCM_DEFAULT_URL");
	static const char *const bad[][2] = {
		{ "memq://", "receive only UDP multicast" },
		{ "udpm://10.0.0.1:7667", "multicast group" },
		{ "udpm://239.255.76.67:0", "port 1..65535" },
		{ "udpm://239.255.76.67:70000", "port 1..65535" },
		{ "udpm://239.255.76.67:7667?ttl=256", "ttl=0..255" },
		{ "udpm://239.255.76.67:7667?ttl=-1", "ttl=0..255" },
		{ "udpm://239.255.76.67:7667?rcv=1", "expected options" },
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		ck_assert_int_eq(cdw_url_parse(bad[i][0], &u, err, sizeof err), -EINVAL);
		ck_assert_msg(strstr(err, bad[i][1]) && strstr(err, bad[i][0]), "%s: %s", bad[i][0], err);
	}
}
END_TEST

/* The two datagrams that crashed liblcm 1.3.1 subscribers. */
START_TEST(t_known_attacks)
{
	cdw_reasm *r = cdw_reasm_new(1 << 20);
	uint8_t d[2048], bytes[1024] = { 0 };
	cdw_msg m;
	/* A fragment announcing 1000 bytes, then one at offset 0xFFFFFF00: in
	 * 32 bits 0xFFFFFF00 + 300 wraps below 1000 and liblcm copies 4 GiB away. */
	size_t n = frag(d, 1, 1000, 0, 0, 2, "CONTACTD_COMMAND", bytes, 100);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 1, NULL, NULL, &m), 0);
	n = frag(d, 1, 1000, 0xFFFFFF00u, 1, 2, NULL, bytes, 300);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 2, NULL, NULL, &m), 0);
	ck_assert_uint_eq(cdw_reasm_stats(r)->drops[CDW_DROP_FRAG_BOUNDS], 1);
	/* 23 bytes: a header and a 15-character channel without its NUL, no
	 * payload (liblcm hands on data_size = 4294967295). */
	n = shortmsg(d, "CONTACTD_STATUS", NULL, 0) - 1;
	ck_assert_uint_eq(n, 23);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 3, 3, NULL, NULL, &m), 0);
	ck_assert_uint_eq(cdw_reasm_stats(r)->drops[CDW_DROP_CHANNEL], 1);
	/* Negative control: with its NUL, the same is a message of 0 bytes. */
	n++;
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 3, 4, NULL, NULL, &m), 1);
	ck_assert_str_eq(m.channel, "CONTACTD_STATUS");
	ck_assert_uint_eq(m.len, 0);
	ck_assert_uint_eq(cdw_stats_bad(cdw_reasm_stats(r)), 2);
	cdw_reasm_free(r);
}
END_TEST

START_TEST(t_fragments)
{
	cdw_reasm *r = cdw_reasm_new(4096);
	uint8_t d[2048], msg[3000];
	for (size_t i = 0; i < sizeof msg; i++)
		msg[i] = (uint8_t)(i * 7 + 3);
	cdw_msg m;
	const cdw_stats *s = cdw_reasm_stats(r);
	/* 3000 bytes in three fragments, the last two out of order, a repeat. */
	size_t n = frag(d, 9, 3000, 0, 0, 3, "CH", msg, 1000);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 1, NULL, NULL, &m), 0);
	n = frag(d, 9, 3000, 2000, 2, 3, NULL, msg + 2000, 1000);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 2, NULL, NULL, &m), 0);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 3, NULL, NULL, &m), 0);
	ck_assert_uint_eq(s->drops[CDW_DROP_FRAG_REPEAT], 1);
	/* Another sender's fragment in between changes nothing here. */
	size_t n2 = frag(d + 1024, 1, 50, 0, 0, 2, "CH", msg, 10);
	ck_assert_int_eq(cdw_reasm_feed(r, d + 1024, n2, 1, 77, 4, NULL, NULL, &m), 0);
	n = frag(d, 9, 3000, 1000, 1, 3, NULL, msg + 1000, 1000);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 5, NULL, NULL, &m), 1);
	ck_assert_str_eq(m.channel, "CH");
	ck_assert_uint_eq(m.len, 3000);
	ck_assert_mem_eq(m.data, msg, 3000);
	/* A later fragment without its first; a fragment number at the count;
	 * fragment 0 not at offset 0; a size over the cap; sizes that do not add up. */
	n = frag(d, 10, 3000, 1000, 1, 3, NULL, msg, 1000);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 6, NULL, NULL, &m), 0);
	ck_assert_uint_eq(s->drops[CDW_DROP_FRAG_ORPHAN], 1);
	n = frag(d, 11, 3000, 0, 3, 3, NULL, msg, 10);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 7, NULL, NULL, &m), 0);
	n = frag(d, 11, 3000, 5, 0, 3, "CH", msg, 10);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 8, NULL, NULL, &m), 0);
	ck_assert_uint_eq(s->drops[CDW_DROP_FRAG_HEADER], 2);
	n = frag(d, 12, 4097, 0, 0, 3, "CH", msg, 10);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 9, NULL, NULL, &m), 0);
	ck_assert_uint_eq(s->drops[CDW_DROP_TOO_BIG], 1);
	n = frag(d, 13, 100, 0, 0, 2, "CH", msg, 40);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 10, NULL, NULL, &m), 0);
	n = frag(d, 13, 100, 40, 1, 2, NULL, msg, 50);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 11, NULL, NULL, &m), 0);
	ck_assert_uint_eq(s->drops[CDW_DROP_FRAG_SIZE], 1);
	/* Overlapping fragments whose sizes add up: delivered, the hole zeros
	 * (the checked decoder and the signature judge the bytes). */
	n = frag(d, 14, 100, 0, 0, 2, "CH", msg, 50);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 12, NULL, NULL, &m), 0);
	n = frag(d, 14, 100, 40, 1, 2, NULL, msg, 50);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 13, NULL, NULL, &m), 1);
	ck_assert_uint_eq(m.len, 100);
	for (int i = 90; i < 100; i++)
		ck_assert_uint_eq(m.data[i], 0);
	/* Unfinished messages: replaced by the sender's next, expired, evicted. */
	n = frag(d, 20, 100, 0, 0, 2, "CH", msg, 50);
	cdw_reasm_feed(r, d, n, 1, 2, 14, NULL, NULL, &m);
	n = frag(d, 21, 100, 0, 0, 2, "CH", msg, 50);
	cdw_reasm_feed(r, d, n, 1, 2, 15, NULL, NULL, &m);
	ck_assert_uint_eq(s->drops[CDW_DROP_INCOMPLETE], 1);
	/* Both that one and the other sender's from t = 4 are too old now. */
	cdw_reasm_expire(r, 15 + 1000001, 1000000);
	ck_assert_uint_eq(s->drops[CDW_DROP_INCOMPLETE], 3);
	for (uint16_t p = 0; p < CDW_REASM_SLOTS + 1; p++) {
		n = frag(d, 30, 100, 0, 0, 2, "CH", msg, 50);
		cdw_reasm_feed(r, d, n, 1, (uint16_t)(100 + p), 100 + p, NULL, NULL, &m);
	}
	ck_assert_uint_eq(s->drops[CDW_DROP_INCOMPLETE], 4);
	/* The oldest went: its second half is an orphan, the newest completes. */
	n = frag(d, 30, 100, 50, 1, 2, NULL, msg + 50, 50);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 100, 200, NULL, NULL, &m), 0);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 100 + CDW_REASM_SLOTS, 201, NULL, NULL, &m), 1);
	ck_assert_mem_eq(m.data, msg, 100);
	cdw_reasm_free(r);
}
END_TEST

static bool only_a(const char *ch, void *u)
{
	(void)u;
	return !strcmp(ch, "A");
}

START_TEST(t_unsubscribed)
{
	cdw_reasm *r = cdw_reasm_new(4096);
	uint8_t d[256], b[100] = { 1 };
	cdw_msg m;
	size_t n = shortmsg(d, "B", b, 10);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 1, only_a, NULL, &m), 0);
	n = frag(d, 1, 100, 0, 0, 2, "B", b, 50);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 2, only_a, NULL, &m), 0);
	n = frag(d, 1, 100, 50, 1, 2, NULL, b, 50);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 3, only_a, NULL, &m), 0);
	ck_assert_uint_eq(cdw_reasm_stats(r)->drops[CDW_DROP_UNSUBSCRIBED], 2);
	ck_assert_uint_eq(cdw_stats_bad(cdw_reasm_stats(r)), 0);
	n = shortmsg(d, "A", b, 10);
	ck_assert_int_eq(cdw_reasm_feed(r, d, n, 1, 2, 4, only_a, NULL, &m), 1);
	cdw_reasm_free(r);
}
END_TEST


/* ---- signatures on the outputs (wire/sign.h) ---- */

static const char *write_key(const char *dir, const char *name, const char *hex, mode_t mode)
{
	static char path[4][PATH_MAX];
	static int k;
	char *p = path[k++ % 4];
	snprintf(p, PATH_MAX, "%s/%s", dir, name);
	FILE *f = fopen(p, "w");
	fputs(hex, f);
	fclose(f);
	chmod(p, mode);
	return p;
}

/* A message as the daemon encodes it: some bytes, then nsig = 0. */
static size_t unsigned_msg(uint8_t *b, size_t n)
{
	for (size_t i = 0; i < n; i++)
		b[i] = (uint8_t)(i * 31 + 7);
	b[n] = 0, b[n + 1] = 0;
	return n + 2;
}

START_TEST(t_sign)
{
	char dir[] = "/tmp/cdw-sign-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	const char *seed = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n";
	char err[512];
	cdw_signer s;
	cdw_verifier v, other;
	ck_assert_msg(cdw_signer_load(write_key(dir, "k", seed, 0600), &s, err, sizeof err) == 0, "%s", err);
	cdw_signer_public(&s, &v);
	/* The public key libsodium derives from this seed (RFC 8032 key derivation). */
	char hex[65];
	sodium_bin2hex(hex, sizeof hex, v.pk, 32);
	unsigned char pk2[32], sk2[64], sd[32];
	for (int i = 0; i < 32; i++)
		sd[i] = (unsigned char)i;
	crypto_sign_seed_keypair(pk2, sk2, sd);
	ck_assert_mem_eq(v.pk, pk2, 32);
	uint8_t b[600], c[600];
	size_t n = unsigned_msg(b, 400);
	ck_assert_int_eq(cdw_verify(&v, "CONTACTD_STATUS", b, n), CDW_SIG_UNSIGNED);
	int len = cdw_sign(&s, "CONTACTD_STATUS", b, n, sizeof b);
	ck_assert_int_eq(len, (int)n + 64);
	ck_assert_uint_eq(b[n - 2], 0);
	ck_assert_uint_eq(b[n - 1], 64);
	ck_assert_int_eq(cdw_verify(&v, "CONTACTD_STATUS", b, (size_t)len), CDW_SIG_OK);
	/* Bound to its channel; every single bit flipped is refused. */
	ck_assert_int_eq(cdw_verify(&v, "CONTACTD_CONTACTS", b, (size_t)len), CDW_SIG_BAD);
	int refused = 0;
	for (int bit = 0; bit < len * 8; bit++) {
		memcpy(c, b, (size_t)len);
		c[bit / 8] ^= (uint8_t)(1u << (bit % 8));
		refused += cdw_verify(&v, "CONTACTD_STATUS", c, (size_t)len) != CDW_SIG_OK;
	}
	ck_assert_int_eq(refused, len * 8);
	/* Another key's signature; a message cut short; a signature on what is not nsig = 0. */
	const char *seed2 = "1f1e1d1c1b1a191817161514131211100f0e0d0c0b0a09080706050403020100";
	cdw_signer s2;
	ck_assert_int_eq(cdw_signer_load(write_key(dir, "k2", seed2, 0400), &s2, err, sizeof err), 0);
	cdw_signer_public(&s2, &other);
	ck_assert_int_eq(cdw_verify(&other, "CONTACTD_STATUS", b, (size_t)len), CDW_SIG_BAD);
	ck_assert_int_eq(cdw_verify(&v, "CONTACTD_STATUS", b, (size_t)len - 1), CDW_SIG_BAD);
	ck_assert_int_eq(cdw_verify(&v, "CONTACTD_STATUS", b, 10), CDW_SIG_UNSIGNED);
	ck_assert_int_eq(cdw_sign(&s, "CONTACTD_STATUS", b, (size_t)len, sizeof b), -1);
	n = unsigned_msg(b, 100);
	ck_assert_int_eq(cdw_sign(&s, "CONTACTD_STATUS", b, n, n + 63), -1);
	/* Key files: the public key as contactd-keygen writes it; refused ones say why. */
	ck_assert_int_eq(cdw_verifier_load(write_key(dir, "k.pub", hex, 0644), &other, err, sizeof err), 0);
	ck_assert_mem_eq(other.pk, v.pk, 32);
	ck_assert_int_eq(cdw_signer_load(write_key(dir, "open", seed, 0644), &s2, err, sizeof err), -EPERM);
	ck_assert_msg(strstr(err, "readable by its owner only"), "%s", err);
	ck_assert_int_eq(cdw_signer_load(write_key(dir, "short", "0011", 0600), &s2, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "expected 64 hexadecimal digits"), "%s", err);
	ck_assert_int_eq(cdw_signer_load(write_key(dir, "bad", "zz", 0600), &s2, err, sizeof err), -EINVAL);
	ck_assert_int_eq(cdw_verifier_load("/nonexistent/k.pub", &other, err, sizeof err), -ENOENT);
	/* Not a regular file: refused at once, never a blocking read (a FIFO, a device). */
	char fifo[PATH_MAX];
	snprintf(fifo, sizeof fifo, "%s/fifo", dir);
	ck_assert_int_eq(mkfifo(fifo, 0600), 0);
	ck_assert_int_eq(cdw_signer_load(fifo, &s2, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "expected a regular file"), "%s", err);
	ck_assert_int_eq(cdw_verifier_load("/dev/zero", &other, err, sizeof err), -EINVAL);
	/* Too big for a key. */
	char big[PATH_MAX];
	snprintf(big, sizeof big, "%s/big", dir);
	FILE *f = fopen(big, "w");
	for (int i = 0; i < 5000; i++)
		fputc('0', f);
	fclose(f);
	ck_assert_int_eq(cdw_verifier_load(big, &other, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "at most 4096 bytes"), "%s", err);
	char cmd[PATH_MAX + 16];
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	ck_assert_int_eq(system(cmd), 0);
}
END_TEST

START_TEST(t_fresh)
{
	cdw_fresh f;
	cdw_fresh_init(&f, 1000000);
	int64_t now = 1700000000000000;
	ck_assert_int_eq(cdw_fresh_take(&f, 7, 10, now - 999999, now), CDW_FRESH_OK);
	ck_assert_int_eq(cdw_fresh_take(&f, 7, 10, now, now), CDW_FRESH_REPLAY);
	ck_assert_int_eq(cdw_fresh_take(&f, 7, 9, now, now), CDW_FRESH_REPLAY);
	ck_assert_int_eq(cdw_fresh_take(&f, 7, 11, now, now), CDW_FRESH_OK);
	ck_assert_int_eq(cdw_fresh_take(&f, 7, 12, now - 1000001, now), CDW_FRESH_STALE);
	ck_assert_int_eq(cdw_fresh_take(&f, 7, 12, now + 1000001, now), CDW_FRESH_FUTURE);
	/* A restart: another instance, seq from 1 again. */
	ck_assert_int_eq(cdw_fresh_take(&f, 8, 1, now, now), CDW_FRESH_OK);
	ck_assert_int_eq(cdw_fresh_take(&f, 8, 1, now, now), CDW_FRESH_REPLAY);
	/* An old instance's messages, fresh in time, are not refused by order alone:
	 * only by their age (a stale capture is stale). */
	ck_assert_int_eq(cdw_fresh_time(&f, now - 2000000, now), CDW_FRESH_STALE);
}
END_TEST

/* ---- liblcm as the sender, in a network namespace of this test's own ---- */

static void private_net(void)
{
	ck_assert_msg(unshare(CLONE_NEWNET) == 0, "unshare(CLONE_NEWNET): %s (needs root)", strerror(errno));
	ck_assert_int_eq(system("ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo"), 0);
}

typedef struct {
	int n;
	size_t len[16];
	uint8_t first[16], last[16];
	char channel[16][64];
} got;

static void on_msg(const cdw_msg *m, void *u)
{
	got *g = u;
	if (g->n == 16)
		return;
	g->len[g->n] = m->len;
	g->first[g->n] = m->len ? m->data[0] : 0;
	g->last[g->n] = m->len ? m->data[m->len - 1] : 0;
	snprintf(g->channel[g->n], 64, "%s", m->channel);
	/* Every byte as sent: byte i of a message is (i * 13 + len) mod 251. */
	for (size_t i = 0; i < m->len; i++)
		if (m->data[i] != (uint8_t)((i * 13 + m->len) % 251)) {
			g->len[g->n] = (size_t)-1;
			break;
		}
	g->n++;
}

START_TEST(t_from_liblcm)
{
	private_net();
	const char *url = "udpm://239.255.76.67:7667?ttl=0";
	char err[256];
	cdw_rx_opts o = { .local_only = true, .max_msg = 300000 };
	cdw_rx *rx = cdw_rx_open(url, &o, err, sizeof err), *rx2 = cdw_rx_open(url, &o, err, sizeof err);
	ck_assert_msg(rx && rx2, "%s", err);
	got g = { 0 }, g2 = { 0 };
	ck_assert_int_eq(cdw_rx_subscribe(rx, "CONTACTD_X", on_msg, &g), 0);
	ck_assert_int_eq(cdw_rx_subscribe(rx2, "CONTACTD_X", on_msg, &g2), 0);
	lcm_t *l = lcm_create(url);
	ck_assert_ptr_nonnull(l);
	/* 0 bytes, small, the largest short message (65499 with the channel and
	 * its NUL), one byte more (liblcm's first fragmented size), 200 kB; and
	 * one above the cap, which is dropped. */
	size_t sizes[] = { 0, 1, 100, 65499 - 11, 65499 - 10, 200000, 300001 };
	int ns = (int)(sizeof sizes / sizeof sizes[0]);
	uint8_t *buf = malloc(400000);
	for (int k = 0; k < ns; k++) {
		for (size_t i = 0; i < sizes[k]; i++)
			buf[i] = (uint8_t)((i * 13 + sizes[k]) % 251);
		ck_assert_int_eq(lcm_publish(l, "CONTACTD_X", buf, (unsigned)sizes[k]), 0);
		lcm_publish(l, "OTHER", buf, 10);
		for (int w = 0; w < 50 && (g.n <= k || g2.n <= k) && k < ns - 1; w++) {
			cdw_rx_handle_timeout(rx, 10);
			cdw_rx_handle_timeout(rx2, 10);
		}
	}
	for (int w = 0; w < 20; w++) {
		cdw_rx_handle_timeout(rx, 10);
		cdw_rx_handle_timeout(rx2, 10);
	}
	ck_assert_int_eq(g.n, ns - 1);
	ck_assert_int_eq(g2.n, ns - 1);
	for (int k = 0; k < ns - 1; k++) {
		ck_assert_msg(g.len[k] == sizes[k], "message %d: %zu bytes, expected %zu", k, g.len[k], sizes[k]);
		ck_assert_str_eq(g.channel[k], "CONTACTD_X");
	}
	/* Each of its 5 fragments (300 012 bytes with the channel, 65 487 a fragment). */
	ck_assert_uint_eq(cdw_rx_stats(rx)->drops[CDW_DROP_TOO_BIG], 5);
	ck_assert_uint_ge(cdw_rx_stats(rx)->drops[CDW_DROP_UNSUBSCRIBED], (uint64_t)ns);
	/* Unsubscribed: nothing more is handed on. */
	cdw_rx_unsubscribe(rx, on_msg, &g);
	lcm_publish(l, "CONTACTD_X", buf, 10);
	for (int w = 0; w < 10; w++)
		cdw_rx_handle_timeout(rx, 10);
	ck_assert_int_eq(g.n, ns - 1);
	free(buf);
	lcm_destroy(l);
	cdw_rx_close(rx);
	cdw_rx_close(rx2);
}
END_TEST

static const char *bindir(void)
{
	static char dir[PATH_MAX];
	if (!dir[0]) {
		ssize_t n = readlink("/proc/self/exe", dir, sizeof dir - 1);
		if (n <= 0)
			return "build/bin";
		dir[n] = 0;
		char *s = strrchr(dir, '/');
		if (s)
			*s = 0;
	}
	return dir;
}

/* The Python module and the C one on the same random and crafted sequences. */
/* Messages signed here, for the Python side to verify (and to sign again
 * itself: Ed25519 is deterministic, so the same signed bytes give the same
 * signature). */
static void signed_vectors(const char *dir)
{
	const char *seed = "a0a1a2a3a4a5a6a7a8a9aaabacadaeafb0b1b2b3b4b5b6b7b8b9babbbcbdbebf\n";
	char err[256];
	cdw_signer s;
	ck_assert_msg(cdw_signer_load(write_key(dir, "seed", seed, 0600), &s, err, sizeof err) == 0, "%s", err);
	char path[PATH_MAX];
	snprintf(path, sizeof path, "%s/signed.txt", dir);
	FILE *f = fopen(path, "w");
	static const char *const ch[] = { "CONTACTD_CONTACTS", "CONTACTD_STATUS", "CONTACTD_EVENTS", "CONTACTD_ACK", "X" };
	uint8_t b[3000];
	for (int k = 0; k < 25; k++) {
		size_t n = unsigned_msg(b, (size_t)(k * 97 % 2900));
		int len = cdw_sign(&s, ch[k % 5], b, n, sizeof b);
		ck_assert_int_gt(len, 0);
		fprintf(f, "%s ", ch[k % 5]);
		for (int i = 0; i < len; i++)
			fprintf(f, "%02x", b[i]);
		fputc('\n', f);
	}
	fclose(f);
}

START_TEST(t_python_agrees)
{
	private_net();
	char dir[] = "/tmp/cdw-py-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	signed_vectors(dir);
	char cmd[PATH_MAX * 3];
	snprintf(cmd, sizeof cmd, "%s/../tools/python3 tests/unit/wire/check_wire.py %s/wire-feed %s/signed.txt %s/seed",
		 bindir(), bindir(), dir, dir);
	int rc = system(cmd);
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	system(cmd);
	ck_assert_int_eq(rc, 0);
}
END_TEST


Suite *suite_wire(void)
{
	Suite *s = suite_create("wire");
	TCase *tc = tcase_create("reassembly");
	tcase_add_test(tc, t_url);
	tcase_add_test(tc, t_known_attacks);
	tcase_add_test(tc, t_fragments);
	tcase_add_test(tc, t_unsubscribed);
	suite_add_tcase(s, tc);
	TCase *ts = tcase_create("signatures");
	tcase_add_test(ts, t_sign);
	tcase_add_test(ts, t_fresh);
	suite_add_tcase(s, ts);
	TCase *tn = tcase_create("sockets");
	tcase_add_test(tn, t_from_liblcm);
	tcase_set_timeout(tn, 60);
	suite_add_tcase(s, tn);
	TCase *tx = tcase_create("external");
	tcase_add_test(tx, t_python_agrees);
	tcase_set_timeout(tx, 300);
	suite_add_tcase(s, tx);
	return s;
}
