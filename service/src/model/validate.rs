//! Second loading stage: raw file → validated [`RobotModel`].

use super::barycentric::BaryBox;
use super::error::{ModelError, Problem};
use super::raw::{RawDh, RawFramePoint, RawModel, RawRelative};
use super::robot_model::{
    DhFrame, FramePoint, Friction, JointLimits, LinkInertia, ParamBox, PayloadBound, RobotModel,
    SslSpec, NUM_FRAMES,
};
use crate::scalar::{Interval, V3};
use ssm_shm_types::{DOF, NUM_SSL};

type Result<T> = core::result::Result<T, ModelError>;

fn finite(field: &str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ModelError::invalid(field, Problem::NotFinite))
    }
}

fn finite_all(field: &str, xs: &[f64]) -> Result<()> {
    for (k, x) in xs.iter().enumerate() {
        finite(&format!("{field}[{k}]"), *x)?;
    }
    Ok(())
}

fn positive(field: &str, x: f64) -> Result<f64> {
    finite(field, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(ModelError::invalid(field, Problem::NotPositive(x)))
    }
}

fn non_negative(field: &str, x: f64) -> Result<f64> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(ModelError::invalid(field, Problem::Negative(x)))
    }
}

fn relative(field: &str, x: f64) -> Result<f64> {
    non_negative(field, x)?;
    if x < 1.0 {
        Ok(x)
    } else {
        Err(ModelError::invalid(
            field,
            Problem::Other(format!(
                "is {x}; a relative uncertainty must be below 1 (1.0 = ±100 %)"
            )),
        ))
    }
}

fn dh(field: &str, d: &RawDh) -> Result<DhFrame> {
    finite(&format!("{field}.alpha"), d.alpha)?;
    finite(&format!("{field}.a"), d.a)?;
    finite(&format!("{field}.d"), d.d)?;
    finite(&format!("{field}.theta_offset"), d.theta_offset)?;
    Ok(DhFrame::new(d.alpha, d.a, d.d, d.theta_offset))
}

/// Positive definite and physically consistent (triangle inequality).
pub(crate) fn check_inertia(field: &str, i: &[f64; 6]) -> Result<()> {
    finite_all(field, i)?;
    let m = nalgebra::Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5]);
    let minor1 = i[0];
    let minor2 = i[0] * i[3] - i[1] * i[1];
    let minor3 = m.determinant();
    if !(minor1 > 0.0 && minor2 > 0.0 && minor3 > 0.0) {
        return Err(ModelError::invalid(field, Problem::NotPositiveDefinite));
    }
    let e = m.symmetric_eigenvalues();
    let mut p = [e[0], e[1], e[2]];
    p.sort_by(f64::total_cmp);
    // Relative tolerance for values printed with a few digits.
    if p[0] + p[1] < p[2] * (1.0 - 1e-9) {
        return Err(ModelError::invalid(
            field,
            Problem::TriangleInequality { principal: p },
        ));
    }
    Ok(())
}

fn frame_point(field: &str, p: &RawFramePoint) -> Result<FramePoint> {
    if p.frame > NUM_FRAMES {
        return Err(ModelError::invalid(
            format!("{field}.frame"),
            Problem::OutOfRange {
                found: p.frame,
                min: 0,
                max: NUM_FRAMES,
            },
        ));
    }
    finite_all(&format!("{field}.point"), &p.point)?;
    Ok(FramePoint {
        frame: p.frame,
        point: p.point,
    })
}

fn rel_box(x: f64, rel: f64) -> Interval {
    Interval::relative(x, rel)
}

