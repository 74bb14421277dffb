//! Timelines: value panels over a shared time axis whose series may have
//! gaps (a NaN value breaks a line), above a panel of decision rows (one
//! row per source, coloured spans per category, e.g. stop / continue).
//!
//! Made for comparing two runs of the same recording (recorded vs
//! what-if): series `k` of every panel has the palette colour `k`, and a
//! later series is drawn thinner on top of an earlier one, so identical
//! values show both colours. Every panel has the same plot width; only the
//! bottom one labels the time axis; legends sit right of the plots.

use std::path::Path;

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::common::{
    Area, FIGURE_TEXT, INK, LIMIT_RED, Swatch, canvas, check_finite, color, draw_legend, fmt_tick,
    min_max, plot_range, text, text_width, tick_label_width, time_panel, titled,
};
use super::error::drawing;

/// One line of a [`TimelinePanel`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimelineSeries {
    /// Legend label (empty: not in the legend).
    pub label: String,
    /// One value per [`Timeline::t`]; a non-finite value is a gap.
    pub values: Vec<f64>,
}

/// A value panel of a [`Timeline`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimelinePanel {
    /// Y axis description with unit, e.g. `"t_s [s]"`.
    pub y_label: String,
    /// Lines, drawn in order (later ones thinner, on top).
    pub series: Vec<TimelineSeries>,
    /// A dashed red horizontal line at this value (e.g. 0 clearance),
    /// with its legend label.
    pub reference: Option<(f64, String)>,
}

/// One row of the decision panel: spans `(start, end, category)`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecisionRow {
    /// Row label, left of the row (e.g. `"recorded"`).
    pub label: String,
    /// Time spans in seconds and the index of their category in
    /// [`Timeline::categories`]; clipped to the time axis. Categories no
    /// span uses are left out of the legend.
    pub spans: Vec<(f64, f64, usize)>,
}

/// A figure of [`TimelinePanel`]s above a panel of [`DecisionRow`]s.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timeline {
    /// Figure title.
    pub title: String,
    /// Sample times in seconds, non-decreasing, spanning some time.
    pub t: Vec<f64>,
    /// Value panels, top to bottom.
    pub panels: Vec<TimelinePanel>,
    /// Decision rows, top to bottom (none: no decision panel).
    pub rows: Vec<DecisionRow>,
    /// Categories of the spans: legend label and colour (RGB).
    pub categories: Vec<(String, [u8; 3])>,
}

/// Width of a [`timeline`] image in pixels.
pub const TIMELINE_WIDTH: u32 = 1400;

/// Height of one value panel in pixels.
pub const TIMELINE_PANEL_HEIGHT: u32 = 240;

/// Height of one decision row in pixels.
pub const TIMELINE_ROW_HEIGHT: u32 = 44;

/// Title band and time-axis band.
const BAND: u32 = 64;

/// Y ticks per panel (at most).
const Y_TICKS: usize = 6;

/// The image size of a [`timeline`] with `panels` value panels and `rows`
/// decision rows.
pub fn timeline_size(panels: usize, rows: usize) -> (u32, u32) {
    let rows_h = if rows == 0 {
        0
    } else {
        rows as u32 * TIMELINE_ROW_HEIGHT + 24
    };
    (
        TIMELINE_WIDTH,
        2 * BAND + panels as u32 * TIMELINE_PANEL_HEIGHT + rows_h,
    )
}

