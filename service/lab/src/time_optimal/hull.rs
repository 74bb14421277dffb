//! The inner polygon of the feasible set `F(γ)` at a grid point: exact
//! boundary points on a few levels of `b` (Newton on the worst
//! violation), their convex hull and its edges as half-planes.

use super::*;

/// The half-plane `ca·a + cb·b ≤ r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HalfPlane {
    pub(super) ca: f64,
    pub(super) cb: f64,
    pub(super) r: f64,
}

/// Worst relative violation `max_i± (H_i± − τ_lim,i)/τ_max,i` at
/// `(a, b)` and its slope in `a` (a subgradient of that convex function).
pub(super) fn violation(
    pm: &PointModel,
    model: &RobotModel,
    enc: Enclosure,
    a: f64,
    b: f64,
) -> (f64, f64) {
    let h = pm.eval(model, enc, a, b);
    let mut worst = (f64::NEG_INFINITY, 0.0);
    for i in 0..model.dof {
        let tau = model.limits.tau_max[i];
        let lim = tau * (1.0 - LIMIT_MARGIN);
        for s in &h[i] {
            let w = (s.v - lim) / tau;
            if w > worst.0 || w.is_nan() {
                worst = (w, s.a / tau);
            }
        }
    }
    worst
}

/// The end of the feasible `a`-interval at the level `b`: its lower end
/// for `dir = −1`, its upper end for `dir = +1`; `None` if the level is
/// infeasible within `|a| ≤ A_BOX`. Newton's method on the convex
/// piecewise-linear violation from outside the interval: every tangent
/// root stays outside (or on) the boundary, and the iteration ends on the
/// active piece, so the result is feasible to `ROOT_TOL`. `warm` is a
/// guess of the end (the neighbouring grid point's).
#[allow(clippy::too_many_arguments)]
pub(super) fn boundary(
    pm: &PointModel,
    model: &RobotModel,
    enc: Enclosure,
    b: f64,
    dir: f64,
    warm: Option<f64>,
    gamma: f64,
) -> Result<Option<f64>, TimeOptimalError> {
    let f = |a: f64| violation(pm, model, enc, a, b);
    let far = dir * A_BOX;
    let mut a = match warm {
        Some(w) if w.is_finite() && w.abs() < A_BOX => w + dir * WARM_STEP * (1.0 + w.abs()),
        _ => far,
    };
    let (mut w, mut s) = f(a);
    if w <= ROOT_TOL {
        // Inside: walk outwards until outside.
        let mut step = WARM_STEP * (1.0 + a.abs());
        loop {
            let next = a + dir * step;
            if dir * next >= A_BOX {
                let (wf, sf) = f(far);
                if wf <= ROOT_TOL {
                    return Ok(Some(far));
                }
                (a, w, s) = (far, wf, sf);
                break;
            }
            let (wn, sn) = f(next);
            if wn > ROOT_TOL {
                (a, w, s) = (next, wn, sn);
                break;
            }
            a = next;
            step *= 4.0;
        }
    }
    if !(dir * s > 0.0) {
        // Outside on the wrong side (or an empty level): start from the far end.
        if a == far {
            return Ok(None);
        }
        a = far;
        (w, s) = f(a);
        if w <= ROOT_TOL {
            return Ok(Some(far));
        }
        if !(dir * s > 0.0) {
            return Ok(None);
        }
    }
    for _ in 0..MAX_NEWTON {
        a -= w / s;
        (w, s) = f(a);
        if w <= ROOT_TOL {
            return Ok(Some(a));
        }
        if !(dir * s > 0.0) {
            return Ok(None);
        }
    }
    Err(TimeOptimalError::Polygon { gamma })
}

/// Lower end of the `a`-interval of the polygon `planes` at level `b`
/// (`dir = −1`) or its upper end (`dir = +1`); `None` if empty.
pub(super) fn polygon_end(planes: &[HalfPlane], b: f64, dir: f64) -> Option<f64> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for h in planes {
        let r = h.r - h.cb * b;
        if h.ca > 0.0 {
            hi = hi.min(r / h.ca);
        } else if h.ca < 0.0 {
            lo = lo.max(r / h.ca);
        } else if r < 0.0 {
            return None;
        }
    }
    (lo <= hi).then_some(if dir < 0.0 { lo } else { hi })
}

/// The inner polygon of `F(γ)` at one grid point.
#[derive(Debug, Clone, Default)]
pub(super) struct PointSet {
    /// Its half-planes.
    pub(super) planes: Vec<HalfPlane>,
    /// Boundary points `(b, a)` of the lower and the upper end of the
    /// `a`-interval, by increasing `b` (warm start of the next point).
    pub(super) chains: [Vec<(f64, f64)>; 2],
}

