// contactd-model: inspect the robot model of a contactd configuration.
//
//   contactd-model info --config FILE [--json] [--strict]
//   contactd-model dynamics --config FILE --q q1,...,qn --qd qd1,...,qdn [--strict]
//   contactd-model localize --config FILE --q q1,...,qn --segment NAME --wrench fx,fy,fz,mx,my,mz [--strict]
//
// `info` prints joints, locked joints, sensors, segments, per link its
// mass, centre of mass, inertia, collision shapes (kind, pose, source file,
// triangles) and visuals, the description's joint tree (every joint with its
// origin and axis, parents first: what a viewer needs to place the links at
// q), and the load's warnings and notes (JSON); the tools in tools/ read the
// model from it instead of reading the YAML and URDF again; the warnings and
// notes also go to stderr for every command, and --strict refuses a
// configuration with warnings (exit 1);
// `dynamics` prints M, g, n = g − Cᵀq̇, p = M q̇ and, per sensor, the virtual
// joint's p and n̄ in sensor coordinates [force; moment] (JSON); `localize`
// intersects the wrench's line of action (base frame, moment about the base
// origin) with the segment's collision shapes at q and prints the contact or
// the reason there is none (JSON, see core/contact.h).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/contactd_core.h"
#include "core/model.hpp"

static void usage(FILE *f)
{
    fprintf(f, "usage: contactd-model info --config FILE [--json] [--strict]\n"
               "       contactd-model dynamics --config FILE --q q1,...,qn --qd qd1,...,qdn [--strict]\n"
               "       contactd-model localize --config FILE --q q1,...,qn --segment NAME --wrench fx,fy,fz,mx,my,mz "
               "[--strict]\n"
               "  info      the model as loaded: joints, sensors, segments, links (mass, inertia, shapes), warnings\n"
               "  dynamics  M, g, n = g - C^T qd, p = M qd and each sensor's p and n (JSON)\n"
               "  localize  the contact point of one wrench (base frame, moment about the base origin) on a segment\n"
               "            (--batch: one 'SEGMENT q1,...,qn fx,fy,fz,mx,my,mz' per line of stdin, one JSON line each)\n"
               "  --strict  refuse a configuration whose load gave warnings (exit 1)\n");
}

static int parse_list(const char *opt, const char *s, int n, std::vector<double> &out,
                      const char *what = "one per joint")
{
    out.clear();
    const char *p = s;
    while (*p) {
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        if (end == p || errno || !std::isfinite(v) || (*end && *end != ',')) {
            fprintf(stderr, "contactd-model: %s: item %zu: expected a number, got '%.*s'\n", opt, out.size() + 1,
                    (int)strcspn(p, ","), p);
            return -1;
        }
        out.push_back(v);
        p = *end ? end + 1 : end;
        if (*end == ',' && !*p) {
            fprintf(stderr, "contactd-model: %s: trailing comma\n", opt);
            return -1;
        }
    }
    if ((int)out.size() != n) {
        fprintf(stderr, "contactd-model: %s: expected %d comma-separated values (%s), got %zu\n", opt, n, what,
                out.size());
        return -1;
    }
    return 0;
}

static void jnum(double v) { printf("%.17g", v); }

static void jarr(const double *v, int n)
{
    printf("[");
    for (int i = 0; i < n; i++) {
        if (i)
            printf(",");
        jnum(v[i]);
    }
    printf("]");
}

static void jstr(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            printf("\\%c", *s);
        else if ((unsigned char)*s < 0x20)
            printf("\\u%04x", *s);
        else
            putchar(*s);
    }
    putchar('"');
}

// A pose as the viewers take it: origin and row-major rotation.
static void jpose(const cd::Pose &X)
{
    printf("\"xyz\":");
    jarr(X.p.data(), 3);
    double R[9];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            R[3 * a + b] = X.R(a, b);
    printf(",\"R\":");
    jarr(R, 9);
}

