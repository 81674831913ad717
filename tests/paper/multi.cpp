// Multi-contact localization over time, in process: a scenario (with its
// noise and model errors) run through contactd's core step, which isolates,
// detects and localizes the contacts per segment; written beside the truth.
// A part the scenario's robot holds (grasps:) is in the model while held, as
// a supervisor's set_payload at the grasp would put it.
//
//   paper_multi SCENARIO RIG.yaml OUT.csv [EVENTS.jsonl [CHECK.json]]
// The scenario runs on RIG.yaml (its own rig: key is replaced).
// CSV columns per sampled tick (every 8th): t, then for each segment s:
// s_flags, s_link, s_px, s_py, s_pz (found, base frame), s_tx, s_ty, s_tz
// (true contact point, NaN when the segment has none), s_f (found |f|),
// s_ft (true |f|), s_tlink, s_tname (true link and force name), s_ex, s_ey,
// s_ez (the line's last exit point: where a pulling force would act). EVENTS.jsonl: every detection/release event the core
// reported, {"tick","t","segment","kind":"detect"|"release","force"}, and
// per tick where a segment's true force starts or stops, {"tick","t",
// "segment","truth":"on"|"off"}, plus the first tick its true force reaches
// force_on or its moment about the sensor origin moment_on ("truth":
// "threshold"). CHECK.json: the joint check on every sampled tick where a
// contact is localized on its true link and checked — how often it flags
// that right localization (false flags), and how often it flags the same
// located force and line put on each other link of the segment (hits on
// deliberately wrong links: every other link of the segment's region, i.e.
// of the segment itself without 1-axis sensors; links moved by the same
// joints as the true one cannot be told apart by joint torques and are
// counted apart).
#include <cmath>
#include "core/step_io.hpp"
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "core/contact_check.hpp"
#include "core/contactd_core.h"
#include "core/dynamics.hpp"
#include "tests/sim/sim.hpp"

using namespace sim;

