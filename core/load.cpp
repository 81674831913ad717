// core/load.cpp - cd_model_load: the `model:` / `observer:` (/ `contact:`)
// sections of the YAML configuration (libyaml, with line numbers), the URDF
// (core/urdf.cpp), the bodies and sensors the YAML adds to it, the collision
// meshes (core/mesh.cpp), checked and turned into the tree of
// core/model.hpp.
//
// Error messages are "FILE:LINE: ..." and name the YAML key or URDF element.
// Warnings and notes are kept in the model (cd_model_warning, cd_model_note).
#include <yaml.h>

#include "core/regular_file.h"

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <set>

#include "core/dynamics.hpp"
#include "core/mesh.hpp"
#include "core/urdf.hpp"

using namespace cd;

namespace {

// Error sink: formats into the caller's buffer, then unwinds by exception
// (load time only; nothing here is real-time). `file` is the file the
// current messages name.
struct Ctx {
    Diag diag;
    std::string file;
    yaml_document_t *doc = nullptr;

    Ctx(char *err, size_t errlen, const std::string &f) : file(f)
    {
        diag.err = err;
        diag.errlen = errlen;
    }

    [[noreturn]] void fail(int code, int line, const char *fmt, ...) __attribute__((format(printf, 4, 5)))
    {
        char buf[2048];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(buf, sizeof buf, fmt, ap);
        va_end(ap);
        diag.fail(code, file, line, "%s", buf);
    }
};

// ---- YAML helpers -----------------------------------------------------------

int line_of(const yaml_node_t *n) { return (int)n->start_mark.line + 1; }

const char *kind_name(const yaml_node_t *n)
{
    switch (n->type) {
    case YAML_SCALAR_NODE: return "a scalar";
    case YAML_SEQUENCE_NODE: return "a list";
    case YAML_MAPPING_NODE: return "a mapping";
    default: return "nothing";
    }
}

std::string scalar(const yaml_node_t *n)
{
    return std::string((const char *)n->data.scalar.value, n->data.scalar.length);
}

std::string describe(const yaml_node_t *n)
{
    if (n->type == YAML_SCALAR_NODE)
        return "'" + scalar(n) + "'";
    return kind_name(n);
}

yaml_node_t *node(Ctx &c, int id) { return yaml_document_get_node(c.doc, id); }

std::string get_string(Ctx &c, const yaml_node_t *n, const std::string &key)
{
    if (n->type != YAML_SCALAR_NODE || n->data.scalar.length == 0)
        c.fail(CD_EPARSE, line_of(n), "key '%s': expected a name, got %s", key.c_str(), describe(n).c_str());
    std::string s = scalar(n);
    if (s.size() >= CD_NAME_MAX)
        c.fail(CD_ERANGE, line_of(n), "key '%s': expected a name shorter than %d characters, got %zu",
               key.c_str(), CD_NAME_MAX, s.size());
    return s;
}

double get_number(Ctx &c, const yaml_node_t *n, const std::string &key)
{
    if (n->type == YAML_SCALAR_NODE) {
        std::string s = scalar(n);
        // A few symbolic values make rotations readable (pi, -pi/2, ...).
        double sign = 1;
        std::string t = s;
        if (!t.empty() && (t[0] == '-' || t[0] == '+')) {
            sign = t[0] == '-' ? -1 : 1;
            t = t.substr(1);
        }
        if (t.rfind("pi", 0) == 0) {
            std::string rest = t.substr(2);
            if (rest.empty())
                return sign * M_PI;
            if (rest[0] == '/' && rest.size() > 1) {
                char *end;
                double d = strtod(rest.c_str() + 1, &end);
                if (*end == 0 && d != 0)
                    return sign * M_PI / d;
            }
        } else if (!s.empty()) {
            char *end;
            errno = 0;
            double v = strtod(s.c_str(), &end);
            if (*end == 0 && errno == 0 && std::isfinite(v))
                return v;
        }
    }
    c.fail(CD_EPARSE, line_of(n), "key '%s': expected a number, got %s", key.c_str(), describe(n).c_str());
}

double get_positive(Ctx &c, const yaml_node_t *n, const std::string &key, const char *unit, double max = 1e6)
{
    double v = get_number(c, n, key);
    if (!(v > 0) || v > max)
        c.fail(CD_EPARSE, line_of(n), "key '%s': expected a positive number (%s) up to %g, got %s", key.c_str(), unit,
               max, describe(n).c_str());
    return v;
}

// A file name or path: no length limit.
std::string get_path(Ctx &c, const yaml_node_t *n, const std::string &key)
{
    if (n->type != YAML_SCALAR_NODE || n->data.scalar.length == 0)
        c.fail(CD_EPARSE, line_of(n), "key '%s': expected a file name, got %s", key.c_str(), describe(n).c_str());
    return scalar(n);
}

std::vector<yaml_node_t *> get_list(Ctx &c, yaml_node_t *n, const std::string &key)
{
    if (n->type != YAML_SEQUENCE_NODE)
        c.fail(CD_EPARSE, line_of(n), "key '%s': expected a list, got %s", key.c_str(), describe(n).c_str());
    std::vector<yaml_node_t *> v;
    for (yaml_node_item_t *it = n->data.sequence.items.start; it < n->data.sequence.items.top; it++)
        v.push_back(node(c, *it));
    return v;
}

void get_vec(Ctx &c, yaml_node_t *n, const std::string &key, double *out, size_t count)
{
    auto items = get_list(c, n, key);
    if (items.size() != count)
        c.fail(CD_EPARSE, line_of(n), "key '%s': expected a list of %zu numbers, got %zu items", key.c_str(),
               count, items.size());
    for (size_t i = 0; i < count; i++)
        out[i] = get_number(c, items[i], key + "[" + std::to_string(i) + "]");
}

using Pairs = std::vector<std::pair<yaml_node_t *, yaml_node_t *>>;

Pairs get_map(Ctx &c, yaml_node_t *n, const std::string &key)
{
    if (n->type != YAML_MAPPING_NODE)
        c.fail(CD_EPARSE, line_of(n), "key '%s': expected a mapping, got %s", key.c_str(), describe(n).c_str());
    Pairs v;
    std::set<std::string> seen;
    for (yaml_node_pair_t *p = n->data.mapping.pairs.start; p < n->data.mapping.pairs.top; p++) {
        yaml_node_t *k = node(c, p->key), *val = node(c, p->value);
        if (k->type != YAML_SCALAR_NODE)
            c.fail(CD_EPARSE, line_of(k), "key '%s': expected scalar keys, got %s", key.c_str(), kind_name(k));
        if (!seen.insert(scalar(k)).second)
            c.fail(CD_EPARSE, line_of(k), "key '%s.%s': duplicate key", key.c_str(), scalar(k).c_str());
        v.push_back({k, val});
    }
    return v;
}

// ---- configuration ----------------------------------------------------------

// A rigid body the YAML declares: a sensor's distal part, an attached tool,
// handle or cable carrier, the mount under the root link. (A payload
// attached at run time is the same description.)
struct BodyCfg {
    std::string name;
    bool has_inertial = false;
    robot::Inertial inertial;
    std::vector<robot::Collision> collisions;
    int line = 0;
};

struct AttachCfg {
    BodyCfg body;
    std::string parent;
    Pose origin;
    int line = 0;
};

struct SensorCfg {
    std::string name, joint, between[2];
    cd_sensor_kind kind;
    Vec3 axis = Vec3::Zero();
    double sign = -1;
    Mat3 R = Mat3::Identity();
    bool have_origin = false, have_offset = false, have_body = false;
    Pose origin, offset;
    BodyCfg body;
    int line;
};

struct GainCfg {
    std::string name;
    std::vector<double> values;
    int line;
};

struct Cfg {
    std::string urdf;
    int urdf_line = 1;
    std::vector<std::string> package_paths;
    std::vector<std::string> joints;
    std::vector<int> joint_lines;
    std::vector<std::pair<std::string, double>> locked;
    std::vector<int> locked_lines;
    Vec3 gravity = Vec3(0, 0, -9.81);
    bool have_mount = false;
    AttachCfg mount;            // parent unused: the body goes under the root link
    std::vector<AttachCfg> attach;
    std::vector<SensorCfg> sensors;
    double rate_hz = 8000;
    int mode = CD_MODE_EXTENDED;
    double gain_joints = 50, gain_sensors = 50;
    std::vector<GainCfg> gains;
    double detect_gain = 0;                  // 0: detection on the identification residuals
    int detect_gain_line = 0;
    int vf_type = 0;                         // observer.velocity_filter: 0 none, 1 lowpass1, 2 butterworth2
    double vf_cutoff = 0;
    int discretization = CD_DISCRETE_ZOH;
    struct GainLine { int which; int line; double value; };
    std::vector<GainLine> gain_lines;   // where each gain was given, for the bound on K dt
    yaml_node_t *contact = nullptr;
    yaml_node_t *payloads = nullptr;
};

std::string dir_of(const std::string &path)
{
    size_t s = path.rfind('/');
    return s == std::string::npos ? "." : s == 0 ? "/" : path.substr(0, s);
}

std::string resolve(const std::string &base_dir, const std::string &p)
{
    if (!p.empty() && p[0] == '/')
        return p;
    return base_dir + "/" + p;
}

// {xyz: [x, y, z], rpy: [r, p, y]}, both optional.
Pose get_origin(Ctx &c, yaml_node_t *n, const std::string &key)
{
    Pose X;
    for (auto &kv : get_map(c, n, key)) {
        std::string k = scalar(kv.first);
        double v[3];
        if (k == "xyz") {
            get_vec(c, kv.second, key + ".xyz", v, 3);
            X.p = Vec3(v[0], v[1], v[2]);
        } else if (k == "rpy") {
            get_vec(c, kv.second, key + ".rpy", v, 3);
            X.R = rpy_to_R(v[0], v[1], v[2]);
        } else {
            c.fail(CD_EPARSE, line_of(kv.first), "key '%s.%s': unknown key (expected xyz, rpy)", key.c_str(),
                   k.c_str());
        }
    }
    return X;
}

// A collision shape: {shape: box|cylinder|sphere|capsule|mesh, size: [3] |
// radius, length | file, scale: [3], xyz: [3], rpy: [3]}.
robot::Collision get_collision(Ctx &c, yaml_node_t *n, const std::string &key)
{
    robot::Collision s;
    s.src = { c.file, line_of(n) };
    std::string kind;
    std::set<std::string> given;
    for (auto &kv : get_map(c, n, key)) {
        std::string k = scalar(kv.first), kk = key + "." + k;
        given.insert(k);
        double v[3];
        if (k == "shape") {
            kind = get_string(c, kv.second, kk);
        } else if (k == "size") {
            get_vec(c, kv.second, kk, v, 3);
            s.size = Vec3(v[0], v[1], v[2]);
            if (!(v[0] > 0 && v[1] > 0 && v[2] > 0))
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected three positive lengths (m)", kk.c_str());
        } else if (k == "radius") {
            s.radius = get_positive(c, kv.second, kk, "m");
        } else if (k == "length") {
            s.length = get_positive(c, kv.second, kk, "m");
        } else if (k == "file") {
            s.uri = get_path(c, kv.second, kk);
        } else if (k == "scale") {
            get_vec(c, kv.second, kk, v, 3);
            s.scale = Vec3(v[0], v[1], v[2]);
            if (v[0] == 0 || v[1] == 0 || v[2] == 0)
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected non-zero scales", kk.c_str());
        } else if (k == "xyz") {
            get_vec(c, kv.second, kk, v, 3);
            s.origin.p = Vec3(v[0], v[1], v[2]);
        } else if (k == "rpy") {
            get_vec(c, kv.second, kk, v, 3);
            s.origin.R = rpy_to_R(v[0], v[1], v[2]);
        } else {
            c.fail(CD_EPARSE, line_of(kv.first),
                   "key '%s': unknown key (expected shape, size, radius, length, file, scale, xyz, rpy)", kk.c_str());
        }
    }
    struct Kind {
        const char *name;
        cd_shape_kind kind;
        std::vector<std::string> need;
    };
    static const Kind kinds[] = {
        { "box", CD_SHAPE_BOX, { "size" } },
        { "cylinder", CD_SHAPE_CYLINDER, { "radius", "length" } },
        { "capsule", CD_SHAPE_CAPSULE, { "radius", "length" } },
        { "sphere", CD_SHAPE_SPHERE, { "radius" } },
        { "mesh", CD_SHAPE_MESH, { "file" } },
    };
    const Kind *kd = nullptr;
    for (const Kind &k : kinds)
        if (kind == k.name)
            kd = &k;
    if (!kd)
        c.fail(CD_EPARSE, line_of(n), "key '%s.shape': expected box, cylinder, capsule, sphere or mesh, got '%s'",
               key.c_str(), kind.c_str());
    s.kind = kd->kind;
    static const char *const dims[] = { "size", "radius", "length", "file", "scale" };
    for (const char *dname : dims) {
        bool needed = false;
        for (const std::string &x : kd->need)
            needed |= x == dname;
        bool allowed = needed || (s.kind == CD_SHAPE_MESH && !strcmp(dname, "scale"));
        if (needed && !given.count(dname))
            c.fail(CD_EPARSE, line_of(n), "key '%s.%s': missing (a %s needs it)", key.c_str(), dname, kd->name);
        if (!allowed && given.count(dname))
            c.fail(CD_EPARSE, line_of(n), "key '%s.%s': not a dimension of a %s", key.c_str(), dname, kd->name);
    }
    return s;
}

// Body keys (name, mass, com, inertia, collision) of mapping key/k into b;
// false when k is not one of them.
bool body_key(Ctx &c, const std::string &k, yaml_node_t *kn, yaml_node_t *v, const std::string &key, BodyCfg &b)
{
    std::string kk = key + "." + k;
    if (k == "name") {
        b.name = get_string(c, v, kk);
    } else if (k == "mass") {
        b.inertial.mass = get_number(c, v, kk);
        if (b.inertial.mass < 0)
            c.fail(CD_EPARSE, line_of(v), "key '%s': expected a mass >= 0 (kg), got %s", kk.c_str(),
                   describe(v).c_str());
        b.has_inertial = true;
    } else if (k == "com") {
        double a[3];
        get_vec(c, v, kk, a, 3);
        b.inertial.com = Vec3(a[0], a[1], a[2]);
    } else if (k == "inertia") {
        double a[6];
        get_vec(c, v, kk + " [ixx, ixy, ixz, iyy, iyz, izz]", a, 6);
        Mat3 I;
        I << a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5];
        std::string why;
        if (!urdf::physical_inertia(I, &why))
            c.fail(CD_EPARSE, line_of(v), "key '%s': inertia %s", kk.c_str(), why.c_str());
        b.inertial.I = I;
    } else if (k == "collision") {
        int i = 0;
        for (yaml_node_t *it : get_list(c, v, kk))
            b.collisions.push_back(get_collision(c, it, kk + "[" + std::to_string(i++) + "]"));
    } else {
        (void)kn;
        return false;
    }
    return true;
}

