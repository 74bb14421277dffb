//! The free end: the search over the stop distance `D` (bisection for
//! `D_min`, slope checks, golden section), verification of every solve,
//! and [`time_optimal_stop`].

use super::*;

/// One verified candidate stop.
#[derive(Debug, Clone)]
pub(super) struct Candidate {
    pub(super) d: f64,
    pub(super) t: f64,
    pub(super) gamma: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) a: Vec<f64>,
    pub(super) time: Vec<f64>,
    pub(super) util: f64,
    pub(super) margin: f64,
    /// Reference profile of the viscous tangent and the levels.
    pub(super) b_ref: Vec<f64>,
    /// The polygons used.
    pub(super) planes: Vec<Vec<HalfPlane>>,
}

/// Fixed data of one call.
pub(super) struct Problem<'a> {
    pub(super) model: &'a RobotModel,
    pub(super) path: &'a JointPath,
    pub(super) gamma0: f64,
    pub(super) v0: f64,
    pub(super) n: usize,
    pub(super) enc: Enclosure,
    pub(super) b_top: f64,
    pub(super) start: PointSet,
    pub(super) start_fric: [[FricBound; 2]; MAX_DOF],
}

#[derive(Debug, Default)]
pub(super) struct Counters {
    pub(super) solves: usize,
    pub(super) rejected: usize,
}

/// Largest enclosure torque ÷ limit at `(γ, b)` for the accelerations `acc`.
pub(super) fn utilization(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    gamma: f64,
    b: f64,
    acc: &[f64],
) -> f64 {
    let pp = p.path.eval(gamma);
    let sb = b.max(0.0).sqrt();
    let qd: [f64; MAX_DOF] = core::array::from_fn(|i| pp.dq[i] * sb);
    let mut u: f64 = 0.0;
    for &a in acc {
        let qdd: [f64; MAX_DOF] = core::array::from_fn(|i| pp.ddq[i] * b + pp.dq[i] * a);
        let band = match p.enc {
            Enclosure::Service => robust_torque_bounds(p.model, ws, &pp.q, &qd, &qdd),
            Enclosure::BaryBox => bary_box_bounds(p.model, ws, &pp.q, &qd, &qdd),
        };
        for i in 0..p.model.dof {
            let m = band[i].lo.abs().max(band[i].hi.abs()) / p.model.limits.tau_max[i];
            u = if m.is_nan() { f64::INFINITY } else { u.max(m) };
        }
    }
    u
}

/// The accelerations acting at grid point `j` of `n`: `a_{j−1}` and `a_j`.
pub(super) fn one_sided(j: usize, n: usize) -> impl Iterator<Item = usize> {
    [j.checked_sub(1), (j < n).then_some(j)]
        .into_iter()
        .flatten()
}

/// The grid and the inner polygons at one distance.
pub(super) struct Grid {
    pub(super) d: f64,
    pub(super) gamma: Vec<f64>,
    /// Reference profile of the viscous tangent and of the polygon levels.
    pub(super) refs: Vec<f64>,
    pub(super) planes: Vec<Vec<HalfPlane>>,
    pub(super) frics: Vec<[[FricBound; 2]; MAX_DOF]>,
}

/// Grid and polygons at distance `d`; `b_ref` is the reference profile
/// (`None`: constant deceleration, `v₀² (1 − k/N)`). `None` if some
/// polygon is empty.
pub(super) fn grid(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    d: f64,
    b_ref: Option<&[f64]>,
) -> Result<Option<Grid>, TimeOptimalError> {
    let n = p.n;
    let delta = d / n as f64;
    let v2 = p.v0 * p.v0;
    let gamma: Vec<f64> = (0..=n)
        .map(|j| {
            if j == n {
                p.gamma0 + d
            } else {
                p.gamma0 + delta * j as f64
            }
        })
        .collect();
    let refs: Vec<f64> = (0..=n)
        .map(|j| {
            b_ref
                .and_then(|r| r.get(j).copied())
                .unwrap_or(v2 * (1.0 - j as f64 / n as f64))
        })
        .collect();
    let mut sets: Vec<PointSet> = Vec::with_capacity(n + 1);
    let mut frics = Vec::with_capacity(n + 1);
    sets.push(p.start.clone());
    frics.push(p.start_fric);
    for j in 1..=n {
        let at_rest = j == n;
        let pm = PointModel::new(p.model, ws, p.path, gamma[j], p.v0, refs[j], at_rest);
        let lv = levels(refs[j], v2, p.b_top);
        let fixed = at_rest.then_some(0.0);
        match point_set(&pm, p.model, p.enc, &lv, fixed, sets.last(), gamma[j])? {
            Some(s) => sets.push(s),
            None => return Ok(None),
        }
        frics.push(pm.fric);
    }
    Ok(Some(Grid {
        d,
        gamma,
        refs,
        planes: sets.into_iter().map(|s| s.planes).collect(),
        frics,
    }))
}

