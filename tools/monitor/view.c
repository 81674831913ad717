/* Rendering of contactd-monitor's view (see view.h). */
#include "tools/monitor/view.h"

#include <math.h>
#include <string.h>

void cdt_view_init(cdt_view *v)
{
	memset(v, 0, sizeof *v);
}

void cdt_view_free(cdt_view *v)
{
	if (v->status)
		contactd_status_t_destroy(v->status);
	if (v->residual)
		contactd_residual_t_destroy(v->residual);
	if (v->contacts)
		contactd_contacts_t_destroy(v->contacts);
	v->status = NULL;
	v->residual = NULL;
	v->contacts = NULL;
}

void cdt_view_put_status(cdt_view *v, const contactd_status_t *msg, double now)
{
	if (v->status)
		contactd_status_t_destroy(v->status);
	v->status = contactd_status_t_copy(msg);
	v->n_status++;
	v->t_status = now;
}

void cdt_view_put_residual(cdt_view *v, const contactd_residual_t *msg, double now)
{
	if (v->residual)
		contactd_residual_t_destroy(v->residual);
	v->residual = contactd_residual_t_copy(msg);
	v->n_residual++;
	v->t_residual = now;
}

void cdt_view_put_contacts(cdt_view *v, const contactd_contacts_t *msg, double now)
{
	if (v->contacts)
		contactd_contacts_t_destroy(v->contacts);
	v->contacts = contactd_contacts_t_copy(msg);
	v->n_contacts++;
	v->t_contacts = now;
}

void cdt_view_tick_rate(cdt_view *v, double now)
{
	if (v->rate_mark_t > 0 && now > v->rate_mark_t)
		v->residual_rate = (double)(v->n_residual - v->rate_mark_n) / (now - v->rate_mark_t);
	v->rate_mark_n = v->n_residual;
	v->rate_mark_t = now;
}

const char *cdt_state_name(int state)
{
	static char other[16];
	switch (state) {
	case CONTACTD_STATUS_T_STATE_INIT: return "INIT";
	case CONTACTD_STATUS_T_STATE_RUNNING: return "RUNNING";
	case CONTACTD_STATUS_T_STATE_DEGRADED: return "DEGRADED";
	case CONTACTD_STATUS_T_STATE_FAULT: return "FAULT";
	case CONTACTD_STATUS_T_STATE_STOPPED: return "STOPPED";
	}
	snprintf(other, sizeof other, "STATE_%d", state);
	return other;
}

const char *cdt_flag_names(int32_t flags, char *buf, size_t len)
{
	static const struct { int32_t bit; const char *name; } f[] = {
		{ CONTACTD_CONTACT_T_FLAG_LOCALIZED, "localized" },
		{ CONTACTD_CONTACT_T_FLAG_NOT_PURE_FORCE, "not_pure_force" },
		{ CONTACTD_CONTACT_T_FLAG_LINE_MISSES, "line_misses" },
		{ CONTACTD_CONTACT_T_FLAG_LINK_MISMATCH, "link_mismatch" },
		{ CONTACTD_CONTACT_T_FLAG_NEW, "new" },
		{ CONTACTD_CONTACT_T_FLAG_NO_FORCE, "no_force" },
		{ CONTACTD_CONTACT_T_FLAG_GRAZING, "grazing" },
		{ CONTACTD_CONTACT_T_FLAG_NO_GEOMETRY, "no_geometry" },
		{ CONTACTD_CONTACT_T_FLAG_PARTIAL_WRENCH, "partial_wrench" },
		{ CONTACTD_CONTACT_T_FLAG_JOINT_CHECKED, "joint_checked" },
		{ CONTACTD_CONTACT_T_FLAG_SETTLING, "settling" },
		{ CONTACTD_CONTACT_T_FLAG_ATTRIBUTED, "attributed" },
	};
	size_t used = 0;
	int32_t known = 0;
	buf[0] = 0;
	for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
		known |= f[i].bit;
		if (!(flags & f[i].bit))
			continue;
		int n = snprintf(buf + used, len - used, "%s%s", used ? "," : "", f[i].name);
		if (n < 0 || (size_t)n >= len - used)
			return buf;
		used += (size_t)n;
	}
	/* bits contact_t does not define are shown, not hidden */
	for (int b = 0; b < 31; b++) {
		if (!(flags & ~known & (1 << b)))
			continue;
		int n = snprintf(buf + used, len - used, "%sbit%d", used ? "," : "", b);
		if (n < 0 || (size_t)n >= len - used)
			return buf;
		used += (size_t)n;
	}
	return buf;
}

