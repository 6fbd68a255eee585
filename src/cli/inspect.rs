//! `ecoroute inspect FILE.graph --curves|--stops [--bbox MINLON,MINLAT,MAXLON,MAXLAT] --geojson`
//! writes the curves (as the arc's line) or the stop controls (a point at the controlled
//! node, one per controlled direction) as a GeoJSON FeatureCollection on stdout.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args as ClapArgs;
use serde_json::{Value, json};

use crate::geometry::geodesy::{bearing_deg, haversine_m};
use crate::graph::{RoadGraph, Side, StopControl};

#[derive(Debug, ClapArgs)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["curves", "stops"])))]
pub struct Args {
    /// Graph file written by `ecoroute build`
    pub graph: PathBuf,
    /// Export the curves along edges
    #[arg(long)]
    pub curves: bool,
    /// Export the stop controls at edge ends
    #[arg(long)]
    pub stops: bool,
    /// Only features inside MINLON,MINLAT,MAXLON,MAXLAT
    #[arg(long, value_parser = parse_bbox)]
    pub bbox: Option<[f64; 4]>,
    /// Write GeoJSON (the only output format)
    #[arg(long)]
    pub geojson: bool,
    /// Write to this file instead of stdout
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
}

fn parse_bbox(s: &str) -> Result<[f64; 4], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 4 {
        return Err(format!(
            "expected MINLON,MINLAT,MAXLON,MAXLAT (four numbers), got `{s}`"
        ));
    }
    let mut v = [0.0; 4];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .trim()
            .parse()
            .map_err(|_| format!("`{p}` in --bbox is not a number"))?;
    }
    if v[0] > v[2] || v[1] > v[3] {
        return Err("--bbox minimum exceeds maximum".into());
    }
    Ok(v)
}

fn inside(bbox: Option<[f64; 4]>, p: [f64; 2]) -> bool {
    bbox.is_none_or(|b| p[0] >= b[0] && p[0] <= b[2] && p[1] >= b[1] && p[1] <= b[3])
}

/// The part of a polyline between two offsets from its start.
pub fn sub_polyline(shape: &[[f64; 2]], from_m: f64, to_m: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut walked = 0.0;
    for w in shape.windows(2) {
        let len = haversine_m(w[0], w[1]);
        let (s, e) = (walked, walked + len);
        let lerp = |t: f64| {
            [
                w[0][0] + (w[1][0] - w[0][0]) * t,
                w[0][1] + (w[1][1] - w[0][1]) * t,
            ]
        };
        if e >= from_m && s <= to_m && len > 0.0 {
            if out.is_empty() {
                out.push(lerp(((from_m - s) / len).clamp(0.0, 1.0)));
            }
            out.push(lerp(((to_m - s) / len).clamp(0.0, 1.0)));
        }
        walked = e;
    }
    out.dedup();
    if out.len() == 1 {
        out.push(out[0]);
    }
    out
}

pub fn curves_geojson(g: &RoadGraph, bbox: Option<[f64; 4]>) -> Value {
    let mut features = Vec::new();
    for e in 0..g.num_edges() as u32 {
        let shape = g.edge_shape(e);
        for c in g.edge_curves(e) {
            let half = f64::from(c.arc_length_m) / 2.0;
            let offset = f64::from(c.offset_m);
            let line = sub_polyline(shape, offset - half, offset + half);
            let Some(&mid) = line.get(line.len() / 2) else {
                continue;
            };
            if !inside(bbox, mid) {
                continue;
            }
            features.push(json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": line},
                "properties": {
                    "edge": e,
                    "way_id": g.edge_way_id[e as usize],
                    "offset_m": c.offset_m,
                    "arc_length_m": c.arc_length_m,
                    "radius_m": c.radius_m,
                    "angle_deg": c.angle_deg,
                    "side": match c.side { Side::Left => "left", Side::Right => "right" },
                }
            }));
        }
    }
    json!({"type": "FeatureCollection", "features": features})
}

pub fn stops_geojson(g: &RoadGraph, bbox: Option<[f64; 4]>) -> Value {
    let mut features = Vec::new();
    for e in 0..g.num_edges() {
        let kind = g.edge_end_control[e];
        if kind == StopControl::None {
            continue;
        }
        let head = g.edge_head[e] as usize;
        let p = g.node_lonlat[head];
        if !inside(bbox, p) {
            continue;
        }
        let shape = g.edge_shape(e as u32);
        let n = shape.len();
        let approach = bearing_deg(shape[n - 2], shape[n - 1]);
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": p},
            "properties": {
                "kind": kind.name(),
                "edge": e,
                "way_id": g.edge_way_id[e],
                "node": head,
                "node_osm_id": g.node_osm_id[head],
                "approach_bearing_deg": (approach * 10.0).round() / 10.0,
            }
        }));
    }
    json!({"type": "FeatureCollection", "features": features})
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.geojson {
        bail!("inspect writes GeoJSON only: add --geojson");
    }
    let g = RoadGraph::load(&args.graph)?;
    let value = if args.curves {
        curves_geojson(&g, args.bbox)
    } else {
        stops_geojson(&g, args.bbox)
    };
    let text = serde_json::to_string(&value)?;
    match &args.output {
        Some(path) => std::fs::write(path, text + "\n")
            .with_context(|| format!("writing {}", path.display()))?,
        None => println!("{text}"),
    }
    Ok(())
}
