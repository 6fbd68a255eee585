//! Scoring one candidate: the events along its path become a synthesis road, the road is
//! driven (`synth`) and the drive scored (`powertrain`).
//!
//! A route is cut into *drives*, each from rest to rest: the origin, every via waypoint
//! and both ends of a ferry start or end one. Along a drive:
//! - each edge gives a segment with its speed limit (one per shape segment, with its
//!   grade, when the graph has elevation);
//! - each curve of an edge (`RoadGraph::edge_curves`) and each turn at an intersection
//!   sharper than [`MIN_CORNER_ANGLE_DEG`] (`geometry::turns::turn_between`) is a corner,
//!   its speed from the driver's lateral envelope;
//! - the stop control at the end of each edge, facing the direction of travel: stop signs
//!   stop the car; give-way signs, mini-roundabouts and level crossings slow it to
//!   [`YIELD_SPEED_MPS`] over [`YIELD_ZONE_M`]; traffic signals follow the policy.
//!
//! Signals under `expected` (0 < p < 1): the drive is synthesized twice, once stopping at
//! every signal and once at none, and every figure (time, energy, breakdown) is
//! `p·stopped + (1 − p)·passed`. That is the exact expectation when the signals' effects
//! add up (signals far enough apart that one stop does not change the next), and it is
//! deterministic. The corner figures compare against the same drives without corners.
//!
//! On a ferry the car is parked: the crossing takes the ferry's time and, for a battery
//! car, the accessories' energy; a combustion car's engine is off (no fuel).

use std::collections::BTreeMap;

use crate::elevation::profile::MAX_GRADE;
use crate::geometry::geodesy::{Plane, haversine_m, point_along};
use crate::geometry::turns::turn_between;
use crate::graph::chains::continuation;
use crate::graph::{RoadGraph, StopControl, edge_flags};
use crate::powertrain::{Breakdown, EnergyAccumulator, Powertrain, SimResult, Vehicle};
use crate::synth::{self, Corner, Driver, Road, RoadSegment, SpeedPlan, StepOptions, StepSink};

use super::battery::SocTrack;
use super::error::RoutingError;
use super::search::EdgePath;
use super::types::PowertrainLimits;
use super::types::{
    CornerSource, EdgeMark, FuelUse, Include, Leg, ProfileSample, ProfileSignals, RouteCorner,
    RouteStop, Savings, ScoredRoute, SegmentAnnotation, SignalPolicy, SnappedWaypoint, StopKind,
};
use super::weights::{
    MIN_CORNER_ANGLE_DEG, OverLimit, STOP_DWELL_S, YIELD_SPEED_MPS, YIELD_ZONE_M,
    drive_plan_marked, edge_speed_mps, is_signal, is_yield, source_energy_wh, stop_probability,
};

/// Drives shorter than this are not synthesized (two waypoints on one spot).
const MIN_DRIVE_M: f64 = 0.5;

/// What scoring needs besides the path.
pub struct ScoreContext<'a> {
    pub graph: &'a RoadGraph,
    pub vehicle: &'a Vehicle,
    pub driver: &'a Driver,
    /// A validated accumulator nothing has stepped yet.
    pub fresh: &'a EnergyAccumulator,
    pub departure_soc: f64,
    pub policy: SignalPolicy,
    pub include: Include,
    /// Sample interval of the speed profile.
    pub profile_interval_s: f64,
    /// Per waypoint: the state of charge a charging stop there charges to (`None`, or a
    /// slice shorter than the waypoints: no charging).
    pub charge_at: &'a [Option<f64>],
}

/// A corner before synthesis, with what the response needs.
#[derive(Debug, Clone, Copy)]
struct CornerEvent {
    corner: Corner,
    lonlat: [f64; 2],
    signed_angle_deg: f64,
    source: CornerSource,
    /// Length of road the curve's arc covers (0 for an intersection turn).
    arc_m: f64,
}

/// Pieces of one bend on consecutive edges meet at the node within this.
const PIECE_JOIN_M: f64 = 1.0;

#[derive(Debug, Clone, Copy)]
struct StopEvent {
    at_m: f64,
    lonlat: [f64; 2],
    kind: StopControl,
}

/// One rest-to-rest drive.
#[derive(Debug, Clone, Default)]
struct Drive {
    /// Route distance at the drive's start.
    start_m: f64,
    segments: Vec<RoadSegment>,
    corners: Vec<CornerEvent>,
    /// Stop signs, signals and yields, in order.
    controls: Vec<StopEvent>,
    /// Geometry points with their distance from the drive's start.
    points: Vec<([f64; 2], f64)>,
    /// The OSM node id each of `points` stands for (empty when the graph has none).
    point_osm_ids: Vec<i64>,
    /// `(index of the edge among the route's edges, distance from the drive's start at
    /// the end of its driven part)`, for the per-step figures of [`EdgeMark`].
    edge_ends: Vec<(usize, f64)>,
}

impl Drive {
    fn length_m(&self) -> f64 {
        self.segments.iter().map(|s| s.length_m).sum()
    }

    fn push_segment(&mut self, length_m: f64, speed_limit_mps: f64, grade: f64) {
        if length_m <= 0.0 {
            return;
        }
        if let Some(last) = self.segments.last_mut()
            && last.speed_limit_mps == speed_limit_mps
            && last.grade == grade
        {
            last.length_m += length_m;
            return;
        }
        self.segments.push(RoadSegment {
            length_m,
            speed_limit_mps,
            grade,
        });
    }

    fn push_point(&mut self, p: [f64; 2], s_m: f64, osm_id: Option<i64>) {
        if self.points.last().is_some_and(|&(q, _)| q == p) {
            return;
        }
        self.points.push((p, s_m));
        if let Some(id) = osm_id {
            self.point_osm_ids.push(id);
        }
    }

    /// The OSM node id of point `i`, when the graph has them.
    fn point_osm_id(&self, i: usize) -> Option<i64> {
        self.point_osm_ids.get(i).copied()
    }

