/* contactd drivers: candump log lines (can-utils `candump -l` format).
 *
 *   (1699999999.123456) vcan0 123#DEADBEEF          classic, 11-bit id
 *   (1699999999.123456) vcan0 1ABCDEF0#0011         classic, 29-bit id (8 hex digits)
 *   (1699999999.123456) vcan0 123#R                 remote request, len 0
 *   (1699999999.123456) vcan0 123#R5                remote request, len 5
 *   (1699999999.123456) vcan0 123##3001122...       CAN FD; the digit after ## is
 *                                                  the flags nibble (1 = BRS, 2 = ESI,
 *                                                  4 = FDF, accepted and ignored)
 *   (1699999999.123456) vcan0 20000080#0000...      error frame (CAN_ERR_FLAG in id)
 *
 * An identifier is extended when written with 8 hex digits (or when its value
 * exceeds 0x7FF), standard when written with 3 or fewer.  A trailing direction
 * token (" R" / " T", newer can-utils) and trailing white space are accepted.
 * Parsing and formatting allocate nothing and are safe in any thread.
 */
#ifndef CONTACTD_DRIVERS_CANDUMP_H
#define CONTACTD_DRIVERS_CANDUMP_H

#include <stddef.h>
#include "drivers/can_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CD_IFNAME_MAX 16 /* IFNAMSIZ, including the terminating NUL */

typedef struct cd_candump_rec {
	cd_frame frame;               /* t_ns from the "(sec.usec)" stamp; bus = 0 */
	char     iface[CD_IFNAME_MAX]; /* interface name as logged */
} cd_candump_rec;

/* Parses one log line (with or without its trailing newline; `len` bytes of
 * `line`, which need not be NUL-terminated).  On success fills *rec and
 * returns 0.  A blank line or a line starting with '#' returns 1 and leaves
 * *rec unspecified (caller skips it).  On error returns -EINVAL and writes
 * into err (errsz bytes, always NUL-terminated when errsz > 0) a message of
 * the form "column N: expected <what>, got '<char>'"; the caller prefixes
 * "FILE:LINE: ".  Never reads past line[len-1]. */
int cd_candump_parse(const char *line, size_t len, cd_candump_rec *rec,
                     char *err, size_t errsz);

/* Formats one frame as a log line "(sec.usec) iface id#data" with a trailing
 * '\n' and NUL.  Extended ids are written with 8 digits, standard with 3;
 * FD frames as "id##F<data>" (F = BRS|ESI nibble); error frames with the
 * CAN_ERR_FLAG bit (0x20000000) in an 8-digit id.  Returns the number of
 * characters written excluding the NUL, or -ENOSPC if buf is too small (a
 * 64-byte FD frame needs at most 180 bytes), or -EINVAL for an invalid frame
 * (cd_frame_valid false) or iface empty/longer than CD_IFNAME_MAX-1. */
int cd_candump_format(const cd_frame *f, const char *iface, char *buf, size_t bufsz);

#define CD_CANDUMP_LINE_MAX 192 /* enough for any line cd_candump_format writes */

#ifdef __cplusplus
}
#endif
#endif
