//! The reference-reader harness itself: a ROS 2 MCAP written by `mcap-ros2-support` (with
//! custom types that carry constants) is read in full by `mcap`, `mcap-ros2-support` and
//! `rosbags`, and a damaged file is reported, not passed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ctr_tests::python::{assert_readers_decode_all, check_mcap, readers_problems, run_script};
use ctr_tests::scratch_dir;

/// Write `tests/py/write_sample_mcap.py`'s file into a fresh scratch dir.
fn sample_mcap(test: &str) -> PathBuf {
    let file = scratch_dir(test).join("sample.mcap");
    let out =
        run_script("write_sample_mcap.py", &[file.as_os_str()]).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        out.status.success(),
        "write_sample_mcap.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    file
}

#[test]
fn every_reader_reads_every_message_of_a_ros2_mcap() {
    let _cpu = ctr_tests::shared_cpu();
    let file = sample_mcap("python_readers_sample");
    let report = assert_readers_decode_all(&file);

    let counts: BTreeMap<&str, u64> =
        [("/chatter", 5), ("/em/tip", 7), ("/omni", 4), ("/image", 2)]
            .into_iter()
            .collect();
    for (topic, count) in &counts {
        assert_eq!(report["mcap"]["topics"][topic]["count"], *count, "{topic}");
        assert_eq!(report["ros2"][topic]["decoded"], *count, "{topic}");
        assert_eq!(report["rosbags"][topic]["deserialized"], *count, "{topic}");
    }
    assert_eq!(report["message_count"], 18);
    assert_eq!(report["mcap"]["statistics_message_count"], 18);

    // Custom types come from the schemas embedded in the file, in every reader.
    let em = &report["mcap"]["topics"]["/em/tip"];
    assert_eq!(em["schema"], "ctr_msgs/msg/EmSample");
    assert_eq!(em["schema_encoding"], "ros2msg");
    assert_eq!(em["message_encoding"], "cdr");
    assert_eq!(
        report["rosbags"]["/em/tip"]["msgtype"],
        "ctr_msgs/msg/EmSample"
    );
    assert_eq!(
        report["rosbags"]["/omni"]["msgtype"],
        "omni_msgs/msg/OmniState"
    );
    let sample = &report["ros2"]["/em/tip"]["sample"];
    assert_eq!(sample["sensor"], "tip");
    assert_eq!(sample["status"], 3);
    assert_eq!(sample["header"]["frame_id"], "em");
    assert_eq!(sample["pose"]["orientation"]["w"], 1.0);
    // Both decoders agree on the first message of each topic (compare stage), so this holds too.
    assert_eq!(report["rosbags"]["/em/tip"]["sample"], *sample);
    // uint8[] is summarised as its length.
    assert_eq!(report["ros2"]["/image"]["sample"]["data"]["bytes"], 200);

    let mcap = &report["mcap"];
    assert_eq!(mcap["profile"], "ros2");
    assert_eq!(mcap["crcs"]["summary_crc"], "ok");
    assert_eq!(mcap["crcs"]["chunks_without_crc"], 0);
    assert_eq!(mcap["metadata"]["session"]["robot"], "ctr-3tube");
    assert_eq!(mcap["attachments"], serde_json::json!(["calibration.json"]));
}

#[test]
fn a_truncated_file_is_reported_by_the_readers() {
    let _cpu = ctr_tests::shared_cpu();
    let file = sample_mcap("python_readers_truncated");
    let bytes = std::fs::read(&file).unwrap();
    let cut = file.with_file_name("truncated.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() - 40]).unwrap();
    assert_rejected(&cut);

    let junk = file.with_file_name("junk.mcap");
    std::fs::write(&junk, b"not an mcap file at all").unwrap();
    assert_rejected(&junk);
}

fn assert_rejected(file: &Path) {
    let report = check_mcap(file).unwrap_or_else(|e| panic!("{e}"));
    let errors = report["errors"].as_array().unwrap();
    assert!(
        errors.iter().any(|e| e["stage"] == "mcap")
            && errors.iter().any(|e| e["stage"] == "rosbags"),
        "{}: {report:#}",
        file.display()
    );
    assert!(!readers_problems(&report).is_empty());
}
