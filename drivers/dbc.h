/* contactd drivers: DBC database reader and signal codec.
 *
 * The reader accepts the DBC grammar as cantools reads it (tokens separated by
 * any white space, newlines included; `//` comments to the end of the line;
 * strings with \" escapes; keywords reserved) and builds the database the way
 * cantools builds it, so that a database either tool reads decodes the same
 * in both.  docs/dbc.md lists what is read and the few deliberate differences.
 *
 * Read and used:
 *   BO_        messages: standard and extended ids (bit 31 of the DBC id marks
 *              extended), length 0..64, transmitter;
 *   SG_        signals: Intel `1` / Motorola `0` byte order, `+` unsigned / `-`
 *              signed, (factor,offset), [min|max], "unit"; multiplexing with
 *              `M` (switch), `mN` (selected by value N of the message's one
 *              switch) and `mNM` (a switch that is itself selected);
 *   SG_MUL_VAL_ extended multiplexing: which switch selects a signal, for which
 *              values and value ranges (several switches, cascades);
 *   SIG_VALTYPE_ 1 or 2: IEEE float; the signal's length picks half (16),
 *              single (32) or double (64) precision;
 *   VAL_       value labels of a signal (cd_signal_label);
 *   BA_DEF_ / BA_DEF_DEF_ / BA_  attributes, checked as cantools checks them
 *              (every BA_ needs a BA_DEF_; numeric values must be numbers);
 *              used: VFrameFormat (ENUM or INT; a value named *CAN_FD marks a
 *              CAN FD message), SystemMessageLongSymbol and
 *              SystemSignalLongSymbol (long names, see below);
 *   VECTOR__INDEPENDENT_SIG_MSG  the editors' pseudo-message for signals not
 *              in any message: read, then dropped.
 * Read for syntax only, ignored on purpose (none changes decoding): VERSION,
 *   NS_, BS_, BU_ (nodes), CM_ (comments), VAL_TABLE_ (named tables, not tied
 *   to signals), BO_TX_BU_ (more transmitters), SIG_GROUP_, EV_ and
 *   ENVVAR_DATA_ (environment variables), BA_DEF_REL_ / BA_DEF_DEF_REL_ /
 *   BA_REL_ (relation attributes), every other attribute (GenMsgCycleTime,
 *   GenSigStartValue, SystemNodeLongSymbol, ...), receivers.
 * Refused, as cantools refuses them: SGTYPE_, SIG_TYPE_REF_, BA_SGTYPE_,
 *   BA_DEF_SGTYPE_, SGTYPE_VAL_, SIGTYPE_VALTYPE_, CAT_, CAT_DEF_, FILTER,
 *   EV_DATA_, NS_DESC_ and BU_*_REL_ statements.
 * Constructs read as cantools reads them that change decoding are reported in
 *   db->warnings, one entry per kind and file: a signal selected by something
 *   that is not a switch (never decoded), an `mN` signal in a message without
 *   a switch (always decoded), minimum above maximum (range not checked),
 *   factor 0, SIG_VALTYPE_ other than 0/1/2 (read as integer), a length no CAN
 *   frame has (never received), SG_MUL_VAL_ entries that select nothing, and
 *   in lenient mode (CD_DBC_LENIENT) what strict mode refuses.
 *
 * Strict (default) and lenient mode follow cantools' strict=True and
 * strict=False: strict refuses a signal whose bits lie outside its message
 * and signals that overlap where both can be present in one frame (signals
 * under different values of one switch may share bits); lenient accepts them,
 * never decodes a signal outside its message and decodes overlapping signals
 * each on its own.  Lenient mode also ignores a statement cut off by the end
 * of the file (as cantools does), which strict mode refuses.
 *
 * Names: `name` is the DBC symbol (the name on the BO_/SG_ line, at most
 * CD_DBC_NAME_MAX-1 characters), the one every other DBC statement refers to.
 * `long_name` is the SystemMessageLongSymbol / SystemSignalLongSymbol
 * attribute when there is one (editors shorten names over 32 characters on
 * the BO_/SG_ line and keep the full one there), else the symbol; cantools,
 * the editors and `contactd-dbc decode` show it.  cd_dbc_find_message and
 * cd_dbc_find_signal (and so the daemon's `devices:` references) accept
 * either: a long name first, then a symbol.
 *
 * Text: strings (units, labels, long names) are read as UTF-8 when the whole
 * file is valid UTF-8, else as Windows-1252 (the editors' encoding), and kept
 * as UTF-8.
 *
 * Memory: cd_dbc_load/cd_dbc_parse allocate (load time only); nothing else
 * does.  A loaded cd_dbc is immutable and may be shared read-only by threads.
 */
