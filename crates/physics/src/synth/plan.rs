//! From a road and a driver to a speed plan: a list of analytic pieces, each of constant
//! jerk, that starts and ends as the road asks, never exceeds a speed limit or a corner
//! speed, and covers exactly the road's length.
//!
//! The planner works in distance. The road becomes a chain of *nodes*, each a stretch
//! (possibly of zero length) with a speed ceiling: speed-limit zones, corner spans at
//! their cornering speed, and zero-length nodes for stops (ceiling 0) and for the start
//! and end. Every node is held at one speed `u`; a change of speed between neighbours is
//! one hill-model ramp (jerk up, constant peak, jerk down) that lies wholly inside the
//! faster node — acceleration after leaving the slower one, deceleration before entering
//! it. So a 9-region corner decelerates fully on the straight before the clothoid and
//! accelerates only after it (thesis Tables 3-9…3-11). A node too short to hold both of
//! its ramps gets a lower `u`, found by bisection, so short stretches peak lower; lowering
//! one node can lengthen a neighbour's ramp, so the solve runs a worklist to a fixed point.

use super::SynthError;
use super::driver::{CornerModel, Driver};
use super::road::{Corner, Road};

/// One analytic piece of the speed plan: from time `t0_s` for `duration_s`, starting at
/// `s0_m` with speed `v0_mps` and acceleration `a0_mps2`, at constant `jerk_mps3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    pub t0_s: f64,
    pub duration_s: f64,
    pub s0_m: f64,
    pub v0_mps: f64,
    pub a0_mps2: f64,
    pub jerk_mps3: f64,
}

/// Position, speed and acceleration at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub s_m: f64,
    pub v_mps: f64,
    pub a_mps2: f64,
}

impl Piece {
    /// The state `tau_s` seconds into the piece.
    pub fn state_at(&self, tau_s: f64) -> State {
        let (a, j, t) = (self.a0_mps2, self.jerk_mps3, tau_s);
        State {
            s_m: self.s0_m + self.v0_mps * t + a * t * t / 2.0 + j * t * t * t / 6.0,
            // Rounding can leave −1e-15 at the end of a ramp to rest.
            v_mps: (self.v0_mps + a * t + j * t * t / 2.0).max(0.0),
            a_mps2: a + j * t,
        }
    }

    pub fn end(&self) -> State {
        self.state_at(self.duration_s)
    }

    pub fn is_cruise(&self) -> bool {
        self.a0_mps2 == 0.0 && self.jerk_mps3 == 0.0
    }
}

/// A corner laid out along the road. Curvature rises linearly over the entry clothoid
/// `[start_m, entry_end_m]`, holds at `curvature_per_m` over the arc and falls over the
/// exit clothoid `[exit_start_m, end_m]`. Each clothoid is `v_t·t_E` long, so at the
/// cornering speed the curvature rises at E_r = k / t_E in time, exactly as the thesis
/// has it; laid out in distance, it stays the same road whatever speed it is driven at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerPlan {
    /// Index into the road's `corners`.
    pub index: usize,
    pub curvature_per_m: f64,
    /// Cornering speed v_t: given, or from the driver's envelope, capped by the limit.
    pub target_speed_mps: f64,
    /// Whether v_t is below the speed limit, so that the driver slows for it.
    pub slows: bool,
    pub start_m: f64,
    pub entry_end_m: f64,
    pub exit_start_m: f64,
    pub end_m: f64,
}

impl CornerPlan {
    /// Curvature at `s_m` (0 outside the corner).
    pub fn curvature_at(&self, s_m: f64) -> f64 {
        if s_m <= self.start_m || s_m >= self.end_m {
            0.0
        } else if s_m < self.entry_end_m {
            self.curvature_per_m * (s_m - self.start_m) / (self.entry_end_m - self.start_m)
        } else if s_m <= self.exit_start_m {
            self.curvature_per_m
        } else {
            self.curvature_per_m * (self.end_m - s_m) / (self.end_m - self.exit_start_m)
        }
    }
}

/// A road stretch with one limit and one grade, placed along the road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedSegment {
    pub start_m: f64,
    pub end_m: f64,
    pub speed_limit_mps: f64,
    pub grade: f64,
}

/// Corners whose spans touch, merged: lets a forward scan skip straight road quickly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CurvedStretch {
    pub start_m: f64,
    pub end_m: f64,
    /// Range into `SpeedPlan::corners` (sorted by `start_m`).
    pub first: usize,
    pub last: usize,
}

/// The synthesized drive in analytic form.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedPlan {
    pub pieces: Vec<Piece>,
    /// Sorted by `start_m`.
    pub corners: Vec<CornerPlan>,
    pub segments: Vec<PlacedSegment>,
    pub length_m: f64,
    pub duration_s: f64,
    pub(crate) curved: Vec<CurvedStretch>,
}

/// One node of the distance chain (see the module comment).
#[derive(Debug, Clone, Copy)]
struct Node {
    length_m: f64,
    ceiling_mps: f64,
    dwell_s: f64,
    /// Steepest grade along the node and the sharpest curvature of a corner on it:
    /// what limits its acceleration ramp.
    grade: f64,
    curvature_per_m: f64,
    /// The highest lateral acceleration of those corners at their cornering speeds.
    corner_lat_mps2: f64,
}

