/*
 * tests/unit/tune/test_tune.cpp - contactd-tune checked on simulated logs
 * with ground truth: its predicted false-alarm rates and latencies against
 * what replays of the same logs with its proposal measure
 * (tests/unit/tune/check_tune.py does the work and says what it checks).
 */
#include <cstdio>
#include <cstdlib>

#include <check.h>

START_TEST(t_tune_predictions_match_replays)
{
    int rc = system("python3 tests/unit/tune/check_tune.py build/test-tune");
    ck_assert_msg(rc == 0, "check_tune.py failed (status %d), see its output above", rc);
}
END_TEST

/* Bad input is refused with one line of why and a non-zero status. */
START_TEST(t_tune_bad_input)
{
    ck_assert_int_ne(system("build/bin/contactd-tune --config config/rig.yaml > /dev/null 2>&1"), 0);
    ck_assert_int_ne(system("build/bin/contactd-tune --config config/rig.yaml --free /nonexistent.lcm "
                            "> /dev/null 2>&1"), 0);
    ck_assert_int_ne(system("build/bin/contactd-tune --config config/rig.yaml --free x.lcm --gains 0,-1 "
                            "> /dev/null 2>&1"), 0);
}
END_TEST

extern "C" Suite *suite_tune(void)
{
    Suite *s = suite_create("tune");
    TCase *tc = tcase_create("tune");
    tcase_set_timeout(tc, 900);
    tcase_add_test(tc, t_tune_bad_input);
    tcase_add_test(tc, t_tune_predictions_match_replays);
    suite_add_tcase(s, tc);
    return s;
}
