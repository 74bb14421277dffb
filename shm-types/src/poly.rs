//! Polynomials of degree ≤ 5 in power form, with derivatives.

/// Coefficients per polynomial (degree ≤ 5).
pub const POLY_COEFFS: usize = 6;

/// Value and first three derivatives of `Σ c_n x^n` at `x`.
#[inline]
pub(crate) fn eval3(c: &[f64; POLY_COEFFS], x: f64) -> [f64; 4] {
    // Horner for each derivative.
    let p = ((((c[5] * x + c[4]) * x + c[3]) * x + c[2]) * x + c[1]) * x + c[0];
    let d1 = (((5.0 * c[5] * x + 4.0 * c[4]) * x + 3.0 * c[3]) * x + 2.0 * c[2]) * x + c[1];
    let d2 = ((20.0 * c[5] * x + 12.0 * c[4]) * x + 6.0 * c[3]) * x + 2.0 * c[2];
    let d3 = (60.0 * c[5] * x + 24.0 * c[4]) * x + 6.0 * c[3];
    [p, d1, d2, d3]
}

/// Whether two values agree to a relative-or-absolute tolerance.
#[inline]
pub(crate) fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}
