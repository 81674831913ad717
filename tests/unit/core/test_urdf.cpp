/*
 * tests/unit/core/test_urdf.cpp - URDFs as they are published, and the
 * configuration around them: every case a new user met gives the
 * right model, a clear error at its line, or a warning.
 *
 * Each case is a small arm written here (two revolute joints, a flange, a
 * tool), changed in one way, loaded from a fresh temporary directory.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "core/contactd_core.h"
#include "core/model.hpp"

#include <check.h>

#include "tests/unit/core/file_util.h"

using namespace filetest;

namespace {

const char *kUrdf = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base">
    <inertial><mass value="2.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/></inertial>
    <visual><geometry><cylinder radius="0.04" length="0.3"/></geometry></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="l2"/><child link="flange"/><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="flange"/>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/><child link="tool"/><origin xyz="0 0 0.01"/>
  </joint>
  <link name="tool">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0002"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.04 0.04 0.1"/></geometry></collision>
  </link>
</robot>
)";

const char *kYaml = R"(model:
  urdf: arm.urdf
  joints: [j1, j2]
  sensors:
    - {name: wrist, joint: tool_joint, kind: ft6}
observer:
  rate_hz: 1000
)";





struct Loaded {
    int rc;
    cd_model *m;
    std::string err, dir;
};

// Writes arm.urdf and arm.yaml (and any extra files) into a fresh directory and loads.
Loaded load(const std::string &urdf, const std::string &yaml = kYaml, const std::string &dir = "")
{
    Loaded L;
    L.dir = dir.empty() ? tmpdir("cd_test_urdf") : dir;
    spit(L.dir + "/arm.urdf", urdf);
    spit(L.dir + "/arm.yaml", yaml);
    char err[2048] = { 0 };
    L.m = nullptr;
    L.rc = cd_model_load((L.dir + "/arm.yaml").c_str(), &L.m, err, sizeof err);
    L.err = err;
    printf("  [%d] %s\n", L.rc, err);
    return L;
}

void expect_ok(const Loaded &L) { ck_assert_msg(L.rc == 0 && L.m, "load failed: %s", L.err.c_str()); }

void expect_err(const Loaded &L, int code, const std::string &file, int line, const std::string &want)
{
    ck_assert_msg(L.rc == code, "code %d, expected %d (%s)", L.rc, code, L.err.c_str());
    ck_assert_ptr_null(L.m);
    std::string prefix = L.dir + "/" + file + ":" + std::to_string(line) + ": ";
    ck_assert_msg(L.err.rfind(prefix, 0) == 0, "message '%s' does not start with '%s'", L.err.c_str(), prefix.c_str());
    ck_assert_msg(L.err.find(want) != std::string::npos, "message '%s' lacks '%s'", L.err.c_str(), want.c_str());
}

bool has_warning(const cd_model *m, const std::string &want)
{
    for (int i = 0; i < cd_model_warning_count(m); i++)
        if (strstr(cd_model_warning(m, i), want.c_str()))
            return true;
    return false;
}

bool has_note(const cd_model *m, const std::string &want)
{
    for (int i = 0; i < cd_model_note_count(m); i++)
        if (strstr(cd_model_note(m, i), want.c_str()))
            return true;
    return false;
}

int shapes_on(const cd_model *m, const char *link, int kind)
{
    int n, k = 0, l = cd_model_link_index(m, link);
    const cd_shape *s = cd_model_shapes(m, &n);
    for (int i = 0; i < n; i++)
        k += s[i].link == l && (kind < 0 || s[i].kind == kind);
    return k;
}

} // namespace

// Visuals are for the viewers: one contactd cannot draw is left out with a
// note, a mesh that is not found is one note for all, and neither refuses
// the description; a named top-level material gives its colour.
START_TEST(t_visuals_lenient)
{
    std::string u = kUrdf;
    u = edit(u, "<visual><geometry><cylinder radius=\"0.04\" length=\"0.3\"/></geometry></visual>",
             "<visual><origin xyz=\"0 0 0.15\" rpy=\"0 0 1\"/><geometry><box size=\"0.1 0.2 0.3\"/></geometry>"
             "<material name=\"blue\"/></visual>"
             "<visual><geometry><box size=\"0.1 x 0.3\"/></geometry></visual>"
             "<visual><geometry><mesh filename=\"missing/a.stl\"/></geometry></visual>"
             "<visual><geometry><mesh filename=\"missing/b.stl\" scale=\"2 2 2\"/></geometry></visual>");
    u = edit(u, "<link name=\"base\">", "<material name=\"blue\"><color rgba=\"0 0 1 1\"/></material>\n<link name=\"base\">");
    Loaded L = load(u);
    expect_ok(L);
    ck_assert_int_eq(cd_model_warning_count(L.m), 0);
    const cd::robot::Link &l1 = L.m->robot.links[L.m->robot.find_link("l1")];
    ck_assert_int_eq((int)l1.visuals.size(), 3);        // the box with a bad size left out
    ck_assert_str_eq(l1.visuals[0].kind.c_str(), "box");
    ck_assert(l1.visuals[0].has_rgba && l1.visuals[0].rgba[2] == 1.0 && l1.visuals[0].rgba[0] == 0.0);
    ck_assert_double_eq_tol(l1.visuals[0].origin.p.z(), 0.15, 1e-15);
    ck_assert_double_eq_tol(l1.visuals[0].origin.R(1, 0), std::sin(1.0), 1e-15);
    ck_assert(l1.visuals[1].path.empty() && l1.visuals[2].path.empty());
    ck_assert_double_eq(l1.visuals[2].scale.x(), 2.0);
    ck_assert(has_note(L.m, "1 <visual> element ignored (viewers cannot draw it: a box without three sizes)"));
    ck_assert(has_note(L.m, "2 visual meshes not found ('missing/a.stl'"));
    cd_model_free(L.m);
}
END_TEST

START_TEST(t_arm_loads)
{
    Loaded L = load(kUrdf);
    expect_ok(L);
    ck_assert_int_eq(cd_model_joint_count(L.m), 2);
    ck_assert_int_eq(cd_model_link_count(L.m), 5);
    ck_assert_double_eq_tol(cd_model_total_mass(L.m), 3.0, 1e-15);
    ck_assert_int_eq(cd_model_warning_count(L.m), 0);
    // The <visual> is kept for the viewers (contactd-model info), not a note.
    ck_assert(!has_note(L.m, "<visual>"));
    const cd::robot::Link &l1 = L.m->robot.links[L.m->robot.find_link("l1")];
    ck_assert_int_eq((int)l1.visuals.size(), 1);
    ck_assert_str_eq(l1.visuals[0].kind.c_str(), "cylinder");
    ck_assert_double_eq(l1.visuals[0].radius, 0.04);
    ck_assert(has_note(L.m, "1 <limit> element ignored"));
    cd_model_free(L.m);
}
END_TEST

/* <joint> references inside <transmission> (self-closing too) and
 * <ros2_control> are not kinematic joints. */
