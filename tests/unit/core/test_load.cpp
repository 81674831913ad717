/*
 * tests/unit/core/test_load.cpp - cd_model_load: the reference rig's model
 * facts, and every load error with its code, file, line and message.
 *
 * Broken inputs are made from the rig's own files by one textual change
 * each, written into a fresh temporary directory.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "core/contactd_core.h"

#include <cerrno>
#include <check.h>

#include "tests/unit/core/file_util.h"

using namespace filetest;

namespace {






struct Case {
    std::string yaml, urdf;   // file contents
};

// Writes the case, loads it, checks code and that the message starts with
// "FILE:LINE: " and contains `want`.
void expect(const Case &c, int code, const std::string &file_kind, int line, const std::string &want)
{
    std::string d = tmpdir("cd_test_load");
    std::string y = d + "/rig.yaml", u = d + "/rig.urdf";
    spit(y, c.yaml);
    spit(u, c.urdf);
    cd_model *m = (cd_model *)0x1;
    char err[1024];
    int rc = cd_model_load(y.c_str(), &m, err, sizeof err);
    std::string prefix = (file_kind == "yaml" ? y : u) + ":" + std::to_string(line) + ": ";
    printf("  [%d] %s\n", rc, err);
    fflush(stdout);
    ck_assert_msg(rc == code, "code %d, expected %d (%s)", rc, code, err);
    ck_assert_ptr_null(m);
    ck_assert_msg(std::string(err).rfind(prefix, 0) == 0, "message '%s' does not start with '%s'", err,
                  prefix.c_str());
    ck_assert_msg(strstr(err, want.c_str()), "message '%s' lacks '%s'", err, want.c_str());
    unlink(y.c_str());
    unlink(u.c_str());
    rmdir(d.c_str());
}

Case rig()
{
    return Case{slurp("config/rig.yaml"), slurp("config/rig.urdf")};
}

} // namespace

START_TEST(t_rig_model_facts)
{
    cd_model *m;
    char err[1024];
    ck_assert_msg(cd_model_load("config/rig.yaml", &m, err, sizeof err) == 0, "%s", err);
    ck_assert_int_eq(cd_model_joint_count(m), 7);
    ck_assert_int_eq(cd_model_sensor_count(m), 3);
    ck_assert_int_eq(cd_model_coord_count(m), 7 + 18);
    ck_assert_str_eq(cd_model_joint_name(m, 4), "panda_joint5");
    ck_assert_int_eq(cd_model_locked_count(m), 2);
    ck_assert_double_eq(cd_model_locked_value(m, 0), 0.02);
    // Sensor tree: base has no parent; handle and tool sensors sit under it.
    ck_assert_int_eq(cd_model_sensor_parent(m, 0), -1);
    ck_assert_int_eq(cd_model_sensor_parent(m, 1), 0);
    ck_assert_int_eq(cd_model_sensor_parent(m, 2), 0);
    // Segments of the links.
    ck_assert_int_eq(cd_model_link_segment(m, cd_model_link_index(m, "rig_mount")), -1);
    ck_assert_int_eq(cd_model_link_segment(m, cd_model_link_index(m, "panda_link0")), 0);
    ck_assert_int_eq(cd_model_link_segment(m, cd_model_link_index(m, "panda_link5")), 0);
    ck_assert_int_eq(cd_model_link_segment(m, cd_model_link_index(m, "ui_handle")), 1);
    ck_assert_int_eq(cd_model_link_segment(m, cd_model_link_index(m, "panda_hand")), 2);
    ck_assert_int_eq(cd_model_link_segment(m, cd_model_link_index(m, "panda_leftfinger")), 2);
    ck_assert_int_eq(cd_model_link_index(m, "nope"), -1);
    ck_assert_double_eq_tol(cd_model_segment_mass(m, 1), 0.35, 1e-12);
    ck_assert_double_eq_tol(cd_model_segment_mass(m, 2), 0.15 + 0.73 + 0.03, 1e-12);
    ck_assert_double_eq(cd_model_gain(m, 0), 50);
    ck_assert_double_eq(cd_model_gain(m, 6), 50);
    ck_assert_double_eq(cd_model_detect_gain(m, 6), 1500);
    ck_assert_double_eq(cd_model_gain(m, cd_model_sensor_coord(m, 2) + 5), 50);
    ck_assert_int_eq(cd_model_mode(m), CD_MODE_EXTENDED);
    // Collision shapes: the Panda's 40 plus mount, handle box + grip, tool plate.
    int ns;
    const cd_shape *sh = cd_model_shapes(m, &ns);
    int boxes = 0, on_handle = 0;
    for (int i = 0; i < ns; i++) {
        boxes += sh[i].kind == CD_SHAPE_BOX;
        on_handle += sh[i].link == cd_model_link_index(m, "ui_handle");
    }
    ck_assert_int_eq(boxes, 1);
    ck_assert_int_eq(on_handle, 2);
    cd_model_free(m);
}
END_TEST

START_TEST(t_error_missing_yaml)
{
    cd_model *m;
    char err[512];
    ck_assert_int_eq(cd_model_load("/nonexistent/contactd.yaml", &m, err, sizeof err), CD_ENOENT);
    ck_assert_ptr_null(m);
    ck_assert_msg(strstr(err, "/nonexistent/contactd.yaml") && strstr(err, "cannot open"), "%s", err);
    ck_assert_int_eq(cd_model_load("config/rig.yaml", nullptr, err, sizeof err), CD_EINVAL);
}
END_TEST

START_TEST(t_error_missing_urdf)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "urdf: rig.urdf", "urdf: missing.urdf");
    expect(c, CD_ENOENT, "yaml", line_of(c.yaml, "urdf: missing.urdf"), "cannot open");
}
END_TEST

START_TEST(t_error_yaml_syntax)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "  mode: extended", "  mode: [extended");
    // libyaml notices at the next token; the message points back to the start.
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "  gain_joints"),
           "YAML syntax error: did not find expected ',' or ']' (while parsing a flow sequence started at line " +
               std::to_string(line_of(c.yaml, "[extended")) + ")");
}
END_TEST

// Deep nesting is refused before libyaml builds the document (which takes
// time quadratic in the depth: over a minute for 100 000 levels); 64 levels
// are still read (and then refused for what they are, not for their depth).
START_TEST(t_error_yaml_too_deep)
{
    Case c = rig();
    const int deep = 100000;
    std::string y = c.yaml + "extra: " + std::string(deep, '[') + std::string(deep, ']') + "\n";
    Case d{y, c.urdf};
    expect(d, CD_EPARSE, "yaml", line_of(y, "extra:"), "expected at most 64 levels of nesting, got more");
    std::string ok = c.yaml + "extra: " + std::string(63, '[') + std::string(63, ']') + "\n";
    Case e{ok, c.urdf};
    std::string dir = tmpdir("cd_test_load"), yp = dir + "/rig.yaml", up = dir + "/rig.urdf";
    spit(yp, e.yaml);
    spit(up, e.urdf);
    cd_model *m = nullptr;
    char err[1024] = "";
    int rc = cd_model_load(yp.c_str(), &m, err, sizeof err);
    ck_assert_msg(rc != 0 && !strstr(err, "levels of nesting"), "64 levels: rc %d, '%s'", rc, err);
    unlink(yp.c_str());
    unlink(up.c_str());
    rmdir(dir.c_str());
}
END_TEST

START_TEST(t_error_unknown_key)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "  gravity: [0, 0, -9.81]", "  gravity: [0, 0, -9.81]\n  gravitee: 1");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "gravitee"), "key 'model.gravitee': unknown key");
    Case d = rig();
    d.yaml = edit(d.yaml, "      reports: tool_on_sensor\n      rotation_rpy: [0, 0, 1.57",
                  "      reports: tool_on_sensor\n      rotation: 1\n      rotation_rpy: [0, 0, 1.57");
    expect(d, CD_EPARSE, "yaml", line_of(d.yaml, "rotation: 1"), "key 'model.sensors[2].rotation': unknown key");
}
END_TEST

START_TEST(t_error_bad_values)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "gravity: [0, 0, -9.81]", "gravity: [0, 0]");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "gravity: [0, 0]"),
           "key 'model.gravity': expected a list of 3 numbers, got 2 items");
    c = rig();
    c.yaml = edit(c.yaml, "gravity: [0, 0, -9.81]", "gravity: [0, zero, -9.81]");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "gravity:"), "key 'model.gravity[1]': expected a number, got 'zero'");
    c = rig();
    c.yaml = edit(c.yaml, "mode: extended", "mode: fancy");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "mode: fancy"),
           "key 'observer.mode': expected extended, classical or baseline, got 'fancy'");
    c = rig();
    c.yaml = edit(c.yaml, "gain_joints: 50", "gain_joints: -5");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "gain_joints"), "key 'observer.gain_joints': expected a positive number");
    c = rig();
    c.yaml = edit(c.yaml, "  gain_sensors: 50\n", "  gain_sensors: 50\n  gains:\n    ee_ft: [60, 60]\n");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "ee_ft: [60"), "key 'observer.gains.ee_ft': expected 1 or 6 gains, got 2");
    c = rig();
    c.yaml = edit(c.yaml, "  gain_sensors: 50\n", "  gain_sensors: 50\n  gains:\n    tool: 60\n");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "tool: 60"), "unknown coordinate 'tool'");
    c = rig();
    c.yaml = edit(c.yaml, "kind: ft6\n      reports: tool_on_sensor\n      rotation_rpy: [0, 0, 1.57",
                  "kind: torque1\n      reports: tool_on_sensor\n      rotation_rpy: [0, 0, 1.57");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "- name: ee_ft"), "key 'model.sensors[2].axis': missing");
    c = rig();
    c.yaml = edit(c.yaml, "      kind: ft6", "      kind: ft3");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "kind: ft3"), "expected ft6 or torque1, got 'ft3'");
    c = rig();
    c.yaml = edit(c.yaml, "      reports: tool_on_sensor", "      reports: both");
    expect(c, CD_EPARSE, "yaml", line_of(c.yaml, "reports: both"), "expected tool_on_sensor or sensor_on_tool");
}
END_TEST

START_TEST(t_error_unknown_joint)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "panda_joint7]", "panda_joint77]");
    expect(c, CD_EMODEL, "yaml", line_of(c.yaml, "panda_joint77"), "unknown joint 'panda_joint77'");
    c = rig();
    c.yaml = edit(c.yaml, "joint: ui_ft_joint", "joint: ui_joint");
    expect(c, CD_EMODEL, "yaml", line_of(c.yaml, "- name: ui_ft"), "unknown joint 'ui_joint'");
    c = rig();
    c.yaml = edit(c.yaml, "panda_finger_joint2: 0.02", "panda_finger_joint3: 0.02");
    expect(c, CD_EMODEL, "yaml", line_of(c.yaml, "panda_finger_joint3"), "unknown joint 'panda_finger_joint3'");
}
END_TEST

START_TEST(t_error_sensor_joint_not_fixed)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "joint: ui_ft_joint", "joint: panda_finger_joint1");
    c.yaml = edit(c.yaml, "locked: {panda_finger_joint1: 0.02, ", "locked: {");
    expect(c, CD_EMODEL, "yaml", line_of(c.yaml, "- name: ui_ft"),
           "sensor joint 'panda_finger_joint1' is prismatic: expected a fixed joint");
}
END_TEST

START_TEST(t_error_joint_neither_actuated_nor_locked)
{
    Case c = rig();
    c.yaml = edit(c.yaml, "locked: {panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}",
                  "locked: {panda_finger_joint1: 0.02}");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "<joint name=\"panda_finger_joint2\""),
           "joint 'panda_finger_joint2' is prismatic but neither in model.joints nor in model.locked");
}
END_TEST

START_TEST(t_error_mass_and_inertia)
{
    Case c = rig();
    c.urdf = edit(c.urdf, "<mass value=\"0.35\"/>", "<mass value=\"-0.35\"/>");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "<mass value=\"-0.35\"/>"),
           "link 'ui_handle': mass -0.35: expected a mass >= 0");
    c = rig();
    // Triangle inequality: 2.4e-4 + 2.0e-4 < 5.2e-4.
    c.urdf = edit(c.urdf, "ixx=\"2.4e-04\" ixy=\"0\" ixz=\"0\" iyy=\"5.2e-04\" iyz=\"0\" izz=\"4.6e-04\"",
                  "ixx=\"2.4e-04\" ixy=\"0\" ixz=\"0\" iyy=\"5.2e-04\" iyz=\"0\" izz=\"2.0e-04\"");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "izz=\"2.0e-04\""),
           "link 'ui_handle': inertia principal moments 0.0002, 0.00024, 0.00052 violate the triangle inequality");
    c = rig();
    c.urdf = edit(c.urdf, "ixx=\"2.4e-04\" ixy=\"0\"", "ixx=\"-2.4e-04\" ixy=\"0\"");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "ixx=\"-2.4e-04\""), "expected none negative");
}
END_TEST

START_TEST(t_error_loop_and_links)
{
    Case c = rig();
    // A second joint that also ends at panda_link3: a closed kinematic loop.
    c.urdf = edit(c.urdf, "    <joint name=\"panda_joint5\"",
                  "    <joint name=\"extra_joint\" type=\"fixed\">\n        <parent link=\"panda_link5\"/>\n"
                  "        <child link=\"panda_link3\"/>\n    </joint>\n    <joint name=\"panda_joint5\"");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "<joint name=\"extra_joint\""),
           "loop: link 'panda_link3' is the child of joint 'panda_joint3'");
    c = rig();
    c.urdf = edit(c.urdf, "    <link name=\"ui_handle\">", "    <link name=\"stray\"/>\n    <link name=\"ui_handle\">");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "<link name=\"stray\""), "both have no parent joint: expected one root link");
    c = rig();
    c.urdf = edit(c.urdf, "<child link=\"ui_handle\"/>", "<child link=\"ui_grip\"/>");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "<joint name=\"ui_ft_joint\""),
           "joint 'ui_ft_joint': unknown child link 'ui_grip'");
    c = rig();
    c.urdf = edit(c.urdf, "<joint name=\"panda_joint3\" type=\"revolute\">", "<joint name=\"panda_joint3\" type=\"floating\">");
    c.yaml = edit(c.yaml, "panda_joint3, ", "");
    expect(c, CD_EMODEL, "urdf", line_of(c.urdf, "<joint name=\"panda_joint3\""), "type floating is not supported");
}
END_TEST

START_TEST(t_model_variants_load)
{
    // A 1-axis torque sensor and a sensor_on_tool convention load and are
    // reported as such.
    Case c = rig();
    c.yaml = edit(c.yaml, "kind: ft6\n      reports: tool_on_sensor\n      rotation_rpy: [0, 0, 1.57",
                  "kind: torque1\n      axis: [0, 0, 2]\n      reports: sensor_on_tool\n      rotation_rpy: [0, 0, 1.57");
    c.yaml = edit(c.yaml, "  gain_sensors: 50\n", "  gain_sensors: 50\n  gains:\n    ee_ft: 70\n");
    std::string d = tmpdir("cd_test_load");
    spit(d + "/rig.yaml", c.yaml);
    spit(d + "/rig.urdf", c.urdf);
    cd_model *m;
    char err[1024];
    int rc = cd_model_load((d + "/rig.yaml").c_str(), &m, err, sizeof err);
    ck_assert_msg(rc == 0, "%s", err);
    ck_assert_int_eq(cd_model_sensor_kind(m, 2), CD_SENSOR_TORQUE1);
    ck_assert_int_eq(cd_model_coord_count(m), 7 + 6 + 6 + 1);
    double a[3];
    cd_model_sensor_axis(m, 2, a);
    ck_assert_double_eq_tol(a[2], 1.0, 1e-15);
    ck_assert_double_eq(cd_model_gain(m, 19), 70);
    cd_model_free(m);
    unlink((d + "/rig.yaml").c_str());
    unlink((d + "/rig.urdf").c_str());
    rmdir(d.c_str());
}
END_TEST

/* Collision meshes: STL (ASCII and binary) read as triangles in the shape
 * frame with the URDF scale applied; missing files and unknown packages are
 * errors naming the link. */