void parse_attach(Ctx &c, yaml_node_t *n, const std::string &key, AttachCfg &a, bool mount)
{
    a.line = a.body.line = line_of(n);
    bool have_parent = false;
    for (auto &kv : get_map(c, n, key)) {
        std::string k = scalar(kv.first), kk = key + "." + k;
        if (body_key(c, k, kv.first, kv.second, key, a.body))
            continue;
        if (k == "parent" && !mount) {
            a.parent = get_string(c, kv.second, kk);
            have_parent = true;
        } else if (k == "origin") {
            a.origin = get_origin(c, kv.second, kk);
        } else {
            c.fail(CD_EPARSE, line_of(kv.first), "key '%s': unknown key (expected name, %sorigin, mass, com, inertia, "
                   "collision)", kk.c_str(), mount ? "" : "parent, ");
        }
    }
    if (a.body.name.empty())
        c.fail(CD_EPARSE, a.line, "key '%s.name': missing", key.c_str());
    if (!mount && !have_parent)
        c.fail(CD_EPARSE, a.line, "key '%s.parent': missing (the link the body is fixed to)", key.c_str());
}

void parse_sensor(Ctx &c, yaml_node_t *n, int idx, Cfg &cfg)
{
    std::string base = "model.sensors[" + std::to_string(idx) + "]";
    SensorCfg s;
    s.line = line_of(n);
    bool have_name = false, have_joint = false, have_between = false, have_kind = false, have_axis = false;
    int axis_line = 0;
    for (auto &kv : get_map(c, n, base)) {
        std::string k = scalar(kv.first), key = base + "." + k;
        if (k == "name") {
            s.name = get_string(c, kv.second, key);
            have_name = true;
        } else if (k == "joint") {
            s.joint = get_string(c, kv.second, key);
            have_joint = true;
        } else if (k == "between") {
            auto items = get_list(c, kv.second, key);
            if (items.size() != 2)
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected [parent link, child link], got %zu items",
                       key.c_str(), items.size());
            s.between[0] = get_string(c, items[0], key + "[0]");
            s.between[1] = get_string(c, items[1], key + "[1]");
            have_between = true;
        } else if (k == "origin") {
            s.origin = get_origin(c, kv.second, key);
            s.have_origin = true;
        } else if (k == "offset") {
            s.offset = get_origin(c, kv.second, key);
            s.have_offset = true;
        } else if (k == "body") {
            s.body.line = line_of(kv.second);
            for (auto &bk : get_map(c, kv.second, key))
                if (!body_key(c, scalar(bk.first), bk.first, bk.second, key, s.body))
                    c.fail(CD_EPARSE, line_of(bk.first),
                           "key '%s.%s': unknown key (expected name, mass, com, inertia, collision)", key.c_str(),
                           scalar(bk.first).c_str());
            s.have_body = true;
        } else if (k == "kind") {
            std::string v = get_string(c, kv.second, key);
            if (v == "ft6")
                s.kind = CD_SENSOR_FT6;
            else if (v == "torque1")
                s.kind = CD_SENSOR_TORQUE1;
            else
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected ft6 or torque1, got '%s'", key.c_str(),
                       v.c_str());
            have_kind = true;
        } else if (k == "axis") {
            double a[3];
            get_vec(c, kv.second, key, a, 3);
            s.axis = Vec3(a[0], a[1], a[2]);
            if (s.axis.norm() < 1e-9)
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected a non-zero axis, got [0, 0, 0]",
                       key.c_str());
            s.axis.normalize();
            have_axis = true;
            axis_line = line_of(kv.second);
        } else if (k == "reports") {
            std::string v = get_string(c, kv.second, key);
            if (v == "tool_on_sensor")
                s.sign = -1;
            else if (v == "sensor_on_tool")
                s.sign = 1;
            else
                c.fail(CD_EPARSE, line_of(kv.second),
                       "key '%s': expected tool_on_sensor or sensor_on_tool, got '%s'", key.c_str(), v.c_str());
        } else if (k == "rotation_rpy") {
            double a[3];
            get_vec(c, kv.second, key, a, 3);
            s.R = rpy_to_R(a[0], a[1], a[2]);
        } else {
            c.fail(CD_EPARSE, line_of(kv.first),
                   "key '%s': unknown key (expected name, joint or between, origin, offset, body, kind, axis, "
                   "reports, rotation_rpy)", key.c_str());
        }
    }
    if (!have_name)
        c.fail(CD_EPARSE, s.line, "key '%s.name': missing", base.c_str());
    if (have_joint == have_between)
        c.fail(CD_EPARSE, s.line, "key '%s': expected either joint: (a fixed URDF joint) or between: [parent link, "
               "child link], got %s", base.c_str(), have_joint ? "both" : "neither");
    if (!have_kind)
        c.fail(CD_EPARSE, s.line, "key '%s.kind': missing (expected ft6 or torque1)", base.c_str());
    if (s.kind == CD_SENSOR_TORQUE1 && !have_axis)
        c.fail(CD_EPARSE, s.line, "key '%s.axis': missing (a torque1 sensor needs its axis [x, y, z])",
               base.c_str());
    if (s.kind == CD_SENSOR_FT6 && have_axis)
        c.fail(CD_EPARSE, axis_line, "key '%s.axis': expected no axis for an ft6 sensor", base.c_str());
    if (s.have_body && s.body.name.empty())
        s.body.name = s.name + "_link";
    cfg.sensors.push_back(s);
}

