//! The robust torque pass, coarse to fine: a stretch between two
//! evaluated points passes if the larger of their enclosures plus the
//! margin for its length stays within the limit; else it is halved, down
//! to neighbouring points (whose margin was sized by the refinement).
//! Stretches are visited from where the previous candidate peaked, so that
//! an infeasible candidate fails fast.

use super::candidate::Candidate;
use super::points::{MAX_LEVEL, Points};
use super::report::{Limit, Verification};
use crate::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use crate::model::RobotModel;
use crate::stop::between::Margins;
use crate::stop::joint_state::joint_state;
use crate::stop::work;
use ssm_shm_types::MAX_DOF;

/// Points per stretch of the coarse torque pass (a power of two).
const COARSE: usize = 64;

/// Most coarse blocks of a stop (a stop of `t_wc` ≤ 1 s at 1 kHz has at
/// most 16 of `COARSE` setpoint intervals, plus one per switch).
const MAX_BLOCKS: usize = 64;

/// Work list of the coarse-to-fine pass (each halving adds one entry).
const STACK: usize = 2 * (COARSE.trailing_zeros() as usize + MAX_LEVEL as usize) + 4;

/// A stretch of points `(a, b)` and the torque enclosures' magnitudes at
/// its ends.
type Stretch = (usize, usize, [f64; MAX_DOF], [f64; MAX_DOF]);

/// The largest torque margin as a share of its limit.
pub(super) fn torque_share(model: &RobotModel, m: &Margins) -> f64 {
    let l = &model.limits;
    (0..model.dof).fold(0.0_f64, |s, i| s.max(m.torque[i] / l.tau_max[i]))
}

/// Verify the robust torque limits of `c` at the points `pts` (refined to
/// `level`, between-point `margins`), starting at the block where the
/// previous verification peaked (`hot_u`, a share of the stop; updated to
/// where this one peaks).
pub(super) fn verify_torque_limits(
    c: &Candidate<'_>,
    pts: &Points,
    margins: &Margins,
    level: u32,
    dws: &mut DynamicsWorkspace,
    hot_u: &mut f64,
    out: &mut Verification,
) {
    let (bounds, blocks) = blocks(pts, level);
    let hot = if c.early_exit && hot_u.is_finite() {
        ((hot_u.clamp(0.0, 1.0) * blocks as f64) as usize).min(blocks - 1)
    } else {
        0
    };
    let mut pass = TorquePass {
        c,
        pts,
        margins,
        dws,
        stack: [(0usize, 0usize, [0.0f64; MAX_DOF], [0.0f64; MAX_DOF]); STACK],
        last: [None, None],
        best: f64::NEG_INFINITY,
        best_u: f64::NAN,
    };
    for m in 0..blocks {
        // Blocks in the order hot, hot + 1, …, then hot − 1, … down to 0.
        let bi = if m < blocks - hot {
            hot + m
        } else {
            blocks - 1 - m
        };
        if !pass.block(bounds[bi], out) {
            break;
        }
    }
    *hot_u = pass.best_u;
}

/// Blocks of [`COARSE`] setpoint intervals whatever the refinement level,
/// each within one phase of the law (they end at the switches): their
/// `(first, last)` points, and how many.
fn blocks(pts: &Points, level: u32) -> ([(usize, usize); MAX_BLOCKS], usize) {
    let n = pts.count();
    let block = (COARSE << level)
        .max((n - 1).div_ceil(MAX_BLOCKS - 4))
        .min(n - 1)
        .max(1);
    let (hard, n_hard) = pts.hard();
    let mut bounds = [(0usize, 0usize); MAX_BLOCKS];
    let mut blocks = 0;
    for h in 0..n_hard - 1 {
        let (a, b) = (hard[h], hard[h + 1]);
        let mut i = a;
        while i < b && blocks < MAX_BLOCKS {
            // (Never full: at most MAX_BLOCKS − 4 blocks plus one per hard end.)
            let j = (i + block).min(b);
            bounds[blocks] = (i, j);
            blocks += 1;
            i = j;
        }
    }
    if blocks == 0 {
        bounds[0] = (0, n - 1);
        blocks = 1;
    }
    (bounds, blocks)
}

