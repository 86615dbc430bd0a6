//! `mcplan`: multi-contact motion planning for humanoids from human demonstrations.
//!
//! This binary is the edge of the program: it parses arguments, reads and writes files,
//! and turns errors into one line on stderr and a non-zero exit code. Everything else lives
//! in the library crates.

mod args;
mod commands;
mod io;

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = match args::Cli::try_parse_from(args::negative_lists_joined(std::env::args_os())) {
        Ok(a) => a,
        Err(e) => {
            // Help and version go to stdout with success; usage errors keep clap's format.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match commands::run(&args) {
        Ok(output) => {
            let mut stdout = std::io::stdout().lock();
            // Output is built whole before printing, so a failure never leaves half of it.
            if stdout
                .write_all(output.as_bytes())
                .and_then(|_| stdout.flush())
                .is_err()
            {
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            if let Some(partial) = e.downcast_ref::<commands::Partial>() {
                let mut stdout = std::io::stdout().lock();
                let _ = stdout.write_all(partial.output.as_bytes()).and_then(|_| stdout.flush());
            }
            let message = format!("{e:#}").replace('\n', " ");
            eprintln!("mcplan: {message}");
            ExitCode::from(1)
        }
    }
}
