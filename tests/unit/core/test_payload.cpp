/*
 * tests/unit/core/test_payload.cpp - payloads in the core: the presets and
 * their errors, a payload that is exactly a rigid body (against the same body
 * declared in the YAML and against its analytic weight), the swap between two
 * steps against an observer that ran on the new model all along (no jump),
 * the swap allocating nothing, validation, and the static identification
 * against readings generated from a known payload.
 */
#include <cmath>
#include "core/step_io.hpp"
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/contactd_core.h"
#include "tests/unit/core/alloc_count.h"
#include "tests/unit/core/file_util.h"

#include <check.h>

// Stack arrays of the tests (their rigs have fewer joints; the core has no bound).
static constexpr int kMaxJoints = 64, kMaxCoords = kMaxJoints + 6 * CD_MAX_SENSORS;

using namespace filetest;

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

cd_model *load(const std::string &path)
{
    cd_model *m = nullptr;
    char err[1024];
    int rc = cd_model_load(path.c_str(), &m, err, sizeof err);
    ck_assert_msg(rc == 0, "%s", err);
    return m;
}

// The rig with its YAML changed by one edit, in a directory of its own.
std::string rig_with(const std::string &from, const std::string &to, std::string *text = nullptr)
{
    std::string d = tmpdir("cd_test_payload");
    std::string y = slurp("config/rig.yaml");
    if (!from.empty())
        y = edit(y, from, to);
    spit(d + "/rig.yaml", y);
    spit(d + "/rig.urdf", slurp("config/rig.urdf"));
    if (text)
        *text = y;
    return d + "/rig.yaml";
}

void expect_error(const std::string &from, const std::string &to, int code, const std::string &line_text,
                  const std::string &want)
{
    std::string text;
    std::string y = rig_with(from, to, &text);
    cd_model *m = (cd_model *)0x1;
    char err[1024];
    int rc = cd_model_load(y.c_str(), &m, err, sizeof err);
    printf("  [%d] %s\n", rc, err);
    ck_assert_msg(rc == code, "code %d, expected %d: %s", rc, code, err);
    ck_assert_ptr_null(m);
    std::string prefix = y + ":" + std::to_string(line_of(text, line_text)) + ": ";
    ck_assert_msg(std::string(err).rfind(prefix, 0) == 0, "'%s' does not start with '%s'", err, prefix.c_str());
    ck_assert_msg(strstr(err, want.c_str()), "'%s' lacks '%s'", err, want.c_str());
}

cd_payload preset(const cd_model *m, const char *name)
{
    int i = cd_model_payload_find(m, name);
    ck_assert_int_ge(i, 0);
    cd_payload p;
    ck_assert_int_eq(cd_model_payload_preset(m, i, &p), 0);
    return p;
}

void apply(const cd_model *m, cd_ws *ws, const cd_payload *p)
{
    cd_payload_prepared pp;
    char why[256];
    ck_assert_msg(cd_payload_prepare(m, p, &pp, why, sizeof why) == 0, "%s", why);
    ck_assert_int_eq(cd_ws_apply_payload(ws, &pp), 0);
}

// A moving robot: every joint on its own sinusoid (0.5-1.4 rad/s), torques
// and wrenches smooth and arbitrary (the identity under test holds for any
// input sequence, physical or not).
void input_at(int k, double dt, cd_input *in)
{
    memset(in->wrench, 0, sizeof in->wrench);
    in->dt = dt;
    const double t = k * dt;
    static const double q0[7] = { 0.1, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7 };
    for (int j = 0; j < 7; j++) {
        double w = 2 * M_PI * (0.3 + 0.07 * j), a = 0.35;
        in->q[j] = q0[j] + a * std::sin(w * t + j);
        in->qd[j] = a * w * std::cos(w * t + j);
        in->tau[j] = 3.0 * std::sin(1.3 * t + 0.5 * j) + (j == 1 ? -20 : 0) + (j == 3 ? 12 : 0);
    }
    for (int s = 0; s < 3; s++)
        for (int i = 0; i < 6; i++)
            in->wrench[s][i] = (i < 3 ? 4.0 : 0.3) * std::sin(0.9 * t + s + 0.7 * i) + (s == 0 && i == 2 ? -170 : 0);
}

} // namespace