static double norm3(const double *x)
{
	return sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
}

static void age(FILE *out, const char *what, int64_t n, double t, double now)
{
	if (n)
		fprintf(out, "%s %.1f s ago", what, now - t);
	else
		fprintf(out, "%s never", what);
}

void cdt_view_text(FILE *out, const cdt_view *v, double now)
{
	fprintf(out, "== contactd-monitor  %s  [", v->url[0] ? v->url : "(LCM default URL)");
	age(out, "status", v->n_status, v->t_status, now);
	fputs(", ", out);
	age(out, "residual", v->n_residual, v->t_residual, now);
	fprintf(out, " (%.0f/s)", v->residual_rate);
	fputs(", ", out);
	age(out, "contacts", v->n_contacts, v->t_contacts, now);
	fputs("]\n", out);

	const contactd_status_t *s = v->status;
	if (!s) {
		fprintf(out, "no status yet on %s (is contactd running on this URL?)\n", v->ch_status);
	} else {
		fprintf(out, "state %-8s tick %lld  rate %.0f Hz  realtime %s  memory locked %s\n",
			s->state_name && s->state_name[0] ? s->state_name : cdt_state_name(s->state),
			(long long)s->tick, s->rate_hz, s->realtime ? "yes" : "NO",
			s->memory_locked ? "yes" : "NO");
		fprintf(out, "  last transition at tick %lld (%lld in all): %s\n",
			(long long)s->transition_tick, (long long)s->transitions,
			s->cause && s->cause[0] ? s->cause : "-");
		fprintf(out, "loop  wake p50/p99/p99.9/max %.1f/%.1f/%.1f/%.1f us  compute p50/p99/max %.1f/%.1f/%.1f us\n",
			s->wake_p50_ns / 1e3, s->wake_p99_ns / 1e3, s->wake_p999_ns / 1e3,
			s->wake_max_ns / 1e3, s->compute_p50_ns / 1e3, s->compute_p99_ns / 1e3,
			s->compute_max_ns / 1e3);
		fprintf(out, "      overruns %lld  ring drops %lld  publish errors %lld  observer resets %lld  stale joints %d  commands %lld (%lld rejected)\n",
			(long long)s->overruns, (long long)s->ring_drops, (long long)s->publish_errors,
			(long long)s->observer_resets, s->joints_stale,
			(long long)s->commands_received, (long long)s->commands_rejected);
		/* Command activity: who changed what, who was turned away. */
		fprintf(out, "commands %s  received %lld  refused %lld (unauthenticated %lld, replayed/stale %lld, rate-limited %lld)  malformed %lld\n",
			s->commands_enabled ? "on" : "off", (long long)s->commands_received,
			(long long)s->commands_rejected, (long long)s->commands_unauthenticated,
			(long long)s->commands_replayed, (long long)s->commands_rate_limited,
			(long long)s->commands_malformed);
		if (s->last_accepted && s->last_accepted[0])
			fprintf(out, "      last accepted: %s\n", s->last_accepted);
		if (s->last_refused && s->last_refused[0])
			fprintf(out, "      last refused:  %s\n", s->last_refused);
		/* The payload in the model: a grasp the cell controller forgot to
		 * report shows here as "none" next to a contact on the tool. */
		if (s->payload_mass > 0)
			fprintf(out, "payload %s (%s) on %s: %.3f kg, com [%.3f %.3f %.3f] m, changes %lld (last at tick %lld)\n",
				s->payload_name && s->payload_name[0] ? s->payload_name : "-",
				s->payload_source ? s->payload_source : "?", s->payload_link ? s->payload_link : "?",
				s->payload_mass, s->payload_com[0], s->payload_com[1], s->payload_com[2],
				(long long)s->payload_changes, (long long)s->payload_tick);
		else
			fprintf(out, "payload none, changes %lld%s\n", (long long)s->payload_changes,
				s->payload_changes ? "" : " (none since start)");
		if (s->nsegments > 0) {
			fputs("thresholds", out);
			for (int i = 0; i < s->nsegments; i++)
				fprintf(out, "  %s %.1f/%.1f N %.2f/%.2f Nm", s->segment_names[i], s->force_on[i],
					s->force_off[i], s->moment_on[i], s->moment_off[i]);
			fputc('\n', out);
		}
		for (int i = 0; i < s->nsensors; i++)
			if (s->sensor_problem[i] && s->sensor_problem[i][0])
				fprintf(out, "      sensor %s: %s\n", s->sensor_names[i], s->sensor_problem[i]);
		for (int i = 0; i < s->njoints; i++)
			if (s->joint_problem[i] && s->joint_problem[i][0])
				fprintf(out, "      joint %s: %s\n", s->joint_names[i], s->joint_problem[i]);
		fprintf(out, "buses %-10s %-8s %12s %8s %8s %8s %7s\n", "name", "state", "frames", "drops",
			"errors", "bad", "load");
		for (int i = 0; i < s->nbuses; i++)
			fprintf(out, "      %-10s %-8s %12lld %8lld %8lld %8lld %6.1f%%\n", s->bus_names[i],
				s->bus_state[i], (long long)s->bus_frames[i], (long long)s->bus_drops[i],
				(long long)s->bus_errors[i], (long long)s->bus_bad_frames[i],
				s->bus_load_pct[i]);
	}

	const contactd_residual_t *r = v->residual;
	if (!r) {
		fprintf(out, "no residuals yet on %s\n", v->ch_residual);
	} else {
		fprintf(out, "residual wrenches at tick %lld, base frame (N, Nm)\n", (long long)r->tick);
		fprintf(out, "      %-10s %8s %8s %8s %8s %8s %8s %7s %s\n", "sensor", "fx", "fy", "fz",
			"mx", "my", "mz", "|f|", "age");
		for (int i = 0; i < r->nsensors; i++) {
			const double *w = r->residual_base[i];
			fprintf(out, "      %-10s %8.2f %8.2f %8.2f %8.3f %8.3f %8.3f %7.2f %lld us%s\n",
				r->sensor_names[i], w[0], w[1], w[2], w[3], w[4], w[5], norm3(w),
				(long long)r->sensor_age_us[i], r->sensor_valid[i] ? "" : "  STALE");
		}
		fputs("joint residuals (Nm)", out);
		for (int i = 0; i < r->njoints; i++)
			fprintf(out, " %s%.2f", r->joint_valid[i] ? "" : "!", r->joint_residual[i]);
		fputc('\n', out);
	}

	const contactd_contacts_t *c = v->contacts;
	if (!c || c->ncontacts == 0) {
		fputs("contacts: none\n", out);
	} else {
		fprintf(out, "contacts: %d active at tick %lld\n", c->ncontacts, (long long)c->tick);
		fprintf(out, "      %-10s %-16s %26s %8s %24s  %s\n", "segment", "link", "point (base, mm)",
			"|f| N", "force (base, N)", "since tick / flags");
		for (int i = 0; i < c->ncontacts; i++) {
			const contactd_contact_t *k = &c->contacts[i];
			char flags[256], pt[64];
			if (k->flags & CONTACTD_CONTACT_T_FLAG_LOCALIZED)
				snprintf(pt, sizeof pt, "%8.1f %8.1f %8.1f", k->point_base[0] * 1e3,
					 k->point_base[1] * 1e3, k->point_base[2] * 1e3);
			else
				snprintf(pt, sizeof pt, "%26s", "(not localized)");
			fprintf(out, "      %-10s %-16s %26s %8.2f %8.2f%8.2f%8.2f  %lld %s\n", k->segment,
				k->link && k->link[0] ? k->link : "-", pt, norm3(k->force_base),
				k->force_base[0], k->force_base[1], k->force_base[2],
				(long long)k->onset_tick, cdt_flag_names(k->flags, flags, sizeof flags));
		}
	}
	if (c && c->nsuppressed > 0) {
		fputs("suppressed segments (stale sensor):", out);
		for (int i = 0; i < c->nsuppressed; i++)
			fprintf(out, " %s", c->suppressed[i]);
		fputc('\n', out);
	}
}