#ifndef CONTACTD_DRIVERS_DBC_H
#define CONTACTD_DRIVERS_DBC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "drivers/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CD_DBC_NAME_MAX 64      /* message/signal/node symbols, including NUL */
#define CD_MUX_MAX_SWITCHES 64  /* multiplexer switches per message */

/* Load flags (cd_dbc_load_flags, cd_dbc_parse_flags). */
#define CD_DBC_LENIENT 1u       /* cantools' strict=False, see above */

typedef enum { CD_ORDER_MOTOROLA = 0, CD_ORDER_INTEL = 1 } cd_byte_order;
typedef enum {
	CD_VAL_INT = 0,
	CD_VAL_FLOAT32 = 1,
	CD_VAL_FLOAT64 = 2,
	CD_VAL_FLOAT16 = 3, /* IEEE half precision */
} cd_val_type;
/* Multiplexing role, bit flags: 3 is a switch that another switch selects. */
typedef enum {
	CD_MUX_NONE = 0,
	CD_MUX_SWITCH = 1,       /* selects other signals by its raw value */
	CD_MUX_MUXED = 2,        /* present only for some values of mux_parent */
	CD_MUX_MUXED_SWITCH = 3,
} cd_mux_kind;

/* cd_dbc_signal.flags */
enum {
	CD_SIGF_NEVER    = 1u << 0, /* never decoded (see the warnings for why) */
	CD_SIGF_NO_RANGE = 1u << 1, /* [min, max] not checked: 0|0 or min > max */
	CD_SIGF_IDENTITY = 1u << 2, /* factor 1, offset 0: the raw value itself */
};

/* Values of a switch that select a signal: lo..hi inclusive. */
typedef struct cd_mux_range {
	int64_t lo, hi;
} cd_mux_range;

/* One value label (VAL_): `raw` as cd_signal_raw returns it (two's
 * complement for negative values of signed signals). */
typedef struct cd_dbc_label {
	uint64_t    raw;
	const char *text;
} cd_dbc_label;

typedef struct cd_dbc_signal {
	/* What the codec reads, first. */
	uint16_t lin_first;    /* first bit in the codec's linear numbering */
	uint16_t start;        /* DBC start bit (Intel: LSB; Motorola: MSB, sawtooth numbering) */
	uint8_t  length;       /* 1..64 bits (16/32/64 for floats) */
	uint8_t  order;        /* cd_byte_order */
	bool     is_signed;
	uint8_t  val_type;     /* cd_val_type */
	uint8_t  mux;          /* cd_mux_kind */
	uint8_t  flags;        /* CD_SIGF_* */
	uint8_t  mux_slot;     /* switches: index into the decoder's switch table */
	int32_t  mux_parent;   /* switch selecting it, index within its message; -1 none */
	uint32_t mux_first;    /* its selecting values: db->mux_ranges[mux_first.. */
	uint32_t mux_n;        /*   ..mux_first + mux_n - 1] (0 when not muxed) */
	double   factor, offset;
	double   min, max;     /* physical range (see CD_SIGF_NO_RANGE) */
	/* Description. */
	uint32_t    mux_value;   /* muxed: lowest selecting value (clamped to 32 bits) */
	uint32_t    first_label; /* its labels: db->labels[first_label.., sorted by raw */
	uint32_t    n_labels;
	uint32_t    line;        /* line of the SG_ statement */
	const char *long_name;   /* never NULL */
	const char *unit;        /* never NULL, "" when none */
	char        name[CD_DBC_NAME_MAX];
} cd_dbc_signal;

typedef struct cd_dbc_message {
	uint32_t id;           /* bare id */
	bool     ext;          /* 29-bit id */
	bool     fd;           /* CAN FD frame */
	uint8_t  len;          /* payload bytes from BO_ (0..64) */
	uint32_t first_signal; /* index into cd_dbc.signals */
	uint32_t n_signals;
	int32_t  mux_switch;   /* first top-level switch (relative to first_signal), -1 none */
	uint32_t n_switches;   /* switches that select something */
	uint32_t order_first;  /* n_switches > 0: decode order, db->mux_order[order_first.. */
	uint32_t n_order;      /*   ..+n_order-1] (signals that can be decoded, parents first) */
	uint32_t line;
	const char *long_name; /* never NULL */
	const char *source;    /* merged files: the one it was read from (NULL: db->source);
	                          cd_dbc_msg_source says which */
	char     name[CD_DBC_NAME_MAX];
	char     sender[CD_DBC_NAME_MAX];
} cd_dbc_message;

/* Something read as cantools reads it that changes decoding; one per kind. */
typedef struct cd_dbc_warning {
	const char *source;  /* merged files: the file (NULL: db->source) */
	uint32_t line;       /* first occurrence */
	uint32_t count;      /* occurrences in the file */
	char     text[200];
} cd_dbc_warning;

