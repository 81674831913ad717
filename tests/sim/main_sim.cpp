// contactd-sim: runs a scenario and writes what the rig's buses would carry
// (candump log through the rig's DBC) with the ground truth beside it.
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "tests/sim/can_out.hpp"
#include "tests/sim/sim.hpp"
#include "tests/sim/sim_io.hpp"

static void usage() {
  fprintf(stderr,
          "usage: contactd-sim SCENARIO.yaml [--out DIR] [--no-can] [--no-samples] [--duration S]\n"
          "                    [--rig RIG.yaml] [--noise PROFILE.yaml] [--seed N]\n"
          "  writes DIR/meta.json, DIR/truth.jsonl (ground truth per tick),\n"
          "  DIR/samples.jsonl (sensor values in SI) and DIR/can.log (candump, rig DBC).\n"
          "  DIR defaults to build/scenarios/<scenario name>. The CAN layout (DBC, buses,\n"
          "  signals, F/T calibration) is the rig configuration's dbc:, buses:, devices:.\n"
          "  --rig runs the scenario on another rig configuration of the same arm;\n"
          "  --noise replaces the scenario's noise profile (tests/scenarios/noise/);\n"
          "  --seed replaces the scenario's seed (other noise and model errors).\n");
}

static int mkdirs(const std::string& d) {
  for (size_t i = 1; i <= d.size(); i++)
    if (i == d.size() || d[i] == '/') {
      std::string p = d.substr(0, i);
      if (mkdir(p.c_str(), 0755) && errno != EEXIST) return -errno;
    }
  return 0;
}

int main(int argc, char** argv) {
  std::string scen, out, rig, noise;
  bool can = true, samples = true;
  double duration = 0;
  long long seed = -1;
  for (int i = 1; i < argc; i++) {
    std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--rig" && i + 1 < argc) rig = argv[++i];
    else if (a == "--noise" && i + 1 < argc) noise = argv[++i];
    else if (a == "--seed" && i + 1 < argc) {
      char* end;
      seed = strtoll(argv[++i], &end, 10);
      if (*end || seed < 0) { fprintf(stderr, "contactd-sim: --seed: expected a non-negative integer, got '%s'\n", argv[i]); return 2; }
    }
    else if (a == "--no-can") can = false;
    else if (a == "--no-samples") samples = false;
    else if (a == "--duration" && i + 1 < argc) {
      char* end;
      duration = strtod(argv[++i], &end);
      if (*end || !(duration > 0)) { fprintf(stderr, "contactd-sim: --duration: expected seconds > 0, got '%s'\n", argv[i]); return 2; }
    }
    else if (a == "-h" || a == "--help") { usage(); return 0; }
    else if (a[0] == '-') { fprintf(stderr, "contactd-sim: unknown option '%s'\n", a.c_str()); usage(); return 2; }
    else if (scen.empty()) scen = a;
    else { usage(); return 2; }
  }
  if (scen.empty()) { usage(); return 2; }
  try {
    sim::Scenario sc = sim::Scenario::load(scen, rig, noise);
    if (duration > 0) sc.duration = duration;
    if (seed >= 0) sc.seed = (uint64_t)seed;  // a shorter (or longer) run of the same scenario
    if (out.empty()) out = "build/scenarios/" + sc.name;
    if (int e = mkdirs(out)) { fprintf(stderr, "contactd-sim: %s: %s\n", out.c_str(), strerror(-e)); return 1; }
    sim::Simulator s(sc);
    std::unique_ptr<sim::CanOut> co;
    if (can) co.reset(new sim::CanOut(sc.rig, s.nominal(), sc.rate_hz));
    auto open = [&](const char* name) {
      std::string p = out + "/" + name;
      FILE* f = fopen(p.c_str(), "w");
      if (!f) throw sim::Error(p + ": cannot create: " + strerror(errno));
      return f;
    };
    FILE* fm = open("meta.json");
    fputs(sim::meta_json(s).c_str(), fm);
    fclose(fm);
    FILE* ft = open("truth.jsonl");
    FILE* fs = samples ? open("samples.jsonl") : nullptr;
    FILE* fc = can ? open("can.log") : nullptr;
    sim::Tick t;
    std::string lines;
    long n = s.ticks();
    for (long k = 0; k < n; k++) {
      s.step(t);
      fputs(sim::truth_line(s, t).c_str(), ft);
      if (fs) fputs(sim::samples_line(s, t).c_str(), fs);
      if (fc) {
        lines.clear();
        co->tick(t, lines);
        fputs(lines.c_str(), fc);
      }
    }
    if (fc) {
      lines.clear();
      co->finish(lines);
      fputs(lines.c_str(), fc);
    }
    bool bad = ferror(ft) || (fs && ferror(fs)) || (fc && ferror(fc));
    fclose(ft);
    if (fs) fclose(fs);
    if (fc) fclose(fc);
    if (bad) { fprintf(stderr, "contactd-sim: write error in %s\n", out.c_str()); return 1; }
    fprintf(stderr, "contactd-sim: %s: %ld ticks (%.3f s) -> %s%s\n", sc.name.c_str(), n, n / sc.rate_hz,
            out.c_str(), can ? "" : " (no CAN log)");
    if (co) fprintf(stderr, "contactd-sim: %s\n", co->summary().c_str());
  } catch (const std::exception& e) {
    fprintf(stderr, "contactd-sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