START_TEST(t_presets)
{
    cd_model *m = load("config/rig.yaml");
    ck_assert_int_eq(cd_model_payload_count(m), 2);
    ck_assert_int_eq(cd_model_payload_startup(m), -1);
    ck_assert_str_eq(cd_model_link_name(m, cd_model_payload_link(m)), "panda_hand_tcp");
    cd_payload p = preset(m, "part_2kg");
    ck_assert_str_eq(p.name, "part_2kg");
    ck_assert_int_eq(p.link, cd_model_link_index(m, "panda_hand_tcp"));
    ck_assert(p.mass == 2.0 && p.com[2] == 0.025 && p.inertia[3] == 0.003017);
    ck_assert_int_eq(cd_model_payload_find(m, "nosuch"), -1);
    double mm, rr;
    ck_assert_int_eq(cd_model_payload_limits(m, &mm, &rr), 0);
    ck_assert(mm == 3.0 && rr == 0.2);
    cd_ws *ws = cd_ws_new(m);
    cd_payload now;
    ck_assert_int_eq(cd_ws_payload(ws, &now), 0);
    ck_assert(now.mass == 0 && now.link == -1 && now.name[0] == 0);
    cd_ws_free(ws);
    cd_model_free(m);

    // The default link without payloads.link: the deepest link fixed to the
    // tool sensor (the fingers hang on locked prismatic joints: not them).
    m = load(rig_with("  link: panda_hand_tcp   # where", "  # link: panda_hand_tcp   # where"));
    ck_assert_str_eq(cd_model_link_name(m, cd_model_payload_link(m)), "panda_hand_tcp");
    cd_model_free(m);

    // A preset active at start-up is in every new workspace.
    m = load(rig_with("  active: none", "  active: part_500g"));
    ck_assert_int_eq(cd_model_payload_startup(m), cd_model_payload_find(m, "part_500g"));
    ws = cd_ws_new(m);
    ck_assert_int_eq(cd_ws_payload(ws, &now), 0);
    ck_assert_str_eq(now.name, "part_500g");
    ck_assert(now.mass == 0.5);
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

START_TEST(t_preset_errors)
{
    const std::string p2 = "    - {name: part_500g, mass: 0.5, com: [0, 0, 0.02]}";
    expect_error(p2, "    - {name: part_500g, mass: 4.5, com: [0, 0, 0.02]}", CD_EPARSE, "mass: 4.5",
                 "key 'payloads.presets[1]': mass 4.5 kg: expected more than 0 and at most payloads.max_mass (3 kg)");
    expect_error(p2, "    - {name: part_500g, mass: 0, com: [0, 0, 0.02]}", CD_EPARSE, "mass: 0,", "mass 0 kg");
    expect_error(p2, "    - {name: part_500g, mass: 0.5, com: [0, 0.3, 0.02]}", CD_EPARSE, "com: [0, 0.3",
                 "expected at most payloads.max_com_radius (0.2 m) from the link's origin");
    expect_error(p2, "    - {name: part_500g, mass: 0.5, inertia: [0.001, 0, 0, 0.001, 0, 0.005]}", CD_EPARSE,
                 "inertia: [0.001", "triangle");
    expect_error(p2, "    - {name: part_500g, mass: 0.5, link: nosuch}", CD_EMODEL, "link: nosuch",
                 "key 'payloads.presets[1].link': unknown link 'nosuch'");
    expect_error(p2, "    - {name: part_500g, mass: 0.5, link: rig_mount}", CD_EPARSE, "link: rig_mount",
                 "link 'rig_mount' is fixed to the world");
    expect_error(p2, "    - {name: part_2kg, mass: 0.5}", CD_EPARSE, "name: part_2kg, mass: 0.5",
                 "duplicate preset name 'part_2kg'");
    expect_error(p2, "    - {name: part_500g, com: [0, 0, 0.02]}", CD_EPARSE, "name: part_500g, com",
                 "key 'payloads.presets[1].mass': missing");
    expect_error(p2, "    - {name: part_500g, mass: 0.5, colour: red}", CD_EPARSE, "colour: red",
                 "key 'payloads.presets[1].colour': unknown key");
    expect_error("  active: none", "  active: part_1kg", CD_EPARSE, "active: part_1kg",
                 "key 'payloads.active': unknown preset 'part_1kg'");
    expect_error("  max_mass: 3.0 ", "  max_mass: -1 ", CD_EPARSE, "max_mass: -1",
                 "key 'payloads.max_mass': expected a positive number");
    expect_error("  max_mass: 3.0 ", "  max_payload: 3.0 ", CD_EPARSE, "max_payload",
                 "key 'payloads.max_payload': unknown key");
}
END_TEST

/* A payload is a rigid body: the same body declared in the YAML
 * (model.attach) gives the same M, g, p̄ and n̄ at any state. */
START_TEST(t_payload_is_a_body)
{
    cd_model *m = load("config/rig.yaml");
    cd_model *ref = load(rig_with("  sensors:\n    - name: base_ft",
                                  "  attach:\n    - {name: part, parent: panda_hand_tcp, mass: 2.0, com: [0, 0, 0.025],\n"
                                  "       inertia: [0.002417, 0, 0, 0.003017, 0, 0.002733]}\n"
                                  "  sensors:\n    - name: base_ft"));
    cd_ws *ws = cd_ws_new(m), *wr = cd_ws_new(ref);
    cd_payload p = preset(m, "part_2kg");
    apply(m, ws, &p);
    const int n = 7, nbar = cd_model_coord_count(m);
    ck_assert_int_eq(nbar, cd_model_coord_count(ref));
    double worst = 0;
    for (int trial = 0; trial < 5; trial++) {
        cd::StepInput in(7);
        input_at(997 * trial + 13, 1e-3, &in);
        double a[kMaxCoords], b[kMaxCoords], M1[49], M2[49];
        ck_assert_int_eq(cd_mass_matrix(m, ws, in.q, M1), 0);
        ck_assert_int_eq(cd_mass_matrix(ref, wr, in.q, M2), 0);
        for (int i = 0; i < n * n; i++)
            worst = std::max(worst, std::fabs(M1[i] - M2[i]));
        ck_assert_int_eq(cd_gravity(m, ws, in.q, a), 0);
        ck_assert_int_eq(cd_gravity(ref, wr, in.q, b), 0);
        for (int i = 0; i < n; i++)
            worst = std::max(worst, std::fabs(a[i] - b[i]) / 10);
        ck_assert_int_eq(cd_momentum(m, ws, in.q, in.qd, a), 0);
        ck_assert_int_eq(cd_momentum(ref, wr, in.q, in.qd, b), 0);
        for (int i = 0; i < nbar; i++)
            worst = std::max(worst, std::fabs(a[i] - b[i]));
        ck_assert_int_eq(cd_nbar(m, ws, in.q, in.qd, a), 0);
        ck_assert_int_eq(cd_nbar(ref, wr, in.q, in.qd, b), 0);
        for (int i = 0; i < nbar; i++)
            worst = std::max(worst, std::fabs(a[i] - b[i]) / 10);
    }
    printf("payload vs the same body in the YAML: largest difference %.2e\n", worst);
    ck_assert_msg(worst < 1e-12, "payload and attached body differ by %g", worst);
    // And the observer on them: every residual of both bandwidths, through
    // the held-input rule's F/T jump correction B = M̄_sq M⁻¹ (which must
    // see the payload too), over 2000 steps of the same inputs.
    {
        cd_ws *sa = cd_ws_new(m), *sb = cd_ws_new(ref);
        apply(m, sa, &p);
        double wstep = 0;
        cd::StepOutput oa(7), ob(7);
        for (int k = 0; k < 2000; k++) {
            cd::StepInput in(7);
            input_at(k, 1.0 / 8000, &in);
            ck_assert_int_eq(cd_step(m, sa, &in, &oa), 0);
            ck_assert_int_eq(cd_step(ref, sb, &in, &ob), 0);
            for (int j = 0; j < n; j++)
                wstep = std::max({ wstep, std::fabs(oa.r_joint[j] - ob.r_joint[j]),
                                   std::fabs(oa.r_joint_detect[j] - ob.r_joint_detect[j]) });
            for (int s2 = 0; s2 < (nbar - n) / 6; s2++)
                for (int c = 0; c < 6; c++)
                    wstep = std::max({ wstep, std::fabs(oa.r_sensor[s2][c] - ob.r_sensor[s2][c]),
                                       std::fabs(oa.r_sensor_base_detect[s2][c] - ob.r_sensor_base_detect[s2][c]) });
        }
        printf("observer with the payload vs with the body in the YAML, 2000 steps: largest difference %.2e\n",
               wstep);
        ck_assert_msg(wstep < 1e-9, "observer residuals differ by %g", wstep);
        cd_ws_free(sa);
        cd_ws_free(sb);
    }
    // And the payload made a difference (the comparison is not vacuous).
    cd_ws *w0 = cd_ws_new(m);
    cd::StepInput in(7);
    input_at(13, 1e-3, &in);
    double a[kMaxCoords], b[kMaxCoords];
    cd_nbar(m, w0, in.q, in.qd, a);
    cd_nbar(m, ws, in.q, in.qd, b);
    const int ce = cd_model_sensor_coord(m, 2);
    double dn = 0;
    for (int i = 0; i < 3; i++)
        dn += (a[ce + i] - b[ce + i]) * (a[ce + i] - b[ce + i]);
    ck_assert_msg(std::sqrt(dn) > 15.0, "payload invisible on ee_ft (%g N)", std::sqrt(dn));
    cd_ws_free(w0);
    cd_ws_free(ws);
    cd_ws_free(wr);
    cd_model_free(ref);
    cd_model_free(m);
}
END_TEST

/* At rest the tool sensor expects the payload's weight in addition: its n̄
 * grows by −[m g_s; c_s × m g_s] (sensor frame, c_s the payload's centre of
 * mass there), the base sensor's force by −m g; the handle sees nothing. */
START_TEST(t_static_weight_analytic)
{
    cd_model *m = load("config/rig.yaml");
    cd_ws *w0 = cd_ws_new(m), *w1 = cd_ws_new(m);
    cd_payload p = preset(m, "part_2kg");
    p.com[0] = 0.03;
    p.com[1] = -0.02;
    apply(m, w1, &p);
    const int ee = 2, ce = cd_model_sensor_coord(m, ee), cb = cd_model_sensor_coord(m, 0),
              cu = cd_model_sensor_coord(m, 1);
    double g[3];
    cd_model_gravity_vector(m, g);
    Vec3 g0(g[0], g[1], g[2]);
    double worst = 0;
    for (int trial = 0; trial < 4; trial++) {
        cd::StepInput in(7);
        input_at(1500 * trial + 7, 1e-3, &in);
        double zero[kMaxJoints] = {}, a[kMaxCoords], b[kMaxCoords];
        cd_nbar(m, w0, in.q, zero, a);
        cd_nbar(m, w1, in.q, zero, b);
        double Rs[9], ps[3], Rl[9], pl[3];
        cd_ws_link_pose(w1, cd_model_sensor_link(m, ee), Rs, ps);
        cd_ws_link_pose(w1, p.link, Rl, pl);
        Mat3 RS = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Rs);
        Mat3 RL = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Rl);
        Vec3 c_base = Vec3(pl[0], pl[1], pl[2]) + RL * Vec3(p.com[0], p.com[1], p.com[2]);
        Vec3 cs = RS.transpose() * (c_base - Vec3(ps[0], ps[1], ps[2]));
        Vec3 F = p.mass * (RS.transpose() * g0);
        Vec3 M = cs.cross(F);
        for (int i = 0; i < 3; i++) {
            worst = std::max(worst, std::fabs((b[ce + i] - a[ce + i]) + F[i]));
            worst = std::max(worst, std::fabs((b[ce + 3 + i] - a[ce + 3 + i]) + M[i]));
            worst = std::max(worst, std::fabs(b[cu + i] - a[cu + i]) + std::fabs(b[cu + 3 + i] - a[cu + 3 + i]));
        }
        // Base sensor frame = base frame on the rig (z up): force −m g.
        Vec3 Fb = Vec3(b[cb], b[cb + 1], b[cb + 2]) - Vec3(a[cb], a[cb + 1], a[cb + 2]);
        worst = std::max(worst, (Fb + p.mass * g0).norm());
    }
    printf("static payload wrench against m g, c x m g: %.2e\n", worst);
    ck_assert_msg(worst < 1e-10, "worst %g", worst);
    cd_ws_free(w0);
    cd_ws_free(w1);
    cd_model_free(m);
}
END_TEST

