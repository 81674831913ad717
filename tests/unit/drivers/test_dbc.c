/* DBC reader and codec against hand-computed bit layouts and by-hand
 * readings of each construct; errors with file:line and the construct.
 * (Independent cross-checks with cantools, on random databases and a corpus
 * of real ones: test_external.c.) */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/dbc.h"
#include "drivers/devices.h"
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

/* Every layout the codec reads, against a bit-by-bit reading of the DBC's
 * definition: Intel, bit i of the value is frame bit start + i; Motorola,
 * the MSB is at start and each next bit is one lower within the byte, then
 * bit 7 of the next byte (the sawtooth). All starts and lengths that fit a
 * 64-byte frame, signed and unsigned, on random data; read from a 64-byte
 * buffer (whole 8-byte words where they fit) and from one holding just the
 * signal's bytes (byte by byte near its end). */
static uint64_t ref_bits(const uint8_t *d, int order_intel, unsigned start, unsigned len)
{
	uint64_t v = 0;
	unsigned pos = start;
	for (unsigned i = 0; i < len; i++) {
		unsigned bit = (d[pos / 8] >> (pos % 8)) & 1u;
		if (order_intel) {
			v |= (uint64_t)bit << i;
			pos++;
		} else {
			v = (v << 1) | bit;
			pos = pos % 8 == 0 ? pos + 15 : pos - 1;
		}
	}
	return v;
}

