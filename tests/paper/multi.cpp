// Multi-contact localization over time, in process: a scenario (with its
// noise and model errors) run through contactd's core step, which isolates,
// detects and localizes the contacts per segment; written beside the truth.
//
//   paper_multi SCENARIO RIG.yaml OUT.csv
// CSV columns per sampled tick (every 8th): t, then for each segment s:
// s_flags, s_link, s_px, s_py, s_pz (found, base frame), s_tx, s_ty, s_tz
// (true contact point, NaN when the segment has none), s_f (found |f|),
// s_ft (true |f|).
#include <cmath>
#include <cstdio>
#include <string>

#include "core/contactd_core.h"
#include "tests/sim/sim.hpp"

using namespace sim;

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: paper_multi SCENARIO RIG.yaml OUT.csv\n");
    return 2;
  }
  try {
    Scenario sc = Scenario::load(argv[1]);
    Simulator s(sc);
    cd_model* m = nullptr;
    char err[512];
    if (cd_model_load(argv[2], &m, err, sizeof err)) {
      fprintf(stderr, "paper_multi: %s\n", err);
      return 1;
    }
    int ns = cd_model_sensor_count(m), n = cd_model_joint_count(m);
    if (ns != (int)s.nominal().sensors().size() || n != s.nominal().ndof()) {
      fprintf(stderr, "paper_multi: core and simulator disagree on the rig\n");
      return 1;
    }
    cd_ws* ws = cd_ws_new(m);
    FILE* f = fopen(argv[3], "w");
    if (!f) {
      fprintf(stderr, "paper_multi: cannot write %s\n", argv[3]);
      return 1;
    }
    fprintf(f, "t");
    for (int g = 0; g < ns; g++) {
      const char* nm = cd_model_segment_name(m, g);
      fprintf(f, ",%s_flags,%s_link,%s_px,%s_py,%s_pz,%s_tx,%s_ty,%s_tz,%s_f,%s_ft", nm, nm, nm, nm, nm, nm, nm, nm,
              nm, nm);
    }
    fprintf(f, "\n");
    Tick t;
    cd_output o;
    for (long k = 0; k < s.ticks(); k++) {
      s.step(t);
      cd_input in{};
      for (int j = 0; j < n; j++) {
        in.q[j] = t.q_meas[j];
        in.qd[j] = t.qd_meas[j];
        in.tau[j] = t.tau_meas[j];
      }
      for (int i = 0; i < ns; i++)
        for (int c = 0; c < 6; c++) in.wrench[i][c] = t.ft_reading[i][c];
      in.dt = 1.0 / sc.rate_hz;
      int rc = cd_step(m, ws, &in, &o);
      if (rc) {
        fprintf(stderr, "paper_multi: cd_step at tick %ld: %s\n", k, cd_strerror(rc));
        return 1;
      }
      if (k % 8) continue;
      fprintf(f, "%.6f", t.t);
      for (int g = 0; g < ns; g++) {
        const cd_contact& c = o.contacts.contact[g];
        Vec3 tp = Vec3::Constant(NAN);
        for (auto& tc : t.contacts)
          if (tc.segment == g) tp = tc.point_base;  // one true contact per segment in these scenarios
        bool loc = c.flags & CD_CONTACT_LOCALIZED;
        fprintf(f, ",%u,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f", c.flags,
                loc && c.link >= 0 ? cd_model_link_name(m, c.link) : "", loc ? c.point[0] : NAN,
                loc ? c.point[1] : NAN, loc ? c.point[2] : NAN, tp[0], tp[1], tp[2], c.force_norm,
                t.ext_segment_base[g].head<3>().norm());
      }
      fprintf(f, "\n");
    }
    fclose(f);
    cd_ws_free(ws);
    cd_model_free(m);
  } catch (const std::exception& e) {
    fprintf(stderr, "paper_multi: %s\n", e.what());
    return 1;
  }
  return 0;
}
