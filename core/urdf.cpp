// core/urdf.cpp - the URDF reader (see urdf.hpp).
#include "core/urdf.hpp"

#include <tinyxml2.h>

#include <cerrno>
#include <cstdarg>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "core/contactd_core.h"
#include "core/regular_file.h"

namespace cd {
namespace urdf {

using robot::JointType;
using tinyxml2::XMLElement;

namespace {

// Standard URDF elements contactd has no use for: counted per tag and
// reported once each as a note.
struct Ignored {
    int count = 0, line = 0;
    std::string why;
};

struct Reader {
    std::string file;
    Diag &d;
    std::map<std::string, Ignored> ignored;

    Reader(const std::string &f, Diag &dg) : file(f), d(dg) {}

    [[noreturn]] void fail(const XMLElement *e, const char *fmt, ...) __attribute__((format(printf, 3, 4)))
    {
        char buf[1024];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(buf, sizeof buf, fmt, ap);
        va_end(ap);
        d.fail(CD_EMODEL, file, e ? e->GetLineNum() : 1, "%s", buf);
    }

    void ignore(const XMLElement *e, const std::string &what, const char *why)
    {
        Ignored &g = ignored[what];
        if (g.count++ == 0) {
            g.line = e->GetLineNum();
            g.why = why;
        }
    }

    // Children other than the expected ones: standard ones become notes,
    // anything else a warning (a misspelled element loses what it meant).
    void unexpected(const XMLElement *e, const char *in)
    {
        d.warn(file, e->GetLineNum(), "<%s> inside %s is not a URDF element contactd knows: ignored", e->Name(),
               in);
    }

    // "NAME" of a required attribute.
    std::string attr(const XMLElement *e, const char *name, bool required = true)
    {
        const char *v = e->Attribute(name);
        if (!v) {
            if (required)
                fail(e, "<%s>: attribute '%s' missing", e->Name(), name);
            return "";
        }
        return v;
    }

    // A list of exactly n numbers; the attribute's text whole.
    void numbers(const XMLElement *e, const char *name, double *out, int n)
    {
        const char *v = e->Attribute(name);
        std::string what = std::string("<") + e->Name() + " " + name + "=\"" + (v ? v : "") + "\">";
        if (!v)
            fail(e, "<%s>: attribute '%s' missing (expected %d number%s)", e->Name(), name, n, n > 1 ? "s" : "");
        if (strstr(v, "${") || strstr(v, "$("))
            fail(e, "%s: an unexpanded xacro expression; run xacro first (xacro FILE.urdf.xacro > FILE.urdf)",
                 what.c_str());
        const char *p = v;
        for (int i = 0; i < n; i++) {
            while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
                p++;
            char *end;
            errno = 0;
            double x = strtod(p, &end);
            bool sep = *end == 0 || *end == ' ' || *end == '\t' || *end == '\n' || *end == '\r';
            if (end == p || !sep || errno == ERANGE)
                fail(e, "%s: expected %d number%s, item %d is not a number", what.c_str(), n, n > 1 ? "s" : "",
                     i + 1);
            if (!std::isfinite(x))
                fail(e, "%s: expected finite numbers, item %d is %g", what.c_str(), i + 1, x);
            out[i] = x;
            p = end;
        }
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
            p++;
        if (*p)
            fail(e, "%s: expected %d number%s, got more", what.c_str(), n, n > 1 ? "s" : "");
    }

    double number(const XMLElement *e, const char *name)
    {
        double v;
        numbers(e, name, &v, 1);
        return v;
    }

    double positive(const XMLElement *e, const char *name)
    {
        double v = number(e, name);
        if (!(v > 0))
            fail(e, "<%s %s=\"%g\">: expected a positive length (m)", e->Name(), name, v);
        return v;
    }

