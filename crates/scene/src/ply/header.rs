//! The PLY header: parsed by `ply-rs-bw`, then checked for what the mesh needs (a `vertex`
//! element with `x y z`, a `face` element with an integer index list), what it steps over
//! (one warning per element), and whether the bytes after it can hold the counts it declares.

use super::element::{INDEX_NAMES, SLOTS, Skip, UV_NAMES, slot};
use crate::error::{Location, SceneError, located_line};
use crate::wavefront_text::{lines, warning};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{ElementDef, Encoding, Header, PropertyType, ScalarType};
use std::io::Cursor;
use std::path::Path;

/// An element the mesh reads: its place among the elements, its count.
pub struct ElementAt {
    pub position: usize,
    pub count: usize,
}

/// The header and what the mesh takes from it.
pub struct Layout {
    pub header: Header,
    /// The offset of the first byte after `end_header`'s line.
    pub body_start: usize,
    /// The 1-based line number of the body's first line (ASCII files).
    pub body_line: u32,
    pub vertex: Option<ElementAt>,
    pub face: Option<ElementAt>,
    /// Whether the vertices carry `nx ny nz`.
    pub normals: bool,
    /// The `Vertex::values` slot of the UV pair read, if any.
    pub uv: Option<usize>,
    pub warnings: Vec<String>,
}

impl Layout {
    pub fn vertex_count(&self) -> usize {
        self.vertex.as_ref().map_or(0, |v| v.count)
    }

    pub fn face_count(&self) -> usize {
        self.face.as_ref().map_or(0, |f| f.count)
    }

    pub fn binary(&self) -> Option<bool> {
        match self.header.encoding {
            Encoding::Ascii => None,
            Encoding::BinaryBigEndian => Some(true),
            Encoding::BinaryLittleEndian => Some(false),
        }
    }
}

/// The header's lines as (1-based number, words), up to `end_header`.
struct Lines<'a> {
    file: &'a Path,
    bytes: &'a [u8],
    lines: Vec<(u32, usize, Vec<&'a str>)>,
}

impl Lines<'_> {
    /// The line declaring element `name`.
    fn element(&self, name: &str) -> Option<&(u32, usize, Vec<&str>)> {
        self.lines
            .iter()
            .find(|l| l.2.first() == Some(&"element") && l.2.get(1) == Some(&name))
    }

    fn error_at(&self, element: &str, message: String) -> SceneError {
        match self.element(element) {
            Some(&(_, start, _)) => SceneError::new(
                self.file,
                Some(Location::from_bytes(self.bytes, start..start)),
                element,
                message,
            ),
            None => SceneError::new(self.file, None, element, message),
        }
    }

    fn warn_at(&self, element: &str, message: &str) -> String {
        match self.element(element) {
            Some(&(number, _, _)) => warning(self.file, number, element, message),
            None => located_line(self.file, None, element, message),
        }
    }
}

