//! Latency histograms: bucket counts as bars on logarithmic axes, with
//! labelled vertical lines at chosen percentiles (p50, p99, p99.9, max).
//!
//! Both axes are logarithmic: latencies span decades (a few µs typical, ms
//! tails), and so do counts (millions of cycles, a handful of slow ones).
//! Buckets come as `(upper edge, count)`, as an HDR histogram iterates
//! them; bucket `i` spans from the previous upper edge to its own. The
//! first bucket has no previous edge and is given the same logarithmic
//! width as the second (`e₀²/e₁`; half its edge if it is the only one).
//! Buckets with a count of zero draw nothing (log scale), but still bound
//! their neighbours.
//!
//! Percentile labels (`"p99 = 41.2 µs"`) sit in one row above the plot, in
//! the order of their lines, pushed apart where they would overlap (and set
//! smaller if they cannot all fit), each joined to its line by a leader.

use std::path::Path;

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::combinators::{LogCoord, WithKeyPoints};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::common::{
    Area, FIGURE_TEXT, INK, canvas, check_finite, color, fmt_num, log_ticks, text, text_width,
    titled,
};
use super::error::drawing;

/// Size of a [`latency_histogram`] image in pixels.
pub const HISTOGRAM_SIZE: (u32, u32) = (1200, 800);

/// Height of the row of percentile labels above the plot.
const LABEL_ROW: u32 = 28;

/// Height of the leaders between labels and plot.
const LEADER: u32 = 22;

/// Horizontal space between percentile labels.
const LABEL_GAP: u32 = 14;

/// Writes a histogram of latencies as a PNG to `path` ([`HISTOGRAM_SIZE`]).
///
/// `values_us`: buckets `(upper edge in µs, count)` with strictly
/// increasing, positive edges, as an HDR histogram iterates them; a bucket
/// spans from the previous edge to its own, the first one as wide (on the
/// log axis) as the second. Zero counts draw no bar. `percentiles`:
/// `(name, latency in µs)` drawn as labelled vertical lines, e.g.
/// `("p99", 41.2)`, `("max", 180.0)`; the x axis extends to include them.
/// Both axes are logarithmic.
///
/// # Errors
///
/// [`PlotError::EmptyData`] if there are no buckets or every count is zero;
/// [`PlotError::BadArgument`] for a non-finite or non-positive edge or
/// percentile, or edges that do not increase; [`PlotError::Drawing`] if
/// rendering or writing the file fails.
pub fn latency_histogram(
    path: &Path,
    title: &str,
    values_us: &[(f64, u64)],
    percentiles: &[(String, f64)],
) -> Result<(), PlotError> {
    let bars = buckets(values_us)?;
    for (name, v) in percentiles {
        if !(v.is_finite() && *v > 0.0) {
            return Err(PlotError::BadArgument(format!(
                "latency histogram: percentile \"{name}\" = {v} is not a positive latency"
            )));
        }
    }
    let max_count = bars.iter().map(|b| b.2).max().unwrap_or(1);

    // Axis ranges: all buckets and percentiles, a little margin (log).
    let x_lo = bars
        .iter()
        .map(|b| b.0)
        .chain(percentiles.iter().map(|p| p.1))
        .fold(f64::INFINITY, f64::min);
    let x_hi = bars
        .iter()
        .map(|b| b.1)
        .chain(percentiles.iter().map(|p| p.1))
        .fold(0.0, f64::max);
    let (x0, x1) = (x_lo / 1.25, x_hi * 1.25);
    let (y0, y1): (f64, f64) = (0.6, max_count as f64 * 2.0);
    if !x1.is_finite() {
        return Err(PlotError::BadArgument(format!(
            "latency histogram: latencies up to {x_hi} µs are too large to plot"
        )));
    }

    let root = canvas(path, HISTOGRAM_SIZE)?;
    let body = titled(&root, title, FIGURE_TEXT.title)?;
    let ty = FIGURE_TEXT;

    // Percentile label layout: x positions depend only on the horizontal
    // geometry, so a throw-away chart without a top margin gives them.
    let probe = log_log_chart(&body, 0, (x0, x1), (y0, y1))?;
    let xs: Vec<i32> = percentiles
        .iter()
        .map(|(_, v)| probe.backend_coord(&(*v, y1)).0)
        .collect();
    drop(probe);
    let texts: Vec<String> = percentiles
        .iter()
        .map(|(name, v)| format!("{name} = {} µs", fmt_num(*v)))
        .collect();

    // One row of labels, in the order of their lines, pushed apart where
    // they would overlap; smaller text if they do not fit side by side.
    let (img_w, _) = HISTOGRAM_SIZE;
    let mut size = ty.tick;
    let (centres, widths) = loop {
        let widths = texts
            .iter()
            .map(|t| text_width(&root, t, size))
            .collect::<Result<Vec<_>, _>>()?;
        let needed: u32 = widths.iter().map(|w| w + LABEL_GAP).sum();
        if needed + 2 * LABEL_GAP <= img_w || size <= 12 {
            break (spread(&xs, &widths, img_w), widths);
        }
        size -= 1;
    };
    let band = if texts.is_empty() {
        0
    } else {
        LABEL_ROW + LEADER
    };

    let mut chart = log_log_chart(&body, 10 + band, (x0, x1), (y0, y1))?;
    let y_fmt = |v: &f64| fmt_num(*v);
    let x_fmt = |v: &f64| fmt_num(*v);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(210, 210, 210))
        .axis_style(INK)
        .label_style(text(ty.tick))
        .axis_desc_style(text(ty.desc))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc("time [µs], log scale")
        .y_desc("count (log scale)")
        .draw()
        .map_err(drawing)?;

    let fill = color(0);
    chart
        .draw_series(bars.iter().map(|&(lo, hi, c)| {
            Rectangle::new([(lo, y0), (hi, c as f64)], fill.mix(0.85).filled())
        }))
        .map_err(drawing)?;

    // Percentile lines through the plot, a leader up to each label.
    let (_, plot_top) = chart.backend_coord(&(x0, y1));
    let (_, plot_bottom) = chart.backend_coord(&(x0, y0));
    let label_bottom = plot_top - LEADER as i32;
    for (k, ((label, (_, v)), (&cx, _))) in texts
        .iter()
        .zip(percentiles)
        .zip(centres.iter().zip(&widths))
        .enumerate()
    {
        let c = color(k + 1);
        let (px, _) = chart.backend_coord(&(*v, y1));
        root.draw(&DashedPathElement::new(
            [(px, plot_bottom), (px, plot_top)],
            7,
            4,
            c.stroke_width(2),
        ))
        .map_err(drawing)?;
        root.draw(&PathElement::new(
            [(px, plot_top), (cx, label_bottom + 2)],
            c.stroke_width(1),
        ))
        .map_err(drawing)?;
        let style = text(size)
            .color(&c)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        root.draw(&Text::new(label.clone(), (cx, label_bottom), style))
            .map_err(drawing)?;
    }
    root.present().map_err(drawing)
}

