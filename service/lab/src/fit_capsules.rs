//! Capsules fitted to a robot's collision geometry (`ssm fit-capsules`).
//!
//! Per moving body of the chain, the collision geometry of its links (the
//! body's link and the links fixed to it, as the robot-file loader merges
//! them) is turned into points with radii that cover it: a box's corners,
//! a cylinder's end polygons circumscribing its circles, a sphere's centre
//! with its radius, an STL mesh's vertices (whose convex hull holds the
//! mesh). A capsule is convex, so covering these covers the geometry.
//!
//! The fit ([`fit_capsule`]): the axis is the principal direction of the
//! points (largest eigenvalue of their scatter), the radius the largest
//! distance of a point (plus its own radius) from that axis, and the ends
//! are pulled in as far as every point stays covered (then
//! [`FIT_MARGIN`] is added to the radius):
//! `a = minᵢ(tᵢ + wᵢ)`, `b = maxᵢ(tᵢ − wᵢ)` with `tᵢ` the point's position
//! along the axis and `wᵢ = √((r − rᵢ)² − dᵢ²)`; if `a ≥ b` a sphere at any
//! `s ∈ [b, a]` covers them all. The result covers every input point
//! (checked against parry's capsule by the tests); it is not the smallest
//! capsule. COLLADA (`.dae`) and other mesh formats are not read: such a
//! link is named in the error, for its capsule to be written by hand.

use ssm_model::robot_file::{
    ChainLink, RobotFile, RobotFileError, Tf, chain_links, element_error, read_sources,
};
use std::path::{Path, PathBuf};

/// Sides of the polygon that stands in for a cylinder's end circle.
pub const CYLINDER_SIDES: usize = 16;

/// Added to every fitted radius, m (the meshes' own rounding: f32).
pub const FIT_MARGIN: f64 = 1e-4;

/// A capsule fitted to one body.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedCapsule {
    /// The body's link (whose frame the ends are in).
    pub link: String,
    /// First end, m.
    pub a: [f64; 3],
    /// Second end, m.
    pub b: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Points it was fitted to.
    pub points: usize,
}

/// A point with a radius: the ball it stands for must be covered.
pub type Ball = ([f64; 3], f64);

/// Reads a mesh reference into its vertices (or says why not).
type MeshReader<'a> = &'a dyn Fn(&str) -> Result<Vec<[f64; 3]>, String>;

/// The capsule `(a, b, r)` covering every ball (see the module docs);
/// `None` for no balls or a non-finite one.
pub fn fit_capsule(balls: &[Ball]) -> Option<([f64; 3], [f64; 3], f64)> {
    if balls.is_empty()
        || balls
            .iter()
            .any(|(p, r)| !(p.iter().all(|x| x.is_finite()) && r.is_finite() && *r >= 0.0))
    {
        return None;
    }
    let n = balls.len() as f64;
    let c: [f64; 3] = core::array::from_fn(|k| balls.iter().map(|(p, _)| p[k]).sum::<f64>() / n);
    let mut scatter = nalgebra::Matrix3::<f64>::zeros();
    for (p, _) in balls {
        let d = nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        scatter += d * d.transpose();
    }
    let eig = scatter.symmetric_eigen();
    let (mut best, mut val) = (0, f64::NEG_INFINITY);
    for k in 0..3 {
        if eig.eigenvalues[k] > val {
            (best, val) = (k, eig.eigenvalues[k]);
        }
    }
    let u = eig.eigenvectors.column(best);
    let u = [u[0], u[1], u[2]];
    let along = |p: &[f64; 3]| -> (f64, f64) {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let t = d[0] * u[0] + d[1] * u[1] + d[2] * u[2];
        let perp = [d[0] - t * u[0], d[1] - t * u[1], d[2] - t * u[2]];
        (
            t,
            (perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]).sqrt(),
        )
    };
    let r = balls
        .iter()
        .map(|(p, rp)| along(p).1 + rp)
        .fold(0.0f64, f64::max);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (p, rp) in balls {
        let (t, d) = along(p);
        let w = ((r - rp).powi(2) - d * d).max(0.0).sqrt();
        lo = lo.min(t + w);
        hi = hi.max(t - w);
    }
    let (ta, tb) = if lo <= hi {
        (lo, hi)
    } else {
        let s = 0.5 * (lo + hi);
        (s, s)
    };
    let at = |t: f64| -> [f64; 3] { core::array::from_fn(|k| c[k] + t * u[k]) };
    // The ends cover the points at radius r; the capsule has FIT_MARGIN
    // more, so no point lies on its surface.
    Some((at(ta), at(tb), r + FIT_MARGIN))
}

