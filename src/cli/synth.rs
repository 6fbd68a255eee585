//! `ecoroute synth`: a route scenario in, a synthesized drive and its energy out, with
//! what each corner costs; optionally the trace as CSV and a plot.
//!
//! `ecoroute synth-horizon`: thesis Figures 2-17/2-18, a single corner's share of a
//! stretch's energy against the straight road either side.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use plotters::prelude::*;
use serde::Serialize;

use super::common::{print_stdout, resolve_vehicle};
use crate::powertrain::{self, EnergyAccumulator};
use crate::synth::{
    self, CornerModel, CornerPenalty, Driver, HorizonPoint, Scenario, StepOptions, SynthTrace,
    drivers,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario JSON (see docs/model.md, "Scenarios").
    #[arg(long)]
    pub scenario: PathBuf,
    /// A built-in vehicle name or a vehicle file (.json or .toml).
    #[arg(long, default_value = crate::powertrain::presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// A driver preset (calm, typical, unfamiliar, brisk) or a driver JSON file.
    #[arg(long, default_value = crate::synth::drivers::DEFAULT_DRIVER)]
    pub driver: String,
    /// Override the driver's corner model: 9 (clothoid, default) or 7.
    #[arg(long)]
    pub corner_model: Option<String>,
    /// Sample step of the trace, seconds.
    #[arg(long, default_value_t = 0.1)]
    pub dt: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the trace in the CSV form `ecoroute cycle` reads.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw speed, curvature, lateral and longitudinal acceleration against time and
    /// distance (SVG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct HorizonArgs {
    /// A built-in vehicle name or a vehicle file (.json or .toml).
    #[arg(long, default_value = crate::powertrain::presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// A driver preset or a driver JSON file.
    #[arg(long, default_value = crate::synth::drivers::DEFAULT_DRIVER)]
    pub driver: String,
    /// Print the points as JSON.
    #[arg(long)]
    pub json: bool,
    /// Draw the corner's share against the straight length (SVG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Loads a driver preset by name, or a driver JSON file.
pub fn load_driver(spec: &str) -> anyhow::Result<Driver> {
    if let Some(driver) = drivers::get(spec) {
        return Ok(driver);
    }
    let path = Path::new(spec);
    if !path.exists() {
        bail!(
            "driver {spec:?} is neither a preset ({}) nor a file",
            drivers::names().join(", ")
        );
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {spec}"))?;
    let driver: Driver =
        serde_json::from_str(&text).with_context(|| format!("driver file {spec}"))?;
    driver
        .validate()
        .with_context(|| format!("driver file {spec}"))?;
    Ok(driver)
}

#[derive(Debug, Serialize)]
struct Report<'a> {
    scenario: Option<&'a str>,
    vehicle: &'a str,
    driver: &'a Driver,
    dt_s: f64,
    duration_s: f64,
    distance_m: f64,
    dc_wh: f64,
    ac_wh: f64,
    dc_wh_per_mi: f64,
    ac_wh_per_mi: f64,
    dc_wh_per_km: f64,
    ac_wh_per_km: f64,
    final_soc: Option<f64>,
    infeasible_steps: u64,
    breakdown: powertrain::Breakdown,
    corners: &'a [CornerPenalty],
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.dt.is_finite() && args.dt > 0.0 && args.dt <= 10.0) {
        bail!("--dt {} must be in (0, 10] seconds", args.dt);
    }
    let text = std::fs::read_to_string(&args.scenario)
        .with_context(|| format!("reading {}", args.scenario.display()))?;
    let scenario =
        Scenario::from_json(&text).with_context(|| format!("{}", args.scenario.display()))?;
    let road = scenario
        .to_road()
        .with_context(|| format!("{}", args.scenario.display()))?;
    let vehicle = resolve_vehicle(&args.vehicle)?;
    let mut driver = load_driver(&args.driver)?;
    if let Some(model) = &args.corner_model {
        driver.corner_model = CornerModel::parse(model)
            .with_context(|| format!("--corner-model {model:?}: use 9 or 7"))?;
    }

    let plan = synth::plan(&road, &driver)?;
    let sampled = plan.sample(args.dt);
    // The totals are those of the sampled trace, so `ecoroute cycle` on the CSV agrees.
    let result = powertrain::simulate(&vehicle, &sampled.trace)?;
    let fresh = EnergyAccumulator::new(&vehicle)?;
    let options = StepOptions {
        max_step_s: args.dt,
        ..StepOptions::default()
    };
    let corners = synth::corner_penalties(&road, &driver, &fresh, options)?;

    if let Some(path) = &args.csv {
        write_csv(path, &sampled).with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        let title = scenario
            .name
            .clone()
            .unwrap_or_else(|| args.scenario.display().to_string());
        plot_trace(path, &title, &sampled)
            .with_context(|| format!("plotting {}", path.display()))?;
    }

    let report = Report {
        scenario: scenario.name.as_deref(),
        vehicle: &vehicle.name,
        driver: &driver,
        dt_s: args.dt,
        duration_s: result.duration_s,
        distance_m: result.distance_m,
        dc_wh: result.dc_wh,
        ac_wh: result.ac_wh,
        dc_wh_per_mi: result.dc_wh_per_mi,
        ac_wh_per_mi: result.ac_wh_per_mi,
        dc_wh_per_km: result.dc_wh_per_km,
        ac_wh_per_km: result.ac_wh_per_km,
        final_soc: result.final_soc,
        infeasible_steps: result.infeasible.count,
        breakdown: result.breakdown,
        corners: &corners,
    };
    let text = if args.json {
        serde_json::to_string_pretty(&report)? + "\n"
    } else {
        table(&report)
    };
    print_stdout(&text)
}

