//! The plain types of a robot model: capacities, joint placements, body
//! inertias, friction, limits, the parameter box and the capsules. They
//! import nothing of the model, so every other room of it may use them.

use crate::scalar::{Interval, M3, Scalar, Sym3, V3};
use ssm_shm_types::MAX_DOF;

/// Largest magnitude of any number in a model file (SI units: kg, m,
/// kg m², N m, rad/s, …). Far beyond any arm, far below overflow: the
/// uncertainty box and every product the enclosures form stay finite.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// Capacity of the frames after the base: the joint frames and the
/// flange (a model uses `dof + 1`).
pub const MAX_FRAMES: usize = MAX_DOF + 1;
/// Capacity of the rigid bodies in the dynamics: the links and the payload
/// body fixed at the flange (a model uses `dof + 1`, the payload at index
/// `dof`).
pub const MAX_BODIES: usize = MAX_DOF + 1;

/// Where a frame sits in its parent at `q = 0`: the fixed rotation and
/// translation. Joint frame `i` then turns by `qᵢ` about its own z axis:
/// `T_i(q) = (rot, pos) · RotZ(qᵢ)`. A modified-DH row is the special case
/// `rot = RotX(α) RotZ(θ₀)`, `pos = (a, −sin α · d, cos α · d)`; a URDF
/// joint is brought to this form by turning its child frame so that the
/// joint axis is z (`model::urdf`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointPlacement {
    /// Rotation of the frame in its parent (columns: its axes).
    pub rot: M3<f64>,
    /// Origin of the frame in its parent, m.
    pub pos: [f64; 3],
}

impl JointPlacement {
    /// The identity placement.
    pub fn identity() -> Self {
        Self {
            rot: M3::identity(),
            pos: [0.0; 3],
        }
    }

    /// From the four modified-DH numbers (Craig):
    /// `RotX(α) · TransX(a) · RotZ(θ₀) · TransZ(d)`.
    pub fn from_dh(alpha: f64, a: f64, d: f64, theta_offset: f64) -> Self {
        let (sa, ca) = alpha.sin_cos();
        let (st, ct) = theta_offset.sin_cos();
        // RotX(α) · RotZ(θ₀).
        let rot = M3([
            [ct, -st, 0.0],
            [st * ca, ct * ca, -sa],
            [st * sa, ct * sa, ca],
        ]);
        Self {
            rot,
            pos: [a, -sa * d, ca * d],
        }
    }
}

/// Inertial parameters of one body in its own frame, over any scalar:
/// `f64` for a parameter set, [`Interval`] for the uncertainty box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia<S> {
    /// Mass, kg.
    pub mass: S,
    /// Centre of mass, m.
    pub com: V3<S>,
    /// Inertia about the centre of mass `[xx, xy, xz, yy, yz, zz]`, kg m².
    pub inertia: Sym3<S>,
}

impl<S: Scalar> LinkInertia<S> {
    /// A massless body.
    pub fn zero() -> Self {
        Self {
            mass: S::zero(),
            com: V3::zero(),
            inertia: [S::zero(); 6],
        }
    }
}

/// Joint friction `viscous · q̇ + coulomb · sign(q̇)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction<S> {
    /// Viscous coefficient, N m s.
    pub viscous: S,
    /// Coulomb coefficient, N m.
    pub coulomb: S,
}

/// Per-joint limits (docs/method.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad.
    pub q_min: [f64; MAX_DOF],
    /// Upper position limit, rad.
    pub q_max: [f64; MAX_DOF],
    /// Speed limit, rad/s.
    pub qd_max: [f64; MAX_DOF],
    /// Acceleration limit, rad/s².
    pub qdd_max: [f64; MAX_DOF],
    /// Jerk limit, rad/s³.
    pub jerk_max: [f64; MAX_DOF],
    /// Torque limit, N m.
    pub tau_max: [f64; MAX_DOF],
    /// Torque-rate limit, N m/s.
    pub tau_rate_max: [f64; MAX_DOF],
}

/// The box of uncertain parameters (links and friction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamBox {
    /// Per link: mass, centre of mass and inertia intervals.
    pub links: [LinkInertia<Interval>; MAX_DOF],
    /// Per joint: friction intervals.
    pub friction: [Friction<Interval>; MAX_DOF],
}

/// How the chain's base is mounted, and where the floor is: what the
/// reference scenario keeps the arm clear of and where its human walks.
/// The check does not use it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// What the base is fixed to.
    pub kind: MountKind,
    /// Height of the base origin above the floor along `−gravity`, m
    /// (0: the base stands on the floor).
    pub floor_height: f64,
}

impl Default for Mount {
    /// On a surface, on the floor.
    fn default() -> Self {
        Self {
            kind: MountKind::Surface,
            floor_height: 0.0,
        }
    }
}

/// What the chain's base is fixed to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MountKind {
    /// Bolted to a surface (a floor, a wall, a ceiling: gravity says
    /// which) that the base's z axis points away from: the arm stays on
    /// the `z ≥ 0` side of the base and out of its base column.
    Surface,
    /// The chain starts at a link of a body (a torso, a mast): no
    /// mounting plane; the arm stays out of the body, a capsule given in
    /// the base frame.
    Body {
        /// One end of the body's axis, base frame, m.
        a: [f64; 3],
        /// The other end, m.
        b: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
}

/// Payload bounds: a point mass in `[0, mass_max]` with its centre in the
/// box `[com_min, com_max]` of the flange frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadBound {
    /// Lower mass bound, kg (0 from a model file; an oracle model of a
    /// known payload sets it to the payload's mass).
    pub mass_min: f64,
    /// Upper mass bound, kg (0 = no payload).
    pub mass_max: f64,
    /// Lower corner, flange frame, m.
    pub com_min: [f64; 3],
    /// Upper corner, flange frame, m.
    pub com_max: [f64; 3],
}

impl PayloadBound {
    /// The payload as a body box in the flange frame.
    pub fn body_box(&self) -> LinkInertia<Interval> {
        let c = |k: usize| Interval {
            lo: self.com_min[k],
            hi: self.com_max[k],
        };
        LinkInertia {
            mass: Interval {
                lo: self.mass_min,
                hi: self.mass_max,
            },
            com: V3([c(0), c(1), c(2)]),
            inertia: [Interval::point(0.0); 6],
        }
    }
}

/// A point fixed in a frame (0 base, `1..=dof` joints, `dof + 1` flange).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePoint {
    /// Frame number.
    pub frame: usize,
    /// Coordinates in that frame, m.
    pub point: [f64; 3],
}

/// A robot capsule: the segment between two frame points, radius `r_v`.
#[derive(Debug, Clone, PartialEq)]
pub struct SslSpec {
    /// Name.
    pub name: String,
    /// Radius r_v, m.
    pub radius: f64,
    /// First end.
    pub a: FramePoint,
    /// Second end.
    pub b: FramePoint,
}