static void jvisual(const cd::robot::Visual &v)
{
    printf("{\"kind\":");
    jstr(v.kind.c_str());
    printf(",");
    jpose(v.origin);
    if (v.kind == "box") {
        printf(",\"size\":");
        jarr(v.size.data(), 3);
    } else if (v.kind == "mesh") {
        printf(",\"uri\":");
        jstr(v.uri.c_str());
        printf(",\"file\":");
        if (v.path.empty())
            printf("null");
        else
            jstr(v.path.c_str());
        printf(",\"scale\":");
        jarr(v.scale.data(), 3);
    } else {
        printf(",\"radius\":");
        jnum(v.radius);
        if (v.kind != "sphere") {
            printf(",\"length\":");
            jnum(v.length);
        }
    }
    if (v.has_rgba) {
        printf(",\"rgba\":");
        jarr(v.rgba, 4);
    }
    printf("}");
}

// The description's joints (every URDF joint and those the configuration
// inserted), parents before children: what a viewer needs to place every
// link at q.
static void jtree(const cd_model *m)
{
    const cd::robot::Robot &R = m->robot;
    std::vector<int> order;
    std::vector<char> placed(R.links.size(), 0);
    placed[R.root] = 1;
    for (bool grew = true; grew;) {
        grew = false;
        for (size_t j = 0; j < R.joints.size(); j++) {
            const cd::robot::Joint &J = R.joints[j];
            if (placed[J.parent] && !placed[J.child]) {
                placed[J.child] = 1;
                order.push_back((int)j);
                grew = true;
            }
        }
    }
    printf("[");
    for (size_t k = 0; k < order.size(); k++) {
        const cd::robot::Joint &J = R.joints[order[k]];
        printf("%s\n  {\"name\":", k ? "," : "");
        jstr(J.name.c_str());
        printf(",\"type\":");
        jstr(cd::robot::joint_type_name(J.type));
        printf(",\"parent\":");
        jstr(R.links[J.parent].name.c_str());
        printf(",\"child\":");
        jstr(R.links[J.child].name.c_str());
        printf(",");
        jpose(J.origin);
        printf(",\"axis\":");
        jarr(J.axis.data(), 3);
        printf(",\"from\":\"%s\"}", J.from_config ? "config" : "urdf");
    }
    printf("]");
}

static const char *kind_name(int k) { return k == CD_SENSOR_FT6 ? "ft6" : "torque1"; }