typedef struct cd_dbc {
	cd_dbc_message *messages;  /* sorted by (ext, id) for lookup */
	uint32_t        n_messages;
	cd_dbc_signal  *signals;   /* grouped per message, in file order */
	uint32_t        n_signals;
	cd_mux_range   *mux_ranges;
	uint32_t        n_mux_ranges;
	uint32_t       *mux_order;
	uint32_t        n_mux_order;
	cd_dbc_label   *labels;
	uint32_t        n_labels;
	cd_dbc_warning *warnings;
	uint32_t        n_warnings;
	char           *strings;   /* pool behind every const char * above */
	void           *merged;    /* cd_dbc_merge: the parts' pools and names it owns */
	char            source[256]; /* file name used in messages (merged: the names, comma-separated) */
} cd_dbc;

/* Reads and parses a DBC file in strict mode.  On success returns 0 and *db
 * owns its memory (release with cd_dbc_free).  On failure returns a negative
 * errno (-ENOENT etc. for I/O, -EINVAL for syntax or semantics, -ENOMEM) and
 * writes "FILE:LINE: <what was expected>, got '<text>'" (or "FILE:LINE:
 * <statement>: <what is wrong>") into err (errsz, always NUL-terminated when
 * errsz > 0); *db is left empty.  Refused, besides syntax errors: standard id
 * above 0x7FF, extended id above 29 bits, a BA_ whose attribute has no
 * BA_DEF_ or a value not of its type, VFrameFormat values outside its
 * definition (or an INT definition without default), VAL_ or SIG_VALTYPE_ for
 * a signal no message has, multiplexer indicators other than M, mN, mNM (and
 * in a message with one switch anything but mN), signal length 0; in strict
 * mode signals outside their message and overlapping signals; and, where
 * cantools reads on but contactd cannot decode or decode unambiguously:
 * message length above 64, signal length above 64, byte order other than 0/1,
 * float signals of other lengths than 16/32/64 (strict mode), a float switch,
 * a signal selected by two switches, more than CD_MUX_MAX_SWITCHES switches,
 * duplicate message ids or names or signal names in one message, non-finite
 * numbers, symbols longer than CD_DBC_NAME_MAX-1 characters. */
int cd_dbc_load(cd_dbc *db, const char *path, char *err, size_t errsz);

/* As cd_dbc_load with flags (CD_DBC_LENIENT). */
int cd_dbc_load_flags(cd_dbc *db, const char *path, unsigned flags, char *err, size_t errsz);

/* As cd_dbc_load, from memory: `text` (len bytes, need not be NUL-
 * terminated); `source` names it in error messages. */
int cd_dbc_parse(cd_dbc *db, const char *text, size_t len, const char *source,
                 char *err, size_t errsz);

/* As cd_dbc_parse with flags (CD_DBC_LENIENT). */
int cd_dbc_parse_flags(cd_dbc *db, const char *text, size_t len, const char *source,
                       unsigned flags, char *err, size_t errsz);

/* Several DBC files as one (a configuration's `dbc:` list: a robot of
 * devices from several vendors, each with its DBC unmodified): each is
 * loaded (strict, errors with its own file and line), then their messages
 * are merged; a message identifier or name in two files is refused
 * ("B:LINE: message 'X' (id 0x..): already in A:LINE as 'Y'").  One file
 * is cd_dbc_load.  Returns as cd_dbc_load. */
#define CD_DBC_MAX_FILES 8
int cd_dbc_load_files(cd_dbc *db, const char *const *paths, unsigned n, char *err, size_t errsz);

/* The file message m was read from (its lines are that file's). */
static inline const char *cd_dbc_msg_source(const cd_dbc *db, const cd_dbc_message *m)
{
	return m->source ? m->source : db->source;
}

/* Releases what load/parse allocated; *db becomes empty.  Safe on an empty or
 * zeroed cd_dbc. */
void cd_dbc_free(cd_dbc *db);

/* Message with this id and id kind, or NULL.  Binary search; RT-safe. */
const cd_dbc_message *cd_dbc_find(const cd_dbc *db, uint32_t id, bool ext);

/* Message by long name, else by symbol, or NULL.  Linear; for set-up only. */
const cd_dbc_message *cd_dbc_find_message(const cd_dbc *db, const char *name);

/* Signal of message m by long name, else by symbol, or NULL.  Linear; for
 * set-up only. */
const cd_dbc_signal *cd_dbc_find_signal(const cd_dbc *db, const cd_dbc_message *m,
                                        const char *name);

