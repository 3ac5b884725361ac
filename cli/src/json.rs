//! Just enough JSON output for reports (no parsing), so the tool needs no
//! serialization framework. Objects keep their field order.

use std::fmt::Write as _;

pub enum Json {
    Null,
    Bool(bool),
    Int(i64),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(Vec<(&'static str, Json)>),
}

impl Json {
    pub fn obj(fields: Vec<(&'static str, Json)>) -> Json {
        Json::Obj(fields)
    }

    pub fn str(s: impl Into<String>) -> Json {
        Json::Str(s.into())
    }

    pub fn uint(v: usize) -> Json {
        Json::Int(v as i64)
    }

    pub fn nums(v: &[f64]) -> Json {
        Json::Arr(v.iter().map(|&x| Json::Num(x)).collect())
    }

    /// Indented with two spaces; arrays of scalars stay on one line.
    pub fn pretty(&self) -> String {
        let mut s = String::new();
        self.write(&mut s, 0);
        s.push('\n');
        s
    }

    fn write(&self, s: &mut String, indent: usize) {
        match self {
            Json::Null => s.push_str("null"),
            Json::Bool(b) => s.push_str(if *b { "true" } else { "false" }),
            Json::Int(i) => {
                let _ = write!(s, "{i}");
            }
            // `{}` of a finite f64 is a valid JSON number and round-trips;
            // JSON has no NaN or infinity, so those become null.
            Json::Num(x) if x.is_finite() => {
                let _ = write!(s, "{x}");
            }
            Json::Num(_) => s.push_str("null"),
            Json::Str(t) => escape(s, t),
            Json::Arr(items) => {
                let flat = items
                    .iter()
                    .all(|i| !matches!(i, Json::Arr(_) | Json::Obj(_)));
                s.push('[');
                for (k, item) in items.iter().enumerate() {
                    if k > 0 {
                        s.push(',');
                        if flat {
                            s.push(' ');
                        }
                    }
                    if !flat {
                        newline(s, indent + 1);
                    }
                    item.write(s, indent + 1);
                }
                if !flat && !items.is_empty() {
                    newline(s, indent);
                }
                s.push(']');
            }
            Json::Obj(fields) => {
                s.push('{');
                for (k, (name, v)) in fields.iter().enumerate() {
                    if k > 0 {
                        s.push(',');
                    }
                    newline(s, indent + 1);
                    escape(s, name);
                    s.push_str(": ");
                    v.write(s, indent + 1);
                }
                if !fields.is_empty() {
                    newline(s, indent);
                }
                s.push('}');
            }
        }
    }
}

fn newline(s: &mut String, indent: usize) {
    s.push('\n');
    for _ in 0..indent {
        s.push_str("  ");
    }
}

fn escape(s: &mut String, t: &str) {
    s.push('"');
    for c in t.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\r' => s.push_str("\\r"),
            '\t' => s.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(s, "\\u{:04x}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pretty_output() {
        let j = Json::obj(vec![
            ("a", Json::Bool(true)),
            ("b", Json::Arr(vec![Json::Int(1), Json::Int(2)])),
            ("c", Json::str("q\"\n\u{1}")),
            ("d", Json::Arr(vec![Json::obj(vec![("x", Json::Num(0.5))])])),
            ("e", Json::Num(f64::NAN)),
        ]);
        assert_eq!(
            j.pretty(),
            "{\n  \"a\": true,\n  \"b\": [1, 2],\n  \"c\": \"q\\\"\\n\\u0001\",\n  \"d\": [\n    {\n      \"x\": 0.5\n    }\n  ],\n  \"e\": null\n}\n"
        );
    }
}
