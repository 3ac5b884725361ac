//! Standard output and standard error that report write errors instead of
//! panicking (`println!` panics on a closed pipe or a full disk).
//!
//! [`outln!`](crate::outln) and [`out!`](crate::out) write to stdout and
//! return early with [`Fail::Closed`] when the reader went away (EPIPE:
//! `meshseal verify ... | head -1`), or with [`Fail::Output`] on any other
//! write error (`> /dev/full`). Both end the tool with status 2; only the
//! second prints a message. [`warn`] writes one line to stderr and ignores
//! errors (there is nowhere left to report them).

use crate::fail::{Fail, Res};
use std::io::Write as _;

/// Write `s` to stdout and flush it, so that a write error shows here and
/// not at exit, where it would be lost.
pub fn write(s: &str) -> Res<()> {
    let mut o = std::io::stdout().lock();
    o.write_all(s.as_bytes())
        .and_then(|_| o.flush())
        .map_err(fail_of)
}

/// The [`Fail`] of a write error on stdout.
pub fn fail_of(e: std::io::Error) -> Fail {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        Fail::Closed
    } else {
        Fail::Output(format!("cannot write to standard output: {e}"))
    }
}

/// One line on stderr; errors are ignored.
pub fn warn(line: &str) {
    let mut e = std::io::stderr().lock();
    let _ = e.write_all(line.as_bytes());
    let _ = e.write_all(b"\n");
    let _ = e.flush();
}

/// `println!` that returns [`Fail`] from the calling function on a write error.
#[macro_export]
macro_rules! outln {
    () => {
        $crate::out::write("\n")?
    };
    ($($arg:tt)*) => {
        $crate::out::write(&format!("{}\n", format_args!($($arg)*)))?
    };
}

/// `print!` that returns [`Fail`] from the calling function on a write error.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out::write(&format!($($arg)*))?
    };
}
