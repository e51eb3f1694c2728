//! The `dragnet` command line: stage commands (`pack`, …) and store commands (`log`, `show`,
//! `verify`, `export`). Thin: it parses arguments, calls the library and prints.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
