/*
 * tests/unit/core/test_pinocchio.cpp - contactd-model's dynamics output against
 * Pinocchio (an independent rigid-body library, PyPI `pin`, installed by
 * scripts/install-deps.sh): tests/unit/core/pinocchio_check.py does the
 * comparison and exits non-zero on a mismatch or when Pinocchio is missing.
 */
#include <cstdio>
#include <cstdlib>
#include <sys/wait.h>

#include <check.h>

START_TEST(t_contactd_model_vs_pinocchio)
{
    const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
    char cmd[512];
    snprintf(cmd, sizeof cmd, "%s tests/unit/core/pinocchio_check.py build/bin/contactd-model config/rig.yaml", py);
    fflush(stdout);
    int st = system(cmd);
    ck_assert_msg(st != -1 && WIFEXITED(st), "could not run: %s", cmd);
    ck_assert_msg(WEXITSTATUS(st) == 0, "pinocchio_check exited %d (2: pinocchio missing, 1: mismatch)",
                  WEXITSTATUS(st));
}
END_TEST

extern "C" Suite *suite_pinocchio(void)
{
    Suite *s = suite_create("pinocchio");
    TCase *tc = tcase_create("external");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, t_contactd_model_vs_pinocchio);
    suite_add_tcase(s, tc);
    return s;
}
