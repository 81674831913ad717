/* The non-real-time side: consumes the loop's records and publishes them (LCM
 * live, and/or an LCM event log and a JSON-lines file), answers commands, turns
 * tare results into bias corrections. Runs in the LCM thread (live) or inline
 * after the ticks (offline). Allocates only in cdd_pub_init.
 *
 * JSON lines (--output): the messages P->streams selects, one record per
 * line, in the order they are published (docs/replay.md has every record's
 * fields); cdd_pub_init selects every stream at full rate, contactd --replay
 * its --streams. A message no sink takes is not built.
 */
#ifndef CONTACTD_DAEMON_PUBLISH_H
#define CONTACTD_DAEMON_PUBLISH_H

#include <stdio.h>
#include <lcm/lcm.h>
#include <lcm/eventlog.h>

#include "daemon/hist.h"
#include "daemon/loop.h"
#include "daemon/streams.h"
#include "wire/sign.h"

/* The command channel's account, kept by daemon/commands.c and published in
 * every status_t (received and rejected include everything). */
typedef struct {
	bool enabled;
	uint64_t received, rejected, unauthenticated, replayed, rate_limited;
	uint64_t malformed;         /* datagrams on the channel that did not decode */
	char last_accepted[160];
	int64_t last_accepted_ns;   /* CLOCK_REALTIME, 0 none */
	char last_refused[256];
	int64_t last_refused_ns;
} cdd_cmd_stats;

/* What a successful command's ack reports beyond "ok" (ack_t.values, reason). */
#define CDD_ACK_VALUES 10
typedef struct {
	int n;
	double v[CDD_ACK_VALUES];
	char text[320];             /* the reason on success ("" = "ok") */
} cdd_ack_values;

/* Commands handed to the loop wait here for their result (by command id). */
#define CDD_PENDING 128
typedef struct {
	int64_t id;                 /* -1 free */
	int64_t seq;
	char client[64];
	char command[32];
	char target[64];
	cdd_ack_values values;      /* reported when the loop carries it out */
} cdd_pending;

/* Poses collected by identify_payload commands for the next one with [1]. */
#define CDD_ID_POSES 8

typedef struct {
	cdd_loop *L;
	const cdd_config *cfg;
	const cd_model *model;
	lcm_t *lcm;                 /* live publishing (NULL: none) */
	lcm_eventlog_t *elog;       /* LCM event log output (NULL: none) */
	FILE *jsonl;                /* JSON lines output (NULL: none) */
	cdd_streams streams;        /* what goes into the JSON lines (all, after init) */
	char *jbuf;                 /* one JSON-lines record */
	size_t jcap;
	uint64_t status_periodic;   /* periodic status messages so far */
	int64_t elog_events;

	unsigned char *buf;         /* encode buffer */
	size_t bufcap;
	bool sign;                  /* contacts, status, events and acks signed (daemon/outsign.h) */
	cdw_signer signer;
	int64_t instance;           /* contacts_t.instance: random per live start, 0 offline */
	cd_ws *aux_ws;              /* scratch for the auto-bias model computation */

	cdd_record last;            /* newest record seen, without its out (not copied) */
	bool have_last;
	int64_t last_status_t_ns;
	int64_t status_period_ns;
	cdd_hist wake, compute;     /* from the records */
	uint64_t records, residuals_sent, contacts_sent, status_sent, events_sent, publish_errors;
	cdd_cmd_stats cmd;
	cdd_pending pending[CDD_PENDING];
	int64_t contacts_seq;       /* contacts_t.seq of the last one published */
	int64_t events_seq;         /* event_t.seq of the last one published */
	uint64_t events_coalesced;
	int64_t contacts_decim;     /* heartbeat: every this many ticks */
	int8_t state;               /* newest state seen (event or record) */
	char cause[256];
	char final_cause[128];      /* cause of the final status ("" = "shutdown") */
	int64_t transitions;
	int64_t transition_tick;
	const char *bias_source[CD_MAX_SENSORS];
	bool auto_bias_pending;     /* start-up auto bias requested, not done yet */
	bool auto_bias_started;
	int auto_bias_left;         /* sensors still to receive their offset */
	int64_t auto_retry_t_ns;    /* no new attempt before this record time */
	char log_note[512];         /* last non-RT warning (auto bias, tare), for stderr */
	bool verbose;
	cd_payload_pose id_poses[CDD_ID_POSES];
	double id_q[CDD_ID_POSES][CD_MAX_JOINTS];   /* id_poses[i].q */
	int id_nposes;
} cdd_pub;

/* Prepares the publisher. Any of lcm/elog/jsonl may be NULL. Returns 0 or -ENOMEM. */
int cdd_pub_init(cdd_pub *P, cdd_loop *L, lcm_t *lcm, lcm_eventlog_t *elog, FILE *jsonl);
void cdd_pub_free(cdd_pub *P);

/* Writes the JSON lines' first record (format, version, the configuration and
 * log paths, names of joints, sensors and segments, streams). */
void cdd_pub_jsonl_header(cdd_pub *P, const char *config, const char *log);

/* Consumes every queued record (and tare result). Returns the number of records. */
int cdd_pub_consume(cdd_pub *P);

/* Why a status message is sent; status_t.is_transition is true for the last two. */
typedef enum { CDD_STATUS_PERIODIC, CDD_STATUS_TRANSITION, CDD_STATUS_FINAL } cdd_status_kind;

/* Publishes a status message now, with utime t_ns (frames' clock). FINAL is
 * the STOPPED status at shutdown. */
void cdd_pub_status(cdd_pub *P, int64_t t_ns, cdd_status_kind kind);

/* Publishes one ack (LCM, and the JSON lines when set) and keeps the command
 * channel's account: a refusal is counted and becomes status_t.last_refused,
 * a success last_accepted. target may be NULL. */
void cdd_pub_ack(cdd_pub *P, int64_t t_ns, int64_t seq, const char *client,
		 const char *command, const char *target, bool ok, const char *reason);
/* The same with the values the command put in force (NULL: none). */
void cdd_pub_ack_values(cdd_pub *P, int64_t t_ns, int64_t seq, const char *client, const char *command,
			const char *target, bool ok, const char *reason, const cdd_ack_values *values);

/* The values and the text an ack reports for payload p put in the model
 * ("how" names its origin: "preset", "payload", "identified"). */
void cdd_payload_ack_values(const cd_model *model, const cd_payload *p, const char *how, cdd_ack_values *av);

/* "none", "preset", "commanded", "identified" (status_t.payload_source). */
const char *cdd_payload_source_name(int source);

/* Remembers who sent command `id` (handed to the loop) for its ack, and what
 * the ack reports when it succeeds (values may be NULL). Returns 0, or
 * -EBUSY when CDD_PENDING commands already wait (refuse it then). */
int cdd_pub_remember(cdd_pub *P, int64_t id, int64_t seq, const char *client, const char *command,
		     const char *target, const cdd_ack_values *values);

#endif
