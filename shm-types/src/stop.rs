//! The path-consistent stop (docs/method.md §2): from `t*` the timing law
//! is replaced by a stop law that starts from the law's `(γ*, γ̇*, γ̈*)` and
//! comes to rest on the path. Two laws ([`StopLaw`]), named by the plan:
//!
//! * **brake** (the default): a jerk-limited brake, `γ⃛` piecewise
//!   constant on three phases ([`crate::brake`]); the plan carries the
//!   phases' durations and jerks;
//! * **quintic** (the paper's): with `u = (t − t*)/T`, `T = t_s`,
//!   `v₀ = γ̇*`, `a₀ = γ̈*`, `b = a₀T + 3v₀`:
//!
//! ```text
//! γ̇_s = (1 − u)³ (v₀ + b u)
//! γ_s  = γ* + T [v₀ (u − 3u²/2 + u³ − u⁴/4) + b (u²/2 − u³ + 3u⁴/4 − u⁵/5)]
//! γ̈_s = [b (1 − u)³ − 3 (1 − u)² (v₀ + b u)] / T
//! γ⃛_s = [6 (1 − u)(v₀ + b u) − 6 b (1 − u)²] / T²
//! ```
//!
//! so `γ_s(t* + T) − γ* = 2v₀T/5 + a₀T²/20`, and the path is never
//! reversed iff `v₀ ≥ 0` and `4v₀ + a₀T ≥ 0`. The controller's own stop
//! ([`crate::own_stop_plan`]) is a quintic.

use crate::brake::{min_rate, phase_states, sloped_brake_phases};
use crate::timing::TimingPoint;
use iceoryx2::prelude::ZeroCopySend;

/// How far below 0 a brake's `γ̇` may round (the tolerance of a law's
/// `γ̇ ≥ 0`, `TimingLaw::validate`).
pub const REVERSAL_ROUNDING: f64 = 1e-9;

/// Which stop law a [`StopPlan`] follows (`StopPlan::kind` on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum StopLaw {
    /// The quintic of the method: `t_s` alone sets it.
    Quintic = 0,
    /// The jerk-limited brake: three phases of constant jerk
    /// (`StopPlan::phase`, `StopPlan::jerk`).
    Brake = 1,
}

impl StopLaw {
    /// From the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Quintic),
            1 => Some(Self::Brake),
            _ => None,
        }
    }

    /// From its name in the settings (`"quintic"`, `"brake"`).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "quintic" => Some(Self::Quintic),
            "brake" => Some(Self::Brake),
            _ => None,
        }
    }

    /// Lower-case name, for settings and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Quintic => "quintic",
            Self::Brake => "brake",
        }
    }
}

/// Why a received [`StopPlan`] cannot be executed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanError {
    /// `kind` is no [`StopLaw`].
    UnknownLaw,
    /// A field is NaN or infinite.
    NotFinite,
    /// `reserved` is not 0, or a quintic carries phases or jerks.
    Reserved,
    /// `t_s`, a phase duration, or `γ̇*` is negative.
    Negative,
    /// A brake's `t_s` is not `(phase[0] + phase[1]) + phase[2]`.
    PhaseSum,
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            PlanError::UnknownLaw => "unknown stop law (kind)",
            PlanError::NotFinite => "a plan field is NaN or infinite",
            PlanError::Reserved => "reserved fields, or a quintic's phases and jerks, are not 0",
            PlanError::Negative => "t_s, a phase duration or gamma_dot is negative",
            PlanError::PhaseSum => "a brake's t_s is not (phase[0] + phase[1]) + phase[2]",
        })
    }
}

/// A stop plan: the law, the state of the timing law where the stop
/// begins, the stop time, and (for the brake) its phases. Plain data
/// (`#[repr(C)]`).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::StopPlan::v3")]
pub struct StopPlan {
    /// [`StopLaw`] as `u32`: 0 quintic, 1 brake.
    pub kind: u32,
    /// Padding (zero).
    pub reserved: u32,
    /// Start of the stop `t*`, s of `CLOCK_MONOTONIC` (not ns).
    pub t_star: f64,
    /// `γ(t*)` (dimensionless).
    pub gamma: f64,
    /// `γ̇(t*)`, 1/s.
    pub gamma_dot: f64,
    /// `γ̈(t*)`, 1/s².
    pub gamma_ddot: f64,
    /// Stop time `t_s`, s (a duration, > 0): at rest from `t* + t_s`. For
    /// a brake, `(phase[0] + phase[1]) + phase[2]`.
    pub t_s: f64,
    /// Brake: the durations of its three phases (ramp in, hold, ramp
    /// out), s. Quintic: 0.
    pub phase: [f64; 3],
    /// Brake: `γ⃛` in each phase, 1/s³. Quintic: 0.
    pub jerk: [f64; 3],
}

