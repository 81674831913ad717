// contactd-tune: detection gains and thresholds from a log of free motion.
//
//   contactd-tune --config RIG.yaml --free FREE.{lcm,log} [--rate PER_HOUR]
//                 [--gains K1,K2,...] [--sizes F1,F2,...] [--block S] [--margin M]
//                 [--contacts CONTACTS.{lcm,log} --truth TRUTH.jsonl] [--out DIR]
//
// A candump log (.log) is first turned into an LCM log by `contactd --replay`
// (the contactd beside this program, else the one on PATH); an LCM log must
// carry every tick's CONTACTD_RESIDUAL (lcm.residual_decimation: 1): its
// inputs (q, q̇, τ, the sensor readings, dt) are run again through the core,
// once per candidate detection gain, with detection switched off.
//
// What it measures, per segment (the wrench each segment would be judged on,
// core/isolation.hpp) and per candidate gain:
//  - noise: the standard deviation of the detection wrench's force around
//    its 50 ms moving mean; model error: the largest identification |f|, |m|
//    (the phantom that does not shrink with the gain);
//  - per block of --block seconds (1): the largest force (moment) level at
//    which the configured detector (CUSUM or debounce) would still fire in
//    that block, from rest. The upper half of those block maxima is fitted
//    with a Gumbel law;
//    the false-alarm rate of a level T is then P(block max > T) per block,
//    for the force and the moment channel each (their sum bounds the
//    detector's, which fires on either).
// What it proposes:
//  - force_on / moment_on per segment: the level whose predicted rate is half
//    the target (--rate, false alarms per hour, default 0.01) per channel,
//    and never closer than --margin (1.25) times the largest block maximum
//    seen; off levels at 0.6 of them; axis_on for 1-axis sensors at margin
//    times their largest axis moment, axis_off at 0.6; contact.joints and
//    noise_force / noise_moment (the joint check's tolerances) at margin
//    times the identification maxima;
//  - the detection gain among --gains (250,500,1000,2000) with the shortest
//    predicted latency for a 20 N step on the slowest segment.
// The predicted latency for a step of F: the detection path's response to a
// step at its inputs — the median of three samples, the velocity-matching
// filter (observer.velocity_filter), the residual filter a = exp(−K Δt)
// (core/observer.cpp) — through the configured detector at the proposed
// force level (the moment channel, which depends on where the force acts,
// can only make it shorter).
// With --contacts and --truth (the simulator's truth.jsonl of the same run)
// the proposal is replayed on the contacts log and every contact's measured
// latency printed beside its prediction.
//
// Writes DIR/tune.json (everything), DIR/proposal.yaml (observer.detect_gain
// and the contact: keys, to merge into the configuration) and DIR/tune.svg
// (predicted latency against step size per segment; predicted false alarms
// per hour against the force level). Exit status 0, 1 with one line of why.
#include <lcm/eventlog.h>
#include "core/step_io.hpp"
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/contactd_core.h"
#include "core/regular_file.h"
#include "lcmtypes/contactd_residual_t.h"
#include "lcmtypes/contactd_status_t.h"

namespace {

struct Fail : std::runtime_error {
    using std::runtime_error::runtime_error;
};

[[noreturn]] void fail(const std::string &why) { throw Fail(why); }

std::vector<double> parse_list(const char *opt, const char *s)
{
    std::vector<double> v;
    for (const char *p = s; *p;) {
        char *end;
        double x = strtod(p, &end);
        if (end == p || !(x > 0) || !std::isfinite(x) || (*end && *end != ','))
            fail(std::string(opt) + ": expected positive numbers separated by commas, got '" + s + "'");
        v.push_back(x);
        p = *end ? end + 1 : end;
    }
    if (v.empty())
        fail(std::string(opt) + ": empty list");
    return v;
}

bool ends_with(const std::string &s, const char *suf)
{
    size_t n = strlen(suf);
    return s.size() >= n && s.compare(s.size() - n, n, suf) == 0;
}

std::string dir_of(const std::string &p)
{
    size_t s = p.rfind('/');
    return s == std::string::npos ? "." : p.substr(0, s);
}

std::string shell_quote(const std::string &s)
{
    std::string o = "'";
    for (char c : s)
        o += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return o + "'";
}

// A candump log through `contactd --replay` into an LCM log in outdir.
std::string to_lcm(const std::string &self, const std::string &config, const std::string &log,
                   const std::string &outdir, const char *name)
{
    std::string contactd = dir_of(self) + "/contactd";
    if (access(contactd.c_str(), X_OK) != 0)
        contactd = "contactd";
    std::string lcm = outdir + "/" + name + ".lcm";
    std::string cmd = shell_quote(contactd) + " --config " + shell_quote(config) + " --replay " + shell_quote(log) +
                      " --lcm-log " + shell_quote(lcm) + " > " + shell_quote(outdir + "/" + name + "-replay.txt") +
                      " 2>&1";
    int rc = system(cmd.c_str());
    if (rc != 0)
        fail("contactd --replay of " + log + " failed (status " + std::to_string(rc) + "), see " + outdir + "/" + name +
             "-replay.txt");
    return lcm;
}

// One tick of a log: the observer's inputs, whether they were all valid.
struct Sample {
    cd::StepInput in;
    bool valid;
    long tick;
};

// Reads CONTACTD_RESIDUAL messages of an LCM log in the model's order.
class Reader {
  public:
    Reader(const std::string &path, const cd_model *m) : path_(path), m_(m)
    {
        // Only a regular file within its cap (a FIFO would hang the open).
        char why[512];
        FILE *chk = cd_open_regular(path.c_str(), CD_CAP_LOG, "the LCM log", why, sizeof why);
        if (!chk)
            fail(why);
        fclose(chk);
        log_ = lcm_eventlog_create(path.c_str(), "r");
        if (!log_)
            fail(path + ": cannot open as an LCM log: " + strerror(errno));
    }
    ~Reader()
    {
        if (log_)
            lcm_eventlog_destroy(log_);
    }
    bool next(Sample &s)
    {
        for (;;) {
            lcm_eventlog_event_t *ev = lcm_eventlog_read_next_event(log_);
            if (!ev)
                return false;
            if (strcmp(ev->channel, "CONTACTD_RESIDUAL") != 0) {
                lcm_eventlog_free_event(ev);
                continue;
            }
            contactd_residual_t r;
            if (contactd_residual_t_decode(ev->data, 0, (int)ev->datalen, &r) < 0) {
                lcm_eventlog_free_event(ev);
                fail(path_ + ": a CONTACTD_RESIDUAL message does not decode");
            }
            fill(r, s);
            contactd_residual_t_decode_cleanup(&r);
            lcm_eventlog_free_event(ev);
            return true;
        }
    }

