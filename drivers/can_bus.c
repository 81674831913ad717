/* contactd drivers: SocketCAN bus (CAN_RAW).  See can_bus.h for which calls
 * are RT-safe.  Nothing here allocates or prints. */
#include "drivers/can_bus.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <poll.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

_Static_assert(sizeof(struct canfd_frame) <= 72, "raw buffer too small");
_Static_assert(CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)) <= 64,
               "control buffer too small");

static int64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int64_t real_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int cd_clockmap_check(cd_clockmap *m, int64_t now_real, int64_t now_mono)
{
	int64_t off = now_real - now_mono;
	if (!m->valid) {
		m->offset_ns = off;
		m->valid = true;
		return 0;
	}
	int64_t d = off - m->offset_ns;
	if (d > CD_CLOCK_STEP_NS || d < -CD_CLOCK_STEP_NS) {
		m->steps++;
		m->offset_ns = off;
		return 1;
	}
	/* Follow the slow drift (NTP slewing) without calling it a step. */
	m->offset_ns = off;
	return 0;
}

int64_t cd_clockmap_to_mono(cd_clockmap *m, int64_t stamp_real, int64_t now_mono)
{
	int64_t t = stamp_real - m->offset_ns;
	if (t > now_mono) {
		m->future++;
		return now_mono;
	}
	return t;
}

const char *cd_bus_state_name(cd_bus_state s)
{
	switch (s) {
	case CD_BUS_CLOSED:        return "closed";
	case CD_BUS_ERROR_ACTIVE:  return "error-active";
	case CD_BUS_ERROR_WARNING: return "error-warning";
	case CD_BUS_ERROR_PASSIVE: return "error-passive";
	case CD_BUS_OFF:           return "bus-off";
	case CD_BUS_DOWN:          return "down";
	}
	return "?";
}

int cd_bus_init(cd_bus *b, const cd_bus_config *cfg)
{
	size_t l = strnlen(cfg->ifname, CD_IFNAME_MAX);
	if (l == 0 || l >= CD_IFNAME_MAX || cfg->n_ids > CD_BUS_MAX_IDS || cfg->backoff_min_ns < 0 ||
	    cfg->backoff_max_ns < 0 || cfg->rcvbuf_bytes < 0)
		return -EINVAL;
	for (unsigned k = 0; k < cfg->n_ids; k++)
		if (cfg->ids[k] > (cfg->ids_ext[k] ? CD_EFF_MASK : CD_SFF_MASK))
			return -EINVAL;
	memset(b, 0, sizeof *b);
	b->cfg = *cfg;
	if (!b->cfg.backoff_min_ns)
		b->cfg.backoff_min_ns = 10000000;
	if (!b->cfg.backoff_max_ns)
		b->cfg.backoff_max_ns = 1000000000;
	if (b->cfg.backoff_max_ns < b->cfg.backoff_min_ns)
		b->cfg.backoff_max_ns = b->cfg.backoff_min_ns;
	b->sock = -1;
	b->backoff_ns = b->cfg.backoff_min_ns;
	b->stats.state = CD_BUS_CLOSED;
	for (int k = 0; k < CD_BUS_BATCH; k++) {
		b->iov[k].iov_base = b->raw[k];
		b->iov[k].iov_len = sizeof(struct canfd_frame);
		b->msgs[k].msg_hdr.msg_iov = &b->iov[k];
		b->msgs[k].msg_hdr.msg_iovlen = 1;
		b->msgs[k].msg_hdr.msg_control = b->ctrl[k];
		b->msgs[k].msg_hdr.msg_controllen = sizeof b->ctrl[k];
	}
	return 0;
}

static void mark_down(cd_bus *b, int err)
{
	if (b->sock >= 0) {
		close(b->sock);
		b->sock = -1;
	}
	if (b->stats.state != CD_BUS_DOWN)
		b->stats.down_events++;
	b->stats.state = CD_BUS_DOWN;
	b->stats.last_errno = err;
	b->next_try_ns = mono_ns() + b->backoff_ns;
}

