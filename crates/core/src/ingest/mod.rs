//! The ingest: builds a [`RoadGraph`] from an OSM extract with the car profile of
//! [`crate::osm::profile`], the curve and turn [`crate::geometry`] and, with SRTM tiles,
//! the [`crate::elevation`] of every shape point. The one layer that knows all three.
//!
//! Phases: read → split ways into segments → keep the largest strongly connected component →
//! number nodes (Hilbert order, for locality) and edges (by tail) → shapes, lengths, speeds →
//! stop controls facing each direction → turn restrictions → curves → elevation.
//!
//! Rules worth knowing (also in the README, "Road graph"):
//! - A graph node is every OSM node used by two or more drivable ways (or twice by one), every
//!   end of a way, and every stop-control node on a way, so a control always sits at an
//!   edge's end. A closed way without another graph node is split at its middle vertex.
//! - A way is cut at a car-blocking barrier (the barrier vertex is left out) and at nodes
//!   missing from the extract.
//! - Stop and give-way signs: `direction=forward|backward` picks the direction of travel
//!   relative to the way. At an intersection node, `stop=all` (and every signal, level
//!   crossing, mini-roundabout) applies to all approaches; otherwise a sign applies to the
//!   approaches of the minor roads (lower class than the highest there, or all when all
//!   are equal). On a mid-way node without a direction, the sign faces the traffic heading
//!   to the nearest intersection along the road (on a one-way road, the only traffic there is).

use std::path::Path;
use std::time::Instant;

mod assemble;
mod components;
mod controls;
mod curves;
pub mod heights;
mod segments;

use crate::elevation::ElevationError;
pub use crate::graph::io::BuildOptions;
use crate::graph::{RoadGraph, StopControl};
use crate::osm::{OsmData, OsmError, ReadStats};

/// Floor of an edge's length. Two OSM nodes can share coordinates (mapping errors, or a
/// way joined at a duplicate node); the edge between them is kept for connectivity but
/// given this length, so every edge has a positive length and travel time.
pub const MIN_EDGE_LENGTH_M: f64 = 0.1;

#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Osm(#[from] OsmError),
    #[error("cannot read the extract {path} for its checksum: {source}")]
    Checksum {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("the extract has no drivable road network (no car road with two known nodes)")]
    EmptyNetwork,
    #[error("{}: the extract has no drivable road network (no car road with two known nodes)", .0.display())]
    EmptyExtract(std::path::PathBuf),
    #[error("the road network is too large for 32-bit indices ({0} items)")]
    TooLarge(usize),
    #[error(transparent)]
    Elevation(#[from] ElevationError),
}

/// Phases reported to a [`Progress`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Read,
    Segments,
    Components,
    Assemble,
    Controls,
    Curves,
    Elevation,
    Order,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Read => "read extract",
            Phase::Segments => "split ways",
            Phase::Components => "connected components",
            Phase::Assemble => "assemble edges",
            Phase::Controls => "stops and restrictions",
            Phase::Curves => "curves",
            Phase::Elevation => "elevation",
            Phase::Order => "nested-dissection order",
        }
    }
}

/// Receives progress of a build (the CLI draws bars; the library stays silent).
pub trait Progress {
    fn start(&mut self, phase: Phase, total: u64);
    fn advance(&mut self, n: u64);
    fn finish(&mut self);
}

/// A [`Progress`] that reports nothing.
pub struct NoProgress;
impl Progress for NoProgress {
    fn start(&mut self, _: Phase, _: u64) {}
    fn advance(&mut self, _: u64) {}
    fn finish(&mut self) {}
}

/// Counts per radius band of the curves, each road's curves once (a two-way road's twin
/// edges share them), like `road_km`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CurveBands {
    pub total: u64,
    pub under_50_m: u64,
    pub from_50_to_100_m: u64,
    pub from_100_to_200_m: u64,
    pub from_200_to_500_m: u64,
    pub from_500_m: u64,
}

impl CurveBands {
    pub fn add(&mut self, radius_m: f32) {
        self.total += 1;
        match radius_m {
            r if r < 50.0 => self.under_50_m += 1,
            r if r < 100.0 => self.from_50_to_100_m += 1,
            r if r < 200.0 => self.from_100_to_200_m += 1,
            r if r < 500.0 => self.from_200_to_500_m += 1,
            _ => self.from_500_m += 1,
        }
    }
}

/// Stop-control nodes by kind (each node once, however many approaches it controls).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct StopCounts {
    pub stop: u64,
    pub give_way: u64,
    pub traffic_signals: u64,
    pub signalled_crossing: u64,
    pub level_crossing: u64,
    pub mini_roundabout: u64,
}

impl StopCounts {
    pub fn add(&mut self, kind: StopControl) {
        match kind {
            StopControl::None => {}
            StopControl::Stop => self.stop += 1,
            StopControl::GiveWay => self.give_way += 1,
            StopControl::TrafficSignals => self.traffic_signals += 1,
            StopControl::SignalledCrossing => self.signalled_crossing += 1,
            StopControl::LevelCrossing => self.level_crossing += 1,
            StopControl::MiniRoundabout => self.mini_roundabout += 1,
        }
    }

