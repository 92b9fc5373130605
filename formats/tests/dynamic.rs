//! The `.msg` parser and dynamic decoder on hand-written schemas: every primitive, constants,
//! default values, comments, bounded and fixed arrays, type-name resolution, and the errors
//! for schemas that cannot be used.

use ctr_formats::dynamic::{ArrayKind, BaseType, MsgSchema, Value};

const SEP: &str =
    "================================================================================";

/// Little-endian CDR writer for building test buffers.
struct Cdr(Vec<u8>);

impl Cdr {
    fn new() -> Self {
        Cdr(vec![0, 1, 0, 0])
    }
    fn align(&mut self, n: usize) -> &mut Self {
        while (self.0.len() - 4) % n != 0 {
            self.0.push(0);
        }
        self
    }
    fn raw(&mut self, b: &[u8]) -> &mut Self {
        self.0.extend_from_slice(b);
        self
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4).raw(&v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8).raw(&v.to_le_bytes())
    }
    fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1).raw(s.as_bytes()).raw(&[0])
    }
}

fn schema() -> String {
    format!(
        "# A test message.\n\
         uint8 MODE_A=1  # a constant\n\
         string GREETING=\"hello # not a comment\"\n\
         int32 X = -5\n\
         bool flag\n\
         byte b\n\
         char c\n\
         int8 i8v -3   # default value\n\
         uint16 u16v\n\
         int64 i64v\n\
         float32 f32v\n\
         string<=10 name \"anon\"\n\
         uint8[3] rgb\n\
         float64[<=4] few\n\
         Inner[] inners\n\
         Header header\n\
         test_msgs/msg/Empty empty\n\
         uint64 last\n\
         {SEP}\n\
         MSG: test_msgs/Inner\n\
         # nested, with a bare name resolved in its own package\n\
         Empty e\n\
         int16[2] pair\n\
         {SEP}\n\
         MSG: test_msgs/Empty\n\
         {SEP}\n\
         MSG: std_msgs/Header\n\
         builtin_interfaces/Time stamp\n\
         string frame_id\n\
         {SEP}\n\
         MSG: builtin_interfaces/Time\n\
         int32 sec\n\
         uint32 nanosec\n"
    )
}

#[test]
fn parses_fields_constants_and_arrays() {
    let s = MsgSchema::parse("test_msgs/msg/All", &schema()).unwrap();
    assert_eq!(s.type_name(), "test_msgs/All");
    let root = &s.definitions()[0];
    assert_eq!(root.constants, ["MODE_A", "GREETING", "X"]);
    let names: Vec<&str> = root.fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "flag", "b", "c", "i8v", "u16v", "i64v", "f32v", "name", "rgb", "few", "inners",
            "header", "empty", "last"
        ]
    );
    assert_eq!(root.fields[8].array, ArrayKind::Fixed(3));
    assert_eq!(root.fields[9].array, ArrayKind::Sequence);
    assert_eq!(
        root.fields[11].base,
        BaseType::Message("std_msgs/Header".into())
    );
    assert_eq!(s.definitions().len(), 5);
}

