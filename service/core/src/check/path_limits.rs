//! A published path and law must keep the robot within its joint range
//! and speed limits: a path message whose motion leaves them is refused
//! when it is published (`invalid_input`), naming the joint and `γ`,
//! before any stop is planned on it.
//!
//! * **Range:** on each path segment, every joint's `q(s)` is a
//!   polynomial of degree ≤ 5; its extremes lie at the segment's ends or
//!   at roots of `q′(s)`, found by a scan of [`SCAN`] points and bisection
//!   at each sign change. Beyond `[q_min, q_max]` (by more than
//!   [`SLACK`]) is refused.
//! * **Speed:** `|q′_i(γ(t)) γ̇(t)|` over each law segment, sampled at
//!   [`SCAN`] points and refined by golden-section search around each
//!   joint's largest sample; above `q̇_max` (by more than [`SLACK`]) is
//!   refused.
//!
//! A refusal is evidence (a point beyond a limit); the scan may miss a
//! sliver beyond a limit between its samples. That is no hole in the
//! safety argument: every stop is verified against the limits at every
//! instant, whatever the law (docs/safety.md).

use crate::model::RobotModel;
use ssm_shm_types::{JointPath, MAX_PATH_SEGMENTS, MAX_TIMING_SEGMENTS, TimingLaw};

/// Points per segment of the scans.
pub const SCAN: usize = 32;

/// Relative slack of the comparisons (rounding only).
pub const SLACK: f64 = 1e-9;

/// Which limit a path or law leaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathLimitKind {
    /// The joint range `[q_min, q_max]`.
    Range,
    /// The joint speed limit `q̇_max`.
    Speed,
}

/// Where a published path or law leaves a joint limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathLimit {
    /// Joint, 0-based.
    pub joint: u8,
    /// Which limit.
    pub kind: PathLimitKind,
    gamma: u64,
    value: u64,
    limit: u64,
}

impl PathLimit {
    fn new(joint: usize, kind: PathLimitKind, gamma: f64, value: f64, limit: f64) -> Self {
        Self {
            joint: joint as u8,
            kind,
            gamma: gamma.to_bits(),
            value: value.to_bits(),
            limit: limit.to_bits(),
        }
    }

    /// The path coordinate where it happens.
    pub fn gamma(&self) -> f64 {
        f64::from_bits(self.gamma)
    }

    /// The joint position (rad) or speed (rad/s) there.
    pub fn value(&self) -> f64 {
        f64::from_bits(self.value)
    }

    /// The limit it exceeds (the bound of the range it leaves, or `q̇_max`).
    pub fn limit(&self) -> f64 {
        f64::from_bits(self.limit)
    }
}

impl core::fmt::Display for PathLimit {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.kind {
            PathLimitKind::Range => write!(
                f,
                "the path takes joint {} (1-based) to {:.4} rad at gamma = {:.6}, beyond its limit {:.4} rad",
                self.joint as usize + 1,
                self.value(),
                self.gamma(),
                self.limit()
            ),
            PathLimitKind::Speed => write!(
                f,
                "the law moves joint {} (1-based) at {:.4} rad/s at gamma = {:.6}, above its speed limit {:.4} rad/s",
                self.joint as usize + 1,
                self.value(),
                self.gamma(),
                self.limit()
            ),
        }
    }
}

