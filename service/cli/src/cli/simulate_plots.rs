//! Figures of `ssm simulate`.

use anyhow::Context;
use ssm_core::RobotModel;
use ssm_core::config::ServiceConfig;
use ssm_core::dynamics::{DynamicsWorkspace, inverse_dynamics, robust_torque_bounds};
use ssm_lab::report::{
    BoxPanel, SeriesPanel, TrajectoryFigure, box_plot_with_line, box_plots_grid, trajectory_figure,
};
use ssm_lab::sim::experiments::{RobustnessCase, SWEEP_BOUNDS, SweepRun, run_scenario};
use ssm_lab::sim::{SimOptions, simulate};
use ssm_testkit::scenario::Spread;
use std::path::Path;

/// Box plot of the robustness cases, with the limit (ratio 1) drawn.
pub fn robustness_plot(
    out: &Path,
    cases: &[RobustnessCase],
    param_sets: usize,
    limits: &str,
) -> anyhow::Result<()> {
    let groups: Vec<(String, Vec<f64>)> = cases
        .iter()
        .map(|c| {
            (
                format!("{} ({} runs)", c.name, c.sims),
                c.max_torque_ratios.clone(),
            )
        })
        .collect();
    let path = out.join("max_torque_ratio.png");
    box_plot_with_line(
        &path,
        &format!(
            "Largest |torque| / limit per run: {param_sets} parameter sets, limits \"{limits}\""
        ),
        "max |tau_i| / tau_max,i (joints, time, parameter sets)",
        &groups,
        Some((1.0, "torque limit (ratio 1)")),
    )
    .with_context(|| format!("writing {}", path.display()))
}

fn by_bound(runs: &[SweepRun], f: impl Fn(&SweepRun) -> f64) -> Vec<(String, Vec<f64>)> {
    SWEEP_BOUNDS
        .iter()
        .map(|b| {
            let v = runs
                .iter()
                .filter(|r| r.payload_bound_kg == *b)
                .map(&f)
                .filter(|x| x.is_finite())
                .collect();
            (format!("{b:.2}"), v)
        })
        .collect()
}

/// Box plots of the sweep (`payload_sweep.png`), of the time lost to
/// stops (`time_stopped.png`) and the example trajectory.
pub fn sweep_plots(
    out: &Path,
    runs: &[SweepRun],
    model: &RobotModel,
    cfg: &ServiceConfig,
    spread: Spread,
    seed: u64,
) -> anyhow::Result<()> {
    let mut panels = vec![BoxPanel {
        title: "stop time vs payload bound [kg]".into(),
        y_label: "mean t_s [ms]".into(),
        groups: by_bound(runs, |r| 1e3 * r.mean_stop_time_s),
    }];
    // One panel per zone (robot capsule), at most four (the Panda's).
    let zones = runs
        .iter()
        .map(|r| r.mean_radius_m.len())
        .max()
        .unwrap_or(0);
    for k in 0..zones.min(4) {
        panels.push(BoxPanel {
            title: format!("zone {} radius vs payload bound [kg]", k + 1),
            y_label: format!("mean r_SZ,{} [m]", k + 1),
            groups: by_bound(runs, |r| {
                r.mean_radius_m.get(k).copied().unwrap_or(f64::NAN)
            }),
        });
    }
    panels.push(BoxPanel {
        title: "task time vs payload bound [kg]".into(),
        y_label: "task time [s]".into(),
        groups: by_bound(runs, |r| r.task_time_s),
    });
    panels.push(BoxPanel {
        title: "stops vs payload bound [kg]".into(),
        y_label: "stops per run".into(),
        groups: by_bound(runs, |r| f64::from(r.stops)),
    });
    panels.push(time_panel(runs, "stopping, at rest or restarting", |r| {
        r.interrupted_fraction
    }));
    let path = out.join("payload_sweep.png");
    box_plots_grid(&path, "Payload sweep: per-run metrics", &panels)
        .with_context(|| format!("writing {}", path.display()))?;
    let path = out.join("time_stopped.png");
    box_plots_grid(
        &path,
        "Payload sweep: share of the task time lost to stops, per run",
        &[
            time_panel(runs, "stopping (stop plans)", |r| r.stopping_fraction),
            time_panel(runs, "at rest", |r| r.rest_fraction),
            time_panel(runs, "restarting (restart ramps)", |r| {
                r.restarting_fraction
            }),
            time_panel(runs, "all three", |r| r.interrupted_fraction),
        ],
    )
    .with_context(|| format!("writing {}", path.display()))?;
    example_trajectory(out, model, cfg, spread, seed)
}

