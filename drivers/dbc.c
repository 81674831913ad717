/* contactd drivers: DBC reader (load time, allocates) and signal codec
 * (RT-safe, allocates nothing). */
#include "drivers/dbc.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ parser */

#define VFF_MAX_NAMES 32
#define INDEPENDENT_MSG_ID 0xC0000000u /* Vector's pseudo message for orphan signals */

typedef struct pmsg {
	cd_dbc_message m;
	uint32_t raw_id;   /* DBC id as written (bit 31 = extended) */
	int      vff;      /* VFrameFormat value, -1 if not set */
	bool     drop;     /* pseudo message: parsed, then discarded */
} pmsg;

typedef struct psig {
	cd_dbc_signal s;
	uint32_t msg;      /* index into the parser's message list */
} psig;

typedef struct valtype {
	uint32_t raw_id;
	char     sig[CD_NAME_MAX];
	int      type;
	uint32_t line;
} valtype;

typedef struct parser {
	const char *s;
	size_t      n, i;
	uint32_t    line;
	const char *src;
	char       *err;
	size_t      errsz;

	pmsg    *msgs;   size_t n_msgs, cap_msgs;
	psig    *sigs;   size_t n_sigs, cap_sigs;
	valtype *vts;    size_t n_vts, cap_vts;
	char     vff_names[VFF_MAX_NAMES][CD_NAME_MAX];
	int      n_vff_names;   /* -1: no BA_DEF_ seen */
	int      vff_default;   /* index, -1 if none */
	char     vff_default_name[CD_NAME_MAX];
} parser;

static int perr(parser *p, uint32_t line, const char *fmt, ...)
{
	if (p->errsz) {
		int k = snprintf(p->err, p->errsz, "%s:%u: ", p->src, line);
		if (k >= 0 && (size_t)k < p->errsz) {
			va_list ap;
			va_start(ap, fmt);
			vsnprintf(p->err + k, p->errsz - (size_t)k, fmt, ap);
			va_end(ap);
		}
	}
	return -EINVAL;
}

/* Text of the token at the cursor, for "got '...'" in messages. */
static const char *got(parser *p, char buf[32])
{
	size_t j = p->i, k = 0;
	if (j >= p->n)
		return "end of file";
	if (p->s[j] == '\n' || p->s[j] == '\r')
		return "end of line";
	while (j < p->n && k < 24 && !isspace((unsigned char)p->s[j])) {
		unsigned char c = (unsigned char)p->s[j++];
		buf[k++] = (c >= 32 && c < 127) ? (char)c : '?';
	}
	buf[k] = '\0';
	return buf;
}

#define EXPECT(p, what)                                                              \
	do {                                                                             \
		char gb_[32];                                                                \
		return perr((p), (p)->line, "expected %s, got '%s'", (what), got((p), gb_)); \
	} while (0)

static void skip_blank(parser *p) /* spaces and tabs only */
{
	while (p->i < p->n && (p->s[p->i] == ' ' || p->s[p->i] == '\t' || p->s[p->i] == '\r'))
		p->i++;
}

static void skip_ws(parser *p) /* including newlines */
{
	while (p->i < p->n && isspace((unsigned char)p->s[p->i])) {
		if (p->s[p->i] == '\n')
			p->line++;
		p->i++;
	}
}

static bool at_eol(parser *p)
{
	skip_blank(p);
	return p->i >= p->n || p->s[p->i] == '\n';
}

static bool ident_start(char c) { return isalpha((unsigned char)c) || c == '_'; }
static bool ident_char(char c) { return isalnum((unsigned char)c) || c == '_'; }

/* Identifier on the current line. */
static int tok_ident(parser *p, char *out, size_t outsz, const char *what)
{
	skip_blank(p);
	if (p->i >= p->n || !ident_start(p->s[p->i]))
		EXPECT(p, what);
	size_t j = p->i;
	while (j < p->n && ident_char(p->s[j]))
		j++;
	if (j - p->i >= outsz)
		return perr(p, p->line, "%s longer than %zu characters", what, outsz - 1);
	memcpy(out, p->s + p->i, j - p->i);
	out[j - p->i] = '\0';
	p->i = j;
	return 0;
}

static int tok_char(parser *p, char c, const char *what)
{
	skip_blank(p);
	if (p->i >= p->n || p->s[p->i] != c)
		EXPECT(p, what);
	p->i++;
	return 0;
}

static int tok_uint(parser *p, uint64_t *v, const char *what)
{
	skip_blank(p);
	if (p->i >= p->n || !isdigit((unsigned char)p->s[p->i]))
		EXPECT(p, what);
	uint64_t x = 0;
	while (p->i < p->n && isdigit((unsigned char)p->s[p->i])) {
		unsigned d = (unsigned)(p->s[p->i] - '0');
		if (x > (UINT64_MAX - d) / 10)
			return perr(p, p->line, "%s too large", what);
		x = x * 10 + d;
		p->i++;
	}
	*v = x;
	return 0;
}

static int tok_int(parser *p, int64_t *v, const char *what)
{
	skip_blank(p);
	bool neg = false;
	if (p->i < p->n && (p->s[p->i] == '-' || p->s[p->i] == '+')) {
		neg = p->s[p->i] == '-';
		p->i++;
	}
	uint64_t u;
	int rc = tok_uint(p, &u, what);
	if (rc)
		return rc;
	if (u > (uint64_t)INT64_MAX)
		return perr(p, p->line, "%s too large", what);
	*v = neg ? -(int64_t)u : (int64_t)u;
	return 0;
}

