#include "tests/sim/can_out.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace sim {

static std::string dir_of(const std::string& f) {
  size_t s = f.rfind('/');
  return s == std::string::npos ? std::string(".") : f.substr(0, s);
}

// Sim ticks between two events at `rate` (which must divide the sim rate).
static long every_of(const YNode& at, double sim_rate, double rate) {
  double n = sim_rate / rate;
  long k = std::lround(n);
  if (k < 1 || std::fabs(n - (double)k) > 1e-9 * n)
    at.reject("a rate that divides the simulator's " + std::to_string((long)sim_rate) + " Hz");
  return k;
}

CanOut::CanOut(const Rig& rig, const Model& model, double sim_rate_hz) : sim_rate_(sim_rate_hz) {
  // The daemon's own sections of the rig configuration (dbc:, buses:,
  // devices:) say which signal carries what and what goes on the buses when;
  // reading them here keeps the simulator's traffic and the daemon's
  // decoding on one definition.
  YNode root = YNode::load(rig.yaml);
  const YNode& dn = root.at("dbc");
  std::vector<std::string> files;
  if (dn.kind == YNode::Seq)
    for (auto& e : dn.items) files.push_back(e.str());
  else
    files.push_back(dn.str());
  std::vector<const char*> paths;
  for (auto& f : files) {
    if (f[0] != '/') f = dir_of(rig.yaml) + "/" + f;
  }
  for (auto& f : files) paths.push_back(f.c_str());
  char err[512];
  if (cd_dbc_load_files(&db_, paths.data(), (unsigned)paths.size(), err, sizeof err) < 0)
    throw Error(dn.where() + ": " + err);
  try {
    loop_rate_ = sim_rate_;
    if (const YNode* ob = root.get("observer"))
      if (const YNode* r = ob->get("rate_hz")) {
        loop_rate_ = r->num();
        loop_every_ = every_of(*r, sim_rate_, loop_rate_);
      }
    auto find_msg = [&](const std::string& name) {
      for (size_t i = 0; i < msgs_.size(); i++)
        if (name == msgs_[i].m->name) return (int)i;
      return -1;
    };
    const YNode& buses = root.at("buses");
    if (buses.kind != YNode::Seq) buses.reject("a list of buses");
    for (auto& b : buses.items) {
      const int bi = (int)ifaces_.size();
      const std::string& ifn = b.at("iface").str();
      if (ifn.empty() || ifn.size() >= CD_IFNAME_MAX) b.at("iface").reject("an interface name shorter than 16");
      ifaces_.push_back(ifn);
      const YNode& ms = b.at("messages");
      int order = 0;
      auto add = [&](const YNode& name, double rate, bool on_sync) {
        const cd_dbc_message* m = cd_dbc_find_message(&db_, name.str().c_str());
        if (!m) name.reject("a message of " + std::string(db_.source));
        Msg x{m, ifn, bi};
        x.every = every_of(name, sim_rate_, rate);
        x.on_sync = on_sync;
        x.order = order++;
        msgs_.push_back(x);
      };
      if (ms.kind == YNode::Seq) {
        double rate = b.num_or("rate_hz", sim_rate_);
        for (auto& mn : ms.items) add(mn, rate, false);
      } else if (ms.kind == YNode::Map) {
        for (auto& kv : ms.map) {
          YNode key;
          key.kind = YNode::Scalar;
          key.scalar = kv.first;
          key.line = kv.second.line;
          key.file = kv.second.file;
          key.path = kv.second.path;
          if (kv.second.kind == YNode::Map)
            add(key, kv.second.at("rate_hz").num(),
                kv.second.get("on_sync") && kv.second.at("on_sync").boolean());
          else
            add(key, kv.second.num(), false);
        }
      } else {
        ms.reject("a list of message names or a mapping NAME: rate_hz");
      }
      if (const YNode* pk = b.get("packets"))
        for (auto& p : pk->items) {
          Packet P;
          const cd_dbc_message* m = cd_dbc_find_message(&db_, p.at("message").str().c_str());
          if (!m) p.at("message").reject("a message of " + std::string(db_.source));
          P.msg = (int)msgs_.size();
          msgs_.push_back(Msg{m, ifn, bi});
          msgs_.back().packet = -2;  // the packet itself: encoded, sent as its parts
          for (auto& part : p.at("parts").items) {
            int k = find_msg(part.str());
            if (k < 0) part.reject("a message of the bus's messages");
            P.parts.push_back(k);
            msgs_[k].packet = (int)packets_.size();
          }
          if (const YNode* h = p.get("header"))
            for (auto& v : h->items) P.header.push_back((uint8_t)v.integer());
          std::string cs = p.str_or("checksum", "none");
          P.checksum = cs == "sum16be" ? 1 : cs == "sum16le" ? 2 : cs == "sum8" ? 3 : cs == "xor8" ? 4 : 0;
          packets_.push_back(P);
        }
      if (const YNode* co = b.get("canopen")) {
        bool master = co->at("role").str() == "master";
        if (master) {
          sync_bus_.push_back(bi);
          sync_every_.push_back((long)co->num_or("sync_every_ticks", 1) * loop_every_);
          sync_id_.push_back((uint32_t)co->num_or("sync_id", 0x80));
        }
        for (auto& n : co->at("nodes").items) {
          Node N{bi, (int)n.at("id").integer()};
          if (const YNode* hb = n.get("heartbeat_ms")) N.hb_every = every_of(*hb, sim_rate_, 1000.0 / hb->num());
          nodes_.push_back(N);
          if (master) {
            Tx x{bi, cd_frame{}, true};
            x.f.len = 2;
            x.f.data[0] = 0x01;  // NMT start remote node
            x.f.data[1] = (uint8_t)N.id;
            tx_.push_back(x);
          }
        }
      }
      if (const YNode* tl = b.get("transmit"))
        for (auto& t : tl->items) {
          Tx x{bi, cd_frame{}, false};
          x.f.id = (uint32_t)t.at("id").integer();
          if (t.get("ext") && t.at("ext").boolean()) x.f.flags |= CD_FRAME_EFF;
          if (t.get("rtr") && t.at("rtr").boolean()) {
            x.f.flags |= CD_FRAME_RTR;
            x.f.len = (uint8_t)t.at("len").integer();
          } else {
            const YNode& d = t.at("data");
            x.f.len = (uint8_t)d.items.size();
            for (size_t i = 0; i < d.items.size() && i < 8; i++) x.f.data[i] = (uint8_t)d.items[i].integer();
          }
          if (const YNode* on = t.get("when"))
            for (auto& e : on->items) x.at_start |= e.str() == "start";
          if (const YNode* e = t.get("every_ticks")) x.every = e->integer() * loop_every_;
          if (const YNode* r = t.get("rate_hz")) x.every = every_of(*r, sim_rate_, r->num());
          tx_.push_back(x);
        }
    }
    // "MESSAGE.SIGNAL" -> (message index, signal index) in the unit of quantity q.
    auto sig = [&](const YNode& n, int q) {
      const std::string& t = n.str();
      size_t dot = t.find('.');
      if (dot == std::string::npos) n.reject("MESSAGE.SIGNAL");
      std::string mn = t.substr(0, dot), sn = t.substr(dot + 1);
      int i = find_msg(mn);
      if (i < 0) n.reject("a message carried by one of the buses");
      const cd_dbc_signal* s = cd_dbc_find_signal(&db_, msgs_[i].m, sn.c_str());
      if (!s) n.reject("a signal of message " + mn);
      Sig r{i, (int)(s - cd_dbc_signals(&db_, msgs_[i].m))};
      if (q >= 0) {
        r.unit = cd_unit_si(s->unit, (cd_quantity)q);
        if (r.unit == 0) n.reject("a signal in a unit contactd converts");
      }
      return r;
    };
    auto counter = [&](const YNode& n) {
      Sig c = sig(n, -1);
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
      joints_[d] = {sig(e.at("position"), CD_Q_ANGLE), sig(e.at("velocity"), CD_Q_ANG_VEL),
                    sig(e.at("torque"), CD_Q_TORQUE), e.num_or("gear_ratio", 1.0)};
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
        tq.tau = sig(e.at("torque"), -1);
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
      for (int i = 0; i < 6; i++) f.g[i] = sig(g.items[i], -1);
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
  v /= s.unit;
  // To the signal's resolution, as the encoder rounds it.
  if (sg.factor > 0) v = sg.offset + std::round((v - sg.offset) / sg.factor) * sg.factor;
  // A value beyond the signal's range saturates, as a real device's field does.
  if (!(sg.min == 0 && sg.max == 0)) {
    if (v > sg.max) { v = sg.max; saturated++; }
    if (v < sg.min) { v = sg.min; saturated++; }
  }
  values_[s.msg][s.idx] = v;
}

void CanOut::encode(int m, cd_frame& f) {
  memset(&f, 0, sizeof f);
  int rc = cd_dbc_encode(msgs_[m].m, &db_, values_[m].data(), true, &f);
  if (rc < 0) throw Error(std::string("cannot encode ") + msgs_[m].m->name);
}

void CanOut::frames(const Tick& t, std::vector<cd_frame>& out, std::vector<std::string>& ifaces) {
  for (auto& v : values_) std::fill(v.begin(), v.end(), 0.0);
  for (size_t m = 0; m < msgs_.size(); m++)
    if (msgs_[m].counter >= 0) values_[m][msgs_[m].counter] = (double)(msgs_[m].sent & 0xFF);
  for (size_t d = 0; d < joints_.size(); d++) {
    const double g = joints_[d].gear;
    put(joints_[d].pos, t.q_meas[d] * g);
    put(joints_[d].vel, t.qd_meas[d] * g);
    put(joints_[d].tau, t.tau_meas[d] / g);
  }
  for (size_t s = 0; s < fts_.size(); s++) {
    if (torques_[s].tau.msg >= 0) {
      const Torque& tq = torques_[s];
      put(tq.tau, (t.ft_reading[s][0] + tq.bias) / tq.scale / tq.si);
      continue;
    }
    // To the signal's resolution: the encoder rounds to it.
    Vec6 g = fts_[s].Cinv * (t.ft_reading[s] + fts_[s].bias) + fts_[s].zero;
    for (int i = 0; i < 6; i++) put(fts_[s].g[i], g[i]);
  }
  out.clear();
  ifaces.clear();
  const int64_t base = t0_ns + (int64_t)std::llround(t.t * 1e9);
  const bool loop_tick = t.k % loop_every_ == 0;
  auto emit = [&](cd_frame f, int bus, int64_t at) {
    f.t_ns = at;
    f.bus = (uint8_t)bus;
    out.push_back(f);
  };
  // What contactd sends at this tick: a master's NMT starts and whatever
  // else is sent at start, before anything; the SYNC first in its tick.
  if (t.k == 0)
    for (auto& x : tx_)
      if (x.at_start) emit(x.f, x.bus, base + 2000);
  for (size_t i = 0; i < sync_bus_.size(); i++)
    if (t.k % sync_every_[i] == 0) {
      cd_frame f{};
      f.id = sync_id_[i];
      emit(f, sync_bus_[i], base + 5000);
    }
  for (auto& x : tx_)
    if (x.every && t.k % x.every == 0) emit(x.f, x.bus, base + 10000);
  // CANopen nodes: the boot-up before anything, then their heartbeats.
  for (auto& n : nodes_) {
    if (t.k == 0) {
      cd_frame f{};
      f.id = 0x700u + (uint32_t)n.id;
      f.len = 1;
      emit(f, n.bus, base + 1000);
    }
    // (Operational after the NMT start: the node says so at once.)
    if (n.hb_every && t.k % n.hb_every == 0) {
      cd_frame f{};
      f.id = 0x700u + (uint32_t)n.id;
      f.len = 1;
      f.data[0] = 5;  // operational
      emit(f, n.bus, base + 3000);
    }
  }
  // Messages at their rates; on SYNC ones after the SYNC, in turn; a
  // packet's parts one after the other. A message of a bus with several per
  // tick follows the previous one by a classic frame's time.
  std::vector<int> slot(ifaces_.size(), 0);
  for (size_t m = 0; m < msgs_.size(); m++) {
    Msg& x = msgs_[m];
    if (x.packet >= 0) continue;  // sent as a part of its packet
    const Packet* P = nullptr;
    for (auto& p : packets_)
      if (p.msg == (int)m) P = &p;
    // A packet goes at its first part's rate.
    if (t.k % (P ? msgs_[P->parts[0]].every : x.every) != 0) continue;
    if (x.on_sync && !loop_tick) continue;
    const bool classic = !(P ? msgs_[P->parts[0]].m->fd : x.m->fd);
    const int64_t step = classic ? 140000 : 0;
    int64_t at = base + latency_ns + (classic ? 60000 : 0) + step * slot[x.bus];
    if (P) {
      cd_frame whole;
      encode((int)m, whole);
      for (size_t i = 0; i < P->header.size(); i++) whole.data[i] = P->header[i];
      unsigned n = whole.len;
      uint32_t sum = 0;
      if (P->checksum == 1 || P->checksum == 2) {
        for (unsigned i = 0; i + 2 < n; i++) sum += whole.data[i];
        whole.data[n - 2] = (uint8_t)(P->checksum == 1 ? sum >> 8 : sum);
        whole.data[n - 1] = (uint8_t)(P->checksum == 1 ? sum : sum >> 8);
      } else if (P->checksum == 3 || P->checksum == 4) {
        for (unsigned i = 0; i + 1 < n; i++) sum = P->checksum == 3 ? sum + whole.data[i] : (sum ^ whole.data[i]);
        whole.data[n - 1] = (uint8_t)sum;
      }
      unsigned off = 0;
      for (int part : P->parts) {
        cd_frame f{};
        f.id = msgs_[part].m->id;
        f.flags = (uint8_t)((msgs_[part].m->ext ? CD_FRAME_EFF : 0) | (msgs_[part].m->fd ? CD_FRAME_FD : 0));
        f.len = msgs_[part].m->len;
        memcpy(f.data, whole.data + off, f.len);
        off += f.len;
        emit(f, x.bus, at);
        at += step;
        slot[x.bus]++;
        msgs_[part].sent++;
      }
      x.sent++;
      continue;
    }
    cd_frame f;
    encode((int)m, f);
    emit(f, x.bus, at);
    slot[x.bus]++;
    x.sent++;
  }
  std::stable_sort(out.begin(), out.end(), [](const cd_frame& a, const cd_frame& b) { return a.t_ns < b.t_ns; });
  for (auto& f : out) ifaces.push_back(ifaces_[f.bus]);
}

static void write_frames(std::vector<std::pair<cd_frame, int>>& v, size_t n, const std::vector<std::string>& ifaces,
                         std::string& out, uint64_t& written) {
  char buf[CD_CANDUMP_LINE_MAX];
  for (size_t i = 0; i < n; i++) {
    int len = cd_candump_format(&v[i].first, ifaces[v[i].second].c_str(), buf, sizeof buf);
    if (len < 0) throw Error("cannot format a frame");
    out.append(buf, (size_t)len);
    written++;
  }
  v.erase(v.begin(), v.begin() + (long)n);
}

void CanOut::tick(const Tick& t, std::string& out) {
  std::vector<cd_frame> fr;
  std::vector<std::string> ifs;
  frames(t, fr, ifs);
  for (auto& f : fr) pending_.push_back({f, f.bus});
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const std::pair<cd_frame, int>& a, const std::pair<cd_frame, int>& b) {
                     return a.first.t_ns < b.first.t_ns;
                   });
  // What is on the wire before the next tick is final.
  const int64_t next = t0_ns + (int64_t)std::llround((t.t + 1.0 / sim_rate_) * 1e9);
  size_t n = 0;
  while (n < pending_.size() && pending_[n].first.t_ns < next) n++;
  write_frames(pending_, n, ifaces_, out, frames_written);
}

void CanOut::finish(std::string& out) { write_frames(pending_, pending_.size(), ifaces_, out, frames_written); }

std::string CanOut::summary() const {
  return std::to_string(frames_written) + " frames on " + std::to_string(ifaces_.size()) + " buses, " +
         std::to_string(saturated) + " saturated values";
}

}  // namespace sim
