/*
 * tests/unit/core/test_observer.cpp - the observers in closed loop on
 * simulated motion of the exact model.
 *
 * The test integrates the rig with RK4 in the state (q, p): q̇ = M⁻¹p,
 * ṗ = τ + τ_ext − n, with M and n as validated in test_dynamics.cpp, under a
 * PD + gravity controller tracking sinusoids. External forces act at points of
 * the hand and the UI handle; their joint torques and sensor wrenches are
 * mapped with the naive model's kinematics. What each F/T sensor reports
 * follows from ṗ_s = τ_s − n_s + τ_ext,s with ṗ_s by central differences
 * along the trajectory, converted to the device frame and sign convention
 * by hand. The reference residual integrates ṙ = K(τ_ext − r) in the same RK4.
 */
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <vector>

#include <Eigen/Dense>

#include "core/contactd_core.h"
#include "core/step_io.hpp"
#include "tests/unit/core/alloc_count.h"
#include "tests/unit/core/naive_model.hpp"

#include <check.h>

namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;

struct Force {
    std::string link;
    Vec3 point;   // in the link frame
    Vec3 F0;      // peak force, base frame
};

struct Sim {
    cd_model *m = nullptr;
    cd_ws *ws = nullptr;    // scratch for M, n, g (not an observer)
    naive::Model ref;
    int n = 0, nbar = 0, ns = 0;
    double T = 0.3;         // simulated time, s
    double Tf = 0.2;        // duration of the external bump, s
    std::vector<Force> forces;
    int dist_joint = -1;    // joint torque disturbance (decoupling test)
    double dist_peak = 0;
    std::vector<double> K;  // gains per coordinate

    ~Sim()
    {
        cd_ws_free(ws);
        cd_model_free(m);
    }

    void load()
    {
        char err[1024];
        ck_assert_msg(cd_model_load("config/rig.yaml", &m, err, sizeof err) == 0, "%s", err);
        ws = cd_ws_new(m);
        n = cd_model_joint_count(m);
        nbar = cd_model_coord_count(m);
        ns = cd_model_sensor_count(m);
        std::vector<std::string> joints, sensors;
        for (int j = 0; j < n; j++)
            joints.push_back(cd_model_joint_name(m, j));
        for (int s = 0; s < ns; s++)
            sensors.push_back(cd_model_sensor_joint(m, s));
        std::string why;
        ck_assert_msg(naive::build("config/rig.urdf", joints,
                                   {{"panda_finger_joint1", 0.02}, {"panda_finger_joint2", 0.02}}, sensors, ref, why),
                      "%s", why.c_str());
        for (int c = 0; c < nbar; c++)
            K.push_back(cd_model_gain(m, c));
    }

    bool hold = false;      // force rises over Tf and then stays (else a sin² bump)
    double amp = 0.25;      // amplitude of the tracked sinusoids, rad

    double bump(double t) const
    {
        if (hold)
            return t <= 0 ? 0 : t >= Tf ? 1 : std::pow(std::sin(0.5 * M_PI * t / Tf), 2);
        return t > 0 && t < Tf ? std::pow(std::sin(M_PI * t / Tf), 2) : 0;
    }

    void desired(double t, VecX &qd_, VecX &qdd_) const
    {
        static const double q0[7] = {0.1, -0.4, 0.2, -2.0, 0.3, 1.7, 0.5};
        qd_.resize(n);
        qdd_.resize(n);
        for (int j = 0; j < n; j++) {
            double A = amp, w = 2 * M_PI * (1.0 + 0.3 * j);
            qd_[j] = q0[j] + A * std::sin(w * t);
            qdd_[j] = A * w * std::cos(w * t);
        }
    }

