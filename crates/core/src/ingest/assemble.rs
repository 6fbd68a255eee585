//! Phase "assemble": nodes numbered along a Hilbert curve (neighbours close in memory),
//! edges by tail, and every edge's shape, length, speed, duration, class, flags and label.

use super::components::Network;
use super::segments::{Segment, Split};
use super::{BuildSummary, MIN_EDGE_LENGTH_M};
use crate::graph::names::NameTableBuilder;
use crate::graph::{NO_EDGE, RoadClass, RoadGraph, StopControl, edge_flags};
use crate::osm::OsmData;

/// Numbers the kept network into a [`RoadGraph`] (fills `network.final_id`); the labels'
/// strings stay in the returned builder until the controls phase has added the exits.
pub(super) fn assemble(
    data: &OsmData,
    split: &Split,
    network: &mut Network,
    summary: &mut BuildSummary,
) -> (RoadGraph, NameTableBuilder) {
    let n_temp = network.temp_to_osm.len();
    let Network {
        temp_to_osm,
        drafts,
        keep_node,
        seg_length_m,
        final_id: numbering,
        ..
    } = network;
    let segments = &split.segments;
    let vertices = &split.vertices;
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
    for d in drafts.iter_mut() {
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
    for d in drafts.iter() {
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
    let mut names = crate::graph::names::NameTableBuilder::new();
    g.edge_label.reserve(n_edges);
    for d in drafts.iter() {
        let s = segments[d.seg as usize];
        let way = &data.ways[s.way as usize];
        let p = &way.profile;
        let verts = &vertices[s.first as usize..(s.first + s.len) as usize];
        let start = g.shape_lonlat.len();
        g.shape_lonlat
            .extend(verts.iter().map(|&v| data.node_lonlat[v as usize]));
        g.shape_osm_id
            .extend(verts.iter().map(|&v| data.node_ids[v as usize]));
        if d.reversed {
            g.shape_lonlat[start..].reverse();
            g.shape_osm_id[start..].reverse();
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
                let way_len: f64 = way_segments_length(segments, seg_length_m, s.way);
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
    *numbering = final_id;
    (g, names)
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

/// Index along a Hilbert curve of order 16 (x, y in 0..65536).
pub(super) fn hilbert_index(mut x: u32, mut y: u32) -> u64 {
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