static int info(const cd_model *m)
{
    int n = cd_model_joint_count(m), ns = cd_model_sensor_count(m), nl = cd_model_link_count(m);
    printf("{\"joints\":[");
    for (int j = 0; j < n; j++)
        printf("%s", j ? "," : ""), jstr(cd_model_joint_name(m, j));
    printf("],\n \"locked\":[");
    for (int i = 0; i < cd_model_locked_count(m); i++) {
        printf("%s{\"name\":", i ? "," : "");
        jstr(cd_model_locked_name(m, i));
        printf(",\"value\":");
        jnum(cd_model_locked_value(m, i));
        printf("}");
    }
    printf("],\n \"coordinates\":%d,\n \"sensors\":[", cd_model_coord_count(m));
    for (int s = 0; s < ns; s++) {
        printf("%s\n  {\"name\":", s ? "," : "");
        jstr(cd_model_sensor_name(m, s));
        printf(",\"joint\":");
        jstr(cd_model_sensor_joint(m, s));
        printf(",\"kind\":\"%s\",\"dof\":%d,\"coord\":%d,\"parent\":", kind_name(cd_model_sensor_kind(m, s)),
               cd_model_sensor_dof(m, s), cd_model_sensor_coord(m, s));
        int p = cd_model_sensor_parent(m, s);
        if (p >= 0)
            jstr(cd_model_sensor_name(m, p));
        else
            printf("null");
        printf(",\"link\":");
        jstr(cd_model_link_name(m, cd_model_sensor_link(m, s)));
        if (cd_model_sensor_kind(m, s) == CD_SENSOR_TORQUE1) {
            double a[3];
            cd_model_sensor_axis(m, s, a);
            printf(",\"axis\":");
            jarr(a, 3);
        }
        printf("}");
    }
    printf("],\n \"segments\":[");
    for (int g = 0; g < cd_model_segment_count(m); g++) {
        printf("%s\n  {\"name\":", g ? "," : "");
        jstr(cd_model_segment_name(m, g));
        printf(",\"mass\":");
        jnum(cd_model_segment_mass(m, g));
        printf(",\"links\":[");
        int k = 0;
        for (int l = 0; l < nl; l++)
            if (cd_model_link_segment(m, l) == g)
                printf("%s", k++ ? "," : ""), jstr(cd_model_link_name(m, l));
        printf("]}");
    }
    printf("],\n \"links\":[");
    int nshape;
    const cd_shape *shapes = cd_model_shapes(m, &nshape);
    static const char *const kinds[] = { "sphere", "cylinder", "box", "capsule", "mesh" };
    for (int l = 0; l < nl; l++) {
        printf("%s\n  {\"name\":", l ? "," : "");
        jstr(cd_model_link_name(m, l));
        printf(",\"parent\":");
        if (cd_model_link_parent(m, l) >= 0)
            jstr(cd_model_link_name(m, cd_model_link_parent(m, l)));
        else
            printf("null");
        printf(",\"from\":\"%s\",\"mass\":", cd_model_link_from_config(m, l) ? "config" : "urdf");
        double com[3], I[9];
        jnum(cd_model_link_inertial(m, l, com, I));
        printf(",\"com\":");
        jarr(com, 3);
        printf(",\"inertia\":");
        double i6[6] = { I[0], I[1], I[2], I[4], I[5], I[8] };
        jarr(i6, 6);
        printf(",\"segment\":");
        int g = cd_model_link_segment(m, l);
        if (g >= 0)
            jstr(cd_model_segment_name(m, g));
        else
            printf("null");
        printf(",\"shapes\":[");
        int k = 0;
        const cd::robot::Link &RL = m->robot.links[m->links[l].desc];
        for (int i = 0; i < nshape; i++) {
            const cd_shape &sh = shapes[i];
            if (sh.link != l)
                continue;
            const cd::robot::Collision &col = RL.collisions[k];
            printf("%s{\"kind\":\"%s\",", k++ ? "," : "", kinds[sh.kind]);
            jpose(col.origin);
            if (sh.kind == CD_SHAPE_MESH) {
                printf(",\"uri\":");
                jstr(col.uri.c_str());
                printf(",\"scale\":");
                jarr(col.scale.data(), 3);
            }
            if (sh.kind == CD_SHAPE_MESH) {
                printf(",\"file\":");
                jstr(cd_model_shape_file(m, i));
                printf(",\"triangles\":%d,\"vertices\":%d", sh.ntriangles, sh.nvertices);
            } else if (sh.kind == CD_SHAPE_BOX) {
                double sz[3] = { 2 * sh.half[0], 2 * sh.half[1], 2 * sh.half[2] };
                printf(",\"size\":");
                jarr(sz, 3);
            } else {
                printf(",\"radius\":");
                jnum(sh.radius);
                if (sh.kind != CD_SHAPE_SPHERE) {
                    printf(",\"length\":");
                    jnum(sh.length);
                }
            }
            printf(",\"declared\":");
            jstr(cd_model_shape_declared(m, i));
            printf("}");
        }
        printf("],\"visuals\":[");
        for (size_t v = 0; v < RL.visuals.size(); v++) {
            printf("%s", v ? "," : "");
            jvisual(RL.visuals[v]);
        }
        printf("]}");
    }
    printf("],\n \"robot\":");
    jstr(m->robot.name.c_str());
    printf(",\n \"urdf\":");
    jstr(m->urdf_path.c_str());
    printf(",\n \"root\":");
    jstr(m->robot.links[m->robot.root].name.c_str());
    double g[3];
    cd_model_gravity_vector(m, g);
    printf(",\n \"gravity\":");
    jarr(g, 3);
    printf(",\n \"tree\":");
    jtree(m);
    printf(",\n \"total_mass\":");
    jnum(cd_model_total_mass(m));
    printf(",\n \"collision_shapes\":%d,\n \"warnings\":[", nshape);
    for (int i = 0; i < cd_model_warning_count(m); i++)
        printf("%s", i ? "," : ""), jstr(cd_model_warning(m, i));
    printf("],\n \"notes\":[");
    for (int i = 0; i < cd_model_note_count(m); i++)
        printf("%s", i ? "," : ""), jstr(cd_model_note(m, i));
    printf("],\n \"observer\":{\"rate_hz\":");
    jnum(cd_model_rate_hz(m));
    static const char *modes[] = {"extended", "classical", "baseline"};
    printf(",\"mode\":\"%s\",\"gains\":", modes[cd_model_mode(m)]);
    std::vector<double> k(cd_model_coord_count(m));
    for (size_t i = 0; i < k.size(); i++)
        k[i] = cd_model_gain(m, (int)i);
    jarr(k.data(), (int)k.size());
    printf("}}\n");
    return 0;
}

