//! The study plot: error (log) against time (log), every point labelled, the Pareto front drawn,
//! with `plotters` — once to SVG (for the report and `study.svg`), once to a bitmap (`study.png`).
//!
//! Bitmap text needs a font: plotters' `ab_glyph` backend draws with the Hack typeface that the
//! `epaint_default_fonts` crate embeds (MIT / Bitstream Vera licence), registered once as
//! "monospace"; no system fonts are read and nothing is downloaded. The SVG names the same
//! family, so a browser draws it with a face of the same advance (0.6 em) and every label's
//! width is known: labels are placed so that none overlaps another ([`text_width`]).

use crate::study::{Reference, Study};
use crate::ticks::{Tick, log_ticks};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// Plot size in pixels (SVG user units).
pub const SIZE: (u32, u32) = (1000, 640);

const FONT: &str = "monospace";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the crate; failing to parse them would
        // be a build problem, not an input problem, and shows as missing text at worst.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::HACK_REGULAR,
        );
    });
}

/// Colour of each sweep's points.
fn sweep_color(s: crate::ladder::Sweep) -> RGBColor {
    use crate::ladder::Sweep::*;
    match s {
        Integrator => RGBColor(90, 90, 90),
        MaxDepth => RGBColor(31, 119, 180),
        MinWeight => RGBColor(44, 160, 44),
        Spp => RGBColor(148, 103, 189),
        AaThreshold => RGBColor(214, 39, 40),
        Tessellation => RGBColor(255, 127, 14),
        Aperture => RGBColor(23, 190, 207),
        LightSamples => RGBColor(188, 189, 34),
    }
}

struct PlotPoint {
    x: f64,
    y: f64,
    label: String,
    color: RGBColor,
    pareto: bool,
    zero: bool,
}

/// Points in plot coordinates. Zero errors (the reference, or settings that equal it) cannot sit
/// on a log axis: they are drawn at a tenth of the smallest non-zero error, which is then the
/// bottom edge of the plot ([`axis_ranges`]), and labelled "= ref".
fn plot_points(study: &Study) -> (Vec<PlotPoint>, f64) {
    let errs: Vec<f64> = study
        .points
        .iter()
        .map(|p| study.metric.of(&p.error))
        .collect();
    let min_nonzero = errs
        .iter()
        .copied()
        .filter(|&e| e > 0.0 && e.is_finite())
        .fold(f64::INFINITY, f64::min);
    let floor = if min_nonzero.is_finite() {
        min_nonzero / 10.0
    } else {
        1e-6
    };
    let pts = study
        .points
        .iter()
        .zip(errs)
        .map(|(p, e)| {
            let zero = !(e > 0.0);
            PlotPoint {
                x: p.seconds.max(1e-6),
                y: if zero { floor } else { e },
                label: if zero {
                    format!("{} (= ref)", p.step.setting.label())
                } else {
                    p.step.setting.label()
                },
                color: sweep_color(p.step.sweep),
                pareto: p.pareto,
                zero,
            }
        })
        .collect();
    (pts, floor)
}

