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
/// The same lines as `split(|&b| b == b'\n')` (an empty last line after a final break), found
/// by `memchr`'s vector search rather than a byte-by-byte predicate, which was a fifth of a
/// 1M-triangle OBJ's reading time (`perf`).
pub fn lines_at(
    text: &[u8],
    range: std::ops::Range<usize>,
    first_number: u32,
) -> impl Iterator<Item = Line<'_>> {
    let (mut offset, end, mut number) = (range.start, range.end, first_number);
    let mut done = false;
    std::iter::from_fn(move || {
        if done {
            return None;
        }
        let rest = &text[offset..end];
        let l = match memchr::memchr(b'\n', rest) {
            Some(len) => &rest[..len],
            None => {
                done = true;
                rest
            }
        };
        let line = Line {
            number,
            start: offset,
            bytes: l.strip_suffix(b"\r").unwrap_or(l),
        };
        offset += l.len() + 1;
        number += 1;
        Some(line)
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
            *slot = short_decimal(w)
                .or_else(|| std::str::from_utf8(w).ok().and_then(|s| s.parse().ok()))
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
    if let Some(x) = short_decimal(w.bytes) {
        return Ok(x);
    }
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

/// `text` as `f32::from_str` reads it, for the numbers exporters write (`-0.998027`: a sign,
/// digits, a point, at most ten decimals, a significand below 2^24); `None` for any other
/// form, which the caller hands to the standard parser. Both the significand `m` and `10^k`
/// (`k ≤ 10`: 5^10 < 2^24) are exact f32s, so the one IEEE division `m / 10^k` is the
/// correctly rounded value of the decimal, as `from_str` gives it (Clinger 1990's fast path,
/// which the standard parser also takes, after a UTF-8 check and a general scan that cost a
/// 1M-triangle OBJ's vertex lines two thirds of their reading time, callgrind).
pub fn short_decimal(text: &[u8]) -> Option<f32> {
    const POW10: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    let (negative, body) = match text {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, text),
    };
    // Digits before and after the point in two plain loops; up to 19 digits cannot overflow
    // a u64 (10^19 < 2^64), and more are refused below before `m` is used.
    let digit = |i: usize| body.get(i).filter(|b| b.is_ascii_digit());
    let (mut m, mut i) = (0u64, 0);
    while let Some(&d) = digit(i) {
        m = m.wrapping_mul(10).wrapping_add(u64::from(d - b'0'));
        i += 1;
    }
    let whole = i;
    let mut k = 0;
    if body.get(i) == Some(&b'.') {
        i += 1;
        while let Some(&d) = digit(i) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d - b'0'));
            i += 1;
        }
        k = i - whole - 1;
    }
    let digits = whole + k;
    if i != body.len() || digits == 0 || digits > 19 || m >= 1 << 24 || k >= POW10.len() {
        return None;
    }
    let x = m as f32 / POW10[k];
    Some(if negative { -x } else { x })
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
    /// The lines are `split`'s, with their numbers and offsets, whatever the range.
    #[test]
    fn lines_are_the_pieces_between_line_breaks() {
        let text = b"v 1 2 3\r\n\nf 1 2 3\n\n# end\r\nlast";
        for (start, first) in [(0, 1), (9, 3), (10, 3), (text.len(), 7)] {
            for end in [text.len(), text.len() - 4, 18] {
                if end < start {
                    continue;
                }
                let got: Vec<_> = super::lines_at(text, start..end, first)
                    .map(|l| (l.number, l.start, l.bytes.to_vec()))
                    .collect();
                let mut offset = start;
                let want: Vec<_> = text[start..end]
                    .split(|&b| b == b'\n')
                    .enumerate()
                    .map(|(i, l)| {
                        let s = offset;
                        offset += l.len() + 1;
                        (
                            first + i as u32,
                            s,
                            l.strip_suffix(b"\r").unwrap_or(l).to_vec(),
                        )
                    })
                    .collect();
                assert_eq!(got, want, "{start}..{end}");
            }
        }
    }

    /// Wherever the fast path answers, it is `f32::from_str`'s value bit for bit; it answers
    /// for the exporters' forms, and leaves the rest (exponents, long significands, more than
    /// ten decimals, words that are not numbers) to the standard parser.
    #[test]
    fn short_decimals_read_as_the_standard_parser_reads_them() {
        let same = |s: &str| {
            let fast = super::short_decimal(s.as_bytes());
            if let Some(x) = fast {
                let std: f32 = s
                    .parse()
                    .unwrap_or_else(|_| panic!("{s:?} is not a number"));
                assert_eq!(x.to_bits(), std.to_bits(), "{s:?}");
            }
            fast.is_some()
        };
        for s in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.000000",
            "1.",
            ".5",
            "-.5",
            "+.5",
            "1.220000",
            "-0.998027",
            "16777215",
            "0.16777215",
            "1677721.5",
            "123.4567",
            "0.1234567",
            "0.0000000001",
            "9.999999",
        ] {
            assert!(same(s), "{s:?} takes the fast path");
        }
        for s in [
            "",
            "-",
            "+",
            ".",
            "-.",
            "1.2.3",
            "1e5",
            "1E-3",
            "inf",
            "NaN",
            "16777216",
            "0.00000000001",
            "12345678901",
            "99999999999999999999",
            " 1",
            "1 ",
            "--1",
            "1-",
            "0x10",
            "١",
        ] {
            assert!(!same(s), "{s:?} goes to the standard parser");
        }
        // Random significands and decimal counts, printed as exporters print them.
        let mut rng = illum_math::xorshift::XorShift64::new(0x2545_f491_4f6c_dd1d);
        let mut taken = 0;
        for _ in 0..400_000 {
            let state = rng.next_u64();
            let m = (state >> 40) as u32 % (1 << 25);
            let k = (state >> 20) as usize % 12;
            let digits = format!("{m:0>width$}", width = k + 1);
            let (int, frac) = digits.split_at(digits.len() - k);
            let sign = ["", "-", "+"][(state % 3) as usize];
            taken += usize::from(same(&format!("{sign}{int}.{frac}")));
            taken += usize::from(same(&format!("{sign}{m}")));
        }
        assert!(taken > 400_000, "the fast path answered {taken} times");
    }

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
