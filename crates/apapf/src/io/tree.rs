//! A format-neutral document tree (what TOML and JSON both parse into) and a serde
//! deserializer over it that tracks where it is, so a schema error names the exact
//! field as a dotted path (`obstacles[2].radius`) whatever the file format.
//!
//! Why not deserialize straight from the text: neither `toml` nor `serde_json` report
//! the key path of a type error, and TOML's `nan`/`inf` must be rejected with a path
//! too. Parsing into [`Node`] first keeps syntax errors (with line and column) apart
//! from schema errors (with a field path).

use serde::de::{self, DeserializeSeed, IntoDeserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;

/// One value of a parsed TOML or JSON document. Maps keep the file's key order.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Node {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Seq(Vec<Node>),
    Map(Vec<(String, Node)>),
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct NodeVisitor;
        impl<'de> Visitor<'de> for NodeVisitor {
            type Value = Node;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a TOML or JSON value")
            }
            fn visit_bool<E>(self, v: bool) -> Result<Node, E> {
                Ok(Node::Bool(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Node, E> {
                Ok(Node::Int(v))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Node, E> {
                Ok(i64::try_from(v).map(Node::Int).unwrap_or(Node::Float(v as f64)))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Node, E> {
                Ok(Node::Float(v))
            }
            fn visit_str<E>(self, v: &str) -> Result<Node, E> {
                Ok(Node::Str(v.to_string()))
            }
            fn visit_string<E>(self, v: String) -> Result<Node, E> {
                Ok(Node::Str(v))
            }
            fn visit_unit<E>(self) -> Result<Node, E> {
                Ok(Node::Null)
            }
            fn visit_none<E>(self) -> Result<Node, E> {
                Ok(Node::Null)
            }
            fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<Node, D::Error> {
                Node::deserialize(d)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Node, A::Error> {
                let mut items = Vec::new();
                while let Some(item) = seq.next_element()? {
                    items.push(item);
                }
                Ok(Node::Seq(items))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
                let mut entries: Vec<(String, Node)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    if entries.iter().any(|(k, _)| *k == key) {
                        return Err(de::Error::custom(format!("duplicate key `{key}`")));
                    }
                    let value = map.next_value()?;
                    entries.push((key, value));
                }
                Ok(Node::Map(entries))
            }
        }
        d.deserialize_any(NodeVisitor)
    }
}

/// One step of a field path.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Segment {
    Key(String),
    Index(usize),
}

/// Renders a path as `a.b[2].c`.
pub(crate) fn path_string(path: &[Segment]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Segment::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Segment::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// A schema error: where (path) and why (reason).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PathError {
    pub path: Vec<Segment>,
    pub reason: String,
}

impl PathError {
    fn prefixed(mut self, seg: Segment) -> Self {
        self.path.insert(0, seg);
        self
    }

    pub fn field(&self) -> String {
        path_string(&self.path)
    }
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field(), self.reason)
    }
}

impl std::error::Error for PathError {}

impl de::Error for PathError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        PathError { path: Vec::new(), reason: msg.to_string() }
    }

    fn invalid_type(unexp: de::Unexpected, exp: &dyn de::Expected) -> Self {
        PathError { path: Vec::new(), reason: format!("wrong type: expected {exp}, got {unexp}") }
    }

    fn invalid_length(len: usize, exp: &dyn de::Expected) -> Self {
        PathError { path: Vec::new(), reason: format!("wrong length: expected {exp}, got {len} items") }
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        PathError {
            path: Vec::new(),
            reason: format!("unknown value \"{variant}\" (expected one of: {})", expected.join(", ")),
        }
    }

    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        PathError {
            path: vec![Segment::Key(field.to_string())],
            reason: format!("unknown field (expected one of: {})", expected.join(", ")),
        }
    }

    fn missing_field(field: &'static str) -> Self {
        PathError { path: vec![Segment::Key(field.to_string())], reason: "missing required field".to_string() }
    }
}

/// Deserializes `T` from `node`, reporting errors with their field path.
pub(crate) fn from_node<'a, T: Deserialize<'a>>(node: &'a Node) -> Result<T, PathError> {
    T::deserialize(NodeDeserializer(node))
}

struct NodeDeserializer<'a>(&'a Node);

fn unexpected(node: &Node) -> de::Unexpected<'_> {
    match node {
        Node::Null => de::Unexpected::Unit,
        Node::Bool(b) => de::Unexpected::Bool(*b),
        Node::Int(i) => de::Unexpected::Signed(*i),
        Node::Float(f) => de::Unexpected::Float(*f),
        Node::Str(s) => de::Unexpected::Str(s),
        Node::Seq(_) => de::Unexpected::Seq,
        Node::Map(_) => de::Unexpected::Map,
    }
}

