// bench_localize: cost of contact localization on the reference rig.
//
//  - per shape kind: one line query by the closed form and by libccd (MPR
//    bisection at the configured tolerance; GJK for comparison), median and
//    p99 in ns, and the worst disagreement between the two in the same run;
//  - per contact: localize() on each segment with a contact on it;
//  - per tick: the whole contact step (isolation, detection, localization of
//    three simultaneous contacts, joint check), and the full cd_step with
//    the observer when core integrates the contact step;
//  - per contact on the published Panda's triangle meshes
//    (config/rig-published.yaml), against the same lines on the rig's
//    primitives.
//
//   bench_localize OUTDIR    prints the figures, writes OUTDIR/bench_localize.json
#include <algorithm>
#include "core/step_io.hpp"
#include <array>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "tests/unit/core/loc_test_util.h"
#include "tests/unit/core/published.h"

using namespace loctest;

namespace {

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

Stat summarize(const std::string &name, std::vector<double> t)
{
    std::sort(t.begin(), t.end());
    return Stat{name, t[t.size() / 2], t[std::min(t.size() - 1, (size_t)(t.size() * 0.99))]};
}

volatile double sink;

// Time f() in samples of `batch` calls; each sample is the mean per call.
template <class F> std::vector<double> time_batches(int samples, int batch, F f)
{
    std::vector<double> t;
    t.reserve(samples);
    for (int i = 0; i < 50; i++)
        f(i);
    for (int s = 0; s < samples; s++) {
        double t0 = now_ns();
        for (int b = 0; b < batch; b++)
            f(s * batch + b);
        t.push_back((now_ns() - t0) / batch);
    }
    return t;
}

cd_shape raw(cd_shape_kind k)
{
    cd_shape s;
    memset(&s, 0, sizeof s);
    s.kind = k;
    s.R[0] = s.R[4] = s.R[8] = 1.0;
    s.radius = 0.06;
    s.length = 0.14;
    s.half[0] = 0.05;
    s.half[1] = 0.03;
    s.half[2] = 0.08;
    return s;
}

// A pushing contact on a shape of `link`: point and force (base frame).
bool sample(const Rig &r, int link, double force, std::mt19937 &g, Vec3 *p, Vec3 *f)
{
    int s = cd_model_link_segment(r.m, link);
    std::vector<int> shapes = r.segment_shapes(s);
    for (int attempt = 0; attempt < 5000; attempt++) {
        int k = shapes[g() % shapes.size()];
        if (r.lm.shapes[k].link != link)
            continue;
        Vec3 xs, ns;
        surface_point(r.lm.shapes[k], g, &xs, &ns);
        Pose S = r.shape_pose(k);
        Vec3 pp = S.R * xs + S.p, n = S.R * ns;
        if (r.inside(shapes, pp, 5e-4, nullptr, k))
            continue;
        double a;
        int kk;
        if (r.march_entry(shapes, pp, -n, -1.2, -1e-3, 1e-3, &a, &kk) || r.inside(shapes, pp + 1.2 * n, 0))
            continue;
        *p = pp;
        *f = -force * n;
        return true;
    }
    return false;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_localize OUTDIR\n");
        return 2;
    }
    Rig r;
    if (!r.load()) {
        fprintf(stderr, "bench_localize: %s\n", r.err);
        return 1;
    }
    const double tol = r.lm.cfg.ccd_tolerance;
    std::vector<Stat> stats;
    std::vector<std::pair<std::string, double>> extra;
    std::mt19937 g(42);