static int dynamics(const cd_model *m, const std::vector<double> &q, const std::vector<double> &qd)
{
    int n = cd_model_joint_count(m), nb = cd_model_coord_count(m);
    cd_ws *ws = cd_ws_new(m);
    if (!ws) {
        fprintf(stderr, "contactd-model: out of memory\n");
        return 1;
    }
    std::vector<double> M(n * n), g(n), ctq(n), pb(nb), nbv(nb);
    int rc = cd_mass_matrix(m, ws, q.data(), M.data());
    if (!rc)
        rc = cd_gravity(m, ws, q.data(), g.data());
    if (!rc)
        rc = cd_coriolis_transpose_qd(m, ws, q.data(), qd.data(), ctq.data());
    if (!rc)
        rc = cd_momentum(m, ws, q.data(), qd.data(), pb.data());
    if (!rc)
        rc = cd_nbar(m, ws, q.data(), qd.data(), nbv.data());
    cd_ws_free(ws);
    if (rc) {
        fprintf(stderr, "contactd-model: %s\n", cd_strerror(rc));
        return 1;
    }
    // n and p from the dense route (M, g, Cᵀq̇): the O(n̄) values of the
    // sensor blocks come from the same model and agree for the joints.
    std::vector<double> nj(n), pj(n);
    for (int i = 0; i < n; i++) {
        nj[i] = g[i] - ctq[i];
        double s = 0;
        for (int j = 0; j < n; j++)
            s += M[i * n + j] * qd[j];
        pj[i] = s;
    }
    printf("{\"joints\":[");
    for (int j = 0; j < n; j++)
        printf("%s", j ? "," : ""), jstr(cd_model_joint_name(m, j));
    printf("],\n \"M\":[");
    for (int i = 0; i < n; i++) {
        printf("%s", i ? ",\n  " : "");
        jarr(&M[i * n], n);
    }
    printf("],\n \"g\":");
    jarr(g.data(), n);
    printf(",\n \"n\":");
    jarr(nj.data(), n);
    printf(",\n \"p\":");
    jarr(pj.data(), n);
    printf(",\n \"sensors\":[");
    for (int s = 0; s < cd_model_sensor_count(m); s++) {
        int c = cd_model_sensor_coord(m, s), d = cd_model_sensor_dof(m, s);
        printf("%s\n  {\"name\":", s ? "," : "");
        jstr(cd_model_sensor_name(m, s));
        printf(",\"p\":");
        jarr(&pb[c], d);
        printf(",\"n\":");
        jarr(&nbv[c], d);
        printf("}");
    }
    printf("]}\n");
    return 0;
}

