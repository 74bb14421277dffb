//! Box plots: one box per group of samples (e.g. stop times per payload
//! mass, or robust against nominal), singly or as a grid of panels.
//!
//! Statistics ([`quartiles`]): quartiles and median by linear interpolation
//! between order statistics — Hyndman & Fan type 7, the default of R's
//! `quantile`, NumPy's `percentile` and spreadsheets' `QUARTILE.INC`: with
//! the `n` values sorted, `x[0] ≤ … ≤ x[n-1]`, the `p`-quantile is
//! `x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋+1] − x[⌊h⌋])` with `h = (n − 1)p`. Whiskers
//! (Tukey): the most extreme values still within 1.5 IQR of the box,
//! `[q1 − 1.5 IQR, q3 + 1.5 IQR]`; values beyond are outliers, drawn as
//! circles.
//!
//! Drawing: the box spans q1..q3, a thick line marks the median, whiskers
//! end in caps; the group names label the x axis.

use std::path::Path;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;

use super::PlotError;
use super::common::{
    Area, FIGURE_TEXT, INK, LIMIT_RED, PANEL_TEXT, Typography, canvas, color, fmt_tick, min_max,
    plot_range, text, text_width, tick_label_width, titled,
};
use super::error::drawing;

/// The five-number summary of a group with Tukey whiskers and outliers.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// Number of values.
    pub n: usize,
    /// Smallest value.
    pub min: f64,
    /// First quartile (25 %, type 7).
    pub q1: f64,
    /// Median (50 %, type 7).
    pub median: f64,
    /// Third quartile (75 %, type 7).
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Lower whisker end: the smallest value ≥ q1 − 1.5 IQR (never above q1).
    pub whisker_lo: f64,
    /// Upper whisker end: the largest value ≤ q3 + 1.5 IQR (never below q3).
    pub whisker_hi: f64,
    /// The values outside `[q1 − 1.5 IQR, q3 + 1.5 IQR]`, ascending.
    pub outliers: Vec<f64>,
}

/// Box-plot statistics of `v` (any order). `None` if `v` is empty or holds
/// a non-finite value.
///
/// Quartiles and median by linear interpolation between order statistics
/// (Hyndman & Fan type 7, as R's `quantile`, NumPy's `percentile`,
/// `QUARTILE.INC`): with `v` sorted, the `p`-quantile is
/// `x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋+1] − x[⌊h⌋])`, `h = (n − 1)p`. Whiskers end at
/// the most extreme values within `[q1 − 1.5 IQR, q3 + 1.5 IQR]` (but never
/// inside the box); the values beyond are the outliers.
pub fn quartiles(v: &[f64]) -> Option<BoxStats> {
    if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let quantile = |p: f64| {
        let h = (n - 1) as f64 * p;
        let lo = h.floor() as usize;
        let hi = (lo + 1).min(n - 1);
        s[lo] + (h - lo as f64) * (s[hi] - s[lo])
    };
    let (q1, median, q3) = (quantile(0.25), quantile(0.5), quantile(0.75));
    let iqr = q3 - q1;
    let (fence_lo, fence_hi) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let whisker_lo = s
        .iter()
        .copied()
        .find(|&x| x >= fence_lo)
        .map_or(q1, |x| x.min(q1));
    let whisker_hi = s
        .iter()
        .rev()
        .copied()
        .find(|&x| x <= fence_hi)
        .map_or(q3, |x| x.max(q3));
    let outliers = s
        .iter()
        .copied()
        .filter(|&x| x < fence_lo || x > fence_hi)
        .collect();
    Some(BoxStats {
        n,
        min: s[0],
        q1,
        median,
        q3,
        max: s[n - 1],
        whisker_lo,
        whisker_hi,
        outliers,
    })
}

/// One panel of [`box_plots_grid`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoxPanel {
    /// Panel title, e.g. "stop time".
    pub title: String,
    /// Y axis description with unit, e.g. `"stop time [ms]"`.
    pub y_label: String,
    /// `(category label, samples)` per box, left to right.
    pub groups: Vec<(String, Vec<f64>)>,
}

/// Size of a [`box_plot`] image in pixels.
pub const BOX_PLOT_SIZE: (u32, u32) = (1200, 800);

/// Size of one panel of a [`box_plots_grid`] image in pixels (the image is
/// `columns × 640` wide and `rows × 480` high, plus the title band).
pub const GRID_PANEL_SIZE: (u32, u32) = (640, 480);

