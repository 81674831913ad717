/* The transmit phase: the frames a configuration tells contactd to send on
 * its buses -- a CANopen node's NMT start, the SYNC, a sensor's start, bias
 * or poll request -- and nothing else.
 *
 * Every frame is fixed at start-up (identifier and bytes from the
 * configuration, never from received data or a command) and checked there
 * against what could command an actuator (cdd_tx_check, docs/safety.md).
 * At each tick the phase sends what is due:
 *   - at start, once the bus is open, and again after it reopened;
 *   - after the device's CANopen node sent a boot-up;
 *   - when the device falls silent (its samples go stale), and every
 *     retry_ms while it stays silent;
 *   - periodically, every N ticks or at a rate.
 * A send never waits: a full queue or a bus that is down counts the frame
 * as unsent (per frame and in the bus's statistics), and an event frame
 * stays due until it went out. The phase allocates nothing, takes no lock
 * and prints nothing.
 */
#ifndef CONTACTD_DAEMON_TRANSMIT_H
#define CONTACTD_DAEMON_TRANSMIT_H

#include <stdbool.h>
#include <stdint.h>

#include "daemon/config.h"
#include "drivers/can_bus.h"
#include "drivers/devices.h"

#define CDD_TX_MAX (CDD_MAX_BUSES * CDD_BUS_MAX_TX)

typedef struct {
	const cdd_tx_cfg *cfg;
	int bus;
	cd_frame f;
	int8_t dev_kind;           /* device of boot/silence (-1 none) */
	uint16_t dev;
	int16_t node;              /* the device's CANopen node in the devset (-1 none) */
	int64_t period_ns;         /* rate_hz (0: none) */
	int64_t retry_ns;          /* silence: retry interval (0: once) */
	int64_t next_ns;           /* rate_hz: next send; silence: next retry */
	bool due;                  /* an event made it due; cleared when sent */
	bool silent;               /* the device was stale at the last tick */
	uint64_t boots_seen;
	uint64_t sent, unsent;
} cdd_tx_entry;

typedef struct {
	int n;
	cdd_tx_entry e[CDD_TX_MAX];
	double rate_hz;            /* the loop's, for every_ticks */
	uint64_t reopens_seen[CDD_MAX_BUSES];
	bool started[CDD_MAX_BUSES];
	uint32_t sync_tx[CDD_MAX_BUSES]; /* the SYNC this bus's master sends (0x800: none) */
} cdd_tx;

/* Whether a configured frame could be taken for an actuator's command or a
 * device's data: refused are CANopen RPDOs and SDO requests, NMT commands
 * other than "start remote node", data frames with the identifier of a DBC
 * message (what another node receives as data, or sends), and remote
 * requests for a message the configuration does not receive. Returns 0 or
 * -EINVAL with "FILE:LINE: key '...': expected ..., got ..." in err. */
int cdd_tx_check(const cdd_config *cfg, const cd_dbc *db, int bus, const cdd_tx_cfg *tx, char *err,
		 size_t errlen);

/* Builds the table from the configuration (checked), the devices resolved
 * in ds. Not RT. */
int cdd_tx_init(cdd_tx *T, const cdd_config *cfg, const cd_dbc *db, const cd_devset *ds, double loop_rate_hz,
		char *err, size_t errlen);

/* One tick's transmit phase: sends what is due on the open buses, at
 * `tick`, `now` on the age clock. The SYNC a master sends becomes the time
 * base of its bus in ds. RT-safe. */
void cdd_tx_phase(cdd_tx *T, cd_bus *buses, int nbuses, cd_devset *ds, int64_t tick, int64_t now);

/* Frames per second a frame puts on its bus at worst (periodic at its rate,
 * silence at its retry rate, other events once a second), for the bus load. */
double cdd_tx_rate_hz(const cdd_tx_cfg *tx, double loop_rate_hz);

/* One line per frame a bus will send (for --check), into buf. Returns the
 * characters written. */
size_t cdd_tx_describe(const cdd_config *cfg, int bus, double loop_rate_hz, char *buf, size_t len);

#endif
