//! What the searches minimise: free-flow time, length, and per-vehicle+driver energy (or
//! money) weights precomputed from a look-up table that synthesis fills once.
//!
//! Every weighting keeps the cost of a road segment (the edge: driving it, its curves, the
//! stop control at its end) apart from the cost of a transition (the turn into the next
//! edge), as Valhalla does, and each gives time and energy together.
//!
//! ## Energy weights (thesis §3.4, Figure 3-22)
//! - Straight road: the powertrain's energy per metre at a steady speed (the edge's limit)
//!   on the grade of each shape segment.
//! - Corners (curves along an edge and turns at intersections) and stops: the energy and
//!   time a single event adds to an otherwise straight stretch driven at the limit, from a
//!   table indexed by speed (and radius and angle for corners). The table is filled by
//!   synthesizing (`synth::plan`) and scoring (`synth::score`) short roads with and without
//!   the event, once per (vehicle, driver). Penalties are clamped at zero: slowing can save
//!   a little aerodynamic energy at speed, but a search weight must not reward an event.
//! - Speed changes: a turn onto a road driven faster costs the whole excursion, the rise
//!   and the fall back, against cruising at each speed ([`PenaltyTable::speed_change`]);
//!   a turn onto a slower road costs nothing of its own. Without it a path that climbs
//!   onto a fast road paid nothing for the kinetic energy it bought, and the search
//!   preferred fast detours the scored drive does not (docs/model.md, "Energy weights
//!   against the drive").
//! - Downhill and regeneration: straight-road energy can be negative on a descent. The
//!   weights use a height potential (Johnson reweighting): `w'(e) = w(e) − α·m·g·Δh(e)`,
//!   with `α` the least factor that makes every edge non-negative. A path's reduced cost
//!   differs from its energy by `α·m·g·(h_target − h_source)`, the same for every path
//!   between two points, so the search ranks paths exactly as the energy does. An edge that
//!   no `α` can make non-negative (it would need more than the uphill edges allow) is
//!   clamped at zero and counted in [`EnergyProfile::clamped_edges`]. Without elevation
//!   (grade 0 everywhere) `α = 0` and nothing is clamped.
//!
//! These weights only steer the candidate search; every candidate is then synthesized as a
//! whole and scored exactly, so a table's approximation changes which paths are tried,
//! never the figures reported for them.

use std::collections::HashMap;

use crate::elevation::profile::MAX_GRADE;
use crate::geometry::geodesy::{LocalProjection, Plane, point_along};
use crate::geometry::turns::{
    CORNER_TANGENT_MAX_M, HEADING_LOOK_M, MIN_TURN_RADIUS_M, STRAIGHT_RADIUS_M,
};
use crate::graph::{NO_EDGE, RoadGraph, StopControl, edge_flags};
use crate::powertrain::{EnergyAccumulator, Powertrain, SimResult, Vehicle};
use crate::synth::{self, Corner, Driver, Road, RoadSegment, SpeedPlan, StepOptions, StepSink};

use super::error::RoutingError;
use super::search::Weighting;
use super::types::SignalPolicy;

/// Standstill time at a stop sign or a red light. The synthesis road carries one dwell
/// for all its stops; 2 s is a full stop at a sign, a conservative value for a red light.
pub const STOP_DWELL_S: f64 = 2.0;
/// Speed a driver slows to at a give-way sign, a mini-roundabout or a level crossing.
pub const YIELD_SPEED_MPS: f64 = 15.0 / 3.6;
/// Length of road around such a point held at [`YIELD_SPEED_MPS`].
pub const YIELD_ZONE_M: f64 = 10.0;
/// Turns gentler than this (in degrees) are driven straight on: no corner.
pub const MIN_CORNER_ANGLE_DEG: f64 = 25.0;
/// OSRM car profile's time penalties (car.lua): turns, U-turns, signals.
const OSRM_TURN_PENALTY_S: f64 = 7.5;
const OSRM_TURN_BIAS: f64 = 1.075;
pub const UTURN_PENALTY_S: f64 = 20.0;
const SIGNAL_PENALTY_S: f64 = 2.0;
/// A U-turn in the distance weighting costs as much as this many metres.
const UTURN_PENALTY_M: f64 = 200.0;

/// The probability that a stop control of `kind` stops the car, under `policy`.
pub fn stop_probability(kind: StopControl, policy: SignalPolicy) -> f64 {
    match kind {
        StopControl::Stop => 1.0,
        StopControl::TrafficSignals | StopControl::SignalledCrossing => match policy {
            SignalPolicy::Worst => 1.0,
            SignalPolicy::Best => 0.0,
            SignalPolicy::Expected { stop_probability } => stop_probability.clamp(0.0, 1.0),
        },
        StopControl::None
        | StopControl::GiveWay
        | StopControl::LevelCrossing
        | StopControl::MiniRoundabout => 0.0,
    }
}

/// Whether a control makes the driver slow to [`YIELD_SPEED_MPS`] (without stopping).
pub fn is_yield(kind: StopControl) -> bool {
    matches!(
        kind,
        StopControl::GiveWay | StopControl::LevelCrossing | StopControl::MiniRoundabout
    )
}

/// Whether a control is one of the signals the policy decides.
pub fn is_signal(kind: StopControl) -> bool {
    matches!(
        kind,
        StopControl::TrafficSignals | StopControl::SignalledCrossing
    )
}

/// Turn angle and effective radius of every turn of the graph, precomputed once (they do
/// not depend on the vehicle). The turns out of edge `e` are those into the edges leaving
/// its head, stored at `first[e] + (f − first_out[head(e)])`. The headings follow
/// `geometry::turns::turn_between` (chords over [`HEADING_LOOK_M`], tangent cap
/// [`CORNER_TANGENT_MAX_M`]); scoring calls `turn_between` itself.
#[derive(Debug, Clone, Default)]
pub struct TurnTable {
    first: Vec<u32>,
    /// Signed degrees: + left, − right.
    angle_deg: Vec<f32>,
    radius_m: Vec<f32>,
    /// OSRM's turn duration for the angle (precomputed: it needs an `exp`).
    time_s: Vec<f32>,
    /// Whether the turn goes on along the same road (`graph::chains::continuation`): its
    /// bend is in the road's curves, not an intersection corner.
    through: Vec<bool>,
}