impl StopPlan {
    /// A quintic plan.
    pub const fn new(t_star: f64, gamma: f64, gamma_dot: f64, gamma_ddot: f64, t_s: f64) -> Self {
        Self {
            kind: StopLaw::Quintic as u32,
            reserved: 0,
            t_star,
            gamma,
            gamma_dot,
            gamma_ddot,
            t_s,
            phase: [0.0; 3],
            jerk: [0.0; 3],
        }
    }

    /// A brake plan from its phases (`t_s` is their sum, in the contract's
    /// order).
    pub fn brake_from_phases(
        t_star: f64,
        gamma: f64,
        gamma_dot: f64,
        gamma_ddot: f64,
        phase: [f64; 3],
        jerk: [f64; 3],
    ) -> Self {
        Self {
            kind: StopLaw::Brake as u32,
            reserved: 0,
            t_star,
            gamma,
            gamma_dot,
            gamma_ddot,
            t_s: (phase[0] + phase[1]) + phase[2],
            phase,
            jerk,
        }
    }

    /// The shortest jerk-limited brake from `(γ*, γ̇*, γ̈*)` at `t*` with a
    /// peak deceleration of at most `decel` and ramp jerks of at most
    /// `jerk` ([`crate::brake::brake_phases`]); `None` for bad arguments.
    pub fn brake(
        t_star: f64,
        gamma: f64,
        gamma_dot: f64,
        gamma_ddot: f64,
        decel: f64,
        jerk: f64,
    ) -> Option<Self> {
        Self::sloped_brake(t_star, gamma, gamma_dot, gamma_ddot, decel, decel, jerk)
    }

    /// The jerk-limited brake whose deceleration runs linearly from
    /// `decel_in` to `decel_out` between its ramps
    /// ([`crate::brake::sloped_brake_phases`]); `None` for bad arguments.
    pub fn sloped_brake(
        t_star: f64,
        gamma: f64,
        gamma_dot: f64,
        gamma_ddot: f64,
        decel_in: f64,
        decel_out: f64,
        jerk: f64,
    ) -> Option<Self> {
        let (phase, jerks) = sloped_brake_phases(gamma_dot, gamma_ddot, decel_in, decel_out, jerk)?;
        Some(Self::brake_from_phases(
            t_star, gamma, gamma_dot, gamma_ddot, phase, jerks,
        ))
    }

    /// The plan's law (`None` for an unknown `kind`).
    pub fn law(&self) -> Option<StopLaw> {
        StopLaw::from_u32(self.kind)
    }

    fn is_brake(&self) -> bool {
        self.kind == StopLaw::Brake as u32
    }

    /// What a receiver checks before executing a plan: a known law, every
    /// field finite, `t_s ≥ 0`, `γ̇* ≥ 0`, the reserved fields 0, and for
    /// a brake phases ≥ 0 whose sum is `t_s`.
    pub fn validate(&self) -> Result<(), PlanError> {
        let law = self.law().ok_or(PlanError::UnknownLaw)?;
        let all = [
            self.t_star,
            self.gamma,
            self.gamma_dot,
            self.gamma_ddot,
            self.t_s,
        ];
        if all
            .iter()
            .chain(self.phase.iter())
            .chain(self.jerk.iter())
            .any(|x| !x.is_finite())
        {
            return Err(PlanError::NotFinite);
        }
        if self.reserved != 0 {
            return Err(PlanError::Reserved);
        }
        if self.t_s < 0.0 || self.gamma_dot < 0.0 {
            return Err(PlanError::Negative);
        }
        match law {
            StopLaw::Quintic => {
                if self.phase.iter().chain(self.jerk.iter()).any(|x| *x != 0.0) {
                    return Err(PlanError::Reserved);
                }
            }
            StopLaw::Brake => {
                if self.phase.iter().any(|d| *d < 0.0) {
                    return Err(PlanError::Negative);
                }
                if self.t_s != (self.phase[0] + self.phase[1]) + self.phase[2] {
                    return Err(PlanError::PhaseSum);
                }
            }
        }
        Ok(())
    }

    /// Path distance covered by the stop, in γ: `2v₀T/5 + a₀T²/20` for
    /// the quintic, the phases' sum for the brake.
    pub fn distance(&self) -> f64 {
        if self.is_brake() {
            return self.brake_end() - self.gamma;
        }
        let t = self.t_s;
        0.4 * self.gamma_dot * t + self.gamma_ddot * t * t / 20.0
    }

    fn brake_end(&self) -> f64 {
        phase_states(
            self.gamma,
            self.gamma_dot,
            self.gamma_ddot,
            &self.phase,
            &self.jerk,
        )[3]
        .0
    }

