//! The path-consistent stop of the method (docs/method.md §2): from `t*` the
//! timing law is replaced by the quintic `γ_s` with
//! `γ_s(t*) = γ*`, `γ̇_s(t*) = γ̇*`, `γ̈_s(t*) = γ̈*` and zero rate,
//! acceleration and jerk at `t* + t_s`. In closed form, with
//! `u = (t − t*)/T`, `T = t_s`, `v₀ = γ̇*`, `a₀ = γ̈*`, `b = a₀T + 3v₀`:
//!
//! ```text
//! γ̇_s = (1 − u)³ (v₀ + b u)
//! γ_s  = γ* + T [v₀ (u − 3u²/2 + u³ − u⁴/4) + b (u²/2 − u³ + 3u⁴/4 − u⁵/5)]
//! γ̈_s = [b (1 − u)³ − 3 (1 − u)² (v₀ + b u)] / T
//! γ⃛_s = [6 (1 − u)(v₀ + b u) − 6 b (1 − u)²] / T²
//! ```
//!
//! so `γ_s(t* + T) − γ* = 2v₀T/5 + a₀T²/20`, and the path is never
//! reversed iff `v₀ ≥ 0` and `4v₀ + a₀T ≥ 0`.

use crate::timing::TimingPoint;
use iceoryx2::prelude::ZeroCopySend;

/// A stop plan: the state of the timing law where the stop begins, and
/// the stop time. Plain data (`#[repr(C)]`).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::StopPlan::v1")]
pub struct StopPlan {
    /// Start of the stop `t*`, s of `CLOCK_MONOTONIC` (not ns).
    pub t_star: f64,
    /// `γ(t*)` (dimensionless).
    pub gamma: f64,
    /// `γ̇(t*)`, 1/s.
    pub gamma_dot: f64,
    /// `γ̈(t*)`, 1/s².
    pub gamma_ddot: f64,
    /// Stop time `t_s`, s (a duration, > 0): at rest from `t* + t_s`.
    pub t_s: f64,
}

impl StopPlan {
    /// A plan.
    pub const fn new(t_star: f64, gamma: f64, gamma_dot: f64, gamma_ddot: f64, t_s: f64) -> Self {
        Self {
            t_star,
            gamma,
            gamma_dot,
            gamma_ddot,
            t_s,
        }
    }

    /// Path distance covered by the stop, `2v₀T/5 + a₀T²/20` (in γ).
    pub fn distance(&self) -> f64 {
        let t = self.t_s;
        0.4 * self.gamma_dot * t + self.gamma_ddot * t * t / 20.0
    }

    /// Whether the stop would run backwards along the path at some time.
    pub fn reverses(&self) -> bool {
        self.gamma_dot < 0.0 || 4.0 * self.gamma_dot + self.gamma_ddot * self.t_s < 0.0
    }

    /// Largest stop time that does not reverse (`∞` unless `a₀ < 0`), s.
    pub fn max_no_reversal_time(gamma_dot: f64, gamma_ddot: f64) -> f64 {
        if gamma_ddot < 0.0 {
            -4.0 * gamma_dot / gamma_ddot
        } else {
            f64::INFINITY
        }
    }

    /// Largest stop time whose stop ends on the path, `γ + 2v₀T/5 + a₀T²/20
    /// ≤ 1` (`∞` if every stop that does not reverse ends on it), for a
    /// stop starting at `gamma` with `γ̇ = v₀ ≥ 0`, `γ̈ = a₀`. Slightly
    /// shortened so that the end computed by [`Self::eval`] stays ≤ 1.
    pub fn max_time_on_path(gamma: f64, gamma_dot: f64, gamma_ddot: f64) -> f64 {
        let (v0, a0) = (gamma_dot.max(0.0), gamma_ddot);
        let rest = 1.0 - gamma;
        if !(rest > 0.0) {
            return 0.0;
        }
        // d(T) = 0.4 v₀ T + a₀ T²/20 is increasing up to the reversal
        // bound; its root d(T) = rest in the stable form 2R/(b + √(b² + 4cR)).
        let b = 0.4 * v0;
        let disc = b * b + a0 * rest / 5.0;
        if disc < 0.0 {
            return f64::INFINITY;
        }
        let den = b + libm::sqrt(disc);
        if !(den > 0.0) {
            return f64::INFINITY;
        }
        let mut t = 2.0 * rest / den * (1.0 - 1e-9);
        // Guard the last rounding: the evaluated end must be on the path.
        for _ in 0..8 {
            let p = StopPlan::new(0.0, gamma, gamma_dot, gamma_ddot, t);
            if p.eval(t).gamma <= 1.0 {
                break;
            }
            t *= 1.0 - 1e-6;
        }
        t
    }

