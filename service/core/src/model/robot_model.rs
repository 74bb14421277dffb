//! The validated, immutable robot model.

use super::barycentric::BaryBox;
use super::box_tables::BoxTables;
use super::checks::non_negative;
use super::error::ModelError;
use super::param_sample::ParamSample;
use super::types::{
    Friction, JointLimits, JointPlacement, LinkInertia, MAX_BODIES, MAX_FRAMES, Mount, ParamBox,
    PayloadBound, SslSpec,
};
use crate::scalar::{Interval, V3};
use ssm_shm_types::MAX_DOF;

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
    /// How the base is mounted: what scenarios keep the arm clear of and
    /// where their human walks (the check does not use it).
    pub mount: Mount,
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
    pub fn with_payload_max(&self, mass_max: f64) -> Result<Self, ModelError> {
        let mass_max = non_negative("payload.mass_max", mass_max)?;
        let mut m = self.clone();
        m.payload.mass_max = mass_max;
        m.payload.mass_min = m.payload.mass_min.min(mass_max);
        m.rebuild();
        Ok(m)
    }

    /// The same robot with every parameter known exactly: the box shrunk
    /// to the parameter set `p` (links, payload and friction). The check
    /// run with it is the oracle that knows the true dynamics.
    pub fn with_known_parameters(&self, p: &ParamSample) -> Self {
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
    pub fn nominal_parameters(&self) -> ParamSample {
        ParamSample {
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
