//! OpenStreetMap ingest: reads `.osm.pbf` (and OSM XML for hand-written fixtures) into
//! the car-routable ways, nodes, stop controls and turn restrictions the graph needs.
//!
//! Both readers feed the same [`Collector`], element by element, so a fixture written as
//! OSM XML goes through exactly the profile rules a real PBF extract does.

pub mod labels;
pub mod pbf;
pub mod profile;
pub mod stations;
pub mod xml;

use std::path::{Path, PathBuf};

pub use labels::WayLabels;

use crate::vocab::RestrictionKind;
use profile::{NodeControl, Tags, WayProfile, WayRejection};

#[derive(Debug, thiserror::Error)]
pub enum OsmError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not a valid OSM PBF file: {message}")]
    Pbf { path: PathBuf, message: String },
    #[error("{path}: invalid OSM XML at line {line}: {message}")]
    Xml {
        path: PathBuf,
        line: usize,
        message: String,
    },
}

/// The kind of a relation member.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MemberType {
    Node,
    Way,
    Relation,
}

/// A car-drivable way (road or ferry) as read, with its node references in OSM order.
#[derive(Debug, Clone, PartialEq)]
pub struct OsmWay {
    pub id: i64,
    pub profile: WayProfile,
    pub refs: Vec<i64>,
    /// Name, ref, destination signs and lanes, for turn-by-turn steps.
    pub labels: WayLabels,
}

/// The via member of a turn restriction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Via {
    Node(i64),
    Way(i64),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OsmRestriction {
    pub relation_id: i64,
    pub kind: RestrictionKind,
    /// The turn the value names (`no_left_turn` → left), used where the ways alone do not
    /// say which turn is meant.
    pub turn: Option<profile::TurnDirection>,
    pub from_way: i64,
    pub via: Via,
    pub to_way: i64,
}

/// Counters of what the reader saw and set aside.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct ReadStats {
    pub nodes_read: u64,
    pub ways_read: u64,
    pub relations_read: u64,
    pub drivable_ways: u64,
    pub ferry_ways: u64,
    pub ways_access_denied: u64,
    pub ways_area: u64,
    pub ways_reversible: u64,
    pub restrictions_via_node: u64,
    /// Via-way restrictions: counted, not applied.
    pub restrictions_via_way_skipped: u64,
    /// Restrictions for other vehicles, conditional, `except` cars, or malformed.
    pub restrictions_other_skipped: u64,
}

/// Everything the graph build needs from an extract, sorted by OSM id (so the output does
/// not depend on the order the reader delivered blocks in).
#[derive(Debug, Clone, Default)]
pub struct OsmData {
    /// All nodes, sorted by id; `node_lonlat[i]` belongs to `node_ids[i]`.
    pub node_ids: Vec<i64>,
    pub node_lonlat: Vec<[f64; 2]>,
    /// Stop-control nodes, sorted by id.
    pub controls: Vec<(i64, NodeControl)>,
    /// Barrier nodes that block cars, sorted.
    pub barriers: Vec<i64>,
    /// Drivable ways, sorted by id.
    pub ways: Vec<OsmWay>,
    /// Via-node restrictions, sorted by relation id.
    pub restrictions: Vec<OsmRestriction>,
    /// `highway=motorway_junction` nodes with a `ref` or `name`: `(id, ref, name)`, sorted.
    pub exits: Vec<(i64, String, String)>,
    /// `amenity=charging_station` nodes and ways, sorted by id.
    pub charging_stations: Vec<stations::OsmStation>,
    pub stats: ReadStats,
}

impl OsmData {
    /// Coordinates of a node, if the extract has it.
    pub fn node_lonlat(&self, id: i64) -> Option<[f64; 2]> {
        self.node_ids
            .binary_search(&id)
            .ok()
            .map(|i| self.node_lonlat[i])
    }

