//! Tests of the time-optimal reference.

use super::*;
use ssm_core::stop::{VerifyConfig, VerifyWorkspace, verify_stop};
use ssm_shm_types::{StopPlan, TimingLaw, TimingPoint};

fn setup() -> (RobotModel, JointPath, TimingPoint) {
    let w0 = [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8];
    let w1 = [0.8, 0.2, -0.5, -1.2, 0.4, 2.0, -0.3];
    let model = RobotModel::panda().unwrap();
    let path = JointPath::rest_to_rest(&[w0, w1]).unwrap();
    let law = TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
    (model, path, law.eval(0.9))
}

fn quintic_feasible(model: &RobotModel, path: &JointPath, s: &TimingPoint, t: f64) -> bool {
    let plan = StopPlan::new(0.9, s.gamma, s.gamma_dot, s.gamma_ddot, t);
    let cfg = VerifyConfig {
        dt: 0.001,
        limits: ssm_core::stop::LimitSet::Torque,
        check_torque_rate: false,
    };
    verify_stop(
        model,
        &mut VerifyWorkspace::new(),
        path,
        &plan,
        0.0,
        &cfg,
        false,
    )
    .feasible
}

/// Smallest quintic stop time feasible at 1 kHz: 10 ms scan, then 1 ms.
fn quintic_min_time(model: &RobotModel, path: &JointPath, s: &TimingPoint) -> f64 {
    let mut t = 0.01;
    while !quintic_feasible(model, path, s, t) {
        t += 0.01;
        assert!(t < 3.0, "no feasible quintic");
    }
    let mut u = (t - 0.01).max(0.001);
    while !quintic_feasible(model, path, s, u) {
        u += 0.001;
    }
    u
}

/// Largest enclosure utilisation strictly between the grid points of
/// the profile (constant `γ̈` per interval, `b` linear in `γ`).
fn between_grid_utilization(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    r: &TimeOptimalStop,
    enc: Enclosure,
    samples: usize,
) -> f64 {
    let mut u: f64 = 0.0;
    for k in 0..r.accel.len() {
        for m in 1..samples {
            let f = m as f64 / samples as f64;
            let g = r.gamma[k] + f * (r.gamma[k + 1] - r.gamma[k]);
            let b = r.rate_sq[k] + f * (r.rate_sq[k + 1] - r.rate_sq[k]);
            let pp = path.eval(g);
            let qd: [f64; MAX_DOF] = core::array::from_fn(|i| pp.dq[i] * b.sqrt());
            let qdd: [f64; MAX_DOF] =
                core::array::from_fn(|i| pp.ddq[i] * b + pp.dq[i] * r.accel[k]);
            let band = match enc {
                Enclosure::BaryBox => bary_box_bounds(model, ws, &pp.q, &qd, &qdd),
                Enclosure::Service => robust_torque_bounds(model, ws, &pp.q, &qd, &qdd),
            };
            for i in 0..model.dof {
                u = u.max(band[i].lo.abs().max(band[i].hi.abs()) / model.limits.tau_max[i]);
            }
        }
    }
    u
}

fn config(enc: Enclosure, max_distance: f64) -> TimeOptimalConfig {
    TimeOptimalConfig {
        enclosure: enc,
        max_distance,
        ..TimeOptimalConfig::default()
    }
}

