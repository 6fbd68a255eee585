//! Charging stations on the road graph: from the extract (`amenity=charging_station`,
//! see [`crate::osm::stations`]) and from a user's GeoJSON file of Point features
//! ([`read_geojson`]), each snapped to the nearest drivable road once, when it is added.
//!
//! Stations are part of the graph file (section `ChargingStations`, format 4); their
//! texts (id, name, operator, sockets) live in the graph's string table.

use std::path::{Path, PathBuf};

use crate::graph::snap::SnapIndex;
use crate::osm::OsmData;
use crate::osm::stations::{StationPlace, StationTags, parse_power_kw};
use crate::vocab::LonLat;

use super::RoadGraph;

/// A station farther than this from every drivable road is left out (a charger in a
/// car park is usually within a few tens of metres of the street that serves it).
pub const MAX_STATION_SNAP_M: f64 = 250.0;
/// Planning power of a station whose output is not tagged: the common public AC post
/// (type 2 at 11 kW; many give 22 kW, but a car's on-board AC charger often takes 11).
pub const UNKNOWN_STATION_POWER_KW: f64 = 11.0;

/// A charging station as stored in the graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargingStation {
    /// String ids (into the graph's string table): `node/<id>` or `way/<id>` for the
    /// extract's, `geojson:<feature id>` for a file's; name, operator and sockets (empty
    /// string 0 when untagged).
    pub id: u32,
    pub name: u32,
    pub operator: u32,
    pub sockets: u32,
    /// Where the station was mapped.
    pub lonlat: [f64; 2],
    /// The snapped point on the road, and the directed edge and offset it lies on.
    pub road_lonlat: [f64; 2],
    pub edge: u32,
    pub offset_m: f32,
    /// The most any socket gives, kW; 0 when unknown (then
    /// [`UNKNOWN_STATION_POWER_KW`] is planned with).
    pub power_kw: f32,
    /// Cars at once; 0 when unknown.
    pub capacity: u32,
}

impl ChargingStation {
    /// The power a stop here is planned with, kW.
    pub fn planning_power_kw(&self) -> f64 {
        if self.power_kw > 0.0 {
            f64::from(self.power_kw)
        } else {
            UNKNOWN_STATION_POWER_KW
        }
    }
}

/// A station before snapping.
#[derive(Debug, Clone, PartialEq)]
pub struct StationInput {
    pub id: String,
    pub lonlat: [f64; 2],
    pub tags: StationTags,
}

/// What adding stations did.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StationSummary {
    /// Stations offered (the extract's, or a file's features).
    pub found: u64,
    /// Snapped and stored.
    pub kept: u64,
    /// Farther than [`MAX_STATION_SNAP_M`] from any road (or a way with no node in the
    /// extract): left out.
    pub off_road: u64,
    /// With a tagged output power.
    pub with_power: u64,
}

/// The extract's stations, ways placed at the centroid of their nodes.
pub fn from_osm(data: &OsmData) -> (Vec<StationInput>, u64) {
    let mut out = Vec::with_capacity(data.charging_stations.len());
    let mut unplaced = 0;
    for s in &data.charging_stations {
        let lonlat = match &s.place {
            StationPlace::Node(p) => Some(*p),
            StationPlace::Way(refs) => centroid(refs.iter().filter_map(|&r| data.node_lonlat(r))),
        };
        match lonlat {
            Some(lonlat) => out.push(StationInput {
                id: s.id.clone(),
                lonlat,
                tags: s.tags.clone(),
            }),
            None => unplaced += 1,
        }
    }
    (out, unplaced)
}

/// Mean of the points (a closed way's first node repeats at its end: counted once).
fn centroid(points: impl Iterator<Item = [f64; 2]>) -> Option<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = points.collect();
    if pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    if pts.is_empty() {
        return None;
    }
    let n = pts.len() as f64;
    let (x, y) = pts
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
    Some([x / n, y / n])
}

impl RoadGraph {
    /// Appends a string to the string table (not deduplicated) and returns its id.
    fn push_string(&mut self, text: &str) -> u32 {
        if self.string_start.is_empty() {
            self.string_start.push(0);
        }
        if text.is_empty() && self.string_start.len() > 1 {
            return 0;
        }
        self.string_bytes.extend_from_slice(text.as_bytes());
        self.string_start.push(self.string_bytes.len() as u32);
        (self.string_start.len() - 2) as u32
    }

