/* Unit tests of the tools: the LCM configuration reader, the example
 * supervisor's policy (against the table documented in policy.h and
 * docs/supervisor.md) and the monitor's JSON rendering. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tools/examples/policy.h"
#include "tools/monitor/lcmconf.h"
#include "tools/monitor/view.h"

static char tmpl[64];

static const char *write_tmp(const char *text)
{
	snprintf(tmpl, sizeof tmpl, "/tmp/cdt_test_XXXXXX");
	int fd = mkstemp(tmpl);
	ck_assert_int_ge(fd, 0);
	ck_assert_int_eq(write(fd, text, strlen(text)), (ssize_t)strlen(text));
	close(fd);
	return tmpl;
}

START_TEST(conf_defaults_without_lcm_section)
{
	cdt_lcmconf c;
	char err[256] = "";
	cdt_lcmconf_defaults(&c);
	const char *p = write_tmp("model:\n  urdf: x.urdf\n  lcm: {url: nothere}\nbuses:\n  - {name: a}\n");
	ck_assert_int_eq(cdt_lcmconf_load(p, &c, err, sizeof err), 0);
	ck_assert_str_eq(c.url, "");
	ck_assert_str_eq(c.status, "CONTACTD_STATUS");
	ck_assert_str_eq(c.residual, "CONTACTD_RESIDUAL");
	ck_assert_str_eq(c.contacts, "CONTACTD_CONTACTS");
	unlink(p);
}
END_TEST

START_TEST(conf_nested_and_flat_channels)
{
	cdt_lcmconf c;
	char err[256] = "";
	cdt_lcmconf_defaults(&c);
	const char *p = write_tmp(
		"observer: {rate_hz: 8000, gains: {a: [1, 2]}}\n"
		"lcm:\n"
		"  url: \"udpm://239.255.76.67:7667?ttl=0\"\n"
		"  residual_decimation: 8\n"
		"  extra: {deep: {deeper: [1, {x: y}]}}\n"
		"  channels:\n"
		"    status: S_CH\n"
		"    contacts: C_CH\n"
		"  residual_channel: R_CH\n"
		"rt: {priority: 80}\n");
	ck_assert_int_eq(cdt_lcmconf_load(p, &c, err, sizeof err), 0);
	ck_assert_str_eq(c.url, "udpm://239.255.76.67:7667?ttl=0");
	ck_assert_str_eq(c.status, "S_CH");
	ck_assert_str_eq(c.contacts, "C_CH");
	ck_assert_str_eq(c.residual, "R_CH");
	ck_assert_str_eq(c.ack, "CONTACTD_ACK");
	unlink(p);
}
END_TEST

START_TEST(conf_errors_name_file_line_key)
{
	cdt_lcmconf c;
	char err[512] = "";
	cdt_lcmconf_defaults(&c);
	const char *p = write_tmp("model: {}\nlcm:\n  url:\n    - a\n");
	ck_assert_int_eq(cdt_lcmconf_load(p, &c, err, sizeof err), -EINVAL);
	char want[128];
	snprintf(want, sizeof want, "%s:4: key 'lcm.url': expected a string, got a sequence", p);
	ck_assert_str_eq(err, want);
	unlink(p);

	p = write_tmp("lcm:\n  channels:\n    status: \"\"\n");
	ck_assert_int_eq(cdt_lcmconf_load(p, &c, err, sizeof err), -EINVAL);
	snprintf(want, sizeof want, "%s:3: key 'lcm.channels.status'", p);
	ck_assert_msg(strncmp(err, want, strlen(want)) == 0, "got '%s'", err);
	unlink(p);

	p = write_tmp("lcm: [1, 2]\n");
	ck_assert_int_eq(cdt_lcmconf_load(p, &c, err, sizeof err), -EINVAL);
	snprintf(want, sizeof want, "%s:1: key 'lcm': expected a mapping, got a sequence", p);
	ck_assert_str_eq(err, want);
	unlink(p);

	p = write_tmp("lcm:\n  url: a\n bad: [\n");
	ck_assert_int_eq(cdt_lcmconf_load(p, &c, err, sizeof err), -EINVAL);
	ck_assert_msg(strstr(err, "not valid YAML") != NULL, "got '%s'", err);
	unlink(p);

	ck_assert_int_eq(cdt_lcmconf_load("/nonexistent/contactd.yaml", &c, err, sizeof err), -ENOENT);
	ck_assert_msg(strstr(err, "/nonexistent/contactd.yaml") != NULL, "got '%s'", err);
}
END_TEST

START_TEST(conf_default_path)
{
	char path[4096], err[256];
	cdt_lcmconf c;
	cdt_lcmconf_defaults(&c);
	/* a named file is returned even when missing, so loading it reports the name */
	setenv("CONTACTD_CONFIG", "/nonexistent/x.yaml", 1);
	ck_assert_int_eq(cdt_default_config("contactd-monitor", path, sizeof path), 0);
	ck_assert_str_eq(path, "/nonexistent/x.yaml");
	ck_assert_int_eq(cdt_lcmconf_load(path, &c, err, sizeof err), -ENOENT);
	/* unset: the build's config/rig.yaml, found from this runner in build/bin */
	unsetenv("CONTACTD_CONFIG");
	ck_assert_int_eq(cdt_default_config("build/bin/test_tools", path, sizeof path), 0);
	ck_assert_msg(strstr(path, "/../../config/rig.yaml") != NULL, "got %s", path);
	ck_assert_int_eq(cdt_lcmconf_load(path, &c, err, sizeof err), 0);
}
END_TEST

