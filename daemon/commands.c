/* Command channel: see commands.h. */
#include "daemon/commands.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <sodium.h>

typedef enum { TARGET_NONE, TARGET_SENSOR_OR_ALL, TARGET_SEGMENT, TARGET_PRESET_OR_NONE } target_kind;

#define PARAMS_ANY (-1)   /* the validator checks the count */

typedef struct {
	const char *name;
	int kind;                   /* CDD_CMD_* of loop.h */
	target_kind target;
	int nparams;                /* or PARAMS_ANY */
	/* Checks the parameters against the configuration and the model; fills
	 * out (and the values the ack will report). Returns 0 or writes the
	 * refusal into why. Runs in the LCM thread: it may take its time. */
	int (*validate)(cdd_pub *P, const contactd_command_t *m, cdd_command *out, cdd_ack_values *av,
			char *why, size_t len);
} cmd_def;

static int no_params(cdd_pub *P, const contactd_command_t *m, cdd_command *out, cdd_ack_values *av, char *why,
		     size_t len)
{
	(void)P, (void)m, (void)out, (void)av, (void)why, (void)len;
	return 0;
}

static int all_finite(const contactd_command_t *m, char *why, size_t len)
{
	for (int i = 0; i < m->nparams; i++)
		if (!isfinite(m->params[i])) {
			snprintf(why, len, "refused: params must be finite");
			return 0;
		}
	return 1;
}

/* [force_on, force_off, moment_on, moment_off]: on > off >= 0, the on levels
 * within the configured range (itself never above the ceiling, config.h). */
static int thresholds(cdd_pub *P, const contactd_command_t *m, cdd_command *out, cdd_ack_values *av, char *why,
		      size_t len)
{
	const cdd_config *c = P->cfg;
	const double *v = m->params;
	if (!all_finite(m, why, len))
		return -1;
	if (!(v[0] > v[1] && v[1] >= 0) || !(v[2] > v[3] && v[3] >= 0)) {
		snprintf(why, len, "refused: expected params [force_on, force_off, moment_on, moment_off] "
				   "with on > off >= 0 (N, N m)");
		return -1;
	}
	const typeof(c->commands) *k = &c->commands;
	if (v[0] < k->force_on_min || v[0] > k->force_on_max) {
		snprintf(why, len, "refused: force_on %g N outside commands.force_on [%g, %g] N", v[0], k->force_on_min,
			 k->force_on_max);
		return -1;
	}
	if (v[2] < k->moment_on_min || v[2] > k->moment_on_max) {
		snprintf(why, len, "refused: moment_on %g N m outside commands.moment_on [%g, %g] N m", v[2],
			 k->moment_on_min, k->moment_on_max);
		return -1;
	}
	memcpy(out->offset, v, 4 * sizeof(double));
	av->n = 4;
	memcpy(av->v, v, 4 * sizeof(double));
	snprintf(av->text, sizeof av->text, "ok: force %g/%g N, moment %g/%g N m", v[0], v[1], v[2], v[3]);
	return 0;
}

/* set_payload: a preset by name, or [mass, com x, y, z] / the same and
 * [ixx, ixy, ixz, iyy, iyz, izz] on payloads.link; checked and prepared here
 * (cd_payload_prepare), swapped in by the loop at a tick boundary. */
