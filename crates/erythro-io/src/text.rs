//! Shared helpers for text formats: round-trip number formatting and a line tokenizer.

use crate::IoError;
use std::path::Path;

/// A float in Rust's shortest round-trip form, in exponent notation (`3.27e-6`), so the
/// value reads back bit-exactly and stays short for micrometre-scale coordinates.
pub(crate) fn float(x: f64) -> String {
    format!("{x:e}")
}

/// Decodes a text file as UTF-8, naming the first bad line.
pub(crate) fn utf8<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a str, IoError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        IoError::Parse {
            path: path.to_owned(),
            line,
            message: "the file is not valid UTF-8 text".into(),
        }
    })
}

/// Parses a number token, naming the file, line and token when it is not one.
pub(crate) fn number<T: std::str::FromStr>(
    path: &Path,
    line: usize,
    token: &str,
    what: &str,
) -> Result<T, IoError> {
    token.parse().map_err(|_| IoError::Parse {
        path: path.to_owned(),
        line,
        message: format!("expected {what}, found {token:?}"),
    })
}

/// A parse error at `line`.
pub(crate) fn error(path: &Path, line: usize, message: impl Into<String>) -> IoError {
    IoError::Parse {
        path: path.to_owned(),
        line,
        message: message.into(),
    }
}
