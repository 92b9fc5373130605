//! Reading joint values from CSV with a header naming the columns `l1..ln,a1..an` (mm, rad),
//! in any order. Rows are parsed one at a time so a bad row is reported and the rest go on.

use std::io::BufRead;

use crate::error::{ReplayError, Result};

/// One data row: its 1-based row number (header excluded), line number, and values or error.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRow {
    /// 1-based data row number (the header is not a row).
    pub row: usize,
    /// 1-based line number in the input.
    pub line: usize,
    /// `q = [l_1..l_n, a_1..a_n]`, or why the row could not be parsed.
    pub q: std::result::Result<Vec<f64>, String>,
}

/// A reader of joint CSV rows for an `n`-tube robot.
pub struct JointCsv<R> {
    lines: std::io::Lines<R>,
    source_name: String,
    /// For each column of the file, its index in q.
    columns: Vec<usize>,
    line: usize,
    row: usize,
}

/// The expected column names for `n` tubes: `l1..ln, a1..an`.
pub fn column_names(n: usize) -> Vec<String> {
    (1..=n)
        .map(|i| format!("l{i}"))
        .chain((1..=n).map(|i| format!("a{i}")))
        .collect()
}

impl<R: BufRead> JointCsv<R> {
    /// Read the header; it must name each of `l1..ln, a1..an` exactly once.
    pub fn new(reader: R, source_name: &str, n: usize) -> Result<Self> {
        let mut lines = reader.lines();
        let expected = column_names(n);
        let bad = |line: usize, reason: String| ReplayError::BadCsv {
            source_name: source_name.to_owned(),
            line,
            reason,
        };
        let mut line = 0;
        let header = loop {
            line += 1;
            match lines.next() {
                None => {
                    return Err(bad(
                        line,
                        format!("no header: expected `{}`", expected.join(",")),
                    ));
                }
                Some(Err(source)) => {
                    return Err(ReplayError::Io {
                        what: format!("reading {source_name}"),
                        source,
                    });
                }
                Some(Ok(text)) if is_blank_or_comment(&text) => continue,
                Some(Ok(text)) => break text,
            }
        };
        let mut columns = Vec::new();
        for name in header.split(',').map(|c| c.trim().trim_matches('"')) {
            let Some(k) = expected.iter().position(|e| e == name) else {
                return Err(bad(
                    line,
                    format!("unknown column `{name}`: expected `{}`", expected.join(",")),
                ));
            };
            if columns.contains(&k) {
                return Err(bad(line, format!("column `{name}` appears twice")));
            }
            columns.push(k);
        }
        if columns.len() != expected.len() {
            let missing: Vec<&str> = (0..expected.len())
                .filter(|k| !columns.contains(k))
                .map(|k| expected[k].as_str())
                .collect();
            return Err(bad(
                line,
                format!("missing column(s) {}", missing.join(", ")),
            ));
        }
        Ok(Self {
            lines,
            source_name: source_name.to_owned(),
            columns,
            line,
            row: 0,
        })
    }
}

fn is_blank_or_comment(line: &str) -> bool {
    let t = line.trim();
    t.is_empty() || t.starts_with('#')
}

impl<R: BufRead> Iterator for JointCsv<R> {
    type Item = Result<JointRow>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            self.line += 1;
            let text = match self.lines.next()? {
                Ok(t) => t,
                Err(source) => {
                    return Some(Err(ReplayError::Io {
                        what: format!("reading {}", self.source_name),
                        source,
                    }));
                }
            };
            if is_blank_or_comment(&text) {
                continue;
            }
            self.row += 1;
            return Some(Ok(JointRow {
                row: self.row,
                line: self.line,
                q: self.parse(&text),
            }));
        }
    }
}

impl<R> JointCsv<R> {
    fn parse(&self, text: &str) -> std::result::Result<Vec<f64>, String> {
        let n2 = self.columns.len();
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != n2 {
            return Err(format!("expected {n2} values, found {}", fields.len()));
        }
        let names = column_names(n2 / 2);
        let mut q = vec![0.0; n2];
        for (field, &k) in fields.iter().zip(&self.columns) {
            q[k] = field
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{} = `{field}` is not a finite number", names[k]))?;
        }
        Ok(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str) -> Vec<JointRow> {
        JointCsv::new(text.as_bytes(), "t.csv", 3)
            .unwrap()
            .map(|r| r.unwrap())
            .collect()
    }

    #[test]
    fn reads_rows_in_any_column_order() {
        let r = rows(
            "# comment\na1,a2,a3,l1,l2,l3\n0.1,0.2,0.3,45,35,25\n\n 1 , 2 , 3 , 50 , 40 , 30 \n",
        );
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].q, Ok(vec![45.0, 35.0, 25.0, 0.1, 0.2, 0.3]));
        assert_eq!((r[1].row, r[1].line), (2, 5));
        assert_eq!(r[1].q, Ok(vec![50.0, 40.0, 30.0, 1.0, 2.0, 3.0]));
    }

    #[test]
    fn bad_rows_are_reported_and_reading_goes_on() {
        let r = rows("l1,l2,l3,a1,a2,a3\n45,35,x,0,0,0\n45,35\n45,35,25,0,0,nan\n45,35,25,0,0,0\n");
        assert!(r[0].q.as_ref().unwrap_err().contains("l3 = `x`"));
        assert!(
            r[1].q
                .as_ref()
                .unwrap_err()
                .contains("expected 6 values, found 2")
        );
        assert!(r[2].q.as_ref().unwrap_err().contains("a3"));
        assert!(r[3].q.is_ok());
    }

    #[test]
    fn bad_headers_are_errors_naming_the_line() {
        let err = |t: &str| {
            JointCsv::new(t.as_bytes(), "t.csv", 3)
                .err()
                .unwrap()
                .to_string()
        };
        assert!(err("").contains("t.csv, line 1: no header"));
        assert!(err("l1,l2,l3,a1,a2,b3\n").contains("unknown column `b3`"));
        assert!(err("\nl1,l2,l3,a1,a2\n").contains("t.csv, line 2: missing column(s) a3"));
        assert!(err("l1,l1,l3,a1,a2,a3\n").contains("appears twice"));
    }
}
