/* contactd drivers: DBC database reader and signal codec.
 *
 * Subset read: VERSION, NS_, BS_, BU_, BO_ (standard and extended ids; bit 31
 * of the DBC id marks extended), SG_ (Intel `1` and Motorola `0` byte order,
 * `+` unsigned / `-` signed, (factor,offset), [min|max], "unit", receivers,
 * simple multiplexing: one `M` switch and `mN` signals per message),
 * SIG_VALTYPE_ (1 = IEEE float, 2 = IEEE double), BA_DEF_ / BA_DEF_DEF_ / BA_
 * for the "VFrameFormat" message attribute (an enum value whose name ends in
 * "_FD" marks a CAN FD message; so does a length above 8).  Every other
 * statement (CM_, VAL_, VAL_TABLE_, BO_TX_BU_, SIG_GROUP_, EV_, other
 * attributes, ...) is skipped, including multi-line quoted strings.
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

#define CD_NAME_MAX 64 /* message/signal/node names, including NUL */
#define CD_UNIT_MAX 24

typedef enum { CD_ORDER_MOTOROLA = 0, CD_ORDER_INTEL = 1 } cd_byte_order;
typedef enum { CD_VAL_INT = 0, CD_VAL_FLOAT32 = 1, CD_VAL_FLOAT64 = 2 } cd_val_type;
typedef enum { CD_MUX_NONE = 0, CD_MUX_SWITCH = 1, CD_MUX_MUXED = 2 } cd_mux_kind;

typedef struct cd_dbc_signal {
	char     name[CD_NAME_MAX];
	char     unit[CD_UNIT_MAX];  /* truncated to CD_UNIT_MAX-1 bytes if longer */
	uint16_t start;        /* DBC start bit (Intel: LSB; Motorola: MSB, sawtooth numbering) */
	uint8_t  length;       /* 1..64 bits (32 for float, 64 for double) */
	uint8_t  order;        /* cd_byte_order */
	bool     is_signed;
	uint8_t  val_type;     /* cd_val_type */
	uint8_t  mux;          /* cd_mux_kind */
	uint32_t mux_value;    /* for CD_MUX_MUXED: switch value selecting it */
	double   factor, offset;
	double   min, max;     /* physical range; min == max == 0 means unchecked */
	uint16_t lin_first;    /* internal: first bit in the codec's linear numbering */
	uint32_t line;         /* line of the SG_ statement */
} cd_dbc_signal;

typedef struct cd_dbc_message {
	char     name[CD_NAME_MAX];
	char     sender[CD_NAME_MAX];
	uint32_t id;           /* bare id */
	bool     ext;          /* 29-bit id */
	bool     fd;           /* CAN FD frame */
	uint8_t  len;          /* payload bytes from BO_ (0..64) */
	uint32_t first_signal; /* index into cd_dbc.signals */
	uint32_t n_signals;
	int32_t  mux_switch;   /* index (relative to first_signal) of the M signal, -1 none */
	uint32_t line;
} cd_dbc_message;

typedef struct cd_dbc {
	cd_dbc_message *messages;  /* sorted by (ext, id) for lookup */
	uint32_t        n_messages;
	cd_dbc_signal  *signals;   /* grouped per message, in file order */
	uint32_t        n_signals;
	char            source[256]; /* file name used in messages */
} cd_dbc;

/* Reads and parses a DBC file.  On success returns 0 and *db owns its
 * memory (release with cd_dbc_free).  On failure returns a negative errno
 * (-ENOENT etc. for I/O, -EINVAL for syntax or semantics, -ENOMEM) and
 * writes "FILE:LINE: <what was expected>, got '<text>'" into err (errsz,
 * always NUL-terminated when errsz > 0); *db is left empty.  Semantic errors
 * reported: duplicate message id or name, duplicate signal name within a
 * message, signal bits outside the message length, signal length 0 or > 64,
 * message length > 64 or (for CAN FD) not a valid FD length, standard id
 * above 0x7FF, factor 0 or non-finite numbers, minimum above maximum, more
 * than one multiplexer switch, muxed signal without a switch, extended
 * multiplexing (mNM), float/double signal of the wrong length, SIG_VALTYPE_
 * or VFrameFormat for an unknown message/signal.  A message is CAN FD when
 * its length is above 8 or its VFrameFormat value names a *_FD format. */