/// Solve the cone programme on `g` and verify the result.
pub(super) fn solve_grid(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    g: Grid,
    cnt: &mut Counters,
) -> Result<Option<Candidate>, TimeOptimalError> {
    let n = p.n;
    let d = g.d;
    let delta = d / n as f64;
    let v2 = p.v0 * p.v0;
    cnt.solves += 1;
    let Some(acc) = solve_programme(n, delta, p.v0, &g.planes)? else {
        return Ok(None);
    };
    // Integrate the accelerations; the end is at rest exactly.
    let mut b = Vec::with_capacity(n + 1);
    b.push(v2);
    for k in 0..n {
        let next = if k + 1 == n {
            0.0
        } else {
            (b[k] + 2.0 * delta * acc[k]).max(0.0)
        };
        b.push(next);
    }
    let a: Vec<f64> = (0..n).map(|k| (b[k + 1] - b[k]) / (2.0 * delta)).collect();
    let mut time = Vec::with_capacity(n + 1);
    time.push(0.0);
    let mut t = 0.0;
    for k in 0..n {
        let s = b[k].sqrt() + b[k + 1].sqrt();
        if !(s > 0.0) {
            return Ok(None);
        }
        t += 2.0 * delta / s;
        time.push(t);
    }
    let mut util: f64 = 0.0;
    let mut margin: f64 = 0.0;
    for j in 0..=n {
        let acc: Vec<f64> = one_sided(j, n).map(|k| a[k]).collect();
        util = util.max(utilization(p, ws, g.gamma[j], b[j], &acc));
        for f in g.frics[j].iter().flatten() {
            margin = margin.max(f.margin(b[j]));
        }
    }
    if !(util <= 1.0 + VERIFY_TOL) || !t.is_finite() {
        cnt.rejected += 1;
        return Ok(None);
    }
    Ok(Some(Candidate {
        d,
        t,
        gamma: g.gamma,
        b,
        a,
        time,
        util,
        margin,
        b_ref: g.refs,
        planes: g.planes,
    }))
}

/// Build, check and solve at distance `d`.
pub(super) fn probe(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    d: f64,
    b_ref: Option<&[f64]>,
    cnt: &mut Counters,
) -> Result<Option<Candidate>, TimeOptimalError> {
    match grid(p, ws, d, b_ref)? {
        Some(g) if reachable(&g, p.n, p.v0 * p.v0, p.b_top) => solve_grid(p, ws, g, cnt),
        _ => Ok(None),
    }
}

/// Relative conservatism of the inner polygons at the candidate: at each
/// interior grid point, the gap between the polygon's `a`-interval at
/// `b_k` and the exact one, relative to the exact end (both ends).
pub(super) fn polygon_gap(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    c: &Candidate,
) -> Result<f64, TimeOptimalError> {
    let mut gap: f64 = 0.0;
    for j in 1..p.n {
        let pm = PointModel::new(p.model, ws, p.path, c.gamma[j], p.v0, c.b_ref[j], false);
        for dir in [-1.0, 1.0] {
            let chord = polygon_end(&c.planes[j], c.b[j], dir);
            let exact = boundary(&pm, p.model, p.enc, c.b[j], dir, chord, c.gamma[j])?;
            if let (Some(chord), Some(exact)) = (chord, exact) {
                gap = gap.max(dir * (exact - chord) / exact.abs().max(f64::MIN_POSITIVE));
            }
        }
    }
    Ok(gap)
}

/// Golden-section search for the minimum of `f` on `(lo, hi]` down to a
/// bracket of `tol · hi`, where `f = +∞` (an infeasible distance) counts
/// as larger than any finite value: with `f` infinite below some distance
/// and unimodal above it, the bracket keeps the minimiser.
pub(super) fn golden<E>(
    mut lo: f64,
    mut hi: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> Result<f64, E>,
) -> Result<(), E> {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    let mut it = 0;
    while hi - lo > tol * hi && it < MAX_GOLDEN {
        it += 1;
        if f1 < f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = f(x1)?;
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = f(x2)?;
        }
    }
    Ok(())
}

