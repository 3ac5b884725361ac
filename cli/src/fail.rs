//! The one error type of the tool: a message, already naming the file and the
//! position, printed as one line on stderr with exit status 2.

use std::fmt;

#[derive(Debug)]
pub enum Fail {
    /// Bad command line; the message ends with where to find help.
    Usage(String),
    /// Bad input file, key, parameter, or an output that could not be written.
    Input(String),
}

pub type Res<T> = Result<T, Fail>;

impl fmt::Display for Fail {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fail::Usage(m) | Fail::Input(m) => f.write_str(m),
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
