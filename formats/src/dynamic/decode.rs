//! `MsgSchema`: a parsed, resolved concatenated schema, and the CDR decoder it drives.
//!
//! CDR as ROS 2 writes it: a 4-byte encapsulation header (`00 01 00 00` little-endian,
//! `00 00 00 00` big-endian), then XCDR1 data with each primitive aligned to its size relative
//! to the byte after the header; strings are a u32 length including the NUL, then the bytes;
//! sequences a u32 count then the elements; fixed arrays just the elements. An empty message
//! holds one `uint8` (ROS 2's `structure_needs_at_least_one_member`). Every length is checked
//! against the bytes left before anything is allocated.

use std::collections::BTreeMap;
use std::fmt;

use super::parse::{ArrayKind, BaseType, MessageDefinition, parse_sections};
use super::value::Value;
use crate::error::FormatsError;

/// Why a CDR buffer did not decode, and where.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError {
    /// Dotted field path, e.g. `header.frame_id` or `poses[3].pose`.
    pub path: String,
    /// Offset in the buffer (including the 4-byte header).
    pub offset: usize,
    /// What went wrong.
    pub reason: String,
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = if self.path.is_empty() {
            "<message>"
        } else {
            &self.path
        };
        write!(f, "field {path} at byte {}: {}", self.offset, self.reason)
    }
}

impl std::error::Error for DecodeError {}

impl DecodeError {
    fn within(mut self, part: &str) -> Self {
        self.path = match (self.path.is_empty(), self.path.starts_with('[')) {
            (true, _) => part.to_owned(),
            (false, true) => format!("{part}{}", self.path),
            (false, false) => format!("{part}.{}", self.path),
        };
        self
    }
}

#[derive(Debug, Clone)]
enum Elem {
    Prim(BaseType),
    Msg(usize),
}

#[derive(Debug, Clone)]
struct CField {
    name: String,
    elem: Elem,
    array: ArrayKind,
    elem_min: usize,
}

#[derive(Debug, Clone)]
struct CDef {
    fields: Vec<CField>,
}

/// A concatenated `ros2msg` schema, parsed and resolved, ready to decode CDR.
#[derive(Debug, Clone)]
pub struct MsgSchema {
    root_name: String,
    defs: Vec<CDef>,
    definitions: Vec<MessageDefinition>,
}

fn prim_size(p: &BaseType) -> usize {
    match p {
        BaseType::Bool | BaseType::Uint8 | BaseType::Char | BaseType::Int8 => 1,
        BaseType::Int16 | BaseType::Uint16 => 2,
        BaseType::Int32 | BaseType::Uint32 | BaseType::Float32 => 4,
        BaseType::Int64 | BaseType::Uint64 | BaseType::Float64 => 8,
        // Length prefix.
        BaseType::String | BaseType::WString | BaseType::Message(_) => 4,
    }
}

struct Compiler<'a> {
    root: &'a str,
    sources: &'a BTreeMap<String, MessageDefinition>,
    index: BTreeMap<String, usize>,
    defs: Vec<Option<(CDef, usize)>>,
    definitions: Vec<MessageDefinition>,
}

impl Compiler<'_> {
    /// Compiles `name`, returning its index and minimum encoded size; rejects cycles.
    fn compile(&mut self, name: &str, from: &str) -> Result<(usize, usize), FormatsError> {
        if let Some(&i) = self.index.get(name) {
            return match &self.defs[i] {
                Some((_, min)) => Ok((i, *min)),
                None => Err(self.err(format!("{name} contains itself"))),
            };
        }
        let Some(source) = self.sources.get(name) else {
            return Err(self.err(format!(
                "{from} uses {name}, which the schema does not define"
            )));
        };
        let i = self.defs.len();
        self.index.insert(name.to_owned(), i);
        self.defs.push(None);
        self.definitions.push(source.clone());
        let mut fields = Vec::with_capacity(source.fields.len());
        let mut min_size = 0usize;
        for f in &source.fields {
            let (elem, elem_min) = match &f.base {
                BaseType::Message(m) => {
                    let (j, min) = self.compile(m, name)?;
                    (Elem::Msg(j), min)
                }
                p => (Elem::Prim(p.clone()), prim_size(p)),
            };
            min_size = min_size.saturating_add(match f.array {
                ArrayKind::Single => elem_min,
                ArrayKind::Fixed(n) => elem_min.saturating_mul(n),
                ArrayKind::Sequence => 4,
            });
            fields.push(CField {
                name: f.name.clone(),
                elem,
                array: f.array,
                elem_min,
            });
        }
        let min_size = min_size.max(1);
        self.defs[i] = Some((CDef { fields }, min_size));
        Ok((i, min_size))
    }

    fn err(&self, reason: String) -> FormatsError {
        FormatsError::Schema {
            type_name: self.root.to_owned(),
            reason,
        }
    }
}

