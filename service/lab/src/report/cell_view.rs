//! A cell at one moment: capsules (robot, safety zones, humans) and
//! polylines (e.g. a stop's swept path) in three orthographic views side
//! by side: top (x–y), front (x–z) and side (y–z), all to the same scale
//! (equal aspect, metres on every axis), with one legend below.
//!
//! The orthographic projection of a capsule (a segment inflated by a
//! radius) is exactly the projected segment inflated by the same radius:
//! a "stadium", drawn as one polygon.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use super::common::{
    Area, FIGURE_TEXT, INK, Swatch, canvas, check_finite, draw_legend, fmt_tick, text, text_width,
    titled,
};
use super::error::drawing;

/// A capsule: the segment from `a` to `b` inflated by `radius` (m, one
/// frame for all, e.g. the robot's base frame).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CellCapsule {
    /// First end.
    pub a: [f64; 3],
    /// Second end.
    pub b: [f64; 3],
    /// Radius.
    pub radius: f64,
}

/// One layer of a [`CellView`], drawn in order (later on top).
#[derive(Debug, Clone, PartialEq)]
pub enum CellLayer {
    /// Capsules filled with `color` at opacity `fill` (0..=1) and
    /// outlined (dashed if `dashed`).
    Capsules {
        /// Legend label (empty: not in the legend).
        label: String,
        /// RGB colour.
        color: [u8; 3],
        /// Fill opacity, 0 (outline only) to 1.
        fill: f64,
        /// Dashed outline.
        dashed: bool,
        /// The capsules.
        capsules: Vec<CellCapsule>,
    },
    /// Polylines of `width` pixels.
    Lines {
        /// Legend label (empty: not in the legend).
        label: String,
        /// RGB colour.
        color: [u8; 3],
        /// Line width in pixels.
        width: u32,
        /// The polylines (each at least two points).
        lines: Vec<Vec<[f64; 3]>>,
    },
}

/// A figure of a cell in three views.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellView {
    /// Title (first line, large).
    pub title: String,
    /// Second title line (smaller; empty: none).
    pub subtitle: String,
    /// The layers.
    pub layers: Vec<CellLayer>,
}

/// The image size of a [`cell_view`].
pub const CELL_VIEW_SIZE: (u32, u32) = (1950, 900);

/// The three views: name, horizontal and vertical coordinate.
const VIEWS: [(&str, usize, usize); 3] = [
    ("top view (x–y)", 0, 1),
    ("front view (x–z)", 0, 2),
    ("side view (y–z)", 1, 2),
];

const AXES: [&str; 3] = ["x [m]", "y [m]", "z [m]"];

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Checks every number is finite and every radius non-negative.
fn validate(spec: &CellView) -> Result<(), PlotError> {
    let mut any = false;
    for l in &spec.layers {
        match l {
            CellLayer::Capsules {
                label,
                fill,
                capsules,
                ..
            } => {
                check_finite(&format!("cell view: {label}: fill"), &[*fill])?;
                for c in capsules {
                    let v: Vec<f64> = c.a.iter().chain(&c.b).copied().chain([c.radius]).collect();
                    check_finite(&format!("cell view: {label}"), &v)?;
                    if c.radius < 0.0 {
                        return Err(PlotError::BadArgument(format!(
                            "cell view: {label}: negative radius {}",
                            c.radius
                        )));
                    }
                    any = true;
                }
            }
            CellLayer::Lines { label, lines, .. } => {
                for p in lines.iter().flatten() {
                    check_finite(&format!("cell view: {label}"), p)?;
                    any = true;
                }
            }
        }
    }
    if any {
        Ok(())
    } else {
        Err(PlotError::EmptyData(
            "cell view: no capsule and no line".into(),
        ))
    }
}

/// The bounding box of everything drawn.
fn bounds(spec: &CellView) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut add = |p: &[f64; 3], r: f64| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k] - r);
            hi[k] = hi[k].max(p[k] + r);
        }
    };
    for l in &spec.layers {
        match l {
            CellLayer::Capsules { capsules, .. } => {
                for c in capsules {
                    add(&c.a, c.radius);
                    add(&c.b, c.radius);
                }
            }
            CellLayer::Lines { lines, .. } => {
                for p in lines.iter().flatten() {
                    add(p, 0.0);
                }
            }
        }
    }
    (lo, hi)
}

