//! `ctr-replay bag`: arguments, their translation into [`BagConfig`], the progress bar and the
//! printed summary.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use ctr_replay::bag::phases::{DEFAULT_PHASES, KNOWN_PHASES, known_phase};
use ctr_replay::bag::smoothing::PAPER_BANDWIDTH_MM;
use ctr_replay::bag::{
    BagConfig, Decimation, DesiredMode, InputOptions, ProgressEvent, StylusOptions, run_bag,
};
use ctr_robot::ControllerKind;
use ctr_robot::control::ControllerSettings;

use super::load_tube_set;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DesiredArg {
    /// Section V-B: the commands smoothed by the Gaussian kernel estimator (--bandwidth-mm).
    Smoothed,
    /// The raw command history.
    Raw,
}

#[derive(Debug, Args)]
pub struct BagArgs {
    /// The session to replay: a ctr-record session, or an MCAP with the same standard types.
    /// It is only read.
    #[arg(value_name = "IN.mcap")]
    input: PathBuf,
    /// Output folder (created if missing): <stem>.<controller>.mcap per controller,
    /// steps.parquet, steps.csv, summary.json.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Controllers to replay, comma-separated: qp-shape, qp-tip, dls.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "qp-shape,dls",
        value_name = "LIST"
    )]
    controllers: Vec<String>,
    /// Render the cameras' frames at the recorded frame times through the recorded camera
    /// calibration.
    #[arg(long)]
    render: bool,
    /// The desired shape.
    #[arg(long, value_enum, default_value = "smoothed")]
    desired: DesiredArg,
    /// Bandwidth λ of the kernel estimator (mm); `inf` gives the running mean.
    #[arg(long, default_value_t = PAPER_BANDWIDTH_MM, value_name = "MM")]
    bandwidth_mm: f64,
    /// Decimate the commands to the simulation study's waypoint spacing (0.9 ± 0.1 mm).
    #[arg(long)]
    decimate: bool,
    /// Seed of the decimation's spacings.
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Phases whose commands are replayed, comma-separated (a session without phase events
    /// is replayed whole).
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_PHASES.map(String::from), value_name = "LIST")]
    phases: Vec<String>,
    /// Tube set, when the session has none (or to override it): 1, 2 or a TOML file.
    #[arg(long, value_name = "1|2|PATH")]
    tube_set: Option<String>,
    /// Controller settings TOML ([dls], [qp], [algorithm]); default: the session's, else
    /// the paper's for the tube set.
    #[arg(long, value_name = "FILE")]
    settings: Option<PathBuf>,
    /// Initial joint values l1,l2,l3,a1,a2,a3 (mm, rad); default: the joint command at the
    /// first waypoint.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "Q"
    )]
    q_init: Option<Vec<f64>>,
    /// Topic of the tip commands (geometry_msgs/msg/PointStamped, m, robot frame).
    #[arg(long, default_value = ctr_formats::topics::TIP_COMMAND, value_name = "TOPIC")]
    tip_topic: String,
    /// Make the tip commands from this stylus topic (omni_msgs/msg/OmniState) through the
    /// teleoperation mapping instead.
    #[arg(long, value_name = "TOPIC")]
    stylus_topic: Option<String>,
    /// Stylus x-y scale (default: the session's stylus_scale_xy).
    #[arg(long, requires = "stylus_topic", value_name = "S")]
    scale_xy: Option<f64>,
    /// Stylus z scale (default: the session's stylus_scale_z).
    #[arg(long, requires = "stylus_topic", value_name = "S")]
    scale_z: Option<f64>,
    /// Stylus origin x,y,z (mm; default: the scenario's, else 0).
    #[arg(
        long,
        requires = "stylus_topic",
        value_delimiter = ',',
        allow_negative_numbers = true,
        num_args = 3,
        value_name = "MM"
    )]
    stylus_origin_mm: Option<Vec<f64>>,
    /// Tip at the stylus origin x,y,z (mm; default: the tip at the initial joint values).
    #[arg(
        long,
        requires = "stylus_topic",
        value_delimiter = ',',
        allow_negative_numbers = true,
        num_args = 3,
        value_name = "MM"
    )]
    tip_home_mm: Option<Vec<f64>>,
    /// Controller rate the stylus is sampled at (Hz; default: the scenario's, else 100).
    #[arg(long, requires = "stylus_topic", value_name = "HZ")]
    rate_hz: Option<f64>,
    /// Topic of the joint commands (sensor_msgs/msg/JointState) the initial joints come from.
    #[arg(long, default_value = ctr_formats::topics::JOINT_COMMAND, value_name = "TOPIC")]
    joint_topic: String,
    /// Topic of the session events (ctr_msgs/msg/SessionEvent) the phases come from.
    #[arg(long, default_value = ctr_formats::topics::SESSION_EVENT, value_name = "TOPIC")]
    event_topic: String,
}

fn xyz(v: &Option<Vec<f64>>, flag: &str) -> anyhow::Result<Option<[f64; 3]>> {
    v.as_ref()
        .map(|v| {
            <[f64; 3]>::try_from(v.as_slice())
                .ok()
                .filter(|p| p.iter().all(|x| x.is_finite()))
                .with_context(|| format!("{flag}: expected three finite values x,y,z"))
        })
        .transpose()
}

impl TryFrom<&BagArgs> for BagConfig {
    type Error = anyhow::Error;

