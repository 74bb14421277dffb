//! Affine forms in `(a, b)` (`a = γ̈`, `b = γ̇²`): the [`Aff`] type, the
//! sound friction bound and the per-grid-point torque model whose
//! enclosures are convex piecewise-linear in `(a, b)`.

use super::*;

/// An affine function of `(a, b)` with its value at the current point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Aff {
    pub(super) v: f64,
    pub(super) a: f64,
    pub(super) b: f64,
}

impl Add for Aff {
    type Output = Aff;
    #[inline]
    fn add(self, o: Aff) -> Aff {
        Aff {
            v: self.v + o.v,
            a: self.a + o.a,
            b: self.b + o.b,
        }
    }
}

impl Sub for Aff {
    type Output = Aff;
    #[inline]
    fn sub(self, o: Aff) -> Aff {
        Aff {
            v: self.v - o.v,
            a: self.a - o.a,
            b: self.b - o.b,
        }
    }
}

impl Neg for Aff {
    type Output = Aff;
    #[inline]
    fn neg(self) -> Aff {
        Aff {
            v: -self.v,
            a: -self.a,
            b: -self.b,
        }
    }
}

impl Mul<f64> for Aff {
    type Output = Aff;
    #[inline]
    fn mul(self, k: f64) -> Aff {
        Aff {
            v: self.v * k,
            a: self.a * k,
            b: self.b * k,
        }
    }
}

impl Aff {
    const ZERO: Aff = Aff {
        v: 0.0,
        a: 0.0,
        b: 0.0,
    };

    #[inline]
    pub(super) fn constant(v: f64) -> Aff {
        Aff { v, a: 0.0, b: 0.0 }
    }

    /// The piece of `|x|` active at the current point.
    #[inline]
    pub(super) fn abs(self) -> Aff {
        if self.v >= 0.0 { self } else { -self }
    }

    /// The piece of `max(x, 0)` active at the current point.
    #[inline]
    pub(super) fn pos(self) -> Aff {
        if self.v >= 0.0 { self } else { Aff::ZERO }
    }

    /// The piece of `max(lo·x, hi·x)` active at the current point.
    #[inline]
    pub(super) fn max_scaled(self, lo: f64, hi: f64) -> Aff {
        if lo * self.v >= hi * self.v {
            self * lo
        } else {
            self * hi
        }
    }
}

/// Upper bound of `κ √b + c` (see the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct FricBound {
    pub(super) kappa: f64,
    pub(super) c: f64,
    /// Tangent point `√b̄` (used when `κ > 0`).
    pub(super) beta: f64,
    /// Spacing of the chord nodes in `√b` (used when `κ < 0`).
    pub(super) step: f64,
}

impl FricBound {
    /// The active affine piece of the bound at `b`.
    pub(super) fn eval(&self, b: f64) -> Aff {
        if self.kappa > 0.0 {
            let beta = self.beta;
            Aff {
                v: self.kappa * (b + beta * beta) / (2.0 * beta) + self.c,
                a: 0.0,
                b: self.kappa / (2.0 * beta),
            }
        } else if self.kappa < 0.0 {
            let top = self.step * CHORD_NODES as f64;
            if b >= top * top {
                return Aff::constant(self.kappa * top + self.c);
            }
            let m = ((b.max(0.0).sqrt() / self.step).floor() as usize).min(CHORD_NODES - 1);
            let (u0, u1) = (m as f64 * self.step, (m + 1) as f64 * self.step);
            let slope = 1.0 / (u0 + u1);
            let g = u0 + (b - u0 * u0) * slope;
            Aff {
                v: self.kappa * g + self.c,
                a: 0.0,
                b: self.kappa * slope,
            }
        } else {
            Aff::constant(self.c)
        }
    }

    /// Bound minus the exact term at `b ≥ 0` (≥ 0).
    pub(super) fn margin(&self, b: f64) -> f64 {
        self.eval(b).v - (self.kappa * b.max(0.0).sqrt() + self.c)
    }
}

