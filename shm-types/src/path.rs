//! The joint-space path `q(γ)`, `γ ∈ [0, 1]`: per joint a piecewise
//! polynomial of degree ≤ 5 on at most [`MAX_PATH_SEGMENTS`] segments.
//!
//! Segment `k` spans `[breaks[k], breaks[k+1]]`; its coefficients are in
//! the local variable `s = (γ − breaks[k]) / (breaks[k+1] − breaks[k]) ∈
//! [0, 1]`. Construction checks that the path is twice continuously
//! differentiable (`q`, `q′`, `q″` continuous at every interior break,
//! relative tolerance 1e-9): a kink would be a velocity jump when a stop
//! carries the robot across it.

use crate::MAX_DOF;
use crate::poly::{POLY_COEFFS, close, eval3};
use iceoryx2::prelude::ZeroCopySend;

/// Maximum number of path segments (a start pose and 15 waypoints).
pub const MAX_PATH_SEGMENTS: usize = 16;

const TOL: f64 = 1e-9;

/// Why a path or timing law was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathError {
    /// No segment, or more than the fixed capacity.
    SegmentCount {
        /// Segments given.
        found: usize,
        /// Capacity.
        max: usize,
    },
    /// A number is NaN or infinite.
    NotFinite,
    /// Breaks must increase strictly (and a path's run from 0 to 1).
    BadBreaks,
    /// Value or a derivative jumps at interior break `index`.
    Discontinuous {
        /// Index of the break.
        index: usize,
        /// 0 value, 1 first, 2 second derivative.
        order: u8,
    },
    /// A timing law must not run backwards along the path.
    Decreasing,
    /// A segment shorter than [`MIN_SEGMENT`], or a polynomial term larger
    /// than [`MAX_TERM`] over its segment: evaluating it could overflow.
    OutOfBounds {
        /// Index of the segment.
        segment: usize,
    },
    /// A timing law leaves `[0, 1]` (the path ends at 1).
    OutsidePath,
    /// A timing law does not end at rest (`γ̇ = γ̈ = 0` at its last break):
    /// a robot following it would have to stop in no time where it ends.
    NotAtRestAtEnd,
    /// A path's joint count is 0 or above [`MAX_DOF`], its waypoints
    /// differ in length, or a coefficient of a joint beyond it is not zero.
    Dof {
        /// Joints given.
        found: usize,
    },
}

/// Shortest segment of a path (in γ, dimensionless) or a timing law (in
/// s).
pub const MIN_SEGMENT: f64 = 1e-9;

/// Largest magnitude of one polynomial term `c_k h^k` over its segment
/// (in the unit of the polynomial: rad for a path, where `h = 1` in the
/// local variable; dimensionless `γ` for a timing law, `h` in s).
/// With [`MIN_SEGMENT`] this keeps every value and derivative up to the
/// third finite (≤ 6·10¹² / 10⁻²⁷): no overflow, no NaN, whatever the
/// coefficients.
pub const MAX_TERM: f64 = 1e12;

/// Every term `c_k h^k` of a segment of length `h` within [`MAX_TERM`]
/// (false for NaN as well).
pub(crate) fn terms_bounded(c: &[f64], h: f64) -> bool {
    let mut hk = 1.0;
    for &ck in c {
        if !(ck.abs() * hk <= MAX_TERM) {
            return false;
        }
        hk *= h;
    }
    true
}

/// The common length of `rows` (between 1 and [`MAX_DOF`]).
fn uniform_len<R: AsRef<[T]>, T>(rows: &[R]) -> Result<usize, PathError> {
    let dof = rows.first().map_or(0, |r| r.as_ref().len());
    if dof == 0 || dof > MAX_DOF || rows.iter().any(|r| r.as_ref().len() != dof) {
        return Err(PathError::Dof { found: dof });
    }
    Ok(dof)
}

