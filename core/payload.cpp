// core/payload.cpp - payloads: presets, validation, the prepared swap, the
// change between two steps, and the static identification from the F/T
// sensor of the payload's segment (contactd_core.h states the contracts).
//
// A payload is the inertial of one more body fixed to its link: its inertia
// in the link's node frame, Inertia::from_com(m, c, I).to_parent(in_node), is
// added to that node's, exactly as the loader merges a link's own inertial
// (core/load.cpp), so the dynamics cannot tell a payload from a link.
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/dynamics.hpp"
#include "core/urdf.hpp"

using namespace cd;

namespace {

// Relative size of the smallest singular value of the moment equations
// below which the centre of mass is taken as unobservable along it:
// sin(θ/2) for two poses whose gravity directions differ by θ = 10°.
const double kObservable = 0.0872;

void say(char *why, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
void say(char *why, size_t len, const char *fmt, ...)
{
    if (!why || !len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, len, fmt, ap);
    va_end(ap);
}

Mat3 inertia_matrix(const double v[6])
{
    Mat3 I;
    I << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
    return I;
}

// The payload's inertia in its link's node frame.
Inertia in_node(const cd_model &m, const cd_payload &p)
{
    const Link &L = m.links[p.link];
    Vec3 c(p.com[0], p.com[1], p.com[2]);
    return Inertia::from_com(p.mass, c, inertia_matrix(p.inertia)).to_parent(L.in_node);
}

void none(cd_payload *p)
{
    memset(p, 0, sizeof *p);
    p->link = -1;
}

} // namespace

void cd::payload_init(const cd_model &m, cd_ws &ws)
{
    for (size_t k = 0; k < m.nodes.size(); k++)
        ws.inertia[k] = m.nodes[k].inertia;
    none(&ws.payload);
    ws.payload_node = -1;
    if (m.payload_startup >= 0) {
        const cd_payload &p = m.payloads[m.payload_startup];
        ws.payload = p;
        ws.payload_node = m.links[p.link].node;
        ws.inertia[ws.payload_node] += in_node(m, p);
    }
}

extern "C" {

int cd_model_payload_count(const cd_model *m) { return m ? (int)m->payloads.size() : -1; }

int cd_model_payload_preset(const cd_model *m, int i, cd_payload *out)
{
    if (!m || !out || i < 0 || i >= (int)m->payloads.size())
        return CD_EINVAL;
    *out = m->payloads[i];
    return 0;
}

int cd_model_payload_find(const cd_model *m, const char *name)
{
    if (!m || !name)
        return -1;
    for (size_t i = 0; i < m->payloads.size(); i++)
        if (!strcmp(m->payloads[i].name, name))
            return (int)i;
    return -1;
}

int cd_model_payload_startup(const cd_model *m) { return m ? m->payload_startup : -1; }
int cd_model_payload_link(const cd_model *m) { return m ? m->payload_link : -1; }

int cd_model_payload_limits(const cd_model *m, double *max_mass, double *max_com_radius)
{
    if (!m)
        return CD_EINVAL;
    if (max_mass)
        *max_mass = m->payload_max_mass;
    if (max_com_radius)
        *max_com_radius = m->payload_max_com_radius;
    return 0;
}

int cd_payload_check(const cd_model *m, const cd_payload *p, char *why, size_t len)
{
    if (!m || !p) {
        say(why, len, "no model or no payload given");
        return CD_EINVAL;
    }
    if (p->link < 0 || p->link >= (int)m->links.size()) {
        say(why, len, "link %d: expected a link of the model (0..%zu)", p->link, m->links.size() - 1);
        return CD_EINVAL;
    }
    const Link &L = m->links[p->link];
    if (L.node == 0) {
        say(why, len, "link '%s' is fixed to the world: a payload there weighs on no joint or sensor",
            L.name.c_str());
        return CD_EINVAL;
    }
    if (!std::isfinite(p->mass) || !(p->mass > 0) || p->mass > m->payload_max_mass) {
        say(why, len, "mass %g kg: expected more than 0 and at most payloads.max_mass (%g kg)", p->mass,
            m->payload_max_mass);
        return CD_EINVAL;
    }
    Vec3 c(p->com[0], p->com[1], p->com[2]);
    if (!c.allFinite() || c.norm() > m->payload_max_com_radius) {
        say(why, len, "centre of mass [%g, %g, %g] m (%.4g m from '%s'): expected at most payloads.max_com_radius "
            "(%g m) from the link's origin", p->com[0], p->com[1], p->com[2], c.norm(), L.name.c_str(),
            m->payload_max_com_radius);
        return CD_EINVAL;
    }
    std::string w;
    if (!urdf::physical_inertia(inertia_matrix(p->inertia), &w)) {
        say(why, len, "inertia [%g, %g, %g, %g, %g, %g] kg m^2 [ixx, ixy, ixz, iyy, iyz, izz]: %s", p->inertia[0],
            p->inertia[1], p->inertia[2], p->inertia[3], p->inertia[4], p->inertia[5], w.c_str());
        return CD_EINVAL;
    }
    return 0;
}

int cd_payload_prepare(const cd_model *m, const cd_payload *p, cd_payload_prepared *out, char *why, size_t len)
{
    if (!m || !out) {
        say(why, len, "no model or no output given");
        return CD_EINVAL;
    }
    memset(out, 0, sizeof *out);
    out->model = m;
    if (!p || (p->mass == 0 && p->link < 0)) {
        none(&out->payload);
        out->node = -1;
        return 0;
    }
    int rc = cd_payload_check(m, p, why, len);
    if (rc)
        return rc;
    out->payload = *p;
    out->payload.name[CD_NAME_MAX - 1] = 0;
    out->node = m->links[p->link].node;
    Inertia I = m->nodes[out->node].inertia;
    I += in_node(*m, *p);
    out->node_inertia[0] = I.m;
    for (int a = 0; a < 3; a++) {
        out->node_inertia[1 + a] = I.mc[a];
        for (int b = 0; b < 3; b++)
            out->node_inertia[4 + 3 * a + b] = I.IO(a, b);
    }
    return 0;
}

int cd_ws_apply_payload(cd_ws *ws, const cd_payload_prepared *p)
{
    if (!ws || !p || p->model != ws->m)
        return CD_EINVAL;
    const cd_model &m = *ws->m;
    const int N = (int)m.nodes.size();
    if (p->node >= N || (p->node < 0 && p->payload.mass != 0) || p->node == 0)
        return CD_EINVAL;
    // The nodes whose inertia changes: the old payload's and the new one's
    // (the same node, or two; each re-based in turn).
    const int old_node = ws->payload_node, new_node = p->node;
    if (old_node >= 0 && old_node != new_node) {
        const Inertia old = ws->inertia[old_node];
        ws->inertia[old_node] = m.nodes[old_node].inertia;
        observer_rebase(m, *ws, old_node, old);
    }
    if (new_node >= 0) {
        const Inertia old = ws->inertia[new_node];
        Inertia &I = ws->inertia[new_node];
        I.m = p->node_inertia[0];
        for (int a = 0; a < 3; a++) {
            I.mc[a] = p->node_inertia[1 + a];
            for (int b = 0; b < 3; b++)
                I.IO(a, b) = p->node_inertia[4 + 3 * a + b];
        }
        observer_rebase(m, *ws, new_node, old);
    }
    ws->payload = p->payload;
    ws->payload_node = new_node;
    return 0;
}

int cd_ws_payload(const cd_ws *ws, cd_payload *out)
{
    if (!ws || !out)
        return CD_EINVAL;
    *out = ws->payload;
    return 0;
}

int cd_payload_identify(const cd_model *m, cd_ws *ws, int link, const cd_payload_pose *poses, int n,
                        cd_payload *out, cd_payload_fit *fit, char *why, size_t len)
{
    if (!m || !ws || ws->m != m || !poses || !out || n < 1) {
        say(why, len, "expected a model, its workspace, at least one pose and an output");
        return CD_EINVAL;
    }
    if (link < 0 || link >= (int)m->links.size()) {
        say(why, len, "link %d: expected a link of the model", link);
        return CD_EINVAL;
    }
    const Link &L = m->links[link];
    const int s = L.segment;
    if (s < 0 || m->sensors[s].kind != CD_SENSOR_FT6) {
        say(why, len, "link '%s' has no 6-axis F/T sensor proximal to it (its segment's sensor): its payload "
            "cannot be weighed", L.name.c_str());
        return CD_EINVAL;
    }
    if (m->gravity.norm() == 0) {
        say(why, len, "gravity is zero (model.gravity): a payload weighs nothing");
        return CD_EINVAL;
    }
    for (int i = 0; i < n; i++) {
        bool ok = true;
        for (int j = 0; j < m->n; j++)
            ok &= std::isfinite(poses[i].q[j]);
        for (int k = 0; k < 6; k++)
            ok &= std::isfinite(poses[i].wrench[k]);
        if (!ok) {
            say(why, len, "pose %d is not finite", i);
            return CD_EINVAL;
        }
    }
    const Sensor &S = m->sensors[s];
    // The model without any payload: the workspace's payload node back to
    // the model's inertia while the expected readings are computed.
    const int pn = ws->payload_node;
    const Inertia keep = pn >= 0 ? ws->inertia[pn] : Inertia();
    if (pn >= 0)
        ws->inertia[pn] = m->nodes[pn].inertia;
    const int kmax = 64;
    if (n > kmax)
        n = kmax;
    Vec3 f[kmax], mu[kmax], g[kmax], gl[kmax];
    Mat3 R[kmax];
    Vec3 pl[kmax];
    for (int i = 0; i < n; i++) {
        kinematics(*m, *ws, poses[i].q, ws->zero_n);
        momentum_pass(*m, *ws, false);
        const Pose &X0s = ws->ns[S.node].X0;
        const Pose X0l = ws->ns[L.node].X0 * L.in_node;
        R[i] = X0s.R.transpose() * X0l.R;
        pl[i] = X0s.R.transpose() * (X0l.p - X0s.p);
        g[i] = X0s.R.transpose() * m->gravity;
        gl[i] = R[i].transpose() * g[i];
        const double *w = poses[i].wrench;
        Vec3 tf = S.sign * (S.R_dev * Vec3(w[0], w[1], w[2]));
        Vec3 tm = S.sign * (S.R_dev * Vec3(w[3], w[4], w[5]));
        // What the sensor carries beyond the model (n̄_s − τ_s at rest):
        // the payload's gravity wrench about the sensor origin.
        const double *nb = ws->nbar + S.coord;
        f[i] = Vec3(nb[0], nb[1], nb[2]) - tf;
        mu[i] = Vec3(nb[3], nb[4], nb[5]) - tm;
    }
    if (pn >= 0)
        ws->inertia[pn] = keep;
    double num = 0, den = 0;
    for (int i = 0; i < n; i++) {
        num += g[i].dot(f[i]);
        den += g[i].squaredNorm();
    }
    const double mass = num / den;
    // μ_i − p_i × (m g_i) = −[m g_i]× R_i c: least squares over the poses
    // by the normal equations (3×3), directions of small singular value
    // dropped (the prior c = 0 there).
    Mat3 AtA = Mat3::Zero();
    Vec3 Atb = Vec3::Zero();
    for (int i = 0; i < n; i++) {
        Vec3 F = mass * g[i];
        Mat3 Ai = -skew(F) * R[i];
        AtA += Ai.transpose() * Ai;
        Atb += Ai.transpose() * (mu[i] - pl[i].cross(F));
    }
    Eigen::SelfAdjointEigenSolver<Mat3> es(AtA);
    const Vec3 ev = es.eigenvalues();   // ascending: σ² of A
    Vec3 c = Vec3::Zero();
    int rank = 0;
    for (int k = 0; k < 3; k++)
        if (ev[2] > 0 && ev[k] >= kObservable * kObservable * ev[2]) {
            c += es.eigenvectors().col(k) * (es.eigenvectors().col(k).dot(Atb) / ev[k]);
            rank++;
        }
    none(out);
    snprintf(out->name, sizeof out->name, "identified");
    out->link = link;
    out->mass = mass;
    for (int a = 0; a < 3; a++)
        out->com[a] = c[a];
    if (fit) {
        memset(fit, 0, sizeof *fit);
        fit->poses = n;
        fit->sensor = s;
        fit->com_observable = rank == 3;
        double ef = 0, em = 0, spread = 0;
        for (int i = 0; i < n; i++) {
            Vec3 F = mass * g[i];
            ef += (f[i] - F).squaredNorm();
            em += (mu[i] - (R[i] * c + pl[i]).cross(F)).squaredNorm();
            for (int j = 0; j < i; j++) {
                double cs = gl[i].normalized().dot(gl[j].normalized());
                spread = std::max(spread, std::acos(std::max(-1.0, std::min(1.0, cs))));
            }
        }
        fit->force_rms = std::sqrt(ef / n);
        fit->moment_rms = std::sqrt(em / n);
        fit->spread_deg = spread * 180 / M_PI;
    }
    return 0;
}

} // extern "C"
