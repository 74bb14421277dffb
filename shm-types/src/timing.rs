//! The timing law `γ(t)`: a piecewise polynomial of degree ≤ 5 in time on
//! at most [`MAX_TIMING_SEGMENTS`] segments, twice continuously
//! differentiable, never decreasing. Before its first break it holds its
//! start, after its last break its end (both at rest in `γ`).

use crate::path::PathError;
use crate::poly::{POLY_COEFFS, close, eval3};
use iceoryx2::prelude::ZeroCopySend;

/// Maximum number of timing-law segments.
pub const MAX_TIMING_SEGMENTS: usize = 16;

const TOL: f64 = 1e-9;

/// How far outside `[0, 1]` a `γ` (dimensionless) may round (a law's ends, a robot
/// state's `γ`): the path holds its end points beyond them.
pub const GAMMA_ROUNDING: f64 = 1e-9;

/// `γ` and its time derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingPoint {
    /// `γ` (dimensionless).
    pub gamma: f64,
    /// `γ̇`, 1/s.
    pub gamma_dot: f64,
    /// `γ̈`, 1/s².
    pub gamma_ddot: f64,
    /// `d³γ/dt³`, 1/s³.
    pub gamma_dddot: f64,
}

/// A timing law, plain data (`#[repr(C)]`, fixed size).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::TimingLaw::v1")]
pub struct TimingLaw {
    /// Segments in use.
    pub n_segments: u32,
    /// Padding (zero).
    pub reserved: u32,
    /// Segment start times, s of `CLOCK_MONOTONIC` (a stamp in ns times
    /// 1e-9; not ns, not relative to anything), strictly increasing; the
    /// last entry in use is the end time.
    pub breaks: [f64; MAX_TIMING_SEGMENTS + 1],
    /// `coeffs[k][n]`: power-form coefficients in `τ = t − breaks[k]` (s):
    /// `γ = Σ coeffs[k][n] τⁿ`, so `coeffs[k][n]` is in 1/sⁿ.
    pub coeffs: [[f64; POLY_COEFFS]; MAX_TIMING_SEGMENTS],
}

impl Default for TimingLaw {
    fn default() -> Self {
        Self {
            n_segments: 0,
            reserved: 0,
            breaks: [0.0; MAX_TIMING_SEGMENTS + 1],
            coeffs: [[0.0; POLY_COEFFS]; MAX_TIMING_SEGMENTS],
        }
    }
}

impl TimingLaw {
    /// A law from breaks and coefficients, validated.
    pub fn new(breaks: &[f64], coeffs: &[[f64; POLY_COEFFS]]) -> Result<Self, PathError> {
        let n = coeffs.len();
        if n == 0 || n > MAX_TIMING_SEGMENTS || breaks.len() != n + 1 {
            return Err(PathError::SegmentCount {
                found: n,
                max: MAX_TIMING_SEGMENTS,
            });
        }
        let mut l = TimingLaw {
            n_segments: n as u32,
            ..Default::default()
        };
        l.breaks[..=n].copy_from_slice(breaks);
        l.coeffs[..n].copy_from_slice(coeffs);
        l.validate()?;
        Ok(l)
    }

    /// `γ` from 0 to 1 ending at rest: constant rate from `t_start`, then
    /// from `t_brake` the C² brake `γ̇ = v (1 − 3u² + 2u³)`,
    /// `u = (t − t_brake)/(t_end − t_brake)`, to rest at `γ = 1` at `t_end`.
    /// The rate is `v = 1 / ((t_brake − t_start) + (t_end − t_brake)/2)`; the
    /// brake starts at `γ_b = v (t_brake − t_start)` ([`Self::brake_start`]).
    pub fn to_rest(t_start: f64, t_brake: f64, t_end: f64) -> Result<Self, PathError> {
        if !(t_start < t_brake && t_brake < t_end) {
            return Err(PathError::BadBreaks);
        }
        let (cruise, d) = (t_brake - t_start, t_end - t_brake);
        let v = 1.0 / (cruise + 0.5 * d);
        let g_b = v * cruise;
        Self::new(
            &[t_start, t_brake, t_end],
            &[
                [0.0, v, 0.0, 0.0, 0.0, 0.0],
                [g_b, v, 0.0, -v / (d * d), v / (2.0 * d * d * d), 0.0],
            ],
        )
    }

    /// Where the brake of a [`Self::to_rest`] law starts, `γ_b`.
    pub fn brake_start(t_start: f64, t_brake: f64, t_end: f64) -> f64 {
        let cruise = t_brake - t_start;
        cruise / (cruise + 0.5 * (t_end - t_brake))
    }

    /// A law that holds `γ` (at rest) at all times.
    pub fn hold(t: f64, gamma: f64) -> Result<Self, PathError> {
        Self::new(&[t, t + 1.0], &[[gamma, 0.0, 0.0, 0.0, 0.0, 0.0]])
    }