/* Interface flags through an existing socket; <0 on error. */
static int link_up(int sock, const char *ifname)
{
	struct ifreq ifr;
	memset(&ifr, 0, sizeof ifr);
	memcpy(ifr.ifr_name, ifname, strnlen(ifname, IFNAMSIZ - 1));
	if (ioctl(sock, SIOCGIFFLAGS, &ifr) < 0)
		return -errno;
	return (ifr.ifr_flags & IFF_UP) ? 1 : 0;
}

static int try_open(cd_bus *b)
{
	int rc, one = 1;
	struct ifreq ifr;
	struct sockaddr_can addr;
	int s = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (s < 0)
		return -errno;

	memset(&ifr, 0, sizeof ifr);
	memcpy(ifr.ifr_name, b->cfg.ifname, strnlen(b->cfg.ifname, IFNAMSIZ - 1));
	if (ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
		rc = -errno;
		goto fail;
	}
	int ifindex = ifr.ifr_ifindex;
	if ((rc = link_up(s, b->cfg.ifname)) < 0)
		goto fail;
	if (rc == 0) {
		rc = -ENETDOWN;
		goto fail;
	}
	if (b->cfg.fd) {
		if (ioctl(s, SIOCGIFMTU, &ifr) < 0) {
			rc = -errno;
			goto fail;
		}
		if (ifr.ifr_mtu != CANFD_MTU) {
			rc = -EOPNOTSUPP;
			goto fail;
		}
		if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one) < 0) {
			rc = -errno;
			goto fail;
		}
	}
	/* Id filters (exact, or under a mask); an empty list receives no data frames. */
	if (!b->cfg.accept_all) {
		struct can_filter flt[CD_BUS_MAX_IDS];
		for (unsigned k = 0; k < b->cfg.n_ids; k++) {
			uint32_t m = b->cfg.id_masks[k];
			if (b->cfg.ids_ext[k]) {
				flt[k].can_id = (b->cfg.ids[k] & (m ? m : CAN_EFF_MASK)) | CAN_EFF_FLAG;
				flt[k].can_mask = (m ? m : CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
			} else {
				flt[k].can_id = b->cfg.ids[k] & (m ? m : CAN_SFF_MASK);
				flt[k].can_mask = (m ? m : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
			}
		}
		if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, b->cfg.n_ids ? flt : NULL,
		               (socklen_t)(b->cfg.n_ids * sizeof flt[0])) < 0) {
			rc = -errno;
			goto fail;
		}
	}
	if (b->cfg.error_frames) {
		can_err_mask_t em = CAN_ERR_MASK;
		if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) < 0) {
			rc = -errno;
			goto fail;
		}
	}
	if (setsockopt(s, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0) {
		rc = -errno;
		goto fail;
	}
	if (setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) {
		rc = -errno;
		goto fail;
	}
	if (b->cfg.rcvbuf_bytes > 0 &&
	    setsockopt(s, SOL_SOCKET, SO_RCVBUF, &b->cfg.rcvbuf_bytes, sizeof b->cfg.rcvbuf_bytes) < 0) {
		rc = -errno;
		goto fail;
	}
	memset(&addr, 0, sizeof addr);
	addr.can_family = AF_CAN;
	addr.can_ifindex = ifindex;
	if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
		rc = -errno;
		goto fail;
	}
	b->sock = s;
	b->ifindex = ifindex;
	b->ovfl_last = 0;
	b->stats.state = CD_BUS_ERROR_ACTIVE;
	b->backoff_ns = b->cfg.backoff_min_ns;
	b->next_check_ns = mono_ns() + b->cfg.backoff_min_ns;
	return 0;
fail:
	close(s);
	return rc;
}

int cd_bus_open(cd_bus *b)
{
	if (b->sock >= 0)
		cd_bus_close(b);
	int rc = try_open(b);
	if (rc < 0) {
		b->stats.state = CD_BUS_DOWN;
		b->stats.last_errno = -rc;
		b->next_try_ns = mono_ns() + b->backoff_ns;
	}
	return rc;
}

