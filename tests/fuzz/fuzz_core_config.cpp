// fuzz_core_config: libFuzzer target for cd_model_load on arbitrary YAML.
//
// Each input is written as the configuration file of a directory that also
// holds the reference rig's URDF (so `urdf: rig.urdf` resolves). Whatever the
// input, the loader must return 0 or a negative CD_E* code, and on failure a
// message that starts with "FILE:LINE: "; a model that loads must survive a
// few steps of every observer mode.
// (The file named may be the YAML or the URDF it points to.)
#include <cstdio>
#include "core/step_io.hpp"
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>

#include "core/contactd_core.h"

static std::string g_yaml;

extern "C" int LLVMFuzzerInitialize(int *, char ***)
{
    char tmpl[] = "/tmp/fuzz_core_config.XXXXXX";
    if (!mkdtemp(tmpl))
        abort();
    std::string dir = tmpl;
    char cwd[4096];
    if (!getcwd(cwd, sizeof cwd))
        abort();
    std::string urdf = std::string(cwd) + "/config/rig.urdf";
    if (access(urdf.c_str(), R_OK) != 0) {
        fprintf(stderr, "fuzz_core_config: run from the repository root (needs config/rig.urdf)\n");
        abort();
    }
    if (symlink(urdf.c_str(), (dir + "/rig.urdf").c_str()) != 0)
        abort();
    g_yaml = dir + "/fuzz.yaml";
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
    FILE *f = fopen(g_yaml.c_str(), "wb");
    if (!f)
        abort();
    fwrite(data, 1, size, f);
    fclose(f);
    cd_model *m = nullptr;
    char err[1024];
    int rc = cd_model_load(g_yaml.c_str(), &m, err, sizeof err);
    if (rc > 0)
        abort();
    if (rc < 0) {
        // "FILE:LINE: text"
        const char *c = strchr(err, ':');
        if (m || !c || c == err || !(c[1] >= '0' && c[1] <= '9'))
            abort();
        c++;
        while (*c >= '0' && *c <= '9')
            c++;
        if (c[0] != ':' || c[1] != ' ' || !c[2])
            abort();
        return 0;
    }
    if (!m || cd_model_joint_count(m) < 1)
        abort();
    cd_ws *ws = cd_ws_new(m);
    cd::StepInput in(m);
    cd::StepOutput out(m);
    in.dt = 1.0 / cd_model_rate_hz(m);
    for (int mode = CD_MODE_EXTENDED; mode <= CD_MODE_BASELINE; mode++) {
        cd_ws_set_mode(ws, mode);
        for (int k = 0; k < 3; k++)
            if (cd_step(m, ws, &in, &out) != 0)
                abort();
    }
    cd_ws_free(ws);
    cd_model_free(m);
    return 0;
}