impl TurnTable {
    pub fn new(graph: &RoadGraph) -> Self {
        let n = graph.num_edges();
        // Heading (radians, east = 0, counter-clockwise) arriving at the head and leaving
        // the tail, with the chord length actually available.
        let mut exit = vec![(0.0f64, 0.0f64); n];
        let mut entry = vec![(0.0f64, 0.0f64); n];
        for e in 0..n as u32 {
            let shape = graph.edge_shape(e);
            if let (Some(&head), Some(&tail)) = (shape.last(), shape.first()) {
                let proj = LocalProjection::new(head);
                let back: Vec<[f64; 2]> = shape.iter().rev().map(|&p| proj.to_local(p)).collect();
                if let Some((p, len)) = point_along(&back, HEADING_LOOK_M, Plane::LocalMetres) {
                    exit[e as usize] = ((back[0][1] - p[1]).atan2(back[0][0] - p[0]), len);
                }
                let proj = LocalProjection::new(tail);
                let ahead: Vec<[f64; 2]> = shape.iter().map(|&p| proj.to_local(p)).collect();
                if let Some((p, len)) = point_along(&ahead, HEADING_LOOK_M, Plane::LocalMetres) {
                    entry[e as usize] = ((p[1] - ahead[0][1]).atan2(p[0] - ahead[0][0]), len);
                }
            }
        }
        let mut first = Vec::with_capacity(n + 1);
        let mut angle_deg = Vec::new();
        let mut radius_m = Vec::new();
        let mut time_s = Vec::new();
        let mut through = Vec::new();
        for e in 0..n as u32 {
            first.push(angle_deg.len() as u32);
            let head = graph.edge_head[e as usize];
            let next = crate::graph::chains::continuation(graph, e);
            for f in graph.out_edges(head) {
                through.push(f == next);
                let (h_in, len_in) = exit[e as usize];
                let (h_out, len_out) = entry[f as usize];
                let (angle, radius) = if len_in <= 0.0 || len_out <= 0.0 {
                    (0.0, STRAIGHT_RADIUS_M)
                } else {
                    let mut turn = (h_out - h_in).rem_euclid(std::f64::consts::TAU);
                    if turn > std::f64::consts::PI {
                        turn -= std::f64::consts::TAU;
                    }
                    let tangent = CORNER_TANGENT_MAX_M.min(len_in).min(len_out);
                    let half = (turn.abs() / 2.0).tan();
                    let r = if half <= tangent / STRAIGHT_RADIUS_M {
                        STRAIGHT_RADIUS_M
                    } else {
                        (tangent / half).clamp(MIN_TURN_RADIUS_M, STRAIGHT_RADIUS_M)
                    };
                    (turn.to_degrees(), r)
                };
                angle_deg.push(angle as f32);
                radius_m.push(radius as f32);
                time_s.push(osrm_turn_penalty_s(angle) as f32);
            }
        }
        first.push(angle_deg.len() as u32);
        Self {
            first,
            angle_deg,
            radius_m,
            time_s,
            through,
        }
    }

    /// Whether `from → to` goes on along the same road.
    #[inline]
    pub fn is_through(&self, graph: &RoadGraph, from: u32, to: u32) -> bool {
        self.through[self.index(graph, from, to)]
    }

    /// Index of the turn `from → to` (`to` must leave `from`'s head).
    #[inline]
    pub fn index(&self, graph: &RoadGraph, from: u32, to: u32) -> usize {
        let head = graph.edge_head[from as usize];
        self.first[from as usize] as usize + (to - graph.first_out[head as usize]) as usize
    }

    /// Signed angle in degrees and radius in metres of the turn `from → to`.
    #[inline]
    pub fn turn(&self, graph: &RoadGraph, from: u32, to: u32) -> (f64, f64) {
        let i = self.index(graph, from, to);
        (f64::from(self.angle_deg[i]), f64::from(self.radius_m[i]))
    }

    pub fn len(&self) -> usize {
        self.angle_deg.len()
    }

    pub fn is_empty(&self) -> bool {
        self.angle_deg.is_empty()
    }
}

fn is_uturn(graph: &RoadGraph, from: u32, to: u32) -> bool {
    let rev = graph.edge_reverse[from as usize];
    rev != NO_EDGE && rev == to
}

/// OSRM car.lua's turn duration: a sigmoid of the angle, 0 straight on, ~7.5 s sharp.
fn osrm_turn_penalty_s(angle_deg: f64) -> f64 {
    let x = (13.0 / OSRM_TURN_BIAS) * angle_deg.abs() / 180.0 - 6.5 * OSRM_TURN_BIAS;
    OSRM_TURN_PENALTY_S / (1.0 + (-x).exp())
}

/// Free-flow time with OSRM's turn, U-turn and signal penalties.
pub struct TimeWeighting<'a> {
    pub graph: &'a RoadGraph,
    pub turns: &'a TurnTable,
}

impl Weighting for TimeWeighting<'_> {
    fn edge_cost(&self, edge: u32) -> f64 {
        let e = edge as usize;
        let signal = if is_signal(self.graph.edge_end_control[e]) {
            SIGNAL_PENALTY_S
        } else {
            0.0
        };
        f64::from(self.graph.edge_duration_s[e]) + signal
    }

    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        if is_uturn(self.graph, from, to) {
            return Some(UTURN_PENALTY_S + OSRM_TURN_PENALTY_S);
        }
        let i = self.turns.index(self.graph, from, to);
        Some(f64::from(self.turns.time_s[i]))
    }
}

/// Length, with a U-turn costing [`UTURN_PENALTY_M`].
pub struct DistanceWeighting<'a> {
    pub graph: &'a RoadGraph,
}

impl Weighting for DistanceWeighting<'_> {
    fn edge_cost(&self, edge: u32) -> f64 {
        f64::from(self.graph.edge_length_m[edge as usize])
    }

    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        Some(if is_uturn(self.graph, from, to) {
            UTURN_PENALTY_M
        } else {
            0.0
        })
    }
}

/// The energy of a result: the battery's DC energy, or the fuel's energy.
pub fn source_energy_wh(result: &SimResult) -> f64 {
    result.fuel.map_or(result.dc_wh, |f| f.energy_wh)
}

/// Speed bins of the look-up table (m/s).
const SPEEDS_MPS: [f64; 20] = [
    2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0, 32.0,
    34.0, 36.0, 38.0, 40.0,
];
/// Radius bins (m), about geometric.
const RADII_M: [f64; 14] = [
    5.0, 8.0, 12.0, 18.0, 27.0, 40.0, 60.0, 90.0, 135.0, 200.0, 300.0, 450.0, 700.0, 1000.0,
];
/// Angle bins (degrees).
const ANGLES_DEG: [f64; 5] = [20.0, 45.0, 90.0, 135.0, 180.0];

/// Energy (Wh) and time (s) an event adds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Penalty {
    pub energy_wh: f64,
    pub time_s: f64,
}

impl Penalty {
    fn scaled(self, k: f64) -> Self {
        Self {
            energy_wh: self.energy_wh * k,
            time_s: self.time_s * k,
        }
    }