// localize: the contact of one wrench on one segment (core/contact.h).
static int localize(cd_model *m, const std::vector<double> &q, const char *segment, const std::vector<double> &w)
{
    int seg = -1;
    for (int s = 0; s < cd_model_segment_count(m); s++)
        if (strcmp(cd_model_segment_name(m, s), segment) == 0)
            seg = s;
    if (seg < 0) {
        fprintf(stderr, "contactd-model localize: --segment: expected one of");
        for (int s = 0; s < cd_model_segment_count(m); s++)
            fprintf(stderr, "%s %s", s ? "," : "", cd_model_segment_name(m, s));
        fprintf(stderr, ", got '%s'\n", segment);
        return 2;
    }
    cd_ws *ws = cd_ws_new(m);
    if (!ws) {
        fprintf(stderr, "contactd-model: out of memory\n");
        return 1;
    }
    cd_contact c;
    int rc = cd_localize(m, ws, q.data(), seg, w.data(), &c);
    cd_ws_free(ws);
    if (rc) {
        fprintf(stderr, "contactd-model localize: %s\n", cd_strerror(rc));
        return 1;
    }
    static const struct {
        unsigned bit;
        const char *name, *reason;
    } F[] = {{CD_CONTACT_LOCALIZED, "LOCALIZED", nullptr},
             {CD_CONTACT_GRAZING, "GRAZING", nullptr},
             {CD_CONTACT_NO_FORCE, "NO_FORCE", "force below min_force: no line of action (a pure moment?)"},
             {CD_CONTACT_NOT_PURE_FORCE, "NOT_PURE_FORCE",
              "moment along the force beyond moment_tol: not a single pure force"},
             {CD_CONTACT_LINE_MISSES, "LINE_MISSES", "the line of action misses the segment's collision geometry"},
             {CD_CONTACT_NO_GEOMETRY, "NO_GEOMETRY", "the segment has no collision shapes"}};
    printf("{\"segment\":");
    jstr(segment);
    const char *reason = nullptr;
    for (auto &f : F)
        if ((c.flags & f.bit) && f.reason && !reason)
            reason = f.reason;
    if (c.flags & CD_CONTACT_LOCALIZED) {
        printf(",\"link\":");
        jstr(cd_model_link_name(m, c.link));
        printf(",\"point\":");
        jarr(c.point, 3);
        printf(",\"point_link\":");
        jarr(c.point_link, 3);
        printf(",\"alpha\":");
        jnum(c.alpha);
        printf(",\"chord\":");
        jnum(c.chord);
        printf(",\"spread\":");
        if (std::isfinite(c.spread))
            jnum(c.spread);
        else
            printf("null");
        printf(",\"exit_link\":");
        jstr(cd_model_link_name(m, c.exit_link));
        printf(",\"exit_point\":");
        jarr(c.exit_point, 3);
    } else {
        printf(",\"link\":null,\"point\":null,\"reason\":");
        jstr(reason ? reason : "no point");
    }
    printf(",\"force\":");
    jarr(c.force, 3);
    printf(",\"moment_along_force\":");
    jnum(c.moment_along_force);
    printf(",\"moment_unexplained\":");
    jarr(c.moment_unexplained, 3);
    printf(",\"flags\":[");
    bool first = true;
    for (auto &f : F)
        if (c.flags & f.bit) {
            printf("%s\"%s\"", first ? "" : ",", f.name);
            first = false;
        }
    printf("]}\n");
    return 0;
}

