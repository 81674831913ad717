/* The receive socket on an LCM group (wire/wire.h). */
#include "wire/wire.h"

#include <arpa/inet.h>
#include <errno.h>
#include <linux/filter.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

typedef struct {
	char name[CDW_CHANNEL_MAX + 1];
	bool all;                     /* every channel */
	cdw_handler h;
	void *user;
} sub;

struct cdw_rx {
	int fd;
	int batch;
	cdw_reasm *r;
	int nsubs;
	sub subs[CDW_MAX_SUBS];
	int64_t last_expire;
	uint8_t buf[CDW_DGRAM_MAX];
};

static int64_t now_utime(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int cdw_filter_loopback(int fd)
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
	/* Nothing in this process can change it afterwards. */
	int one = 1;
	setsockopt(fd, SOL_SOCKET, SO_LOCK_FILTER, &one, sizeof one);
	return 0;
}

static cdw_rx *fail(cdw_rx *rx, char *err, size_t errlen, const char *url, const char *what)
{
	if (errlen)
		snprintf(err, errlen, "%s: %s: %s", url && *url ? url : "LCM's default URL", what, strerror(errno));
	if (rx) {
		if (rx->fd >= 0)
			close(rx->fd);
		cdw_reasm_free(rx->r);
		free(rx);
	}
	return NULL;
}

cdw_rx *cdw_rx_open(const char *url, const cdw_rx_opts *o, char *err, size_t errlen)
{
	cdw_rx_opts d = { .local_only = true };
	if (!o)
		o = &d;
	cdw_url u;
	if (cdw_url_parse(url, &u, err, errlen))
		return NULL;
	cdw_rx *rx = calloc(1, sizeof *rx);
	if (!rx) {
		errno = ENOMEM;
		return fail(NULL, err, errlen, url, "cannot allocate the receiver");
	}
	rx->fd = -1;
	rx->batch = o->batch > 0 ? o->batch : 256;
	if (!(rx->r = cdw_reasm_new(o->max_msg ? o->max_msg : CDW_DEFAULT_MAX_MSG))) {
		errno = ENOMEM;
		return fail(rx, err, errlen, url, "cannot allocate the reassembly buffers");
	}
	rx->fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (rx->fd < 0)
		return fail(rx, err, errlen, url, "socket");
	/* Before anything can queue: nothing from elsewhere is ever read. */
	if (o->local_only) {
		int rc = cdw_filter_loopback(rx->fd);
		if (rc) {
			errno = -rc;
			return fail(rx, err, errlen, url, "cannot filter the socket to loopback");
		}
	}
	int one = 1;
	if (setsockopt(rx->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one))
		return fail(rx, err, errlen, url, "SO_REUSEADDR");
	int rb = o->recv_buf_size ? o->recv_buf_size : u.recv_buf_size ? u.recv_buf_size : 2 << 20;
	setsockopt(rx->fd, SOL_SOCKET, SO_RCVBUF, &rb, sizeof rb);   /* capped by rmem_max: not an error */
	setsockopt(rx->fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);
	struct sockaddr_in a = { .sin_family = AF_INET, .sin_port = htons(u.port), .sin_addr.s_addr = htonl(INADDR_ANY) };
	if (bind(rx->fd, (struct sockaddr *)&a, sizeof a))
		return fail(rx, err, errlen, url, "bind");
	struct ip_mreq m = { .imr_multiaddr = u.addr, .imr_interface.s_addr = htonl(INADDR_ANY) };
	if (setsockopt(rx->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m))
		return fail(rx, err, errlen, url, "cannot join the group (is there a multicast route? docs/lcm.md)");
	return rx;
}

void cdw_rx_close(cdw_rx *rx)
{
	if (!rx)
		return;
	close(rx->fd);
	cdw_reasm_free(rx->r);
	free(rx);
}

