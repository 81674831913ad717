/* contactd drivers: DBC reader (load time; allocates).  The text is split
 * into tokens first (as cantools does, so a bad character anywhere is the
 * error reported), then parsed statement by statement into records, then
 * the records are checked and laid out into the immutable cd_dbc.  The codec
 * is in dbc_codec.c. */
#include "drivers/dbc.h"
#include "core/regular_file.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------ keywords */

enum kw {
	KW_NONE, KW_BA, KW_BA_DEF, KW_BA_DEF_DEF, KW_BA_DEF_DEF_REL, KW_BA_DEF_REL, KW_BA_DEF_SGTYPE,
	KW_BA_REL, KW_BA_SGTYPE, KW_BO, KW_BO_TX_BU, KW_BS, KW_BU, KW_BU_BO_REL, KW_BU_EV_REL,
	KW_BU_SG_REL, KW_CAT, KW_CAT_DEF, KW_CM, KW_ENVVAR_DATA, KW_EV, KW_EV_DATA, KW_FILTER, KW_NS,
	KW_NS_DESC, KW_SG, KW_SG_MUL_VAL, KW_SGTYPE, KW_SGTYPE_VAL, KW_SIG_GROUP, KW_SIG_TYPE_REF,
	KW_SIG_VALTYPE, KW_SIGTYPE_VALTYPE, KW_VAL, KW_VAL_TABLE, KW_VERSION, KW_COUNT
};

/* The words cantools reserves: none can name a message, signal or node. */
static const char *const kw_text[KW_COUNT] = {
	[KW_BA] = "BA_", [KW_BA_DEF] = "BA_DEF_", [KW_BA_DEF_DEF] = "BA_DEF_DEF_",
	[KW_BA_DEF_DEF_REL] = "BA_DEF_DEF_REL_", [KW_BA_DEF_REL] = "BA_DEF_REL_",
	[KW_BA_DEF_SGTYPE] = "BA_DEF_SGTYPE_", [KW_BA_REL] = "BA_REL_", [KW_BA_SGTYPE] = "BA_SGTYPE_",
	[KW_BO] = "BO_", [KW_BO_TX_BU] = "BO_TX_BU_", [KW_BS] = "BS_", [KW_BU] = "BU_",
	[KW_BU_BO_REL] = "BU_BO_REL_", [KW_BU_EV_REL] = "BU_EV_REL_", [KW_BU_SG_REL] = "BU_SG_REL_",
	[KW_CAT] = "CAT_", [KW_CAT_DEF] = "CAT_DEF_", [KW_CM] = "CM_", [KW_ENVVAR_DATA] = "ENVVAR_DATA_",
	[KW_EV] = "EV_", [KW_EV_DATA] = "EV_DATA_", [KW_FILTER] = "FILTER", [KW_NS] = "NS_",
	[KW_NS_DESC] = "NS_DESC_", [KW_SG] = "SG_", [KW_SG_MUL_VAL] = "SG_MUL_VAL_",
	[KW_SGTYPE] = "SGTYPE_", [KW_SGTYPE_VAL] = "SGTYPE_VAL_", [KW_SIG_GROUP] = "SIG_GROUP_",
	[KW_SIG_TYPE_REF] = "SIG_TYPE_REF_", [KW_SIG_VALTYPE] = "SIG_VALTYPE_",
	[KW_SIGTYPE_VALTYPE] = "SIGTYPE_VALTYPE_", [KW_VAL] = "VAL_", [KW_VAL_TABLE] = "VAL_TABLE_",
	[KW_VERSION] = "VERSION",
};

/* ------------------------------------------------------------- tokens */

enum tkind { T_EOF, T_NUM, T_WORD, T_KW, T_STR, T_PUNCT };

typedef struct tok {
	uint32_t off, len; /* text; for strings the content between the quotes */
	uint32_t line;
	uint8_t  kind;
	uint8_t  kw;       /* T_KW */
	char     c;        /* T_PUNCT */
} tok;

/* Kinds of warning: one cd_dbc_warning each. */
enum wkind {
	W_MUX_DEAD, W_MUX_ORPHAN, W_SGMV_UNUSED, W_OUTSIDE, W_OVERLAP, W_FLOAT_LEN, W_RANGE, W_FACTOR0,
	W_VALTYPE, W_FRAME_LEN, W_TRUNCATED, W_COUNT
};

/* ------------------------------------------------------------ records */

typedef struct rmsg {
	uint32_t raw_id, line;
	uint8_t  len;
	bool     drop;         /* VECTOR__INDEPENDENT_SIG_MSG */
	bool     fd;
	uint32_t first_sig, n_sig;
	uint32_t long_name;    /* pool offset */
	char     name[CD_DBC_NAME_MAX];
	char     sender[CD_DBC_NAME_MAX];
} rmsg;

typedef struct rsig {
	cd_dbc_signal s;       /* filled as far as the line tells; offsets in the pointers' place */
	uint32_t msg;
	int32_t  marker;       /* token index of the multiplexer indicator, -1 none */
	uint32_t unit_tok;
	int32_t  vt;           /* claimed SIG_VALTYPE_ type, -1 none */
	int32_t  val;          /* claimed VAL_ record, -1 none */
	uint32_t long_name, unit; /* pool offsets */
	uint32_t mux_r0, mux_rn;  /* ranges in parser->ranges before layout */
	uint64_t bits[8];      /* physical bits covered (overlap check) */
} rsig;

typedef struct rval {      /* VAL_ with a message id */
	uint32_t line, tok_sig;
	int64_t  id;
	uint32_t first, n;     /* pairs in parser->pairs */
	bool     claimed, superseded;
} rval;

typedef struct rpair {
	uint64_t mag;          /* |value| */
	bool     neg, big;     /* big: beyond 64 bits, can never match */
	uint32_t tok_text;
} rpair;

typedef struct rvt {       /* SIG_VALTYPE_ */
	uint32_t line, tok_sig;
	int64_t  id, type;
	bool     claimed, superseded;
} rvt;

typedef struct rsgmv {     /* SG_MUL_VAL_ */
	uint32_t line, tok_child, tok_parent;
	int64_t  id;
	uint32_t r0, rn;       /* parser->ranges */
	bool     used, superseded;
} rsgmv;

typedef struct rdef {      /* BA_DEF_ / BA_DEF_REL_ */
	uint32_t line, tok_name, tok_type;
	uint32_t v0, vn;       /* value tokens (strings or numbers) */
	uint8_t  stride;       /* 2 for strings (a ',' between), 1 for numbers */
	bool     rel;
} rdef;

typedef struct rdefdef {   /* BA_DEF_DEF_ / BA_DEF_DEF_REL_ */
	uint32_t line, tok_name, tok_value;
	bool     rel;
} rdefdef;

typedef struct rattr {     /* BA_ / BA_REL_ */
	uint32_t line, tok_name, tok_value;
	uint8_t  obj;          /* 0 database, KW_BO, KW_SG, KW_BU, KW_EV; KW_BA_REL for relations */
	int64_t  id;
	int32_t  tok_obj;      /* SG_: signal; BU_/EV_: the name; -1 */
} rattr;

#define VEC(T) struct { T *v; size_t n, cap; }

typedef struct parser {
	const char *s;
	size_t      n;
	const char *src;
	char       *err;
	size_t      errsz;
	unsigned    flags;
	bool        utf8;       /* whole text is valid UTF-8 */

	VEC(tok)     t;
	size_t       pos;
	uint8_t      stmt_kw;   /* statement being parsed, for truncation messages */
	uint32_t     stmt_line;

	VEC(rmsg)    msgs;
	VEC(rsig)    sigs;
	VEC(rval)    vals;
	VEC(rpair)   pairs;
	VEC(rvt)     vts;
	VEC(rsgmv)   sgmvs;
	VEC(cd_mux_range) ranges;
	VEC(rdef)    defs;
	VEC(rdefdef) defdefs;
	VEC(rattr)   attrs;
	VEC(char)    pool;
	VEC(cd_dbc_label) labels;
	VEC(uint32_t) order;

	cd_dbc_warning warn[W_COUNT];
} parser;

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

#define PUSH(p, vec, out)                                                                        \
	((out) = NULL, grow((void **)&(vec).v, &(vec).cap, (vec).n + 1, sizeof *(vec).v)                          \
	     ? oom(p)                                                                              \
	     : (memset(&(vec).v[(vec).n], 0, sizeof *(vec).v), (out) = &(vec).v[(vec).n++], 0))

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

static int oom(parser *p)
{
	if (p->errsz)
		snprintf(p->err, p->errsz, "%s: out of memory", p->src);
	return -ENOMEM;
}

static void warn(parser *p, enum wkind k, uint32_t line, const char *fmt, ...)
{
	cd_dbc_warning *w = &p->warn[k];
	if (w->count++ == 0) {
		w->line = line;
		va_list ap;
		va_start(ap, fmt);
		vsnprintf(w->text, sizeof w->text, fmt, ap);
		va_end(ap);
	}
}

/* ------------------------------------------------------------ text */

static bool valid_utf8(const unsigned char *s, size_t n)
{
	size_t i = 0;
	while (i < n) {
		unsigned c = s[i];
		size_t k = c < 0x80 ? 0 : (c & 0xE0) == 0xC0 ? 1 : (c & 0xF0) == 0xE0 ? 2 : (c & 0xF8) == 0xF0 ? 3 : 9;
		if (k == 9 || (k == 1 && c < 0xC2) || i + k >= n + (k == 0))
			return false;
		for (size_t j = 1; j <= k; j++)
			if (i + j >= n || (s[i + j] & 0xC0) != 0x80)
				return false;
		i += k + 1;
	}
	return true;
}

/* Windows-1252 0x80..0x9F; 0 where the code page defines nothing (read as
 * U+FFFD, as cantools reads them). */
static const uint16_t cp1252_hi[32] = {
	0x20AC, 0, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160, 0x2039, 0x0152, 0,
	0x017D, 0, 0, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022, 0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A,
	0x0153, 0, 0x017E, 0x0178,
};

static int pool_putc(parser *p, char c)
{
	char *q;
	return PUSH(p, p->pool, q) ? -ENOMEM : (*q = c, 0);
}

/* Appends text (a string token's content: \" read as ", converted to UTF-8)
 * to the pool, NUL-terminated; *off receives where it starts. */
static int pool_add(parser *p, const char *s, size_t n, bool is_string, uint32_t *off)
{
	*off = (uint32_t)p->pool.n;
	for (size_t i = 0; i < n; i++) {
		unsigned c = (unsigned char)s[i];
		if (is_string && c == '\\' && i + 1 < n && s[i + 1] == '"') {
			c = '"';
			i++;
		}
		if (c < 0x80 || p->utf8) {
			if (pool_putc(p, (char)c))
				return -ENOMEM;
			continue;
		}
		unsigned u = c >= 0xA0 ? c : cp1252_hi[c - 0x80];
		if (!u)
			u = 0xFFFD;
		char b[3];
		int k;
		if (u < 0x800) {
			b[0] = (char)(0xC0 | (u >> 6)), b[1] = (char)(0x80 | (u & 0x3F)), k = 2;
		} else {
			b[0] = (char)(0xE0 | (u >> 12)), b[1] = (char)(0x80 | ((u >> 6) & 0x3F)),
			b[2] = (char)(0x80 | (u & 0x3F)), k = 3;
		}
		for (int j = 0; j < k; j++)
			if (pool_putc(p, b[j]))
				return -ENOMEM;
	}
	return pool_putc(p, '\0');
}

/* ------------------------------------------------------------ tokenizer */

static bool word_char(char c) { return isalnum((unsigned char)c) || c == '_'; }

static const char *shown(const char *s, size_t n, char buf[40])
{
	size_t k = 0;
	for (size_t i = 0; i < n && k < 28; i++) {
		unsigned char c = (unsigned char)s[i];
		buf[k++] = (c >= 32 && c < 127) ? (char)c : '?';
	}
	if (n > 28)
		buf[k++] = '.', buf[k++] = '.', buf[k++] = '.';
	buf[k] = '\0';
	return buf;
}