/// A chart with both axes logarithmic, its ticks from [`log_ticks`].
type LogLogChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<WithKeyPoints<LogCoord<f64>>, WithKeyPoints<LogCoord<f64>>>,
>;

/// Builds the histogram's chart on `area`, `top` pixels below its top
/// edge; the horizontal geometry does not depend on `top`.
fn log_log_chart<'a, 'b>(
    area: &'a Area<'b>,
    top: u32,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<LogLogChart<'a, 'b>, PlotError> {
    let ty = FIGURE_TEXT;
    let (x_ticks, x_light) = log_ticks(x0, x1);
    let (mut y_ticks, y_light) = log_ticks(y0.max(1.0), y1);
    y_ticks.retain(|v| v.fract() == 0.0); // counts are whole
    let mut y_labels = 0;
    for &v in &y_ticks {
        y_labels = y_labels.max(text_width(area, &fmt_num(v), ty.tick)?);
    }
    ChartBuilder::on(area)
        .margin_top(top)
        .margin_left(12)
        .margin_right(40)
        .margin_bottom(8)
        .x_label_area_size(ty.desc * 2 + ty.tick + 12)
        .y_label_area_size(ty.desc + 24 + y_labels)
        .build_cartesian_2d(
            (x0..x1)
                .log_scale()
                .with_key_points(x_ticks)
                .with_light_points(x_light),
            (y0..y1)
                .log_scale()
                .with_key_points(y_ticks)
                .with_light_points(y_light),
        )
        .map_err(drawing)
}

/// Checks the buckets and returns the drawn ones as `(lower, upper, count)`.
fn buckets(values_us: &[(f64, u64)]) -> Result<Vec<(f64, f64, u64)>, PlotError> {
    if values_us.is_empty() {
        return Err(PlotError::EmptyData("latency histogram: no buckets".into()));
    }
    let edges: Vec<f64> = values_us.iter().map(|b| b.0).collect();
    check_finite("latency histogram: bucket edges", &edges)?;
    if let Some(i) = edges.iter().position(|&e| !(e > 0.0)) {
        return Err(PlotError::BadArgument(format!(
            "latency histogram: bucket edge {i} = {} is not positive (log axis)",
            edges[i]
        )));
    }
    if let Some(i) = edges.windows(2).position(|w| !(w[1] > w[0])) {
        return Err(PlotError::BadArgument(format!(
            "latency histogram: bucket edges do not increase at bucket {}",
            i + 1
        )));
    }
    let first_lo = match edges.as_slice() {
        [e0, e1, ..] => e0 * e0 / e1,
        [e0] => e0 / 2.0,
        [] => return Err(PlotError::EmptyData("latency histogram: no buckets".into())),
    };
    let bars: Vec<(f64, f64, u64)> = values_us
        .iter()
        .enumerate()
        .map(|(i, &(hi, c))| (if i == 0 { first_lo } else { edges[i - 1] }, hi, c))
        .filter(|b| b.2 > 0)
        .collect();
    if bars.is_empty() {
        return Err(PlotError::EmptyData(
            "latency histogram: every count is zero".into(),
        ));
    }
    Ok(bars)
}

/// Centres for labels of `widths` wanted at `xs` (their lines), on an
/// image `image_w` wide, [`LABEL_GAP`] apart and in the order of `xs`.
/// Labels that would overlap form a cluster, laid out side by side and
/// centred on its members' lines (least-squares); clusters that then
/// overlap merge. Finally the labels are pushed inside the image edges.
fn spread(xs: &[i32], widths: &[u32], image_w: u32) -> Vec<i32> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by_key(|&i| xs[i]);
    let gap = f64::from(LABEL_GAP);
    // A cluster: its members (in order), their offsets from the cluster's
    // left end to their centres, its total width and its left end.
    struct Cluster {
        members: Vec<usize>,
        offsets: Vec<f64>,
        width: f64,
        left: f64,
    }
    let place = |c: &mut Cluster| {
        let n = c.members.len() as f64;
        c.left = c
            .members
            .iter()
            .zip(&c.offsets)
            .map(|(&i, o)| f64::from(xs[i]) - o)
            .sum::<f64>()
            / n;
    };
    let mut clusters: Vec<Cluster> = Vec::new();
    for &i in &order {
        let w = f64::from(widths[i]);
        let mut c = Cluster {
            members: vec![i],
            offsets: vec![w / 2.0],
            width: w,
            left: 0.0,
        };
        place(&mut c);
        while let Some(prev) = clusters.last() {
            if prev.left + prev.width + gap <= c.left {
                break;
            }
            let Some(mut prev) = clusters.pop() else {
                break;
            };
            let shift = prev.width + gap;
            prev.members.extend(&c.members);
            prev.offsets.extend(c.offsets.iter().map(|o| o + shift));
            prev.width += gap + c.width;
            place(&mut prev);
            c = prev;
        }
        clusters.push(c);
    }
    let mut centre = vec![0i32; xs.len()];
    for c in &clusters {
        for (&i, o) in c.members.iter().zip(&c.offsets) {
            centre[i] = (c.left + o).round() as i32;
        }
    }
    // Push right from the left edge, then back left from the right edge.
    let gap = LABEL_GAP as i32;
    let half = |i: usize| widths[i] as i32 / 2;
    let mut min_left = gap;
    for &i in &order {
        centre[i] = centre[i].max(min_left + half(i));
        min_left = centre[i] + widths[i] as i32 - half(i) + gap;
    }
    let mut max_right = image_w as i32 - gap;
    for &i in order.iter().rev() {
        centre[i] = centre[i].min(max_right - (widths[i] as i32 - half(i)));
        max_right = centre[i] - half(i) - gap;
    }
    centre
}