/// The crate's message on one line (it indents details on lines of their own).
pub fn one_line(e: &impl std::fmt::Display) -> String {
    let text = e.to_string();
    let text = match text.split_once(": ") {
        Some((head, rest)) if head.starts_with("Line ") => rest.to_string(),
        _ => text,
    };
    text.split(['\n', '\t'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn read(bytes: &[u8], file: &Path) -> Result<Layout, SceneError> {
    let mut reader = Reader::new(Cursor::new(bytes));
    let parsed = Parser::<Skip>::new().read_header(&mut reader);
    let body_start = reader.get_ref().position() as usize;
    let header = parsed.map_err(|e| {
        let location = e.line().and_then(|n| {
            let line = lines(bytes).nth(n.checked_sub(1)?)?;
            Some(Location::from_bytes(bytes, line.start..line.start))
        });
        let why = one_line(&e);
        // The grammar's own report is a debug dump; the quoted line shows what it saw.
        let why = match why.split_once(" String: ") {
            Some(("Couldn't parse line.", _)) => "a line is none of ply, \
                format, comment, obj_info, element, property, end_header (or a misspelt type)"
                .to_string(),
            _ => why,
        };
        SceneError::new(
            file,
            location,
            "",
            format!("not a PLY header this reader accepts: {why}"),
        )
    })?;
    let head = &bytes[..body_start.min(bytes.len())];
    let lines = Lines {
        file,
        bytes,
        lines: lines(head)
            .map(|l| {
                let text = std::str::from_utf8(l.bytes).unwrap_or("");
                (l.number, l.start, text.split_ascii_whitespace().collect())
            })
            .collect(),
    };
    let body_line = head.iter().filter(|&&b| b == b'\n').count() as u32 + 1;
    let mut layout = Layout {
        header,
        body_start,
        body_line,
        vertex: None,
        face: None,
        normals: false,
        uv: None,
        warnings: Vec::new(),
    };
    for (position, (name, def)) in layout.header.elements.iter().enumerate() {
        let at = || ElementAt {
            position,
            count: def.count,
        };
        match name.as_str() {
            "vertex" => layout.vertex = Some(at()),
            "face" => layout.face = Some(at()),
            _ => layout.warnings.push(lines.warn_at(
                name,
                &format!("element `{name}` ({} entries) is not read", def.count),
            )),
        }
    }
    if layout.vertex.is_none() {
        return Err(SceneError::new(
            file,
            None,
            "vertex",
            "the header declares no `vertex` element: not a mesh",
        ));
    }
    let vertex = &layout.header.elements["vertex"];
    let (normals, uv, skipped) = vertex_properties(vertex, &lines)?;
    layout.normals = normals;
    layout.uv = uv;
    if !skipped.is_empty() {
        let m = format!("vertex properties not read: {}", skipped.join(", "));
        layout.warnings.push(lines.warn_at("vertex", &m));
    }
    if let Some(face) = layout.header.elements.get("face") {
        let skipped = face_properties(face, &lines)?;
        if !skipped.is_empty() {
            let m = format!("face properties not read: {}", skipped.join(", "));
            layout.warnings.push(lines.warn_at("face", &m));
        }
    }
    check_size(&layout, bytes.len(), &lines)?;
    Ok(layout)
}

fn integer(t: &ScalarType) -> bool {
    !matches!(t, ScalarType::Float | ScalarType::Double)
}

/// Whether the vertices have normals, the UV slot, and the property names not read.
fn vertex_properties(
    def: &ElementDef,
    lines: &Lines<'_>,
) -> Result<(bool, Option<usize>, Vec<String>), SceneError> {
    let scalar = |n: &str| {
        matches!(
            def.properties.get(n).map(|p| &p.data_type),
            Some(PropertyType::Scalar(_))
        )
    };
    for n in ["x", "y", "z"] {
        if !scalar(n) {
            return Err(lines.error_at(
                "vertex",
                format!("the `vertex` element needs a scalar property `{n}` (x, y and z)"),
            ));
        }
    }
    let normals = ["nx", "ny", "nz"].iter().all(|n| scalar(n));
    let uv = UV_NAMES
        .iter()
        .position(|pair| pair.iter().all(|n| scalar(n)))
        .map(|k| 6 + 2 * k);
    let used = |n: &str| match slot(n) {
        Some(s) if s < 3 => true,
        Some(s) if s < 6 => normals,
        Some(s) => uv.is_some_and(|u| s == u || s == u + 1) && s < SLOTS,
        None => false,
    };
    let skipped = def
        .properties
        .keys()
        .filter(|n| !(used(n) && scalar(n)))
        .cloned()
        .collect();
    Ok((normals, uv, skipped))
}

/// The face element's index list is a list of integers; returns the property names not read.
fn face_properties(def: &ElementDef, lines: &Lines<'_>) -> Result<Vec<String>, SceneError> {
    let Some(name) = INDEX_NAMES
        .iter()
        .find(|n| def.properties.contains_key(**n))
    else {
        return Err(lines.error_at(
            "face",
            "the `face` element has no `vertex_indices` (or `vertex_index`) list".into(),
        ));
    };
    match &def.properties[*name].data_type {
        PropertyType::List(count, item) if integer(count) && integer(item) => {}
        other => {
            return Err(lines.error_at(
                "face",
                format!(
                    "`{name}` must be a list of integers with an integer count, found {other:?}"
                ),
            ));
        }
    }
    Ok(def
        .properties
        .keys()
        .filter(|n| n.as_str() != *name)
        .cloned()
        .collect())
}

/// Bytes one element takes at least: binary, each scalar's size (a list's count alone); ASCII,
/// a character and a separator per value.
fn min_bytes(def: &ElementDef, binary: bool) -> u128 {
    let size = |t: &ScalarType| match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    };
    def.properties
        .values()
        .map(|p| match (&p.data_type, binary) {
            (_, false) => 2,
            (PropertyType::Scalar(t), true) | (PropertyType::List(t, _), true) => size(t),
        })
        .sum()
}

/// The declared counts fit in the bytes after the header: nothing is allocated for elements
/// a truncated or forged file cannot hold.
fn check_size(layout: &Layout, len: usize, lines: &Lines<'_>) -> Result<(), SceneError> {
    let binary = layout.binary().is_some();
    let available = len.saturating_sub(layout.body_start) as u128;
    let mut need: u128 = 0;
    for (name, def) in &layout.header.elements {
        need += def.count as u128 * min_bytes(def, binary);
        if need > available {
            return Err(lines.error_at(
                name,
                format!(
                    "the header declares {} `{name}` elements, but the {available} bytes after \
                     it cannot hold them (at least {need} bytes needed): the file is truncated \
                     or its header is wrong",
                    def.count
                ),
            ));
        }
    }
    Ok(())
}
