/* One datagram crashed the daemon (a command_t string
 * length of 0xFFFFFFFF, nparams 2^31-1), the monitor and the supervisor (the
 * same in status_t and contacts_t). Those datagrams, built byte by byte here,
 * are refused by the checked decoding with a reason, before lcm-gen's decoder
 * sees them; valid ones decode. The HMAC of a command is checked against
 * Python's hmac module (an independent implementation). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "daemon/cmdauth.h"
#include "lcmtypes/contactd_checked.h"
#include "suites.h"

static unsigned char buf[4096];
static size_t pos;

static void u8(int v) { buf[pos++] = (unsigned char)v; }
static void be32(uint32_t v) { for (int i = 3; i >= 0; i--) u8((int)(v >> (8 * i)) & 0xFF); }
static void be64(uint64_t v) { for (int i = 7; i >= 0; i--) u8((int)(v >> (8 * i)) & 0xFF); }
static void str(const char *s)
{
	be32((uint32_t)strlen(s) + 1);
	memcpy(buf + pos, s, strlen(s) + 1);
	pos += strlen(s) + 1;
}

/* command_t up to its client string; `client_len` replaces the true length. */
static void command_head(uint32_t client_len)
{
	pos = 0;
	be64((uint64_t)__contactd_command_t_get_hash());
	be64(1);                 /* utime */
	be64(7);                 /* seq */
	if (client_len) {
		be32(client_len);
		memcpy(buf + pos, "x", 2);
		pos += 2;
	} else {
		str("client");
	}
}

static void expect_refused(const char *why_part)
{
	contactd_command_t m;
	char why[160];
	ck_assert_int_eq(contactd_command_t_decode_checked(buf, (int)pos, &m, why, sizeof why), -1);
	ck_assert_msg(strstr(why, why_part), "reason '%s', expected '%s'", why, why_part);
}

START_TEST(t_crafted_commands)
{
	/* The string length of the report: 0xFFFFFFFF. */
	command_head(0xFFFFFFFF);
	expect_refused("string length -1");
	/* nparams 2^31-1 with nothing behind it. */
	command_head(0);
	str("tare");
	str("");
	be32(0x7FFFFFFF);
	expect_refused("count 2147483647 exceeds");
	/* A negative count. */
	command_head(0);
	str("tare");
	str("");
	be32(0xFFFFFFF0);
	expect_refused("is negative");
	/* A string without its NUL, one with a NUL inside. */
	command_head(0);
	be32(4);
	memcpy(buf + pos, "tare", 4);
	pos += 4;
	expect_refused("not terminated by NUL");
	command_head(0);
	be32(5);
	memcpy(buf + pos, "ta\0e", 5);
	pos += 5;
	expect_refused("NUL inside a string");
	/* Another type's fingerprint. */
	pos = 0;
	be64(0x0123456789abcdefULL);
	expect_refused("not a contactd.command_t");
	/* A valid one, and the same with a byte too many. */
	command_head(0);
	str("tare");
	str("ee_ft");
	be32(0);
	be32(0);
	contactd_command_t m;
	char why[160];
	ck_assert_msg(contactd_command_t_decode_checked(buf, (int)pos, &m, why, sizeof why) == 0, "%s", why);
	ck_assert_str_eq(m.target, "ee_ft");
	contactd_command_t_decode_cleanup(&m);
	u8(0);
	expect_refused("1 bytes after the end");
}
END_TEST

START_TEST(t_crafted_contacts_status)
{
	char why[160];
	/* contacts_t: ncontacts 2^31-1 and nsuppressed -1. */
	pos = 0;
	be64((uint64_t)__contactd_contacts_t_get_hash());
	be64(1), be64(2), be64(3);   /* utime, tick, seq */
	be64(4);                     /* instance */
	u8(1);                       /* state */
	be64(0);                     /* events_seq */
	be32(0);                     /* nsuppressed */
	be32(0x7FFFFFFF);            /* ncontacts */
	contactd_contacts_t c;
	ck_assert_int_eq(contactd_contacts_t_decode_checked(buf, (int)pos, &c, why, sizeof why), -1);
	ck_assert_msg(strstr(why, "contacts: count 2147483647"), "%s", why);
	pos -= 8;
	be32(0xFFFFFFFF);
	ck_assert_int_eq(contactd_contacts_t_decode_checked(buf, (int)pos, &c, why, sizeof why), -1);
	ck_assert_msg(strstr(why, "suppressed: count -1 is negative"), "%s", why);
	/* status_t: its first string (state_name) 0xFFFFFFFF long. */
	pos = 0;
	be64((uint64_t)__contactd_status_t_get_hash());
	be64(1), be64(2);
	u8(1);
	be32(0xFFFFFFFF);
	contactd_status_t s;
	ck_assert_int_eq(contactd_status_t_decode_checked(buf, (int)pos, &s, why, sizeof why), -1);
	ck_assert_msg(strstr(why, "state_name: string length -1"), "%s", why);
}
END_TEST

/* The MAC of a command against Python's hmac over the same encoding. */
START_TEST(t_mac_matches_python)
{
	cdd_key k;
	k.len = 32;
	for (int i = 0; i < 32; i++)
		k.key[i] = (unsigned char)(i * 7 + 3);
	double p[4] = { 10, 5, 2, 1 };
	contactd_command_t m = { .utime = 1700000000123456, .seq = 42, .client = "cell", .command = "set_thresholds",
				 .target = "ee_ft", .nparams = 4, .params = p };
	unsigned char mac[CDD_MAC_BYTES];
	ck_assert_int_eq(cdd_cmd_mac(&k, &m, mac), 0);
	int n = contactd_command_t_encoded_size(&m);
	unsigned char *enc = malloc((size_t)n);
	ck_assert_int_eq(contactd_command_t_encode(enc, 0, n, &m), n);
	FILE *f = fopen("/tmp/cdd-mac.bin", "wb");
	fwrite(enc, 1, (size_t)n, f);
	fclose(f);
	free(enc);
	char cmd[512], hex[2 * CDD_MAC_BYTES + 2] = "";
	snprintf(cmd, sizeof cmd,
		 "${PYTHON:-python3} -c 'import hmac,hashlib,sys; k=bytes((i*7+3)&255 for i in range(32)); "
		 "print(hmac.new(k, open(\"/tmp/cdd-mac.bin\",\"rb\").read(), hashlib.sha256).hexdigest())'");
	FILE *py = popen(cmd, "r");
	ck_assert_ptr_nonnull(py);
	ck_assert_ptr_nonnull(fgets(hex, sizeof hex, py));
	pclose(py);
	char ours[2 * CDD_MAC_BYTES + 1];
	for (int i = 0; i < CDD_MAC_BYTES; i++)
		snprintf(ours + 2 * i, 3, "%02x", mac[i]);
	ck_assert_msg(!strncmp(ours, hex, 2 * CDD_MAC_BYTES), "ours %s, Python's %s", ours, hex);
}
END_TEST

Suite *suite_lcmcheck(void)
{
	Suite *s = suite_create("lcmcheck");
	TCase *tc = tcase_create("lcmcheck");
	tcase_add_test(tc, t_crafted_commands);
	tcase_add_test(tc, t_crafted_contacts_status);
	tcase_add_test(tc, t_mac_matches_python);
	suite_add_tcase(s, tc);
	return s;
}