namespace {

// Runs A (swapping `from` -> `to` before step ks) and B (on `to` all
// along) through the same inputs; returns the largest departure of A − B
// from what core/observer.cpp derives (the decay of their difference at the
// swap, and the first interval's load half from the old model), and the
// jump a swap without re-basing would make (K Δp̄ / (1 + KΔt/2) of the last
// state).
void swap_against_reference(const cd_payload *from, const cd_payload *to, int mode, int disc, double *dev,
                            double *dev_sensor, double *naive)
{
    cd_model *m = load("config/rig.yaml");
    cd_ws *A = cd_ws_new(m), *B = cd_ws_new(m), *scratch = cd_ws_new(m), *scratch_to = cd_ws_new(m);
    ck_assert_int_eq(cd_ws_set_mode(A, mode), 0);
    ck_assert_int_eq(cd_ws_set_mode(B, mode), 0);
    ck_assert_int_eq(cd_ws_set_discretization(A, disc), 0);
    ck_assert_int_eq(cd_ws_set_discretization(B, disc), 0);
    if (from)
        apply(m, A, from);
    if (to) {
        apply(m, B, to);
        apply(m, scratch_to, to);
    }
    if (from)
        apply(m, scratch, from);
    const double dt = 1.0 / 8000;
    const int ks = 2000, kend = 6000, nbar = cd_model_coord_count(m);
    const int nc = mode == CD_MODE_EXTENDED ? nbar : 7;
    std::vector<double> a(nbar), c(nbar), d0(nbar), dn(nbar);
    for (int i = 0; i < nbar; i++) {
        // The residual's decay per step: Tustin's, or the exact one of the
        // held-input rule; the load half of the first interval is (1 − a)/2
        // in both (core/observer.cpp).
        double h = 0.5 * cd_model_gain(m, i) * dt;
        a[i] = disc == CD_DISCRETE_TRAPEZOID ? (1 - h) / (1 + h) : std::exp(-cd_model_gain(m, i) * dt);
        c[i] = 0.5 * (1 - a[i]);
    }
    cd::StepOutput oa(7), ob(7);
    cd::StepInput in(7);
    auto res = [&](const cd_output &o, int i) { return i < 7 ? o.r_joint[i] : o.r_sensor[(i - 7) / 6][(i - 7) % 6]; };
    *dev = 0;
    *dev_sensor = 0;
    *naive = 0;
    for (int k = 0; k < kend; k++) {
        input_at(k, dt, &in);
        if (k == ks) {
            for (int i = 0; i < nc; i++)
                d0[i] = res(oa, i) - res(ob, i);
            // What a swap without re-basing would add: K Δp̄ at the last state.
            cd::StepInput last(7);
            input_at(k - 1, dt, &last);
            double p1[kMaxCoords], p2[kMaxCoords], n1[kMaxCoords], n2[kMaxCoords];
            cd_momentum(m, scratch, last.q, last.qd, p1);
            cd_momentum(m, scratch_to, last.q, last.qd, p2);
            cd_nbar(m, scratch, last.q, last.qd, n1);
            cd_nbar(m, scratch_to, last.q, last.qd, n2);
            for (int i = 0; i < nc; i++) {
                double K = cd_model_gain(m, i);
                *naive = std::max(*naive, std::fabs(K * (p2[i] - p1[i]) / (1 + 0.5 * K * dt)));
                dn[i] = n2[i] - n1[i];
            }
            cd_payload_prepared pp;
            char why[256];
            ck_assert_msg(cd_payload_prepare(m, to, &pp, why, sizeof why) == 0, "%s", why);
            ck_assert_int_eq(cd_ws_apply_payload(A, &pp), 0);
        }
        ck_assert_int_eq(cd_step(m, A, &in, &oa), 0);
        ck_assert_int_eq(cd_step(m, B, &in, &ob), 0);
        if (k >= ks) {
            for (int i = 0; i < nc; i++) {
                // The old memory decays; the first interval's load is the
                // old model's at its start (core/observer.cpp).
                double want = std::pow(a[i], k - ks + 1) * d0[i] - std::pow(a[i], k - ks) * c[i] * dn[i];
                double &d = i < 7 ? *dev : *dev_sensor;
                d = std::max(d, std::fabs(res(oa, i) - res(ob, i) - want));
            }
            // (The detection residuals are not held to this identity: they
            // take the payload's load as their filtered readings would show
            // it, tests/unit/daemon/test_commands.c t_payload_grasp.)
        }
    }
    cd_ws_free(A);
    cd_ws_free(B);
    cd_ws_free(scratch);
    cd_ws_free(scratch_to);
    cd_model_free(m);
}

} // namespace

