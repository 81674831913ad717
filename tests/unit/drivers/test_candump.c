/* candump log lines: parse, format, errors. */
#include <errno.h>
#include <string.h>

#include "drivers/candump.h"
#include "suites.h"

static int parse(const char *s, cd_candump_rec *r, char *err)
{
	return cd_candump_parse(s, strlen(s), r, err, 160);
}

START_TEST(classic_std)
{
	cd_candump_rec r;
	char err[160];
	ck_assert_int_eq(parse("(1699999999.123456) vcan0 123#DEADBEEF\n", &r, err), 0);
	ck_assert_str_eq(r.iface, "vcan0");
	ck_assert_uint_eq(r.frame.id, 0x123);
	ck_assert_uint_eq(r.frame.flags, 0);
	ck_assert_uint_eq(r.frame.len, 4);
	ck_assert_uint_eq(r.frame.data[0], 0xDE);
	ck_assert_uint_eq(r.frame.data[3], 0xEF);
	ck_assert(r.frame.t_ns == 1699999999123456000LL);
}
END_TEST

START_TEST(extended_and_rtr)
{
	cd_candump_rec r;
	char err[160];
	ck_assert_int_eq(parse("(1.000001) can1 1ABCDEF0#0011", &r, err), 0);
	ck_assert_uint_eq(r.frame.id, 0x1ABCDEF0);
	ck_assert_uint_eq(r.frame.flags, CD_FRAME_EFF);
	ck_assert_uint_eq(r.frame.len, 2);
	/* 8 digits means extended even when the value is small. */
	ck_assert_int_eq(parse("(1.000001) can1 00000123#", &r, err), 0);
	ck_assert_uint_eq(r.frame.flags, CD_FRAME_EFF);
	ck_assert_uint_eq(r.frame.len, 0);
	ck_assert_int_eq(parse("(2.5) vcan0 7FF#R", &r, err), 0);
	ck_assert_uint_eq(r.frame.flags, CD_FRAME_RTR);
	ck_assert_uint_eq(r.frame.len, 0);
	ck_assert(r.frame.t_ns == 2500000000LL);
	ck_assert_int_eq(parse("(2.5) vcan0 7FF#R5", &r, err), 0);
	ck_assert_uint_eq(r.frame.len, 5);
}
END_TEST

START_TEST(fd_flags)
{
	cd_candump_rec r;
	char err[160];
	const char *l = "(0.000000) vcan3 130##300112233445566778899AABB";
	ck_assert_int_eq(parse(l, &r, err), 0);
	ck_assert_uint_eq(r.frame.flags, CD_FRAME_FD | CD_FRAME_BRS | CD_FRAME_ESI);
	ck_assert_uint_eq(r.frame.len, 12);
	ck_assert_uint_eq(r.frame.data[11], 0xBB);
	/* FDF (4) as newer kernels report it is accepted */
	ck_assert_int_eq(parse("(0.0) vcan3 130##5AA", &r, err), 0);
	ck_assert_uint_eq(r.frame.flags, CD_FRAME_FD | CD_FRAME_BRS);
	/* 13 bytes is not an FD length */
	ck_assert_int_eq(parse("(0.0) vcan3 130##100112233445566778899AABBCC", &r, err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err, "FD length"));
}
END_TEST

START_TEST(error_frame_and_skips)
{
	cd_candump_rec r;
	char err[160];
	ck_assert_int_eq(parse("(3.0) vcan0 20000040#0000000000000000", &r, err), 0);
	ck_assert_uint_eq(r.frame.flags, CD_FRAME_ERR);
	ck_assert_uint_eq(r.frame.id, 0x40);
	ck_assert_int_eq(parse("   \n", &r, err), 1);
	ck_assert_int_eq(parse("# comment", &r, err), 1);
	/* Direction marker of newer can-utils. */
	ck_assert_int_eq(parse("(3.0) vcan0 123#11 R", &r, err), 0);
	ck_assert_uint_eq(r.frame.len, 1);
}
END_TEST

START_TEST(errors_name_column)
{
	cd_candump_rec r;
	char err[160];
	ck_assert_int_eq(parse("1.0) vcan0 123#00", &r, err), -EINVAL);
	ck_assert_str_eq(err, "column 1: expected '(' starting the timestamp, got '1'");
	ck_assert_int_eq(parse("(1.0) vcan0 123x00", &r, err), -EINVAL);
	ck_assert_str_eq(err, "column 16: expected '#' after the CAN id, got 'x'");
	ck_assert_int_eq(parse("(1.0) vcan0 123#0", &r, err), -EINVAL);
	ck_assert_str_eq(err, "column 18: expected the second hex digit of a data byte, got end of line");
	ck_assert_int_eq(parse("(1.0) vcan0 123#000102030405060708", &r, err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err, "at most 8 data bytes"));
	ck_assert_int_eq(parse("(1.0) vcan0 80000123#00", &r, err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err, "29-bit"));
	ck_assert_int_eq(parse("(1.0) vcan0 123##800", &r, err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err, "FD flags"));
	ck_assert_int_eq(parse("(1.0) averyveryverylongname 1#00", &r, err), -EINVAL);
	ck_assert_int_eq(parse("(9999999999.0) vcan0 1#00", &r, err), -EINVAL);
	ck_assert_str_eq(err, "column 2: expected seconds below 9223372036, got '9'");
	ck_assert_int_eq(parse("(1.0) vcan0 123#00 junk", &r, err), -EINVAL);
	ck_assert_ptr_nonnull(strstr(err, "end of line"));
}
END_TEST

