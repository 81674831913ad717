/* The RT path allocates nothing: malloc/calloc/realloc are counted while the
 * decode, device, candump and bus-load functions run on the rig's traffic. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sys/socket.h>
#include <unistd.h>

#include "drivers/busload.h"
#include "drivers/can_bus.h"
#include "drivers/candump.h"
#include "drivers/devices.h"
#include "tests/common/rig_devset.h"
#include "suites.h"

#include "tests/common/alloc_hooks.h"

static volatile int counting;
static volatile long n_alloc;

#ifdef CD_TEST_SANITIZED
CD_TEST_ALLOC_HOOKS(if (counting) n_alloc++, (void)0)
#else
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);

void *malloc(size_t n)
{
	if (counting)
		n_alloc++;
	return __libc_malloc(n);
}
void *calloc(size_t a, size_t b)
{
	if (counting)
		n_alloc++;
	return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n)
{
	if (counting)
		n_alloc++;
	return __libc_realloc(p, n);
}
#endif

START_TEST(rt_path_allocates_nothing)
{
	cd_dbc db;
	cd_devset *ds;
	char err[256];
	ck_assert_msg(cd_dbc_load(&db, RIG_DBC, err, sizeof err) == 0, "%s", err);
	ck_assert_msg(rig_devset(&db, NULL, &ds, err, sizeof err) == 0, "%s", err);
	cd_frame fr[4];
	for (uint32_t k = 0; k < 4; k++) {
		memset(&fr[k], 0, sizeof fr[k]);
		fr[k].id = db.messages[k].id;
		fr[k].len = 32;
		fr[k].flags = CD_FRAME_FD | CD_FRAME_BRS;
		for (int b = 0; b < 32; b++)
			fr[k].data[b] = (uint8_t)(b * 7 + k);
		fr[k].data[3] = 0; /* keep joint positions inside [-4, 4] rad */
		fr[k].data[5] = 0;
	}
	char line[CD_CANDUMP_LINE_MAX];
	cd_candump_rec rec;
	double vals[16];
	uint8_t st[16];
	n_alloc = 0;
	counting = 1;
	for (int tick = 0; tick < 200; tick++) {
		for (int k = 0; k < 4; k++) {
			fr[k].t_ns = 1000000000LL + tick * 125000LL;
			fr[k].data[0] = (uint8_t)tick;
			cd_devset_feed(ds, &fr[k]);
			cd_dbc_decode(&db.messages[k], &db, &fr[k], vals, st, NULL);
			int n = cd_candump_format(&fr[k], "vcan0", line, sizeof line);
			cd_candump_parse(line, (size_t)n, &rec, err, sizeof err);
		}
		cd_devset_update(ds, 1000000000LL + tick * 125000LL + 50000);
		cd_joint_sample js;
		cd_ft_sample fs;
		cd_devset_joint(ds, 3, &js);
		cd_devset_ft(ds, 2, &fs);
		if (tick == 100)
			cd_devset_ft_tare(ds, 0, 10);
		cd_busload_msg bm;
		cd_busload_from_dbc(&db.messages[0], 8000, &bm);
		(void)cd_busload(&bm, 1, 1e6, 8e6);
	}
	counting = 0;
	ck_assert_int_eq(n_alloc, 0);
	/* The counter does count: a control allocation is seen. */
	counting = 1;
	void *p = malloc(16);
	counting = 0;
	free(p);
	ck_assert_int_eq(n_alloc, 1);
	cd_dev_stats ds_st;
	cd_devset_dev_stats(ds, CD_DEV_FT, 0, &ds_st);
	ck_assert_uint_eq(ds_st.samples, 200);
	ck_assert_uint_eq(ds_st.seq_gaps, 0);
	cd_devset_free(ds);
	cd_dbc_free(&db);
}
END_TEST

