/* The command channel (LCM thread). Off unless commands.enabled: then the
 * channel is not even subscribed (a datagram nobody decodes cannot hurt).
 *
 * Every command_t on the channel goes through the same steps, each with its
 * own refusal (an ack with success false and the reason) and its own count in
 * status_t:
 *   1. checked decoding (lcm_types/lcm_check.h): a malformed datagram is
 *      counted (cdd_cmd_stats.malformed) and not answered;
 *   2. authentication (cmdauth.h): mac, time window, per-client sequence,
 *      rate limit;
 *   3. the command table below: the name, its target (none, a sensor or all,
 *      a segment), its parameters and their bounds from the configuration;
 *   4. per-command rules that need no loop state (reset_observer at most every
 *      commands.reset_min_interval_ms);
 *   5. the loop (daemon/loop.c, apply_commands): rules that need its state
 *      (not while moving or in contact, not outside RUNNING, ...) and the
 *      action; its result comes back as an event and is acked then.
 * Every command that reaches step 2 gets exactly one ack with its seq and
 * client; unauthenticated ones beyond CDD_UNAUTH_ACKS_PER_S per second are
 * counted without an answer (no amplification of a flood).
 *
 * Adding a command: a row in `defs` (commands.c) with its target kind,
 * parameter count and a validator that fills the cdd_command for the loop
 * (and the values its ack will report), a kind in loop.h and its case in
 * apply_commands, a line in command_t.lcm and docs/lcm.md. The layers above
 * stay as they are.
 */
#ifndef CONTACTD_DAEMON_COMMANDS_H
#define CONTACTD_DAEMON_COMMANDS_H

#include "daemon/cmdauth.h"
#include "daemon/publish.h"
#include "lcmtypes/contactd_checked.h"

#define CDD_UNAUTH_ACKS_PER_S 10

typedef struct {
	cdd_pub *P;
	cdd_auth auth;
	bool have_key;
	cdw_rx *rx;                 /* the command channel's own receiver (wire/wire.h) */
	contactd_command_t_checked_sub *sub;
	int64_t next_id;            /* the loop's id for the next command */
	int64_t last_reset_ns;      /* CLOCK_MONOTONIC of the last accepted reset */
	int64_t unauth_window_ns;   /* rate of unauthenticated acks */
	int unauth_acks;
} cdd_commands;

/* Prepares the channel. With commands.enabled it loads commands.key_file
 * (cmdauth.h: refused when others may read it); start_real_ns is the daemon's
 * start (CLOCK_REALTIME). Returns 0, or a negative errno with err set. */
int cdd_commands_init(cdd_commands *C, cdd_pub *P, int64_t start_real_ns, char *err, size_t errlen);

/* Steps 2-4 for one decoded command; t_ns: CLOCK_REALTIME (freshness, acks),
 * mono_ns: CLOCK_MONOTONIC (rates). Returns 0 when handed to the loop, 1 when
 * answered here (refused), 2 when refused without an answer. */
int cdd_commands_handle(cdd_commands *C, const contactd_command_t *cmd, int64_t t_ns, int64_t mono_ns);

/* Steps 3-4 alone: for commands whose sender is already trusted (the
 * operator's own schedule in --replay, daemon/schedule.h). Same returns. */
int cdd_commands_dispatch(cdd_commands *C, const contactd_command_t *cmd, int64_t t_ns, int64_t mono_ns);

/* The channel for offline use: no key, no subscription; only
 * cdd_commands_dispatch is used on it. */
void cdd_commands_init_offline(cdd_commands *C, cdd_pub *P);

/* When commands are enabled (else does nothing): opens a receiver on the
 * group (wire/wire.h; loopback only unless lcm.network) and subscribes to
 * cfg->lcm.ch_command. Returns 0, or a negative errno with err set. */
int cdd_commands_subscribe(cdd_commands *C, char *err, size_t errlen);
void cdd_commands_unsubscribe(cdd_commands *C);

/* The receiver's socket for poll(), -1 without one. */
int cdd_commands_fd(const cdd_commands *C);

/* Takes what has arrived (a bounded batch) and brings the malformed counts
 * into the stats: datagrams on the group that are not valid LCM, and
 * messages on the command channel that are not one valid command_t. */
void cdd_commands_receive(cdd_commands *C);

#endif