    // ---- per shape kind ------------------------------------------------------
    const char *kind_names[] = {"sphere", "cylinder", "box", "capsule"};
    for (int kind = 0; kind < 4; kind++) {
        cd::geom::Shape sh;
        char err[200];
        cd::geom::prepare_shape(raw((cd_shape_kind)kind), &sh, err, sizeof err);
        const int N = 2048;
        std::vector<Vec3> o(N), d(N);
        for (int i = 0; i < N; i++) {
            d[i] = rand_unit(g);
            o[i] = rand_unit(g) * 0.05 - 0.4 * d[i];
        }
        double worst = 0;
        for (int i = 0; i < N; i++) {
            cd::geom::Interval a, b;
            bool h1 = cd::geom::intersect_closed_form(sh, o[i], d[i], &a);
            bool h2 = cd::geom::intersect_ccd(sh, o[i], d[i], tol, cd::geom::CcdAlgo::Mpr, &b);
            if (h1 && h2)
                worst = std::max(worst, std::max(std::fabs(a.in - b.in), std::fabs(a.out - b.out)));
        }
        extra.push_back({std::string("max_disagreement_m_") + kind_names[kind], worst});
        stats.push_back(summarize(std::string("closed_form_") + kind_names[kind] + "_ns",
                                  time_batches(2000, 32, [&](int i) {
                                      cd::geom::Interval iv;
                                      sink = cd::geom::intersect_closed_form(sh, o[i % N], d[i % N], &iv) ? iv.in : 0;
                                  })));
        stats.push_back(summarize(std::string("ccd_mpr_") + kind_names[kind] + "_ns",
                                  time_batches(400, 4, [&](int i) {
                                      cd::geom::Interval iv;
                                      sink = cd::geom::intersect_ccd(sh, o[i % N], d[i % N], tol,
                                                                     cd::geom::CcdAlgo::Mpr, &iv) ? iv.in : 0;
                                  })));
        stats.push_back(summarize(std::string("ccd_gjk_") + kind_names[kind] + "_ns",
                                  time_batches(400, 4, [&](int i) {
                                      cd::geom::Interval iv;
                                      sink = cd::geom::intersect_ccd(sh, o[i % N], d[i % N], tol,
                                                                     cd::geom::CcdAlgo::Gjk, &iv) ? iv.in : 0;
                                  })));
    }

    // ---- per contact, on the rig --------------------------------------------
    r.pose(kQ[0]);
    struct C {
        const char *link;
        double force;
        Vec3 p, f;
        int seg;
    } cs[] = {{"panda_link3", 30, {}, {}, -1}, {"ui_handle", 15, {}, {}, -1}, {"panda_hand", 20, {}, {}, -1}};
    for (C &c : cs) {
        int link = r.link_index(c.link);
        c.seg = cd_model_link_segment(r.m, link);
        if (!sample(r, link, c.force, g, &c.p, &c.f)) {
            fprintf(stderr, "bench_localize: no contact sample on %s\n", c.link);
            return 1;
        }
    }
    cd::loc::Model ccd_model = r.lm;
    for (auto &s : ccd_model.shapes)
        s.engine = cd::geom::Engine::Ccd;
    for (C &c : cs) {
        double w[6];
        point_wrench(c.p, c.f, w);
        for (int e = 0; e < 2; e++) {
            const cd::loc::Model &lm = e ? ccd_model : r.lm;
            cd_contact out;
            std::string name = std::string("localize_") + cd_model_segment_name(r.m, c.seg) + "_" + c.link +
                               (e ? "_ccd" : "_auto") + "_ns";
            stats.push_back(summarize(name, time_batches(5000, 1, [&](int) {
                                          cd::loc::localize(lm, c.seg, w, r.nodes(), &out);
                                          sink = out.point[0];
                                      })));
        }
    }

    // ---- per tick: three contacts --------------------------------------------
    double res[CD_MAX_SENSORS][6] = {}, tau[kMaxJoints] = {};
    for (C &c : cs) {
        double w[6];
        point_wrench(c.p, c.f, w);
        for (int s = c.seg; s >= 0; s = cd_model_sensor_parent(r.m, s))
            for (int i = 0; i < 6; i++)
                res[s][i] += w[i];
        double tj[kMaxJoints];
        cd::loc::joint_torques(r.lm, r.nodes(), r.link_index(c.link), w, tj);
        for (int j = 0; j < cd_model_joint_count(r.m); j++)
            tau[j] += tj[j];
    }
    for (int e = 0; e < 2; e++) {
        const cd::loc::Model &lm = e ? ccd_model : r.lm;
        cd::loc::State st;
        cd::loc::init(&st, lm);
        cd_contacts out;
        for (int t = 0; t < 100; t++)
            cd::loc::step(lm, &st, res, tau, r.nodes(), &out);
        int located = 0;
        for (int s = 0; s < out.nsegments; s++)
            located += (out.contact[s].flags & CD_CONTACT_LOCALIZED) != 0;
        if (located != 3) {
            fprintf(stderr, "bench_localize: %d of 3 contacts localized\n", located);
            return 1;
        }
        stats.push_back(summarize(e ? "contact_step_3_contacts_ccd_ns" : "contact_step_3_contacts_ns",
                                  time_batches(20000, 1, [&](int) {
                                      cd::loc::step(lm, &st, res, tau, r.nodes(), &out);
                                      sink = out.contact[0].point[0];
                                  })));
    }

