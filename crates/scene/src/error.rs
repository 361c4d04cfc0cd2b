//! Scene errors that point at a place: file, line, column and key, with the offending text
//! quoted under the line (the way rustc and pbrt-v4's `FileLoc` do).

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A location in a text file, 1-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    pub column: usize,
    /// The whole source line.
    pub source_line: String,
    /// Width of the offending text on that line, in characters (at least 1).
    pub width: usize,
}

impl Location {
    /// Maps a byte span of `text` to a location.
    pub fn from_span(text: &str, span: Range<usize>) -> Location {
        let mut start = span.start.min(text.len());
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
        let line = text[..start].matches('\n').count() + 1;
        let column = text[line_start..start].chars().count() + 1;
        let mut end = span.end.clamp(start, line_end);
        while !text.is_char_boundary(end) {
            end += 1;
        }
        let width = text[start..end].chars().count().max(1);
        Location {
            line,
            column,
            source_line: text[line_start..line_end]
                .trim_end_matches('\r')
                .to_string(),
            width,
        }
    }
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
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(loc) = &self.location {
            write!(f, ":{}:{}", loc.line, loc.column)?;
        }
        f.write_str(": ")?;
        if !self.key.is_empty() {
            write!(f, "`{}`: ", self.key)?;
        }
        f.write_str(&self.message)?;
        if let Some(loc) = &self.location {
            let gutter = loc.line.to_string().len();
            write!(
                f,
                "\n{:gutter$} |\n{} | {}\n{:gutter$} | {}{}",
                "",
                loc.line,
                loc.source_line,
                "",
                " ".repeat(loc.column - 1),
                "^".repeat(loc.width)
            )?;
        }
        if let Some(help) = &self.help {
            write!(f, "\n  = help: {help}")?;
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
