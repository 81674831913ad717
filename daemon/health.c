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

static void make_transition(cdd_health *h, int to, int cause, int index,
			    int64_t age, int64_t tick, cdd_health_out *out)
{
	cdd_transition *t = &out->tr;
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
	int bad_joint = -1, bad_cause = 0;
	int64_t bad_age = -1;
	for (int j = 0; j < c->njoints; j++) {
		int ok = 1;
		if (!in->joint_finite[j]) {
			ok = 0;
			if (bad_joint < 0) {
				bad_joint = j;
				bad_cause = CDD_CAUSE_JOINT_NONFINITE;
				bad_age = in->joint_age_ns[j];
			}
		} else if (!age_ok(in->joint_age_ns[j], c->joint_max_age_ns[j])) {
			ok = 0;
			if (bad_joint < 0) {
				bad_joint = j;
				bad_cause = CDD_CAUSE_JOINT_STALE;
				bad_age = in->joint_age_ns[j];
			}
		}
		h->joint_valid[j] = (uint8_t)ok;
	}
	h->joint_run = bad_joint < 0 ? h->joint_run + 1 : 0;

	/* Sensors: validity with settling; remember the first newly bad one. */
	int new_bad = -1, new_cause = 0, all_valid = 1, first_invalid = -1;
	int64_t new_age = -1;
	/* Settling matters only while the observer runs through a gap; leaving INIT
	 * or FAULT resets it, so fresh data is enough there. */
	int64_t settle = (h->state == CDD_STATE_INIT || h->state == CDD_STATE_FAULT)
			 ? c->recover_ticks : c->sensor_settle_ticks;
	for (int s = 0; s < c->nsensors; s++) {
		int fin = in->sensor_finite[s];
		int fresh = fin && age_ok(in->sensor_age_ns[s], c->sensor_max_age_ns[s]);
		if (fresh) {
			h->sensor_run[s]++;
			if (h->sensor_run[s] >= settle) {
				h->sensor_valid[s] = 1;
				h->sensor_reported[s] = 0;
			}
		} else {
			h->sensor_run[s] = 0;
			h->sensor_valid[s] = 0;
			if (!h->sensor_reported[s] && new_bad < 0) {
				new_bad = s;
				new_cause = fin ? CDD_CAUSE_SENSOR_STALE : CDD_CAUSE_SENSOR_NONFINITE;
				new_age = in->sensor_age_ns[s];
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
			if (h->ticks >= c->init_timeout_ticks)
				make_transition(h, CDD_STATE_FAULT, CDD_CAUSE_NO_JOINT_DATA,
						bad_joint, bad_age, tick, out);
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
			h->sensor_reported[first_invalid] = 1;
			out->reset_observer = 1;
		}
		break;
	case CDD_STATE_RUNNING:
	case CDD_STATE_DEGRADED:
		if (bad_joint >= 0) {
			make_transition(h, CDD_STATE_FAULT, bad_cause, bad_joint, bad_age, tick, out);
			break;
		}
		if (new_bad >= 0) {
			/* A newly stale sensor is announced even when already DEGRADED. */
			make_transition(h, CDD_STATE_DEGRADED, new_cause, new_bad, new_age, tick, out);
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
	char tmp[16], age[48];
	if (tr->age_ns < 0)
		snprintf(age, sizeof age, "never received");
	else
		snprintf(age, sizeof age, "age %lld us", (long long)(tr->age_ns / 1000));
	switch (tr->cause) {
	case CDD_CAUSE_STARTED:
		snprintf(buf, len, "all joint and sensor data fresh");
		break;
	case CDD_CAUSE_STARTED_DEGRADED:
		snprintf(buf, len, "joints fresh; sensor %s not (%s)",
			 nm(sn, tr->index, tmp, sizeof tmp), age);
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
	default:
		snprintf(buf, len, "none");
		break;
	}
}
