// core/dynamics.cpp - O(N) kinematics, momentum pass and Newton–Euler, and the
// dense on-demand algorithms (CRBA, Coriolis matrix). See core/dynamics.hpp.
#include "core/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

#include "core/trig.hpp"

namespace cd {

// How the step applies a node's rotation R = X.R (Node::step_rot).
enum StepRot {
    ROT_GENERAL = 0,   // R as a 3x3 matrix
    ROT_PERM = 1,      // R = T, a signed permutation (a fixed node: a sensor)
    ROT_PERM_Z = 2,    // R = T Rz(q): T a signed permutation, revolute about z
};

void prepare_nodes(cd_model &m)
{
    const int N = (int)m.nodes.size();
    for (int k = 0; k < N; k++) {
        Node &nd = m.nodes[k];
        Mat3 &T = nd.X_tree.R;
        int nz[3] = {0, 0, 0};
        bool perm = true;
        for (int j = 0; j < 3; j++)
            for (int i = 0; i < 3; i++) {
                double x = T(i, j);
                if (std::fabs(x) < 1e-15)
                    x = 0;
                else if (std::fabs(std::fabs(x) - 1) < 1e-15)
                    x = x > 0 ? 1 : -1;
                else
                    perm = false;
                if (x != 0) {
                    nz[j]++;
                    nd.perm[j] = (int8_t)i;
                    nd.sgn[j] = x;
                }
            }
        perm = perm && nz[0] == 1 && nz[1] == 1 && nz[2] == 1 && nd.perm[0] != nd.perm[1] &&
               nd.perm[0] != nd.perm[2] && nd.perm[1] != nd.perm[2];
        nd.T_perm = perm;
        if (perm) {
            T.setZero();
            for (int j = 0; j < 3; j++)
                T(nd.perm[j], j) = nd.sgn[j];
        } else {
            for (int j = 0; j < 3; j++) {
                nd.perm[j] = (int8_t)j;
                nd.sgn[j] = 1;
            }
        }
        nd.pT = T.transpose() * nd.X_tree.p;
        if (perm && nd.kind == NodeKind::Revolute && nd.axis_z)
            nd.step_rot = ROT_PERM_Z;
        else if (perm && (nd.kind == NodeKind::Sensor6 || nd.kind == NodeKind::Sensor1 || nd.kind == NodeKind::Root))
            nd.step_rot = ROT_PERM;
        else
            nd.step_rot = ROT_GENERAL;
    }
}

namespace {

// Three doubles by value: inlined, they live in registers.
struct V3 {
    double x, y, z;
};
inline V3 ld(const Vec3 &a) { return V3{a[0], a[1], a[2]}; }
inline void st(Vec3 &a, const V3 &b)
{
    a[0] = b.x;
    a[1] = b.y;
    a[2] = b.z;
}
inline V3 add(const V3 &a, const V3 &b) { return V3{a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 sub(const V3 &a, const V3 &b) { return V3{a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 mul(double k, const V3 &a) { return V3{k * a.x, k * a.y, k * a.z}; }
inline double dot(const V3 &a, const V3 &b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(const V3 &a, const V3 &b)
{
    return V3{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
// The z component of a × b.
inline double cross_z(const V3 &a, const V3 &b) { return a.x * b.y - a.y * b.x; }
// Symmetric 3x3 times a vector.
inline V3 sym_mul(const Mat3 &S, const V3 &a)
{
    return V3{S(0, 0) * a.x + S(0, 1) * a.y + S(0, 2) * a.z, S(0, 1) * a.x + S(1, 1) * a.y + S(1, 2) * a.z,
              S(0, 2) * a.x + S(1, 2) * a.y + S(2, 2) * a.z};
}
// Tᵀ y for the signed permutation T of nd (Node::perm, sgn), y in memory.
inline V3 gather(const Node &nd, const Vec3 &y)
{
    const double *p = y.data();
    return V3{nd.sgn[0] * p[nd.perm[0]], nd.sgn[1] * p[nd.perm[1]], nd.sgn[2] * p[nd.perm[2]]};
}

// y += T x for the signed permutation T of nd, y in memory.
inline void scatter_add(const Node &nd, Vec3 &y, const V3 &x)
{
    double *p = y.data();
    p[nd.perm[0]] += nd.sgn[0] * x.x;
    p[nd.perm[1]] += nd.sgn[1] * x.y;
    p[nd.perm[2]] += nd.sgn[2] * x.z;
}

// Rz(q) u, with cos and sin of q in s.
inline V3 rz(const NodeState &s, const V3 &u) { return V3{s.c * u.x - s.s * u.y, s.s * u.x + s.c * u.y, u.z}; }

// Rz(q)ᵀ u, with cos and sin of q in s.
inline V3 rz_t(const NodeState &s, const V3 &u) { return V3{s.c * u.x + s.s * u.y, s.c * u.y - s.s * u.x, u.z}; }

// A node-frame vector in the parent frame: R x.
inline V3 up(const NodeState &s, const V3 &x)
{
    const Mat3 &R = s.X.R;
    return V3{R(0, 0) * x.x + R(0, 1) * x.y + R(0, 2) * x.z, R(1, 0) * x.x + R(1, 1) * x.y + R(1, 2) * x.z,
              R(2, 0) * x.x + R(2, 1) * x.y + R(2, 2) * x.z};
}

// A parent-frame vector in the node frame: Rᵀ y.
inline V3 down(const NodeState &s, const V3 &y)
{
    const Mat3 &R = s.X.R;
    return V3{R(0, 0) * y.x + R(1, 0) * y.y + R(2, 0) * y.z, R(0, 1) * y.x + R(1, 1) * y.y + R(2, 1) * y.z,
              R(0, 2) * y.x + R(1, 2) * y.y + R(2, 2) * y.z};
}

} // namespace

void kinematics(const cd_model &m, cd_ws &ws, const double *q, const double *qd)
{
    const int N = (int)m.nodes.size();
    for (int j = 0; j < m.n; j++) {
        ws.q[j] = q[j];
        ws.qd[j] = qd[j];
    }
    ws.have_pose = true;
    NodeState &r = ws.ns[0];
    r.X = Pose();
    r.X0 = Pose();
    r.v.setZero();
    r.w.setZero();
    r.g = m.gravity;
    r.c = 1;
    r.s = 0;
    // Every joint's sine and cosine first: independent, they overlap.
    double *sn = ws.sn, *cs = ws.cs;
    for (int b = 0; b < m.n; b += 8)
        sincos_all<8>(q + b, std::min(8, m.n - b), sn + b, cs + b);
    for (int k = 1; k < N; k++) {
        const Node &nd = m.nodes[k];
        NodeState &s = ws.ns[k];
        const NodeState &ps = ws.ns[nd.parent];
        double qk = 0, qdk = 0;
        if (nd.joint >= 0) {
            qk = q[nd.joint];
            qdk = qd[nd.joint];
        }
        const Mat3 &T = nd.X_tree.R;
        s.c = 1;
        s.s = 0;
        switch (nd.kind) {
        case NodeKind::Revolute:
            if (nd.axis_z) {
                // T Rz(q): two columns mix, the third is kept.
                s.s = sn[nd.joint];
                s.c = cs[nd.joint];
                s.X.R.col(0) = s.c * T.col(0) + s.s * T.col(1);
                s.X.R.col(1) = s.c * T.col(1) - s.s * T.col(0);
                s.X.R.col(2) = T.col(2);
            } else {
                s.X.R = T * axis_rot(nd.axis, qk);
            }
            s.X.p = nd.X_tree.p;
            break;
        case NodeKind::Prismatic:
            s.X.R = T;
            s.X.p = nd.X_tree.p + T * (nd.axis * qk);
            break;
        default:
            s.X = nd.X_tree;
            break;
        }
        // In the base frame: R0 = R0_parent R; with R = T Rz, R0_parent T
        // only moves and negates columns.
        const Mat3 &P = ps.X0.R;
        if (nd.step_rot == ROT_PERM_Z || nd.step_rot == ROT_PERM) {
            Vec3 c0 = nd.sgn[0] * P.col(nd.perm[0]), c1 = nd.sgn[1] * P.col(nd.perm[1]);
            if (nd.step_rot == ROT_PERM_Z) {
                s.X0.R.col(0) = s.c * c0 + s.s * c1;
                s.X0.R.col(1) = s.c * c1 - s.s * c0;
            } else {
                s.X0.R.col(0) = c0;
                s.X0.R.col(1) = c1;
            }
            s.X0.R.col(2) = nd.sgn[2] * P.col(nd.perm[2]);
        } else {
            s.X0.R = P * s.X.R;
        }
        const Vec3 &xp = s.X.p;
        s.X0.p = ps.X0.p + P.col(0) * xp[0] + P.col(1) * xp[1] + P.col(2) * xp[2];
        // Parent twist moved to this origin, then rotated into this frame.
        V3 w, v, g;
        if (nd.step_rot == ROT_GENERAL) {
            const V3 pw = ld(ps.w);
            w = down(s, pw);
            v = down(s, add(ld(ps.v), cross(pw, ld(xp))));
            g = down(s, ld(ps.g));
        } else {
            // Rᵀ = Rzᵀ Tᵀ: Tᵀ picks and negates the parent's stored values,
            // and (Tᵀa) × (Tᵀp) = Tᵀ(a × p) with Tᵀp fixed (Node::pT).
            const V3 uw = gather(nd, ps.w), uv = add(gather(nd, ps.v), cross(uw, ld(nd.pT))),
                     ug = gather(nd, ps.g);
            if (nd.step_rot == ROT_PERM_Z) {
                w = rz_t(s, uw);
                v = rz_t(s, uv);
                g = rz_t(s, ug);
            } else {
                w = uw;
                v = uv;
                g = ug;
            }
        }
        if (nd.kind == NodeKind::Revolute)
            w = add(w, mul(qdk, ld(nd.axis)));
        else if (nd.kind == NodeKind::Prismatic)
            v = add(v, mul(qdk, ld(nd.axis)));
        st(s.w, w);
        st(s.v, v);
        st(s.g, g);
    }
}

void momentum_pass(const cd_model &m, cd_ws &ws, bool joints_only)
{
    // Plain 3-double values (V3) that stay in registers: the subtree sums
    // flow child to parent through memory, each written and read back whole
    // by the same kind of access, never through temporaries the compiler
    // spills in pieces and reloads in pairs (a stalled store-to-load
    // forward on every node of the chain).
    const int N = (int)m.nodes.size();
    ws.ns[0].hL.setZero();
    ws.ns[0].hH.setZero();
    ws.ns[0].C.setZero();
    ws.ns[0].M = 0;
    for (int k = 1; k < N; k++) {
        NodeState &s = ws.ns[k];
        s.hL.setZero();
        s.hH.setZero();
        s.C.setZero();
        s.M = 0;
    }
    for (int k = N - 1; k >= 1; k--) {
        const Node &nd = m.nodes[k];
        const Inertia &I = ws.inertia[k];
        NodeState &s = ws.ns[k];
        const V3 v = ld(s.v), w = ld(s.w), g = ld(s.g), mc = ld(I.mc);
        // The subtree's mass, summed here from ws.inertia (a payload changes it).
        const double Ms = I.m + s.M;
        // This body's momentum and first moment, and the subtrees below.
        const V3 hL = add(add(mul(I.m, v), cross(w, mc)), ld(s.hL));
        const V3 hH = add(add(sym_mul(I.IO, w), cross(mc, v)), ld(s.hH));
        const V3 C = add(mc, ld(s.C));
        st(s.hL, hL);
        st(s.hH, hH);
        st(s.C, C);
        // n = Sᵀ(v ×* h − w) with the gravity wrench w = [M g; C × g].
        switch (nd.kind) {
        case NodeKind::Revolute:
            if (nd.axis_z) {
                ws.pbar[nd.coord] = hH.z;
                ws.nbar[nd.coord] = cross_z(v, hL) + cross_z(w, hH) - cross_z(C, g);
            } else {
                const V3 a = ld(nd.axis);
                ws.pbar[nd.coord] = dot(a, hH);
                ws.nbar[nd.coord] = dot(a, sub(add(cross(v, hL), cross(w, hH)), cross(C, g)));
            }
            break;
        case NodeKind::Prismatic: {
            const V3 a = ld(nd.axis);
            ws.pbar[nd.coord] = dot(a, hL);
            ws.nbar[nd.coord] = dot(a, sub(cross(w, hL), mul(Ms, g)));
            break;
        }
        case NodeKind::Sensor6:
            if (!joints_only) {
                const V3 nf = sub(cross(w, hL), mul(Ms, g));
                const V3 nm = sub(add(cross(v, hL), cross(w, hH)), cross(C, g));
                double *p = ws.pbar + nd.coord, *n = ws.nbar + nd.coord;
                p[0] = hL.x, p[1] = hL.y, p[2] = hL.z, p[3] = hH.x, p[4] = hH.y, p[5] = hH.z;
                n[0] = nf.x, n[1] = nf.y, n[2] = nf.z, n[3] = nm.x, n[4] = nm.y, n[5] = nm.z;
            }
            break;
        case NodeKind::Sensor1:
            if (!joints_only) {
                const V3 a = ld(nd.axis);
                ws.pbar[nd.coord] = dot(a, hH);
                ws.nbar[nd.coord] = dot(a, sub(add(cross(v, hL), cross(w, hH)), cross(C, g)));
            }
            break;
        case NodeKind::Root:
            break;
        }
        // Hand the subtree's momentum and first moment to the parent (X*).
        NodeState &ps = ws.ns[nd.parent];
        ps.M += Ms;
        if (nd.step_rot == ROT_GENERAL) {
            const V3 p = ld(s.X.p);
            const V3 L = up(s, hL);
            st(ps.hL, add(ld(ps.hL), L));
            st(ps.hH, add(ld(ps.hH), add(up(s, hH), cross(p, L))));
            st(ps.C, add(ld(ps.C), add(up(s, C), mul(Ms, p))));
        } else {
            const V3 pT = ld(nd.pT);
            V3 a = hL, b = hH, c = C;
            if (nd.step_rot == ROT_PERM_Z) {
                a = rz(s, hL);
                b = rz(s, hH);
                c = rz(s, C);
            }
            b = add(b, cross(pT, a));
            c = add(c, mul(Ms, pT));
            scatter_add(nd, ps.hL, a);
            scatter_add(nd, ps.hH, b);
            scatter_add(nd, ps.C, c);
        }
    }
}

void newton_euler(const cd_model &m, cd_ws &ws, const double *qdd, double *tau)
{
    const int N = (int)m.nodes.size();
    ws.ns[0].aL.setZero();
    ws.ns[0].aA.setZero();
    ws.ns[0].fF.setZero();
    ws.ns[0].fM.setZero();
    for (int k = 1; k < N; k++) {
        const Node &nd = m.nodes[k];
        NodeState &s = ws.ns[k];
        const NodeState &ps = ws.ns[nd.parent];
        const Mat3 Rt = s.X.R.transpose();
        // Spatial acceleration: parent's, transformed, plus S qdd + v × S qd.
        s.aA = Rt * ps.aA;
        s.aL = Rt * (ps.aL + ps.aA.cross(s.X.p));
        if (nd.joint >= 0) {
            double qdk = ws.qd[nd.joint], qddk = qdd[nd.joint];
            if (nd.kind == NodeKind::Revolute) {
                Vec3 sa = nd.axis * qdk;      // S qd = [0; a qd]
                s.aA += nd.axis * qddk + s.w.cross(sa);
                s.aL += s.v.cross(sa);
            } else {
                Vec3 sl = nd.axis * qdk;      // S qd = [a qd; 0]
                s.aL += nd.axis * qddk + s.w.cross(sl);
            }
        }
        // Own body: I a + v ×* (I v) − f_grav.
        const Inertia &I = ws.inertia[k];
        Vec3 L = I.m * s.v + s.w.cross(I.mc);
        Vec3 H = I.IO * s.w + I.mc.cross(s.v);
        Vec3 aL = I.m * s.aL + s.aA.cross(I.mc);
        Vec3 aH = I.IO * s.aA + I.mc.cross(s.aL);
        const Vec3 &g = s.g;
        s.fF = aL + s.w.cross(L) - I.m * g;
        s.fM = aH + s.v.cross(L) + s.w.cross(H) - I.mc.cross(g);
    }
    for (int k = N - 1; k >= 1; k--) {
        const Node &nd = m.nodes[k];
        NodeState &s = ws.ns[k];
        if (tau && nd.joint >= 0)
            tau[nd.joint] = nd.kind == NodeKind::Revolute ? nd.axis.dot(s.fM) : nd.axis.dot(s.fF);
        NodeState &ps = ws.ns[nd.parent];
        Vec3 F = s.X.R * s.fF;
        ps.fF += F;
        ps.fM += s.X.R * s.fM + s.X.p.cross(F);
    }
}

// Motion subspace of a real joint's node, [lin; ang].
static Vec6 joint_S(const Node &nd)
{
    Vec6 S = Vec6::Zero();
    if (nd.kind == NodeKind::Revolute)
        S.tail<3>() = nd.axis;
    else
        S.head<3>() = nd.axis;
    return S;
}

void crba(const cd_model &m, cd_ws &ws)
{
    const int N = (int)m.nodes.size();
    const int n = m.n;
    Mat6 *Ic = ws.Ic6;
    for (int k = 0; k < N; k++)
        Ic[k] = k ? ws.inertia[k].matrix() : Mat6::Zero();
    for (int k = N - 1; k >= 1; k--) {
        Mat6 X = motion_transform(ws.ns[k].X);
        Ic[m.nodes[k].parent] += X.transpose() * Ic[k] * X;
    }
    ws.M.setZero(n, n);
    for (int k = 1; k < N; k++) {
        const Node &nd = m.nodes[k];
        if (nd.joint < 0)
            continue;
        Vec6 F = Ic[k] * joint_S(nd);
        ws.M(nd.joint, nd.joint) = joint_S(nd).dot(F);
        int j = k;
        while (m.nodes[j].parent > 0) {
            F = motion_transform(ws.ns[j].X).transpose() * F;
            j = m.nodes[j].parent;
            if (m.nodes[j].joint >= 0) {
                double v = joint_S(m.nodes[j]).dot(F);
                ws.M(nd.joint, m.nodes[j].joint) = v;
                ws.M(m.nodes[j].joint, nd.joint) = v;
            }
        }
    }
}

// A wrench [f; mo] in frame k moved to the parent frame (X = pose of k in it).
static inline void wrench_to_parent(const Pose &X, Vec3 &f, Vec3 &mo)
{
    f = X.R * f;
    mo = X.R * mo + X.p.cross(f);
}

// The momentum [L; H] of inertia I moving with twist [v; w].
static inline void momentum_of(const Inertia &I, const Vec3 &v, const Vec3 &w, Vec3 &L, Vec3 &H)
{
    L = I.m * v + w.cross(I.mc);
    H = I.IO * w + I.mc.cross(v);
}

void sensor_jump_matrix(const cd_model &m, cd_ws &ws)
{
    // Extended mass matrix entries by composite rigid bodies: the subtree
    // inertia of node k moving with k's motion subspace is a wrench; carried
    // towards the root, its projection on an ancestor's subspace is the
    // entry between the two coordinates (joint-joint: M; joint-sensor: the
    // sensor rows M̄_sq, from a joint below the sensor or from the sensor's
    // own subtree for joints above it).
    const int N = (int)m.nodes.size(), n = m.n, nsc = m.nbar - m.n;
    Inertia *Ic = ws.Ic;
    for (int k = 1; k < N; k++)
        Ic[k] = ws.inertia[k];   // with the payload, as every pass
    for (int k = N - 1; k >= 1; k--)
        if (m.nodes[k].parent > 0)
            Ic[m.nodes[k].parent] += Ic[k].to_parent(ws.ns[k].X);
    // The sensor rows M̄_sq, transposed: Msq(j, r) is row r's entry of joint j
    // (the right-hand sides of the solve below).
    MatN &Msq = ws.rhs;
    Msq.setZero();
    ws.M.setZero();
    auto project = [&](const Node &nd, const Vec3 &f, const Vec3 &mo) {
        return nd.kind == NodeKind::Revolute ? nd.axis.dot(mo) : nd.axis.dot(f);
    };
    for (int k = 1; k < N; k++) {
        const Node &nd = m.nodes[k];
        if (nd.joint >= 0) {
            Vec3 f, mo;
            if (nd.kind == NodeKind::Revolute)
                momentum_of(Ic[k], Vec3::Zero(), nd.axis, f, mo);
            else
                momentum_of(Ic[k], nd.axis, Vec3::Zero(), f, mo);
            ws.M(nd.joint, nd.joint) = project(nd, f, mo);
            for (int a = k; m.nodes[a].parent > 0;) {
                wrench_to_parent(ws.ns[a].X, f, mo);
                a = m.nodes[a].parent;
                const Node &an = m.nodes[a];
                if (an.joint >= 0) {
                    double v = project(an, f, mo);
                    ws.M(nd.joint, an.joint) = v;
                    ws.M(an.joint, nd.joint) = v;
                } else if (an.kind == NodeKind::Sensor6) {
                    for (int i = 0; i < 3; i++) {
                        Msq(nd.joint, an.coord - n + i) = f[i];
                        Msq(nd.joint, an.coord - n + 3 + i) = mo[i];
                    }
                } else if (an.kind == NodeKind::Sensor1) {
                    Msq(nd.joint, an.coord - n) = an.axis.dot(mo);
                }
            }
        } else if (nd.sensor >= 0) {
            const int dof = nd.kind == NodeKind::Sensor6 ? 6 : 1;
            for (int c = 0; c < dof; c++) {
                Vec3 v = Vec3::Zero(), w = Vec3::Zero();
                if (dof == 1)
                    w = nd.axis;
                else if (c < 3)
                    v[c] = 1;
                else
                    w[c - 3] = 1;
                Vec3 f, mo;
                momentum_of(Ic[k], v, w, f, mo);
                for (int a = k; m.nodes[a].parent > 0;) {
                    wrench_to_parent(ws.ns[a].X, f, mo);
                    a = m.nodes[a].parent;
                    const Node &an = m.nodes[a];
                    if (an.joint >= 0)
                        Msq(an.joint, nd.coord - n + c) = project(an, f, mo);
                }
            }
        }
    }
    // B = M̄_sq M⁻¹: M is symmetric positive definite, so Bᵀ = M⁻¹ M̄_sqᵀ, one
    // Cholesky solve with every sensor coordinate as a right-hand side.
    ws.llt.compute(ws.M);
    ws.llt.solveInPlace(Msq);
    for (int r = 0; r < nsc; r++)
        for (int j = 0; j < n; j++)
            ws.B[(size_t)r * n + j] = Msq(j, r);
}

void gravity_torque(const cd_model &m, cd_ws &ws, double *g)
{
    // n at zero velocity is g(q); run the momentum pass on a resting copy.
    const int N = (int)m.nodes.size();
    for (int k = 0; k < N; k++) {
        ws.ns[k].v.setZero();
        ws.ns[k].w.setZero();
    }
    momentum_pass(m, ws, true);
    for (int j = 0; j < m.n; j++)
        g[j] = ws.nbar[j];
}

void coriolis_matrix(const cd_model &m, cd_ws &ws, double *Cout)
{
    const int N = (int)m.nodes.size();
    const int n = m.n;
    // Base-frame (spatial) joint axes s_j, body twists V_b and their rates.
    // On demand, not real-time: the arrays are allocated here.
    std::vector<Vec6> s0(n), sd0(n), V0(N);
    std::vector<Mat6> Xinv(N);   // X_{k←0}: base twists → node k
    std::vector<Mat6> Xfwd(N);   // X_{0←k}: node twists → base
    for (int k = 0; k < N; k++) {
        Xinv[k] = motion_transform(ws.ns[k].X0);
        Xfwd[k] = motion_transform(ws.ns[k].X0.inverse());
        Vec6 vk;
        vk << ws.ns[k].v, ws.ns[k].w;
        V0[k] = Xfwd[k] * vk;
    }
    for (int k = 1; k < N; k++) {
        const Node &nd = m.nodes[k];
        if (nd.joint < 0)
            continue;
        s0[nd.joint] = Xfwd[k] * joint_S(nd);
        sd0[nd.joint] = crm(V0[k], s0[nd.joint]);
    }
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
    Eigen::Matrix<double, 6, Eigen::Dynamic> Jb(6, n), Jdb(6, n);
    for (int b = 1; b < N; b++) {
        if (ws.inertia[b].m == 0 && ws.inertia[b].IO.isZero())
            continue;
        Jb.setZero();
        Jdb.setZero();
        for (int j = b; j > 0; j = m.nodes[j].parent) {
            int jj = m.nodes[j].joint;
            if (jj >= 0) {
                Jb.col(jj) = s0[jj];
                Jdb.col(jj) = sd0[jj];
            }
        }
        Mat6 I0 = Xinv[b].transpose() * ws.inertia[b].matrix() * Xinv[b];
        Eigen::Matrix<double, 6, Eigen::Dynamic> A = I0 * Jdb + crf_matrix(V0[b]) * I0 * Jb;
        C += Jb.transpose() * A;
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            Cout[i * n + j] = C(i, j);
}

} // namespace cd