    /// The synthesis road: `stop_signals` chooses the signals' outcome, `corners` whether
    /// the corners are kept.
    fn road(&self, stop_signals: bool, corners: bool) -> Road {
        let mut segments = self.segments.clone();
        for c in self.controls.iter().filter(|c| is_yield(c.kind)) {
            let from = (c.at_m - YIELD_ZONE_M / 2.0).max(0.0);
            let to = (c.at_m + YIELD_ZONE_M / 2.0).min(self.length_m());
            cap_speed(&mut segments, from, to, YIELD_SPEED_MPS);
        }
        // Splitting segments for the slow zones changes their sum in the last bits: the
        // positions below are clamped to the road as synthesis will measure it.
        let length_m: f64 = segments.iter().map(|s| s.length_m).sum();
        let stops_at_m = self
            .controls
            .iter()
            .filter(|c| c.kind == StopControl::Stop || (stop_signals && is_signal(c.kind)))
            .map(|c| c.at_m.clamp(0.0, length_m))
            .collect();
        Road {
            segments,
            // Positions are sums of f64 pieces measured edge by edge, so a corner at an
            // edge's very end can land a rounding error past the drive's end: clamp.
            corners: if corners {
                self.corners
                    .iter()
                    .map(|c| Corner {
                        at_m: c.corner.at_m.clamp(0.0, length_m),
                        ..c.corner
                    })
                    .collect()
            } else {
                Vec::new()
            },
            stops_at_m,
            stop_dwell_s: STOP_DWELL_S,
            start_speed_mps: 0.0,
            end_speed_mps: 0.0,
        }
    }

    fn has_signals(&self) -> bool {
        self.controls.iter().any(|c| is_signal(c.kind))
    }
}

/// Lowers the limit to `cap` over `[from, to]` (metres from the road's start), splitting
/// segments at the ends.
fn cap_speed(segments: &mut Vec<RoadSegment>, from: f64, to: f64, cap: f64) {
    if to <= from {
        return;
    }
    let mut out = Vec::with_capacity(segments.len() + 2);
    let mut start = 0.0;
    for s in segments.iter() {
        let end = start + s.length_m;
        let cuts = [start, from.clamp(start, end), to.clamp(start, end), end];
        for w in cuts.windows(2) {
            let len = w[1] - w[0];
            if len <= 1e-9 {
                continue;
            }
            let inside = w[0] >= from && w[1] <= to;
            out.push(RoadSegment {
                length_m: len,
                speed_limit_mps: if inside {
                    s.speed_limit_mps.min(cap)
                } else {
                    s.speed_limit_mps
                },
                grade: s.grade,
            });
        }
        start = end;
    }
    *segments = out;
}

/// A ferry crossing.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// Index of the ferry edge among the route's edges.
    edge_index: usize,
    start_m: f64,
    length_m: f64,
    duration_s: f64,
    from: [f64; 2],
    to: [f64; 2],
    from_osm_id: Option<i64>,
    to_osm_id: Option<i64>,
}

/// The route's geometry and each leg's per-segment annotations, built together so that a
/// route always has one annotation per geometry segment (OSRM's contract: a leg's
/// annotations number its geometry points less one, and legs share their joining point).
#[derive(Debug, Default)]
struct Trace {
    points: Vec<[f64; 2]>,
    /// The OSM node id each point stands for, where known.
    osm_ids: Vec<Option<i64>>,
    /// Per leg, the id its first point stands for when it differs from the previous
    /// leg's last: a via between nodes is the node after it for the leg arriving and the
    /// node before it for the leg leaving.
    leg_start_ids: Vec<Option<i64>>,
    legs: Vec<Vec<SegmentAnnotation>>,
}

impl Trace {
    fn start_leg(&mut self) {
        self.legs.push(Vec::new());
        self.leg_start_ids.push(None);
    }

    /// Extends the line to `p`, the segment taking `duration_s` (and `distance_m`, or the
    /// straight distance). A repeated point adds its time to the previous segment, so no
    /// time is lost and no zero-length segment is made.
    fn push(&mut self, p: [f64; 2], duration_s: f64, distance_m: Option<f64>, osm_id: Option<i64>) {
        let Some(&last) = self.points.last() else {
            self.points.push(p);
            self.osm_ids.push(osm_id);
            return;
        };
        let Some(leg) = self.legs.last_mut() else {
            return;
        };
        if same_point(last, p) {
            if let Some(a) = leg.last_mut() {
                a.duration_s += duration_s;
                a.speed_mps = speed_of(a.distance_m, a.duration_s);
            }
            // The snapped origin is pushed before the cut edge names its node.
            if let Some(known @ None) = self.osm_ids.last_mut() {
                *known = osm_id;
            }
            if leg.is_empty()
                && let Some(start @ None) = self.leg_start_ids.last_mut()
            {
                *start = osm_id;
            }
            return;
        }
        let distance_m = distance_m.unwrap_or_else(|| haversine_m(last, p));
        leg.push(SegmentAnnotation {
            distance_m,
            duration_s,
            speed_mps: speed_of(distance_m, duration_s),
        });
        self.points.push(p);
        self.osm_ids.push(osm_id);
    }

    /// Ends the line exactly at `p` (the snapped destination), which the last cut edge
    /// may have reached up to rounding.
    fn end_at(&mut self, p: [f64; 2]) {
        match self.points.last_mut() {
            Some(last) if same_point(*last, p) => *last = p,
            _ => self.push(p, 0.0, None, None),
        }
    }

    /// Each leg's OSM node ids, one per point of the leg (its segments plus one; legs
    /// share their joining point), or empty legs when some point has none (a graph
    /// without shape ids). A waypoint off the road's vertices takes its neighbour's id.
    fn leg_osm_ids(&self) -> Vec<Vec<i64>> {
        let mut ids = self.osm_ids.clone();
        for i in 1..ids.len() {
            if ids[i].is_none() {
                ids[i] = ids[i - 1];
            }
        }
        for i in (0..ids.len().saturating_sub(1)).rev() {
            if ids[i].is_none() {
                ids[i] = ids[i + 1];
            }
        }
        let Some(ids) = ids.into_iter().collect::<Option<Vec<i64>>>() else {
            return vec![Vec::new(); self.legs.len()];
        };
        let mut start = 0usize;
        self.legs
            .iter()
            .zip(&self.leg_start_ids)
            .map(|(leg, own_start)| {
                let end = (start + leg.len()).min(ids.len().saturating_sub(1));
                let mut out = ids
                    .get(start..=end)
                    .map(<[i64]>::to_vec)
                    .unwrap_or_default();
                if let (Some(first), Some(id)) = (out.first_mut(), own_start) {
                    *first = *id;
                }
                start = end;
                out
            })
            .collect()
    }
}

