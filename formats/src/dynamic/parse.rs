//! Parsing `.msg` text: single definitions (fields, constants, comments) and the concatenated
//! `ros2msg` schema form (`====` separator lines and `MSG: pkg/Type` headers), with type-name
//! resolution (`Header` is `std_msgs/Header`, bare names are in the current package).

use std::collections::{BTreeMap, BTreeSet};

use crate::error::FormatsError;

/// A primitive or nested field type (without the array part).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    /// `bool` (1 byte).
    Bool,
    /// `byte` (octet) and `uint8`.
    Uint8,
    /// `char` (a uint8 in ROS 2).
    Char,
    /// `int8`.
    Int8,
    /// `int16`.
    Int16,
    /// `uint16`.
    Uint16,
    /// `int32`.
    Int32,
    /// `uint32`.
    Uint32,
    /// `int64`.
    Int64,
    /// `uint64`.
    Uint64,
    /// `float32`.
    Float32,
    /// `float64`.
    Float64,
    /// `string` or `string<=N`.
    String,
    /// `wstring` (parsed, but not decodable: its CDR layout differs between middlewares).
    WString,
    /// A nested message, by resolved name `pkg/Type`.
    Message(String),
}

/// How many values a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrayKind {
    /// One value.
    Single,
    /// `T[N]`: exactly N values, no length prefix.
    Fixed(usize),
    /// `T[]` or `T[<=N]`: a u32 length then the values.
    Sequence,
}

/// One field of a message definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// The field name.
    pub name: String,
    /// The element type.
    pub base: BaseType,
    /// Single value, fixed array or sequence.
    pub array: ArrayKind,
}

/// One message definition: its resolved name and its fields in order (constants dropped).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MessageDefinition {
    /// `pkg/Type`.
    pub name: String,
    /// The fields in CDR order.
    pub fields: Vec<Field>,
    /// Names of the constants (they are not serialized).
    pub constants: Vec<String>,
}

/// Splits `pkg/Type`, `pkg/msg/Type` into `(pkg, Type)`.
pub fn split_type_name(name: &str) -> Option<(&str, &str)> {
    let mut parts = name.split('/');
    let (pkg, ty) = match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(p), Some(t), None, None) => (p, t),
        (Some(p), Some("msg"), Some(t), None) => (p, t),
        _ => return None,
    };
    (is_identifier(pkg) && is_identifier(ty)).then_some((pkg, ty))
}

