/* Health state machine: see health.h. */
#include "daemon/health.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

int cdd_health_init(cdd_health *h, const cdd_health_cfg *cfg)
{
	memset(h, 0, sizeof(*h));
	if (cfg->njoints < 0 || cfg->njoints > CD_MAX_JOINTS ||
	    cfg->nsensors < 0 || cfg->nsensors > CD_MAX_SENSORS ||
	    cfg->recover_ticks < 1 || cfg->sensor_settle_ticks < 1 ||
	    cfg->init_grace_ticks < 0 || cfg->init_timeout_ticks < 1)
		return -EINVAL;
	h->cfg = *cfg;
	h->state = CDD_STATE_INIT;
	h->last.index = -1;
	h->last.age_ns = -1;
	return 0;
}

static int age_ok(int64_t age, int64_t max)
{
	return age >= 0 && age <= max;
}

/* What is wrong with one sample (CDD_PROB_*), checks in order of severity. */
static int problem_of(int finite, int dev_problem, int64_t age, int64_t max)
{
	if (!finite)
		return CDD_PROB_NONFINITE;
	if (dev_problem)
		return dev_problem;
	if (age == CDD_AGE_FUTURE)
		return CDD_PROB_FUTURE;
	if (!age_ok(age, max))
		return CDD_PROB_STALE;
	return CDD_PROB_NONE;
}

static int cause_of(int problem, int sensor)
{
	switch (problem) {
	case CDD_PROB_NONFINITE: return sensor ? CDD_CAUSE_SENSOR_NONFINITE : CDD_CAUSE_JOINT_NONFINITE;
	case CDD_PROB_STALE: return sensor ? CDD_CAUSE_SENSOR_STALE : CDD_CAUSE_JOINT_STALE;
	default: return sensor ? CDD_CAUSE_SENSOR_FAULT : CDD_CAUSE_JOINT_FAULT;
	}
}

int cdd_problem_of_dev(int p)
{
	switch (p) {
	case 0: return CDD_PROB_NONE;
	case 1: return CDD_PROB_FAULT_BITS;
	case 2: return CDD_PROB_SATURATED;
	case 3: return CDD_PROB_STUCK;
	case 4: return CDD_PROB_PV;
	case 5: return CDD_PROB_EMCY;
	case 6: return CDD_PROB_NMT;
	case 7: return CDD_PROB_HEARTBEAT;
	case 8: return CDD_PROB_OVER_RANGE;
	default: return CDD_PROB_FAULT_BITS;
	}
}

void cdd_problem_text(int problem, uint32_t bits, char *buf, size_t len)
{
	switch (problem) {
	case CDD_PROB_NONE: snprintf(buf, len, "%s", ""); break;
	case CDD_PROB_STALE: snprintf(buf, len, "stale"); break;
	case CDD_PROB_NONFINITE: snprintf(buf, len, "non-finite"); break;
	case CDD_PROB_FUTURE: snprintf(buf, len, "stamped in the future"); break;
	case CDD_PROB_FAULT_BITS: snprintf(buf, len, "fault bits 0x%02x", (unsigned)bits); break;
	case CDD_PROB_SATURATED: snprintf(buf, len, "saturated"); break;
	case CDD_PROB_STUCK: snprintf(buf, len, "stuck"); break;
	case CDD_PROB_PV: snprintf(buf, len, "position/velocity disagree"); break;
	case CDD_PROB_SETTLING: snprintf(buf, len, "settling"); break;
	case CDD_PROB_EMCY:
		snprintf(buf, len, "EMCY 0x%04x (error register 0x%02x)", (unsigned)(bits >> 8) & 0xFFFF,
			 (unsigned)bits & 0xFF);
		break;
	case CDD_PROB_NMT:
		snprintf(buf, len, "not operational (NMT state %s)",
			 bits == 0 ? "boot-up" : bits == 4 ? "stopped" : bits == 127 ? "pre-operational" : "unknown");
		break;
	case CDD_PROB_HEARTBEAT: snprintf(buf, len, "heartbeat lost"); break;
	case CDD_PROB_OVER_RANGE: snprintf(buf, len, "beyond its rated range"); break;
	case CDD_PROB_UNSEEN: snprintf(buf, len, "not seen by the sensor above it"); break;
	default: snprintf(buf, len, "problem %d", problem); break;
	}
}

static void make_transition(cdd_health *h, int to, int cause, int index,
			    int64_t age, int64_t tick, cdd_health_out *out)
{
	cdd_transition *t = &out->tr;
	memset(t, 0, sizeof *t);
	t->from = h->state;
	t->to = (int8_t)to;
	t->cause = (int8_t)cause;
	t->index = (int16_t)index;
	t->age_ns = age;
	t->tick = tick;
	out->transition = 1;
	h->state = (int8_t)to;
	h->transitions++;
	h->last = *t;
}