START_TEST(t_transmission_joints)
{
    std::string u = edit(kUrdf, "</robot>", R"(  <transmission name="t1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>100</mechanicalReduction></actuator>
  </transmission>
  <transmission name="t2"><joint name="j2"/></transmission>
  <ros2_control name="arm" type="system"><joint name="j1"><command_interface name="effort"/></joint></ros2_control>
  <gazebo reference="l1"><material>Gazebo/Grey</material></gazebo>
</robot>)");
    Loaded L = load(u);
    expect_ok(L);
    ck_assert_int_eq(cd_model_link_count(L.m), 5);
    ck_assert(has_note(L.m, "2 <transmission> elements ignored"));
    ck_assert(has_note(L.m, "<ros2_control>"));
    ck_assert(has_note(L.m, "<gazebo>"));
    cd_model_free(L.m);
}
END_TEST

/* Valid XML the text scanner did not understand. */
START_TEST(t_xml_forms)
{
    std::string u = edit(kUrdf, "<link name=\"tool\">", "<link\n    name = 'tool' >");
    u = edit(u, "<box size=\"0.04 0.04 0.1\"/>", "<capsule radius=\"0.02\" length=\"0.06\"></capsule>");
    u = edit(u, "<visual><geometry><cylinder radius=\"0.04\" length=\"0.3\"/></geometry></visual>",
             "<visual><geometry><capsule radius=\"0.04\" length=\"0.3\"/></geometry></visual>");
    Loaded L = load(u);
    expect_ok(L);
    ck_assert_int_eq(shapes_on(L.m, "tool", CD_SHAPE_CAPSULE), 1);
    ck_assert_int_eq(shapes_on(L.m, "l1", CD_SHAPE_CYLINDER), 1); // the visual capsule takes nothing away
    cd_model_free(L.m);
}
END_TEST

