//! The points of a stop at which the passes check it, and the refinement
//! level that keeps the margins between them small.

use crate::stop::between::{Curvature, Margins};
use ssm_shm_types::StopPlan;

/// How often the points are halved at most (`h = dt / 2^level`).
pub const MAX_LEVEL: u32 = 3;

/// Largest share of a limit a between-point margin may take before the
/// points are refined.
pub const MARGIN_SHARE: f64 = 0.01;

/// Points of a stop at refinement `level`: index 0 is `t*`, then each
/// interval (from `t*` to the first cut inside the stop, between cuts,
/// from the last one to the end) cut into `2^level` equal parts; the last
/// index is the end. The cuts are the controller's grid times inside the
/// stop and, for a brake, its switch times (where the jerk changes), so
/// that every interval lies within one phase of the stop law.
#[derive(Clone, Copy)]
pub(super) struct Points {
    t0: f64,
    t_end: f64,
    first_grid: f64,
    dt: f64,
    m: usize,
    /// Parts each interval is cut into (`2^level`).
    pub(super) parts: usize,
    /// Switch times inside the stop, ascending, and their setpoint indices.
    pub(super) n_sw: usize,
    sw: [f64; 2],
    sw_idx: [usize; 2],
}

impl Points {
    pub(super) fn new(plan: &StopPlan, t_ref: f64, dt: f64, level: u32) -> Self {
        let (t0, t_end) = (plan.t_star, plan.t_star + plan.t_s);
        let k0 = ((t0 - t_ref) / dt).floor() + 1.0;
        let first_grid = t_ref + k0 * dt;
        let span = t_end - first_grid;
        let m = if span > 0.0 {
            (span / dt).ceil() as usize
        } else {
            0
        };
        // Grid times are first_grid + (k − 1)·dt for k in 1..=m, all < t_end.
        let m = if m > 0 && first_grid + (m - 1) as f64 * dt >= t_end {
            m - 1
        } else {
            m
        };
        let mut p = Self {
            t0,
            t_end,
            first_grid,
            dt,
            m,
            parts: 1 << level,
            n_sw: 0,
            sw: [0.0; 2],
            sw_idx: [0; 2],
        };
        let (n, sw) = plan.switch_times();
        for &s in &sw[..n] {
            if !(s > t0 && s < t_end) {
                continue;
            }
            // Grid times before the switch.
            let grid = |i: usize| first_grid + (i - 1) as f64 * dt;
            let mut c = (((s - first_grid) / dt).ceil().max(0.0) as usize).min(m);
            while c > 0 && grid(c) >= s {
                c -= 1;
            }
            while c < m && grid(c + 1) < s {
                c += 1;
            }
            p.sw[p.n_sw] = s;
            p.sw_idx[p.n_sw] = c + p.n_sw + 1;
            p.n_sw += 1;
        }
        p
    }
    /// Intervals between setpoints (`t*`, the cuts inside, the end).
    pub(super) fn intervals(&self) -> usize {
        self.m + self.n_sw + 1
    }
    /// Setpoint `k` of `0..=intervals()`.
    pub(super) fn setpoint(&self, k: usize) -> f64 {
        if k == 0 {
            return self.t0;
        }
        if k >= self.intervals() {
            return self.t_end;
        }
        let mut before = 0;
        for j in 0..self.n_sw {
            if self.sw_idx[j] == k {
                return self.sw[j];
            }
            if self.sw_idx[j] < k {
                before += 1;
            }
        }
        self.first_grid + (k - 1 - before) as f64 * self.dt
    }
    /// Whether setpoint `k` is a switch or the end (where a brake's jerk
    /// jumps: both sides are checked).
    pub(super) fn is_jerk_cut(&self, k: usize) -> bool {
        k >= self.intervals() || self.sw_idx[..self.n_sw].contains(&k)
    }
    /// Points of the stop: `parts` per interval, and the end.
    pub(super) fn count(&self) -> usize {
        self.intervals() * self.parts + 1
    }
    /// Time of point `k` of `0..count()`.
    pub(super) fn time(&self, k: usize) -> f64 {
        let (i, p) = (k / self.parts, k % self.parts);
        if i >= self.intervals() {
            return self.t_end;
        }
        let (a, b) = (self.setpoint(i), self.setpoint(i + 1));
        if p == 0 {
            a
        } else {
            a + (b - a) * p as f64 / self.parts as f64
        }
    }
    /// The point indices where a coarse stretch must end (`t*`, the
    /// switches, the end): a stretch across a switch has no finite margin.
    pub(super) fn hard(&self) -> ([usize; 4], usize) {
        let mut h = [0; 4];
        let mut n = 1;
        for j in 0..self.n_sw {
            h[n] = self.sw_idx[j] * self.parts;
            n += 1;
        }
        h[n] = self.count() - 1;
        (h, n + 1)
    }
}

/// The refinement level at which `share` of the margins is within
/// [`MARGIN_SHARE`] (at most [`MAX_LEVEL`]), its margins and share.
pub(super) fn refine(
    curv: &Curvature,
    dt: f64,
    share: impl Fn(&Margins) -> f64,
) -> (u32, Margins, f64) {
    let mut level = 0;
    let mut margins = curv.margins(dt);
    while level < MAX_LEVEL && share(&margins) > MARGIN_SHARE {
        level += 1;
        margins = curv.margins(dt / f64::from(1u32 << level));
    }
    let s = share(&margins);
    (level, margins, s)
}
