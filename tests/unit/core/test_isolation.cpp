/*
 * tests/unit/core/test_isolation.cpp - segment wrenches over sensor trees,
 * and three simultaneous contacts on the reference rig from exact wrenches.
 *
 * References: sensor residuals are built by summing the contact wrenches of
 * every segment in a sensor's subtree (an ancestor walk, not the
 * subtraction under test); joint residuals from a finite-difference
 * Jacobian of the forward kinematics (τ = Σ (∂p_c/∂q)ᵀ f_c), independent of
 * the axis formula the joint check uses.
 */
#include <cmath>
#include "core/step_io.hpp"
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "core/contact_check.hpp"
#include "core/isolation.hpp"
#include "tests/unit/core/alloc_count.h"
#include "tests/unit/core/loc_test_util.h"

#include <check.h>

using namespace loctest;

/* ---- generic trees -------------------------------------------------------- */

START_TEST(test_random_trees)
{
    std::mt19937 g(3 + _i);
    for (int trial = 0; trial < 200; trial++) {
        const int n = 1 + (int)(g() % 8);
        int parent[8], dof[8];
        for (int s = 0; s < n; s++) {
            parent[s] = s == 0 ? -1 : (int)(g() % (s + 1)) - 1; /* a forest, parents first */
            dof[s] = (g() % 5 == 0) ? 1 : 6;
        }
        ck_assert(cd::iso::sensor_tree_valid(n, parent));
        double truth[8][6], res[8][6], out[8][6];
        std::normal_distribution<double> u(0, 10);
        for (int s = 0; s < n; s++)
            for (int i = 0; i < 6; i++)
                truth[s][i] = u(g);
        /* A sensor sees every segment whose sensor has it as an ancestor. */
        for (int s = 0; s < n; s++) {
            for (int i = 0; i < 6; i++)
                res[s][i] = 0;
            for (int t = 0; t < n; t++) {
                bool below = false;
                for (int a = t; a >= 0; a = parent[a])
                    if (a == s)
                        below = true;
                if (below)
                    for (int i = 0; i < 6; i++)
                        res[s][i] += truth[t][i];
            }
        }
        unsigned char partial[8];
        cd::iso::segment_wrenches(n, parent, dof, res, out, partial);
        for (int s = 0; s < n; s++) {
            for (int i = 0; i < 6; i++)
                ck_assert_msg(std::fabs(out[s][i] - truth[s][i]) < 1e-9, "tree trial %d segment %d", trial, s);
            bool expect_partial = dof[s] != 6;
            for (int c = 0; c < n; c++)
                if (parent[c] == s && dof[c] != 6)
                    expect_partial = true;
            ck_assert_int_eq(partial[s], expect_partial);
        }
    }
    int loop[3] = {2, 0, 1};
    ck_assert(!cd::iso::sensor_tree_valid(3, loop));
    int self[2] = {-1, 1};
    ck_assert(!cd::iso::sensor_tree_valid(2, self));
    int range[2] = {-1, 5};
    ck_assert(!cd::iso::sensor_tree_valid(2, range));
}
END_TEST

START_TEST(test_sensor_to_base)
{
    /* A force at point c; a sensor at (R, p) measures it as f_s = Rᵀf,
     * m_s = Rᵀ((c − p) × f). Converted, it must be (f, c × f). */
    std::mt19937 g(9);
    for (int k = 0; k < 100; k++) {
        Mat3 R = Eigen::Quaterniond(Eigen::Vector4d(rand_unit(g).x(), rand_unit(g).y(), rand_unit(g).z(), 0.7)
                                        .normalized())
                     .toRotationMatrix();
        Vec3 p = rand_unit(g) * 0.8, c = rand_unit(g) * 0.5, f = rand_unit(g) * 30;
        Vec3 fs = R.transpose() * f, ms = R.transpose() * ((c - p).cross(f));
        double ws[6] = {fs.x(), fs.y(), fs.z(), ms.x(), ms.y(), ms.z()}, wb[6];
        cd::iso::wrench_sensor_to_base(R, p, ws, wb);
        Vec3 mb = c.cross(f);
        for (int i = 0; i < 3; i++) {
            ck_assert(std::fabs(wb[i] - f[i]) < 1e-12);
            ck_assert(std::fabs(wb[3 + i] - mb[i]) < 1e-12);
        }
        /* moment_about(c) of the base wrench: a force through c has none. */
        ck_assert(cd::iso::moment_about(wb, c).norm() < 1e-12);
    }
}
END_TEST

/* ---- three contacts on the rig -------------------------------------------- */