    // ---- per tick: the whole cd_step (observer + contact step) ---------------
    // The rig at rest with the same three contacts: static joint torques and
    // F/T readings (τ̄ = n̄ − τ̄_ext), so the observer's residuals converge to
    // the contact wrenches and the step localizes all three every tick.
    {
        const cd_model &M = *r.m;
        double qd0[kMaxJoints] = {}, nbar[kMaxCoords];
        cd_nbar(r.m, r.ws, kQ[0], qd0, nbar);
        r.pose(kQ[0]);
        double ext[CD_MAX_SENSORS][6] = {};
        for (C &c : cs) {
            double w[6];
            point_wrench(c.p, c.f, w);
            for (int s = c.seg; s >= 0; s = cd_model_sensor_parent(r.m, s))
                for (int i = 0; i < 6; i++)
                    ext[s][i] += w[i];
        }
        cd::StepInput with(7), without(7);
        memset(&with, 0, sizeof with);
        for (int j = 0; j < cd_model_joint_count(r.m); j++) {
            with.q[j] = kQ[0][j];
            with.tau[j] = nbar[j] - tau[j];
        }
        without = with;
        for (int j = 0; j < cd_model_joint_count(r.m); j++)
            without.tau[j] = nbar[j];
        for (int s = 0; s < cd_model_sensor_count(r.m); s++) {
            const cd::Sensor &S = M.sensors[s];
            const Pose &X = r.nodes()[S.node];
            Vec3 fB(ext[s][0], ext[s][1], ext[s][2]), mB(ext[s][3], ext[s][4], ext[s][5]);
            Vec3 fs = X.R.transpose() * fB, ms = X.R.transpose() * (mB - X.p.cross(fB));
            Vec3 tf0(nbar[S.coord], nbar[S.coord + 1], nbar[S.coord + 2]);
            Vec3 tm0(nbar[S.coord + 3], nbar[S.coord + 4], nbar[S.coord + 5]);
            Vec3 rf = S.R_dev.transpose() * (tf0 - fs) / S.sign, rm = S.R_dev.transpose() * (tm0 - ms) / S.sign;
            Vec3 rf0 = S.R_dev.transpose() * tf0 / S.sign, rm0 = S.R_dev.transpose() * tm0 / S.sign;
            for (int i = 0; i < 3; i++) {
                with.wrench[s][i] = rf[i];
                with.wrench[s][3 + i] = rm[i];
                without.wrench[s][i] = rf0[i];
                without.wrench[s][3 + i] = rm0[i];
            }
        }
        with.dt = without.dt = 1.0 / 8000;
        for (int e = 0; e < 2; e++) {
            const cd_input &in = e ? without : with;
            cd_observer_reset(r.ws);
            cd::StepOutput out(7);
            for (int t = 0; t < 4800; t++)
                cd_step(r.m, r.ws, &in, &out);
            if (e == 0 && out.contacts.nactive != 3) {
                fprintf(stderr, "bench_localize: cd_step found %d of 3 contacts\n", out.contacts.nactive);
                return 1;
            }
            stats.push_back(summarize(e ? "cd_step_no_contact_ns" : "cd_step_3_contacts_ns",
                                      time_batches(20000, 1, [&](int) {
                                          cd_step(r.m, r.ws, &in, &out);
                                          sink = out.contacts.contact[0].point[0];
                                      })));
        }
    }

