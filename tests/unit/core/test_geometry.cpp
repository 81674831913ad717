/*
 * tests/unit/core/test_geometry.cpp - line/shape intersection.
 *
 * References: hand-computed entries for each primitive; the two independent
 * engines (closed form and libccd bisection) against each other on random
 * lines; convex meshes against an independent half-space clipping of the
 * same polytope; surface points with inward lines must come back as the
 * entry. Also owns the runner's allocation counter (alloc_count.h).
 */
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "core/geometry.hpp"
#include "tests/unit/core/alloc_count.h"

/* check.h defines a macro `fail`: include it after the C++ headers. */
#include <check.h>

#include "tests/common/alloc_hooks.h"

/* ---- allocation counter (whole runner) ---------------------------------- */

static std::atomic<long> g_allocs{0};

extern "C" long cd_test_alloc_count(void) { return g_allocs.load(std::memory_order_relaxed); }

#ifdef CD_TEST_SANITIZED
CD_TEST_ALLOC_HOOKS(g_allocs.fetch_add(1, std::memory_order_relaxed), (void)0)
#else
extern "C" {
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void *__libc_memalign(size_t, size_t);
}

extern "C" void *malloc(size_t n)
{
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    return __libc_malloc(n);
}
extern "C" void *calloc(size_t a, size_t b)
{
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    return __libc_calloc(a, b);
}
extern "C" void *realloc(void *p, size_t n)
{
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    return __libc_realloc(p, n);
}
extern "C" void *memalign(size_t al, size_t n)
{
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    return __libc_memalign(al, n);
}
extern "C" void *aligned_alloc(size_t al, size_t n)
{
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    return __libc_memalign(al, n);
}
extern "C" int posix_memalign(void **out, size_t al, size_t n)
{
    g_allocs.fetch_add(1, std::memory_order_relaxed);
    void *p = __libc_memalign(al, n);
    if (!p)
        return ENOMEM;
    *out = p;
    return 0;
}
#endif

/* ---- helpers ------------------------------------------------------------ */

using namespace cd::geom;

static cd_shape raw(cd_shape_kind k)
{
    cd_shape s;
    memset(&s, 0, sizeof s);
    s.kind = k;
    s.R[0] = s.R[4] = s.R[8] = 1.0;
    return s;
}

static Shape prep(const cd_shape &c)
{
    Shape s;
    char err[200];
    int rc = prepare_shape(c, &s, err, sizeof err);
    ck_assert_msg(rc == 0, "prepare_shape: %s", err);
    return s;
}

static Shape sphere(double r)
{
    cd_shape c = raw(CD_SHAPE_SPHERE);
    c.radius = r;
    return prep(c);
}
static Shape cylinder(double r, double len)
{
    cd_shape c = raw(CD_SHAPE_CYLINDER);
    c.radius = r;
    c.length = len;
    return prep(c);
}
static Shape capsule(double r, double len)
{
    cd_shape c = raw(CD_SHAPE_CAPSULE);
    c.radius = r;
    c.length = len;
    return prep(c);
}
static Shape box(double hx, double hy, double hz)
{
    cd_shape c = raw(CD_SHAPE_BOX);
    c.half[0] = hx;
    c.half[1] = hy;
    c.half[2] = hz;
    return prep(c);
}
static Shape mesh(const std::vector<double> &v)
{
    cd_shape c = raw(CD_SHAPE_MESH);
    c.vertices = v.data();
    c.nvertices = (int)(v.size() / 3);
    return prep(c);
}

