// core/observer.cpp - cd_step: the extended / classical momentum observer and
// the acceleration-based baseline, and the workspace functions.
//
// Discrete update. Over one step (t_{k-1}, t_k] of length Δt the momentum
// balance ṗ̄ = τ̄ − n̄ + τ̄_ext integrates exactly to
//
//   p̄_k − p̄_{k−1} = ∫ (τ̄ − n̄) dt + ∫ τ̄_ext dt,
//
// so e_k = (p̄_k − p̄_{k−1} − ∫(τ̄ − n̄) dt) / Δt is the mean external force of
// the step, and the residual is a first-order filter of it. How well ∫(τ̄ − n̄)
// is known decides the error, and depends on how the inputs behave between
// samples (observer.discretization):
//
//  zoh (default): the joint torques are a zero-order-held actuation — the
//    sample at t_{k−1} acts unchanged until t_k (the simulator's actuation, a
//    current-controlled drive's). Then
//      ∫ τ_j dt = Δt τ_{j,k−1}                               exactly;
//      ∫ n̄ dt   = Δt (n̄_k + n̄_{k−1}) / 2                    n̄(q, q̇) is smooth;
//    an F/T sensor's transmitted wrench is smooth within a step but jumps at
//    each tick with the actuation: with M̄_sq the sensor rows of the extended
//    mass matrix, τ_s jumps by M̄_sq Δq̈ = B Δτ, B = M̄_sq M⁻¹, so its sample at
//    t_k (taken after the jump) exceeds the value the step ended with by B Δτ_k:
//      ∫ τ_s dt = Δt (τ_{s,k−1} + τ_{s,k} − B (τ_k − τ_{k−1})) / 2.
//    The trapezoid without that term leaves Δt/2 · B τ̇ in every sensor
//    residual (1e-2 N in the paper's decoupling run at 8 kHz, halving at
//    16 kHz); with it the error is second order (1e-6 N). B moves with q
//    only and is refreshed every kJumpRefreshTicks steps. The residual is the
//    exact discretization of ṙ = K(τ_ext − r) for an external force held over
//    the step:
//      r_k = a r_{k−1} + (1 − a) e_k,   a = exp(−K Δt),
//    stable for every K > 0 and every Δt (0 < a < 1).
//  trapezoid: every input is a sample of a smooth signal (e.g. link-side
//    torque sensors): the trapezoid on all of τ̄ − n̄ and the Tustin filter
//      r_k = ((1 − KΔt/2) r_{k−1} + KΔt e_k) / (1 + KΔt/2),
//    which is the trapezoidal rule on both integrals of
//    r = K(p̄ − p̄_0 − ∫(τ̄ − n̄ + r)dt); stable for every K > 0, second order.
//
// Two residuals come out of the same pass: r with the identification gains
// (observer.gains; accurate, slow: localization and the joint check) and rd
// with the detection gain (observer.detect_gain; fast, noisier: detection).
// The detection innovation takes every measured torque and wrench as the
// median of its last three samples: a single-sample outlier (an EMI spike,
// a corrupted gauge) never reaches the detector, for one tick of delay; it
// would otherwise ring through the fast filter for 1/K. Then, with
// observer.velocity_filter, through the joint modules' velocity filter: the
// momentum is computed from filtered (delayed) velocities, so without it a
// contact reaches a residual earlier through the F/T reading than through
// the momentum, by a different share for every sensor, and the difference
// of two sensors' fast residuals (a segment's wrench) rings at every contact
// change on the other segment; delayed alike, they cancel. The
// identification residual uses the samples as they are (its bandwidth is
// far below the filter's, and a lag of the readings against the momentum
// would cost it its accuracy).
//
// A change of the model between two steps (a payload attached or removed,
// cd_ws_apply_payload) changes p̄ and n̄ as functions of (q, q̇): p̄' = p̄ + Δp̄,
// n̄' = n̄ + Δn̄. Both rules above are linear in the innovation e_k and a step
// depends on the past only through the residuals, p̄_{k−1}, n̄_{k−1} and the
// torque samples.
//  - Momentum. Left as it is, the first step after the change would
//    difference p̄'_k against the old p̄_{k−1}: e would jump by
//    Δp̄(q_{k−1}, q̇_{k−1}) / Δt, the residual by (1 − a) times that, about K
//    times the payload's own momentum (2 kg at 0.03 m/s, the slowest motion
//    set_payload allows, is 3.6 N at K = 60/s, 90 N for the 1500/s detection
//    residual). Re-basing p̄_{k−1} += Δp̄(x_{k−1}), x_{k−1} the last step's q
//    and q̇, makes the momentum continuous: the integrator goes on as if the
//    observer had run on the new inertia all along.
//  - Load. n̄_{k−1} is kept as the old model made it: the first interval
//    takes the trapezoid of n̄ from the old model at its start to the new one
//    at its end, which is the trapezoid the readings make of a load attached
//    at the first sample after the change (at rest Δτ̄_s = Δn̄_s, and the
//    payload cancels exactly in the innovation). A grasp whose command takes
//    effect at the sample the part's weight first shows leaves no trace; one
//    off by whole samples leaves the weight times those samples, filtered, as
//    any load step would.
//  - B = M̄_sq M⁻¹ depends on the inertias: it is recomputed at the next step.
//  - The detection innovation compares n̄ with readings delayed by the median
//    of three and the velocity filter: the part's load reaches them a tick
//    and the filter's lag later than it reaches n̄', and the fast residual
//    would show the difference (the weight, for a few ticks: a contact on
//    the tool). So the step Δn̄(x_{k−1}) is put through the same median and
//    filter, and until they have settled the detection path takes n̄ minus
//    what of Δn̄ has not come through yet.
// From then on r − r' = a^j (r_{k−1} − r'_{k−1}) − a^{j−1} c Δn̄(x_{k−1}), c =
// (1 − a)/2, with r' an observer that ran on the new model all along: the old
// model's memory decays as the filter's own transient; nothing jumps
// (tests/unit/core/test_payload.cpp checks the identity against such an
// observer, and that without the re-base the residual jumps by the momentum
// term).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <Eigen/Cholesky>

