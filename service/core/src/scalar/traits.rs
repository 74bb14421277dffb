//! The two scalar traits: [`Scalar`] (a ring that can be scaled by exact
//! reals) and [`Real`] (a scalar with the trigonometry kinematics needs).

use core::fmt::Debug;
use core::ops::{Add, Mul, Neg, Sub};

/// What the dynamics needs of a number: `+ − ×` among themselves, and
/// scaling by an exact real (`f64`), the kinematic quantities being exact.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Add<f64, Output = Self>
{
    /// The exact real `x` as this scalar.
    fn from_f64(x: f64) -> Self;
    /// Additive identity.
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
}

/// A scalar with the functions forward kinematics needs.
pub trait Real: Scalar {
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// Square root (of a non-negative value).
    fn sqrt(self) -> Self;
    /// Division.
    fn div(self, other: Self) -> Self;
    /// The real part (the value itself for `f64`).
    fn re(self) -> f64;
}

impl Scalar for f64 {
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
}

impl Real for f64 {
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn div(self, other: Self) -> Self {
        self / other
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
}