/// Writes a box plot of `groups` (`(category label, samples)`, one box each,
/// left to right) as a 1200 × 800 PNG to `path`.
///
/// # Errors
///
/// [`PlotError::EmptyData`] if `groups` or one of the groups is empty,
/// [`PlotError::BadArgument`] for a non-finite sample,
/// [`PlotError::Drawing`] if rendering or writing the file fails.
pub fn box_plot(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(String, Vec<f64>)],
) -> Result<(), PlotError> {
    box_plot_with_line(path, title, y_label, groups, None)
}

/// [`box_plot`] with a horizontal reference line `(value, label)` (e.g. a
/// limit) drawn across the chart in red and kept in view.
///
/// # Errors
///
/// As [`box_plot`]; [`PlotError::BadArgument`] for a non-finite line.
pub fn box_plot_with_line(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(String, Vec<f64>)],
    line: Option<(f64, &str)>,
) -> Result<(), PlotError> {
    let stats = group_stats("box plot", groups)?;
    if let Some((v, label)) = line
        && !v.is_finite()
    {
        return Err(PlotError::BadArgument(format!(
            "box plot: line \"{label}\" at {v}"
        )));
    }
    let y = match line {
        Some((v, _)) => {
            let (lo, hi) = min_max(stats.iter().flat_map(|(_, s)| [s.min, s.max]).chain([v]))
                .ok_or_else(|| PlotError::EmptyData("box plot: no groups".into()))?;
            plot_range("box plot", lo, hi, 0.06)?
        }
        None => y_range("box plot", &stats)?,
    };
    let root = canvas(path, BOX_PLOT_SIZE)?;
    let body = titled(&root, title, FIGURE_TEXT.title)?;
    draw_boxes(&body, "", y_label, &stats, y, FIGURE_TEXT, line)?;
    root.present().map_err(drawing)
}

/// Writes several box plots as a grid of panels on one PNG to `path`, row
/// by row, under the figure title `title`. Up to three panels share a row;
/// more get up to four columns, fewer rows when possible (7 panels: 4 + 3).
/// Each panel is [`GRID_PANEL_SIZE`]; the image is [`box_plots_grid_size`].
///
/// # Errors
///
/// [`PlotError::EmptyData`] if `panels`, a panel's groups or a group is
/// empty, [`PlotError::BadArgument`] for a non-finite sample,
/// [`PlotError::Drawing`] if rendering or writing the file fails.
pub fn box_plots_grid(path: &Path, title: &str, panels: &[BoxPanel]) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::EmptyData("box plot grid: no panels".into()));
    }
    let stats = panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let what = format!("panel {i} ({})", p.title);
            let stats = group_stats(&what, &p.groups)?;
            let y = y_range(&what, &stats)?;
            Ok((stats, y))
        })
        .collect::<Result<Vec<_>, PlotError>>()?;
    let (rows, cols) = grid_shape(panels.len());
    let root = canvas(path, box_plots_grid_size(panels.len()))?;
    let body = titled(&root, title, FIGURE_TEXT.title)?;
    let cells = body.split_evenly((rows, cols));
    for ((panel, (stats, y)), cell) in panels.iter().zip(&stats).zip(&cells) {
        let cell = cell.margin(4, 4, 4, 4);
        draw_boxes(
            &cell,
            &panel.title,
            &panel.y_label,
            stats,
            *y,
            PANEL_TEXT,
            None,
        )?;
    }
    root.present().map_err(drawing)
}

/// The image size of a [`box_plots_grid`] of `panels` panels: the grid of
/// [`GRID_PANEL_SIZE`] cells and a 64 px title band.
pub fn box_plots_grid_size(panels: usize) -> (u32, u32) {
    let (rows, cols) = grid_shape(panels.max(1));
    (
        cols as u32 * GRID_PANEL_SIZE.0,
        rows as u32 * GRID_PANEL_SIZE.1 + GRID_TITLE_BAND,
    )
}

/// Height of the title band of a grid.
const GRID_TITLE_BAND: u32 = 2 * FIGURE_TEXT.title;

/// Rows and columns for `n` panels: ⌈√n⌉ columns, one more if that saves a
/// row and stays within four columns.
fn grid_shape(n: usize) -> (usize, usize) {
    let mut cols = (1..=n).find(|c| c * c >= n).unwrap_or(1);
    let rows = n.div_ceil(cols);
    if cols < 4 && n.div_ceil(cols + 1) < rows {
        cols += 1;
    }
    (n.div_ceil(cols), cols)
}

