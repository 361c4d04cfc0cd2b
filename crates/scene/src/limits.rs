//! Resource limits, checked before any work starts: a scene that asks for more samples, a deeper
//! ray tree or more memory than allowed is refused with a message that names the limit and the
//! command-line flag that raises it (pbrt-v4 and Mitsuba simply start and run out of memory or
//! time; a job scheduler's users would rather know up front).

use std::path::Path;

/// Camera samples (width × height × spp) allowed by default: 10^10, about a 4K frame at 1 200
/// samples per pixel — hours of Whitted tracing on a workstation. Raised by `--max-samples`.
pub const DEFAULT_MAX_SAMPLES: u64 = 10_000_000_000;

/// Deepest ray tree allowed by default: POV-Ray caps `max_trace_level` at 256. The Whitted
/// tracer recurses once per level, so the render threads' stacks are sized from this (see
/// [`stack_bytes`]). Raised by `--max-depth-limit`.
pub const DEFAULT_MAX_DEPTH: u32 = 256;

/// Memory assumed available when `/proc/meminfo` cannot be read (not Linux): 4 GiB.
pub const FALLBACK_MEMORY: u64 = 4 << 30;

/// Bytes a triangle costs once loaded, built and rendered: the `Shape::Triangle` primitive with
/// its material id (3 vertices × 16-byte `Vec3A` + id, padded: 64), one BVH leaf reference and
/// its share of inner nodes (a binary BVH has n − 1 inner nodes of 32 bytes, a wide BVH fewer
/// but larger: 48 per triangle covers both), the loader's indexed mesh (3 × u32 indices, a
/// vertex shared by about 6 triangles: 12 + 16/2 = 20, rounded up to 32 for normals and
/// material ids) and the build's temporary arrays (bounding boxes and centroids, 32).
pub const BYTES_PER_TRIANGLE: u64 = 64 + 48 + 32 + 32;

/// Bytes a pixel costs: the film (16-byte `Vec3A`, which tiles write in place) and the encoded
/// output (up to 12 for 32-bit float RGB).
pub const BYTES_PER_PIXEL: u64 = 16 + 12;

/// Stack a render thread needs per ray-tree level of the Whitted recursion, with margin
/// (`Tracer::radiance` keeps a few hundred bytes per frame; measured far below this).
pub const STACK_BYTES_PER_LEVEL: u64 = 16 << 10;

/// The limits a render must stay within.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest width × height × spp.
    pub max_samples: u64,
    /// Largest `max_depth`.
    pub max_depth: u32,
    /// Largest estimated memory of the frame and the meshes, in bytes.
    pub max_memory: u64,
}

impl Default for Limits {
    /// The defaults above, with `max_memory` = the memory available now ([`mem_available`]).
    fn default() -> Limits {
        Limits {
            max_samples: DEFAULT_MAX_SAMPLES,
            max_depth: DEFAULT_MAX_DEPTH,
            max_memory: mem_available().unwrap_or(FALLBACK_MEMORY),
        }
    }
}

/// `MemAvailable` of `/proc/meminfo` in bytes: the kernel's estimate of the memory a new
/// program can use without swapping (Linux ≥ 3.14).
pub fn mem_available() -> Option<u64> {
    parse_meminfo(&std::fs::read_to_string("/proc/meminfo").ok()?)
}

fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line.split_whitespace().skip(1);
    let value: u64 = words.next()?.parse().ok()?;
    let unit = match words.next() {
        Some("kB") | Some("KB") | Some("kb") => 1024,
        None => 1,
        Some(_) => return None,
    };
    value.checked_mul(unit)
}

/// Estimated bytes of a mesh of `triangles` triangles once loaded and built.
pub fn mesh_bytes(triangles: u64) -> u64 {
    triangles.saturating_mul(BYTES_PER_TRIANGLE)
}

/// Estimated bytes of the frame buffers for a window of `pixels` pixels.
pub fn frame_bytes(pixels: u64) -> u64 {
    pixels.saturating_mul(BYTES_PER_PIXEL)
}

/// Stack size for a render thread tracing ray trees up to `max_depth` levels.
pub fn stack_bytes(max_depth: u32) -> usize {
    let bytes =
        (8u64 << 20).saturating_add(u64::from(max_depth).saturating_mul(STACK_BYTES_PER_LEVEL));
    usize::try_from(bytes).unwrap_or(usize::MAX)
}

/// Bytes in a human unit: `1.5 GiB`.
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// A limit exceeded; the message says which limit and which flag raises it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LimitError {
    pub message: String,
}

impl Limits {
    /// width × height × spp within `max_samples`.
    pub fn check_samples(&self, width: u32, height: u32, spp: u32) -> Result<(), LimitError> {
        let n = u128::from(width) * u128::from(height) * u128::from(spp);
        if n > u128::from(self.max_samples) {
            return Err(LimitError {
                message: format!(
                    "{width} × {height} pixels × {spp} spp = {n} camera samples is beyond the \
                     limit of {} samples; raise it with --max-samples {n}",
                    self.max_samples
                ),
            });
        }
        Ok(())
    }

