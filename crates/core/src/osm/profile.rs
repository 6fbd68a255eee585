//! The car profile: which OSM ways a car may drive, in which directions and how fast, and
//! which OSM nodes are stop controls or barriers. Modelled on OSRM's `car.lua`, reduced to
//! what the energy model needs. Every default is a named constant documented in docs/graph.md
//! ("Car profile").

use crate::vocab::{RoadClass, StopControl, edge_flags};

/// Tags of one element, as borrowed `(key, value)` pairs.
pub type Tags<'a> = [(&'a str, &'a str)];

pub fn tag<'a>(tags: &Tags<'a>, key: &str) -> Option<&'a str> {
    tags.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

/// Access values that close a way (or pass a barrier) to cars, as in OSRM's car profile.
/// `destination` stays open: the car may drive there, it just should not cut through.
const ACCESS_DENIED: [&str; 8] = [
    "no",
    "private",
    "agricultural",
    "forestry",
    "emergency",
    "psv",
    "customers",
    "delivery",
];
const ACCESS_GRANTED: [&str; 5] = ["yes", "permissive", "designated", "destination", "permit"];

/// Most specific access tag first: `motorcar` beats `motor_vehicle` beats `vehicle` beats `access`.
const ACCESS_KEYS: [&str; 4] = ["motorcar", "motor_vehicle", "vehicle", "access"];

/// `Some(true)` when the most specific access tag grants cars, `Some(false)` when it denies
/// them, `None` when no access tag says anything.
pub fn car_access(tags: &Tags) -> Option<bool> {
    for key in ACCESS_KEYS {
        if let Some(value) = tag(tags, key) {
            if ACCESS_DENIED.contains(&value) {
                return Some(false);
            }
            if ACCESS_GRANTED.contains(&value) {
                return Some(true);
            }
        }
    }
    None
}

/// Speed of a ferry with neither a `duration` nor a `maxspeed` tag, docking and
/// manoeuvring included: the Gozo Channel car ferry crosses its 5.3 km in about 25 minutes
/// (12.7 km/h; its sailing speed is about 12 knots, the rest is berthing). OSRM's car
/// profile assumes 5 km/h, which makes that crossing take 64 minutes.
pub const FERRY_DEFAULT_SPEED_KMH: f32 = 13.0;
/// Speed used for `maxspeed=walk` (German Schrittgeschwindigkeit; OSRM uses the same order).
pub const WALK_SPEED_KMH: f32 = 7.0;
/// Speed used for `maxspeed=none` (no legal limit): a practical cruising speed.
pub const NO_LIMIT_SPEED_KMH: f32 = 130.0;
pub const KMH_PER_MPH: f32 = 1.609_344;

/// Class default speed limits, km/h, used when a way has no usable `maxspeed`.
pub fn default_speed_kmh(class: RoadClass) -> f32 {
    match class {
        RoadClass::Motorway => 110.0,
        RoadClass::MotorwayLink => 60.0,
        RoadClass::Trunk => 90.0,
        RoadClass::TrunkLink => 50.0,
        RoadClass::Primary => 70.0,
        RoadClass::PrimaryLink => 50.0,
        RoadClass::Secondary => 60.0,
        RoadClass::SecondaryLink => 50.0,
        RoadClass::Tertiary => 50.0,
        RoadClass::TertiaryLink => 40.0,
        RoadClass::Unclassified => 50.0,
        RoadClass::Residential => 30.0,
        RoadClass::LivingStreet => 10.0,
        RoadClass::Service => 20.0,
        RoadClass::Ferry => FERRY_DEFAULT_SPEED_KMH,
    }
}