static int tokenize(parser *p)
{
	const char *s = p->s;
	size_t n = p->n, i = 0;
	uint32_t line = 1;
	for (;;) {
		while (i < n && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r' || s[i] == '\n')) {
			if (s[i] == '\n')
				line++;
			i++;
		}
		if (i + 1 < n && s[i] == '/' && s[i + 1] == '/') {
			const char *nl = memchr(s + i, '\n', n - i);
			if (!nl)
				return perr(p, line, "a '//' comment must end with a newline, got end of file");
			i = (size_t)(nl - s) + 1;
			line++;
			continue;
		}
		tok *t;
		if (PUSH(p, p->t, t))
			return -ENOMEM;
		t->off = (uint32_t)i;
		t->line = line;
		if (i >= n) {
			t->kind = T_EOF;
			return 0;
		}
		char c = s[i];
		size_t j = i;
		if (isdigit((unsigned char)c) ||
		    ((c == '-' || c == '+') && j + 1 < n && isdigit((unsigned char)s[j + 1]))) {
			/* [-+]?\d+\.?\d*([eE][+-]?\d+)? */
			if (c == '-' || c == '+')
				j++;
			while (j < n && isdigit((unsigned char)s[j]))
				j++;
			if (j < n && s[j] == '.')
				for (j++; j < n && isdigit((unsigned char)s[j]);)
					j++;
			if (j < n && (s[j] == 'e' || s[j] == 'E')) {
				size_t e = j + 1;
				if (e < n && (s[e] == '+' || s[e] == '-'))
					e++;
				if (e < n && isdigit((unsigned char)s[e])) {
					while (e < n && isdigit((unsigned char)s[e]))
						e++;
					j = e;
				}
			}
			t->kind = T_NUM;
		} else if (word_char(c)) {
			while (j < n && word_char(s[j]))
				j++;
			t->kind = T_WORD;
			for (int k = 1; k < KW_COUNT; k++)
				if (strlen(kw_text[k]) == j - i && memcmp(kw_text[k], s + i, j - i) == 0) {
					t->kind = T_KW;
					t->kw = (uint8_t)k;
				}
		} else if (c == '"') {
			/* Ends at the first quote not escaped as \"; with none before the
			 * end of the file, at the last \" (cantools' reading). */
			size_t last_esc = 0, k = i + 1;
			uint32_t nl = 0, nl_at_esc = 0;
			for (; k < n; k++) {
				if (s[k] == '\\' && k + 1 < n && s[k + 1] == '"') {
					last_esc = k + 1;
					nl_at_esc = nl;
					k++;
				} else if (s[k] == '"') {
					break;
				} else if (s[k] == '\n') {
					nl++;
				}
			}
			if (k >= n) {
				if (!last_esc)
					return perr(p, line, "unterminated string, got '%s'",
					            shown(s + i, n - i, (char[40]){0}));
				k = last_esc;
				nl = nl_at_esc;
			}
			t->kind = T_STR;
			t->off = (uint32_t)(i + 1);
			t->len = (uint32_t)(k - i - 1);
			line += nl;
			i = k + 1;
			continue;
		} else if (strchr("()[],|@+-;:", c) && c != '\0') {
			t->kind = T_PUNCT;
			t->c = c;
			j++;
		} else if (c == '\0') {
			return perr(p, line, "unexpected NUL byte");
		} else {
			const char *nl = memchr(s + i, '\n', n - i); /* the text need not end in NUL */
			return perr(p, line, "unexpected character '%s' in '%s'", shown(s + i, 1, (char[40]){0}),
			            shown(s + i, nl ? (size_t)(nl - (s + i)) : n - i, (char[40]){0}));
		}
		t->len = (uint32_t)(j - i);
		i = j;
	}
}

/* ------------------------------------------------------------ grammar */

static const tok *cur(const parser *p) { return &p->t.v[p->pos]; }
static const char *ttext(const parser *p, const tok *t) { return p->s + t->off; }

static bool teq(const parser *p, const tok *t, const char *lit)
{
	return t->len == strlen(lit) && memcmp(ttext(p, t), lit, t->len) == 0;
}

static const char *got(const parser *p, const tok *t, char buf[40])
{
	if (t->kind == T_EOF)
		return "end of file";
	if (t->kind == T_STR) {
		char in[40];
		snprintf(buf, 40, "\"%s\"", shown(ttext(p, t), t->len, in));
		return buf;
	}
	return shown(ttext(p, t), t->len, buf);
}

/* The statement cannot go on with the current token.  At the end of the
 * file it was cut off (-ENODATA: the caller decides). */
static int expected(parser *p, const char *what)
{
	const tok *t = cur(p);
	if (t->kind == T_EOF) {
		perr(p, p->stmt_line, "the file ends inside the %s statement begun here (expected %s)",
		     kw_text[p->stmt_kw], what);
		return -ENODATA;
	}
	char b[40];
	return perr(p, t->line, "%s: expected %s, got '%s'", kw_text[p->stmt_kw], what, got(p, t, b));
}

static bool at_punct(const parser *p, char c) { return cur(p)->kind == T_PUNCT && cur(p)->c == c; }
static bool at_kind(const parser *p, int k) { return cur(p)->kind == k; }
static bool at_kw(const parser *p, int kw) { return cur(p)->kind == T_KW && cur(p)->kw == kw; }

static int need_punct(parser *p, char c, const char *what)
{
	if (!at_punct(p, c))
		return expected(p, what);
	p->pos++;
	return 0;
}

static int need(parser *p, int kind, uint32_t *idx, const char *what)
{
	if (idx)
		*idx = (uint32_t)p->pos;
	if (!at_kind(p, kind))
		return expected(p, what);
	p->pos++;
	return 0;
}

/* Python int() of text: [-+]?\d+ */
static int text_int(parser *p, const char *s, size_t len, uint32_t line, int64_t *v, const char *what)
{
	size_t i = 0;
	bool neg = false;
	if (len && (s[0] == '-' || s[0] == '+'))
		neg = s[i++] == '-';
	uint64_t x = 0;
	char b[40];
	if (i == len)
		return perr(p, line, "expected an integer %s, got '%s'", what, shown(s, len, b));
	for (; i < len; i++) {
		if (!isdigit((unsigned char)s[i]))
			return perr(p, line, "expected an integer %s, got '%s'", what, shown(s, len, b));
		unsigned d = (unsigned)(s[i] - '0');
		if (x > ((uint64_t)INT64_MAX - d) / 10)
			return perr(p, line, "%s %s does not fit 63 bits", what, shown(s, len, b));
		x = x * 10 + d;
	}
	*v = neg ? -(int64_t)x : (int64_t)x;
	return 0;
}

static int tok_int(parser *p, uint32_t ti, int64_t *v, const char *what)
{
	const tok *t = &p->t.v[ti];
	return text_int(p, ttext(p, t), t->len, t->line, v, what);
}

/* A DBC message id: an integer 0..2^32-1. */
static int tok_id(parser *p, uint32_t ti, int64_t *v)
{
	int rc = tok_int(p, ti, v, "message id");
	if (!rc && (*v < 0 || *v > 0xFFFFFFFFll)) {
		char b[40];
		return perr(p, p->t.v[ti].line, "message id %s does not fit 32 bits", got(p, &p->t.v[ti], b));
	}
	return rc;
}

static int tok_double(parser *p, uint32_t ti, double *v, const char *what)
{
	const tok *t = &p->t.v[ti];
	char b[64];
	if (t->len >= sizeof b)
		return perr(p, t->line, "%s '%s' is too long a number", what, got(p, t, (char[40]){0}));
	memcpy(b, ttext(p, t), t->len);
	b[t->len] = '\0';
	*v = strtod(b, NULL);
	if (!isfinite(*v))
		return perr(p, t->line, "%s must be finite, got '%s'", what, b);
	return 0;
}

/* A symbol (message/signal/node name) copied out. */
static int tok_name(parser *p, uint32_t ti, char out[CD_DBC_NAME_MAX], const char *what)
{
	const tok *t = &p->t.v[ti];
	if (t->len >= CD_DBC_NAME_MAX)
		return perr(p, t->line, "%s '%s' is longer than %d characters", what, got(p, t, (char[40]){0}),
		            CD_DBC_NAME_MAX - 1);
	memcpy(out, ttext(p, t), t->len);
	out[t->len] = '\0';
	return 0;
}

static int parse_sg(parser *p, uint32_t msg)
{
	int rc;
	uint32_t line = cur(p)->line, tn, tm = 0, ts, tl, to, tf, tof, tmin, tmax, tu;
	p->stmt_kw = KW_SG;
	p->stmt_line = line;
	p->pos++;
	if ((rc = need(p, T_WORD, &tn, "signal name")))
		return rc;
	bool has_marker = at_kind(p, T_WORD);
	if (has_marker)
		tm = (uint32_t)p->pos++;
	if ((rc = need_punct(p, ':', "':' after the signal name")) ||
	    (rc = need(p, T_NUM, &ts, "start bit")) ||
	    (rc = need_punct(p, '|', "'|' between start bit and length")) ||
	    (rc = need(p, T_NUM, &tl, "signal length in bits")) ||
	    (rc = need_punct(p, '@', "'@' before the byte order")) ||
	    (rc = need(p, T_NUM, &to, "byte order 0 (Motorola) or 1 (Intel)")))
		return rc;
	if (!at_punct(p, '+') && !at_punct(p, '-'))
		return expected(p, "'+' (unsigned) or '-' (signed)");
	bool is_signed = cur(p)->c == '-';
	p->pos++;
	if ((rc = need_punct(p, '(', "'(' before the factor")) || (rc = need(p, T_NUM, &tf, "factor")) ||
	    (rc = need_punct(p, ',', "',' between factor and offset")) ||
	    (rc = need(p, T_NUM, &tof, "offset")) || (rc = need_punct(p, ')', "')' after the offset")) ||
	    (rc = need_punct(p, '[', "'[' before the minimum")) || (rc = need(p, T_NUM, &tmin, "minimum")) ||
	    (rc = need_punct(p, '|', "'|' between minimum and maximum")) ||
	    (rc = need(p, T_NUM, &tmax, "maximum")) || (rc = need_punct(p, ']', "']' after the maximum")) ||
	    (rc = need(p, T_STR, &tu, "quoted unit")) || (rc = need(p, T_WORD, NULL, "receiver node name")))
		return rc;
	while (at_punct(p, ',')) {
		p->pos++;
		if ((rc = need(p, T_WORD, NULL, "receiver node name after ','")))
			return rc;
	}
	/* The statement is complete: now its values. */
	rsig *r;
	if (PUSH(p, p->sigs, r))
		return -ENOMEM;
	cd_dbc_signal *s = &r->s;
	r->msg = msg;
	r->marker = has_marker ? (int32_t)tm : -1;
	r->unit_tok = tu;
	r->vt = r->val = -1;
	s->line = line;
	s->mux_parent = -1;
	int64_t start, length;
	if ((rc = tok_name(p, tn, s->name, "signal name")) || (rc = tok_int(p, ts, &start, "start bit")) ||
	    (rc = tok_int(p, tl, &length, "signal length")) || (rc = tok_double(p, tf, &s->factor, "factor")) ||
	    (rc = tok_double(p, tof, &s->offset, "offset")) || (rc = tok_double(p, tmin, &s->min, "minimum")) ||
	    (rc = tok_double(p, tmax, &s->max, "maximum")))
		return rc;
	if (!teq(p, &p->t.v[to], "0") && !teq(p, &p->t.v[to], "1"))
		return perr(p, line, "signal '%s': expected byte order 0 (Motorola) or 1 (Intel), got '%s'", s->name,
		            got(p, &p->t.v[to], (char[40]){0}));
	s->order = teq(p, &p->t.v[to], "1") ? CD_ORDER_INTEL : CD_ORDER_MOTOROLA;
	s->is_signed = is_signed;
	if (length <= 0)
		return perr(p, line, "signal '%s': length %lld is not greater than 0", s->name, (long long)length);
	if (length > 64)
		return perr(p, line, "signal '%s': length %lld bits, expected 1..64", s->name, (long long)length);
	if (start < 0 || start > 65535)
		return perr(p, line, "signal '%s': start bit %lld, expected 0..65535", s->name, (long long)start);
	s->start = (uint16_t)start;
	s->length = (uint8_t)length;
	p->msgs.v[msg].n_sig++;
	return 0;
}

