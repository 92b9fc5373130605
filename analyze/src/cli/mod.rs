//! Command-line arguments of `ctr-analyze`, one file per subcommand.

/// `writeln!` into a `String` (cannot fail).
macro_rules! outln {
    ($s:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($s, $($arg)*);
    }};
}

mod calibrate;
mod segment;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Segments camera images and calibrates the cameras of CTR sessions.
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
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Segment(args) => segment::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
    }
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
