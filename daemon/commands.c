/* Command channel: see commands.h. */
#include "daemon/commands.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "lcmtypes/contactd_command_t.h"

void cdd_commands_init(cdd_commands *C, cdd_pub *P)
{
	memset(C, 0, sizeof(*C));
	C->P = P;
}

int cdd_commands_handle(cdd_commands *C, const contactd_command_t *m, int64_t t_ns)
{
	cdd_pub *P = C->P;
	const cdd_loop *L = P->L;
	P->commands_received++;
	const char *client = m->client ? m->client : "";
	const char *name = m->command ? m->command : "";
	if (!P->cfg->commands.enabled) {
		cdd_pub_ack(P, t_ns, m->seq, client, name, false,
			    "refused: commands are disabled (commands.enabled: false)");
		return 1;
	}
	if (m->seq < 0) {
		cdd_pub_ack(P, t_ns, m->seq, client, name, false, "refused: seq must be >= 0");
		return 1;
	}
	cdd_command c;
	memset(&c, 0, sizeof c);
	c.seq = m->seq;
	c.sensor = -1;
	if (!strcmp(name, "reset_observer")) {
		if (m->target && m->target[0]) {
			cdd_pub_ack(P, t_ns, m->seq, client, name, false,
				    "refused: reset_observer takes no target");
			return 1;
		}
		c.kind = CDD_CMD_RESET;
	} else if (!strcmp(name, "tare")) {
		c.kind = CDD_CMD_TARE;
		if (m->target && m->target[0]) {
			int s = -1;
			for (int i = 0; i < L->nsensors; i++)
				if (!strcmp(cd_model_sensor_name(P->model, i), m->target))
					s = i;
			if (s < 0) {
				char why[160];
				snprintf(why, sizeof why, "refused: unknown sensor '%.60s'", m->target);
				cdd_pub_ack(P, t_ns, m->seq, client, name, false, why);
				return 1;
			}
			c.sensor = (int8_t)s;
		}
	} else if (!strcmp(name, "set_thresholds")) {
		c.kind = CDD_CMD_THRESHOLDS;
		int s = -1;
		for (int i = 0; m->target && i < cd_model_segment_count(P->model); i++)
			if (!strcmp(cd_model_segment_name(P->model, i), m->target))
				s = i;
		if (s < 0) {
			char why[160];
			snprintf(why, sizeof why, "refused: unknown segment '%.60s'", m->target ? m->target : "");
			cdd_pub_ack(P, t_ns, m->seq, client, name, false, why);
			return 1;
		}
		const double *v = m->params;
		if (m->nparams != 4 || !isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]) ||
		    !isfinite(v[3]) || !(v[0] > v[1] && v[1] >= 0) || !(v[2] > v[3] && v[3] >= 0)) {
			cdd_pub_ack(P, t_ns, m->seq, client, name, false,
				    "refused: expected params [force_on, force_off, moment_on, moment_off] "
				    "with on > off >= 0 (N, N m)");
			return 1;
		}
		c.sensor = (int8_t)s;
		memcpy(c.offset, v, 4 * sizeof(double));
	} else {
		char why[160];
		snprintf(why, sizeof why, "refused: unknown command '%.40s' (tare, reset_observer, set_thresholds)", name);
		cdd_pub_ack(P, t_ns, m->seq, client, name, false, why);
		return 1;
	}
	cdd_pub_remember(m->seq, client, name);
	if (cdd_ring_push(&((cdd_loop *)L)->cmd, &c) != 0) {
		cdd_pub_ack(P, t_ns, m->seq, client, name, false, "refused: command queue full");
		return 1;
	}
	return 0;
}

static void on_command(const lcm_recv_buf_t *rbuf, const char *channel,
		       const contactd_command_t *msg, void *user)
{
	(void)rbuf;
	(void)channel;
	struct timespec t;
	clock_gettime(CLOCK_REALTIME, &t);
	cdd_commands_handle(user, msg, (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec);
}

int cdd_commands_subscribe(cdd_commands *C, lcm_t *lcm)
{
	C->sub = contactd_command_t_subscribe(lcm, C->P->cfg->lcm.ch_command, on_command, C);
	return C->sub ? 0 : -EIO;
}

void cdd_commands_unsubscribe(cdd_commands *C, lcm_t *lcm)
{
	if (C->sub)
		contactd_command_t_unsubscribe(lcm, C->sub);
	C->sub = NULL;
}
