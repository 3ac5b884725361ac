//! The one error type of the tool: a message, already naming the file and the
//! position, printed as one line on stderr with exit status 2 (and, with
//! `--json`, as `{"error": {"kind": ..., "message": ...}}` on stdout).

use crate::json::Json;
use std::fmt;

#[derive(Debug)]
pub enum Fail {
    /// Bad command line; the message ends with where to find help.
    Usage(String),
    /// Bad input file, key, parameter, or an output file that could not be written.
    Input(String),
    /// Standard output could not be written (a full disk, an I/O error).
    Output(String),
    /// Standard output was closed by its reader (EPIPE): nothing more to say.
    Closed,
}

pub type Res<T> = Result<T, Fail>;

impl Fail {
    /// The `kind` of the JSON error object: "usage", "input", "output" or "closed".
    pub fn kind(&self) -> &'static str {
        match self {
            Fail::Usage(_) => "usage",
            Fail::Input(_) => "input",
            Fail::Output(_) => "output",
            Fail::Closed => "closed",
        }
    }

    /// `{"error": {"kind": ..., "message": ...}}`.
    pub fn json(&self) -> Json {
        Json::obj(vec![(
            "error",
            Json::obj(vec![
                ("kind", Json::str(self.kind())),
                ("message", Json::str(self.to_string())),
            ]),
        )])
    }
}

impl fmt::Display for Fail {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fail::Usage(m) | Fail::Input(m) | Fail::Output(m) => f.write_str(m),
            Fail::Closed => f.write_str("standard output was closed"),
        }
    }
}

impl From<String> for Fail {
    fn from(m: String) -> Fail {
        Fail::Input(m)
    }
}

/// Shorthand for `Err(Fail::Usage(...))`.
pub fn usage<T>(msg: impl Into<String>) -> Res<T> {
    Err(Fail::Usage(msg.into()))
}
