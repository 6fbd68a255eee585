//! Heights for every shape point of a graph being built: the elevation pass of the ingest.
//! The DEM reading and the smoothing along one road are `elevation`'s; this module walks
//! the graph's roads (`graph::chains`), hangs bridges and tunnels between their ends and
//! makes the roads meeting at a node agree on its height.

use std::path::Path;

use super::{BuildError, ElevationSummary, SpotHeight};
use crate::elevation::profile::{
    ROAD_SAMPLE_M, cumulative_m, design_max_grade, limit_grades_holding, local_linear,
    road_window_m,
};
use crate::elevation::{ElevationParams, HeightSource, SrtmTiles};
use crate::graph::{NO_EDGE, RoadGraph, chains, edge_flags};
use crate::vocab::LonLat;

/// Heights for every shape point from the SRTM tiles in `dir` that cover the graph.
/// `design_limits`: keep each road within its class's design grade
/// ([`ElevationParams::design_limits`]).
pub(super) fn add_elevation(
    g: &mut RoadGraph,
    dir: &Path,
    design_limits: bool,
) -> Result<ElevationSummary, BuildError> {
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
        design_limits,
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
        } else if source.height_m(LonLat::from(p)).is_some() {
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

/// Heights of every shape point of `graph` (the layout of `RoadGraph::shape_elevation_m`),
/// smoothed along whole roads (`graph::chains`) rather than edge by edge, so the noise at a
/// node does not stay pinned there:
/// - along each road the DEM is sampled at every vertex and at least every
///   [`ROAD_SAMPLE_M`]; bridges and tunnels take no samples (their heights come from the
///   ground either side), nor do DEM voids (`None` from the source): the road's own line is
///   a better fill than the terrain's;
/// - the samples are smoothed by local linear regression with a triangular kernel of
///   [`road_window_m`] (by the road's class and the DEM's posting), which keeps a steady
///   slope exactly and rounds off the DEM's noise;
/// - where roads meet, a node takes the height of the highest-class road passing through
///   it; every other road ending there is bent to it over a window from its end, so the
///   edges meeting at a node agree;
/// - a two-way road's twin edges get the same heights, reversed. Points of a road with no
///   known height at all get 0 (flat), as a graph without tiles.
pub fn graph_shape_elevation(
    graph: &RoadGraph,
    source: &impl HeightSource,
    params: &ElevationParams,
) -> Vec<f32> {
    let next = chains::continuations(graph);
    let roads = chains::chains(graph, &next);
    // Per road: heights at each edge's shape points (edge order), before node agreement.
    // `None`: a road with no ground sample at all (a bridge or tunnel that is a road of
    // its own, or all void): it hangs between the heights its ends get from other roads.
    let smoothed: Vec<Option<RoadHeights>> = roads
        .iter()
        .map(|road| smooth_road(graph, &road.edges, source, params))
        .collect();
    // Node heights: the through road of highest class wins; else the mean of the roads
    // ending there.
    let n_nodes = graph.num_nodes();
    let mut best: Vec<Option<(u8, f64)>> = vec![None; n_nodes];
    let mut ends: Vec<(f64, u32)> = vec![(0.0, 0); n_nodes];
    for (road, heights) in roads.iter().zip(&smoothed) {
        let Some((heights, supported)) = heights else {
            continue;
        };
        let k = road.edges.len();
        for (i, &e) in road.edges.iter().enumerate() {
            let rank = 20 - graph.edge_class[e as usize] as u8;
            let h_tail = heights[i][0];
            let tail = graph.edge_tail[e as usize] as usize;
            if !supported[i][0] {
                // Not measured here (a structure's end): leaves the node to other roads.
            } else if i > 0 || road.closed {
                if best[tail].is_none_or(|(r, _)| rank > r) {
                    best[tail] = Some((rank, h_tail));
                }
            } else {
                ends[tail].0 += h_tail;
                ends[tail].1 += 1;
            }
            if i + 1 == k && !road.closed && supported[i][supported[i].len() - 1] {
                let head = graph.edge_head[e as usize] as usize;
                let h = heights[i][heights[i].len() - 1];
                ends[head].0 += h;
                ends[head].1 += 1;
            }
        }
    }
    let mut node_h: Vec<Option<f64>> = (0..n_nodes)
        .map(|n| match best[n] {
            Some((_, h)) => Some(h),
            None if ends[n].1 > 0 => Some(ends[n].0 / f64::from(ends[n].1)),
            None => None,
        })
        .collect();
    fill_unknown_nodes(graph, &mut node_h);
    let mut out = vec![0f32; graph.shape_lonlat.len()];
    let mut done = vec![false; graph.num_edges()];
    for (road, heights) in roads.iter().zip(smoothed) {
        // A road with no ground sample of its own (all void, or a structure) is a straight
        // line between the heights its nodes got from other roads: with only a fade near
        // each pin, its middle would sit at 0 m.
        let measured = heights.is_some();
        let mut heights = heights.map(|(h, _)| h).unwrap_or_else(|| {
            road.edges
                .iter()
                .map(|&e| vec![0.0; graph.edge_shape(e).len()])
                .collect()
        });
        let ramp = if measured {
            BendRamp::Window
        } else {
            BendRamp::Linear
        };
        bend_to_nodes(graph, road, &mut heights, &node_h, params, ramp);
        hang_structures(graph, &road.edges, &mut heights);
        if params.design_limits {
            limit_road(graph, &road.edges, &mut heights, NodesHeld::Yes);
        }
        for (i, &e) in road.edges.iter().enumerate() {
            let range = graph.edge_shape_start[e as usize] as usize
                ..graph.edge_shape_start[e as usize + 1] as usize;
            for (o, h) in out[range].iter_mut().zip(&heights[i]) {
                *o = *h as f32;
            }
            done[e as usize] = true;
        }
    }
    // Twins: the same heights, reversed. Ferries: straight between their ends.
    for e in 0..graph.num_edges() {
        if done[e] {
            continue;
        }
        let range = graph.edge_shape_start[e] as usize..graph.edge_shape_start[e + 1] as usize;
        let twin = graph.edge_reverse[e];
        if twin != NO_EDGE && done[twin as usize] {
            let t = graph.edge_shape_start[twin as usize] as usize
                ..graph.edge_shape_start[twin as usize + 1] as usize;
            if t.len() == range.len() {
                let back: Vec<f32> = out[t].iter().rev().copied().collect();
                out[range].copy_from_slice(&back);
                continue;
            }
        }
        let shape = &graph.shape_lonlat[range.clone()];
        let s = cumulative_m(shape);
        let (a, b) = (
            node_h[graph.edge_tail[e] as usize].unwrap_or(0.0),
            node_h[graph.edge_head[e] as usize].unwrap_or(0.0),
        );
        let total = s.last().copied().unwrap_or(0.0).max(1e-9);
        for (o, d) in out[range].iter_mut().zip(&s) {
            *o = (a + (b - a) * d / total) as f32;
        }
    }
    out
}

/// Heights at each edge's shape points along one road, and whether each was measured (a
/// ground sample within half a window).
type RoadHeights = (Vec<Vec<f64>>, Vec<Vec<bool>>);

/// Heights at the shape points of `edges` (one road, in travel order), smoothed along it.
fn smooth_road(
    graph: &RoadGraph,
    edges: &[u32],
    source: &impl HeightSource,
    params: &ElevationParams,
) -> Option<RoadHeights> {
    // Road distance of every shape point, and the DEM samples along the road.
    let mut point_s: Vec<Vec<f64>> = Vec::with_capacity(edges.len());
    let mut sample_s: Vec<f64> = Vec::new();
    let mut sample_h: Vec<Option<f64>> = Vec::new();
    let mut window_weighted = 0.0;
    let mut s0 = 0.0;
    for &e in edges {
        let shape = graph.edge_shape(e);
        let cum = cumulative_m(shape);
        let structure =
            graph.edge_flags[e as usize] & (edge_flags::BRIDGE | edge_flags::TUNNEL) != 0;
        let length = cum.last().copied().unwrap_or(0.0);
        window_weighted += length * road_window_m(graph.edge_class[e as usize], params.posting_m);
        for (k, w) in shape.windows(2).enumerate() {
            let run = cum[k + 1] - cum[k];
            let pieces = (run / ROAD_SAMPLE_M).ceil().max(1.0) as usize;
            for j in 0..pieces {
                let t = j as f64 / pieces as f64;
                let p = [
                    w[0][0] + (w[1][0] - w[0][0]) * t,
                    w[0][1] + (w[1][1] - w[0][1]) * t,
                ];
                sample_s.push(s0 + cum[k] + run * t);
                sample_h.push(if structure {
                    None
                } else {
                    source.height_m(LonLat::from(p))
                });
            }
        }
        point_s.push(cum.iter().map(|c| s0 + c).collect());
        s0 += length;
    }
    if let Some(&last) = edges.last() {
        let shape = graph.edge_shape(last);
        let p = shape[shape.len() - 1];
        let structure =
            graph.edge_flags[last as usize] & (edge_flags::BRIDGE | edge_flags::TUNNEL) != 0;
        sample_s.push(s0);
        sample_h.push(if structure {
            None
        } else {
            source.height_m(LonLat::from(p))
        });
    }
    // Structures' ends on the ground: a bridge's first and last samples are its abutments.
    let window = if s0 > 0.0 { window_weighted / s0 } else { 40.0 };
    let known: Vec<usize> = (0..sample_h.len())
        .filter(|&i| sample_h[i].is_some())
        .collect();
    if known.is_empty() {
        return None;
    }
    let evaluate = |at: &[f64]| -> Vec<f64> {
        let ks: Vec<f64> = known.iter().map(|&i| sample_s[i]).collect();
        let kh: Vec<f64> = known.iter().map(|&i| sample_h[i].unwrap_or(0.0)).collect();
        at.iter()
            .map(|&x| local_linear(&ks, &kh, x, window))
            .collect()
    };
    let mut out: Vec<Vec<f64>> = point_s.iter().map(|ps| evaluate(ps)).collect();
    if params.design_limits {
        limit_road(graph, edges, &mut out, NodesHeld::No);
    }
    // A point is measured when a ground sample lies within half a window of it; others
    // (a structure's far end, where the road ends on it) take their node's height.
    let ks: Vec<f64> = known.iter().map(|&i| sample_s[i]).collect();
    let near = |x: f64| {
        let k = ks.partition_point(|&v| v < x);
        let d = [k.checked_sub(1), (k < ks.len()).then_some(k)]
            .into_iter()
            .flatten()
            .map(|j| (ks[j] - x).abs())
            .fold(f64::INFINITY, f64::min);
        d <= window / 2.0
    };
    let supported: Vec<Vec<bool>> = point_s
        .iter()
        .map(|ps| ps.iter().map(|&x| near(x)).collect())
        .collect();
    Some((out, supported))
}

/// Keeps a road's heights (per edge, its shape points in travel order) within the grade
/// each edge's class is built to ([`design_max_grade`]), over the whole road at once, each
/// node between two edges one point. Twice per road: on the smoothed profile
/// ([`NodesHeld::No`]), and once the road is bent to its nodes' heights
/// ([`NodesHeld::Yes`]): a road meeting a higher-class one whose smoothed height there
/// differs by metres was bent over its window, or over half its length when shorter, and
/// could come out far steeper than its class allows; then the nodes and the structures'
/// points hold and only the ground between moves.
fn limit_road(graph: &RoadGraph, edges: &[u32], heights: &mut [Vec<f64>], held: NodesHeld) {
    let (mut s, mut h, mut max_grade, mut fixed) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut s0 = 0.0;
    for (i, &e) in edges.iter().enumerate() {
        let cum = cumulative_m(graph.edge_shape(e));
        let limit = design_max_grade(graph.edge_class[e as usize]);
        let structure =
            graph.edge_flags[e as usize] & (edge_flags::BRIDGE | edge_flags::TUNNEL) != 0;
        let last = cum.len() - 1;
        for (k, (&c, &y)) in cum.iter().zip(&heights[i]).enumerate() {
            if i > 0 && k == 0 {
                continue;
            }
            if k > 0 {
                max_grade.push(limit);
            }
            s.push(s0 + c);
            h.push(y);
            fixed.push(held == NodesHeld::Yes && (k == 0 || k == last || structure));
        }
        s0 += cum[last];
    }
    limit_grades_holding(&s, &mut h, &max_grade, &fixed);
    let mut at = 0;
    for (i, hs) in heights.iter_mut().enumerate() {
        if i > 0 {
            at -= 1;
        }
        for v in hs.iter_mut() {
            *v = h[at];
            at += 1;
        }
    }
}

/// Whether [`limit_road`] holds a road's nodes and structures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NodesHeld {
    No,
    Yes,
}

