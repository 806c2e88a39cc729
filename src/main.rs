//! The `wavepump` binary: parse the command line, run it, print the error chain.

// No function over 80 lines (clippy.toml's threshold; clippy counts code lines, comments and
// blanks aside); CI runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

use clap::Parser;
use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            // A message that already ends with its cause (`file: reason` over the I/O
            // error) prints the cause once.
            let mut shown = err.to_string();
            for cause in err.chain().skip(1) {
                let text = cause.to_string();
                if !shown.trim_end().ends_with(text.trim_end()) {
                    eprintln!("  caused by: {text}");
                }
                shown = text;
            }
            ExitCode::from(2)
        }
    }
}
