//! `ctr-replay fk`: forward kinematics, tip Jacobian and torsion of joint values read as CSV,
//! one JSON object per row. A row that fails to parse, is outside the joint limits, or whose
//! shooting does not converge is reported on its own line; the other rows go on.

use std::io::{BufRead, Write};

use ctr_robot::{JointLimits, KinematicsSettings, Model, SolveStatus, TubeSet};
use serde::Serialize;

use crate::error::{ReplayError, Result};
use crate::joints_csv::JointCsv;

/// A checked configuration for [`run_fk`].
#[derive(Clone, Debug)]
pub struct FkConfig {
    /// The tube set.
    pub tube_set: TubeSet,
    /// Backbone points per row, equally spaced on `[0, l1]` (at least 2).
    pub samples: usize,
    /// Least distance between consecutive deployed tube ends (mm) for the limit check.
    pub min_gap_mm: f64,
}

/// How many rows succeeded and failed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FkSummary {
    /// Rows evaluated with a converged solution.
    pub succeeded: usize,
    /// Rows that failed to parse, were out of limits, or did not converge.
    pub failed: usize,
}

#[derive(Serialize)]
struct FkRecord<'a> {
    q: &'a [f64],
    tip: [f64; 3],
    tube_ends: Vec<[f64; 3]>,
    backbone: Vec<[f64; 4]>,
    jacobian: Vec<Vec<f64>>,
    torsion_base: &'a [f64],
    converged: bool,
    status: SolveStatus,
    iterations: u32,
    residual_rad_per_mm: f64,
}

#[derive(Serialize)]
struct FkRowError<'a> {
    row: usize,
    line: usize,
    error: &'a str,
}

/// Evaluate every row of `input` (CSV, header `l1..ln,a1..an`) and write one JSON line per row
/// to `out`. Errors are for the input as a whole (bad header, I/O); row failures are counted.
pub fn run_fk(
    config: &FkConfig,
    input: impl BufRead,
    source_name: &str,
    mut out: impl Write,
) -> Result<FkSummary> {
    if config.samples < 2 {
        return Err(ReplayError::bad_setting(
            "samples",
            format!(
                "{} must be at least 2 (the base and the tip)",
                config.samples
            ),
        ));
    }
    let n = config.tube_set.len();
    let limits = JointLimits::with_gap(&config.tube_set, config.min_gap_mm);
    let model = Model::new(config.tube_set.clone(), KinematicsSettings::default())?;
    let mut summary = FkSummary::default();
    let write_err = |source| ReplayError::Io {
        what: "writing the output".into(),
        source,
    };
    for row in JointCsv::new(input, source_name, n)? {
        let row = row?;
        let result = row.q.clone().and_then(|q| {
            limits.check(&q).map_err(|e| e.to_string())?;
            let s: Vec<f64> = (0..config.samples)
                .map(|k| q[0] * k as f64 / (config.samples - 1) as f64)
                .collect();
            let (shape, jac) = model
                .shape_with_jacobians(&q, None, &s)
                .map_err(|e| e.to_string())?;
            let v3 = |p: &nalgebra::Vector3<f64>| [p.x, p.y, p.z];
            let record = FkRecord {
                q: &q,
                tip: v3(&shape.tip_mm),
                tube_ends: shape.tube_ends_mm.iter().map(v3).collect(),
                backbone: shape
                    .samples
                    .iter()
                    .map(|b| [b.s_mm, b.position_mm.x, b.position_mm.y, b.position_mm.z])
                    .collect(),
                jacobian: (0..3)
                    .map(|r| jac.tip.row(r).iter().copied().collect())
                    .collect(),
                torsion_base: &shape.torsion.torsion_base_rad_per_mm,
                converged: shape.converged(),
                status: shape.torsion.status,
                iterations: shape.torsion.iterations,
                residual_rad_per_mm: shape.torsion.residual_rad_per_mm,
            };
            serde_json::to_string(&record)
                .map(|j| (j, record.converged))
                .map_err(|e| e.to_string())
        });
        match result {
            Ok((json, converged)) => {
                writeln!(out, "{json}").map_err(write_err)?;
                if converged {
                    summary.succeeded += 1;
                } else {
                    summary.failed += 1;
                }
            }
            Err(error) => {
                let e = FkRowError {
                    row: row.row,
                    line: row.line,
                    error: &error,
                };
                let json = serde_json::to_string(&e)
                    .unwrap_or_else(|_| format!("{{\"row\":{}}}", row.row));
                writeln!(out, "{json}").map_err(write_err)?;
                summary.failed += 1;
            }
        }
    }
    out.flush().map_err(write_err)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(csv: &str) -> (FkSummary, Vec<serde_json::Value>) {
        let config = FkConfig {
            tube_set: TubeSet::load("1").unwrap(),
            samples: 5,
            min_gap_mm: 1.0,
        };
        let mut out = Vec::new();
        let s = run_fk(&config, csv.as_bytes(), "t.csv", &mut out).unwrap();
        let lines = String::from_utf8(out).unwrap();
        (
            s,
            lines
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect(),
        )
    }

    #[test]
    fn planar_row_and_error_rows() {
        let (s, v) = run("l1,l2,l3,a1,a2,a3\n45,35,25,0,0,0\n45,44.5,25,0,0,0\n1,2,x,0,0,0\n");
        assert_eq!(
            s,
            FkSummary {
                succeeded: 1,
                failed: 2
            }
        );
        let tip = v[0]["tip"].as_array().unwrap();
        assert!((tip[1].as_f64().unwrap() + 4.23679).abs() < 1e-5);
        assert!((tip[2].as_f64().unwrap() - 44.67235).abs() < 1e-5);
        assert_eq!(v[0]["backbone"].as_array().unwrap().len(), 5);
        assert_eq!(v[0]["backbone"][4][0].as_f64(), Some(45.0));
        assert_eq!(v[0]["jacobian"].as_array().unwrap().len(), 3);
        assert_eq!(v[0]["jacobian"][0].as_array().unwrap().len(), 6);
        assert_eq!(v[0]["tube_ends"].as_array().unwrap().len(), 3);
        assert_eq!(v[1]["row"], 2);
        assert!(v[1]["error"].as_str().unwrap().contains("at least 1 mm"));
        assert_eq!(v[2]["row"], 3);
        assert!(v[2]["error"].as_str().unwrap().contains("l3 = `x`"));
    }
}