#[test]
fn decodes_every_kind_of_field() {
    let s = MsgSchema::parse("test_msgs/All", &schema()).unwrap();
    let mut c = Cdr::new();
    c.raw(&[1, 0xAB, b'z', 0xFD]); // flag, b, c, i8v
    c.align(2).raw(&513u16.to_le_bytes());
    c.align(8).raw(&(-9i64).to_le_bytes());
    c.align(4).raw(&1.5f32.to_le_bytes());
    c.string("bob");
    c.raw(&[10, 20, 30]); // rgb: fixed, no length
    c.u32(2).f64(0.25).f64(-4.0); // few
    c.u32(2); // inners
    for k in 0..2i16 {
        c.raw(&[0]); // Empty e: one dummy byte
        c.align(2)
            .raw(&k.to_le_bytes())
            .raw(&(k + 100).to_le_bytes());
    }
    c.u32(7).u32(8).string("robot"); // header
    c.raw(&[0]); // empty
    c.align(8).raw(&u64::MAX.to_le_bytes());
    let v = s.decode(&c.0).unwrap();
    assert_eq!(v.get("flag"), Some(&Value::Bool(true)));
    assert_eq!(v.get("b"), Some(&Value::U8(0xAB)));
    assert_eq!(v.get("c"), Some(&Value::U8(b'z')));
    assert_eq!(v.get("i8v"), Some(&Value::I8(-3)));
    assert_eq!(v.get("u16v"), Some(&Value::U16(513)));
    assert_eq!(v.get("i64v"), Some(&Value::I64(-9)));
    assert_eq!(v.get("f32v"), Some(&Value::F32(1.5)));
    assert_eq!(v.get("name").and_then(Value::as_str), Some("bob"));
    assert_eq!(v.get("rgb"), Some(&Value::Bytes(vec![10, 20, 30])));
    assert_eq!(
        v.get("few"),
        Some(&Value::Array(vec![Value::F64(0.25), Value::F64(-4.0)]))
    );
    assert_eq!(v.path("inners.1.pair.1"), Some(&Value::I16(101)));
    assert_eq!(v.path("inners.0.e"), Some(&Value::Struct(vec![])));
    assert_eq!(v.path("header.stamp.nanosec"), Some(&Value::U32(8)));
    assert_eq!(
        v.path("header.frame_id").and_then(Value::as_str),
        Some("robot")
    );
    assert_eq!(v.get("last"), Some(&Value::U64(u64::MAX)));
    assert_eq!(
        v.path("last").and_then(Value::as_integer),
        Some(u64::MAX as i128)
    );
    s.validate(&c.0).unwrap();

    // Cut anywhere: an error that names the field being read.
    for cut in 4..c.0.len() {
        let e = s.decode(&c.0[..cut]).unwrap_err();
        assert!(!e.path.is_empty(), "cut {cut}: {e}");
    }
    let e = s.decode(&c.0[..c.0.len() - 3]).unwrap_err();
    assert_eq!(e.path, "last");
    assert!(e.to_string().contains("last"));
}

#[test]
fn huge_counts_are_rejected_before_allocating() {
    let s = MsgSchema::parse("a/B", "string[] names\nfloat64[4000000000] big\n").unwrap();
    let mut c = Cdr::new();
    c.u32(u32::MAX);
    let e = s.decode(&c.0).unwrap_err();
    assert_eq!(e.path, "names");
    let mut c = Cdr::new();
    c.u32(0);
    assert_eq!(s.decode(&c.0).unwrap_err().path, "big");
}

#[test]
fn unusable_schemas_are_errors_naming_the_type() {
    let cases = [
        ("a/B", "Missing m\n".to_owned(), "a/Missing"),
        (
            "a/B",
            format!("a/C c\n{SEP}\nMSG: a/C\na/B back\n"),
            "itself",
        ),
        ("a/B", format!("int32 x\n{SEP}\nnot a header\n"), "MSG:"),
        ("a/B", "int32\n".to_owned(), "field name"),
        ("a/B", "int32[x] y\n".to_owned(), "array size"),
        ("a/B", "int32 9lives\n".to_owned(), "field name"),
        ("no_slash", "int32 x\n".to_owned(), "pkg/Type"),
    ];
    for (name, text, needle) in cases {
        let e = MsgSchema::parse(name, &text).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(needle), "{e}");
    }
    let w = MsgSchema::parse("a/W", "wstring w\n").unwrap();
    let mut c = Cdr::new();
    c.u32(1);
    assert!(w.decode(&c.0).unwrap_err().to_string().contains("wstring"));
    let e = MsgSchema::parse("a/B", "int32 x\n")
        .unwrap()
        .decode(&[0, 9, 0, 0, 1, 0, 0, 0])
        .unwrap_err();
    assert!(e.to_string().contains("encapsulation"));
}

#[test]
fn section_names_with_msg_and_extra_blank_lines_are_accepted() {
    let text = format!(
        "geometry_msgs/Point p\n\n{SEP}\nMSG: geometry_msgs/msg/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
    );
    let s = MsgSchema::parse("a/msg/B", &text).unwrap();
    let mut c = Cdr::new();
    c.f64(1.0).f64(2.0).f64(3.0);
    assert_eq!(s.decode(&c.0).unwrap().path("p.z"), Some(&Value::F64(3.0)));
}