    /// Check a law (e.g. one received over shared memory): finite, breaks
    /// increasing, C² at interior breaks, `γ̇ ≥ 0` at the breaks and at
    /// 8 points inside each segment, `γ` within `[0, 1]` (to
    /// [`GAMMA_ROUNDING`]), and at rest at its end (`γ̇ = γ̈ = 0` at the last
    /// break, to 1e-9): after its last break a law holds its end, so a law
    /// still moving there would ask the robot to stop in no time.
    pub fn validate(&self) -> Result<(), PathError> {
        let n = self.n_segments as usize;
        if n == 0 || n > MAX_TIMING_SEGMENTS {
            return Err(PathError::SegmentCount {
                found: n,
                max: MAX_TIMING_SEGMENTS,
            });
        }
        let b = &self.breaks[..=n];
        if b.iter().any(|x| !x.is_finite())
            || self.coeffs[..n].iter().flatten().any(|x| !x.is_finite())
        {
            return Err(PathError::NotFinite);
        }
        if b.windows(2).any(|w| w[1] <= w[0]) {
            return Err(PathError::BadBreaks);
        }
        for k in 0..n {
            // The local variable is time since the segment's start, s.
            let h = b[k + 1] - b[k];
            if h < crate::path::MIN_SEGMENT || !crate::path::terms_bounded(&self.coeffs[k], h) {
                return Err(PathError::OutOfBounds { segment: k });
            }
        }
        for k in 0..n {
            let h = b[k + 1] - b[k];
            for m in 0..=8 {
                let v = eval3(&self.coeffs[k], h * m as f64 / 8.0)[1];
                if v < -TOL {
                    return Err(PathError::Decreasing);
                }
            }
            if k > 0 {
                let l = eval3(&self.coeffs[k - 1], b[k] - b[k - 1]);
                let r = eval3(&self.coeffs[k], 0.0);
                for o in 0..3 {
                    if !close(l[o], r[o], TOL) {
                        return Err(PathError::Discontinuous {
                            index: k,
                            order: o as u8,
                        });
                    }
                }
            }
        }
        let first = eval3(&self.coeffs[0], 0.0)[0];
        let last = eval3(&self.coeffs[n - 1], b[n] - b[n - 1]);
        if !(first >= -GAMMA_ROUNDING && last[0] <= 1.0 + GAMMA_ROUNDING) {
            return Err(PathError::OutsidePath);
        }
        if !(close(last[1], 0.0, TOL) && close(last[2], 0.0, TOL)) {
            return Err(PathError::NotAtRestAtEnd);
        }
        Ok(())
    }

    /// Start time, s of `CLOCK_MONOTONIC`.
    pub fn start(&self) -> f64 {
        self.breaks[0]
    }

    /// End time, s of `CLOCK_MONOTONIC`.
    pub fn end(&self) -> f64 {
        let n = (self.n_segments as usize).clamp(1, MAX_TIMING_SEGMENTS);
        self.breaks[n]
    }

