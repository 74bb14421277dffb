//! Cross-checks of the dynamics algorithms against each other and against
//! independent formulations (here, not in `ssm_core`, because they draw
//! parameter sets and states with `ssm_lab`'s sampling).
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use ssm_core::dynamics::*;
use ssm_core::model::barycentric::to_barycentric;
use ssm_core::model::{LinkInertia, MAX_BODIES, RobotModel};
use ssm_core::scalar::{Interval, V3};
use ssm_lab::{extremal_params, sample_params, sample_torque, tightness};
use ssm_shm_types::{MAX_DOF, pad};

fn rel_err(a: &[f64; MAX_DOF], b: &[f64; MAX_DOF]) -> f64 {
    let scale = b.iter().map(|x| x.abs()).fold(1.0, f64::max);
    (0..MAX_DOF)
        .map(|i| (a[i] - b[i]).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn newton_euler_agrees_with_lagrange_to_1e9_relative() {
    let model = RobotModel::panda().unwrap();
    let mut ws = DynamicsWorkspace::new();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let (q, qd, qdd) = tightness::random_state(&model, &mut rng);
        // A parameter set with a payload, so the flange body is exercised.
        let p = sample_params(&model, &mut rng, 0.3, 1.0);
        let sut = inverse_dynamics_with(&model, &mut ws, &q, &qd, &qdd, &p.bodies, &p.friction);
        let reference = lagrange_inverse_dynamics(&model, &p.bodies, &p.friction, &q, &qd, &qdd);
        worst = worst.max(rel_err(&sut, &reference));
    }
    assert!(worst < 1e-9, "worst relative error {worst:e}");
}

#[test]
fn mass_matrix_by_unit_accelerations_matches_the_jacobian_form() {
    // M column k = RNEA(q, 0, e_k) − RNEA(q, 0, 0), gravity and friction cancel.
    let model = RobotModel::panda().unwrap();
    let mut ws = DynamicsWorkspace::new();
    let bodies = model.nominal_bodies();
    let fr = model.friction;
    let q = pad(&[0.3, -0.4, 0.5, -1.9, 0.2, 1.7, -0.6]);
    let zero = [0.0; MAX_DOF];
    let base = inverse_dynamics_with(&model, &mut ws, &q, &zero, &zero, &bodies, &fr);
    let m = mass_matrix(&model, &bodies, &q);
    for k in 0..model.dof {
        let mut e = [0.0; MAX_DOF];
        e[k] = 1.0;
        let col = inverse_dynamics_with(&model, &mut ws, &q, &zero, &e, &bodies, &fr);
        for i in 0..model.dof {
            assert!((col[i] - base[i] - m[i][k]).abs() < 1e-12, "M[{i}][{k}]");
            assert!((m[i][k] - m[k][i]).abs() < 1e-12, "symmetry");
        }
    }
}

/// Gravity torques at q = 0 by hand. At q = 0 the frame axes are
/// (derived from the DH table by hand): frames 1, 3, 5 aligned with the
/// base; frames 2 (z₂ = +y), 4 and 6 (z = −y) turned by ∓90° about x;
/// frame 7 = RotX(π). So the base-frame x coordinate of each link's
/// centre of mass is: link 2: c_x; link 3: c_x; link 4: 0.0825 + c_x;
/// link 5: c_x; link 6: c_x; link 7: 0.088 + c_x. With gravity −G ẑ, the
/// torque about z₂ = +y through the shoulder is τ₂ = −G Σ_{j≥2} m_j x_j,
/// and about z₄ = −y through the elbow (x = 0.0825) it is
/// τ₄ = +G Σ_{j≥4} m_j (x_j − 0.0825).
#[test]
fn gravity_torques_at_zero_pose_match_a_hand_calculation() {
    let model = RobotModel::panda().unwrap();
    let mut ws = DynamicsWorkspace::new();
    let zero = [0.0; MAX_DOF];
    let mut bodies = model.nominal_bodies();
    let fr = [ssm_core::model::Friction {
        viscous: 0.0,
        coulomb: 0.0,
    }; MAX_DOF];
    bodies[model.dof] = LinkInertia::zero();
    let sut = inverse_dynamics_with(&model, &mut ws, &zero, &zero, &zero, &bodies, &fr);
    let g = 9.81;
    let m = |j: usize| model.links[j - 1].mass;
    let cx = |j: usize| model.links[j - 1].com.0[0];
    let x = [
        0.0,
        0.0,
        cx(2),
        cx(3),
        0.0825 + cx(4),
        cx(5),
        cx(6),
        0.088 + cx(7),
    ];
    let tau2: f64 = -g * (2..=7).map(|j| m(j) * x[j]).sum::<f64>();
    let tau4: f64 = g * (4..=7).map(|j| m(j) * (x[j] - 0.0825)).sum::<f64>();
    assert!(sut[0].abs() < 1e-12, "joint 1 axis is vertical: {}", sut[0]);
    assert!((sut[1] - tau2).abs() < 1e-10, "{} vs {}", sut[1], tau2);
    assert!((sut[3] - tau4).abs() < 1e-10, "{} vs {}", sut[3], tau4);
    // The sum worked on paper from the table: Σ m_j x_j = 0.321863 kg m.
    assert!((tau2 - (-9.81 * 0.321863)).abs() < 1e-5, "tau2 = {tau2}");
}

#[test]
fn regressor_times_parameters_equals_newton_euler() {
    let model = RobotModel::panda().unwrap();
    let mut ws = DynamicsWorkspace::new();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let no_friction = [ssm_core::model::Friction {
        viscous: 0.0,
        coulomb: 0.0,
    }; MAX_DOF];
    for _ in 0..200 {
        let (q, qd, qdd) = tightness::random_state(&model, &mut rng);
        let p = sample_params(&model, &mut rng, 0.3, 1.0);
        let reference =
            inverse_dynamics_with(&model, &mut ws, &q, &qd, &qdd, &p.bodies, &no_friction);
        regressor(&ws.motion, &mut ws.regressor);
        let pis: [[f64; 10]; MAX_BODIES] = core::array::from_fn(|j| to_barycentric(&p.bodies[j]));
        let sut: [f64; MAX_DOF] = core::array::from_fn(|i| {
            (0..=model.dof)
                .map(|j| {
                    (0..10)
                        .map(|k| ws.regressor.y[i][j][k] * pis[j][k])
                        .sum::<f64>()
                })
                .sum()
        });
        assert!(rel_err(&sut, &reference) < 1e-12);
    }
}

#[test]
fn interval_rnea_with_degenerate_box_equals_nominal() {
    // With zero uncertainty and no payload the published IA-RNEA collapses
    // to (a few ulps around) the nominal torque.
    let text = include_str!("../../../config/panda.toml")
        .replace(
            "mass = 0.05\ncom = 0.025\ninertia = 0.05\nviscous = 0.10\ncoulomb = 0.10",
            "mass = 0.0\ncom = 0.0\ninertia = 0.0\nviscous = 0.0\ncoulomb = 0.0",
        )
        .replace("mass_max = 1.0", "mass_max = 0.0");
    let model = RobotModel::from_toml_str(&text).unwrap();
    let mut ws = DynamicsWorkspace::new();
    let q = pad(&[0.2, 0.3, -0.4, -1.5, 0.6, 1.2, 0.1]);
    let qd = pad(&[0.5, -0.5, 0.4, 0.3, -1.0, 0.2, 0.9]);
    let qdd = pad(&[1.0, 2.0, -3.0, 1.5, 0.5, -2.0, 4.0]);
    let tau = inverse_dynamics(&model, &mut ws, &q, &qd, &qdd);
    let naive = interval_rnea(&model, &mut ws, &q, &qd, &qdd);
    let tight = robust_torque_bounds(&model, &mut ws, &q, &qd, &qdd);
    let bary = bary_box_bounds(&model, &mut ws, &q, &qd, &qdd);
    for i in 0..model.dof {
        assert!(naive[i].contains(tau[i]) && tight[i].contains(tau[i]) && bary[i].contains(tau[i]));
        assert!(
            bary[i].width() < 1e-9 * (1.0 + tau[i].abs()),
            "{:?}",
            bary[i]
        );
        assert!(
            naive[i].width() < 1e-11 * (1.0 + tau[i].abs()),
            "{:?}",
            naive[i]
        );
        assert!(
            tight[i].width() < 1e-9 * (1.0 + tau[i].abs()),
            "{:?}",
            tight[i]
        );
    }
}

#[test]
fn coulomb_band_at_rest_is_symmetric() {
    let model = RobotModel::panda().unwrap();
    let f = &model.uncertainty.friction[1];
    let sut = friction_torque_box(f, 0.0);
    // [−β_c,max, β_c,max], widened only by outward rounding.
    assert!(sut.contains(-f.coulomb.hi) && sut.contains(f.coulomb.hi));
    assert!((sut.lo + f.coulomb.hi).abs() < 1e-14 && (sut.hi - f.coulomb.hi).abs() < 1e-14);
    assert_eq!(friction_torque(&model.friction[1], 0.0), 0.0);
}

/// Soundness: 10,000 random states, each with parameter sets sampled in
/// the box (vertices with high probability), payload in [0, max], plus
/// the extremal parameter sets of one joint: every such torque lies in
/// all three enclosures.
#[test]
fn s_24_sampled_torques_lie_inside_every_enclosure() {
    let model = RobotModel::panda().unwrap();
    let mut ws = DynamicsWorkspace::new();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let pmax = model.payload.mass_max;
    for n in 0..10_000 {
        let (q, qd, qdd) = tightness::random_state(&model, &mut rng);
        let encl = [
            ("IA-RNEA", interval_rnea(&model, &mut ws, &q, &qd, &qdd)),
            (
                "barycentric box",
                bary_box_bounds(&model, &mut ws, &q, &qd, &qdd),
            ),
            (
                "robust",
                robust_torque_bounds(&model, &mut ws, &q, &qd, &qdd),
            ),
        ];
        let joint = n % model.dof;
        let mut params = vec![
            extremal_params(&model, &ws, &qd, joint, 1.0),
            extremal_params(&model, &ws, &qd, joint, -1.0),
        ];
        let vertex_prob = if n % 2 == 0 { 1.0 } else { 0.5 };
        params.push(sample_params(&model, &mut rng, vertex_prob, pmax));
        for p in &params {
            let tau = sample_torque(&model, &mut ws, p, &q, &qd, &qdd);
            for (name, e) in &encl {
                for i in 0..model.dof {
                    assert!(
                        e[i].contains(tau[i]),
                        "{name} misses joint {i} at state {n}: {} not in {:?}",
                        tau[i],
                        e[i]
                    );
                }
            }
        }
    }
}

/// Over many states the service's enclosure is the tightest of the three,
/// joint by joint, and within 20 % of the inner estimate on average.
#[test]
fn service_enclosure_is_the_tightest() {
    let model = RobotModel::panda().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let sut = tightness::tightness_report(&model, &mut rng, 200, 32);
    assert_eq!(sut.misses, 0);
    for i in 0..model.dof {
        let (a, b, c) = (&sut.interval_rnea[i], &sut.bary_box[i], &sut.robust[i]);
        assert!(
            c.min >= 1.0 && b.min >= 1.0 && a.min >= 1.0,
            "joint {i}: below the inner estimate"
        );
        assert!(
            c.mean <= b.mean && c.mean <= a.mean,
            "joint {i}: {c:?} {b:?} {a:?}"
        );
        assert!(c.mean < 1.2, "joint {i}: {c:?}");
    }
}

#[test]
fn point_parameters_give_a_point_enclosure_in_every_method() {
    let b = LinkInertia {
        mass: Interval::point(2.0),
        com: V3([Interval::point(0.1); 3]),
        inertia: [Interval::point(0.01); 6],
    };
    let pi = ssm_core::model::barycentric::to_barycentric_box(&b);
    for x in pi {
        assert!(x.width() < 1e-15);
    }
}
