/*
 * tests/unit/core/test_published.cpp - the reference rig's second
 * configuration (config/rig-published.yaml: the unmodified published Panda
 * with its collision meshes, the rig's mount, handle, sensors and tool plate
 * declared in the YAML) against the first (config/rig.yaml: the same rig as
 * an edited URDF): the same dynamics to 1e-12 in every coordinate, and a
 * whole cd_step with contacts localized on the meshes without allocating.
 */
#include <cmath>
#include "core/step_io.hpp"
#include <cstdio>
#include <random>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstring>

#include "core/contactd_core.h"
#include "tests/unit/core/alloc_count.h"
#include "tests/unit/core/published.h"

#include <check.h>

namespace {

cd_model *load(const char *path)
{
    cd_model *m = nullptr;
    char err[2048];
    int rc = cd_model_load(path, &m, err, sizeof err);
    ck_assert_msg(rc == 0, "%s: %s", path, err);
    return m;
}

double maxdiff(const std::vector<double> &a, const std::vector<double> &b)
{
    double d = 0;
    for (size_t i = 0; i < a.size(); i++)
        d = std::max(d, std::fabs(a[i] - b[i]));
    return d;
}

} // namespace

START_TEST(t_published_rig_same_dynamics)
{
    ck_assert_msg(!published_env().empty(), "example-robot-data is not installed (scripts/install-deps.sh)");
    cd_model *a = load("config/rig.yaml"), *b = load("config/rig-published.yaml");
    const int n = cd_model_joint_count(a), nb = cd_model_coord_count(a);
    ck_assert_int_eq(cd_model_joint_count(b), n);
    ck_assert_int_eq(cd_model_coord_count(b), nb);
    ck_assert_double_eq_tol(cd_model_total_mass(a), cd_model_total_mass(b), 1e-12);
    for (int s = 0; s < cd_model_sensor_count(a); s++) {
        ck_assert_str_eq(cd_model_sensor_name(a, s), cd_model_sensor_name(b, s));
        ck_assert_int_eq(cd_model_sensor_parent(a, s), cd_model_sensor_parent(b, s));
        ck_assert_double_eq_tol(cd_model_segment_mass(a, s), cd_model_segment_mass(b, s), 1e-12);
    }
    cd_ws *wa = cd_ws_new(a), *wb = cd_ws_new(b);
    std::mt19937 g(14);
    std::uniform_real_distribution<double> u(-2.5, 2.5);
    double worst[4] = { 0, 0, 0, 0 };
    for (int trial = 0; trial < 20; trial++) {
        std::vector<double> q(n), qd(n);
        for (int j = 0; j < n; j++) {
            q[j] = u(g);
            qd[j] = u(g);
        }
        std::vector<double> Ma(n * n), Mb(n * n), ga(n), gb(n), pa(nb), pb(nb), na(nb), nbv(nb);
        ck_assert_int_eq(cd_mass_matrix(a, wa, q.data(), Ma.data()), 0);
        ck_assert_int_eq(cd_mass_matrix(b, wb, q.data(), Mb.data()), 0);
        ck_assert_int_eq(cd_gravity(a, wa, q.data(), ga.data()), 0);
        ck_assert_int_eq(cd_gravity(b, wb, q.data(), gb.data()), 0);
        ck_assert_int_eq(cd_momentum(a, wa, q.data(), qd.data(), pa.data()), 0);
        ck_assert_int_eq(cd_momentum(b, wb, q.data(), qd.data(), pb.data()), 0);
        ck_assert_int_eq(cd_nbar(a, wa, q.data(), qd.data(), na.data()), 0);
        ck_assert_int_eq(cd_nbar(b, wb, q.data(), qd.data(), nbv.data()), 0);
        worst[0] = std::max(worst[0], maxdiff(Ma, Mb));
        worst[1] = std::max(worst[1], maxdiff(ga, gb));
        worst[2] = std::max(worst[2], maxdiff(pa, pb));
        worst[3] = std::max(worst[3], maxdiff(na, nbv));
        // Sensor frames coincide too (the residuals are expressed there).
        for (int s = 0; s < cd_model_sensor_count(a); s++) {
            double Ra[9], pa3[3], Rb[9], pb3[3];
            cd_ws_link_pose(wa, cd_model_sensor_link(a, s), Ra, pa3);
            cd_ws_link_pose(wb, cd_model_sensor_link(b, s), Rb, pb3);
            for (int k = 0; k < 9; k++)
                ck_assert_double_eq_tol(Ra[k], Rb[k], 1e-12);
            for (int k = 0; k < 3; k++)
                ck_assert_double_eq_tol(pa3[k], pb3[k], 1e-12);
        }
    }
    printf("published rig vs rig.urdf over 20 states: |dM| %.1e, |dg| %.1e, |dp| %.1e, |dn| %.1e (all %d coordinates)\n",
           worst[0], worst[1], worst[2], worst[3], nb);
    for (double w : worst)
        ck_assert_msg(w < 1e-12, "dynamics differ by %g", w);
    cd_ws_free(wa);
    cd_ws_free(wb);
    cd_model_free(a);
    cd_model_free(b);
}
END_TEST

