// Detection figures of `make paper`, in process (the simulator with its
// noise profile and model errors, through contactd's core step):
//
//   paper_detect steps RIG.yaml SITES.yaml OUT.json
//     Force steps of every size on every site of SITES.yaml (one at a time,
//     during the motion of the file's base scenario): the ticks from the
//     first tick the force acts to the detection event on the site's
//     segment; detections on other segments meanwhile; and the latency of
//     the joint residuals (the same detector on max_j |r_detect,j| /
//     contact.joints_j, the base segment's detector settings).
//
//   paper_detect --daemon decouple RIG.yaml SCENARIO.yaml OUT.json
//     The decoupling scenario (no external wrench on any sensor's subtree)
//     through the rig's devices: every sensor residual is an error.
//
//   paper_detect free RIG.yaml SCENARIO.yaml OUT.json [MINUTES]
//     Free motion (no contact): every detection is false. Per segment the
//     margin: the largest detector input over the run, max x with
//     x = max(|f|/force_on, |m|/moment_on) at the detection bandwidth (x > 1
//     is above the level), and the largest CUSUM statistic against cusum_h.
//     MINUTES (default: the scenario's duration) repeats the scenario's
//     trajectory, with fresh noise, for that long.
//
// Both print a table and write OUT.json. With --daemon (before the mode's
// arguments), the simulator's CAN traffic for the rig (tests/sim/can_out.hpp:
// its devices' messages at their rates, what contactd sends, the SYNC) goes
// through contactd's own loop, offline and in process (tests/paper/
// daemon_path.h): its devices decode it, its health machine and time base
// run, and the observer steps at the rig's rate -- the figures of a rig whose
// devices are not the simulator's ticks (rig_cots). Ticks are still counted
// in the simulator's (125 us); a detection is at the loop tick's time.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/contactd_core.h"
#include "core/detect.hpp"
#include "core/step_io.hpp"
#include "core/dynamics.hpp"
#include "tests/paper/daemon_path.h"
#include "tests/sim/can_out.hpp"
#include "tests/sim/sim.hpp"

using namespace sim;

