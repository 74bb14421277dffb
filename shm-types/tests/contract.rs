//! `docs/contract.md` cannot drift from the code: its layout tables are
//! checked against the structs (`offset_of!`, field sizes, struct sizes,
//! alignment, iceoryx2 type names), its channel tables against
//! `services`, and its worked example against the functions.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use core::mem::{align_of, offset_of, size_of, size_of_val};
use iceoryx2::prelude::ZeroCopySend;
use ssm_shm_types::services;
use ssm_shm_types::{
    Capsule, HumanState, JointPath, PathMessage, RobotState, SafetyCommand, StopPlan, TimingLaw,
};

const DOC: &str = include_str!("../../docs/contract.md");

/// `(field, offset, size)` of every field of `$t`, in declaration order.
macro_rules! layout {
    ($t:ty; $($f:ident),+ $(,)?) => {{
        let v = <$t>::default();
        vec![$((stringify!($f), offset_of!($t, $f), size_of_val(&v.$f))),+]
    }};
}

/// The iceoryx2 type name of `T`.
#[allow(unsafe_code)]
fn type_name<T: ZeroCopySend>() -> &'static str {
    // SAFETY: only returns the name; the layouts are what this test checks.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// The lines of the `### {title}` section.
fn section(title: &str) -> Vec<&'static str> {
    let head = format!("### {title}");
    let mut lines = DOC.lines().skip_while(|l| l.trim() != head);
    assert!(
        lines.next().is_some(),
        "no section `{head}` in docs/contract.md"
    );
    lines.take_while(|l| !l.starts_with('#')).collect()
}

/// The cells of a table row.
fn cells(row: &str) -> Vec<&str> {
    let inner = row.trim().trim_start_matches('|').trim_end_matches('|');
    inner.split('|').map(str::trim).collect()
}

fn unquote(s: &str) -> &str {
    s.trim().trim_start_matches('`').trim_end_matches('`')
}

/// Check the section of `name` against the struct.
fn check(
    name: &str,
    type_name: &str,
    size: usize,
    align: usize,
    fields: Vec<(&str, usize, usize)>,
) {
    let lines = section(name);
    let head = format!("`{type_name}`, {size} bytes, alignment {align}");
    assert!(
        lines.iter().any(|l| l.starts_with(&head)),
        "{name}: the section must start with `{head}`"
    );
    let rows: Vec<(String, usize, usize)> = lines
        .iter()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let c = cells(l);
            let num = |i: usize| {
                c[i].parse::<usize>()
                    .unwrap_or_else(|_| panic!("{name}: `{}` in `{l}`", c[i]))
            };
            (unquote(c[0]).to_owned(), num(2), num(3))
        })
        .collect();
    let want: Vec<(String, usize, usize)> = fields
        .into_iter()
        .map(|(f, o, s)| (f.to_owned(), o, s))
        .collect();
    assert_eq!(
        rows, want,
        "{name}: documented (field, offset, size) vs the struct"
    );
    let last = want.last().unwrap();
    assert_eq!(last.1 + last.2, size, "{name}: trailing padding?");
}

#[test]
fn s_19_documented_layouts_are_the_structs() {
    check(
        "RobotState",
        services::ROBOT_STATE_TYPE,
        size_of::<RobotState>(),
        align_of::<RobotState>(),
        layout!(RobotState; version, mode, dof, reserved, seq, stamp_ns, path_id, q, qd, gamma,
            gamma_dot, gamma_ddot),
    );
    check(
        "PathMessage",
        services::PATH_TYPE,
        size_of::<PathMessage>(),
        align_of::<PathMessage>(),
        layout!(PathMessage; version, reserved, id, stamp_ns, path, timing),
    );
    check(
        "JointPath",
        type_name::<JointPath>(),
        size_of::<JointPath>(),
        align_of::<JointPath>(),
        layout!(JointPath; n_segments, dof, breaks, coeffs),
    );
    check(
        "TimingLaw",
        type_name::<TimingLaw>(),
        size_of::<TimingLaw>(),
        align_of::<TimingLaw>(),
        layout!(TimingLaw; n_segments, reserved, breaks, coeffs),
    );
    check(
        "HumanState",
        services::HUMAN_TYPE,
        size_of::<HumanState>(),
        align_of::<HumanState>(),
        layout!(HumanState; version, count, seq, stamp_ns, capsules),
    );
    check(
        "Capsule",
        type_name::<Capsule>(),
        size_of::<Capsule>(),
        align_of::<Capsule>(),
        layout!(Capsule; a, b, radius),
    );
    check(
        "SafetyCommand",
        services::COMMAND_TYPE,
        size_of::<SafetyCommand>(),
        align_of::<SafetyCommand>(),
        layout!(SafetyCommand; version, action, reason, plan_valid, seq, stamp_ns, state_seq,
            path_id, human_seq, plan, t_wc, radii, min_clearance, flags, num_radii),
    );
    check(
        "StopPlan",
        type_name::<StopPlan>(),
        size_of::<StopPlan>(),
        align_of::<StopPlan>(),
        layout!(StopPlan; kind, reserved, t_star, gamma, gamma_dot, gamma_ddot, t_s, phase, jerk),
    );
    // The nested offsets stated in prose.
    let p = offset_of!(PathMessage, path);
    let t = offset_of!(PathMessage, timing);
    let nested = format!(
        "`path.n_segments` at {}, `path.breaks` at {}, `path.coeffs` at {}, \
         `timing.n_segments` at {}, `timing.breaks` at {} and `timing.coeffs` at {}",
        p + offset_of!(JointPath, n_segments),
        p + offset_of!(JointPath, breaks),
        p + offset_of!(JointPath, coeffs),
        t + offset_of!(TimingLaw, n_segments),
        t + offset_of!(TimingLaw, breaks),
        t + offset_of!(TimingLaw, coeffs),
    );
    let flat = DOC.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(&nested),
        "PathMessage prose must say: {nested}"
    );
    // The message type names are the ones iceoryx2 checks.
    assert_eq!(type_name::<RobotState>(), services::ROBOT_STATE_TYPE);
    assert_eq!(type_name::<PathMessage>(), services::PATH_TYPE);
    assert_eq!(type_name::<HumanState>(), services::HUMAN_TYPE);
    assert_eq!(type_name::<SafetyCommand>(), services::COMMAND_TYPE);
}

