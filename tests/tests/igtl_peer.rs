//! The OpenIGTLink reader (`ctr_record::igtl`) on messages packed by an independent
//! implementation, pyigtl (PyPI; the SlicerIGT project's): TRANSFORM in header versions 1 and
//! 2 (with metadata) and IMAGE (uint8 2D, big-endian int16 3D), every CRC-64 checked and every
//! value as packed.

use ctr_record::igtl::{Content, IgtlReader};
use ctr_tests::python::run_script;
use ctr_tests::scratch_dir;
use serde_json::Value;

#[test]
fn pyigtl_messages_read_as_they_were_packed() {
    let _cpu = ctr_tests::shared_cpu();
    let dir = scratch_dir("igtl_peer");
    let bin = dir.join("messages.bin");
    let out = run_script("igtl_vectors.py", &[bin.as_os_str()]).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let expected: Value = serde_json::from_slice(&out.stdout).unwrap();
    let expected = expected.as_array().unwrap();
    let bytes = std::fs::read(&bin).unwrap();
    let mut reader = IgtlReader::new(64 << 20);
    let mut messages = Vec::new();
    // In odd pieces, as a socket delivers them.
    for piece in bytes.chunks(97) {
        reader.push(piece);
        while let Some(m) = reader.next_message() {
            messages.push(m.unwrap());
        }
    }
    assert_eq!(messages.len(), expected.len());
    for (m, e) in messages.iter().zip(expected) {
        assert_eq!(m.header.type_name, e["type"]);
        assert_eq!(m.header.device_name, e["device"]);
        assert_eq!(u64::from(m.header.version), e["version"].as_u64().unwrap());
        let stamp_s = m.header.timestamp_nanos.unwrap() as f64 * 1e-9;
        assert!(
            (stamp_s - e["timestamp"].as_f64().unwrap()).abs() < 1e-6,
            "{e}"
        );
        match &m.content {
            Content::Transform(t) => {
                let rows = e["matrix"].as_array().unwrap();
                for (r, row) in rows.iter().enumerate() {
                    for (c, v) in row.as_array().unwrap().iter().enumerate() {
                        // Column by column: R11 R21 R31 R12 ... TX TY TZ.
                        let got = f64::from(t[c * 3 + r]);
                        assert_eq!(got, v.as_f64().unwrap(), "({r}, {c}) of {e}");
                    }
                }
                let meta: Vec<(String, String)> = e["metadata"]
                    .as_object()
                    .unwrap()
                    .iter()
                    .map(|(k, v)| (k.clone(), v.as_str().unwrap().to_owned()))
                    .collect();
                let mut got = m.metadata.clone();
                got.sort();
                assert_eq!(got, meta);
            }
            Content::Image(img) => {
                let shape: Vec<u64> = e["shape"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_u64().unwrap())
                    .collect();
                // The message's size is (i, j, k). pyigtl packs numpy's (k, j, i) as (i, j, k),
                // and a 2D (rows, cols) as (1, cols, rows): the same pixel order, a quirk of
                // its own (PLUS sends a 2D frame as (cols, rows, 1)).
                let want_size = match shape.as_slice() {
                    [k, j, i] => vec![*i, *j, *k],
                    [rows, cols] => vec![1, *cols, *rows],
                    other => panic!("shape {other:?}"),
                };
                let size: Vec<u64> = img.size.iter().map(|&s| u64::from(s)).collect();
                assert_eq!(size, want_size, "{e}");
                let pixels: Vec<i64> = match img.scalar_type {
                    3 => img.pixels.iter().map(|&p| i64::from(p)).collect(),
                    4 => img
                        .pixels
                        .chunks(2)
                        .map(|b| {
                            let v = if img.big_endian {
                                i16::from_be_bytes([b[0], b[1]])
                            } else {
                                i16::from_le_bytes([b[0], b[1]])
                            };
                            i64::from(v)
                        })
                        .collect(),
                    other => panic!("scalar type {other}"),
                };
                let want: Vec<i64> = e["pixels"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_i64().unwrap())
                    .collect();
                assert_eq!(pixels, want, "{e}");
            }
            other => panic!("{other:?}"),
        }
    }
}