START_TEST(every_layout_bit_by_bit)
{
	uint64_t x = 0x243F6A8885A308D3ull;
	uint8_t d[64];
	for (int i = 0; i < 64; i++) {
		x ^= x << 13, x ^= x >> 7, x ^= x << 17;
		d[i] = (uint8_t)(x >> 24);
	}
	static char text[1 << 16];
	int checked = 0;
	for (int intel = 0; intel <= 1; intel++)
		for (unsigned len = 1; len <= 64; len++)
			for (unsigned start = 0; start < 512; start += (len % 7) + 1) {
				/* Bytes the signal covers; skip layouts leaving the frame. */
				unsigned hi;
				if (intel) {
					hi = (start + len - 1) / 8;
				} else {
					unsigned msb_byte = start / 8, bits_first = start % 8 + 1;
					hi = len <= bits_first ? msb_byte : msb_byte + (len - bits_first + 7) / 8;
				}
				if (hi >= 64)
					continue;
				for (int sg = 0; sg <= 1; sg++) {
					int n = snprintf(text, sizeof text,
							 "VERSION \"\"\nBU_: N\nBO_ 1 M: 64 N\n SG_ S : %u|%u@%d%c (1,0) [0|0] \"\" N\n"
							 "BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\","
							 "\"StandardCAN_FD\",\"ExtendedCAN_FD\";\nBA_ \"VFrameFormat\" BO_ 1 2;\n",
							 start, len, intel, sg ? '-' : '+');
					cd_dbc db;
					char err[256];
					ck_assert_msg(cd_dbc_parse(&db, text, (size_t)n, "layout.dbc", err, sizeof err) == 0,
						      "%s", err);
					const cd_dbc_signal *s = cd_dbc_signals(&db, &db.messages[0]);
					uint64_t want = ref_bits(d, intel, start, len);
					if (sg && len < 64 && (want >> (len - 1)) & 1)
						want |= ~0ull << len;
					uint64_t got;
					ck_assert_int_eq(cd_signal_raw(s, d, 64, &got), 0);
					ck_assert_msg(got == want, "%s %u|%u%c: %#llx, expected %#llx", intel ? "intel" : "motorola",
						      start, len, sg ? '-' : '+', (unsigned long long)got,
						      (unsigned long long)want);
					ck_assert_int_eq(cd_signal_raw(s, d, (uint8_t)(hi + 1), &got), 0);
					ck_assert_msg(got == want, "%s %u|%u: %#llx from %u bytes, expected %#llx",
						      intel ? "intel" : "motorola", start, len, (unsigned long long)got, hi + 1,
						      (unsigned long long)want);
					ck_assert_int_eq(cd_signal_raw(s, d, (uint8_t)hi, &got), -EMSGSIZE);
					cd_dbc_free(&db);
					checked++;
				}
			}
	ck_assert_int_gt(checked, 5000);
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

#define BO1 "BO_ 1 A: 8 N\n"
#define SG(x) " SG_ " x " [0|0] \"\" N\n"

static const bad_case bad[] = {
    /* syntax: the line of the token that does not fit, and the statement */
    {BO1 " SG_ x : 0|8@2+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:2: signal 'x': expected byte order 0 (Motorola) or 1 (Intel), got '2'"},
    {BO1 " SG_ x : 0|8@1+ (1,0 [0|0] \"\" N\n", "bad.dbc:2: SG_: expected ')' after the offset, got '['"},
    {"VERSION \"\"\n SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: expected a DBC keyword, got 'SG_'"},
    {BO1 "CM_ \"c\";\n SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:3: expected a DBC keyword, got 'SG_'"},
    {BO1 "\nCM_ \"no end\"\nVAL_ 1 x 1 \"a\";\n", "bad.dbc:4: CM_: expected ';' ending the comment, got 'VAL_'"},
    {BO1 "\nCM_ \"cut off\"\n", "bad.dbc:3: the file ends inside the CM_ statement begun here"},
    {BO1 "hello world\n", "bad.dbc:2: expected a DBC keyword (BO_, SG_, CM_, BA_, VAL_, ...), got 'hello'"},
    {BO1 " SG_ x : 0|8@1+ (.25,0) [0|0] \"\" N\n", "bad.dbc:2: unexpected character '.' in '.25,0)"},
    {"BO_ 1 2017_5: 8 N\n", "bad.dbc:1: BO_: expected message name, got '2017'"},
    {BO1 " SG_ 0_X : 0|8@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: SG_: expected signal name, got '0'"},
    {BO1 "CM_ SG_ 1 \"no signal\";\n", "bad.dbc:2: CM_: expected signal name, got '\"no signal\"'"},
    {BO1 "// a comment at the very end", "bad.dbc:2: a '//' comment must end with a newline"},
    {"BO_ 1 BO_: 8 N\n", "bad.dbc:1: BO_: expected message name, got 'BO_'"},
    {BO1 "SGTYPE_ t : 8@1+ (1,0) [0|0] \"\" 0, x;\n", "bad.dbc:2: SGTYPE_ statements are not supported"},
    {"BS_: 500 : 1,2\n", "bad.dbc:1: BS_: bit timing is not read, got '500'"},
    {"", "bad.dbc:1: expected a DBC statement (VERSION, BO_, ...), got end of file"},
    {"\n// only a comment\n", "bad.dbc:3: expected a DBC statement"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"unterminated\n", "bad.dbc:2: unterminated string"},
    {"BO_ 1 A: 08 N\n", "bad.dbc:1: message 'A': length '08' has a leading zero"},
    {BO1 " SG_ x : 0.0|8@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: expected an integer start bit, got '0.0'"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nVAL_ 1 x 1.5 \"a\";\n", "bad.dbc:3: expected an integer value, got '1.5'"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nSG_MUL_VAL_ 1 x w 3 5;\n",
     "bad.dbc:3: SG_MUL_VAL_: expected a range LOW-HIGH, got '5'"},
    /* what cantools refuses after reading */
    {"\n\nBO_ 4096 A: 8 N\n", "bad.dbc:3: message 'A': standard id 4096 (0x1000) exceeds 11 bits"},
    {"BO_ 4294967295 A: 8 N\n", "bad.dbc:1: message 'A': extended id 0x7FFFFFFF exceeds 29 bits"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nVAL_ 1 y 1 \"on\";\n",
     "bad.dbc:3: VAL_ for signal 'y' of message id 1: no message has that signal"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 2 x : 1;\n",
     "bad.dbc:3: SIG_VALTYPE_ for signal 'x' of message id 2: no message has that signal"},
    {"BO_ 1 VECTOR__INDEPENDENT_SIG_MSG: 0 N\n SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nVAL_ 1 x 1 \"a\";\n",
     "bad.dbc:3: VAL_ for signal 'x' of message id 1: no message has that signal"},
    {BO1 "BA_ \"GenMsgCycleTime\" BO_ 1 10;\n", "bad.dbc:2: BA_: attribute 'GenMsgCycleTime' has no BA_DEF_ definition"},
    {"BA_DEF_ BO_ \"X\" INT 0 10;\n" BO1 "BA_ \"X\" BO_ 1 \"ten\";\n",
     "bad.dbc:3: BA_: expected a finite number for attribute 'X', got '\"ten\"'"},
    {"BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"StandardCAN_FD\";\n" BO1
     "BA_ \"VFrameFormat\" BO_ 1 2;\n",
     "bad.dbc:3: VFrameFormat: value 2 is not one of the 2 values of its definition (line 1)"},
    {"BA_DEF_ \"Baudrate\" STRING ;\n" BO1 "BA_ \"Baudrate\" \"500k\";\n",
     "bad.dbc:3: BA_ \"Baudrate\": expected a finite number, got '\"500k\"'"},
    {"BA_DEF_ \"DBName\" INT 0 9;\n" BO1 "BA_ \"DBName\" 5;\n",
     "bad.dbc:3: BA_ \"DBName\": expected a STRING attribute"},
    {"BA_DEF_ BO_ \"VFrameFormat\" INT 0 15;\n" BO1,
     "bad.dbc:1: VFrameFormat: an INT definition needs a default (BA_DEF_DEF_)"},
    {BO1 " SG_ w M : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ x m : 8|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:3: signal 'x': multiplexer indicator 'm' where the message's one switch 'w' needs mN"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ y : 4|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:3: signals 'x' (line 2) and 'y' overlap in message 'A'"},
    {BO1 " SG_ w M : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ x m1 : 8|8@1+ (1,0) [0|0] \"\" N\n"
         " SG_ y m1 : 12|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:4: signals 'x' (line 3) and 'y' overlap in message 'A'"},
    {"BO_ 1 A: 2 N\n SG_ x : 10|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:2: signal 'x': bits 10..17 lie outside the 2-byte message 'A'"},
    {BO1 " SG_ x : 56|16@0+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: signal 'x': bits 63..78 lie outside"},
    {BO1 " SG_ x : 0|0@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: signal 'x': length 0 is not greater than 0"},
    /* contactd refuses where cantools reads on */
    {BO1 " SG_ x : 0|65@1+ (1,0) [0|0] \"\" N\n", "bad.dbc:2: signal 'x': length 65 bits, expected 1..64"},
    {"BO_ 1 A: 65 N\n", "bad.dbc:1: message 'A': length 65 bytes, expected 0..64"},
    {BO1 "\nBO_ 1 B: 8 N\n", "bad.dbc:3: message 'B': id 1 already used by 'A' (line 1)"},
    {BO1 "BO_ 2 A: 8 N\n", "bad.dbc:2: message name 'A' already used (line 1)"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ x : 8|8@1+ (1,0) [0|0] \"\" N\n",
     "bad.dbc:3: signal 'x' already defined in message 'A' (line 2)"},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 1 x : 1;\n",
     "bad.dbc:2: signal 'x': float signals have 16, 32 or 64 bits, got 8"},
    {BO1 " SG_ w M : 0|32@1+ (1,0) [0|0] \"\" N\n SG_ x m0 : 32|8@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 1 w : 1;\n",
     "bad.dbc:2: signal 'w': a multiplexer switch must be an integer signal"},
    {BO1 " SG_ a M : 0|4@1+ (1,0) [0|0] \"\" N\n SG_ b M : 4|4@1+ (1,0) [0|0] \"\" N\n"
         " SG_ x m0 : 8|8@1+ (1,0) [0|0] \"\" N\nSG_MUL_VAL_ 1 x a 0-0;\nSG_MUL_VAL_ 1 x b 1-1;\n",
     "bad.dbc:5: SG_MUL_VAL_: signal 'x' is selected by both 'b' (line 6) and 'a'"},
    {BO1 " SG_ x : 0|8@1+ (1e999,0) [0|0] \"\" N\n", "bad.dbc:2: factor must be finite, got '1e999'"},
    {"BO_ 1 A234567890123456789012345678901234567890123456789012345678901234: 8 N\n",
     "bad.dbc:1: message name 'A234567890123456789012345678...' is longer than 63 characters"},
};

START_TEST(errors_name_file_and_line)
{
	const bad_case *c = &bad[_i];
	cd_dbc d;
	char err[256];
	int rc = cd_dbc_parse(&d, c->text, strlen(c->text), "bad.dbc", err, sizeof err);
	ck_assert_msg(rc == -EINVAL, "case %d: accepted, want \"%s...\"", _i, c->want);
	ck_assert_msg(strncmp(err, c->want, strlen(c->want)) == 0, "case %d: got \"%s\", want \"%s...\"", _i,
	              err, c->want);
	ck_assert_uint_eq(d.n_messages, 0);
	ck_assert_ptr_null(d.messages);
}
END_TEST

/* Read on as cantools reads them, with one warning per kind. */
typedef struct warn_case {
	const char *text;
	unsigned flags;
	const char *want;  /* "LINE: start of the warning" */
	const char *sig;   /* signal of message A whose flags are checked, or NULL */
	uint8_t sigflags;  /* CD_SIGF_NEVER / CD_SIGF_NO_RANGE expected on it */
} warn_case;

static const warn_case warned[] = {
    {"\n\nBO_ 1 A: 10 N\n", 0, "3: message 'A': 10 bytes is no CAN frame length: its frames cannot be received", NULL, 0},
    {BO1 " SG_ x m1 : 0|8@1+ (1,0) [0|0] \"\" N\n", 0, "2: signal 'x' is marked 'm1' but no switch selects it",
     "x", CD_SIGF_NO_RANGE},
    {BO1 " SG_ x : 0|8@1+ (1,0) [5|1] \"\" N\n", 0, "2: signal 'x': minimum 5 above maximum 1: range not checked",
     "x", CD_SIGF_NO_RANGE},
    {BO1 " SG_ x : 0|8@1+ (0,3) [0|0] \"\" N\n", 0, "2: signal 'x': factor 0", "x", CD_SIGF_NO_RANGE},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 1 x : 3;\n", 0, "3: SIG_VALTYPE_ 3 for signal 'x'",
     "x", CD_SIGF_NO_RANGE},
    {BO1 " SG_ w : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ x m1 : 8|8@1+ (1,0) [0|0] \"\" N\nSG_MUL_VAL_ 1 x w 1-1;\n", 0,
     "4: SG_MUL_VAL_: 'w' selects signal 'x' but is no multiplexer switch", "x", CD_SIGF_NEVER | CD_SIGF_NO_RANGE},
    {BO1 " SG_ x m1 : 8|8@1+ (1,0) [0|0] \"\" N\nSG_MUL_VAL_ 1 x nobody 1-1;\n", 0,
     "3: SG_MUL_VAL_: switch 'nobody' of signal 'x' is not in message 'A'", "x", CD_SIGF_NEVER | CD_SIGF_NO_RANGE},
    {BO1 " SG_ w M : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ x m1 : 8|8@1+ (1,0) [0|0] \"\" N\nSG_MUL_VAL_ 1 y w 1-1;\n", 0,
     "4: SG_MUL_VAL_ for signal 'y' of message 'A' selects nothing", NULL, 0},
    {"BO_ 1 A: 2 N\n SG_ x : 10|8@1+ (1,0) [0|0] \"\" N\n", CD_DBC_LENIENT,
     "2: signal 'x': bits 10..17 lie outside the 2-byte message 'A': never decoded", "x",
     CD_SIGF_NEVER | CD_SIGF_NO_RANGE},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ y : 4|8@1+ (1,0) [0|0] \"\" N\n", CD_DBC_LENIENT,
     "3: signals 'x' and 'y' overlap in message 'A': each is decoded on its own", "y", CD_SIGF_NO_RANGE},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nVAL_ 1 x 1 \"a\"", CD_DBC_LENIENT,
     "3: the VAL_ statement is cut off by the end of the file: ignored", "x", CD_SIGF_NO_RANGE},
    {BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 1 x : 1;\n", CD_DBC_LENIENT,
     "2: signal 'x': a 8-bit float cannot be decoded: never decoded", "x", CD_SIGF_NEVER | CD_SIGF_NO_RANGE},
};