pub fn road_class(highway: &str) -> Option<RoadClass> {
    Some(match highway {
        "motorway" => RoadClass::Motorway,
        "motorway_link" => RoadClass::MotorwayLink,
        "trunk" => RoadClass::Trunk,
        "trunk_link" => RoadClass::TrunkLink,
        "primary" => RoadClass::Primary,
        "primary_link" => RoadClass::PrimaryLink,
        "secondary" => RoadClass::Secondary,
        "secondary_link" => RoadClass::SecondaryLink,
        "tertiary" => RoadClass::Tertiary,
        "tertiary_link" => RoadClass::TertiaryLink,
        "unclassified" => RoadClass::Unclassified,
        "residential" => RoadClass::Residential,
        "living_street" => RoadClass::LivingStreet,
        "service" => RoadClass::Service,
        _ => return None,
    })
}

/// Country-code speed limits (`maxspeed=DE:urban`, `zone:maxspeed=FR:rural`, ...), km/h.
/// Values are the national statutory limits for passenger cars.
pub fn country_speed_kmh(code: &str) -> Option<f32> {
    let (country, kind) = code.split_once(':')?;
    let kind = kind.to_ascii_lowercase();
    // Zones such as "DE:zone30" / "DE:zone:30" carry their number.
    if let Some(rest) = kind.strip_prefix("zone") {
        let digits = rest.trim_start_matches(':');
        if let Ok(v) = digits.parse::<f32>() {
            return Some(v);
        }
    }
    let country = country.to_ascii_uppercase();
    let table: &[(&str, f32)] = match country.as_str() {
        "DE" => &[
            ("urban", 50.0),
            ("rural", 100.0),
            ("motorway", NO_LIMIT_SPEED_KMH),
            ("living_street", 7.0),
            ("bicycle_road", 30.0),
            ("trunk", 100.0),
        ],
        "AT" => &[
            ("urban", 50.0),
            ("rural", 100.0),
            ("motorway", 130.0),
            ("trunk", 100.0),
            ("living_street", 5.0),
        ],
        "CH" => &[
            ("urban", 50.0),
            ("rural", 80.0),
            ("trunk", 100.0),
            ("motorway", 120.0),
            ("living_street", 20.0),
        ],
        "FR" => &[
            ("urban", 50.0),
            ("rural", 80.0),
            ("trunk", 110.0),
            ("motorway", 130.0),
            ("living_street", 20.0),
        ],
        "IT" => &[
            ("urban", 50.0),
            ("rural", 90.0),
            ("trunk", 110.0),
            ("motorway", 130.0),
        ],
        "ES" => &[
            ("urban", 50.0),
            ("rural", 90.0),
            ("trunk", 100.0),
            ("motorway", 120.0),
            ("living_street", 20.0),
        ],
        "MT" => &[("urban", 50.0), ("rural", 80.0)],
        "AD" => &[("urban", 50.0), ("rural", 90.0)],
        "LI" => &[("urban", 50.0), ("rural", 80.0)],
        "MC" => &[("urban", 50.0)],
        "FI" => &[
            ("urban", 50.0),
            ("rural", 80.0),
            ("motorway", 120.0),
            ("living_street", 20.0),
        ],
        "NL" => &[
            ("urban", 50.0),
            ("rural", 80.0),
            ("trunk", 100.0),
            ("motorway", 130.0),
        ],
        "BE" => &[
            ("urban", 50.0),
            ("rural", 70.0),
            ("trunk", 120.0),
            ("motorway", 120.0),
        ],
        "GB" | "UK" => &[
            ("nsl_single", 60.0 * KMH_PER_MPH),
            ("nsl_dual", 70.0 * KMH_PER_MPH),
            ("motorway", 70.0 * KMH_PER_MPH),
            ("urban", 30.0 * KMH_PER_MPH),
        ],
        "PL" => &[
            ("urban", 50.0),
            ("rural", 90.0),
            ("trunk", 120.0),
            ("motorway", 140.0),
            ("living_street", 20.0),
        ],
        "RU" => &[
            ("urban", 60.0),
            ("rural", 90.0),
            ("motorway", 110.0),
            ("living_street", 20.0),
        ],
        "US" => &[], // US limits are set per state; fall back to the class default.
        _ => &[],
    };
    table.iter().find(|(k, _)| *k == kind).map(|(_, v)| *v)
}

