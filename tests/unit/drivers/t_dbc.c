/* DBC reader and codec against hand-computed bit layouts; errors with
 * file:line.  (Independent cross-checks with cantools: t_external.c.) */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/dbc.h"
#include "suites.h"

static const char *TEST_DBC =
    "VERSION \"\"\n"
    "\n"
    "NS_ :\n"
    "\tCM_\n"
    "\tBA_DEF_\n"
    "\n"
    "BS_:\n"
    "\n"
    "BU_: N1 N2\n"
    "\n"
    "BO_ 100 INTEL: 8 N1\n"
    " SG_ A : 4|12@1+ (1,0) [0|4095] \"\" N2\n"
    " SG_ B : 16|16@1- (0.5,10) [-100|100] \"rad\" N2,N1\n"
    " SG_ C : 63|1@1+ (1,0) [0|1] \"\" N2\n"
    "\n"
    "BO_ 200 MOTO: 8 N1\n"
    " SG_ M16 : 7|16@0+ (1,0) [0|0] \"\" N2\n"
    " SG_ M8 : 20|8@0- (1,0) [0|0] \"\" N2\n"
    "\n"
    "BO_ 2147483948 EXT: 4 N1\n"
    " SG_ X : 0|32@1+ (1,0) [0|0] \"\" N2\n"
    "\n"
    "BO_ 300 MUXED: 8 N1\n"
    " SG_ SEL M : 0|8@1+ (1,0) [0|0] \"\" N2\n"
    " SG_ P m0 : 8|16@1+ (1,0) [0|0] \"\" N2\n"
    " SG_ Q m1 : 8|16@1- (0.1,0) [0|0] \"\" N2\n"
    "\n"
    "BO_ 400 FDMSG: 24 N1\n"
    " SG_ F : 128|32@1- (1,0) [0|0] \"\" N2\n"
    " SG_ D : 0|64@1- (1,0) [0|0] \"\" N2\n"
    "\n"
    "BO_ 401 FLT: 8 N1\n"
    " SG_ FL : 0|32@1- (2,1) [0|0] \"\" N2\n"
    "\n"
    "BO_ 402 SMALLFD: 8 N1\n"
    " SG_ S : 0|8@1+ (1,0) [0|0] \"\" N2\n"
    "\n"
    "BO_TX_BU_ 100 : N1,N2;\n"
    "CM_ SG_ 100 A \"a comment; with a semicolon\n"
    "spanning lines\";\n"
    "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n"
    "BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"StandardCAN_FD\";\n"
    "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n"
    "BA_ \"GenMsgCycleTime\" BO_ 100 10;\n"
    "BA_ \"VFrameFormat\" BO_ 402 2;\n"
    "VAL_ 100 C 0 \"off\" 1 \"on\" ;\n"
    "SIG_VALTYPE_ 401 FL : 1;\n";

static cd_dbc db;

static void load(void)
{
	char err[256];
	int rc = cd_dbc_parse(&db, TEST_DBC, strlen(TEST_DBC), "test.dbc", err, sizeof err);
	ck_assert_msg(rc == 0, "parse failed: %s", err);
}

static void unload(void) { cd_dbc_free(&db); }

static const cd_dbc_signal *sig(const char *msg, const char *name)
{
	const cd_dbc_message *m = cd_dbc_find_message(&db, msg);
	ck_assert_ptr_nonnull(m);
	const cd_dbc_signal *s = cd_dbc_find_signal(&db, m, name);
	ck_assert_ptr_nonnull(s);
	return s;
}

START_TEST(structure)
{
	ck_assert_uint_eq(db.n_messages, 7);
	const cd_dbc_message *m = cd_dbc_find(&db, 0x12C, true);
	ck_assert_ptr_nonnull(m);
	ck_assert_str_eq(m->name, "EXT");
	/* 0x12C == 300: the standard id 300 is a different message (MUXED) */
	ck_assert_ptr_nonnull(cd_dbc_find(&db, 300, false));
	ck_assert_str_eq(cd_dbc_find(&db, 300, false)->name, "MUXED");
	ck_assert(cd_dbc_find_message(&db, "FDMSG")->fd);
	ck_assert(cd_dbc_find_message(&db, "SMALLFD")->fd);   /* VFrameFormat */
	ck_assert(!cd_dbc_find_message(&db, "INTEL")->fd);
	ck_assert_str_eq(sig("INTEL", "B")->unit, "rad");
	ck_assert(sig("INTEL", "B")->is_signed);
	ck_assert_uint_eq(sig("FLT", "FL")->val_type, CD_VAL_FLOAT32);
	ck_assert_int_eq(cd_dbc_find_message(&db, "MUXED")->mux_switch, 0);
	ck_assert_uint_eq(sig("MUXED", "Q")->mux_value, 1);
}
END_TEST

