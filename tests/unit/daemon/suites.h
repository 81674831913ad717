/* Shared by the daemon layer's Check suites (one per test_<name>.c). */
#ifndef CONTACTD_TEST_DAEMON_SUITES_H
#define CONTACTD_TEST_DAEMON_SUITES_H
#include <check.h>
/* Allocation counter shared by the tests (alloc.c). */
extern volatile int cdd_test_count_allocs;
extern volatile long cdd_test_allocs;
extern volatile long cdd_test_fail_after;
/* 0 where allocations cannot be made to fail (under a sanitizer). */
extern const int cdd_test_can_fail_allocs;
#endif
