/* A malloc-family interposer for the allocation-free proofs: while
 * cdd_test_count_allocs is set, every call is counted; with
 * cdd_test_fail_after >= 0, malloc and realloc fail once that many more have
 * succeeded (and go on failing until it is set back to -1). */
#include <stddef.h>
#include "suites.h"

#include "tests/common/alloc_hooks.h"

volatile int cdd_test_count_allocs;
volatile long cdd_test_allocs;
volatile long cdd_test_fail_after = -1;

#ifdef CD_TEST_SANITIZED
/* The sanitizer's allocator cannot be made to fail: no failure injection. */
const int cdd_test_can_fail_allocs = 0;
CD_TEST_ALLOC_HOOKS(if (cdd_test_count_allocs) cdd_test_allocs++, if (cdd_test_count_allocs) cdd_test_allocs++)
#else
const int cdd_test_can_fail_allocs = 1;

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

/* Failure injection: the cdd_test_fail_after-th allocation from now fails. */
static int fail_now(void)
{
	if (cdd_test_fail_after < 0)
		return 0;
	if (cdd_test_fail_after == 0)
		return 1;
	cdd_test_fail_after--;
	return 0;
}

void *malloc(size_t n)
{
	if (cdd_test_count_allocs)
		cdd_test_allocs++;
	if (fail_now())
		return NULL;
	return __libc_malloc(n);
}

void *calloc(size_t a, size_t b)
{
	if (cdd_test_count_allocs)
		cdd_test_allocs++;
	return __libc_calloc(a, b);
}

void *realloc(void *p, size_t n)
{
	if (cdd_test_count_allocs)
		cdd_test_allocs++;
	if (fail_now())
		return NULL;
	return __libc_realloc(p, n);
}

int posix_memalign(void **out, size_t align, size_t n)
{
	if (cdd_test_count_allocs)
		cdd_test_allocs++;
	void *p = __libc_memalign(align, n);
	if (!p)
		return 12;
	*out = p;
	return 0;
}

void free(void *p)
{
	if (cdd_test_count_allocs && p)
		cdd_test_allocs++;
	__libc_free(p);
}
#endif