/* ---- policy ---- */

static contactd_contact_t kc[4];
static char *supp[2];

static void contact(int i, const char *seg, double fx, double fy, double fz)
{
	memset(&kc[i], 0, sizeof kc[i]);
	kc[i].segment = (char *)seg;
	kc[i].link = (char *)"panda_link3";
	kc[i].exit_link = (char *)"";
	kc[i].force_base[0] = fx;
	kc[i].force_base[1] = fy;
	kc[i].force_base[2] = fz;
}

static contactd_contacts_t msg(int n)
{
	contactd_contacts_t m;
	memset(&m, 0, sizeof m);
	m.state = CONTACTD_STATUS_T_STATE_RUNNING;
	m.ncontacts = n;
	m.contacts = kc;
	m.suppressed = supp;
	return m;
}

static sup_action decide1(const char *seg, double mag)
{
	sup_policy p;
	sup_decision d;
	sup_policy_default(&p);
	/* the magnitude split over two axes: |(0.6, -0.8) mag| = mag */
	contact(0, seg, 0.6 * mag, -0.8 * mag, 0);
	contactd_contacts_t m = msg(1);
	sup_decide(&p, &m, &d);
	return d.action;
}

START_TEST(policy_table_boundaries)
{
	/* base_ft: 0 / 60 */
	ck_assert_int_eq(decide1("base_ft", 1.0), SUP_RETRACT);
	ck_assert_int_eq(decide1("base_ft", 59.0), SUP_RETRACT);
	ck_assert_int_eq(decide1("base_ft", 61.0), SUP_STOP);
	/* ui_ft: 150 / 150 */
	ck_assert_int_eq(decide1("ui_ft", 149.0), SUP_COMPLY);
	ck_assert_int_eq(decide1("ui_ft", 151.0), SUP_STOP);
	/* ee_ft: 20 / 80 */
	ck_assert_int_eq(decide1("ee_ft", 19.0), SUP_COMPLY);
	ck_assert_int_eq(decide1("ee_ft", 21.0), SUP_RETRACT);
	ck_assert_int_eq(decide1("ee_ft", 79.0), SUP_RETRACT);
	ck_assert_int_eq(decide1("ee_ft", 81.0), SUP_STOP);
	/* no rule */
	ck_assert_int_eq(decide1("wrist_ft", 0.5), SUP_STOP);
}
END_TEST

START_TEST(policy_most_severe_and_direction)
{
	sup_policy p;
	sup_decision d;
	sup_policy_default(&p);
	contact(0, "ee_ft", 5, 0, 0);        /* comply */
	contact(1, "base_ft", 0, 30, -40);   /* 50 N: retract */
	contact(2, "ui_ft", 0, 10, 0);       /* comply */
	contactd_contacts_t m = msg(3);
	sup_decide(&p, &m, &d);
	ck_assert_int_eq(d.action, SUP_RETRACT);
	ck_assert_int_eq(d.contact, 1);
	ck_assert_double_eq_tol(d.force, 50.0, 1e-12);
	ck_assert_double_eq_tol(d.direction[0], 0.0, 1e-12);
	ck_assert_double_eq_tol(d.direction[1], 0.6, 1e-12);
	ck_assert_double_eq_tol(d.direction[2], -0.8, 1e-12);

	m = msg(0);
	sup_decide(&p, &m, &d);
	ck_assert_int_eq(d.action, SUP_NONE);
	ck_assert_int_eq(d.contact, -1);

	m = msg(1);
	contact(0, "ee_ft", 1, 0, 0);
	m.state = CONTACTD_STATUS_T_STATE_FAULT;
	sup_decide(&p, &m, &d);
	ck_assert_int_eq(d.action, SUP_STOP);
	ck_assert_msg(strstr(d.reason, "FAULT") != NULL, "%s", d.reason);

	m = msg(0);
	supp[0] = (char *)"ui_ft";
	m.nsuppressed = 1;
	sup_decide(&p, &m, &d);
	ck_assert_int_eq(d.action, SUP_STOP);
	ck_assert_msg(strstr(d.reason, "ui_ft") != NULL, "%s", d.reason);
}
END_TEST

