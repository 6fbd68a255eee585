//! Command line: one subcommand per file, each with its own `Args` and `run`.
//!
//! `anyhow` lives here, at the binary's edge; the library modules return their own
//! `thiserror` enums.

pub mod build;
pub mod inspect;
pub mod route;
pub mod serve;

use clap::{Parser, Subcommand};

pub mod calibrate;
pub mod common;
pub mod cycle;
pub mod keys;
pub mod openapi;
pub mod synth;
pub mod telemetry;
pub mod trace_csv;
pub mod worker;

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
    /// Energy of a drive trace (CSV) for a vehicle.
    Cycle(cycle::CycleArgs),
    /// Fit vehicle parameters to measured AC Wh/mi on drive traces.
    Calibrate(calibrate::CalibrateArgs),
    /// Print the HTTP API's OpenAPI document (YAML; `--json` for JSON).
    Openapi(openapi::Args),
    /// Build a road graph file from an OSM extract
    Build(build::Args),
    /// Export curves or stops of a graph file as GeoJSON
    Inspect(inspect::Args),
    /// Serve the HTTP API (native /v1 and OSRM-compatible endpoints).
    Serve(Box<serve::Args>),
    /// Ranked routes between points, each driven in simulation and scored
    Route(route::Args),
    /// Synthesize a drive along a route scenario and score it (velocity synthesis).
    Synth(synth::Args),
    /// A single corner's share of a stretch's energy against the straights either side.
    SynthHorizon(synth::HorizonArgs),
    /// Manage tenants' API keys (create, revoke, list).
    Keys(keys::Args),
    /// Run fleet jobs from the database queue (no HTTP).
    Worker(worker::Args),
}

/// Parses the process arguments and runs the chosen subcommand.
pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Cycle(args) => cycle::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Openapi(args) => openapi::run(args),
        Command::Build(args) => build::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Serve(args) => serve::run(*args),
        Command::Route(args) => route::run(args),
        Command::Synth(args) => synth::run(args),
        Command::SynthHorizon(args) => synth::run_horizon(args),
        Command::Keys(args) => keys::run(args),
        Command::Worker(args) => worker::run(args),
    }
}