START_TEST(warnings_once_per_kind)
{
	const warn_case *c = &warned[_i];
	cd_dbc d;
	char err[256];
	int rc = cd_dbc_parse_flags(&d, c->text, strlen(c->text), "w.dbc", c->flags, err, sizeof err);
	ck_assert_msg(rc == 0, "case %d: %s", _i, err);
	ck_assert_uint_eq(d.n_warnings, 1);
	char got[256];
	snprintf(got, sizeof got, "%u: %s", d.warnings[0].line, d.warnings[0].text);
	ck_assert_msg(strncmp(got, c->want, strlen(c->want)) == 0, "case %d: got \"%s\", want \"%s...\"", _i, got,
	              c->want);
	if (c->sig) {
		const cd_dbc_signal *s = cd_dbc_find_signal(&d, cd_dbc_find_message(&d, "A"), c->sig);
		ck_assert_ptr_nonnull(s);
		ck_assert_uint_eq(s->flags & (CD_SIGF_NEVER | CD_SIGF_NO_RANGE), c->sigflags);
	}
	cd_dbc_free(&d);
	/* Strict mode refuses what lenient mode warns about. */
	if (c->flags & CD_DBC_LENIENT)
		ck_assert_int_eq(cd_dbc_parse(&d, c->text, strlen(c->text), "w.dbc", err, sizeof err), -EINVAL);
}
END_TEST

