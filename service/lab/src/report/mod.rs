//! Report figures as PNG files: box plots (single and grids), stacked
//! time-series panels, latency histograms, timelines with decision rows
//! and three-view pictures of the cell.
//!
//! Every function takes plain data and a path, checks the data before it
//! draws anything, writes the PNG and returns `Result<(), PlotError>`;
//! nothing panics on bad input. Text uses the bundled DejaVu Sans font
//! (see [`font`]), so no system font or library is needed.
//!
//! ```no_run
//! use std::path::Path;
//! use ssm_lab::report::{box_plot, PlotError};
//!
//! let groups = vec![
//!     ("robust".to_string(), vec![212.0, 230.5, 219.1, 250.2]),
//!     ("nominal".to_string(), vec![180.2, 176.9, 190.0, 185.5]),
//! ];
//! box_plot(Path::new("stop_time.png"), "Stop time", "stop time [ms]", &groups)?;
//! # Ok::<(), PlotError>(())
//! ```

mod box_plot;
mod cell_view;
mod common;
mod error;
pub mod font;
mod histogram;
mod time_series;
mod timeline;

pub use box_plot::{
    BOX_PLOT_SIZE, BoxPanel, BoxStats, GRID_PANEL_SIZE, box_plot, box_plot_with_line,
    box_plots_grid, box_plots_grid_size, quartiles,
};
pub use cell_view::{CELL_VIEW_SIZE, CellCapsule, CellLayer, CellView, cell_view};
pub use error::PlotError;
pub use font::{FONT_FAMILY, ensure_font};
pub use histogram::{HISTOGRAM_SIZE, latency_histogram};
pub use time_series::{
    SeriesPanel, TRAJECTORY_PANEL_HEIGHT, TRAJECTORY_WIDTH, TrajectoryFigure, trajectory_figure,
    trajectory_figure_size,
};
pub use timeline::{
    DecisionRow, TIMELINE_PANEL_HEIGHT, TIMELINE_ROW_HEIGHT, TIMELINE_WIDTH, Timeline,
    TimelinePanel, TimelineSeries, timeline, timeline_size,
};
