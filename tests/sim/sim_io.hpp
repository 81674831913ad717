// Output formats of the simulator: ground truth and sensor samples as JSON
// lines (one object per tick).
#pragma once
#include <string>

#include "tests/sim/sim.hpp"

namespace sim {

// Ground truth of one tick:
// {"k":K,"t":T,"q":[n],"qd":[n],"qdd":[n],"tau_ext":[n],"tau_fric":[n],
//  "sensors":{NAME:{"ext":[6],"ext_base":[6]}},   true external wrench on the subtree
//                                                distal to the sensor: sensor frame and
//                                                base frame (moment about base origin),
//                                                as cd_output's r_sensor / r_sensor_base
//  "segments":{NAME:[6]},                         external wrench on the segment, base frame
//  "contacts":[{"name":..,"link":..,"segment":..,"point_base":[3],"point_link":[3],
//               "force_base":[3]}]}
std::string truth_line(const Simulator& s, const Tick& t);

// Samples as the sensors deliver them (SI, before CAN encoding):
// {"k":K,"t":T,"q":[n],"qd":[n],"tau":[n],"joint_fresh":B,
//  "ft":{NAME:[6]} device readings, "ft_fresh":{NAME:B}, "ft_exact":{NAME:[6]} tau_s}
std::string samples_line(const Simulator& s, const Tick& t);

// Scenario summary: name, seed, rate, ticks, joints, sensors, forces.
std::string meta_json(const Simulator& s);

}  // namespace sim
