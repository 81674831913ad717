// Payload identification against the simulator's ground truth:
// parts of 0.5-3 kg with their centres of mass off the TCP, weighed the way
// a cell controller does it with contactd (docs/supervisor.md): a tare of
// the tool sensor at rest before the grasp, then identify_payload at rest at
// one pose, then at two more orientations (identify_payload [1]). Readings
// are the simulated sensors' (noise, model errors of the scenario), averaged
// over the daemon's windows (commands.tare_ms, commands.identify_ms of the
// rig), and weighed by the same core function the daemon calls
// (cd_payload_identify); the bias of the tare is computed as the daemon's
// publisher computes it (mean reading minus the model's expected one).
//
//   paper_identify SCENARIO RIG.yaml [OUT.json] [--check]
//
// SCENARIO supplies the rig, controller, noise and model errors (its
// trajectory, grasps and forces are replaced). Prints one line per part and
// writes OUT.json; with --check, exits 1 unless every part meets the goals
// (mass within 1 %, centre of mass within 5 mm from three poses).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/contactd_core.h"
#include "tests/sim/sim.hpp"

// Stack arrays of the tests (their rigs have fewer joints; the core has no bound).
static constexpr int kMaxJoints = 64, kMaxCoords = kMaxJoints + 6 * CD_MAX_SENSORS;

using namespace sim;

