//! The inverse table: the largest tool speed whose protective separation
//! distance stays within a given distance.

use super::axis_move::axis_move;
use super::separation::{Separation, separation};
use super::table::{level_speed, service_stop};
use ssm_core::RobotModel;
use ssm_core::config::CheckSettings;
use ssm_shm_types::MAX_DOF;

/// The distances of the inverse table, m.
pub const DISTANCES: [f64; 4] = [0.5, 1.0, 1.5, 2.0];

/// Speeds scanned, as shares of the joint's limit (`k / STEPS`).
pub const STEPS: usize = 20;

/// The largest speed for one distance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SpeedLimit {
    /// Joint (0-based).
    pub joint: usize,
    /// `S_p` must stay within this, m.
    pub distance: f64,
    /// The largest tool speed, m/s (interpolated between scanned speeds);
    /// `None` if even the slowest scanned speed needs more.
    pub tool_speed: Option<f64>,
    /// The joint speed giving it, rad/s.
    pub joint_speed: Option<f64>,
    /// The joint's limit caps it (every scanned speed fits).
    pub at_limit: bool,
}

/// The constant terms of `S_p`: intrusion `C`, `Z_d`, `Z_r`, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SeparationConstants {
    /// `C`, m.
    pub c: f64,
    /// `Z_d`, m.
    pub z_d: f64,
    /// `Z_r`, m.
    pub z_r: f64,
}

impl SeparationConstants {
    /// `S_p` of a stop of `t_s` s over which the tool travels `b` m, from
    /// `v_r` m/s, with the settings' `v_h` and `t_r`.
    pub fn of(&self, settings: &CheckSettings, t_s: f64, v_r: f64, b: f64) -> Separation {
        separation(
            settings.human_speed,
            settings.reaction_time,
            t_s,
            v_r,
            b,
            self.c,
            self.z_d,
            self.z_r,
        )
    }
}

/// `S_p` of joint `j` turning at `speed` through `pose` (lever `lever`):
/// the check's stop (unlimited budget where the check's runs out).
pub fn separation_at(
    model: &RobotModel,
    settings: &CheckSettings,
    pose: &[f64; MAX_DOF],
    j: usize,
    lever: f64,
    speed: f64,
    k: &SeparationConstants,
) -> Option<Separation> {
    let mv = axis_move(model, pose, j, 1.0, speed).ok()?;
    let (stop, _) = service_stop(model, settings, &mv);
    stop.outcome.verified.then(|| {
        k.of(
            settings,
            stop.outcome.t_s,
            speed * lever,
            stop.tool_distance,
        )
    })
}

/// For each of [`DISTANCES`], the largest tool speed of joint `j` through
/// `pose` whose `S_p` stays within it.
pub fn speed_limits(
    model: &RobotModel,
    settings: &CheckSettings,
    pose: &[f64; MAX_DOF],
    j: usize,
    lever: f64,
    k: &SeparationConstants,
) -> Vec<SpeedLimit> {
    let scan: Vec<(f64, Option<f64>)> = (1..=STEPS)
        .map(|i| {
            let v = level_speed(model, j, i as f64 / STEPS as f64);
            (
                v,
                separation_at(model, settings, pose, j, lever, v, k).map(|s| s.s_p),
            )
        })
        .collect();
    DISTANCES
        .iter()
        .map(|&d| {
            // The last scanned speed that fits before the first that does
            // not, interpolated between the two.
            let mut best: Option<f64> = None;
            let mut at_limit = true;
            let mut prev: Option<(f64, f64)> = None;
            for &(v, sp) in &scan {
                match sp {
                    Some(sp) if sp <= d => {
                        best = Some(v);
                        prev = Some((v, sp));
                    }
                    Some(sp) => {
                        if let Some((v0, s0)) = prev
                            && sp > s0
                        {
                            best = Some(v0 + (v - v0) * (d - s0) / (sp - s0));
                        }
                        at_limit = false;
                        break;
                    }
                    None => {
                        at_limit = false;
                        break;
                    }
                }
            }
            SpeedLimit {
                joint: j,
                distance: d,
                tool_speed: best.map(|v| v * lever),
                joint_speed: best,
                at_limit: at_limit && best.is_some(),
            }
        })
        .collect()
}
