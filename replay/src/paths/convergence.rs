//! How the workspace estimate settles as its sample count grows (`ctr-replay workspace`):
//! workspaces of increasing sample counts with one seed, whose samples are therefore nested
//! (each count's random streams are the previous count's, longer), compared bin by bin on the
//! z grid they share ([`Workspace::bin_mm`] bins anchored at `z = 0`). The per-bin table
//! ([`convergence_table`]), the shift of the outer and inner bounds between successive counts
//! ([`shifts`]), their Markdown summary ([`convergence_markdown`]), and all of it written into
//! one folder ([`write_convergence`]).

use std::fmt::Write as _;
use std::path::Path;

use ctr_tables::Table;
use serde::Serialize;

use super::workspace::{SPARSE_BIN_TIPS, Workspace};
use crate::error::{ReplayError, Result};
use crate::files::{output_error, write_table, write_text};

/// One bin of one workspace: `(tips, inner, outer)`; `None` where it has no tips.
pub type BinBounds = Option<(u32, f64, f64)>;

/// One bin of the shared grid: its lower edge (mm) and its bounds in every workspace.
pub type GridRow = (f64, Vec<BinBounds>);

/// The workspaces of one comparison, in increasing sample count, on one grid.
#[derive(Debug)]
pub struct Convergence<'a> {
    /// The workspaces, fewest samples first.
    pub workspaces: &'a [Workspace],
    /// Per bin of the shared grid, from the lowest bin of any of them to the highest.
    rows: Vec<GridRow>,
}

/// How much the bounds moved from one sample count to the next.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Shift {
    /// The smaller sample count (joint samples drawn).
    pub from_samples: usize,
    /// The larger sample count.
    pub to_samples: usize,
    /// Bins compared: those with at least [`SPARSE_BIN_TIPS`] tips at both counts.
    pub bins_compared: usize,
    /// The largest `|Δ outer|` over the compared bins (mm).
    pub max_outer_shift_mm: f64,
    /// The lower edge of the bin where it is (mm).
    pub max_outer_shift_z_mm: f64,
    /// The largest `|Δ inner|` over the compared bins (mm).
    pub max_inner_shift_mm: f64,
    /// The lower edge of the bin where it is (mm).
    pub max_inner_shift_z_mm: f64,
    /// Compared bins where the outer bound moved by more than the tolerance.
    pub outer_bins_over_tolerance: usize,
    /// Compared bins where the inner bound moved by more than the tolerance.
    pub inner_bins_over_tolerance: usize,
    /// The tolerance (mm).
    pub tolerance_mm: f64,
}

impl<'a> Convergence<'a> {
    /// Line up `workspaces` (at least one, fewest samples first, one bin height) on one grid.
    ///
    /// # Errors
    ///
    /// [`ReplayError::Paths`] if there are none, their bin heights differ, or a `z0` is not
    /// on the grid.
    pub fn new(workspaces: &'a [Workspace]) -> Result<Self> {
        let Some(first) = workspaces.first() else {
            return Err(ReplayError::Paths("no workspaces to compare".into()));
        };
        let h = first.bin_mm;
        if let Some(ws) = workspaces.iter().find(|ws| ws.bin_mm != h) {
            return Err(ReplayError::Paths(format!(
                "workspaces with bins of {h} and {} mm cannot be compared",
                ws.bin_mm
            )));
        }
        // Bin `g` of the shared grid is bin `g - start` of a workspace starting at `start`.
        let starts: Vec<i64> = workspaces
            .iter()
            .map(|ws| grid_index(ws.z0_mm, h))
            .collect::<Result<_>>()?;
        let lo = starts.iter().copied().min().unwrap_or(0);
        let hi = workspaces
            .iter()
            .zip(&starts)
            .map(|(ws, start)| start + ws.bins() as i64 - 1)
            .max()
            .unwrap_or(lo);
        let rows = (lo..=hi)
            .map(|g| {
                let per = workspaces
                    .iter()
                    .zip(&starts)
                    .map(|(ws, start)| {
                        let k = usize::try_from(g - start).ok()?;
                        let tips = *ws.tips.get(k)?;
                        (tips > 0).then(|| (tips, ws.inner_mm[k], ws.outer_mm[k]))
                    })
                    .collect();
                (g as f64 * h, per)
            })
            .collect();
        Ok(Self { workspaces, rows })
    }

    fn bin_mm(&self) -> f64 {
        self.workspaces[0].bin_mm
    }