namespace {

struct Part {
  double mass;
  Vec3 com;   // TCP frame
};

struct Result {
  Part part;
  double err_mass1, err_across1;     // one pose: relative mass error, COM error across gravity (m)
  double err_mass3, err_com3;        // three poses
  double spread, force_rms, moment_rms;
  int observable;
};

const VecX pose(double a, double b, double c, double d, double e, double f, double g) {
  VecX q(7);
  q << a, b, c, d, e, f, g;
  return q;
}

// Mean device reading of the tool sensor and mean measured q over ticks [k0, k1).
struct Window {
  long k0, k1;
  Vec6 w = Vec6::Zero();
  VecX q = VecX::Zero(7);
  long n = 0;
  Window(long a, long b) : k0(a), k1(b) {}
};

Result run(const Scenario& base, const cd_model* m, const Part& part, uint64_t seed, double tare_s, double id_s) {
  Scenario sc = base;
  sc.seed = seed;
  sc.forces.clear();
  sc.torques.clear();
  const VecX A = pose(0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.8);       // tool down
  const VecX B = pose(0.4, -0.1, 0.3, -1.9, 1.2, 1.5, 0.2);       // tool tilted sideways
  const VecX C = pose(-0.3, 0.0, -0.2, -1.6, -1.0, 2.5, -0.6);    // tilted the other way
  sc.wp_t = {0.0, 0.9, 1.8, 2.6, 3.5, 4.3};
  sc.wp_q = {A, A, B, B, C, C};
  sc.q0 = A;
  sc.qd0 = VecX::Zero(7);
  sc.duration = 4.3;
  Grasp g;
  g.name = "part";
  g.link = "panda_hand_tcp";
  g.body = base.rig.build().body_index(g.link);
  g.mass = part.mass;
  g.com = part.com;
  // A block of uniform density 2700 kg/m^3, cube-shaped.
  double a = std::cbrt(part.mass / 2700.0);
  g.Ic = Mat3::Identity() * part.mass * a * a / 6;
  g.attach = 0.5;
  sc.grasps = {g};
  Simulator s(sc);
  const double rate = sc.rate_hz;
  auto ticks = [&](double t) { return (long)std::lround(t * rate); };
  std::vector<Window> win = {{ticks(0.30), ticks(0.30 + tare_s)},        // tare, no part, pose A
                             {ticks(0.60), ticks(0.60 + id_s)},          // A with the part
                             {ticks(2.10), ticks(2.10 + id_s)},          // B
                             {ticks(3.80), ticks(3.80 + id_s)}};         // C
  Tick t;
  const int ee = 2;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    for (auto& w : win)
      if (k >= w.k0 && k < w.k1) {
        w.w += t.ft_reading[ee];
        w.q += t.q_meas;
        w.n++;
      }
  }
  for (auto& w : win) {
    w.w /= (double)w.n;
    w.q /= (double)w.n;
  }
  // The tare's bias: the mean reading minus what the model (no payload)
  // expects there, in the device frame (daemon/publish.c).
  cd_ws* ws = cd_ws_new(m);
  double qa[kMaxJoints] = {}, zero[kMaxJoints] = {}, nb[kMaxCoords];
  for (int j = 0; j < 7; j++) qa[j] = win[0].q[j];
  cd_nbar(m, ws, qa, zero, nb);
  const RigSensor& RS = base.rig.sensors[ee];
  int c0 = cd_model_sensor_coord(m, ee);
  Vec3 ef(nb[c0], nb[c0 + 1], nb[c0 + 2]), em(nb[c0 + 3], nb[c0 + 4], nb[c0 + 5]);
  double sg = RS.tool_on_sensor ? -1 : 1;
  Vec6 expect;
  expect << sg * (RS.R_dev.transpose() * ef), sg * (RS.R_dev.transpose() * em);
  Vec6 bias = win[0].w - expect;
  cd_payload_pose poses[3];
  double pose_q[3][7];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 7; j++) pose_q[i][j] = win[1 + i].q[j];
    poses[i].q = pose_q[i];
    for (int k = 0; k < 6; k++) poses[i].wrench[k] = win[1 + i].w[k] - bias[k];
  }
  int link = cd_model_link_index(m, "panda_hand_tcp");
  Result r;
  r.part = part;
  cd_payload p1, p3;
  cd_payload_fit f1, f3;
  char why[256];
  if (cd_payload_identify(m, ws, link, poses, 1, &p1, &f1, why, sizeof why) ||
      cd_payload_identify(m, ws, link, poses, 3, &p3, &f3, why, sizeof why))
    throw Error(std::string("identify: ") + why);
  // Gravity in the TCP frame at pose A (for the error across it).
  double R[9], p[3], gv[3];
  cd_nbar(m, ws, poses[0].q, zero, nb);
  cd_ws_link_pose(ws, link, R, p);
  cd_model_gravity_vector(m, gv);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> RL(R);
  Vec3 gl = (RL.transpose() * Vec3(gv[0], gv[1], gv[2])).normalized();
  Vec3 c1(p1.com[0], p1.com[1], p1.com[2]), c3(p3.com[0], p3.com[1], p3.com[2]);
  Vec3 d1 = c1 - part.com;
  r.err_mass1 = std::fabs(p1.mass - part.mass) / part.mass;
  r.err_across1 = (d1 - gl * gl.dot(d1)).norm();
  r.err_mass3 = std::fabs(p3.mass - part.mass) / part.mass;
  r.err_com3 = (c3 - part.com).norm();
  r.spread = f3.spread_deg;
  r.force_rms = f3.force_rms;
  r.moment_rms = f3.moment_rms;
  r.observable = f3.com_observable;
  cd_ws_free(ws);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  bool check = false;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--check")) check = true;
    else args.push_back(argv[i]);
  }
  if (args.size() < 2 || args.size() > 3) {
    fprintf(stderr, "usage: paper_identify SCENARIO RIG.yaml [OUT.json] [--check]\n");
    return 2;
  }
  try {
    Scenario base = Scenario::load(args[0]);
    cd_model* m = nullptr;
    char err[1024];
    if (cd_model_load(args[1].c_str(), &m, err, sizeof err)) {
      fprintf(stderr, "paper_identify: %s\n", err);
      return 1;
    }
    // The daemon's windows (commands.tare_ms, commands.identify_ms).
    double tare_s = 0.1, id_s = 0.2;
    YNode root = YNode::load(args[1]);
    if (const YNode* c = root.get("commands")) {
      tare_s = 1e-3 * c->num_or("tare_ms", 1e3 * tare_s);
      id_s = 1e-3 * c->num_or("identify_ms", 1e3 * id_s);
    }
    std::vector<Part> parts = {{0.5, Vec3(0.01, -0.005, 0.02)},  {1.0, Vec3(-0.015, 0.01, 0.04)},
                               {2.0, Vec3(0.0, 0.0, 0.025)},      {2.0, Vec3(0.03, -0.02, 0.06)},
                               {3.0, Vec3(0.02, 0.015, 0.05)},    {3.0, Vec3(-0.04, 0.0, 0.08)}};
    std::vector<Result> res;
    bool ok = true;
    double worst_m = 0, worst_c = 0;
    printf("payload identification against the simulator (%s, windows %.0f/%.0f ms):\n", base.name.c_str(),
           1e3 * tare_s, 1e3 * id_s);
    printf("  %-6s %-24s | one pose: mass %%, com across g mm | three poses: mass %%, com mm (spread deg, fit N, N m)\n",
           "kg", "com (TCP, mm)");
    uint64_t seed = base.seed;
    for (const Part& p : parts) {
      Result r = run(base, m, p, seed++, tare_s, id_s);
      res.push_back(r);
      printf("  %-6.2f [%5.1f %5.1f %5.1f]        | %6.3f %6.2f                     | %6.3f %6.2f (%3.0f, %.3f, %.4f)%s\n",
             p.mass, 1e3 * p.com[0], 1e3 * p.com[1], 1e3 * p.com[2], 100 * r.err_mass1, 1e3 * r.err_across1,
             100 * r.err_mass3, 1e3 * r.err_com3, r.spread, r.force_rms, r.moment_rms,
             r.observable ? "" : " (com not observable)");
      ok &= r.err_mass3 <= 0.01 && r.err_com3 <= 0.005 && r.err_mass1 <= 0.01;
      worst_m = std::max(worst_m, std::max(r.err_mass1, r.err_mass3));
      worst_c = std::max(worst_c, r.err_com3);
    }
    printf("  worst: mass %.3f %% (goal 1 %%), centre of mass %.2f mm from three poses (goal 5 mm)\n", 100 * worst_m,
           1e3 * worst_c);
    if (args.size() == 3) {
      FILE* f = fopen(args[2].c_str(), "w");
      if (!f) throw Error("cannot write " + args[2]);
      fprintf(f, "{\"scenario\":\"%s\",\"tare_s\":%g,\"identify_s\":%g,\"parts\":[", base.name.c_str(), tare_s, id_s);
      for (size_t i = 0; i < res.size(); i++) {
        const Result& r = res[i];
        fprintf(f, "%s{\"mass\":%g,\"com\":[%g,%g,%g],\"err_mass_1pose\":%.6g,\"err_com_across_1pose_m\":%.6g,"
                   "\"err_mass_3poses\":%.6g,\"err_com_3poses_m\":%.6g,\"spread_deg\":%.3g,\"force_rms\":%.4g,"
                   "\"moment_rms\":%.4g}",
                i ? "," : "", r.part.mass, r.part.com[0], r.part.com[1], r.part.com[2], r.err_mass1, r.err_across1,
                r.err_mass3, r.err_com3, r.spread, r.force_rms, r.moment_rms);
      }
      fprintf(f, "],\"worst_mass_rel\":%.6g,\"worst_com_m\":%.6g}\n", worst_m, worst_c);
      fclose(f);
    }
    cd_model_free(m);
    if (check && !ok) {
      fprintf(stderr, "paper_identify: a part misses the goals (mass 1 %%, com 5 mm)\n");
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    fprintf(stderr, "paper_identify: %s\n", e.what());
    return 1;
  }
}