    // ---- the published Panda's collision meshes ------------------------------
    // config/rig-published.yaml: the same rig on the Panda's own triangle
    // meshes. Contacts: pushes into random surface points of the base
    // segment's mesh links (a random triangle, a random point in it, up to
    // 50 degrees off the inward normal), each localized by the BVH path;
    // the same set against the rig's primitives for the ratio.
    published_env();
    Rig pr;
    if (!pr.load("config/rig-published.yaml")) {
        fprintf(stderr, "bench_localize: config/rig-published.yaml: %s\n", pr.err);
        return 1;
    }
    pr.pose(kQ[0]);
    {
        const int seg = 0;
        std::vector<std::array<double, 6>> ws;
        std::vector<int> tri_total;
        std::uniform_real_distribution<double> u(0, 1);
        int ntri = 0;
        for (const cd::geom::Shape &sh : pr.lm.shapes)
            if (sh.bvh && cd_model_link_segment(pr.m, sh.link) == seg)
                ntri += sh.bvh->ntriangles();
        for (int attempt = 0; attempt < 20000 && ws.size() < 512; attempt++) {
            int k = (int)(u(g) * pr.lm.shapes.size()) % (int)pr.lm.shapes.size();
            const cd::geom::Shape &sh = pr.lm.shapes[k];
            if (!sh.bvh || cd_model_link_segment(pr.m, sh.link) != seg)
                continue;
            int ns;
            const cd_shape *raw_shapes = cd_model_shapes(pr.m, &ns);
            const cd_shape *cs_ = nullptr;
            for (int i = 0; i < ns; i++)
                if (raw_shapes[i].vertices == sh.vertices)
                    cs_ = &raw_shapes[i];
            int t = (int)(u(g) * cs_->ntriangles) % cs_->ntriangles;
            Vec3 A(cs_->vertices + 3 * cs_->triangles[3 * t]), B(cs_->vertices + 3 * cs_->triangles[3 * t + 1]),
                C(cs_->vertices + 3 * cs_->triangles[3 * t + 2]);
            double a = u(g), b = u(g);
            if (a + b > 1) {
                a = 1 - a;
                b = 1 - b;
            }
            Vec3 xs = A + a * (B - A) + b * (C - A), ns_ = (B - A).cross(C - A).normalized();
            Pose S = pr.shape_pose(k);
            Vec3 x = S.R * xs + S.p, n = S.R * ns_;
            Vec3 tv = rand_unit(g);
            tv = (tv - tv.dot(n) * n).normalized();
            double ang = 0.87 * u(g);
            Vec3 f = 20.0 * (-std::cos(ang) * n + std::sin(ang) * tv);
            double w[6];
            point_wrench(x, f, w);
            cd_contact out;
            cd::loc::localize(pr.lm, seg, w, pr.nodes(), &out);
            if (!(out.flags & CD_CONTACT_LOCALIZED))
                continue;
            std::array<double, 6> wa;
            for (int i = 0; i < 6; i++)
                wa[i] = w[i];
            ws.push_back(wa);
        }
        if (ws.size() < 64) {
            fprintf(stderr, "bench_localize: only %zu contacts sampled on the Panda meshes\n", ws.size());
            return 1;
        }
        extra.push_back({"panda_mesh_triangles_base_segment", (double)ntri});
        extra.push_back({"panda_mesh_contacts_sampled", (double)ws.size()});
        stats.push_back(summarize("localize_panda_meshes_per_contact_ns", time_batches(20000, 1, [&](int i) {
                                      cd_contact out;
                                      cd::loc::localize(pr.lm, seg, ws[i % ws.size()].data(), pr.nodes(), &out);
                                      sink = out.point[0];
                                  })));
        stats.push_back(summarize("localize_same_lines_rig_primitives_ns", time_batches(20000, 1, [&](int i) {
                                      cd_contact out;
                                      cd::loc::localize(r.lm, seg, ws[i % ws.size()].data(), r.nodes(), &out);
                                      sink = out.point[0];
                                  })));
    }

    // ---- print and write -----------------------------------------------------
    printf("bench_localize (reference rig, libccd tolerance %.1e m)\n", tol);
    printf("  %-48s %10s %10s\n", "stage", "median", "p99");
    for (const Stat &s : stats)
        printf("  %-48s %10.0f %10.0f\n", s.name.c_str(), s.median, s.p99);
    for (auto &e : extra)
        printf("  %-48s %10.2e\n", e.first.c_str(), e.second);
    std::string path = std::string(argv[1]) + "/bench_localize.json";
    FILE *f = fopen(path.c_str(), "w");
    if (!f) {
        perror(path.c_str());
        return 1;
    }
    fprintf(f, "{\n  \"ccd_tolerance_m\": %g,\n", tol);
    for (auto &e : extra)
        fprintf(f, "  \"%s\": %g,\n", e.first.c_str(), e.second);
    for (size_t i = 0; i < stats.size(); i++)
        fprintf(f, "  \"%s\": {\"median\": %.1f, \"p99\": %.1f}%s\n", stats[i].name.c_str(), stats[i].median,
                stats[i].p99, i + 1 < stats.size() ? "," : "");
    fprintf(f, "}\n");
    fclose(f);
    printf("  written %s\n", path.c_str());
    return 0;
}