/// Points closer than about a millimetre are one: a waypoint snapped onto a node and
/// the cut ends next to it differ only by rounding, and a segment between them would be
/// noise in the line and its annotations.
fn same_point(a: [f64; 2], b: [f64; 2]) -> bool {
    const SAME_DEG: f64 = 1e-8;
    (a[0] - b[0]).abs() < SAME_DEG && (a[1] - b[1]).abs() < SAME_DEG
}

fn speed_of(distance_m: f64, duration_s: f64) -> f64 {
    if duration_s > 0.0 {
        distance_m / duration_s
    } else {
        0.0
    }
}

#[derive(Debug, Clone)]
enum Section {
    Drive(Drive),
    Ferry(Crossing),
}

/// The part of `shape` between `from_m` and `to_m` along it.
pub fn cut_shape(shape: &[[f64; 2]], from_m: f64, to_m: f64) -> Vec<[f64; 2]> {
    cut_shape_at_vertices(shape, from_m, to_m)
        .into_iter()
        .map(|(p, _)| p)
        .collect()
}

/// [`cut_shape`] with, for each point, the index of the shape vertex it stands for: its
/// own, or for a cut end between vertices the vertex before the start and the vertex after
/// the end (OSRM's rule for `annotations=nodes` at a snapped waypoint).
fn cut_shape_at_vertices(shape: &[[f64; 2]], from_m: f64, to_m: f64) -> Vec<([f64; 2], usize)> {
    const AT_VERTEX_M: f64 = 0.01;
    let mut out = Vec::new();
    if shape.is_empty() {
        return out;
    }
    // Within a centimetre of an end is the end: the stored edge length (f32) and this
    // sum of segments differ by rounding.
    let total: f64 = shape.windows(2).map(|w| haversine_m(w[0], w[1])).sum();
    let from_m = if from_m <= 0.01 { 0.0 } else { from_m };
    let to_m = if to_m >= total - 0.01 {
        f64::INFINITY
    } else {
        to_m
    };
    let mut walked = 0.0;
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
    if from_m <= 0.0 {
        out.push((shape[0], 0));
    }
    for (i, w) in shape.windows(2).enumerate() {
        let seg = haversine_m(w[0], w[1]);
        let (a, b) = (walked, walked + seg);
        if seg > 0.0 {
            // A cut end within a centimetre of a vertex stands for that vertex.
            if from_m > a && from_m < b {
                let vertex = if b - from_m < AT_VERTEX_M { i + 1 } else { i };
                out.push((lerp(w[0], w[1], (from_m - a) / seg), vertex));
            }
            if to_m > a && to_m < b {
                let vertex = if to_m - a < AT_VERTEX_M { i } else { i + 1 };
                out.push((lerp(w[0], w[1], (to_m - a) / seg), vertex));
                return out;
            }
        }
        if b >= from_m && b <= to_m {
            out.push((w[1], i + 1));
        }
        walked = b;
    }
    out
}

