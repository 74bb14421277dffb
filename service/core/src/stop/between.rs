//! Bounds between the setpoints: how far a quantity can rise above the
//! larger of its values at the two ends of an interval of the stop.
//!
//! For `f` twice differentiable on `[a, b]`, `h = b − a`, linear
//! interpolation gives `f(t) ≤ max(f(a), f(b)) + (h²/8) sup |f̈|` on
//! `[a, b]`. So a limit verified at points `h` apart, each value widened by
//! `(h²/8) sup |f̈|`, holds at every instant. This module bounds `sup |f̈|`
//! over a whole stop, cheaply and soundly, for:
//!
//! * the kinematics: `q − c`, `q̇`, `q̈`, `q⃛` of each joint, whose second
//!   derivatives `q̈ … q⁽⁵⁾` follow from the path's derivatives in `γ`
//!   (`P_n = sup |q⁽ⁿ⁾(γ)|` over the `γ` the stop covers, [`path_box`]) and
//!   the stop law's time derivatives (`Γ_n = sup |γ⁽ⁿ⁾(t)|`,
//!   [`timing_box`]) by Faà di Bruno's formula with absolute values, e.g.
//!   `|q⃛| ≤ P₃Γ₁³ + 3P₂Γ₁Γ₂ + P₁Γ₃`;
//! * the torque of every parameter set `π` of the model's box. Along a
//!   path, `τ(t, π) = γ̈ a(γ) + γ̇² b(γ) + g(γ) + β_v q̇ + β_c sign(q̇)` with
//!   `a = A(γ)π`, `b = B(γ)π`, `g = G(γ)π` the inertial, velocity and
//!   gravity regressors at the path point (`A = Y₀(q, 0, q′)`,
//!   `B = Y₀(q, q′, q″)` without gravity, `G = Y(q, 0, 0)`), so
//!   `τ̈ = γ⁗a + 2γ⃛γ̇a′ + γ̈γ̇²a″ + γ̈²a′ + s̈b + 2ṡγ̇b′ + s(γ̇²b″ + γ̈b′)
//!   + γ̇²g″ + γ̈g′ + β_v q⃛` (`s = γ̇²`), and `|a⁽ⁿ⁾| ≤ Σ_jk |A⁽ⁿ⁾_ijk| |π_jk|max`
//!   with `A, A′, A″` (and `B`, `G`) over a stretch of `γ` from
//!   second-order Taylor numbers in `γ` over balls
//!   ([`Taylor2`]`<`[`MidRad`]`>`). These geometric bounds depend on the
//!   path only: they are computed once per stretch of `γ`
//!   ([`GEOMETRY_CHUNKS`] per path) and kept until the path changes.
//!   Between sign changes of `q̇_i` the Coulomb term is constant; where the
//!   stop may change the sign of `q̇_i` (`q′_i` over its `γ` holds 0) the
//!   margin adds `2 β_c,i`.

use super::state_box::{path_box, timing_box};
use crate::dynamics::{Motion, Regressor, body_motion_with_gravity, regressor};
use crate::model::{NUM_BARY, RobotModel};
use crate::scalar::{MidRad, Scalar, Taylor2};
use ssm_shm_types::{JointPath, MAX_DOF, StopPlan};

/// Stretches of `γ` whose geometric bounds are kept per path.
pub const GEOMETRY_CHUNKS: usize = 64;

/// Sub-balls of the stop's `u ∈ [0, 1]` over which `Γ_n` is taken.
const TIMING_PIECES: usize = 8;

/// Geometric bounds of one stretch of `γ`, per joint:
/// `[Â₀, Â₁, Â₂, B̂₀, B̂₁, B̂₂, Ĝ₁, Ĝ₂]` (`X̂_n ≥ sup |X⁽ⁿ⁾(γ) π|`).
type Geometry = [[f64; 8]; MAX_DOF];

/// A joint-space quantity as Taylor numbers over balls.
type Jets = [Taylor2<MidRad>; MAX_DOF];

