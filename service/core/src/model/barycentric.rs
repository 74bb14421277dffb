//! Barycentric (linear) dynamic parameters of a body and the sound map of
//! the uncertainty box onto them.
//!
//! Per body, in its own frame: `π = [m, m·cx, m·cy, m·cz, Ixx, Ixy, Ixz,
//! Iyy, Iyz, Izz]` with the inertia about the frame origin,
//! `I_o = I_c + m (|c|² 1 − c cᵀ)` (parallel axes). The dynamics is linear
//! in `π`. Each component of `π` is a single-use expression in
//! `(m, c, I_c)` (squares taken by [`Interval::sqr`]), so its interval
//! evaluation is the exact range of that component over the box; the box
//! of `π` is the tightest box containing the image of the parameter box.

use super::types::{LinkInertia, MAX_BODIES};
use crate::scalar::Interval;

/// Number of barycentric parameters per body.
pub const NUM_BARY: usize = 10;

/// Barycentric parameters of one body.
pub fn to_barycentric(b: &LinkInertia<f64>) -> [f64; NUM_BARY] {
    let m = b.mass;
    let [cx, cy, cz] = b.com.0;
    let i = &b.inertia;
    [
        m,
        m * cx,
        m * cy,
        m * cz,
        i[0] + m * (cy * cy + cz * cz),
        i[1] - m * cx * cy,
        i[2] - m * cx * cz,
        i[3] + m * (cx * cx + cz * cz),
        i[4] - m * cy * cz,
        i[5] + m * (cx * cx + cy * cy),
    ]
}

/// The box of barycentric parameters containing every parameter set of the
/// box `b` (outward rounded).
pub fn to_barycentric_box(b: &LinkInertia<Interval>) -> [Interval; NUM_BARY] {
    let m = b.mass;
    let [cx, cy, cz] = b.com.0;
    let i = &b.inertia;
    [
        m,
        m * cx,
        m * cy,
        m * cz,
        i[0] + m * (cy.sqr() + cz.sqr()),
        i[1] - m * cx * cy,
        i[2] - m * cx * cz,
        i[3] + m * (cx.sqr() + cz.sqr()),
        i[4] - m * cy * cz,
        i[5] + m * (cx.sqr() + cy.sqr()),
    ]
}

/// Midpoints, radii and magnitudes of the barycentric box of all bodies,
/// precomputed once per model for the exact-over-box torque bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaryBox {
    /// The intervals.
    pub intervals: [[Interval; NUM_BARY]; MAX_BODIES],
    /// Midpoints.
    pub mid: [[f64; NUM_BARY]; MAX_BODIES],
    /// Radii (rounded so that `[mid ± rad]` covers the interval).
    pub rad: [[f64; NUM_BARY]; MAX_BODIES],
    /// Largest magnitude in each interval.
    pub mag: [[f64; NUM_BARY]; MAX_BODIES],
}

impl BaryBox {
    /// From the body boxes (links, then the payload body).
    pub fn new(bodies: &[LinkInertia<Interval>; MAX_BODIES]) -> Self {
        let intervals = core::array::from_fn(|j| to_barycentric_box(&bodies[j]));
        let mut mid = [[0.0; NUM_BARY]; MAX_BODIES];
        let mut rad = [[0.0; NUM_BARY]; MAX_BODIES];
        let mut mag = [[0.0; NUM_BARY]; MAX_BODIES];
        for j in 0..MAX_BODIES {
            for k in 0..NUM_BARY {
                let (m, r) = intervals[j][k].mid_rad();
                mid[j][k] = m;
                rad[j][k] = r;
                mag[j][k] = intervals[j][k].mag();
            }
        }
        Self {
            intervals,
            mid,
            rad,
            mag,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotModel;
    use crate::scalar::V3;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn sampled_parameters_map_inside_the_barycentric_box() {
        let model = RobotModel::panda().unwrap();
        let bodies = model.box_bodies();
        let sut = BaryBox::new(&bodies);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut pick = |x: &Interval| -> f64 {
            match rng.random_range(0..4) {
                0 => x.lo,
                1 => x.hi,
                _ => rng.random_range(x.lo..=x.hi),
            }
        };
        for _ in 0..2000 {
            for j in 0..MAX_BODIES {
                let b = &bodies[j];
                let s = LinkInertia {
                    mass: pick(&b.mass),
                    com: V3(core::array::from_fn(|k| pick(&b.com.0[k]))),
                    inertia: core::array::from_fn(|k| pick(&b.inertia[k])),
                };
                let pi = to_barycentric(&s);
                for k in 0..NUM_BARY {
                    assert!(sut.intervals[j][k].contains(pi[k]), "body {j} param {k}");
                }
            }
        }
    }
}
