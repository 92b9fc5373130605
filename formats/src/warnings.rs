//! [`Warnings`]: what a stage noticed and read around instead of failing (a damaged chunk
//! skipped, a scenario ignored, an input that is not a run, an override that matched nothing).
//! The libraries collect them; the binaries print each on stderr as `warning: <text>`, and the
//! replay's metadata and the report's pages list them, so nothing read around goes unsaid.

use std::fmt;

/// One warning: what it is about (a file, a flag, a topic; may be empty) and what happened.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Warning {
    /// What the warning is about, e.g. a file name; empty when it speaks for itself.
    pub subject: String,
    /// What happened and what was done instead.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.subject.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "{}: {}", self.subject, self.message)
        }
    }
}

/// The warnings of one run of a stage, in the order they were noticed.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(transparent)]
pub struct Warnings(Vec<Warning>);

impl Warnings {
    /// No warnings.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a warning about `subject` (empty for none).
    pub fn push(&mut self, subject: impl Into<String>, message: impl Into<String>) {
        self.0.push(Warning {
            subject: subject.into(),
            message: message.into(),
        });
    }

    /// Adds a warning that speaks for itself.
    pub fn note(&mut self, message: impl Into<String>) {
        self.push(String::new(), message);
    }

    /// Adds every warning of `other`.
    pub fn extend(&mut self, other: Warnings) {
        self.0.extend(other.0);
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// The warnings in order.
    pub fn iter(&self) -> std::slice::Iter<'_, Warning> {
        self.0.iter()
    }

    /// Each warning as one line of text (`subject: message`).
    pub fn lines(&self) -> Vec<String> {
        self.0.iter().map(ToString::to_string).collect()
    }
}

impl<'a> IntoIterator for &'a Warnings {
    type Item = &'a Warning;
    type IntoIter = std::slice::Iter<'a, Warning>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warnings_print_with_their_subject() {
        let mut w = Warnings::new();
        w.push("a.mcap", "chunk 3 skipped");
        w.note("no replay among the inputs");
        assert_eq!(w.len(), 2);
        assert_eq!(
            w.lines(),
            ["a.mcap: chunk 3 skipped", "no replay among the inputs"]
        );
        assert_eq!(
            serde_json::to_string(&w).unwrap_or_default(),
            r#"[{"subject":"a.mcap","message":"chunk 3 skipped"},{"subject":"","message":"no replay among the inputs"}]"#
        );
    }
}
