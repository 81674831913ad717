/* A sensor's frames on a wrong bus. The reference rig's tool hub (TOOL_HUB,
 * ee_ft's gauges) is on can3 only; a log with a copy of every WRIST_HUB frame
 * (ui_ft's) also on can3 -- a hub wired to the wrong bus, or frames forged
 * there -- is replayed offline, where no kernel filter keeps them out. Every
 * such frame must be refused and counted on can3 (status: wrong_bus), and the
 * run must find the same contacts as the same log without them (the negative
 * control, whose wrong_bus count is 0). The same on rig_cots, whose log
 * also holds what contactd sends on its buses (SYNC, NMT start, polls, start
 * commands: frames of their bus), with drive 5's PDO copied onto can0. And
 * a message matched under its id_mask (state bits in the identifier) is its
 * bus's, in a log as behind the kernel's filter. */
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

/* contactd-sim's scenario on RIG into a scratch directory, then
 * check_wrong_bus.py on it with ARGS. */
static void wrong_bus_case(const char *rig, const char *args)
{
	const char *py = access("build/tools/python3", X_OK) == 0 ? "build/tools/python3" : "python3";
	char dir[] = "/tmp/cdd-wrongbus-XXXXXX";
	ck_assert_ptr_nonnull(mkdtemp(dir));
	char cmd[2048];
	snprintf(cmd, sizeof cmd, "build/bin/contactd-sim tests/scenarios/contact_ee.yaml --rig %s --out %s "
		 "--no-samples > %s/sim.txt 2>&1", rig, dir, dir);
	ck_assert_msg(sh(cmd) == 0, "contactd-sim failed (see %s/sim.txt)", dir);
	snprintf(cmd, sizeof cmd, "%s tests/unit/daemon/check_wrong_bus.py %s %s", py, dir, args);
	ck_assert_msg(sh(cmd) == 0, "frames on a wrong bus (output above)");
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	ck_assert_int_eq(sh(cmd), 0);
}

START_TEST(t_frames_on_a_wrong_bus)
{
	wrong_bus_case("config/rig.yaml", "--masked");
}
END_TEST

START_TEST(t_cots_own_frames_and_a_wrong_bus)
{
	wrong_bus_case("config/rig_cots.yaml", "--own config/rig_cots.yaml config/rig_cots/drives_can1.dbc "
		       "N5_TPDO1 vcan0 can0");
}
END_TEST

Suite *suite_wrong_bus(void)
{
	Suite *s = suite_create("wrong_bus");
	TCase *tc = tcase_create("wrong_bus");
	tcase_add_test(tc, t_frames_on_a_wrong_bus);
	tcase_add_test(tc, t_cots_own_frames_and_a_wrong_bus);
	tcase_set_timeout(tc, 240);
	suite_add_tcase(s, tc);
	return s;
}
