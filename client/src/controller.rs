//! The controller's side of the contract, as a pure state machine shared
//! by the simulator and the mock controller: follow the timing law,
//! execute a commanded stop plan exactly as verified (the shared stop law
//! from its `t*`), rest, restart on *continue*, and stop when commands
//! stop arriving (watchdog) or arrive after their `t*`.
//!
//! Watchdog deadline: a command's verified plan covers the robot until its
//! `t*` (a stop engaged then is what the check verified), so without a
//! newer command by the last plan's `t*` the controller stops: on that
//! plan, when it was the verified plan of a *continue* for the published
//! path (the stop the command's zones describe; [`ControllerCore::watchdog_verified`]
//! counts these), else on its own with `t_wc`. After a command without a
//! plan (at rest, bad input) the deadline is the receive time plus the
//! watchdog timeout, and the stop is the own one; a plan for another path
//! id (answering a state sent before a path switch) does not move the
//! deadline.
//!
//! Policy (our choice): a stop command while following schedules its plan
//! and a later *continue* does not cancel it; commands are ignored while
//! stopping; at rest the caller publishes a restart law (see
//! [`restart_law`](crate::restart_law)) with
//! [`ControllerCore::publish`], and the controller commits to it when a
//! command answering that law's id says *continue*.

use ssm_shm_types::{
    Action, FLAG_FALLBACK, RobotMode, SafetyCommand, StopPlan, TimingLaw, TimingPoint,
};

/// What the controller is doing: the wire's [`RobotMode`] words, with
/// following split into the task's own law and a restart law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Following the task's nominal law ([`RobotMode::Following`]).
    Following,
    /// Executing a stop ([`RobotMode::Stopping`]).
    Stopping,
    /// At rest after a stop ([`RobotMode::Stopped`]).
    Stopped,
    /// Following a restart law ([`RobotMode::Following`]).
    Restarting,
}

impl Phase {
    /// The mode reported in the robot state.
    pub fn mode(self) -> RobotMode {
        match self {
            Phase::Following | Phase::Restarting => RobotMode::Following,
            Phase::Stopping => RobotMode::Stopping,
            Phase::Stopped => RobotMode::Stopped,
        }
    }
}

/// Result of one controller tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// The timing state to execute now.
    pub point: TimingPoint,
    /// Phase after the tick.
    pub phase: Phase,
    /// A stop engaged at this tick.
    pub engaged: Option<StopPlan>,
    /// The path end was reached while following.
    pub finished: bool,
}

/// The controller state machine.
#[derive(Debug, Clone)]
pub struct ControllerCore {
    phase: Phase,
    law: TimingLaw,
    plan: StopPlan,
    rest_gamma: f64,
    pending: Option<StopPlan>,
    published: TimingLaw,
    published_id: u64,
    /// The published law is the hold law of [`Phase::Stopped`], not one to
    /// restart on.
    published_hold: bool,
    t_wc: f64,
    watchdog_timeout: f64,
    deadline: f64,
    /// The verified plan of the last *continue* for the published path,
    /// whose `t*` is the deadline: the stop on silence.
    covering: Option<StopPlan>,
    /// Stops because no command arrived in time (the watchdog).
    pub watchdog_stops: u32,
    /// Of [`watchdog_stops`](Self::watchdog_stops), those that executed the
    /// last *continue*'s verified plan (the others: the own `t_wc` stop).
    pub watchdog_verified: u32,
    /// Own stops on a stop command without a usable plan (no plan, a plan
    /// for another path id, or one that arrived after its `t*`).
    pub unplanned_stops: u32,
    /// Why the last own stop was taken.
    pub last_own_stop: Option<OwnStop>,
}

/// Why the controller stopped on its own (with `t_wc`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OwnStop {
    /// No command within the watchdog timeout.
    Watchdog,
    /// A stop command without a plan; its reason (wire value).
    NoPlan(u32),
    /// A stop plan for a path id other than the one published.
    OtherPath,
    /// A stop plan whose `t*` had passed on arrival.
    Late,
    /// A stop plan that cannot be executed (`StopPlan::validate`: an
    /// unknown law, a NaN, phases that do not add up).
    BadPlan,
}

