// tests/unit/core/test_files.cpp - the files a model names, as an attacker or
// an accident would give them: a FIFO (that nothing writes: an unguarded
// open blocks forever) and /dev/zero (an unguarded read never ends) as the
// configuration, the URDF and a mesh; files above their cap; a COLLADA
// mesh nested 50 000 nodes deep (assimp's recursion overflowed the stack);
// a binary STL of a million triangles (accepted, 1.5 GB). Each is refused
// at once with the file and the reason; the negative controls (the same
// meshes within their bounds) load. Every case runs in a child with an
// alarm, so a hang is a failure, not a stuck suite.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>

#include <check.h>

#include "core/contactd_core.h"
#include "core/mesh.hpp"
#include "tests/unit/core/file_util.h"

using namespace filetest;

namespace {

// Loads the model of yaml in a child that may take `seconds`; returns the
// code (or -1000 on a hang) and the message.
int load_in_child(const std::string &yaml, std::string *msg, int seconds = 20)
{
    int fds[2];
    ck_assert_int_eq(pipe(fds), 0);
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        alarm((unsigned)seconds);
        cd_model *m = nullptr;
        char err[1024] = "";
        int rc = cd_model_load(yaml.c_str(), &m, err, sizeof err);
        // The code goes through the pipe: an exit status keeps 8 bits only.
        char out[sizeof rc + sizeof err];
        memcpy(out, &rc, sizeof rc);
        memcpy(out + sizeof rc, err, strlen(err) + 1);
        if (write(fds[1], out, sizeof rc + strlen(err) + 1) < 0)
            _exit(99);
        _exit(0);
    }
    close(fds[1]);
    char buf[4 + 1024] = "";
    ssize_t n = 0, k;
    while (n < (ssize_t)sizeof buf - 1 && (k = read(fds[0], buf + n, sizeof buf - 1 - n)) > 0)
        n += k;
    close(fds[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    if (WIFSIGNALED(st))
        return WTERMSIG(st) == SIGALRM ? -1000 : -2000 - WTERMSIG(st);
    int rc = -3000;
    if (n >= (ssize_t)sizeof rc)
        memcpy(&rc, buf, sizeof rc);
    *msg = n > (ssize_t)sizeof rc ? std::string(buf + sizeof rc) : std::string();
    return rc;
}

bool mesh_in_child(const std::string &path, std::string *why, int seconds = 60)
{
    int fds[2];
    ck_assert_int_eq(pipe(fds), 0);
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        alarm((unsigned)seconds);
        cd::mesh::TriMesh m;
        std::string w;
        bool ok = cd::mesh::read(path, cd::Vec3(1, 1, 1), &m, &w);
        if (ok)
            w = "ok " + std::to_string(m.triangles.size() / 3);
        if (write(fds[1], w.c_str(), w.size() + 1) < 0)
            _exit(99);
        _exit(ok ? 0 : 1);
    }
    close(fds[1]);
    char buf[1024] = "";
    ssize_t n = read(fds[0], buf, sizeof buf - 1);
    close(fds[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    *why = n > 0 ? std::string(buf) : std::string("(no answer)");
    if (WIFSIGNALED(st))
        *why = WTERMSIG(st) == SIGALRM ? "hung" : "killed by signal " + std::to_string(WTERMSIG(st));
    return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

std::string fifo(const std::string &dir, const char *name)
{
    std::string p = dir + "/" + name;
    ck_assert_int_eq(mkfifo(p.c_str(), 0600), 0);
    return p;
}

void sparse(const std::string &path, off_t size)
{
    int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ck_assert_int_ge(fd, 0);
    ck_assert_int_eq(ftruncate(fd, size), 0);
    close(fd);
}

// COLLADA with one triangle under `depth` nested nodes.
std::string collada(int depth)
{
    std::string s = "<?xml version=\"1.0\"?>\n<COLLADA xmlns=\"http://www.collada.org/2005/11/COLLADASchema\" "
                    "version=\"1.4.1\"><asset><unit meter=\"1\"/><up_axis>Z_UP</up_axis></asset>"
                    "<library_geometries><geometry id=\"g\"><mesh><source id=\"p\"><float_array id=\"pa\" "
                    "count=\"9\">0 0 0 1 0 0 0 1 0</float_array><technique_common><accessor source=\"#pa\" "
                    "count=\"3\" stride=\"3\"><param name=\"X\" type=\"float\"/><param name=\"Y\" type=\"float\"/>"
                    "<param name=\"Z\" type=\"float\"/></accessor></technique_common></source><vertices id=\"v\">"
                    "<input semantic=\"POSITION\" source=\"#p\"/></vertices><triangles count=\"1\"><input "
                    "semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/><p>0 1 2</p></triangles></mesh></geometry>"
                    "</library_geometries><library_visual_scenes><visual_scene id=\"s\">";
    for (int i = 0; i < depth; i++)
        s += "<node id=\"n" + std::to_string(i) + "\">";
    s += "<instance_geometry url=\"#g\"/>";
    for (int i = 0; i < depth; i++)
        s += "</node>";
    s += "</visual_scene></library_visual_scenes><scene><instance_visual_scene url=\"#s\"/></scene></COLLADA>\n";
    return s;
}

// A binary STL of n small triangles (a real one, not only a header).
void stl(const std::string &path, uint32_t n)
{
    std::ofstream b(path, std::ios::binary);
    char header[80] = {0};
    b.write(header, 80);
    b.write((const char *)&n, 4);
    for (uint32_t i = 0; i < n; i++) {
        float x = (float)(i % 1000), y = (float)(i / 1000);
        float rec[12] = {0, 0, 1, x, y, 0, x + 1, y, 0, x, y + 1, 0};
        b.write((const char *)rec, sizeof rec);
        b.write("\0\0", 2);
    }
}

} // namespace

START_TEST(t_model_files_not_regular)
{
    std::string d = tmpdir("cd_test_files");
    std::string msg;
    // The configuration: a FIFO, /dev/zero, a directory, over its cap.
    std::string y = fifo(d, "rig.yaml");
    int rc = load_in_child(y, &msg);
    ck_assert_msg(rc != -1000, "a FIFO as the configuration hung the load");
    ck_assert_msg(rc == CD_EPARSE && msg.find(y) == 0 && msg.find("expected a regular file") != std::string::npos &&
                      msg.find("a FIFO") != std::string::npos, "[%d] %s", rc, msg.c_str());
    rc = load_in_child("/dev/zero", &msg);
    ck_assert_msg(rc == CD_EPARSE && msg.find("a character device") != std::string::npos, "[%d] %s", rc,
                  msg.c_str());
    rc = load_in_child(d, &msg);
    ck_assert_msg(rc == CD_EPARSE && msg.find("a directory") != std::string::npos, "[%d] %s", rc, msg.c_str());
    std::string big = d + "/big.yaml";
    sparse(big, (5 << 20));
    rc = load_in_child(big, &msg);
    ck_assert_msg(rc == CD_EPARSE && msg.find("above its cap of 4194304") != std::string::npos, "[%d] %s", rc,
                  msg.c_str());
    // The URDF: a FIFO, /dev/zero, over its cap. The configuration is the
    // rig's, its urdf: key pointed at each; negative control: the rig's own.
    std::string yaml = slurp("config/rig.yaml");
    std::string rig_urdf = slurp("config/rig.urdf");
    spit(d + "/rig.urdf", rig_urdf);
    spit(d + "/ok.yaml", yaml);
    rc = load_in_child(d + "/ok.yaml", &msg);
    ck_assert_msg(rc == 0, "negative control: the rig itself [%d] %s", rc, msg.c_str());
    std::string uf = fifo(d, "fifo.urdf");
    const struct {
        const char *urdf, *want;
    } bad[] = {{"fifo.urdf", "a FIFO"}, {"/dev/zero", "a character device"}, {"big.urdf", "above its cap of 16777216"}};
    sparse(d + "/big.urdf", (17 << 20));
    for (const auto &b : bad) {
        std::string yy = d + "/u.yaml";
        spit(yy, edit(yaml, "urdf: rig.urdf", std::string("urdf: ") + b.urdf));
        rc = load_in_child(yy, &msg);
        ck_assert_msg(rc != -1000, "%s as the URDF hung the load", b.urdf);
        ck_assert_msg(rc == CD_EPARSE && msg.find(yy + ":") == 0 && msg.find("model.urdf") != std::string::npos &&
                          msg.find(b.want) != std::string::npos,
                      "%s: [%d] %s", b.urdf, rc, msg.c_str());
    }
    (void)uf;
}
END_TEST

START_TEST(t_meshes_bounded)
{
    std::string d = tmpdir("cd_test_files");
    std::string why;
    // Negative controls: the same shapes within their bounds load.
    spit(d + "/shallow.dae", collada(20));
    ck_assert_msg(mesh_in_child(d + "/shallow.dae", &why), "a COLLADA mesh 20 nodes deep: %s", why.c_str());
    ck_assert_str_eq(why.c_str(), "ok 1");
    stl(d + "/small.stl", 1000);
    ck_assert_msg(mesh_in_child(d + "/small.stl", &why), "a binary STL of 1000 triangles: %s", why.c_str());
    ck_assert_str_eq(why.c_str(), "ok 1000");
    // 50 000 nested nodes: refused before assimp recurses into them.
    spit(d + "/deep.dae", collada(50000));
    ck_assert(!mesh_in_child(d + "/deep.dae", &why));
    ck_assert_msg(why.find("XML nested 5000") != std::string::npos && why.find("more than 256") != std::string::npos,
                  "%s", why.c_str());
    // Just above the bound, and at it.
    spit(d + "/d257.dae", collada(254));   // COLLADA, library, scene: 3 levels above the nodes
    ck_assert(!mesh_in_child(d + "/d257.dae", &why));
    spit(d + "/d256.dae", collada(253));
    ck_assert_msg(mesh_in_child(d + "/d256.dae", &why), "256 levels: %s", why.c_str());
    // A million triangles: refused from the header, before any is read.
    stl(d + "/million.stl", 1000000);
    ck_assert(!mesh_in_child(d + "/million.stl", &why));
    ck_assert_msg(why.find("1000000 triangles, more than 500000") != std::string::npos, "%s", why.c_str());
    // A FIFO, /dev/zero, a file above the cap, an empty file.
    std::string f = fifo(d, "fifo.stl");
    ck_assert(!mesh_in_child(f, &why, 20));
    ck_assert_msg(why.find("expected a regular file") != std::string::npos, "%s", why.c_str());
    ck_assert(!mesh_in_child("/dev/zero", &why, 20));
    ck_assert_msg(why.find("a character device") != std::string::npos, "%s", why.c_str());
    sparse(d + "/huge.stl", (65LL << 20));
    ck_assert(!mesh_in_child(d + "/huge.stl", &why));
    ck_assert_msg(why.find("above its cap of 67108864") != std::string::npos, "%s", why.c_str());
    spit(d + "/empty.stl", "");
    ck_assert(!mesh_in_child(d + "/empty.stl", &why));
    ck_assert_msg(why.find("empty") != std::string::npos, "%s", why.c_str());
}
END_TEST

extern "C" Suite *suite_files(void)
{
    Suite *s = suite_create("files");
    TCase *tc = tcase_create("files");
    tcase_add_test(tc, t_model_files_not_regular);
    tcase_add_test(tc, t_meshes_bounded);
    tcase_set_timeout(tc, 300);
    suite_add_tcase(s, tc);
    return s;
}
