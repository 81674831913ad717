// bench_pinocchio: the extended observer step against the same joint
// quantities computed with Pinocchio, a general-purpose rigid-body library,
// in one process on the same model: CRBA M, the full Coriolis matrix and
// gravity, then p = M q̇ and n = g − Cᵀq̇. Pinocchio's RNEA (Cq̇ + g, one O(n)
// pass) is timed as well, for scale.
//
// The Pinocchio model is built from the core's own tree (real joints, with the
// sensor nodes' and merged links' inertias appended to their joints), and its
// M and n are compared with the core's before timing.
//
//   bench_pinocchio OUTDIR     prints the figures, writes OUTDIR/bench_pinocchio.json
#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"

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
    double median, p99;
};

Stat summarize(const std::string &name, std::vector<double> &t)
{
    std::sort(t.begin(), t.end());
    return Stat{name, t[t.size() / 2], t[(size_t)(t.size() * 0.99)]};
}

pinocchio::SE3 se3(const cd::Pose &X) { return pinocchio::SE3(X.R, X.p); }

// Pinocchio model of the core's tree: one Pinocchio joint per real joint; a
// sensor node rides on its nearest real-joint ancestor.
pinocchio::Model to_pinocchio(const cd_model &m, std::vector<int> &coord_of_joint)
{
    pinocchio::Model pm;
    pm.gravity.linear(m.gravity);
    const int N = (int)m.nodes.size();
    std::vector<int> pid(N, 0);
    std::vector<cd::Pose> off(N);
    for (int k = 1; k < N; k++) {
        const cd::Node &nd = m.nodes[k];
        cd::Pose place = off[nd.parent] * nd.X_tree;
        if (nd.joint >= 0) {
            pinocchio::JointIndex j;
            if (nd.kind == cd::NodeKind::Prismatic)
                j = pm.addJoint(pid[nd.parent], pinocchio::JointModelPrismaticUnaligned(nd.axis), se3(place),
                                m.joint_names[nd.joint]);
            else if (nd.axis_z)
                j = pm.addJoint(pid[nd.parent], pinocchio::JointModelRZ(), se3(place), m.joint_names[nd.joint]);
            else
                j = pm.addJoint(pid[nd.parent], pinocchio::JointModelRevoluteUnaligned(nd.axis), se3(place),
                                m.joint_names[nd.joint]);
            pid[k] = (int)j;
            off[k] = cd::Pose();
            coord_of_joint.push_back(nd.joint);
        } else {
            pid[k] = pid[nd.parent];
            off[k] = place;
        }
        const cd::Inertia &I = nd.inertia;
        if (pid[k] > 0 && I.m > 0) {
            cd::Vec3 c = I.mc / I.m;
            cd::Mat3 Ic = I.IO - I.m * (c.squaredNorm() * cd::Mat3::Identity() - c * c.transpose());
            pm.appendBodyToJoint(pid[k], pinocchio::Inertia(I.m, c, Ic), se3(off[k]));
        }
    }
    return pm;
}