/// What the vehicle can do, for a plan that keeps within it: the most acceleration its
/// powertrain gives at `v_mps` on `grade` while cornering at `lat_accel_mps2` (after road
/// load, the grade's pull and the cornering drag), in m/s²; negative where it cannot hold
/// the speed. Synthesis knows no powertrain; the powertrain's accumulator implements this.
pub trait AccelEnvelope {
    fn max_accel_mps2(&self, v_mps: f64, grade: f64, lat_accel_mps2: f64) -> f64;

    /// Highest speed up to `ceiling_mps` the vehicle holds through a bend of
    /// `curvature_per_m` on `grade` (never below [`MIN_HELD_SPEED_MPS`], or the ceiling
    /// when that is lower).
    fn max_held_speed_mps(&self, grade: f64, curvature_per_m: f64, ceiling_mps: f64) -> f64 {
        let holds = |v: f64| self.max_accel_mps2(v, grade, curvature_per_m * v * v) >= 0.0;
        if !ceiling_mps.is_finite() || holds(ceiling_mps) {
            return ceiling_mps;
        }
        let floor = MIN_HELD_SPEED_MPS.min(ceiling_mps);
        if !holds(floor) {
            return floor;
        }
        let (mut lo, mut hi) = (floor, ceiling_mps);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if holds(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The slowest a plan drives a climb or bend the vehicle cannot hold faster: the
/// powertrain's climb floor (what it cannot do at a walking pace is reported as over its
/// limits).
pub const MIN_HELD_SPEED_MPS: f64 = crate::powertrain::sim::MIN_CLIMB_SPEED_MPS;

/// No vehicle limit: the driver's own rates (the thesis's plans).
#[derive(Debug, Clone, Copy, Default)]
pub struct DriverOnly;

impl AccelEnvelope for DriverOnly {
    fn max_accel_mps2(&self, _v_mps: f64, _grade: f64, _lat_accel_mps2: f64) -> f64 {
        f64::INFINITY
    }
}

/// The share of the vehicle's reserve a ramp may use: the sampled drive's steps average
/// the acceleration over a step, so the exact limit would graze the envelope.
const ENVELOPE_SHARE: f64 = 0.97;
/// The gentlest acceleration ramp, only to keep the ramp finite: where the vehicle has
/// (almost) no reserve left at a node's speed the ramp grows too long for the node, and
/// the solve lowers the node's speed until it fits.
const MIN_RAMP_ACCEL_MPS2: f64 = 1e-3;

/// The acceleration rates of a plan: the driver's, capped per node by the vehicle.
struct Rates<'a> {
    driver: &'a Driver,
    envelope: &'a dyn AccelEnvelope,
}

impl Rates<'_> {
    /// Peak acceleration of the ramp up to `u_mps` inside `node`: the driver's, or less
    /// where the vehicle's reserve at `u_mps` (the ramp's fastest and so tightest point)
    /// on the node's grade is smaller.
    fn accel_peak_mps2(&self, node: &Node, u_mps: f64) -> f64 {
        let straight = self.envelope.max_accel_mps2(u_mps, node.grade, 0.0);
        // No reserve at all: the vehicle cannot even hold `u` (a climb beyond it, driven
        // at the walking-pace floor and reported as over its limits). Crawling up to the
        // floor would not make it feasible, only absurdly slow.
        if straight.is_nan() || straight <= 0.0 {
            return self.driver.accel_peak_mps2;
        }
        // In a bend the car runs at most at its cornering speed: the sharpest lateral
        // acceleration on the node is that of its corners at the lower of the two.
        let lat_mps2 = (node.curvature_per_m * u_mps * u_mps).min(node.corner_lat_mps2);
        let reserve = ENVELOPE_SHARE * self.envelope.max_accel_mps2(u_mps, node.grade, lat_mps2);
        self.driver
            .accel_peak_mps2
            .min(reserve.max(MIN_RAMP_ACCEL_MPS2))
    }
}

/// Time and distance of one hill-model ramp between two speeds.
#[derive(Debug, Clone, Copy)]
struct Ramp {
    jerk_time_s: f64,
    peak_time_s: f64,
    peak_mps2: f64,
}

impl Ramp {
    /// A ramp of speed change `dv_mps` ≥ 0: jerk to the peak, hold it, jerk back to 0.
    /// A change too small to reach the peak becomes a triangle of peak √(dv·j).
    fn new(dv_mps: f64, peak_mps2: f64, jerk_mps3: f64) -> Self {
        if dv_mps * jerk_mps3 <= peak_mps2 * peak_mps2 {
            let jerk_time_s = (dv_mps / jerk_mps3).sqrt();
            Self {
                jerk_time_s,
                peak_time_s: 0.0,
                peak_mps2: jerk_mps3 * jerk_time_s,
            }
        } else {
            Self {
                jerk_time_s: peak_mps2 / jerk_mps3,
                peak_time_s: dv_mps / peak_mps2 - peak_mps2 / jerk_mps3,
                peak_mps2,
            }
        }
    }

