//! A RON document tree that keeps struct and enum-variant names.
//!
//! `ron::Value` forgets enum variants, so it cannot carry a scenario through an edit. [`Node`] is
//! filled by a serde `Serializer` (so any `Serialize` type, e.g. a scenario, can be captured),
//! edited by dotted path ([`Node::set_path`]) and printed back as RON that the type's own
//! `Deserialize` reads ([`Node::to_ron`]). The sweep uses this to set one parameter per grid axis.

use std::fmt::Write as _;

use serde::ser::{self, Serialize};

/// One RON value with its type names.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// `true` / `false`.
    Bool(bool),
    /// A signed integer.
    I64(i64),
    /// An unsigned integer.
    U64(u64),
    /// A float.
    F64(f64),
    /// A character.
    Char(char),
    /// A string.
    Str(String),
    /// A byte string.
    Bytes(Vec<u8>),
    /// `None`.
    None,
    /// `Some(x)`.
    Some(Box<Node>),
    /// `()`.
    Unit,
    /// A unit struct.
    UnitStruct(&'static str),
    /// `Name(x)`.
    NewtypeStruct(&'static str, Box<Node>),
    /// `[a, b]`.
    Seq(Vec<Node>),
    /// `(a, b)`.
    Tuple(Vec<Node>),
    /// `Name(a, b)`.
    TupleStruct(&'static str, Vec<Node>),
    /// `{k: v}`.
    Map(Vec<(Node, Node)>),
    /// `Name(field: v)`.
    Struct(&'static str, Vec<(&'static str, Node)>),
    /// `Variant`.
    UnitVariant(&'static str),
    /// `Variant(x)`.
    NewtypeVariant(&'static str, Box<Node>),
    /// `Variant(a, b)`.
    TupleVariant(&'static str, Vec<Node>),
    /// `Variant(field: v)`.
    StructVariant(&'static str, Vec<(&'static str, Node)>),
}

/// A value to put at a path: a number, a boolean or a name (string / unit enum variant).
#[derive(Debug, Clone, PartialEq)]
pub enum Leaf {
    /// A number.
    Number(f64),
    /// A boolean.
    Bool(bool),
    /// A string or the name of a unit enum variant.
    Name(String),
}

impl std::fmt::Display for Leaf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Leaf::Number(x) => write!(f, "{}", bearing_io::format_f64(*x)),
            Leaf::Bool(b) => write!(f, "{b}"),
            Leaf::Name(s) => write!(f, "{s}"),
        }
    }
}

/// Error of the [`Node`] serializer.
#[derive(Debug)]
pub struct NodeError(String);

impl std::fmt::Display for NodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for NodeError {}
impl ser::Error for NodeError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        NodeError(msg.to_string())
    }
}

/// Captures any `Serialize` value as a [`Node`].
pub fn to_node<T: Serialize + ?Sized>(value: &T) -> Result<Node, NodeError> {
    value.serialize(NodeSerializer)
}

impl Node {
    /// Prints the node as compact RON (one line). Struct names are left out (RON does not need
    /// them); newtype variants keep their inner parentheses.
    pub fn to_ron(&self) -> String {
        let mut s = String::new();
        self.write(&mut s, None, 0, false);
        s
    }

    /// Compact RON for a reader with ron's `unwrap_variant_newtypes` extension (as
    /// `Scenario::from_ron_str` of bearing-dynamics): `Newmark(dt: 1e-6)`, not `Newmark((dt: 1e-6))`.
    pub fn to_ron_unwrapped(&self) -> String {
        let mut s = String::new();
        self.write(&mut s, None, 0, true);
        s
    }

    /// Prints the node as indented RON.
    pub fn to_ron_pretty(&self) -> String {
        let mut s = String::new();
        self.write(&mut s, Some(4), 0, false);
        s
    }

