//! The road graph everything routes on: intersections (and stop-control points) as nodes,
//! directed road segments as edges, in compact struct-of-arrays form (CSR adjacency), with
//! what the energy model needs per edge: geometry, length, speed limit, curves, grade and
//! the stop control that faces the direction of travel at the edge's end.
//!
//! Ways are split at every intersection and at every node carrying a stop control, so a
//! stop control always sits at an edge's end (`edge_end_control`). A two-way road gives two
//! directed edges, each with its own shape in travel order and its own curves.

pub mod chains;
pub mod grades;
pub mod io;
pub mod names;
pub mod order;
pub mod snap;
pub mod stations;

use std::ops::Range;

use serde::{Deserialize, Serialize};

// The vocabulary the layers share lives in `crate::vocab`; re-exported here because
// every user of the graph speaks it.
pub use crate::vocab::{
    EdgeCurve, NO_EDGE, RestrictionKind, RoadClass, Side, StopControl, edge_flags,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TurnRestriction {
    pub from_edge: u32,
    pub via_node: u32,
    pub to_edge: u32,
    pub kind: RestrictionKind,
}

/// The road graph. All `edge_*` arrays have one entry per directed edge, all `node_*`
/// arrays one per node; `*_start` arrays have one more entry than the thing they index,
/// so item `i` owns `start[i]..start[i + 1]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoadGraph {
    /// `[lon, lat]` in degrees (WGS84), GeoJSON order.
    pub node_lonlat: Vec<[f64; 2]>,
    pub node_osm_id: Vec<i64>,

    /// Outgoing edges of node `n`: `first_out[n]..first_out[n + 1]`. Edges are stored
    /// sorted by tail, so an edge id is also its position in the forward adjacency.
    pub first_out: Vec<u32>,
    pub edge_tail: Vec<u32>,
    pub edge_head: Vec<u32>,
    /// Geodesic length along the shape.
    pub edge_length_m: Vec<f32>,
    /// The legal speed used for driving: maxspeed, or the class default.
    pub edge_speed_kmh: Vec<f32>,
    /// Free-flow travel time: length over speed for roads, the crossing time for ferries.
    pub edge_duration_s: Vec<f32>,
    pub edge_class: Vec<RoadClass>,
    /// See [`edge_flags`].
    pub edge_flags: Vec<u8>,
    pub edge_way_id: Vec<i64>,
    /// The stop control at the edge's head that faces this edge's direction of travel.
    pub edge_end_control: Vec<StopControl>,
    /// The opposite directed edge of the same road segment, or [`NO_EDGE`] (one-way).
    pub edge_reverse: Vec<u32>,

    /// Shape of edge `e` in travel order: `shape_lonlat[edge_shape_start[e]..edge_shape_start[e + 1]]`,
    /// first point at the tail node, last at the head node.
    pub edge_shape_start: Vec<u32>,
    pub shape_lonlat: Vec<[f64; 2]>,
    /// Height of each shape point in metres, or empty when built without elevation.
    pub shape_elevation_m: Vec<f32>,
    /// OSM node id of each shape point (every shape point is an OSM node), or empty on a
    /// graph assembled in memory without them.
    pub shape_osm_id: Vec<i64>,

    /// Curves of edge `e`: `curves[edge_curve_start[e]..edge_curve_start[e + 1]]`, by offset.
    pub edge_curve_start: Vec<u32>,
    pub curves: Vec<EdgeCurve>,

    /// Sorted by `(via_node, from_edge, to_edge)`.
    pub restrictions: Vec<TurnRestriction>,

    /// Incoming edges of node `n`: `in_edges[first_in[n]..first_in[n + 1]]` (edge ids).
    pub first_in: Vec<u32>,
    pub in_edges: Vec<u32>,

    /// Rank of each directed edge in the nested-dissection order of the edge graph
    /// ([`order`]), the contraction order of `routing::cch`. Empty for graphs assembled in
    /// memory without it; `ecoroute build` always computes it.
    pub edge_rank: Vec<u32>,

    /// Label of each directed edge (an index into `labels`, see [`names`]); empty on a
    /// graph assembled in memory without names.
    pub edge_label: Vec<u32>,
    /// Deduplicated labels; label 0 is the empty one.
    pub labels: Vec<names::EdgeLabel>,
    /// `name:<language>` pairs `[language, name]` (string ids) of label `l`:
    /// `label_langs[label_lang_start[l]..label_lang_start[l + 1]]`.
    pub label_lang_start: Vec<u32>,
    pub label_langs: Vec<[u32; 2]>,
    /// Motorway exits on nodes, sorted by node.
    pub exits: Vec<names::NodeExit>,
    /// String `i` is `string_bytes[string_start[i]..string_start[i + 1]]` (UTF-8); string 0
    /// is empty.
    pub string_start: Vec<u32>,
    pub string_bytes: Vec<u8>,

    /// Charging stations snapped to the roads, in the order they were added (see
    /// [`stations`]); their texts are in the string table.
    pub charging_stations: Vec<stations::ChargingStation>,

    /// Roads the build dropped because they are not connected to the kept network (a
    /// clipped extract leaves such islands): road `i` is
    /// `dropped_road_lonlat[dropped_road_start[i]..dropped_road_start[i + 1]]`. Kept only
    /// to tell a point on one that its road is not connected; nothing routes on them.
    pub dropped_road_start: Vec<u32>,
    pub dropped_road_lonlat: Vec<[f64; 2]>,
}