/// Checks the groups and computes their statistics; `what` names them in
/// errors.
fn group_stats(
    what: &str,
    groups: &[(String, Vec<f64>)],
) -> Result<Vec<(String, BoxStats)>, PlotError> {
    if groups.is_empty() {
        return Err(PlotError::EmptyData(format!("{what}: no groups")));
    }
    groups
        .iter()
        .map(|(name, values)| {
            if values.is_empty() {
                return Err(PlotError::EmptyData(format!(
                    "{what}: group \"{name}\" has no values"
                )));
            }
            super::common::check_finite(&format!("{what}: group \"{name}\""), values)?;
            let stats = quartiles(values)
                .ok_or_else(|| PlotError::BadArgument(format!("{what}: group \"{name}\"")))?;
            Ok((name.clone(), stats))
        })
        .collect()
}

/// The y axis range of a box chart: all values, padded.
fn y_range(what: &str, groups: &[(String, BoxStats)]) -> Result<(f64, f64), PlotError> {
    let (lo, hi) = min_max(groups.iter().flat_map(|(_, s)| [s.min, s.max]))
        .ok_or_else(|| PlotError::EmptyData(format!("{what}: no groups")))?;
    plot_range(what, lo, hi, 0.06)
}

/// Draws one box chart filling `area`, its y axis over `y0..y1`.
fn draw_boxes(
    area: &Area<'_>,
    title: &str,
    y_label: &str,
    groups: &[(String, BoxStats)],
    (y0, y1): (f64, f64),
    ty: Typography,
    line: Option<(f64, &str)>,
) -> Result<(), PlotError> {
    let n = groups.len();

    // Y tick labels decide the width of the y label area.
    let y_ticks = 8;
    let y_area = ty.desc + 24 + tick_label_width(area, (y0, y1), y_ticks, ty.tick)?;

    // Shrink the category labels until the widest fits its slot.
    let (w, _) = area.dim_in_pixel();
    let slot = w.saturating_sub(y_area + 40) / n as u32;
    let mut tick = ty.tick;
    while tick > 10 {
        let widest = groups
            .iter()
            .map(|(name, _)| text_width(area, name, tick))
            .try_fold(0, |m, w| w.map(|w| m.max(w)))?;
        if widest + 8 <= slot {
            break;
        }
        tick -= 1;
    }

    let mut builder = ChartBuilder::on(area);
    if !title.is_empty() {
        builder.caption(title, text(ty.title));
    }
    let mut chart = builder
        .margin(12)
        .margin_right(24)
        .x_label_area_size(tick * 2 + 8)
        .y_label_area_size(y_area)
        .build_cartesian_2d(CategoryAxis(n), y0..y1)
        .map_err(drawing)?;

    let label = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 {
            groups
                .get(i as usize)
                .map(|(name, _)| name.clone())
                .unwrap_or_default()
        } else {
            String::new()
        }
    };
    let y_fmt = |v: &f64| fmt_tick(*v, y1 - y0);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_max_light_lines(1)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .axis_style(INK)
        .x_label_formatter(&label)
        .y_label_formatter(&y_fmt)
        .x_label_style(text(tick))
        .y_label_style(text(ty.tick))
        .y_desc(y_label)
        .axis_desc_style(text(ty.desc))
        .y_labels(y_ticks)
        .draw()
        .map_err(drawing)?;

    if let Some((v, label)) = line {
        chart
            .draw_series([PathElement::new(
                vec![(-0.5, v), (n as f64 - 0.5, v)],
                LIMIT_RED.stroke_width(2),
            )])
            .map_err(drawing)?
            .label(label)
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], LIMIT_RED.stroke_width(2))
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(INK)
            .label_font(text(ty.tick))
            .draw()
            .map_err(drawing)?;
    }
    // Boxes half a slot wide, but at most 150 px.
    let (plot_w, _) = chart.plotting_area().dim_in_pixel();
    let slot_px = f64::from(plot_w) / n as f64;
    let half = 0.25f64.min(75.0 / slot_px.max(1.0));
    let c = color(0);
    for (i, (_, s)) in groups.iter().enumerate() {
        let x = i as f64;
        let whiskers = [
            PathElement::new(vec![(x, s.q3), (x, s.whisker_hi)], INK.stroke_width(2)),
            PathElement::new(vec![(x, s.q1), (x, s.whisker_lo)], INK.stroke_width(2)),
            PathElement::new(
                vec![
                    (x - half / 2.0, s.whisker_hi),
                    (x + half / 2.0, s.whisker_hi),
                ],
                INK.stroke_width(2),
            ),
            PathElement::new(
                vec![
                    (x - half / 2.0, s.whisker_lo),
                    (x + half / 2.0, s.whisker_lo),
                ],
                INK.stroke_width(2),
            ),
        ];
        chart.draw_series(whiskers).map_err(drawing)?;
        chart
            .draw_series([
                Rectangle::new([(x - half, s.q1), (x + half, s.q3)], c.mix(0.35).filled()),
                Rectangle::new([(x - half, s.q1), (x + half, s.q3)], c.stroke_width(2)),
            ])
            .map_err(drawing)?;
        chart
            .draw_series([PathElement::new(
                vec![(x - half, s.median), (x + half, s.median)],
                RGBColor(200, 60, 0).stroke_width(4),
            )])
            .map_err(drawing)?;
        chart
            .draw_series(
                s.outliers
                    .iter()
                    .map(|&v| Circle::new((x, v), 4, INK.stroke_width(1))),
            )
            .map_err(drawing)?;
    }
    Ok(())
}

