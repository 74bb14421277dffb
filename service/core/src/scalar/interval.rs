//! A closed real interval `[lo, hi]` with outward rounding.
//!
//! Only what robust inverse dynamics needs: `+ − ×`, scaling by an exact
//! real, hull, midpoint/radius and containment. Every operation rounds its
//! lower end down and its upper end up by one unit in the last place
//! (`f64::next_down` / `f64::next_up`), so the exact real result of any
//! operands taken inside the inputs lies inside the output, whatever the
//! rounding of the floating-point operation itself.
//!
//! A NaN anywhere makes both ends NaN (never a silently narrowed interval);
//! [`Interval::is_valid`] tells.

use super::traits::Scalar;
use core::ops::{Add, Mul, Neg, Sub};

/// A closed interval `[lo, hi]` of reals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

#[inline]
fn down(x: f64) -> f64 {
    x.next_down()
}

#[inline]
fn up(x: f64) -> f64 {
    x.next_up()
}

impl Interval {
    /// The interval `[lo, hi]`; `None` unless `lo ≤ hi` and both are finite.
    pub fn new(lo: f64, hi: f64) -> Option<Self> {
        (lo.is_finite() && hi.is_finite() && lo <= hi).then_some(Self { lo, hi })
    }

    /// The degenerate interval `[x, x]`.
    #[inline]
    pub const fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// `x ± |x|·rel`: a relative uncertainty around a nominal value.
    pub fn relative(x: f64, rel: f64) -> Self {
        let r = x.abs() * rel.abs();
        Self {
            lo: down(x - r),
            hi: up(x + r),
        }
    }

    /// Both ends finite and ordered.
    #[inline]
    pub fn is_valid(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite() && self.lo <= self.hi
    }

    /// Midpoint (rounded to nearest; use [`Interval::rad`] with it only
    /// through [`Interval::mid_rad`], which is sound).
    #[inline]
    pub fn mid(&self) -> f64 {
        0.5 * self.lo + 0.5 * self.hi
    }

    /// Half width, rounded up.
    #[inline]
    pub fn rad(&self) -> f64 {
        up(0.5 * (self.hi - self.lo))
    }

    /// `(m, r)` with `[lo, hi] ⊆ [m − r, m + r]` exactly: the radius is
    /// rounded up so that the rounded midpoint still covers both ends.
    #[inline]
    pub fn mid_rad(&self) -> (f64, f64) {
        let m = self.mid();
        (m, up((m - self.lo).max(self.hi - m)))
    }

    /// Width `hi − lo` (rounded up).
    #[inline]
    pub fn width(&self) -> f64 {
        up(self.hi - self.lo)
    }

    /// Whether the real `x` lies in the interval.
    #[inline]
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether `other` lies inside `self`.
    #[inline]
    pub fn contains_interval(&self, other: &Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// Smallest interval containing both.
    #[inline]
    pub fn hull(&self, other: &Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// Smallest interval containing `self` and the real `x`.
    #[inline]
    pub fn hull_point(&self, x: f64) -> Interval {
        Interval {
            lo: self.lo.min(x),
            hi: self.hi.max(x),
        }
    }

    /// The exact range of `x²` for `x` in the interval (tighter than
    /// `self * self`, which ignores that both factors are the same).
    pub fn sqr(&self) -> Interval {
        let a = self.lo * self.lo;
        let b = self.hi * self.hi;
        if self.lo >= 0.0 {
            Interval {
                lo: down(a),
                hi: up(b),
            }
        } else if self.hi <= 0.0 {
            Interval {
                lo: down(b),
                hi: up(a),
            }
        } else {
            Interval {
                lo: 0.0,
                hi: up(a.max(b)),
            }
        }
    }

    /// Largest absolute value of the interval's members.
    #[inline]
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    #[inline]
    fn nan() -> Interval {
        Interval {
            lo: f64::NAN,
            hi: f64::NAN,
        }
    }
}

impl Add for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, o: Interval) -> Interval {
        Interval {
            lo: down(self.lo + o.lo),
            hi: up(self.hi + o.hi),
        }
    }
}

impl Sub for Interval {
    type Output = Interval;
    #[inline]
    fn sub(self, o: Interval) -> Interval {
        Interval {
            lo: down(self.lo - o.hi),
            hi: up(self.hi - o.lo),
        }
    }
}

impl Neg for Interval {
    type Output = Interval;
    #[inline]
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Mul for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, o: Interval) -> Interval {
        let p1 = self.lo * o.lo;
        let p2 = self.lo * o.hi;
        let p3 = self.hi * o.lo;
        let p4 = self.hi * o.hi;
        if (p1 + p2 + p3 + p4).is_nan() {
            return Interval::nan();
        }
        Interval {
            lo: down(p1.min(p2).min(p3.min(p4))),
            hi: up(p1.max(p2).max(p3.max(p4))),
        }
    }
}