    /// Per bin of the shared grid, `(z_lo, [(tips, inner, outer) per workspace])`; a bound is
    /// `None` where that workspace has no tips in the bin or does not reach it.
    pub fn rows(&self) -> &[GridRow] {
        &self.rows
    }

    /// Per bin, `(z_lo, (|Δ inner|, |Δ outer|))` from workspace `i - 1` to workspace `i`, where
    /// both hold at least [`SPARSE_BIN_TIPS`] tips in the bin (`None` elsewhere: a sparse bin's
    /// bounds rest on a handful of tips and jump as the first tips at a new height arrive).
    pub fn compared(&self, i: usize) -> impl Iterator<Item = (f64, Option<(f64, f64)>)> + '_ {
        self.rows.iter().map(move |(z, per)| {
            let d = match (per[i - 1], per[i]) {
                (Some(a), Some(b)) if a.0 >= SPARSE_BIN_TIPS && b.0 >= SPARSE_BIN_TIPS => {
                    Some(((b.1 - a.1).abs(), (b.2 - a.2).abs()))
                }
                _ => None,
            };
            (*z, d)
        })
    }
}

/// The shared grid index of a bin edge `z0` (mm), which must be a multiple of `bin_mm`.
fn grid_index(z0_mm: f64, bin_mm: f64) -> Result<i64> {
    let g = (z0_mm / bin_mm).round();
    if !(g.is_finite() && (g * bin_mm - z0_mm).abs() <= 1e-9 * bin_mm.max(1.0)) {
        return Err(ReplayError::Paths(format!(
            "workspace bins from {z0_mm} mm are not on the grid of {bin_mm} mm"
        )));
    }
    Ok(g as i64)
}

/// The per-bin table: `z_lo_mm`, `z_hi_mm`, then for each workspace `tips_<N>`,
/// `inner_<N>_mm`, `outer_<N>_mm` (`N` its sample count; bounds empty where it has no tips).
pub fn convergence_table(c: &Convergence<'_>) -> Table {
    let rows = c.rows();
    let h = c.bin_mm();
    let mut table = Table::new()
        .f64_with("z_lo_mm", 1, rows.iter().map(|r| Some(r.0)))
        .f64_with("z_hi_mm", 1, rows.iter().map(|r| Some(r.0 + h)));
    for (i, ws) in c.workspaces.iter().enumerate() {
        let n = ws.settings.samples;
        let cell = |r: &GridRow| r.1[i];
        table = table
            .u32(
                &format!("tips_{n}"),
                rows.iter().map(|r| cell(r).map_or(0, |b| b.0)),
            )
            .f64_with(
                &format!("inner_{n}_mm"),
                2,
                rows.iter().map(|r| cell(r).map(|b| b.1)),
            )
            .f64_with(
                &format!("outer_{n}_mm"),
                2,
                rows.iter().map(|r| cell(r).map(|b| b.2)),
            );
    }
    table
}

/// The shift of the bounds between each pair of successive workspaces, over the bins
/// [`Convergence::compared`] compares, bins over `tolerance_mm` counted.
pub fn shifts(c: &Convergence<'_>, tolerance_mm: f64) -> Vec<Shift> {
    (1..c.workspaces.len())
        .map(|i| {
            let mut s = Shift {
                from_samples: c.workspaces[i - 1].settings.samples,
                to_samples: c.workspaces[i].settings.samples,
                bins_compared: 0,
                max_outer_shift_mm: 0.0,
                max_outer_shift_z_mm: f64::NAN,
                max_inner_shift_mm: 0.0,
                max_inner_shift_z_mm: f64::NAN,
                outer_bins_over_tolerance: 0,
                inner_bins_over_tolerance: 0,
                tolerance_mm,
            };
            for (z, d) in c.compared(i) {
                let Some((d_inner, d_outer)) = d else {
                    continue;
                };
                s.bins_compared += 1;
                if d_outer > s.max_outer_shift_mm || s.max_outer_shift_z_mm.is_nan() {
                    s.max_outer_shift_mm = d_outer;
                    s.max_outer_shift_z_mm = z;
                }
                if d_inner > s.max_inner_shift_mm || s.max_inner_shift_z_mm.is_nan() {
                    s.max_inner_shift_mm = d_inner;
                    s.max_inner_shift_z_mm = z;
                }
                s.outer_bins_over_tolerance += usize::from(d_outer > tolerance_mm);
                s.inner_bins_over_tolerance += usize::from(d_inner > tolerance_mm);
            }
            s
        })
        .collect()
}

