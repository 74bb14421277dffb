//! The jerk-limited brake: the default stop law (contract version 3).
//!
//! From the law's state `(γ*, γ̇* = v₀, γ̈* = a₀)` at `t*`, `γ⃛` is piecewise
//! constant on at most three phases: ramp the deceleration in (jerk `j₀`
//! for `d₀`), hold it (jerk 0 for `d₁`), ramp it out (jerk `j₂` for `d₂`).
//! `γ̈` is continuous; `γ̇` and `γ̈` reach 0 together at `t* + t_s`,
//! `t_s = (d₀ + d₁) + d₂`, where the path holds the robot. Each phase
//! advances the state in closed form:
//!
//! ```text
//! advance((γ, γ̇, γ̈), j, u) = ( γ + u·(γ̇ + u·(γ̈/2 + u·j/6)),  γ̇ + u·(γ̈ + u·j/2),  γ̈ + u·j )
//! ```
//!
//! For a peak deceleration `D > 0` and a jerk `J > 0` the shortest such
//! brake ([`brake_phases`]) ramps in with `∓J` to `−D`, holds `−D`, and
//! ramps out with `+J`; where `v₀` is too small to reach `D` it is
//! triangular with the peak `√(J v₀ + a₀²/2)`, and where even ramping out
//! at once with `J` would reverse (`a₀ < 0`, `J v₀ < a₀²/2`) it is one
//! ramp-out with the jerk `a₀²/(2v₀)` that ends at rest exactly
//! (above `J`: the verification decides whether the robot can follow it).

/// Durations `[d₀, d₁, d₂]` (s) and jerks `[j₀, j₁, j₂]` (1/s³) of the
/// shortest jerk-limited brake from `γ̇ = v0 ≥ 0`, `γ̈ = a0` with peak
/// deceleration at most `decel > 0` and ramp jerks of magnitude `jerk > 0`
/// (see the module documentation). `None` for non-finite or out-of-range
/// arguments. A state at rest (`v0 = 0`, `a0 ≤ 0`) gives three empty
/// phases.
pub fn brake_phases(v0: f64, a0: f64, decel: f64, jerk: f64) -> Option<([f64; 3], [f64; 3])> {
    sloped_brake_phases(v0, a0, decel, decel, jerk)
}

/// The brake whose deceleration runs from `decel_in` at the end of the
/// ramp in to `decel_out` at the start of the ramp out, linearly in time
/// (the middle phase's jerk `(decel_in − decel_out)/d₁`: a deceleration
/// that follows what the limits allow as the robot slows down), with ramp
/// jerks `±jerk`. Where the rate is too small for a middle phase, the
/// symmetric brake of the smaller deceleration; where even ramping out at
/// once would reverse, one ramp-out to rest (module documentation).
pub fn sloped_brake_phases(
    v0: f64,
    a0: f64,
    decel_in: f64,
    decel_out: f64,
    jerk: f64,
) -> Option<([f64; 3], [f64; 3])> {
    let finite = [v0, a0, decel_in, decel_out, jerk]
        .iter()
        .all(|x| x.is_finite());
    if !(finite && v0 >= 0.0 && decel_in > 0.0 && decel_out > 0.0 && jerk > 0.0) {
        return None;
    }
    let (d1, d2, j) = (decel_in, decel_out, jerk);
    if v0 == 0.0 && a0 <= 0.0 {
        return Some(([0.0; 3], [0.0; 3]));
    }
    // One ramp-out that ends at rest exactly: a₀ + j·u = 0 and
    // v₀ + a₀u + ju²/2 = 0 give u = −2v₀/a₀, j = a₀²/(2v₀).
    let ramp_out_only = || {
        let u = -2.0 * v0 / a0;
        let jj = a0 * a0 / (2.0 * v0);
        Some(([0.0, 0.0, u], [0.0, 0.0, jj]))
    };
    // Ramp in from a₀ to −D₁ (with −J, or +J when braking harder already).
    let (j0, dv0) = if a0 >= -d1 {
        (-j, (a0 * a0 - d1 * d1) / (2.0 * j))
    } else {
        (j, (d1 * d1 - a0 * a0) / (2.0 * j))
    };
    let v_left = v0 + dv0 - d2 * d2 / (2.0 * j);
    if v_left >= 0.0 {
        // The middle phase from −D₁ to −D₂ takes the rest of the rate:
        // (D₁ + D₂)/2 · d₁ = v_left.
        let t1 = 2.0 * v_left / (d1 + d2);
        let j1 = if t1 > 0.0 { (d1 - d2) / t1 } else { 0.0 };
        return Some(([(a0 + d1).abs() / j, t1, d2 / j], [j0, j1, j]));
    }
    if d1 != d2 {
        // Too slow for a middle phase: the symmetric brake of the smaller.
        let d = d1.min(d2);
        return sloped_brake_phases(v0, a0, d, d, j);
    }
    if a0 >= -d1 {
        // Triangular: the peak deceleration D' with v₀ + (a₀² − D'²)/2J = D'²/2J.
        let peak = libm::sqrt(j * v0 + 0.5 * a0 * a0);
        if peak >= -a0 {
            return Some(([(a0 + peak) / j, 0.0, peak / j], [-j, 0.0, j]));
        }
    }
    ramp_out_only()
}