    // <origin xyz=".." rpy=".."/>, both optional; a second <origin> is an error.
    Pose origin(const XMLElement *parent)
    {
        Pose X;
        const XMLElement *o = parent->FirstChildElement("origin");
        if (!o)
            return X;
        if (o->NextSiblingElement("origin"))
            fail(o->NextSiblingElement("origin"), "<%s>: a second <origin>", parent->Name());
        double v[3];
        if (o->Attribute("xyz")) {
            numbers(o, "xyz", v, 3);
            X.p = Vec3(v[0], v[1], v[2]);
        }
        if (o->Attribute("rpy")) {
            numbers(o, "rpy", v, 3);
            X.R = rpy_to_R(v[0], v[1], v[2]);
        }
        for (const tinyxml2::XMLAttribute *a = o->FirstAttribute(); a; a = a->Next())
            if (strcmp(a->Name(), "xyz") && strcmp(a->Name(), "rpy"))
                d.warn(file, o->GetLineNum(), "<origin %s=...>: unknown attribute ignored (expected xyz, rpy)",
                       a->Name());
        return X;
    }

    void inertial(const XMLElement *e, robot::Link &L)
    {
        L.has_inertial = true;
        Pose X = origin(e);
        const XMLElement *m = e->FirstChildElement("mass");
        if (!m)
            fail(e, "link '%s': <inertial> without <mass>", L.name.c_str());
        double mass = number(m, "value");
        if (mass < 0)
            fail(m, "link '%s': mass %g: expected a mass >= 0 (kg)", L.name.c_str(), mass);
        const XMLElement *in = e->FirstChildElement("inertia");
        Mat3 I = Mat3::Zero();
        if (in) {
            static const char *const k[6] = { "ixx", "ixy", "ixz", "iyy", "iyz", "izz" };
            double v[6];
            for (int i = 0; i < 6; i++)
                v[i] = number(in, k[i]);
            I << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
            // Judged once the tree is known: on a link fixed to the world the
            // inertia takes no part (a warning), elsewhere it is an error.
            L.inertia_physical = physical_inertia(I, &L.inertia_why);
            L.inertia_src = { file, in->GetLineNum() };
        } else if (mass > 0) {
            d.warn(file, e->GetLineNum(), "link '%s': <inertial> without <inertia>: taken as a point mass",
                   L.name.c_str());
        }
        for (const XMLElement *c = e->FirstChildElement(); c; c = c->NextSiblingElement())
            if (strcmp(c->Name(), "origin") && strcmp(c->Name(), "mass") && strcmp(c->Name(), "inertia"))
                unexpected(c, "<inertial>");
        if (mass == 0 && !I.isZero(0))
            d.warn(file, e->GetLineNum(), "link '%s': mass 0 with a non-zero inertia: kept as given (a massless "
                   "body that resists rotation)", L.name.c_str());
        L.inertial.mass = mass;
        L.inertial.com = X.p;
        L.inertial.I = X.R * I * X.R.transpose();
    }

    void collision(const XMLElement *e, robot::Link &L)
    {
        robot::Collision c;
        c.src = { file, e->GetLineNum() };
        c.origin = origin(e);
        const XMLElement *g = e->FirstChildElement("geometry");
        if (!g)
            fail(e, "link '%s': <collision> without <geometry>", L.name.c_str());
        const XMLElement *s = g->FirstChildElement();
        if (!s)
            fail(g, "link '%s': empty <geometry> (expected box, cylinder, sphere, capsule or mesh)", L.name.c_str());
        if (s->NextSiblingElement())
            fail(s->NextSiblingElement(), "link '%s': <geometry> with a second shape <%s>", L.name.c_str(),
                 s->NextSiblingElement()->Name());
        std::string k = s->Name();
        if (k == "box") {
            c.kind = CD_SHAPE_BOX;
            double v[3];
            numbers(s, "size", v, 3);
            if (!(v[0] > 0 && v[1] > 0 && v[2] > 0))
                fail(s, "link '%s': <box size=\"%g %g %g\">: expected positive sizes (m)", L.name.c_str(), v[0],
                     v[1], v[2]);
            c.size = Vec3(v[0], v[1], v[2]);
        } else if (k == "cylinder" || k == "capsule") {
            c.kind = k == "cylinder" ? CD_SHAPE_CYLINDER : CD_SHAPE_CAPSULE;
            c.radius = positive(s, "radius");
            c.length = positive(s, "length");
        } else if (k == "sphere") {
            c.kind = CD_SHAPE_SPHERE;
            c.radius = positive(s, "radius");
        } else if (k == "mesh") {
            c.kind = CD_SHAPE_MESH;
            c.uri = attr(s, "filename");
            if (c.uri.empty())
                fail(s, "link '%s': <mesh filename=\"\">: expected a file name", L.name.c_str());
            if (c.uri.find("$(") != std::string::npos || c.uri.find("${") != std::string::npos)
                fail(s, "link '%s': <mesh filename=\"%s\">: an unexpanded xacro expression; run xacro first",
                     L.name.c_str(), c.uri.c_str());
            if (s->Attribute("scale")) {
                double v[3];
                numbers(s, "scale", v, 3);
                if (v[0] == 0 || v[1] == 0 || v[2] == 0)
                    fail(s, "link '%s': <mesh scale=\"%g %g %g\">: expected non-zero scales", L.name.c_str(), v[0],
                         v[1], v[2]);
                c.scale = Vec3(v[0], v[1], v[2]);
            }
        } else {
            d.warn(file, s->GetLineNum(), "link '%s': collision geometry <%s> is not supported (box, cylinder, "
                   "sphere, capsule, mesh): this collision is not used", L.name.c_str(), s->Name());
            return;
        }
        for (const XMLElement *x = e->FirstChildElement(); x; x = x->NextSiblingElement())
            if (strcmp(x->Name(), "origin") && strcmp(x->Name(), "geometry"))
                unexpected(x, "<collision>");
        L.collisions.push_back(c);
    }

