//! Time-series figures: panels stacked vertically over a shared time axis,
//! e.g. joint 1 position, velocity and torque of a trajectory, with the
//! torque's robust band shaded, ±τ_max dashed, stop phases shaded and
//! waypoint times marked in every panel.
//!
//! Every panel has the same plot width, so times line up across panels;
//! only the bottom panel labels the time axis. Each panel's legend sits to
//! the right of its plot, so it never hides data.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use super::common::{
    Area, FIGURE_TEXT, LIMIT_RED, Swatch, canvas, check_finite, color, draw_legend, min_max,
    plot_range, text_width, tick_label_width, time_panel, titled,
};
use super::error::drawing;

/// One panel of a [`TrajectoryFigure`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SeriesPanel {
    /// Y axis description with unit, e.g. `"τ₁ [N m]"`.
    pub y_label: String,
    /// `(legend label, values)`: one line per series, a value per
    /// [`TrajectoryFigure::t`]. An empty label leaves the series out of the
    /// legend.
    pub series: Vec<(String, Vec<f64>)>,
    /// `(lower, upper)` values per time, shaded in the colour of the first
    /// series (e.g. the robust torque band).
    pub band: Option<(Vec<f64>, Vec<f64>)>,
    /// Legend label of the band (none if `None`).
    pub band_label: Option<String>,
    /// `(lower, upper)` horizontal dashed red lines (e.g. ±τ_max).
    pub limits: Option<(f64, f64)>,
    /// Legend label of the limit lines (none if `None`).
    pub limits_label: Option<String>,
}

/// A figure of [`SeriesPanel`]s sharing one time axis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrajectoryFigure {
    /// Figure title.
    pub title: String,
    /// Sample times in seconds, non-decreasing, at least two distinct; the
    /// time axis spans `t[0]..t[last]`.
    pub t: Vec<f64>,
    /// Panels, top to bottom.
    pub panels: Vec<SeriesPanel>,
    /// Time intervals `(start, end)` in seconds shaded grey in every panel
    /// (e.g. stop phases); clipped to the time axis.
    pub shaded: Vec<(f64, f64)>,
    /// Legend label of the shaded intervals, shown in the top panel (none if
    /// `None`).
    pub shaded_label: Option<String>,
    /// Times in seconds marked by dotted vertical lines in every panel
    /// (e.g. waypoint times); those outside the time axis are skipped.
    pub markers: Vec<f64>,
    /// Legend label of the markers, shown in the top panel (none if `None`).
    pub marker_label: Option<String>,
    /// The x axis's description (`"time [s]"` if `None`): the axis need not
    /// be time (e.g. a speed).
    pub x_label: Option<String>,
}

/// Width of a [`trajectory_figure`] image in pixels.
pub const TRAJECTORY_WIDTH: u32 = 1200;

/// Height of one panel of a [`trajectory_figure`] in pixels; the image is
/// `60 + panels × 230 + 60` high (title band, panels, time axis), at least
/// 800.
pub const TRAJECTORY_PANEL_HEIGHT: u32 = 230;

/// Title band and time-axis band of a trajectory figure.
const BAND: u32 = 60;

/// The image size of a [`trajectory_figure`] with `panels` panels.
pub fn trajectory_figure_size(panels: usize) -> (u32, u32) {
    let h = 2 * BAND + panels as u32 * TRAJECTORY_PANEL_HEIGHT;
    (TRAJECTORY_WIDTH, h.max(800))
}