  private:
    void fill(const contactd_residual_t &r, Sample &s)
    {
        const int n = cd_model_joint_count(m_), ns = cd_model_sensor_count(m_);
        if (map_j_.empty()) {
            if (r.njoints != n || r.nsensors != ns)
                fail(path_ + ": the log has " + std::to_string(r.njoints) + " joints and " +
                     std::to_string(r.nsensors) + " sensors, the configuration " + std::to_string(n) + " and " +
                     std::to_string(ns));
            for (int j = 0; j < n; j++) {
                int k = -1;
                for (int i = 0; i < r.njoints; i++)
                    if (strcmp(r.joint_names[i], cd_model_joint_name(m_, j)) == 0)
                        k = i;
                if (k < 0)
                    fail(path_ + ": joint '" + cd_model_joint_name(m_, j) + "' is not in the log");
                map_j_.push_back(k);
            }
            for (int c = 0; c < ns; c++) {
                int k = -1;
                for (int i = 0; i < r.nsensors; i++)
                    if (strcmp(r.sensor_names[i], cd_model_sensor_name(m_, c)) == 0)
                        k = i;
                if (k < 0)
                    fail(path_ + ": sensor '" + cd_model_sensor_name(m_, c) + "' is not in the log");
                map_s_.push_back(k);
            }
        }
        if (s.in.joints() != n)
            s.in = cd::StepInput(n);   // sized once
        memset(s.in.wrench, 0, sizeof s.in.wrench);
        s.valid = r.state == CONTACTD_STATUS_T_STATE_RUNNING && r.dt > 0;
        s.tick = (long)r.tick;
        for (int j = 0; j < n; j++) {
            int k = map_j_[j];
            s.in.q[j] = r.q[k];
            s.in.qd[j] = r.qd[k];
            s.in.tau[j] = r.tau[k];
            s.valid = s.valid && r.joint_valid[k];
        }
        for (int c = 0; c < ns; c++) {
            int k = map_s_[c];
            for (int i = 0; i < 6; i++)
                s.in.wrench[c][i] = r.measured[k][i];
            s.valid = s.valid && r.sensor_valid[k];
        }
        s.in.dt = r.dt > 0 ? r.dt : 1.0 / cd_model_rate_hz(m_);
    }
    std::string path_;
    const cd_model *m_;
    lcm_eventlog_t *log_ = nullptr;
    std::vector<int> map_j_, map_s_;
};

// The detector of the configuration, force channel alone at level T, on a
// series v from rest: does it fire? (core/detect.hpp)
struct Detector {
    int kind;   // 0 debounce, 1 cusum
    int on_ticks;
    double h, step;
    bool fires(const std::vector<float> &v, double T) const
    {
        if (kind == 1) {
            double g = 0;
            for (float x : v) {
                double r = x / T, inc = (r < 1 + step ? r : 1 + step) - 1;
                g = g + inc > 0 ? g + inc : 0;
                if (g >= h)
                    return true;
            }
            return false;
        }
        int run = 0;
        for (float x : v) {
            run = x > T ? run + 1 : 0;
            if (run >= on_ticks)
                return true;
        }
        return false;
    }
    // The largest level at which it still fires on v (0 when it never does).
    double fire_level(const std::vector<float> &v) const
    {
        double hi = 0;
        for (float x : v)
            hi = std::max(hi, (double)x);
        if (!(hi > 0) || !fires(v, hi * 1e-9))
            return 0;
        double lo = hi * 1e-9;
        for (int it = 0; it < 50 && hi - lo > 1e-6 * hi; it++) {
            double mid = 0.5 * (lo + hi);
            (fires(v, mid) ? lo : hi) = mid;
        }
        return lo;
    }
    // Ticks from a step of F at the inputs until the detector fires at level
    // T (-1: not within 2000 ticks), through the detection path's own
    // dynamics (core/observer.cpp): the median of three samples, the
    // velocity-matching filter (b, a), the residual's a r + (1 − a) e; the
    // step acts on the momentum from the tick after its onset.
    const double *vb = nullptr, *va = nullptr;
    long latency(double F, double a, double T) const
    {
        std::vector<float> v;
        double u1 = 0, u2 = 0, s1 = 0, s2 = 0, r = 0;
        for (int k = 1; k <= 2000; k++) {
            const double u = 1, med = std::max(std::min(u, u1), std::min(std::max(u, u1), u2));
            u2 = u1;
            u1 = u;
            const double y = vb[0] * med + s1;
            s1 = vb[1] * med - va[0] * y + s2;
            s2 = vb[2] * med - va[1] * y;
            r = a * r + (1 - a) * y;
            v.push_back((float)(F * r));
            if (fires(v, T))
                return k;
        }
        return -1;
    }
};

// Gumbel law of block maxima, fitted to their upper half on a probability
// plot: the sorted maxima against −ln(−ln p) at Gringorten's plotting
// positions p_i = (i − 0.44)/(n + 0.12) are a straight line of slope β and
// intercept μ for a Gumbel law; the upper half decides, since the tail is
// what false alarms come from (bursts of model error make the bulk narrower
// than the tail, and a moment fit of the whole sample too wide there).
struct Gumbel {
    double mu = 0, beta = 0;
    static Gumbel fit(std::vector<double> x)
    {
        Gumbel g;
        const size_t n = x.size();
        if (n < 4)
            return g;
        std::sort(x.begin(), x.end());
        double sy = 0, sx = 0, syy = 0, sxy = 0;
        int k = 0;
        for (size_t i = n / 2; i < n; i++) {
            const double p = (i + 1 - 0.44) / (n + 0.12), y = -std::log(-std::log(p));
            sy += y;
            sx += x[i];
            syy += y * y;
            sxy += x[i] * y;
            k++;
        }
        const double den = k * syy - sy * sy;
        if (!(den > 0))
            return g;
        g.beta = (k * sxy - sy * sx) / den;
        g.mu = (sx - g.beta * sy) / k;
        if (!(g.beta > 0))
            g.beta = 0;
        return g;
    }
    double exceed(double T) const  // P(block max > T)
    {
        if (!(beta > 0))
            return T < mu ? 1 : 0;
        return -std::expm1(-std::exp(-(T - mu) / beta));
    }
    double level(double p) const  // the T with P(block max > T) = p
    {
        if (!(beta > 0))
            return mu;
        return mu - beta * std::log(-std::log1p(-p));
    }
};

struct Channel {
    std::vector<float> block;       // this block's series
    std::vector<double> maxima;     // fire levels per block
    double largest = 0;             // largest value seen (any tick)
    Gumbel g;
};

struct SegStats {
    Channel f, m;
    double noise_sq = 0;            // force around its moving mean, summed squares
    long noise_n = 0;
    double id_f = 0, id_m = 0;      // identification maxima
    double mu_det = 0;              // |axis moment| maximum (1-axis sensors), detection
    std::vector<double> ring;       // moving mean of the detection force
    double ring_sum = 0;
    size_t ring_pos = 0;
};

struct Analysis {
    double K;
    std::vector<SegStats> seg;
    std::vector<double> joint_max;  // identification |r_j| maxima
    double duration_s = 0;          // valid time analysed
    long blocks = 0;
};

// The segment whose wrench segment t is judged on: the 6-axis root of its
// region when that region has 1-axis members (the region's wrench,
// core/isolation.hpp), else t itself; -1 for a 1-axis sensor with no 6-axis
// sensor above it (axis moment only).
std::vector<int> judged_on(const cd_model *m)
{
    const int ns = cd_model_sensor_count(m);
    std::vector<int> root(ns, -1);
    for (int s = 0; s < ns; s++) {
        int a = s;
        while (a >= 0 && cd_model_sensor_dof(m, a) != 6)
            a = cd_model_sensor_parent(m, a);
        root[s] = a;
    }
    std::vector<int> out(ns);
    for (int s = 0; s < ns; s++) {
        bool has1 = false;
        for (int c = 0; c < ns; c++)
            if (c != s && root[c] == root[s] && root[s] >= 0)
                has1 = true;
        out[s] = root[s] >= 0 && has1 ? root[s] : (root[s] >= 0 ? s : -1);
    }
    return out;
}

void no_detection(cd_ws *ws, int ns)
{
    for (int s = 0; s < ns; s++)
        cd_ws_set_contact_thresholds(ws, s, 1e12, 1e11, 1e12, 1e11);
}

Analysis analyse(const cd_model *m, const std::string &lcm, double K, double block_s, const std::vector<Detector> &det)
{
    const int ns = cd_model_sensor_count(m), n = cd_model_joint_count(m);
    const double rate = cd_model_rate_hz(m);
    const long per_block = std::max(1L, (long)std::lround(block_s * rate));
    const long skip = (long)std::lround(0.1 * rate);  // the observer's start
    const size_t ring_len = (size_t)std::max(1L, (long)std::lround(0.05 * rate));
    Analysis A;
    A.K = K;
    A.seg.resize(ns);
    A.joint_max.assign(n, 0);
    for (auto &s : A.seg)
        s.ring.assign(ring_len, 0);
    cd_ws *ws = cd_ws_new(m);
    if (!ws || cd_ws_set_detect_gain(ws, K))
        fail("cannot set up a workspace");
    no_detection(ws, ns);
    const std::vector<int> judge = judged_on(m);
    Reader rd(lcm, m);
    Sample smp;
    cd::StepOutput o(m);
    long since = 0, inblock = 0;
    auto close_block = [&]() {
        if (inblock == per_block)
            for (size_t t = 0; t < A.seg.size(); t++) {
                SegStats &s = A.seg[t];
                s.f.maxima.push_back(det[t].fire_level(s.f.block));
                s.m.maxima.push_back(det[t].fire_level(s.m.block));
            }
        if (inblock == per_block)
            A.blocks++;
        for (auto &s : A.seg) {
            s.f.block.clear();
            s.m.block.clear();
        }
        inblock = 0;
    };
    while (rd.next(smp)) {
        if (!smp.valid) {
            cd_observer_reset(ws);
            since = 0;
            close_block();
            continue;
        }
        if (cd_step(m, ws, &smp.in, &o))
            fail(lcm + ": tick " + std::to_string(smp.tick) + ": the core refused the logged inputs");
        if (++since <= skip)
            continue;
        A.duration_s += smp.in.dt;
        for (int t = 0; t < ns; t++) {
            SegStats &S = A.seg[t];
            const cd_contact &c = o.contacts.contact[t];
            double fd, md;
            if (judge[t] < 0) {
                fd = 0;
                md = std::fabs(c.axis_moment_detect);
            } else {
                const double *w = o.contacts.contact[judge[t]].wrench_detect;
                const double *p = o.sensor_p[t];
                double f[3] = {w[0], w[1], w[2]};
                double mo[3] = {w[3] - (p[1] * f[2] - p[2] * f[1]), w[4] - (p[2] * f[0] - p[0] * f[2]),
                                w[5] - (p[0] * f[1] - p[1] * f[0])};
                fd = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
                md = std::sqrt(mo[0] * mo[0] + mo[1] * mo[1] + mo[2] * mo[2]);
            }
            S.f.block.push_back((float)fd);
            S.m.block.push_back((float)md);
            S.f.largest = std::max(S.f.largest, fd);
            S.m.largest = std::max(S.m.largest, md);
            // Noise: the detection force around its moving mean.
            S.ring_sum += fd - S.ring[S.ring_pos];
            S.ring[S.ring_pos] = fd;
            S.ring_pos = (S.ring_pos + 1) % S.ring.size();
            if (since > skip + (long)S.ring.size()) {
                double d = fd - S.ring_sum / S.ring.size();
                S.noise_sq += d * d;
                S.noise_n++;
            }
            S.id_f = std::max(S.id_f, c.force_norm);
            S.id_m = std::max(S.id_m, c.moment_sensor_norm);
            S.mu_det = std::max(S.mu_det, std::fabs(c.axis_moment_detect));
        }
        for (int j = 0; j < n; j++)
            A.joint_max[j] = std::max(A.joint_max[j], std::fabs(o.r_joint[j]));
        if (++inblock == per_block)
            close_block();
    }
    close_block();
    cd_ws_free(ws);
    for (auto &s : A.seg) {
        s.f.g = Gumbel::fit(s.f.maxima);
        s.m.g = Gumbel::fit(s.m.maxima);
    }
    if (A.blocks < 2)
        fail(lcm + ": less than two blocks of valid free motion (need 2 x " + std::to_string(block_s) + " s)");
    return A;
}

struct SegProposal {
    double force_on, moment_on, axis_on;
    double rate_force, rate_moment;   // predicted false alarms per hour, each channel
    double noise_force, noise_moment;
    std::vector<long> latency;         // predicted, per size
};

struct Proposal {
    double K;
    std::vector<SegProposal> seg;
    std::vector<double> joints;
    double worst20 = 0;
};

double channel_level(const Channel &c, double p_block, double margin)
{
    double largest = 0;
    for (double v : c.maxima)
        largest = std::max(largest, v);
    double T = c.g.level(p_block);
    return std::max(T, margin * largest);
}

Proposal propose(const cd_model *m, const Analysis &A, const std::vector<Detector> &det, double rate_per_hour, double block_s,
                 double margin, const std::vector<double> &sizes)
{
    const int ns = cd_model_sensor_count(m);
    Proposal P;
    P.K = A.K;
    const double p_block = 0.5 * rate_per_hour * block_s / 3600.0;
    const double a = std::exp(-A.K / cd_model_rate_hz(m));
    const std::vector<int> judge = judged_on(m);
    for (int s = 0; s < ns; s++) {
        const SegStats &S = A.seg[s];
        SegProposal q;
        q.force_on = judge[s] < 0 ? 1e9 : std::max(channel_level(S.f, p_block, margin), 0.5);
        q.moment_on = std::max(channel_level(S.m, p_block, margin), 0.05);
        q.rate_force = judge[s] < 0 ? 0 : S.f.g.exceed(q.force_on) * 3600.0 / block_s;
        q.rate_moment = S.m.g.exceed(q.moment_on) * 3600.0 / block_s;
        q.axis_on = std::max(margin * S.mu_det, 0.05);
        q.noise_force = std::max(margin * S.id_f, 0.1);
        q.noise_moment = std::max(margin * S.id_m, 0.02);
        for (double F : sizes) {
            long k = judge[s] < 0 ? -1 : det[s].latency(F, a, q.force_on);
            q.latency.push_back(k);
        }
        for (size_t i = 0; i < sizes.size(); i++)
            if (std::fabs(sizes[i] - 20) < 1e-9 && judge[s] >= 0)
                P.worst20 = std::max(P.worst20, q.latency[i] < 0 ? 1e9 : (double)q.latency[i]);
        P.seg.push_back(q);
    }
    for (double v : A.joint_max)
        P.joints.push_back(std::max(margin * v, 0.05));
    return P;
}

// Onset ticks of the truth's contacts, by name: (first tick, segment, |f| at
// the end of its rise).
struct TrueContact {
    std::string name, segment;
    long onset = -1, last = -1;
    double force = 0;
};

std::vector<TrueContact> read_truth(const std::string &path)
{
    char why[512];
    FILE *f = cd_open_regular(path.c_str(), CD_CAP_LOG, "the truth file", why, sizeof why);
    if (!f)
        fail(why);
    std::map<std::string, TrueContact> by;
    std::vector<std::string> order;
    char *line = nullptr;
    size_t cap = 0;
    while (getline(&line, &cap, f) > 0) {
        const char *k = strstr(line, "{\"k\":");
        if (!k)
            continue;
        long tick = atol(k + 5);
        for (const char *p = strstr(line, "\"contacts\":["); p && (p = strstr(p, "{\"name\":\""));) {
            p += 9;
            const char *e = strchr(p, '"');
            if (!e)
                break;
            std::string name(p, e);
            const char *sg = strstr(e, "\"segment\":");
            std::string seg;
            if (sg && sg[10] == '"') {
                const char *se = strchr(sg + 11, '"');
                seg.assign(sg + 11, se);
            }
            const char *fb = strstr(e, "\"force_base\":[");
            double fx = 0, fy = 0, fz = 0;
            if (fb)
                sscanf(fb + 14, "%lf,%lf,%lf", &fx, &fy, &fz);
            TrueContact &c = by[name];
            if (c.onset < 0) {
                c.name = name;
                c.segment = seg;
                c.onset = tick;
                order.push_back(name);
            }
            c.last = tick;
            c.force = std::max(c.force, std::sqrt(fx * fx + fy * fy + fz * fz));
            p = e;
        }
    }
    free(line);
    fclose(f);
    std::vector<TrueContact> out;
    for (auto &n : order)
        out.push_back(by[n]);
    return out;
}

struct Measured {
    TrueContact c;
    long latency = -1;
    long predicted = -1;
};

std::vector<Measured> replay_contacts(const cd_model *m, const std::string &lcm, const Proposal &P, const std::vector<Detector> &det,
                                      const std::vector<TrueContact> &truth)
{
    const int ns = cd_model_sensor_count(m);
    cd_ws *ws = cd_ws_new(m);
    if (!ws || cd_ws_set_detect_gain(ws, P.K))
        fail("cannot set up a workspace");
    for (int s = 0; s < ns; s++)
        cd_ws_set_contact_thresholds(ws, s, P.seg[s].force_on, 0.6 * P.seg[s].force_on, P.seg[s].moment_on,
                                     0.6 * P.seg[s].moment_on);
    std::vector<Measured> out;
    for (auto &c : truth)
        out.push_back({c, -1, -1});
    const double a = std::exp(-P.K / cd_model_rate_hz(m));
    for (auto &r : out) {
        int s = -1;
        for (int g = 0; g < ns; g++)
            if (r.c.segment == cd_model_segment_name(m, g))
                s = g;
        if (s >= 0) {
            r.predicted = det[s].latency(r.c.force, a, P.seg[s].force_on);
        }
    }
    Reader rd(lcm, m);
    Sample smp;
    cd::StepOutput o(m);
    while (rd.next(smp)) {
        if (!smp.valid) {
            cd_observer_reset(ws);
            continue;
        }
        if (cd_step(m, ws, &smp.in, &o))
            fail(lcm + ": the core refused the logged inputs");
        for (int e = 0; e < o.contacts.nevents; e++) {
            const cd_contact_event &E = o.contacts.event[e];
            if (E.kind != CD_CONTACT_EVENT_DETECT)
                continue;
            for (auto &r : out)
                if (r.latency < 0 && r.c.segment == cd_model_segment_name(m, E.segment) && smp.tick >= r.c.onset &&
                    smp.tick <= r.c.last)
                    r.latency = smp.tick - r.c.onset;
        }
    }
    cd_ws_free(ws);
    return out;
}

void write_svg(const std::string &path, const cd_model *m, const Proposal &P, const Analysis &A,
               const std::vector<double> &sizes, double block_s)
{
    FILE *f = fopen(path.c_str(), "w");
    if (!f)
        fail(path + ": cannot write: " + strerror(errno));
    const int ns = cd_model_sensor_count(m);
    const char *colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"960\" height=\"420\" font-family=\"sans-serif\" "
               "font-size=\"12\">\n<rect width=\"960\" height=\"420\" fill=\"white\"/>\n");
    // Left: latency (ticks) against step size, log-x.
    const double x0 = 60, y0 = 360, w = 380, h = 300;
    double lmax = 1;
    for (auto &q : P.seg)
        for (long v : q.latency)
            lmax = std::max(lmax, (double)v);
    auto X = [&](double F) { return x0 + w * std::log(F / sizes.front()) / std::log(sizes.back() / sizes.front()); };
    auto Y = [&](double v) { return y0 - h * v / lmax; };
    fprintf(f, "<text x=\"%g\" y=\"40\">predicted detection latency (ticks of %.0f us), K = %g/s</text>\n", x0,
            1e6 / cd_model_rate_hz(m), P.K);
    fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"black\"/>\n", x0, y0, x0 + w, y0);
    fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"black\"/>\n", x0, y0, x0, y0 - h);
    for (double F : sizes)
        fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%g N</text>\n", X(F), y0 + 16, F);
    for (int k = 0; k <= 4; k++)
        fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"end\">%.0f</text>\n", x0 - 4, Y(lmax * k / 4) + 4,
                lmax * k / 4);
    for (int s = 0; s < ns; s++) {
        std::string pts;
        for (size_t i = 0; i < sizes.size(); i++)
            if (P.seg[s].latency[i] >= 0)
                pts += std::to_string(X(sizes[i])) + "," + std::to_string(Y((double)P.seg[s].latency[i])) + " ";
        fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\" points=\"%s\"/>\n", colours[s % 8],
                pts.c_str());
        fprintf(f, "<text x=\"%g\" y=\"%g\" fill=\"%s\">%s</text>\n", x0 + w - 90, y0 - h + 16 * s, colours[s % 8],
                cd_model_segment_name(m, s));
    }
    // Right: predicted false alarms per hour against the force level, log-y.
    const double u0 = 540, v0 = 360;
    fprintf(f, "<text x=\"%g\" y=\"40\">predicted false alarms per hour, force channel</text>\n", u0);
    fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"black\"/>\n", u0, v0, u0 + w, v0);
    fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"black\"/>\n", u0, v0, u0, v0 - h);
    double tmax = 0;
    for (auto &q : P.seg)
        if (q.force_on < 1e8)
            tmax = std::max(tmax, 1.5 * q.force_on);
    if (!(tmax > 0))
        tmax = 1;
    auto U = [&](double T) { return u0 + w * T / tmax; };
    auto V = [&](double r) { return v0 - h * (std::log10(std::max(r, 1e-6)) + 6) / 10; };  // 1e-6 .. 1e4 per hour
    for (int e = -6; e <= 4; e += 2)
        fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"end\">1e%d</text>\n", u0 - 4, V(std::pow(10, e)) + 4, e);
    for (int k = 0; k <= 4; k++)
        fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%.1f N</text>\n", U(tmax * k / 4), v0 + 16,
                tmax * k / 4);
    for (int s = 0; s < ns; s++) {
        if (P.seg[s].force_on >= 1e8)
            continue;
        std::string pts;
        for (int i = 0; i <= 60; i++) {
            double T = tmax * i / 60;
            pts += std::to_string(U(T)) + "," +
                   std::to_string(V(A.seg[s].f.g.exceed(T) * 3600.0 / block_s)) + " ";
        }
        fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\" points=\"%s\"/>\n", colours[s % 8],
                pts.c_str());
        fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" stroke-dasharray=\"4\"/>\n",
                U(P.seg[s].force_on), v0, U(P.seg[s].force_on), v0 - h, colours[s % 8]);
    }
    fprintf(f, "</svg>\n");
    fclose(f);
}

