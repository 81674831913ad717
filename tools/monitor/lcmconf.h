/* The LCM side of a contactd configuration, as the tools need it: the URL and
 * the channel names. The daemon owns the `lcm:` section and validates it
 * strictly; the tools only read it, so a tool and the daemon started with the
 * same file always meet on the same channels.
 */
#ifndef CONTACTD_TOOLS_LCMCONF_H
#define CONTACTD_TOOLS_LCMCONF_H

#include <stddef.h>

#define CDT_NAME_MAX 128
#define CDT_URL_MAX  256

/* Channel names the daemon uses when its configuration names none. */
#define CDT_DEFAULT_STATUS   "CONTACTD_STATUS"
#define CDT_DEFAULT_RESIDUAL "CONTACTD_RESIDUAL"
#define CDT_DEFAULT_CONTACTS "CONTACTD_CONTACTS"
#define CDT_DEFAULT_COMMAND  "CONTACTD_COMMAND"
#define CDT_DEFAULT_ACK      "CONTACTD_ACK"

typedef struct {
	char url[CDT_URL_MAX];            /* "" = LCM's default ($LCM_DEFAULT_URL) */
	char status[CDT_NAME_MAX];
	char residual[CDT_NAME_MAX];
	char contacts[CDT_NAME_MAX];
	char command[CDT_NAME_MAX];
	char ack[CDT_NAME_MAX];
	char network[8];                  /* lcm.network as written ("" = false) */
	char public_key[4096];            /* lcm.public_key, relative paths made the file's ("" = none) */
} cdt_lcmconf;

/* lcm.network: true, yes or on (any case). The tools then take datagrams
 * from other hosts too; otherwise from loopback only, as the daemon. */
int cdt_lcmconf_network(const cdt_lcmconf *c);

/* Fills *c with the defaults above and an empty URL. */
void cdt_lcmconf_defaults(cdt_lcmconf *c);

/* Reads the `lcm:` section of the YAML file at path into *c, over whatever *c
 * already holds (call cdt_lcmconf_defaults first). Keys it reads inside `lcm:`:
 * `url`, `network`, `public_key`, and for each channel NAME in status, residual, contacts, command, ack
 * either `channels: {NAME: ...}` or `NAME_channel: ...`. Other keys and other
 * top-level sections are left to their owners. A file without `lcm:` leaves
 * *c unchanged. Returns 0; -ENOENT when the file cannot be opened; -EINVAL when
 * it is not YAML or a value is not a scalar or too long, with
 * "FILE:LINE: key 'lcm.x': expected ..., got ..." in err. */
int cdt_lcmconf_load(const char *path, cdt_lcmconf *c, char *err, size_t errlen);

/* The configuration file tools use when none is given: $CONTACTD_CONFIG (returned
 * whether or not it exists, so that loading it reports a wrong name), else
 * config/rig.yaml of the repository the binary was built in (argv0's
 * ../../config/rig.yaml), else /etc/contactd/contactd.yaml, else
 * PREFIX/share/contactd/rig.yaml beside an installed binary (argv0's
 * ../share/contactd/rig.yaml). Writes the first that exists into out and
 * returns 0, or returns -ENOENT. */
int cdt_default_config(const char *argv0, char *out, size_t len);

#endif