static int parse_bo(parser *p)
{
	int rc;
	uint32_t line = cur(p)->line, tid, tn, tl, tx;
	p->pos++;
	if ((rc = need(p, T_NUM, &tid, "message id")) || (rc = need(p, T_WORD, &tn, "message name")) ||
	    (rc = need_punct(p, ':', "':' after the message name")) ||
	    (rc = need(p, T_NUM, &tl, "message length in bytes")) ||
	    (rc = need(p, T_WORD, &tx, "transmitter node name")))
		return rc;
	rmsg *m;
	if (PUSH(p, p->msgs, m))
		return -ENOMEM;
	m->line = line;
	m->first_sig = (uint32_t)p->sigs.n;
	int64_t id;
	if ((rc = tok_id(p, tid, &id)) || (rc = tok_name(p, tn, m->name, "message name")))
		return rc;
	m->raw_id = (uint32_t)id;
	snprintf(m->sender, sizeof m->sender, "%.*s", (int)p->t.v[tx].len, ttext(p, &p->t.v[tx]));
	/* Python int(text, 0): no leading zeros. */
	const tok *lt = &p->t.v[tl];
	const char *ls = ttext(p, lt);
	size_t d0 = (lt->len && (ls[0] == '+' || ls[0] == '-')) ? 1 : 0;
	int64_t len;
	if ((rc = tok_int(p, tl, &len, "message length")))
		return rc;
	if (lt->len > d0 + 1 && ls[d0] == '0' && len != 0)
		return perr(p, line, "message '%s': length '%.*s' has a leading zero", m->name, (int)lt->len, ls);
	if (len < 0 || len > 64)
		return perr(p, line, "message '%s': length %lld bytes, expected 0..64", m->name, (long long)len);
	m->len = (uint8_t)len;
	m->drop = strcmp(m->name, "VECTOR__INDEPENDENT_SIG_MSG") == 0;
	uint32_t mi = (uint32_t)(p->msgs.n - 1);
	while (at_kw(p, KW_SG))
		if ((rc = parse_sg(p, mi)))
			return rc;
	return 0;
}

/* NUMBER STRING pairs up to ';' (VAL_, VAL_TABLE_); stored when want. */
static int parse_pairs(parser *p, bool want, uint32_t *first, uint32_t *n)
{
	int rc;
	*first = (uint32_t)p->pairs.n;
	*n = 0;
	while (at_kind(p, T_NUM)) {
		uint32_t tv, ts;
		if ((rc = need(p, T_NUM, &tv, "value")) || (rc = need(p, T_STR, &ts, "quoted label")))
			return rc;
		if (!want)
			continue;
		/* Python int(): any size; beyond 64 bits nothing can match it. */
		const tok *t = &p->t.v[tv];
		const char *s = ttext(p, t);
		size_t i = (s[0] == '-' || s[0] == '+') ? 1 : 0;
		rpair *r;
		if (PUSH(p, p->pairs, r))
			return -ENOMEM;
		r->neg = s[0] == '-';
		r->tok_text = ts;
		for (; i < t->len; i++) {
			if (!isdigit((unsigned char)s[i]))
				return perr(p, t->line, "expected an integer value, got '%s'", got(p, t, (char[40]){0}));
			unsigned d = (unsigned)(s[i] - '0');
			if (r->mag > (UINT64_MAX - d) / 10)
				r->big = true;
			r->mag = r->mag * 10 + d;
		}
		(*n)++;
	}
	return need_punct(p, ';', "';' or a value and its label");
}

static int parse_val(parser *p)
{
	int rc;
	uint32_t line = cur(p)->line, tid = 0, ts, first, n;
	p->pos++;
	bool has_id = at_kind(p, T_NUM);
	if (has_id)
		tid = (uint32_t)p->pos++;
	if ((rc = need(p, T_WORD, &ts, has_id ? "signal name" : "environment variable or signal")) ||
	    (rc = parse_pairs(p, has_id, &first, &n)))
		return rc;
	if (!has_id || n == 0) /* environment variable labels, or none: nothing to read */
		return 0;
	rval *v;
	if (PUSH(p, p->vals, v))
		return -ENOMEM;
	v->line = line;
	v->tok_sig = ts;
	v->first = first;
	v->n = n;
	return tok_int(p, tid, &v->id, "message id");
}

static int parse_sig_valtype(parser *p)
{
	int rc;
	uint32_t line = cur(p)->line, tid, ts, tt;
	p->pos++;
	if ((rc = need(p, T_NUM, &tid, "message id")) || (rc = need(p, T_WORD, &ts, "signal name")) ||
	    (rc = need_punct(p, ':', "':' after the signal name")) ||
	    (rc = need(p, T_NUM, &tt, "value type 0, 1 or 2")) || (rc = need_punct(p, ';', "';'")))
		return rc;
	rvt *v;
	if (PUSH(p, p->vts, v))
		return -ENOMEM;
	v->line = line;
	v->tok_sig = ts;
	if ((rc = tok_int(p, tid, &v->id, "message id")) || (rc = tok_int(p, tt, &v->type, "value type")))
		return rc;
	return 0;
}

static int parse_sg_mul_val(parser *p)
{
	int rc;
	uint32_t line = cur(p)->line, tid, tc, tp;
	p->pos++;
	if ((rc = need(p, T_NUM, &tid, "message id")) || (rc = need(p, T_WORD, &tc, "multiplexed signal")) ||
	    (rc = need(p, T_WORD, &tp, "multiplexer switch")))
		return rc;
	uint32_t r0 = (uint32_t)p->ranges.n, rn = 0;
	for (;;) {
		uint32_t tlo, thi;
		if ((rc = need(p, T_NUM, &tlo, "value range LOW-HIGH")) ||
		    (rc = need(p, T_NUM, &thi, "'-HIGH' ending the value range")))
			return rc;
		/* "3-5" reads as the numbers 3 and -5 (cantools strips the sign). */
		int64_t lo, hi;
		const tok *h = &p->t.v[thi];
		if ((rc = tok_int(p, tlo, &lo, "range start")))
			return rc;
		if (h->len < 2 || isdigit((unsigned char)ttext(p, h)[0]))
			return perr(p, h->line, "SG_MUL_VAL_: expected a range LOW-HIGH, got '%s'", got(p, h, (char[40]){0}));
		if ((rc = text_int(p, ttext(p, h) + 1, h->len - 1, h->line, &hi, "range end")))
			return rc;
		cd_mux_range *r;
		if (PUSH(p, p->ranges, r))
			return -ENOMEM;
		r->lo = lo;
		r->hi = hi;
		rn++;
		if (!at_punct(p, ','))
			break;
		p->pos++;
	}
	if ((rc = need_punct(p, ';', "';' or ',' and another range")))
		return rc;
	rsgmv *g;
	if (PUSH(p, p->sgmvs, g))
		return -ENOMEM;
	g->line = line;
	g->tok_child = tc;
	g->tok_parent = tp;
	g->r0 = r0;
	g->rn = rn;
	return tok_int(p, tid, &g->id, "message id");
}

/* Values of BA_DEF_ / BA_DEF_REL_: strings separated by ',' or numbers. */
static int parse_def_values(parser *p, uint32_t *v0, uint32_t *vn, uint8_t *stride)
{
	int rc;
	*v0 = (uint32_t)p->pos;
	*vn = 0;
	*stride = at_kind(p, T_STR) ? 2 : 1;
	if (at_kind(p, T_STR)) {
		for (;;) {
			if ((rc = need(p, T_STR, NULL, "quoted enum value")))
				return rc;
			(*vn)++;
			if (!at_punct(p, ','))
				break;
			p->pos++;
		}
		return 0;
	}
	while (at_kind(p, T_NUM)) {
		p->pos++;
		(*vn)++;
	}
	return 0;
}

static int parse_ba_def(parser *p, bool rel)
{
	int rc;
	uint32_t line = cur(p)->line, tn, tt, v0, vn;
	uint8_t stride;
	p->pos++;
	if (!rel && (at_kw(p, KW_SG) || at_kw(p, KW_BO) || at_kw(p, KW_EV) || at_kw(p, KW_BU)))
		p->pos++;
	if (rel && (at_kw(p, KW_BU_SG_REL) || at_kw(p, KW_BU_BO_REL) || at_kw(p, KW_BU_EV_REL)))
		p->pos++;
	if ((rc = need(p, T_STR, &tn, "quoted attribute name")) ||
	    (rc = need(p, T_WORD, &tt, "attribute type (INT, HEX, FLOAT, STRING, ENUM)")) ||
	    (rc = parse_def_values(p, &v0, &vn, &stride)) || (rc = need_punct(p, ';', "';' ending the definition")))
		return rc;
	rdef *d;
	if (PUSH(p, p->defs, d))
		return -ENOMEM;
	d->line = line;
	d->tok_name = tn;
	d->tok_type = tt;
	d->v0 = v0;
	d->vn = vn;
	d->stride = stride;
	d->rel = rel;
	return 0;
}

/* An attribute's value (number or string) and the ';' after it. */
static int need_value_end(parser *p, uint32_t *tv, const char *what)
{
	*tv = (uint32_t)p->pos;
	if (!at_kind(p, T_NUM) && !at_kind(p, T_STR))
		return expected(p, what);
	p->pos++;
	return need_punct(p, ';', "';' ending the statement");
}

static int parse_ba_def_def(parser *p, bool rel)
{
	int rc;
	uint32_t line = cur(p)->line, tn, tv;
	p->pos++;
	if ((rc = need(p, T_STR, &tn, "quoted attribute name")) ||
	    (rc = need_value_end(p, &tv, "default value (number or string)")))
		return rc;
	rdefdef *d;
	if (PUSH(p, p->defdefs, d))
		return -ENOMEM;
	d->line = line;
	d->tok_name = tn;
	d->tok_value = tv;
	d->rel = rel;
	return 0;
}

static int parse_ba(parser *p)
{
	int rc;
	uint32_t line = cur(p)->line, tn, tv, tid = 0;
	uint8_t obj = 0;
	int32_t tobj = -1;
	p->pos++;
	if ((rc = need(p, T_STR, &tn, "quoted attribute name")))
		return rc;
	/* cantools reads any number of objects and uses the first. */
	for (;;) {
		uint32_t a, b;
		uint8_t k = 0;
		if (at_kw(p, KW_BO)) {
			p->pos++;
			if ((rc = need(p, T_NUM, &a, "message id")))
				return rc;
			k = KW_BO;
			b = 0;
		} else if (at_kw(p, KW_SG)) {
			p->pos++;
			if ((rc = need(p, T_NUM, &a, "message id")) || (rc = need(p, T_WORD, &b, "signal name")))
				return rc;
			k = KW_SG;
		} else if (at_kw(p, KW_BU) || at_kw(p, KW_EV)) {
			k = cur(p)->kw;
			p->pos++;
			if ((rc = need(p, T_WORD, &b, k == KW_BU ? "node name" : "environment variable name")))
				return rc;
			a = 0;
		} else {
			break;
		}
		if (!obj) {
			obj = k;
			tid = a;
			tobj = (k == KW_BO) ? -1 : (int32_t)b;
		}
	}
	if ((rc = need_value_end(p, &tv, "attribute value (number or string)")))
		return rc;
	rattr *a;
	if (PUSH(p, p->attrs, a))
		return -ENOMEM;
	a->line = line;
	a->tok_name = tn;
	a->tok_value = tv;
	a->obj = obj;
	a->tok_obj = tobj;
	if (obj == KW_BO || obj == KW_SG)
		return tok_int(p, tid, &a->id, "message id");
	return 0;
}

static int parse_ba_rel(parser *p)
{
	int rc;
	uint32_t line = cur(p)->line, tn, tv, tid, ts = 0;
	p->pos++;
	if ((rc = need(p, T_STR, &tn, "quoted attribute name")))
		return rc;
	if (at_kw(p, KW_BU_SG_REL)) {
		p->pos++;
		if ((rc = need(p, T_WORD, NULL, "node name")))
			return rc;
		if (!at_kw(p, KW_SG))
			return expected(p, "SG_");
		p->pos++;
		if ((rc = need(p, T_NUM, &tid, "message id")) || (rc = need(p, T_WORD, &ts, "signal name")))
			return rc;
	} else if (at_kw(p, KW_BU_BO_REL)) {
		p->pos++;
		if ((rc = need(p, T_WORD, NULL, "node name")) || (rc = need(p, T_NUM, &tid, "message id")))
			return rc;
	} else {
		return expected(p, "BU_SG_REL_ or BU_BO_REL_");
	}
	if ((rc = need_value_end(p, &tv, "attribute value (number or string)")))
		return rc;
	rattr *a;
	if (PUSH(p, p->attrs, a))
		return -ENOMEM;
	a->line = line;
	a->tok_name = tn;
	a->tok_value = tv;
	a->obj = KW_BA_REL;
	a->tok_obj = -1;
	return tok_int(p, tid, &a->id, "message id");
}

