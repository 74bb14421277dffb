//! Figures of `ssm simulate` (filled in with the report module).

use ssm_service::RobotModel;
use ssm_service::config::ServiceConfig;
use ssm_service::sim::experiments::{RobustnessCase, SweepRun};
use std::path::Path;

/// Box plot of the robustness cases.
pub fn robustness_plot(_out: &Path, _cases: &[RobustnessCase]) -> anyhow::Result<()> {
    Ok(())
}

/// Box plots of the sweep and the example trajectory.
pub fn sweep_plots(
    _out: &Path,
    _runs: &[SweepRun],
    _model: &RobotModel,
    _cfg: &ServiceConfig,
    _seed: u64,
) -> anyhow::Result<()> {
    Ok(())
}