/* Values that are not numbers are errors at their line, never a zero. */
START_TEST(t_values_refused)
{
    std::string u = edit(kUrdf, "<mass value=\"0.5\"/>", "<mass value=\"${tool_mass}\"/>");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "${tool_mass}"),
               "<mass value=\"${tool_mass}\">: an unexpanded xacro expression; run xacro first");
    u = edit(kUrdf, "<mass value=\"0.5\"/>", "<mass value=\"nan\"/>");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "\"nan\""), "expected finite numbers, item 1 is nan");
    u = edit(kUrdf, "<origin xyz=\"0 0 0.05\"/><geometry><box", "<origin xyz=\"0 inf 0.05\"/><geometry><box");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "0 inf 0.05"), "expected finite numbers, item 2 is inf");
    u = edit(kUrdf, "<mass value=\"1.5\"/>", "<mass value=\"1.5kg\"/>");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "1.5kg"), "item 1 is not a number");
    u = edit(kUrdf, "<origin xyz=\"0 0 0.3\" rpy=", "<origin xyz=\"0 0\" rpy=");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "<origin xyz=\"0 0\" rpy="), "expected 3 numbers");
    u = edit(kUrdf, "<box size=\"0.04 0.04 0.1\"/>", "<mesh filename=\"$(find arm)/tool.stl\"/>");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "$(find arm)"), "unexpanded xacro expression");
    u = edit(kUrdf, "<robot name=\"arm\">", "<robot name=\"arm\"><link name=\"x\"");
    expect_err(load(u), CD_EMODEL, "arm.urdf", 2, "not well-formed XML");
}
END_TEST

