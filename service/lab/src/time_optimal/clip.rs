//! Feasibility without the cone solver: forward reachability of `b` over
//! the polygons, each step a two-variable LP solved by clipping.

use super::*;

/// Clip a convex polygon (or segment, or point) `(x, y)` by
/// `cx·x + cy·y ≤ r`.
pub(super) fn clip(poly: &[(f64, f64)], cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    let out_of = |p: &(f64, f64)| cx * p.0 + cy * p.1 - r;
    let n = poly.len();
    if n == 1 {
        return if out_of(&poly[0]) <= 0.0 {
            poly.to_vec()
        } else {
            Vec::new()
        };
    }
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(n + 2);
    for k in 0..n {
        let (p, q) = (poly[k], poly[(k + 1) % n]);
        let (sp, sq) = (out_of(&p), out_of(&q));
        if sp <= 0.0 {
            out.push(p);
        }
        if (sp <= 0.0) != (sq <= 0.0) {
            let t = sp / (sp - sq);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    out.dedup();
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

/// Whether the fixed-end programme at this grid is feasible: forward
/// reachability of `b` (an interval per grid point, each step a
/// two-variable linear programme in `(b_k, b_{k+1})` solved by clipping),
/// exact for the polygon constraints. Much cheaper than a cone solve.
pub(super) fn reachable(g: &Grid, n: usize, v2: f64, b_top: f64) -> bool {
    let k2 = n as f64 / (2.0 * g.d); // 1 / 2Δ
    let (mut lo, mut hi) = (v2, v2);
    for k in 0..n {
        let mut poly = if hi > lo {
            vec![(lo, 0.0), (hi, 0.0), (hi, b_top), (lo, b_top)]
        } else {
            vec![(lo, 0.0), (lo, b_top)]
        };
        // a = (y − x)/2Δ with x = b_k, y = b_{k+1}.
        for h in &g.planes[k] {
            poly = clip(&poly, h.cb - h.ca * k2, h.ca * k2, h.r);
        }
        for h in &g.planes[k + 1] {
            poly = clip(&poly, -h.ca * k2, h.cb + h.ca * k2, h.r);
        }
        if poly.is_empty() {
            return false;
        }
        lo = poly
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        hi = poly.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    }
    lo <= 1e-12 * v2
}
