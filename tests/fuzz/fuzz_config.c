/* libFuzzer target for the daemon's configuration reader (cdd_config_load)
 * on arbitrary YAML: each input is the configuration file of a directory
 * that also holds the rig's DBC. Whatever the input, the reader returns 0 or
 * a negative errno, and on failure a message "FILE:LINE: ..." (or "FILE: ..."
 * when the file cannot be read at all); a configuration it accepts has its
 * counts within their arrays. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "daemon/config.h"

static char g_yaml[PATH_MAX];
static cdd_config g_cfg;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc, (void)argv;
	char tmpl[] = "/tmp/fuzz_config.XXXXXX", cwd[PATH_MAX], a[PATH_MAX + 32], b[PATH_MAX];
	if (!mkdtemp(tmpl) || !getcwd(cwd, sizeof cwd))
		abort();
	snprintf(a, sizeof a, "%s/config/rig.dbc", cwd);
	if (access(a, R_OK) != 0) {
		fprintf(stderr, "fuzz_config: run from the repository root (needs config/rig.dbc)\n");
		abort();
	}
	snprintf(b, sizeof b, "%s/rig.dbc", tmpl);
	if (symlink(a, b) != 0)
		abort();
	snprintf(g_yaml, sizeof g_yaml, "%s/fuzz.yaml", tmpl);
	return 0;
}

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
	FILE *f = fopen(g_yaml, "wb");
	if (!f)
		abort();
	fwrite(data, 1, size, f);
	fclose(f);
	char err[1024];
	err[0] = 0;
	int rc = cdd_config_load(g_yaml, &g_cfg, err, sizeof err);
	if (rc > 0)
		abort();
	if (rc < 0 && strncmp(err, g_yaml, strlen(g_yaml)) != 0)
		abort();
	if (rc == 0 && (g_cfg.nbuses < 1 || g_cfg.nbuses > CDD_MAX_BUSES || g_cfg.njoints < 1 ||
			g_cfg.njoints > CD_MAX_JOINTS || g_cfg.nft > CD_MAX_SENSORS || g_cfg.ntorque > CD_MAX_SENSORS))
		abort();
	return 0;
}
