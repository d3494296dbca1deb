//! Maps a field path (`vehicles[0].position`) back to its line in the TOML text, so
//! validation errors found after deserialising still point at the line to fix.

use toml::de::{DeTable, DeValue};

/// One step of a field path.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    /// A key written in the code (`physics`, `dt`).
    Key(&'static str),
    /// A key that comes from elsewhere (a component's own error path).
    Field(String),
    /// An array element.
    Index(usize),
}

impl Seg {
    fn key(&self) -> Option<&str> {
        match self {
            Seg::Key(k) => Some(k),
            Seg::Field(k) => Some(k),
            Seg::Index(_) => None,
        }
    }
}

/// Formats a path as `a.b[2].c`.
pub fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match (seg.key(), seg) {
            (Some(k), _) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            (None, Seg::Index(i)) => s.push_str(&format!("[{i}]")),
            (None, _) => {}
        }
    }
    s
}

/// 1-based line of the byte offset `pos`.
pub fn line_at(text: &str, pos: usize) -> u32 {
    text[..pos.min(text.len())].bytes().filter(|&b| b == b'\n').count() as u32 + 1
}

/// Line where the deepest existing prefix of `path` is written (the field itself, or the
/// table that lacks it).
pub fn line_of(text: &str, path: &[Seg]) -> Option<u32> {
    let doc = DeTable::parse(text).ok()?;
    let mut span = None;
    let mut table: Option<&DeTable> = Some(doc.get_ref());
    let mut value: Option<&DeValue> = None;
    for seg in path {
        let next = match (seg, table, value) {
            (Seg::Index(i), _, Some(DeValue::Array(a))) => a.get(*i),
            (Seg::Index(_), _, _) => None,
            (key, Some(t), _) => key.key().and_then(|k| t.get(k)),
            _ => None,
        };
        let Some(next) = next else { break };
        span = Some(next.span());
        value = Some(next.get_ref());
        table = next.get_ref().as_table();
    }
    span.map(|s| line_at(text, s.start))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_array_fields() {
        let text =
            "[physics]\ndt = 0.001\n\n[[vehicles]]\nname = 'a'\n\n[[vehicles]]\nname = 'b'\nposition = [0, 0, 1]\n";
        assert_eq!(line_of(text, &[Seg::Key("physics"), Seg::Key("dt")]), Some(2));
        assert_eq!(
            line_of(text, &[Seg::Key("vehicles"), Seg::Index(1), Seg::Key("position")]),
            Some(9)
        );
        // A missing field points at its table's header.
        assert_eq!(
            line_of(text, &[Seg::Key("vehicles"), Seg::Index(0), Seg::Key("position")]),
            Some(4)
        );
        assert_eq!(
            path_string(&[Seg::Key("vehicles"), Seg::Index(1), Seg::Key("position")]),
            "vehicles[1].position"
        );
    }
}