    fn write(&self, out: &mut String, indent: Option<usize>, level: usize, unwrap: bool) {
        fn prim<T: Serialize>(out: &mut String, v: &T) {
            out.push_str(&ron::to_string(v).unwrap_or_else(|_| "()".to_owned()));
        }
        match self {
            Node::Bool(b) => prim(out, b),
            Node::I64(v) => prim(out, v),
            Node::U64(v) => prim(out, v),
            Node::F64(v) => prim(out, v),
            Node::Char(c) => prim(out, c),
            Node::Str(s) => prim(out, s),
            Node::Bytes(b) => prim(out, &b.as_slice()),
            Node::None => out.push_str("None"),
            // ron's `unwrap_variant_newtypes` applies to `Some` too: a struct inside is read
            // from its fields directly (`Some(snr_db: 10.0)`).
            Node::Some(x) if unwrap && matches!(**x, Node::Struct(..)) => {
                out.push_str("Some");
                x.write(out, indent, level, unwrap);
            }
            Node::Some(x) => {
                out.push_str("Some(");
                x.write(out, indent, level, unwrap);
                out.push(')');
            }
            Node::Unit | Node::UnitStruct(_) => out.push_str("()"),
            Node::NewtypeStruct(_, x) => {
                out.push('(');
                x.write(out, indent, level, unwrap);
                out.push(')');
            }
            Node::NewtypeVariant(name, x) => {
                out.push_str(name);
                write_newtype_variant_body(out, x, indent, level, unwrap);
            }
            Node::Seq(items) => write_list(out, "[", "]", items, indent, level, unwrap),
            Node::Tuple(items) | Node::TupleStruct(_, items) => {
                write_list(out, "(", ")", items, indent, level, unwrap)
            }
            Node::TupleVariant(name, items) => {
                out.push_str(name);
                write_list(out, "(", ")", items, indent, level, unwrap);
            }
            Node::Map(entries) => write_map(out, entries, indent, level, unwrap),
            Node::Struct(_, fields) | Node::StructVariant(_, fields) => {
                if let Node::StructVariant(name, _) = self {
                    out.push_str(name);
                }
                write_struct_fields(out, fields, indent, level, unwrap);
            }
            Node::UnitVariant(name) => out.push_str(name),
        }
    }

    /// Sets the value at a dotted `path` (struct fields by name, list/tuple items by index, map
    /// entries by string key). Newtype wrappers and `Some(..)` are entered transparently, and an
    /// enum variant's name may be given as a segment. The new leaf must fit the old one: a number
    /// replaces a number (an integer field takes only whole numbers), a name replaces a unit
    /// variant or a string, a boolean a boolean.
    pub fn set_path(&mut self, path: &str, leaf: &Leaf) -> Result<(), PathError> {
        let segments: Vec<&str> = path.split('.').filter(|s| !s.is_empty()).collect();
        if segments.is_empty() {
            return Err(PathError::Empty);
        }
        // Messages quote the path as a short excerpt (a path may be any user text).
        let quoted = bearing_dynamics::error::excerpt(path);
        self.set_segments(&segments, &quoted, leaf)
    }

    fn set_segments(&mut self, segs: &[&str], path: &str, leaf: &Leaf) -> Result<(), PathError> {
        let Some((first, rest)) = segs.split_first() else {
            return self.set_leaf(path, leaf);
        };
        let q = bearing_dynamics::error::excerpt(first);
        match self {
            Node::Some(x) | Node::NewtypeStruct(_, x) => x.set_segments(segs, path, leaf),
            Node::NewtypeVariant(name, x) => {
                if name == first {
                    x.set_segments(rest, path, leaf)
                } else {
                    x.set_segments(segs, path, leaf)
                }
            }
            Node::StructVariant(name, fields) if name == first => match rest.split_first() {
                Some((field, rest)) => struct_field(fields, field, rest, path, leaf),
                None => Err(PathError::EndsAtVariant {
                    path: path.to_owned(),
                    variant: q,
                }),
            },
            Node::Struct(_, fields) | Node::StructVariant(_, fields) => {
                struct_field(fields, first, rest, path, leaf)
            }
            Node::Seq(items)
            | Node::Tuple(items)
            | Node::TupleStruct(_, items)
            | Node::TupleVariant(_, items) => {
                let n = items.len();
                let idx: usize = first.parse().map_err(|_| PathError::NotAnIndex {
                    path: path.to_owned(),
                    segment: q.clone(),
                    len: n,
                })?;
                match items.get_mut(idx) {
                    Some(v) => v.set_segments(rest, path, leaf),
                    None => Err(PathError::IndexOutOfRange {
                        path: path.to_owned(),
                        index: idx,
                        len: n,
                    }),
                }
            }
            Node::Map(entries) => match entries
                .iter_mut()
                .find(|(k, _)| matches!(k, Node::Str(s) if s == first))
            {
                Some((_, v)) => v.set_segments(rest, path, leaf),
                None => Err(PathError::NoKey {
                    path: path.to_owned(),
                    key: q,
                }),
            },
            other => Err(PathError::CannotEnter {
                path: path.to_owned(),
                segment: q,
                kind: other.kind(),
            }),
        }
    }

