/* The daemon layer's Check suites (one per file). */
#ifndef CONTACTD_TEST_DAEMON_SUITES_H
#define CONTACTD_TEST_DAEMON_SUITES_H
#include <check.h>
Suite *suite_ring(void);
Suite *suite_hist(void);
Suite *suite_health(void);
Suite *suite_config(void);
Suite *suite_replay(void);
Suite *suite_notify(void);
Suite *suite_scenario(void);
Suite *suite_commands(void);
Suite *suite_rt(void);
Suite *suite_badsensor(void);
Suite *suite_events(void);
Suite *suite_logs(void);
Suite *suite_lcmcheck(void);
Suite *suite_fuzz(void);
Suite *suite_outputs(void);
Suite *suite_files(void);
/* Allocation counter shared by the tests (test_alloc.c). */
extern volatile int cdd_test_count_allocs;
extern volatile long cdd_test_allocs;
extern volatile long cdd_test_fail_after;
#endif