    /// Whether the stop would run backwards along the path at some time
    /// (for the brake: `γ̇ < −1e-9` somewhere, the rounding a law is
    /// allowed, `TimingLaw::validate`).
    pub fn reverses(&self) -> bool {
        if self.is_brake() {
            let s = phase_states(
                self.gamma,
                self.gamma_dot,
                self.gamma_ddot,
                &self.phase,
                &self.jerk,
            );
            return (0..3).any(|k| {
                !(min_rate(s[k].1, s[k].2, self.jerk[k], self.phase[k]) >= -REVERSAL_ROUNDING)
            });
        }
        self.gamma_dot < 0.0 || 4.0 * self.gamma_dot + self.gamma_ddot * self.t_s < 0.0
    }

    /// The interior switch times of a brake (absolute, s), where its jerk
    /// changes: `t* + d₀` and `t* + d₀ + d₁` if inside `(t*, t* + t_s)`;
    /// the count in use first. None for a quintic.
    pub fn switch_times(&self) -> (usize, [f64; 2]) {
        let mut out = [0.0; 2];
        let mut n = 0;
        if self.is_brake() {
            let c = [self.phase[0], self.phase[0] + self.phase[1]];
            for ck in c {
                if ck > 0.0 && ck < self.t_s && (n == 0 || ck > c[0]) {
                    out[n] = self.t_star + ck;
                    n += 1;
                }
            }
        }
        (n, out)
    }

    /// How close (s) a time may lie to a brake's switch (or its end) and
    /// count as on it: the rounding of `t* + c` against `c`, a few ulps
    /// of the clock time, and 1 ps.
    pub fn switch_tolerance(&self) -> f64 {
        8.0 * f64::EPSILON * (self.t_star.abs() + self.t_s.abs()) + 1e-12
    }