/// The axes' ranges, ((x0, x1), (y0, y1)): time from a 1.5th of the fastest to 4× the slowest
/// (labels right of the rightmost point need room); error from the zero floor when a point sits
/// on it (so it lies on the bottom edge) or half the smallest error, to twice the largest.
fn axis_ranges(pts: &[PlotPoint], floor: f64) -> ((f64, f64), (f64, f64)) {
    if pts.is_empty() {
        return ((1e-3, 1.0), (floor, 1.0));
    }
    let fold = |f: fn(&PlotPoint) -> f64| {
        pts.iter()
            .map(f)
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (x0, x1) = fold(|p| p.x);
    let (y0, y1) = fold(|p| p.y);
    let bottom = if pts.iter().any(|p| p.zero) {
        floor
    } else {
        y0 / 2.0
    };
    ((x0 / 1.5, x1 * 4.0), (bottom, y1 * 2.0))
}

/// Font size of every label, in plotters' units (the title is larger).
pub const LABEL_SIZE: f64 = 12.0;

/// Width in pixels of a label. Monospace faces advance 0.6 em a character (Hack, which draws
/// the bitmap, and DejaVu Sans Mono, Liberation Mono, Courier, which browsers pick for the
/// SVG's `monospace`). ab_glyph sizes the bitmap's em as LABEL_SIZE / 1.164 (Hack's ascent −
/// descent): 6.19 px; plotters writes the SVG's font size as LABEL_SIZE / 1.24: 5.8 px. 6.3 px
/// covers both.
pub fn text_width(text: &str) -> f64 {
    6.3 * text.chars().count() as f64
}

/// Height in pixels of a label's box (the browser's is 1.164 em = 11.3 px).
pub const LABEL_HEIGHT: f64 = 12.0;

/// A pixel rectangle: left, top, right, bottom (right and bottom exclusive).
pub type Rect = (i32, i32, i32, i32);

fn overlap(a: Rect, b: Rect) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Where the plot put things, in pixels of [`SIZE`].
pub struct Layout {
    /// The plotting area (the axes' box).
    pub area: Rect,
    /// Tick labels of the time axis (x) and error axis (y) with their pixel along the axis.
    pub x_ticks: Vec<(Tick, i32)>,
    pub y_ticks: Vec<(Tick, i32)>,
    /// Per point of the study, in order: the centre of its marker.
    pub points: Vec<(i32, i32)>,
    /// Every text but the title and axis titles, with its box by [`text_width`] and
    /// [`LABEL_HEIGHT`]: tick labels, the legend's entries, the points' labels.
    pub labels: Vec<(String, Rect)>,
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &Study,
) -> Result<Layout, DrawingAreaErrorKind<DB::ErrorType>> {
    register_font();
    root.fill(&WHITE)?;
    let (pts, floor) = plot_points(study);
    let ((x0, x1), (y0, y1)) = axis_ranges(&pts, floor);
    let reference = match &study.reference {
        Reference::Ladder(i) => study.points[*i].step.setting.label(),
        Reference::File { path, .. } => path.display().to_string(),
        Reference::Path { spp, .. } => format!("path tracer {spp} spp"),
    };
    let title = format!(
        "{}: {} vs time ({}x{}, {} threads, median of {})",
        study
            .scene_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        study.metric.name(),
        study.base.width,
        study.base.height,
        study.threads,
        study.repeat
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 20))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    // The axes and their titles from plotters; grid, ticks and tick labels below (module
    // `ticks`: plotters' own log-axis labels overlap on some ranges).
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .x_label_formatter(&|_| String::new())
        .y_label_formatter(&|_| String::new())
        .set_all_tick_mark_size(0)
        .label_style((FONT, LABEL_SIZE))
        .x_desc("render time in seconds (log)")
        .y_desc(format!("{} against {reference} (log)", study.metric.name()))
        .axis_desc_style((FONT, 15))
        .draw()?;
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let area: Rect = (xr.start, yr.start, xr.end, yr.end);
    let mut layout = Layout {
        area,
        x_ticks: Vec::new(),
        y_ticks: Vec::new(),
        points: Vec::new(),
        labels: Vec::new(),
    };
    let label_font = |h: HPos, v: VPos, alpha: f64| {
        (FONT, LABEL_SIZE)
            .into_font()
            .color(&BLACK.mix(alpha))
            .pos(Pos::new(h, v))
    };
    let grid = BLACK.mix(0.12);
    // Time ticks: a label is its width long along the axis, 1.5 em apart at the least.
    let width = |s: &str| text_width(s);
    for tick in log_ticks(x0, x1, f64::from(xr.end - xr.start), &width, 18.0) {
        let px = chart.backend_coord(&(tick.value, y0)).0;
        let w = text_width(&tick.label).ceil() as i32;
        if px - w / 2 < 0 || px + w / 2 > SIZE.0 as i32 {
            continue;
        }
        root.draw(&PathElement::new([(px, area.1), (px, area.3)], grid))?;
        root.draw(&PathElement::new([(px, area.3), (px, area.3 + 5)], BLACK))?;
        let top = area.3 + 8;
        root.draw(&Text::new(
            tick.label.clone(),
            (px, top),
            label_font(HPos::Center, VPos::Top, 1.0),
        ))?;
        let b = (px - w / 2, top, px + w - w / 2, top + LABEL_HEIGHT as i32);
        layout.labels.push((tick.label.clone(), b));
        layout.x_ticks.push((tick, px));
    }
    // Error ticks: a label is a line high along the axis, half a line apart at the least.
    let height = |_: &str| LABEL_HEIGHT;
    for tick in log_ticks(y0, y1, f64::from(yr.end - yr.start), &height, 6.0) {
        let py = chart.backend_coord(&(x0, tick.value)).1;
        root.draw(&PathElement::new([(area.0, py), (area.2, py)], grid))?;
        root.draw(&PathElement::new([(area.0 - 5, py), (area.0, py)], BLACK))?;
        let right = area.0 - 8;
        root.draw(&Text::new(
            tick.label.clone(),
            (right, py),
            label_font(HPos::Right, VPos::Center, 1.0),
        ))?;
        let w = text_width(&tick.label).ceil() as i32;
        let half = (LABEL_HEIGHT / 2.0) as i32;
        layout
            .labels
            .push((tick.label.clone(), (right - w, py - half, right, py + half)));
        layout.y_ticks.push((tick, py));
    }

    // The Pareto front, in time order, then the points.
    let pareto_color = RGBColor(214, 39, 40);
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.pareto)
        .map(|p| (p.x, p.y))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart.draw_series(LineSeries::new(front, pareto_color.stroke_width(2)))?;
    for p in &pts {
        let style = if p.pareto {
            p.color.filled()
        } else {
            p.color.mix(0.55).filled()
        };
        let marker =
            EmptyElement::at((p.x, p.y)) + Circle::new((0, 0), if p.pareto { 6 } else { 4 }, style);
        chart.draw_series(std::iter::once(marker))?;
        layout.points.push(chart.backend_coord(&(p.x, p.y)));
    }

    let mut taken = vec![draw_legend(
        &root,
        study,
        area,
        &layout.points,
        &mut layout.labels,
    )?];
    place_labels(&root, &pts, &mut layout, &mut taken)?;
    root.present()?;
    Ok(layout)
}