    fn lerp(a: Self, b: Self, t: f64) -> Self {
        Self {
            energy_wh: a.energy_wh + (b.energy_wh - a.energy_wh) * t,
            time_s: a.time_s + (b.time_s - a.time_s) * t,
        }
    }

    fn add(self, other: Self) -> Self {
        Self {
            energy_wh: self.energy_wh + other.energy_wh,
            time_s: self.time_s + other.time_s,
        }
    }
}

/// Bin index and fraction for linear interpolation in a sorted axis (clamped).
fn locate(axis: &[f64], x: f64) -> (usize, f64) {
    if x <= axis[0] {
        return (0, 0.0);
    }
    let last = axis.len() - 1;
    if x >= axis[last] {
        return (last - 1, 1.0);
    }
    let i = axis.partition_point(|&a| a <= x) - 1;
    (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
}

/// The event look-up table of one (vehicle, driver).
#[derive(Debug, Clone)]
pub struct PenaltyTable {
    /// `[speed][radius][angle]`.
    corner: Vec<Penalty>,
    stop: Vec<Penalty>,
    yield_: Vec<Penalty>,
    /// `[from][to]`: changing the cruise speed from one speed bin to a faster one and
    /// back again, against cruising at each (see [`PenaltyTable::speed_change`]).
    change: Vec<Penalty>,
}

impl PenaltyTable {
    fn corner_at(&self, si: usize, ri: usize, ai: usize) -> Penalty {
        self.corner[(si * RADII_M.len() + ri) * ANGLES_DEG.len() + ai]
    }

    /// Penalty of a corner of `radius_m` and `angle_deg` (unsigned) on a road at
    /// `speed_mps`, interpolated (speed and angle linearly, radius in log).
    pub fn corner(&self, speed_mps: f64, radius_m: f64, angle_deg: f64) -> Penalty {
        let (si, st) = locate(&SPEEDS_MPS, speed_mps);
        let log_radii = RADII_M.map(f64::ln);
        let (ri, rt) = locate(&log_radii, radius_m.max(1.0).ln());
        let (ai, at) = locate(&ANGLES_DEG, angle_deg.abs().min(180.0));
        let mut out = Penalty::default();
        for (ds, ws) in [(0, 1.0 - st), (1, st)] {
            for (dr, wr) in [(0, 1.0 - rt), (1, rt)] {
                for (da, wa) in [(0, 1.0 - at), (1, at)] {
                    let w = ws * wr * wa;
                    if w > 0.0 {
                        out = out.add(self.corner_at(si + ds, ri + dr, ai + da).scaled(w));
                    }
                }
            }
        }
        // Below the first angle bin the corner fades out linearly to nothing at 0°.
        let a = angle_deg.abs();
        if a < ANGLES_DEG[0] {
            out = out.scaled(a / ANGLES_DEG[0]);
        }
        out
    }

    fn by_speed(table: &[Penalty], speed_mps: f64) -> Penalty {
        let (i, t) = locate(&SPEEDS_MPS, speed_mps);
        let p = Penalty::lerp(table[i], table[i + 1], t);
        if speed_mps < SPEEDS_MPS[0] {
            p.scaled(speed_mps.max(0.0) / SPEEDS_MPS[0])
        } else {
            p
        }
    }

    /// A full stop (with [`STOP_DWELL_S`]) on a road at `speed_mps`.
    pub fn stop(&self, speed_mps: f64) -> Penalty {
        Self::by_speed(&self.stop, speed_mps)
    }

    /// Slowing to [`YIELD_SPEED_MPS`] over [`YIELD_ZONE_M`].
    pub fn yield_at(&self, speed_mps: f64) -> Penalty {
        Self::by_speed(&self.yield_, speed_mps)
    }

    /// The cost of going from a road driven at `from_mps` onto one driven at `to_mps`.
    /// Speeding up is charged the whole excursion, up and back down again (the kinetic
    /// energy bought, less what regeneration and the slower stretch give back when the
    /// car slows again); slowing down costs nothing of its own. Every excursion above a
    /// road's speed ends in a slowing (at the latest at the destination), so a path pays
    /// each rise once, never a negative weight.
    pub fn speed_change(&self, from_mps: f64, to_mps: f64) -> Penalty {
        if to_mps <= from_mps {
            return Penalty::default();
        }
        let (fi, ft) = locate(&SPEEDS_MPS, from_mps);
        let (ti, tt) = locate(&SPEEDS_MPS, to_mps);
        let n = SPEEDS_MPS.len();
        let at = |f: usize, t: usize| self.change[f * n + t];
        let row = |f: usize| Penalty::lerp(at(f, ti), at(f, ti + 1), tt);
        Penalty::lerp(row(fi), row(fi + 1), ft)
    }
}

/// Steps a plan into the powertrain's streaming accumulator (a newtype, so this module
/// owns the bridge between `synth` and `powertrain`).
struct Sink<'a>(&'a mut EnergyAccumulator);

impl StepSink for Sink<'_> {
    #[inline]
    fn step(&mut self, dt_s: f64, v_prev_mps: f64, v_mps: f64, grade: f64, lat_accel_mps2: f64) {
        self.0.step(dt_s, v_prev_mps, v_mps, grade, lat_accel_mps2);
    }
}

/// Drives `plan` through a copy of `fresh` (an accumulator nothing has stepped yet).
pub fn drive_plan(plan: &SpeedPlan, fresh: &EnergyAccumulator, options: StepOptions) -> SimResult {
    let mut acc = fresh.clone();
    plan.drive(options, &mut Sink(&mut acc));
    acc.finish()
}

/// A stretch of a drive whose steps ask more torque or power than the powertrain has (the
/// powertrain then computes the step as asked and counts it, see
/// [`crate::powertrain::Infeasible`]): metres from the drive's (or the route's) start.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OverLimit {
    pub from_m: f64,
    pub to_m: f64,
    pub duration_s: f64,
}

/// A sink that also notes the source energy each time the distance driven passes one of
/// `marks_m` (ascending), and the stretches driven over the powertrain's limits.
struct MarkingSink<'a> {
    acc: &'a mut EnergyAccumulator,
    marks_m: &'a [f64],
    distance_m: f64,
    energy_wh: Vec<f64>,
    over_limit: Vec<OverLimit>,
}