fn table(report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "scenario      {}", report.scenario.unwrap_or("-"));
    let _ = writeln!(out, "vehicle       {}", report.vehicle);
    let _ = writeln!(
        out,
        "duration      {:.1} s over {:.1} m",
        report.duration_s, report.distance_m
    );
    let _ = writeln!(
        out,
        "energy        {:.1} DC Wh ({:.1} DC Wh/mi), {:.1} AC Wh ({:.1} AC Wh/mi)",
        report.dc_wh, report.dc_wh_per_mi, report.ac_wh, report.ac_wh_per_mi
    );
    if report.infeasible_steps > 0 {
        let _ = writeln!(
            out,
            "WARNING       {} steps beyond the vehicle's limits",
            report.infeasible_steps
        );
    }
    let b = &report.breakdown;
    for (name, wh) in [
        ("aerodynamic", b.aerodynamic_wh),
        ("rolling", b.rolling_wh),
        ("grade up", b.grade_up_wh),
        ("grade down", b.grade_down_wh),
        ("cornering", b.cornering_wh),
        ("inertia", b.inertia_wh),
        ("motor loss", b.motor_loss_wh),
        ("battery loss", b.battery_loss_wh),
        ("accessories", b.accessories_wh),
        ("regen", b.regen_recovered_wh),
        ("friction brake", b.friction_braking_wh),
    ] {
        let _ = writeln!(out, "  {name:<15} {wh:>9.2} Wh");
    }
    if !report.corners.is_empty() {
        let _ = writeln!(
            out,
            "corner  at_m     radius_m angle  v_t m/s  slows  +time s  +DC Wh  +DC Wh/mi"
        );
        for c in report.corners {
            let _ = writeln!(
                out,
                "{:<7} {:<8.1} {:<8.1} {:<6.1} {:<8.2} {:<6} {:<8.2} {:<7.2} {:.2}",
                c.index,
                c.at_m,
                c.radius_m,
                c.angle_deg,
                c.speed_mps,
                if c.slows { "yes" } else { "no" },
                c.time_s,
                c.dc_wh,
                c.dc_wh_per_mi
            );
        }
    }
    out
}

fn write_csv(path: &Path, sampled: &SynthTrace) -> anyhow::Result<()> {
    let mut writer = csv::Writer::from_path(path)?;
    writer.write_record([
        "time_s",
        "speed_mps",
        "grade",
        "lat_accel_mps2",
        "distance_m",
        "curvature_per_m",
        "long_accel_mps2",
    ])?;
    let t = &sampled.trace;
    for i in 0..t.len() {
        writer.write_record([
            format!("{:.4}", t.time_s[i]),
            format!("{:.6}", t.speed_mps[i]),
            format!("{:.6}", t.grade[i]),
            format!("{:.6}", t.lat_accel_mps2[i]),
            format!("{:.4}", sampled.distance_m[i]),
            format!("{:.8}", sampled.curvature_per_m[i]),
            format!("{:.6}", sampled.long_accel_mps2[i]),
        ])?;
    }
    writer.flush()?;
    Ok(())
}

/// Range of `values` with a little headroom, never empty.
fn padded_range(values: &[f64]) -> std::ops::Range<f64> {
    let (low, high) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if !low.is_finite() || !high.is_finite() {
        return 0.0..1.0;
    }
    let span = (high - low).max(1e-6);
    let low = if low >= 0.0 { 0.0 } else { low - 0.05 * span };
    low..high + 0.05 * span
}