/// The x axis of a box chart: `n` categories at 0, 1, …, n − 1, the axis
/// spanning −0.5..n − 0.5, a tick at each category.
struct CategoryAxis(usize);

impl Ranged for CategoryAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, (lo, hi): (i32, i32)) -> i32 {
        let frac = (value + 0.5) / self.0 as f64;
        lo + (frac * f64::from(hi - lo)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, _hint: Hint) -> Vec<f64> {
        (0..self.0).map(|i| i as f64).collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.0 as f64 - 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::super::common::test_util::{Noise, check_png, temp_png};
    use super::*;

    fn approx(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    #[test]
    fn quartiles_of_ten_values_with_one_outlier() {
        // Sorted: 1 2 3 4 5 6 7 8 9 100; h = 9p.
        // q1: h = 2.25 → 3 + 0.25·(4−3) = 3.25; median: h = 4.5 → 5.5;
        // q3: h = 6.75 → 7 + 0.75·(8−7) = 7.75; IQR 4.5, fences −3.5, 14.5.
        let s = quartiles(&[5.0, 100.0, 1.0, 9.0, 2.0, 8.0, 3.0, 7.0, 4.0, 6.0]).unwrap();
        assert_eq!(s.n, 10);
        approx(s.min, 1.0);
        approx(s.q1, 3.25);
        approx(s.median, 5.5);
        approx(s.q3, 7.75);
        approx(s.max, 100.0);
        approx(s.whisker_lo, 1.0);
        approx(s.whisker_hi, 9.0);
        assert_eq!(s.outliers, vec![100.0]);
    }

    #[test]
    fn quartiles_of_four_values() {
        // Sorted 1 2 3 4; h = 3p: 0.75 → 1.75, 1.5 → 2.5, 2.25 → 3.25.
        let s = quartiles(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        approx(s.q1, 1.75);
        approx(s.median, 2.5);
        approx(s.q3, 3.25);
        approx(s.whisker_lo, 1.0);
        approx(s.whisker_hi, 4.0);
        assert!(s.outliers.is_empty());
    }

    #[test]
    fn quartiles_with_a_low_outlier() {
        // Sorted −50 10 11 12 13; h = 4p: q1 = 10, median 11, q3 = 12;
        // IQR 2, fences 7 and 15.
        let s = quartiles(&[12.0, -50.0, 11.0, 13.0, 10.0]).unwrap();
        approx(s.q1, 10.0);
        approx(s.median, 11.0);
        approx(s.q3, 12.0);
        approx(s.whisker_lo, 10.0);
        approx(s.whisker_hi, 13.0);
        assert_eq!(s.outliers, vec![-50.0]);
    }

    #[test]
    fn whisker_is_clamped_to_the_box() {
        // Sorted −100 0 1 2: q1 = −100 + 0.75·100 = −25, q3 = 1.25,
        // IQR 26.25, lower fence −64.375: −100 is an outlier and the
        // smallest value inside (0) lies above q1, so the whisker stops at q1.
        let s = quartiles(&[0.0, 1.0, 2.0, -100.0]).unwrap();
        approx(s.q1, -25.0);
        approx(s.q3, 1.25);
        approx(s.whisker_lo, -25.0);
        approx(s.whisker_hi, 2.0);
        assert_eq!(s.outliers, vec![-100.0]);
    }

    #[test]
    fn quartiles_of_one_value_and_of_nothing() {
        let s = quartiles(&[2.5]).unwrap();
        for v in [
            s.min,
            s.q1,
            s.median,
            s.q3,
            s.max,
            s.whisker_lo,
            s.whisker_hi,
        ] {
            approx(v, 2.5);
        }
        assert!(quartiles(&[]).is_none());
        assert!(quartiles(&[1.0, f64::NAN]).is_none());
        assert!(quartiles(&[1.0, f64::INFINITY]).is_none());
    }

    #[test]
    fn grid_shapes() {
        assert_eq!(grid_shape(1), (1, 1));
        assert_eq!(grid_shape(2), (1, 2));
        assert_eq!(grid_shape(3), (1, 3));
        assert_eq!(grid_shape(4), (2, 2));
        assert_eq!(grid_shape(5), (2, 3));
        assert_eq!(grid_shape(7), (2, 4));
        assert_eq!(grid_shape(9), (3, 3));
        assert_eq!(grid_shape(10), (3, 4));
    }

    fn payload_groups(noise: &mut Noise, scale: f64) -> Vec<(String, Vec<f64>)> {
        (0..5)
            .map(|k| {
                let m = 0.25 * k as f64;
                let mut v: Vec<f64> = (0..40)
                    .map(|_| scale * (120.0 + 35.0 * m + 8.0 * noise.normal()))
                    .collect();
                v.push(scale * (175.0 + 40.0 * m)); // an outlier
                (format!("{m:.2} kg"), v)
            })
            .collect()
    }

    #[test]
    fn box_plot_writes_a_png() {
        let mut noise = Noise::new(1);
        let groups = payload_groups(&mut noise, 1.0);
        let path = temp_png("box_plot");
        box_plot(
            &path,
            "Stop time against payload (robust bound, 40 runs each)",
            "stop time [ms]",
            &groups,
        )
        .unwrap();
        check_png(&path, "box_plot", BOX_PLOT_SIZE);
    }

    #[test]
    fn box_plot_of_two_named_groups_and_constant_data() {
        let groups = vec![
            ("robust".to_string(), vec![3.0; 12]),
            (
                "nominal".to_string(),
                vec![2.0, 2.2, 2.1, 2.4, 1.9, 2.0, 3.5],
            ),
        ];
        let path = temp_png("box_plot_two");
        box_plot(&path, "Robust against nominal", "stops per run", &groups).unwrap();
        check_png(&path, "box_plot_two", BOX_PLOT_SIZE);
    }

    #[test]
    fn box_plots_grid_writes_a_png() {
        let mut noise = Noise::new(2);
        let mut panels = vec![BoxPanel {
            title: "stop time".into(),
            y_label: "stop time [ms]".into(),
            groups: payload_groups(&mut noise, 1.0),
        }];
        for r in [0.5, 1.0, 1.5, 2.0] {
            panels.push(BoxPanel {
                title: format!("separation, radius {r:.1} m"),
                y_label: "min. distance [m]".into(),
                groups: payload_groups(&mut noise, 0.004 * r),
            });
        }
        panels.push(BoxPanel {
            title: "task time".into(),
            y_label: "task time [s]".into(),
            groups: payload_groups(&mut noise, 0.1),
        });
        panels.push(BoxPanel {
            title: "stops against the payload bound".into(),
            y_label: "stops per run".into(),
            groups: payload_groups(&mut noise, 0.05),
        });
        let path = temp_png("box_grid");
        box_plots_grid(&path, "Payload sweep: 40 runs per payload", &panels).unwrap();
        assert_eq!(box_plots_grid_size(7), (4 * 640, 2 * 480 + 64));
        check_png(&path, "box_grid", box_plots_grid_size(7));
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let path = temp_png("box_bad");
        assert!(matches!(
            box_plot(&path, "t", "y", &[]),
            Err(PlotError::EmptyData(_))
        ));
        let empty_group = vec![("a".to_string(), vec![1.0]), ("b".to_string(), vec![])];
        assert!(
            matches!(box_plot(&path, "t", "y", &empty_group), Err(PlotError::EmptyData(m)) if m.contains("\"b\""))
        );
        let nan = vec![("a".to_string(), vec![1.0, f64::NAN])];
        assert!(matches!(
            box_plot(&path, "t", "y", &nan),
            Err(PlotError::BadArgument(_))
        ));
        assert!(matches!(
            box_plots_grid(&path, "t", &[]),
            Err(PlotError::EmptyData(_))
        ));
        let panel = BoxPanel {
            title: "p".into(),
            y_label: "y".into(),
            groups: vec![],
        };
        assert!(matches!(
            box_plots_grid(&path, "t", &[panel]),
            Err(PlotError::EmptyData(_))
        ));
        assert!(!path.exists(), "nothing is written for bad input");
        let missing_dir = std::env::temp_dir()
            .join("ssm-report-no-such-dir")
            .join("x.png");
        let ok = vec![("a".to_string(), vec![1.0, 2.0, 3.0])];
        assert!(matches!(
            box_plot(&missing_dir, "t", "y", &ok),
            Err(PlotError::Drawing(_))
        ));
    }
}
