/*
 * tests/unit/core/test_detect_config.cpp - the `contact:` section through
 * cd_model_load: values (defaults, overrides, inheritance) and every error
 * with its file, line and key.
 *
 * Each case is the rig's own YAML with its contact section replaced by the
 * text under test, written to a temporary directory beside an absolute
 * URDF path.
 */
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "core/contactd_core.h"
#include "core/localize.hpp"

#include <check.h>

namespace {

std::string slurp(const char *path)
{
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

/* The rig YAML without any contact: section, with an absolute URDF path. */
std::string base_yaml()
{
    std::string s = slurp("config/rig.yaml");
    ck_assert(!s.empty());
    size_t a = s.find("\ncontact:");
    if (a != std::string::npos) {
        size_t b = a + 1;
        /* to the next top-level key (a line starting with a letter) */
        for (;;) {
            size_t nl = s.find('\n', b);
            if (nl == std::string::npos) {
                b = s.size();
                break;
            }
            b = nl + 1;
            if (b < s.size() && std::isalpha((unsigned char)s[b]))
                break;
        }
        s.erase(a + 1, b - a - 1);
    }
    char abs[PATH_MAX];
    ck_assert(realpath("config/rig.urdf", abs) != nullptr);
    size_t u = s.find("urdf: rig.urdf");
    ck_assert(u != std::string::npos);
    s.replace(u, strlen("urdf: rig.urdf"), std::string("urdf: ") + abs);
    return s;
}

struct Loaded {
    std::string path;
    int rc;
    char err[1024];
    cd_model *m = nullptr;
    int section_line; /* line of "contact:" in the file */
    ~Loaded() { cd_model_free(m); }
};

/* Load the rig with `section` (starting "contact:") appended. */
void load_with(const std::string &section, Loaded *L)
{
    std::string text = base_yaml();
    if (text.back() != '\n')
        text += '\n';
    L->section_line = 1;
    for (char c : text)
        L->section_line += c == '\n';
    text += section;
    char tmpl[] = "/tmp/cd_test_contact_cfg.XXXXXX";
    char *d = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(d);
    L->path = std::string(d) + "/rig.yaml";
    std::ofstream(L->path) << text;
    L->err[0] = 0;
    L->rc = cd_model_load(L->path.c_str(), &L->m, L->err, sizeof L->err);
}

/* Expect failure with "PATH:LINE: key 'KEY'..." and a fragment. */
void expect_error(const std::string &section, int rel_line, const char *key, const char *fragment)
{
    Loaded L;
    load_with(section, &L);
    ck_assert_msg(L.rc == CD_EPARSE, "expected CD_EPARSE for [%s], got %d (%s)", section.c_str(), L.rc, L.err);
    std::string want = L.path + ":" + std::to_string(L.section_line + rel_line) + ": key '" + key + "'";
    ck_assert_msg(strncmp(L.err, want.c_str(), want.size()) == 0, "message '%s' does not start with '%s'", L.err,
                  want.c_str());
    ck_assert_msg(strstr(L.err, fragment) != NULL, "message '%s' lacks '%s'", L.err, fragment);
}

int seg(const cd_model *m, const char *name)
{
    for (int s = 0; s < cd_model_segment_count(m); s++)
        if (strcmp(cd_model_segment_name(m, s), name) == 0)
            return s;
    return -1;
}

} // namespace

START_TEST(test_values)
{
    Loaded L;
    load_with("contact:\n"
              "  defaults: {force_on: 12, force_off: 7.5, moment_on: 4, moment_off: 2.5, on_ticks: 6,\n"
              "             off_ticks: 100, min_force: 2, moment_tol: 0.4}\n"
              "  segments:\n"
              "    base_ft: {force_on: 25, force_off: 15}\n"
              "    ee_ft:\n"
              "      moment_tol: 0.2\n"
              "      on_ticks: 2\n"
              "  joints:\n"
              "    panda_joint7: 0.8\n"
              "    default: 1.5\n"
              "  graze_chord: 0.003\n"
              "  probe_offset: 0.0005\n"
              "  probe_spread: 0.004\n"
              "  ccd_tolerance: 2.0e-6\n"
              "  engine: ccd\n",
              &L);
    ck_assert_msg(L.rc == 0, "%s", L.err);
    cd::loc::Model lm;
    char err[300];
    ck_assert_msg(cd::loc::build_from_model(*L.m, &lm, err, sizeof err) == 0, "%s", err);
    const cd_contact_config &c = lm.cfg;
    int b = seg(L.m, "base_ft"), u = seg(L.m, "ui_ft"), e = seg(L.m, "ee_ft");
    /* base: override + inherited */
    ck_assert(c.seg[b].force_on == 25 && c.seg[b].force_off == 15);
    ck_assert(c.seg[b].moment_on == 4 && c.seg[b].on_ticks == 6 && c.seg[b].moment_tol == 0.4);
    /* ui: all defaults of the section */
    ck_assert(c.seg[u].force_on == 12 && c.seg[u].force_off == 7.5 && c.seg[u].moment_off == 2.5);
    ck_assert(c.seg[u].off_ticks == 100 && c.seg[u].min_force == 2);
    /* ee: two overrides */
    ck_assert(c.seg[e].moment_tol == 0.2 && c.seg[e].on_ticks == 2 && c.seg[e].force_on == 12);
    /* joints: named one kept although `default` comes after it */
    ck_assert(c.joint_threshold[6] == 0.8);
    for (int j = 0; j < 6; j++)
        ck_assert(c.joint_threshold[j] == 1.5);
    ck_assert(c.graze_chord == 0.003 && c.ccd_tolerance == 2e-6 && c.engine == CD_CONTACT_ENGINE_CCD);
    ck_assert(c.probe_offset == 0.0005 && c.probe_spread == 0.004);
    for (const auto &sh : lm.shapes)
        ck_assert(sh.engine == cd::geom::Engine::Ccd);
}
END_TEST

START_TEST(test_absent_section_defaults)
{
    Loaded L;
    load_with("", &L);
    ck_assert_msg(L.rc == 0, "%s", L.err);
    cd::loc::Model lm;
    char err[300];
    ck_assert(cd::loc::build_from_model(*L.m, &lm, err, sizeof err) == 0);
    cd_contact_config d;
    cd_contact_config_defaults(&d, cd_model_segment_count(L.m), cd_model_joint_count(L.m));
    ck_assert(memcmp(d.seg, lm.cfg.seg, sizeof d.seg) == 0);
    ck_assert(d.nsegments == lm.cfg.nsegments && d.njoints == lm.cfg.njoints);
    ck_assert(d.joint_threshold == lm.cfg.joint_threshold && (int)d.joint_threshold.size() == d.njoints);
    ck_assert(d.graze_chord == lm.cfg.graze_chord && d.probe_offset == lm.cfg.probe_offset &&
              d.probe_spread == lm.cfg.probe_spread && d.ccd_tolerance == lm.cfg.ccd_tolerance &&
              d.engine == lm.cfg.engine);
    ck_assert(lm.cfg.seg[0].force_off <= lm.cfg.seg[0].force_on);
}
END_TEST

START_TEST(test_errors)
{
    expect_error("contact:\n  foo: 1\n", 1, "contact.foo", "unknown key");
    expect_error("contact:\n  defaults:\n    force_onn: 3\n", 2, "contact.defaults.force_onn", "unknown key");
    expect_error("contact:\n  defaults: {force_on: abc}\n", 1, "contact.defaults.force_on", "expected a number, got 'abc'");
    expect_error("contact:\n  defaults: {force_on: -2}\n", 1, "contact.defaults.force_on", "positive number");
    expect_error("contact:\n  defaults: {on_ticks: 1.5}\n", 1, "contact.defaults.on_ticks", "whole number of ticks");
    expect_error("contact:\n  defaults: {on_ticks: 0}\n", 1, "contact.defaults.on_ticks", "whole number of ticks");
    expect_error("contact:\n  defaults:\n    force_on: 5\n    force_off: 8\n", 3, "contact.defaults.force_off",
                 "at most force_on");
    expect_error("contact:\n  segments:\n    wrist_ft: {force_on: 5}\n", 2, "contact.segments.wrist_ft",
                 "expected a segment name (base_ft, ui_ft, ee_ft), got 'wrist_ft'");
    /* An override that crosses the inherited band. */
    expect_error("contact:\n  defaults: {force_off: 6}\n  segments:\n    ui_ft:\n      force_on: 4\n", 4,
                 "contact.segments.ui_ft.force_off", "at most force_on");
    expect_error("contact:\n  segments:\n    ui_ft: {moment_on: 1, moment_off: 1.5}\n", 2,
                 "contact.segments.ui_ft.moment_off", "at most moment_on");
    expect_error("contact:\n  joints:\n    panda_joint9: 1\n", 2, "contact.joints.panda_joint9", "actuated joint");
    expect_error("contact:\n  joints:\n    default: [1, 2]\n", 2, "contact.joints.default", "expected a number");
    expect_error("contact:\n  engine: gjk\n", 1, "contact.engine", "auto, closed_form or ccd, got 'gjk'");
    expect_error("contact:\n  ccd_tolerance: 0.01\n", 1, "contact.ccd_tolerance", "at most 0.001 m");
    expect_error("contact:\n  probe_offset: -0.001\n", 1, "contact.probe_offset", "expected 0 (off) to 0.05 m");
    expect_error("contact:\n  probe_spread: 0\n", 1, "contact.probe_spread", "positive number");
    expect_error("contact:\n  segments: [base_ft]\n", 1, "contact.segments", "expected a mapping, got a list");
    expect_error("contact: 12\n", 0, "contact", "expected a mapping, got '12'");
}
END_TEST

extern "C" Suite *suite_detect_config(void)
{
    Suite *s = suite_create("detect_config");
    TCase *tc = tcase_create("contact section");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_values);
    tcase_add_test(tc, test_absent_section_defaults);
    tcase_add_test(tc, test_errors);
    suite_add_tcase(s, tc);
    return s;
}