    fn set_leaf(&mut self, path: &str, leaf: &Leaf) -> Result<(), PathError> {
        let bad = |node: &Node| {
            Err(PathError::WrongValue {
                path: path.to_owned(),
                kind: node.kind(),
                value: bearing_dynamics::error::excerpt(&leaf.to_string()),
            })
        };
        match (&mut *self, leaf) {
            (Node::F64(v), Leaf::Number(x)) => *v = *x,
            (Node::I64(v), Leaf::Number(x)) if x.fract() == 0.0 && x.abs() < 9.0e15 => {
                *v = *x as i64;
            }
            (Node::U64(v), Leaf::Number(x)) if x.fract() == 0.0 && *x >= 0.0 && *x < 9.0e15 => {
                *v = *x as u64;
            }
            (Node::Bool(v), Leaf::Bool(b)) => *v = *b,
            (Node::Str(v), Leaf::Name(s)) => *v = s.clone(),
            (Node::UnitVariant(_), Leaf::Name(s)) => {
                *self = Node::UnitVariant(Box::leak(s.clone().into_boxed_str()));
            }
            (Node::None, Leaf::Number(x)) => *self = Node::Some(Box::new(Node::F64(*x))),
            (Node::Some(inner), _)
            | (Node::NewtypeStruct(_, inner), _)
            | (Node::NewtypeVariant(_, inner), _) => return inner.set_leaf(path, leaf),
            (node, _) => return bad(node),
        }
        Ok(())
    }

    fn kind(&self) -> &'static str {
        match self {
            Node::Bool(_) => "a boolean",
            Node::I64(_) | Node::U64(_) => "an integer",
            Node::F64(_) => "a number",
            Node::Char(_) => "a character",
            Node::Str(_) => "a string",
            Node::Bytes(_) => "bytes",
            Node::None | Node::Some(_) => "an option",
            Node::Unit | Node::UnitStruct(_) => "a unit value",
            Node::NewtypeStruct(..) | Node::TupleStruct(..) | Node::Struct(..) => "a struct",
            Node::Seq(_) => "a list",
            Node::Tuple(_) => "a tuple",
            Node::Map(_) => "a map",
            Node::UnitVariant(_) => "an enum variant",
            Node::NewtypeVariant(..) | Node::TupleVariant(..) | Node::StructVariant(..) => {
                "an enum variant with data"
            }
        }
    }
}