impl RobotModel {
    /// Parse and validate a model from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let raw: RawModel =
            toml::from_str(text).map_err(|e| ModelError::Format(e.to_string()))?;
        Self::from_raw(&raw)
    }

    /// Read, parse and validate a model file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&text)
    }

    /// The Panda model shipped in `config/panda.toml` (METHOD.md §7),
    /// compiled in.
    pub fn panda() -> Result<Self> {
        Self::from_toml_str(include_str!("../../../config/panda.toml"))
    }

    /// Validate a parsed file.
    pub fn from_raw(raw: &RawModel) -> Result<Self> {
        if raw.joints.len() != DOF {
            return Err(ModelError::invalid(
                "joints",
                Problem::WrongCount {
                    found: raw.joints.len(),
                    expected: DOF,
                },
            ));
        }
        if raw.ssl.len() != NUM_SSL {
            return Err(ModelError::invalid(
                "ssl",
                Problem::WrongCount {
                    found: raw.ssl.len(),
                    expected: NUM_SSL,
                },
            ));
        }
        finite_all("gravity", &raw.gravity)?;

        // Relative uncertainty per link: defaults, then overrides.
        let u = &raw.uncertainty;
        let default_rel = [
            relative("uncertainty.mass", u.mass)?,
            relative("uncertainty.com", u.com)?,
            relative("uncertainty.inertia", u.inertia)?,
            relative("uncertainty.viscous", u.viscous)?,
            relative("uncertainty.coulomb", u.coulomb)?,
        ];
        let mut rel = [default_rel; DOF];
        let mut seen = [false; DOF];
        for (k, o) in u.links.iter().enumerate() {
            let field = format!("uncertainty.link[{k}]");
            if o.link < 1 || o.link > DOF {
                return Err(ModelError::invalid(
                    format!("{field}.link"),
                    Problem::OutOfRange {
                        found: o.link,
                        min: 1,
                        max: DOF,
                    },
                ));
            }
            let i = o.link - 1;
            if seen[i] {
                return Err(ModelError::invalid(format!("{field}.link"), Problem::Duplicate));
            }
            seen[i] = true;
            let RawRelative {
                mass,
                com,
                inertia,
                viscous,
                coulomb,
            } = o.relative;
            let vals = [mass, com, inertia, viscous, coulomb];
            let names = ["mass", "com", "inertia", "viscous", "coulomb"];
            for g in 0..5 {
                if let Some(v) = vals[g] {
                    rel[i][g] = relative(&format!("{field}.{}", names[g]), v)?;
                }
            }
        }

        let mut dhs = [DhFrame::new(0.0, 0.0, 0.0, 0.0); NUM_FRAMES];
        let mut limits = JointLimits {
            q_min: [0.0; DOF],
            q_max: [0.0; DOF],
            qd_max: [0.0; DOF],
            qdd_max: [0.0; DOF],
            jerk_max: [0.0; DOF],
            tau_max: [0.0; DOF],
            tau_rate_max: [0.0; DOF],
        };
        let mut links = [LinkInertia::<f64>::zero(); DOF];
        let mut friction = [Friction {
            viscous: 0.0,
            coulomb: 0.0,
        }; DOF];
        let mut box_links = [LinkInertia::<Interval>::zero(); DOF];
        let mut box_friction = [Friction {
            viscous: Interval::point(0.0),
            coulomb: Interval::point(0.0),
        }; DOF];
        let joint_names: [String; DOF] = core::array::from_fn(|i| raw.joints[i].name.clone());

        for (i, j) in raw.joints.iter().enumerate() {
            let f = format!("joints[{i}]");
            dhs[i] = dh(&format!("{f}.dh"), &j.dh)?;
            let l = &j.limits;
            let q_min = finite(&format!("{f}.limits.q_min"), l.q_min)?;
            let q_max = finite(&format!("{f}.limits.q_max"), l.q_max)?;
            if q_min >= q_max {
                return Err(ModelError::invalid(
                    format!("{f}.limits.q_min"),
                    Problem::OutOfOrder {
                        lo: q_min,
                        hi: q_max,
                    },
                ));
            }
            limits.q_min[i] = q_min;
            limits.q_max[i] = q_max;
            limits.qd_max[i] = positive(&format!("{f}.limits.qd_max"), l.qd_max)?;
            limits.qdd_max[i] = positive(&format!("{f}.limits.qdd_max"), l.qdd_max)?;
            limits.jerk_max[i] = positive(&format!("{f}.limits.jerk_max"), l.jerk_max)?;
            limits.tau_max[i] = positive(&format!("{f}.limits.tau_max"), l.tau_max)?;
            limits.tau_rate_max[i] =
                positive(&format!("{f}.limits.tau_rate_max"), l.tau_rate_max)?;

            let fr = Friction {
                viscous: non_negative(&format!("{f}.friction.viscous"), j.friction.viscous)?,
                coulomb: non_negative(&format!("{f}.friction.coulomb"), j.friction.coulomb)?,
            };
            friction[i] = fr;

            let mass = positive(&format!("{f}.link.mass"), j.link.mass)?;
            finite_all(&format!("{f}.link.com"), &j.link.com)?;
            check_inertia(&format!("{f}.link.inertia"), &j.link.inertia)?;
            links[i] = LinkInertia {
                mass,
                com: V3(j.link.com),
                inertia: j.link.inertia,
            };

            let [r_m, r_c, r_i, r_v, r_c2] = rel[i];
            box_links[i] = LinkInertia {
                mass: rel_box(mass, r_m),
                com: V3(core::array::from_fn(|k| rel_box(j.link.com[k], r_c))),
                inertia: core::array::from_fn(|k| rel_box(j.link.inertia[k], r_i)),
            };
            box_friction[i] = Friction {
                viscous: rel_box(fr.viscous, r_v),
                coulomb: rel_box(fr.coulomb, r_c2),
            };
        }
        dhs[DOF] = dh("flange.dh", &raw.flange.dh)?;

        let p = &raw.payload;
        let mass_max = non_negative("payload.mass_max", p.mass_max)?;
        finite_all("payload.com_min", &p.com_min)?;
        finite_all("payload.com_max", &p.com_max)?;
        for k in 0..3 {
            if p.com_min[k] > p.com_max[k] {
                return Err(ModelError::invalid(
                    format!("payload.com_min[{k}]"),
                    Problem::OutOfOrder {
                        lo: p.com_min[k],
                        hi: p.com_max[k],
                    },
                ));
            }
        }

        let mut ssl: [SslSpec; NUM_SSL] = core::array::from_fn(|_| SslSpec {
            name: String::new(),
            radius: 0.0,
            a: FramePoint {
                frame: 0,
                point: [0.0; 3],
            },
            b: FramePoint {
                frame: 0,
                point: [0.0; 3],
            },
        });
        for (k, s) in raw.ssl.iter().enumerate() {
            let f = format!("ssl[{k}]");
            let a = frame_point(&format!("{f}.a"), &s.a)?;
            let b = frame_point(&format!("{f}.b"), &s.b)?;
            if a == b {
                return Err(ModelError::invalid(
                    format!("{f}.b"),
                    Problem::Other("equals ssl.a: a capsule needs two distinct ends".into()),
                ));
            }
            ssl[k] = SslSpec {
                name: s.name.clone(),
                radius: positive(&format!("{f}.radius"), s.radius)?,
                a,
                b,
            };
        }

        let mut model = RobotModel {
            name: raw.name.clone(),
            joint_names,
            gravity: raw.gravity,
            dh: dhs,
            limits,
            links,
            friction,
            uncertainty: ParamBox {
                links: box_links,
                friction: box_friction,
            },
            payload: PayloadBound {
                mass_max,
                com_min: p.com_min,
                com_max: p.com_max,
            },
            ssl,
            bary: BaryBox::new(&[LinkInertia::zero(); crate::model::NUM_BODIES]),
        };
        model.bary = BaryBox::new(&model.box_bodies());
        Ok(model)
    }
}
