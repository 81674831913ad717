/* A sensor's frames on a wrong bus. The reference rig's tool hub (TOOL_HUB,
 * ee_ft's gauges) is on can3 only; a log with a copy of every WRIST_HUB frame
 * (ui_ft's) also on can3 -- a hub wired to the wrong bus, or frames forged
 * there -- is replayed offline, where no kernel filter keeps them out. Every
 * such frame must be refused and counted on can3 (status: wrong_bus), and the
 * run must find the same contacts as the same log without them (the negative
 * control, whose wrong_bus count is 0). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "suites.h"

static int sh(const char *cmd)
{
	fflush(stdout);
	int rc = system(cmd);
	return rc == -1 ? -1 : WEXITSTATUS(rc);
}

START_TEST(t_frames_on_a_wrong_bus)
{
	const char *py = access("build/tools/python3", X_OK) == 0 ? "build/tools/python3" : "python3";
	char dir[] = "/tmp/cdd-wrongbus-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char cmd[2048];
	snprintf(cmd, sizeof cmd, "build/bin/contactd-sim tests/scenarios/contact_ee.yaml --out %s --no-samples "
		 "> %s/sim.txt 2>&1", dir, dir);
	ck_assert_msg(sh(cmd) == 0, "contactd-sim failed (see %s/sim.txt)", dir);
	snprintf(cmd, sizeof cmd, "%s tests/unit/daemon/check_wrong_bus.py %s", py, dir);
	ck_assert_msg(sh(cmd) == 0, "frames on a wrong bus (output above)");
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	ck_assert_int_eq(sh(cmd), 0);
}
END_TEST

Suite *suite_wrong_bus(void)
{
	Suite *s = suite_create("wrong_bus");
	TCase *tc = tcase_create("wrong_bus");
	tcase_add_test(tc, t_frames_on_a_wrong_bus);
	tcase_set_timeout(tc, 240);
	suite_add_tcase(s, tc);
	return s;
}
