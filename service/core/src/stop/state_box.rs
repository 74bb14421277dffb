//! The joint state over a time interval of a stop, as balls
//! ([`MidRad`]): every `q, q̇, q̈, q⃛` the stop passes through between two
//! instants lies inside.
//!
//! The stop law in `u = (t − t*)/T ∈ [u_a, u_b]` (shm-types `StopPlan`),
//! with `w = 1 − u`, `b = a₀T + 3v₀`:
//! `γ̇ = w³ (v₀ + b u)`, `γ̈ = [b w³ − 3 w² (v₀ + b u)] / T`,
//! `γ⃛ = [6 w (v₀ + b u) − 6 b w²] / T²`,
//! `γ = γ* + T [v₀ (u − 3u²/2 + u³ − u⁴/4) + b (u²/2 − u³ + 3u⁴/4 − u⁵/5)]`,
//! each evaluated over the ball of `u`; the path's polynomials over the
//! ball of `γ` (per segment it meets, joined); then the chain rule
//! `q̇ = q′γ̇`, `q̈ = q″γ̇² + q′γ̈`, `q⃛ = q‴γ̇³ + 3q″γ̇γ̈ + q′γ⃛`.

use crate::scalar::{MidRad, Scalar};
use ssm_shm_types::{JointPath, MAX_DOF, MAX_PATH_SEGMENTS, POLY_COEFFS, StopPlan};

/// Joint position and its first three time derivatives over an interval.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StateBox {
    /// Position, rad.
    pub q: [MidRad; MAX_DOF],
    /// Velocity, rad/s.
    pub qd: [MidRad; MAX_DOF],
    /// Acceleration, rad/s².
    pub qdd: [MidRad; MAX_DOF],
    /// Jerk, rad/s³.
    pub qddd: [MidRad; MAX_DOF],
    /// Snap (fourth derivative), rad/s⁴.
    pub qdddd: [MidRad; MAX_DOF],
    /// Fifth derivative, rad/s⁵.
    pub q5: [MidRad; MAX_DOF],
}

/// `f(x_m) + f′([x]) · [−r, r]`: the mean-value form of `f` over the ball
/// `x_m ± r`, from `f` at the midpoint and `f′` over the ball (second
/// order in `r`, where the plain ball evaluation is first order).
#[inline]
fn mean_value(at_mid: MidRad, deriv: MidRad, r: f64) -> MidRad {
    MidRad::new(at_mid.mid, at_mid.rad + deriv.mag() * r)
}

/// The stop law's `γ` and its first six time derivatives at the ball `u`.
fn stop_law(plan: &StopPlan, u: MidRad) -> [MidRad; 7] {
    let big_t = plan.t_s;
    let v0 = plan.gamma_dot;
    let b = plan.gamma_ddot * big_t + 3.0 * v0;
    let w = MidRad::from_f64(1.0) - u;
    let w2 = w * w;
    let w3 = w2 * w;
    let lin = u * b + v0;
    let g1 = w3 * lin;
    let g2 = (w3 * b - w2 * lin * 3.0) * (1.0 / big_t);
    let g3 = (w * lin * 6.0 - w2 * (6.0 * b)) * (1.0 / (big_t * big_t));
    let g4 = (w * (18.0 * b) - lin * 6.0) * (1.0 / (big_t * big_t * big_t));
    let g5 = MidRad::from_f64(-24.0 * b) * (1.0 / (big_t * big_t * big_t * big_t));
    // Position: Horner in u of v₀ p₁(u) + b p₂(u).
    let c = [
        0.0,
        v0,
        -1.5 * v0 + 0.5 * b,
        v0 - b,
        -0.25 * v0 + 0.75 * b,
        -0.2 * b,
    ];
    let mut p = MidRad::from_f64(c[5]);
    for k in (0..5).rev() {
        p = p * u + c[k];
    }
    [
        p * big_t + plan.gamma,
        g1,
        g2,
        g3,
        g4,
        g5,
        MidRad::from_f64(0.0),
    ]
}