static int set_payload(cdd_pub *P, const contactd_command_t *m, cdd_command *out, cdd_ack_values *av, char *why,
		       size_t len)
{
	const cd_model *model = P->model;
	const char *target = m->target ? m->target : "";
	cd_payload p;
	memset(&p, 0, sizeof p);
	char cw[200];
	if (target[0]) {
		int i = cd_model_payload_find(model, target);
		if (i < 0) {
			snprintf(why, len, "refused: unknown payload preset '%.60s' (payloads.presets)", target);
			return -1;
		}
		if (m->nparams != 0) {
			snprintf(why, len, "refused: set_payload with a preset takes no params, got %d", m->nparams);
			return -1;
		}
		cd_model_payload_preset(model, i, &p);
		out->source = CDD_PAYLOAD_PRESET;
	} else {
		if (m->nparams != 4 && m->nparams != 10) {
			snprintf(why, len, "refused: expected a preset as target, or params [mass kg, com x, y, z m] or "
					   "[mass, com x, y, z, ixx, ixy, ixz, iyy, iyz, izz kg m^2], got %d params",
				 m->nparams);
			return -1;
		}
		if (!all_finite(m, why, len))
			return -1;
		p.link = cd_model_payload_link(model);
		p.mass = m->params[0];
		memcpy(p.com, m->params + 1, 3 * sizeof(double));
		if (m->nparams == 10)
			memcpy(p.inertia, m->params + 4, 6 * sizeof(double));
		snprintf(p.name, sizeof p.name, "commanded");
		out->source = CDD_PAYLOAD_COMMANDED;
	}
	if (cd_payload_prepare(model, &p, &out->payload, cw, sizeof cw) != 0) {
		snprintf(why, len, "refused: %s", cw);
		return -1;
	}
	cdd_payload_ack_values(model, &p, target[0] ? "preset" : "payload", av);
	return 0;
}

static int clear_payload(cdd_pub *P, const contactd_command_t *m, cdd_command *out, cdd_ack_values *av, char *why,
			 size_t len)
{
	(void)m, (void)why, (void)len;
	cd_payload_prepare(P->model, NULL, &out->payload, NULL, 0);
	out->source = CDD_PAYLOAD_NONE;
	cdd_payload_ack_values(P->model, &out->payload.payload, "", av);
	return 0;
}

/* identify_payload: no params (this pose alone) or [1] (with the earlier
 * poses); the model must have a payload link with a 6-axis F/T sensor. */
static int identify_payload(cdd_pub *P, const contactd_command_t *m, cdd_command *out, cdd_ack_values *av,
			    char *why, size_t len)
{
	(void)av;
	int link = cd_model_payload_link(P->model);
	int s = link >= 0 ? cd_model_link_segment(P->model, link) : -1;
	if (s < 0 || cd_model_sensor_kind(P->model, s) != CD_SENSOR_FT6) {
		snprintf(why, len, "refused: the payload link has no 6-axis F/T sensor proximal to it to weigh with");
		return -1;
	}
	if (m->nparams > 1 || (m->nparams == 1 && m->params[0] != 0 && m->params[0] != 1)) {
		snprintf(why, len, "refused: expected no params (this pose alone) or [1] (add this pose to the "
				   "earlier ones)");
		return -1;
	}
	out->offset[0] = m->nparams == 1 ? m->params[0] : 0;
	return 0;
}

static const cmd_def defs[] = {
	{ "tare", CDD_CMD_TARE, TARGET_SENSOR_OR_ALL, 0, no_params },
	{ "reset_observer", CDD_CMD_RESET, TARGET_NONE, 0, no_params },
	{ "set_thresholds", CDD_CMD_THRESHOLDS, TARGET_SEGMENT, 4, thresholds },
	{ "set_payload", CDD_CMD_PAYLOAD, TARGET_PRESET_OR_NONE, PARAMS_ANY, set_payload },
	{ "identify_payload", CDD_CMD_IDENTIFY, TARGET_NONE, PARAMS_ANY, identify_payload },
	{ "clear_payload", CDD_CMD_PAYLOAD, TARGET_NONE, 0, clear_payload },
};

