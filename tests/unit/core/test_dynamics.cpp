/*
 * tests/unit/core/test_dynamics.cpp - the O(n̄) dynamics against independent
 * references (tests/unit/core/naive_model.hpp): M from a Jacobian sum of
 * every body, g from the gradient of the potential energy, C from Christoffel
 * symbols of finite-difference derivatives of M, and the sensors' p and n̄
 * from a literal augmented model with six virtual 1-DOF joints per sensor.
 */
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>
#include <vector>

#include "core/contactd_core.h"
#include "core/dynamics.hpp"
#include "core/step_io.hpp"
#include "tests/common/synth_robot.hpp"
#include "tests/unit/core/alloc_count.h"
#include "tests/unit/core/naive_model.hpp"

#include <check.h>

static const char *RIG = "config/rig.yaml";

namespace {

struct Fixture {
    cd_model *m = nullptr;
    cd_ws *ws = nullptr;
    naive::Model ref;
    int n = 0, nbar = 0;
};

Fixture load_rig()
{
    Fixture f;
    char err[1024];
    int rc = cd_model_load(RIG, &f.m, err, sizeof err);
    ck_assert_msg(rc == 0, "load: %s", err);
    f.ws = cd_ws_new(f.m);
    ck_assert_ptr_nonnull(f.ws);
    f.n = cd_model_joint_count(f.m);
    f.nbar = cd_model_coord_count(f.m);
    std::vector<std::string> joints, sensors;
    for (int j = 0; j < f.n; j++)
        joints.push_back(cd_model_joint_name(f.m, j));
    for (int s = 0; s < cd_model_sensor_count(f.m); s++)
        sensors.push_back(cd_model_sensor_joint(f.m, s));
    // The locked values are those the rig's YAML states, typed in here again.
    std::map<std::string, double> locked{{"panda_finger_joint1", 0.02}, {"panda_finger_joint2", 0.02}};
    std::string why;
    ck_assert_msg(naive::build("config/rig.urdf", joints, locked, sensors, f.ref, why), "%s", why.c_str());
    ck_assert_int_eq(f.ref.nq, f.nbar);
    return f;
}

void release(Fixture &f)
{
    cd_ws_free(f.ws);
    cd_model_free(f.m);
}

// Random configurations within the Panda's joint ranges, and velocities.
void random_state(std::mt19937 &rng, int n, std::vector<double> &q, std::vector<double> &qd)
{
    static const double lo[7] = {-2.8, -1.7, -2.8, -3.0, -2.8, 0.0, -2.8};
    static const double hi[7] = {2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8};
    std::uniform_real_distribution<double> u(0, 1), v(-2, 2);
    q.resize(n);
    qd.resize(n);
    for (int j = 0; j < n; j++) {
        q[j] = lo[j % 7] + (hi[j % 7] - lo[j % 7]) * u(rng);
        qd[j] = v(rng);
    }
}

} // namespace

/* M from composite rigid bodies (core) vs the Jacobian sum (naive); p = M qd. */
START_TEST(t_mass_matrix_and_momentum)
{
    Fixture f = load_rig();
    std::mt19937 rng(1);
    double worst_M = 0, worst_p = 0;
    for (int trial = 0; trial < 20; trial++) {
        std::vector<double> q, qd;
        random_state(rng, f.n, q, qd);
        std::vector<double> M(f.n * f.n), pbar(f.nbar);
        ck_assert_int_eq(cd_mass_matrix(f.m, f.ws, q.data(), M.data()), 0);
        ck_assert_int_eq(cd_momentum(f.m, f.ws, q.data(), qd.data(), pbar.data()), 0);
        naive::VecX qb = naive::VecX::Zero(f.nbar);
        for (int j = 0; j < f.n; j++)
            qb[j] = q[j];
        naive::MatX Mr = f.ref.mass_matrix(qb);
        for (int i = 0; i < f.n; i++) {
            double pi = 0;
            for (int j = 0; j < f.n; j++) {
                worst_M = std::max(worst_M, std::fabs(M[i * f.n + j] - Mr(i, j)));
                pi += M[i * f.n + j] * qd[j];
            }
            worst_p = std::max(worst_p, std::fabs(pbar[i] - pi));
        }
    }
    printf("M (CRBA) vs Jacobian sum: max |dM| %.2e; p (O(n)) vs M qd: max |dp| %.2e\n", worst_M, worst_p);
    ck_assert_msg(worst_M < 1e-12, "M differs by %g", worst_M);
    ck_assert_msg(worst_p < 1e-12, "p differs by %g", worst_p);
    release(f);
}
END_TEST

