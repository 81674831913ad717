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

#include <vector>

#include <Eigen/Cholesky>

#include "core/model.hpp"

namespace cd {

using MatN = Eigen::MatrixXd;
using VecN = Eigen::VectorXd;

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

// Two doubles as one value: the identification and the detection lane of a
// coordinate, updated by the same instructions (GCC/Clang vector extension;
// two lanes of any 128-bit unit, or scalar code where there is none).
typedef double V2 __attribute__((vector_size(16)));

// The observer's state of one coordinate (core/observer.cpp), kept together
// so that a coordinate's update reads and writes one place. Lane 0 is the
// identification residual's, lane 1 the detection residual's.
struct CoordState {
    V2 t_prev;        // [τ̄, detection input (median of three, filtered)] of the previous step
    V2 r;             // [r, rd]: the residuals
    V2 a;             // [a, ad]: per-step decay of r, rd
    V2 a0;            // exp(−K/rate_hz): the nominal step's
    V2 K;             // gains: identification (the model's), detection (the model's, or set)
    double p_prev;    // p̄ of the previous step
    double n_prev;    // n̄ of the previous step
    double t_prev2;   // τ̄ two steps back
    double vf_s1, vf_s2; // the detection input's velocity-matching filter state
    double pad_;
};

// A payload change's Δn̄ on its way through the detection path's median and
// filter, per coordinate (core/observer.cpp).
struct PayloadChange {
    double in, h1, h2, s1, s2, prev;
};

} // namespace cd

// The workspace: every array sized for its model at cd_ws_new, never again
// (the step and everything it calls index them and allocate nothing).
struct cd_ws {
    const cd_model *m;
    int mode;
    cd::NodeState *ns;            // [nnodes]
    double *q, *qd;               // [n] the last kinematics' inputs
    double *pbar, *nbar;          // [nbar]
    // observer state (core/observer.cpp)
    bool initialised;
    int discretization;           // cd_discretization of this workspace
    cd::CoordState *c;            // [nbar]
    double coef_dt;               // the step for which c[].a, c[].ad hold (0: none)
    // Held actuation: the sensor coordinates' step response to a step of the
    // joint torques, B = M̄_sq M⁻¹ (rows: sensor coordinates n..n̄-1, row
    // stride n), refreshed every kJumpRefreshTicks steps (it moves with q only).
    double *B;                    // [(nbar − n) × n]
    int b_age;                    // steps since B was computed (< 0: never)
    double *q_prev, *qd_prev;     // [n] inputs of the last step (payload re-base)
    // A payload change's Δn̄ as the detection path's measured inputs show
    // it (median of three, velocity filter): n̄ − (Δn̄ − that) is what the
    // detection innovation compares the filtered readings with until the
    // filter has settled (core/observer.cpp).
    bool pc_active;
    cd::PayloadChange *pc;        // [nbar]
    // Scratch of the step and of the functions it calls: arrays of nbar
    // doubles (tmp[0..kScratch-1]), and the dense algorithms' matrices.
    static constexpr int kScratch = 8;
    double *tmp[kScratch];
    double *sn, *cs;              // [n] sine and cosine of every joint (kinematics)
    const double *zero_n;         // [n] zeros (joint velocities or accelerations of none)
    cd::Mat6 *Ic6;                // [nnodes] composite inertias (crba)
    cd::MatN M;                   // n × n
    cd::VecN b, x;                // n
    Eigen::LLT<cd::MatN> llt;     // of M (baseline mode, B)
    cd::MatN rhs;                 // n × (nbar − n): B's right-hand sides
    cd::Inertia *Ic;              // [nnodes] composite inertias (B)
    bool have_pose;               // ns[].X0 holds a step's kinematics
    // The node inertias every algorithm uses: the model's, with the active
    // payload added to its node (core/payload.cpp).
    cd::Inertia *inertia;         // [nnodes]
    cd_payload payload;           // the active payload (mass 0: none)
    int payload_node;             // node carrying it, -1 none
    cd::loc::State contact;       // detection state of the contact step (core/localize.hpp)
    // Storage behind the pointers above.
    std::vector<cd::NodeState> ns_store;
    std::vector<cd::CoordState> c_store;
    std::vector<cd::PayloadChange> pc_store;
    std::vector<cd::Inertia> inertia_store, Ic_store;
    std::vector<cd::Mat6> Ic6_store;
    std::vector<double> d_store;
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
