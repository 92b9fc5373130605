//! A camera's intrinsics from the ROS `camera_info` YAML that `camera_calibration` writes and
//! `camera_calibration_parsers` reads (`image_width`, `image_height`, `camera_name`,
//! `camera_matrix`, `distortion_model`, `distortion_coefficients`, `rectification_matrix`,
//! `projection_matrix`, each matrix as `rows`, `cols` and a flow list `data: [...]`). Only that
//! subset of YAML is read: `key: value` lines, one level of nesting by indentation, flow lists
//! that may span lines, `#` comments. Errors name the key and the line.

use ctr_formats::msgs::{CameraInfo, Header};

/// What is wrong with a camera_info file: the key (and line) and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct IntrinsicsError {
    /// The key (`camera_matrix.data`), or `line N` where the text does not parse.
    pub key: String,
    /// Why.
    pub reason: String,
}

fn err(key: impl Into<String>, reason: impl Into<String>) -> IntrinsicsError {
    IntrinsicsError {
        key: key.into(),
        reason: reason.into(),
    }
}

/// `key` (with its parent's `parent.` in front) and its value text, with the line it began on.
fn entries(text: &str) -> Result<Vec<(String, String, usize)>, IntrinsicsError> {
    let mut out: Vec<(String, String, usize)> = Vec::new();
    let mut parent: Option<String> = None;
    let mut open: Option<usize> = None; // index of an entry whose flow list is still open
    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        let line = raw.split('#').next().unwrap_or("");
        if line.trim().is_empty() || line.trim() == "---" {
            continue;
        }
        if let Some(i) = open {
            // A continuation holds numbers only; a key means the list was never closed.
            if line.contains(':') {
                return Err(err(
                    &out[i].0,
                    format!("the list opened on line {} is not closed", out[i].2),
                ));
            }
            out[i].1.push(' ');
            out[i].1.push_str(line.trim());
            if line.contains(']') {
                open = None;
            }
            continue;
        }
        let indented = line.starts_with(' ') || line.starts_with('\t');
        let Some((key, value)) = line.split_once(':') else {
            return Err(err(
                format!("line {line_no}"),
                format!("expected key: value, got {:?}", line.trim()),
            ));
        };
        let key = key.trim().to_owned();
        let value = value.trim().to_owned();
        let full = match (&parent, indented) {
            (Some(p), true) => format!("{p}.{key}"),
            (None, true) => {
                return Err(err(
                    format!("line {line_no}"),
                    format!("{key:?} is indented under nothing"),
                ));
            }
            (_, false) => {
                parent = value.is_empty().then(|| key.clone());
                key
            }
        };
        if value.starts_with('[') && !value.contains(']') {
            open = Some(out.len());
        }
        out.push((full, value, line_no));
    }
    if let Some(i) = open {
        return Err(err(
            &out[i].0,
            format!("the list opened on line {} is not closed", out[i].2),
        ));
    }
    Ok(out)
}