int main(int argc, char** argv) {
  if (argc < 4 || argc > 6) {
    fprintf(stderr, "usage: paper_multi SCENARIO RIG.yaml OUT.csv [EVENTS.jsonl [CHECK.json]]\n");
    return 2;
  }
  try {
    Scenario sc = Scenario::load(argv[1], argv[2]);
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
    FILE* ev = nullptr;
    if (argc >= 5 && !(ev = fopen(argv[4], "w"))) {
      fprintf(stderr, "paper_multi: cannot write %s\n", argv[4]);
      return 1;
    }
    const bool check = argc == 6;
    // Check statistics: right-link samples checked / flagged; per (true link,
    // other link) trials and hits; indistinguishable pairs.
    long chk_samples = 0, chk_false = 0;
    std::map<std::pair<int, int>, std::pair<long, long>> wrong;
    const cd::loc::Model& lm = m->contact_model;
    std::vector<bool> true_on(ns, false), over(ns, false);
    // Detection thresholds as the rig's contact: section sets them (else the
    // core's defaults): the true segment wrench crossing either is the
    // earliest a detector could fire.
    std::vector<double> force_on(ns, 10.0), moment_on(ns, 1e30);
    if (ev) {
      YNode root = YNode::load(argv[2]);
      if (const YNode* c = root.get("contact")) {
        if (const YNode* d = c->get("defaults")) {
          if (const YNode* v = d->get("force_on")) force_on.assign(ns, v->num());
          if (const YNode* v = d->get("moment_on")) moment_on.assign(ns, v->num());
        }
        if (const YNode* sg = c->get("segments"))
          for (int g = 0; g < ns; g++)
            if (const YNode* b = sg->get(cd_model_segment_name(m, g))) {
              if (const YNode* v = b->get("force_on")) force_on[g] = v->num();
              if (const YNode* v = b->get("moment_on")) moment_on[g] = v->num();
            }
      }
    }
    fprintf(f, "t");
    for (int g = 0; g < ns; g++) {
      const char* nm = cd_model_segment_name(m, g);
      fprintf(f, ",%s_flags,%s_link,%s_px,%s_py,%s_pz,%s_tx,%s_ty,%s_tz,%s_f,%s_ft,%s_tlink,%s_tname,%s_ex,%s_ey,%s_ez",
              nm, nm, nm, nm, nm, nm, nm, nm, nm, nm, nm, nm, nm, nm, nm);
    }
    fprintf(f, "\n");
    Tick t;
    cd::StepOutput o(n);
    std::vector<bool> held(sc.grasps.size(), false);
    for (long k = 0; k < s.ticks(); k++) {
      s.step(t);
      // The scenario's parts, put in the model as a supervisor would: at the
      // tick the simulator attaches or lets go of one.
      for (size_t i = 0; i < sc.grasps.size(); i++) {
        if (t.held[i] == held[i]) continue;
        held[i] = t.held[i];
        const Grasp& g = sc.grasps[i];
        cd_payload p{};
        p.link = cd_model_link_index(m, g.link.c_str());
        p.mass = g.mass;
        for (int a = 0; a < 3; a++) p.com[a] = g.com[a];
        const int ix[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
        for (int a = 0; a < 6; a++) p.inertia[a] = g.Ic(ix[a][0], ix[a][1]);
        cd_payload_prepared pp;
        if (cd_payload_prepare(m, held[i] ? &p : nullptr, &pp, err, sizeof err) || cd_ws_apply_payload(ws, &pp)) {
          fprintf(stderr, "paper_multi: part '%s': %s\n", g.name.c_str(), err);
          return 1;
        }
      }
      cd::StepInput in(n);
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
      if (ev) {
        for (int e = 0; e < o.contacts.nevents; e++) {
          const cd_contact_event& E = o.contacts.event[e];
          fprintf(ev, "{\"tick\":%ld,\"t\":%.6f,\"segment\":\"%s\",\"kind\":\"%s\",\"force\":%.4f}\n", k, t.t,
                  cd_model_segment_name(m, E.segment), E.kind == CD_CONTACT_EVENT_DETECT ? "detect" : "release",
                  E.force_norm);
        }
        Kin kin;
        s.plant().kinematics(t.q, t.qd, kin);
        for (int g = 0; g < ns; g++) {
          double ftrue = t.ext_segment_base[g].head<3>().norm();
          const Vec3& ps = kin.pw[s.plant().sensors()[g].body];
          Vec3 fb = t.ext_segment_base[g].head<3>();
          double mtrue = (t.ext_segment_base[g].tail<3>() - ps.cross(fb)).norm();
          bool cross = ftrue >= force_on[g] || mtrue >= moment_on[g];
          bool on = false;
          for (auto& tc : t.contacts) on |= tc.segment == g;
          if (on != true_on[g])
            fprintf(ev, "{\"tick\":%ld,\"t\":%.6f,\"segment\":\"%s\",\"truth\":\"%s\"}\n", k, t.t,
                    cd_model_segment_name(m, g), on ? "on" : "off");
          if (on && !over[g] && cross)
            fprintf(ev,
                    "{\"tick\":%ld,\"t\":%.6f,\"segment\":\"%s\",\"truth\":\"threshold\",\"force\":%.4f,"
                    "\"moment\":%.4f}\n",
                    k, t.t, cd_model_segment_name(m, g), ftrue, mtrue);
          over[g] = on && (over[g] || cross);
          true_on[g] = on;
        }
      }
      if (k % 8) continue;
      if (check) {
        const cd::loc::PoseSource nodes{reinterpret_cast<const unsigned char*>(&ws->ns[0].X0), sizeof(cd::NodeState)};
        for (int g = 0; g < ns; g++) {
          const cd_contact& c = o.contacts.contact[g];
          if (!(c.flags & CD_CONTACT_JOINT_CHECKED) || !(c.flags & CD_CONTACT_LOCALIZED) || c.link < 0) continue;
          std::string tlink;
          for (auto& tc : t.contacts)
            if (tc.segment == g) tlink = sc.forces[tc.index].link;
          if (tlink != cd_model_link_name(m, c.link)) continue;  // only right localizations
          chk_samples++;
          if (c.flags & CD_CONTACT_JOINT_MISMATCH) chk_false++;
          for (int l = 0; l < cd_model_link_count(m); l++) {
            // Another link of the segment, or of its region (the segments
            // between two 6-axis sensors, core/isolation.hpp), where the
            // 1-axis attribution may put it.
            const int ls = cd_model_link_segment(m, l);
            if (l == c.link || ls < 0 || lm.regions.root[ls] != lm.regions.root[g] || lm.regions.root[g] < 0) continue;
            bool has_shapes = false;
            for (int li = lm.seg_first[ls]; li < lm.seg_first[ls] + lm.seg_count[ls]; li++)
              has_shapes |= lm.links[li].link == l;
            if (!has_shapes) continue;
            bool same = true;
            for (int j = 0; j < lm.njoints; j++)
              same &= lm.joint_moves[(size_t)j * lm.nlinks + l] == lm.joint_moves[(size_t)j * lm.nlinks + c.link];
            cd_contacts h = o.contacts;
            h.contact[g].link = l;
            std::vector<double> scratch((size_t)(lm.nsegments + 1) * lm.njoints);
            cd::loc::joint_check(lm, nodes, o.r_joint, scratch.data(), &h);
            auto& w = wrong[{c.link, same ? -1 - l : l}];
            w.first++;
            if (h.contact[g].flags & CD_CONTACT_JOINT_MISMATCH) w.second++;
          }
        }
      }
      fprintf(f, "%.6f", t.t);
      for (int g = 0; g < ns; g++) {
        const cd_contact& c = o.contacts.contact[g];
        Vec3 tp = Vec3::Constant(NAN);
        std::string tlink, tname;
        for (auto& tc : t.contacts)
          if (tc.segment == g) {  // one true contact per segment at a time in these scenarios
            tp = tc.point_base;
            tlink = sc.forces[tc.index].link;
            tname = sc.forces[tc.index].name;
          }
        bool loc = c.flags & CD_CONTACT_LOCALIZED;
        bool ex = loc && c.exit_link >= 0;
        fprintf(f, ",%u,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%s,%s,%.6f,%.6f,%.6f", c.flags,
                loc && c.link >= 0 ? cd_model_link_name(m, c.link) : "", loc ? c.point[0] : NAN,
                loc ? c.point[1] : NAN, loc ? c.point[2] : NAN, tp[0], tp[1], tp[2], c.force_norm,
                t.ext_segment_base[g].head<3>().norm(), tlink.c_str(), tname.c_str(), ex ? c.exit_point[0] : NAN,
                ex ? c.exit_point[1] : NAN, ex ? c.exit_point[2] : NAN);
      }
      fprintf(f, "\n");
    }
    fclose(f);
    if (ev) fclose(ev);
    if (check) {
      FILE* cf = fopen(argv[5], "w");
      if (!cf) {
        fprintf(stderr, "paper_multi: cannot write %s\n", argv[5]);
        return 1;
      }
      fprintf(cf, "{\"right_samples\":%ld,\"false_flags\":%ld,\"wrong_links\":[", chk_samples, chk_false);
      bool first = true;
      for (auto& e : wrong) {
        int tl = e.first.first, wl = e.first.second;
        bool same = wl < 0;
        if (same) wl = -1 - wl;
        fprintf(cf, "%s{\"true_link\":\"%s\",\"wrong_link\":\"%s\",\"same_joints\":%s,\"trials\":%ld,\"hits\":%ld}",
                first ? "" : ",", cd_model_link_name(m, tl), cd_model_link_name(m, wl), same ? "true" : "false",
                e.second.first, e.second.second);
        first = false;
      }
      fprintf(cf, "]}\n");
      fclose(cf);
    }
    cd_ws_free(ws);
    cd_model_free(m);
  } catch (const std::exception& e) {
    fprintf(stderr, "paper_multi: %s\n", e.what());
    return 1;
  }
  return 0;
}
