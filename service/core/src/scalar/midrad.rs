//! Midpoint–radius numbers `m ± r`: a ball that contains every real value
//! a quantity takes while its inputs range over their balls.
//!
//! Used to carry the joint state of a whole setpoint interval (not one
//! instant) through kinematics and the regressor, so that a stop is
//! verified at every instant of it. The midpoint is computed as plain
//! `f64` (so the midpoint of the regressor is the ordinary regressor at
//! the midpoint state) and the radius bounds, besides the spread of the
//! inputs, the rounding of the midpoint: every operation adds
//! `|mid| · EPS` and inflates the radius by `(1 + EPS)`, with `EPS` twice
//! the unit roundoff, so that the ball stays sound under floating-point
//! rounding (Rump, *Fast and parallel interval arithmetic*, BIT 1999, for
//! the midpoint–radius form). Constants (`from_f64`) are exact reals, as
//! everywhere in the kinematics.
//!
//! `sin`/`cos` of `m ± r`: `sin(m + d) = sin m cos d + cos m sin d` with
//! `|cos d − 1| ≤ d²/2` and `|sin d| ≤ |d|`, so the radius is
//! `|cos m| r + |sin m| r²/2` (and symmetrically for `cos`), plus the
//! error of the library's `sin`/`cos` (≤ 1 ulp; 4 ulp of 1 are added).

use super::traits::{Real, Scalar};
use core::ops::{Add, Mul, Neg, Sub};

/// Twice the unit roundoff of `f64` (the unit roundoff is `EPSILON / 2`),
/// with a margin.
const EPS: f64 = 1.0625 * f64::EPSILON;

/// Absolute error allowed for the library's `sin` and `cos` (≤ 1 ulp).
const TRIG_ERR: f64 = 4.0 * f64::EPSILON;

/// A ball `mid ± rad` (`rad ≥ 0`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MidRad {
    /// Midpoint.
    pub mid: f64,
    /// Radius (≥ 0).
    pub rad: f64,
}

#[inline]
fn round_up(mid: f64, rad: f64) -> f64 {
    (rad + mid.abs() * EPS) * (1.0 + EPS)
}

impl MidRad {
    /// The ball `mid ± rad`.
    #[inline]
    pub const fn new(mid: f64, rad: f64) -> Self {
        Self { mid, rad }
    }

    /// The smallest ball (up to rounding) containing `[lo, hi]`.
    #[inline]
    pub fn hull(lo: f64, hi: f64) -> Self {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        let mid = 0.5 * (lo + hi);
        Self {
            mid,
            rad: round_up(mid, (hi - mid).max(mid - lo)),
        }
    }

    /// The smallest ball containing both.
    #[inline]
    pub fn join(&self, o: &Self) -> Self {
        Self::hull(
            (self.mid - self.rad).min(o.mid - o.rad),
            (self.mid + self.rad).max(o.mid + o.rad),
        )
    }

    /// Lower end (rounded down).
    #[inline]
    pub fn lo(&self) -> f64 {
        (self.mid - self.rad).next_down()
    }

    /// Upper end (rounded up).
    #[inline]
    pub fn hi(&self) -> f64 {
        (self.mid + self.rad).next_up()
    }

    /// Largest magnitude in the ball (rounded up).
    #[inline]
    pub fn mag(&self) -> f64 {
        (self.mid.abs() + self.rad).next_up()
    }

    /// Whether `x` lies in the ball.
    #[inline]
    pub fn contains(&self, x: f64) -> bool {
        (x - self.mid).abs() <= self.rad
    }

    /// Both parts finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.mid.is_finite() && self.rad.is_finite()
    }
}

impl Add for MidRad {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        let mid = self.mid + o.mid;
        Self {
            mid,
            rad: round_up(mid, self.rad + o.rad),
        }
    }
}

impl Sub for MidRad {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        let mid = self.mid - o.mid;
        Self {
            mid,
            rad: round_up(mid, self.rad + o.rad),
        }
    }
}

impl Neg for MidRad {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            mid: -self.mid,
            rad: self.rad,
        }
    }
}

impl Mul for MidRad {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mid = self.mid * o.mid;
        let r = self.mid.abs() * o.rad + self.rad * (o.mid.abs() + o.rad);
        Self {
            mid,
            rad: round_up(mid, r),
        }
    }
}

impl Mul<f64> for MidRad {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        let mid = self.mid * k;
        Self {
            mid,
            rad: round_up(mid, self.rad * k.abs()),
        }
    }
}

impl Add<f64> for MidRad {
    type Output = Self;
    #[inline]
    fn add(self, k: f64) -> Self {
        let mid = self.mid + k;
        Self {
            mid,
            rad: round_up(mid, self.rad),
        }
    }
}

