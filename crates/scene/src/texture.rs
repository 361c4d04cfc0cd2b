//! Image texture files: PNG and JPEG through `image`, OpenEXR through `exr`, each file read
//! once per wrap mode and shared by every material that names it. 8- and 16-bit colour is
//! sRGB-decoded (PNG and JPEG store sRGB); EXR is linear as stored. The header is read first:
//! an image whose pyramid would not fit in the memory limit is refused before it is decoded.
//! Cut-out masks (`map_d`) read the image's alpha channel, or its first channel when it has
//! none, as stored (linear, not sRGB-decoded), into one bit a texel.

use crate::limits::{Limits, human_bytes};
use illum_geometry::AlphaMask;
use illum_shading::texture::srgb_to_linear;
use illum_shading::{Filter, ImageTexture, Texture, Wrap};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The textures a scene has loaded.
#[derive(Clone, Debug, Default)]
pub struct TextureFiles {
    /// Indexed by [`illum_shading::TextureId`].
    pub images: Vec<Arc<ImageTexture>>,
    by_file: HashMap<(PathBuf, Wrap, Filter), Texture>,
    masks: HashMap<(PathBuf, Wrap), Arc<AlphaMask>>,
    /// Bytes the loaded pyramids and masks hold.
    pub bytes: u64,
}

impl TextureFiles {
    /// The texture of the image at `path` (loaded on first use), or why it cannot be read.
    pub fn load(&mut self, path: &Path, wrap: Wrap, limits: &Limits) -> Result<Texture, String> {
        self.load_filtered(path, wrap, Filter::Mipmap, limits)
    }

    /// [`TextureFiles::load`] with a choice of filter.
    pub fn load_filtered(
        &mut self,
        path: &Path,
        wrap: Wrap,
        filter: Filter,
        limits: &Limits,
    ) -> Result<Texture, String> {
        let canonical = std::fs::canonicalize(path)
            .map_err(|e| format!("cannot read the texture {}: {e}", path.display()))?;
        if let Some(t) = self.by_file.get(&(canonical.clone(), wrap, filter)) {
            return Ok(*t);
        }
        let budget = limits.max_memory.saturating_sub(self.bytes);
        let mut image = decode(path, wrap, budget)
            .map_err(|why| format!("cannot read the texture {}: {why}", path.display()))?;
        image.filter = filter;
        self.bytes += image.heap_bytes() as u64;
        let t = Texture::Image {
            id: self.images.len() as u32,
            max: image.max(),
        };
        self.images.push(Arc::new(image));
        self.by_file.insert((canonical, wrap, filter), t);
        Ok(t)
    }
}

impl TextureFiles {
    /// The cut-out mask of the image at `path` (loaded on first use), or why it cannot be read.
    pub fn load_alpha(
        &mut self,
        path: &Path,
        wrap: Wrap,
        limits: &Limits,
    ) -> Result<Arc<AlphaMask>, String> {
        let canonical = std::fs::canonicalize(path)
            .map_err(|e| format!("cannot read the texture {}: {e}", path.display()))?;
        if let Some(m) = self.masks.get(&(canonical.clone(), wrap)) {
            return Ok(m.clone());
        }
        let budget = limits.max_memory.saturating_sub(self.bytes);
        let (width, height, alpha) = decode_alpha(path, budget)
            .map_err(|why| format!("cannot read the texture {}: {why}", path.display()))?;
        let mask = AlphaMask::new(width, height, &alpha, wrap == Wrap::Clamp).ok_or_else(|| {
            format!(
                "cannot read the texture {}: the image is empty",
                path.display()
            )
        })?;
        self.bytes += mask.heap_bytes() as u64;
        let mask = Arc::new(mask);
        self.masks.insert((canonical, wrap), mask.clone());
        Ok(mask)
    }
}

/// Alpha (or the first channel) of every texel, row-major from the top, as stored.
fn decode_alpha(path: &Path, budget: u64) -> Result<(u32, u32, Vec<f32>), String> {
    let exr = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if exr {
        use exr::prelude::*;
        let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| e.to_string())?;
        let header = meta.headers.first().ok_or("the file has no image")?;
        let has_alpha = header.channels.list.iter().any(|c| c.name.eq("A"));
        let size = header.layer_size;
        let (w, h) = (
            u32::try_from(size.width()).map_err(|_| "too wide")?,
            u32::try_from(size.height()).map_err(|_| "too tall")?,
        );
        check_size_for(w, h, alpha_bytes(w, h), budget)?;
        let image = read_first_rgba_layer_from_file(
            path,
            |res, _| (res.width(), vec![0.0f32; res.width() * res.height()]),
            move |(w, px), pos, (r, _g, _b, a): (f32, f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = if has_alpha { a } else { r }
            },
        )
        .map_err(|e| e.to_string())?;
        let (_, alpha) = image.layer_data.channel_data.pixels;
        return Ok((w, h, alpha));
    }
    let open = || open_image(path);
    let (w, h) = open()?.into_dimensions().map_err(|e| e.to_string())?;
    check_size_for(w, h, alpha_bytes(w, h), budget)?;
    let img = open()?.decode().map_err(|e| e.to_string())?;
    let channel = if img.color().has_alpha() { 3 } else { 0 };
    let alpha = img.to_rgba32f().pixels().map(|p| p.0[channel]).collect();
    Ok((w, h, alpha))
}

/// What a mask needs while it is read besides the decoder's buffer: the mask, the float RGBA
/// copy (8 bytes a texel beyond the buffer's) and the alpha values.
fn alpha_bytes(w: u32, h: u32) -> u64 {
    AlphaMask::bytes_for(w, h).saturating_add(u64::from(w) * u64::from(h) * 12)
}

