//! Heights along roads and the grades they give. Pure: heights come from a
//! [`HeightSource`], nothing here reads files.
//!
//! - Vertices on the ground take the terrain height (bilinear in the DEM). A vertex with
//!   no height (outside the tiles) is interpolated along the road from its neighbours.
//! - Bridges and tunnels do not follow the terrain: their inner vertices are interpolated
//!   linearly, by distance, between the heights at the structure's two ends. In a graph a
//!   bridge may be split into several edges; a node all of whose edges are bridges or
//!   tunnels has its height interpolated the same way between the nearest ground nodes
//!   (a discrete Laplace equation weighted by edge length, which on a chain is exactly
//!   linear interpolation by distance).
//! - Ground heights are then lightly smoothed along the road with a triangular kernel
//!   [`ElevationParams::smoothing_window_m`] wide (weighted by the road length each vertex
//!   stands for): SRTM's bilinear surface has kinks at every 30 or 90 m posting and a few
//!   metres of noise, which would otherwise show as grade spikes. The ends of an edge are
//!   kept at their node's height so that edges meeting at a node agree.

use crate::geometry::geodesy::haversine_m;
use crate::graph::{RoadGraph, edge_flags};

use super::HeightSource;

/// Grades steeper than this (±) in a grade profile are clipped: the steepest public roads
/// are around 35 %, and a steeper step is a DEM artefact (a cliff edge, a building) on a
/// short segment.
pub const MAX_GRADE: f64 = 0.35;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElevationParams {
    /// Width of the triangular smoothing kernel along the road. Default 40 m: about half
    /// a 3 arc-second posting, enough to round off the bilinear surface's kinks and
    /// per-sample noise without flattening hills, which span hundreds of metres.
    pub smoothing_window_m: f64,
}

impl Default for ElevationParams {
    fn default() -> Self {
        Self {
            smoothing_window_m: 40.0,
        }
    }
}

/// Heights of a way's vertices (`points` as `[lon, lat]`). `on_structure[i]` tells whether
/// segment `i` (from vertex `i` to `i + 1`) is a bridge or tunnel; it may be empty (no
/// structures) or have one entry per segment. The way's end vertices are taken to be on
/// the ground. `None` when no vertex has a known height, or `on_structure` has a wrong
/// length.
pub fn way_heights(
    points: &[[f64; 2]],
    on_structure: &[bool],
    source: &impl HeightSource,
    params: &ElevationParams,
) -> Option<Vec<f64>> {
    let n = points.len();
    if n == 0 || !(on_structure.is_empty() || on_structure.len() + 1 == n) {
        return None;
    }
    let structure = |seg: usize| on_structure.get(seg).copied().unwrap_or(false);
    // A vertex between two structure segments is in the air.
    let in_air = |i: usize| i > 0 && i + 1 < n && structure(i - 1) && structure(i);
    let s = cumulative_m(points);
    let raw: Vec<Option<f64>> = (0..n)
        .map(|i| {
            if in_air(i) {
                None
            } else {
                source.height_m(points[i][1], points[i][0])
            }
        })
        .collect();
    // Ground vertices first: fill unknown ones along the road, smooth, then hang the
    // structures between their ends.
    let ground: Vec<usize> = (0..n).filter(|&i| !in_air(i)).collect();
    let ground_s: Vec<f64> = ground.iter().map(|&i| s[i]).collect();
    let ground_h = fill_along(
        &ground_s,
        &ground.iter().map(|&i| raw[i]).collect::<Vec<_>>(),
    )?;
    let fixed = vec![false; ground.len()];
    let smoothed = smooth_along(&ground_s, &ground_h, &fixed, params.smoothing_window_m);
    let mut known: Vec<Option<f64>> = vec![None; n];
    for (k, &i) in ground.iter().enumerate() {
        known[i] = Some(smoothed[k]);
    }
    fill_along(&s, &known)
}

