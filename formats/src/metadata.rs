//! The MCAP metadata records of a session file: `session` ([`SessionMetadata`]: who, what,
//! which controller and tube set, the clock) and `recording_stats` ([`RecordingStats`]:
//! messages and drops per topic), with their conversion to and from string maps.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{FormatsError, Result};

/// The metadata record name of [`SessionMetadata`].
pub const SESSION_METADATA: &str = "session";
/// The metadata record name of [`RecordingStats`].
pub const RECORDING_STATS: &str = "recording_stats";

/// `clock` of a session timed by the wall clock (real devices).
pub const CLOCK_WALL: &str = "wall";
/// `clock` of a session timed by the simulated bench's clock.
pub const CLOCK_SIMULATED: &str = "simulated";

/// The `session` metadata record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionMetadata {
    /// Unique session id.
    pub session_id: String,
    /// Who operated.
    pub operator: String,
    /// Which phantom (anatomy model) was used.
    pub phantom: String,
    /// The target within the phantom.
    pub target: String,
    /// Controller key (`qp-shape`, `qp-tip`, `dls`).
    pub controller: String,
    /// The controller settings (TOML text).
    pub controller_settings: String,
    /// The tube set (TOML text).
    pub tube_set: String,
    /// The recording software's version.
    pub software_version: String,
    /// Session start (ns since the epoch of `clock`).
    pub start_time_nanos: u64,
    /// The clock of every time in the file: [`CLOCK_WALL`] or [`CLOCK_SIMULATED`].
    pub clock: String,
    /// The simulated scenario (TOML text, empty for real devices).
    pub scenario: String,
    /// Stylus-to-tip motion scale in x and y (m per m).
    pub stylus_scale_xy: f64,
    /// Stylus-to-tip motion scale in z (m per m).
    pub stylus_scale_z: f64,
}

impl Default for SessionMetadata {
    /// Empty texts, the wall clock, unit stylus scales.
    fn default() -> Self {
        Self {
            session_id: String::new(),
            operator: String::new(),
            phantom: String::new(),
            target: String::new(),
            controller: String::new(),
            controller_settings: String::new(),
            tube_set: String::new(),
            software_version: String::new(),
            start_time_nanos: 0,
            clock: CLOCK_WALL.to_owned(),
            scenario: String::new(),
            stylus_scale_xy: 1.0,
            stylus_scale_z: 1.0,
        }
    }
}

fn bad(name: &str, field: &str, reason: impl Into<String>) -> FormatsError {
    FormatsError::BadMetadata {
        name: name.into(),
        field: field.into(),
        reason: reason.into(),
    }
}

fn get<'a>(entries: &'a BTreeMap<String, String>, name: &str, field: &str) -> Result<&'a str> {
    entries
        .get(field)
        .map(String::as_str)
        .ok_or_else(|| bad(name, field, "missing"))
}

fn parse<T: FromStr>(entries: &BTreeMap<String, String>, name: &str, field: &str) -> Result<T>
where
    T::Err: fmt::Display,
{
    let text = get(entries, name, field)?;
    text.parse()
        .map_err(|e| bad(name, field, format!("{text:?}: {e}")))
}

impl SessionMetadata {
    /// The entries of the metadata record.
    pub fn to_entries(&self) -> BTreeMap<String, String> {
        let text = [
            ("session_id", &self.session_id),
            ("operator", &self.operator),
            ("phantom", &self.phantom),
            ("target", &self.target),
            ("controller", &self.controller),
            ("controller_settings", &self.controller_settings),
            ("tube_set", &self.tube_set),
            ("software_version", &self.software_version),
            ("clock", &self.clock),
            ("scenario", &self.scenario),
        ];
        let mut out: BTreeMap<String, String> = text
            .into_iter()
            .map(|(k, v)| (k.to_owned(), v.clone()))
            .collect();
        out.insert("start_time_nanos".into(), self.start_time_nanos.to_string());
        out.insert("stylus_scale_xy".into(), self.stylus_scale_xy.to_string());
        out.insert("stylus_scale_z".into(), self.stylus_scale_z.to_string());
        out
    }

    /// Reads the entries of a `session` record; unknown entries are ignored.
    pub fn from_entries(entries: &BTreeMap<String, String>) -> Result<Self> {
        let n = SESSION_METADATA;
        let s = |field: &str| get(entries, n, field).map(str::to_owned);
        let scale = |field: &str| -> Result<f64> {
            let v: f64 = parse(entries, n, field)?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(n, field, format!("{v} is not a finite scale")))
            }
        };
        Ok(Self {
            session_id: s("session_id")?,
            operator: s("operator")?,
            phantom: s("phantom")?,
            target: s("target")?,
            controller: s("controller")?,
            controller_settings: s("controller_settings")?,
            tube_set: s("tube_set")?,
            software_version: s("software_version")?,
            start_time_nanos: parse(entries, n, "start_time_nanos")?,
            clock: match get(entries, n, "clock")? {
                c @ (CLOCK_WALL | CLOCK_SIMULATED) => c.to_owned(),
                other => {
                    return Err(bad(
                        n,
                        "clock",
                        format!("{other:?} is not {CLOCK_WALL} or {CLOCK_SIMULATED}"),
                    ));
                }
            },
            scenario: entries.get("scenario").cloned().unwrap_or_default(),
            stylus_scale_xy: scale("stylus_scale_xy")?,
            stylus_scale_z: scale("stylus_scale_z")?,
        })
    }
}

