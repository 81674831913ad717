/*
 * tests/unit/core/test_detect.cpp - detection with hysteresis and debounce,
 * joint thresholds, and detection inside the contact step on the rig.
 *
 * Expected event ticks are worked out by hand from the rule in detect.hpp.
 */
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "core/detect.hpp"
#include "tests/unit/core/loc_test_util.h"

#include <check.h>

using namespace loctest;

static cd_segment_contact_cfg cfg_small()
{
    cd_segment_contact_cfg c{};  /* detector: debounce */
    c.force_on = 10;
    c.force_off = 6;
    c.moment_on = 3;
    c.moment_off = 2;
    c.on_ticks = 3;
    c.off_ticks = 4;
    c.min_force = 1;
    c.moment_tol = 0.5;
    return c;
}

struct Run {
    std::vector<cd_contact_event> ev;
    cd::det::SegmentState st;
    uint64_t tick = 0;
    Run() { cd::det::reset(&st); }
    void feed(const cd_segment_contact_cfg &c, double f, double m, int times = 1)
    {
        for (int i = 0; i < times; i++) {
            cd_contact_event e;
            tick++;
            if (cd::det::update(c, &st, 2, f, m, tick, &e))
                ev.push_back(e);
        }
    }
};

START_TEST(test_hysteresis_sequence)
{
    cd_segment_contact_cfg c = cfg_small();
    Run r;
    r.feed(c, 12, 0, 2);  /* ticks 1-2 above */
    r.feed(c, 8, 0);      /* tick 3 between: the count restarts */
    r.feed(c, 12, 0, 3);  /* ticks 4-6 above: detected at 6 */
    r.feed(c, 5, 0, 3);   /* ticks 7-9 below */
    r.feed(c, 7, 0);      /* tick 10 between */
    r.feed(c, 5, 0, 4);   /* ticks 11-14 below: released at 14 */
    ck_assert_int_eq(r.ev.size(), 2);
    ck_assert_int_eq(r.ev[0].kind, CD_CONTACT_EVENT_DETECT);
    ck_assert(r.ev[0].tick == 6);
    ck_assert_int_eq(r.ev[0].segment, 2);
    ck_assert(r.ev[0].force_norm == 12);
    ck_assert_int_eq(r.ev[1].kind, CD_CONTACT_EVENT_RELEASE);
    ck_assert(r.ev[1].tick == 14);
    ck_assert(!r.st.active);

    /* The moment alone detects; release needs both below. */
    Run m;
    m.feed(c, 0, 3.5, 3);             /* detected at 3 */
    m.feed(c, 5, 2.5, 20);            /* moment between the bands: stays */
    ck_assert(m.st.active);
    m.feed(c, 5, 1.0, 4);             /* released at 27 */
    ck_assert_int_eq(m.ev.size(), 2);
    ck_assert(m.ev[0].tick == 3 && m.ev[1].tick == 27);
    ck_assert(m.st.since_tick == 3 || !m.st.active);
}
END_TEST

START_TEST(test_noise_between_bands)
{
    cd_segment_contact_cfg c = cfg_small();
    std::mt19937 g(1);
    std::uniform_real_distribution<double> u(6.05, 9.95);
    Run r;
    for (int i = 0; i < 10000; i++)
        r.feed(c, u(g), 0);
    ck_assert_int_eq(r.ev.size(), 0);       /* never detected */
    r.feed(c, 20, 0, 3);
    ck_assert_int_eq(r.ev.size(), 1);
    for (int i = 0; i < 10000; i++)
        r.feed(c, u(g), 0);
    ck_assert_int_eq(r.ev.size(), 1);       /* never released */
    /* Just below the on level, forever: nothing. */
    Run b;
    b.feed(c, 9.999, 2.999, 5000);
    ck_assert_int_eq(b.ev.size(), 0);
    /* Single spikes shorter than on_ticks: nothing. */
    for (int i = 0; i < 100; i++) {
        b.feed(c, 50, 0, 2);
        b.feed(c, 0, 0);
    }
    ck_assert_int_eq(b.ev.size(), 0);
}
END_TEST

START_TEST(test_non_finite)
{
    cd_segment_contact_cfg c = cfg_small();
    Run r;
    r.feed(c, NAN, 0, 10);
    r.feed(c, INFINITY * 0, NAN, 10);
    ck_assert_int_eq(r.ev.size(), 0);
    r.feed(c, 12, 0, 3);
    r.feed(c, NAN, NAN, 100);  /* neither below nor above: no release */
    ck_assert(r.st.active);
    ck_assert_int_eq(r.ev.size(), 1);
}
END_TEST

/* The CUSUM: g = max(0, g + min(x, 1 + step) − 1), detect at g >= h, worked
 * by hand for h = 1, step = 0.5, force_on = 10 (x = |f| / 10). */