struct Contact {
    int seg, link;
    Vec3 p_link; /* point in the link frame */
    Vec3 f;      /* base frame */
};

/* Base-frame point of a contact at the rig's current pose. */
static Vec3 contact_point(const Rig &r, const Contact &c)
{
    Pose L = r.link_pose(c.link);
    return L.R * c.p_link + L.p;
}

/* Sensor residuals (base frame, moment about base origin) of the contacts:
 * each sensor carries every contact on a link distal to it. */
static void sensor_residuals(const Rig &r, const std::vector<Contact> &cs, double res[][6])
{
    int ns = r.lm.nsegments;
    for (int s = 0; s < ns; s++)
        for (int i = 0; i < 6; i++)
            res[s][i] = 0;
    for (const Contact &c : cs) {
        double w[6];
        point_wrench(contact_point(r, c), c.f, w);
        for (int s = c.seg; s >= 0; s = cd_model_sensor_parent(r.m, s))
            for (int i = 0; i < 6; i++)
                res[s][i] += w[i];
    }
}

/* τ = Σ (∂p_c/∂q)ᵀ f_c by central differences of the forward kinematics. */
static void joint_residuals(Rig &r, const double *q0, const std::vector<Contact> &cs, double *tau)
{
    int n = cd_model_joint_count(r.m);
    double q[kMaxJoints];
    for (int j = 0; j < n; j++) {
        tau[j] = 0;
        for (int k = 0; k < n; k++)
            q[k] = q0[k];
        const double h = 1e-6;
        q[j] = q0[j] + h;
        r.pose(q);
        std::vector<Vec3> plus;
        for (const Contact &c : cs)
            plus.push_back(contact_point(r, c));
        q[j] = q0[j] - h;
        r.pose(q);
        for (size_t i = 0; i < cs.size(); i++)
            tau[j] += ((plus[i] - contact_point(r, cs[i])) / (2 * h)).dot(cs[i].f);
    }
    r.pose(q0);
}

/* A pushing contact on a shape of `link_name`, sampled like the surface
 * test (exposed point, inward force, clear line before it). */
static Contact sample_contact(const Rig &r, const char *link_name, double force, std::mt19937 &g)
{
    int link = r.link_index(link_name), s = cd_model_link_segment(r.m, link);
    ck_assert(link >= 0 && s >= 0);
    std::vector<int> shapes = r.segment_shapes(s);
    for (int attempt = 0; attempt < 5000; attempt++) {
        int k = shapes[g() % shapes.size()];
        if (r.lm.shapes[k].link != link)
            continue;
        Vec3 xs, ns;
        surface_point(r.lm.shapes[k], g, &xs, &ns);
        Pose S = r.shape_pose(k);
        Vec3 p = S.R * xs + S.p, n = S.R * ns;
        if (r.inside(shapes, p, 5e-4, nullptr, k))
            continue;
        Vec3 t = rand_unit(g);
        t = (t - t.dot(n) * n).normalized();
        Vec3 d = (-std::cos(0.4) * n + std::sin(0.4) * t).normalized();
        double a;
        int kk;
        if (r.march_entry(shapes, p, d, -1.2, -1e-3, 5e-4, &a, &kk) || r.inside(shapes, p - 1.2 * d, 0))
            continue;
        Pose L = r.link_pose(link);
        return Contact{s, link, L.R.transpose() * (p - L.p), force * d};
    }
    ck_abort_msg("no contact sample on %s", link_name);
    return Contact{};
}

