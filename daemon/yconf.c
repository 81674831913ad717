/* Strict YAML access for the daemon's configuration: see yconf.h. */
#include "daemon/yconf.h"
#include "core/regular_file.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static void set_err(cdd_yaml *y, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void set_err(cdd_yaml *y, const char *fmt, ...)
{
	if (!y->err || y->errlen == 0)
		return;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(y->err, y->errlen, fmt, ap);
	va_end(ap);
}

/* Nesting deeper than this is refused before the document is built: libyaml
 * takes time quadratic in the depth to build it (40 s for 100 000 levels),
 * and no configuration needs more than a handful of levels. */
#define CDD_YAML_MAX_DEPTH 64

/* One pass over the events, stopping at the first collection nested deeper
 * than the cap. Returns 0, -EINVAL (too deep: line in *line, or a syntax
 * error, left for the document load to report), -ENOMEM. */
static int check_depth(FILE *f, size_t *line)
{
	yaml_parser_t p;
	yaml_event_t e;
	int depth = 0, rc = 0;
	if (!yaml_parser_initialize(&p))
		return -ENOMEM;
	yaml_parser_set_input_file(&p, f);
	for (;;) {
		if (!yaml_parser_parse(&p, &e))
			break;   /* a syntax error: the load says where */
		yaml_event_type_t t = e.type;
		size_t l = e.start_mark.line + 1;
		yaml_event_delete(&e);
		if (t == YAML_STREAM_END_EVENT)
			break;
		if (t == YAML_MAPPING_START_EVENT || t == YAML_SEQUENCE_START_EVENT) {
			if (++depth > CDD_YAML_MAX_DEPTH) {
				*line = l;
				rc = -EINVAL;
				break;
			}
		} else if (t == YAML_MAPPING_END_EVENT || t == YAML_SEQUENCE_END_EVENT) {
			depth--;
		}
	}
	yaml_parser_delete(&p);
	return rc;
}

int cdd_yaml_load(cdd_yaml *y, const char *path, char *err, size_t errlen)
{
	memset(y, 0, sizeof(*y));
	y->file = path;
	y->err = err;
	y->errlen = errlen;
	char why[512];
	FILE *f = cd_open_regular(path, CD_CAP_CONFIG, "the configuration", why, sizeof why);
	if (!f) {
		int e = errno;
		set_err(y, "%s", why);
		return e == ENOENT ? -ENOENT : -EINVAL;
	}
	yaml_parser_t p;
	size_t deep = 0;
	int rc = check_depth(f, &deep);
	if (rc == -EINVAL) {
		fclose(f);
		set_err(y, "%s:%zu: expected at most %d levels of nesting, got more", path, deep,
			CDD_YAML_MAX_DEPTH);
		return -EINVAL;
	}
	rewind(f);
	rc = 0;
	if (!yaml_parser_initialize(&p)) {
		fclose(f);
		set_err(y, "%s: cannot initialise the YAML parser", path);
		return -ENOMEM;
	}
	yaml_parser_set_input_file(&p, f);
	if (!yaml_parser_load(&p, &y->doc)) {
		set_err(y, "%s:%zu: YAML syntax error: %s%s%s", path,
			p.problem_mark.line + 1, p.problem ? p.problem : "unknown",
			p.context ? " " : "", p.context ? p.context : "");
		rc = -EINVAL;
		goto out;
	}
	y->loaded = 1;
	yaml_node_t *root = yaml_document_get_root_node(&y->doc);
	if (!root) {
		set_err(y, "%s:1: expected a mapping of sections, got an empty document", path);
		rc = -EINVAL;
	} else if (root->type != YAML_MAPPING_NODE) {
		set_err(y, "%s:%d: expected a mapping of sections at the top level", path,
			cdd_yaml_line(root));
		rc = -EINVAL;
	}
out:
	yaml_parser_delete(&p);
	fclose(f);
	return rc;
}

void cdd_yaml_free(cdd_yaml *y)
{
	if (y->loaded)
		yaml_document_delete(&y->doc);
	y->loaded = 0;
}

yaml_node_t *cdd_yaml_root(cdd_yaml *y)
{
	return yaml_document_get_root_node(&y->doc);
}

int cdd_yaml_line(const yaml_node_t *n)
{
	return n ? (int)n->start_mark.line + 1 : 0;
}