/// The torque bounds at one grid point as functions of `(a, b)`.
pub(super) struct PointModel {
    /// `rows[i][j][k] = (Y0, Y_a, Y_b)`: `Y_ijk = Y0 + a Y_a + b Y_b`.
    pub(super) rows: [[[[f64; 3]; NUM_BARY]; MAX_BODIES]; MAX_DOF],
    /// Per joint: friction bound of the upper side and of the negated
    /// lower side.
    pub(super) fric: [[FricBound; 2]; MAX_DOF],
}

impl PointModel {
    /// Regressor pieces and friction bounds at path point `gamma`, with
    /// the tangent of the viscous bound at `b_ref`; `at_rest` for the
    /// final standstill (static Coulomb band).
    pub(super) fn new(
        model: &RobotModel,
        ws: &mut DynamicsWorkspace,
        path: &JointPath,
        gamma: f64,
        v0: f64,
        b_ref: f64,
        at_rest: bool,
    ) -> Self {
        let p = path.eval(gamma);
        let zero = [0.0; MAX_DOF];
        body_motion(model, &p.q, &zero, &zero, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        let y0 = ws.regressor.y;
        body_motion(model, &p.q, &zero, &p.dq, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        let ya = ws.regressor.y;
        body_motion(model, &p.q, &p.dq, &p.ddq, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        let yb = ws.regressor.y;
        let mut rows = [[[[0.0; 3]; NUM_BARY]; MAX_BODIES]; MAX_DOF];
        for i in 0..model.dof {
            for j in i..=model.dof {
                for k in 0..NUM_BARY {
                    let c = y0[i][j][k];
                    rows[i][j][k] = [c, ya[i][j][k] - c, yb[i][j][k] - c];
                }
            }
        }
        let beta = b_ref.max(0.0).sqrt().max(TANGENT_FLOOR * v0);
        let step = v0 / CHORD_DIV;
        let mut fric = [[FricBound::default(); 2]; MAX_DOF];
        for i in 0..model.dof {
            let f = &model.uncertainty.friction[i];
            let d = p.dq[i];
            let bound = |kappa: f64, c: f64| FricBound {
                kappa,
                c,
                beta,
                step,
            };
            if at_rest || d == 0.0 {
                let c = f.coulomb.mag();
                fric[i] = [bound(0.0, c), bound(0.0, c)];
            } else {
                let ad = d.abs();
                // Friction = s (β_v |q′| √b + β_c), s = sign(q′).
                let (hi_v, hi_c, lo_v, lo_c) = if d > 0.0 {
                    (f.viscous.hi, f.coulomb.hi, f.viscous.lo, f.coulomb.lo)
                } else {
                    (-f.viscous.lo, -f.coulomb.lo, -f.viscous.hi, -f.coulomb.hi)
                };
                fric[i] = [bound(hi_v * ad, hi_c), bound(-lo_v * ad, -lo_c)];
            }
        }
        Self { rows, fric }
    }

    /// Regressor row `(i, j)` at `(a, b)`.
    #[inline]
    pub(super) fn row(&self, i: usize, j: usize, a: f64, b: f64) -> [Aff; NUM_BARY] {
        core::array::from_fn(|k| {
            let [c, ca, cb] = self.rows[i][j][k];
            Aff {
                v: c + ca * a + cb * b,
                a: ca,
                b: cb,
            }
        })
    }

    /// `[H_i+, H_i−]` per joint at `(a, b)`: the upper enclosure end and
    /// the negated lower end, with their active affine pieces.
    pub(super) fn eval(
        &self,
        model: &RobotModel,
        enc: Enclosure,
        a: f64,
        b: f64,
    ) -> [[Aff; 2]; MAX_DOF] {
        let bb = &model.bary();
        let t = &model.tables();
        core::array::from_fn(|i| {
            let (mut hp, mut hn, mut mag) = (Aff::ZERO, Aff::ZERO, Aff::ZERO);
            for j in i..=model.dof {
                let row = self.row(i, j, a, b);
                for k in 0..NUM_BARY {
                    mag = mag + row[k].abs() * bb.mag[j][k];
                }
                match enc {
                    Enclosure::BaryBox => {
                        for k in 0..NUM_BARY {
                            let m = row[k] * bb.mid[j][k];
                            let r = row[k].abs() * bb.rad[j][k];
                            hp = hp + m + r;
                            hn = hn - m + r;
                        }
                    }
                    Enclosure::Service => {
                        let (mut c, mut r) = (Aff::ZERO, Aff::ZERO);
                        for k in 0..6 {
                            c = c + row[4 + k] * t.i_mid[j][k];
                            r = r + row[4 + k].abs() * t.i_rad[j][k];
                        }
                        let (g_hi, neg_g_lo) = g_range_aff(&row, t.c_mid[j], t.c_rad[j]);
                        let (m_lo, m_hi) = (t.m_lo[j], t.m_hi[j]);
                        hp = hp + c + r + g_hi.max_scaled(m_lo, m_hi);
                        hn = hn - c + r + neg_g_lo.max_scaled(m_lo, m_hi);
                    }
                }
            }
            let pad = mag * ROUNDING_PAD + Aff::constant(f64::MIN_POSITIVE);
            [
                hp + pad + self.fric[i][0].eval(b),
                hn + pad + self.fric[i][1].eval(b),
            ]
        })
    }
}

/// `g(c₀)` of [`robust_torque_bounds`] (the centre-of-mass term at the
/// box midpoint), linear in the row.
#[inline]
pub(super) fn g_center(row: &[Aff; NUM_BARY], c: [f64; 3]) -> Aff {
    let [x, y, z] = c;
    let (ym, hx, hy, hz) = (row[0], row[1], row[2], row[3]);
    let (ixx, ixy, ixz, iyy, iyz, izz) = (row[4], row[5], row[6], row[7], row[8], row[9]);
    let (ax, ay, az) = (iyy + izz, ixx + izz, ixx + iyy);
    ym + hx * x + hy * y + hz * z + ax * (x * x) + ay * (y * y) + az * (z * z)
        - ixy * (x * y)
        - ixz * (x * z)
        - iyz * (y * z)
}

/// The upper end `g_hi` and the negated lower end `−g_lo` of the
/// centred-form range of `g` over the centre-of-mass box (the same
/// formula as the service's enclosure), as active affine pieces. Both are
/// convex piecewise-linear functions of the row.
#[inline]
pub(super) fn g_range_aff(row: &[Aff; NUM_BARY], c: [f64; 3], r: [f64; 3]) -> (Aff, Aff) {
    let [x, y, z] = c;
    let [rx, ry, rz] = r;
    let (hx, hy, hz) = (row[1], row[2], row[3]);
    let (ixx, ixy, ixz, iyy, iyz, izz) = (row[4], row[5], row[6], row[7], row[8], row[9]);
    let (ax, ay, az) = (iyy + izz, ixx + izz, ixx + iyy);
    let g0 = g_center(row, c);
    let grad = [
        hx + ax * (2.0 * x) - ixy * y - ixz * z,
        hy + ay * (2.0 * y) - ixy * x - iyz * z,
        hz + az * (2.0 * z) - ixz * x - iyz * y,
    ];
    let lin = grad[0].abs() * rx + grad[1].abs() * ry + grad[2].abs() * rz;
    let cross = ixy.abs() * (rx * ry) + ixz.abs() * (rx * rz) + iyz.abs() * (ry * rz);
    let q_hi = ax.pos() * (rx * rx) + ay.pos() * (ry * ry) + az.pos() * (rz * rz) + cross;
    let neg_q_lo =
        (-ax).pos() * (rx * rx) + (-ay).pos() * (ry * ry) + (-az).pos() * (rz * rz) + cross;
    (g0 + lin + q_hi, -g0 + lin + neg_q_lo)
}