static void expect_hit(const Shape &s, Vec3 o, Vec3 d, double in, double out, const char *what)
{
    d.normalize();
    Interval iv;
    ck_assert_msg(intersect_closed_form(s, o, d, &iv), "%s: closed form missed", what);
    ck_assert_msg(std::fabs(iv.in - in) < 1e-9 && std::fabs(iv.out - out) < 1e-9,
                  "%s: closed form [%.12f, %.12f], expected [%.12f, %.12f]", what, iv.in, iv.out,
                  in, out);
    Interval jv;
    ck_assert_msg(intersect_ccd(s, o, d, 1e-6, CcdAlgo::Mpr, &jv), "%s: ccd missed", what);
    ck_assert_msg(std::fabs(jv.in - in) < 1e-5 && std::fabs(jv.out - out) < 1e-5,
                  "%s: ccd [%.9f, %.9f], expected [%.9f, %.9f]", what, jv.in, jv.out, in, out);
}

static void expect_miss(const Shape &s, Vec3 o, Vec3 d, const char *what)
{
    d.normalize();
    Interval iv;
    ck_assert_msg(!intersect_closed_form(s, o, d, &iv), "%s: closed form hit [%g, %g]", what,
                  iv.in, iv.out);
    ck_assert_msg(!intersect_ccd(s, o, d, 1e-6, CcdAlgo::Mpr, &iv), "%s: ccd hit", what);
}

static const double T = kTouchTol;

/* ---- analytic cases ----------------------------------------------------- */

START_TEST(test_sphere_analytic)
{
    Shape s = sphere(0.1);
    expect_hit(s, Vec3(-1, 0, 0), Vec3(1, 0, 0), 0.9 - T, 1.1 + T, "sphere centre line");
    double r = 0.1 + T, c = std::sqrt(r * r - 0.06 * 0.06);
    expect_hit(s, Vec3(-1, 0.06, 0), Vec3(1, 0, 0), 1 - c, 1 + c, "sphere offset line");
    /* Backwards along the line: entry is still the smaller parameter. */
    expect_hit(s, Vec3(0.5, 0, 0), Vec3(-1, 0, 0), 0.4 - T, 0.6 + T, "sphere reverse");
    expect_miss(s, Vec3(-1, 0.1 + 3 * T, 0), Vec3(1, 0, 0), "sphere near miss");
    /* Exactly tangent: touches (inflated by kTouchTol) with a chord of
     * 2·sqrt(2 r T) ≈ 0.28 mm, centred on the tangent point. */
    Interval iv;
    ck_assert(intersect_closed_form(s, Vec3(-1, 0.1, 0), Vec3(1, 0, 0), &iv));
    ck_assert(std::fabs(0.5 * (iv.in + iv.out) - 1.0) < 1e-12);
    ck_assert(iv.out - iv.in < 3e-4);
}
END_TEST

START_TEST(test_cylinder_analytic)
{
    Shape s = cylinder(0.05, 0.2);
    expect_hit(s, Vec3(0, 0, -1), Vec3(0, 0, 1), 0.9 - T, 1.1 + T, "cylinder axial (caps)");
    expect_hit(s, Vec3(0.02, 0.01, 1), Vec3(0, 0, -1), 0.9 - T, 1.1 + T, "cylinder axial down");
    double r = 0.05 + T;
    expect_hit(s, Vec3(-1, 0, 0.05), Vec3(1, 0, 0), 1 - r, 1 + r, "cylinder side");
    double c = std::sqrt(r * r - 0.03 * 0.03);
    expect_hit(s, Vec3(-1, 0.03, -0.09), Vec3(1, 0, 0), 1 - c, 1 + c, "cylinder side chord");
    /* Diagonal through the rim: enters the side, leaves through the top cap.
     * Line (x, 0, z) with x = -1 + t/√2, z = -0.9 + ... chosen to pass the
     * centre: o = (-1, 0, -1), d = (1, 0, 1)/√2. Side x = -r at t = (1-r)√2;
     * cap z = -h at t = (1-h)√2; entry is the later: side (r < h). */
    double h = 0.1 + T, s2 = std::sqrt(2.0);
    expect_hit(s, Vec3(-1, 0, -1), Vec3(1, 0, 1), (1 - r) * s2, (1 + r) * s2, "cylinder diagonal");
    expect_miss(s, Vec3(-1, 0, 0.1 + 3 * T), Vec3(1, 0, 0), "cylinder above the cap");
    expect_miss(s, Vec3(0.05 + 3 * T, 0, -1), Vec3(0, 0, 1), "cylinder beside, axial");
    (void)h;
}
END_TEST