#[cfg(test)]
mod tests {
    use super::super::common::test_util::{Noise, check_png, temp_png};
    use super::*;

    /// Buckets and percentiles.
    type Sample = (Vec<(f64, u64)>, Vec<(String, f64)>);

    /// Cycle latencies: log-normal around 18 µs with a slow tail, bucketed
    /// like an HDR histogram with 2 significant digits.
    fn sample() -> Sample {
        let mut noise = Noise::new(3);
        let mut v: Vec<f64> = (0..200_000)
            .map(|_| {
                let base = (18f64.ln() + 0.25 * noise.normal()).exp();
                if noise.uniform() < 0.002 {
                    base * (4.0 + 20.0 * noise.uniform())
                } else {
                    base
                }
            })
            .collect();
        v.sort_by(f64::total_cmp);
        let pct = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
        let percentiles = vec![
            ("p50".to_string(), pct(0.5)),
            ("p99".to_string(), pct(0.99)),
            ("p99.9".to_string(), pct(0.999)),
            ("max".to_string(), v[v.len() - 1]),
        ];
        let mut buckets: Vec<(f64, u64)> = Vec::new();
        let mut edge: f64 = 1.0;
        let mut i = 0;
        while i < v.len() {
            let step = 10f64.powf(edge.log10().floor() - 1.0).max(1.0);
            edge += step;
            let start = i;
            while i < v.len() && v[i] <= edge {
                i += 1;
            }
            buckets.push((edge, (i - start) as u64));
        }
        (buckets, percentiles)
    }