    pub fn node_index(&self, id: i64) -> Option<usize> {
        self.node_ids.binary_search(&id).ok()
    }
}

/// Receives elements from a reader and keeps what the car graph needs. Readers working in
/// parallel each fill their own collector and [`merge`](Collector::merge) them.
#[derive(Debug, Default)]
pub struct Collector {
    data: OsmData,
}

impl Collector {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn node(&mut self, id: i64, lon: f64, lat: f64, tags: &Tags) {
        self.data.stats.nodes_read += 1;
        self.data.node_ids.push(id);
        self.data.node_lonlat.push([lon, lat]);
        if tags.is_empty() {
            return;
        }
        if let Some(control) = profile::node_control(tags) {
            self.data.controls.push((id, control));
        }
        if profile::node_blocks_cars(tags) {
            self.data.barriers.push(id);
        }
        if stations::is_charging_station(tags) {
            self.data.charging_stations.push(stations::OsmStation {
                id: format!("node/{id}"),
                place: stations::StationPlace::Node([lon, lat]),
                tags: stations::station_tags(tags),
            });
        }
        if profile::tag(tags, "highway") == Some("motorway_junction") {
            let text = |key| profile::tag(tags, key).unwrap_or("").trim().to_string();
            let (reference, name) = (text("ref"), text("name"));
            if !reference.is_empty() || !name.is_empty() {
                self.data.exits.push((id, reference, name));
            }
        }
    }

    pub fn way(&mut self, id: i64, refs: impl Iterator<Item = i64>, tags: &Tags) {
        self.data.stats.ways_read += 1;
        if stations::is_charging_station(tags) {
            self.data.charging_stations.push(stations::OsmStation {
                id: format!("way/{id}"),
                place: stations::StationPlace::Way(refs.collect()),
                tags: stations::station_tags(tags),
            });
            return;
        }
        match profile::way_profile(tags) {
            Ok(profile) => {
                self.data.stats.drivable_ways += 1;
                if profile.class == crate::vocab::RoadClass::Ferry {
                    self.data.stats.ferry_ways += 1;
                }
                self.data.ways.push(OsmWay {
                    id,
                    profile,
                    refs: refs.collect(),
                    labels: WayLabels::from_tags(tags),
                });
            }
            Err(WayRejection::NotARoad) => {}
            Err(WayRejection::AccessDenied) => self.data.stats.ways_access_denied += 1,
            Err(WayRejection::Area) => self.data.stats.ways_area += 1,
            Err(WayRejection::ReversibleOneway) => self.data.stats.ways_reversible += 1,
        }
    }

    /// `members` are `(type, id, role)`.
    pub fn relation(&mut self, id: i64, members: &[(MemberType, i64, &str)], tags: &Tags) {
        self.data.stats.relations_read += 1;
        if profile::tag(tags, "type") != Some("restriction") {
            return;
        }
        let stats = &mut self.data.stats;
        // `restriction=` applies to all vehicles; `restriction:motorcar` and
        // `restriction:motor_vehicle` to cars; other `restriction:*` (hgv, bus, ...) do not.
        let value = profile::tag(tags, "restriction:motorcar")
            .or_else(|| profile::tag(tags, "restriction:motor_vehicle"))
            .or_else(|| profile::tag(tags, "restriction"));
        let except_cars = profile::tag(tags, "except").is_some_and(|e| {
            e.split(';')
                .any(|v| matches!(v.trim(), "motorcar" | "motor_vehicle"))
        });
        let turn = value.and_then(profile::restriction_turn);
        let Some(kind) = value.and_then(profile::restriction_kind) else {
            stats.restrictions_other_skipped += 1;
            return;
        };
        if except_cars {
            stats.restrictions_other_skipped += 1;
            return;
        }
        let mut from = None;
        let mut to = None;
        let mut via = None;
        let mut vias = 0;
        for &(ty, member, role) in members {
            match (role, ty) {
                ("from", MemberType::Way) => from = Some(member),
                ("to", MemberType::Way) => to = Some(member),
                ("via", MemberType::Node) => {
                    via = Some(Via::Node(member));
                    vias += 1;
                }
                ("via", MemberType::Way) => {
                    via = Some(Via::Way(member));
                    vias += 1;
                }
                _ => {}
            }
        }
        match (from, via, to) {
            (Some(_), Some(Via::Way(_)), Some(_)) => stats.restrictions_via_way_skipped += 1,
            (Some(_), _, Some(_)) if vias > 1 => stats.restrictions_via_way_skipped += 1,
            (Some(from_way), Some(via @ Via::Node(_)), Some(to_way)) => {
                stats.restrictions_via_node += 1;
                self.data.restrictions.push(OsmRestriction {
                    relation_id: id,
                    kind,
                    turn,
                    from_way,
                    via,
                    to_way,
                });
            }
            _ => stats.restrictions_other_skipped += 1,
        }
    }

