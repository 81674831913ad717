/* External checks run from the runner: the cantools oracle (an independent
 * DBC implementation) against contactd-dbc, and a short smoke of each fuzzer. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "suites.h"

/* The runner's own directory: contactd-dbc and the fuzzers are built beside
 * it, whatever BUILD was. */
static const char *bindir(void)
{
	static char dir[4096];
	if (!dir[0]) {
		ssize_t n = readlink("/proc/self/exe", dir, sizeof dir - 1);
		if (n <= 0)
			return "build/bin";
		dir[n] = '\0';
		char *slash = strrchr(dir, '/');
		if (slash)
			*slash = '\0';
	}
	return dir;
}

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
	char cmd[8192];
	snprintf(cmd, sizeof cmd,
	         "CONTACTD_DBC='%s/contactd-dbc' %s tests/unit/drivers/cantools_oracle.py --seed 4 --dbcs 40 --frames 60",
	         bindir(), py);
	ck_assert_msg(run(cmd) == 0, "cantools oracle failed: %s", cmd);
}
END_TEST

START_TEST(rig_consistency)
{
	const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
	char cmd[256];
	snprintf(cmd, sizeof cmd, "%s tests/unit/drivers/rig_check.py", py);
	ck_assert_msg(run(cmd) == 0, "rig DBC / protocol / YAML inconsistent");
}
END_TEST

/* contactd-dbc decode: the exact JSON for a known frame, an unknown id, a
 * wrong length, a wrong kind; a malformed line is reported with file:line
 * and makes the exit status non-zero. */
START_TEST(dbc_tool_decode_json)
{
	char dir[] = "/tmp/cd_dbc_XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char log[256], out[256], errf[256], cmd[8192];
	snprintf(log, sizeof log, "%s/in.log", dir);
	snprintf(out, sizeof out, "%s/out.json", dir);
	snprintf(errf, sizeof errf, "%s/err.txt", dir);
	FILE *f = fopen(log, "w");
	ck_assert_ptr_nonnull(f);
	fprintf(f, "(1.000000) vcan0 100##10500" "00000000" "FFFFFF" "020000" "000010");
	for (int k = 0; k < 17; k++)
		fprintf(f, "00");
	fprintf(f, "\n(2.500000) vcan1 7FF#00\n");
	fprintf(f, "(3.000000) vcan0 100##100000000000000000000000000000000\n");
	fprintf(f, "(4.000000) vcan0 100#11\n");
	fprintf(f, "garbage\n");
	fclose(f);
	snprintf(cmd, sizeof cmd, "'%s/contactd-dbc' decode " RIG_DBC " %s > %s 2> %s", bindir(), log, out, errf);
	ck_assert_int_eq(run(cmd), 1);
	static const char *want[] = {
	    "{\"t\":1.000000,\"iface\":\"vcan0\",\"id\":256,\"message\":\"BASE_HUB\",\"signals\":{"
	    "\"BASE_SEQ\":5,\"BASE_STATUS\":0,\"J1_POS\":0,\"J1_VEL\":-1e-06,\"J1_TAU\":0.0002,"
	    "\"BASE_FT_G0\":1,\"BASE_FT_G1\":0,\"BASE_FT_G2\":0,\"BASE_FT_G3\":0,\"BASE_FT_G4\":0,"
	    "\"BASE_FT_G5\":0}}\n",
	    "{\"t\":2.500000,\"iface\":\"vcan1\",\"id\":2047,\"message\":null,\"signals\":{}}\n",
	    "{\"t\":3.000000,\"iface\":\"vcan0\",\"id\":256,\"message\":\"BASE_HUB\",\"signals\":{},"
	    "\"error\":\"length 16, expected 32\"}\n",
	    "{\"t\":4.000000,\"iface\":\"vcan0\",\"id\":256,\"message\":\"BASE_HUB\",\"signals\":{},"
	    "\"error\":\"frame kind does not match the DBC (CAN FD expected)\"}\n",
	};
	f = fopen(out, "r");
	ck_assert_ptr_nonnull(f);
	char line[1024];
	for (unsigned k = 0; k < sizeof want / sizeof want[0]; k++) {
		ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
		ck_assert_str_eq(line, want[k]);
	}
	ck_assert_ptr_null(fgets(line, sizeof line, f));
	fclose(f);
	f = fopen(errf, "r");
	ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
	fclose(f);
	char wante[512];
	snprintf(wante, sizeof wante, "%s:5: column 1: expected '(' starting the timestamp, got 'g'\n", log);
	ck_assert_str_eq(line, wante);
	snprintf(cmd, sizeof cmd,
	         "'%s/contactd-dbc' show " RIG_DBC " | grep -q '^BASE_HUB  id 0x100  32 bytes  CAN FD'", bindir());
	ck_assert_int_eq(run(cmd), 0);
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	run(cmd);
}
END_TEST

static const char *fuzzers[] = {"fuzz_dbc", "fuzz_frame", "fuzz_candump"};

START_TEST(fuzz_smoke)
{
	const char *f = fuzzers[_i];
	char cmd[8192];
	snprintf(cmd, sizeof cmd, "test -x '%s/%s'", bindir(), f);
	ck_assert_msg(run(cmd) == 0, "%s/%s missing (make builds it with clang)", bindir(), f);
	/* New inputs go to a scratch directory, never into the seed corpus. */
	snprintf(cmd, sizeof cmd,
	         "d=$(mktemp -d) && '%s/%s' -runs=2000 -seed=1 -artifact_prefix=\"$d/\" \"$d\" tests/fuzz/corpus/%s "
	         ">\"$d.log\" 2>&1; rc=$?; [ $rc -eq 0 ] || tail -20 \"$d.log\"; rm -rf \"$d\" \"$d.log\"; exit $rc",
	         bindir(), f, f);
	ck_assert_msg(run(cmd) == 0, "%s smoke run failed", f);
}
END_TEST

Suite *suite_external(void)
{
	Suite *s = suite_create("external");
	TCase *tc = tcase_create("oracle");
	tcase_set_timeout(tc, 120);
	tcase_add_test(tc, cantools_oracle);
	tcase_add_test(tc, dbc_tool_decode_json);
	tcase_add_test(tc, rig_consistency);
	tcase_add_loop_test(tc, fuzz_smoke, 0, 3);
	suite_add_tcase(s, tc);
	return s;
}
