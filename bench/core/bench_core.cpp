// bench_core: time per call of the observer step on the reference rig, for
// the extended observer, the classical one and the baseline, and in the same
// run the dense route (composite-rigid-body M, full Coriolis matrix, gravity,
// then p = M q̇ and n = g − Cᵀq̇). Median and p99 over warm calls; the ratio
// extended / dense is the figure that carries across machines.
//
//   bench_core OUTDIR        prints the figures, writes OUTDIR/bench_core.json
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "core/dynamics.hpp"
#include "core/step_io.hpp"

namespace {

const int WARM = 2000;
const int CALLS = 100000;

inline double now_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

struct Stat {
    std::string name;
    double median, p99, mean;
};

Stat summarize(const std::string &name, std::vector<double> &t)
{
    double sum = 0;
    for (double x : t)
        sum += x;
    std::sort(t.begin(), t.end());
    return Stat{name, t[t.size() / 2], t[(size_t)(t.size() * 0.99)], sum / t.size()};
}

volatile double sink;

} // namespace

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_core OUTDIR\n");
        return 2;
    }
    const char *config = "config/rig.yaml";
    cd_model *m;
    char err[1024];
    if (cd_model_load(config, &m, err, sizeof err)) {
        fprintf(stderr, "bench_core: %s\n", err);
        return 1;
    }
    cd_ws *ws = cd_ws_new(m);
    const int n = cd_model_joint_count(m);
    cd::StepInput in(m);
    cd::StepOutput out(m);
    in.dt = 1.0 / 8000;
    const double q0[7] = {0.1, -0.4, 0.2, -2.0, 0.3, 1.7, 0.5};
    for (int j = 0; j < n; j++) {
        in.q[j] = q0[j % 7];
        in.qd[j] = 0.3 - 0.1 * j;
        in.tau[j] = 1.0;
    }
    for (int s = 0; s < cd_model_sensor_count(m); s++)
        for (int i = 0; i < 6; i++)
            in.wrench[s][i] = 0.1 * i;

    // Timer overhead: two back-to-back reads.
    std::vector<double> t(CALLS);
    for (int k = 0; k < CALLS; k++) {
        double a = now_ns();
        t[k] = now_ns() - a;
    }
    Stat timer = summarize("timer", t);

    std::vector<Stat> stats;
    // The observer step alone (cd::observer_step), and the whole cd_step
    // (observer + isolation/detection/localization) for reference.
    auto bench_step = [&](const char *name, int mode, bool full) {
        cd_ws_set_mode(ws, mode);
        for (int k = 0; k < WARM; k++) {
            in.q[0] = q0[0] + 1e-5 * (k % 100);
            full ? cd_step(m, ws, &in, &out) : cd::observer_step(m, ws, &in, &out);
        }
        for (int k = 0; k < CALLS; k++) {
            in.q[0] = q0[0] + 1e-5 * (k % 100);   // vary the input: no cached answers
            double a = now_ns();
            if (full)
                cd_step(m, ws, &in, &out);
            else
                cd::observer_step(m, ws, &in, &out);
            t[k] = now_ns() - a;
        }
        sink = out.r_joint[0] + out.r_sensor[0][2];
        stats.push_back(summarize(name, t));
    };
    bench_step("extended", CD_MODE_EXTENDED, false);
    bench_step("classical", CD_MODE_CLASSICAL, false);
    bench_step("baseline", CD_MODE_BASELINE, false);

    // Dense route, same inputs.
    {
        std::vector<double> Cv((size_t)n * n), g(n), p(n), nn(n);
        double *C = Cv.data();
        auto dense = [&]() {
            cd::kinematics(*m, *ws, in.q, in.qd);
            cd::crba(*m, *ws);
            cd::coriolis_matrix(*m, *ws, C);
            cd::gravity_torque(*m, *ws, g.data());   // reuses the poses (zeroes the twists)
            for (int i = 0; i < n; i++) {
                double pi = 0, ct = 0;
                for (int j = 0; j < n; j++) {
                    pi += ws->M(i, j) * in.qd[j];
                    ct += C[j * n + i] * in.qd[j];
                }
                p[i] = pi;
                nn[i] = g[i] - ct;
            }
        };
        for (int k = 0; k < WARM; k++)
            dense();
        for (int k = 0; k < CALLS; k++) {
            in.q[0] = q0[0] + 1e-5 * (k % 100);
            double a = now_ns();
            dense();
            t[k] = now_ns() - a;
        }
        sink = p[0] + nn[0];
        stats.push_back(summarize("dense", t));
    }
    bench_step("cd_step", CD_MODE_EXTENDED, true);

    printf("core observer step, reference rig (%d joints, %d sensors, n̄ = %d), %d warm calls each\n", n,
           cd_model_sensor_count(m), cd_model_coord_count(m), CALLS);
    printf("  %-10s %10s %10s %10s   (ns per call, timer overhead %.0f ns median included)\n", "", "median", "p99",
           "mean", timer.median);
    for (const Stat &s : stats)
        printf("  %-10s %10.0f %10.0f %10.0f\n", s.name.c_str(), s.median, s.p99, s.mean);
    double ratio = stats[0].median / stats[3].median;
    double ratio_cl = stats[1].median / stats[3].median;
    printf("  extended / dense (median): %.3f   classical / dense: %.3f   goal: extended < 1000 ns and <= 0.25\n",
           ratio, ratio_cl);
    printf("  (extended/classical/baseline: the observer step; cd_step: extended observer + contact step,\n"
           "   here with no contact active; dense: our CRBA + Coriolis matrix + gravity, p = M qd, n = g - C'qd)\n");

    std::string path = std::string(argv[1]) + "/bench_core.json";
    FILE *f = fopen(path.c_str(), "w");
    if (!f) {
        fprintf(stderr, "bench_core: cannot write %s\n", path.c_str());
        return 1;
    }
    fprintf(f, "{\"bench\":\"core\",\"config\":\"%s\",\"calls\":%d,\"unit\":\"ns\",\"timer_overhead_ns\":%.1f,\n",
            config, CALLS, timer.median);
    fprintf(f, " \"joints\":%d,\"sensors\":%d,\"coordinates\":%d,\n", n, cd_model_sensor_count(m),
            cd_model_coord_count(m));
    for (const Stat &s : stats)
        fprintf(f, " \"%s\":{\"median\":%.1f,\"p99\":%.1f,\"mean\":%.1f},\n", s.name.c_str(), s.median, s.p99,
                s.mean);
    fprintf(f, " \"ratio_extended_dense\":%.4f,\"ratio_classical_dense\":%.4f}\n", ratio, ratio_cl);
    fclose(f);
    printf("  written %s\n", path.c_str());
    cd_ws_free(ws);
    cd_model_free(m);
    return 0;
}