/* n = g − Cᵀqd for the real joints: g from the potential, C from Christoffel
 * symbols; also the dense Coriolis matrix of the core. */
START_TEST(t_n_vs_christoffel)
{
    Fixture f = load_rig();
    std::mt19937 rng(2);
    double worst_n = 0, worst_g = 0, worst_ct = 0, worst_cq = 0;
    for (int trial = 0; trial < 5; trial++) {
        std::vector<double> q, qd;
        random_state(rng, f.n, q, qd);
        naive::VecX qb = naive::VecX::Zero(f.nbar), qdb = naive::VecX::Zero(f.nbar);
        for (int j = 0; j < f.n; j++) {
            qb[j] = q[j];
            qdb[j] = qd[j];
        }
        naive::VecX gr = f.ref.gravity_fd(qb);
        naive::MatX Cr = f.ref.coriolis(qb, qdb);
        naive::VecX nr = gr - Cr.transpose() * qdb;
        std::vector<double> nbar(f.nbar), g(f.n), ctq(f.n), C(f.n * f.n);
        ck_assert_int_eq(cd_nbar(f.m, f.ws, q.data(), qd.data(), nbar.data()), 0);
        ck_assert_int_eq(cd_gravity(f.m, f.ws, q.data(), g.data()), 0);
        ck_assert_int_eq(cd_coriolis_transpose_qd(f.m, f.ws, q.data(), qd.data(), ctq.data()), 0);
        ck_assert_int_eq(cd_coriolis_matrix(f.m, f.ws, q.data(), qd.data(), C.data()), 0);
        for (int i = 0; i < f.n; i++) {
            double cq = 0, cqr = 0;
            for (int j = 0; j < f.n; j++) {
                cq += C[i * f.n + j] * qd[j];
                cqr += Cr(i, j) * qd[j];
            }
            worst_n = std::max(worst_n, std::fabs(nbar[i] - nr[i]));
            worst_g = std::max(worst_g, std::fabs(g[i] - gr[i]));
            worst_ct = std::max(worst_ct, std::fabs(ctq[i] - (Cr.transpose() * qdb)[i]));
            worst_cq = std::max(worst_cq, std::fabs(cq - cqr));
        }
    }
    printf("joints: |n - (g - C'qd)| %.2e, |g| %.2e, dense |C'qd| %.2e, |C qd| %.2e (vs Christoffel, FD)\n",
           worst_n, worst_g, worst_ct, worst_cq);
    // Finite differences of M with h = 1e-6: truncation ~1e-12 · |M'''|,
    // rounding ~1e-16/1e-6; 1e-7 N·m is far below any physical effect.
    ck_assert_msg(worst_n < 1e-7, "n differs by %g", worst_n);
    ck_assert_msg(worst_g < 1e-7, "g differs by %g", worst_g);
    ck_assert_msg(worst_ct < 1e-7, "dense C'qd differs by %g", worst_ct);
    ck_assert_msg(worst_cq < 1e-7, "dense C qd differs by %g", worst_cq);
    release(f);
}
END_TEST

/* Ṁ − 2C is skew-symmetric for the core's dense C; Ṁ by central differences
 * of the core's M along qd. */