impl ControllerCore {
    /// Start following `law` (published with `id`) at time `t`; stop on
    /// one's own with `t_wc` if no command arrives by the last plan's `t*`
    /// (or for `watchdog_timeout` s after a command without a plan). From
    /// the first command on, `t_wc` is the service's (every command carries
    /// it): the own stop is the one the service recognises.
    pub fn new(law: TimingLaw, id: u64, t: f64, t_wc: f64, watchdog_timeout: f64) -> Self {
        Self {
            phase: Phase::Following,
            law,
            plan: StopPlan::default(),
            rest_gamma: 0.0,
            pending: None,
            published: law,
            published_id: id,
            published_hold: false,
            t_wc,
            watchdog_timeout,
            deadline: t + watchdog_timeout,
            covering: None,
            watchdog_stops: 0,
            watchdog_verified: 0,
            unplanned_stops: 0,
            last_own_stop: None,
        }
    }

    /// Current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The published law and its id.
    pub fn published(&self) -> (&TimingLaw, u64) {
        (&self.published, self.published_id)
    }

    /// The published law is the hold law of [`Phase::Stopped`] (none to
    /// restart on has been published since the robot came to rest).
    pub fn holding(&self) -> bool {
        self.published_hold
    }

    /// The `t_wc` of the own stop: the last command's (the constructor's
    /// before any command).
    pub fn t_wc(&self) -> f64 {
        self.t_wc
    }

    /// γ at rest (meaningful in [`Phase::Stopped`]).
    pub fn rest_gamma(&self) -> f64 {
        self.rest_gamma
    }

    /// Publish a new law (at rest: the restart law); returns its id.
    pub fn publish(&mut self, law: TimingLaw) -> u64 {
        self.published = law;
        self.published_hold = false;
        self.published_id += 1;
        self.published_id
    }

    /// The stop a controller takes on its own at `t` on `law`: from the
    /// law's state at `t`, `t_wc` long, or shorter where that would
    /// reverse or run past the end of the path
    /// ([`StopPlan::longest_time`]). The service recognises a robot state
    /// on such a stop (contract: `docs/contract.md`).
    pub fn own_stop_plan(law: &TimingLaw, t: f64, t_wc: f64) -> StopPlan {
        ssm_shm_types::own_stop_plan(law, t, t_wc)
    }

    /// The timing state a stop `plan` puts the robot in at `t`: the
    /// plan's, except that a stop reaching the end of the path rests there
    /// (`γ = 1`, at rest). What [`Self::tick`] executes while stopping, and
    /// what the service expects of a stopping robot.
    pub fn stop_point(plan: &StopPlan, t: f64) -> TimingPoint {
        ssm_shm_types::stop_point(plan, t)
    }

    fn own_stop(&mut self, t: f64, why: OwnStop) {
        if self.pending.is_none() && matches!(self.phase, Phase::Following | Phase::Restarting) {
            // Silence after a continue: its verified plan engages at its t*
            // (the first tick after it, as a commanded stop does), the stop
            // that command's zones describe, not the longer own stop.
            if why == OwnStop::Watchdog
                && let Some(p) = self.covering.take()
            {
                self.pending = Some(p);
                self.watchdog_stops += 1;
                self.watchdog_verified += 1;
                self.last_own_stop = Some(why);
                return;
            }
            let plan = Self::own_stop_plan(&self.law, t, self.t_wc);
            // At rest already (or at the end): nothing to stop.
            self.pending = Some(if plan.t_s > 0.0 {
                plan
            } else {
                StopPlan::new(t, plan.gamma, 0.0, 0.0, 1e-3)
            });
            match why {
                OwnStop::Watchdog => self.watchdog_stops += 1,
                _ => self.unplanned_stops += 1,
            }
            self.last_own_stop = Some(why);
        }
    }

