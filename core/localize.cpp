/*
 * core/localize.cpp - contact localization, the joint check, and the
 * per-tick pipeline (see localize.hpp and contact.h).
 */
#include "core/localize.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "core/contact_check.hpp"
#include "core/isolation.hpp"

namespace cd {
namespace loc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Pose link_pose(const PoseSource &nodes, int node, const Pose &in_node)
{
    const Pose &X = nodes[node];
    Pose P;
    P.R.noalias() = X.R * in_node.R;
    P.p.noalias() = X.R * in_node.p;
    P.p += X.p;
    return P;
}

int failf(char *err, size_t errlen, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
int failf(char *err, size_t errlen, const char *fmt, ...)
{
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return -EINVAL;
}

bool is_ancestor_or_self(const std::vector<int> &parent, int a, int k)
{
    while (k >= 0) {
        if (k == a)
            return true;
        k = parent[k];
    }
    return false;
}

/* One line/shape interval found during a query. */
struct Hit {
    double in, out, first_out; /* see geom::Interval */
    int lg; /* index into Model::links */
};

/* A shape the shifted lines of the probe may reach: the line and the two
 * shift directions in its frame. */
struct Probe {
    Vec3 os, ds, us, vs;
    int k;
};
constexpr int kMaxProbe = 64;
/* The probe looks for a shifted entry up to this many probe spreads beyond
 * the entry; further on it counts as a jump (reported as spread inf). */
constexpr double kProbeWindow = 2.0;

} // namespace

int build(const Desc &d, const cd_contact_config &cfg, Model *out, char *err, size_t errlen)
{
    Model m;
    m.cfg = cfg;
    m.nnodes = d.nnodes;
    m.nlinks = d.nlinks;
    m.nsegments = d.nsegments;
    m.njoints = d.njoints;
    if (d.nsegments > CD_CONTACT_MAX_SEGMENTS)
        return failf(err, errlen, "contact model: %d segments exceed %d", d.nsegments, CD_CONTACT_MAX_SEGMENTS);
    if (cfg.nsegments != d.nsegments || cfg.njoints != d.njoints)
        return failf(err, errlen, "contact model: configuration for %d segments / %d joints, model has %d / %d",
                     cfg.nsegments, cfg.njoints, d.nsegments, d.njoints);
    m.node_parent.assign(d.node_parent, d.node_parent + d.nnodes);
    for (int k = 0; k < d.nnodes; k++)
        if (m.node_parent[k] >= k)
            return failf(err, errlen, "contact model: node %d has parent %d (parents must come first)", k,
                         m.node_parent[k]);
    m.link_node.assign(d.link_node, d.link_node + d.nlinks);
    m.link_in_node.assign(d.link_in_node, d.link_in_node + d.nlinks);
    m.link_segment.assign(d.link_segment, d.link_segment + d.nlinks);
    m.seg_parent.assign(d.seg_parent, d.seg_parent + d.nsegments);
    m.seg_dof.assign(d.seg_dof, d.seg_dof + d.nsegments);
    m.seg_node.assign(d.seg_node, d.seg_node + d.nsegments);
    m.seg_axis.assign(d.nsegments, Vec3::Zero());
    if (d.seg_axis)
        m.seg_axis.assign(d.seg_axis, d.seg_axis + d.nsegments);
    if (!iso::sensor_tree_valid(d.nsegments, d.seg_parent))
        return failf(err, errlen, "contact model: the sensor parents do not form a tree");
    for (int s = 0; s < d.nsegments; s++)
        if (m.seg_dof[s] != 6 && !(std::fabs(m.seg_axis[s].norm() - 1) < 1e-9))
            return failf(err, errlen, "contact model: 1-axis segment %d has no unit axis", s);
    if (!iso::build_regions(d.nsegments, d.seg_parent, d.seg_dof, &m.regions))
        return failf(err, errlen, "contact model: the sensor parents do not form a tree");
    for (int l = 0; l < d.nlinks; l++)
        if (m.link_node[l] < 0 || m.link_node[l] >= d.nnodes || m.link_segment[l] >= d.nsegments)
            return failf(err, errlen, "contact model: link %d has node %d / segment %d out of range", l,
                         m.link_node[l], m.link_segment[l]);

    /* Shapes grouped by segment, then link; shapes on links outside every
     * segment (the fixed mount) take no part: no sensor sees their contacts. */
    std::vector<std::vector<int>> by_link(d.nlinks);
    for (int i = 0; i < d.nshapes; i++) {
        int l = d.shapes[i].link;
        if (l < 0 || l >= d.nlinks)
            return failf(err, errlen, "contact model: shape %d names link %d, model has %d links", i, l, d.nlinks);
        by_link[l].push_back(i);
    }
    m.seg_first.assign(d.nsegments, 0);
    m.seg_count.assign(d.nsegments, 0);
    m.seg_uniform_link.assign(d.nsegments, -1);
    for (int s = 0; s < d.nsegments; s++) {
        m.seg_first[s] = (int)m.links.size();
        int nshapes = 0;
        for (int l = 0; l < d.nlinks; l++) {
            if (m.link_segment[l] != s || by_link[l].empty())
                continue;
            LinkGeo g;
            g.link = l;
            g.node = m.link_node[l];
            g.in_node = m.link_in_node[l];
            g.first_shape = (int)m.shapes.size();
            g.nshapes = (int)by_link[l].size();
            /* Link bounding sphere: around the mean of the shapes' centres. */
            Vec3 c = Vec3::Zero();
            for (int i : by_link[l]) {
                geom::Shape sh;
                char e[200];
                if (geom::prepare_shape(d.shapes[i], &sh, e, sizeof e))
                    return failf(err, errlen, "contact model: %s", e);
                if (cfg.engine == CD_CONTACT_ENGINE_CCD)
                    sh.engine = geom::Engine::Ccd;
                m.shapes.push_back(sh);
                c += sh.R * sh.bound_center + sh.p;
            }
            c /= (double)g.nshapes;
            double r = 0;
            for (int k = g.first_shape; k < g.first_shape + g.nshapes; k++) {
                const geom::Shape &sh = m.shapes[k];
                r = std::max(r, (sh.R * sh.bound_center + sh.p - c).norm() + sh.bound_radius);
            }
            g.center = c;
            g.radius = r;
            m.links.push_back(g);
            nshapes += g.nshapes;
        }
        m.seg_count[s] = (int)m.links.size() - m.seg_first[s];
        if (nshapes > kMaxSegmentShapes)
            return failf(err, errlen, "contact model: segment %d has %d collision shapes, at most %d are supported",
                         s, nshapes, kMaxSegmentShapes);
    }

    m.joint_node.assign(d.joint_node, d.joint_node + d.njoints);
    m.joint_axis.assign(d.joint_axis, d.joint_axis + d.njoints);
    m.joint_prismatic.assign(d.joint_prismatic, d.joint_prismatic + d.njoints);
    m.joint_moves.assign((size_t)d.njoints * d.nlinks, 0);
    for (int j = 0; j < d.njoints; j++) {
        if (m.joint_node[j] <= 0 || m.joint_node[j] >= d.nnodes)
            return failf(err, errlen, "contact model: joint %d has node %d out of range", j, m.joint_node[j]);
        for (int l = 0; l < d.nlinks; l++)
            m.joint_moves[(size_t)j * d.nlinks + l] = is_ancestor_or_self(m.node_parent, m.joint_node[j], m.link_node[l]);
    }
    for (int s = 0; s < d.nsegments; s++) {
        int rep = -1;
        bool uniform = true;
        for (int l = 0; l < d.nlinks && uniform; l++) {
            if (m.link_segment[l] != s)
                continue;
            if (rep < 0) {
                rep = l;
                continue;
            }
            for (int j = 0; j < d.njoints; j++)
                if (m.joint_moves[(size_t)j * d.nlinks + l] != m.joint_moves[(size_t)j * d.nlinks + rep])
                    uniform = false;
        }
        m.seg_uniform_link[s] = uniform ? rep : -1;
    }
    *out = std::move(m);
    return 0;
}

void init(State *s, const Model &m)
{
    for (int k = 0; k < CD_CONTACT_MAX_SEGMENTS; k++)
        s->cfg[k] = m.cfg.seg[k];
    s->scratch.assign((size_t)(m.nsegments + 1) * (size_t)m.njoints, 0.0);
    reset(s);
}

void reset(State *s)
{
    for (auto &g : s->seg)
        det::reset(&g);
    s->tick = 0;
}

void localize(const Model &m, int seg, const double w[6], const PoseSource &nodes, cd_contact *c)
{
    const cd_segment_contact_cfg &sc = m.cfg.seg[seg];
    const Vec3 f(w[0], w[1], w[2]), mo(w[3], w[4], w[5]);
    const double F = f.norm();
    c->segment = seg;
    c->flags &= CD_CONTACT_ACTIVE;
    for (int i = 0; i < 6; i++)
        c->wrench[i] = w[i];
    for (int i = 0; i < 3; i++) {
        c->force[i] = f[i];
        c->moment_unexplained[i] = mo[i];
        c->point[i] = c->point_link[i] = c->exit_point[i] = 0;
    }
    c->force_norm = F;
    c->link = c->exit_link = -1;
    c->alpha = c->chord = 0;
    c->spread = -1;
    c->moment_along_force = F > 0 ? mo.dot(f) / F : 0;
    /* A non-finite wrench has no line (cd_step refuses non-finite input, so
     * this guards direct callers): reported like a missing force. */
    if (!(F >= sc.min_force) || !mo.allFinite() || !std::isfinite(F)) {
        c->flags |= CD_CONTACT_NO_FORCE;
        return;
    }
    if (std::fabs(c->moment_along_force) > sc.moment_tol) {
        c->flags |= CD_CONTACT_NOT_PURE_FORCE;
        return;
    }
    if (m.seg_count[seg] == 0) {
        c->flags |= CD_CONTACT_NO_GEOMETRY;
        return;
    }
    const Vec3 d = f / F;
    const Vec3 x = f.cross(mo) / (F * F);

    /* Two directions across the line, for the sideways probe. */
    const double delta = m.cfg.probe_offset;
    const Vec3 u = (std::fabs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(d).normalized();
    const Vec3 v = d.cross(u);

    Hit hits[kMaxSegmentShapes];
    Probe cand[kMaxProbe];
    int nh = 0, best = -1, last = -1, nc = 0;
    bool cand_overflow = false;
    const int lg_end = m.seg_first[seg] + m.seg_count[seg];
    for (int li = m.seg_first[seg]; li < lg_end; li++) {
        const LinkGeo &g = m.links[li];
        const Pose P = link_pose(nodes, g.node, g.in_node);
        /* Prune the link by its bounding sphere (grown by the probe offset)
         * before any shape. */
        const Vec3 cb = P.R * g.center + P.p - x;
        const double t = cb.dot(d);
        if (cb.squaredNorm() - t * t > (g.radius + delta) * (g.radius + delta))
            continue;
        const Vec3 ol = P.R.transpose() * (x - P.p), dl = P.R.transpose() * d;
        const Vec3 ul = P.R.transpose() * u, vl = P.R.transpose() * v;
        for (int k = g.first_shape; k < g.first_shape + g.nshapes; k++) {
            const geom::Shape &sh = m.shapes[k];
            const Vec3 os = sh.R.transpose() * (ol - sh.p), ds = sh.R.transpose() * dl;
            const Vec3 oc = os - sh.bound_center;
            const double tc = oc.dot(ds), d2 = oc.squaredNorm() - tc * tc;
            if (delta > 0 && d2 <= (sh.bound_radius + delta) * (sh.bound_radius + delta)) {
                if (nc < kMaxProbe)
                    cand[nc++] = {os, ds, sh.R.transpose() * ul, sh.R.transpose() * vl, k};
                else
                    cand_overflow = true;
            }
            if (d2 > sh.bound_radius * sh.bound_radius)
                continue;
            geom::Interval iv;
            if (!geom::intersect(sh, os, ds, m.cfg.ccd_tolerance, &iv))
                continue;
            hits[nh] = {iv.in, iv.out, iv.first_out, li};
            if (best < 0 || iv.in < hits[best].in)
                best = nh;
            if (last < 0 || iv.out > hits[last].out)
                last = nh;
            nh++;
        }
    }
    if (best < 0) {
        c->flags |= CD_CONTACT_LINE_MISSES;
        return;
    }
    /* The chord from the entry: grow the first interval through every
     * overlapping one (shapes of a link, and neighbouring links, overlap);
     * a mesh contributes its first chord only (it may be left and entered
     * again further on). */
    double end = hits[best].first_out;
    for (bool grew = true; grew;) {
        grew = false;
        for (int i = 0; i < nh; i++)
            if (hits[i].in <= end + 1e-9 && hits[i].first_out > end) {
                end = hits[i].first_out;
                grew = true;
            }
    }
    const LinkGeo &g = m.links[hits[best].lg];
    const Pose P = link_pose(nodes, g.node, g.in_node);
    const Vec3 p = x + hits[best].in * d;
    const Vec3 pl = P.R.transpose() * (p - P.p);
    const Vec3 pe = x + hits[last].out * d;
    const Vec3 mu = mo - p.cross(f);
    for (int i = 0; i < 3; i++) {
        c->point[i] = p[i];
        c->point_link[i] = pl[i];
        c->exit_point[i] = pe[i];
        c->moment_unexplained[i] = mu[i];
    }
    c->link = g.link;
    c->exit_link = m.links[hits[last].lg].link;
    c->alpha = hits[best].in;
    c->chord = end - hits[best].in;
    c->flags |= CD_CONTACT_LOCALIZED;
    if (c->chord < m.cfg.graze_chord)
        c->flags |= CD_CONTACT_GRAZING;

    /* Sideways probe: the line shifted by delta four ways. Where the line
     * runs along the surface or just touches it, the shifted entries jump
     * (or miss): the point is then not to be trusted. */
    if (delta > 0 && !cand_overflow) {
        const double ptol = std::max(m.cfg.ccd_tolerance, 0.1 * delta);
        /* A shifted entry further on than this has jumped (spread infinite):
         * no need to look beyond it. */
        const double window = hits[best].in + kProbeWindow * std::max(m.cfg.probe_spread, delta);
        /* The four shifted lines: +u, -u, +v, -v. A triangle mesh answers
         * all four in one walk of its hierarchy. */
        double amin[4] = { window, window, window, window };
        for (int i = 0; i < nc; i++) {
            const Probe &pc = cand[i];
            const geom::Shape &sh = m.shapes[pc.k];
            Vec3 o[4];
            for (int q = 0; q < 4; q++)
                o[q] = pc.os + (q & 2 ? pc.vs : pc.us) * (q & 1 ? -delta : delta);
            if (sh.bvh && sh.engine == geom::Engine::ClosedForm) {
                sh.bvh->entries4(o, pc.ds, amin);
                continue;
            }
            for (int q = 0; q < 4; q++) {
                double a0, a1;
                if (!geom::line_bound(sh, o[q], pc.ds, &a0, &a1) || a0 >= amin[q])
                    continue;
                geom::Interval iv;
                if (geom::intersect(sh, o[q], pc.ds, ptol, &iv, true, amin[q]) && iv.in < amin[q])
                    amin[q] = iv.in;
            }
        }
        double spread = 0;
        for (int q = 0; q < 4; q++) {
            const Vec3 shift = (q & 2 ? v : u) * (q & 1 ? -delta : delta);
            if (!(amin[q] < window))
                spread = kInf;
            else
                spread = std::max(spread, (x + shift + amin[q] * d - p).norm());
        }
        c->spread = spread;
        if (!(spread <= m.cfg.probe_spread))
            c->flags |= CD_CONTACT_GRAZING;
    }
}

void joint_torques(const Model &m, const PoseSource &nodes, int link, const double w[6], double *tau)
{
    const Vec3 f(w[0], w[1], w[2]), mo(w[3], w[4], w[5]);
    for (int j = 0; j < m.njoints; j++) {
        tau[j] = 0;
        if (link < 0 || !m.joint_moves[(size_t)j * m.nlinks + link])
            continue;
        const Pose &X = nodes[m.joint_node[j]];
        const Vec3 z = X.R * m.joint_axis[j];
        tau[j] = m.joint_prismatic[j] ? z.dot(f) : z.dot(mo - X.p.cross(f));
    }
}

namespace {

/* The wrench-only fields of a contact (no localization). */
void wrench_only(cd_contact &c, int s, const double w[6])
{
    c.segment = s;
    const Vec3 f(w[0], w[1], w[2]), mo(w[3], w[4], w[5]);
    for (int i = 0; i < 6; i++)
        c.wrench[i] = w[i];
    for (int i = 0; i < 3; i++) {
        c.force[i] = w[i];
        c.moment_unexplained[i] = w[3 + i];
        c.point[i] = c.point_link[i] = c.exit_point[i] = 0;
    }
    c.force_norm = f.norm();
    c.moment_along_force = c.force_norm > 0 ? mo.dot(f) / c.force_norm : 0;
    c.link = c.exit_link = -1;
    c.alpha = c.chord = 0;
    c.spread = -1;
}

/* Who gets each region's wrench this tick (core/isolation.hpp): among the
 * segments the 1-axis moments admit, the one holding an active contact, else
 * the one W's line enters first, else the region's own 6-axis segment, else
 * the deepest. */
void attribute(const Model &m, const State *st, const double (*W)[6], const double *mu, const Vec3 *axis,
               const Vec3 *origin, const double *axis_on, const PoseSource &nodes, int *owner, iso::ViewKind *kind)
{
    const iso::Regions &g = m.regions;
    const int ns = g.nsensors;
    for (int c = 0; c < ns; c++) {
        owner[c] = -1;
        kind[c] = g.dof[c] != 6 && g.root[c] < 0 ? iso::VIEW_SCALAR : iso::VIEW_NONE;
    }
    for (int s = 0; s < ns; s++) {
        if (g.dof[s] != 6)
            continue;
        if (g.members[s] == (1u << s)) {
            owner[s] = s;
            kind[s] = iso::VIEW_WRENCH;
            continue;
        }
        const unsigned ok = iso::admissible(g, s, W[s], mu, axis, origin, axis_on);
        if (!ok) {
            for (int c = 0; c < ns; c++)
                if ((g.members[s] >> c & 1u) && g.dof[c] != 6 && std::fabs(mu[c]) > axis_on[c])
                    kind[c] = iso::VIEW_SCALAR;
            continue;
        }
        int pick = -1, count = 0;
        for (int t = 0; t < ns; t++)
            if (ok >> t & 1u) {
                count++;
                if (pick < 0 && st->seg[t].active)
                    pick = t;
            }
        if (pick < 0 && count == 1)
            for (int t = 0; t < ns; t++)
                if (ok >> t & 1u)
                    pick = t;
        if (pick < 0 && Vec3(W[s][0], W[s][1], W[s][2]).norm() >= m.cfg.seg[s].min_force) {
            double best = kInf;
            for (int t = 0; t < ns; t++) {
                if (!(ok >> t & 1u))
                    continue;
                cd_contact c;
                c.flags = 0;
                localize(m, t, W[s], nodes, &c);
                if ((c.flags & CD_CONTACT_LOCALIZED) && c.alpha < best) {
                    best = c.alpha;
                    pick = t;
                }
            }
        }
        if (pick < 0 && (ok >> s & 1u))
            pick = s;
        if (pick < 0) {
            int depth = -1;
            for (int t = 0; t < ns; t++)
                if (ok >> t & 1u) {
                    int d = 0;
                    for (int a = t; a >= 0; a = g.parent[a])
                        d++;
                    if (d > depth) {
                        depth = d;
                        pick = t;
                    }
                }
        }
        owner[s] = pick;
        kind[pick] = iso::VIEW_ATTRIBUTED;
    }
}

} // namespace

void step(const Model &m, State *st, const double (*r_sensor_base)[6], const double *r_joint,
          const double (*r_sensor_base_detect)[6], const double *r_joint_detect, const PoseSource &nodes,
          cd_contacts *out)
{
    (void)r_joint_detect;
    const int ns = m.nsegments;
    st->tick++;
    out->tick = st->tick;
    out->nsegments = ns;
    out->nactive = 0;
    out->nevents = 0;
    // What each segment can know (core/isolation.hpp): the attribution is
    // decided on the detection residuals and applied to both bandwidths.
    Vec3 axis[CD_CONTACT_MAX_SEGMENTS], origin[CD_CONTACT_MAX_SEGMENTS];
    double axis_on[CD_CONTACT_MAX_SEGMENTS];
    for (int s = ns; s < CD_CONTACT_MAX_SEGMENTS; s++)
        axis[s] = origin[s] = Vec3::Zero();
    for (int s = 0; s < ns; s++) {
        const Pose &X = nodes[m.seg_node[s]];
        axis[s] = X.R * m.seg_axis[s];
        origin[s] = X.p;
        axis_on[s] = st->cfg[s].axis_on;
    }
    double Wd[CD_CONTACT_MAX_SEGMENTS][6], Wi[CD_CONTACT_MAX_SEGMENTS][6];
    double mud[CD_CONTACT_MAX_SEGMENTS], mui[CD_CONTACT_MAX_SEGMENTS];
    iso::region_wrenches(m.regions, r_sensor_base_detect, axis, origin, Wd, mud);
    iso::region_wrenches(m.regions, r_sensor_base, axis, origin, Wi, mui);
    int owner[CD_CONTACT_MAX_SEGMENTS];
    iso::ViewKind kind[CD_CONTACT_MAX_SEGMENTS];
    attribute(m, st, Wd, mud, axis, origin, axis_on, nodes, owner, kind);
    double wd[CD_CONTACT_MAX_SEGMENTS][6], wi[CD_CONTACT_MAX_SEGMENTS][6];
    iso::views(m.regions, Wd, owner, wd);
    iso::views(m.regions, Wi, owner, wi);
    for (int s = 0; s < ns; s++) {
        cd_contact &c = out->contact[s];
        const cd_segment_contact_cfg &cfg = st->cfg[s];
        const bool scalar = kind[s] == iso::VIEW_SCALAR;
        // A 1-axis-only segment: its axis moment as a pure moment.
        if (scalar)
            for (int i = 0; i < 3; i++) {
                wd[s][i] = wi[s][i] = 0;
                wd[s][3 + i] = mud[s] * axis[s][i];
                wi[s][3 + i] = mui[s] * axis[s][i];
            }
        const double fd = Vec3(wd[s][0], wd[s][1], wd[s][2]).norm();
        const double md = iso::moment_about(wd[s], origin[s]).norm();
        cd_contact_event ev;
        if (det::update(cfg, &st->seg[s], s, fd, md, st->tick, &ev) && out->nevents < CD_CONTACT_MAX_EVENTS)
            out->event[out->nevents++] = ev;
        det::SegmentState &ds = st->seg[s];
        c.flags = ds.active ? CD_CONTACT_ACTIVE : 0;
        // Hand-over: the identification estimate once it carries
        // settle_fraction of the detection estimate's force (moment when
        // there is no force to speak of), or once a step would have settled;
        // latched until release.
        if (ds.active && !ds.settled) {
            const double fi = Vec3(wi[s][0], wi[s][1], wi[s][2]).norm();
            const double mi = iso::moment_about(wi[s], origin[s]).norm();
            const long late = s < (int)m.seg_settle_ticks.size() ? m.seg_settle_ticks[s] : 0;
            ds.settled = (fd >= cfg.min_force ? fi >= cfg.settle_fraction * fd : mi >= cfg.settle_fraction * md) ||
                         (late > 0 && st->tick - ds.since_tick >= (uint64_t)late);
        }
        const double *w = ds.active && !ds.settled ? wd[s] : wi[s];
        if (ds.active && !scalar && kind[s] != iso::VIEW_NONE) {
            localize(m, s, w, nodes, &c);
        } else {
            wrench_only(c, s, w);
        }
        if (ds.active && !ds.settled)
            c.flags |= CD_CONTACT_SETTLING;
        if (scalar)
            c.flags |= CD_CONTACT_PARTIAL_WRENCH;
        if (kind[s] == iso::VIEW_ATTRIBUTED)
            c.flags |= CD_CONTACT_ATTRIBUTED;
        c.moment_sensor_norm = iso::moment_about(w, origin[s]).norm();
        c.since_tick = ds.active ? ds.since_tick : 0;
        c.last_joint = c.expected_joint = -1;
        c.check_ratio = 0;
        for (int i = 0; i < 6; i++)
            c.wrench_detect[i] = wd[s][i];
        c.detect_level = det::level(cfg, fd, md);
        c.axis_moment = m.seg_dof[s] == 6 ? 0 : mui[s];
        c.axis_moment_detect = m.seg_dof[s] == 6 ? 0 : mud[s];
        if (ds.active)
            out->nactive++;
    }
    for (int s = ns; s < CD_CONTACT_MAX_SEGMENTS; s++) {
        memset(&out->contact[s], 0, sizeof out->contact[s]);
        out->contact[s].segment = s;
        out->contact[s].link = out->contact[s].exit_link = -1;
        out->contact[s].last_joint = out->contact[s].expected_joint = -1;
    }
    out->joint_significant = det::significant_joints(m.njoints, r_joint, m.cfg.joint_threshold.data());
    joint_check(m, nodes, r_joint, st->scratch.data(), out);
}

void step(const Model &m, State *st, const double (*r_sensor_base)[6], const double *r_joint,
          const PoseSource &nodes, cd_contacts *out)
{
    step(m, st, r_sensor_base, r_joint, r_sensor_base, r_joint, nodes, out);
}

} // namespace loc
} // namespace cd
