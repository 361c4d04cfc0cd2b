//! Raster figures: sRGB images of renders, FLIP heat maps, captions in an 8×8 bitmap font,
//! panels side by side, PNG encoding.
//!
//! Captions use the public-domain 8×8 font of the `font8x8` crate (the IBM PC BIOS glyphs, as
//! collected by Daniel Hepper): no font file, no rasteriser, the same pixels on every machine.

use crate::metrics::ImageRef;
use image::{ImageEncoder, Rgb as Px, RgbImage};
use std::io;
use std::path::Path;

/// The 8-bit sRGB image of a linear render.
pub fn srgb_image(img: &ImageRef<'_>) -> RgbImage {
    RgbImage::from_raw(img.width, img.height, img.srgb8()).expect("3 bytes per pixel")
}

/// An error map (values in [0, 1]) coloured with FLIP's magma map: black = no error, pale yellow
/// = the largest error (FLIP's own `flip` tool shows its maps this way).
pub fn heat_map(map: &[f32], width: u32, height: u32) -> RgbImage {
    let lut = nv_flip::magma_lut().to_vec();
    let entries = lut.len() / 3;
    let mut out = RgbImage::new(width, height);
    for (px, &v) in out.pixels_mut().zip(map) {
        let v = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let i = ((v * (entries - 1) as f32).round() as usize).min(entries - 1);
        *px = Px([lut[3 * i], lut[3 * i + 1], lut[3 * i + 2]]);
    }
    out
}

/// Glyph cell size of the caption font, in font pixels.
pub const GLYPH: u32 = 8;

/// Draws ASCII `text` with its top-left corner at (x, y), each font pixel a `scale × scale`
/// block. Characters outside ASCII print as `?`; pixels outside the image are clipped.
pub fn draw_text(img: &mut RgbImage, x: i64, y: i64, text: &str, scale: u32, color: [u8; 3]) {
    let glyphs = &font8x8::legacy::BASIC_LEGACY;
    for (i, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            b'?' as usize
        };
        let glyph = glyphs[code];
        let gx = x + (i as i64) * i64::from(GLYPH * scale);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..GLYPH {
                // Bit 0 is the leftmost pixel of the row.
                if bits & (1 << col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = gx + i64::from(col * scale + dx);
                        let py = y + (row as i64) * i64::from(scale) + i64::from(dy);
                        if px >= 0
                            && py >= 0
                            && (px as u64) < u64::from(img.width())
                            && (py as u64) < u64::from(img.height())
                        {
                            img.put_pixel(px as u32, py as u32, Px(color));
                        }
                    }
                }
            }
        }
    }
}

/// Width in pixels of `text` at `scale`.
pub fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * GLYPH * scale
}

/// The caption scale for a panel `width` pixels wide: 2 from 480 pixels up, else 1.
pub fn caption_scale(width: u32) -> u32 {
    if width >= 480 { 2 } else { 1 }
}

/// `img` with a dark caption strip under it holding `lines` (white text, left aligned).
pub fn captioned(img: &RgbImage, lines: &[String]) -> RgbImage {
    let scale = caption_scale(img.width());
    let line_h = (GLYPH + 4) * scale;
    let pad = 4 * scale;
    let strip = pad * 2 + line_h * lines.len() as u32;
    let mut out = RgbImage::from_pixel(img.width(), img.height() + strip, Px([20, 20, 24]));
    image::imageops::replace(&mut out, img, 0, 0);
    for (i, line) in lines.iter().enumerate() {
        let y = img.height() + pad + line_h * i as u32;
        draw_text(
            &mut out,
            i64::from(pad),
            i64::from(y),
            line,
            scale,
            [235, 235, 235],
        );
    }
    out
}

/// Panels left to right with a `gap`-pixel dark gutter, top aligned.
pub fn side_by_side(panels: &[RgbImage], gap: u32) -> RgbImage {
    let width =
        panels.iter().map(|p| p.width()).sum::<u32>() + gap * panels.len().saturating_sub(1) as u32;
    let height = panels.iter().map(|p| p.height()).max().unwrap_or(0);
    let mut out = RgbImage::from_pixel(width, height, Px([20, 20, 24]));
    let mut x = 0i64;
    for p in panels {
        image::imageops::replace(&mut out, p, x, 0);
        x += i64::from(p.width() + gap);
    }
    out
}

/// PNG bytes of an image.
pub fn encode_png(img: &RgbImage) -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(io::Error::other)?;
    Ok(bytes)
}

/// Writes an image as PNG, atomically.
pub fn write_png_image(path: &Path, img: &RgbImage) -> io::Result<()> {
    let bytes = encode_png(img)?;
    illum_render::output::write_atomic(path, |w| io::Write::write_all(w, &bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glyphs_land_where_the_font_says() {
        // 'I' in the 8x8 font: row 0 is 0x1E (pixels 1..=4 set).
        let mut img = RgbImage::new(16, 8);
        draw_text(&mut img, 0, 0, "I", 1, [255, 255, 255]);
        let row0: Vec<bool> = (0..8).map(|x| img.get_pixel(x, 0)[0] == 255).collect();
        assert_eq!(
            row0,
            [false, true, true, true, true, false, false, false],
            "row 0 of 'I'"
        );
        // Scaled by 2: each font pixel is a 2×2 block; the right half stays empty.
        let mut big = RgbImage::new(16, 16);
        draw_text(&mut big, 0, 0, "I", 2, [255, 0, 0]);
        assert_eq!(big.get_pixel(2, 0)[0], 255);
        assert_eq!(big.get_pixel(3, 1)[0], 255);
        assert_eq!(big.get_pixel(0, 0)[0], 0);
        // Clipping: drawing off the edge does not panic.
        draw_text(&mut img, -5, 6, "Hello, world", 3, [1, 2, 3]);
        assert_eq!(text_width("abc", 2), 48);
    }

    #[test]
    fn heat_map_ends_are_magma_black_and_pale() {
        let m = heat_map(&[0.0, 1.0, f32::NAN], 3, 1);
        let (lo, hi) = (m.get_pixel(0, 0), m.get_pixel(1, 0));
        assert!(lo.0.iter().all(|&c| c < 10), "{lo:?}");
        assert!(
            hi.0.iter().map(|&c| u32::from(c)).sum::<u32>() > 600,
            "{hi:?}"
        );
        assert_eq!(
            m.get_pixel(2, 0),
            hi,
            "a non-finite error shows as the maximum"
        );
    }

    #[test]
    fn panels_and_captions_have_the_expected_size() {
        let a = RgbImage::new(100, 50);
        let b = RgbImage::new(60, 70);
        let s = side_by_side(&[a.clone(), b], 4);
        assert_eq!((s.width(), s.height()), (164, 70));
        let c = captioned(&a, &["one".into(), "two".into()]);
        // scale 1: 4 + 2·12 + 4 = 32 rows of caption.
        assert_eq!((c.width(), c.height()), (100, 82));
    }
}
