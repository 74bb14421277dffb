//! How tight each enclosure is: width ÷ the width of an inner estimate of
//! the true torque range, per joint, over random states.
//!
//! The inner estimate at a state is the hull of the torques (computed by
//! plain Newton–Euler, independently of the enclosures) of
//! * parameter sets sampled in the box (half of them box vertices), and
//! * for each joint, the two *extremal* parameter sets: every parameter at
//!   the end of its interval that pushes that joint's torque up (or down),
//!   chosen from the regressor's signs at the state.
//!
//! Every one of them is a real member of the box, so the estimate is an
//! inner one, and each must also lie inside every enclosure (counted as a
//! miss otherwise).

use crate::sample_torque::sample_torque;
use crate::sampling::sample_params;
use rand::{Rng, RngExt};
use ssm_core::dynamics::{
    DynamicsWorkspace, bary_box_bounds, g_range, interval_rnea, regressor, robust_torque_bounds,
};
use ssm_core::model::{Friction, LinkInertia, MAX_BODIES, ParamSample, RobotModel};
use ssm_core::scalar::{Interval, V3};
use ssm_shm_types::MAX_DOF;

/// A random state within the joint limits: positions, speeds (zero with
/// probability 1/10 per joint, to exercise the Coulomb band) and
/// accelerations.
pub fn random_state<R: Rng + ?Sized>(
    model: &RobotModel,
    rng: &mut R,
) -> ([f64; MAX_DOF], [f64; MAX_DOF], [f64; MAX_DOF]) {
    let l = &model.limits;
    let n = model.dof;
    let mut q = [0.0; MAX_DOF];
    let mut qd = [0.0; MAX_DOF];
    let mut qdd = [0.0; MAX_DOF];
    for i in 0..n {
        q[i] = rng.random_range(l.q_min[i]..l.q_max[i]);
        qd[i] = if rng.random_bool(0.1) {
            0.0
        } else {
            rng.random_range(-l.qd_max[i]..l.qd_max[i])
        };
        qdd[i] = rng.random_range(-l.qdd_max[i]..l.qdd_max[i]);
    }
    (q, qd, qdd)
}

fn end(iv: &Interval, up: bool) -> f64 {
    if up { iv.hi } else { iv.lo }
}

/// The parameter set of the box that (to first order in the centre of
/// mass, exactly in everything else) maximises `s · τ_joint` at the state
/// whose regressor is in `ws` (`s = ±1`).
pub fn extremal_params(
    model: &RobotModel,
    ws: &DynamicsWorkspace,
    qd: &[f64; MAX_DOF],
    joint: usize,
    s: f64,
) -> ParamSample {
    let t = &model.tables();
    let boxes = model.box_bodies();
    let mut bodies = [LinkInertia::<f64>::zero(); MAX_BODIES];
    for j in 0..=model.dof {
        let b = &boxes[j];
        if j < joint {
            bodies[j] = LinkInertia {
                mass: b.mass.mid(),
                com: V3(core::array::from_fn(|k| b.com.0[k].mid())),
                inertia: core::array::from_fn(|k| b.inertia[k].mid()),
            };
            continue;
        }
        let row = &ws.regressor.y[joint][j];
        let (_, _, _, grad) = g_range(row, t, j);
        let com: [f64; 3] = core::array::from_fn(|k| end(&b.com.0[k], s * grad[k] >= 0.0));
        // g(c) = Y · π(m = 1, c, I_c = 0) decides the mass end.
        let pi = ssm_core::model::barycentric::to_barycentric(&LinkInertia {
            mass: 1.0,
            com: V3(com),
            inertia: [0.0; 6],
        });
        let g: f64 = (0..10).map(|k| row[k] * pi[k]).sum();
        let mass = if s * g >= 0.0 { b.mass.hi } else { b.mass.lo };
        let inertia = core::array::from_fn(|k| end(&b.inertia[k], s * row[4 + k] >= 0.0));
        bodies[j] = LinkInertia {
            mass,
            com: V3(com),
            inertia,
        };
    }
    let friction = core::array::from_fn(|i| {
        let f = &model.uncertainty.friction[i];
        let up = |x: f64| s * x >= 0.0;
        Friction {
            viscous: if up(qd[i]) {
                f.viscous.hi
            } else {
                f.viscous.lo
            },
            coulomb: if qd[i] == 0.0 || up(qd[i].signum()) {
                f.coulomb.hi
            } else {
                f.coulomb.lo
            },
        }
    });
    ParamSample {
        bodies,
        friction,
        stiction: [s; MAX_DOF],
    }
}

