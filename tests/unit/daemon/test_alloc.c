/* A malloc-family interposer for the allocation-free proofs: while
 * cdd_test_count_allocs is set, every call is counted. */
#include <stddef.h>
#include "suites.h"

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
extern void __libc_free(void *);

volatile int cdd_test_count_allocs;
volatile long cdd_test_allocs;

void *malloc(size_t n)
{
	if (cdd_test_count_allocs)
		cdd_test_allocs++;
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