/// The brake's `γ` and first five time derivatives over `t ∈ [ta, tb]`:
/// per phase the cubic `advance(s_k, j_k, u)` over the ball of its local
/// time `u` (mean-value form where narrower), joined over the phases the
/// stretch meets. Within one phase `γ⁗ = γ⁽⁵⁾ = 0`; a stretch with a
/// switch strictly inside (beyond `StopPlan::switch_tolerance`) has an unbounded
/// `γ⁗` (the jerk jumps there), so its fourth and fifth derivatives are
/// returned unbounded: the between-point margins of such a stretch are
/// infinite, and the verification's points cut at every switch.
fn brake_box(plan: &StopPlan, ta: f64, tb: f64) -> [MidRad; 6] {
    let big_t = plan.t_s;
    let s = ssm_shm_types::brake::phase_states(
        plan.gamma,
        plan.gamma_dot,
        plan.gamma_ddot,
        &plan.phase,
        &plan.jerk,
    );
    let c = [0.0, plan.phase[0], plan.phase[0] + plan.phase[1], big_t];
    let snap = |tau: f64| {
        if tau >= big_t - plan.switch_tolerance() {
            big_t
        } else {
            tau.max(0.0)
        }
    };
    let (ua, ub) = (snap(ta - plan.t_star), snap(tb - plan.t_star));
    let (ua, ub) = (ua.min(ub), ua.max(ub));
    let tol = plan.switch_tolerance();
    let mut out: Option<[MidRad; 6]> = None;
    let mut spans = false;
    for k in 0..3 {
        let (lo, hi) = (c[k], c[k + 1]);
        if plan.phase[k] <= 0.0 || ub < lo - tol || ua > hi + tol {
            continue;
        }
        if k > 0 && ua < lo - tol && ub > lo + tol {
            spans = true;
        }
        let u = MidRad::hull(
            (ua.max(lo) - lo).clamp(0.0, plan.phase[k]),
            (ub.min(hi) - lo).clamp(0.0, plan.phase[k]),
        );
        let (g, v, a, j) = (s[k].0, s[k].1, s[k].2, plan.jerk[k]);
        // γ, γ̇, γ̈ of the cubic at a ball of u, γ⃛ = j.
        let at = |x: MidRad| -> [MidRad; 4] {
            let jj = MidRad::from_f64(j);
            let p = x * (x * (x * (j / 6.0) + a * 0.5) + v) + g;
            let d1 = x * (x * (j * 0.5) + a) + v;
            let d2 = x * j + a;
            [p, d1, d2, jj]
        };
        let mid = at(MidRad::from_f64(u.mid));
        let over = at(u);
        let d = |n: usize| -> MidRad {
            if n < 3 {
                let mv = mean_value(mid[n], over[n + 1], u.rad);
                if mv.rad < over[n].rad { mv } else { over[n] }
            } else {
                over[3]
            }
        };
        let zero = MidRad::from_f64(0.0);
        let piece = [d(0), d(1), d(2), d(3), zero, zero];
        out = Some(match out {
            None => piece,
            Some(prev) => core::array::from_fn(|n| prev[n].join(&piece[n])),
        });
    }
    // Nothing met (a plan at rest): γ* with zero derivatives.
    let zero = MidRad::from_f64(0.0);
    let mut b = out.unwrap_or([MidRad::from_f64(plan.gamma), zero, zero, zero, zero, zero]);
    if spans {
        b[4] = MidRad::new(0.0, f64::INFINITY);
        b[5] = MidRad::new(0.0, f64::INFINITY);
    }
    b
}