    MatX mass(const VecX &q) const
    {
        MatX M(n, n);
        std::vector<double> Mv(n * n);
        cd_mass_matrix(m, ws, q.data(), Mv.data());
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++)
                M(i, j) = Mv[i * n + j];
        return M;
    }

    VecX nbar_of(const VecX &q, const VecX &qd) const
    {
        VecX nb(nbar);
        cd_nbar(m, ws, q.data(), qd.data(), nb.data());
        return nb;
    }

    VecX pbar_of(const VecX &q, const VecX &qd) const
    {
        VecX pb(nbar);
        cd_momentum(m, ws, q.data(), qd.data(), pb.data());
        return pb;
    }

    VecX control(double t, const VecX &q, const VecX &qd) const
    {
        VecX qdes, qddes, g(n);
        desired(t, qdes, qddes);
        cd_gravity(m, ws, q.data(), g.data());
        VecX tau = g + 100.0 * (qdes - q) + 20.0 * (qddes - qd);
        // The motor cancels the joint disturbance (decoupling test), so the
        // disturbed run follows exactly the free run's trajectory and only
        // the observers' treatment of the disturbance differs.
        if (dist_joint >= 0)
            tau[dist_joint] -= dist_peak * bump(t);
        return tau;
    }

    // External generalized forces on all n̄ coordinates at (t, q).
    VecX tau_ext(double t, const VecX &q) const
    {
        VecX te = VecX::Zero(nbar);
        VecX qb = VecX::Zero(nbar);
        qb.head(n) = q;
        auto W = ref.poses(qb);
        for (const Force &f : forces) {
            int b = ref.body_of.at(f.link);
            Vec3 x = W[b].topLeftCorner<3, 3>() * f.point + W[b].topRightCorner<3, 1>();
            Vec3 F = f.F0 * bump(t);
            // Every joint (real or virtual) proximal to the body feels it:
            // generalized force = axisᵀ(moment about the joint) or axisᵀF.
            for (int j = b; j >= 0; j = ref.bodies[j].parent) {
                const naive::Body &a = ref.bodies[j];
                if (a.coord < 0)
                    continue;
                Vec3 z = W[j].topLeftCorner<3, 3>() * a.axis.normalized();
                Vec3 o = W[j].topRightCorner<3, 1>();
                te[a.coord] += a.type == 1 ? z.dot((x - o).cross(F)) : z.dot(F);
            }
        }
        if (dist_joint >= 0)
            te[dist_joint] += dist_peak * bump(t);
        return te;
    }

    // ODE state: q (n), p (n), r_ref (n̄).
    VecX rhs(double t, const VecX &y) const
    {
        VecX q = y.head(n), p = y.segment(n, n), rr = y.tail(nbar);
        VecX qd = mass(q).llt().solve(p);
        VecX te = tau_ext(t, q);
        VecX nb = nbar_of(q, qd);
        VecX dy(y.size());
        dy.head(n) = qd;
        dy.segment(n, n) = control(t, q, qd) + te.head(n) - nb.head(n);
        for (int c = 0; c < nbar; c++)
            dy[2 * n + c] = K[c] * (te[c] - rr[c]);
        return dy;
    }

    VecX rk4(double t, const VecX &y, double h) const
    {
        VecX k1 = rhs(t, y), k2 = rhs(t + h / 2, y + h / 2 * k1), k3 = rhs(t + h / 2, y + h / 2 * k2),
             k4 = rhs(t + h, y + h * k3);
        return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }

    // The sensor readings at a sample: τ_s = ṗ_s + n_s − τ_ext,s, then into the
    // device frame and sign convention of config/rig.yaml (all three report
    // tool_on_sensor = −τ_s; ee_ft's device frame is Rz(π/2) in its joint frame).
    void readings(double t, const VecX &y, cd_input &in) const
    {
        VecX q = y.head(n), p = y.segment(n, n);
        MatX M = mass(q);
        VecX qd = M.llt().solve(p);
        VecX dy = rhs(t, y);
        // q̈ from ṗ = M q̈ + Ṁ q̇, Ṁ q̇ by central differences along q̇.
        const double e = 1e-6;
        MatX Md = (mass(q + e * qd) - mass(q - e * qd)) / (2 * e);
        VecX qdd = M.llt().solve(dy.segment(n, n) - Md * qd);
        const double h = 1e-5;
        VecX pdot = (pbar_of(q + h * qd, qd + h * qdd) - pbar_of(q - h * qd, qd - h * qdd)) / (2 * h);
        VecX nb = nbar_of(q, qd), te = tau_ext(t, q);
        VecX tau_s = pdot + nb - te;
        VecX tau = control(t, q, qd);
        memset(in.wrench, 0, sizeof in.wrench);
        for (int j = 0; j < n; j++) {
            in.q[j] = q[j];
            in.qd[j] = qd[j];
            in.tau[j] = tau[j];
        }
        for (int s = 0; s < ns; s++) {
            int c = cd_model_sensor_coord(m, s);
            Vec3 f = tau_s.segment<3>(c), mo = tau_s.segment<3>(c + 3);
            if (std::string(cd_model_sensor_name(m, s)) == "ee_ft") {
                // device = Rz(π/2)ᵀ · joint:  (x, y) → (y, −x)
                f = Vec3(f.y(), -f.x(), f.z());
                mo = Vec3(mo.y(), -mo.x(), mo.z());
            }
            for (int i = 0; i < 3; i++) {
                in.wrench[s][i] = -f[i];
                in.wrench[s][3 + i] = -mo[i];
            }
        }
    }
};

