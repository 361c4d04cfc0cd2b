//! Lines and words of OBJ and MTL files, read as bytes: exporters write names and comments in
//! whatever encoding their platform uses, so only keywords and numbers must be ASCII; names
//! are decoded lossily and anything quoted in an error is escaped ([`crate::error`]).

use crate::error::{Location, SceneError, escape_bytes, located_line};
use std::borrow::Cow;
use std::ops::Range;
use std::path::Path;

/// One line: its 1-based number, its first byte's offset in the file, its bytes (no `\n`,
/// no trailing `\r`).
pub struct Line<'t> {
    pub number: u32,
    pub start: usize,
    pub bytes: &'t [u8],
}

/// A word of a line with its byte range in the whole text.
pub struct Word<'t> {
    pub bytes: &'t [u8],
    pub span: Range<usize>,
}

impl Word<'_> {
    /// The word as it may be quoted in a message.
    pub fn shown(&self) -> String {
        escape_bytes(self.bytes)
    }

    /// The word as text, when it is UTF-8 (numbers and indices always are).
    pub fn str(&self) -> Option<&str> {
        std::str::from_utf8(self.bytes).ok()
    }
}

/// The lines of `text`.
pub fn lines(text: &[u8]) -> impl Iterator<Item = Line<'_>> {
    lines_at(text, 0..text.len(), 1)
}

/// The lines of `text[range]` (the range starting at a line's first byte), numbered from
/// `first_number`, their offsets in the whole `text`: a piece of a file read in parallel.
pub fn lines_at(
    text: &[u8],
    range: std::ops::Range<usize>,
    first_number: u32,
) -> impl Iterator<Item = Line<'_>> {
    let mut offset = range.start;
    text[range]
        .split(|&b| b == b'\n')
        .enumerate()
        .map(move |(i, l)| {
            let start = offset;
            offset += l.len() + 1;
            Line {
                number: first_number + i as u32,
                start,
                bytes: l.strip_suffix(b"\r").unwrap_or(l),
            }
        })
}

impl<'t> Line<'t> {
    /// The line's byte range in the whole text.
    pub fn span(&self) -> Range<usize> {
        self.start..self.start + self.bytes.len()
    }

    /// The words (runs of non-whitespace bytes) of the line.
    pub fn words(&self) -> Vec<Word<'t>> {
        self.word_iter().collect()
    }

    /// [`Line::words`] without collecting them (no allocation per line).
    pub fn word_iter(&self) -> impl Iterator<Item = Word<'t>> + Clone + use<'t> {
        let (bytes, start) = (self.bytes, self.start);
        let base = bytes.as_ptr() as usize;
        bytes
            .split(u8::is_ascii_whitespace)
            .filter(|w| !w.is_empty())
            .map(move |w| {
                // The word's offset in the line: its address minus the line's.
                let s = w.as_ptr() as usize - base;
                Word {
                    bytes: w,
                    span: start + s..start + s + w.len(),
                }
            })
    }

    /// The first word, without collecting the others (the building pass's fast path).
    pub fn head(&self) -> &'t [u8] {
        self.bytes
            .split(u8::is_ascii_whitespace)
            .find(|w| !w.is_empty())
            .unwrap_or_default()
    }

    /// The text after the line's first word (`mtllib`, `usemtl`, `newmtl`: names may contain
    /// spaces), trimmed, decoded lossily.
    pub fn rest(&self) -> Cow<'t, str> {
        let trimmed = self.bytes.trim_ascii_start();
        let after = trimmed
            .iter()
            .position(u8::is_ascii_whitespace)
            .map_or(&[][..], |i| &trimmed[i..]);
        String::from_utf8_lossy(after.trim_ascii())
    }
}

/// The numbers after a line's first word, parsed (NaN where a word is not one): for lines a
/// prescan has checked.
pub fn numbers(line: &[u8]) -> ([f32; 4], usize) {
    let mut x = [f32::NAN; 4];
    let mut n = 0;
    let words = line
        .split(u8::is_ascii_whitespace)
        .filter(|w| !w.is_empty());
    for w in words.skip(1) {
        if let Some(slot) = x.get_mut(n) {
            *slot = std::str::from_utf8(w)
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(f32::NAN);
        }
        n += 1;
    }
    (x, n)
}

pub fn located(
    file: &Path,
    text: &[u8],
    span: Range<usize>,
    key: &str,
    message: impl Into<String>,
) -> SceneError {
    SceneError::new(file, Some(Location::from_bytes(text, span)), key, message)
}

/// A number that parses and is finite, or an error at the word.
pub fn finite_number(file: &Path, text: &[u8], w: &Word<'_>, key: &str) -> Result<f32, SceneError> {
    let err = |m: String| located(file, text, w.span.clone(), key, m);
    let x: f32 = w
        .str()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| err(format!("`{}` is not a number", w.shown())))?;
    if !x.is_finite() {
        return Err(err(format!("`{}` is not a finite number", w.shown())));
    }
    Ok(x)
}

/// A warning as one located line, `FILE:LINE: `key`: message`.
pub fn warning(file: &Path, line: u32, key: &str, message: &str) -> String {
    located_line(file, Some(line as usize), key, message)
}

/// An OBJ face reference's index, exactly as `i64::from_str` reads it (optional sign, ASCII
/// digits; `None` for anything else, non-UTF-8 bytes included), without the UTF-8 check and
/// the generic parser: both OBJ passes read two or three per face corner.
pub fn index(part: &[u8]) -> Option<i64> {
    let (negative, digits) = match part {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, part),
    };
    if digits.is_empty() {
        return None;
    }
    let mut n: i64 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        // Accumulated negatively, so that i64::MIN reads as it does with `parse`.
        n = n.checked_mul(10)?.checked_sub(i64::from(d - b'0'))?;
    }
    if negative { Some(n) } else { n.checked_neg() }
}

#[cfg(test)]
mod tests {
    #[test]
    fn indices_read_as_the_standard_parser_reads_them() {
        for s in [
            "1",
            "-1",
            "+7",
            "0",
            "-0",
            "42",
            "0012",
            "9223372036854775807",
            "-9223372036854775808",
            "9223372036854775808",
            "-9223372036854775809",
            "",
            "-",
            "+",
            "1a",
            " 1",
            "1 ",
            "--1",
            "+-1",
            "٣",
        ] {
            assert_eq!(super::index(s.as_bytes()), s.parse::<i64>().ok(), "{s:?}");
        }
    }
}
