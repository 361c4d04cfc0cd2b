//! `--crop x0,y0,x1,y1` and `--tile I/N`: which part of the frame one process renders.
//!
//! A pixel's value depends only on the scene, the settings, its coordinates and the seed, so a
//! tile rendered alone holds exactly the bits the same pixels have in a full render, and
//! `illum merge` can reassemble the frame byte for byte.

use crate::failure::Failure;
use illum_render::PixelWindow;

/// Tile `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileSpec {
    pub index: u32,
    pub count: u32,
}

/// A crop in pixels, `x0,y0,x1,y1`: `x0 ≤ x < x1`, `y0 ≤ y < y1` (pbrt-v4's `--pixelbounds`, in
/// this order).
pub fn parse_crop(s: &str) -> Result<PixelWindow, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [x0, y0, x1, y1] = parts[..] else {
        return Err(format!(
            "{s:?}: expected four pixel coordinates x0,y0,x1,y1 (e.g. 0,0,400,300)"
        ));
    };
    let n = |t: &str| {
        t.parse::<u32>()
            .map_err(|_| format!("{s:?}: {t:?} is not a non-negative integer"))
    };
    let c = PixelWindow {
        x0: n(x0)?,
        y0: n(y0)?,
        x1: n(x1)?,
        y1: n(y1)?,
    };
    if c.x0 >= c.x1 || c.y0 >= c.y1 {
        return Err(format!(
            "{s:?}: an empty crop; x0 < x1 and y0 < y1 are required (x1, y1 are exclusive)"
        ));
    }
    Ok(c)
}

pub fn parse_tile(s: &str) -> Result<TileSpec, String> {
    let Some((i, n)) = s.split_once('/') else {
        return Err(format!(
            "{s:?}: expected I/N, tile I of N counting from 0 (e.g. 0/4)"
        ));
    };
    let index: u32 = i
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: {i:?} is not a tile index"))?;
    let count: u32 = n
        .trim()
        .parse()
        .map_err(|_| format!("{s:?}: {n:?} is not a tile count"))?;
    if count == 0 {
        return Err(format!("{s:?}: the tile count must be at least 1"));
    }
    if index >= count {
        return Err(format!("{s:?}: tile indices run from 0 to {}", count - 1));
    }
    Ok(TileSpec { index, count })
}

/// Rows of band `index` of `count`: `[⌊index·H/count⌋, ⌊(index+1)·H/count⌋)`, so bands differ
/// by at most one row and cover the frame exactly once.
pub fn band(index: u32, count: u32, height: u32) -> (u32, u32) {
    let at = |i: u32| (u64::from(i) * u64::from(height) / u64::from(count)) as u32;
    (at(index), at(index + 1))
}

/// The window a crop or tile selects in a `width × height` frame.
pub fn window(
    crop: Option<PixelWindow>,
    tile: Option<TileSpec>,
    width: u32,
    height: u32,
) -> Result<Option<PixelWindow>, Failure> {
    if let Some(c) = crop {
        if c.x1 > width || c.y1 > height {
            return Err(Failure::input(format!(
                "--crop {},{},{},{} reaches outside the {width}×{height} frame (x1 ≤ {width}, \
                 y1 ≤ {height})",
                c.x0, c.y0, c.x1, c.y1
            )));
        }
        return Ok(Some(c));
    }
    if let Some(t) = tile {
        if t.count > height {
            return Err(Failure::input(format!(
                "--tile {}/{}: the frame has only {height} rows, so it cannot be cut into {} \
                 bands of at least one row",
                t.index, t.count, t.count
            )));
        }
        let (y0, y1) = band(t.index, t.count, height);
        return Ok(Some(PixelWindow {
            x0: 0,
            y0,
            x1: width,
            y1,
        }));
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_every_row_once() {
        for height in [1, 7, 12, 100, 601] {
            for count in 1..=height.min(13) {
                let mut next = 0;
                for i in 0..count {
                    let (a, b) = band(i, count, height);
                    assert_eq!(a, next, "h={height} n={count} i={i}");
                    assert!(b > a);
                    assert!(b - a == height / count || b - a == height / count + 1);
                    next = b;
                }
                assert_eq!(next, height);
            }
        }
    }

    #[test]
    fn parsing() {
        assert_eq!(
            parse_crop("1, 2,30,40"),
            Ok(PixelWindow {
                x0: 1,
                y0: 2,
                x1: 30,
                y1: 40
            })
        );
        assert!(parse_crop("1,2,3").is_err());
        assert!(parse_crop("5,0,5,10").is_err());
        assert!(parse_crop("-1,0,5,10").is_err());
        assert_eq!(parse_tile("3/4"), Ok(TileSpec { index: 3, count: 4 }));
        assert!(parse_tile("4/4").is_err());
        assert!(parse_tile("0/0").is_err());
        assert!(parse_tile("1").is_err());
    }

    #[test]
    fn windows() {
        let w = window(None, Some(TileSpec { index: 1, count: 4 }), 10, 10)
            .ok()
            .flatten()
            .unwrap();
        assert_eq!((w.x0, w.y0, w.x1, w.y1), (0, 2, 10, 5));
        assert!(
            window(
                None,
                Some(TileSpec {
                    index: 0,
                    count: 11
                }),
                10,
                10
            )
            .is_err()
        );
        let c = PixelWindow {
            x0: 0,
            y0: 0,
            x1: 11,
            y1: 5,
        };
        assert!(window(Some(c), None, 10, 10).is_err());
    }
}