static int64_t clock_ns(clockid_t id)
{
	struct timespec t;
	clock_gettime(id, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

int cdd_commands_init(cdd_commands *C, cdd_pub *P, int64_t start_real_ns, char *err, size_t errlen)
{
	memset(C, 0, sizeof(*C));
	C->P = P;
	C->next_id = 1;
	C->last_reset_ns = INT64_MIN / 2;
	const cdd_config *c = P->cfg;
	if (!c->commands.enabled)
		return 0;
	if (sodium_init() < 0) {
		snprintf(err, errlen, "cannot initialise libsodium");
		return -EIO;
	}
	cdd_key k;
	int rc = cdd_key_load(c->commands.key_file, &k, err, errlen);
	if (rc)
		return rc;
	cdd_auth_init(&C->auth, &k, start_real_ns, c->commands.max_skew_ms, c->commands.rate_hz,
		      c->commands.burst);
	sodium_memzero(&k, sizeof k);
	C->have_key = true;
	return 0;
}

void cdd_commands_init_offline(cdd_commands *C, cdd_pub *P)
{
	memset(C, 0, sizeof(*C));
	C->P = P;
	C->next_id = 1;
	C->last_reset_ns = INT64_MIN / 2;
}

/* A refusal before authentication: answered at a bounded rate. */
static int refuse_unauth(cdd_commands *C, const contactd_command_t *m, int64_t t_ns, int64_t mono_ns,
			 const char *why)
{
	cdd_pub *P = C->P;
	if (mono_ns - C->unauth_window_ns >= 1000000000LL) {
		C->unauth_window_ns = mono_ns;
		C->unauth_acks = 0;
	}
	if (C->unauth_acks >= CDD_UNAUTH_ACKS_PER_S) {
		P->cmd.rejected++;
		return 2;
	}
	C->unauth_acks++;
	cdd_pub_ack(P, t_ns, m->seq, m->client ? m->client : "", m->command ? m->command : "", m->target, false, why);
	return 1;
}

int cdd_commands_handle(cdd_commands *C, const contactd_command_t *m, int64_t t_ns, int64_t mono_ns)
{
	cdd_pub *P = C->P;
	const cdd_config *cfg = P->cfg;
	P->cmd.received++;
	const char *client = m->client ? m->client : "";
	const char *name = m->command ? m->command : "";
	const char *target = m->target ? m->target : "";
	if (!cfg->commands.enabled || !C->have_key)
		return refuse_unauth(C, m, t_ns, mono_ns, "refused: commands are disabled (commands.enabled: false)");
	int a = cdd_auth_check(&C->auth, m, t_ns, mono_ns);
	if (a != CDD_AUTH_OK) {
		if (a == CDD_AUTH_UNSIGNED || a == CDD_AUTH_BAD_MAC || a == CDD_AUTH_BAD_CLIENT) {
			P->cmd.unauthenticated++;
			return refuse_unauth(C, m, t_ns, mono_ns, cdd_auth_reason(a));
		}
		if (a == CDD_AUTH_RATE) {
			P->cmd.rate_limited++;
			cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, cdd_auth_reason(a));
			return 1;
		}
		P->cmd.replayed++;
		/* A copy of what was answered already gets no second answer (2 000
		 * copies, one ack); other replays are answered at a bounded rate,
		 * as unauthenticated datagrams are (no amplification). */
		if (a == CDD_AUTH_DUPLICATE) {
			P->cmd.rejected++;
			return 2;
		}
		return refuse_unauth(C, m, t_ns, mono_ns, cdd_auth_reason(a));
	}
	return cdd_commands_dispatch(C, m, t_ns, mono_ns);
}

int cdd_commands_dispatch(cdd_commands *C, const contactd_command_t *m, int64_t t_ns, int64_t mono_ns)
{
	cdd_pub *P = C->P;
	const cdd_loop *L = P->L;
	const cdd_config *cfg = P->cfg;
	const char *client = m->client ? m->client : "";
	const char *name = m->command ? m->command : "";
	const char *target = m->target ? m->target : "";
	char why[200];
	const cmd_def *d = NULL;
	for (size_t i = 0; i < sizeof defs / sizeof defs[0]; i++)
		if (!strcmp(defs[i].name, name))
			d = &defs[i];
	if (!d) {
		snprintf(why, sizeof why, "refused: unknown command '%.40s' (tare, reset_observer, set_thresholds, "
					  "set_payload, identify_payload, clear_payload)", name);
		cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
		return 1;
	}
	cdd_command c;
	memset(&c, 0, sizeof c);
	c.kind = (int8_t)d->kind;
	c.sensor = -1;
	if (d->target == TARGET_NONE && target[0]) {
		snprintf(why, sizeof why, "refused: %s takes no target", name);
		cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
		return 1;
	}
	if (d->target == TARGET_SENSOR_OR_ALL && target[0]) {
		for (int i = 0; i < L->nsensors; i++)
			if (!strcmp(cd_model_sensor_name(P->model, i), target))
				c.sensor = (int8_t)i;
		if (c.sensor < 0) {
			snprintf(why, sizeof why, "refused: unknown sensor '%.60s'", target);
			cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
			return 1;
		}
	}
	if (d->target == TARGET_SEGMENT) {
		for (int i = 0; i < cd_model_segment_count(P->model); i++)
			if (!strcmp(cd_model_segment_name(P->model, i), target))
				c.sensor = (int8_t)i;
		if (c.sensor < 0) {
			snprintf(why, sizeof why, "refused: unknown segment '%.60s'", target);
			cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
			return 1;
		}
	}
	if (d->nparams != PARAMS_ANY && m->nparams != d->nparams) {
		if (d->kind == CDD_CMD_THRESHOLDS)
			snprintf(why, sizeof why, "refused: expected params [force_on, force_off, moment_on, moment_off] "
						  "with on > off >= 0 (N, N m)");
		else
			snprintf(why, sizeof why, "refused: %s takes %d parameters, got %d", name, d->nparams, m->nparams);
		cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
		return 1;
	}
	cdd_ack_values av;
	memset(&av, 0, sizeof av);
	if (d->validate(P, m, &c, &av, why, sizeof why)) {
		cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
		return 1;
	}
	/* A reset restarts every residual at zero: repeated, it keeps any
	 * contact from ever reaching its threshold. */
	if (d->kind == CDD_CMD_RESET &&
	    (double)(mono_ns - C->last_reset_ns) < cfg->commands.reset_min_interval_ms * 1e6) {
		snprintf(why, sizeof why, "refused: reset_observer at most every %g ms (commands.reset_min_interval_ms)",
			 cfg->commands.reset_min_interval_ms);
		cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, why);
		return 1;
	}
	c.seq = C->next_id;
	if (cdd_pub_remember(P, c.seq, m->seq, client, name, target, &av) != 0 ||
	    cdd_ring_push(&((cdd_loop *)L)->cmd, &c) != 0) {
		cdd_pub_ack(P, t_ns, m->seq, client, name, target, false, "refused: command queue full");
		return 1;
	}
	C->next_id++;
	if (d->kind == CDD_CMD_RESET)
		C->last_reset_ns = mono_ns;
	return 0;
}

