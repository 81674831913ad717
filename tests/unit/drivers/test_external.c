/* External checks run from the runner: the cantools oracle (an independent
 * DBC implementation) against contactd-dbc on random databases and on a
 * corpus of real ones, the tool's output, and a short smoke of each fuzzer. */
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

/* Writes text to dir/name; returns the path (static buffer per slot). */
static const char *write_file(const char *dir, const char *name, const char *text, char path[512])
{
	snprintf(path, 512, "%s/%s", dir, name);
	FILE *f = fopen(path, "w");
	ck_assert_ptr_nonnull(f);
	fputs(text, f);
	fclose(f);
	return path;
}

static void expect_lines(const char *path, const char *const *want, unsigned n)
{
	FILE *f = fopen(path, "r");
	ck_assert_ptr_nonnull(f);
	char line[1024];
	for (unsigned k = 0; k < n; k++) {
		ck_assert_msg(fgets(line, sizeof line, f) != NULL, "%s: line %u missing", path, k + 1);
		ck_assert_str_eq(line, want[k]);
	}
	ck_assert_ptr_null(fgets(line, sizeof line, f));
	fclose(f);
}

/* decode: long names, labels beside the numbers, integers exact (64 bits),
 * NaN / Infinity as strings, -0.0 kept; show: labels, symbols and the
 * warnings once per kind. */
