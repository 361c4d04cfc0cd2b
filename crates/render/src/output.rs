//! Image files: PNG (8-bit sRGB) and EXR (linear 32-bit float RGB), written atomically — to a
//! temporary file beside the target, flushed, then renamed over it — so a failed or
//! interrupted write never leaves half a file and never touches the previous one.

use crate::film::Film;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The sRGB transfer function (IEC 61966-2-1) of a linear value clamped to [0, 1], as 8 bits.
#[inline]
pub fn srgb_encode(linear: f32) -> u8 {
    let v = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    let e = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8
}

/// Inverse of the sRGB transfer function, for 8-bit values.
#[inline]
pub fn srgb_decode(encoded: u8) -> f32 {
    let e = f32::from(encoded) / 255.0;
    if e <= 0.040_45 {
        e / 12.92
    } else {
        ((e + 0.055) / 1.055).powf(2.4)
    }
}

/// File formats illum writes, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Png,
    Exr,
}

impl ImageFormat {
    pub fn from_path(path: &Path) -> Option<ImageFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(ImageFormat::Png),
            "exr" => Some(ImageFormat::Exr),
            _ => None,
        }
    }
}

fn temp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `target` through `write`, atomically.
pub fn write_atomic(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let tmp = temp_path(target);
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        Ok(())
    })();
    match result.and_then(|()| std::fs::rename(&tmp, target)) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// 8-bit sRGB bytes, row-major RGB.
pub fn film_to_srgb8(film: &Film) -> Vec<u8> {
    film.pixels
        .iter()
        .flat_map(|p| [srgb_encode(p.x), srgb_encode(p.y), srgb_encode(p.z)])
        .collect()
}

pub fn write_png(target: &Path, film: &Film) -> io::Result<()> {
    use image::ImageEncoder;
    let bytes = film_to_srgb8(film);
    write_atomic(target, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                &bytes,
                film.width(),
                film.height(),
                image::ExtendedColorType::Rgb8,
            )
            .map_err(io::Error::other)
    })
}

/// Writes linear RGB. `attributes` are stored as text attributes in the EXR header (render
/// settings and statistics, as pbrt-v4 does). The film's window becomes the EXR data window
/// and the full frame its display window.
pub fn write_exr(target: &Path, film: &Film, attributes: &[(String, String)]) -> io::Result<()> {
    use exr::prelude::*;
    let (w, h) = (film.width() as usize, film.height() as usize);
    let mut layer_attributes = LayerAttributes::named("");
    layer_attributes.layer_name = None;
    layer_attributes.layer_position = Vec2(film.window.x0 as i32, film.window.y0 as i32);
    layer_attributes.software_name = Some(Text::from("illum"));
    for (k, v) in attributes {
        let (Some(key), Some(value)) = (Text::new_or_none(k), Text::new_or_none(v)) else {
            continue;
        };
        layer_attributes
            .other
            .insert(key, AttributeValue::Text(value));
    }
    let pixels = &film.pixels;
    let layer = Layer::new(
        (w, h),
        layer_attributes,
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgb(|pos: Vec2<usize>| {
            let p = pixels[pos.y() * w + pos.x()];
            (p.x, p.y, p.z)
        }),
    );
    let mut image = Image::from_layer(layer);
    image.attributes.display_window = IntegerBounds::new(
        (0, 0),
        (film.full_width as usize, film.full_height as usize),
    );
    write_atomic(target, |out| {
        image
            .write()
            .non_parallel()
            .to_buffered(out)
            .map_err(io::Error::other)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_reference_points() {
        assert_eq!(srgb_encode(0.0), 0);
        assert_eq!(srgb_encode(1.0), 255);
        assert_eq!(srgb_encode(2.0), 255, "clamped");
        assert_eq!(srgb_encode(-1.0), 0, "clamped");
        assert_eq!(srgb_encode(f32::NAN), 0);
        // 0.5 linear is 0.7353569 encoded: 187.5 → 188.
        assert_eq!(srgb_encode(0.5), 188);
        // Linear segment: 0.002 → 12.92·0.002·255 = 6.59 → 7.
        assert_eq!(srgb_encode(0.002), 7);
        // 0.214041 encodes to 127.49996: rounds down, not up.
        assert_eq!(srgb_encode(0.214_041), 127);
        for v in 0..=255u8 {
            assert_eq!(srgb_encode(srgb_decode(v)), v, "round trip {v}");
        }
    }
}