/* ---- JSON ---- */

void cdt_json_string(FILE *out, const char *s)
{
	fputc('"', out);
	for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
		switch (*p) {
		case '"': fputs("\\\"", out); break;
		case '\\': fputs("\\\\", out); break;
		case '\n': fputs("\\n", out); break;
		case '\r': fputs("\\r", out); break;
		case '\t': fputs("\\t", out); break;
		default:
			if (*p < 0x20)
				fprintf(out, "\\u%04x", *p);
			else
				fputc(*p, out);
		}
	}
	fputc('"', out);
}

static void jnum(FILE *out, double x)
{
	if (isfinite(x))
		fprintf(out, "%.17g", x);
	else
		fputs("null", out);
}

static void jkey(FILE *out, int *first, const char *k)
{
	if (!*first)
		fputc(',', out);
	*first = 0;
	cdt_json_string(out, k);
	fputc(':', out);
}

static void jd(FILE *out, int *first, const char *k, double x)
{
	jkey(out, first, k);
	jnum(out, x);
}

static void ji(FILE *out, int *first, const char *k, long long x)
{
	jkey(out, first, k);
	fprintf(out, "%lld", x);
}

static void jb(FILE *out, int *first, const char *k, int x)
{
	jkey(out, first, k);
	fputs(x ? "true" : "false", out);
}

