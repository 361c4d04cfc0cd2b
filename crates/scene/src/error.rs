//! Scene errors that point at a place: file, line, column and key, with the offending text
//! quoted under the line (the way rustc and pbrt-v4's `FileLoc` do).

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A location in a text file, 1-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    /// Characters before the offending text on its line, plus one (an invalid byte counts as
    /// one character).
    pub column: usize,
    /// The whole source line, quoted safely: control characters and bytes that are not UTF-8
    /// are escaped ([`escape_bytes`]), so a binary file cannot drive the terminal.
    pub source_line: String,
    /// Where the caret starts in `source_line` (characters before it).
    pub caret: usize,
    /// Width of the offending text as quoted, in characters (at least 1).
    pub width: usize,
}

impl Location {
    /// Maps a byte span of `text` to a location.
    pub fn from_span(text: &str, span: Range<usize>) -> Location {
        Location::from_bytes(text.as_bytes(), span)
    }

    /// Maps a byte span of `text`, which need not be UTF-8, to a location.
    pub fn from_bytes(text: &[u8], span: Range<usize>) -> Location {
        let continuation = |b: u8| b & 0xc0 == 0x80;
        let mut start = span.start.min(text.len());
        // A span inside a multi-byte character points at the character.
        for _ in 0..3 {
            if start > 0 && start < text.len() && continuation(text[start]) {
                start -= 1;
            }
        }
        let line_start = text[..start]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        let line_end = text[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(text.len(), |i| start + i);
        let line = text[..start].iter().filter(|&&b| b == b'\n').count() + 1;
        let mut end = span.end.clamp(start, line_end);
        while end < line_end && continuation(text[end]) {
            end += 1;
        }
        let mut whole = &text[line_start..line_end];
        if let Some(stripped) = whole.strip_suffix(b"\r") {
            whole = stripped;
        }
        let prefix = &text[line_start..start];
        let marked = &text[start..end.max(start)];
        let caret = escape_bytes(prefix).chars().count();
        Location {
            line,
            column: characters(prefix) + 1,
            source_line: escape_bytes(whole),
            caret,
            width: escape_bytes(marked).chars().count().max(1),
        }
    }
}

/// Characters of `bytes` read as UTF-8, each invalid byte counting as one.
fn characters(bytes: &[u8]) -> usize {
    bytes
        .utf8_chunks()
        .map(|c| c.valid().chars().count() + c.invalid().len())
        .sum()
}

/// Whether `c` would be unsafe or invisible in a terminal: control characters (C0, DEL, C1)
/// other than tab, and the bidirectional overrides that reorder what follows them.
fn unsafe_char(c: char) -> bool {
    (c.is_control() && c != '\t') || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `bytes` as printable text: valid UTF-8 as written, except control characters (`\x00`,
/// `\x1b`, `\u{85}`) and every byte that is not UTF-8 (`\xff`), which are escaped.
pub fn escape_bytes(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len());
    for chunk in bytes.utf8_chunks() {
        out.push_str(&escape_str(chunk.valid(), false));
        for b in chunk.invalid() {
            out.push_str(&format!("\\x{b:02x}"));
        }
    }
    out
}

/// `text` with its unsafe characters escaped (newlines kept when `keep_newlines`).
fn escape_str(text: &str, keep_newlines: bool) -> std::borrow::Cow<'_, str> {
    let bad = |c: char| unsafe_char(c) && !(keep_newlines && c == '\n');
    if !text.chars().any(bad) {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            c if !bad(c) => out.push(c),
            c if (c as u32) < 0x80 => out.push_str(&format!("\\x{:02x}", c as u32)),
            c => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
        }
    }
    out.into()
}

/// Why a scene could not be loaded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub file: PathBuf,
    /// Where in the file, when the error has a place (not for "file not found").
    pub location: Option<Box<Location>>,
    /// Dotted path of the offending key, e.g. `object[2].radius` (empty when not about a key).
    pub key: String,
    pub message: String,
    /// A suggestion, e.g. the nearest valid key for a misspelt one.
    pub help: Option<String>,
}

impl SceneError {
    pub fn new(
        file: &Path,
        location: Option<Location>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            location: location.map(Box::new),
            key: key.into(),
            message: message.into(),
            help: None,
        }
    }

    pub fn with_help(mut self, help: impl Into<String>) -> SceneError {
        self.help = Some(help.into());
        self
    }

    /// The error as one located line, `FILE:LINE: `key`: message` (the form of
    /// `LoadedScene::warnings`), for an error that loading can step over.
    pub fn one_line(&self) -> String {
        let line = self.location.as_ref().map(|l| l.line);
        located_line(&self.file, line, &self.key, &self.message)
    }
}