START_TEST(format_exact)
{
	cd_frame f;
	char buf[CD_CANDUMP_LINE_MAX];
	memset(&f, 0, sizeof f);
	f.t_ns = 1699999999123456789LL;
	f.id = 0x12;
	f.len = 3;
	f.data[0] = 0xA;
	f.data[1] = 0xBC;
	f.data[2] = 0;
	ck_assert_int_eq(cd_candump_format(&f, "vcan0", buf, sizeof buf), 37);
	ck_assert_str_eq(buf, "(1699999999.123456) vcan0 012#0ABC00\n");
	f.flags = CD_FRAME_EFF;
	f.id = 0x1FFFFFFF;
	f.len = 0;
	cd_candump_format(&f, "can1", buf, sizeof buf);
	ck_assert_str_eq(buf, "(1699999999.123456) can1 1FFFFFFF#\n");
	f.flags = CD_FRAME_FD | CD_FRAME_BRS;
	f.id = 0x130;
	f.len = 12;
	memset(f.data, 0x5A, 12);
	cd_candump_format(&f, "vcan3", buf, sizeof buf);
	ck_assert_str_eq(buf, "(1699999999.123456) vcan3 130##15A5A5A5A5A5A5A5A5A5A5A5A\n");
	f.flags = CD_FRAME_RTR;
	f.len = 2;
	cd_candump_format(&f, "vcan0", buf, sizeof buf);
	ck_assert_str_eq(buf, "(1699999999.123456) vcan0 130#R2\n");
	ck_assert_int_eq(cd_candump_format(&f, "vcan0", buf, 10), -ENOSPC);
	f.flags = CD_FRAME_FD;
	f.len = 13;
	ck_assert_int_eq(cd_candump_format(&f, "vcan0", buf, sizeof buf), -EINVAL);
}
END_TEST

START_TEST(roundtrip_all_lengths)
{
	for (int fd = 0; fd < 2; fd++)
		for (int len = 0; len <= 64; len++) {
			if (!cd_len_valid((uint8_t)len, fd))
				continue;
			cd_frame f;
			memset(&f, 0, sizeof f);
			f.t_ns = 12345678000LL + len * 1000;
			f.id = (uint32_t)(0x700 + len);
			f.flags = fd ? (CD_FRAME_FD | (len & 1 ? CD_FRAME_BRS : 0)) : 0;
			f.len = (uint8_t)len;
			for (int k = 0; k < len; k++)
				f.data[k] = (uint8_t)(k * 37 + len);
			char buf[CD_CANDUMP_LINE_MAX], err[160];
			int n = cd_candump_format(&f, "vcan1", buf, sizeof buf);
			ck_assert_int_gt(n, 0);
			cd_candump_rec r;
			ck_assert_int_eq(cd_candump_parse(buf, (size_t)n, &r, err, sizeof err), 0);
			ck_assert_uint_eq(r.frame.id, f.id);
			ck_assert_uint_eq(r.frame.flags, f.flags);
			ck_assert_uint_eq(r.frame.len, f.len);
			ck_assert(r.frame.t_ns == f.t_ns);
			ck_assert_int_eq(memcmp(r.frame.data, f.data, (size_t)len), 0);
		}
}
END_TEST

START_TEST(frame_len_helpers)
{
	ck_assert_uint_eq(cd_dlc_to_len(9, true), 12);
	ck_assert_uint_eq(cd_dlc_to_len(15, true), 64);
	ck_assert_uint_eq(cd_dlc_to_len(15, false), 8);
	ck_assert_uint_eq(cd_len_to_dlc(13, true), 10);
	ck_assert_uint_eq(cd_len_to_dlc(64, true), 15);
	ck_assert_uint_eq(cd_len_to_dlc(9, false), 0xFF);
	ck_assert(cd_len_valid(48, true));
	ck_assert(!cd_len_valid(40, true));
	ck_assert(!cd_len_valid(12, false));
}
END_TEST

Suite *suite_candump(void)
{
	Suite *s = suite_create("candump");
	TCase *tc = tcase_create("core");
	tcase_add_test(tc, classic_std);
	tcase_add_test(tc, extended_and_rtr);
	tcase_add_test(tc, fd_flags);
	tcase_add_test(tc, error_frame_and_skips);
	tcase_add_test(tc, errors_name_column);
	tcase_add_test(tc, format_exact);
	tcase_add_test(tc, roundtrip_all_lengths);
	tcase_add_test(tc, frame_len_helpers);
	suite_add_tcase(s, tc);
	return s;
}