static void js(FILE *out, int *first, const char *k, const char *s)
{
	jkey(out, first, k);
	cdt_json_string(out, s);
}

static void jdarr(FILE *out, int *first, const char *k, const double *x, int n)
{
	jkey(out, first, k);
	fputc('[', out);
	for (int i = 0; i < n; i++) {
		if (i)
			fputc(',', out);
		jnum(out, x[i]);
	}
	fputc(']', out);
}

static void jiarr(FILE *out, int *first, const char *k, const int64_t *x, int n)
{
	jkey(out, first, k);
	fputc('[', out);
	for (int i = 0; i < n; i++)
		fprintf(out, "%s%lld", i ? "," : "", (long long)x[i]);
	fputc(']', out);
}

static void jbarr(FILE *out, int *first, const char *k, const int8_t *x, int n)
{
	jkey(out, first, k);
	fputc('[', out);
	for (int i = 0; i < n; i++)
		fprintf(out, "%s%s", i ? "," : "", x[i] ? "true" : "false");
	fputc(']', out);
}

/* Bytes (a signature) as one lowercase hex string. */
static void jhex(FILE *out, int *first, const char *k, const uint8_t *x, int n)
{
	jkey(out, first, k);
	fputc('"', out);
	for (int i = 0; i < n; i++)
		fprintf(out, "%02x", x[i]);
	fputc('"', out);
}

static void jsarr(FILE *out, int *first, const char *k, char *const *x, int n)
{
	jkey(out, first, k);
	fputc('[', out);
	for (int i = 0; i < n; i++) {
		if (i)
			fputc(',', out);
		cdt_json_string(out, x[i]);
	}
	fputc(']', out);
}

static void jrows6(FILE *out, int *first, const char *k, double *const *x, int n)
{
	jkey(out, first, k);
	fputc('[', out);
	for (int i = 0; i < n; i++) {
		int f = 1;
		if (i)
			fputc(',', out);
		fputc('[', out);
		for (int j = 0; j < 6; j++) {
			if (!f)
				fputc(',', out);
			f = 0;
			jnum(out, x[i][j]);
		}
		fputc(']', out);
	}
	fputc(']', out);
}