static int parse_cm(parser *p)
{
	int rc;
	uint32_t tid;
	p->pos++;
	if (at_kw(p, KW_SG)) {
		p->pos++;
		if ((rc = need(p, T_NUM, &tid, "message id")) || (rc = need(p, T_WORD, NULL, "signal name")) ||
		    (rc = need(p, T_STR, NULL, "quoted comment")) || (rc = tok_int(p, tid, &(int64_t){0}, "message id")))
			return rc;
	} else if (at_kw(p, KW_BO)) {
		p->pos++;
		if ((rc = need(p, T_NUM, &tid, "message id")) || (rc = need(p, T_STR, NULL, "quoted comment")) ||
		    (rc = tok_int(p, tid, &(int64_t){0}, "message id")))
			return rc;
	} else if (at_kw(p, KW_EV) || at_kw(p, KW_BU)) {
		p->pos++;
		if ((rc = need(p, T_WORD, NULL, "name")) || (rc = need(p, T_STR, NULL, "quoted comment")))
			return rc;
	} else if ((rc = need(p, T_STR, NULL, "SG_, BO_, EV_, BU_ or a quoted comment"))) {
		return rc;
	}
	return need_punct(p, ';', "';' ending the comment");
}

static int parse_ev(parser *p)
{
	int rc;
	uint32_t tt, tmin, tmax, tinit, tid;
	double d;
	p->pos++;
	if ((rc = need(p, T_WORD, NULL, "environment variable name")) || (rc = need_punct(p, ':', "':'")) ||
	    (rc = need(p, T_NUM, &tt, "variable type")) || (rc = need_punct(p, '[', "'['")) ||
	    (rc = need(p, T_NUM, &tmin, "minimum")) || (rc = need_punct(p, '|', "'|'")) ||
	    (rc = need(p, T_NUM, &tmax, "maximum")) || (rc = need_punct(p, ']', "']'")) ||
	    (rc = need(p, T_STR, NULL, "quoted unit")) || (rc = need(p, T_NUM, &tinit, "initial value")) ||
	    (rc = need(p, T_NUM, &tid, "variable id")) || (rc = need(p, T_WORD, NULL, "access type")) ||
	    (rc = need(p, T_WORD, NULL, "access node")))
		return rc;
	while (at_punct(p, ',')) {
		p->pos++;
		if ((rc = need(p, T_WORD, NULL, "access node after ','")))
			return rc;
	}
	if ((rc = need_punct(p, ';', "';' ending EV_")) || (rc = tok_int(p, tt, &(int64_t){0}, "variable type")) ||
	    (rc = tok_double(p, tmin, &d, "minimum")) || (rc = tok_double(p, tmax, &d, "maximum")) ||
	    (rc = tok_double(p, tinit, &d, "initial value")) || (rc = tok_int(p, tid, &(int64_t){0}, "variable id")))
		return rc;
	return 0;
}

static int parse_simple(parser *p, int kw)
{
	int rc;
	uint32_t t1, t2;
	p->pos++;
	switch (kw) {
	case KW_VERSION:
		return need(p, T_STR, NULL, "quoted version");
	case KW_BS:
		if ((rc = need_punct(p, ':', "':'")))
			return rc;
		if (at_kind(p, T_NUM)) /* cantools' grammar has no bit timing either */
			return perr(p, cur(p)->line, "BS_: bit timing is not read, got '%s'", got(p, cur(p), (char[40]){0}));
		return 0;
	case KW_BU:
		if ((rc = need_punct(p, ':', "':' after BU_")))
			return rc;
		while (at_kind(p, T_WORD)) /* node names, over as many lines as they take */
			p->pos++;
		return 0;
	case KW_NS:
		/* NS_ : symbols... up to the next "<token> :" (as cantools reads it). */
		if ((rc = need_punct(p, ':', "':' after NS_")))
			return rc;
		while (!at_kind(p, T_EOF) &&
		       !(p->t.v[p->pos + 1].kind == T_PUNCT && p->t.v[p->pos + 1].c == ':'))
			p->pos++;
		return 0;
	case KW_VAL_TABLE:
		if ((rc = need(p, T_WORD, NULL, "value table name")))
			return rc;
		return parse_pairs(p, false, &t1, &t2);
	case KW_BO_TX_BU:
		if ((rc = need(p, T_NUM, &t1, "message id")) || (rc = need_punct(p, ':', "':'")) ||
		    (rc = need(p, T_WORD, NULL, "transmitter node name")))
			return rc;
		while (at_punct(p, ',')) {
			p->pos++;
			if ((rc = need(p, T_WORD, NULL, "node name after ','")))
				return rc;
		}
		if ((rc = need_punct(p, ';', "';' or ',' and another node")))
			return rc;
		return tok_int(p, t1, &(int64_t){0}, "message id");
	case KW_SIG_GROUP:
		if ((rc = need(p, T_NUM, &t1, "message id")) || (rc = need(p, T_WORD, NULL, "group name")) ||
		    (rc = need(p, T_NUM, &t2, "repetitions")) || (rc = need_punct(p, ':', "':'")))
			return rc;
		while (at_kind(p, T_WORD))
			p->pos++;
		if ((rc = need_punct(p, ';', "';' or a signal name")) || (rc = tok_int(p, t1, &(int64_t){0}, "message id")))
			return rc;
		return tok_int(p, t2, &(int64_t){0}, "repetitions");
	case KW_ENVVAR_DATA:
		if ((rc = need(p, T_WORD, NULL, "environment variable name")) || (rc = need_punct(p, ':', "':'")) ||
		    (rc = need(p, T_NUM, &t1, "data size")) || (rc = need_punct(p, ';', "';'")))
			return rc;
		return tok_int(p, t1, &(int64_t){0}, "data size");
	}
	return 0;
}

static int parse_statement(parser *p)
{
	const tok *t = cur(p);
	char b[40];
	p->stmt_line = t->line;
	p->stmt_kw = t->kw;
	if (t->kind != T_KW)
		return perr(p, t->line, "expected a DBC keyword (BO_, SG_, CM_, BA_, VAL_, ...), got '%s'", got(p, t, b));
	switch (t->kw) {
	case KW_BO:
		return parse_bo(p);
	case KW_SG:
		return perr(p, t->line, "expected a DBC keyword, got 'SG_' (an SG_ follows its BO_ line or another SG_)");
	case KW_CM:
		return parse_cm(p);
	case KW_BA_DEF:
		return parse_ba_def(p, false);
	case KW_BA_DEF_REL:
		return parse_ba_def(p, true);
	case KW_BA_DEF_DEF:
		return parse_ba_def_def(p, false);
	case KW_BA_DEF_DEF_REL:
		return parse_ba_def_def(p, true);
	case KW_BA:
		return parse_ba(p);
	case KW_BA_REL:
		return parse_ba_rel(p);
	case KW_VAL:
		return parse_val(p);
	case KW_SIG_VALTYPE:
		return parse_sig_valtype(p);
	case KW_SG_MUL_VAL:
		return parse_sg_mul_val(p);
	case KW_EV:
		return parse_ev(p);
	case KW_VERSION: case KW_BS: case KW_BU: case KW_NS: case KW_VAL_TABLE: case KW_BO_TX_BU:
	case KW_SIG_GROUP: case KW_ENVVAR_DATA:
		return parse_simple(p, t->kw);
	default:
		return perr(p, t->line, "%s statements are not supported (signal types, categories, filters, "
		                        "relations outside BA_REL_)", kw_text[t->kw]);
	}
}

/* ------------------------------------------------------------ attributes */

/* Token of a definition's i-th value. */
static const tok *def_value(const parser *p, const rdef *d, uint32_t i)
{
	return &p->t.v[d->v0 + i * d->stride];
}

static const rdef *find_def(const parser *p, const tok *name, bool rel)
{
	for (size_t k = p->defs.n; k-- > 0;) {
		const tok *d = &p->t.v[p->defs.v[k].tok_name];
		if (p->defs.v[k].rel == rel && d->len == name->len &&
		    memcmp(ttext(p, d), ttext(p, name), d->len) == 0)
			return &p->defs.v[k];
	}
	return NULL;
}

static const rdef *find_def_lit(const parser *p, const char *name)
{
	for (size_t k = p->defs.n; k-- > 0;)
		if (!p->defs.v[k].rel && teq(p, &p->t.v[p->defs.v[k].tok_name], name))
			return &p->defs.v[k];
	return NULL;
}

/* Python Decimal() of a token's text (a string's content, or a number). */
static bool decimal_text(const parser *p, const tok *t, double *v, bool *finite)
{
	char b[96];
	size_t n = t->len, i = 0, k = 0;
	const char *s = ttext(p, t);
	while (n && isspace((unsigned char)s[n - 1]))
		n--;
	while (i < n && isspace((unsigned char)s[i]))
		i++;
	if (n - i >= sizeof b || i == n)
		return false;
	for (; i < n; i++)
		if (s[i] != '_')
			b[k++] = s[i];
	b[k] = '\0';
	const char *q = b + (b[0] == '+' || b[0] == '-');
	if (!strcasecmp(q, "inf") || !strcasecmp(q, "infinity") || !strcasecmp(q, "nan") || !strcasecmp(q, "snan")) {
		*v = strtod(b, NULL);
		*finite = false;
		return true;
	}
	/* digits with an optional point (at least one digit), optional exponent */
	size_t j = 0, digits = 0;
	while (isdigit((unsigned char)q[j]))
		j++, digits++;
	if (q[j] == '.')
		for (j++; isdigit((unsigned char)q[j]); j++)
			digits++;
	if (!digits)
		return false;
	if (q[j] == 'e' || q[j] == 'E') {
		j++;
		if (q[j] == '+' || q[j] == '-')
			j++;
		if (!isdigit((unsigned char)q[j]))
			return false;
		while (isdigit((unsigned char)q[j]))
			j++;
	}
	if (q[j])
		return false;
	*v = strtod(b, NULL);
	*finite = true;
	return true;
}

enum atype { A_INT, A_FLOAT, A_STRING, A_OTHER_ENUM };

static enum atype def_type(const parser *p, const rdef *d)
{
	const tok *t = &p->t.v[d->tok_type];
	if (teq(p, t, "INT") || teq(p, t, "HEX") || teq(p, t, "ENUM"))
		return A_INT;
	if (teq(p, t, "FLOAT"))
		return A_FLOAT;
	return A_STRING;
}

/* A value converted as cantools converts it for a definition's type. */
static int attr_value(parser *p, const rdef *d, const tok *v, uint32_t line, const char *what, double *out)
{
	enum atype ty = def_type(p, d);
	bool finite = true;
	double x = 0;
	if (ty == A_STRING) {
		*out = 0;
		return 0;
	}
	if (!decimal_text(p, v, &x, &finite) || (ty == A_INT && !finite))
		return perr(p, line, "%s: expected a %s number for attribute '%.*s', got '%s'", what,
		            ty == A_INT ? "finite" : "", (int)p->t.v[d->tok_name].len, ttext(p, &p->t.v[d->tok_name]),
		            got(p, v, (char[40]){0}));
	*out = ty == A_INT ? trunc(x) : x;
	return 0;
}

/* The last BA_ naming this attribute for this object. */
static const rattr *find_attr(const parser *p, const char *name, uint8_t obj, int64_t id, const char *sig)
{
	for (size_t k = p->attrs.n; k-- > 0;) {
		const rattr *a = &p->attrs.v[k];
		if (a->obj != obj || !teq(p, &p->t.v[a->tok_name], name))
			continue;
		if ((obj == KW_BO || obj == KW_SG) && a->id != id)
			continue;
		if (obj == KW_SG && !teq(p, &p->t.v[a->tok_obj], sig))
			continue;
		return a;
	}
	return NULL;
}

static int check_attributes(parser *p)
{
	int rc;
	for (size_t k = 0; k < p->defs.n; k++) {
		const rdef *d = &p->defs.v[k];
		enum atype ty = def_type(p, d);
		if (ty == A_STRING || teq(p, &p->t.v[d->tok_type], "ENUM") || d->vn == 0)
			continue;
		/* INT, HEX, FLOAT with values: minimum and maximum. */
		double x;
		if (d->vn < 2)
			return perr(p, d->line, "BA_DEF_: attribute '%.*s' needs a minimum and a maximum",
			            (int)p->t.v[d->tok_name].len, ttext(p, &p->t.v[d->tok_name]));
		for (uint32_t j = 0; j < 2; j++)
			if ((rc = attr_value(p, d, def_value(p, d, j), d->line, "BA_DEF_", &x)))
				return rc;
	}
	for (size_t k = 0; k < p->defdefs.n; k++) {
		const rdefdef *dd = &p->defdefs.v[k];
		const rdef *d = find_def(p, &p->t.v[dd->tok_name], dd->rel);
		double x;
		/* An ENUM default is one of its names, not converted. */
		if (d && !teq(p, &p->t.v[d->tok_type], "ENUM") && (rc = attr_value(p, d, &p->t.v[dd->tok_value], dd->line, "BA_DEF_DEF_", &x)))
			return rc;
	}
	for (size_t k = 0; k < p->attrs.n; k++) {
		const rattr *a = &p->attrs.v[k];
		const tok *name = &p->t.v[a->tok_name];
		const rdef *d = find_def(p, name, a->obj == KW_BA_REL);
		double x;
		if (!d)
			return perr(p, a->line, "%s: attribute '%.*s' has no %s definition", a->obj == KW_BA_REL ? "BA_REL_" : "BA_",
			            (int)name->len, ttext(p, name), a->obj == KW_BA_REL ? "BA_DEF_REL_" : "BA_DEF_");
		if ((rc = attr_value(p, d, &p->t.v[a->tok_value], a->line, a->obj == KW_BA_REL ? "BA_REL_" : "BA_", &x)))
			return rc;
	}
	return 0;
}

