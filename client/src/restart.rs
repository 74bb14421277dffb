//! The restart policy: from rest at `γ₀`, re-accelerate smoothly back to
//! the nominal path rate and follow it to the end of the path.
//!
//! The law holds `γ₀` until `t_start`, then ramps the rate with the cubic
//! smooth step `γ̇ = v (3u² − 2u³)`, `u = (t − t_start)/T_ramp` (so `γ̈` is
//! zero at both ends of the ramp: the law is C²), reaching `γ₀ + vT/2`,
//! then continues at the constant rate `v` and brakes in `brake` s to rest
//! at `γ = 1` (`γ̇ = v (1 − 3u² + 2u³)`, the nominal law's brake: a law
//! must end at rest). Close to the end of the path (`γ₀ + vT/2 ≥ 1 −
//! v·brake/2`) it is instead one rest-to-rest quintic to `γ = 1` with peak
//! rate `v`. The ramp duration is the caller's choice
//! (the simulator and the mock controller pick the shortest of a list of
//! candidates whose robust torques are feasible).

use ssm_shm_types::{PathError, TimingLaw};

/// The restart law from rest at `gamma0`, ramp starting at `t_start`,
/// nominal rate `rate` (1/s), ramp duration `ramp` (s), final brake
/// `brake` (s).
pub fn restart_law(
    t_start: f64,
    gamma0: f64,
    rate: f64,
    ramp: f64,
    brake: f64,
) -> Result<TimingLaw, PathError> {
    if !(rate > 0.0 && ramp > 0.0 && brake > 0.0 && gamma0.is_finite() && t_start.is_finite()) {
        return Err(PathError::NotFinite);
    }
    let gamma0 = gamma0.clamp(0.0, 1.0);
    let g1 = gamma0 + 0.5 * rate * ramp;
    let g_b = 1.0 - 0.5 * rate * brake;
    if g1 >= g_b {
        let d = 1.0 - gamma0;
        // Durations as the breaks give them (at a large clock time,
        // `(t + dur) - t` is not `dur`; the law is validated on its breaks).
        let dur = seconds_after(t_start, (1.875 * d / rate).max(1e-3));
        let c = [
            gamma0,
            0.0,
            0.0,
            10.0 * d / dur.powi(3),
            -15.0 * d / dur.powi(4),
            6.0 * d / dur.powi(5),
        ];
        return TimingLaw::new(&[t_start, t_start + dur], &[c]);
    }
    let ramp = seconds_after(t_start, ramp);
    let g1 = gamma0 + 0.5 * rate * ramp;
    let t1 = t_start + ramp;
    let t_b = t1 + (g_b - g1) / rate;
    let brake = seconds_after(t_b, brake);
    // The brake covers `rate·brake/2` of that duration: it ends at 1.
    let g_b = 1.0 - 0.5 * rate * brake;
    let ramp_c = [
        gamma0,
        0.0,
        0.0,
        rate / (ramp * ramp),
        -rate / (2.0 * ramp * ramp * ramp),
        0.0,
    ];
    let lin = [g1, rate, 0.0, 0.0, 0.0, 0.0];
    let d = brake;
    let brake_c = [
        g_b,
        rate,
        0.0,
        -rate / (d * d),
        rate / (2.0 * d * d * d),
        0.0,
    ];
    TimingLaw::new(&[t_start, t1, t_b, t_b + d], &[ramp_c, lin, brake_c])
}

/// The duration `dt` as it comes out of `t + dt` on the clock: the
/// difference of the breaks the law is evaluated on.
fn seconds_after(t: f64, dt: f64) -> f64 {
    (t + dt) - t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_smoothly_to_the_nominal_rate_and_ends_at_the_path_end() {
        let sut = restart_law(10.0, 0.3, 0.1, 0.5, 0.1).unwrap();
        assert_eq!(sut.eval(9.0).gamma, 0.3);
        assert_eq!(sut.eval(9.0).gamma_dot, 0.0);
        let mid = sut.eval(10.25);
        assert!((mid.gamma_dot - 0.05).abs() < 1e-12);
        let after = sut.eval(10.6);
        assert!((after.gamma_dot - 0.1).abs() < 1e-12 && after.gamma_ddot.abs() < 1e-12);
        assert!((sut.eval(10.5).gamma - 0.325).abs() < 1e-12);
        assert!((sut.eval(sut.end()).gamma - 1.0).abs() < 1e-12);
        assert!(sut.validate().is_ok(), "ends at rest");
        // Never faster than the nominal rate, never backwards.
        for n in 0..1000 {
            let p = sut.eval(10.0 + n as f64 * 0.01);
            assert!(p.gamma_dot >= 0.0 && p.gamma_dot <= 0.1 + 1e-12);
        }
    }

    #[test]
    fn a_fast_restart_at_a_large_clock_time_ends_at_rest_on_its_breaks() {
        // Regression: the coefficients used the nominal durations, the
        // validation the differences of the breaks; at t = 4e5 s and a
        // rate of 1.5/s the brake's end missed rest by 1e-7/s² and the
        // law was refused (a robot at rest never restarted).
        for t0 in [1e3, 4e5, 3e6] {
            for gamma0 in [0.1, 0.44, 0.9] {
                let law = restart_law(t0 + 0.0076, gamma0, 1.538, 0.25, 0.1);
                assert!(law.is_ok(), "t0 {t0}, γ0 {gamma0}: {law:?}");
                // And it reaches the end of the path (a task finishes).
                let end = law.unwrap().eval(t0 + 10.0).gamma;
                assert!((end - 1.0).abs() < 1e-13, "t0 {t0}, γ0 {gamma0}: {end}");
            }
        }
    }

    #[test]
    fn near_the_end_a_quintic_reaches_the_end_at_rest() {
        let sut = restart_law(0.0, 0.99, 0.1, 0.5, 0.1).unwrap();
        let end = sut.eval(sut.end());
        assert!((end.gamma - 1.0).abs() < 1e-12);
        let peak = (0..100)
            .map(|n| sut.eval(sut.end() * n as f64 / 100.0).gamma_dot)
            .fold(0.0, f64::max);
        assert!(peak <= 0.1 + 1e-9);
        assert!(restart_law(0.0, 0.5, 0.0, 0.5, 0.1).is_err());
    }
}
