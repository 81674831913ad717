// core/mesh.cpp - see mesh.hpp.
#include "core/mesh.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <dirent.h>
#include <sys/stat.h>
#include <tinyxml2.h>

#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/regular_file.h"

namespace cd {
namespace mesh {

namespace {

bool is_dir(const std::string &p)
{
    struct stat st;
    return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

std::string base_name(const std::string &p)
{
    std::string s = p;
    while (s.size() > 1 && s.back() == '/')
        s.pop_back();
    size_t k = s.rfind('/');
    return k == std::string::npos ? s : s.substr(k + 1);
}

// The <name> of DIR/package.xml, "" if none.
std::string package_name(const std::string &dir)
{
    tinyxml2::XMLDocument doc;
    if (doc.LoadFile((dir + "/package.xml").c_str()) != tinyxml2::XML_SUCCESS)
        return "";
    const tinyxml2::XMLElement *r = doc.RootElement();
    const tinyxml2::XMLElement *n = r ? r->FirstChildElement("name") : nullptr;
    return n && n->GetText() ? std::string(n->GetText()) : "";
}

bool names(const std::string &dir, const std::string &pkg)
{
    if (!is_dir(dir))
        return false;
    std::string n = package_name(dir);
    return n == pkg || (n.empty() && base_name(dir) == pkg);
}

// A directory under `dir` (depth <= levels) whose package.xml names pkg.
std::string crawl(const std::string &dir, const std::string &pkg, int levels)
{
    if (levels < 0)
        return "";
    DIR *d = opendir(dir.c_str());
    if (!d)
        return "";
    std::vector<std::string> subs;
    while (struct dirent *e = readdir(d)) {
        if (e->d_name[0] == '.')
            continue;
        std::string p = dir + "/" + e->d_name;
        if (is_dir(p))
            subs.push_back(p);
    }
    closedir(d);
    for (const std::string &p : subs)
        if (package_name(p) == pkg)
            return p;
    for (const std::string &p : subs) {
        std::string r = crawl(p, pkg, levels - 1);
        if (!r.empty())
            return r;
    }
    return "";
}

std::vector<std::string> split_env(const char *name)
{
    std::vector<std::string> v;
    const char *e = getenv(name);
    if (!e)
        return v;
    std::string s = e;
    size_t a = 0;
    while (a <= s.size()) {
        size_t b = s.find(':', a);
        if (b == std::string::npos)
            b = s.size();
        if (b > a)
            v.push_back(s.substr(a, b - a));
        a = b + 1;
    }
    return v;
}

std::string find_package(const std::string &pkg, const std::vector<std::string> &dirs, std::string *searched)
{
    auto in_dir = [&](const std::string &d) -> std::string {
        if (names(d, pkg))
            return d;
        if (names(d + "/" + pkg, pkg))
            return d + "/" + pkg;
        if (is_dir(d + "/share/" + pkg))
            return d + "/share/" + pkg;
        return crawl(d, pkg, 4);
    };
    std::string s;
    for (const std::string &d : dirs) {
        std::string r = in_dir(d);
        if (!r.empty())
            return r;
    }
    s += dirs.empty() ? "model.package_paths (none)" : "model.package_paths";
    std::vector<std::string> ros = split_env("ROS_PACKAGE_PATH");
    for (const std::string &d : ros) {
        std::string r = in_dir(d);
        if (!r.empty())
            return r;
    }
    s += ros.empty() ? ", ROS_PACKAGE_PATH (unset)" : ", ROS_PACKAGE_PATH";
    std::vector<std::string> ament = split_env("AMENT_PREFIX_PATH");
    for (const std::string &d : ament)
        if (is_dir(d + "/share/" + pkg))
            return d + "/share/" + pkg;
    s += ament.empty() ? ", AMENT_PREFIX_PATH (unset)" : ", AMENT_PREFIX_PATH";
    *searched = s;
    return "";
}

} // namespace

std::string resolve(const std::string &uri, const std::string &base_dir,
                    const std::vector<std::string> &package_dirs, std::string *why)
{
    std::string p = uri;
    if (p.rfind("package://", 0) == 0) {
        std::string rest = p.substr(10);
        // package:///pkg/... (an empty authority) appears in published
        // descriptions; ROS and Pinocchio read it as package://pkg/...
        while (!rest.empty() && rest[0] == '/')
            rest = rest.substr(1);
        size_t s = rest.find('/');
        std::string pkg = rest.substr(0, s), tail = s == std::string::npos ? "" : rest.substr(s);
        if (pkg.empty()) {
            *why = "package:// without a package name";
            return "";
        }
        std::string searched;
        std::string dir = find_package(pkg, package_dirs, &searched);
        if (dir.empty()) {
            *why = "package '" + pkg + "' not found (searched " + searched + ")";
            return "";
        }
        return dir + tail;
    }
    if (p.rfind("file://", 0) == 0)
        p = p.substr(7);
    else if (p.find("://") != std::string::npos) {
        *why = "scheme '" + p.substr(0, p.find("://")) + "://' not supported (expected package://, file:// or a path)";
        return "";
    }
    if (p.empty()) {
        *why = "empty file name";
        return "";
    }
    return p[0] == '/' ? p : base_dir + "/" + p;
}

namespace {

/* The deepest element nesting of an XML text, without parsing it (a parser
 * that recurses is what must not see a deep file). Comments, CDATA,
 * declarations and processing instructions are skipped. */
int xml_depth(const char *p, size_t n)
{
    int depth = 0, deepest = 0;
    const char *end = p + n;
    auto skip_to = [&](const char *q, const char *tok) {
        const void *f = memmem(q, (size_t)(end - q), tok, strlen(tok));
        return f ? (const char *)f + strlen(tok) : end;
    };
    while (p < end) {
        const char *lt = (const char *)memchr(p, '<', (size_t)(end - p));
        if (!lt || lt + 1 >= end)
            break;
        if (!strncmp(lt, "<!--", 4) && lt + 4 <= end)
            p = skip_to(lt + 4, "-->");
        else if (!strncmp(lt, "<![CDATA[", 9) && lt + 9 <= end)
            p = skip_to(lt + 9, "]]>");
        else if (lt[1] == '?' || lt[1] == '!')
            p = skip_to(lt + 2, ">");
        else if (lt[1] == '/') {
            depth--;
            p = skip_to(lt + 2, ">");
        } else {
            const char *gt = skip_to(lt + 1, ">");
            if (!(gt - lt >= 2 && gt[-2] == '/'))
                deepest = ++depth > deepest ? depth : deepest;
            p = gt;
        }
    }
    return deepest;
}

bool ends_with(const std::string &s, const char *suffix)
{
    size_t n = strlen(suffix);
    if (s.size() < n)
        return false;
    for (size_t i = 0; i < n; i++)
        if (tolower((unsigned char)s[s.size() - n + i]) != suffix[i])
            return false;
    return true;
}

} // namespace

bool read(const std::string &path, const Vec3 &scale, TriMesh *out, std::string *why)
{
    char e[512];
    FILE *f = cd_open_regular(path.c_str(), CD_CAP_MESH, "the mesh", e, sizeof e);
    if (!f) {
        const char *m = strncmp(e, path.c_str(), path.size()) ? e : e + path.size() + 2;
        *why = m;
        return false;
    }
    std::vector<char> buf;
    char chunk[65536];
    size_t n;
    while ((n = fread(chunk, 1, sizeof chunk, f)) > 0)
        buf.insert(buf.end(), chunk, chunk + n);
    fclose(f);
    if (buf.empty()) {
        *why = "an empty file";
        return false;
    }
    // Bounds the format lets us check before assimp parses anything.
    bool text_xml = ends_with(path, ".dae") || ends_with(path, ".xml") ||
                    (buf.size() > 5 && !memcmp(buf.data(), "<?xml", 5));
    if (text_xml) {
        int d = xml_depth(buf.data(), buf.size());
        if (d > MAX_DEPTH) {
            *why = "XML nested " + std::to_string(d) + " elements deep, more than " + std::to_string(MAX_DEPTH);
            return false;
        }
    }
    if (ends_with(path, ".stl") && buf.size() >= 84 && memcmp(buf.data(), "solid", 5)) {
        uint32_t nt = (uint32_t)(unsigned char)buf[80] | (uint32_t)(unsigned char)buf[81] << 8 |
                      (uint32_t)(unsigned char)buf[82] << 16 | (uint32_t)(unsigned char)buf[83] << 24;
        if (nt > MAX_TRIANGLES) {
            *why = "a binary STL of " + std::to_string(nt) + " triangles, more than " + std::to_string(MAX_TRIANGLES);
            return false;
        }
    }
    Assimp::Importer imp;
    // ROS tools read COLLADA vertices in the file's own axes.
    imp.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
    imp.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    size_t dot = path.find_last_of('.');
    std::string hint = dot == std::string::npos ? "" : path.substr(dot + 1);
    const aiScene *sc = imp.ReadFileFromMemory(buf.data(), buf.size(), aiProcess_Triangulate |
                                               aiProcess_JoinIdenticalVertices | aiProcess_SortByPType,
                                               hint.c_str());
    if (!sc || !sc->mRootNode) {
        *why = std::string("not a mesh assimp can read: ") + imp.GetErrorString();
        return false;
    }
    long faces = 0;
    for (unsigned k = 0; k < sc->mNumMeshes; k++)
        faces += sc->mMeshes[k]->mNumFaces;
    if (faces > MAX_TRIANGLES) {
        *why = std::to_string(faces) + " triangles, more than " + std::to_string(MAX_TRIANGLES);
        return false;
    }
    TriMesh m;
    m.path = path;
    // Depth first without recursion, the depth bounded (a scene can be deep
    // in formats the check above cannot see into).
    struct Item {
        const aiNode *n;
        aiMatrix4x4 T;
        int depth;
    };
    std::vector<Item> stack{ { sc->mRootNode, aiMatrix4x4() * sc->mRootNode->mTransformation, 1 } };
    long emitted = 0;
    while (!stack.empty()) {
        Item it = stack.back();
        stack.pop_back();
        if (it.depth > MAX_DEPTH) {
            *why = "scene nodes nested more than " + std::to_string(MAX_DEPTH) + " levels deep";
            return false;
        }
        const aiNode *nd = it.n;
        const aiMatrix4x4 &T = it.T;
        for (unsigned k = 0; k < nd->mNumMeshes; k++) {
            const aiMesh *am = sc->mMeshes[nd->mMeshes[k]];
            // A mesh referenced by many nodes is instanced: bound what is emitted too.
            if ((emitted += am->mNumFaces) > MAX_TRIANGLES) {
                *why = "more than " + std::to_string(MAX_TRIANGLES) + " triangles once instanced";
                return false;
            }
            int base = (int)(m.vertices.size() / 3);
            for (unsigned v = 0; v < am->mNumVertices; v++) {
                aiVector3D p = T * am->mVertices[v];
                m.vertices.push_back((double)p.x * scale.x());
                m.vertices.push_back((double)p.y * scale.y());
                m.vertices.push_back((double)p.z * scale.z());
            }
            for (unsigned fi = 0; fi < am->mNumFaces; fi++) {
                const aiFace &fc = am->mFaces[fi];
                if (fc.mNumIndices != 3)
                    continue;
                int a = base + (int)fc.mIndices[0], b = base + (int)fc.mIndices[1], c = base + (int)fc.mIndices[2];
                Vec3 A(&m.vertices[3 * a]), B(&m.vertices[3 * b]), C(&m.vertices[3 * c]);
                if ((B - A).cross(C - A).squaredNorm() == 0)
                    continue;
                m.triangles.push_back(a);
                m.triangles.push_back(b);
                m.triangles.push_back(c);
            }
        }
        // Children pushed in reverse: visited in file order, as the recursion did.
        for (unsigned c = nd->mNumChildren; c-- > 0;)
            stack.push_back({ nd->mChildren[c], T * nd->mChildren[c]->mTransformation, it.depth + 1 });
    }
    if (m.triangles.empty()) {
        *why = "no triangle in the file";
        return false;
    }
    for (double v : m.vertices)
        if (!std::isfinite(v)) {
            *why = "a vertex is not finite";
            return false;
        }
    *out = std::move(m);
    return true;
}

} // namespace mesh
} // namespace cd
