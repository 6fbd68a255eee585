//! Road vocabulary: what a stretch of road is (class, flags, curves) and what stands at its end.

use serde::{Deserialize, Serialize};

/// `u32::MAX` marks "no such edge" in index arrays such as [`RoadGraph::edge_reverse`].
pub const NO_EDGE: u32 = u32::MAX;

/// OSM highway class of an edge (ferries have their own class).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum RoadClass {
    Motorway = 0,
    MotorwayLink = 1,
    Trunk = 2,
    TrunkLink = 3,
    Primary = 4,
    PrimaryLink = 5,
    Secondary = 6,
    SecondaryLink = 7,
    Tertiary = 8,
    TertiaryLink = 9,
    Unclassified = 10,
    Residential = 11,
    LivingStreet = 12,
    Service = 13,
    Ferry = 14,
}

impl RoadClass {
    pub const ALL: [RoadClass; 15] = [
        RoadClass::Motorway,
        RoadClass::MotorwayLink,
        RoadClass::Trunk,
        RoadClass::TrunkLink,
        RoadClass::Primary,
        RoadClass::PrimaryLink,
        RoadClass::Secondary,
        RoadClass::SecondaryLink,
        RoadClass::Tertiary,
        RoadClass::TertiaryLink,
        RoadClass::Unclassified,
        RoadClass::Residential,
        RoadClass::LivingStreet,
        RoadClass::Service,
        RoadClass::Ferry,
    ];

    pub fn from_u8(value: u8) -> Option<Self> {
        Self::ALL.get(usize::from(value)).copied()
    }
}

/// A control that makes (or may make) a vehicle stop at the end of an edge, in the
/// edge's direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum StopControl {
    None = 0,
    Stop = 1,
    GiveWay = 2,
    TrafficSignals = 3,
    /// A pedestrian crossing with its own signals (`crossing=traffic_signals`).
    SignalledCrossing = 4,
    LevelCrossing = 5,
    MiniRoundabout = 6,
}

impl StopControl {
    pub const ALL: [StopControl; 7] = [
        StopControl::None,
        StopControl::Stop,
        StopControl::GiveWay,
        StopControl::TrafficSignals,
        StopControl::SignalledCrossing,
        StopControl::LevelCrossing,
        StopControl::MiniRoundabout,
    ];

    pub fn from_u8(value: u8) -> Option<Self> {
        Self::ALL.get(usize::from(value)).copied()
    }

    /// The snake_case name used in JSON summaries and GeoJSON (`stop`, `give_way`, ...).
    pub fn name(self) -> &'static str {
        match self {
            StopControl::None => "none",
            StopControl::Stop => "stop",
            StopControl::GiveWay => "give_way",
            StopControl::TrafficSignals => "traffic_signals",
            StopControl::SignalledCrossing => "signalled_crossing",
            StopControl::LevelCrossing => "level_crossing",
            StopControl::MiniRoundabout => "mini_roundabout",
        }
    }
}

/// Bit flags of an edge (`RoadGraph::edge_flags`).
pub mod edge_flags {
    pub const FERRY: u8 = 1 << 0;
    pub const ROUNDABOUT: u8 = 1 << 1;
    pub const BRIDGE: u8 = 1 << 2;
    pub const TUNNEL: u8 = 1 << 3;
    /// The way is one-way (this edge has no reverse twin).
    pub const ONEWAY: u8 = 1 << 4;
    pub const TOLL: u8 = 1 << 5;
    /// `junction=circular`: a rotary-like circle (also ROUNDABOUT), which OSRM announces
    /// as a `rotary` rather than a `roundabout`.
    pub const CIRCULAR: u8 = 1 << 6;
}

/// Which way a curve bends, seen in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Side {
    Left = 0,
    Right = 1,
}

/// A curve along an edge, in the edge's direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EdgeCurve {
    /// Where the middle of the curve lies, from the edge's start.
    pub offset_m: f32,
    /// Length of the curved part (arc plus easements).
    pub arc_length_m: f32,
    pub radius_m: f32,
    /// Total heading change, always positive; `side` gives the direction.
    pub angle_deg: f32,
    pub side: Side,
}

/// `No`: the turn from `from_edge` to `to_edge` at `via_node` is forbidden. `Only`: from
/// `from_edge` at `via_node`, `to_edge` is the only turn allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum RestrictionKind {
    No = 0,
    Only = 1,
}