    /// The longest stop that neither reverses nor leaves the path, at most
    /// `t_max`: what a controller stopping on its own with `t_wc` uses.
    pub fn longest_time(gamma: f64, gamma_dot: f64, gamma_ddot: f64, t_max: f64) -> f64 {
        t_max
            .min(Self::max_no_reversal_time(gamma_dot, gamma_ddot))
            .min(Self::max_time_on_path(gamma, gamma_dot, gamma_ddot))
    }

    /// `γ_s` and derivatives at `t` (s of `CLOCK_MONOTONIC`). Before `t*` the plan's start state is
    /// returned (the caller follows its nominal law there); after
    /// `t* + t_s` the robot rests at the final `γ`.
    pub fn eval(&self, t: f64) -> TimingPoint {
        let (v0, a0, big_t) = (self.gamma_dot, self.gamma_ddot, self.t_s);
        if !(big_t > 0.0) {
            return TimingPoint {
                gamma: self.gamma,
                ..Default::default()
            };
        }
        let tau = t - self.t_star;
        if tau.is_nan() || tau <= 0.0 {
            return TimingPoint {
                gamma: self.gamma,
                gamma_dot: v0,
                gamma_ddot: a0,
                gamma_dddot: (-12.0 * v0 - 6.0 * a0 * big_t) / (big_t * big_t),
            };
        }
        // At (or, by rounding of t* + T − t*, within 1e-12 of) the end: at
        // rest exactly, so that the final standstill is checked as such.
        let at_end = tau >= big_t * (1.0 - 1e-12);
        let u = if at_end { 1.0 } else { tau / big_t };
        let b = a0 * big_t + 3.0 * v0;
        let w = 1.0 - u;
        let (u2, u3) = (u * u, u * u * u);
        let u4 = u2 * u2;
        let pos = self.gamma
            + big_t
                * (v0 * (u - 1.5 * u2 + u3 - 0.25 * u4)
                    + b * (0.5 * u2 - u3 + 0.75 * u4 - 0.2 * u4 * u));
        if tau >= big_t {
            return TimingPoint {
                gamma: pos,
                ..Default::default()
            };
        }
        let lin = v0 + b * u;
        TimingPoint {
            gamma: pos,
            gamma_dot: w * w * w * lin,
            gamma_ddot: (b * w * w * w - 3.0 * w * w * lin) / big_t,
            gamma_dddot: (6.0 * w * lin - 6.0 * b * w * w) / (big_t * big_t),
        }
    }
}

#[cfg(test)]
mod tests {
    /// The stop law's square root (no std) is bit for bit the std one:
    /// both sides of the contract compute the same plan.
    #[test]
    fn libm_sqrt_is_the_correctly_rounded_sqrt() {
        extern crate std;
        let mut x = 1e-300_f64;
        while x < 1e300 {
            for y in [x, x * 1.000_000_1, x * 3.7, x * 0.5 + 1e-3] {
                assert_eq!(
                    libm::sqrt(y).to_bits(),
                    std::primitive::f64::sqrt(y).to_bits(),
                    "{y}"
                );
            }
            x *= 1.37;
        }
    }

    use super::*;

    fn plans() -> [StopPlan; 4] {
        [
            StopPlan::new(3.0, 0.4, 0.1, 0.0, 0.2),
            StopPlan::new(3.0, 0.4, 0.1, 0.3, 0.05),
            StopPlan::new(3.0, 0.4, 0.1, -0.5, 0.6),
            StopPlan::new(1.5, 0.9, 0.02, -0.08, 1.0),
        ]
    }

    #[test]
    fn all_six_boundary_conditions_hold() {
        for p in plans() {
            let (v0, a0, t) = (p.gamma_dot, p.gamma_ddot, p.t_s);
            let eps = 1e-9;
            // Start: value, rate, acceleration (approached from inside).
            let s = p.eval(p.t_star + eps);
            assert!((s.gamma - p.gamma).abs() < 1e-8);
            assert!((s.gamma_dot - v0).abs() < 1e-6);
            assert!((s.gamma_ddot - a0).abs() < 1e-5 * (1.0 + 1.0 / t));
            // End: rate, acceleration, jerk vanish (approached from inside).
            let e = p.eval(p.t_star + t - eps);
            assert!(e.gamma_dot.abs() < 1e-12);
            assert!(e.gamma_ddot.abs() < 1e-8);
            assert!(e.gamma_dddot.abs() < 1e-3);
            // Distance in closed form.
            let end = p.eval(p.t_star + t);
            assert!((end.gamma - p.gamma - p.distance()).abs() < 1e-12);
            assert!((p.distance() - (0.4 * v0 * t + a0 * t * t / 20.0)).abs() < 1e-15);
        }
    }

