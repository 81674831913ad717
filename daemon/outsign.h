/* The daemon's output signatures (wire/sign.h, docs/safety.md "Outputs").
 *
 * With lcm.sign_key, every contacts_t, status_t, event_t and ack_t leaves
 * signed (publish.c signs at the hand-off to LCM); without it they leave
 * unsigned and the start says so, since a supervisor that checks will stop.
 * lcm.public_key, when given, must be the key's public half (what the
 * supervisors are given): a mismatch refuses the start. contacts_t.instance
 * is random per live start and 0 offline (replays stay deterministic).
 */
#ifndef CONTACTD_DAEMON_OUTSIGN_H
#define CONTACTD_DAEMON_OUTSIGN_H

#include <stdbool.h>
#include <stddef.h>

#include "daemon/publish.h"

/* Loads the key into P (after cdd_pub_init). Returns 0, or a negative errno
 * with "lcm.sign_key: ..." in err. */
int cdd_outsign_init(cdd_pub *P, bool live, char *err, size_t errlen);

/* The same checks without a publisher (contactd --check). */
int cdd_outsign_check(const cdd_config *c, char *err, size_t errlen);

#endif
