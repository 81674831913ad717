/* Who can reach the daemon's LCM group (docs/safety.md, "Exposure").
 *
 * LCM 1.3.1's udpm provider joins the group on the interface the kernel's
 * route for it names, and binds its receive socket to INADDR_ANY: with a
 * default route on the robot's LAN the group is joined there, and any host
 * can also send unicast datagrams to the port. ttl=0 only keeps the daemon's
 * own datagrams on the host. So, unless lcm.network is true:
 *  - cdd_lcm_route_check refuses to start when the group is routed through
 *    another interface than loopback (and says which route fixes it);
 *  - the command channel's receiver (wire/wire.h, cdw_rx_open with
 *    local_only) carries a socket filter (classic BPF, which needs no
 *    privilege) that drops every datagram that did not arrive on the
 *    loopback device, so neither multicast nor unicast from another host
 *    reaches the decoder.
 * The service unit adds IPAddressAllow=localhost on top (config/contactd.service).
 */
#ifndef CONTACTD_DAEMON_LCMNET_H
#define CONTACTD_DAEMON_LCMNET_H

#include <stddef.h>
#include <lcm/lcm.h>
#include "daemon/config.h"

/* Returns 0 when the main routing table sends the group through loopback
 * (or lcm.network, or not udpm), else -ENETUNREACH with the interface and
 * the fix in err. */
int cdd_lcm_route_check(const cdd_config *c, char *err, size_t errlen);

#endif
