//! Midpoints and radii of the parameter box per body, precomputed once per
//! model for the robust torque enclosure.

use super::types::{LinkInertia, MAX_BODIES};
use crate::scalar::Interval;

/// Per body (links, then the payload body): mass ends, centre-of-mass and
/// inertia midpoints and radii (radii rounded up so that `mid ± rad`
/// covers each interval).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxTables {
    /// Lower mass bound (≥ 0).
    pub m_lo: [f64; MAX_BODIES],
    /// Upper mass bound.
    pub m_hi: [f64; MAX_BODIES],
    /// Centre-of-mass midpoint.
    pub c_mid: [[f64; 3]; MAX_BODIES],
    /// Centre-of-mass radius.
    pub c_rad: [[f64; 3]; MAX_BODIES],
    /// Inertia (about the centre of mass) midpoint.
    pub i_mid: [[f64; 6]; MAX_BODIES],
    /// Inertia radius.
    pub i_rad: [[f64; 6]; MAX_BODIES],
}

impl BoxTables {
    /// From the body boxes.
    pub fn new(bodies: &[LinkInertia<Interval>; MAX_BODIES]) -> Self {
        let mut t = BoxTables {
            m_lo: [0.0; MAX_BODIES],
            m_hi: [0.0; MAX_BODIES],
            c_mid: [[0.0; 3]; MAX_BODIES],
            c_rad: [[0.0; 3]; MAX_BODIES],
            i_mid: [[0.0; 6]; MAX_BODIES],
            i_rad: [[0.0; 6]; MAX_BODIES],
        };
        for (j, b) in bodies.iter().enumerate() {
            t.m_lo[j] = b.mass.lo;
            t.m_hi[j] = b.mass.hi;
            for k in 0..3 {
                (t.c_mid[j][k], t.c_rad[j][k]) = b.com.0[k].mid_rad();
            }
            for k in 0..6 {
                (t.i_mid[j][k], t.i_rad[j][k]) = b.inertia[k].mid_rad();
            }
        }
        t
    }
}
