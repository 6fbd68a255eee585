//! `ecoroute cycle TRACE.csv [--vehicle NAME|FILE] [--json]`: the energy of one drive trace.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::common::{print_stdout, read_trace_file, resolve_vehicle};
use crate::powertrain::{SimResult, Vehicle, simulate};

#[derive(Debug, Args)]
pub struct CycleArgs {
    /// CSV with a header: time_s, speed_mps, optional grade (rise/run) and lat_accel_mps2.
    pub trace: PathBuf,
    /// A preset name or a JSON/TOML vehicle file.
    #[arg(long, default_value = crate::powertrain::presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: CycleArgs) -> anyhow::Result<()> {
    let vehicle = resolve_vehicle(&args.vehicle)?;
    let trace = read_trace_file(&args.trace)?;
    let result = simulate(&vehicle, &trace)
        .with_context(|| format!("simulating {}", args.trace.display()))?;
    if args.json {
        print_stdout(&(serde_json::to_string_pretty(&result)? + "\n"))
    } else {
        print_stdout(&table(&vehicle, &result))
    }
}

/// The human-readable form of a result.
pub fn table(vehicle: &Vehicle, r: &SimResult) -> String {
    let mut s = String::new();
    let mut row = |label: &str, value: String| {
        let _ = writeln!(s, "{label:<24} {value:>14}");
    };
    row("vehicle", vehicle.name.clone());
    row("distance", format!("{:.1} m", r.distance_m));
    row("duration", format!("{:.1} s", r.duration_s));
    if let Some(fuel) = &r.fuel {
        row("fuel", format!("{:.3} L", fuel.litres));
        row("fuel per 100 km", format!("{:.2} L", fuel.l_per_100km));
        row("CO2", format!("{:.0} g", fuel.co2_g));
    } else {
        row("DC energy", format!("{:.1} Wh", r.dc_wh));
        row("AC energy", format!("{:.1} Wh", r.ac_wh));
        row("DC per mile", format!("{:.1} Wh/mi", r.dc_wh_per_mi));
        row("AC per mile", format!("{:.1} Wh/mi", r.ac_wh_per_mi));
        row("DC per km", format!("{:.1} Wh/km", r.dc_wh_per_km));
        row("AC per km", format!("{:.1} Wh/km", r.ac_wh_per_km));
    }
    if let Some(soc) = r.final_soc {
        row("final SOC", format!("{:.2} %", soc * 100.0));
    }
    if let Some(i) = r.peak_current_a {
        row("peak battery current", format!("{i:.1} A"));
    }
    row("infeasible steps", r.infeasible.count.to_string());
    let b = &r.breakdown;
    let _ = writeln!(s, "breakdown (Wh):");
    for (label, wh) in [
        ("aerodynamic", b.aerodynamic_wh),
        ("rolling", b.rolling_wh),
        ("grade up", b.grade_up_wh),
        ("grade down", b.grade_down_wh),
        ("cornering", b.cornering_wh),
        ("inertia", b.inertia_wh),
        ("motor/engine loss", b.motor_loss_wh),
        ("battery loss", b.battery_loss_wh),
        ("accessories", b.accessories_wh),
        ("regen recovered", b.regen_recovered_wh),
        ("friction braking", b.friction_braking_wh),
        ("total (from the store)", b.total_wh()),
    ] {
        let _ = writeln!(s, "  {label:<22} {wh:>14.2}");
    }
    s
}
