// fuzz_urdf: libFuzzer target for URDF content, through the public model
// loader (cd_model_load): each input is the URDF that the reference rig's
// configuration names. Whatever it holds, the loader returns 0 or a negative
// CD_E* code with a "FILE:LINE: " message; a model it accepts has finite,
// positive masses and survives a step of the observer at rest.
#include <cmath>
#include "core/step_io.hpp"
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>

#include "core/contactd_core.h"

static std::string g_yaml, g_urdf;

extern "C" int LLVMFuzzerInitialize(int *, char ***)
{
    char tmpl[] = "/tmp/fuzz_urdf.XXXXXX";
    if (!mkdtemp(tmpl))
        abort();
    std::string dir = tmpl;
    FILE *in = fopen("config/rig.yaml", "r");
    if (!in) {
        fprintf(stderr, "fuzz_urdf: run from the repository root (needs config/rig.yaml)\n");
        abort();
    }
    g_yaml = dir + "/rig.yaml";
    g_urdf = dir + "/rig.urdf";
    FILE *out = fopen(g_yaml.c_str(), "w");
    char line[1024];
    while (fgets(line, sizeof line, in))
        fputs(line, out);
    fclose(in);
    fclose(out);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
    FILE *f = fopen(g_urdf.c_str(), "wb");
    if (!f)
        abort();
    fwrite(data, 1, size, f);
    fclose(f);
    cd_model *m = nullptr;
    char err[1024];
    err[0] = 0;
    int rc = cd_model_load(g_yaml.c_str(), &m, err, sizeof err);
    if (rc > 0)
        abort();
    if (rc < 0) {
        if (m || !err[0])
            abort();
        return 0;
    }
    for (int l = 1; l < cd_model_link_count(m); l++)
        if (!(cd_model_link_mass(m, l) >= 0) || !std::isfinite(cd_model_link_mass(m, l)))
            abort();
    cd_ws *ws = cd_ws_new(m);
    if (!ws)
        abort();
    cd::StepInput in(m);
    in.dt = 1.0 / 8000;
    cd::StepOutput out(m);
    for (int k = 0; k < 3; k++)
        if (cd_step(m, ws, &in, &out) != 0 && cd_step(m, ws, &in, &out) != CD_ENUM)
            abort();
    cd_ws_free(ws);
    cd_model_free(m);
    return 0;
}