impl StepSink for MarkingSink<'_> {
    #[inline]
    fn step(&mut self, dt_s: f64, v_prev_mps: f64, v_mps: f64, grade: f64, lat_accel_mps2: f64) {
        let over_before = self.acc.infeasible_steps();
        self.acc
            .step(dt_s, v_prev_mps, v_mps, grade, lat_accel_mps2);
        let from_m = self.distance_m;
        self.distance_m += 0.5 * (v_prev_mps + v_mps) * dt_s;
        if self.acc.infeasible_steps() > over_before {
            match self.over_limit.last_mut() {
                // Consecutive steps over the limit make one stretch.
                Some(o) if o.to_m >= from_m - 1e-9 => {
                    o.to_m = self.distance_m;
                    o.duration_s += dt_s;
                }
                _ => self.over_limit.push(OverLimit {
                    from_m,
                    to_m: self.distance_m,
                    duration_s: dt_s,
                }),
            }
        }
        while let Some(&m) = self.marks_m.get(self.energy_wh.len())
            && self.distance_m >= m
        {
            self.energy_wh.push(source_energy_wh(&self.acc.finish()));
        }
    }
}

/// What [`drive_plan_marked`] gives besides the [`SimResult`].
#[derive(Debug, Clone, Default)]
pub struct MarkedDrive {
    /// Source energy (Wh) spent when the drive reaches each mark.
    pub energy_wh: Vec<f64>,
    /// Stretches over the powertrain's limits, in order.
    pub over_limit: Vec<OverLimit>,
}

/// [`drive_plan`], plus the source energy (Wh) spent when the drive reaches each of
/// `marks_m` (metres from its start, ascending; marks beyond the end get the total) and
/// where the drive asks more than the powertrain has.
pub fn drive_plan_marked(
    plan: &SpeedPlan,
    fresh: &EnergyAccumulator,
    options: StepOptions,
    marks_m: &[f64],
) -> (SimResult, MarkedDrive) {
    let mut acc = fresh.clone();
    let mut sink = MarkingSink {
        acc: &mut acc,
        marks_m,
        distance_m: 0.0,
        energy_wh: Vec::with_capacity(marks_m.len()),
        over_limit: Vec::new(),
    };
    plan.drive(options, &mut sink);
    let (mut energy_wh, over_limit) = (sink.energy_wh, sink.over_limit);
    let result = acc.finish();
    energy_wh.resize(marks_m.len(), source_energy_wh(&result));
    (
        result,
        MarkedDrive {
            energy_wh,
            over_limit,
        },
    )
}

/// Plans and scores `road`: (source energy Wh, time s).
fn drive_cost(
    road: &Road,
    driver: &Driver,
    fresh: &EnergyAccumulator,
) -> Result<(f64, f64), RoutingError> {
    let plan = synth::plan_within(road, driver, fresh).map_err(|e| RoutingError::Scoring {
        reason: format!("look-up table: {e}"),
    })?;
    let result = drive_plan(&plan, fresh, StepOptions::default());
    Ok((source_energy_wh(&result), plan.duration_s))
}

/// A straight test road long enough to reach `speed_mps` from rest and stop again with
/// plenty of cruise between: events in the middle never touch the end ramps.
fn test_road(speed_mps: f64, driver: &Driver) -> Road {
    let ramp_m = speed_mps * speed_mps / driver.accel_peak_mps2.min(driver.decel_peak_mps2)
        + speed_mps * 2.0 * speed_mps / (driver.accel_peak_mps2 * driver.jerk_mps3).sqrt();
    let length_m = (6.0 * ramp_m).max(600.0);
    Road {
        segments: vec![RoadSegment {
            length_m,
            speed_limit_mps: speed_mps,
            grade: 0.0,
        }],
        stop_dwell_s: STOP_DWELL_S,
        ..Road::default()
    }
}

impl PenaltyTable {
    /// Fills the table by synthesizing each event on a test road and subtracting the same
    /// road without it.
    pub fn build(driver: &Driver, fresh: &EnergyAccumulator) -> Result<Self, RoutingError> {
        let mut corner = Vec::with_capacity(SPEEDS_MPS.len() * RADII_M.len() * ANGLES_DEG.len());
        let mut stop = Vec::with_capacity(SPEEDS_MPS.len());
        let mut yield_ = Vec::with_capacity(SPEEDS_MPS.len());
        let positive = |(e1, t1): (f64, f64), (e0, t0): (f64, f64)| Penalty {
            energy_wh: (e1 - e0).max(0.0),
            time_s: (t1 - t0).max(0.0),
        };
        for &v in &SPEEDS_MPS {
            let base_road = test_road(v, driver);
            let mid = base_road.length_m() / 2.0;
            let base = drive_cost(&base_road, driver, fresh)?;
            let mut with_stop = base_road.clone();
            with_stop.stops_at_m.push(mid);
            stop.push(positive(drive_cost(&with_stop, driver, fresh)?, base));
            if v > YIELD_SPEED_MPS {
                let length_m = base_road.length_m();
                let mut with_yield = base_road.clone();
                with_yield.segments = vec![
                    RoadSegment {
                        length_m: mid - YIELD_ZONE_M / 2.0,
                        speed_limit_mps: v,
                        grade: 0.0,
                    },
                    RoadSegment {
                        length_m: YIELD_ZONE_M,
                        speed_limit_mps: YIELD_SPEED_MPS,
                        grade: 0.0,
                    },
                    RoadSegment {
                        length_m: length_m - mid - YIELD_ZONE_M / 2.0,
                        speed_limit_mps: v,
                        grade: 0.0,
                    },
                ];
                yield_.push(positive(drive_cost(&with_yield, driver, fresh)?, base));
            } else {
                yield_.push(Penalty::default());
            }
            for &r in &RADII_M {
                for &a in &ANGLES_DEG {
                    let mut with_corner = base_road.clone();
                    with_corner.corners.push(Corner {
                        at_m: mid,
                        radius_m: r,
                        angle_deg: a,
                        speed_mps: None,
                    });
                    corner.push(positive(drive_cost(&with_corner, driver, fresh)?, base));
                }
            }
        }
        let change = speed_changes(driver, fresh)?;
        Ok(Self {
            corner,
            stop,
            yield_,
            change,
        })
    }
}

/// Source energy per metre of cruising at `speed_mps` on the level.
fn cruise_wh_per_m(fresh: &EnergyAccumulator, speed_mps: f64) -> f64 {
    let mut acc = fresh.clone();
    acc.step(1.0, speed_mps, speed_mps, 0.0, 0.0);
    source_energy_wh(&acc.finish()) / speed_mps
}