START_TEST(policy_rules_from_options)
{
	sup_policy p;
	char err[256];
	sup_policy_default(&p);
	ck_assert_int_eq(sup_policy_set(&p, "ee_ft=5,10", err, sizeof err), 0);
	ck_assert_int_eq(sup_policy_set(&p, "wrist_ft=1,2", err, sizeof err), 0);
	ck_assert_int_eq(p.nrules, 4);
	sup_decision d;
	contact(0, "ee_ft", 7, 0, 0);
	contactd_contacts_t m = msg(1);
	sup_decide(&p, &m, &d);
	ck_assert_int_eq(d.action, SUP_RETRACT);
	contact(0, "wrist_ft", 0.5, 0, 0);
	sup_decide(&p, &m, &d);
	ck_assert_int_eq(d.action, SUP_COMPLY);
	ck_assert_int_eq(sup_policy_set(&p, "ee_ft=10,5", err, sizeof err), -EINVAL);
	ck_assert_int_eq(sup_policy_set(&p, "ee_ft=-1,5", err, sizeof err), -EINVAL);
	ck_assert_int_eq(sup_policy_set(&p, "ee_ft", err, sizeof err), -EINVAL);
	ck_assert_int_eq(sup_policy_set(&p, "=1,2", err, sizeof err), -EINVAL);
	ck_assert_int_eq(sup_policy_set(&p, "ee_ft=1,2x", err, sizeof err), -EINVAL);
}
END_TEST

/* ---- JSON ---- */

static char *render(void (*fn)(FILE *, const cdt_view *, double), const cdt_view *v)
{
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	fn(f, v, 10.0);
	fclose(f);
	return buf;
}

START_TEST(json_escapes_and_contacts)
{
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	cdt_json_string(f, "a\"b\\c\nd\x01");
	fclose(f);
	ck_assert_str_eq(buf, "\"a\\\"b\\\\c\\nd\\u0001\"");
	free(buf);

	cdt_view v;
	cdt_view_init(&v);
	snprintf(v.ch_contacts, sizeof v.ch_contacts, "C");
	contact(0, "ee_ft", 3, 4, 0);
	kc[0].flags = CONTACTD_CONTACT_T_FLAG_LOCALIZED | CONTACTD_CONTACT_T_FLAG_NEW;
	kc[0].alpha = NAN;
	contactd_contacts_t m = msg(1);
	m.tick = 42;
	cdt_view_put_contacts(&v, &m, 9.5);
	buf = render(cdt_view_json, &v);
	ck_assert_msg(strstr(buf, "\"flag_names\":[\"localized\",\"new\"]") != NULL, "%s", buf);
	ck_assert_msg(strstr(buf, "\"alpha\":null") != NULL, "%s", buf);
	ck_assert_msg(strstr(buf, "\"force_base\":[3,4,0]") != NULL, "%s", buf);
	ck_assert_msg(strstr(buf, "\"status\":null") != NULL, "%s", buf);
	ck_assert_msg(strstr(buf, "\"age_s\":{\"status\":null,\"residual\":null,\"contacts\":0.5}") != NULL, "%s", buf);
	ck_assert_int_eq(buf[strlen(buf) - 1], '\n');
	char names[256];
	ck_assert_str_eq(cdt_flag_names(CONTACTD_CONTACT_T_FLAG_LINK_MISMATCH | 512 | 1, names, sizeof names),
			 "localized,link_mismatch,joint_checked");
	ck_assert_str_eq(cdt_flag_names(1 | (1 << 12), names, sizeof names), "localized,bit12");
	ck_assert_str_eq(cdt_flag_names(0, names, sizeof names), "");
	ck_assert_ptr_eq(strchr(buf, '\n'), buf + strlen(buf) - 1);   /* one line */
	free(buf);
	buf = render(cdt_view_text, &v);
	ck_assert_msg(strstr(buf, "contacts: 1 active at tick 42") != NULL, "%s", buf);
	ck_assert_msg(strstr(buf, "ee_ft") != NULL, "%s", buf);
	free(buf);
	cdt_view_free(&v);
}
END_TEST

Suite *suite_tools(void)
{
	Suite *s = suite_create("tools");
	TCase *t = tcase_create("lcmconf");
	tcase_add_test(t, conf_defaults_without_lcm_section);
	tcase_add_test(t, conf_nested_and_flat_channels);
	tcase_add_test(t, conf_errors_name_file_line_key);
	tcase_add_test(t, conf_default_path);
	suite_add_tcase(s, t);
	t = tcase_create("policy");
	tcase_add_test(t, policy_table_boundaries);
	tcase_add_test(t, policy_most_severe_and_direction);
	tcase_add_test(t, policy_rules_from_options);
	suite_add_tcase(s, t);
	t = tcase_create("view");
	tcase_add_test(t, json_escapes_and_contacts);
	suite_add_tcase(s, t);
	return s;
}