void parse_model(Ctx &c, yaml_node_t *n, Cfg &cfg)
{
    bool have_urdf = false, have_joints = false;
    for (auto &kv : get_map(c, n, "model")) {
        std::string k = scalar(kv.first), key = "model." + k;
        if (k == "urdf") {
            cfg.urdf = get_path(c, kv.second, key);
            cfg.urdf_line = line_of(kv.second);
            have_urdf = true;
        } else if (k == "package_paths") {
            for (yaml_node_t *it : get_list(c, kv.second, key))
                cfg.package_paths.push_back(resolve(dir_of(c.file), get_path(c, it, key)));
        } else if (k == "joints") {
            for (yaml_node_t *it : get_list(c, kv.second, key)) {
                cfg.joints.push_back(get_string(c, it, key));
                cfg.joint_lines.push_back(line_of(it));
            }
            if (cfg.joints.empty())
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected at least one joint, got an empty list",
                       key.c_str());
            have_joints = true;
        } else if (k == "locked") {
            for (auto &lk : get_map(c, kv.second, key)) {
                std::string name = scalar(lk.first);
                cfg.locked.push_back({name, get_number(c, lk.second, key + "." + name)});
                cfg.locked_lines.push_back(line_of(lk.first));
            }
        } else if (k == "gravity") {
            double g[3];
            get_vec(c, kv.second, key, g, 3);
            // Earth is 9.81 m/s^2; beyond 100 it is a typo, not a planet.
            for (int i = 0; i < 3; i++)
                if (!(std::fabs(g[i]) <= 100))
                    c.fail(CD_EPARSE, line_of(kv.second), "key '%s[%d]': expected a number in -100..100 m/s^2, got %g",
                           key.c_str(), i, g[i]);
            cfg.gravity = Vec3(g[0], g[1], g[2]);
        } else if (k == "mount") {
            parse_attach(c, kv.second, key, cfg.mount, true);
            cfg.have_mount = true;
        } else if (k == "attach") {
            int i = 0;
            for (yaml_node_t *it : get_list(c, kv.second, key)) {
                AttachCfg a;
                parse_attach(c, it, key + "[" + std::to_string(i++) + "]", a, false);
                cfg.attach.push_back(a);
            }
        } else if (k == "sensors") {
            int i = 0;
            for (yaml_node_t *it : get_list(c, kv.second, key))
                parse_sensor(c, it, i++, cfg);
        } else {
            c.fail(CD_EPARSE, line_of(kv.first),
                   "key '%s': unknown key (expected urdf, package_paths, joints, locked, gravity, mount, attach, "
                   "sensors)", key.c_str());
        }
    }
    if (!have_urdf)
        c.fail(CD_EPARSE, line_of(n), "key 'model.urdf': missing");
    if (!have_joints)
        c.fail(CD_EPARSE, line_of(n), "key 'model.joints': missing");
}

void parse_observer(Ctx &c, yaml_node_t *n, Cfg &cfg)
{
    for (auto &kv : get_map(c, n, "observer")) {
        std::string k = scalar(kv.first), key = "observer." + k;
        if (k == "rate_hz") {
            cfg.rate_hz = get_positive(c, kv.second, key, "Hz", 100000);
        } else if (k == "mode") {
            std::string v = get_string(c, kv.second, key);
            if (v == "extended")
                cfg.mode = CD_MODE_EXTENDED;
            else if (v == "classical")
                cfg.mode = CD_MODE_CLASSICAL;
            else if (v == "baseline")
                cfg.mode = CD_MODE_BASELINE;
            else
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected extended, classical or baseline, got '%s'",
                       key.c_str(), v.c_str());
        } else if (k == "gain_joints") {
            cfg.gain_joints = get_positive(c, kv.second, key, "1/s");
            cfg.gain_lines.push_back({-1, line_of(kv.second), cfg.gain_joints});
        } else if (k == "gain_sensors") {
            cfg.gain_sensors = get_positive(c, kv.second, key, "1/s");
            cfg.gain_lines.push_back({-2, line_of(kv.second), cfg.gain_sensors});
        } else if (k == "gains") {
            for (auto &g : get_map(c, kv.second, key)) {
                GainCfg gc;
                gc.name = scalar(g.first);
                gc.line = line_of(g.first);
                std::string gk = key + "." + gc.name;
                if (g.second->type == YAML_SEQUENCE_NODE) {
                    for (yaml_node_t *it : get_list(c, g.second, gk))
                        gc.values.push_back(get_positive(c, it, gk, "1/s"));
                } else {
                    gc.values.push_back(get_positive(c, g.second, gk, "1/s"));
                }
                cfg.gains.push_back(gc);
            }
        } else if (k == "detect_gain") {
            cfg.detect_gain = get_positive(c, kv.second, key, "1/s");
            cfg.detect_gain_line = line_of(kv.second);
        } else if (k == "velocity_filter") {
            for (auto &f : get_map(c, kv.second, key)) {
                std::string fk = scalar(f.first), fkey = key + "." + fk;
                if (fk == "type") {
                    std::string v = get_string(c, f.second, fkey);
                    if (v == "none")
                        cfg.vf_type = 0;
                    else if (v == "lowpass1")
                        cfg.vf_type = 1;
                    else if (v == "butterworth2")
                        cfg.vf_type = 2;
                    else
                        c.fail(CD_EPARSE, line_of(f.second), "key '%s': expected none, lowpass1 or butterworth2, got '%s'",
                               fkey.c_str(), v.c_str());
                } else if (fk == "cutoff_hz") {
                    cfg.vf_cutoff = get_positive(c, f.second, fkey, "Hz");
                } else {
                    c.fail(CD_EPARSE, line_of(f.first), "key '%s': unknown key (expected type, cutoff_hz)", fkey.c_str());
                }
            }
            if (cfg.vf_type && !(cfg.vf_cutoff > 0))
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': a filter needs cutoff_hz", key.c_str());
        } else if (k == "discretization") {
            std::string v = get_string(c, kv.second, key);
            if (v == "zoh")
                cfg.discretization = CD_DISCRETE_ZOH;
            else if (v == "trapezoid")
                cfg.discretization = CD_DISCRETE_TRAPEZOID;
            else
                c.fail(CD_EPARSE, line_of(kv.second), "key '%s': expected zoh or trapezoid, got '%s'", key.c_str(),
                       v.c_str());
        } else {
            c.fail(CD_EPARSE, line_of(kv.first),
                   "key '%s': unknown key (expected rate_hz, mode, gain_joints, gain_sensors, gains, detect_gain, "
                   "velocity_filter, discretization)", key.c_str());
        }
    }
}
// ---- the YAML's additions to the URDF ---------------------------------------