/// Speed, curvature, lateral, longitudinal and resultant acceleration (rows) against time
/// and distance (columns), as thesis Figures 2-4, 2-6, 2-8 and 3-14…3-21 show them.
pub fn plot_trace(path: &Path, title: &str, sampled: &SynthTrace) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, (1400, 1800)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 24))?;
    // Figure 2-8/2-9: the resultant shows whether turning and braking overlap.
    let resultant: Vec<f64> = sampled
        .trace
        .lat_accel_mps2
        .iter()
        .zip(&sampled.long_accel_mps2)
        .map(|(lat, long)| lat.hypot(*long))
        .collect();
    let rows: [(&str, &str, &[f64], RGBColor); 5] = [
        ("speed", "m/s", &sampled.trace.speed_mps, BLUE),
        ("curvature", "1/m", &sampled.curvature_per_m, MAGENTA),
        (
            "lateral acceleration",
            "m/s²",
            &sampled.trace.lat_accel_mps2,
            RED,
        ),
        (
            "longitudinal acceleration",
            "m/s²",
            &sampled.long_accel_mps2,
            RGBColor(0, 140, 0),
        ),
        ("resultant acceleration", "m/s²", &resultant, BLACK),
    ];
    let areas = root.split_evenly((rows.len(), 2));
    let columns: [(&str, &[f64]); 2] = [
        ("time (s)", &sampled.trace.time_s),
        ("distance (m)", &sampled.distance_m),
    ];
    for (cell, area) in areas.iter().enumerate() {
        let (name, unit, ys, colour) = rows[cell / 2];
        let (x_name, xs) = columns[cell % 2];
        let x_range = padded_range(xs);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{name} vs {x_name}"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x_range.end, padded_range(ys))?;
        chart
            .configure_mesh()
            .x_desc(x_name)
            .y_desc(unit)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        chart.draw_series(LineSeries::new(
            xs.iter().copied().zip(ys.iter().copied()),
            colour.stroke_width(2),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// The two cases of thesis Figures 2-17 (90 km/h) and 2-18 (40 km/h).
pub fn horizon_cases() -> [(&'static str, f64, synth::Corner); 2] {
    [
        (
            "40 km/h, 90° corner of 30 m",
            40.0 / 3.6,
            synth::Corner {
                at_m: 0.0,
                radius_m: 30.0,
                angle_deg: 90.0,
                speed_mps: None,
            },
        ),
        (
            "90 km/h, 45° curve of 400 m",
            90.0 / 3.6,
            synth::Corner {
                at_m: 0.0,
                radius_m: 400.0,
                angle_deg: 45.0,
                speed_mps: None,
            },
        ),
    ]
}

/// Straight lengths either side of the corner for the horizon sweep.
pub fn horizon_straights_m() -> Vec<f64> {
    (1..=40).map(|i| f64::from(i) * 25.0).collect()
}

#[derive(Debug, Serialize)]
struct HorizonCase<'a> {
    case: &'a str,
    cruise_mps: f64,
    corner: synth::Corner,
    points: Vec<HorizonPoint>,
}

pub fn run_horizon(args: HorizonArgs) -> anyhow::Result<()> {
    let vehicle = resolve_vehicle(&args.vehicle)?;
    let driver = load_driver(&args.driver)?;
    let fresh = EnergyAccumulator::new(&vehicle)?;
    let straights = horizon_straights_m();
    let mut cases = Vec::new();
    for (case, cruise_mps, corner) in horizon_cases() {
        let points = synth::distance_horizon(
            cruise_mps,
            corner,
            &straights,
            &driver,
            &fresh,
            StepOptions::default(),
        )?;
        cases.push(HorizonCase {
            case,
            cruise_mps,
            corner,
            points,
        });
    }
    if let Some(path) = &args.plot {
        plot_horizon(path, &cases).with_context(|| format!("plotting {}", path.display()))?;
    }
    let mut text = String::new();
    if args.json {
        text = serde_json::to_string_pretty(&cases)? + "\n";
    } else {
        for case in &cases {
            let _ = writeln!(text, "{}", case.case);
            for p in &case.points {
                let _ = writeln!(
                    text,
                    "  {:>6.0} m  {:>6.2} %",
                    p.straight_m,
                    100.0 * p.share
                );
            }
        }
    }
    print_stdout(&text)
}

fn plot_horizon(path: &Path, cases: &[HorizonCase]) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let max_x = cases
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.straight_m))
        .fold(0.0, f64::max);
    let shares: Vec<f64> = cases
        .iter()
        .flat_map(|c| c.points.iter().map(|p| 100.0 * p.share))
        .collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Distance horizon: a corner's share of the stretch's energy",
            ("sans-serif", 22),
        )
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..max_x, padded_range(&shares))?;
    chart
        .configure_mesh()
        .x_desc("straight road either side of the corner (m)")
        .y_desc("share of DC energy (%)")
        .draw()?;
    for (case, colour) in cases.iter().zip([RED, BLUE]) {
        chart
            .draw_series(LineSeries::new(
                case.points.iter().map(|p| (p.straight_m, 100.0 * p.share)),
                colour.stroke_width(2),
            ))?
            .label(case.case)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    root.present()?;
    Ok(())
}