#[test]
fn the_documented_channels_are_the_constants() {
    let rows: Vec<Vec<&str>> = section("Names and the prefix rule")
        .into_iter()
        .filter(|l| l.starts_with("| `ssm/"))
        .map(cells)
        .collect();
    let want = [
        (
            services::ROBOT_STATE,
            services::ROBOT_STATE_TYPE,
            size_of::<RobotState>(),
        ),
        (
            services::PATH,
            services::PATH_TYPE,
            size_of::<PathMessage>(),
        ),
        (
            services::HUMAN,
            services::HUMAN_TYPE,
            size_of::<HumanState>(),
        ),
        (
            services::COMMAND,
            services::COMMAND_TYPE,
            size_of::<SafetyCommand>(),
        ),
    ];
    assert_eq!(rows.len(), want.len());
    for (row, (name, ty, size)) in rows.iter().zip(want) {
        assert!(row[0].starts_with(&format!("`{name}`")), "{row:?}");
        assert_eq!(unquote(row[2]), ty, "{row:?}");
        assert_eq!(row[3].parse::<usize>().unwrap(), size, "{row:?}");
    }

    // "created with" values: `N (`CONSTANT`)`.
    let c = services::CREATE;
    let constants = [
        ("MAX_PUBLISHERS", c.max_publishers.to_string()),
        ("ENABLE_SAFE_OVERFLOW", c.safe_overflow.to_string()),
        ("HISTORY_SIZE", c.history_size.to_string()),
        (
            "SUBSCRIBER_MAX_BUFFER_SIZE",
            c.subscriber_max_buffer_size.to_string(),
        ),
        ("MAX_SUBSCRIBERS", c.max_subscribers.to_string()),
        (
            "SUBSCRIBER_MAX_BORROWED_SAMPLES",
            c.subscriber_max_borrowed_samples.to_string(),
        ),
        ("MAX_NODES", c.max_nodes.to_string()),
        (
            "PUBLISHER_MAX_LOANED_SAMPLES",
            services::PUBLISHER_MAX_LOANED_SAMPLES.to_string(),
        ),
    ];
    let settings = section("Settings");
    for (name, value) in constants {
        let cell = format!("{value} (`{name}`)");
        assert!(
            settings
                .iter()
                .any(|l| l.starts_with('|') && cells(l).get(1) == Some(&cell.as_str())),
            "Settings must say `{cell}`"
        );
    }
    assert!(DOC.contains(&format!("`{}`", services::SERVICE_NODE_NAME)));
    assert_eq!(services::SUBSCRIBER_BUFFER_SIZE, 1);
}

fn near(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-11, "{a} vs {b}");
}

