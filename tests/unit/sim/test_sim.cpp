// Unit tests of the simulator against independent references: conservation
// of energy, statics (weights from the URDF text), the analytic pendulum,
// Newton's law by finite differences of momentum, J^T F by finite-difference
// Jacobians, determinism from the seed, and configuration errors.
#include <dirent.h>
#include "core/step_io.hpp"
#include <unistd.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sys/wait.h>
#include <functional>
#include <random>
#include <string>

#include "tests/sim/sim.hpp"
#include "core/contactd_core.h"
#include "tests/sim/can_out.hpp"
#include "tests/sim/sim_io.hpp"

// check.h defines a `fail` macro: include it after every C++ header.
#include <check.h>

using namespace sim;

static const char* RIG = "config/rig.yaml";
static std::string tmpdir;

static std::string write_tmp(const std::string& name, const std::string& text) {
  std::string p = tmpdir + "/" + name;
  std::ofstream(p) << text;
  return p;
}

static std::string rig_path() {
  char buf[4096];
  return std::string(getcwd(buf, sizeof buf)) + "/" + RIG;
}

static const char* HOLD_Q = "[0.2, -0.3, 0.1, -1.9, 0.3, 1.7, 0.5]";

// ---- energy ---------------------------------------------------------------

static double energy_drift(double rate, int substeps, double* e0_out) {
  std::string y = "seed: 1\nduration: 0.4\nrate_hz: " + std::to_string(rate) + "\nsubsteps: " + std::to_string(substeps) +
                  "\nrig: " + rig_path() +
                  "\ncontroller: {kp: 0, kd: 0, feedforward: none, feedback: 'true'}\n"
                  "trajectory: [{t: 0, q: " + HOLD_Q + "}]\n"
                  "initial: {qd: [1.6, -1.0, 2.0, 1.4, -2.4, 1.8, 3.0]}\n";
  Scenario sc = Scenario::load(write_tmp("energy.yaml", y));
  Simulator s(sc);
  Tick t;
  double e0 = 0, worst = 0;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    double e = s.plant().kinetic_energy(t.q, t.qd) + s.plant().potential_energy(t.q);
    if (k == 0) e0 = e;
    worst = std::max(worst, std::fabs(e - e0));
  }
  if (e0_out) *e0_out = s.plant().kinetic_energy(sc.q0, sc.qd0);
  return worst;
}

START_TEST(energy_conserved) {
  double ke0;
  double d = energy_drift(8000, 2, &ke0);
  // At 8 kHz the drift sits at round-off; the order shows at a coarse step.
  double c1 = energy_drift(250, 1, nullptr), c2 = energy_drift(250, 2, nullptr);
  printf("energy: KE0 %.4f J, drift over 0.4 s at 8 kHz x2: %.3e J; at 250 Hz: %.3e J (x1), %.3e J (x2), ratio %.1f\n",
         ke0, d, c1, c2, c1 / c2);
  ck_assert_msg(ke0 > 1.0, "initial kinetic energy too small to be a test: %g", ke0);
  ck_assert_msg(d < 1e-10 * ke0, "energy drift %g J of %g J", d, ke0);
  // RK4 is fourth order: halving the step must shrink the error by ~16.
  ck_assert_msg(c1 / c2 > 8, "error ratio %g between 1 and 2 sub-steps: not 4th order", c1 / c2);
}
END_TEST

// ---- statics --------------------------------------------------------------

// Mass distal to a link, summed from the URDF as urdfdom parsed it.
static double urdf_mass_below(const std::string& urdf, const std::string& link) {
  auto u = urdf::parseURDFFile(urdf);
  std::function<double(urdf::LinkConstSharedPtr)> sum = [&](urdf::LinkConstSharedPtr l) {
    double m = l->inertial ? l->inertial->mass : 0;
    for (auto& c : l->child_links) m += sum(c);
    return m;
  };
  return sum(u->getLink(link));
}

START_TEST(static_arm_weights) {
  std::string y = std::string("seed: 3\nduration: 0.1\nrig: ") + rig_path() +
                  "\ncontroller: {kp: 300, kd: 30, feedforward: gravity, feedback: 'true'}\n"
                  "trajectory: [{t: 0, q: " + HOLD_Q + "}]\n";
  Scenario sc = Scenario::load(write_tmp("static.yaml", y));
  Simulator s(sc);
  Tick t;
  for (int k = 0; k < 800; k++) s.step(t);
  const Model& m = s.plant();
  ck_assert_msg(t.qd.norm() < 1e-9, "arm moved: |qd| %g", t.qd.norm());
  Kin kin;
  m.kinematics(t.q, t.qd, kin);
  const double g = 9.81;
  for (size_t i = 0; i < m.sensors().size(); i++) {
    const Sensor& S = m.sensors()[i];
    const RigSensor& RS = sc.rig.sensors[i];
    double mass = urdf_mass_below(sc.rig.urdf, m.body(S.body).name);
    // The proximal side must hold the distal subtree up: +m g along world z.
    Vec3 F_world(0, 0, mass * g);
    // Its moment about the sensor origin: r_com x F, with the subtree's CoM.
    Vec3 mc = Vec3::Zero();
    double ms = 0;
    for (int b = 0; b < m.nbodies(); b++)
      if (m.is_ancestor(S.body, b)) {
        mc += m.body(b).m * (kin.pw[b] + kin.Rw[b] * m.body(b).c);
        ms += m.body(b).m;
      }
    Vec3 com = mc / ms;
    Vec3 M_world = (com - kin.pw[S.body]).cross(F_world);
    const Mat3& R = kin.Rw[S.body];
    Vec3 f = t.ft_true[i].head<3>(), mo = t.ft_true[i].tail<3>();
    ck_assert_msg((R * f - F_world).norm() < 1e-9 * mass * g + 1e-12, "%s: force %g %g %g, weight %g",
                  S.name.c_str(), (R * f).x(), (R * f).y(), (R * f).z(), mass * g);
    ck_assert_msg((R * mo - M_world).norm() < 1e-9 * (mass * g + 1), "%s: moment off by %g", S.name.c_str(),
                  (R * mo - M_world).norm());
    // Device reading: tool_on_sensor, rotated into the device frame.
    Vec3 dev = RS.R_dev.transpose() * (RS.tool_on_sensor ? Vec3(-f) : f);
    ck_assert_msg((t.ft_reading[i].head<3>() - dev).norm() < 1e-12 * (1 + mass), "%s: reading", S.name.c_str());
    printf("static: %s carries %.4f N (URDF mass below %.4f kg)\n", S.name.c_str(), (R * f).z(), mass);
  }
  // docs/design.md: the base sensor under the Panda with its hand carries ~171 N
  // before the rig's handle and tool; the rig adds both.
  ck_assert_msg(t.ft_true[0].head<3>().z() > 171.0, "base sensor carries only %g N", t.ft_true[0][2]);
}
END_TEST

// ---- pendulum -------------------------------------------------------------