/* Physically possible inertias load; impossible ones are refused. */
START_TEST(t_inertias)
{
    const char *ok[] = {
        "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"",           // point mass
        "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"",     // thin rod along x
        "ixx=\"-1.3e-22\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"1e-3\"", // round-off
    };
    const std::string base = "ixx=\"0.0005\" ixy=\"0\" ixz=\"0\" iyy=\"0.0005\" iyz=\"0\" izz=\"0.0002\"";
    for (const char *I : ok) {
        Loaded L = load(edit(kUrdf, base, I));
        expect_ok(L);
        cd_model_free(L.m);
    }
    // A massless link with inertia: kept, with a warning.
    std::string u = edit(edit(kUrdf, "<mass value=\"0.5\"/>", "<mass value=\"0\"/>"), base, base);
    Loaded L = load(u);
    expect_ok(L);
    ck_assert(has_warning(L.m, "link 'tool': mass 0 with a non-zero inertia"));
    cd_model_free(L.m);
    u = edit(kUrdf, base, "ixx=\"0.0001\" ixy=\"0\" ixz=\"0\" iyy=\"0.0001\" iyz=\"0\" izz=\"0.0005\"");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "izz=\"0.0005\""), "violate the triangle inequality");
    u = edit(kUrdf, base, "ixx=\"-0.0005\" ixy=\"0\" ixz=\"0\" iyy=\"0.0005\" iyz=\"0\" izz=\"0.0002\"");
    expect_err(load(u), CD_EMODEL, "arm.urdf", line_of(u, "ixx=\"-0.0005\""), "expected none negative");
    // A joint whose distal links are all massless: a warning.
    u = edit(kUrdf, "<mass value=\"1.0\"/>", "<mass value=\"0\"/>");
    u = edit(u, "ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"",
             "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"");
    u = edit(u, "<mass value=\"0.5\"/>", "<mass value=\"0\"/>");
    u = edit(u, base, "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"");
    L = load(u);
    expect_ok(L);
    ck_assert(has_warning(L.m, "joint 'j2' moves no mass"));
    cd_model_free(L.m);
}
END_TEST

/* Warnings for what is ignored or not enforced. */
START_TEST(t_warnings)
{
    std::string u = edit(kUrdf, "<link name=\"flange\"/>", "<link name=\"flange\"><sensor name=\"cam\"/></link>");
    u = edit(u, "<axis xyz=\"0 0 1\"/>\n    <limit", "<axis xyz=\"0 0 1\"/>\n    <dynamics damping=\"0.5\"/>\n    <limit");
    u = edit(u, "</robot>", "<frobnicate/>\n</robot>");
    // A prismatic finger mimicking another, locked inconsistently.
    u = edit(u, "</robot>", "<joint name=\"f1\" type=\"prismatic\"><parent link=\"tool\"/><child link=\"finger1\"/>"
             "<axis xyz=\"0 1 0\"/></joint><link name=\"finger1\"/>\n"
             "<joint name=\"f2\" type=\"prismatic\"><parent link=\"tool\"/><child link=\"finger2\"/>"
             "<axis xyz=\"0 -1 0\"/><mimic joint=\"f1\" multiplier=\"1\"/></joint><link name=\"finger2\"/>\n</robot>");
    std::string y = std::string(kYaml) + "";
    y = edit(y, "  sensors:", "  locked: {f1: 0.01, f2: 0.02}\n  sensors:");
    Loaded L = load(u, y);
    expect_ok(L);
    ck_assert(has_warning(L.m, "<sensor> inside link 'flange' is not a URDF element contactd knows"));
    ck_assert(has_note(L.m, "1 <dynamics> element ignored"));
    ck_assert(has_warning(L.m, "<frobnicate> in <robot>"));
    ck_assert(has_warning(L.m, "joint 'f2' mimics 'f1' (1 x + 0) but is locked at 0.02, not 0.01"));
    char want[64];
    snprintf(want, sizeof want, "arm.urdf:%d: warning:", line_of(u, "<frobnicate/>"));
    ck_assert(has_warning(L.m, want));
    cd_model_free(L.m);
}
END_TEST

/* Paths of any length; an unknown top-level section; a sensor named like a joint. */
START_TEST(t_config_checks)
{
    std::string d = tmpdir("cd_test_urdf"), deep = d;
    for (int i = 0; i < 6; i++) {
        deep += "/a_rather_long_directory_name_" + std::to_string(i);
        mkdir(deep.c_str(), 0755);
    }
    spit(deep + "/arm.urdf", kUrdf);
    std::string y = edit(kYaml, "urdf: arm.urdf", "urdf: " + deep + "/arm.urdf");
    ck_assert_int_gt((int)(deep.size() + 9), 138);
    Loaded L = load(kUrdf, y, d);
    expect_ok(L);
    cd_model_free(L.m);
    y = std::string(kYaml) + "obsrever:\n  rate_hz: 500\n";
    expect_err(load(kUrdf, y), CD_EPARSE, "arm.yaml", line_of(y, "obsrever"), "key 'obsrever': unknown section");
    y = edit(kYaml, "{name: wrist,", "{name: j2,");
    expect_err(load(kUrdf, y), CD_EPARSE, "arm.yaml", line_of(y, "{name: j2"),
               "'j2' is also an actuated joint's name");
}
END_TEST

/* package://, file:// and relative meshes, STL, OBJ and COLLADA, scaled. */
START_TEST(t_mesh_sources)
{
    std::string d = tmpdir("cd_test_urdf");
    std::string pkg = d + "/ws/src/arm_description";
    mkdir((d + "/ws").c_str(), 0755);
    mkdir((d + "/ws/src").c_str(), 0755);
    mkdir(pkg.c_str(), 0755);
    mkdir((pkg + "/meshes").c_str(), 0755);
    spit(pkg + "/package.xml", "<?xml version=\"1.0\"?>\n<package format=\"3\"><name>arm_description</name></package>\n");
    // A unit cube, 12 triangles, outward counter-clockwise, in three formats.
    const double V[8][3] = { {0,0,0},{1,0,0},{1,1,0},{0,1,0},{0,0,1},{1,0,1},{1,1,1},{0,1,1} };
    const int F[12][3] = { {0,2,1},{0,3,2},{4,5,6},{4,6,7},{0,1,5},{0,5,4},{1,2,6},{1,6,5},{2,3,7},{2,7,6},{3,0,4},{3,4,7} };
    {
        std::ofstream o(pkg + "/meshes/cube.obj");
        for (auto &v : V)
            o << "v " << v[0] << " " << v[1] << " " << v[2] << "\n";
        for (auto &f : F)
            o << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
    }
    {
        std::ofstream o(d + "/cube.stl");
        o << "solid cube\n";
        for (auto &f : F) {
            o << "facet normal 0 0 0\nouter loop\n";
            for (int k = 0; k < 3; k++)
                o << "vertex " << V[f[k]][0] << " " << V[f[k]][1] << " " << V[f[k]][2] << "\n";
            o << "endloop\nendfacet\n";
        }
        o << "endsolid cube\n";
    }
    {
        std::ofstream o(d + "/cube.dae");
        o << "<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" version=\"1.4.1\">\n"
             "<asset><unit meter=\"0.001\"/><up_axis>Z_UP</up_axis></asset>\n"
             "<library_geometries><geometry id=\"g\"><mesh>\n<source id=\"p\"><float_array id=\"pa\" count=\"24\">";
        for (auto &v : V)
            o << v[0] * 1000 << " " << v[1] * 1000 << " " << v[2] * 1000 << " ";
        o << "</float_array><technique_common><accessor source=\"#pa\" count=\"8\" stride=\"3\">"
             "<param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/><param name=\"Z\" type=\"float\"/>"
             "</accessor></technique_common></source>\n<vertices id=\"v\"><input semantic=\"POSITION\" source=\"#p\"/></vertices>\n"
             "<triangles count=\"12\"><input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/><p>";
        for (auto &f : F)
            o << f[0] << " " << f[1] << " " << f[2] << " ";
        o << "</p></triangles>\n</mesh></geometry></library_geometries>\n"
             "<library_visual_scenes><visual_scene id=\"s\"><node id=\"n\"><instance_geometry url=\"#g\"/></node>"
             "</visual_scene></library_visual_scenes>\n<scene><instance_visual_scene url=\"#s\"/></scene>\n</COLLADA>\n";
    }
    std::string u = edit(kUrdf, "<collision><origin xyz=\"0 0 0.05\"/><geometry><box size=\"0.04 0.04 0.1\"/></geometry></collision>",
                         "<collision><geometry><mesh filename=\"package://arm_description/meshes/cube.obj\" scale=\"0.01 0.02 0.03\"/></geometry></collision>\n"
                         "    <collision><geometry><mesh filename=\"file://" + d + "/cube.stl\" scale=\"0.01 0.01 0.01\"/></geometry></collision>\n"
                         "    <collision><geometry><mesh filename=\"cube.dae\" scale=\"0.05 0.05 0.05\"/></geometry></collision>");
    // Found through the configuration's package_paths (the workspace's src).
    std::string y = edit(kYaml, "  joints:", "  package_paths: [ws/src]\n  joints:");
    Loaded L = load(u, y, d);
    expect_ok(L);
    int n;
    const cd_shape *s = cd_model_shapes(L.m, &n);
    const double scale[3][3] = { {0.01, 0.02, 0.03}, {0.01, 0.01, 0.01}, {0.05, 0.05, 0.05} };
    int k = 0;
    for (int i = 0; i < n; i++) {
        if (s[i].kind != CD_SHAPE_MESH)
            continue;
        ck_assert_int_eq(s[i].ntriangles, 12);
        ck_assert_int_eq(s[i].nvertices, 8);
        double hi[3] = { -1, -1, -1 };
        for (int v = 0; v < s[i].nvertices; v++)
            for (int a = 0; a < 3; a++)
                hi[a] = std::max(hi[a], s[i].vertices[3 * v + a]);
        // COLLADA: <unit meter="0.001"> applies, Z_UP is not rotated.
        for (int a = 0; a < 3; a++)
            ck_assert_msg(std::fabs(hi[a] - scale[k][a]) < 1e-7, "mesh %d axis %d: extent %g, expected %g (%s)", k, a,
                          hi[a], scale[k][a], cd_model_shape_file(L.m, i));
        k++;
    }
    ck_assert_int_eq(k, 3);
    cd_model_free(L.m);
    // Through ROS_PACKAGE_PATH and AMENT_PREFIX_PATH instead.
    L = load(u, kYaml, d);
    expect_err(L, CD_ENOENT, "arm.urdf", line_of(u, "package://arm_description") , "package 'arm_description' not found");
    setenv("ROS_PACKAGE_PATH", (d + "/ws").c_str(), 1);
    L = load(u, kYaml, d);
    expect_ok(L);
    cd_model_free(L.m);
    unsetenv("ROS_PACKAGE_PATH");
    mkdir((d + "/prefix").c_str(), 0755);
    mkdir((d + "/prefix/share").c_str(), 0755);
    ck_assert_int_eq(symlink(pkg.c_str(), (d + "/prefix/share/arm_description").c_str()), 0);
    const char *old = getenv("AMENT_PREFIX_PATH");
    std::string keep = old ? old : "";
    setenv("AMENT_PREFIX_PATH", (d + "/nowhere:" + d + "/prefix").c_str(), 1);
    L = load(u, kYaml, d);
    expect_ok(L);
    cd_model_free(L.m);
    if (old)
        setenv("AMENT_PREFIX_PATH", keep.c_str(), 1);
    else
        unsetenv("AMENT_PREFIX_PATH");
    u = edit(kUrdf, "<box size=\"0.04 0.04 0.1\"/>", "<mesh filename=\"model://arm/tool.stl\"/>");
    expect_err(load(u), CD_ENOENT, "arm.urdf", line_of(u, "model://") , "scheme 'model://' not supported");
}
END_TEST

/* Sensors and bodies declared in the YAML against the same arm edited as
 * URDF: identical dynamics. */
START_TEST(t_yaml_sensor_equals_urdf_edit)
{
    // Edited URDF: a 2 cm F/T sensor (80 g plate) between flange and tool,
    // and a 0.2 kg cable carrier on l1.
    std::string edited = edit(kUrdf, "<joint name=\"tool_joint\" type=\"fixed\">\n    <parent link=\"flange\"/><child link=\"tool\"/><origin xyz=\"0 0 0.01\"/>",
        "<joint name=\"ft_joint\" type=\"fixed\">\n    <parent link=\"flange\"/><child link=\"ft_plate\"/><origin xyz=\"0 0 0\" rpy=\"0 0 0.3\"/>\n  </joint>\n"
        "  <link name=\"ft_plate\"><inertial><origin xyz=\"0 0 0.01\"/><mass value=\"0.08\"/>"
        "<inertia ixx=\"2e-5\" ixy=\"0\" ixz=\"0\" iyy=\"2e-5\" iyz=\"0\" izz=\"3e-5\"/></inertial></link>\n"
        "  <joint name=\"tool_joint\" type=\"fixed\">\n    <parent link=\"ft_plate\"/><child link=\"tool\"/><origin xyz=\"0 0 0.03\" rpy=\"0 0 -0.3\"/>");
    edited = edit(edited, "</robot>", "  <joint name=\"carrier_joint\" type=\"fixed\"><parent link=\"l1\"/><child link=\"carrier\"/>"
        "<origin xyz=\"0.05 0 0.1\" rpy=\"0.2 0 0\"/></joint>\n  <link name=\"carrier\"><inertial><origin xyz=\"0 0.01 0\"/>"
        "<mass value=\"0.2\"/><inertia ixx=\"1e-4\" ixy=\"0\" ixz=\"0\" iyy=\"2e-4\" iyz=\"0\" izz=\"2e-4\"/></inertial></link>\n</robot>");
    std::string ye = "model:\n  urdf: arm.urdf\n  joints: [j1, j2]\n  sensors:\n    - {name: wrist, joint: ft_joint, kind: ft6}\n";
    std::string yd = "model:\n  urdf: arm.urdf\n  joints: [j1, j2]\n"
                     "  attach:\n    - {name: carrier, parent: l1, origin: {xyz: [0.05, 0, 0.1], rpy: [0.2, 0, 0]}, mass: 0.2,\n"
                     "       com: [0, 0.01, 0], inertia: [1e-4, 0, 0, 2e-4, 0, 2e-4]}\n"
                     "  sensors:\n    - name: wrist\n      between: [flange, tool]\n      origin: {rpy: [0, 0, 0.3]}\n"
                     "      offset: {xyz: [0, 0, 0.02]}\n      kind: ft6\n"
                     "      body: {name: ft_plate, mass: 0.08, com: [0, 0, 0.01], inertia: [2e-5, 0, 0, 2e-5, 0, 3e-5]}\n";
    Loaded A = load(edited, ye), B = load(kUrdf, yd);
    expect_ok(A);
    expect_ok(B);
    ck_assert_int_eq(cd_model_coord_count(A.m), 8);
    ck_assert_int_eq(cd_model_coord_count(B.m), 8);
    cd_ws *wa = cd_ws_new(A.m), *wb = cd_ws_new(B.m);
    double q[2] = { 0.7, -1.1 }, qd[2] = { 1.3, -0.4 }, na[8], nb[8], pa[8], pb[8], Ma[4], Mb[4];
    cd_nbar(A.m, wa, q, qd, na);
    cd_nbar(B.m, wb, q, qd, nb);
    cd_momentum(A.m, wa, q, qd, pa);
    cd_momentum(B.m, wb, q, qd, pb);
    cd_mass_matrix(A.m, wa, q, Ma);
    cd_mass_matrix(B.m, wb, q, Mb);
    for (int i = 0; i < 8; i++) {
        ck_assert_msg(std::fabs(na[i] - nb[i]) < 1e-13, "n[%d] %.17g vs %.17g", i, na[i], nb[i]);
        ck_assert_msg(std::fabs(pa[i] - pb[i]) < 1e-13, "p[%d] %.17g vs %.17g", i, pa[i], pb[i]);
    }
    for (int i = 0; i < 4; i++)
        ck_assert_double_eq_tol(Ma[i], Mb[i], 1e-13);
    ck_assert(std::fabs(na[2 + 2]) > 1.0); // the sensor carries the tool's weight: not a trivial zero
    cd_ws_free(wa);
    cd_ws_free(wb);
    cd_model_free(A.m);
    cd_model_free(B.m);
    // Errors: a between with no such joint, a name that exists, a missing parent.
    std::string y = edit(yd, "between: [flange, tool]", "between: [l1, tool]");
    expect_err(load(kUrdf, y), CD_EMODEL, "arm.yaml", line_of(y, "- name: wrist"),
               "no joint from link 'l1' to link 'tool' (the parent of 'tool' is 'flange')");
    y = edit(yd, "{name: carrier,", "{name: l2,");
    expect_err(load(kUrdf, y), CD_EMODEL, "arm.yaml", line_of(y, "{name: l2"), "link 'l2' already exists");
    y = edit(yd, "parent: l1,", "parent: l9,");
    expect_err(load(kUrdf, y), CD_EMODEL, "arm.yaml", line_of(y, "{name: carrier"), "unknown link 'l9'");
    y = edit(yd, "inertia: [1e-4, 0, 0, 2e-4, 0, 2e-4]", "inertia: [1e-4, 0, 0, 2e-4, 0, 5e-4]");
    expect_err(load(kUrdf, y), CD_EPARSE, "arm.yaml", line_of(y, "com: [0, 0.01"), "violate the triangle inequality");
}
END_TEST

extern "C" Suite *suite_urdf(void)
{
    Suite *s = suite_create("urdf");
    TCase *tc = tcase_create("published");
    tcase_add_test(tc, t_arm_loads);
    tcase_add_test(tc, t_visuals_lenient);
    tcase_add_test(tc, t_transmission_joints);
    tcase_add_test(tc, t_xml_forms);
    tcase_add_test(tc, t_values_refused);
    tcase_add_test(tc, t_inertias);
    tcase_add_test(tc, t_warnings);
    tcase_add_test(tc, t_config_checks);
    tcase_add_test(tc, t_mesh_sources);
    tcase_add_test(tc, t_yaml_sensor_equals_urdf_edit);
    suite_add_tcase(s, tc);
    return s;
}
