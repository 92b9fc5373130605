//! `ctr-replay paths`: arguments and their translation into [`StudyConfig`].

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Args;
use ctr_replay::paths::{PathSettings, WorkspaceSettings, default_cache_dir};
use ctr_replay::study::command::run_and_write;
use ctr_replay::study::run::{StudyConfig, Variant};
use ctr_robot::ControllerKind;
use ctr_robot::control::{ControllerSettings, ShapePoints};

use super::load_tube_set;

/// The m values of Section IV-D (`M` = every 1 mm).
const M_SWEEP: [&str; 6] = ["3", "6", "9", "12", "15", "M"];

#[derive(Debug, Args)]
pub struct PathsArgs {
    /// Tube set: a built-in name (`1` or `2`, the paper's Table I) or a TOML file.
    #[arg(long, value_name = "1|2|PATH")]
    tube_set: String,
    /// Number of random tip paths.
    #[arg(long, default_value_t = 100, value_name = "N")]
    count: u32,
    /// Seed of the paths (path k depends only on the seed and k).
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Controllers to run, comma-separated: dls, qp-tip, qp-shape.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "dls,qp-tip,qp-shape",
        value_name = "LIST"
    )]
    controllers: Vec<String>,
    /// Shape points of the QP shape controller: a multiple of the tube count (3: the tube ends,
    /// 6: plus the midpoints, ...) or `M` (every 1 mm).
    #[arg(long, default_value = "3", value_name = "M")]
    m: String,
    /// Run the QP shape controller for m = 3, 6, 9, 12, 15 and M (Section IV-D), with DLS as
    /// the baseline, and write m_sweep.md.
    #[arg(long)]
    m_sweep: bool,
    /// Controller settings (TOML with optional [dls], [qp], [algorithm] tables); defaults are
    /// the paper's for the built-in tube sets.
    #[arg(long, value_name = "FILE")]
    settings: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "T")]
    threads: Option<usize>,
    /// The path whose backbones Fig. 5 shows.
    #[arg(long, default_value_t = 0, value_name = "K")]
    trace_path: u32,
    /// Joint-space samples for the workspace bounds.
    #[arg(long, default_value_t = WorkspaceSettings::default().samples, value_name = "N")]
    workspace_samples: usize,
    /// Evaluations of the local search that pushes each workspace bin's bounds out to the
    /// reachable ones (per start, bin and bound); 0 keeps the plain sampled bounds.
    #[arg(long, default_value_t = WorkspaceSettings::default().refine_steps, value_name = "N")]
    workspace_refine_steps: u32,
    /// Folder for the cached workspace (default: $XDG_CACHE_HOME/ctr-toolchain).
    #[arg(long, value_name = "DIR", conflicts_with = "no_cache")]
    cache_dir: Option<PathBuf>,
    /// Do not read or write the workspace cache.
    #[arg(long)]
    no_cache: bool,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

fn shape_points(m: &str, n: usize) -> anyhow::Result<ShapePoints> {
    if m == "M" {
        return Ok(ShapePoints::Dense { spacing_mm: 1.0 });
    }
    let count: usize = m
        .parse()
        .with_context(|| format!("--m {m}: expected a number or M"))?;
    ShapePoints::for_count(count, n).with_context(|| format!("--m {m}"))
}

impl TryFrom<&PathsArgs> for StudyConfig {
    type Error = anyhow::Error;