impl Scalar for MidRad {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Self { mid: x, rad: 0.0 }
    }
}

impl Real for MidRad {
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.mid.sin_cos();
        let (r, r2) = (self.rad, 0.5 * self.rad * self.rad);
        let sin = Self {
            mid: s,
            rad: round_up(s, c.abs() * r + s.abs() * r2 + TRIG_ERR),
        };
        let cos = Self {
            mid: c,
            rad: round_up(c, s.abs() * r + c.abs() * r2 + TRIG_ERR),
        };
        (sin, cos)
    }
    /// Square root of a ball of non-negative reals (NaN radius otherwise).
    fn sqrt(self) -> Self {
        let (lo, hi) = (self.mid - self.rad, self.mid + self.rad);
        if !(lo >= 0.0) {
            return Self {
                mid: self.mid.sqrt(),
                rad: f64::NAN,
            };
        }
        let (a, b) = (lo.sqrt(), hi.sqrt());
        let m = Self::hull(a, b);
        Self {
            mid: m.mid,
            rad: round_up(m.mid, m.rad + b * EPS),
        }
    }
    /// Division by a ball that does not contain 0 (NaN radius otherwise).
    fn div(self, o: Self) -> Self {
        let lo = o.mid.abs() - o.rad;
        if !(lo > 0.0) {
            return Self {
                mid: self.mid / o.mid,
                rad: f64::NAN,
            };
        }
        let mid = self.mid / o.mid;
        // |a/b − ma/mb| ≤ (ra + |ma/mb| rb) / (|mb| − rb).
        let r = (self.rad + mid.abs() * o.rad) / lo;
        Self {
            mid,
            rad: round_up(mid, r),
        }
    }
    #[inline]
    fn re(self) -> f64 {
        self.mid
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ball() -> impl Strategy<Value = MidRad> {
        (-1e3..1e3f64, 0.0..10.0f64).prop_map(|(m, r)| MidRad::new(m, r))
    }

    fn member(b: &MidRad, s: f64) -> f64 {
        b.mid + b.rad * (2.0 * s - 1.0)
    }

    proptest! {
        #[test]
        fn operations_contain_the_results_of_their_members(
            a in ball(), b in ball(), s in 0.0..1.0f64, t in 0.0..1.0f64, k in -1e2..1e2f64
        ) {
            let (x, y) = (member(&a, s), member(&b, t));
            prop_assert!((a + b).contains(x + y));
            prop_assert!((a - b).contains(x - y));
            prop_assert!((a * b).contains(x * y));
            prop_assert!((a * k).contains(x * k));
            prop_assert!((a + k).contains(x + k));
            prop_assert!((-a).contains(-x));
        }

        #[test]
        fn sin_and_cos_contain_the_values_of_members(
            m in -10.0..10.0f64, r in 0.0..0.5f64, s in 0.0..1.0f64
        ) {
            let b = MidRad::new(m, r);
            let x = member(&b, s);
            let (sn, cs) = b.sin_cos();
            prop_assert!(sn.contains(x.sin()), "{sn:?} {}", x.sin());
            prop_assert!(cs.contains(x.cos()), "{cs:?} {}", x.cos());
        }

        #[test]
        fn sqrt_and_div_contain_the_values_of_members(
            m in 1.0..100.0f64, r in 0.0..0.9f64, s in 0.0..1.0f64, n in ball(), t in 0.0..1.0f64
        ) {
            let b = MidRad::new(m, r);
            let x = member(&b, s);
            prop_assert!(b.sqrt().contains(x.sqrt()));
            let y = member(&n, t);
            prop_assert!(n.div(b).contains(y / x));
        }
    }

    #[test]
    fn the_ball_of_a_degenerate_input_is_tight_and_bad_inputs_are_flagged() {
        let a = MidRad::from_f64(0.3);
        let (s, c) = a.sin_cos();
        assert!(s.rad < 2e-15 && c.rad < 2e-15);
        assert!((s.mid - 0.3f64.sin()).abs() < 1e-16);
        assert!(MidRad::new(-1.0, 0.5).sqrt().rad.is_nan());
        assert!(
            MidRad::new(1.0, 0.0)
                .div(MidRad::new(0.1, 0.2))
                .rad
                .is_nan()
        );
        let h = MidRad::hull(2.0, -1.0);
        assert!(h.contains(2.0) && h.contains(-1.0) && h.lo() <= -1.0 && h.hi() >= 2.0);
        assert!(h.join(&MidRad::new(5.0, 0.0)).contains(5.0));
    }
}
