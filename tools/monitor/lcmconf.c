/* Reads the `lcm:` section of a contactd YAML file (see lcmconf.h). */
#include "tools/monitor/lcmconf.h"
#include "core/regular_file.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>
#include <yaml.h>

void cdt_lcmconf_defaults(cdt_lcmconf *c)
{
	memset(c, 0, sizeof *c);
	snprintf(c->status, sizeof c->status, "%s", CDT_DEFAULT_STATUS);
	snprintf(c->residual, sizeof c->residual, "%s", CDT_DEFAULT_RESIDUAL);
	snprintf(c->contacts, sizeof c->contacts, "%s", CDT_DEFAULT_CONTACTS);
	snprintf(c->command, sizeof c->command, "%s", CDT_DEFAULT_COMMAND);
	snprintf(c->ack, sizeof c->ack, "%s", CDT_DEFAULT_ACK);
}

/* Where a key/value of the `lcm:` section lands, or NULL when it is not ours. */
static char *slot(cdt_lcmconf *c, const char *parent, const char *key, size_t *cap)
{
	static const char *names[] = { "status", "residual", "contacts", "command", "ack" };
	char *dst[5] = { c->status, c->residual, c->contacts, c->command, c->ack };
	*cap = CDT_NAME_MAX;
	if (!parent && strcmp(key, "url") == 0) {
		*cap = sizeof c->url;
		return c->url;
	}
	if (!parent && strcmp(key, "network") == 0) {
		*cap = sizeof c->network;
		return c->network;
	}
	if (!parent && strcmp(key, "public_key") == 0) {
		*cap = sizeof c->public_key;
		return c->public_key;
	}
	for (int i = 0; i < 5; i++) {
		char flat[64];
		snprintf(flat, sizeof flat, "%s_channel", names[i]);
		if (!parent && strcmp(key, flat) == 0)
			return dst[i];
		if (parent && strcmp(parent, "channels") == 0 && strcmp(key, names[i]) == 0)
			return dst[i];
	}
	return NULL;
}

static const char *event_name(const yaml_event_t *e)
{
	switch (e->type) {
	case YAML_MAPPING_START_EVENT: return "a mapping";
	case YAML_SEQUENCE_START_EVENT: return "a sequence";
	case YAML_ALIAS_EVENT: return "an alias";
	default: return "something else";
	}
}

/* Parser state: depth 0 = stream/document, 1 = top-level mapping, 2 = inside
 * lcm:, 3 = inside lcm.<key>: mapping. Deeper nesting is skipped. */