    fn try_from(args: &PathsArgs) -> anyhow::Result<Self> {
        let tube_set = load_tube_set(&args.tube_set)?;
        let n = tube_set.len();
        let mut settings = match &args.settings {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("cannot read --settings {}", path.display()))?;
                toml::from_str::<ControllerSettings>(&text)
                    .with_context(|| format!("--settings {}", path.display()))?
            }
            None => ControllerSettings::paper(&args.tube_set, n),
        };
        settings
            .validate(n)
            .with_context(|| "controller settings")?;
        if args.count == 0 {
            bail!("--count must be at least 1");
        }
        if args.threads == Some(0) {
            bail!("--threads must be at least 1");
        }
        let kinds = args
            .controllers
            .iter()
            .map(|c| {
                c.parse::<ControllerKind>()
                    .with_context(|| format!("--controllers {c}"))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let variants = if args.m_sweep {
            let mut v = vec![Variant {
                key: "dls".into(),
                kind: ControllerKind::Dls,
                settings: settings.clone(),
            }];
            for m in M_SWEEP {
                let mut s = settings.clone();
                s.qp.shape_points = shape_points(m, n)?;
                v.push(Variant {
                    key: format!("qp-shape-m{m}"),
                    kind: ControllerKind::QpShape,
                    settings: s,
                });
            }
            v
        } else {
            settings.qp.shape_points = shape_points(&args.m, n)?;
            let mut kinds = kinds;
            // The study runs (and its waypoint and path tables list) DLS first, then QP tip,
            // then QP shape: the reverse of the display order, as since its first version.
            kinds.sort_by_key(|k| std::cmp::Reverse(*k));
            kinds.dedup();
            kinds
                .into_iter()
                .map(|kind| Variant {
                    key: kind.key().into(),
                    kind,
                    settings: settings.clone(),
                })
                .collect()
        };
        if args.trace_path >= args.count {
            bail!(
                "--trace-path {} must be below --count {}",
                args.trace_path,
                args.count
            );
        }
        let workspace = WorkspaceSettings {
            samples: args.workspace_samples,
            refine_steps: args.workspace_refine_steps,
            ..WorkspaceSettings::default()
        };
        workspace.validate().map_err(|e| {
            super::in_flags(e, |s| {
                (s == "workspace.samples")
                    .then(|| format!("--workspace-samples {}", args.workspace_samples))
            })
        })?;
        Ok(StudyConfig {
            tube_set,
            tube_set_label: args.tube_set.clone(),
            count: args.count,
            seed: args.seed,
            variants,
            threads: args.threads,
            trace_path: args.trace_path,
            workspace,
            paths: PathSettings::default(),
            cache_dir: if args.no_cache {
                None
            } else {
                args.cache_dir.clone().or_else(default_cache_dir)
            },
        })
    }
}

/// The flag (with its value) behind a setting of the study's library errors.
fn flag_of(setting: &str, args: &PathsArgs) -> Option<String> {
    match setting {
        "count" => Some(format!("--count {}", args.count)),
        "threads" => Some(format!(
            "--threads {}",
            args.threads
                .map_or_else(|| "default".into(), |t| t.to_string())
        )),
        "workspace.samples" => Some(format!("--workspace-samples {}", args.workspace_samples)),
        _ => None,
    }
}

