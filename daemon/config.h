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

/* Per bus: the messages it carries and their rates (kernel filters, bus load),
 * with how each is received (drivers/devices.h, cd_msg_opts). */
#define CDD_BUS_MAX_MSGS 48
typedef struct {
	char name[CD_DBC_NAME_MAX];
	double rate_hz;
	uint32_t id_mask;       /* 0: exact id */
	int min_len;            /* 0: the DBC length only */
	bool on_sync;           /* sampled at the bus's SYNC */
	int line;
} cdd_msg_cfg;

/* A frame contactd sends (docs/devices.md, "Transmitting"): when, to whom. */
#define CDD_BUS_MAX_TX 32
enum {
	CDD_TX_START = 1u << 0,   /* once the bus is open at start-up */
	CDD_TX_REOPEN = 1u << 1,  /* after the bus reopened */
	CDD_TX_BOOT = 1u << 2,    /* after `device` (a CANopen node) sent a boot-up */
	CDD_TX_SILENCE = 1u << 3, /* when `device` falls silent, and every retry_ms while it is */
};
typedef enum { CDD_TXO_CONFIG = 0, CDD_TXO_NMT = 1, CDD_TXO_SYNC = 2 } cdd_tx_origin;
typedef struct {
	char name[40];
	uint32_t id;
	bool ext, rtr;
	uint8_t len;            /* data bytes (RTR: the length requested) */
	uint8_t data[8];
	uint32_t on;            /* CDD_TX_* events */
	char device[CD_NAME_MAX]; /* boot, silence: whose ("" none) */
	double retry_ms;        /* silence: again this often while silent (0: once) */
	int every_ticks;        /* periodic every N ticks (0: no) */
	double rate_hz;         /* periodic at a rate (0: no) */
	uint8_t origin;         /* cdd_tx_origin: written in transmit:, or made from canopen: */
	int line;
} cdd_tx_cfg;

/* CANopen on a bus: contactd as the nodes' NMT master and SYNC producer, or
 * only listening to a network another master runs. */
#define CDD_BUS_MAX_NODES 32
typedef struct {
	bool enabled;
	bool master;            /* role: master | passive */
	uint32_t sync_id;       /* SYNC COB-ID (0x080) */
	int sync_every_ticks;   /* master: a SYNC every N loop ticks */
	double nmt_retry_ms;    /* master: NMT start again this often while a node is silent */
	int nnodes;
	struct {
		int id;             /* 1..127 */
		char device[CD_NAME_MAX];
		double heartbeat_ms; /* its producer heartbeat time (0: not monitored) */
		int line;
	} node[CDD_BUS_MAX_NODES];
	int line;
} cdd_canopen_cfg;

#define CDD_BUS_MAX_PACKETS 8
typedef struct {
	cd_packet_cfg p;        /* drivers' form (window from the first part's rate) */
	int line;
} cdd_packet_cfg;

typedef struct {
	char name[32];              /* the name devices refer to */
	char iface[CD_IFNAME_MAX];  /* SocketCAN interface (also the candump log's iface) */
	bool fd;                    /* CAN FD */
	uint32_t bitrate;           /* arbitration bit rate, bit/s */
	uint32_t data_bitrate;      /* FD data-phase bit rate, bit/s (= bitrate if classic) */
	bool force_load;            /* start even when the bus load is above 100 % */
	int nmsgs;
	cdd_msg_cfg msg[CDD_BUS_MAX_MSGS];
	int ntx;
	cdd_tx_cfg tx[CDD_BUS_MAX_TX];
	int npackets;
	cdd_packet_cfg packet[CDD_BUS_MAX_PACKETS];
	cdd_canopen_cfg canopen;
	int line;
} cdd_bus_cfg;

typedef enum { CDD_BIAS_CONFIG = 0, CDD_BIAS_AUTO = 1, CDD_BIAS_NONE = 2 } cdd_bias_mode;

typedef struct {
	char path[PATH_MAX];        /* the YAML file */
	char dir[PATH_MAX];         /* its directory (relative paths resolve here) */
	char dbc_path[PATH_MAX];    /* `dbc:` resolved (the first of a list) */
	char dbc_paths[CD_DBC_MAX_FILES][PATH_MAX]; /* every file of `dbc:` */
	int ndbc;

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
		bool step_on_samples;   /* timebase: samples: the observer steps on each new set of
		                           joint samples, dt their sampling interval (else every tick) */
		bool step_on_counters;  /* timebase: counters: as samples, the interval taken from the
		                           joints' frame counters and periods, not the receive stamps */
		int timebase_line;      /* where rt.timebase is (0: not given) */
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
		bool cross_check;       /* a sensor's wrench its parent does not see is a fault (cross_check.h) */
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
 * tree the binary lives in (../../config/rig.yaml from build/bin; not when it
 * runs from prefix/bin), else /etc/contactd/contactd.yaml, else
 * prefix/share/contactd/rig.yaml. Writes the path into out; returns 0 or
 * -ENOENT (out then holds the last path tried). */
int cdd_config_default_path(const char *argv0, const char *prefix, char *out, size_t len);

#endif