static void json_status(FILE *out, const contactd_status_t *s)
{
	int f = 1;
	fputc('{', out);
	ji(out, &f, "utime", s->utime);
	ji(out, &f, "tick", s->tick);
	ji(out, &f, "state", s->state);
	js(out, &f, "state_name", s->state_name);
	js(out, &f, "cause", s->cause);
	ji(out, &f, "transition_tick", s->transition_tick);
	ji(out, &f, "transitions", s->transitions);
	jb(out, &f, "is_transition", s->is_transition);
	jd(out, &f, "rate_hz", s->rate_hz);
	jb(out, &f, "realtime", s->realtime);
	jb(out, &f, "memory_locked", s->memory_locked);
	ji(out, &f, "overruns", s->overruns);
	ji(out, &f, "wake_p50_ns", s->wake_p50_ns);
	ji(out, &f, "wake_p99_ns", s->wake_p99_ns);
	ji(out, &f, "wake_p999_ns", s->wake_p999_ns);
	ji(out, &f, "wake_max_ns", s->wake_max_ns);
	ji(out, &f, "compute_p50_ns", s->compute_p50_ns);
	ji(out, &f, "compute_p99_ns", s->compute_p99_ns);
	ji(out, &f, "compute_max_ns", s->compute_max_ns);
	ji(out, &f, "ring_drops", s->ring_drops);
	ji(out, &f, "publish_errors", s->publish_errors);
	ji(out, &f, "observer_resets", s->observer_resets);
	ji(out, &f, "nbuses", s->nbuses);
	jsarr(out, &f, "bus_names", s->bus_names, s->nbuses);
	jsarr(out, &f, "bus_state", s->bus_state, s->nbuses);
	jiarr(out, &f, "bus_frames", s->bus_frames, s->nbuses);
	jiarr(out, &f, "bus_drops", s->bus_drops, s->nbuses);
	jiarr(out, &f, "bus_errors", s->bus_errors, s->nbuses);
	jiarr(out, &f, "bus_bad_frames", s->bus_bad_frames, s->nbuses);
	jiarr(out, &f, "bus_wrong_frames", s->bus_wrong_frames, s->nbuses);
	jiarr(out, &f, "bus_off_refuted", s->bus_off_refuted, s->nbuses);
	jdarr(out, &f, "bus_load_pct", s->bus_load_pct, s->nbuses);
	ji(out, &f, "nsensors", s->nsensors);
	jsarr(out, &f, "sensor_names", s->sensor_names, s->nsensors);
	jbarr(out, &f, "sensor_stale", s->sensor_stale, s->nsensors);
	jiarr(out, &f, "sensor_age_us", s->sensor_age_us, s->nsensors);
	jsarr(out, &f, "bias_source", s->bias_source, s->nsensors);
	ji(out, &f, "joints_stale", s->joints_stale);
	ji(out, &f, "commands_received", s->commands_received);
	ji(out, &f, "commands_rejected", s->commands_rejected);
	jsarr(out, &f, "sensor_problem", s->sensor_problem, s->nsensors);
	jiarr(out, &f, "sensor_seq_gaps", s->sensor_seq_gaps, s->nsensors);
	jiarr(out, &f, "sensor_seq_repeats", s->sensor_seq_repeats, s->nsensors);
	ji(out, &f, "njoints", s->njoints);
	jsarr(out, &f, "joint_names", s->joint_names, s->njoints);
	jsarr(out, &f, "joint_problem", s->joint_problem, s->njoints);
	jiarr(out, &f, "joint_seq_gaps", s->joint_seq_gaps, s->njoints);
	jiarr(out, &f, "joint_seq_repeats", s->joint_seq_repeats, s->njoints);
	ji(out, &f, "future_stamps", s->future_stamps);
	ji(out, &f, "clock_steps", s->clock_steps);
	ji(out, &f, "nsegments", s->nsegments);
	jsarr(out, &f, "segment_names", s->segment_names, s->nsegments);
	jdarr(out, &f, "force_on", s->force_on, s->nsegments);
	jdarr(out, &f, "force_off", s->force_off, s->nsegments);
	jdarr(out, &f, "moment_on", s->moment_on, s->nsegments);
	jdarr(out, &f, "moment_off", s->moment_off, s->nsegments);
	jb(out, &f, "commands_enabled", s->commands_enabled);
	ji(out, &f, "commands_malformed", s->commands_malformed);
	ji(out, &f, "commands_unauthenticated", s->commands_unauthenticated);
	ji(out, &f, "commands_replayed", s->commands_replayed);
	ji(out, &f, "commands_rate_limited", s->commands_rate_limited);
	js(out, &f, "last_accepted", s->last_accepted);
	ji(out, &f, "last_accepted_utime", s->last_accepted_utime);
	js(out, &f, "last_refused", s->last_refused);
	ji(out, &f, "last_refused_utime", s->last_refused_utime);
	ji(out, &f, "events_seq", s->events_seq);
	ji(out, &f, "events_coalesced", s->events_coalesced);
	js(out, &f, "payload_name", s->payload_name);
	js(out, &f, "payload_source", s->payload_source);
	js(out, &f, "payload_link", s->payload_link);
	jd(out, &f, "payload_mass", s->payload_mass);
	jdarr(out, &f, "payload_com", s->payload_com, 3);
	jdarr(out, &f, "payload_inertia", s->payload_inertia, 6);
	ji(out, &f, "payload_changes", s->payload_changes);
	ji(out, &f, "payload_tick", s->payload_tick);
	jiarr(out, &f, "bus_tx_frames", s->bus_tx_frames, s->nbuses);
	jiarr(out, &f, "bus_tx_unsent", s->bus_tx_unsent, s->nbuses);
	jiarr(out, &f, "bus_tx_full", s->bus_tx_full, s->nbuses);
	jiarr(out, &f, "sensor_torn", s->sensor_torn, s->nsensors);
	jiarr(out, &f, "sensor_boots", s->sensor_boots, s->nsensors);
	jiarr(out, &f, "joint_torn", s->joint_torn, s->njoints);
	jiarr(out, &f, "joint_boots", s->joint_boots, s->njoints);
	ji(out, &f, "held_ticks", s->held_ticks);
	ji(out, &f, "nsig", s->nsig);
	jhex(out, &f, "sig", s->sig, s->nsig);
	fputc('}', out);
}

