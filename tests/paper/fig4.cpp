// The paper's Fig. 4 reproduced: the decoupling scenario (10 Nm sinusoid on
// joint 5 during a trajectory through the minimum-condition-number
// configuration and across a singularity) run through contactd's core twice,
// once as the extended observer and once as the acceleration-based baseline,
// with the simulator's exact measurements. Errors are against the
// simulator's ground truth (the true external wrench behind each sensor).
//
//   paper_fig4 SCENARIO RIG.yaml OUTDIR
// writes OUTDIR/fig4.json (the summary), OUTDIR/fig4_detail.json and
// OUTDIR/fig4_series.csv (for the plots), prints the table.
#include <cmath>
#include "core/step_io.hpp"
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/contactd_core.h"
#include "tests/sim/sim.hpp"

using namespace sim;

struct Err {
  double fmax = 0, mmax = 0, fsq = 0, msq = 0;
  long n = 0;
  void add(const double* est, const Vec6& truth) {
    double f = 0, m = 0;
    for (int i = 0; i < 3; i++) {
      f += (est[i] - truth[i]) * (est[i] - truth[i]);
      m += (est[i + 3] - truth[i + 3]) * (est[i + 3] - truth[i + 3]);
    }
    fmax = std::max(fmax, std::sqrt(f));
    mmax = std::max(mmax, std::sqrt(m));
    fsq += f;
    msq += m;
    n++;
  }
  double frms() const { return std::sqrt(fsq / n); }
  double mrms() const { return std::sqrt(msq / n); }
};

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    fprintf(stderr, "usage: paper_fig4 SCENARIO RIG.yaml OUTDIR [RATE_HZ]\n");
    return 2;
  }
  std::string outdir = argv[3];
  try {
    Scenario sc = Scenario::load(argv[1], argv[2]);  // the scenario on the given rig
    // An optional rate replaces the scenario's (same trajectory and inputs):
    // the extended observer's error must shrink with the step, the baseline's not.
    if (argc == 5) {
      char* end;
      double r = strtod(argv[4], &end);
      if (*end || !(r > 0) || std::fmod(r, 1.0) != 0) {
        fprintf(stderr, "paper_fig4: RATE_HZ: expected a positive integer, got '%s'\n", argv[4]);
        return 2;
      }
      sc.rate_hz = r;
      sc.joint_rate_hz = r;
      for (auto& f : sc.ft) f.rate_hz = r;
    }
    Simulator sim(sc);
    cd_model* m = nullptr;
    char err[512];
    int rc = cd_model_load(argv[2], &m, err, sizeof err);
    if (rc) {
      fprintf(stderr, "paper_fig4: %s\n", err);
      return 1;
    }
    const int n = cd_model_joint_count(m), ns = cd_model_sensor_count(m);
    if (n != sim.nominal().ndof() || ns != (int)sim.nominal().sensors().size()) {
      fprintf(stderr, "paper_fig4: core and simulator disagree on the rig (%d/%d joints, %d/%zu sensors)\n", n,
              sim.nominal().ndof(), ns, sim.nominal().sensors().size());
      return 1;
    }
    int base = -1, ee = -1;
    for (int s = 0; s < ns; s++) {
      std::string nm = cd_model_sensor_name(m, s);
      if (nm != sim.nominal().sensors()[s].name) {
        fprintf(stderr, "paper_fig4: sensor %d is '%s' in core, '%s' in the simulator\n", s, nm.c_str(),
                sim.nominal().sensors()[s].name.c_str());
        return 1;
      }
      if (nm == "base_ft") base = s;
      if (nm == "ee_ft") ee = s;
    }
    if (base < 0 || ee < 0) {
      fprintf(stderr, "paper_fig4: the rig needs sensors base_ft and ee_ft\n");
      return 1;
    }
    cd_ws* ws[2] = {cd_ws_new(m), cd_ws_new(m)};
    const int modes[2] = {CD_MODE_EXTENDED, CD_MODE_BASELINE};
    const char* names[2] = {"extended", "baseline"};
    for (int i = 0; i < 2; i++) cd_ws_set_mode(ws[i], modes[i]);
    Err e_ee[2], e_base[2], e_ui[2];
    double jerr_max = 0;  // extended joint residual vs filtered tau_ext
    // Reference for the joint residuals: tau_ext through the first-order
    // filter r' = K (tau_ext - r) the observer realises, discretised exactly
    // for the step's mean input, which for the smooth disturbance here is the
    // mean of its two end values to second order.
    std::vector<double> rf(n, 0.0);
    VecX prev_tau_ext = VecX::Zero(n);
    const double dt = 1.0 / sc.rate_hz;

    // Jacobian conditioning along the path, for the plots.
    const Model& nom = sim.nominal();
    int tcp = nom.body_index("panda_hand_tcp");
    if (tcp < 0) tcp = nom.sensors()[ee].body;

    std::string csvp = outdir + "/fig4_series.csv";
    FILE* csv = fopen(csvp.c_str(), "w");
    if (!csv) {
      fprintf(stderr, "paper_fig4: cannot write %s\n", csvp.c_str());
      return 1;
    }
    fprintf(csv, "t,tau_ext5,r5_ext,r5_base,cond,smin");
    for (const char* meth : {"truth", "extended", "baseline"})
      for (const char* sn : {"ee", "base"})
        for (const char* c : {"fx", "fy", "fz", "mx", "my", "mz"}) fprintf(csv, ",%s_%s_%s", meth, sn, c);
    for (int j = 0; j < n; j++) fprintf(csv, ",q%d", j + 1);
    fprintf(csv, "\n");

    Tick t;
    cd::StepOutput out[2] = {cd::StepOutput(n), cd::StepOutput(n)};
    long N = sim.ticks();
    int j5 = nom.dof_index("panda_joint5");
    for (long k = 0; k < N; k++) {
      sim.step(t);
      cd::StepInput in(n);
      for (int j = 0; j < n; j++) {
        in.q[j] = t.q_meas[j];
        in.qd[j] = t.qd_meas[j];
        in.tau[j] = t.tau_meas[j];
      }
      for (int s = 0; s < ns; s++)
        for (int i = 0; i < 6; i++) in.wrench[s][i] = t.ft_reading[s][i];
      in.dt = dt;
      for (int i = 0; i < 2; i++) {
        rc = cd_step(m, ws[i], &in, &out[i]);
        if (rc) {
          fprintf(stderr, "paper_fig4: cd_step (%s) at tick %ld: %s\n", names[i], k, cd_strerror(rc));
          return 1;
        }
      }
      if (k > 0) {
        // y_k = a y_{k-1} + (1-a) x̄_k, x̄_k the step's mean input.
        for (int j = 0; j < n; j++) {
          double K = cd_model_gain(m, j), a = std::exp(-K * dt);
          rf[j] = a * rf[j] + (1 - a) * 0.5 * (prev_tau_ext[j] + t.tau_ext[j]);
          jerr_max = std::max(jerr_max, std::fabs(out[0].r_joint[j] - rf[j]));
        }
        for (int i = 0; i < 2; i++) {
          e_ee[i].add(out[i].r_sensor[ee], t.ext_sensor[ee]);
          e_base[i].add(out[i].r_sensor[base], t.ext_sensor[base]);
          for (int s = 0; s < ns; s++)
            if (s != ee && s != base) e_ui[i].add(out[i].r_sensor[s], t.ext_sensor[s]);
        }
      }
      prev_tau_ext = t.tau_ext;
      if (k % 4 == 0) {
        Kin kin;
        nom.kinematics(t.q, t.qd, kin);
        MatX J = MatX::Zero(6, n);
        for (int b = 0; b < nom.nbodies(); b++) {
          const Body& B = nom.body(b);
          if (B.dof < 0 || !nom.is_ancestor(b, tcp)) continue;
          Vec3 z = kin.Rw[b] * B.axis;
          J.col(B.dof) << z.cross(kin.pw[tcp] - kin.pw[b]), z;
        }
        // Singular values of J from the eigenvalues of the fixed-size J J^T.
        Mat6 JJt = J * J.transpose();
        Eigen::SelfAdjointEigenSolver<Mat6> es(JJt);
        Vec6 ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
        fprintf(csv, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g", t.t, t.tau_ext[j5], out[0].r_joint[j5], out[1].r_joint[j5],
                ev[5] / ev[0], ev[0]);
        for (int s : {ee, base})
          for (int c = 0; c < 6; c++) fprintf(csv, ",%.9g", t.ext_sensor[s][c]);
        for (int i = 0; i < 2; i++)
          for (int s : {ee, base})
            for (int c = 0; c < 6; c++) fprintf(csv, ",%.9g", out[i].r_sensor[s][c]);
        for (int j = 0; j < n; j++) fprintf(csv, ",%.6f", t.q[j]);
        fprintf(csv, "\n");
      }
    }
    fclose(csv);

    std::string jp = outdir + "/fig4.json";
    FILE* jf = fopen(jp.c_str(), "w");
    if (!jf) {
      fprintf(stderr, "paper_fig4: cannot write %s\n", jp.c_str());
      return 1;
    }
    fprintf(jf, "{");
    for (int i = 0; i < 2; i++)
      fprintf(jf,
              "%s\"%s\": {\"ee_force_max\": %.6g, \"ee_moment_max\": %.6g, \"base_force_max\": %.6g, "
              "\"base_moment_max\": %.6g, \"ee_force_rms\": %.6g, \"ee_moment_rms\": %.6g, "
              "\"base_force_rms\": %.6g, \"base_moment_rms\": %.6g}",
              i ? ", " : "", names[i], e_ee[i].fmax, e_ee[i].mmax, e_base[i].fmax, e_base[i].mmax, e_ee[i].frms(),
              e_ee[i].mrms(), e_base[i].frms(), e_base[i].mrms());
    fprintf(jf, "}\n");
    fclose(jf);

    std::string dp = outdir + "/fig4_detail.json";
    FILE* df = fopen(dp.c_str(), "w");
    if (df) {
      fprintf(df,
              "{\"scenario\": \"%s\", \"seed\": %llu, \"ticks\": %ld, \"rate_hz\": %g, "
              "\"units\": \"N and N m; norms of the force and moment error vectors in each sensor's frame\", "
              "\"extended_joint_residual_vs_filtered_tau_ext_max\": %.6g, "
              "\"ui_force_max\": {\"extended\": %.6g, \"baseline\": %.6g}, "
              "\"ui_moment_max\": {\"extended\": %.6g, \"baseline\": %.6g}}\n",
              sc.file.c_str(), (unsigned long long)sc.seed, N, sc.rate_hz, jerr_max, e_ui[0].fmax, e_ui[1].fmax,
              e_ui[0].mmax, e_ui[1].mmax);
      fclose(df);
    }
    printf("Fig. 4 (decoupling): errors against ground truth, %s, %ld ticks at %g Hz\n", sc.name.c_str(), N,
           sc.rate_hz);
    printf("  %-10s %14s %14s %14s %14s %14s %14s %14s %14s\n", "method", "ee_force_max", "ee_moment_max",
           "base_force_max", "base_moment_max", "ee_force_rms", "ee_moment_rms", "base_force_rms", "base_moment_rms");
    for (int i = 0; i < 2; i++)
      printf("  %-10s %14.3e %14.3e %14.3e %14.3e %14.3e %14.3e %14.3e %14.3e\n", names[i], e_ee[i].fmax,
             e_ee[i].mmax, e_base[i].fmax, e_base[i].mmax, e_ee[i].frms(), e_ee[i].mrms(), e_base[i].frms(),
             e_base[i].mrms());
    printf("  (N, N m; handle sensor max force error: extended %.3e, baseline %.3e; extended joint residuals vs\n"
           "   first-order filtered tau_ext: max %.3e N m)\n",
           e_ui[0].fmax, e_ui[1].fmax, jerr_max);
    for (auto* w : ws) cd_ws_free(w);
    cd_model_free(m);
  } catch (const std::exception& e) {
    fprintf(stderr, "paper_fig4: %s\n", e.what());
    return 1;
  }
  return 0;
}
