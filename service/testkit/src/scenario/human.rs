//! The simulated human of docs/method.md §6: six capsules (head, chest, two
//! upper arms, two forearms) walking back and forth on a straight 2 m line
//! at 0.5 m from the robot's base, trapezoidal speed profile with peak
//! 1.6 m/s, turning by π at each end; one cycle lasts 10 s.
//!
//! Dimensions (our choice, a 50th-percentile adult male, after the
//! anthropometric tables of DIN 33402-2 / NASA-STD-3000, rounded):
//! stature 1.75 m; head: segment 1.58–1.70 m high, radius 0.10 m;
//! chest: 1.05–1.40 m, radius 0.17 m; shoulders at 1.43 m, ±0.19 m
//! lateral; upper arm 0.30 m down to the elbow, radius 0.05 m; forearm
//! 0.27 m, slightly forward (0.10 m), radius 0.045 m.

use ssm_shm_types::Capsule;

/// Walking-human parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanModel {
    /// Line start (x, y) in the base frame, m.
    pub start: [f64; 2],
    /// Line end (x, y), m.
    pub end: [f64; 2],
    /// Peak speed, m/s.
    pub peak_speed: f64,
    /// Time to reach the peak speed, s.
    pub accel_time: f64,
    /// Duration of one back-and-forth cycle, s (turns fill the rest).
    pub cycle: f64,
    /// Time offset into the cycle, s.
    pub phase: f64,
    /// The floor it walks on, in the base frame (the base's own `xy` plane
    /// by default).
    pub floor: FloorFrame,
}

/// The floor the human walks on, in the base frame: its axes (`x`, `y`
/// along the floor, `up` against gravity) and the point under the base
/// origin. Line positions and heights of the human are given in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorFrame {
    /// Along the floor, m per m.
    pub x: [f64; 3],
    /// Along the floor, `up × x`.
    pub y: [f64; 3],
    /// Against gravity.
    pub up: [f64; 3],
    /// The floor point under the base origin, base frame, m.
    pub origin: [f64; 3],
}

impl FloorFrame {
    /// The base's own frame: the base stands on the floor, `z` up.
    pub const BASE: Self = Self {
        x: [1.0, 0.0, 0.0],
        y: [0.0, 1.0, 0.0],
        up: [0.0, 0.0, 1.0],
        origin: [0.0, 0.0, 0.0],
    };

    /// The floor of a model's mount: normal to gravity, `floor_height`
    /// below the base origin; `x` is the base's `x` laid on the floor (its
    /// `y` if `x` is vertical). [`Self::BASE`] for a base on the floor with
    /// gravity along `−z`.
    pub fn of(model: &ssm_core::RobotModel) -> Self {
        let up = super::rules::up(model);
        let h = model.mount.floor_height;
        if up == [0.0, 0.0, 1.0] && h == 0.0 {
            return Self::BASE;
        }
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let flat = |v: [f64; 3]| {
            let d = dot(v, up);
            let w = [v[0] - d * up[0], v[1] - d * up[1], v[2] - d * up[2]];
            let n = dot(w, w).sqrt();
            (n > 1e-6).then(|| [w[0] / n, w[1] / n, w[2] / n])
        };
        let x = flat([1.0, 0.0, 0.0])
            .or_else(|| flat([0.0, 1.0, 0.0]))
            .unwrap_or([1.0, 0.0, 0.0]);
        let y = [
            up[1] * x[2] - up[2] * x[1],
            up[2] * x[0] - up[0] * x[2],
            up[0] * x[1] - up[1] * x[0],
        ];
        Self {
            x,
            y,
            up,
            origin: [-h * up[0], -h * up[1], -h * up[2]],
        }
    }

    /// A point `(x, y)` on the floor, `z` above it, in the base frame.
    pub fn point(&self, x: f64, y: f64, z: f64) -> [f64; 3] {
        if *self == Self::BASE {
            return [x, y, z];
        }
        core::array::from_fn(|i| self.origin[i] + x * self.x[i] + y * self.y[i] + z * self.up[i])
    }
}

impl Default for HumanModel {
    /// The reference: the line `y = 0.5 m`, `x ∈ [−1, 1]` m.
    fn default() -> Self {
        Self {
            start: [-1.0, 0.5],
            end: [1.0, 0.5],
            peak_speed: 1.6,
            accel_time: 1.0,
            cycle: 10.0,
            phase: 0.0,
            floor: FloorFrame::BASE,
        }
    }
}

impl HumanModel {
    fn length(&self) -> f64 {
        let d = [self.end[0] - self.start[0], self.end[1] - self.start[1]];
        (d[0] * d[0] + d[1] * d[1]).sqrt()
    }