/// Energy and time a change of cruise speed adds, against cruising at each speed on its
/// own part of the road: a level road at `from` then at `to`, entered and left at speed.
fn change_cost(
    driver: &Driver,
    fresh: &EnergyAccumulator,
    from_mps: f64,
    to_mps: f64,
) -> Result<(f64, f64), RoutingError> {
    let half_m = test_road(from_mps.max(to_mps), driver).length_m() / 2.0;
    let road = Road {
        segments: vec![
            RoadSegment {
                length_m: half_m,
                speed_limit_mps: from_mps,
                grade: 0.0,
            },
            RoadSegment {
                length_m: half_m,
                speed_limit_mps: to_mps,
                grade: 0.0,
            },
        ],
        stop_dwell_s: STOP_DWELL_S,
        start_speed_mps: from_mps,
        end_speed_mps: to_mps,
        ..Road::default()
    };
    let (energy_wh, time_s) = drive_cost(&road, driver, fresh)?;
    let cruise_wh = half_m * (cruise_wh_per_m(fresh, from_mps) + cruise_wh_per_m(fresh, to_mps));
    let cruise_s = half_m / from_mps + half_m / to_mps;
    Ok((energy_wh - cruise_wh, time_s - cruise_s))
}

/// The `[from][to]` table of [`PenaltyTable::speed_change`]: for each rise the cost of
/// the rise and of the fall back, together, clamped at zero.
fn speed_changes(driver: &Driver, fresh: &EnergyAccumulator) -> Result<Vec<Penalty>, RoutingError> {
    let n = SPEEDS_MPS.len();
    let mut out = vec![Penalty::default(); n * n];
    for (f, &from) in SPEEDS_MPS.iter().enumerate() {
        for (t, &to) in SPEEDS_MPS.iter().enumerate().skip(f + 1) {
            let (up_wh, up_s) = change_cost(driver, fresh, from, to)?;
            let (down_wh, down_s) = change_cost(driver, fresh, to, from)?;
            out[f * n + t] = Penalty {
                energy_wh: (up_wh + down_wh).max(0.0),
                time_s: (up_s + down_s).max(0.0),
            };
        }
    }
    Ok(out)
}

/// Speed a bend of `radius_m` is driven at, at most `limit_mps`: the driver's lateral
/// limit (thesis eq. 2-13 without the curvature-variation term).
fn bend_speed_mps(driver: &Driver, limit_mps: f64, radius_m: f64) -> f64 {
    (driver.a_lat_max_mps2 * radius_m.max(1.0))
        .sqrt()
        .min(limit_mps)
}

/// The share of a bend's penalty a car pays when it left the previous bend (driven at
/// `prev_mps`) only `gap_m` before: the penalty table prices slowing from the limit and
/// regaining it, but with less road than that between the bends the car never gets back
/// to the limit. Under constant acceleration v² grows linearly with distance, so the
/// kinetic energy lost and regained scales with the road there is; measured against
/// the road both ramps need (up from the last bend, down into this one).
fn recovery_share(
    driver: &Driver,
    limit_mps: f64,
    prev_mps: f64,
    corner_mps: f64,
    gap_m: f64,
) -> f64 {
    let v2 = limit_mps * limit_mps;
    let need_m = (v2 - prev_mps * prev_mps).max(0.0) / (2.0 * driver.accel_peak_mps2)
        + (v2 - corner_mps * corner_mps).max(0.0) / (2.0 * driver.decel_peak_mps2);
    if need_m <= 0.0 {
        1.0
    } else {
        (gap_m.max(0.0) / need_m).min(1.0)
    }
}

/// Per-vehicle+driver weights: per edge a fixed part (straight road, curves, yields) and
/// the penalty of stopping at its end; per turn the corner penalty. Energy in Wh (DC, or
/// fuel energy for a combustion car), reduced by the height potential.
#[derive(Debug, Clone)]
pub struct EnergyProfile {
    pub table: PenaltyTable,
    edge_fixed_wh: Vec<f32>,
    edge_fixed_s: Vec<f32>,
    edge_stop_wh: Vec<f32>,
    edge_stop_s: Vec<f32>,
    turn_wh: Vec<f32>,
    turn_s: Vec<f32>,
    /// Per turn, the speed change onto the next edge ([`PenaltyTable::speed_change`]):
    /// apart from the corner, since a stop does not pay it.
    change_wh: Vec<f32>,
    change_s: Vec<f32>,
    /// α of the height potential, and the Wh per metre of height it stands for (α·m·g).
    pub potential_alpha: f64,
    pub potential_wh_per_m: f64,
    /// Edges whose reduced energy was still negative and clamped at zero.
    pub clamped_edges: usize,
    /// Accessory power, for the energy spent on a ferry.
    pub accessory_w: f64,
}

/// Steady-speed energy per metre on a grade, from the powertrain.
struct CruiseCache<'a> {
    fresh: &'a EnergyAccumulator,
    memo: HashMap<(u32, i32), f64>,
}

impl CruiseCache<'_> {
    /// Wh per metre at `speed_mps` on `grade` (quantized to 0.1 %).
    fn wh_per_m(&mut self, speed_mps: f64, grade: f64) -> f64 {
        let g = (grade * 1000.0).round() as i32;
        let key = ((speed_mps as f32).to_bits(), g);
        let fresh = self.fresh;
        *self.memo.entry(key).or_insert_with(|| {
            let mut acc = fresh.clone();
            acc.step(1.0, speed_mps, speed_mps, f64::from(g) / 1000.0, 0.0);
            source_energy_wh(&acc.finish()) / speed_mps
        })
    }
}

/// Height gained along edge `e`, from the shape elevations with each segment's grade
/// clipped to ±[`MAX_GRADE`] as the weights and the scored drive clip it; 0 without.
/// What the height potential took out of an edge's weight is `potential_wh_per_m` times
/// this: adding it back gives the edge's real energy. Clipped, because with the raw end
/// heights a cliff where roads disagree on a node's height (andorra: 54 m down over 50 m)
/// climbs more than its energy pays for, and that one edge set the height potential's α
/// for the whole graph (0.26 instead of 0.70 for volt-2013), clamping a thousand descents
/// to zero, their regeneration lost to the search.
pub fn edge_rise_m(g: &RoadGraph, e: u32) -> f64 {
    let Some(heights) = g.edge_elevation_m(e).filter(|h| h.len() >= 2) else {
        return 0.0;
    };
    g.edge_shape(e)
        .windows(2)
        .zip(heights.windows(2))
        .map(|(w, h)| {
            let run = crate::geometry::geodesy::haversine_m(w[0], w[1]);
            if run <= 0.0 {
                0.0
            } else {
                (f64::from(h[1] - h[0]) / run).clamp(-MAX_GRADE, MAX_GRADE) * run
            }
        })
        .sum()
}

/// Speed driven on edge `e`, m/s.
pub fn edge_speed_mps(graph: &RoadGraph, e: u32) -> f64 {
    (f64::from(graph.edge_speed_kmh[e as usize]) / 3.6).clamp(1.0, 100.0)
}