static int tok_number(parser *p, double *v, const char *what)
{
	skip_blank(p);
	size_t j = p->i;
	char buf[64];
	while (j < p->n && (isdigit((unsigned char)p->s[j]) || p->s[j] == '.' || p->s[j] == 'e' ||
	                    p->s[j] == 'E' || p->s[j] == '+' || p->s[j] == '-'))
		j++;
	if (j == p->i || j - p->i >= sizeof buf)
		EXPECT(p, what);
	memcpy(buf, p->s + p->i, j - p->i);
	buf[j - p->i] = '\0';
	char *end;
	errno = 0;
	double x = strtod(buf, &end);
	if (*end != '\0' || end == buf)
		EXPECT(p, what);
	if (!isfinite(x))
		return perr(p, p->line, "%s must be finite, got '%s'", what, buf);
	p->i = j;
	*v = x;
	return 0;
}

/* Quoted string (may span lines; \" and \\ escapes).  out may be NULL. */
static int tok_string(parser *p, char *out, size_t outsz, const char *what)
{
	skip_ws(p);
	if (p->i >= p->n || p->s[p->i] != '"')
		EXPECT(p, what);
	uint32_t line0 = p->line;
	size_t k = 0;
	p->i++;
	for (;;) {
		if (p->i >= p->n)
			return perr(p, line0, "unterminated string (%s)", what);
		char c = p->s[p->i++];
		if (c == '"')
			break;
		if (c == '\\' && p->i < p->n) {
			c = p->s[p->i++];
		}
		if (c == '\n')
			p->line++;
		if (out) {
			if (k + 1 >= outsz)
				return perr(p, line0, "%s longer than %zu characters", what, outsz - 1);
			out[k++] = c;
		}
	}
	if (out)
		out[k] = '\0';
	return 0;
}

/* Skips a statement up to and including its ';' (strings may contain ';'). */
static int skip_statement(parser *p, const char *kw, uint32_t line0)
{
	while (p->i < p->n) {
		char c = p->s[p->i];
		if (c == '"') {
			int rc = tok_string(p, NULL, 0, "string");
			if (rc)
				return rc;
			continue;
		}
		if (c == '\n')
			p->line++;
		p->i++;
		if (c == ';')
			return 0;
	}
	return perr(p, line0, "expected ';' ending the %s statement, got end of file", kw);
}

static void skip_line(parser *p)
{
	while (p->i < p->n && p->s[p->i] != '\n')
		p->i++;
}

static int grow(void **arr, size_t *cap, size_t need, size_t elem)
{
	if (need <= *cap)
		return 0;
	size_t nc = *cap ? *cap * 2 : 16;
	while (nc < need)
		nc *= 2;
	void *q = realloc(*arr, nc * elem);
	if (!q)
		return -ENOMEM;
	*arr = q;
	*cap = nc;
	return 0;
}

static int parse_bo(parser *p)
{
	uint64_t id, len;
	int rc;
	uint32_t line = p->line;
	if ((rc = tok_uint(p, &id, "message id")))
		return rc;
	if (id > 0xFFFFFFFFull)
		return perr(p, line, "message id %llu does not fit 32 bits", (unsigned long long)id);
	if ((rc = grow((void **)&p->msgs, &p->cap_msgs, p->n_msgs + 1, sizeof(pmsg))))
		return perr(p, line, "out of memory"), rc;
	pmsg *m = &p->msgs[p->n_msgs];
	memset(m, 0, sizeof *m);
	m->raw_id = (uint32_t)id;
	m->vff = -1;
	m->m.mux_switch = -1;
	m->m.line = line;
	if ((rc = tok_ident(p, m->m.name, sizeof m->m.name, "message name")))
		return rc;
	if ((rc = tok_char(p, ':', "':' after the message name")))
		return rc;
	if ((rc = tok_uint(p, &len, "message length in bytes")))
		return rc;
	if (len > 64)
		return perr(p, line, "message '%s': length %llu exceeds 64 bytes", m->m.name,
		            (unsigned long long)len);
	m->m.len = (uint8_t)len;
	if (!at_eol(p)) {
		if ((rc = tok_ident(p, m->m.sender, sizeof m->m.sender, "transmitter node name")))
			return rc;
	}
	if (!at_eol(p))
		EXPECT(p, "end of line after the BO_ transmitter");
	if (m->raw_id == INDEPENDENT_MSG_ID) {
		m->drop = true;
	} else if (m->raw_id & 0x80000000u) {
		m->m.ext = true;
		m->m.id = m->raw_id & 0x1FFFFFFFu;
		if (m->raw_id & 0x60000000u)
			return perr(p, line, "message '%s': extended id 0x%X exceeds 29 bits", m->m.name,
			            m->raw_id & 0x7FFFFFFFu);
	} else {
		m->m.id = m->raw_id;
		if (m->m.id > CD_SFF_MASK)
			return perr(p, line,
			            "message '%s': standard id %u exceeds 0x7FF (extended ids have bit 31 set)",
			            m->m.name, m->m.id);
	}
	p->n_msgs++;
	return 0;
}

