//! `report.html`: one self-contained page (no network, no script): the plot as inline SVG, the
//! table of every setting, and the images of the Pareto-front settings with their FLIP error
//! maps as PNG data URIs.

use crate::compare::rays_short;
use crate::figure::{encode_png, heat_map, srgb_image};
use crate::metrics::ImageRef;
use crate::study::{Reference, Study};
use base64::Engine;
use std::io;

/// Escapes text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

fn data_uri(img: &image::RgbImage) -> io::Result<String> {
    let png = encode_png(img)?;
    Ok(format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png)
    ))
}

fn num(v: f64) -> String {
    if v == f64::INFINITY {
        "inf".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.abs() >= 0.01 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// The report page. `svg` is the plot (from [`crate::plot::svg`]), `machine` a description of
/// the machine the times were measured on.
pub fn html(study: &Study, svg: &str, machine: &str) -> io::Result<String> {
    let mut h = String::new();
    let scene = escape(&study.scene_path.display().to_string());
    let reference = match &study.reference {
        Reference::Ladder(i) => format!(
            "the ladder's most accurate setting, <code>{}</code>",
            escape(&study.points[*i].step.setting.label())
        ),
        Reference::File { path, .. } => {
            format!(
                "the image <code>{}</code>",
                escape(&path.display().to_string())
            )
        }
        Reference::Path { spp, .. } => {
            format!("the path tracer's render with {spp} samples per pixel")
        }
    };
    const STYLE: &str = include_str!("report.css");
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>illum study: {scene}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n<h1>illum study: <code>{scene}</code></h1>\n\
         <p>{}×{} pixels, model {}, seed {}; every time is the median of {} run(s) of the \
         render loop on {} thread(s) ({}); errors are against {reference}. The sweep took \
         {:.1} s in all.</p>\n",
        study.base.width,
        study.base.height,
        study.base.model.name(),
        study.base.seed,
        study.repeat,
        study.threads,
        escape(machine),
        study.total_seconds,
    ));
    h.push_str("<h2>What accuracy costs in time</h2>\n<div class=\"plot\">\n");
    // The SVG from plotters starts with an XML-less <svg> element: inline it as is.
    h.push_str(svg);
    h.push_str(&format!(
        "\n</div>\n<p>{} (log) against render time (log). Red: the Pareto front (no other \
         setting is both faster and more accurate). Settings whose error is exactly 0 sit on the \
         bottom edge, labelled “= ref”.</p>\n",
        study.metric.name()
    ));

    h.push_str(
        "<h2>Every setting</h2>\n<table>\n<tr><th>#</th><th>sweep</th><th>setting</th>\
        <th>seconds</th><th>camera</th><th>shadow</th><th>reflection</th><th>refraction</th>\
        <th>total rays</th><th>saved by ADC</th><th>mean tree depth</th><th>RMSE</th>\
        <th>relMSE</th><th>PSNR (dB)</th><th>FLIP</th></tr>\n",
    );
    let ref_index = study.reference_index();
    for (i, p) in study.points.iter().enumerate() {
        let r = &p.output.stats.rays;
        let class = if p.pareto {
            " class=\"pareto\""
        } else if ref_index == Some(i) {
            " class=\"ref\""
        } else {
            ""
        };
        h.push_str(&format!(
            "<tr{class}><td>{i}</td><td class=\"l\">{}</td><td class=\"l\">{}{}</td><td>{:.4}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            p.step.sweep.name(),
            escape(&p.step.setting.label()),
            if ref_index == Some(i) {
                " (reference)"
            } else {
                ""
            },
            p.seconds,
            rays_short(r.camera),
            rays_short(r.shadow),
            rays_short(r.reflection),
            rays_short(r.refraction),
            rays_short(r.total()),
            rays_short(p.output.stats.rays_saved_by_adc),
            p.mean_tree_depth(),
            num(p.error.rmse),
            num(p.error.relmse),
            if p.error.psnr.is_finite() {
                format!("{:.2}", p.error.psnr)
            } else {
                "inf".into()
            },
            num(p.error.flip),
        ));
    }
    h.push_str(
        "</table>\n<p>Highlighted rows are on the Pareto front. ADC = adaptive depth \
        control (<code>min_weight</code>). Rays in thousands (k) and millions (M); \
        <code>study.csv</code> has the same rows with every knob, exact counts and full \
        precision.</p>\n",
    );

    h.push_str(
        "<h2>The Pareto front: images and error maps</h2>\n<p>Each setting on the front, \
        fastest first: the render (sRGB) and its FLIP error map against the reference (magma: \
        black = no visible difference, yellow = the largest).</p>\n",
    );
    let mut front: Vec<&crate::study::Point> = study.points.iter().filter(|p| p.pareto).collect();
    front.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    for p in front {
        let film = &p.output.film;
        let img = data_uri(&srgb_image(&ImageRef::of_film(film)))?;
        let map = data_uri(&heat_map(&p.flip_map, film.width(), film.height()))?;
        let label = escape(&p.step.setting.label());
        h.push_str(&format!(
            "<figure>\n<div class=\"pair\"><img src=\"{img}\" alt=\"render: {label}\" width=\"{w}\" \
             height=\"{hh}\"><img src=\"{map}\" alt=\"FLIP error map: {label}\" width=\"{w}\" \
             height=\"{hh}\"></div>\n<figcaption><b>{label}</b>: {:.4} s, {} rays, RMSE {}, \
             relMSE {}, FLIP {}</figcaption>\n</figure>\n",
            p.seconds,
            rays_short(p.output.stats.rays.total()),
            num(p.error.rmse),
            num(p.error.relmse),
            num(p.error.flip),
            w = film.width(),
            hh = film.height(),
        ));
    }
    h.push_str(&format!(
        "<h2>Definitions</h2>\n<ul>\n<li>RMSE = sqrt(mean((v − ref)²)) on linear values, the mean \
         over all pixels and the R, G, B channels equally.</li>\n<li>relMSE = mean((v − ref)² / \
         (ref + 0.01)²) on linear values (pbrt-v4's relative MSE), the same mean.</li>\n\
         <li>PSNR = 10·log10(255² / MSE) of the 8-bit sRGB images, in dB; <code>inf</code> when \
         they are identical.</li>\n<li>FLIP: the mean LDR-FLIP error (NVIDIA, Andersson et al. \
         2020, through the nv-flip crate) of the 8-bit sRGB images at {} pixels per degree.</li>\n\
         <li>Time: the render loop alone (no parsing, no writing), median of the runs.</li>\n</ul>\n\
         </body>\n</html>\n",
        crate::metrics::FLIP_PIXELS_PER_DEGREE
    ));
    Ok(h)
}

