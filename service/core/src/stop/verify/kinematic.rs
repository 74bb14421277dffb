//! The kinematic pass: joint position range, speed, acceleration and jerk
//! at every point of the stop, each widened by its between-point margin
//! (no dynamics: it runs first, and is cheap).

use super::candidate::Candidate;
use super::points::{Points, refine};
use super::report::{Limit, Verification};
use crate::model::RobotModel;
use crate::stop::between::Margins;
use crate::stop::joint_state::joint_state;
use crate::stop::work;
use ssm_shm_types::{MAX_DOF, TimingPoint};

/// Verify the kinematic limits of `c` at its own refinement level (its
/// margins within [`MARGIN_SHARE`](super::points::MARGIN_SHARE)), also on
/// both sides of each jerk jump. False if the verification ends here (out
/// of budget, or a violation with `early_exit`).
pub(super) fn verify_kinematic_limits(c: &Candidate<'_>, out: &mut Verification) -> bool {
    let (model, path, plan) = (c.model, c.path, c.plan);
    let (k_level, k_margins, k_share) = refine(c.curv, c.dt, |m| kinematic_share(model, m));
    out.level = out.level.max(k_level);
    out.margin_share = out.margin_share.max(k_share);
    let k_pts = Points::new(plan, c.t_ref, c.dt, k_level);
    let cuts = (k_pts.n_sw + 1) as u32;
    if !out.charge(
        c.budget,
        (k_pts.count() as u32 + cuts).saturating_mul(work::KINEMATIC),
        plan.t_star,
    ) {
        return false;
    }
    for k in 0..k_pts.count() {
        let t = k_pts.time(k);
        let tp = plan.eval(t);
        let s = joint_state(path, &tp);
        let (r, joint, lim, scaling) =
            kinematic_ratio(model, &s.q, &s.qd, &s.qdd, &s.qddd, &k_margins);
        for i in 0..model.dof {
            out.joint_util[i] = out.joint_util[i].max(scaling[i]);
        }
        if !out.note(r, joint, lim, t) && c.early_exit {
            return false;
        }
        // Where the jerk jumps (a brake's switches and its end), the
        // interval before ends on the other side: check that one too.
        if k % k_pts.parts == 0 && k > 0 && k_pts.is_jerk_cut(k / k_pts.parts) {
            let (left, right) = plan.jerk_sides(t);
            if left != right {
                // γ̇ and γ̈ are continuous there (at the end both 0).
                let sb = joint_state(
                    path,
                    &TimingPoint {
                        gamma_dddot: left,
                        ..tp
                    },
                );
                let (r, joint, lim, _) =
                    kinematic_ratio(model, &sb.q, &sb.qd, &sb.qdd, &sb.qddd, &k_margins);
                if !out.note(r, joint, lim, t) && c.early_exit {
                    return false;
                }
            }
        }
    }
    true
}

/// Worst kinematic ratio at one point, margins included:
/// `(ratio, joint, limit)`, and per joint the larger of the acceleration
/// and jerk ratios (for the search).
fn kinematic_ratio(
    model: &RobotModel,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
    qddd: &[f64; MAX_DOF],
    m: &Margins,
) -> (f64, usize, Limit, [f64; MAX_DOF]) {
    let l = &model.limits;
    let mut worst = (f64::NEG_INFINITY, 0, Limit::Position);
    let mut scaling = [0.0; MAX_DOF];
    for i in 0..model.dof {
        let half = 0.5 * (l.q_max[i] - l.q_min[i]);
        let centre = 0.5 * (l.q_max[i] + l.q_min[i]);
        let ratios = [
            (
                ((q[i] - centre).abs() + m.position[i]) / half,
                Limit::Position,
            ),
            ((qd[i].abs() + m.speed[i]) / l.qd_max[i], Limit::Speed),
            (
                (qdd[i].abs() + m.acceleration[i]) / l.qdd_max[i],
                Limit::Acceleration,
            ),
            ((qddd[i].abs() + m.jerk[i]) / l.jerk_max[i], Limit::Jerk),
        ];
        for (r, lim) in ratios {
            if r.is_nan() || r > worst.0 {
                worst = (r, i, lim);
            }
        }
        scaling[i] = ratios[2].0.max(ratios[3].0);
    }
    (worst.0, worst.1, worst.2, scaling)
}

/// The largest kinematic margin as a share of its limit.
fn kinematic_share(model: &RobotModel, m: &Margins) -> f64 {
    let l = &model.limits;
    (0..model.dof).fold(0.0_f64, |s, i| {
        let half = 0.5 * (l.q_max[i] - l.q_min[i]);
        s.max(m.position[i] / half)
            .max(m.speed[i] / l.qd_max[i])
            .max(m.acceleration[i] / l.qdd_max[i])
            .max(m.jerk[i] / l.jerk_max[i])
    })
}