#include "core/dynamics.hpp"

using namespace cd;

extern "C" cd_ws *cd_ws_new(const cd_model *m)
{
    if (!m)
        return nullptr;
    cd_ws *ws = new (std::nothrow) cd_ws();
    if (!ws)
        return nullptr;
    try {
        const int n = m->n, nbar = m->nbar, N = (int)m->nodes.size(), nsc = nbar - n;
        ws->m = m;
        ws->mode = m->mode;
        // Every array sized now, for this model; nothing is sized again.
        ws->ns_store.assign(N, NodeState());
        ws->c_store.assign(nbar, CoordState());
        ws->pc_store.assign(nbar, PayloadChange());
        ws->inertia_store.assign(N, Inertia());
        ws->Ic_store.assign(N, Inertia());
        ws->Ic6_store.assign(N, Mat6::Zero());
        // Each array starts on a 64-byte line (8 doubles): the step reads
        // pairs of them as two-lane values.
        auto line = [](size_t k) { return (k + 7) / 8 * 8; };
        const size_t nd = 7 * line(n) + 2 * line(nbar) + line((size_t)nsc * n) + cd_ws::kScratch * line(nbar) + 8;
        ws->d_store.assign(nd, 0.0);
        double *d = ws->d_store.data();
        d += (8 - ((uintptr_t)d / sizeof(double)) % 8) % 8;
        auto take = [&](size_t k) {
            double *p = d;
            d += line(k);
            return p;
        };
        ws->q = take(n);
        ws->qd = take(n);
        ws->q_prev = take(n);
        ws->qd_prev = take(n);
        ws->pbar = take(nbar);
        ws->nbar = take(nbar);
        ws->B = take((size_t)nsc * n);
        for (double *&t : ws->tmp)
            t = take(nbar);
        ws->zero_n = take(n);
        ws->sn = take(n);
        ws->cs = take(n);
        ws->Ic6 = ws->Ic6_store.data();
        ws->ns = ws->ns_store.data();
        ws->c = ws->c_store.data();
        ws->pc = ws->pc_store.data();
        ws->inertia = ws->inertia_store.data();
        ws->Ic = ws->Ic_store.data();
        ws->M.setZero(n, n);
        ws->b.setZero(n);
        ws->x.setZero(n);
        ws->llt = Eigen::LLT<MatN>(n);
        ws->rhs.setZero(n, nsc);
        cd::loc::init(&ws->contact, m->contact_model);
    } catch (const std::bad_alloc &) {
        delete ws;
        return nullptr;
    }
    ws->initialised = false;
    ws->discretization = m->discretization;
    ws->coef_dt = 0;
    ws->b_age = -1;
    ws->pc_active = false;
    for (int i = 0; i < m->nbar; i++) {
        CoordState &c = ws->c[i];
        c.K = V2{m->gain[i], m->gain_detect[i]};
        c.a0 = V2{std::exp(-m->gain[i] / m->rate_hz), std::exp(-m->gain_detect[i] / m->rate_hz)};
    }
    ws->have_pose = false;
    cd::payload_init(*m, *ws);
    return ws;
}