static void json_residual(FILE *out, const contactd_residual_t *r)
{
	int f = 1;
	fputc('{', out);
	ji(out, &f, "utime", r->utime);
	ji(out, &f, "tick", r->tick);
	jd(out, &f, "dt", r->dt);
	ji(out, &f, "state", r->state);
	ji(out, &f, "njoints", r->njoints);
	jsarr(out, &f, "joint_names", r->joint_names, r->njoints);
	jdarr(out, &f, "joint_residual", r->joint_residual, r->njoints);
	jdarr(out, &f, "q", r->q, r->njoints);
	jdarr(out, &f, "qd", r->qd, r->njoints);
	jdarr(out, &f, "tau", r->tau, r->njoints);
	jbarr(out, &f, "joint_valid", r->joint_valid, r->njoints);
	ji(out, &f, "nsensors", r->nsensors);
	jsarr(out, &f, "sensor_names", r->sensor_names, r->nsensors);
	jrows6(out, &f, "residual_sensor", r->residual_sensor, r->nsensors);
	jrows6(out, &f, "residual_base", r->residual_base, r->nsensors);
	jrows6(out, &f, "measured", r->measured, r->nsensors);
	jiarr(out, &f, "sensor_age_us", r->sensor_age_us, r->nsensors);
	jbarr(out, &f, "sensor_valid", r->sensor_valid, r->nsensors);
	fputc('}', out);
}