/// The state of the pass over the blocks.
struct TorquePass<'a, 'c> {
    c: &'a Candidate<'c>,
    pts: &'a Points,
    margins: &'a Margins,
    dws: &'a mut DynamicsWorkspace,
    /// Work list of the stretches still to check.
    stack: [Stretch; STACK],
    /// The last block's end points and their values.
    last: [Option<(usize, [f64; MAX_DOF])>; 2],
    /// The largest utilisation so far, and where (a share of the stop).
    best: f64,
    best_u: f64,
}

impl TorquePass<'_, '_> {
    /// The torque enclosure's magnitude per joint at point `k`.
    fn eval(&mut self, k: usize, out: &mut Verification) -> [f64; MAX_DOF] {
        let c = self.c;
        let t = self.pts.time(k);
        let s = joint_state(c.path, &c.plan.eval(t));
        let b = robust_torque_bounds(c.model, self.dws, &s.q, &s.qd, &s.qdd);
        out.setpoints += 1;
        core::array::from_fn(|i| b[i].lo.abs().max(b[i].hi.abs()))
    }

    /// The torque margin over the stretch from point `a` to point `b`
    /// (with the Coulomb switch of the joints that reverse on it).
    fn margin_for(&self, a: usize, b: usize) -> [f64; MAX_DOF] {
        let c = self.c;
        let (ta, tb) = (self.pts.time(a), self.pts.time(b));
        let mut m = if b - a <= 1 {
            self.margins.torque
        } else {
            c.curv.margins_over(c.plan, ta, tb, tb - ta).torque
        };
        let sw = c
            .curv
            .switch(c.path, c.plan.eval(ta).gamma, c.plan.eval(tb).gamma);
        for i in 0..c.model.dof {
            m[i] += sw[i];
        }
        m
    }

    /// Charge `more` torque evaluations at `t`: true if out of budget.
    fn out_of_budget(&self, out: &mut Verification, more: u32, t: f64) -> bool {
        !out.charge(self.c.budget, more * work::TORQUE, t)
    }

    /// Check the block of points `(i0, i1)`, halving its stretches until
    /// each passes or is two neighbouring points. False if the pass ends
    /// here (out of budget, or a violation with `early_exit`).
    fn block(&mut self, (i0, i1): (usize, usize), out: &mut Verification) -> bool {
        let c = self.c;
        let tau_max = &c.model.limits.tau_max;
        // Neighbouring blocks share their end point: evaluated once.
        let last = self.last;
        let fresh = |k: usize| {
            last.iter()
                .flatten()
                .find(|(j, _)| *j == k)
                .map(|(_, v)| *v)
        };
        let need = u32::from(fresh(i0).is_none()) + u32::from(fresh(i1).is_none());
        if self.out_of_budget(out, need, self.pts.time(i0)) {
            return false;
        }
        let v0 = match fresh(i0) {
            Some(v) => v,
            None => self.eval(i0, out),
        };
        let v1 = match fresh(i1) {
            Some(v) => v,
            None => self.eval(i1, out),
        };
        self.last = [Some((i0, v0)), Some((i1, v1))];
        let mut top = 1;
        self.stack[0] = (i0, i1, v0, v1);
        while top > 0 {
            top -= 1;
            let (a, b, va, vb) = self.stack[top];
            let m_t = self.margin_for(a, b);
            let mut worst = (f64::NEG_INFINITY, 0);
            let mut u = [0.0; MAX_DOF];
            for i in 0..self.c.model.dof {
                u[i] = (va[i].max(vb[i]) + m_t[i]) / tau_max[i];
                if u[i].is_nan() || u[i] > worst.0 {
                    worst = (u[i], i);
                }
            }
            if !(worst.0 <= 1.0) && b - a > 1 && top + 2 <= STACK {
                let mid = (a + b) / 2;
                if self.out_of_budget(out, 1, self.pts.time(mid)) {
                    return false;
                }
                let vm = self.eval(mid, out);
                self.stack[top] = (mid, b, vm, vb);
                self.stack[top + 1] = (a, mid, va, vm);
                top += 2;
                continue;
            }
            for i in 0..self.c.model.dof {
                out.torque_util[i] = out.torque_util[i].max(u[i]);
                out.joint_util[i] = out.joint_util[i].max(u[i]);
            }
            if worst.0 > self.best {
                self.best = worst.0;
                self.best_u = self.pts.time(a).midpoint(self.pts.time(b)) - self.c.plan.t_star;
                self.best_u /= self.c.plan.t_s;
            }
            if !out.note(worst.0, worst.1, Limit::Torque, self.pts.time(a)) && self.c.early_exit {
                return false;
            }
        }
        true
    }
}