static void parse_ok(cd_dbc *d, const char *text)
{
	char err[256];
	ck_assert_msg(cd_dbc_parse(d, text, strlen(text), "t.dbc", err, sizeof err) == 0, "%s", err);
}

START_TEST(warnings_counted_per_file)
{
	const char *t = BO1 " SG_ x : 0|8@1+ (1,0) [5|1] \"\" N\n SG_ y : 8|8@1+ (1,0) [9|2] \"\" N\n"
	                "BO_ 2 B: 8 N\n SG_ z : 0|8@1+ (1,0) [3|2] \"\" N\n";
	cd_dbc d;
	parse_ok(&d, t);
	ck_assert_uint_eq(d.n_warnings, 1);
	ck_assert_uint_eq(d.warnings[0].count, 3);
	ck_assert_uint_eq(d.warnings[0].line, 2);
	cd_dbc_free(&d);
}
END_TEST

/* Extended multiplexing by hand: two independent switches A and B, a
 * switch C that A selects (value 2), a signal under C defined before C,
 * values and value ranges from SG_MUL_VAL_. */
static const char *EXT_MUX =
    "BO_ 2147483649 EXT: 8 N\n"
    " SG_ A M : 0|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ B M : 8|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ a1 m1 : 16|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ c7 m7 : 40|16@1- (0.5,0) [0|0] \"\" N\n"
    " SG_ b0 m0 : 24|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ C m2M : 32|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ plain : 56|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ a6 m6 : 16|8@1- (1,0) [0|0] \"\" N\n"
    "SG_MUL_VAL_ 2147483649 a1 A 1-1, 3-5;\n"
    "SG_MUL_VAL_ 2147483649 a6 A 6-6;\n"
    "SG_MUL_VAL_ 2147483649 b0 B 0-0;\n"
    "SG_MUL_VAL_ 2147483649 C A 2-2;\n"
    "SG_MUL_VAL_ 2147483649 c7 C 7-7;\n";

START_TEST(extended_mux_by_hand)
{
	cd_dbc d;
	parse_ok(&d, EXT_MUX);
	const cd_dbc_message *m = cd_dbc_find(&d, 1, true);
	ck_assert_ptr_nonnull(m);
	ck_assert_uint_eq(m->n_switches, 3);
	const cd_dbc_signal *s = cd_dbc_signals(&d, m);
	ck_assert_uint_eq(s[5].mux, CD_MUX_MUXED_SWITCH); /* C */
	ck_assert_int_eq(s[5].mux_parent, 0);
	ck_assert_uint_eq(s[2].mux_n, 2); /* a1: 1, 3..5 */
	ck_assert_int_eq(d.mux_ranges[s[2].mux_first + 1].lo, 3);
	ck_assert_int_eq(d.mux_ranges[s[2].mux_first + 1].hi, 5);
	ck_assert_uint_eq(d.n_warnings, 0);
	/* signals: A B a1 c7 b0 C plain a6 */
	static const struct {
		uint8_t data[8];
		uint8_t present[8];
		double c7;
	} f[] = {
	    {{4, 0, 9, 0, 7, 0, 0, 1}, {1, 1, 1, 0, 1, 0, 1, 0}, 0},          /* A=4 selects a1; B=0 b0 */
	    {{2, 1, 9, 0, 7, 0xFE, 0xFF, 1}, {1, 1, 0, 1, 0, 1, 1, 0}, -1.0}, /* A=2: C=7: c7 = -2 * 0.5 */
	    {{2, 3, 9, 0, 6, 0xFE, 0xFF, 1}, {1, 1, 0, 0, 0, 1, 1, 0}, 0},    /* C=6 selects nothing */
	    {{6, 9, 0xFF, 0, 7, 0, 0, 1}, {1, 1, 0, 0, 0, 0, 1, 1}, 0},       /* A=6: a6 = -1 */
	    {{0, 9, 9, 0, 7, 0, 0, 1}, {1, 1, 0, 0, 0, 0, 1, 0}, 0},          /* A=0 selects nothing */
	};
	for (unsigned k = 0; k < sizeof f / sizeof f[0]; k++) {
		cd_frame fr;
		memset(&fr, 0, sizeof fr);
		fr.id = 1;
		fr.flags = CD_FRAME_EFF;
		fr.len = 8;
		memcpy(fr.data, f[k].data, 8);
		double v[8];
		uint8_t st[8];
		int n = cd_dbc_decode(m, &d, &fr, v, st, NULL), want = 0;
		for (int j = 0; j < 8; j++) {
			ck_assert_msg((st[j] & CD_SIG_PRESENT) == f[k].present[j], "frame %u signal %s", k, s[j].name);
			want += f[k].present[j];
		}
		ck_assert_int_eq(n, want);
		if (f[k].present[3])
			ck_assert(v[3] == f[k].c7);
		if (f[k].present[7])
			ck_assert(v[7] == -1.0);
		/* Encoding what was decoded gives back the bits of the decoded signals. */
		cd_frame g;
		double in[8];
		for (int j = 0; j < 8; j++)
			in[j] = (st[j] & CD_SIG_PRESENT) ? v[j] : 0;
		ck_assert_int_eq(cd_dbc_encode(m, &d, in, false, &g), 0);
		double v2[8];
		uint8_t st2[8];
		ck_assert_int_eq(cd_dbc_decode(m, &d, &g, v2, st2, NULL), n);
		for (int j = 0; j < 8; j++)
			if (st[j] & CD_SIG_PRESENT)
				ck_assert_msg(st2[j] && v2[j] == v[j], "frame %u: %s re-encoded", k, s[j].name);
	}
	cd_dbc_free(&d);
}
END_TEST