START_TEST(t_mdot_minus_2c_skew)
{
    Fixture f = load_rig();
    std::mt19937 rng(3);
    double worst = 0, scale = 0;
    for (int trial = 0; trial < 10; trial++) {
        std::vector<double> q, qd;
        random_state(rng, f.n, q, qd);
        const double h = 1e-6;
        std::vector<double> qa(q), qb(q), Ma(f.n * f.n), Mb(f.n * f.n), C(f.n * f.n);
        for (int j = 0; j < f.n; j++) {
            qa[j] += h * qd[j];
            qb[j] -= h * qd[j];
        }
        cd_mass_matrix(f.m, f.ws, qa.data(), Ma.data());
        cd_mass_matrix(f.m, f.ws, qb.data(), Mb.data());
        cd_coriolis_matrix(f.m, f.ws, q.data(), qd.data(), C.data());
        for (int i = 0; i < f.n; i++)
            for (int j = 0; j < f.n; j++) {
                double Nij = (Ma[i * f.n + j] - Mb[i * f.n + j]) / (2 * h) - 2 * C[i * f.n + j];
                double Nji = (Ma[j * f.n + i] - Mb[j * f.n + i]) / (2 * h) - 2 * C[j * f.n + i];
                worst = std::max(worst, std::fabs(Nij + Nji));
                scale = std::max(scale, std::fabs(Nij));
            }
    }
    printf("Mdot - 2C: max |N + N'| %.2e (max |N| %.2e)\n", worst, scale);
    ck_assert_msg(scale > 1e-3, "test is vacuous: N is zero");
    ck_assert_msg(worst < 1e-7, "Mdot - 2C not skew: %g", worst);
    release(f);
}
END_TEST

/* Sensor coordinates: p and n̄ of the virtual joints against the literal
 * augmented model (virtual coordinates at 0 with zero velocity). */
START_TEST(t_sensor_coordinates_vs_augmented_model)
{
    Fixture f = load_rig();
    std::mt19937 rng(4);
    double worst_p = 0, worst_n = 0, mag_n = 0;
    for (int trial = 0; trial < 4; trial++) {
        std::vector<double> q, qd;
        random_state(rng, f.n, q, qd);
        naive::VecX qb = naive::VecX::Zero(f.nbar), qdb = naive::VecX::Zero(f.nbar);
        for (int j = 0; j < f.n; j++) {
            qb[j] = q[j];
            qdb[j] = qd[j];
        }
        naive::MatX Ma = f.ref.mass_matrix(qb);
        naive::VecX pr = Ma * qdb;
        naive::VecX nr = f.ref.gravity_fd(qb) - f.ref.coriolis(qb, qdb).transpose() * qdb;
        std::vector<double> pbar(f.nbar), nbar(f.nbar);
        cd_momentum(f.m, f.ws, q.data(), qd.data(), pbar.data());
        cd_nbar(f.m, f.ws, q.data(), qd.data(), nbar.data());
        for (int i = 0; i < f.nbar; i++) {
            worst_p = std::max(worst_p, std::fabs(pbar[i] - pr[i]));
            worst_n = std::max(worst_n, std::fabs(nbar[i] - nr[i]));
            if (i >= f.n)
                mag_n = std::max(mag_n, std::fabs(nr[i]));
        }
    }
    printf("augmented model (25 coordinates): max |dp| %.2e, max |dn| %.2e (max sensor |n| %.1f)\n", worst_p,
           worst_n, mag_n);
    ck_assert_msg(worst_p < 1e-12, "p differs by %g", worst_p);
    ck_assert_msg(worst_n < 1e-6, "n differs by %g", worst_n);
    release(f);
}
END_TEST

/* The held-actuation correction's matrix B = M̄_sq M⁻¹ (core: composite
 * inertias walked to the root, then a Cholesky solve) against the literal
 * augmented model's mass matrix: its sensor rows times the inverse of its
 * joint block. */
