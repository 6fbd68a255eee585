//! `ecoroute build EXTRACT.osm.pbf -o FILE.graph [--srtm DIR] [--json]`

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};

use crate::graph::io::{GraphMeta, file_sha256};
use crate::ingest::{
    BuildOptions, BuildSummary, Phase, Progress, build_from_file, peak_memory_kib,
};

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// OSM extract: `.osm.pbf`, or OSM XML (`.osm`)
    pub extract: PathBuf,
    /// Graph file to write
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Folder of SRTM tiles (1 or 3 arc-second, `.hgt` or `.hgt.zip`) for heights and grades
    #[arg(long)]
    pub srtm: Option<PathBuf>,
    /// Keep the smoothed DEM's grades where a road comes out steeper than its class is
    /// built to (for a DEM accurate to a metre, such as LiDAR; see docs/model.md, "Grades")
    #[arg(long = "unlimited-grades", requires = "srtm")]
    pub unlimited_grades: bool,
    /// GeoJSON FeatureCollection of Point features: charging stations to store in the
    /// graph besides the extract's `amenity=charging_station` (see docs/ev.md)
    #[arg(long = "charging-stations", value_name = "FILE")]
    pub charging_stations: Option<PathBuf>,
    /// Print the summary as JSON on stdout
    #[arg(long)]
    pub json: bool,
}

/// Reads a stations file and snaps its stations onto `graph`; the error names the file
/// and the feature.
pub fn add_station_file(
    graph: &mut crate::graph::RoadGraph,
    path: &std::path::Path,
) -> anyhow::Result<crate::graph::stations::StationSummary> {
    let stations = crate::graph::stations::read_geojson(path)?;
    Ok(graph.add_charging_stations(&stations))
}

/// Progress bars on stderr, one per phase.
struct Bars {
    bar: Option<ProgressBar>,
}

impl Progress for Bars {
    fn start(&mut self, phase: Phase, total: u64) {
        let bar = ProgressBar::new(total);
        let style = ProgressStyle::with_template("{prefix:>22} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(phase.name());
        self.bar = Some(bar);
    }
    fn advance(&mut self, n: u64) {
        if let Some(b) = &self.bar {
            b.inc(n);
        }
    }
    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish();
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let options = BuildOptions {
        srtm_dir: args.srtm.clone(),
        unlimited_grades: args.unlimited_grades,
    };
    let (mut graph, mut summary) = if std::io::stderr().is_terminal() {
        build_from_file(&args.extract, &options, &mut Bars { bar: None })
    } else {
        build_from_file(&args.extract, &options, &mut crate::ingest::NoProgress)
    }
    .with_context(|| format!("building a graph from {}", args.extract.display()))?;
    if let Some(path) = &args.charging_stations {
        let added = add_station_file(&mut graph, path)?;
        let s = &mut summary.charging_stations;
        s.found += added.found;
        s.kept += added.kept;
        s.off_road += added.off_road;
        s.with_power += added.with_power;
    }
    let meta = GraphMeta {
        source_sha256: file_sha256(&args.extract)
            .with_context(|| format!("checksumming {}", args.extract.display()))?,
        options,
    };
    graph.write_to(&args.output, &meta)?;
    let seconds = started.elapsed().as_secs_f64();
    let peak_kib = peak_memory_kib();
    if args.json {
        let mut value = serde_json::to_value(&summary)?;
        if let Some(obj) = value.as_object_mut() {
            // The build's own time is `seconds`; this adds checksumming and writing the file.
            obj.insert("total_seconds".into(), serde_json::json!(seconds));
            obj.insert("peak_memory_kib".into(), serde_json::json!(peak_kib));
            obj.insert(
                "output".into(),
                serde_json::json!(args.output.display().to_string()),
            );
        }
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        print_summary(&summary, seconds, peak_kib, &args.output);
    }
    Ok(())
}

fn print_summary(s: &BuildSummary, seconds: f64, peak_kib: Option<u64>, output: &std::path::Path) {
    println!("wrote {}", output.display());
    println!(
        "nodes {}  edges {}  road {:.1} km  ferry {:.1} km ({} edges)",
        s.nodes, s.edges, s.road_km, s.ferry_km, s.ferry_edges
    );
    let c = &s.curves;
    println!(
        "curves {}: <50 m {}, 50-100 m {}, 100-200 m {}, 200-500 m {}, >=500 m {}",
        c.total,
        c.under_50_m,
        c.from_50_to_100_m,
        c.from_100_to_200_m,
        c.from_200_to_500_m,
        c.from_500_m
    );
    let cs = &s.charging_stations;
    println!(
        "charging stations {}: {} on the roads ({} with a tagged power), {} farther than {} m from a road",
        cs.found,
        cs.kept,
        cs.with_power,
        cs.off_road,
        crate::graph::stations::MAX_STATION_SNAP_M
    );
    let t = &s.stops;
    println!(
        "stops {}: stop {}, give_way {}, traffic_signals {}, signalled_crossing {}, level_crossing {}, mini_roundabout {} ({} controlled edges; {} off the network, {} in dropped parts)",
        t.total(),
        t.stop,
        t.give_way,
        t.traffic_signals,
        t.signalled_crossing,
        t.level_crossing,
        t.mini_roundabout,
        s.controlled_edges,
        s.stops_off_network,
        s.stops_in_dropped_components
    );
    println!(
        "turn restrictions {} (via-way skipped {}, unmatched {}: {} missing, {} no such turn, {} ambiguous; other skipped {})",
        s.restrictions,
        s.read.restrictions_via_way_skipped,
        s.restrictions_unmatched,
        s.restrictions_missing,
        s.restrictions_no_such_turn,
        s.restrictions_ambiguous,
        s.read.restrictions_other_skipped
    );
    let d = &s.dropped;
    println!(
        "dropped outside the largest strongly connected component: {} components, {} nodes, {} edges, {:.2} km",
        d.components, d.nodes, d.edges, d.road_km
    );
    if let Some(e) = &s.elevation {
        let spot = |h: Option<crate::ingest::SpotHeight>| {
            h.map_or("-".to_string(), |h| {
                // round() + 0.0 prints a height just under zero as 0, not -0.
                format!(
                    "{:.0} m at {:.5},{:.5}",
                    h.elevation_m.round() + 0.0,
                    h.lon,
                    h.lat
                )
            })
        };
        println!(
            "elevation from {} tile(s): {:.1} % of {} vertices on terrain heights, {} interpolated (void or no tile), {} on bridges/tunnels; highest {}, lowest {}",
            e.tiles,
            100.0 * e.terrain_share,
            e.vertices,
            e.interpolated,
            e.on_structures,
            spot(e.highest),
            spot(e.lowest)
        );
    }
    let phases: Vec<String> = s
        .phase_seconds
        .iter()
        .map(|(n, t)| format!("{n} {t:.3}s"))
        .collect();
    println!("phases: {}", phases.join(", "));
    match peak_kib {
        Some(k) => println!(
            "time {seconds:.2} s, peak memory {:.1} MiB",
            k as f64 / 1024.0
        ),
        None => println!("time {seconds:.2} s"),
    }
}