    /// `γ`, `γ̇`, `γ̈`, `γ⃛` at time `t` (s of `CLOCK_MONOTONIC`).
    pub fn eval(&self, t: f64) -> TimingPoint {
        let n = (self.n_segments as usize).clamp(1, MAX_TIMING_SEGMENTS);
        if t.is_nan() || t <= self.breaks[0] {
            let v = eval3(&self.coeffs[0], 0.0)[0];
            return TimingPoint {
                gamma: v,
                ..Default::default()
            };
        }
        if t >= self.breaks[n] {
            let v = eval3(&self.coeffs[n - 1], self.breaks[n] - self.breaks[n - 1])[0];
            return TimingPoint {
                gamma: v,
                ..Default::default()
            };
        }
        let mut k = 0;
        while k + 1 < n && t >= self.breaks[k + 1] {
            k += 1;
        }
        let [g, d1, d2, d3] = eval3(&self.coeffs[k], t - self.breaks[k]);
        TimingPoint {
            gamma: g,
            gamma_dot: d1,
            gamma_ddot: d2,
            gamma_dddot: d3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MAX_TERM, MIN_SEGMENT};

    /// Constant rate 1/d from `t0`: the law that does not end at rest.
    fn constant_rate(t0: f64, t1: f64) -> TimingLaw {
        let mut l = TimingLaw {
            n_segments: 1,
            ..Default::default()
        };
        l.breaks[..2].copy_from_slice(&[t0, t1]);
        l.coeffs[0] = [0.0, 1.0 / (t1 - t0), 0.0, 0.0, 0.0, 0.0];
        l
    }

    #[test]
    fn a_law_to_rest_cruises_brakes_and_holds_its_ends_outside() {
        let sut = TimingLaw::to_rest(2.0, 11.0, 13.0).unwrap();
        // v = 1 / (9 + 1) = 0.1; the brake starts at γ = 0.9.
        assert!((sut.eval(7.0).gamma - 0.5).abs() < 1e-15);
        assert!((sut.eval(7.0).gamma_dot - 0.1).abs() < 1e-15);
        assert!((TimingLaw::brake_start(2.0, 11.0, 13.0) - 0.9).abs() < 1e-15);
        assert!((sut.eval(11.0).gamma - 0.9).abs() < 1e-15);
        let end = sut.eval(13.0 - 1e-9);
        assert!((end.gamma - 1.0).abs() < 1e-12 && end.gamma_dot.abs() < 1e-9);
        assert_eq!(
            sut.eval(1.0),
            TimingPoint {
                gamma: 0.0,
                ..Default::default()
            }
        );
        assert_eq!(sut.eval(14.0).gamma, 1.0);
        assert_eq!(sut.eval(14.0).gamma_dot, 0.0);
        // Never faster than the cruise rate, never backwards.
        for k in 0..=1100 {
            let p = sut.eval(2.0 + k as f64 * 0.01);
            assert!(p.gamma_dot >= 0.0 && p.gamma_dot <= 0.1 + 1e-15, "{p:?}");
        }
        let h = TimingLaw::hold(5.0, 0.3).unwrap();
        for t in [0.0, 5.5, 100.0] {
            assert_eq!(h.eval(t).gamma, 0.3);
            assert_eq!(h.eval(t).gamma_dot, 0.0);
        }
    }

    /// Issue 10, item 4: a law that reaches its end still moving (a stop
    /// engaged just before it ran past γ = 1) is rejected, and so is one
    /// that leaves [0, 1].
    #[test]
    fn a_law_must_end_at_rest_and_stay_on_the_path() {
        assert_eq!(
            constant_rate(0.0, 10.0).validate(),
            Err(PathError::NotAtRestAtEnd)
        );
        // Ends at rest but at γ = 1.5.
        let mut far = TimingLaw::to_rest(0.0, 9.0, 11.0).unwrap();
        for c in far.coeffs[..2].iter_mut() {
            c[0] *= 1.5;
            c[1] *= 1.5;
            c[3] *= 1.5;
            c[4] *= 1.5;
        }
        assert_eq!(far.validate(), Err(PathError::OutsidePath));
        let mut below = TimingLaw::hold(0.0, 0.0).unwrap();
        below.coeffs[0][0] = -1e-6;
        assert_eq!(below.validate(), Err(PathError::OutsidePath));
        below.coeffs[0][0] = -0.5 * GAMMA_ROUNDING;
        assert_eq!(below.validate(), Ok(()));
        assert!(TimingLaw::to_rest(0.0, 0.0, 1.0).is_err());
    }

    #[test]
    fn a_smooth_ramp_then_constant_rate_is_accepted_and_a_jump_is_not() {
        // Ramp: γ̇ = v (3u² − 2u³) over T, then constant rate v.
        let (v, t) = (0.1, 0.5);
        let ramp = [0.0, 0.0, 0.0, v / (t * t), -v / (2.0 * t * t * t), 0.0];
        let g1 = v * t / 2.0;
        let g2 = g1 + v * (5.0 - t);
        let brake = [g2, v, 0.0, -v, v / 2.0, 0.0];
        let sut = TimingLaw::new(
            &[0.0, t, 5.0, 6.0],
            &[ramp, [g1, v, 0.0, 0.0, 0.0, 0.0], brake],
        )
        .unwrap();
        assert!((sut.eval(t).gamma - g1).abs() < 1e-12);
        let bad = TimingLaw::new(
            &[0.0, t, 5.0, 6.0],
            &[ramp, [g1, 2.0 * v, 0.0, 0.0, 0.0, 0.0], brake],
        );
        assert_eq!(
            bad.unwrap_err(),
            PathError::Discontinuous { index: 1, order: 1 }
        );
        let back = TimingLaw::new(&[0.0, 1.0], &[[0.0, -0.1, 0.0, 0.0, 0.0, 0.0]]);
        assert_eq!(back.unwrap_err(), PathError::Decreasing);
    }

    #[test]
    fn a_law_that_could_overflow_is_rejected() {
        // Finite coefficients whose terms overflow over the segment (the
        // fuzzer's finding A: γ̇ = +∞ at a stamp inside it).
        let mut sut = constant_rate(100.0, 110.0);
        sut.coeffs[0][2] = 1e308;
        assert_eq!(sut.validate(), Err(PathError::OutOfBounds { segment: 0 }));
        sut.coeffs[0][2] = 1e11; // 1e11 · (10 s)² > 1e12
        assert_eq!(sut.validate(), Err(PathError::OutOfBounds { segment: 0 }));
        let short = TimingLaw::new(&[0.0, 1e-10], &[[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]);
        assert_eq!(short.unwrap_err(), PathError::OutOfBounds { segment: 0 });
        // The largest legal terms keep every derivative finite.
        let h = MIN_SEGMENT;
        let c: [f64; 6] = core::array::from_fn(|k| 0.5 * MAX_TERM / h.powi(k as i32));
        let mut edge = constant_rate(0.0, h);
        edge.coeffs[0] = c;
        assert!(!matches!(
            edge.validate(),
            Err(PathError::OutOfBounds { .. })
        ));
        let p = edge.eval(h * 0.999);
        assert!(p.gamma.is_finite() && p.gamma_dot.is_finite() && p.gamma_ddot.is_finite());
    }
}