impl core::fmt::Display for PathError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PathError::SegmentCount { found, max } => {
                write!(f, "{found} segments; between 1 and {max} are supported")
            }
            PathError::NotFinite => write!(f, "a coefficient or break is NaN or infinite"),
            PathError::BadBreaks => {
                write!(f, "breaks must increase strictly (a path's from 0 to 1)")
            }
            PathError::Discontinuous { index, order } => {
                write!(
                    f,
                    "derivative {order} jumps at break {index}; the law must be twice continuously differentiable"
                )
            }
            PathError::Decreasing => write!(f, "the timing law runs backwards (negative rate)"),
            PathError::OutOfBounds { segment } => write!(
                f,
                "segment {segment} is shorter than {MIN_SEGMENT:e} or has a term beyond {MAX_TERM:e}"
            ),
            PathError::OutsidePath => {
                write!(f, "the timing law leaves the path (γ outside [0, 1])")
            }
            PathError::Dof { found } => write!(
                f,
                "{found} joints (or unused joints with coefficients); between 1 and {MAX_DOF} are supported"
            ),
            PathError::NotAtRestAtEnd => write!(
                f,
                "the timing law does not end at rest (γ̇ and γ̈ must vanish at its last break)"
            ),
        }
    }
}

impl core::error::Error for PathError {}

/// Position and derivatives with respect to `γ` of the path at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathPoint {
    /// `q(γ)`, rad.
    pub q: [f64; MAX_DOF],
    /// `q′(γ) = dq/dγ`, rad (per unit of γ; times γ̇ gives rad/s).
    pub dq: [f64; MAX_DOF],
    /// `q″(γ)`, rad (per unit of γ²).
    pub ddq: [f64; MAX_DOF],
    /// `q‴(γ)`, rad (per unit of γ³).
    pub dddq: [f64; MAX_DOF],
}

/// A joint-space path, plain data (`#[repr(C)]`, fixed size).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::JointPath::v2")]
pub struct JointPath {
    /// Segments in use.
    pub n_segments: u32,
    /// Joints in use (≤ [`MAX_DOF`]); the coefficients of the others are
    /// zero.
    pub dof: u32,
    /// `breaks[0] = 0 < … < breaks[n_segments] = 1`, values of `γ`
    /// (dimensionless).
    pub breaks: [f64; MAX_PATH_SEGMENTS + 1],
    /// `coeffs[k][joint][n]`: power-form coefficients in the local
    /// variable `s ∈ [0, 1]` of segment `k`: `q = Σ coeffs[k][joint][n] sⁿ`,
    /// rad (`s` is dimensionless, so every coefficient is in rad).
    pub coeffs: [[[f64; POLY_COEFFS]; MAX_DOF]; MAX_PATH_SEGMENTS],
}

impl Default for JointPath {
    fn default() -> Self {
        Self {
            n_segments: 0,
            dof: 0,
            breaks: [0.0; MAX_PATH_SEGMENTS + 1],
            coeffs: [[[0.0; POLY_COEFFS]; MAX_DOF]; MAX_PATH_SEGMENTS],
        }
    }
}

impl JointPath {
    /// A path from breaks and coefficients, validated.
    /// `coeffs[k][joint]` for the path's joints (each segment the same
    /// count, at most [`MAX_DOF`]).
    pub fn new<C: AsRef<[[f64; POLY_COEFFS]]>>(
        breaks: &[f64],
        coeffs: &[C],
    ) -> Result<Self, PathError> {
        let n = coeffs.len();
        if n == 0 || n > MAX_PATH_SEGMENTS || breaks.len() != n + 1 {
            return Err(PathError::SegmentCount {
                found: n,
                max: MAX_PATH_SEGMENTS,
            });
        }
        let dof = uniform_len(coeffs)?;
        let mut p = JointPath {
            n_segments: n as u32,
            dof: dof as u32,
            ..Default::default()
        };
        p.breaks[..=n].copy_from_slice(breaks);
        for (k, c) in coeffs.iter().enumerate() {
            p.coeffs[k][..dof].copy_from_slice(c.as_ref());
        }
        p.validate()?;
        Ok(p)
    }