/// Summary of width ratios for one method and joint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RatioStats {
    /// Mean of width ÷ inner-estimate width.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Largest.
    pub max: f64,
    /// Smallest (≥ 1 for a sound enclosure).
    pub min: f64,
}

/// The tightness report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TightnessReport {
    /// States evaluated.
    pub states: usize,
    /// Random parameter sets per state (plus 2 extremal ones per joint).
    pub samples: usize,
    /// Per joint (the model's), the published interval RNEA.
    pub interval_rnea: Vec<RatioStats>,
    /// Per joint, the regressor over the barycentric box.
    pub bary_box: Vec<RatioStats>,
    /// Per joint, the enclosure the service uses.
    pub robust: Vec<RatioStats>,
    /// Per joint, the random-sample hull alone ÷ the full inner estimate
    /// (how much random sampling underestimates the range).
    pub random_hull: Vec<RatioStats>,
    /// Inner-estimate torques that fell outside an enclosure (must be 0).
    pub misses: usize,
}

fn stats(mut v: Vec<f64>) -> RatioStats {
    v.sort_by(f64::total_cmp);
    let n = v.len().max(1);
    RatioStats {
        mean: v.iter().sum::<f64>() / n as f64,
        median: v.get(v.len() / 2).copied().unwrap_or(f64::NAN),
        max: v.last().copied().unwrap_or(f64::NAN),
        min: v.first().copied().unwrap_or(f64::NAN),
    }
}

/// Evaluate `states` random states with `samples` random parameter sets
/// each plus the extremal ones.
pub fn tightness_report<R: Rng + ?Sized>(
    model: &RobotModel,
    rng: &mut R,
    states: usize,
    samples: usize,
) -> TightnessReport {
    let mut ws = DynamicsWorkspace::new();
    let mut ratios: [[Vec<f64>; MAX_DOF]; 4] =
        core::array::from_fn(|_| core::array::from_fn(|_| Vec::with_capacity(states)));
    let mut misses = 0;
    for _ in 0..states {
        let (q, qd, qdd) = random_state(model, rng);
        let encl = [
            interval_rnea(model, &mut ws, &q, &qd, &qdd),
            bary_box_bounds(model, &mut ws, &q, &qd, &qdd),
            robust_torque_bounds(model, &mut ws, &q, &qd, &qdd),
        ];
        let mut random: [Option<Interval>; MAX_DOF] = [None; MAX_DOF];
        let add = |hull: &mut [Option<Interval>; MAX_DOF],
                   tau: &[f64; MAX_DOF],
                   misses: &mut usize| {
            for i in 0..model.dof {
                if encl.iter().any(|e| !e[i].contains(tau[i])) {
                    *misses += 1;
                }
                hull[i] = Some(hull[i].map_or(Interval::point(tau[i]), |h| h.hull_point(tau[i])));
            }
        };
        for n in 0..samples {
            let vp = if n % 2 == 0 { 1.0 } else { 0.0 };
            let p = sample_params(model, rng, vp, model.payload.mass_max);
            let tau = sample_torque(model, &mut ws, &p, &q, &qd, &qdd);
            add(&mut random, &tau, &mut misses);
        }
        let mut inner = random;
        for joint in 0..model.dof {
            for s in [1.0, -1.0] {
                ssm_core::dynamics::body_motion(model, &q, &qd, &qdd, &mut ws.motion);
                regressor(&ws.motion, &mut ws.regressor);
                let p = extremal_params(model, &ws, &qd, joint, s);
                let tau = sample_torque(model, &mut ws, &p, &q, &qd, &qdd);
                add(&mut inner, &tau, &mut misses);
            }
        }
        for i in 0..model.dof {
            let w = inner[i].map_or(0.0, |h| h.hi - h.lo);
            if w > 1e-9 {
                for (m, e) in encl.iter().enumerate() {
                    ratios[m][i].push((e[i].hi - e[i].lo) / w);
                }
                ratios[3][i].push(random[i].map_or(0.0, |h| h.hi - h.lo) / w);
            }
        }
    }
    // Per joint of the model.
    let [a, b, c, d] = ratios.map(|r| r.into_iter().take(model.dof).map(stats).collect::<Vec<_>>());
    TightnessReport {
        states,
        samples,
        interval_rnea: a,
        bary_box: b,
        robust: c,
        random_hull: d,
        misses,
    }
}
