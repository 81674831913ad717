// core/spatial.hpp - the spatial algebra used by the dynamics, in 3-vector form.
//
// Conventions (docs/design.md): a twist is [v; ω] (linear velocity of the frame
// origin, angular velocity), a wrench is [f; m] (force, moment about the frame
// origin). A pose (R, p) of frame k in frame λ maps k-coordinates to
// λ-coordinates: x_λ = R x_k + p. Everything is written with 3-vectors and 3x3
// rotations so that no 6x6 product is formed in the real-time step; 6x6 forms
// exist for the on-demand (dense) algorithms only.
#ifndef CONTACTD_CORE_SPATIAL_HPP
#define CONTACTD_CORE_SPATIAL_HPP

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cd {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// Frame k in frame λ: x_λ = R x_k + p.
struct Pose {
    Mat3 R = Mat3::Identity();
    Vec3 p = Vec3::Zero();
    Pose operator*(const Pose &b) const { Pose c; c.R = R * b.R; c.p = R * b.p + p; return c; }
    Pose inverse() const { Pose c; c.R = R.transpose(); c.p = -(c.R * p); return c; }
};

inline Mat3 skew(const Vec3 &a)
{
    Mat3 s;
    s << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
    return s;
}

// Rotation from URDF roll-pitch-yaw (fixed axes x, y, z: R = Rz(y) Ry(p) Rx(r)).
inline Mat3 rpy_to_R(double r, double p, double y)
{
    return (Eigen::AngleAxisd(y, Vec3::UnitZ()) * Eigen::AngleAxisd(p, Vec3::UnitY()) *
            Eigen::AngleAxisd(r, Vec3::UnitX())).toRotationMatrix();
}

// Rotation by angle q about unit axis a (Rodrigues), cheaper than AngleAxis.
inline Mat3 axis_rot(const Vec3 &a, double q)
{
    double c = std::cos(q), s = std::sin(q), t = 1.0 - c;
    Mat3 R;
    R << t * a.x() * a.x() + c, t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
         t * a.x() * a.y() + s * a.z(), t * a.y() * a.y() + c, t * a.y() * a.z() - s * a.x(),
         t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), t * a.z() * a.z() + c;
    return R;
}

// Rigid-body inertia about a frame origin O: mass m, first moment mc = m·c
// (c = centre of mass), rotational inertia IO about O. Its spatial momentum for
// twist [v; ω] is L = m v + ω × mc, H = IO ω + mc × v.
struct Inertia {
    double m = 0;
    Vec3 mc = Vec3::Zero();
    Mat3 IO = Mat3::Zero();

    // From mass, centre of mass c and inertia Ic about c (all in this frame).
    static Inertia from_com(double m, const Vec3 &c, const Mat3 &Ic)
    {
        Inertia I;
        I.m = m;
        I.mc = m * c;
        I.IO = Ic + m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
        return I;
    }
    // The same body expressed in frame λ, where this frame is at pose X in λ.
    Inertia to_parent(const Pose &X) const
    {
        Inertia o;
        o.m = m;
        Vec3 mcr = X.R * mc;               // first moment about this origin, λ axes
        o.mc = mcr + m * X.p;
        // IO about the new origin: rotate, then move the origin by -p
        // (parallel-axis rule applied through the first moment).
        Mat3 Ir = X.R * IO * X.R.transpose();
        Mat3 P = skew(X.p), C = skew(mcr);
        o.IO = Ir - P * C - C * P - m * P * P;
        return o;
    }
    Inertia &operator+=(const Inertia &b) { m += b.m; mc += b.mc; IO += b.IO; return *this; }
    Mat6 matrix() const
    {
        Mat6 S;
        S.topLeftCorner<3, 3>() = m * Mat3::Identity();
        S.topRightCorner<3, 3>() = -skew(mc);
        S.bottomLeftCorner<3, 3>() = skew(mc);
        S.bottomRightCorner<3, 3>() = IO;
        return S;
    }
};

// 6x6 motion transform X_{k←λ} for frame k at pose X in λ (twists λ → k);
// its transpose maps wrenches k → λ.
inline Mat6 motion_transform(const Pose &X)
{
    Mat6 T = Mat6::Zero();
    Mat3 Rt = X.R.transpose();
    T.topLeftCorner<3, 3>() = Rt;
    T.topRightCorner<3, 3>() = -Rt * skew(X.p);
    T.bottomRightCorner<3, 3>() = Rt;
    return T;
}

// Spatial cross products, [lin; ang] order.
inline Vec6 crm(const Vec6 &v, const Vec6 &u)   // v × u (motion)
{
    Vec6 r;
    r.head<3>() = v.tail<3>().cross(u.head<3>()) + v.head<3>().cross(u.tail<3>());
    r.tail<3>() = v.tail<3>().cross(u.tail<3>());
    return r;
}
inline Vec6 crf(const Vec6 &v, const Vec6 &f)   // v ×* f (force)
{
    Vec6 r;
    r.head<3>() = v.tail<3>().cross(f.head<3>());
    r.tail<3>() = v.head<3>().cross(f.head<3>()) + v.tail<3>().cross(f.tail<3>());
    return r;
}
inline Mat6 crf_matrix(const Vec6 &v)            // [v ×*] as a matrix
{
    Mat6 X = Mat6::Zero();
    Mat3 w = skew(v.tail<3>());
    X.topLeftCorner<3, 3>() = w;
    X.bottomLeftCorner<3, 3>() = skew(v.head<3>());
    X.bottomRightCorner<3, 3>() = w;
    return X;
}

} // namespace cd
#endif