impl MsgSchema {
    /// Parses the concatenated schema `text` of type `type_name` (`pkg/Type` or
    /// `pkg/msg/Type`) and resolves every type reachable from it.
    pub fn parse(type_name: &str, text: &str) -> Result<Self, FormatsError> {
        let (root_name, sources) = parse_sections(type_name, text)?;
        let mut c = Compiler {
            root: type_name,
            sources: &sources,
            index: BTreeMap::new(),
            defs: Vec::new(),
            definitions: Vec::new(),
        };
        c.compile(&root_name, &root_name)?;
        let defs = c
            .defs
            .into_iter()
            .map(|d| d.map(|(def, _)| def))
            .collect::<Option<Vec<_>>>();
        let defs = defs.ok_or_else(|| FormatsError::Schema {
            type_name: type_name.to_owned(),
            reason: "unresolved definition".into(),
        })?;
        Ok(Self {
            root_name,
            defs,
            definitions: c.definitions,
        })
    }

    /// The root type, `pkg/Type`.
    pub fn type_name(&self) -> &str {
        &self.root_name
    }

    /// The definitions reachable from the root, root first.
    pub fn definitions(&self) -> &[MessageDefinition] {
        &self.definitions
    }

    /// Decodes one CDR message (with its encapsulation header) into a [`Value::Struct`].
    pub fn decode(&self, data: &[u8]) -> Result<Value, DecodeError> {
        let mut r = Reader::new(data)?;
        self.message::<true>(0, &mut r)
    }

    /// Checks that `data` decodes, without building values.
    pub fn validate(&self, data: &[u8]) -> Result<(), DecodeError> {
        let mut r = Reader::new(data)?;
        self.message::<false>(0, &mut r).map(|_| ())
    }

    fn message<const B: bool>(&self, def: usize, r: &mut Reader<'_>) -> Result<Value, DecodeError> {
        let Some(d) = self.defs.get(def) else {
            return Err(r.error("internal: bad definition index".into()));
        };
        if d.fields.is_empty() {
            r.take(1)?;
            return Ok(Value::Struct(Vec::new()));
        }
        let mut out = Vec::with_capacity(if B { d.fields.len() } else { 0 });
        for f in &d.fields {
            let v = self.field::<B>(f, r).map_err(|e| e.within(&f.name))?;
            if B {
                out.push((f.name.clone(), v));
            }
        }
        Ok(Value::Struct(out))
    }

    fn field<const B: bool>(&self, f: &CField, r: &mut Reader<'_>) -> Result<Value, DecodeError> {
        let count = match f.array {
            ArrayKind::Single => return self.element::<B>(&f.elem, r),
            ArrayKind::Fixed(n) => n,
            ArrayKind::Sequence => r.u32()? as usize,
        };
        let need = count.saturating_mul(f.elem_min);
        if need > r.remaining() {
            return Err(r.error(format!(
                "{count} elements need at least {need} bytes, {} left",
                r.remaining()
            )));
        }
        if let Elem::Prim(BaseType::Uint8) = f.elem {
            let bytes = r.take(count)?;
            return Ok(if B {
                Value::Bytes(bytes.to_vec())
            } else {
                Value::Bytes(Vec::new())
            });
        }
        let mut items = Vec::with_capacity(if B { count } else { 0 });
        for i in 0..count {
            let v = self
                .element::<B>(&f.elem, r)
                .map_err(|e| e.within(&format!("[{i}]")))?;
            if B {
                items.push(v);
            }
        }
        Ok(Value::Array(items))
    }

