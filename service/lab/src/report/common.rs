//! Shared pieces of the report figures: colours, text sizes, titles, axis
//! ranges and ticks, number formatting and input checks.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::error::drawing;
use super::font::{FONT_FAMILY, ensure_font};

/// The drawing area every figure is drawn on: a PNG file.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Line colours (Tableau 10 without its red, which marks limits).
pub(crate) const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour of limit lines.
pub(crate) const LIMIT_RED: RGBColor = RGBColor(214, 39, 40);

/// Dark grey for text and axes.
pub(crate) const INK: RGBColor = RGBColor(40, 40, 40);

/// The `i`-th palette colour, cycling.
pub(crate) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Text sizes in pixels for one figure or panel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Typography {
    /// Figure or panel title.
    pub title: u32,
    /// Axis descriptions.
    pub desc: u32,
    /// Tick labels and legend entries.
    pub tick: u32,
}

/// Sizes for a single 1200 × 800 figure.
pub(crate) const FIGURE_TEXT: Typography = Typography {
    title: 32,
    desc: 24,
    tick: 20,
};

/// Sizes for one panel of a grid.
pub(crate) const PANEL_TEXT: Typography = Typography {
    title: 24,
    desc: 21,
    tick: 18,
};

/// A text style of the embedded font.
pub(crate) fn text(size: u32) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().color(&INK)
}

/// Registers the font and opens a white `w × h` PNG canvas at `path`.
pub(crate) fn canvas(path: &Path, (w, h): (u32, u32)) -> Result<Area<'_>, PlotError> {
    ensure_font()?;
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(drawing)?;
    Ok(root)
}

/// Draws `title` centred at the top of `area` and returns the area below.
pub(crate) fn titled<'a>(area: &Area<'a>, title: &str, size: u32) -> Result<Area<'a>, PlotError> {
    if title.is_empty() {
        return Ok(area.clone());
    }
    let style = text(size).pos(Pos::new(HPos::Center, VPos::Top));
    let (w, _) = area.dim_in_pixel();
    let pad = (size / 2).max(6);
    let (_, th) = area.estimate_text_size(title, &style).map_err(drawing)?;
    area.draw_text(title, &style, (w as i32 / 2, pad as i32))
        .map_err(drawing)?;
    let (_, rest) = area.split_vertically(th + 2 * pad);
    Ok(rest)
}

/// Width in pixels of `s` in the embedded font at `size` (0 for "").
pub(crate) fn text_width(area: &Area<'_>, s: &str, size: u32) -> Result<u32, PlotError> {
    if s.is_empty() {
        return Ok(0);
    }
    Ok(area.estimate_text_size(s, &text(size)).map_err(drawing)?.0)
}

/// `lo..hi` widened by `frac` of its span on both sides; a degenerate span
/// (all values equal) is widened to a visible one around the value.
pub(crate) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) {
        (lo - frac * span, hi + frac * span)
    } else {
        let half = (lo.abs() * 0.1).max(1e-3).max(f64::MIN_POSITIVE);
        (lo - half, hi + half)
    }
}

/// The axis range for data from `lo` to `hi`: [`padded`] by `frac`, and
/// finite; `what` names the data in the error.
pub(crate) fn plot_range(what: &str, lo: f64, hi: f64, frac: f64) -> Result<(f64, f64), PlotError> {
    let (a, b) = padded(lo, hi, frac);
    if a.is_finite() && b.is_finite() && (b - a).is_finite() && b > a {
        Ok((a, b))
    } else {
        Err(PlotError::BadArgument(format!(
            "{what}: values from {lo} to {hi} span too wide a range to plot"
        )))
    }
}

/// Minimum and maximum of the values (`None` if there are none).
pub(crate) fn min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values.into_iter().fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Rejects a non-finite value in `values`; `what` names them in the error.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<(), PlotError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PlotError::BadArgument(format!(
            "{what}: value {i} is not finite ({})",
            values[i]
        ))),
    }
}