START_TEST(intel_by_hand)
{
	const uint8_t d[8] = {0x5A, 0xC3, 0x38, 0xFF, 0, 0, 0, 0x80};
	double v;
	ck_assert_int_eq(cd_signal_decode(sig("INTEL", "A"), d, 8, &v), 0);
	ck_assert(v == 0xC35); /* bits 4..15: high nibble of byte 0, then byte 1 */
	ck_assert_int_eq(cd_signal_decode(sig("INTEL", "B"), d, 8, &v), 0);
	ck_assert(v == -200 * 0.5 + 10);
	ck_assert_int_eq(cd_signal_decode(sig("INTEL", "C"), d, 8, &v), 0);
	ck_assert(v == 1);
	/* Out of range: raw 0x1234 -> 2340 rad > 100. */
	const uint8_t e[8] = {0, 0, 0x34, 0x12, 0, 0, 0, 0};
	ck_assert_int_eq(cd_signal_decode(sig("INTEL", "B"), e, 8, &v), -ERANGE);
	ck_assert(v == 0x1234 * 0.5 + 10);
	/* A 7-byte buffer cannot hold C. */
	ck_assert_int_eq(cd_signal_decode(sig("INTEL", "C"), d, 7, &v), -EMSGSIZE);
}
END_TEST

START_TEST(motorola_by_hand)
{
	/* M16: bytes 0..1 big-endian.  M8: MSB at byte 2 bit 4 -> byte2 bits 4..0
	 * then byte3 bits 7..5: 10110 101 = 0xB5 = -75 signed. */
	const uint8_t d[8] = {0x12, 0x34, 0x16, 0xA0, 0, 0, 0, 0};
	double v;
	ck_assert_int_eq(cd_signal_decode(sig("MOTO", "M16"), d, 8, &v), 0);
	ck_assert(v == 0x1234);
	ck_assert_int_eq(cd_signal_decode(sig("MOTO", "M8"), d, 8, &v), 0);
	ck_assert(v == -75);
	uint8_t out[8] = {0};
	ck_assert_int_eq(cd_signal_encode(sig("MOTO", "M8"), -75, out, 8), 0);
	ck_assert_uint_eq(out[2], 0x16);
	ck_assert_uint_eq(out[3], 0xA0);
	ck_assert_uint_eq(out[1], 0);
	ck_assert_uint_eq(out[4], 0);
}
END_TEST

START_TEST(encode_by_hand)
{
	const cd_dbc_message *m = cd_dbc_find_message(&db, "INTEL");
	double v[3] = {0xC35, -90, 1};
	cd_frame f;
	ck_assert_int_eq(cd_dbc_encode(m, &db, v, false, &f), 0);
	const uint8_t want[8] = {0x50, 0xC3, 0x38, 0xFF, 0, 0, 0, 0x80};
	ck_assert_int_eq(memcmp(f.data, want, 8), 0);
	ck_assert_uint_eq(f.len, 8);
	ck_assert_uint_eq(f.flags, 0);
	/* Too large for 12 bits / negative for unsigned / not finite. */
	uint8_t d[8] = {0};
	ck_assert_int_eq(cd_signal_encode(sig("INTEL", "A"), 4096, d, 8), -ERANGE);
	ck_assert_int_eq(cd_signal_encode(sig("INTEL", "A"), -1, d, 8), -ERANGE);
	ck_assert_int_eq(cd_signal_encode(sig("INTEL", "A"), NAN, d, 8), -ERANGE);
	ck_assert_int_eq(cd_signal_encode(sig("INTEL", "B"), 10 + 0.5 * 32767, d, 8), 0);
	ck_assert_int_eq(cd_signal_encode(sig("INTEL", "B"), 10 + 0.5 * 32768, d, 8), -ERANGE);
}
END_TEST