/// Buffers of the between-setpoint bounds, and the geometric bounds of
/// the last path.
#[derive(Debug, Clone)]
pub struct BetweenWorkspace {
    motion: Motion<Taylor2<MidRad>>,
    regressor: Regressor<Taylor2<MidRad>>,
    path: JointPath,
    geometry: [Option<Geometry>; GEOMETRY_CHUNKS],
    /// Geometric bounds computed (each costs three regressor evaluations
    /// in Taylor–ball arithmetic).
    pub geometry_evaluations: u64,
}

impl Default for BetweenWorkspace {
    fn default() -> Self {
        Self {
            motion: Motion::default(),
            regressor: Regressor::default(),
            path: JointPath::default(),
            geometry: [None; GEOMETRY_CHUNKS],
            geometry_evaluations: 0,
        }
    }
}

/// How far each quantity may rise between two points `h` apart, per joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Margins {
    /// Position, rad.
    pub position: [f64; MAX_DOF],
    /// Speed, rad/s.
    pub speed: [f64; MAX_DOF],
    /// Acceleration, rad/s².
    pub acceleration: [f64; MAX_DOF],
    /// Jerk, rad/s³.
    pub jerk: [f64; MAX_DOF],
    /// Torque, N m (without the Coulomb switch: [`Curvature::switch`]).
    pub torque: [f64; MAX_DOF],
}

/// Second derivatives' bounds of a stop, before the `h²/8` factor, and
/// what they are made of (to bound a stretch of the stop more tightly).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Curvature {
    /// `sup |q̈_i|, |q⃛_i|, |q⁗_i|, |q⁽⁵⁾_i|`: for position, speed,
    /// acceleration and jerk.
    pub kinematic: [[f64; 4]; MAX_DOF],
    /// `sup |τ̈_i|` over the parameter box, N m/s².
    pub torque: [f64; MAX_DOF],
    /// `2 β_c,i` where the stop may change the sign of `q̇_i` somewhere
    /// (`q′_i` over its `γ` holds 0 and is not identically 0: a joint the
    /// stretch does not move stands still), else 0; [`Self::switch`] says
    /// where.
    pub coulomb_switch: [f64; MAX_DOF],
    path_sups: [[f64; 6]; MAX_DOF],
    geometry: Geometry,
    viscous: [f64; MAX_DOF],
}

impl Curvature {
    /// The margins for points `h` apart.
    pub fn margins(&self, h: f64) -> Margins {
        margins_from(&self.kinematic, &self.torque, h)
    }

    /// The Coulomb term's possible switch between two points at `γ_a` and
    /// `γ_b` on `path`: `2 β_c,i` unless `q′_i` keeps its sign between them
    /// (`|q′_i(γ_a)| > sup|q″_i| · |γ_b − γ_a|`, mean value theorem). `q̇_i =
    /// q′_i γ̇` with `γ̇ > 0` inside a stop keeps its sign then; at the
    /// final standstill the point's own static band covers it.
    pub fn switch(&self, path: &JointPath, gamma_a: f64, gamma_b: f64) -> [f64; MAX_DOF] {
        let mut out = [0.0; MAX_DOF];
        if self.coulomb_switch.iter().all(|c| *c == 0.0) {
            return out;
        }
        let dq = path.eval(gamma_a).dq;
        let span = (gamma_b - gamma_a).abs();
        for i in 0..MAX_DOF {
            let reach = self.path_sups[i][2] * span * (1.0 + 1e-9) + 1e-12;
            if self.coulomb_switch[i] > 0.0 && !(dq[i].abs() > reach) {
                out[i] = self.coulomb_switch[i];
            }
        }
        out
    }

    /// The margins for points `h` apart within `[ta, tb]` of `plan` (the
    /// stop law's derivatives bounded over that stretch only; never wider
    /// than [`Self::margins`]).
    pub fn margins_over(&self, plan: &StopPlan, ta: f64, tb: f64, h: f64) -> Margins {
        let b = timing_box(plan, ta, tb);
        let g: [f64; 6] = core::array::from_fn(|n| b[n].mag());
        let (mut kin, mut tq) = sups(&self.path_sups, &self.geometry, &self.viscous, &g);
        for i in 0..MAX_DOF {
            for k in 0..4 {
                kin[i][k] = kin[i][k].min(self.kinematic[i][k]);
            }
            tq[i] = tq[i].min(self.torque[i]);
        }
        margins_from(&kin, &tq, h)
    }
}