/// The axes of one panel of a figure over time: `t` on x (tick labels and
/// `x_desc` only on the `last` panel, in a band of `x_band` px), `y` on y
/// with `y_label`, light grid, `legend_w` px kept free on the right for
/// the legend. The panels of `time_series` and `timeline` share it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn time_panel<'a, 'b>(
    area: &'a Area<'b>,
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
    y_label: &str,
    (last, x_desc, x_band): (bool, &str, u32),
    x_labels: usize,
    y_labels: usize,
    (legend_w, y_area): (u32, u32),
) -> Result<
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    PlotError,
> {
    let ty = FIGURE_TEXT;
    let mut chart = ChartBuilder::on(area)
        .margin_top(8)
        .margin_bottom(if last { 4 } else { 8 })
        .margin_left(12)
        .margin_right(legend_w + 24)
        .x_label_area_size(if last { x_band } else { 0 })
        .y_label_area_size(y_area)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(drawing)?;
    let x_fmt = |v: &f64| fmt_tick(*v, t1 - t0);
    let y_fmt = |v: &f64| fmt_tick(*v, y1 - y0);
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(242, 242, 242))
        .bold_line_style(RGBColor(218, 218, 218))
        .max_light_lines(1)
        .axis_style(INK)
        .x_labels(x_labels)
        .y_labels(y_labels)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(text(ty.tick))
        .axis_desc_style(text(ty.desc))
        .y_desc(y_label);
    if last {
        mesh.x_desc(x_desc);
    }
    mesh.draw().map_err(drawing)?;
    Ok(chart)
}

/// The label of a linear-axis tick `v` on an axis spanning `span`: the
/// fewest decimals that show the value (to a millionth of the span), no
/// trailing zeros, a real minus sign, never "−0".
pub(crate) fn fmt_tick(v: f64, span: f64) -> String {
    let tol = (span.abs() * 1e-6).max(f64::MIN_POSITIVE);
    if v.abs() <= tol {
        return "0".to_string();
    }
    let mut out = format!("{v:.8}");
    for d in 0..=8 {
        let s = format!("{v:.d$}");
        if s.parse::<f64>().is_ok_and(|r| (r - v).abs() <= tol) {
            out = s;
            break;
        }
    }
    out.replacen('-', "−", 1)
}

/// Width in pixels of the widest tick label a linear axis over `lo..hi`
/// with about `ticks` ticks can have.
pub(crate) fn tick_label_width(
    area: &Area<'_>,
    (lo, hi): (f64, f64),
    ticks: usize,
    size: u32,
) -> Result<u32, PlotError> {
    let span = hi - lo;
    let step = nice_step(span, ticks);
    let round = |v: f64| (v / step).round() * step;
    let candidates = [
        round(lo),
        round(hi),
        round(lo) + step / 2.0,
        round(hi) - step / 2.0,
    ];
    candidates
        .iter()
        .map(|&v| text_width(area, &fmt_tick(v, span), size))
        .try_fold(0, |m, w| w.map(|w| m.max(w)))
}

/// A 1-2-5 step giving at most `ticks` ticks over `span`.
fn nice_step(span: f64, ticks: usize) -> f64 {
    if !(span > 0.0) || ticks < 2 {
        return 1.0;
    }
    let base = 10f64.powf((span / ticks as f64).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * base)
        .find(|s| (span / s).floor() + 1.0 <= ticks as f64)
        .unwrap_or(10.0 * base)
}

/// What a legend entry shows left of its label.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Swatch {
    /// A solid line of this colour and width.
    Line(RGBColor, u32),
    /// A dashed line of this colour and width.
    Dashed(RGBColor, u32),
    /// A dotted thin line.
    Dotted(RGBColor),
    /// A filled rectangle.
    Fill(RGBAColor),
}