/// `FILE:LINE: `key`: message` on one line, control characters escaped.
pub fn located_line(file: &Path, line: Option<usize>, key: &str, message: &str) -> String {
    let mut out = file.display().to_string();
    if let Some(line) = line {
        out.push_str(&format!(":{line}"));
    }
    out.push_str(": ");
    if !key.is_empty() {
        out.push_str(&format!("`{key}`: "));
    }
    out.push_str(message);
    escape_str(&out, false).into_owned()
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let safe = |t: &str| escape_str(t, true).into_owned();
        write!(f, "{}", safe(&self.file.display().to_string()))?;
        if let Some(loc) = &self.location {
            write!(f, ":{}:{}", loc.line, loc.column)?;
        }
        f.write_str(": ")?;
        if !self.key.is_empty() {
            write!(f, "`{}`: ", safe(&self.key))?;
        }
        f.write_str(&safe(&self.message))?;
        if let Some(loc) = &self.location {
            let gutter = loc.line.to_string().len();
            // Tabs before the caret stay tabs, so it lines up under the text.
            let pad: String = loc
                .source_line
                .chars()
                .chain(std::iter::repeat(' '))
                .take(loc.caret)
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .collect();
            write!(
                f,
                "\n{:gutter$} |\n{} | {}\n{:gutter$} | {pad}{}",
                "",
                loc.line,
                loc.source_line,
                "",
                "^".repeat(loc.width)
            )?;
        }
        if let Some(help) = &self.help {
            write!(f, "\n  = help: {}", safe(help))?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

/// Levenshtein distance (for "did you mean" suggestions).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate nearest to `word`, if it is close enough to be a plausible misspelling.
pub fn nearest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 3).max(1) + usize::from(c.len() > 6))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_to_line_and_column() {
        let text = "a = 1\n  radius = -2\n";
        let start = text.find("-2").unwrap();
        let loc = Location::from_span(text, start..start + 2);
        assert_eq!((loc.line, loc.column, loc.width), (2, 12, 2));
        assert_eq!(loc.source_line, "  radius = -2");
    }

    #[test]
    fn spans_inside_multibyte_characters_do_not_panic() {
        let text = "a = \"é\"\n";
        let loc = Location::from_span(text, 6..7);
        assert_eq!((loc.line, loc.column), (1, 6));
        let loc = Location::from_span("\u{fffd}\u{fffd}", 1..2);
        assert_eq!((loc.line, loc.column), (1, 1));
    }

    #[test]
    fn binary_lines_are_quoted_with_escapes() {
        // A NUL, an escape sequence and two bytes that are not UTF-8 before the offending word.
        let text: &[u8] = b"v 0 0 0\nv \x00\x1b[2J\xff\xfe x\n";
        let at = text.len() - 2;
        let loc = Location::from_bytes(text, at..at + 1);
        assert_eq!(loc.source_line, "v \\x00\\x1b[2J\\xff\\xfe x");
        assert_eq!((loc.line, loc.column, loc.caret, loc.width), (2, 11, 22, 1));
        let e = SceneError::new(Path::new("b.obj"), Some(loc), "v", "bad \u{1b}[31m");
        let shown = e.to_string();
        assert!(
            !shown.bytes().any(|b| b < 0x20 && b != b'\n'),
            "no control byte reaches the terminal: {shown:?}"
        );
        assert!(shown.contains("bad \\x1b[31m"), "{shown}");
        let caret_line = shown.lines().nth(3).unwrap();
        assert_eq!(caret_line.find('^'), Some(4 + 22), "{shown}");
    }

    #[test]
    fn suggestions() {
        assert_eq!(
            nearest("raduis", &["center", "radius", "material"]),
            Some("radius")
        );
        assert_eq!(
            nearest("shinyness", &["shininess", "specular"]),
            Some("shininess")
        );
        assert_eq!(nearest("zzz", &["center", "radius"]), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }

    #[test]
    fn display_points_at_the_text() {
        let text = "[[object]]\nradius = -2\n";
        let s = text.find("-2").unwrap();
        let e = SceneError::new(
            Path::new("s.toml"),
            Some(Location::from_span(text, s..s + 2)),
            "object[0].radius",
            "must be > 0",
        );
        let shown = e.to_string();
        assert!(
            shown.starts_with("s.toml:2:10: `object[0].radius`: must be > 0"),
            "{shown}"
        );
        assert!(
            shown.contains("2 | radius = -2") && shown.contains("^^"),
            "{shown}"
        );
    }
}