/// Heights of every shape point of `graph` (the layout of `RoadGraph::shape_elevation_m`),
/// edges flagged [`edge_flags::BRIDGE`] or [`edge_flags::TUNNEL`] interpolated between
/// their ends, the others following the terrain, lightly smoothed. Points with no known
/// height anywhere on their connected structure get 0 (flat), as a graph without tiles.
/// A two-way road's twin edges get the same heights, reversed.
pub fn graph_shape_elevation(
    graph: &RoadGraph,
    source: &impl HeightSource,
    params: &ElevationParams,
) -> Vec<f32> {
    let node_h = node_heights(graph, source);
    let mut out = vec![0f32; graph.shape_lonlat.len()];
    for e in 0..graph.num_edges() {
        let range = graph.edge_shape_start[e] as usize..graph.edge_shape_start[e + 1] as usize;
        let n = range.len();
        if n == 0 {
            continue;
        }
        let twin = graph
            .edge_reverse
            .get(e)
            .copied()
            .unwrap_or(crate::graph::NO_EDGE) as usize;
        if twin < e {
            let t =
                graph.edge_shape_start[twin] as usize..graph.edge_shape_start[twin + 1] as usize;
            if t.len() == n {
                let twin_heights: Vec<f32> = out[t].iter().rev().copied().collect();
                out[range].copy_from_slice(&twin_heights);
                continue;
            }
        }
        let shape = &graph.shape_lonlat[range.clone()];
        let s = cumulative_m(shape);
        let (tail, head) = (graph.edge_tail[e] as usize, graph.edge_head[e] as usize);
        let mut known: Vec<Option<f64>> = vec![None; n];
        let structure = graph.edge_flags[e] & (edge_flags::BRIDGE | edge_flags::TUNNEL) != 0;
        if !structure {
            for (k, p) in shape.iter().enumerate() {
                known[k] = source.height_m(p[1], p[0]);
            }
        }
        known[0] = Some(node_h[tail]);
        known[n - 1] = Some(node_h[head]);
        let heights = fill_along(&s, &known).unwrap_or_else(|| vec![0.0; n]);
        let heights = if structure {
            heights
        } else {
            let mut fixed = vec![false; n];
            fixed[0] = true;
            fixed[n - 1] = true;
            smooth_along(&s, &heights, &fixed, params.smoothing_window_m)
        };
        for (o, h) in out[range].iter_mut().zip(heights) {
            *o = h as f32;
        }
    }
    out
}

/// Node heights: the terrain at ground nodes; nodes that only bridges or tunnels touch,
/// or where the terrain is unknown, interpolated between the known ones over the edges
/// (Gauss-Seidel on the length-weighted Laplacian). Nodes that reach no known height: 0.
fn node_heights(graph: &RoadGraph, source: &impl HeightSource) -> Vec<f64> {
    let nodes = graph.num_nodes();
    let mut touches_ground = vec![false; nodes];
    let mut touched = vec![false; nodes];
    for e in 0..graph.num_edges() {
        let ground = graph.edge_flags[e] & (edge_flags::BRIDGE | edge_flags::TUNNEL) == 0;
        for node in [graph.edge_tail[e], graph.edge_head[e]] {
            touched[node as usize] = true;
            touches_ground[node as usize] |= ground;
        }
    }
    let mut height = vec![0f64; nodes];
    let mut free = vec![false; nodes];
    for n in 0..nodes {
        let p = graph.node_lonlat[n];
        let terrain = source.height_m(p[1], p[0]);
        match terrain {
            Some(h) if touches_ground[n] || !touched[n] => height[n] = h,
            _ => {
                free[n] = true;
                height[n] = terrain.unwrap_or(f64::NAN);
            }
        }
    }
    let free_nodes: Vec<usize> = (0..nodes).filter(|&n| free[n]).collect();
    if free_nodes.is_empty() {
        return height;
    }
    // Neighbours of free nodes with weights 1/length.
    let mut slot = vec![usize::MAX; nodes];
    for (k, &n) in free_nodes.iter().enumerate() {
        slot[n] = k;
    }
    let mut neighbours: Vec<Vec<(usize, f64)>> = vec![Vec::new(); free_nodes.len()];
    for e in 0..graph.num_edges() {
        let (a, b) = (graph.edge_tail[e] as usize, graph.edge_head[e] as usize);
        if a == b {
            continue;
        }
        let w = 1.0 / f64::from(graph.edge_length_m[e]).max(0.1);
        if slot[a] != usize::MAX {
            neighbours[slot[a]].push((b, w));
        }
        if slot[b] != usize::MAX {
            neighbours[slot[b]].push((a, w));
        }
    }
    // Which free nodes reach a fixed one; the others keep their terrain height (or 0).
    let mut reaches = vec![false; free_nodes.len()];
    let mut stack: Vec<usize> = (0..free_nodes.len())
        .filter(|&k| neighbours[k].iter().any(|&(m, _)| !free[m]))
        .collect();
    for &k in &stack {
        reaches[k] = true;
    }
    while let Some(k) = stack.pop() {
        for &(m, _) in &neighbours[k] {
            let j = slot[m];
            if j != usize::MAX && !reaches[j] {
                reaches[j] = true;
                stack.push(j);
            }
        }
    }
    let mean_fixed = |k: usize, height: &[f64]| {
        let (sum, w) = neighbours[k]
            .iter()
            .filter(|&&(m, _)| height[m].is_finite())
            .fold((0.0, 0.0), |(s, t), &(m, w)| (s + w * height[m], t + w));
        (w > 0.0).then(|| sum / w)
    };
    for (k, &n) in free_nodes.iter().enumerate() {
        if !reaches[k] {
            if !height[n].is_finite() {
                height[n] = 0.0;
            }
        } else {
            height[n] = f64::NAN;
        }
    }
    // Start from the known neighbours' mean, then relax. Structures are short chains, so
    // this converges in a few dozen sweeps; the cap only bounds a pathological input.
    for _ in 0..2000 {
        let mut change: f64 = 0.0;
        for (k, &n) in free_nodes.iter().enumerate() {
            if !reaches[k] {
                continue;
            }
            if let Some(h) = mean_fixed(k, &height) {
                let old = height[n];
                change = change.max(if old.is_finite() {
                    (h - old).abs()
                } else {
                    f64::INFINITY
                });
                height[n] = h;
            }
        }
        if change < 1e-4 {
            break;
        }
    }
    for h in &mut height {
        if !h.is_finite() {
            *h = 0.0;
        }
    }
    height
}