/* The default of a definition: the last BA_DEF_DEF_ for its name. */
static const rdefdef *find_default(const parser *p, const rdef *d)
{
	for (size_t k = p->defdefs.n; k-- > 0;) {
		const rdefdef *dd = &p->defdefs.v[k];
		const tok *a = &p->t.v[dd->tok_name], *b = &p->t.v[d->tok_name];
		if (!dd->rel && a->len == b->len && memcmp(ttext(p, a), ttext(p, b), a->len) == 0)
			return dd;
	}
	return NULL;
}

static bool tok_ends_with(const parser *p, const tok *t, const char *suffix)
{
	size_t n = strlen(suffix);
	return t->len >= n && memcmp(ttext(p, t) + t->len - n, suffix, n) == 0;
}

/* Frame format of a message (VFrameFormat as cantools reads it): *fd set when
 * its name ends with CAN_FD. */
static int frame_format(parser *p, rmsg *m)
{
	static const char *const vector_enum[16] = {
		"StandardCAN", "ExtendedCAN", "reserved", "J1939PG", "reserved", "reserved", "reserved", "reserved",
		"reserved", "reserved", "reserved", "reserved", "reserved", "reserved", "StandardCAN_FD",
		"ExtendedCAN_FD",
	};
	const rdef *d = find_def_lit(p, "VFrameFormat");
	m->fd = false;
	if (!d)
		return 0;
	const rattr *a = find_attr(p, "VFrameFormat", KW_BO, m->raw_id, NULL);
	const rdefdef *dd = find_default(p, d);
	bool is_int = teq(p, &p->t.v[d->tok_type], "INT"), is_enum = teq(p, &p->t.v[d->tok_type], "ENUM");
	uint32_t nchoices = is_int ? 16 : (is_enum && d->vn && p->t.v[d->v0].kind == T_STR) ? d->vn : 0;
	double v;
	int rc;
	if (is_int && !dd)
		return perr(p, d->line, "VFrameFormat: an INT definition needs a default (BA_DEF_DEF_)");
	if (a) {
		if ((rc = attr_value(p, d, &p->t.v[a->tok_value], a->line, "BA_", &v)))
			return rc;
		if (def_type(p, d) != A_INT || (!is_int && !nchoices))
			return perr(p, a->line, "VFrameFormat: its definition (line %u) has no enum values to select", d->line);
		int64_t i = (int64_t)v;
		if (i < 0) /* Python indexing from the end, as cantools does */
			i += nchoices;
		if (i < 0 || i >= (int64_t)nchoices)
			return perr(p, a->line, "VFrameFormat: value %lld is not one of the %u values of its definition (line %u)",
			            (long long)v, nchoices, d->line);
		if (is_int)
			m->fd = strlen(vector_enum[i]) >= 6 && strcmp(vector_enum[i] + strlen(vector_enum[i]) - 6, "CAN_FD") == 0;
		else
			m->fd = tok_ends_with(p, def_value(p, d, (uint32_t)i), "CAN_FD");
		return 0;
	}
	if (!dd)
		return 0;
	if (is_int) {
		if ((rc = attr_value(p, d, &p->t.v[dd->tok_value], dd->line, "BA_DEF_DEF_", &v)))
			return rc;
		if (v < 0 || v >= 16)
			return perr(p, dd->line, "VFrameFormat: default %g is not one of the 16 frame formats", v);
		m->fd = strstr(vector_enum[(int)v], "CAN_FD") != NULL;
		return 0;
	}
	/* An ENUM (or other) default is the name itself. */
	m->fd = tok_ends_with(p, &p->t.v[dd->tok_value], "CAN_FD");
	return 0;
}

/* cantools' type checks of the attributes it interprets for each signal. */
static int check_signal_attrs(parser *p, const rmsg *m, const rsig *r)
{
	static const char *const numeric[] = {"GenSigStartValue", "SPN"};
	for (int k = 0; k < 2; k++) {
		const rattr *a = find_attr(p, numeric[k], KW_SG, m->raw_id, r->s.name);
		if (!a)
			continue;
		const rdef *d = find_def(p, &p->t.v[a->tok_name], false);
		enum atype ty = def_type(p, d);
		if (ty == A_STRING || (k == 1 && ty == A_FLOAT))
			return perr(p, a->line, "BA_ \"%s\" of signal '%s': expected a%s number, the definition (line %u) makes it %.*s",
			            numeric[k], r->s.name, k == 1 ? "n integer" : "", d->line, (int)p->t.v[d->tok_type].len,
			            ttext(p, &p->t.v[d->tok_type]));
	}
	return 0;
}

static int check_send_type(parser *p, const rmsg *m)
{
	const rdef *d = find_def_lit(p, "GenMsgSendType");
	if (!d)
		return 0;
	const rattr *a = find_attr(p, "GenMsgSendType", KW_BO, m->raw_id, NULL);
	bool is_enum = teq(p, &p->t.v[d->tok_type], "ENUM") && d->vn && p->t.v[d->v0].kind == T_STR;
	enum atype ty = def_type(p, d);
	if (a) {
		if (is_enum) {
			double v;
			int rc = attr_value(p, d, &p->t.v[a->tok_value], a->line, "BA_", &v);
			int64_t i = (int64_t)v < 0 ? (int64_t)v + d->vn : (int64_t)v;
			if (rc)
				return rc;
			if (i < 0 || i >= (int64_t)d->vn)
				return perr(p, a->line, "GenMsgSendType: value %g is not one of the %u values of its definition", v, d->vn);
			return 0;
		}
		if (ty != A_STRING)
			return perr(p, a->line, "GenMsgSendType of message '%s': expected a string or enum value", m->name);
		return 0;
	}
	const rdefdef *dd = find_default(p, d);
	if (dd && (ty == A_INT && !teq(p, &p->t.v[d->tok_type], "ENUM")))
		return perr(p, dd->line, "GenMsgSendType: expected a string or enum default, the definition makes it a number");
	if (dd && ty == A_FLOAT)
		return perr(p, dd->line, "GenMsgSendType: expected a string or enum default, the definition makes it a number");
	return 0;
}

/* Long name of a message or signal: the attribute's value as text. */
static int long_name(parser *p, const rattr *a, const char *fallback, uint32_t *off)
{
	if (!a)
		return pool_add(p, fallback, strlen(fallback), false, off) ? -ENOMEM : 0;
	const rdef *d = find_def(p, &p->t.v[a->tok_name], false);
	const tok *v = &p->t.v[a->tok_value];
	if (def_type(p, d) != A_STRING) {
		double x;
		int rc = attr_value(p, d, v, a->line, "BA_", &x);
		if (rc)
			return rc;
		char b[40];
		snprintf(b, sizeof b, def_type(p, d) == A_INT ? "%.0f" : "%.17g", x);
		return pool_add(p, b, strlen(b), false, off) ? -ENOMEM : 0;
	}
	return pool_add(p, ttext(p, v), v->len, v->kind == T_STR, off) ? -ENOMEM : 0;
}

/* ------------------------------------------------------------ messages */

/* The signal records of a message (NULL when it has none). */
static rsig *msg_sigs(parser *p, const rmsg *m)
{
	return m->n_sig ? p->sigs.v + m->first_sig : NULL;
}

static unsigned lin_first(const cd_dbc_signal *s)
{
	return s->order == CD_ORDER_INTEL ? s->start : (unsigned)(s->start / 8 * 8 + 7 - s->start % 8);
}

/* Physical bits (byte * 8 + bit) a signal covers. */
static void signal_bits(rsig *r)
{
	memset(r->bits, 0, sizeof r->bits);
	unsigned p = r->s.lin_first;
	for (unsigned k = 0; k < r->s.length; k++, p++) {
		unsigned phys = r->s.order == CD_ORDER_INTEL ? p : p / 8 * 8 + 7 - p % 8;
		if (phys < 512)
			r->bits[phys / 64] |= 1ull << (phys % 64);
	}
}

static bool bits_overlap(const rsig *a, const rsig *b)
{
	for (int k = 0; k < 8; k++)
		if (a->bits[k] & b->bits[k])
			return true;
	return false;
}

static bool ranges_meet(const parser *p, const rsig *a, const rsig *b)
{
	for (uint32_t i = 0; i < a->mux_rn; i++)
		for (uint32_t j = 0; j < b->mux_rn; j++) {
			const cd_mux_range *x = &p->ranges.v[a->mux_r0 + i], *y = &p->ranges.v[b->mux_r0 + j];
			if (x->lo <= y->hi && y->lo <= x->hi && x->lo <= x->hi && y->lo <= y->hi)
				return true;
		}
	return false;
}

/* Can a and b (signals of one message, decodable) be in one frame?  Unless
 * they hang from one switch through children selected by disjoint values. */
static bool copresent(const parser *p, const rsig *sig, uint32_t a, uint32_t b)
{
	/* Ancestors of a, a included. */
	uint32_t chain_a[CD_MUX_MAX_SWITCHES + 2], na = 0;
	for (int32_t x = (int32_t)a; x >= 0 && na < CD_MUX_MAX_SWITCHES + 2; x = sig[x].s.mux_parent)
		chain_a[na++] = (uint32_t)x;
	uint32_t prev_b = b;
	for (int32_t x = (int32_t)b; x >= 0; prev_b = (uint32_t)x, x = sig[x].s.mux_parent) {
		for (uint32_t i = 0; i < na; i++) {
			if (chain_a[i] != (uint32_t)x)
				continue;
			/* x is the lowest common ancestor. */
			if (i == 0 || (uint32_t)x == b)
				return true; /* one is the other's ancestor */
			return ranges_meet(p, &sig[chain_a[i - 1]], &sig[prev_b]);
		}
	}
	return true; /* different top-level signals */
}

/* SG_MUL_VAL_ records of message m for a child (and a parent, or any). */
static const rsgmv *find_sgmv(parser *p, const rmsg *m, const char *child, const char *parent)
{
	for (size_t k = p->sgmvs.n; k-- > 0;) {
		rsgmv *g = &p->sgmvs.v[k];
		if (g->id == m->raw_id && teq(p, &p->t.v[g->tok_child], child) &&
		    (!parent || teq(p, &p->t.v[g->tok_parent], parent)))
			return g;
	}
	return NULL;
}

static int add_range(parser *p, rsig *r, int64_t lo, int64_t hi)
{
	cd_mux_range *x;
	if (PUSH(p, p->ranges, x))
		return -ENOMEM;
	x->lo = lo;
	x->hi = hi;
	if (!r->mux_rn)
		r->mux_r0 = (uint32_t)(p->ranges.n - 1);
	r->mux_rn++;
	return 0;
}

/* Copies the ranges of g to the end of the range list, for r. */
static int take_ranges(parser *p, rsig *r, rsgmv *g)
{
	g->used = true;
	for (uint32_t k = 0; k < g->rn; k++) {
		cd_mux_range x = p->ranges.v[g->r0 + k];
		if (add_range(p, r, x.lo, x.hi))
			return -ENOMEM;
	}
	return 0;
}

static bool marker_is_switch(const parser *p, const rsig *r)
{
	return r->marker >= 0 && tok_ends_with(p, &p->t.v[r->marker], "M");
}

/* Multiplexing of message m, as cantools reads it: with exactly one switch,
 * `mN` selects by value N (and SG_MUL_VAL_ adds values); otherwise only
 * SG_MUL_VAL_ says which switch selects a signal, and for which values. */