impl<'de> de::Deserializer<'de> for NodeDeserializer<'de> {
    type Error = PathError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, PathError> {
        match self.0 {
            Node::Null => visitor.visit_unit(),
            Node::Bool(b) => visitor.visit_bool(*b),
            Node::Int(i) => visitor.visit_i64(*i),
            Node::Float(f) => visitor.visit_f64(*f),
            Node::Str(s) => visitor.visit_borrowed_str(s),
            Node::Seq(items) => {
                let mut seq = NodeSeq { items, next: 0 };
                let value = visitor.visit_seq(&mut seq)?;
                // Fixed-size targets ([f64; 2]) stop reading early: extra items are an error.
                if seq.next < items.len() {
                    return Err(de::Error::custom(format!(
                        "wrong length: expected {} items, got {}",
                        seq.next,
                        items.len()
                    )));
                }
                Ok(value)
            }
            Node::Map(entries) => visitor.visit_map(NodeMap { entries, next: 0 }),
        }
    }

    /// Numbers must be finite: TOML allows `nan` and `inf` literals, we do not.
    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, PathError> {
        match self.0 {
            Node::Float(f) if !f.is_finite() => {
                Err(de::Error::custom(format!("must be a finite number, got {}", crate::error::Num(*f))))
            }
            Node::Float(f) => visitor.visit_f64(*f),
            Node::Int(i) => visitor.visit_f64(*i as f64),
            other => Err(de::Error::invalid_type(unexpected(other), &"a number")),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, PathError> {
        self.deserialize_f64(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, PathError> {
        match self.0 {
            Node::Null => visitor.visit_none(),
            _ => visitor.visit_some(self),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, PathError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, PathError> {
        match self.0 {
            // Only unit variants written as strings are part of our schemas.
            Node::Str(s) => visitor.visit_enum(s.as_str().into_deserializer()),
            other => Err(de::Error::invalid_type(unexpected(other), &"a string")),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map struct identifier ignored_any
    }
}

struct NodeSeq<'a> {
    items: &'a [Node],
    next: usize,
}

impl<'de> SeqAccess<'de> for NodeSeq<'de> {
    type Error = PathError;

    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, PathError> {
        let Some(item) = self.items.get(self.next) else { return Ok(None) };
        let i = self.next;
        self.next += 1;
        seed.deserialize(NodeDeserializer(item)).map(Some).map_err(|e| e.prefixed(Segment::Index(i)))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len() - self.next)
    }
}

struct NodeMap<'a> {
    entries: &'a [(String, Node)],
    next: usize,
}

impl<'de> MapAccess<'de> for NodeMap<'de> {
    type Error = PathError;

    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, PathError> {
        let Some((key, _)) = self.entries.get(self.next) else { return Ok(None) };
        // An unknown-field error already carries the key as its path.
        seed.deserialize(de::value::BorrowedStrDeserializer::<PathError>::new(key)).map(Some)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, PathError> {
        let (key, value) = &self.entries[self.next];
        self.next += 1;
        seed.deserialize(NodeDeserializer(value)).map_err(|e| e.prefixed(Segment::Key(key.clone())))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len() - self.next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        radius: f64,
        center: [f64; 2],
    }

    #[derive(Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        items: Vec<Inner>,
        #[serde(default)]
        label: Option<String>,
    }

    fn parse(toml_text: &str) -> Result<Outer, PathError> {
        let node: Node = toml::from_str(toml_text).unwrap();
        from_node(&node)
    }

    #[test]
    fn errors_carry_the_dotted_path() {
        let e = parse("[[items]]\nradius = 1\ncenter = [0, 0]\n[[items]]\nradius = \"big\"\ncenter = [0, 0]\n")
            .unwrap_err();
        assert_eq!(e.field(), "items[1].radius");
        assert!(e.reason.contains("wrong type"), "{e}");
        let e = parse("[[items]]\nradius = 1\ncenter = [0, nan]\n").unwrap_err();
        assert_eq!(e.field(), "items[0].center[1]");
        assert!(e.reason.contains("finite"), "{e}");
        let e = parse("[[items]]\nradius = 1\n").unwrap_err();
        assert_eq!(e.field(), "items[0].center");
        assert!(e.reason.contains("missing"), "{e}");
        let e = parse("[[items]]\nradius = 1\ncenter = [0, 0]\ncolour = 3\n").unwrap_err();
        assert_eq!(e.field(), "items[0].colour");
        assert!(e.reason.contains("unknown field"), "{e}");
        let e = parse("[[items]]\nradius = 1\ncenter = [0, 0, 0]\n").unwrap_err();
        assert_eq!(e.field(), "items[0].center");
        assert!(e.reason.contains("length"), "{e}");
    }

    #[test]
    fn json_duplicate_keys_are_rejected() {
        let e = serde_json::from_str::<Node>(r#"{"a": 1, "a": 2}"#).unwrap_err();
        assert!(e.to_string().contains("duplicate key `a`"), "{e}");
    }

    #[test]
    fn path_rendering() {
        let p = vec![Segment::Key("a".into()), Segment::Index(3), Segment::Key("b".into())];
        assert_eq!(path_string(&p), "a[3].b");
    }
}