    // n numbers of attribute `name`, or false (a visual is read leniently).
    static bool soft_numbers(const XMLElement *e, const char *name, double *out, int n)
    {
        const char *p = e->Attribute(name);
        if (!p)
            return false;
        for (int i = 0; i < n; i++) {
            char *end;
            double x = strtod(p, &end);
            if (end == p || !std::isfinite(x))
                return false;
            out[i] = x;
            p = end;
        }
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
            p++;
        return *p == 0;
    }

    static bool soft_rgba(const XMLElement *material, double rgba[4])
    {
        const XMLElement *c = material ? material->FirstChildElement("color") : nullptr;
        return c && soft_numbers(c, "rgba", rgba, 4);
    }

    // Top-level <material name=..><color rgba=../></material>, for the
    // visuals that name one.
    std::map<std::string, std::array<double, 4>> materials;

    // A <visual>: kept for the viewers; one contactd cannot draw is left out
    // with a note (the description still loads: nothing else depends on it).
    void visual(const XMLElement *e, robot::Link &L)
    {
        robot::Visual v;
        v.src = { file, e->GetLineNum() };
        auto skip = [&](const char *why) { ignore(e, "<visual>", why); };
        if (const XMLElement *o = e->FirstChildElement("origin")) {
            double a[3];
            if (o->Attribute("xyz")) {
                if (!soft_numbers(o, "xyz", a, 3))
                    return skip("viewers cannot draw it: its origin is not three numbers");
                v.origin.p = Vec3(a[0], a[1], a[2]);
            }
            if (o->Attribute("rpy")) {
                if (!soft_numbers(o, "rpy", a, 3))
                    return skip("viewers cannot draw it: its origin is not three numbers");
                v.origin.R = rpy_to_R(a[0], a[1], a[2]);
            }
        }
        const XMLElement *g = e->FirstChildElement("geometry");
        const XMLElement *s = g ? g->FirstChildElement() : nullptr;
        if (!s)
            return skip("viewers cannot draw it: no geometry");
        v.kind = s->Name();
        double a[3];
        if (v.kind == "box") {
            if (!soft_numbers(s, "size", a, 3))
                return skip("viewers cannot draw it: a box without three sizes");
            v.size = Vec3(a[0], a[1], a[2]);
        } else if (v.kind == "cylinder" || v.kind == "capsule") {
            if (!soft_numbers(s, "radius", &v.radius, 1) || !soft_numbers(s, "length", &v.length, 1))
                return skip("viewers cannot draw it: a cylinder without radius and length");
        } else if (v.kind == "sphere") {
            if (!soft_numbers(s, "radius", &v.radius, 1))
                return skip("viewers cannot draw it: a sphere without a radius");
        } else if (v.kind == "mesh") {
            v.uri = s->Attribute("filename") ? s->Attribute("filename") : "";
            if (v.uri.empty() || v.uri.find("${") != std::string::npos || v.uri.find("$(") != std::string::npos)
                return skip("viewers cannot draw it: a mesh without a usable file name");
            if (s->Attribute("scale")) {
                if (!soft_numbers(s, "scale", a, 3))
                    return skip("viewers cannot draw it: a mesh scale that is not three numbers");
                v.scale = Vec3(a[0], a[1], a[2]);
            }
        } else {
            return skip("viewers cannot draw it: a geometry other than box, cylinder, sphere, capsule and mesh");
        }
        if (const XMLElement *m = e->FirstChildElement("material")) {
            if (soft_rgba(m, v.rgba)) {
                v.has_rgba = true;
            } else if (m->Attribute("name")) {
                auto it = materials.find(m->Attribute("name"));
                if (it != materials.end()) {
                    std::copy(it->second.begin(), it->second.end(), v.rgba);
                    v.has_rgba = true;
                }
            }
        }
        L.visuals.push_back(v);
    }

