/* Service manager integration: sd_notify readiness and a watchdog that is fed only
 * while the real-time loop makes progress. Called from a non-real-time thread.
 * Without NOTIFY_SOCKET (not run by systemd) every call is a harmless no-op.
 */
#ifndef CONTACTD_DAEMON_NOTIFY_H
#define CONTACTD_DAEMON_NOTIFY_H

#include <stdint.h>

typedef struct {
	int64_t interval_ns;   /* half of WATCHDOG_USEC; 0 = watchdog not requested */
	int64_t next_ns;       /* next time a ping is due (CLOCK_MONOTONIC) */
	uint64_t last_tick;    /* tick counter at the last ping */
	uint64_t pings;        /* WATCHDOG=1 messages sent */
	uint64_t withheld;     /* pings withheld because the tick counter did not advance */
} cdd_notify;

/* Reads WATCHDOG_USEC/WATCHDOG_PID (sd_watchdog_enabled). now_ns: CLOCK_MONOTONIC.
 * Returns 1 when the watchdog is enabled, 0 when not, negative errno on a bad
 * environment. */
int cdd_notify_init(cdd_notify *n, int64_t now_ns);

/* Sends READY=1 with a STATUS= line. Returns sd_notify's result (> 0 sent, 0 no
 * socket, < 0 error). */
int cdd_notify_ready(const char *status);

/* Sends WATCHDOG=1 when a ping is due and `tick` differs from the tick seen at the
 * previous ping; when the loop has stalled the ping is withheld so the service manager
 * restarts the daemon. Returns 1 when a ping was sent, 0 otherwise. */
int cdd_notify_poll(cdd_notify *n, int64_t now_ns, uint64_t tick);

/* Sends STOPPING=1 with a STATUS= line. */
int cdd_notify_stopping(const char *status);

#endif