/// The legend (the Pareto line, one marker per sweep present) in the corner of the plotting
/// area that covers the fewest points; returns its box.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    study: &Study,
    area: Rect,
    points: &[(i32, i32)],
    labels: &mut Vec<(String, Rect)>,
) -> Result<Rect, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut sweeps = Vec::new();
    for p in &study.points {
        if !sweeps.contains(&p.step.sweep) {
            sweeps.push(p.step.sweep);
        }
    }
    let mut entries = vec![("Pareto front".to_string(), None)];
    entries.extend(
        sweeps
            .iter()
            .map(|&s| (format!("sweep: {}", s.name()), Some(sweep_color(s)))),
    );
    const ROW: i32 = 16;
    const PAD: i32 = 8;
    let text_w = entries
        .iter()
        .map(|(t, _)| text_width(t).ceil() as i32)
        .max()
        .unwrap_or(0);
    let (w, h) = (
        PAD + 20 + 6 + text_w + PAD,
        2 * PAD + ROW * entries.len() as i32,
    );
    let inset = 10;
    let corners = [
        (area.2 - inset - w, area.1 + inset),
        (area.0 + inset, area.1 + inset),
        (area.2 - inset - w, area.3 - inset - h),
        (area.0 + inset, area.3 - inset - h),
    ];
    let covered = |&(x, y): &(i32, i32)| {
        points
            .iter()
            .filter(|p| {
                overlap(
                    (x - 8, y - 8, x + w + 8, y + h + 8),
                    (p.0, p.1, p.0 + 1, p.1 + 1),
                )
            })
            .count()
    };
    let (x, y) = *corners
        .iter()
        .min_by_key(|c| covered(c))
        .expect("four corners");
    root.draw(&Rectangle::new(
        [(x, y), (x + w, y + h)],
        WHITE.mix(0.9).filled(),
    ))?;
    root.draw(&Rectangle::new([(x, y), (x + w, y + h)], BLACK.mix(0.3)))?;
    for (i, (text, color)) in entries.iter().enumerate() {
        let cy = y + PAD + ROW * i as i32 + ROW / 2;
        match color {
            None => root.draw(&PathElement::new(
                [(x + PAD, cy), (x + PAD + 20, cy)],
                RGBColor(214, 39, 40).stroke_width(2),
            ))?,
            Some(c) => root.draw(&Circle::new((x + PAD + 10, cy), 5, c.filled()))?,
        }
        let tx = x + PAD + 26;
        root.draw(&Text::new(
            text.clone(),
            (tx, cy),
            (FONT, LABEL_SIZE)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        let half = (LABEL_HEIGHT / 2.0) as i32;
        labels.push((
            text.clone(),
            (
                tx,
                cy - half,
                tx + text_width(text).ceil() as i32,
                cy + half,
            ),
        ));
    }
    Ok((x, y, x + w, y + h))
}

/// Each point's label goes to the right of its point (left where the plot's right edge would
/// cut it; above it for points on the bottom edge) at the first vertical offset (0, +1, −1,
/// +2, … lines) where it overlaps nothing in `taken` (the legend, labels placed before it); a
/// displaced label gets a thin leader line back to its point.
fn place_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    pts: &[PlotPoint],
    layout: &mut Layout,
    taken: &mut Vec<Rect>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const LINE: i32 = 14;
    let area = layout.area;
    for (p, &(px, py)) in pts.iter().zip(&layout.points) {
        let w = text_width(&p.label).ceil() as i32;
        let lx = if px + 9 + w <= area.2 {
            px + 9
        } else {
            (px - 9 - w).max(area.0 + 2)
        };
        let home = if p.zero { py - LINE } else { py - 7 };
        let mut chosen = (lx, home);
        for k in 0..80i32 {
            let step = if k % 2 == 1 { (k + 1) / 2 } else { -(k / 2) };
            let cand = (lx, home + step * LINE);
            let inside = cand.1 >= area.1 && cand.1 + LINE <= area.3;
            let rect = (cand.0, cand.1, cand.0 + w, cand.1 + LINE - 1);
            if inside && !taken.iter().any(|&t| overlap(rect, t)) {
                chosen = cand;
                break;
            }
        }
        let rect = (chosen.0, chosen.1, chosen.0 + w, chosen.1 + LINE - 1);
        taken.push(rect);
        layout.labels.push((p.label.clone(), rect));
        if (chosen.1 - home).abs() > LINE / 2 {
            let end_x = if chosen.0 > px {
                chosen.0 - 2
            } else {
                chosen.0 + w + 2
            };
            root.draw(&PathElement::new(
                [(px, py), (end_x, chosen.1 + LINE / 2)],
                BLACK.mix(0.25),
            ))?;
        }
        root.draw(&Text::new(
            p.label.clone(),
            chosen,
            (FONT, LABEL_SIZE)
                .into_font()
                .color(&BLACK.mix(if p.zero { 0.6 } else { 0.9 })),
        ))?;
    }
    Ok(())
}