/// Messages and drops of one topic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TopicCounts {
    /// Messages written.
    pub messages: u64,
    /// Messages dropped (queue full, device late).
    pub dropped: u64,
}

/// The `recording_stats` metadata record: `<topic>.messages`, `<topic>.dropped`,
/// `dropped_total`, and `faults.<source>.<kind>` for what a device sent that was not data (a
/// bad CRC, a timeout, a sample that does not decode), counted and never written.
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RecordingStats {
    /// Counts per topic.
    pub per_topic: BTreeMap<String, TopicCounts>,
    /// Faults by `<source>.<kind>` (`aurora.bad_crc`).
    #[serde(default)]
    pub faults: BTreeMap<String, u64>,
}

impl RecordingStats {
    /// Sets the counts of `topic`.
    pub fn record(&mut self, topic: &str, messages: u64, dropped: u64) {
        self.per_topic
            .insert(topic.to_owned(), TopicCounts { messages, dropped });
    }

    /// Drops over all topics.
    pub fn dropped_total(&self) -> u64 {
        self.per_topic.values().map(|c| c.dropped).sum()
    }

    /// The entries of the metadata record.
    pub fn to_entries(&self) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        for (topic, c) in &self.per_topic {
            out.insert(format!("{topic}.messages"), c.messages.to_string());
            out.insert(format!("{topic}.dropped"), c.dropped.to_string());
        }
        out.insert("dropped_total".into(), self.dropped_total().to_string());
        for (key, n) in &self.faults {
            out.insert(format!("faults.{key}"), n.to_string());
        }
        out
    }

    /// Reads the entries of a `recording_stats` record; `dropped_total` must match.
    pub fn from_entries(entries: &BTreeMap<String, String>) -> Result<Self> {
        let n = RECORDING_STATS;
        let mut stats = Self::default();
        for (key, value) in entries {
            if let Some(fault) = key.strip_prefix("faults.") {
                if !fault.contains('.') {
                    return Err(bad(n, key, "expected faults.<source>.<kind>"));
                }
                let count: u64 = value
                    .parse()
                    .map_err(|e| bad(n, key, format!("{value:?}: {e}")))?;
                stats.faults.insert(fault.to_owned(), count);
                continue;
            }
            let (topic, field) = match key.rsplit_once('.') {
                Some((t, f @ ("messages" | "dropped"))) if !t.is_empty() => (t, f),
                _ if key == "dropped_total" => continue,
                _ => {
                    return Err(bad(
                        n,
                        key,
                        "expected <topic>.messages, <topic>.dropped or dropped_total",
                    ));
                }
            };
            let count: u64 = value
                .parse()
                .map_err(|e| bad(n, key, format!("{value:?}: {e}")))?;
            let entry = stats.per_topic.entry(topic.to_owned()).or_default();
            if field == "messages" {
                entry.messages = count;
            } else {
                entry.dropped = count;
            }
        }
        let total: u64 = parse(entries, n, "dropped_total")?;
        if total != stats.dropped_total() {
            return Err(bad(
                n,
                "dropped_total",
                format!(
                    "{total} is not the sum of the per-topic drops ({})",
                    stats.dropped_total()
                ),
            ));
        }
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn session_metadata_round_trips_and_names_bad_fields() {
        let m = SessionMetadata {
            session_id: "s1".into(),
            controller: "qp-shape".into(),
            tube_set: "[[tube]]\nlength = 0.1\n".into(),
            start_time_nanos: 1_700_000_000_123_456_789,
            clock: CLOCK_SIMULATED.into(),
            stylus_scale_xy: 0.25,
            stylus_scale_z: 1.0 / 3.0,
            ..Default::default()
        };
        let mut e = m.to_entries();
        assert_eq!(SessionMetadata::from_entries(&e).unwrap(), m);
        e.insert("clock".into(), "sundial".into());
        let err = SessionMetadata::from_entries(&e).unwrap_err().to_string();
        assert!(
            err.contains("\"clock\"") && err.contains("sundial"),
            "{err}"
        );
        e.remove("operator");
        let err = SessionMetadata::from_entries(&e).unwrap_err().to_string();
        assert!(err.contains("operator") && err.contains("missing"), "{err}");
    }

    #[test]
    fn recording_stats_round_trip_and_check_the_total() {
        let mut s = RecordingStats::default();
        s.per_topic.insert(
            "/phantom/state".into(),
            TopicCounts {
                messages: 1000,
                dropped: 2,
            },
        );
        s.per_topic.insert(
            "/cam_yz/image/compressed".into(),
            TopicCounts {
                messages: 30,
                dropped: 1,
            },
        );
        s.faults.insert("aurora.bad_crc".into(), 3);
        let mut e = s.to_entries();
        assert_eq!(e["dropped_total"], "3");
        assert_eq!(e["/phantom/state.messages"], "1000");
        assert_eq!(e["faults.aurora.bad_crc"], "3");
        assert_eq!(RecordingStats::from_entries(&e).unwrap(), s);
        let mut bad_fault = e.clone();
        bad_fault.insert("faults.aurora".into(), "1".into());
        assert!(RecordingStats::from_entries(&bad_fault).is_err());
        e.insert("dropped_total".into(), "4".into());
        assert!(
            RecordingStats::from_entries(&e)
                .unwrap_err()
                .to_string()
                .contains("dropped_total")
        );
    }
}
