//! `ctr-bench`: the simulated phantom bench as devices (`serve`), and the recorder's config
//! for a rehearsal on it (`rehearsal-files`).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use ctr_bench_serve::{Addresses, Progress, World, rehearsal};
use ctr_record::StopSignal;

/// The simulated phantom bench behind the lab's real protocols: a rehearsal of a phantom day
/// without hardware.
#[derive(Debug, Parser)]
#[command(name = "ctr-bench", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Serve the bench's devices: the stylus (OmniState on DDS), the EM tracker (an NDI Aurora
    /// on a pseudo-terminal), two cameras (MJPEG over HTTP) and the motor node (takes
    /// /ctr/joint_command on DDS and moves the simulated robot). Record them with
    /// `ctr-record session --config sample_logs/rehearsal/rehearsal.toml`.
    Serve(ServeCli),
    /// Write the recorder's config for a rehearsal on a scenario (rehearsal.toml, and the
    /// cameras' intrinsics and calibrations it names).
    RehearsalFiles(FilesCli),
}

#[derive(Debug, Args)]
struct Where {
    /// The scenario (operator, phases, cameras, EM noise); see sample_logs/scenarios/.
    #[arg(long, value_name = "FILE")]
    scenario: PathBuf,
    /// DDS domain of the stylus and the motor node (discovery on this host only).
    #[arg(long, default_value_t = 77)]
    domain: u16,
    /// HTTP port of the first camera on 127.0.0.1 (the second takes the next one).
    #[arg(long, default_value_t = 8181)]
    http_port: u16,
    /// Where to link the tracker's pseudo-terminal (the serial port to give the recorder).
    #[arg(long, value_name = "PATH", default_value = "/tmp/ctr-bench-aurora")]
    ndi_link: PathBuf,
}

impl Where {
    fn addresses(&self) -> Addresses {
        Addresses {
            domain: self.domain,
            http_port: self.http_port,
            ndi_link: self.ndi_link.clone(),
        }
    }
}

#[derive(Debug, Args)]
struct ServeCli {
    #[command(flatten)]
    at: Where,
    /// Seconds between the first joint command and the scenario's start (the operator waits
    /// for the recorder).
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    lead: f64,
    /// Exit a second after the scenario ends (default: serve until Ctrl-C).
    #[arg(long)]
    exit_at_end: bool,
    /// No status on stderr.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Debug, Args)]
struct FilesCli {
    #[command(flatten)]
    at: Where,
    /// Folder to write rehearsal.toml and the camera files into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

fn status_line(world: &World, p: &Progress) -> String {
    let end_s = world.timeline().end_ms as f64 / 1000.0;
    let when = if p.started {
        format!("scenario {:5.1} s of {end_s:.1}", p.t_ms as f64 / 1000.0)
    } else if p.commands.0 > 0 {
        "starting".to_owned()
    } else {
        "waiting for the first joint command".to_owned()
    };
    let frames: Vec<String> = world
        .scenario()
        .cameras
        .iter()
        .zip(&p.frames)
        .map(|(c, n)| format!("{} {n}", c.name()))
        .collect();
    format!(
        "{when} | stylus {} | commands {} ({} refused) | frames {} | tracker {}",
        p.stylus,
        p.commands.0,
        p.commands.1,
        frames.join(", "),
        p.tracker_frames
    )
}

fn serve(a: &ServeCli) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        a.lead.is_finite() && (0.0..=600.0).contains(&a.lead),
        "--lead {}: must be 0 to 600 s",
        a.lead
    );
    let world = Arc::new(
        World::load(&a.at.scenario, Duration::from_secs_f64(a.lead))
            .with_context(|| format!("scenario {}", a.at.scenario.display()))?,
    );
    let addr = a.at.addresses();
    let stop = StopSignal::new();
    ctr_record::signals::install(&stop)?;
    eprintln!(
        "ctr-bench serve: {} | stylus and motor node on DDS domain {} (this host) | tracker on \
         {} | cameras {} | Ctrl-C to stop",
        world.scenario().name,
        addr.domain,
        addr.ndi_link.display(),
        (0..world.cameras().len())
            .map(|i| format!("http://{}/", addr.camera(i)))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let terminal = std::io::stderr().is_terminal();
    let mut last = std::time::Instant::now();
    ctr_bench_serve::serve(&world, &addr, &stop, a.exit_at_end, |p| {
        if a.quiet {
            return;
        }
        if terminal {
            eprint!("\r\x1b[2K{}", status_line(&world, p));
        } else if last.elapsed() >= Duration::from_secs(5) {
            last = std::time::Instant::now();
            eprintln!("{}", status_line(&world, p));
        }
    })?;
    if terminal && !a.quiet {
        eprintln!();
    }
    let (ok, refused) = world.command_counts();
    eprintln!("served: {ok} joint commands applied, {refused} refused");
    Ok(ExitCode::SUCCESS)
}

fn files(a: &FilesCli) -> anyhow::Result<ExitCode> {
    let world = World::load(&a.at.scenario, Duration::ZERO)
        .with_context(|| format!("scenario {}", a.at.scenario.display()))?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    for (name, text) in rehearsal::files(&world, &a.at.scenario, &a.at.addresses()) {
        let path = a.out.join(&name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Serve(a) => serve(&a),
        Command::RehearsalFiles(a) => files(&a),
    }
}

fn main() -> ExitCode {
    ctr_cli_support::main::<Cli>("ctr-bench", run)
}