static int parse_sg(parser *p)
{
	int rc;
	uint32_t line = p->line;
	if (p->n_msgs == 0)
		return perr(p, line, "SG_ before any BO_ message");
	if ((rc = grow((void **)&p->sigs, &p->cap_sigs, p->n_sigs + 1, sizeof(psig))))
		return perr(p, line, "out of memory"), rc;
	psig *ps = &p->sigs[p->n_sigs];
	memset(ps, 0, sizeof *ps);
	ps->msg = (uint32_t)(p->n_msgs - 1);
	cd_dbc_signal *s = &ps->s;
	s->line = line;
	if ((rc = tok_ident(p, s->name, sizeof s->name, "signal name")))
		return rc;
	skip_blank(p);
	if (p->i < p->n && (p->s[p->i] == 'M' || p->s[p->i] == 'm')) {
		char mx[24];
		if ((rc = tok_ident(p, mx, sizeof mx, "multiplexer indicator (M or mN)")))
			return rc;
		if (strcmp(mx, "M") == 0) {
			s->mux = CD_MUX_SWITCH;
		} else {
			char *end;
			if (mx[0] != 'm' || !isdigit((unsigned char)mx[1]))
				return perr(p, line, "signal '%s': expected multiplexer indicator M or mN, got '%s'",
				            s->name, mx);
			unsigned long v = strtoul(mx + 1, &end, 10);
			if (*end == 'M')
				return perr(p, line,
				            "signal '%s': extended multiplexing ('%s') is not supported", s->name, mx);
			if (*end != '\0' || v > 0xFFFFFFFFul)
				return perr(p, line, "signal '%s': expected multiplexer indicator mN, got '%s'",
				            s->name, mx);
			s->mux = CD_MUX_MUXED;
			s->mux_value = (uint32_t)v;
		}
	}
	if ((rc = tok_char(p, ':', "':' after the signal name")))
		return rc;
	uint64_t start, length;
	if ((rc = tok_uint(p, &start, "start bit")))
		return rc;
	if ((rc = tok_char(p, '|', "'|' between start bit and length")))
		return rc;
	if ((rc = tok_uint(p, &length, "signal length in bits")))
		return rc;
	if ((rc = tok_char(p, '@', "'@' before the byte order")))
		return rc;
	skip_blank(p);
	if (p->i < p->n && (p->s[p->i] == '0' || p->s[p->i] == '1'))
		s->order = p->s[p->i++] == '1' ? CD_ORDER_INTEL : CD_ORDER_MOTOROLA;
	else
		EXPECT(p, "byte order 0 (Motorola) or 1 (Intel)");
	if (p->i < p->n && (p->s[p->i] == '+' || p->s[p->i] == '-'))
		s->is_signed = p->s[p->i++] == '-';
	else
		EXPECT(p, "'+' (unsigned) or '-' (signed)");
	if ((rc = tok_char(p, '(', "'(' before the factor")))
		return rc;
	if ((rc = tok_number(p, &s->factor, "factor")))
		return rc;
	if ((rc = tok_char(p, ',', "',' between factor and offset")))
		return rc;
	if ((rc = tok_number(p, &s->offset, "offset")))
		return rc;
	if ((rc = tok_char(p, ')', "')' after the offset")))
		return rc;
	if ((rc = tok_char(p, '[', "'[' before the minimum")))
		return rc;
	if ((rc = tok_number(p, &s->min, "minimum")))
		return rc;
	if ((rc = tok_char(p, '|', "'|' between minimum and maximum")))
		return rc;
	if ((rc = tok_number(p, &s->max, "maximum")))
		return rc;
	if ((rc = tok_char(p, ']', "']' after the maximum")))
		return rc;
	skip_blank(p);
	if (p->i >= p->n || p->s[p->i] != '"')
		EXPECT(p, "quoted unit");
	{
		/* Units only select an SI factor; an overlong one is kept truncated. */
		char unit[256];
		if ((rc = tok_string(p, unit, sizeof unit, "unit")))
			return rc;
		snprintf(s->unit, sizeof s->unit, "%.*s", (int)sizeof s->unit - 1, unit);
	}
	/* Receivers: comma-separated node names up to the end of the line. */
	while (!at_eol(p)) {
		char node[CD_NAME_MAX];
		if ((rc = tok_ident(p, node, sizeof node, "receiver node name")))
			return rc;
		skip_blank(p);
		if (p->i < p->n && p->s[p->i] == ',')
			p->i++;
	}
	if (length == 0 || length > 64)
		return perr(p, line, "signal '%s': length %llu bits, expected 1..64", s->name,
		            (unsigned long long)length);
	if (start >= 512)
		return perr(p, line, "signal '%s': start bit %llu beyond a 64-byte frame", s->name,
		            (unsigned long long)start);
	if (s->factor == 0.0)
		return perr(p, line, "signal '%s': factor must not be 0", s->name);
	if (s->min > s->max)
		return perr(p, line, "signal '%s': minimum %g above maximum %g", s->name, s->min, s->max);
	s->start = (uint16_t)start;
	s->length = (uint8_t)length;
	p->n_sigs++;
	return 0;
}