namespace {

cd_model* load_model(const std::string& rig) {
  cd_model* m = nullptr;
  char err[512];
  if (cd_model_load(rig.c_str(), &m, err, sizeof err)) throw Error(err);
  return m;
}

void to_input(const Tick& t, int n, int ns, double rate, cd_input& in) {
  memset(in.wrench, 0, sizeof in.wrench);
  for (int j = 0; j < n; j++) {
    in.q[j] = t.q_meas[j];
    in.qd[j] = t.qd_meas[j];
    in.tau[j] = t.tau_meas[j];
  }
  for (int s = 0; s < ns; s++)
    for (int i = 0; i < 6; i++) in.wrench[s][i] = t.ft_reading[s][i];
  in.dt = 1.0 / rate;
}

void check_rig(const cd_model* m, const Simulator& s) {
  if (cd_model_joint_count(m) != s.nominal().ndof() || cd_model_sensor_count(m) != (int)s.nominal().sensors().size())
    throw Error("core and simulator disagree on the rig");
  for (int g = 0; g < cd_model_sensor_count(m); g++)
    if (s.nominal().sensors()[g].name != cd_model_segment_name(m, g))
      throw Error(std::string("sensor order differs: ") + cd_model_segment_name(m, g));
}

// The joint residuals' detector: the base (first) segment's settings, x from
// the joint levels.
struct JointDetector {
  cd_segment_contact_cfg cfg;
  cd::det::SegmentState st;
  JointDetector(const cd_model* m) {
    cfg = m->contact.seg[0];
    cfg.force_on = 1;
    cfg.force_off = 0.6;
    cfg.moment_on = 1e30;
    cfg.moment_off = 1e30;
    cd::det::reset(&st);
  }
  double x(const cd_model* m, const cd_output& o) const {
    double v = 0;
    for (int j = 0; j < cd_model_joint_count(m); j++)
      v = std::max(v, std::fabs(o.r_joint_detect[j]) / m->contact.joint_threshold[j]);
    return v;
  }
  bool step(const cd_model* m, const cd_output& o, uint64_t tick) {
    cd_contact_event ev;
    return cd::det::update(cfg, &st, -1, x(m, o), 0, tick, &ev) && st.active;
  }
};

// The loop of contactd on the simulator's traffic: after each simulator
// tick, the loop ticks that are due (every frame up to their time is in)
// run, and fn(output, workspace, the simulator tick of the loop tick's time)
// sees each stepped one.
struct DaemonRun {
  cdp* P = nullptr;
  std::unique_ptr<CanOut> co;
  std::vector<cd_frame> pend;
  double sim_rate = 8000, period_ns = 0;
  int64_t first = 0;
  long L = 0;
  DaemonRun(const std::string& rig, const Simulator& s) {
    char err[1024];
    if (cdp_open(&P, rig.c_str(), err, sizeof err)) throw Error(err);
    sim_rate = s.scenario().rate_hz;
    co.reset(new CanOut(s.scenario().rig, s.nominal(), sim_rate));
    period_ns = 1e9 / cdp_rate_hz(P);
    first = co->t0_ns + 1000;   // the traffic's first frame (a boot-up, 1 us in)
  }
  ~DaemonRun() { cdp_close(P); }
  template <class F>
  void advance(const Tick& tk, F fn) {
    std::vector<cd_frame> fr;
    std::vector<std::string> ifs;
    co->frames(tk, fr, ifs);
    pend.insert(pend.end(), fr.begin(), fr.end());
    std::stable_sort(pend.begin(), pend.end(), [](const cd_frame& a, const cd_frame& b) { return a.t_ns < b.t_ns; });
    const int64_t now = co->t0_ns + (int64_t)std::llround(tk.t * 1e9);
    for (;;) {
      int64_t t = first + (int64_t)std::llround((double)L * period_ns);
      if (t >= now) break;
      size_t taken = 0;
      int st = 0;
      const cd_output* o = cdp_tick(P, pend.data(), pend.size(), t, &taken, &st);
      pend.erase(pend.begin(), pend.begin() + (long)taken);
      L++;
      if (o) fn(*o, cdp_ws(P), std::lround((double)(t - co->t0_ns) * 1e-9 * sim_rate));
    }
  }
};

bool g_daemon = false;

std::string jlist(const std::vector<long>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); i++) s += (i ? "," : "") + std::to_string(v[i]);
  return s + "]";
}

