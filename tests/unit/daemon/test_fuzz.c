/* A short run of each fuzz target of the daemon's inputs on its seed corpus (`make fuzz`
 * runs them for real): the LCM decode of every project type, the
 * configuration reader, the candump loader of --replay, URDF content through
 * the model loader, the LCM reassembly on datagram sequences. A crash, a
 * leak or a failed invariant fails the test. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "suites.h"

static const struct {
	const char *name, *corpus;
	int runs;
} targets[] = {
	{ "fuzz_lcm_ack_t", "build/fuzz/fuzz_lcm_ack_t", 20000 },
	{ "fuzz_lcm_command_t", "build/fuzz/fuzz_lcm_command_t", 20000 },
	{ "fuzz_lcm_contact_t", "build/fuzz/fuzz_lcm_contact_t", 20000 },
	{ "fuzz_lcm_contacts_t", "build/fuzz/fuzz_lcm_contacts_t", 20000 },
	{ "fuzz_lcm_event_t", "build/fuzz/fuzz_lcm_event_t", 20000 },
	{ "fuzz_lcm_residual_t", "build/fuzz/fuzz_lcm_residual_t", 20000 },
	{ "fuzz_lcm_status_t", "build/fuzz/fuzz_lcm_status_t", 20000 },
	{ "fuzz_wire", "tests/fuzz/corpus/fuzz_wire", 20000 },
	{ "fuzz_candump_load", "tests/fuzz/corpus/fuzz_candump_load", 5000 },
	{ "fuzz_config", "tests/fuzz/corpus/fuzz_config", 300 },
	{ "fuzz_urdf", "tests/fuzz/corpus/fuzz_urdf", 100 },
};

static const char *bindir(void)
{
	static char dir[PATH_MAX];
	if (!dir[0]) {
		ssize_t n = readlink("/proc/self/exe", dir, sizeof dir - 1);
		if (n <= 0)
			return "build/bin";
		dir[n] = 0;
		char *s = strrchr(dir, '/');
		if (s)
			*s = 0;
	}
	return dir;
}

START_TEST(t_fuzz_smoke)
{
	char cmd[8192];
	const char *f = targets[_i].name;
	snprintf(cmd, sizeof cmd, "test -x '%s/%s'", bindir(), f);
	ck_assert_msg(system(cmd) == 0, "%s/%s missing (make builds it with clang)", bindir(), f);
	/* The LCM seeds are written by the build, for this build's fingerprints. */
	char corpus[PATH_MAX];
	if (access(targets[_i].corpus, R_OK) != 0)
		snprintf(corpus, sizeof corpus, "tests/fuzz/corpus/%s", f);
	else
		snprintf(corpus, sizeof corpus, "%s", targets[_i].corpus);
	/* New inputs go to a scratch directory, never into a seed corpus. */
	snprintf(cmd, sizeof cmd,
		 "d=$(mktemp -d) && '%s/%s' -runs=%d -seed=1 -artifact_prefix=\"$d/\" \"$d\" '%s' >\"$d.log\" 2>&1; "
		 "rc=$?; [ $rc -eq 0 ] || tail -20 \"$d.log\"; rm -rf \"$d\" \"$d.log\"; exit $rc",
		 bindir(), f, targets[_i].runs, corpus);
	ck_assert_msg(system(cmd) == 0, "%s smoke run failed", f);
}
END_TEST

Suite *suite_fuzz(void)
{
	Suite *s = suite_create("fuzz");
	TCase *tc = tcase_create("fuzz");
	tcase_set_tags(tc, "fuzz"); /* not in the sanitizer builds (no fuzzers beside the runner) */
	tcase_add_loop_test(tc, t_fuzz_smoke, 0, (int)(sizeof targets / sizeof targets[0]));
	tcase_set_timeout(tc, 180);
	suite_add_tcase(s, tc);
	return s;
}
