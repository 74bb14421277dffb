//! The validated, immutable robot model.

use super::barycentric::BaryBox;
use super::box_tables::BoxTables;
use crate::scalar::{Interval, M3, Scalar, Sym3, V3};
use ssm_shm_types::MAX_DOF;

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

/// A validated robot model. Built only by [`RobotModel::from_raw`] (or
/// [`RobotModel::from_toml_str`] / `ssm_lab::files::load_model`); immutable after.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// Free-text name.
    pub name: String,
    /// Actuated joints, `1..=MAX_DOF`: every joint-space array holds this
    /// many entries, zero beyond.
    pub dof: usize,
    /// Joint names (`dof` of them).
    pub joint_names: Vec<String>,
    /// Gravity in the base frame, m/s².
    pub gravity: [f64; 3],
    /// Placements of the joint frames `1..=dof` (indices `0..dof`), then of
    /// the flange (index `dof`).
    pub joints: [JointPlacement; MAX_FRAMES],
    /// Limits.
    pub limits: JointLimits,
    /// Nominal link parameters.
    pub links: [LinkInertia<f64>; MAX_DOF],
    /// Nominal friction.
    pub friction: [Friction<f64>; MAX_DOF],
    /// The uncertainty box around the nominal parameters.
    pub uncertainty: ParamBox,
    /// Payload bounds.
    pub payload: PayloadBound,
    /// Robot capsules (at most `MAX_SSL`).
    pub ssl: Vec<SslSpec>,
    /// Home pose, rad (zero beyond `dof`): where demos and scenarios start.
    pub home: [f64; MAX_DOF],
    /// The uncertainty box (links and payload) mapped onto barycentric
    /// parameters; derived from `uncertainty` and `payload` by
    /// [`Self::rebuild`] only ([`Self::bary`] outside the crate).
    pub(crate) bary: BaryBox,
    /// The same box as midpoints and radii per body; derived likewise
    /// ([`Self::tables`] outside the crate).
    pub(crate) tables: BoxTables,
}

impl RobotModel {
    /// The uncertainty box on barycentric parameters (derived).
    pub fn bary(&self) -> &BaryBox {
        &self.bary
    }

    /// The uncertainty box as midpoints and radii per body (derived).
    pub fn tables(&self) -> &BoxTables {
        &self.tables
    }

    /// Derive [`Self::bary`] and [`Self::tables`] from the uncertainty box
    /// and the payload bound: the one path of every derived value (model
    /// file, payload override, known parameters).
    pub(crate) fn rebuild(&mut self) {
        let bodies = self.box_bodies();
        self.bary = BaryBox::new(&bodies);
        self.tables = BoxTables::new(&bodies);
    }

    /// The same model with another payload mass bound (kg), validated as
    /// `payload.mass_max` in the model file is (finite, ≥ 0, not absurdly
    /// large).
    pub fn with_payload_max(&self, mass_max: f64) -> Result<Self, super::ModelError> {
        let mass_max = super::validate::non_negative("payload.mass_max", mass_max)?;
        let mut m = self.clone();
        m.payload.mass_max = mass_max;
        m.payload.mass_min = m.payload.mass_min.min(mass_max);
        m.rebuild();
        Ok(m)
    }

    /// The same robot with every parameter known exactly: the box shrunk
    /// to the parameter set `p` (links, payload and friction). The check
    /// run with it is the oracle that knows the true dynamics.
    pub fn with_known_parameters(&self, p: &super::ParamSample) -> Self {
        let mut m = self.clone();
        for j in 0..self.dof {
            let b = &p.bodies[j];
            m.uncertainty.links[j] = LinkInertia {
                mass: Interval::point(b.mass),
                com: V3(b.com.0.map(Interval::point)),
                inertia: b.inertia.map(Interval::point),
            };
            m.uncertainty.friction[j] = Friction {
                viscous: Interval::point(p.friction[j].viscous),
                coulomb: Interval::point(p.friction[j].coulomb),
            };
        }
        let pl = &p.bodies[self.dof];
        m.payload = PayloadBound {
            mass_min: pl.mass,
            mass_max: pl.mass,
            com_min: pl.com.0,
            com_max: pl.com.0,
        };
        m.rebuild();
        m
    }

    /// The nominal parameters as a known parameter set, without payload
    /// (the paper's "nominal dynamics" case).
    pub fn nominal_parameters(&self) -> super::ParamSample {
        super::ParamSample {
            bodies: self.nominal_bodies(),
            friction: self.friction,
            stiction: [0.0; MAX_DOF],
        }
    }

    /// Nominal bodies: the links, and a massless flange body (index
    /// `dof`); zero beyond.
    pub fn nominal_bodies(&self) -> [LinkInertia<f64>; MAX_BODIES] {
        let mut b = [LinkInertia::zero(); MAX_BODIES];
        b[..self.dof].copy_from_slice(&self.links[..self.dof]);
        b
    }

    /// Bodies of the uncertainty box: link intervals, then the payload box
    /// (index `dof`); zero beyond.
    pub fn box_bodies(&self) -> [LinkInertia<Interval>; MAX_BODIES] {
        let mut b = [LinkInertia::zero(); MAX_BODIES];
        b[..self.dof].copy_from_slice(&self.uncertainty.links[..self.dof]);
        b[self.dof] = self.payload.body_box();
        b
    }
}