/* The published Panda's collision meshes are triangle surfaces with their
 * BVH; a contact on them is localized inside cd_step without a single heap
 * allocation (Eigen's guard and the process-wide counter). */
START_TEST(t_published_rig_mesh_step_no_alloc)
{
    ck_assert_msg(!published_env().empty(), "example-robot-data is not installed (scripts/install-deps.sh)");
    cd_model *m = load("config/rig-published.yaml");
    int ns, meshes = 0, tris = 0;
    const cd_shape *sh = cd_model_shapes(m, &ns);
    for (int i = 0; i < ns; i++)
        if (sh[i].kind == CD_SHAPE_MESH) {
            meshes++;
            tris += sh[i].ntriangles;
            ck_assert_msg(strstr(cd_model_shape_file(m, i), "panda_description/meshes/collision/"), "%s",
                          cd_model_shape_file(m, i));
        }
    ck_assert_int_eq(meshes, 9);
    ck_assert_int_gt(tris, 1000);
    cd_ws *ws = cd_ws_new(m);
    const int n = cd_model_joint_count(m);
    cd::StepInput in(n);
    
    const double q0[7] = { 0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6 };
    for (int j = 0; j < n; j++)
        in.q[j] = q0[j];
    in.dt = 1.0 / 8000;
    // At rest with a 30 N push along -x (base frame) whose line passes
    // 0.5 m beside the forearm's origin: the joints read their static
    // torques (the joint check is not the point here), every sensor reads
    // what it carries, the base sensor also the push.
    std::vector<double> nbar(cd_model_coord_count(m)), qd(n, 0.0);
    ck_assert_int_eq(cd_nbar(m, ws, in.q, qd.data(), nbar.data()), 0);
    for (int j = 0; j < n; j++)
        in.tau[j] = nbar[j];
    int l5 = cd_model_link_index(m, "panda_link5");
    double R[9], p[3];
    ck_assert_int_eq(cd_ws_link_pose(ws, l5, R, p), 0);
    Eigen::Vector3d f(-30, 0, 0), x(p[0] + 0.5, p[1], p[2]);
    Eigen::Vector3d mo = x.cross(f);
    double w[6] = { f[0], f[1], f[2], mo[0], mo[1], mo[2] };
    cd_contact c;
    ck_assert_int_eq(cd_localize(m, ws, in.q, 0, w, &c), 0);
    ck_assert_msg(c.flags & CD_CONTACT_LOCALIZED, "flags 0x%x", c.flags);
    // The first mesh the line enters (link 6 at this pose).
    ck_assert_msg(strncmp(cd_model_link_name(m, c.link), "panda_link", 10) == 0, "%s", cd_model_link_name(m, c.link));
    for (int s = 0; s < cd_model_sensor_count(m); s++) {
        const double *ns_ = &nbar[cd_model_sensor_coord(m, s)];
        double Rs[9], ps[3];
        cd_ws_link_pose(ws, cd_model_sensor_link(m, s), Rs, ps);
        Eigen::Matrix3d Rm = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(Rs);
        Eigen::Vector3d ef = Eigen::Vector3d::Zero(), em = Eigen::Vector3d::Zero();
        if (s == 0) { // tool_on_sensor, device frame = sensor frame: reading = τ_ext,s − n̄_s
            ef = Rm.transpose() * f;
            em = Rm.transpose() * (mo - Eigen::Vector3d(ps[0], ps[1], ps[2]).cross(f));
        }
        Eigen::Vector3d rf = ef - Eigen::Vector3d(ns_[0], ns_[1], ns_[2]);
        Eigen::Vector3d rm = em - Eigen::Vector3d(ns_[3], ns_[4], ns_[5]);
        if (s == 2) { // ee_ft: device frame turned by +pi/2 about z
            Eigen::Matrix3d Rd = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
            rf = Rd.transpose() * rf;
            rm = Rd.transpose() * rm;
        }
        for (int k = 0; k < 3; k++) {
            in.wrench[s][k] = rf[k];
            in.wrench[s][3 + k] = rm[k];
        }
    }
    cd::StepOutput out(n);
    ck_assert_int_eq(cd_step(m, ws, &in, &out), 0);
    long before = cd_test_alloc_count();
    Eigen::internal::set_is_malloc_allowed(false);
    int localized = 0, bad = 0;
    double err = 0;
    for (int k = 0; k < 800; k++) {
        // (no ck_assert inside: Check's own bookkeeping allocates)
        bad += cd_step(m, ws, &in, &out) != 0;
        const cd_contact &o = out.contacts.contact[0];
        if (o.flags & CD_CONTACT_LOCALIZED) {
            localized++;
            err = std::max(err, std::hypot(o.point[0] - c.point[0], o.point[1] - c.point[1], o.point[2] - c.point[2]));
        }
    }
    Eigen::internal::set_is_malloc_allowed(true);
    long after = cd_test_alloc_count();
    ck_assert_msg(after == before, "%ld allocations in cd_step", after - before);
    ck_assert_int_eq(bad, 0);
    ck_assert_msg(localized > 300, "localized in %d of 800 ticks", localized);
    ck_assert_msg(err < 1e-6, "step's point off the direct one by %g m", err);
    printf("published rig: %d meshes, %d triangles; a push on %s localized in %d of 800 ticks by cd_step, "
           "0 allocations\n", meshes, tris, cd_model_link_name(m, c.link), localized);
    cd_ws_free(ws);
    cd_model_free(m);
}
END_TEST