/* The swap re-bases the integrator: after it, A is B (an observer on the new
 * model from the start) plus the filter's own decay of their difference at
 * the swap and of the first interval's half-old load; no jump. Grasp (none
 * -> part), release (part -> none) and a change of part, in the extended and
 * the classical observer. */
START_TEST(t_swap_without_jump)
{
    cd_model *m = load("config/rig.yaml");
    cd_payload big = preset(m, "part_2kg"), small = preset(m, "part_500g");
    cd_model_free(m);
    struct { const cd_payload *from, *to; int mode; const char *what; } cases[] = {
        { nullptr, &big, CD_MODE_EXTENDED, "grasp" },
        { &big, nullptr, CD_MODE_EXTENDED, "release" },
        { &big, &small, CD_MODE_EXTENDED, "change" },
        { nullptr, &big, CD_MODE_CLASSICAL, "grasp, classical" },
    };
    for (auto &c : cases)
        for (int disc : { CD_DISCRETE_TRAPEZOID, CD_DISCRETE_ZOH }) {
            double dev, dev_s, naive;
            swap_against_reference(c.from, c.to, c.mode, disc, &dev, &dev_s, &naive);
            const char *dn = disc == CD_DISCRETE_ZOH ? "zoh" : "trapezoid";
            printf("swap (%s, %s): joint residuals off the reference by %.2e, sensor residuals by %.2e; "
                   "a swap without re-basing would jump %.1f\n", c.what, dn, dev, dev_s, naive);
            ck_assert_msg(naive > 5.0, "%s: the motion is too slow for the test to mean anything (%g)", c.what,
                          naive);
            ck_assert_msg(dev < 1e-7, "%s, %s: A's joint residuals depart from the reference by %g", c.what, dn,
                          dev);
            // Under zoh the sensor rows use B = M̄_sq M⁻¹, recomputed at the
            // step after the swap in A and on its own schedule in the
            // reference: for up to kJumpRefreshTicks steps their B differ by
            // its change with q, which the decoupling run bounds at 1.9e-4 N
            // (core/dynamics.hpp). Under the trapezoid the identity is exact.
            const double tol = disc == CD_DISCRETE_ZOH ? 1.9e-4 : 1e-7;
            ck_assert_msg(dev_s < tol, "%s, %s: A's sensor residuals depart from the reference by %g", c.what, dn,
                          dev_s);
        }
}
END_TEST