static const char* PENDULUM_URDF = R"(<robot name="pendulum">
  <link name="world"/>
  <joint name="ft_joint" type="fixed"><parent link="world"/><child link="mount"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/></joint>
  <link name="mount"/>
  <joint name="hinge" type="revolute"><parent link="mount"/><child link="bob"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit effort="100" lower="-10" upper="10" velocity="100"/></joint>
  <link name="bob"><inertial><origin xyz="0 0 -0.4" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
</robot>
)";

static double agm(double a, double b) {
  for (int i = 0; i < 40; i++) {
    double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return a;
}

START_TEST(pendulum_analytic) {
  std::string urdf = write_tmp("pendulum.urdf", PENDULUM_URDF);
  std::string rig = write_tmp("pendulum_rig.yaml",
                              "model:\n  urdf: " + urdf +
                                  "\n  joints: [hinge]\n  sensors:\n"
                                  "    - {name: ft, joint: ft_joint, kind: ft6, reports: tool_on_sensor}\n");
  const double th0 = M_PI / 2, m = 1.5, l = 0.4, Ipiv = 0.02 + m * l * l, g = 9.81;
  std::string y = "seed: 1\nduration: 1.0\nsubsteps: 2\nrig: " + rig +
                  "\ncontroller: {kp: 0, kd: 0, feedforward: none, feedback: 'true'}\n"
                  "trajectory: [{t: 0, q: [0]}]\ninitial: {q: [1.5707963267948966]}\n";
  Scenario sc = Scenario::load(write_tmp("pendulum.yaml", y));
  Simulator s(sc);
  Tick t, prev;
  double quarter = -1, worst_f = 0;
  for (long k = 0; k < s.ticks(); k++) {
    prev = t;
    s.step(t);
    double th = t.q[0], w = t.qd[0];
    // Analytic acceleration and the force the mount must supply: m (a_com - g).
    double al = -(m * g * l / Ipiv) * std::sin(th);
    Vec3 a(-l * (std::cos(th) * al - std::sin(th) * w * w), 0, l * (std::sin(th) * al + std::cos(th) * w * w));
    Vec3 F = m * (a - Vec3(0, 0, -g));
    worst_f = std::max(worst_f, (t.ft_true[0].head<3>() - F).norm());
    ck_assert_msg(std::fabs(t.qdd[0] - al) < 1e-9, "tick %ld: qdd %g vs analytic %g", k, t.qdd[0], al);
    // Reading is the negative (tool on sensor).
    ck_assert(std::fabs(t.ft_reading[0][2] + t.ft_true[0][2]) < 1e-12);
    if (k > 0 && quarter < 0 && prev.q[0] > 0 && th <= 0)
      quarter = prev.t + (t.t - prev.t) * prev.q[0] / (prev.q[0] - th);
  }
  double T = 2 * M_PI * std::sqrt(Ipiv / (m * g * l)) / agm(1.0, std::cos(th0 / 2));
  printf("pendulum: quarter period %.9f s simulated, %.9f s analytic (AGM); worst mount force error %.3e N\n",
         quarter, T / 4, worst_f);
  ck_assert_msg(quarter > 0, "pendulum never reached the bottom");
  // Linear interpolation between 125 us ticks near the bottom (where the
  // motion is nearly linear in time) is good to well below a microsecond.
  ck_assert_msg(std::fabs(quarter - T / 4) < 1e-6, "quarter period %g vs %g", quarter, T / 4);
  ck_assert_msg(worst_f < 1e-8, "mount force error %g N", worst_f);
}
END_TEST

// ---- Newton's law by finite differences ------------------------------------

// Linear momentum and angular momentum about the root origin of a subtree.
static void subtree_momentum(const Model& m, int root, const VecX& q, const VecX& qd, Vec3& P, Vec3& L) {
  Kin k;
  m.kinematics(q, qd, k);
  P = L = Vec3::Zero();
  for (int b = 0; b < m.nbodies(); b++)
    if (m.is_ancestor(root, b)) {
      const Body& B = m.body(b);
      Vec3 w = k.Rw[b] * k.v[b].tail<3>();
      Vec3 vc = k.Rw[b] * (k.v[b].head<3>() + k.v[b].tail<3>().cross(B.c));
      Vec3 pc = k.pw[b] + k.Rw[b] * B.c;
      P += B.m * vc;
      L += pc.cross(B.m * vc) + k.Rw[b] * B.Ic * k.Rw[b].transpose() * w;
    }
}

START_TEST(ft_newton_finite_difference) {
  // The arm falls freely (no actuator torque, so the motion is smooth across
  // ticks) with a sinusoidal push on the tool: the wrist sensor's wrench must
  // equal the rate of change of the tool's momentum minus gravity and the
  // push (Newton and Euler for the subtree, by central differences).
  std::string y = std::string("seed: 5\nduration: 0.3\nrig: ") + rig_path() +
                  "\ncontroller: {kp: 0, kd: 0, feedforward: none, feedback: 'true'}\n"
                  "trajectory: [{t: 0, q: [0, -0.4, 0, -2.0, 0, 1.6, 0.8]}]\n"
                  "initial: {qd: [0.5, -0.3, 0.4, 0.6, -0.8, 0.7, 1.2]}\n"
                  "perturb: {mass: 0.05, com: 0.005, inertia: 0.05}\n"
                  "forces: [{name: push, link: panda_hand, point: [0.0, 0.03, 0.06], force: [3, -5, 8],"
                  " profile: {type: sine, t0: 0.0, freq_hz: 3}}]\n";
  Scenario sc = Scenario::load(write_tmp("newton.yaml", y));
  Simulator s(sc);
  const Model& m = s.plant();
  int si = -1;
  for (size_t i = 0; i < m.sensors().size(); i++)
    if (m.sensors()[i].name == "ee_ft") si = (int)i;
  ck_assert(si >= 0);
  int root = m.sensors()[si].body;
  double msub = 0;
  Kin k0;
  for (int b = 0; b < m.nbodies(); b++)
    if (m.is_ancestor(root, b)) msub += m.body(b).m;
  std::vector<Tick> ticks(s.ticks());
  for (auto& t : ticks) s.step(t);
  double h = 1.0 / sc.rate_hz, worst_f = 0, worst_m = 0, scale_f = 0, scale_m = 0;
  for (size_t k = 1; k + 1 < ticks.size(); k += 37) {
    Vec3 Pp, Lp, Pm, Lm;
    subtree_momentum(m, root, ticks[k + 1].q, ticks[k + 1].qd, Pp, Lp);
    subtree_momentum(m, root, ticks[k - 1].q, ticks[k - 1].qd, Pm, Lm);
    Vec3 dP = (Pp - Pm) / (2 * h), dL = (Lp - Lm) / (2 * h);
    Kin kin;
    m.kinematics(ticks[k].q, ticks[k].qd, kin);
    Vec3 Fext = Vec3::Zero(), Mext = Vec3::Zero(), Mg = Vec3::Zero();
    for (auto& c : ticks[k].contacts) {
      Fext += c.force_base;
      Mext += c.point_base.cross(c.force_base);
    }
    for (int b = 0; b < m.nbodies(); b++)
      if (m.is_ancestor(root, b))
        Mg += (kin.pw[b] + kin.Rw[b] * m.body(b).c).cross(m.body(b).m * m.gravity);
    Vec3 F = kin.Rw[root] * ticks[k].ft_true[si].head<3>();
    Vec3 M = kin.Rw[root] * ticks[k].ft_true[si].tail<3>() + kin.pw[root].cross(F);
    worst_f = std::max(worst_f, (F - (dP - msub * m.gravity - Fext)).norm());
    worst_m = std::max(worst_m, (M - (dL - Mg - Mext)).norm());
    scale_f = std::max(scale_f, F.norm());
    scale_m = std::max(scale_m, M.norm());
  }
  printf("newton-euler: ee_ft vs momentum rates: force %.3e N (|F| <= %.2f), moment %.3e Nm (|M| <= %.2f)\n",
         worst_f, scale_f, worst_m, scale_m);
  ck_assert_msg(scale_f > 5 && scale_m > 1, "not a test: the tool is barely loaded");
  ck_assert_msg(worst_f < 1e-5 * scale_f, "sensor force disagrees with Newton's law by %g N", worst_f);
  ck_assert_msg(worst_m < 1e-5 * scale_m, "sensor moment disagrees with Euler's law by %g Nm", worst_m);
}
END_TEST

// ---- tau_ext = J^T F --------------------------------------------------------

START_TEST(tau_ext_jacobian_transpose) {
  std::string y = std::string("seed: 9\nduration: 0.05\nrig: ") + rig_path() +
                  "\ncontroller: {kp: 300, kd: 30}\n"
                  "trajectory: [{t: 0, q: " + HOLD_Q + "}]\n"
                  "forces: [{name: a, link: panda_link4, point: [0.02, 0.05, -0.03], force: [10, -4, 6],"
                  " profile: {type: step, t0: 0.01}},"
                  " {name: b, link: ee_ft_link, point: [0.01, 0.0, 0.02], force: [1, 2, -3], frame: link,"
                  " profile: {type: constant}}]\n"
                  "torques: [{joint: panda_joint5, amplitude: 2.5, profile: {type: constant}}]\n";
  Scenario sc = Scenario::load(write_tmp("jt.yaml", y));
  Simulator s(sc);
  const Model& m = s.plant();
  Tick t;
  for (int k = 0; k < 200; k++) s.step(t);
  ck_assert_int_eq((int)t.contacts.size(), 2);
  VecX expect = VecX::Zero(m.ndof());
  expect[4] += 2.5;
  for (auto& c : t.contacts) {
    const PointForce& pf = sc.forces[c.index];
    for (int j = 0; j < m.ndof(); j++) {
      const double e = 1e-6;
      VecX qp = t.q, qm = t.q;
      qp[j] += e;
      qm[j] -= e;
      Kin kp, km;
      m.kinematics(qp, t.qd, kp);
      m.kinematics(qm, t.qd, km);
      Vec3 dp = ((kp.pw[pf.body] + kp.Rw[pf.body] * pf.point) - (km.pw[pf.body] + km.Rw[pf.body] * pf.point)) / (2 * e);
      expect[j] += dp.dot(c.force_base);
    }
  }
  ck_assert_msg((t.tau_ext - expect).norm() < 1e-6, "tau_ext off by %g", (t.tau_ext - expect).norm());
  // Sensor truths: base sees both contacts, the wrist sensor only the tool's,
  // the handle nothing; segments split them.
  int base = 0, ui = 1, ee = 2;
  Vec6 wa = Vec6::Zero(), wb = Vec6::Zero();
  for (auto& c : t.contacts) {
    Vec6& w = sc.forces[c.index].name == "a" ? wa : wb;
    w.head<3>() = c.force_base;
    w.tail<3>() = c.point_base.cross(c.force_base);
  }
  ck_assert((t.ext_sensor_base[base] - (wa + wb)).norm() < 1e-9);
  ck_assert((t.ext_sensor_base[ee] - wb).norm() < 1e-9);
  ck_assert(t.ext_sensor_base[ui].norm() < 1e-12);
  ck_assert((t.ext_segment_base[base] - wa).norm() < 1e-9);
  ck_assert((t.ext_segment_base[ee] - wb).norm() < 1e-9);
  ck_assert_int_eq(s.segment_of_body(sc.forces[0].body), base);
  ck_assert_int_eq(s.segment_of_body(sc.forces[1].body), ee);
}
END_TEST

// ---- determinism -----------------------------------------------------------

static std::string run_prefix(const Scenario& sc, long ticks) {
  Simulator s(sc);
  CanOut co(sc.rig, s.nominal());
  Tick t;
  std::string out;
  for (long k = 0; k < ticks; k++) {
    s.step(t);
    out += truth_line(s, t);
    out += samples_line(s, t);
    co.tick(t, out);
  }
  return out;
}

START_TEST(scenarios_deterministic) {
  DIR* d = opendir("tests/scenarios");
  ck_assert_msg(d != nullptr, "tests/scenarios missing");
  int count = 0;
  while (dirent* e = readdir(d)) {
    std::string n = e->d_name;
    if (n.size() < 6 || n.substr(n.size() - 5) != ".yaml") continue;
    Scenario sc = Scenario::load("tests/scenarios/" + n);
    std::string a = run_prefix(sc, 160), b = run_prefix(sc, 160);
    ck_assert_msg(a == b, "%s: two runs from seed %llu differ", n.c_str(), (unsigned long long)sc.seed);
    bool noisy = sc.tau_noise.maxCoeff() > 0 || sc.err_mass > 0;
    for (auto& f : sc.ft) noisy |= f.force_noise > 0;
    if (noisy) {
      Scenario sc2 = sc;
      sc2.seed++;
      ck_assert_msg(run_prefix(sc2, 160) != a, "%s: seed does not matter", n.c_str());
    }
    count++;
  }
  closedir(d);
  printf("determinism: %d scenarios regenerate identically from their seeds\n", count);
  ck_assert_msg(count >= 8, "only %d scenarios", count);
}
END_TEST

// ---- CAN log against an independent decoder --------------------------------

START_TEST(can_log_cantools) {
  // A contact scenario's first 0.1 s encoded through the rig's DBC, checked
  // frame by frame by cantools (tests/sim/check_can.py) against the samples;
  // then one corrupted gauge byte must make the same check fail.
  Scenario sc = Scenario::load("tests/scenarios/multi_contact.yaml");
  sc.duration = 0.1;
  Simulator s(sc);
  CanOut co(sc.rig, s.nominal());
  std::string can, samples;
  Tick t;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    co.tick(t, can);
    samples += samples_line(s, t);
  }
  ck_assert_int_eq((int)co.frames_written, 4 * (int)s.ticks());
  ck_assert_int_eq((int)co.saturated, 0);
  std::string logp = write_tmp("can.log", can), smp = write_tmp("samples.jsonl", samples);
  std::string cmd = "python3 tests/sim/check_can.py config/rig.yaml " + logp + " " + smp;
  int rc = system(cmd.c_str());
  ck_assert_msg(rc == 0, "cantools disagrees with the simulator's CAN log (status %d)", rc);
  // Corrupt the last data byte of the TOOL_HUB frame of tick 10 (inside the
  // handle sensor's last gauge).
  size_t pos = 0;
  for (int line = 0; line < 4 * 10 + 3; line++) pos = can.find('\n', pos) + 1;
  size_t eol = can.find('\n', pos);
  ck_assert_msg(can.find("vcan3", pos) < eol, "line %zu is not the TOOL_HUB frame", pos);
  char& c = can[eol - 3];
  c = c == 'F' ? '0' : 'F';
  write_tmp("can.log", can);
  rc = system((cmd + " > /dev/null 2>&1").c_str());
  ck_assert_msg(rc != 0, "a corrupted frame went unnoticed");
}
END_TEST

