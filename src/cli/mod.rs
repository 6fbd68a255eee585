//! Command line: one subcommand per file, each with its own `Args` and `run`.
//!
//! `anyhow` lives here, at the binary's edge; the library modules return their own
//! `thiserror` enums.

pub mod keys;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "ecoroute",
    version,
    about = "Eco-routing: which way costs the least energy"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Manage tenants' API keys (create, revoke, list).
    Keys(keys::Args),
}

/// Parses the process arguments and runs the chosen subcommand.
pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Keys(args) => keys::run(args),
    }
}
