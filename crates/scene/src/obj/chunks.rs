//! The OBJ text cut at line ends into pieces of about a megabyte, with what each piece needs
//! to be read on its own: its first line's number and the `v`, `vt`, `vn` defined before it
//! (OBJ indices count from the start of the file). Both passes run over the pieces in
//! parallel; every result is the one a single sequential pass gives, whatever the cut.

use crate::wavefront_text::{Line, lines_at};
use rayon::prelude::*;
use std::ops::Range;

const PIECE_BYTES: usize = 1 << 20;

pub struct Chunk {
    pub range: Range<usize>,
    pub first_line: u32,
    /// `v`, `vt`, `vn` lines before the piece.
    pub before: [i64; 3],
    /// `v`, `vt`, `vn` lines in the piece.
    pub inside: [i64; 3],
}

impl Chunk {
    pub fn lines<'t>(&self, text: &'t [u8]) -> impl Iterator<Item = Line<'t>> + use<'t> {
        lines_at(text, self.range.clone(), self.first_line)
    }
}

/// The `v`, `vt`, `vn` lines of the whole file, from its pieces.
pub fn defined(chunks: &[Chunk]) -> [i64; 3] {
    chunks
        .last()
        .map_or([0; 3], |c| [0, 1, 2].map(|k| c.before[k] + c.inside[k]))
}

/// The slot of a vertex-data line (`v` 0, `vt` 1, `vn` 2).
pub fn vertex_slot(head: &[u8]) -> Option<usize> {
    match head {
        b"v" => Some(0),
        b"vt" => Some(1),
        b"vn" => Some(2),
        _ => None,
    }
}

/// The pieces of `text`, in order, covering it.
pub fn chunks(text: &[u8]) -> Vec<Chunk> {
    chunks_of(text, PIECE_BYTES)
}

/// [`chunks`] of about `piece_bytes` each (tests cut small files into many pieces with it).
pub fn chunks_of(text: &[u8], piece_bytes: usize) -> Vec<Chunk> {
    let mut ranges = Vec::new();
    let mut start = 0;
    while start < text.len() {
        let mut end = (start + piece_bytes.max(1)).min(text.len());
        if let Some(nl) = text[end..].iter().position(|&b| b == b'\n') {
            end += nl + 1;
        } else {
            end = text.len();
        }
        ranges.push(start..end);
        start = end;
    }
    let counted: Vec<(u32, [i64; 3])> = ranges
        .par_iter()
        .map(|r| {
            let newlines = text[r.clone()].iter().filter(|&&b| b == b'\n').count() as u32;
            let mut inside = [0i64; 3];
            for line in lines_at(text, r.clone(), 0) {
                if let Some(slot) = vertex_slot(line.head()) {
                    inside[slot] += 1;
                }
            }
            (newlines, inside)
        })
        .collect();
    let (mut first_line, mut before) = (1u32, [0i64; 3]);
    ranges
        .into_iter()
        .zip(counted)
        .map(|(range, (newlines, inside))| {
            let c = Chunk {
                range,
                first_line,
                before,
                inside,
            };
            first_line += newlines;
            for k in 0..3 {
                before[k] += inside[k];
            }
            c
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_cover_the_text_at_line_ends_with_the_counts_before_them() {
        // Lines of 30 bytes: about 35,000 per piece.
        let mut text = Vec::new();
        for i in 0..100_000 {
            let line = match i % 3 {
                0 => format!("v {i} 0 0 # padding to 30 b\n"),
                1 => format!("vn 0 {i} 1 # padding to 30 \n"),
                _ => format!("f 1 2 3 # {i:>19}\n"),
            };
            text.extend_from_slice(line.as_bytes());
        }
        text.extend_from_slice(b"vt 0 0"); // no final newline
        let cs = chunks(&text);
        assert!(cs.len() >= 3, "{} pieces", cs.len());
        assert_eq!(cs[0].range.start, 0);
        assert_eq!(cs.last().unwrap().range.end, text.len());
        let mut all: Vec<(u32, usize)> = Vec::new();
        for (k, c) in cs.iter().enumerate() {
            if k > 0 {
                assert_eq!(cs[k - 1].range.end, c.range.start);
                assert_eq!(text[c.range.start - 1], b'\n');
                for s in 0..3 {
                    assert_eq!(c.before[s], cs[k - 1].before[s] + cs[k - 1].inside[s]);
                }
            }
            all.extend(
                c.lines(&text)
                    .filter(|l| !l.bytes.is_empty())
                    .map(|l| (l.number, l.start)),
            );
        }
        let whole: Vec<(u32, usize)> = crate::wavefront_text::lines(&text)
            .filter(|l| !l.bytes.is_empty())
            .map(|l| (l.number, l.start))
            .collect();
        assert_eq!(
            all, whole,
            "the same lines, numbers and offsets as one pass"
        );
        let last = cs.last().unwrap();
        let total: Vec<i64> = (0..3).map(|s| last.before[s] + last.inside[s]).collect();
        assert_eq!(total, vec![33_334, 1, 33_333]);
        assert!(chunks(b"").is_empty());
    }
}