/// Lays the legs out as drives and crossings.
fn lay_out(graph: &RoadGraph, legs: &[EdgePath]) -> (Vec<Vec<Section>>, Vec<f64>) {
    let mut all = Vec::with_capacity(legs.len());
    let mut leg_lengths = Vec::with_capacity(legs.len());
    let mut route_m = 0.0;
    let mut edge_index = 0usize;
    for path in legs {
        let mut sections = Vec::new();
        let mut drive = Drive {
            start_m: route_m,
            ..Drive::default()
        };
        let leg_start = route_m;
        let last = path.edges.len().saturating_sub(1);
        let mut prev: Option<u32> = None;
        for (i, (e, from, to)) in path.driven_fractions().enumerate() {
            let this_index = edge_index;
            edge_index += 1;
            let edge_len = f64::from(graph.edge_length_m[e as usize]);
            let (from_m, to_m) = (from * edge_len, to * edge_len);
            let len = (to_m - from_m).max(0.0);
            let shape = graph.edge_shape(e);
            if graph.has_flag(e, edge_flags::FERRY) {
                let cut = cut_shape_at_vertices(shape, from_m, to_m);
                let ids = graph.edge_shape_osm_ids(e);
                let id_of = |vertex: usize| ids.and_then(|ids| ids.get(vertex).copied());
                let (first, last) = (cut.first().copied(), cut.last().copied());
                if drive.length_m() > 0.0 {
                    sections.push(Section::Drive(std::mem::take(&mut drive)));
                }
                let frac = if edge_len > 0.0 { len / edge_len } else { 0.0 };
                sections.push(Section::Ferry(Crossing {
                    edge_index: this_index,
                    start_m: route_m,
                    length_m: len,
                    duration_s: f64::from(graph.edge_duration_s[e as usize]) * frac,
                    from: first.map_or(shape[0], |(p, _)| p),
                    to: last.map_or(shape[shape.len() - 1], |(p, _)| p),
                    from_osm_id: id_of(first.map_or(0, |(_, v)| v)),
                    to_osm_id: id_of(last.map_or(shape.len() - 1, |(_, v)| v)),
                }));
                route_m += len;
                drive = Drive {
                    start_m: route_m,
                    ..Drive::default()
                };
                prev = None;
                continue;
            }
            let s0 = drive.length_m();
            // Onto the road's own continuation the bend is the chain's curves (a piece on
            // each edge, merged below); elsewhere the turn is an intersection corner.
            if let Some(p) = prev
                && continuation(graph, p) != e
            {
                let turn = turn_between(graph.edge_shape(p), shape);
                let angle = turn.angle_deg.abs().min(180.0);
                if angle >= MIN_CORNER_ANGLE_DEG {
                    drive.corners.push(CornerEvent {
                        corner: Corner {
                            at_m: s0,
                            radius_m: turn.radius_m,
                            angle_deg: angle,
                            speed_mps: None,
                        },
                        lonlat: shape[0],
                        signed_angle_deg: turn.angle_deg,
                        source: CornerSource::Intersection,
                        arc_m: 0.0,
                    });
                }
            }
            let v = edge_speed_mps(graph, e);
            match graph.edge_elevation_m(e) {
                Some(h) if h.len() == shape.len() && shape.len() >= 2 => {
                    let mut walked = 0.0f64;
                    for (w, hh) in shape.windows(2).zip(h.windows(2)) {
                        let run = haversine_m(w[0], w[1]);
                        let (a, b) = (walked.max(from_m), (walked + run).min(to_m));
                        if b > a && run > 0.0 {
                            let grade =
                                (f64::from(hh[1] - hh[0]) / run).clamp(-MAX_GRADE, MAX_GRADE);
                            drive.push_segment(b - a, v, grade);
                        }
                        walked += run;
                    }
                    // Rounding can leave the sum a hair off the edge's stored length.
                    let got = drive.length_m() - s0;
                    if got < len {
                        drive.push_segment(len - got, v, 0.0);
                    }
                }
                _ => drive.push_segment(len, v, 0.0),
            }
            for c in graph.edge_curves(e) {
                let off = f64::from(c.offset_m);
                if off < from_m || off > to_m {
                    continue;
                }
                let angle = f64::from(c.angle_deg).clamp(1e-3, 180.0);
                let signed = match c.side {
                    crate::graph::Side::Left => angle,
                    crate::graph::Side::Right => -angle,
                };
                let at = s0 + off - from_m;
                // The next piece of a bend cut by the node: one corner again.
                let half = f64::from(c.arc_length_m) / 2.0;
                if let Some(last) = drive.corners.last_mut()
                    && last.source == CornerSource::Curve
                    && last.corner.radius_m == f64::from(c.radius_m).max(1.0)
                    && (last.signed_angle_deg > 0.0) == (signed > 0.0)
                    && off - half <= PIECE_JOIN_M
                    && last.corner.at_m + last.arc_m / 2.0 >= s0 - PIECE_JOIN_M
                    && last.corner.angle_deg + angle <= 180.0
                {
                    let start = last.corner.at_m - last.arc_m / 2.0;
                    let end = at + half;
                    last.corner.angle_deg += angle;
                    last.signed_angle_deg += signed;
                    last.arc_m = end - start;
                    last.corner.at_m = (start + end) / 2.0;
                    continue;
                }
                drive.corners.push(CornerEvent {
                    corner: Corner {
                        at_m: at,
                        radius_m: f64::from(c.radius_m).max(1.0),
                        angle_deg: angle,
                        speed_mps: None,
                    },
                    lonlat: point_along(shape, off, Plane::LonLat).map_or(shape[0], |(p, _)| p),
                    signed_angle_deg: signed,
                    source: CornerSource::Curve,
                    arc_m: f64::from(c.arc_length_m),
                });
            }
            let ids = graph.edge_shape_osm_ids(e);
            for (p, vertex) in cut_shape_at_vertices(shape, from_m, to_m) {
                // Distance of the point along the drive: measured as we go.
                let s = match drive.points.last() {
                    Some(&(q, sq)) => sq + haversine_m(q, p),
                    None => 0.0,
                };
                let id = ids.and_then(|ids| ids.get(vertex).copied());
                drive.push_point(p, s.min(drive.length_m()), id);
            }
            let control = graph.edge_end_control[e as usize];
            if i < last && to >= 1.0 && control != StopControl::None {
                drive.controls.push(StopEvent {
                    at_m: drive.length_m(),
                    lonlat: shape[shape.len() - 1],
                    kind: control,
                });
            }
            drive.edge_ends.push((this_index, drive.length_m()));
            route_m += len;
            prev = Some(e);
        }
        if drive.length_m() > 0.0 || sections.is_empty() {
            sections.push(Section::Drive(drive));
        }
        leg_lengths.push(route_m - leg_start);
        all.push(sections);
    }
    (all, leg_lengths)
}

/// Additive figures of a drive (or a mix of drives).
#[derive(Debug, Clone, Copy, Default)]
struct Totals {
    duration_s: f64,
    /// DC, or the fuel's energy.
    energy_wh: f64,
    ac_wh: f64,
    litres: f64,
    co2_g: f64,
    /// Electrical energy regenerative braking put back into the battery.
    regen_to_battery_wh: f64,
    breakdown: Breakdown,
}

impl Totals {
    fn of(result: &SimResult, plan: &SpeedPlan) -> Self {
        Self {
            duration_s: plan.duration_s,
            energy_wh: source_energy_wh(result),
            ac_wh: result.ac_wh,
            litres: result.fuel.map_or(0.0, |f| f.litres),
            co2_g: result.fuel.map_or(0.0, |f| f.co2_g),
            regen_to_battery_wh: result.regen_to_battery_wh,
            breakdown: result.breakdown,
        }
    }

    /// `wa·a + wb·b`, field by field.
    fn combine(a: &Self, b: &Self, wa: f64, wb: f64) -> Self {
        let m = |x: f64, y: f64| wa * x + wb * y;
        let (ba, bb) = (&a.breakdown, &b.breakdown);
        Self {
            duration_s: m(a.duration_s, b.duration_s),
            energy_wh: m(a.energy_wh, b.energy_wh),
            ac_wh: m(a.ac_wh, b.ac_wh),
            litres: m(a.litres, b.litres),
            co2_g: m(a.co2_g, b.co2_g),
            regen_to_battery_wh: m(a.regen_to_battery_wh, b.regen_to_battery_wh),
            breakdown: Breakdown {
                aerodynamic_wh: m(ba.aerodynamic_wh, bb.aerodynamic_wh),
                rolling_wh: m(ba.rolling_wh, bb.rolling_wh),
                grade_up_wh: m(ba.grade_up_wh, bb.grade_up_wh),
                grade_down_wh: m(ba.grade_down_wh, bb.grade_down_wh),
                cornering_wh: m(ba.cornering_wh, bb.cornering_wh),
                inertia_wh: m(ba.inertia_wh, bb.inertia_wh),
                motor_loss_wh: m(ba.motor_loss_wh, bb.motor_loss_wh),
                battery_loss_wh: m(ba.battery_loss_wh, bb.battery_loss_wh),
                accessories_wh: m(ba.accessories_wh, bb.accessories_wh),
                regen_recovered_wh: m(ba.regen_recovered_wh, bb.regen_recovered_wh),
                friction_braking_wh: m(ba.friction_braking_wh, bb.friction_braking_wh),
            },
        }
    }