START_TEST(test_box_analytic)
{
    Shape s = box(0.1, 0.2, 0.3);
    expect_hit(s, Vec3(-1, 0.1, 0.1), Vec3(1, 0, 0), 0.9 - T, 1.1 + T, "box x");
    expect_hit(s, Vec3(0.05, -1, -0.2), Vec3(0, 1, 0), 0.8 - T, 1.2 + T, "box y");
    expect_hit(s, Vec3(0, 0, 2), Vec3(0, 0, -1), 1.7 - T, 2.3 + T, "box -z");
    /* Diagonal from the corner direction: enters x and y faces at
     * t = 0.9√2 and 0.8√2: later one wins. Leaves at min(1.1, 1.2)√2. */
    double s2 = std::sqrt(2.0);
    expect_hit(s, Vec3(-1, -1, 0), Vec3(1, 1, 0), (1 - 0.1 - T) * s2, (1 + 0.1 + T) * s2,
               "box diagonal");
    expect_miss(s, Vec3(-1, 0.2 + 3 * T, 0), Vec3(1, 0, 0), "box parallel outside face");
    expect_miss(s, Vec3(-1, -0.6, 0), Vec3(1, 1, 0), "box corner miss");
}
END_TEST

START_TEST(test_capsule_analytic)
{
    Shape s = capsule(0.05, 0.2);
    double r = 0.05 + T;
    expect_hit(s, Vec3(0, 0, -1), Vec3(0, 0, 1), 1 - 0.1 - r, 1 + 0.1 + r, "capsule axial");
    expect_hit(s, Vec3(-1, 0, 0.0), Vec3(1, 0, 0), 1 - r, 1 + r, "capsule side");
    double c = std::sqrt(r * r - 0.02 * 0.02);
    expect_hit(s, Vec3(-1, 0, 0.12), Vec3(1, 0, 0), 1 - c, 1 + c, "capsule through cap sphere");
    expect_miss(s, Vec3(-1, 0, 0.15 + 3 * T), Vec3(1, 0, 0), "capsule above");
}
END_TEST

/* ---- the two engines against each other --------------------------------- */

static Vec3 rand_unit(std::mt19937 &g)
{
    std::normal_distribution<double> n(0, 1);
    Vec3 v(n(g), n(g), n(g));
    return v.normalized();
}

/* Random point inside the shape (rejection in its bounding box). */
static Vec3 rand_inside(const Shape &s, std::mt19937 &g)
{
    std::uniform_real_distribution<double> u(-1, 1);
    double b = s.bound_radius;
    for (;;) {
        Vec3 x(u(g) * b, u(g) * b, u(g) * b);
        x += s.bound_center;
        if (contains(s, x, 0.0))
            return x;
    }
}

struct Agree {
    double max_in = 0, max_out = 0;
    int hits = 0, misses = 0, disagree = 0;
};

static void compare(const Shape &s, const Vec3 &o, const Vec3 &d, CcdAlgo algo, Agree *a,
                    const char *what)
{
    Interval cf, cc;
    bool h1 = intersect_closed_form(s, o, d, &cf);
    bool h2 = intersect_ccd(s, o, d, 1e-5, algo, &cc);
    if (h1 != h2) {
        /* Only lines that graze within the touch tolerance may differ; say
         * which and fail otherwise. */
        a->disagree++;
        ck_abort_msg("%s: closed form %s, ccd(%d) %s; o=(%g,%g,%g) d=(%g,%g,%g) cf=[%g,%g]", what,
                     h1 ? "hit" : "miss", (int)algo, h2 ? "hit" : "miss", o.x(), o.y(), o.z(),
                     d.x(), d.y(), d.z(), h1 ? cf.in : 0, h1 ? cf.out : 0);
    }
    if (!h1) {
        a->misses++;
        return;
    }
    a->hits++;
    a->max_in = std::max(a->max_in, std::fabs(cf.in - cc.in));
    a->max_out = std::max(a->max_out, std::fabs(cf.out - cc.out));
    ck_assert_msg(std::fabs(cf.in - cc.in) < 1e-4 && std::fabs(cf.out - cc.out) < 1e-4,
                  "%s: ccd(%d) [%.7f, %.7f] vs closed form [%.7f, %.7f]", what, (int)algo, cc.in,
                  cc.out, cf.in, cf.out);
}

