/* sd_notify readiness and progress-gated watchdog: see notify.h. */
#include "daemon/notify.h"

#include <stdio.h>
#include <string.h>
#include <systemd/sd-daemon.h>

int cdd_notify_init(cdd_notify *n, int64_t now_ns)
{
	memset(n, 0, sizeof(*n));
	uint64_t usec = 0;
	int r = sd_watchdog_enabled(0, &usec);
	if (r <= 0)
		return r;
	n->interval_ns = (int64_t)(usec * 1000 / 2);
	n->next_ns = now_ns + n->interval_ns;
	n->last_tick = UINT64_MAX;
	return 1;
}

int cdd_notify_ready(const char *status)
{
	char buf[256];
	snprintf(buf, sizeof buf, "READY=1\nSTATUS=%s", status ? status : "running");
	return sd_notify(0, buf);
}

int cdd_notify_poll(cdd_notify *n, int64_t now_ns, uint64_t tick)
{
	if (n->interval_ns <= 0 || now_ns < n->next_ns)
		return 0;
	n->next_ns = now_ns + n->interval_ns;
	if (tick == n->last_tick) {
		n->withheld++;
		return 0;
	}
	n->last_tick = tick;
	if (sd_notify(0, "WATCHDOG=1") > 0) {
		n->pings++;
		return 1;
	}
	return 0;
}

int cdd_notify_stopping(const char *status)
{
	char buf[256];
	snprintf(buf, sizeof buf, "STOPPING=1\nSTATUS=%s", status ? status : "stopping");
	return sd_notify(0, buf);
}