/// Rise over run of each segment of `shape_lonlat` with heights `heights_m`; 0 for a
/// segment without length. Raw (not clipped).
pub fn segment_grades(shape_lonlat: &[[f64; 2]], heights_m: &[f32]) -> Vec<f64> {
    shape_lonlat
        .windows(2)
        .zip(heights_m.windows(2))
        .map(|(p, h)| {
            let run = haversine_m(p[0], p[1]);
            if run > 1e-3 {
                f64::from(h[1] - h[0]) / run
            } else {
                0.0
            }
        })
        .collect()
}

/// A stretch of constant grade along an edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradeStep {
    /// Where it starts, from the edge's tail.
    pub from_m: f64,
    pub length_m: f64,
    /// Rise over run, clipped to ±[`MAX_GRADE`].
    pub grade: f64,
}

/// The grade profile of `edge`, one step per shape segment. A graph without elevation
/// gives grade 0 throughout.
pub fn edge_grade_profile(graph: &RoadGraph, edge: u32) -> Vec<GradeStep> {
    let shape = graph.edge_shape(edge);
    let grades = match graph.edge_elevation_m(edge) {
        Some(h) if h.len() == shape.len() => segment_grades(shape, h),
        _ => vec![0.0; shape.len().saturating_sub(1)],
    };
    let mut from_m = 0.0;
    shape
        .windows(2)
        .zip(grades)
        .map(|(p, grade)| {
            let length_m = haversine_m(p[0], p[1]);
            let step = GradeStep {
                from_m,
                length_m,
                grade: grade.clamp(-MAX_GRADE, MAX_GRADE),
            };
            from_m += length_m;
            step
        })
        .collect()
}

fn cumulative_m(points: &[[f64; 2]]) -> Vec<f64> {
    let mut s = Vec::with_capacity(points.len());
    let mut total = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            total += haversine_m(points[i - 1], *p);
        }
        s.push(total);
    }
    s
}

