//! Turn-by-turn steps of a routed leg, shaped as OSRM's `RouteStep`s: a maneuver where
//! something happens (a turn, a new road name, a ramp, a fork, the end of a road, a
//! roundabout and its exit, a ferry), none where the road merely goes on.
//!
//! Each step's distance is the road driven from its maneuver to the next; its duration
//! and energy are the synthesized drive's clock and energy between those two points
//! ([`EdgeMark`]s at edge ends), so the steps of a leg add up to the leg.
//!
//! Maneuver types and modifiers follow OSRM's guidance rules in a reduced form (see
//! docs/navigation.md): the modifier comes from the turn angle with OSRM's bands (straight
//! within ±20°, slight to 40°, a plain turn to 120°, sharp beyond), the type from the road
//! classes, names and the other roads at the node.

use serde::Serialize;

use super::score::cut_shape;
use super::search::EdgePath;
use super::types::{EdgeMark, SnappedWaypoint};
use crate::geometry::geodesy::{bearing_deg, haversine_m};
use crate::geometry::representative::{RoadKind, representative_bearing_deg};
use crate::graph::{NO_EDGE, RoadClass, RoadGraph, edge_flags};
use collapse::Draft;

mod collapse;

/// How far from a node the bearing of a road is measured.
const BEARING_LOOK_M: f64 = 10.0;
/// A roundabout whose ring has a larger radius is announced as a `rotary` (OSRM's
/// threshold).
const ROTARY_MIN_RADIUS_M: f64 = 15.0;
/// A name held for a shorter stretch than this is not announced (OSRM's
/// NAME_SEGMENT_CUTOFF_LENGTH: "a bit larger than 100 to avoid oscillation").
const NAME_SEGMENT_CUTOFF_M: f64 = 105.0;
/// OSRM's NARROW_TURN_ANGLE: within it of straight a turn is narrow; the two roads of an
/// end of road lie within it of 90°.
const NARROW_TURN_DEG: f64 = 35.0;
/// Two roads at a node this far apart in bearing lie straight across (OSRM: 180° less
/// its FUZZY_ANGLE_DIFFERENCE of 25°, osrm-backend 5.2x).
const THROUGH_STREET_MIN_DEG: f64 = 180.0 - FUZZY_DEG;
/// A narrow obvious turn onto a through street reads `straight` when the road goes on
/// at least this far (OSRM: twice its MAX_COLLAPSE_DISTANCE of 30 m).
const OBVIOUS_STRAIGHT_MIN_M: f64 = 60.0;
/// A last step shorter than this before the arrival is folded into the one before; a
/// leg's first or last edge driven for less than this is no road of its own (OSRM's
/// `trimShortSegments`: a waypoint on a node starts or ends on the road beyond it).
const MIN_LAST_STEP_M: f64 = 1.0;
/// A destination this close to its snapped point has no side.
const ARRIVE_SIDE_MIN_M: f64 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ManeuverType {
    #[serde(rename = "depart")]
    Depart,
    #[serde(rename = "arrive")]
    Arrive,
    #[serde(rename = "turn")]
    Turn,
    #[serde(rename = "new name")]
    NewName,
    #[serde(rename = "continue")]
    Continue,
    #[serde(rename = "merge")]
    Merge,
    #[serde(rename = "on ramp")]
    OnRamp,
    #[serde(rename = "off ramp")]
    OffRamp,
    #[serde(rename = "fork")]
    Fork,
    #[serde(rename = "end of road")]
    EndOfRoad,
    #[serde(rename = "roundabout")]
    Roundabout,
    #[serde(rename = "rotary")]
    Rotary,
    #[serde(rename = "exit roundabout")]
    ExitRoundabout,
    #[serde(rename = "exit rotary")]
    ExitRotary,
    /// A small ring taken as a turn at an intersection.
    #[serde(rename = "roundabout turn")]
    RoundaboutTurn,
    #[serde(rename = "notification")]
    Notification,
}