/// The plot as an SVG document.
pub fn svg(study: &Study) -> Result<String, String> {
    svg_and_layout(study).map(|(svg, _)| svg)
}

/// The plot as an SVG document, and where it put things.
pub fn svg_and_layout(study: &Study) -> Result<(String, Layout), String> {
    let mut out = String::new();
    let layout = {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        draw(root, study).map_err(|e| format!("cannot draw the plot: {e}"))?
    };
    Ok((out, layout))
}

/// The plot as an RGB image.
pub fn bitmap(study: &Study) -> Result<image::RgbImage, String> {
    let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw(root, study).map_err(|e| format!("cannot draw the plot: {e}"))?;
    }
    image::RgbImage::from_raw(SIZE.0, SIZE.1, buf).ok_or_else(|| "plot buffer size".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::tiny_study;

    #[test]
    fn the_zero_error_point_sits_on_the_bottom_edge() {
        let study = tiny_study();
        let r = study.reference_index().expect("a ladder reference");
        let (pts, floor) = plot_points(&study);
        assert!(pts[r].zero && pts.iter().filter(|p| p.zero).count() == 1);
        let ((_, _), (y0, _)) = axis_ranges(&pts, floor);
        assert_eq!(y0, pts[r].y, "the zero floor is the axis's lower end");
        let (_, layout) = svg_and_layout(&study).unwrap();
        // The plotting area's last pixel row (plotters draws the x axis line right below it).
        let bottom = layout.area.3 - 1;
        assert_eq!(layout.points[r].1, bottom, "the = ref point, in pixels");
        for (i, p) in layout.points.iter().enumerate() {
            assert!(
                i == r || p.1 < bottom,
                "only the reference is on the edge: {i}"
            );
        }
    }

    #[test]
    fn no_two_labels_overlap_and_ticks_are_in_order() {
        let study = tiny_study();
        let (svg, layout) = svg_and_layout(&study).unwrap();
        assert!(layout.x_ticks.len() >= 2 && layout.y_ticks.len() >= 2);
        for w in layout.x_ticks.windows(2) {
            assert!(w[0].0.value < w[1].0.value && w[0].1 < w[1].1);
        }
        for w in layout.y_ticks.windows(2) {
            assert!(
                w[0].0.value < w[1].0.value && w[0].1 > w[1].1,
                "up the axis"
            );
        }
        let l = &layout.labels;
        let n = layout.x_ticks.len() + layout.y_ticks.len() + study.points.len();
        assert!(l.len() > n, "tick labels, legend entries, point labels");
        for i in 0..l.len() {
            let b = l[i].1;
            assert!(b.0 >= 0 && b.2 <= SIZE.0 as i32 && b.1 >= 0 && b.3 <= SIZE.1 as i32);
            for j in i + 1..l.len() {
                assert!(!overlap(b, l[j].1), "{:?} overlaps {:?}", l[i], l[j]);
            }
            assert!(
                svg.contains(&format!(">\n{}\n</text>", l[i].0)),
                "{}",
                l[i].0
            );
        }
        // One face everywhere, the one the widths are measured for.
        assert!(svg.contains("font-family=\"monospace\"") && !svg.contains("sans-serif"));
    }

    #[test]
    fn label_widths_cover_the_bitmap_font() {
        register_font();
        let font: FontDesc = (FONT, LABEL_SIZE).into();
        for text in [
            "0.001",
            "whitted d8 w1/1024 1spp (= ref)",
            "sweep: aa_threshold",
        ] {
            let (w, h) = font.box_size(text).unwrap();
            assert!(f64::from(w) <= text_width(text), "{text}: {w}");
            assert!(f64::from(h) <= LABEL_HEIGHT, "{text}: {h}");
            assert!(f64::from(w) > 0.9 * text_width(text), "{text}: {w}");
        }
    }
}