START_TEST(test_three_contacts)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    const double *q = kQ[_i];
    r.pose(q);
    std::mt19937 g(21 + _i);
    std::vector<Contact> cs = {sample_contact(r, "panda_link3", 30, g), sample_contact(r, "ui_handle", 15, g),
                               sample_contact(r, "panda_hand", 20, g)};
    double res[CD_MAX_SENSORS][6], tau[kMaxJoints];
    sensor_residuals(r, cs, res);
    joint_residuals(r, q, cs, &tau[0]);
    cd::loc::State st;
    cd::loc::init(&st, r.lm);
    cd_contacts out;
    int on = 0;
    for (int s = 0; s < r.lm.nsegments; s++)
        on = std::max(on, r.lm.cfg.seg[s].on_ticks);
    int detect_events = 0;
    for (int t = 0; t < on; t++) {
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
        for (int e = 0; e < out.nevents; e++) {
            ck_assert_int_eq(out.event[e].kind, CD_CONTACT_EVENT_DETECT);
            ck_assert(out.event[e].tick == (uint64_t)r.lm.cfg.seg[out.event[e].segment].on_ticks);
            detect_events++;
        }
    }
    ck_assert_int_eq(detect_events, 3);
    ck_assert_int_eq(out.nactive, 3);
    for (const Contact &c : cs) {
        const cd_contact &o = out.contact[c.seg];
        ck_assert_msg((o.flags & CD_CONTACT_ACTIVE) && (o.flags & CD_CONTACT_LOCALIZED),
                      "segment %s flags 0x%x", cd_model_segment_name(r.m, c.seg), o.flags);
        ck_assert_int_eq(o.link, c.link);
        Vec3 p = contact_point(r, c);
        double e = (Vec3(o.point[0], o.point[1], o.point[2]) - p).norm();
        ck_assert_msg(e < 5e-4, "%s: point off by %.3f mm", cd_model_link_name(r.m, c.link), e * 1e3);
        for (int i = 0; i < 3; i++)
            ck_assert(std::fabs(o.force[i] - c.f[i]) < 1e-9);
        ck_assert_msg((o.flags & CD_CONTACT_JOINT_CHECKED) && !(o.flags & CD_CONTACT_JOINT_MISMATCH),
                      "%s: joint check flags 0x%x last %d expected %d", cd_model_link_name(r.m, c.link), o.flags,
                      o.last_joint, o.expected_joint);
        ck_assert(o.since_tick == (uint64_t)r.lm.cfg.seg[c.seg].on_ticks);
        fprintf(stderr, "3 contacts q%d: %-12s error %.4f mm, last joint %d, expected %d\n", _i,
                cd_model_link_name(r.m, c.link), e * 1e3, o.last_joint, o.expected_joint);
    }
    /* Independent check of the check's own torque model: the predicted
     * torques of each located contact match the finite-difference ones. */
    for (const Contact &c : cs) {
        double w[6], pred[kMaxJoints], fd[kMaxJoints];
        point_wrench(contact_point(r, c), c.f, w);
        cd::loc::joint_torques(r.lm, r.nodes(), c.link, w, pred);
        joint_residuals(r, q, {c}, fd);
        for (int j = 0; j < cd_model_joint_count(r.m); j++)
            ck_assert_msg(std::fabs(pred[j] - fd[j]) < 1e-6, "joint %d: %g vs %g", j, pred[j], fd[j]);
    }
    /* A torque on joint 7 that no located contact explains: the structure
     * and UI contacts (on links joint 7 does not move) disagree with it. */
    tau[6] += 5.0;
    cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
    ck_assert(out.contact[cs[0].seg].flags & CD_CONTACT_JOINT_MISMATCH);
    ck_assert(out.contact[cs[1].seg].flags & CD_CONTACT_JOINT_MISMATCH);
    ck_assert_int_eq(out.contact[cs[0].seg].last_joint, 6);
    ck_assert(out.joint_significant & ((uint64_t)1 << 6));
}
END_TEST

/* A tool-side wrench below its thresholds still loads the joints; the check
 * of a structure contact removes it (the tool segment hangs on fixed joints)
 * instead of reading it as a contradiction. */
START_TEST(test_joint_check_subthreshold_tool)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    /* Tolerances of a quiet arm (the check's logic, not the rig's levels). */
    for (int s = 0; s < r.lm.nsegments; s++) {
        r.lm.cfg.seg[s].noise_force = 0.2;
        r.lm.cfg.seg[s].noise_moment = 0.02;
    }
    for (int j = 0; j < r.lm.njoints; j++)
        r.lm.cfg.joint_threshold[j] = 0.3;
    const double *q = kQ[1];
    r.pose(q);
    std::mt19937 g(31);
    int ee = r.segment_index("ee_ft");
    Contact st_c = sample_contact(r, "panda_link2", 40, g);
    Contact tool = sample_contact(r, "panda_hand", 0.9 * r.lm.cfg.seg[ee].force_off, g);
    std::vector<Contact> cs = {st_c, tool};
    double res[CD_MAX_SENSORS][6], tau[kMaxJoints];
    sensor_residuals(r, cs, res);
    joint_residuals(r, q, cs, tau);
    /* Precondition: the tool wrench is significant at a joint distal to
     * everything the structure contact loads. */
    double wt[6], pt[kMaxJoints], ps[kMaxJoints], ws[6];
    point_wrench(contact_point(r, tool), tool.f, wt);
    point_wrench(contact_point(r, st_c), st_c.f, ws);
    cd::loc::joint_torques(r.lm, r.nodes(), tool.link, wt, pt);
    cd::loc::joint_torques(r.lm, r.nodes(), st_c.link, ws, ps);
    int n = cd_model_joint_count(r.m), exp_s = -1, last_t = -1;
    for (int j = 0; j < n; j++) {
        if (std::fabs(ps[j]) > r.lm.cfg.joint_threshold[j])
            exp_s = j;
        if (std::fabs(pt[j]) > r.lm.cfg.joint_threshold[j])
            last_t = j;
    }
    ck_assert_msg(last_t > exp_s, "fixture: tool torques not significant beyond joint %d", exp_s);
    cd::loc::State st;
    cd::loc::init(&st, r.lm);
    cd_contacts out;
    for (int t = 0; t < 50; t++)
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
    ck_assert(!(out.contact[ee].flags & CD_CONTACT_ACTIVE));
    const cd_contact &o = out.contact[st_c.seg];
    ck_assert(o.flags & CD_CONTACT_LOCALIZED);
    ck_assert_int_eq(o.link, st_c.link);
    ck_assert_msg((o.flags & CD_CONTACT_JOINT_CHECKED) && !(o.flags & CD_CONTACT_JOINT_MISMATCH),
                  "flags 0x%x last %d expected %d", o.flags, o.last_joint, o.expected_joint);
    ck_assert_int_eq(o.expected_joint, exp_s);
}
END_TEST