    void link(const XMLElement *e, robot::Robot &R)
    {
        robot::Link L;
        L.name = attr(e, "name");
        if (L.name.empty())
            fail(e, "<link name=\"\">: expected a name");
        L.src = { file, e->GetLineNum() };
        const XMLElement *first_inertial = nullptr;
        for (const XMLElement *c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            std::string k = c->Name();
            if (k == "inertial") {
                if (first_inertial)
                    fail(c, "link '%s': a second <inertial> (first at line %d)", L.name.c_str(),
                         first_inertial->GetLineNum());
                first_inertial = c;
                inertial(c, L);
            } else if (k == "collision") {
                collision(c, L);
            } else if (k == "visual") {
                visual(c, L);
            } else {
                unexpected(c, ("link '" + L.name + "'").c_str());
            }
        }
        R.links.push_back(L);
    }

    void joint(const XMLElement *e, robot::Robot &R, std::vector<std::pair<std::string, std::string>> &ends)
    {
        robot::Joint J;
        J.name = attr(e, "name");
        if (J.name.empty())
            fail(e, "<joint name=\"\">: expected a name");
        J.src = { file, e->GetLineNum() };
        std::string t = attr(e, "type");
        static const std::map<std::string, JointType> types = {
            { "fixed", JointType::Fixed },         { "revolute", JointType::Revolute },
            { "continuous", JointType::Continuous }, { "prismatic", JointType::Prismatic },
            { "floating", JointType::Floating },   { "planar", JointType::Planar },
        };
        auto ty = types.find(t);
        if (ty == types.end())
            fail(e, "joint '%s': type '%s': expected revolute, continuous, prismatic, fixed, floating or planar",
                 J.name.c_str(), t.c_str());
        J.type = ty->second;
        std::string parent, child;
        bool have_axis = false;
        for (const XMLElement *c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            std::string k = c->Name();
            if (k == "parent" || k == "child") {
                std::string &dst = k == "parent" ? parent : child;
                if (!dst.empty())
                    fail(c, "joint '%s': a second <%s>", J.name.c_str(), k.c_str());
                dst = attr(c, "link");
                if (dst.empty())
                    fail(c, "joint '%s': <%s link=\"\">: expected a link name", J.name.c_str(), k.c_str());
            } else if (k == "origin") {
                // read below (one allowed)
            } else if (k == "axis") {
                double v[3];
                numbers(c, "xyz", v, 3);
                Vec3 a(v[0], v[1], v[2]);
                if (robot::movable(J.type) && a.norm() < 1e-9)
                    fail(c, "joint '%s': <axis xyz=\"%g %g %g\">: expected a non-zero axis", J.name.c_str(), v[0],
                         v[1], v[2]);
                if (a.norm() >= 1e-9)
                    J.axis = a.normalized();
                have_axis = true;
            } else if (k == "mimic") {
                J.mimic = attr(c, "joint");
                if (c->Attribute("multiplier"))
                    J.mimic_multiplier = number(c, "multiplier");
                if (c->Attribute("offset"))
                    J.mimic_offset = number(c, "offset");
                J.mimic_line = c->GetLineNum();
            } else if (k == "dynamics") {
                if (c->Attribute("damping"))
                    number(c, "damping");
                if (c->Attribute("friction"))
                    number(c, "friction");
                ignore(c, "<dynamics>", "damping and friction are simulation parameters; the observer works from "
                       "measured torques");
            } else if (k == "limit" || k == "safety_controller" || k == "calibration") {
                ignore(c, "<" + k + ">", "the observer needs no joint limits or calibration");
            } else {
                unexpected(c, ("joint '" + J.name + "'").c_str());
            }
        }
        (void)have_axis;
        if (parent.empty())
            fail(e, "joint '%s': <parent link=...> missing", J.name.c_str());
        if (child.empty())
            fail(e, "joint '%s': <child link=...> missing", J.name.c_str());
        J.origin = origin(e);
        R.joints.push_back(J);
        ends.push_back({ parent, child });
    }