// ---- a 1-axis torque sensor on the CAN log ---------------------------------

START_TEST(can_log_torque_sensor) {
  // The rig with its tool sensor a 1-axis torque sensor about z (model:
  // torque1, devices.torque with a scale and a bias, a DBC signal in mNm):
  // every tick's frame, decoded with the drivers' DBC decoder and the
  // daemon's rule (value_SI * scale - bias), gives back the simulated
  // reading to the signal's resolution.
  auto slurp = [](const char* f) {
    std::ifstream i(f);
    return std::string(std::istreambuf_iterator<char>(i), std::istreambuf_iterator<char>());
  };
  std::string dbc = slurp("config/rig.dbc");
  {
    size_t k = dbc.find("BA_DEF_ BO_ \"VFrameFormat\"");
    ck_assert(k != std::string::npos);
    dbc.insert(k, "BO_ 320 TQ_HUB: 8 TOOL_HUB\n SG_ EE_TQ : 0|32@1- (0.001,0) [-2000000|2000000] \"mNm\" CONTROLLER\n\n");
    dbc += "BA_ \"VFrameFormat\" BO_ 320 14;\n";
  }
  std::string y = slurp(RIG);
  auto edit = [](std::string& t, const std::string& a, const std::string& b) {
    size_t k = t.find(a);
    ck_assert_msg(k != std::string::npos, "fixture text not found: %s", a.c_str());
    t.replace(k, a.size(), b);
  };
  edit(y, "      kind: ft6\n      reports: tool_on_sensor\n      rotation_rpy: [0, 0, 1.5707963267948966]",
       "      kind: torque1\n      axis: [0, 0, 1]\n      reports: tool_on_sensor");
  edit(y, "messages: [TOOL_HUB]}", "messages: [TOOL_HUB, TQ_HUB]}");
  size_t a = y.find("    - name: ee_ft\n      gauges:"), b = y.find("# F/T bias at start-up");
  ck_assert(a != std::string::npos && b != std::string::npos);
  y.replace(a, b - a, "  torque:\n    - {name: ee_ft, torque: TQ_HUB.EE_TQ, scale: 2.0, bias: 0.5, max_age_us: 375}\n\n");
  write_tmp("rig.dbc", dbc);
  write_tmp("rig.urdf", slurp("config/rig.urdf"));
  std::string rig = write_tmp("rig_tq.yaml", y);
  std::string sy = slurp("tests/scenarios/contact_ee.yaml");
  edit(sy, "rig: ../../config/rig.yaml", "rig: " + rig);
  edit(sy, "noise: noise/realistic.yaml", "noise: " + rig_path().substr(0, rig_path().size() - strlen(RIG)) +
                                              "tests/scenarios/noise/realistic.yaml");
  Scenario sc = Scenario::load(write_tmp("tq.yaml", sy));
  sc.duration = 0.05;
  Simulator s(sc);
  CanOut co(sc.rig, s.nominal());
  Tick t;
  const cd_dbc& db = co.dbc();
  const cd_dbc_message* m = cd_dbc_find_message(&db, "TQ_HUB");
  ck_assert_ptr_nonnull(m);
  const cd_dbc_signal* sg = cd_dbc_find_signal(&db, m, "EE_TQ");
  int si = (int)(sg - cd_dbc_signals(&db, m));
  double worst = 0, largest = 0;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    std::vector<cd_frame> fr;
    std::vector<std::string> ifs;
    co.frames(t, fr, ifs);
    bool found = false;
    for (size_t i = 0; i < fr.size(); i++) {
      if (co.messages()[i].m != m) continue;
      found = true;
      ck_assert_str_eq(ifs[i].c_str(), "vcan3");
      std::vector<double> v(m->n_signals);
      std::vector<uint8_t> st(m->n_signals);
      ck_assert_int_ge(cd_dbc_decode(m, &db, &fr[i], v.data(), st.data(), nullptr), 0);
      double got = v[si] * 1e-3 * 2.0 - 0.5;
      worst = std::max(worst, std::fabs(got - t.ft_reading[2][0]));
      largest = std::max(largest, std::fabs(t.ft_reading[2][0]));
    }
    ck_assert(found);
  }
  printf("torque sensor on the CAN log: %ld ticks, |reading| up to %.3f N m, decoded within %.2e N m\n",
         s.ticks(), largest, worst);
  ck_assert(largest > 0.01);
  ck_assert_msg(worst <= 0.5 * 1e-6 * 2.0 + 1e-12, "decoded reading off by %g", worst);
}
END_TEST

