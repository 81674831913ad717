// tests/unit/core/naive_model.hpp - a deliberately naive rigid-body model for
// the core tests, independent of core/ (it reads the URDF with urdfdom itself
// and shares no code with the loader or the dynamics).
//
// Every URDF link is a body; every sensor joint is replaced by a literal chain
// of six 1-DOF virtual joints (prismatic x, y, z, then revolute x, y, z of the
// sensor frame) through five massless intermediate bodies. Poses are 4x4
// homogeneous matrices composed link by link, the mass matrix is
// Σ m JvᵀJv + Jωᵀ R Ic Rᵀ Jω from geometric Jacobians of every centre of mass,
// gravity is the gradient of the potential energy by central differences and
// the Coriolis matrix comes from Christoffel symbols of finite-difference
// derivatives of M.
#ifndef CONTACTD_TEST_NAIVE_MODEL_HPP
#define CONTACTD_TEST_NAIVE_MODEL_HPP

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <urdf_parser/urdf_parser.h>

namespace naive {

using Mat4 = Eigen::Matrix4d;
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

struct Body {
    int parent = -1;        // -1: attached to the world
    Mat4 origin = Mat4::Identity();  // joint frame in parent body frame
    int type = 0;           // 0 fixed, 1 revolute, 2 prismatic
    Vec3 axis = Vec3::UnitZ();
    int coord = -1;         // generalized coordinate (revolute/prismatic), -1 fixed
    double lock = 0;        // locked value for locked movable joints (coord -1)
    double mass = 0;
    Vec3 com = Vec3::Zero();
    Mat3 Ic = Mat3::Zero(); // about com, body axes
    std::string name;
};

struct Model {
    std::vector<Body> bodies;
    int nq = 0;
    Vec3 gravity = Vec3(0, 0, -9.81);
    std::map<std::string, int> body_of;     // URDF link → body

    // Homogeneous transform with rotation R and translation p.
    static Mat4 T(const Mat3 &R, const Vec3 &p)
    {
        Mat4 t = Mat4::Identity();
        t.topLeftCorner<3, 3>() = R;
        t.topRightCorner<3, 1>() = p;
        return t;
    }
    static Mat3 rot(const Vec3 &a, double q) { return Eigen::AngleAxisd(q, a.normalized()).toRotationMatrix(); }

    // World poses of all bodies for coordinates q.
    std::vector<Mat4> poses(const VecX &q) const
    {
        std::vector<Mat4> W(bodies.size());
        for (size_t i = 0; i < bodies.size(); i++) {
            const Body &b = bodies[i];
            Mat4 base = b.parent < 0 ? Mat4::Identity() : W[b.parent];
            double v = b.coord >= 0 ? q[b.coord] : b.lock;
            Mat4 motion = Mat4::Identity();
            if (b.type == 1)
                motion = T(rot(b.axis, v), Vec3::Zero());
            else if (b.type == 2)
                motion = T(Mat3::Identity(), b.axis.normalized() * v);
            W[i] = base * b.origin * motion;
        }
        return W;
    }

    MatX mass_matrix(const VecX &q) const
    {
        auto W = poses(q);
        MatX M = MatX::Zero(nq, nq);
        for (size_t i = 0; i < bodies.size(); i++) {
            const Body &b = bodies[i];
            if (b.mass == 0)
                continue;
            Vec3 c = W[i].topLeftCorner<3, 3>() * b.com + W[i].topRightCorner<3, 1>();
            MatX Jv = MatX::Zero(3, nq), Jw = MatX::Zero(3, nq);
            for (int j = (int)i; j >= 0; j = bodies[j].parent) {
                const Body &a = bodies[j];
                if (a.coord < 0)
                    continue;
                Vec3 z = W[j].topLeftCorner<3, 3>() * a.axis.normalized();
                Vec3 o = W[j].topRightCorner<3, 1>();
                if (a.type == 1) {
                    Jv.col(a.coord) = z.cross(c - o);
                    Jw.col(a.coord) = z;
                } else {
                    Jv.col(a.coord) = z;
                }
            }
            Mat3 R = W[i].topLeftCorner<3, 3>();
            M += b.mass * Jv.transpose() * Jv + Jw.transpose() * (R * b.Ic * R.transpose()) * Jw;
        }
        return M;
    }

    double potential(const VecX &q) const
    {
        auto W = poses(q);
        double V = 0;
        for (size_t i = 0; i < bodies.size(); i++)
            if (bodies[i].mass > 0) {
                Vec3 c = W[i].topLeftCorner<3, 3>() * bodies[i].com + W[i].topRightCorner<3, 1>();
                V -= bodies[i].mass * gravity.dot(c);
            }
        return V;
    }

    VecX gravity_fd(const VecX &q, double h = 1e-6) const
    {
        VecX g(nq);
        for (int k = 0; k < nq; k++) {
            VecX a = q, b = q;
            a[k] += h;
            b[k] -= h;
            g[k] = (potential(a) - potential(b)) / (2 * h);
        }
        return g;
    }

