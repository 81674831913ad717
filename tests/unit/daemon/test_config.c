/* Configuration errors: each mutation of the reference rig's YAML is refused with
 * "FILE:LINE: key 'a.b': expected ..., got ..." naming the right line and key.
 * The files are written to a temporary directory beside links to the rig's URDF
 * and DBC. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "core/contactd_core.h"
#include "daemon/config.h"
#include "daemon/loop.h"
#include "suites.h"

static char tmpdir[64];
static char *rig;          /* config/rig.yaml text */

static char *slurp(const char *path)
{
	FILE *f = fopen(path, "rb");
	ck_assert_msg(f != NULL, "cannot open %s", path);
	fseek(f, 0, SEEK_END);
	long n = ftell(f);
	fseek(f, 0, SEEK_SET);
	char *s = malloc((size_t)n + 1);
	ck_assert_int_eq(fread(s, 1, (size_t)n, f), (size_t)n);
	s[n] = 0;
	fclose(f);
	return s;
}

static void setup(void)
{
	snprintf(tmpdir, sizeof tmpdir, "/tmp/cdd-config-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(tmpdir));
	char cwd[PATH_MAX], a[PATH_MAX + 64], b[PATH_MAX + 64];
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	const char *files[] = { "rig.urdf", "rig.dbc" };
	for (int i = 0; i < 2; i++) {
		snprintf(a, sizeof a, "%s/config/%s", cwd, files[i]);
		snprintf(b, sizeof b, "%s/%s", tmpdir, files[i]);
		ck_assert_int_eq(symlink(a, b), 0);
	}
	rig = slurp("config/rig.yaml");
}

static void teardown(void)
{
	char cmd[128];
	snprintf(cmd, sizeof cmd, "rm -rf %s", tmpdir);
	if (system(cmd) != 0)
		perror("rm");
	free(rig);
}

/* Writes rig.yaml with the first `from` (after the first occurrence of `after`,
 * if given) replaced by `to`; returns the 1-based line where `to` begins. */
static int write_mutated(const char *after, const char *from, const char *to, char *path, size_t len)
{
	const char *base = rig;
	if (after) {
		base = strstr(rig, after);
		ck_assert_msg(base != NULL, "anchor '%s' not in rig.yaml", after);
	}
	const char *p = strstr(base, from);
	ck_assert_msg(p != NULL, "'%s' not in rig.yaml", from);
	int line = 1;
	for (const char *q = rig; q < p; q++)
		line += *q == '\n';
	/* A replacement that starts with newlines begins on a later line. */
	for (const char *q = to; *q == '\n'; q++)
		line++;
	snprintf(path, len, "%s/rig.yaml", tmpdir);
	FILE *f = fopen(path, "w");
	fwrite(rig, 1, (size_t)(p - rig), f);
	fputs(to, f);
	fputs(p + strlen(from), f);
	fclose(f);
	return line;
}

/* Loads and binds like the daemon does before touching a bus. */
static int load_all(const char *path, char *err, size_t len)
{
	static cdd_config c;
	static cdd_loop L;
	int rc = cdd_config_load(path, &c, err, len);
	if (rc)
		return rc;
	cd_model *m = NULL;
	rc = cd_model_load(path, &m, err, len);
	if (rc)
		return rc;
	rc = cdd_loop_init(&L, &c, m, false, err, len);
	if (rc == 0) {
		char rep[1024];
		rc = cdd_loop_busload(&L, rep, sizeof rep, err, len);
		cdd_loop_free(&L);
	}
	cd_model_free(m);
	return rc;
}

static void expect(const char *after, const char *from, const char *to, int line_delta,
		   const char *key, const char *what)
{
	char path[128], err[1024], want[512];
	int line = write_mutated(after, from, to, path, sizeof path) + line_delta;
	int rc = load_all(path, err, sizeof err);
	ck_assert_msg(rc < 0, "mutation '%s' -> '%s' was accepted", from, to);
	if (key)
		snprintf(want, sizeof want, "%s:%d: key '%s': ", path, line, key);
	else
		snprintf(want, sizeof want, "%s:%d: ", path, line);
	ck_assert_msg(strncmp(err, want, strlen(want)) == 0, "expected prefix '%s', got '%s'", want, err);
	ck_assert_msg(strstr(err, what) != NULL, "expected '%s' in '%s'", what, err);
}

/* What the DBC reader read its own way (here an SG_MUL_VAL_ that selects
 * nothing) is listed by contactd --check with the DBC's file and line. */
START_TEST(t_dbc_warnings_listed)
{
	char path[128], dbc[160], cmd[600];
	write_mutated(NULL, "dbc: rig.dbc", "dbc: warn.dbc", path, sizeof path);
	snprintf(dbc, sizeof dbc, "%s/warn.dbc", tmpdir);
	char *text = slurp("config/rig.dbc");
	FILE *f = fopen(dbc, "w");
	ck_assert_ptr_nonnull(f);
	fputs(text, f);
	fputs("SG_MUL_VAL_ 256 nosuch alsonot 1-1;\n", f);
	fclose(f);
	int line = 1;
	for (const char *q = text; *q; q++)
		line += *q == '\n';
	free(text);
	snprintf(cmd, sizeof cmd, "build/bin/contactd --check --config %s 2>&1 | grep -q "
		 "'^warning: %s:%d: SG_MUL_VAL_ for signal .nosuch. of message .BASE_HUB. selects nothing'",
		 path, dbc, line);
	ck_assert_msg(system(cmd) == 0, "contactd --check does not list the DBC's warning (%s)", cmd);
}
END_TEST

START_TEST(t_rig_is_valid)
{
	char err[1024] = "";
	ck_assert_msg(load_all("config/rig.yaml", err, sizeof err) == 0, "%s", err);
	cdd_config c;
	ck_assert_int_eq(cdd_config_load("config/rig.yaml", &c, err, sizeof err), 0);
	ck_assert_int_eq(c.nbuses, 4);
	ck_assert_int_eq(c.njoints, 7);
	ck_assert_int_eq(c.nft, 3);
	ck_assert_str_eq(c.lcm.url, "udpm://239.255.76.67:7667?ttl=0");
	ck_assert_int_eq(c.commands.enabled, 0);
	ck_assert_int_eq(c.joint[2].tau.max_age_ns, 375000);
	ck_assert_str_eq(c.joint[2].tau.message, "SHOULDER_HUB");
	ck_assert_str_eq(c.joint[2].tau.signal, "J3_TAU");
	ck_assert(c.ft[2].calib[1][1] == 0.00101364);
}
END_TEST

START_TEST(t_errors_scalar)
{
	expect("\nrt:", "priority: 80", "priority: 150", 0, "rt.priority",
	       "expected an integer in 0..99, got '150'");
	expect("\nrt:", "  priority: 80", "  priority: 80\n  prio: 3", 1, "rt.prio",
	       "got unknown key 'prio'");
	expect("\nrt:", "ring_capacity: 4096", "ring_capacity: 1000", 0, "rt.ring_capacity",
	       "expected a power of two, got 1000");
	expect("\nrt:", "require: false", "require: maybe", 0, "rt.require",
	       "expected true or false, got 'maybe'");
	expect("\nlcm:", "url: \"udpm://239.255.76.67:7667?ttl=0\"", "url: \"tcp://host\"", 0,
	       "lcm.url", "expected an LCM provider URL");
	expect("\nlcm:", "status: CONTACTD_STATUS", "status: CONTACTD_RESIDUAL", -1, "lcm.channels",
	       "expected distinct channel names");
	expect("\nft_bias:", "mode: config", "mode: sometimes", 0, "ft_bias.mode",
	       "expected config | auto | none, got 'sometimes'");
	expect("\nhealth:", "recover_ms: 1 ", "recover_ms: -1 ", 0, "health.recover_ms",
	       "expected a number in 0..60000, got '-1'");
	expect(NULL, "\ncommands:", "\ncomands:", 0, "(top level).comands",
	       "got unknown key 'comands'");
}
END_TEST

START_TEST(t_errors_devices_buses)
{
	expect(NULL, "torque: BASE_HUB.J1_TAU", "torque: J1_TAU", 0, "devices.joints[0].torque",
	       "expected MESSAGE.SIGNAL, got 'J1_TAU'");
	expect(NULL, "max_age_us: 375,", "max_age_us: -5,", 0, "devices.joints[0].max_age_us",
	       "expected a number in 1..1e+06, got '-5'");
	expect(NULL, "- [0.00031564, -0.00232726, 0.000349196, -0.00205743, 0.000367191, 0.00425514]",
	       "- [0.00031564, -0.00232726, 0.000349196, -0.00205743, 0.000367191]", 0,
	       "devices.ft[0].calibration[0]", "expected a list of 6 numbers, got a list of 5");
	expect(NULL, "      bias: [0, 0, 0, 0, 0, 0]\n", "", -12, "devices.ft[0].bias",
	       "expected a bias (6 numbers) with ft_bias.mode: config");
	expect(NULL, "iface: vcan0, fd: true,", "iface: vcan0, fd: false,", 0,
	       "buses[0].data_bitrate", "expected no data bit rate on a classic bus");
	expect(NULL, "iface: vcan1", "iface: vcan0", 0, "buses[1].iface",
	       "expected each interface once, got 'vcan0' twice");
	expect(NULL, "- {name: can0, iface: vcan0, fd: true, bitrate: 1000000, data_bitrate: 8000000,\n     rate_hz: 8000,",
	       "- {name: can0, iface: vcan0, fd: true, bitrate: 1000000, data_bitrate: 8000000,\n     rate_hz: 8000, speed: 3,",
	       1, "buses[0].speed", "got unknown key 'speed'");
}
END_TEST

START_TEST(t_errors_bind)
{
	/* Checked against the DBC and the model after parsing. */
	expect(NULL, "messages: [BASE_HUB]", "messages: [BASE_HUBX]", 0, "buses[0].messages",
	       "got 'BASE_HUBX'");
}
END_TEST

START_TEST(t_errors_bind_messages)
{
	char path[128], err[1024];
	write_mutated(NULL, "{name: panda_joint7,", "{name: panda_joint8,", path, sizeof path);
	ck_assert_int_lt(load_all(path, err, sizeof err), 0);
	ck_assert_msg(strstr(err, "key 'devices.joints': expected a joint module named 'panda_joint7'"),
		      "%s", err);
	write_mutated(NULL, "BASE_HUB.J1_VEL", "BASE_HUB.J1_VELO", path, sizeof path);
	ck_assert_int_lt(load_all(path, err, sizeof err), 0);
	ck_assert_msg(strstr(err, "J1_VELO") && strstr(err, "panda_joint1"), "%s", err);
	/* 2 Mbit/s data phase: 32-byte frames every 125 us no longer fit. */
	write_mutated(NULL, "iface: vcan0, fd: true, bitrate: 1000000, data_bitrate: 8000000",
		      "iface: vcan0, fd: true, bitrate: 1000000, data_bitrate: 2000000", path, sizeof path);
	ck_assert_int_eq(load_all(path, err, sizeof err), -E2BIG);
	ck_assert_msg(strstr(err, "bus 'can0'") && strstr(err, "refusing to start"), "%s", err);
	/* ... unless forced. */
	write_mutated(NULL, "iface: vcan0, fd: true, bitrate: 1000000, data_bitrate: 8000000",
		      "iface: vcan0, fd: true, force_load: true, bitrate: 1000000, data_bitrate: 2000000",
		      path, sizeof path);
	ck_assert_msg(load_all(path, err, sizeof err) == 0, "%s", err);
	/* A YAML syntax error names its line. */
	int line = write_mutated(NULL, "\nlcm:\n", "\nlcm:\n  url: [unclosed\n", path, sizeof path);
	ck_assert_int_lt(load_all(path, err, sizeof err), 0);
	char want[256];
	snprintf(want, sizeof want, "%s:", path);
	ck_assert_msg(strncmp(err, want, strlen(want)) == 0 && strstr(err, "YAML syntax error"), "%s", err);
	(void)line;
	ck_assert_int_eq(cdd_config_load("/nonexistent/x.yaml", &(cdd_config){0}, err, sizeof err), -ENOENT);
	ck_assert_msg(strstr(err, "/nonexistent/x.yaml: cannot open the configuration"), "%s", err);
}
END_TEST

/* Values that crashed the daemon, made it take gigabytes,
 * or made it blind, all passed `--check`; each is refused now, at its line. */
START_TEST(t_bounds)
{
	expect("\nrt:", "prefault_stack_kb: 256", "prefault_stack_kb: 16384", 0, "rt.prefault_stack_kb",
	       "expected an integer in 0..8192, got '16384'");
	expect("\nrt:", "ring_capacity: 4096", "ring_capacity: 1048576", 0, "rt.ring_capacity",
	       "expected an integer in 2..65536, got '1048576'");
	expect(NULL, "max_age_us: 375,", "max_age_us: 10e6,", 0, "devices.joints[0].max_age_us",
	       "expected a number in 1..1e+06, got '10e6'");
	expect("\ncommands:", "tare_max_qd: 0.01", "tare_max_qd: 10", 0, "commands.tare_max_qd",
	       "expected a number in 0..0.1, got '10'");
	expect("\nlcm:", "url: \"udpm://239.255.76.67:7667?ttl=0\"", "url: \"udpm://239.255.76.67:7667?ttl=255\"", 0,
	       "lcm.url", "expected ttl=0 (this host only), got ttl=255; set lcm.network: true");
	/* Opened deliberately, 255 is still refused. */
	expect("\nlcm:", "url: \"udpm://239.255.76.67:7667?ttl=0\"\n  network: false",
	       "url: \"udpm://239.255.76.67:7667?ttl=255\"\n  network: true", 0, "lcm.url",
	       "expected ttl 0..16 with lcm.network, got 255");
	expect("\nlcm:", "url: \"udpm://239.255.76.67:7667?ttl=0\"", "url: \"udpm://10.0.0.1:7667?ttl=0\"", 0,
	       "lcm.url", "expected a multicast group");
	expect("\ncommands:", "force_on: [2, 60]", "force_on: [2, 500]", 0, "commands.force_on",
	       "expected [min, max] with 0.1 <= min < max <= 150");
	expect("\ncommands:", "  enabled: false", "  enabled: true", 0, "commands.key_file",
	       "expected the HMAC key file with commands.enabled: true");
	expect(NULL, "      stuck_ms: 20\n", "      stuck_ms: 20000\n", 0, "devices.ft[0].stuck_ms",
	       "expected a number in 0..10000");
	expect(NULL, "fault_bits: 0x81}", "fault_bits: 0}", 0, "devices.joints[0].fault_bits",
	       "expected an integer in 1..4294967295, got '0'");
	/* The core's sections. */
	expect(NULL, "force_on: 8.0 ", "force_on: 1e300 ", 0, "contact.defaults.force_on",
	       "expected a positive number (N) up to 10000, got '1e300'");
	expect(NULL, "gain_joints: 50", "gain_joints: 1e12", 0, "observer.gain_joints",
	       "up to 1e+06");
	expect(NULL, "gain_sensors: 50", "gain_sensors: 9000", 0, "observer.gain_sensors",
	       "expected a gain up to observer.rate_hz (8000 1/s), got 9000");
	expect(NULL, "gravity: [0, 0, -9.81]", "gravity: [0, 0, -1e300]", 0, "model.gravity[2]",
	       "expected a number in -100..100 m/s^2");
}
END_TEST

/* Legal but unusual: accepted with a warning that names the key. */
START_TEST(t_warnings)
{
	char path[128], err[1024];
	static cdd_config c;
	write_mutated(NULL, "max_age_us: 375,", "max_age_us: 250000,", path, sizeof path);
	ck_assert_msg(cdd_config_load(path, &c, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(strstr(c.warnings, "devices.joints[0].max_age_us: 250000 us"), "%s", c.warnings);
	write_mutated(NULL, "      stuck_ms: 20\n", "      stuck_ms: 0\n", path, sizeof path);
	ck_assert_msg(cdd_config_load(path, &c, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(strstr(c.warnings, "devices.ft[0].stuck_ms: 0: frozen gauges would not be noticed"), "%s",
		      c.warnings);
	write_mutated(NULL, "  network: false\n", "  network: true\n", path, sizeof path);
	ck_assert_msg(cdd_config_load(path, &c, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(strstr(c.warnings, "lcm.network: true: the group (239.255.76.67:7667, ttl=0) is reachable"), "%s",
		      c.warnings);
	/* The model's: a detection level no command could set. */
	write_mutated(NULL, "ee_ft: {force_on: 5.0,", "ee_ft: {force_on: 500.0,", path, sizeof path);
	ck_assert_msg(cdd_config_load(path, &c, err, sizeof err) == 0, "%s", err);
	cd_model *m = NULL;
	ck_assert_msg(cd_model_load(path, &m, err, sizeof err) == 0, "%s", err);
	cd_ws *ws = cd_ws_new(m);
	cdd_config_warn_model(&c, m, ws);
	ck_assert_msg(strstr(c.warnings, "segment ee_ft: force_on 500 N is above 150 N"), "%s", c.warnings);
	cd_ws_free(ws);
	cd_model_free(m);
	/* The reference rig itself has nothing unusual. */
	ck_assert_int_eq(cdd_config_load("config/rig.yaml", &c, err, sizeof err), 0);
	ck_assert_msg(c.warnings[0] == 0, "rig.yaml: %s", c.warnings);
}
END_TEST

/* 100 000 levels of nesting took 40 s before a proper
 * refusal. The depth is checked while parsing: the refusal names the line
 * where the 65th level opens (the file has one bracket per line). */
START_TEST(t_nesting)
{
	char path[128], err[1024];
	snprintf(path, sizeof path, "%s/deep.yaml", tmpdir);
	FILE *f = fopen(path, "w");
	fputs("dbc: rig.dbc\nbuses:\n", f);
	for (int i = 0; i < 100000; i++)
		fputs("  [\n", f);
	for (int i = 0; i < 100000; i++)
		fputs("  ]\n", f);
	fclose(f);
	static cdd_config c;
	ck_assert_int_eq(cdd_config_load(path, &c, err, sizeof err), -EINVAL);
	char want[256];
	/* Level 1 is the top mapping (line 1); the first bracket, on line 3, is level 2. */
	snprintf(want, sizeof want, "%s:%d: expected at most 64 levels of nesting", path, 3 + 63);
	ck_assert_msg(strncmp(err, want, strlen(want)) == 0, "got '%s', want '%s'", err, want);
}
END_TEST

Suite *suite_config(void)
{
	Suite *s = suite_create("config");
	TCase *tc = tcase_create("config");
	tcase_add_checked_fixture(tc, setup, teardown);
	tcase_add_test(tc, t_rig_is_valid);
	tcase_add_test(tc, t_dbc_warnings_listed);
	tcase_add_test(tc, t_errors_scalar);
	tcase_add_test(tc, t_errors_devices_buses);
	tcase_add_test(tc, t_errors_bind);
	tcase_add_test(tc, t_errors_bind_messages);
	tcase_add_test(tc, t_bounds);
	tcase_add_test(tc, t_warnings);
	tcase_add_test(tc, t_nesting);
	tcase_set_timeout(tc, 60);
	suite_add_tcase(s, tc);
	return s;
}