static int parse_valtype(parser *p, uint32_t line)
{
	int rc;
	uint64_t id;
	int64_t t;
	if ((rc = grow((void **)&p->vts, &p->cap_vts, p->n_vts + 1, sizeof(valtype))))
		return perr(p, line, "out of memory"), rc;
	valtype *v = &p->vts[p->n_vts];
	memset(v, 0, sizeof *v);
	v->line = line;
	if ((rc = tok_uint(p, &id, "message id")))
		return rc;
	v->raw_id = (uint32_t)id;
	if ((rc = tok_ident(p, v->sig, sizeof v->sig, "signal name")))
		return rc;
	if ((rc = tok_char(p, ':', "':' after the signal name")))
		return rc;
	if ((rc = tok_int(p, &t, "value type 0, 1 or 2")))
		return rc;
	if (t < 0 || t > 3)
		return perr(p, line, "SIG_VALTYPE_ for '%s': expected 0, 1 (float) or 2 (double), got %lld",
		            v->sig, (long long)t);
	if (t == 3)
		return perr(p, line, "SIG_VALTYPE_ for '%s': type 3 is not supported", v->sig);
	v->type = (int)t;
	if ((rc = tok_char(p, ';', "';' ending SIG_VALTYPE_")))
		return rc;
	p->n_vts++;
	return 0;
}

/* BA_DEF_ BO_ "VFrameFormat" ENUM "a","b",...;  -- other definitions skipped. */
static int parse_ba_def(parser *p, uint32_t line)
{
	size_t save = p->i;
	uint32_t save_line = p->line;
	char kw[CD_NAME_MAX], name[CD_NAME_MAX];
	int rc;
	skip_blank(p);
	if (p->i < p->n && ident_start(p->s[p->i])) {
		if (tok_ident(p, kw, sizeof kw, "object type") == 0 && strcmp(kw, "BO_") == 0) {
			skip_blank(p);
			if (p->i < p->n && p->s[p->i] == '"' &&
			    tok_string(p, name, sizeof name, "attribute name") == 0 &&
			    strcmp(name, "VFrameFormat") == 0) {
				if ((rc = tok_ident(p, kw, sizeof kw, "attribute type")))
					return rc;
				if (strcmp(kw, "ENUM") != 0)
					return perr(p, line, "VFrameFormat: expected ENUM, got '%s'", kw);
				p->n_vff_names = 0;
				for (;;) {
					skip_ws(p);
					if (p->i < p->n && p->s[p->i] == ';') {
						p->i++;
						return 0;
					}
					if (p->n_vff_names >= VFF_MAX_NAMES)
						return perr(p, line, "VFrameFormat: more than %d enum values",
						            VFF_MAX_NAMES);
					if ((rc = tok_string(p, p->vff_names[p->n_vff_names],
					                     sizeof p->vff_names[0], "VFrameFormat enum value")))
						return rc;
					p->n_vff_names++;
					skip_ws(p);
					if (p->i < p->n && p->s[p->i] == ',')
						p->i++;
				}
			}
		}
	}
	p->i = save;
	p->line = save_line;
	return skip_statement(p, "BA_DEF_", line);
}

/* BA_DEF_DEF_ "VFrameFormat" "StandardCAN"; */
static int parse_ba_def_def(parser *p, uint32_t line)
{
	size_t save = p->i;
	uint32_t save_line = p->line;
	char name[CD_NAME_MAX];
	skip_blank(p);
	if (p->i < p->n && p->s[p->i] == '"' && tok_string(p, name, sizeof name, "attribute name") == 0 &&
	    strcmp(name, "VFrameFormat") == 0) {
		skip_blank(p);
		if (p->i < p->n && p->s[p->i] == '"') {
			int rc = tok_string(p, p->vff_default_name, sizeof p->vff_default_name,
			                    "VFrameFormat default");
			if (rc)
				return rc;
		} else {
			int64_t v;
			int rc = tok_int(p, &v, "VFrameFormat default");
			if (rc)
				return rc;
			p->vff_default = (int)v;
		}
		return tok_char(p, ';', "';' ending BA_DEF_DEF_");
	}
	p->i = save;
	p->line = save_line;
	return skip_statement(p, "BA_DEF_DEF_", line);
}

/* BA_ "VFrameFormat" BO_ <id> <value>; */
static int parse_ba(parser *p, uint32_t line)
{
	size_t save = p->i;
	uint32_t save_line = p->line;
	char name[CD_NAME_MAX], kw[16];
	skip_blank(p);
	if (p->i < p->n && p->s[p->i] == '"' && tok_string(p, name, sizeof name, "attribute name") == 0 &&
	    strcmp(name, "VFrameFormat") == 0) {
		int rc;
		uint64_t id;
		int64_t v;
		if ((rc = tok_ident(p, kw, sizeof kw, "BO_")))
			return rc;
		if (strcmp(kw, "BO_") != 0)
			return perr(p, line, "VFrameFormat: expected BO_, got '%s'", kw);
		if ((rc = tok_uint(p, &id, "message id")))
			return rc;
		if ((rc = tok_int(p, &v, "VFrameFormat value")))
			return rc;
		if ((rc = tok_char(p, ';', "';' ending BA_")))
			return rc;
		for (size_t k = 0; k < p->n_msgs; k++)
			if (p->msgs[k].raw_id == (uint32_t)id) {
				p->msgs[k].vff = (int)v;
				return 0;
			}
		return perr(p, line, "VFrameFormat for unknown message id %llu", (unsigned long long)id);
	}
	p->i = save;
	p->line = save_line;
	return skip_statement(p, "BA_", line);
}

/* Statements (other than the ones parsed) that end at the end of their line. */
static bool line_statement(const char *kw)
{
	return strcmp(kw, "VERSION") == 0 || strcmp(kw, "BS_") == 0 || strcmp(kw, "BU_") == 0;
}