#[test]
fn optimum_is_below_the_quintic_and_not_absurd() {
    let (model, path, s) = setup();
    let t_q = quintic_min_time(&model, &path, &s);
    let d_q = StopPlan::new(0.0, s.gamma, s.gamma_dot, s.gamma_ddot, t_q).distance();
    let mut ws = DynamicsWorkspace::new();
    for enc in [Enclosure::Service, Enclosure::BaryBox] {
        let cfg = config(enc, 3.0 * d_q);
        let calls = 5;
        let start = std::time::Instant::now();
        let mut r = None;
        for _ in 0..calls {
            r = Some(
                time_optimal_stop(&model, &mut ws, &path, s.gamma, s.gamma_dot, &cfg).unwrap(),
            );
        }
        let per_call = start.elapsed().as_secs_f64() / calls as f64;
        let r = r.unwrap();
        let between = between_grid_utilization(&model, &mut ws, &path, &r, enc, 8);
        println!(
            "{enc:?}: quintic T = {t_q:.4} s (distance {d_q:.5}), optimal t_s = {:.5} s \
             (distance {:.5}, ratio {:.3}), {} solves, {} rejected, util {:.9} \
             (between grid points {:.6}), friction margin {:.2e} N m, polygon gap {:.1e}, \
             {:.1} ms per call",
            r.t_s,
            r.distance,
            r.t_s / t_q,
            r.solves,
            r.rejected,
            r.utilization,
            between,
            r.friction_margin,
            r.polygon_gap,
            per_call * 1e3
        );
        assert!(between < 1.01, "torque between grid points: {between}");
        assert!(r.t_s < t_q, "{} !< {t_q}", r.t_s);
        assert!(r.t_s > 0.2 * t_q, "{} absurdly small vs {t_q}", r.t_s);
        assert!(r.distance > 0.0 && r.distance < 3.0 * d_q);
    }
}

#[test]
fn optimal_profile_is_feasible_at_the_grid_points() {
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    for enc in [Enclosure::BaryBox, Enclosure::Service] {
        let r = time_optimal_stop(
            &model,
            &mut ws,
            &path,
            s.gamma,
            s.gamma_dot,
            &config(enc, 0.2),
        )
        .unwrap();
        let n = r.gamma.len() - 1;
        assert_eq!(r.rate_sq.len(), n + 1);
        assert_eq!(r.accel.len(), n);
        assert!((r.rate_sq[0] - s.gamma_dot * s.gamma_dot).abs() < 1e-12);
        assert_eq!(r.rate_sq[n], 0.0);
        assert!((r.gamma[n] - r.gamma[0] - r.distance).abs() < 1e-12);
        assert!((r.time[n] - r.t_s).abs() < 1e-12);
        // Integrate the profile back: b_{k+1} = b_k + 2 a_k Δ, t from b.
        let mut b = r.rate_sq[0];
        let mut t = 0.0;
        let mut worst: f64 = 0.0;
        for k in 0..=n {
            assert!((b - r.rate_sq[k]).abs() < 1e-9 * (1.0 + b), "b at {k}");
            assert!((t - r.time[k]).abs() < 1e-9, "t at {k}");
            let pp = path.eval(r.gamma[k]);
            let v = b.max(0.0).sqrt();
            let qd: [f64; MAX_DOF] = core::array::from_fn(|i| pp.dq[i] * v);
            for acc in [k.checked_sub(1), (k < n).then_some(k)]
                .into_iter()
                .flatten()
            {
                let a = r.accel[acc];
                let qdd: [f64; MAX_DOF] = core::array::from_fn(|i| pp.ddq[i] * b + pp.dq[i] * a);
                let band = match enc {
                    Enclosure::BaryBox => bary_box_bounds(&model, &mut ws, &pp.q, &qd, &qdd),
                    Enclosure::Service => robust_torque_bounds(&model, &mut ws, &pp.q, &qd, &qdd),
                };
                for i in 0..model.dof {
                    let u = band[i].lo.abs().max(band[i].hi.abs()) / model.limits.tau_max[i];
                    worst = worst.max(u);
                    assert!(u <= 1.0 + 1e-6, "{enc:?}: joint {i} at grid point {k}: {u}");
                }
            }
            if k < n {
                let dg = r.gamma[k + 1] - r.gamma[k];
                let b1 = (b + 2.0 * r.accel[k] * dg).max(0.0);
                t += 2.0 * dg / (b.max(0.0).sqrt() + b1.sqrt());
                b = b1;
            }
        }
        // The optimum saturates some limit (else it could stop faster).
        assert!(worst > 0.999, "{enc:?}: no limit active ({worst})");
    }
}