    /// `(1 − p)·a + p·b`: the expectation over a stop with probability `p`.
    fn mix(a: &Self, b: &Self, p: f64) -> Self {
        Self::combine(a, b, 1.0 - p, p)
    }

    fn add(&mut self, o: &Self) {
        *self = Self::combine(self, o, 1.0, 1.0);
    }
}

fn scoring_error(e: synth::SynthError) -> RoutingError {
    RoutingError::Scoring {
        reason: e.to_string(),
    }
}

/// A drive synthesized: the plan used for the profile and events, and the mixed figures
/// with and without corners.
pub struct DriveScore {
    plan: SpeedPlan,
    /// The energy of `plan` itself (with corners).
    plan_energy_wh: f64,
    with: Totals,
    without_corners: Totals,
    /// `(time s, energy Wh)` from the drive's start at each of `Drive::edge_ends` (mixed as
    /// `with` is), when steps are asked for; otherwise empty.
    marks: Vec<(f64, f64)>,
    /// Where `plan` asks more than the powertrain has (from the drive's start).
    over_limit: Vec<OverLimit>,
}

/// Time and source energy at each of `marks_m` along one synthesized plan.
fn marks_of(plan: &SpeedPlan, energy_wh: &[f64], marks_m: &[f64]) -> Vec<(f64, f64)> {
    marks_m
        .iter()
        .zip(energy_wh)
        .map(|(&s, &e)| (plan.time_at_distance(s), e))
        .collect()
}

fn mix_marks(a: &[(f64, f64)], b: &[(f64, f64)], p: f64) -> Vec<(f64, f64)> {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((1.0 - p) * x.0 + p * y.0, (1.0 - p) * x.1 + p * y.1))
        .collect()
}

/// Drives already synthesized for one request, shared by its candidates: alternatives
/// and the fastest, shortest and energy paths share most of their stop-to-stop drives,
/// and a drive's score depends only on its own road (positions are relative to its start).
#[derive(Default)]
pub struct DriveMemo {
    scores: std::sync::Mutex<std::collections::HashMap<Vec<u64>, std::sync::Arc<DriveScore>>>,
}

impl Drive {
    /// Everything the synthesis reads, bit for bit: the memo's key.
    fn key(&self) -> Vec<u64> {
        let mut k = Vec::with_capacity(
            3 * self.segments.len() + 5 * self.corners.len() + 2 * self.controls.len() + 3,
        );
        k.push(self.segments.len() as u64);
        for s in &self.segments {
            k.extend([
                s.length_m.to_bits(),
                s.speed_limit_mps.to_bits(),
                s.grade.to_bits(),
            ]);
        }
        k.push(self.corners.len() as u64);
        for c in &self.corners {
            let c = &c.corner;
            let speed = c.speed_mps.map_or(u64::MAX, f64::to_bits);
            k.extend([
                c.at_m.to_bits(),
                c.radius_m.to_bits(),
                c.angle_deg.to_bits(),
                speed,
            ]);
        }
        k.push(self.controls.len() as u64);
        for c in &self.controls {
            k.extend([c.kind as u64, c.at_m.to_bits()]);
        }
        // Steps read time and energy at the edges' ends.
        k.push(self.edge_ends.len() as u64);
        k.extend(self.edge_ends.iter().map(|&(_, at_m)| at_m.to_bits()));
        k
    }
}

fn memo_drive(
    ctx: &ScoreContext<'_>,
    memo: &DriveMemo,
    drive: &Drive,
) -> Result<std::sync::Arc<DriveScore>, RoutingError> {
    let key = drive.key();
    let lock = || {
        memo.scores
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    };
    if let Some(score) = lock().get(&key) {
        return Ok(std::sync::Arc::clone(score));
    }
    let score = std::sync::Arc::new(synthesize_and_score(ctx, drive)?);
    lock().insert(key, std::sync::Arc::clone(&score));
    Ok(score)
}

/// Which drive of a stretch with signals the profile shows under `policy` (the
/// representative plan of [`synthesize_and_score`]).
fn shown_signals(policy: SignalPolicy) -> ProfileSignals {
    let p = stop_probability(StopControl::TrafficSignals, policy);
    if p <= 0.0 || p >= 1.0 {
        ProfileSignals::AsScored
    } else if p >= 0.5 {
        ProfileSignals::StopAtSignals
    } else {
        ProfileSignals::PassSignals
    }
}

/// Samples `plan` every `ctx.profile_interval_s` into `out`, at route time `clock_s` and
/// distance `start_m`, with the grade and lateral acceleration the powertrain sees and the
/// store's power over each step (an accumulator stepped over the samples as
/// `powertrain::simulate` steps a trace).
fn profile_samples(
    ctx: &ScoreContext<'_>,
    plan: &SpeedPlan,
    clock_s: f64,
    start_m: f64,
    out: &mut Vec<ProfileSample>,
) {
    let sampled = plan.sample(ctx.profile_interval_s);
    let tr = &sampled.trace;
    let mut acc = ctx.fresh.clone();
    let mut last_wh = 0.0;
    for i in 0..tr.time_s.len() {
        let power_w = if i == 0 {
            0.0
        } else {
            let dt_s = tr.time_s[i] - tr.time_s[i - 1];
            if dt_s > 0.0 {
                acc.step(
                    dt_s,
                    tr.speed_mps[i - 1],
                    tr.speed_mps[i],
                    0.5 * (tr.grade[i] + tr.grade[i - 1]),
                    0.5 * (tr.lat_accel_mps2[i] + tr.lat_accel_mps2[i - 1]),
                );
            }
            let wh = acc.store_wh();
            let w = if dt_s > 0.0 {
                (wh - last_wh) * 3600.0 / dt_s
            } else {
                0.0
            };
            last_wh = wh;
            w
        };
        out.push(ProfileSample {
            t_s: clock_s + tr.time_s[i],
            s_m: start_m + sampled.distance_m[i],
            v_mps: tr.speed_mps[i],
            grade: tr.grade[i],
            lat_accel_mps2: tr.lat_accel_mps2[i],
            curvature_per_m: sampled.curvature_per_m[i],
            power_w,
        });
    }
}