int cd_dbc_load(cd_dbc *db, const char *path, char *err, size_t errsz);

/* As cd_dbc_load, from memory: `text` (len bytes, need not be NUL-
 * terminated); `source` names it in error messages. */
int cd_dbc_parse(cd_dbc *db, const char *text, size_t len, const char *source,
                 char *err, size_t errsz);

/* Releases what load/parse allocated; *db becomes empty.  Safe on an empty or
 * zeroed cd_dbc. */
void cd_dbc_free(cd_dbc *db);

/* Message with this id and id kind, or NULL.  Binary search; RT-safe. */
const cd_dbc_message *cd_dbc_find(const cd_dbc *db, uint32_t id, bool ext);

/* Message by name, or NULL.  Linear; for set-up only. */
const cd_dbc_message *cd_dbc_find_message(const cd_dbc *db, const char *name);

/* Signal of message m by name, or NULL.  Linear; for set-up only. */
const cd_dbc_signal *cd_dbc_find_signal(const cd_dbc *db, const cd_dbc_message *m,
                                        const char *name);

/* Signals of message m: db->signals + m->first_signal, m->n_signals of them. */
static inline const cd_dbc_signal *cd_dbc_signals(const cd_dbc *db, const cd_dbc_message *m)
{
	return db->signals + m->first_signal;
}

/* Raw bits of signal s from data (len bytes), sign-extended when signed
 * (returned as the two's-complement bit pattern in a uint64).  Returns 0,
 * or -EMSGSIZE when the signal's bits reach beyond len.  RT-safe. */
int cd_signal_raw(const cd_dbc_signal *s, const uint8_t *data, uint8_t len, uint64_t *raw);

/* Physical value of signal s: raw * factor + offset (floats: the IEEE value
 * * factor + offset).  Returns 0, -EMSGSIZE as cd_signal_raw, or -ERANGE when
 * the value lies outside [min, max] (the value is still stored; range
 * checks use a relative tolerance of 1e-9 of the span for rounding in the
 * DBC's decimal text).  RT-safe. */
int cd_signal_decode(const cd_dbc_signal *s, const uint8_t *data, uint8_t len, double *value);

/* Writes the physical value into the signal's bits of data (len bytes),
 * leaving other bits untouched.  The raw value is round((v - offset) /
 * factor).  Returns 0; -ERANGE (nothing written) when v is not finite or the
 * raw value does not fit the signal's bits (range [min,max] is NOT enforced
 * here, so that tests can produce out-of-range frames); -EMSGSIZE when the
 * signal's bits reach beyond len.  RT-safe. */
int cd_signal_encode(const cd_dbc_signal *s, double value, uint8_t *data, uint8_t len);

/* Decode flags per signal (cd_dbc_decode's `state` array). */
enum {
	CD_SIG_PRESENT   = 1u << 0, /* decoded (non-muxed, or mux value matched) */
	CD_SIG_OUT_RANGE = 1u << 1, /* value outside [min, max] */
};

/* Decodes all signals of message m from frame f into values[k] / state[k]
 * (k = 0..m->n_signals-1; arrays sized by the caller).  Muxed signals whose
 * switch value does not match get state 0 and values[k] untouched.  Returns
 * the number of signals decoded (>= 0), or
 *   -EMSGSIZE  f->len differs from the DBC length (wrong DLC / truncated),
 *   -EPROTO    FD-ness of the frame differs from the DBC (FD frame for a
 *              classic message or vice versa), or the frame is RTR/error.
 * Out-of-range values are decoded, flagged and counted in *n_out_range
 * (may be NULL).  RT-safe. */
int cd_dbc_decode(const cd_dbc_message *m, const cd_dbc *db, const cd_frame *f,
                  double *values, uint8_t *state, uint32_t *n_out_range);

/* Builds a frame for message m from physical values (values[k] for signal k;
 * muxed signals are written only when their mux_value equals the value given
 * for the switch).  Unwritten bits are 0.  Sets id, flags (EFF, FD, BRS when
 * brs), len.  Returns 0, or -ERANGE naming nothing (use cd_signal_encode per
 * signal to find which).  RT-safe. */
int cd_dbc_encode(const cd_dbc_message *m, const cd_dbc *db, const double *values,
                  bool brs, cd_frame *f);

#ifdef __cplusplus
}
#endif
#endif