impl Mul<f64> for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, k: f64) -> Interval {
        let a = self.lo * k;
        let b = self.hi * k;
        if k >= 0.0 {
            Interval {
                lo: down(a),
                hi: up(b),
            }
        } else if k < 0.0 {
            Interval {
                lo: down(b),
                hi: up(a),
            }
        } else {
            Interval::nan()
        }
    }
}

impl Add<f64> for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, k: f64) -> Interval {
        Interval {
            lo: down(self.lo + k),
            hi: up(self.hi + k),
        }
    }
}

impl Scalar for Interval {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Interval::point(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `p + e` is the exact real result (error-free transformation); is it
    /// inside `[lo, hi]`? Decided exactly, without rounding.
    fn exact_inside(p: f64, e: f64, sut: &Interval) -> bool {
        let above_lo = p > sut.lo || (p == sut.lo && e >= 0.0);
        let below_hi = p < sut.hi || (p == sut.hi && e <= 0.0);
        above_lo && below_hi
    }

    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let s = a + b;
        let bb = s - a;
        let e = (a - (s - bb)) + (b - bb);
        (s, e)
    }

    fn two_prod(a: f64, b: f64) -> (f64, f64) {
        let p = a * b;
        (p, a.mul_add(b, -p))
    }

    fn interval() -> impl Strategy<Value = Interval> {
        (-1e3..1e3f64, 0.0..1e3f64).prop_map(|(a, w)| Interval { lo: a, hi: a + w })
    }

    /// A member of `x`: an end (vertices matter most) or an inner point.
    fn member(x: &Interval, t: f64) -> f64 {
        if t < 0.2 {
            x.lo
        } else if t > 0.8 {
            x.hi
        } else {
            (x.lo + (x.hi - x.lo) * t).clamp(x.lo, x.hi)
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        #[test]
        fn sum_contains_exact_sums(a in interval(), b in interval(), s in 0.0..1.0f64, t in 0.0..1.0f64) {
            let (x, y) = (member(&a, s), member(&b, t));
            let (p, e) = two_sum(x, y);
            prop_assert!(exact_inside(p, e, &(a + b)));
            let (p, e) = two_sum(x, -y);
            prop_assert!(exact_inside(p, e, &(a - b)));
        }

        #[test]
        fn product_contains_exact_products(a in interval(), b in interval(), s in 0.0..1.0f64, t in 0.0..1.0f64) {
            let (x, y) = (member(&a, s), member(&b, t));
            let (p, e) = two_prod(x, y);
            prop_assert!(exact_inside(p, e, &(a * b)), "{x}*{y} not in {:?}", a * b);
            let (p, e) = two_prod(x, y);
            prop_assert!(exact_inside(p, e, &(a * y)));
        }

        #[test]
        fn shift_square_and_negation_contain_exact_results(a in interval(), k in -1e3..1e3f64, s in 0.0..1.0f64) {
            let x = member(&a, s);
            let (p, e) = two_sum(x, k);
            prop_assert!(exact_inside(p, e, &(a + k)));
            let (p, e) = two_prod(x, x);
            prop_assert!(exact_inside(p, e, &a.sqr()));
            prop_assert!((-a).contains(-x));
        }

        #[test]
        fn mid_rad_covers_the_interval(a in interval()) {
            let (m, r) = a.mid_rad();
            // m − r ≤ lo and hi ≤ m + r, decided exactly.
            let (p, e) = two_sum(m, -r);
            prop_assert!(p < a.lo || (p == a.lo && e <= 0.0));
            let (p, e) = two_sum(m, r);
            prop_assert!(p > a.hi || (p == a.hi && e >= 0.0));
        }
    }

    #[test]
    fn rounding_is_outward_even_when_the_float_operation_is_inexact() {
        // 0.1 + 0.2 is inexact in binary; the exact sum must be inside.
        let sut = Interval::point(0.1) + Interval::point(0.2);
        let (p, e) = two_sum(0.1, 0.2);
        assert!(exact_inside(p, e, &sut));
        assert!(sut.lo < sut.hi);
    }

    #[test]
    fn nan_poisons_instead_of_narrowing() {
        let sut = Interval {
            lo: f64::NAN,
            hi: 1.0,
        } * Interval::point(2.0);
        assert!(!sut.is_valid());
        assert!(!(Interval::point(1.0) * f64::NAN).is_valid());
    }

    #[test]
    fn construction_rejects_disordered_or_non_finite_ends() {
        assert!(Interval::new(1.0, 0.0).is_none());
        assert!(Interval::new(0.0, f64::INFINITY).is_none());
        assert!(Interval::new(-1.0, 1.0).is_some());
    }

    #[test]
    fn square_of_a_straddling_interval_starts_at_zero() {
        let sut = Interval { lo: -2.0, hi: 1.0 }.sqr();
        assert_eq!(sut.lo, 0.0);
        assert!(sut.contains(4.0));
        assert!(!sut.contains(-0.1));
    }
}