/// Why a dotted parameter path cannot be set on a tree ([`Node::set_path`]); `path` and the
/// segments are quoted as short excerpts.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    /// No segment.
    #[error("the parameter path is empty")]
    Empty,
    /// The path ends at an enum variant's name.
    #[error("parameter path {path:?} ends at the variant {variant:?}, not at a value")]
    EndsAtVariant {
        /// The path.
        path: String,
        /// The variant.
        variant: String,
    },
    /// A list or tuple entered with a segment that is not an index.
    #[error("parameter path {path:?}: {segment:?} must be an index 0..{len} here")]
    NotAnIndex {
        /// The path.
        path: String,
        /// The segment.
        segment: String,
        /// Length of the list.
        len: usize,
    },
    /// An index beyond the list.
    #[error("parameter path {path:?}: index {index} out of range (length {len})")]
    IndexOutOfRange {
        /// The path.
        path: String,
        /// The index.
        index: usize,
        /// Length of the list.
        len: usize,
    },
    /// A map without the key.
    #[error("parameter path {path:?}: no map key {key:?}")]
    NoKey {
        /// The path.
        path: String,
        /// The key.
        key: String,
    },
    /// A struct without the field.
    #[error("parameter path {path:?}: no field {field:?} here (fields: {fields})")]
    NoField {
        /// The path.
        path: String,
        /// The field.
        field: String,
        /// The struct's fields, comma separated.
        fields: String,
    },
    /// A segment into a value that has no parts.
    #[error("parameter path {path:?}: cannot enter {segment:?}, the value here is {kind}")]
    CannotEnter {
        /// The path.
        path: String,
        /// The segment.
        segment: String,
        /// What the value is (`a number`).
        kind: &'static str,
    },
    /// The value does not fit the leaf.
    #[error("parameter path {path:?} points at {kind}, which cannot take the value {value}")]
    WrongValue {
        /// The path.
        path: String,
        /// What the leaf is.
        kind: &'static str,
        /// The value given.
        value: String,
    },
}