/// Synthesizes the drive (stopping and, under `signals: expected`, passing) and steps each
/// plan through the powertrain.
fn synthesize_and_score(ctx: &ScoreContext<'_>, drive: &Drive) -> Result<DriveScore, RoutingError> {
    let options = StepOptions::default();
    let marks_m: Vec<f64> = if ctx.include.steps {
        drive.edge_ends.iter().map(|&(_, s)| s).collect()
    } else {
        Vec::new()
    };
    type Run = (SpeedPlan, Totals, Vec<(f64, f64)>, Vec<OverLimit>);
    let run = |stop: bool, corners: bool, marked: bool| -> Result<Run, RoutingError> {
        // Within the vehicle: climbs and bends no faster than it holds them, ramps within
        // its reserve. What the drive still asks beyond it (a climb too steep even at a
        // walking pace, the battery's power) is reported in `powertrain_limits`.
        let road = drive.road(stop, corners);
        let plan = synth::plan_within(&road, ctx.driver, ctx.fresh).map_err(scoring_error)?;
        let wanted: &[f64] = if marked { &marks_m } else { &[] };
        let (result, drove) = drive_plan_marked(&plan, ctx.fresh, options, wanted);
        let totals = Totals::of(&result, &plan);
        let marks = marks_of(&plan, &drove.energy_wh, wanted);
        Ok((plan, totals, marks, drove.over_limit))
    };
    let p = if drive.has_signals() {
        stop_probability(StopControl::TrafficSignals, ctx.policy)
    } else {
        0.0
    };
    // The drive without its corners only serves the corners' share in the breakdown.
    let has_corners = !drive.corners.is_empty() && ctx.include.breakdown;
    let mut score = if p <= 0.0 || p >= 1.0 {
        let stop = p >= 1.0;
        let (plan, with, marks, over_limit) = run(stop, true, true)?;
        let without_corners = if has_corners {
            run(stop, false, false)?.1
        } else {
            with
        };
        DriveScore {
            plan,
            plan_energy_wh: with.energy_wh,
            with,
            without_corners,
            marks,
            over_limit,
        }
    } else {
        let (plan_pass, pass, marks_pass, over_pass) = run(false, true, true)?;
        let (plan_stop, stopped, marks_stop, over_stop) = run(true, true, true)?;
        let without_corners = if has_corners {
            Totals::mix(&run(false, false, false)?.1, &run(true, false, false)?.1, p)
        } else {
            Totals::mix(&pass, &stopped, p)
        };
        // The representative plan (the one the speed profile shows) says where the drive
        // goes over the limits.
        let (plan, plan_energy_wh, over_limit) = if p >= 0.5 {
            (plan_stop, stopped.energy_wh, over_stop)
        } else {
            (plan_pass, pass.energy_wh, over_pass)
        };
        DriveScore {
            plan,
            plan_energy_wh,
            over_limit,
            with: Totals::mix(&pass, &stopped, p),
            without_corners,
            marks: mix_marks(&marks_pass, &marks_stop, p),
        }
    };
    // The drive's last edge ends where the drive does: its mark is the drive's own total,
    // so that the steps of a leg add up to the leg exactly.
    if let Some(last) = score.marks.last_mut() {
        *last = (score.with.duration_s, score.with.energy_wh);
    }
    Ok(score)
}

/// Steps a plan into an accumulator and hands the battery each step's energy, at its
/// position along the route.
struct TrackSink<'a> {
    acc: EnergyAccumulator,
    track: &'a mut SocTrack,
    /// Route distance at the drive's start.
    start_m: f64,
    /// Energy added per metre so the drive's sum is the signal-policy mix (below).
    correction_wh_per_m: f64,
    last_wh: f64,
    last_m: f64,
}

impl StepSink for TrackSink<'_> {
    fn step(&mut self, dt_s: f64, v_prev_mps: f64, v_mps: f64, grade: f64, lat_accel_mps2: f64) {
        self.acc
            .step(dt_s, v_prev_mps, v_mps, grade, lat_accel_mps2);
        let (wh, m) = (self.acc.store_wh(), self.acc.distance_m());
        let spent = wh - self.last_wh + self.correction_wh_per_m * (m - self.last_m);
        (self.last_wh, self.last_m) = (wh, m);
        self.track.spend(self.start_m + m, spent);
    }
}

/// Follows the battery along one drive. The state of charge is the representative plan's
/// (the one the speed profile shows), its energy spread evenly over the drive's length so
/// the drive's sum is the scored figure (under `expected` signals a mix of stopping and
/// passing that no single plan drives).
fn track_drive(ctx: &ScoreContext<'_>, drive: &Drive, score: &DriveScore, track: &mut SocTrack) {
    let length_m = score.plan.length_m.max(1e-9);
    let mut sink = TrackSink {
        acc: ctx.fresh.clone(),
        track,
        start_m: drive.start_m,
        correction_wh_per_m: (score.with.energy_wh - score.plan_energy_wh) / length_m,
        last_wh: 0.0,
        last_m: 0.0,
    };
    score.plan.drive(StepOptions::default(), &mut sink);
}