/// `Σ c_n sⁿ` and its derivative.
#[inline]
fn poly(c: &[f64; 6], s: f64) -> (f64, f64) {
    let p = ((((c[5] * s + c[4]) * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0];
    let d = (((5.0 * c[5] * s + 4.0 * c[4]) * s + 3.0 * c[3]) * s + 2.0 * c[2]) * s + c[1];
    (p, d)
}

/// The first place where `path` leaves a joint's range (the worst joint
/// of the first segment that does), if any.
pub fn range_violation(model: &RobotModel, path: &JointPath) -> Option<PathLimit> {
    let l = &model.limits;
    let n = (path.n_segments as usize).clamp(1, MAX_PATH_SEGMENTS);
    for k in 0..n {
        let (b0, b1) = (path.breaks[k], path.breaks[k + 1]);
        let mut worst: Option<(f64, PathLimit)> = None;
        for i in 0..model.dof {
            let c = &path.coeffs[k][i];
            let mut check = |s: f64| {
                let q = poly(c, s).0;
                let half = 0.5 * (l.q_max[i] - l.q_min[i]);
                let slack = SLACK * (1.0 + half);
                let (excess, bound) = if q > l.q_max[i] + slack {
                    (q - l.q_max[i], l.q_max[i])
                } else if q < l.q_min[i] - slack {
                    (l.q_min[i] - q, l.q_min[i])
                } else {
                    return;
                };
                if worst.is_none_or(|(e, _)| excess > e) {
                    let g = b0 + s * (b1 - b0);
                    worst = Some((excess, PathLimit::new(i, PathLimitKind::Range, g, q, bound)));
                }
            };
            check(0.0);
            check(1.0);
            // Extremes inside: roots of q′.
            let mut prev = (0.0, poly(c, 0.0).1);
            for m in 1..=SCAN {
                let s = m as f64 / SCAN as f64;
                let d = poly(c, s).1;
                if (d < 0.0) != (prev.1 < 0.0) && d != 0.0 && prev.1 != 0.0 {
                    let (mut a, mut b, neg) = (prev.0, s, prev.1 < 0.0);
                    for _ in 0..50 {
                        let mid = 0.5 * (a + b);
                        if (poly(c, mid).1 < 0.0) == neg {
                            a = mid;
                        } else {
                            b = mid;
                        }
                    }
                    check(0.5 * (a + b));
                } else if d == 0.0 {
                    check(s);
                }
                prev = (s, d);
            }
        }
        if let Some((_, v)) = worst {
            return Some(v);
        }
    }
    None
}

/// The first place where `law` on `path` moves a joint faster than its
/// speed limit, if any.
pub fn speed_violation(model: &RobotModel, path: &JointPath, law: &TimingLaw) -> Option<PathLimit> {
    let l = &model.limits;
    let n = (law.n_segments as usize).clamp(1, MAX_TIMING_SEGMENTS);
    let speed = |t: f64, i: usize| {
        let p = law.eval(t);
        (path.eval(p.gamma).dq[i] * p.gamma_dot).abs()
    };
    for k in 0..n {
        let (t0, t1) = (law.breaks[k], law.breaks[k + 1]);
        let h = (t1 - t0) / SCAN as f64;
        let mut worst: Option<(f64, PathLimit)> = None;
        // Per joint, the largest sample and where.
        let mut top = [(0.0_f64, t0); ssm_shm_types::MAX_DOF];
        for m in 0..=SCAN {
            let t = if m == SCAN { t1 } else { t0 + m as f64 * h };
            let p = law.eval(t);
            let dq = path.eval(p.gamma).dq;
            for i in 0..model.dof {
                let v = (dq[i] * p.gamma_dot).abs();
                if v > top[i].0 {
                    top[i] = (v, t);
                }
            }
        }
        for i in 0..model.dof {
            // Golden-section search for the maximum around the top sample.
            const G: f64 = 0.618_033_988_749_894_8;
            let (mut a, mut b) = ((top[i].1 - h).max(t0), (top[i].1 + h).min(t1));
            let (mut c, mut d) = (b - G * (b - a), a + G * (b - a));
            let (mut fc, mut fd) = (speed(c, i), speed(d, i));
            for _ in 0..40 {
                if fc > fd {
                    (b, d, fd) = (d, c, fc);
                    c = b - G * (b - a);
                    fc = speed(c, i);
                } else {
                    (a, c, fc) = (c, d, fd);
                    d = a + G * (b - a);
                    fd = speed(d, i);
                }
            }
            let (v, t) = [(top[i].0, top[i].1), (fc, c), (fd, d)]
                .into_iter()
                .fold((0.0, t0), |m, x| if x.0 > m.0 { x } else { m });
            let lim = l.qd_max[i];
            if v > lim * (1.0 + SLACK) && worst.is_none_or(|(e, _)| v / lim > e) {
                let g = law.eval(t).gamma;
                worst = Some((v / lim, PathLimit::new(i, PathLimitKind::Speed, g, v, lim)));
            }
        }
        if let Some((_, v)) = worst {
            return Some(v);
        }
    }
    None
}

/// [`range_violation`], then [`speed_violation`].
pub fn path_limit_violation(
    model: &RobotModel,
    path: &JointPath,
    law: &TimingLaw,
) -> Option<PathLimit> {
    range_violation(model, path).or_else(|| speed_violation(model, path, law))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_past_a_joint_limit_is_found_with_its_joint_and_gamma() {
        let model = RobotModel::panda().unwrap();
        let home = model.home;
        let mut far = home;
        // Joint 4 (index 3) 0.1 rad past q_min.
        far[3] = model.limits.q_min[3] - 0.1;
        let path = JointPath::rest_to_rest(&[home, far]).unwrap();
        let v = range_violation(&model, &path).unwrap();
        assert_eq!((v.joint, v.kind), (3, PathLimitKind::Range));
        assert!((v.value() - far[3]).abs() < 1e-9 && v.gamma() == 1.0, "{v}");
        assert_eq!(v.limit(), model.limits.q_min[3]);
        assert!(v.to_string().contains("joint 4"), "{v}");
        // Inside: none.
        let mut near = home;
        near[3] = model.limits.q_min[3] + 0.1;
        let ok = JointPath::rest_to_rest(&[home, near]).unwrap();
        assert_eq!(range_violation(&model, &ok), None);
    }

    #[test]
    fn s_10_overshooting_segment_is_found_inside_it() {
        let model = RobotModel::panda().unwrap();
        let mut path = JointPath::rest_to_rest(&[model.home, model.home]).unwrap();
        // q_1(s) = 2.8 + 0.5 s (1 − s): peaks at 2.925 > 2.8973 at s = 0.5.
        path.coeffs[0][0] = [2.8, 0.5, -0.5, 0.0, 0.0, 0.0];
        let v = range_violation(&model, &path).unwrap();
        assert_eq!(v.joint, 0);
        assert!((v.gamma() - 0.5 * path.breaks[1]).abs() < 1e-9, "{v}");
        assert!((v.value() - 2.925).abs() < 1e-12);
    }

    #[test]
    fn s_10_law_too_fast_for_a_joint_is_found() {
        let model = RobotModel::panda().unwrap();
        let mut to = model.home;
        to[0] += 1.0;
        let path = JointPath::rest_to_rest(&[model.home, to]).unwrap();
        // 1 rad in T s: peak 1.875/T rad/s; T = 0.5 → 3.75 > 2.175.
        let fast = TimingLaw::to_rest(0.0, 0.45, 0.55).unwrap();
        let v = speed_violation(&model, &path, &fast).unwrap();
        assert_eq!((v.joint, v.kind), (0, PathLimitKind::Speed));
        assert!(v.value() > 3.0 && v.value() < 3.8, "{v}");
        let slow = TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
        assert_eq!(speed_violation(&model, &path, &slow), None);
    }
}