/// Reads a camera_info YAML text into a `CameraInfo` (header left for the caller to stamp).
///
/// # Errors
///
/// A line that does not parse, a missing or malformed key, a matrix whose `data` does not hold
/// `rows` x `cols` numbers or is not the size ROS gives it.
pub fn parse_camera_info(text: &str) -> Result<CameraInfo, IntrinsicsError> {
    let entries = entries(text)?;
    let get = |key: &str| {
        entries
            .iter()
            .find(|(k, _, _)| k == key)
            .map(|(_, v, _)| v.as_str())
    };
    let number = |key: &str| -> Result<u32, IntrinsicsError> {
        let v = get(key).ok_or_else(|| err(key, "is missing"))?;
        v.parse()
            .map_err(|_| err(key, format!("{v:?} is not a whole number")))
    };
    let matrix =
        |name: &str, rows: usize, cols: usize| -> Result<Option<Vec<f64>>, IntrinsicsError> {
            let Some(data) = get(&format!("{name}.data")) else {
                return match get(name) {
                    Some(_) => Err(err(format!("{name}.data"), "is missing")),
                    None => Ok(None),
                };
            };
            let key = format!("{name}.data");
            let inner = data
                .trim()
                .strip_prefix('[')
                .and_then(|d| d.strip_suffix(']'))
                .ok_or_else(|| err(&key, "must be a list [..]"))?;
            let values: Vec<f64> = inner
                .split(',')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(|s| {
                    s.parse::<f64>()
                        .map_err(|_| err(&key, format!("{s:?} is not a number")))
                })
                .collect::<Result<_, _>>()?;
            for (dim, want) in [("rows", rows), ("cols", cols)] {
                if let Some(v) = get(&format!("{name}.{dim}")) {
                    if v.parse::<usize>().ok() != Some(want) && want != 0 {
                        return Err(err(format!("{name}.{dim}"), format!("{v}: must be {want}")));
                    }
                }
            }
            let declared: Option<usize> =
                match (get(&format!("{name}.rows")), get(&format!("{name}.cols"))) {
                    (Some(r), Some(c)) => r
                        .parse::<usize>()
                        .ok()
                        .zip(c.parse::<usize>().ok())
                        .map(|(r, c)| r * c),
                    _ => None,
                };
            if let Some(n) = declared {
                if n != values.len() {
                    return Err(err(
                        &key,
                        format!("holds {} numbers, rows x cols is {n}", values.len()),
                    ));
                }
            }
            if rows * cols != 0 && values.len() != rows * cols {
                return Err(err(
                    &key,
                    format!("holds {} numbers, not {}", values.len(), rows * cols),
                ));
            }
            if values.iter().any(|v| !v.is_finite()) {
                return Err(err(&key, "holds a number that is not finite"));
            }
            Ok(Some(values))
        };
    let k = matrix("camera_matrix", 3, 3)?.ok_or_else(|| err("camera_matrix", "is missing"))?;
    let d = matrix("distortion_coefficients", 0, 0)?.unwrap_or_default();
    let r = matrix("rectification_matrix", 3, 3)?
        .unwrap_or_else(|| vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    // Without a projection matrix: K with a zero fourth column (a monocular camera).
    let p = match matrix("projection_matrix", 3, 4)? {
        Some(p) => p,
        None => vec![
            k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0,
        ],
    };
    let mut info = CameraInfo {
        header: Header::default(),
        width: number("image_width")?,
        height: number("image_height")?,
        distortion_model: get("distortion_model")
            .unwrap_or("plumb_bob")
            .trim_matches('"')
            .to_owned(),
        d,
        ..CameraInfo::default()
    };
    info.k.copy_from_slice(&k);
    info.r.copy_from_slice(&r);
    info.p.copy_from_slice(&p);
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// As `camera_calibration` writes it.
    const YAML: &str = "image_width: 1920
image_height: 1080
camera_name: cam_yz
camera_matrix:
  rows: 3
  cols: 3
  data: [1400.5, 0, 960.25, 0, 1401.0, 540.5,
         0, 0, 1]   # wrapped
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.01, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [1390, 0, 955, 0, 0, 1395, 538, 0, 0, 0, 1, 0]
";

    #[test]
    fn a_calibration_file_reads_into_camera_info() {
        let c = parse_camera_info(YAML).unwrap();
        assert_eq!((c.width, c.height), (1920, 1080));
        assert_eq!(
            c.k,
            [1400.5, 0.0, 960.25, 0.0, 1401.0, 540.5, 0.0, 0.0, 1.0]
        );
        assert_eq!(c.d, [-0.1, 0.01, 0.0, 0.0, 0.0]);
        assert_eq!(c.p[0], 1390.0);
        assert_eq!(c.p[6], 538.0);
        assert_eq!(c.distortion_model, "plumb_bob");
        // The projection defaults to K.
        let no_p = YAML.split("projection_matrix").next().unwrap();
        let c = parse_camera_info(no_p).unwrap();
        assert_eq!(
            (c.p[0], c.p[2], c.p[3], c.p[10]),
            (1400.5, 960.25, 0.0, 1.0)
        );
    }

    #[test]
    fn mistakes_are_named() {
        let e = parse_camera_info(&YAML.replace("540.5,", "540.5, x,")).unwrap_err();
        assert_eq!(e.key, "camera_matrix.data");
        let e = parse_camera_info(&YAML.replace("0, 0, 1]   # wrapped", "0, 0]")).unwrap_err();
        assert!(e.reason.contains("holds 8 numbers"), "{e}");
        let e = parse_camera_info(&YAML.replace("image_width: 1920\n", "")).unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.reason.as_str()),
            ("image_width", "is missing")
        );
        let e = parse_camera_info("image_width 1920\n").unwrap_err();
        assert_eq!(e.key, "line 1");
        let e = parse_camera_info(&YAML.replace("0, 0, 1]   # wrapped", "0, 0, 1")).unwrap_err();
        assert!(e.reason.contains("not closed"), "{e}");
    }
}