/// Draws a legend box with its top-left corner at `(x, y)` of `area`.
pub(crate) fn draw_legend(
    area: &Area<'_>,
    (x, y): (i32, i32),
    entries: &[(String, Swatch)],
    size: u32,
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let row = (size as f64 * 1.35).round() as i32;
    let (pad, swatch, gap) = (8, 28, 8);
    let widest = entries
        .iter()
        .map(|(l, _)| text_width(area, l, size))
        .try_fold(0, |m, w| w.map(|w| m.max(w)))?;
    let (w, h) = (
        2 * pad + swatch + gap + widest as i32,
        2 * pad + row * entries.len() as i32,
    );
    let frame = [(x, y), (x + w, y + h)];
    area.draw(&Rectangle::new(frame, WHITE.filled()))
        .map_err(drawing)?;
    area.draw(&Rectangle::new(frame, RGBColor(190, 190, 190)))
        .map_err(drawing)?;
    let style = text(size).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (label, sw)) in entries.iter().enumerate() {
        let cy = y + pad + row * i as i32 + row / 2;
        let (x0, x1) = (x + pad, x + pad + swatch);
        match *sw {
            Swatch::Line(c, wd) => area
                .draw(&PathElement::new([(x0, cy), (x1, cy)], c.stroke_width(wd)))
                .map_err(drawing)?,
            Swatch::Dashed(c, wd) => area
                .draw(&DashedPathElement::new(
                    [(x0, cy), (x1, cy)],
                    7,
                    4,
                    c.stroke_width(wd),
                ))
                .map_err(drawing)?,
            Swatch::Dotted(c) => area
                .draw(&DashedPathElement::new(
                    [(x0, cy), (x1, cy)],
                    3,
                    4,
                    c.stroke_width(1),
                ))
                .map_err(drawing)?,
            Swatch::Fill(c) => area
                .draw(&Rectangle::new(
                    [(x0, cy - row / 3), (x1, cy + row / 3)],
                    c.filled(),
                ))
                .map_err(drawing)?,
        }
        area.draw(&Text::new(label.clone(), (x1 + gap, cy), style.clone()))
            .map_err(drawing)?;
    }
    Ok(())
}

/// Logarithmic tick positions between `lo` and `hi` (both > 0): labelled
/// ticks at linear 1-2-5 steps for spans under 0.6 decades, at 1, 1.5, 2, 3,
/// 4, 5, 6 and 8 times a decade up to 1.3 decades, at 1-2-5 times a decade up to 2.5, at decades
/// for longer spans (every second or third decade beyond 8 or 16); and
/// unlabelled grid lines at the 1…9 multiples up to 8 decades.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let decades = (hi / lo).log10();
    let first = lo.log10().floor() as i32;
    let last = hi.log10().ceil() as i32;
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let mut bold = Vec::new();
    let mut light = Vec::new();
    if decades < 0.6 {
        // Too narrow for round multiples of decades: linear 1-2-5 steps.
        let step = nice_step(hi - lo, 8);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        let bold = (first..=last)
            .map(|k| k as f64 * step)
            .filter(|&v| v > 0.0)
            .collect();
        return (bold, Vec::new());
    }
    let mults: &[f64] = if decades <= 1.3 {
        &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0]
    } else if decades <= 2.5 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let stride = if decades > 16.0 {
        3
    } else if decades > 8.0 {
        2
    } else {
        1
    };
    for e in first..=last {
        let base = 10f64.powi(e);
        for &m in mults {
            let v = m * base;
            if inside(v) && (m != 1.0 || (e - first) % stride == 0) {
                bold.push(v);
            }
        }
        if decades <= 8.0 {
            for m in 1..10 {
                let v = f64::from(m) * base;
                if inside(v) {
                    light.push(v);
                }
            }
        }
    }
    (bold, light)
}

/// A compact label for a number: up to three significant digits below
/// 1000, whole numbers above, digits grouped by thin spaces from 10 000.
pub(crate) fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a >= 1000.0 {
        let s = format!("{:.0}", a);
        let grouped = if a >= 10_000.0 { group_digits(&s) } else { s };
        if v < 0.0 {
            format!("−{grouped}")
        } else {
            grouped
        }
    } else if a == 0.0 {
        "0".to_string()
    } else {
        let digits = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{:.*}", digits, v);
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        s.replacen('-', "−", 1)
    }
}

