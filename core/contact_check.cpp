/*
 * core/contact_check.cpp - the joint-residual cross-check (contact_check.hpp).
 */
#include "core/contact_check.hpp"

#include <cmath>

namespace cd {
namespace loc {

void joint_check(const Model &m, const PoseSource &nodes, const double *r, double *scratch, cd_contacts *cs)
{
    const int n = m.njoints, ns = m.nsegments;
    // pred[s] = scratch + s n (the joint torques segment s's contact
    // predicts), tol = scratch + ns n.
    auto pred = [&](int s) { return scratch + (size_t)s * n; };
    double *tol = scratch + (size_t)ns * n;
    bool known[CD_CONTACT_MAX_SEGMENTS], checked[CD_CONTACT_MAX_SEGMENTS];
    bool all_known = true, any = false;
    for (int j = 0; j < n; j++)
        tol[j] = m.cfg.joint_threshold[j];
    for (int s = 0; s < ns; s++) {
        cd_contact &c = cs->contact[s];
        c.last_joint = c.expected_joint = -1;
        c.check_ratio = 0;
        c.flags &= ~(CD_CONTACT_JOINT_CHECKED | CD_CONTACT_JOINT_MISMATCH);
        known[s] = checked[s] = false;
        const bool active = c.flags & CD_CONTACT_ACTIVE;
        const bool settled = active && !(c.flags & CD_CONTACT_SETTLING);
        const bool partial = c.flags & CD_CONTACT_PARTIAL_WRENCH;
        int link = -1;
        double w[6];
        Vec3 lever_at;
        if (settled && (c.flags & CD_CONTACT_LOCALIZED) && c.link >= 0) {
            // The located point force.
            const Vec3 f(c.force[0], c.force[1], c.force[2]), p(c.point[0], c.point[1], c.point[2]);
            const Vec3 mo = p.cross(f);
            for (int i = 0; i < 3; i++) {
                w[i] = f[i];
                w[3 + i] = mo[i];
            }
            link = c.link;
            lever_at = p;
            checked[s] = true;
        } else if (!partial && m.seg_uniform_link[s] >= 0 && (!active || settled)) {
            // A segment moved as one: its whole wrench, wherever it acts.
            for (int i = 0; i < 6; i++)
                w[i] = c.wrench[i];
            link = m.seg_uniform_link[s];
            lever_at = nodes[m.seg_node[s]].p;
            checked[s] = active;
        } else if (active) {
            all_known = false;
        }
        if (link < 0)
            continue;
        known[s] = true;
        any |= checked[s];
        joint_torques(m, nodes, link, w, pred(s));
        const cd_segment_contact_cfg &sc = m.cfg.seg[s];
        for (int j = 0; j < n; j++) {
            if (!m.joint_moves[(size_t)j * m.nlinks + link])
                continue;
            const Pose &X = nodes[m.joint_node[j]];
            const Vec3 z = X.R * m.joint_axis[j];
            const double lever = m.joint_prismatic[j] ? 1.0 : z.cross(lever_at - X.p).norm();
            tol[j] += lever * sc.noise_force + (m.joint_prismatic[j] ? 0.0 : sc.noise_moment);
        }
    }
    if (!all_known || !any)
        return;
    double worst = 0;
    int last = -1;
    for (int j = 0; j < n; j++) {
        double d = r[j];
        for (int s = 0; s < ns; s++)
            if (known[s])
                d -= pred(s)[j];
        const double ratio = std::fabs(d) / tol[j];
        if (ratio > worst)
            worst = ratio;
        if (ratio > 1)
            last = j;
    }
    for (int s = 0; s < ns; s++) {
        if (!checked[s])
            continue;
        cd_contact &c = cs->contact[s];
        int expected = -1;
        for (int j = 0; j < n; j++)
            if (std::fabs(pred(s)[j]) > tol[j])
                expected = j;
        c.flags |= CD_CONTACT_JOINT_CHECKED;
        if (worst > 1)
            c.flags |= CD_CONTACT_JOINT_MISMATCH;
        c.last_joint = last;
        c.expected_joint = expected;
        c.check_ratio = worst;
    }
}

} // namespace loc
} // namespace cd
