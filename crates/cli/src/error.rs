//! Errors of the command line that point into a user's file: which file, which line and
//! column, which key or variable, and what was expected.

use std::path::PathBuf;

/// An error in a file the user handed to `crankcheck` (a log, `vehicle.toml`, a table).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}:{line}:{column}: `{key}`: {message}")]
    Value {
        path: PathBuf,
        line: usize,
        column: usize,
        key: String,
        message: String,
    },
    #[error("{path}: no column `{column}` (nominated as {nominated_as}){hint}")]
    MissingColumn {
        path: PathBuf,
        column: String,
        nominated_as: String,
        /// Either empty or "; close matches: …" / "; columns: …".
        hint: String,
    },
    #[error("{path}:{line}: column {column_index} `{column}`: {message}")]
    Cell {
        path: PathBuf,
        line: u64,
        column_index: usize,
        column: String,
        message: String,
    },
    #[error("{path}:{line}: {message}")]
    Line {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    /// An MDF log the reader refused (its message names the file and the block or channel).
    #[error(transparent)]
    Mdf(#[from] crankcheck_mdf4::MdfError),
    /// A table file the library's parser refused (its message names file, line and column).
    #[error(transparent)]
    Table(#[from] crankcheck::table::csv::CsvError),
}

/// Line and column (both 1-based) of a byte offset in a text.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        let text = "ab\ncde\nf";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 1), (1, 2));
        assert_eq!(line_column(text, 3), (2, 1));
        assert_eq!(line_column(text, 5), (2, 3));
        assert_eq!(line_column(text, 7), (3, 1));
    }
}