struct RunResult {
    double err_joint = 0, err_sensor = 0;       // max |r − r_ref|
    double max_ref_joint = 0, max_ref_sensor = 0;
    double max_sensor_res[3] = {0, 0, 0};        // max |r_sensor force/moment| per ws (decoupling)
    double max_joint_diff_classical = 0;
    double pose_err = 0, base_map_err = 0;       // sensor poses, base-frame residuals
    double final_err_ext = 0, final_err_base = 0, final_ref = 0; // last sample, sensors, vs r_ref
    std::vector<double> ft_ext, ft_base;         // every F/T residual force sample
};

// Runs the simulation, stepping observers every `every` RK4 steps of dt.
RunResult run(Sim &sim, double dt, int every, bool with_baseline)
{
    RunResult res;
    cd_ws *ext = cd_ws_new(sim.m), *cla = cd_ws_new(sim.m), *bas = cd_ws_new(sim.m);
    cd_ws_set_mode(ext, CD_MODE_EXTENDED);
    cd_ws_set_mode(cla, CD_MODE_CLASSICAL);
    cd_ws_set_mode(bas, CD_MODE_BASELINE);
    // The torques here are the controller's continuous signal sampled, not
    // a held actuation: the trapezoidal discretization is the consistent one
    // (the held case is tested against the simulator, tests/unit/sim/test_sim.cpp).
    for (cd_ws *w : {ext, cla, bas})
        ck_assert_int_eq(cd_ws_set_discretization(w, CD_DISCRETE_TRAPEZOID), 0);
    const int n = sim.n;
    VecX qdes, qddes;
    sim.desired(0, qdes, qddes);
    VecX y = VecX::Zero(2 * n + sim.nbar);
    y.head(n) = qdes;
    y.segment(n, n) = sim.mass(qdes) * qddes;
    int steps = (int)std::lround(sim.T / dt);
    cd::StepInput in(sim.m);
    cd::StepOutput oe(sim.m), oc(sim.m), ob(sim.m);
    for (int k = 0; k <= steps; k++) {
        double t = k * dt;
        if (k % every == 0) {
            sim.readings(t, y, in);
            in.dt = dt * every;
            ck_assert_int_eq(cd_step(sim.m, ext, &in, &oe), 0);
            ck_assert_int_eq(cd_step(sim.m, cla, &in, &oc), 0);
            if (with_baseline)
                ck_assert_int_eq(cd_step(sim.m, bas, &in, &ob), 0);
            VecX rr = y.tail(sim.nbar);
            for (int j = 0; j < n; j++) {
                res.err_joint = std::max(res.err_joint, std::fabs(oe.r_joint[j] - rr[j]));
                res.max_ref_joint = std::max(res.max_ref_joint, std::fabs(rr[j]));
                res.max_joint_diff_classical =
                    std::max(res.max_joint_diff_classical, std::fabs(oe.r_joint[j] - oc.r_joint[j]));
            }
            // Sensor poses against the naive model's, and the base-frame
            // residual as the adjoint map of the sensor-frame one.
            VecX qb = VecX::Zero(sim.nbar);
            for (int j = 0; j < n; j++)
                qb[j] = in.q[j];
            auto W = sim.ref.poses(qb);
            for (int s = 0; s < sim.ns; s++) {
                const naive::Mat4 &X = W[sim.ref.body_of.at(cd_model_link_name(sim.m, cd_model_sensor_link(sim.m, s)))];
                Eigen::Matrix3d R;
                for (int i = 0; i < 3; i++) {
                    for (int k = 0; k < 3; k++) {
                        R(i, k) = oe.sensor_R[s][3 * i + k];
                        res.pose_err = std::max(res.pose_err, std::fabs(R(i, k) - X(i, k)));
                    }
                    res.pose_err = std::max(res.pose_err, std::fabs(oe.sensor_p[s][i] - X(i, 3)));
                }
                Vec3 f = R * Vec3(oe.r_sensor[s][0], oe.r_sensor[s][1], oe.r_sensor[s][2]);
                Vec3 mo = R * Vec3(oe.r_sensor[s][3], oe.r_sensor[s][4], oe.r_sensor[s][5]) +
                          X.topRightCorner<3, 1>().cross(f);
                for (int i = 0; i < 3; i++) {
                    res.base_map_err = std::max(res.base_map_err, std::fabs(oe.r_sensor_base[s][i] - f[i]));
                    res.base_map_err = std::max(res.base_map_err, std::fabs(oe.r_sensor_base[s][3 + i] - mo[i]));
                }
            }
            for (int s = 0; s < sim.ns; s++) {
                int c = cd_model_sensor_coord(sim.m, s);
                for (int i = 0; i < 6; i++) {
                    res.err_sensor = std::max(res.err_sensor, std::fabs(oe.r_sensor[s][i] - rr[c + i]));
                    res.max_ref_sensor = std::max(res.max_ref_sensor, std::fabs(rr[c + i]));
                }
                for (int i = 0; i < 3; i++) {
                    res.ft_ext.push_back(oe.r_sensor[s][i]);
                    if (with_baseline)
                        res.ft_base.push_back(ob.r_sensor[s][i]);
                    res.max_sensor_res[0] = std::max(res.max_sensor_res[0], std::fabs(oe.r_sensor[s][i]));
                    if (with_baseline)
                        res.max_sensor_res[2] = std::max(res.max_sensor_res[2], std::fabs(ob.r_sensor[s][i]));
                }
            }
        }
        if (k == steps && with_baseline) {
            VecX rr = y.tail(sim.nbar);
            for (int s = 0; s < sim.ns; s++) {
                int c = cd_model_sensor_coord(sim.m, s);
                for (int i = 0; i < 6; i++) {
                    res.final_err_ext = std::max(res.final_err_ext, std::fabs(oe.r_sensor[s][i] - rr[c + i]));
                    res.final_err_base = std::max(res.final_err_base, std::fabs(ob.r_sensor[s][i] - rr[c + i]));
                    res.final_ref = std::max(res.final_ref, std::fabs(rr[c + i]));
                }
            }
        }
        if (k < steps)
            y = sim.rk4(t, y, dt);
    }
    cd_ws_free(ext);
    cd_ws_free(cla);
    cd_ws_free(bas);
    return res;
}

} // namespace