/* One switch: mN plus the values SG_MUL_VAL_ adds; a signal under a
 * different value of the switch may share bits (no overlap). */
START_TEST(simple_mux_values_added)
{
	const char *t = "BO_ 5 S: 2 N\n"
	                " SG_ W M : 0|4@1+ (1,0) [0|0] \"\" N\n"
	                " SG_ P m0 : 8|8@1+ (1,0) [0|0] \"\" N\n"
	                " SG_ Q m1 : 8|8@1- (1,0) [0|0] \"\" N\n"
	                "SG_MUL_VAL_ 5 P W 2-3;\n";
	cd_dbc d;
	parse_ok(&d, t);
	const cd_dbc_message *m = cd_dbc_find(&d, 5, false);
	cd_frame fr = {.id = 5, .len = 2, .data = {3, 0xFF}};
	double v[3];
	uint8_t st[3];
	ck_assert_int_eq(cd_dbc_decode(m, &d, &fr, v, st, NULL), 2);
	ck_assert(st[1] == CD_SIG_PRESENT && v[1] == 255 && st[2] == 0);
	fr.data[0] = 1;
	ck_assert_int_eq(cd_dbc_decode(m, &d, &fr, v, st, NULL), 2);
	ck_assert(st[1] == 0 && st[2] == CD_SIG_PRESENT && v[2] == -1);
	fr.data[0] = 4;
	ck_assert_int_eq(cd_dbc_decode(m, &d, &fr, v, st, NULL), 1);
	ck_assert_int_eq(m->mux_switch, 0);
	ck_assert_uint_eq(cd_dbc_signals(&d, m)[1].mux_value, 0);
	cd_dbc_free(&d);
}
END_TEST

/* Long names: lookups by either name; the symbol stays the DBC's. */
START_TEST(long_names)
{
	const char *t = "BA_DEF_ BO_ \"SystemMessageLongSymbol\" STRING ;\n"
	                "BA_DEF_ SG_ \"SystemSignalLongSymbol\" STRING ;\n"
	                "BO_ 7 Joint_Module_Position_Sta_0000: 8 N\n"
	                " SG_ Joint_Position_Measured_0001 : 0|16@1- (0.001,0) [0|0] \"rad\" N\n"
	                " SG_ Short : 16|8@1+ (1,0) [0|0] \"\" N\n"
	                "BA_ \"SystemMessageLongSymbol\" BO_ 7 \"Joint_Module_Position_Status_Message\";\n"
	                "BA_ \"SystemSignalLongSymbol\" SG_ 7 Joint_Position_Measured_0001 "
	                "\"Joint_Position_Measured_At_The_Output_Flange\";\n";
	cd_dbc d;
	parse_ok(&d, t);
	const cd_dbc_message *m = cd_dbc_find_message(&d, "Joint_Module_Position_Status_Message");
	ck_assert_ptr_nonnull(m);
	ck_assert_ptr_eq(cd_dbc_find_message(&d, "Joint_Module_Position_Sta_0000"), m);
	ck_assert_str_eq(m->name, "Joint_Module_Position_Sta_0000");
	const cd_dbc_signal *s = cd_dbc_find_signal(&d, m, "Joint_Position_Measured_At_The_Output_Flange");
	ck_assert_ptr_nonnull(s);
	ck_assert_ptr_eq(cd_dbc_find_signal(&d, m, "Joint_Position_Measured_0001"), s);
	ck_assert_str_eq(s->name, "Joint_Position_Measured_0001");
	ck_assert_str_eq(s->unit, "rad");
	ck_assert_str_eq(cd_dbc_find_signal(&d, m, "Short")->long_name, "Short");
	cd_dbc_free(&d);
}
END_TEST

