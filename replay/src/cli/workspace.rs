//! `ctr-replay workspace`: the tip workspace the study's paths are drawn from, at several sample
//! counts, and how far its bounds still move between them.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use ctr_replay::paths::convergence::write_convergence;
use ctr_replay::paths::{Workspace, WorkspaceSettings, default_cache_dir};
use ctr_robot::JointLimits;

use super::load_tube_set;

#[derive(Debug, Args)]
pub struct WorkspaceArgs {
    /// Tube set: a built-in name (`1` or `2`, the paper's Table I) or a TOML file.
    #[arg(long, value_name = "1|2|PATH")]
    tube_set: String,
    /// Sample counts to compare, comma-separated, increasing (one seed, so each count's samples
    /// contain the previous count's).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "100000,200000,400000,800000",
        value_name = "N,N,.."
    )]
    samples: Vec<usize>,
    /// Seed of the joint samples.
    #[arg(long, default_value_t = WorkspaceSettings::default().seed, value_name = "S")]
    seed: u64,
    /// Height of a z bin (mm).
    #[arg(long, default_value_t = WorkspaceSettings::default().bin_mm, value_name = "MM")]
    bin_mm: f64,
    /// Evaluations of the local search that pushes each bin's bounds out, per start, bin and
    /// bound; 0 compares the plain sampled bounds.
    #[arg(long, default_value_t = WorkspaceSettings::default().refine_steps, value_name = "N")]
    refine_steps: u32,
    /// A bound moving less than this between two counts has converged (mm).
    #[arg(long, default_value_t = 0.2, value_name = "MM")]
    tolerance_mm: f64,
    /// Folder for the cached workspaces (default: $XDG_CACHE_HOME/ctr-toolchain).
    #[arg(long, value_name = "DIR", conflicts_with = "no_cache")]
    cache_dir: Option<PathBuf>,
    /// Do not read or write the workspace cache.
    #[arg(long)]
    no_cache: bool,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// The checked settings of every count.
fn settings_of(args: &WorkspaceArgs) -> anyhow::Result<Vec<WorkspaceSettings>> {
    if args.samples.is_empty() {
        bail!("--samples needs at least one count");
    }
    if args.samples.windows(2).any(|w| w[1] <= w[0]) {
        bail!("--samples {:?} must increase", args.samples);
    }
    if !(args.tolerance_mm.is_finite() && args.tolerance_mm > 0.0) {
        bail!("--tolerance-mm {} must be positive", args.tolerance_mm);
    }
    args.samples
        .iter()
        .map(|&samples| {
            let s = WorkspaceSettings {
                samples,
                bin_mm: args.bin_mm,
                seed: args.seed,
                refine_steps: args.refine_steps,
            };
            s.validate().map_err(|e| {
                super::in_flags(e, |setting| match setting {
                    "workspace.samples" => Some(format!("--samples {samples}")),
                    "workspace.bin_mm" => Some(format!("--bin-mm {}", args.bin_mm)),
                    _ => None,
                })
            })?;
            Ok(s)
        })
        .collect()
}

/// Run `ctr-replay workspace`.
pub fn run(args: &WorkspaceArgs) -> anyhow::Result<ExitCode> {
    let tube_set = load_tube_set(&args.tube_set)?;
    let settings = settings_of(args)?;
    let limits = JointLimits::new(&tube_set);
    let cache = if args.no_cache {
        None
    } else {
        args.cache_dir.clone().or_else(default_cache_dir)
    };
    let bar = ctr_cli_support::progress_bar(
        Some(settings.len() as u64),
        "{prefix} [{bar:40}] {pos}/{len} sample counts, {elapsed} elapsed",
    );
    bar.set_prefix(format!("tube set {}", args.tube_set));
    let started = std::time::Instant::now();
    let workspaces = settings
        .iter()
        .map(|s| {
            let ws = Workspace::load_or_compute(&tube_set, &limits, s, cache.as_deref())
                .with_context(|| format!("workspace of {} samples", s.samples));
            bar.inc(1);
            ws
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    bar.finish_and_clear();
    let shifts = write_convergence(&args.out, &args.tube_set, &workspaces, args.tolerance_mm)
        .with_context(|| format!("workspace of tube set {}", args.tube_set))?;
    eprintln!(
        "ctr-replay workspace: {} sample counts in {:.1} s -> {}",
        workspaces.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    for s in &shifts {
        eprintln!(
            "  {:>8} -> {:>8} tips: outer moves up to {:.3} mm (z {:.0} mm), {} of {} bins over {} mm",
            s.from_samples,
            s.to_samples,
            s.max_outer_shift_mm,
            s.max_outer_shift_z_mm,
            s.outer_bins_over_tolerance,
            s.bins_compared,
            s.tolerance_mm
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(args: &[&str]) -> Result<WorkspaceArgs, clap::Error> {
        let mut all = vec!["ctr-replay", "workspace", "--tube-set", "1", "--out", "o"];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all)?.command {
            Command::Workspace(a) => Ok(a),
            other => panic!("not workspace: {other:?}"),
        }
    }

    #[test]
    fn defaults_and_errors() {
        let a = parse(&[]).unwrap();
        assert_eq!(a.samples, [100_000, 200_000, 400_000, 800_000]);
        assert_eq!(a.tolerance_mm, 0.2);
        assert_eq!(settings_of(&a).unwrap().len(), 4);
        let text = |args: &[&str]| format!("{:#}", settings_of(&parse(args).unwrap()).unwrap_err());
        assert!(text(&["--samples", "200,100"]).contains("must increase"));
        assert!(text(&["--samples", "5,500"]).contains("--samples 5"));
        assert!(text(&["--bin-mm", "0"]).contains("--bin-mm 0"));
        assert!(text(&["--tolerance-mm", "0"]).contains("--tolerance-mm 0 must be positive"));
        let err = parse(&["--cache-dir", "c", "--no-cache"]).unwrap_err();
        assert_eq!(err.kind(), clap::error::ErrorKind::ArgumentConflict);
    }
}