START_TEST(t_sensor_jump_matrix_vs_augmented_model)
{
    Fixture f = load_rig();
    std::mt19937 rng(9);
    double worst = 0, mag = 0;
    for (int trial = 0; trial < 4; trial++) {
        std::vector<double> q, qd;
        random_state(rng, f.n, q, qd);
        naive::VecX qb = naive::VecX::Zero(f.nbar);
        for (int j = 0; j < f.n; j++)
            qb[j] = q[j];
        naive::MatX Ma = f.ref.mass_matrix(qb);
        naive::MatX Bref = Ma.bottomLeftCorner(f.nbar - f.n, f.n) * Ma.topLeftCorner(f.n, f.n).inverse();
        cd::kinematics(*f.m, *f.ws, q.data(), qd.data());
        cd::sensor_jump_matrix(*f.m, *f.ws);
        for (int r = 0; r < f.nbar - f.n; r++)
            for (int j = 0; j < f.n; j++) {
                worst = std::max(worst, std::fabs(f.ws->B[(size_t)r * f.n + j] - Bref(r, j)));
                mag = std::max(mag, std::fabs(Bref(r, j)));
            }
    }
    printf("jump matrix B = M_sq M^-1 (%d x %d): max |dB| %.2e (max |B| %.2f)\n", f.nbar - f.n, f.n, worst, mag);
    ck_assert_msg(mag > 0.1, "test is vacuous");
    ck_assert_msg(worst < 1e-9 * mag, "B differs by %g", worst);
    release(f);
}
END_TEST

/* At rest, the base sensor carries the weight of everything above it:
 * n_s = [0, 0, m g, moments], m = total mass, +z in the base sensor frame
 * (which is parallel to the base frame). */
START_TEST(t_base_sensor_weight_at_rest)
{
    Fixture f = load_rig();
    double q[7] = {0.3, -0.5, 0.2, -2.0, 0.4, 1.6, -0.7}, qd[7] = {};
    std::vector<double> nbar(f.nbar);
    cd_nbar(f.m, f.ws, q, qd, nbar.data());
    int c = cd_model_sensor_coord(f.m, 0);
    ck_assert_str_eq(cd_model_sensor_name(f.m, 0), "base_ft");
    // Masses of the rig's links summed from the URDF text's values here.
    double arm = 0.629769 + 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522;
    double mass = arm + 0.73 + 2 * 0.015 + 0.35 + 0.15;
    ck_assert_double_eq_tol(cd_model_total_mass(f.m), mass, 1e-12);
    ck_assert_double_eq_tol(nbar[c + 0], 0.0, 1e-9);
    ck_assert_double_eq_tol(nbar[c + 1], 0.0, 1e-9);
    ck_assert_double_eq_tol(nbar[c + 2], mass * 9.81, 1e-9);
    // Moment about the sensor origin = r_com × (m g up): check against the
    // centre of mass from the naive model's poses.
    naive::VecX qb = naive::VecX::Zero(f.nbar);
    for (int j = 0; j < 7; j++)
        qb[j] = q[j];
    auto W = f.ref.poses(qb);
    naive::Vec3 mc = naive::Vec3::Zero();
    for (size_t i = 0; i < f.ref.bodies.size(); i++)
        if (f.ref.bodies[i].mass > 0)
            mc += f.ref.bodies[i].mass *
                  (W[i].topLeftCorner<3, 3>() * f.ref.bodies[i].com + W[i].topRightCorner<3, 1>());
    naive::Vec3 r = mc / mass - naive::Vec3(0, 0, 0.04);   // sensor plane 0.04 m above the mount
    naive::Vec3 mom = r.cross(naive::Vec3(0, 0, mass * 9.81));
    for (int i = 0; i < 3; i++)
        ck_assert_double_eq_tol(nbar[c + 3 + i], mom[i], 1e-9);
    printf("base sensor at rest: n_f = [%.3g, %.3g, %.6f] N (m g = %.6f N)\n", nbar[c], nbar[c + 1], nbar[c + 2],
           mass * 9.81);
    release(f);
}
END_TEST