START_TEST(test_cusum)
{
    cd_segment_contact_cfg c = cfg_small();
    c.detector = CD_DETECTOR_CUSUM;
    c.cusum_h = 1.0;
    c.cusum_step = 0.5;
    /* One tick of any size adds at most 0.5: a single spike never detects,
     * and the ticks below the level drain it again. */
    Run r;
    r.feed(c, 1e6, 0);
    ck_assert(!r.st.active);
    ck_assert_double_eq_tol(r.st.g, 0.5, 1e-12);
    r.feed(c, 5, 0);  /* x = 0.5: g = 0.5 + 0.5 − 1 = 0 */
    ck_assert_double_eq_tol(r.st.g, 0.0, 1e-12);
    r.feed(c, 1e6, 0);
    r.feed(c, 0, 0, 3);
    ck_assert_int_eq(r.ev.size(), 0);
    /* Two strong ticks: 0.5 + 0.5 reaches h at the second. */
    r.feed(c, 30, 0, 2);
    ck_assert_int_eq(r.ev.size(), 1);
    ck_assert(r.ev[0].tick == r.tick && r.st.active);
    /* Release as before: off_ticks below the off levels. */
    r.feed(c, 0, 0, 4);
    ck_assert_int_eq(r.ev.size(), 2);
    ck_assert_int_eq(r.ev[1].kind, CD_CONTACT_EVENT_RELEASE);
    /* Just above the level: 5 % excess per tick, 20 ticks. */
    Run q;
    q.feed(c, 10.5, 0, 19);
    ck_assert(!q.st.active);
    q.feed(c, 10.5, 0);
    ck_assert(q.st.active && q.ev.size() == 1 && q.ev[0].tick == 20);
    /* The moment channel alone counts the same way (x = |m| / 3). */
    Run m;
    m.feed(c, 0, 4.5, 2);
    ck_assert(m.st.active && m.ev[0].tick == 2);
    /* Non-finite input leaves g alone. */
    Run n;
    n.feed(c, 12, 0);
    double g = n.st.g;
    n.feed(c, NAN, 0);
    ck_assert_double_eq(n.st.g, g);
}
END_TEST

START_TEST(test_joint_thresholds)
{
    double r[7] = {0.5, -2.5, 2.0, -2.0001, 0, 10, -0.1};
    double t[7] = {1, 2, 2, 2, 2, 2, 0.05};
    ck_assert_uint_eq(cd::det::significant_joints(7, r, t), (1u << 1) | (1u << 3) | (1u << 5) | (1u << 6));
    double nan_r[2] = {NAN, 3};
    ck_assert_uint_eq(cd::det::significant_joints(2, nan_r, t), 1u << 1);
}
END_TEST

/* In the step, on the rig: the moment is taken about the segment's sensor
 * origin; forces below the thresholds give no contact; a pure moment is
 * detected without a point. */
START_TEST(test_step_on_rig)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    r.pose(kQ[0]);
    int ee = r.segment_index("ee_ft"), base = r.segment_index("base_ft");
    const cd_segment_contact_cfg &ce = r.lm.cfg.seg[ee];
    Pose hand = r.link_pose(r.link_index("panda_hand"));
    Vec3 sensor = r.nodes()[r.lm.seg_node[ee]].p;
    double res[CD_MAX_SENSORS][6] = {}, tau[kMaxJoints] = {};
    cd::loc::State st;
    cd::loc::init(&st, r.lm);
    cd_contacts out;

    /* A force just below force_on at the hand, through the sensor origin
     * (no moment about it): never a contact, wrench still reported. */
    Vec3 f = sensor.cross(Vec3::UnitZ()).normalized() * (0.95 * ce.force_on);
    (void)hand;
    double w[6];
    point_wrench(sensor, f, w);
    for (int i = 0; i < 6; i++)
        res[ee][i] = res[base][i] = w[i];
    for (int t = 0; t < 200; t++)
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
    ck_assert_int_eq(out.nactive, 0);
    ck_assert_int_eq(out.nevents, 0);
    ck_assert_uint_eq(out.contact[ee].flags, 0);
    ck_assert(std::fabs(out.contact[ee].force_norm - 0.95 * ce.force_on) < 1e-9);
    ck_assert(out.contact[ee].moment_sensor_norm < 1e-9);
    /* The base-origin moment of the same wrench is large; it must not be
     * what detection looks at. */
    ck_assert(Vec3(w[3], w[4], w[5]).norm() > ce.moment_on);
    ck_assert(out.tick == 200);

    /* A pure moment about the sensor above moment_on: detected after
     * on_ticks, no line of action. */
    cd::loc::reset(&st);
    for (int i = 0; i < 6; i++)
        res[ee][i] = res[base][i] = 0;
    res[ee][5] = res[base][5] = 1.5 * ce.moment_on;
    uint64_t det_tick = 0;
    for (int t = 0; t < ce.on_ticks + 2; t++) {
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
        for (int e = 0; e < out.nevents; e++)
            if (out.event[e].segment == ee && out.event[e].kind == CD_CONTACT_EVENT_DETECT)
                det_tick = out.event[e].tick;
    }
    ck_assert(det_tick == (uint64_t)ce.on_ticks);
    ck_assert(out.contact[ee].flags & CD_CONTACT_ACTIVE);
    ck_assert(out.contact[ee].flags & CD_CONTACT_NO_FORCE);
    ck_assert(!(out.contact[ee].flags & CD_CONTACT_LOCALIZED));
    ck_assert(out.contact[ee].since_tick == det_tick);
    /* The base sensor saw the same moment, but isolation removed it from
     * the structure: no structure contact. */
    ck_assert(!(out.contact[base].flags & CD_CONTACT_ACTIVE));

    /* Release: the wrench gone for off_ticks ticks. */
    res[ee][5] = res[base][5] = 0;
    uint64_t rel_tick = 0, t0 = out.tick;
    for (int t = 0; t < ce.off_ticks + 2; t++) {
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
        for (int e = 0; e < out.nevents; e++)
            if (out.event[e].kind == CD_CONTACT_EVENT_RELEASE)
                rel_tick = out.event[e].tick;
    }
    ck_assert(rel_tick == t0 + (uint64_t)ce.off_ticks);
    ck_assert_int_eq(out.nactive, 0);
}
END_TEST


