/*
 * tests/unit/core/loc_test_util.h - shared helpers of the localization
 * tests: the reference rig at a configuration, shapes in the base frame,
 * surface sampling, and an independent first-entry reference that marches
 * along a line with point-inside tests only (no line intersection code).
 */
#ifndef CONTACTD_TEST_LOC_UTIL_H
#define CONTACTD_TEST_LOC_UTIL_H

#include <cmath>
#include <random>
#include <vector>

#include "core/contactd_core.h"
#include "core/dynamics.hpp"
#include "core/geometry.hpp"
#include "core/localize.hpp"

// Stack arrays of the tests (their rigs have fewer joints; the core has no bound).
static constexpr int kMaxJoints = 64, kMaxCoords = kMaxJoints + 6 * CD_MAX_SENSORS;

namespace loctest {

using cd::Pose;
using cd::geom::Mat3;
using cd::geom::Shape;
using cd::geom::Vec3;

inline Vec3 rand_unit(std::mt19937 &g)
{
    std::normal_distribution<double> n(0, 1);
    Vec3 v(n(g), n(g), n(g));
    return v.normalized();
}

/* A point on a primitive's surface and its outward normal (shape frame). */
inline void surface_point(const Shape &s, std::mt19937 &g, Vec3 *x, Vec3 *n)
{
    std::uniform_real_distribution<double> u(-1, 1);
    switch (s.kind) {
    case CD_SHAPE_SPHERE:
        *n = rand_unit(g);
        *x = *n * s.radius;
        return;
    case CD_SHAPE_CYLINDER: {
        double cap_area = 2 * M_PI * s.radius * s.radius, side = 2 * M_PI * s.radius * 2 * s.half_length;
        if (0.5 * (u(g) + 1) < cap_area / (cap_area + side)) {
            double sgn = u(g) < 0 ? -1 : 1, r = s.radius * std::sqrt(0.5 * (u(g) + 1)), th = M_PI * u(g);
            *x = Vec3(r * std::cos(th), r * std::sin(th), sgn * s.half_length);
            *n = Vec3(0, 0, sgn);
        } else {
            double th = M_PI * u(g);
            *n = Vec3(std::cos(th), std::sin(th), 0);
            *x = *n * s.radius + Vec3(0, 0, u(g) * s.half_length);
        }
        return;
    }
    case CD_SHAPE_BOX: {
        int ax = (int)((u(g) + 1) * 1.5) % 3;
        double sgn = u(g) < 0 ? -1 : 1;
        Vec3 p(u(g) * s.half.x(), u(g) * s.half.y(), u(g) * s.half.z());
        p[ax] = sgn * s.half[ax];
        *x = p;
        *n = Vec3::Zero();
        (*n)[ax] = sgn;
        return;
    }
    case CD_SHAPE_CAPSULE: {
        Vec3 m = rand_unit(g);
        double z = u(g) * s.half_length;
        if (u(g) < 0.3) {
            z = m.z() >= 0 ? s.half_length : -s.half_length;
        } else {
            m.z() = 0;
            m.normalize();
        }
        *n = m;
        *x = Vec3(0, 0, z) + m * s.radius;
        return;
    }
    default:
        *x = Vec3::Zero();
        *n = Vec3::UnitZ();
        return;
    }
}

/* The reference rig loaded, with a workspace and the localization model. */
struct Rig {
    cd_model *m = nullptr;
    cd_ws *ws = nullptr;
    cd::loc::Model lm;
    char err[512] = "";

    bool load(const char *path = "config/rig.yaml")
    {
        if (cd_model_load(path, &m, err, sizeof err) != 0)
            return false;
        ws = cd_ws_new(m);
        return ws && cd::loc::build_from_model(*m, &lm, err, sizeof err) == 0;
    }
    ~Rig()
    {
        cd_ws_free(ws);
        cd_model_free(m);
    }
    void pose(const double *q)
    {
        double qd[kMaxJoints] = {};
        cd::kinematics(*m, *ws, q, qd);
    }
    cd::loc::PoseSource nodes() const
    {
        return {reinterpret_cast<const unsigned char *>(&ws->ns[0].X0), sizeof(cd::NodeState)};
    }
    Pose link_pose(int l) const
    {
        const Pose &X = nodes()[lm.link_node[l]];
        return X * lm.link_in_node[l];
    }
    /* Shape k (index into lm.shapes) in the base frame. */
    Pose shape_pose(int k) const
    {
        const Shape &s = lm.shapes[k];
        Pose S;
        S.R = s.R;
        S.p = s.p;
        return link_pose(s.link) * S;
    }
    int link_index(const char *name) const { return cd_model_link_index(m, name); }
    int segment_index(const char *name) const
    {
        for (int s = 0; s < cd_model_segment_count(m); s++)
            if (std::string(cd_model_segment_name(m, s)) == name)
                return s;
        return -1;
    }
    /* Shapes (indices into lm.shapes) of segment s. */
    std::vector<int> segment_shapes(int s) const
    {
        std::vector<int> v;
        for (int li = lm.seg_first[s]; li < lm.seg_first[s] + lm.seg_count[s]; li++)
            for (int k = 0; k < lm.links[li].nshapes; k++)
                v.push_back(lm.links[li].first_shape + k);
        return v;
    }
    /* Whether base point x is inside any of the shapes (inflated by tol);
     * *which receives the first such shape. */
    bool inside(const std::vector<int> &shapes, const Vec3 &x, double tol, int *which = nullptr,
                int skip = -1) const
    {
        for (int k : shapes) {
            if (k == skip)
                continue;
            Pose S = shape_pose(k);
            if (cd::geom::contains(lm.shapes[k], S.R.transpose() * (x - S.p), tol)) {
                if (which)
                    *which = k;
                return true;
            }
        }
        return false;
    }
    /* Independent first entry of the line x + a·d into the segment's shapes
     * for a in [a0, a1]: march in `step` with point tests, then bisect the
     * first inside sample against the previous outside one. Returns false
     * when no sample is inside. */
    bool march_entry(const std::vector<int> &shapes, const Vec3 &x, const Vec3 &d, double a0, double a1,
                     double step, double *a_entry, int *shape) const
    {
        double prev = a0;
        if (inside(shapes, x + a0 * d, 0.0))
            return false; /* must start outside */
        for (double a = a0 + step; a <= a1; a += step) {
            int k;
            if (inside(shapes, x + a * d, 0.0, &k)) {
                double lo = prev, hi = a;
                while (hi - lo > 1e-7) {
                    double mid = 0.5 * (lo + hi);
                    if (inside(shapes, x + mid * d, 0.0, &k))
                        hi = mid;
                    else
                        lo = mid;
                }
                inside(shapes, x + hi * d, 0.0, &k);
                *a_entry = hi;
                *shape = k;
                return true;
            }
            prev = a;
        }
        return false;
    }
};

/* Wrench [f; m about the base origin] of force f at point p (base frame). */
inline void point_wrench(const Vec3 &p, const Vec3 &f, double w[6])
{
    Vec3 m = p.cross(f);
    for (int i = 0; i < 3; i++) {
        w[i] = f[i];
        w[3 + i] = m[i];
    }
}

/* Two configurations of the arm: the usual ready pose and a twisted one. */
static const double kQ[2][7] = {{0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785},
                                {0.6, 0.3, -0.5, -1.8, 0.9, 2.2, -1.1}};

} // namespace loctest

#endif