/// §7 of the document, number by number.
#[test]
fn the_worked_example_holds() {
    const DOF: usize = 7;
    let w = [[0.0; DOF], [0.4; DOF], [0.1; DOF]];
    let path = JointPath::rest_to_rest_with_hold(&w, 0.9).unwrap();
    assert_eq!(path.n_segments, 3);
    assert_eq!(&path.breaks[..4], &[0.0, 0.45, 0.9, 1.0]);
    let want = [
        [0.0, 0.0, 0.0, 4.0, -6.0, 2.4],
        [0.4, 0.0, 0.0, -3.0, 4.5, -1.8],
        [0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
    ];
    for (k, c) in want.iter().enumerate() {
        for j in 0..DOF {
            for n in 0..6 {
                near(path.coeffs[k][j][n], c[n]);
            }
        }
    }
    let law = TimingLaw::to_rest(100.0, 104.5, 105.5).unwrap();
    assert_eq!(law.n_segments, 2);
    assert_eq!(&law.breaks[..3], &[100.0, 104.5, 105.5]);
    for (got, c) in law.coeffs[..2].iter().zip([
        [0.0, 0.2, 0.0, 0.0, 0.0, 0.0],
        [0.9, 0.2, 0.0, -0.2, 0.1, 0.0],
    ]) {
        for n in 0..6 {
            near(got[n], c[n]);
        }
    }

    // The robot state stamped 102 750 000 000 ns.
    let stamp_ns: u64 = 102_750_000_000;
    let t = stamp_ns as f64 * 1e-9;
    let s = law.eval(t);
    near(s.gamma, 0.55);
    near(s.gamma_dot, 0.2);
    near(s.gamma_ddot, 0.0);
    let p = path.eval(s.gamma);
    near(p.q[0], 0.377076665143);
    near(p.dq[0], -0.597469897881);
    near(p.dq[0] * s.gamma_dot, -0.119493979576);
    // By hand, as the document evaluates it.
    let u: f64 = 0.1 / 0.45;
    near(
        p.q[0],
        0.4 - 3.0 * u.powi(3) + 4.5 * u.powi(4) - 1.8 * u.powi(5),
    );
    near(
        p.dq[0],
        (-9.0 * u * u + 18.0 * u.powi(3) - 9.0 * u.powi(4)) / 0.45,
    );

    // The stop plan of a check at t0 = t, t_r = 10 ms.
    let t_star = t + 0.010;
    let s = law.eval(t_star);
    near(s.gamma, 0.552);
    near(s.gamma_dot, 0.2);

    // The brake with D = 8, J = 800.
    let brake = StopPlan::brake(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, 8.0, 800.0).unwrap();
    assert_eq!(brake.kind, 1);
    assert_eq!(brake.validate(), Ok(()));
    for k in 0..3 {
        near(brake.phase[k], [0.01, 0.015, 0.01][k]);
        near(brake.jerk[k], [-800.0, 0.0, 800.0][k]);
    }
    near(brake.t_s, 0.035);
    let st = ssm_shm_types::brake::phase_states(
        brake.gamma,
        brake.gamma_dot,
        brake.gamma_ddot,
        &brake.phase,
        &brake.jerk,
    );
    for (got, want) in st[1..].iter().zip([
        (0.5538666667, 0.16, -8.0),
        (0.5553666667, 0.04, -8.0),
        (0.5555, 0.0, 0.0),
    ]) {
        assert!((got.0 - want.0).abs() < 1e-10, "{got:?}");
        near(got.1, want.1);
        assert!((got.2 - want.2).abs() < 1e-9, "{got:?}");
    }
    let hold = brake.eval(102.7775);
    assert!((hold.gamma - 0.5548416667).abs() < 1e-10, "{hold:?}");
    assert!((hold.gamma_dot - 0.1).abs() < 1e-9);
    assert!((hold.gamma_ddot + 8.0).abs() < 1e-9);
    assert_eq!(hold.gamma_dddot, 0.0);
    let rest = brake.eval(102.795);
    assert!((rest.gamma - 0.5555).abs() < 1e-12);
    assert_eq!((rest.gamma_dot, rest.gamma_ddot), (0.0, 0.0));
    // The quintic with the same peak deceleration 1.875 v₀/T = 8.
    let t_q: f64 = 1.875 * 0.2 / 8.0;
    assert!((t_q - 0.0469).abs() < 1e-4 && brake.t_s / t_q < 0.75 + 1e-3);

    let plan = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, 0.05);
    let mid = plan.eval(t_star + 0.025);
    assert!((mid.gamma_dot - 0.0625).abs() < 1e-9);
    assert!((mid.gamma - 0.5555625).abs() < 1e-11);
    assert!((mid.gamma_ddot + 6.0).abs() < 1e-8);
    assert!((mid.gamma_dddot - 240.0).abs() < 1e-6);
    let q = path.eval(mid.gamma);
    assert!((q.q[0] - 0.373621459695).abs() < 1e-11);
    assert!((q.dq[0] * mid.gamma_dot - -0.040299545528).abs() < 1e-9);
    let end = plan.eval(t_star + 0.05);
    near(end.gamma, 0.556);
    assert_eq!((end.gamma_dot, end.gamma_ddot), (0.0, 0.0));
    near(path.eval(end.gamma).q[0], 0.373338552267);

    // An own stop on the brake.
    let b = law.eval(105.0);
    near(b.gamma, 0.98125);
    near(b.gamma_dot, 0.1);
    near(b.gamma_ddot, -0.3);
    assert!((StopPlan::max_no_reversal_time(b.gamma_dot, b.gamma_ddot) - 4.0 / 3.0).abs() < 1e-12);
    let on_path = StopPlan::max_time_on_path(b.gamma, b.gamma_dot, b.gamma_ddot);
    assert!((on_path - 0.6069).abs() < 1e-4, "{on_path}");
    let t_s = StopPlan::longest_time(b.gamma, b.gamma_dot, b.gamma_ddot, 0.5);
    assert_eq!(t_s, 0.5);
    let own = StopPlan::new(105.0, b.gamma, b.gamma_dot, b.gamma_ddot, t_s);
    near(own.eval(106.0).gamma, 0.9975);
}