    /// Snaps `stations` to the nearest drivable road and stores them; see
    /// [`StationSummary`].
    pub fn add_charging_stations(&mut self, stations: &[StationInput]) -> StationSummary {
        let mut summary = StationSummary {
            found: stations.len() as u64,
            ..StationSummary::default()
        };
        if stations.is_empty() || self.num_edges() == 0 {
            summary.off_road = summary.found;
            return summary;
        }
        if self.string_start.is_empty() {
            // String 0 is the empty one.
            self.push_string("");
        }
        let index = SnapIndex::new(self);
        for s in stations {
            let Ok(snap) = index.snap(
                self,
                LonLat::new(s.lonlat[0], s.lonlat[1]),
                MAX_STATION_SNAP_M,
            ) else {
                summary.off_road += 1;
                continue;
            };
            let power_kw = s.tags.power_kw.unwrap_or(0.0) as f32;
            summary.with_power += u64::from(power_kw > 0.0);
            let station = ChargingStation {
                id: self.push_string(&s.id),
                name: self.push_string(&s.tags.name),
                operator: self.push_string(&s.tags.operator),
                sockets: self.push_string(&s.tags.sockets),
                lonlat: s.lonlat,
                road_lonlat: snap.point_lonlat,
                edge: snap.edge,
                offset_m: snap.offset_m as f32,
                power_kw,
                capacity: s.tags.capacity,
            };
            self.charging_stations.push(station);
            summary.kept += 1;
        }
        summary
    }

    pub(super) fn validate_stations(&self) -> Result<(), String> {
        let strings = self.string_start.len().saturating_sub(1);
        for s in &self.charging_stations {
            if [s.id, s.name, s.operator, s.sockets]
                .iter()
                .any(|&id| id as usize >= strings.max(1))
            {
                return Err("a charging station refers to a string out of range".into());
            }
            if s.edge as usize >= self.num_edges() {
                return Err("a charging station lies on an edge out of range".into());
            }
            if !(s.power_kw.is_finite() && s.power_kw >= 0.0) {
                return Err("a charging station has an invalid power".into());
            }
        }
        Ok(())
    }
}

/// Why a stations file cannot be used. Each names the file, and the feature (by its
/// position in `features`, and its `id` when it has one).
#[derive(Debug, thiserror::Error)]
pub enum StationFileError {
    #[error("cannot read charging stations file {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not valid JSON: {message}")]
    Json { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    NotACollection { path: PathBuf, message: String },
    #[error("{path}: feature {index}{id}: {message}")]
    Feature {
        path: PathBuf,
        index: usize,
        /// ` ("<id>")` or empty.
        id: String,
        message: String,
    },
}

/// Reads a GeoJSON `FeatureCollection` of `Point` features, one per station. Properties
/// (all optional): `name`, `operator` (strings), `power_kw` (number, or an OSM-style
/// string such as `"50 kW"`), `capacity` (whole number), `sockets` (string). A feature's
/// `id` (or `properties.id`) names it; otherwise its position does.
pub fn read_geojson(path: &Path) -> Result<Vec<StationInput>, StationFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| StationFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_geojson(&text, path)
}

