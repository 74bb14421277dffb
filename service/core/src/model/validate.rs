//! Second loading stage: raw file → validated [`RobotModel`].

use super::barycentric::BaryBox;
use super::box_tables::BoxTables;
use super::checks::{Result, finite, finite_all, non_negative, positive, relative};
use super::error::{ModelError, Problem};
use super::raw::{InertiaReference, RawDh, RawFramePoint, RawModel, RawOrigin, RawRelative};
use super::robot_model::RobotModel;
use super::types::{
    FramePoint, Friction, JointLimits, JointPlacement, LinkInertia, MAX_BODIES, MAX_FRAMES, Mount,
    MountKind, ParamBox, PayloadBound, SslSpec,
};
use crate::scalar::{Interval, M3, V3};
use ssm_shm_types::{MAX_DOF, MAX_SSL};

fn dh(field: &str, d: &RawDh) -> Result<JointPlacement> {
    finite(&format!("{field}.alpha"), d.alpha)?;
    finite(&format!("{field}.a"), d.a)?;
    finite(&format!("{field}.d"), d.d)?;
    finite(&format!("{field}.theta_offset"), d.theta_offset)?;
    Ok(JointPlacement::from_dh(d.alpha, d.a, d.d, d.theta_offset))
}

/// URDF roll–pitch–yaw: `Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy_matrix(rpy: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// Largest deviation of `RᵀR` from the identity a placement may have.
const ORTHONORMAL_TOL: f64 = 1e-9;

fn origin(field: &str, o: &RawOrigin) -> Result<JointPlacement> {
    finite_all(&format!("{field}.xyz"), &o.xyz)?;
    let rot = match (o.rpy, o.rot) {
        (Some(rpy), None) => {
            finite_all(&format!("{field}.rpy"), &rpy)?;
            rpy_matrix(rpy)
        }
        (None, Some(r)) => {
            for (k, row) in r.iter().enumerate() {
                finite_all(&format!("{field}.rot[{k}]"), row)?;
            }
            let m = M3(r);
            let rtr = m.transpose().mul_m(&m);
            let det = nalgebra::Matrix3::from_fn(|i, j| r[i][j]).determinant();
            let off = (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| (rtr.0[i][j] - if i == j { 1.0 } else { 0.0 }).abs())
                .fold(0.0, f64::max);
            if off > ORTHONORMAL_TOL || det < 0.0 {
                return Err(ModelError::invalid(
                    format!("{field}.rot"),
                    Problem::Other("is not a rotation (orthonormal, determinant +1)".into()),
                ));
            }
            r
        }
        (None, None) => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        (Some(_), Some(_)) => {
            return Err(ModelError::invalid(
                format!("{field}.rot"),
                Problem::Other("and rpy are both given; give one".into()),
            ));
        }
    };
    Ok(JointPlacement {
        rot: M3(rot),
        pos: o.xyz,
    })
}