/* Signals of message m: db->signals + m->first_signal, m->n_signals of them. */
static inline const cd_dbc_signal *cd_dbc_signals(const cd_dbc *db, const cd_dbc_message *m)
{
	return db->signals + m->first_signal;
}

/* Label of signal s for raw value raw (as cd_signal_raw returns it; for float
 * signals the value truncated to an integer, as cantools does), or NULL.
 * Binary search; allocates nothing. */
const char *cd_signal_label(const cd_dbc *db, const cd_dbc_signal *s, uint64_t raw);

/* Raw bits of signal s from data (len bytes), sign-extended when signed
 * (returned as the two's-complement bit pattern in a uint64).  Returns 0,
 * or -EMSGSIZE when the signal's bits reach beyond len.  RT-safe. */
int cd_signal_raw(const cd_dbc_signal *s, const uint8_t *data, uint8_t len, uint64_t *raw);

/* Physical value of raw value raw: raw * factor + offset (floats: the IEEE
 * value * factor + offset; factor 1 and offset 0 give the raw value itself,
 * so -0.0 and NaN payloads survive).  RT-safe. */
double cd_signal_phys(const cd_dbc_signal *s, uint64_t raw);

/* Physical value of signal s: cd_signal_phys of its raw bits.  Returns 0,
 * -EMSGSIZE as cd_signal_raw, or -ERANGE when the value lies outside [min,
 * max] (the value is still stored; range checks use a relative tolerance of
 * 1e-9 of the span for rounding in the DBC's decimal text).  RT-safe. */
int cd_signal_decode(const cd_dbc_signal *s, const uint8_t *data, uint8_t len, double *value);

/* cd_signal_format results */
enum { CD_FMT_NUMBER = 0, CD_FMT_NONFINITE = 1 };

/* Writes the physical value of raw value raw as text into buf (n bytes):
 * exactly, as a decimal integer, when the signal is an integer one with
 * integer factor and offset (64-bit raw values included); else the shortest
 * decimal that reads back as the same double, "-0.0" for negative zero.
 * Returns CD_FMT_NUMBER, or CD_FMT_NONFINITE with "NaN", "Infinity" or
 * "-Infinity", or -ENOBUFS when n is too small (48 bytes always suffice).
 * Allocates nothing. */
int cd_signal_format(const cd_dbc_signal *s, uint64_t raw, char *buf, size_t n);

/* Writes the physical value into the signal's bits of data (len bytes),
 * leaving other bits untouched.  The raw value is round((v - offset) /
 * factor).  Returns 0; -ERANGE (nothing written) when v is not finite, the
 * factor is 0 or the raw value does not fit the signal's bits (range
 * [min,max] is NOT enforced here, so that tests can produce out-of-range
 * frames); -EMSGSIZE when the signal's bits reach beyond len.  RT-safe. */
int cd_signal_encode(const cd_dbc_signal *s, double value, uint8_t *data, uint8_t len);

/* Decode flags per signal (cd_dbc_decode's `state` array). */
enum {
	CD_SIG_PRESENT   = 1u << 0, /* decoded (not muxed, or selected by its switch) */
	CD_SIG_OUT_RANGE = 1u << 1, /* value outside [min, max] */
};

/* Decodes all signals of message m from frame f into values[k] / state[k]
 * (k = 0..m->n_signals-1; arrays sized by the caller).  A muxed signal is
 * decoded when its switch was decoded and the switch's raw value is one of
 * the signal's values (cascades follow); other signals, and CD_SIGF_NEVER
 * ones, get state 0 and values[k] untouched.  Returns the number of signals
 * decoded (>= 0), or
 *   -EMSGSIZE  f->len differs from the DBC length (wrong DLC / truncated),
 *   -EPROTO    FD-ness of the frame differs from the DBC (FD frame for a
 *              classic message or vice versa), or the frame is RTR/error.
 * Out-of-range values are decoded, flagged and counted in *n_out_range
 * (may be NULL).  RT-safe: no allocation, no locks, bounded time. */
int cd_dbc_decode(const cd_dbc_message *m, const cd_dbc *db, const cd_frame *f,
                  double *values, uint8_t *state, uint32_t *n_out_range);

/* Builds a frame for message m from physical values (values[k] for signal k;
 * a muxed signal is written only when its switch was written and the raw
 * value given for the switch selects it).  Unwritten bits are 0.  Sets id,
 * flags (EFF, FD, BRS when brs), len.  Returns 0, or -ERANGE naming nothing
 * (use cd_signal_encode per signal to find which).  RT-safe. */
int cd_dbc_encode(const cd_dbc_message *m, const cd_dbc *db, const double *values,
                  bool brs, cd_frame *f);

#ifdef __cplusplus
}
#endif
#endif