/// The outline of the projection of `c` onto coordinates `(h, v)`.
fn stadium(c: &CellCapsule, h: usize, v: usize) -> Vec<(f64, f64)> {
    const ARC: usize = 24;
    let (p, q) = ((c.a[h], c.a[v]), (c.b[h], c.b[v]));
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let len = (dx * dx + dy * dy).sqrt();
    let r = c.radius;
    // Direction angle of the axis (any, for a point-like projection).
    let phi = if len > 1e-9 { dy.atan2(dx) } else { 0.0 };
    let half = std::f64::consts::FRAC_PI_2;
    let mut out = Vec::with_capacity(2 * ARC + 2);
    // Around q from +normal through +axis to −normal, then around p back.
    for (centre, from) in [(q, phi + half), (p, phi - half)] {
        for i in 0..=ARC {
            let a = from - std::f64::consts::PI * i as f64 / ARC as f64;
            out.push((centre.0 + r * a.cos(), centre.1 + r * a.sin()));
        }
    }
    out
}

/// Writes `spec` as a PNG to `path` (size [`CELL_VIEW_SIZE`]).
///
/// # Errors
///
/// [`PlotError::EmptyData`] with nothing to draw; [`PlotError::BadArgument`]
/// for a non-finite number or a negative radius; [`PlotError::Drawing`] if
/// rendering or writing fails.
pub fn cell_view(path: &Path, spec: &CellView) -> Result<(), PlotError> {
    validate(spec)?;
    let (lo, hi) = bounds(spec);
    // One span for every axis of every view: equal aspect, same scale.
    let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.2_f64, f64::max) * 1.08;
    let centre: [f64; 3] = core::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let root = canvas(path, CELL_VIEW_SIZE)?;
    let ty = FIGURE_TEXT;
    let mut body = titled(&root, &spec.title, ty.title)?;
    if !spec.subtitle.is_empty() {
        body = titled(&body, &spec.subtitle, ty.desc)?;
    }
    let entries: Vec<(String, Swatch)> = spec
        .layers
        .iter()
        .filter_map(|l| match l {
            CellLayer::Capsules {
                label,
                color,
                fill,
                dashed,
                ..
            } if !label.is_empty() => Some((
                label.clone(),
                if *fill > 0.0 {
                    Swatch::Fill(rgb(*color).mix(fill.clamp(0.15, 1.0)))
                } else if *dashed {
                    Swatch::Dashed(rgb(*color), 2)
                } else {
                    Swatch::Line(rgb(*color), 2)
                },
            )),
            CellLayer::Lines {
                label,
                color,
                width,
                ..
            } if !label.is_empty() => Some((label.clone(), Swatch::Line(rgb(*color), *width))),
            _ => None,
        })
        .collect();
    // Legend: one band under the views, entries in columns.
    let per_col = 3;
    let row_h = (ty.tick as f64 * 1.35).round() as u32;
    let legend_h = if entries.is_empty() {
        0
    } else {
        per_col as u32 * row_h + 40
    };
    let (bw, bh) = body.dim_in_pixel();
    let (views, legend) = body.split_vertically(bh.saturating_sub(legend_h));
    let panels = views.split_evenly((1, 3));
    let y_area = ty.desc + 24 + text_width(&root, "−0.55", ty.tick)?;
    let x_area = ty.desc + ty.tick + 30;
    for (area, &(name, h, v)) in panels.iter().zip(&VIEWS) {
        draw_view(area, spec, (name, h, v), centre, span, (x_area, y_area))?;
    }
    if !entries.is_empty() {
        let cols: Vec<&[(String, Swatch)]> = entries.chunks(per_col).collect();
        let mut widths = Vec::with_capacity(cols.len());
        for c in &cols {
            let mut w = 0;
            for (l, _) in *c {
                w = w.max(text_width(&root, l, ty.tick)?);
            }
            widths.push(w as i32 + 52 + 24);
        }
        let total: i32 = widths.iter().sum();
        let mut x = (bw as i32 - total).max(0) / 2;
        for (c, w) in cols.iter().zip(&widths) {
            draw_legend(&legend, (x, 12), c, ty.tick)?;
            x += w;
        }
    }
    root.present().map_err(drawing)
}