/* The daemon's devices: section refers to signals by long name or symbol. */
START_TEST(long_names_in_devices)
{
	const char *t = "BA_DEF_ BO_ \"SystemMessageLongSymbol\" STRING ;\n"
	                "BA_DEF_ SG_ \"SystemSignalLongSymbol\" STRING ;\n"
	                "BO_ 7 Joint_Module_Position_Sta_0000: 8 N\n"
	                " SG_ Joint_Position_Measured_0001 : 0|16@1- (0.001,0) [-4|4] \"rad\" N\n"
	                " SG_ Joint_Velocity_Measured_0002 : 16|16@1- (0.001,0) [-10|10] \"rad/s\" N\n"
	                "BA_ \"SystemMessageLongSymbol\" BO_ 7 \"Joint_Module_Position_Status_Message\";\n"
	                "BA_ \"SystemSignalLongSymbol\" SG_ 7 Joint_Position_Measured_0001 "
	                "\"Joint_Position_Measured_At_The_Output_Flange\";\n"
	                "BA_ \"SystemSignalLongSymbol\" SG_ 7 Joint_Velocity_Measured_0002 "
	                "\"Joint_Velocity_Measured_At_The_Output_Flange\";\n";
	cd_dbc d;
	parse_ok(&d, t);
	cd_joint_config j;
	memset(&j, 0, sizeof j);
	strcpy(j.name, "joint1");
	strcpy(j.pos.message, "Joint_Module_Position_Status_Message"); /* long */
	strcpy(j.pos.signal, "Joint_Position_Measured_At_The_Output_Flange");
	j.pos.max_age_ns = 1000000;
	strcpy(j.vel.message, "Joint_Module_Position_Sta_0000"); /* symbols */
	strcpy(j.vel.signal, "Joint_Velocity_Measured_0002");
	j.vel.max_age_ns = 1000000;
	cd_devset *ds;
	char err[256];
	const cd_devset_config dc = {.joint = &j, .n_joint = 1};
	ck_assert_msg(cd_devset_init(&ds, &d, &dc, err, sizeof err) == 0, "%s", err);
	cd_frame f = {.t_ns = 1000, .id = 7, .len = 8, .data = {0xE8, 0x03, 0x18, 0xFC}};
	cd_devset_feed(ds, &f);
	cd_devset_update(ds, 2000);
	cd_joint_sample js;
	cd_devset_joint(ds, 0, &js);
	ck_assert(fabs(js.q.v - 1.0) < 1e-12 && fabs(js.dq.v - -1.0) < 1e-12);
	cd_devset_free(ds);
	cd_dbc_free(&d);
}
END_TEST

/* Labels: by raw value, negative ones of signed signals, the last label of a
 * value wins, values the signal cannot carry are dropped. */
START_TEST(labels)
{
	const char *t = BO1 " SG_ u : 0|8@1+ (2,0) [0|0] \"\" N\n SG_ s : 8|8@1- (1,0) [0|0] \"\" N\n"
	                " SG_ f : 32|32@1- (1,0) [0|0] \"\" N\n"
	                "VAL_ 1 u 3 \"three\" 1 \"one\" -1 \"never\" 3 \"THREE\";\n"
	                "VAL_ 1 s -2 \"minus two\" 5 \"five\";\n"
	                "VAL_ 1 f 2 \"two\";\nSIG_VALTYPE_ 1 f : 1;\n";
	cd_dbc d;
	parse_ok(&d, t);
	const cd_dbc_message *m = cd_dbc_find_message(&d, "A");
	const cd_dbc_signal *u = cd_dbc_find_signal(&d, m, "u"), *s = cd_dbc_find_signal(&d, m, "s"),
	                    *f = cd_dbc_find_signal(&d, m, "f");
	ck_assert_uint_eq(u->n_labels, 2);
	ck_assert_str_eq(cd_signal_label(&d, u, 3), "THREE");
	ck_assert_str_eq(cd_signal_label(&d, u, 1), "one");
	ck_assert_ptr_null(cd_signal_label(&d, u, 2));
	ck_assert_ptr_null(cd_signal_label(&d, u, UINT64_MAX)); /* -1 is no raw value of u */
	ck_assert_str_eq(cd_signal_label(&d, s, (uint64_t)-2), "minus two");
	ck_assert_str_eq(cd_signal_label(&d, s, 5), "five");
	/* a float's label is found by its value cut to an integer */
	float x = 2.75f;
	uint32_t bits;
	memcpy(&bits, &x, 4);
	ck_assert_str_eq(cd_signal_label(&d, f, bits), "two");
	x = NAN;
	memcpy(&bits, &x, 4);
	ck_assert_ptr_null(cd_signal_label(&d, f, bits));
	cd_dbc_free(&d);
}
END_TEST

/* Text of values: exact integers (64 bits and beyond), shortest doubles,
 * -0.0, NaN and the infinities told apart. */
