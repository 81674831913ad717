// tests/common/synth_robot.hpp - robots of any size for the benchmarks and the
// tests of large models: a base with a 6-axis F/T sensor under it and arms
// (chains of revolute joints) on it, each ending in a 6-axis F/T sensor and a
// tool, written as a URDF and a contactd configuration.
//
// The joints alternate between a plain z axis and one turned by ±π/2 about x
// (as a Panda or an iiwa is built), every link carries mass, inertia and a
// capsule, so the step does on them what it does on a real arm. The shapes
// of the sizes the benchmarks use: 7 (one arm), 14 (a dual-arm cell), 29 (a
// humanoid's 2 legs of 6, waist 3, 2 arms of 7) and 60 (4 arms of 15).
#ifndef CONTACTD_TESTS_SYNTH_ROBOT_HPP
#define CONTACTD_TESTS_SYNTH_ROBOT_HPP

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace synth {

inline std::vector<int> chains_for(int joints)
{
    switch (joints) {
    case 7: return {7};
    case 14: return {7, 7};
    case 29: return {6, 6, 3, 7, 7};
    case 60: return {15, 15, 15, 15};
    default: {
        std::vector<int> c;
        for (int left = joints; left > 0; left -= 15)
            c.push_back(left < 15 ? left : 15);
        return c;
    }
    }
}

// Writes DIR/NAME.urdf and DIR/NAME.yaml; returns the YAML's path ("" when a
// file cannot be written). Joints: c<chain>_j<index>, in chain order.
inline std::string write(const std::string &dir, const std::string &name, const std::vector<int> &chains)
{
    const std::string urdf = dir + "/" + name + ".urdf", yaml = dir + "/" + name + ".yaml";
    FILE *u = fopen(urdf.c_str(), "w");
    if (!u)
        return "";
    fprintf(u, "<?xml version=\"1.0\"?>\n<robot name=\"%s\">\n  <link name=\"world\"/>\n", name.c_str());
    fprintf(u, "  <link name=\"base\">\n    <inertial><origin xyz=\"0 0 0.1\"/><mass value=\"8\"/>"
               "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.08\"/></inertial>\n"
               "    <collision><origin xyz=\"0 0 0.1\"/><geometry><box size=\"0.3 0.3 0.2\"/></geometry></collision>\n"
               "  </link>\n  <joint name=\"base_joint\" type=\"fixed\"><parent link=\"world\"/><child link=\"base\"/>"
               "</joint>\n");
    std::vector<std::string> joints;
    const int nc = (int)chains.size();
    for (int c = 0; c < nc; c++) {
        std::string parent = "base";
        const double a = 2 * M_PI * c / nc;
        for (int i = 0; i < chains[c]; i++) {
            char jn[64], ln[64];
            snprintf(jn, sizeof jn, "c%d_j%d", c, i + 1);
            snprintf(ln, sizeof ln, "c%d_link%d", c, i + 1);
            joints.push_back(jn);
            const double m = 2.5 - 1.5 * i / (chains[c] > 1 ? chains[c] - 1 : 1);
            if (i == 0)
                fprintf(u, "  <joint name=\"%s\" type=\"revolute\"><parent link=\"%s\"/><child link=\"%s\"/>"
                           "<origin xyz=\"%.4f %.4f 0.2\" rpy=\"0 0 %.6f\"/><axis xyz=\"0 0 1\"/>"
                           "<limit lower=\"-3\" upper=\"3\" effort=\"80\" velocity=\"2\"/></joint>\n",
                        jn, parent.c_str(), ln, 0.12 * std::cos(a), 0.12 * std::sin(a), a);
            else
                fprintf(u, "  <joint name=\"%s\" type=\"revolute\"><parent link=\"%s\"/><child link=\"%s\"/>"
                           "<origin xyz=\"0 %s 0.%s\" rpy=\"%s 0 0\"/><axis xyz=\"0 0 1\"/>"
                           "<limit lower=\"-3\" upper=\"3\" effort=\"80\" velocity=\"2\"/></joint>\n",
                        jn, parent.c_str(), ln, i % 2 ? "-0.05" : "0", i % 2 ? "1" : "12",
                        i % 2 ? "1.5707963267948966" : "-1.5707963267948966");
            fprintf(u, "  <link name=\"%s\">\n    <inertial><origin xyz=\"0.01 -0.005 0.05\"/><mass value=\"%.3f\"/>"
                       "<inertia ixx=\"%.5f\" ixy=\"0.0001\" ixz=\"0\" iyy=\"%.5f\" iyz=\"0\" izz=\"%.5f\"/></inertial>\n"
                       "    <collision><origin xyz=\"0 0 0.05\"/><geometry><cylinder radius=\"0.04\" length=\"0.08\"/>"
                       "</geometry></collision>\n  </link>\n",
                    ln, m, 0.012 * m, 0.011 * m, 0.004 * m);
            parent = ln;
        }
        fprintf(u, "  <joint name=\"c%d_flange\" type=\"fixed\"><parent link=\"%s\"/><child link=\"c%d_tool\"/>"
                   "<origin xyz=\"0 0 0.1\"/></joint>\n  <link name=\"c%d_tool\">\n    <inertial><origin xyz=\"0 0 0.04\"/>"
                   "<mass value=\"0.6\"/><inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.0006\"/>"
                   "</inertial>\n    <collision><origin xyz=\"0 0 0.04\"/><geometry><box size=\"0.06 0.06 0.08\"/>"
                   "</geometry></collision>\n  </link>\n",
                c, parent.c_str(), c, c);
    }
    fprintf(u, "</robot>\n");
    fclose(u);
    FILE *y = fopen(yaml.c_str(), "w");
    if (!y)
        return "";
    fprintf(y, "model:\n  urdf: %s.urdf\n  joints: [", name.c_str());
    for (size_t j = 0; j < joints.size(); j++)
        fprintf(y, "%s%s", j ? ", " : "", joints[j].c_str());
    fprintf(y, "]\n  sensors:\n    - {name: base_ft, joint: base_joint, kind: ft6}\n");
    for (int c = 0; c < nc; c++)
        fprintf(y, "    - {name: tool%d_ft, joint: c%d_flange, kind: ft6}\n", c, c);
    fprintf(y, "observer:\n  rate_hz: 8000\n  gain_joints: 50\n  gain_sensors: 50\n  detect_gain: 1500\n"
               "  velocity_filter: {type: butterworth2, cutoff_hz: 1000}\n  discretization: zoh\n");
    fclose(y);
    return yaml;
}

} // namespace synth

#endif