fn placement(field: &str, d: &Option<RawDh>, o: &Option<RawOrigin>) -> Result<JointPlacement> {
    match (d, o) {
        (Some(d), None) => dh(&format!("{field}.dh"), d),
        (None, Some(o)) => origin(&format!("{field}.origin"), o),
        _ => Err(ModelError::invalid(
            format!("{field}.dh"),
            Problem::Other("or origin: give exactly one of the two".into()),
        )),
    }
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

fn frame_point(field: &str, p: &RawFramePoint, dof: usize) -> Result<FramePoint> {
    if p.frame > dof + 1 {
        return Err(ModelError::invalid(
            format!("{field}.frame"),
            Problem::OutOfRange {
                found: p.frame,
                min: 0,
                max: dof + 1,
            },
        ));
    }
    finite_all(&format!("{field}.point"), &p.point)?;
    Ok(FramePoint {
        frame: p.frame,
        point: p.point,
    })
}

/// `I_c = I_o − m (|c|² 1 − c cᵀ)`.
fn origin_to_com(m: f64, c: &[f64; 3], i: &[f64; 6]) -> [f64; 6] {
    let [x, y, z] = *c;
    [
        i[0] - m * (y * y + z * z),
        i[1] + m * x * y,
        i[2] + m * x * z,
        i[3] - m * (x * x + z * z),
        i[4] + m * y * z,
        i[5] - m * (x * x + y * y),
    ]
}

/// `x ± max(rel · |x|, floor)`.
fn rel_box(x: f64, rel: f64, floor: f64) -> Interval {
    let r = (rel * x.abs()).max(floor);
    Interval {
        lo: x - r,
        hi: x + r,
    }
}

/// [`rel_box`] clamped at 0 from below: the quantity is never negative
/// (mass, friction coefficients).
fn rel_box_non_negative(x: f64, rel: f64, floor: f64) -> Interval {
    let b = rel_box(x, rel, floor);
    Interval {
        lo: b.lo.max(0.0),
        hi: b.hi,
    }
}

impl RobotModel {
    /// Parse and validate a model from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let raw: RawModel = toml::from_str(text).map_err(|e| ModelError::Format(e.to_string()))?;
        Self::from_raw(&raw)
    }

    /// The Panda model shipped in `config/panda.toml` (docs/method.md §7),
    /// compiled in.
    pub fn panda() -> Result<Self> {
        Self::from_toml_str(include_str!("../../../../config/panda.toml"))
    }

    /// Validate a parsed file.
    pub fn from_raw(raw: &RawModel) -> Result<Self> {
        let n = raw.joints.len();
        if !(1..=MAX_DOF).contains(&n) {
            return Err(ModelError::invalid(
                "joints",
                Problem::CountOutOfRange {
                    found: n,
                    min: 1,
                    max: MAX_DOF,
                },
            ));
        }
        if !(1..=MAX_SSL).contains(&raw.ssl.len()) {
            return Err(ModelError::invalid(
                "ssl",
                Problem::CountOutOfRange {
                    found: raw.ssl.len(),
                    min: 1,
                    max: MAX_SSL,
                },
            ));
        }
        finite_all("gravity", &raw.gravity)?;
        let mount = mount(raw.mount.as_ref())?;

        // Relative uncertainty per link: defaults, then overrides.
        let u = &raw.uncertainty;
        let default_rel = [
            relative("uncertainty.mass", u.mass)?,
            relative("uncertainty.com", u.com)?,
            relative("uncertainty.inertia", u.inertia)?,
            relative("uncertainty.viscous", u.viscous)?,
            relative("uncertainty.coulomb", u.coulomb)?,
        ];
        let fl = &u.floor;
        let floor = [
            non_negative("uncertainty.floor.mass", fl.mass)?,
            non_negative("uncertainty.floor.com", fl.com)?,
            non_negative("uncertainty.floor.inertia", fl.inertia)?,
            non_negative("uncertainty.floor.viscous", fl.viscous)?,
            non_negative("uncertainty.floor.coulomb", fl.coulomb)?,
        ];
        let mut rel = [default_rel; MAX_DOF];
        let mut seen = [false; MAX_DOF];
        for (k, o) in u.links.iter().enumerate() {
            let field = format!("uncertainty.link[{k}]");
            if o.link < 1 || o.link > n {
                return Err(ModelError::invalid(
                    format!("{field}.link"),
                    Problem::OutOfRange {
                        found: o.link,
                        min: 1,
                        max: n,
                    },
                ));
            }
            let i = o.link - 1;
            if seen[i] {
                return Err(ModelError::invalid(
                    format!("{field}.link"),
                    Problem::Duplicate,
                ));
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

        let mut placements = [JointPlacement::identity(); MAX_FRAMES];
        let mut limits = JointLimits {
            q_min: [0.0; MAX_DOF],
            q_max: [0.0; MAX_DOF],
            qd_max: [0.0; MAX_DOF],
            qdd_max: [0.0; MAX_DOF],
            jerk_max: [0.0; MAX_DOF],
            tau_max: [0.0; MAX_DOF],
            tau_rate_max: [0.0; MAX_DOF],
        };
        let mut links = [LinkInertia::<f64>::zero(); MAX_DOF];
        let mut friction = [Friction {
            viscous: 0.0,
            coulomb: 0.0,
        }; MAX_DOF];
        let mut box_links = [LinkInertia::<Interval>::zero(); MAX_DOF];
        let mut box_friction = [Friction {
            viscous: Interval::point(0.0),
            coulomb: Interval::point(0.0),
        }; MAX_DOF];
        let joint_names: Vec<String> = raw.joints.iter().map(|j| j.name.clone()).collect();

        for (i, j) in raw.joints.iter().enumerate() {
            let f = format!("joints[{i}]");
            placements[i] = placement(&f, &j.dh, &j.origin)?;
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
            limits.tau_rate_max[i] = positive(&format!("{f}.limits.tau_rate_max"), l.tau_rate_max)?;

            let fr = Friction {
                viscous: non_negative(&format!("{f}.friction.viscous"), j.friction.viscous)?,
                coulomb: non_negative(&format!("{f}.friction.coulomb"), j.friction.coulomb)?,
            };
            friction[i] = fr;

            let mass = positive(&format!("{f}.link.mass"), j.link.mass)?;
            finite_all(&format!("{f}.link.com"), &j.link.com)?;
            let inertia = match raw.inertia_reference {
                InertiaReference::Com => j.link.inertia,
                InertiaReference::Origin => origin_to_com(mass, &j.link.com, &j.link.inertia),
            };
            check_inertia(&format!("{f}.link.inertia"), &inertia)?;
            links[i] = LinkInertia {
                mass,
                com: V3(j.link.com),
                inertia,
            };

            let [r_m, r_c, r_i, r_v, r_c2] = rel[i];
            let [f_m, f_c, f_i, f_v, f_c2] = floor;
            box_links[i] = LinkInertia {
                mass: rel_box_non_negative(mass, r_m, f_m),
                com: V3(core::array::from_fn(|k| rel_box(j.link.com[k], r_c, f_c))),
                inertia: core::array::from_fn(|k| rel_box(inertia[k], r_i, f_i)),
            };
            box_friction[i] = Friction {
                viscous: rel_box_non_negative(fr.viscous, r_v, f_v),
                coulomb: rel_box_non_negative(fr.coulomb, r_c2, f_c2),
            };
        }
        placements[n] = placement("flange", &raw.flange.dh, &raw.flange.origin)?;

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

        let mut ssl = Vec::with_capacity(raw.ssl.len());
        for (k, s) in raw.ssl.iter().enumerate() {
            let f = format!("ssl[{k}]");
            let a = frame_point(&format!("{f}.a"), &s.a, n)?;
            let b = frame_point(&format!("{f}.b"), &s.b, n)?;
            if a == b {
                return Err(ModelError::invalid(
                    format!("{f}.b"),
                    Problem::Other("equals ssl.a: a capsule needs two distinct ends".into()),
                ));
            }
            ssl.push(SslSpec {
                name: s.name.clone(),
                radius: positive(&format!("{f}.radius"), s.radius)?,
                a,
                b,
            });
        }

        let mut home = [0.0; MAX_DOF];
        if raw.home.len() != n {
            return Err(ModelError::invalid(
                "home",
                Problem::WrongCount {
                    found: raw.home.len(),
                    expected: n,
                },
            ));
        }
        for (i, v) in raw.home.iter().enumerate() {
            let f = format!("home[{i}]");
            let v = finite(&f, *v)?;
            if v < limits.q_min[i] || v > limits.q_max[i] {
                return Err(ModelError::invalid(
                    f,
                    Problem::Other(format!(
                        "is {v}, outside the joint's position limits \
                         joints[{i}].limits.q_min = {} and joints[{i}].limits.q_max = {}",
                        limits.q_min[i], limits.q_max[i]
                    )),
                ));
            }
            home[i] = v;
        }

        let mut model = RobotModel {
            name: raw.name.clone(),
            dof: n,
            joint_names,
            gravity: raw.gravity,
            joints: placements,
            limits,
            links,
            friction,
            uncertainty: ParamBox {
                links: box_links,
                friction: box_friction,
            },
            payload: PayloadBound {
                mass_min: 0.0,
                mass_max,
                com_min: p.com_min,
                com_max: p.com_max,
            },
            ssl,
            home,
            mount,
            bary: BaryBox::new(&[LinkInertia::zero(); MAX_BODIES]),
            tables: BoxTables::new(&[LinkInertia::zero(); MAX_BODIES]),
        };
        model.rebuild();
        Ok(model)
    }
}

/// The `[mount]` section, validated (none: on a surface, on the floor).
fn mount(raw: Option<&super::raw::RawMount>) -> Result<Mount> {
    use super::raw::RawMountKind;
    let Some(m) = raw else {
        return Ok(Mount::default());
    };
    let floor_height = non_negative("mount.floor_height", m.floor_height)?;
    let kind = match (m.kind, &m.body) {
        (RawMountKind::Surface, None) => MountKind::Surface,
        (RawMountKind::Surface, Some(_)) => {
            return Err(ModelError::invalid(
                "mount.body",
                Problem::Other(
                    "is given for kind = \"surface\": give kind = \"body\", or drop it".into(),
                ),
            ));
        }
        (RawMountKind::Body, None) => {
            return Err(ModelError::invalid(
                "mount.body",
                Problem::Other("is missing: kind = \"body\" needs body = { a, b, radius } (the body's capsule, base frame)".into()),
            ));
        }
        (RawMountKind::Body, Some(b)) => {
            finite_all("mount.body.a", &b.a)?;
            finite_all("mount.body.b", &b.b)?;
            MountKind::Body {
                a: b.a,
                b: b.b,
                radius: positive("mount.body.radius", b.radius)?,
            }
        }
    };
    Ok(Mount { kind, floor_height })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PANDA: &str = include_str!("../../../../config/panda.toml");

    fn load_with(from: &str, to: &str) -> Result<RobotModel> {
        assert!(
            PANDA.contains(from),
            "test edit `{from}` not found in panda.toml"
        );
        RobotModel::from_toml_str(&PANDA.replacen(from, to, 1))
    }

    fn field_of(e: &ModelError) -> String {
        match e {
            ModelError::Invalid { field, .. } => field.clone(),
            other => panic!("expected a field error, got {other}"),
        }
    }

    #[test]
    fn s_23_shipped_panda_model_has_published_numbers() {
        let sut = RobotModel::panda().unwrap();
        assert_eq!(sut.links[4].mass, 3.587895);
        assert_eq!(
            sut.limits.tau_max[..7],
            [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
        );
        assert_eq!(sut.dof, 7);
        assert_eq!(sut.limits.tau_max[7], 0.0);
        // The flange: d = 0.107 along the last joint's z.
        assert_eq!(sut.joints[7].pos, [0.0, 0.0, 0.107]);
        assert_eq!(sut.payload.mass_max, 1.0);
        // ±5 % mass box.
        let m = sut.uncertainty.links[0].mass;
        assert!((m.lo - 4.970684 * 0.95).abs() < 1e-12 && (m.hi - 4.970684 * 1.05).abs() < 1e-12);
    }

    #[test]
    fn negative_mass_names_the_field() {
        let e = load_with("mass = 0.646926", "mass = -0.646926").unwrap_err();
        assert_eq!(field_of(&e), "joints[1].link.mass");
        assert!(e.to_string().contains("strictly positive"), "{e}");
    }

    #[test]
    fn nan_is_rejected_with_its_field() {
        let e = load_with("d = 0.316", "d = nan").unwrap_err();
        assert_eq!(field_of(&e), "joints[2].dh.d");
        assert!(e.to_string().contains("NaN"));
    }

    #[test]
    fn bounds_out_of_order_are_rejected() {
        let e = load_with(
            "q_min = -3.0718, q_max = -0.0698",
            "q_min = -0.0698, q_max = -3.0718",
        )
        .unwrap_err();
        assert_eq!(field_of(&e), "joints[3].limits.q_min");
        assert!(e.to_string().contains("out of order"));
        let e = load_with(
            "com_min = [-0.05, -0.05, 0.0]",
            "com_min = [-0.05, 0.06, 0.0]",
        )
        .unwrap_err();
        assert_eq!(field_of(&e), "payload.com_min[1]");
    }

    #[test]
    fn inertia_not_positive_definite_is_rejected() {
        let e = load_with("inertia = [0.71466,", "inertia = [-0.71466,").unwrap_err();
        assert_eq!(field_of(&e), "joints[0].link.inertia");
        assert!(e.to_string().contains("positive definite"));
    }

    #[test]
    fn inertia_violating_the_triangle_inequality_is_rejected() {
        // Positive definite, but Ixx > Iyy + Izz.
        let e = load_with(
            "inertia = [0.0024805, 0.0015241, -0.00010376, 0.010568, 9.3569e-05, 0.011795]",
            "inertia = [0.05, 0.0, 0.0, 0.010568, 0.0, 0.011795]",
        )
        .unwrap_err();
        assert_eq!(field_of(&e), "joints[5].link.inertia");
        assert!(e.to_string().contains("triangle"), "{e}");
    }

    #[test]
    fn a_joint_count_outside_one_to_max_dof_is_rejected() {
        // (The home pose has one value per joint: one more for eight.)
        let home = PANDA.lines().find(|l| l.starts_with("home = ")).unwrap();
        let home8 = format!("{}, 0.0]", home.trim_end_matches(']'));
        let with8 = PANDA.replacen(home, &home8, 1);
        let text = with8.as_str();
        let start = text.find("[[joints]]\nname = \"panda_joint7\"").unwrap();
        let end = text.find("[flange]").unwrap();
        let seventh = &text[start..end];
        let nine = format!("{}{seventh}{seventh}{}", &text[..end], &text[end..]);
        let e = RobotModel::from_toml_str(&nine).unwrap_err();
        assert_eq!(field_of(&e), "joints");
        assert!(
            e.to_string()
                .contains("has 9 entries; between 1 and 8 are supported"),
            "{e}"
        );
        // Eight is the capacity: the same file with one joint more loads.
        let eight = format!("{}{seventh}{}", &text[..end], &text[end..]);
        assert_eq!(RobotModel::from_toml_str(&eight).unwrap().dof, 8);
        // Six joints: the capsules that named the flange (frame 8) now
        // name a frame the arm does not have.
        let six = format!("{}{}", &text[..start], &text[end..]);
        let e = RobotModel::from_toml_str(&six).unwrap_err();
        assert!(field_of(&e).ends_with(".frame"), "{e}");
    }

    #[test]
    fn unknown_field_is_a_format_error_naming_it() {
        let e = load_with("[payload]\n", "[payload]\ncolour = \"red\"\n").unwrap_err();
        assert!(matches!(e, ModelError::Format(_)));
        assert!(e.to_string().contains("colour"), "{e}");
    }

    #[test]
    fn relative_uncertainty_of_one_or_more_is_rejected() {
        let e = load_with("mass = 0.05\ncom", "mass = 1.0\ncom").unwrap_err();
        assert_eq!(field_of(&e), "uncertainty.mass");
    }

    #[test]
    fn per_link_override_replaces_the_default() {
        let sut = load_with(
            "viscous = 0.10\ncoulomb = 0.10\n",
            "viscous = 0.10\ncoulomb = 0.10\n[[uncertainty.link]]\nlink = 5\nmass = 0.2\n",
        )
        .unwrap();
        let m = sut.uncertainty.links[4].mass;
        assert!((m.hi / 3.587895 - 1.2).abs() < 1e-12);
        let m0 = sut.uncertainty.links[3].mass;
        assert!((m0.hi / 3.587895 - 1.05).abs() < 1e-12);
        let e = load_with(
            "viscous = 0.10\ncoulomb = 0.10\n",
            "viscous = 0.10\ncoulomb = 0.10\n[[uncertainty.link]]\nlink = 9\nmass = 0.2\n",
        )
        .unwrap_err();
        assert_eq!(field_of(&e), "uncertainty.link[0].link");
    }

    #[test]
    fn inertia_about_the_origin_is_moved_to_the_centre_of_mass() {
        // The Gaz et al. tensors moved to the link origins by the parallel-axis
        // theorem and loaded with `inertia_reference = "origin"` give back
        // the same model.
        let gaz = include_str!("../../../../config/panda-gaz2019.toml");
        let reference = RobotModel::from_toml_str(gaz).unwrap();
        let mut text = gaz.replace(
            "inertia_reference = \"com\"",
            "inertia_reference = \"origin\"",
        );
        for l in reference.links.iter().take(reference.dof) {
            let [x, y, z] = l.com.0;
            let m = l.mass;
            let i = l.inertia;
            let io = [
                i[0] + m * (y * y + z * z),
                i[1] - m * x * y,
                i[2] - m * x * z,
                i[3] + m * (x * x + z * z),
                i[4] - m * y * z,
                i[5] + m * (x * x + y * y),
            ];
            let from = format!("inertia = [{}]", i.map(|v| format!("{v:?}")).join(", "));
            let to = format!("inertia = [{}]", io.map(|v| format!("{v:?}")).join(", "));
            assert!(text.contains(&from), "{from}");
            text = text.replacen(&from, &to, 1);
        }
        let sut = RobotModel::from_toml_str(&text).unwrap();
        for (a, b) in sut.links.iter().zip(reference.links.iter()) {
            for k in 0..6 {
                assert!((a.inertia[k] - b.inertia[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn s_26_capsule_frame_out_of_range_is_rejected() {
        let e = load_with("b = { frame = 8, point", "b = { frame = 9, point").unwrap_err();
        assert_eq!(field_of(&e), "ssl[3].b.frame");
    }

    #[test]
    fn s_25_payload_box_rejects_negative_and_nan() {
        let m = RobotModel::panda().unwrap();
        assert!(m.with_payload_max(-1.0).is_err());
        assert!(m.with_payload_max(f64::NAN).is_err());
        let sut = m.with_payload_max(1.5).unwrap();
        assert!(sut.bary.intervals[sut.dof][0].contains(1.5));
        assert!(!m.bary.intervals[m.dof][0].contains(1.5));
    }
}