fn margins_from(kin: &[[f64; 4]; MAX_DOF], tq: &[f64; MAX_DOF], h: f64) -> Margins {
    let k = h * h / 8.0 * (1.0 + 1e-9);
    Margins {
        position: core::array::from_fn(|i| k * kin[i][0]),
        speed: core::array::from_fn(|i| k * kin[i][1]),
        acceleration: core::array::from_fn(|i| k * kin[i][2]),
        jerk: core::array::from_fn(|i| k * kin[i][3]),
        torque: core::array::from_fn(|i| k * tq[i]),
    }
}

/// The kinematic and torque second-derivative bounds from the path's
/// (`P_n`) and the stop law's (`Γ_n`) sups and the geometric bounds.
fn sups(
    pn: &[[f64; 6]; MAX_DOF],
    geo: &Geometry,
    viscous: &[f64; MAX_DOF],
    g: &[f64; 6],
) -> ([[f64; 4]; MAX_DOF], [f64; MAX_DOF]) {
    let (g1, g2, g3, g4, g5) = (g[1], g[2], g[3], g[4], g[5]);
    let (s0, s1, s2) = (g1 * g1, 2.0 * g1 * g2, 2.0 * g2 * g2 + 2.0 * g1 * g3);
    let mut kin = [[0.0; 4]; MAX_DOF];
    let mut tq = [0.0; MAX_DOF];
    for i in 0..MAX_DOF {
        let (p1, p2, p3, p4, p5) = (pn[i][1], pn[i][2], pn[i][3], pn[i][4], pn[i][5]);
        let q2 = p2 * g1 * g1 + p1 * g2;
        let q3 = p3 * g1.powi(3) + 3.0 * p2 * g1 * g2 + p1 * g3;
        let q4 = p4 * g1.powi(4)
            + 6.0 * p3 * g1 * g1 * g2
            + 3.0 * p2 * g2 * g2
            + 4.0 * p2 * g1 * g3
            + p1 * g4;
        let q5 = p5 * g1.powi(5)
            + 10.0 * p4 * g1.powi(3) * g2
            + 15.0 * p3 * g1 * g2 * g2
            + 10.0 * p3 * g1 * g1 * g3
            + 10.0 * p2 * g2 * g3
            + 5.0 * p2 * g1 * g4
            + p1 * g5;
        kin[i] = [q2, q3, q4, q5].map(|x| x * (1.0 + 1e-9));
        let [a0, a1, a2, b0, b1, b2, gg1, gg2] = geo[i];
        let rigid = g4 * a0
            + 2.0 * g3 * g1 * a1
            + g2 * g1 * g1 * a2
            + g2 * g2 * a1
            + s2 * b0
            + 2.0 * s1 * g1 * b1
            + s0 * (g1 * g1 * b2 + g2 * b1)
            + g1 * g1 * gg2
            + g2 * gg1;
        tq[i] = (viscous[i] * q3 + rigid) * (1.0 + 1e-9);
    }
    (kin, tq)
}

/// `Γ_n = sup |γ⁽ⁿ⁾|` over the stop, `n = 0..=5` (index 0 unused). For
/// the brake, over each phase on its own (two pieces each): within a
/// phase `γ⁗ = γ⁽⁵⁾ = 0`, and every interval the verification bounds lies
/// within one phase (its points cut at the switches).
fn timing_sups(plan: &StopPlan) -> [f64; 6] {
    let mut g = [0.0f64; 6];
    if plan.law() == Some(ssm_shm_types::StopLaw::Brake) {
        let mut c0 = plan.t_star;
        for d in plan.phase {
            if d > 0.0 {
                let c1 = c0 + d;
                for (a, b) in [(c0, c0 + 0.5 * d), (c0 + 0.5 * d, c1)] {
                    let bx = timing_box(plan, a, b);
                    for n in 1..6 {
                        g[n] = g[n].max(bx[n].mag());
                    }
                }
                c0 = c1;
            }
        }
        return g;
    }
    for p in 0..TIMING_PIECES {
        let ta = plan.t_star + plan.t_s * p as f64 / TIMING_PIECES as f64;
        let tb = plan.t_star + plan.t_s * (p + 1) as f64 / TIMING_PIECES as f64;
        let b = timing_box(plan, ta, tb);
        for n in 1..6 {
            g[n] = g[n].max(b[n].mag());
        }
    }
    g
}