static bool vff_is_fd(const parser *p, int v)
{
	if (p->n_vff_names > 0) {
		if (v < 0 || v >= p->n_vff_names)
			return false;
		const char *n = p->vff_names[v];
		size_t l = strlen(n);
		return l >= 3 && strcmp(n + l - 3, "_FD") == 0;
	}
	return v == 14 || v == 15; /* the Vector enum order when no definition is given */
}

static int cmp_msg(const void *a, const void *b)
{
	const pmsg *x = a, *y = b;
	if (x->m.ext != y->m.ext)
		return x->m.ext ? 1 : -1;
	return x->m.id < y->m.id ? -1 : x->m.id > y->m.id;
}

static int finish(parser *p, cd_dbc *db)
{
	/* Default frame format for messages without a BA_. */
	int vdef = p->vff_default;
	if (p->vff_default_name[0] && p->n_vff_names > 0)
		for (int k = 0; k < p->n_vff_names; k++)
			if (strcmp(p->vff_names[k], p->vff_default_name) == 0)
				vdef = k;

	for (size_t k = 0; k < p->n_msgs; k++) {
		pmsg *m = &p->msgs[k];
		if (m->drop)
			continue;
		int v = m->vff >= 0 ? m->vff : vdef;
		m->m.fd = m->m.len > 8 || (v >= 0 && vff_is_fd(p, v));
		if (m->m.fd && !cd_len_valid(m->m.len, true))
			return perr(p, m->m.line,
			            "message '%s': length %u is not a CAN FD length (0-8, 12, 16, 20, 24, 32, 48, 64)",
			            m->m.name, m->m.len);
		for (size_t j = k + 1; j < p->n_msgs; j++) {
			if (p->msgs[j].drop)
				continue;
			if (p->msgs[j].raw_id == m->raw_id)
				return perr(p, p->msgs[j].m.line, "message '%s': id %u already used by '%s' (line %u)",
				            p->msgs[j].m.name, m->m.id, m->m.name, m->m.line);
			if (strcmp(p->msgs[j].m.name, m->m.name) == 0)
				return perr(p, p->msgs[j].m.line, "message name '%s' already used (line %u)",
				            m->m.name, m->m.line);
		}
	}
	/* Value types. */
	for (size_t k = 0; k < p->n_vts; k++) {
		valtype *v = &p->vts[k];
		bool found = false;
		for (size_t j = 0; j < p->n_sigs && !found; j++) {
			psig *s = &p->sigs[j];
			if (p->msgs[s->msg].raw_id == v->raw_id && strcmp(s->s.name, v->sig) == 0) {
				s->s.val_type = (uint8_t)v->type;
				found = true;
			}
		}
		if (!found)
			return perr(p, v->line, "SIG_VALTYPE_: no signal '%s' in message id %u", v->sig, v->raw_id);
	}
	/* Per-signal checks. */
	for (size_t j = 0; j < p->n_sigs; j++) {
		psig *ps = &p->sigs[j];
		cd_dbc_signal *s = &ps->s;
		pmsg *m = &p->msgs[ps->msg];
		if (m->drop)
			continue;
		if (s->val_type == CD_VAL_FLOAT32 && s->length != 32)
			return perr(p, s->line, "signal '%s': float signals have 32 bits, got %u", s->name, s->length);
		if (s->val_type == CD_VAL_FLOAT64 && s->length != 64)
			return perr(p, s->line, "signal '%s': double signals have 64 bits, got %u", s->name, s->length);
		unsigned lin = s->order == CD_ORDER_INTEL ? s->start
		                                          : (unsigned)(s->start / 8 * 8 + 7 - s->start % 8);
		if (lin + s->length > 8u * m->m.len)
			return perr(p, s->line, "signal '%s': bits %u..%u lie outside the %u-byte message '%s'",
			            s->name, lin, lin + s->length - 1, m->m.len, m->m.name);
		s->lin_first = (uint16_t)lin;
		/* SG_ lines follow their BO_, so a message's signals are contiguous. */
		for (size_t i = j + 1; i < p->n_sigs && p->sigs[i].msg == ps->msg; i++)
			if (strcmp(p->sigs[i].s.name, s->name) == 0)
				return perr(p, p->sigs[i].s.line, "signal '%s' already defined in message '%s' (line %u)",
				            s->name, m->m.name, s->line);
	}
	/* Count and lay out. */
	size_t nm = 0, ns = 0;
	for (size_t k = 0; k < p->n_msgs; k++)
		if (!p->msgs[k].drop)
			nm++;
	for (size_t j = 0; j < p->n_sigs; j++)
		if (!p->msgs[p->sigs[j].msg].drop)
			ns++;
	/* Sort a copy of the message records, remembering where each went. */
	pmsg *sorted = calloc(nm ? nm : 1, sizeof *sorted);
	db->messages = calloc(nm ? nm : 1, sizeof *db->messages);
	db->signals = calloc(ns ? ns : 1, sizeof *db->signals);
	if (!sorted || !db->messages || !db->signals) {
		free(sorted);
		return perr(p, p->line, "out of memory"), -ENOMEM;
	}
	size_t w = 0;
	for (size_t k = 0; k < p->n_msgs; k++)
		if (!p->msgs[k].drop) {
			sorted[w] = p->msgs[k];
			sorted[w].m.first_signal = (uint32_t)k; /* temporarily: original index */
			w++;
		}
	qsort(sorted, nm, sizeof *sorted, cmp_msg);
	/* First signal of each original message (signals are contiguous per message). */
	size_t *sig0 = calloc(p->n_msgs + 1, sizeof *sig0);
	if (!sig0) {
		free(sorted);
		return perr(p, p->line, "out of memory"), -ENOMEM;
	}
	for (size_t k = 0; k < p->n_msgs; k++)
		sig0[k] = p->n_sigs; /* no signals */
	for (size_t j = p->n_sigs; j-- > 0;)
		sig0[p->sigs[j].msg] = j;
	uint32_t sw = 0;
	for (size_t k = 0; k < nm; k++) {
		uint32_t ok = sorted[k].m.first_signal;
		cd_dbc_message *dm = &db->messages[k];
		*dm = sorted[k].m;
		dm->first_signal = sw;
		dm->n_signals = 0;
		dm->mux_switch = -1;
		for (size_t j = sig0[ok]; j < p->n_sigs && p->sigs[j].msg == ok; j++) {
			cd_dbc_signal *s = &p->sigs[j].s;
			if (s->mux == CD_MUX_SWITCH) {
				if (dm->mux_switch >= 0) {
					free(sorted);
					free(sig0);
					return perr(p, s->line, "message '%s': second multiplexer switch '%s'", dm->name,
					            s->name);
				}
				if (s->val_type != CD_VAL_INT) {
					free(sorted);
					free(sig0);
					return perr(p, s->line, "signal '%s': a multiplexer switch must be an integer",
					            s->name);
				}
				dm->mux_switch = (int32_t)dm->n_signals;
			}
			db->signals[sw++] = *s;
			dm->n_signals++;
		}
		for (uint32_t j = 0; j < dm->n_signals; j++) {
			const cd_dbc_signal *s = &db->signals[dm->first_signal + j];
			if (s->mux == CD_MUX_MUXED && dm->mux_switch < 0) {
				free(sorted);
				free(sig0);
				return perr(p, s->line, "signal '%s' is multiplexed (m%u) but message '%s' has no M switch",
				            s->name, s->mux_value, dm->name);
			}
		}
	}
	free(sorted);
	free(sig0);
	db->n_messages = (uint32_t)nm;
	db->n_signals = sw;
	return 0;
}