    void robot(const XMLElement *root, robot::Robot &R)
    {
        R.name = root->Attribute("name") ? root->Attribute("name") : "";
        std::vector<std::pair<std::string, std::string>> ends;
        for (const XMLElement *c = root->FirstChildElement("material"); c; c = c->NextSiblingElement("material")) {
            std::array<double, 4> rgba;
            if (c->Attribute("name") && soft_rgba(c, rgba.data()))
                materials[c->Attribute("name")] = rgba;
        }
        for (const XMLElement *c = root->FirstChildElement(); c; c = c->NextSiblingElement()) {
            std::string k = c->Name();
            if (k == "link")
                link(c, R);
            else if (k == "joint")
                joint(c, R, ends);
            else if (k == "material")
                continue;   // read above, for the visuals
            else if (k == "transmission" || k == "ros2_control")
                ignore(c, "<" + k + ">", "joint torques come from the configured devices");
            else if (k == "gazebo")
                ignore(c, "<gazebo>", "simulator settings");
            else if (k.rfind("xacro:", 0) == 0)
                fail(c, "<%s>: xacro markup; run xacro first (xacro FILE.urdf.xacro > FILE.urdf)", c->Name());
            else
                d.warn(file, c->GetLineNum(), "<%s> in <robot> is not a URDF element contactd knows: ignored",
                       c->Name());
        }
        if (R.links.empty())
            fail(root, "no <link> in <robot>");
        std::map<std::string, int> lk, jk;
        for (size_t i = 0; i < R.links.size(); i++) {
            auto ins = lk.emplace(R.links[i].name, (int)i);
            if (!ins.second)
                d.fail(CD_EMODEL, file, R.links[i].src.line, "link '%s' defined twice (first at line %d)",
                       R.links[i].name.c_str(), R.links[ins.first->second].src.line);
        }
        std::vector<int> parent_of(R.links.size(), -1);
        for (size_t j = 0; j < R.joints.size(); j++) {
            robot::Joint &J = R.joints[j];
            auto ins = jk.emplace(J.name, (int)j);
            if (!ins.second)
                d.fail(CD_EMODEL, file, J.src.line, "joint '%s' defined twice (first at line %d)", J.name.c_str(),
                       R.joints[ins.first->second].src.line);
            auto p = lk.find(ends[j].first), ch = lk.find(ends[j].second);
            if (p == lk.end())
                d.fail(CD_EMODEL, file, J.src.line, "joint '%s': unknown parent link '%s'", J.name.c_str(),
                       ends[j].first.c_str());
            if (ch == lk.end())
                d.fail(CD_EMODEL, file, J.src.line, "joint '%s': unknown child link '%s'", J.name.c_str(),
                       ends[j].second.c_str());
            J.parent = p->second;
            J.child = ch->second;
            if (J.parent == J.child)
                d.fail(CD_EMODEL, file, J.src.line, "loop: joint '%s' joins link '%s' to itself", J.name.c_str(),
                       ends[j].first.c_str());
            if (parent_of[J.child] >= 0)
                d.fail(CD_EMODEL, file, J.src.line,
                       "loop: link '%s' is the child of joint '%s' (line %d) and of joint '%s'",
                       ends[j].second.c_str(), R.joints[parent_of[J.child]].name.c_str(),
                       R.joints[parent_of[J.child]].src.line, J.name.c_str());
            parent_of[J.child] = (int)j;
        }
        int root_link = -1;
        for (size_t i = 0; i < R.links.size(); i++)
            if (parent_of[i] < 0) {
                if (root_link >= 0)
                    d.fail(CD_EMODEL, file, R.links[i].src.line,
                           "link '%s' and link '%s' (line %d) both have no parent joint: expected one root link",
                           R.links[i].name.c_str(), R.links[root_link].name.c_str(), R.links[root_link].src.line);
                root_link = (int)i;
            }
        if (root_link < 0)
            fail(root, "no root link: every link is the child of a joint (a loop)");
        // Every link reaches the root: otherwise it sits on a loop.
        for (size_t i = 0; i < R.links.size(); i++) {
            size_t steps = 0;
            for (int k = (int)i; parent_of[k] >= 0; k = R.joints[parent_of[k]].parent)
                if (++steps > R.links.size())
                    d.fail(CD_EMODEL, file, R.links[i].src.line, "loop: link '%s' is its own ancestor",
                           R.links[i].name.c_str());
        }
        R.index();
        for (auto &g : ignored)
            d.note(file, g.second.line, "%d %s element%s ignored (%s)", g.second.count, g.first.c_str(),
                   g.second.count > 1 ? "s" : "", g.second.why.c_str());
    }
};

} // namespace

bool physical_inertia(const Mat3 &I, std::string *why)
{
    if (!I.allFinite()) {
        *why = "is not finite";
        return false;
    }
    Eigen::SelfAdjointEigenSolver<Mat3> es(I, Eigen::EigenvaluesOnly);
    Vec3 e = es.eigenvalues();
    // Round-off in published inertias reaches 1e-22 on moments of 1e-3 (a
    // relative 1e-9 covers it); 1e-12 kg·m² (a gram at 30 µm) is nothing on
    // any arm. Published moments are rounded to a few digits and often
    // approximated: the triangle inequality is held to 1 % of the largest.
    double tol = std::max(1e-9 * std::fabs(e[2]), 1e-12);
    double tri_tol = std::max(1e-2 * std::fabs(e[2]), 1e-12);
    char b[200];
    if (e[0] < -tol) {
        snprintf(b, sizeof b, "principal moments %.6g, %.6g, %.6g: expected none negative (positive semidefinite)",
                 e[0], e[1], e[2]);
        *why = b;
        return false;
    }
    if (e[0] + e[1] < e[2] - tri_tol) {
        snprintf(b, sizeof b, "principal moments %.6g, %.6g, %.6g violate the triangle inequality by %.1f %% (no "
                 "body has them)", e[0], e[1], e[2], 100 * (e[2] - e[0] - e[1]) / e[2]);
        *why = b;
        return false;
    }
    return true;
}

void read_text(const std::string &text, const std::string &path, robot::Robot *out, Diag &d)
{
    tinyxml2::XMLDocument doc;
    if (doc.Parse(text.c_str(), text.size()) != tinyxml2::XML_SUCCESS)
        d.fail(CD_EMODEL, path, doc.ErrorLineNum(), "not well-formed XML: %s", doc.ErrorStr());
    const XMLElement *root = doc.RootElement();
    if (!root || strcmp(root->Name(), "robot") != 0)
        d.fail(CD_EMODEL, path, root ? root->GetLineNum() : 1, "expected a <robot> root element, got <%s>",
               root ? root->Name() : "");
    robot::Robot R;
    Reader rd(path, d);
    rd.robot(root, R);
    *out = std::move(R);
}

void read(const std::string &path, robot::Robot *out, Diag &d)
{
    char why[512];
    FILE *f = cd_open_regular(path.c_str(), CD_CAP_URDF, "the URDF", why, sizeof why);
    if (!f)
        d.fail(errno == ENOENT ? CD_ENOENT : CD_EPARSE, path, 0, "%s",
               strncmp(why, path.c_str(), path.size()) ? why : why + path.size() + 2);
    std::string text;
    char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0)
        text.append(buf, n);
    fclose(f);
    read_text(text, path, out, d);
}

} // namespace urdf
} // namespace cd