/// Parses one `maxspeed` value to km/h: `50`, `30 mph`, `none`, `walk`, `DE:urban`,
/// `50;30` (first value). `None` for values that give no number (`signals`, `variable`, junk).
pub fn parse_maxspeed_kmh(value: &str) -> Option<f32> {
    let first = value.split(';').next()?.trim();
    match first {
        "none" | "unlimited" => return Some(NO_LIMIT_SPEED_KMH),
        "walk" => return Some(WALK_SPEED_KMH),
        "" | "signals" | "variable" | "unknown" => return None,
        _ => {}
    }
    if first.contains(':') {
        return country_speed_kmh(first);
    }
    let lower = first.to_ascii_lowercase();
    let (number, factor) = if let Some(n) = lower.strip_suffix("mph") {
        (n.trim(), KMH_PER_MPH)
    } else if let Some(n) = lower.strip_suffix("km/h") {
        (n.trim(), 1.0)
    } else if let Some(n) = lower.strip_suffix("kmh") {
        (n.trim(), 1.0)
    } else if let Some(n) = lower.strip_suffix("knots") {
        (n.trim(), 1.852)
    } else {
        (lower.as_str(), 1.0)
    };
    let v: f32 = number.parse().ok()?;
    (v.is_finite() && v > 0.0 && v <= 300.0).then_some(v * factor)
}

/// Speed limits per direction of a way (relative to its node order).
pub fn way_speeds_kmh(tags: &Tags, class: RoadClass) -> (f32, f32) {
    let both = tag(tags, "maxspeed")
        .and_then(parse_maxspeed_kmh)
        .or_else(|| {
            // Zone tags: the implicit limit the sign at the zone entry sets.
            [
                "zone:maxspeed",
                "maxspeed:type",
                "source:maxspeed",
                "zone:traffic",
            ]
            .iter()
            .find_map(|k| tag(tags, k).and_then(country_speed_kmh))
        })
        .unwrap_or_else(|| default_speed_kmh(class));
    let forward = tag(tags, "maxspeed:forward")
        .and_then(parse_maxspeed_kmh)
        .unwrap_or(both);
    let backward = tag(tags, "maxspeed:backward")
        .and_then(parse_maxspeed_kmh)
        .unwrap_or(both);
    (forward, backward)
}

/// Parses a ferry `duration`: `HH:MM`, `HH:MM:SS`, plain minutes, or ISO 8601 `PT1H30M`.
pub fn parse_duration_s(value: &str) -> Option<f32> {
    let value = value.trim();
    if let Some(iso) = value
        .strip_prefix("PT")
        .or_else(|| value.strip_prefix("pt"))
    {
        let mut total = 0.0f32;
        let mut number = String::new();
        for c in iso.chars() {
            if c.is_ascii_digit() || c == '.' {
                number.push(c);
                continue;
            }
            let n: f32 = number.parse().ok()?;
            number.clear();
            total += n * match c.to_ascii_uppercase() {
                'H' => 3600.0,
                'M' => 60.0,
                'S' => 1.0,
                _ => return None,
            };
        }
        return (number.is_empty() && total > 0.0).then_some(total);
    }
    let parts: Vec<&str> = value.split(':').collect();
    let nums: Option<Vec<f32>> = parts.iter().map(|p| p.trim().parse::<f32>().ok()).collect();
    let nums = nums?;
    let seconds = match nums.as_slice() {
        [m] => m * 60.0,
        [h, m] => h * 3600.0 + m * 60.0,
        [h, m, s] => h * 3600.0 + m * 60.0 + s,
        _ => return None,
    };
    (seconds.is_finite() && seconds > 0.0).then_some(seconds)
}