int steps(const std::string& rig, const std::string& sites_file, const std::string& out) {
  YNode root = YNode::load(sites_file);
  root.only({"description", "motion", "sizes", "hold_s", "gap_s", "start_s", "sites"});
  std::string motion = root.at("motion").str();
  if (motion[0] != '/') motion = sites_file.substr(0, sites_file.rfind('/') + 1) + motion;
  Scenario sc = Scenario::load(motion, rig);
  std::vector<double> sizes = root.at("sizes").nums();
  const double hold = root.num_or("hold_s", 0.15), gap = root.num_or("gap_s", 0.35), start = root.num_or("start_s", 0.5);
  struct Site {
    std::string name, segment, link;
    int seg = -1;
  };
  std::vector<Site> sites;
  sc.forces.clear();
  double t = start;
  cd_model* m = load_model(rig);
  for (auto& e : root.at("sites").items) {
    e.only({"name", "segment", "link", "point", "direction"});
    Site st{e.at("name").str(), e.at("segment").str(), e.at("link").str()};
    for (int g = 0; g < cd_model_segment_count(m); g++)
      if (st.segment == cd_model_segment_name(m, g)) st.seg = g;
    if (st.seg < 0) e.at("segment").reject("a segment of " + rig);
    auto p = e.at("point").nums(3), d = e.at("direction").nums(3);
    Vec3 dir(d[0], d[1], d[2]);
    dir.normalize();
    for (double F : sizes) {
      PointForce pf;
      pf.name = st.name + "_" + std::to_string((int)F);
      pf.link = st.link;
      pf.point = Vec3(p[0], p[1], p[2]);
      pf.force = F * dir;
      pf.in_link = true;
      pf.profile.type = Profile::Step;
      pf.profile.t0 = t;
      pf.profile.t1 = t + hold;
      sc.forces.push_back(pf);
      t += hold + gap;
    }
    sites.push_back(st);
  }
  sc.duration = t;
  {
    Model mm = sc.rig.build();
    for (auto& f : sc.forces) {
      f.body = mm.body_index(f.link);
      if (f.body < 0) throw Error(sites_file + ": link '" + f.link + "' is not in " + rig);
    }
  }
  Simulator s(sc);
  check_rig(m, s);
  cd_ws* ws = cd_ws_new(m);
  const int n = cd_model_joint_count(m), ns = cd_model_sensor_count(m);
  const double rate = sc.rate_hz;
  // Per force: onset tick, detection tick on its segment, joint detection,
  // other segments detected during the step.
  size_t nf = sc.forces.size();
  std::vector<long> k0(nf), kdet(nf, -1), kjoint(nf, -1);
  std::vector<std::vector<int>> others(nf);
  std::vector<double> cross(nf, 0);  // largest detector input on the other segments during the step
  for (size_t i = 0; i < nf; i++) k0[i] = (long)std::ceil(sc.forces[i].profile.t0 * rate - 1e-9);
  JointDetector jd(m);
  Tick tk;
  cd::StepOutput o0(n);
  cd::StepInput in(n);
  long N = s.ticks(), false_other = 0;
  std::unique_ptr<DaemonRun> dr;
  if (g_daemon) dr.reset(new DaemonRun(rig, s));
  auto on_output = [&](const cd_output& o, long k) {
    // The force whose window [k0, k0 + hold + gap) holds k.
    int cur = -1;
    for (size_t i = 0; i < nf; i++)
      if (k >= k0[i] && k < k0[i] + (long)((hold + gap) * rate)) cur = (int)i;
    bool jdet = jd.step(m, o, (uint64_t)k);
    if (cur >= 0) {
      int site = (int)(cur / sizes.size());
      for (int g = 0; g < ns; g++)
        if (g != sites[site].seg) cross[cur] = std::max(cross[cur], o.contacts.contact[g].detect_level);
    }
    if (cur >= 0 && jdet && kjoint[cur] < 0 && k < k0[cur] + (long)(hold * rate)) kjoint[cur] = k - k0[cur];
    for (int e = 0; e < o.contacts.nevents; e++) {
      const cd_contact_event& E = o.contacts.event[e];
      if (E.kind != CD_CONTACT_EVENT_DETECT) continue;
      int site = cur >= 0 ? (int)(cur / sizes.size()) : -1;
      if (cur >= 0 && E.segment == sites[site].seg && kdet[cur] < 0 && k < k0[cur] + (long)(hold * rate))
        kdet[cur] = k - k0[cur];
      else if (cur >= 0)
        others[cur].push_back(E.segment);
      else
        false_other++;
    }
  };
  for (long k = 0; k < N; k++) {
    s.step(tk);
    if (dr) {
      dr->advance(tk, [&](const cd_output& o, cd_ws*, long kk) { on_output(o, kk); });
      continue;
    }
    to_input(tk, n, ns, rate, in);
    if (cd_step(m, ws, &in, &o0)) throw Error("cd_step failed");
    on_output(o0, k);
  }
  FILE* f = fopen(out.c_str(), "w");
  if (!f) throw Error("cannot write " + out);
  printf("detection latency, %s (%s, noise %s): ticks (125 us) from the first tick of a force step to the\n"
         "detection event on its segment; joints: the same detector on the joint residuals\n",
         rig.c_str(), sc.name.c_str(), sc.noise_profile.empty() ? "scenario's" : sc.noise_profile.c_str());
  printf("  %-12s %-8s %-12s", "site", "segment", "link");
  for (double F : sizes) printf(" %6.0fN", F);
  printf("   joints:");
  for (double F : sizes) printf(" %5.0fN", F);
  printf("  other segments (largest x on them)\n");
  fprintf(f, "{\"rig\":\"%s\",\"scenario\":\"%s\",\"rate_hz\":%g,\"through_daemon\":%s,\"sizes\":[", rig.c_str(),
          sc.file.c_str(), rate, dr ? "true" : "false");
  for (size_t i = 0; i < sizes.size(); i++) fprintf(f, "%s%g", i ? "," : "", sizes[i]);
  fprintf(f, "],\"sites\":[");
  for (size_t si = 0; si < sites.size(); si++) {
    printf("  %-12s %-8s %-12s", sites[si].name.c_str(), sites[si].segment.c_str(), sites[si].link.c_str());
    std::vector<long> lat, jl;
    std::string oth;
    for (size_t z = 0; z < sizes.size(); z++) {
      size_t i = si * sizes.size() + z;
      lat.push_back(kdet[i]);
      jl.push_back(kjoint[i]);
      if (kdet[i] >= 0)
        printf(" %7ld", kdet[i]);
      else
        printf(" %7s", "miss");
      for (int g : others[i]) oth += std::string(oth.empty() ? "" : ",") + cd_model_segment_name(m, g) + "@" +
                                    std::to_string((int)sizes[z]) + "N";
    }
    printf("        ");
    for (long v : jl) {
      if (v >= 0)
        printf(" %6ld", v);
      else
        printf(" %6s", "-");
    }
    double cx = 0;
    for (size_t z = 0; z < sizes.size(); z++) cx = std::max(cx, cross[si * sizes.size() + z]);
    printf("  %s (%.2f)\n", oth.empty() ? "none" : oth.c_str(), cx);
    std::string cl = "[";
    for (size_t z = 0; z < sizes.size(); z++) {
      char b[32];
      snprintf(b, sizeof b, "%s%.4g", z ? "," : "", cross[si * sizes.size() + z]);
      cl += b;
    }
    cl += "]";
    fprintf(f, "%s{\"name\":\"%s\",\"segment\":\"%s\",\"link\":\"%s\",\"latency_ticks\":%s,\"joint_latency_ticks\":%s,"
               "\"other_segments\":\"%s\",\"other_max_level\":%s}",
            si ? "," : "", sites[si].name.c_str(), sites[si].segment.c_str(), sites[si].link.c_str(),
            jlist(lat).c_str(), jlist(jl).c_str(), oth.c_str(), cl.c_str());
  }
  fprintf(f, "],\"detections_outside_steps\":%ld}\n", false_other);
  fclose(f);
  printf("  (miss: not detected while the force was on; -: joint residuals below their levels; detections outside\n"
         "   any step: %ld)\n", false_other);
  cd_ws_free(ws);
  cd_model_free(m);
  return 0;
}