// ---- sensor models ----------------------------------------------------------

START_TEST(sensor_models) {
  // Static hold with an exact model, so the true wrench and torque are
  // constant; then the sensor models alone shape the readings.
  std::string y = std::string("seed: 21\nduration: 1.0\nrig: ") + rig_path() +
                  "\ncontroller: {kp: 300, kd: 30, feedforward: gravity, feedback: 'true'}\n"
                  "trajectory: [{t: 0, q: " + HOLD_Q + "}]\n"
                  "joints: {counts_per_rev: 4096, vel_resolution: 0.001, tau_noise: 0.05, tau_bias: 0.3,"
                  " rate_hz: 4000}\n"
                  "ft:\n  ee_ft: {rate_hz: 1000, force_noise: 0.2, moment_noise: 0.01,"
                  " bias: [1, 2, 3, 0.1, 0.2, 0.3], drift_per_s: [0.5, 0, 0, 0, 0, -0.05]}\n";
  Scenario sc = Scenario::load(write_tmp("sensors.yaml", y));
  Simulator s(sc);
  const int ee = 2;
  const RigSensor& RS = sc.rig.sensors[ee];
  ck_assert_str_eq(RS.name.c_str(), "ee_ft");
  const double res = 2 * M_PI / 4096;
  Tick t;
  Vec6 last = Vec6::Zero(), sum = Vec6::Zero(), sq = Vec6::Zero();
  double tsum = 0, tsq = 0;
  long nft = 0, nj = 0;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    ck_assert_msg(t.ft_fresh[ee] == (k % 8 == 0), "tick %ld: F/T freshness", k);
    ck_assert_msg(t.joint_fresh == (k % 2 == 0), "tick %ld: joint freshness", k);
    ck_assert(t.ft_fresh[0] && t.ft_fresh[1]);  // the others at the scenario rate
    if (!t.ft_fresh[ee]) {
      ck_assert_msg(t.ft_reading[ee] == last, "tick %ld: reading not held between samples", k);
    } else {
      Vec6 w = -t.ft_true[ee], dev;
      dev.head<3>() = RS.R_dev.transpose() * w.head<3>();
      dev.tail<3>() = RS.R_dev.transpose() * w.tail<3>();
      Vec6 bias;
      bias << 1 + 0.5 * t.t, 2, 3, 0.1, 0.2, 0.3 - 0.05 * t.t;
      Vec6 noise = t.ft_reading[ee] - dev - bias;
      sum += noise;
      sq += noise.cwiseProduct(noise);
      nft++;
      last = t.ft_reading[ee];
    }
    for (int j = 0; j < 7; j++) {
      double c = t.q_meas[j] / res;
      ck_assert_msg(std::fabs(c - std::round(c)) < 1e-6, "q_meas not on the encoder grid");
      ck_assert(std::fabs(t.q_meas[j] - t.q[j]) <= res / 2 + 1e-12);
    }
    if (t.joint_fresh) {
      double e = t.tau_meas[3] - t.tau_act[3] - 0.3;
      tsum += e;
      tsq += e * e;
      nj++;
    }
  }
  ck_assert_int_eq(nft, 1000);
  for (int i = 0; i < 6; i++) {
    double sd = i < 3 ? 0.2 : 0.01, mean = sum[i] / nft, std = std::sqrt(sq[i] / nft - mean * mean);
    // 1000 samples: the mean within 4 sigma/sqrt(N), the spread within 10 %.
    ck_assert_msg(std::fabs(mean) < 4 * sd / std::sqrt((double)nft), "axis %d: noise mean %g", i, mean);
    ck_assert_msg(std::fabs(std / sd - 1) < 0.1, "axis %d: noise std %g, configured %g", i, std, sd);
  }
  double tm = tsum / nj, ts = std::sqrt(tsq / nj - tm * tm);
  ck_assert_msg(std::fabs(tm) < 4 * 0.05 / std::sqrt((double)nj) && std::fabs(ts / 0.05 - 1) < 0.1,
                "torque noise mean %g std %g", tm, ts);
  printf("sensors: F/T at 1 kHz held 8 ticks, bias and drift exact, noise std %.4f N (0.2); torque bias %.4f+0.3\n",
         std::sqrt(sq[0] / nft), tm);
}
END_TEST