/// Bridges and tunnels of a road: straight between the heights at their ends (after the
/// road's ends were bent to their nodes, so a structure that ends a road hangs from the
/// node's height).
fn hang_structures(graph: &RoadGraph, edges: &[u32], out: &mut [Vec<f64>]) {
    let mut point_s: Vec<Vec<f64>> = Vec::with_capacity(edges.len());
    let mut s0 = 0.0;
    for &e in edges {
        let cum = cumulative_m(graph.edge_shape(e));
        let len = cum.last().copied().unwrap_or(0.0);
        point_s.push(cum.iter().map(|c| s0 + c).collect());
        s0 += len;
    }
    let mut i = 0;
    while i < edges.len() {
        let is_structure =
            |e: u32| graph.edge_flags[e as usize] & (edge_flags::BRIDGE | edge_flags::TUNNEL) != 0;
        if !is_structure(edges[i]) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < edges.len() && is_structure(edges[j + 1]) {
            j += 1;
        }
        let (sa, ha) = (point_s[i][0], out[i][0]);
        let (sb, hb) = (point_s[j][point_s[j].len() - 1], out[j][out[j].len() - 1]);
        for k in i..=j {
            for (h, &sx) in out[k].iter_mut().zip(&point_s[k]) {
                let t = if sb > sa { (sx - sa) / (sb - sa) } else { 0.5 };
                *h = ha + (hb - ha) * t;
            }
        }
        i = j + 1;
    }
}