void cdd_health_update(cdd_health *h, const cdd_health_in *in, int64_t tick,
		       cdd_health_out *out)
{
	const cdd_health_cfg *c = &h->cfg;
	memset(out, 0, sizeof(*out));
	h->ticks++;

	/* Joints: the first bad one names the cause. */
	int bad_joint = -1, bad_cause = 0, bad_prob = 0;
	uint32_t bad_bits = 0;
	int64_t bad_age = -1;
	for (int j = 0; j < c->njoints; j++) {
		int p = problem_of(in->joint_finite[j], in->joint_problem[j], in->joint_age_ns[j],
				   c->joint_max_age_ns[j]);
		if (p && bad_joint < 0) {
			bad_joint = j;
			bad_cause = cause_of(p, 0);
			bad_age = in->joint_age_ns[j];
			bad_prob = p;
			bad_bits = in->joint_bits[j];
		}
		h->joint_valid[j] = (uint8_t)!p;
		h->joint_problem[j] = (uint8_t)p;
	}
	h->joint_run = bad_joint < 0 ? h->joint_run + 1 : 0;

	/* Sensors: validity with settling; remember the first newly bad one. */
	int new_bad = -1, new_cause = 0, new_prob = 0, all_valid = 1, first_invalid = -1;
	uint32_t new_bits = 0;
	int64_t new_age = -1;
	/* Settling matters only while the observer runs through a gap; leaving INIT
	 * or FAULT resets it, so fresh data is enough there. */
	int64_t settle = (h->state == CDD_STATE_INIT || h->state == CDD_STATE_FAULT)
			 ? c->recover_ticks : c->sensor_settle_ticks;
	for (int s = 0; s < c->nsensors; s++) {
		int p = problem_of(in->sensor_finite[s], in->sensor_problem[s], in->sensor_age_ns[s],
				   c->sensor_max_age_ns[s]);
		if (!p) {
			h->sensor_run[s]++;
			if (h->sensor_run[s] >= settle) {
				h->sensor_valid[s] = 1;
				h->sensor_reported[s] = 0;
			}
			h->sensor_problem[s] = h->sensor_valid[s] ? CDD_PROB_NONE : CDD_PROB_SETTLING;
		} else {
			h->sensor_run[s] = 0;
			h->sensor_valid[s] = 0;
			h->sensor_problem[s] = (uint8_t)p;
			if (!h->sensor_reported[s] && new_bad < 0) {
				new_bad = s;
				new_cause = cause_of(p, 1);
				new_age = in->sensor_age_ns[s];
				new_prob = p;
				new_bits = in->sensor_bits[s];
			}
		}
		if (!h->sensor_valid[s]) {
			all_valid = 0;
			if (first_invalid < 0)
				first_invalid = s;
		}
	}

	switch (h->state) {
	case CDD_STATE_INIT:
		if (bad_joint >= 0) {
			if (h->ticks >= c->init_timeout_ticks) {
				make_transition(h, CDD_STATE_FAULT,
						bad_prob == CDD_PROB_STALE ? CDD_CAUSE_NO_JOINT_DATA : bad_cause,
						bad_joint, bad_age, tick, out);
				out->tr.problem = (int8_t)bad_prob;
				out->tr.bits = bad_bits;
				h->last = out->tr;
			}
			break;
		}
		if (h->joint_run < c->recover_ticks)
			break;
		if (all_valid) {
			make_transition(h, CDD_STATE_RUNNING, CDD_CAUSE_STARTED, -1, -1, tick, out);
			out->reset_observer = 1;
		} else if (h->ticks >= c->init_grace_ticks) {
			make_transition(h, CDD_STATE_DEGRADED, CDD_CAUSE_STARTED_DEGRADED,
					first_invalid, in->sensor_age_ns[first_invalid], tick, out);
			out->tr.problem = (int8_t)h->sensor_problem[first_invalid];
			out->tr.bits = in->sensor_bits[first_invalid];
			h->last = out->tr;
			h->sensor_reported[first_invalid] = 1;
			out->reset_observer = 1;
		}
		break;
	case CDD_STATE_RUNNING:
	case CDD_STATE_DEGRADED:
		if (bad_joint >= 0) {
			make_transition(h, CDD_STATE_FAULT, bad_cause, bad_joint, bad_age, tick, out);
			out->tr.problem = (int8_t)bad_prob;
			out->tr.bits = bad_bits;
			h->last = out->tr;
			break;
		}
		if (new_bad >= 0) {
			/* A newly stale sensor is announced even when already DEGRADED. */
			make_transition(h, CDD_STATE_DEGRADED, new_cause, new_bad, new_age, tick, out);
			out->tr.problem = (int8_t)new_prob;
			out->tr.bits = new_bits;
			h->last = out->tr;
			h->sensor_reported[new_bad] = 1;
		} else if (h->state == CDD_STATE_DEGRADED && all_valid) {
			make_transition(h, CDD_STATE_RUNNING, CDD_CAUSE_SENSORS_RECOVERED,
					-1, -1, tick, out);
		}
		break;
	case CDD_STATE_FAULT:
		if (bad_joint < 0 && h->joint_run >= c->recover_ticks) {
			int to = all_valid ? CDD_STATE_RUNNING : CDD_STATE_DEGRADED;
			make_transition(h, to, CDD_CAUSE_JOINTS_RECOVERED,
					all_valid ? -1 : first_invalid, -1, tick, out);
			if (!all_valid)
				h->sensor_reported[first_invalid] = 1;
			out->reset_observer = 1;
		}
		break;
	default:
		break;
	}
	/* Sensors that went bad while in FAULT/INIT are announced on the way out. */
	if (h->state == CDD_STATE_FAULT || h->state == CDD_STATE_INIT) {
		for (int s = 0; s < c->nsensors; s++)
			if (!h->sensor_valid[s])
				h->sensor_reported[s] = 1;
	}
	out->run_observer = h->state == CDD_STATE_RUNNING || h->state == CDD_STATE_DEGRADED;
}