    /// The jerk just before and just after `t`: they differ at a brake's
    /// switches and at its end (a time within
    /// [`Self::switch_tolerance`] of one counts as on it); the quintic's
    /// jerk is continuous.
    pub fn jerk_sides(&self, t: f64) -> (f64, f64) {
        let here = self.eval(t).gamma_dddot;
        if !self.is_brake() || !(self.t_s > 0.0) {
            return (here, here);
        }
        let tau = t - self.t_star;
        let tol = self.switch_tolerance();
        if tau <= tol {
            return (here, self.jerk[0]);
        }
        // The phases before and after each boundary (empty phases skipped).
        let last = (0..3).rev().find(|&k| self.phase[k] > 0.0).unwrap_or(2);
        if (tau - self.t_s).abs() <= tol || tau >= self.t_s {
            return (self.jerk[last], 0.0);
        }
        // On a boundary between two non-empty phases?
        let mut c = 0.0;
        let mut prev: Option<usize> = None;
        for k in 0..3 {
            if self.phase[k] <= 0.0 {
                continue;
            }
            if let Some(p) = prev
                && (tau - c).abs() <= tol
            {
                return (self.jerk[p], self.jerk[k]);
            }
            c += self.phase[k];
            prev = Some(k);
        }
        (here, here)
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

    /// `γ_s` and derivatives at `t` (s of `CLOCK_MONOTONIC`). Before `t*`
    /// the plan's start state is returned (the caller follows its nominal
    /// law there); after `t* + t_s` the robot rests at the final `γ`.
    pub fn eval(&self, t: f64) -> TimingPoint {
        if self.is_brake() {
            return self.eval_brake(t);
        }
        self.eval_quintic(t)
    }

    fn eval_brake(&self, t: f64) -> TimingPoint {
        let big_t = self.t_s;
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
                gamma_dot: self.gamma_dot,
                gamma_ddot: self.gamma_ddot,
                gamma_dddot: self.jerk[0],
            };
        }
        let s = phase_states(
            self.gamma,
            self.gamma_dot,
            self.gamma_ddot,
            &self.phase,
            &self.jerk,
        );
        // At (or, by rounding of (t* + T) − t*, within a few ulps of the
        // clock of) the end: at rest exactly.
        if tau >= big_t - self.switch_tolerance() {
            return TimingPoint {
                gamma: s[3].0,
                ..Default::default()
            };
        }
        let (c1, c2) = (self.phase[0], self.phase[0] + self.phase[1]);
        let (k, u) = if tau < c1 {
            (0, tau)
        } else if tau < c2 {
            (1, tau - c1)
        } else {
            (2, tau - c2)
        };
        let (g, v, a) = crate::brake::advance(s[k].0, s[k].1, s[k].2, self.jerk[k], u);
        TimingPoint {
            gamma: g,
            gamma_dot: v,
            gamma_ddot: a,
            gamma_dddot: self.jerk[k],
        }
    }

    fn eval_quintic(&self, t: f64) -> TimingPoint {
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

    fn brakes() -> [StopPlan; 5] {
        [
            StopPlan::brake(3.0, 0.4, 0.8, 0.0, 4.0, 2000.0).unwrap(),
            StopPlan::brake(3.0, 0.4, 0.8, 1.5, 4.0, 2000.0).unwrap(),
            StopPlan::brake(3.0, 0.4, 0.8, -6.0, 4.0, 2000.0).unwrap(),
            StopPlan::brake(1e5, 0.9, 0.01, 0.0, 4.0, 2000.0).unwrap(),
            StopPlan::brake(7.0, 0.2, 1e-4, -1.0, 4.0, 2000.0).unwrap(),
        ]
    }

    /// The brake starts from the law's state, keeps γ̈ continuous, ends at
    /// rest with γ̇ and γ̈ both 0, never reverses, and validates.
    #[test]
    fn a_brake_starts_on_the_law_and_ends_at_rest_on_the_path() {
        for p in brakes() {
            assert_eq!(p.law(), Some(StopLaw::Brake));
            assert_eq!(p.validate(), Ok(()));
            assert!(!p.reverses(), "{p:?}");
            let s = p.eval(p.t_star + 1e-12);
            assert!((s.gamma_dot - p.gamma_dot).abs() < 1e-9);
            assert!((s.gamma_ddot - p.gamma_ddot).abs() < 1e-6);
            let e = p.eval(p.t_star + p.t_s * (1.0 - 1e-9));
            assert!(
                e.gamma_dot.abs() < 1e-9 && e.gamma_ddot.abs() < 1e-5,
                "{e:?}"
            );
            let end = p.eval(p.t_star + p.t_s);
            assert_eq!(
                (end.gamma_dot, end.gamma_ddot, end.gamma_dddot),
                (0.0, 0.0, 0.0)
            );
            assert!((end.gamma - p.gamma - p.distance()).abs() < 1e-15);
            // γ̈ continuous across the switches; the jerk jumps there.
            let (n, sw) = p.switch_times();
            for &t in &sw[..n] {
                let (l, r) = (p.eval(t - 1e-9), p.eval(t + 1e-9));
                assert!((l.gamma_ddot - r.gamma_ddot).abs() < 1e-4, "{p:?}");
                let (jl, jr) = p.jerk_sides(t);
                assert_eq!((jl, jr), (l.gamma_dddot, r.gamma_dddot), "{p:?}");
            }
        }
    }

    #[test]
    fn brake_derivatives_are_consistent_with_finite_differences() {
        for p in brakes() {
            // (Relative to t*: at t* = 1e5 s the clock's ulp is 1.5e-11 s.)
            let p = StopPlan { t_star: 0.5, ..p };
            let h = 1e-7 * p.t_s;
            for k in 1..50 {
                let t = p.t_star + p.t_s * k as f64 / 50.0;
                let (a, b, c) = (p.eval(t - h), p.eval(t), p.eval(t + h));
                let tol = 1e-6 * (1.0 + b.gamma_dot.abs() / p.t_s);
                assert!(((c.gamma - a.gamma) / (2.0 * h) - b.gamma_dot).abs() < tol);
                let tol = 1e-5 * (1.0 + b.gamma_ddot.abs() + p.gamma_dot / p.t_s);
                assert!(((c.gamma_dot - a.gamma_dot) / (2.0 * h) - b.gamma_ddot).abs() < tol);
            }
        }
    }

    #[test]
    fn plans_that_cannot_be_executed_are_refused() {
        let good = brakes()[0];
        let mut p = good;
        p.kind = 7;
        assert_eq!(p.validate(), Err(PlanError::UnknownLaw));
        p = good;
        p.t_s += 1e-9;
        assert_eq!(p.validate(), Err(PlanError::PhaseSum));
        p = good;
        p.phase[1] = f64::NAN;
        assert_eq!(p.validate(), Err(PlanError::NotFinite));
        p = good;
        p.phase = [-1e-3, 0.01, 0.002];
        p.t_s = (p.phase[0] + p.phase[1]) + p.phase[2];
        assert_eq!(p.validate(), Err(PlanError::Negative));
        let mut q = StopPlan::new(0.0, 0.5, 0.1, 0.0, 0.2);
        assert_eq!(q.validate(), Ok(()));
        q.jerk[0] = 1.0;
        assert_eq!(q.validate(), Err(PlanError::Reserved));
        assert_eq!(StopLaw::parse("brake"), Some(StopLaw::Brake));
        assert_eq!(
            StopLaw::parse("quintic").map(StopLaw::name),
            Some("quintic")
        );
        assert_eq!(StopLaw::parse("cubic"), None);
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
    fn s_14_longest_own_stop_ends_on_the_path() {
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