    #[test]
    fn derivatives_are_consistent_with_finite_differences() {
        for p in plans() {
            let h = 1e-6;
            for k in 1..10 {
                let t = p.t_star + p.t_s * k as f64 / 10.0;
                let (a, b, c) = (p.eval(t - h), p.eval(t), p.eval(t + h));
                assert!(((c.gamma - a.gamma) / (2.0 * h) - b.gamma_dot).abs() < 1e-6);
                assert!(((c.gamma_dot - a.gamma_dot) / (2.0 * h) - b.gamma_ddot).abs() < 1e-5);
                assert!(((c.gamma_ddot - a.gamma_ddot) / (2.0 * h) - b.gamma_dddot).abs() < 1e-2);
            }
        }
    }

    #[test]
    fn no_reversal_exactly_when_4v0_plus_a0_t_is_non_negative() {
        for (a0, t) in [
            (-0.5, 0.6),
            (-0.5, 0.9),
            (-2.0, 0.19),
            (-2.0, 0.21),
            (1.0, 3.0),
        ] {
            let p = StopPlan::new(0.0, 0.5, 0.1, a0, t);
            let min_rate = (1..1000)
                .map(|k| p.eval(t * k as f64 / 1000.0).gamma_dot)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(
                p.reverses(),
                min_rate < -1e-12,
                "a0 {a0} T {t}: min rate {min_rate}"
            );
        }
        assert!((StopPlan::max_no_reversal_time(0.1, -2.0) - 0.2).abs() < 1e-15);
    }

    /// Regression: `(t* + T) − t*` rounds below `T` for many `T`; the end
    /// must still be the standstill (zero rate), not a moving state.
    #[test]
    fn the_end_time_computed_as_t_star_plus_t_s_is_at_rest() {
        for n in 1..2000 {
            let t = 0.1 + n as f64 * 1e-4;
            let p = StopPlan::new(0.9, 0.3, 0.1, 0.0, t);
            let e = p.eval(p.t_star + p.t_s);
            assert_eq!(
                (e.gamma_dot, e.gamma_ddot, e.gamma_dddot),
                (0.0, 0.0, 0.0),
                "T = {t}"
            );
        }
    }

    /// Issue 10, item 4: a stop engaged 0.6 ms before the end of the path
    /// (γ* = 0.998, γ̇* = 3.33/s) ran to γ = 1.0007 with t_s = 2 ms.
    #[test]
    fn the_longest_stop_on_the_path_ends_within_it() {
        let t = StopPlan::max_time_on_path(0.998, 3.33, 0.0);
        assert!(t < 0.002 && t > 0.0014, "{t}");
        let end = StopPlan::new(0.0, 0.998, 3.33, 0.0, t).eval(t).gamma;
        assert!(end <= 1.0 && end > 1.0 - 1e-6, "{end}");
        for (g, v, a) in [
            (0.5, 0.1, 0.0),
            (0.999, 0.1, 2.0),
            (0.9999, 0.01, -0.5),
            (0.3, 0.0, 0.0),
            (1.0, 0.1, 0.0),
            (0.99999999, 1.0, 10.0),
        ] {
            let t = StopPlan::longest_time(g, v, a, 0.5);
            assert!((0.0..=0.5).contains(&t));
            if t > 0.0 {
                let p = StopPlan::new(0.0, g, v, a, t);
                assert!(p.eval(t).gamma <= 1.0, "{g} {v} {a}: {t}");
                assert!(!p.reverses() || t == 0.0, "{g} {v} {a}: {t}");
            }
        }
        // Far from the end the bound does not bind.
        assert_eq!(StopPlan::longest_time(0.2, 0.1, 0.0, 0.5), 0.5);
        // Decelerating so that it never reaches the end before reversing.
        assert_eq!(StopPlan::max_time_on_path(0.5, 0.1, -10.0), f64::INFINITY);
    }

    #[test]
    fn rests_after_the_stop_and_survives_bad_numbers() {
        let p = plans()[0];
        let after = p.eval(p.t_star + 10.0);
        assert_eq!(after.gamma_dot, 0.0);
        assert!((after.gamma - (p.gamma + p.distance())).abs() < 1e-12);
        let bad = StopPlan::new(0.0, 0.5, 0.1, 0.0, f64::NAN);
        assert_eq!(bad.eval(1.0).gamma, 0.5);
        let _ = StopPlan::new(f64::NAN, 0.5, 0.1, 0.0, 0.1).eval(1.0);
    }
}