/// What the car profile makes of one OSM way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WayProfile {
    pub class: RoadClass,
    /// Drivable in node order / against node order.
    pub forward: bool,
    pub backward: bool,
    pub speed_forward_kmh: f32,
    pub speed_backward_kmh: f32,
    /// Crossing time of a ferry from its `duration` tag (whole way).
    pub ferry_duration_s: Option<f32>,
    /// [`edge_flags`] bits except ONEWAY (set per edge by the graph build).
    pub flags: u8,
}

/// Why a way with a `highway` or `route=ferry` tag is not in the graph (for the summary).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WayRejection {
    /// Not a car road at all (footway, track, building, ...): not counted.
    NotARoad,
    AccessDenied,
    Area,
    ReversibleOneway,
}

pub fn way_profile(tags: &Tags) -> Result<WayProfile, WayRejection> {
    let is_ferry = tag(tags, "route") == Some("ferry");
    let class = if is_ferry {
        RoadClass::Ferry
    } else {
        tag(tags, "highway")
            .and_then(road_class)
            .ok_or(WayRejection::NotARoad)?
    };
    if is_ferry {
        // A ferry carries cars unless an access tag forbids it (OSRM car profile).
        if car_access(tags) == Some(false) {
            return Err(WayRejection::AccessDenied);
        }
    } else {
        if car_access(tags) == Some(false) {
            return Err(WayRejection::AccessDenied);
        }
        if tag(tags, "area") == Some("yes") {
            return Err(WayRejection::Area);
        }
        if class == RoadClass::Service && tag(tags, "service") == Some("emergency_access") {
            return Err(WayRejection::AccessDenied);
        }
        if tag(tags, "impassable") == Some("yes") || tag(tags, "status") == Some("impassable") {
            return Err(WayRejection::AccessDenied);
        }
    }
    let roundabout = matches!(tag(tags, "junction"), Some("roundabout" | "circular"));
    let oneway_tag = tag(tags, "oneway:motorcar")
        .or_else(|| tag(tags, "oneway:motor_vehicle"))
        .or_else(|| tag(tags, "oneway"));
    let (forward, backward) = match oneway_tag {
        Some("yes" | "true" | "1") => (true, false),
        Some("-1" | "reverse") => (false, true),
        Some("reversible" | "alternating") => return Err(WayRejection::ReversibleOneway),
        Some("no" | "false" | "0") => (true, true),
        _ if roundabout || class == RoadClass::Motorway => (true, false),
        _ => (true, true),
    };
    let (speed_forward_kmh, speed_backward_kmh, ferry_duration_s) = if is_ferry {
        // The service's own figures first: `duration` (the crossing time, applied by
        // the graph build), else `maxspeed`, else the default.
        let d = tag(tags, "duration").and_then(parse_duration_s);
        let v = tag(tags, "maxspeed")
            .and_then(parse_maxspeed_kmh)
            .filter(|v| *v > 0.0)
            .unwrap_or(FERRY_DEFAULT_SPEED_KMH);
        (v, v, d)
    } else {
        let (f, b) = way_speeds_kmh(tags, class);
        (f, b, None)
    };
    let mut flags = 0u8;
    if is_ferry {
        flags |= edge_flags::FERRY;
    }
    if roundabout {
        flags |= edge_flags::ROUNDABOUT;
        if tag(tags, "junction") == Some("circular") {
            flags |= edge_flags::CIRCULAR;
        }
    }
    if tag(tags, "bridge").is_some_and(|v| v != "no") {
        flags |= edge_flags::BRIDGE;
    }
    if tag(tags, "tunnel").is_some_and(|v| v != "no") {
        flags |= edge_flags::TUNNEL;
    }
    if tag(tags, "toll") == Some("yes") {
        flags |= edge_flags::TOLL;
    }
    Ok(WayProfile {
        class,
        forward,
        backward,
        speed_forward_kmh,
        speed_backward_kmh,
        ferry_duration_s,
        flags,
    })
}