robot::Link body_link(const BodyCfg &b, const std::string &file)
{
    robot::Link L;
    L.name = b.name;
    L.has_inertial = b.has_inertial;
    L.inertial = b.inertial;
    L.collisions = b.collisions;
    L.from_config = true;
    L.src = { file, b.line };
    return L;
}

int add_link(Ctx &c, robot::Robot &R, const robot::Link &L, const std::string &what)
{
    if (R.find_link(L.name) >= 0)
        c.fail(CD_EMODEL, L.src.line, "%s: link '%s' already exists (in %s): expected a new name", what.c_str(),
               L.name.c_str(), R.links[R.find_link(L.name)].src.file.c_str());
    R.links.push_back(L);
    R.link_index[L.name] = (int)R.links.size() - 1;
    return (int)R.links.size() - 1;
}

int add_fixed(Ctx &c, robot::Robot &R, const std::string &name, int parent, int child, const Pose &origin, int line,
              const std::string &what)
{
    if (R.find_joint(name) >= 0)
        c.fail(CD_EMODEL, line, "%s: joint '%s' already exists (in %s): expected a new name", what.c_str(),
               name.c_str(), R.joints[R.find_joint(name)].src.file.c_str());
    robot::Joint J;
    J.name = name;
    J.type = robot::JointType::Fixed;
    J.parent = parent;
    J.child = child;
    J.origin = origin;
    J.from_config = true;
    J.src = { c.file, line };
    R.joints.push_back(J);
    R.index();
    return (int)R.joints.size() - 1;
}

int need_link(Ctx &c, const robot::Robot &R, const std::string &name, int line, const std::string &key)
{
    int l = R.find_link(name);
    if (l < 0)
        c.fail(CD_EMODEL, line, "key '%s': unknown link '%s'", key.c_str(), name.c_str());
    return l;
}

// Mount, attached bodies, then sensors, in the order written; returns the
// fixed joint of every sensor.
std::vector<int> apply_config(Ctx &c, const Cfg &cfg, robot::Robot &R)
{
    if (cfg.have_mount) {
        int old_root = R.root;
        int ml = add_link(c, R, body_link(cfg.mount.body, c.file), "model.mount");
        add_fixed(c, R, cfg.mount.body.name + "_joint", ml, old_root, cfg.mount.origin, cfg.mount.line, "model.mount");
    }
    for (size_t i = 0; i < cfg.attach.size(); i++) {
        const AttachCfg &a = cfg.attach[i];
        std::string key = "model.attach[" + std::to_string(i) + "]";
        int p = need_link(c, R, a.parent, a.line, key + ".parent");
        int bl = add_link(c, R, body_link(a.body, c.file), key);
        add_fixed(c, R, a.body.name + "_joint", p, bl, a.origin, a.line, key);
    }
    std::vector<int> sj;
    for (size_t i = 0; i < cfg.sensors.size(); i++) {
        const SensorCfg &s = cfg.sensors[i];
        std::string key = "model.sensors[" + std::to_string(i) + "]";
        int j = -1;
        if (!s.joint.empty()) {
            j = R.find_joint(s.joint);
            if (j < 0)
                c.fail(CD_EMODEL, s.line, "key '%s.joint': unknown joint '%s'", key.c_str(), s.joint.c_str());
            if (R.joints[j].type != robot::JointType::Fixed)
                c.fail(CD_EMODEL, s.line, "key '%s.joint': sensor joint '%s' is %s: expected a fixed joint (or "
                       "between: [parent, child] to insert the sensor at a moving joint)", key.c_str(),
                       s.joint.c_str(), robot::joint_type_name(R.joints[j].type));
            if (!s.have_origin && !s.have_offset && !s.have_body) {
                sj.push_back(j);
                continue;
            }
        } else {
            int p = need_link(c, R, s.between[0], s.line, key + ".between[0]");
            int ch = need_link(c, R, s.between[1], s.line, key + ".between[1]");
            j = R.parent_joint[ch];
            if (j < 0 || R.joints[j].parent != p)
                c.fail(CD_EMODEL, s.line, "key '%s.between': no joint from link '%s' to link '%s' (%s)", key.c_str(),
                       s.between[0].c_str(), s.between[1].c_str(),
                       j < 0 ? ("'" + s.between[1] + "' is the root link; model.mount puts a body under it").c_str()
                             : ("the parent of '" + s.between[1] + "' is '" + R.links[R.joints[j].parent].name +
                                "'").c_str());
        }
        // A fixed joint whose frame is the sensor frame is the sensor joint.
        if (!s.have_origin && !s.have_offset && !s.have_body && R.joints[j].type == robot::JointType::Fixed) {
            sj.push_back(j);
            continue;
        }
        // Split joint j: parent -[sensor joint at `origin`]-> the sensor's
        // distal body -[j, moved by `offset` in the sensor frame]-> child.
        BodyCfg b = s.body;
        if (!s.have_body) {
            b.name = s.name + "_link";
            b.line = s.line;
        }
        int bl = add_link(c, R, body_link(b, c.file), key + ".body");
        robot::Joint &J = R.joints[j];
        Pose S = s.have_origin ? s.origin : J.origin;
        Pose rest = s.offset * S.inverse() * J.origin;
        int parent = J.parent;
        J.parent = bl;
        J.origin = rest;
        sj.push_back(add_fixed(c, R, s.name + "_joint", parent, bl, S, s.line, key));
    }
    R.index();
    return sj;
}

// ---- model construction -----------------------------------------------------


