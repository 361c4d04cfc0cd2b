//! Image files: PNG (8-bit sRGB, after the exposure and tone curve of [`crate::tone`]) and EXR
//! (linear 32-bit float RGB, never tone mapped), written atomically — to a
//! temporary file beside the target, flushed, then renamed over it — so a failed or
//! interrupted write never leaves half a file and never touches the previous one.

use crate::film::Film;
use crate::tone::Tone;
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

/// [`srgb_encode`] by table: `lower[k]` is the smallest non-negative f32 that encodes to `k` or
/// more, found by bisection over the f32 bit patterns (which order non-negative floats) with
/// [`srgb_encode`] itself, so the table gives its results bit for bit — `powf` and a `floorf`
/// libcall per channel were a fifth of a whole 800×600 local render's instructions
/// (callgrind), eight comparisons are not. Exactness rests on `srgb_encode` being monotone
/// on [0, 1], checked over every f32 there by `srgb_table_equals_the_function_everywhere`
/// (ignored by default: 1e9 evaluations) and around every threshold in the default suite.
/// The lookup starts from the code of the value's bucket of 2^16 bit patterns (`first`) and
/// steps over the thresholds in the bucket (at most one in [0, 1], whose encode rises by under
/// one code per bucket): one load and one or two comparisons, where the bisection's eight
/// dependent ones cost a twentieth of a Whitted render's whole process in `perf`.
pub struct SrgbTable {
    lower: [f32; 256],
    /// `first[i]`: the code of the f32 with bits `i << BUCKET_SHIFT`, for every bucket that
    /// starts in [0, 1].
    first: Box<[u8]>,
}

/// Bit patterns per bucket of [`SrgbTable::first`]: 2^16.
const BUCKET_SHIFT: u32 = 16;

impl SrgbTable {
    pub fn new() -> SrgbTable {
        let mut lower = [0.0f32; 256];
        for (k, slot) in lower.iter_mut().enumerate().skip(1) {
            // Invariant: encode(bits lo) < k ≤ encode(bits hi).
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if usize::from(srgb_encode(f32::from_bits(mid))) >= k {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            *slot = f32::from_bits(hi);
        }
        // The thresholds are sorted: one walk over the buckets and the thresholds together.
        let buckets = (1.0f32.to_bits() >> BUCKET_SHIFT) as usize + 1;
        let mut k = 0;
        let first = (0..buckets)
            .map(|i| {
                let start = f32::from_bits((i as u32) << BUCKET_SHIFT);
                while k < 255 && start >= lower[k + 1] {
                    k += 1;
                }
                k as u8
            })
            .collect();
        SrgbTable { lower, first }
    }

    /// The shared table, built on first use (≈ 8,000 `powf`).
    pub fn get() -> &'static SrgbTable {
        static TABLE: std::sync::OnceLock<SrgbTable> = std::sync::OnceLock::new();
        TABLE.get_or_init(SrgbTable::new)
    }

    /// Equal to `srgb_encode(linear)` for every f32, NaN and infinities included.
    #[inline]
    pub fn encode(&self, linear: f32) -> u8 {
        // NaN fails both comparisons and encodes to 0, as in `srgb_encode`; so do negatives.
        if !(linear >= self.lower[1]) {
            return 0;
        }
        if linear >= self.lower[255] {
            return 255;
        }
        // Here 0 < linear < 1: its bucket lies in the table, and the bucket's code is its own
        // or one less, since no bucket holds two thresholds
        // (`no_bucket_holds_two_thresholds`): one comparison, no loop. `k < 255`, because
        // `linear < lower[255]`.
        let k = self.first[(linear.to_bits() >> BUCKET_SHIFT) as usize];
        k + u8::from(linear >= self.lower[usize::from(k) + 1])
    }
}

impl Default for SrgbTable {
    fn default() -> SrgbTable {
        SrgbTable::new()
    }
}

/// 8-bit sRGB bytes, row-major RGB.
pub fn film_to_srgb8(film: &Film) -> Vec<u8> {
    film_to_srgb8_toned(film, &Tone::IDENTITY)
}

