/* contactd drivers: worst-case bus load of a CAN / CAN FD layout.
 *
 * Frame time with worst-case bit stuffing, ISO 11898-1:2015 frame formats.
 *
 * Classic CAN (Davis et al., "Controller Area Network (CAN) schedulability
 * analysis", 2007): with g = 34 control bits for an 11-bit id, 54 for 29-bit,
 *     bits = g + 8 n + 13 + floor((g + 8 n - 1) / 4)
 * (13 = CRC delimiter, ACK slot, ACK delimiter, 7 EOF, 3 intermission bits;
 * the stuffable part is SOF..CRC, g + 8n bits, worst case one stuff bit per
 * 4 bits after the first 5).  8 bytes, 11-bit id: 135 bits.
 *
 * CAN FD: arbitration phase at the nominal rate, data phase at the data rate
 * when BRS is set (else everything at the nominal rate).
 *     A = 17 (11-bit: SOF, id 11, RRS, IDE, FDF, res, BRS) or 36 (29-bit)
 *     D = 5 + 8 n          (ESI, DLC 4, data)
 *     dynamic stuffing over SOF..data, worst case S = floor((A + D - 1) / 4),
 *     split S_A = floor((A - 1) / 4) in the arbitration phase, S_D = S - S_A
 *     CRC = 17 bits for n <= 16, 21 above; stuff count field 4 bits; fixed
 *     stuff bits F = ceil((4 + CRC) / 4) (one before the stuff count and one
 *     after every 4 bits)
 *     nominal bits = A + S_A + 13   (CRC delimiter, ACK slot, ACK delimiter,
 *                                    EOF 7, intermission 3 -- the rate switches
 *                                    back at the CRC delimiter)
 *     data bits    = D + S_D + 4 + CRC + F
 *     time = nominal bits / f_nominal + data bits / f_data
 * Example: 32 bytes, 11-bit id, 1 Mbit/s / 8 Mbit/s: 34 nominal + 358 data
 * bits = 34 + 44.75 = 78.75 us.  Without BRS all bits are nominal.
 *
 * Load of a bus = sum over its messages of rate * frame time.  Verdicts:
 * above 0.8 warn, above 1.0 refuse unless forced.
 * Pure arithmetic; no allocation; safe anywhere.
 */
#ifndef CONTACTD_DRIVERS_BUSLOAD_H
#define CONTACTD_DRIVERS_BUSLOAD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "drivers/dbc.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CD_BUSLOAD_WARN  0.80
#define CD_BUSLOAD_LIMIT 1.00

typedef struct cd_busload_msg {
	bool    ext;       /* 29-bit id */
	bool    fd;        /* CAN FD */
	bool    brs;       /* FD with bit-rate switch (data phase at data rate) */
	uint8_t len;       /* payload bytes (FD lengths are rounded up to a valid DLC) */
	double  rate_hz;   /* frames per second, >= 0 */
} cd_busload_msg;

/* Worst-case bit counts of one frame: in the nominal-rate part and in the
 * data-rate part (the latter 0 for classic frames and FD without BRS, whose
 * bits are all counted as nominal).  Returns 0, or -EINVAL (len > 8 classic,
 * > 64 FD). */
int cd_frame_bits(const cd_busload_msg *m, unsigned *nominal_bits, unsigned *data_bits);

/* Worst-case duration of one frame in seconds at the given bit rates (bit/s;
 * data_bps ignored for classic and non-BRS frames).  Returns a negative value
 * for invalid input (bad length, rates <= 0). */
double cd_frame_time(const cd_busload_msg *m, double nominal_bps, double data_bps);

/* Load (fraction of bus time, 1.0 = saturated) of n messages.  Returns the
 * load, or a negative value if any message or rate is invalid. */
double cd_busload(const cd_busload_msg *msgs, size_t n, double nominal_bps, double data_bps);

typedef enum { CD_LOAD_OK = 0, CD_LOAD_WARN = 1, CD_LOAD_OVER = 2 } cd_load_verdict;

/* Verdict for a load: OK <= 0.8 < WARN <= 1.0 < OVER. */
cd_load_verdict cd_busload_verdict(double load);

/* Start-up check: 0 for OK; 1 for WARN (caller warns); -E2BIG for OVER
 * unless force (then 1).  Writes a one-line explanation into msg ("bus can0:
 * load 63.0 % (worst case, 1000 kbit/s / 8000 kbit/s)") when msgsz > 0. */
int cd_busload_check(const char *bus, double load, double nominal_bps, double data_bps,
                     bool force, char *msg, size_t msgsz);

/* Fills *out from a DBC message (ext, fd, len) with the given rate; brs is
 * set for FD messages.  Returns 0 or -EINVAL (m NULL). */
int cd_busload_from_dbc(const cd_dbc_message *m, double rate_hz, cd_busload_msg *out);

#ifdef __cplusplus
}
#endif
#endif