/// Refuses a `width × height` image whose pyramid (and the decoder's buffer, at most 8 bytes
/// a texel) would not fit in `budget` bytes.
fn check_size(width: u32, height: u32, budget: u64) -> Result<(), String> {
    check_size_for(
        width,
        height,
        ImageTexture::bytes_for(width, height),
        budget,
    )
}

/// Refuses a `width × height` image that needs `kept` bytes besides the decoder's buffer (at
/// most 8 bytes a texel) if that exceeds `budget`.
fn check_size_for(width: u32, height: u32, kept: u64, budget: u64) -> Result<(), String> {
    let need = kept.saturating_add(u64::from(width) * u64::from(height) * 8);
    if need > budget {
        return Err(format!(
            "a {width}×{height} texture needs about {}, more than the {} left of the memory \
             limit; raise it with --max-memory",
            human_bytes(need),
            human_bytes(budget)
        ));
    }
    Ok(())
}

fn decode(path: &Path, wrap: Wrap, budget: u64) -> Result<ImageTexture, String> {
    let exr = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let (width, height, texels) = if exr {
        decode_exr(path, budget)?
    } else {
        decode_image(path, budget)?
    };
    ImageTexture::new(width, height, texels, wrap)
        .ok_or_else(|| "the image is empty or holds values that are not finite".to_string())
}

/// The image file at `path`, its format guessed from its bytes (opened once for the header's
/// size check and again to decode, so nothing is decoded before the check).
fn open_image(
    path: &Path,
) -> Result<image::ImageReader<std::io::BufReader<std::fs::File>>, String> {
    image::ImageReader::open(path)
        .map_err(|e| e.to_string())?
        .with_guessed_format()
        .map_err(|e| e.to_string())
}

fn decode_image(path: &Path, budget: u64) -> Result<(u32, u32, Vec<[f32; 3]>), String> {
    let open = || open_image(path);
    let (w, h) = open()?.into_dimensions().map_err(|e| e.to_string())?;
    check_size(w, h, budget)?;
    let img = open()?.decode().map_err(|e| e.to_string())?;
    let texels = if img.color().bytes_per_pixel() <= img.color().channel_count() {
        // 8 bits a channel: a table of the 256 decoded values.
        let table: Vec<f32> = (0..=255u8).map(srgb_to_linear).collect();
        img.to_rgb8()
            .pixels()
            .map(|p| p.0.map(|c| table[c as usize]))
            .collect()
    } else {
        img.to_rgb32f()
            .pixels()
            .map(|p| p.0.map(srgb_float_to_linear))
            .collect()
    };
    Ok((w, h, texels))
}

/// The sRGB decode of a value in [0, 1] (16-bit images).
fn srgb_float_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn decode_exr(path: &Path, budget: u64) -> Result<(u32, u32, Vec<[f32; 3]>), String> {
    use exr::prelude::*;
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(|e| e.to_string())?;
    let size = meta
        .headers
        .first()
        .ok_or("the file has no image")?
        .layer_size;
    let (w, h) = (
        u32::try_from(size.width()).map_err(|_| "too wide")?,
        u32::try_from(size.height()).map_err(|_| "too tall")?,
    );
    check_size(w, h, budget)?;
    let image = read_first_rgba_layer_from_file(
        path,
        |res, _| (res.width(), vec![[0.0f32; 3]; res.width() * res.height()]),
        |(w, px), pos, (r, g, b, _a): (f32, f32, f32, f32)| px[pos.y() * *w + pos.x()] = [r, g, b],
    )
    .map_err(|e| e.to_string())?;
    let (_, texels) = image.layer_data.channel_data.pixels;
    Ok((w, h, texels))
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_math::Rgb;

    fn write_png(path: &Path, w: u32, h: u32, px: &[[u8; 3]]) {
        let buf: Vec<u8> = px.iter().flatten().copied().collect();
        image::save_buffer(path, &buf, w, h, image::ExtendedColorType::Rgb8).unwrap();
    }

    #[test]
    fn png_is_srgb_decoded_loaded_once_and_refused_beyond_the_limit() {
        let dir = std::env::temp_dir().join(format!("illum-tex-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("two.png");
        write_png(&p, 2, 1, &[[255, 0, 10], [0, 188, 0]]);
        let limits = Limits::default();
        let mut files = TextureFiles::default();
        let a = files.load(&p, Wrap::Repeat, &limits).unwrap();
        let b = files
            .load(&dir.join(".").join("two.png"), Wrap::Repeat, &limits)
            .unwrap();
        assert_eq!(a, b, "one file, one texture");
        assert_eq!(files.images.len(), 1);
        let t = &files.images[0];
        assert_eq!(t.size(), (2, 1));
        assert_eq!(
            t.max(),
            Rgb::new(1.0, srgb_to_linear(188), 10.0 / 255.0 / 12.92)
        );
        assert_eq!(files.bytes, t.heap_bytes() as u64);
        let small = Limits {
            max_memory: 32,
            ..Limits::default()
        };
        let e = TextureFiles::default()
            .load(&p, Wrap::Repeat, &small)
            .unwrap_err();
        assert!(e.contains("2×1 texture needs about"), "{e}");
        // Not an image: an error, not a panic.
        let bad = dir.join("bad.png");
        std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        let e = TextureFiles::default()
            .load(&bad, Wrap::Repeat, &limits)
            .unwrap_err();
        assert!(e.contains("bad.png"), "{e}");
        let e = TextureFiles::default()
            .load(&dir.join("missing.png"), Wrap::Repeat, &limits)
            .unwrap_err();
        assert!(e.contains("missing.png"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