impl RoadGraph {
    pub fn num_nodes(&self) -> usize {
        self.node_lonlat.len()
    }

    pub fn num_edges(&self) -> usize {
        self.edge_head.len()
    }

    /// Ids of the edges leaving `node`.
    pub fn out_edges(&self, node: u32) -> Range<u32> {
        let n = node as usize;
        self.first_out[n]..self.first_out[n + 1]
    }

    /// Ids of the edges arriving at `node`.
    pub fn in_edges_of(&self, node: u32) -> &[u32] {
        let n = node as usize;
        &self.in_edges[self.first_in[n] as usize..self.first_in[n + 1] as usize]
    }

    pub fn edge_shape(&self, edge: u32) -> &[[f64; 2]] {
        let e = edge as usize;
        &self.shape_lonlat[self.edge_shape_start[e] as usize..self.edge_shape_start[e + 1] as usize]
    }

    /// Roads the build dropped as disconnected (see [`RoadGraph::dropped_road_start`]),
    /// each as its line.
    pub fn dropped_roads(&self) -> impl Iterator<Item = &[[f64; 2]]> {
        self.dropped_road_start.windows(2).map(|w| {
            let (a, b) = (w[0] as usize, w[1] as usize);
            self.dropped_road_lonlat.get(a..b).unwrap_or(&[])
        })
    }

    pub(crate) fn validate_dropped_roads(&self) -> Result<(), String> {
        let starts = &self.dropped_road_start;
        if starts.is_empty() {
            return if self.dropped_road_lonlat.is_empty() {
                Ok(())
            } else {
                Err("dropped road points without their offsets".into())
            };
        }
        let ordered = starts.first() == Some(&0) && starts.windows(2).all(|w| w[0] <= w[1]);
        let closed = starts.last().map(|&l| l as usize) == Some(self.dropped_road_lonlat.len());
        if !(ordered && closed) {
            return Err("dropped road offsets do not cover their points in order".into());
        }
        Ok(())
    }

    /// Heights along the edge's shape, or `None` when the graph has no elevation.
    pub fn edge_elevation_m(&self, edge: u32) -> Option<&[f32]> {
        if self.shape_elevation_m.is_empty() {
            return None;
        }
        let e = edge as usize;
        Some(
            &self.shape_elevation_m
                [self.edge_shape_start[e] as usize..self.edge_shape_start[e + 1] as usize],
        )
    }

    /// OSM node ids along the edge's shape, or `None` when the graph has none.
    pub fn edge_shape_osm_ids(&self, edge: u32) -> Option<&[i64]> {
        if self.shape_osm_id.is_empty() {
            return None;
        }
        let e = edge as usize;
        self.shape_osm_id
            .get(self.edge_shape_start[e] as usize..self.edge_shape_start[e + 1] as usize)
    }

    pub fn edge_curves(&self, edge: u32) -> &[EdgeCurve] {
        let e = edge as usize;
        &self.curves[self.edge_curve_start[e] as usize..self.edge_curve_start[e + 1] as usize]
    }

    pub fn has_flag(&self, edge: u32, flag: u8) -> bool {
        self.edge_flags[edge as usize] & flag != 0
    }

    /// Restrictions whose via node is `node`.
    pub fn restrictions_at(&self, node: u32) -> &[TurnRestriction] {
        let start = self.restrictions.partition_point(|r| r.via_node < node);
        let end = self.restrictions.partition_point(|r| r.via_node <= node);
        &self.restrictions[start..end]
    }

    /// Whether a turn from `from_edge` into `to_edge` (which must leave `from_edge`'s head)
    /// is allowed by the turn restrictions.
    pub fn turn_allowed(&self, from_edge: u32, to_edge: u32) -> bool {
        let via = self.edge_head[from_edge as usize];
        let mut only_target = None;
        for r in self.restrictions_at(via) {
            if r.from_edge != from_edge {
                continue;
            }
            match r.kind {
                RestrictionKind::No if r.to_edge == to_edge => return false,
                RestrictionKind::No => {}
                RestrictionKind::Only => only_target = Some(r.to_edge),
            }
        }
        only_target.is_none_or(|only| only == to_edge)
    }
}
