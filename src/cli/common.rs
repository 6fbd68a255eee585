//! Shared by the powertrain subcommands: `--vehicle NAME|FILE`, trace files, stdout.

use std::path::Path;

use anyhow::{Context, bail};

use crate::powertrain::{Vehicle, presets};

/// A preset if `spec` names one, else the vehicle file at `spec` (`.toml` is read as TOML,
/// anything else as JSON). The error for neither lists the presets.
pub fn resolve_vehicle(spec: &str) -> anyhow::Result<Vehicle> {
    if let Some(vehicle) = presets::get(spec) {
        return Ok(vehicle);
    }
    let path = Path::new(spec);
    if !path.is_file() {
        bail!(
            "unknown vehicle `{spec}`: not a preset ({}) and not a file",
            presets::names().join(", ")
        );
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read vehicle file {}", path.display()))?;
    let is_toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let vehicle = if is_toml {
        Vehicle::from_toml(&text)
    } else {
        Vehicle::from_json(&text)
    };
    vehicle.with_context(|| format!("vehicle file {}", path.display()))
}

/// Reads and parses a CSV trace file; errors name the file and line.
pub fn read_trace_file(path: &Path) -> anyhow::Result<crate::powertrain::DriveTrace> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read trace file {}", path.display()))?;
    Ok(super::trace_csv::parse_trace_csv(
        &text,
        &path.display().to_string(),
    )?)
}

/// Writes a command's output to stdout. A closed pipe (`ecoroute … | head`) ends the output
/// quietly instead of panicking as `println!` would.
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(e).context("cannot write to stdout")
        }
        _ => Ok(()),
    }
}