int cdt_lcmconf_load(const char *path, cdt_lcmconf *c, char *err, size_t errlen)
{
	FILE *f = cd_open_regular(path, CD_CAP_CONFIG, "the configuration", err, errlen);
	if (!f)
		return errno == ENOENT ? -ENOENT : -EINVAL;
	yaml_parser_t p;
	yaml_event_t e;
	int rc = 0;
	if (!yaml_parser_initialize(&p)) {
		snprintf(err, errlen, "%s: cannot initialise the YAML parser", path);
		fclose(f);
		return -ENOMEM;
	}
	yaml_parser_set_input_file(&p, f);

	int depth = 0;               /* mapping nesting */
	int skip = 0;                /* nested collections being skipped */
	int in_lcm = 0;              /* depth at which lcm: mapping was entered (0 = not) */
	char key[3][CDT_NAME_MAX];   /* pending key per depth (1..3), "" = expecting a key */
	char parent[CDT_NAME_MAX] = "";
	memset(key, 0, sizeof key);

	for (;;) {
		if (!yaml_parser_parse(&p, &e)) {
			snprintf(err, errlen, "%s:%zu: not valid YAML: %s", path,
				 p.problem_mark.line + 1, p.problem ? p.problem : "parse error");
			rc = -EINVAL;
			break;
		}
		int line = (int)e.start_mark.line + 1;
		if (e.type == YAML_STREAM_END_EVENT) {
			yaml_event_delete(&e);
			break;
		}
		if (skip) {
			if (e.type == YAML_MAPPING_START_EVENT || e.type == YAML_SEQUENCE_START_EVENT)
				skip++;
			else if (e.type == YAML_MAPPING_END_EVENT || e.type == YAML_SEQUENCE_END_EVENT)
				skip--;
			yaml_event_delete(&e);
			continue;
		}
		char *k = depth >= 1 && depth <= 3 ? key[depth - 1] : NULL;
		size_t cap;
		switch (e.type) {
		case YAML_MAPPING_START_EVENT:
		case YAML_SEQUENCE_START_EVENT:
			if (depth == 0 && e.type == YAML_MAPPING_START_EVENT) {
				depth = 1;
			} else if (depth == 1 && k[0] && strcmp(k, "lcm") == 0 &&
				   e.type == YAML_MAPPING_START_EVENT) {
				depth = 2;
				in_lcm = 1;
			} else if ((depth == 2 || depth == 3) && k[0] &&
				   slot(c, depth == 3 ? parent : NULL, k, &cap)) {
				snprintf(err, errlen, "%s:%d: key 'lcm.%s%s%s': expected a string, got %s",
					 path, line, depth == 3 ? parent : "", depth == 3 ? "." : "", k,
					 event_name(&e));
				rc = -EINVAL;
				goto out;
			} else if (depth == 2 && k[0] && e.type == YAML_MAPPING_START_EVENT) {
				snprintf(parent, sizeof parent, "%s", k);
				depth = 3;
			} else if (depth == 1 && k[0] && strcmp(k, "lcm") == 0) {
				snprintf(err, errlen, "%s:%d: key 'lcm': expected a mapping, got %s",
					 path, line, event_name(&e));
				rc = -EINVAL;
				goto out;
			} else {
				skip = 1;
				if (k)
					k[0] = 0;
			}
			break;
		case YAML_MAPPING_END_EVENT:
			if (depth >= 1 && depth <= 3)
				key[depth - 1][0] = 0;
			depth--;
			if (depth >= 1 && depth <= 3)
				key[depth - 1][0] = 0;
			if (depth == 2)
				parent[0] = 0;
			if (depth == 1 && in_lcm)
				in_lcm = 0;
			break;
		case YAML_SCALAR_EVENT: {
			const char *v = (const char *)e.data.scalar.value;
			if (!k)
				break;
			if (!k[0]) {
				if (strlen(v) >= CDT_NAME_MAX) {
					/* too long to be one of our keys; remember that it is not */
					snprintf(k, CDT_NAME_MAX, "%s", "\x01");
				} else {
					snprintf(k, CDT_NAME_MAX, "%s", v);
				}
				break;
			}
			if (depth >= 2) {
				char *dst = slot(c, depth == 3 ? parent : NULL, k, &cap);
				if (dst) {
					if (strlen(v) >= cap || (dst != c->url && !v[0])) {
						snprintf(err, errlen,
							 "%s:%d: key 'lcm.%s%s%s': expected a non-empty name shorter than %zu characters, got '%.40s%s'",
							 path, line, depth == 3 ? parent : "", depth == 3 ? "." : "", k,
							 cap, v, strlen(v) > 40 ? "..." : "");
						rc = -EINVAL;
						goto out;
					}
					snprintf(dst, cap, "%s", v);
				}
			}
			k[0] = 0;
			break;
		}
		case YAML_ALIAS_EVENT:
			if (k)
				k[0] = 0;
			break;
		default:
			break;
		}
		yaml_event_delete(&e);
		continue;
out:
		yaml_event_delete(&e);
		break;
	}
	yaml_parser_delete(&p);
	fclose(f);
	/* A relative public key is the configuration file's neighbour, as for the daemon. */
	if (!rc && c->public_key[0] && c->public_key[0] != '/') {
		const char *slash = strrchr(path, '/');
		char full[sizeof c->public_key];
		if (slash && snprintf(full, sizeof full, "%.*s/%s", (int)(slash - path), path, c->public_key) <
				     (int)sizeof full)
			snprintf(c->public_key, sizeof c->public_key, "%s", full);
	}
	return rc;
}

int cdt_lcmconf_network(const cdt_lcmconf *c)
{
	return !strcasecmp(c->network, "true") || !strcasecmp(c->network, "yes") || !strcasecmp(c->network, "on");
}

static int exists(const char *p)
{
	return access(p, R_OK) == 0;
}

int cdt_default_config(const char *argv0, char *out, size_t len)
{
	const char *env = getenv("CONTACTD_CONFIG");
	if (env && env[0]) {
		/* named explicitly: a missing file is the caller's error to report */
		snprintf(out, len, "%s", env);
		return 0;
	}
	char self[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
	if (n <= 0) {
		if (!argv0 || !realpath(argv0, self))
			self[0] = 0;
	} else {
		self[n] = 0;
	}
	char *slash = strrchr(self, '/');
	if (slash) {
		*slash = 0;
		char cand[PATH_MAX + 64];
		snprintf(cand, sizeof cand, "%s/../../config/rig.yaml", self);
		if (exists(cand)) {
			snprintf(out, len, "%s", cand);
			return 0;
		}
		if (exists("/etc/contactd/contactd.yaml")) {
			snprintf(out, len, "%s", "/etc/contactd/contactd.yaml");
			return 0;
		}
		snprintf(cand, sizeof cand, "%s/../share/contactd/rig.yaml", self);
		if (exists(cand)) {
			snprintf(out, len, "%s", cand);
			return 0;
		}
	}
	return -ENOENT;
}