/* Residuals follow ṙ = K(τ_ext − r): the error is the discretization error,
 * second order in Δt (halving the rate multiplies it by about 4). */
START_TEST(t_closed_loop_follows_first_order_filter)
{
    Sim sim;
    sim.load();
    sim.forces.push_back({"panda_hand", Vec3(0.0, 0.04, 0.06), Vec3(8.0, -5.0, 12.0)});
    sim.forces.push_back({"ui_handle", Vec3(0.02, 0.0, 0.06), Vec3(-6.0, 4.0, 3.0)});
    const double dt = 1.0 / 8000;
    RunResult a = run(sim, dt, 1, false);
    RunResult b = run(sim, dt, 2, false);
    printf("closed loop 8 kHz: max |r - r_ref| joints %.3e (of %.2f N·m), sensors %.3e (of %.2f)\n", a.err_joint,
           a.max_ref_joint, a.err_sensor, a.max_ref_sensor);
    printf("closed loop 4 kHz: joints %.3e, sensors %.3e; ratios %.2f, %.2f; classical vs extended joints %.1e\n",
           b.err_joint, b.err_sensor, b.err_joint / a.err_joint, b.err_sensor / a.err_sensor,
           a.max_joint_diff_classical);
    ck_assert_msg(a.max_ref_joint > 1.0 && a.max_ref_sensor > 5.0, "test is vacuous: no external force");
    ck_assert_msg(a.err_joint < 1e-3 * a.max_ref_joint, "joint residual error %g", a.err_joint);
    ck_assert_msg(a.err_sensor < 1e-3 * a.max_ref_sensor, "sensor residual error %g", a.err_sensor);
    // Second order: the error grows ~4x when Δt doubles.
    ck_assert_msg(b.err_joint / a.err_joint > 3.0 && b.err_joint / a.err_joint < 5.0, "joint error ratio %g",
                  b.err_joint / a.err_joint);
    ck_assert_msg(b.err_sensor / a.err_sensor > 3.0 && b.err_sensor / a.err_sensor < 5.0, "sensor error ratio %g",
                  b.err_sensor / a.err_sensor);
    ck_assert_msg(a.pose_err < 1e-12, "sensor pose differs by %g", a.pose_err);
    ck_assert_msg(a.base_map_err < 1e-12, "base-frame residual differs by %g", a.base_map_err);
    // The extended and classical observers share the joint coordinates.
    ck_assert_msg(a.max_joint_diff_classical < 1e-12, "classical joints differ by %g", a.max_joint_diff_classical);
}
END_TEST