START_TEST(format_exact)
{
	const char *t = "BO_ 1 A: 64 N\n"
	                " SG_ u64 : 0|64@1+ (1,0) [0|0] \"\" N\n"
	                " SG_ i64 : 64|64@1- (1,0) [0|0] \"\" N\n"
	                " SG_ big : 128|64@1+ (3,-5) [0|0] \"\" N\n"
	                " SG_ tenth : 192|8@1+ (0.1,0) [0|0] \"\" N\n"
	                " SG_ f : 256|32@1- (1,0) [0|0] \"\" N\n"
	                " SG_ f2 : 288|32@1- (2,0) [0|0] \"\" N\n"
	                "SIG_VALTYPE_ 1 f : 1;\nSIG_VALTYPE_ 1 f2 : 1;\n";
	cd_dbc d;
	char b[64];
	parse_ok(&d, t);
	const cd_dbc_message *m = cd_dbc_find_message(&d, "A");
	const cd_dbc_signal *s = cd_dbc_signals(&d, m);
	ck_assert_int_eq(cd_signal_format(&s[0], UINT64_MAX, b, sizeof b), CD_FMT_NUMBER);
	ck_assert_str_eq(b, "18446744073709551615");
	ck_assert_int_eq(cd_signal_format(&s[1], (uint64_t)INT64_MAX, b, sizeof b), CD_FMT_NUMBER);
	ck_assert_str_eq(b, "9223372036854775807");
	cd_signal_format(&s[1], (uint64_t)INT64_MIN, b, sizeof b);
	ck_assert_str_eq(b, "-9223372036854775808");
	cd_signal_format(&s[2], UINT64_MAX, b, sizeof b); /* 3 * (2^64 - 1) - 5 */
	ck_assert_str_eq(b, "55340232221128654840");
	cd_signal_format(&s[3], 3, b, sizeof b);
	ck_assert_str_eq(b, "0.30000000000000004"); /* 3 * 0.1 in doubles, as cantools computes it */
	cd_signal_format(&s[3], 5, b, sizeof b);
	ck_assert_str_eq(b, "0.5");
	ck_assert_int_eq(cd_signal_format(&s[4], 0x80000000u, b, sizeof b), CD_FMT_NUMBER);
	ck_assert_str_eq(b, "-0.0");
	ck_assert_int_eq(cd_signal_format(&s[4], 0x7FC00000u, b, sizeof b), CD_FMT_NONFINITE);
	ck_assert_str_eq(b, "NaN");
	ck_assert_int_eq(cd_signal_format(&s[4], 0x7F800000u, b, sizeof b), CD_FMT_NONFINITE);
	ck_assert_str_eq(b, "Infinity");
	ck_assert_int_eq(cd_signal_format(&s[4], 0xFF800000u, b, sizeof b), CD_FMT_NONFINITE);
	ck_assert_str_eq(b, "-Infinity");
	cd_signal_format(&s[5], 0x80000000u, b, sizeof b); /* -0.0 * 2 + 0 = +0 */
	ck_assert_str_eq(b, "0");
	ck_assert_int_eq(cd_signal_format(&s[0], UINT64_MAX, b, 20), -ENOBUFS);
	/* The doubles the RT path gets: -0.0 kept by factor 1 offset 0. */
	ck_assert(signbit(cd_signal_phys(&s[4], 0x80000000u)));
	cd_dbc_free(&d);
}
END_TEST

/* IEEE half floats (SIG_VALTYPE_ on a 16-bit signal). */
START_TEST(half_floats)
{
	const char *t = BO1 " SG_ h : 0|16@1- (1,0) [0|0] \"\" N\n SG_ hm : 23|16@0- (1,0) [0|0] \"\" N\n"
	                "SIG_VALTYPE_ 1 h : 1;\nSIG_VALTYPE_ 1 hm : 2;\n";
	cd_dbc d;
	parse_ok(&d, t);
	const cd_dbc_signal *h = cd_dbc_find_signal(&d, cd_dbc_find_message(&d, "A"), "h");
	ck_assert_uint_eq(h->val_type, CD_VAL_FLOAT16);
	static const struct {
		uint16_t bits;
		double v;
	} k[] = {{0x3C00, 1.0},     {0xC000, -2.0},         {0x7BFF, 65504.0}, {0x0001, 0x1p-24},
	         {0x03FF, 0x3FFp-24}, {0x0400, 0x1p-14},     {0x3555, 0x1.554p-2}, {0x8000, -0.0}};
	for (unsigned i = 0; i < sizeof k / sizeof k[0]; i++) {
		uint8_t data[8] = {(uint8_t)k[i].bits, (uint8_t)(k[i].bits >> 8)};
		double v;
		ck_assert_int_eq(cd_signal_decode(h, data, 8, &v), 0);
		ck_assert_msg(v == k[i].v && signbit(v) == signbit(k[i].v), "0x%04X: %a", k[i].bits, v);
		uint8_t out[8] = {0};
		ck_assert_int_eq(cd_signal_encode(h, k[i].v, out, 8), 0);
		ck_assert_uint_eq(out[0] | out[1] << 8, k[i].bits);
	}
	uint8_t data[8] = {0, 0x7C}, out[8] = {0};
	double v;
	cd_signal_decode(h, data, 8, &v);
	ck_assert(isinf(v) && v > 0);
	/* rounding to nearest even; beyond the largest half, out of range */
	ck_assert_int_eq(cd_signal_encode(h, 1.0 + 0x1p-11, out, 8), 0); /* halfway: to even 1.0 */
	ck_assert_uint_eq(out[0] | out[1] << 8, 0x3C00);
	ck_assert_int_eq(cd_signal_encode(h, 1.0 + 0x3p-11, out, 8), 0); /* halfway: to even 1+2^-9 */
	ck_assert_uint_eq(out[0] | out[1] << 8, 0x3C02);
	ck_assert_int_eq(cd_signal_encode(h, 65520.0, out, 8), -ERANGE);
	/* Motorola half: bytes 2..3 big-endian */
	const cd_dbc_signal *hm = cd_dbc_find_signal(&d, cd_dbc_find_message(&d, "A"), "hm");
	uint8_t dm[8] = {0, 0, 0xC0, 0x00};
	ck_assert_int_eq(cd_signal_decode(hm, dm, 8, &v), 0);
	ck_assert(v == -2.0);
	cd_dbc_free(&d);
}
END_TEST