void cd_bus_close(cd_bus *b)
{
	if (b->sock >= 0)
		close(b->sock);
	b->sock = -1;
	b->stats.state = CD_BUS_CLOSED;
}

/* The socket's drop counter, seen either in a frame's SO_RXQ_OVFL message
 * (its value when that frame was queued) or through SO_MEMINFO (its value
 * now).  A frame queued before the last SO_MEMINFO read carries an older
 * value, so only forward steps count. */
static void add_drops(cd_bus *b, uint32_t now)
{
	int32_t d = (int32_t)(now - b->ovfl_last);
	if (d > 0) {
		b->stats.rx_drops += (uint32_t)d;
		b->ovfl_last = now;
	}
}

int cd_bus_sync_drops(cd_bus *b)
{
	uint32_t mi[SK_MEMINFO_VARS];
	socklen_t l = sizeof mi;
	if (b->sock < 0)
		return -ENOTCONN;
	if (getsockopt(b->sock, SOL_SOCKET, SO_MEMINFO, mi, &l) < 0)
		return -errno;
	if (l < (socklen_t)((SK_MEMINFO_DROPS + 1) * sizeof mi[0]))
		return -EOPNOTSUPP;
	add_drops(b, mi[SK_MEMINFO_DROPS]);
	return 0;
}

static void handle_error_frame(cd_bus *b, const struct can_frame *cf)
{
	canid_t e = cf->can_id & CAN_ERR_MASK;
	cd_bus_stats *st = &b->stats;
	st->err_frames++;
	if (e & CAN_ERR_LOSTARB)
		st->err_lost_arb++;
	if (e & CAN_ERR_PROT)
		st->err_protocol++;
	if (e & CAN_ERR_ACK)
		st->err_ack++;
	if (e & CAN_ERR_CNT) {
		st->tx_err_counter = cf->data[6];
		st->rx_err_counter = cf->data[7];
	}
	if (e & CAN_ERR_CRTL) {
		uint8_t c = cf->data[1];
		if (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW))
			st->err_ctrl_overflow++;
		if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
			st->err_passive++;
			if (st->state != CD_BUS_OFF)
				st->state = CD_BUS_ERROR_PASSIVE;
		} else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
			st->err_warning++;
			if (st->state == CD_BUS_ERROR_ACTIVE)
				st->state = CD_BUS_ERROR_WARNING;
		}
		if (c & CAN_ERR_CRTL_ACTIVE)
			st->state = CD_BUS_ERROR_ACTIVE;
	}
	if (e & CAN_ERR_BUSOFF) {
		if (st->state != CD_BUS_OFF)
			st->err_bus_off++;
		st->state = CD_BUS_OFF;
	}
	if (e & CAN_ERR_RESTARTED) {
		st->err_restarted++;
		st->state = CD_BUS_ERROR_ACTIVE;
	}
}

void cd_bus_clock_hint(cd_bus *b, int64_t now_real, int64_t now_mono)
{
	b->hint_real = now_real;
	b->hint_mono = now_mono;
	b->hint_valid = true;
}