/// Checks `spec`: times, lengths, categories.
fn validate(spec: &Timeline) -> Result<(), PlotError> {
    let bad = |m: String| Err(PlotError::BadArgument(m));
    if spec.panels.is_empty() && spec.rows.is_empty() {
        return Err(PlotError::EmptyData(
            "timeline: no panels and no rows".into(),
        ));
    }
    let n = spec.t.len();
    if n < 2 {
        return Err(PlotError::EmptyData(format!(
            "timeline: {n} time samples, need 2"
        )));
    }
    check_finite("timeline: t", &spec.t)?;
    if let Some(i) = spec.t.windows(2).position(|w| w[1] < w[0]) {
        return bad(format!("timeline: t decreases at sample {}", i + 1));
    }
    if !(spec.t[n - 1] > spec.t[0]) || !(spec.t[n - 1] - spec.t[0]).is_finite() {
        return bad("timeline: t spans no time (or too long a time)".into());
    }
    for p in &spec.panels {
        for s in &p.series {
            if s.values.len() != n {
                return bad(format!(
                    "timeline: panel {}: series \"{}\" has {} values, t has {n}",
                    p.y_label,
                    s.label,
                    s.values.len()
                ));
            }
        }
    }
    for r in &spec.rows {
        for &(a, b, k) in &r.spans {
            check_finite(&format!("timeline: row {}", r.label), &[a, b])?;
            if b < a || k >= spec.categories.len() {
                return bad(format!(
                    "timeline: row {}: span ({a}, {b}, category {k}) ends before it starts or \
                     names no category",
                    r.label
                ));
            }
        }
    }
    Ok(())
}

/// The padded y range of a panel from its finite values (0..1 if none).
fn y_range(p: &TimelinePanel) -> Result<(f64, f64), PlotError> {
    let values = p
        .series
        .iter()
        .flat_map(|s| s.values.iter().copied())
        .chain(p.reference.iter().map(|r| r.0))
        .filter(|v| v.is_finite());
    let (lo, hi) = min_max(values).unwrap_or((0.0, 1.0));
    plot_range(&format!("panel {}", p.y_label), lo, hi, 0.06)
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Line width of series `k` of `n`: the first thickest.
fn width(k: usize, n: usize) -> u32 {
    if n > 1 && k == 0 { 4 } else { 2 }
}

/// Writes `spec` as a PNG to `path` (size [`timeline_size`]).
///
/// # Errors
///
/// [`PlotError::EmptyData`] without panels and rows or with fewer than
/// two times; [`PlotError::BadArgument`] for a series of another length
/// than `t`, a decreasing `t`, a span that ends before it starts or names
/// no category; [`PlotError::Drawing`] if rendering or writing fails.
pub fn timeline(path: &Path, spec: &Timeline) -> Result<(), PlotError> {
    validate(spec)?;
    let n_t = spec.t.len();
    let (t0, t1) = (spec.t[0], spec.t[n_t - 1]);
    let ranges = spec
        .panels
        .iter()
        .map(y_range)
        .collect::<Result<Vec<_>, _>>()?;
    let size = timeline_size(spec.panels.len(), spec.rows.len());
    let root = canvas(path, size)?;
    let body = titled(&root, &spec.title, FIGURE_TEXT.title)?;
    let ty = FIGURE_TEXT;

    // Legends and label widths shared by every panel keep the plots aligned.
    let mut entries: Vec<Vec<(String, Swatch)>> = spec
        .panels
        .iter()
        .map(|p| {
            let n = p.series.len();
            let mut e: Vec<(String, Swatch)> = p
                .series
                .iter()
                .enumerate()
                .filter(|(_, s)| !s.label.is_empty())
                .map(|(k, s)| (s.label.clone(), Swatch::Line(color(k), width(k, n))))
                .collect();
            if let Some((_, l)) = &p.reference {
                e.push((l.clone(), Swatch::Dashed(LIMIT_RED, 2)));
            }
            e
        })
        .collect();
    // Categories no span uses stay out of the legend.
    let row_entries: Vec<(String, Swatch)> = spec
        .categories
        .iter()
        .enumerate()
        .filter(|(k, _)| spec.rows.iter().flat_map(|r| &r.spans).any(|s| s.2 == *k))
        .map(|(_, (l, c))| (l.clone(), Swatch::Fill(rgb(*c).to_rgba())))
        .collect();
    let mut widest = 0;
    for (label, _) in entries.iter().flatten().chain(&row_entries) {
        widest = widest.max(text_width(&root, label, ty.tick)?);
    }
    let legend_w = if widest == 0 { 0 } else { widest + 52 };
    let mut label_w = 0;
    for &r in &ranges {
        label_w = label_w.max(tick_label_width(&root, r, Y_TICKS, ty.tick)?);
    }
    for r in &spec.rows {
        label_w = label_w.max(text_width(&root, &r.label, ty.tick)?);
    }
    let layout = Layout {
        t: &spec.t,
        range: (t0, t1),
        legend_w,
        y_area: ty.desc + 24 + label_w,
    };

    let (_, body_h) = body.dim_in_pixel();
    let rows_h = if spec.rows.is_empty() {
        0
    } else {
        spec.rows.len() as u32 * TIMELINE_ROW_HEIGHT + 24
    };
    let n_panels = spec.panels.len() as u32;
    let panel_h = body_h
        .saturating_sub(BAND + rows_h)
        .checked_div(n_panels)
        .unwrap_or(0);
    let mut rest = body;
    for (i, (p, &y)) in spec.panels.iter().zip(&ranges).enumerate() {
        let last = i + 1 == spec.panels.len() && spec.rows.is_empty();
        let (area, below) = if last {
            (rest.clone(), rest.clone())
        } else {
            rest.split_vertically(panel_h)
        };
        rest = below;
        let legend = std::mem::take(&mut entries[i]);
        draw_panel(&area, p, &legend, y, last, &layout)?;
    }
    if !spec.rows.is_empty() {
        draw_rows(&rest, spec, &row_entries, &layout)?;
    }
    root.present().map_err(drawing)
}

/// Geometry shared by the panels of a figure.
struct Layout<'a> {
    /// Sample times.
    t: &'a [f64],
    /// The time axis.
    range: (f64, f64),
    /// Width of the legend column right of the plots.
    legend_w: u32,
    /// Width of the y label area left of the plots.
    y_area: u32,
}