START_TEST(ext_fd_float_mux)
{
	double v[4];
	uint8_t st[4];
	cd_frame f;
	memset(&f, 0, sizeof f);
	/* EXT */
	f.flags = CD_FRAME_EFF;
	f.id = 0x12C;
	f.len = 4;
	f.data[0] = 0x12, f.data[1] = 0x34, f.data[2] = 0x56, f.data[3] = 0x78;
	const cd_dbc_message *m = cd_dbc_find(&db, f.id, true);
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), 1);
	ck_assert(v[0] == 0x78563412);
	/* FD, 64-bit signed and a field beyond byte 8 */
	memset(&f, 0, sizeof f);
	f.flags = CD_FRAME_FD;
	f.id = 400;
	f.len = 24;
	memset(f.data, 0xFF, 8);
	f.data[16] = 0xFE, f.data[17] = 0xFF, f.data[18] = 0xFF, f.data[19] = 0x7F;
	m = cd_dbc_find(&db, 400, false);
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), 2);
	ck_assert(v[0] == 0x7FFFFFFE);
	ck_assert(v[1] == -1);
	f.len = 20; /* truncated */
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), -EMSGSIZE);
	f.len = 24;
	f.flags = 0; /* classic frame for an FD message */
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), -EPROTO);
	/* float32 1.5 (0x3FC00000), factor 2, offset 1 -> 4 */
	memset(&f, 0, sizeof f);
	f.id = 401;
	f.len = 8;
	f.data[2] = 0xC0, f.data[3] = 0x3F;
	m = cd_dbc_find(&db, 401, false);
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), 1);
	ck_assert(v[0] == 4.0);
	/* multiplexed: SEL = 1 selects Q (signed, 0.1) */
	memset(&f, 0, sizeof f);
	f.id = 300;
	f.len = 8;
	f.data[0] = 1, f.data[1] = 0xF6, f.data[2] = 0xFF;
	m = cd_dbc_find(&db, 300, false);
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), 2);
	ck_assert_uint_eq(st[0], CD_SIG_PRESENT);
	ck_assert_uint_eq(st[1], 0);
	ck_assert_uint_eq(st[2], CD_SIG_PRESENT);
	ck_assert(fabs(v[2] - -1.0) < 1e-15);
	f.data[0] = 0; /* selects P, unsigned */
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), 2);
	ck_assert_uint_eq(st[1], CD_SIG_PRESENT);
	ck_assert_uint_eq(st[2], 0);
	ck_assert(v[1] == 0xFFF6);
	/* RTR frames carry no signals */
	f.flags = CD_FRAME_RTR;
	ck_assert_int_eq(cd_dbc_decode(m, &db, &f, v, st, NULL), -EPROTO);
}
END_TEST

typedef struct bad_case {
	const char *text;
	const char *want; /* expected start of the message */
} bad_case;