    fn duration_s(&self) -> f64 {
        2.0 * self.jerk_time_s + self.peak_time_s
    }
}

/// Distance of a ramp between `v_from` and `v_to`: the acceleration profile is symmetric,
/// so the mean speed is the mean of the two ends.
fn ramp_distance_m(v_from_mps: f64, v_to_mps: f64, peak_mps2: f64, jerk_mps3: f64) -> f64 {
    let ramp = Ramp::new((v_to_mps - v_from_mps).abs(), peak_mps2, jerk_mps3);
    (v_from_mps + v_to_mps) / 2.0 * ramp.duration_s()
}

/// Slack in metres when checking that ramps fit a node; far below anything that matters.
const FIT_SLACK_M: f64 = 1e-9;
/// A node this short held at rest is a rounding sliver, not road to cover.
const TINY_NODE_M: f64 = 1e-6;

/// Builds the speed plan of `road` as `driver` drives it.
pub fn plan(road: &Road, driver: &Driver) -> Result<SpeedPlan, SynthError> {
    plan_within(road, driver, &DriverOnly)
}

/// [`plan`] within what the vehicle can give (`envelope`): each climb and each bend is
/// driven no faster than the car holds there, and each acceleration ramp keeps within
/// the car's reserve at its top speed (on a climb, or at speed, it accelerates more
/// gently than the driver would and so takes longer; a node too short for it peaks
/// lower).
pub fn plan_within(
    road: &Road,
    driver: &Driver,
    envelope: &dyn AccelEnvelope,
) -> Result<SpeedPlan, SynthError> {
    road.validate()?;
    driver.validate()?;
    let segments = place_segments(road, envelope);
    let length_m = road.length_m();
    let corners = lay_out_corners(road, driver, &segments, envelope);
    let mut nodes = build_nodes(road, driver, &segments, &corners, length_m);
    mark_curvature(&mut nodes, &corners);
    let rates = Rates { driver, envelope };
    let speeds = solve_speeds(&nodes, &rates)?;
    let pieces = build_pieces(&nodes, &speeds, &rates)?;
    let duration_s = pieces.last().map_or(0.0, |p| p.t0_s + p.duration_s);
    let curved = merge_curved(&corners);
    Ok(SpeedPlan {
        pieces,
        corners,
        segments,
        length_m,
        duration_s,
        curved,
    })
}

/// The road's segments along it, each climb's limit lowered to the steady speed the
/// vehicle holds on it: a driver does not ask for more than the car has.
fn place_segments(road: &Road, envelope: &dyn AccelEnvelope) -> Vec<PlacedSegment> {
    let mut start_m = 0.0;
    road.segments
        .iter()
        .map(|segment| {
            let speed_limit_mps = if segment.grade > 0.0 {
                envelope.max_held_speed_mps(segment.grade, 0.0, segment.speed_limit_mps)
            } else {
                segment.speed_limit_mps
            };
            let placed = PlacedSegment {
                start_m,
                end_m: start_m + segment.length_m,
                speed_limit_mps,
                grade: segment.grade,
            };
            start_m = placed.end_m;
            placed
        })
        .collect()
}

/// The segment holding `s_m` (the later one at a boundary).
fn segment_at(segments: &[PlacedSegment], s_m: f64) -> &PlacedSegment {
    let index = segments.partition_point(|segment| segment.end_m <= s_m);
    &segments[index.min(segments.len() - 1)]
}

/// Cornering speed and the lengths of one clothoid and of the arc, for `corner` where the
/// limit is `limit_mps`.
fn corner_geometry(corner: &Corner, driver: &Driver, limit_mps: f64) -> (f64, f64, f64) {
    let k = corner.curvature_per_m();
    let wanted_mps = corner
        .speed_mps
        .unwrap_or_else(|| driver.envelope_speed_mps(k));
    let target_speed_mps = wanted_mps.min(limit_mps);
    let theta = corner.angle_rad();
    // Each clothoid of length l sweeps k·l/2; two of them sweep k·l. When that alone
    // exceeds the angle, the clothoids shorten to meet at the apex (no arc).
    let easement_m = (target_speed_mps * driver.easement_time_s).min(theta / k);
    let arc_m = theta / k - easement_m;
    (target_speed_mps, easement_m, arc_m)
}

/// Length of road `corner` occupies (clothoid, arc, clothoid) where the limit is
/// `limit_mps`.
pub fn corner_span_m(corner: &Corner, driver: &Driver, limit_mps: f64) -> f64 {
    let (_, easement_m, arc_m) = corner_geometry(corner, driver, limit_mps);
    arc_m + 2.0 * easement_m
}

/// The corners along the road, each at its cornering speed: the driver's (or the given
/// one), within the limit and within what the vehicle holds through the bend on its grade.
fn lay_out_corners(
    road: &Road,
    driver: &Driver,
    segments: &[PlacedSegment],
    envelope: &dyn AccelEnvelope,
) -> Vec<CornerPlan> {
    let mut corners: Vec<CornerPlan> = road
        .corners
        .iter()
        .enumerate()
        .map(|(index, corner)| {
            let segment = segment_at(segments, corner.at_m);
            let limit_mps = segment.speed_limit_mps;
            let held_mps =
                envelope.max_held_speed_mps(segment.grade, corner.curvature_per_m(), limit_mps);
            let (target_speed_mps, easement_m, arc_m) = corner_geometry(corner, driver, held_mps);
            let total_m = arc_m + 2.0 * easement_m;
            let start_m = corner.at_m - total_m / 2.0;
            CornerPlan {
                index,
                curvature_per_m: corner.curvature_per_m(),
                target_speed_mps,
                slows: target_speed_mps < limit_mps,
                start_m,
                entry_end_m: start_m + easement_m,
                exit_start_m: start_m + easement_m + arc_m,
                end_m: start_m + total_m,
            }
        })
        .collect();
    corners.sort_by(|a, b| a.start_m.total_cmp(&b.start_m));
    corners
}

fn merge_curved(corners: &[CornerPlan]) -> Vec<CurvedStretch> {
    let mut curved: Vec<CurvedStretch> = Vec::new();
    for (i, corner) in corners.iter().enumerate() {
        match curved.last_mut() {
            Some(last) if corner.start_m <= last.end_m => {
                last.end_m = last.end_m.max(corner.end_m);
                last.last = i + 1;
            }
            _ => curved.push(CurvedStretch {
                start_m: corner.start_m,
                end_m: corner.end_m,
                first: i,
                last: i + 1,
            }),
        }
    }
    curved
}

/// The distance chain: speed-limit stretches cut by corner spans, with zero-length nodes
/// for the start, the end, stops and corners whose ceiling span has no length.
fn build_nodes(
    road: &Road,
    driver: &Driver,
    segments: &[PlacedSegment],
    corners: &[CornerPlan],
    length_m: f64,
) -> Vec<Node> {
    // Where each slowing corner caps the speed: over the whole corner for the 9-region
    // model, over the arc only for the 7-region model (its clothoids overlap the ramps).
    let ceilings: Vec<(f64, f64, f64)> = corners
        .iter()
        .filter(|corner| corner.slows)
        .map(|corner| {
            let (from_m, to_m) = match driver.corner_model {
                CornerModel::NineRegion => (corner.start_m, corner.end_m),
                CornerModel::SevenRegion => (corner.entry_end_m, corner.exit_start_m),
            };
            (
                from_m.clamp(0.0, length_m),
                to_m.clamp(0.0, length_m),
                corner.target_speed_mps,
            )
        })
        .collect();
    // Point constraints: (at_m, ceiling, dwell).
    let first_limit = segments[0].speed_limit_mps;
    let last_limit = segments[segments.len() - 1].speed_limit_mps;
    let mut points: Vec<(f64, f64, f64)> = vec![
        (0.0, road.start_speed_mps.min(first_limit), 0.0),
        (length_m, road.end_speed_mps.min(last_limit), 0.0),
    ];
    points.extend(
        road.stops_at_m
            .iter()
            .map(|&at_m| (at_m, 0.0, road.stop_dwell_s)),
    );
    points.extend(
        ceilings
            .iter()
            .filter(|(from_m, to_m, _)| to_m <= from_m)
            .map(|&(from_m, _, speed)| (from_m, speed, 0.0)),
    );
    points.sort_by(|a, b| a.0.total_cmp(&b.0));

    let mut cuts: Vec<f64> = segments.iter().map(|segment| segment.start_m).collect();
    cuts.push(length_m);
    for &(from_m, to_m, _) in &ceilings {
        cuts.push(from_m);
        cuts.push(to_m);
    }
    cuts.extend(points.iter().map(|point| point.0));
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();

    let mut nodes: Vec<Node> = Vec::with_capacity(cuts.len() + points.len());
    let mut next_point = 0;
    let push_points_at = |nodes: &mut Vec<Node>, at_m: f64, next_point: &mut usize| {
        let mut merged: Option<Node> = None;
        while *next_point < points.len() && points[*next_point].0 <= at_m {
            let (_, ceiling_mps, dwell_s) = points[*next_point];
            let node = merged.get_or_insert(Node {
                length_m: 0.0,
                ceiling_mps,
                dwell_s: 0.0,
                grade: 0.0,
                curvature_per_m: 0.0,
                corner_lat_mps2: 0.0,
            });
            node.ceiling_mps = node.ceiling_mps.min(ceiling_mps);
            node.dwell_s = node.dwell_s.max(dwell_s);
            *next_point += 1;
        }
        nodes.extend(merged);
    };
    for cut in cuts.windows(2) {
        let (from_m, to_m) = (cut[0], cut[1]);
        push_points_at(&mut nodes, from_m, &mut next_point);
        let middle_m = (from_m + to_m) / 2.0;
        let segment = segment_at(segments, middle_m);
        let mut ceiling_mps = segment.speed_limit_mps;
        for &(c_from, c_to, speed) in &ceilings {
            if c_from <= middle_m && middle_m <= c_to {
                ceiling_mps = ceiling_mps.min(speed);
            }
        }
        match nodes.last_mut() {
            // Equal ceilings side by side are one stretch to the planner.
            Some(last) if last.length_m > 0.0 && last.ceiling_mps == ceiling_mps => {
                last.length_m += to_m - from_m;
                last.grade = last.grade.max(segment.grade);
            }
            _ => nodes.push(Node {
                length_m: to_m - from_m,
                ceiling_mps,
                dwell_s: 0.0,
                grade: segment.grade,
                curvature_per_m: 0.0,
                corner_lat_mps2: 0.0,
            }),
        }
    }
    push_points_at(&mut nodes, f64::INFINITY, &mut next_point);
    nodes
}

/// Gives each node the sharpest curvature of the corners overlapping it, and their
/// highest lateral acceleration at cornering speed.
fn mark_curvature(nodes: &mut [Node], corners: &[CornerPlan]) {
    let mut starts_m = Vec::with_capacity(nodes.len());
    let mut at_m = 0.0;
    for node in nodes.iter() {
        starts_m.push(at_m);
        at_m += node.length_m;
    }
    for corner in corners {
        // The first node ending after the corner starts, then on while nodes start before
        // it ends.
        let mut i = starts_m
            .partition_point(|&s| s <= corner.start_m)
            .saturating_sub(1);
        while i < nodes.len() && starts_m[i] < corner.end_m {
            if starts_m[i] + nodes[i].length_m > corner.start_m {
                let node = &mut nodes[i];
                node.curvature_per_m = node.curvature_per_m.max(corner.curvature_per_m);
                let lat_mps2 = corner.curvature_per_m * corner.target_speed_mps.powi(2);
                node.corner_lat_mps2 = node.corner_lat_mps2.max(lat_mps2);
            }
            i += 1;
        }
    }
}

/// Metres of ramps node `i` must hold if it runs at `u`, given its neighbours' speeds.
fn ramps_in_node_m(nodes: &[Node], speeds: &[f64], i: usize, u: f64, rates: &Rates<'_>) -> f64 {
    let driver = rates.driver;
    let mut needed_m = 0.0;
    if i > 0 && speeds[i - 1] < u {
        let peak = rates.accel_peak_mps2(&nodes[i], u);
        needed_m += ramp_distance_m(speeds[i - 1], u, peak, driver.jerk_mps3);
    }
    if i + 1 < speeds.len() && speeds[i + 1] < u {
        needed_m += ramp_distance_m(u, speeds[i + 1], driver.decel_peak_mps2, driver.jerk_mps3);
    }
    needed_m
}

fn solve_speeds(nodes: &[Node], rates: &Rates<'_>) -> Result<Vec<f64>, SynthError> {
    let mut speeds: Vec<f64> = nodes.iter().map(|node| node.ceiling_mps).collect();
    let n = nodes.len();
    let mut queued = vec![true; n];
    let mut worklist: Vec<usize> = (0..n).rev().collect();
    // Each node's speed only falls; the bound is generous against a pathological chain.
    let mut budget = 64 * n * n + 1024;
    while let Some(i) = worklist.pop() {
        queued[i] = false;
        budget = budget
            .checked_sub(1)
            .ok_or(SynthError::PlanDidNotConverge)?;
        let length_m = nodes[i].length_m;
        let u = speeds[i];
        if ramps_in_node_m(nodes, &speeds, i, u, rates) <= length_m + FIT_SLACK_M {
            continue;
        }
        // Largest speed whose ramps fit; at the slower neighbour's speed there are none
        // (or only the other one, which fitted when that neighbour was set).
        let mut low = [i.checked_sub(1), (i + 1 < n).then_some(i + 1)]
            .into_iter()
            .flatten()
            .map(|j| speeds[j])
            .fold(u, f64::min);
        let mut high = u;
        if ramps_in_node_m(nodes, &speeds, i, low, rates) > length_m + FIT_SLACK_M {
            low = 0.0;
        }
        for _ in 0..64 {
            let middle = (low + high) / 2.0;
            if ramps_in_node_m(nodes, &speeds, i, middle, rates) <= length_m {
                low = middle;
            } else {
                high = middle;
            }
            if high - low < 1e-10 {
                break;
            }
        }
        speeds[i] = low;
        for j in [i.wrapping_sub(1), i + 1] {
            if j < n && !queued[j] {
                queued[j] = true;
                worklist.push(j);
            }
        }
    }
    Ok(speeds)
}

/// Appends the pieces of one ramp from `v_from` to `v_to` (either direction).
fn push_ramp(
    pieces: &mut Vec<Piece>,
    clock: &mut State,
    t_s: &mut f64,
    v_to_mps: f64,
    peak_mps2: f64,
    jerk_mps3: f64,
) {
    let dv = v_to_mps - clock.v_mps;
    let sign = dv.signum();
    let ramp = Ramp::new(dv.abs(), peak_mps2, jerk_mps3);
    let phases = [
        (ramp.jerk_time_s, 0.0, sign * jerk_mps3),
        (ramp.peak_time_s, sign * ramp.peak_mps2, 0.0),
        (ramp.jerk_time_s, sign * ramp.peak_mps2, -sign * jerk_mps3),
    ];
    for (duration_s, a0_mps2, jerk) in phases {
        push_piece(pieces, clock, t_s, duration_s, a0_mps2, jerk);
    }
    // Land exactly on the target so rounding does not accumulate along the road.
    clock.v_mps = v_to_mps;
    clock.a_mps2 = 0.0;
}

fn push_piece(
    pieces: &mut Vec<Piece>,
    clock: &mut State,
    t_s: &mut f64,
    duration_s: f64,
    a0_mps2: f64,
    jerk_mps3: f64,
) {
    if duration_s <= 0.0 {
        return;
    }
    let piece = Piece {
        t0_s: *t_s,
        duration_s,
        s0_m: clock.s_m,
        v0_mps: clock.v_mps,
        a0_mps2,
        jerk_mps3,
    };
    *clock = piece.end();
    *t_s += duration_s;
    pieces.push(piece);
}

fn build_pieces(
    nodes: &[Node],
    speeds: &[f64],
    rates: &Rates<'_>,
) -> Result<Vec<Piece>, SynthError> {
    let driver = rates.driver;
    let mut pieces = Vec::with_capacity(nodes.len() * 4);
    let mut clock = State {
        s_m: 0.0,
        v_mps: speeds[0],
        a_mps2: 0.0,
    };
    let mut t_s = 0.0;
    let mut node_start_m = 0.0;
    for (i, node) in nodes.iter().enumerate() {
        let u = speeds[i];
        // Pin each node's start to its true position, so the plan ends exactly at the
        // road's length whatever rounding the ramps carry.
        clock.s_m = node_start_m;
        let mut ramps_m = 0.0;
        if i > 0 && speeds[i - 1] < u {
            let peak = rates.accel_peak_mps2(node, u);
            ramps_m += ramp_distance_m(speeds[i - 1], u, peak, driver.jerk_mps3);
            push_ramp(&mut pieces, &mut clock, &mut t_s, u, peak, driver.jerk_mps3);
        }
        let decel_m = match speeds.get(i + 1) {
            Some(&next) if next < u => {
                ramp_distance_m(u, next, driver.decel_peak_mps2, driver.jerk_mps3)
            }
            _ => 0.0,
        };
        ramps_m += decel_m;
        let cruise_m = node.length_m - ramps_m;
        if cruise_m > 0.0 {
            if u > 0.0 {
                push_piece(&mut pieces, &mut clock, &mut t_s, cruise_m / u, 0.0, 0.0);
            } else if cruise_m > TINY_NODE_M {
                return Err(SynthError::PlanDidNotConverge);
            }
            // A sliver left between two stops by rounding is skipped; the next node's
            // start is pinned to its true position anyway.
        }
        if decel_m > 0.0 {
            push_ramp(
                &mut pieces,
                &mut clock,
                &mut t_s,
                speeds[i + 1],
                driver.decel_peak_mps2,
                driver.jerk_mps3,
            );
        }
        if node.dwell_s > 0.0 && u == 0.0 {
            push_piece(&mut pieces, &mut clock, &mut t_s, node.dwell_s, 0.0, 0.0);
        }
        node_start_m += node.length_m;
    }
    Ok(pieces)
}

impl SpeedPlan {
    /// Curvature at `s_m`: the sharpest of the corners there.
    pub fn curvature_at(&self, s_m: f64) -> f64 {
        let stretch = self.curved.partition_point(|c| c.end_m < s_m);
        match self.curved.get(stretch) {
            Some(c) if c.start_m <= s_m => self.corners[c.first..c.last]
                .iter()
                .map(|corner| corner.curvature_at(s_m))
                .fold(0.0, f64::max),
            _ => 0.0,
        }
    }

