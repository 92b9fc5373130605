//! `ctr-record probe`: check a lab's devices before a session.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::bail;
use clap::Args;
use ctr_record::lab::LabConfig;
use ctr_record::probe::probe;

/// Arguments of `ctr-record probe`.
#[derive(Debug, Args)]
#[command(
    after_help = "Exit status: 0 when every configured source answered as configured, 1 \
when one did not, 2 on an error (a config that does not parse).\n\nROS 2 discovery is ROS 2's: \
multicast on the lab network, or this host only with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST."
)]
pub struct ProbeCli {
    /// The lab's session config: each of its sources is probed. Without it: the serial ports
    /// and the ROS 2 topics on the default domain (ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "LAB.toml")]
    config: Option<PathBuf>,
    /// How long to watch each ROS 2 domain for publishers (s); less once every configured
    /// topic is seen.
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    wait: f64,
}

/// Run `ctr-record probe`.
pub fn run(a: ProbeCli) -> anyhow::Result<ExitCode> {
    if !(a.wait.is_finite() && (0.0..=600.0).contains(&a.wait)) {
        bail!("--wait {}: must be 0 to 600 s", a.wait);
    }
    let config = a.config.as_deref().map(LabConfig::load).transpose()?;
    let report = probe(config.as_ref(), Duration::from_secs_f64(a.wait));
    println!("serial ports:");
    if report.serial_ports.is_empty() {
        println!("  none found (/dev/serial/by-id, /dev/ttyUSB*, /dev/ttyACM*)");
    }
    for p in &report.serial_ports {
        match &p.device {
            Some(d) => println!("  {} -> {}", p.path.display(), d.display()),
            None => println!("  {}", p.path.display()),
        }
    }
    for v in &report.verdicts {
        println!();
        let verdict = if v.ok { "ok" } else { "NOT READY" };
        println!("{}: {verdict}", v.source);
        for l in &v.lines {
            println!("  {l}");
        }
    }
    let ok = report.verdicts.iter().filter(|v| v.ok).count();
    println!();
    println!(
        "{ok} of {} source(s) answered as configured",
        report.verdicts.len()
    );
    Ok(if report.all_ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