    /// `max_depth` within the depth limit.
    pub fn check_depth(&self, max_depth: u32) -> Result<(), LimitError> {
        if max_depth > self.max_depth {
            return Err(LimitError {
                message: format!(
                    "max_depth {max_depth} is beyond the ray-depth limit of {}; raise it with \
                     --max-depth-limit {max_depth}",
                    self.max_depth
                ),
            });
        }
        Ok(())
    }

    /// A frame (window) of `pixels` pixels fits in `max_memory`.
    pub fn check_frame(&self, pixels: u64) -> Result<(), LimitError> {
        let need = frame_bytes(pixels);
        if need > self.max_memory {
            return Err(LimitError {
                message: format!(
                    "a frame of {pixels} pixels needs about {} ({BYTES_PER_PIXEL} bytes per \
                     pixel), more than the memory limit of {}; raise it with --max-memory {}",
                    human_bytes(need),
                    human_bytes(self.max_memory),
                    suggest_memory(need)
                ),
            });
        }
        Ok(())
    }

    /// A mesh of `triangles` triangles fits in `max_memory` (its estimate by [`mesh_bytes`]).
    /// The mesh loader calls this after counting faces and before building anything.
    pub fn check_mesh(&self, file: &Path, triangles: u64) -> Result<(), LimitError> {
        let need = mesh_bytes(triangles);
        if need > self.max_memory {
            return Err(LimitError {
                message: format!(
                    "the mesh {} has {triangles} triangles, which need about {} \
                     ({BYTES_PER_TRIANGLE} bytes per triangle), more than the memory limit of \
                     {}; raise it with --max-memory {}",
                    file.display(),
                    human_bytes(need),
                    human_bytes(self.max_memory),
                    suggest_memory(need)
                ),
            });
        }
        Ok(())
    }
}

/// A `--max-memory` value (in MiB-rounded units) that admits `need` bytes.
fn suggest_memory(need: u64) -> String {
    let mib = need.div_ceil(1 << 20);
    if mib >= 1024 {
        format!("{}G", mib.div_ceil(1024))
    } else {
        format!("{mib}M")
    }
}

/// Parses a memory size: a number of bytes with an optional unit `K`, `M`, `G`, `T` (powers of
/// 1024; `KiB`, `MB`, … accepted and read the same way).
pub fn parse_memory(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .parse()
        .map_err(|_| format!("{text:?} is not a size (examples: 512M, 16G, 1073741824)"))?;
    let scale: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kb" | "kib" => 1 << 10,
        "m" | "mb" | "mib" => 1 << 20,
        "g" | "gb" | "gib" => 1 << 30,
        "t" | "tb" | "tib" => 1 << 40,
        _ => return Err(format!("{text:?}: unknown unit (use K, M, G or T)")),
    };
    let bytes = value * scale as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("{text:?} is not a usable memory size"));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_is_read_in_kib() {
        let text = "MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   2048 kB\n";
        assert_eq!(parse_meminfo(text), Some(2048 * 1024));
        assert_eq!(parse_meminfo("MemTotal: 1 kB\n"), None);
        assert!(mem_available().is_none_or(|m| m > 0));
    }

    #[test]
    fn sizes_parse_with_binary_units() {
        assert_eq!(parse_memory("512M"), Ok(512 << 20));
        assert_eq!(parse_memory("16G"), Ok(16 << 30));
        assert_eq!(parse_memory("1.5g"), Ok(3 << 29));
        assert_eq!(parse_memory("4096"), Ok(4096));
        assert_eq!(parse_memory("2KiB"), Ok(2048));
        assert!(parse_memory("lots").is_err());
        assert!(parse_memory("0").is_err());
        assert!(parse_memory("5X").is_err());
    }

    #[test]
    fn limits_name_their_flag() {
        let l = Limits {
            max_samples: 100,
            max_depth: 4,
            max_memory: 1 << 20,
        };
        assert!(l.check_samples(10, 10, 1).is_ok());
        let e = l.check_samples(10, 10, 2).unwrap_err().message;
        assert!(
            e.contains("200 camera samples") && e.contains("--max-samples 200"),
            "{e}"
        );
        // No overflow for the largest request: u32::MAX³ fits in u128.
        assert!(l.check_samples(u32::MAX, u32::MAX, u32::MAX).is_err());
        assert!(l.check_depth(4).is_ok());
        assert!(
            l.check_depth(5)
                .unwrap_err()
                .message
                .contains("--max-depth-limit 5")
        );
        // 1 MiB / 176 bytes per triangle = 5957 triangles.
        assert!(l.check_mesh(Path::new("m.obj"), 5957).is_ok());
        let e = l.check_mesh(Path::new("m.obj"), 5958).unwrap_err().message;
        assert!(e.contains("m.obj") && e.contains("--max-memory 2M"), "{e}");
        assert_eq!(mesh_bytes(u64::MAX), u64::MAX, "saturates");
        assert!(
            l.check_frame(u64::from(u32::MAX) * u64::from(u32::MAX))
                .is_err()
        );
    }

    #[test]
    fn human_units() {
        assert_eq!(human_bytes(512), "512 bytes");
        assert_eq!(human_bytes(3 << 29), "1.5 GiB");
    }
}