static void json_contacts(FILE *out, const contactd_contacts_t *c)
{
	int f = 1;
	fputc('{', out);
	ji(out, &f, "utime", c->utime);
	ji(out, &f, "tick", c->tick);
	ji(out, &f, "seq", c->seq);
	ji(out, &f, "instance", c->instance);
	ji(out, &f, "state", c->state);
	ji(out, &f, "events_seq", c->events_seq);
	ji(out, &f, "nsuppressed", c->nsuppressed);
	jsarr(out, &f, "suppressed", c->suppressed, c->nsuppressed);
	ji(out, &f, "ncontacts", c->ncontacts);
	jkey(out, &f, "contacts");
	fputc('[', out);
	for (int i = 0; i < c->ncontacts; i++) {
		const contactd_contact_t *k = &c->contacts[i];
		char names[256];
		int g = 1;
		if (i)
			fputc(',', out);
		fputc('{', out);
		js(out, &g, "segment", k->segment);
		js(out, &g, "link", k->link);
		ji(out, &g, "onset_tick", k->onset_tick);
		ji(out, &g, "flags", k->flags);
		jkey(out, &g, "flag_names");
		fputc('[', out);
		cdt_flag_names(k->flags, names, sizeof names);
		for (char *p = names, *q; *p; p = q) {
			q = strchr(p, ',');
			if (q)
				*q++ = 0;
			else
				q = p + strlen(p);
			if (p != names)
				fputc(',', out);
			cdt_json_string(out, p);
		}
		fputc(']', out);
		jdarr(out, &g, "point_base", k->point_base, 3);
		jdarr(out, &g, "point_link", k->point_link, 3);
		jdarr(out, &g, "force_base", k->force_base, 3);
		jdarr(out, &g, "moment_base", k->moment_base, 3);
		jdarr(out, &g, "moment_unexplained", k->moment_unexplained, 3);
		jd(out, &g, "alpha", k->alpha);
		jdarr(out, &g, "exit_point_base", k->exit_point_base, 3);
		js(out, &g, "exit_link", k->exit_link);
		fputc('}', out);
	}
	fputc(']', out);
	ji(out, &f, "nsig", c->nsig);
	jhex(out, &f, "sig", c->sig, c->nsig);
	fputc('}', out);
}

static void jage(FILE *out, int *first, const char *k, int64_t n, double t, double now)
{
	jkey(out, first, k);
	if (n)
		jnum(out, now - t);
	else
		fputs("null", out);
}

void cdt_view_json(FILE *out, const cdt_view *v, double now)
{
	int f = 1, g = 1;
	fputc('{', out);
	jkey(out, &f, "channels");
	fputc('{', out);
	js(out, &g, "status", v->ch_status);
	js(out, &g, "residual", v->ch_residual);
	js(out, &g, "contacts", v->ch_contacts);
	fputc('}', out);
	js(out, &f, "url", v->url);
	jkey(out, &f, "received");
	g = 1;
	fputc('{', out);
	ji(out, &g, "status", v->n_status);
	ji(out, &g, "residual", v->n_residual);
	ji(out, &g, "contacts", v->n_contacts);
	fputc('}', out);
	jkey(out, &f, "age_s");
	g = 1;
	fputc('{', out);
	jage(out, &g, "status", v->n_status, v->t_status, now);
	jage(out, &g, "residual", v->n_residual, v->t_residual, now);
	jage(out, &g, "contacts", v->n_contacts, v->t_contacts, now);
	fputc('}', out);
	jd(out, &f, "residual_rate_hz", v->residual_rate);
	jkey(out, &f, "status");
	if (v->status)
		json_status(out, v->status);
	else
		fputs("null", out);
	jkey(out, &f, "residual");
	if (v->residual)
		json_residual(out, v->residual);
	else
		fputs("null", out);
	jkey(out, &f, "contacts");
	if (v->contacts)
		json_contacts(out, v->contacts);
	else
		fputs("null", out);
	fputs("}\n", out);
}