    fn try_from(a: &BagArgs) -> anyhow::Result<Self> {
        let tube_set = a.tube_set.as_deref().map(load_tube_set).transpose()?;
        let settings = match &a.settings {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("cannot read --settings {}", path.display()))?;
                Some(
                    toml::from_str::<ControllerSettings>(&text)
                        .with_context(|| format!("--settings {}", path.display()))?,
                )
            }
            None => None,
        };
        let mut controllers = a
            .controllers
            .iter()
            .map(|c| {
                c.parse::<ControllerKind>()
                    .with_context(|| format!("--controllers {c}"))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        // In display order (qp-shape first), as the paper compares it against DLS.
        controllers.sort();
        controllers.dedup();
        let phases = a
            .phases
            .iter()
            .map(|p| {
                known_phase(p).with_context(|| {
                    format!("--phases {p}: expected some of {}", KNOWN_PHASES.join(", "))
                })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        if a.q_init
            .as_ref()
            .is_some_and(|q| q.iter().any(|x| !x.is_finite()))
        {
            bail!("--q-init: the joint values must be finite");
        }
        let stylus = match &a.stylus_topic {
            Some(topic) => Some(StylusOptions {
                topic: topic.clone(),
                scale_xy: a.scale_xy,
                scale_z: a.scale_z,
                origin_mm: xyz(&a.stylus_origin_mm, "--stylus-origin-mm")?,
                home_mm: xyz(&a.tip_home_mm, "--tip-home-mm")?,
                rate_hz: a.rate_hz,
            }),
            None => None,
        };
        let config = BagConfig {
            input: a.input.clone(),
            out_dir: a.out.clone(),
            controllers,
            render: a.render,
            desired: match a.desired {
                DesiredArg::Smoothed => DesiredMode::Smoothed {
                    bandwidth_mm: a.bandwidth_mm,
                },
                DesiredArg::Raw => DesiredMode::Raw,
            },
            decimation: a.decimate.then(|| Decimation::study(a.seed)),
            input_options: InputOptions {
                tip_topic: a.tip_topic.clone(),
                stylus,
                joint_topic: a.joint_topic.clone(),
                event_topic: a.event_topic.clone(),
                phases,
                tube_set,
                settings,
                q_init: a.q_init.clone(),
            },
            command_line: std::env::args().collect::<Vec<_>>().join(" "),
        };
        config.validate()?;
        Ok(config)
    }
}

fn fmt_mm(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "-".into()
    }
}

/// Run `ctr-replay bag`.
pub fn run(args: &BagArgs) -> anyhow::Result<ExitCode> {
    let config = BagConfig::try_from(args)?;
    let bar = super::progress_bar(
        None,
        "replay [{bar:40}] {pos}/{len} steps+frames, {elapsed} elapsed, eta {eta}",
    );
    let report = run_bag(&config, &|event| match event {
        ProgressEvent::Loaded { total, warnings } => {
            for w in warnings {
                bar.suspend(|| eprintln!("ctr-replay: warning: {w}"));
            }
            bar.set_length(total);
        }
        ProgressEvent::Advance(n) => bar.inc(n),
    })
    .with_context(|| format!("replaying {}", config.input.display()))?;
    bar.finish_and_clear();
    let wall = report.wall.as_secs_f64();
    eprintln!(
        "ctr-replay bag: {} waypoints ({:.1} s of session) x {} controllers in {wall:.1} s \
         ({:.1}x real time) -> {}",
        report.waypoints.len(),
        report.span_s,
        report.outputs.len(),
        report.span_s / wall.max(1e-9),
        config.out_dir.display()
    );
    for out in &report.outputs {
        let key = out.controller.key();
        let Some(s) = report.summaries.get(key) else {
            continue;
        };
        let frames = s.frames_per_s.map_or(String::new(), |f| {
            format!(", {} frames at {f:.0} frames/s", out.write.frames)
        });
        eprintln!(
            "  {key:>8}: tip max {} mean {} mm, shape max {} mean {} mm, fallbacks {:.1} %, \
             {:.2} ms/waypoint (median), {:.0} waypoints/s{frames}",
            fmt_mm(s.all.tip_error_mm.max),
            fmt_mm(s.all.tip_error_mm.mean),
            fmt_mm(s.all.shape_error_mm.max),
            fmt_mm(s.all.shape_error_mm.mean),
            s.all.fallback_pct,
            s.all.time_per_waypoint_ms.median,
            s.waypoints_per_s,
        );
        // In session order: the phases of KNOWN_PHASES first, in their order.
        let rank = |p: &str| {
            KNOWN_PHASES
                .iter()
                .position(|k| *k == p)
                .unwrap_or(usize::MAX)
        };
        let mut phases: Vec<_> = s.phases.iter().collect();
        phases.sort_by_key(|(p, _)| rank(p));
        for (phase, p) in phases {
            let reduction = p.shape_reduction_pct.map_or(String::new(), |r| {
                format!(", shape reduction vs dls {r:.1} %")
            });
            eprintln!(
                "  {:>8}  {phase:>12}: {} waypoints, tip max {} mm, shape max {} mean {} mm{reduction}",
                "",
                p.waypoints,
                fmt_mm(p.tip_error_mm.max),
                fmt_mm(p.shape_error_mm.max),
                fmt_mm(p.shape_error_mm.mean),
            );
        }
        if s.all.failed_steps > 0 {
            eprintln!(
                "  {key:>8}: {} steps refused by the controller",
                s.all.failed_steps
            );
        }
        eprintln!("  {:>8}  -> {}", "", out.path.display());
    }
    Ok(ExitCode::SUCCESS)
}