/* What cantools reads that the line-based reader refused or missed. */
START_TEST(field_syntax)
{
	const char *t = "// written by an editor\n"
	                "VERSION \"1.0\" // trailing comment\n"
	                "NS_ :\n\tCM_\n\tBA_DEF_\n\nBS_:\n"
	                "BU_: NEO MCU\n  GTW EPAS\n  ESP\n\n"
	                "BO_ 1073741824 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX\n"
	                " SG_ Orphan : 0|8@1+ (1,0) [0|0] \"\" Vector__XXX\n\n"
	                "BO_ 2 Msg: 8 NEO\n"
	                " SG_ Temp : 0|8@1+ (1,-40) [-40|215] \"\xB0""C\" GTW,ESP\n"
	                " SG_ Mode : 8|2@1+ (1,0) [0|3] \"\" GTW\n\n"
	                "CM_ SG_ 2 Temp \"a \\\"quoted\\\" comment\";\n"
	                "BA_DEF_ BO_ \"VFrameFormat\" INT 0 15;\n"
	                "BA_DEF_DEF_ \"VFrameFormat\" 14;\n"
	                "VAL_ 2 Mode 0 \"Off\" 1 \"Eco \\\"plus\\\"\" 2 \"Sport \xE4\";\n";
	cd_dbc d;
	char err[256];
	parse_ok(&d, t);
	ck_assert_uint_eq(d.n_messages, 1); /* the pseudo-message is dropped */
	const cd_dbc_message *m = cd_dbc_find_message(&d, "Msg");
	ck_assert(m->fd); /* VFrameFormat INT, default 14: StandardCAN_FD */
	const cd_dbc_signal *temp = cd_dbc_find_signal(&d, m, "Temp"), *mode = cd_dbc_find_signal(&d, m, "Mode");
	ck_assert_str_eq(temp->unit, "\xC2\xB0""C"); /* Windows-1252 read, UTF-8 kept */
	ck_assert_str_eq(cd_signal_label(&d, mode, 1), "Eco \"plus\"");
	ck_assert_str_eq(cd_signal_label(&d, mode, 2), "Sport \xC3\xA4");
	cd_dbc_free(&d);
	/* A file that is UTF-8 throughout is read as UTF-8. */
	const char *u = BO1 " SG_ x : 0|8@1+ (1,0) [0|0] \"\xC2\xB0""C\" N\n";
	ck_assert_int_eq(cd_dbc_parse(&d, u, strlen(u), "u.dbc", err, sizeof err), 0);
	ck_assert_str_eq(d.signals[0].unit, "\xC2\xB0""C");
	cd_dbc_free(&d);
	/* A negative VFrameFormat counts from the end of its enum, as in cantools. */
	const char *v = "BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"StandardCAN_FD\";\n"
	                "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n" BO1 "BO_ 2 B: 8 N\n"
	                "BA_ \"VFrameFormat\" BO_ 1 -1;\n";
	parse_ok(&d, v);
	ck_assert(cd_dbc_find_message(&d, "A")->fd);
	ck_assert(!cd_dbc_find_message(&d, "B")->fd);
	cd_dbc_free(&d);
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
	const char *lu = "BO_ 1 A: 8 N\n SG_ x : 0|8@1+ (1,0) [0|0] \"4 directional, 2 volume control & 2 phone buttons\" N\n";
	ck_assert_int_eq(cd_dbc_parse(&d, lu, strlen(lu), "lu.dbc", err, sizeof err), 0);
	ck_assert_str_eq(d.signals[0].unit, "4 directional, 2 volume control & 2 phone buttons");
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
	ck_assert_uint_eq(d.n_warnings, 0);
	for (uint32_t k = 0; k < d.n_messages; k++) {
		ck_assert(d.messages[k].fd);
		ck_assert_uint_eq(d.messages[k].len, 32);
		ck_assert_uint_eq(d.messages[k].n_switches, 0);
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
	tcase_add_test(tc, every_layout_bit_by_bit);
	tcase_add_test(tc, encode_by_hand);
	tcase_add_test(tc, ext_fd_float_mux);
	suite_add_tcase(s, tc);
	TCase *tr = tcase_create("reader");
	tcase_add_test(tr, extended_mux_by_hand);
	tcase_add_test(tr, simple_mux_values_added);
	tcase_add_test(tr, long_names);
	tcase_add_test(tr, long_names_in_devices);
	tcase_add_test(tr, labels);
	tcase_add_test(tr, format_exact);
	tcase_add_test(tr, half_floats);
	tcase_add_test(tr, field_syntax);
	tcase_add_loop_test(tr, warnings_once_per_kind, 0, (int)(sizeof warned / sizeof warned[0]));
	tcase_add_test(tr, warnings_counted_per_file);
	suite_add_tcase(s, tr);
	TCase *te = tcase_create("errors");
	tcase_add_loop_test(te, errors_name_file_and_line, 0, (int)(sizeof bad / sizeof bad[0]));
	tcase_add_test(te, load_missing_file);
	tcase_add_test(te, crlf_and_long_unit);
	tcase_add_test(te, rig_dbc_loads);
	suite_add_tcase(s, te);
	return s;
}
