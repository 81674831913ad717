// Rigid-body model of a robot tree for the simulator. Deliberately separate
// from core/: the simulator is the ground truth the observer is checked
// against, so it shares no dynamics code with it. Conventions follow
// docs/design.md: twists [linear; angular], wrenches [force; moment about the
// frame origin], each body's frame is its URDF link frame (the child frame of
// its parent joint).
#pragma once
#include <Eigen/Dense>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/robot.hpp"

namespace sim {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class JointType { Fixed, Revolute, Prismatic };

struct Body {
  std::string name;   // URDF link name
  std::string joint;  // URDF name of the joint to the parent ("" for the root)
  int parent = -1;    // index of the parent body, -1 for the root
  JointType type = JointType::Fixed;  // Fixed also for locked movable joints
  Mat3 R0 = Mat3::Identity();         // joint origin: rotation in parent frame
  Vec3 p0 = Vec3::Zero();             // joint origin: position in parent frame
  Vec3 axis = Vec3::UnitZ();          // joint axis in the joint (child) frame
  int dof = -1;                       // index into q, -1 if not actuated
  double locked_q = 0.0;              // value of a locked movable joint
  JointType locked_type = JointType::Fixed;  // original type of a locked joint
  double m = 0.0;                     // mass [kg]
  Vec3 c = Vec3::Zero();              // centre of mass in body frame [m]
  Mat3 Ic = Mat3::Zero();             // rotational inertia about the CoM, body axes
};

// One F/T sensor: a fixed joint of the URDF. Its frame is the joint's child
// frame, i.e. the frame of body `body` (the first body distal to the sensor).
struct Sensor {
  std::string name;
  std::string joint;
  int body = -1;
  int dim = 6;                // 6 for a 6-axis F/T, 1 for a single-axis torque sensor
  Vec3 axis = Vec3::UnitZ();  // sensing axis (1-axis sensors), sensor frame
};

// Per-tick kinematic state of every body.
struct Kin {
  std::vector<Mat3> R;   // joint rotation parent->child (child axes in parent)
  std::vector<Vec3> p;   // child origin in parent frame
  std::vector<Mat3> Rw;  // body orientation in the root frame
  std::vector<Vec3> pw;  // body origin in the root frame
  std::vector<Vec6> v;   // body twist in body frame
};

class Model {
 public:
  // Builds the bodies from the robot description the core read from the
  // configuration (core/robot.hpp: the URDF with the YAML's mount, attached
  // bodies and sensors): one reading of the configuration, this simulator's
  // own dynamics. `actuated` lists the movable joints that become
  // generalized coordinates, in that order; `locked` gives (joint, value) for
  // every other movable joint. Throws Error naming the element on any
  // problem: an unknown joint, a movable joint neither actuated nor locked.
  static Model load(const cd::robot::Robot& robot, const std::vector<std::string>& actuated,
                    const std::vector<std::pair<std::string, double>>& locked);

  // Adds a sensor on fixed joint `joint`; dim 6 or 1 (axis used when 1).
  void add_sensor(const std::string& name, const std::string& joint, int dim, const Vec3& axis);

  int ndof() const { return (int)dof_body_.size(); }
  int nbodies() const { return (int)bodies_.size(); }
  const Body& body(int i) const { return bodies_[i]; }
  Body& body(int i) { return bodies_[i]; }
  const std::vector<Sensor>& sensors() const { return sensors_; }
  int body_index(const std::string& link) const;  // -1 if unknown
  int dof_index(const std::string& joint) const;  // -1 if not actuated
  bool is_ancestor(int a, int b) const;           // a == b or a is above b
  double total_mass() const;
  const std::vector<std::string>& dof_names() const { return dof_names_; }
  Vec3 gravity = Vec3(0, 0, -9.81);  // in the root frame

  // Poses and twists of every body for (q, qd).
  void kinematics(const VecX& q, const VecX& qd, Kin& k) const;

  // Recursive Newton-Euler with spatial accelerations. fext[i] is the
  // external wrench on body i in body-i coordinates (may be empty). Returns
  // joint torques for the actuated coordinates; if f is non-null it receives
  // the wrench each body's parent joint transmits to it (parent on child),
  // in body coordinates — for a sensor's body, the wrench the proximal side
  // exerts on the distal subtree.
  VecX rnea(const VecX& q, const VecX& qd, const VecX& qdd, const std::vector<Vec6>* fext,
            bool with_gravity, std::vector<Vec6>* f = nullptr) const;

  // Joint-space inertia matrix by the composite-rigid-body algorithm.
  MatX mass_matrix(const VecX& q) const;

  // Forward dynamics: qdd with M(q) qdd + h(q, qd) = tau + J^T fext.
  VecX forward_dynamics(const VecX& q, const VecX& qd, const VecX& tau,
                        const std::vector<Vec6>* fext) const;

  // Kinetic and potential energy (potential zero at root origin height).
  double kinetic_energy(const VecX& q, const VecX& qd) const;
  double potential_energy(const VecX& q) const;

  // Spatial inertia of body i about its origin, body axes.
  Mat6 spatial_inertia(int i) const;

 private:
  std::vector<Body> bodies_;
  std::vector<int> dof_body_;
  std::vector<std::string> dof_names_;
  std::vector<Sensor> sensors_;
  void joint_transform(int i, double qi, Mat3& R, Vec3& p) const;
};

// Spatial algebra, [linear; angular].
Vec6 crm(const Vec6& v, const Vec6& m);   // v x m (motion)
Vec6 crf(const Vec6& v, const Vec6& f);   // v x* f (force)
// Motion transform parent->child given child pose (R, p) in parent.
Vec6 motion_to_child(const Mat3& R, const Vec3& p, const Vec6& m);
// Force transform child->parent.
Vec6 force_to_parent(const Mat3& R, const Vec3& p, const Vec6& f);
Mat6 motion_X(const Mat3& R, const Vec3& p);  // 6x6 of motion_to_child
Mat3 skew(const Vec3& a);
Mat3 rpy_matrix(double r, double p, double y);
Mat3 axis_angle(const Vec3& axis, double angle);

}  // namespace sim