/* Preparing allocates what it likes; applying and the steps after do not. */
START_TEST(t_swap_allocates_nothing)
{
    cd_model *m = load("config/rig.yaml");
    cd_ws *ws = cd_ws_new(m);
    cd_payload p = preset(m, "part_2kg");
    cd_payload_prepared on, off;
    ck_assert_int_eq(cd_payload_prepare(m, &p, &on, nullptr, 0), 0);
    ck_assert_int_eq(cd_payload_prepare(m, nullptr, &off, nullptr, 0), 0);
    cd::StepInput in(7);
    cd::StepOutput out(7);
    input_at(0, 1.0 / 8000, &in);
    cd_step(m, ws, &in, &out);
    long before = cd_test_alloc_count();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int k = 1; k < 400; k++) {
        input_at(k, 1.0 / 8000, &in);
        if (k % 50 == 0)
            cd_ws_apply_payload(ws, (k / 50) % 2 ? &on : &off);
        cd_step(m, ws, &in, &out);
    }
    cd_payload now;
    cd_ws_payload(ws, &now);
    Eigen::internal::set_is_malloc_allowed(true);
    long after = cd_test_alloc_count();
    ck_assert_msg(after == before, "%ld allocations in apply/step", after - before);
    ck_assert(now.mass == 2.0);   // 7 swaps, the last one on
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

