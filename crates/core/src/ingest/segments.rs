//! Phase "segments": ways cut into pieces between graph nodes.

use super::BuildSummary;
use crate::osm::OsmData;

/// A piece of a way between two graph nodes: `vertices[first..first + len]` are OSM node
/// indices (into `OsmData::node_ids`) in way order.
#[derive(Debug, Clone, Copy)]
pub(super) struct Segment {
    pub way: u32,
    pub first: u32,
    pub len: u32,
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

/// What the segments phase hands on: the segments, the OSM node indices they run through,
/// how many ways use each OSM node and which OSM nodes became graph nodes.
pub(super) struct Split {
    pub use_count: Vec<u8>,
    pub is_graph_node: Vec<bool>,
    pub vertices: Vec<u32>,
    pub segments: Vec<Segment>,
}

/// Cuts every way at graph nodes (nodes shared by ways, way ends, stop controls), at
/// blocking barriers and at nodes missing from the extract; a closed way touching the
/// network once is cut at its middle vertex.
pub(super) fn split(data: &OsmData, summary: &mut BuildSummary) -> Split {
    let is_barrier = |id: i64| data.barriers.binary_search(&id).is_ok();
    let mut use_count = vec![0u8; data.node_ids.len()];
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
    let mut is_graph_node = vec![false; data.node_ids.len()];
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
        data,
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
            data,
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
    Split {
        use_count,
        is_graph_node,
        vertices,
        segments,
    }
}
