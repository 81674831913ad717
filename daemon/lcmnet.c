/* Who can reach the daemon's LCM group: see lcmnet.h. */
#include "daemon/lcmnet.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <errno.h>
#include <linux/filter.h>
#include <net/if.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

/* The interface the main routing table sends `group` through: the longest
 * matching prefix of the main table, lowest metric first (what the kernel
 * joins the group on). Read from /proc/self/net/route, which stays visible
 * under the unit's ProcSubset=pid (/proc/net does not), so neither a netlink
 * socket nor a wider /proc is needed. */
static int route_iface(const char *group, char *ifname, size_t len)
{
	struct in_addr g;
	if (inet_pton(AF_INET, group, &g) != 1)
		return -EINVAL;
	FILE *f = fopen("/proc/self/net/route", "r");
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

int cdd_lcm_filter_loopback(int fd)
{
	/* Keep a datagram only when it came in on the loopback device (the
	 * ancillary ifindex of the skb): whatever its addresses say, it was
	 * sent on this host. Local multicast on a lo route even carries source
	 * 0.0.0.0, so the interface is the test, not the source. */
	unsigned lo = if_nametoindex("lo");
	if (!lo)
		return -ENODEV;
	struct sock_filter code[] = {
		BPF_STMT(BPF_LD | BPF_W | BPF_ABS, (uint32_t)SKF_AD_OFF + SKF_AD_IFINDEX),
		BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, lo, 0, 1),
		BPF_STMT(BPF_RET | BPF_K, 0xFFFFFFFF),
		BPF_STMT(BPF_RET | BPF_K, 0),
	};
	struct sock_fprog prog = { .len = sizeof code / sizeof code[0], .filter = code };
	if (setsockopt(fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog) != 0)
		return -errno;
	/* Nothing can change it afterwards (a compromised library included). */
	int one = 1;
	setsockopt(fd, SOL_SOCKET, SO_LOCK_FILTER, &one, sizeof one);
	return 0;
}

int cdd_lcm_local_only(const cdd_config *c, char *err, size_t errlen)
{
	if (!c->lcm.udpm || c->lcm.network)
		return 0;
	DIR *d = opendir("/proc/self/fd");
	if (!d) {
		snprintf(err, errlen, "cannot list /proc/self/fd to find LCM's socket: %s", strerror(errno));
		return -errno;
	}
	int found = 0, rc = 0;
	struct dirent *e;
	while ((e = readdir(d))) {
		char *end;
		long fd = strtol(e->d_name, &end, 10);
		if (*end || fd < 0 || fd == dirfd(d))
			continue;
		int type;
		socklen_t tl = sizeof type;
		struct sockaddr_in a;
		socklen_t al = sizeof a;
		if (getsockopt((int)fd, SOL_SOCKET, SO_TYPE, &type, &tl) != 0 || type != SOCK_DGRAM)
			continue;
		if (getsockname((int)fd, (struct sockaddr *)&a, &al) != 0 || a.sin_family != AF_INET ||
		    ntohs(a.sin_port) != c->lcm.port || a.sin_addr.s_addr != htonl(INADDR_ANY))
			continue;
		if ((rc = cdd_lcm_filter_loopback((int)fd)) != 0) {
			snprintf(err, errlen, "cannot filter LCM's receive socket to loopback: %s", strerror(-rc));
			break;
		}
		found++;
	}
	closedir(d);
	if (!rc && !found) {
		snprintf(err, errlen, "LCM's receive socket on port %d not found", c->lcm.port);
		rc = -ENOENT;
	}
	return rc;
}
