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
use crate::geometry::turns::turn_between;
use crate::graph::{NO_EDGE, RoadClass, RoadGraph, edge_flags};

/// How far from a node the bearing of a road is measured.
const BEARING_LOOK_M: f64 = 10.0;
/// Deviation from straight on within which a road counts as going on ahead (for forks,
/// ends of roads and staying on a road that bends at a junction).
const AHEAD_DEG: f64 = 45.0;
/// A roundabout whose ring has a larger radius is announced as a `rotary` (OSRM's
/// threshold).
const ROTARY_MIN_RADIUS_M: f64 = 15.0;
/// A last step shorter than this before the arrival is folded into the one before.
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
    #[serde(rename = "notification")]
    Notification,
}

impl ManeuverType {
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
    for o in g.out_edges(node) {
        let entry = (o != back || leaving == Some(o)) && g.turn_allowed(arriving, o);
        roads.push((
            bearing_u16(leaving_bearing(g.edge_shape(o))),
            entry,
            o == back,
            leaving == Some(o),
        ));
    }
    for &i in g.in_edges_of(node) {
        if g.edge_reverse[i as usize] == NO_EDGE {
            let b = (arriving_bearing(g.edge_shape(i)) + 180.0).rem_euclid(360.0);
            roads.push((bearing_u16(b), false, i == arriving, false));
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

/// Radius of the roundabout ring `start` lies on: its perimeter over 2π.
fn ring_radius_m(g: &RoadGraph, start: u32) -> f64 {
    let mut perimeter = 0.0;
    let mut e = start;
    for _ in 0..256 {
        perimeter += f64::from(g.edge_length_m[e as usize]);
        let head = g.edge_head[e as usize];
        let Some(next) = g
            .out_edges(head)
            .find(|&o| is_roundabout(g, o) && o != g.edge_reverse[e as usize])
        else {
            break;
        };
        if next == start {
            break;
        }
        e = next;
    }
    perimeter / std::f64::consts::TAU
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
    let deviation = turn_between(g.edge_shape(from), g.edge_shape(to)).angle_deg;
    let modifier = Modifier::from_deviation(deviation);
    if to == g.edge_reverse[from as usize] {
        return Some((ManeuverType::Continue, Some(Modifier::Uturn)));
    }
    if is_ferry(g, from) != is_ferry(g, to) {
        return Some((ManeuverType::Notification, Some(modifier)));
    }
    match (is_roundabout(g, from), is_roundabout(g, to)) {
        (false, true) => {
            let kind = if g.has_flag(to, edge_flags::CIRCULAR)
                || ring_radius_m(g, to) > ROTARY_MIN_RADIUS_M
            {
                ManeuverType::Rotary
            } else {
                ManeuverType::Roundabout
            };
            return Some((kind, Some(modifier)));
        }
        (true, true) => return None,
        (true, false) => {
            let kind = if g.has_flag(from, edge_flags::CIRCULAR)
                || ring_radius_m(g, from) > ROTARY_MIN_RADIUS_M
            {
                ManeuverType::ExitRotary
            } else {
                ManeuverType::ExitRoundabout
            };
            return Some((kind, Some(modifier)));
        }
        (false, false) => {}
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
        return Some((ManeuverType::Merge, Some(ramp_modifier)));
    }
    let node = g.edge_head[from as usize];
    let back = g.edge_reverse[from as usize];
    let options: Vec<(u32, f64)> = g
        .out_edges(node)
        .filter(|&o| o != back && g.turn_allowed(from, o))
        .map(|o| {
            (
                o,
                turn_between(g.edge_shape(from), g.edge_shape(o)).angle_deg,
            )
        })
        .collect();
    let here = names(g, from, language);
    let there = names(g, to, language);
    let same_road = here == there;
    if options.len() <= 1 {
        return (!same_road).then_some((ManeuverType::NewName, Some(modifier)));
    }
    let ahead: Vec<&(u32, f64)> = options
        .iter()
        .filter(|(_, d)| d.abs() < AHEAD_DEG)
        .collect();
    if same_road {
        if deviation.abs() < AHEAD_DEG {
            return None;
        }
        return Some((ManeuverType::Continue, Some(modifier)));
    }
    let to_ahead = deviation.abs() < AHEAD_DEG;
    let road_goes_on = ahead
        .iter()
        .any(|(o, _)| *o != to && names(g, *o, language) == here);
    if to_ahead && ahead.len() >= 2 && !road_goes_on {
        let leftmost = ahead.iter().all(|(_, d)| *d <= deviation);
        let rightmost = ahead.iter().all(|(_, d)| *d >= deviation);
        let fork = match (leftmost, rightmost) {
            (true, false) => slight_or(modifier, Modifier::SlightLeft),
            (false, true) => slight_or(modifier, Modifier::SlightRight),
            _ => Modifier::Straight,
        };
        return Some((ManeuverType::Fork, Some(fork)));
    }
    let lefts = options.iter().any(|(_, d)| *d > AHEAD_DEG);
    let rights = options.iter().any(|(_, d)| *d < -AHEAD_DEG);
    if ahead.is_empty() && lefts && rights {
        return Some((ManeuverType::EndOfRoad, Some(modifier)));
    }
    if modifier == Modifier::Straight && here.0.is_empty() && here.1.is_empty() {
        // Off an unnamed road straight on: OSRM names the road it goes on.
        return Some((ManeuverType::NewName, Some(modifier)));
    }
    if modifier == Modifier::Straight && ahead.len() == 1 {
        return Some((ManeuverType::NewName, Some(modifier)));
    }
    Some((ManeuverType::Turn, Some(modifier)))
}

/// A fork keeps a bend's own modifier when sharper than slight.
fn slight_or(modifier: Modifier, slight: Modifier) -> Modifier {
    match modifier {
        Modifier::Straight => slight,
        other => other,
    }
}

/// Links of minor roads (tertiary, secondary) are slip roads, not motorway ramps: OSRM
/// announces turns onto them.
fn is_link_of_minor_road(class: RoadClass) -> bool {
    matches!(class, RoadClass::SecondaryLink | RoadClass::TertiaryLink)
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
    // Where steps start: (edge index, maneuver); the depart first.
    let first_shape = &pieces[0];
    let mut starts: Vec<(usize, Maneuver)> = vec![(
        0,
        Maneuver {
            location: from.location_lonlat,
            bearing_before: 0.0,
            bearing_after: leaving_bearing(first_shape).round(),
            kind: ManeuverType::Depart,
            modifier: None,
            exit: None,
        },
    )];
    let mut exits_passed = 0u32;
    let mut in_roundabout = is_roundabout(g, edges[0]);
    for i in 1..edges.len() {
        let (a, b) = (edges[i - 1], edges[i]);
        if in_roundabout && has_exit(g, a) {
            exits_passed += 1;
        }
        let Some((kind, modifier)) = classify(g, a, b, request.language) else {
            continue;
        };
        let node = g.edge_head[a as usize];
        let maneuver = Maneuver {
            location: g.node_lonlat[node as usize],
            bearing_before: arriving_bearing(g.edge_shape(a)).round(),
            bearing_after: leaving_bearing(g.edge_shape(b)).round(),
            kind,
            modifier,
            exit: None,
        };
        match kind {
            ManeuverType::Roundabout | ManeuverType::Rotary => {
                in_roundabout = true;
                exits_passed = 0;
            }
            ManeuverType::ExitRoundabout | ManeuverType::ExitRotary => {
                in_roundabout = false;
                // The entry's step gets the number of the exit taken, and both the
                // direction from the road in to the road out (OSRM's roundabout modifier).
                if let Some((_, entry)) = starts.iter_mut().rev().find(|(_, m)| {
                    matches!(m.kind, ManeuverType::Roundabout | ManeuverType::Rotary)
                }) {
                    entry.exit = Some(exits_passed.max(1));
                    let turned = (entry.bearing_before - maneuver.bearing_after + 540.0)
                        .rem_euclid(360.0)
                        - 180.0;
                    let overall = Some(Modifier::from_deviation(turned));
                    entry.modifier = overall;
                    starts.push((
                        i,
                        Maneuver {
                            modifier: overall,
                            ..maneuver
                        },
                    ));
                    continue;
                }
            }
            _ => {}
        }
        starts.push((i, maneuver));
    }
    if in_roundabout
        && let Some((_, entry)) = starts
            .iter_mut()
            .rev()
            .find(|(_, m)| matches!(m.kind, ManeuverType::Roundabout | ManeuverType::Rotary))
        && entry.exit.is_none()
    {
        entry.exit = Some(exits_passed + 1);
    }
    let mut steps = Vec::with_capacity(starts.len() + 1);
    for (k, (first, maneuver)) in starts.iter().enumerate() {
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
        let e = edges[*first];
        let (name, reference) = names(g, e, request.language);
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
        for i in (*first).max(1)..end {
            let (a, b) = (edges[i - 1], edges[i]);
            let mut x = intersection_at(g, a, Some(b));
            let is_maneuver = i == *first;
            if !is_maneuver && x.bearings.len() <= 2 {
                continue;
            }
            if is_maneuver && let Some(m) = maneuver.modifier {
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
        steps.push(RouteStep {
            distance_m: lengths[*first..end].iter().sum(),
            duration_s: (after.duration_s - before.duration_s).max(0.0),
            energy_wh: after.energy_wh - before.energy_wh,
            geometry,
            name,
            reference,
            destinations: destinations(g, e),
            exits,
            ferry: is_ferry(g, e),
            maneuver: maneuver.clone(),
            intersections,
        });
    }
    // A turn onto a road whose first metre holds the destination is no step of its own
    // (OSRM drops it too): its figures go to the step before.
    if steps.len() >= 2
        && let Some(last) = steps.last()
        && last.distance_m < MIN_LAST_STEP_M
        && let Some(tail) = steps.pop()
        && let Some(previous) = steps.last_mut()
    {
        previous.distance_m += tail.distance_m;
        previous.duration_s += tail.duration_s;
        previous.energy_wh += tail.energy_wh;
        for p in tail.geometry {
            if previous.geometry.last() != Some(&p) {
                previous.geometry.push(p);
            }
        }
    }
    steps.push(arrive_step(g, edges, &pieces, to, request));
    steps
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
    fn bearings_are_clockwise_from_north() {
        let east = [[14.0, 35.0], [14.001, 35.0]];
        assert!((leaving_bearing(&east) - 90.0).abs() < 0.5);
        assert!((arriving_bearing(&east) - 90.0).abs() < 0.5);
        let north = [[14.0, 35.0], [14.0, 35.001]];
        assert!(leaving_bearing(&north).abs() < 0.5);
    }
}
