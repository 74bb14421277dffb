//! Property-based fuzzing of the inputs of the safety check
//! (`ssm_core::check::check`): whatever the three messages hold, the
//! check returns a command and never panics; a command that lets the robot
//! continue comes only from inputs that pass validation; every rejection
//! is a stop whose reason is the one of the typed [`InputError`].
//!
//! Properties:
//! - `raw_bytes_*`: random bytes read as each message (all fields are
//!   `u32`/`u64`/`f64`, so every bit pattern is a valid value; the bytes
//!   fill the fields in declaration order, which is the `#[repr(C)]`
//!   layout: no implicit padding, checked below);
//! - `one_field_mutated_*`: one field of a valid input set set to a hostile
//!   value (NaN, ±∞, ±huge, 0, −0, off by one ulp, off by one, `u64::MAX`,
//!   random bits...), judged by the oracle (`common/oracle.rs`), written
//!   from the documented rules, independent of `validate_inputs`;
//! - `several_fields_mutated_*`: 2–8 such mutations at once;
//! - `sequences_*`: 2–12 checks on one workspace with fresh, repeated,
//!   older, stale, future-stamped, non-finite, restarted (sequence numbers
//!   from 1 again), stopping (on the controller's own stop) and missing
//!   messages, and a path message of another id.
//!
//! Every case also checks: the command agrees with an independent call of
//! `validate_inputs`; an accepted input set meets the documented rules
//! (written again in the oracle, not taken from `validate_inputs`); an
//! accepted command holds finite numbers (a NaN radius would read as "no
//! danger"), a rejected one claims no clearance (NaN). The reproducers of
//! the findings of the first big run are `fuzz_regressions.rs`.
//!
//! Cases per property: `SSM_FUZZ_CASES` (default 512; see docs/fuzzing.md
//! for the big run). `PROPTEST_RNG_SEED` fixes the seed. No failure files
//! are written.

#![allow(clippy::unwrap_used, clippy::panic)] // test code

#[path = "common/fuzz.rs"]
mod fuzz;
#[path = "common/oracle.rs"]
mod oracle;

use oracle::*;

#[test]
fn byte_readers_cover_every_byte_and_round_trip() {
    let fx = &*FIXTURE;
    for b in &fx.baselines {
        let s = &b.inputs;
        let rb = robot_to_bytes(&s.robot);
        let pb = path_to_bytes(&s.path);
        let hb = human_to_bytes(&s.human);
        assert_eq!(rb.len(), size_of::<RobotState>());
        assert_eq!(pb.len(), size_of::<PathMessage>());
        assert_eq!(hb.len(), size_of::<HumanState>());
        assert_eq!(robot_from_bytes(&rb), s.robot);
        assert_eq!(path_from_bytes(&pb), s.path);
        assert_eq!(human_from_bytes(&hb), s.human);
    }
}

#[test]
fn baselines_continue_and_are_deterministic() {
    let fx = &*FIXTURE;
    assert!(fx.baselines.len() >= 10);
    for b in &fx.baselines {
        assert!(
            b.cmd.action == Action::Continue as u32 || b.cmd.reason == Reason::RobotStopping as u32
        );
        assert_eq!(
            run_fresh(&fx.model, &fx.cfg, &b.inputs, b.now_ns, &b.stops),
            b.cmd
        );
    }
    // Both "moving" and "at rest" are covered.
    let reasons: Vec<u32> = fx.baselines.iter().map(|b| b.cmd.reason).collect();
    assert!(reasons.contains(&(Reason::RobotAtRest as u32)));
    assert!(reasons.contains(&(Reason::Clear as u32)));
}

/// Random bytes as robot state, path message and human sample.
#[test]
fn raw_bytes_never_panic_and_stop_unless_valid() {
    run_property("raw_bytes", raw_case(), |case| check_raw(&case));
}

/// One field of a valid input set set to a hostile value.
#[test]
fn s_19_one_field_mutated_gives_documented_verdict() {
    run_property("one_field", one_case(), |case| check_one(&case));
}

