//! The convex programme for one stop distance `D` (second-order cones,
//! solved by clarabel in scaled unknowns).

use super::*;

/// The cone programme at one distance, in scaled variables
/// `β_k = b_k / v₀²`, `α_k = 2Δ a_k / v₀²`, `c̃_k = c_k / v₀`, `d̃_k = v₀ d_k`
/// with `β_0 = c̃_0 = 1`, `β_N = c̃_N = 0` substituted: the unknowns are
/// `β_1..β_{N−1}`, `c̃_1..c̃_{N−1}`, `α_0..α_{N−1}`, `d̃_0..d̃_{N−1}`, and
/// `T = (2Δ / v₀) Σ d̃_k`. The accelerations are unknowns of their own (not
/// differences of `β`) so that the solver's tolerance applies to them
/// directly. Returns `a_0..a_{N−1}`, or `None` if infeasible or the solver
/// did not reach a solution.
pub(super) fn solve_programme(
    n: usize,
    delta: f64,
    v0: f64,
    sets: &[Vec<HalfPlane>],
) -> Result<Option<Vec<f64>>, TimeOptimalError> {
    let v2 = v0 * v0;
    // Columns: β_k, c̃_k (interior k only), α_k, d̃_k.
    let ib = |k: usize| (k > 0 && k < n).then(|| k - 1);
    let ic = |k: usize| (k > 0 && k < n).then(|| n - 1 + k - 1);
    let ia = |k: usize| 2 * (n - 1) + k;
    let id = |k: usize| 2 * (n - 1) + n + k;
    let fixed = |k: usize| if k == 0 { 1.0 } else { 0.0 };
    let nvar = 2 * (n - 1) + 2 * n;
    let (mut ri, mut cj, mut val, mut rhs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0usize;
    // Adds `coef · x` to row `r`: a column, or for a fixed end (`col =
    // None`) the constant `coef · fixed` moved to the right-hand side.
    let mut term =
        |r: usize, col: Option<usize>, fixed: f64, coef: f64, rhs: &mut Vec<f64>| match col {
            Some(c) => {
                ri.push(r);
                cj.push(c);
                val.push(coef);
            }
            None => rhs[r] -= coef * fixed,
        };
    // β_{k+1} − β_k − α_k = 0.
    for k in 0..n {
        rhs.push(0.0);
        term(row, ib(k + 1), fixed(k + 1), 1.0, &mut rhs);
        term(row, ib(k), fixed(k), -1.0, &mut rhs);
        term(row, Some(ia(k)), 0.0, -1.0, &mut rhs);
        row += 1;
    }
    let n_zero = row;
    // Torque: (a_{j−1}, b_j) and (a_j, b_j) in F(γ_j).
    let ka = v2 / (2.0 * delta);
    for (j, set) in sets.iter().enumerate() {
        for h in set {
            for k in one_sided(j, n) {
                let (ca, cb) = (h.ca * ka, h.cb * v2);
                let scale = ca.abs().max(cb.abs());
                if !(scale > 0.0) {
                    continue;
                }
                rhs.push(h.r / scale);
                term(row, Some(ia(k)), 0.0, ca / scale, &mut rhs);
                term(row, ib(j), fixed(j), cb / scale, &mut rhs);
                row += 1;
            }
        }
    }
    let n_nonneg = row - n_zero;
    // c̃_k² ≤ β_k: (1 + β, β − 1, 2c̃) in the second-order cone.
    for k in 1..n {
        rhs.extend_from_slice(&[1.0, -1.0, 0.0]);
        term(row, ib(k), 0.0, -1.0, &mut rhs);
        term(row + 1, ib(k), 0.0, -1.0, &mut rhs);
        term(row + 2, ic(k), 0.0, -2.0, &mut rhs);
        row += 3;
    }
    // d̃_k (c̃_k + c̃_{k+1}) ≥ 1: (x + d̃, x − d̃, 2), x = c̃_k + c̃_{k+1}.
    for k in 0..n {
        rhs.extend_from_slice(&[0.0, 0.0, 2.0]);
        for r in [row, row + 1] {
            term(r, ic(k), fixed(k), -1.0, &mut rhs);
            term(r, ic(k + 1), fixed(k + 1), -1.0, &mut rhs);
        }
        term(row, Some(id(k)), 0.0, -1.0, &mut rhs);
        term(row + 1, Some(id(k)), 0.0, 1.0, &mut rhs);
        row += 3;
    }
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(n_zero), NonnegativeConeT(n_nonneg)];
    cones.extend(std::iter::repeat_n(SecondOrderConeT(3), 2 * n - 1));
    let a = CscMatrix::new_from_triplets(row, nvar, ri, cj, val);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    for k in 0..n {
        q[id(k)] = 1.0;
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .direct_solve_method("qdldl".to_string())
        .tol_feas(SOLVER_TOL)
        .tol_gap_abs(SOLVER_TOL)
        .tol_gap_rel(SOLVER_TOL)
        .build()
        .map_err(|e| TimeOptimalError::Solver(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings)
        .map_err(|e| TimeOptimalError::Solver(e.to_string()))?;
    solver.solve();
    Ok(match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            (0..n)
                .map(|k| x.get(ia(k)).map(|al| al * ka))
                .collect::<Option<Vec<f64>>>()
        }
        _ => None,
    })
}