void build(Ctx &c, const Cfg &cfg, cd_model &m)
{
    const std::string yaml_file = c.file, yaml_dir = dir_of(c.file);
    std::string why;
    if (cfg.urdf.rfind("package://", 0) == 0) {
        m.urdf_path = mesh::resolve(cfg.urdf, yaml_dir, cfg.package_paths, &why);
        if (m.urdf_path.empty())
            c.fail(CD_ENOENT, cfg.urdf_line, "key 'model.urdf': '%s': %s", cfg.urdf.c_str(), why.c_str());
    } else {
        m.urdf_path = mesh::resolve(cfg.urdf, yaml_dir, {}, &why);
        if (m.urdf_path.empty())
            c.fail(CD_EPARSE, cfg.urdf_line, "key 'model.urdf': '%s': %s", cfg.urdf.c_str(), why.c_str());
    }
    {
        char why[512];
        FILE *f = cd_open_regular(m.urdf_path.c_str(), CD_CAP_URDF, "the URDF", why, sizeof why);
        if (!f)
            c.fail(errno == ENOENT ? CD_ENOENT : CD_EPARSE, cfg.urdf_line, "key 'model.urdf': %s", why);
        fclose(f);
    }
    robot::Robot &R = m.robot;
    urdf::read(m.urdf_path, &R, c.diag);
    std::vector<int> sensor_joint = apply_config(c, cfg, R);

    // Config names against the description, reported at the YAML line.
    enum Role { NONE, ACTUATED, LOCKED, SENSOR };
    std::vector<Role> role(R.joints.size(), NONE);
    std::vector<int> joint_of(R.joints.size(), -1), sensor_of(R.joints.size(), -1);
    std::vector<double> locked_value(R.joints.size(), 0.0);
    if (cfg.sensors.size() > CD_MAX_SENSORS)
        c.fail(CD_ERANGE, cfg.sensors[CD_MAX_SENSORS].line,
               "key 'model.sensors': expected at most %d sensors, got %zu", CD_MAX_SENSORS, cfg.sensors.size());
    for (size_t i = 0; i < cfg.joints.size(); i++) {
        const std::string &nm = cfg.joints[i];
        int j = R.find_joint(nm);
        if (j < 0)
            c.fail(CD_EMODEL, cfg.joint_lines[i], "key 'model.joints': unknown joint '%s' (not in %s)", nm.c_str(),
                   m.urdf_path.c_str());
        if (!robot::movable(R.joints[j].type))
            c.fail(CD_EMODEL, cfg.joint_lines[i],
                   "key 'model.joints': joint '%s' is %s: expected revolute, continuous or prismatic", nm.c_str(),
                   robot::joint_type_name(R.joints[j].type));
        if (role[j] != NONE)
            c.fail(CD_EPARSE, cfg.joint_lines[i], "key 'model.joints': joint '%s' listed twice", nm.c_str());
        role[j] = ACTUATED;
        joint_of[j] = (int)i;
    }
    for (size_t i = 0; i < cfg.locked.size(); i++) {
        const std::string &nm = cfg.locked[i].first;
        int j = R.find_joint(nm);
        if (j < 0)
            c.fail(CD_EMODEL, cfg.locked_lines[i], "key 'model.locked.%s': unknown joint '%s'", nm.c_str(),
                   nm.c_str());
        if (!robot::movable(R.joints[j].type))
            c.fail(CD_EMODEL, cfg.locked_lines[i],
                   "key 'model.locked.%s': joint '%s' is %s: expected a movable joint to lock", nm.c_str(),
                   nm.c_str(), robot::joint_type_name(R.joints[j].type));
        if (role[j] != NONE)
            c.fail(CD_EPARSE, cfg.locked_lines[i], "key 'model.locked.%s': joint '%s' is also actuated",
                   nm.c_str(), nm.c_str());
        role[j] = LOCKED;
        locked_value[j] = cfg.locked[i].second;
    }
    std::set<std::string> sensor_names;
    for (size_t i = 0; i < cfg.sensors.size(); i++) {
        const SensorCfg &s = cfg.sensors[i];
        int j = sensor_joint[i];
        if (role[j] != NONE)
            c.fail(CD_EPARSE, s.line, "key 'model.sensors[%zu]': joint '%s' is used twice", i,
                   R.joints[j].name.c_str());
        if (!sensor_names.insert(s.name).second)
            c.fail(CD_EPARSE, s.line, "key 'model.sensors[%zu].name': duplicate sensor name '%s'", i,
                   s.name.c_str());
        // Gains and devices name coordinates by joint or sensor name: one
        // name must not mean both.
        for (const std::string &jn : cfg.joints)
            if (jn == s.name)
                c.fail(CD_EPARSE, s.line, "key 'model.sensors[%zu].name': '%s' is also an actuated joint's name: "
                       "expected a name of its own", i, s.name.c_str());
        role[j] = SENSOR;
        sensor_of[j] = (int)i;
    }

    // Joints the configuration does not account for, reported where declared.
    for (size_t j = 0; j < R.joints.size(); j++) {
        const robot::Joint &J = R.joints[j];
        if (!robot::movable(J.type) && J.type != robot::JointType::Fixed)
            c.diag.fail(CD_EMODEL, J.src.file, J.src.line, "joint '%s': type %s is not supported (expected "
                        "revolute, continuous, prismatic or fixed)", J.name.c_str(), robot::joint_type_name(J.type));
        if (robot::movable(J.type) && role[j] == NONE)
            c.diag.fail(CD_EMODEL, J.src.file, J.src.line,
                        "joint '%s' is %s but neither in model.joints nor in model.locked of %s", J.name.c_str(),
                        robot::joint_type_name(J.type), yaml_file.c_str());
    }
    // Mimic joints: contactd takes every joint as measured or locked, so a
    // coupling is only checked, never enforced.
    for (size_t j = 0; j < R.joints.size(); j++) {
        const robot::Joint &J = R.joints[j];
        if (J.mimic.empty())
            continue;
        int l = R.find_joint(J.mimic);
        if (l < 0) {
            c.diag.warn(J.src.file, J.mimic_line, "joint '%s' mimics unknown joint '%s': ignored", J.name.c_str(),
                        J.mimic.c_str());
            continue;
        }
        if (role[j] == LOCKED && role[l] == LOCKED) {
            double want = J.mimic_multiplier * locked_value[l] + J.mimic_offset;
            if (std::fabs(locked_value[j] - want) > 1e-9)
                c.diag.warn(J.src.file, J.mimic_line, "joint '%s' mimics '%s' (%g x + %g) but is locked at %g, not %g",
                            J.name.c_str(), J.mimic.c_str(), J.mimic_multiplier, J.mimic_offset, locked_value[j], want);
        } else if (role[j] != role[l]) {
            c.diag.warn(J.src.file, J.mimic_line, "joint '%s' mimics '%s', but one is actuated and the other locked: "
                        "the coupling is not enforced", J.name.c_str(), J.mimic.c_str());
        } else {
            c.diag.note(J.src.file, J.mimic_line, "joint '%s' mimics '%s': both are measured, the coupling is not "
                        "enforced", J.name.c_str(), J.mimic.c_str());
        }
    }
    if (R.links.size() > CD_MAX_LINKS)
        c.diag.fail(CD_ERANGE, m.urdf_path, 1, "%zu links: expected at most %d", R.links.size(), CD_MAX_LINKS);

    // Collision meshes: resolved against the file that names them, read once
    // per (file, scale).
    std::map<std::pair<std::string, std::vector<double>>, int> mesh_index;
    for (robot::Link &L : R.links)
        for (robot::Collision &col : L.collisions) {
            if (col.kind != CD_SHAPE_MESH)
                continue;
            std::string w;
            col.path = mesh::resolve(col.uri, dir_of(col.src.file), cfg.package_paths, &w);
            if (col.path.empty())
                c.diag.fail(CD_ENOENT, col.src.file, col.src.line, "link '%s': collision mesh '%s': %s",
                            L.name.c_str(), col.uri.c_str(), w.c_str());
            auto key = std::make_pair(col.path, std::vector<double>{ col.scale.x(), col.scale.y(), col.scale.z() });
            auto it = mesh_index.find(key);
            if (it != mesh_index.end()) {
                col.mesh = it->second;
                continue;
            }
            mesh::TriMesh tm;
            if (!mesh::read(col.path, col.scale, &tm, &w))
                c.diag.fail(errno == ENOENT ? CD_ENOENT : CD_EMODEL, col.src.file, col.src.line,
                            "link '%s': collision mesh '%s': %s", L.name.c_str(), col.path.c_str(), w.c_str());
            col.mesh = (int)m.meshes.size();
            mesh_index[key] = col.mesh;
            m.meshes.push_back(std::move(tm));
        }

    // Visual meshes: resolved for the viewers only (contactd-view, the
    // exports); one that is not found is a note, and the viewers draw the
    // link's collision shapes instead.
    {
        int missing = 0;
        std::string first, first_why;
        robot::Source at;
        for (robot::Link &L : R.links)
            for (robot::Visual &v : L.visuals) {
                if (v.kind != "mesh")
                    continue;
                std::string w;
                v.path = mesh::resolve(v.uri, dir_of(v.src.file), cfg.package_paths, &w);
                FILE *f = v.path.empty() ? nullptr : fopen(v.path.c_str(), "rb");
                if (f) {
                    fclose(f);
                    continue;
                }
                if (!v.path.empty())
                    w = "cannot open '" + v.path + "': " + strerror(errno);
                v.path.clear();
                if (missing++ == 0) {
                    first = v.uri;
                    first_why = w;
                    at = v.src;
                }
            }
        if (missing)
            c.diag.note(at.file, at.line, "%d visual mesh%s not found ('%s': %s): viewers draw the collision shapes",
                        missing, missing > 1 ? "es" : "", first.c_str(), first_why.c_str());
    }

    // Tree: depth-first from the root, so that every parent precedes its children.
    std::vector<std::vector<int>> child_joints(R.links.size());
    for (size_t j = 0; j < R.joints.size(); j++)
        child_joints[R.joints[j].parent].push_back((int)j);
    m.n = (int)cfg.joints.size();
    m.joint_names = cfg.joints;
    m.joint_node.assign(m.n, -1);
    for (auto &lk : cfg.locked) {
        m.locked_names.push_back(lk.first);
        m.locked_values.push_back(lk.second);
    }
    m.nodes.clear();
    m.nodes.push_back(Node());
    m.sensors.resize(cfg.sensors.size());
    int coord = m.n;
    for (size_t i = 0; i < cfg.sensors.size(); i++) {
        const SensorCfg &s = cfg.sensors[i];
        Sensor &S = m.sensors[i];
        S.name = s.name;
        S.joint = R.joints[sensor_joint[i]].name;
        S.kind = s.kind;
        S.axis = s.axis;
        S.sign = s.sign;
        S.R_dev = s.R;
        S.coord = coord;
        coord += (int)s.kind;
    }
    m.nbar = coord;
    struct Item { int link; int parent_link; };
    std::vector<Item> stack{{R.root, -1}};
    while (!stack.empty()) {
        Item it = stack.back();
        stack.pop_back();
        const robot::Link &RL = R.links[it.link];
        Link L;
        L.name = RL.name;
        L.desc = it.link;
        L.parent = it.parent_link;
        L.mass = RL.has_inertial ? RL.inertial.mass : 0;
        if (it.parent_link >= 0) {
            const Link &P = m.links[it.parent_link];
            const robot::Joint &J = R.joints[R.parent_joint[it.link]];
            int j = R.parent_joint[it.link];
            Role r = role[j];
            if (r == ACTUATED || r == SENSOR) {
                Node nd;
                nd.parent = P.node;
                nd.X_tree = P.in_node * J.origin;
                nd.urdf_joint = J.name;
                if (r == ACTUATED) {
                    nd.kind = J.type == robot::JointType::Prismatic ? NodeKind::Prismatic : NodeKind::Revolute;
                    nd.axis = J.axis;
                    nd.axis_z = (J.axis - Vec3::UnitZ()).norm() < 1e-15;
                    nd.joint = joint_of[j];
                    nd.coord = nd.joint;
                    m.joint_node[nd.joint] = (int)m.nodes.size();
                } else {
                    int si = sensor_of[j];
                    Sensor &S = m.sensors[si];
                    nd.kind = S.kind == CD_SENSOR_FT6 ? NodeKind::Sensor6 : NodeKind::Sensor1;
                    if (S.kind == CD_SENSOR_TORQUE1)
                        nd.axis = S.axis;
                    nd.sensor = si;
                    nd.coord = S.coord;
                    S.node = (int)m.nodes.size();
                    S.link = (int)m.links.size();
                }
                L.node = (int)m.nodes.size();
                L.in_node = Pose();
                m.nodes.push_back(nd);
            } else {
                Pose motion;
                if (r == LOCKED) {
                    double v = locked_value[j];
                    if (J.type == robot::JointType::Prismatic)
                        motion.p = J.axis * v;
                    else
                        motion.R = axis_rot(J.axis, v);
                }
                L.node = P.node;
                L.in_node = P.in_node * J.origin * motion;
            }
        }
        if (RL.has_inertial && (RL.inertial.mass > 0 || !RL.inertial.I.isZero(0))) {
            Inertia I = Inertia::from_com(RL.inertial.mass, RL.inertial.com, RL.inertial.I);
            m.nodes[L.node].inertia += I.to_parent(L.in_node);
        }
        int li = (int)m.links.size();
        m.links.push_back(L);
        // Children in reverse so they pop in declaration order.
        const std::vector<int> &cj = child_joints[it.link];
        for (auto k = cj.rbegin(); k != cj.rend(); ++k)
            stack.push_back({R.joints[*k].child, li});
    }
    for (int j = 0; j < m.n; j++)
        if (m.joint_node[j] < 0)
            c.fail(CD_EMODEL, cfg.joint_lines[j], "joint '%s' is not connected to the root link '%s'",
                   cfg.joints[j].c_str(), R.links[R.root].name.c_str());

    // Inertias that no body can have: an error where they take part in the
    // dynamics, a warning on links fixed to the world (they take none).
    for (const Link &L : m.links) {
        const robot::Link &RL = R.links[L.desc];
        if (RL.inertia_physical)
            continue;
        if (L.node == 0)
            c.diag.warn(RL.inertia_src.file, RL.inertia_src.line, "link '%s': inertia %s; not used (the link is "
                        "fixed to the world)", RL.name.c_str(), RL.inertia_why.c_str());
        else
            c.diag.fail(CD_EMODEL, RL.inertia_src.file, RL.inertia_src.line, "link '%s': inertia %s",
                        RL.name.c_str(), RL.inertia_why.c_str());
    }

    // A real joint whose whole distal subtree has no mass and no inertia
    // has a zero column in M: its residual is just its torque, and the
    // baseline mode cannot invert M.
    {
        std::vector<Inertia> sub(m.nodes.size());
        for (size_t k = m.nodes.size(); k-- > 1;) {
            sub[k] += m.nodes[k].inertia;
            if (m.nodes[k].parent > 0)
                sub[m.nodes[k].parent] += sub[k];
        }
        for (size_t k = 1; k < m.nodes.size(); k++)
            if (m.nodes[k].joint >= 0 && sub[k].m == 0 && sub[k].IO.isZero(0)) {
                const robot::Joint &J = R.joints[R.find_joint(m.nodes[k].urdf_joint)];
                c.diag.warn(J.src.file, J.src.line, "joint '%s' moves no mass (every link distal to it is "
                            "massless): its column of M is zero%s", J.name.c_str(),
                            cfg.mode == CD_MODE_BASELINE ? " and the baseline mode cannot invert M" : "");
            }
    }

    cd::prepare_nodes(m);

    // Sensor tree, segments, masses.
    auto sensor_above = [&](int node) {
        for (int k = node; k > 0; k = m.nodes[k].parent)
            if (m.nodes[k].sensor >= 0)
                return m.nodes[k].sensor;
        return -1;
    };
    for (Sensor &S : m.sensors)
        S.parent = sensor_above(m.nodes[S.node].parent);
    m.segment_mass.assign(m.sensors.size(), 0.0);
    m.total_mass = 0;
    for (Link &L : m.links) {
        L.segment = sensor_above(L.node);
        if (L.node != 0)
            m.total_mass += L.mass;
        if (L.segment >= 0)
            m.segment_mass[L.segment] += L.mass;
    }

    // Collision shapes, in link order.
    for (size_t li = 0; li < m.links.size(); li++) {
        const robot::Link &RL = R.links[m.links[li].desc];
        for (const robot::Collision &col : RL.collisions) {
            cd_shape s;
            memset(&s, 0, sizeof s);
            s.link = (int)li;
            for (int a = 0; a < 3; a++) {
                for (int b = 0; b < 3; b++)
                    s.R[3 * a + b] = col.origin.R(a, b);
                s.p[a] = col.origin.p[a];
            }
            s.kind = col.kind;
            switch (col.kind) {
            case CD_SHAPE_SPHERE:
                s.radius = col.radius;
                break;
            case CD_SHAPE_CYLINDER:
            case CD_SHAPE_CAPSULE:
                s.radius = col.radius;
                s.length = col.length;
                break;
            case CD_SHAPE_BOX:
                for (int a = 0; a < 3; a++)
                    s.half[a] = col.size[a] / 2;
                break;
            case CD_SHAPE_MESH: {
                const mesh::TriMesh &tm = m.meshes[col.mesh];
                s.vertices = tm.vertices.data();
                s.nvertices = (int)(tm.vertices.size() / 3);
                s.triangles = tm.triangles.data();
                s.ntriangles = (int)(tm.triangles.size() / 3);
                break;
            }
            }
            m.shapes.push_back(s);
            m.shape_source.push_back(col.kind == CD_SHAPE_MESH ? col.path : "");
            m.shape_decl.push_back(col.src.file + ":" + std::to_string(col.src.line));
        }
    }

    // Gains.
    c.file = yaml_file;
    m.gain.assign(m.nbar, 0.0);
    m.gain_detect.assign(m.nbar, 0.0);
    for (int i = 0; i < m.n; i++)
        m.gain[i] = cfg.gain_joints;
    for (int i = m.n; i < m.nbar; i++)
        m.gain[i] = cfg.gain_sensors;
    for (const GainCfg &g : cfg.gains) {
        std::string key = "observer.gains." + g.name;
        int jl = -1;
        for (int j = 0; j < m.n; j++)
            if (m.joint_names[j] == g.name)
                jl = j;
        if (jl >= 0) {
            if (g.values.size() != 1)
                c.fail(CD_EPARSE, g.line, "key '%s': expected one gain for a joint, got %zu", key.c_str(),
                       g.values.size());
            m.gain[jl] = g.values[0];
            continue;
        }
        int si = -1;
        for (size_t i = 0; i < m.sensors.size(); i++)
            if (m.sensors[i].name == g.name)
                si = (int)i;
        if (si < 0)
            c.fail(CD_EPARSE, g.line, "key '%s': unknown coordinate '%s' (expected an actuated joint or a sensor "
                   "name)", key.c_str(), g.name.c_str());
        const Sensor &S = m.sensors[si];
        if (g.values.size() != 1 && g.values.size() != (size_t)S.kind)
            c.fail(CD_EPARSE, g.line, "key '%s': expected 1 or %d gains, got %zu", key.c_str(), (int)S.kind,
                   g.values.size());
        for (int k = 0; k < (int)S.kind; k++)
            m.gain[S.coord + k] = g.values.size() == 1 ? g.values[0] : g.values[k];
    }
    // K dt above 1: a residual filter faster than the samples it filters.
    for (const auto &g : cfg.gain_lines)
        if (g.value > cfg.rate_hz)
            c.fail(CD_EPARSE, g.line, "key 'observer.%s': expected a gain up to observer.rate_hz (%g 1/s), got %g",
                   g.which == -1 ? "gain_joints" : "gain_sensors", cfg.rate_hz, g.value);
    for (const GainCfg &g : cfg.gains)
        for (double v : g.values)
            if (v > cfg.rate_hz)
                c.fail(CD_EPARSE, g.line, "key 'observer.gains.%s': expected gains up to observer.rate_hz (%g 1/s), got %g",
                       g.name.c_str(), cfg.rate_hz, v);
    if (cfg.detect_gain > cfg.rate_hz)
        c.fail(CD_EPARSE, cfg.detect_gain_line, "key 'observer.detect_gain': expected a gain up to observer.rate_hz "
               "(%g 1/s), got %g", cfg.rate_hz, cfg.detect_gain);
    // Detection residuals: one gain for every coordinate, or (absent) the
    // identification gains, so that detection and identification coincide.
    for (int i = 0; i < m.nbar; i++)
        m.gain_detect[i] = cfg.detect_gain > 0 ? cfg.detect_gain : m.gain[i];
    m.discretization = cfg.discretization;
    if (cfg.vf_type) {
        m.vf_identity = false;
        if (!(cfg.vf_cutoff < 0.5 * cfg.rate_hz))
            c.fail(CD_EPARSE, 0, "key 'observer.velocity_filter.cutoff_hz': expected below half of rate_hz (%g Hz), "
                   "got %g Hz", 0.5 * cfg.rate_hz, cfg.vf_cutoff);
        // Bilinear transform, the cutoff prewarped (the joint modules' filter).
        const double K = std::tan(M_PI * cfg.vf_cutoff / cfg.rate_hz);
        if (cfg.vf_type == 1) {
            m.vf_b[0] = m.vf_b[1] = K / (1 + K);
            m.vf_b[2] = 0;
            m.vf_a[0] = (K - 1) / (K + 1);
            m.vf_a[1] = 0;
        } else {
            const double nrm = 1 / (1 + M_SQRT2 * K + K * K);
            m.vf_b[0] = K * K * nrm;
            m.vf_b[1] = 2 * m.vf_b[0];
            m.vf_b[2] = m.vf_b[0];
            m.vf_a[0] = 2 * (K * K - 1) * nrm;
            m.vf_a[1] = (1 - M_SQRT2 * K + K * K) * nrm;
        }
    }
    m.gravity = cfg.gravity;
    m.rate_hz = cfg.rate_hz;
    m.mode = cfg.mode;
}

