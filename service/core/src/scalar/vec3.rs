//! Minimal 3-vectors and 3×3 matrices over any [`Scalar`], with the mixed
//! products (exact `f64` kinematics × uncertain parameters) that the
//! dynamics needs. nalgebra is used wherever only `f64` appears; these
//! small types exist so that one code path serves `f64`, [`Interval`]
//! and [`Dual`](super::Dual).
//!
//! [`Interval`]: super::Interval

use super::traits::Scalar;

/// A 3-vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V3<T>(pub [T; 3]);

/// A 3×3 matrix, row-major: `self.0[row][col]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct M3<T>(pub [[T; 3]; 3]);

impl<T: Scalar> V3<T> {
    /// The zero vector.
    #[inline]
    pub fn zero() -> Self {
        V3([T::zero(); 3])
    }
    /// From exact reals.
    #[inline]
    pub fn from_f64(v: [f64; 3]) -> Self {
        V3([T::from_f64(v[0]), T::from_f64(v[1]), T::from_f64(v[2])])
    }
    /// `self + o`.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        V3([a[0] + b[0], a[1] + b[1], a[2] + b[2]])
    }
    /// `self − o`.
    #[inline]
    pub fn sub(&self, o: &Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        V3([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
    }
    /// `self · k`.
    #[inline]
    pub fn scale(&self, k: T) -> Self {
        let a = &self.0;
        V3([a[0] * k, a[1] * k, a[2] * k])
    }
    /// `self · k` for an exact real `k`.
    #[inline]
    pub fn scale_f(&self, k: f64) -> Self {
        let a = &self.0;
        V3([a[0] * k, a[1] * k, a[2] * k])
    }
    /// `self × o`.
    #[inline]
    pub fn cross(&self, o: &Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        V3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    /// `self · o`.
    #[inline]
    pub fn dot(&self, o: &Self) -> T {
        let (a, b) = (&self.0, &o.0);
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
}

impl V3<f64> {
    /// `self × o` with an exact left factor.
    #[inline]
    pub fn cross_s<S: Scalar>(&self, o: &V3<S>) -> V3<S> {
        let (a, b) = (&self.0, &o.0);
        V3([
            b[2] * a[1] - b[1] * a[2],
            b[0] * a[2] - b[2] * a[0],
            b[1] * a[0] - b[0] * a[1],
        ])
    }
    /// Euclidean norm.
    #[inline]
    pub fn norm(&self) -> f64 {
        self.dot(self).sqrt()
    }
}

impl<T: Scalar> M3<T> {
    /// Identity.
    pub fn identity() -> Self {
        let (o, z) = (T::from_f64(1.0), T::zero());
        M3([[o, z, z], [z, o, z], [z, z, o]])
    }
    /// `self · v`.
    #[inline]
    pub fn mul_v(&self, v: &V3<T>) -> V3<T> {
        let (m, x) = (&self.0, &v.0);
        V3([
            m[0][0] * x[0] + m[0][1] * x[1] + m[0][2] * x[2],
            m[1][0] * x[0] + m[1][1] * x[1] + m[1][2] * x[2],
            m[2][0] * x[0] + m[2][1] * x[1] + m[2][2] * x[2],
        ])
    }
    /// `selfᵀ · v`.
    #[inline]
    pub fn tr_mul_v(&self, v: &V3<T>) -> V3<T> {
        let (m, x) = (&self.0, &v.0);
        V3([
            m[0][0] * x[0] + m[1][0] * x[1] + m[2][0] * x[2],
            m[0][1] * x[0] + m[1][1] * x[1] + m[2][1] * x[2],
            m[0][2] * x[0] + m[1][2] * x[1] + m[2][2] * x[2],
        ])
    }
    /// `self · o`.
    pub fn mul_m(&self, o: &Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        let e = |i: usize, j: usize| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        M3([
            [e(0, 0), e(0, 1), e(0, 2)],
            [e(1, 0), e(1, 1), e(1, 2)],
            [e(2, 0), e(2, 1), e(2, 2)],
        ])
    }
    /// Column `j`.
    #[inline]
    pub fn col(&self, j: usize) -> V3<T> {
        V3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    /// Transpose.
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        M3([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }
}

impl M3<f64> {
    /// `self · v` for a vector of another scalar (exact matrix).
    #[inline]
    pub fn mul_s<S: Scalar>(&self, v: &V3<S>) -> V3<S> {
        let (m, x) = (&self.0, &v.0);
        V3([
            x[0] * m[0][0] + x[1] * m[0][1] + x[2] * m[0][2],
            x[0] * m[1][0] + x[1] * m[1][1] + x[2] * m[1][2],
            x[0] * m[2][0] + x[1] * m[2][1] + x[2] * m[2][2],
        ])
    }
}

/// A symmetric 3×3 tensor stored as `[xx, xy, xz, yy, yz, zz]`.
pub type Sym3<T> = [T; 6];

/// `I · w` for a symmetric tensor of any scalar and an exact vector.
#[inline]
pub fn sym_mul<S: Scalar>(i: &Sym3<S>, w: &V3<f64>) -> V3<S> {
    let x = &w.0;
    V3([
        i[0] * x[0] + i[1] * x[1] + i[2] * x[2],
        i[1] * x[0] + i[3] * x[1] + i[4] * x[2],
        i[2] * x[0] + i[4] * x[1] + i[5] * x[2],
    ])
}
