//! Phase "curves": bends found along whole roads and cut into a piece per edge.

use rayon::prelude::*;

use super::BuildSummary;
use crate::geometry::curves::{
    CurveParams, detect_curves, driven_radius_m, fit_loop, reverse_curves,
};
use crate::geometry::geodesy::LocalProjection;
use crate::graph::{EdgeCurve, NO_EDGE, RoadGraph, Side, chains};

/// Fills `edge_curve_start`/`curves`. Curves are found along whole roads (chains of edges
/// through the nodes where other roads meet, `chains`), so a bend cut by a node is measured
/// as one, and split back into a piece per edge; each piece keeps the whole bend's radius.
/// A two-way road's twin edges get their pieces mirrored. The chains are independent, so
/// in parallel.
pub(super) fn add_curves(g: &mut RoadGraph, summary: &mut BuildSummary) {
    let n_edges = g.num_edges();
    let params = CurveParams::default();
    let next = chains::continuations(g);
    let road_chains = chains::chains(&*g, &next);
    let pieces: Vec<Vec<(u32, EdgeCurve)>> = road_chains
        .par_iter()
        .map(|chain| chain_curves(&*g, chain, &params))
        .collect();
    let mut per_edge: Vec<Vec<EdgeCurve>> = vec![Vec::new(); n_edges];
    let mut primary = vec![false; n_edges];
    for chain in &road_chains {
        for &e in &chain.edges {
            primary[e as usize] = true;
        }
    }
    for (e, c) in pieces.into_iter().flatten() {
        per_edge[e as usize].push(c);
    }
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
}

/// Drawn radii below this are taken as this (a centre line drawn with vertices centimetres
/// apart); the car's turning radius applies to the driven path after.
const DRAWN_MIN_RADIUS_M: f64 = 0.5;

/// A piece shorter than this share of its bend goes to the bend's longest piece: a bend
/// that just reaches over a node is not cut into a sliver.
const MIN_PIECE_SHARE: f64 = 0.05;

/// The curves of one chain, as (edge, piece) pairs. A closed chain that is a circle (a
/// roundabout drawn as a ring) gives every edge a piece of the circle's radius turning the
/// angle its ends subtend at the centre; any other chain is one polyline for
/// `detect_curves`, and each curve is cut at the nodes it spans.
fn chain_curves(
    g: &RoadGraph,
    chain: &chains::Chain,
    params: &CurveParams,
) -> Vec<(u32, EdgeCurve)> {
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
        && let Some(fit) = fit_loop(&shape)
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
    // The drawn radius, unfloored: the car's turning radius bounds the path it drives,
    // which the lane lets it take wider than the centre line (`driven_radius_m`).
    let drawn = CurveParams {
        min_radius_m: DRAWN_MIN_RADIUS_M,
        ..*params
    };
    for mut c in detect_curves(&shape, &drawn) {
        c.radius_m = driven_radius_m(f64::from(c.radius_m), f64::from(c.angle_deg))
            .max(params.min_radius_m) as f32;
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
