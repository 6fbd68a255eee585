//! The `ecoroute` binary: the command line's edge, where errors become messages.

use std::process::ExitCode;

fn main() -> ExitCode {
    match ecoroute::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
