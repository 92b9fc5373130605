//! Command-line arguments of `ctr-analyze`, one file per subcommand.

/// `writeln!` into a `String` (cannot fail).
macro_rules! outln {
    ($s:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($s, $($arg)*);
    }};
}

mod calibrate;
mod report;
mod segment;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Segments camera images, calibrates the cameras and reports the pixel shape error of CTR
/// sessions.
#[derive(Debug, Parser)]
#[command(name = "ctr-analyze", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Segment the robot's centerline in one image: pixels (x right, y down, origin top-left,
    /// pixel centres at integers), base first.
    ///
    /// The image is differenced against a background (--background, a frame without the
    /// robot); or a session frame is taken with --session/--camera/--frame, its background
    /// being the median of the camera's frames before the robot's insertion and its base the
    /// insertion point through the session's recorded calibration. Exit status: 0 when a
    /// centerline was found, 1 when the frame gets another status (e.g. `no_robot`), 2 on an
    /// error (an unreadable image, bad arguments).
    Segment(segment::SegmentArgs),
    /// Calibrate a session's cameras from its calibration phase: per camera the 3x4
    /// projection (robot frame in metres to pixels) estimated from the mean EM tip position
    /// and the mean segmented tip pixel of each calibration dwell (normalized DLT, then
    /// Levenberg-Marquardt), its reprojection RMS, and its difference from the calibration the
    /// session recorded. Exit status: 0 if every camera was calibrated, 1 if some camera's
    /// point set was degenerate, 2 on an error.
    Calibrate(calibrate::CalibrateArgs),
    /// Measure runs (recorded sessions and `ctr-replay bag --render` replays) and write the
    /// report: per target, phase and camera the maximum pixel shape error of QP shape and DLS
    /// and the reduction ratio (reduction.csv, .parquet, .md), per run and per frame tables,
    /// the computation time per waypoint, Figs. 8 and 9, the pixel error over time, and
    /// index.html showing all of them.
    ///
    /// Runs are grouped by target (the session's scenario name or target) and controller; each
    /// frame's centerline is compared with the desired shape of its instant (the replay's
    /// /ctr/desired_shape, built from the session's commands) projected through the camera's
    /// calibration. Exit status 0 on success, 2 on an error (an input that is not a run, a
    /// missing event or topic, an unwritable output).
    Report(report::ReportArgs),
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Segment(args) => segment::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Report(args) => report::run(&args),
    }
}

/// A progress bar on stderr when it is a terminal (hidden otherwise).
fn progress_bar(len: Option<u64>, template: &str) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use std::io::IsTerminal;
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(len, ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
