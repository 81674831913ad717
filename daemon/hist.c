/* Log-linear histogram: see hist.h. */
#include "daemon/hist.h"

#include <string.h>

void cdd_hist_reset(cdd_hist *h)
{
	memset(h, 0, sizeof(*h));
	h->min = INT64_MAX;
	h->max = 0;
}

int cdd_hist_index(int64_t ns)
{
	if (ns < CDD_HIST_LINEAR)
		return ns < 0 ? 0 : (int)ns;
	uint64_t v = (uint64_t)ns;
	int e = 63 - __builtin_clzll(v);             /* 6 .. 62 */
	int sub = (int)((v >> (e - 5)) & (CDD_HIST_SUB - 1));
	return CDD_HIST_LINEAR + (e - 6) * CDD_HIST_SUB + sub;
}

int64_t cdd_hist_upper(int idx)
{
	if (idx < CDD_HIST_LINEAR)
		return idx;
	int e = (idx - CDD_HIST_LINEAR) / CDD_HIST_SUB + 6;
	int sub = (idx - CDD_HIST_LINEAR) % CDD_HIST_SUB;
	uint64_t lo = ((uint64_t)(CDD_HIST_SUB + sub)) << (e - 5);
	return (int64_t)(lo + (1ull << (e - 5)) - 1);
}

void cdd_hist_add(cdd_hist *h, int64_t ns)
{
	if (ns < 0)
		ns = 0;
	h->bucket[cdd_hist_index(ns)]++;
	h->count++;
	h->sum += (uint64_t)ns;
	if (ns < h->min)
		h->min = ns;
	if (ns > h->max)
		h->max = ns;
}

int64_t cdd_hist_quantile(const cdd_hist *h, double q)
{
	if (h->count == 0)
		return 0;
	if (q <= 0)
		return h->min;
	if (q > 1)
		q = 1;
	uint64_t rank = (uint64_t)(q * (double)h->count);
	if ((double)rank < q * (double)h->count)
		rank++;
	if (rank < 1)
		rank = 1;
	uint64_t seen = 0;
	for (int i = 0; i < CDD_HIST_BUCKETS; i++) {
		seen += h->bucket[i];
		if (seen >= rank) {
			int64_t up = cdd_hist_upper(i);
			return up > h->max ? h->max : up;
		}
	}
	return h->max;
}