// ---- scenario contact geometry ----------------------------------------------

// Signed distance from p (link frame) to one URDF collision primitive, and
// the outward normal of the nearest surface.
static double prim_distance(const urdf::Collision& c, const Vec3& p, Vec3& n) {
  const auto& o = c.origin;
  Mat3 R = Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z).toRotationMatrix();
  Vec3 x = R.transpose() * (p - Vec3(o.position.x, o.position.y, o.position.z)), nl;
  double d;
  switch (c.geometry->type) {
    case urdf::Geometry::SPHERE: {
      double r = static_cast<urdf::Sphere&>(*c.geometry).radius;
      d = x.norm() - r;
      nl = x.normalized();
      break;
    }
    case urdf::Geometry::CYLINDER: {
      auto& cy = static_cast<urdf::Cylinder&>(*c.geometry);
      double rho = std::hypot(x.x(), x.y()), dr = rho - cy.radius, da = std::fabs(x.z()) - cy.length / 2;
      Vec3 radial = rho > 0 ? Vec3(x.x() / rho, x.y() / rho, 0) : Vec3::UnitX();
      Vec3 axial(0, 0, x.z() >= 0 ? 1 : -1);
      if (dr <= 0 && da <= 0) {
        d = std::max(dr, da);
        nl = dr > da ? radial : axial;
      } else {
        d = std::hypot(std::max(dr, 0.0), std::max(da, 0.0));
        nl = (std::max(dr, 0.0) * radial + std::max(da, 0.0) * axial).normalized();
      }
      break;
    }
    case urdf::Geometry::BOX: {
      auto& b = static_cast<urdf::Box&>(*c.geometry);
      Vec3 h(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2), q = x.cwiseAbs() - h;
      int i;
      double qmax = q.maxCoeff(&i);
      if (qmax <= 0) {
        d = qmax;
        nl = Vec3::Zero();
        nl[i] = x[i] >= 0 ? 1 : -1;
      } else {
        Vec3 e = q.cwiseMax(0.0);
        d = e.norm();
        nl = e.cwiseProduct(x.cwiseSign()).normalized();
      }
      break;
    }
    default: n = Vec3::Zero(); return 1e9;  // meshes are not used by the scenarios
  }
  n = R * nl;
  return d;
}

START_TEST(scenario_contacts_on_surfaces) {
  // Every point force of every scenario sits on its link's collision surface
  // (within 0.05 mm, inside no primitive), and pushes into it, except the
  // cases named for what they are: pulls point out, tangential forces along.
  DIR* d = opendir("tests/scenarios");
  ck_assert(d != nullptr);
  int checked = 0;
  while (dirent* e = readdir(d)) {
    std::string fn = e->d_name;
    if (fn.size() < 6 || fn.substr(fn.size() - 5) != ".yaml") continue;
    Scenario sc = Scenario::load("tests/scenarios/" + fn);
    auto u = urdf::parseURDFFile(sc.rig.urdf);
    for (auto& f : sc.forces) {
      auto link = u->getLink(f.link);
      ck_assert_msg(link && !link->collision_array.empty(), "%s: %s has no collision geometry", fn.c_str(),
                    f.link.c_str());
      double best = 1e9;
      Vec3 nbest = Vec3::Zero();
      for (auto& c : link->collision_array) {
        Vec3 n;
        double dist = prim_distance(*c, f.point, n);
        ck_assert_msg(dist > -5e-5, "%s: %s: point inside a collision shape of %s (%g m)", fn.c_str(),
                      f.name.c_str(), f.link.c_str(), dist);
        if (dist < best) {
          best = dist;
          nbest = n;
        }
      }
      ck_assert_msg(std::fabs(best) < 5e-5, "%s: %s: point %g m off the surface of %s", fn.c_str(), f.name.c_str(),
                    best, f.link.c_str());
      ck_assert_msg(f.in_link, "%s: %s: direction check needs frame: link", fn.c_str(), f.name.c_str());
      double c = f.force.normalized().dot(nbest);
      if (f.name.rfind("pull", 0) == 0)
        ck_assert_msg(c > 0.9, "%s: %s should pull (cos %g)", fn.c_str(), f.name.c_str(), c);
      else if (f.name.rfind("tangential", 0) == 0)
        ck_assert_msg(std::fabs(c) < 1e-3, "%s: %s should be tangential (cos %g)", fn.c_str(), f.name.c_str(), c);
      else
        ck_assert_msg(c < -0.9, "%s: %s should push into %s (cos %g)", fn.c_str(), f.name.c_str(),
                      f.link.c_str(), c);
      checked++;
    }
  }
  closedir(d);
  printf("contacts: %d scenario forces on their links' surfaces, directions as named\n", checked);
  ck_assert_int_ge(checked, 10);
}
END_TEST

