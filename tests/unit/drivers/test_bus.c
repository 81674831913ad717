/* cd_bus without CAN: an AF_UNIX datagram socketpair stands in for the bound
 * CAN_RAW socket, so the receive path (recvmmsg, timestamps, classic/FD/
 * extended/remote frames, error frames -> bus state and counters) and the
 * transmit path (struct can_frame / canfd_frame layout, counting) are checked
 * on any host.  Real sockets: tests/hil/t_drivers_*.sh. */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "drivers/can_bus.h"
#include "suites.h"

static cd_bus bus;
static int peer;

static void setup(void)
{
	int sp[2];
	ck_assert_int_eq(socketpair(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0, sp), 0);
	int one = 1;
	setsockopt(sp[1], SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	strcpy(c.ifname, "stand0");
	c.fd = true;
	c.bus_index = 3;
	ck_assert_int_eq(cd_bus_init(&bus, &c), 0);
	bus.sock = sp[1];
	bus.stats.state = CD_BUS_ERROR_ACTIVE;
	peer = sp[0];
}

static void teardown(void)
{
	close(peer);
	cd_bus_close(&bus);
}

static void put_classic(canid_t id, uint8_t len, const uint8_t *d)
{
	struct can_frame cf;
	memset(&cf, 0, sizeof cf);
	cf.can_id = id;
	cf.len = len;
	if (d)
		memcpy(cf.data, d, len);
	ck_assert_int_eq(send(peer, &cf, sizeof cf, 0), (int)sizeof cf);
}

START_TEST(rx_kinds)
{
	const uint8_t d[8] = {1, 2, 3, 4, 5, 6, 7, 8};
	put_classic(0x123, 8, d);
	put_classic(0x1ABCDEF0 | CAN_EFF_FLAG, 2, d);
	put_classic(0x7FF | CAN_RTR_FLAG, 4, NULL);
	struct canfd_frame fd;
	memset(&fd, 0, sizeof fd);
	fd.can_id = 0x130;
	fd.len = 32;
	fd.flags = CANFD_BRS;
	for (int k = 0; k < 32; k++)
		fd.data[k] = (uint8_t)k;
	ck_assert_int_eq(send(peer, &fd, sizeof fd, 0), (int)sizeof fd);
	uint8_t junk[5] = {0};
	ck_assert_int_eq(send(peer, junk, sizeof junk, 0), 5); /* not a CAN frame */

	cd_frame out[8];
	int n = cd_bus_drain(&bus, out, 8);
	ck_assert_int_eq(n, 4);
	ck_assert_uint_eq(out[0].id, 0x123);
	ck_assert_uint_eq(out[0].flags, 0);
	ck_assert_uint_eq(out[0].len, 8);
	ck_assert_uint_eq(out[0].data[7], 8);
	ck_assert_uint_eq(out[0].bus, 3);
	ck_assert(out[0].t_ns > 0);
	ck_assert_uint_eq(out[1].id, 0x1ABCDEF0);
	ck_assert_uint_eq(out[1].flags, CD_FRAME_EFF);
	ck_assert_uint_eq(out[2].flags, CD_FRAME_RTR);
	ck_assert_uint_eq(out[2].len, 4);
	ck_assert_uint_eq(out[3].flags, CD_FRAME_FD | CD_FRAME_BRS);
	ck_assert_uint_eq(out[3].len, 32);
	ck_assert_uint_eq(out[3].data[31], 31);
	ck_assert_uint_eq(bus.stats.rx_frames, 4);
	ck_assert_uint_eq(bus.stats.rx_bytes, 8 + 2 + 4 + 32);
	ck_assert_uint_eq(bus.stats.rx_bad, 1);
	ck_assert_int_eq(cd_bus_drain(&bus, out, 8), 0); /* empty: returns at once */
}
END_TEST

START_TEST(rx_bounded)
{
	for (int k = 0; k < 70; k++)
		put_classic((canid_t)k, 1, (const uint8_t *)"x");
	cd_frame out[70];
	ck_assert_int_eq(cd_bus_drain(&bus, out, 5), 5);      /* never more than asked */
	ck_assert_int_eq(cd_bus_drain(&bus, out, 70), 65);    /* several recvmmsg batches */
	ck_assert_uint_eq(out[64].id, 69);
}
END_TEST

START_TEST(error_frames_to_state)
{
	uint8_t d[8] = {0};
	d[1] = CAN_ERR_CRTL_RX_WARNING;
	put_classic(CAN_ERR_FLAG | CAN_ERR_CRTL, 8, d);
	cd_frame out[4];
	ck_assert_int_eq(cd_bus_drain(&bus, out, 4), 0); /* consumed, not returned */
	ck_assert_int_eq(cd_bus_get_state(&bus), CD_BUS_ERROR_WARNING);
	d[1] = CAN_ERR_CRTL_TX_PASSIVE;
	d[6] = 130, d[7] = 7;
	put_classic(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT, 8, d);
	cd_bus_drain(&bus, out, 4);
	ck_assert_int_eq(cd_bus_get_state(&bus), CD_BUS_ERROR_PASSIVE);
	ck_assert_uint_eq(bus.stats.tx_err_counter, 130);
	ck_assert_uint_eq(bus.stats.rx_err_counter, 7);
	memset(d, 0, sizeof d);
	put_classic(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, d);
	put_classic(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, d);
	cd_bus_drain(&bus, out, 4);
	ck_assert_int_eq(cd_bus_get_state(&bus), CD_BUS_OFF);
	ck_assert_uint_eq(bus.stats.err_bus_off, 1); /* one transition */
	put_classic(CAN_ERR_FLAG | CAN_ERR_PROT | CAN_ERR_LOSTARB | CAN_ERR_ACK, 8, d);
	put_classic(CAN_ERR_FLAG | CAN_ERR_RESTARTED, 8, d);
	cd_bus_drain(&bus, out, 4);
	ck_assert_int_eq(cd_bus_get_state(&bus), CD_BUS_ERROR_ACTIVE);
	ck_assert_uint_eq(bus.stats.err_frames, 6);
	ck_assert_uint_eq(bus.stats.err_protocol, 1);
	ck_assert_uint_eq(bus.stats.err_lost_arb, 1);
	ck_assert_uint_eq(bus.stats.err_ack, 1);
	ck_assert_uint_eq(bus.stats.err_restarted, 1);
	ck_assert_uint_eq(bus.stats.err_warning, 1);
	ck_assert_uint_eq(bus.stats.err_passive, 1);
	ck_assert_str_eq(cd_bus_state_name(CD_BUS_OFF), "bus-off");
}
END_TEST

START_TEST(tx_layout_and_counting)
{
	cd_frame f;
	memset(&f, 0, sizeof f);
	f.id = 0x1ABCDEF0;
	f.flags = CD_FRAME_EFF;
	f.len = 3;
	f.data[0] = 0xAA;
	f.data[2] = 0xCC;
	ck_assert_int_eq(cd_bus_send(&bus, &f), 0);
	struct canfd_frame got;
	ck_assert_int_eq(recv(peer, &got, sizeof got, 0), (int)CAN_MTU);
	ck_assert_uint_eq(got.can_id, 0x1ABCDEF0 | CAN_EFF_FLAG);
	ck_assert_uint_eq(got.len, 3);
	ck_assert_uint_eq(got.data[2], 0xCC);
	f.flags = CD_FRAME_FD | CD_FRAME_BRS;
	f.id = 0x130;
	f.len = 12;
	ck_assert_int_eq(cd_bus_send(&bus, &f), 0);
	ck_assert_int_eq(recv(peer, &got, sizeof got, 0), (int)CANFD_MTU);
	ck_assert_uint_eq(got.can_id, 0x130);
	ck_assert_uint_eq(got.flags, CANFD_BRS);
	ck_assert_uint_eq(got.len, 12);
	f.len = 13; /* invalid FD length */
	ck_assert_int_eq(cd_bus_send(&bus, &f), -EINVAL);
	ck_assert_uint_eq(bus.stats.tx_frames, 2);
	ck_assert_uint_eq(bus.stats.tx_unsent, 1);
	/* Fill the peer's queue until the kernel refuses: counted, not lost. */
	f.len = 8;
	int rc = 0;
	unsigned sent = 0;
	for (int k = 0; k < 100000 && rc == 0; k++)
		if ((rc = cd_bus_send(&bus, &f)) == 0)
			sent++;
	ck_assert(rc == -EAGAIN || rc == -ENOBUFS);
	ck_assert_uint_eq(bus.stats.tx_enobufs, 1);
	ck_assert_uint_eq(bus.stats.tx_unsent, 2);
	ck_assert_uint_eq(bus.stats.tx_frames, 2 + sent);
	/* The blocking variant times out and counts the frame once. */
	ck_assert_int_eq(cd_bus_send_blocking(&bus, &f, 2000000), -ETIMEDOUT);
	ck_assert_uint_eq(bus.stats.tx_unsent, 3);
	ck_assert_uint_eq(bus.stats.tx_enobufs, 2);
	cd_bus_close(&bus);
	ck_assert_int_eq(cd_bus_send(&bus, &f), -ENOTCONN);
	ck_assert_int_eq(cd_bus_get_state(&bus), CD_BUS_CLOSED);
	ck_assert_int_eq(cd_bus_service(&bus, 0), 0); /* closed on purpose: no reopen */
}
END_TEST

START_TEST(config_checks)
{
	cd_bus b;
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	ck_assert_int_eq(cd_bus_init(&b, &c), -EINVAL); /* empty name */
	strcpy(c.ifname, "can0");
	c.n_ids = 1;
	c.ids[0] = 0x800; /* not an 11-bit id */
	ck_assert_int_eq(cd_bus_init(&b, &c), -EINVAL);
	c.ids_ext[0] = true;
	ck_assert_int_eq(cd_bus_init(&b, &c), 0);
	c.n_ids = CD_BUS_MAX_IDS + 1;
	ck_assert_int_eq(cd_bus_init(&b, &c), -EINVAL);
}
END_TEST

/* A bus that cannot open (no CAN in this kernel, or no such interface) is
 * DOWN, and cd_bus_service retries with doubling back-off up to the cap. */
START_TEST(reopen_backoff)
{
	cd_bus b;
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	strcpy(c.ifname, "cdnosuch0");
	c.backoff_min_ns = 1000000;
	c.backoff_max_ns = 8000000;
	ck_assert_int_eq(cd_bus_init(&b, &c), 0);
	int rc = cd_bus_open(&b);
	ck_assert_msg(rc == -EAFNOSUPPORT || rc == -ENODEV, "open returned %d", rc);
	ck_assert_int_eq(cd_bus_get_state(&b), CD_BUS_DOWN);
	int64_t t = b.next_try_ns;
	ck_assert_int_eq(cd_bus_service(&b, t - 1), 0); /* not yet */
	ck_assert_uint_eq(b.stats.reopen_attempts, 0);
	const int64_t want_gap[6] = {2000000, 4000000, 8000000, 8000000, 8000000, 8000000};
	for (int k = 0; k < 6; k++) {
		ck_assert_int_eq(cd_bus_service(&b, t), rc);
		ck_assert_uint_eq(b.stats.reopen_attempts, (unsigned)k + 1);
		ck_assert(b.next_try_ns - t == want_gap[k]);
		ck_assert_int_eq(cd_bus_service(&b, b.next_try_ns - 1), 0);
		t = b.next_try_ns;
	}
	ck_assert_int_eq(b.stats.last_errno, -rc);
	cd_frame f;
	memset(&f, 0, sizeof f);
	ck_assert_int_eq(cd_bus_send(&b, &f), -ENOTCONN);
	ck_assert_int_eq(cd_bus_drain(&b, &f, 1), 0);
}
END_TEST

static int64_t clk(clockid_t c)
{
	struct timespec t;
	clock_gettime(c, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

/* Monotonic stamps with the caller's clock pair (cd_bus_clock_hint): frames
 * map to their true monotonic time, one stamped after the hint by less than
 * the slack keeps its time, one beyond it is clamped and counted; the hint
 * serves one drain, the next reads the clocks itself. */
START_TEST(rx_mono_stamps_with_hint)
{
	bus.cfg.mono_stamps = true;
	const uint8_t d[8] = {0};
	cd_frame out[4];

	/* Hint after the frame: it maps before the hint, close to the truth. */
	int64_t m0 = clk(CLOCK_MONOTONIC);
	put_classic(0x10, 8, d);
	int64_t m1 = clk(CLOCK_MONOTONIC), r1 = clk(CLOCK_REALTIME);
	cd_bus_clock_hint(&bus, r1, m1);
	ck_assert_int_eq(cd_bus_drain(&bus, out, 4), 1);
	ck_assert_msg(out[0].t_ns >= m0 - 1000000 && out[0].t_ns <= m1, "mapped %lld not in [%lld, %lld]",
		      (long long)out[0].t_ns, (long long)m0, (long long)m1);
	ck_assert_uint_eq(bus.stats.future_stamps, 0);

	/* Hint before the frame (it arrived during the drains): kept as is. */
	int64_t m2 = clk(CLOCK_MONOTONIC), r2 = clk(CLOCK_REALTIME);
	put_classic(0x11, 8, d);
	cd_bus_clock_hint(&bus, r2, m2);
	ck_assert_int_eq(cd_bus_drain(&bus, out, 4), 1);
	ck_assert(out[0].t_ns >= m2 - 1000000 && out[0].t_ns <= clk(CLOCK_MONOTONIC));
	ck_assert_uint_eq(bus.stats.future_stamps, 0);

	/* A hint 20 ms older than the frame: beyond the slack, clamped, counted. */
	int64_t m3 = clk(CLOCK_MONOTONIC), r3 = clk(CLOCK_REALTIME);
	put_classic(0x12, 8, d);
	cd_bus_clock_hint(&bus, r3 - 20000000, m3 - 20000000);
	ck_assert_int_eq(cd_bus_drain(&bus, out, 4), 1);
	ck_assert_int_eq(out[0].t_ns, m3 - 20000000 + CD_BUS_HINT_SLACK_NS);
	ck_assert_uint_eq(bus.stats.future_stamps, 1);
	ck_assert_uint_eq(bus.stats.clock_steps, 0);   /* both clocks moved together */

	/* No hint: the drain reads the clocks; nothing is in the future. */
	put_classic(0x13, 8, d);
	int64_t m4 = clk(CLOCK_MONOTONIC);
	ck_assert_int_eq(cd_bus_drain(&bus, out, 4), 1);
	ck_assert(out[0].t_ns <= clk(CLOCK_MONOTONIC) && out[0].t_ns >= m4 - 1000000);
	ck_assert_uint_eq(bus.stats.future_stamps, 1);
}
END_TEST

Suite *suite_bus(void)
{
	Suite *s = suite_create("bus");
	TCase *tc = tcase_create("socketpair");
	tcase_add_checked_fixture(tc, setup, teardown);
	tcase_add_test(tc, rx_kinds);
	tcase_add_test(tc, rx_bounded);
	tcase_add_test(tc, rx_mono_stamps_with_hint);
	tcase_add_test(tc, error_frames_to_state);
	tcase_add_test(tc, tx_layout_and_counting);
	suite_add_tcase(s, tc);
	TCase *tc2 = tcase_create("config");
	tcase_add_test(tc2, config_checks);
	tcase_add_test(tc2, reopen_backoff);
	suite_add_tcase(s, tc2);
	return s;
}
