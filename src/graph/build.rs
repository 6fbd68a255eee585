//! Builds a [`RoadGraph`] from an OSM extract with the car profile of [`crate::osm::profile`].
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

use rayon::prelude::*;

use crate::elevation::{
    ElevationError, ElevationParams, HeightSource, SrtmTiles, graph_shape_elevation,
};
use crate::geometry::curves::{CurveParams, reverse_curves};
use crate::geometry::geodesy::polyline_length_m;
use crate::geometry::turns::turn_between;
use crate::graph::{
    NO_EDGE, RestrictionKind, RoadClass, RoadGraph, StopControl, TurnRestriction, edge_flags,
};
use crate::osm::profile::{ControlDirection, NodeControl, StopScope};
use crate::osm::{OsmData, OsmError, ReadStats, Via};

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

/// Options of a build; they are recorded in the graph file's header.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BuildOptions {
    /// Folder of SRTM `.hgt` tiles; without it the graph has no elevation.
    pub srtm_dir: Option<std::path::PathBuf>,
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
    pub charging_stations: super::stations::StationSummary,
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

/// A piece of a way between two graph nodes: `vertices[first..first + len]` are OSM node
/// indices (into `OsmData::node_ids`) in way order.
#[derive(Debug, Clone, Copy)]
struct Segment {
    way: u32,
    first: u32,
    len: u32,
}

/// Splits every way into segments. `is_graph_node` is indexed by OSM node index.
fn split_ways(
    data: &OsmData,
    way_nodes: &[Vec<u32>],
    is_graph_node: &[bool],
    vertices: &mut Vec<u32>,
    segments: &mut Vec<Segment>,
) {
    vertices.clear();
    segments.clear();
    for (w, nodes) in way_nodes.iter().enumerate() {
        let _ = data;
        let mut start: Option<usize> = None;
        for i in 0..nodes.len() {
            let n = nodes[i];
            if n == u32::MAX {
                start = None;
                continue;
            }
            match start {
                None => start = Some(i),
                Some(s) => {
                    let piece_end = i + 1 == nodes.len() || nodes[i + 1] == u32::MAX;
                    if is_graph_node[n as usize] || piece_end {
                        let first = vertices.len() as u32;
                        vertices.extend_from_slice(&nodes[s..=i]);
                        segments.push(Segment {
                            way: w as u32,
                            first,
                            len: (i - s + 1) as u32,
                        });
                        start = Some(i);
                    }
                }
            }
        }
    }
}