    pub fn merge(mut self, other: Collector) -> Collector {
        let (a, b) = (&mut self.data, other.data);
        a.node_ids.extend(b.node_ids);
        a.node_lonlat.extend(b.node_lonlat);
        a.controls.extend(b.controls);
        a.barriers.extend(b.barriers);
        a.ways.extend(b.ways);
        a.restrictions.extend(b.restrictions);
        a.exits.extend(b.exits);
        a.charging_stations.extend(b.charging_stations);
        let (s, t) = (&mut a.stats, b.stats);
        s.nodes_read += t.nodes_read;
        s.ways_read += t.ways_read;
        s.relations_read += t.relations_read;
        s.drivable_ways += t.drivable_ways;
        s.ferry_ways += t.ferry_ways;
        s.ways_access_denied += t.ways_access_denied;
        s.ways_area += t.ways_area;
        s.ways_reversible += t.ways_reversible;
        s.restrictions_via_node += t.restrictions_via_node;
        s.restrictions_via_way_skipped += t.restrictions_via_way_skipped;
        s.restrictions_other_skipped += t.restrictions_other_skipped;
        self
    }

    /// Sorts everything by OSM id; duplicate ids keep the first occurrence.
    pub fn finish(self) -> OsmData {
        let mut d = self.data;
        let already_sorted = d.node_ids.windows(2).all(|w| w[0] < w[1]);
        if !already_sorted {
            let mut order: Vec<u32> = (0..d.node_ids.len() as u32).collect();
            order.sort_by_key(|&i| (d.node_ids[i as usize], i));
            order.dedup_by_key(|i| d.node_ids[*i as usize]);
            d.node_ids = order.iter().map(|&i| d.node_ids[i as usize]).collect();
            d.node_lonlat = order.iter().map(|&i| d.node_lonlat[i as usize]).collect();
        }
        d.controls.sort_by_key(|c| c.0);
        d.controls.dedup_by_key(|c| c.0);
        d.barriers.sort_unstable();
        d.barriers.dedup();
        d.ways.sort_by_key(|w| w.id);
        d.ways.dedup_by_key(|w| w.id);
        d.restrictions.sort_by_key(|r| r.relation_id);
        d.exits.sort_by_key(|x| x.0);
        d.exits.dedup_by_key(|x| x.0);
        d.charging_stations.sort_by(|a, b| a.id.cmp(&b.id));
        d.charging_stations.dedup_by(|a, b| a.id == b.id);
        d
    }
}

/// Reads an extract, choosing the reader by file name (`.osm`/`.xml` is OSM XML, anything
/// else PBF).
pub fn read_extract(path: &Path) -> Result<OsmData, OsmError> {
    let name = path.to_string_lossy().to_ascii_lowercase();
    if name.ends_with(".osm") || name.ends_with(".xml") {
        xml::read_xml(path)
    } else {
        pbf::read_pbf(path)
    }
}