impl EnergyProfile {
    /// Heap bytes held, for the profile cache's budget.
    pub fn bytes(&self) -> usize {
        4 * (self.edge_fixed_wh.len()
            + self.edge_fixed_s.len()
            + self.edge_stop_wh.len()
            + self.edge_stop_s.len()
            + self.turn_wh.len()
            + self.turn_s.len()
            + self.change_wh.len()
            + self.change_s.len())
    }

    pub fn build(
        graph: &RoadGraph,
        turns: &TurnTable,
        vehicle: &Vehicle,
        driver: &Driver,
    ) -> Result<Self, RoutingError> {
        driver
            .validate()
            .map_err(|e| RoutingError::InvalidParameter {
                field: "driver",
                reason: e.to_string(),
            })?;
        let fresh =
            EnergyAccumulator::new(vehicle).map_err(|e| RoutingError::InvalidParameter {
                field: "vehicle",
                reason: e.to_string(),
            })?;
        let table = PenaltyTable::build(driver, &fresh)?;
        let mut cruise = CruiseCache {
            fresh: &fresh,
            memo: HashMap::new(),
        };
        let n = graph.num_edges();
        let next = crate::graph::chains::continuations(graph);
        let mut prev = vec![NO_EDGE; n];
        for (e, &f) in next.iter().enumerate() {
            if f != NO_EDGE {
                prev[f as usize] = e as u32;
            }
        }
        let mut raw_wh = Vec::with_capacity(n);
        let mut rise_m = Vec::with_capacity(n);
        let mut edge_fixed_s = Vec::with_capacity(n);
        let mut edge_stop_wh = Vec::with_capacity(n);
        let mut edge_stop_s = Vec::with_capacity(n);
        for e in 0..n as u32 {
            let i = e as usize;
            let length_m = f64::from(graph.edge_length_m[i]);
            if graph.has_flag(e, edge_flags::FERRY) {
                let t = f64::from(graph.edge_duration_s[i]);
                raw_wh.push(vehicle.accessory_w * t / 3600.0);
                rise_m.push(0.0);
                edge_fixed_s.push(t as f32);
                edge_stop_wh.push(0.0);
                edge_stop_s.push(0.0);
                continue;
            }
            let v = edge_speed_mps(graph, e);
            let mut wh = 0.0;
            let rise = edge_rise_m(graph, e);
            // Climbs slower than the limit, as the scored drive takes them (`cap_climbs`).
            let mut climb_s = 0.0;
            match graph.edge_elevation_m(e) {
                Some(heights) if heights.len() >= 2 => {
                    let shape = graph.edge_shape(e);
                    for (w, h) in shape.windows(2).zip(heights.windows(2)) {
                        let run = crate::geometry::geodesy::haversine_m(w[0], w[1]);
                        if run <= 0.0 {
                            continue;
                        }
                        let dh = f64::from(h[1] - h[0]);
                        let grade = (dh / run).clamp(-MAX_GRADE, MAX_GRADE);
                        let held = if grade > 0.0 {
                            fresh.max_steady_speed_mps(grade, v)
                        } else {
                            v
                        };
                        wh += cruise.wh_per_m(held, grade) * run;
                        climb_s += run / held - run / v;
                    }
                }
                _ => wh = cruise.wh_per_m(v, 0.0) * length_m,
            }
            let mut time = length_m / v + climb_s;
            let run_to_tail_m = approach_run_m(graph, &prev, e) - length_m;
            // The last bend behind: on this edge, or at first on the road's continuation
            // into it (the way a winding road split at its junctions is driven).
            let mut behind: Option<(f64, f64)> = match prev[i] {
                NO_EDGE => None,
                p => graph.edge_curves(p).last().map(|c| {
                    let p_len = f64::from(graph.edge_length_m[p as usize]);
                    (
                        f64::from(c.offset_m) - p_len,
                        bend_speed_mps(driver, edge_speed_mps(graph, p), f64::from(c.radius_m)),
                    )
                }),
            };
            for (k, c) in graph.edge_curves(e).iter().enumerate() {
                // A piece of a bend cut by a node pays its share of the whole bend's
                // penalty (the slowing happens once, not once per piece).
                let whole = bend_angle_deg(graph, &next, &prev, e, k);
                let share = f64::from(c.angle_deg) / whole.max(1e-9);
                let at_m = f64::from(c.offset_m);
                // As for stops: a bend soon after the road's start (an intersection) is
                // met at the speed regained since, not at the limit.
                let met_mps = v.min(reachable_mps(driver, run_to_tail_m + at_m));
                let p = table.corner(met_mps, f64::from(c.radius_m), whole.min(180.0));
                let corner_mps = bend_speed_mps(driver, v, f64::from(c.radius_m));
                let recovered = behind.map_or(1.0, |(prev_at_m, prev_mps)| {
                    recovery_share(driver, v, prev_mps, corner_mps, at_m - prev_at_m)
                });
                behind = Some((at_m, corner_mps));
                wh += p.energy_wh * share * recovered;
                time += p.time_s * share * recovered;
            }
            let control = graph.edge_end_control[i];
            if is_yield(control) {
                let p = table.yield_at(v);
                wh += p.energy_wh;
                time += p.time_s;
            }
            let stop = table.stop(v.min(approach_mps(graph, driver, &prev, e)));
            raw_wh.push(wh);
            rise_m.push(rise);
            edge_fixed_s.push(time as f32);
            edge_stop_wh.push(stop.energy_wh as f32);
            edge_stop_s.push(stop.time_s as f32);
        }
        // The height potential (module docs).
        let weight_per_m = vehicle.mass_kg * crate::powertrain::vehicle::GRAVITY_MPS2 / 3600.0;
        let mut alpha_min: f64 = 0.0;
        let mut alpha_max = f64::INFINITY;
        for (&wh, &rise) in raw_wh.iter().zip(&rise_m) {
            let g = weight_per_m * rise;
            if g < 0.0 {
                alpha_min = alpha_min.max(-wh / -g);
            } else if g > 0.0 {
                alpha_max = alpha_max.min(wh / g);
            }
        }
        let alpha = alpha_min.min(alpha_max).max(0.0);
        let mut clamped_edges = 0;
        let edge_fixed_wh = raw_wh
            .iter()
            .zip(&rise_m)
            .map(|(&wh, &rise)| {
                let reduced = wh - alpha * weight_per_m * rise;
                if reduced < 0.0 {
                    clamped_edges += 1;
                }
                reduced.max(0.0) as f32
            })
            .collect();

        let mut turn_wh = Vec::with_capacity(turns.len());
        let mut turn_s = Vec::with_capacity(turns.len());
        let mut change_wh = Vec::with_capacity(turns.len());
        let mut change_s = Vec::with_capacity(turns.len());
        for e in 0..n as u32 {
            let head = graph.edge_head[e as usize];
            for f in graph.out_edges(head) {
                let change = if graph.has_flag(e, edge_flags::FERRY)
                    || graph.has_flag(f, edge_flags::FERRY)
                {
                    Penalty::default()
                } else {
                    table.speed_change(edge_speed_mps(graph, e), edge_speed_mps(graph, f))
                };
                change_wh.push(change.energy_wh as f32);
                change_s.push(change.time_s as f32);
                let (angle, radius) = turns.turn(graph, e, f);
                let p = if graph.has_flag(e, edge_flags::FERRY)
                    || graph.has_flag(f, edge_flags::FERRY)
                {
                    Penalty::default()
                } else if is_uturn(graph, e, f) {
                    // Turning back on the same road: stop, then the tightest corner.
                    let v = edge_speed_mps(graph, e);
                    table
                        .stop(v)
                        .add(table.corner(YIELD_SPEED_MPS, MIN_TURN_RADIUS_M, 180.0))
                } else if angle.abs() < MIN_CORNER_ANGLE_DEG || turns.is_through(graph, e, f) {
                    Penalty::default()
                } else {
                    let v = edge_speed_mps(graph, e)
                        .min(edge_speed_mps(graph, f))
                        .min(approach_mps(graph, driver, &prev, e));
                    table.corner(v, radius, angle)
                };
                turn_wh.push(p.energy_wh as f32);
                turn_s.push(p.time_s as f32);
            }
        }
        let accessory_w = vehicle.accessory_w;
        let _ = matches!(vehicle.powertrain, Powertrain::Combustion(_));
        Ok(Self {
            table,
            edge_fixed_wh,
            edge_fixed_s,
            edge_stop_wh,
            edge_stop_s,
            turn_wh,
            turn_s,
            change_wh,
            change_s,
            potential_alpha: alpha,
            potential_wh_per_m: alpha * weight_per_m,
            clamped_edges,
            accessory_w,
        })
    }
}

