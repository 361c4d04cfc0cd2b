//! The film: linear RGB pixels of a window of the full frame.

use illum_math::Rgb;

/// A rectangle of pixels `[x0, x1) × [y0, y1)` within a `full_width × full_height` frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelWindow {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl PixelWindow {
    pub fn full(width: u32, height: u32) -> PixelWindow {
        PixelWindow {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    pub fn area(&self) -> usize {
        self.width() as usize * self.height() as usize
    }
}

/// Linear radiance per pixel, row-major from the window's top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub full_width: u32,
    pub full_height: u32,
    pub window: PixelWindow,
    pub pixels: Vec<Rgb>,
}

impl Film {
    pub fn new(full_width: u32, full_height: u32, window: PixelWindow) -> Film {
        Film {
            full_width,
            full_height,
            window,
            pixels: vec![Rgb::ZERO; window.area()],
        }
    }

    pub fn width(&self) -> u32 {
        self.window.width()
    }

    pub fn height(&self) -> u32 {
        self.window.height()
    }

    /// Pixel at window coordinates `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width() as usize + x as usize]
    }
}
