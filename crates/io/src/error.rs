//! Where in an input a parse error happened.

use core::fmt;

/// A place in an input file: line and column (1-based) for text formats, a byte offset for
/// binary ones. `Display` gives `12:5` or `byte 1234`, so that a caller can prefix the path and
/// print `path:12:5: message` (pbrt-v4's `FileLoc`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A place in a text file.
    Text {
        /// 1-based line number.
        line: u32,
        /// 1-based column, counted in bytes.
        col: u32,
    },
    /// A byte offset (0-based) into a binary file.
    Byte(u64),
}

impl Location {
    /// The line and column of byte offset `offset` in `text`: lines are counted by `\n`.
    #[must_use]
    pub fn of_offset(text: &[u8], offset: usize) -> Self {
        let offset = offset.min(text.len());
        let before = &text[..offset];
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        Location::Text {
            line: u32::try_from(line).unwrap_or(u32::MAX),
            col: u32::try_from(offset - line_start + 1).unwrap_or(u32::MAX),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Text { line, col } => write!(f, "{line}:{col}"),
            Location::Byte(b) => write!(f, "byte {b}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_map_to_lines_and_columns() {
        let t = b"ab\ncde\n\nf";
        assert_eq!(
            Location::of_offset(t, 0),
            Location::Text { line: 1, col: 1 }
        );
        assert_eq!(
            Location::of_offset(t, 4),
            Location::Text { line: 2, col: 2 }
        );
        assert_eq!(
            Location::of_offset(t, 8),
            Location::Text { line: 4, col: 1 }
        );
        assert_eq!(
            Location::of_offset(t, 99),
            Location::Text { line: 4, col: 2 }
        );
        assert_eq!(Location::Byte(7).to_string(), "byte 7");
        assert_eq!(Location::Text { line: 3, col: 9 }.to_string(), "3:9");
    }
}
