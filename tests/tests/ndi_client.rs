//! The fake NDI Aurora (`record/tests/ndi_fake.rs`, written from the protocol's documentation)
//! against an independent client: PlusToolkit's ndicapi from PyPI (`tests/py/ndicapi_client.py`,
//! the sequence scikit-surgerynditracker runs for an Aurora) on a pseudo-terminal: its probe
//! (INIT, then GETINFO, which the fake refuses, then VER:0), COMM, the handles, BX and TX. The recorder
//! and the fake were written together, so agreeing with each other proves little; a client
//! written by other people accepting the fake (probe with its break and RESET, COMM, handles,
//! VER, BX and TX frames, CRCs) is what says the fake speaks the protocol. What ndicapi reads
//! must equal what the fake sent.

use std::sync::atomic::Ordering;

use ctr_tests::python::script_command;
use serde_json::Value;

use crate::ndi_fake::{FakeAurora, serve_on_pty};

/// What the fake sent: poses by (handle, frame), and its command log.
type Sent = (
    std::collections::BTreeMap<(u8, u32), crate::ndi_fake::FakePose>,
    Vec<String>,
);

fn run_client(fake: FakeAurora, mode: &str, polls: usize) -> (Value, Sent) {
    let mut client = script_command("ndicapi_client.py").unwrap_or_else(|e| panic!("{e}"));
    let (port, fake, stop, server) = serve_on_pty(fake);
    let out = client
        .arg(&port)
        .args([polls.to_string(), mode.to_owned()])
        .output()
        .unwrap();
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "ndicapi_client.py: {text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text}"));
    let fake = fake.lock().unwrap();
    (report, (fake.reported.clone(), fake.log.clone()))
}

fn check(fake: FakeAurora, mode: &str) {
    let (r, (reported, log)) = run_client(fake, mode, 20);
    assert_eq!(r["errors"], Value::Array(vec![]), "{r}");
    assert_eq!(r["probe"], 0, "ndiProbe: {r}");
    assert!(r["ver"].as_str().unwrap().contains("FAKE-0001"), "{r}");
    assert_eq!(r["handles"], serde_json::json!([0x0A, 0x0B]));
    let polls = r["polls"].as_array().unwrap();
    assert_eq!(polls.len(), 20);
    let mut compared = 0;
    for poll in polls {
        for h in poll.as_array().unwrap() {
            let handle = u8::try_from(h["handle"].as_u64().unwrap()).unwrap();
            let frame = u32::try_from(h["frame"].as_u64().unwrap()).unwrap();
            let sent = reported[&(handle, frame)];
            let t: Vec<f64> = h["transform"]
                .as_array()
                .unwrap_or_else(|| panic!("{h}"))
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            // BX carries float32; TX carries q to 4 decimals, mm to 2.
            let (tq, tp) = if mode == "BX" {
                (1e-6, 1e-4)
            } else {
                (1e-4, 1e-2)
            };
            for (got, want) in t[..4].iter().zip(sent.q_wxyz) {
                assert!((got - f64::from(want)).abs() <= tq, "{h} vs {sent:?}");
            }
            for (got, want) in t[4..7].iter().zip(sent.position_mm) {
                assert!((got - f64::from(want)).abs() <= tp, "{h} vs {sent:?}");
            }
            compared += 1;
        }
    }
    assert_eq!(compared, 40);
    assert_eq!(log.last().map(String::as_str), Some("TSTOP:"));
}

#[test]
fn ndicapi_reads_the_fakes_binary_frames_as_sent() {
    let _cpu = ctr_tests::shared_cpu();
    // At its power-on rate: a pseudo-terminal carries no break, so ndicapi's probe path for a
    // tracker left at another rate (break, RESET) is not exercised here.
    check(FakeAurora::new("AURORA Rev 009"), "BX");
}

#[test]
fn ndicapi_reads_the_fakes_text_frames_as_sent() {
    let _cpu = ctr_tests::shared_cpu();
    check(FakeAurora::new("AURORA Rev 008"), "TX");
}