/// Several fields mutated at once: never a panic, a stop unless the
/// result is still acceptable.
#[test]
fn several_fields_mutated_never_continue_on_bad_input() {
    let strategy = (
        0..FIXTURE.baselines.len(),
        proptest::collection::vec(mutation(), 2..=8),
        any::<bool>(),
    );
    run_property(
        "several_fields",
        strategy,
        |(baseline, mutations, primed)| {
            let fx = &*FIXTURE;
            let b = &fx.baselines[baseline];
            let mut s = b.inputs;
            let mut now_ns = b.now_ns;
            for m in &mutations {
                apply(m, &mut s, &mut now_ns);
            }
            let mut ws = workspace(fx, b, primed);
            run_checked(fx, &mut ws, &inputs_of(&s, now_ns))?;
            Ok(())
        },
    );
}

/// The oracle is not vacuous: each verdict kind occurs for hand-picked
/// mutations, and a few are the documented reasons.
#[test]
fn oracle_examples() {
    let fx = &*FIXTURE;
    let b = &fx.baselines[0];
    let on = |b: &Baseline, primed: bool, field, float, int| {
        let m = Mutation { field, float, int };
        let mut s = b.inputs;
        let mut now = b.now_ns;
        apply(&m, &mut s, &mut now);
        expect(fx, field, b, &s, now, &workspace(fx, b, primed))
    };
    let one = |field, float, int| on(b, true, field, float, int);
    let nan = HostileF64::Special(f64::NAN);
    let zero = HostileInt::Delta(0);
    assert_eq!(
        one(Field::RobotQ(2), nan, zero),
        Expect::Reject(Reason::InvalidInput)
    );
    assert_eq!(
        one(Field::RobotSeq, nan, HostileInt::Delta(-1)),
        Expect::Reject(Reason::OutOfOrder)
    );
    // 6 ms older than the last accepted stamp: a reordering; with nothing
    // accepted yet, just stale.
    assert_eq!(
        one(Field::RobotStamp, nan, HostileInt::Delta(-6_000_000)),
        Expect::Reject(Reason::OutOfOrder)
    );
    let m = Mutation {
        field: Field::RobotStamp,
        float: nan,
        int: HostileInt::Delta(-6_000_000),
    };
    let (mut s, mut now) = (b.inputs, b.now_ns);
    apply(&m, &mut s, &mut now);
    assert_eq!(
        expect(fx, m.field, b, &s, now, &CheckWorkspace::new(&fx.cfg)),
        Expect::Reject(Reason::StaleInput)
    );
    // The robot state against what it claims.
    let invalid = Expect::Reject(Reason::InvalidInput);
    let set = |v: u64| HostileInt::Special(v);
    let by = |d: f64| HostileF64::Offset(d);
    assert_eq!(one(Field::RobotSeq, nan, set(0)), invalid);
    assert_eq!(one(Field::HumanSeq, nan, set(0)), invalid);
    assert_eq!(one(Field::RobotQd(3), by(0.1), zero), invalid);
    assert_eq!(one(Field::RobotGammaDot, by(1e-3), zero), invalid);
    assert_eq!(one(Field::RobotGamma, by(1e-3), zero), invalid);
    // Moving, reported stopped: no; stopping: the own stop engaged at the
    // stamp is the law there.
    assert_eq!(one(Field::RobotMode, nan, set(2)), invalid);
    assert_eq!(one(Field::RobotMode, nan, set(1)), Expect::Pass);
    // 15 mm on one joint: on the path (20 mm), but a jump from the same
    // state accepted at the same stamp (10 mm).
    assert_eq!(
        on(b, false, Field::RobotQ(1), by(0.015), zero),
        Expect::Pass
    );
    assert_eq!(on(b, true, Field::RobotQ(1), by(0.015), zero), invalid);
    // Stopping on its own stop, or on the commanded plan: reported as
    // following, no; on a service that never commanded that plan, no.
    let kind = |i: usize| RobotMode::from_u32(fx.baselines[i].inputs.robot.mode);
    let (own, commanded) = (8, 9);
    assert_eq!(kind(own), Some(RobotMode::Stopping));
    assert_eq!(kind(commanded), Some(RobotMode::Stopping));
    for i in [own, commanded] {
        assert_eq!(
            on(&fx.baselines[i], true, Field::RobotMode, nan, set(0)),
            invalid
        );
        assert_eq!(
            on(&fx.baselines[i], true, Field::RobotMode, nan, set(2)),
            invalid
        );
    }
    let c = &fx.baselines[commanded];
    let nothing = CommandedStops::new();
    assert_eq!(
        robot_rules(
            fx,
            &c.inputs.robot,
            &c.inputs.path,
            c.now_ns,
            None,
            &nothing
        ),
        invalid
    );
    assert_eq!(
        robot_rules(
            fx,
            &c.inputs.robot,
            &c.inputs.path,
            c.now_ns,
            None,
            &c.stops
        ),
        Expect::Pass
    );
    assert_eq!(
        one(Field::PathId, nan, HostileInt::Special(u64::MAX)),
        Expect::Reject(Reason::UnknownPath)
    );
    assert_eq!(
        one(Field::HumanVersion, nan, HostileInt::Special(0)),
        Expect::Reject(Reason::WrongVersion)
    );
    assert_eq!(one(Field::PathCoeff(15, 0, 0), nan, zero), Expect::Same);
    assert_eq!(
        one(Field::CapsuleRadius(0), HostileF64::Special(0.5), zero),
        Expect::Pass
    );
    for (field, float, int) in [
        (Field::RobotQ(2), nan, zero),
        (Field::RobotSeq, nan, HostileInt::Delta(-1)),
        (Field::PathCoeff(15, 0, 0), nan, zero),
        (Field::HumanCount, nan, HostileInt::Special(17)),
        (Field::RobotSeq, nan, HostileInt::Special(0)),
        (Field::HumanSeq, nan, HostileInt::Special(0)),
        (Field::RobotQd(3), HostileF64::Offset(0.1), zero),
        (Field::RobotGammaDot, HostileF64::Offset(1e-3), zero),
        (Field::RobotQ(1), HostileF64::Offset(0.015), zero),
        (Field::RobotMode, nan, HostileInt::Special(2)),
    ] {
        let case = OneCase {
            baseline: 0,
            mutation: Mutation { field, float, int },
            primed: true,
        };
        check_one(&case).unwrap();
    }
    // The stopping baselines, reported in the other modes, or a hair off.
    for baseline in [own, commanded] {
        for (field, float, int) in [
            (Field::RobotMode, nan, HostileInt::Special(0)),
            (Field::RobotMode, nan, HostileInt::Special(2)),
            (Field::RobotGamma, HostileF64::Offset(1e-7), zero),
            (Field::RobotGamma, HostileF64::Offset(1e-3), zero),
            (Field::RobotStamp, nan, HostileInt::Delta(1)),
            (Field::RobotStamp, nan, HostileInt::Delta(999_999)),
        ] {
            for primed in [false, true] {
                let case = OneCase {
                    baseline,
                    mutation: Mutation { field, float, int },
                    primed,
                };
                check_one(&case).unwrap();
            }
        }
    }
}