/// [`read_geojson`] on text; `path` only names the file in errors.
pub fn parse_geojson(text: &str, path: &Path) -> Result<Vec<StationInput>, StationFileError> {
    use serde_json::Value;
    let root: Value = serde_json::from_str(text).map_err(|e| StationFileError::Json {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let not_collection = |message: &str| StationFileError::NotACollection {
        path: path.to_path_buf(),
        message: message.to_string(),
    };
    if root.get("type").and_then(Value::as_str) != Some("FeatureCollection") {
        return Err(not_collection(
            "the top level must be a GeoJSON FeatureCollection (\"type\": \"FeatureCollection\")",
        ));
    }
    let features = root
        .get("features")
        .and_then(Value::as_array)
        .ok_or_else(|| not_collection("\"features\" must be an array"))?;
    let mut out = Vec::with_capacity(features.len());
    for (index, f) in features.iter().enumerate() {
        let props = f.get("properties").cloned().unwrap_or(Value::Null);
        let given_id = f
            .get("id")
            .or_else(|| props.get("id"))
            .and_then(|v| match v {
                Value::String(s) => Some(s.clone()),
                Value::Number(n) => Some(n.to_string()),
                _ => None,
            });
        let fail = |message: String| StationFileError::Feature {
            path: path.to_path_buf(),
            index,
            id: given_id
                .as_ref()
                .map(|i| format!(" (\"{i}\")"))
                .unwrap_or_default(),
            message,
        };
        if f.get("type").and_then(Value::as_str) != Some("Feature") {
            return Err(fail("not a GeoJSON Feature (\"type\": \"Feature\")".into()));
        }
        let geometry = f
            .get("geometry")
            .filter(|g| !g.is_null())
            .ok_or_else(|| fail("has no geometry".into()))?;
        let kind = geometry.get("type").and_then(Value::as_str).unwrap_or("");
        if kind != "Point" {
            return Err(fail(format!(
                "geometry is {}, a station must be a Point",
                if kind.is_empty() {
                    "missing its type"
                } else {
                    kind
                }
            )));
        }
        let coords: Vec<f64> = geometry
            .get("coordinates")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_f64).collect())
            .unwrap_or_default();
        let [lon, lat] = coords
            .get(..2)
            .and_then(|c| <[f64; 2]>::try_from(c).ok())
            .ok_or_else(|| fail("coordinates must be [longitude, latitude] numbers".into()))?;
        let in_range = lon.is_finite()
            && lat.is_finite()
            && (-180.0..=180.0).contains(&lon)
            && (-90.0..=90.0).contains(&lat);
        if !in_range {
            return Err(fail(format!(
                "coordinates [{lon}, {lat}] are not a longitude in [-180, 180] and a latitude in [-90, 90]"
            )));
        }
        let text = |key: &str| -> Result<String, StationFileError> {
            match props.get(key) {
                None | Some(Value::Null) => Ok(String::new()),
                Some(Value::String(s)) => Ok(s.trim().to_string()),
                Some(other) => Err(fail(format!(
                    "properties.{key} must be a string, got {other}"
                ))),
            }
        };
        let power_kw = match props.get("power_kw") {
            None | Some(Value::Null) => None,
            Some(Value::Number(n)) => match n.as_f64() {
                Some(p) if p > 0.0 && p <= 1000.0 => Some(p),
                _ => {
                    return Err(fail(format!(
                        "properties.power_kw {n} is not in (0, 1000] kW"
                    )));
                }
            },
            Some(Value::String(s)) => Some(parse_power_kw(s).ok_or_else(|| {
                fail(format!(
                    "properties.power_kw \"{s}\" is not a power such as \"50 kW\""
                ))
            })?),
            Some(other) => {
                return Err(fail(format!(
                    "properties.power_kw must be a number of kW, got {other}"
                )));
            }
        };
        let capacity = match props.get("capacity") {
            None | Some(Value::Null) => 0,
            Some(v) => v
                .as_u64()
                .and_then(|c| u32::try_from(c).ok())
                .ok_or_else(|| fail(format!("properties.capacity {v} is not a whole number")))?,
        };
        out.push(StationInput {
            id: format!(
                "geojson:{}",
                given_id.clone().unwrap_or_else(|| index.to_string())
            ),
            lonlat: [lon, lat],
            tags: StationTags {
                name: text("name")?,
                operator: text("operator")?,
                sockets: text("sockets")?,
                power_kw,
                capacity,
            },
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<StationInput>, StationFileError> {
        parse_geojson(text, Path::new("s.geojson"))
    }

    #[test]
    fn points_with_properties_are_read() {
        let s = parse(
            r#"{"type": "FeatureCollection", "features": [
              {"type": "Feature", "id": "a1", "geometry": {"type": "Point", "coordinates": [14.5, 35.9]},
               "properties": {"name": "Hub", "power_kw": 150, "capacity": 4}},
              {"type": "Feature", "geometry": {"type": "Point", "coordinates": [14.4, 35.8]},
               "properties": {"power_kw": "22 kW"}}]}"#,
        )
        .unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].id, "geojson:a1");
        assert_eq!(s[0].tags.power_kw, Some(150.0));
        assert_eq!(s[0].tags.capacity, 4);
        assert_eq!(s[1].id, "geojson:1");
        assert_eq!(s[1].tags.power_kw, Some(22.0));
    }

    #[test]
    fn bad_features_are_named() {
        let err = |t: &str| parse(t).unwrap_err().to_string();
        assert!(err("[1, 2]").contains("FeatureCollection"));
        assert!(err("{nope").contains("not valid JSON"));
        let e = err(r#"{"type": "FeatureCollection", "features": [
              {"type": "Feature", "geometry": {"type": "Point", "coordinates": [14.5, 35.9]}},
              {"type": "Feature", "id": "x", "geometry": {"type": "LineString", "coordinates": [[1, 2], [3, 4]]}}]}"#);
        assert!(
            e.contains("feature 1 (\"x\")") && e.contains("LineString"),
            "{e}"
        );
        let e = err(r#"{"type": "FeatureCollection", "features": [
              {"type": "Feature", "geometry": {"type": "Point", "coordinates": [200, 35.9]}}]}"#);
        assert!(e.contains("feature 0") && e.contains("longitude"), "{e}");
        let e = err(r#"{"type": "FeatureCollection", "features": [
              {"type": "Feature", "geometry": {"type": "Point", "coordinates": [14, 35]},
               "properties": {"power_kw": -3}}]}"#);
        assert!(e.contains("power_kw"), "{e}");
    }

    #[test]
    fn way_centroids_skip_the_repeated_first_node() {
        let c = centroid([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 0.0]].into_iter());
        assert_eq!(c, Some([1.0, 1.0]));
        assert_eq!(centroid(std::iter::empty()), None);
    }
}
