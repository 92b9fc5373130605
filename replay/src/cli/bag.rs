//! `ctr-replay bag`: arguments, their translation into [`BagConfig`], the library's errors in
//! the command line's words (the flag of a bad setting in front, the flag that gets round a
//! refused session after), the progress bar and the printed summary.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, anyhow, bail};
use clap::{Args, ValueEnum};
use ctr_formats::events::Phase;
use ctr_replay::bag::smoothing::PAPER_BANDWIDTH_MM;
use ctr_replay::bag::{
    BagConfig, Decimation, DesiredMode, InputOptions, ProgressEvent, StylusOptions, run_bag,
};
use ctr_replay::error::{Remedy, ReplayError};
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
    #[arg(long, value_delimiter = ',', default_values_t = Phase::MEASURED.map(|p| p.name().to_owned()), value_name = "LIST")]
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
    // `num_args = 1..=3`: `x,y,z` (one argument, split at the commas) or `x y z`.
    #[arg(
        long,
        requires = "stylus_topic",
        value_delimiter = ',',
        allow_negative_numbers = true,
        num_args = 1..=3,
        value_name = "MM"
    )]
    stylus_origin_mm: Option<Vec<f64>>,
    /// Tip at the stylus origin x,y,z (mm; default: the tip at the initial joint values).
    #[arg(
        long,
        requires = "stylus_topic",
        value_delimiter = ',',
        allow_negative_numbers = true,
        num_args = 1..=3,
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
    /// Refuse a session with a damaged chunk (a bad CRC) instead of replaying around it (by
    /// default the chunk is skipped, with a warning naming its time range and the messages
    /// lost, which the replay's metadata and summary.json record).
    #[arg(long)]
    strict: bool,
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
                Phase::from_name(p).with_context(|| {
                    let known: Vec<&str> = Phase::ALL.iter().map(|k| k.name()).collect();
                    format!("--phases {p}: expected some of {}", known.join(", "))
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
                strict: a.strict,
            },
            command_line: std::env::args().collect::<Vec<_>>().join(" "),
        };
        config.validate().map_err(|e| in_cli_terms(e, a))?;
        Ok(config)
    }
}

/// The flag (with its value where the library's message does not give it) behind a setting
/// of the bag replay's library errors.
fn flag_of(setting: &str, a: &BagArgs) -> Option<String> {
    let list = |v: &[String]| v.join(",");
    Some(match setting {
        "controllers" => "--controllers".to_owned(),
        "bandwidth_mm" => "--bandwidth-mm".to_owned(),
        "decimation" => "--decimate".to_owned(),
        "phases" => format!("--phases {}", list(&a.phases)),
        "stylus.rate_hz" => format!("--rate-hz {}", a.rate_hz?),
        "stylus.scale_xy" => format!("--scale-xy {}", a.scale_xy?),
        "stylus.scale_z" => format!("--scale-z {}", a.scale_z?),
        "q_init" => "--q-init".to_owned(),
        "out_dir" => format!("--out {}", a.out.display()),
        "render" => "--render".to_owned(),
        _ => return None,
    })
}

/// What the command line can do about a session the library refused.
fn hint(remedy: Remedy) -> &'static str {
    match remedy {
        Remedy::TipSource => {
            "choose the topic with --tip-topic, or make the commands from the stylus with \
             --stylus-topic /phantom/state"
        }
        Remedy::Phases => "choose the phases with --phases",
        Remedy::InitialJoints => {
            "give the initial joint values with --q-init l1,l2,l3,a1,a2,a3 (mm, rad)"
        }
    }
}

