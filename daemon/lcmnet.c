/* Who can reach the daemon's LCM group: see lcmnet.h. */
#include "daemon/lcmnet.h"

#include <arpa/inet.h>
#include <errno.h>
#include <net/if.h>
#include <netinet/in.h>
#include <stdio.h>
#include <string.h>

/* The interface the main routing table sends `group` through: the longest
 * matching prefix of /proc/net/route, lowest metric first (what the kernel
 * joins the group on; read from /proc so no netlink socket is needed). */
static int route_iface(const char *group, char *ifname, size_t len)
{
	struct in_addr g;
	if (inet_pton(AF_INET, group, &g) != 1)
		return -EINVAL;
	FILE *f = fopen("/proc/net/route", "r");
	if (!f)
		return -errno;
	char line[256], name[IFNAMSIZ + 1];
	int best_len = -1;
	unsigned best_metric = 0;
	if (!fgets(line, sizeof line, f)) {   /* the header */
		fclose(f);
		return -EIO;
	}
	while (fgets(line, sizeof line, f)) {
		unsigned dst, gw, flags, refcnt, use, metric, mask;
		if (sscanf(line, "%16s %x %x %x %u %u %u %x", name, &dst, &gw, &flags, &refcnt, &use, &metric,
			   &mask) != 8 || !(flags & 1 /* RTF_UP */))
			continue;
		if ((g.s_addr & mask) != (dst & mask))
			continue;
		int l = __builtin_popcount(mask);
		if (l > best_len || (l == best_len && metric < best_metric)) {
			best_len = l;
			best_metric = metric;
			snprintf(ifname, len, "%s", name);
		}
	}
	fclose(f);
	return best_len < 0 ? -ENETUNREACH : 0;
}

int cdd_lcm_route_check(const cdd_config *c, char *err, size_t errlen)
{
	if (!c->lcm.udpm || c->lcm.network)
		return 0;
	char ifname[IFNAMSIZ + 1] = "";
	int rc = route_iface(c->lcm.group, ifname, sizeof ifname);
	if (rc) {
		snprintf(err, errlen,
			 "%s: key 'lcm.url': no route to the group %s (%s); add one on loopback: "
			 "ip route add %s/32 dev lo (docs/service.md)", c->path, c->lcm.group, strerror(-rc),
			 c->lcm.group);
		return -ENETUNREACH;
	}
	if (strcmp(ifname, "lo")) {
		snprintf(err, errlen,
			 "%s: key 'lcm.url': the group %s is routed through %s, not loopback: other hosts could "
			 "reach it; route it to loopback (ip route add %s/32 dev lo) or set lcm.network: true to open "
			 "it deliberately (docs/safety.md)", c->path, c->lcm.group, ifname, c->lcm.group);
		return -ENETUNREACH;
	}
	return 0;
}
