/* Publisher / LCM side of the daemon: see publish.h. */
#include "daemon/publish.h"

#include "daemon/jsonl.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "lcmtypes/contactd_ack_t.h"
#include "lcmtypes/contactd_command_t.h"
#include "lcmtypes/contactd_contact_t.h"
#include "lcmtypes/contactd_contacts_t.h"
#include "lcmtypes/contactd_event_t.h"
#include "lcmtypes/contactd_residual_t.h"
#include "lcmtypes/contactd_status_t.h"

int cdd_pub_init(cdd_pub *P, cdd_loop *L, lcm_t *lcm, lcm_eventlog_t *elog, FILE *jsonl)
{
	memset(P, 0, sizeof(*P));
	P->L = L;
	P->cfg = L->cfg;
	P->model = L->model;
	P->lcm = lcm;
	P->elog = elog;
	P->jsonl = jsonl;
	P->bufcap = 64 * 1024;
	P->buf = malloc(P->bufcap);
	P->jcap = 64 * 1024;   /* the largest record (status, 16 joints, 8 buses) is under 8 KB */
	P->jbuf = malloc(P->jcap);
	P->aux_ws = cd_ws_new(L->model);
	cdd_streams_all(&P->streams);
	if (!P->buf || !P->jbuf || !P->aux_ws) {
		cdd_pub_free(P);
		return -ENOMEM;
	}
	P->status_period_ns = (int64_t)(1e9 / P->cfg->lcm.status_hz);
	P->last_status_t_ns = INT64_MIN;
	P->contacts_decim = (int64_t)llround(L->rate_hz / P->cfg->lcm.contacts_hz);
	if (P->contacts_decim < 1)
		P->contacts_decim = 1;
	P->state = CDD_STATE_INIT;
	P->cmd.enabled = P->cfg->commands.enabled;
	for (int i = 0; i < CDD_PENDING; i++)
		P->pending[i].id = -1;
	cdd_hist_reset(&P->wake);
	cdd_hist_reset(&P->compute);
	snprintf(P->cause, sizeof P->cause, "starting");
	for (int s = 0; s < L->nsensors; s++) {
		if (P->cfg->ft_bias.mode == CDD_BIAS_AUTO)
			P->bias_source[s] = "pending";
		else if (P->cfg->ft_bias.mode == CDD_BIAS_NONE)
			P->bias_source[s] = "none";
		else
			P->bias_source[s] = "config";
	}
	P->auto_bias_pending = P->cfg->ft_bias.mode == CDD_BIAS_AUTO && L->nsensors > 0;
	return 0;
}

void cdd_pub_free(cdd_pub *P)
{
	free(P->buf);
	P->buf = NULL;
	free(P->jbuf);
	P->jbuf = NULL;
	if (P->aux_ws)
		cd_ws_free(P->aux_ws);
	P->aux_ws = NULL;
}

/* One encoded message to every sink; signed ones get their signature here,
 * as they are handed on (wire/sign.h: the types end with nsig = 0). */
static void emit(cdd_pub *P, const char *channel, int len, int64_t utime, bool sign)
{
	if (len >= 0 && sign && P->sign)
		len = cdw_sign(&P->signer, channel, P->buf, (size_t)len, P->bufcap);
	if (len < 0) {
		P->publish_errors++;
		return;
	}
	if (P->lcm && lcm_publish(P->lcm, channel, P->buf, (unsigned)len) != 0)
		P->publish_errors++;
	if (P->elog) {
		lcm_eventlog_event_t ev;
		ev.eventnum = P->elog_events++;
		ev.timestamp = utime;
		ev.channellen = (int32_t)strlen(channel);
		ev.datalen = len;
		ev.channel = (char *)channel;
		ev.data = P->buf;
		if (lcm_eventlog_write_event(P->elog, &ev) != 0)
			P->publish_errors++;
	}
}

/* Is anything listening to the LCM messages (a live LCM, an event log)? */
static inline bool lcm_sink(const cdd_pub *P)
{
	return P->lcm || P->elog;
}

/* One JSON-lines record built in P->jbuf, written whole or not at all. */
static void jend(cdd_pub *P, cdd_jw *w)
{
	if (cdd_jw_end(w, P->jsonl) != 0)
		P->publish_errors++;
}