/// The Markdown summary: the workspaces (samples, z range, sparse and empty bins), the shifts
/// between successive counts, and a few rows of the outer bound along the height.
pub fn convergence_markdown(label: &str, c: &Convergence<'_>, shifts: &[Shift]) -> String {
    let mut md = format!(
        "# Workspace estimate of tube set {label}: convergence with the sample count\n\n\
         Joint samples uniform over the admissible set, tips per {} mm z bin; one seed, so each \
         count's samples contain the previous count's.\n\n\
         | samples | tips | z range [mm] | bins | sparse bins (< {SPARSE_BIN_TIPS} tips) | empty bins | largest outer radius [mm] |\n\
         |---:|---:|---|---:|---:|---:|---:|\n",
        c.bin_mm()
    );
    for ws in c.workspaces {
        let sparse = ws
            .tips
            .iter()
            .filter(|&&t| t > 0 && t < SPARSE_BIN_TIPS)
            .count();
        let empty = ws.tips.iter().filter(|&&t| t == 0).count();
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} – {:.2} | {} | {sparse} | {empty} | {:.2} |",
            ws.settings.samples,
            ws.samples,
            ws.z_min_mm,
            ws.z_max_mm,
            ws.bins(),
            ws.max_outer_mm()
        );
    }
    if !shifts.is_empty() {
        let tol = shifts[0].tolerance_mm;
        let _ = write!(
            md,
            "\nShift of the bounds between successive counts, over the bins with at least \
             {SPARSE_BIN_TIPS} tips at both:\n\n\
             | from → to | bins compared | max Δ outer [mm] (at z) | outer bins > {tol} mm | max Δ inner [mm] (at z) | inner bins > {tol} mm |\n\
             |---|---:|---:|---:|---:|---:|\n"
        );
        for s in shifts {
            let _ = writeln!(
                md,
                "| {} → {} | {} | {:.3} ({:.0}) | {} | {:.3} ({:.0}) | {} |",
                s.from_samples,
                s.to_samples,
                s.bins_compared,
                s.max_outer_shift_mm,
                s.max_outer_shift_z_mm,
                s.outer_bins_over_tolerance,
                s.max_inner_shift_mm,
                s.max_inner_shift_z_mm,
                s.inner_bins_over_tolerance
            );
        }
    }
    let rows = c.rows();
    let step = (rows.len() / 12).max(1);
    let _ = write!(
        md,
        "\nOuter bound [mm] (tips in the bin) every {step} bins:\n\n| z [mm] |"
    );
    for ws in c.workspaces {
        let _ = write!(md, " {} |", ws.settings.samples);
    }
    md.push_str("\n|---:|");
    md.push_str(&"---:|".repeat(c.workspaces.len()));
    md.push('\n');
    for (z, per) in rows.iter().step_by(step) {
        let _ = write!(md, "| {z:.0} |");
        for b in per {
            match b {
                Some((tips, _, outer)) => {
                    let _ = write!(md, " {outer:.2} ({tips}) |");
                }
                None => md.push_str(" – |"),
            }
        }
        md.push('\n');
    }
    md
}

