//! Dual numbers `a + b ε` (ε² = 0): forward-mode derivatives that are exact
//! to rounding, used to cross-check analytic velocities and to build the
//! Christoffel symbols of the Lagrangian dynamics.

use super::traits::{Real, Scalar};
use core::ops::{Add, Mul, Neg, Sub};

/// A dual number: value `re` and derivative `eps`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dual {
    /// Value.
    pub re: f64,
    /// Derivative along the seeded direction.
    pub eps: f64,
}

impl Dual {
    /// `re + eps·ε`.
    pub const fn new(re: f64, eps: f64) -> Self {
        Self { re, eps }
    }
}

impl Add for Dual {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.eps + o.eps)
    }
}
impl Sub for Dual {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.eps - o.eps)
    }
}
impl Mul for Dual {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}
impl Neg for Dual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.re, -self.eps)
    }
}
impl Mul<f64> for Dual {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        Self::new(self.re * k, self.eps * k)
    }
}
impl Add<f64> for Dual {
    type Output = Self;
    #[inline]
    fn add(self, k: f64) -> Self {
        Self::new(self.re + k, self.eps)
    }
}

impl Scalar for Dual {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Self::new(x, 0.0)
    }
}

impl Real for Dual {
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (Self::new(s, c * self.eps), Self::new(c, -s * self.eps))
    }
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Self::new(r, self.eps / (2.0 * r))
    }
    #[inline]
    fn div(self, o: Self) -> Self {
        Self::new(
            self.re / o.re,
            (self.eps * o.re - self.re * o.eps) / (o.re * o.re),
        )
    }
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_of_a_composite_matches_the_analytic_one() {
        // f(x) = sin(x)·x² + sqrt(x)/(1+x); f'(x) by hand.
        let x = 0.7_f64;
        let sut = {
            let d = Dual::new(x, 1.0);
            let (s, _) = d.sin_cos();
            s * d * d + d.sqrt().div(d + 1.0)
        };
        let exact = x.cos() * x * x
            + 2.0 * x * x.sin()
            + (1.0 / (2.0 * x.sqrt()) * (1.0 + x) - x.sqrt()) / ((1.0 + x) * (1.0 + x));
        assert!((sut.eps - exact).abs() < 1e-14, "{} vs {}", sut.eps, exact);
    }
}