#define ENCODE(P, type, msg) \
	(type##_encoded_size(msg) > (int)(P)->bufcap ? -1 \
	 : type##_encode((P)->buf, 0, (int)(P)->bufcap, msg))

/* residual_t at lcm.residual_decimation, and the JSON lines' residual and
 * inputs records at their own decimation; nothing is built for no one. */
static void publish_residual(cdd_pub *P, const cdd_record *r)
{
	const cdd_loop *L = P->L;
	const cdd_streams *st = &P->streams;
	const bool to_lcm = r->tick % P->cfg->lcm.residual_decimation == 0;
	const bool j_res = P->jsonl && st->residuals && r->tick % st->residuals == 0;
	const bool j_in = P->jsonl && st->inputs && r->tick % st->inputs == 0;
	if (to_lcm)
		P->residuals_sent++;
	if (!(to_lcm && lcm_sink(P)) && !j_res && !j_in)
		return;
	int nj = L->njoints, ns = L->nsensors;
	contactd_residual_t m;
	char *jn[CD_MAX_JOINTS], *sn[CD_MAX_SENSORS];
	int8_t jv[CD_MAX_JOINTS], sv[CD_MAX_SENSORS];
	double *rsp[CD_MAX_SENSORS], *rbp[CD_MAX_SENSORS], *msp[CD_MAX_SENSORS];
	int64_t age[CD_MAX_SENSORS];
	for (int j = 0; j < nj; j++) {
		jn[j] = (char *)cd_model_joint_name(P->model, j);
		jv[j] = (int8_t)(r->joint_valid[j] && r->stepped);
	}
	/* The encoder only reads: the record's own arrays, not copies. */
	for (int s = 0; s < ns; s++) {
		sn[s] = (char *)cd_model_sensor_name(P->model, s);
		sv[s] = (int8_t)(r->sensor_valid[s] && r->stepped);
		rsp[s] = (double *)r->out.r_sensor[s];
		rbp[s] = (double *)r->out.r_sensor_base[s];
		msp[s] = (double *)r->in.wrench[s];
		age[s] = r->sensor_age_ns[s] < 0 ? -1 : r->sensor_age_ns[s] / 1000;
	}
	m.utime = r->t_ns / 1000;
	m.tick = r->tick;
	m.dt = r->dt;
	m.state = r->state;
	m.njoints = nj;
	m.joint_names = jn;
	m.joint_residual = (double *)r->r_joint;
	m.q = (double *)r->in.q;
	m.qd = (double *)r->in.qd;
	m.tau = (double *)r->in.tau;
	m.joint_valid = jv;
	m.nsensors = ns;
	m.sensor_names = sn;
	m.residual_sensor = rsp;
	m.residual_base = rbp;
	m.measured = msp;
	m.sensor_age_us = age;
	m.sensor_valid = sv;
	if (to_lcm && lcm_sink(P))
		emit(P, P->cfg->lcm.ch_residual, ENCODE(P, contactd_residual_t, &m), m.utime, false);

	cdd_jw w;
	if (j_res) {
		cdd_jw_begin(&w, P->jbuf, P->jcap);
		cdd_jw_lit(&w, "{\"type\":\"residual\",\"t\":");
		cdd_jw_time(&w, r->t_ns);
		cdd_jw_lit(&w, ",\"tick\":");
		cdd_jw_i64(&w, r->tick);
		cdd_jw_lit(&w, ",\"state\":");
		cdd_jw_str(&w, cdd_state_name(r->state));
		cdd_jw_lit(&w, ",\"dt\":");
		cdd_jw_num(&w, r->dt);
		cdd_jw_lit(&w, ",\"joints\":{\"r\":");
		cdd_jw_nums(&w, m.joint_residual, nj);
		cdd_jw_lit(&w, ",\"valid\":");
		cdd_jw_bools(&w, jv, nj);
		cdd_jw_lit(&w, "},\"sensors\":[");
		for (int s = 0; s < ns; s++) {
			if (s)
				cdd_jw_lit(&w, ",");
			cdd_jw_lit(&w, "{\"name\":");
			cdd_jw_str(&w, sn[s]);
			cdd_jw_lit(&w, ",\"r\":");
			cdd_jw_nums(&w, rsp[s], 6);
			cdd_jw_lit(&w, ",\"r_base\":");
			cdd_jw_nums(&w, rbp[s], 6);
			cdd_jw_lit(&w, ",\"age_us\":");
			cdd_jw_i64(&w, age[s]);
			cdd_jw_lit(&w, ",\"valid\":");
			cdd_jw_bool(&w, sv[s]);
			cdd_jw_lit(&w, "}");
		}
		cdd_jw_lit(&w, "]");
		jend(P, &w);
	}
	if (j_in) {
		cdd_jw_begin(&w, P->jbuf, P->jcap);
		cdd_jw_lit(&w, "{\"type\":\"inputs\",\"t\":");
		cdd_jw_time(&w, r->t_ns);
		cdd_jw_lit(&w, ",\"tick\":");
		cdd_jw_i64(&w, r->tick);
		cdd_jw_lit(&w, ",\"joints\":{\"q\":");
		cdd_jw_nums(&w, m.q, nj);
		cdd_jw_lit(&w, ",\"qd\":");
		cdd_jw_nums(&w, m.qd, nj);
		cdd_jw_lit(&w, ",\"tau\":");
		cdd_jw_nums(&w, m.tau, nj);
		cdd_jw_lit(&w, "},\"sensors\":[");
		for (int s = 0; s < ns; s++) {
			if (s)
				cdd_jw_lit(&w, ",");
			cdd_jw_lit(&w, "{\"name\":");
			cdd_jw_str(&w, sn[s]);
			cdd_jw_lit(&w, ",\"w\":");
			cdd_jw_nums(&w, msp[s], 6);
			cdd_jw_lit(&w, "}");
		}
		cdd_jw_lit(&w, "]");
		jend(P, &w);
	}
}

/* core/contact.h flags -> contact_t.FLAG_* (the LCM values are the project's
 * stable interface; the core's bit layout may change). */
static int32_t lcm_flags(uint32_t f, bool is_new)
{
	static const struct { uint32_t core; int32_t lcm; } map[] = {
		{ CD_CONTACT_LOCALIZED, CONTACTD_CONTACT_T_FLAG_LOCALIZED },
		{ CD_CONTACT_NOT_PURE_FORCE, CONTACTD_CONTACT_T_FLAG_NOT_PURE_FORCE },
		{ CD_CONTACT_LINE_MISSES, CONTACTD_CONTACT_T_FLAG_LINE_MISSES },
		{ CD_CONTACT_JOINT_MISMATCH, CONTACTD_CONTACT_T_FLAG_LINK_MISMATCH },
		{ CD_CONTACT_NO_FORCE, CONTACTD_CONTACT_T_FLAG_NO_FORCE },
		{ CD_CONTACT_GRAZING, CONTACTD_CONTACT_T_FLAG_GRAZING },
		{ CD_CONTACT_NO_GEOMETRY, CONTACTD_CONTACT_T_FLAG_NO_GEOMETRY },
		{ CD_CONTACT_PARTIAL_WRENCH, CONTACTD_CONTACT_T_FLAG_PARTIAL_WRENCH },
		{ CD_CONTACT_JOINT_CHECKED, CONTACTD_CONTACT_T_FLAG_JOINT_CHECKED },
		{ CD_CONTACT_SETTLING, CONTACTD_CONTACT_T_FLAG_SETTLING },
		{ CD_CONTACT_ATTRIBUTED, CONTACTD_CONTACT_T_FLAG_ATTRIBUTED },
	};
	int32_t out = is_new ? CONTACTD_CONTACT_T_FLAG_NEW : 0;
	for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
		if (f & map[i].core)
			out |= map[i].lcm;
	return out;
}

static const char *flag_names[] = { "localized", "not_pure_force", "line_misses", "link_mismatch",
				    "new", "no_force", "grazing", "no_geometry", "partial_wrench",
				    "joint_checked", "settling", "attributed" };

/* The contacts_t of a tick it is due at (the caller's decision; seq counts
 * every due message, listened to or not), and its JSON record when json. */
static void publish_contacts(cdd_pub *P, const cdd_record *r, bool json)
{
	const cd_contacts *cs = &r->out.contacts;
	contactd_contact_t c[CD_MAX_SEGMENTS];
	char *supp[CD_MAX_SEGMENTS];
	int n = 0, ns = 0;
	contactd_contacts_t m;
	memset(&m, 0, sizeof m);
	m.seq = ++P->contacts_seq;
	m.instance = P->instance;
	P->contacts_sent++;
	if (!lcm_sink(P) && !json)
		return;
	for (int s = 0; s < cd_model_segment_count(P->model) && s < CD_MAX_SEGMENTS; s++)
		if (r->suppressed & (1u << s))
			supp[ns++] = (char *)cd_model_segment_name(P->model, s);
	for (int s = 0; s < cs->nsegments && s < CD_MAX_SEGMENTS; s++) {
		if (!(r->contacts_active & (1u << s)))
			continue;
		const cd_contact *k = &cs->contact[s];
		contactd_contact_t *o = &c[n++];
		memset(o, 0, sizeof *o);
		o->segment = (char *)cd_model_segment_name(P->model, s);
		o->link = (char *)(k->link >= 0 ? cd_model_link_name(P->model, k->link) : "");
		o->exit_link = (char *)(k->exit_link >= 0 ? cd_model_link_name(P->model, k->exit_link) : "");
		/* The core counts its own steps; onset in the loop's tick numbering. */
		o->onset_tick = r->tick - (int64_t)(cs->tick - k->since_tick);
		o->flags = lcm_flags(k->flags, k->since_tick == cs->tick);
		for (int i = 0; i < 3; i++) {
			o->point_base[i] = k->point[i];
			o->point_link[i] = k->point_link[i];
			o->force_base[i] = k->wrench[i];
			o->moment_base[i] = k->wrench[3 + i];
			o->moment_unexplained[i] = k->moment_unexplained[i];
			o->exit_point_base[i] = k->exit_point[i];
		}
		o->alpha = k->alpha;
	}
	m.utime = r->t_ns / 1000;
	m.tick = r->tick;
	m.state = r->state;
	m.events_seq = P->events_seq;
	m.nsuppressed = ns;
	m.suppressed = supp;
	m.ncontacts = n;
	m.contacts = c;
	if (lcm_sink(P))
		emit(P, P->cfg->lcm.ch_contacts, ENCODE(P, contactd_contacts_t, &m), m.utime, true);
	if (!json)
		return;
	cdd_jw w;
	cdd_jw_begin(&w, P->jbuf, P->jcap);
	cdd_jw_lit(&w, "{\"type\":\"contacts\",\"t\":");
	cdd_jw_time(&w, r->t_ns);
	cdd_jw_lit(&w, ",\"tick\":");
	cdd_jw_i64(&w, r->tick);
	cdd_jw_lit(&w, ",\"seq\":");
	cdd_jw_i64(&w, m.seq);
	cdd_jw_lit(&w, ",\"state\":");
	cdd_jw_str(&w, cdd_state_name(r->state));
	cdd_jw_lit(&w, ",\"suppressed\":");
	cdd_jw_strs(&w, supp, ns);
	cdd_jw_lit(&w, ",\"contacts\":[");
	for (int i = 0; i < n; i++) {
		const contactd_contact_t *o = &c[i];
		if (i)
			cdd_jw_lit(&w, ",");
		cdd_jw_lit(&w, "{\"segment\":");
		cdd_jw_str(&w, o->segment);
		cdd_jw_lit(&w, ",\"link\":");
		cdd_jw_str(&w, o->link);
		cdd_jw_lit(&w, ",\"onset_tick\":");
		cdd_jw_i64(&w, o->onset_tick);
		cdd_jw_lit(&w, ",\"flags\":[");
		int first = 1;
		for (int b = 0; b < (int)(sizeof flag_names / sizeof flag_names[0]); b++)
			if (o->flags & (1 << b)) {
				if (!first)
					cdd_jw_lit(&w, ",");
				cdd_jw_str(&w, flag_names[b]);
				first = 0;
			}
		cdd_jw_lit(&w, "],\"point_base\":");
		cdd_jw_nums(&w, o->point_base, 3);
		cdd_jw_lit(&w, ",\"point_link\":");
		cdd_jw_nums(&w, o->point_link, 3);
		cdd_jw_lit(&w, ",\"force_base\":");
		cdd_jw_nums(&w, o->force_base, 3);
		cdd_jw_lit(&w, ",\"moment_base\":");
		cdd_jw_nums(&w, o->moment_base, 3);
		cdd_jw_lit(&w, ",\"moment_unexplained\":");
		cdd_jw_nums(&w, o->moment_unexplained, 3);
		cdd_jw_lit(&w, ",\"alpha\":");
		cdd_jw_num(&w, o->alpha);
		cdd_jw_lit(&w, ",\"exit_link\":");
		cdd_jw_str(&w, o->exit_link);
		cdd_jw_lit(&w, ",\"exit_point_base\":");
		cdd_jw_nums(&w, o->exit_point_base, 3);
		cdd_jw_lit(&w, "}");
	}
	cdd_jw_lit(&w, "]");
	jend(P, &w);
}

void cdd_pub_status(cdd_pub *P, int64_t t_ns, cdd_status_kind kind)
{
	const bool final = kind == CDD_STATUS_FINAL;
	const cdd_loop *L = P->L;
	const cdd_record *r = &P->last;
	/* The JSON lines keep every Nth periodic status and every other one. */
	const bool json = P->jsonl && P->streams.status &&
			  (kind != CDD_STATUS_PERIODIC || P->status_periodic % (uint64_t)P->streams.status == 0);
	P->status_sent++;
	if (kind == CDD_STATUS_PERIODIC)
		P->status_periodic++;
	if (!lcm_sink(P) && !json)
		return;
	int nb = L->nbuses, ns = L->nsensors, nj = L->njoints;
	int ng = cd_model_segment_count(P->model);
	if (ng > CD_MAX_SEGMENTS)
		ng = CD_MAX_SEGMENTS;
	contactd_status_t m;
	memset(&m, 0, sizeof m);
	char *bn[CDD_MAX_BUSES], *bs[CDD_MAX_BUSES], *sn[CD_MAX_SENSORS], *src[CD_MAX_SENSORS];
	int64_t bf[CDD_MAX_BUSES], bd[CDD_MAX_BUSES], be[CDD_MAX_BUSES], bb[CDD_MAX_BUSES];
	int64_t bw[CDD_MAX_BUSES], bx[CDD_MAX_BUSES];
	double bl[CDD_MAX_BUSES];
	int8_t stale[CD_MAX_SENSORS];
	int64_t age[CD_MAX_SENSORS], sg[CD_MAX_SENSORS], sr[CD_MAX_SENSORS];
	char sp_buf[CD_MAX_SENSORS][48], jp_buf[CD_MAX_JOINTS][48];
	char *sp[CD_MAX_SENSORS], *jp[CD_MAX_JOINTS], *jn[CD_MAX_JOINTS], *gn[CD_MAX_SEGMENTS];
	int64_t jg[CD_MAX_JOINTS], jr[CD_MAX_JOINTS];
	int64_t btx[CDD_MAX_BUSES], bun[CDD_MAX_BUSES], bfull[CDD_MAX_BUSES];
	int64_t st_torn[CD_MAX_SENSORS], st_boots[CD_MAX_SENSORS], jt_torn[CD_MAX_JOINTS], jt_boots[CD_MAX_JOINTS];
	double fon[CD_MAX_SEGMENTS], foff[CD_MAX_SEGMENTS], mon[CD_MAX_SEGMENTS], moff[CD_MAX_SEGMENTS];
	for (int b = 0; b < nb; b++) {
		bn[b] = (char *)P->cfg->bus[b].name;
		bs[b] = (char *)(r->bus[b].state < 0 ? "offline" : cd_bus_state_name((cd_bus_state)r->bus[b].state));
		bf[b] = (int64_t)r->bus[b].frames;
		bd[b] = (int64_t)r->bus[b].drops;
		be[b] = (int64_t)r->bus[b].errors;
		bb[b] = (int64_t)r->bus[b].bad;
		bw[b] = (int64_t)r->bus[b].wrong;
		bx[b] = (int64_t)r->bus[b].refuted;
		bl[b] = 100.0 * L->bus_load[b];
		btx[b] = (int64_t)r->bus[b].tx_frames;
		bun[b] = (int64_t)r->bus[b].tx_unsent;
		bfull[b] = (int64_t)r->bus[b].tx_full;
	}
	for (int s = 0; s < ns; s++) {
		sn[s] = (char *)cd_model_sensor_name(P->model, s);
		stale[s] = (int8_t)!r->sensor_valid[s];
		age[s] = r->sensor_age_ns[s] < 0 ? -1 : r->sensor_age_ns[s] / 1000;
		src[s] = (char *)P->bias_source[s];
		cdd_problem_text(P->have_last ? r->sensor_problem[s] : CDD_PROB_STALE, r->sensor_bits[s], sp_buf[s],
				 sizeof sp_buf[s]);
		sp[s] = sp_buf[s];
		sg[s] = (int64_t)r->sensor_gaps[s];
		sr[s] = (int64_t)r->sensor_repeats[s];
		st_torn[s] = (int64_t)r->sensor_torn[s];
		st_boots[s] = (int64_t)r->sensor_boots[s];
	}
	int jstale = 0;
	for (int j = 0; j < nj; j++) {
		jstale += !r->joint_valid[j];
		jn[j] = (char *)cd_model_joint_name(P->model, j);
		cdd_problem_text(P->have_last ? r->joint_problem[j] : CDD_PROB_STALE, r->joint_bits[j], jp_buf[j],
				 sizeof jp_buf[j]);
		jp[j] = jp_buf[j];
		jg[j] = (int64_t)r->joint_gaps[j];
		jr[j] = (int64_t)r->joint_repeats[j];
		jt_torn[j] = (int64_t)r->joint_torn[j];
		jt_boots[j] = (int64_t)r->joint_boots[j];
	}
	for (int g = 0; g < ng; g++) {
		gn[g] = (char *)cd_model_segment_name(P->model, g);
		const double *t = P->have_last ? r->thresholds[g] : L->thresholds[g];
		fon[g] = t[0];
		foff[g] = t[1];
		mon[g] = t[2];
		moff[g] = t[3];
	}
	int8_t state = final ? CDD_STATE_STOPPED : P->state;
	m.utime = t_ns / 1000;
	m.tick = P->have_last ? r->tick + 1 : 0;
	m.state = state;
	m.state_name = (char *)cdd_state_name(state);
	m.cause = final ? (char *)(P->final_cause[0] ? P->final_cause : "shutdown") : P->cause;
	m.transition_tick = P->transition_tick;
	m.transitions = P->transitions + (final ? 1 : 0);
	m.is_transition = kind != CDD_STATUS_PERIODIC;
	m.rate_hz = L->rate_hz;
	m.realtime = L->rt_active;
	m.memory_locked = L->mem_locked;
	m.overruns = (int64_t)r->overruns;
	m.wake_p50_ns = cdd_hist_quantile(&P->wake, 0.5);
	m.wake_p99_ns = cdd_hist_quantile(&P->wake, 0.99);
	m.wake_p999_ns = cdd_hist_quantile(&P->wake, 0.999);
	m.wake_max_ns = P->wake.count ? P->wake.max : 0;
	m.compute_p50_ns = cdd_hist_quantile(&P->compute, 0.5);
	m.compute_p99_ns = cdd_hist_quantile(&P->compute, 0.99);
	m.compute_max_ns = P->compute.count ? P->compute.max : 0;
	m.ring_drops = (int64_t)cdd_ring_drops(&L->ring);
	m.publish_errors = (int64_t)P->publish_errors;
	m.observer_resets = (int64_t)r->observer_resets;
	m.nbuses = nb;
	m.bus_names = bn;
	m.bus_state = bs;
	m.bus_frames = bf;
	m.bus_drops = bd;
	m.bus_errors = be;
	m.bus_bad_frames = bb;
	m.bus_wrong_frames = bw;
	m.bus_off_refuted = bx;
	m.bus_load_pct = bl;
	m.nsensors = ns;
	m.sensor_names = sn;
	m.sensor_stale = stale;
	m.sensor_age_us = age;
	m.bias_source = src;
	m.joints_stale = jstale;
	m.commands_received = (int64_t)P->cmd.received;
	m.commands_rejected = (int64_t)P->cmd.rejected;
	m.sensor_problem = sp;
	m.sensor_seq_gaps = sg;
	m.sensor_seq_repeats = sr;
	m.njoints = nj;
	m.joint_names = jn;
	m.joint_problem = jp;
	m.joint_seq_gaps = jg;
	m.joint_seq_repeats = jr;
	m.future_stamps = (int64_t)r->future_stamps;
	m.clock_steps = (int64_t)r->clock_steps;
	m.nsegments = ng;
	m.segment_names = gn;
	m.force_on = fon;
	m.force_off = foff;
	m.moment_on = mon;
	m.moment_off = moff;
	m.commands_enabled = P->cmd.enabled;
	m.commands_malformed = (int64_t)P->cmd.malformed;
	m.commands_unauthenticated = (int64_t)P->cmd.unauthenticated;
	m.commands_replayed = (int64_t)P->cmd.replayed;
	m.commands_rate_limited = (int64_t)P->cmd.rate_limited;
	m.last_accepted = P->cmd.last_accepted;
	m.last_accepted_utime = P->cmd.last_accepted_ns / 1000;
	m.last_refused = P->cmd.last_refused;
	m.last_refused_utime = P->cmd.last_refused_ns / 1000;
	m.events_seq = P->events_seq;
	m.events_coalesced = (int64_t)P->events_coalesced;
	/* The payload as the loop last reported it (before the first record:
	 * the start-up preset, which the loop's workspace began with). */
	cd_payload pl;
	int8_t psrc;
	if (P->have_last) {
		pl = r->payload;
		psrc = r->payload_source;
	} else {
		cd_ws_payload(L->ws, &pl);
		psrc = L->payload_source;
	}
	m.payload_name = pl.name;
	m.payload_source = (char *)cdd_payload_source_name(psrc);
	m.payload_link = (char *)(pl.link >= 0 ? cd_model_link_name(P->model, pl.link) : "");
	m.payload_mass = pl.mass;
	memcpy(m.payload_com, pl.com, sizeof m.payload_com);
	memcpy(m.payload_inertia, pl.inertia, sizeof m.payload_inertia);
	m.payload_changes = P->have_last ? (int64_t)r->payload_changes : 0;
	m.payload_tick = P->have_last ? r->payload_tick : -1;
	m.bus_tx_frames = btx;
	m.bus_tx_unsent = bun;
	m.bus_tx_full = bfull;
	m.sensor_torn = st_torn;
	m.sensor_boots = st_boots;
	m.joint_torn = jt_torn;
	m.joint_boots = jt_boots;
	m.held_ticks = P->have_last ? (int64_t)r->held_ticks : 0;
	if (lcm_sink(P))
		emit(P, P->cfg->lcm.ch_status, ENCODE(P, contactd_status_t, &m), m.utime, true);
	if (!json)
		return;
	cdd_jw w;
	cdd_jw_begin(&w, P->jbuf, P->jcap);
	cdd_jw_lit(&w, "{\"type\":\"status\",\"t\":");
	cdd_jw_time(&w, t_ns);
	cdd_jw_lit(&w, ",\"tick\":");
	cdd_jw_i64(&w, m.tick);
	cdd_jw_lit(&w, ",\"state\":");
	cdd_jw_str(&w, m.state_name);
	cdd_jw_lit(&w, ",\"cause\":");
	cdd_jw_str(&w, m.cause);
	static const char *const counters[] = { "transitions", "overruns", "ring_drops", "observer_resets",
						"step_errors", "unmapped_frames", "unknown_frames", "future_stamps",
						"events", "events_coalesced" };
	const int64_t cv[] = { m.transitions, m.overruns, m.ring_drops, m.observer_resets, (int64_t)r->step_errors,
			       (int64_t)r->unmapped_frames, (int64_t)r->unknown_frames, m.future_stamps,
			       m.events_seq, m.events_coalesced };
	for (size_t i = 0; i < sizeof cv / sizeof cv[0]; i++) {
		cdd_jw_lit(&w, ",\"");
		cdd_jw_raw(&w, counters[i], strlen(counters[i]));
		cdd_jw_lit(&w, "\":");
		cdd_jw_i64(&w, cv[i]);
	}
	cdd_jw_lit(&w, ",\"buses\":[");
	for (int b = 0; b < nb; b++) {
		if (b)
			cdd_jw_lit(&w, ",");
		cdd_jw_lit(&w, "{\"name\":");
		cdd_jw_str(&w, bn[b]);
		cdd_jw_lit(&w, ",\"state\":");
		cdd_jw_str(&w, bs[b]);
		cdd_jw_lit(&w, ",\"frames\":");
		cdd_jw_i64(&w, bf[b]);
		cdd_jw_lit(&w, ",\"drops\":");
		cdd_jw_i64(&w, bd[b]);
		cdd_jw_lit(&w, ",\"errors\":");
		cdd_jw_i64(&w, be[b]);
		cdd_jw_lit(&w, ",\"bad\":");
		cdd_jw_i64(&w, bb[b]);
		cdd_jw_lit(&w, ",\"wrong_bus\":");
		cdd_jw_i64(&w, bw[b]);
		cdd_jw_lit(&w, ",\"bus_off_refuted\":");
		cdd_jw_i64(&w, bx[b]);
		cdd_jw_lit(&w, ",\"load_pct\":");
		cdd_jw_num(&w, round(bl[b] * 100) / 100);
		cdd_jw_lit(&w, "}");
	}
	cdd_jw_lit(&w, "],\"sensors\":[");
	for (int s = 0; s < ns; s++) {
		if (s)
			cdd_jw_lit(&w, ",");
		cdd_jw_lit(&w, "{\"name\":");
		cdd_jw_str(&w, sn[s]);
		cdd_jw_lit(&w, ",\"stale\":");
		cdd_jw_bool(&w, stale[s]);
		cdd_jw_lit(&w, ",\"age_us\":");
		cdd_jw_i64(&w, age[s]);
		cdd_jw_lit(&w, ",\"bias\":");
		cdd_jw_str(&w, src[s]);
		cdd_jw_lit(&w, ",\"problem\":");
		cdd_jw_str(&w, sp[s]);
		cdd_jw_lit(&w, ",\"seq_gaps\":");
		cdd_jw_i64(&w, sg[s]);
		cdd_jw_lit(&w, ",\"seq_repeats\":");
		cdd_jw_i64(&w, sr[s]);
		cdd_jw_lit(&w, "}");
	}
	cdd_jw_lit(&w, "],\"joints_stale\":");
	cdd_jw_i64(&w, jstale);
	cdd_jw_lit(&w, ",\"joints\":[");
	for (int j = 0; j < nj; j++) {
		if (j)
			cdd_jw_lit(&w, ",");
		cdd_jw_lit(&w, "{\"name\":");
		cdd_jw_str(&w, jn[j]);
		cdd_jw_lit(&w, ",\"problem\":");
		cdd_jw_str(&w, jp[j]);
		cdd_jw_lit(&w, ",\"seq_gaps\":");
		cdd_jw_i64(&w, jg[j]);
		cdd_jw_lit(&w, ",\"seq_repeats\":");
		cdd_jw_i64(&w, jr[j]);
		cdd_jw_lit(&w, "}");
	}
	cdd_jw_lit(&w, "],\"payload\":{\"name\":");
	cdd_jw_str(&w, m.payload_name);
	cdd_jw_lit(&w, ",\"source\":");
	cdd_jw_str(&w, m.payload_source);
	cdd_jw_lit(&w, ",\"link\":");
	cdd_jw_str(&w, m.payload_link);
	cdd_jw_lit(&w, ",\"mass\":");
	cdd_jw_num(&w, m.payload_mass);
	cdd_jw_lit(&w, ",\"com\":");
	cdd_jw_nums(&w, m.payload_com, 3);
	cdd_jw_lit(&w, ",\"inertia\":");
	cdd_jw_nums(&w, m.payload_inertia, 6);
	cdd_jw_lit(&w, ",\"changes\":");
	cdd_jw_i64(&w, m.payload_changes);
	cdd_jw_lit(&w, ",\"tick\":");
	cdd_jw_i64(&w, m.payload_tick);
	cdd_jw_lit(&w, "}");
	jend(P, &w);
}

static void publish_transition(cdd_pub *P, const cdd_event *e)
{
	const char *jn[CD_MAX_JOINTS], *sn[CD_MAX_SENSORS];
	for (int j = 0; j < P->L->njoints; j++)
		jn[j] = cd_model_joint_name(P->model, j);
	for (int s = 0; s < P->L->nsensors; s++)
		sn[s] = cd_model_sensor_name(P->model, s);
	const cdd_transition *tr = &e->u.tr;
	cdd_health_cause_text(tr, jn, sn, P->cause, sizeof P->cause);
	if (e->coalesced) {
		size_t l = strlen(P->cause);
		snprintf(P->cause + l, sizeof P->cause - l, " (after %d more transitions merged)", e->coalesced);
	}
	P->transitions += 1 + e->coalesced;
	P->transition_tick = e->tick;
	P->state = tr->to;
	if (P->jsonl && P->streams.events) {
		cdd_jw w;
		cdd_jw_begin(&w, P->jbuf, P->jcap);
		cdd_jw_lit(&w, "{\"type\":\"transition\",\"t\":");
		cdd_jw_time(&w, e->t_ns);
		cdd_jw_lit(&w, ",\"tick\":");
		cdd_jw_i64(&w, e->tick);
		cdd_jw_lit(&w, ",\"from\":");
		cdd_jw_str(&w, cdd_state_name(tr->from));
		cdd_jw_lit(&w, ",\"to\":");
		cdd_jw_str(&w, cdd_state_name(tr->to));
		cdd_jw_lit(&w, ",\"cause\":");
		cdd_jw_str(&w, P->cause);
		jend(P, &w);
	}
	if (P->verbose)
		fprintf(stderr, "contactd: %s -> %s at tick %" PRId64 ": %s\n", cdd_state_name(tr->from),
			cdd_state_name(tr->to), e->tick, P->cause);
	/* The status message carries the transition at once, not at the next 10 Hz slot. */
	cdd_pub_status(P, e->t_ns, CDD_STATUS_TRANSITION);
	P->last_status_t_ns = e->t_ns;
}

/* One event_t: contact events (onset, release, suspension) and transitions. */
static void publish_event(cdd_pub *P, const cdd_event *e)
{
	contactd_event_t m;
	memset(&m, 0, sizeof m);
	m.utime = e->t_ns / 1000;
	m.tick = e->tick;
	m.seq = ++P->events_seq;
	m.kind = e->kind;
	m.coalesced = e->coalesced;
	m.state = e->state;
	m.segment = (char *)"";
	m.link = (char *)"";
	m.cause = (char *)"";
	P->events_coalesced += (uint64_t)e->coalesced;
	if (e->kind == CDD_EV_TRANSITION) {
		m.from_state = e->u.tr.from;
		m.to_state = e->u.tr.to;
		m.cause = P->cause;
	} else {
		m.segment = (char *)cd_model_segment_name(P->model, e->u.contact.segment);
		m.link = (char *)(e->u.contact.link >= 0 ? cd_model_link_name(P->model, e->u.contact.link) : "");
		m.flags = lcm_flags(e->u.contact.flags, e->kind == CDD_EV_ONSET);
		memcpy(m.force_base, e->u.contact.force, sizeof m.force_base);
		memcpy(m.point_base, e->u.contact.point, sizeof m.point_base);
		m.from_state = m.to_state = e->state;
	}
	emit(P, P->cfg->lcm.ch_events, ENCODE(P, contactd_event_t, &m), m.utime, true);
	P->events_sent++;
	if (!P->jsonl || !P->streams.events || e->kind == CDD_EV_TRANSITION)
		return;
	static const char *kinds[] = { "", "onset", "release", "suspended" };
	cdd_jw w;
	cdd_jw_begin(&w, P->jbuf, P->jcap);
	cdd_jw_lit(&w, "{\"type\":\"event\",\"t\":");
	cdd_jw_time(&w, e->t_ns);
	cdd_jw_lit(&w, ",\"tick\":");
	cdd_jw_i64(&w, e->tick);
	cdd_jw_lit(&w, ",\"seq\":");
	cdd_jw_i64(&w, m.seq);
	cdd_jw_lit(&w, ",\"kind\":");
	cdd_jw_str(&w, kinds[e->kind]);
	cdd_jw_lit(&w, ",\"segment\":");
	cdd_jw_str(&w, m.segment);
	cdd_jw_lit(&w, ",\"link\":");
	cdd_jw_str(&w, m.link);
	cdd_jw_lit(&w, ",\"force_base\":");
	cdd_jw_nums(&w, m.force_base, 3);
	cdd_jw_lit(&w, ",\"point_base\":");
	cdd_jw_nums(&w, m.point_base, 3);
	cdd_jw_lit(&w, ",\"coalesced\":");
	cdd_jw_i64(&w, e->coalesced);
	jend(P, &w);
}

void cdd_pub_ack(cdd_pub *P, int64_t t_ns, int64_t seq, const char *client,
		 const char *command, const char *target, bool ok, const char *reason)
{
	cdd_pub_ack_values(P, t_ns, seq, client, command, target, ok, reason, NULL);
}

void cdd_pub_ack_values(cdd_pub *P, int64_t t_ns, int64_t seq, const char *client, const char *command,
			const char *target, bool ok, const char *reason, const cdd_ack_values *values)
{
	contactd_ack_t a;
	memset(&a, 0, sizeof a);
	double v[CDD_ACK_VALUES];
	int nv = ok && values ? values->n : 0;
	if (nv > CDD_ACK_VALUES)
		nv = CDD_ACK_VALUES;
	if (nv)
		memcpy(v, values->v, (size_t)nv * sizeof(double));
	if (ok && values && values->text[0])
		reason = values->text;
	a.utime = t_ns / 1000;
	a.seq = seq;
	a.client = (char *)client;
	a.command = (char *)command;
	a.success = ok;
	a.reason = (char *)reason;
	a.nvalues = nv;
	a.values = v;
	emit(P, P->cfg->lcm.ch_ack, ENCODE(P, contactd_ack_t, &a), a.utime, true);
	char what[128];
	snprintf(what, sizeof what, "%.40s %lld %.24s%s%.40s", client, (long long)seq, command,
		 target && target[0] ? " " : "", target ? target : "");
	if (ok) {
		snprintf(P->cmd.last_accepted, sizeof P->cmd.last_accepted, "%s", what);
		P->cmd.last_accepted_ns = t_ns;
	} else {
		P->cmd.rejected++;
		snprintf(P->cmd.last_refused, sizeof P->cmd.last_refused, "%s: %.120s", what, reason);
		P->cmd.last_refused_ns = t_ns;
	}
	if (P->jsonl && P->streams.events) {
		cdd_jw w;
		cdd_jw_begin(&w, P->jbuf, P->jcap);
		cdd_jw_lit(&w, "{\"type\":\"ack\",\"t\":");
		cdd_jw_time(&w, t_ns);
		cdd_jw_lit(&w, ",\"seq\":");
		cdd_jw_i64(&w, seq);
		cdd_jw_lit(&w, ",\"command\":");
		cdd_jw_str(&w, command);
		cdd_jw_lit(&w, ",\"success\":");
		cdd_jw_bool(&w, ok);
		cdd_jw_lit(&w, ",\"reason\":");
		cdd_jw_str(&w, reason);
		cdd_jw_lit(&w, ",\"values\":");
		cdd_jw_nums(&w, v, nv);
		cdd_jw_lit(&w, ",\"tick\":");
		cdd_jw_i64(&w, P->have_last ? P->last.tick : -1);
		jend(P, &w);
	}
}


int cdd_pub_remember(cdd_pub *P, int64_t id, int64_t seq, const char *client, const char *command,
		     const char *target, const cdd_ack_values *values)
{
	cdd_pending *p = &P->pending[(uint64_t)id % CDD_PENDING];
	if (p->id >= 0)
		return -EBUSY;
	p->id = id;
	p->seq = seq;
	if (values)
		p->values = *values;
	else
		memset(&p->values, 0, sizeof p->values);
	snprintf(p->client, sizeof p->client, "%s", client);
	snprintf(p->command, sizeof p->command, "%s", command);
	snprintf(p->target, sizeof p->target, "%s", target ? target : "");
	return 0;
}

/* The ack of command `id` (a result from the loop or a tare): frees its slot. */
static void answer(cdd_pub *P, int64_t t_ns, int64_t id, bool ok, const char *reason)
{
	if (id < 0)
		return;
	cdd_pending *p = &P->pending[(uint64_t)id % CDD_PENDING];
	if (p->id != id)
		return;   /* not ours (cannot happen: every id is remembered) */
	cdd_pub_ack_values(P, t_ns, p->seq, p->client, p->command, p->target, ok, reason, &p->values);
	p->id = -1;
}

/* The ack's values and text for a payload put in the model (publish.h). */
void cdd_payload_ack_values(const cd_model *model, const cd_payload *p, const char *how, cdd_ack_values *av)
{
	if (!(p->mass > 0)) {
		av->n = 1;
		av->v[0] = 0;
		snprintf(av->text, sizeof av->text, "ok: no payload");
		return;
	}
	av->n = 10;
	av->v[0] = p->mass;
	memcpy(av->v + 1, p->com, 3 * sizeof(double));
	memcpy(av->v + 4, p->inertia, 6 * sizeof(double));
	snprintf(av->text, sizeof av->text, "ok: %s%s%s on %s: %.4f kg, com [%.4f, %.4f, %.4f] m%s", how,
		 how[0] && p->name[0] ? " " : "", p->name, cd_model_link_name(model, p->link), p->mass, p->com[0],
		 p->com[1], p->com[2], p->inertia[0] == 0 && p->inertia[3] == 0 && p->inertia[5] == 0 ? ", a point mass" : "");
}

const char *cdd_payload_source_name(int source)
{
	switch (source) {
	case CDD_PAYLOAD_PRESET: return "preset";
	case CDD_PAYLOAD_COMMANDED: return "commanded";
	case CDD_PAYLOAD_IDENTIFIED: return "identified";
	default: return "none";
	}
}

static const char *cmd_reason(int code)
{
	switch (code) {
	case CDD_CMD_OK: return "ok";
	case CDD_CMD_EMOVING: return "refused: robot moving";
	case CDD_CMD_ECONTACT: return "refused: contact active";
	case CDD_CMD_ESTATE: return "refused: daemon not RUNNING (sensor or joint data not valid)";
	case CDD_CMD_EBUSY: return "refused: a tare or identify_payload window is in progress";
	case CDD_CMD_EINVAL: return "refused: invalid target";
	case CDD_CMD_ERESIDUAL: return "refused: joint residuals indicate an external force";
	case CDD_CMD_ECHANGED: return "refused: the load changed during the tare";
	default: return "failed";
	}
}

/* An identify_payload window: the pose joins the series (or starts a new
 * one), the payload the series gives is checked, prepared here and handed
 * to the loop, which puts it in the model at a tick boundary and answers. */
static void handle_identification(cdd_pub *P, const cdd_tare_result *t)
{
	int64_t tn = P->have_last ? P->last.t_ns : 0;
	if (!t->add || P->id_nposes >= CDD_ID_POSES)
		P->id_nposes = 0;
	double *q = P->id_q[P->id_nposes];
	cd_payload_pose *pose = &P->id_poses[P->id_nposes++];
	memcpy(q, t->mean_q, sizeof P->id_q[0]);
	pose->q = q;
	memcpy(pose->wrench, t->mean_w, sizeof pose->wrench);
	cd_payload p;
	cd_payload_fit fit;
	char why[200], reason[400];
	int link = cd_model_payload_link(P->model);
	if (cd_payload_identify(P->model, P->aux_ws, link, P->id_poses, P->id_nposes, &p, &fit, why, sizeof why) != 0) {
		snprintf(reason, sizeof reason, "failed: %s", why);
		answer(P, tn, t->seq, false, reason);
		return;
	}
	cdd_command c;
	memset(&c, 0, sizeof c);
	c.seq = t->seq;
	c.kind = CDD_CMD_PAYLOAD;
	c.sensor = -1;
	c.source = CDD_PAYLOAD_IDENTIFIED;
	if (cd_payload_prepare(P->model, &p, &c.payload, why, sizeof why) != 0) {
		snprintf(reason, sizeof reason, "refused: identified %.3f kg at [%.3f, %.3f, %.3f] m: %s", p.mass,
			 p.com[0], p.com[1], p.com[2], why);
		answer(P, tn, t->seq, false, reason);
		P->id_nposes = 0;
		return;
	}
	/* The ack reports the payload and how well the poses fixed it. */
	cdd_pending *pd = &P->pending[(uint64_t)t->seq % CDD_PENDING];
	if (pd->id == t->seq) {
		cdd_payload_ack_values(P->model, &p, "", &pd->values);
		size_t l = strlen(pd->values.text);
		snprintf(pd->values.text + l, sizeof pd->values.text - l,
			 " from %d pose%s (gravity directions %.0f deg apart; %s; fit %.3f N, %.4f N m)", fit.poses,
			 fit.poses == 1 ? "" : "s", fit.spread_deg,
			 fit.com_observable ? "every axis observed" : "com along gravity not observed: nearest the link origin",
			 fit.force_rms, fit.moment_rms);
	}
	if (cdd_ring_push(&P->L->cmd, &c) != 0)
		answer(P, tn, t->seq, false, "failed: command queue full");
	snprintf(P->log_note, sizeof P->log_note, "payload identified from %d pose(s): %.4f kg at [%.4f %.4f %.4f] m",
		 fit.poses, p.mass, p.com[0], p.com[1], p.com[2]);
	if (P->verbose)
		fprintf(stderr, "contactd: %s\n", P->log_note);
}

static void handle_tare_results(cdd_pub *P)
{
	cdd_tare_result t;
	while (cdd_ring_pop(&P->L->tare, &t) == 0) {
		double exp_w[6];
		int64_t tn = P->have_last ? P->last.t_ns : 0;
		if (t.identify) {
			handle_identification(P, &t);
			continue;
		}
		/* The load the sensor carried includes the payload in the model
		 * during the window. */
		cd_payload_prepared pp;
		if (cd_payload_prepare(P->model, t.payload.mass > 0 ? &t.payload : NULL, &pp, NULL, 0) == 0)
			cd_ws_apply_payload(P->aux_ws, &pp);
		if (cd_sensor_rest_reading(P->model, P->aux_ws, t.mean_q, t.sensor, exp_w) != 0) {
			snprintf(P->log_note, sizeof P->log_note, "tare of %s: cannot predict its reading",
				 cd_model_sensor_name(P->model, t.sensor));
			if (t.seq >= 0 && t.last)
				answer(P, tn, t.seq, false, "failed: cannot predict the sensor's load from the model");
			continue;
		}
		cdd_command c;
		memset(&c, 0, sizeof c);
		c.seq = t.seq;
		c.kind = CDD_CMD_SET_OFFSET;
		c.sensor = t.sensor;
		for (int k = 0; k < 6; k++)
			c.offset[k] = exp_w[k] - t.mean_w[k];
		if (cdd_ring_push(&P->L->cmd, &c) != 0) {
			if (t.seq >= 0 && t.last)
				answer(P, tn, t.seq, false, "failed: command queue full");
			continue;
		}
		P->bias_source[t.sensor] = t.seq >= 0 ? "tare" : "auto";
		snprintf(P->log_note, sizeof P->log_note,
			 "%s bias of %s from %lld samples at rest: correction [%.3f %.3f %.3f N, %.4f %.4f %.4f Nm]",
			 t.seq >= 0 ? "tare" : "auto", cd_model_sensor_name(P->model, t.sensor),
			 (long long)t.samples, c.offset[0], c.offset[1], c.offset[2], c.offset[3],
			 c.offset[4], c.offset[5]);
		if (P->verbose)
			fprintf(stderr, "contactd: %s\n", P->log_note);
		if (t.seq >= 0 && t.last)
			answer(P, tn, t.seq, true, "ok: bias measured at rest");
		if (t.seq == CDD_SEQ_AUTO && P->auto_bias_left > 0)
			P->auto_bias_left--;
	}
}

/* One event from the loop. */
static void handle_event(cdd_pub *P, const cdd_event *e)
{
	switch (e->kind) {
	case CDD_EV_TRANSITION:
		publish_transition(P, e);
		publish_event(P, e);
		break;
	case CDD_EV_ONSET:
	case CDD_EV_RELEASE:
	case CDD_EV_SUSPENDED:
		publish_event(P, e);
		break;
	case CDD_EV_COMMAND:
		if (e->u.cmd.id == CDD_SEQ_AUTO) {
			/* Refused or interrupted: try again at rest, half a second later. */
			P->auto_bias_started = false;
			P->auto_retry_t_ns = e->t_ns + 500000000LL;
			snprintf(P->log_note, sizeof P->log_note, "auto bias postponed: %s", cmd_reason(e->u.cmd.code));
			if (P->verbose)
				fprintf(stderr, "contactd: %s\n", P->log_note);
		} else {
			answer(P, e->t_ns, e->u.cmd.id, e->u.cmd.code == CDD_CMD_OK, cmd_reason(e->u.cmd.code));
		}
		break;
	default:
		break;
	}
}

/* Events up to tick `upto` (INT64_MAX: all), so each goes out before the
 * record of its tick. */
static void consume_events(cdd_pub *P, int64_t upto)
{
	const cdd_event *e;
	while ((e = cdd_ring_peek(&P->L->ev)) != NULL && e->tick <= upto) {
		handle_event(P, e);
		cdd_ring_release(&P->L->ev);
	}
}

int cdd_pub_consume(cdd_pub *P)
{
	int n = 0;
	const cdd_record *r;
	while ((r = cdd_ring_peek(&P->L->ring)) != NULL) {
		consume_events(P, r->tick);
		P->records++;
		if (r->wake_ns || r->compute_ns) {
			cdd_hist_add(&P->wake, r->wake_ns);
			cdd_hist_add(&P->compute, r->compute_ns);
		}
		memcpy(&P->last, r, offsetof(cdd_record, out));
		P->have_last = true;
		P->state = r->state;
		if (r->stepped)
			publish_residual(P, r);
		/* The heartbeat: whatever the state, so silence means trouble. */
		const bool beat = r->tick % P->contacts_decim == 0;
		if (r->contacts_active || r->contacts_changed || beat) {
			const cdd_streams *st = &P->streams;
			bool json = P->jsonl &&
				    ((st->contacts && (r->contacts_changed ||
						       (r->contacts_active && r->tick % st->contacts == 0))) ||
				     (st->heartbeat && beat));
			publish_contacts(P, r, json);
		}
		if (P->last_status_t_ns == INT64_MIN || r->t_ns - P->last_status_t_ns >= P->status_period_ns) {
			cdd_pub_status(P, r->t_ns, CDD_STATUS_PERIODIC);
			P->last_status_t_ns = r->t_ns;
		}
		/* Start-up auto bias: once the daemon is RUNNING and the robot is at rest. */
		if (P->auto_bias_pending && !P->auto_bias_started && r->state == CDD_STATE_RUNNING &&
		    r->t_ns >= P->auto_retry_t_ns) {
			int still = 1;
			for (int j = 0; j < P->L->njoints; j++)
				if (fabs(r->in.qd[j]) > P->cfg->ft_bias.max_qd)
					still = 0;
			if (still) {
				cdd_command c;
				memset(&c, 0, sizeof c);
				c.seq = CDD_SEQ_AUTO;
				c.kind = CDD_CMD_TARE;
				c.sensor = -1;
				if (cdd_ring_push(&P->L->cmd, &c) == 0) {
					P->auto_bias_started = true;
					P->auto_bias_left = P->L->nsensors;
				}
			}
		}
		cdd_ring_release(&P->L->ring);
		n++;
	}
	/* Events whose records were dropped (ring full) still go out. */
	consume_events(P, INT64_MAX);
	handle_tare_results(P);
	if (P->auto_bias_started && P->auto_bias_left == 0)
		P->auto_bias_pending = false;
	return n;
}

void cdd_pub_jsonl_header(cdd_pub *P, const char *config, const char *log)
{
	if (!P->jsonl)
		return;
	char *jn[CD_MAX_JOINTS], *sn[CD_MAX_SENSORS], *gn[CD_MAX_SEGMENTS];
	int ng = cd_model_segment_count(P->model);
	if (ng > CD_MAX_SEGMENTS)
		ng = CD_MAX_SEGMENTS;
	for (int j = 0; j < P->L->njoints; j++)
		jn[j] = (char *)cd_model_joint_name(P->model, j);
	for (int s = 0; s < P->L->nsensors; s++)
		sn[s] = (char *)cd_model_sensor_name(P->model, s);
	for (int g = 0; g < ng; g++)
		gn[g] = (char *)cd_model_segment_name(P->model, g);
	char streams[160];
	cdd_streams_text(&P->streams, streams, sizeof streams);
	cdd_jw w;
	cdd_jw_begin(&w, P->jbuf, P->jcap);
	cdd_jw_lit(&w, "{\"type\":\"header\",\"format\":\"contactd-jsonl\",\"version\":2,\"config\":");
	cdd_jw_str(&w, config ? config : "");
	cdd_jw_lit(&w, ",\"log\":");
	cdd_jw_str(&w, log ? log : "");
	cdd_jw_lit(&w, ",\"rate_hz\":");
	cdd_jw_num(&w, P->L->rate_hz);
	cdd_jw_lit(&w, ",\"streams\":");
	cdd_jw_str(&w, streams);
	cdd_jw_lit(&w, ",\"joints\":");
	cdd_jw_strs(&w, jn, P->L->njoints);
	cdd_jw_lit(&w, ",\"sensors\":");
	cdd_jw_strs(&w, sn, P->L->nsensors);
	cdd_jw_lit(&w, ",\"segments\":");
	cdd_jw_strs(&w, gn, ng);
	jend(P, &w);
}