    /// The reference path through `waypoints`: segment `k` is the
    /// rest-to-rest quintic blend `q_k + (q_{k+1} − q_k)(10s³ − 15s⁴ + 6s⁵)`,
    /// segments of equal length in `γ`. With a linear timing law each leg
    /// is a rest-to-rest quintic in time (docs/method.md §6), and `q′ = q″ = 0`
    /// at every waypoint.
    /// Each waypoint holds the path's joints (the same count, at most
    /// [`MAX_DOF`]).
    pub fn rest_to_rest<W: AsRef<[f64]>>(waypoints: &[W]) -> Result<Self, PathError> {
        let n = waypoints.len().saturating_sub(1);
        if n == 0 || n > MAX_PATH_SEGMENTS {
            return Err(PathError::SegmentCount {
                found: n,
                max: MAX_PATH_SEGMENTS,
            });
        }
        let dof = uniform_len(waypoints)?;
        let w = |k: usize, j: usize| waypoints[k].as_ref()[j];
        let mut p = JointPath {
            n_segments: n as u32,
            dof: dof as u32,
            ..Default::default()
        };
        for k in 0..=n {
            p.breaks[k] = k as f64 / n as f64;
        }
        p.breaks[n] = 1.0;
        for k in 0..n {
            for j in 0..dof {
                let (a, d) = (w(k, j), w(k + 1, j) - w(k, j));
                p.coeffs[k][j] = [a, 0.0, 0.0, 10.0 * d, -15.0 * d, 6.0 * d];
            }
        }
        p.validate()?;
        Ok(p)
    }

    /// [`Self::rest_to_rest`] over `[0, hold_from]`, then one segment that
    /// holds the last waypoint over `[hold_from, 1]` (`q′ = q″ = 0`: the
    /// path stays C²). A timing law must end at rest; over the hold it can
    /// brake `γ` while the arm already stands at its last waypoint, so each
    /// leg stays exactly the rest-to-rest quintic in time.
    pub fn rest_to_rest_with_hold<W: AsRef<[f64]>>(
        waypoints: &[W],
        hold_from: f64,
    ) -> Result<Self, PathError> {
        let n = waypoints.len().saturating_sub(1);
        if n == 0 || n + 1 > MAX_PATH_SEGMENTS {
            return Err(PathError::SegmentCount {
                found: n + 1,
                max: MAX_PATH_SEGMENTS,
            });
        }
        if !(hold_from > 0.0 && hold_from < 1.0) {
            return Err(PathError::BadBreaks);
        }
        let dof = uniform_len(waypoints)?;
        let w = |k: usize, j: usize| waypoints[k].as_ref()[j];
        let mut p = JointPath {
            n_segments: (n + 1) as u32,
            dof: dof as u32,
            ..Default::default()
        };
        for k in 0..=n {
            p.breaks[k] = hold_from * k as f64 / n as f64;
        }
        p.breaks[n] = hold_from;
        p.breaks[n + 1] = 1.0;
        for k in 0..n {
            for j in 0..dof {
                let (a, d) = (w(k, j), w(k + 1, j) - w(k, j));
                p.coeffs[k][j] = [a, 0.0, 0.0, 10.0 * d, -15.0 * d, 6.0 * d];
            }
        }
        for j in 0..dof {
            p.coeffs[n][j] = [w(n, j), 0.0, 0.0, 0.0, 0.0, 0.0];
        }
        p.validate()?;
        Ok(p)
    }

