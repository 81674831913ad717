// core/robot.hpp - the robot description as the configuration states it:
// the URDF's links and joints (core/urdf.cpp) plus the bodies and sensors the
// YAML adds (core/attach.cpp), before fixed joints are merged into the nodes
// of core/model.hpp.
//
// This is the one reading of the robot shared by every consumer: the core
// builds its tree from it, `contactd-model info` reports it, and the
// simulator (tests/sim) builds its own independent dynamics from it, so the
// two can never read the configuration differently.
//
// Conventions are the URDF's: a joint's origin is the pose of its frame in
// the parent link's frame; the child link's frame is the joint frame moved
// by the joint; axes are unit vectors in the joint frame; an inertial is
// given about its centre of mass in link axes (a URDF <inertial> with a
// rotated frame is rotated into link axes on reading).
#ifndef CONTACTD_CORE_ROBOT_HPP
#define CONTACTD_CORE_ROBOT_HPP

#include <map>
#include <string>
#include <vector>

#include "core/shapes.h"
#include "core/spatial.hpp"

namespace cd {
namespace robot {

enum class JointType { Fixed, Revolute, Continuous, Prismatic, Floating, Planar };

const char *joint_type_name(JointType t);
inline bool movable(JointType t)
{
    return t == JointType::Revolute || t == JointType::Continuous || t == JointType::Prismatic;
}

// Where an element was declared, for messages ("FILE:LINE").
struct Source {
    std::string file;
    int line = 0;
};

struct Inertial {
    double mass = 0;
    Vec3 com = Vec3::Zero();    // centre of mass, link frame
    Mat3 I = Mat3::Zero();      // rotational inertia about the centre of mass, link axes
};

struct Collision {
    cd_shape_kind kind = CD_SHAPE_SPHERE;
    Pose origin;                // shape frame in the link frame
    double radius = 0, length = 0;
    Vec3 size = Vec3::Zero();   // box: full edge lengths
    std::string uri;            // mesh: as written (package://, file://, relative, absolute)
    std::string path;           // mesh: the file it resolved to
    Vec3 scale = Vec3::Ones();  // mesh
    int mesh = -1;              // mesh: index into cd_model::meshes once read
    Source src;
};

// A <visual>: what viewers draw (contactd-view, the exports); no part of
// the dynamics or the localization. Read leniently: a visual contactd
// cannot draw is left out with a note, never a refusal.
struct Visual {
    std::string kind;           // box, cylinder, sphere, capsule or mesh
    Pose origin;                // shape frame in the link frame
    double radius = 0, length = 0;
    Vec3 size = Vec3::Zero();   // box: full edge lengths
    std::string uri;            // mesh: as written
    std::string path;           // mesh: the file it resolved to, "" when not found
    Vec3 scale = Vec3::Ones();  // mesh
    bool has_rgba = false;      // a <material> colour (inline or named at the top level)
    double rgba[4] = { 0.8, 0.8, 0.8, 1.0 };
    Source src;
};

struct Link {
    std::string name;
    bool has_inertial = false;
    Inertial inertial;
    bool inertia_physical = true;  // false: see inertia_why (core/urdf.hpp)
    std::string inertia_why;
    Source inertia_src;            // the <inertia> element
    std::vector<Collision> collisions;
    std::vector<Visual> visuals;
    bool from_config = false;   // added by the YAML (model.attach, a sensor's body, model.mount)
    Source src;
};

struct Joint {
    std::string name;
    JointType type = JointType::Fixed;
    int parent = -1, child = -1;   // link indices
    Pose origin;                   // joint frame in the parent link frame
    Vec3 axis = Vec3::UnitX();     // unit axis, joint frame (URDF default x)
    std::string mimic;             // <mimic joint=...>: checked against model.locked, not enforced
    double mimic_multiplier = 1, mimic_offset = 0;
    int mimic_line = 0;
    bool from_config = false;
    Source src;
};

struct Robot {
    std::string name;
    std::vector<Link> links;
    std::vector<Joint> joints;
    int root = -1;                      // the link no joint has as its child
    std::vector<int> parent_joint;      // per link: its joint, -1 for the root
    std::map<std::string, int> link_index, joint_index;

    int find_link(const std::string &n) const
    {
        auto it = link_index.find(n);
        return it == link_index.end() ? -1 : it->second;
    }
    int find_joint(const std::string &n) const
    {
        auto it = joint_index.find(n);
        return it == joint_index.end() ? -1 : it->second;
    }
    // Recomputes link_index, joint_index, parent_joint and root from links
    // and joints; the structure checks (unknown links, two parents, loops,
    // one root) are made by the reader before this is called.
    void index();
};

} // namespace robot
} // namespace cd

#endif
