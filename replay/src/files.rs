//! Writing the result files the study and the bag replay both produce, each error naming the
//! file ([`ReplayError::Output`]): a table as Parquet and CSV ([`write_table`], through
//! `ctr_tables::Table`), a `summary.json` of per-controller entries and a `meta` entry
//! ([`write_summary_json`]), and plain text ([`write_text`]).

use std::collections::BTreeMap;
use std::path::Path;

use ctr_tables::Table;
use serde::Serialize;

use crate::error::{ReplayError, Result};

/// An [`ReplayError::Output`] naming `path`.
pub(crate) fn output_error(path: &Path, reason: impl std::fmt::Display) -> ReplayError {
    ReplayError::Output {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Writes `table` as `<dir>/<stem>.parquet` and `<dir>/<stem>.csv`.
///
/// # Errors
///
/// [`ReplayError::Output`] naming the file that could not be written.
pub fn write_table(dir: &Path, stem: &str, table: &Table) -> Result<()> {
    table.write(dir, stem)?;
    Ok(())
}

/// Writes a text file.
///
/// # Errors
///
/// [`ReplayError::Output`] naming the file.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| output_error(path, e))
}

/// Writes one pretty-printed JSON object: each key of `entries` maps to the serde form of its
/// value, and `"meta"` to `meta`; non-finite numbers are written as `null`. The study's and
/// the bag replay's `summary.json` both have this form.
///
/// # Errors
///
/// [`ReplayError::Output`] naming the file.
pub fn write_summary_json<T: Serialize>(
    path: &Path,
    entries: &BTreeMap<String, T>,
    meta: &serde_json::Value,
) -> Result<()> {
    let mut object = serde_json::Map::new();
    for (key, entry) in entries {
        let value = serde_json::to_value(entry).map_err(|e| output_error(path, e))?;
        object.insert(key.clone(), value);
    }
    object.insert("meta".to_owned(), meta.clone());
    let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(object))
        .map_err(|e| output_error(path, e))?;
    text.push('\n');
    write_text(path, &text)
}