static int resolve_mux(parser *p, rmsg *m)
{
	rsig *sig = msg_sigs(p, m);
	uint32_t n = m->n_sig, nsw = 0, the_switch = 0;
	int rc;
	for (uint32_t k = 0; k < n; k++)
		if (marker_is_switch(p, &sig[k]))
			nsw++, the_switch = k;
	for (uint32_t k = 0; k < n; k++) {
		rsig *r = &sig[k];
		cd_dbc_signal *s = &r->s;
		if (marker_is_switch(p, r))
			s->mux |= CD_MUX_SWITCH;
		if (r->marker < 0 || (nsw == 1 && k == the_switch))
			continue;
		const tok *mk = &p->t.v[r->marker];
		const char *mt = ttext(p, mk);
		if (nsw == 1) {
			/* mN under the one switch */
			size_t d = 1;
			while (d < mk->len && isdigit((unsigned char)mt[d]))
				d++;
			if (mt[0] != 'm' || d == 1 || d != mk->len)
				return perr(p, s->line, "signal '%s': multiplexer indicator '%.*s' where the message's one switch "
				                        "'%s' needs mN (N the selecting value)",
				            s->name, (int)mk->len, mt, sig[the_switch].s.name);
			int64_t v;
			if ((rc = text_int(p, mt + 1, mk->len - 1, s->line, &v, "multiplexer value")) ||
			    (rc = add_range(p, r, v, v)))
				return rc;
			rsgmv *g = (rsgmv *)find_sgmv(p, m, s->name, sig[the_switch].s.name);
			if (g && (rc = take_ranges(p, r, g)))
				return rc;
			s->mux_parent = (int32_t)the_switch;
			continue;
		}
		/* No switch or several: SG_MUL_VAL_ alone. */
		rsgmv *g = (rsgmv *)find_sgmv(p, m, s->name, NULL);
		if (!g) {
			if (!marker_is_switch(p, r))
				warn(p, W_MUX_ORPHAN, s->line,
				     "signal '%s' is marked '%.*s' but no switch selects it: decoded in every frame",
				     s->name, (int)mk->len, mt);
			continue;
		}
		const tok *pt = &p->t.v[g->tok_parent];
		for (size_t j = 0; j < p->sgmvs.n; j++) {
			const rsgmv *h = &p->sgmvs.v[j];
			if (h->id == m->raw_id && teq(p, &p->t.v[h->tok_child], s->name) &&
			    !(p->t.v[h->tok_parent].len == pt->len && !memcmp(ttext(p, &p->t.v[h->tok_parent]), ttext(p, pt), pt->len)))
				return perr(p, h->line, "SG_MUL_VAL_: signal '%s' is selected by both '%.*s' (line %u) and '%.*s'",
				            s->name, (int)pt->len, ttext(p, pt), g->line, (int)p->t.v[h->tok_parent].len,
				            ttext(p, &p->t.v[h->tok_parent]));
		}
		if ((rc = take_ranges(p, r, g)))
			return rc;
		s->mux_parent = -2; /* resolved below */
		for (uint32_t j = 0; j < n; j++)
			if (teq(p, pt, sig[j].s.name))
				s->mux_parent = (int32_t)j;
		if (s->mux_parent == -2) {
			warn(p, W_MUX_DEAD, g->line, "SG_MUL_VAL_: switch '%.*s' of signal '%s' is not in message '%s': "
			                             "the signal is never decoded", (int)pt->len, ttext(p, pt), s->name, m->name);
			s->flags |= CD_SIGF_NEVER;
			s->mux_parent = -1;
		} else if (!(sig[s->mux_parent].s.mux & CD_MUX_SWITCH) && !marker_is_switch(p, &sig[s->mux_parent])) {
			warn(p, W_MUX_DEAD, g->line, "SG_MUL_VAL_: '%.*s' selects signal '%s' but is no multiplexer switch (M): "
			                             "the signal is never decoded", (int)pt->len, ttext(p, pt), s->name);
			s->flags |= CD_SIGF_NEVER;
		}
	}
	/* Unused SG_MUL_VAL_ of this message. */
	for (size_t k = 0; k < p->sgmvs.n; k++) {
		rsgmv *g = &p->sgmvs.v[k];
		if (g->id == m->raw_id && !g->used && !g->superseded)
			warn(p, W_SGMV_UNUSED, g->line, "SG_MUL_VAL_ for signal '%.*s' of message '%s' selects nothing (%s)",
			     (int)p->t.v[g->tok_child].len, ttext(p, &p->t.v[g->tok_child]), m->name,
			     nsw == 1 ? "the message's one switch and mN decide" : "no such muxed signal");
	}
	/* Reachable from the top: parents decodable switches. */
	bool changed = true;
	while (changed) {
		changed = false;
		for (uint32_t k = 0; k < n; k++) {
			cd_dbc_signal *s = &sig[k].s;
			if (s->flags & CD_SIGF_NEVER || s->mux_parent < 0)
				continue;
			const cd_dbc_signal *par = &sig[s->mux_parent].s;
			if ((par->flags & CD_SIGF_NEVER) || s->mux_parent == (int32_t)k || sig[k].mux_rn == 0) {
				s->flags |= CD_SIGF_NEVER;
				changed = true;
				warn(p, W_MUX_DEAD, s->line, "signal '%s': its switch '%s' is never decoded or selects it by no "
				                             "value: the signal is never decoded", s->name, par->name);
			}
		}
	}
	/* A cycle leaves every member with a parent that is never at the top. */
	for (uint32_t k = 0; k < n; k++) {
		uint32_t depth = 0;
		int32_t x = (int32_t)k;
		while (x >= 0 && depth <= n && !(sig[x].s.flags & CD_SIGF_NEVER))
			x = sig[x].s.mux_parent, depth++;
		if (depth > n) {
			sig[k].s.flags |= CD_SIGF_NEVER;
			warn(p, W_MUX_DEAD, sig[k].s.line, "signal '%s': its switches select each other: never decoded",
			     sig[k].s.name);
		} else if (x >= 0 && !(sig[k].s.flags & CD_SIGF_NEVER)) {
			sig[k].s.flags |= CD_SIGF_NEVER; /* an ancestor is never decoded */
		}
	}
	for (uint32_t k = 0; k < n; k++) {
		cd_dbc_signal *s = &sig[k].s;
		if (s->mux_parent >= 0 && !(s->flags & CD_SIGF_NEVER))
			s->mux |= CD_MUX_MUXED;
	}
	return 0;
}

/* Layout and checks of one message's signals: floats, bits, ranges. */
static int check_signals(parser *p, rmsg *m)
{
	rsig *sig = msg_sigs(p, m);
	bool lenient = p->flags & CD_DBC_LENIENT;
	for (uint32_t k = 0; k < m->n_sig; k++) {
		cd_dbc_signal *s = &sig[k].s;
		s->lin_first = (uint16_t)lin_first(s);
		if (sig[k].vt == 1 || sig[k].vt == 2) {
			if (s->length == 16 || s->length == 32 || s->length == 64) {
				s->val_type = s->length == 16 ? CD_VAL_FLOAT16 : s->length == 32 ? CD_VAL_FLOAT32 : CD_VAL_FLOAT64;
			} else if (!lenient) {
				return perr(p, s->line, "signal '%s': float signals have 16, 32 or 64 bits, got %u", s->name, s->length);
			} else {
				warn(p, W_FLOAT_LEN, s->line, "signal '%s': a %u-bit float cannot be decoded: never decoded", s->name,
				     s->length);
				s->flags |= CD_SIGF_NEVER;
			}
		}
		if ((s->min == 0.0 && s->max == 0.0) || s->min > s->max)
			s->flags |= CD_SIGF_NO_RANGE;
		if (s->min > s->max)
			warn(p, W_RANGE, s->line, "signal '%s': minimum %g above maximum %g: range not checked", s->name, s->min,
			     s->max);
		if (s->factor == 0.0)
			warn(p, W_FACTOR0, s->line, "signal '%s': factor 0: it always reads its offset and cannot be encoded",
			     s->name);
		if (s->factor == 1.0 && s->offset == 0.0)
			s->flags |= CD_SIGF_IDENTITY;
	}
	/* Bits within the message, then no overlap where both can be present. */
	for (uint32_t k = 0; k < m->n_sig; k++) {
		cd_dbc_signal *s = &sig[k].s;
		if (s->flags & CD_SIGF_NEVER)
			continue;
		if ((unsigned)s->lin_first + s->length > 8u * m->len) {
			if (!lenient)
				return perr(p, s->line, "signal '%s': bits %u..%u lie outside the %u-byte message '%s'", s->name,
				            s->lin_first, s->lin_first + s->length - 1, m->len, m->name);
			warn(p, W_OUTSIDE, s->line, "signal '%s': bits %u..%u lie outside the %u-byte message '%s': never decoded",
			     s->name, s->lin_first, s->lin_first + s->length - 1, m->len, m->name);
			s->flags |= CD_SIGF_NEVER;
			for (uint32_t j = 0; j < m->n_sig; j++) /* and what it selects */
				for (int32_t x = sig[j].s.mux_parent; x >= 0; x = sig[x].s.mux_parent)
					if (x == (int32_t)k) {
						sig[j].s.flags |= CD_SIGF_NEVER;
						break;
					}
		}
	}
	for (uint32_t k = 0; k < m->n_sig; k++)
		signal_bits(&sig[k]);
	for (uint32_t b = 0; b < m->n_sig; b++) {
		if (sig[b].s.flags & CD_SIGF_NEVER)
			continue;
		for (uint32_t a = 0; a < b; a++) {
			if ((sig[a].s.flags & CD_SIGF_NEVER) || !bits_overlap(&sig[a], &sig[b]) || !copresent(p, sig, a, b))
				continue;
			if (!lenient)
				return perr(p, sig[b].s.line, "signals '%s' (line %u) and '%s' overlap in message '%s'",
				            sig[a].s.name, sig[a].s.line, sig[b].s.name, m->name);
			warn(p, W_OVERLAP, sig[b].s.line, "signals '%s' and '%s' overlap in message '%s': each is decoded on its own",
			     sig[a].s.name, sig[b].s.name, m->name);
		}
	}
	return 0;
}

static int cmp_label(const void *a, const void *b)
{
	const cd_dbc_label *x = a, *y = b;
	return x->raw < y->raw ? -1 : x->raw > y->raw;
}

/* Labels of a signal from its claimed VAL_: raw patterns it can produce. */
static int add_labels(parser *p, rsig *r)
{
	cd_dbc_signal *s = &r->s;
	s->first_label = (uint32_t)p->labels.n;
	s->n_labels = 0;
	if (r->val < 0)
		return 0;
	const rval *v = &p->vals.v[r->val];
	for (uint32_t k = 0; k < v->n; k++) {
		const rpair *pr = &p->pairs.v[v->first + k];
		uint64_t raw;
		bool as_signed = s->is_signed || s->val_type != CD_VAL_INT;
		if (pr->big || (pr->neg && !as_signed) || (as_signed && pr->mag > (uint64_t)INT64_MAX + pr->neg))
			continue; /* no raw value of this signal is that number */
		raw = pr->neg ? (uint64_t)0 - pr->mag : pr->mag;
		cd_dbc_label *l;
		uint32_t off;
		const tok *t = &p->t.v[pr->tok_text];
		if (pool_add(p, ttext(p, t), t->len, true, &off) || PUSH(p, p->labels, l))
			return -ENOMEM;
		l->raw = raw;
		l->text = (const char *)(uintptr_t)off;
		s->n_labels++;
	}
	/* Sorted; a later label for the same value replaces the earlier one. */
	if (!s->n_labels)
		return 0;
	cd_dbc_label *l = p->labels.v + s->first_label;
	for (uint32_t i = 1; i < s->n_labels; i++) { /* stable insertion sort */
		cd_dbc_label x = l[i];
		uint32_t j = i;
		while (j > 0 && cmp_label(&l[j - 1], &x) > 0)
			l[j] = l[j - 1], j--;
		l[j] = x;
	}
	uint32_t w = 0;
	for (uint32_t i = 0; i < s->n_labels; i++) {
		if (w && l[w - 1].raw == l[i].raw)
			w--;
		l[w++] = l[i];
	}
	p->labels.n = s->first_label + w;
	s->n_labels = w;
	return 0;
}

/* Everything cantools reads per message, in its order: frame format,
 * signals (names, types, labels, multiplexing), the message, then the
 * layout checks. */
