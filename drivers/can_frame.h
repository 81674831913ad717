/* contactd drivers: the one CAN frame type every layer passes around.
 *
 * cd_frame is independent of <linux/can.h> so that code which never touches a
 * socket (codec, devices, candump logs, simulator, offline replay) builds and
 * runs on hosts without SocketCAN.  The identifier is kept bare (no flag bits);
 * frame kind lives in `flags`.
 */
#ifndef CONTACTD_DRIVERS_CAN_FRAME_H
#define CONTACTD_DRIVERS_CAN_FRAME_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CD_FRAME_MAX_DATA 64u      /* CAN FD payload limit */
#define CD_SFF_MASK 0x000007FFu     /* 11-bit identifier */
#define CD_EFF_MASK 0x1FFFFFFFu     /* 29-bit identifier */
#define CD_ERR_MASK 0x1FFFFFFFu     /* error class bits of an error frame */

/* cd_frame.flags */
enum {
	CD_FRAME_EFF = 1u << 0, /* 29-bit extended identifier */
	CD_FRAME_RTR = 1u << 1, /* remote request (classic only; no data bytes) */
	CD_FRAME_ERR = 1u << 2, /* error frame: id holds CAN_ERR_* class bits */
	CD_FRAME_FD  = 1u << 3, /* CAN FD frame */
	CD_FRAME_BRS = 1u << 4, /* FD: bit-rate switch */
	CD_FRAME_ESI = 1u << 5, /* FD: error-state indicator */
};

typedef struct cd_frame {
	int64_t  t_ns;  /* receive time, ns: from a bus opened with mono_stamps
	                   (the daemon's buses) on CLOCK_MONOTONIC, the kernel's
	                   SO_TIMESTAMPNS stamp mapped onto it (can_bus.h); from
	                   any other bus the kernel's stamp itself, on
	                   CLOCK_REALTIME; from a log, the log's timestamp; 0 when
	                   none was given */
	uint32_t id;    /* bare identifier: <= CD_SFF_MASK, or <= CD_EFF_MASK with
	                   CD_FRAME_EFF; for CD_FRAME_ERR the error class bits */
	uint8_t  len;   /* payload bytes: 0..8 classic, one of 0..8,12,16,20,24,
	                   32,48,64 for FD; for RTR the requested length */
	uint8_t  flags; /* CD_FRAME_* */
	uint8_t  bus;   /* index of the bus it came from (set by cd_bus_drain and
	                   by the caller for logs); 0 when unknown */
	uint8_t  _pad;
	uint8_t  data[CD_FRAME_MAX_DATA]; /* bytes beyond len are unspecified */
} cd_frame;

/* Length in bytes for a 4-bit data length code (0..15).  Classic frames use
 * codes 0..8 only (9..15 mean 8 on a classic bus, which is what fd=false
 * returns).  Returns 0 for codes > 15. */
uint8_t cd_dlc_to_len(uint8_t dlc, bool fd);

/* Smallest data length code whose length is >= len (len <= 64).  For FD
 * lengths that are not exact (e.g. 13) this rounds up, as the controller pads.
 * Returns 0xFF if len > 64, or if len > 8 and !fd. */
uint8_t cd_len_to_dlc(uint8_t len, bool fd);

/* True when len is a length a frame of this kind can carry on the wire:
 * 0..8 for classic, 0..8,12,16,20,24,32,48,64 for FD. */
bool cd_len_valid(uint8_t len, bool fd);

/* True when the frame is self-consistent: id within its mask, valid length
 * for its kind, RTR only on classic frames, BRS/ESI only on FD frames. */
bool cd_frame_valid(const cd_frame *f);

#ifdef __cplusplus
}
#endif
#endif
