//! Command-line arguments of `ctr-analyze`, one file per subcommand, and [`run`], which runs
//! the parsed command (the shared `ctr_cli_support::main` prints its errors).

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
    /// report: per target, phase and camera the maximum pixel shape error of QP Shape and DLS
    /// Tip and the reduction ratio (reduction.csv, .parquet, .md), per run and per frame tables,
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

#[cfg(test)]
mod tests {
    use clap::Parser;
    use clap::error::ErrorKind;

    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("ctr-analyze").chain(args.iter().copied()))
    }

    fn parse_err(args: &[&str]) -> clap::Error {
        match parse(args) {
            Ok(cli) => panic!("{args:?} parsed as {cli:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn segment_defaults_and_a_session_frame() {
        let Ok(Cli {
            command: Command::Segment(a),
        }) = parse(&["segment", "f.png", "--background", "bg.png"])
        else {
            panic!("segment did not parse");
        };
        assert_eq!(a.image.as_deref(), Some(std::path::Path::new("f.png")));
        assert_eq!(a.frame, 0);
        assert_eq!(a.spacing, 2.0);
        assert_eq!((a.threshold, a.base, a.json), (None, None, false));
        let Ok(Cli {
            command: Command::Segment(a),
        }) = parse(&[
            "segment",
            "--session",
            "s.mcap",
            "--camera",
            "cam_yz",
            "--frame",
            "7",
            "--base",
            " 12.5, 40 ",
        ])
        else {
            panic!("a session frame did not parse");
        };
        assert_eq!((a.camera.as_deref(), a.frame), (Some("cam_yz"), 7));
        assert_eq!(a.base, Some([12.5, 40.0]));
    }

    #[test]
    fn segment_refuses_conflicts_and_bad_values() {
        // An image and a session frame at once.
        let e = parse_err(&["segment", "f.png", "--session", "s.mcap", "--camera", "c"]);
        assert_eq!(e.kind(), ErrorKind::ArgumentConflict);
        // A session needs its camera; the camera and frame need a session, not an image.
        let e = parse_err(&["segment", "--session", "s.mcap"]);
        assert_eq!(e.kind(), ErrorKind::MissingRequiredArgument);
        let e = parse_err(&["segment", "--camera", "c"]);
        assert_eq!(e.kind(), ErrorKind::MissingRequiredArgument);
        let e = parse_err(&["segment", "f.png", "--camera", "c"]);
        assert_eq!(e.kind(), ErrorKind::ArgumentConflict);
        let e = parse_err(&["segment", "f.png", "--frame", "3"]);
        assert_eq!(e.kind(), ErrorKind::ArgumentConflict);
        for base in ["1", "1,2,3", "x,2", "1,nan", "inf,0"] {
            let e = parse_err(&["segment", "f.png", "--base", base]);
            assert_eq!(e.kind(), ErrorKind::ValueValidation, "--base {base}");
        }
        let e = parse_err(&["segment", "f.png", "--threshold", "0"]);
        assert_eq!(e.kind(), ErrorKind::ValueValidation);
        let e = parse_err(&["segment", "f.png", "--spacing", "two"]);
        assert_eq!(e.kind(), ErrorKind::ValueValidation);
    }

    #[test]
    fn calibrate_defaults_to_every_camera() {
        let Ok(Cli {
            command: Command::Calibrate(a),
        }) = parse(&["calibrate", "s.mcap"])
        else {
            panic!("calibrate did not parse");
        };
        assert!(a.cameras.is_empty() && !a.json);
        let e = parse_err(&["calibrate"]);
        assert_eq!(e.kind(), ErrorKind::MissingRequiredArgument);
    }

    #[test]
    fn report_defaults_and_camera_overrides() {
        let Ok(Cli {
            command: Command::Report(a),
        }) = parse(&["report", "logs", "--out", "out"])
        else {
            panic!("report did not parse");
        };
        let config = a.config();
        assert_eq!(
            config.calibration,
            ctr_analyze::report::CalibrationMode::Auto
        );
        assert!(config.cameras.is_empty());
        assert_eq!(config.segment, ctr_analyze::SegmentSettings::default());
        assert!(!a.quiet);
        let Ok(Cli {
            command: Command::Report(a),
        }) = parse(&[
            "report",
            "a.mcap",
            "b.mcap",
            "--out",
            "out",
            "--camera",
            "target1 = cam_xz",
            "--camera",
            "target2=cam_yz",
            "--calibration",
            "estimated",
            "--threshold",
            "30",
        ])
        else {
            panic!("report with options did not parse");
        };
        let config = a.config();
        assert_eq!(config.inputs.len(), 2);
        assert_eq!(
            config.cameras,
            [
                ("target1".to_owned(), "cam_xz".to_owned()),
                ("target2".to_owned(), "cam_yz".to_owned())
            ]
        );
        assert_eq!(
            config.calibration,
            ctr_analyze::report::CalibrationMode::Estimated
        );
        assert_eq!(config.segment.threshold, ctr_analyze::Threshold::Fixed(30));
    }

    #[test]
    fn report_refuses_missing_and_malformed_arguments() {
        let e = parse_err(&["report", "logs"]);
        assert_eq!(e.kind(), ErrorKind::MissingRequiredArgument);
        let e = parse_err(&["report", "--out", "out"]);
        assert_eq!(e.kind(), ErrorKind::MissingRequiredArgument);
        for camera in ["target1", "=cam_xz", "target1=", " = "] {
            let e = parse_err(&["report", "logs", "--out", "o", "--camera", camera]);
            assert_eq!(e.kind(), ErrorKind::ValueValidation, "--camera {camera}");
            assert!(e.to_string().contains("TARGET=CAMERA"), "{e}");
        }
        let e = parse_err(&["report", "logs", "--out", "o", "--calibration", "true"]);
        assert_eq!(e.kind(), ErrorKind::InvalidValue);
    }

    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