    pub fn grade_at(&self, s_m: f64) -> f64 {
        segment_at(&self.segments, s_m).grade
    }

    /// The state at time `t_s` (clamped to the plan).
    pub fn state_at_time(&self, t_s: f64) -> State {
        let index = self.pieces.partition_point(|p| p.t0_s + p.duration_s < t_s);
        match self.pieces.get(index).or(self.pieces.last()) {
            Some(piece) => piece.state_at((t_s - piece.t0_s).clamp(0.0, piece.duration_s)),
            None => State {
                s_m: 0.0,
                v_mps: 0.0,
                a_mps2: 0.0,
            },
        }
    }

    /// When the plan first reaches `s_m` (bisection inside the piece: s(t) is monotone).
    pub fn time_at_distance(&self, s_m: f64) -> f64 {
        let index = self.pieces.partition_point(|p| p.end().s_m < s_m);
        let Some(piece) = self.pieces.get(index) else {
            return self.duration_s;
        };
        let (mut low, mut high) = (0.0, piece.duration_s);
        for _ in 0..60 {
            let middle = (low + high) / 2.0;
            if piece.state_at(middle).s_m < s_m {
                low = middle;
            } else {
                high = middle;
            }
        }
        piece.t0_s + high
    }

    /// Speed where the plan passes `s_m`.
    pub fn speed_at_distance(&self, s_m: f64) -> f64 {
        self.state_at_time(self.time_at_distance(s_m)).v_mps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::drivers;

    fn typical() -> Driver {
        drivers::get("typical").unwrap()
    }

    fn check_continuity(plan: &SpeedPlan) {
        for pair in plan.pieces.windows(2) {
            let end = pair[0].end();
            let next = pair[1];
            assert!(
                (end.v_mps - next.v0_mps).abs() < 1e-9,
                "speed jumps at {}",
                next.t0_s
            );
            assert!(
                (end.a_mps2 - next.a0_mps2).abs() < 1e-9,
                "acceleration steps at {}",
                next.t0_s
            );
            assert!(
                (end.s_m - next.s0_m).abs() < 1e-6,
                "distance jumps at {}",
                next.t0_s
            );
        }
    }

    #[test]
    fn table_3_5_baseline_takes_80_s_and_covers_the_road() {
        let road = Road::uniform(1094.4, 15.646, 0.0);
        let plan = plan(&road, &typical()).unwrap();
        check_continuity(&plan);
        let end = plan.pieces.last().unwrap().end();
        assert!((end.s_m - 1094.4).abs() < 1e-6, "{}", end.s_m);
        assert!(end.v_mps.abs() < 1e-9);
        assert!((plan.duration_s - 80.0).abs() < 1.0, "{}", plan.duration_s);
        let peak = plan.pieces.iter().map(|p| p.v0_mps).fold(0.0, f64::max);
        assert!((peak - 15.646).abs() < 1e-9);
    }

    #[test]
    fn short_stretch_peaks_lower_without_acceleration_steps() {
        let road = Road::uniform(60.0, 20.0, 0.0);
        let plan = plan(&road, &typical()).unwrap();
        check_continuity(&plan);
        let peak = plan
            .pieces
            .iter()
            .map(|p| p.end().v_mps)
            .fold(0.0, f64::max);
        assert!(peak < 20.0 && peak > 5.0, "peak {peak}");
        assert!((plan.pieces.last().unwrap().end().s_m - 60.0).abs() < 1e-6);
        for piece in &plan.pieces {
            for step in 0..=10 {
                let state = piece.state_at(piece.duration_s * step as f64 / 10.0);
                assert!(state.a_mps2.abs() <= 2.0 + 1e-9);
            }
        }
    }

    #[test]
    fn keeps_limits_stops_and_corner_speeds() {
        let mut road = Road::uniform(800.0, 20.0, 0.0);
        road.segments = vec![
            crate::synth::RoadSegment {
                length_m: 300.0,
                speed_limit_mps: 20.0,
                grade: 0.0,
            },
            crate::synth::RoadSegment {
                length_m: 500.0,
                speed_limit_mps: 12.0,
                grade: 0.0,
            },
        ];
        road.stops_at_m = vec![200.0];
        road.corners = vec![Corner {
            at_m: 600.0,
            radius_m: 15.0,
            angle_deg: 90.0,
            speed_mps: None,
        }];
        let plan = plan(&road, &typical()).unwrap();
        check_continuity(&plan);
        assert!(plan.speed_at_distance(200.0) < 1e-6);
        let corner = plan.corners[0];
        for step in 0..=20 {
            let s_m = corner.start_m + (corner.end_m - corner.start_m) * step as f64 / 20.0;
            assert!(plan.speed_at_distance(s_m) <= corner.target_speed_mps + 1e-6);
        }
        let dt = 0.05;
        let mut t = 0.0;
        while t < plan.duration_s {
            let state = plan.state_at_time(t);
            let limit = segment_at(&plan.segments, state.s_m).speed_limit_mps;
            assert!(
                state.v_mps <= limit + 1e-6,
                "{} m/s at {} m",
                state.v_mps,
                state.s_m
            );
            t += dt;
        }
        assert!((plan.pieces.last().unwrap().end().s_m - 800.0).abs() < 1e-6);
    }

    /// A toy vehicle: a reserve falling linearly with speed, less on a climb, and a
    /// cornering drag.
    struct Linear;

    impl AccelEnvelope for Linear {
        fn max_accel_mps2(&self, v_mps: f64, grade: f64, lat_accel_mps2: f64) -> f64 {
            1.2 - 0.05 * v_mps - 9.81 * grade - 0.1 * lat_accel_mps2
        }
    }

    #[test]
    fn ramps_keep_within_the_vehicle() {
        let mut road = Road::uniform(1200.0, 20.0, 0.05);
        road.stops_at_m = vec![400.0];
        road.corners = vec![Corner {
            at_m: 800.0,
            radius_m: 40.0,
            angle_deg: 90.0,
            speed_mps: None,
        }];
        let driver = typical();
        let free = plan(&road, &driver).unwrap();
        let held = plan_within(&road, &driver, &Linear).unwrap();
        check_continuity(&held);
        assert!((held.pieces.last().unwrap().end().s_m - 1200.0).abs() < 1e-6);
        assert!(held.duration_s > free.duration_s);
        let mut worst = f64::INFINITY;
        for piece in &held.pieces {
            for step in 0..=20 {
                let state = piece.state_at(piece.duration_s * step as f64 / 20.0);
                if state.a_mps2 > 1e-9 {
                    let lat = held.curvature_at(state.s_m) * state.v_mps * state.v_mps;
                    let reserve = Linear.max_accel_mps2(state.v_mps, 0.05, lat);
                    worst = worst.min(reserve - state.a_mps2);
                }
            }
        }
        assert!(worst >= -1e-9, "a ramp exceeds the reserve by {}", -worst);
        // 5 % leaves 0.71 m/s² at rest and none at 14.3 m/s: the corner is driven no
        // faster than the car holds there, the road below it.
        let corner = held.corners[0];
        assert!(
            corner.target_speed_mps < 14.3,
            "{}",
            corner.target_speed_mps
        );
        assert!(held.speed_at_distance(1100.0) < 14.3);
        // Without a vehicle the plan is the thesis's.
        assert_eq!(plan_within(&road, &driver, &DriverOnly).unwrap(), free);
    }

    #[test]
    fn a_climb_beyond_the_car_is_driven_at_the_drivers_rate() {
        // No reserve at all anywhere: ramps at the driver's rate, not a crawl.
        struct Nothing;
        impl AccelEnvelope for Nothing {
            fn max_accel_mps2(&self, _: f64, _: f64, _: f64) -> f64 {
                -1.0
            }
        }
        let road = Road::uniform(300.0, 10.0, 0.0);
        let driver = typical();
        let held = plan_within(&road, &driver, &Nothing).unwrap();
        let corner_free = plan(&road, &driver).unwrap();
        assert_eq!(held.duration_s, corner_free.duration_s);
    }

    #[test]
    fn stops_dwell_at_rest() {
        let mut road = Road::uniform(500.0, 15.0, 0.0);
        road.stops_at_m = vec![250.0];
        let without = plan(&road, &typical()).unwrap().duration_s;
        road.stop_dwell_s = 3.0;
        let with = plan(&road, &typical()).unwrap().duration_s;
        assert!((with - without - 3.0).abs() < 1e-9);
    }

    #[test]
    fn nine_region_corner_follows_table_3_11() {
        let mut road = Road::uniform(1094.4, 15.646, 0.0);
        road.corners = vec![Corner {
            at_m: 547.2,
            radius_m: 15.0,
            angle_deg: 90.0,
            speed_mps: Some(6.706),
        }];
        let driver = typical();
        let plan = plan(&road, &driver).unwrap();
        let corner = plan.corners[0];
        // Regions 4–6 at v_t: t_E, (θ − v_t·E_r·t_E²)/(v_t·k), t_E.
        let t_in = plan.time_at_distance(corner.start_m);
        let t_out = plan.time_at_distance(corner.end_m);
        let k = 1.0 / 15.0;
        let arc_s = (std::f64::consts::FRAC_PI_2 - 6.706 * k * 2.0) / (6.706 * k);
        assert!(
            (t_out - t_in - (2.0 + arc_s + 2.0)).abs() < 1e-6,
            "{}",
            t_out - t_in
        );
        // Regions 1–3 end exactly at the clothoid: already at v_t with zero acceleration.
        let entry = plan.state_at_time(t_in);
        assert!((entry.v_mps - 6.706).abs() < 1e-6 && entry.a_mps2.abs() < 1e-9);
        let before = plan.state_at_time(t_in - 1.0);
        assert!(before.v_mps > 6.706 + 0.1);
    }

    mod random_roads {
        use super::*;
        use crate::synth::RoadSegment;
        use proptest::prelude::*;

        fn road_strategy() -> impl Strategy<Value = Road> {
            let segments =
                prop::collection::vec((1.0..800.0f64, 2.0..35.0f64, -0.08..0.08f64), 1..6);
            let corners = prop::collection::vec(
                (
                    0.0..1.0f64,
                    3.0..2000.0f64,
                    1.0..180.0f64,
                    prop::option::of(1.0..30.0f64),
                ),
                0..8,
            );
            let stops = prop::collection::vec(0.0..1.0f64, 0..4);
            (
                segments,
                corners,
                stops,
                0.0..5.0f64,
                0.0..20.0f64,
                0.0..20.0f64,
            )
                .prop_map(|(segments, corners, stops, dwell, start, end)| {
                    let segments: Vec<RoadSegment> = segments
                        .into_iter()
                        .map(|(length_m, speed_limit_mps, grade)| RoadSegment {
                            length_m,
                            speed_limit_mps,
                            grade,
                        })
                        .collect();
                    let length_m: f64 = segments.iter().map(|s| s.length_m).sum();
                    Road {
                        segments,
                        corners: corners
                            .into_iter()
                            .map(|(at, radius_m, angle_deg, speed_mps)| Corner {
                                at_m: at * length_m,
                                radius_m,
                                angle_deg,
                                speed_mps,
                            })
                            .collect(),
                        stops_at_m: stops.into_iter().map(|at| at * length_m).collect(),
                        stop_dwell_s: dwell,
                        start_speed_mps: start,
                        end_speed_mps: end,
                    }
                })
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(200))]
            /// Any valid road plans: the road is covered exactly, speed and acceleration are
            /// continuous, limits, corner speeds and stops are kept, peaks are respected.
            #[test]
            fn any_road_plans_within_its_limits(road in road_strategy(), preset in 0usize..4) {
                let driver = drivers::get(drivers::names()[preset]).unwrap();
                let plan = plan(&road, &driver).unwrap();
                check_continuity(&plan);
                let end = plan.pieces.last().map_or(0.0, |p| p.end().s_m);
                prop_assert!((end - road.length_m()).abs() < 1e-6, "ends at {end}");
                for &stop_m in &road.stops_at_m {
                    prop_assert!(plan.speed_at_distance(stop_m) < 1e-6);
                }
                for piece in &plan.pieces {
                    for k in 0..=4 {
                        let state = piece.state_at(piece.duration_s * f64::from(k) / 4.0);
                        let limit = segment_at(&plan.segments, state.s_m).speed_limit_mps;
                        let limit_before = segment_at(&plan.segments, (state.s_m - 1e-6).max(0.0))
                            .speed_limit_mps;
                        prop_assert!(state.v_mps <= limit.max(limit_before) + 1e-6);
                        prop_assert!(state.a_mps2 <= driver.accel_peak_mps2 + 1e-9);
                        prop_assert!(state.a_mps2 >= -driver.decel_peak_mps2 - 1e-9);
                    }
                }
                let corner_ceiling = |corner: &CornerPlan| match driver.corner_model {
                    CornerModel::NineRegion => (corner.start_m, corner.end_m),
                    CornerModel::SevenRegion => (corner.entry_end_m, corner.exit_start_m),
                };
                for corner in plan.corners.iter().filter(|c| c.slows) {
                    let (from_m, to_m) = corner_ceiling(corner);
                    let (from_m, to_m) = (from_m.max(0.0), to_m.min(road.length_m()));
                    for k in 0..=8 {
                        let s_m = from_m + (to_m - from_m) * f64::from(k) / 8.0;
                        let v = plan.speed_at_distance(s_m);
                        prop_assert!(v <= corner.target_speed_mps + 1e-6, "{v} at {s_m}");
                    }
                }
                let trace = plan.sample(0.5);
                prop_assert!(trace.trace.validate().is_ok());
            }
        }
    }
}