int free_motion(const std::string& rig, const std::string& scen, const std::string& out, double minutes) {
  Scenario sc = Scenario::load(scen, rig);
  if (!sc.forces.empty() || !sc.torques.empty()) throw Error(scen + ": free motion must have no forces or torques");
  if (minutes > 0) {
    // The trajectory repeated until the duration is reached.
    double T = sc.wp_t.back(), total = minutes * 60;
    std::vector<double> t0 = sc.wp_t;
    std::vector<VecX> q0 = sc.wp_q;
    for (int rep = 1; sc.wp_t.back() < total; rep++)
      for (size_t i = 1; i < t0.size(); i++) {
        sc.wp_t.push_back(t0[i] + rep * T);
        sc.wp_q.push_back(q0[i]);
      }
    sc.duration = total;
  }
  Simulator s(sc);
  cd_model* m = load_model(rig);
  check_rig(m, s);
  cd_ws* ws = cd_ws_new(m);
  const int n = cd_model_joint_count(m), ns = cd_model_sensor_count(m);
  std::vector<double> xmax(ns, 0), gmax(ns, 0), fmax(ns, 0), mmax(ns, 0);
  std::vector<long> dets(ns, 0);
  std::vector<double> jmax(n, 0);
  double jx = 0;
  Tick t;
  cd::StepOutput o0(n);
  cd::StepInput in(n);
  long N = s.ticks();
  const long settle = (long)(0.5 * sc.rate_hz);  // the observer's start (p̄(0) is the first sample)
  std::unique_ptr<DaemonRun> dr;
  if (g_daemon) dr.reset(new DaemonRun(rig, s));
  auto on_output = [&](const cd_output& o, const cd_ws* w, long k) {
    for (int e = 0; e < o.contacts.nevents; e++)
      if (o.contacts.event[e].kind == CD_CONTACT_EVENT_DETECT) dets[o.contacts.event[e].segment]++;
    if (k < settle) return;
    for (int g = 0; g < ns; g++) {
      const cd_contact& c = o.contacts.contact[g];
      xmax[g] = std::max(xmax[g], c.detect_level);
      gmax[g] = std::max(gmax[g], w->contact.seg[g].g);
      fmax[g] = std::max(fmax[g], c.force_norm);
      mmax[g] = std::max(mmax[g], c.moment_sensor_norm);
    }
    for (int j = 0; j < n; j++) {
      jmax[j] = std::max(jmax[j], std::fabs(o.r_joint[j]));
      jx = std::max(jx, std::fabs(o.r_joint_detect[j]) / m->contact.joint_threshold[j]);
    }
  };
  for (long k = 0; k < N; k++) {
    s.step(t);
    if (dr) {
      dr->advance(t, [&](const cd_output& o, cd_ws* w, long kk) { on_output(o, w, kk); });
      continue;
    }
    to_input(t, n, ns, sc.rate_hz, in);
    if (cd_step(m, ws, &in, &o0)) throw Error("cd_step failed");
    on_output(o0, ws, k);
  }
  long total = 0;
  for (long d : dets) total += d;
  printf("free motion, %s (%s, %.1f min, noise %s): %ld false detections\n", rig.c_str(), sc.name.c_str(),
         sc.duration / 60, sc.noise_profile.empty() ? "scenario's" : sc.noise_profile.c_str(), total);
  printf("  %-8s %10s %10s %12s %12s %12s  (detection bandwidth x = max(|f|/force_on, |m|/moment_on); CUSUM g vs h;\n"
         "  %-8s %10s %10s %12s %12s %12s   identification |f|, |m| maxima)\n",
         "segment", "false", "max x", "max g / h", "max |f| N", "max |m| Nm", "", "", "", "", "", "");
  FILE* f = fopen(out.c_str(), "w");
  if (!f) throw Error("cannot write " + out);
  fprintf(f, "{\"rig\":\"%s\",\"scenario\":\"%s\",\"minutes\":%.3f,\"through_daemon\":%s,\"false_detections\":%ld,"
          "\"segments\":{", rig.c_str(), sc.file.c_str(), sc.duration / 60, dr ? "true" : "false", total);
  for (int g = 0; g < ns; g++) {
    const cd_segment_contact_cfg& cfg = m->contact.seg[g];
    double gh = cfg.detector == CD_DETECTOR_CUSUM ? gmax[g] / cfg.cusum_h : NAN;
    printf("  %-8s %10ld %10.3f %12.3f %12.3f %12.3f\n", cd_model_segment_name(m, g), dets[g], xmax[g], gh, fmax[g],
           mmax[g]);
    fprintf(f, "%s\"%s\":{\"false_detections\":%ld,\"max_level\":%.6g,\"max_cusum_over_h\":%.6g,\"max_force\":%.6g,"
               "\"max_moment\":%.6g}",
            g ? "," : "", cd_model_segment_name(m, g), dets[g], xmax[g], std::isfinite(gh) ? gh : -1.0, fmax[g],
            mmax[g]);
  }
  printf("  joints: max |r| (identification)");
  for (int j = 0; j < n; j++) printf(" %.2f", jmax[j]);
  printf(" N m; detection max |r|/level %.3f\n", jx);
  fprintf(f, "},\"joint_max_abs\":[");
  for (int j = 0; j < n; j++) fprintf(f, "%s%.6g", j ? "," : "", jmax[j]);
  fprintf(f, "],\"joint_detect_max_level\":%.6g}\n", jx);
  fclose(f);
  cd_ws_free(ws);
  cd_model_free(m);
  return 0;
}