// ---- replayer without CAN ---------------------------------------------------

static std::string slurp(const std::string& p) {
  std::ifstream f(p);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

static long json_int(const std::string& js, const std::string& key) {
  size_t p = js.find("\"" + key + "\":");
  ck_assert_msg(p != std::string::npos, "no %s in %s", key.c_str(), js.c_str());
  return std::stol(js.substr(p + key.size() + 3));
}

START_TEST(replayer_dry_run_and_errors) {
  // The replayer's log handling on a host without CAN (--dry-run paces but
  // opens nothing): frame and wake-up counts, interface mapping and skipping,
  // loops, and a malformed line refused with its file and line.
  std::string log =
      "(1700000000.000000) vcan0 100##1" + std::string(64, '0') + "\n"
      "(1700000000.000000) vcan1 110##1" + std::string(64, '1') + "\n"
      "# a comment\n\n"
      "(1700000000.000125) vcan0 100##1" + std::string(64, '2') + "\n"
      "(1700000000.000125) vcan1 110##1" + std::string(64, '3') + "\n"
      "(1700000000.000250) vcan0 123#DEADBEEF\n";
  std::string lp = write_tmp("r.log", log), jp = tmpdir + "/r.json";
  std::string bin = "build/bin/contactd-replay ";
  int rc = system((bin + lp + " --dry-run --quiet --loops 3 --json " + jp).c_str());
  ck_assert_int_eq(WEXITSTATUS(rc), 0);
  std::string js = slurp(jp);
  ck_assert_int_eq(json_int(js, "frames"), 15);
  ck_assert_int_eq(json_int(js, "wakeups"), 9);
  ck_assert_int_eq(json_int(js, "skipped"), 0);
  ck_assert_int_eq(json_int(js, "sent"), 0);
  rc = system((bin + lp + " vcan1=can7 --dry-run --quiet --json " + jp).c_str());
  ck_assert_int_eq(WEXITSTATUS(rc), 0);
  js = slurp(jp);
  ck_assert_int_eq(json_int(js, "frames"), 2);
  ck_assert_int_eq(json_int(js, "skipped"), 3);
  ck_assert_msg(js.find("\"log\":\"vcan1\",\"iface\":\"can7\"") != std::string::npos, "%s", js.c_str());
  std::string bad = write_tmp("bad.log", log + "(1700000000.000375) vcan0 100#XYZ\n");
  std::string ep = tmpdir + "/err.txt";
  rc = system((bin + bad + " --dry-run --quiet 2> " + ep).c_str());
  ck_assert_int_eq(WEXITSTATUS(rc), 1);
  std::string err = slurp(ep);
  ck_assert_msg(err.find("bad.log:8:") != std::string::npos, "%s", err.c_str());
  std::string back = write_tmp("back.log", "(1700000000.000125) vcan0 100#00\n(1700000000.000000) vcan0 100#01\n");
  rc = system((bin + back + " --dry-run --quiet 2> " + ep).c_str());
  ck_assert_int_eq(WEXITSTATUS(rc), 1);
  err = slurp(ep);
  ck_assert_msg(err.find("back.log:2:") != std::string::npos && err.find("backwards") != std::string::npos, "%s",
                err.c_str());
  rc = system((bin + lp + " --speed 0 2> " + ep).c_str());
  ck_assert_int_eq(WEXITSTATUS(rc), 2);
}
END_TEST

// ---- the simulator's model against core's, two independent codes ----------

START_TEST(core_model_agrees) {
  // M(q) and g(q) from core's composite-rigid-body inspection functions,
  // and at rest each sensor's n̄ (the wrench it must carry), against the
  // simulator's own CRBA and Newton-Euler on the same rig: the two share
  // only the URDF and the configuration.
  Rig rig = Rig::load(RIG);
  Model sm = rig.build();
  cd_model* cm = nullptr;
  char err[512];
  ck_assert_msg(cd_model_load(RIG, &cm, err, sizeof err) == 0, "%s", err);
  cd_ws* ws = cd_ws_new(cm);
  const int n = sm.ndof(), ns = (int)sm.sensors().size();
  ck_assert_int_eq(cd_model_joint_count(cm), n);
  ck_assert_int_eq(cd_model_sensor_count(cm), ns);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  double worst_m = 0, worst_g = 0, worst_s = 0;
  for (int trial = 0; trial < 20; trial++) {
    VecX q(n);
    for (int j = 0; j < n; j++) q[j] = U(rng);
    std::vector<double> M(n * n), g(n), nbar(cd_model_coord_count(cm));
    ck_assert_int_eq(cd_mass_matrix(cm, ws, q.data(), M.data()), 0);
    ck_assert_int_eq(cd_gravity(cm, ws, q.data(), g.data()), 0);
    std::vector<double> zero(n, 0.0);
    ck_assert_int_eq(cd_nbar(cm, ws, q.data(), zero.data(), nbar.data()), 0);
    MatX Ms = sm.mass_matrix(q);
    std::vector<Vec6> f;
    VecX gs = sm.rnea(q, VecX::Zero(n), VecX::Zero(n), nullptr, true, &f);
    for (int i = 0; i < n; i++) {
      worst_g = std::max(worst_g, std::fabs(g[i] - gs[i]));
      for (int j = 0; j < n; j++) worst_m = std::max(worst_m, std::fabs(M[i * n + j] - Ms(i, j)));
    }
    for (int si = 0; si < ns; si++) {
      int c0 = cd_model_sensor_coord(cm, si);
      for (int c = 0; c < 6; c++) worst_s = std::max(worst_s, std::fabs(nbar[c0 + c] - f[sm.sensors()[si].body][c]));
    }
  }
  printf("core vs simulator over 20 random poses: |dM| %.2e, |dg| %.2e N m, |d n_sensor| %.2e\n", worst_m, worst_g,
         worst_s);
  ck_assert_msg(worst_m < 1e-10, "mass matrices differ by %g", worst_m);
  ck_assert_msg(worst_g < 1e-9, "gravity torques differ by %g N m", worst_g);
  ck_assert_msg(worst_s < 1e-9, "static sensor wrenches differ by %g", worst_s);
  cd_ws_free(ws);
  cd_model_free(cm);
}
END_TEST


// ---- the observer's discretization against the simulator's held actuation --

// Largest |F/T force residual| of the end-effector sensor over the first
// second of the decoupling scenario (true external wrench zero), at `rate`.
static double decoupling_ee_error(double rate, int discretization) {
  Scenario sc = Scenario::load("tests/scenarios/decoupling.yaml");
  sc.duration = 1.0;
  sc.rate_hz = sc.joint_rate_hz = rate;
  for (auto& f : sc.ft) f.rate_hz = rate;
  Simulator s(sc);
  cd_model* cm = nullptr;
  char err[512];
  ck_assert_msg(cd_model_load(RIG, &cm, err, sizeof err) == 0, "%s", err);
  cd_ws* ws = cd_ws_new(cm);
  ck_assert_int_eq(cd_ws_set_discretization(ws, discretization), 0);
  const int n = cd_model_joint_count(cm), ns = cd_model_sensor_count(cm), ee = 2;
  ck_assert_str_eq(cd_model_sensor_name(cm, ee), "ee_ft");
  Tick t;
  cd::StepOutput o(n);
  double worst = 0;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    cd::StepInput in(n);
    for (int j = 0; j < n; j++) {
      in.q[j] = t.q_meas[j];
      in.qd[j] = t.qd_meas[j];
      in.tau[j] = t.tau_meas[j];
    }
    for (int si = 0; si < ns; si++)
      for (int i = 0; i < 6; i++) in.wrench[si][i] = t.ft_reading[si][i];
    in.dt = 1.0 / rate;
    ck_assert_int_eq(cd_step(cm, ws, &in, &o), 0);
    worst = std::max(worst, Vec3(o.r_sensor[ee][0], o.r_sensor[ee][1], o.r_sensor[ee][2]).norm());
  }
  cd_ws_free(ws);
  cd_model_free(cm);
  return worst;
}