/// Edges of the same road followed back when measuring the run-up to an edge's end.
const APPROACH_EDGES: usize = 3;

/// The fastest the car can be going at the end of edge `e` when it came out of the
/// intersection (or stop control) that began its road at rest or at a crawl: `√(a·run)`,
/// accelerating over half the run and braking over the other half at the driver's
/// mean acceleration (half the peak: the jerk-limited ramps take the rest). The run is
/// the edge and up to [`APPROACH_EDGES`] edges of the same road before it with no
/// control between. The look-up table prices a stop or corner from the road's limit;
/// on the short edges of a town the car never reaches it, and a stop there costs what
/// it costs from this speed.
fn approach_mps(graph: &RoadGraph, driver: &Driver, prev: &[u32], e: u32) -> f64 {
    reachable_mps(driver, approach_run_m(graph, prev, e))
}

/// Speed reachable over `run_m` by [`approach_mps`]'s rule.
fn reachable_mps(driver: &Driver, run_m: f64) -> f64 {
    (0.5 * driver.accel_peak_mps2 * run_m.max(0.0)).sqrt()
}

/// The run of [`approach_mps`]: edge `e` and the edges of its road before it.
fn approach_run_m(graph: &RoadGraph, prev: &[u32], e: u32) -> f64 {
    let mut run_m = f64::from(graph.edge_length_m[e as usize]);
    let mut at = e;
    for _ in 0..APPROACH_EDGES {
        let p = prev[at as usize];
        if p == NO_EDGE || graph.edge_end_control[p as usize] != StopControl::None {
            break;
        }
        run_m += f64::from(graph.edge_length_m[p as usize]);
        at = p;
    }
    run_m
}

/// Pieces of one bend on consecutive edges meet at the node within this.
const PIECE_JOIN_M: f32 = 1.0;

/// Whether curve `a` at the end of an edge and `b` at the start of its continuation are
/// two pieces of one bend (the build cuts a bend at the nodes it spans).
fn joins(a: &crate::graph::EdgeCurve, a_edge_m: f32, b: &crate::graph::EdgeCurve) -> bool {
    a.radius_m == b.radius_m
        && a.side == b.side
        && a.offset_m + a.arc_length_m / 2.0 >= a_edge_m - PIECE_JOIN_M
        && b.offset_m - b.arc_length_m / 2.0 <= PIECE_JOIN_M
}

/// The whole angle of the bend that curve `k` of `edge` is a piece of (its own angle when
/// it is a bend of its own), following the road through `next`/`prev`.
fn bend_angle_deg(g: &RoadGraph, next: &[u32], prev: &[u32], edge: u32, k: usize) -> f64 {
    let curves = g.edge_curves(edge);
    let mut total = f64::from(curves[k].angle_deg);
    // Forward while this is the edge's last curve and it joins the next edge's first.
    let (mut e, mut c) = (edge, curves[k]);
    for _ in 0..64 {
        if g.edge_curves(e).last() != Some(&c) {
            break;
        }
        let f = next[e as usize];
        let Some(&d) = (f != NO_EDGE).then(|| g.edge_curves(f).first()).flatten() else {
            break;
        };
        if !joins(&c, g.edge_length_m[e as usize], &d) {
            break;
        }
        total += f64::from(d.angle_deg);
        (e, c) = (f, d);
    }
    let (mut e, mut c) = (edge, curves[k]);
    for _ in 0..64 {
        if g.edge_curves(e).first() != Some(&c) {
            break;
        }
        let p = prev[e as usize];
        let Some(&d) = (p != NO_EDGE).then(|| g.edge_curves(p).last()).flatten() else {
            break;
        };
        if !joins(&d, g.edge_length_m[p as usize], &c) {
            break;
        }
        total += f64::from(d.angle_deg);
        (e, c) = (p, d);
    }
    total
}

/// What a [`ProfileWeighting`] minimises.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProfileCost {
    /// Wh (reduced by the potential).
    Energy,
    /// `per_wh · energy + per_s · time` (money).
    Money { per_wh: f64, per_s: f64 },
}

/// Energy (or money) weights of one profile under one signal policy.
pub struct ProfileWeighting<'a> {
    pub graph: &'a RoadGraph,
    pub turns: &'a TurnTable,
    pub profile: &'a EnergyProfile,
    pub policy: SignalPolicy,
    pub cost: ProfileCost,
}