/// A panel of a fraction of the task time, in %, against the bound.
fn time_panel(runs: &[SweepRun], what: &str, f: impl Fn(&SweepRun) -> f64) -> BoxPanel {
    BoxPanel {
        title: format!("{what} vs payload bound [kg]"),
        y_label: "share of task time [%]".into(),
        groups: by_bound(runs, |r| 100.0 * f(r)),
    }
}

/// Joint 1 position, velocity and torque of run 0 at the 1.0 kg bound.
fn example_trajectory(
    out: &Path,
    model: &RobotModel,
    cfg: &ServiceConfig,
    spread: Spread,
    seed: u64,
) -> anyhow::Result<()> {
    let check = model.with_payload_max(1.0)?;
    let (task, human) =
        run_scenario(model, spread, 1.5, seed, 0).map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
    let r = simulate(
        &check,
        None,
        cfg,
        &task,
        &human,
        &SimOptions {
            record: true,
            max_time: 120.0,
        },
    );
    let mut ws = DynamicsWorkspace::new();
    let (mut t, mut q, mut qd, mut tau, mut lo, mut hi) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut markers = vec![];
    let mut gamma_dot = vec![];
    let mut prev_gamma = f64::NAN;
    let legs = task.waypoints.len() - 1;
    let mut next_wp = 1;
    for s in &r.samples {
        t.push(s.t);
        gamma_dot.push(if prev_gamma.is_finite() {
            (s.gamma - prev_gamma) / cfg.controller_dt
        } else {
            0.0
        });
        prev_gamma = s.gamma;
        q.push(s.q[0]);
        qd.push(s.qd[0]);
        tau.push(inverse_dynamics(&check, &mut ws, &s.q, &s.qd, &s.qdd)[0]);
        let b = robust_torque_bounds(&check, &mut ws, &s.q, &s.qd, &s.qdd);
        lo.push(b[0].lo);
        hi.push(b[0].hi);
        // Waypoint k is at the path's break k (the hold after the last).
        if next_wp <= legs && s.gamma >= task.path.breaks[next_wp] - 1e-9 {
            markers.push(s.t);
            next_wp += 1;
        }
    }
    let tau_max = check.limits.tau_max[0];
    let spec = TrajectoryFigure {
        title: format!(
            "Run 0, payload bound 1.0 kg: joint 1 ({} stops, {:.2} s, {:.0} % stopped/restarting)",
            r.stops,
            r.task_time.unwrap_or(f64::NAN),
            100.0 * r.phase_times.fraction(r.phase_times.interrupted())
        ),
        t,
        panels: vec![
            SeriesPanel {
                y_label: "q1 [rad]".into(),
                series: vec![("position".into(), q)],
                ..Default::default()
            },
            SeriesPanel {
                y_label: "dq1/dt [rad/s]".into(),
                series: vec![("velocity".into(), qd)],
                ..Default::default()
            },
            SeriesPanel {
                y_label: "tau1 [N m]".into(),
                series: vec![("nominal torque".into(), tau)],
                band: Some((lo, hi)),
                band_label: Some(format!("robust enclosure (limit ±{tau_max} N m)")),
                ..Default::default()
            },
            SeriesPanel {
                y_label: "path rate [1/s]".into(),
                series: vec![("dγ/dt (stops and restarts)".into(), gamma_dot)],
                ..Default::default()
            },
        ],
        shaded: r.stop_intervals.clone(),
        shaded_label: Some("stop".into()),
        markers,
        marker_label: Some("waypoint reached".into()),
        x_label: None,
    };
    let path = out.join("example_trajectory.png");
    trajectory_figure(&path, &spec).with_context(|| format!("writing {}", path.display()))
}
