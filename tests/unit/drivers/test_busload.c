/* Bus load against hand-computed frame lengths (busload.h formulas worked
 * out on paper for each case) and the classic-CAN figures of Davis et al. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "drivers/busload.h"
#include "suites.h"

static void bits(bool ext, bool fd, bool brs, uint8_t len, unsigned nom, unsigned dat)
{
	cd_busload_msg m = {.ext = ext, .fd = fd, .brs = brs, .len = len, .rate_hz = 1};
	unsigned a, b;
	ck_assert_int_eq(cd_frame_bits(&m, &a, &b), 0);
	ck_assert_msg(a == nom && b == dat, "ext %d fd %d brs %d len %u: got %u+%u, want %u+%u", ext, fd, brs,
	              len, a, b, nom, dat);
}

START_TEST(classic_hand)
{
	bits(false, false, false, 8, 135, 0); /* Davis 2007: 135 bits, 8 bytes, 11-bit */
	bits(true, false, false, 8, 160, 0);  /* 29-bit: 54 + 64 + 13 + 29 */
	bits(false, false, false, 0, 55, 0);  /* 34 + 13 + 8 */
	bits(false, false, false, 1, 65, 0);  /* 34 + 8 + 13 + floor(41/4) = 10 */
	cd_busload_msg m = {.len = 9};
	unsigned a, b;
	ck_assert_int_eq(cd_frame_bits(&m, &a, &b), -EINVAL);
}
END_TEST

START_TEST(fd_hand)
{
	/* 32 B, 11-bit: A 17, S_A 4 -> 34 nominal; D 261, S_D 69-4, CRC 21, F 7 -> 358 */
	bits(false, true, true, 32, 34, 358);
	/* 8 B: D 69, S 21, S_D 17, CRC 17, F 6 -> 113 */
	bits(false, true, true, 8, 34, 113);
	/* 64 B, 29-bit: A 36, S_A 8 -> 57; D 517, S 138, S_D 130, CRC 21, F 7 -> 679 */
	bits(true, true, true, 64, 57, 679);
	/* 13 B is sent as 16 B: D 133, S 37, S_D 33, CRC 17, F 6 -> 193 */
	bits(false, true, true, 13, 34, 193);
	/* no bit-rate switch: everything at the nominal rate */
	bits(false, true, false, 32, 392, 0);
}
END_TEST

START_TEST(times_and_load)
{
	cd_busload_msg m = {.fd = true, .brs = true, .len = 32, .rate_hz = 8000};
	double t = cd_frame_time(&m, 1e6, 8e6);
	ck_assert(fabs(t - 78.75e-6) < 1e-12);
	ck_assert(fabs(cd_busload(&m, 1, 1e6, 8e6) - 0.63) < 1e-12);
	ck_assert(fabs(cd_busload(&m, 1, 1e6, 5e6) - (34e-6 + 358 / 5e6) * 8000) < 1e-12);
	cd_busload_msg c = {.len = 8, .rate_hz = 1000};
	ck_assert(fabs(cd_frame_time(&c, 500e3, 0) - 270e-6) < 1e-12);
	cd_busload_msg two[2] = {m, c};
	ck_assert(fabs(cd_busload(two, 2, 1e6, 8e6) - (0.63 + 0.135)) < 1e-12);
	ck_assert(cd_frame_time(&m, 0, 8e6) < 0);
	ck_assert(cd_frame_time(&m, 1e6, 0) < 0);
}
END_TEST

START_TEST(verdicts)
{
	char msg[200];
	ck_assert_int_eq(cd_busload_check("can0", 0.63, 1e6, 8e6, false, msg, sizeof msg), 0);
	ck_assert_str_eq(msg, "bus can0: load 63.0 % (worst case, 1000 kbit/s / 8000 kbit/s)");
	ck_assert_int_eq(cd_busload_check("can0", 0.845, 1e6, 5e6, false, msg, sizeof msg), 1);
	ck_assert_ptr_nonnull(strstr(msg, "above 80 %"));
	ck_assert_int_eq(cd_busload_check("can0", 0.80, 1e6, 5e6, false, msg, sizeof msg), 0);
	ck_assert_int_eq(cd_busload_check("can0", 1.2, 1e6, 5e6, false, msg, sizeof msg), -E2BIG);
	ck_assert_ptr_nonnull(strstr(msg, "above 100 %"));
	ck_assert_int_eq(cd_busload_check("can0", 1.2, 1e6, 5e6, true, msg, sizeof msg), 1);
	ck_assert_ptr_nonnull(strstr(msg, "forced"));
}
END_TEST

START_TEST(rig_layout)
{
	/* Each rig bus carries one 32-byte FD message at 8 kHz. */
	cd_dbc db;
	char err[256];
	ck_assert_msg(cd_dbc_load(&db, RIG_DBC, err, sizeof err) == 0, "%s", err);
	for (uint32_t k = 0; k < db.n_messages; k++) {
		cd_busload_msg m;
		ck_assert_int_eq(cd_busload_from_dbc(&db.messages[k], 8000, &m), 0);
		double l = cd_busload(&m, 1, 1e6, 8e6);
		ck_assert(fabs(l - 0.63) < 1e-12);
		ck_assert_int_eq(cd_busload_verdict(l), CD_LOAD_OK);
		ck_assert_int_eq(cd_busload_verdict(cd_busload(&m, 1, 1e6, 5e6)), CD_LOAD_WARN);
		/* the whole rig on one bus would be far over */
	}
	cd_busload_msg all[4];
	for (int k = 0; k < 4; k++)
		cd_busload_from_dbc(&db.messages[k], 8000, &all[k]);
	ck_assert_int_eq(cd_busload_verdict(cd_busload(all, 4, 1e6, 8e6)), CD_LOAD_OVER);
	cd_dbc_free(&db);
}
END_TEST

Suite *suite_busload(void)
{
	Suite *s = suite_create("busload");
	TCase *tc = tcase_create("core");
	tcase_add_test(tc, classic_hand);
	tcase_add_test(tc, fd_hand);
	tcase_add_test(tc, times_and_load);
	tcase_add_test(tc, verdicts);
	tcase_add_test(tc, rig_layout);
	suite_add_tcase(s, tc);
	return s;
}