/// The balls covering one collision element, in its own frame.
fn element_balls(g: &urdf_rs::Geometry, mesh: MeshReader<'_>) -> Result<Vec<Ball>, String> {
    use urdf_rs::Geometry as G;
    Ok(match g {
        G::Box { size } => {
            let h = size.0.map(|x| 0.5 * x);
            let mut v = Vec::with_capacity(8);
            for sx in [-1.0, 1.0] {
                for sy in [-1.0, 1.0] {
                    for sz in [-1.0, 1.0] {
                        v.push(([sx * h[0], sy * h[1], sz * h[2]], 0.0));
                    }
                }
            }
            v
        }
        G::Cylinder { radius, length } => {
            let rc = radius / (core::f64::consts::PI / CYLINDER_SIDES as f64).cos();
            let mut v = Vec::with_capacity(2 * CYLINDER_SIDES);
            for z in [-0.5 * length, 0.5 * length] {
                for k in 0..CYLINDER_SIDES {
                    let a = 2.0 * core::f64::consts::PI * k as f64 / CYLINDER_SIDES as f64;
                    v.push(([rc * a.cos(), rc * a.sin(), z], 0.0));
                }
            }
            v
        }
        G::Capsule { radius, length } => vec![
            ([0.0, 0.0, -0.5 * length], *radius),
            ([0.0, 0.0, 0.5 * length], *radius),
        ],
        G::Sphere { radius } => vec![([0.0; 3], *radius)],
        G::Mesh { filename, scale } => {
            let s = scale.as_ref().map_or([1.0; 3], |s| s.0);
            mesh(filename)?
                .into_iter()
                .map(|p| ([p[0] * s[0], p[1] * s[1], p[2] * s[2]], 0.0))
                .collect()
        }
    })
}

/// Read an STL file's vertices.
pub fn stl_vertices(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    let mut f =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let m = stl_io::read_stl(&mut f)
        .map_err(|e| format!("{}: not an STL file: {e}", path.display()))?;
    Ok(m.vertices
        .iter()
        .map(|v| [f64::from(v.0[0]), f64::from(v.0[1]), f64::from(v.0[2])])
        .collect())
}

/// Where a mesh reference points: `mesh_dirs` prefixes (relative to the
/// robot file), else relative to the URDF's folder.
fn mesh_path(file: &RobotFile, robot_dir: &Path, urdf_dir: &Path, name: &str) -> PathBuf {
    for (prefix, dir) in &file.mesh_dirs {
        if let Some(rest) = name.strip_prefix(prefix.as_str()) {
            return robot_dir.join(dir).join(rest);
        }
    }
    urdf_dir.join(name.strip_prefix("file://").unwrap_or(name))
}

/// Fit one capsule per moving body of the robot file at `path`.
///
/// # Errors
///
/// The robot file's errors, or [`RobotFileError::Element`] naming a link
/// whose collision geometry cannot be read (e.g. a COLLADA mesh).
pub fn fit_robot_file(path: impl AsRef<Path>) -> Result<Vec<FittedCapsule>, RobotFileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| RobotFileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let sources = read_sources(&text, path)?;
    let (file, urdf, urdf_path) = (&sources.file, &sources.urdf, &sources.urdf_path);
    let robot_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let urdf_name = urdf_path.display().to_string();
    let (robot, links) = chain_links(file, urdf, &urdf_name)?;
    let urdf_dir = urdf_path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mesh = |name: &str| -> Result<Vec<[f64; 3]>, String> {
        let p = mesh_path(file, &robot_dir, &urdf_dir, name);
        match p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
        {
            Some(e) if e == "stl" => stl_vertices(&p),
            _ => Err(format!(
                "collision mesh {name}: only STL meshes are read (give this link's capsule by hand)"
            )),
        }
    };
    let bodies = links.iter().map(|l| l.body).max().unwrap_or(0);
    let mut out = Vec::new();
    for b in 1..=bodies {
        let mut balls = Vec::new();
        let mut body_link = String::new();
        for l in links.iter().filter(|l: &&ChainLink| l.body == b) {
            body_link.clone_from(&l.body_link);
            let Some(link) = robot.links.iter().find(|x| x.name == l.link) else {
                continue;
            };
            for c in &link.collision {
                let to_body = Tf {
                    rot: l.rot,
                    pos: l.pos,
                }
                .then(&Tf::of(&c.origin));
                let local = element_balls(&c.geometry, &mesh)
                    .map_err(|message| element_error(&urdf_name, urdf, "link", &l.link, message))?;
                balls.extend(local.into_iter().map(|(p, r)| (to_body.apply(&p), r)));
            }
        }
        if let Some((a, bb, radius)) = fit_capsule(&balls) {
            out.push(FittedCapsule {
                link: body_link,
                a,
                b: bb,
                radius,
                points: balls.len(),
            });
        }
    }
    Ok(out)
}

/// The capsules as the robot file's `[[ssl]]` section.
pub fn to_toml(caps: &[FittedCapsule]) -> String {
    let mut s = String::from(
        "# Capsules fitted by `ssm fit-capsules` to the collision geometry\n\
         # (points in each link's URDF frame, m); edit as needed.\n",
    );
    let f = |p: &[f64; 3]| format!("[{:.5}, {:.5}, {:.5}]", p[0], p[1], p[2]);
    for c in caps {
        s += &format!(
            "\n[[ssl]]\nname = \"{0}\"\nradius = {1:.4}\na = {{ link = \"{0}\", point = {2} }}\nb = {{ link = \"{0}\", point = {3} }}\n",
            c.link,
            // Rounded up, so that the printed capsule still covers.
            (c.radius * 1e4).ceil() / 1e4,
            f(&c.a),
            f(&c.b)
        );
    }
    s
}