START_TEST(observer_held_actuation) {
  // The simulator holds each tick's actuator torque over the period; the F/T
  // readings jump with it. The trapezoid leaves an O(dt) error (halving with
  // the step), the held-input update a second-order one (a quarter).
  double z8 = decoupling_ee_error(8000, CD_DISCRETE_ZOH), z16 = decoupling_ee_error(16000, CD_DISCRETE_ZOH);
  double t8 = decoupling_ee_error(8000, CD_DISCRETE_TRAPEZOID), t16 = decoupling_ee_error(16000, CD_DISCRETE_TRAPEZOID);
  printf("held actuation, ee force residual (true 0): zoh %.2e / %.2e N at 8 / 16 kHz (ratio %.2f), trapezoid "
         "%.2e / %.2e N (ratio %.2f)\n", z8, z16, z8 / z16, t8, t16, t8 / t16);
  ck_assert_msg(t8 > 1e-3, "the trapezoid's first-order error is gone (%g N): the test no longer shows it", t8);
  // The goal of the held-input update: 1e-3 N at 8 kHz, and far below the
  // trapezoid (the rest is the age of B, recomputed every 16 ms).
  ck_assert_msg(z8 < 1e-3 && t8 / z8 > 20, "held-input update error %g N (trapezoid %g N)", z8, t8);
  ck_assert_msg(z8 / z16 > 3 && z8 / z16 < 5, "held-input update not second order (ratio %g)", z8 / z16);
  ck_assert_msg(t8 / t16 > 1.6 && t8 / t16 < 2.5, "trapezoid not first order here (ratio %g)", t8 / t16);
}
END_TEST


// ---- 1-axis isolation end to end ------------------------------------------------

START_TEST(one_axis_tool_push) {
  // The issue's layout (tests/unit/core/rig_1axis.yaml: base F/T, 1-axis
  // sensor behind joint 4, flange F/T, 1-axis sensor after it): one 15 N push
  // on the tool, simulated with the realistic noise profile and run through
  // the core. It is detected on the tool segment and on no other, localized
  // on the hand.
  std::string root = rig_path().substr(0, rig_path().size() - strlen(RIG));
  std::string rig = root + "tests/unit/core/rig_1axis.yaml";
  std::string y = std::string("seed: 41\nduration: 1.0\nrig: ") + rig + "\nnoise: " + root +
                  "tests/scenarios/noise/realistic.yaml\n"
                  "controller: {kp: 300, kd: 30, feedforward: gravity}\n"
                  "trajectory: [{t: 0, q: " + HOLD_Q + "}]\n"
                  "forces: [{name: push, link: panda_hand, point: [0.05, 0.02, 0.03], force: [-14.55, 3.64, 0.0],"
                  " frame: link, profile: {type: step, t0: 0.4, t1: 0.8}}]\n";
  Scenario sc = Scenario::load(write_tmp("tool1axis.yaml", y));
  Simulator s(sc);
  cd_model* cm = nullptr;
  char err[512];
  ck_assert_msg(cd_model_load(rig.c_str(), &cm, err, sizeof err) == 0, "%s", err);
  cd_ws* ws = cd_ws_new(cm);
  const int n = cd_model_joint_count(cm), ns = cd_model_sensor_count(cm);
  int tool = -1;
  for (int g = 0; g < ns; g++)
    if (std::string(cd_model_segment_name(cm, g)) == "tool_ts") tool = g;
  ck_assert_int_ge(tool, 0);
  Tick t;
  cd::StepOutput o(n);
  int detects = 0, elsewhere = 0, on_hand = 0, localized = 0;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    cd::StepInput in(n);
    for (int j = 0; j < n; j++) {
      in.q[j] = t.q_meas[j];
      in.qd[j] = t.qd_meas[j];
      in.tau[j] = t.tau_meas[j];
    }
    for (int g = 0; g < ns; g++)
      for (int i = 0; i < 6; i++) in.wrench[g][i] = t.ft_reading[g][i];
    in.dt = 1.0 / sc.rate_hz;
    ck_assert_int_eq(cd_step(cm, ws, &in, &o), 0);
    for (int e = 0; e < o.contacts.nevents; e++)
      if (o.contacts.event[e].kind == CD_CONTACT_EVENT_DETECT) {
        if (o.contacts.event[e].segment == tool)
          detects++;
        else
          elsewhere++;
      }
    const cd_contact& c = o.contacts.contact[tool];
    if ((c.flags & CD_CONTACT_ACTIVE) && (c.flags & CD_CONTACT_LOCALIZED) && !(c.flags & CD_CONTACT_SETTLING)) {
      localized++;
      on_hand += std::string(cd_model_link_name(cm, c.link)) == "panda_hand";
    }
  }
  printf("1-axis rig, 15 N tool push: %d detection(s) on tool_ts, %d elsewhere; %d of %d settled samples on the hand\n",
         detects, elsewhere, on_hand, localized);
  ck_assert_int_eq(detects, 1);
  ck_assert_int_eq(elsewhere, 0);
  ck_assert_msg(localized > 1000 && on_hand == localized, "localized %d, on the hand %d", localized, on_hand);
  cd_ws_free(ws);
  cd_model_free(cm);
}
END_TEST