/// `γ` and its first five time derivatives of `plan` over `t ∈ [ta, tb]`
/// (clipped to the stop).
pub fn timing_box(plan: &StopPlan, ta: f64, tb: f64) -> [MidRad; 6] {
    if plan.law() == Some(ssm_shm_types::StopLaw::Brake) {
        return brake_box(plan, ta, tb);
    }
    let big_t = plan.t_s;
    // `StopPlan::eval` is at rest from `u ≥ 1 − 1e-12` on (the end time
    // `t* + T` rounds): so is the box.
    let snap = |u: f64| if u >= 1.0 - 1e-12 { 1.0 } else { u.max(0.0) };
    let ua = snap((ta - plan.t_star) / big_t);
    let ub = snap((tb - plan.t_star) / big_t);
    let u = MidRad::hull(ua, ub);
    let at = stop_law(plan, MidRad::from_f64(u.mid));
    let over = stop_law(plan, u);
    // d/du = T d/dt.
    let r = u.rad * big_t;
    core::array::from_fn(|k| {
        let mv = mean_value(at[k], over[k + 1], r);
        // Both enclose; keep the narrower.
        if mv.rad < over[k].rad { mv } else { over[k] }
    })
}

/// `n!/(n − o)!`: the factor of `c_n` in the `o`-th derivative of `sⁿ`.
const FALLING: [[f64; POLY_COEFFS]; POLY_COEFFS + 1] = {
    let mut t = [[0.0; POLY_COEFFS]; POLY_COEFFS + 1];
    let mut o = 0;
    while o <= POLY_COEFFS {
        let mut n = 0;
        while n < POLY_COEFFS {
            if n >= o {
                let mut p = 1.0;
                let mut k = n + 1 - o;
                while k <= n {
                    p *= k as f64;
                    k += 1;
                }
                t[o][n] = p;
            }
            n += 1;
        }
        o += 1;
    }
    t
};

/// The `o`-th derivative of `Σ c_n s^n` at the ball `s` (Horner on the
/// differentiated coefficients `c_n n!/(n − o)!`; 0 beyond degree 5).
#[inline]
fn derivative(c: &[f64; POLY_COEFFS], s: MidRad, o: usize) -> MidRad {
    if o >= POLY_COEFFS {
        return MidRad::from_f64(0.0);
    }
    let f = &FALLING[o];
    let mut p = MidRad::from_f64(c[POLY_COEFFS - 1] * f[POLY_COEFFS - 1]);
    for n in (o..POLY_COEFFS - 1).rev() {
        p = p * s + c[n] * f[n];
    }
    p
}

/// Derivatives `first..first + N` in `γ` of `path` over `γ ∈ [lo, hi]`
/// (clamped to `[0, 1]`), each the narrower of the plain ball evaluation
/// and the mean-value form, joined over the segments met; the path's
/// joints only (`path.dof`), zero beyond.
fn path_derivatives<const N: usize>(
    path: &JointPath,
    lo: f64,
    hi: f64,
    first: usize,
) -> [[MidRad; MAX_DOF]; N] {
    let n = (path.n_segments as usize).clamp(1, MAX_PATH_SEGMENTS);
    let dof = (path.dof as usize).min(MAX_DOF);
    let (lo, hi) = (lo.clamp(0.0, 1.0), hi.clamp(0.0, 1.0));
    let mut out: Option<[[MidRad; MAX_DOF]; N]> = None;
    for k in 0..n {
        let (b0, b1) = (path.breaks[k], path.breaks[k + 1]);
        if hi < b0 || lo > b1 {
            continue;
        }
        let h = b1 - b0;
        let s = MidRad::hull(
            ((lo.max(b0) - b0) / h).max(0.0),
            ((hi.min(b1) - b0) / h).min(1.0),
        );
        let i1 = 1.0 / h;
        let scale = [
            1.0,
            i1,
            i1 * i1,
            i1 * i1 * i1,
            i1 * i1 * i1 * i1,
            i1 * i1 * i1 * i1 * i1,
        ];
        let mut seg = [[MidRad::default(); MAX_DOF]; N];
        let mid = MidRad::from_f64(s.mid);
        for j in 0..dof {
            let c = &path.coeffs[k][j];
            // The ball values of orders first..=first + N, once each.
            let mut over = derivative(c, s, first);
            for (slot, o) in (first..first + N).enumerate() {
                let next = derivative(c, s, o + 1);
                let mv = mean_value(derivative(c, mid, o), next, s.rad);
                let v = if mv.rad < over.rad { mv } else { over };
                seg[slot][j] = v * scale[o];
                over = next;
            }
        }
        out = Some(match out {
            None => seg,
            Some(prev) => {
                core::array::from_fn(|o| core::array::from_fn(|j| prev[o][j].join(&seg[o][j])))
            }
        });
    }
    // Unreachable for a valid path (the segments cover [0, 1]); a NaN box
    // fails every check.
    out.unwrap_or([[MidRad::new(f64::NAN, f64::NAN); MAX_DOF]; N])
}