/// Writes `spec` as a PNG to `path` (size [`trajectory_figure_size`]).
///
/// # Errors
///
/// [`PlotError::EmptyData`] if there are no panels, fewer than two times or
/// a panel without series and band; [`PlotError::BadArgument`] if a series
/// or band length differs from `t`'s, a value is not finite, `t` decreases
/// or spans no time, or an interval ends before it starts;
/// [`PlotError::Drawing`] if rendering or writing the file fails.
pub fn trajectory_figure(path: &Path, spec: &TrajectoryFigure) -> Result<(), PlotError> {
    validate(spec)?;
    let n_t = spec.t.len();
    let (t0, t1) = (spec.t[0], spec.t[n_t - 1]);

    let ranges = spec
        .panels
        .iter()
        .map(y_range)
        .collect::<Result<Vec<_>, _>>()?;
    let size = trajectory_figure_size(spec.panels.len());
    let root = canvas(path, size)?;
    let body = titled(&root, &spec.title, FIGURE_TEXT.title)?;

    // One legend width and one y label width for all panels keep the
    // plots aligned.
    let ty = FIGURE_TEXT;
    let entries: Vec<Vec<(String, Swatch)>> = spec
        .panels
        .iter()
        .enumerate()
        .map(|(i, p)| legend_entries(spec, p, i == 0))
        .collect();
    let mut widest = 0;
    for (label, _) in entries.iter().flatten() {
        widest = widest.max(text_width(&root, label, ty.tick)?);
    }
    let legend_w = if widest == 0 { 0 } else { widest + 52 };
    let mut label_w = 0;
    for &r in &ranges {
        label_w = label_w.max(tick_label_width(&root, r, Y_TICKS, ty.tick)?);
    }
    let layout = Layout {
        t: (t0, t1),
        legend_w,
        y_area: ty.desc + 24 + label_w,
    };

    // Split the body: panels of equal plot height, the last one also holds
    // the time axis.
    let (_, body_h) = body.dim_in_pixel();
    let n = spec.panels.len() as u32;
    let panel_h = body_h.saturating_sub(BAND) / n;
    let mut rest = body;
    for (i, ((panel, entries), &y)) in spec.panels.iter().zip(&entries).zip(&ranges).enumerate() {
        let last = i + 1 == spec.panels.len();
        let (area, below) = if last {
            (rest.clone(), rest.clone())
        } else {
            rest.split_vertically(panel_h)
        };
        rest = below;
        draw_panel(&area, spec, panel, entries, y, last, &layout)?;
    }
    root.present().map_err(drawing)
}

/// Checks `spec` against the rules of [`trajectory_figure`].
fn validate(spec: &TrajectoryFigure) -> Result<(), PlotError> {
    let bad = |m: String| Err(PlotError::BadArgument(m));
    if spec.panels.is_empty() {
        return Err(PlotError::EmptyData("trajectory figure: no panels".into()));
    }
    let n = spec.t.len();
    if n < 2 {
        return Err(PlotError::EmptyData(format!(
            "trajectory figure: {n} time samples, need 2"
        )));
    }
    check_finite("trajectory figure: t", &spec.t)?;
    if let Some(i) = spec.t.windows(2).position(|w| w[1] < w[0]) {
        return bad(format!(
            "trajectory figure: t decreases at sample {}",
            i + 1
        ));
    }
    if !(spec.t[n - 1] > spec.t[0]) {
        return bad("trajectory figure: t spans no time".into());
    }
    if !(spec.t[n - 1] - spec.t[0]).is_finite() {
        return bad("trajectory figure: t spans too long a time to plot".into());
    }
    for (i, p) in spec.panels.iter().enumerate() {
        let what = format!("panel {i} ({})", p.y_label);
        if p.series.is_empty() && p.band.is_none() {
            return Err(PlotError::EmptyData(format!(
                "{what}: no series and no band"
            )));
        }
        let check = |name: &str, v: &[f64]| {
            if v.len() != n {
                return bad(format!("{what}: {name} has {} values, t has {n}", v.len()));
            }
            check_finite(&format!("{what}: {name}"), v)
        };
        for (label, v) in &p.series {
            check(&format!("series \"{label}\""), v)?;
        }
        if let Some((lo, hi)) = &p.band {
            check("band lower", lo)?;
            check("band upper", hi)?;
        }
        if let Some((lo, hi)) = p.limits {
            check_finite(&format!("{what}: limits"), &[lo, hi])?;
        }
    }
    for &(a, b) in &spec.shaded {
        check_finite("trajectory figure: shaded interval", &[a, b])?;
        if b < a {
            return bad(format!(
                "trajectory figure: shaded interval ({a}, {b}) ends before it starts"
            ));
        }
    }
    check_finite("trajectory figure: markers", &spec.markers)
}

/// Y ticks per panel (at most).
const Y_TICKS: usize = 6;

/// Geometry shared by the panels of a figure.
struct Layout {
    /// The time axis.
    t: (f64, f64),
    /// Width of the legend column right of the plots (0: no legends).
    legend_w: u32,
    /// Width of the y label area left of the plots.
    y_area: u32,
}

/// The padded y range of panel `p`: its series, band and limits.
fn y_range(p: &SeriesPanel) -> Result<(f64, f64), PlotError> {
    let values = p
        .series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .chain(
            p.band
                .iter()
                .flat_map(|(lo, hi)| lo.iter().chain(hi).copied()),
        )
        .chain(p.limits.iter().flat_map(|&(lo, hi)| [lo, hi]));
    let (lo, hi) = min_max(values)
        .ok_or_else(|| PlotError::EmptyData(format!("panel {}: no values", p.y_label)))?;
    plot_range(&format!("panel {}", p.y_label), lo, hi, 0.06)
}

/// Colour of the shaded intervals.
fn shade() -> RGBAColor {
    RGBColor(0, 0, 0).mix(0.09)
}

