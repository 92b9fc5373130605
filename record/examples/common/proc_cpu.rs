//! CPU time of a child process and its threads, from `/proc` (for the figure examples).

use std::process::{Child, Command};
use std::time::Duration;

/// User + system CPU ticks of process `pid` (all threads), if it is still there.
fn cpu_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    // utime and stime are fields 14 and 15 of the whole line: 11 and 12 after the name.
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}

/// Each thread of process `pid`: its id, name and user + system CPU ticks.
fn thread_ticks(pid: u32) -> Vec<(String, String, u64)> {
    let Ok(dir) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return Vec::new();
    };
    dir.flatten()
        .filter_map(|t| {
            let stat = std::fs::read_to_string(t.path().join("stat")).ok()?;
            let name = stat[stat.find('(')? + 1..stat.rfind(')')?].to_owned();
            let f: Vec<&str> = stat[stat.rfind(')')? + 2..].split(' ').collect();
            let ticks = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
            Some((t.file_name().to_string_lossy().into_owned(), name, ticks))
        })
        .collect()
}

fn clock_ticks_per_second() -> f64 {
    let out = Command::new("getconf").arg("CLK_TCK").output();
    out.ok()
        .and_then(|o| String::from_utf8_lossy(&o.stdout).trim().parse().ok())
        .unwrap_or(100.0)
}

/// Waits for `child`, reading its CPU time until it exits (the last reading is within 50 ms
/// of its end): its CPU seconds and, per thread, name and CPU seconds (most first).
pub fn cpu_until_exit(child: &mut Child) -> (f64, Vec<(String, f64)>) {
    let pid = child.id();
    let mut ticks = 0;
    // Per thread id: name and the most ticks seen (threads end before the process).
    let mut threads: std::collections::BTreeMap<String, (String, u64)> = Default::default();
    while child.try_wait().ok().flatten().is_none() {
        if let Some(t) = cpu_ticks(pid) {
            ticks = t;
            for (tid, name, t) in thread_ticks(pid) {
                let e = threads.entry(tid).or_insert((name, 0));
                e.1 = e.1.max(t);
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let hz = clock_ticks_per_second();
    let mut per_thread: Vec<(String, f64)> = threads
        .into_values()
        .filter(|(_, t)| *t > 0)
        .map(|(n, t)| (n, t as f64 / hz))
        .collect();
    per_thread.sort_by(|a, b| b.1.total_cmp(&a.1));
    (ticks as f64 / hz, per_thread)
}
