/* External checks run from the runner: the cantools oracle (an independent
 * DBC implementation) against contactd-dbc, and a short smoke of each fuzzer. */
#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "suites.h"

static int run(const char *cmd)
{
	int st = system(cmd);
	if (st == -1 || !WIFEXITED(st))
		return -1;
	return WEXITSTATUS(st);
}

START_TEST(cantools_oracle)
{
	const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
	char cmd[512];
	snprintf(cmd, sizeof cmd, "%s tests/unit/drivers/cantools_oracle.py --seed 4 --dbcs 40 --frames 60", py);
	ck_assert_msg(run(cmd) == 0, "cantools oracle failed: %s", cmd);
}
END_TEST

static const char *fuzzers[] = {"fuzz_dbc", "fuzz_frame", "fuzz_candump"};

START_TEST(fuzz_smoke)
{
	const char *f = fuzzers[_i];
	char cmd[512];
	snprintf(cmd, sizeof cmd, "test -x build/bin/%s", f);
	ck_assert_msg(run(cmd) == 0, "build/bin/%s missing (make builds it with clang)", f);
	/* New inputs go to a scratch directory, never into the seed corpus. */
	snprintf(cmd, sizeof cmd,
	         "d=$(mktemp -d) && build/bin/%s -runs=2000 -seed=1 -artifact_prefix=\"$d/\" \"$d\" tests/fuzz/corpus/%s "
	         ">\"$d.log\" 2>&1; rc=$?; [ $rc -eq 0 ] || tail -20 \"$d.log\"; rm -rf \"$d\" \"$d.log\"; exit $rc",
	         f, f);
	ck_assert_msg(run(cmd) == 0, "%s smoke run failed", f);
}
END_TEST

Suite *suite_external(void)
{
	Suite *s = suite_create("external");
	TCase *tc = tcase_create("oracle");
	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, cantools_oracle);
	tcase_add_loop_test(tc, fuzz_smoke, 0, 3);
	suite_add_tcase(s, tc);
	return s;
}
