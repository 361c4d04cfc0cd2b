//! The elements the mesh reads, as `ply-rs-bw` fills them: a `vertex`'s scalars by name into
//! fixed slots, a `face`'s index list of any integer type, and anything else dropped.

use ply_rs_bw::ply::{PropertyAccess, PropertyAccessResult};

/// Slots of [`Vertex::values`]: position, normal, then the four UV spellings in the order
/// they are preferred.
pub const X: usize = 0;
pub const NX: usize = 3;
pub const UV_NAMES: [[&str; 2]; 4] = [
    ["u", "v"],
    ["s", "t"],
    ["texture_u", "texture_v"],
    ["texture_s", "texture_t"],
];
pub const SLOTS: usize = 6 + 2 * UV_NAMES.len();

pub fn slot(name: &str) -> Option<usize> {
    match name {
        "x" => Some(X),
        "y" => Some(X + 1),
        "z" => Some(X + 2),
        "nx" => Some(NX),
        "ny" => Some(NX + 1),
        "nz" => Some(NX + 2),
        _ => UV_NAMES
            .iter()
            .enumerate()
            .find_map(|(k, pair)| pair.iter().position(|n| *n == name).map(|j| 6 + 2 * k + j)),
    }
}

/// One `vertex` element: the scalars the mesh uses, as f32.
pub struct Vertex {
    pub values: [f32; SLOTS],
}

impl Vertex {
    fn put(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        match slot(name) {
            Some(s) => {
                // Out of f32 range becomes ±∞, refused as not finite.
                self.values[s] = v as f32;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::Ignored,
        }
    }
}

impl PropertyAccess for Vertex {
    fn new() -> Vertex {
        Vertex {
            values: [f32::NAN; SLOTS],
        }
    }
    fn set_char(&mut self, n: &str, v: i8) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_uchar(&mut self, n: &str, v: u8) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_short(&mut self, n: &str, v: i16) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_ushort(&mut self, n: &str, v: u16) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_int(&mut self, n: &str, v: i32) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_uint(&mut self, n: &str, v: u32) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_float(&mut self, n: &str, v: f32) -> PropertyAccessResult {
        self.put(n, f64::from(v))
    }
    fn set_double(&mut self, n: &str, v: f64) -> PropertyAccessResult {
        self.put(n, v)
    }
}

/// The names of the face element's index list.
pub const INDEX_NAMES: [&str; 2] = ["vertex_indices", "vertex_index"];

/// One `face` element: its vertex indices (any integer list type), or the first negative one.
pub struct Face {
    pub indices: Vec<u32>,
    pub negative: Option<i64>,
}

impl Face {
    fn put<T: Copy + Into<i64>>(&mut self, name: &str, list: &[T]) -> PropertyAccessResult {
        if !INDEX_NAMES.contains(&name) {
            return PropertyAccessResult::Ignored;
        }
        self.indices.clear();
        for &v in list {
            let v: i64 = v.into();
            match u32::try_from(v) {
                Ok(i) => self.indices.push(i),
                Err(_) => {
                    self.negative.get_or_insert(v);
                }
            }
        }
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for Face {
    fn new() -> Face {
        Face {
            indices: Vec::new(),
            negative: None,
        }
    }
    fn set_list_char(&mut self, n: &str, v: Vec<i8>) -> PropertyAccessResult {
        self.put(n, &v)
    }
    fn set_list_uchar(&mut self, n: &str, v: Vec<u8>) -> PropertyAccessResult {
        self.put(n, &v)
    }
    fn set_list_short(&mut self, n: &str, v: Vec<i16>) -> PropertyAccessResult {
        self.put(n, &v)
    }
    fn set_list_ushort(&mut self, n: &str, v: Vec<u16>) -> PropertyAccessResult {
        self.put(n, &v)
    }
    fn set_list_int(&mut self, n: &str, v: Vec<i32>) -> PropertyAccessResult {
        self.put(n, &v)
    }
    fn set_list_uint(&mut self, n: &str, v: Vec<u32>) -> PropertyAccessResult {
        self.put(n, &v)
    }
}

/// An element the mesh does not use: read (the format has no lengths to skip by) and dropped.
pub struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Skip {
        Skip
    }
}
