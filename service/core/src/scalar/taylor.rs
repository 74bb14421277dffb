//! Second-order Taylor numbers in time: a value with its first and second
//! time derivatives, `(f, ḟ, f̈)`, over any [`Real`] base (with
//! [`MidRad`](super::MidRad) as the base, over a whole box of states).
//!
//! Products follow Leibniz, `(fg)¨ = f̈g + 2ḟġ + fg̈`; `sin` and `cos` the
//! chain rule, `(sin f)¨ = f̈ cos f − ḟ² sin f`. Seeding the joint state
//! as `q = (q, q̇, q̈)`, `q̇ = (q̇, q̈, q⃛)`, `q̈ = (q̈, q⃛, q⁗)` and running the
//! regressor gives `Y`, `Ẏ` and `Ÿ` along the trajectory.

use super::traits::{Real, Scalar};
use core::ops::{Add, Mul, Neg, Sub};

/// `(f, ḟ, f̈)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Taylor2<T> {
    /// Value.
    pub v: T,
    /// First time derivative.
    pub d: T,
    /// Second time derivative.
    pub dd: T,
}

impl<T> Taylor2<T> {
    /// `(v, d, dd)`.
    pub const fn new(v: T, d: T, dd: T) -> Self {
        Self { v, d, dd }
    }
}

impl<T: Scalar> Add for Taylor2<T> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.v + o.v, self.d + o.d, self.dd + o.dd)
    }
}

impl<T: Scalar> Sub for Taylor2<T> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.v - o.v, self.d - o.d, self.dd - o.dd)
    }
}

impl<T: Scalar> Neg for Taylor2<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.v, -self.d, -self.dd)
    }
}

impl<T: Scalar> Mul for Taylor2<T> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.v * o.v,
            self.d * o.v + self.v * o.d,
            self.dd * o.v + (self.d * o.d) * 2.0 + self.v * o.dd,
        )
    }
}

impl<T: Scalar> Mul<f64> for Taylor2<T> {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        Self::new(self.v * k, self.d * k, self.dd * k)
    }
}

impl<T: Scalar> Add<f64> for Taylor2<T> {
    type Output = Self;
    #[inline]
    fn add(self, k: f64) -> Self {
        Self::new(self.v + k, self.d, self.dd)
    }
}

impl<T: Scalar> Scalar for Taylor2<T> {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Self::new(T::from_f64(x), T::zero(), T::zero())
    }
}

impl<T: Real> Real for Taylor2<T> {
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        let d2 = self.d * self.d;
        (
            Self::new(s, self.d * c, self.dd * c - d2 * s),
            Self::new(c, -(self.d * s), -(self.dd * s) - d2 * c),
        )
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        let half_inv = T::from_f64(0.5).div(r);
        let d = self.d * half_inv;
        // (√f)¨ = f̈/(2√f) − ḟ²/(4 f^{3/2}) = (f̈ − 2 d²)/(2√f), d = ḟ/(2√f).
        let dd = (self.dd - d * d * 2.0) * half_inv;
        Self::new(r, d, dd)
    }
    fn div(self, o: Self) -> Self {
        let q = self.v.div(o.v);
        // (f/g)˙ = (ḟ − q ġ)/g, (f/g)¨ = (f̈ − 2 q̇ ġ − q g̈)/g.
        let d = (self.d - q * o.d).div(o.v);
        let dd = (self.dd - d * o.d * 2.0 - q * o.dd).div(o.v);
        Self::new(q, d, dd)
    }
    #[inline]
    fn re(self) -> f64 {
        self.v.re()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(t)` as a Taylor number at `t` from a closure of `f64`s, by
    /// central differences (independent check).
    fn fd(f: impl Fn(f64) -> f64, t: f64) -> (f64, f64, f64) {
        let h = 1e-4;
        (
            f(t),
            (f(t + h) - f(t - h)) / (2.0 * h),
            (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h),
        )
    }

    #[test]
    fn derivatives_of_an_expression_match_finite_differences() {
        let x = |t: f64| Taylor2::new(0.3 + t * t, 2.0 * t, 2.0); // 0.3 + t²
        let y = |t: f64| Taylor2::new(t.sin(), t.cos(), -t.sin());
        let expr = |a: Taylor2<f64>, b: Taylor2<f64>| {
            let (s, c) = (a * b).sin_cos();
            (s * a + c * 3.0 - b).div(a + 2.0).sqrt()
        };
        for t in [0.1, 0.7, 1.0] {
            let sut = expr(x(t), y(t));
            let plain = |t: f64| {
                let (a, b) = (0.3 + t * t, t.sin());
                (((a * b).sin() * a + (a * b).cos() * 3.0 - b) / (a + 2.0)).sqrt()
            };
            let (v, d, dd) = fd(plain, t);
            assert!((sut.v - v).abs() < 1e-12, "{} {v}", sut.v);
            assert!((sut.d - d).abs() < 1e-6, "{} {d}", sut.d);
            assert!((sut.dd - dd).abs() < 1e-4, "{} {dd}", sut.dd);
        }
    }
}
