//! Scalar types the kinematics and dynamics are written over: `f64`
//! (nominal), [`Interval`] (robust, outward rounded), [`MidRad`] (a
//! joint state over a time interval, rounding-sound) and [`Dual`]
//! (forward-mode derivatives, used to cross-check velocities and the
//! Lagrangian form of the dynamics).

mod dual;
mod interval;
mod midrad;
mod taylor;
mod traits;
mod vec3;

pub use dual::Dual;
pub use interval::Interval;
pub use midrad::MidRad;
pub use taylor::Taylor2;
pub use traits::{Real, Scalar};
pub use vec3::{M3, Sym3, V3, sym_mul};
