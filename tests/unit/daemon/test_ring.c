/* SPSC ring: order, capacity, drops, wrap-around, and a two-thread run in which
 * every record carries its sequence number and a checksum of its payload. */
#include <errno.h>
#include <pthread.h>
#include <stdint.h>
#include <string.h>
#include "daemon/ring.h"
#include "suites.h"

typedef struct {
	uint64_t seq;
	uint64_t payload[13];
	uint64_t sum;
} rec_t;

static void fill(rec_t *r, uint64_t seq)
{
	r->seq = seq;
	r->sum = 0;
	for (int i = 0; i < 13; i++) {
		r->payload[i] = seq * 2654435761u + (uint64_t)i;
		r->sum += r->payload[i];
	}
}

START_TEST(t_order_and_full)
{
	cdd_ring r;
	ck_assert_int_eq(cdd_ring_init(&r, 3, sizeof(rec_t)), -EINVAL);
	ck_assert_int_eq(cdd_ring_init(&r, 8, sizeof(rec_t)), 0);
	rec_t a, b;
	ck_assert_int_eq(cdd_ring_pop(&r, &b), -EAGAIN);
	for (uint64_t i = 0; i < 8; i++) {
		fill(&a, i);
		ck_assert_int_eq(cdd_ring_push(&r, &a), 0);
	}
	fill(&a, 99);
	ck_assert_int_eq(cdd_ring_push(&r, &a), -ENOSPC);
	ck_assert_uint_eq(cdd_ring_drops(&r), 1);
	ck_assert_uint_eq(cdd_ring_count(&r), 8);
	for (uint64_t i = 0; i < 8; i++) {
		ck_assert_int_eq(cdd_ring_pop(&r, &b), 0);
		ck_assert_uint_eq(b.seq, i);
	}
	ck_assert_int_eq(cdd_ring_pop(&r, &b), -EAGAIN);
	/* Wrap around many times with a changing fill level. */
	uint64_t w = 100, rd = 100;
	for (int round = 0; round < 1000; round++) {
		int n = round % 9;
		for (int k = 0; k < n; k++) {
			fill(&a, w);
			if (cdd_ring_push(&r, &a) == 0)
				w++;
		}
		int m = (round * 7) % 9;
		for (int k = 0; k < m; k++)
			if (cdd_ring_pop(&r, &b) == 0) {
				ck_assert_uint_eq(b.seq, rd);
				rd++;
			}
	}
	cdd_ring_free(&r);
}
END_TEST

#define N_STRESS 400000
static void *producer(void *p)
{
	cdd_ring *r = p;
	rec_t a;
	for (uint64_t i = 0; i < N_STRESS; i++) {
		fill(&a, i);
		rec_t *slot;
		while (!(slot = cdd_ring_reserve(r)))
			;
		*slot = a;
		cdd_ring_commit(r);
	}
	return NULL;
}

START_TEST(t_two_threads)
{
	cdd_ring r;
	ck_assert_int_eq(cdd_ring_init(&r, 64, sizeof(rec_t)), 0);
	pthread_t th;
	pthread_create(&th, NULL, producer, &r);
	uint64_t expect = 0, bad = 0;
	while (expect < N_STRESS) {
		const rec_t *x = cdd_ring_peek(&r);
		if (!x)
			continue;
		uint64_t s = 0;
		for (int i = 0; i < 13; i++)
			s += x->payload[i];
		if (x->seq != expect || s != x->sum)
			bad++;
		cdd_ring_release(&r);
		expect++;
	}
	pthread_join(th, NULL);
	ck_assert_uint_eq(bad, 0);
	ck_assert_uint_eq(cdd_ring_drops(&r), 0);
	cdd_ring_free(&r);
}
END_TEST

START_TEST(t_push_allocates_nothing)
{
	cdd_ring r;
	ck_assert_int_eq(cdd_ring_init(&r, 16, sizeof(rec_t)), 0);
	rec_t a, b;
	cdd_test_allocs = 0;
	cdd_test_count_allocs = 1;
	for (int i = 0; i < 1000; i++) {
		fill(&a, (uint64_t)i);
		cdd_ring_push(&r, &a);
		if (i % 3)
			cdd_ring_pop(&r, &b);
	}
	cdd_test_count_allocs = 0;
	ck_assert_int_eq(cdd_test_allocs, 0);
	cdd_ring_free(&r);
}
END_TEST

Suite *suite_ring(void)
{
	Suite *s = suite_create("ring");
	TCase *tc = tcase_create("ring");
	tcase_add_test(tc, t_order_and_full);
	tcase_add_test(tc, t_two_threads);
	tcase_add_test(tc, t_push_allocates_nothing);
	tcase_set_timeout(tc, 60);
	suite_add_tcase(s, tc);
	return s;
}