START_TEST(t_meshes)
{
    std::string d = tmpdir("cd_test_load");
    // ASCII tetrahedron: 4 distinct vertices in 4 facets (12 vertex lines).
    const double P[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const int F[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    {
        std::ofstream a(d + "/tet.stl");
        a << "solid tet\n";
        for (auto &f : F) {
            a << " facet normal 0 0 0\n  outer loop\n";
            for (int k = 0; k < 3; k++)
                a << "   vertex " << P[f[k]][0] << " " << P[f[k]][1] << " " << P[f[k]][2] << "\n";
            a << "  endloop\n endfacet\n";
        }
        a << "endsolid tet\n";
    }
    // Binary: the same tetrahedron.
    {
        std::ofstream b(d + "/tet_bin.stl", std::ios::binary);
        char header[80] = {0};
        b.write(header, 80);
        uint32_t nt = 4;
        b.write((const char *)&nt, 4);
        for (auto &f : F) {
            float rec[12] = {0};
            for (int k = 0; k < 3; k++)
                for (int i = 0; i < 3; i++)
                    rec[3 + 3 * k + i] = (float)P[f[k]][i];
            b.write((const char *)rec, 48);
            uint16_t attr = 0;
            b.write((const char *)&attr, 2);
        }
    }
    Case c = rig();
    c.urdf = edit(c.urdf, "        <!-- mount block -->",
                  "        <collision>\n            <geometry>\n                <mesh filename=\"tet.stl\" scale=\"0.1 0.2 0.3\"/>\n"
                  "            </geometry>\n        </collision>\n        <collision>\n            <geometry>\n"
                  "                <mesh filename=\"file://" + d + "/tet_bin.stl\"/>\n            </geometry>\n        </collision>\n"
                  "        <!-- mount block -->");
    spit(d + "/rig.yaml", c.yaml);
    spit(d + "/rig.urdf", c.urdf);
    cd_model *m;
    char err[1024];
    int rc = cd_model_load((d + "/rig.yaml").c_str(), &m, err, sizeof err);
    ck_assert_msg(rc == 0, "%s", err);
    int ns, meshes = 0;
    const cd_shape *sh = cd_model_shapes(m, &ns);
    for (int i = 0; i < ns; i++) {
        if (sh[i].kind != CD_SHAPE_MESH)
            continue;
        ck_assert_int_eq(sh[i].link, cd_model_link_index(m, "ui_handle"));
        ck_assert_int_eq(sh[i].nvertices, 4);
        ck_assert_int_eq(sh[i].ntriangles, 4);
        double scale[3] = {meshes == 0 ? 0.1 : 1.0, meshes == 0 ? 0.2 : 1.0, meshes == 0 ? 0.3 : 1.0};
        // Every corner of the tetrahedron, scaled, is among the vertices.
        for (auto &p : P) {
            bool found = false;
            for (int v = 0; v < 4; v++) {
                const double *x = sh[i].vertices + 3 * v;
                found |= std::fabs(x[0] - p[0] * scale[0]) < 1e-7 && std::fabs(x[1] - p[1] * scale[1]) < 1e-7 &&
                         std::fabs(x[2] - p[2] * scale[2]) < 1e-7;
            }
            ck_assert_msg(found, "mesh %d lacks corner (%g %g %g)", meshes, p[0], p[1], p[2]);
        }
        meshes++;
    }
    ck_assert_int_eq(meshes, 2);
    cd_model_free(m);
    unlink((d + "/tet.stl").c_str());
    unlink((d + "/tet_bin.stl").c_str());
    unlink((d + "/rig.yaml").c_str());
    unlink((d + "/rig.urdf").c_str());
    rmdir(d.c_str());

    Case e = rig();
    e.urdf = edit(e.urdf, "        <!-- mount block -->",
                  "        <collision>\n            <geometry>\n                <mesh filename=\"nowhere.stl\"/>\n"
                  "            </geometry>\n        </collision>\n        <!-- mount block -->");
    expect(e, CD_ENOENT, "urdf", line_of(e.urdf, "<mesh filename=\"nowhere.stl\"") - 2,
           "link 'ui_handle': collision mesh");
    e = rig();
    e.urdf = edit(e.urdf, "        <!-- mount block -->",
                  "        <collision>\n            <geometry>\n                <mesh filename=\"package://x/y.stl\"/>\n"
                  "            </geometry>\n        </collision>\n        <!-- mount block -->");
    expect(e, CD_ENOENT, "urdf", line_of(e.urdf, "<mesh filename=\"package://x/y.stl\"") - 2,
           "collision mesh 'package://x/y.stl': package 'x' not found (searched model.package_paths (none)");
}
END_TEST

/* <capsule> (not in the URDF specification, used by some descriptions) is
 * read as a capsule, keeping the link's other shapes. */
START_TEST(t_capsule)
{
    Case c = rig();
    c.urdf = edit(c.urdf, "<box size=\"0.05 0.04 0.03\"/>", "<capsule radius=\"0.012\" length=\"0.05\"/>");
    std::string d = tmpdir("cd_test_load");
    spit(d + "/rig.yaml", c.yaml);
    spit(d + "/rig.urdf", c.urdf);
    cd_model *m;
    char err[1024];
    int rc = cd_model_load((d + "/rig.yaml").c_str(), &m, err, sizeof err);
    ck_assert_msg(rc == 0, "%s", err);
    int ns, caps = 0, cyl = 0;
    const cd_shape *sh = cd_model_shapes(m, &ns);
    int h = cd_model_link_index(m, "ui_handle");
    for (int i = 0; i < ns; i++) {
        if (sh[i].link != h)
            continue;
        if (sh[i].kind == CD_SHAPE_CAPSULE) {
            caps++;
            ck_assert_double_eq(sh[i].radius, 0.012);
            ck_assert_double_eq(sh[i].length, 0.05);
            ck_assert_double_eq(sh[i].p[2], 0.015);
        }
        cyl += sh[i].kind == CD_SHAPE_CYLINDER;
    }
    ck_assert_int_eq(caps, 1);
    ck_assert_int_eq(cyl, 1);
    cd_model_free(m);
    unlink((d + "/rig.yaml").c_str());
    unlink((d + "/rig.urdf").c_str());
    rmdir(d.c_str());
}
END_TEST

// The error codes are outside what a negated errno can be (Linux returns
// -4095..-1), distinct, and each has its own name.
START_TEST(t_error_codes_not_errno)
{
    const int codes[] = {CD_EINVAL, CD_ENOENT, CD_EPARSE, CD_EMODEL, CD_ERANGE, CD_ENOMEM, CD_ENUM};
    const int n = (int)(sizeof codes / sizeof codes[0]);
    for (int i = 0; i < n; i++) {
        ck_assert_int_lt(codes[i], -4095);
        ck_assert_str_ne(cd_strerror(codes[i]), "unknown error");
        for (int k = 0; k < i; k++) {
            ck_assert_int_ne(codes[i], codes[k]);
            ck_assert_str_ne(cd_strerror(codes[i]), cd_strerror(codes[k]));
        }
    }
    ck_assert_str_eq(cd_strerror(-EINVAL), "unknown error");
    // A load that fails returns one of them, not an errno.
    cd_model *m = nullptr;
    char err[256];
    ck_assert_int_eq(cd_model_load("/nonexistent/contactd.yaml", &m, err, sizeof err), CD_ENOENT);
}
END_TEST

extern "C" Suite *suite_load(void)
{
    Suite *s = suite_create("load");
    TCase *tc = tcase_create("errors");
    tcase_add_test(tc, t_rig_model_facts);
    tcase_add_test(tc, t_error_missing_yaml);
    tcase_add_test(tc, t_error_yaml_too_deep);
    tcase_add_test(tc, t_error_missing_urdf);
    tcase_add_test(tc, t_error_yaml_syntax);
    tcase_add_test(tc, t_error_unknown_key);
    tcase_add_test(tc, t_error_bad_values);
    tcase_add_test(tc, t_error_unknown_joint);
    tcase_add_test(tc, t_error_sensor_joint_not_fixed);
    tcase_add_test(tc, t_error_joint_neither_actuated_nor_locked);
    tcase_add_test(tc, t_error_mass_and_inertia);
    tcase_add_test(tc, t_error_loop_and_links);
    tcase_add_test(tc, t_model_variants_load);
    tcase_add_test(tc, t_meshes);
    tcase_add_test(tc, t_capsule);
    tcase_add_test(tc, t_error_codes_not_errno);
    suite_add_tcase(s, tc);
    return s;
}
