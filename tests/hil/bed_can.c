/* Test-bed check for SocketCAN: deliberately independent of drivers/ so the
 * bed is proven before anything is built on it.
 *
 *   bed_can tx IFACE   send the fixed frame set, print each as a candump line
 *   bed_can rx IFACE N receive N frames, print each as a candump line; exits
 *                      non-zero if a frame lacks a kernel timestamp or the
 *                      timestamps are not monotonic and near the wall clock
 *
 * Lines are "IFACE ID#DATA" / "IFACE ID##F DATA" (candump -L without the time),
 * so the shell test can diff sender, receiver and can-utils' candump. */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#ifndef CANFD_FDF
#define CANFD_FDF 0x04
#endif
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#ifndef SO_TIMESTAMPNS
#define SO_TIMESTAMPNS 35
#endif

static int open_can(const char *ifname)
{
	int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
	if (s < 0) {
		fprintf(stderr, "bed_can: socket(PF_CAN): %s\n", strerror(errno));
		return -1;
	}
	int on = 1;
	if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0 ||
	    setsockopt(s, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) {
		fprintf(stderr, "bed_can: setsockopt: %s\n", strerror(errno));
		goto fail;
	}
	struct ifreq ifr;
	memset(&ifr, 0, sizeof ifr);
	snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
	if (ioctl(s, SIOCGIFINDEX, &ifr) < 0) {
		fprintf(stderr, "bed_can: %s: %s\n", ifname, strerror(errno));
		goto fail;
	}
	struct sockaddr_can addr = { .can_family = AF_CAN, .can_ifindex = ifr.ifr_ifindex };
	if (bind(s, (struct sockaddr *)&addr, sizeof addr) < 0) {
		fprintf(stderr, "bed_can: bind %s: %s\n", ifname, strerror(errno));
		goto fail;
	}
	return s;
fail:
	close(s);
	return -1;
}

static void print_frame(const char *ifname, const struct canfd_frame *f, int fd)
{
	if (f->can_id & CAN_EFF_FLAG)
		printf("%s %08X", ifname, f->can_id & CAN_EFF_MASK);
	else
		printf("%s %03X", ifname, f->can_id & CAN_SFF_MASK);
	if (fd) {
		/* FDF marks the frame as FD; receivers see it set by the kernel
		 * whether or not the sender did, so it is printed for every FD frame. */
		printf("##%X", (f->flags & (CANFD_BRS | CANFD_ESI)) | CANFD_FDF);
	} else {
		putchar('#');
		if (f->can_id & CAN_RTR_FLAG) {
			putchar('R');
			goto done;
		}
	}
	for (int i = 0; i < f->len; i++)
		printf("%02X", f->data[i]);
done:
	putchar('\n');
}

/* The fixed set: classic standard/extended/empty/RTR and CAN FD with and
 * without bit-rate switch, up to 64 bytes. Payload bytes follow a simple
 * recurrence so every frame differs. */
enum { NFRAMES = 13 };
static void make_frame(int k, struct canfd_frame *f, int *fd)
{
	static const unsigned char fdlen[] = { 0, 8, 12, 16, 20, 24, 32, 48, 64 };
	memset(f, 0, sizeof *f);
	*fd = k >= 4;
	switch (k) {
	case 0: f->can_id = 0x123; f->len = 8; break;
	case 1: f->can_id = 0x1ABCDEF0 | CAN_EFF_FLAG; f->len = 5; break;
	case 2: f->can_id = 0x7FF; f->len = 0; break;
	case 3: f->can_id = 0x321 | CAN_RTR_FLAG; f->len = 0; break;
	default:
		f->can_id = (k & 1) ? (0x18DA0000u + (unsigned)k) | CAN_EFF_FLAG : 0x100u + (unsigned)k;
		f->len = fdlen[k - 4];
		f->flags = (k % 3 == 0) ? CANFD_BRS : (k % 3 == 1) ? (CANFD_BRS | CANFD_ESI) : 0;
		break;
	}
	for (int i = 0; i < f->len; i++)
		f->data[i] = (unsigned char)(k * 37 + i * 11 + 5);
}

static int do_tx(const char *ifname)
{
	int s = open_can(ifname);
	if (s < 0)
		return 1;
	for (int k = 0; k < NFRAMES; k++) {
		struct canfd_frame f;
		int fd;
		make_frame(k, &f, &fd);
		size_t n = fd ? CANFD_MTU : CAN_MTU;
		if (write(s, &f, n) != (ssize_t)n) {
			fprintf(stderr, "bed_can: write frame %d: %s\n", k, strerror(errno));
			close(s);
			return 1;
		}
		print_frame(ifname, &f, fd);
	}
	close(s);
	return 0;
}

static int do_rx(const char *ifname, int count)
{
	int s = open_can(ifname);
	if (s < 0)
		return 1;
	struct timeval tmo = { .tv_sec = 10 };
	setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tmo, sizeof tmo);
	fprintf(stderr, "bed_can: ready\n");
	fflush(stderr);
	struct timespec last = { 0, 0 };
	int bad = 0;
	for (int k = 0; k < count; k++) {
		struct canfd_frame f;
		char ctrl[CMSG_SPACE(sizeof(struct timespec)) * 2];
		struct iovec iov = { .iov_base = &f, .iov_len = sizeof f };
		struct msghdr msg = { .msg_iov = &iov, .msg_iovlen = 1,
				      .msg_control = ctrl, .msg_controllen = sizeof ctrl };
		ssize_t n = recvmsg(s, &msg, 0);
		if (n < 0) {
			fprintf(stderr, "bed_can: frame %d not received: %s\n", k, strerror(errno));
			close(s);
			return 1;
		}
		struct timespec now, ts = { 0, 0 };
		clock_gettime(CLOCK_REALTIME, &now);
		for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c))
			if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS)
				memcpy(&ts, CMSG_DATA(c), sizeof ts);
		double tsec = ts.tv_sec + ts.tv_nsec * 1e-9;
		double nsec = now.tv_sec + now.tv_nsec * 1e-9;
		if (ts.tv_sec == 0) {
			fprintf(stderr, "bed_can: frame %d has no kernel timestamp\n", k);
			bad = 1;
		} else if (tsec > nsec + 1e-3 || nsec - tsec > 5.0) {
			fprintf(stderr, "bed_can: frame %d timestamp %.6f is not near now %.6f\n", k, tsec, nsec);
			bad = 1;
		} else if (ts.tv_sec < last.tv_sec || (ts.tv_sec == last.tv_sec && ts.tv_nsec < last.tv_nsec)) {
			fprintf(stderr, "bed_can: frame %d timestamp goes backwards\n", k);
			bad = 1;
		}
		last = ts;
		print_frame(ifname, &f, n == CANFD_MTU);
	}
	close(s);
	return bad;
}

int main(int argc, char **argv)
{
	setvbuf(stdout, NULL, _IOLBF, 0);
	if (argc == 3 && !strcmp(argv[1], "tx"))
		return do_tx(argv[2]);
	if (argc == 4 && !strcmp(argv[1], "rx"))
		return do_rx(argv[2], atoi(argv[3]));
	if (argc == 2 && !strcmp(argv[1], "count")) {
		printf("%d\n", NFRAMES);
		return 0;
	}
	fprintf(stderr, "usage: bed_can tx IFACE | rx IFACE N | count\n");
	return 2;
}