extern "C" void cd_ws_free(cd_ws *ws) { delete ws; }

extern "C" void cd_observer_reset(cd_ws *ws)
{
    if (ws) {
        ws->initialised = false;
        cd::loc::reset(&ws->contact); // residuals restart from zero: so does detection
    }
}

extern "C" int cd_ws_set_mode(cd_ws *ws, int mode)
{
    if (!ws || mode < CD_MODE_EXTENDED || mode > CD_MODE_BASELINE)
        return CD_EINVAL;
    ws->mode = mode;
    ws->initialised = false;
    cd::loc::reset(&ws->contact);
    return 0;
}

extern "C" int cd_ws_mode(const cd_ws *ws) { return ws ? ws->mode : CD_EINVAL; }

extern "C" int cd_ws_set_discretization(cd_ws *ws, int discretization)
{
    if (!ws || (discretization != CD_DISCRETE_ZOH && discretization != CD_DISCRETE_TRAPEZOID))
        return CD_EINVAL;
    ws->discretization = discretization;
    ws->coef_dt = 0;
    ws->initialised = false;
    cd::loc::reset(&ws->contact);
    return 0;
}

extern "C" int cd_ws_set_detect_gain(cd_ws *ws, double K)
{
    if (!ws || !(K > 0) || !std::isfinite(K))
        return CD_EINVAL;
    for (int i = 0; i < ws->m->nbar; i++) {
        ws->c[i].K[1] = K;
        ws->c[i].a0[1] = std::exp(-K / ws->m->rate_hz);
    }
    ws->coef_dt = 0;
    ws->initialised = false;
    cd::loc::reset(&ws->contact);
    return 0;
}

extern "C" cd_io *cd_io_new(const cd_model *m)
{
    if (!m)
        return nullptr;
    const size_t n = (size_t)m->n;
    // One block: the struct, then the five joint arrays.
    void *p = calloc(1, sizeof(cd_io) + 5 * n * sizeof(double));
    if (!p)
        return nullptr;
    cd_io *io = static_cast<cd_io *>(p);
    double *d = reinterpret_cast<double *>(io + 1);
    io->in.q = d;
    io->in.qd = d + n;
    io->in.tau = d + 2 * n;
    io->out.r_joint = d + 3 * n;
    io->out.r_joint_detect = d + 4 * n;
    io->in.dt = 1.0 / m->rate_hz;
    return io;
}

extern "C" void cd_io_free(cd_io *io) { free(io); }

// exp(−x) for the decay factors: the nominal step's factor is cached, and a
// step that differs by a few microseconds (a measured dt) is corrected by a
// short series instead of calling exp 2·n̄ times per tick.
static inline double decay_ratio(double x)
{
    if (std::fabs(x) > 0.05)
        return std::exp(-x);
    // 1 − x + x²/2 − x³/6 + x⁴/24 − x⁵/120: relative error below 2e-11.
    return 1 + x * (-1 + x * (0.5 + x * (-1.0 / 6 + x * (1.0 / 24 - x / 120))));
}

