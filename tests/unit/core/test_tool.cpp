/*
 * tests/unit/core/test_tool.cpp - the contactd-model command line: `info`
 * output is JSON (checked by Python's json module) with the rig's facts;
 * bad arguments and a bad config give an exit status and a message naming
 * the problem. (`dynamics` values are checked against Pinocchio in
 * test_pinocchio.cpp.)
 */
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/wait.h>

#include <check.h>

namespace {

// Runs cmd (stderr into stdout); returns the exit status and the output.
int run(const std::string &cmd, std::string &out)
{
    out.clear();
    FILE *p = popen((cmd + " 2>&1").c_str(), "r");
    ck_assert_ptr_nonnull(p);
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0)
        out.append(buf, n);
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

const std::string TOOL = "build/bin/contactd-model";

} // namespace

START_TEST(t_info_is_json_with_the_rig)
{
    std::string out;
    const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
    std::string check = std::string(py) +
                        " -c 'import json,sys; d=json.load(sys.stdin); "
                        "assert [s[\"name\"] for s in d[\"sensors\"]]==[\"base_ft\",\"ui_ft\",\"ee_ft\"]; "
                        "assert d[\"sensors\"][1][\"parent\"]==\"base_ft\"; "
                        "assert len(d[\"joints\"])==7 and d[\"coordinates\"]==25; "
                        "assert abs(d[\"total_mass\"]-17.951901)<1e-9; "
                        "assert \"ui_handle\" in d[\"segments\"][1][\"links\"]; "
                        "assert d[\"locked\"][0][\"name\"]==\"panda_finger_joint1\"; print(\"ok\")'";
    int rc = run(TOOL + " info --config config/rig.yaml | " + check, out);
    ck_assert_msg(rc == 0 && out.find("ok") != std::string::npos, "rc %d: %s", rc, out.c_str());
}
END_TEST

START_TEST(t_bad_arguments)
{
    std::string out;
    ck_assert_int_eq(run(TOOL, out), 2);
    ck_assert(out.find("usage") != std::string::npos);
    ck_assert_int_eq(run(TOOL + " frobnicate", out), 2);
    ck_assert(out.find("unknown command 'frobnicate'") != std::string::npos);
    ck_assert_int_eq(run(TOOL + " info", out), 2);
    ck_assert(out.find("--config FILE is required") != std::string::npos);
    ck_assert_int_eq(run(TOOL + " info --config config/rig.yaml --q 1", out), 2);
    ck_assert(out.find("unknown option '--q'") != std::string::npos);
    ck_assert_int_eq(run(TOOL + " dynamics --config config/rig.yaml --q 1,2,3 --qd 0,0,0,0,0,0,0", out), 2);
    ck_assert(out.find("--q: expected 7 comma-separated values") != std::string::npos);
    ck_assert_int_eq(run(TOOL + " dynamics --config config/rig.yaml --q 0,0,0,0,0,0,0 --qd 0,0,a,0,0,0,0", out), 2);
    ck_assert(out.find("--qd: item 3: expected a number, got 'a'") != std::string::npos);
    ck_assert_int_eq(run(TOOL + " info --config /nonexistent.yaml", out), 1);
    ck_assert(out.find("/nonexistent.yaml:0: cannot open") != std::string::npos);
}
END_TEST

/* Every command answers --help; info reports every link's inertial and
 * shapes (mesh file and triangle count on the published rig); --strict
 * refuses a configuration with warnings. */
START_TEST(t_help_info_strict)
{
    std::string out;
    for (const char *c : { "info", "dynamics", "localize" }) {
        ck_assert_int_eq(run(TOOL + " " + c + " --help", out), 0);
        ck_assert_msg(out.find("usage: contactd-model info") != std::string::npos, "%s: %s", c, out.c_str());
    }
    ck_assert_int_eq(run(TOOL + " --help", out), 0);
    const char *py = getenv("PYTHON") ? getenv("PYTHON") : "python3";
    std::string prefix;
    {
        FILE *p = popen((std::string(py) + " -c 'import sysconfig; print(sysconfig.get_paths()[\"purelib\"])'").c_str(), "r");
        char b[4096] = { 0 };
        if (p && fgets(b, sizeof b, p))
            prefix = std::string(b).substr(0, strcspn(b, "\n")) + "/cmeel.prefix";
        if (p)
            pclose(p);
    }
    std::string check = std::string(py) +
                        " -c 'import json,sys; d=json.load(sys.stdin); L={l[\"name\"]: l for l in d[\"links\"]}; "
                        "s=L[\"panda_link3\"][\"shapes\"]; assert len(s)==1 and s[0][\"kind\"]==\"mesh\", s; "
                        "assert s[0][\"file\"].endswith(\"meshes/collision/link3.stl\") and s[0][\"triangles\"]>100, s; "
                        "assert abs(L[\"panda_link3\"][\"mass\"]-3.228604)<1e-12; "
                        "assert L[\"ee_ft_link\"][\"from\"]==\"config\" and L[\"ee_ft_link\"][\"inertia\"][5]==1.2e-4; "
                        "assert L[\"ui_handle\"][\"parent\"]==\"panda_link5\"; "
                        "assert d[\"warnings\"]==[] and len(L[\"panda_link3\"][\"visuals\"])==1; "
                        "assert L[\"panda_link3\"][\"visuals\"][0][\"file\"].endswith(\"meshes/visual/link3.dae\"); "
                        "assert len(d[\"tree\"])==len(d[\"links\"])-1 and d[\"root\"]==\"rig_mount\"; print(\"ok\")'";
    int rc = run("AMENT_PREFIX_PATH=" + prefix + " " + TOOL + " info --strict --config config/rig-published.yaml | " + check, out);
    ck_assert_msg(rc == 0 && out.find("ok") != std::string::npos, "rc %d: %s", rc, out.c_str());
    // A warning (an element contactd does not know) and --strict: refused.
    char dir[] = "/tmp/cd_test_tool.XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    std::string d = dir;
    ck_assert_int_eq(run("sed 's|<robot name=\"contactd_rig\">|<robot name=\"contactd_rig\"><frobnicate/>|' config/rig.urdf > " +
                         d + "/rig.urdf && cp config/rig.yaml " + d + "/", out), 0);
    ck_assert_int_eq(run(TOOL + " info --config " + d + "/rig.yaml", out), 0);
    ck_assert_msg(out.find("warning: <frobnicate> in <robot>") != std::string::npos, "%s", out.c_str());
    ck_assert_int_eq(run(TOOL + " info --strict --config " + d + "/rig.yaml", out), 1);
    ck_assert_msg(out.find("1 warning and --strict: refused") != std::string::npos, "%s", out.c_str());
    run("rm -rf " + d, out);
}
END_TEST

extern "C" Suite *suite_tool(void)
{
    Suite *s = suite_create("tool");
    TCase *tc = tcase_create("contactd_model");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, t_info_is_json_with_the_rig);
    tcase_add_test(tc, t_bad_arguments);
    tcase_add_test(tc, t_help_info_strict);
    suite_add_tcase(s, tc);
    return s;
}