    /// Advance to time `t` (call once per controller period).
    pub fn tick(&mut self, t: f64) -> Tick {
        if t > self.deadline {
            self.own_stop(t, OwnStop::Watchdog);
        }
        let mut engaged = None;
        if matches!(self.phase, Phase::Following | Phase::Restarting)
            && let Some(p) = self.pending
            && t >= p.t_star - 1e-12
        {
            self.phase = Phase::Stopping;
            self.plan = p;
            self.pending = None;
            engaged = Some(p);
        }
        let point = match self.phase {
            Phase::Following | Phase::Restarting => self.law.eval(t),
            // A stop engaged just before the end of the path would carry γ
            // past 1, where the path ends (and holds its last point): the
            // robot is at the end, at rest.
            Phase::Stopping => Self::stop_point(&self.plan, t),
            Phase::Stopped => TimingPoint {
                gamma: self.rest_gamma,
                ..Default::default()
            },
        };
        let phase = self.phase;
        if self.phase == Phase::Stopping && t >= self.plan.t_star + self.plan.t_s {
            self.phase = Phase::Stopped;
            self.rest_gamma = point.gamma;
            // At rest the published law must hold where the robot stands
            // (the service checks it); the caller replaces it by a restart
            // law with `publish`.
            if let Ok(hold) = TimingLaw::hold(t, point.gamma) {
                self.publish(hold);
                self.published_hold = true;
            }
        }
        // The task is done when γ reaches 1, also by a stop that ended there.
        let finished = point.gamma >= 1.0 - 1e-12
            && (matches!(phase, Phase::Following | Phase::Restarting)
                || self.phase == Phase::Stopped);
        Tick {
            point,
            phase,
            engaged,
            finished,
        }
    }