START_TEST(t_check)
{
    cd_model *m = load("config/rig.yaml");
    cd_payload p = preset(m, "part_2kg");
    char why[256];
    ck_assert_int_eq(cd_payload_check(m, &p, why, sizeof why), 0);
    struct { void (*edit)(cd_payload &); const char *want; } cases[] = {
        { [](cd_payload &q) { q.mass = -1; }, "mass -1 kg: expected more than 0" },
        { [](cd_payload &q) { q.mass = NAN; }, "mass nan kg" },
        { [](cd_payload &q) { q.mass = 3.01; }, "at most payloads.max_mass (3 kg)" },
        { [](cd_payload &q) { q.com[1] = 0.25; }, "max_com_radius (0.2 m)" },
        { [](cd_payload &q) { q.com[2] = INFINITY; }, "centre of mass" },
        { [](cd_payload &q) { q.inertia[0] = -1e-3; }, "inertia [" },
        { [](cd_payload &q) { q.inertia[1] = 0.01; }, "inertia [" },
        { [](cd_payload &q) { q.link = 9999; }, "link 9999: expected a link of the model" },
        { [](cd_payload &q) { q.link = 0; }, "is fixed to the world" },
    };
    for (auto &c : cases) {
        cd_payload q = p;
        c.edit(q);
        ck_assert_int_eq(cd_payload_check(m, &q, why, sizeof why), CD_EINVAL);
        printf("  refused: %s\n", why);
        ck_assert_msg(strstr(why, c.want), "'%s' lacks '%s'", why, c.want);
        cd_payload_prepared pp;
        ck_assert_int_eq(cd_payload_prepare(m, &q, &pp, nullptr, 0), CD_EINVAL);
    }
    // Prepared for another model: refused, nothing changed.
    cd_model *other = load("config/rig.yaml");
    cd_ws *ws = cd_ws_new(m);
    cd_payload_prepared pp;
    ck_assert_int_eq(cd_payload_prepare(other, &p, &pp, nullptr, 0), 0);
    ck_assert_int_eq(cd_ws_apply_payload(ws, &pp), CD_EINVAL);
    cd_payload now;
    cd_ws_payload(ws, &now);
    ck_assert(now.mass == 0);
    cd_ws_free(ws);
    cd_model_free(other);
    cd_model_free(m);
}
END_TEST