/// Nodes that no road gave a height (every road there lies in a DEM void) take the mean of
/// their known neighbours, spreading outwards, so a void is bridged by the terrain around
/// it. A component with no known height at all stays unknown (flat at 0 m).
fn fill_unknown_nodes(graph: &RoadGraph, node_h: &mut [Option<f64>]) {
    let mut frontier: Vec<usize> = (0..node_h.len()).filter(|&n| node_h[n].is_none()).collect();
    while !frontier.is_empty() {
        let mut filled: Vec<(usize, f64)> = Vec::new();
        for &n in &frontier {
            let (mut sum, mut count) = (0.0, 0u32);
            let out = graph
                .out_edges(n as u32)
                .map(|e| graph.edge_head[e as usize]);
            let inc = graph
                .in_edges_of(n as u32)
                .iter()
                .map(|&e| graph.edge_tail[e as usize]);
            for m in out.chain(inc) {
                if let Some(h) = node_h[m as usize] {
                    sum += h;
                    count += 1;
                }
            }
            if count > 0 {
                filled.push((n, sum / f64::from(count)));
            }
        }
        if filled.is_empty() {
            break;
        }
        for &(n, h) in &filled {
            node_h[n] = Some(h);
        }
        frontier.retain(|&n| node_h[n].is_none());
    }
}