/// Which direction of travel along a way a node's control applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum ControlDirection {
    /// Traffic moving in the way's node order.
    Forward = 0,
    Backward = 1,
    /// Both directions (signals, level crossings, explicit `direction=both`).
    Both = 2,
    /// A sign without a usable direction: applied to the direction approaching the nearest
    /// intersection (see the graph build).
    Unspecified = 3,
}

/// `stop=all` / `stop=minor` on a stop sign at an intersection node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum StopScope {
    Unspecified = 0,
    All = 1,
    Minor = 2,
}

/// A stop-control node as tagged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeControl {
    pub kind: StopControl,
    pub direction: ControlDirection,
    pub scope: StopScope,
}

fn parse_direction(value: Option<&str>) -> ControlDirection {
    match value {
        Some("forward") => ControlDirection::Forward,
        Some("backward") => ControlDirection::Backward,
        Some("both" | "all") => ControlDirection::Both,
        _ => ControlDirection::Unspecified,
    }
}

/// The stop control a node carries, if any. Signals take precedence over signs on the same
/// node (a signalised junction tagged with both is driven as signalised).
pub fn node_control(tags: &Tags) -> Option<NodeControl> {
    let highway = tag(tags, "highway");
    let make = |kind, direction, scope| {
        Some(NodeControl {
            kind,
            direction,
            scope,
        })
    };
    if highway == Some("traffic_signals") {
        let d = parse_direction(
            tag(tags, "traffic_signals:direction").or_else(|| tag(tags, "direction")),
        );
        // Signals without a direction work for every approach.
        let d = if d == ControlDirection::Unspecified {
            ControlDirection::Both
        } else {
            d
        };
        return make(StopControl::TrafficSignals, d, StopScope::Unspecified);
    }
    if highway == Some("crossing") && tag(tags, "crossing") == Some("traffic_signals")
        || tag(tags, "crossing") == Some("traffic_signals") && highway.is_none()
    {
        return make(
            StopControl::SignalledCrossing,
            ControlDirection::Both,
            StopScope::Unspecified,
        );
    }
    if highway == Some("stop") || highway == Some("give_way") {
        let kind = if highway == Some("stop") {
            StopControl::Stop
        } else {
            StopControl::GiveWay
        };
        let scope = match tag(tags, "stop") {
            Some("all") => StopScope::All,
            Some("minor") => StopScope::Minor,
            _ => StopScope::Unspecified,
        };
        return make(kind, parse_direction(tag(tags, "direction")), scope);
    }
    if highway == Some("mini_roundabout") {
        return make(
            StopControl::MiniRoundabout,
            ControlDirection::Both,
            StopScope::All,
        );
    }
    if tag(tags, "railway") == Some("level_crossing") {
        return make(
            StopControl::LevelCrossing,
            ControlDirection::Both,
            StopScope::Unspecified,
        );
    }
    None
}

/// Barriers a car passes (OSRM car profile's whitelist); any other `barrier=*` blocks unless
/// an access tag grants cars.
const PASSABLE_BARRIERS: [&str; 12] = [
    "cattle_grid",
    "border_control",
    "toll_booth",
    "sally_port",
    "gate",
    "lift_gate",
    "no",
    "entrance",
    "height_restrictor",
    "arch",
    "kerb",
    "speed_camera",
];

/// Whether a node is a barrier that blocks cars.
pub fn node_blocks_cars(tags: &Tags) -> bool {
    let Some(barrier) = tag(tags, "barrier") else {
        return false;
    };
    match car_access(tags) {
        Some(false) => true,
        Some(true) => false,
        None => !PASSABLE_BARRIERS.contains(&barrier),
    }
}

/// Restriction kind from a `restriction=` value.
pub fn restriction_kind(value: &str) -> Option<crate::vocab::RestrictionKind> {
    if value.starts_with("no_") {
        Some(crate::vocab::RestrictionKind::No)
    } else if value.starts_with("only_") {
        Some(crate::vocab::RestrictionKind::Only)
    } else {
        None
    }
}