namespace {

// The tool sensor's reading at rest at q with payload p: the model's n̄ of
// its coordinates taken back through the sensor's convention (rig: reports
// tool_on_sensor, device frame rotated +90 degrees about z).
void reading(const cd_model *m, cd_ws *w, const double *q, double out[6])
{
    double zero[kMaxJoints] = {}, nb[kMaxCoords];
    cd_nbar(m, w, q, zero, nb);
    int c = cd_model_sensor_coord(m, 2);
    // τ_s = sign R_dev w  =>  w = sign R_devᵀ τ_s, R_dev = Rz(90°).
    for (int b = 0; b < 2; b++) {
        double x = nb[c + 3 * b], y = nb[c + 3 * b + 1], z = nb[c + 3 * b + 2];
        out[3 * b + 0] = -(y);
        out[3 * b + 1] = -(-x);
        out[3 * b + 2] = -(z);
    }
}

} // namespace

/* Readings generated from a known payload: one pose gives the mass and the
 * centre of mass across gravity; three poses give all of it. */
START_TEST(t_identify_exact)
{
    cd_model *m = load("config/rig.yaml");
    cd_ws *truth = cd_ws_new(m), *ws = cd_ws_new(m);
    cd_payload p = preset(m, "part_2kg");
    p.com[0] = 0.012;
    p.com[1] = -0.031;
    p.com[2] = 0.047;
    apply(m, truth, &p);
    // The identification ignores the workspace's own payload.
    cd_payload other = preset(m, "part_500g");
    apply(m, ws, &other);
    cd_payload_pose poses[3];
    static const double qs[3][7] = { { 0, -0.3, 0, -2.2, 0, 1.9, 0.8 },     // tool pointing down
                                     { 0.3, -0.2, 0.1, -2.0, 1.4, 1.2, 0.3 },
                                     { -0.2, 0.1, -0.3, -1.6, -1.2, 2.6, -0.9 } };
    for (int i = 0; i < 3; i++) {
        poses[i].q = qs[i];
        reading(m, truth, qs[i], poses[i].wrench);
    }
    cd_payload id;
    cd_payload_fit fit;
    char why[256];
    ck_assert_msg(cd_payload_identify(m, ws, p.link, poses, 3, &id, &fit, why, sizeof why) == 0, "%s", why);
    printf("identified from 3 poses: %.6f kg at [%.5f %.5f %.5f] (spread %.0f deg, rms %.1e N %.1e N m)\n", id.mass,
           id.com[0], id.com[1], id.com[2], fit.spread_deg, fit.force_rms, fit.moment_rms);
    ck_assert(fit.com_observable && fit.poses == 3 && fit.sensor == 2);
    ck_assert(std::fabs(id.mass - p.mass) < 1e-9);
    for (int a = 0; a < 3; a++)
        ck_assert_msg(std::fabs(id.com[a] - p.com[a]) < 1e-9, "com[%d] %g vs %g", a, id.com[a], p.com[a]);
    ck_assert(fit.force_rms < 1e-9 && fit.moment_rms < 1e-9 && fit.spread_deg > 30);
    for (int a = 0; a < 6; a++)
        ck_assert(id.inertia[a] == 0);
    cd_payload now;
    cd_ws_payload(ws, &now);
    ck_assert_str_eq(now.name, "part_500g");   // left as it was

    // One pose: the mass exactly, the centre of mass across gravity exactly;
    // along gravity the point nearest the link's origin.
    ck_assert(cd_payload_identify(m, ws, p.link, poses, 1, &id, &fit, why, sizeof why) == 0);
    ck_assert(!fit.com_observable && fit.poses == 1);
    ck_assert(std::fabs(id.mass - p.mass) < 1e-9);
    double Rl[9], pl[3], g[3];
    cd::StepInput in(7);
    memset(in.wrench, 0, sizeof in.wrench);
    memcpy(in.q, qs[0], sizeof qs[0]);
    double zero[kMaxJoints] = {}, nb[kMaxCoords];
    cd_nbar(m, ws, in.q, zero, nb);
    cd_ws_link_pose(ws, p.link, Rl, pl);
    cd_model_gravity_vector(m, g);
    Mat3 RL = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Rl);
    Vec3 gl = (RL.transpose() * Vec3(g[0], g[1], g[2])).normalized();
    Vec3 c(p.com[0], p.com[1], p.com[2]), ci(id.com[0], id.com[1], id.com[2]);
    Vec3 across = c - gl * gl.dot(c);
    ck_assert_msg((ci - across).norm() < 1e-9, "one pose: [%g %g %g], expected [%g %g %g]", ci[0], ci[1], ci[2],
                  across[0], across[1], across[2]);
    cd_ws_free(truth);
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

