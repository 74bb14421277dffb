//! The controller's own stop, found back from a state: the engagement
//! time at which a stopping robot, not on any plan this service commanded,
//! began the stop the controller runs on its own ([`own_stop_plan`]). A
//! root search over `[t_s − t_wc, t_s]`: a scan, bisection at each sign
//! change, and a golden-section search at each near-zero extremum.

use ssm_shm_types::{TimingLaw, TimingPoint, own_stop_plan, stop_point};

/// Samples of the engagement-time scan of `own_stop_engagement` over `[t_s −
/// t_wc, t_s]` (3.9 ms apart with the shipped `t_wc` = 0.5 s).
pub const OWN_STOP_SCAN: usize = 128;

/// Most roots and extrema of the `γ` residual `own_stop_engagement` refines: a
/// bound on its time (sane laws give at most 3; a path message crafted to
/// wiggle gets a stop, not milliseconds of search).
pub const OWN_STOP_REFINEMENTS: usize = 8;

/// Bisection for the root of `f` in `[a, b]` (`f(a)`, `f(b)` of opposite
/// signs, `fa = f(a)`), to the last representable time: the final bracket
/// (its ends straddle the root, or a jump of `f`: a law that starts
/// moving at once).
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, fa: f64) -> (f64, f64) {
    let neg = fa < 0.0;
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if !(m > a && m < b) {
            break;
        }
        if (f(m) < 0.0) == neg {
            a = m;
        } else {
            b = m;
        }
    }
    (a, b)
}

/// Golden-section search for the minimum of `s · f` in `[a, b]` (`s` =
/// ±1: the extremum of `f` towards zero, not a root of it).
fn extremum(f: impl Fn(f64) -> f64, s: f64, mut a: f64, mut b: f64) -> f64 {
    const G: f64 = 0.618_033_988_749_894_8;
    let (mut c, mut d) = (b - G * (b - a), a + G * (b - a));
    let (mut fc, mut fd) = (s * f(c), s * f(d));
    for _ in 0..48 {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - G * (b - a);
            fc = s * f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + G * (b - a);
            fd = s * f(d);
        }
    }
    0.5 * (a + b)
}

/// An engagement time `t_e ∈ [t_s − t_wc, t_s]` of the controller's own
/// stop of `law` ([`own_stop_plan`]) that puts the stop's point at `t_s`
/// where a state stamped `t_s` at `gamma` says, if there is one: among the
/// engagement times that put `γ` at `t_s` at `gamma` (the roots of the `γ` residual, which need not be monotone in
/// `t_e`: a law whose acceleration falls, e.g. at the end of a ramp,
/// makes a later stop end short of an earlier one) and the two ends of
/// the interval, one whose stop point `matches` (the state's tolerances). The
/// roots: a scan of [`OWN_STOP_SCAN`] steps, each sign change refined by
/// bisection, and around each sampled extremum of the residual a
/// golden-section search for that extremum, and if it crosses zero, for
/// the roots on both sides (two roots closer than a step); at most
/// [`OWN_STOP_REFINEMENTS`] of them.
pub(super) fn own_stop_engagement(
    law: &TimingLaw,
    t_s: f64,
    t_wc: f64,
    gamma: f64,
    matches: impl Fn(&TimingPoint) -> bool,
) -> Option<f64> {
    let at = |t_e: f64| stop_point(&own_stop_plan(law, t_e, t_wc), t_s);
    let res = |t_e: f64| at(t_e).gamma - gamma;
    let ok = |t_e: f64| matches(&at(t_e));
    let found = |t_e: f64| ok(t_e).then_some(t_e);
    let either = |(a, b): (f64, f64)| found(a).or_else(|| found(b));
    let step = t_wc / OWN_STOP_SCAN as f64;
    let te = |k: usize| {
        if k == OWN_STOP_SCAN {
            t_s
        } else {
            t_s - t_wc + step * k as f64
        }
    };
    if let Some(t) = found(te(0)).or_else(|| found(t_s)) {
        return Some(t);
    }
    // (time, residual) of the last two samples.
    let mut back = [(te(0), res(te(0))); 2];
    let mut refined = 0;
    for k in 1..=OWN_STOP_SCAN {
        if refined >= OWN_STOP_REFINEMENTS {
            return None;
        }
        let (t, g) = (te(k), res(te(k)));
        let (t1, g1) = back[1];
        if g == 0.0 {
            if ok(t) {
                return Some(t);
            }
        } else if g1 != 0.0 && (g < 0.0) != (g1 < 0.0) {
            refined += 1;
            if let Some(t) = either(bisect(res, t1, t, g1)) {
                return Some(t);
            }
        } else if k >= 2 {
            let (t0, g0) = back[0];
            // An extremum of the residual at the middle sample, near
            // enough to zero that its two roots may lie within these two
            // steps.
            if (g1 - g0) * (g - g1) < 0.0
                && g1.abs() < g0.abs()
                && g1.abs() < g.abs()
                && g1.abs() <= (g1 - g0).abs() + (g - g1).abs()
            {
                refined += 1;
                let m = extremum(res, g1.signum(), t0, t);
                let gm = res(m);
                if ok(m) {
                    return Some(m);
                }
                if (gm < 0.0) != (g1 < 0.0)
                    && let Some(t) =
                        either(bisect(res, t0, m, g0)).or_else(|| either(bisect(res, m, t, gm)))
                {
                    return Some(t);
                }
            }
        }
        back = [back[1], (t, g)];
    }
    None
}