/// Fresh, repeated, older, stale, future-stamped, non-finite, restarted
/// and missing messages over several checks on one workspace.
#[test]
fn sequences_stop_whenever_a_rejected_input_is_used() {
    let strategy = (
        0..2usize,
        prop_oneof![3 => 99.5f64..110.5, 1 => Just(100.0)],
        proptest::collection::vec(step(), 2..=12),
    );
    run_property("sequences", strategy, |(task, t_start, steps)| {
        check_sequence(task, t_start, &steps)
    });
}

/// The typed error of a rejection is the one `validate_inputs` names; a
/// quick hand check that the [`InputError`] → reason map is the documented
/// one for the classes the properties rely on.
#[test]
fn reason_classes() {
    use ssm_core::check::Source;
    assert_eq!(
        InputError::Missing(Source::Human).reason(),
        Reason::StaleInput
    );
    assert_eq!(
        InputError::Stale(Source::Robot).reason(),
        Reason::StaleInput
    );
    assert_eq!(
        InputError::FromFuture(Source::Robot).reason(),
        Reason::InvalidInput
    );
    assert_eq!(
        InputError::OutOfOrder(Source::Human).reason(),
        Reason::OutOfOrder
    );
    assert_eq!(
        InputError::WrongVersion(Source::Path).reason(),
        Reason::WrongVersion
    );
    assert_eq!(InputError::UnknownPath.reason(), Reason::UnknownPath);
    assert_eq!(InputError::BadMode.reason(), Reason::InvalidInput);
    assert_eq!(InputError::OffPath.reason(), Reason::InvalidInput);
    assert_eq!(
        InputError::ZeroSeq(Source::Robot).reason(),
        Reason::InvalidInput
    );
    for c in Check::ALL {
        assert_eq!(InputError::Inconsistent(c).reason(), Reason::InvalidInput);
    }
}
