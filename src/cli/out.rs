//! The command's lines on stdout and stderr, written so that a reader who stops reading
//! (`abm-fenicsx … | head`, a closed terminal) ends what is printed, not the command:
//! `println!` and `eprintln!` would panic there. The command's work is in its files and its
//! exit status says how it ended, whether or not its last line was read.
//!
//! [`say!`] writes a line on stdout: a closed pipe is not an error, any other write error is
//! (a full disk behind `> file`). [`warn!`] writes a line on stderr (notes, the error line):
//! when stderr cannot be written there is nowhere left to say so, and the exit status stands.

use anyhow::{Context, Result};
use std::fmt::Arguments;
use std::io::{self, Write};

/// What [`say!`] calls.
pub(crate) fn say_line(line: Arguments) -> Result<()> {
    match writeln!(io::stdout().lock(), "{line}") {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        r => r.context("writing to stdout"),
    }
}

/// What [`warn!`] calls.
pub(crate) fn warn_line(line: Arguments) {
    let _ = writeln!(io::stderr().lock(), "{line}");
}

/// A line on stdout, `println!`'s arguments; `Err` only for a write error other than a closed
/// pipe.
macro_rules! say {
    ($($arg:tt)*) => { $crate::cli::out::say_line(format_args!($($arg)*)) };
}

/// A line on stderr, `eprintln!`'s arguments.
macro_rules! warn {
    ($($arg:tt)*) => { $crate::cli::out::warn_line(format_args!($($arg)*)) };
}