/// The graph as directed edges before numbering: `seg` with `reversed` travel.
#[derive(Debug, Clone, Copy)]
struct DraftEdge {
    tail: u32,
    head: u32,
    seg: u32,
    reversed: bool,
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
    timer_in: &mut PhaseTimer,
) -> Result<(RoadGraph, BuildSummary), BuildError> {
    let mut summary = BuildSummary {
        read: data.stats,
        ..BuildSummary::default()
    };
    let (station_inputs, stations_unplaced) = super::stations::from_osm(&data);
    let n_osm = data.node_ids.len();
    if n_osm >= u32::MAX as usize {
        return Err(BuildError::TooLarge(n_osm));
    }

    // --- Segments -------------------------------------------------------------------
    progress.start(Phase::Segments, data.ways.len() as u64);
    let is_barrier = |id: i64| data.barriers.binary_search(&id).is_ok();
    let mut use_count = vec![0u8; n_osm];
    // Node indices per way; u32::MAX marks a cut (missing node or blocking barrier).
    let mut way_nodes: Vec<Vec<u32>> = Vec::with_capacity(data.ways.len());
    let mut barrier_hits = 0u64;
    for way in &data.ways {
        let mut nodes: Vec<u32> = Vec::with_capacity(way.refs.len());
        for &r in &way.refs {
            let idx = match data.node_index(r) {
                Some(i) if !is_barrier(r) => i as u32,
                Some(_) => {
                    barrier_hits += 1;
                    u32::MAX
                }
                None => u32::MAX,
            };
            // Consecutive duplicates carry no geometry.
            if nodes.last() == Some(&idx) && idx != u32::MAX {
                continue;
            }
            nodes.push(idx);
        }
        way_nodes.push(nodes);
    }
    summary.barriers_on_roads = barrier_hits;
    let mut is_graph_node = vec![false; n_osm];
    for nodes in &way_nodes {
        for (i, &n) in nodes.iter().enumerate() {
            if n == u32::MAX {
                continue;
            }
            let c = &mut use_count[n as usize];
            *c = c.saturating_add(1);
            let piece_start = i == 0 || nodes[i - 1] == u32::MAX;
            let piece_end = i + 1 == nodes.len() || nodes[i + 1] == u32::MAX;
            if piece_start || piece_end {
                is_graph_node[n as usize] = true;
            }
        }
    }
    for (i, c) in use_count.iter().enumerate() {
        if *c >= 2 {
            is_graph_node[i] = true;
        }
    }
    let mut off_network = 0u64;
    for (id, _) in &data.controls {
        match data.node_index(*id) {
            Some(i) if use_count[i] > 0 => is_graph_node[i] = true,
            _ => off_network += 1,
        }
    }
    summary.stops_off_network = off_network;
    let mut vertices = Vec::new();
    let mut segments = Vec::new();
    split_ways(
        &data,
        &way_nodes,
        &is_graph_node,
        &mut vertices,
        &mut segments,
    );
    // Loops (a closed way touching the network once, or not at all): split at the middle.
    let mut any_loop = false;
    for s in &segments {
        let v = &vertices[s.first as usize..(s.first + s.len) as usize];
        if v[0] == v[v.len() - 1] && v.len() >= 3 {
            is_graph_node[v[v.len() / 2] as usize] = true;
            any_loop = true;
        }
    }
    if any_loop {
        split_ways(
            &data,
            &way_nodes,
            &is_graph_node,
            &mut vertices,
            &mut segments,
        );
    }
    segments.retain(|s| {
        let v = &vertices[s.first as usize..(s.first + s.len) as usize];
        v.len() >= 2 && v[0] != v[v.len() - 1]
    });
    progress.advance(data.ways.len() as u64);
    progress.finish();
    timer_in.lap(Phase::Segments);

    // --- Components -------------------------------------------------------------------
    progress.start(Phase::Components, segments.len() as u64);
    // Temporary node ids: graph nodes in OSM id order.
    let mut temp_id = vec![u32::MAX; n_osm];
    let mut temp_to_osm: Vec<u32> = Vec::new();
    for (i, &g) in is_graph_node.iter().enumerate() {
        if g && use_count[i] > 0 {
            temp_id[i] = temp_to_osm.len() as u32;
            temp_to_osm.push(i as u32);
        }
    }
    let mut drafts: Vec<DraftEdge> = Vec::with_capacity(segments.len() * 2);
    for (si, s) in segments.iter().enumerate() {
        let p = &data.ways[s.way as usize].profile;
        let a = temp_id[vertices[s.first as usize] as usize];
        let b = temp_id[vertices[(s.first + s.len - 1) as usize] as usize];
        if p.forward {
            drafts.push(DraftEdge {
                tail: a,
                head: b,
                seg: si as u32,
                reversed: false,
            });
        }
        if p.backward {
            drafts.push(DraftEdge {
                tail: b,
                head: a,
                seg: si as u32,
                reversed: true,
            });
        }
    }
    if drafts.is_empty() {
        return Err(BuildError::EmptyNetwork);
    }
    if drafts.len() >= u32::MAX as usize {
        return Err(BuildError::TooLarge(drafts.len()));
    }
    let n_temp = temp_to_osm.len();
    let component = strongly_connected_components(n_temp, &drafts);
    let mut comp_size: Vec<u32> = Vec::new();
    for &c in &component {
        if comp_size.len() <= c as usize {
            comp_size.resize(c as usize + 1, 0);
        }
        comp_size[c as usize] += 1;
    }
    // Largest component; ties go to the one found first (deterministic: Tarjan over ids).
    let largest = comp_size
        .iter()
        .enumerate()
        .max_by_key(|&(i, &s)| (s, std::cmp::Reverse(i)))
        .map(|(i, _)| i as u32)
        .ok_or(BuildError::EmptyNetwork)?;
    let seg_length_m: Vec<f64> = segments
        .iter()
        .map(|s| {
            let pts: Vec<[f64; 2]> = vertices[s.first as usize..(s.first + s.len) as usize]
                .iter()
                .map(|&v| data.node_lonlat[v as usize])
                .collect();
            polyline_length_m(&pts)
        })
        .collect();
    let keep_node: Vec<bool> = component.iter().map(|&c| c == largest).collect();
    summary.dropped.components = comp_size.len().saturating_sub(1) as u64;
    summary.dropped.nodes = keep_node.iter().filter(|&&k| !k).count() as u64;
    let mut dropped_segments = vec![false; segments.len()];
    for d in &drafts {
        if !keep_node[d.tail as usize] {
            summary.dropped.edges += 1;
            dropped_segments[d.seg as usize] = true;
        }
    }
    summary.dropped.road_km = dropped_segments
        .iter()
        .zip(&seg_length_m)
        .filter(|(d, _)| **d)
        .map(|(_, l)| l / 1000.0)
        .sum();
    drafts.retain(|d| keep_node[d.tail as usize] && keep_node[d.head as usize]);
    progress.advance(segments.len() as u64);
    progress.finish();
    timer_in.lap(Phase::Components);

    // --- Numbering and assembly ---------------------------------------------------------
    progress.start(Phase::Assemble, drafts.len() as u64);
    let mut kept: Vec<u32> = (0..n_temp as u32)
        .filter(|&t| keep_node[t as usize])
        .collect();
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for &t in &kept {
        let p = data.node_lonlat[temp_to_osm[t as usize] as usize];
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let hilbert_key = |t: u32| {
        let p = data.node_lonlat[temp_to_osm[t as usize] as usize];
        let scale = |k: usize| {
            let span = (hi[k] - lo[k]).max(1e-9);
            (((p[k] - lo[k]) / span) * 65535.0).round() as u32
        };
        hilbert_index(scale(0), scale(1))
    };
    // Hilbert order keeps neighbours close in memory; ties by OSM id (temp ids are in id order).
    kept.sort_by_key(|&t| (hilbert_key(t), t));
    let mut final_id = vec![u32::MAX; n_temp];
    for (i, &t) in kept.iter().enumerate() {
        final_id[t as usize] = i as u32;
    }
    for d in &mut drafts {
        d.tail = final_id[d.tail as usize];
        d.head = final_id[d.head as usize];
    }
    drafts.sort_by_key(|d| (d.tail, d.head, d.seg, d.reversed));
    let n_nodes = kept.len();
    let n_edges = drafts.len();
    let mut g = RoadGraph {
        node_lonlat: kept
            .iter()
            .map(|&t| data.node_lonlat[temp_to_osm[t as usize] as usize])
            .collect(),
        node_osm_id: kept
            .iter()
            .map(|&t| data.node_ids[temp_to_osm[t as usize] as usize])
            .collect(),
        ..RoadGraph::default()
    };
    g.first_out = vec![0; n_nodes + 1];
    for d in &drafts {
        g.first_out[d.tail as usize + 1] += 1;
    }
    for i in 0..n_nodes {
        g.first_out[i + 1] += g.first_out[i];
    }
    // Edge id of (segment, direction).
    let mut seg_edge = vec![[NO_EDGE; 2]; segments.len()];
    for (e, d) in drafts.iter().enumerate() {
        seg_edge[d.seg as usize][usize::from(d.reversed)] = e as u32;
    }
    g.edge_shape_start.push(0);
    let mut names = super::names::NameTableBuilder::new();
    g.edge_label.reserve(n_edges);
    for d in &drafts {
        let s = segments[d.seg as usize];
        let way = &data.ways[s.way as usize];
        let p = &way.profile;
        let verts = &vertices[s.first as usize..(s.first + s.len) as usize];
        let start = g.shape_lonlat.len();
        g.shape_lonlat
            .extend(verts.iter().map(|&v| data.node_lonlat[v as usize]));
        if d.reversed {
            g.shape_lonlat[start..].reverse();
        }
        g.edge_shape_start.push(g.shape_lonlat.len() as u32);
        let length_m = seg_length_m[d.seg as usize].max(MIN_EDGE_LENGTH_M);
        let mut speed_kmh = if d.reversed {
            p.speed_backward_kmh
        } else {
            p.speed_forward_kmh
        };
        let duration_s = match p.ferry_duration_s {
            Some(total_s) => {
                // A ferry's crossing time is shared among its segments by length.
                let way_len: f64 = way_segments_length(&segments, &seg_length_m, s.way);
                let share = if way_len > 0.0 {
                    length_m / way_len
                } else {
                    1.0
                };
                let dur = (f64::from(total_s) * share).max(1.0);
                speed_kmh = (length_m / dur * 3.6) as f32;
                dur
            }
            None => length_m / (f64::from(speed_kmh) / 3.6),
        };
        let reverse = seg_edge[d.seg as usize][usize::from(!d.reversed)];
        let mut flags = p.flags;
        if reverse == NO_EDGE {
            flags |= edge_flags::ONEWAY;
        }
        g.edge_tail.push(d.tail);
        g.edge_head.push(d.head);
        g.edge_length_m.push(length_m as f32);
        g.edge_speed_kmh.push(speed_kmh);
        g.edge_duration_s.push(duration_s as f32);
        g.edge_class.push(p.class);
        g.edge_flags.push(flags);
        g.edge_way_id.push(way.id);
        g.edge_label.push(names.way_label(&way.labels, d.reversed));
        g.edge_reverse.push(reverse);
        g.edge_end_control.push(StopControl::None);
        if reverse == NO_EDGE || reverse > g.edge_tail.len() as u32 - 1 {
            if p.class == RoadClass::Ferry {
                summary.ferry_km += length_m / 1000.0;
            } else {
                summary.road_km += length_m / 1000.0;
            }
        }
        if p.class == RoadClass::Ferry {
            summary.ferry_edges += 1;
        }
    }
    // Reverse adjacency.
    g.first_in = vec![0; n_nodes + 1];
    for &h in &g.edge_head {
        g.first_in[h as usize + 1] += 1;
    }
    for i in 0..n_nodes {
        g.first_in[i + 1] += g.first_in[i];
    }
    let mut fill = g.first_in.clone();
    g.in_edges = vec![0; n_edges];
    for (e, &h) in g.edge_head.iter().enumerate() {
        g.in_edges[fill[h as usize] as usize] = e as u32;
        fill[h as usize] += 1;
    }
    progress.advance(n_edges as u64);
    progress.finish();
    timer_in.lap(Phase::Assemble);

    // --- Stop controls and restrictions ------------------------------------------------
    progress.start(Phase::Controls, data.controls.len() as u64);
    let node_of_osm = |osm_index: usize| -> Option<u32> {
        let t = temp_id[osm_index];
        if t == u32::MAX {
            return None;
        }
        let f = final_id[t as usize];
        (f != u32::MAX).then_some(f)
    };
    let ctx = ControlContext {
        g: &g,
        drafts: &drafts,
    };
    let mut assignments: Vec<(u32, StopControl)> = Vec::new();
    for (id, control) in &data.controls {
        let Some(osm_index) = data.node_index(*id) else {
            continue;
        };
        if use_count[osm_index] == 0 {
            continue;
        }
        let Some(node) = node_of_osm(osm_index) else {
            summary.stops_in_dropped_components += 1;
            continue;
        };
        let edges = ctx.controlled_edges(node, control);
        if !edges.is_empty() {
            summary.stops.add(control.kind);
        }
        assignments.extend(edges.into_iter().map(|e| (e, control.kind)));
        progress.advance(1);
    }
    for (e, kind) in assignments {
        g.edge_end_control[e as usize] = kind;
    }
    summary.controlled_edges = g
        .edge_end_control
        .iter()
        .filter(|&&c| c != StopControl::None)
        .count() as u64;

    let way_index = |id: i64| data.ways.binary_search_by_key(&id, |w| w.id).ok();
    for r in &data.restrictions {
        let Via::Node(via_id) = r.via else { continue };
        let via = data.node_index(via_id).and_then(node_of_osm);
        let (Some(via), Some(from_w), Some(to_w)) =
            (via, way_index(r.from_way), way_index(r.to_way))
        else {
            summary.restrictions_unmatched += 1;
            summary.restrictions_missing += 1;
            continue;
        };
        let way_of = |e: u32| segments[drafts[e as usize].seg as usize].way as usize;
        let from: Vec<u32> = g
            .in_edges_of(via)
            .iter()
            .copied()
            .filter(|&e| way_of(e) == from_w)
            .collect();
        let to: Vec<u32> = g.out_edges(via).filter(|&e| way_of(e) == to_w).collect();
        // A from-way passing through the via node arrives from both sides, a to-way
        // passing through leaves to both: then the turn the value names (left, right,
        // straight, U-turn) picks the pairs meant. Where the value names no turn, or no
        // pair has that shape, the restriction is ambiguous and counted as unmatched.
        if from.is_empty() || to.is_empty() {
            summary.restrictions_unmatched += 1;
            summary.restrictions_no_such_turn += 1;
            continue;
        }
        let mut pairs: Vec<(u32, u32)> = from
            .iter()
            .flat_map(|&f| to.iter().map(move |&t| (f, t)))
            .collect();
        if from.len() > 1 || to.len() > 1 {
            pairs = match r.turn {
                Some(turn) => pairs
                    .into_iter()
                    .filter(|&(f, t)| {
                        turn.matches(turn_between(g.edge_shape(f), g.edge_shape(t)).angle_deg)
                    })
                    .collect(),
                None => Vec::new(),
            };
        }
        // An "only" turn must be one turn per approach.
        let ambiguous_only = r.kind == RestrictionKind::Only && {
            let mut f: Vec<u32> = pairs.iter().map(|p| p.0).collect();
            f.dedup();
            f.len() != pairs.len()
        };
        if pairs.is_empty() || ambiguous_only {
            summary.restrictions_unmatched += 1;
            summary.restrictions_ambiguous += 1;
            continue;
        }
        for (f, t) in pairs {
            g.restrictions.push(TurnRestriction {
                from_edge: f,
                via_node: via,
                to_edge: t,
                kind: r.kind,
            });
        }
    }
    g.restrictions
        .sort_by_key(|r| (r.via_node, r.from_edge, r.to_edge, r.kind as u8));
    g.restrictions.dedup();
    summary.restrictions = g.restrictions.len() as u64;
    // Motorway exits: only those on a node of the graph (where a ramp leaves) matter.
    for (id, reference, name) in &data.exits {
        let Some(node) = data.node_index(*id).and_then(node_of_osm) else {
            continue;
        };
        g.exits.push(super::names::NodeExit {
            node,
            reference: names.intern(reference),
            name: names.intern(name),
        });
    }
    g.exits.sort_by_key(|x| x.node);
    g.exits.dedup_by_key(|x| x.node);
    names.finish_into(&mut g);
    progress.finish();
    timer_in.lap(Phase::Controls);

    // --- Curves ---------------------------------------------------------------------
    progress.start(Phase::Curves, n_edges as u64);
    // Curves are found along whole roads (chains of edges through the nodes where other
    // roads meet, `chains`), so a bend cut by a node is measured as one, and split back
    // into a piece per edge; each piece keeps the whole bend's radius. A two-way road's
    // twin edges get their pieces mirrored. The chains are independent, so in parallel.
    let params = CurveParams::default();
    let next = crate::graph::chains::continuations(&g);
    let road_chains = crate::graph::chains::chains(&g, &next);
    let pieces: Vec<Vec<(u32, crate::graph::EdgeCurve)>> = road_chains
        .par_iter()
        .map(|chain| chain_curves(&g, chain, &params))
        .collect();
    let mut per_edge: Vec<Vec<crate::graph::EdgeCurve>> = vec![Vec::new(); n_edges];
    let mut primary = vec![false; n_edges];
    for chain in &road_chains {
        for &e in &chain.edges {
            primary[e as usize] = true;
        }
    }
    for (e, c) in pieces.into_iter().flatten() {
        per_edge[e as usize].push(c);
    }
    progress.advance(n_edges as u64);
    for curves in &mut per_edge {
        curves.sort_by(|a, b| a.offset_m.total_cmp(&b.offset_m));
    }
    for e in 0..n_edges {
        let rev = g.edge_reverse[e];
        if !primary[e] && rev != NO_EDGE && primary[rev as usize] {
            per_edge[e] = reverse_curves(&per_edge[rev as usize], g.edge_length_m[e]);
        }
    }
    let is_primary = |e: usize| primary[e];
    g.edge_curve_start.reserve(n_edges + 1);
    g.edge_curve_start.push(0);
    for (e, curves) in per_edge.into_iter().enumerate() {
        if is_primary(e) {
            for c in &curves {
                summary.curves.add(c.radius_m);
            }
        }
        g.curves.extend(curves);
        g.edge_curve_start.push(g.curves.len() as u32);
    }
    progress.finish();
    timer_in.lap(Phase::Curves);

    // --- Elevation ----------------------------------------------------------------------
    if let Some(dir) = &options.srtm_dir {
        progress.start(Phase::Elevation, n_edges as u64);
        summary.elevation = Some(add_elevation(&mut g, dir)?);
        summary.has_elevation = true;
        progress.finish();
        timer_in.lap(Phase::Elevation);
    }

    // --- Contraction order of the edge graph (routing::cch) -----------------------------
    progress.start(Phase::Order, 1);
    g.edge_rank = super::order::nested_dissection_ranks(&g);
    progress.advance(1);
    progress.finish();
    timer_in.lap(Phase::Order);

    // --- Charging stations, snapped to the finished roads ------------------------------
    let mut stations = g.add_charging_stations(&station_inputs);
    stations.found += stations_unplaced;
    stations.off_road += stations_unplaced;
    summary.charging_stations = stations;

    summary.nodes = n_nodes as u64;
    summary.edges = n_edges as u64;
    summary.phase_seconds = timer_in.laps.clone();
    summary.seconds = timer_in.laps.iter().map(|(_, t)| t).sum();
    summary.peak_memory_kib = peak_memory_kib();
    Ok((g, summary))
}

/// A piece shorter than this share of its bend goes to the bend's longest piece: a bend
/// that just reaches over a node is not cut into a sliver.
const MIN_PIECE_SHARE: f64 = 0.05;

/// The curves of one chain, as (edge, piece) pairs. A closed chain that is a circle (a
/// roundabout drawn as a ring) gives every edge a piece of the circle's radius turning the
/// angle its ends subtend at the centre; any other chain is one polyline for
/// `detect_curves`, and each curve is cut at the nodes it spans.
fn chain_curves(
    g: &RoadGraph,
    chain: &crate::graph::chains::Chain,
    params: &CurveParams,
) -> Vec<(u32, crate::graph::EdgeCurve)> {
    use crate::geometry::geodesy::LocalProjection;
    use crate::graph::{EdgeCurve, Side};
    let mut shape: Vec<[f64; 2]> = Vec::new();
    let mut starts_m: Vec<f64> = Vec::with_capacity(chain.edges.len() + 1);
    let mut total_m = 0.0;
    for &e in &chain.edges {
        let s = g.edge_shape(e);
        if shape.is_empty() {
            shape.extend_from_slice(s);
        } else {
            shape.extend_from_slice(&s[1..]);
        }
        starts_m.push(total_m);
        total_m += f64::from(g.edge_length_m[e as usize]);
    }
    starts_m.push(total_m);
    let mut out = Vec::new();
    if chain.closed
        && let Some(fit) = crate::geometry::curves::fit_loop(&shape)
    {
        let proj = LocalProjection::new(fit.centre_lonlat);
        let bearing = |p: [f64; 2]| {
            let q = proj.to_local(p);
            q[1].atan2(q[0])
        };
        for &e in &chain.edges {
            let s = g.edge_shape(e);
            let (a, b) = (bearing(s[0]), bearing(s[s.len() - 1]));
            let mut swept = (b - a).rem_euclid(std::f64::consts::TAU);
            if !fit.left {
                swept = std::f64::consts::TAU - swept;
            }
            let length = f64::from(g.edge_length_m[e as usize]);
            if swept.to_degrees() < 1.0 || swept > std::f64::consts::PI * 1.5 {
                continue;
            }
            out.push((
                e,
                EdgeCurve {
                    offset_m: (length / 2.0) as f32,
                    arc_length_m: length as f32,
                    radius_m: fit.radius_m.max(params.min_radius_m) as f32,
                    angle_deg: swept.to_degrees() as f32,
                    side: if fit.left { Side::Left } else { Side::Right },
                },
            ));
        }
        return out;
    }
    for c in crate::geometry::curves::detect_curves(&shape, params) {
        let half = f64::from(c.arc_length_m) / 2.0;
        let (from, to) = (f64::from(c.offset_m) - half, f64::from(c.offset_m) + half);
        let arc = (to - from).max(1e-9);
        // Overlap of the arc with each edge; the bend's middle decides when it lies on
        // one edge only.
        let mut parts: Vec<(usize, f64, f64)> = Vec::new();
        for (i, &e) in chain.edges.iter().enumerate() {
            let (a, b) = (starts_m[i].max(from), starts_m[i + 1].min(to));
            if b > a {
                parts.push((i, a, b));
            }
            let _ = e;
        }
        if parts.is_empty() {
            let mid = f64::from(c.offset_m).clamp(0.0, total_m);
            let i = starts_m
                .partition_point(|&s| s <= mid)
                .clamp(1, chain.edges.len())
                - 1;
            parts.push((i, mid, mid));
        }
        let longest = parts
            .iter()
            .enumerate()
            .max_by(|x, y| (x.1.2 - x.1.1).total_cmp(&(y.1.2 - y.1.1)))
            .map_or(0, |(k, _)| k);
        let mut shares: Vec<f64> = parts.iter().map(|&(_, a, b)| (b - a) / arc).collect();
        if parts.len() == 1 {
            shares[0] = 1.0;
        }
        let mut moved = 0.0;
        for (k, share) in shares.iter_mut().enumerate() {
            if k != longest && *share < MIN_PIECE_SHARE {
                moved += *share;
                *share = 0.0;
            }
        }
        shares[longest] += moved;
        let total_share: f64 = shares.iter().sum();
        for (&(i, a, b), &share) in parts.iter().zip(&shares) {
            if share <= 0.0 {
                continue;
            }
            let e = chain.edges[i];
            let length = f64::from(g.edge_length_m[e as usize]);
            let angle = f64::from(c.angle_deg) * share / total_share.max(1e-9);
            out.push((
                e,
                EdgeCurve {
                    offset_m: (((a + b) / 2.0) - starts_m[i]).clamp(0.0, length) as f32,
                    arc_length_m: ((b - a).max(0.0)).min(length) as f32,
                    radius_m: c.radius_m,
                    angle_deg: angle as f32,
                    side: c.side,
                },
            ));
        }
    }
    out
}

/// Heights for every shape point from the SRTM tiles in `dir` that cover the graph.
fn add_elevation(g: &mut RoadGraph, dir: &Path) -> Result<ElevationSummary, BuildError> {
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in &g.node_lonlat {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let tiles = SrtmTiles::open_dir_within(dir, [lo[0], lo[1], hi[0], hi[1]])?;
    let params = ElevationParams {
        posting_m: tiles
            .posting_m()
            .unwrap_or(ElevationParams::default().posting_m),
        ..ElevationParams::default()
    };
    g.shape_elevation_m = graph_shape_elevation(g, &tiles, &params);
    let mut summary = elevation_summary(g, &tiles);
    summary.tiles = tiles.len() as u64;
    Ok(summary)
}

/// Counts which vertices got the terrain's height, which were interpolated and which sit
/// on structures, and finds the highest and lowest points of `g`'s heights.
pub fn elevation_summary(g: &RoadGraph, source: &impl HeightSource) -> ElevationSummary {
    let structure = |e: usize| g.edge_flags[e] & (edge_flags::BRIDGE | edge_flags::TUNNEL) != 0;
    let mut s = ElevationSummary::default();
    let count = |on_structure: bool, p: [f64; 2], s: &mut ElevationSummary| {
        s.vertices += 1;
        if on_structure {
            s.on_structures += 1;
        } else if source.height_m(p[1], p[0]).is_some() {
            s.with_terrain += 1;
        } else {
            s.interpolated += 1;
        }
    };
    // A node is on the ground when any of its roads is.
    let mut on_ground = vec![false; g.num_nodes()];
    for e in 0..g.num_edges() {
        if !structure(e) {
            on_ground[g.edge_tail[e] as usize] = true;
            on_ground[g.edge_head[e] as usize] = true;
        }
    }
    for (n, &p) in g.node_lonlat.iter().enumerate() {
        count(!on_ground[n], p, &mut s);
    }
    for e in 0..g.num_edges() {
        let twin = g.edge_reverse[e];
        if twin != NO_EDGE && (twin as usize) < e {
            continue;
        }
        let shape = g.edge_shape(e as u32);
        for &p in shape.iter().skip(1).take(shape.len().saturating_sub(2)) {
            count(structure(e), p, &mut s);
        }
    }
    s.terrain_share = if s.vertices > 0 {
        s.with_terrain as f64 / s.vertices as f64
    } else {
        0.0
    };
    for (&h, &[lon, lat]) in g.shape_elevation_m.iter().zip(&g.shape_lonlat) {
        let spot = SpotHeight {
            elevation_m: f64::from(h),
            lon,
            lat,
        };
        if s.highest.is_none_or(|x| spot.elevation_m > x.elevation_m) {
            s.highest = Some(spot);
        }
        if s.lowest.is_none_or(|x| spot.elevation_m < x.elevation_m) {
            s.lowest = Some(spot);
        }
    }
    s
}

fn way_segments_length(segments: &[Segment], seg_length_m: &[f64], way: u32) -> f64 {
    // Segments are in way order, so a way's segments are contiguous.
    let start = segments.partition_point(|s| s.way < way);
    segments[start..]
        .iter()
        .zip(&seg_length_m[start..])
        .take_while(|(s, _)| s.way == way)
        .map(|(_, l)| l)
        .sum()
}

struct ControlContext<'a> {
    g: &'a RoadGraph,
    drafts: &'a [DraftEdge],
}

impl ControlContext<'_> {
    /// Undirected degree: road segments meeting at the node.
    fn degree(&self, node: u32) -> usize {
        let mut segs: Vec<u32> = self
            .g
            .out_edges(node)
            .map(|e| self.drafts[e as usize].seg)
            .chain(
                self.g
                    .in_edges_of(node)
                    .iter()
                    .map(|&e| self.drafts[e as usize].seg),
            )
            .collect();
        segs.sort_unstable();
        segs.dedup();
        segs.len()
    }

    fn matches_direction(&self, edge: u32, direction: ControlDirection) -> bool {
        let reversed = self.drafts[edge as usize].reversed;
        match direction {
            ControlDirection::Forward => !reversed,
            ControlDirection::Backward => reversed,
            ControlDirection::Both | ControlDirection::Unspecified => true,
        }
    }

    /// The incoming edges of `node` the control faces.
    fn controlled_edges(&self, node: u32, control: &NodeControl) -> Vec<u32> {
        let incoming: Vec<u32> = self.g.in_edges_of(node).to_vec();
        let is_sign = matches!(control.kind, StopControl::Stop | StopControl::GiveWay);
        if matches!(
            control.direction,
            ControlDirection::Forward | ControlDirection::Backward
        ) {
            return incoming
                .into_iter()
                .filter(|&e| self.matches_direction(e, control.direction))
                .collect();
        }
        let degree = self.degree(node);
        if !is_sign || control.direction == ControlDirection::Both {
            return incoming;
        }
        if degree >= 3 {
            if control.scope == StopScope::All {
                return incoming;
            }
            // Minor approaches: classes less important than the most important one here.
            let rank = |e: u32| class_rank(self.g.edge_class[e as usize]);
            let all_edges = incoming
                .iter()
                .copied()
                .chain(self.g.out_edges(node))
                .map(rank);
            let best = all_edges.min().unwrap_or(0);
            let minor: Vec<u32> = incoming
                .iter()
                .copied()
                .filter(|&e| rank(e) > best)
                .collect();
            return if minor.is_empty() { incoming } else { minor };
        }
        if incoming.len() <= 1 {
            return incoming;
        }
        // Mid-way sign without a direction: it faces the traffic that heads to the nearest
        // intersection. For each incoming edge, how far is the next intersection ahead?
        let ahead: Vec<f64> = incoming
            .iter()
            .map(|&e| {
                let tail = self.g.edge_tail[e as usize];
                self.distance_to_intersection(node, tail)
            })
            .collect();
        let best = ahead.iter().copied().fold(f64::INFINITY, f64::min);
        if !best.is_finite() {
            return incoming;
        }
        incoming
            .into_iter()
            .zip(ahead)
            .filter(|(_, d)| *d <= best)
            .map(|(e, _)| e)
            .collect()
    }

    /// Distance from `node` to the next intersection (degree ≥ 3), walking away from
    /// `came_from` along degree-2 nodes; infinite at a dead end or after 64 steps.
    fn distance_to_intersection(&self, node: u32, came_from: u32) -> f64 {
        let mut prev = came_from;
        let mut cur = node;
        let mut dist = 0.0f64;
        for _ in 0..64 {
            let next = self
                .neighbours(cur)
                .into_iter()
                .find(|&(n, _)| n != prev && n != cur);
            let Some((n, len)) = next else {
                return f64::INFINITY;
            };
            dist += len;
            if self.degree(n) >= 3 {
                return dist;
            }
            prev = cur;
            cur = n;
        }
        f64::INFINITY
    }

    fn neighbours(&self, node: u32) -> Vec<(u32, f64)> {
        let mut v: Vec<(u32, f64)> = self
            .g
            .out_edges(node)
            .map(|e| {
                (
                    self.g.edge_head[e as usize],
                    f64::from(self.g.edge_length_m[e as usize]),
                )
            })
            .chain(self.g.in_edges_of(node).iter().map(|&e| {
                (
                    self.g.edge_tail[e as usize],
                    f64::from(self.g.edge_length_m[e as usize]),
                )
            }))
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v.dedup_by_key(|x| x.0);
        v
    }
}

