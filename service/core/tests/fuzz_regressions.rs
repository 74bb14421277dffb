//! Reproducers of the findings of the first big run of the input fuzzing
//! (docs/fuzzing.md, "Findings"): each failed on the code as found
//! (commit bb4d4d7) and guards its fix. The fixture and the oracle are
//! `common/oracle.rs`; the properties are `fuzz_properties.rs`.

#![allow(clippy::unwrap_used, clippy::panic)] // test code

#[path = "common/fuzz.rs"]
mod fuzz;
#[path = "common/oracle.rs"]
mod oracle;

use oracle::*;

/// Bug A: a timing law with finite coefficients whose values overflow is
/// accepted, and the check continues with NaN safety zones even with a
/// human at the hand.
#[test]
fn finding_a_overflowing_timing_law_continues_with_a_human_at_the_hand() {
    let fx = &*FIXTURE;
    let b = &fx.baselines[0]; // reference task, t0 = 100.9 s, moving
    let mut s = b.inputs;
    human_at_hand(fx, &mut s);
    // The unmutated inputs with the human at the hand: a danger stop.
    let cmd = run_fresh(&fx.model, &fx.cfg, &s, b.now_ns, &b.stops);
    assert_eq!(cmd.reason, Reason::Danger as u32, "{cmd:?}");
    // γ(τ) = 0.1 τ + 1e308 τ²: every coefficient finite, but γ and γ̇ are
    // +∞ from τ ≈ 1e-154 s on; the on-law tolerance 1e-6 + 1e-3 |γ̇| is +∞.
    s.path.timing.coeffs[0][2] = 1e308;
    let cmd = run_fresh(&fx.model, &fx.cfg, &s, b.now_ns, &b.stops);
    // Found: action Continue (0), reason verification_fallback (v2), radii NaN,
    // min_clearance f64::MAX. Now: the law is rejected (a term beyond
    // MAX_TERM over its segment).
    assert_eq!(cmd.action, Action::Stop as u32, "{cmd:?}");
    assert_eq!(cmd.reason, Reason::InvalidInput as u32, "{cmd:?}");
}

/// Bug B: a restarted controller's first sample (sequence number back,
/// stamp newer) that is rejected for another reason (here: no human
/// sample) still clears the last accepted sequence number; the next
/// replayed older sample is then accepted.
#[test]
fn finding_b_rejected_restart_sample_lets_a_replay_through() {
    let fx = &*FIXTURE;
    let task = &fx.tasks[0];
    let at = |t: f64, seq: u64| scenario_inputs(task, &far_human(), t, seq, PATH_ID);
    let mut ws = CheckWorkspace::new(&fx.cfg);
    // 1. Seq 1000 stamped 100.900 s: accepted.
    let good = at(100.9, 1000);
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&good, s_to_ns(100.9)),
    );
    assert_eq!(cmd.action, Action::Continue as u32);
    // 2. Seq 1 stamped 100.901 s (a restart), no human sample: rejected.
    let restart = at(100.901, 1);
    let inp = CheckInputs {
        now_ns: s_to_ns(100.901),
        robot: Some(&restart.robot),
        path: Some(&restart.path),
        human: None,
    };
    let cmd = check(&fx.model, &fx.cfg, &mut ws, &inp);
    assert_eq!(cmd.reason, Reason::StaleInput as u32);
    // 3. Seq 999 stamped 100.899 s (older than the last accepted sample in
    //    both sequence number and stamp), human fresh: must be out of order.
    let mut replay = at(100.902, 1001);
    replay.robot = at(100.899, 999).robot;
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&replay, s_to_ns(100.902)),
    );
    // Found: Continue (reason clear).
    assert_eq!(cmd.reason, Reason::OutOfOrder as u32, "{cmd:?}");
}

/// Finding C: after an accepted restart, a delayed sample of the old
/// session (higher sequence number, stamp older than the last accepted
/// one) is accepted: the state goes back in time although the
/// workspace's rule says a reordered sample "has a stamp no newer than
/// the last accepted one".
#[test]
fn finding_c_old_session_straggler_is_accepted_after_a_restart() {
    let fx = &*FIXTURE;
    let task = &fx.tasks[0];
    let at = |t: f64, seq: u64| scenario_inputs(task, &far_human(), t, seq, PATH_ID);
    let mut ws = CheckWorkspace::new(&fx.cfg);
    let old = at(100.9, 1000);
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&old, s_to_ns(100.9)),
    );
    assert_eq!(cmd.action, Action::Continue as u32);
    let mut restart = at(100.902, 1);
    restart.human.seq = 1001; // only the controller restarted
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&restart, s_to_ns(100.902)),
    );
    assert_eq!(cmd.action, Action::Continue as u32, "{:?}", ws.report);
    assert_eq!(ws.sessions, 1);
    // Old session, seq 1001 stamped 100.901 s < 100.902 s (last accepted).
    let mut straggler = at(100.903, 1002);
    straggler.robot = at(100.901, 1001).robot;
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&straggler, s_to_ns(100.903)),
    );
    // Found: Continue (reason clear).
    assert_eq!(cmd.reason, Reason::OutOfOrder as u32, "{cmd:?}");
}