    pub fn total(&self) -> u64 {
        self.stop
            + self.give_way
            + self.traffic_signals
            + self.signalled_crossing
            + self.level_crossing
            + self.mini_roundabout
    }
}

/// What the strongly-connected-component filter dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Dropped {
    /// Components other than the largest (single nodes included: a dead end behind a
    /// one-way is its own component).
    pub components: u64,
    pub nodes: u64,
    pub edges: u64,
    pub road_km: f64,
}

/// The summary of a build.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct BuildSummary {
    pub nodes: u64,
    pub edges: u64,
    /// Road length counted once per road segment (both directions of a two-way road once),
    /// ferries excluded.
    pub road_km: f64,
    pub ferry_km: f64,
    pub ferry_edges: u64,
    pub curves: CurveBands,
    /// Stop-control nodes in the graph by kind.
    pub stops: StopCounts,
    /// Directed edges whose end carries a control.
    pub controlled_edges: u64,
    /// Tagged control nodes lying on no drivable way: counted and skipped.
    pub stops_off_network: u64,
    /// Control nodes on drivable ways that fell into a dropped component.
    pub stops_in_dropped_components: u64,
    pub restrictions: u64,
    /// Via-node restrictions whose ways or node did not match the graph (the sum of the
    /// three below).
    pub restrictions_unmatched: u64,
    /// ... because a way or the via node is not in the graph (outside the extract, not a
    /// car road, or in a dropped component).
    pub restrictions_missing: u64,
    /// ... because the from-way does not arrive at the via node or the to-way does not
    /// leave it (they do not touch it, or a one-way runs the other way: the turn cannot be
    /// made anyway).
    pub restrictions_no_such_turn: u64,
    /// ... because a way passing through the via node leaves more than one turn and the
    /// value's turn (left, right, ...) does not single out the ones meant.
    pub restrictions_ambiguous: u64,
    pub barriers_on_roads: u64,
    /// `amenity=charging_station` nodes and ways, and how many were snapped to a road.
    pub charging_stations: crate::graph::stations::StationSummary,
    pub dropped: Dropped,
    pub read: ReadStats,
    pub has_elevation: bool,
    /// Where the heights came from, with `--srtm`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elevation: Option<ElevationSummary>,
    /// Wall time per phase, seconds, in build order.
    pub phase_seconds: Vec<(String, f64)>,
    /// Wall time of the whole build (reading included), seconds.
    pub seconds: f64,
    /// Peak resident memory of the process at the end of the build, KiB (Linux only).
    pub peak_memory_kib: Option<u64>,
}

/// A height at a place.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SpotHeight {
    pub elevation_m: f64,
    pub lon: f64,
    pub lat: f64,
}

/// How the graph's heights were found. Vertices are the graph's nodes and the inner shape
/// points of each road (once for both directions of a two-way road).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ElevationSummary {
    /// Tiles read (those that touch the graph's bounding box).
    pub tiles: u64,
    pub vertices: u64,
    /// Vertices on the ground where the terrain model has a height.
    pub with_terrain: u64,
    /// `with_terrain / vertices`.
    pub terrain_share: f64,
    /// Vertices on the ground without a terrain height (a void, or no tile): interpolated
    /// along the road from their neighbours.
    pub interpolated: u64,
    /// Vertices on bridges and tunnels, hung between the structure's ends by design.
    pub on_structures: u64,
    /// The highest and lowest shape point of the graph, after smoothing.
    pub highest: Option<SpotHeight>,
    pub lowest: Option<SpotHeight>,
}

/// Peak resident memory of this process so far (`VmHWM`), KiB, where /proc is available.
pub fn peak_memory_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// Builds from an `.osm.pbf` extract.
pub fn build_from_pbf(
    path: &Path,
    options: &BuildOptions,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    build_with_progress(path, options, &mut NoProgress, crate::osm::pbf::read_pbf)
}

/// Builds from an OSM XML file.
pub fn build_from_xml(
    path: &Path,
    options: &BuildOptions,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    build_with_progress(path, options, &mut NoProgress, crate::osm::xml::read_xml)
}

/// Builds from either format, chosen by file name (see [`crate::osm::read_extract`]).
pub fn build_from_file(
    path: &Path,
    options: &BuildOptions,
    progress: &mut dyn Progress,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    build_with_progress(path, options, progress, crate::osm::read_extract)
}

fn build_with_progress(
    path: &Path,
    options: &BuildOptions,
    progress: &mut dyn Progress,
    read: fn(&Path) -> Result<OsmData, OsmError>,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    let mut timer = PhaseTimer::started();
    progress.start(Phase::Read, 1);
    let data = read(path)?;
    progress.advance(1);
    progress.finish();
    timer.lap(Phase::Read);
    build_inner(data, options, progress, &mut timer).map_err(|e| match e {
        BuildError::EmptyNetwork => BuildError::EmptyExtract(path.to_path_buf()),
        other => other,
    })
}

#[derive(Default)]
struct PhaseTimer {
    last: Option<Instant>,
    laps: Vec<(String, f64)>,
}