static Shape random_primitive(int kind, std::mt19937 &g)
{
    std::uniform_real_distribution<double> u(0.01, 0.15);
    switch (kind) {
    case CD_SHAPE_SPHERE: return sphere(u(g));
    case CD_SHAPE_CYLINDER: return cylinder(u(g), 2 * u(g));
    case CD_SHAPE_BOX: return box(u(g), u(g), u(g));
    default: return capsule(u(g), 2 * u(g));
    }
}

START_TEST(test_engines_agree)
{
    static const char *names[] = {"sphere", "cylinder", "box", "capsule"};
    std::mt19937 g(1234 + _i);
    int kind = _i;
    /* GJK only on the polytope: libccd's GJK intersection test stops early
     * near curved boundaries (entries off by millimetres on spheres and
     * capsules, see geometry.hpp), so the libccd engine uses MPR. */
    for (int algo = kind == CD_SHAPE_BOX ? 0 : 1; algo < 2; algo++) {
        Agree a;
        for (int k = 0; k < 300; k++) {
            Shape s = random_primitive(kind, g);
            /* Lines through an interior point: always hits. */
            Vec3 x = rand_inside(s, g), d = rand_unit(g);
            compare(s, x - 0.7 * d, d, (CcdAlgo)algo, &a, names[kind]);
            /* Lines at a random distance from the centre, up to 1.5 bounding
             * radii: a mix of hits and misses. Lines within 1 µm of the
             * surface are left out: there the hit/miss decision rests on the
             * touch tolerance and libccd's own, which differ by design. */
            std::uniform_real_distribution<double> u(0, 1.5);
            Vec3 n = rand_unit(g), dd = rand_unit(g);
            Vec3 off = (n - n.dot(dd) * dd).normalized() * u(g) * s.bound_radius;
            Vec3 o = off - 0.5 * dd;
            Interval big;
            Shape fat = s, thin = s;
            fat.radius += 1e-6; fat.half += Vec3::Constant(1e-6); fat.half_length += 1e-6;
            thin.radius -= 1e-6; thin.half -= Vec3::Constant(1e-6); thin.half_length -= 1e-6;
            bool hf = intersect_closed_form(fat, o, dd, &big);
            bool ht = intersect_closed_form(thin, o, dd, &big);
            if (hf == ht)
                compare(s, o, dd, (CcdAlgo)algo, &a, names[kind]);
        }
        ck_assert_int_gt(a.hits, 300);
        ck_assert_int_gt(a.misses, 20);
        fprintf(stderr, "engines agree: %-8s %s: %d hits %d misses, max |Δin| %.2e m, |Δout| %.2e m\n",
                names[kind], algo ? "MPR" : "GJK", a.hits, a.misses, a.max_in, a.max_out);
    }
}
END_TEST

/* ---- convex meshes against half-space clipping --------------------------- */

/* Reference: a convex polytope as half-spaces n·x <= c. */
struct Plane {
    Vec3 n;
    double c;
};