/// `(γ, γ̇, γ̈)` after `u` s of constant jerk `j` from `(g, v, a)` (the
/// contract's exact operation order).
#[inline]
pub fn advance(g: f64, v: f64, a: f64, j: f64, u: f64) -> (f64, f64, f64) {
    (
        g + u * (v + u * (a * 0.5 + u * j / 6.0)),
        v + u * (a + u * j * 0.5),
        a + u * j,
    )
}

/// The states at the starts of the three phases and at the end:
/// `[s₀, s₁, s₂, s₃]`, `s₀ = (γ*, v₀, a₀)`.
#[inline]
pub fn phase_states(
    gamma: f64,
    v0: f64,
    a0: f64,
    phase: &[f64; 3],
    jerk: &[f64; 3],
) -> [(f64, f64, f64); 4] {
    let s0 = (gamma, v0, a0);
    let s1 = advance(s0.0, s0.1, s0.2, jerk[0], phase[0]);
    let s2 = advance(s1.0, s1.1, s1.2, jerk[1], phase[1]);
    let s3 = advance(s2.0, s2.1, s2.2, jerk[2], phase[2]);
    [s0, s1, s2, s3]
}

/// The smallest `γ̇` over a phase of constant jerk `j` and duration `d`
/// from `(v, a)`: at its ends, or where `γ̈` crosses zero inside.
#[inline]
pub fn min_rate(v: f64, a: f64, j: f64, d: f64) -> f64 {
    let at_end = v + d * (a + d * j * 0.5);
    let mut m = v.min(at_end);
    if j > 0.0 {
        let u = -a / j;
        if u > 0.0 && u < d {
            m = m.min(v + u * (a + u * j * 0.5));
        }
    }
    m
}

