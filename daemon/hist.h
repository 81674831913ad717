/* Log-linear histogram of non-negative nanosecond durations (wake-up latency,
 * compute time per tick). Fixed storage inside the struct: adding a sample is a few
 * integer operations, real-time safe. Resolution: exact below 64 ns, then 32
 * sub-buckets per power of two (relative error under 3.2 %). Minimum, maximum,
 * count and sum are kept exactly.
 */
#ifndef CONTACTD_DAEMON_HIST_H
#define CONTACTD_DAEMON_HIST_H

#include <stdint.h>

#define CDD_HIST_SUB     32
#define CDD_HIST_LINEAR  64
#define CDD_HIST_BUCKETS (CDD_HIST_LINEAR + (64 - 6) * CDD_HIST_SUB)

typedef struct {
	uint64_t count;
	uint64_t sum;
	int64_t min, max;
	uint64_t bucket[CDD_HIST_BUCKETS];
} cdd_hist;

/* Empties h. */
void cdd_hist_reset(cdd_hist *h);

/* Adds one sample (negative values are counted as 0). Real-time safe. */
void cdd_hist_add(cdd_hist *h, int64_t ns);

/* The value at quantile q in [0,1] (0.5 = median): the upper edge of the bucket that
 * holds the sample of rank ceil(q*count), clamped to the exact max. 0 when empty. */
int64_t cdd_hist_quantile(const cdd_hist *h, double q);

/* Bucket index of a value and the largest value the bucket holds (for tests). */
int cdd_hist_index(int64_t ns);
int64_t cdd_hist_upper(int idx);

#endif
