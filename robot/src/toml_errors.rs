//! Naming the key of a TOML deserialization error: the key path (e.g. `tube[2].kappa_per_mm`,
//! 1-based array index) found from the error's span in the parsed document, and toml's own
//! message trimmed. Shared by the tube-set files here and the bench's scenario files.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// toml's error text (with line, column and the offending line), trimmed.
pub fn toml_reason(err: &toml::de::Error) -> String {
    err.to_string().trim_end().to_owned()
}

/// The key path (e.g. `tube[2].kappa_per_mm`, 1-based index) of a deserialization error,
/// found from the error's span in the parsed document.
pub fn locate_error(document: &DeTable<'_>, err: &toml::de::Error) -> Option<String> {
    let span = err.span()?;
    let missing = err
        .message()
        .strip_prefix("missing field `")
        .and_then(|rest| rest.split('`').next());
    match missing {
        // A missing key: the span is that of the table that lacks it (the root if no
        // sub-table has exactly that span).
        Some(key) => match find_in_table(document, &span, "", true) {
            Some(table) => Some(format!("{table}.{key}")),
            None => Some(key.to_owned()),
        },
        None => find_in_table(document, &span, "", false),
    }
}

fn find_in_table(
    table: &DeTable<'_>,
    span: &Range<usize>,
    prefix: &str,
    exact: bool,
) -> Option<String> {
    for (key, value) in table.iter() {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        if !exact && contains(&key.span(), span) {
            return Some(path);
        }
        if let Some(found) = find_in_value(value, span, &path, exact) {
            return Some(found);
        }
    }
    None
}

fn find_in_value(
    value: &Spanned<DeValue<'_>>,
    span: &Range<usize>,
    path: &str,
    exact: bool,
) -> Option<String> {
    let inner = match value.get_ref() {
        DeValue::Table(table) => find_in_table(table, span, path, exact),
        DeValue::Array(array) => array.iter().enumerate().find_map(|(index, item)| {
            find_in_value(item, span, &format!("{path}[{}]", index + 1), exact)
        }),
        _ => None,
    };
    if inner.is_some() {
        return inner;
    }
    let own = value.span();
    let hit = if exact {
        own == *span
    } else {
        contains(&own, span)
    };
    hit.then(|| path.to_owned())
}

/// Whether `outer` contains `inner` (an empty `inner` is contained if it starts inside).
fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    if inner.is_empty() {
        outer.start <= inner.start && inner.start < outer.end
    } else {
        outer.start <= inner.start && inner.end <= outer.end
    }
}