static const bad_case bad[] = {
    {"BO_ 1 A: 8 N\n SG_ x : 0|8@2+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:2: expected byte order 0 (Motorola) or 1 (Intel), got '2+'"},
    {"BO_ 1 A: 2 N\n SG_ x : 10|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:2: signal 'x': bits 10..17 lie outside the 2-byte message 'A'"},
    {"BO_ 1 A: 8 N\n\nBO_ 1 B: 8 N\n", "bad.dbc:3: message 'B': id 1 already used by 'A' (line 1)"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (1,0 [0|0] \"\" N\n",
     "bad.dbc:2: expected ')' after the offset, got '[0|0]'"},
    {"VERSION \"\"\n SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: SG_ before any BO_ message"},
    {"BO_ 1 A: 8 N\n\nCM_ \"no end\"\n", "bad.dbc:3: expected ';' ending the CM_ statement"},
    {"BO_ 1 A: 8 N\nhello world\n", "bad.dbc:2: expected a DBC keyword"},
    {"\n\nBO_ 1 A: 10 N\n", "bad.dbc:3: message 'A': length 10 is not a CAN FD length"},
    {"BO_ 1 A: 8 N\n SG_ x m1 : 0|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:2: signal 'x' is multiplexed (m1) but message 'A' has no M switch"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (0,0) [0|0] \"\" N\n", "bad.dbc:2: signal 'x': factor must not be 0"},
    {"BO_ 1 A: 8 N\n SG_ x : 56|16@0+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:2: signal 'x': bits 63..78 lie outside"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|65@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: signal 'x': length 65 bits"},
    {"BO_ 4096 A: 8 N\n", "bad.dbc:1: message 'A': standard id 4096 exceeds 0x7FF"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ x : 8|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:3: signal 'x' already defined in message 'A' (line 2)"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|16@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 1 x : 1;\n",
     "bad.dbc:2: signal 'x': float signals have 32 bits, got 16"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (1,0) [5|1] \"\" N\n", "bad.dbc:2: signal 'x': minimum 5 above maximum 1"},
    {"BO_ 1 A: 8 N\n SG_ x M : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ y m1M : 8|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:3: signal 'y': extended multiplexing"},
    {"BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (1,0) [0|0] \"unterminated\n", "bad.dbc:2: unterminated string (unit)"},
};

START_TEST(errors_name_file_and_line)
{
	const bad_case *c = &bad[_i];
	cd_dbc d;
	char err[256];
	int rc = cd_dbc_parse(&d, c->text, strlen(c->text), "bad.dbc", err, sizeof err);
	ck_assert_int_eq(rc, -EINVAL);
	ck_assert_msg(strncmp(err, c->want, strlen(c->want)) == 0, "case %d: got \"%s\", want \"%s...\"", _i,
	              err, c->want);
	ck_assert_uint_eq(d.n_messages, 0);
	ck_assert_ptr_null(d.messages);
}
END_TEST

START_TEST(crlf_and_long_unit)
{
	/* The same database with Windows line ends reads the same. */
	size_t n = strlen(TEST_DBC);
	char *crlf = malloc(2 * n + 1), *q = crlf;
	for (size_t k = 0; k < n; k++) {
		if (TEST_DBC[k] == '\n')
			*q++ = '\r';
		*q++ = TEST_DBC[k];
	}
	cd_dbc d;
	char err[256];
	ck_assert_msg(cd_dbc_parse(&d, crlf, (size_t)(q - crlf), "crlf.dbc", err, sizeof err) == 0, "%s", err);
	free(crlf);
	ck_assert_uint_eq(d.n_messages, 7);
	ck_assert_uint_eq(d.n_signals, 13);
	const cd_dbc_message *m = cd_dbc_find_message(&d, "INTEL");
	ck_assert_str_eq(cd_dbc_find_signal(&d, m, "B")->unit, "rad");
	cd_dbc_free(&d);
	const char *lu = "BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (1,0) [0|0] \"abcdefghijklmnopqrstuvwxyz0123\" N\n";
	ck_assert_int_eq(cd_dbc_parse(&d, lu, strlen(lu), "lu.dbc", err, sizeof err), 0);
	ck_assert_str_eq(d.signals[0].unit, "abcdefghijklmnopqrstuvw");
	cd_dbc_free(&d);
}
END_TEST

START_TEST(load_missing_file)
{
	cd_dbc d;
	char err[256];
	ck_assert_int_eq(cd_dbc_load(&d, "/nonexistent/x.dbc", err, sizeof err), -ENOENT);
	ck_assert_ptr_nonnull(strstr(err, "/nonexistent/x.dbc"));
}
END_TEST

START_TEST(rig_dbc_loads)
{
	cd_dbc d;
	char err[256];
	ck_assert_msg(cd_dbc_load(&d, RIG_DBC, err, sizeof err) == 0, "%s", err);
	ck_assert_uint_eq(d.n_messages, 4);
	for (uint32_t k = 0; k < d.n_messages; k++) {
		ck_assert(d.messages[k].fd);
		ck_assert_uint_eq(d.messages[k].len, 32);
	}
	cd_dbc_free(&d);
}
END_TEST

Suite *suite_dbc(void)
{
	Suite *s = suite_create("dbc");
	TCase *tc = tcase_create("codec");
	tcase_add_checked_fixture(tc, load, unload);
	tcase_add_test(tc, structure);
	tcase_add_test(tc, intel_by_hand);
	tcase_add_test(tc, motorola_by_hand);
	tcase_add_test(tc, encode_by_hand);
	tcase_add_test(tc, ext_fd_float_mux);
	suite_add_tcase(s, tc);
	TCase *te = tcase_create("errors");
	tcase_add_loop_test(te, errors_name_file_and_line, 0, (int)(sizeof bad / sizeof bad[0]));
	tcase_add_test(te, load_missing_file);
	tcase_add_test(te, crlf_and_long_unit);
	tcase_add_test(te, rig_dbc_loads);
	suite_add_tcase(s, te);
	return s;
}
