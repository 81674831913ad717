/* Latency histogram: quantiles against the exact order statistics of the same
 * samples (sorted), within the documented bucket resolution. */
#include <stdlib.h>
#include "daemon/hist.h"
#include "suites.h"

static int cmp(const void *a, const void *b)
{
	int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
	return (x > y) - (x < y);
}

START_TEST(t_quantiles)
{
	enum { N = 20000 };
	static int64_t v[N];
	static cdd_hist h;
	cdd_hist_reset(&h);
	srand(7);
	for (int i = 0; i < N; i++) {
		/* A long-tailed mixture, like wake-up latency. */
		int64_t x = 2000 + rand() % 3000;
		if (i % 100 == 0)
			x += rand() % 200000;
		v[i] = x;
		cdd_hist_add(&h, x);
	}
	qsort(v, N, sizeof v[0], cmp);
	double qs[] = { 0.5, 0.9, 0.99, 0.999 };
	for (int k = 0; k < 4; k++) {
		size_t rank = (size_t)(qs[k] * N + 0.999999);
		int64_t exact = v[rank - 1];
		int64_t got = cdd_hist_quantile(&h, qs[k]);
		ck_assert_msg(got >= exact && got <= exact + exact / 32 + 1,
			      "q=%g: histogram %lld, exact %lld", qs[k], (long long)got, (long long)exact);
	}
	ck_assert_int_eq(h.max, v[N - 1]);
	ck_assert_int_eq(h.min, v[0]);
	ck_assert_int_eq(cdd_hist_quantile(&h, 1.0), v[N - 1]);
}
END_TEST

START_TEST(t_bucket_edges)
{
	/* Every value lies in a bucket whose upper edge is >= it and within 1/32. */
	for (int64_t x = 0; x < 5000000; x += 997) {
		int i = cdd_hist_index(x);
		int64_t up = cdd_hist_upper(i);
		ck_assert(up >= x);
		ck_assert(up - x <= x / 32 + 1);
		if (i > 0)
			ck_assert(cdd_hist_upper(i - 1) < x);
	}
}
END_TEST

Suite *suite_hist(void)
{
	Suite *s = suite_create("hist");
	TCase *tc = tcase_create("hist");
	tcase_add_test(tc, t_quantiles);
	tcase_add_test(tc, t_bucket_edges);
	suite_add_tcase(s, tc);
	return s;
}