// ---- payloads -----------------------------------------------------------------

// The last link of the tool segment: the segment whose sensor is moved by
// the most actuated joints (the end of the longest chain; the later one on
// a tie), and in it the deepest link reached from the sensor's link through
// fixed joints only (a locked finger's link moves with its joint's setting:
// not a place to hold a part); the later one on a tie.
int default_payload_link(const cd_model &m)
{
    int best_s = -1, best_depth = -1;
    for (size_t s = 0; s < m.sensors.size(); s++) {
        int d = 0;
        for (int k = m.sensors[s].node; k > 0; k = m.nodes[k].parent)
            d += m.nodes[k].joint >= 0;
        if (d >= best_depth) {
            best_depth = d;
            best_s = (int)s;
        }
    }
    if (best_s < 0)
        return -1;
    const robot::Robot &R = m.robot;
    int best = m.sensors[best_s].link, best_fixed = 0;
    for (size_t l = 0; l < m.links.size(); l++) {
        if (m.links[l].segment != best_s)
            continue;
        int fixed = 0;
        bool rigid = false;
        for (int k = (int)l; k >= 0; k = m.links[k].parent) {
            if (k == m.sensors[best_s].link) {
                rigid = true;
                break;
            }
            const robot::Joint &J = R.joints[R.parent_joint[m.links[k].desc]];
            if (J.type != robot::JointType::Fixed)
                break;
            fixed++;
        }
        if (rigid && fixed >= best_fixed) {
            best_fixed = fixed;
            best = (int)l;
        }
    }
    return best;
}