/// Draws one view into `area`: a square plot of `span` metres per axis
/// around `centre`.
fn draw_view(
    area: &Area<'_>,
    spec: &CellView,
    (name, h, v): (&str, usize, usize),
    centre: [f64; 3],
    span: f64,
    (x_area, y_area): (u32, u32),
) -> Result<(), PlotError> {
    let ty = FIGURE_TEXT;
    let area = titled(area, name, ty.desc)?;
    let (w, hgt) = area.dim_in_pixel();
    // A square plot: the margins take up what the shorter side leaves.
    let free_w = w.saturating_sub(y_area + 16);
    let free_h = hgt.saturating_sub(x_area + 8);
    let side = free_w.min(free_h);
    let extra_w = (free_w - side) / 2;
    let extra_h = free_h - side;
    let (h0, h1) = (centre[h] - span / 2.0, centre[h] + span / 2.0);
    let (v0, v1) = (centre[v] - span / 2.0, centre[v] + span / 2.0);
    let mut chart = ChartBuilder::on(&area)
        .margin_left(8 + extra_w)
        .margin_right(8 + extra_w)
        .margin_top(4 + extra_h / 2)
        .margin_bottom(4 + extra_h - extra_h / 2)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(h0..h1, v0..v1)
        .map_err(drawing)?;
    let fmt = |x: &f64| fmt_tick(*x, span);
    chart
        .configure_mesh()
        .light_line_style(RGBColor(244, 244, 244))
        .bold_line_style(RGBColor(222, 222, 222))
        .max_light_lines(1)
        .axis_style(INK)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .label_style(text(ty.tick))
        .axis_desc_style(text(ty.desc))
        .x_desc(AXES[h])
        .y_desc(AXES[v])
        .draw()
        .map_err(drawing)?;
    for l in &spec.layers {
        match l {
            CellLayer::Capsules {
                color,
                fill,
                dashed,
                capsules,
                ..
            } => {
                let c = rgb(*color);
                if *fill > 0.0 {
                    chart
                        .draw_series(
                            capsules
                                .iter()
                                .map(|k| Polygon::new(stadium(k, h, v), c.mix(*fill).filled())),
                        )
                        .map_err(drawing)?;
                }
                for k in capsules {
                    let mut ring = stadium(k, h, v);
                    if let Some(&first) = ring.first() {
                        ring.push(first);
                    }
                    if *dashed {
                        chart
                            .draw_series(std::iter::once(
                                plotters::element::DashedPathElement::new(
                                    ring,
                                    6,
                                    4,
                                    c.stroke_width(2),
                                ),
                            ))
                            .map_err(drawing)?;
                    } else {
                        chart
                            .draw_series(std::iter::once(PathElement::new(ring, c.stroke_width(1))))
                            .map_err(drawing)?;
                    }
                }
            }
            CellLayer::Lines {
                color,
                width,
                lines,
                ..
            } => {
                let style = rgb(*color).stroke_width(*width);
                chart
                    .draw_series(lines.iter().map(|line| {
                        PathElement::new(
                            line.iter().map(|p| (p[h], p[v])).collect::<Vec<_>>(),
                            style,
                        )
                    }))
                    .map_err(drawing)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stadium_spans_the_segment_plus_its_radius() {
        let c = CellCapsule {
            a: [0.0, 0.0, 0.0],
            b: [1.0, 0.0, 5.0],
            radius: 0.25,
        };
        let sut = stadium(&c, 0, 1);
        let xs = sut.iter().map(|p| p.0);
        let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x), h.max(x)));
        assert!((lo + 0.25).abs() < 1e-9 && (hi - 1.25).abs() < 1e-9);
        let ys = sut.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        assert!((ys - 0.25).abs() < 1e-9);
    }

    #[test]
    fn nothing_to_draw_is_an_error() {
        let sut = CellView::default();
        assert!(matches!(
            cell_view(Path::new("/nonexistent/x.png"), &sut),
            Err(PlotError::EmptyData(_))
        ));
    }
}