/// Unknown values linearly interpolated by distance between known ones, held constant
/// beyond the first and last known. `None` when nothing is known.
fn fill_along(s: &[f64], values: &[Option<f64>]) -> Option<Vec<f64>> {
    let known: Vec<usize> = (0..values.len())
        .filter(|&i| values[i].is_some_and(f64::is_finite))
        .collect();
    let (&first, &last) = (known.first()?, known.last()?);
    let value = |i: usize| values[i].unwrap_or(0.0);
    let mut out = vec![0.0; values.len()];
    for (i, o) in out.iter_mut().enumerate() {
        *o = if i <= first {
            value(first)
        } else if i >= last {
            value(last)
        } else {
            // The known neighbours around i.
            let k = known.partition_point(|&j| j < i);
            let (a, b) = (known[k - 1], known[k]);
            if b == i {
                value(i)
            } else {
                let span = s[b] - s[a];
                let t = if span > 0.0 {
                    (s[i] - s[a]) / span
                } else {
                    0.5
                };
                value(a) + t * (value(b) - value(a))
            }
        };
    }
    Some(out)
}

/// Triangular-kernel smoothing by distance: at each vertex, the value at that point of a
/// straight line fitted by weighted least squares to its neighbours (local linear
/// regression), so a steady slope stays exactly itself even at a way's ends, where the
/// kernel is one-sided. Each vertex is weighted by the kernel and by the length of road it
/// stands for (half of each adjacent segment); `fixed` vertices keep their value.
fn smooth_along(s: &[f64], h: &[f64], fixed: &[bool], window_m: f64) -> Vec<f64> {
    let n = h.len();
    let half = window_m / 2.0;
    if n < 3 || half.is_nan() || half <= 0.0 {
        return h.to_vec();
    }
    let span = |j: usize| {
        let a = if j > 0 { s[j] - s[j - 1] } else { 0.0 };
        let b = if j + 1 < n { s[j + 1] - s[j] } else { 0.0 };
        ((a + b) / 2.0).max(1e-3)
    };
    let mut out = h.to_vec();
    let mut lo = 0;
    for i in 0..n {
        if fixed[i] {
            continue;
        }
        while s[i] - s[lo] > half {
            lo += 1;
        }
        let (mut sw, mut swd, mut swdd, mut swh, mut swdh) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut j = lo;
        while j < n && s[j] - s[i] <= half {
            let d = s[j] - s[i];
            let w = (1.0 - d.abs() / half).max(0.0) * span(j);
            sw += w;
            swd += w * d;
            swdd += w * d * d;
            swh += w * h[j];
            swdh += w * d * h[j];
            j += 1;
        }
        if sw <= 0.0 {
            continue;
        }
        let det = sw * swdd - swd * swd;
        // With a single neighbour in reach the slope is unknown: plain weighted mean.
        let slope = if det > 1e-9 * sw * sw * half * half {
            (sw * swdh - swd * swh) / det
        } else {
            0.0
        };
        out[i] = (swh - slope * swd) / sw;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::geodesy::LocalProjection;

    const ORIGIN: [f64; 2] = [14.5, 35.9];

    /// Points every `spacing_m` metres eastward from ORIGIN.
    fn east_line(count: usize, spacing_m: f64) -> Vec<[f64; 2]> {
        let proj = LocalProjection::new(ORIGIN);
        (0..count)
            .map(|i| proj.to_lonlat([i as f64 * spacing_m, 0.0]))
            .collect()
    }

    /// Terrain rising `grade` eastward from 100 m at ORIGIN.
    fn incline(grade: f64) -> impl Fn(f64, f64) -> Option<f64> {
        let proj = LocalProjection::new(ORIGIN);
        move |lat, lon| Some(100.0 + grade * proj.to_local([lon, lat])[0])
    }

    #[test]
    fn a_uniform_incline_gives_its_grade_after_smoothing() {
        let points = east_line(30, 10.0);
        let h = way_heights(&points, &[], &incline(0.05), &ElevationParams::default())
            .unwrap_or_default();
        let h32: Vec<f32> = h.iter().map(|&v| v as f32).collect();
        for g in segment_grades(&points, &h32) {
            assert!((g - 0.05).abs() < 2e-3, "{g}");
        }
    }

    #[test]
    fn bridges_are_interpolated_over_a_valley() {
        // Flat at 50 m except a 20 m deep valley between 100 and 200 m east; the bridge
        // spans 80..220 m.
        let proj = LocalProjection::new(ORIGIN);
        let valley = move |lat: f64, lon: f64| {
            let x = proj.to_local([lon, lat])[0];
            Some(if (100.0..=200.0).contains(&x) {
                30.0
            } else {
                50.0
            })
        };
        let points = east_line(31, 10.0);
        let on_structure: Vec<bool> = (0..30).map(|i| (8..22).contains(&i)).collect();
        let params = ElevationParams {
            smoothing_window_m: 0.0,
        };
        let h = way_heights(&points, &on_structure, &valley, &params).unwrap_or_default();
        for (i, v) in h.iter().enumerate() {
            assert!((v - 50.0).abs() < 1e-6, "vertex {i}: {v}");
        }
        // Without the bridge the road dives into the valley.
        let h = way_heights(&points, &[], &valley, &params).unwrap_or_default();
        assert!((h[15] - 30.0).abs() < 1e-6);
        // A wrong-length structure list is refused, not guessed.
        assert!(way_heights(&points, &[true; 3], &valley, &params).is_none());
    }

    #[test]
    fn unknown_heights_are_interpolated_and_nothing_known_is_none() {
        let points = east_line(5, 10.0);
        let proj = LocalProjection::new(ORIGIN);
        // Known only at x = 0 (10 m) and x = 40 (30 m).
        let sparse = move |lat: f64, lon: f64| {
            let x = proj.to_local([lon, lat])[0];
            if x < 1.0 {
                Some(10.0)
            } else if x > 39.0 {
                Some(30.0)
            } else {
                None
            }
        };
        let params = ElevationParams {
            smoothing_window_m: 0.0,
        };
        let h = way_heights(&points, &[], &sparse, &params).unwrap_or_default();
        assert!((h[2] - 20.0).abs() < 1e-6, "{h:?}");
        assert!(way_heights(&points, &[], &|_: f64, _: f64| None, &params).is_none());
    }

    #[test]
    fn smoothing_removes_a_spike_and_keeps_fixed_ends() {
        let s: Vec<f64> = (0..11).map(|i| f64::from(i) * 10.0).collect();
        let mut h = vec![0.0; 11];
        h[5] = 10.0;
        let mut fixed = vec![false; 11];
        fixed[0] = true;
        fixed[10] = true;
        let out = smooth_along(&s, &h, &fixed, 40.0);
        assert!(out[5] < 6.0 && out[5] > 3.0, "{out:?}");
        assert!(out[4] > 0.0 && out[6] > 0.0);
        // Total "mass" is conserved away from the ends.
        let total: f64 = out.iter().sum();
        assert!((total - 10.0).abs() < 1e-9, "{total}");
    }

    /// A synthetic 3 arc-second tile N35E014 rising 3 m per column eastward and 2 m per
    /// row northward, written to a temporary folder and read back.
    fn synthetic_tiles() -> (tempfile::TempDir, super::super::SrtmTiles) {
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
        let tiles = super::super::SrtmTiles::open_dir(dir.path()).unwrap_or_else(|e| panic!("{e}"));
        (dir, tiles)
    }

    #[test]
    fn a_synthetic_tile_gives_the_expected_grades_on_a_graph() {
        use crate::geometry::snap::tests::graph_from;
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
        let nodes = [
            at(0.0, 0.0),
            at(600.0, 0.0),
            at(600.0, 200.0),
            at(600.0, 400.0),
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
            ],
        );
        for e in 0..g.num_edges() {
            let (t, h) = (g.edge_tail[e], g.edge_head[e]);
            if matches!((t, h), (1, 2) | (2, 1) | (2, 3) | (3, 2)) {
                g.edge_flags[e] |= edge_flags::BRIDGE;
            }
        }
        // A 30 m deep gorge under the bridge, which the bridge's heights must ignore.
        let gorge = |lat: f64, lon: f64| {
            let [x, y] = proj.to_local([lon, lat]);
            let deep = (x - 600.0).abs() < 30.0 && (100.0..300.0).contains(&y);
            tiles
                .height_m(lat, lon)
                .map(|h| if deep { h - 30.0 } else { h })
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
        use crate::geometry::snap::tests::graph_from;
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