    #[test]
    fn histogram_writes_a_png() {
        let (buckets, percentiles) = sample();
        let path = temp_png("histogram");
        latency_histogram(
            &path,
            "Cycle latency, 200 000 cycles",
            &buckets,
            &percentiles,
        )
        .unwrap();
        check_png(&path, "histogram", HISTOGRAM_SIZE);
    }

    #[test]
    fn histogram_with_close_percentiles_and_one_bucket() {
        let path = temp_png("histogram_tight");
        let buckets = [(10.0, 0), (11.0, 5), (12.0, 1000), (13.0, 0), (14.0, 3)];
        let pct = [
            ("p50", 12.0),
            ("p90", 12.2),
            ("p99", 12.5),
            ("p99.9", 13.9),
            ("max", 14.0),
        ]
        .map(|(n, v)| (n.to_string(), v));
        latency_histogram(&path, "Tight distribution", &buckets, &pct).unwrap();
        check_png(&path, "histogram_tight", HISTOGRAM_SIZE);

        let path = temp_png("histogram_one");
        latency_histogram(&path, "One bucket", &[(50.0, 7)], &[]).unwrap();
        check_png(&path, "histogram_one", HISTOGRAM_SIZE);
    }

    #[test]
    fn first_bucket_width_and_zero_counts() {
        let b = buckets(&[(10.0, 1), (20.0, 0), (40.0, 2)]).unwrap();
        assert_eq!(b, vec![(5.0, 10.0, 1), (20.0, 40.0, 2)]);
        assert_eq!(buckets(&[(8.0, 3)]).unwrap(), vec![(4.0, 8.0, 3)]);
    }

    #[test]
    fn labels_are_pushed_apart_in_order() {
        // Widths 100, gap 14: centres at least 114 apart, inside 0..1200.
        // The first three overlap: laid side by side, centred on the mean
        // of 300 − 50, 350 − 164 and 380 − 278 (left end 179.33).
        let c = spread(&[300, 350, 600, 380], &[100; 4], 1200);
        assert_eq!(c, vec![229, 343, 600, 457]);
        // Apart, labels stay over their lines.
        assert_eq!(spread(&[200, 500], &[100, 100], 1200), vec![200, 500]);
        // At the right edge they are pushed back left.
        let c = spread(&[1190, 1195], &[100, 100], 1200);
        assert_eq!(c, vec![1022, 1136]);
        // At the left edge, right.
        assert_eq!(spread(&[0], &[100], 1200), vec![64]);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let path = temp_png("histogram_bad");
        let h = |b: &[(f64, u64)], p: &[(String, f64)]| latency_histogram(&path, "t", b, p);
        assert!(matches!(h(&[], &[]), Err(PlotError::EmptyData(_))));
        assert!(matches!(
            h(&[(1.0, 0), (2.0, 0)], &[]),
            Err(PlotError::EmptyData(_))
        ));
        assert!(matches!(
            h(&[(0.0, 1)], &[]),
            Err(PlotError::BadArgument(_))
        ));
        assert!(matches!(
            h(&[(2.0, 1), (2.0, 1)], &[]),
            Err(PlotError::BadArgument(_))
        ));
        assert!(matches!(
            h(&[(f64::NAN, 1)], &[]),
            Err(PlotError::BadArgument(_))
        ));
        let p = [("p50".to_string(), -1.0)];
        assert!(matches!(h(&[(2.0, 1)], &p), Err(PlotError::BadArgument(m)) if m.contains("p50")));
        assert!(matches!(
            h(&[(1.5e308, 1)], &[]),
            Err(PlotError::BadArgument(_))
        ));
        assert!(!path.exists(), "nothing is written for bad input");
    }
}