/* A torque disturbance on joint 5 is internal to every sensor's subtree: the
 * extended observer's F/T residuals do not move (numerical zero change), the
 * acceleration-based baseline's do (coupling through M⁻¹ while the joint
 * residual lags the disturbance). Same trajectory in both runs. */
START_TEST(t_decoupling_joint_disturbance)
{
    Sim sim;
    sim.load();
    RunResult free_motion = run(sim, 1.0 / 8000, 1, true);
    sim.dist_joint = 4;   // panda_joint5
    sim.dist_peak = 3.0;  // N·m
    RunResult a = run(sim, 1.0 / 8000, 1, true);
    // What the disturbance changes in each observer's F/T residuals.
    double d_ext = 0, d_base = 0;
    for (size_t i = 0; i < a.ft_ext.size(); i++) {
        d_ext = std::max(d_ext, std::fabs(a.ft_ext[i] - free_motion.ft_ext[i]));
        d_base = std::max(d_base, std::fabs(a.ft_base[i] - free_motion.ft_base[i]));
    }
    printf("joint-5 disturbance (3 N·m): change of F/T force residuals: extended %.2e N, baseline %.2e N; "
           "extended max |F/T residual| %.2e N (discretization), joint-5 residual peak %.2f N·m\n",
           d_ext, d_base, a.max_sensor_res[0], a.max_ref_joint);
    ck_assert_msg(a.max_ref_joint > 2.0, "test is vacuous");
    ck_assert_msg(d_ext < 1e-9, "extended F/T residuals moved by %g N", d_ext);
    ck_assert_msg(a.max_sensor_res[0] < 1e-3, "extended F/T residual %g N", a.max_sensor_res[0]);
    ck_assert_msg(d_base > 0.1, "baseline F/T residuals moved only %g N", d_base);
}
END_TEST

/* The baseline is a correct estimator where its assumptions hold: with the
 * arm at rest under a constant external force it converges to the same
 * sensor wrenches as the extended observer and the reference filter. */
START_TEST(t_baseline_converges_at_rest)
{
    Sim sim;
    sim.load();
    sim.amp = 0;
    sim.hold = true;
    sim.Tf = 0.1;
    sim.T = 1.0;
    sim.forces.push_back({"panda_hand", Vec3(0.0, 0.04, 0.06), Vec3(8.0, -5.0, 12.0)});
    RunResult a = run(sim, 1.0 / 8000, 1, true);
    printf("held force, after 1 s: |r - r_ref| extended %.2e, baseline %.2e (of %.2f)\n", a.final_err_ext,
           a.final_err_base, a.final_ref);
    ck_assert_msg(a.final_ref > 5.0, "test is vacuous");
    ck_assert_msg(a.final_err_ext < 1e-4 * a.final_ref, "extended %g", a.final_err_ext);
    ck_assert_msg(a.final_err_base < 1e-2 * a.final_ref, "baseline %g", a.final_err_base);
}
END_TEST

/* cd_step allocates nothing: Eigen's run-time guard is off during the steps
 * (any Eigen heap allocation would abort) and the process-wide malloc
 * counter does not move; all three modes. */