    // dM/dq_k for every k, central differences.
    std::vector<MatX> dM(const VecX &q, double h = 1e-6) const
    {
        std::vector<MatX> d(nq);
        for (int k = 0; k < nq; k++) {
            VecX a = q, b = q;
            a[k] += h;
            b[k] -= h;
            d[k] = (mass_matrix(a) - mass_matrix(b)) / (2 * h);
        }
        return d;
    }

    // Coriolis matrix from Christoffel symbols of the first kind:
    // C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) qd_k.
    MatX coriolis(const VecX &q, const VecX &qd) const
    {
        auto d = dM(q);
        MatX C = MatX::Zero(nq, nq);
        for (int i = 0; i < nq; i++)
            for (int j = 0; j < nq; j++)
                for (int k = 0; k < nq; k++)
                    C(i, j) += 0.5 * (d[k](i, j) + d[j](i, k) - d[i](j, k)) * qd[k];
        return C;
    }
};

struct SensorSpec {
    std::string joint;   // fixed URDF joint replaced by six virtual joints
};

// Builds the naive model: joints (actuated, in order), locked {name, value},
// sensors in order. Coordinates: joints first, then per sensor 6 [fx fy fz mx
// my mz], or 1 for a sensor named in `torque_axis` (a single virtual revolute
// joint about that axis of the sensor frame).
inline bool build(const std::string &urdf_path, const std::vector<std::string> &joints,
                  const std::map<std::string, double> &locked, const std::vector<std::string> &sensors, Model &out,
                  std::string &why, const std::map<std::string, Vec3> &torque_axis = {})
{
    auto um = urdf::parseURDFFile(urdf_path);
    if (!um) {
        why = "urdfdom failed on " + urdf_path;
        return false;
    }
    Model m;
    std::vector<int> first(sensors.size());
    m.nq = (int)joints.size();
    for (size_t i = 0; i < sensors.size(); i++) {
        first[i] = m.nq;
        m.nq += torque_axis.count(sensors[i]) ? 1 : 6;
    }
    auto pose = [](const urdf::Pose &p) {
        double x, y, z, w;
        p.rotation.getQuaternion(x, y, z, w);
        return Model::T(Eigen::Quaterniond(w, x, y, z).toRotationMatrix(), Vec3(p.position.x, p.position.y, p.position.z));
    };
    // Breadth-first over links so that parents come first.
    std::vector<urdf::LinkConstSharedPtr> queue{um->getRoot()};
    for (size_t qi = 0; qi < queue.size(); qi++) {
        auto L = queue[qi];
        Body b;
        b.name = L->name;
        if (L->inertial) {
            b.mass = L->inertial->mass;
            Mat4 io = pose(L->inertial->origin);
            b.com = io.topRightCorner<3, 1>();
            const urdf::Inertial &in = *L->inertial;
            Mat3 I;
            I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
            Mat3 R = io.topLeftCorner<3, 3>();
            b.Ic = R * I * R.transpose();
        }
        if (qi == 0) {
            // The root is the world-fixed mount: it does not move, so its
            // mass never enters M or g (it is kept out of the potential).
            b.mass = 0;
        } else {
            auto J = L->parent_joint;
            int parent = m.body_of.at(J->parent_link_name);
            Mat4 origin = pose(J->parent_to_joint_origin_transform);
            auto sit = std::find(sensors.begin(), sensors.end(), J->name);
            if (sit != sensors.end() && torque_axis.count(J->name)) {
                b.parent = parent;
                b.origin = origin;
                b.type = 1;
                b.axis = torque_axis.at(J->name);
                b.coord = first[sit - sensors.begin()];
            } else if (sit != sensors.end()) {
                int c0 = first[sit - sensors.begin()];
                // Six literal virtual joints; the first five bodies are massless.
                for (int k = 0; k < 6; k++) {
                    Body v;
                    v.name = J->name + "_virtual" + std::to_string(k);
                    v.parent = k == 0 ? parent : (int)m.bodies.size() - 1;
                    v.origin = k == 0 ? origin : Mat4::Identity();
                    v.type = k < 3 ? 2 : 1;
                    v.axis = Vec3::Unit(k % 3);
                    v.coord = c0 + k;
                    if (k < 5) {
                        m.bodies.push_back(v);
                    } else {
                        b.parent = v.parent;
                        b.origin = v.origin;
                        b.type = v.type;
                        b.axis = v.axis;
                        b.coord = v.coord;
                    }
                }
            } else {
                b.parent = parent;
                b.origin = origin;
                if (J->type != urdf::Joint::FIXED) {
                    b.type = J->type == urdf::Joint::PRISMATIC ? 2 : 1;
                    b.axis = Vec3(J->axis.x, J->axis.y, J->axis.z);
                    auto jit = std::find(joints.begin(), joints.end(), J->name);
                    if (jit != joints.end()) {
                        b.coord = (int)(jit - joints.begin());
                    } else if (locked.count(J->name)) {
                        b.lock = locked.at(J->name);
                    } else {
                        why = "joint " + J->name + " neither actuated nor locked";
                        return false;
                    }
                }
            }
        }
        m.body_of[L->name] = (int)m.bodies.size();
        m.bodies.push_back(b);
        for (auto &c : L->child_links)
            queue.push_back(c);
    }
    out = m;
    return true;
}

} // namespace naive
#endif