/// The turn a restriction value names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TurnDirection {
    Left,
    Right,
    Straight,
    UTurn,
}

impl TurnDirection {
    /// Whether a signed turn angle (+ = left, degrees) is this kind of turn. The bands
    /// overlap on purpose: a fork at 40° may be "straight on" or "left".
    pub fn matches(self, angle_deg: f64) -> bool {
        match self {
            TurnDirection::Left => (20.0..=175.0).contains(&angle_deg),
            TurnDirection::Right => (-175.0..=-20.0).contains(&angle_deg),
            TurnDirection::Straight => angle_deg.abs() <= 50.0,
            TurnDirection::UTurn => angle_deg.abs() >= 120.0,
        }
    }
}

/// `no_left_turn` → left, `only_straight_on` → straight, `no_u_turn` → U-turn; `None` for
/// values naming no turn (`no_entry`, `no_exit`).
pub fn restriction_turn(value: &str) -> Option<TurnDirection> {
    let rest = value
        .strip_prefix("no_")
        .or_else(|| value.strip_prefix("only_"))?;
    match rest {
        "left_turn" => Some(TurnDirection::Left),
        "right_turn" => Some(TurnDirection::Right),
        "straight_on" => Some(TurnDirection::Straight),
        "u_turn" => Some(TurnDirection::UTurn),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maxspeed_forms() {
        assert_eq!(parse_maxspeed_kmh("50"), Some(50.0));
        assert!((parse_maxspeed_kmh("30 mph").unwrap() - 48.28).abs() < 0.01);
        assert_eq!(parse_maxspeed_kmh("none"), Some(NO_LIMIT_SPEED_KMH));
        assert_eq!(parse_maxspeed_kmh("walk"), Some(WALK_SPEED_KMH));
        assert_eq!(parse_maxspeed_kmh("DE:urban"), Some(50.0));
        assert_eq!(parse_maxspeed_kmh("FR:rural"), Some(80.0));
        assert_eq!(parse_maxspeed_kmh("DE:zone30"), Some(30.0));
        assert_eq!(parse_maxspeed_kmh("50;30"), Some(50.0));
        assert_eq!(parse_maxspeed_kmh("signals"), None);
        assert_eq!(parse_maxspeed_kmh("fast"), None);
        assert_eq!(parse_maxspeed_kmh("XX:urban"), None);
    }

    #[test]
    fn speeds_per_direction_and_zone() {
        let t = [
            ("highway", "primary"),
            ("maxspeed", "70"),
            ("maxspeed:backward", "50"),
        ];
        assert_eq!(way_speeds_kmh(&t, RoadClass::Primary), (70.0, 50.0));
        let t = [("highway", "residential"), ("zone:maxspeed", "DE:30")];
        assert_eq!(way_speeds_kmh(&t, RoadClass::Residential).0, 30.0);
        let t = [("highway", "residential")];
        assert_eq!(way_speeds_kmh(&t, RoadClass::Residential).0, 30.0);
    }

    #[test]
    fn oneway_rules() {
        let p = way_profile(&[("highway", "residential"), ("oneway", "-1")]).unwrap();
        assert!(!p.forward && p.backward);
        let p = way_profile(&[("highway", "motorway")]).unwrap();
        assert!(p.forward && !p.backward);
        let p = way_profile(&[("highway", "motorway"), ("oneway", "no")]).unwrap();
        assert!(p.forward && p.backward);
        let p = way_profile(&[("highway", "tertiary"), ("junction", "roundabout")]).unwrap();
        assert!(p.forward && !p.backward && p.flags & edge_flags::ROUNDABOUT != 0);
        assert_eq!(
            way_profile(&[("highway", "service"), ("access", "private")]),
            Err(WayRejection::AccessDenied)
        );
        assert!(
            way_profile(&[
                ("highway", "service"),
                ("access", "no"),
                ("motorcar", "yes")
            ])
            .is_ok()
        );
        assert_eq!(
            way_profile(&[("highway", "footway")]),
            Err(WayRejection::NotARoad)
        );
    }

    #[test]
    fn ferries() {
        let p = way_profile(&[("route", "ferry"), ("duration", "00:25")]).unwrap();
        assert_eq!(p.class, RoadClass::Ferry);
        assert_eq!(p.ferry_duration_s, Some(1500.0));
        let p = way_profile(&[("route", "ferry"), ("maxspeed", "30")]).unwrap();
        assert_eq!((p.speed_forward_kmh, p.ferry_duration_s), (30.0, None));
        let p = way_profile(&[("route", "ferry")]).unwrap();
        assert_eq!(p.speed_forward_kmh, FERRY_DEFAULT_SPEED_KMH);
        assert!(p.flags & edge_flags::FERRY != 0);
        assert_eq!(
            way_profile(&[("route", "ferry"), ("motor_vehicle", "no")]),
            Err(WayRejection::AccessDenied)
        );
        assert_eq!(parse_duration_s("PT1H30M"), Some(5400.0));
        assert_eq!(parse_duration_s("1:02:03"), Some(3723.0));
        assert_eq!(parse_duration_s("45"), Some(2700.0));
        assert_eq!(parse_duration_s("soon"), None);
    }

    #[test]
    fn node_controls() {
        let c = node_control(&[("highway", "stop"), ("direction", "backward")]).unwrap();
        assert_eq!(
            (c.kind, c.direction),
            (StopControl::Stop, ControlDirection::Backward)
        );
        let c = node_control(&[("highway", "traffic_signals")]).unwrap();
        assert_eq!(c.direction, ControlDirection::Both);
        let c = node_control(&[
            ("highway", "traffic_signals"),
            ("traffic_signals:direction", "forward"),
        ])
        .unwrap();
        assert_eq!(c.direction, ControlDirection::Forward);
        let c = node_control(&[("highway", "crossing"), ("crossing", "traffic_signals")]).unwrap();
        assert_eq!(c.kind, StopControl::SignalledCrossing);
        let c = node_control(&[("railway", "level_crossing")]).unwrap();
        assert_eq!(c.kind, StopControl::LevelCrossing);
        let c = node_control(&[("highway", "stop"), ("stop", "all")]).unwrap();
        assert_eq!(c.scope, StopScope::All);
        assert!(node_control(&[("highway", "crossing")]).is_none());
    }

    #[test]
    fn restriction_turns() {
        assert_eq!(restriction_turn("no_left_turn"), Some(TurnDirection::Left));
        assert_eq!(
            restriction_turn("only_straight_on"),
            Some(TurnDirection::Straight)
        );
        assert_eq!(restriction_turn("no_u_turn"), Some(TurnDirection::UTurn));
        assert_eq!(restriction_turn("no_entry"), None);
        assert!(TurnDirection::Left.matches(90.0) && !TurnDirection::Left.matches(-90.0));
        assert!(TurnDirection::Right.matches(-85.0) && !TurnDirection::Right.matches(5.0));
        assert!(TurnDirection::Straight.matches(-8.0) && !TurnDirection::Straight.matches(90.0));
        assert!(TurnDirection::UTurn.matches(178.0) && !TurnDirection::UTurn.matches(60.0));
    }

    #[test]
    fn barriers() {
        assert!(node_blocks_cars(&[("barrier", "bollard")]));
        assert!(!node_blocks_cars(&[("barrier", "gate")]));
        assert!(node_blocks_cars(&[
            ("barrier", "gate"),
            ("access", "private")
        ]));
        assert!(!node_blocks_cars(&[
            ("barrier", "bollard"),
            ("motor_vehicle", "yes")
        ]));
    }
}
