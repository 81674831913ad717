// Encodes the simulator's measurements into the rig's CAN traffic with the
// drivers' DBC encoder and writes it as candump lines with the drivers'
// formatter. The layout (which signal carries what, bus per message, F/T
// calibration) comes from the daemon's sections of the rig configuration
// (dbc:, buses:, devices:), and so does the traffic:
//   - each message at its rate on its bus (buses[].messages), its signals
//     the measurement of the tick it is sampled at, in the signal's unit;
//   - what contactd sends (buses[].transmit, and a CANopen master's NMT
//     start and SYNC) at its times, so the log holds requests and responses;
//   - a CANopen node's boot-up and heartbeats; a message sampled on SYNC
//     (on_sync) after the SYNC with that tick's values, the nodes in turn;
//   - a packet split over frames (buses[].packets) as its parts, with its
//     header and checksum.
// Gauges are g = C^-1 (w + b) + g0 to the signal's resolution
// (config/rig-protocol.md); a 1-axis torque sensor's signal is
// (reading + bias) / scale; everything saturates at the signal's range.
// Frames are written in time order (a frame sampled at one tick may go out
// after the next tick's: tick() keeps it until then; finish() writes the
// rest).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/candump.h"
#include "drivers/dbc.h"
#include "drivers/devices.h"
#include "tests/sim/sim.hpp"

namespace sim {

class CanOut {
 public:
  // Reads dbc:, buses:, devices: (and observer.rate_hz, the loop's) of
  // rig.yaml and the DBC; resolves every name against the DBC and the rig.
  // sim_rate_hz: the simulator's tick rate. Throws Error "FILE:LINE: ..."
  // on any mismatch.
  CanOut(const Rig& rig, const Model& model, double sim_rate_hz = 8000);
  ~CanOut();
  CanOut(const CanOut&) = delete;
  CanOut& operator=(const CanOut&) = delete;

  // Appends the candump lines of what is on the buses up to tick t's end.
  void tick(const Tick& t, std::string& out);
  // Appends whatever tick() still holds.
  void finish(std::string& out);
  // The frames tick t puts on the buses (time order); iface names in ifaces
  // (same length). Used by tick() and by tests.
  void frames(const Tick& t, std::vector<cd_frame>& frames, std::vector<std::string>& ifaces);
  std::string summary() const;

  int64_t t0_ns = 1700000000LL * 1000000000LL;  // log time of tick 0 (fixed: logs are reproducible)
  int64_t latency_ns = 80000;                    // sample instant to frame on the wire (one 32-byte FD frame)
  uint64_t frames_written = 0, saturated = 0;

  struct Sig { int msg = -1, idx = -1; double unit = 1; };  // unit: SI per signal unit
  struct Msg {
    const cd_dbc_message* m;
    std::string iface;
    int bus = 0;
    int counter = -1;
    long every = 1;          // sim ticks between its frames
    bool on_sync = false;
    int packet = -1;         // a part of packet `packet` (not sent by itself)
    int order = 0;           // its place among the bus's messages of one tick
    uint64_t sent = 0;
  };
  struct Joint { Sig pos, vel, tau; double gear = 1; };
  struct Ft { Sig g[6]; Mat6 Cinv; Vec6 zero, bias; };
  struct Torque { Sig tau; double scale = 1, bias = 0, si = 1; };  // 1-axis sensor (devices.torque)
  struct Packet { int msg; std::vector<int> parts; std::vector<uint8_t> header; int checksum = 0; };
  struct Tx { int bus; cd_frame f; bool at_start; long every = 0; };  // what contactd sends
  struct Node { int bus, id; long hb_every = 0; };
  const std::vector<Msg>& messages() const { return msgs_; }
  const cd_dbc& dbc() const { return db_; }
  const std::vector<Ft>& fts() const { return fts_; }

 private:
  cd_dbc db_{};
  double sim_rate_ = 8000, loop_rate_ = 8000;
  long loop_every_ = 1;          // sim ticks per loop tick
  std::vector<std::string> ifaces_;
  std::vector<Msg> msgs_;
  std::vector<Packet> packets_;
  std::vector<Tx> tx_;
  std::vector<Node> nodes_;
  std::vector<int> sync_bus_;    // buses whose SYNC contactd produces (every loop tick)
  std::vector<long> sync_every_;
  std::vector<uint32_t> sync_id_;
  std::vector<Joint> joints_;
  std::vector<Ft> fts_;          // per sensor (6-axis)
  std::vector<Torque> torques_;  // per sensor (1-axis: tau.msg >= 0)
  std::vector<std::vector<double>> values_;
  std::vector<std::pair<cd_frame, int>> pending_;  // frames not yet written, with their bus
  void put(const Sig& s, double v);
  void encode(int m, cd_frame& f);
};

}  // namespace sim
