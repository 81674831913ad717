/* The command channel (LCM thread): validates each contactd_command_t and either
 * answers it at once (refusals) or hands it to the loop, which answers through its
 * records. Every command gets exactly one ack_t with the same seq and client.
 */
#ifndef CONTACTD_DAEMON_COMMANDS_H
#define CONTACTD_DAEMON_COMMANDS_H

#include <lcm/lcm.h>
#include "daemon/publish.h"
#include "lcmtypes/contactd_command_t.h"

typedef struct {
	cdd_pub *P;
	contactd_command_t_subscription_t *sub;
} cdd_commands;

void cdd_commands_init(cdd_commands *C, cdd_pub *P);

/* Validates and dispatches one command; t_ns is the time used for immediate acks.
 * Returns 0 when handed to the loop, 1 when answered here (refused). */
int cdd_commands_handle(cdd_commands *C, const contactd_command_t *cmd, int64_t t_ns);

/* Subscribes to cfg->lcm.ch_command. Returns 0 or -EIO. */
int cdd_commands_subscribe(cdd_commands *C, lcm_t *lcm);
void cdd_commands_unsubscribe(cdd_commands *C, lcm_t *lcm);

#endif
