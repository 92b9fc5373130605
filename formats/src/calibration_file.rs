//! A camera's calibration as a small TOML file: what `ctr-analyze calibrate --save DIR` writes
//! and `ctr-record session` reads (`calibration = "cam_yz.calibration.toml"` in `LAB.toml`) to
//! write `/<camera>/calibration`, so that the report and the replay's renderer project through
//! it:
//!
//! ```toml
//! width = 1280          # the image size the projection is for (px)
//! height = 720
//! # Row-major 3x4: [u v w]^T = P [x y z 1]^T, robot frame in metres to pixels (u/w, v/w).
//! projection = [[1.0, 0.0, 0.0, 640.0], [0.0, 1.0, 0.0, 360.0], [0.0, 0.0, 0.0, 1.0]]
//! reprojection_rms_px = 0.4   # optional: how well it fitted
//! ```
//!
//! `projection` may also be one flat list of 12 numbers. The message's `source` is
//! `configured`. Errors name the key.

use crate::msgs::{CameraCalibration, Header};
use toml::Value;

/// A value as it would be written, for errors (strings quoted, tables and arrays by kind).
fn shown(v: &Value) -> String {
    match v {
        Value::Integer(n) => n.to_string(),
        Value::Float(x) => x.to_string(),
        Value::Boolean(b) => b.to_string(),
        Value::String(s) => format!("{s:?}"),
        other => format!("a {}", other.type_str()),
    }
}

/// Parses a calibration file's text; `camera` names the message's camera.
///
/// # Errors
///
/// What is wrong, with the key: not TOML, a missing or unknown key, a projection that is not
/// 3x4 finite numbers or cannot project (a zero last row), a size of 0.
pub fn parse_calibration(text: &str, camera: &str) -> Result<CameraCalibration, String> {
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| e.to_string())?;
    for key in table.keys() {
        if !["width", "height", "projection", "reprojection_rms_px"].contains(&key.as_str()) {
            return Err(format!(
                "{key}: unknown key (width, height, projection, reprojection_rms_px)"
            ));
        }
    }
    let size = |key: &str| -> Result<u32, String> {
        match table.get(key) {
            Some(Value::Integer(n)) if (1..=65535).contains(n) => Ok(*n as u32),
            Some(v) => Err(format!(
                "{key}: {} is not a size in px (1 to 65535)",
                shown(v)
            )),
            None => Err(format!("{key}: missing")),
        }
    };
    let number = |v: &Value| match v {
        Value::Float(x) if x.is_finite() => Some(*x),
        Value::Integer(n) => Some(*n as f64),
        _ => None,
    };
    let Some(Value::Array(rows)) = table.get("projection") else {
        return Err("projection: missing (3 rows of 4 numbers)".into());
    };
    let flat: Vec<&Value> = if rows.iter().all(|r| r.is_array()) {
        if rows.len() != 3
            || rows
                .iter()
                .any(|r| r.as_array().is_some_and(|r| r.len() != 4))
        {
            return Err("projection: must be 3 rows of 4 numbers".into());
        }
        rows.iter()
            .flat_map(|r| r.as_array().into_iter().flatten())
            .collect()
    } else {
        rows.iter().collect()
    };
    if flat.len() != 12 {
        return Err(format!(
            "projection: {} numbers; must be 12 (3x4, row-major)",
            flat.len()
        ));
    }
    let mut projection = [0.0; 12];
    for (k, v) in flat.into_iter().enumerate() {
        projection[k] = number(v).ok_or_else(|| {
            format!(
                "projection: entry {} ({}) is not a finite number",
                k + 1,
                shown(v)
            )
        })?;
    }
    if projection[8..11].iter().all(|&x| x == 0.0) {
        return Err(
            "projection: the third row's first three entries are 0, so it has no depth \
                    (is it a camera matrix?)"
                .into(),
        );
    }
    let reprojection_rms = match table.get("reprojection_rms_px") {
        None => 0.0,
        Some(v) => number(v).filter(|x| *x >= 0.0).ok_or_else(|| {
            format!(
                "reprojection_rms_px: {} is not a number of px >= 0",
                shown(v)
            )
        })?,
    };
    Ok(CameraCalibration {
        header: Header::new(0, "robot"),
        camera: camera.to_owned(),
        width: size("width")?,
        height: size("height")?,
        projection,
        source: "configured".into(),
        reprojection_rms,
    })
}

/// The file [`parse_calibration`] reads, for `calibration`.
pub fn calibration_file_text(calibration: &CameraCalibration, note: &str) -> String {
    let p = &calibration.projection;
    let row = |r: usize| {
        let v: Vec<String> = p[4 * r..4 * r + 4]
            .iter()
            .map(|x| format!("{x:?}"))
            .collect();
        format!("[{}]", v.join(", "))
    };
    format!(
        "# {note}\n# Row-major 3x4 projection: [u v w]^T = P [x y z 1]^T, robot frame (m) to px.\n\
         width = {}\nheight = {}\nprojection = [\n    {},\n    {},\n    {},\n]\n\
         reprojection_rms_px = {:?}\n",
        calibration.width,
        calibration.height,
        row(0),
        row(1),
        row(2),
        calibration.reprojection_rms
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_file_reads_back_equal() {
        let c = CameraCalibration {
            header: Header::new(0, "robot"),
            camera: "cam_yz".into(),
            width: 1280,
            height: 720,
            projection: [
                1.0, -2.5, 3.0, 640.0, 0.1, 0.2, 0.3, 360.0, 1e-3, 0.0, 2.0, 1.0,
            ],
            source: "configured".into(),
            reprojection_rms: 0.25,
        };
        let text = calibration_file_text(&c, "test");
        assert_eq!(parse_calibration(&text, "cam_yz").unwrap(), c);
        let flat = "width = 1280\nheight = 720\nprojection = [1, -2.5, 3, 640, 0.1, 0.2, 0.3, \
                    360, 0.001, 0, 2, 1]\nreprojection_rms_px = 0.25\n";
        assert_eq!(parse_calibration(flat, "cam_yz").unwrap(), c);
    }

    #[test]
    fn errors_name_the_key() {
        let ok = "width = 10\nheight = 10\nprojection = [[1,0,0,0],[0,1,0,0],[0,0,1,0]]\n";
        assert!(parse_calibration(ok, "c").is_ok());
        for (text, key) in [
            (ok.replace("width = 10", "width = 0"), "width"),
            (ok.replace("height = 10\n", ""), "height"),
            (ok.replace("[0,0,1,0]", "[0,0,0,1]"), "projection"),
            (ok.replace("[0,1,0,0],", ""), "projection"),
            (ok.replace("[1,0,0,0]", "[1,0,0,\"x\"]"), "projection"),
            (format!("{ok}rms = 1\n"), "rms"),
            ("width = [".into(), "width"),
        ] {
            let e = parse_calibration(&text, "c").unwrap_err();
            assert!(e.contains(key), "{text}: {e}");
        }
    }
}
