/* The cross-check of nested sensors: see cross_check.h. */
#include "daemon/cross_check.h"

#include <math.h>
#include <stdbool.h>

void cdd_cross_check_init(cdd_cross_check *x, const cd_model *m, int64_t period_ns)
{
	x->nsensors = cd_model_sensor_count(m);
	x->lag_ns = period_ns;
	/* The detection residuals' memory: two time constants of the slowest
	 * detection gain, in ticks (13 at 8 kHz and 1500/s). */
	double k = INFINITY;
	for (int c = 0; c < cd_model_coord_count(m); c++)
		if (cd_model_detect_gain(m, c) > 0 && cd_model_detect_gain(m, c) < k)
			k = cd_model_detect_gain(m, c);
	double ticks = isfinite(k) && period_ns > 0 ? ceil(2.0 / (k * (double)period_ns * 1e-9)) : 16.0;
	x->memory_ticks = ticks > 10000 ? 10000 : (int)ticks;
	for (int s = 0; s < x->nsensors && s < CD_MAX_SENSORS; s++) {
		int p = cd_model_sensor_parent(m, s);
		x->run[s] = 0;
		x->behind[s] = 0;
		x->pending[s] = 0;
		x->parent[s] = p >= 0 && cd_model_sensor_dof(m, s) == 6 && cd_model_sensor_dof(m, p) == 6 ? p : -1;
	}
}

/* max(|f| / fl, |m about o| / ml) of a wrench [f; m about the base origin]. */
static double level(const double w[6], const double o[3], double fl, double ml)
{
	const double f[3] = { w[0], w[1], w[2] };
	const double m[3] = { w[3] - (o[1] * f[2] - o[2] * f[1]), w[4] - (o[2] * f[0] - o[0] * f[2]),
			      w[5] - (o[0] * f[1] - o[1] * f[0]) };
	double lf = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) / fl;
	double lm = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) / ml;
	return lf > lm ? lf : lm;
}

uint32_t cdd_cross_check_step(cdd_cross_check *x, const cd_output *out, const double (*thresholds)[4],
			      const int64_t *stamp, uint32_t *held)
{
	uint32_t unseen = 0;
	*held = 0;
	for (int s = 0; s < x->nsensors && s < CD_MAX_SENSORS; s++) {
		const int p = x->parent[s];
		if (p < 0 || s >= out->contacts.nsegments || p >= out->contacts.nsegments)
			continue;
		/* The parent's newest sample older than s's by more than a period:
		 * its residuals lag s's by that much, for the residuals' memory
		 * after it has caught up. */
		const int64_t ahead = stamp[s] > 0 && stamp[p] > 0 ? stamp[s] - stamp[p] : 0;
		if (ahead > x->lag_ns) {
			int64_t lag_ticks = x->lag_ns > 0 ? ahead / x->lag_ns : 0;
			int64_t b = lag_ticks + x->memory_ticks;
			if (b > x->behind[s])
				x->behind[s] = b > 1000000 ? 1000000 : (int32_t)b;
		} else if (x->behind[s] > 0) {
			x->behind[s]--;
		}
		/* A load the joint residuals carry is on the robot: not a reading alone. */
		if (out->contacts.joint_significant) {
			x->run[s] = 0;
			x->pending[s] = 0;
			continue;
		}
		const double *ws = out->contacts.contact[s].wrench_detect;
		const double *wp = out->contacts.contact[p].wrench_detect;
		const double *ts = thresholds[s], *tp = thresholds[p];
		double sum[6];
		for (int k = 0; k < 6; k++)
			sum[k] = ws[k] + wp[k];
		/* Either segment at its detection level, the two together at
		 * nothing p would keep a contact on. */
		const bool would_detect =
		    level(ws, out->sensor_p[s], ts[0], ts[2]) >= 1.0 || level(wp, out->sensor_p[p], tp[0], tp[2]) >= 1.0;
		const bool seen = level(sum, out->sensor_p[p], tp[1], tp[3]) >= 1.0;
		if (would_detect && seen) {
			x->run[s] = 0;
			x->pending[s] = 0;
			continue;
		}
		if (x->behind[s] > 0) {
			/* The parent lags: nothing counts yet. What looked unseen is
			 * held until the parent has caught up; seen by then, it was
			 * the lag, else it is s's own. */
			x->pending[s] |= would_detect;
			if (x->pending[s])
				*held |= 1u << s;
			continue;
		}
		if (x->pending[s]) {
			x->pending[s] = 0;
			x->run[s] = 2;
			unseen |= 1u << s;
			continue;
		}
		if (!would_detect) {
			x->run[s] = 0;
			continue;
		}
		/* Two such ticks in a row: a detector needs two ticks above its
		 * level too, and the parent's view of a sudden real load may lag
		 * a tick behind (the joint torques change with it). */
		if (x->run[s] < 2)
			x->run[s]++;
		if (x->run[s] >= 2)
			unseen |= 1u << s;
		else
			*held |= 1u << s;
	}
	return unseen;
}