fn struct_field(
    fields: &mut [(&'static str, Node)],
    first: &str,
    rest: &[&str],
    path: &str,
    leaf: &Leaf,
) -> Result<(), PathError> {
    let names: Vec<&str> = fields.iter().map(|(k, _)| *k).collect();
    let q = bearing_dynamics::error::excerpt(first);
    match fields.iter_mut().find(|(k, _)| *k == first) {
        Some((_, v)) => v.set_segments(rest, path, leaf),
        None => Err(PathError::NoField {
            path: path.to_owned(),
            field: q,
            fields: names.join(", "),
        }),
    }
}

fn sep(out: &mut String, i: usize, indent: Option<usize>, level: usize) {
    match indent {
        Some(w) => {
            if i > 0 {
                out.push(',');
            }
            out.push('\n');
            let _ = write!(out, "{:width$}", "", width = w * level);
        }
        None => {
            if i > 0 {
                out.push_str(", ");
            }
        }
    }
}

fn close(out: &mut String, indent: Option<usize>, level: usize) {
    if let Some(w) = indent {
        out.push_str(",\n");
        let _ = write!(out, "{:width$}", "", width = w * level);
    }
}

/// The part of a newtype variant after its name. With `unwrap` (the `unwrap_newtypes`
/// extension) a struct, tuple, newtype or unit inside is written without a second pair of
/// parentheses.
fn write_newtype_variant_body(
    out: &mut String,
    x: &Node,
    indent: Option<usize>,
    level: usize,
    unwrap: bool,
) {
    match (unwrap, x) {
        // The extension parses the inner struct's fields directly.
        (true, Node::Struct(_, _) | Node::Tuple(_) | Node::TupleStruct(_, _)) => {
            x.write(out, indent, level, unwrap);
        }
        (true, Node::NewtypeStruct(_, inner)) => {
            out.push('(');
            inner.write(out, indent, level, unwrap);
            out.push(')');
        }
        (true, Node::Unit | Node::UnitStruct(_)) => out.push_str("()"),
        _ => {
            out.push('(');
            x.write(out, indent, level, unwrap);
            out.push(')');
        }
    }
}

/// A map `{k: v, ..}`; `{}` when empty.
fn write_map(
    out: &mut String,
    entries: &[(Node, Node)],
    indent: Option<usize>,
    level: usize,
    unwrap: bool,
) {
    if entries.is_empty() {
        out.push_str("{}");
        return;
    }
    out.push('{');
    for (i, (k, v)) in entries.iter().enumerate() {
        sep(out, i, indent, level + 1);
        k.write(out, indent, level + 1, unwrap);
        out.push_str(": ");
        v.write(out, indent, level + 1, unwrap);
    }
    close(out, indent, level);
    out.push('}');
}

/// A struct's named fields `(name: v, ..)`; `()` when there are none.
fn write_struct_fields(
    out: &mut String,
    fields: &[(&'static str, Node)],
    indent: Option<usize>,
    level: usize,
    unwrap: bool,
) {
    if fields.is_empty() {
        out.push_str("()");
        return;
    }
    out.push('(');
    for (i, (k, v)) in fields.iter().enumerate() {
        sep(out, i, indent, level + 1);
        out.push_str(k);
        out.push_str(": ");
        v.write(out, indent, level + 1, unwrap);
    }
    close(out, indent, level);
    out.push(')');
}

fn write_list(
    out: &mut String,
    open: &str,
    end: &str,
    items: &[Node],
    indent: Option<usize>,
    level: usize,
    unwrap: bool,
) {
    out.push_str(open);
    // Lists of plain numbers stay on one line even when pretty-printing.
    let flat = items.iter().all(|n| {
        matches!(
            n,
            Node::F64(_) | Node::I64(_) | Node::U64(_) | Node::Bool(_)
        )
    });
    let indent = if flat { None } else { indent };
    for (i, item) in items.iter().enumerate() {
        sep(out, i, indent, level + 1);
        item.write(out, indent, level + 1, unwrap);
    }
    if !items.is_empty() {
        close(out, indent, level);
    }
    out.push_str(end);
}

struct NodeSerializer;

/// Collects the items of a sequence-like value.
pub struct SeqBuilder {
    kind: SeqKind,
    items: Vec<Node>,
}

enum SeqKind {
    Seq,
    Tuple,
    TupleStruct(&'static str),
    TupleVariant(&'static str),
}

/// Collects the fields of a struct-like value.
pub struct StructBuilder {
    variant: Option<&'static str>,
    name: &'static str,
    fields: Vec<(&'static str, Node)>,
}

/// Collects the entries of a map.
pub struct MapBuilder {
    entries: Vec<(Node, Node)>,
    key: Option<Node>,
}

impl ser::Serializer for NodeSerializer {
    type Ok = Node;
    type Error = NodeError;
    type SerializeSeq = SeqBuilder;
    type SerializeTuple = SeqBuilder;
    type SerializeTupleStruct = SeqBuilder;
    type SerializeTupleVariant = SeqBuilder;
    type SerializeMap = MapBuilder;
    type SerializeStruct = StructBuilder;
    type SerializeStructVariant = StructBuilder;

    fn serialize_bool(self, v: bool) -> Result<Node, NodeError> {
        Ok(Node::Bool(v))
    }
    fn serialize_i8(self, v: i8) -> Result<Node, NodeError> {
        Ok(Node::I64(v.into()))
    }
    fn serialize_i16(self, v: i16) -> Result<Node, NodeError> {
        Ok(Node::I64(v.into()))
    }
    fn serialize_i32(self, v: i32) -> Result<Node, NodeError> {
        Ok(Node::I64(v.into()))
    }
    fn serialize_i64(self, v: i64) -> Result<Node, NodeError> {
        Ok(Node::I64(v))
    }
    fn serialize_u8(self, v: u8) -> Result<Node, NodeError> {
        Ok(Node::U64(v.into()))
    }
    fn serialize_u16(self, v: u16) -> Result<Node, NodeError> {
        Ok(Node::U64(v.into()))
    }
    fn serialize_u32(self, v: u32) -> Result<Node, NodeError> {
        Ok(Node::U64(v.into()))
    }
    fn serialize_u64(self, v: u64) -> Result<Node, NodeError> {
        Ok(Node::U64(v))
    }
    fn serialize_f32(self, v: f32) -> Result<Node, NodeError> {
        Ok(Node::F64(v.into()))
    }
    fn serialize_f64(self, v: f64) -> Result<Node, NodeError> {
        Ok(Node::F64(v))
    }
    fn serialize_char(self, v: char) -> Result<Node, NodeError> {
        Ok(Node::Char(v))
    }
    fn serialize_str(self, v: &str) -> Result<Node, NodeError> {
        Ok(Node::Str(v.to_owned()))
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<Node, NodeError> {
        Ok(Node::Bytes(v.to_vec()))
    }
    fn serialize_none(self) -> Result<Node, NodeError> {
        Ok(Node::None)
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<Node, NodeError> {
        Ok(Node::Some(Box::new(value.serialize(NodeSerializer)?)))
    }
    fn serialize_unit(self) -> Result<Node, NodeError> {
        Ok(Node::Unit)
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<Node, NodeError> {
        Ok(Node::UnitStruct(name))
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
    ) -> Result<Node, NodeError> {
        Ok(Node::UnitVariant(variant))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        value: &T,
    ) -> Result<Node, NodeError> {
        Ok(Node::NewtypeStruct(
            name,
            Box::new(value.serialize(NodeSerializer)?),
        ))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<Node, NodeError> {
        Ok(Node::NewtypeVariant(
            variant,
            Box::new(value.serialize(NodeSerializer)?),
        ))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<SeqBuilder, NodeError> {
        Ok(SeqBuilder {
            kind: SeqKind::Seq,
            items: Vec::with_capacity(len.unwrap_or(0)),
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<SeqBuilder, NodeError> {
        Ok(SeqBuilder {
            kind: SeqKind::Tuple,
            items: Vec::with_capacity(len),
        })
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<SeqBuilder, NodeError> {
        Ok(SeqBuilder {
            kind: SeqKind::TupleStruct(name),
            items: Vec::with_capacity(len),
        })
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<SeqBuilder, NodeError> {
        Ok(SeqBuilder {
            kind: SeqKind::TupleVariant(variant),
            items: Vec::with_capacity(len),
        })
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<MapBuilder, NodeError> {
        Ok(MapBuilder {
            entries: Vec::new(),
            key: None,
        })
    }
    fn serialize_struct(self, name: &'static str, len: usize) -> Result<StructBuilder, NodeError> {
        Ok(StructBuilder {
            variant: None,
            name,
            fields: Vec::with_capacity(len),
        })
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<StructBuilder, NodeError> {
        Ok(StructBuilder {
            variant: Some(variant),
            name: variant,
            fields: Vec::with_capacity(len),
        })
    }
}

impl SeqBuilder {
    fn push<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NodeError> {
        self.items.push(value.serialize(NodeSerializer)?);
        Ok(())
    }
    fn finish(self) -> Node {
        match self.kind {
            SeqKind::Seq => Node::Seq(self.items),
            SeqKind::Tuple => Node::Tuple(self.items),
            SeqKind::TupleStruct(n) => Node::TupleStruct(n, self.items),
            SeqKind::TupleVariant(n) => Node::TupleVariant(n, self.items),
        }
    }
}

/// The four sequence traits of serde, all served by [`SeqBuilder`]: `$method` pushes one item.
macro_rules! seq_builder_impl {
    ($($trait_:ident :: $method:ident),* $(,)?) => {$(
        impl ser::$trait_ for SeqBuilder {
            type Ok = Node;
            type Error = NodeError;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NodeError> {
                self.push(value)
            }
            fn end(self) -> Result<Node, NodeError> {
                Ok(self.finish())
            }
        }
    )*};
}
seq_builder_impl!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field,
);
impl ser::SerializeMap for MapBuilder {
    type Ok = Node;
    type Error = NodeError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), NodeError> {
        self.key = Some(key.serialize(NodeSerializer)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NodeError> {
        let key = self
            .key
            .take()
            .ok_or_else(|| NodeError("map value without a key".to_owned()))?;
        self.entries.push((key, value.serialize(NodeSerializer)?));
        Ok(())
    }
    fn end(self) -> Result<Node, NodeError> {
        Ok(Node::Map(self.entries))
    }
}
impl StructBuilder {
    fn finish(self) -> Node {
        match self.variant {
            Some(v) => Node::StructVariant(v, self.fields),
            None => Node::Struct(self.name, self.fields),
        }
    }
}
/// serde's two struct traits, both served by [`StructBuilder`].
macro_rules! struct_builder_impl {
    ($($trait_:ident),*) => {$(
        impl ser::$trait_ for StructBuilder {
            type Ok = Node;
            type Error = NodeError;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Result<(), NodeError> {
                self.fields.push((key, value.serialize(NodeSerializer)?));
                Ok(())
            }
            fn end(self) -> Result<Node, NodeError> {
                Ok(self.finish())
            }
        }
    )*};
}
struct_builder_impl!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        xi: f64,
        balls: Vec<u32>,
    }
    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    enum Fault {
        None,
        Cage(Inner),
        Load { f_ce_n: f64, phase_deg: Option<f64> },
    }
    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Scen {
        speed_rpm: f64,
        n: u32,
        faults: Vec<Fault>,
        method: Fault,
        name: String,
    }

    fn sample() -> Scen {
        Scen {
            speed_rpm: 3600.0,
            n: 9,
            faults: vec![
                Fault::Cage(Inner {
                    xi: 0.1,
                    balls: vec![2, 4],
                }),
                Fault::Load {
                    f_ce_n: 100.0,
                    phase_deg: None,
                },
            ],
            method: Fault::None,
            name: "a \"quoted\" name".into(),
        }
    }

    #[test]
    fn a_scenario_with_a_measurement_chain_round_trips_through_the_tree() {
        // `measurement: Some(struct)` inside `Some(struct)` (`noise`), read back by the
        // scenario reader with `unwrap_variant_newtypes` on.
        let s = bearing_dynamics::Scenario::from_ron_str(
            "(measurement: Some(noise: Some(snr_db: 10.0, seed: 7), sample_rate_hz: Some(250000.0)))",
        )
        .unwrap();
        let mut node = to_node(&s).unwrap();
        node.set_path("measurement.noise.snr_db", &Leaf::Number(-5.0))
            .unwrap();
        let back = bearing_dynamics::Scenario::from_ron_str(&node.to_ron_unwrapped()).unwrap();
        let noise = back
            .measurement
            .as_ref()
            .and_then(|m| m.noise.as_ref())
            .unwrap();
        assert_eq!((noise.snr_db, noise.seed), (-5.0, 7));
        assert_eq!(back.measurement.unwrap().sample_rate_hz, Some(250_000.0));
    }

    #[test]
    fn round_trip_through_ron_text() {
        let s = sample();
        let node = to_node(&s).unwrap();
        for text in [node.to_ron(), node.to_ron_pretty()] {
            let back: Scen = ron::from_str(&text).unwrap();
            assert_eq!(back, s, "{text}");
        }
        let unwrapped = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        let text = node.to_ron_unwrapped();
        assert!(text.contains("Cage(xi: 0.1"), "{text}");
        let back: Scen = unwrapped.from_str(&text).unwrap();
        assert_eq!(back, s, "{text}");
    }

    #[test]
    fn set_path_edits_the_right_leaf() {
        let mut node = to_node(&sample()).unwrap();
        node.set_path("faults.0.xi", &Leaf::Number(-0.15)).unwrap();
        node.set_path("faults.1.Load.f_ce_n", &Leaf::Number(8.0))
            .unwrap();
        node.set_path("faults.1.phase_deg", &Leaf::Number(5.0))
            .unwrap();
        node.set_path("n", &Leaf::Number(8.0)).unwrap();
        node.set_path("method", &Leaf::Name("None".into())).unwrap();
        let back: Scen = ron::from_str(&node.to_ron()).unwrap();
        assert_eq!(back.n, 8);
        assert_eq!(
            back.faults[0],
            Fault::Cage(Inner {
                xi: -0.15,
                balls: vec![2, 4]
            })
        );
        assert_eq!(
            back.faults[1],
            Fault::Load {
                f_ce_n: 8.0,
                phase_deg: Some(5.0)
            }
        );
    }

    #[test]
    fn set_path_rejects_bad_paths_and_values() {
        let mut node = to_node(&sample()).unwrap();
        let err = node.set_path("speed", &Leaf::Number(1.0)).unwrap_err();
        assert!(
            matches!(&err, PathError::NoField { field, .. } if field == "speed"),
            "{err}"
        );
        let e = err.to_string();
        assert!(
            e.contains("no field \"speed\"") && e.contains("speed_rpm"),
            "{e}"
        );
        let e = node
            .set_path("n", &Leaf::Number(8.5))
            .unwrap_err()
            .to_string();
        assert!(e.contains("an integer"), "{e}");
        let e = node
            .set_path("faults.7.xi", &Leaf::Number(1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("out of range"), "{e}");
        let e = node
            .set_path("faults.0", &Leaf::Number(1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("struct"), "{e}");
    }
}