/* The whole contact step with three contacts allocates nothing. */
START_TEST(test_step_no_alloc)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    r.pose(kQ[0]);
    std::mt19937 g(5);
    std::vector<Contact> cs = {sample_contact(r, "panda_link1", 30, g), sample_contact(r, "ui_handle", 15, g),
                               sample_contact(r, "panda_leftfinger", 20, g)};
    double res[CD_MAX_SENSORS][6], tau[kMaxJoints];
    sensor_residuals(r, cs, res);
    joint_residuals(r, kQ[0], cs, tau);
    cd::loc::State st;
    cd::loc::init(&st, r.lm);
    cd_contacts out;
    /* The libccd engine too: force it on a copy of the model. */
    cd::loc::Model ccd_model = r.lm;
    for (auto &s : ccd_model.shapes)
        s.engine = cd::geom::Engine::Ccd;
    cd::loc::State st2;
    cd::loc::init(&st2, ccd_model);
    cd_contacts out2;
    long before = cd_test_alloc_count();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int t = 0; t < 50; t++) {
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
        cd::loc::step(ccd_model, &st2, res, tau, r.nodes(), &out2);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    long after = cd_test_alloc_count();
    ck_assert_msg(after == before, "%ld allocations in 100 contact steps", after - before);
    ck_assert_int_eq(out.nactive, 3);
    for (const cd_contact *o : {&out.contact[0], &out.contact[1], &out.contact[2]})
        ck_assert(o->flags & CD_CONTACT_LOCALIZED);
    for (int s = 0; s < 3; s++)
        ck_assert((Vec3(out.contact[s].point[0], out.contact[s].point[1], out.contact[s].point[2]) -
                   Vec3(out2.contact[s].point[0], out2.contact[s].point[1], out2.contact[s].point[2]))
                      .norm() < 1e-4);
}
END_TEST

START_TEST(test_rig_tree)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    int b = r.segment_index("base_ft"), u = r.segment_index("ui_ft"), e = r.segment_index("ee_ft");
    ck_assert(b >= 0 && u >= 0 && e >= 0);
    ck_assert_int_eq(r.lm.seg_parent[b], -1);
    ck_assert_int_eq(r.lm.seg_parent[u], b);
    ck_assert_int_eq(r.lm.seg_parent[e], b);
    /* Segment membership of the rig's links. */
    ck_assert_int_eq(cd_model_link_segment(r.m, r.link_index("rig_mount")), -1);
    ck_assert_int_eq(cd_model_link_segment(r.m, r.link_index("panda_link0")), b);
    ck_assert_int_eq(cd_model_link_segment(r.m, r.link_index("panda_link7")), b);
    ck_assert_int_eq(cd_model_link_segment(r.m, r.link_index("ui_handle")), u);
    ck_assert_int_eq(cd_model_link_segment(r.m, r.link_index("panda_hand")), e);
    /* The structure spans joints; the handle and the tool side do not. */
    ck_assert_int_eq(r.lm.seg_uniform_link[b], -1);
    ck_assert(r.lm.seg_uniform_link[u] >= 0 && r.lm.seg_uniform_link[e] >= 0);
}
END_TEST


/* ---- end to end through cd_step: the observer, then the contact step ------ */

/* The rig at rest at q with three contacts: joint torques and F/T readings a
 * static robot would show (ṗ̄ = 0 ⇒ τ̄ = n̄ − τ̄_ext, n̄ from cd_nbar at
 * q̇ = 0), fed to cd_step until the residuals have converged. The step's
 * contacts must be the three points; the loop allocates nothing. */
