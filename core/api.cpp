// core/api.cpp - model accessors and the on-demand inspection functions of
// core/contactd_core.h.
#include <cmath>
#include <cstring>
#include <string>

#include "core/dynamics.hpp"

using namespace cd;

#define NAN_ (std::nan(""))

static bool ok_joint(const cd_model *m, int j) { return m && j >= 0 && j < m->n; }
static bool ok_sensor(const cd_model *m, int s) { return m && s >= 0 && s < (int)m->sensors.size(); }
static bool ok_link(const cd_model *m, int l) { return m && l >= 0 && l < (int)m->links.size(); }

extern "C" {

int cd_model_joint_count(const cd_model *m) { return m ? m->n : -1; }
const char *cd_model_joint_name(const cd_model *m, int j) { return ok_joint(m, j) ? m->joint_names[j].c_str() : nullptr; }
int cd_model_coord_count(const cd_model *m) { return m ? m->nbar : -1; }

int cd_model_locked_count(const cd_model *m) { return m ? (int)m->locked_names.size() : -1; }
const char *cd_model_locked_name(const cd_model *m, int i)
{
    return m && i >= 0 && i < (int)m->locked_names.size() ? m->locked_names[i].c_str() : nullptr;
}
double cd_model_locked_value(const cd_model *m, int i)
{
    return m && i >= 0 && i < (int)m->locked_values.size() ? m->locked_values[i] : NAN_;
}

int cd_model_sensor_count(const cd_model *m) { return m ? (int)m->sensors.size() : -1; }
const char *cd_model_sensor_name(const cd_model *m, int s) { return ok_sensor(m, s) ? m->sensors[s].name.c_str() : nullptr; }
const char *cd_model_sensor_joint(const cd_model *m, int s) { return ok_sensor(m, s) ? m->sensors[s].joint.c_str() : nullptr; }
int cd_model_sensor_kind(const cd_model *m, int s) { return ok_sensor(m, s) ? (int)m->sensors[s].kind : -1; }
int cd_model_sensor_dof(const cd_model *m, int s) { return ok_sensor(m, s) ? (int)m->sensors[s].kind : -1; }
int cd_model_sensor_coord(const cd_model *m, int s) { return ok_sensor(m, s) ? m->sensors[s].coord : -1; }
int cd_model_sensor_parent(const cd_model *m, int s) { return ok_sensor(m, s) ? m->sensors[s].parent : -1; }
int cd_model_sensor_link(const cd_model *m, int s) { return ok_sensor(m, s) ? m->sensors[s].link : -1; }
int cd_model_sensor_axis(const cd_model *m, int s, double axis[3])
{
    if (!ok_sensor(m, s) || !axis)
        return CD_EINVAL;
    for (int i = 0; i < 3; i++)
        axis[i] = m->sensors[s].axis[i];
    return 0;
}

int cd_model_link_count(const cd_model *m) { return m ? (int)m->links.size() : -1; }
const char *cd_model_link_name(const cd_model *m, int l) { return ok_link(m, l) ? m->links[l].name.c_str() : nullptr; }
int cd_model_link_index(const cd_model *m, const char *name)
{
    if (!m || !name)
        return -1;
    for (size_t l = 0; l < m->links.size(); l++)
        if (m->links[l].name == name)
            return (int)l;
    return -1;
}
int cd_model_link_parent(const cd_model *m, int l) { return ok_link(m, l) ? m->links[l].parent : -1; }
double cd_model_link_mass(const cd_model *m, int l) { return ok_link(m, l) ? m->links[l].mass : NAN_; }
int cd_model_link_segment(const cd_model *m, int l) { return ok_link(m, l) ? m->links[l].segment : -1; }

int cd_model_segment_count(const cd_model *m) { return m ? (int)m->sensors.size() : -1; }
const char *cd_model_segment_name(const cd_model *m, int seg) { return cd_model_sensor_name(m, seg); }
double cd_model_segment_mass(const cd_model *m, int seg) { return ok_sensor(m, seg) ? m->segment_mass[seg] : NAN_; }

double cd_model_total_mass(const cd_model *m) { return m ? m->total_mass : NAN_; }
void cd_model_gravity_vector(const cd_model *m, double g[3])
{
    if (m && g)
        for (int i = 0; i < 3; i++)
            g[i] = m->gravity[i];
}
double cd_model_rate_hz(const cd_model *m) { return m ? m->rate_hz : NAN_; }
int cd_model_mode(const cd_model *m) { return m ? m->mode : -1; }
double cd_model_gain(const cd_model *m, int c) { return m && c >= 0 && c < m->nbar ? m->gain[c] : NAN_; }
double cd_model_detect_gain(const cd_model *m, int c)
{
    return m && c >= 0 && c < m->nbar ? m->gain_detect[c] : NAN_;
}
int cd_model_discretization(const cd_model *m) { return m ? m->discretization : -1; }
int cd_model_velocity_filter(const cd_model *m, double b[3], double a[2])
{
    if (!m || !b || !a)
        return CD_EINVAL;
    for (int i = 0; i < 3; i++)
        b[i] = m->vf_b[i];
    a[0] = m->vf_a[0];
    a[1] = m->vf_a[1];
    return 0;
}

const cd_shape *cd_model_shapes(const cd_model *m, int *count)
{
    if (!m) {
        if (count)
            *count = 0;
        return nullptr;
    }
    if (count)
        *count = (int)m->shapes.size();
    return m->shapes.data();
}

double cd_model_link_inertial(const cd_model *m, int l, double com[3], double I[9])
{
    if (!ok_link(m, l))
        return NAN_;
    const robot::Link &L = m->robot.links[m->links[l].desc];
    for (int a = 0; a < 3; a++) {
        if (com)
            com[a] = L.has_inertial ? L.inertial.com[a] : 0;
        for (int b = 0; b < 3 && I; b++)
            I[3 * a + b] = L.has_inertial ? L.inertial.I(a, b) : 0;
    }
    return L.has_inertial ? L.inertial.mass : 0;
}
int cd_model_link_from_config(const cd_model *m, int l)
{
    return ok_link(m, l) ? (int)m->robot.links[m->links[l].desc].from_config : -1;
}

const char *cd_model_shape_file(const cd_model *m, int i)
{
    return m && i >= 0 && i < (int)m->shape_source.size() ? m->shape_source[i].c_str() : nullptr;
}
const char *cd_model_shape_declared(const cd_model *m, int i)
{
    return m && i >= 0 && i < (int)m->shape_decl.size() ? m->shape_decl[i].c_str() : nullptr;
}

int cd_model_warning_count(const cd_model *m) { return m ? (int)m->warnings.size() : -1; }
const char *cd_model_warning(const cd_model *m, int i)
{
    return m && i >= 0 && i < (int)m->warnings.size() ? m->warnings[i].c_str() : nullptr;
}
int cd_model_note_count(const cd_model *m) { return m ? (int)m->notes.size() : -1; }
const char *cd_model_note(const cd_model *m, int i)
{
    return m && i >= 0 && i < (int)m->notes.size() ? m->notes[i].c_str() : nullptr;
}

static bool ok_inspect(const cd_model *m, cd_ws *ws, const void *a, const void *b)
{
    return m && ws && ws->m == m && a && b;
}

int cd_mass_matrix(const cd_model *m, cd_ws *ws, const double *q, double *M)
{
    if (!ok_inspect(m, ws, q, M))
        return CD_EINVAL;
    kinematics(*m, *ws, q, ws->zero_n);
    crba(*m, *ws);
    for (int i = 0; i < m->n; i++)
        for (int j = 0; j < m->n; j++)
            M[i * m->n + j] = ws->M(i, j);
    return 0;
}

int cd_gravity(const cd_model *m, cd_ws *ws, const double *q, double *g)
{
    if (!ok_inspect(m, ws, q, g))
        return CD_EINVAL;
    kinematics(*m, *ws, q, ws->zero_n);
    gravity_torque(*m, *ws, g);
    return 0;
}

int cd_coriolis_matrix(const cd_model *m, cd_ws *ws, const double *q, const double *qd, double *C)
{
    if (!ok_inspect(m, ws, q, C) || !qd)
        return CD_EINVAL;
    kinematics(*m, *ws, q, qd);
    coriolis_matrix(*m, *ws, C);
    return 0;
}

int cd_coriolis_transpose_qd(const cd_model *m, cd_ws *ws, const double *q, const double *qd, double *ctqd)
{
    if (!ok_inspect(m, ws, q, ctqd) || !qd)
        return CD_EINVAL;
    std::vector<double> C((size_t)m->n * m->n);   // not real-time
    kinematics(*m, *ws, q, qd);
    coriolis_matrix(*m, *ws, C.data());
    const int n = m->n;
    for (int i = 0; i < n; i++) {
        double s = 0;
        for (int j = 0; j < n; j++)
            s += C[j * n + i] * qd[j];
        ctqd[i] = s;
    }
    return 0;
}

int cd_momentum(const cd_model *m, cd_ws *ws, const double *q, const double *qd, double *pbar)
{
    if (!ok_inspect(m, ws, q, pbar) || !qd)
        return CD_EINVAL;
    kinematics(*m, *ws, q, qd);
    momentum_pass(*m, *ws, false);
    memcpy(pbar, ws->pbar, m->nbar * sizeof(double));
    return 0;
}

int cd_nbar(const cd_model *m, cd_ws *ws, const double *q, const double *qd, double *nbar)
{
    if (!ok_inspect(m, ws, q, nbar) || !qd)
        return CD_EINVAL;
    kinematics(*m, *ws, q, qd);
    momentum_pass(*m, *ws, false);
    memcpy(nbar, ws->nbar, m->nbar * sizeof(double));
    return 0;
}

int cd_sensor_rest_reading(const cd_model *m, cd_ws *ws, const double *q, int s, double w[6])
{
    if (!ok_inspect(m, ws, q, w) || !ok_sensor(m, s))
        return CD_EINVAL;
    kinematics(*m, *ws, q, ws->zero_n);
    momentum_pass(*m, *ws, false);
    // The inverse of sensor_forces (observer.cpp): τ_s = sign R_dev w, sign = ±1.
    const Sensor &S = m->sensors[s];
    const double *nb = ws->nbar + S.coord;
    if (S.kind == CD_SENSOR_FT6) {
        Vec3 f = S.sign * (S.R_dev.transpose() * Vec3(nb[0], nb[1], nb[2]));
        Vec3 mm = S.sign * (S.R_dev.transpose() * Vec3(nb[3], nb[4], nb[5]));
        for (int i = 0; i < 3; i++) {
            w[i] = f[i];
            w[3 + i] = mm[i];
        }
    } else {
        for (int i = 0; i < 6; i++)
            w[i] = 0;
        w[0] = S.sign * nb[0];
    }
    return 0;
}

const char *cd_strerror(int err)
{
    switch (err) {
    case 0: return "success";
    case CD_EINVAL: return "invalid argument";
    case CD_ENOENT: return "file not found";
    case CD_EPARSE: return "configuration error";
    case CD_EMODEL: return "invalid robot model";
    case CD_ERANGE: return "a fixed maximum is exceeded";
    case CD_ENOMEM: return "out of memory";
    case CD_ENUM: return "non-finite input";
    default: return "unknown error";
    }
}

} // extern "C"
