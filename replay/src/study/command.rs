//! `ctr-replay paths`: run the study and write everything it produced into one folder —
//! tables (Parquet and CSV), `summary.json`, `summary.md` (Table II), the tip paths, the
//! figures (4, 5, 6), and with `--m-sweep` the Section IV-D table `m_sweep.md`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::output::{summarize, write_summary_json, write_summary_md, write_tables};
use super::plots::{plot_backbone_evolution, plot_error_distributions, plot_max_errors_per_path};
use super::records::ControllerSummary;
use super::run::{StudyConfig, StudyResult, run_study};
use crate::error::{ReplayError, Result};
use crate::files::{output_error, write_text};

/// Paths shown per panel of Fig. 4 (the paper shows 20).
pub const FIG4_PATHS: usize = 20;

/// Run the study of `config` and write its outputs into `out_dir` (created if missing).
/// `on_path_done` is called once per finished path. `command_line` goes into the metadata.
pub fn run_and_write(
    config: &StudyConfig,
    out_dir: &Path,
    command_line: &str,
    on_path_done: &(dyn Fn() + Sync),
) -> Result<(StudyResult, BTreeMap<String, ControllerSummary>)> {
    std::fs::create_dir_all(out_dir).map_err(|source| ReplayError::Io {
        what: format!("creating {}", out_dir.display()),
        source,
    })?;
    let result = run_study(config, on_path_done)?;
    let summaries = summarize(&result.paths, &result.steps);
    write_tables(out_dir, &result.steps, &result.paths)?;
    let ws = &result.workspace;
    let meta = serde_json::json!({
        "tube_set": config.tube_set_label,
        "tube_set_name": config.tube_set.name,
        "count": config.count,
        "seed": config.seed,
        "controllers": config.variants.iter().map(|v| v.key.as_str()).collect::<Vec<_>>(),
        "shape_points": config.variants.iter().map(|v| (v.key.clone(), serde_json::to_value(v.settings.qp.shape_points).unwrap_or_default())).collect::<BTreeMap<_, _>>(),
        "q_init": config.paths.q_init,
        "workspace": { "z_min_mm": ws.z_min_mm, "z_max_mm": ws.z_max_mm, "max_outer_mm": ws.max_outer_mm(), "samples": ws.settings.samples, "tips": ws.samples, "refine_steps": ws.settings.refine_steps, "bin_mm": ws.bin_mm, "fingerprint": format!("{:016x}", ws.fingerprint) },
        "waypoints": result.paths.iter().filter(|p| p.controller == config.variants[0].key).map(|p| u64::from(p.waypoints)).sum::<u64>(),
        "software": concat!("ctr-replay ", env!("CARGO_PKG_VERSION")),
        "command": command_line,
    });
    write_summary_json(&out_dir.join("summary.json"), &summaries, &meta)?;
    let label = tube_set_label(config);
    write_summary_md(&out_dir.join("summary.md"), &label, &summaries)?;
    let tip_paths_file = out_dir.join("tip_paths.json");
    let tip_paths =
        serde_json::to_string(&result.tip_paths).map_err(|e| output_error(&tip_paths_file, e))?;
    write_text(&tip_paths_file, &tip_paths)?;
    plot_max_errors_per_path(
        out_dir,
        "fig4_max_errors",
        &label,
        &result.paths,
        FIG4_PATHS,
    )?;
    plot_error_distributions(out_dir, "fig6_error_distributions", &label, &result.paths)?;
    if !result.traces.is_empty() {
        plot_backbone_evolution(out_dir, "fig5_backbone_evolution", &label, &result.traces)?;
    }
    if config
        .variants
        .iter()
        .any(|v| v.key.starts_with("qp-shape-m"))
    {
        write_text(
            &out_dir.join("m_sweep.md"),
            &m_sweep_table(&label, config, &summaries),
        )?;
    }
    Ok((result, summaries))
}

/// The tube set as the titles name it: the built-in name (`1`, `2`) it was given by, else
/// its own name.
fn tube_set_label(config: &StudyConfig) -> String {
    let label = config.tube_set_label.as_str();
    if ctr_robot::tube_set::BUILTIN_TUBE_SETS.contains(&label) {
        label.to_owned()
    } else {
        config.tube_set.name.clone()
    }
}

/// The Section IV-D table: per m, the QP shape controller's max tip and shape errors.
fn m_sweep_table(
    label: &str,
    config: &StudyConfig,
    summaries: &BTreeMap<String, ControllerSummary>,
) -> String {
    let mut s = format!(
        "# Effect of the number of shape points m ({label}, {} paths, seed {})\n\n\
         | controller | m | max tip error [mm] | max shape error [mm] | reduction vs DLS [%] | fallbacks [%] | time per waypoint [ms] (mean / median) |\n\
         |---|---|---|---|---|---|---|\n",
        config.count, config.seed
    );
    for v in &config.variants {
        let Some(x) = summaries.get(&v.key) else {
            continue;
        };
        let m = v.key.strip_prefix("qp-shape-m").unwrap_or("-");
        let red = x
            .shape_reduction_pct
            .mean
            .map_or("-".to_string(), |r| format!("{r:.1}"));
        let _ = writeln!(
            s,
            "| {} | {m} | {:.2} ± {:.2} | {:.2} ± {:.2} | {red} | {:.2} | {:.3} / {:.3} |",
            v.key,
            x.max_tip_error_mm.mean,
            x.max_tip_error_mm.std,
            x.max_shape_error_mm.mean,
            x.max_shape_error_mm.std,
            x.fallback_pct.mean,
            x.time_per_waypoint_ms.mean,
            x.time_per_waypoint_ms.median
        );
    }
    s.push_str("\nMaximum errors are per path, then mean ± std over paths (the paper's Section IV-D figures).\n");
    s
}