/* Thresholds changed at run time through the workspace: validated, read
 * back, used by the next step, kept across an observer reset. */
START_TEST(test_runtime_thresholds)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    int ee = r.segment_index("ee_ft");
    double t[4];
    ck_assert_int_eq(cd_ws_contact_thresholds(r.ws, ee, t), 0);
    const cd_segment_contact_cfg &c0 = r.lm.cfg.seg[ee];
    ck_assert(t[0] == c0.force_on && t[1] == c0.force_off && t[2] == c0.moment_on && t[3] == c0.moment_off);
    /* Refused: off above on, equal, negative, NaN, bad segment; nothing changes. */
    ck_assert_int_eq(cd_ws_set_contact_thresholds(r.ws, ee, 5, 6, 2, 1), CD_EINVAL);
    ck_assert_int_eq(cd_ws_set_contact_thresholds(r.ws, ee, 5, 5, 2, 1), CD_EINVAL);
    ck_assert_int_eq(cd_ws_set_contact_thresholds(r.ws, ee, 5, -1, 2, 1), CD_EINVAL);
    ck_assert_int_eq(cd_ws_set_contact_thresholds(r.ws, ee, 5, 3, NAN, 1), CD_EINVAL);
    ck_assert_int_eq(cd_ws_set_contact_thresholds(r.ws, 9, 5, 3, 2, 1), CD_EINVAL);
    ck_assert_int_eq(cd_ws_set_contact_thresholds(nullptr, ee, 5, 3, 2, 1), CD_EINVAL);
    ck_assert_int_eq(cd_ws_contact_thresholds(r.ws, ee, t), 0);
    ck_assert(t[0] == c0.force_on);
    /* A force the configuration ignores (below force_on) detects once the
     * level is lowered below it. */
    double f = 0.8 * c0.force_on;
    ck_assert_int_eq(cd_ws_set_contact_thresholds(r.ws, ee, 0.5 * c0.force_on, 0.3 * c0.force_on, 50, 40), 0);
    ck_assert_int_eq(cd_ws_contact_thresholds(r.ws, ee, t), 0);
    ck_assert(t[0] == 0.5 * c0.force_on && t[1] == 0.3 * c0.force_on && t[2] == 50 && t[3] == 40);
    r.pose(kQ[0]);
    Vec3 sensor = r.nodes()[r.lm.seg_node[ee]].p;
    double w[6], res[CD_MAX_SENSORS][6] = {}, tau[kMaxJoints] = {};
    point_wrench(sensor, Vec3(0, 0, -f), w);
    int base = r.segment_index("base_ft");
    for (int i = 0; i < 6; i++)
        res[ee][i] = res[base][i] = w[i];
    cd_contacts out;
    cd::loc::State &st = r.ws->contact; /* the state cd_step uses */
    for (int k = 0; k < r.lm.cfg.seg[ee].on_ticks; k++)
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
    ck_assert(out.contact[ee].flags & CD_CONTACT_ACTIVE);
    /* With the configuration's levels the same force does nothing. */
    cd::loc::State fresh;
    cd::loc::init(&fresh, r.lm);
    for (int k = 0; k < 100; k++)
        cd::loc::step(r.lm, &fresh, res, tau, r.nodes(), &out);
    ck_assert(!(out.contact[ee].flags & CD_CONTACT_ACTIVE));
    /* An observer reset restarts detection but keeps the levels. */
    cd_observer_reset(r.ws);
    ck_assert(!r.ws->contact.seg[ee].active);
    ck_assert_int_eq(cd_ws_contact_thresholds(r.ws, ee, t), 0);
    ck_assert(t[0] == 0.5 * c0.force_on);
}
END_TEST

extern "C" Suite *suite_detect(void)
{
    Suite *s = suite_create("detect");
    TCase *tc = tcase_create("detect");
    tcase_add_test(tc, test_hysteresis_sequence);
    tcase_add_test(tc, test_noise_between_bands);
    tcase_add_test(tc, test_non_finite);
    tcase_add_test(tc, test_cusum);
    tcase_add_test(tc, test_joint_thresholds);
    tcase_add_test(tc, test_step_on_rig);
    tcase_add_test(tc, test_runtime_thresholds);
    suite_add_tcase(s, tc);
    return s;
}