/// `q` and its first five derivatives in `γ` of `path` over
/// `γ ∈ [lo, hi]` (clamped to `[0, 1]`).
pub fn path_box(path: &JointPath, lo: f64, hi: f64) -> [[MidRad; MAX_DOF]; 6] {
    path_derivatives::<6>(path, lo, hi, 0)
}

/// `q′`, `q″` and `q‴` of `path` over `γ ∈ [lo, hi]`: [`path_box`]'s
/// entries 1..=3, computed alone.
pub fn path_slopes(path: &JointPath, lo: f64, hi: f64) -> [[MidRad; MAX_DOF]; 3] {
    path_derivatives::<3>(path, lo, hi, 1)
}

/// The joint state of `plan` on `path` over `t ∈ [ta, tb]`.
pub fn stop_state_box(path: &JointPath, plan: &StopPlan, ta: f64, tb: f64) -> StateBox {
    let [g, g1, g2, g3, g4, g5] = timing_box(plan, ta, tb);
    let [q, p1, p2, p3, p4, p5] = path_box(path, g.lo(), g.hi());
    let (g1_2, g1_3) = (g1 * g1, g1 * g1 * g1);
    let mut out = StateBox {
        q,
        ..Default::default()
    };
    // Faà di Bruno up to the fifth derivative of q(γ(t)).
    for i in 0..MAX_DOF {
        out.qd[i] = p1[i] * g1;
        out.qdd[i] = p2[i] * g1_2 + p1[i] * g2;
        out.qddd[i] = p3[i] * g1_3 + p2[i] * g1 * g2 * 3.0 + p1[i] * g3;
        out.qdddd[i] = p4[i] * g1_2 * g1_2
            + p3[i] * g1_2 * g2 * 6.0
            + p2[i] * g2 * g2 * 3.0
            + p2[i] * g1 * g3 * 4.0
            + p1[i] * g4;
        out.q5[i] = p5[i] * g1_3 * g1_2
            + p4[i] * g1_3 * g2 * 10.0
            + p3[i] * g1 * g2 * g2 * 15.0
            + p3[i] * g1_2 * g3 * 10.0
            + p2[i] * g2 * g3 * 10.0
            + p2[i] * g1 * g4 * 5.0
            + p1[i] * g5;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stop::joint_state;
    use ssm_shm_types::TimingLaw;

    /// Dense samples of a stop lie inside the boxes of their intervals.
    #[test]
    fn boxes_contain_every_sampled_state_of_their_interval() {
        let w = [
            [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
            [0.8, 0.2, -0.5, -1.2, 0.4, 2.0, -0.3],
            [-0.4, 0.6, 0.5, -2.4, -0.8, 1.0, 0.9],
        ];
        let path = JointPath::rest_to_rest(&w).unwrap();
        let law = TimingLaw::to_rest(0.0, 3.9, 4.1).unwrap();
        for (t_star, t_s) in [(0.7, 0.05), (1.98, 0.3), (1.2, 0.002), (3.0, 0.0173)] {
            let s = law.eval(t_star);
            let plan = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t_s);
            let mut worst = [0.0f64; 4];
            let mut peak = [1e-300f64; 4];
            for k in 0..=1000 {
                let x = joint_state(&path, &plan.eval(t_star + t_s * k as f64 / 1000.0));
                for (o, v) in [x.q, x.qd, x.qdd, x.qddd].iter().enumerate() {
                    peak[o] = v.iter().fold(peak[o], |m, y| m.max(y.abs()));
                }
            }
            let dt = 1e-3_f64.min(t_s);
            let mut ta = t_star;
            while ta < t_star + t_s {
                let tb = (ta + dt).min(t_star + t_s);
                let b = stop_state_box(&path, &plan, ta, tb);
                let mut lo = [[f64::INFINITY; MAX_DOF]; 4];
                let mut hi = [[f64::NEG_INFINITY; MAX_DOF]; 4];
                for k in 0..=40 {
                    let t = ta + (tb - ta) * k as f64 / 40.0;
                    let x = joint_state(&path, &plan.eval(t));
                    let v = [x.q, x.qd, x.qdd, x.qddd];
                    let bx = [b.q, b.qd, b.qdd, b.qddd];
                    for o in 0..4 {
                        for i in 0..MAX_DOF {
                            assert!(bx[o][i].contains(v[o][i]), "order {o} joint {i} at {t}");
                            lo[o][i] = lo[o][i].min(v[o][i]);
                            hi[o][i] = hi[o][i].max(v[o][i]);
                        }
                    }
                }
                // Snap and fifth derivative: by central differences of
                // the analytic jerk, inside the interval.
                let tm = 0.5 * (ta + tb);
                let h = 1e-6 * t_s;
                let j = |t: f64| joint_state(&path, &plan.eval(t)).qddd;
                let (jm, j0, jp) = (j(tm - h), j(tm), j(tm + h));
                for i in (0..MAX_DOF).filter(|_| tb - ta > 1e-6) {
                    let d4 = (jp[i] - jm[i]) / (2.0 * h);
                    let d5 = (jp[i] - 2.0 * j0[i] + jm[i]) / (h * h);
                    let tol4 = 1e-5 * (b.qdddd[i].mag() + 1.0);
                    assert!(
                        (d4 - b.qdddd[i].mid).abs() <= b.qdddd[i].rad + tol4,
                        "q4 {i}"
                    );
                    let tol5 = 1e-2 * (b.q5[i].mag() + 1.0);
                    assert!((d5 - b.q5[i].mid).abs() <= b.q5[i].rad + tol5, "q5 {i}");
                }
                // Tight: the balls are not much wider than the sampled
                // range (second order in the interval's length).
                let bx = [b.q, b.qd, b.qdd, b.qddd];
                for o in 0..4 {
                    for i in 0..MAX_DOF {
                        let half = 0.5 * (hi[o][i] - lo[o][i]);
                        worst[o] = worst[o].max((bx[o][i].rad - half) / peak[o]);
                    }
                }
                ta = tb;
            }
            // Excess of a ball over the sampled range, ÷ the peak over the
            // stop: ≤ 3 % on 1 ms intervals of stops of 17 ms and more
            // (a 2 ms stop in two halves is far wider: the verification
            // subdivides where it must).
            if t_s > 0.01 {
                assert!(worst.iter().all(|w| *w < 0.03), "{t_s}: {worst:?}");
            }
        }
    }

    #[test]
    fn a_box_across_a_path_break_joins_both_segments() {
        let w = [[0.0; MAX_DOF], [1.0; MAX_DOF], [0.0; MAX_DOF]];
        let path = JointPath::rest_to_rest(&w).unwrap();
        let b = path_box(&path, 0.49, 0.51);
        for g in [0.49, 0.495, 0.5, 0.505, 0.51] {
            let p = path.eval(g);
            for j in 0..MAX_DOF {
                assert!(b[0][j].contains(p.q[j]) && b[1][j].contains(p.dq[j]));
                assert!(b[2][j].contains(p.ddq[j]) && b[3][j].contains(p.dddq[j]));
            }
        }
    }
}