/// Colour of the band.
fn band_fill() -> RGBAColor {
    color(0).mix(0.22)
}

/// Colour of the markers.
const MARKER_GREY: RGBColor = RGBColor(90, 90, 90);

/// The legend entries of panel `p` (the top panel also explains shading
/// and markers), in drawing order reversed: series first.
fn legend_entries(spec: &TrajectoryFigure, p: &SeriesPanel, top: bool) -> Vec<(String, Swatch)> {
    let mut e: Vec<(String, Swatch)> = p
        .series
        .iter()
        .enumerate()
        .filter(|(_, (l, _))| !l.is_empty())
        .map(|(k, (l, _))| (l.clone(), Swatch::Line(color(k), 2)))
        .collect();
    if let (Some(_), Some(l)) = (&p.band, &p.band_label) {
        e.push((l.clone(), Swatch::Fill(band_fill())));
    }
    if let (Some(_), Some(l)) = (&p.limits, &p.limits_label) {
        e.push((l.clone(), Swatch::Dashed(LIMIT_RED, 2)));
    }
    if top {
        if let (false, Some(l)) = (spec.shaded.is_empty(), &spec.shaded_label) {
            e.push((l.clone(), Swatch::Fill(shade())));
        }
        if let (false, Some(l)) = (spec.markers.is_empty(), &spec.marker_label) {
            e.push((l.clone(), Swatch::Dotted(MARKER_GREY)));
        }
    }
    e
}

/// Draws one panel filling `area`.
fn draw_panel(
    area: &Area<'_>,
    spec: &TrajectoryFigure,
    p: &SeriesPanel,
    entries: &[(String, Swatch)],
    (y0, y1): (f64, f64),
    last: bool,
    layout: &Layout,
) -> Result<(), PlotError> {
    let ty = FIGURE_TEXT;
    let (t0, t1) = layout.t;
    let mut chart = time_panel(
        area,
        (t0, t1),
        (y0, y1),
        p.y_label.as_str(),
        (last, spec.x_label.as_deref().unwrap_or("time [s]"), BAND),
        12,
        Y_TICKS,
        (layout.legend_w, layout.y_area),
    )?;

    // Shaded intervals, clipped to the axis.
    chart
        .draw_series(
            spec.shaded
                .iter()
                .map(|&(a, b)| (a.max(t0), b.min(t1)))
                .filter(|(a, b)| a < b)
                .map(|(a, b)| Rectangle::new([(a, y0), (b, y1)], shade().filled())),
        )
        .map_err(drawing)?;

    // The band, as one polygon: upper edge forwards, lower edge backwards.
    if let Some((lo, hi)) = &p.band {
        let outline: Vec<(f64, f64)> = spec
            .t
            .iter()
            .copied()
            .zip(hi.iter().copied())
            .chain(spec.t.iter().copied().zip(lo.iter().copied()).rev())
            .collect();
        chart
            .draw_series([Polygon::new(outline, band_fill().filled())])
            .map_err(drawing)?;
    }

    // Markers, dotted, full height.
    for &m in spec.markers.iter().filter(|&&m| m >= t0 && m <= t1) {
        chart
            .draw_series(DashedLineSeries::new(
                [(m, y0), (m, y1)],
                3,
                4,
                MARKER_GREY.stroke_width(1),
            ))
            .map_err(drawing)?;
    }

    // Limits, dashed red.
    if let Some((lo, hi)) = p.limits {
        for v in [lo, hi] {
            chart
                .draw_series(DashedLineSeries::new(
                    [(t0, v), (t1, v)],
                    10,
                    6,
                    LIMIT_RED.stroke_width(2),
                ))
                .map_err(drawing)?;
        }
    }

    // Series on top.
    for (k, (_, v)) in p.series.iter().enumerate() {
        chart
            .draw_series(LineSeries::new(
                spec.t.iter().copied().zip(v.iter().copied()),
                color(k).stroke_width(2),
            ))
            .map_err(drawing)?;
    }

    // The legend right of the plot, level with its top.
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (ax, ay) = area.get_pixel_range();
    draw_legend(
        area,
        (px.end - ax.start + 14, py.start - ay.start),
        entries,
        ty.tick,
    )
}

#[cfg(test)]
mod tests {
    use super::super::common::test_util::{check_png, temp_png};
    use super::*;