// A decaying filter state fed exact zeros (a robot at rest in a consistent
// simulation) would sink into subnormal numbers, which cost a hundred times
// a normal operation on x86: below 1e-200 it is zero.
static inline double flush(double x) { return std::fabs(x) < 1e-200 ? 0.0 : x; }

typedef long long V2i __attribute__((vector_size(16)));

// flush() of both lanes (NaN kept, as flush keeps it).
static inline V2 flush(V2 x)
{
    const V2i abs_mask = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
    const V2 ax = (V2)((V2i)x & abs_mask);
    const V2i tiny = ax < (V2){1e-200, 1e-200};
    return (V2)((V2i)x & ~tiny);
}

static inline V2 splat(double x) { return V2{x, x}; }

static inline double median3(double a, double b, double c)
{
    return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

// Per-coordinate decay factors of r and rd for step dt.
static void update_coefficients(const cd_model &m, cd_ws &ws, int nc, double dt)
{
    if (dt == ws.coef_dt)
        return;
    if (ws.discretization == CD_DISCRETE_TRAPEZOID) {
        for (int i = 0; i < nc; i++) {
            CoordState &c = ws.c[i];
            const V2 h = 0.5 * dt * c.K;
            c.a = (1 - h) / (1 + h);
        }
    } else {
        const double dt0 = 1.0 / m.rate_hz;
        for (int i = 0; i < nc; i++) {
            CoordState &c = ws.c[i];
            c.a = c.a0 * V2{decay_ratio(c.K[0] * (dt - dt0)), decay_ratio(c.K[1] * (dt - dt0))};
        }
    }
    ws.coef_dt = dt;
}

static bool finite_input(const cd_model &m, const cd_input &in)
{
    // x·0 is 0 for finite x and NaN otherwise; independent sums, no chain.
    double a = 0, b = 0, c = 0, d = 0;
    for (int j = 0; j < m.n; j++) {
        a += in.q[j] * 0;
        b += in.qd[j] * 0;
        c += in.tau[j] * 0;
    }
    for (size_t s = 0; s < m.sensors.size(); s++)
        for (int i = 0; i < 6; i++)
            d += in.wrench[s][i] * 0;
    return (a + b) + (c + d) == 0;   // any NaN or Inf makes a sum NaN
}

// jump[r] = Σ_j B[r][j] dtau[j] for the nsc rows of B (row stride n), three
// rows at a time (independent sums share each dtau[j]); N > 0: n = N known
// at compile time (the loops unrolled), N = 0: any n.
template <int N>
static void jump_rows(const double *B, int n, int nsc, const V2 *dtau, V2 *jump)
{
    if (N > 0)
        n = N;
    int r = 0;
    for (; r + 3 <= nsc; r += 3, B += 3 * n) {
        V2 a0 = splat(0), a1 = splat(0), a2 = splat(0);
        for (int j = 0; j < n; j++) {
            a0 += B[j] * dtau[j];
            a1 += B[n + j] * dtau[j];
            a2 += B[2 * n + j] * dtau[j];
        }
        jump[r] = a0;
        jump[r + 1] = a1;
        jump[r + 2] = a2;
    }
    for (; r < nsc; r++, B += n) {
        V2 a = splat(0);
        for (int j = 0; j < n; j++)
            a += B[j] * dtau[j];
        jump[r] = a;
    }
}

// Measured virtual-joint forces τ_s (P on D, sensor frame) from the device values.
static void sensor_forces(const cd_model &m, const cd_input &in, double *tau_bar)
{
    for (size_t s = 0; s < m.sensors.size(); s++) {
        const Sensor &S = m.sensors[s];
        if (S.kind == CD_SENSOR_FT6) {
            Vec3 f = S.sign * (S.R_dev * Vec3(in.wrench[s][0], in.wrench[s][1], in.wrench[s][2]));
            Vec3 mm = S.sign * (S.R_dev * Vec3(in.wrench[s][3], in.wrench[s][4], in.wrench[s][5]));
            for (int i = 0; i < 3; i++) {
                tau_bar[S.coord + i] = f[i];
                tau_bar[S.coord + 3 + i] = mm[i];
            }
        } else {
            tau_bar[S.coord] = S.sign * in.wrench[s][0];
        }
    }
}

static void zero_output(const cd_model &m, cd_output *out)
{
    double *rj = out->r_joint, *rjd = out->r_joint_detect;
    memset(out, 0, sizeof *out);
    out->r_joint = rj;
    out->r_joint_detect = rjd;
    for (int j = 0; j < m.n; j++)
        rj[j] = rjd[j] = 0;
}

namespace {

// How a coordinate's step integrates its input (see the top).
enum class Rule { Trapezoid, HeldJoint, HeldSensor };

// One coordinate's update at both bandwidths from one innovation pass:
// ∫(τ̄ − n̄)dt from the samples (identification) and from the detection
// inputs (median of three, filtered), the mean external force of the step,
// and the residual filters r = a r + (1 − a) e. `jump`, `jump_m`: the F/T
// reading's jump with this tick's actuation step (HeldSensor only).
// Lanes [identification, detection] throughout: the inputs u = [τ̄, the
// detection input], the load n̄ (the detection lane less nd_corr), jump =
// [B Δτ, B Δτ_m] (HeldSensor only).
template <Rule R>
inline void update(CoordState &c, double pbar, double nbar, V2 u, double nd_corr, V2 jump, double dt, double h,
                   double inv_dt)
{
    const double n_int = h * (nbar + c.n_prev);
    const V2 n2 = V2{n_int, n_int - nd_corr};
    V2 ui;
    if (R == Rule::Trapezoid)
        ui = h * (u + c.t_prev) - n2;
    else if (R == Rule::HeldJoint)
        ui = dt * c.t_prev - n2;
    else
        ui = h * (u + c.t_prev - jump) - n2;
    const V2 e = (splat(pbar - c.p_prev) - ui) * inv_dt;
    // Both rules have the form r = a r + (1 − a) e (for Tustin,
    // KΔt/(1 + KΔt/2) = 1 − a with a = (1 − KΔt/2)/(1 + KΔt/2)).
    c.r = flush(c.a * c.r + (1 - c.a) * e);
    c.p_prev = pbar;
    c.n_prev = nbar;
    c.t_prev2 = c.t_prev[0];
    c.t_prev = u;
}

} // namespace

int cd::observer_step(const cd_model *mp, cd_ws *ws, const cd_input *in, cd_output *out)
{
    if (!mp || !ws || !in || !out || ws->m != mp || !(in->dt > 0) || !std::isfinite(in->dt))
        return CD_EINVAL;
    const cd_model &m = *mp;
    const int n = m.n, ns = (int)m.sensors.size();
    if (n > 0 && (!in->q || !in->qd || !in->tau || !out->r_joint || !out->r_joint_detect))
        return CD_EINVAL;
    if (!finite_input(m, *in)) {
        zero_output(m, out);
        return CD_ENUM;
    }
    const int mode = ws->mode;
    const bool joints_only = mode != CD_MODE_EXTENDED;
    const int nc = joints_only ? n : m.nbar;   // observed coordinates

    kinematics(m, *ws, in->q, in->qd);
    momentum_pass(m, *ws, joints_only);

    double *tau_bar = ws->tmp[0];
    for (int j = 0; j < n; j++)
        tau_bar[j] = in->tau[j];
    if (!joints_only)
        sensor_forces(m, *in, tau_bar);

    const double dt = in->dt;
    for (int j = 0; j < n; j++) {
        ws->q_prev[j] = in->q[j];
        ws->qd_prev[j] = in->qd[j];
    }
    // A step longer than two periods means samples were missed (a late loop):
    // the held-input rule would hold the last sample over the whole gap, the
    // trapezoid of the two samples at its ends is the better estimate then.
    const bool zoh = ws->discretization == CD_DISCRETE_ZOH && dt <= 2.0 / m.rate_hz;
    CoordState *cs = ws->c;
    if (!ws->initialised) {
        for (int i = 0; i < m.nbar; i++) {
            CoordState &c = cs[i];
            c.p_prev = ws->pbar[i];
            c.n_prev = ws->nbar[i];
            const double t0 = i < nc ? tau_bar[i] : 0;
            c.t_prev = splat(t0);
            c.t_prev2 = t0;
            // The matching filter at rest on the first sample (DF2T states).
            c.vf_s1 = (1 - m.vf_b[0]) * t0;
            c.vf_s2 = (m.vf_b[2] - m.vf_a[1]) * t0;
            c.r = splat(0);
        }
        ws->b_age = -1;
        ws->pc_active = false;
        ws->initialised = true;
    } else {
        update_coefficients(m, *ws, nc, dt);
        // Medians of three samples for the detection innovation, through
        // the velocity filter when there is one.
        double *tm = ws->tmp[1];
        if (m.vf_identity) {
            for (int i = 0; i < nc; i++)
                tm[i] = median3(tau_bar[i], cs[i].t_prev[0], cs[i].t_prev2);
        } else {
            const double b0 = m.vf_b[0], b1 = m.vf_b[1], b2 = m.vf_b[2], a1 = m.vf_a[0], a2 = m.vf_a[1];
            for (int i = 0; i < nc; i++) {
                CoordState &c = cs[i];
                const double x = median3(tau_bar[i], c.t_prev[0], c.t_prev2);
                const double y = b0 * x + c.vf_s1;
                c.vf_s1 = flush(b1 * x - a1 * y + c.vf_s2);
                c.vf_s2 = flush(b2 * x - a2 * y);
                tm[i] = y;
            }
        }
        // The F/T readings' jump with this tick's actuation step (both
        // series): [B Δτ, B Δτ_m], one pass over B's rows.
        V2 *jump = reinterpret_cast<V2 *>(ws->tmp[2]) - n;   // jump[n..nc-1]: in tmp[2] and tmp[3]
        const int nsc = nc - n;
        if (zoh && nsc > 0) {
            if (ws->b_age < 0 || ws->b_age >= kJumpRefreshTicks - 1) {
                sensor_jump_matrix(m, *ws);
                ws->b_age = 0;
            } else {
                ws->b_age++;
            }
            V2 *dtau = reinterpret_cast<V2 *>(ws->tmp[4]);   // tmp[4], tmp[5]
            for (int j = 0; j < n; j++)
                dtau[j] = V2{tau_bar[j], tm[j]} - cs[j].t_prev;
            // The arms' sizes get kernels of their own (n known at compile time).
            if (n == 7)
                jump_rows<7>(ws->B, n, nsc, dtau, jump + n);
            else if (n == 6)
                jump_rows<6>(ws->B, n, nsc, dtau, jump + n);
            else
                jump_rows<0>(ws->B, n, nsc, dtau, jump + n);
        }
        const double h = 0.5 * dt, inv_dt = 1.0 / dt;
        // A payload change's load as the filtered readings show it so far
        // (see the top): nd = n̄ − c, c the part not yet through.
        double *nd_corr = ws->tmp[6];
        if (ws->pc_active) {
            double worst = 0;
            for (int i = 0; i < nc; i++) {
                PayloadChange &p = ws->pc[i];
                const double x = median3(p.in, p.h1, p.h2);
                const double y = m.vf_b[0] * x + p.s1;
                p.s1 = m.vf_b[1] * x - m.vf_a[0] * y + p.s2;
                p.s2 = m.vf_b[2] * x - m.vf_a[1] * y;
                p.h2 = p.h1;
                p.h1 = p.in;
                const double c = p.in - y;
                nd_corr[i] = h * (c + p.prev);
                p.prev = c;
                worst = std::max(worst, std::fabs(c));
            }
            if (worst < 1e-12)
                ws->pc_active = false;   // through: nothing left to correct
        } else {
            for (int i = 0; i < nc; i++)
                nd_corr[i] = 0;
        }
        const double *pb = ws->pbar, *nb = ws->nbar;
        const V2 none = splat(0);
        if (!zoh) {
            for (int i = 0; i < nc; i++)
                update<Rule::Trapezoid>(cs[i], pb[i], nb[i], V2{tau_bar[i], tm[i]}, nd_corr[i], none, dt, h, inv_dt);
        } else {
            for (int i = 0; i < n; i++)
                update<Rule::HeldJoint>(cs[i], pb[i], nb[i], V2{tau_bar[i], tm[i]}, nd_corr[i], none, dt, h, inv_dt);
            for (int i = n; i < nc; i++)
                update<Rule::HeldSensor>(cs[i], pb[i], nb[i], V2{tau_bar[i], tm[i]}, nd_corr[i], jump[i], dt, h,
                                         inv_dt);
        }
    }

    for (int j = 0; j < n; j++) {
        out->r_joint[j] = cs[j].r[0];
        out->r_joint_detect[j] = cs[j].r[1];
    }

    // Baseline: q̈̂ = M⁻¹(τ + r − (Cq̇ + g)), Newton–Euler predicts every
    // sensor's transmitted wrench; residual = prediction − measurement.
    double base_res[CD_MAX_SENSORS][6];
    if (mode == CD_MODE_BASELINE && ns > 0) {
        double *bias = ws->tmp[1];
        newton_euler(m, *ws, ws->zero_n, bias);
        crba(m, *ws);
        for (int j = 0; j < n; j++)
            ws->b[j] = in->tau[j] + cs[j].r[0] - bias[j];
        ws->llt.compute(ws->M);
        ws->x = ws->b;
        ws->llt.solveInPlace(ws->x);
        double *qdd = ws->tmp[2];
        for (int j = 0; j < n; j++)
            qdd[j] = ws->x[j];
        newton_euler(m, *ws, qdd, nullptr);
        double *meas = ws->tmp[3];
        sensor_forces(m, *in, meas);
        for (int s = 0; s < ns; s++) {
            const Sensor &S = m.sensors[s];
            const NodeState &st = ws->ns[S.node];
            if (S.kind == CD_SENSOR_FT6) {
                for (int i = 0; i < 3; i++) {
                    base_res[s][i] = st.fF[i] - meas[S.coord + i];
                    base_res[s][3 + i] = st.fM[i] - meas[S.coord + 3 + i];
                }
            } else {
                double r = S.axis.dot(st.fM) - meas[S.coord];
                for (int i = 0; i < 3; i++) {
                    base_res[s][i] = 0;
                    base_res[s][3 + i] = r * S.axis[i];
                }
            }
        }
    }

    for (int s = 0; s < CD_MAX_SENSORS; s++) {
        double *rs = out->r_sensor[s], *rb = out->r_sensor_base[s], *rbd = out->r_sensor_base_detect[s];
        if (s >= ns) {
            memset(rs, 0, 6 * sizeof(double));
            memset(rb, 0, 6 * sizeof(double));
            memset(rbd, 0, 6 * sizeof(double));
            memset(out->sensor_R[s], 0, 9 * sizeof(double));
            memset(out->sensor_p[s], 0, 3 * sizeof(double));
            continue;
        }
        const Sensor &S = m.sensors[s];
        const Pose &X0 = ws->ns[S.node].X0;
        double rsd[6];
        if (mode == CD_MODE_EXTENDED) {
            if (S.kind == CD_SENSOR_FT6) {
                for (int i = 0; i < 6; i++) {
                    rs[i] = cs[S.coord + i].r[0];
                    rsd[i] = cs[S.coord + i].r[1];
                }
            } else {
                rs[0] = rs[1] = rs[2] = 0;
                rsd[0] = rsd[1] = rsd[2] = 0;
                for (int i = 0; i < 3; i++) {
                    rs[3 + i] = cs[S.coord].r[0] * S.axis[i];
                    rsd[3 + i] = cs[S.coord].r[1] * S.axis[i];
                }
            }
        } else if (mode == CD_MODE_BASELINE) {
            for (int i = 0; i < 6; i++)
                rs[i] = rsd[i] = base_res[s][i];
        } else {
            for (int i = 0; i < 6; i++)
                rs[i] = rsd[i] = 0;
        }
        Vec3 f = X0.R * Vec3(rs[0], rs[1], rs[2]);
        Vec3 mm = X0.R * Vec3(rs[3], rs[4], rs[5]) + X0.p.cross(f);
        Vec3 fd = X0.R * Vec3(rsd[0], rsd[1], rsd[2]);
        Vec3 md = X0.R * Vec3(rsd[3], rsd[4], rsd[5]) + X0.p.cross(fd);
        for (int i = 0; i < 3; i++) {
            rb[i] = f[i];
            rb[3 + i] = mm[i];
            rbd[i] = fd[i];
            rbd[3 + i] = md[i];
            out->sensor_p[s][i] = X0.p[i];
            for (int k = 0; k < 3; k++)
                out->sensor_R[s][3 * i + k] = X0.R(i, k);
        }
    }
    return 0;
}

void cd::observer_rebase(const cd_model &m, cd_ws &ws, int node, const Inertia &old)
{
    if (!ws.initialised)
        return;   // the next step initialises on the new inertia
    const bool joints_only = ws.mode != CD_MODE_EXTENDED;
    const int nc = joints_only ? m.n : m.nbar;
    // p̄ of the last step's state on the old and on the new inertia.
    double *p_old = ws.tmp[0], *n_old = ws.tmp[1];
    const Inertia now = ws.inertia[node];
    ws.inertia[node] = old;
    kinematics(m, ws, ws.q_prev, ws.qd_prev);
    momentum_pass(m, ws, joints_only);
    for (int i = 0; i < nc; i++)
        p_old[i] = ws.pbar[i];
    // Momentum re-based; the last step's load (n_prev) kept, B recomputed
    // (see the top).
    for (int i = 0; i < nc; i++)
        n_old[i] = ws.nbar[i];   // the old inertia's, from the pass above
    ws.inertia[node] = now;
    momentum_pass(m, ws, joints_only);
    for (int i = 0; i < nc; i++) {
        ws.c[i].p_prev += ws.pbar[i] - p_old[i];
        if (!ws.pc_active)
            ws.pc[i] = PayloadChange();
        ws.pc[i].in += ws.nbar[i] - n_old[i];
    }
    ws.pc_active = true;
    ws.b_age = -1;
}

extern "C" int cd_step(const cd_model *mp, cd_ws *ws, const cd_input *in, cd_output *out)
{
    int rc = cd::observer_step(mp, ws, in, out);
    if (rc)
        return rc;
    const cd_model &m = *mp;
    // Isolation, detection, localization (core/localize.hpp), on the node
    // poses this step's kinematics left in ws.
    cd::loc::step(m.contact_model, &ws->contact, out->r_sensor_base, out->r_joint, out->r_sensor_base_detect,
                  out->r_joint_detect, cd::loc::PoseSource{reinterpret_cast<const unsigned char *>(&ws->ns[0].X0), sizeof(NodeState)},
                  &out->contacts);
    return 0;
}

extern "C" int cd_ws_link_pose(const cd_ws *ws, int link, double R[9], double p[3])
{
    if (!ws || !R || !p || link < 0 || link >= (int)ws->m->links.size())
        return CD_EINVAL;
    // Composed on demand from the last step's node poses: the step itself
    // does not pay for links nobody asks about.
    const Link &L = ws->m->links[link];
    Pose P = ws->have_pose ? ws->ns[L.node].X0 * L.in_node : Pose();
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++)
            R[3 * i + k] = P.R(i, k);
        p[i] = P.p[i];
    }
    return 0;
}