int payload_link_of(Ctx &c, const cd_model &m, yaml_node_t *v, const std::string &key)
{
    std::string name = get_string(c, v, key);
    for (size_t l = 0; l < m.links.size(); l++)
        if (m.links[l].name == name)
            return (int)l;
    c.fail(CD_EMODEL, line_of(v), "key '%s': unknown link '%s'", key.c_str(), name.c_str());
}

// payloads: {link, max_mass, max_com_radius, active, presets: [{name, mass,
// com, inertia, link}]}; every preset checked as cd_payload_check checks a
// commanded one.
void parse_payloads(Ctx &c, yaml_node_t *n, cd_model &m)
{
    m.payload_link = default_payload_link(m);
    if (!n)
        return;
    std::string active;
    int active_line = 0;
    yaml_node_t *presets = nullptr;
    for (auto &kv : get_map(c, n, "payloads")) {
        std::string k = scalar(kv.first), key = "payloads." + k;
        if (k == "link") {
            m.payload_link = payload_link_of(c, m, kv.second, key);
        } else if (k == "max_mass") {
            m.payload_max_mass = get_positive(c, kv.second, key, "kg", 1000);
        } else if (k == "max_com_radius") {
            m.payload_max_com_radius = get_positive(c, kv.second, key, "m", 10);
        } else if (k == "active") {
            active = get_string(c, kv.second, key);
            active_line = line_of(kv.second);
        } else if (k == "presets") {
            presets = kv.second;
        } else {
            c.fail(CD_EPARSE, line_of(kv.first),
                   "key '%s': unknown key (expected link, max_mass, max_com_radius, active, presets)", key.c_str());
        }
    }
    std::vector<int> lines;
    if (presets) {
        int i = 0;
        for (yaml_node_t *it : get_list(c, presets, "payloads.presets")) {
            std::string base = "payloads.presets[" + std::to_string(i++) + "]";
            cd_payload p;
            memset(&p, 0, sizeof p);
            p.link = m.payload_link;
            bool have_name = false, have_mass = false;
            int link_line = line_of(it);
            for (auto &kv : get_map(c, it, base)) {
                std::string k = scalar(kv.first), key = base + "." + k;
                if (k == "name") {
                    std::string nm = get_string(c, kv.second, key);
                    if (nm == "none")
                        c.fail(CD_EPARSE, line_of(kv.second), "key '%s': 'none' means no payload: expected another "
                               "name", key.c_str());
                    snprintf(p.name, sizeof p.name, "%s", nm.c_str());
                    have_name = true;
                } else if (k == "mass") {
                    p.mass = get_number(c, kv.second, key);
                    have_mass = true;
                } else if (k == "com") {
                    get_vec(c, kv.second, key, p.com, 3);
                } else if (k == "inertia") {
                    get_vec(c, kv.second, key + " [ixx, ixy, ixz, iyy, iyz, izz]", p.inertia, 6);
                } else if (k == "link") {
                    p.link = payload_link_of(c, m, kv.second, key);
                    link_line = line_of(kv.second);
                } else {
                    c.fail(CD_EPARSE, line_of(kv.first),
                           "key '%s': unknown key (expected name, mass, com, inertia, link)", key.c_str());
                }
            }
            if (!have_name)
                c.fail(CD_EPARSE, line_of(it), "key '%s.name': missing", base.c_str());
            if (!have_mass)
                c.fail(CD_EPARSE, line_of(it), "key '%s.mass': missing (kg)", base.c_str());
            if (p.link < 0)
                c.fail(CD_EMODEL, link_line, "key '%s.link': missing, and the model has no tool segment to put "
                       "the payload on (payloads.link names the link)", base.c_str());
            if (cd_model_payload_find(&m, p.name) >= 0)
                c.fail(CD_EPARSE, line_of(it), "key '%s.name': duplicate preset name '%s'", base.c_str(), p.name);
            char why[256];
            if (cd_payload_check(&m, &p, why, sizeof why))
                c.fail(CD_EPARSE, line_of(it), "key '%s': %s", base.c_str(), why);
            m.payloads.push_back(p);
        }
    }
    if (!active.empty() && active != "none") {
        m.payload_startup = cd_model_payload_find(&m, active.c_str());
        if (m.payload_startup < 0)
            c.fail(CD_EPARSE, active_line, "key 'payloads.active': unknown preset '%s' (expected none or a name of "
                   "payloads.presets)", active.c_str());
    }
}

} // namespace

