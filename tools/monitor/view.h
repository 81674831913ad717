/* contactd-monitor's picture of the daemon: the newest status, residual and
 * contacts messages with their receive times and counts, rendered as a text
 * block for people or as one JSON object for scripts.
 */
#ifndef CONTACTD_TOOLS_VIEW_H
#define CONTACTD_TOOLS_VIEW_H

#include <stdint.h>
#include <stdio.h>
#include "lcmtypes/contactd_contacts_t.h"
#include "lcmtypes/contactd_residual_t.h"
#include "lcmtypes/contactd_status_t.h"

typedef struct {
	contactd_status_t *status;     /* newest of each, owned (NULL: none yet) */
	contactd_residual_t *residual;
	contactd_contacts_t *contacts;
	int64_t n_status, n_residual, n_contacts;   /* messages received */
	double t_status, t_residual, t_contacts;    /* receive time, s (CLOCK_MONOTONIC) */
	/* residual messages per second over the last rendering interval */
	int64_t rate_mark_n;
	double rate_mark_t, residual_rate;
	char url[256];
	char ch_status[128], ch_residual[128], ch_contacts[128];
} cdt_view;

/* Zeroes *v (no messages yet). */
void cdt_view_init(cdt_view *v);
/* Frees the messages held. */
void cdt_view_free(cdt_view *v);

/* Replace the newest message of its kind by a copy of msg, received at now. */
void cdt_view_put_status(cdt_view *v, const contactd_status_t *msg, double now);
void cdt_view_put_residual(cdt_view *v, const contactd_residual_t *msg, double now);
void cdt_view_put_contacts(cdt_view *v, const contactd_contacts_t *msg, double now);

/* Update the residual message rate (call once per rendering). */
void cdt_view_tick_rate(cdt_view *v, double now);

/* Text block: health, loop, buses, sensors' residual wrenches, joint residuals,
 * active contacts. Lines end in '\n'; no terminal control codes. */
void cdt_view_text(FILE *out, const cdt_view *v, double now);

/* One JSON object on one line, '\n'-terminated. Keys: "channels", "received"
 * (counts), "age_s" (seconds since each kind arrived, null if never),
 * "residual_rate_hz", "status", "residual", "contacts" (each null until its
 * first message, else every field of the message under its .lcm name, with
 * 2-D arrays as arrays of rows and booleans as true/false; contacts' flags
 * also as "flag_names"). Non-finite numbers are written as null. */
void cdt_view_json(FILE *out, const cdt_view *v, double now);

/* JSON string literal of s (quotes, escapes) to out. */
void cdt_json_string(FILE *out, const char *s);

/* Names of contact_t flag bits, comma-separated, into buf ("" when none);
 * bits contact_t does not define appear as "bitN". */
const char *cdt_flag_names(int32_t flags, char *buf, size_t len);

/* Name of a status_t.STATE_* value ("INIT", ..., "STATE_<n>" for others). */
const char *cdt_state_name(int state);

#endif