int cd_dbc_parse(cd_dbc *db, const char *text, size_t len, const char *source, char *err, size_t errsz)
{
	parser p;
	int rc = 0;
	memset(db, 0, sizeof *db);
	memset(&p, 0, sizeof p);
	p.s = text;
	p.n = len;
	p.line = 1;
	p.src = source ? source : "<dbc>";
	p.err = err;
	p.errsz = errsz;
	p.n_vff_names = -1;
	p.vff_default = -1;
	if (errsz)
		err[0] = '\0';
	snprintf(db->source, sizeof db->source, "%s", p.src);

	for (;;) {
		skip_ws(&p);
		if (p.i >= p.n)
			break;
		/* A NUL byte is never valid DBC text. */
		if (p.s[p.i] == '\0') {
			rc = perr(&p, p.line, "unexpected NUL byte");
			goto out;
		}
		uint32_t line = p.line;
		char kw[CD_NAME_MAX];
		if (!ident_start(p.s[p.i])) {
			char gb[32];
			rc = perr(&p, line, "expected a DBC keyword, got '%s'", got(&p, gb));
			goto out;
		}
		if ((rc = tok_ident(&p, kw, sizeof kw, "DBC keyword")))
			goto out;
		if (strcmp(kw, "BO_") == 0) {
			rc = parse_bo(&p);
		} else if (strcmp(kw, "SG_") == 0) {
			rc = parse_sg(&p);
		} else if (strcmp(kw, "NS_") == 0) {
			/* NS_ : then one symbol per indented line. */
			skip_line(&p);
			for (;;) {
				size_t save = p.i;
				uint32_t sl = p.line;
				if (p.i < p.n && p.s[p.i] == '\n') {
					p.i++;
					p.line++;
				}
				size_t ls = p.i;
				skip_blank(&p);
				if (p.i == ls || p.i >= p.n || p.s[p.i] == '\n' || !ident_start(p.s[p.i])) {
					p.i = save;
					p.line = sl;
					break;
				}
				skip_line(&p);
			}
		} else if (line_statement(kw)) {
			/* VERSION "x" may hold a quoted string; the rest is one line. */
			skip_line(&p);
		} else if (strcmp(kw, "SIG_VALTYPE_") == 0) {
			rc = parse_valtype(&p, line);
		} else if (strcmp(kw, "BA_DEF_") == 0) {
			rc = parse_ba_def(&p, line);
		} else if (strcmp(kw, "BA_DEF_DEF_") == 0) {
			rc = parse_ba_def_def(&p, line);
		} else if (strcmp(kw, "BA_") == 0) {
			rc = parse_ba(&p, line);
		} else if (kw[strlen(kw) - 1] == '_' || strcmp(kw, "FILTER") == 0) {
			/* CM_, VAL_, VAL_TABLE_, BO_TX_BU_, EV_, SIG_GROUP_, BA_DEF_REL_, ...: all end with ';'. */
			rc = skip_statement(&p, kw, line);
		} else {
			rc = perr(&p, line, "expected a DBC keyword (BO_, SG_, CM_, BA_, ...), got '%s'", kw);
		}
		if (rc)
			goto out;
	}
	rc = finish(&p, db);
out:
	free(p.msgs);
	free(p.sigs);
	free(p.vts);
	if (rc) {
		cd_dbc_free(db);
		if (rc != -ENOMEM)
			rc = -EINVAL;
	}
	return rc;
}