/// Draws one value panel filling `area`, its legend right of it.
fn draw_panel(
    area: &Area<'_>,
    p: &TimelinePanel,
    legend: &[(String, Swatch)],
    (y0, y1): (f64, f64),
    last: bool,
    layout: &Layout<'_>,
) -> Result<(), PlotError> {
    let ty = FIGURE_TEXT;
    let (t0, t1) = layout.range;
    let mut chart = time_panel(
        area,
        (t0, t1),
        (y0, y1),
        p.y_label.as_str(),
        (last, X_DESC, BAND),
        14,
        Y_TICKS,
        (layout.legend_w, layout.y_area),
    )?;
    if let Some((v, _)) = &p.reference {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                [(t0, *v), (t1, *v)],
                7,
                4,
                LIMIT_RED.stroke_width(2),
            )))
            .map_err(drawing)?;
    }
    let n = p.series.len();
    for (k, s) in p.series.iter().enumerate() {
        let style = color(k).stroke_width(width(k, n));
        // One path per run of finite values; a lone value is a dot.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for (&t, &v) in layout.t.iter().zip(&s.values) {
            if v.is_finite() {
                if let Some(r) = runs.last_mut() {
                    r.push((t, v.clamp(y0, y1)));
                }
            } else if runs.last().is_some_and(|r| !r.is_empty()) {
                runs.push(Vec::new());
            }
        }
        for r in runs.into_iter().filter(|r| !r.is_empty()) {
            // Points on the pixel of the previous one add nothing.
            let mut kept: Vec<(f64, f64)> = Vec::with_capacity(r.len());
            let mut last_px = None;
            for p in r {
                let px = chart.backend_coord(&p);
                if last_px != Some(px) {
                    kept.push(p);
                    last_px = Some(px);
                }
            }
            if kept.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(kept[0], 2, style.filled())))
                    .map_err(drawing)?;
            } else {
                // One element per segment: plotters joins the segments of a
                // thick polyline with mitres, which spike at sharp turns
                // (noisy data).
                chart
                    .draw_series(
                        kept.windows(2)
                            .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                    )
                    .map_err(drawing)?;
            }
        }
    }
    let (w, _) = area.dim_in_pixel();
    draw_legend(
        area,
        (w as i32 - layout.legend_w as i32 - 12, 8),
        legend,
        ty.tick,
    )
}

/// The time axis description.
const X_DESC: &str = "time since the recording's first check [s]";