/// A library error in the command line's words: a bad setting with its flag in front, a
/// refused session with the flag that gets round it after, `--render` in front of a session
/// with nothing to render.
fn in_cli_terms(err: ReplayError, a: &BagArgs) -> anyhow::Error {
    let after = match &err {
        ReplayError::NoTubeSet { .. } => Some("give one with --tube-set 1|2|FILE"),
        ReplayError::BadSession {
            remedy: Some(r), ..
        } => Some(hint(*r)),
        _ => None,
    };
    if let Some(after) = after {
        // These variants have no source: the message is all there is.
        return anyhow!("{err}; {after}");
    }
    if matches!(err, ReplayError::NothingToRender { .. }) {
        return anyhow::Error::new(err).context("--render");
    }
    super::in_flags(err, |setting| flag_of(setting, a))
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
    let bar = ctr_cli_support::progress_bar(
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
    .map_err(|e| in_cli_terms(e, args))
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
        // In session order (Phase::ALL's), unknown names last.
        let rank = |p: &str| {
            Phase::ALL
                .iter()
                .position(|k| k.name() == p)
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

#[cfg(test)]
mod tests {
    use clap::Parser;
    use clap::error::ErrorKind;

    use super::*;
    use crate::cli::{Cli, Command};

    fn parse(args: &[&str]) -> Result<BagArgs, clap::Error> {
        let mut all = vec!["ctr-replay", "bag", "in.mcap", "--out", "out"];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all)?.command {
            Command::Bag(a) => Ok(a),
            other => panic!("not bag: {other:?}"),
        }
    }

    fn config(args: &[&str]) -> anyhow::Result<BagConfig> {
        BagConfig::try_from(&parse(args)?)
    }

    #[test]
    fn defaults() {
        let a = parse(&[]).unwrap();
        assert_eq!(a.controllers, ["qp-shape", "dls"]);
        assert_eq!(a.phases, ["navigation", "manipulation"]);
        assert_eq!(a.desired, DesiredArg::Smoothed);
        assert_eq!(a.bandwidth_mm, PAPER_BANDWIDTH_MM);
        assert!(!a.render && !a.decimate);
        assert_eq!(a.tip_topic, ctr_formats::topics::TIP_COMMAND);
        assert_eq!(a.joint_topic, ctr_formats::topics::JOINT_COMMAND);
        assert_eq!(a.event_topic, ctr_formats::topics::SESSION_EVENT);
        let c = config(&[]).unwrap();
        assert_eq!(
            c.controllers,
            [ControllerKind::QpShape, ControllerKind::Dls]
        );
        assert_eq!(c.input_options.phases, Phase::MEASURED);
        assert_eq!(
            c.desired,
            DesiredMode::Smoothed {
                bandwidth_mm: PAPER_BANDWIDTH_MM
            }
        );
        assert_eq!(c.decimation, None);
        assert_eq!(c.input_options.stylus, None);
        assert_eq!(
            c.input_options,
            InputOptions {
                tube_set: None,
                settings: None,
                q_init: None,
                ..InputOptions::default()
            }
        );
        // Controllers in display order, each once; the decimation with its seed.
        let c = config(&[
            "--controllers",
            "dls,qp-tip,dls,qp-shape",
            "--decimate",
            "--seed",
            "4",
        ])
        .unwrap();
        assert_eq!(c.controllers, ControllerKind::ALL);
        assert_eq!(c.decimation, Some(Decimation::study(4)));
        let c = config(&["--desired", "raw", "--phases", "session"]).unwrap();
        assert_eq!(c.desired, DesiredMode::Raw);
        assert_eq!(c.input_options.phases, [Phase::Session]);
        let c = config(&[
            "--stylus-topic",
            "/phantom/state",
            "--stylus-origin-mm",
            "1,-2,3",
            "--rate-hz",
            "50",
        ])
        .unwrap();
        let s = c.input_options.stylus.unwrap();
        assert_eq!(s.topic, "/phantom/state");
        assert_eq!(s.origin_mm, Some([1.0, -2.0, 3.0]));
        assert_eq!((s.rate_hz, s.scale_xy, s.home_mm), (Some(50.0), None, None));
        // Three values after the flag work too.
        let c = config(&["--stylus-topic", "/s", "--tip-home-mm", "0", "-1", "40"]).unwrap();
        let s = c.input_options.stylus.unwrap();
        assert_eq!(s.home_mm, Some([0.0, -1.0, 40.0]));
    }

    #[test]
    fn the_stylus_mapping_flags_need_the_stylus_topic() {
        for args in [
            &["--scale-xy", "0.5"][..],
            &["--scale-z", "1"],
            &["--rate-hz", "100"],
            &["--stylus-origin-mm", "0,0,0"],
            &["--tip-home-mm", "0,0,40"],
        ] {
            let err = parse(args).unwrap_err();
            assert_eq!(err.kind(), ErrorKind::MissingRequiredArgument, "{args:?}");
        }
    }

    #[test]
    fn errors() {
        let clap_kind = |args: &[&str]| parse(args).unwrap_err().kind();
        let text_of = |args: &[&str]| format!("{:#}", config(args).unwrap_err());
        assert_eq!(clap_kind(&["--desired", "wavy"]), ErrorKind::InvalidValue);
        assert_eq!(
            clap_kind(&["--bandwidth-mm", "wide"]),
            ErrorKind::ValueValidation
        );
        assert!(
            text_of(&["--stylus-topic", "/s", "--stylus-origin-mm", "1,2"])
                .contains("--stylus-origin-mm: expected three finite values x,y,z")
        );
        assert_eq!(
            clap_kind(&[
                "--stylus-topic",
                "/s",
                "--stylus-origin-mm",
                "1",
                "2",
                "3",
                "4"
            ]),
            ErrorKind::UnknownArgument
        );
        assert!(Cli::try_parse_from(["ctr-replay", "bag", "--out", "o"]).is_err());
        let text = |args: &[&str]| format!("{:#}", config(args).unwrap_err());
        assert!(text(&["--controllers", "pid"]).contains("--controllers pid: unknown controller"));
        let phases = text(&["--phases", "navigation,cruise"]);
        assert!(
            phases.contains(
                "--phases cruise: expected some of background, settle, calibration, homing, \
                 navigation, manipulation, ended, session"
            ),
            "{phases}"
        );
        assert_eq!(
            text(&["--bandwidth-mm", "0"]),
            "--bandwidth-mm: setting bandwidth_mm: 0: the kernel bandwidth must be positive"
        );
        assert!(text(&["--q-init", "1,nan,3,0,0,0"]).contains("--q-init"));
        assert_eq!(
            text(&["--stylus-topic", "/s", "--rate-hz", "0"]),
            "--rate-hz 0: setting stylus.rate_hz: must be positive"
        );
        assert!(
            text(&["--stylus-topic", "/s", "--tip-home-mm", "0,inf,0"])
                .contains("--tip-home-mm: expected three finite values")
        );
    }

    #[test]
    fn refused_sessions_name_the_flag_that_gets_round_them() {
        let a = parse(&[]).unwrap();
        let file = PathBuf::from("s.mcap");
        let err = in_cli_terms(ReplayError::NoTubeSet { file: file.clone() }, &a);
        assert_eq!(
            format!("{err:#}"),
            "s.mcap: the session has no tube set (no `tube_set` entry in its `session` \
             metadata); give one with --tube-set 1|2|FILE"
        );
        let err = in_cli_terms(
            ReplayError::BadSession {
                file: file.clone(),
                reason: "no tip commands in the phases navigation on /t (found: none)".into(),
                remedy: Some(Remedy::Phases),
            },
            &a,
        );
        assert_eq!(
            format!("{err:#}"),
            "s.mcap: no tip commands in the phases navigation on /t (found: none); choose the \
             phases with --phases"
        );
        let err = in_cli_terms(ReplayError::NothingToRender { file }, &a);
        assert!(format!("{err:#}").starts_with("--render: s.mcap: the session has no camera"));
        let err = in_cli_terms(
            ReplayError::bad_setting("out_dir", "out/in.dls.mcap would overwrite the input"),
            &a,
        );
        assert_eq!(
            format!("{err:#}"),
            "--out out: setting out_dir: out/in.dls.mcap would overwrite the input"
        );
    }
}