/// 8-bit sRGB bytes of the film after `tone` (exposure and tone curve), row-major RGB.
///
/// Runs on the current rayon pool in runs of [`SRGB_RUN`] pixels: the conversion happens after
/// the render, on one thread it was 3.8 % of a whole 800×600 Whitted process's
/// instructions (callgrind), and every byte depends on its own pixel only.
pub fn film_to_srgb8_toned(film: &Film, tone: &Tone) -> Vec<u8> {
    use rayon::prelude::*;
    let table = SrgbTable::get();
    // Three bytes per pixel written in place (a `flat_map` collect pushes byte by byte).
    let mut out = vec![0u8; 3 * film.pixels.len()];
    out.par_chunks_mut(3 * SRGB_RUN)
        .zip(film.pixels.par_chunks(SRGB_RUN))
        .for_each(|(bytes, pixels)| {
            let rgb = bytes.chunks_exact_mut(3).zip(pixels);
            if tone.is_identity() {
                // The encode clamps by itself: no transform, so the default PNG keeps its bytes.
                for (o, p) in rgb {
                    o.copy_from_slice(&[table.encode(p.x), table.encode(p.y), table.encode(p.z)]);
                }
            } else {
                let e = |v: f32| table.encode(tone.map(v));
                for (o, p) in rgb {
                    o.copy_from_slice(&[e(p.x), e(p.y), e(p.z)]);
                }
            }
        });
    out
}

/// Pixels per task of [`film_to_srgb8_toned`]: 48 KiB of output, thousands of times a task's
/// cost in the pool.
const SRGB_RUN: usize = 1 << 14;

/// Writes the film as an 8-bit sRGB PNG, clamped (no exposure, no tone curve).
pub fn write_png(target: &Path, film: &Film) -> io::Result<()> {
    write_png_toned(target, film, &Tone::IDENTITY)
}