// localize from the command line's (or a batch line's) text.
static int localize_args(cd_model *m, const char *qs, const char *segment, const char *ws)
{
    std::vector<double> q, w;
    if (parse_list("--q", qs, cd_model_joint_count(m), q) ||
        parse_list("--wrench", ws, 6, w, "fx,fy,fz,mx,my,mz: N, N·m about the base origin, base frame"))
        return 2;
    return localize(m, q, segment, w);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    std::string cmd = argv[1];
    if (cmd == "-h" || cmd == "--help") {
        usage(stdout);
        return 0;
    }
    if (cmd != "info" && cmd != "dynamics" && cmd != "localize") {
        fprintf(stderr, "contactd-model: unknown command '%s' (expected info, dynamics or localize)\n", argv[1]);
        usage(stderr);
        return 2;
    }
    const char *config = nullptr, *qs = nullptr, *qds = nullptr, *segs = nullptr, *ws = nullptr;
    bool strict = false, batch = false;
    for (int i = 2; i < argc; i++)
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
            usage(stdout);
            return 0;
        }
    for (int i = 2; i < argc; i++) {
        std::string a = argv[i];
        if (a == "--strict") {
            strict = true;
            continue;
        }
        if (a == "--json" && cmd == "info")    // info is JSON; the flag says so at the call site
            continue;
        if (a == "--batch" && cmd == "localize") {
            batch = true;
            continue;
        }
        const char **dst = a == "--config" ? &config : a == "--q" ? &qs : a == "--qd" ? &qds
                         : a == "--segment" ? &segs : a == "--wrench" ? &ws : nullptr;
        if (!dst || (cmd == "info" && dst != &config) || (cmd == "dynamics" && (dst == &segs || dst == &ws)) ||
            (cmd == "localize" && dst == &qds)) {
            fprintf(stderr, "contactd-model %s: unknown option '%s'\n", cmd.c_str(), argv[i]);
            usage(stderr);
            return 2;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "contactd-model: option %s needs a value\n", argv[i]);
            return 2;
        }
        *dst = argv[++i];
    }
    if (!config) {
        fprintf(stderr, "contactd-model %s: --config FILE is required\n", cmd.c_str());
        return 2;
    }
    if (cmd == "dynamics" && (!qs || !qds)) {
        fprintf(stderr, "contactd-model dynamics: --q and --qd are required\n");
        return 2;
    }
    if (cmd == "localize" && !batch && (!qs || !segs || !ws)) {
        fprintf(stderr, "contactd-model localize: --q, --segment and --wrench are required\n");
        return 2;
    }
    cd_model *m;
    char err[2048];
    int rc = cd_model_load(config, &m, err, sizeof err);
    if (rc) {
        fprintf(stderr, "contactd-model: %s\n", err);
        return 1;
    }
    for (int i = 0; i < cd_model_warning_count(m); i++)
        fprintf(stderr, "contactd-model: %s\n", cd_model_warning(m, i));
    if (strict && cd_model_warning_count(m) > 0) {
        fprintf(stderr, "contactd-model: %s: %d warning%s and --strict: refused\n", config, cd_model_warning_count(m),
                cd_model_warning_count(m) > 1 ? "s" : "");
        cd_model_free(m);
        return 1;
    }
    int status;
    if (cmd == "info") {
        status = info(m);
    } else if (cmd == "localize" && batch) {
        status = 0;
        char line[8192];
        int k = 0;
        while (status == 0 && fgets(line, sizeof line, stdin)) {
            k++;
            char seg[256], qa[4096], wa[1024];
            if (sscanf(line, "%255s %4095s %1023s", seg, qa, wa) != 3) {
                fprintf(stderr, "contactd-model localize: stdin line %d: expected SEGMENT Q WRENCH\n", k);
                status = 2;
                break;
            }
            status = localize_args(m, qa, seg, wa);
            fflush(stdout);
        }
    } else if (cmd == "localize") {
        status = localize_args(m, qs, segs, ws);
    } else {
        std::vector<double> q, qd;
        int n = cd_model_joint_count(m);
        if (parse_list("--q", qs, n, q) || parse_list("--qd", qds, n, qd))
            status = 2;
        else
            status = dynamics(m, q, qd);
    }
    cd_model_free(m);
    return status;
}