    /// Joint 1 of a trajectory through three waypoints with one stop.
    fn sample() -> TrajectoryFigure {
        let t: Vec<f64> = (0..=1500).map(|i| i as f64 * 0.004).collect();
        let q: Vec<f64> = t.iter().map(|&t| 0.8 * (0.9 * t).sin() - 0.2 * t).collect();
        let qd: Vec<f64> = t.iter().map(|&t| 0.72 * (0.9 * t).cos() - 0.2).collect();
        let qd_cmd: Vec<f64> = qd.iter().map(|v| v * 1.05).collect();
        let tau: Vec<f64> = t
            .iter()
            .map(|&t| 12.0 * (0.9 * t).cos() + 4.0 * (3.0 * t).sin())
            .collect();
        let lo: Vec<f64> = tau
            .iter()
            .zip(&t)
            .map(|(v, &t)| v - 6.0 - 2.0 * (t * 0.5).sin().abs())
            .collect();
        let hi: Vec<f64> = tau
            .iter()
            .zip(&t)
            .map(|(v, &t)| v + 6.0 + 2.0 * (t * 0.7).cos().abs())
            .collect();
        TrajectoryFigure {
            title: "Joint 1 along the task (payload 0.50 kg)".into(),
            t,
            panels: vec![
                SeriesPanel {
                    y_label: "position q₁ [rad]".into(),
                    series: vec![("position".into(), q)],
                    ..Default::default()
                },
                SeriesPanel {
                    y_label: "velocity [rad/s]".into(),
                    series: vec![("measured".into(), qd), ("commanded".into(), qd_cmd)],
                    limits: Some((-2.175, 2.175)),
                    limits_label: Some("± velocity limit".into()),
                    ..Default::default()
                },
                SeriesPanel {
                    y_label: "torque τ₁ [N m]".into(),
                    series: vec![("nominal τ".into(), tau)],
                    band: Some((lo, hi)),
                    band_label: Some("robust band".into()),
                    limits: Some((-87.0 / 3.0, 87.0 / 3.0)),
                    limits_label: Some("± torque limit".into()),
                },
            ],
            shaded: vec![(1.2, 1.65), (4.1, 4.4)],
            shaded_label: Some("stop phase".into()),
            markers: vec![0.0, 2.0, 3.5, 6.0],
            marker_label: Some("waypoint".into()),
            x_label: None,
        }
    }

    #[test]
    fn trajectory_figure_writes_a_png() {
        let spec = sample();
        let path = temp_png("trajectory");
        trajectory_figure(&path, &spec).unwrap();
        check_png(&path, "trajectory", trajectory_figure_size(3));
    }

    #[test]
    fn single_panel_without_legend() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let v: Vec<f64> = t.iter().map(|t| t * t).collect();
        let spec = TrajectoryFigure {
            title: "unlabelled".into(),
            panels: vec![SeriesPanel {
                y_label: "x [m]".into(),
                series: vec![(String::new(), v)],
                ..Default::default()
            }],
            t,
            shaded: vec![(-1.0, 0.2), (0.9, 5.0)],
            markers: vec![0.5, 7.0],
            ..Default::default()
        };
        let path = temp_png("trajectory_single");
        trajectory_figure(&path, &spec).unwrap();
        check_png(&path, "trajectory_single", trajectory_figure_size(1));
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let path = temp_png("trajectory_bad");
        let err = |spec: &TrajectoryFigure| trajectory_figure(&path, spec).unwrap_err();

        let mut s = sample();
        s.panels.clear();
        assert!(matches!(err(&s), PlotError::EmptyData(_)));

        let mut s = sample();
        s.t.truncate(1);
        assert!(matches!(err(&s), PlotError::EmptyData(_)));

        let mut s = sample();
        s.panels[1].series[1].1.pop();
        assert!(matches!(err(&s), PlotError::BadArgument(m) if m.contains("commanded")));

        let mut s = sample();
        if let Some((lo, _)) = &mut s.panels[2].band {
            lo.push(0.0);
        }
        assert!(matches!(err(&s), PlotError::BadArgument(m) if m.contains("band lower")));

        let mut s = sample();
        s.panels[0].series[0].1[10] = f64::NAN;
        assert!(matches!(err(&s), PlotError::BadArgument(_)));

        let mut s = sample();
        s.t.swap(3, 4);
        assert!(matches!(err(&s), PlotError::BadArgument(m) if m.contains("decreases")));

        let mut s = sample();
        s.shaded.push((3.0, 2.0));
        assert!(matches!(err(&s), PlotError::BadArgument(_)));

        let mut s = sample();
        s.panels[0].series.clear();
        assert!(matches!(err(&s), PlotError::EmptyData(_)));

        let mut s = sample();
        let n = s.t.len();
        s.t = vec![1.0; n];
        assert!(matches!(err(&s), PlotError::BadArgument(m) if m.contains("no time")));

        assert!(!path.exists(), "nothing is written for bad input");
    }
}
