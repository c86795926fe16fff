//! Naming the key behind a byte offset, for errors that come from the TOML parser or serde and
//! carry a span but no key path.

use super::error::{one_line, SceneError, Source};
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// Every key and value of a document with its dotted path.
struct Entry {
    path: String,
    span: Range<usize>,
}

fn collect_table(table: &DeTable<'_>, prefix: &str, out: &mut Vec<Entry>) {
    for (key, value) in table.iter() {
        let path = if prefix.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{prefix}.{}", key.get_ref())
        };
        out.push(Entry {
            path: path.clone(),
            span: key.span(),
        });
        out.push(Entry {
            path: path.clone(),
            span: value.span(),
        });
        collect_value(value.get_ref(), &path, out);
    }
}

fn collect_value(value: &DeValue<'_>, path: &str, out: &mut Vec<Entry>) {
    match value {
        DeValue::Table(table) => collect_table(table, path, out),
        DeValue::Array(array) => {
            for (i, element) in array.iter().enumerate() {
                let path = format!("{path}[{i}]");
                out.push(Entry {
                    path: path.clone(),
                    span: element.span(),
                });
                collect_value(element.get_ref(), &path, out);
            }
        }
        _ => {}
    }
}

/// The path of the innermost key or value whose span holds `span` (empty: the document root).
fn path_at(root: &DeTable<'_>, span: &Range<usize>) -> String {
    if span.is_empty() {
        return String::new();
    }
    let mut entries = Vec::new();
    collect_table(root, "", &mut entries);
    entries
        .into_iter()
        .filter(|e| e.span.start <= span.start && span.end <= e.span.end)
        .min_by_key(|e| e.span.len())
        .map(|e| e.path)
        .unwrap_or_default()
}

/// The text between the first pair of backticks in `message`.
fn quoted(message: &str) -> Option<&str> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(&message[start..start + len])
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// A schema error (serde) on a document that parsed as TOML.
pub(crate) fn schema_error(source: Source<'_>, error: &toml::de::Error) -> SceneError {
    let span = error.span().unwrap_or(0..0);
    let message = one_line(error.message());
    let path = match DeTable::parse(source.text) {
        Ok(root) => path_at(root.get_ref(), &span),
        Err(_) => String::new(),
    };
    let (field, message) = match (message.strip_prefix("missing field "), quoted(&message)) {
        (Some(_), Some(key)) => (join(&path, key), "required key is missing".to_string()),
        _ => (path, message),
    };
    SceneError::Schema {
        at: source.location(span.start),
        field: if field.is_empty() {
            "(document)".to_string()
        } else {
            field
        },
        message,
    }
}

/// A TOML syntax error, with the key on the offending line guessed from the text.
pub(crate) fn syntax_error(source: Source<'_>, error: &toml::de::Error) -> SceneError {
    let offset = error.span().map_or(0, |s| s.start);
    SceneError::Syntax {
        at: source.location(offset),
        field: guess_key(source.text, offset).unwrap_or_else(|| "toml".to_string()),
        message: one_line(error.message()),
    }
}

/// The dotted key of the line holding `offset`, read from the raw text: the latest table
/// header above it (arrays of tables indexed) and the key before `=`.
fn guess_key(text: &str, offset: usize) -> Option<String> {
    let mut table = String::new();
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    let mut line_start = 0;
    for line in text.split_inclusive('\n') {
        let line_end = line_start + line.len();
        let content = line.split('#').next().unwrap_or("").trim();
        let header = content.starts_with('[');
        if header {
            let name = content.trim_matches(|c| c == '[' || c == ']').trim();
            if content.starts_with("[[") {
                let count = counts.entry(name.to_string()).or_insert(0);
                table = format!("{name}[{count}]");
                *count += 1;
            } else {
                table = name.to_string();
            }
        }
        if offset < line_end || line_end == text.len() {
            if header {
                return (!table.is_empty()).then_some(table);
            }
            let key = content.split('=').next().unwrap_or("").trim();
            if content.contains('=') && !key.is_empty() {
                return Some(join(&table, key));
            }
            return (!table.is_empty()).then_some(table);
        }
        line_start = line_end;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_name_the_innermost_key() {
        let text = "a = 1\n[b]\nc = [1, 2]\n[[d]]\ne = 1\n[[d]]\nf = { g = 2 }\n";
        let root = match DeTable::parse(text) {
            Ok(root) => root,
            Err(e) => panic!("{e}"),
        };
        let at = |needle: &str, nth: usize| {
            let start = text.match_indices(needle).nth(nth).map_or(0, |(i, _)| i);
            path_at(root.get_ref(), &(start..start + needle.len()))
        };
        assert_eq!(at("1", 0), "a");
        assert_eq!(at("[1, 2]", 0), "b.c");
        assert_eq!(at("2", 0), "b.c[1]");
        assert_eq!(at("e", 0), "d[0].e");
        assert_eq!(at("g", 0), "d[1].f.g");
        assert_eq!(at("[[d]]", 1), "d[1]");
    }

    #[test]
    fn syntax_errors_guess_the_key_of_their_line() {
        let text = "[vehicle]\nmass_kg = -\n[[obstacles]]\n[[obstacles]]\nradius = \n";
        let line = |n: usize| {
            text.split_inclusive('\n')
                .take(n)
                .map(str::len)
                .sum::<usize>()
        };
        assert_eq!(
            guess_key(text, line(1) + 10).as_deref(),
            Some("vehicle.mass_kg")
        );
        assert_eq!(guess_key(text, line(3)).as_deref(), Some("obstacles[1]"));
        assert_eq!(
            guess_key(text, line(4) + 8).as_deref(),
            Some("obstacles[1].radius")
        );
        assert_eq!(guess_key("x", 0).as_deref(), None);
    }
}