/// Importance of a class for "minor road" decisions: lower is more important.
fn class_rank(class: RoadClass) -> u8 {
    match class {
        RoadClass::Motorway | RoadClass::MotorwayLink => 0,
        RoadClass::Trunk | RoadClass::TrunkLink => 1,
        RoadClass::Primary | RoadClass::PrimaryLink => 2,
        RoadClass::Secondary | RoadClass::SecondaryLink => 3,
        RoadClass::Tertiary | RoadClass::TertiaryLink => 4,
        RoadClass::Unclassified => 5,
        RoadClass::Residential => 6,
        RoadClass::LivingStreet => 7,
        RoadClass::Service => 8,
        RoadClass::Ferry => 9,
    }
}

/// Index along a Hilbert curve of order 16 (x, y in 0..65536).
fn hilbert_index(mut x: u32, mut y: u32) -> u64 {
    let n: u32 = 1 << 16;
    let mut d: u64 = 0;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from(x & s > 0);
        let ry = u32::from(y & s > 0);
        d += u64::from(s) * u64::from(s) * u64::from((3 * rx) ^ ry);
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// Tarjan's strongly connected components, iterative. Returns a component id per node.
fn strongly_connected_components(n: usize, edges: &[DraftEdge]) -> Vec<u32> {
    // Forward CSR over temp ids.
    let mut first = vec![0u32; n + 1];
    for e in edges {
        first[e.tail as usize + 1] += 1;
    }
    for i in 0..n {
        first[i + 1] += first[i];
    }
    let mut adj = vec![0u32; edges.len()];
    let mut fill = first.clone();
    for e in edges {
        adj[fill[e.tail as usize] as usize] = e.head;
        fill[e.tail as usize] += 1;
    }
    const UNSEEN: u32 = u32::MAX;
    let mut index = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![UNSEEN; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut call: Vec<(u32, u32)> = Vec::new(); // (node, next edge position)
    let mut next_index = 0u32;
    let mut next_comp = 0u32;
    for root in 0..n as u32 {
        if index[root as usize] != UNSEEN {
            continue;
        }
        call.push((root, first[root as usize]));
        index[root as usize] = next_index;
        low[root as usize] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root as usize] = true;
        while let Some(&mut (v, ref mut pos)) = call.last_mut() {
            if *pos < first[v as usize + 1] {
                let w = adj[*pos as usize];
                *pos += 1;
                if index[w as usize] == UNSEEN {
                    index[w as usize] = next_index;
                    low[w as usize] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[w as usize] = true;
                    call.push((w, first[w as usize]));
                } else if on_stack[w as usize] {
                    low[v as usize] = low[v as usize].min(index[w as usize]);
                }
            } else {
                call.pop();
                if let Some(&(parent, _)) = call.last() {
                    low[parent as usize] = low[parent as usize].min(low[v as usize]);
                }
                if low[v as usize] == index[v as usize] {
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        comp[w as usize] = next_comp;
                        if w == v {
                            break;
                        }
                    }
                    next_comp += 1;
                }
            }
        }
    }
    comp
}

#[cfg(test)]
mod tests {
    use super::*;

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