// ---- noise profiles -----------------------------------------------------------

START_TEST(noise_profile_joint_module) {
  // The realistic profile's joint velocity is what a joint module computes:
  // the motor-side count difference over one period through a Butterworth
  // filter. Checked against an independent reimplementation here: a
  // continuous-time second-order low-pass (state space, RK4 at a fine step)
  // driven by the same zero-order-held count differences should follow the
  // bilinear filter to within its warping error; and the measured velocity
  // must track the true one to the filter's group delay.
  std::string y = std::string("seed: 3\nduration: 0.5\nrig: ") + rig_path() +
                  "\nnoise: " + rig_path().substr(0, rig_path().size() - strlen(RIG)) + "tests/scenarios/noise/realistic.yaml"
                  "\ncontroller: {kp: 300, kd: 30, feedforward: gravity}\n"
                  "trajectory: [{t: 0, q: " + HOLD_Q + "}, {t: 0.5, q: [0.4, -0.2, 0.3, -1.6, 0.5, 1.9, 0.2]}]\n";
  Scenario sc = Scenario::load(write_tmp("noisy.yaml", y));
  ck_assert_msg(sc.vel_from_encoder && sc.vel_filter.type == VelocityFilter::Butterworth2, "profile not applied");
  Simulator s(sc);
  const double fc = sc.vel_filter.cutoff_hz, wc = 2 * M_PI * fc, dt = 1.0 / sc.rate_hz;
  const double res = 2 * M_PI / (sc.vel_counts_per_rev * sc.vel_gear_ratio);
  // Continuous Butterworth: x'' + sqrt2 wc x' + wc^2 x = wc^2 u.
  double x = 0, xd = 0, prev_c = 0, worst = 0, scale = 0;
  Tick t;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    double c = std::round(t.q[2] / res) * res;
    if (k == 0) {
      prev_c = c;
      x = t.qd_meas[2];
      continue;
    }
    double u = (c - prev_c) / dt;
    prev_c = c;
    const int sub = 64;
    double h = dt / sub;
    auto f = [&](double a, double b) { return std::make_pair(b, wc * wc * (u - a) - M_SQRT2 * wc * b); };
    for (int i = 0; i < sub; i++) {
      auto k1 = f(x, xd), k2 = f(x + h / 2 * k1.first, xd + h / 2 * k1.second);
      auto k3 = f(x + h / 2 * k2.first, xd + h / 2 * k2.second), k4 = f(x + h * k3.first, xd + h * k3.second);
      x += h / 6 * (k1.first + 2 * k2.first + 2 * k3.first + k4.first);
      xd += h / 6 * (k1.second + 2 * k2.second + 2 * k3.second + k4.second);
    }
    if (k > 400) {  // past the start
      worst = std::max(worst, std::fabs(t.qd_meas[2] - x));
      scale = std::max(scale, std::fabs(t.qd[2]));
    }
  }
  printf("joint module velocity (butterworth2 %.0f Hz): bilinear vs continuous filter max %.2e rad/s (|qd| up to "
         "%.2f)\n", fc, worst, scale);
  ck_assert_msg(scale > 0.3, "test is vacuous: the joint hardly moves");
  ck_assert_msg(worst < 2e-3 * scale, "the module's filter differs from a Butterworth low-pass by %g rad/s", worst);
}
END_TEST

// ---- configuration errors --------------------------------------------------

static std::string load_error(const std::string& text) {
  try {
    Scenario::load(write_tmp("bad.yaml", text));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

START_TEST(scenario_errors) {
  std::string base = std::string("seed: 1\nduration: 0.1\nrig: ") + rig_path() + "\n";
  std::string traj = std::string("trajectory: [{t: 0, q: ") + HOLD_Q + "}]\n";
  std::string e = load_error(base + traj + "colour: red\n");
  ck_assert_msg(e.find("bad.yaml:5:") != std::string::npos && e.find("'colour'") != std::string::npos, "%s", e.c_str());
  e = load_error(base + traj + "forces: [{link: panda_link9, point: [0,0,0], force: [1,0,0], profile: {type: step}}]\n");
  ck_assert_msg(e.find("bad.yaml:5:") != std::string::npos && e.find("panda_link9") != std::string::npos, "%s", e.c_str());
  e = load_error(base + "trajectory: [{t: 0, q: [1, 2]}]\n");
  ck_assert_msg(e.find("bad.yaml:4:") != std::string::npos && e.find("list of 7 numbers") != std::string::npos, "%s", e.c_str());
  e = load_error(base + traj + "torques: [{joint: panda_joint5, amplitude: 1, profile: {type: wobble}}]\n");
  ck_assert_msg(e.find("bad.yaml:5:") != std::string::npos && e.find("wobble") != std::string::npos, "%s", e.c_str());
  e = load_error("seed: 1\nduration: 0.1\nrig: /nonexistent/rig.yaml\n" + traj);
  ck_assert_msg(e.find("/nonexistent/rig.yaml") != std::string::npos, "%s", e.c_str());
  e = load_error(base + traj + "joints: {rate_hz: 3000}\n");
  ck_assert_msg(e.find("divides") != std::string::npos, "%s", e.c_str());
}
END_TEST

// The scratch directory lives as long as the suite (an unchecked fixture runs
// in the runner's own process, before and after every forked test).
static void tmp_setup() {
  static char tmpl[] = "/tmp/test_sim.XXXXXX";
  tmpdir = mkdtemp(tmpl);
}
static void tmp_teardown() {
  std::string cmd = "rm -rf " + tmpdir;
  if (system(cmd.c_str())) {}
}

extern "C" Suite* suite_sim(void) {
  Suite* s = suite_create("sim");
  TCase* tc = tcase_create("sim");
  tcase_add_unchecked_fixture(tc, tmp_setup, tmp_teardown);
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, energy_conserved);
  tcase_add_test(tc, static_arm_weights);
  tcase_add_test(tc, pendulum_analytic);
  tcase_add_test(tc, ft_newton_finite_difference);
  tcase_add_test(tc, tau_ext_jacobian_transpose);
  tcase_add_test(tc, scenarios_deterministic);
  tcase_add_test(tc, scenario_errors);
  tcase_add_test(tc, can_log_cantools);
  tcase_add_test(tc, can_log_torque_sensor);
  tcase_add_test(tc, sensor_models);
  tcase_add_test(tc, scenario_contacts_on_surfaces);
  tcase_add_test(tc, replayer_dry_run_and_errors);
  tcase_add_test(tc, core_model_agrees);
  tcase_add_test(tc, observer_held_actuation);
  tcase_add_test(tc, one_axis_tool_push);
  tcase_add_test(tc, noise_profile_joint_module);
  suite_add_tcase(s, tc);
  return s;
}
