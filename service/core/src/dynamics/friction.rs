//! Joint friction `β_v q̇ + β_c sign(q̇)`.
//!
//! Nominal: `sign(0) = 0`. Over a box: at `q̇ = 0` the Coulomb term is the
//! whole static band `[−β_c, β_c]` (the joint may stick either way).

use crate::model::Friction;
use crate::scalar::Interval;

#[inline]
fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Friction torque of one joint for one parameter set.
#[inline]
pub fn friction_torque(f: &Friction<f64>, qd: f64) -> f64 {
    f.viscous * qd + f.coulomb * sign0(qd)
}

/// Enclosure of the friction torque of one joint over its parameter box.
#[inline]
pub fn friction_torque_box(f: &Friction<Interval>, qd: f64) -> Interval {
    let coulomb = if qd == 0.0 {
        let c = f.coulomb.mag();
        Interval { lo: -c, hi: c }
    } else {
        f.coulomb * sign0(qd)
    };
    f.viscous * qd + coulomb
}
