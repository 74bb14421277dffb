//! The rules of the reference scenario a drawn leg can break, and their
//! counts: what a task that cannot be drawn says.

use ssm_core::RobotModel;
use ssm_shm_types::MAX_DOF;

/// "Up" in the base frame: against gravity (`+z` without gravity).
pub fn up(model: &RobotModel) -> [f64; 3] {
    let g = model.gravity;
    let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if n > 0.0 {
        [-g[0] / n, -g[1] / n, -g[2] / n]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// A rule of the reference scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// A capsule below the floor (the plane `floor_height` below the base
    /// along gravity; for a base on the floor, the base's `z = 0`).
    Floor,
    /// A capsule on the wrong side of the surface the base is bolted to
    /// (`z < 0` of the base).
    MountingPlane,
    /// A capsule in the base column (from the base up to the shoulder).
    BaseColumn,
    /// A capsule in the body the chain is mounted on (`[mount] body`).
    Body,
    /// More than the robust torque limit of a joint (0-based) on a 2 s leg.
    Torque {
        /// 0-based.
        joint: usize,
    },
}

impl Rule {
    /// What the rule asks, in words.
    pub fn describe(self) -> String {
        match self {
            Rule::Floor => "below the floor".into(),
            Rule::MountingPlane => "behind the mounting surface (z < 0 of the base)".into(),
            Rule::BaseColumn => "in the base column".into(),
            Rule::Body => "in the body it is mounted on ([mount] body)".into(),
            Rule::Torque { joint } => {
                format!("over the robust torque limit of joint {}", joint + 1)
            }
        }
    }
}

/// How many draws broke each rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Refusals {
    /// [`Rule::Floor`].
    pub floor: usize,
    /// [`Rule::MountingPlane`].
    pub mounting_plane: usize,
    /// [`Rule::BaseColumn`].
    pub base_column: usize,
    /// [`Rule::Body`].
    pub body: usize,
    /// [`Rule::Torque`], per joint.
    pub torque: [usize; MAX_DOF],
}

impl Refusals {
    /// Count one refusal.
    pub fn add(&mut self, r: Rule) {
        match r {
            Rule::Floor => self.floor += 1,
            Rule::MountingPlane => self.mounting_plane += 1,
            Rule::BaseColumn => self.base_column += 1,
            Rule::Body => self.body += 1,
            Rule::Torque { joint } => {
                if let Some(n) = self.torque.get_mut(joint) {
                    *n += 1;
                }
            }
        }
    }

    /// Refusals in all.
    pub fn total(&self) -> usize {
        self.floor
            + self.mounting_plane
            + self.base_column
            + self.body
            + self.torque.iter().sum::<usize>()
    }

    /// The rules broken, most often first, with their counts (zeros left
    /// out).
    pub fn ranked(&self) -> Vec<(Rule, usize)> {
        let mut v: Vec<(Rule, usize)> = [
            (Rule::Floor, self.floor),
            (Rule::MountingPlane, self.mounting_plane),
            (Rule::BaseColumn, self.base_column),
            (Rule::Body, self.body),
        ]
        .into_iter()
        .chain(
            self.torque
                .iter()
                .enumerate()
                .map(|(joint, &n)| (Rule::Torque { joint }, n)),
        )
        .filter(|(_, n)| *n > 0)
        .collect();
        v.sort_by_key(|e| core::cmp::Reverse(e.1));
        v
    }
}

impl core::fmt::Display for Refusals {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let r = self.ranked();
        if r.is_empty() {
            return write!(f, "none");
        }
        for (i, (rule, n)) in r.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{n} {}", rule.describe())?;
        }
        Ok(())
    }
}