    /// Check a path (e.g. one received over shared memory).
    pub fn validate(&self) -> Result<(), PathError> {
        let n = self.n_segments as usize;
        if n == 0 || n > MAX_PATH_SEGMENTS {
            return Err(PathError::SegmentCount {
                found: n,
                max: MAX_PATH_SEGMENTS,
            });
        }
        let dof = self.dof as usize;
        if dof == 0
            || dof > MAX_DOF
            || self.coeffs[..n]
                .iter()
                .any(|c| c[dof..].iter().flatten().any(|x| *x != 0.0))
        {
            return Err(PathError::Dof { found: dof });
        }
        let b = &self.breaks[..=n];
        if b.iter().any(|x| !x.is_finite())
            || self.coeffs[..n]
                .iter()
                .flatten()
                .flatten()
                .any(|x| !x.is_finite())
        {
            return Err(PathError::NotFinite);
        }
        if b[0] != 0.0 || b[n] != 1.0 || b.windows(2).any(|w| w[1] <= w[0]) {
            return Err(PathError::BadBreaks);
        }
        for k in 0..n {
            // The local variable runs over [0, 1].
            if b[k + 1] - b[k] < MIN_SEGMENT
                || self.coeffs[k].iter().any(|c| !terms_bounded(c, 1.0))
            {
                return Err(PathError::OutOfBounds { segment: k });
            }
        }
        for k in 1..n {
            let (h0, h1) = (b[k] - b[k - 1], b[k + 1] - b[k]);
            for j in 0..dof {
                let l = eval3(&self.coeffs[k - 1][j], 1.0);
                let r = eval3(&self.coeffs[k][j], 0.0);
                let scale = [1.0, 1.0 / h0, 1.0 / (h0 * h0)];
                let scale_r = [1.0, 1.0 / h1, 1.0 / (h1 * h1)];
                for o in 0..3 {
                    if !close(l[o] * scale[o], r[o] * scale_r[o], TOL) {
                        return Err(PathError::Discontinuous {
                            index: k,
                            order: o as u8,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Segment index and local variable for `γ` (clamped to `[0, 1]`).
    #[inline]
    fn locate(&self, gamma: f64) -> (usize, f64, f64) {
        let n = (self.n_segments as usize).clamp(1, MAX_PATH_SEGMENTS);
        let g = if gamma.is_nan() {
            0.0
        } else {
            gamma.clamp(0.0, 1.0)
        };
        let mut k = 0;
        while k + 1 < n && g >= self.breaks[k + 1] {
            k += 1;
        }
        let h = self.breaks[k + 1] - self.breaks[k];
        ((k), (g - self.breaks[k]) / h, h)
    }

    /// `q`, `q′`, `q″`, `q‴` at `γ` (clamped to `[0, 1]`).
    pub fn eval(&self, gamma: f64) -> PathPoint {
        let (k, s, h) = self.locate(gamma);
        let (i1, i2, i3) = (1.0 / h, 1.0 / (h * h), 1.0 / (h * h * h));
        let mut p = PathPoint::default();
        for j in 0..(self.dof as usize).min(MAX_DOF) {
            let [v, d1, d2, d3] = eval3(&self.coeffs[k][j], s);
            p.q[j] = v;
            p.dq[j] = d1 * i1;
            p.ddq[j] = d2 * i2;
            p.dddq[j] = d3 * i3;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tests' arm: 7 joints.
    const DOF: usize = 7;

    fn waypoints() -> [[f64; DOF]; 4] {
        [
            [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
            [0.5, 0.1, -0.4, -1.5, 0.3, 1.9, 0.2],
            [-0.4, 0.2, 0.3, -2.2, -0.5, 1.2, 1.0],
            [0.1, -0.1, 0.0, -1.8, 0.2, 1.5, 0.0],
        ]
    }

    #[test]
    fn rest_to_rest_path_passes_waypoints_at_rest() {
        let w = waypoints();
        let sut = JointPath::rest_to_rest(&w).unwrap();
        for (k, wp) in w.iter().enumerate() {
            let p = sut.eval(k as f64 / 3.0);
            for j in 0..DOF {
                assert!((p.q[j] - wp[j]).abs() < 1e-12);
                assert!(p.dq[j].abs() < 1e-9 && p.ddq[j].abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_hold_at_the_end_keeps_the_legs_and_stands_still() {
        let w = waypoints();
        let sut = JointPath::rest_to_rest_with_hold(&w, 0.99).unwrap();
        let plain = JointPath::rest_to_rest(&w).unwrap();
        for n in 0..=100 {
            let g = n as f64 / 100.0;
            let (a, b) = (sut.eval(0.99 * g), plain.eval(g));
            for j in 0..DOF {
                assert!((a.q[j] - b.q[j]).abs() < 1e-12);
            }
        }
        for g in [0.99, 0.995, 1.0] {
            let p = sut.eval(g);
            for j in 0..DOF {
                assert!((p.q[j] - w[3][j]).abs() < 1e-12 && p.dq[j] == 0.0 && p.ddq[j] == 0.0);
            }
        }
        assert!(JointPath::rest_to_rest_with_hold(&w, 1.0).is_err());
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let sut = JointPath::rest_to_rest(&waypoints()).unwrap();
        let (g, h) = (0.41, 1e-6);
        let (a, b, c) = (sut.eval(g - h), sut.eval(g), sut.eval(g + h));
        for j in 0..DOF {
            assert!(((c.q[j] - a.q[j]) / (2.0 * h) - b.dq[j]).abs() < 1e-6);
            assert!(((c.dq[j] - a.dq[j]) / (2.0 * h) - b.ddq[j]).abs() < 1e-5);
            assert!(((c.ddq[j] - a.ddq[j]) / (2.0 * h) - b.dddq[j]).abs() < 1e-3);
        }
    }

    #[test]
    fn a_kink_is_rejected() {
        // Two linear segments meeting at an angle: q′ jumps.
        let mut c = [[[0.0; POLY_COEFFS]; DOF]; 2];
        for j in 0..DOF {
            c[0][j] = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
            c[1][j] = [1.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        }
        let e = JointPath::new(&[0.0, 0.5, 1.0], &c).unwrap_err();
        assert_eq!(e, PathError::Discontinuous { index: 1, order: 1 });
    }

    #[test]
    fn bad_breaks_nan_and_capacity_are_rejected() {
        let c = [[[0.0; POLY_COEFFS]; DOF]; 2];
        assert_eq!(
            JointPath::new(&[0.0, 0.7, 0.6], &c).unwrap_err(),
            PathError::BadBreaks
        );
        assert_eq!(
            JointPath::new(&[0.0, 0.5, 0.9], &c).unwrap_err(),
            PathError::BadBreaks
        );
        let mut cn = c;
        cn[1][3][2] = f64::NAN;
        assert_eq!(
            JointPath::new(&[0.0, 0.5, 1.0], &cn).unwrap_err(),
            PathError::NotFinite
        );
        let many = [[0.0; DOF]; MAX_PATH_SEGMENTS + 2];
        assert!(matches!(
            JointPath::rest_to_rest(&many),
            Err(PathError::SegmentCount { .. })
        ));
        let mut p = JointPath::rest_to_rest(&waypoints()).unwrap();
        p.n_segments = 99;
        assert!(p.validate().is_err());
        // Evaluating a corrupted path does not panic.
        let _ = p.eval(0.5);
    }

    #[test]
    fn a_path_has_between_one_and_max_dof_joints_and_zero_beyond() {
        let six = JointPath::rest_to_rest(&[[0.0; 6], [0.4; 6]]).unwrap();
        assert_eq!(six.dof, 6);
        assert_eq!(six.eval(0.5).q[6..], [0.0; MAX_DOF - 6]);
        assert!((six.eval(0.5).q[5] - 0.2).abs() < 1e-12);
        let none: [[f64; 0]; 2] = [[], []];
        assert_eq!(
            JointPath::rest_to_rest(&none).unwrap_err(),
            PathError::Dof { found: 0 }
        );
        let nine = [[0.0; MAX_DOF + 1]; 2];
        assert!(matches!(
            JointPath::rest_to_rest(&nine),
            Err(PathError::Dof { .. })
        ));
        let ragged: [&[f64]; 2] = [&[0.0; 6], &[0.0; 7]];
        assert!(matches!(
            JointPath::rest_to_rest(&ragged),
            Err(PathError::Dof { .. })
        ));
        // A coefficient of an unused joint, or a joint count the
        // coefficients do not fit: rejected on receipt.
        let mut p = six;
        p.coeffs[0][7][0] = 1e-3;
        assert_eq!(p.validate().unwrap_err(), PathError::Dof { found: 6 });
        let mut p = six;
        p.dof = 9;
        assert!(p.validate().is_err());
        let _ = p.eval(0.5);
    }
}