void cdd_health_fault(cdd_health *h, int cause, int index, int64_t tick,
		      cdd_health_out *out)
{
	memset(out, 0, sizeof(*out));
	if (h->state != CDD_STATE_FAULT)
		make_transition(h, CDD_STATE_FAULT, cause, index, -1, tick, out);
	h->joint_run = 0;
}

const char *cdd_state_name(int state)
{
	switch (state) {
	case CDD_STATE_INIT: return "INIT";
	case CDD_STATE_RUNNING: return "RUNNING";
	case CDD_STATE_DEGRADED: return "DEGRADED";
	case CDD_STATE_FAULT: return "FAULT";
	case CDD_STATE_STOPPED: return "STOPPED";
	default: return "UNKNOWN";
	}
}

static const char *nm(const char *const *names, int i, char *tmp, size_t len)
{
	if (names && i >= 0 && names[i])
		return names[i];
	snprintf(tmp, len, "#%d", i);
	return tmp;
}

void cdd_health_cause_text(const cdd_transition *tr, const char *const *jn,
			   const char *const *sn, char *buf, size_t len)
{
	char tmp[16], age[48], prob[48];
	if (tr->age_ns == CDD_AGE_FUTURE)
		snprintf(age, sizeof age, "stamped in the future");
	else if (tr->age_ns < 0)
		snprintf(age, sizeof age, "never received");
	else
		snprintf(age, sizeof age, "age %lld us", (long long)(tr->age_ns / 1000));
	cdd_problem_text(tr->problem, tr->bits, prob, sizeof prob);
	switch (tr->cause) {
	case CDD_CAUSE_STARTED:
		snprintf(buf, len, "all joint and sensor data fresh");
		break;
	case CDD_CAUSE_STARTED_DEGRADED:
		snprintf(buf, len, "joints fresh; sensor %s not (%s)", nm(sn, tr->index, tmp, sizeof tmp),
			 tr->problem && tr->problem != CDD_PROB_STALE ? prob : age);
		break;
	case CDD_CAUSE_SENSOR_STALE:
		snprintf(buf, len, "sensor %s stale (%s)", nm(sn, tr->index, tmp, sizeof tmp), age);
		break;
	case CDD_CAUSE_SENSOR_NONFINITE:
		snprintf(buf, len, "sensor %s non-finite", nm(sn, tr->index, tmp, sizeof tmp));
		break;
	case CDD_CAUSE_SENSORS_RECOVERED:
		snprintf(buf, len, "all sensors valid again");
		break;
	case CDD_CAUSE_JOINT_STALE:
		snprintf(buf, len, "joint %s stale (%s)", nm(jn, tr->index, tmp, sizeof tmp), age);
		break;
	case CDD_CAUSE_JOINT_NONFINITE:
		snprintf(buf, len, "joint %s non-finite", nm(jn, tr->index, tmp, sizeof tmp));
		break;
	case CDD_CAUSE_JOINTS_RECOVERED:
		if (tr->index >= 0)
			snprintf(buf, len, "joint data fresh again, observer reset; sensor %s not valid",
				 nm(sn, tr->index, tmp, sizeof tmp));
		else
			snprintf(buf, len, "joint data fresh again, observer reset");
		break;
	case CDD_CAUSE_NO_JOINT_DATA:
		snprintf(buf, len, "no joint data for joint %s within the init timeout (%s)",
			 nm(jn, tr->index, tmp, sizeof tmp), age);
		break;
	case CDD_CAUSE_STEP_ERROR:
		snprintf(buf, len, "observer step rejected its input");
		break;
	case CDD_CAUSE_SHUTDOWN:
		snprintf(buf, len, "shutdown");
		break;
	case CDD_CAUSE_SENSOR_FAULT:
		snprintf(buf, len, "sensor %s %s", nm(sn, tr->index, tmp, sizeof tmp), prob[0] ? prob : age);
		break;
	case CDD_CAUSE_JOINT_FAULT:
		snprintf(buf, len, "joint %s %s", nm(jn, tr->index, tmp, sizeof tmp), prob[0] ? prob : age);
		break;
	default:
		snprintf(buf, len, "none");
		break;
	}
}