/* Four published arms and the published Panda, unmodified, with sensors and
 * bodies declared in their YAML: dynamics against Pinocchio on a literal
 * augmented model, localization against trimesh's ray-mesh intersection
 * (tests/published/check_published.py, exit 0 when all agree). */
START_TEST(t_published_arms_vs_pinocchio_and_trimesh)
{
    ck_assert_msg(!published_env().empty(), "example-robot-data is not installed (scripts/install-deps.sh)");
    const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
    std::string cmd = std::string(py) + " tests/published/check_published.py build/bin/contactd-model "
                      "tests/published/ur5.yaml tests/published/xarm7.yaml tests/published/so100.yaml "
                      "tests/published/kinova.yaml config/rig-published.yaml --lines 40";
    fflush(stdout);
    int st = system(cmd.c_str());
    ck_assert_msg(st != -1 && WIFEXITED(st), "could not run: %s", cmd.c_str());
    ck_assert_msg(WEXITSTATUS(st) == 0, "check_published exited %d (2: a reference package missing, 1: mismatch)",
                  WEXITSTATUS(st));
}
END_TEST

/* docs/integrating.md's worked example (ur5.yaml and ur5.dbc, in full on the
 * page) is extracted from the page and passes contactd --check --strict. */
START_TEST(t_integrating_doc_example_checks)
{
    ck_assert_msg(!published_env().empty(), "example-robot-data is not installed (scripts/install-deps.sh)");
    char dir[] = "/tmp/cd_test_doc.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
    std::string extract = std::string(py) +
                          " -c 'import re, sys; t = open(\"docs/integrating.md\").read(); "
                          "b = re.findall(r\"```\\w+ ([\\w.]+)\\n(.*?)```\", t, re.S); "
                          "[open(sys.argv[1] + \"/\" + n, \"w\").write(x) for n, x in b]; "
                          "sys.exit(0 if sorted(n for n, _ in b) == [\"ur5.dbc\", \"ur5.yaml\"] else 1)' " +
                          dir;
    ck_assert_msg(system(extract.c_str()) == 0, "the page's ur5.yaml / ur5.dbc blocks were not found");
    std::string check = std::string("build/bin/contactd --check --strict --config ") + dir + "/ur5.yaml";
    int st = system(check.c_str());
    ck_assert_msg(st != -1 && WIFEXITED(st) && WEXITSTATUS(st) == 0, "%s exited %d", check.c_str(), WEXITSTATUS(st));
    system((std::string("rm -rf ") + dir).c_str());
}
END_TEST

extern "C" Suite *suite_published(void)
{
    Suite *s = suite_create("published");
    TCase *tc = tcase_create("rig");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, t_published_rig_same_dynamics);
    tcase_add_test(tc, t_published_rig_mesh_step_no_alloc);
    suite_add_tcase(s, tc);
    TCase *ext = tcase_create("external");
    tcase_set_timeout(ext, 600);
    tcase_add_test(ext, t_published_arms_vs_pinocchio_and_trimesh);
    tcase_add_test(ext, t_integrating_doc_example_checks);
    suite_add_tcase(s, ext);
    return s;
}