static bool clip_planes(const std::vector<Plane> &P, const Vec3 &o, const Vec3 &d, double tol,
                        Interval *iv)
{
    double lo = -1e300, hi = 1e300;
    for (const Plane &p : P) {
        double nn = p.n.norm();
        double nd = p.n.dot(d) / nn, no = p.n.dot(o) / nn, c = p.c / nn + tol;
        if (std::fabs(nd) < 1e-15) {
            if (no > c)
                return false;
            continue;
        }
        double t = (c - no) / nd;
        if (nd > 0)
            hi = std::min(hi, t);
        else
            lo = std::max(lo, t);
    }
    if (lo > hi)
        return false;
    iv->in = lo;
    iv->out = hi;
    return true;
}

START_TEST(test_mesh_polytopes)
{
    std::mt19937 g(77);
    /* Octahedron |x|/a + |y|/b + |z|/c <= 1, tetrahedron, and a box. */
    const double a = 0.08, b = 0.05, c = 0.12;
    std::vector<double> octa = {a, 0, 0, -a, 0, 0, 0, b, 0, 0, -b, 0, 0, 0, c, 0, 0, -c};
    std::vector<Plane> octa_p;
    for (int sx = -1; sx <= 1; sx += 2)
        for (int sy = -1; sy <= 1; sy += 2)
            for (int sz = -1; sz <= 1; sz += 2)
                octa_p.push_back({Vec3(sx / a, sy / b, sz / c), 1.0});
    std::vector<Vec3> tv = {Vec3(0.1, 0, -0.03), Vec3(-0.05, 0.08, -0.03), Vec3(-0.05, -0.08, -0.03),
                            Vec3(0.0, 0.0, 0.11)};
    std::vector<double> tetra;
    for (auto &v : tv)
        tetra.insert(tetra.end(), {v.x(), v.y(), v.z()});
    std::vector<Plane> tetra_p;
    for (int k = 0; k < 4; k++) {
        Vec3 p0 = tv[(k + 1) % 4], p1 = tv[(k + 2) % 4], p2 = tv[(k + 3) % 4];
        Vec3 n = (p1 - p0).cross(p2 - p0);
        if (n.dot(tv[k] - p0) > 0)
            n = -n;
        tetra_p.push_back({n, n.dot(p0)});
    }
    const double hx = 0.04, hy = 0.07, hz = 0.02;
    std::vector<double> boxv;
    for (int k = 0; k < 8; k++)
        boxv.insert(boxv.end(), {(k & 1 ? hx : -hx), (k & 2 ? hy : -hy), (k & 4 ? hz : -hz)});
    std::vector<Plane> box_p = {{Vec3(1, 0, 0), hx}, {Vec3(-1, 0, 0), hx}, {Vec3(0, 1, 0), hy},
                                {Vec3(0, -1, 0), hy}, {Vec3(0, 0, 1), hz}, {Vec3(0, 0, -1), hz}};
    struct Case {
        const char *name;
        const std::vector<double> *v;
        const std::vector<Plane> *P;
    } cases[] = {{"octahedron", &octa, &octa_p}, {"tetrahedron", &tetra, &tetra_p},
                 {"box mesh", &boxv, &box_p}};
    for (const Case &cs : cases) {
        Shape s = mesh(*cs.v);
        ck_assert(s.engine == Engine::Ccd);
        double maxe = 0;
        int hits = 0, misses = 0;
        for (int k = 0; k < 300; k++) {
            std::uniform_real_distribution<double> u(0, 1.3);
            Vec3 n = rand_unit(g), dd = rand_unit(g);
            Vec3 o = s.bound_center + (n - n.dot(dd) * dd).normalized() * u(g) * s.bound_radius -
                     0.4 * dd;
            Interval ref, in_lo, in_hi, got;
            bool hr = clip_planes(*cs.P, o, dd, T, &ref);
            /* Skip lines within 1 µm of an edge of the hit/miss decision. */
            if (clip_planes(*cs.P, o, dd, T + 1e-6, &in_hi) !=
                clip_planes(*cs.P, o, dd, T - 1e-6, &in_lo))
                continue;
            for (int algo = 0; algo < 2; algo++) {
                bool hg = intersect_ccd(s, o, dd, 1e-5, (CcdAlgo)algo, &got);
                ck_assert_msg(hr == hg, "%s ccd(%d): %s vs reference %s", cs.name, algo,
                              hg ? "hit" : "miss", hr ? "hit" : "miss");
                if (hr) {
                    double e = std::max(std::fabs(got.in - ref.in), std::fabs(got.out - ref.out));
                    maxe = std::max(maxe, e);
                    ck_assert_msg(e < 1e-4, "%s ccd(%d): [%.7f %.7f] vs [%.7f %.7f]", cs.name,
                                  algo, got.in, got.out, ref.in, ref.out);
                }
            }
            hr ? hits++ : misses++;
        }
        ck_assert_int_gt(hits, 50);
        ck_assert_int_gt(misses, 20);
        fprintf(stderr, "mesh %-11s: %d hits %d misses vs half-spaces, max error %.2e m\n",
                cs.name, hits, misses, maxe);
    }
    /* The box mesh is the box: the closed form of the primitive agrees too. */
    Shape bm = mesh(boxv), bp = box(hx, hy, hz);
    for (int k = 0; k < 100; k++) {
        Vec3 x = rand_inside(bp, g), d = rand_unit(g);
        Interval p, q;
        ck_assert(intersect_closed_form(bp, x - 0.3 * d, d, &p));
        ck_assert(intersect_ccd(bm, x - 0.3 * d, d, 1e-5, CcdAlgo::Gjk, &q));
        ck_assert(std::fabs(p.in - q.in) < 1e-4 && std::fabs(p.out - q.out) < 1e-4);
    }
}
END_TEST

