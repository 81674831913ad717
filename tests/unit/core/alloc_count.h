/*
 * tests/unit/core/alloc_count.h - heap allocation counter for the core tests.
 *
 * test_geometry.cpp replaces malloc, calloc, realloc and the aligned
 * allocators of the whole test runner with counting wrappers around glibc's
 * own (__libc_*). operator new and Eigen's allocator end up in these too, so
 * a region that performs any heap allocation, in our code, Eigen or libccd,
 * moves the counter.
 */
#ifndef CONTACTD_TEST_ALLOC_COUNT_H
#define CONTACTD_TEST_ALLOC_COUNT_H

#ifdef __cplusplus
extern "C" {
#endif

/* Allocation calls made by this process so far (all threads). */
long cd_test_alloc_count(void);

#ifdef __cplusplus
}
#endif
#endif