int mkdirs(const std::string &d)
{
    for (size_t i = 1; i <= d.size(); i++)
        if (i == d.size() || d[i] == '/') {
            std::string p = d.substr(0, i);
            if (mkdir(p.c_str(), 0755) && errno != EEXIST)
                return -errno;
        }
    return 0;
}

void usage(FILE *f)
{
    fprintf(f, "usage: contactd-tune --config RIG.yaml --free FREE.{lcm,log} [--rate PER_HOUR] [--gains K,..]\n"
               "                     [--sizes F,..] [--block S] [--margin M] [--contacts LOG --truth TRUTH.jsonl]\n"
               "                     [--out DIR]\n");
}

} // namespace

int main(int argc, char **argv)
{
    std::string config, free_log, contacts, truth, out = "build/tune";
    double rate = 0.01, block_s = 1.0, margin = 1.25;
    std::vector<double> gains = {250, 500, 1000, 2000}, sizes = {5, 10, 20, 50, 100};
    try {
        for (int i = 1; i < argc; i++) {
            std::string a = argv[i];
            auto val = [&]() -> const char * {
                if (i + 1 >= argc)
                    fail(a + ": missing value");
                return argv[++i];
            };
            if (a == "--config")
                config = val();
            else if (a == "--free")
                free_log = val();
            else if (a == "--contacts")
                contacts = val();
            else if (a == "--truth")
                truth = val();
            else if (a == "--out")
                out = val();
            else if (a == "--rate")
                rate = parse_list("--rate", val())[0];
            else if (a == "--block")
                block_s = parse_list("--block", val())[0];
            else if (a == "--margin")
                margin = parse_list("--margin", val())[0];
            else if (a == "--gains")
                gains = parse_list("--gains", val());
            else if (a == "--sizes")
                sizes = parse_list("--sizes", val());
            else if (a == "-h" || a == "--help") {
                usage(stdout);
                return 0;
            } else {
                usage(stderr);
                fail("unknown argument '" + a + "'");
            }
        }
        if (config.empty() || free_log.empty()) {
            usage(stderr);
            fail("--config and --free are required");
        }
        if (contacts.empty() != truth.empty())
            fail("--contacts and --truth go together");
        std::sort(sizes.begin(), sizes.end());
        if (int e = mkdirs(out))
            fail(out + ": " + strerror(-e));
        cd_model *m = nullptr;
        char err[1024];
        if (cd_model_load(config.c_str(), &m, err, sizeof err))
            fail(err);
        const int ns = cd_model_sensor_count(m), n = cd_model_joint_count(m);
        // Each segment's detector as configured, and the detection path's filter.
        double vb[3], va[2];
        cd_model_velocity_filter(m, vb, va);
        std::vector<Detector> det(ns);
        for (int s = 0; s < ns; s++) {
            int kind, on_ticks;
            double h, step;
            cd_model_segment_detector(m, s, &kind, &on_ticks, &h, &step);
            det[s] = Detector{kind == CD_DETECTOR_CUSUM, on_ticks, h, step, vb, va};
        }
        std::string free_lcm = ends_with(free_log, ".lcm") ? free_log : to_lcm(argv[0], config, free_log, out, "free");
        std::vector<Analysis> runs;
        std::vector<Proposal> props;
        for (double K : gains) {
            runs.push_back(analyse(m, free_lcm, K, block_s, det));
            props.push_back(propose(m, runs.back(), det, rate, block_s, margin, sizes));
        }
        size_t best = 0;
        for (size_t i = 1; i < props.size(); i++)
            if (props[i].worst20 < props[best].worst20)
                best = i;
        const Proposal &P = props[best];
        const Analysis &A = runs[best];

        printf("contactd-tune: %s, free motion %s: %.1f s analysed in %ld blocks of %g s; target %g false alarms/h\n",
               config.c_str(), free_log.c_str(), A.duration_s, A.blocks, block_s, rate);
        printf("  detection gain: predicted latency of a 20 N step on the slowest segment:");
        for (size_t i = 0; i < props.size(); i++)
            printf(" %g/s %g", props[i].K, props[i].worst20 >= 1e9 ? NAN : props[i].worst20);
        printf(" ticks -> %g/s\n", P.K);
        printf("  %-8s %9s %9s %9s %9s %9s %11s  %s\n", "segment", "noise N", "model N", "force_on", "moment_on",
               "axis_on", "FA/h pred.", "latency (ticks) at");
        printf("  %-8s %9s %9s %9s %9s %9s %11s ", "", "", "", "N", "N m", "N m", "");
        for (double F : sizes)
            printf(" %5gN", F);
        printf("\n");
        for (int s = 0; s < ns; s++) {
            const SegStats &S = A.seg[s];
            const SegProposal &q = P.seg[s];
            double noise = S.noise_n ? std::sqrt(S.noise_sq / S.noise_n) : 0;
            printf("  %-8s %9.3f %9.3f %9.2f %9.3f %9.3f %11.2e ", cd_model_segment_name(m, s), noise, S.id_f,
                   q.force_on >= 1e8 ? NAN : q.force_on, q.moment_on,
                   cd_model_sensor_dof(m, s) == 1 ? q.axis_on : NAN, q.rate_force + q.rate_moment);
            for (long v : q.latency)
                printf(" %6ld", v);
            printf("\n");
        }
        printf("  joints (check tolerance, N m):");
        for (double v : P.joints)
            printf(" %.2f", v);
        printf("\n");

        std::vector<Measured> meas;
        if (!contacts.empty()) {
            std::string clcm = ends_with(contacts, ".lcm") ? contacts : to_lcm(argv[0], config, contacts, out, "contacts");
            meas = replay_contacts(m, clcm, P, det, read_truth(truth));
            printf("  contacts replayed with the proposal: measured / predicted latency (ticks)\n");
            for (auto &r : meas)
                printf("    %-20s %-8s %6.1f N  %5ld / %ld\n", r.c.name.c_str(), r.c.segment.c_str(), r.c.force,
                       r.latency, r.predicted);
        }

        // proposal.yaml
        std::string yp = out + "/proposal.yaml";
        FILE *y = fopen(yp.c_str(), "w");
        if (!y)
            fail(yp + ": cannot write");
        fprintf(y, "# contactd-tune proposal for %s from %s (%.1f s of free motion), target %g false alarms/h.\n",
                config.c_str(), free_log.c_str(), A.duration_s, rate);
        fprintf(y, "observer:\n  detect_gain: %g\ncontact:\n  segments:\n", P.K);
        for (int s = 0; s < ns; s++) {
            const SegProposal &q = P.seg[s];
            fprintf(y, "    %s: {", cd_model_segment_name(m, s));
            if (q.force_on < 1e8)
                fprintf(y, "force_on: %.3g, force_off: %.3g, ", q.force_on, 0.6 * q.force_on);
            fprintf(y, "moment_on: %.3g, moment_off: %.3g, ", q.moment_on, 0.6 * q.moment_on);
            if (cd_model_sensor_dof(m, s) == 1)
                fprintf(y, "axis_on: %.3g, axis_off: %.3g, ", q.axis_on, 0.6 * q.axis_on);
            fprintf(y, "noise_force: %.3g, noise_moment: %.3g}\n", q.noise_force, q.noise_moment);
        }
        fprintf(y, "  joints:\n");
        for (int j = 0; j < n; j++)
            fprintf(y, "    %s: %.3g\n", cd_model_joint_name(m, j), P.joints[j]);
        fclose(y);

        // tune.json
        std::string jp = out + "/tune.json";
        FILE *jf = fopen(jp.c_str(), "w");
        if (!jf)
            fail(jp + ": cannot write");
        fprintf(jf, "{\"config\":\"%s\",\"free\":\"%s\",\"seconds\":%.3f,\"blocks\":%ld,\"block_s\":%g,\"target_per_hour\":%g,"
                    "\"margin\":%g,\"sizes\":[",
                config.c_str(), free_log.c_str(), A.duration_s, A.blocks, block_s, rate, margin);
        for (size_t i = 0; i < sizes.size(); i++)
            fprintf(jf, "%s%g", i ? "," : "", sizes[i]);
        fprintf(jf, "],\"chosen_gain\":%g,\"gains\":[", P.K);
        for (size_t g = 0; g < props.size(); g++) {
            fprintf(jf, "%s{\"K\":%g,\"worst_latency_20N\":%g,\"segments\":{", g ? "," : "", props[g].K,
                    props[g].worst20 >= 1e9 ? -1.0 : props[g].worst20);
            for (int s = 0; s < ns; s++) {
                const SegStats &S = runs[g].seg[s];
                const SegProposal &q = props[g].seg[s];
                fprintf(jf, "%s\"%s\":{\"noise_force\":%.6g,\"largest_force\":%.6g,\"largest_moment\":%.6g,"
                            "\"id_force_max\":%.6g,\"id_moment_max\":%.6g,\"gumbel_force\":[%.6g,%.6g],"
                            "\"gumbel_moment\":[%.6g,%.6g],\"force_on\":%.6g,\"moment_on\":%.6g,\"axis_on\":%.6g,"
                            "\"predicted_per_hour\":%.6g,\"force_block_maxima\":[",
                        s ? "," : "", cd_model_segment_name(m, s), S.noise_n ? std::sqrt(S.noise_sq / S.noise_n) : 0,
                        S.f.largest, S.m.largest, S.id_f, S.id_m, S.f.g.mu, S.f.g.beta, S.m.g.mu, S.m.g.beta,
                        q.force_on >= 1e8 ? -1.0 : q.force_on, q.moment_on, q.axis_on, q.rate_force + q.rate_moment);
                for (size_t i = 0; i < S.f.maxima.size(); i++)
                    fprintf(jf, "%s%.6g", i ? "," : "", S.f.maxima[i]);
                fprintf(jf, "],\"latency_ticks\":[");
                for (size_t i = 0; i < q.latency.size(); i++)
                    fprintf(jf, "%s%ld", i ? "," : "", q.latency[i]);
                fprintf(jf, "]}");
            }
            fprintf(jf, "}}");
        }
        fprintf(jf, "],\"joints\":[");
        for (int j = 0; j < n; j++)
            fprintf(jf, "%s%.6g", j ? "," : "", P.joints[j]);
        fprintf(jf, "],\"contacts\":[");
        for (size_t i = 0; i < meas.size(); i++)
            fprintf(jf, "%s{\"name\":\"%s\",\"segment\":\"%s\",\"force\":%.4f,\"onset_tick\":%ld,\"latency\":%ld,"
                        "\"predicted\":%ld}",
                    i ? "," : "", meas[i].c.name.c_str(), meas[i].c.segment.c_str(), meas[i].c.force, meas[i].c.onset,
                    meas[i].latency, meas[i].predicted);
        fprintf(jf, "]}\n");
        fclose(jf);
        write_svg(out + "/tune.svg", m, P, A, sizes, block_s);
        printf("  written %s, %s, %s/tune.svg\n", yp.c_str(), jp.c_str(), out.c_str());
        cd_model_free(m);
    } catch (const std::exception &e) {
        fprintf(stderr, "contactd-tune: %s\n", e.what());
        return 1;
    }
    return 0;
}