// Nesting deeper than this is refused before libyaml builds the document: it
// takes time quadratic in the depth (70 s for 100 000 levels), and no
// configuration needs more than a handful of levels (the daemon's reader,
// daemon/yconf.c, has the same cap).
static const int YAML_MAX_DEPTH = 64;

// Line of the first collection nested deeper than YAML_MAX_DEPTH, or 0 (a
// syntax error is left for the document load to report).
static int yaml_too_deep(FILE *f)
{
    yaml_parser_t p;
    yaml_event_t e;
    int depth = 0, line = 0;
    if (!yaml_parser_initialize(&p))
        return 0;
    yaml_parser_set_input_file(&p, f);
    while (yaml_parser_parse(&p, &e)) {
        yaml_event_type_t t = e.type;
        int l = (int)e.start_mark.line + 1;
        yaml_event_delete(&e);
        if (t == YAML_STREAM_END_EVENT)
            break;
        if (t == YAML_MAPPING_START_EVENT || t == YAML_SEQUENCE_START_EVENT) {
            if (++depth > YAML_MAX_DEPTH) {
                line = l;
                break;
            }
        } else if (t == YAML_MAPPING_END_EVENT || t == YAML_SEQUENCE_END_EVENT) {
            depth--;
        }
    }
    yaml_parser_delete(&p);
    return line;
}

extern "C" int cd_model_load(const char *yaml_path, cd_model **out, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = 0;
    if (!out) {
        if (err && errlen)
            snprintf(err, errlen, "cd_model_load: out is NULL");
        return CD_EINVAL;
    }
    *out = nullptr;
    if (!yaml_path) {
        if (err && errlen)
            snprintf(err, errlen, "cd_model_load: yaml_path is NULL");
        return CD_EINVAL;
    }
    Ctx c(err, errlen, yaml_path);
    char why[512];
    FILE *f = cd_open_regular(yaml_path, CD_CAP_CONFIG, "the configuration", why, sizeof why);
    if (!f) {
        int e = errno;
        if (err && errlen)
            snprintf(err, errlen, "%s:0: %s", yaml_path,
                     strncmp(why, yaml_path, strlen(yaml_path)) ? why : why + strlen(yaml_path) + 2);
        return e == ENOENT ? CD_ENOENT : CD_EPARSE;
    }
    int deep_line = yaml_too_deep(f);
    if (deep_line) {
        fclose(f);
        if (err && errlen)
            snprintf(err, errlen, "%s:%d: expected at most %d levels of nesting, got more", yaml_path, deep_line,
                     YAML_MAX_DEPTH);
        return CD_EPARSE;
    }
    rewind(f);
    yaml_parser_t parser;
    yaml_document_t doc;
    bool have_doc = false;
    int rc = 0;
    std::unique_ptr<cd_model> m;
    if (!yaml_parser_initialize(&parser)) {
        fclose(f);
        return CD_ENOMEM;
    }
    yaml_parser_set_input_file(&parser, f);
    try {
        if (!yaml_parser_load(&parser, &doc))
        {
            if (parser.context)
                c.fail(CD_EPARSE, (int)parser.problem_mark.line + 1,
                       "YAML syntax error: %s (%s started at line %d)", parser.problem ? parser.problem : "unknown",
                       parser.context, (int)parser.context_mark.line + 1);
            c.fail(CD_EPARSE, (int)parser.problem_mark.line + 1, "YAML syntax error: %s",
                   parser.problem ? parser.problem : "unknown");
        }
        have_doc = true;
        c.doc = &doc;
        yaml_node_t *root = yaml_document_get_root_node(&doc);
        if (!root)
            c.fail(CD_EPARSE, 1, "empty document: expected a mapping with a 'model:' section");
        Cfg cfg;
        bool have_model = false;
        // The daemon's sections (daemon/config.c reads them): known here so
        // that a misspelled section is refused by every reader, not skipped.
        static const char *const daemon_sections[] = { "dbc", "buses", "devices", "rt", "lcm", "health",
                                                       "commands", "ft_bias" };
        for (auto &kv : get_map(c, root, "(top level)")) {
            std::string k = scalar(kv.first);
            if (k == "model") {
                parse_model(c, kv.second, cfg);
                have_model = true;
            } else if (k == "observer") {
                parse_observer(c, kv.second, cfg);
            } else if (k == "contact") {
                cfg.contact = kv.second;
            } else if (k == "payloads") {
                cfg.payloads = kv.second;
            } else {
                bool known = false;
                for (const char *s : daemon_sections)
                    known |= k == s;
                if (!known)
                    c.fail(CD_EPARSE, line_of(kv.first), "key '%s': unknown section (expected model, observer, "
                           "contact, payloads, dbc, buses, devices, rt, lcm, health, commands, ft_bias)", k.c_str());
            }
        }
        if (!have_model)
            c.fail(CD_EPARSE, line_of(root), "key 'model': missing");
        m.reset(new cd_model());
        m->yaml_path = yaml_path;
        build(c, cfg, *m);
        c.file = yaml_path;
        parse_payloads(c, cfg.payloads, *m);
#ifdef CD_HAVE_CONTACT_CONFIG
        // The contact section's parser (core/contact_config.h) sees the built
        // model so that it can check segment names; node may be NULL.
        c.file = yaml_path;
        {
            int crc = cd_contact_config_parse(m.get(), yaml_path, &doc, cfg.contact, &m->contact, err, errlen);
            if (crc < 0)
                throw LoadError{crc};
            // Localization data (prepared shapes, segments, joints); what can
            // fail here is a collision shape, so the URDF is named.
            char lerr[512];
            if (cd::loc::build_from_model(*m, &m->contact_model, lerr, sizeof lerr) != 0) {
                c.file = m->urdf_path;
                c.fail(CD_EMODEL, 0, "%s", lerr);
            }
        }
#endif
        m->warnings = c.diag.warnings;
        m->notes = c.diag.notes;
    } catch (const LoadError &e) {
        rc = e.code;
    } catch (const std::bad_alloc &) {
        rc = CD_ENOMEM;
        if (err && errlen)
            snprintf(err, errlen, "%s:0: out of memory", yaml_path);
    } catch (const std::exception &e) {
        rc = CD_EMODEL;
        if (err && errlen)
            snprintf(err, errlen, "%s:0: %s", c.file.c_str(), e.what());
    }
    if (have_doc)
        yaml_document_delete(&doc);
    yaml_parser_delete(&parser);
    fclose(f);
    if (rc == 0)
        *out = m.release();
    return rc;
}

extern "C" void cd_model_free(cd_model *m) { delete m; }