/// Writes the comparison of `workspaces` (fewest samples first) into `dir` (created if
/// missing): `workspace.parquet` and `workspace.csv` ([`convergence_table`]),
/// `convergence.md` ([`convergence_markdown`]), `convergence.json` (the [`Shift`]s, and per
/// workspace its samples, z range, bins and fingerprint) and `workspace.png` / `.svg`
/// ([`super::plot::plot_workspace`]). Returns the shifts.
///
/// # Errors
///
/// Those of [`Convergence::new`]; [`ReplayError::Output`] naming a file that could not be
/// written.
pub fn write_convergence(
    dir: &Path,
    label: &str,
    workspaces: &[Workspace],
    tolerance_mm: f64,
) -> Result<Vec<Shift>> {
    let c = Convergence::new(workspaces)?;
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e))?;
    let shifts = shifts(&c, tolerance_mm);
    write_table(dir, "workspace", &convergence_table(&c))?;
    write_text(
        &dir.join("convergence.md"),
        &convergence_markdown(label, &c, &shifts),
    )?;
    let json_path = dir.join("convergence.json");
    let json = serde_json::json!({
        "tube_set": label,
        "sparse_bin_tips": SPARSE_BIN_TIPS,
        "workspaces": workspaces.iter().map(|w| serde_json::json!({
            "samples": w.settings.samples,
            "tips": w.samples,
            "refine_steps": w.settings.refine_steps,
            "z_min_mm": w.z_min_mm,
            "z_max_mm": w.z_max_mm,
            "bin_mm": w.bin_mm,
            "bins": w.bins(),
            "max_outer_mm": w.max_outer_mm(),
            "fingerprint": format!("{:016x}", w.fingerprint),
        })).collect::<Vec<_>>(),
        "shifts": shifts,
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| output_error(&json_path, e))?;
    write_text(&json_path, &(text + "\n"))?;
    super::plot::plot_workspace(dir, "workspace", label, &c, tolerance_mm)?;
    Ok(shifts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paths::WorkspaceSettings;

    fn ws(z0: f64, tips: Vec<u32>, inner: Vec<f64>, outer: Vec<f64>) -> Workspace {
        let bins = tips.len() as f64;
        let tips_total: usize = tips.iter().map(|&t| t as usize).sum();
        Workspace {
            z_min_mm: z0 + 0.1,
            z_max_mm: z0 + bins - 0.1,
            bin_mm: 1.0,
            z0_mm: z0,
            samples: tips.iter().map(|&t| t as usize).sum(),
            tips,
            inner_mm: inner,
            outer_mm: outer,
            center_xy_mm: [0.0, 0.0],
            settings: WorkspaceSettings {
                samples: tips_total,
                ..WorkspaceSettings::default()
            },
            fingerprint: 0,
        }
    }

    #[test]
    fn workspaces_are_compared_on_their_shared_bins() {
        let a = ws(
            11.0,
            vec![30, 30, 5],
            vec![1.0, 2.0, 3.0],
            vec![10.0, 11.0, 12.0],
        );
        let b = ws(
            10.0,
            vec![4, 60, 60, 25],
            vec![0.5, 0.9, 1.5, 2.0],
            vec![9.0, 10.1, 11.5, 13.0],
        );
        let all = [a, b];
        let c = Convergence::new(&all).unwrap();
        let rows = c.rows();
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[0].0, 10.0);
        assert_eq!(rows[0].1, vec![None, Some((4, 0.5, 9.0))]);
        assert_eq!(
            rows[1].1,
            vec![Some((30, 1.0, 10.0)), Some((60, 0.9, 10.1))]
        );
        let s = shifts(&c, 0.2);
        assert_eq!(s.len(), 1);
        let s = &s[0];
        assert_eq!((s.from_samples, s.to_samples), (65, 149));
        // Bins 11 and 12 are dense in both; bin 13 is sparse in the first.
        assert_eq!(s.bins_compared, 2);
        assert!((s.max_outer_shift_mm - 0.5).abs() < 1e-12);
        assert_eq!(s.max_outer_shift_z_mm, 12.0);
        assert!((s.max_inner_shift_mm - 0.5).abs() < 1e-12);
        assert_eq!(s.outer_bins_over_tolerance, 1);
        assert_eq!(s.inner_bins_over_tolerance, 1);

        let table = convergence_table(&c);
        assert_eq!(
            table.names(),
            [
                "z_lo_mm",
                "z_hi_mm",
                "tips_65",
                "inner_65_mm",
                "outer_65_mm",
                "tips_149",
                "inner_149_mm",
                "outer_149_mm"
            ]
        );
        assert_eq!(table.cell("outer_65_mm", 0).unwrap(), "–");
        assert_eq!(table.cell("tips_65", 0).unwrap(), "0");
        assert_eq!(table.cell("outer_149_mm", 3).unwrap(), "13.00");
        let md = convergence_markdown("1", &c, &shifts(&c, 0.2));
        assert!(md.contains("| 65 → 149 | 2 | 0.500 (12) | 1 |"), "{md}");
        assert!(md.contains("| 10 | – | 9.00 (4) |"), "{md}");
    }

    #[test]
    fn incomparable_workspaces_are_refused() {
        assert!(Convergence::new(&[]).is_err());
        let a = ws(10.0, vec![30], vec![1.0], vec![2.0]);
        let mut b = a.clone();
        b.bin_mm = 0.5;
        assert!(Convergence::new(&[a.clone(), b]).is_err());
        let mut c = a.clone();
        c.z0_mm = 10.3;
        assert!(Convergence::new(&[a, c]).is_err());
    }
}
