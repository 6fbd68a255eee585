//! `ecoroute route --graph FILE.graph --from LAT,LON --to LAT,LON [--via LAT,LON ...]
//! [--vehicle ..] [--driver ..] [--alternatives K] [--objective ..] [--signals ..] [--json]
//! [--plot DIR]`

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use clap::{Args as ClapArgs, ValueEnum};
use plotters::prelude::*;
use serde_json::{Value, json};

use crate::graph::RoadGraph;
use crate::ingest::{BuildOptions, NoProgress, build_from_file};
use crate::routing::{
    Include, Objective, RouteEngine, RouteRequest, RouteResponse, ScoredRoute, SignalPolicy,
};

use super::common::resolve_vehicle;
use super::synth::load_driver;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    Energy,
    Time,
    Distance,
    Cost,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SignalsArg {
    Worst,
    Best,
    Expected,
}

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Graph file from `ecoroute build`, or an OSM extract (`.osm.pbf`, `.osm`) to build
    /// on the fly
    #[arg(long)]
    pub graph: PathBuf,
    /// Origin as LAT,LON
    #[arg(long, allow_hyphen_values = true)]
    pub from: String,
    /// Destination as LAT,LON
    #[arg(long, allow_hyphen_values = true)]
    pub to: String,
    /// Points to pass through, in order, as LAT,LON (the drive stops at each)
    #[arg(long, allow_hyphen_values = true)]
    pub via: Vec<String>,
    /// Vehicle preset or JSON/TOML file
    #[arg(long, default_value = crate::powertrain::presets::DEFAULT_VEHICLE)]
    pub vehicle: String,
    /// Driver preset (calm, typical, unfamiliar, brisk) or JSON file
    #[arg(long, default_value = crate::synth::drivers::DEFAULT_DRIVER)]
    pub driver: String,
    /// Alternatives besides the best route (at most 5)
    #[arg(long, default_value_t = 0)]
    pub alternatives: usize,
    #[arg(long, value_enum, default_value = "energy")]
    pub objective: ObjectiveArg,
    /// With `--objective cost`: price of a kWh at the wall
    #[arg(long, default_value_t = 0.0)]
    pub price_per_kwh: f64,
    /// With `--objective cost`: price of a litre of fuel
    #[arg(long, default_value_t = 0.0)]
    pub price_per_litre: f64,
    /// With `--objective cost`: value of an hour of the driver's time
    #[arg(long, default_value_t = 0.0)]
    pub value_of_time_per_hour: f64,
    #[arg(long, value_enum, default_value = "expected")]
    pub signals: SignalsArg,
    /// Stop probability at a signal with `--signals expected`
    #[arg(long, default_value_t = 0.5)]
    pub stop_probability: f64,
    /// State of charge at departure (0, 1]; default: the vehicle's
    #[arg(long)]
    pub departure_soc: Option<f64>,
    /// How far a point may be from a road
    #[arg(long, default_value_t = crate::routing::DEFAULT_SNAP_RADIUS_M)]
    pub snap_radius_m: f64,
    /// Print `{"routes": [...]}` as JSON
    #[arg(long)]
    pub json: bool,
    /// Write each route's speed profile as DIR/route-N.svg
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Parses `LAT,LON` into `[lon, lat]`.
pub fn parse_lat_lon(flag: &str, text: &str) -> anyhow::Result<[f64; 2]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [lat, lon] = parts.as_slice() else {
        bail!("{flag} {text:?}: expected LAT,LON (two numbers and a comma)");
    };
    let lat: f64 = lat
        .parse()
        .with_context(|| format!("{flag} {text:?}: latitude {lat:?} is not a number"))?;
    let lon: f64 = lon
        .parse()
        .with_context(|| format!("{flag} {text:?}: longitude {lon:?} is not a number"))?;
    if !(lat.is_finite() && (-90.0..=90.0).contains(&lat)) {
        bail!("{flag} {text:?}: latitude {lat} is outside [-90, 90]");
    }
    if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
        bail!("{flag} {text:?}: longitude {lon} is outside [-180, 180]");
    }
    Ok([lon, lat])
}

/// Loads a graph file, or builds the graph of an OSM extract.
pub fn load_graph(path: &Path) -> anyhow::Result<RoadGraph> {
    let name = path.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".osm") || name.ends_with(".pbf") || name.ends_with(".xml") {
        let (graph, _) = build_from_file(path, &BuildOptions::default(), &mut NoProgress)
            .with_context(|| format!("building a graph from {}", path.display()))?;
        Ok(graph)
    } else {
        RoadGraph::load(path).with_context(|| format!("loading graph file {}", path.display()))
    }
}

