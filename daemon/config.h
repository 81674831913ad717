/* The daemon's configuration: the sections of the YAML file the daemon owns
 * (buses, devices, rt, lcm, health, commands, ft_bias). The model/observer/contact
 * sections belong to the core (cd_model_load) and are skipped here.
 *
 * cdd_config_load() validates everything it can without touching a bus or loading
 * the model; cdd_loop_init() then checks the config against the loaded model and
 * the DBC (joint and sensor names, messages, signals). Both run before anything
 * starts and refuse with "FILE:LINE: key 'a.b': expected ..., got ...".
 *
 * Every number has bounds (refused outside them, documented beside the key
 * in config/rig.yaml and docs/safety.md); a value that is legal but unusual
 * (a sample age of tens of milliseconds, stuck detection off, ...) adds a line
 * to `warnings`, which the daemon prints with its start-up report.
 */
#ifndef CONTACTD_DAEMON_CONFIG_H
#define CONTACTD_DAEMON_CONFIG_H

#include <limits.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "core/contactd_core.h"
#include "drivers/can_bus.h"
#include "drivers/devices.h"

#define CDD_MAX_BUSES      8
#define CDD_CHANNEL_MAX    64
#define CDD_URL_MAX        256
#define CDD_DEFAULT_LCM_URL "udpm://239.255.76.67:7667?ttl=0"
#define CDD_WARN_MAX       2048

/* Detection thresholds a command may set are never above these, whatever the
 * configuration says (docs/safety.md: above them a contact with a person is
 * no longer one a cobot should be allowed to keep pushing into). */
#define CDD_CEILING_FORCE_N   150.0
#define CDD_CEILING_MOMENT_NM 50.0

/* Per bus: the messages it carries and their rates (kernel filters, bus load). */
#define CDD_BUS_MAX_MSGS CD_BUS_MAX_IDS
typedef struct {
	char name[CD_DBC_NAME_MAX];
	double rate_hz;
	int line;
} cdd_msg_cfg;

typedef struct {
	char name[32];              /* the name devices refer to */
	char iface[CD_IFNAME_MAX];  /* SocketCAN interface (also the candump log's iface) */
	bool fd;                    /* CAN FD */
	uint32_t bitrate;           /* arbitration bit rate, bit/s */
	uint32_t data_bitrate;      /* FD data-phase bit rate, bit/s (= bitrate if classic) */
	bool force_load;            /* start even when the bus load is above 100 % */
	int nmsgs;
	cdd_msg_cfg msg[CDD_BUS_MAX_MSGS];
	int line;
} cdd_bus_cfg;

typedef enum { CDD_BIAS_CONFIG = 0, CDD_BIAS_AUTO = 1, CDD_BIAS_NONE = 2 } cdd_bias_mode;