    /// Handle a command received at time `t`.
    pub fn on_command(&mut self, cmd: &SafetyCommand, t: f64) {
        // The own stop is the service's: its t_wc (contract §9).
        if cmd.t_wc.is_finite() && cmd.t_wc > 0.0 {
            self.t_wc = cmd.t_wc;
        }
        if cmd.plan_valid != 1 {
            self.deadline = t + self.watchdog_timeout;
            self.covering = None;
        } else if cmd.path_id == self.published_id && cmd.plan.t_star.is_finite() {
            self.deadline = cmd.plan.t_star;
            // Only a plan verified in its check covers the robot: not the
            // fallback (flagged) nor one that cannot be executed.
            self.covering = (cmd.action == Action::Continue as u32
                && cmd.flags & FLAG_FALLBACK == 0
                && cmd.plan.validate().is_ok())
            .then_some(cmd.plan);
        }
        // A plan for another path (the previous one, answering a state
        // sent before the switch) covers nothing of the new one: the
        // deadline stays.
        let stop = cmd.action == Action::Stop as u32;
        match self.phase {
            Phase::Following | Phase::Restarting if stop && self.pending.is_none() => {
                let why = if cmd.plan_valid != 1 {
                    Some(OwnStop::NoPlan(cmd.reason))
                } else if cmd.plan.validate().is_err() {
                    Some(OwnStop::BadPlan)
                } else if cmd.path_id != self.published_id {
                    Some(OwnStop::OtherPath)
                } else if cmd.plan.t_star < t - 1e-9 {
                    Some(OwnStop::Late)
                } else {
                    None
                };
                match why {
                    None => self.pending = Some(cmd.plan),
                    // No usable plan: own stop now.
                    Some(why) => self.own_stop(t, why),
                }
            }
            // Commit only while the law still holds the robot where it
            // rests: a continue that arrives after the law's ramp began
            // would ask for a jump in speed the robot cannot follow.
            Phase::Stopped
                if !stop
                    && cmd.path_id == self.published_id
                    && !self.published_hold
                    && self.published.eval(t).gamma_dot <= 0.0 =>
            {
                self.law = self.published;
                self.phase = Phase::Restarting;
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rate 0.1/s from `t0` (to rest by `t0 + 10.05`).
    fn cruise(t0: f64) -> TimingLaw {
        TimingLaw::to_rest(t0, t0 + 9.95, t0 + 10.05).unwrap()
    }

    fn stop_cmd(plan: StopPlan, id: u64) -> SafetyCommand {
        SafetyCommand {
            action: Action::Stop as u32,
            plan_valid: 1,
            path_id: id,
            plan,
            ..Default::default()
        }
    }

    #[test]
    fn s_12_executes_the_commanded_plan_exactly() {
        let law = cruise(0.0);
        let mut sut = ControllerCore::new(law, 1, 1.0, 0.5, 0.05);
        let s = law.eval(1.01);
        let plan = StopPlan::new(1.01, s.gamma, s.gamma_dot, s.gamma_ddot, 0.1);
        assert_eq!(sut.tick(1.0).phase, Phase::Following);
        sut.on_command(&stop_cmd(plan, 1), 1.0);
        let tk = sut.tick(1.011);
        assert_eq!(tk.phase, Phase::Stopping);
        assert_eq!(tk.point, plan.eval(1.011));
        sut.on_command(&SafetyCommand::default(), 1.05); // continue: ignored while stopping
        for k in 0..200 {
            sut.on_command(&stop_cmd(plan, 1), 1.012 + k as f64 * 0.001);
            sut.tick(1.012 + k as f64 * 0.001);
        }
        assert_eq!(sut.phase(), Phase::Stopped);
        assert!((sut.rest_gamma() - (plan.gamma + plan.distance())).abs() < 1e-12);
        // At rest it publishes a law that holds where it stands, and a
        // continue for that law is not a restart.
        let (hold, hold_id) = sut.published();
        let h = hold.eval(1.25);
        assert_eq!((h.gamma, h.gamma_dot), (sut.rest_gamma(), 0.0));
        assert_eq!(hold_id, 2);
        sut.on_command(
            &SafetyCommand {
                path_id: hold_id,
                ..Default::default()
            },
            1.25,
        );
        assert_eq!(sut.phase(), Phase::Stopped);
        let id = sut.publish(cruise(2.0));
        sut.on_command(
            &SafetyCommand {
                path_id: id,
                ..Default::default()
            },
            1.3,
        );
        assert_eq!(sut.phase(), Phase::Restarting);
        assert_eq!(sut.watchdog_stops, 0);
    }

    #[test]
    fn s_16_continue_after_ramp_began_is_no_restart() {
        let law = cruise(0.0);
        let mut sut = ControllerCore::new(law, 1, 1.0, 0.5, 0.05);
        let s = law.eval(1.0);
        let plan = StopPlan::new(1.0, s.gamma, s.gamma_dot, s.gamma_ddot, 0.1);
        sut.on_command(&stop_cmd(plan, 1), 1.0);
        for k in 0..150 {
            sut.tick(1.0 + k as f64 * 0.001);
        }
        assert_eq!(sut.phase(), Phase::Stopped);
        let go = |id| SafetyCommand {
            path_id: id,
            ..Default::default()
        };
        // Ramp at 1.2, continue at 1.25: committing would jump in speed.
        let late = sut.publish(cruise(1.2));
        sut.on_command(&go(late), 1.25);
        assert_eq!(sut.phase(), Phase::Stopped);
        assert!(!sut.holding());
        // The same law re-timed ahead, answered in time: a restart.
        let id = sut.publish(cruise(1.3));
        sut.on_command(&go(late), 1.26); // names the old law: ignored
        assert_eq!(sut.phase(), Phase::Stopped);
        sut.on_command(&go(id), 1.27);
        assert_eq!(sut.phase(), Phase::Restarting);
    }

    #[test]
    fn a_stop_past_the_end_of_the_path_rests_at_the_end_and_finishes() {
        // A constant rate to the very end (a law the service rejects; the
        // controller still never leaves the path).
        let mut law = TimingLaw {
            n_segments: 1,
            ..Default::default()
        };
        law.breaks[1] = 10.0;
        law.coeffs[0][1] = 0.1;
        let mut sut = ControllerCore::new(law, 1, 9.9, 0.5, 1.0);
        let s = law.eval(9.99);
        // γ* = 0.999 at 0.1/s, 30 ms: the stop would end at γ ≈ 1.0005.
        let plan = StopPlan::new(9.99, s.gamma, s.gamma_dot, s.gamma_ddot, 0.03);
        assert!(plan.gamma + plan.distance() > 1.0);
        sut.on_command(&stop_cmd(plan, 1), 9.98);
        let mut last = None;
        for k in 0..60 {
            let tk = sut.tick(9.99 + k as f64 * 0.001);
            assert!(tk.point.gamma <= 1.0 && tk.point.gamma_dot >= 0.0, "{tk:?}");
            last = Some(tk);
        }
        assert_eq!(sut.phase(), Phase::Stopped);
        assert_eq!(sut.rest_gamma(), 1.0);
        assert!(last.is_some_and(|t| t.finished));
    }

    #[test]
    fn s_13_silence_stops_on_last_verified_plan_else_t_wc() {
        let law = cruise(0.0);
        let mut sut = ControllerCore::new(law, 1, 0.0, 0.3, 0.02);
        sut.tick(0.01);
        let tk = sut.tick(0.03); // 30 ms without a command > 20 ms timeout
        assert_eq!(tk.phase, Phase::Stopping);
        assert_eq!(tk.engaged.map(|p| p.t_s), Some(0.3));
        assert_eq!(sut.watchdog_stops, 1);

        // A continue with a verified plan covers the robot until its t*
        // (10 ms ahead), even with a 1 s timeout; a newer one extends it.
        let mut cover = ControllerCore::new(law, 1, 0.0, 0.3, 1.0);
        let cont = |t_star: f64| {
            let s = law.eval(t_star);
            SafetyCommand {
                action: Action::Continue as u32,
                plan_valid: 1,
                path_id: 1,
                plan: StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, 0.1),
                ..Default::default()
            }
        };
        cover.on_command(&cont(0.110), 0.100);
        assert!(cover.tick(0.105).engaged.is_none());
        cover.on_command(&cont(0.115), 0.105);
        assert!(cover.tick(0.112).engaged.is_none(), "extended to 0.115");
        let mut other_path = cont(0.130);
        other_path.path_id = 7;
        cover.on_command(&other_path, 0.113);
        // Silence past that t*: the last continue's verified plan engages
        // (the stop its zones describe), not the own t_wc stop.
        let tk = cover.tick(0.116);
        assert_eq!(tk.engaged, Some(cont(0.115).plan));
        assert_eq!(cover.last_own_stop, Some(OwnStop::Watchdog));
        assert_eq!((cover.watchdog_stops, cover.watchdog_verified), (1, 1));
        assert_eq!(
            tk.point,
            ControllerCore::stop_point(&cont(0.115).plan, 0.116),
            "on the plan from its t*"
        );
        // A fallback plan (flagged, never verified) covers nothing: own stop.
        let mut flagged = ControllerCore::new(law, 1, 0.0, 0.3, 1.0);
        let mut fallback = cont(0.110);
        fallback.flags = FLAG_FALLBACK;
        flagged.on_command(&fallback, 0.100);
        let tk = flagged.tick(0.111);
        assert_eq!(tk.engaged.map(|p| p.t_s), Some(0.3));
        assert_eq!((flagged.watchdog_stops, flagged.watchdog_verified), (1, 0));

        let mut late = ControllerCore::new(law, 1, 0.0, 0.3, 1.0);
        let s = law.eval(0.5);
        let plan = StopPlan::new(0.5, s.gamma, s.gamma_dot, s.gamma_ddot, 0.1);
        late.on_command(&stop_cmd(plan, 1), 0.6); // after its t*
        assert_eq!(late.tick(0.6).engaged.map(|p| p.t_s), Some(0.3));
        assert_eq!((late.watchdog_stops, late.unplanned_stops), (0, 1));
        assert_eq!(late.last_own_stop, Some(OwnStop::Late));

        let mut other = ControllerCore::new(law, 2, 0.0, 0.3, 1.0);
        let plan = StopPlan::new(0.7, s.gamma, s.gamma_dot, s.gamma_ddot, 0.1);
        other.on_command(&stop_cmd(plan, 1), 0.6); // for path 1, following 2
        assert_eq!(other.last_own_stop, Some(OwnStop::OtherPath));
        let mut none = ControllerCore::new(law, 1, 0.0, 0.3, 1.0);
        let no_plan = SafetyCommand {
            action: Action::Stop as u32,
            reason: 4,
            ..Default::default()
        };
        none.on_command(&no_plan, 0.6);
        assert_eq!(none.last_own_stop, Some(OwnStop::NoPlan(4)));
        assert_eq!(none.tick(0.6).engaged.map(|p| p.t_s), Some(0.3));
    }
}