/// `pkg/Type` for `pkg/Type` or `pkg/msg/Type`.
pub fn normalize_type_name(name: &str) -> Option<String> {
    split_type_name(name).map(|(p, t)| format!("{p}/{t}"))
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Removes a `#` comment that is not inside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return &line[..i],
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

fn primitive(name: &str) -> Option<BaseType> {
    Some(match name {
        "bool" => BaseType::Bool,
        "byte" | "uint8" => BaseType::Uint8,
        "char" => BaseType::Char,
        "int8" => BaseType::Int8,
        "int16" => BaseType::Int16,
        "uint16" => BaseType::Uint16,
        "int32" => BaseType::Int32,
        "uint32" => BaseType::Uint32,
        "int64" => BaseType::Int64,
        "uint64" => BaseType::Uint64,
        "float32" => BaseType::Float32,
        "float64" => BaseType::Float64,
        "string" => BaseType::String,
        "wstring" => BaseType::WString,
        _ => return None,
    })
}

/// Resolves a field's type token (array part removed) in the context of `package`.
fn resolve_base(token: &str, package: &str) -> Result<BaseType, String> {
    // Bounded strings: `string<=N`.
    let unbounded = match token.split_once("<=") {
        Some((base @ ("string" | "wstring"), bound)) => {
            bound
                .parse::<usize>()
                .map_err(|_| format!("bad string bound in {token:?}"))?;
            base
        }
        Some(_) => return Err(format!("bad type {token:?}")),
        None => token,
    };
    if let Some(p) = primitive(unbounded) {
        return Ok(p);
    }
    if unbounded == "Header" {
        return Ok(BaseType::Message("std_msgs/Header".into()));
    }
    if let Some(name) = normalize_type_name(unbounded) {
        return Ok(BaseType::Message(name));
    }
    if is_identifier(unbounded) {
        return Ok(BaseType::Message(format!("{package}/{unbounded}")));
    }
    Err(format!("bad type {token:?}"))
}

/// Splits `T[N]`, `T[]`, `T[<=N]` into the base token and the array kind.
fn split_array(token: &str) -> Result<(&str, ArrayKind), String> {
    let Some(open) = token.find('[') else {
        return Ok((token, ArrayKind::Single));
    };
    let Some(inner) = token[open + 1..].strip_suffix(']') else {
        return Err(format!("bad array type {token:?}"));
    };
    let base = &token[..open];
    if inner.is_empty() {
        return Ok((base, ArrayKind::Sequence));
    }
    if let Some(bound) = inner.strip_prefix("<=") {
        bound
            .parse::<usize>()
            .map_err(|_| format!("bad sequence bound in {token:?}"))?;
        return Ok((base, ArrayKind::Sequence));
    }
    let n = inner
        .parse::<usize>()
        .map_err(|_| format!("bad array size in {token:?}"))?;
    Ok((base, ArrayKind::Fixed(n)))
}

/// Parses one `.msg` definition of type `name` (`pkg/Type`).
pub fn parse_definition(name: &str, text: &str) -> Result<MessageDefinition, FormatsError> {
    let bad = |line_no: usize, reason: String| FormatsError::Schema {
        type_name: name.to_owned(),
        reason: format!("line {line_no}: {reason}"),
    };
    let (package, ty) = split_type_name(name).ok_or_else(|| FormatsError::Schema {
        type_name: name.to_owned(),
        reason: "type name is not pkg/Type".into(),
    })?;
    let mut def = MessageDefinition {
        name: format!("{package}/{ty}"),
        fields: Vec::new(),
        constants: Vec::new(),
    };
    for (i, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let (type_token, rest) = match line.split_once(char::is_whitespace) {
            Some((t, r)) => (t, r.trim()),
            None => return Err(bad(i + 1, format!("missing field name in {line:?}"))),
        };
        // A constant is `TYPE NAME=VALUE`; a default value is `TYPE name VALUE`.
        if let Some((cname, _value)) = rest.split_once('=') {
            let cname = cname.trim();
            if is_identifier(cname) {
                resolve_base(type_token, package).map_err(|e| bad(i + 1, e))?;
                def.constants.push(cname.to_owned());
                continue;
            }
        }
        let field_name = rest.split_whitespace().next().unwrap_or_default();
        if !is_identifier(field_name) {
            return Err(bad(i + 1, format!("bad field name {field_name:?}")));
        }
        let (base_token, array) = split_array(type_token).map_err(|e| bad(i + 1, e))?;
        let base = resolve_base(base_token, package).map_err(|e| bad(i + 1, e))?;
        def.fields.push(Field {
            name: field_name.to_owned(),
            base,
            array,
        });
    }
    Ok(def)
}

/// The nested message types `text` refers to (resolved `pkg/Type`, sorted, each once), as
/// rosbag2 collects them. Lines that do not parse are ignored here.
pub fn dependencies(name: &str, text: &str) -> BTreeSet<String> {
    let package = split_type_name(name).map_or("", |(p, _)| p);
    let mut deps = BTreeSet::new();
    for raw in text.lines() {
        let line = strip_comment(raw).trim();
        let Some(token) = line.split_whitespace().next() else {
            continue;
        };
        if let Ok((base, _)) = split_array(token) {
            if let Ok(BaseType::Message(dep)) = resolve_base(base, package) {
                deps.insert(dep);
            }
        }
    }
    deps
}

/// Splits a concatenated `ros2msg` schema into `(type name, text)` sections; the first is
/// `root` (normalized), the others are named by their `MSG:` lines.
pub fn split_sections(root: &str, schema: &str) -> Result<Vec<(String, String)>, FormatsError> {
    let err = |reason: String| FormatsError::Schema {
        type_name: root.to_owned(),
        reason,
    };
    let root_name =
        normalize_type_name(root).ok_or_else(|| err("type name is not pkg/Type".into()))?;
    let mut sections = vec![(root_name, String::new())];
    let mut expect_header = false;
    for line in schema.lines() {
        let trimmed = line.trim();
        if !trimmed.is_empty() && trimmed.chars().all(|c| c == '=') {
            expect_header = true;
            continue;
        }
        if expect_header {
            if trimmed.is_empty() {
                continue;
            }
            let Some(name) = trimmed.strip_prefix("MSG:") else {
                return Err(err(format!(
                    "expected `MSG: pkg/Type` after a separator, found {trimmed:?}"
                )));
            };
            let name = name.trim();
            let name = normalize_type_name(name)
                .ok_or_else(|| err(format!("bad section type {name:?}")))?;
            sections.push((name, String::new()));
            expect_header = false;
            continue;
        }
        if let Some((_, text)) = sections.last_mut() {
            text.push_str(line);
            text.push('\n');
        }
    }
    if expect_header {
        return Err(err("schema ends with a separator".into()));
    }
    Ok(sections)
}

/// Parses every section of a concatenated schema into definitions keyed by `pkg/Type`.
/// Duplicate sections must agree; the first wins.
pub fn parse_sections(
    root: &str,
    schema: &str,
) -> Result<(String, BTreeMap<String, MessageDefinition>), FormatsError> {
    let sections = split_sections(root, schema)?;
    let root_name = sections[0].0.clone();
    let mut defs = BTreeMap::new();
    for (name, text) in &sections {
        let def = parse_definition(name, text)?;
        defs.entry(name.clone()).or_insert(def);
    }
    Ok((root_name, defs))
}