volatile double sink;

} // namespace

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_pinocchio OUTDIR\n");
        return 2;
    }
    const char *config = "config/rig.yaml";
    cd_model *m;
    char err[1024];
    if (cd_model_load(config, &m, err, sizeof err)) {
        fprintf(stderr, "bench_pinocchio: %s\n", err);
        return 1;
    }
    cd_ws *ws = cd_ws_new(m);
    const int n = cd_model_joint_count(m);
    std::vector<int> coord;
    pinocchio::Model pm = to_pinocchio(*m, coord);
    pinocchio::Data pd(pm);
    if (pm.nv != n) {
        fprintf(stderr, "bench_pinocchio: model has %d dof, core %d\n", (int)pm.nv, n);
        return 1;
    }

    cd::StepInput in(m);
    cd::StepOutput out(m);
    in.dt = 1.0 / 8000;
    const double q0[7] = {0.1, -0.4, 0.2, -2.0, 0.3, 1.7, 0.5};
    for (int j = 0; j < n; j++) {
        in.q[j] = q0[j % 7];
        in.qd[j] = 0.3 - 0.1 * j;
        in.tau[j] = 1.0;
    }
    Eigen::VectorXd q(n), v(n), zero = Eigen::VectorXd::Zero(n), p(n), nn(n);
    for (int i = 0; i < n; i++) {   // Pinocchio's order is the tree's
        q[i] = in.q[coord[i]];
        v[i] = in.qd[coord[i]];
    }

    // The two models agree before anything is timed.
    std::vector<double> M(n * n), nbar(cd_model_coord_count(m));
    cd_mass_matrix(m, ws, in.q, M.data());
    cd_nbar(m, ws, in.q, in.qd, nbar.data());
    pinocchio::crba(pm, pd, q);
    pd.M.triangularView<Eigen::StrictlyLower>() = pd.M.transpose().triangularView<Eigen::StrictlyLower>();
    pinocchio::computeCoriolisMatrix(pm, pd, q, v);
    pinocchio::computeGeneralizedGravity(pm, pd, q);
    Eigen::VectorXd npin = pd.g - pd.C.transpose() * v;
    double dM = 0, dn = 0;
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            dM = std::max(dM, std::fabs(pd.M(i, j) - M[coord[i] * n + coord[j]]));
        dn = std::max(dn, std::fabs(npin[i] - nbar[coord[i]]));
    }

    std::vector<double> t(CALLS);
    std::vector<Stat> stats;
    for (int k = 0; k < WARM; k++)
        cd::observer_step(m, ws, &in, &out);
    for (int k = 0; k < CALLS; k++) {
        in.q[0] = q0[0] + 1e-5 * (k % 100);
        double a = now_ns();
        cd::observer_step(m, ws, &in, &out);
        t[k] = now_ns() - a;
    }
    sink = out.r_joint[0];
    stats.push_back(summarize("contactd_extended_step", t));

    auto dense = [&]() {
        pinocchio::crba(pm, pd, q);
        pd.M.triangularView<Eigen::StrictlyLower>() = pd.M.transpose().triangularView<Eigen::StrictlyLower>();
        pinocchio::computeCoriolisMatrix(pm, pd, q, v);
        pinocchio::computeGeneralizedGravity(pm, pd, q);
        p.noalias() = pd.M * v;
        nn = pd.g;
        nn.noalias() -= pd.C.transpose() * v;
    };
    for (int k = 0; k < WARM; k++)
        dense();
    for (int k = 0; k < CALLS; k++) {
        q[0] = q0[0] + 1e-5 * (k % 100);
        double a = now_ns();
        dense();
        t[k] = now_ns() - a;
    }
    sink = p[0] + nn[0];
    stats.push_back(summarize("pinocchio_dense", t));

    for (int k = 0; k < WARM; k++)
        pinocchio::rnea(pm, pd, q, v, zero);
    for (int k = 0; k < CALLS; k++) {
        q[0] = q0[0] + 1e-5 * (k % 100);
        double a = now_ns();
        pinocchio::rnea(pm, pd, q, v, zero);
        t[k] = now_ns() - a;
    }
    sink = pd.tau[0];
    stats.push_back(summarize("pinocchio_rnea", t));

    printf("contactd vs Pinocchio %d.%d.%d, reference rig, %d warm calls each (ns per call)\n",
           PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION, CALLS);
    printf("  models agree: max |dM| %.1e, max |dn| %.1e\n", dM, dn);
    for (const Stat &s : stats)
        printf("  %-24s median %7.0f   p99 %7.0f\n", s.name.c_str(), s.median, s.p99);
    double ratio = stats[0].median / stats[1].median;
    printf("  contactd extended observer step (25 coordinates) / Pinocchio dense route (7 joints): %.3f\n", ratio);
    printf("  contactd extended step / Pinocchio RNEA: %.3f\n", stats[0].median / stats[2].median);

    std::string path = std::string(argv[1]) + "/bench_pinocchio.json";
    FILE *f = fopen(path.c_str(), "w");
    if (!f) {
        fprintf(stderr, "bench_pinocchio: cannot write %s\n", path.c_str());
        return 1;
    }
    fprintf(f, "{\"bench\":\"pinocchio\",\"config\":\"%s\",\"calls\":%d,\"unit\":\"ns\",\"pinocchio\":\"%d.%d.%d\",\n",
            config, CALLS, PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION);
    fprintf(f, " \"max_dM\":%.3g,\"max_dn\":%.3g,\n", dM, dn);
    for (const Stat &s : stats)
        fprintf(f, " \"%s\":{\"median\":%.1f,\"p99\":%.1f},\n", s.name.c_str(), s.median, s.p99);
    fprintf(f, " \"ratio_extended_pinocchio_dense\":%.4f,\"ratio_extended_pinocchio_rnea\":%.4f}\n", ratio,
            stats[0].median / stats[2].median);
    fclose(f);
    printf("  written %s\n", path.c_str());
    cd_ws_free(ws);
    cd_model_free(m);
    return dM < 1e-9 && dn < 1e-9 ? 0 : 1;
}
