/*
 * core/contact_model.cpp - the localization model from a loaded cd_model:
 * the one place that reads the core's internal tree (core/model.hpp) for
 * the contact code.
 */
#include <cmath>
#include <cstring>
#include <vector>

#include "core/dynamics.hpp"
#include "core/isolation.hpp"
#include "core/localize.hpp"
#include "core/model.hpp"

namespace cd {
namespace loc {

int build_from_model(const cd_model &m, Model *out, char *err, size_t errlen)
{
    std::vector<int> node_parent, link_node, link_segment, seg_parent, seg_dof, seg_node, joint_node,
        joint_prismatic;
    std::vector<Pose> link_in_node;
    std::vector<Vec3> joint_axis, seg_axis;
    for (const Node &n : m.nodes)
        node_parent.push_back(n.parent);
    for (const Link &l : m.links) {
        link_node.push_back(l.node);
        link_in_node.push_back(l.in_node);
        link_segment.push_back(l.segment);
    }
    for (const Sensor &s : m.sensors) {
        seg_parent.push_back(s.parent);
        seg_dof.push_back(s.kind == CD_SENSOR_FT6 ? 6 : 1);
        seg_node.push_back(s.node);
        seg_axis.push_back(s.axis);
    }
    for (int j = 0; j < m.n; j++) {
        const Node &n = m.nodes[m.joint_node[j]];
        joint_node.push_back(m.joint_node[j]);
        joint_axis.push_back(n.axis);
        joint_prismatic.push_back(n.kind == NodeKind::Prismatic);
    }
    Desc d;
    d.nnodes = (int)node_parent.size();
    d.node_parent = node_parent.data();
    d.nlinks = (int)link_node.size();
    d.link_node = link_node.data();
    d.link_in_node = link_in_node.data();
    d.link_segment = link_segment.data();
    d.nsegments = (int)seg_parent.size();
    d.seg_parent = seg_parent.data();
    d.seg_dof = seg_dof.data();
    d.seg_node = seg_node.data();
    d.seg_axis = seg_axis.data();
    d.nshapes = (int)m.shapes.size();
    d.shapes = m.shapes.data();
    d.njoints = m.n;
    d.joint_node = joint_node.data();
    d.joint_axis = joint_axis.data();
    d.joint_prismatic = joint_prismatic.data();
    int rc = build(d, m.contact, out, err, errlen);
    if (rc)
        return rc;
    out->seg_settle_ticks.assign(m.sensors.size(), 0);
    for (size_t s = 0; s < m.sensors.size(); s++) {
        const double K = m.gain[m.sensors[s].coord], f = m.contact.seg[s].settle_fraction;
        if (K > 0 && f < 1)
            out->seg_settle_ticks[s] = (long)std::ceil(std::log(1 / (1 - f)) * m.rate_hz / K);
    }
    return 0;
}

} // namespace loc
} // namespace cd

extern "C" int cd_localize(const cd_model *m, cd_ws *ws, const double *q, int segment, const double wrench[6],
                           cd_contact *out)
{
    if (!m || !ws || !q || !wrench || !out || ws->m != m || segment < 0 || segment >= m->contact_model.nsegments)
        return CD_EINVAL;
    for (int j = 0; j < m->n; j++)
        if (!std::isfinite(q[j]))
            return CD_ENUM;
    for (int i = 0; i < 6; i++)
        if (!std::isfinite(wrench[i]))
            return CD_ENUM;
    cd::kinematics(*m, *ws, q, ws->zero_n);
    const cd::loc::PoseSource nodes{reinterpret_cast<const unsigned char *>(&ws->ns[0].X0), sizeof(cd::NodeState)};
    memset(out, 0, sizeof *out);
    cd::loc::localize(m->contact_model, segment, wrench, nodes, out);
    out->moment_sensor_norm = cd::iso::moment_about(wrench, nodes[m->contact_model.seg_node[segment]].p).norm();
    out->last_joint = out->expected_joint = -1;
    out->check_ratio = 0;
    return 0;
}

extern "C" int cd_ws_set_contact_thresholds(cd_ws *ws, int segment, double force_on, double force_off,
                                            double moment_on, double moment_off)
{
    if (!ws || segment < 0 || segment >= ws->m->contact_model.nsegments)
        return CD_EINVAL;
    const double v[4] = {force_on, force_off, moment_on, moment_off};
    for (double x : v)
        if (!std::isfinite(x))
            return CD_EINVAL;
    if (!(force_on > force_off && force_off >= 0 && moment_on > moment_off && moment_off >= 0))
        return CD_EINVAL;
    cd_segment_contact_cfg &c = ws->contact.cfg[segment];
    c.force_on = force_on;
    c.force_off = force_off;
    c.moment_on = moment_on;
    c.moment_off = moment_off;
    return 0;
}

extern "C" int cd_model_segment_detector(const cd_model *m, int seg, int *detector, int *on_ticks, double *cusum_h,
                                         double *cusum_step)
{
    if (!m || seg < 0 || seg >= m->contact.nsegments)
        return CD_EINVAL;
    const cd_segment_contact_cfg &c = m->contact.seg[seg];
    if (detector)
        *detector = c.detector;
    if (on_ticks)
        *on_ticks = c.on_ticks;
    if (cusum_h)
        *cusum_h = c.cusum_h;
    if (cusum_step)
        *cusum_step = c.cusum_step;
    return 0;
}

extern "C" int cd_ws_contact_thresholds(const cd_ws *ws, int segment, double t[4])
{
    if (!ws || !t || segment < 0 || segment >= ws->m->contact_model.nsegments)
        return CD_EINVAL;
    const cd_segment_contact_cfg &c = ws->contact.cfg[segment];
    t[0] = c.force_on;
    t[1] = c.force_off;
    t[2] = c.moment_on;
    t[3] = c.moment_off;
    return 0;
}