fn route_json(rank: usize, r: &ScoredRoute) -> Value {
    json!({
        "rank": rank + 1,
        "kinds": r.kinds,
        "distance_m": r.distance_m,
        "duration_s": r.duration_s,
        "energy_wh": r.energy_wh,
        "ac_energy_wh": r.ac_energy_wh,
        "wh_per_km": r.wh_per_km,
        "fuel": r.fuel,
        "arrival_soc": r.arrival_soc,
        "stops_count": r.stops_count,
        "corners_count": r.corners_count,
        "corner_time_s": r.corner_time_s,
        "corner_energy_wh": r.corner_energy_wh,
        "savings_vs_fastest": r.savings_vs_fastest,
        "objective_cost": r.objective_cost,
        "breakdown": r.breakdown,
        "legs": r.legs.iter().map(|l| json!({
            "distance_m": l.distance_m,
            "duration_s": l.duration_s,
            "energy_wh": l.energy_wh,
        })).collect::<Vec<_>>(),
        "corners": r.corners,
        "stops": r.stops,
        "geometry": {"type": "LineString", "coordinates": r.geometry},
    })
}

fn print_text(resp: &RouteResponse, objective: ObjectiveArg) {
    println!(
        "{:>4}  {:<26} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7} {:>10}",
        "rank", "found by", "km", "min", "DC Wh", "AC Wh", "stops", "corners", "saved Wh"
    );
    for (i, r) in resp.routes.iter().enumerate() {
        let kinds: Vec<String> = r
            .kinds
            .iter()
            .map(|k| format!("{k:?}").to_lowercase())
            .collect();
        println!(
            "{:>4}  {:<26} {:>9.2} {:>9.1} {:>9.1} {:>9.1} {:>7.1} {:>7} {:>10.1}",
            i + 1,
            kinds.join(","),
            r.distance_m / 1000.0,
            r.duration_s / 60.0,
            r.energy_wh,
            r.ac_energy_wh,
            r.stops_count,
            r.corners_count,
            r.savings_vs_fastest.energy_wh
        );
    }
    println!("ranked by {objective:?} (lowest first)");
}

fn plot_profile(path: &Path, title: &str, r: &ScoredRoute) -> anyhow::Result<()> {
    let root = SVGBackend::new(path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_max = r.speed_profile.last().map_or(1.0, |p| p.t_s).max(1.0);
    let v_max = r
        .speed_profile
        .iter()
        .map(|p| p.v_mps)
        .fold(1.0f64, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t_max * 1.02, 0.0..v_max * 1.1)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("speed (m/s)")
        .draw()?;
    chart.draw_series(LineSeries::new(
        r.speed_profile.iter().map(|p| (p.t_s, p.v_mps)),
        BLUE.stroke_width(2),
    ))?;
    root.present()?;
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let mut waypoints = vec![parse_lat_lon("--from", &args.from)?];
    for v in &args.via {
        waypoints.push(parse_lat_lon("--via", v)?);
    }
    waypoints.push(parse_lat_lon("--to", &args.to)?);
    let vehicle = resolve_vehicle(&args.vehicle)?;
    let driver = load_driver(&args.driver)?;
    let graph = load_graph(&args.graph)?;
    let engine = RouteEngine::new(Arc::new(graph))?;
    let mut req = RouteRequest::new(waypoints, vehicle, driver);
    req.alternatives = args.alternatives;
    req.objective = match args.objective {
        ObjectiveArg::Energy => Objective::Energy,
        ObjectiveArg::Time => Objective::Time,
        ObjectiveArg::Distance => Objective::Distance,
        ObjectiveArg::Cost => Objective::Cost {
            price_per_kwh: args.price_per_kwh,
            price_per_litre: args.price_per_litre,
            value_of_time_per_hour: args.value_of_time_per_hour,
        },
    };
    req.signals = match args.signals {
        SignalsArg::Worst => SignalPolicy::Worst,
        SignalsArg::Best => SignalPolicy::Best,
        SignalsArg::Expected => SignalPolicy::Expected {
            stop_probability: args.stop_probability,
        },
    };
    req.departure_soc = args.departure_soc;
    req.snap_radius_m = args.snap_radius_m;
    req.include = Include {
        geometry: true,
        annotations: false,
        events: true,
        speed_profile: args.plot.is_some(),
        breakdown: true,
        steps: false,
    };
    let resp = engine.route(&req)?;
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create plot folder {}", dir.display()))?;
        for (i, r) in resp.routes.iter().enumerate() {
            let path = dir.join(format!("route-{}.svg", i + 1));
            let title = format!(
                "route {}: {:.2} km, {:.0} s, {:.0} Wh",
                i + 1,
                r.distance_m / 1000.0,
                r.duration_s,
                r.energy_wh
            );
            plot_profile(&path, &title, r)
                .with_context(|| format!("cannot draw {}", path.display()))?;
        }
    }
    if args.json {
        let routes: Vec<Value> = resp
            .routes
            .iter()
            .enumerate()
            .map(|(i, r)| route_json(i, r))
            .collect();
        let out = json!({"routes": routes, "waypoints": resp.waypoints});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_text(&resp, args.objective);
    }
    Ok(())
}