// The decoupling experiment through a rig's devices: a disturbance torque on
// a joint, no external wrench on any sensor's subtree (the scenario's truth
// says so), so every sensor residual is an error. Written like paper_fig4's
// fig4.json (the extended observer's entry) for summary.py.
int decouple(const std::string& rig, const std::string& scen, const std::string& out) {
  Scenario sc = Scenario::load(scen, rig);
  Simulator s(sc);
  cd_model* m = load_model(rig);
  check_rig(m, s);
  const int ns = cd_model_sensor_count(m);
  int ee = -1, base = -1;
  for (int g = 0; g < ns; g++) {
    if (std::string(cd_model_sensor_name(m, g)) == "ee_ft") ee = g;
    if (std::string(cd_model_sensor_name(m, g)) == "base_ft") base = g;
  }
  if (ee < 0 || base < 0) throw Error(rig + ": the decoupling needs sensors base_ft and ee_ft");
  struct E { double fmax = 0, mmax = 0, f2 = 0, m2 = 0; long n = 0; } e[2];
  double truth_max = 0;
  DaemonRun dr(rig, s);
  const long settle = (long)(0.5 * sc.rate_hz);
  Tick t;
  for (long k = 0; k < s.ticks(); k++) {
    s.step(t);
    for (int g : {ee, base})
      truth_max = std::max(truth_max, std::max(t.ext_sensor[g].head<3>().norm(), t.ext_sensor[g].tail<3>().norm()));
    dr.advance(t, [&](const cd_output& o, cd_ws*, long kk) {
      if (kk < settle) return;
      int i = 0;
      for (int g : {ee, base}) {
        double f = std::sqrt(o.r_sensor[g][0] * o.r_sensor[g][0] + o.r_sensor[g][1] * o.r_sensor[g][1] +
                             o.r_sensor[g][2] * o.r_sensor[g][2]);
        double mm = std::sqrt(o.r_sensor[g][3] * o.r_sensor[g][3] + o.r_sensor[g][4] * o.r_sensor[g][4] +
                              o.r_sensor[g][5] * o.r_sensor[g][5]);
        e[i].fmax = std::max(e[i].fmax, f);
        e[i].mmax = std::max(e[i].mmax, mm);
        e[i].f2 += f * f;
        e[i].m2 += mm * mm;
        e[i].n++;
        i++;
      }
    });
  }
  if (truth_max > 1e-9) throw Error(scen + ": a sensor's subtree carries an external wrench: not the decoupling case");
  auto rms = [](double x, long n) { return n ? std::sqrt(x / n) : 0.0; };
  FILE* f = fopen(out.c_str(), "w");
  if (!f) throw Error("cannot write " + out);
  fprintf(f, "{\"extended\": {\"ee_force_max\": %.6g, \"ee_moment_max\": %.6g, \"base_force_max\": %.6g, "
             "\"base_moment_max\": %.6g, \"ee_force_rms\": %.6g, \"ee_moment_rms\": %.6g, \"base_force_rms\": %.6g, "
             "\"base_moment_rms\": %.6g}, \"through_daemon\": true, \"rate_hz\": %g}\n",
          e[0].fmax, e[0].mmax, e[1].fmax, e[1].mmax, rms(e[0].f2, e[0].n), rms(e[0].m2, e[0].n), rms(e[1].f2, e[1].n),
          rms(e[1].m2, e[1].n), cdp_rate_hz(dr.P));
  fclose(f);
  printf("decoupling through the devices, %s (%s): the true wrench on both sensors' subtrees is zero\n"
         "  end-effector force max %.3g N rms %.3g N, moment max %.3g N m; base force max %.3g N rms %.3g N, "
         "moment max %.3g N m\n",
         rig.c_str(), sc.name.c_str(), e[0].fmax, rms(e[0].f2, e[0].n), e[0].mmax, e[1].fmax, rms(e[1].f2, e[1].n),
         e[1].mmax);
  cd_model_free(m);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc > 1 && std::string(argv[1]) == "--daemon") {
      g_daemon = true;
      argv++;
      argc--;
    }
    std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "steps" && argc == 5) return steps(argv[2], argv[3], argv[4]);
    if (mode == "decouple" && argc == 5 && g_daemon) return decouple(argv[2], argv[3], argv[4]);
    if (mode == "free" && (argc == 5 || argc == 6)) {
      double minutes = 0;
      if (argc == 6) {
        char* end;
        minutes = strtod(argv[5], &end);
        if (*end || !(minutes > 0)) {
          fprintf(stderr, "paper_detect: MINUTES: expected a positive number, got '%s'\n", argv[5]);
          return 2;
        }
      }
      return free_motion(argv[2], argv[3], argv[4], minutes);
    }
    fprintf(stderr, "usage: paper_detect [--daemon] steps RIG.yaml SITES.yaml OUT.json\n"
                    "       paper_detect [--daemon] free RIG.yaml SCENARIO.yaml OUT.json [MINUTES]\n"
                    "       paper_detect --daemon decouple RIG.yaml SCENARIO.yaml OUT.json\n");
    return 2;
  } catch (const std::exception& e) {
    fprintf(stderr, "paper_detect: %s\n", e.what());
    return 1;
  }
}