int cd_dbc_load(cd_dbc *db, const char *path, char *err, size_t errsz)
{
	memset(db, 0, sizeof *db);
	if (errsz)
		err[0] = '\0';
	FILE *fp = fopen(path, "rb");
	if (!fp) {
		int e = errno;
		if (errsz)
			snprintf(err, errsz, "%s: cannot open: %s", path, strerror(e));
		return -e;
	}
	char *buf = NULL;
	size_t n = 0, cap = 0;
	int rc = 0;
	for (;;) {
		if (n + 65536 > cap) {
			size_t nc = cap ? cap * 2 : 65536;
			char *q = realloc(buf, nc);
			if (!q) {
				rc = -ENOMEM;
				if (errsz)
					snprintf(err, errsz, "%s: out of memory", path);
				goto out;
			}
			buf = q;
			cap = nc;
		}
		size_t r = fread(buf + n, 1, cap - n, fp);
		n += r;
		if (r == 0) {
			if (ferror(fp)) {
				rc = -EIO;
				if (errsz)
					snprintf(err, errsz, "%s: read error", path);
				goto out;
			}
			break;
		}
	}
	rc = cd_dbc_parse(db, buf, n, path, err, errsz);
out:
	free(buf);
	fclose(fp);
	return rc;
}

void cd_dbc_free(cd_dbc *db)
{
	if (!db)
		return;
	free(db->messages);
	free(db->signals);
	db->messages = NULL;
	db->signals = NULL;
	db->n_messages = db->n_signals = 0;
}

/* --------------------------------------------------------------- lookups */

const cd_dbc_message *cd_dbc_find(const cd_dbc *db, uint32_t id, bool ext)
{
	size_t lo = 0, hi = db->n_messages;
	while (lo < hi) {
		size_t mid = (lo + hi) / 2;
		const cd_dbc_message *m = &db->messages[mid];
		bool less = m->ext != ext ? !m->ext : m->id < id;
		if (m->ext == ext && m->id == id)
			return m;
		if (less)
			lo = mid + 1;
		else
			hi = mid;
	}
	return NULL;
}

const cd_dbc_message *cd_dbc_find_message(const cd_dbc *db, const char *name)
{
	for (uint32_t k = 0; k < db->n_messages; k++)
		if (strcmp(db->messages[k].name, name) == 0)
			return &db->messages[k];
	return NULL;
}

const cd_dbc_signal *cd_dbc_find_signal(const cd_dbc *db, const cd_dbc_message *m, const char *name)
{
	const cd_dbc_signal *s = cd_dbc_signals(db, m);
	for (uint32_t k = 0; k < m->n_signals; k++)
		if (strcmp(s[k].name, name) == 0)
			return &s[k];
	return NULL;
}

/* ----------------------------------------------------------------- codec */

static inline uint64_t lowmask(unsigned n) { return n >= 64 ? ~0ull : ((1ull << n) - 1); }

int cd_signal_raw(const cd_dbc_signal *s, const uint8_t *data, uint8_t len, uint64_t *raw)
{
	unsigned L = s->length, p = s->lin_first;
	if (p + L > 8u * len)
		return -EMSGSIZE;
	uint64_t v = 0;
	if (s->order == CD_ORDER_INTEL) {
		/* LSB first: bit b is bit (b % 8) of byte b / 8. */
		unsigned shift = 0, rem = L;
		while (rem) {
			unsigned off = p & 7, take = 8 - off < rem ? 8 - off : rem;
			uint64_t chunk = (uint64_t)((data[p >> 3] >> off) & lowmask(take));
			v |= chunk << shift;
			shift += take;
			p += take;
			rem -= take;
		}
	} else {
		/* MSB first: linear position p counts from bit 7 of byte 0 downwards. */
		unsigned rem = L;
		while (rem) {
			unsigned off = p & 7, take = 8 - off < rem ? 8 - off : rem;
			uint64_t chunk = (uint64_t)((data[p >> 3] >> (8 - off - take)) & lowmask(take));
			v = (take >= 64 ? 0 : v << take) | chunk;
			p += take;
			rem -= take;
		}
	}
	if (s->is_signed && L < 64 && (v >> (L - 1)) & 1)
		v |= ~lowmask(L);
	*raw = v;
	return 0;
}

static void put_raw(const cd_dbc_signal *s, uint64_t v, uint8_t *data)
{
	unsigned L = s->length, p = s->lin_first;
	v &= lowmask(L);
	if (s->order == CD_ORDER_INTEL) {
		unsigned rem = L;
		while (rem) {
			unsigned off = p & 7, take = 8 - off < rem ? 8 - off : rem;
			uint8_t m = (uint8_t)(lowmask(take) << off);
			data[p >> 3] = (uint8_t)((data[p >> 3] & ~m) | ((v << off) & m));
			v = take >= 64 ? 0 : v >> take;
			p += take;
			rem -= take;
		}
	} else {
		unsigned rem = L;
		while (rem) {
			unsigned off = p & 7, take = 8 - off < rem ? 8 - off : rem;
			unsigned sh = 8 - off - take;
			uint64_t chunk = (v >> (rem - take)) & lowmask(take);
			uint8_t m = (uint8_t)(lowmask(take) << sh);
			data[p >> 3] = (uint8_t)((data[p >> 3] & ~m) | ((chunk << sh) & m));
			p += take;
			rem -= take;
		}
	}
}