/* The other joint and sensor kinds on a variant of the rig: prismatic
 * (fingers actuated), continuous (joint 2), a locked revolute joint (joint 7 at 0.3 rad), a
 * revolute axis that is not z and not unit length in the URDF, and a 1-axis
 * torque sensor (ui_ft about [0, 1, 1]); all against the naive model. */
START_TEST(t_variant_joint_kinds)
{
    std::string urdf, yaml;
    {
        std::ifstream u("config/rig.urdf"), y("config/rig.yaml");
        std::stringstream a, b;
        a << u.rdbuf();
        b << y.rdbuf();
        urdf = a.str();
        yaml = b.str();
    }
    size_t j1 = urdf.find("<joint name=\"panda_joint1\"");
    size_t ax = urdf.find("<axis xyz=\"0 0 1\"/>", j1);
    ck_assert(j1 != std::string::npos && ax != std::string::npos);
    urdf.replace(ax, strlen("<axis xyz=\"0 0 1\"/>"), "<axis xyz=\"0.6 -0.8 1.7320508075688772\"/>");
    size_t j2 = urdf.find("<joint name=\"panda_joint2\" type=\"revolute\">");
    ck_assert(j2 != std::string::npos);
    urdf.replace(j2, strlen("<joint name=\"panda_joint2\" type=\"revolute\">"),
                 "<joint name=\"panda_joint2\" type=\"continuous\">");
    // A revolute joint and a sensor mounted at angles that are no right
    // angles (the step's general rotation path; the rig's are all right).
    auto urep = [&](const std::string &from, const std::string &to) {
        size_t a = urdf.find(from);
        ck_assert_msg(a != std::string::npos, "%s", from.c_str());
        urdf.replace(a, from.size(), to);
    };
    urep("<origin rpy=\"1.5707963267948966 0 0\" xyz=\"0 -0.316 0\"/>", "<origin rpy=\"1.4 0.2 -0.3\" xyz=\"0 -0.316 0\"/>");
    urep("<child link=\"ee_ft_link\"/>\n        <origin rpy=\"0 0 0\" xyz=\"0 0 0\"/>",
         "<child link=\"ee_ft_link\"/>\n        <origin rpy=\"0.1 0.2 0.3\" xyz=\"0.01 0 0.002\"/>");
    auto rep = [&](const std::string &from, const std::string &to) {
        size_t a = yaml.find(from);
        ck_assert_msg(a != std::string::npos, "%s", from.c_str());
        yaml.replace(a, from.size(), to);
    };
    rep("panda_joint5, panda_joint6, panda_joint7]", "panda_joint5, panda_joint6, panda_finger_joint1, panda_finger_joint2]");
    rep("locked: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}", "locked: {panda_joint7: 0.3}");
    rep("joint: ui_ft_joint\n      kind: ft6", "joint: ui_ft_joint\n      kind: torque1\n      axis: [0, 1, 1]");
    char dir[] = "/tmp/cd_test_dyn.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    std::string yp = std::string(dir) + "/rig.yaml", up = std::string(dir) + "/rig.urdf";
    std::ofstream(yp) << yaml;
    std::ofstream(up) << urdf;
    cd_model *m;
    char err[1024];
    ck_assert_msg(cd_model_load(yp.c_str(), &m, err, sizeof err) == 0, "%s", err);
    cd_ws *ws = cd_ws_new(m);
    int n = cd_model_joint_count(m), nbar = cd_model_coord_count(m);
    ck_assert_int_eq(n, 8);
    ck_assert_int_eq(nbar, 8 + 6 + 1 + 6);
    std::vector<std::string> joints, sensors;
    for (int j = 0; j < n; j++)
        joints.push_back(cd_model_joint_name(m, j));
    for (int s = 0; s < cd_model_sensor_count(m); s++)
        sensors.push_back(cd_model_sensor_joint(m, s));
    naive::Model ref;
    std::string why;
    ck_assert_msg(naive::build(up, joints, {{"panda_joint7", 0.3}}, sensors, ref, why,
                               {{"ui_ft_joint", naive::Vec3(0, 1, 1).normalized()}}),
                  "%s", why.c_str());
    std::mt19937 rng(5);
    double wM = 0, wp = 0, wn = 0;
    for (int trial = 0; trial < 4; trial++) {
        std::vector<double> q, qd;
        random_state(rng, n, q, qd);
        q[6] = 0.01 + 0.02 * trial;   // fingers within their range
        q[7] = 0.035 - 0.01 * trial;
        naive::VecX qb = naive::VecX::Zero(nbar), qdb = naive::VecX::Zero(nbar);
        for (int j = 0; j < n; j++) {
            qb[j] = q[j];
            qdb[j] = qd[j];
        }
        naive::MatX Ma = ref.mass_matrix(qb);
        naive::VecX pr = Ma * qdb, nr = ref.gravity_fd(qb) - ref.coriolis(qb, qdb).transpose() * qdb;
        std::vector<double> M(n * n), pbar(nbar), nbv(nbar);
        cd_mass_matrix(m, ws, q.data(), M.data());
        cd_momentum(m, ws, q.data(), qd.data(), pbar.data());
        cd_nbar(m, ws, q.data(), qd.data(), nbv.data());
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++)
                wM = std::max(wM, std::fabs(M[i * n + j] - Ma(i, j)));
        for (int i = 0; i < nbar; i++) {
            wp = std::max(wp, std::fabs(pbar[i] - pr[i]));
            wn = std::max(wn, std::fabs(nbv[i] - nr[i]));
        }
    }
    printf("variant (prismatic, continuous, locked revolute, skew axis, skew mounts, torque1): |dM| %.2e |dp| %.2e |dn| %.2e\n", wM, wp, wn);
    ck_assert_msg(wM < 1e-12 && wp < 1e-12 && wn < 1e-6, "M %g p %g n %g", wM, wp, wn);
    cd_ws_free(ws);
    cd_model_free(m);
    unlink(yp.c_str());
    unlink(up.c_str());
    rmdir(dir);
}
END_TEST

