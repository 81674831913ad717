// core/dynamics.hpp - the workspace and the dynamics algorithms on the tree of
// core/model.hpp.
//
//  - kinematics(): forward pass: node poses (relative and in the base frame),
//    body twists v_k and gravity (node frame), from q and qd.
//  - momentum_pass(): backward pass after kinematics(): subtree momentum h_k
//    and first moment (hence gravity wrench w_k) in every node frame, then
//    for every coordinate p = Sᵀh and n = Sᵀ(v ×* h − w) (docs/design.md).
//    O(N), no matrix, no inverse; about 1.6 kflop on the reference rig.
//  - newton_euler(): inverse dynamics for a given qdd (sensor coordinates have
//    zero acceleration): the wrench every joint (real or virtual) transmits to
//    its subtree, Sᵀ of which is the joint force.
//  - crba(): joint-space mass matrix by composite rigid bodies.
//  - coriolis_matrix(): the full C(q, qd) with Ṁ = C + Cᵀ, from body Jacobians
//    (C = Σ_b J_bᵀ (I_b J̇_b + (v_b ×* I_b) J_b), base-frame quantities).
// All arrays are fixed-size members of cd_ws: none of these functions
// allocates. Every one reads the node inertias from ws.inertia (the model's,
// with the workspace's payload), never from m.nodes.
#ifndef CONTACTD_CORE_DYNAMICS_HPP
#define CONTACTD_CORE_DYNAMICS_HPP

#include "core/model.hpp"

namespace cd {

constexpr int MAX_NODES = CD_MAX_JOINTS + CD_MAX_SENSORS + 1;

using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, CD_MAX_JOINTS, CD_MAX_JOINTS>;
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, CD_MAX_JOINTS, 1>;

struct NodeState {
    Pose X;        // node in parent frame at the current q
    Pose X0;       // node in the base frame
    Vec3 v, w;     // twist: linear, angular (node frame)
    Vec3 g;        // gravity (acceleration) in the node frame
    double c, s;   // cos, sin of the joint angle (revolute about z)
    Vec3 hL, hH;   // subtree momentum: linear, angular about the node origin
    Vec3 C;        // subtree first moment Σ m_b c_b about the node origin
    double M;      // subtree mass Σ m_b, from ws.inertia (the payload's too);
                   // the subtree's gravity wrench is [M g; C × g]
    Vec3 aL, aA;   // spatial acceleration (Newton–Euler only)
    Vec3 fF, fM;   // transmitted wrench (Newton–Euler only)
};

} // namespace cd

struct cd_ws {
    const cd_model *m;
    int mode;
    cd::NodeState ns[cd::MAX_NODES];
    double q[CD_MAX_JOINTS], qd[CD_MAX_JOINTS];
    double pbar[CD_MAX_COORDS], nbar[CD_MAX_COORDS];
    // observer state (core/observer.cpp)
    bool initialised;
    int discretization;           // cd_discretization of this workspace
    double p_prev[CD_MAX_COORDS]; // p̄ of the previous step
    double n_prev[CD_MAX_COORDS]; // n̄ of the previous step
    double t_prev[CD_MAX_COORDS]; // τ̄ of the previous step
    double t_prev2[CD_MAX_COORDS];// τ̄ two steps back
    double tm_prev[CD_MAX_COORDS];// detection input of the previous step (median of three, filtered)
    double vf_s1[CD_MAX_COORDS], vf_s2[CD_MAX_COORDS]; // its velocity-matching filter state
    double r[CD_MAX_COORDS];      // identification residuals
    double rd[CD_MAX_COORDS];     // detection residuals
    double coef_dt;               // the step for which a[], ad[] hold (0: none)
    double a[CD_MAX_COORDS], ad[CD_MAX_COORDS]; // per-step decay of r, rd
    double a0[CD_MAX_COORDS], ad0[CD_MAX_COORDS]; // exp(−K/rate_hz): the nominal step's
    double gain_detect[CD_MAX_COORDS];            // detection gains (the model's, or set)
    // Held actuation: the sensor coordinates' step response to a step of the
    // joint torques, B = M̄_sq M⁻¹ (rows: sensor coordinates n..n̄-1),
    // refreshed every kJumpRefreshTicks steps (it moves with q only).
    double B[6 * CD_MAX_SENSORS][CD_MAX_JOINTS];
    int b_age;                    // steps since B was computed (< 0: never)
    double q_prev[CD_MAX_JOINTS], qd_prev[CD_MAX_JOINTS]; // inputs of the last step (payload re-base)
    // A payload change's Δn̄ as the detection path's measured inputs show
    // it (median of three, velocity filter): n̄ − (Δn̄ − that) is what the
    // detection innovation compares the filtered readings with until the
    // filter has settled (core/observer.cpp).
    bool pc_active;
    double pc_in[CD_MAX_COORDS], pc_h1[CD_MAX_COORDS], pc_h2[CD_MAX_COORDS];
    double pc_s1[CD_MAX_COORDS], pc_s2[CD_MAX_COORDS], pc_prev[CD_MAX_COORDS];
    // scratch for the baseline mode and the inspection functions
    cd::MatN M;
    cd::VecN b, x;
    bool have_pose;               // ns[].X0 holds a step's kinematics
    // The node inertias every algorithm uses: the model's, with the active
    // payload added to its node (core/payload.cpp).
    cd::Inertia inertia[cd::MAX_NODES];
    cd_payload payload;           // the active payload (mass 0: none)
    int payload_node;             // node carrying it, -1 none
    cd::loc::State contact;       // detection state of the contact step (core/localize.hpp)
};

