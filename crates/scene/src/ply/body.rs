//! The PLY body, one element at a time: ASCII lines through `ply-rs-bw`'s line reader, binary
//! records through its little- or big-endian element readers, each error at its place (the
//! line of an ASCII file, the element and byte offset of a binary one).

use super::header::{Layout, one_line};
use crate::error::{Location, SceneError};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{ElementDef, PropertyAccess};
use std::io::{Cursor, ErrorKind};
use std::path::Path;

/// Where an element came from.
#[derive(Clone, Debug)]
pub enum Place {
    /// An ASCII line: its 1-based number and byte range.
    Line {
        number: u32,
        start: usize,
        end: usize,
    },
    /// A binary record: the element's index and its first byte.
    Byte { element: usize, offset: usize },
}

impl Place {
    /// An error at this place of `bytes` (the whole file).
    pub fn error(&self, file: &Path, bytes: &[u8], key: &str, message: String) -> SceneError {
        match *self {
            Place::Line { start, end, .. } => SceneError::new(
                file,
                Some(Location::from_bytes(bytes, start..end)),
                key,
                message,
            ),
            Place::Byte { offset, .. } => {
                SceneError::new(file, None, key, format!("{message} (at byte {offset})"))
            }
        }
    }
}

/// The unread part of the body.
pub struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    /// The number of the line at `pos` (ASCII).
    line: u32,
    /// `Some(big_endian)` for a binary body.
    binary: Option<bool>,
}

impl<'a> Body<'a> {
    pub fn new(bytes: &'a [u8], layout: &Layout) -> Body<'a> {
        Body {
            bytes,
            pos: layout.body_start,
            line: layout.body_line,
            binary: layout.binary(),
        }
    }

    /// Element `i` of `def`, read with `E`'s setters.
    pub fn next<E: PropertyAccess>(
        &mut self,
        file: &Path,
        def: &ElementDef,
        i: usize,
    ) -> Result<(E, Place), SceneError> {
        let name = def.name.as_str();
        let truncated = |at: String| {
            SceneError::new(
                file,
                None,
                name,
                format!(
                    "the file ends {at} of the {} `{name}` elements its header declares: it is \
                     truncated",
                    def.count
                ),
            )
        };
        let parser = Parser::<E>::new();
        let Some(big_endian) = self.binary else {
            let place = self
                .next_line()
                .ok_or_else(|| truncated(format!("after {i}")))?;
            let Place::Line { start, end, .. } = place else {
                unreachable!("an ASCII body yields lines")
            };
            let here = |m: String| place.error(file, self.bytes, name, m);
            let text = std::str::from_utf8(&self.bytes[start..end])
                .map_err(|_| here(format!("`{name}` element {i}: the line is not ASCII text")))?;
            let e = parser
                .read_ascii_element(text, def)
                .map_err(|e| here(format!("`{name}` element {i}: {}", one_line(&e))))?;
            return Ok((e, place));
        };
        let place = Place::Byte {
            element: i,
            offset: self.pos,
        };
        let mut cursor = Cursor::new(self.bytes);
        cursor.set_position(self.pos as u64);
        let read = if big_endian {
            parser.read_big_endian_element(&mut cursor, def)
        } else {
            parser.read_little_endian_element(&mut cursor, def)
        };
        let e = read.map_err(|e| {
            if e.kind() == ErrorKind::UnexpectedEof {
                truncated(format!("inside element {i} (byte {})", self.pos))
            } else {
                place.error(
                    file,
                    self.bytes,
                    name,
                    format!("`{name}` element {i}: {}", one_line(&e)),
                )
            }
        })?;
        self.pos = cursor.position() as usize;
        Ok((e, place))
    }

    /// The next line that is not blank, or `None` at the end of the file.
    fn next_line(&mut self) -> Option<Place> {
        while self.pos < self.bytes.len() {
            let rest = &self.bytes[self.pos..];
            let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let (start, number) = (self.pos, self.line);
            self.pos += len + 1;
            self.line += 1;
            let text = &rest[..len];
            let end = start + text.strip_suffix(b"\r").unwrap_or(text).len();
            if !text.trim_ascii().is_empty() {
                return Some(Place::Line { number, start, end });
            }
        }
        None
    }
}