int cdw_rx_subscribe(cdw_rx *rx, const char *channel, cdw_handler h, void *user)
{
	size_t n = channel ? strlen(channel) : 0;
	if ((channel && (n < 1 || n > CDW_CHANNEL_MAX)) || !h)
		return -EINVAL;
	if (rx->nsubs == CDW_MAX_SUBS)
		return -ENOSPC;
	sub *s = &rx->subs[rx->nsubs++];
	memcpy(s->name, channel ? channel : "", n + 1);
	s->all = !channel;
	s->h = h;
	s->user = user;
	return 0;
}

void cdw_rx_unsubscribe(cdw_rx *rx, cdw_handler h, void *user)
{
	int k = 0;
	for (int i = 0; i < rx->nsubs; i++)
		if (rx->subs[i].h != h || rx->subs[i].user != user)
			rx->subs[k++] = rx->subs[i];
	rx->nsubs = k;
}

int cdw_rx_fd(const cdw_rx *rx)
{
	return rx->fd;
}

const cdw_stats *cdw_rx_stats(const cdw_rx *rx)
{
	return cdw_reasm_stats(rx->r);
}

static bool wanted(const char *channel, void *u)
{
	const cdw_rx *rx = u;
	for (int i = 0; i < rx->nsubs; i++)
		if (rx->subs[i].all || !strcmp(rx->subs[i].name, channel))
			return true;
	return false;
}

int cdw_rx_handle(cdw_rx *rx)
{
	int delivered = 0;
	for (int k = 0; k < rx->batch; k++) {
		struct sockaddr_in from;
		union {
			char b[CMSG_SPACE(sizeof(struct timeval))];
			struct cmsghdr align;
		} ctl;
		struct iovec iov = { rx->buf, sizeof rx->buf };
		struct msghdr mh = { .msg_name = &from, .msg_namelen = sizeof from, .msg_iov = &iov, .msg_iovlen = 1,
				     .msg_control = ctl.b, .msg_controllen = sizeof ctl.b };
		ssize_t n = recvmsg(rx->fd, &mh, MSG_DONTWAIT);
		if (n < 0) {
			if (errno == EAGAIN || errno == EWOULDBLOCK)
				break;
			if (errno == EINTR)
				continue;
			return -errno;
		}
		int64_t t = 0;
		for (struct cmsghdr *c = CMSG_FIRSTHDR(&mh); c; c = CMSG_NXTHDR(&mh, c))
			if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP &&
			    c->cmsg_len >= CMSG_LEN(sizeof(struct timeval))) {
				struct timeval tv;
				memcpy(&tv, CMSG_DATA(c), sizeof tv);
				t = (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
			}
		if (!t)
			t = now_utime();
		/* A datagram cut by the buffer is not whole: the header's lengths would lie. */
		size_t len = (mh.msg_flags & MSG_TRUNC) ? 0 : (size_t)n;
		cdw_msg m;
		if (cdw_reasm_feed(rx->r, rx->buf, len, ntohl(from.sin_addr.s_addr), ntohs(from.sin_port), t, wanted, rx,
				   &m) == 1) {
			for (int i = 0; i < rx->nsubs; i++)
				if (rx->subs[i].all || !strcmp(rx->subs[i].name, m.channel))
					rx->subs[i].h(&m, rx->subs[i].user);
			delivered++;
		}
	}
	/* A message whose fragments stopped coming is given up after a second. */
	int64_t now = now_utime();
	if (now - rx->last_expire > 100000) {
		cdw_reasm_expire(rx->r, now, 1000000);
		rx->last_expire = now;
	}
	return delivered;
}

int cdw_rx_handle_timeout(cdw_rx *rx, int timeout_ms)
{
	struct pollfd p = { .fd = rx->fd, .events = POLLIN };
	int n = poll(&p, 1, timeout_ms);
	if (n < 0)
		return errno == EINTR ? 0 : -errno;
	if (n == 0)
		return 0;
	return cdw_rx_handle(rx);
}