/// How far a node's height correction reaches along a road.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BendRamp {
    /// Over the road's smoothing window from each node (a measured road keeps its shape).
    Window,
    /// All the way to the next node: the road is a straight line between its nodes.
    Linear,
}

/// Bends a road's heights so each end meets its node's height: the difference at an end
/// fades out linearly over the road's window (or half the road, when shorter), so the
/// road keeps its own smoothed profile away from its ends.
fn bend_to_nodes(
    graph: &RoadGraph,
    road: &chains::Chain,
    heights: &mut [Vec<f64>],
    node_h: &[Option<f64>],
    params: &ElevationParams,
    reach: BendRamp,
) {
    let edges = &road.edges;
    let (Some(&first), Some(&last)) = (edges.first(), edges.last()) else {
        return;
    };
    let mut s: Vec<Vec<f64>> = Vec::with_capacity(edges.len());
    let mut s0 = 0.0;
    for &e in edges {
        let cum = cumulative_m(graph.edge_shape(e));
        let len = cum.last().copied().unwrap_or(0.0);
        s.push(cum.iter().map(|c| s0 + c).collect());
        s0 += len;
    }
    let total = s0.max(1e-9);
    let window = road_window_m(graph.edge_class[first as usize], params.posting_m);
    let ramp = match reach {
        BendRamp::Window => window.min(total / 2.0).max(1e-9),
        BendRamp::Linear => f64::INFINITY,
    };
    // Every node along the road: pinned at its node's height; between two pinned points
    // the difference is interpolated, fading over `ramp` from each.
    let mut pins: Vec<(f64, f64)> = Vec::new();
    for (i, &e) in edges.iter().enumerate() {
        let tail = graph.edge_tail[e as usize] as usize;
        if let Some(h) = node_h[tail] {
            pins.push((s[i][0], h - heights[i][0]));
        }
    }
    let head = graph.edge_head[last as usize] as usize;
    let k = edges.len() - 1;
    if let Some(h) = node_h[head] {
        pins.push((total, h - heights[k][heights[k].len() - 1]));
    }
    if pins.is_empty() {
        return;
    }
    for (i, hs) in heights.iter_mut().enumerate() {
        for (h, &x) in hs.iter_mut().zip(&s[i]) {
            // The pins either side of x.
            let after = pins.partition_point(|p| p.0 < x);
            let correction = match (after.checked_sub(1).map(|b| pins[b]), pins.get(after)) {
                (Some(a), Some(b)) if b.0 - a.0 <= 2.0 * ramp => {
                    let t = if b.0 > a.0 {
                        (x - a.0) / (b.0 - a.0)
                    } else {
                        0.5
                    };
                    a.1 + (b.1 - a.1) * t
                }
                (a, b) => {
                    let fa = a.map_or(0.0, |a| a.1 * (1.0 - (x - a.0) / ramp).max(0.0));
                    let fb = b.map_or(0.0, |b| b.1 * (1.0 - (b.0 - x) / ramp).max(0.0));
                    fa + fb
                }
            };
            *h += correction;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::geodesy::LocalProjection;
    use crate::graph::grades::edge_grade_profile;

    const ORIGIN: [f64; 2] = [14.5, 35.9];

    /// A synthetic 3 arc-second tile N35E014 rising 3 m per column eastward and 2 m per
    /// row northward, written to a temporary folder and read back.
    fn synthetic_tiles() -> (tempfile::TempDir, SrtmTiles) {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let n = 1201usize;
        let mut bytes = Vec::with_capacity(n * n * 2);
        for r in 0..n {
            for c in 0..n {
                let h = (3 * c + 2 * (n - 1 - r)) as i16;
                bytes.extend_from_slice(&h.to_be_bytes());
            }
        }
        std::fs::write(dir.path().join("N35E014.hgt"), bytes).unwrap_or_else(|e| panic!("{e}"));
        let tiles = SrtmTiles::open_dir(dir.path()).unwrap_or_else(|e| panic!("{e}"));
        (dir, tiles)
    }

    #[test]
    fn a_synthetic_tile_gives_the_expected_grades_on_a_graph() {
        use crate::graph::snap::tests::graph_from;
        let (_dir, tiles) = synthetic_tiles();
        // h = 3 col + 2 row_from_south: a plane, which bilinear interpolation reproduces.
        // Metres per column and per row at 35.9° N:
        let per_col_m = crate::geometry::geodesy::EARTH_RADIUS_M.to_radians() / 1200.0
            * 35.9f64.to_radians().cos();
        let per_row_m = crate::geometry::geodesy::EARTH_RADIUS_M.to_radians() / 1200.0;
        let east_grade = 3.0 / per_col_m;
        let north_grade = 2.0 / per_row_m;
        let proj = LocalProjection::new(ORIGIN);
        let at = |x: f64, y: f64| proj.to_lonlat([x, y]);
        // 0 → 1: 600 m east with vertices every 50 m; 1 → 2 → 3: north over a bridge in
        // two edges (node 2 touches only bridge edges), 3 → 0 closes the loop.
        // Stubs at 0 and 1 (to 4 and 5) make them junctions where the roads end: the
        // smoothing runs along each road, and a road's own slope stays exact to its ends.
        let nodes = [
            at(0.0, 0.0),
            at(600.0, 0.0),
            at(600.0, 200.0),
            at(600.0, 400.0),
            at(-300.0, 0.0),
            at(600.0, -300.0),
        ];
        let east_inner: Vec<[f64; 2]> = (1..12).map(|i| at(50.0 * f64::from(i), 0.0)).collect();
        let bridge_a: Vec<[f64; 2]> = (1..4).map(|i| at(600.0, 50.0 * f64::from(i))).collect();
        let bridge_b: Vec<[f64; 2]> = (5..8).map(|i| at(600.0, 50.0 * f64::from(i))).collect();
        let mut g = graph_from(
            &nodes,
            &[
                (0, 1, east_inner, true),
                (1, 2, bridge_a, true),
                (2, 3, bridge_b, true),
                (3, 0, vec![], true),
                (4, 0, vec![], true),
                (5, 1, vec![], true),
            ],
        );
        for e in 0..g.num_edges() {
            let (t, h) = (g.edge_tail[e], g.edge_head[e]);
            if matches!((t, h), (1, 2) | (2, 1) | (2, 3) | (3, 2)) {
                g.edge_flags[e] |= edge_flags::BRIDGE;
            }
        }
        // A 30 m deep gorge under the bridge, which the bridge's heights must ignore.
        let gorge = |at: LonLat| {
            let [x, y] = proj.to_local(at.to_array());
            let deep = (x - 600.0).abs() < 30.0 && (100.0..300.0).contains(&y);
            tiles.height_m(at).map(|h| if deep { h - 30.0 } else { h })
        };
        g.shape_elevation_m = graph_shape_elevation(&g, &gorge, &ElevationParams::default());
        assert_eq!(g.shape_elevation_m.len(), g.shape_lonlat.len());
        let mut worst_east: f64 = 0.0;
        let mut worst_north: f64 = 0.0;
        for e in 0..g.num_edges() as u32 {
            let (t, h) = (g.edge_tail[e as usize], g.edge_head[e as usize]);
            let profile = edge_grade_profile(&g, e);
            let total: f64 = profile.iter().map(|s| s.length_m).sum();
            assert!((total - f64::from(g.edge_length_m[e as usize])).abs() < 0.01);
            let expected = match (t, h) {
                (0, 1) => east_grade,
                (1, 0) => -east_grade,
                (1, 2) | (2, 3) => north_grade,
                (2, 1) | (3, 2) => -north_grade,
                _ => continue,
            };
            for step in &profile {
                let err = (step.grade - expected).abs();
                if matches!((t, h), (0, 1) | (1, 0)) {
                    worst_east = worst_east.max(err);
                } else {
                    worst_north = worst_north.max(err);
                }
            }
        }
        assert!(worst_east < 1e-3, "east worst grade error {worst_east}");
        // On the bridge the two edges are one straight slope from ground end to ground end.
        assert!(
            worst_north < 0.002,
            "bridge worst grade error {worst_north}"
        );
        // The whole east edge climbs by the expected amount.
        let e01 = (0..g.num_edges() as u32)
            .find(|&e| g.edge_tail[e as usize] == 0 && g.edge_head[e as usize] == 1)
            .unwrap_or(0);
        let h = g.edge_elevation_m(e01).unwrap_or(&[]);
        let climb = f64::from(h[h.len() - 1] - h[0]);
        assert!((climb - 600.0 * east_grade).abs() < 1.0, "{climb}");
        // Twins carry the same heights, reversed.
        for e in 0..g.num_edges() as u32 {
            let twin = g.edge_reverse[e as usize];
            let mut back = g.edge_elevation_m(twin).unwrap_or(&[]).to_vec();
            back.reverse();
            assert_eq!(g.edge_elevation_m(e).unwrap_or(&[]), back.as_slice());
        }
    }

    #[test]
    fn a_graph_without_elevation_has_zero_grades() {
        use crate::graph::snap::tests::graph_from;
        let proj = LocalProjection::new(ORIGIN);
        let g = graph_from(
            &[proj.to_lonlat([0.0, 0.0]), proj.to_lonlat([100.0, 0.0])],
            &[(0, 1, vec![proj.to_lonlat([50.0, 10.0])], false)],
        );
        let profile = edge_grade_profile(&g, 0);
        assert_eq!(profile.len(), 2);
        assert!(profile.iter().all(|s| s.grade == 0.0));
    }
}
