/* make bench: the cost of signed outputs (wire/sign.h), per message, in CPU
 * time of the calling thread (the machine is shared: wall time would count
 * the neighbours). For each kind the daemon signs, a message of its size as
 * the reference rig sends it: encode alone, sign (BLAKE2b of the message and
 * Ed25519), verify. Then what that means at the rates of the reference rig:
 * contacts_t every tick (8 kHz) while a contact lasts, 200 Hz otherwise.
 *
 *   bench_sign [DIR]    figures on stdout, DIR/sign.json */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sodium.h>

#include "wire/sign.h"

static double cpu_ns(void)
{
	struct timespec t;
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
	return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

#define BATCHES 41
#define PER 200

typedef struct {
	const char *name;
	size_t len;        /* encoded, nsig = 0 */
	double sign_ns, verify_ns, copy_ns;
} kind;

/* Median over batches of the per-call CPU time. */
static void measure(kind *k, const cdw_signer *s, const cdw_verifier *v)
{
	static uint8_t msg[8192], work[8192 + 64], out[8192 + 64];
	for (size_t i = 0; i < k->len - 2; i++)
		msg[i] = (uint8_t)(i * 13);
	msg[k->len - 2] = msg[k->len - 1] = 0;
	double sg[BATCHES], vf[BATCHES], cp[BATCHES];
	int signed_len = 0;
	volatile int sink = 0;
	for (int b = 0; b < BATCHES; b++) {
		double t0 = cpu_ns();
		for (int i = 0; i < PER; i++) {
			memcpy(work, msg, k->len);   /* the encode buffer is rewritten each time */
			work[0] ^= (uint8_t)i;
			sink += work[1];
		}
		double t1 = cpu_ns();
		for (int i = 0; i < PER; i++) {
			memcpy(work, msg, k->len);
			work[0] ^= (uint8_t)i;
			signed_len = cdw_sign(s, "CONTACTD_CONTACTS", work, k->len, sizeof work);
		}
		double t2 = cpu_ns();
		memcpy(out, work, (size_t)signed_len);
		for (int i = 0; i < PER; i++)
			sink += cdw_verify(v, "CONTACTD_CONTACTS", out, (size_t)signed_len) == CDW_SIG_OK;
		double t3 = cpu_ns();
		cp[b] = (t1 - t0) / PER;
		sg[b] = (t2 - t1) / PER - cp[b];
		vf[b] = (t3 - t2) / PER;
	}
	if (sink < 0)
		puts("");
	qsort(sg, BATCHES, sizeof sg[0], cmp);
	qsort(vf, BATCHES, sizeof vf[0], cmp);
	qsort(cp, BATCHES, sizeof cp[0], cmp);
	k->sign_ns = sg[BATCHES / 2];
	k->verify_ns = vf[BATCHES / 2];
	k->copy_ns = cp[BATCHES / 2];
}

int main(int argc, char **argv)
{
	const char *dir = argc > 1 ? argv[1] : "build/bench";
	if (sodium_init() < 0) {
		fprintf(stderr, "bench_sign: libsodium does not start\n");
		return 1;
	}
	unsigned char seed[32];
	randombytes_buf(seed, sizeof seed);
	cdw_signer s;
	crypto_sign_seed_keypair(s.pk, s.sk, seed);
	cdw_verifier v;
	cdw_signer_public(&s, &v);
	/* Sizes of the reference rig's messages (encoded, before the signature). */
	kind kinds[] = {
		{ "contacts_t, no contact", 120, 0, 0, 0 },
		{ "contacts_t, three contacts", 1000, 0, 0, 0 },
		{ "status_t", 3000, 0, 0, 0 },
		{ "event_t", 220, 0, 0, 0 },
		{ "ack_t", 160, 0, 0, 0 },
	};
	int n = (int)(sizeof kinds / sizeof kinds[0]);
	printf("signed outputs (Ed25519, libsodium %s), CPU time per message, median of %d batches of %d:\n",
	       sodium_version_string(), BATCHES, PER);
	for (int i = 0; i < n; i++) {
		measure(&kinds[i], &s, &v);
		printf("  %-28s %5zu B: sign %6.1f us, verify %6.1f us\n", kinds[i].name, kinds[i].len,
		       kinds[i].sign_ns / 1e3, kinds[i].verify_ns / 1e3);
	}
	double c3s = kinds[1].sign_ns, c3v = kinds[1].verify_ns, c0s = kinds[0].sign_ns;
	/* The daemon's signing at the reference rig's rates: 200 Hz contacts + 10
	 * Hz status at rest; 8 kHz contacts in contact. A supervisor verifies the
	 * contacts it decides on. */
	double rest = 200 * c0s + 10 * kinds[2].sign_ns, contact = 8000 * c3s + 10 * kinds[2].sign_ns;
	printf("  daemon's LCM thread: %.2f %% of a core at rest, %.1f %% during a contact (contacts_t at 8 kHz)\n",
	       rest / 1e7, contact / 1e7);
	printf("  a supervisor verifying every contacts_t: %.1f %% of a core during a contact\n", 8000 * c3v / 1e7);
	printf("  residual_t is not signed: at 8 kHz it would cost the daemon another %.1f %% of a core\n",
	       8000 * kinds[1].sign_ns / 1e7);
	char path[4096];
	snprintf(path, sizeof path, "%s/sign.json", dir);
	FILE *f = fopen(path, "w");
	if (!f) {
		fprintf(stderr, "bench_sign: %s: cannot write\n", path);
		return 1;
	}
	fprintf(f, "{\"bench\":\"sign\",\"libsodium\":\"%s\",\"kinds\":[", sodium_version_string());
	for (int i = 0; i < n; i++)
		fprintf(f, "%s{\"name\":\"%s\",\"bytes\":%zu,\"sign_us\":%.3f,\"verify_us\":%.3f}", i ? "," : "",
			kinds[i].name, kinds[i].len, kinds[i].sign_ns / 1e3, kinds[i].verify_ns / 1e3);
	fprintf(f, "],\"daemon_core_pct_rest\":%.3f,\"daemon_core_pct_contact\":%.3f,"
		   "\"supervisor_core_pct_contact\":%.3f}\n", rest / 1e7, contact / 1e7, 8000 * c3v / 1e7);
	fclose(f);
	return 0;
}
