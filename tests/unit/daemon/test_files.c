/* The daemon's own files given as they must not be: a FIFO (an unguarded
 * open blocks forever) and /dev/zero (a read that never ends) as the
 * configuration, the DBC, the --replay log and the command key, and a
 * configuration above its cap. contactd itself is run on each, in a child
 * with a time limit: it must refuse within seconds, exit 1, and say which
 * file and why in one line; the negative control (the rig's own files) is
 * accepted by --check. */
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "suites.h"

static char dir[64];

static void setup_dir(void)
{
	snprintf(dir, sizeof dir, "/tmp/cdd-files-XXXXXX");
	ck_assert_ptr_nonnull(mkdtemp(dir));
}

static void teardown_dir(void)
{
	char cmd[128];
	snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
	ck_assert_int_eq(system(cmd), 0);
}

/* Runs contactd with args (a timeout of 30 s); its status, and stderr's last line in out. */
static int contactd(const char *args, char *out, size_t outlen)
{
	char cmd[2048], log[128];
	snprintf(log, sizeof log, "%s/err", dir);
	snprintf(cmd, sizeof cmd, "timeout -k 5 30 build/bin/contactd %s 2>%s >/dev/null", args, log);
	int st = system(cmd);
	out[0] = 0;
	FILE *f = fopen(log, "r");
	char line[1024];
	while (f && fgets(line, sizeof line, f))
		if (line[0] != ' ' && strncmp(line, "warning", 7) && strncmp(line, "note", 4))
			snprintf(out, outlen, "%s", line);
	if (f)
		fclose(f);
	return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* The rig's configuration in dir, its URDF and DBC by absolute path, with
 * the line matching `from` (a sed pattern) replaced by `to` when from is set. */
static void rig_config(const char *name, const char *from, const char *to)
{
	char cmd[2048], cwd[1024];
	ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
	int n = snprintf(cmd, sizeof cmd, "sed -e 's|^  urdf: rig.urdf|  urdf: %s/config/rig.urdf|' "
			 "-e 's|^dbc: rig.dbc|dbc: %s/config/rig.dbc|' ", cwd, cwd);
	if (from)
		n += snprintf(cmd + n, sizeof cmd - (size_t)n, "-e 's|%s|%s|' ", from, to);
	snprintf(cmd + n, sizeof cmd - (size_t)n, "config/rig.yaml > %s/%s", dir, name);
	ck_assert_int_eq(system(cmd), 0);
}

START_TEST(t_config_not_regular)
{
	setup_dir();
	char path[256], args[512], line[1024];
	/* Negative control. */
	rig_config("ok.yaml", NULL, NULL);
	snprintf(args, sizeof args, "--check --config %s/ok.yaml", dir);
	ck_assert_msg(contactd(args, line, sizeof line) == 0, "the rig itself: %s", line);
	snprintf(path, sizeof path, "%s/fifo.yaml", dir);
	ck_assert_int_eq(mkfifo(path, 0600), 0);
	snprintf(args, sizeof args, "--check --config %s", path);
	ck_assert_msg(contactd(args, line, sizeof line) == 1 && strstr(line, path) &&
		      strstr(line, "expected a regular file for the configuration, got a FIFO"), "%s", line);
	ck_assert_msg(contactd("--check --config /dev/zero", line, sizeof line) == 1 &&
		      strstr(line, "/dev/zero") && strstr(line, "a character device"), "%s", line);
	snprintf(path, sizeof path, "%s/big.yaml", dir);
	FILE *f = fopen(path, "w");
	ck_assert_int_eq(ftruncate(fileno(f), 5 << 20), 0);
	fclose(f);
	snprintf(args, sizeof args, "--check --config %s", path);
	ck_assert_msg(contactd(args, line, sizeof line) == 1 && strstr(line, "above its cap of 4194304"), "%s", line);
	teardown_dir();
}
END_TEST

START_TEST(t_named_files_not_regular)
{
	setup_dir();
	char fifo[256], cfg[256], args[600], line[1024], to[300];
	snprintf(fifo, sizeof fifo, "%s/fifo", dir);
	ck_assert_int_eq(mkfifo(fifo, 0600), 0);
	/* The DBC: a FIFO, /dev/zero. */
	const char *dbcs[] = { fifo, "/dev/zero" };
	for (int i = 0; i < 2; i++) {
		snprintf(to, sizeof to, "dbc: %s", dbcs[i]);
		rig_config("dbc.yaml", "^dbc: .*", to);
		snprintf(cfg, sizeof cfg, "%s/dbc.yaml", dir);
		snprintf(args, sizeof args, "--check --config %s", cfg);
		int rc = contactd(args, line, sizeof line);
		ck_assert_msg(rc == 1 && strstr(line, dbcs[i]) && strstr(line, "expected a regular file for the DBC"),
			      "DBC %s: [%d] %s", dbcs[i], rc, line);
	}
	/* The --replay log. */
	rig_config("ok.yaml", NULL, NULL);
	snprintf(args, sizeof args, "--config %s/ok.yaml --replay %s --output %s/out.jsonl", dir, fifo, dir);
	int rc = contactd(args, line, sizeof line);
	ck_assert_msg(rc == 1 && strstr(line, fifo) && strstr(line, "expected a regular file for the log"), "[%d] %s",
		      rc, line);
	snprintf(args, sizeof args, "--config %s/ok.yaml --replay /dev/zero --output %s/out.jsonl", dir, dir);
	rc = contactd(args, line, sizeof line);
	ck_assert_msg(rc == 1 && strstr(line, "/dev/zero") && strstr(line, "a character device"), "[%d] %s", rc, line);
	/* The command key, with commands on. */
	snprintf(to, sizeof to, "  enabled: true\\n  key_file: %s", fifo);
	rig_config("key.yaml", "^  enabled: false", to);
	snprintf(args, sizeof args, "--check --config %s/key.yaml", dir);
	rc = contactd(args, line, sizeof line);
	ck_assert_msg(rc == 1 && strstr(line, fifo) && strstr(line, "expected a regular file for the command key"),
		      "[%d] %s", rc, line);
	teardown_dir();
}
END_TEST

Suite *suite_files(void)
{
	Suite *s = suite_create("files");
	TCase *tc = tcase_create("files");
	tcase_add_test(tc, t_config_not_regular);
	tcase_add_test(tc, t_named_files_not_regular);
	tcase_set_timeout(tc, 240);
	suite_add_tcase(s, tc);
	return s;
}
