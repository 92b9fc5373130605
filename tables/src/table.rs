//! A small column table ([`Table`]) written three ways from the same columns: Parquet and CSV
//! (through polars) and a Markdown table (for `summary.md`, `report.md` and `index.html`).
//! Missing numbers are nulls in Parquet, empty in CSV and `–` in Markdown.

use std::path::{Path, PathBuf};

use polars::prelude::{Column, CsvWriter, DataFrame, ParquetWriter, SerWriter};

/// A table file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct TableError {
    /// The file.
    pub path: PathBuf,
    /// Why (the file system's or polars' message).
    pub reason: String,
}

/// One column's values.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Text.
    Str(Vec<String>),
    /// Numbers; `None` is missing.
    F64(Vec<Option<f64>>),
    /// Counts.
    U64(Vec<u64>),
    /// Indices and small counts (32 bits in Parquet).
    U32(Vec<u32>),
    /// Flags.
    Bool(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Self::Str(v) => v.len(),
            Self::F64(v) => v.len(),
            Self::U64(v) => v.len(),
            Self::U32(v) => v.len(),
            Self::Bool(v) => v.len(),
        }
    }
}

/// Named columns of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    columns: Vec<(String, Values)>,
    /// Decimals shown in Markdown per float column (default 2).
    decimals: Vec<(String, usize)>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a text column.
    #[must_use]
    pub fn str(mut self, name: &str, values: impl IntoIterator<Item = String>) -> Self {
        self.columns
            .push((name.into(), Values::Str(values.into_iter().collect())));
        self
    }

    /// Adds a number column (non-finite values become missing).
    #[must_use]
    pub fn f64(self, name: &str, values: impl IntoIterator<Item = Option<f64>>) -> Self {
        self.f64_exact(
            name,
            values.into_iter().map(|x| x.filter(|x| x.is_finite())),
        )
    }

    /// Adds a number column shown with `decimals` decimals in Markdown.
    #[must_use]
    pub fn f64_with(
        self,
        name: &str,
        decimals: usize,
        values: impl IntoIterator<Item = Option<f64>>,
    ) -> Self {
        let mut t = self.f64(name, values);
        t.decimals.push((name.into(), decimals));
        t
    }

    /// Adds a number column as given: a non-finite value stays as it is (NaN in Parquet and
    /// CSV) and only `None` is missing.
    #[must_use]
    pub fn f64_exact(mut self, name: &str, values: impl IntoIterator<Item = Option<f64>>) -> Self {
        self.columns
            .push((name.into(), Values::F64(values.into_iter().collect())));
        self
    }

    /// Adds an index column (32 bits).
    #[must_use]
    pub fn u32(mut self, name: &str, values: impl IntoIterator<Item = u32>) -> Self {
        self.columns
            .push((name.into(), Values::U32(values.into_iter().collect())));
        self
    }

    /// Adds a count column.
    #[must_use]
    pub fn u64(mut self, name: &str, values: impl IntoIterator<Item = u64>) -> Self {
        self.columns
            .push((name.into(), Values::U64(values.into_iter().collect())));
        self
    }

    /// Adds a flag column.
    #[must_use]
    pub fn bool(mut self, name: &str, values: impl IntoIterator<Item = bool>) -> Self {
        self.columns
            .push((name.into(), Values::Bool(values.into_iter().collect())));
        self
    }

    /// Rows (that of the first column; 0 without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, v)| v.len())
    }

    /// The column names.
    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// The cell at `row` of column `name` as Markdown shows it.
    pub fn cell(&self, name: &str, row: usize) -> Option<String> {
        let (n, v) = self.columns.iter().find(|(n, _)| n == name)?;
        let decimals = self
            .decimals
            .iter()
            .find(|(d, _)| d == n)
            .map_or(2, |(_, d)| *d);
        Some(match v {
            Values::Str(v) => v.get(row)?.clone(),
            Values::F64(v) => match v.get(row)? {
                Some(x) => format!("{x:.decimals$}"),
                None => "–".into(),
            },
            Values::U64(v) => v.get(row)?.to_string(),
            Values::U32(v) => v.get(row)?.to_string(),
            Values::Bool(v) => if *v.get(row)? { "yes" } else { "no" }.into(),
        })
    }

    fn frame(&self) -> polars::prelude::PolarsResult<DataFrame> {
        let height = self.rows();
        let columns: Vec<Column> = self
            .columns
            .iter()
            .map(|(name, v)| match v {
                Values::Str(v) => Column::new(name.as_str().into(), v),
                Values::F64(v) => Column::new(name.as_str().into(), v),
                Values::U64(v) => Column::new(name.as_str().into(), v),
                Values::U32(v) => Column::new(name.as_str().into(), v),
                Values::Bool(v) => Column::new(name.as_str().into(), v),
            })
            .collect();
        DataFrame::new(height, columns)
    }

    /// Writes `<dir>/<stem>.parquet` and `<dir>/<stem>.csv`; returns the paths.
    ///
    /// # Errors
    ///
    /// [`TableError`] naming the file that could not be written.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, TableError> {
        let parquet = dir.join(format!("{stem}.parquet"));
        let csv = dir.join(format!("{stem}.csv"));
        let out = |path: &Path, e: &dyn std::fmt::Display| TableError {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        let mut df = self.frame().map_err(|e| out(&parquet, &e))?;
        let file = std::fs::File::create(&parquet).map_err(|e| out(&parquet, &e))?;
        ParquetWriter::new(file)
            .finish(&mut df)
            .map_err(|e| out(&parquet, &e))?;
        let file = std::fs::File::create(&csv).map_err(|e| out(&csv, &e))?;
        CsvWriter::new(file)
            .include_header(true)
            .finish(&mut df)
            .map_err(|e| out(&csv, &e))?;
        Ok(vec![parquet, csv])
    }

    /// The table in Markdown (a header row, the alignment row, one row per row).
    pub fn markdown(&self) -> String {
        let names = self.names();
        let mut s = format!("| {} |\n|", names.join(" | "));
        for (_, v) in &self.columns {
            s.push_str(match v {
                Values::Str(_) | Values::Bool(_) => "---|",
                Values::F64(_) | Values::U64(_) | Values::U32(_) => "---:|",
            });
        }
        s.push('\n');
        for row in 0..self.rows() {
            let cells: Vec<String> = names
                .iter()
                .map(|n| self.cell(n, row).unwrap_or_default().replace('|', "\\|"))
                .collect();
            s.push_str(&format!("| {} |\n", cells.join(" | ")));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        Table::new()
            .str("target", ["t1".to_owned(), "t2".to_owned()])
            .f64("e_px", [Some(1.234), None])
            .f64_with("pct", 1, [Some(44.25), Some(f64::NAN)])
            .u64("frames", [3, 4])
            .bool("chosen", [true, false])
    }

    #[test]
    fn markdown_shows_missing_values_as_dashes() {
        let md = sample().markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "| target | e_px | pct | frames | chosen |");
        assert_eq!(lines[1], "|---|---:|---:|---:|---|");
        assert_eq!(lines[2], "| t1 | 1.23 | 44.2 | 3 | yes |");
        assert_eq!(lines[3], "| t2 | – | – | 4 | no |");
    }

    #[test]
    fn csv_and_parquet_are_written_with_nulls() {
        let dir = tempfile::tempdir().unwrap();
        let files = sample().write(dir.path(), "t").unwrap();
        assert_eq!(files.len(), 2);
        let csv = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "target,e_px,pct,frames,chosen");
        assert_eq!(lines[2], "t2,,,4,false");
        let pq = std::fs::read(dir.path().join("t.parquet")).unwrap();
        assert_eq!(&pq[..4], b"PAR1");
    }

    #[test]
    fn an_unwritable_directory_names_the_file() {
        let err = sample()
            .write(Path::new("/nonexistent/dir"), "t")
            .unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent/dir/t.parquet"),
            "{err}"
        );
    }
}