namespace cd {

// Once per model, after its tree and inertias are final (cd_model_load):
// X_tree rotations within 1e-15 of a signed permutation are made exactly
// that (π/2 written in decimal leaves 2e-16 where a 0 is meant) and marked
// for the step's cheaper products.
void prepare_nodes(cd_model &m);
// Forward kinematics, twists and gravity in every node frame for joint
// values q, qd (n each).
void kinematics(const cd_model &m, cd_ws &ws, const double *q, const double *qd);
// Backward pass: fills ws.pbar, ws.nbar (all n̄ coordinates). With
// joints_only, sensor coordinates are skipped (classical observer).
void momentum_pass(const cd_model &m, cd_ws &ws, bool joints_only);
// Newton–Euler after kinematics(): transmitted wrench of every node for joint
// accelerations qdd (n) and gravity; fills ns[k].fF/fM. tau (n, may be NULL)
// receives the real joints' forces.
void newton_euler(const cd_model &m, cd_ws &ws, const double *qdd, double *tau);
// Mass matrix into ws.M (n×n) after kinematics().
void crba(const cd_model &m, cd_ws &ws);
// Gravity torques g (n) after kinematics() (qd is irrelevant).
void gravity_torque(const cd_model &m, cd_ws &ws, double *g);
// Full Coriolis matrix (n×n, row-major) after kinematics().
void coriolis_matrix(const cd_model &m, cd_ws &ws, double *C);
// After kinematics(): B = M̄_sq M⁻¹ into ws.B, the response of every sensor
// coordinate's transmitted wrench to a step of the joint torques (composite
// inertias, the extended mass matrix's sensor rows, a Cholesky solve).
// Allocation-free, bounded; ws.M is used as scratch.
void sensor_jump_matrix(const cd_model &m, cd_ws &ws);
// Steps between two computations of ws.B (it changes with q only, slowly:
// on the paper's decoupling run a B up to 128 steps (16 ms) old leaves
// 1.9e-4 N at the end-effector, recomputed every step 1.7e-6 N, without the
// correction 9.6e-3 N). Each computation costs about 4 µs; every 128th step
// keeps the step's 99th percentile clear of it (make bench).
constexpr int kJumpRefreshTicks = 128;

// The inertia of one node changed between two steps (cd_ws_apply_payload):
// re-base the observer state so that the next step continues as an observer
// on the new inertia would (core/observer.cpp). ws.inertia[node] holds the
// new inertia, `old` the one of the steps so far. Allocation-free.
void observer_rebase(const cd_model &m, cd_ws &ws, int node, const Inertia &old);
// A new workspace's node inertias: the model's, with the start-up payload
// (core/payload.cpp).
void payload_init(const cd_model &m, cd_ws &ws);

// The observer part of cd_step (kinematics, p̄/n̄, observer update, residuals
// in the base frame, sensor poses), without the contact step; same contract
// as cd_step. cd_step = observer_step + the contact step.
int observer_step(const cd_model *m, cd_ws *ws, const cd_input *in, cd_output *out);

} // namespace cd
#endif