/// The robust time-optimal path-consistent stop from `(γ*, γ̇*) =
/// (gamma, gamma_dot)` on `path` (see the module documentation).
pub fn time_optimal_stop(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    gamma: f64,
    gamma_dot: f64,
    cfg: &TimeOptimalConfig,
) -> Result<TimeOptimalStop, TimeOptimalError> {
    use TimeOptimalError::BadInput;
    if !(gamma.is_finite() && (0.0..1.0).contains(&gamma)) {
        return Err(BadInput("γ* must be in [0, 1)"));
    }
    if !(gamma_dot.is_finite() && gamma_dot > 0.0) {
        return Err(BadInput("γ̇* must be finite and positive"));
    }
    if cfg.grid_points < 3 {
        return Err(BadInput("at least 3 grid points are needed"));
    }
    if !(cfg.max_distance > 0.0) {
        return Err(BadInput("max_distance must be positive"));
    }
    if !(cfg.tolerance > 0.0 && cfg.tolerance < 1.0) {
        return Err(BadInput("tolerance must be in (0, 1)"));
    }
    let v0 = gamma_dot;
    let v2 = v0 * v0;
    let b_top = SPEED_CAP * SPEED_CAP * v2;
    let d_max = cfg.max_distance.min(1.0 - gamma);
    let pm = PointModel::new(model, ws, path, gamma, v0, v2, false);
    let lv = levels(v2, v2, b_top);
    let start = point_set(&pm, model, cfg.enclosure, &lv, Some(v2), None, gamma)?
        .ok_or(TimeOptimalError::StartInfeasible { gamma, gamma_dot })?;
    // The shortest distance braking at the start's limit all the way.
    let a_start = start.chains[0].first().map_or(0.0, |c| c.1);
    let d_guess = if a_start < 0.0 {
        v2 / (2.0 * -a_start)
    } else {
        d_max
    };
    let p = Problem {
        model,
        path,
        gamma0: gamma,
        v0,
        n: cfg.grid_points - 1,
        enc: cfg.enclosure,
        b_top,
        start,
        start_fric: pm.fric,
    };
    let mut cnt = Counters::default();
    let tol = cfg.tolerance;
    let feasible = |d: f64, ws: &mut DynamicsWorkspace| -> Result<bool, TimeOptimalError> {
        Ok(grid(&p, ws, d, None)?.is_some_and(|g| reachable(&g, p.n, v2, b_top)))
    };
    // 1. The shortest feasible distance D_min: bracket, then bisection.
    let (mut lo, mut hi) = (0.0, (BRACKET * d_guess).min(d_max));
    while !feasible(hi, ws)? {
        if hi >= d_max {
            return Err(TimeOptimalError::Infeasible {
                max_distance: d_max,
            });
        }
        lo = hi;
        hi = (BRACKET * hi).min(d_max);
    }
    while hi - lo > tol * hi {
        let mid = 0.5 * (lo + hi);
        if feasible(mid, ws)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // 2. The time just above D_min (a few tries if a solve fails verification).
    let mut first: Option<Candidate> = None;
    let mut d_f = hi;
    for _ in 0..SOLVE_TRIES {
        if d_f > d_max {
            break;
        }
        first = probe(&p, ws, d_f, None, &mut cnt)?;
        if first.is_some() {
            break;
        }
        d_f *= 1.0 + 4.0 * tol;
    }
    let mut best = first.ok_or(TimeOptimalError::Infeasible {
        max_distance: d_max,
    })?;
    // 3. If T grows beyond D_min (checked at two distances), the optimum is
    //    at D_min (T is taken unimodal); otherwise golden-section search.
    let mut interior = false;
    let mut t_prev = best.t;
    for f in SLOPE_CHECKS {
        let d = best.d * (1.0 + f);
        if d > d_max {
            break;
        }
        if let Some(c) = probe(&p, ws, d, None, &mut cnt)? {
            interior |= c.t < t_prev;
            t_prev = c.t;
            if c.t < best.t {
                best = c;
            }
        }
    }
    if interior {
        let (mut lo, mut hi) = (d_f, (BRACKET * d_f).min(d_max));
        loop {
            golden(lo, hi, tol, |d| {
                Ok::<f64, TimeOptimalError>(match probe(&p, ws, d, None, &mut cnt)? {
                    Some(c) => {
                        let t = c.t;
                        if t < best.t {
                            best = c;
                        }
                        t
                    }
                    None => f64::INFINITY,
                })
            })?;
            // Widen the bracket if the optimum may lie beyond it.
            if hi >= d_max || best.d < 0.9 * hi {
                break;
            }
            lo = 0.5 * best.d;
            hi = (BRACKET * hi).min(d_max);
        }
    }
    // Re-solve at the best distance with the tangent and the levels at the optimum.
    if let Some(c) = probe(&p, ws, best.d, Some(&best.b), &mut cnt)?
        && c.t < best.t
    {
        best = c;
    }
    let gap = polygon_gap(&p, ws, &best)?;
    Ok(TimeOptimalStop {
        t_s: best.t,
        distance: best.d,
        solves: cnt.solves,
        gamma: best.gamma,
        rate_sq: best.b,
        accel: best.a,
        time: best.time,
        utilization: best.util,
        friction_margin: best.margin,
        polygon_gap: gap,
        rejected: cnt.rejected,
    })
}