const char *cdd_yaml_text(const yaml_node_t *n)
{
	if (!n || n->type != YAML_SCALAR_NODE)
		return "";
	return (const char *)n->data.scalar.value;
}

static const char *describe(const yaml_node_t *n, char *buf, size_t len)
{
	if (!n)
		return "nothing";
	switch (n->type) {
	case YAML_SCALAR_NODE:
		snprintf(buf, len, "'%.60s'", cdd_yaml_text(n));
		return buf;
	case YAML_SEQUENCE_NODE:
		return "a list";
	case YAML_MAPPING_NODE:
		return "a mapping";
	default:
		return "nothing";
	}
}

int cdd_yaml_error(cdd_yaml *y, const yaml_node_t *n, const char *path, const char *fmt, ...)
{
	char msg[384];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof msg, fmt, ap);
	va_end(ap);
	set_err(y, "%s:%d: key '%s': %s", y->file, cdd_yaml_line(n), path, msg);
	return -EINVAL;
}

yaml_node_t *cdd_yaml_get(cdd_yaml *y, yaml_node_t *map, const char *key)
{
	if (!map || map->type != YAML_MAPPING_NODE)
		return NULL;
	for (yaml_node_pair_t *p = map->data.mapping.pairs.start;
	     p < map->data.mapping.pairs.top; p++) {
		yaml_node_t *k = yaml_document_get_node(&y->doc, p->key);
		if (k && k->type == YAML_SCALAR_NODE && strcmp(cdd_yaml_text(k), key) == 0)
			return yaml_document_get_node(&y->doc, p->value);
	}
	return NULL;
}

int cdd_yaml_check_keys(cdd_yaml *y, yaml_node_t *map, const char *path,
			const char *const *allowed)
{
	char d[80];
	if (!map || map->type != YAML_MAPPING_NODE)
		return cdd_yaml_error(y, map, path, "expected a mapping, got %s",
				      describe(map, d, sizeof d));
	for (yaml_node_pair_t *p = map->data.mapping.pairs.start;
	     p < map->data.mapping.pairs.top; p++) {
		yaml_node_t *k = yaml_document_get_node(&y->doc, p->key);
		const char *name = cdd_yaml_text(k);
		int ok = 0;
		for (const char *const *a = allowed; *a; a++)
			if (strcmp(*a, name) == 0)
				ok = 1;
		/* The same key twice would silently shadow the first. */
		for (yaml_node_pair_t *q = map->data.mapping.pairs.start; ok && q < p; q++)
			if (strcmp(cdd_yaml_text(yaml_document_get_node(&y->doc, q->key)), name) == 0) {
				char full[160];
				snprintf(full, sizeof full, "%s.%s", path, name);
				return cdd_yaml_error(y, k, full, "expected each key once, got it twice");
			}
		if (!ok) {
			char list[300] = "";
			for (const char *const *a = allowed; *a; a++) {
				if (list[0])
					strncat(list, ", ", sizeof list - strlen(list) - 1);
				strncat(list, *a, sizeof list - strlen(list) - 1);
			}
			char full[160];
			snprintf(full, sizeof full, "%s.%s", path, name);
			return cdd_yaml_error(y, k, full, "expected one of %s, got unknown key '%s'",
					      list, name);
		}
	}
	return 0;
}

static int need_scalar(cdd_yaml *y, yaml_node_t *n, const char *path, const char *what)
{
	char d[80];
	if (!n || n->type != YAML_SCALAR_NODE || n->data.scalar.length == 0)
		return cdd_yaml_error(y, n, path, "expected %s, got %s", what,
				      n && n->type == YAML_SCALAR_NODE ? "an empty value"
								       : describe(n, d, sizeof d));
	return 0;
}

int cdd_yaml_int(cdd_yaml *y, yaml_node_t *n, const char *path, long long lo,
		 long long hi, long long *out)
{
	char what[96];
	snprintf(what, sizeof what, "an integer in %lld..%lld", lo, hi);
	if (need_scalar(y, n, path, what))
		return -EINVAL;
	const char *s = cdd_yaml_text(n);
	char *end;
	errno = 0;
	long long v = strtoll(s, &end, 0);
	if (errno || *end || end == s || v < lo || v > hi)
		return cdd_yaml_error(y, n, path, "expected %s, got '%.60s'", what, s);
	*out = v;
	return 0;
}