/* ---- surface points: the entry of an inward line is the point ------------ */

/* A point on the surface and its outward normal, uniformly over a primitive's
 * faces (area-weighted sampling is not needed: every face is visited). */
static void surface_point(const Shape &s, std::mt19937 &g, Vec3 *x, Vec3 *n)
{
    std::uniform_real_distribution<double> u(-1, 1);
    switch (s.kind) {
    case CD_SHAPE_SPHERE:
        *n = rand_unit(g);
        *x = *n * s.radius;
        return;
    case CD_SHAPE_CYLINDER: {
        if (u(g) < 0.2) { /* a cap */
            double sgn = u(g) < 0 ? -1 : 1, r = s.radius * std::sqrt(0.5 * (u(g) + 1)),
                   th = M_PI * u(g);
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
        if (u(g) < 0.3) { /* on a cap sphere */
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
        break;
    }
}

START_TEST(test_surface_entry)
{
    std::mt19937 g(99);
    double worst_cf = 0, worst_ccd = 0;
    for (int kind = 0; kind < 4; kind++) {
        for (int k = 0; k < 400; k++) {
            Shape s = random_primitive(kind, g);
            Vec3 x = Vec3::Zero(), n = Vec3::UnitZ();
            surface_point(s, g, &x, &n);
            /* Inward direction within 60° of -n. */
            Vec3 t = rand_unit(g);
            t = (t - t.dot(n) * n).normalized();
            double ang = (M_PI / 3) * std::uniform_real_distribution<double>(0, 1)(g);
            Vec3 d = (-std::cos(ang) * n + std::sin(ang) * t).normalized();
            Vec3 o = x - 0.25 * d; /* so the expected entry is near a = 0.25 */
            Interval cf, cc;
            ck_assert(intersect_closed_form(s, o, d, &cf));
            ck_assert(intersect_ccd(s, o, d, 1e-5, CcdAlgo::Mpr, &cc));
            double e1 = (o + cf.in * d - x).norm(), e2 = (o + cc.in * d - x).norm();
            worst_cf = std::max(worst_cf, e1);
            worst_ccd = std::max(worst_ccd, e2);
            /* kTouchTol inflation moves an entry by at most T / cos(60°). */
            ck_assert_msg(e1 < 2 * T + 1e-9, "kind %d: closed-form entry off by %g m", kind, e1);
            ck_assert_msg(e2 < 1e-4, "kind %d: ccd entry off by %g m", kind, e2);
        }
    }
    fprintf(stderr, "surface entries: closed form within %.2e m, ccd within %.2e m\n", worst_cf,
            worst_ccd);
}
END_TEST

START_TEST(test_prepare_rejects)
{
    Shape s;
    char err[200];
    cd_shape c = raw(CD_SHAPE_SPHERE);
    c.radius = -1;
    ck_assert_int_lt(prepare_shape(c, &s, err, sizeof err), 0);
    ck_assert_msg(strstr(err, "radius") != NULL, "%s", err);
    c = raw(CD_SHAPE_BOX);
    c.half[0] = 0.1;
    c.half[1] = NAN;
    c.half[2] = 0.1;
    ck_assert_int_lt(prepare_shape(c, &s, err, sizeof err), 0);
    ck_assert_msg(strstr(err, "half extents") != NULL, "%s", err);
    c = raw(CD_SHAPE_CYLINDER);
    c.radius = 0.1;
    c.length = 0.1;
    c.R[0] = 2.0;
    ck_assert_int_lt(prepare_shape(c, &s, err, sizeof err), 0);
    ck_assert_msg(strstr(err, "rotation") != NULL, "%s", err);
    c = raw(CD_SHAPE_MESH);
    ck_assert_int_lt(prepare_shape(c, &s, err, sizeof err), 0);
    ck_assert_msg(strstr(err, "no vertices") != NULL, "%s", err);
}
END_TEST

/* libccd's intersection tests and our bisection allocate nothing. */
START_TEST(test_ccd_no_alloc)
{
    std::mt19937 g(5);
    std::vector<Shape> shapes;
    for (int kind = 0; kind < 4; kind++)
        for (int k = 0; k < 5; k++)
            shapes.push_back(random_primitive(kind, g));
    std::vector<double> v;
    for (int k = 0; k < 40; k++) {
        Vec3 x = rand_unit(g) * 0.05;
        v.insert(v.end(), {x.x(), x.y(), x.z()});
    }
    shapes.push_back(mesh(v));
    std::vector<Vec3> os, ds;
    for (int k = 0; k < 200; k++) {
        ds.push_back(rand_unit(g));
        os.push_back(rand_unit(g) * 0.05 - 0.5 * ds.back());
    }
    long before = cd_test_alloc_count();
    int hits = 0;
    for (const Shape &s : shapes)
        for (size_t k = 0; k < os.size(); k++) {
            Interval iv;
            hits += intersect_ccd(s, os[k], ds[k], 1e-5, CcdAlgo::Gjk, &iv);
            hits += intersect_ccd(s, os[k], ds[k], 1e-5, CcdAlgo::Mpr, &iv);
            hits += intersect_closed_form(s, os[k], ds[k], &iv);
        }
    long after = cd_test_alloc_count();
    ck_assert_int_gt(hits, 100);
    ck_assert_msg(after == before, "%ld allocations during queries", after - before);
    /* The counter itself works: a known allocation moves it. */
    void *volatile p = malloc(16);
    ck_assert_int_gt(cd_test_alloc_count(), after);
    free(p);
}
END_TEST

extern "C" Suite *suite_geometry(void)
{
    Suite *s = suite_create("geometry");
    TCase *tc = tcase_create("primitives");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_sphere_analytic);
    tcase_add_test(tc, test_cylinder_analytic);
    tcase_add_test(tc, test_box_analytic);
    tcase_add_test(tc, test_capsule_analytic);
    tcase_add_loop_test(tc, test_engines_agree, 0, 4);
    tcase_add_test(tc, test_mesh_polytopes);
    tcase_add_test(tc, test_surface_entry);
    tcase_add_test(tc, test_prepare_rejects);
    tcase_add_test(tc, test_ccd_no_alloc);
    suite_add_tcase(s, tc);
    return s;
}