/// Writes the film as an 8-bit sRGB PNG after `tone` (a render's `RenderSettings::tone`).
pub fn write_png_toned(target: &Path, film: &Film, tone: &Tone) -> io::Result<()> {
    use image::ImageEncoder;
    let bytes = film_to_srgb8_toned(film, tone);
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
/// settings and statistics, as pbrt-v4 does), in name order. The film's window becomes the
/// EXR data window and the full frame its display window.
///
/// The same film and attributes always give the same bytes: see [`exr_bytes`].
pub fn write_exr(target: &Path, film: &Film, attributes: &[(String, String)]) -> io::Result<()> {
    let bytes = exr_bytes(film, attributes)?;
    write_atomic(target, |w| w.write_all(&bytes))
}

/// The bytes of the EXR file [`write_exr`] writes.
///
/// The `exr` crate keeps custom header attributes in a `std::collections::HashMap`, whose
/// iteration order is seeded at random per process: two runs would write the same attributes in
/// different orders, and the files would differ. So the crate writes the image with no custom
/// attribute, and the attributes are spliced in here, in the caller's order, just before the
/// header's terminating null byte, sorted by name (a reader that loses the order, as the exr
/// crate's does, can still write back the same bytes); the chunk offset table that follows holds absolute file
/// offsets, so each entry is moved by the number of bytes inserted (OpenEXR file layout: magic,
/// version, attributes `name\0 type\0 size value`, `\0`, offset table, chunks).
pub fn exr_bytes(film: &Film, attributes: &[(String, String)]) -> io::Result<Vec<u8>> {
    use exr::prelude::*;
    let (w, h) = (film.width() as usize, film.height() as usize);
    if w == 0 || h == 0 {
        return Err(io::Error::other("an EXR image needs at least one pixel"));
    }
    let mut layer_attributes = LayerAttributes::named("");
    layer_attributes.layer_name = None;
    layer_attributes.layer_position = Vec2(film.window.x0 as i32, film.window.y0 as i32);
    layer_attributes.software_name = Some(Text::from("illum"));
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
    let mut plain = Vec::new();
    image
        .write()
        .non_parallel()
        .to_buffered(io::Cursor::new(&mut plain))
        .map_err(io::Error::other)?;
    splice_text_attributes(&plain, attributes)
}

/// Reads a NUL-terminated string starting at `at`; returns (string, index after the NUL).
fn c_str(bytes: &[u8], at: usize) -> io::Result<(&[u8], usize)> {
    let len = bytes
        .get(at..)
        .and_then(|b| b.iter().position(|&c| c == 0))
        .ok_or_else(|| io::Error::other("malformed EXR header"))?;
    Ok((&bytes[at..at + len], at + len + 1))
}

fn splice_text_attributes(plain: &[u8], attributes: &[(String, String)]) -> io::Result<Vec<u8>> {
    let bad = || io::Error::other("malformed EXR header");
    // Magic (4 bytes) and version (4 bytes); then attributes until an empty name.
    let mut at = 8;
    loop {
        let (name, next) = c_str(plain, at)?;
        if name.is_empty() {
            break;
        }
        let (_, next) = c_str(plain, next)?;
        let size = plain.get(next..next + 4).ok_or_else(bad)?;
        let size = i32::from_le_bytes(size.try_into().map_err(|_| bad())?);
        at = next + 4 + usize::try_from(size).map_err(|_| bad())?;
    }
    let header_end = at; // the terminating NUL
    let mut sorted: Vec<&(String, String)> = attributes.iter().collect();
    sorted.sort();
    let mut extra = Vec::new();
    for (k, v) in sorted {
        // Short names keep the file readable without the "long names" version flag (31 bytes).
        if k.is_empty() || k.len() > 31 || k.contains('\0') || v.contains('\0') {
            return Err(io::Error::other(format!(
                "EXR attribute {k:?}: names must be 1 to 31 bytes, without NUL"
            )));
        }
        extra.extend_from_slice(k.as_bytes());
        extra.push(0);
        extra.extend_from_slice(b"string\0");
        let len = i32::try_from(v.len()).map_err(|_| bad())?;
        extra.extend_from_slice(&len.to_le_bytes());
        extra.extend_from_slice(v.as_bytes());
    }
    let delta = extra.len() as u64;
    // Offset table: one u64 per chunk; the first chunk starts right after it, which tells how
    // many entries there are.
    let table = header_end + 1;
    let first = plain.get(table..table + 8).ok_or_else(bad)?;
    let first = u64::from_le_bytes(first.try_into().map_err(|_| bad())?);
    let entries = usize::try_from(first)
        .ok()
        .and_then(|f| f.checked_sub(table))
        .filter(|n| n % 8 == 0)
        .ok_or_else(bad)?
        / 8;
    let mut out = Vec::with_capacity(plain.len() + extra.len());
    out.extend_from_slice(&plain[..header_end]);
    out.extend_from_slice(&extra);
    out.push(0);
    for i in 0..entries {
        let e = plain
            .get(table + 8 * i..table + 8 * i + 8)
            .ok_or_else(bad)?;
        let offset = u64::from_le_bytes(e.try_into().map_err(|_| bad())?);
        out.extend_from_slice(&(offset + delta).to_le_bytes());
    }
    out.extend_from_slice(&plain[table + 8 * entries..]);
    Ok(out)
}

/// An EXR image as illum wrote it: the film (window = data window, full frame = display
/// window) and its text attributes, in file order.
#[derive(Clone, Debug)]
pub struct ExrImage {
    pub film: Film,
    pub attributes: Vec<(String, String)>,
}

/// Reads an RGB EXR file (any EXR with R, G, B channels; other channels are ignored).
pub fn read_exr(path: &Path) -> io::Result<ExrImage> {
    use exr::prelude::*;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |res, _| {
                (
                    res.width(),
                    vec![illum_math::Rgb::ZERO; res.width() * res.height()],
                )
            },
            |(w, px), pos, (r, g, b): (f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = illum_math::Rgb::new(r, g, b)
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| io::Error::other(e.to_string()))?;
    let layer = &image.layer_data;
    let display = image.attributes.display_window;
    let pos = layer.attributes.layer_position;
    let (w, h) = (layer.size.width(), layer.size.height());
    let not_window = || {
        io::Error::other("the data window does not lie inside a display window starting at (0, 0)")
    };
    if display.position.x() != 0 || display.position.y() != 0 {
        return Err(not_window());
    }
    let full = (display.size.width(), display.size.height());
    let x0 = u32::try_from(pos.x()).map_err(|_| not_window())?;
    let y0 = u32::try_from(pos.y()).map_err(|_| not_window())?;
    let window = crate::film::PixelWindow {
        x0,
        y0,
        x1: x0 + w as u32,
        y1: y0 + h as u32,
    };
    if window.x1 as usize > full.0 || window.y1 as usize > full.1 {
        return Err(not_window());
    }
    // The exr crate's map loses the order in the file; name order is deterministic.
    let mut attributes = Vec::new();
    for (k, v) in layer.attributes.other.iter().chain(&image.attributes.other) {
        if let AttributeValue::Text(t) = v {
            attributes.push((k.to_string(), t.to_string()));
        }
    }
    attributes.sort();
    Ok(ExrImage {
        film: Film {
            full_width: full.0 as u32,
            full_height: full.1 as u32,
            window,
            pixels: layer.channel_data.pixels.1.clone(),
        },
        attributes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every f32 within 4096 ulps of each threshold, a stride through the rest of [0, 1], and
    /// the special values: the table and the function agree bit for bit.
    #[test]
    fn srgb_table_equals_the_function_near_every_threshold() {
        let table = SrgbTable::new();
        let check = |v: f32| assert_eq!(table.encode(v), srgb_encode(v), "at {v:e}");
        for k in 1..256 {
            let b = table.lower[k].to_bits();
            assert!(table.lower[k] >= table.lower[k - 1], "monotone at {k}");
            for bits in b.saturating_sub(4096)..=b + 4096 {
                check(f32::from_bits(bits));
            }
        }
        for bits in (0..=1.0f32.to_bits()).step_by(9973) {
            check(f32::from_bits(bits));
        }
        for v in [
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            -1.0,
            2.0,
            f32::MAX,
            f32::MIN_POSITIVE,
            0.0031308,
        ] {
            check(v);
        }
        assert_eq!(table.encode(0.5), 188);
        assert_eq!(table.encode(1.0), 255);
    }

    /// The premise of `SrgbTable::encode`'s single step: consecutive thresholds in [0, 1] lie
    /// in different buckets, so a value is at most one threshold above its bucket's code.
    #[test]
    fn no_bucket_holds_two_thresholds() {
        let table = SrgbTable::new();
        for k in 2..256 {
            let (a, b) = (table.lower[k - 1].to_bits(), table.lower[k].to_bits());
            assert!(
                a >> BUCKET_SHIFT < b >> BUCKET_SHIFT,
                "thresholds {} and {k} share bucket {}",
                k - 1,
                b >> BUCKET_SHIFT
            );
        }
    }

    /// A film converted in several runs gives the bytes of the per-pixel encode, toned or not.
    #[test]
    fn conversion_over_runs_is_per_pixel() {
        let (w, h) = (300u32, 120u32);
        let mut film = Film::new(w, h, crate::film::PixelWindow::full(w, h));
        for (i, p) in film.pixels.iter_mut().enumerate() {
            let x = i as f32 / (w * h) as f32;
            *p = illum_math::Rgb::new(x, 1.3 * x - 0.1, (7.0 * x).fract());
        }
        assert!(film.pixels.len() > 2 * SRGB_RUN);
        let bytes = film_to_srgb8(&film);
        for (i, p) in film.pixels.iter().enumerate() {
            let want = [srgb_encode(p.x), srgb_encode(p.y), srgb_encode(p.z)];
            assert_eq!(bytes[3 * i..3 * i + 3], want, "pixel {i}");
        }
    }

    /// Exhaustive over [0, 1] (about 1.07e9 values, a minute in release): run with
    /// `cargo test --release -p illum-render -- --ignored srgb_table`.
    #[test]
    #[ignore]
    fn srgb_table_equals_the_function_everywhere() {
        let table = SrgbTable::new();
        for bits in 0..=1.0f32.to_bits() {
            let v = f32::from_bits(bits);
            assert_eq!(table.encode(v), srgb_encode(v), "at {v:e}");
        }
    }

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

    fn test_film() -> Film {
        let window = crate::film::PixelWindow {
            x0: 2,
            y0: 1,
            x1: 7,
            y1: 20,
        };
        let mut film = Film::new(9, 23, window);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            *p = illum_math::Rgb::new(i as f32 * 0.25, 1.0 / (1.0 + i as f32), -0.0);
        }
        film
    }

    #[test]
    fn exr_bytes_are_deterministic_and_round_trip() {
        let film = test_film();
        let attributes: Vec<(String, String)> = (0..12)
            .map(|i| (format!("illum:key{i}"), format!("value {i}")))
            .collect();
        let a = exr_bytes(&film, &attributes).unwrap();
        let mut reversed = attributes.clone();
        reversed.reverse();
        assert_eq!(
            exr_bytes(&film, &reversed).unwrap(),
            a,
            "written in name order"
        );
        // Each call builds fresh hash maps inside the exr crate with fresh random seeds, so
        // without the splice twelve attributes could come out in any order.
        for _ in 0..4 {
            assert_eq!(exr_bytes(&film, &attributes).unwrap(), a);
        }
        let dir = std::env::temp_dir().join(format!("illum-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.exr");
        write_exr(&path, &film, &attributes).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), a);
        let back = read_exr(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(back.film.window, film.window);
        assert_eq!((back.film.full_width, back.film.full_height), (9, 23));
        for (p, q) in back.film.pixels.iter().zip(&film.pixels) {
            assert_eq!(
                p.to_array().map(f32::to_bits),
                q.to_array().map(f32::to_bits)
            );
        }
        let mut sorted = attributes.clone();
        sorted.sort();
        assert_eq!(back.attributes, sorted);
    }

    #[test]
    fn bad_attribute_names_are_refused() {
        let film = test_film();
        let long = vec![("x".repeat(32), "v".to_string())];
        assert!(exr_bytes(&film, &long).is_err());
        let nul = vec![("k".to_string(), "a\0b".to_string())];
        assert!(exr_bytes(&film, &nul).is_err());
    }
}