/// Geometric bounds over `γ ∈ [lo, hi]` (Taylor numbers in `γ` over balls).
fn geometry(model: &RobotModel, ws: &mut BetweenWorkspace, lo: f64, hi: f64) -> Geometry {
    let p = path_box(&ws.path, lo, hi);
    let t = |a: usize, i: usize| Taylor2::new(p[a][i], p[a + 1][i], p[a + 2][i]);
    let zero = [Taylor2::<MidRad>::from_f64(0.0); MAX_DOF];
    let q: [Taylor2<MidRad>; MAX_DOF] = core::array::from_fn(|i| t(0, i));
    let q1: [Taylor2<MidRad>; MAX_DOF] = core::array::from_fn(|i| t(1, i));
    let q2: [Taylor2<MidRad>; MAX_DOF] = core::array::from_fn(|i| t(2, i));
    let bb = &model.bary;
    let mut out = [[0.0; 8]; MAX_DOF];
    // A = Y₀(q, 0, q′), B = Y₀(q, q′, q″) (no gravity), G = Y(q, 0, 0).
    let cases: [(&Jets, &Jets, [f64; 3], usize); 3] = [
        (&zero, &q1, [0.0; 3], 0),
        (&q1, &q2, [0.0; 3], 3),
        (&zero, &zero, model.gravity, 6),
    ];
    for (qd, qdd, g, slot) in cases {
        body_motion_with_gravity(model, g, &q, qd, qdd, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        for i in 0..model.dof {
            let mut s = [0.0; 3];
            for j in i..=model.dof {
                for c in 0..NUM_BARY {
                    let y = &ws.regressor.y[i][j][c];
                    let m = bb.mag[j][c];
                    s[0] += y.v.mag() * m;
                    s[1] += y.d.mag() * m;
                    s[2] += y.dd.mag() * m;
                }
            }
            if slot == 6 {
                out[i][6] = s[1];
                out[i][7] = s[2];
            } else {
                out[i][slot..slot + 3].copy_from_slice(&s);
            }
        }
    }
    ws.geometry_evaluations += 1;
    out
}

impl BetweenWorkspace {
    /// How many stretches of `γ` a [`curvature`] of `plan` on `path` would
    /// have to bound first (not cached: each costs
    /// [`crate::stop::work::GEOMETRY`]).
    pub fn missing_chunks(&self, path: &JointPath, plan: &StopPlan) -> u32 {
        let (c0, c1) = chunk_range(plan);
        if self.path != *path {
            return (c1 - c0 + 1) as u32;
        }
        (c0..=c1).filter(|c| self.geometry[*c].is_none()).count() as u32
    }
}

/// The stretches of `γ` the stop meets.
fn chunk_range(plan: &StopPlan) -> (usize, usize) {
    let (g_lo, g_hi) = (
        plan.gamma.clamp(0.0, 1.0),
        plan.eval(plan.t_star + plan.t_s).gamma.clamp(0.0, 1.0),
    );
    let (g_lo, g_hi) = (g_lo.min(g_hi), g_lo.max(g_hi));
    let c0 = ((g_lo * GEOMETRY_CHUNKS as f64).floor() as usize).min(GEOMETRY_CHUNKS - 1);
    let c1 = ((g_hi * GEOMETRY_CHUNKS as f64).floor() as usize).min(GEOMETRY_CHUNKS - 1);
    (c0, c1)
}

/// The second derivatives' bounds of `plan` on `path` (geometric bounds
/// reused while the path stays the same).
pub fn curvature(
    model: &RobotModel,
    ws: &mut BetweenWorkspace,
    path: &JointPath,
    plan: &StopPlan,
) -> Curvature {
    if ws.path != *path {
        ws.path = *path;
        ws.geometry = [None; GEOMETRY_CHUNKS];
    }
    let g = timing_sups(plan);
    let (g_lo, g_hi) = (
        plan.gamma.clamp(0.0, 1.0),
        plan.eval(plan.t_star + plan.t_s).gamma.clamp(0.0, 1.0),
    );
    let (g_lo, g_hi) = (g_lo.min(g_hi), g_lo.max(g_hi));
    let pb = path_box(path, g_lo, g_hi);
    let mut out = Curvature::default();
    for i in 0..model.dof {
        out.path_sups[i] = core::array::from_fn(|n| pb[n][i].mag());
        let f = &model.uncertainty.friction[i];
        out.viscous[i] = f.viscous.mag();
        // A joint the stretch does not move (`q′_i` identically 0 over
        // it: its box is exactly [0, 0]) stands still at every instant
        // (`q̇_i = q′_i γ̇ = 0`): every point's own static band
        // `[−β_c, β_c]` covers it, and its Coulomb term cannot switch.
        let held = pb[1][i].mid == 0.0 && pb[1][i].rad == 0.0;
        if !held && pb[1][i].mid.abs() <= pb[1][i].rad {
            out.coulomb_switch[i] = 2.0 * f.coulomb.mag();
        }
    }
    // Geometric bounds over the chunks the stop's γ meets.
    let (c0, c1) = chunk_range(plan);
    for c in c0..=c1 {
        let gc = match ws.geometry[c] {
            Some(gc) => gc,
            None => {
                let lo = c as f64 / GEOMETRY_CHUNKS as f64;
                let hi = (c + 1) as f64 / GEOMETRY_CHUNKS as f64;
                let gc = geometry(model, ws, lo, hi);
                ws.geometry[c] = Some(gc);
                gc
            }
        };
        for i in 0..model.dof {
            for n in 0..8 {
                out.geometry[i][n] = out.geometry[i][n].max(gc[i][n]);
            }
        }
    }
    let (kin, tq) = sups(&out.path_sups, &out.geometry, &out.viscous, &g);
    out.kinematic = kin;
    out.torque = tq;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stop::joint_state;

    /// A joint the path holds (its `q′` identically 0) stands still through
    /// the stop: no Coulomb switch is charged for it, and its torque at
    /// every sampled instant and parameter set lies within the band its
    /// points are evaluated with (the static Coulomb band included).
    #[test]
    fn a_held_joint_charges_no_coulomb_switch_and_stays_within_its_point_band() {
        let model = RobotModel::panda().unwrap();
        let q0 = model.home;
        // Joint 1 turns, the others are held.
        let coeffs: Vec<[f64; 6]> = (0..model.dof)
            .map(|j| [q0[j], if j == 0 { 1.0 } else { 0.0 }, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let path = JointPath::new(&[0.0, 1.0], &[coeffs]).unwrap();
        let plan = StopPlan::new(0.0, 0.0, 0.8, 0.0, 0.3);
        let mut ws = BetweenWorkspace::default();
        let curv = curvature(&model, &mut ws, &path, &plan);
        assert!(curv.coulomb_switch[0] == 0.0, "joint 1 moves one way");
        for i in 1..model.dof {
            assert_eq!(curv.coulomb_switch[i], 0.0, "held joint {i}");
        }
        // Independent: sampled parameter sets at 200 instants; a held
        // joint's torque stays within the robust band at that instant.
        let mut dws = crate::dynamics::DynamicsWorkspace::new();
        // The nominal set with the static Coulomb force at either end of
        // its band, on every joint.
        let samples: Vec<crate::model::ParamSample> = [1.0, -1.0]
            .iter()
            .map(|s| {
                let mut p = model.nominal_parameters();
                p.stiction = [*s; MAX_DOF];
                p
            })
            .collect();
        for k in 0..=200 {
            let tp = plan.eval(plan.t_s * k as f64 / 200.0);
            let js = joint_state(&path, &tp);
            let band =
                crate::dynamics::robust_torque_bounds(&model, &mut dws, &js.q, &js.qd, &js.qdd);
            for p in &samples {
                let known = model.with_known_parameters(p);
                let tau =
                    crate::dynamics::inverse_dynamics(&known, &mut dws, &js.q, &js.qd, &js.qdd);
                for i in 1..model.dof {
                    assert!(js.qd[i] == 0.0);
                    assert!(
                        tau[i] >= band[i].lo - 1e-9 && tau[i] <= band[i].hi + 1e-9,
                        "joint {i}"
                    );
                }
            }
        }
    }

    /// The margins bound the rise between points 1 ms apart, checked on a
    /// dense scan of the same stops (20 points per millisecond), and the
    /// regressor split `γ̈ A + γ̇² B + G` is the regressor.
    #[test]
    fn no_sampled_value_between_setpoints_exceeds_the_setpoints_plus_the_margin() {
        let model = RobotModel::panda().unwrap();
        let (path, law) = crate::stop::test_leg();
        let mut ws = BetweenWorkspace::default();
        let mut dws = crate::dynamics::DynamicsWorkspace::new();
        for (t_star, t_s) in [(0.6, 0.08), (1.2, 0.02), (0.9, 0.005), (0.45, 0.2)] {
            let s = law.eval(t_star);
            let plan = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t_s);
            let h = 1e-3;
            let curv = curvature(&model, &mut ws, &path, &plan);
            let m = curv.margins(h);
            let n = (t_s / h).ceil() as usize;
            for k in 0..n {
                let ta = t_star + k as f64 * h;
                let tb = (t_star + (k + 1) as f64 * h).min(t_star + t_s);
                // The margins of this interval alone (never wider), and
                // the Coulomb switch where q̇ may change sign in it.
                let mut m = curv.margins_over(&plan, ta, tb, h);
                let (ga, gb) = (plan.eval(ta).gamma, plan.eval(tb).gamma);
                let sw = curv.switch(&path, ga, gb);
                for i in 0..model.dof {
                    m.torque[i] += sw[i];
                }
                let ends = [ta, tb].map(|t| {
                    let x = joint_state(&path, &plan.eval(t));
                    let tau = crate::dynamics::robust_torque_bounds(
                        &model, &mut dws, &x.q, &x.qd, &x.qdd,
                    );
                    (x, tau)
                });
                for d in 1..20 {
                    let t = ta + (tb - ta) * d as f64 / 20.0;
                    let x = joint_state(&path, &plan.eval(t));
                    let tau = crate::dynamics::robust_torque_bounds(
                        &model, &mut dws, &x.q, &x.qd, &x.qdd,
                    );
                    let e = &ends;
                    for i in 0..model.dof {
                        let top = |f: &dyn Fn(usize) -> f64| f(0).max(f(1));
                        assert!(x.qd[i].abs() <= top(&|z| e[z].0.qd[i].abs()) + m.speed[i]);
                        assert!(
                            x.qdd[i].abs() <= top(&|z| e[z].0.qdd[i].abs()) + m.acceleration[i]
                        );
                        assert!(x.qddd[i].abs() <= top(&|z| e[z].0.qddd[i].abs()) + m.jerk[i]);
                        assert!(
                            tau[i].hi <= top(&|z| e[z].1[i].hi) + m.torque[i],
                            "{t_s} {t} {i}"
                        );
                        assert!(
                            tau[i].lo >= -top(&|z| -e[z].1[i].lo) - m.torque[i],
                            "{t_s} {t} {i}"
                        );
                    }
                }
            }
            let _ = &m;
            eprintln!(
                "t_s {t_s}: torque margin / limit {:?}, jerk {:?}",
                core::array::from_fn::<f64, MAX_DOF, _>(|i| m.torque[i] / model.limits.tau_max[i]),
                core::array::from_fn::<f64, MAX_DOF, _>(|i| m.jerk[i] / model.limits.jerk_max[i])
            );
        }
        assert!(ws.geometry_evaluations > 0 && ws.geometry_evaluations < 8);
    }
}