START_TEST(test_cd_step_end_to_end)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    const cd_model &M = *r.m;
    const double *q = kQ[1];
    r.pose(q);
    std::mt19937 g(77);
    std::vector<Contact> cs = {sample_contact(r, "panda_link2", 40, g), sample_contact(r, "ui_handle", 12, g),
                               sample_contact(r, "panda_rightfinger", 25, g)};
    std::vector<Vec3> truth;
    for (const Contact &c : cs)
        truth.push_back(contact_point(r, c));
    double ext[CD_MAX_SENSORS][6], tau_ext[kMaxJoints];
    sensor_residuals(r, cs, ext);
    joint_residuals(r, q, cs, tau_ext);
    double qd0[kMaxJoints] = {}, nbar[kMaxCoords];
    ck_assert_int_eq(cd_nbar(r.m, r.ws, q, qd0, nbar), 0);
    cd::StepInput in(7);
    memset(in.wrench, 0, sizeof in.wrench);
    const int n = cd_model_joint_count(r.m);
    for (int j = 0; j < n; j++) {
        in.q[j] = q[j];
        in.tau[j] = nbar[j] - tau_ext[j];
    }
    r.pose(q);
    for (int s = 0; s < cd_model_sensor_count(r.m); s++) {
        const cd::Sensor &S = M.sensors[s];
        const Pose &X = r.nodes()[S.node];
        /* External wrench on the distal subtree, sensor frame. */
        Vec3 fB(ext[s][0], ext[s][1], ext[s][2]), mB(ext[s][3], ext[s][4], ext[s][5]);
        Vec3 fs = X.R.transpose() * fB, ms = X.R.transpose() * (mB - X.p.cross(fB));
        Vec3 tf, tm; /* τ_s = n_s − τ_ext,s */
        for (int i = 0; i < 3; i++) {
            tf[i] = nbar[S.coord + i] - fs[i];
            tm[i] = nbar[S.coord + 3 + i] - ms[i];
        }
        /* The device reports R_devᵀ τ_s / sign (core: τ_s = sign R_dev reported). */
        Vec3 rf = S.R_dev.transpose() * tf / S.sign, rm = S.R_dev.transpose() * tm / S.sign;
        for (int i = 0; i < 3; i++) {
            in.wrench[s][i] = rf[i];
            in.wrench[s][3 + i] = rm[i];
        }
    }
    in.dt = 1.0 / 8000;
    cd::StepOutput out(7);
    /* 0.6 s: every residual within e^-30 of its limit. */
    long before = cd_test_alloc_count();
    Eigen::internal::set_is_malloc_allowed(false);
    int detects = 0, bad_rc = 0;
    /* No Check assertion inside the loop: Check's own bookkeeping allocates. */
    for (int t = 0; t < 4800; t++) {
        bad_rc += cd_step(r.m, r.ws, &in, &out) != 0;
        for (int e = 0; e < out.contacts.nevents; e++)
            detects += out.contacts.event[e].kind == CD_CONTACT_EVENT_DETECT;
    }
    Eigen::internal::set_is_malloc_allowed(true);
    long after = cd_test_alloc_count();
    ck_assert_msg(after == before, "%ld allocations in 4800 steps with contacts", after - before);
    ck_assert_int_eq(bad_rc, 0);
    ck_assert_int_eq(detects, 3);
    ck_assert_int_eq(out.contacts.nactive, 3);
    ck_assert(out.contacts.tick == 4800);
    for (size_t i = 0; i < cs.size(); i++) {
        const cd_contact &o = out.contacts.contact[cs[i].seg];
        ck_assert_msg(o.flags & CD_CONTACT_LOCALIZED, "segment %d flags 0x%x", cs[i].seg, o.flags);
        ck_assert_int_eq(o.link, cs[i].link);
        double e = (Vec3(o.point[0], o.point[1], o.point[2]) - truth[i]).norm();
        ck_assert_msg(e < 5e-4, "%s: %.3f mm", cd_model_link_name(r.m, o.link), e * 1e3);
        ck_assert_msg((o.flags & CD_CONTACT_JOINT_CHECKED) && !(o.flags & CD_CONTACT_JOINT_MISMATCH),
                      "%s: flags 0x%x last %d expected %d", cd_model_link_name(r.m, o.link), o.flags, o.last_joint,
                      o.expected_joint);
        fprintf(stderr, "cd_step end to end: %-17s %.4f mm, since tick %llu\n", cd_model_link_name(r.m, o.link),
                e * 1e3, (unsigned long long)o.since_tick);
    }
    /* Reset: detection starts over with the observer. */
    cd_observer_reset(r.ws);
    ck_assert_int_eq(cd_step(r.m, r.ws, &in, &out), 0);
    ck_assert_int_eq(out.contacts.nactive, 0);
    ck_assert(out.contacts.tick == 1);
}
END_TEST