impl ProfileWeighting<'_> {
    /// Energy and time of an edge (its end control weighted by the stop probability).
    pub fn edge_energy_time(&self, edge: u32) -> (f64, f64) {
        let e = edge as usize;
        let p = stop_probability(self.graph.edge_end_control[e], self.policy);
        let p_ = &self.profile;
        (
            f64::from(p_.edge_fixed_wh[e]) + p * f64::from(p_.edge_stop_wh[e]),
            f64::from(p_.edge_fixed_s[e]) + p * f64::from(p_.edge_stop_s[e]),
        )
    }

    /// Energy and time of a turn; a car that stopped at the end of `from` takes the corner
    /// from rest, so the slowing part is already paid.
    pub fn turn_energy_time(&self, from: u32, to: u32) -> (f64, f64) {
        let i = self.turns.index(self.graph, from, to);
        let p = stop_probability(self.graph.edge_end_control[from as usize], self.policy);
        let keep = if is_uturn(self.graph, from, to) {
            1.0
        } else {
            1.0 - p
        };
        let p_ = &self.profile;
        (
            keep * f64::from(p_.turn_wh[i]) + f64::from(p_.change_wh[i]),
            keep * f64::from(p_.turn_s[i]) + f64::from(p_.change_s[i]),
        )
    }

    fn combine(&self, (wh, s): (f64, f64)) -> f64 {
        match self.cost {
            ProfileCost::Energy => wh,
            ProfileCost::Money { per_wh, per_s } => per_wh * wh + per_s * s,
        }
    }
}

impl Weighting for ProfileWeighting<'_> {
    fn edge_cost(&self, edge: u32) -> f64 {
        self.combine(self.edge_energy_time(edge))
    }

    fn turn_cost(&self, from: u32, to: u32) -> Option<f64> {
        Some(self.combine(self.turn_energy_time(from, to)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::turns::turn_between;
    use crate::powertrain::presets;
    use crate::routing::testgraph::{TestRoad, build, edge, xy};
    use crate::synth::drivers;

    fn fresh() -> EnergyAccumulator {
        EnergyAccumulator::new(&presets::get("volt-2013").unwrap()).unwrap()
    }

    #[test]
    fn penalties_grow_with_speed_and_sharpness() {
        let driver = drivers::get("typical").unwrap();
        let t = PenaltyTable::build(&driver, &fresh()).unwrap();
        // A stop costs more the faster the road.
        let stops: Vec<f64> = [5.0, 10.0, 15.0, 25.0]
            .iter()
            .map(|&v| t.stop(v).energy_wh)
            .collect();
        assert!(stops.windows(2).all(|w| w[1] > w[0]), "{stops:?}");
        assert!(t.stop(13.9).time_s > STOP_DWELL_S);
        // A tight right angle at 50 km/h costs more than a wide one; a corner the driver
        // takes at the limit costs (almost) nothing.
        let tight = t.corner(13.9, 8.0, 90.0);
        let wide = t.corner(13.9, 200.0, 90.0);
        assert!(tight.energy_wh > wide.energy_wh && tight.time_s > wide.time_s);
        assert!(tight.energy_wh > 5.0, "{tight:?}");
        assert!(wide.time_s < 0.5, "{wide:?}");
        // Yields lie between nothing and a full stop.
        let y = t.yield_at(13.9);
        assert!(y.energy_wh > 0.0 && y.energy_wh < t.stop(13.9).energy_wh);
    }

    #[test]
    fn turn_table_agrees_with_geometry_turns() {
        let nodes = [
            xy(0.0, 0.0),
            xy(100.0, 0.0),
            xy(100.0, 100.0),
            xy(200.0, 30.0),
            xy(100.0, -100.0),
        ];
        let roads = [
            TestRoad::new(0, 1, 50.0),
            TestRoad::new(1, 2, 50.0).via(&[xy(103.0, 50.0)]),
            TestRoad::new(1, 3, 50.0),
            TestRoad::new(1, 4, 50.0),
        ];
        let g = build(&nodes, &roads);
        let turns = TurnTable::new(&g);
        let e01 = edge(&g, 0, 1);
        for f in g.out_edges(1) {
            let want = turn_between(g.edge_shape(e01), g.edge_shape(f));
            let (angle, radius) = turns.turn(&g, e01, f);
            assert!((angle - want.angle_deg).abs() < 0.01, "{angle} {want:?}");
            assert!((radius - want.radius_m).abs() < 0.01, "{radius} {want:?}");
        }
    }

    #[test]
    fn curvy_stop_dense_edges_weigh_more_than_straight_ones() {
        let nodes = [
            xy(0.0, 0.0),
            xy(1000.0, 0.0),
            xy(0.0, 500.0),
            xy(1000.0, 500.0),
        ];
        let zigzag: Vec<[f64; 2]> = (1..20)
            .map(|i| xy(f64::from(i) * 50.0, if i % 2 == 0 { 0.0 } else { 25.0 }))
            .collect();
        let roads = [
            TestRoad::new(0, 1, 50.0)
                .via(&zigzag)
                .stops(StopControl::Stop, StopControl::Stop),
            TestRoad::new(2, 3, 50.0),
        ];
        let mut g = build(&nodes, &roads);
        // The test graph has no curve detection: put the curves in by hand.
        let curvy = edge(&g, 0, 1);
        g.curves.clear();
        g.edge_curve_start = vec![0];
        for e in 0..g.num_edges() as u32 {
            if e == curvy {
                for i in 1..10 {
                    g.curves.push(crate::graph::EdgeCurve {
                        offset_m: 100.0 * i as f32,
                        arc_length_m: 20.0,
                        radius_m: 25.0,
                        angle_deg: 60.0,
                        side: crate::graph::Side::Left,
                    });
                }
            }
            g.edge_curve_start.push(g.curves.len() as u32);
        }
        let turns = TurnTable::new(&g);
        let profile = EnergyProfile::build(
            &g,
            &turns,
            &presets::get("volt-2013").unwrap(),
            &drivers::get("typical").unwrap(),
        )
        .unwrap();
        assert_eq!(profile.clamped_edges, 0);
        assert_eq!(profile.potential_alpha, 0.0);
        let w = ProfileWeighting {
            graph: &g,
            turns: &turns,
            profile: &profile,
            policy: SignalPolicy::default(),
            cost: ProfileCost::Energy,
        };
        let straight = edge(&g, 2, 3);
        let per_m = |e: u32| w.edge_cost(e) / f64::from(g.edge_length_m[e as usize]);
        assert!(
            per_m(curvy) > 1.3 * per_m(straight),
            "{} {}",
            per_m(curvy),
            per_m(straight)
        );
        let (_, t_curvy) = w.edge_energy_time(curvy);
        assert!(t_curvy > f64::from(g.edge_duration_s[curvy as usize]));
    }
}
