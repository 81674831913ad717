#include "tests/sim/can_out.hpp"

#include <cmath>
#include <cstring>

namespace sim {

static std::string dir_of(const std::string& f) {
  size_t s = f.rfind('/');
  return s == std::string::npos ? std::string(".") : f.substr(0, s);
}

CanOut::CanOut(const Rig& rig, const Model& model) {
  // The daemon's own sections of the rig configuration (dbc:, buses:,
  // devices:) say which signal carries what; reading them here keeps the
  // simulator's frames and the daemon's decoding on one definition.
  YNode root = YNode::load(rig.yaml);
  std::string dbc = root.at("dbc").str();
  if (dbc[0] != '/') dbc = dir_of(rig.yaml) + "/" + dbc;
  char err[512];
  if (cd_dbc_load(&db_, dbc.c_str(), err, sizeof err) < 0)
    throw Error(root.at("dbc").where() + ": " + err);
  try {
    const YNode& buses = root.at("buses");
    if (buses.kind != YNode::Seq) buses.reject("a list of buses");
    for (auto& b : buses.items) {
      const std::string& ifn = b.at("iface").str();
      if (ifn.empty() || ifn.size() >= CD_IFNAME_MAX) b.at("iface").reject("an interface name shorter than 16");
      const YNode& ms = b.at("messages");
      if (ms.kind != YNode::Seq) ms.reject("a list of message names");
      for (auto& mn : ms.items) {
        const cd_dbc_message* m = cd_dbc_find_message(&db_, mn.str().c_str());
        if (!m) mn.reject("a message of " + dbc);
        msgs_.push_back({m, ifn, -1});
      }
    }
    // "MESSAGE.SIGNAL" -> (message index, signal index)
    auto sig = [&](const YNode& n) {
      const std::string& t = n.str();
      size_t dot = t.find('.');
      if (dot == std::string::npos) n.reject("MESSAGE.SIGNAL");
      std::string mn = t.substr(0, dot), sn = t.substr(dot + 1);
      for (size_t i = 0; i < msgs_.size(); i++)
        if (mn == msgs_[i].m->name) {
          const cd_dbc_signal* s = cd_dbc_find_signal(&db_, msgs_[i].m, sn.c_str());
          if (!s) n.reject("a signal of message " + mn);
          return Sig{(int)i, (int)(s - cd_dbc_signals(&db_, msgs_[i].m))};
        }
      n.reject("a message carried by one of the buses");
    };
    auto counter = [&](const YNode& n) {
      Sig c = sig(n);
      msgs_[c.msg].counter = c.idx;
    };
    const YNode& dev = root.at("devices");
    const YNode& js = dev.at("joints");
    if (js.kind != YNode::Seq) js.reject("a list of joint modules");
    joints_.resize(model.ndof());
    std::vector<bool> seen(model.ndof(), false);
    for (auto& e : js.items) {
      int d = model.dof_index(e.at("name").str());
      if (d < 0) e.at("name").reject("an actuated joint of the rig");
      joints_[d] = {sig(e.at("position")), sig(e.at("velocity")), sig(e.at("torque"))};
      if (const YNode* c = e.get("counter")) counter(*c);
      seen[d] = true;
    }
    for (int d = 0; d < model.ndof(); d++)
      if (!seen[d]) throw Error(js.where() + ": joint '" + model.dof_names()[d] + "' has no signals");
    fts_.resize(rig.sensors.size());
    torques_.resize(rig.sensors.size());
    std::vector<bool> fseen(rig.sensors.size(), false);
    auto sensor_of = [&](const YNode& e, int dim, const char* what) {
      size_t s = 0;
      while (s < rig.sensors.size() && rig.sensors[s].name != e.at("name").str()) s++;
      if (s == rig.sensors.size()) e.at("name").reject("a sensor of model.sensors");
      if (rig.sensors[s].dim != dim) e.at("name").reject(std::string("a ") + what + " of model.sensors");
      if (fseen[s]) e.at("name").reject("a sensor with one device");
      fseen[s] = true;
      return s;
    };
    // 1-axis torque sensors (devices.torque): the daemon reads
    // value_SI * scale - bias (drivers/devices.c), so the signal carries
    // (reading + bias) / scale in its own unit.
    if (const YNode* ts = dev.get("torque")) {
      if (ts->kind != YNode::Seq) ts->reject("a list of torque sensors");
      for (auto& e : ts->items) {
        size_t s = sensor_of(e, 1, "torque1 sensor");
        Torque tq;
        tq.tau = sig(e.at("torque"));
        const cd_dbc_signal& sg = cd_dbc_signals(&db_, msgs_[tq.tau.msg].m)[tq.tau.idx];
        tq.si = cd_unit_si(sg.unit, CD_Q_TORQUE);
        if (tq.si == 0.0) e.at("torque").reject("a torque signal (unit Nm, N.m, N*m, N m or mNm)");
        if (const YNode* c = e.get("counter")) counter(*c);
        tq.scale = e.num_or("scale", 1.0);
        tq.bias = e.num_or("bias", 0.0);
        if (tq.scale == 0.0) e.at("scale").reject("a non-zero scale");
        torques_[s] = tq;
      }
    }
    const YNode* fsp = dev.get("ft");
    static const YNode empty_seq = [] { YNode n; n.kind = YNode::Seq; return n; }();
    const YNode& fs = fsp ? *fsp : empty_seq;
    if (fs.kind != YNode::Seq) fs.reject("a list of F/T sensors");
    for (auto& e : fs.items) {
      size_t s = sensor_of(e, 6, "ft6 sensor");
      const YNode& g = e.at("gauges");
      if (g.kind != YNode::Seq || g.items.size() != 6) g.reject("six gauge signals");
      Ft f;
      for (int i = 0; i < 6; i++) f.g[i] = sig(g.items[i]);
      if (const YNode* c = e.get("counters"))
        for (auto& ci : c->items) counter(ci);
      std::vector<double> z(6, 0.0), b(6, 0.0);
      if (const YNode* n = e.get("zero")) z = n->nums(6);
      if (const YNode* n = e.get("bias")) b = n->nums(6);
      const YNode& C = e.at("calibration");
      if (C.kind != YNode::Seq || C.items.size() != 6) C.reject("six rows of six numbers");
      Mat6 M;
      for (int r = 0; r < 6; r++) {
        auto row = C.items[r].nums(6);
        for (int c = 0; c < 6; c++) M(r, c) = row[c];
      }
      Eigen::FullPivLU<Mat6> lu(M);
      if (!lu.isInvertible()) C.reject("an invertible calibration matrix");
      f.Cinv = lu.inverse();
      for (int i = 0; i < 6; i++) {
        f.zero[i] = z[i];
        f.bias[i] = b[i];
      }
      fts_[s] = f;
    }
    for (size_t s = 0; s < rig.sensors.size(); s++)
      if (!fseen[s])
        throw Error(dev.where() + ": sensor '" + rig.sensors[s].name + "' has no device (" +
                    (rig.sensors[s].dim == 6 ? "devices.ft" : "devices.torque") + ")");
  } catch (...) {
    cd_dbc_free(&db_);
    throw;
  }
  values_.resize(msgs_.size());
  for (size_t i = 0; i < msgs_.size(); i++) values_[i].assign(msgs_[i].m->n_signals, 0.0);
}

CanOut::~CanOut() { cd_dbc_free(&db_); }

void CanOut::put(const Sig& s, double v) {
  const cd_dbc_signal& sg = cd_dbc_signals(&db_, msgs_[s.msg].m)[s.idx];
  // A value beyond the signal's range saturates, as a real device's field does.
  if (!(sg.min == 0 && sg.max == 0)) {
    if (v > sg.max) { v = sg.max; saturated++; }
    if (v < sg.min) { v = sg.min; saturated++; }
  }
  values_[s.msg][s.idx] = v;
}

void CanOut::frames(const Tick& t, std::vector<cd_frame>& out, std::vector<std::string>& ifaces) {
  for (auto& v : values_) std::fill(v.begin(), v.end(), 0.0);
  for (size_t m = 0; m < msgs_.size(); m++)
    if (msgs_[m].counter >= 0) values_[m][msgs_[m].counter] = (double)(t.k & 0xFF);
  for (size_t d = 0; d < joints_.size(); d++) {
    put(joints_[d].pos, t.q_meas[d]);
    put(joints_[d].vel, t.qd_meas[d]);
    put(joints_[d].tau, t.tau_meas[d]);
  }
  for (size_t s = 0; s < fts_.size(); s++) {
    if (torques_[s].tau.msg >= 0) {
      const Torque& tq = torques_[s];
      put(tq.tau, (t.ft_reading[s][0] + tq.bias) / tq.scale / tq.si);
      continue;
    }
    Vec6 g = fts_[s].Cinv * (t.ft_reading[s] + fts_[s].bias) + fts_[s].zero;
    for (int i = 0; i < 6; i++) put(fts_[s].g[i], std::round(g[i]));
  }
  out.clear();
  ifaces.clear();
  for (size_t m = 0; m < msgs_.size(); m++) {
    cd_frame f;
    memset(&f, 0, sizeof f);
    int rc = cd_dbc_encode(msgs_[m].m, &db_, values_[m].data(), true, &f);
    if (rc < 0) throw Error(std::string("tick ") + std::to_string(t.k) + ": cannot encode " + msgs_[m].m->name);
    f.t_ns = t0_ns + (int64_t)std::llround(t.t * 1e9) + latency_ns;
    out.push_back(f);
    ifaces.push_back(msgs_[m].iface);
  }
}

void CanOut::tick(const Tick& t, std::string& out) {
  std::vector<cd_frame> fr;
  std::vector<std::string> ifs;
  frames(t, fr, ifs);
  char buf[CD_CANDUMP_LINE_MAX];
  for (size_t i = 0; i < fr.size(); i++) {
    int n = cd_candump_format(&fr[i], ifs[i].c_str(), buf, sizeof buf);
    if (n < 0) throw Error("cannot format frame of " + std::string(msgs_[i].m->name));
    out.append(buf, (size_t)n);
    frames_written++;
  }
}

std::string CanOut::summary() const {
  return std::to_string(frames_written) + " frames on " + std::to_string(msgs_.size()) + " buses, " +
         std::to_string(saturated) + " saturated values";
}

}  // namespace sim