typedef struct {
	char path[PATH_MAX];        /* the YAML file */
	char dir[PATH_MAX];         /* its directory (relative paths resolve here) */
	char dbc_path[PATH_MAX];    /* `dbc:` resolved */

	int nbuses;
	cdd_bus_cfg bus[CDD_MAX_BUSES];
	/* Devices, as the drivers take them (signal names resolved at cd_devset_init). */
	int njoints;
	cd_joint_config joint[CD_MAX_JOINTS];
	int joint_line[CD_MAX_JOINTS];
	int nft;
	cd_ft_config ft[CD_MAX_SENSORS];
	bool ft_bias_given[CD_MAX_SENSORS];
	int ft_line[CD_MAX_SENSORS];
	int ntorque;
	cd_torque_config torque[CD_MAX_SENSORS];
	int torque_line[CD_MAX_SENSORS];

	struct {
		int priority;           /* SCHED_FIFO priority 1..99; 0 = stay SCHED_OTHER */
		int cpu;                /* CPU to pin the loop to, -1 = no pinning */
		bool require;           /* refuse to run without SCHED_FIFO + mlockall */
		bool lock_memory;       /* mlockall(MCL_CURRENT|MCL_FUTURE) */
		int prefault_stack_kb;  /* stack touched before the loop starts */
		int ring_capacity;      /* records between the loop and the LCM thread (2^k) */
		int max_frames_per_tick;/* drain bound per bus per tick */
	} rt;
	struct {
		char url[CDD_URL_MAX];
		char ch_residual[CDD_CHANNEL_MAX], ch_contacts[CDD_CHANNEL_MAX],
		     ch_status[CDD_CHANNEL_MAX], ch_command[CDD_CHANNEL_MAX],
		     ch_ack[CDD_CHANNEL_MAX], ch_events[CDD_CHANNEL_MAX];
		int residual_decimation;/* publish every Nth tick's residuals (>= 1) */
		double status_hz;       /* status messages per second */
		double contacts_hz;     /* contacts_t heartbeat, messages per second */
		bool network;           /* the group may be reached from other hosts */
		char sign_key[PATH_MAX];  /* Ed25519 seed (hex) the outputs are signed with; "" unsigned */
		char public_key[PATH_MAX];/* its public half, for the supervisors (checked against it) */
		bool udpm;              /* url is udpm:// (group/port/ttl below valid) */
		char group[64];         /* udpm: multicast address */
		int port;
		int ttl;
	} lcm;
	struct {
		double recover_ms;      /* joints fresh this long before leaving FAULT/INIT */
		double sensor_settle_ms;/* a sensor is valid only after being fresh this long */
		double init_grace_ms;   /* INIT waits this long for every F/T sensor */
		double init_timeout_ms; /* INIT gives up (FAULT) after this long */
	} health;
	struct {
		bool enabled;
		char key_file[PATH_MAX];/* HMAC key (hex), readable by the service user only */
		double max_skew_ms;     /* command utime within this of the daemon's clock */
		double rate_hz, burst;  /* accepted commands: token bucket */
		double reset_min_interval_ms; /* reset_observer at most this often */
		double force_on_min, force_on_max;   /* set_thresholds bounds, N */
		double moment_on_min, moment_on_max; /* N m */
		double tare_max_qd;     /* rad/s: tare refused above this joint speed */
		double tare_ms;         /* averaging window of a tare */
		double tare_max_joint_residual; /* N m: tare refused above this joint residual */
		double tare_max_change_n, tare_max_change_nm; /* tare aborted when the reading moves more */
		double payload_max_qd;  /* rad/s: set_payload / clear_payload refused above this joint speed */
		double identify_ms;     /* averaging window of identify_payload (at rest as for a tare) */
	} commands;
	struct {
		cdd_bias_mode mode;
		double duration_ms;     /* auto: averaging window at rest */
		double max_qd;          /* auto: robot at rest below this joint speed, rad/s */
	} ft_bias;
	char warnings[CDD_WARN_MAX];/* legal but unusual values, one per line */
} cdd_config;

/* Warnings about the core's sections that only the loaded model can answer:
 * detection thresholds above the ceiling (contact: section), observer gains
 * near the sampling rate, a gravity vector that is neither zero nor about
 * 9.81 m/s^2. ws: a workspace of m (its thresholds). */
void cdd_config_warn_model(cdd_config *c, const cd_model *m, const cd_ws *ws);

/* Appends one warning line to c->warnings (printf format, no newline). */
void cdd_config_warn(cdd_config *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Reads and validates the daemon's sections of `path` into *c (defaults applied).
 * Returns 0, or -ENOENT/-EINVAL with a "FILE:LINE: key ...: expected ..." message
 * in err. Not real-time. */
int cdd_config_load(const char *path, cdd_config *c, char *err, size_t errlen);

/* Fills c with the defaults (used by cdd_config_load before parsing). */
void cdd_config_defaults(cdd_config *c);

/* Default configuration file: $CONTACTD_CONFIG, else config/rig.yaml of the build
 * tree the binary lives in (../../config/rig.yaml from build/bin), else
 * /etc/contactd/contactd.yaml, else PREFIX/share/contactd/rig.yaml. Writes the
 * path into out; returns 0 or -ENOENT. */
int cdd_config_default_path(const char *argv0, char *out, size_t len);

#endif
