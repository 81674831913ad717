/* The daemon's output signatures: see outsign.h. */
#include "daemon/outsign.h"

#include <errno.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>

static int load(const cdd_config *c, cdw_signer *s, char *err, size_t errlen)
{
	char why[512];
	if (cdw_signer_load(c->lcm.sign_key, s, why, sizeof why)) {
		snprintf(err, errlen, "lcm.sign_key: %s", why);
		return -EINVAL;
	}
	if (!c->lcm.public_key[0])
		return 0;
	cdw_verifier v, mine;
	if (cdw_verifier_load(c->lcm.public_key, &v, why, sizeof why)) {
		snprintf(err, errlen, "lcm.public_key: %s", why);
		return -EINVAL;
	}
	cdw_signer_public(s, &mine);
	if (sodium_memcmp(v.pk, mine.pk, sizeof v.pk)) {
		snprintf(err, errlen, "lcm.public_key: %s is not the public half of lcm.sign_key %s: a supervisor given "
			 "it would stop on every message", c->lcm.public_key, c->lcm.sign_key);
		return -EINVAL;
	}
	return 0;
}

int cdd_outsign_check(const cdd_config *c, char *err, size_t errlen)
{
	if (!c->lcm.sign_key[0])
		return 0;
	cdw_signer s;
	int rc = load(c, &s, err, errlen);
	sodium_memzero(&s, sizeof s);
	return rc;
}

int cdd_outsign_init(cdd_pub *P, bool live, char *err, size_t errlen)
{
	if (sodium_init() < 0) {
		snprintf(err, errlen, "libsodium does not start");
		return -EINVAL;
	}
	P->instance = 0;
	if (live)
		while (!P->instance)
			randombytes_buf(&P->instance, sizeof P->instance);
	P->sign = false;
	if (!P->cfg->lcm.sign_key[0])
		return 0;
	int rc = load(P->cfg, &P->signer, err, errlen);
	if (rc) {
		sodium_memzero(&P->signer, sizeof P->signer);
		return rc;
	}
	P->sign = true;
	return 0;
}