START_TEST(bus_drain_send_allocate_nothing)
{
	/* socketpair stand-in for the CAN_RAW socket (see test_bus.c) */
	int sp[2];
	ck_assert_int_eq(socketpair(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0, sp), 0);
	int one = 1;
	setsockopt(sp[1], SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
	static cd_bus b;
	cd_bus_config c;
	memset(&c, 0, sizeof c);
	strcpy(c.ifname, "stand0");
	c.fd = true;
	ck_assert_int_eq(cd_bus_init(&b, &c), 0);
	b.sock = sp[1];
	b.stats.state = CD_BUS_ERROR_ACTIVE;
	uint8_t wire[72] = {0x30, 0x01, 0, 0, 32, 1};
	cd_frame out[8], f;
	memset(&f, 0, sizeof f);
	f.id = 0x130;
	f.len = 32;
	f.flags = CD_FRAME_FD | CD_FRAME_BRS;
	n_alloc = 0;
	counting = 1;
	long got = 0;
	for (int t = 0; t < 500; t++) {
		for (int k = 0; k < 4; k++)
			if (send(sp[0], wire, sizeof wire, 0) != (ssize_t)sizeof wire)
				break;
		got += cd_bus_drain(&b, out, 8);
		cd_bus_send(&b, &f);
		uint8_t sink[72];
		(void)!recv(sp[0], sink, sizeof sink, MSG_DONTWAIT);
		cd_bus_sync_drops(&b);
	}
	counting = 0;
	ck_assert_int_eq(n_alloc, 0);
	ck_assert_int_eq(got, 2000);
	ck_assert_uint_eq(b.stats.tx_frames, 500);
	close(sp[0]);
	cd_bus_close(&b);
}
END_TEST

/* The DBC paths the rig does not take: multiplexed messages (several
 * switches, a cascade), labels, exact value text, encoding. */
START_TEST(dbc_mux_labels_allocate_nothing)
{
	static const char dbc[] = "BO_ 2147483649 EXT: 8 N\n"
	                          " SG_ A M : 0|8@1+ (1,0) [0|0] \"\" N\n"
	                          " SG_ B M : 8|8@1+ (1,0) [0|0] \"\" N\n"
	                          " SG_ a1 m1 : 16|8@1+ (1,0) [0|0] \"\" N\n"
	                          " SG_ c7 m7 : 32|16@1- (0.5,0) [0|0] \"\" N\n"
	                          " SG_ C m2M : 24|8@1+ (1,0) [0|0] \"\" N\n"
	                          " SG_ h : 48|16@1- (1,0) [0|0] \"\" N\n"
	                          "SG_MUL_VAL_ 2147483649 a1 A 1-1, 3-5;\n"
	                          "SG_MUL_VAL_ 2147483649 C A 2-2;\n"
	                          "SG_MUL_VAL_ 2147483649 c7 C 7-7;\n"
	                          "VAL_ 2147483649 A 2 \"cascade\" 4 \"four\";\n";
	cd_dbc db;
	char err[256];
	ck_assert_msg(cd_dbc_parse(&db, dbc, sizeof dbc - 1, "rt.dbc", err, sizeof err) == 0, "%s", err);
	const cd_dbc_message *m = cd_dbc_find(&db, 1, true);
	cd_frame f = {.id = 1, .flags = CD_FRAME_EFF, .len = 8};
	double v[6];
	uint8_t st[6];
	char text[48];
	long decoded = 0, labelled = 0;
	n_alloc = 0;
	counting = 1;
	for (int k = 0; k < 512; k++) {
		f.data[0] = (uint8_t)(k % 6); /* A */
		f.data[3] = (uint8_t)(k % 9); /* C */
		f.data[4] = (uint8_t)k;       /* c7 */
		decoded += cd_dbc_decode(m, &db, &f, v, st, NULL);
		const cd_dbc_signal *s = cd_dbc_signals(&db, m);
		for (uint32_t j = 0; j < m->n_signals; j++) {
			uint64_t raw;
			if (!(st[j] & CD_SIG_PRESENT) || cd_signal_raw(&s[j], f.data, f.len, &raw))
				continue;
			labelled += cd_signal_label(&db, &s[j], raw) != NULL;
			cd_signal_format(&s[j], raw, text, sizeof text);
		}
		cd_frame g;
		cd_dbc_encode(m, &db, v, false, &g);
	}
	counting = 0;
	ck_assert_int_eq(n_alloc, 0);
	/* the paths ran: a1 for A in 1,3..5; the cascade for A == 2, C == 7 */
	ck_assert_int_gt(decoded, 512 * 2);
	ck_assert_int_gt(labelled, 0);
	cd_dbc_free(&db);
}
END_TEST

Suite *suite_rt(void)
{
	Suite *s = suite_create("rt");
	TCase *tc = tcase_create("no-alloc");
	tcase_add_test(tc, rt_path_allocates_nothing);
	tcase_add_test(tc, bus_drain_send_allocate_nothing);
	tcase_add_test(tc, dbc_mux_labels_allocate_nothing);
	suite_add_tcase(s, tc);
	return s;
}