/// "1234567" → "1 234 567" with thin spaces.
fn group_digits(s: &str) -> String {
    let n = s.len();
    let mut out = String::with_capacity(n + n / 3 * 3);
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (n - i).is_multiple_of(3) {
            out.push('\u{2009}');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Temporary PNG paths, PNG checks and deterministic noise for tests.

    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static COUNTER: AtomicUsize = AtomicUsize::new(0);

    /// A fresh path `<tmp>/ssm-report-<pid>-<n>-<name>.png`.
    pub fn temp_png(name: &str) -> PathBuf {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        std::env::temp_dir().join(format!("ssm-report-{}-{n}-{name}.png", std::process::id()))
    }

    /// Asserts `path` is a PNG of more than 5 KB with the given size, then
    /// copies it to `$SSM_PLOT_SAMPLES_DIR/<name>.png` if that variable is
    /// set, and deletes it.
    pub fn check_png(path: &std::path::Path, name: &str, (w, h): (u32, u32)) {
        let bytes = std::fs::read(path).expect("the PNG was written");
        assert!(bytes.len() > 5 * 1024, "{name}: only {} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}: PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let be =
            |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        assert_eq!((be(16), be(20)), (w, h), "{name}: image size");
        if let Some(dir) = std::env::var_os("SSM_PLOT_SAMPLES_DIR") {
            let dir = PathBuf::from(dir);
            std::fs::create_dir_all(&dir).expect("samples dir");
            std::fs::copy(path, dir.join(format!("{name}.png"))).expect("copy sample");
        }
        let _ = std::fs::remove_file(path);
    }

    /// A small deterministic generator (SplitMix64) for test data.
    pub struct Noise(u64);

    impl Noise {
        /// A generator from a seed.
        pub fn new(seed: u64) -> Self {
            Self(seed)
        }

        /// Uniform in `[0, 1)`.
        pub fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }

        /// Standard normal (Box–Muller).
        pub fn normal(&mut self) -> f64 {
            let u1 = self.uniform().max(1e-300);
            let u2 = self.uniform();
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_formatted_compactly() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(1.0), "1");
        assert_eq!(fmt_num(2.5), "2.5");
        assert_eq!(fmt_num(12.345), "12.3");
        assert_eq!(fmt_num(0.012345), "0.0123");
        assert_eq!(fmt_num(500.0), "500");
        assert_eq!(fmt_num(1234.4), "1234");
        assert_eq!(fmt_num(1_234_567.0), "1\u{2009}234\u{2009}567");
        assert_eq!(fmt_num(-3.25), "−3.25");
    }

    #[test]
    fn log_ticks_follow_the_span() {
        let (bold, _) = log_ticks(3.0, 120.0);
        assert_eq!(bold, vec![5.0, 10.0, 20.0, 50.0, 100.0]);
        let (bold, light) = log_ticks(1.0, 1e5);
        assert_eq!(bold, vec![1.0, 10.0, 100.0, 1e3, 1e4, 1e5]);
        assert!(light.contains(&2.0) && light.contains(&9e4));
    }

    #[test]
    fn ticks_show_just_enough_decimals() {
        assert_eq!(fmt_tick(220.0, 100.0), "220");
        assert_eq!(fmt_tick(2.5, 10.0), "2.5");
        assert_eq!(fmt_tick(-0.25, 1.0), "−0.25");
        assert_eq!(fmt_tick(1e-17, 1.0), "0");
        assert_eq!(fmt_tick(0.30000000000000004, 1.0), "0.3");
        assert_eq!(nice_step(100.0, 8), 20.0);
        assert_eq!(nice_step(1.0, 11), 0.1);
        assert_eq!(nice_step(3.0, 6), 1.0);
    }

    #[test]
    fn narrow_log_spans_get_finer_ticks() {
        let (bold, _) = log_ticks(7.3, 17.5);
        assert_eq!(bold, vec![8.0, 10.0, 12.0, 14.0, 16.0]);
        let (bold, _) = log_ticks(4.0, 60.0);
        assert_eq!(
            bold,
            vec![4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
    }

    #[test]
    fn ranges_must_stay_finite() {
        assert_eq!(plot_range("x", 0.0, 10.0, 0.1), Ok((-1.0, 11.0)));
        assert!(matches!(
            plot_range("x", -1e308, 1e308, 0.1),
            Err(PlotError::BadArgument(_))
        ));
    }

    #[test]
    fn degenerate_ranges_are_widened() {
        let (lo, hi) = padded(2.0, 2.0, 0.05);
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded(0.0, 10.0, 0.1);
        assert_eq!((lo, hi), (-1.0, 11.0));
    }
}