static int load_message(parser *p, rmsg *m)
{
	int rc;
	rsig *sig = msg_sigs(p, m);
	if ((rc = frame_format(p, m)))
		return rc;
	for (uint32_t k = 0; k < m->n_sig; k++) {
		rsig *r = &sig[k];
		cd_dbc_signal *s = &r->s;
		if ((rc = long_name(p, find_attr(p, "SystemSignalLongSymbol", KW_SG, m->raw_id, s->name), s->name,
		                    &r->long_name)))
			return rc;
		const tok *u = &p->t.v[r->unit_tok];
		if (pool_add(p, ttext(p, u), u->len, true, &r->unit))
			return -ENOMEM;
		for (size_t j = p->vts.n; j-- > 0;) {
			rvt *v = &p->vts.v[j];
			if (v->id == m->raw_id && !v->superseded && teq(p, &p->t.v[v->tok_sig], s->name)) {
				v->claimed = true;
				r->vt = (int32_t)v->type;
				if (v->type != 0 && v->type != 1 && v->type != 2)
					warn(p, W_VALTYPE, v->line, "SIG_VALTYPE_ %lld for signal '%s': read as an integer signal",
					     (long long)v->type, s->name);
				break;
			}
		}
		for (size_t j = p->vals.n; j-- > 0;) {
			rval *v = &p->vals.v[j];
			if (v->id == m->raw_id && !v->superseded && teq(p, &p->t.v[v->tok_sig], s->name)) {
				v->claimed = true;
				r->val = (int32_t)j;
				break;
			}
		}
		if ((rc = check_signal_attrs(p, m, r)))
			return rc;
	}
	if ((rc = resolve_mux(p, m)) || (rc = check_send_type(p, m)))
		return rc;
	if ((rc = long_name(p, find_attr(p, "SystemMessageLongSymbol", KW_BO, m->raw_id, NULL), m->name,
	                    &m->long_name)))
		return rc;
	bool ext = m->raw_id & 0x80000000u;
	uint32_t id = m->raw_id & 0x7FFFFFFFu;
	if (ext && id > CD_EFF_MASK)
		return perr(p, m->line, "message '%s': extended id 0x%X exceeds 29 bits", m->name, id);
	if (!ext && id > CD_SFF_MASK)
		return perr(p, m->line, "message '%s': standard id %u (0x%X) exceeds 11 bits (extended ids have bit 31 set)",
		            m->name, id, id);
	/* Frames longer than 8 bytes can only be CAN FD. */
	if (m->len > 8 && cd_len_valid(m->len, true))
		m->fd = true;
	if (!cd_len_valid(m->len, m->fd))
		warn(p, W_FRAME_LEN, m->line, "message '%s': %u bytes is no %s frame length: its frames cannot be received",
		     m->name, m->len, m->fd ? "CAN FD" : "CAN");
	if ((rc = check_signals(p, m)))
		return rc;
	uint32_t nsw = 0;
	for (uint32_t k = 0; k < m->n_sig; k++) {
		cd_dbc_signal *s = &sig[k].s;
		if ((s->mux & CD_MUX_SWITCH) && !(s->flags & CD_SIGF_NEVER)) {
			if (s->val_type != CD_VAL_INT)
				return perr(p, s->line, "signal '%s': a multiplexer switch must be an integer signal", s->name);
			if (nsw == CD_MUX_MAX_SWITCHES)
				return perr(p, s->line, "message '%s': more than %d multiplexer switches", m->name,
				            CD_MUX_MAX_SWITCHES);
			s->mux_slot = (uint8_t)nsw++;
		}
		if ((rc = add_labels(p, &sig[k])))
			return rc;
	}
	return 0;
}

static bool tok_same(const parser *p, uint32_t a, uint32_t b)
{
	const tok *x = &p->t.v[a], *y = &p->t.v[b];
	return x->len == y->len && memcmp(ttext(p, x), ttext(p, y), x->len) == 0;
}

/* Later VAL_ / SIG_VALTYPE_ / SG_MUL_VAL_ for the same target replace earlier ones. */
static void mark_superseded(parser *p)
{
	for (size_t a = 0; a < p->vals.n; a++)
		for (size_t b = a + 1; b < p->vals.n && !p->vals.v[a].superseded; b++)
			if (p->vals.v[a].id == p->vals.v[b].id && tok_same(p, p->vals.v[a].tok_sig, p->vals.v[b].tok_sig))
				p->vals.v[a].superseded = true;
	for (size_t a = 0; a < p->vts.n; a++)
		for (size_t b = a + 1; b < p->vts.n && !p->vts.v[a].superseded; b++)
			if (p->vts.v[a].id == p->vts.v[b].id && tok_same(p, p->vts.v[a].tok_sig, p->vts.v[b].tok_sig))
				p->vts.v[a].superseded = true;
	for (size_t a = 0; a < p->sgmvs.n; a++)
		for (size_t b = a + 1; b < p->sgmvs.n && !p->sgmvs.v[a].superseded; b++) {
			const rsgmv *x = &p->sgmvs.v[a], *y = &p->sgmvs.v[b];
			if (x->id == y->id && tok_same(p, x->tok_child, y->tok_child) && tok_same(p, x->tok_parent, y->tok_parent))
				p->sgmvs.v[a].superseded = true;
		}
}

/* ------------------------------------------------------------ layout */

static int cmp_msg(const void *a, const void *b)
{
	const cd_dbc_message *x = a, *y = b;
	if (x->ext != y->ext)
		return x->ext ? 1 : -1;
	return x->id < y->id ? -1 : x->id > y->id;
}

static int check_unique(parser *p)
{
	for (size_t a = 0; a < p->msgs.n; a++) {
		const rmsg *x = &p->msgs.v[a];
		if (x->drop)
			continue;
		for (size_t b = a + 1; b < p->msgs.n; b++) {
			const rmsg *y = &p->msgs.v[b];
			if (y->drop)
				continue;
			if (x->raw_id == y->raw_id)
				return perr(p, y->line, "message '%s': id %u already used by '%s' (line %u)", y->name,
				            y->raw_id & 0x7FFFFFFFu, x->name, x->line);
			if (!strcmp(x->name, y->name) || !strcmp(p->pool.v + x->long_name, p->pool.v + y->long_name))
				return perr(p, y->line, "message name '%s' already used (line %u)",
				            strcmp(x->name, y->name) ? p->pool.v + y->long_name : y->name, x->line);
		}
		const rsig *sig = msg_sigs(p, x);
		for (uint32_t i = 0; i < x->n_sig; i++)
			for (uint32_t j = i + 1; j < x->n_sig; j++)
				if (!strcmp(sig[i].s.name, sig[j].s.name) ||
				    !strcmp(p->pool.v + sig[i].long_name, p->pool.v + sig[j].long_name))
					return perr(p, sig[j].s.line, "signal '%s' already defined in message '%s' (line %u)",
					            strcmp(sig[i].s.name, sig[j].s.name) ? p->pool.v + sig[j].long_name
					                                                 : sig[j].s.name,
					            x->name, sig[i].s.line);
	}
	return 0;
}

/* Decode order of a message with switches: top-level signals, then what
 * each selects, breadth first. */
static int build_order(parser *p, cd_dbc_message *dm, const cd_dbc_signal *s)
{
	dm->order_first = (uint32_t)p->order.n;
	uint32_t *q;
	for (uint32_t k = 0; k < dm->n_signals; k++)
		if (!(s[k].flags & CD_SIGF_NEVER) && s[k].mux_parent < 0) {
			if (PUSH(p, p->order, q))
				return -ENOMEM;
			*q = k;
		}
	for (size_t i = dm->order_first; i < p->order.n; i++) {
		uint32_t parent = p->order.v[i];
		for (uint32_t k = 0; k < dm->n_signals; k++)
			if (!(s[k].flags & CD_SIGF_NEVER) && s[k].mux_parent == (int32_t)parent) {
				if (PUSH(p, p->order, q))
					return -ENOMEM;
				*q = k;
			}
	}
	dm->n_order = (uint32_t)(p->order.n - dm->order_first);
	return 0;
}

static int layout(parser *p, cd_dbc *db)
{
	size_t nm = 0, ns = 0;
	for (size_t k = 0; k < p->msgs.n; k++)
		if (!p->msgs.v[k].drop)
			nm++, ns += p->msgs.v[k].n_sig;
	db->messages = calloc(nm ? nm : 1, sizeof *db->messages);
	db->signals = calloc(ns ? ns : 1, sizeof *db->signals);
	if (!db->messages || !db->signals)
		return oom(p);
	/* Messages sorted by (ext, id); their signals in file order. */
	size_t w = 0;
	for (size_t k = 0; k < p->msgs.n; k++) {
		const rmsg *m = &p->msgs.v[k];
		if (m->drop)
			continue;
		cd_dbc_message *dm = &db->messages[w++];
		dm->ext = (m->raw_id & 0x80000000u) != 0;
		dm->id = m->raw_id & 0x7FFFFFFFu;
		dm->fd = m->fd;
		dm->len = m->len;
		dm->line = m->line;
		dm->first_signal = (uint32_t)k; /* for now: its record */
		dm->long_name = (const char *)(uintptr_t)m->long_name;
		memcpy(dm->name, m->name, sizeof dm->name);
		memcpy(dm->sender, m->sender, sizeof dm->sender);
	}
	qsort(db->messages, nm, sizeof *db->messages, cmp_msg);
	uint32_t sw = 0;
	for (size_t k = 0; k < nm; k++) {
		cd_dbc_message *dm = &db->messages[k];
		const rmsg *m = &p->msgs.v[dm->first_signal];
		dm->first_signal = sw;
		dm->n_signals = m->n_sig;
		dm->mux_switch = -1;
		for (uint32_t j = 0; j < m->n_sig; j++) {
			const rsig *r = &p->sigs.v[m->first_sig + j];
			cd_dbc_signal *s = &db->signals[sw + j];
			*s = r->s;
			s->long_name = (const char *)(uintptr_t)r->long_name;
			s->unit = (const char *)(uintptr_t)r->unit;
			s->mux_first = r->mux_rn ? r->mux_r0 : 0;
			s->mux_n = r->mux_rn;
			if (r->mux_rn) {
				int64_t lo = INT64_MAX;
				for (uint32_t i = 0; i < r->mux_rn; i++)
					if (p->ranges.v[r->mux_r0 + i].lo <= p->ranges.v[r->mux_r0 + i].hi &&
					    p->ranges.v[r->mux_r0 + i].lo < lo)
						lo = p->ranges.v[r->mux_r0 + i].lo;
				s->mux_value = lo < 0 ? 0 : lo > (int64_t)UINT32_MAX ? UINT32_MAX : (uint32_t)lo;
			}
			if ((s->mux & CD_MUX_SWITCH) && !(s->flags & CD_SIGF_NEVER)) {
				dm->n_switches++;
				if (s->mux_parent < 0 && dm->mux_switch < 0)
					dm->mux_switch = (int32_t)j;
			}
		}
		if (dm->n_switches && build_order(p, dm, &db->signals[sw]))
			return -ENOMEM;
		sw += m->n_sig;
	}
	db->n_messages = (uint32_t)nm;
	db->n_signals = sw;
	/* Hand over the arrays; pool offsets become pointers. */
	db->strings = p->pool.v;
	p->pool.v = NULL;
	for (size_t k = 0; k < nm; k++)
		db->messages[k].long_name = db->strings + (uintptr_t)db->messages[k].long_name;
	for (uint32_t k = 0; k < sw; k++) {
		db->signals[k].long_name = db->strings + (uintptr_t)db->signals[k].long_name;
		db->signals[k].unit = db->strings + (uintptr_t)db->signals[k].unit;
	}
	db->labels = p->labels.v;
	db->n_labels = (uint32_t)p->labels.n;
	p->labels.v = NULL;
	for (uint32_t k = 0; k < db->n_labels; k++)
		db->labels[k].text = db->strings + (uintptr_t)db->labels[k].text;
	db->mux_ranges = p->ranges.v;
	db->n_mux_ranges = (uint32_t)p->ranges.n;
	p->ranges.v = NULL;
	db->mux_order = p->order.v;
	db->n_mux_order = (uint32_t)p->order.n;
	p->order.v = NULL;
	/* Warnings, by line. */
	uint32_t nw = 0;
	for (int k = 0; k < W_COUNT; k++)
		nw += p->warn[k].count > 0;
	if (nw) {
		db->warnings = calloc(nw, sizeof *db->warnings);
		if (!db->warnings)
			return oom(p);
		for (int k = 0; k < W_COUNT; k++)
			if (p->warn[k].count) {
				uint32_t i = db->n_warnings++;
				while (i > 0 && db->warnings[i - 1].line > p->warn[k].line)
					db->warnings[i] = db->warnings[i - 1], i--;
				db->warnings[i] = p->warn[k];
			}
	}
	return 0;
}

/* The database attributes cantools interprets: DBName a string, Baudrate a
 * finite number. */