int cd_bus_drain(cd_bus *b, cd_frame *out, int max)
{
	int n = 0;
	if (b->sock < 0 || max <= 0)
		return 0;
	int64_t now_mono = 0, bound = 0;   /* bound: the latest a stamp may map to */
	if (b->cfg.mono_stamps) {
		int64_t r;
		if (b->hint_valid) {
			/* The caller's pair: frames may be stamped up to this
			 * drain's end, so the bound moves by the slack. */
			r = b->hint_real;
			now_mono = b->hint_mono;
			b->hint_valid = false;
			if (cd_clockmap_check(&b->clock, r, now_mono))
				b->stats.clock_steps++;
			bound = now_mono + CD_BUS_HINT_SLACK_NS;
		} else {
			/* Both clocks back to back, monotonic last: a frame the
			 * kernel stamped before this point cannot map after
			 * now_mono. */
			r = real_ns();
			now_mono = mono_ns();
			if (cd_clockmap_check(&b->clock, r, now_mono))
				b->stats.clock_steps++;
			bound = now_mono;
		}
	}
	while (n < max) {
		unsigned want = (unsigned)(max - n) < CD_BUS_BATCH ? (unsigned)(max - n) : CD_BUS_BATCH;
		for (unsigned k = 0; k < want; k++)
			b->msgs[k].msg_hdr.msg_controllen = sizeof b->ctrl[k];
		int r = recvmmsg(b->sock, b->msgs, want, MSG_DONTWAIT, NULL);
		if (r < 0) {
			int e = errno;
			if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR)
				break;
			if (e == ENETDOWN || e == ENODEV || e == ENXIO) {
				mark_down(b, e);
				return n ? n : -ENETDOWN; /* frames already taken stay valid */
			}
			b->stats.last_errno = e;
			break;
		}
		for (int k = 0; k < r; k++) {
			struct msghdr *h = &b->msgs[k].msg_hdr;
			unsigned len = b->msgs[k].msg_len;
			int64_t t = 0;
			for (struct cmsghdr *c = CMSG_FIRSTHDR(h); c; c = CMSG_NXTHDR(h, c)) {
				if (c->cmsg_level != SOL_SOCKET)
					continue;
				if (c->cmsg_type == SCM_TIMESTAMPNS) {
					struct timespec ts;
					memcpy(&ts, CMSG_DATA(c), sizeof ts);
					t = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
				} else if (c->cmsg_type == SO_RXQ_OVFL) {
					uint32_t ov;
					memcpy(&ov, CMSG_DATA(c), sizeof ov);
					add_drops(b, ov);
				}
			}
			const struct canfd_frame *cf = (const struct canfd_frame *)b->raw[k];
			if (len != CAN_MTU && len != CANFD_MTU) {
				b->stats.rx_bad++;
				continue;
			}
			if (cf->can_id & CAN_ERR_FLAG) {
				handle_error_frame(b, (const struct can_frame *)cf);
				continue;
			}
			/* A data frame after a bus-off report, with no restart between:
			 * the report was not the controller's. Not believed. */
			if (b->stats.state == CD_BUS_OFF) {
				b->stats.err_bus_off_refuted++;
				b->stats.state = CD_BUS_ERROR_ACTIVE;
			}
			cd_frame *f = &out[n++];
			if (b->cfg.mono_stamps) {
				uint64_t fut = b->clock.future;
				f->t_ns = t ? cd_clockmap_to_mono(&b->clock, t, bound) : now_mono;
				b->stats.future_stamps += b->clock.future - fut;
			} else {
				f->t_ns = t ? t : real_ns();
			}
			f->bus = b->cfg.bus_index;
			f->_pad = 0;
			f->flags = 0;
			if (cf->can_id & CAN_EFF_FLAG) {
				f->flags |= CD_FRAME_EFF;
				f->id = cf->can_id & CAN_EFF_MASK;
			} else {
				f->id = cf->can_id & CAN_SFF_MASK;
			}
			if (len == CANFD_MTU) {
				f->flags |= CD_FRAME_FD;
				if (cf->flags & CANFD_BRS)
					f->flags |= CD_FRAME_BRS;
				if (cf->flags & CANFD_ESI)
					f->flags |= CD_FRAME_ESI;
				f->len = cf->len > 64 ? 64 : cf->len;
			} else {
				f->len = cf->len > 8 ? 8 : cf->len;
				if (cf->can_id & CAN_RTR_FLAG)
					f->flags |= CD_FRAME_RTR;
			}
			if (!(f->flags & CD_FRAME_RTR))
				memcpy(f->data, cf->data, f->len);
			b->stats.rx_frames++;
			b->stats.rx_bytes += f->len;
		}
		if ((unsigned)r < want)
			break;
	}
	return n;
}