/* cd_localize: the C entry the inspection tool uses. */
START_TEST(test_cd_localize_api)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    r.pose(kQ[0]);
    std::mt19937 g(8);
    Contact c = sample_contact(r, "panda_link1", 30, g);
    Vec3 p = contact_point(r, c);
    double w[6];
    point_wrench(p, c.f, w);
    cd_contact o;
    ck_assert_int_eq(cd_localize(r.m, r.ws, kQ[0], c.seg, w, &o), 0);
    ck_assert(o.flags & CD_CONTACT_LOCALIZED);
    ck_assert_int_eq(o.link, c.link);
    ck_assert((Vec3(o.point[0], o.point[1], o.point[2]) - p).norm() < 5e-4);
    ck_assert_int_eq(cd_localize(r.m, r.ws, kQ[0], 7, w, &o), CD_EINVAL);
    ck_assert_int_eq(cd_localize(r.m, r.ws, kQ[0], -1, w, &o), CD_EINVAL);
    w[2] = NAN;
    ck_assert_int_eq(cd_localize(r.m, r.ws, kQ[0], c.seg, w, &o), CD_ENUM);
}
END_TEST


/* ---- 1-axis sensors ------------------------------------------------------- */

/* Residuals of point contacts on a rig with 1-axis sensors, from the URDF
 * link tree alone: a sensor carries every contact on a link below its own
 * child link; a 1-axis sensor reports only the moment about its axis
 * (through its origin) as a pure moment. */
static void residuals_1axis(Rig &r, const std::vector<Contact> &cs, double res[][6])
{
    const int ns = cd_model_sensor_count(r.m);
    for (int s = 0; s < ns; s++) {
        double w[6] = {0, 0, 0, 0, 0, 0};
        for (const Contact &c : cs) {
            bool below = false;
            for (int l = c.link; l >= 0; l = cd_model_link_parent(r.m, l))
                below |= l == cd_model_sensor_link(r.m, s);
            if (!below)
                continue;
            double cw[6];
            point_wrench(contact_point(r, c), c.f, cw);
            for (int i = 0; i < 6; i++)
                w[i] += cw[i];
        }
        if (cd_model_sensor_dof(r.m, s) == 1) {
            double R[9], p[3], a[3];
            cd_ws_link_pose(r.ws, cd_model_sensor_link(r.m, s), R, p);
            cd_model_sensor_axis(r.m, s, a);
            Vec3 ab(R[0] * a[0] + R[1] * a[1] + R[2] * a[2], R[3] * a[0] + R[4] * a[1] + R[5] * a[2],
                    R[6] * a[0] + R[7] * a[1] + R[8] * a[2]);
            Vec3 mo = Vec3(w[3], w[4], w[5]) - Vec3(p[0], p[1], p[2]).cross(Vec3(w[0], w[1], w[2]));
            const double mu = ab.dot(mo);
            for (int i = 0; i < 3; i++) {
                w[i] = 0;
                w[3 + i] = mu * ab[i];
            }
        }
        for (int i = 0; i < 6; i++)
            res[s][i] = w[i];
    }
}

/* The layout (tests/unit/core/rig_1axis.yaml): base F/T, a 1-axis
 * sensor behind joint 4, the flange F/T, a 1-axis sensor after it. Each push
 * is detected on its own segment only, localized on its link, and the joint
 * check agrees; the tool push is attributed to the tool segment by the
 * tool sensor's torque (the wrist segment knows it only through the region
 * wrench), a push through the tool sensor's axis (no torque about it) by
 * where its line enters the geometry. */
