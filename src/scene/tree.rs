//! The generic scene tree: what a scene file says, before any of it is interpreted.
//!
//! Both readers (`json` and `xml`) produce this tree, `load` interprets it once, and `convert`
//! writes it back out in either format. A node is text, a map of named children (in file order),
//! a list of repeated children, or null, and every node remembers where in the file it began, so
//! that errors can point at the line and column.

use std::fmt;

/// A position in a source file, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceLoc {
    pub line: u32,
    pub col: u32,
}

impl fmt::Display for SourceLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// The value of a node.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Null,
    /// A leaf: every scalar of the course format is a string ("4", "0 5 25").
    Text(String),
    /// Named children in file order (a key may in principle repeat; the first one wins on lookup).
    Map(Vec<(String, Node)>),
    /// Repeated elements (`"Camera": [ {...}, {...} ]`).
    List(Vec<Node>),
}

/// One node of the tree and where it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub value: Value,
    pub loc: SourceLoc,
}

impl Node {
    pub fn new(value: Value, loc: SourceLoc) -> Self {
        Node { value, loc }
    }

    /// The child named `key`, for a map node.
    pub fn get(&self, key: &str) -> Option<&Node> {
        match &self.value {
            Value::Map(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, n)| n),
            _ => None,
        }
    }

    /// The child named `key`, for a map node, to change it.
    pub fn get_mut(&mut self, key: &str) -> Option<&mut Node> {
        match &mut self.value {
            Value::Map(entries) => entries.iter_mut().find(|(k, _)| k == key).map(|(_, n)| n),
            _ => None,
        }
    }

    /// [`Node::items`], to change them.
    pub fn items_mut(&mut self) -> Vec<&mut Node> {
        match self.value {
            Value::List(ref mut items) => items.iter_mut().collect(),
            Value::Null => Vec::new(),
            _ => vec![self],
        }
    }

    /// The text of a leaf node.
    pub fn text(&self) -> Option<&str> {
        match &self.value {
            Value::Text(s) => Some(s),
            _ => None,
        }
    }

    /// The elements of a repeated child: a list's items, or the node itself when it is a single
    /// element (the course format writes one element as a bare object). Null yields nothing.
    pub fn items(&self) -> Vec<&Node> {
        match &self.value {
            Value::List(items) => items.iter().collect(),
            Value::Null => Vec::new(),
            _ => vec![self],
        }
    }

    /// The node at a scene path as the loader writes them, relative to this node:
    /// `Objects.Mesh[2].Faces._plyFile` (1-based element numbers; `Key[1]` also finds a single,
    /// bare element). `None` when nothing is there.
    pub fn at_path(&self, path: &str) -> Option<&Node> {
        let mut node = self;
        for segment in path.split('.').filter(|s| !s.is_empty()) {
            let (key, index) = match segment.strip_suffix(']').and_then(|s| s.split_once('[')) {
                Some((key, n)) => (key, Some(n.parse::<usize>().ok()?)),
                None => (segment, None),
            };
            node = node.get(key)?;
            if let Some(n) = index {
                node = match &node.value {
                    Value::List(items) => items.get(n.checked_sub(1)?)?,
                    _ if n == 1 => node,
                    _ => return None,
                };
            }
        }
        Some(node)
    }

    /// What kind of node this is, in words, for error messages.
    pub fn kind_name(&self) -> &'static str {
        match self.value {
            Value::Null => "nothing (null, or an empty XML element)",
            Value::Text(_) => "a string",
            Value::Map(_) => "an object",
            Value::List(_) => "a list (or a repeated XML element)",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf(s: &str) -> Node {
        Node::new(Value::Text(s.into()), SourceLoc::default())
    }

    #[test]
    fn single_element_and_list_both_yield_items() {
        let one = Node::new(Value::Map(vec![("a".into(), leaf("1"))]), SourceLoc::default());
        assert_eq!(one.items().len(), 1);
        let many = Node::new(Value::List(vec![one.clone(), one.clone()]), SourceLoc::default());
        assert_eq!(many.items().len(), 2);
        assert_eq!(Node::new(Value::Null, SourceLoc::default()).items().len(), 0);
        assert_eq!(one.get("a").and_then(Node::text), Some("1"));
        assert!(one.get("b").is_none());
    }

    #[test]
    fn paths_find_nodes_in_lists_and_bare_elements() {
        let one = Node::new(Value::Map(vec![("a".into(), leaf("1"))]), SourceLoc { line: 3, col: 4 });
        let many = Node::new(Value::List(vec![leaf("x"), one.clone()]), SourceLoc::default());
        let root = Node::new(Value::Map(vec![("L".into(), many), ("O".into(), one)]), SourceLoc::default());
        assert_eq!(root.at_path("L[2].a").and_then(Node::text), Some("1"));
        assert_eq!(root.at_path("O[1]").map(|n| n.loc), Some(SourceLoc { line: 3, col: 4 }));
        assert_eq!(root.at_path("O.a").and_then(Node::text), Some("1"));
        for missing in ["L[3]", "L[0]", "O[2]", "O.b", "L[x]", "Q"] {
            assert!(root.at_path(missing).is_none(), "{missing}");
        }
    }
}
