//! The configuration as RON text with every field's documentation as comments.
//!
//! The values are written by `ron`'s pretty printer (so they read back exactly, floats
//! included); the comments come from the JSON Schema that `schemars` derives from the doc
//! comments of the parameter structs (one source of truth: the docs a developer reads are
//! the comments a user reads). The printer's output is walked line by line with a stack of
//! the schemas of the structs and lists it is inside, and each `field: value` line gets its
//! field's description above it.

use serde_json::Value;

use super::Config;

/// Longest comment line, characters (indentation included).
const WIDTH: usize = 96;

/// The complete default configuration, documented: what `blendchair config defaults` writes.
pub fn defaults_text() -> String {
    annotated_text(&Config::default())
}

/// `config` as documented RON text that [`Config::parse`] reads back to the same value.
pub fn annotated_text(config: &Config) -> String {
    let pretty = ron::ser::PrettyConfig::new().indentor("    ".to_string());
    // A Config is plain numbers, booleans, options and lists: serialising it cannot fail.
    let body = ron::ser::to_string_pretty(config, pretty).unwrap_or_default();
    let schema = schemars::schema_for!(Config);
    let root = schema.as_value();
    let mut out = String::new();
    for line in [
        "blendchair parameters (RON). Every section and every field is optional: what is left",
        "out keeps its built-in value, at any depth. Apply with `--config FILE` (run, render,",
        "drive, detect, inspect, teach); a command-line flag given explicitly overrides the file.",
        &format!(
            "Written by `blendchair config defaults` (blendchair {}).",
            env!("CARGO_PKG_VERSION")
        ),
    ] {
        out.push_str("// ");
        out.push_str(line);
        out.push('\n');
    }
    // The struct or list each open bracket of the current line belongs to.
    let mut stack: Vec<Frame> = Vec::new();
    for line in body.lines() {
        let trimmed = line.trim_start();
        let indent = &line[..line.len() - trimmed.len()];
        if let Some((name, rest)) = field(trimmed) {
            let frame = stack.last();
            let quiet = frame.is_some_and(|f| f.quiet);
            let prop = frame
                .and_then(|f| f.schema.as_ref())
                .and_then(|s| s.get("properties"))
                .and_then(|p| p.get(name))
                .cloned();
            let resolved = prop.as_ref().map(|p| resolve(root, p));
            let doc = prop
                .as_ref()
                .and_then(description)
                .or_else(|| resolved.as_ref().and_then(description));
            if let Some(doc) = doc.filter(|_| !quiet) {
                push_comment(&mut out, indent, &doc);
            }
            out.push_str(line);
            out.push('\n');
            let opens = rest.trim_end_matches(',');
            if opens.ends_with('(') || opens.ends_with('[') {
                stack.push(Frame {
                    schema: resolved,
                    quiet,
                    elements: 0,
                });
            }
            continue;
        }
        out.push_str(line);
        out.push('\n');
        if trimmed == "(" || trimmed == "[" {
            // The root struct, or an element of a list: the list's item schema, documented
            // at the first element only.
            let frame = match stack.last_mut() {
                None => Frame {
                    schema: Some(root.clone()),
                    quiet: false,
                    elements: 0,
                },
                Some(list) => {
                    list.elements += 1;
                    Frame {
                        schema: list
                            .schema
                            .as_ref()
                            .and_then(|l| l.get("items"))
                            .map(|i| resolve(root, i)),
                        quiet: list.quiet || list.elements > 1,
                        elements: 0,
                    }
                }
            };
            stack.push(frame);
        } else if trimmed.starts_with(')') || trimmed.starts_with(']') {
            stack.pop();
        }
    }
    out
}

/// One open bracket of the printer's output.
struct Frame {
    /// The schema of the struct or list (None: not described).
    schema: Option<Value>,
    /// Inside a list element after the first: its fields were documented at the first.
    quiet: bool,
    /// Elements of this list seen so far.
    elements: usize,
}

/// `name: rest` when the line starts with a field name.
fn field(trimmed: &str) -> Option<(&str, &str)> {
    let (name, rest) = trimmed.split_once(": ")?;
    (!name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .then_some((name, rest))
}

/// A schema with its `$ref` followed (into the root's `$defs`).
fn resolve(root: &Value, schema: &Value) -> Value {
    match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => r
            .strip_prefix('#')
            .and_then(|p| root.pointer(p))
            .cloned()
            .unwrap_or(Value::Null),
        None => schema.clone(),
    }
}

fn description(schema: &Value) -> Option<String> {
    schema
        .get("description")
        .and_then(Value::as_str)
        .map(str::to_string)
}

/// `text` as `//` lines at `indent`, wrapped at [`WIDTH`]; paragraphs kept apart.
fn push_comment(out: &mut String, indent: &str, text: &str) {
    let room = WIDTH.saturating_sub(indent.len() + 3).max(40);
    for paragraph in text.split('\n') {
        let mut line = String::new();
        for word in paragraph.split_whitespace() {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > room {
                out.push_str(&format!("{indent}// {line}\n"));
                line.clear();
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        if line.is_empty() {
            out.push_str(&format!("{indent}//\n"));
        } else {
            out.push_str(&format!("{indent}// {line}\n"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_defaults_read_back_unchanged() {
        let text = defaults_text();
        assert_eq!(
            Config::parse(&text, "defaults.ron").unwrap(),
            Config::default()
        );
    }

    #[test]
    fn fields_carry_their_doc_comments_and_units() {
        let text = defaults_text();
        // A field of a nested section, with the unit its doc comment states.
        let at = text
            .find("sigma_multiplier:")
            .expect("the σ multiplier is written");
        let before = &text[..at];
        let comment = before.lines().rev().nth(1).unwrap_or_default();
        assert!(comment.trim_start().starts_with("//"), "{comment}");
        assert!(text.contains("// The tick: physics and actuation, Hz."));
        // Every `field:` line has a comment line right above it, except in the second and
        // later elements of a list (documented at the first).
        let lines: Vec<&str> = text.lines().collect();
        let undocumented: Vec<&str> = lines
            .windows(2)
            .filter(|w| field(w[1].trim_start()).is_some() && !w[0].trim_start().starts_with("//"))
            .map(|w| w[1].trim())
            .collect();
        let mounts = Config::default().ir.mounts.len();
        assert_eq!(
            undocumented.len(),
            3 * (mounts - 1),
            "fields without documentation: {undocumented:#?}"
        );
        assert!(
            undocumented
                .iter()
                .all(|l| ["x:", "y:", "yaw:"].iter().any(|f| l.starts_with(f)))
        );
    }
}