START_TEST(test_one_axis_attribution)
{
    struct Case {
        const char *link, *segment;
        Vec3 p_link, f_link;
    } cases[] = {
        {"panda_hand", "tool_ts", Vec3(0.05, 0.02, 0.03), Vec3(-15.0, 4.0, 0.0)},
        {"ee_ft_link", "ee_ft", Vec3(0.0, 0.04, 0.015), Vec3(2.0, -15.0, 0.0)},
        {"panda_link5", "j4_ts", Vec3(-0.09, 0.0, -0.26), Vec3(15.0, 3.0, 0.0)},
        {"panda_link2", "base_ft", Vec3(0.09, 0.0, 0.0), Vec3(-15.0, 4.5, 0.0)},
        {"panda_hand", "tool_ts", Vec3(0.05, 0.0, 0.03), Vec3(-15.0, 0.0, 0.0)},  /* through the tool sensor's axis */
    };
    Rig r;
    ck_assert_msg(r.load("tests/unit/core/rig_1axis.yaml"), "%s", r.err);
    const double *q = kQ[0];
    r.pose(q);
    for (const Case &k : cases) {
        Contact c;
        c.link = r.link_index(k.link);
        c.seg = r.segment_index(k.segment);
        ck_assert(c.link >= 0 && c.seg >= 0);
        Pose L = r.link_pose(c.link);
        c.p_link = k.p_link;
        c.f = L.R * k.f_link;
        double res[CD_MAX_SENSORS][6], tau[kMaxJoints];
        residuals_1axis(r, {c}, res);
        joint_residuals(r, q, {c}, tau);
        cd::loc::State st;
        cd::loc::init(&st, r.lm);
        cd_contacts out;
        for (int t = 0; t < 10; t++) {
            cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
            for (int e = 0; e < out.nevents; e++)
                ck_assert_msg(out.event[e].segment == c.seg, "%s: detected on %s", k.link,
                              cd_model_segment_name(r.m, out.event[e].segment));
        }
        const cd_contact &o = out.contact[c.seg];
        ck_assert_int_eq(out.nactive, 1);
        ck_assert_msg((o.flags & CD_CONTACT_ACTIVE) && (o.flags & CD_CONTACT_LOCALIZED) &&
                          (o.flags & CD_CONTACT_ATTRIBUTED),
                      "%s: flags 0x%x", k.link, o.flags);
        ck_assert_msg(o.link == c.link, "%s: localized on %s", k.link, o.link >= 0 ? cd_model_link_name(r.m, o.link) : "-");
        double e = (Vec3(o.point[0], o.point[1], o.point[2]) - contact_point(r, c)).norm();
        ck_assert_msg(e < 1e-3, "%s: point off by %.3f mm", k.link, 1e3 * e);
        ck_assert_msg((o.flags & CD_CONTACT_JOINT_CHECKED) && !(o.flags & CD_CONTACT_JOINT_MISMATCH),
                      "%s: joint check flags 0x%x ratio %.2f", k.link, o.flags, o.check_ratio);
        fprintf(stderr, "1-axis rig: push on %-12s -> %-8s on %-12s %.4f mm, check ratio %.2f\n", k.link,
                cd_model_segment_name(r.m, c.seg), cd_model_link_name(r.m, o.link), 1e3 * e, o.check_ratio);
    }
    /* Without the attribution (the plain subtraction of segment_wrenches),
     * the tool push shows on the wrist and base segments: what the
     * attribution fixes. */
    Contact c;
    c.link = r.link_index("panda_hand");
    c.seg = r.segment_index("tool_ts");
    c.p_link = cases[0].p_link;
    c.f = r.link_pose(c.link).R * cases[0].f_link;
    double res[CD_MAX_SENSORS][6], plain[CD_MAX_SENSORS][6];
    residuals_1axis(r, {c}, res);
    cd::iso::segment_wrenches(r.lm.nsegments, r.lm.seg_parent.data(), r.lm.seg_dof.data(), res, plain, nullptr);
    ck_assert(Vec3(plain[r.segment_index("ee_ft")][0], plain[r.segment_index("ee_ft")][1],
                   plain[r.segment_index("ee_ft")][2]).norm() > 10);
}
END_TEST

/* A contact found on another link than the one that moves the joints the
 * residuals say: the check flags it. The located force and point are right,
 * only its link is swapped for one that joints 6 and 7 do not move. */
START_TEST(test_joint_check_wrong_link)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    /* Tolerances of a quiet arm (the check's logic, not the rig's levels). */
    for (int s = 0; s < r.lm.nsegments; s++) {
        r.lm.cfg.seg[s].noise_force = 0.5;
        r.lm.cfg.seg[s].noise_moment = 0.1;
    }
    for (int j = 0; j < r.lm.njoints; j++)
        r.lm.cfg.joint_threshold[j] = 0.3;
    const double *q = kQ[1];
    r.pose(q);
    std::mt19937 g(5);
    Contact c = sample_contact(r, "panda_link7", 20, g);
    double res[CD_MAX_SENSORS][6], tau[kMaxJoints];
    sensor_residuals(r, {c}, res);
    joint_residuals(r, q, {c}, tau);
    cd::loc::State st;
    cd::loc::init(&st, r.lm);
    cd_contacts out;
    for (int t = 0; t < 10; t++)
        cd::loc::step(r.lm, &st, res, tau, r.nodes(), &out);
    cd_contact &o = out.contact[c.seg];
    ck_assert(o.flags & CD_CONTACT_JOINT_CHECKED);
    ck_assert_msg(!(o.flags & CD_CONTACT_JOINT_MISMATCH), "right link flagged (ratio %.2f)", o.check_ratio);
    const double right = o.check_ratio;
    o.link = r.link_index("panda_link5");
    cd::loc::joint_check(r.lm, r.nodes(), tau, st.scratch.data(), &out);
    ck_assert_msg((o.flags & CD_CONTACT_JOINT_MISMATCH) && o.last_joint >= 5, "wrong link not flagged: ratio %.2f, last %d",
                  o.check_ratio, o.last_joint);
    fprintf(stderr, "joint check: right link ratio %.3f, link 5 instead of 7: ratio %.2f (last joint %d)\n", right,
            o.check_ratio, o.last_joint);
}
END_TEST

