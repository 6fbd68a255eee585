//! Test-only: builds small, consistent road graphs (CSR, reverse twins, shapes, lengths)
//! from a node list and ways, so routing tests need no OSM extract.

use crate::geometry::geodesy::polyline_length_m;
use crate::graph::{NO_EDGE, RoadClass, RoadGraph, StopControl, edge_flags};

/// A road between two nodes; `via` are intermediate shape points `[lon, lat]`.
#[derive(Debug, Clone)]
pub struct TestRoad {
    pub from: u32,
    pub to: u32,
    pub speed_kmh: f32,
    pub oneway: bool,
    pub via: Vec<[f64; 2]>,
    /// Control at the `to` end (for the forward edge) and the `from` end (reverse edge).
    pub control_at_to: StopControl,
    pub control_at_from: StopControl,
}

impl TestRoad {
    pub fn new(from: u32, to: u32, speed_kmh: f32) -> Self {
        Self {
            from,
            to,
            speed_kmh,
            oneway: false,
            via: Vec::new(),
            control_at_to: StopControl::None,
            control_at_from: StopControl::None,
        }
    }

    pub fn oneway(mut self) -> Self {
        self.oneway = true;
        self
    }

    pub fn via(mut self, points: &[[f64; 2]]) -> Self {
        self.via = points.to_vec();
        self
    }

    pub fn stops(mut self, at_to: StopControl, at_from: StopControl) -> Self {
        self.control_at_to = at_to;
        self.control_at_from = at_from;
        self
    }
}

/// Local metres east/north around (14.5 E, 35.9 N) to `[lon, lat]`.
pub fn xy(east_m: f64, north_m: f64) -> [f64; 2] {
    let proj = crate::geometry::geodesy::LocalProjection::new([14.5, 35.9]);
    proj.to_lonlat([east_m, north_m])
}

struct RawEdge {
    tail: u32,
    head: u32,
    shape: Vec<[f64; 2]>,
    speed_kmh: f32,
    oneway: bool,
    control: StopControl,
    way: i64,
    road: usize,
    forward: bool,
}

/// Builds the graph; edges are sorted by tail, reverse twins linked.
pub fn build(nodes: &[[f64; 2]], roads: &[TestRoad]) -> RoadGraph {
    let mut raw = Vec::new();
    for (i, r) in roads.iter().enumerate() {
        let mut shape = vec![nodes[r.from as usize]];
        shape.extend(r.via.iter().copied());
        shape.push(nodes[r.to as usize]);
        let mut back = shape.clone();
        back.reverse();
        raw.push(RawEdge {
            tail: r.from,
            head: r.to,
            shape,
            speed_kmh: r.speed_kmh,
            oneway: r.oneway,
            control: r.control_at_to,
            way: i as i64 + 1,
            road: i,
            forward: true,
        });
        if !r.oneway {
            raw.push(RawEdge {
                tail: r.to,
                head: r.from,
                shape: back,
                speed_kmh: r.speed_kmh,
                oneway: false,
                control: r.control_at_from,
                way: i as i64 + 1,
                road: i,
                forward: false,
            });
        }
    }
    raw.sort_by_key(|e| (e.tail, e.road, !e.forward));
    let n = nodes.len();
    let mut g = RoadGraph {
        node_lonlat: nodes.to_vec(),
        node_osm_id: (1..=n as i64).collect(),
        ..RoadGraph::default()
    };
    g.first_out = vec![0; n + 1];
    for e in &raw {
        g.first_out[e.tail as usize + 1] += 1;
    }
    for i in 0..n {
        g.first_out[i + 1] += g.first_out[i];
    }
    g.edge_shape_start.push(0);
    g.edge_curve_start.push(0);
    for e in &raw {
        let length = polyline_length_m(&e.shape) as f32;
        g.edge_tail.push(e.tail);
        g.edge_head.push(e.head);
        g.edge_length_m.push(length);
        g.edge_speed_kmh.push(e.speed_kmh);
        g.edge_duration_s.push(length / (e.speed_kmh / 3.6));
        g.edge_class.push(RoadClass::Residential);
        g.edge_flags
            .push(if e.oneway { edge_flags::ONEWAY } else { 0 });
        g.edge_way_id.push(e.way);
        g.edge_end_control.push(e.control);
        g.shape_lonlat.extend(e.shape.iter().copied());
        g.edge_shape_start.push(g.shape_lonlat.len() as u32);
        g.edge_curve_start.push(0);
    }
    g.edge_reverse = vec![NO_EDGE; raw.len()];
    for (i, a) in raw.iter().enumerate() {
        if a.oneway {
            continue;
        }
        if let Some(j) = raw
            .iter()
            .position(|b| b.road == a.road && b.forward != a.forward)
        {
            g.edge_reverse[i] = j as u32;
        }
    }
    g.first_in = vec![0; n + 1];
    for e in &raw {
        g.first_in[e.head as usize + 1] += 1;
    }
    for i in 0..n {
        g.first_in[i + 1] += g.first_in[i];
    }
    let mut fill = g.first_in.clone();
    g.in_edges = vec![0; raw.len()];
    for (i, e) in raw.iter().enumerate() {
        let slot = &mut fill[e.head as usize];
        g.in_edges[*slot as usize] = i as u32;
        *slot += 1;
    }
    g.edge_rank = crate::graph::order::nested_dissection_ranks(&g);
    g
}

/// The directed edge from node `a` to node `b` (the first, if several).
pub fn edge(g: &RoadGraph, a: u32, b: u32) -> u32 {
    g.out_edges(a)
        .find(|&e| g.edge_head[e as usize] == b)
        .unwrap_or(NO_EDGE)
}

/// A `cols × rows` grid, 100 m apart, with mixed speeds and every fifth road one-way (a
/// deterministic pattern), for tests that need a graph with many equal-looking paths.
pub fn grid_graph(cols: u32, rows: u32) -> RoadGraph {
    let mut nodes = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            nodes.push(xy(f64::from(c) * 100.0, f64::from(r) * 100.0));
        }
    }
    let id = |c: u32, r: u32| r * cols + c;
    let mut roads = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let speed = [30.0, 50.0, 70.0][((c * 7 + r * 3) % 3) as usize];
            for (dc, dr) in [(1, 0), (0, 1)] {
                let (c2, r2) = (c + dc, r + dr);
                if c2 >= cols || r2 >= rows {
                    continue;
                }
                let road = TestRoad::new(id(c, r), id(c2, r2), speed);
                roads.push(if (c + 2 * r + dc) % 5 == 0 {
                    road.oneway()
                } else {
                    road
                });
            }
        }
    }
    build(&nodes, &roads)
}