static int check_bus_attrs(parser *p)
{
	const rattr *a = find_attr(p, "DBName", 0, 0, NULL);
	if (a && def_type(p, find_def(p, &p->t.v[a->tok_name], false)) != A_STRING)
		return perr(p, a->line, "BA_ \"DBName\": expected a STRING attribute, its definition makes it a number");
	a = find_attr(p, "Baudrate", 0, 0, NULL);
	double v;
	bool finite;
	if (a && (!decimal_text(p, &p->t.v[a->tok_value], &v, &finite) || !finite))
		return perr(p, a->line, "BA_ \"Baudrate\": expected a finite number, got '%s'",
		            got(p, &p->t.v[a->tok_value], (char[40]){0}));
	return 0;
}

static int finish(parser *p, cd_dbc *db)
{
	int rc;
	mark_superseded(p);
	if ((rc = check_attributes(p)) || (rc = check_bus_attrs(p)))
		return rc;
	for (size_t k = 0; k < p->msgs.n; k++)
		if (!p->msgs.v[k].drop && (rc = load_message(p, &p->msgs.v[k])))
			return rc;
	/* Every VAL_ and SIG_VALTYPE_ must have found its signal. */
	for (size_t k = 0; k < p->vals.n; k++) {
		const rval *v = &p->vals.v[k];
		if (!v->claimed && !v->superseded)
			return perr(p, v->line, "VAL_ for signal '%.*s' of message id %lld: no message has that signal",
			            (int)p->t.v[v->tok_sig].len, ttext(p, &p->t.v[v->tok_sig]), (long long)v->id);
	}
	for (size_t k = 0; k < p->vts.n; k++) {
		const rvt *v = &p->vts.v[k];
		if (!v->claimed && !v->superseded)
			return perr(p, v->line, "SIG_VALTYPE_ for signal '%.*s' of message id %lld: no message has that signal",
			            (int)p->t.v[v->tok_sig].len, ttext(p, &p->t.v[v->tok_sig]), (long long)v->id);
	}
	for (size_t k = 0; k < p->sgmvs.n; k++) {
		const rsgmv *g = &p->sgmvs.v[k];
		bool known = false;
		for (size_t j = 0; j < p->msgs.n && !known; j++)
			known = !p->msgs.v[j].drop && p->msgs.v[j].raw_id == g->id;
		if (!known)
			warn(p, W_SGMV_UNUSED, g->line, "SG_MUL_VAL_ for message id %lld: no such message", (long long)g->id);
	}
	if ((rc = check_unique(p)))
		return rc;
	return layout(p, db);
}

static void parser_free(parser *p)
{
	free(p->t.v);
	free(p->msgs.v);
	free(p->sigs.v);
	free(p->vals.v);
	free(p->pairs.v);
	free(p->vts.v);
	free(p->sgmvs.v);
	free(p->ranges.v);
	free(p->defs.v);
	free(p->defdefs.v);
	free(p->attrs.v);
	free(p->pool.v);
	free(p->labels.v);
	free(p->order.v);
}

int cd_dbc_parse_flags(cd_dbc *db, const char *text, size_t len, const char *source, unsigned flags,
                       char *err, size_t errsz)
{
	parser p;
	int rc = 0;
	memset(db, 0, sizeof *db);
	memset(&p, 0, sizeof p);
	p.s = text;
	p.n = len;
	p.src = source ? source : "<dbc>";
	p.err = err;
	p.errsz = errsz;
	p.flags = flags;
	p.utf8 = valid_utf8((const unsigned char *)text, len);
	if (errsz)
		err[0] = '\0';
	snprintf(db->source, sizeof db->source, "%s", p.src);
	if ((rc = tokenize(&p)))
		goto out;
	size_t statements = 0;
	while (!at_kind(&p, T_EOF)) {
		rc = parse_statement(&p);
		if (rc == -ENODATA) {
			if (!(flags & CD_DBC_LENIENT)) {
				rc = -EINVAL; /* the message says where */
				goto out;
			}
			warn(&p, W_TRUNCATED, p.stmt_line, "the %s statement is cut off by the end of the file: ignored",
			     kw_text[p.stmt_kw]);
			if (errsz)
				err[0] = '\0';
			rc = 0;
			break;
		}
		if (rc)
			goto out;
		statements++;
	}
	if (!statements) {
		rc = perr(&p, cur(&p)->line, "expected a DBC statement (VERSION, BO_, ...), got end of file");
		goto out;
	}
	rc = finish(&p, db);
out:
	parser_free(&p);
	if (rc) {
		cd_dbc_free(db);
		if (rc != -ENOMEM)
			rc = -EINVAL;
	}
	return rc;
}

int cd_dbc_parse(cd_dbc *db, const char *text, size_t len, const char *source, char *err, size_t errsz)
{
	return cd_dbc_parse_flags(db, text, len, source, 0, err, errsz);
}

int cd_dbc_load_flags(cd_dbc *db, const char *path, unsigned flags, char *err, size_t errsz)
{
	memset(db, 0, sizeof *db);
	if (errsz)
		err[0] = '\0';
	FILE *fp = cd_open_regular(path, CD_CAP_DBC, "the DBC", err, errsz);
	if (!fp)
		return -errno;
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
	rc = cd_dbc_parse_flags(db, buf, n, path, flags, err, errsz);
out:
	free(buf);
	fclose(fp);
	return rc;
}

int cd_dbc_load(cd_dbc *db, const char *path, char *err, size_t errsz)
{
	return cd_dbc_load_flags(db, path, 0, err, errsz);
}

/* What a merged database owns besides its arrays: the parts' pools. */
typedef struct merged_parts {
	unsigned n;
	char    *pool[CD_DBC_MAX_FILES];
	char     source[CD_DBC_MAX_FILES][256];
} merged_parts;

void cd_dbc_free(cd_dbc *db)
{
	if (!db)
		return;
	if (db->merged) {
		merged_parts *mp = db->merged;
		for (unsigned k = 0; k < mp->n; k++)
			free(mp->pool[k]);
		free(mp);
	}
	free(db->messages);
	free(db->signals);
	free(db->mux_ranges);
	free(db->mux_order);
	free(db->labels);
	free(db->warnings);
	free(db->strings);
	char source[sizeof db->source];
	memcpy(source, db->source, sizeof source);
	memset(db, 0, sizeof *db);
	memcpy(db->source, source, sizeof source);
}

/* --------------------------------------------------------------- lookups */

const cd_dbc_message *cd_dbc_find(const cd_dbc *db, uint32_t id, bool ext)
{
	size_t lo = 0, hi = db->n_messages;
	while (lo < hi) {
		size_t mid = (lo + hi) / 2;
		const cd_dbc_message *m = &db->messages[mid];
		if (m->ext == ext && m->id == id)
			return m;
		bool less = m->ext != ext ? !m->ext : m->id < id;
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
		if (strcmp(db->messages[k].long_name, name) == 0)
			return &db->messages[k];
	for (uint32_t k = 0; k < db->n_messages; k++)
		if (strcmp(db->messages[k].name, name) == 0)
			return &db->messages[k];
	return NULL;
}

const cd_dbc_signal *cd_dbc_find_signal(const cd_dbc *db, const cd_dbc_message *m, const char *name)
{
	const cd_dbc_signal *s = cd_dbc_signals(db, m);
	for (uint32_t k = 0; k < m->n_signals; k++)
		if (strcmp(s[k].long_name, name) == 0)
			return &s[k];
	for (uint32_t k = 0; k < m->n_signals; k++)
		if (strcmp(s[k].name, name) == 0)
			return &s[k];
	return NULL;
}

/* ----------------------------------------------------------------- merge */

static int msg_cmp(const void *a, const void *b)
{
	const cd_dbc_message *x = a, *y = b;
	if (x->ext != y->ext)
		return x->ext ? 1 : -1;
	return x->id < y->id ? -1 : x->id > y->id;
}

int cd_dbc_load_files(cd_dbc *db, const char *const *paths, unsigned n, char *err, size_t errsz)
{
	memset(db, 0, sizeof *db);
	if (n == 1)
		return cd_dbc_load(db, paths[0], err, errsz);
	if (n == 0 || n > CD_DBC_MAX_FILES) {
		if (errsz)
			snprintf(err, errsz, "expected 1..%d DBC files, got %u", CD_DBC_MAX_FILES, n);
		return -EINVAL;
	}
	cd_dbc part[CD_DBC_MAX_FILES];
	memset(part, 0, sizeof part);
	int rc = 0;
	for (unsigned k = 0; k < n; k++)
		if ((rc = cd_dbc_load(&part[k], paths[k], err, errsz)))
			goto out;
	merged_parts *mp = calloc(1, sizeof *mp);
	size_t nm = 0, ns = 0, nr = 0, no = 0, nl = 0, nw = 0;
	for (unsigned k = 0; k < n; k++) {
		nm += part[k].n_messages, ns += part[k].n_signals, nr += part[k].n_mux_ranges;
		no += part[k].n_mux_order, nl += part[k].n_labels, nw += part[k].n_warnings;
	}
	db->messages = calloc(nm ? nm : 1, sizeof *db->messages);
	db->signals = calloc(ns ? ns : 1, sizeof *db->signals);
	db->mux_ranges = calloc(nr ? nr : 1, sizeof *db->mux_ranges);
	db->mux_order = calloc(no ? no : 1, sizeof *db->mux_order);
	db->labels = calloc(nl ? nl : 1, sizeof *db->labels);
	db->warnings = calloc(nw ? nw : 1, sizeof *db->warnings);
	if (!mp || !db->messages || !db->signals || !db->mux_ranges || !db->mux_order || !db->labels ||
	    !db->warnings) {
		free(mp);
		cd_dbc_free(db);
		rc = -ENOMEM;
		goto out;
	}
	db->merged = mp;
	size_t o = 0;
	for (unsigned k = 0; k < n; k++) {
		cd_dbc *p = &part[k];
		snprintf(mp->source[k], sizeof mp->source[k], "%s", p->source);
		o += (size_t)snprintf(db->source + (o < sizeof db->source ? o : sizeof db->source - 1),
		                      o < sizeof db->source ? sizeof db->source - o : 1, "%s%s", k ? ", " : "",
		                      p->source);
		/* Its strings stay where they are: the pointers into them hold. */
		mp->pool[mp->n++] = p->strings;
		p->strings = NULL;
		for (uint32_t i = 0; i < p->n_messages; i++) {
			cd_dbc_message *m = &db->messages[db->n_messages++];
			*m = p->messages[i];
			m->first_signal += db->n_signals;
			m->order_first += db->n_mux_order;
			m->source = mp->source[k];
		}
		for (uint32_t i = 0; i < p->n_signals; i++) {
			cd_dbc_signal *g = &db->signals[db->n_signals + i];
			*g = p->signals[i];
			g->mux_first += db->n_mux_ranges;
			g->first_label += db->n_labels;
		}
		db->n_signals += p->n_signals;
		memcpy(db->mux_ranges + db->n_mux_ranges, p->mux_ranges, p->n_mux_ranges * sizeof *p->mux_ranges);
		db->n_mux_ranges += p->n_mux_ranges;
		memcpy(db->mux_order + db->n_mux_order, p->mux_order, p->n_mux_order * sizeof *p->mux_order);
		db->n_mux_order += p->n_mux_order;
		memcpy(db->labels + db->n_labels, p->labels, p->n_labels * sizeof *p->labels);
		db->n_labels += p->n_labels;
		for (uint32_t i = 0; i < p->n_warnings; i++) {
			db->warnings[db->n_warnings] = p->warnings[i];
			db->warnings[db->n_warnings++].source = mp->source[k];
		}
	}
	/* One identifier, one name, across the files. */
	for (uint32_t a = 0; a < db->n_messages; a++)
		for (uint32_t b = a + 1; b < db->n_messages; b++) {
			const cd_dbc_message *x = &db->messages[a], *y = &db->messages[b];
			bool same_id = x->id == y->id && x->ext == y->ext;
			if (same_id || !strcmp(x->name, y->name)) {
				if (errsz)
					snprintf(err, errsz, "%s:%u: message '%s' (id 0x%X): already in %s:%u as '%s' (%s)",
					         y->source, y->line, y->name, y->id, x->source, x->line, x->name,
					         same_id ? "the same identifier" : "the same name");
				cd_dbc_free(db);
				rc = -EINVAL;
				goto out;
			}
		}
	qsort(db->messages, db->n_messages, sizeof *db->messages, msg_cmp);
out:
	for (unsigned k = 0; k < n; k++)
		cd_dbc_free(&part[k]);
	return rc;
}