#[test]
fn faster_start_needs_a_longer_stop() {
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    let mut prev = 0.0;
    for v in [0.2, 0.35, 0.5, 0.65] {
        let r = time_optimal_stop(
            &model,
            &mut ws,
            &path,
            s.gamma,
            v,
            &config(Enclosure::Service, 0.25),
        )
        .unwrap();
        println!("v0 = {v}: t_s = {:.4} s, distance {:.5}", r.t_s, r.distance);
        assert!(r.t_s > prev, "t_s({v}) = {} not above {prev}", r.t_s);
        prev = r.t_s;
    }
}

#[test]
fn grid_refinement_changes_little() {
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    let mut ts = Vec::new();
    for n in [26, 51, 101] {
        let cfg = TimeOptimalConfig {
            grid_points: n,
            ..config(Enclosure::Service, 0.2)
        };
        let r = time_optimal_stop(&model, &mut ws, &path, s.gamma, s.gamma_dot, &cfg).unwrap();
        println!("grid {n}: t_s = {:.5} s, distance {:.5}", r.t_s, r.distance);
        ts.push(r.t_s);
    }
    for t in &ts {
        assert!((t / ts[2] - 1.0).abs() < 0.01, "{ts:?}");
    }
}

#[test]
fn bad_inputs_are_rejected() {
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    let cfg = TimeOptimalConfig::default();
    let run = |g: f64, v: f64, c: &TimeOptimalConfig, ws: &mut DynamicsWorkspace| {
        time_optimal_stop(&model, ws, &path, g, v, c)
    };
    assert!(matches!(
        run(s.gamma, 0.0, &cfg, &mut ws),
        Err(TimeOptimalError::BadInput(_))
    ));
    assert!(matches!(
        run(s.gamma, f64::NAN, &cfg, &mut ws),
        Err(TimeOptimalError::BadInput(_))
    ));
    assert!(matches!(
        run(1.0, 0.5, &cfg, &mut ws),
        Err(TimeOptimalError::BadInput(_))
    ));
    let few = TimeOptimalConfig {
        grid_points: 2,
        ..cfg
    };
    assert!(matches!(
        run(s.gamma, 0.5, &few, &mut ws),
        Err(TimeOptimalError::BadInput(_))
    ));
    let neg = TimeOptimalConfig {
        max_distance: -1.0,
        ..cfg
    };
    assert!(matches!(
        run(s.gamma, 0.5, &neg, &mut ws),
        Err(TimeOptimalError::BadInput(_))
    ));
}

#[test]
fn too_short_a_distance_is_infeasible() {
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    let cfg = config(Enclosure::Service, 1e-4);
    let r = time_optimal_stop(&model, &mut ws, &path, s.gamma, s.gamma_dot, &cfg);
    assert!(
        matches!(r, Err(TimeOptimalError::Infeasible { .. })),
        "{r:?}"
    );
}

#[test]
fn golden_section_finds_an_interior_minimum_past_an_infeasible_prefix() {
    // +∞ below 0.3 (too short to stop), then unimodal with its minimum at 0.55.
    let f = |d: f64| {
        if d < 0.3 {
            f64::INFINITY
        } else {
            (d - 0.55).powi(2) + 1.0
        }
    };
    let mut probes = Vec::new();
    golden(0.0, 1.0, 1e-4, |d| {
        probes.push(d);
        Ok::<f64, ()>(f(d))
    })
    .unwrap();
    let best = probes
        .iter()
        .copied()
        .fold(0.0, |b, d| if f(d) < f(b) { d } else { b });
    assert!((best - 0.55).abs() < 1e-3, "{best}");
    // Minimum at the feasibility boundary: converges onto it.
    let g = |d: f64| if d < 0.3 { f64::INFINITY } else { d };
    let mut probes = Vec::new();
    golden(0.0, 1.0, 1e-4, |d| {
        probes.push(d);
        Ok::<f64, ()>(g(d))
    })
    .unwrap();
    let best = probes
        .iter()
        .copied()
        .fold(1.0, |b, d| if g(d) < g(b) { d } else { b });
    assert!((0.3..0.3 + 1e-3).contains(&best), "{best}");
}

