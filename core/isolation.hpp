/*
 * core/isolation.hpp - external wrench per segment from the sensor residuals.
 *
 * Sensors cut the kinematic tree into segments (the links distal to a sensor
 * and not distal to a deeper one). A sensor's residual is the external wrench
 * on everything distal to it; with all residuals in the base frame and
 * moments about the base origin, the wrench on its own segment is
 *
 *     w_seg(s) = w(s) − Σ_{c : parent(c) = s} w(c)
 *
 * (the paper's τ_r = τ_b − Adᵀτ_ui − Adᵀτ_ee, for any sensor tree: the
 * adjoints are already applied when the moments share one reference point).
 * Allocation-free.
 */
#ifndef CONTACTD_CORE_ISOLATION_HPP
#define CONTACTD_CORE_ISOLATION_HPP

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cd {
namespace iso {

/*
 * Segment wrenches for nsensors sensors.
 * parent[s]: the nearest proximal sensor of s, or -1 (a root of the tree);
 *   must describe a forest (parent[s] < nsensors, no cycles) — checked at
 *   load time by the caller (sensor_tree_valid).
 * dof[s]: 6 for a 6-axis sensor, 1 for a 1-axis torque sensor.
 * w_base[s]: sensor residual [f; m about the base origin], base frame.
 * out[s]: the external wrench on segment s, same convention.
 * partial (may be NULL): partial[s] = 1 when segment s's wrench is
 *   incomplete — its own sensor measures one axis only, or one of its child
 *   sensors does (the subtraction then removes only that axis' share).
 */
void segment_wrenches(int nsensors, const int *parent, const int *dof, const double (*w_base)[6],
                      double (*out)[6], unsigned char *partial);

/* Whether parent[] (nsensors entries) is a forest: every entry -1 or a valid
 * index, no sensor its own ancestor. Load time. */
bool sensor_tree_valid(int nsensors, const int *parent);

/* Wrench [f; m about the base origin] expressed about point p (base frame):
 * the moment becomes m − p × f. */
inline Eigen::Vector3d moment_about(const double w[6], const Eigen::Vector3d &p)
{
    Eigen::Vector3d f(w[0], w[1], w[2]), m(w[3], w[4], w[5]);
    return m - p.cross(f);
}

/* Sensor-frame wrench [f; m about the sensor origin] to the base frame with
 * moment about the base origin, for a sensor at pose (R, p) in the base. */
inline void wrench_sensor_to_base(const Eigen::Matrix3d &R, const Eigen::Vector3d &p,
                                  const double ws[6], double wb[6])
{
    Eigen::Vector3d f = R * Eigen::Vector3d(ws[0], ws[1], ws[2]);
    Eigen::Vector3d m = R * Eigen::Vector3d(ws[3], ws[4], ws[5]) + p.cross(f);
    for (int i = 0; i < 3; i++) {
        wb[i] = f[i];
        wb[3 + i] = m[i];
    }
}

} // namespace iso
} // namespace cd

#endif