fn breakdown_map(b: &Breakdown) -> BTreeMap<String, f64> {
    [
        ("aerodynamic_wh", b.aerodynamic_wh),
        ("rolling_wh", b.rolling_wh),
        ("grade_up_wh", b.grade_up_wh),
        ("grade_down_wh", b.grade_down_wh),
        ("cornering_wh", b.cornering_wh),
        ("inertia_wh", b.inertia_wh),
        ("motor_loss_wh", b.motor_loss_wh),
        ("battery_loss_wh", b.battery_loss_wh),
        ("accessories_wh", b.accessories_wh),
        ("regen_recovered_wh", b.regen_recovered_wh),
        ("friction_braking_wh", b.friction_braking_wh),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// Synthesizes and scores a route made of one path per leg. `waypoints` are the snapped
/// waypoints (one more than `legs`). The ranking fields (`objective_cost`, savings) are
/// left for the caller.
pub fn score_route(
    ctx: &ScoreContext<'_>,
    legs: &[EdgePath],
    waypoints: &[SnappedWaypoint],
) -> Result<ScoredRoute, RoutingError> {
    score_route_with(ctx, legs, waypoints, &DriveMemo::default())
}

/// [`score_route`] reusing the drives of `memo` (and adding its own).
pub fn score_route_with(
    ctx: &ScoreContext<'_>,
    legs: &[EdgePath],
    waypoints: &[SnappedWaypoint],
    memo: &DriveMemo,
) -> Result<ScoredRoute, RoutingError> {
    let graph = ctx.graph;
    let (layout, leg_lengths) = lay_out(graph, legs);
    let electric = match &ctx.vehicle.powertrain {
        Powertrain::Electric(e) => Some(e),
        Powertrain::Combustion(_) => None,
    };
    let mut total = Totals::default();
    let mut total_without = Totals::default();
    let mut out_legs = Vec::with_capacity(layout.len());
    let mut corners = Vec::new();
    let mut stops = Vec::new();
    let mut profile = Vec::new();
    let (mut profile_energy_wh, mut profile_duration_s) = (0.0, 0.0);
    let mut profile_signals = ProfileSignals::AsScored;
    // The line starts at the snapped origin, whatever the cut edges give.
    let mut trace = Trace::default();
    if let Some(first) = waypoints.first() {
        trace.push(first.location_lonlat, 0.0, None, None);
    }
    let mut corners_count = 0usize;
    let mut stops_count = 0.0;
    let mut clock_s = 0.0;
    let edge_count: usize = legs.iter().map(|p| p.edges.len()).sum();
    let mut marks: Vec<Option<EdgeMark>> = if ctx.include.steps {
        vec![None; edge_count]
    } else {
        Vec::new()
    };
    // The marks count the mixed figures the legs add up (not the clock of the one plan
    // the profile shows, which differs where signals are mixed).
    let mut energy_so_far_wh = 0.0;
    let mut duration_so_far_s = 0.0;
    let mut limits = PowertrainLimits::default();
    let mut track = electric.map(|e| {
        SocTrack::new(
            e.battery.capacity_wh,
            ctx.departure_soc,
            ctx.include.speed_profile,
        )
    });
    for (li, sections) in layout.iter().enumerate() {
        let mut leg_totals = Totals::default();
        trace.start_leg();
        for section in sections {
            match section {
                Section::Ferry(c) => {
                    let mut t = Totals {
                        duration_s: c.duration_s,
                        ..Totals::default()
                    };
                    if let Some(e) = electric {
                        let wh = ctx.vehicle.accessory_w * c.duration_s / 3600.0;
                        t.energy_wh = wh;
                        t.ac_wh = wh / e.charger_efficiency;
                        t.breakdown.accessories_wh = wh;
                    }
                    leg_totals.add(&t);
                    total_without.add(&t);
                    if let Some(m) = marks.get_mut(c.edge_index) {
                        *m = Some(EdgeMark {
                            duration_s: duration_so_far_s + c.duration_s,
                            energy_wh: energy_so_far_wh + t.energy_wh,
                        });
                    }
                    energy_so_far_wh += t.energy_wh;
                    duration_so_far_s += t.duration_s;
                    if let Some(track) = track.as_mut() {
                        track.spend(c.start_m + c.length_m, t.energy_wh);
                    }
                    trace.push(c.from, 0.0, None, c.from_osm_id);
                    trace.push(c.to, c.duration_s, Some(c.length_m), c.to_osm_id);
                    if ctx.include.speed_profile {
                        // On board: the accessories draw, the car does not drive.
                        let v = c.length_m / c.duration_s.max(1e-9);
                        let on_board = |t_s: f64, s_m: f64| ProfileSample {
                            t_s,
                            s_m,
                            v_mps: v,
                            grade: 0.0,
                            lat_accel_mps2: 0.0,
                            curvature_per_m: 0.0,
                            power_w: ctx.vehicle.accessory_w,
                        };
                        profile.push(on_board(clock_s, c.start_m));
                        profile.push(on_board(clock_s + c.duration_s, c.start_m + c.length_m));
                        profile_energy_wh += t.energy_wh;
                        profile_duration_s += c.duration_s;
                    }
                    clock_s += c.duration_s;
                }
                Section::Drive(d) => {
                    if d.length_m() < MIN_DRIVE_M {
                        // Too short to synthesize, but still part of the line.
                        for (i, &(p, _)) in d.points.iter().enumerate() {
                            trace.push(p, 0.0, None, d.point_osm_id(i));
                        }
                        continue;
                    }
                    let score = memo_drive(ctx, memo, d)?;
                    for (&(index, _), &(t, e)) in d.edge_ends.iter().zip(&score.marks) {
                        if let Some(m) = marks.get_mut(index) {
                            *m = Some(EdgeMark {
                                duration_s: duration_so_far_s + t,
                                energy_wh: energy_so_far_wh + e,
                            });
                        }
                    }
                    energy_so_far_wh += score.with.energy_wh;
                    duration_so_far_s += score.with.duration_s;
                    if let Some(track) = track.as_mut() {
                        track_drive(ctx, d, &score, track);
                    }
                    limits.add(d.start_m, &score.over_limit);
                    leg_totals.add(&score.with);
                    total_without.add(&score.without_corners);
                    corners_count += d.corners.len();
                    for c in &d.controls {
                        let p = stop_probability(c.kind, ctx.policy);
                        stops_count += p;
                        // Yields (give-way, mini-roundabout, level crossing) are listed
                        // too: a slow zone, never a stop (probability 0).
                        if ctx.include.events && (p > 0.0 || is_signal(c.kind) || is_yield(c.kind))
                        {
                            stops.push(RouteStop {
                                at_m: d.start_m + c.at_m,
                                lonlat: c.lonlat,
                                kind: StopKind::Control(c.kind),
                                stop_probability: p,
                            });
                        }
                    }
                    if ctx.include.events {
                        let mut speed = vec![0.0; d.corners.len()];
                        for cp in &score.plan.corners {
                            if let Some(s) = speed.get_mut(cp.index) {
                                *s = cp.target_speed_mps;
                            }
                        }
                        for (c, v) in d.corners.iter().zip(speed) {
                            corners.push(RouteCorner {
                                at_m: d.start_m + c.corner.at_m,
                                lonlat: c.lonlat,
                                angle_deg: c.signed_angle_deg,
                                radius_m: c.corner.radius_m,
                                speed_mps: v,
                                source: c.source,
                            });
                        }
                    }
                    // The plan is one drive; the leg's time mixes the signal outcomes, so
                    // the segments take the plan's times scaled to add up to the leg's.
                    let scale = if score.plan.duration_s > 0.0 {
                        score.with.duration_s / score.plan.duration_s
                    } else {
                        1.0
                    };
                    let mut previous_s_m = None;
                    for (i, &(p, s_m)) in d.points.iter().enumerate() {
                        let dt = previous_s_m.map_or(0.0, |s0| {
                            scale
                                * (score.plan.time_at_distance(s_m)
                                    - score.plan.time_at_distance(s0))
                        });
                        trace.push(p, dt.max(0.0), None, d.point_osm_id(i));
                        previous_s_m = Some(s_m);
                    }
                    if ctx.include.speed_profile {
                        profile_samples(ctx, &score.plan, clock_s, d.start_m, &mut profile);
                        profile_energy_wh += score.plan_energy_wh;
                        profile_duration_s += score.plan.duration_s;
                        if d.has_signals() {
                            profile_signals = shown_signals(ctx.policy);
                        }
                    }
                    clock_s += score.plan.duration_s;
                }
            }
        }
        if li + 1 < layout.len() {
            if let (Some(track), Some(Some(to))) = (track.as_mut(), ctx.charge_at.get(li + 1)) {
                track.charge_to(*to);
            }
            stops_count += 1.0;
            if ctx.include.events {
                let w = waypoints[li + 1];
                stops.push(RouteStop {
                    at_m: leg_lengths[..=li].iter().sum(),
                    lonlat: w.location_lonlat,
                    kind: StopKind::Waypoint,
                    stop_probability: 1.0,
                });
            }
        }
        out_legs.push(Leg {
            distance_m: leg_lengths[li],
            duration_s: leg_totals.duration_s,
            energy_wh: leg_totals.energy_wh,
            annotations: Vec::new(),
            osm_node_ids: Vec::new(),
        });
        total.add(&leg_totals);
    }
    // ... and ends at the snapped destination.
    if let Some(last) = waypoints.last() {
        trace.end_at(last.location_lonlat);
    }
    if ctx.include.annotations {
        let osm_ids = trace.leg_osm_ids();
        for ((leg, annotations), ids) in out_legs.iter_mut().zip(trace.legs).zip(osm_ids) {
            leg.annotations = annotations;
            leg.osm_node_ids = ids;
        }
    }
    let geometry = if ctx.include.geometry {
        trace.points
    } else {
        Vec::new()
    };
    let distance_m: f64 = leg_lengths.iter().sum();
    let battery = track.map(SocTrack::finish);
    let fuel = electric.is_none().then_some(FuelUse {
        litres: total.litres,
        co2_kg: total.co2_g / 1000.0,
    });
    Ok(ScoredRoute {
        kinds: Vec::new(),
        distance_m,
        duration_s: total.duration_s,
        energy_wh: total.energy_wh,
        ac_energy_wh: total.ac_wh,
        wh_per_km: if distance_m > 0.0 {
            total.energy_wh / (distance_m / 1000.0)
        } else {
            0.0
        },
        fuel,
        arrival_soc: battery.as_ref().map(|b| b.arrival_soc),
        battery,
        powertrain_limits: limits,
        breakdown: if ctx.include.breakdown {
            breakdown_map(&total.breakdown)
        } else {
            BTreeMap::new()
        },
        stops_count,
        corners_count,
        regen_to_battery_wh: total.regen_to_battery_wh,
        corner_time_s: ctx
            .include
            .breakdown
            .then_some(total.duration_s - total_without.duration_s),
        corner_energy_wh: ctx
            .include
            .breakdown
            .then_some(total.energy_wh - total_without.energy_wh),
        savings_vs_fastest: Savings {
            energy_wh: 0.0,
            duration_s: 0.0,
            energy_percent: 0.0,
        },
        objective_cost: 0.0,
        charging: None,
        geometry,
        legs: out_legs,
        corners,
        stops,
        speed_profile: profile,
        speed_profile_energy_wh: profile_energy_wh,
        speed_profile_duration_s: profile_duration_s,
        speed_profile_signals: profile_signals,
        road_profile: if ctx.include.speed_profile {
            super::road_profile::road_profile(graph, legs)
        } else {
            Vec::new()
        },
        edges: legs.iter().flat_map(|p| p.edges.iter().copied()).collect(),
        paths: if ctx.include.steps {
            legs.to_vec()
        } else {
            Vec::new()
        },
        edge_marks: fill_marks(marks),
    })
}

/// Edges with no figures of their own (a drive too short to synthesize) take those of
/// the edge before them: nothing was spent on them.
fn fill_marks(marks: Vec<Option<EdgeMark>>) -> Vec<EdgeMark> {
    let mut last = EdgeMark::default();
    marks
        .into_iter()
        .map(|m| {
            if let Some(m) = m {
                last = m;
            }
            last
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cap_speed_splits_segments() {
        let mut s = vec![
            RoadSegment {
                length_m: 100.0,
                speed_limit_mps: 10.0,
                grade: 0.0,
            },
            RoadSegment {
                length_m: 100.0,
                speed_limit_mps: 20.0,
                grade: 0.01,
            },
        ];
        cap_speed(&mut s, 95.0, 105.0, 4.0);
        let lens: Vec<f64> = s.iter().map(|x| x.length_m).collect();
        let limits: Vec<f64> = s.iter().map(|x| x.speed_limit_mps).collect();
        assert_eq!(lens.len(), 4);
        assert!((lens.iter().sum::<f64>() - 200.0).abs() < 1e-9);
        assert_eq!(limits, vec![10.0, 4.0, 4.0, 20.0]);
        assert_eq!(s[2].grade, 0.01);
    }

    #[test]
    fn cut_shape_interpolates_the_ends() {
        let shape = [[14.5, 35.9], [14.501, 35.9], [14.502, 35.9]];
        let total = haversine_m(shape[0], shape[2]);
        let cut = cut_shape(&shape, total * 0.25, total * 0.75);
        assert_eq!(cut.len(), 3);
        assert!((cut[0][0] - 14.5005).abs() < 1e-6);
        assert_eq!(cut[1], shape[1]);
        assert!((cut[2][0] - 14.5015).abs() < 1e-6);
        let whole = cut_shape(&shape, 0.0, total);
        assert_eq!(whole, shape.to_vec());
        let tail = cut_shape(&shape, total * 0.75, total);
        assert_eq!(tail.len(), 2);
        assert_eq!(tail[1], shape[2]);
    }
}
