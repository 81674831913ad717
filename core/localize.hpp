/*
 * core/localize.hpp - contacts from residuals: isolation, detection,
 * localization on the segment's collision geometry, and the joint-residual
 * check. The answers for each kind of wrench are listed in core/contact.h.
 *
 * Model: immutable, built at load time from the robot model (build() from a
 * plain description, or build_from_model() from a cd_model). State: a plain
 * struct inside the workspace. step() and localize() allocate nothing, lock
 * nothing and print nothing.
 */
#ifndef CONTACTD_CORE_LOCALIZE_HPP
#define CONTACTD_CORE_LOCALIZE_HPP

#include <cstddef>
#include <vector>

#include "core/contact.h"
#include "core/contact_config.h"
#include "core/detect.hpp"
#include "core/geometry.hpp"
#include "core/isolation.hpp"
#include "core/spatial.hpp"

struct cd_model;

namespace cd {
namespace loc {

/* Poses of the model's nodes (moving frames) in the base frame, read in
 * place from any array whose elements hold a cd::Pose at a fixed stride
 * (the workspace's node states, or a plain Pose array). */
struct PoseSource {
    const unsigned char *base;
    size_t stride;
    const Pose &operator[](int k) const
    {
        return *reinterpret_cast<const Pose *>(base + (size_t)k * stride);
    }
    static PoseSource of(const Pose *p) { return {reinterpret_cast<const unsigned char *>(p), sizeof(Pose)}; }
};

/* What localization needs from a robot model; arrays indexed as named.
 * Nodes are the moving frames (node_parent[k] < k, node 0 the fixed root);
 * every link is rigidly attached to one node. Segment s is sensor s. */
struct Desc {
    int nnodes;
    const int *node_parent;     /* -1 for the root */
    int nlinks;
    const int *link_node;       /* node each link is fixed to */
    const Pose *link_in_node;   /* link frame in that node's frame */
    const int *link_segment;    /* segment of each link, -1 for none */
    int nsegments;
    const int *seg_parent;      /* nearest proximal sensor, -1 for none */
    const int *seg_dof;         /* 6 (F/T) or 1 (torque) */
    const int *seg_node;        /* the sensor's node: its frame is the sensor frame */
    const Vec3 *seg_axis;       /* 1-axis sensors' unit axis in the sensor frame (may be NULL
                                   when every sensor is 6-axis) */
    int nshapes;
    const cd_shape *shapes;
    int njoints;
    const int *joint_node;      /* node moved by joint j */
    const Vec3 *joint_axis;     /* unit axis in that node's frame */
    const int *joint_prismatic; /* 1 prismatic, 0 revolute */
};

/* A link carrying shapes, with its bounding sphere (link frame). */
struct LinkGeo {
    int link;
    int node;
    Pose in_node;
    int first_shape, nshapes;  /* into Model::shapes */
    Vec3 center;
    double radius;
};

/* Shapes per segment are bounded so the step's interval buffer is fixed. */
constexpr int kMaxSegmentShapes = 256;

struct Model {
    cd_contact_config cfg;
    int nnodes = 0, nlinks = 0, nsegments = 0, njoints = 0;
    std::vector<int> node_parent;
    std::vector<int> link_node;
    std::vector<Pose> link_in_node;
    std::vector<int> link_segment;
    std::vector<int> seg_parent, seg_dof, seg_node;
    std::vector<Vec3> seg_axis;        /* 1-axis sensors' axis, sensor frame */
    /* Ticks after detection by which the identification estimate counts as
     * settled at the latest: the time its step response takes to reach
     * settle_fraction, ln(1/(1 − settle_fraction))/(K Δt) at the segment's
     * sensor gain (a ramp never reaches the share, but by then its line of
     * action is right). 0: the share alone decides. */
    std::vector<long> seg_settle_ticks;
    iso::Regions regions;              /* what each segment can know (isolation.hpp) */
    std::vector<geom::Shape> shapes;   /* grouped by link */
    std::vector<LinkGeo> links;        /* links with shapes, grouped by segment */
    std::vector<int> seg_first, seg_count; /* range of `links` per segment */
    /* A link standing for the whole segment in the joint check when its
     * contact has no point: every link of the segment is moved by the same
     * joints (true for a tool or handle); -1 when they differ. */
    std::vector<int> seg_uniform_link;
    std::vector<int> joint_node;
    std::vector<Vec3> joint_axis;
    std::vector<int> joint_prismatic;
    std::vector<unsigned char> joint_moves; /* [j * nlinks + l]: joint j moves link l */
};

/*
 * Build the model. Contract: the description is consistent (indices in
 * range, node_parent[k] < k, shapes valid); cfg has nsegments/njoints equal
 * to the description's. Returns 0, or -EINVAL with a message in err naming
 * the offending shape, link or segment. Load time (allocates).
 */
int build(const Desc &d, const cd_contact_config &cfg, Model *out, char *err, size_t errlen);

/* The same from a loaded cd_model (its internal tree, shapes and its parsed
 * `contact:` configuration). */
int build_from_model(const cd_model &m, Model *out, char *err, size_t errlen);

/* Per-workspace state: detection per segment, the tick counter, and the
 * detection thresholds in force (the configuration's, until changed at run
 * time through cd_ws_set_contact_thresholds). */
struct State {
    det::SegmentState seg[CD_CONTACT_MAX_SEGMENTS];
    uint64_t tick;
    cd_segment_contact_cfg cfg[CD_CONTACT_MAX_SEGMENTS];
    std::vector<double> scratch;   /* the joint check's, (nsegments + 1) × njoints, sized by init() */
};

/* Start a workspace's state: thresholds from the model's configuration,
 * detection reset, the step's scratch sized for the model (allocates: load
 * time). */
void init(State *s, const Model &m);

/* Detection and the tick restart; thresholds are kept. */
void reset(State *s);

/*
 * Localize a single pure force for segment seg from its wrench w ([f; m
 * about the base origin], base frame) at the node poses `nodes`: the first
 * entry (smallest α) of the line of action into the union of the segment's
 * shapes; pushing, pulling, tangential, missing lines, screws and weak
 * forces each get the answer listed in core/contact.h. Fills the
 * localization fields of *c (and wrench, force, moment_along_force, flags
 * LOCALIZED / NOT_PURE_FORCE / NO_FORCE / LINE_MISSES / GRAZING /
 * NO_GEOMETRY; other flags cleared except ACTIVE, kept as given). Thresholds
 * from the segment's configuration. Real-time safe.
 */
void localize(const Model &m, int seg, const double w[6], const PoseSource &nodes, cd_contact *c);

/*
 * One tick: what each segment can know from the sensor residuals (regions,
 * 1-axis attribution, core/isolation.hpp), detection on the detection
 * residuals with events (thresholds from st->cfg), for active segments the
 * wrench and point — from the detection residuals until the identification
 * ones have settled (SETTLING), then from those — and the joint check
 * (core/contact_check.hpp) on the identification joint residuals. Residuals:
 * nsegments × [f; m about the base origin], base frame; joint residuals n.
 * Fills *out completely; increments the tick. Real-time safe.
 */
void step(const Model &m, State *st, const double (*r_sensor_base)[6], const double *r_joint,
          const double (*r_sensor_base_detect)[6], const double *r_joint_detect, const PoseSource &nodes,
          cd_contacts *out);

/* The same with one set of residuals for both detection and identification
 * (a single bandwidth). */
void step(const Model &m, State *st, const double (*r_sensor_base)[6], const double *r_joint,
          const PoseSource &nodes, cd_contacts *out);

/* Joint torques (n) a wrench w ([f; m about base origin]) applied to link
 * `link` produces: z_j·(m − o_j × f) for revolute joints moving the link,
 * z_j·f for prismatic ones, 0 otherwise. */
void joint_torques(const Model &m, const PoseSource &nodes, int link, const double w[6], double *tau);

} // namespace loc
} // namespace cd

#endif