/// Linear interpolation of a chain `(b, a)` at `b` (clamped at its ends).
pub(super) fn interpolate(chain: &[(f64, f64)], b: f64) -> Option<f64> {
    let first = chain.first()?;
    if b <= first.0 {
        return Some(first.1);
    }
    for w in chain.windows(2) {
        let ((b0, a0), (b1, a1)) = (w[0], w[1]);
        if b <= b1 {
            return Some(if b1 > b0 {
                a0 + (a1 - a0) * (b - b0) / (b1 - b0)
            } else {
                a1
            });
        }
    }
    chain.last().map(|p| p.1)
}

/// Convex hull (counter-clockwise, no repeated or collinear points) of
/// points `(a, b)`: Andrew's monotone chain.
pub(super) fn hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    pts.dedup_by(|p, q| {
        (p.0 - q.0).abs() <= 1e-12 * (1.0 + q.0.abs())
            && (p.1 - q.1).abs() <= 1e-12 * (1.0 + q.1.abs())
    });
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), p: (f64, f64), q: (f64, f64)| {
        (p.0 - o.0) * (q.1 - o.1) - (p.1 - o.1) * (q.0 - o.0)
    };
    let chain = |it: &mut dyn Iterator<Item = (f64, f64)>| {
        let mut c: Vec<(f64, f64)> = Vec::new();
        for p in it {
            while c.len() >= 2 && cross(c[c.len() - 2], c[c.len() - 1], p) <= 0.0 {
                c.pop();
            }
            c.push(p);
        }
        c.pop();
        c
    };
    let mut out = chain(&mut pts.iter().copied());
    out.extend(chain(&mut pts.iter().rev().copied()));
    out
}

/// The inner polygon of the feasible set `F(γ)` at one grid point: the
/// convex hull of exact boundary points at the levels `levels[0]` (lower
/// end of the `a`-interval) and `levels[1]` (upper end), as half-planes;
/// `None` if it is empty. With `fixed_b` only that level is used and the
/// result is the exact interval. `warm`: the neighbouring point's set.
#[allow(clippy::too_many_arguments)]
pub(super) fn point_set(
    pm: &PointModel,
    model: &RobotModel,
    enc: Enclosure,
    levels: &[Vec<f64>; 2],
    fixed_b: Option<f64>,
    warm: Option<&PointSet>,
    gamma: f64,
) -> Result<Option<PointSet>, TimeOptimalError> {
    let mut set = PointSet::default();
    if let Some(b) = fixed_b {
        let guess = |side: usize| warm.and_then(|w| interpolate(&w.chains[side], b));
        let lo = boundary(pm, model, enc, b, -1.0, guess(0), gamma)?;
        let hi = boundary(pm, model, enc, b, 1.0, guess(1), gamma)?;
        let (Some(lo), Some(hi)) = (lo, hi) else {
            return Ok(None);
        };
        set.planes = vec![
            HalfPlane {
                ca: -1.0,
                cb: 0.0,
                r: -lo,
            },
            HalfPlane {
                ca: 1.0,
                cb: 0.0,
                r: hi,
            },
        ];
        set.chains = [vec![(b, lo)], vec![(b, hi)]];
        return Ok(Some(set));
    }
    let mut pts = Vec::new();
    for (side, dir) in [(0, -1.0), (1, 1.0)] {
        for &b in &levels[side] {
            let guess = warm.and_then(|w| interpolate(&w.chains[side], b));
            if let Some(a) = boundary(pm, model, enc, b, dir, guess, gamma)? {
                set.chains[side].push((b, a));
                pts.push((a, b));
            }
        }
    }
    let h = hull(pts);
    if h.len() < 3 {
        return Ok(None);
    }
    for k in 0..h.len() {
        let (p, q) = (h[k], h[(k + 1) % h.len()]);
        // Outward normal of the counter-clockwise edge p → q.
        let (ca, cb) = (q.1 - p.1, p.0 - q.0);
        set.planes.push(HalfPlane {
            ca,
            cb,
            r: ca * p.0 + cb * p.1,
        });
    }
    Ok(Some(set))
}

/// Levels of the boundary points at a grid point with reference `b_ref`:
/// dense around the reference for the lower end of the `a`-interval (the
/// braking limit), sparse for the upper end.
pub(super) fn levels(b_ref: f64, v2: f64, b_top: f64) -> [Vec<f64>; 2] {
    let clean = |mut v: Vec<f64>| {
        for x in v.iter_mut() {
            *x = x.clamp(0.0, b_top);
        }
        v.sort_by(f64::total_cmp);
        v.dedup_by(|p, q| (*p - *q).abs() <= 1e-9 * v2);
        v
    };
    let mut lower = vec![0.0, b_top];
    lower.extend(LEVEL_OFFSETS.iter().map(|o| b_ref + o * v2));
    [clean(lower), clean(vec![0.0, b_ref, v2, b_top])]
}