/// Draws the decision rows filling `area`, with the time axis below.
fn draw_rows(
    area: &Area<'_>,
    spec: &Timeline,
    legend: &[(String, Swatch)],
    layout: &Layout<'_>,
) -> Result<(), PlotError> {
    let ty = FIGURE_TEXT;
    let (t0, t1) = layout.range;
    let n = spec.rows.len() as f64;
    let mut chart = ChartBuilder::on(area)
        .margin_top(16)
        .margin_bottom(4)
        .margin_left(12)
        .margin_right(layout.legend_w + 24)
        .x_label_area_size(BAND)
        .y_label_area_size(layout.y_area)
        .build_cartesian_2d(t0..t1, 0.0..n)
        .map_err(drawing)?;
    let x_fmt = |v: &f64| fmt_tick(*v, t1 - t0);
    chart
        .configure_mesh()
        .disable_y_mesh()
        .light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(218, 218, 218))
        .max_light_lines(1)
        .axis_style(INK)
        .x_labels(14)
        .y_labels(0)
        .x_label_formatter(&x_fmt)
        .label_style(text(ty.tick))
        .axis_desc_style(text(ty.desc))
        .x_desc(X_DESC)
        .draw()
        .map_err(drawing)?;
    for (i, r) in spec.rows.iter().enumerate() {
        // Row 0 on top.
        let lo = n - 1.0 - i as f64;
        let (a, b) = (lo + 0.12, lo + 0.88);
        chart
            .draw_series(
                r.spans
                    .iter()
                    .map(|&(s, e, k)| (s.max(t0), e.min(t1), k))
                    .filter(|(s, e, _)| s <= e)
                    .filter_map(|(s, e, k)| {
                        let c = spec.categories.get(k)?.1;
                        Some(Rectangle::new([(s, a), (e, b)], rgb(c).filled()))
                    }),
            )
            .map_err(drawing)?;
        // The row's label, right-aligned left of the plot.
        let (px, py) = chart.backend_coord(&(t0, lo + 0.5));
        let (ax, ay) = area.get_base_pixel();
        let style = text(ty.tick).pos(Pos::new(HPos::Right, VPos::Center));
        area.draw_text(&r.label, &style, (px - ax - 10, py - ay))
            .map_err(drawing)?;
    }
    let (w, _) = area.dim_in_pixel();
    draw_legend(
        area,
        (w as i32 - layout.legend_w as i32 - 12, 16),
        legend,
        ty.tick,
    )
}

#[cfg(test)]
mod tests {
    use super::super::common::test_util::{check_png, temp_png};
    use super::*;

    fn spec() -> Timeline {
        let t: Vec<f64> = (0..400).map(|i| f64::from(i) * 0.01).collect();
        // Noisy, with a gap (NaN) in the middle.
        let wave: Vec<f64> = t
            .iter()
            .map(|&x| {
                if (1.5..1.8).contains(&x) {
                    f64::NAN
                } else {
                    (x * 3.0).sin() + 0.05 * (x * 400.0).sin()
                }
            })
            .collect();
        Timeline {
            title: "timeline".into(),
            t: t.clone(),
            panels: vec![TimelinePanel {
                y_label: "value [m]".into(),
                series: vec![
                    TimelineSeries {
                        label: "a".into(),
                        values: wave.clone(),
                    },
                    TimelineSeries {
                        label: "b".into(),
                        values: wave.iter().map(|v| v + 0.1).collect(),
                    },
                ],
                reference: Some((0.0, "zero".into())),
            }],
            rows: vec![DecisionRow {
                label: "row".into(),
                spans: vec![(0.0, 1.0, 0), (1.0, 3.99, 1)],
            }],
            categories: vec![
                ("stop".into(), [214, 39, 40]),
                ("go".into(), [170, 220, 170]),
            ],
        }
    }

    #[test]
    fn a_timeline_with_gaps_and_rows_is_drawn() {
        let path = temp_png("timeline");
        assert_eq!(timeline(&path, &spec()), Ok(()));
        check_png(&path, "timeline", timeline_size(1, 1));
    }

    #[test]
    fn a_span_naming_no_category_is_refused() {
        let mut sut = spec();
        sut.rows[0].spans.push((0.0, 1.0, 7));
        assert!(matches!(
            timeline(Path::new("/nonexistent/x.png"), &sut),
            Err(PlotError::BadArgument(_))
        ));
    }
}