START_TEST(t_identify_errors)
{
    cd_model *m = load("config/rig.yaml");
    cd_ws *ws = cd_ws_new(m);
    cd_payload_pose pose;
    memset(&pose, 0, sizeof pose);
    static const double q7[7] = {};
    pose.q = q7;
    cd_payload id;
    char why[256];
    ck_assert_int_eq(cd_payload_identify(m, ws, cd_model_link_index(m, "rig_mount"), &pose, 1, &id, nullptr, why,
                                         sizeof why), CD_EINVAL);
    ck_assert_msg(strstr(why, "no 6-axis F/T sensor proximal"), "%s", why);
    ck_assert_int_eq(cd_payload_identify(m, ws, 5, &pose, 0, &id, nullptr, why, sizeof why), CD_EINVAL);
    pose.wrench[2] = NAN;
    ck_assert_int_eq(cd_payload_identify(m, ws, cd_model_payload_link(m), &pose, 1, &id, nullptr, why, sizeof why),
                     CD_EINVAL);
    ck_assert_msg(strstr(why, "pose 0 is not finite"), "%s", why);
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

extern "C" Suite *suite_payload(void)
{
    Suite *s = suite_create("payload");
    TCase *tc = tcase_create("payload");
    tcase_add_test(tc, t_presets);
    tcase_add_test(tc, t_preset_errors);
    tcase_add_test(tc, t_payload_is_a_body);
    tcase_add_test(tc, t_static_weight_analytic);
    tcase_add_test(tc, t_swap_without_jump);
    tcase_add_test(tc, t_swap_allocates_nothing);
    tcase_add_test(tc, t_check);
    tcase_add_test(tc, t_identify_exact);
    tcase_add_test(tc, t_identify_errors);
    tcase_set_timeout(tc, 120);
    suite_add_tcase(s, tc);
    return s;
}
