//! Drawing parameter sets from the uncertainty box (for soundness tests,
//! tightness reports and the robustness experiment).

use rand::{Rng, RngExt};
use ssm_core::model::{Friction, LinkInertia, MAX_BODIES, ParamSample, RobotModel};
use ssm_core::scalar::{Interval, V3};

fn pick<R: Rng + ?Sized>(rng: &mut R, x: &Interval, vertex_prob: f64) -> f64 {
    if rng.random_bool(vertex_prob) {
        if rng.random_bool(0.5) { x.lo } else { x.hi }
    } else if x.lo < x.hi {
        rng.random_range(x.lo..=x.hi)
    } else {
        x.lo
    }
}

/// Draws every parameter independently in its interval: with probability
/// `vertex_prob` at one of its ends (box vertices), else uniformly.
/// The payload mass is drawn in `[0, payload_max]`.
pub fn sample_params<R: Rng + ?Sized>(
    model: &RobotModel,
    rng: &mut R,
    vertex_prob: f64,
    payload_max: f64,
) -> ParamSample {
    let mut bodies = [LinkInertia::<f64>::zero(); MAX_BODIES];
    for (j, b) in model.uncertainty.links.iter().enumerate().take(model.dof) {
        bodies[j] = LinkInertia {
            mass: pick(rng, &b.mass, vertex_prob),
            com: V3(core::array::from_fn(|k| {
                pick(rng, &b.com.0[k], vertex_prob)
            })),
            inertia: core::array::from_fn(|k| pick(rng, &b.inertia[k], vertex_prob)),
        };
    }
    let mut pb = model.payload.body_box();
    pb.mass.hi = payload_max.max(pb.mass.lo);
    bodies[model.dof] = LinkInertia {
        mass: pick(rng, &pb.mass, vertex_prob),
        com: V3(core::array::from_fn(|k| {
            pick(rng, &pb.com.0[k], vertex_prob)
        })),
        inertia: [0.0; 6],
    };
    let friction = core::array::from_fn(|i| {
        let f = &model.uncertainty.friction[i];
        Friction {
            viscous: pick(rng, &f.viscous, vertex_prob),
            coulomb: pick(rng, &f.coulomb, vertex_prob),
        }
    });
    let stiction = core::array::from_fn(|_| {
        if rng.random_bool(vertex_prob) {
            if rng.random_bool(0.5) { 1.0 } else { -1.0 }
        } else {
            rng.random_range(-1.0..=1.0)
        }
    });
    ParamSample {
        bodies,
        friction,
        stiction,
    }
}
