/*
 * core/contact_check.hpp - the joint-residual cross-check of located contacts.
 *
 * The joint residuals are an independent measurement of the same external
 * forces: a contact of force f at point p loads joint j with
 * τ̂_j = z_j · ((p − o_j) × f) (z_j, o_j the joint's axis and origin; z_j · f
 * for a prismatic joint), zero for joints that do not move its link. The
 * check sums what every known wrench predicts —
 *  - an active, settled, localized contact: its force at its point;
 *  - a segment whose links all hang on the same joints (tool, handle): its
 *    whole wrench at any of its links, active or not (a sub-threshold tool
 *    load is still in the joint residuals);
 * — and compares it with the identification joint residuals r. If every
 * located contact is right, the unexplained part d = r − Σ τ̂ stays within
 *
 *     T_j = joints[j] + Σ_k (|z_j × (p_k − o_j)| · noise_force_k + noise_moment_k)
 *
 * on every joint: the joint residual's own free-motion level (noise and
 * model error, contact.joints) plus the most the located wrenches' own
 * errors (their segments' free-motion levels) can move the prediction, the
 * lever taken at the point (at the sensor origin for a whole-segment
 * wrench). |d_j| > T_j on any joint means the located contacts do not
 * explain the joint residuals — a wrong link along the line of action, a
 * wrong segment, an unseen contact — and every checked contact is flagged
 * JOINT_MISMATCH (the residuals alone cannot tell which one is wrong). The
 * check needs residuals at one bandwidth: give the joints the sensors'
 * identification gains. It is not made (JOINT_CHECKED clear) while an
 * active contact has no known wrench: not settled yet, no point, or only an
 * axis moment. Allocation-free.
 */
#ifndef CONTACTD_CORE_CONTACT_CHECK_HPP
#define CONTACTD_CORE_CONTACT_CHECK_HPP

#include "core/localize.hpp"

namespace cd {
namespace loc {

/* The check for the contacts of *cs (flags, link, point, force, wrench as
 * the step left them) against joint residuals r (n): sets JOINT_CHECKED,
 * JOINT_MISMATCH, last_joint, expected_joint and check_ratio of every
 * checked contact (core/contact.h). Tolerances from m.cfg. scratch:
 * (m.nsegments + 1) × m.njoints doubles (State::scratch). */
void joint_check(const Model &m, const PoseSource &nodes, const double *r, double *scratch, cd_contacts *cs);

} // namespace loc
} // namespace cd

#endif