int cdd_yaml_double(cdd_yaml *y, yaml_node_t *n, const char *path, double lo,
		    double hi, double *out)
{
	char what[96];
	if (isinf(lo) && isinf(hi))
		snprintf(what, sizeof what, "a finite number");
	else
		snprintf(what, sizeof what, "a number in %g..%g", lo, hi);
	if (need_scalar(y, n, path, what))
		return -EINVAL;
	const char *s = cdd_yaml_text(n);
	char *end;
	errno = 0;
	double v = strtod(s, &end);
	if (errno || *end || end == s || !isfinite(v) || v < lo || v > hi)
		return cdd_yaml_error(y, n, path, "expected %s, got '%.60s'", what, s);
	*out = v;
	return 0;
}

int cdd_yaml_bool(cdd_yaml *y, yaml_node_t *n, const char *path, bool *out)
{
	if (need_scalar(y, n, path, "true or false"))
		return -EINVAL;
	const char *s = cdd_yaml_text(n);
	if (!strcasecmp(s, "true") || !strcasecmp(s, "yes") || !strcasecmp(s, "on"))
		*out = true;
	else if (!strcasecmp(s, "false") || !strcasecmp(s, "no") || !strcasecmp(s, "off"))
		*out = false;
	else
		return cdd_yaml_error(y, n, path, "expected true or false, got '%.60s'", s);
	return 0;
}

int cdd_yaml_str(cdd_yaml *y, yaml_node_t *n, const char *path, char *out, size_t cap)
{
	char what[64];
	snprintf(what, sizeof what, "a string of 1..%zu characters", cap - 1);
	if (need_scalar(y, n, path, what))
		return -EINVAL;
	if (n->data.scalar.length >= cap)
		return cdd_yaml_error(y, n, path, "expected %s, got %zu characters", what,
				      n->data.scalar.length);
	memcpy(out, n->data.scalar.value, n->data.scalar.length + 1);
	return 0;
}

int cdd_yaml_enum(cdd_yaml *y, yaml_node_t *n, const char *path,
		  const char *const *choices, int *out)
{
	char list[200] = "";
	for (const char *const *c = choices; *c; c++) {
		if (list[0])
			strncat(list, " | ", sizeof list - strlen(list) - 1);
		strncat(list, *c, sizeof list - strlen(list) - 1);
	}
	if (need_scalar(y, n, path, list))
		return -EINVAL;
	for (int i = 0; choices[i]; i++)
		if (strcmp(choices[i], cdd_yaml_text(n)) == 0) {
			*out = i;
			return 0;
		}
	return cdd_yaml_error(y, n, path, "expected %s, got '%.60s'", list, cdd_yaml_text(n));
}

int cdd_yaml_seq_len(yaml_node_t *n)
{
	if (!n || n->type != YAML_SEQUENCE_NODE)
		return -1;
	return (int)(n->data.sequence.items.top - n->data.sequence.items.start);
}

yaml_node_t *cdd_yaml_seq_item(cdd_yaml *y, yaml_node_t *n, int i)
{
	if (i < 0 || i >= cdd_yaml_seq_len(n))
		return NULL;
	return yaml_document_get_node(&y->doc, n->data.sequence.items.start[i]);
}

int cdd_yaml_doubles(cdd_yaml *y, yaml_node_t *n, const char *path, int count,
		     double *out, int *got)
{
	char d[80];
	int len = cdd_yaml_seq_len(n);
	int want_lo = count < 0 ? 1 : count, want_hi = count < 0 ? -count : count;
	if (len < want_lo || len > want_hi) {
		char what[48], found[80];
		if (want_lo == want_hi)
			snprintf(what, sizeof what, "%d", want_lo);
		else
			snprintf(what, sizeof what, "%d..%d", want_lo, want_hi);
		if (len < 0)
			snprintf(d, sizeof d, "%s", describe(n, found, sizeof found));
		else
			snprintf(d, sizeof d, "a list of %d", len);
		return cdd_yaml_error(y, n, path, "expected a list of %s numbers, got %s", what, d);
	}
	for (int i = 0; i < len; i++) {
		char p[160];
		snprintf(p, sizeof p, "%s[%d]", path, i);
		if (cdd_yaml_double(y, cdd_yaml_seq_item(y, n, i), p, -INFINITY, INFINITY, &out[i]))
			return -EINVAL;
	}
	if (got)
		*got = len;
	return 0;
}