    /// Duration of one pass along the line (trapezoidal profile), s.
    pub fn pass_time(&self) -> f64 {
        self.length() / self.peak_speed + self.accel_time
    }

    /// Position along the line in [0, L] for a pass time τ.
    fn along(&self, tau: f64) -> f64 {
        let (v, ta, tp) = (self.peak_speed, self.accel_time, self.pass_time());
        let a = v / ta;
        let tau = tau.clamp(0.0, tp);
        if tau < ta {
            0.5 * a * tau * tau
        } else if tau < tp - ta {
            0.5 * a * ta * ta + v * (tau - ta)
        } else {
            let r = tp - tau;
            self.length() - 0.5 * a * r * r
        }
    }

    /// Position on the floor (x, y) and heading angle at time `t`, s.
    pub fn pose(&self, t: f64) -> ([f64; 2], f64) {
        let tp = self.pass_time();
        let turn = (0.5 * self.cycle - tp).max(0.0);
        let t = (t + self.phase).rem_euclid(self.cycle.max(1e-9));
        let dir = [self.end[0] - self.start[0], self.end[1] - self.start[1]];
        let l = self.length().max(1e-9);
        let heading0 = dir[1].atan2(dir[0]);
        let at = |s: f64| {
            [
                self.start[0] + dir[0] * s / l,
                self.start[1] + dir[1] * s / l,
            ]
        };
        let half = tp + turn;
        if t < tp {
            (at(self.along(t)), heading0)
        } else if t < half {
            let f = (t - tp) / turn.max(1e-9);
            (at(l), heading0 + core::f64::consts::PI * f)
        } else if t < half + tp {
            (
                at(l - self.along(t - half)),
                heading0 + core::f64::consts::PI,
            )
        } else {
            let f = (t - half - tp) / turn.max(1e-9);
            (at(0.0), heading0 + core::f64::consts::PI * (1.0 + f))
        }
    }
}

/// The six capsules of the human at time `t`, base frame.
pub fn walking_human(h: &HumanModel, t: f64) -> [Capsule; 6] {
    let ([x, y], heading) = h.pose(t);
    let (s, c) = heading.sin_cos();
    // Body frame: forward f = (c, s), left l = (−s, c).
    let p = |fwd: f64, left: f64, z: f64| {
        h.floor
            .point(x + c * fwd - s * left, y + s * fwd + c * left, z)
    };
    let cap = |a: [f64; 3], b: [f64; 3], radius: f64| Capsule { a, b, radius };
    [
        cap(p(0.0, 0.0, 1.58), p(0.0, 0.0, 1.70), 0.10),
        cap(p(0.0, 0.0, 1.05), p(0.0, 0.0, 1.40), 0.17),
        cap(p(0.0, 0.19, 1.43), p(0.0, 0.21, 1.13), 0.05),
        cap(p(0.0, -0.19, 1.43), p(0.0, -0.21, 1.13), 0.05),
        cap(p(0.0, 0.21, 1.13), p(0.10, 0.21, 0.88), 0.045),
        cap(p(0.0, -0.21, 1.13), p(0.10, -0.21, 0.88), 0.045),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_the_line_with_the_trapezoid_and_turns_at_the_ends() {
        let h = HumanModel::default();
        let tp = h.pass_time();
        assert!((tp - 2.25).abs() < 1e-12);
        let ([x0, y0], _) = h.pose(0.0);
        let ([x1, y1], _) = h.pose(tp);
        assert!((x0 + 1.0).abs() < 1e-12 && (y0 - 0.5).abs() < 1e-12);
        assert!((x1 - 1.0).abs() < 1e-12 && (y1 - 0.5).abs() < 1e-12);
        // Peak speed 1.6 m/s, never exceeded.
        let mut vmax: f64 = 0.0;
        for n in 0..10_000 {
            let t = n as f64 * 0.001;
            let (a, _) = h.pose(t);
            let (b, _) = h.pose(t + 0.001);
            vmax = vmax.max(((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt() / 0.001);
        }
        assert!((vmax - 1.6).abs() < 0.01, "{vmax}");
        // Back at the start after one cycle, heading turned by 2π.
        let (p, hd) = h.pose(9.999_999);
        assert!((p[0] + 1.0).abs() < 1e-6);
        assert!((hd - 2.0 * core::f64::consts::PI).abs() < 1e-5);
    }

    #[test]
    fn capsules_stand_on_the_walking_point() {
        let h = HumanModel::default();
        let caps = walking_human(&h, 1.0);
        let ([x, y], _) = h.pose(1.0);
        assert!((caps[0].a[0] - x).abs() < 1e-12 && (caps[0].a[1] - y).abs() < 1e-12);
        assert!(caps.iter().all(|c| c.radius > 0.0 && c.a[2] > 0.8));
    }
}