impl PhaseTimer {
    fn started() -> Self {
        Self {
            last: Some(Instant::now()),
            laps: Vec::new(),
        }
    }

    fn lap(&mut self, phase: Phase) {
        let now = Instant::now();
        let since = self.last.unwrap_or(now);
        self.laps
            .push((phase.name().to_string(), (now - since).as_secs_f64()));
        self.last = Some(now);
    }
}

/// Builds the graph from collected OSM data.
pub fn build_from_data(
    data: OsmData,
    options: &BuildOptions,
    progress: &mut dyn Progress,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    let mut timer = PhaseTimer::started();
    build_inner(data, options, progress, &mut timer)
}

fn build_inner(
    data: OsmData,
    options: &BuildOptions,
    progress: &mut dyn Progress,
    timer: &mut PhaseTimer,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    let mut summary = BuildSummary {
        read: data.stats,
        ..BuildSummary::default()
    };
    let (station_inputs, stations_unplaced) = crate::graph::stations::from_osm(&data);
    let n_osm = data.node_ids.len();
    if n_osm >= u32::MAX as usize {
        return Err(BuildError::TooLarge(n_osm));
    }
    let mut phases = Phases { progress, timer };
    let split = phases.run(Phase::Segments, data.ways.len(), || {
        segments::split(&data, &mut summary)
    });
    let mut network = phases.run(Phase::Components, split.segments.len(), || {
        components::keep_largest(&data, &split, &mut summary)
    })?;
    let (mut g, mut names) = phases.run(Phase::Assemble, network.drafts.len(), || {
        assemble::assemble(&data, &split, &mut network, &mut summary)
    });
    components::store_dropped(&mut g, std::mem::take(&mut network.dropped_lines));
    phases.run(Phase::Controls, data.controls.len(), || {
        controls::add_stop_controls(&mut g, &data, &split, &network, &mut summary);
        controls::add_restrictions(&mut g, &data, &split, &network, &mut summary);
        controls::add_exits(&mut g, &data, &network, &mut names);
        names.finish_into(&mut g);
    });
    let n_edges = g.num_edges();
    phases.run(Phase::Curves, n_edges, || {
        curves::add_curves(&mut g, &mut summary)
    });
    if let Some(dir) = &options.srtm_dir {
        let elevation = phases.run(Phase::Elevation, n_edges, || {
            heights::add_elevation(&mut g, dir, !options.unlimited_grades)
        })?;
        summary.elevation = Some(elevation);
        summary.has_elevation = true;
    }
    // The contraction order of the edge graph (routing::cch), stored in the graph file.
    phases.run(Phase::Order, 1, || {
        g.edge_rank = crate::graph::order::nested_dissection_ranks(&g);
    });
    // Charging stations, snapped to the finished roads.
    let mut stations = g.add_charging_stations(&station_inputs);
    stations.found += stations_unplaced;
    stations.off_road += stations_unplaced;
    summary.charging_stations = stations;

    summary.nodes = g.num_nodes() as u64;
    summary.edges = n_edges as u64;
    summary.phase_seconds = timer.laps.clone();
    summary.seconds = timer.laps.iter().map(|(_, t)| t).sum();
    summary.peak_memory_kib = peak_memory_kib();
    Ok((g, summary))
}

/// Runs the build's phases one after the other, each reported to the progress bar and timed.
struct Phases<'a> {
    progress: &'a mut dyn Progress,
    timer: &'a mut PhaseTimer,
}

impl Phases<'_> {
    fn run<T>(&mut self, phase: Phase, work: usize, run: impl FnOnce() -> T) -> T {
        self.progress.start(phase, work as u64);
        let out = run();
        self.progress.advance(work as u64);
        self.progress.finish();
        self.timer.lap(phase);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use assemble::hilbert_index;
    use components::{DraftEdge, strongly_connected_components};

    fn draft(tail: u32, head: u32) -> DraftEdge {
        DraftEdge {
            tail,
            head,
            seg: 0,
            reversed: false,
        }
    }

    #[test]
    fn scc_finds_cycle_and_tail() {
        // 0 -> 1 -> 2 -> 0 is a cycle; 3 only reachable from it.
        let edges = [draft(0, 1), draft(1, 2), draft(2, 0), draft(2, 3)];
        let c = strongly_connected_components(4, &edges);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[1], c[2]);
        assert_ne!(c[2], c[3]);
    }

    #[test]
    fn hilbert_is_a_bijection_on_a_small_grid() {
        let mut seen = std::collections::HashSet::new();
        for x in 0..8u32 {
            for y in 0..8u32 {
                assert!(seen.insert(hilbert_index(x << 13, y << 13)));
            }
        }
    }

    #[test]
    fn curve_bands() {
        let mut b = CurveBands::default();
        for r in [10.0, 60.0, 150.0, 300.0, 800.0] {
            b.add(r);
        }
        assert_eq!(
            (
                b.total,
                b.under_50_m,
                b.from_50_to_100_m,
                b.from_100_to_200_m,
                b.from_200_to_500_m,
                b.from_500_m
            ),
            (5, 1, 1, 1, 1, 1)
        );
    }
}