#[test]
fn reachability_agrees_with_the_cone_programme() {
    // Just below the shortest feasible distance the programme is
    // infeasible, just above it is solved.
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    let r = time_optimal_stop(
        &model,
        &mut ws,
        &path,
        s.gamma,
        s.gamma_dot,
        &config(Enclosure::Service, 0.05),
    )
    .unwrap();
    let v2 = s.gamma_dot * s.gamma_dot;
    let pm = PointModel::new(&model, &mut ws, &path, s.gamma, s.gamma_dot, v2, false);
    let lv = levels(v2, v2, 4.0 * v2);
    let start = point_set(
        &pm,
        &model,
        Enclosure::Service,
        &lv,
        Some(v2),
        None,
        s.gamma,
    )
    .unwrap()
    .unwrap();
    let p = Problem {
        model: &model,
        path: &path,
        gamma0: s.gamma,
        v0: s.gamma_dot,
        n: 50,
        enc: Enclosure::Service,
        b_top: 4.0 * v2,
        start,
        start_fric: pm.fric,
    };
    let mut cnt = Counters::default();
    for (f, expect) in [(0.98, false), (1.02, true)] {
        let g = grid(&p, &mut ws, r.distance * f, None).unwrap().unwrap();
        assert_eq!(
            reachable(&g, 50, v2, 4.0 * v2),
            expect,
            "reachability at {f}"
        );
        let solved = solve_grid(&p, &mut ws, g, &mut cnt).unwrap();
        assert_eq!(solved.is_some(), expect, "cone programme at {f}");
    }
}

#[test]
fn polygon_is_inside_the_feasible_set_and_touches_its_boundary() {
    // Every vertex of the inner polygon is feasible and on the
    // boundary (just outside it in `a`, the enclosure exceeds the
    // limit); points inside the polygon are feasible.
    let (model, path, s) = setup();
    let mut ws = DynamicsWorkspace::new();
    let v2 = s.gamma_dot * s.gamma_dot;
    let b_top = 4.0 * v2;
    let worst = |pm: &PointModel, enc: Enclosure, a: f64, b: f64| {
        let h = pm.eval(&model, enc, a, b);
        (0..model.dof)
            .map(|i| h[i][0].v.max(h[i][1].v) / model.limits.tau_max[i])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for enc in [Enclosure::Service, Enclosure::BaryBox] {
        let pm = PointModel::new(&model, &mut ws, &path, s.gamma, s.gamma_dot, v2, false);
        let lv = levels(0.6 * v2, v2, b_top);
        let set = point_set(&pm, &model, enc, &lv, None, None, s.gamma)
            .unwrap()
            .unwrap();
        assert!(
            set.planes.len() >= 4,
            "{enc:?}: {} planes",
            set.planes.len()
        );
        for (side, dir) in [(0, -1.0), (1, 1.0)] {
            for &(b, a) in &set.chains[side] {
                let w = worst(&pm, enc, a, b);
                assert!(
                    w <= 1.0 && w > 1.0 - 2.0 * LIMIT_MARGIN,
                    "{enc:?}: boundary point ({a}, {b}): {w}"
                );
                let out = a + dir * 1e-4 * (1.0 + a.abs());
                assert!(
                    worst(&pm, enc, out, b) > 1.0,
                    "{enc:?}: not tight at ({a}, {b})"
                );
            }
        }
        for b in [0.0, 0.3 * v2, v2, 2.0 * v2, 3.9 * v2] {
            let lo = polygon_end(&set.planes, b, -1.0).unwrap();
            let hi = polygon_end(&set.planes, b, 1.0).unwrap();
            assert!(lo < hi);
            for u in [0.0, 1e-9, 0.5, 1.0 - 1e-9, 1.0] {
                let a = lo + u * (hi - lo);
                assert!(
                    worst(&pm, enc, a, b) <= 1.0 + 1e-12,
                    "{enc:?}: ({a}, {b}) infeasible"
                );
            }
        }
    }
}