#[cfg(test)]
mod tests {
    use crate::testing::tiny_study;

    /// The rules of the page's style sheet whose selector names `element`.
    fn rules<'a>(html: &'a str, element: &str) -> Vec<&'a str> {
        let style = &html[html.find("<style>").unwrap()..html.find("</style>").unwrap()];
        style
            .split('}')
            .filter(|r| {
                r.split('{').next().is_some_and(|sel| {
                    sel.split(|c: char| !c.is_alphanumeric())
                        .any(|w| w == element)
                })
            })
            .collect()
    }

    #[test]
    fn pictures_keep_their_aspect_and_fit_the_column() {
        let study = tiny_study();
        let svg = crate::plot::svg(&study).unwrap();
        let html = super::html(&study, &svg, "test machine").unwrap();
        // Every rule that sizes an image or the plot lets the height follow the width.
        for element in ["img", "svg"] {
            let r = rules(&html, element);
            assert!(!r.is_empty(), "{element}");
            for rule in r {
                assert!(rule.contains("height: auto"), "{rule}");
                assert!(
                    !rule.contains("px;") || !rule.contains(" height: "),
                    "{rule}"
                );
                assert!(!rule.contains("max-width: 520px"), "{rule}");
            }
        }
        // The width/height attributes (the browser's aspect ratio before the PNG decodes) are
        // the film's own; no inline style overrides them.
        let w = study.base.width;
        let h = study.base.height;
        let imgs = html.matches("<img ").count();
        assert_eq!(imgs, 2 * study.points.iter().filter(|p| p.pareto).count());
        assert_eq!(
            html.matches(&format!("width=\"{w}\" height=\"{h}\""))
                .count(),
            imgs
        );
        assert!(!html.contains("style=\""));
        // The setting labels may wrap (numbers do not): the table narrows to the column.
        let labels = rules(&html, "l");
        assert!(
            labels.len() == 1 && labels[0].contains("white-space: normal"),
            "{labels:?}"
        );
        assert!(rules(&html, "body")[0].contains("max-width: 1100px"));
    }

    #[test]
    fn escape_covers_markup() {
        assert_eq!(
            super::escape("<a href=\"x\">&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;"
        );
    }
}
