//! The study plot: error (log) against time (log), every point labelled, the Pareto front drawn,
//! with `plotters` — once to SVG (for the report and `study.svg`), once to a bitmap (`study.png`).
//!
//! Bitmap text needs a font: plotters' `ab_glyph` backend draws with the Hack typeface that the
//! `epaint_default_fonts` crate embeds (MIT / Bitstream Vera licence), registered once as
//! "sans-serif"; no system fonts are read and nothing is downloaded.

use crate::study::Study;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

/// Plot size in pixels (SVG user units).
pub const SIZE: (u32, u32) = (1000, 640);

const FONT: &str = "sans-serif";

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
/// on a log axis: they are drawn on the bottom edge, at a tenth of the smallest non-zero error,
/// and labelled "= ref".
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

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &Study,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    register_font();
    root.fill(&WHITE)?;
    let (pts, floor) = plot_points(study);
    let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
    let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
    for p in &pts {
        x0 = x0.min(p.x);
        x1 = x1.max(p.x);
        y0 = y0.min(p.y);
        y1 = y1.max(p.y);
    }
    if pts.is_empty() {
        (x0, x1, y0, y1) = (1e-3, 1.0, floor, 1.0);
    }
    // Margins in log space: labels to the right of the rightmost point need room.
    let (x0, x1) = (x0 / 1.5, x1 * 4.0);
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let reference = match &study.reference {
        crate::study::Reference::Ladder(i) => study.points[*i].step.setting.label(),
        crate::study::Reference::File { path, .. } => path.display().to_string(),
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
    chart
        .configure_mesh()
        .x_desc("render time in seconds (log)")
        .y_desc(format!("{} against {reference} (log)", study.metric.name()))
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 12))
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .draw()?;

    // The Pareto front, in time order.
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.pareto)
        .map(|p| (p.x, p.y))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(
            front,
            RGBColor(214, 39, 40).stroke_width(2),
        ))?
        .label("Pareto front")
        .legend(|(x, y)| {
            PathElement::new([(x, y), (x + 18, y)], RGBColor(214, 39, 40).stroke_width(2))
        });

    // Legend entries for the sweeps present.
    let mut seen = Vec::new();
    for p in &study.points {
        if seen.contains(&p.step.sweep) {
            continue;
        }
        seen.push(p.step.sweep);
        let c = sweep_color(p.step.sweep);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(format!("sweep: {}", p.step.sweep.name()))
            .legend(move |(x, y)| Circle::new((x + 9, y), 5, c.filled()));
    }

    // Points first, then their labels, placed in pixel space: each label goes to the right of
    // its point at the first vertical offset (0, +1, −1, +2, … lines) where it overlaps no label
    // placed before it; a displaced label gets a thin leader line back to its point.
    let mut pixel = Vec::with_capacity(pts.len());
    for p in &pts {
        let style = if p.pareto {
            p.color.filled()
        } else {
            p.color.mix(0.55).filled()
        };
        let marker =
            EmptyElement::at((p.x, p.y)) + Circle::new((0, 0), if p.pareto { 6 } else { 4 }, style);
        chart.draw_series(std::iter::once(marker))?;
        pixel.push(chart.backend_coord(&(p.x, p.y)));
    }
    const LINE: i32 = 14;
    let char_w = 7.3f64; // Hack's advance is 0.6 em; 12-pixel text.
    let mut taken: Vec<(i32, i32, i32, i32)> = Vec::new();
    let overlaps = |r: (i32, i32, i32, i32), taken: &[(i32, i32, i32, i32)]| {
        taken
            .iter()
            .any(|t| r.0 < t.2 && t.0 < r.2 && r.1 < t.3 && t.1 < r.3)
    };
    let (x_range, y_range) = chart.plotting_area().get_pixel_range();
    for (p, &(px, py)) in pts.iter().zip(&pixel) {
        let w = (p.label.chars().count() as f64 * char_w).ceil() as i32;
        // Right of the point, or left of it where the right edge would cut the label.
        let lx = if px + 9 + w <= x_range.end {
            px + 9
        } else {
            px - 9 - w
        };
        let mut chosen = (lx, py - 7);
        for k in 0..80i32 {
            let step = if k % 2 == 1 { (k + 1) / 2 } else { -(k / 2) };
            let cand = (lx, py - 7 + step * LINE);
            let inside = cand.1 >= y_range.start && cand.1 + LINE <= y_range.end;
            if inside && !overlaps((cand.0, cand.1, cand.0 + w, cand.1 + LINE - 1), &taken) {
                chosen = cand;
                break;
            }
        }
        taken.push((chosen.0, chosen.1, chosen.0 + w, chosen.1 + LINE - 1));
        if (chosen.1 - (py - 7)).abs() > LINE / 2 {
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
            (FONT, 12)
                .into_font()
                .color(&BLACK.mix(if p.zero { 0.6 } else { 0.9 })),
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, 13))
        .draw()?;
    root.present()?;
    Ok(())
}

/// The plot as an SVG document.
pub fn svg(study: &Study) -> Result<String, String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        draw(root, study).map_err(|e| format!("cannot draw the plot: {e}"))?;
    }
    Ok(out)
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