int cd_bus_send(cd_bus *b, const cd_frame *f)
{
	struct canfd_frame cf;
	size_t mtu;
	if (b->sock < 0) {
		b->stats.tx_unsent++;
		return -ENOTCONN;
	}
	bool fd = f->flags & CD_FRAME_FD;
	if (!cd_frame_valid(f) || (fd && !b->cfg.fd) || (f->flags & CD_FRAME_ERR)) {
		b->stats.tx_unsent++;
		return -EINVAL;
	}
	memset(&cf, 0, sizeof cf);
	cf.can_id = f->id | ((f->flags & CD_FRAME_EFF) ? CAN_EFF_FLAG : 0) |
	            ((f->flags & CD_FRAME_RTR) ? CAN_RTR_FLAG : 0);
	cf.len = f->len;
	if (fd) {
		cf.flags = (uint8_t)(((f->flags & CD_FRAME_BRS) ? CANFD_BRS : 0) |
		                     ((f->flags & CD_FRAME_ESI) ? CANFD_ESI : 0));
		mtu = CANFD_MTU;
	} else {
		mtu = CAN_MTU;
	}
	if (!(f->flags & CD_FRAME_RTR))
		memcpy(cf.data, f->data, f->len);
	ssize_t r = send(b->sock, &cf, mtu, MSG_DONTWAIT);
	if (r == (ssize_t)mtu) {
		b->stats.tx_frames++;
		b->stats.tx_bytes += f->len;
		return 0;
	}
	int e = r < 0 ? errno : EIO;
	b->stats.tx_unsent++;
	if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK) {
		b->stats.tx_enobufs++;
		return -e;
	}
	if (e == ENETDOWN || e == ENODEV || e == ENXIO) {
		mark_down(b, e);
		return -ENETDOWN;
	}
	b->stats.last_errno = e;
	return -e;
}

int cd_bus_send_blocking(cd_bus *b, const cd_frame *f, int64_t timeout_ns)
{
	int64_t deadline = mono_ns() + (timeout_ns < 0 ? 0 : timeout_ns);
	for (;;) {
		int rc = cd_bus_send(b, f);
		if (rc != -ENOBUFS && rc != -EAGAIN)
			return rc;
		/* Not unsent yet: only the final failure counts. */
		b->stats.tx_unsent--;
		b->stats.tx_enobufs--;
		int64_t now = mono_ns();
		if (now >= deadline) {
			b->stats.tx_unsent++;
			b->stats.tx_enobufs++;
			return -ETIMEDOUT;
		}
		/* POLLOUT covers a full socket buffer; a full device queue (ENOBUFS)
		 * does not wake poll, so wait at most 200 us between tries. */
		struct pollfd pfd = {.fd = b->sock, .events = POLLOUT};
		int64_t left = deadline - now;
		int ms = left > 1000000 ? 1 : 0;
		if (poll(&pfd, 1, ms) < 0 && errno != EINTR)
			return -errno;
		if (!ms || left < 200000) {
			struct timespec ts = {0, left < 200000 ? left : 200000};
			nanosleep(&ts, NULL);
		}
	}
}

int cd_bus_service(cd_bus *b, int64_t now_mono_ns)
{
	if (b->sock >= 0) {
		if (now_mono_ns < b->next_check_ns)
			return 0;
		b->next_check_ns = now_mono_ns + b->cfg.backoff_min_ns;
		cd_bus_sync_drops(b);
		int up = link_up(b->sock, b->cfg.ifname);
		if (up == 1)
			return 0;
		/* The interface is down, or gone (-ENODEV). */
		mark_down(b, up < 0 ? -up : ENETDOWN);
		return -ENETDOWN;
	}
	if (b->stats.state == CD_BUS_CLOSED)
		return 0; /* never opened or closed on purpose: cd_bus_open is the caller's job */
	if (now_mono_ns < b->next_try_ns)
		return 0;
	b->stats.reopen_attempts++;
	int rc = try_open(b);
	if (rc == 0) {
		b->stats.reopens++;
		return 1;
	}
	b->stats.state = CD_BUS_DOWN;
	b->stats.last_errno = -rc;
	b->backoff_ns *= 2;
	if (b->backoff_ns > b->cfg.backoff_max_ns)
		b->backoff_ns = b->cfg.backoff_max_ns;
	b->next_try_ns = now_mono_ns + b->backoff_ns;
	return rc;
}