    fn element<const B: bool>(&self, e: &Elem, r: &mut Reader<'_>) -> Result<Value, DecodeError> {
        let p = match e {
            Elem::Msg(i) => return self.message::<B>(*i, r),
            Elem::Prim(p) => p,
        };
        Ok(match p {
            BaseType::Bool => Value::Bool(r.take(1)?[0] != 0),
            BaseType::Uint8 | BaseType::Char => Value::U8(r.take(1)?[0]),
            BaseType::Int8 => Value::I8(i8::from_ne_bytes([r.take(1)?[0]])),
            BaseType::Int16 => Value::I16(i16::from_le_bytes(r.fixed::<2>()?)),
            BaseType::Uint16 => Value::U16(u16::from_le_bytes(r.fixed::<2>()?)),
            BaseType::Int32 => Value::I32(i32::from_le_bytes(r.fixed::<4>()?)),
            BaseType::Uint32 => Value::U32(u32::from_le_bytes(r.fixed::<4>()?)),
            BaseType::Int64 => Value::I64(i64::from_le_bytes(r.fixed::<8>()?)),
            BaseType::Uint64 => Value::U64(u64::from_le_bytes(r.fixed::<8>()?)),
            BaseType::Float32 => Value::F32(f32::from_le_bytes(r.fixed::<4>()?)),
            BaseType::Float64 => Value::F64(f64::from_le_bytes(r.fixed::<8>()?)),
            BaseType::String => {
                let len = r.u32()? as usize;
                let at = r.pos;
                let bytes = r.take(len)?;
                let text = bytes.strip_suffix(&[0]).unwrap_or(bytes);
                if B {
                    let s = std::str::from_utf8(text).map_err(|e| DecodeError {
                        path: String::new(),
                        offset: at,
                        reason: format!("string is not UTF-8: {e}"),
                    })?;
                    Value::String(s.to_owned())
                } else {
                    Value::String(String::new())
                }
            }
            BaseType::WString => {
                return Err(r.error("wstring fields are not supported".into()));
            }
            BaseType::Message(name) => {
                return Err(r.error(format!("internal: unresolved type {name}")));
            }
        })
    }
}

/// A cursor over CDR data; primitives come out little-endian-ordered (`fixed` swaps for
/// big-endian data).
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    big_endian: bool,
}

const HEADER: usize = 4;

impl<'a> Reader<'a> {
    fn new(data: &'a [u8]) -> Result<Self, DecodeError> {
        let head = |reason: String| DecodeError {
            path: String::new(),
            offset: 0,
            reason,
        };
        if data.len() < HEADER {
            return Err(head(format!(
                "{} bytes, shorter than the 4-byte CDR header",
                data.len()
            )));
        }
        let big_endian = match (data[0], data[1]) {
            (0, 1) => false,
            (0, 0) => true,
            (a, b) => {
                return Err(head(format!(
                    "unsupported CDR encapsulation {a:02x} {b:02x}"
                )));
            }
        };
        Ok(Self {
            data,
            pos: HEADER,
            big_endian,
        })
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    fn error(&self, reason: String) -> DecodeError {
        DecodeError {
            path: String::new(),
            offset: self.pos,
            reason,
        }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if n > self.remaining() {
            return Err(self.error(format!("needs {n} bytes, {} left", self.remaining())));
        }
        let out = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    /// Aligns to `N` relative to the end of the header, then reads `N` bytes in
    /// little-endian order.
    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let misalign = (self.pos - HEADER) % N;
        if misalign != 0 {
            self.take(N - misalign)?;
        }
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        if self.big_endian {
            out.reverse();
        }
        Ok(out)
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        self.fixed::<4>().map(u32::from_le_bytes)
    }
}