/// The largest `γ̇` over a phase (at its ends, or where `γ̈` crosses zero).
#[inline]
pub fn max_rate(v: f64, a: f64, j: f64, d: f64) -> f64 {
    -min_rate(-v, -a, -j, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn end(v0: f64, a0: f64, p: &([f64; 3], [f64; 3])) -> (f64, f64, f64) {
        phase_states(0.0, v0, a0, &p.0, &p.1)[3]
    }

    /// Every case ends at rest, respects D and J where it can, and never
    /// reverses.
    #[test]
    fn every_case_ends_at_rest_within_its_capacity() {
        let (d, j) = (2.0, 1000.0);
        for (v0, a0) in [
            (1.0, 0.0),   // trapezoid
            (1.0, 1.5),   // accelerating at t*
            (1.0, -1.0),  // braking at t*
            (1.0, -3.0),  // braking harder than D
            (1e-3, 0.0),  // triangular
            (1e-3, 1.0),  // triangular, accelerating
            (1e-4, -1.0), // ramp-out only (above J)
            (0.0, 0.5),   // from rest, accelerating
        ] {
            let p = brake_phases(v0, a0, d, j).unwrap();
            let (_, v, a) = end(v0, a0, &p);
            let scale = 1.0 + v0 + a0.abs();
            assert!(
                v.abs() < 1e-12 * scale && a.abs() < 1e-9 * scale,
                "{v0} {a0}: {v} {a}"
            );
            let s = phase_states(0.0, v0, a0, &p.0, &p.1);
            for k in 0..3 {
                assert!(p.0[k] >= 0.0, "{v0} {a0}: {p:?}");
                assert!(
                    min_rate(s[k].1, s[k].2, p.1[k], p.0[k]) > -1e-12,
                    "{v0} {a0}"
                );
                assert!(s[k].2 >= -d * (1.0 + 1e-12) || k == 0, "{v0} {a0}: {s:?}");
            }
            let ramp_only = p.0[0] == 0.0 && p.0[1] == 0.0;
            if !ramp_only {
                assert!(p.1.iter().all(|x| x.abs() <= j), "{v0} {a0}: {p:?}");
            } else {
                assert!(a0 < 0.0 && j * v0 < 0.5 * a0 * a0);
            }
        }
        assert_eq!(brake_phases(0.0, 0.0, d, j), Some(([0.0; 3], [0.0; 3])));
        assert_eq!(brake_phases(-1.0, 0.0, d, j), None);
        assert_eq!(brake_phases(1.0, 0.0, 0.0, j), None);
        assert_eq!(brake_phases(f64::NAN, 0.0, d, j), None);
    }

    /// The trapezoid's time is `v₀/D + D/J` from `a₀ = 0`, and it is the
    /// shortest brake within D and J: a brute-force scan of peak values
    /// and hold times finds none shorter.
    #[test]
    fn the_trapezoid_takes_v0_over_d_plus_d_over_j() {
        let (v0, d, j) = (0.8, 4.0, 2000.0);
        let p = brake_phases(v0, 0.0, d, j).unwrap();
        let t = p.0.iter().sum::<f64>();
        assert!((t - (v0 / d + d / j)).abs() < 1e-12, "{t}");
        // Any symmetric trapezoid with peak D' ≤ D: v₀/D' + D'/J ≥ v₀/D + D/J
        // on (√(J v₀) ≥ D ≥ D').
        for k in 1..100 {
            let dp = d * k as f64 / 100.0;
            assert!(v0 / dp + dp / j >= t - 1e-12);
        }
    }

    /// A sloped middle phase: the deceleration runs linearly from D₁ to
    /// D₂, γ̈ stays continuous, and the brake ends at rest.
    #[test]
    fn a_sloped_brake_follows_its_two_decelerations_to_rest() {
        let (v0, j) = (0.1, 1000.0);
        for (d1, d2) in [(1.0, 2.0), (2.0, 1.0), (1.5, 1.5)] {
            let p = sloped_brake_phases(v0, 0.0, d1, d2, j).unwrap();
            let s = phase_states(0.0, v0, 0.0, &p.0, &p.1);
            assert!((s[1].2 + d1).abs() < 1e-12, "{s:?}");
            assert!((s[2].2 + d2).abs() < 1e-9, "{s:?}");
            assert!(s[3].1.abs() < 1e-12 && s[3].2.abs() < 1e-9, "{s:?}");
            assert!(p.1[1].abs() < j, "{p:?}");
        }
        // Rising deceleration is shorter than holding the lower one.
        let t = |p: ([f64; 3], [f64; 3])| p.0.iter().sum::<f64>();
        let rising = t(sloped_brake_phases(v0, 0.0, 1.0, 2.0, j).unwrap());
        let flat = t(brake_phases(v0, 0.0, 1.0, j).unwrap());
        assert!(rising < 0.75 * flat, "{rising} {flat}");
    }

    #[test]
    fn rate_extrema_of_a_phase() {
        // v = 1 − 2u + u²·(4/2): minimum at u = 0.5 → 0.5.
        assert!((min_rate(1.0, -2.0, 4.0, 2.0) - 0.5).abs() < 1e-15);
        assert_eq!(min_rate(1.0, -2.0, 4.0, 0.25), 1.0 - 0.5 + 0.125);
        assert!((max_rate(0.0, 2.0, -4.0, 1.0) - 0.5).abs() < 1e-15);
    }
}