/// Run `ctr-replay paths`.
pub fn run(args: &PathsArgs) -> anyhow::Result<ExitCode> {
    let config = StudyConfig::try_from(args)?;
    let bar = ctr_cli_support::progress_bar(
        Some(u64::from(config.count)),
        "{prefix} [{bar:40}] {pos}/{len} paths, {elapsed} elapsed, eta {eta}",
    );
    bar.set_prefix(format!("tube set {}", args.tube_set));
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    let started = std::time::Instant::now();
    let (_, summaries) = run_and_write(&config, &args.out, &command_line, &|| bar.inc(1))
        .map_err(|e| super::in_flags(e, |setting| flag_of(setting, args)))
        .with_context(|| format!("study of tube set {}", args.tube_set))?;
    bar.finish_and_clear();
    eprintln!(
        "ctr-replay paths: {} paths x {} controllers in {:.1} s -> {}",
        config.count,
        config.variants.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    for (key, s) in &summaries {
        let r = &s.shape_reduction_pct;
        let reduction = match (r.mean, r.sem) {
            (Some(m), Some(se)) => format!("{m:.1} ± {se:.1} % (SE)"),
            (Some(m), None) => format!("{m:.1} %"),
            _ => "-".into(),
        };
        let blocks = match (r.block_min, r.block_max) {
            (Some(lo), Some(hi)) => format!(", per {} paths {lo:.1}..{hi:.1} %", r.block_paths),
            _ => String::new(),
        };
        eprintln!(
            "  {key:>12}: max tip {:.2} ± {:.2} mm, max shape {:.2} ± {:.2} mm, reduction {reduction}{blocks}, fallbacks {:.2} %",
            s.max_tip_error_mm.mean,
            s.max_tip_error_mm.std,
            s.max_shape_error_mm.mean,
            s.max_shape_error_mm.std,
            s.fallback_pct.mean
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(args: &[&str]) -> Result<PathsArgs, clap::Error> {
        let mut all = vec!["ctr-replay", "paths", "--tube-set", "1", "--out", "o"];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all)?.command {
            Command::Paths(a) => Ok(a),
            other => panic!("not paths: {other:?}"),
        }
    }

    fn config(args: &[&str]) -> anyhow::Result<StudyConfig> {
        StudyConfig::try_from(&parse(args)?)
    }

    #[test]
    fn defaults() {
        let a = parse(&[]).unwrap();
        assert_eq!(a.count, 100);
        assert_eq!(a.seed, 1);
        assert_eq!(a.controllers, ["dls", "qp-tip", "qp-shape"]);
        assert_eq!(a.m, "3");
        assert!(!a.m_sweep && !a.no_cache);
        assert_eq!(a.trace_path, 0);
        assert_eq!(a.workspace_samples, WorkspaceSettings::default().samples);
        let c = config(&["--no-cache"]).unwrap();
        // The study runs DLS first, then QP tip, then QP shape, whatever the order given.
        let keys: Vec<&str> = c.variants.iter().map(|v| v.key.as_str()).collect();
        assert_eq!(keys, ["dls", "qp-tip", "qp-shape"]);
        let c = config(&["--controllers", "qp-shape,dls,qp-shape", "--no-cache"]).unwrap();
        let keys: Vec<&str> = c.variants.iter().map(|v| v.key.as_str()).collect();
        assert_eq!(keys, ["dls", "qp-shape"]);
        assert_eq!(c.cache_dir, None);
        let c = config(&["--m-sweep", "--no-cache"]).unwrap();
        let keys: Vec<&str> = c.variants.iter().map(|v| v.key.as_str()).collect();
        assert_eq!(
            keys,
            [
                "dls",
                "qp-shape-m3",
                "qp-shape-m6",
                "qp-shape-m9",
                "qp-shape-m12",
                "qp-shape-m15",
                "qp-shape-mM"
            ]
        );
    }

    #[test]
    fn conflicts() {
        let err = parse(&["--cache-dir", "c", "--no-cache"]).unwrap_err();
        assert_eq!(err.kind(), clap::error::ErrorKind::ArgumentConflict);
        let c = config(&["--cache-dir", "c"]).unwrap();
        assert_eq!(c.cache_dir.as_deref(), Some(std::path::Path::new("c")));
    }

    #[test]
    fn errors() {
        let clap_kind = |args: &[&str]| parse(args).unwrap_err().kind();
        assert_eq!(
            clap_kind(&["--count", "-1"]),
            clap::error::ErrorKind::UnknownArgument
        );
        assert_eq!(
            clap_kind(&["--seed", "x"]),
            clap::error::ErrorKind::ValueValidation
        );
        let text = |args: &[&str]| format!("{:#}", config(args).unwrap_err());
        assert!(
            text(&["--controllers", "pid"]).contains("--controllers pid: unknown controller `pid`"),
            "{}",
            text(&["--controllers", "pid"])
        );
        assert!(text(&["--count", "0"]).contains("--count must be at least 1"));
        assert!(text(&["--threads", "0"]).contains("--threads must be at least 1"));
        assert!(text(&["--m", "x"]).contains("--m x: expected a number or M"));
        assert!(text(&["--m", "4"]).contains("multiple of the 3 tubes"));
        assert!(text(&["--count", "2", "--trace-path", "2"]).contains("--trace-path 2"));
        assert!(
            text(&["--workspace-samples", "5"]).contains("--workspace-samples 5"),
            "{}",
            text(&["--workspace-samples", "5"])
        );
    }
}