START_TEST(t_step_allocates_nothing)
{
    cd_model *m;
    char err[1024];
    ck_assert_msg(cd_model_load("config/rig.yaml", &m, err, sizeof err) == 0, "%s", err);
    cd_ws *ws = cd_ws_new(m);
    cd::StepInput in(m);
    cd::StepOutput out(m);
    in.dt = 1.0 / 8000;
    for (int j = 0; j < 7; j++) {
        in.q[j] = 0.1 * j - 0.3;
        in.qd[j] = 0.2;
        in.tau[j] = 1.0;
    }
    in.q[3] = -1.5;
    for (int s = 0; s < 3; s++)
        for (int i = 0; i < 6; i++)
            in.wrench[s][i] = 0.5 * i;
    for (int mode = CD_MODE_EXTENDED; mode <= CD_MODE_BASELINE; mode++) {
        ck_assert_int_eq(cd_ws_set_mode(ws, mode), 0);
        cd_step(m, ws, &in, &out);
        long before = cd_test_alloc_count();
        Eigen::internal::set_is_malloc_allowed(false);
        for (int k = 0; k < 200; k++) {
            in.q[0] += 1e-4;
            int rc = cd_step(m, ws, &in, &out);
            if (rc)
                break;
        }
        double R[9], p[3];
        cd_ws_link_pose(ws, 5, R, p);
        cd_observer_reset(ws);
        Eigen::internal::set_is_malloc_allowed(true);
        long after = cd_test_alloc_count();
        ck_assert_msg(after == before, "mode %d: %ld allocations in cd_step", mode, after - before);
        // Guard is live: a dynamic Eigen vector would abort with it off.
    }
    // The counter itself works (so the assertion above can fail).
    long c0 = cd_test_alloc_count();
    std::vector<double> *v = new std::vector<double>(100);
    ck_assert_int_gt(cd_test_alloc_count(), c0);
    delete v;
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

/* Sensor conventions in the step: a 1-axis torque sensor reporting
 * sensor_on_tool (+τ_s in wrench[s][0]) next to 6-axis ones reporting
 * tool_on_sensor in rotated device frames. At rest with readings equal to
 * the static wrenches every residual stays 0; an offset δ on the torque
 * reading shows up as τ_ext = −δ about the axis, after the filter settles. */
START_TEST(t_step_sensor_conventions)
{
    std::string yaml;
    {
        std::ifstream y("config/rig.yaml");
        std::stringstream b;
        b << y.rdbuf();
        yaml = b.str();
    }
    const std::string from = "joint: ui_ft_joint\n      kind: ft6\n      reports: tool_on_sensor";
    size_t a = yaml.find(from);
    ck_assert(a != std::string::npos);
    yaml.replace(a, from.size(), "joint: ui_ft_joint\n      kind: torque1\n      axis: [1, 0, 0]\n      reports: sensor_on_tool");
    a = yaml.find("urdf: rig.urdf");
    yaml.replace(a, 14, "urdf: " + std::string(getcwd(nullptr, 0)) + "/config/rig.urdf");
    char dir[] = "/tmp/cd_test_obs.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    std::string yp = std::string(dir) + "/rig.yaml";
    std::ofstream(yp) << yaml;
    cd_model *m;
    char err[1024];
    ck_assert_msg(cd_model_load(yp.c_str(), &m, err, sizeof err) == 0, "%s", err);
    unlink(yp.c_str());
    rmdir(dir);
    cd_ws *ws = cd_ws_new(m);
    int nbar = cd_model_coord_count(m);
    double q[7] = {0.2, -0.3, 0.1, -1.8, 0.5, 1.4, -0.4}, qd[7] = {};
    std::vector<double> nb(nbar), g(7);
    cd_nbar(m, ws, q, qd, nb.data());
    cd_gravity(m, ws, q, g.data());
    cd::StepInput in(m);
    in.dt = 1.0 / 8000;
    for (int j = 0; j < 7; j++) {
        in.q[j] = q[j];
        in.tau[j] = g[j];
    }
    // base_ft: device = joint frame, reports −τ_s; ee_ft: device Rz(π/2).
    int cb = cd_model_sensor_coord(m, 0), cu = cd_model_sensor_coord(m, 1), ce = cd_model_sensor_coord(m, 2);
    for (int i = 0; i < 6; i++)
        in.wrench[0][i] = -nb[cb + i];
    for (int k = 0; k < 2; k++) {
        const double *v = &nb[ce + 3 * k];
        in.wrench[2][3 * k + 0] = -v[1];
        in.wrench[2][3 * k + 1] = v[0];
        in.wrench[2][3 * k + 2] = -v[2];
    }
    in.wrench[1][0] = nb[cu];   // sensor_on_tool: +τ_s
    // The core's own prediction of those readings is the hand-made one.
    for (int s = 0; s < 3; s++) {
        double w[6];
        ck_assert_int_eq(cd_sensor_rest_reading(m, ws, q, s, w), 0);
        for (int i = 0; i < 6; i++)
            ck_assert_msg(std::fabs(w[i] - (s == 1 && i > 0 ? 0.0 : in.wrench[s][i])) < 1e-12,
                          "sensor %d [%d]: %g, by hand %g", s, i, w[i], in.wrench[s][i]);
    }
    {
        double w[6];
        ck_assert_int_eq(cd_sensor_rest_reading(m, ws, q, 3, w), CD_EINVAL);
    }
    cd::StepOutput out(m);
    double worst = 0;
    for (int k = 0; k < 800; k++) {
        ck_assert_int_eq(cd_step(m, ws, &in, &out), 0);
        for (int s = 0; s < 3; s++)
            for (int i = 0; i < 6; i++)
                worst = std::max(worst, std::fabs(out.r_sensor[s][i]));
        for (int j = 0; j < 7; j++)
            worst = std::max(worst, std::fabs(out.r_joint[j]));
    }
    printf("static, consistent readings: max |residual| %.2e\n", worst);
    ck_assert_msg(worst < 1e-9, "residual %g at rest", worst);
    const double delta = 0.7;
    in.wrench[1][0] += delta;
    for (int k = 0; k < 8000; k++)
        cd_step(m, ws, &in, &out);
    // 1 s at K = 50/s: settled to within e^-50 of −δ, along the axis only.
    ck_assert_double_eq_tol(out.r_sensor[1][3], -delta, 1e-9);
    ck_assert_double_eq_tol(out.r_sensor[1][4], 0.0, 1e-12);
    ck_assert_double_eq_tol(out.r_sensor[1][0], 0.0, 1e-12);
    // The others do not see it.
    ck_assert_double_eq_tol(out.r_sensor[0][3], 0.0, 1e-9);
    ck_assert_double_eq_tol(out.r_sensor[2][5], 0.0, 1e-9);
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

/* The step's contract on bad input. */
START_TEST(t_step_bad_input)
{
    cd_model *m;
    char err[1024];
    ck_assert_msg(cd_model_load("config/rig.yaml", &m, err, sizeof err) == 0, "%s", err);
    cd_ws *ws = cd_ws_new(m);
    cd::StepInput in(m);
    cd::StepOutput out(m);
    in.dt = 0;
    ck_assert_int_eq(cd_step(m, ws, &in, &out), CD_EINVAL);
    in.dt = 1e-4;
    ck_assert_int_eq(cd_step(m, ws, &in, &out), 0);
    in.qd[2] = NAN;
    ck_assert_int_eq(cd_step(m, ws, &in, &out), CD_ENUM);
    in.qd[2] = 0;
    in.wrench[1][4] = INFINITY;
    ck_assert_int_eq(cd_step(m, ws, &in, &out), CD_ENUM);
    in.wrench[1][4] = 0;
    ck_assert_int_eq(cd_step(m, ws, &in, &out), 0);
    ck_assert_int_eq(cd_step(nullptr, ws, &in, &out), CD_EINVAL);
    ck_assert_int_eq(cd_ws_set_mode(ws, 7), CD_EINVAL);
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

extern "C" Suite *suite_observer(void)
{
    Suite *s = suite_create("observer");
    TCase *tc = tcase_create("closed_loop");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, t_closed_loop_follows_first_order_filter);
    tcase_add_test(tc, t_decoupling_joint_disturbance);
    tcase_add_test(tc, t_baseline_converges_at_rest);
    tcase_add_test(tc, t_step_allocates_nothing);
    tcase_add_test(tc, t_step_bad_input);
    tcase_add_test(tc, t_step_sensor_conventions);
    suite_add_tcase(s, tc);
    return s;
}