/* Models of any size: no joint bound. A 29-joint humanoid-shaped tree (legs,
 * waist, arms) and 60 joints on four arms (tests/common/synth_robot.hpp),
 * each with an F/T sensor under the base and one at every arm's end: M, p̄
 * and n̄ of every coordinate, and B = M̄_sq M⁻¹, against the literal
 * augmented model; then 300 steps of the whole cd_step (B refreshed on the
 * way) allocate nothing. */
START_TEST(t_large_models_vs_augmented_model)
{
    char tmpl[] = "/tmp/cd_test_large.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(tmpl));
    const std::string dir = tmpl;
    std::mt19937 rng(29);
    for (int N : {29, 60}) {
        const std::string name = "synth" + std::to_string(N);
        const std::string yaml = synth::write(dir, name, synth::chains_for(N));
        ck_assert(!yaml.empty());
        cd_model *m;
        char err[1024];
        ck_assert_msg(cd_model_load(yaml.c_str(), &m, err, sizeof err) == 0, "%s", err);
        const int n = cd_model_joint_count(m), nbar = cd_model_coord_count(m);
        ck_assert_int_eq(n, N);
        cd_ws *ws = cd_ws_new(m);
        std::vector<std::string> joints, sensors;
        for (int j = 0; j < n; j++)
            joints.push_back(cd_model_joint_name(m, j));
        for (int s = 0; s < cd_model_sensor_count(m); s++)
            sensors.push_back(cd_model_sensor_joint(m, s));
        naive::Model ref;
        std::string why;
        ck_assert_msg(naive::build(dir + "/" + name + ".urdf", joints, {}, sensors, ref, why), "%s", why.c_str());
        ck_assert_int_eq(ref.nq, nbar);
        std::vector<double> q, qd;
        random_state(rng, n, q, qd);
        naive::VecX qb = naive::VecX::Zero(nbar), qdb = naive::VecX::Zero(nbar);
        for (int j = 0; j < n; j++) {
            qb[j] = q[j];
            qdb[j] = qd[j];
        }
        naive::MatX Ma = ref.mass_matrix(qb);
        naive::VecX pr = Ma * qdb;
        naive::VecX nr = ref.gravity_fd(qb) - ref.coriolis(qb, qdb).transpose() * qdb;
        std::vector<double> M((size_t)n * n), pbar(nbar), nbarv(nbar);
        cd_mass_matrix(m, ws, q.data(), M.data());
        cd_momentum(m, ws, q.data(), qd.data(), pbar.data());
        cd_nbar(m, ws, q.data(), qd.data(), nbarv.data());
        double dM = 0, dp = 0, dn = 0, dB = 0, magB = 0;
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++)
                dM = std::max(dM, std::fabs(M[(size_t)i * n + j] - Ma(i, j)));
        for (int i = 0; i < nbar; i++) {
            dp = std::max(dp, std::fabs(pbar[i] - pr[i]));
            dn = std::max(dn, std::fabs(nbarv[i] - nr[i]));
        }
        naive::MatX Bref = Ma.bottomLeftCorner(nbar - n, n) * Ma.topLeftCorner(n, n).inverse();
        cd::kinematics(*m, *ws, q.data(), qd.data());
        cd::sensor_jump_matrix(*m, *ws);
        for (int r = 0; r < nbar - n; r++)
            for (int j = 0; j < n; j++) {
                dB = std::max(dB, std::fabs(ws->B[(size_t)r * n + j] - Bref(r, j)));
                magB = std::max(magB, std::fabs(Bref(r, j)));
            }
        printf("%d joints, %d coordinates: max |dM| %.2e, |dp| %.2e, |dn| %.2e, |dB| %.2e (max |B| %.2f)\n", n,
               nbar, dM, dp, dn, dB, magB);
        ck_assert_msg(dM < 1e-12 && dp < 1e-12, "M or p differ: %g, %g", dM, dp);
        ck_assert_msg(dn < 1e-6, "n differs by %g", dn);
        ck_assert_msg(magB > 0.1 && dB < 1e-9 * magB, "B differs by %g", dB);
        cd::StepInput in(m);
        cd::StepOutput out(m);
        for (int j = 0; j < n; j++) {
            in.q[j] = q[j];
            in.qd[j] = qd[j];
            in.tau[j] = 1.0;
        }
        ck_assert_int_eq(cd_step(m, ws, &in, &out), 0);
        long before = cd_test_alloc_count();
        Eigen::internal::set_is_malloc_allowed(false);
        int rc = 0;
        for (int k = 0; k < 300 && rc == 0; k++) {
            in.q[k % n] += 1e-4;
            rc = cd_step(m, ws, &in, &out);
        }
        Eigen::internal::set_is_malloc_allowed(true);
        const long allocs = cd_test_alloc_count() - before;   // before Check's own assertions allocate
        ck_assert_int_eq(rc, 0);
        ck_assert_msg(allocs == 0, "%d joints: %ld allocations in cd_step", n, allocs);
        cd_ws_free(ws);
        cd_model_free(m);
        unlink((dir + "/" + name + ".urdf").c_str());
        unlink(yaml.c_str());
    }
    rmdir(dir.c_str());
}
END_TEST

extern "C" Suite *suite_dynamics(void)
{
    Suite *s = suite_create("dynamics");
    TCase *tc = tcase_create("reference");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, t_mass_matrix_and_momentum);
    tcase_add_test(tc, t_n_vs_christoffel);
    tcase_add_test(tc, t_mdot_minus_2c_skew);
    tcase_add_test(tc, t_sensor_coordinates_vs_augmented_model);
    tcase_add_test(tc, t_sensor_jump_matrix_vs_augmented_model);
    tcase_add_test(tc, t_base_sensor_weight_at_rest);
    tcase_add_test(tc, t_variant_joint_kinds);
    tcase_add_test(tc, t_large_models_vs_augmented_model);
    suite_add_tcase(s, tc);
    return s;
}