START_TEST(dbc_tool_labels_exact_values)
{
	char dir[] = "/tmp/cd_dbc_XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char dbc[512], log[512], out[512], errf[512], cmd[8192];
	write_file(dir, "t.dbc",
	           "BA_DEF_ SG_ \"SystemSignalLongSymbol\" STRING ;\n"
	           "BO_ 291 Status: 8 N\n"
	           " SG_ Gear : 0|8@1+ (1,0) [0|0] \"\" N\n"
	           " SG_ TempMot : 8|8@1- (0.5,-40) [0|0] \"degC\" N\n"
	           " SG_ Ratio : 16|32@1- (1,0) [0|0] \"\" N\n"
	           "BO_ 292 Counter: 8 N\n"
	           " SG_ Big : 0|64@1+ (1,0) [0|0] \"\" N\n"
	           " SG_ Odd : 0|8@1+ (1,0) [9|1] \"\" N\n"
	           "BO_ 293 Other: 1 N\n"
	           " SG_ Odd2 : 0|8@1+ (1,0) [3|2] \"\" N\n"
	           "BA_ \"SystemSignalLongSymbol\" SG_ 291 TempMot \"Temperature_Of_The_Motor_Winding_X\";\n"
	           "VAL_ 291 Gear 3 \"Drive\" 0 \"Park\";\n"
	           "SIG_VALTYPE_ 291 Ratio : 1;\n",
	           dbc);
	write_file(dir, "in.log",
	           "(1.000000) vcan0 123#03100000C07F0000\n"
	           "(2.000000) vcan0 123#00F0000000800000\n"
	           "(3.000000) vcan0 124#FFFFFFFFFFFFFFFF\n"
	           "(4.000000) vcan0 123#01000000807F0000\n",
	           log);
	snprintf(out, sizeof out, "%s/out.json", dir);
	snprintf(errf, sizeof errf, "%s/err.txt", dir);
	/* Odd overlaps Big: strict mode refuses, --lenient reads on. */
	snprintf(cmd, sizeof cmd, "'%s/contactd-dbc' decode %s %s > %s 2> %s", bindir(), dbc, log, out, errf);
	ck_assert_int_eq(run(cmd), 1);
	snprintf(cmd, sizeof cmd, "grep -q 'signals .Big. (line 7) and .Odd. overlap in message .Counter.' %s", errf);
	ck_assert_int_eq(run(cmd), 0);
	snprintf(cmd, sizeof cmd, "'%s/contactd-dbc' --lenient decode %s %s > %s 2> %s", bindir(), dbc, log, out, errf);
	ck_assert_int_eq(run(cmd), 0);
	static const char *want[] = {
	    "{\"t\":1.000000,\"iface\":\"vcan0\",\"id\":291,\"message\":\"Status\",\"signals\":{\"Gear\":3,"
	    "\"Temperature_Of_The_Motor_Winding_X\":-32,\"Ratio\":\"NaN\"},\"labels\":{\"Gear\":\"Drive\"}}\n",
	    "{\"t\":2.000000,\"iface\":\"vcan0\",\"id\":291,\"message\":\"Status\",\"signals\":{\"Gear\":0,"
	    "\"Temperature_Of_The_Motor_Winding_X\":-48,\"Ratio\":-0.0},\"labels\":{\"Gear\":\"Park\"}}\n",
	    "{\"t\":3.000000,\"iface\":\"vcan0\",\"id\":292,\"message\":\"Counter\",\"signals\":{"
	    "\"Big\":18446744073709551615,\"Odd\":255}}\n",
	    "{\"t\":4.000000,\"iface\":\"vcan0\",\"id\":291,\"message\":\"Status\",\"signals\":{\"Gear\":1,"
	    "\"Temperature_Of_The_Motor_Winding_X\":-40,\"Ratio\":\"Infinity\"}}\n",
	};
	expect_lines(out, want, 4);
	/* show: the warnings once per kind, with how many more */
	snprintf(cmd, sizeof cmd, "'%s/contactd-dbc' --lenient show %s > %s 2> %s", bindir(), dbc, out, errf);
	ck_assert_int_eq(run(cmd), 0);
	char w1[1024], w2[1024];
	snprintf(w1, sizeof w1,
	         "contactd-dbc: warning: %s:8: signals 'Big' and 'Odd' overlap in message 'Counter': each is decoded "
	         "on its own\n", dbc);
	snprintf(w2, sizeof w2,
	         "contactd-dbc: warning: %s:8: signal 'Odd': minimum 9 above maximum 1: range not checked (and 1 more "
	         "like it)\n", dbc);
	const char *wantw[] = {w1, w2};
	expect_lines(errf, wantw, 2);
	snprintf(cmd, sizeof cmd,
	         "grep -q '^  Temperature_Of_The_Motor_Winding_X bit   8 len  8 intel    signed .*\"degC\"  (symbol TempMot)$' %s"
	         " && grep -q '^      values: 0 \"Park\", 3 \"Drive\"$' %s", out, out);
	ck_assert_int_eq(run(cmd), 0);
	/* encode takes a label for its value */
	snprintf(cmd, sizeof cmd, "'%s/contactd-dbc' --lenient encode %s Status Gear=Drive Ratio=1.5 > %s", bindir(), dbc, out);
	ck_assert_int_eq(run(cmd), 0);
	const char *wante[] = {"(0.000000) vcan0 123#03000000C03F0000\n"};
	expect_lines(out, wante, 1);
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	run(cmd);
}
END_TEST

/* Every database of the corpus (real DBC files fetched from PyPI by
 * scripts/fetch-dbc-corpus.sh) read as cantools reads it. */
START_TEST(dbc_corpus)
{
	const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
	char cmd[8192];
	snprintf(cmd, sizeof cmd, "CONTACTD_DBC='%s/contactd-dbc' %s tests/unit/drivers/dbc_corpus.py", bindir(), py);
	ck_assert_msg(run(cmd) == 0, "DBC corpus cross-check failed: %s", cmd);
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
	tcase_add_test(tc, dbc_tool_labels_exact_values);
	tcase_add_test(tc, rig_consistency);
	suite_add_tcase(s, tc);
	/* The fuzzers' smoke runs (tagged: a sanitizer build of the runner has
	 * no fuzzers beside it, and they are sanitized builds themselves). */
	TCase *tf = tcase_create("fuzz");
	tcase_set_timeout(tf, 120);
	tcase_set_tags(tf, "fuzz");
	tcase_add_loop_test(tf, fuzz_smoke, 0, 3);
	suite_add_tcase(s, tf);
	TCase *tk = tcase_create("corpus");
	tcase_set_timeout(tk, 600);
	tcase_add_test(tk, dbc_corpus);
	suite_add_tcase(s, tk);
	return s;
}