impl ManeuverType {
    /// Entering a ring: the step that carries the exit number.
    pub fn enters_ring(self) -> bool {
        matches!(
            self,
            ManeuverType::Roundabout | ManeuverType::Rotary | ManeuverType::RoundaboutTurn
        )
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ManeuverType::Depart => "depart",
            ManeuverType::Arrive => "arrive",
            ManeuverType::Turn => "turn",
            ManeuverType::NewName => "new name",
            ManeuverType::Continue => "continue",
            ManeuverType::Merge => "merge",
            ManeuverType::OnRamp => "on ramp",
            ManeuverType::OffRamp => "off ramp",
            ManeuverType::Fork => "fork",
            ManeuverType::EndOfRoad => "end of road",
            ManeuverType::Roundabout => "roundabout",
            ManeuverType::Rotary => "rotary",
            ManeuverType::ExitRoundabout => "exit roundabout",
            ManeuverType::ExitRotary => "exit rotary",
            ManeuverType::RoundaboutTurn => "roundabout turn",
            ManeuverType::Notification => "notification",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Modifier {
    #[serde(rename = "uturn")]
    Uturn,
    #[serde(rename = "sharp right")]
    SharpRight,
    #[serde(rename = "right")]
    Right,
    #[serde(rename = "slight right")]
    SlightRight,
    #[serde(rename = "straight")]
    Straight,
    #[serde(rename = "slight left")]
    SlightLeft,
    #[serde(rename = "left")]
    Left,
    #[serde(rename = "sharp left")]
    SharpLeft,
}

impl Modifier {
    /// OSRM's bands on the signed deviation from straight on (+ left, − right).
    pub fn from_deviation(deviation_deg: f64) -> Modifier {
        let d = deviation_deg;
        match d.abs() {
            a if a <= 20.0 => Modifier::Straight,
            a if a <= 40.0 && d > 0.0 => Modifier::SlightLeft,
            a if a <= 40.0 => Modifier::SlightRight,
            a if a <= 120.0 && d > 0.0 => Modifier::Left,
            a if a <= 120.0 => Modifier::Right,
            a if a < 179.0 && d > 0.0 => Modifier::SharpLeft,
            a if a < 179.0 => Modifier::SharpRight,
            _ => Modifier::Uturn,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Modifier::Uturn => "uturn",
            Modifier::SharpRight => "sharp right",
            Modifier::Right => "right",
            Modifier::SlightRight => "slight right",
            Modifier::Straight => "straight",
            Modifier::SlightLeft => "slight left",
            Modifier::Left => "left",
            Modifier::SharpLeft => "sharp left",
        }
    }

    /// The `turn:lanes` indication for this modifier.
    fn lane_indication(self) -> &'static str {
        match self {
            Modifier::Uturn => "reverse",
            Modifier::SharpRight => "sharp_right",
            Modifier::Right => "right",
            Modifier::SlightRight => "slight_right",
            Modifier::Straight => "through",
            Modifier::SlightLeft => "slight_left",
            Modifier::Left => "left",
            Modifier::SharpLeft => "sharp_left",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Maneuver {
    pub location: [f64; 2],
    /// Degrees clockwise from north, travel direction just before / after the maneuver.
    pub bearing_before: f64,
    pub bearing_after: f64,
    pub kind: ManeuverType,
    pub modifier: Option<Modifier>,
    /// The exit taken, for roundabouts and rotaries (1 = the first).
    pub exit: Option<u32>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Lane {
    pub indications: Vec<String>,
    /// Whether the lane leads where the route goes.
    pub valid: bool,
}

/// A node the step passes, with every road there.
#[derive(Debug, Clone, PartialEq)]
pub struct Intersection {
    pub location: [f64; 2],
    /// Bearings of the roads at the node, ascending, whole degrees.
    pub bearings: Vec<u16>,
    /// Whether the road of the same index may be entered from the arriving road.
    pub entry: Vec<bool>,
    /// Index of the road the route arrives on (none at a departure).
    pub in_road: Option<usize>,
    /// Index of the road the route leaves on (none at an arrival).
    pub out_road: Option<usize>,
    /// Lanes of the arriving road where `turn:lanes` is tagged, left to right.
    pub lanes: Vec<Lane>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RouteStep {
    pub distance_m: f64,
    pub duration_s: f64,
    pub energy_wh: f64,
    pub geometry: Vec<[f64; 2]>,
    pub name: String,
    pub reference: String,
    pub destinations: String,
    pub exits: String,
    /// A ferry crossing rather than a drive.
    pub ferry: bool,
    pub maneuver: Maneuver,
    pub intersections: Vec<Intersection>,
}

fn bearing_u16(b: f64) -> u16 {
    (b.round() as i64).rem_euclid(360) as u16
}

/// The point `distance_m` along `points` (metres, haversine), or the last point.
fn along_m(points: &[[f64; 2]], distance_m: f64) -> [f64; 2] {
    let mut walked = 0.0;
    for w in points.windows(2) {
        let seg = haversine_m(w[0], w[1]);
        if walked + seg >= distance_m && seg > 0.0 {
            let t = (distance_m - walked) / seg;
            return [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
        }
        walked += seg;
    }
    points.last().copied().unwrap_or([0.0, 0.0])
}

/// Bearing of the start of a line, looking [`BEARING_LOOK_M`] ahead.
fn leaving_bearing(points: &[[f64; 2]]) -> f64 {
    match points.first() {
        Some(&p) => bearing_deg(p, along_m(points, BEARING_LOOK_M)),
        None => 0.0,
    }
}

/// Travel bearing at the end of a line.
fn arriving_bearing(points: &[[f64; 2]]) -> f64 {
    let back: Vec<[f64; 2]> = points.iter().rev().copied().collect();
    (leaving_bearing(&back) + 180.0).rem_euclid(360.0)
}

/// How OSRM's coordinate extractor treats edge `e`'s road.
fn road_kind(g: &RoadGraph, e: u32) -> RoadKind {
    let offset_factor = match g.edge_class[e as usize] {
        RoadClass::Motorway | RoadClass::MotorwayLink | RoadClass::Trunk | RoadClass::TrunkLink => {
            2.5
        }
        RoadClass::Primary | RoadClass::PrimaryLink => 1.5,
        _ => 1.0,
    };
    RoadKind {
        roundabout: is_roundabout(g, e),
        low_priority: is_low_priority(g.edge_class[e as usize]),
        offset_factor,
    }
}

/// Bearing away from `node` along the road of `line` (which starts at `node`), as OSRM
/// measures it: at a node joining two roads, the first shape point more than a metre
/// away; elsewhere the representative coordinate ([`representative_bearing_deg`]).
fn osrm_bearing(line: &[[f64; 2]], kind: RoadKind, roads_at_node: usize) -> f64 {
    if roads_at_node <= 2 {
        let origin = line.first().copied().unwrap_or([0.0, 0.0]);
        let close = line
            .iter()
            .copied()
            .find(|&p| haversine_m(origin, p) > 1.0)
            .or_else(|| line.last().copied())
            .unwrap_or(origin);
        return bearing_deg(origin, close);
    }
    representative_bearing_deg(line, kind)
}

/// Every road at `node` as (edge, bearing away from the node as OSRM measures it, whether
/// the edge leaves the node): the edges leaving it, and the one-way roads that only
/// arrive (their line walked back from the node). A two-way road counts once.
fn roads_with_bearings(g: &RoadGraph, node: u32) -> Vec<(u32, f64, bool)> {
    let mut lines: Vec<(u32, Vec<[f64; 2]>, bool)> = g
        .out_edges(node)
        .map(|o| (o, g.edge_shape(o).to_vec(), true))
        .collect();
    for &i in g.in_edges_of(node) {
        if g.edge_reverse[i as usize] == NO_EDGE {
            lines.push((i, g.edge_shape(i).iter().rev().copied().collect(), false));
        }
    }
    let count = lines.len();
    lines
        .into_iter()
        .map(|(e, line, out)| (e, osrm_bearing(&line, road_kind(g, e), count), out))
        .collect()
}

/// The turn from `from` into `to` (which leaves `from`'s head) as OSRM's guidance sees
/// it, in degrees off straight on, + left: from the bearings of the two roads' lines away
/// from the node.
fn osrm_deviation(g: &RoadGraph, from: u32, to: u32) -> f64 {
    let roads = roads_at(g, from).len() + 1;
    let back: Vec<[f64; 2]> = g.edge_shape(from).iter().rev().copied().collect();
    let uturn_bearing = osrm_bearing(&back, road_kind(g, from), roads);
    let out_bearing = osrm_bearing(g.edge_shape(to), road_kind(g, to), roads);
    // OSRM's angle: 180 straight on, below it to the right.
    let angle = (uturn_bearing - out_bearing).rem_euclid(360.0);
    angle - 180.0
}

fn is_roundabout(g: &RoadGraph, e: u32) -> bool {
    g.has_flag(e, edge_flags::ROUNDABOUT)
}

fn is_ferry(g: &RoadGraph, e: u32) -> bool {
    g.has_flag(e, edge_flags::FERRY)
}

fn is_link(class: RoadClass) -> bool {
    matches!(
        class,
        RoadClass::MotorwayLink
            | RoadClass::TrunkLink
            | RoadClass::PrimaryLink
            | RoadClass::SecondaryLink
            | RoadClass::TertiaryLink
    )
}

fn is_highway(class: RoadClass) -> bool {
    matches!(class, RoadClass::Motorway | RoadClass::Trunk)
}

/// The roads at the head of `arriving`, as an intersection (without lanes).
fn intersection_at(g: &RoadGraph, arriving: u32, leaving: Option<u32>) -> Intersection {
    let node = g.edge_head[arriving as usize];
    let back = g.edge_reverse[arriving as usize];
    // (bearing, entry, is the arriving road, is the leaving road)
    let mut roads: Vec<(u16, bool, bool, bool)> = Vec::new();
    for (e, bearing, leaves) in roads_with_bearings(g, node) {
        if leaves {
            let entry = (e != back || leaving == Some(e)) && g.turn_allowed(arriving, e);
            roads.push((bearing_u16(bearing), entry, e == back, leaving == Some(e)));
        } else {
            roads.push((bearing_u16(bearing), false, e == arriving, false));
        }
    }
    roads.sort_by_key(|r| (r.0, r.3));
    Intersection {
        location: g.node_lonlat[node as usize],
        bearings: roads.iter().map(|r| r.0).collect(),
        entry: roads.iter().map(|r| r.1).collect(),
        in_road: roads.iter().position(|r| r.2),
        out_road: roads.iter().position(|r| r.3),
        lanes: Vec::new(),
    }
}

/// Lanes of `arriving` (its `turn:lanes`), each marked valid when it leads `modifier`.
fn lanes_of(g: &RoadGraph, arriving: u32, modifier: Modifier) -> Vec<Lane> {
    let text = g.string(g.edge_label(arriving).turn_lanes);
    if text.is_empty() {
        return Vec::new();
    }
    let want = modifier.lane_indication();
    text.split('|')
        .map(|lane| {
            let indications: Vec<String> = lane
                .split(';')
                .map(|i| match i.trim() {
                    "" => "none".to_string(),
                    other => other.to_string(),
                })
                .collect();
            let valid = indications
                .iter()
                .any(|i| i == want || (i == "none" && modifier == Modifier::Straight));
            Lane { indications, valid }
        })
        .collect()
}

/// How a ring is announced, by OSRM's roundabout handler (`getRoundaboutType` in
/// osrm-backend's guidance/roundabout_handler.cpp), which frontends' instructions expect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RingKind {
    /// Not announced as a ring at all: tagging OSRM does not follow (a fork on the ring,
    /// a two-way ring, one never left) or an unnamed `junction=circular`. Its roads are
    /// driven as ordinary roads.
    Plain,
    Roundabout,
    /// A large ring with a name of its own (or a named `junction=circular`).
    Rotary,
    /// A small ring with at most four well-separated simple entries, or a single
    /// entry: announced as a turn (`roundabout turn`).
    RoundaboutTurn,
}

/// Most ring edges followed before a ring is given up as not closing.
const MAX_RING_EDGES: usize = 256;
/// Exits of a `roundabout turn` must differ in bearing by more than this (OSRM's
/// NARROW_TURN_ANGLE).
const RING_TURN_MIN_SEPARATION_DEG: f64 = 35.0;

/// Roads at `node` that are not ring roads, as (edge, leaving bearing); one per road
/// (a two-way road counts once).
fn roads_off_ring(g: &RoadGraph, node: u32) -> Vec<(u32, f64)> {
    roads_with_bearings(g, node)
        .into_iter()
        .filter(|&(e, _, _)| !is_roundabout(g, e))
        .map(|(e, b, _)| (e, b))
        .collect()
}

/// The kind of the ring `start` lies on (see [`RingKind`]).
fn ring_kind(g: &RoadGraph, start: u32, language: Option<&str>) -> RingKind {
    let circular = g.has_flag(start, edge_flags::CIRCULAR);
    let mut perimeter_m = 0.0;
    let mut ring_names: Vec<(String, String)> = Vec::new();
    let mut connected: Vec<(String, String)> = Vec::new();
    // Ring nodes with other roads, and each one's roads off the ring.
    let mut entries: Vec<Vec<(u32, f64)>> = Vec::new();
    let mut e = start;
    for _ in 0..MAX_RING_EDGES {
        let node = g.edge_tail[e as usize];
        let ring_in = g
            .in_edges_of(node)
            .iter()
            .filter(|&&i| is_roundabout(g, i))
            .count();
        let ring_out = g.out_edges(node).filter(|&o| is_roundabout(g, o)).count();
        if ring_in != 1 || ring_out != 1 || g.edge_reverse[e as usize] != NO_EDGE {
            return RingKind::Plain;
        }
        let off = roads_off_ring(g, node);
        for &(o, _) in &off {
            connected.push(names(g, o, language));
        }
        if !off.is_empty() {
            entries.push(off);
        }
        let here = names(g, e, language);
        if !here.0.is_empty()
            && ring_names
                .iter()
                .all(|n| requires_name_announced((&n.0, &n.1), (&here.0, &here.1)))
        {
            ring_names.push(here);
        }
        perimeter_m += f64::from(g.edge_length_m[e as usize]);
        let head = g.edge_head[e as usize];
        let Some(next) = g.out_edges(head).find(|&o| is_roundabout(g, o)) else {
            return RingKind::Plain;
        };
        if next == start {
            return ring_kind_of(
                circular,
                perimeter_m / std::f64::consts::TAU,
                &ring_names,
                &connected,
                &entries,
            );
        }
        e = next;
    }
    RingKind::Plain
}

fn ring_kind_of(
    circular: bool,
    radius_m: f64,
    ring_names: &[(String, String)],
    connected: &[(String, String)],
    entries: &[Vec<(u32, f64)>],
) -> RingKind {
    if entries.is_empty() {
        return RingKind::Plain;
    }
    if entries.len() == 1 && !circular {
        return RingKind::RoundaboutTurn;
    }
    let rotary = ring_names.len() == 1
        && (circular || (!connected.contains(&ring_names[0]) && radius_m > ROTARY_MIN_RADIUS_M));
    if rotary {
        return RingKind::Rotary;
    }
    if circular {
        return RingKind::Plain;
    }
    let simple = entries.len() <= 4 && entries.iter().all(|roads| roads.len() == 1);
    if simple && radius_m < ROTARY_MIN_RADIUS_M {
        let mut bearings: Vec<f64> = entries.iter().map(|roads| roads[0].1).collect();
        bearings.sort_by(f64::total_cmp);
        let n = bearings.len();
        // OSRM compares neighbours by their plain difference, the last with the first too.
        let distinct = (0..n)
            .all(|i| (bearings[(i + 1) % n] - bearings[i]).abs() > RING_TURN_MIN_SEPARATION_DEG);
        if distinct {
            return RingKind::RoundaboutTurn;
        }
    }
    RingKind::Roundabout
}

/// Whether going from the road named `from` onto the road named `to` (each `(name, ref)`)
/// is a change worth announcing: OSRM's `requiresNameAnnounced`
/// (util/guidance/name_announcements.hpp) without its street-suffix table and
/// pronunciations. A name that only gains or loses a ref, continues a prefix of the other,
/// or drops off while the ref stays is the same road to a driver.
pub fn requires_name_announced(from: (&str, &str), to: (&str, &str)) -> bool {
    let ((from_name, from_ref), (to_name, to_ref)) = (from, to);
    if from_name.is_empty() && from_ref.is_empty() && !(to_name.is_empty() && to_ref.is_empty()) {
        return true;
    }
    let names_are_empty = from_name.is_empty() && to_name.is_empty();
    let name_is_contained = from_name.starts_with(to_name) || to_name.starts_with(from_name);
    let names_are_equal = from_name == to_name || name_is_contained;
    let name_is_removed = !from_name.is_empty() && to_name.is_empty();
    let refs_are_empty = from_ref.is_empty() && to_ref.is_empty();
    let ref_is_contained = from_ref.is_empty()
        || to_ref.is_empty()
        || from_ref.contains(to_ref)
        || to_ref.contains(from_ref);
    let ref_is_removed = !from_ref.is_empty() && to_ref.is_empty();
    let obvious_change = (names_are_empty && refs_are_empty)
        || (names_are_equal && ref_is_contained)
        || (names_are_equal && refs_are_empty)
        || (ref_is_contained && name_is_removed)
        || (names_are_equal && ref_is_removed);
    let needs_announce =
        (from_name.is_empty() && !from_ref.is_empty() && !to_name.is_empty() && to_ref.is_empty())
            || (!from_name.is_empty()
                && from_ref.is_empty()
                && to_name.is_empty()
                && !to_ref.is_empty())
            || (names_are_empty && !ref_is_contained);
    !obvious_change || needs_announce
}

/// Whether a node on a roundabout offers an exit (an allowed road off the ring).
fn has_exit(g: &RoadGraph, arriving: u32) -> bool {
    let node = g.edge_head[arriving as usize];
    g.out_edges(node)
        .any(|o| !is_roundabout(g, o) && g.turn_allowed(arriving, o))
}

/// Name of an edge in `language` (or its `name`), and its ref.
fn names(g: &RoadGraph, e: u32, language: Option<&str>) -> (String, String) {
    let name = match language {
        Some(lang) => g.edge_name_in(e, lang),
        None => g.edge_name(e),
    };
    (name.to_string(), g.edge_ref(e).to_string())
}

/// OSRM's `destinations`: `"ref1, ref2: place1, place2"`.
fn destinations(g: &RoadGraph, e: u32) -> String {
    let label = g.edge_label(e);
    let list = |id| {
        g.string(id)
            .split(';')
            .map(str::trim)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (refs, places) = (list(label.destination_ref), list(label.destination));
    match (refs.is_empty(), places.is_empty()) {
        (true, _) => places,
        (false, true) => refs,
        (false, false) => format!("{refs}: {places}"),
    }
}

/// What happens going from `from` into `to` at their node, or `None` when nothing does.
fn classify(
    g: &RoadGraph,
    from: u32,
    to: u32,
    language: Option<&str>,
) -> Option<(ManeuverType, Option<Modifier>)> {
    let deviation = osrm_deviation(g, from, to);
    let modifier = Modifier::from_deviation(deviation);
    if to == g.edge_reverse[from as usize] {
        return Some((ManeuverType::Continue, Some(Modifier::Uturn)));
    }
    if is_ferry(g, from) != is_ferry(g, to) {
        // OSRM's notification is the obvious road's instruction on a change of mode (or a
        // node of two roads); a ferry taken off an intersection where it is not the obvious
        // way is a turn like any other (`assignTrivialTurns`).
        let node = g.edge_head[from as usize];
        if roads_with_bearings(g, node).len() > 2
            && obvious_road(g, from, &roads_around(g, from), language) != Some(to)
        {
            return Some((ManeuverType::Turn, Some(modifier)));
        }
        return Some((ManeuverType::Notification, Some(modifier)));
    }
    let ring = |e: u32| {
        if is_roundabout(g, e) {
            ring_kind(g, e, language)
        } else {
            RingKind::Plain
        }
    };
    // On and off a ring the direction is the turn's own: OSRM looks 2 m along the ring
    // road (`osrm_deviation`), so the ring's curve further on does not count.
    match (ring(from), ring(to)) {
        (RingKind::Plain, RingKind::Plain) => {
            if let Some(kind) = ring_crossed(g, from, to, language) {
                return Some((kind, Some(modifier)));
            }
        }
        (RingKind::Plain, kind) => {
            let kind = match kind {
                RingKind::Rotary => ManeuverType::Rotary,
                RingKind::RoundaboutTurn => ManeuverType::RoundaboutTurn,
                _ => ManeuverType::Roundabout,
            };
            return Some((kind, Some(modifier)));
        }
        (RingKind::RoundaboutTurn, RingKind::Plain) => return None,
        (kind, RingKind::Plain) => {
            let kind = if kind == RingKind::Rotary {
                ManeuverType::ExitRotary
            } else {
                ManeuverType::ExitRoundabout
            };
            return Some((kind, Some(modifier)));
        }
        _ => return None,
    }
    if let Some(instruction) = motorway_junction(g, from, to, language) {
        return instruction;
    }
    let (cf, ct) = (g.edge_class[from as usize], g.edge_class[to as usize]);
    let slight = if deviation >= 0.0 {
        Modifier::SlightLeft
    } else {
        Modifier::SlightRight
    };
    let ramp_modifier = if modifier == Modifier::Straight {
        slight
    } else {
        modifier
    };
    if is_highway(cf) && is_link(ct) {
        return Some((ManeuverType::OffRamp, Some(ramp_modifier)));
    }
    if !is_link(cf) && !is_highway(cf) && is_link(ct) && !is_link_of_minor_road(ct) {
        return Some((ManeuverType::OnRamp, Some(ramp_modifier)));
    }
    if is_link(cf) && is_highway(ct) {
        return Some((
            ManeuverType::Merge,
            Some(merge_side(g, from, to).unwrap_or(ramp_modifier)),
        ));
    }
    let node = g.edge_head[from as usize];
    let back = g.edge_reverse[from as usize];
    let options: Vec<(u32, f64)> = g
        .out_edges(node)
        .filter(|&o| o != back && g.turn_allowed(from, o))
        .map(|o| (o, osrm_deviation(g, from, o)))
        .collect();
    let here = names(g, from, language);
    let there = names(g, to, language);
    let announced = requires_name_announced((&here.0, &here.1), (&there.0, &there.1));
    // OSRM's `continue` needs both roads named (findBasicTurnType); unnamed to unnamed is a
    // `turn` when it is announced at all.
    let same_named_road = !announced && !here.0.is_empty() && !there.0.is_empty();
    // Only a node of two roads is no intersection. Where other roads meet, OSRM judges the
    // one road that may be taken like any other: roads that cannot be entered (one-way
    // streets arriving) can keep it from being obvious, and then it is announced.
    if options.len() <= 1 && roads_with_bearings(g, node).len() <= 2 {
        return announced.then(|| obvious_name_change(g, from, to, deviation, modifier, language));
    }
    if let Some(fork) = osrm_fork(g, from, to, language) {
        return fork.map(|m| (ManeuverType::Fork, Some(m)));
    }
    if !announced {
        // OSRM suppresses the obvious road (getInstructionForObvious on one name) and
        // announces any other, even straight on where no road is obvious.
        if obvious_road(g, from, &roads_around(g, from), language) == Some(to) {
            return None;
        }
        let kind = if same_named_road {
            ManeuverType::Continue
        } else {
            ManeuverType::Turn
        };
        let obvious = obvious_road(g, from, &roads_around(g, from), language);
        return Some((
            kind,
            Some(beside_the_obvious(g, from, to, obvious, modifier)),
        ));
    }
    let obvious = obvious_road(g, from, &roads_around(g, from), language);
    if obvious.is_none()
        && let Some(side) = end_of_road(g, from, to)
    {
        return Some((ManeuverType::EndOfRoad, Some(side)));
    }
    if obvious == Some(to) {
        return Some(obvious_name_change(
            g, from, to, deviation, modifier, language,
        ));
    }
    Some((
        ManeuverType::Turn,
        Some(beside_the_obvious(g, from, to, obvious, modifier)),
    ))
}

/// Where a road off the ring leaves from a node of a ring the route arrives at off the
/// ring (the ring may be entered there but is not), OSRM's roundabout handler announces
/// an `EnterAndExitRoundabout`, which osrm-routed writes as `exit roundabout` (`exit
/// rotary` on a rotary) with exit 1; `None` at a node no ring passes (a piece tagged as
/// a roundabout that is no ring does not count).
fn ring_crossed(g: &RoadGraph, from: u32, to: u32, language: Option<&str>) -> Option<ManeuverType> {
    if is_roundabout(g, from) || is_roundabout(g, to) {
        return None;
    }
    g.out_edges(g.edge_head[from as usize])
        .filter(|&o| is_roundabout(g, o) && g.turn_allowed(from, o))
        .find_map(|o| match ring_kind(g, o, language) {
            RingKind::Rotary => Some(ManeuverType::ExitRotary),
            RingKind::Plain => None,
            _ => Some(ManeuverType::ExitRoundabout),
        })
}

/// A turn instruction as the rules give it: `None` where nothing is announced.
type Instruction = Option<(ManeuverType, Option<Modifier>)>;

/// OSRM's motorway and trunk roads (`IsMotorwayClass`).
fn is_motorway_class(class: RoadClass) -> bool {
    is_highway(class)
}

/// OSRM's ramps (`IsRampClass`): the links of motorways and trunks. Inside its motorway
/// handler any link counts as one (`or_any_link`), except where it decides whether the
/// handler applies to a junction entered from a ramp.
fn is_ramp_class(class: RoadClass, or_any_link: bool) -> bool {
    matches!(class, RoadClass::MotorwayLink | RoadClass::TrunkLink)
        || (or_any_link && is_link(class))
}

/// OSRM's deviation limit for the roads of a motorway junction (its GROUP_ANGLE): every
/// road one may take lies within it of straight on (a merge or a split, not a crossing).
const MOTORWAY_JUNCTION_MAX_DEG: f64 = GROUP_DEG;
/// A road leaving a motorway more than this off straight is a plain `right` or `left`
/// off-ramp, not a `slight` one (OSRM: angles 145° and 215°).
const MOTORWAY_EXIT_SLIGHT_MAX_DEG: f64 = 35.0;
/// Merging from a ramp onto a road more than this off straight takes the direction of
/// the angle (OSRM: twice its NARROW_TURN_ANGLE).
const RAMP_MERGE_SLIGHT_MAX_DEG: f64 = 2.0 * NARROW_DEG;
/// OSRM's FUZZY_ANGLE_DIFFERENCE: within it of straight a fallback turn reads `straight`.
const FUZZY_DEG: f64 = 25.0;
/// OSRM's MAXIMAL_ALLOWED_NO_TURN_DEVIATION: the middle road of a three-way split this
/// close to straight on, on the same road, needs no word.
const NO_TURN_DEG: f64 = 3.0;

/// OSRM's `MotorwayHandler`: at a junction of motorways, trunks and their ramps only,
/// where every road one may take lies close to straight on, the instruction for `to`;
/// `None` where the junction is no such junction (the ordinary rules decide).
fn motorway_junction(
    g: &RoadGraph,
    from: u32,
    to: u32,
    language: Option<&str>,
) -> Option<Instruction> {
    let class = |e: u32| g.edge_class[e as usize];
    let from_motorway = is_motorway_class(class(from));
    if !from_motorway && !is_ramp_class(class(from), false) {
        return None;
    }
    let roads = roads_around(g, from);
    let mut has_motorway = false;
    for &(e, deviation, allowed) in &roads {
        if allowed && deviation.abs() > MOTORWAY_JUNCTION_MAX_DEG {
            return None;
        }
        if is_motorway_class(class(e)) {
            has_motorway |= allowed;
        } else if !is_ramp_class(class(e), from_motorway) {
            return None;
        }
    }
    if !has_motorway && !from_motorway {
        return None;
    }
    let at = roads.iter().position(|r| r.0 == to)?;
    let instruction = if from_motorway {
        from_motorway_instruction(g, from, &roads, at, language)
    } else {
        from_ramp_instruction(g, from, &roads, at, language)
    };
    Some(instruction.map(|(kind, modifier)| {
        let kind = if from_motorway && kind == ManeuverType::OnRamp {
            ManeuverType::OffRamp
        } else {
            kind
        };
        (kind, modifier)
    }))
}

/// OSRM's `assignFork` for roads that are not service roads: the left one `fork slight
/// left`, the right one `fork slight right`, a middle one `fork straight` unless it goes
/// straight on along the same road.
fn fork_of(
    g: &RoadGraph,
    from: u32,
    roads: &[(u32, f64, bool)],
    members: &[usize],
    at: usize,
    language: Option<&str>,
) -> Instruction {
    let position = members.iter().position(|&m| m == at)?;
    let modifier = if position == 0 {
        Modifier::SlightRight
    } else if position + 1 == members.len() {
        Modifier::SlightLeft
    } else {
        let (e, deviation, _) = roads[at];
        let here = names(g, from, language);
        let there = names(g, e, language);
        if deviation.abs() < NO_TURN_DEG
            && g.edge_class[e as usize] == g.edge_class[from as usize]
            && !requires_name_announced((&here.0, &here.1), (&there.0, &there.1))
        {
            return None;
        }
        Modifier::Straight
    };
    Some((ManeuverType::Fork, Some(modifier)))
}

/// OSRM's motorway `fallback`: a merge onto each motorway (towards it), a turn onto each
/// ramp.
fn motorway_fallback(g: &RoadGraph, roads: &[(u32, f64, bool)], at: usize) -> Instruction {
    let (e, deviation, allowed) = roads[at];
    if !allowed {
        return None;
    }
    if is_motorway_class(g.edge_class[e as usize]) {
        let side = if deviation < 0.0 {
            Modifier::SlightLeft
        } else {
            Modifier::SlightRight
        };
        return Some((ManeuverType::Merge, Some(side)));
    }
    let modifier = if deviation.abs() < FUZZY_DEG {
        Modifier::Straight
    } else if deviation > 0.0 {
        Modifier::SlightLeft
    } else {
        Modifier::SlightRight
    };
    Some((ManeuverType::Turn, Some(modifier)))
}

/// OSRM's `MotorwayHandler::fromMotorway`: the road that carries the motorway on is
/// silent (or a new name, or a merge onto another); ramps off it are off-ramps; a split
/// into motorways is a fork.
fn from_motorway_instruction(
    g: &RoadGraph,
    from: u32,
    roads: &[(u32, f64, bool)],
    at: usize,
    language: Option<&str>,
) -> Instruction {
    let class = |e: u32| g.edge_class[e as usize];
    let here = names(g, from, language);
    let named = |n: &(String, String)| !n.0.is_empty() || !n.1.is_empty();
    let carries_on = |e: u32| {
        let there = names(g, e, language);
        named(&here)
            && named(&there)
            && !requires_name_announced((&here.0, &here.1), (&there.0, &there.1))
    };
    let continuing = roads
        .iter()
        .position(|&(e, _, allowed)| allowed && is_motorway_class(class(e)) && carries_on(e))
        .or_else(|| {
            (0..roads.len())
                .filter(|&i| is_motorway_class(class(roads[i].0)))
                .min_by(|&a, &b| roads[a].1.abs().total_cmp(&roads[b].1.abs()))
        });
    let allowed: Vec<usize> = (0..roads.len()).filter(|&i| roads[i].2).collect();
    let Some(continuing) = continuing else {
        // The motorway ends: into one ramp silently, into two or three a fork.
        return match roads.len() {
            1 => None,
            2 if allowed.len() == 2 => fork_of(g, from, roads, &allowed, at, language),
            2 => None,
            3 if class(roads[0].0) == class(roads[1].0)
                && class(roads[1].0) == class(roads[2].0) =>
            {
                fork_of(g, from, roads, &allowed, at, language)
            }
            _ => motorway_fallback(g, roads, at),
        };
    };
    let motorways: Vec<usize> = allowed
        .iter()
        .copied()
        .filter(|&i| is_motorway_class(class(roads[i].0)))
        .collect();
    if !roads[at].2 || motorways.is_empty() {
        return None;
    }
    if motorways.len() == 1 || motorways.len() != allowed.len() {
        let through = is_through_street(g, from, roads[0].0, language);
        if roads.len() == 1 || at == continuing {
            return obvious_instruction(g, from, roads[at].0, through, language);
        }
        let (e, deviation, _) = roads[at];
        let kind = if is_ramp_class(class(e), true) {
            ManeuverType::OffRamp
        } else {
            ManeuverType::Turn
        };
        let wide = deviation.abs() > MOTORWAY_EXIT_SLIGHT_MAX_DEG;
        let modifier = match (deviation < roads[continuing].1, wide) {
            (true, true) => Modifier::Right,
            (true, false) => Modifier::SlightRight,
            (false, true) => Modifier::Left,
            (false, false) => Modifier::SlightLeft,
        };
        return Some((kind, Some(modifier)));
    }
    if motorways.len() <= 3 {
        return fork_of(g, from, roads, &motorways, at, language);
    }
    motorway_fallback(g, roads, at)
}

/// OSRM's `MotorwayHandler::fromRamp`: a ramp joining a motorway merges onto it when the
/// motorway passes by under one name; a ramp that splits forks.
fn from_ramp_instruction(
    g: &RoadGraph,
    from: u32,
    roads: &[(u32, f64, bool)],
    at: usize,
    language: Option<&str>,
) -> Instruction {
    let class = |e: u32| g.edge_class[e as usize];
    let allowed: Vec<usize> = (0..roads.len()).filter(|&i| roads[i].2).collect();
    match (roads.len(), allowed.len()) {
        (1, 1) => {
            let through = is_through_street(g, from, roads[0].0, language);
            obvious_instruction(g, from, roads[0].0, through, language)
        }
        (2, 1) => {
            let (first, second) = (
                names(g, roads[0].0, language),
                names(g, roads[1].0, language),
            );
            let one_road = !first.0.is_empty()
                && !second.0.is_empty()
                && !requires_name_announced((&second.0, &second.1), (&first.0, &first.1));
            let target = allowed[0];
            if target != at {
                return None;
            }
            let (e, deviation, _) = roads[target];
            if is_motorway_class(class(e)) && one_road {
                let modifier = if deviation.abs() >= RAMP_MERGE_SLIGHT_MAX_DEG {
                    Modifier::from_deviation(deviation)
                } else if target == 0 {
                    Modifier::SlightLeft
                } else {
                    Modifier::SlightRight
                };
                return Some((ManeuverType::Merge, Some(modifier)));
            }
            let through = is_through_street(g, from, e, language);
            obvious_instruction(g, from, e, through, language)
        }
        (2, 2) => {
            let (right, left) = (class(roads[0].0), class(roads[1].0));
            if is_motorway_class(right) && !is_motorway_class(left) {
                // A ramp going on past a motorway's entry.
                return Some(if at == 0 {
                    (ManeuverType::Turn, Some(Modifier::SlightRight))
                } else {
                    (ManeuverType::Continue, Some(Modifier::SlightLeft))
                });
            }
            fork_of(g, from, roads, &allowed, at, language)
        }
        (3, _) => {
            // On- and off-ramp at a passing motorway: merging towards its carriageway.
            let (e, deviation, allowed_here) = roads[at];
            if !allowed_here {
                return None;
            }
            if is_motorway_class(class(e)) {
                let passed = roads[..at]
                    .iter()
                    .any(|&(o, _, allowed)| !allowed && is_motorway_class(class(o)));
                let side = if passed {
                    Modifier::SlightRight
                } else {
                    Modifier::SlightLeft
                };
                return Some((ManeuverType::Merge, Some(side)));
            }
            Some((
                ManeuverType::OffRamp,
                Some(Modifier::from_deviation(deviation)),
            ))
        }
        _ => motorway_fallback(g, roads, at),
    }
}

/// OSRM's `getInstructionForObvious` for the road one takes without a choice to make:
/// onto a ramp an `on ramp`; where the name goes on, nothing; where it changes, a `new
/// name`, or onto a road running on through the node (`through`) a `merge` (motorways) or
/// a `turn` (OSRM's NoTurn and Suppressed alike say nothing here).
fn obvious_instruction(
    g: &RoadGraph,
    from: u32,
    to: u32,
    through: bool,
    language: Option<&str>,
) -> Instruction {
    let deviation = osrm_deviation(g, from, to);
    let modifier = Modifier::from_deviation(deviation);
    let (cf, ct) = (g.edge_class[from as usize], g.edge_class[to as usize]);
    if !is_ramp_class(cf, false) && is_ramp_class(ct, false) {
        return Some((ManeuverType::OnRamp, Some(modifier)));
    }
    if to == g.edge_reverse[from as usize] {
        return Some((ManeuverType::Continue, Some(Modifier::Uturn)));
    }
    let here = names(g, from, language);
    let there = names(g, to, language);
    if !requires_name_announced((&here.0, &here.1), (&there.0, &there.1)) {
        return None;
    }
    if through && is_ramp_class(cf, false) && is_ramp_class(ct, false) && !is_motorway_class(ct) {
        return None;
    }
    Some(obvious_name_change_on(
        g, from, to, through, deviation, modifier,
    ))
}

/// OSRM's three-way rule for the road that is not the obvious one: when both read
/// `straight`, the other one is `slight left` or `slight right` of it.
fn beside_the_obvious(
    g: &RoadGraph,
    from: u32,
    to: u32,
    obvious: Option<u32>,
    modifier: Modifier,
) -> Modifier {
    let Some(o) = obvious.filter(|&o| o != to) else {
        return modifier;
    };
    let roads = roads_around(g, from);
    if roads.len() != 2 || modifier != Modifier::Straight {
        return modifier;
    }
    let dev = |e: u32| roads.iter().find(|r| r.0 == e).map_or(0.0, |r| r.1);
    if Modifier::from_deviation(dev(o)) != Modifier::Straight {
        return modifier;
    }
    if dev(to) > dev(o) {
        Modifier::SlightLeft
    } else {
        Modifier::SlightRight
    }
}

/// Every road at the head of `from` except `from` itself, as (edge, bearing away from the
/// node): the roads one may take and those one may not (one-way towards the node).
fn roads_at(g: &RoadGraph, from: u32) -> Vec<(u32, f64)> {
    let node = g.edge_head[from as usize];
    let back = g.edge_reverse[from as usize];
    roads_with_bearings(g, node)
        .into_iter()
        .filter(|&(e, _, leaves)| if leaves { e != back } else { e != from })
        .map(|(e, b, _)| (e, b))
        .collect()
}

/// The bearing `e` leaves its tail with, as OSRM measures it.
fn osrm_leaving_bearing(g: &RoadGraph, e: u32) -> f64 {
    let node = g.edge_tail[e as usize];
    roads_with_bearings(g, node)
        .into_iter()
        .find(|&(o, _, leaves)| leaves && o == e)
        .map_or_else(|| leaving_bearing(g.edge_shape(e)), |(_, b, _)| b)
}

/// The bearing `from` arrives at its head with, as OSRM measures it (the road's own
/// bearing away from the node, turned round).
fn osrm_arriving_bearing(g: &RoadGraph, from: u32) -> f64 {
    let node = g.edge_head[from as usize];
    let back = g.edge_reverse[from as usize];
    let away = roads_with_bearings(g, node)
        .into_iter()
        .find(|&(e, _, leaves)| if leaves { e == back } else { e == from })
        .map_or_else(
            || arriving_bearing(g.edge_shape(from)) + 180.0,
            |(_, b, _)| b,
        );
    (away + 180.0).rem_euclid(360.0)
}

fn bearing_gap_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// OSRM's `isThroughStreet`: `to` goes on through the node, i.e. another road there lies
/// straight across from it with the same name and class.
fn is_through_street(g: &RoadGraph, from: u32, to: u32, language: Option<&str>) -> bool {
    let there = names(g, to, language);
    if there.0.is_empty() {
        return false;
    }
    let roads = roads_at(g, from);
    let Some(&(_, to_bearing)) = roads.iter().find(|(o, _)| *o == to) else {
        return false;
    };
    roads.into_iter().any(|(o, bearing)| {
        if o == to || g.edge_class[o as usize] != g.edge_class[to as usize] {
            return false;
        }
        let other = names(g, o, language);
        !other.0.is_empty()
            && bearing_gap_deg(bearing, to_bearing) > THROUGH_STREET_MIN_DEG
            && !requires_name_announced((&there.0, &there.1), (&other.0, &other.1))
    })
}

/// The instruction for an obvious way on whose name changes (OSRM's
/// `getInstructionForObvious`): onto a road that runs on through the node it is a `turn`
/// (a `merge` onto a motorway), `straight` when within the narrow angle and the road goes
/// on for a while; otherwise `new name`.
fn obvious_name_change(
    g: &RoadGraph,
    from: u32,
    to: u32,
    deviation: f64,
    modifier: Modifier,
    language: Option<&str>,
) -> (ManeuverType, Option<Modifier>) {
    let through = is_through_street(g, from, to, language);
    obvious_name_change_on(g, from, to, through, deviation, modifier)
}

/// [`obvious_name_change`] with OSRM's through-street test already made (`through`).
fn obvious_name_change_on(
    g: &RoadGraph,
    from: u32,
    to: u32,
    through: bool,
    deviation: f64,
    modifier: Modifier,
) -> (ManeuverType, Option<Modifier>) {
    if !through {
        return (ManeuverType::NewName, Some(modifier));
    }
    if is_motorway_class(g.edge_class[to as usize]) {
        let side = merge_side(g, from, to).unwrap_or(if deviation < 0.0 {
            Modifier::SlightRight
        } else {
            Modifier::SlightLeft
        });
        return (ManeuverType::Merge, Some(side));
    }
    let long = f64::from(g.edge_length_m[to as usize]) > OBVIOUS_STRAIGHT_MIN_M;
    if deviation.abs() < NARROW_TURN_DEG && long {
        (ManeuverType::Turn, Some(Modifier::Straight))
    } else {
        (ManeuverType::Turn, Some(modifier))
    }
}

/// The side a merge moves to: towards the road being joined. That road's part behind
/// the node is the one lying most nearly opposite `to`; merging from its left is a
/// `slight right` (left-hand Malta's slips join from the left), whatever small angle the
/// slip itself makes. `None` without such a road.
fn merge_side(g: &RoadGraph, from: u32, to: u32) -> Option<Modifier> {
    let roads = roads_at(g, from);
    let &(_, out) = roads.iter().find(|(o, _)| *o == to)?;
    let (_, joined_back) = roads
        .iter()
        .filter(|(o, _)| *o != to)
        .map(|&(o, b)| (o, b))
        .max_by(|a, b| bearing_gap_deg(a.1, out).total_cmp(&bearing_gap_deg(b.1, out)))?;
    if bearing_gap_deg(joined_back, out) < THROUGH_STREET_MIN_DEG - 35.0 {
        return None;
    }
    let own_back = (osrm_arriving_bearing(g, from) + 180.0).rem_euclid(360.0);
    // Clockwise from our own road back is to our right.
    let d = (joined_back - own_back + 540.0).rem_euclid(360.0) - 180.0;
    Some(if d < 0.0 {
        Modifier::SlightRight
    } else {
        Modifier::SlightLeft
    })
}

/// Every road at the head of `from` but the one arrived on, as (edge, deviation from
/// straight on + left, enterable from `from`), from right to left.
fn roads_around(g: &RoadGraph, from: u32) -> Vec<(u32, f64, bool)> {
    let node = g.edge_head[from as usize];
    let back = g.edge_reverse[from as usize];
    let arrive = osrm_arriving_bearing(g, from);
    let mut roads: Vec<(u32, f64, bool)> = roads_at(g, from)
        .into_iter()
        .map(|(e, b)| {
            let leaves = g.edge_tail[e as usize] == node && e != back;
            let allowed = leaves && g.turn_allowed(from, e);
            (e, (arrive - b + 540.0).rem_euclid(360.0) - 180.0, allowed)
        })
        .collect();
    roads.sort_by(|a, b| a.1.total_cmp(&b.1));
    roads
}

/// OSRM's `findFork` at the head of `from`, when no road there is obvious by its name:
/// two or three roads close to straight on, well apart from the rest, none clearly
/// straighter than its neighbour. `None` when there is no fork or `to` is not in it;
/// `Some(None)` when `to` is the fork's main road beside a service road (OSRM
/// suppresses it); `Some(Some(modifier))` for a fork step.
fn osrm_fork(
    g: &RoadGraph,
    from: u32,
    to: u32,
    language: Option<&str>,
) -> Option<Option<Modifier>> {
    let roads = roads_around(g, from);
    if roads.len() < 2 {
        return None;
    }
    let here = names(g, from, language);
    let same_name = |e: u32| {
        let other = names(g, e, language);
        !here.0.is_empty() && !requires_name_announced((&here.0, &here.1), (&other.0, &other.1))
    };
    if obvious_road(g, from, &roads, language).is_some() {
        return None;
    }
    let dev = |i: usize| roads[i].1.abs();
    let gap = |i: usize, j: usize| (roads[i].1 - roads[j].1).abs();
    let s = (0..roads.len()).min_by(|&a, &b| dev(a).total_cmp(&dev(b)))?;
    if dev(s) > NARROW_DEG {
        return None;
    }
    let outermost = |r1: usize, r2: usize| {
        dev(r2) > NARROW_DEG && (gap(r1, r2) > NARROW_DEG || dev(r1) > GROUP_DEG)
    };
    let mut right = 0;
    for i in (1..=s).rev() {
        if outermost(i, i - 1) {
            right = i;
            break;
        }
    }
    let mut left = roads.len() - 1;
    for i in s..roads.len() - 1 {
        if outermost(i, i + 1) {
            left = i;
            break;
        }
    }
    if right >= left || left - right >= 3 {
        return None;
    }
    // The roads beside the fork (or the road arrived on, behind) lie a group apart.
    let beyond_right = if right > 0 {
        roads[right - 1].1
    } else {
        -180.0
    };
    let beyond_left = if left + 1 < roads.len() {
        roads[left + 1].1
    } else {
        180.0
    };
    if (roads[right].1 - beyond_right).abs() < GROUP_DEG
        || (beyond_left - roads[left].1).abs() < GROUP_DEG
    {
        return None;
    }
    let class = |i: usize| g.edge_class[roads[i].0 as usize];
    let by_class =
        |a: usize, b: usize| obvious_by_road_class(g.edge_class[from as usize], class(a), class(b));
    let obvious_of_two = |a: usize, b: usize| {
        if by_class(a, b) {
            return true;
        }
        if by_class(b, a) {
            return false;
        }
        (same_name(roads[a].0) && dev(a) < 1e-6)
            || (dev(b) / dev(a).max(1e-9) > INCREASES_BY_FORTY_PERCENT
                && (dev(b) - dev(a)).abs() > FUZZY_DEG)
    };
    let group = right..=left;
    if group
        .clone()
        .zip(group.clone().skip(1))
        .any(|(a, b)| obvious_of_two(a, b) || obvious_of_two(b, a))
    {
        return None;
    }
    let link = is_link(g.edge_class[roads[right].0 as usize]);
    if group
        .clone()
        .any(|i| !roads[i].2 || is_link(g.edge_class[roads[i].0 as usize]) != link)
    {
        return None;
    }
    let at = group.clone().find(|&i| roads[i].0 == to)?;
    let low = |i: usize| is_low_priority(g.edge_class[roads[i].0 as usize]);
    if left - right == 1 && low(right) != low(left) {
        // A service road beside the road on: the road on needs no word, the service road
        // is a turn.
        return if low(at) { None } else { Some(None) };
    }
    Some(Some(if at == left {
        Modifier::SlightLeft
    } else if at == right {
        Modifier::SlightRight
    } else {
        Modifier::Straight
    }))
}

/// OSRM's road priority (`RoadPriorityClass`) and its groups, for obviousness by class.
fn priority_group(class: RoadClass) -> u8 {
    match class {
        RoadClass::Motorway | RoadClass::MotorwayLink => 0,
        RoadClass::Trunk | RoadClass::TrunkLink => 1,
        RoadClass::Primary
        | RoadClass::PrimaryLink
        | RoadClass::Secondary
        | RoadClass::SecondaryLink
        | RoadClass::Tertiary
        | RoadClass::TertiaryLink => 2,
        RoadClass::Residential | RoadClass::LivingStreet | RoadClass::Service => 3,
        RoadClass::Unclassified => 4,
        RoadClass::Ferry => 7,
    }
}

/// OSRM's `IsLowPriorityRoadClass`: roads its car profile does not list among its road
/// types — service roads, and ferries, which carry no `highway` tag.
fn is_low_priority(class: RoadClass) -> bool {
    matches!(class, RoadClass::Service | RoadClass::Ferry)
}

/// OSRM's `strictlyLess`: `l` is a lesser road than `r` (a service road below any other,
/// else by priority group).
fn strictly_less(l: RoadClass, r: RoadClass) -> bool {
    match (is_low_priority(l), is_low_priority(r)) {
        (false, true) => false,
        (true, false) => true,
        _ => priority_group(l) > priority_group(r),
    }
}

/// OSRM's `isLinkTo`: `link` is the link road of `road`'s class.
fn is_link_to(link: RoadClass, road: RoadClass) -> bool {
    matches!(
        (link, road),
        (RoadClass::MotorwayLink, RoadClass::Motorway)
            | (RoadClass::TrunkLink, RoadClass::Trunk)
            | (RoadClass::PrimaryLink, RoadClass::Primary)
            | (RoadClass::SecondaryLink, RoadClass::Secondary)
            | (RoadClass::TertiaryLink, RoadClass::Tertiary)
    )
}

/// OSRM's road priority (`RoadPriorityClass`, as its car profile's `guidance.lua` assigns
/// it): lower is more important.
fn osrm_priority(class: RoadClass) -> u8 {
    match class {
        RoadClass::Motorway => 0,
        RoadClass::MotorwayLink => 1,
        RoadClass::Trunk => 2,
        RoadClass::TrunkLink => 3,
        RoadClass::Primary => 4,
        RoadClass::PrimaryLink => 5,
        RoadClass::Secondary => 6,
        RoadClass::SecondaryLink => 7,
        RoadClass::Tertiary => 8,
        RoadClass::TertiaryLink => 9,
        RoadClass::Residential => 10,
        RoadClass::LivingStreet => 11,
        RoadClass::Service => 12,
        RoadClass::Unclassified => 15,
        RoadClass::Ferry => 31,
    }
}

/// OSRM's PRIORITY_DISTINCTION_FACTOR: a road whose priority number is this many times
/// smaller than another's is the obvious one of the two.
const PRIORITY_DISTINCTION_FACTOR: f64 = 1.75;

/// OSRM's `obviousByRoadClass`: coming along `via`, `candidate` is obvious beside
/// `compare` by class alone — far more important and the class we are on, or a real road
/// beside a service road.
fn obvious_by_road_class(via: RoadClass, candidate: RoadClass, compare: RoadClass) -> bool {
    let low = is_low_priority;
    let high_priority = PRIORITY_DISTINCTION_FACTOR * f64::from(osrm_priority(candidate))
        < f64::from(osrm_priority(compare));
    (high_priority && via == candidate) || (!low(candidate) && !low(via) && low(compare))
}

/// OSRM's SECONDARY priority: a road below it is no main road.
const MAIN_ROAD_MAX_PRIORITY: u8 = 6;
/// OSRM's DISTINCTION_RATIO: another road is distinct when it turns this many times as much.
const DISTINCTION_RATIO: f64 = 2.0;
/// OSRM's GROUP_ANGLE and NARROW_TURN_ANGLE (osrm-backend 5.2x), for obviousness and
/// forks.
const GROUP_DEG: f64 = 60.0;
const NARROW_DEG: f64 = 40.0;
/// OSRM's INCREASES_BY_FOURTY_PERCENT: of two roads of a fork, one turning this many
/// times as much as the other (and a fuzzy angle more) leaves the other obvious.
const INCREASES_BY_FORTY_PERCENT: f64 = 1.4;

/// The roads at the head of `from` as OSRM's intersection holds them, for the tests of
/// obviousness: the road arrived on first (turned round, at 180° off straight), then
/// every other from right to left, with their bearings away from the node.
struct Junction<'a> {
    g: &'a RoadGraph,
    from: u32,
    /// (edge, deviation + left, enterable, bearing away from the node).
    roads: Vec<(u32, f64, bool, f64)>,
    language: Option<&'a str>,
}

impl<'a> Junction<'a> {
    fn new(
        g: &'a RoadGraph,
        from: u32,
        roads: &[(u32, f64, bool)],
        language: Option<&'a str>,
    ) -> Self {
        let arrive = osrm_arriving_bearing(g, from);
        let mut all = vec![(from, 180.0, false, (arrive + 180.0).rem_euclid(360.0))];
        all.extend(
            roads
                .iter()
                .map(|&(e, d, ok)| (e, d, ok, (arrive - d).rem_euclid(360.0))),
        );
        Junction {
            g,
            from,
            roads: all,
            language,
        }
    }

    fn class(&self, e: u32) -> RoadClass {
        self.g.edge_class[e as usize]
    }

    fn names(&self, e: u32) -> (String, String) {
        names(self.g, e, self.language)
    }

    fn announced(&self, a: u32, b: u32) -> bool {
        let (x, y) = (self.names(a), self.names(b));
        x != y && requires_name_announced((&x.0, &x.1), (&y.0, &y.1))
    }

    fn unnamed(&self, e: u32) -> bool {
        let n = self.names(e);
        n.0.is_empty() && n.1.is_empty()
    }

    fn deviation(&self, i: usize) -> f64 {
        self.roads[i].1.abs()
    }

    /// OSRM's `roadHasLowerClass` without lane counts (not kept): `compare` is the link
    /// of both roads' class.
    fn lower_class(&self, candidate: u32, compare: u32) -> bool {
        let c = self.class(compare);
        is_link_to(c, self.class(self.from)) && is_link_to(c, self.class(candidate))
    }

    /// OSRM's `IsDistinctTurn`: no other road at the node looks as likely as road `c`.
    fn distinct(&self, c: usize) -> bool {
        if self.deviation(c) < GROUP_DEG {
            self.distinct_narrow(c)
        } else {
            self.distinct_wide(c)
        }
    }

    /// OSRM's `IsDistinctNarrowTurn` (its lane and access rules left out: the graph keeps
    /// neither lane counts nor access restrictions).
    fn distinct_narrow(&self, c: usize) -> bool {
        let via = self.from;
        let cand = self.roads[c].0;
        let cand_dev = self.deviation(c);
        let prio = |e: u32| osrm_priority(self.class(e));
        let ring = |e: u32| is_roundabout(self.g, e);
        let no_name_change_to_candidate = !self.announced(via, cand);
        let similar = |r: usize| {
            let (e, _, allowed, bearing) = self.roads[r];
            if r == c || r == 0 {
                return false;
            }
            if cand_dev < NARROW_DEG && !allowed {
                return false;
            }
            let cmp_dev = self.deviation(r);
            let distinct = cmp_dev > DISTINCTION_RATIO * cand_dev
                && (cmp_dev - cand_dev).abs() > FUZZY_DEG / 2.0;
            let slightly_distinct = cmp_dev > 0.7 * DISTINCTION_RATIO * cand_dev;
            if ring(via) == ring(cand) && ring(via) != ring(e) && cand_dev < cmp_dev {
                return false;
            }
            let name_changes_to_compare = self.announced(via, e);
            if (no_name_change_to_candidate || name_changes_to_compare) && distinct {
                return false;
            }
            let reverse = (bearing + 180.0).rem_euclid(360.0);
            let opposing = (0..self.roads.len())
                .min_by(|&a, &b| {
                    bearing_gap_deg(self.roads[a].3, reverse)
                        .total_cmp(&bearing_gap_deg(self.roads[b].3, reverse))
                })
                .unwrap_or(0);
            let four_or_more = self.roads.len() >= 4;
            let same_from_opposing = !self.announced(self.roads[opposing].0, e);
            let opposing_angle = bearing_gap_deg(
                180.0 + self.roads[r].1,
                if opposing == 0 {
                    0.0
                } else {
                    180.0 + self.roads[opposing].1
                },
            );
            let opposing_distinct = same_from_opposing || opposing_angle > 180.0 - NARROW_DEG;
            if four_or_more && opposing_distinct && distinct {
                return false;
            }
            if four_or_more
                && no_name_change_to_candidate
                && name_changes_to_compare
                && slightly_distinct
                && same_from_opposing
                && opposing_angle > 180.0 - FUZZY_DEG
            {
                return false;
            }
            if !four_or_more
                && no_name_change_to_candidate
                && name_changes_to_compare
                && distinct
                && opposing_angle > 180.0 - GROUP_DEG
            {
                return false;
            }
            if prio(via) > MAIN_ROAD_MAX_PRIORITY && distinct {
                return false;
            }
            let same_priority = prio(via) == prio(cand);
            if same_priority
                && no_name_change_to_candidate
                && slightly_distinct
                && (prio(cand) < prio(e) || prio(cand) > prio(e) + 4)
            {
                return false;
            }
            if self.lower_class(cand, e) {
                return false;
            }
            if same_priority
                && priority_group(self.class(via)) < priority_group(self.class(e))
                && self.announced(cand, e)
                && name_changes_to_compare
            {
                return false;
            }
            if same_priority && is_link(self.class(e)) {
                return false;
            }
            true
        };
        !(0..self.roads.len()).any(similar)
    }

    /// OSRM's `IsDistinctWideTurn`: no other road (unless of lesser class and not straight)
    /// lies within twice the candidate's deviation, on the perceived bearings and, where the
    /// road arrived on bends at the node, on the roads' first segments too.
    fn distinct_wide(&self, c: usize) -> bool {
        let cand = self.roads[c].0;
        let cand_dev = self.deviation(c);
        !(1..self.roads.len()).any(|r| {
            if r == c {
                return false;
            }
            let e = self.roads[r].0;
            let straight = Modifier::from_deviation(self.roads[r].1) == Modifier::Straight;
            if !straight && self.lower_class(cand, e) {
                return false;
            }
            if self.deviation(r) > DISTINCTION_RATIO * cand_dev {
                return false;
            }
            // Where the road arrived on bends at the node (its first segment more than
            // FUZZY_DEG off the bearing OSRM perceives), the roads are compared again on
            // their first segments.
            let via_initial = self.initial_bearing(0);
            if bearing_gap_deg(via_initial, self.roads[0].3) > FUZZY_DEG {
                let arriving = (via_initial + 180.0).rem_euclid(360.0);
                let off = |x: f64| bearing_gap_deg(arriving, x);
                let (cand_initial, road_initial) =
                    (self.initial_bearing(c), self.initial_bearing(r));
                let road_to_candidate = Modifier::from_deviation(
                    ((road_initial + 180.0) - cand_initial + 540.0).rem_euclid(360.0) - 180.0,
                );
                if road_to_candidate != Modifier::Straight
                    && off(road_initial) > DISTINCTION_RATIO * off(cand_initial)
                {
                    return false;
                }
            }
            true
        })
    }

    /// Bearing of road `i`'s first segment away from the node (OSRM's `initial_bearing`).
    fn initial_bearing(&self, i: usize) -> f64 {
        let e = self.roads[i].0;
        let node = self.g.edge_head[self.from as usize];
        let shape = self.g.edge_shape(e);
        let away: Vec<[f64; 2]> = if self.g.edge_tail[e as usize] == node && i != 0 {
            shape.iter().take(2).copied().collect()
        } else {
            shape.iter().rev().take(2).copied().collect()
        };
        match away.as_slice() {
            [a, b] => bearing_deg(*a, *b),
            _ => self.roads[i].3,
        }
    }

    /// The road nearest straight on among those `keep` admits.
    fn straightmost(&self, keep: impl Fn(usize) -> bool) -> Option<usize> {
        (1..self.roads.len())
            .filter(|&i| keep(i))
            .min_by(|&a, &b| self.deviation(a).total_cmp(&self.deviation(b)))
    }

    /// OSRM's `findObviousTurn`.
    fn obvious(&self) -> Option<usize> {
        let n = self.roads.len();
        if n <= 1 {
            return None;
        }
        let ring = |e: u32| is_roundabout(self.g, e);
        let valid = |i: usize| (ring(self.from) == ring(self.roads[i].0)).then_some(i);
        if n == 2 {
            return valid(1);
        }
        let via = self.from;
        let cv = self.class(via);
        let low = |e: u32| is_low_priority(self.class(e));
        let continues = |i: usize| {
            let (e, _, allowed, _) = self.roads[i];
            // A name to go on with (service roads may lack one), on both roads alike.
            let named_or_low = |x: u32| !self.unnamed(x) || low(x);
            allowed
                && named_or_low(via)
                && named_or_low(e)
                && self.unnamed(via) == self.unnamed(e)
                && !strictly_less(self.class(e), cv)
                && !is_link_to(self.class(e), cv)
                && !self.announced(via, e)
        };
        if let Some(c) = self.straightmost(continues)
            && self.distinct(c)
        {
            return valid(c);
        }
        let of_class = |i: usize| {
            let (e, _, allowed, _) = self.roads[i];
            allowed && !strictly_less(self.class(e), cv) && !is_link_to(self.class(e), cv)
        };
        let st = self.straightmost(of_class);
        if let Some(c) = st
            && self.distinct(c)
        {
            return valid(c);
        }
        let sv = self.straightmost(|i| self.roads[i].2)?;
        let non_sharp = (1..n).filter(|&i| self.deviation(i) <= 90.0).count();
        let only_non_sharp = self.deviation(sv) <= 90.0 && non_sharp == 1;
        if Some(sv) != st
            && (self.deviation(sv) <= GROUP_DEG || only_non_sharp)
            && !low(self.roads[sv].0)
            && self.distinct(sv)
        {
            return valid(sv);
        }
        let enterable = (1..n).filter(|&i| self.roads[i].2).count();
        if is_motorway_class(self.class(self.roads[sv].0))
            && self.deviation(sv) <= GROUP_DEG
            && enterable == 1
        {
            return valid(sv);
        }
        let here = self.names(via);
        let all_same_name =
            !self.unnamed(via) && (1..n).all(|i| self.names(self.roads[i].0) == here);
        if n == 3
            && all_same_name
            && enterable == 1
            && ((self.roads[1].1 + 90.0).abs() > NARROW_DEG
                || (self.roads[2].1 - 90.0).abs() > NARROW_DEG)
        {
            return valid(sv);
        }
        None
    }
}

/// OSRM's `findObviousTurn`: among `roads` (edge, deviation + left, enterable) at the
/// head of `from`, the road one follows without being told — the one nearest straight
/// on that carries our name, else the nearest of no lesser class, else the nearest of
/// all when not sharp — provided no other road there looks as likely
/// ([`Junction::distinct`], OSRM's `IsDistinctTurn`).
fn obvious_road(
    g: &RoadGraph,
    from: u32,
    roads: &[(u32, f64, bool)],
    language: Option<&str>,
) -> Option<u32> {
    let junction = Junction::new(g, from, roads, language);
    junction.obvious().map(|i| junction.roads[i].0)
}

/// OSRM 5.2x's `isEndOfRoad`: the two roads lie within its NARROW_TURN_ANGLE (40°) of
/// right and left, more than 80° apart.
const END_OF_ROAD_TOLERANCE_DEG: f64 = NARROW_DEG;
const END_OF_ROAD_MIN_SPREAD_DEG: f64 = 80.0;

/// OSRM's end of road: a T, where the road arrived on meets one road that goes off to
/// both sides (the two others about 90° right and left, well apart); `None` elsewhere.
fn end_of_road(g: &RoadGraph, from: u32, to: u32) -> Option<Modifier> {
    let roads = roads_at(g, from);
    if roads.len() != 2 || !roads.iter().any(|(o, _)| *o == to) {
        return None;
    }
    let arrive = osrm_arriving_bearing(g, from);
    // Deviation of each road from straight on, + left.
    let dev = |b: f64| (arrive - b + 540.0).rem_euclid(360.0) - 180.0;
    let (mut right, mut left) = (None, None);
    for &(o, b) in &roads {
        let d = dev(b);
        if (d + 90.0).abs() < END_OF_ROAD_TOLERANCE_DEG {
            right = Some((o, d));
        } else if (d - 90.0).abs() < END_OF_ROAD_TOLERANCE_DEG {
            left = Some((o, d));
        }
    }
    let ((r, dr), (l, dl)) = (right?, left?);
    if (dl - dr).abs() <= END_OF_ROAD_MIN_SPREAD_DEG {
        return None;
    }
    if r == to {
        Some(Modifier::Right)
    } else if l == to {
        Some(Modifier::Left)
    } else {
        None
    }
}

/// Links of minor roads (tertiary, secondary) are slip roads, not motorway ramps: OSRM
/// announces turns onto them.
fn is_link_of_minor_road(class: RoadClass) -> bool {
    matches!(class, RoadClass::SecondaryLink | RoadClass::TertiaryLink)
}

/// Gives the last open ring entry in `starts` the number of the exit taken, and returns
/// it (`None` when no entry is open, as on a leg that starts on the ring). A `roundabout
/// turn` also takes the direction from the road in to the road out as its modifier; a
/// roundabout or rotary keeps the direction it is entered in (OSRM's post-processing).
fn close_ring(
    starts: &mut [(usize, Maneuver, bool)],
    exits_passed: u32,
    bearing_after: f64,
) -> Option<u32> {
    let (_, entry, _) = starts
        .iter_mut()
        .rev()
        .find(|(_, m, _)| m.kind.enters_ring())?;
    if entry.exit.is_some() {
        return None;
    }
    let exit = exits_passed.max(1);
    entry.exit = Some(exit);
    if entry.kind == ManeuverType::RoundaboutTurn {
        let turned =
            (entry.bearing_before - bearing_after.round() + 540.0).rem_euclid(360.0) - 180.0;
        entry.modifier = Some(Modifier::from_deviation(turned));
    }
    Some(exit)
}

/// Options of [`leg_steps`].
#[derive(Debug, Clone, Copy, Default)]
pub struct StepRequest<'a> {
    /// Names in this language (`name:<language>`) where tagged.
    pub language: Option<&'a str>,
}

/// The steps of one leg: `path` from `from` to `to`; `marks` the route's [`EdgeMark`] of
/// each edge of `path`, `base` the mark where the leg starts.
pub fn leg_steps(
    g: &RoadGraph,
    path: &EdgePath,
    marks: &[EdgeMark],
    base: EdgeMark,
    from: &SnappedWaypoint,
    to: &SnappedWaypoint,
    request: StepRequest<'_>,
) -> Vec<RouteStep> {
    let edges = &path.edges;
    if edges.is_empty() {
        return Vec::new();
    }
    let pieces: Vec<Vec<[f64; 2]>> = path
        .driven_fractions()
        .map(|(e, a, b)| {
            let len = f64::from(g.edge_length_m[e as usize]);
            cut_shape(g.edge_shape(e), a * len, b * len)
        })
        .collect();
    let lengths: Vec<f64> = path
        .driven_fractions()
        .map(|(e, a, b)| f64::from(g.edge_length_m[e as usize]) * (b - a))
        .collect();
    // A waypoint snapped onto a node leaves a piece of next to nothing of the edge beyond
    // it: the leg departs on (or arrives along) the road after (before) that piece.
    let lead = usize::from(edges.len() > 1 && lengths[0] < MIN_LAST_STEP_M);
    let tail = usize::from(edges.len() > 1 + lead && lengths[edges.len() - 1] < MIN_LAST_STEP_M);
    let driven = edges.len() - tail;
    // Where steps start: (edge index, maneuver, whether OSRM's `Suppressed`); the depart
    // first.
    let first_shape = &pieces[lead];
    let mut starts: Vec<(usize, Maneuver, bool)> = vec![(
        0,
        Maneuver {
            location: from.location_lonlat,
            bearing_before: 0.0,
            bearing_after: leaving_bearing(first_shape).round(),
            kind: ManeuverType::Depart,
            modifier: None,
            exit: None,
        },
        false,
    )];
    let mut exits_passed = 0u32;
    let mut in_roundabout = is_roundabout(g, edges[lead]);
    for i in 1 + lead..driven {
        let (a, b) = (edges[i - 1], edges[i]);
        if in_roundabout && has_exit(g, a) {
            exits_passed += 1;
        }
        let leaves_ring = in_roundabout && is_roundabout(g, a) && !is_roundabout(g, b);
        let node = g.edge_head[a as usize];
        let at_node = |kind, modifier| Maneuver {
            location: g.node_lonlat[node as usize],
            bearing_before: arriving_bearing(g.edge_shape(a)).round(),
            bearing_after: leaving_bearing(g.edge_shape(b)).round(),
            kind,
            modifier,
            exit: None,
        };
        let Some((kind, modifier)) = classify(g, a, b, request.language) else {
            if leaves_ring {
                // A `roundabout turn` has no exit step: its entry takes the exit.
                in_roundabout = false;
                close_ring(&mut starts, exits_passed, osrm_leaving_bearing(g, b));
            } else if !in_roundabout && roads_with_bearings(g, node).len() > 2 {
                // An intersection passed on the obvious road: a suppressed step until
                // the turns around it are collapsed (its kind is never shown).
                let turned = Modifier::from_deviation(osrm_deviation(g, a, b));
                starts.push((i, at_node(ManeuverType::Turn, Some(turned)), true));
            }
            continue;
        };
        let maneuver = at_node(kind, modifier);
        if kind.enters_ring() {
            in_roundabout = true;
            exits_passed = 0;
        } else if matches!(
            kind,
            ManeuverType::ExitRoundabout | ManeuverType::ExitRotary
        ) {
            // The exit keeps its own direction and repeats the exit number; a ring only
            // crossed at one of its nodes is left by its first exit.
            let exit = if in_roundabout {
                close_ring(&mut starts, exits_passed, maneuver.bearing_after)
            } else {
                Some(1)
            };
            in_roundabout = false;
            starts.push((i, Maneuver { exit, ..maneuver }, false));
            continue;
        }
        starts.push((i, maneuver, false));
    }
    if in_roundabout
        && let Some((_, entry, _)) = starts
            .iter_mut()
            .rev()
            .find(|(_, m, _)| m.kind.enters_ring())
        && entry.exit.is_none()
    {
        entry.exit = Some(exits_passed + 1);
    }
    let mut steps: Vec<Draft> = Vec::with_capacity(starts.len() + 1);
    for (k, (first, maneuver, suppressed)) in starts.iter().enumerate() {
        let end = starts.get(k + 1).map_or(edges.len(), |s| s.0);
        let before = if *first == 0 { base } else { marks[*first - 1] };
        let after = marks.get(end - 1).copied().unwrap_or(before);
        let mut geometry: Vec<[f64; 2]> = Vec::new();
        for piece in &pieces[*first..end] {
            for &p in piece {
                if geometry.last() != Some(&p) {
                    geometry.push(p);
                }
            }
        }
        if geometry.len() < 2 {
            geometry = vec![maneuver.location; 2];
        }
        let e = edges[(*first).max(lead)];
        // A ring's entry is named after the road it is left by, as OSRM names it.
        let named = if maneuver.kind.enters_ring() {
            edges[(*first).max(lead)..]
                .iter()
                .copied()
                .find(|&x| !is_roundabout(g, x))
                .unwrap_or(e)
        } else {
            e
        };
        let (name, reference) = names(g, named, request.language);
        let mut intersections = Vec::new();
        if *first == 0 {
            intersections.push(Intersection {
                location: maneuver.location,
                bearings: vec![bearing_u16(maneuver.bearing_after)],
                entry: vec![true],
                in_road: None,
                out_road: Some(0),
                lanes: Vec::new(),
            });
        }
        for i in (*first).max(1 + lead)..end.min(driven) {
            let (a, b) = (edges[i - 1], edges[i]);
            let mut x = intersection_at(g, a, Some(b));
            let is_maneuver = i == *first;
            if !is_maneuver && x.bearings.len() <= 2 {
                continue;
            }
            if is_maneuver
                && !suppressed
                && let Some(m) = maneuver.modifier
            {
                x.lanes = lanes_of(g, a, m);
            }
            intersections.push(x);
        }
        let exits = if maneuver.kind == ManeuverType::OffRamp && *first > 0 {
            let node = g.edge_head[edges[*first - 1] as usize];
            g.node_exit(node)
                .map(|x| g.string(x.reference).to_string())
                .unwrap_or_default()
        } else {
            String::new()
        };
        let step = RouteStep {
            distance_m: lengths[*first..end].iter().sum(),
            duration_s: (after.duration_s - before.duration_s).max(0.0),
            energy_wh: after.energy_wh - before.energy_wh,
            geometry,
            name,
            reference,
            destinations: destinations(g, named),
            exits,
            ferry: is_ferry(g, e),
            maneuver: maneuver.clone(),
            intersections,
        };
        steps.push(Draft::new(step, *suppressed, k));
    }
    // A turn onto a road whose first metre holds the destination is no step of its own
    // (OSRM drops it too): its figures go to the step before.
    if steps.len() >= 2
        && let Some(last) = steps.last()
        && last.step.distance_m < MIN_LAST_STEP_M
        && let Some(tail) = steps.pop()
        && let Some(previous) = steps.last_mut()
    {
        let intersections = previous.step.intersections.len();
        elongate(&mut previous.step, tail.step);
        previous.step.intersections.truncate(intersections);
    }
    let arrive = arrive_step(g, &edges[..driven], &pieces[..driven], to, request);
    steps.push(Draft::new(arrive, false, starts.len()));
    let steps = collapse::build_intersections(collapse::collapse_turn_instructions(steps));
    suppress_short_name_segments(end_of_road_after_a_short_road(steps))
}

/// OSRM's MIN_END_OF_ROAD_INTERSECTIONS: the road arrived on must have passed this
/// many intersections (its own start included) for its end to be an `end of road`.
const MIN_END_OF_ROAD_INTERSECTIONS: usize = 2;

/// An `end of road` reached along a road that passed fewer than
/// [`MIN_END_OF_ROAD_INTERSECTIONS`] intersections is a `turn` (OSRM's
/// `buildIntersections`): a short stub ending at a T is no road that ends.
fn end_of_road_after_a_short_road(mut steps: Vec<RouteStep>) -> Vec<RouteStep> {
    for i in 1..steps.len() {
        if steps[i].maneuver.kind == ManeuverType::EndOfRoad
            && steps[i - 1].intersections.len() < MIN_END_OF_ROAD_INTERSECTIONS
        {
            steps[i].maneuver.kind = ManeuverType::Turn;
        }
    }
    steps
}

/// OSRM's `haveSameName`: both steps named (or with a ref) and no change worth
/// announcing between them.
fn have_same_name(a: &RouteStep, b: &RouteStep) -> bool {
    let named = |s: &RouteStep| !s.name.is_empty() || !s.reference.is_empty();
    named(a)
        && named(b)
        && !requires_name_announced((&a.name, &a.reference), (&b.name, &b.reference))
}

/// Appends `next` to `step`: its road, clock, energy, line and intersections.
fn elongate(step: &mut RouteStep, next: RouteStep) {
    step.distance_m += next.distance_m;
    step.duration_s += next.duration_s;
    step.energy_wh += next.energy_wh;
    for p in next.geometry {
        if step.geometry.last() != Some(&p) {
            step.geometry.push(p);
        }
    }
    step.intersections.extend(next.intersections);
}

/// OSRM's `suppressShortNameSegments`: a `new name` (without lanes) onto the name the
/// step before already carries, or onto a name held for less than
/// [`NAME_SEGMENT_CUTOFF_M`], is folded into the step before.
fn suppress_short_name_segments(steps: Vec<RouteStep>) -> Vec<RouteStep> {
    let mut out: Vec<RouteStep> = Vec::with_capacity(steps.len());
    for step in steps {
        let fold = out.last().is_some_and(|prev| {
            step.maneuver.kind == ManeuverType::NewName
                && prev.ferry == step.ferry
                && step
                    .intersections
                    .first()
                    .is_none_or(|x| x.lanes.is_empty())
                && (have_same_name(prev, &step) || step.distance_m < NAME_SEGMENT_CUTOFF_M)
        });
        match out.last_mut() {
            Some(prev) if fold => elongate(prev, step),
            _ => out.push(step),
        }
    }
    out
}

fn arrive_step(
    g: &RoadGraph,
    edges: &[u32],
    pieces: &[Vec<[f64; 2]>],
    to: &SnappedWaypoint,
    request: StepRequest<'_>,
) -> RouteStep {
    let last = edges[edges.len() - 1];
    let last_piece = pieces.last().map_or(&[][..], |p| p.as_slice());
    let shape = if last_piece.len() >= 2 {
        last_piece
    } else {
        g.edge_shape(last)
    };
    let bearing_before = arriving_bearing(shape).round();
    let location = to.location_lonlat;
    let modifier = (to.distance_m >= ARRIVE_SIDE_MIN_M).then(|| {
        // Which side of the road the given point lies on, seen in the travel direction.
        let side = (bearing_deg(location, to.input_lonlat) - bearing_before).rem_euclid(360.0);
        if side < 180.0 {
            Modifier::Right
        } else {
            Modifier::Left
        }
    });
    let (name, reference) = names(g, last, request.language);
    RouteStep {
        distance_m: 0.0,
        duration_s: 0.0,
        energy_wh: 0.0,
        geometry: vec![location, location],
        name,
        reference,
        destinations: String::new(),
        exits: String::new(),
        ferry: is_ferry(g, last),
        maneuver: Maneuver {
            location,
            bearing_before,
            bearing_after: 0.0,
            kind: ManeuverType::Arrive,
            modifier,
            exit: None,
        },
        intersections: vec![Intersection {
            location,
            bearings: vec![bearing_u16(bearing_before + 180.0)],
            entry: vec![true],
            in_road: Some(0),
            out_road: None,
            lanes: Vec::new(),
        }],
    }
}

/// The steps of every leg of a route scored with `Include::steps`.
pub fn route_steps(
    g: &RoadGraph,
    route: &super::ScoredRoute,
    waypoints: &[SnappedWaypoint],
    request: StepRequest<'_>,
) -> Vec<Vec<RouteStep>> {
    let mut out = Vec::with_capacity(route.paths.len());
    let mut offset = 0usize;
    let mut base = EdgeMark::default();
    for (li, path) in route.paths.iter().enumerate() {
        let n = path.edges.len();
        let marks = route.edge_marks.get(offset..offset + n).unwrap_or(&[]);
        let steps = match (waypoints.get(li), waypoints.get(li + 1)) {
            (Some(from), Some(to)) if marks.len() == n => {
                leg_steps(g, path, marks, base, from, to, request)
            }
            _ => Vec::new(),
        };
        if let Some(&last) = marks.last() {
            base = last;
        }
        offset += n;
        out.push(steps);
    }
    out
}

/// Countries that drive on the left, as rough boxes `[west, south, east, north]` around
/// those whose extracts ecoroute is used with (Malta, the British Isles, Cyprus); the
/// graph keeps no country, so the location decides.
const LEFT_HAND_BOXES: [[f64; 4]; 3] = [
    [14.0, 35.6, 14.8, 36.2],
    [-11.0, 49.8, 2.0, 61.0],
    [32.0, 34.5, 34.7, 35.8],
];

/// OSRM's `driving_side` at a point: `left` or `right`.
pub fn driving_side(lonlat: [f64; 2]) -> &'static str {
    let [lon, lat] = lonlat;
    let left = LEFT_HAND_BOXES
        .iter()
        .any(|b| lon >= b[0] && lon <= b[2] && lat >= b[1] && lat <= b[3]);
    if left { "left" } else { "right" }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obvious_by_road_class_needs_a_far_better_road_or_a_service_road_beside() {
        // OSRM's PRIORITY_DISTINCTION_FACTOR: primary (4) against residential (10).
        assert!(obvious_by_road_class(
            RoadClass::Primary,
            RoadClass::Primary,
            RoadClass::Residential
        ));
        // Not when we are not on the candidate's class.
        assert!(!obvious_by_road_class(
            RoadClass::Secondary,
            RoadClass::Primary,
            RoadClass::Residential
        ));
        // Secondary (6) against tertiary (8) is no distinction.
        assert!(!obvious_by_road_class(
            RoadClass::Secondary,
            RoadClass::Secondary,
            RoadClass::Tertiary
        ));
        // A real road beside a service road, whatever the priorities.
        assert!(obvious_by_road_class(
            RoadClass::Residential,
            RoadClass::Unclassified,
            RoadClass::Service
        ));
        assert!(!obvious_by_road_class(
            RoadClass::Service,
            RoadClass::Unclassified,
            RoadClass::Service
        ));
    }

    #[test]
    fn ramps_are_links_of_motorways_and_trunks_unless_any_link_counts() {
        assert!(is_ramp_class(RoadClass::TrunkLink, false));
        assert!(!is_ramp_class(RoadClass::PrimaryLink, false));
        assert!(is_ramp_class(RoadClass::PrimaryLink, true));
        assert!(!is_ramp_class(RoadClass::Trunk, true));
        assert!(is_motorway_class(RoadClass::Trunk));
    }

    #[test]
    fn modifiers_follow_osrm_bands() {
        let m = Modifier::from_deviation;
        assert_eq!(m(0.0), Modifier::Straight);
        assert_eq!(m(19.0), Modifier::Straight);
        assert_eq!(m(30.0), Modifier::SlightLeft);
        assert_eq!(m(-30.0), Modifier::SlightRight);
        assert_eq!(m(90.0), Modifier::Left);
        assert_eq!(m(-90.0), Modifier::Right);
        assert_eq!(m(150.0), Modifier::SharpLeft);
        assert_eq!(m(-150.0), Modifier::SharpRight);
        assert_eq!(m(180.0), Modifier::Uturn);
    }

    #[test]
    fn name_changes_are_announced_as_osrm_does() {
        let r = requires_name_announced;
        assert!(!r(("Triq il-Kbira", ""), ("Triq il-Kbira", "")));
        assert!(
            !r(("Main Street", ""), ("Main Street", "A1")),
            "gains a ref"
        );
        assert!(
            !r(("Main Street", "A1"), ("", "A1")),
            "the name ends, the ref goes on"
        );
        assert!(!r(("Main Street", ""), ("", "")), "onto an unnamed road");
        assert!(
            !r(("Main", ""), ("Main Street", "")),
            "one name begins the other"
        );
        assert!(r(("", ""), ("Main Street", "")), "off an unnamed road");
        assert!(r(("Main Street", ""), ("High Street", "")));
        assert!(r(("", "A1"), ("", "A2")), "only refs, and they differ");
        assert!(r(("Main Street", ""), ("", "A1")), "a name becomes a ref");
        assert!(r(("", "A1"), ("Main Street", "")), "a ref becomes a name");
    }

    #[test]
    fn rings_are_typed_as_osrm_does() {
        let named = |n: &str| (n.to_string(), String::new());
        let simple = |bearings: &[f64]| -> Vec<Vec<(u32, f64)>> {
            bearings.iter().map(|&b| vec![(0, b)]).collect()
        };
        let four = simple(&[0.0, 90.0, 180.0, 270.0]);
        let none: Vec<(String, String)> = Vec::new();
        // A ring entered and left at one node is a turn.
        assert_eq!(
            ring_kind_of(false, 40.0, &none, &none, &simple(&[10.0])),
            RingKind::RoundaboutTurn
        );
        // Large and named (a name no road at it shares): a rotary; unnamed: a roundabout.
        let ring = [named("Pjazza")];
        let roads = [named("Triq A"), named("Triq B")];
        assert_eq!(
            ring_kind_of(false, 30.0, &ring, &roads, &four),
            RingKind::Rotary
        );
        assert_eq!(
            ring_kind_of(false, 30.0, &none, &roads, &four),
            RingKind::Roundabout
        );
        // The ring's name is a road's name at it: a roundabout.
        let shared = [named("Pjazza"), named("Triq A")];
        assert_eq!(
            ring_kind_of(false, 30.0, &ring, &shared, &four),
            RingKind::Roundabout
        );
        // Small, four simple well-separated entries: a turn; five: a roundabout.
        assert_eq!(
            ring_kind_of(false, 10.0, &none, &roads, &four),
            RingKind::RoundaboutTurn
        );
        let five = simple(&[0.0, 72.0, 144.0, 216.0, 288.0]);
        assert_eq!(
            ring_kind_of(false, 10.0, &none, &roads, &five),
            RingKind::Roundabout
        );
        // Two entries 20° apart are not distinct enough for a turn.
        assert_eq!(
            ring_kind_of(false, 10.0, &none, &roads, &simple(&[0.0, 20.0])),
            RingKind::Roundabout
        );
        // junction=circular: a rotary when named, otherwise ordinary roads.
        assert_eq!(
            ring_kind_of(true, 10.0, &ring, &roads, &four),
            RingKind::Rotary
        );
        assert_eq!(
            ring_kind_of(true, 50.0, &none, &roads, &four),
            RingKind::Plain
        );
    }

    #[test]
    fn bearings_are_clockwise_from_north() {
        let east = [[14.0, 35.0], [14.001, 35.0]];
        assert!((leaving_bearing(&east) - 90.0).abs() < 0.5);
        assert!((arriving_bearing(&east) - 90.0).abs() < 0.5);
        let north = [[14.0, 35.0], [14.0, 35.001]];
        assert!(leaving_bearing(&north).abs() < 0.5);
    }
}