static void on_command(const cdw_msg *raw, const contactd_command_t *msg, void *user)
{
	(void)raw;
	cdd_commands_handle(user, msg, clock_ns(CLOCK_REALTIME), clock_ns(CLOCK_MONOTONIC));
}

int cdd_commands_subscribe(cdd_commands *C, char *err, size_t errlen)
{
	const cdd_config *cfg = C->P->cfg;
	if (!cfg->commands.enabled)
		return 0;
	/* Commands are small: a larger message on the group is not stored. */
	cdw_rx_opts o = { .local_only = !cfg->lcm.network, .max_msg = 65536 };
	if (!(C->rx = cdw_rx_open(cfg->lcm.url, &o, err, errlen)))
		return -EIO;
	if (!(C->sub = contactd_command_t_subscribe_checked(C->rx, cfg->lcm.ch_command, on_command, C))) {
		snprintf(err, errlen, "cannot subscribe to %s", cfg->lcm.ch_command);
		cdw_rx_close(C->rx);
		C->rx = NULL;
		return -EIO;
	}
	return 0;
}

int cdd_commands_fd(const cdd_commands *C)
{
	return C->rx ? cdw_rx_fd(C->rx) : -1;
}

void cdd_commands_receive(cdd_commands *C)
{
	if (!C->rx)
		return;
	cdw_rx_handle(C->rx);
	C->P->cmd.malformed = (uint64_t)C->sub->bad + cdw_stats_bad(cdw_rx_stats(C->rx));
}

void cdd_commands_unsubscribe(cdd_commands *C)
{
	if (C->sub)
		contactd_command_t_unsubscribe_checked(C->rx, C->sub);
	C->sub = NULL;
	cdw_rx_close(C->rx);
	C->rx = NULL;
	sodium_memzero(&C->auth.key, sizeof C->auth.key);
}
