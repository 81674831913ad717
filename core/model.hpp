// core/model.hpp - the internal robot model: a kinematic tree of nodes with
// real joints and virtual (sensor) joints, and the URDF links hanging on them.
//
// Layout (shared with the simulator, which reuses this tree to build an
// independent forward-dynamics / Newton–Euler simulator):
//  - Node 0 is the root: the URDF root link and everything rigidly attached to
//    it, fixed in the world; its inertia takes no part in the dynamics.
//  - Every other node is the child side of one joint: a real joint (revolute or
//    prismatic, one coordinate of q) or a sensor's virtual joint (ft6: six
//    coordinates, S = I6; torque1: one coordinate, S = [0; axis]). Links joined
//    by non-sensor fixed joints or by locked joints are merged into the node of
//    their nearest moving/sensor joint; `inertia` is the merged inertia in the
//    node frame.
//  - Nodes are topologically ordered: parent < child. A forward loop over
//    k = 1..N-1 visits parents first; a backward loop visits children first.
//  - Node frame = the joint's child-side frame (it turns with a revolute joint).
//    Joint transform: pose of node k in its parent at coordinate q is
//    X_tree * (revolute: Rot(axis, q); prismatic: Trans(axis·q)).
#ifndef CONTACTD_CORE_MODEL_HPP
#define CONTACTD_CORE_MODEL_HPP

#include <string>
#include <vector>

#include "core/contactd_core.h"
#include "core/mesh.hpp"
#include "core/robot.hpp"
#include "core/spatial.hpp"

#include "core/contact_config.h"
#include "core/localize.hpp"
#define CD_HAVE_CONTACT_CONFIG 1

namespace cd {

enum class NodeKind { Root, Revolute, Prismatic, Sensor6, Sensor1 };

struct Node {
    NodeKind kind = NodeKind::Root;
    int parent = -1;          // parent node, -1 for the root
    Pose X_tree;              // joint frame at zero coordinate, in the parent node frame
    Vec3 axis = Vec3::UnitZ();// unit axis in the node frame (revolute, prismatic, torque1)
    bool axis_z = false;      // axis is +z: kinematics takes a cheaper path
    int coord = -1;           // first coordinate in n̄ (joint j: j; sensor: its block), -1 root
    int joint = -1;           // real joint index (0..n-1) or -1
    int sensor = -1;          // sensor index or -1
    Inertia inertia;          // merged body inertia, node frame (root: unused)
    std::string urdf_joint;   // URDF joint name ("" for the root)
    // Set by prepare_nodes() (core/dynamics.hpp) for the real-time step.
    // X_tree.R a signed permutation (the URDF's right angles): column j of
    // it is sgn[j] times unit vector perm[j], and a product with it moves
    // and negates entries instead of multiplying.
    bool T_perm = false;
    int8_t perm[3] = {0, 1, 2};
    double sgn[3] = {1, 1, 1};
    int step_rot = 0;         // how the step applies this node's rotation (dynamics.cpp)
    Vec3 pT = Vec3::Zero();   // X_tree.Rᵀ X_tree.p
};

struct Link {
    std::string name;
    int parent = -1;          // parent link, -1 root
    int node = 0;             // node the link is rigidly attached to
    Pose in_node;             // link frame in that node's frame
    double mass = 0;
    int segment = -1;         // nearest proximal sensor, -1 if none
    int desc = -1;            // the link in cd_model::robot
};

struct Sensor {
    std::string name, joint;
    cd_sensor_kind kind = CD_SENSOR_FT6;
    Vec3 axis = Vec3::Zero();   // torque1: sensing axis, sensor frame
    double sign = -1;           // τ_s = sign * R_dev * reported (tool_on_sensor: -1)
    Mat3 R_dev = Mat3::Identity(); // device frame in the sensor-joint frame
    int node = -1;              // the virtual joint's node
    int coord = -1;             // first coordinate in n̄
    int parent = -1;            // nearest proximal sensor, -1 if none
    int link = -1;              // child link of the sensor joint
};

} // namespace cd

// The opaque C handle. Immutable after cd_model_load.
struct cd_model {
    std::string yaml_path, urdf_path;
    std::vector<cd::Node> nodes;
    std::vector<cd::Link> links;
    std::vector<cd::Sensor> sensors;
    std::vector<std::string> joint_names;     // model.joints order
    std::vector<int> joint_node;              // node of joint j
    std::vector<std::string> locked_names;
    std::vector<double> locked_values;
    // The description the tree was built from: the URDF with the YAML's
    // mount, attached bodies and sensors inserted (core/robot.hpp).
    cd::robot::Robot robot;
    std::vector<cd_shape> shapes;
    std::vector<std::string> shape_source;    // per shape: the mesh file read, "" for a primitive
    std::vector<std::string> shape_decl;   // per shape: where it was declared, "FILE:LINE"
    std::vector<cd::mesh::TriMesh> meshes;    // storage behind shapes[].vertices / triangles
    std::vector<std::string> warnings, notes; // "FILE:LINE: warning: ..." (core/diag.hpp)
    int n = 0;                                // real joints
    int nbar = 0;                             // n + Σ sensor dof
    cd::Vec3 gravity = cd::Vec3(0, 0, -9.81); // base frame
    double rate_hz = 8000;
    int mode = CD_MODE_EXTENDED;
    std::vector<double> gain;                 // [nbar] 1/s per coordinate (identification residuals)
    std::vector<double> gain_detect;          // [nbar] 1/s per coordinate (detection residuals)
    int discretization = CD_DISCRETE_ZOH;     // observer.discretization
    // observer.velocity_filter: the joint modules' velocity filter, applied to
    // the measured torques and wrenches of the detection innovation (a biquad,
    // bilinear and prewarped; identity when absent).
    double vf_b[3] = {1, 0, 0}, vf_a[2] = {0, 0};
    bool vf_identity = true;                  // no velocity_filter: the step skips it
    double total_mass = 0;
    std::vector<double> segment_mass;
    // payloads: presets (validated at load), the default link, the limits,
    // the preset active at start-up (core/payload.cpp).
    std::vector<cd_payload> payloads;
    int payload_link = -1;
    int payload_startup = -1;
    double payload_max_mass = 10, payload_max_com_radius = 0.5;
#ifdef CD_HAVE_CONTACT_CONFIG
    cd_contact_config contact;                // parsed by cd_contact_config_parse
    cd::loc::Model contact_model;             // shapes, segments, joints for localization
#endif
};

#endif