static bool out_of_range(const cd_dbc_signal *s, double v)
{
	if (s->min == 0.0 && s->max == 0.0)
		return false;
	double tol = 1e-9 * (fabs(s->min) + fabs(s->max));
	return !(v >= s->min - tol && v <= s->max + tol);
}

static double raw_to_phys(const cd_dbc_signal *s, uint64_t raw)
{
	double x;
	if (s->val_type == CD_VAL_FLOAT32) {
		uint32_t u = (uint32_t)raw;
		float f;
		memcpy(&f, &u, sizeof f);
		x = (double)f;
	} else if (s->val_type == CD_VAL_FLOAT64) {
		memcpy(&x, &raw, sizeof x);
	} else if (s->is_signed) {
		x = (double)(int64_t)raw;
	} else {
		x = (double)raw;
	}
	return x * s->factor + s->offset;
}

int cd_signal_decode(const cd_dbc_signal *s, const uint8_t *data, uint8_t len, double *value)
{
	uint64_t raw;
	int rc = cd_signal_raw(s, data, len, &raw);
	if (rc)
		return rc;
	*value = raw_to_phys(s, raw);
	return out_of_range(s, *value) ? -ERANGE : 0;
}

int cd_signal_encode(const cd_dbc_signal *s, double value, uint8_t *data, uint8_t len)
{
	if (s->lin_first + s->length > 8u * len)
		return -EMSGSIZE;
	if (!isfinite(value))
		return -ERANGE;
	double x = (value - s->offset) / s->factor;
	uint64_t raw;
	if (s->val_type == CD_VAL_FLOAT32) {
		float f = (float)x;
		if (!isfinite(f))
			return -ERANGE;
		uint32_t u;
		memcpy(&u, &f, sizeof u);
		raw = u;
	} else if (s->val_type == CD_VAL_FLOAT64) {
		if (!isfinite(x))
			return -ERANGE;
		memcpy(&raw, &x, sizeof raw);
	} else {
		double r = round(x);
		unsigned L = s->length;
		if (s->is_signed) {
			double lo = -ldexp(1.0, (int)L - 1), hi = ldexp(1.0, (int)L - 1);
			if (!(r >= lo && r < hi))
				return -ERANGE;
			raw = (uint64_t)(int64_t)r;
		} else {
			if (!(r >= 0.0 && r < ldexp(1.0, (int)L)))
				return -ERANGE;
			raw = (uint64_t)r;
		}
	}
	put_raw(s, raw, data);
	return 0;
}

int cd_dbc_decode(const cd_dbc_message *m, const cd_dbc *db, const cd_frame *f, double *values,
                  uint8_t *state, uint32_t *n_out_range)
{
	if (f->flags & (CD_FRAME_RTR | CD_FRAME_ERR))
		return -EPROTO;
	if (!(f->flags & CD_FRAME_FD) != !m->fd)
		return -EPROTO;
	if (f->len != m->len)
		return -EMSGSIZE;
	const cd_dbc_signal *s = cd_dbc_signals(db, m);
	uint64_t mux = 0;
	if (m->mux_switch >= 0) {
		uint64_t raw;
		if (cd_signal_raw(&s[m->mux_switch], f->data, f->len, &raw))
			return -EMSGSIZE;
		mux = raw;
	}
	int n = 0;
	uint32_t oor = 0;
	for (uint32_t k = 0; k < m->n_signals; k++) {
		if (s[k].mux == CD_MUX_MUXED && (uint64_t)s[k].mux_value != mux) {
			state[k] = 0;
			continue;
		}
		uint64_t raw;
		if (cd_signal_raw(&s[k], f->data, f->len, &raw)) { /* cannot happen: checked at load */
			state[k] = 0;
			continue;
		}
		values[k] = raw_to_phys(&s[k], raw);
		state[k] = CD_SIG_PRESENT;
		if (out_of_range(&s[k], values[k])) {
			state[k] |= CD_SIG_OUT_RANGE;
			oor++;
		}
		n++;
	}
	if (n_out_range)
		*n_out_range = oor;
	return n;
}

int cd_dbc_encode(const cd_dbc_message *m, const cd_dbc *db, const double *values, bool brs, cd_frame *f)
{
	const cd_dbc_signal *s = cd_dbc_signals(db, m);
	memset(f->data, 0, sizeof f->data);
	f->id = m->id;
	f->len = m->len;
	f->flags = (uint8_t)((m->ext ? CD_FRAME_EFF : 0) | (m->fd ? CD_FRAME_FD : 0) |
	                     (m->fd && brs ? CD_FRAME_BRS : 0));
	double muxv = m->mux_switch >= 0 ? values[m->mux_switch] : 0.0;
	for (uint32_t k = 0; k < m->n_signals; k++) {
		if (s[k].mux == CD_MUX_MUXED) {
			const cd_dbc_signal *sw = &s[m->mux_switch];
			double raw = round((muxv - sw->offset) / sw->factor);
			if (raw != (double)s[k].mux_value)
				continue;
		}
		if (cd_signal_encode(&s[k], values[k], f->data, f->len))
			return -ERANGE;
	}
	return 0;
}