/* Hand-over: while the identification residuals are below settle_fraction of
 * the detection ones, the contact carries the detection wrench (SETTLING)
 * and no joint check; once there it carries the identification wrench, and
 * stays settled until released. */
START_TEST(test_settling_handover)
{
    Rig r;
    ck_assert_msg(r.load(), "%s", r.err);
    const double *q = kQ[0];
    r.pose(q);
    std::mt19937 g(12);
    Contact c = sample_contact(r, "panda_hand", 20, g);
    double full[CD_MAX_SENSORS][6], part[CD_MAX_SENSORS][6], tau[kMaxJoints], tau_part[kMaxJoints];
    sensor_residuals(r, {c}, full);
    joint_residuals(r, q, {c}, tau);
    const double frac = r.lm.cfg.seg[c.seg].settle_fraction;
    auto scaled = [&](double k) {
        for (int s = 0; s < CD_MAX_SENSORS; s++)
            for (int i = 0; i < 6; i++)
                part[s][i] = k * full[s][i];
        for (int j = 0; j < kMaxJoints; j++)
            tau_part[j] = k * tau[j];
    };
    cd::loc::State st;
    cd::loc::init(&st, r.lm);
    cd_contacts out;
    scaled(0.5 * frac);
    for (int t = 0; t < 5; t++)
        cd::loc::step(r.lm, &st, part, tau_part, full, tau, r.nodes(), &out);
    const cd_contact &o = out.contact[c.seg];
    ck_assert(o.flags & CD_CONTACT_ACTIVE);
    ck_assert_msg((o.flags & CD_CONTACT_SETTLING) && !(o.flags & CD_CONTACT_JOINT_CHECKED), "flags 0x%x", o.flags);
    ck_assert(std::fabs(o.force[0] - c.f[0]) < 1e-9 && (o.flags & CD_CONTACT_LOCALIZED));
    scaled(1.02 * frac);
    cd::loc::step(r.lm, &st, part, tau_part, full, tau, r.nodes(), &out);
    ck_assert_msg(!(o.flags & CD_CONTACT_SETTLING) && (o.flags & CD_CONTACT_JOINT_CHECKED), "flags 0x%x", o.flags);
    ck_assert(std::fabs(o.force[0] - 1.02 * frac * c.f[0]) < 1e-9);
    ck_assert(!(o.flags & CD_CONTACT_JOINT_MISMATCH));
    scaled(0.3);  /* settled stays settled */
    cd::loc::step(r.lm, &st, part, tau_part, full, tau, r.nodes(), &out);
    ck_assert(!(o.flags & CD_CONTACT_SETTLING));
    ck_assert(std::fabs(o.force[0] - 0.3 * c.f[0]) < 1e-9);
}
END_TEST

extern "C" Suite *suite_isolation(void)
{
    Suite *s = suite_create("isolation");
    TCase *tc = tcase_create("isolation");
    tcase_set_timeout(tc, 60);
    tcase_add_loop_test(tc, test_random_trees, 0, 2);
    tcase_add_test(tc, test_sensor_to_base);
    tcase_add_test(tc, test_rig_tree);
    tcase_add_loop_test(tc, test_three_contacts, 0, 2);
    tcase_add_test(tc, test_joint_check_subthreshold_tool);
    tcase_add_test(tc, test_step_no_alloc);
    tcase_add_test(tc, test_cd_step_end_to_end);
    tcase_add_test(tc, test_cd_localize_api);
    tcase_add_test(tc, test_one_axis_attribution);
    tcase_add_test(tc, test_joint_check_wrong_link);
    tcase_add_test(tc, test_settling_handover);
    suite_add_tcase(s, tc);
    return s;
}
