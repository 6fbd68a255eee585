//! The graph file: a versioned little-endian binary format, written and read as flat arrays
//! (no per-edge serialisation), so loading a country takes a few milliseconds.
//!
//! Layout (all integers little-endian):
//!
//! ```text
//! magic        8 bytes  "ECOGRAPH"
//! version      u32      FORMAT_VERSION
//! flags        u32      bit 0: has elevation
//! source       32 bytes sha256 of the OSM extract the graph was built from
//! options_len  u32      then options_len bytes of build options as JSON
//! counts      16 × u64  nodes, edges, shape points, curves, restrictions, then the
//!                       lengths of edge_label, labels, label_lang_start, label_langs,
//!                       exits, string_start, string_bytes (names, see `names`), the
//!                       number of charging stations (see `stations`), the lengths of
//!                       dropped_road_start, dropped_road_lonlat and shape_osm_id
//! header_crc   u32      CRC-32 (IEEE) of every byte before it
//! sections     u32      number of sections, then per section:
//!                         id u32, byte length u64, the bytes (one flat array)
//! checksum     u32      CRC-32 (IEEE) of every byte before it
//! ```
//!
//! Sections come in a fixed order (see [`Section`]); each holds one array of the
//! [`RoadGraph`], element after element, and its length follows from the counts. The header
//! has its own checksum so that, once it is intact, the expected file size is known: a
//! shorter file is reported as truncated, a damaged one as a checksum mismatch, another
//! version as such, and arrays that do not fit together as corrupt.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::names::{EdgeLabel, NodeExit};
use super::{EdgeCurve, RestrictionKind, RoadClass, RoadGraph, Side, StopControl, TurnRestriction};

pub const MAGIC: &[u8; 8] = b"ECOGRAPH";
/// 2: adds the nested-dissection rank of every edge (section `EdgeRank`).
/// 3: adds road names and signs (sections `EdgeLabel` to `StringBytes`).
/// 4: adds charging stations (section `ChargingStations`).
/// 5: adds the roads the build dropped as disconnected (sections `DroppedRoadStart`,
/// `DroppedRoadLonLat`), so a point on one can be told so.
/// 6: adds the OSM node id of every shape point (section `ShapeOsmId`), for OSRM's
/// `annotations=nodes`.
pub const FORMAT_VERSION: u32 = 6;
const FLAG_ELEVATION: u32 = 1;

#[derive(Debug, thiserror::Error)]
pub enum GraphFileError {
    #[error("cannot read graph file {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write graph file {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is not an ecoroute graph file (bad magic bytes)")]
    NotAGraph { path: PathBuf },
    #[error(
        "{path} has graph format version {found}, this ecoroute reads version {expected}: rebuild it with `ecoroute build`"
    )]
    WrongVersion {
        path: PathBuf,
        found: u32,
        expected: u32,
    },
    #[error(
        "{path} is truncated: {what} needs {needed} bytes at offset {offset}, the file has {len}"
    )]
    Truncated {
        path: PathBuf,
        what: String,
        needed: u64,
        offset: u64,
        len: u64,
    },
    #[error("{path} is corrupt: checksum mismatch (stored {stored:08x}, computed {computed:08x})")]
    Checksum {
        path: PathBuf,
        stored: u32,
        computed: u32,
    },
    #[error("{path} is corrupt: {message}")]
    Corrupt { path: PathBuf, message: String },
}

/// Options of a build; they are recorded in the graph file's header.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BuildOptions {
    /// Folder of SRTM `.hgt` tiles; without it the graph has no elevation.
    pub srtm_dir: Option<std::path::PathBuf>,
    /// Keep the smoothed DEM's grades even where a road would be steeper than its class is
    /// built to (`elevation::profile::design_max_grade`): for a DEM accurate to a metre or
    /// so (LiDAR), not for SRTM, whose errors on valley sides exceed the roads' grades.
    #[serde(default)]
    pub unlimited_grades: bool,
}

/// What the header says about where a graph came from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct GraphMeta {
    /// sha256 of the OSM extract.
    pub source_sha256: [u8; 32],
    pub options: BuildOptions,
}

impl GraphMeta {
    pub fn source_sha256_hex(&self) -> String {
        self.source_sha256
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }
}

/// The arrays of the file, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
enum Section {
    NodeLonLat = 1,
    NodeOsmId,
    FirstOut,
    EdgeTail,
    EdgeHead,
    EdgeLength,
    EdgeSpeed,
    EdgeDuration,
    EdgeClass,
    EdgeFlags,
    EdgeWayId,
    EdgeEndControl,
    EdgeReverse,
    EdgeShapeStart,
    ShapeLonLat,
    ShapeElevation,
    EdgeCurveStart,
    Curves,
    Restrictions,
    FirstIn,
    InEdges,
    EdgeRank,
    EdgeLabel,
    Labels,
    LabelLangStart,
    LabelLangs,
    Exits,
    StringStart,
    StringBytes,
    ChargingStations,
    DroppedRoadStart,
    DroppedRoadLonLat,
    ShapeOsmId,
}

const SECTIONS: [Section; 33] = [
    Section::NodeLonLat,
    Section::NodeOsmId,
    Section::FirstOut,
    Section::EdgeTail,
    Section::EdgeHead,
    Section::EdgeLength,
    Section::EdgeSpeed,
    Section::EdgeDuration,
    Section::EdgeClass,
    Section::EdgeFlags,
    Section::EdgeWayId,
    Section::EdgeEndControl,
    Section::EdgeReverse,
    Section::EdgeShapeStart,
    Section::ShapeLonLat,
    Section::ShapeElevation,
    Section::EdgeCurveStart,
    Section::Curves,
    Section::Restrictions,
    Section::FirstIn,
    Section::InEdges,
    Section::EdgeRank,
    Section::EdgeLabel,
    Section::Labels,
    Section::LabelLangStart,
    Section::LabelLangs,
    Section::Exits,
    Section::StringStart,
    Section::StringBytes,
    Section::ChargingStations,
    Section::DroppedRoadStart,
    Section::DroppedRoadLonLat,
    Section::ShapeOsmId,
];

const COUNTS: usize = 16;
/// id, name, operator, sockets (u32 each), lon/lat, road lon/lat (f64 each), edge u32,
/// offset f32, power f32, capacity u32.
const STATION_BYTES: usize = 64;
const LABEL_BYTES: usize = 20;
const LANG_BYTES: usize = 8;
const EXIT_BYTES: usize = 12;

const CURVE_BYTES: usize = 20;
const RESTRICTION_BYTES: usize = 16;

fn put_u32s(out: &mut Vec<u8>, v: &[u32]) {
    out.reserve(v.len() * 4);
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}
fn put_f32s(out: &mut Vec<u8>, v: &[f32]) {
    out.reserve(v.len() * 4);
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}
fn put_i64s(out: &mut Vec<u8>, v: &[i64]) {
    out.reserve(v.len() * 8);
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}
fn put_lonlats(out: &mut Vec<u8>, v: &[[f64; 2]]) {
    out.reserve(v.len() * 16);
    for p in v {
        out.extend_from_slice(&p[0].to_le_bytes());
        out.extend_from_slice(&p[1].to_le_bytes());
    }
}

impl RoadGraph {
    /// The file's bytes (what [`RoadGraph::write_to`] writes).
    pub fn to_bytes(&self, meta: &GraphMeta) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        let flags = if self.shape_elevation_m.is_empty() {
            0
        } else {
            FLAG_ELEVATION
        };
        out.extend_from_slice(&flags.to_le_bytes());
        out.extend_from_slice(&meta.source_sha256);
        // BuildOptions serialises infallibly (plain fields), so an error cannot occur here;
        // fall back to an empty object rather than panic.
        let options = serde_json::to_vec(&meta.options).unwrap_or_else(|_| b"{}".to_vec());
        out.extend_from_slice(&(options.len() as u32).to_le_bytes());
        out.extend_from_slice(&options);
        for count in [
            self.num_nodes(),
            self.num_edges(),
            self.shape_lonlat.len(),
            self.curves.len(),
            self.restrictions.len(),
            self.edge_label.len(),
            self.labels.len(),
            self.label_lang_start.len(),
            self.label_langs.len(),
            self.exits.len(),
            self.string_start.len(),
            self.string_bytes.len(),
            self.charging_stations.len(),
            self.dropped_road_start.len(),
            self.dropped_road_lonlat.len(),
            self.shape_osm_id.len(),
        ] {
            out.extend_from_slice(&(count as u64).to_le_bytes());
        }
        let header_crc = crc32fast::hash(&out);
        out.extend_from_slice(&header_crc.to_le_bytes());
        out.extend_from_slice(&(SECTIONS.len() as u32).to_le_bytes());
        let mut body = Vec::new();
        for section in SECTIONS {
            body.clear();
            self.section_bytes(section, &mut body);
            out.extend_from_slice(&(section as u32).to_le_bytes());
            out.extend_from_slice(&(body.len() as u64).to_le_bytes());
            out.extend_from_slice(&body);
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    fn section_bytes(&self, section: Section, out: &mut Vec<u8>) {
        match section {
            Section::NodeLonLat => put_lonlats(out, &self.node_lonlat),
            Section::NodeOsmId => put_i64s(out, &self.node_osm_id),
            Section::FirstOut => put_u32s(out, &self.first_out),
            Section::EdgeTail => put_u32s(out, &self.edge_tail),
            Section::EdgeHead => put_u32s(out, &self.edge_head),
            Section::EdgeLength => put_f32s(out, &self.edge_length_m),
            Section::EdgeSpeed => put_f32s(out, &self.edge_speed_kmh),
            Section::EdgeDuration => put_f32s(out, &self.edge_duration_s),
            Section::EdgeClass => out.extend(self.edge_class.iter().map(|&c| c as u8)),
            Section::EdgeFlags => out.extend_from_slice(&self.edge_flags),
            Section::EdgeWayId => put_i64s(out, &self.edge_way_id),
            Section::EdgeEndControl => out.extend(self.edge_end_control.iter().map(|&c| c as u8)),
            Section::EdgeReverse => put_u32s(out, &self.edge_reverse),
            Section::EdgeShapeStart => put_u32s(out, &self.edge_shape_start),
            Section::ShapeLonLat => put_lonlats(out, &self.shape_lonlat),
            Section::ShapeElevation => put_f32s(out, &self.shape_elevation_m),
            Section::EdgeCurveStart => put_u32s(out, &self.edge_curve_start),
            Section::Curves => {
                out.reserve(self.curves.len() * CURVE_BYTES);
                for c in &self.curves {
                    for v in [c.offset_m, c.arc_length_m, c.radius_m, c.angle_deg] {
                        out.extend_from_slice(&v.to_le_bytes());
                    }
                    out.extend_from_slice(&(c.side as u32).to_le_bytes());
                }
            }
            Section::Restrictions => {
                out.reserve(self.restrictions.len() * RESTRICTION_BYTES);
                for r in &self.restrictions {
                    for v in [r.from_edge, r.via_node, r.to_edge, r.kind as u32] {
                        out.extend_from_slice(&v.to_le_bytes());
                    }
                }
            }
            Section::FirstIn => put_u32s(out, &self.first_in),
            Section::InEdges => put_u32s(out, &self.in_edges),
            Section::EdgeRank => put_u32s(out, &self.edge_rank),
            Section::EdgeLabel => put_u32s(out, &self.edge_label),
            Section::Labels => {
                out.reserve(self.labels.len() * LABEL_BYTES);
                for l in &self.labels {
                    let ids = [
                        l.name,
                        l.reference,
                        l.destination,
                        l.destination_ref,
                        l.turn_lanes,
                    ];
                    put_u32s(out, &ids);
                }
            }
            Section::LabelLangStart => put_u32s(out, &self.label_lang_start),
            Section::LabelLangs => {
                for pair in &self.label_langs {
                    put_u32s(out, pair);
                }
            }
            Section::Exits => {
                for x in &self.exits {
                    put_u32s(out, &[x.node, x.reference, x.name]);
                }
            }
            Section::StringStart => put_u32s(out, &self.string_start),
            Section::StringBytes => out.extend_from_slice(&self.string_bytes),
            Section::DroppedRoadStart => put_u32s(out, &self.dropped_road_start),
            Section::DroppedRoadLonLat => put_lonlats(out, &self.dropped_road_lonlat),
            Section::ShapeOsmId => put_i64s(out, &self.shape_osm_id),
            Section::ChargingStations => {
                out.reserve(self.charging_stations.len() * STATION_BYTES);
                for s in &self.charging_stations {
                    put_u32s(out, &[s.id, s.name, s.operator, s.sockets]);
                    put_lonlats(out, &[s.lonlat, s.road_lonlat]);
                    put_u32s(out, &[s.edge]);
                    put_f32s(out, &[s.offset_m, s.power_kw]);
                    put_u32s(out, &[s.capacity]);
                }
            }
        }
    }

    /// Writes the graph file (to a temporary file first, then renamed into place, so a
    /// crash never leaves half a graph under the final name).
    pub fn write_to(&self, path: &Path, meta: &GraphMeta) -> Result<(), GraphFileError> {
        let bytes = self.to_bytes(meta);
        let err = |source| GraphFileError::Write {
            path: path.to_path_buf(),
            source,
        };
        let mut tmp_name = path.as_os_str().to_owned();
        tmp_name.push(".tmp");
        let tmp = PathBuf::from(tmp_name);
        {
            let mut f = std::fs::File::create(&tmp).map_err(err)?;
            f.write_all(&bytes).map_err(err)?;
            f.sync_all().map_err(err)?;
        }
        std::fs::rename(&tmp, path).map_err(err)
    }

    /// Loads a graph file, checking version, checksum and the arrays' consistency.
    pub fn load(path: &Path) -> Result<RoadGraph, GraphFileError> {
        Self::load_with_meta(path).map(|(g, _)| g)
    }

    pub fn load_with_meta(path: &Path) -> Result<(RoadGraph, GraphMeta), GraphFileError> {
        let bytes = std::fs::read(path).map_err(|source| GraphFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Parses a graph file's bytes; `path` only names the file in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<(RoadGraph, GraphMeta), GraphFileError> {
        let mut r = ByteReader {
            bytes,
            pos: 0,
            path,
        };
        let magic = r.take(8, "magic")?;
        if magic != MAGIC {
            return Err(GraphFileError::NotAGraph {
                path: path.to_path_buf(),
            });
        }
        let version = r.u32("format version")?;
        if version != FORMAT_VERSION {
            return Err(GraphFileError::WrongVersion {
                path: path.to_path_buf(),
                found: version,
                expected: FORMAT_VERSION,
            });
        }
        let header = parse_header(&mut r)?;
        let expected = header.file_len(r.pos);
        if (bytes.len() as u64) < expected {
            return Err(GraphFileError::Truncated {
                path: path.to_path_buf(),
                what: "the sections the header announces".into(),
                needed: expected,
                offset: 0,
                len: bytes.len() as u64,
            });
        }
        if bytes.len() as u64 > expected {
            return Err(r.corrupt(format!(
                "{} bytes after the end the header announces",
                bytes.len() as u64 - expected
            )));
        }
        let (content, crc_bytes) = bytes.split_at(bytes.len() - 4);
        let stored = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
        let computed = crc32fast::hash(content);
        if stored != computed {
            return Err(GraphFileError::Checksum {
                path: path.to_path_buf(),
                stored,
                computed,
            });
        }
        let mut r = ByteReader {
            bytes: content,
            pos: r.pos,
            path,
        };
        let (g, meta) = parse_sections(&mut r, header)?;
        if r.pos != content.len() {
            return Err(r.corrupt(format!(
                "{} bytes after the last section",
                content.len() - r.pos
            )));
        }
        g.validate().map_err(|message| r.corrupt(message))?;
        Ok((g, meta))
    }

    /// Checks that the arrays fit together (lengths, CSR offsets, ids in range). `Err` names
    /// the first problem.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.num_nodes();
        let m = self.num_edges();
        let same = |name: &str, len: usize, want: usize| {
            if len == want {
                Ok(())
            } else {
                Err(format!("{name} has {len} entries, expected {want}"))
            }
        };
        same("node_osm_id", self.node_osm_id.len(), n)?;
        same("first_out", self.first_out.len(), n + 1)?;
        same("first_in", self.first_in.len(), n + 1)?;
        same("edge_tail", self.edge_tail.len(), m)?;
        same("edge_length_m", self.edge_length_m.len(), m)?;
        same("edge_speed_kmh", self.edge_speed_kmh.len(), m)?;
        same("edge_duration_s", self.edge_duration_s.len(), m)?;
        same("edge_class", self.edge_class.len(), m)?;
        same("edge_flags", self.edge_flags.len(), m)?;
        same("edge_way_id", self.edge_way_id.len(), m)?;
        same("edge_end_control", self.edge_end_control.len(), m)?;
        same("edge_reverse", self.edge_reverse.len(), m)?;
        same("edge_shape_start", self.edge_shape_start.len(), m + 1)?;
        same("edge_curve_start", self.edge_curve_start.len(), m + 1)?;
        same("in_edges", self.in_edges.len(), m)?;
        // Empty on a graph assembled in memory without an order (`ecoroute build` always
        // stores one; the hierarchy computes one when it is missing).
        if !self.edge_rank.is_empty() {
            same("edge_rank", self.edge_rank.len(), m)?;
        }
        self.validate_names()?;
        self.validate_stations()?;
        self.validate_dropped_roads()?;
        let mut ranked = vec![false; m];
        for &r in &self.edge_rank {
            match ranked.get_mut(r as usize) {
                Some(seen) if !*seen => *seen = true,
                _ => return Err(format!("edge_rank is not a permutation (rank {r})")),
            }
        }
        if !self.shape_osm_id.is_empty() {
            same(
                "shape_osm_id",
                self.shape_osm_id.len(),
                self.shape_lonlat.len(),
            )?;
        }
        if !self.shape_elevation_m.is_empty() {
            same(
                "shape_elevation_m",
                self.shape_elevation_m.len(),
                self.shape_lonlat.len(),
            )?;
        }
        let offsets = |name: &str, v: &[u32], end: usize| -> Result<(), String> {
            if v.first().copied().unwrap_or(0) != 0
                || v.windows(2).any(|w| w[0] > w[1])
                || v.last().map(|&x| x as usize) != Some(end)
            {
                return Err(format!(
                    "{name} is not a valid offset array ending at {end}"
                ));
            }
            Ok(())
        };
        offsets("first_out", &self.first_out, m)?;
        offsets("first_in", &self.first_in, m)?;
        offsets(
            "edge_shape_start",
            &self.edge_shape_start,
            self.shape_lonlat.len(),
        )?;
        offsets(
            "edge_curve_start",
            &self.edge_curve_start,
            self.curves.len(),
        )?;
        for e in 0..m {
            let (t, h) = (self.edge_tail[e] as usize, self.edge_head[e] as usize);
            if t >= n || h >= n {
                return Err(format!("edge {e} refers to a node out of range"));
            }
            if !(self.first_out[t] as usize..self.first_out[t + 1] as usize).contains(&e) {
                return Err(format!("edge {e} is not in its tail's adjacency"));
            }
            let r = self.edge_reverse[e];
            if r != super::NO_EDGE && (r as usize >= m || self.edge_reverse[r as usize] != e as u32)
            {
                return Err(format!("edge {e} has an inconsistent reverse twin"));
            }
            let (s0, s1) = (self.edge_shape_start[e], self.edge_shape_start[e + 1]);
            if s1 < s0 + 2 {
                return Err(format!("edge {e} has fewer than two shape points"));
            }
        }
        for (i, &e) in self.in_edges.iter().enumerate() {
            let e = e as usize;
            if e >= m {
                return Err(format!("in_edges[{i}] is out of range"));
            }
            let h = self.edge_head[e] as usize;
            if !(self.first_in[h] as usize..self.first_in[h + 1] as usize).contains(&i) {
                return Err(format!("in_edges[{i}] is not under its head node"));
            }
        }
        for r in &self.restrictions {
            if r.from_edge as usize >= m || r.to_edge as usize >= m || r.via_node as usize >= n {
                return Err("a turn restriction refers to an edge or node out of range".into());
            }
        }
        if self
            .restrictions
            .windows(2)
            .any(|w| w[0].via_node > w[1].via_node)
        {
            return Err("turn restrictions are not sorted by via node".into());
        }
        Ok(())
    }
}

struct ByteReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> ByteReader<'a> {
    fn truncated(&self, what: &str, needed: usize) -> GraphFileError {
        GraphFileError::Truncated {
            path: self.path.to_path_buf(),
            what: what.to_string(),
            needed: needed as u64,
            offset: self.pos as u64,
            len: self.bytes.len() as u64,
        }
    }

    fn corrupt(&self, message: String) -> GraphFileError {
        GraphFileError::Corrupt {
            path: self.path.to_path_buf(),
            message,
        }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], GraphFileError> {
        if self.bytes.len() - self.pos < n {
            return Err(self.truncated(what, n));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn u32(&mut self, what: &str) -> Result<u32, GraphFileError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, what: &str) -> Result<u64, GraphFileError> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
}

/// Longest build-options JSON a file may carry; a larger length field is damage.
const MAX_OPTIONS_LEN: usize = 1 << 20;

/// The header after the version: what the sections hold.
struct Header {
    flags: u32,
    meta: GraphMeta,
    counts: [usize; COUNTS],
}

impl Header {
    fn section_layout(&self, section: Section) -> (usize, usize) {
        let [
            nodes,
            edges,
            shape_points,
            curves,
            restrictions,
            edge_labels,
            labels,
            lang_starts,
            langs,
            exits,
            string_starts,
            string_bytes,
            stations,
            dropped_starts,
            dropped_points,
            shape_ids,
        ] = self.counts;
        match section {
            Section::NodeLonLat => (16, nodes),
            Section::NodeOsmId => (8, nodes),
            Section::FirstOut | Section::FirstIn => (4, nodes + 1),
            Section::EdgeTail
            | Section::EdgeHead
            | Section::EdgeLength
            | Section::EdgeSpeed
            | Section::EdgeDuration
            | Section::EdgeReverse
            | Section::InEdges
            | Section::EdgeRank => (4, edges),
            Section::EdgeClass | Section::EdgeFlags | Section::EdgeEndControl => (1, edges),
            Section::EdgeWayId => (8, edges),
            Section::EdgeShapeStart | Section::EdgeCurveStart => (4, edges + 1),
            Section::ShapeLonLat => (16, shape_points),
            Section::ShapeElevation => (
                4,
                if self.flags & FLAG_ELEVATION != 0 {
                    shape_points
                } else {
                    0
                },
            ),
            Section::Curves => (CURVE_BYTES, curves),
            Section::Restrictions => (RESTRICTION_BYTES, restrictions),
            Section::EdgeLabel => (4, edge_labels),
            Section::Labels => (LABEL_BYTES, labels),
            Section::LabelLangStart => (4, lang_starts),
            Section::LabelLangs => (LANG_BYTES, langs),
            Section::Exits => (EXIT_BYTES, exits),
            Section::StringStart => (4, string_starts),
            Section::StringBytes => (1, string_bytes),
            Section::ChargingStations => (STATION_BYTES, stations),
            Section::DroppedRoadStart => (4, dropped_starts),
            Section::DroppedRoadLonLat => (16, dropped_points),
            Section::ShapeOsmId => (8, shape_ids),
        }
    }

    /// Size of the whole file, given where the header ended.
    fn file_len(&self, header_len: usize) -> u64 {
        let sections: u64 = SECTIONS
            .iter()
            .map(|&s| {
                let (elem, count) = self.section_layout(s);
                12 + (elem as u64).saturating_mul(count as u64)
            })
            .fold(0u64, u64::saturating_add);
        // Header, section count, sections, checksum.
        (header_len as u64)
            .saturating_add(4)
            .saturating_add(sections)
            .saturating_add(4)
    }
}

fn parse_header(r: &mut ByteReader<'_>) -> Result<Header, GraphFileError> {
    let flags = r.u32("flags")?;
    let mut source_sha256 = [0u8; 32];
    source_sha256.copy_from_slice(r.take(32, "source checksum")?);
    let options_len = r.u32("options length")? as usize;
    if options_len > MAX_OPTIONS_LEN {
        return Err(r.corrupt(format!("build options length {options_len} is implausible")));
    }
    let options_json = r.take(options_len, "build options")?;
    let mut counts = [0usize; COUNTS];
    for (c, what) in counts.iter_mut().zip([
        "node count",
        "edge count",
        "shape point count",
        "curve count",
        "restriction count",
        "edge label count",
        "label count",
        "label language offset count",
        "translated name count",
        "exit count",
        "string offset count",
        "string byte count",
        "charging station count",
        "dropped road offset count",
        "dropped road point count",
        "shape node id count",
    ]) {
        *c = usize::try_from(r.u64(what)?).map_err(|_| r.corrupt(format!("{what} too large")))?;
    }
    let header_end = r.pos;
    let stored = r.u32("header checksum")?;
    let computed = crc32fast::hash(&r.bytes[..header_end]);
    if stored != computed {
        return Err(GraphFileError::Checksum {
            path: r.path.to_path_buf(),
            stored,
            computed,
        });
    }
    let options: BuildOptions = serde_json::from_slice(options_json)
        .map_err(|e| r.corrupt(format!("build options are not valid JSON: {e}")))?;
    Ok(Header {
        flags,
        meta: GraphMeta {
            source_sha256,
            options,
        },
        counts,
    })
}

fn parse_sections(
    r: &mut ByteReader<'_>,
    header: Header,
) -> Result<(RoadGraph, GraphMeta), GraphFileError> {
    let section_count = r.u32("section count")? as usize;
    if section_count != SECTIONS.len() {
        return Err(r.corrupt(format!(
            "{section_count} sections, expected {}",
            SECTIONS.len()
        )));
    }
    let [_, _, _, curves, restrictions, ..] = header.counts;
    let mut g = RoadGraph::default();
    for section in SECTIONS {
        let id = r.u32("section id")?;
        if id != section as u32 {
            return Err(r.corrupt(format!(
                "section {id} where section {} ({section:?}) was expected",
                section as u32
            )));
        }
        let len = r.u64("section length")?;
        let len = usize::try_from(len).map_err(|_| r.corrupt("section too long".into()))?;
        let name = format!("section {section:?}");
        let data = r.take(len, &name)?;
        let (elem, count) = header.section_layout(section);
        if data.len() != elem * count {
            return Err(r.corrupt(format!(
                "{name} has {} bytes, expected {} ({count} × {elem})",
                data.len(),
                elem * count
            )));
        }
        let u32s = || -> Vec<u32> {
            data.chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let f32s = || -> Vec<f32> {
            data.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let i64s = || -> Vec<i64> {
            data.chunks_exact(8)
                .map(|c| {
                    let mut a = [0u8; 8];
                    a.copy_from_slice(c);
                    i64::from_le_bytes(a)
                })
                .collect()
        };
        let lonlats = || -> Vec<[f64; 2]> {
            data.chunks_exact(16)
                .map(|c| {
                    let mut a = [0u8; 8];
                    let mut b = [0u8; 8];
                    a.copy_from_slice(&c[..8]);
                    b.copy_from_slice(&c[8..]);
                    [f64::from_le_bytes(a), f64::from_le_bytes(b)]
                })
                .collect()
        };
        match section {
            Section::NodeLonLat => g.node_lonlat = lonlats(),
            Section::NodeOsmId => g.node_osm_id = i64s(),
            Section::FirstOut => g.first_out = u32s(),
            Section::EdgeTail => g.edge_tail = u32s(),
            Section::EdgeHead => g.edge_head = u32s(),
            Section::EdgeLength => g.edge_length_m = f32s(),
            Section::EdgeSpeed => g.edge_speed_kmh = f32s(),
            Section::EdgeDuration => g.edge_duration_s = f32s(),
            Section::EdgeClass => {
                g.edge_class = data
                    .iter()
                    .map(|&b| RoadClass::from_u8(b))
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| r.corrupt("unknown road class".into()))?;
            }
            Section::EdgeFlags => g.edge_flags = data.to_vec(),
            Section::EdgeWayId => g.edge_way_id = i64s(),
            Section::EdgeEndControl => {
                g.edge_end_control = data
                    .iter()
                    .map(|&b| StopControl::from_u8(b))
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| r.corrupt("unknown stop control".into()))?;
            }
            Section::EdgeReverse => g.edge_reverse = u32s(),
            Section::EdgeShapeStart => g.edge_shape_start = u32s(),
            Section::ShapeLonLat => g.shape_lonlat = lonlats(),
            Section::ShapeElevation => g.shape_elevation_m = f32s(),
            Section::EdgeCurveStart => g.edge_curve_start = u32s(),
            Section::Curves => {
                let mut v = Vec::with_capacity(curves);
                for c in data.chunks_exact(CURVE_BYTES) {
                    let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
                    let side = match u32::from_le_bytes([c[16], c[17], c[18], c[19]]) {
                        0 => Side::Left,
                        1 => Side::Right,
                        _ => return Err(r.corrupt("unknown curve side".into())),
                    };
                    v.push(EdgeCurve {
                        offset_m: f(0),
                        arc_length_m: f(4),
                        radius_m: f(8),
                        angle_deg: f(12),
                        side,
                    });
                }
                g.curves = v;
            }
            Section::Restrictions => {
                let mut v = Vec::with_capacity(restrictions);
                for c in data.chunks_exact(RESTRICTION_BYTES) {
                    let u = |i: usize| u32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
                    let kind = match u(12) {
                        0 => RestrictionKind::No,
                        1 => RestrictionKind::Only,
                        _ => return Err(r.corrupt("unknown restriction kind".into())),
                    };
                    v.push(TurnRestriction {
                        from_edge: u(0),
                        via_node: u(4),
                        to_edge: u(8),
                        kind,
                    });
                }
                g.restrictions = v;
            }
            Section::FirstIn => g.first_in = u32s(),
            Section::InEdges => g.in_edges = u32s(),
            Section::EdgeRank => g.edge_rank = u32s(),
            Section::EdgeLabel => g.edge_label = u32s(),
            Section::Labels => {
                g.labels = u32s()
                    .chunks_exact(5)
                    .map(|c| EdgeLabel {
                        name: c[0],
                        reference: c[1],
                        destination: c[2],
                        destination_ref: c[3],
                        turn_lanes: c[4],
                    })
                    .collect();
            }
            Section::LabelLangStart => g.label_lang_start = u32s(),
            Section::LabelLangs => {
                g.label_langs = u32s().chunks_exact(2).map(|c| [c[0], c[1]]).collect();
            }
            Section::Exits => {
                g.exits = u32s()
                    .chunks_exact(3)
                    .map(|c| NodeExit {
                        node: c[0],
                        reference: c[1],
                        name: c[2],
                    })
                    .collect();
            }
            Section::StringStart => g.string_start = u32s(),
            Section::StringBytes => g.string_bytes = data.to_vec(),
            Section::DroppedRoadStart => g.dropped_road_start = u32s(),
            Section::DroppedRoadLonLat => g.dropped_road_lonlat = lonlats(),
            Section::ShapeOsmId => g.shape_osm_id = i64s(),
            Section::ChargingStations => {
                g.charging_stations = data
                    .chunks_exact(STATION_BYTES)
                    .map(|c| {
                        let u = |i: usize| u32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
                        let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
                        let d = |i: usize| {
                            let mut a = [0u8; 8];
                            a.copy_from_slice(&c[i..i + 8]);
                            f64::from_le_bytes(a)
                        };
                        super::stations::ChargingStation {
                            id: u(0),
                            name: u(4),
                            operator: u(8),
                            sockets: u(12),
                            lonlat: [d(16), d(24)],
                            road_lonlat: [d(32), d(40)],
                            edge: u(48),
                            offset_m: f(52),
                            power_kw: f(56),
                            capacity: u(60),
                        }
                    })
                    .collect();
            }
        }
    }
    Ok((g, header.meta))
}

/// sha256 of a file, streamed.
pub fn file_sha256(path: &Path) -> std::io::Result<[u8; 32]> {
    use sha2::Digest;
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let mut hasher = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    let mut out = [0u8; 32];
    out.copy_from_slice(&hasher.finalize());
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::NO_EDGE;

    /// Two nodes joined by a two-way road with one curve and a stop at node 1.
    fn tiny() -> RoadGraph {
        RoadGraph {
            node_lonlat: vec![[14.0, 35.0], [14.001, 35.0]],
            node_osm_id: vec![1, 2],
            first_out: vec![0, 1, 2],
            edge_tail: vec![0, 1],
            edge_head: vec![1, 0],
            edge_length_m: vec![91.0, 91.0],
            edge_speed_kmh: vec![50.0, 50.0],
            edge_duration_s: vec![6.5, 6.5],
            edge_class: vec![RoadClass::Residential; 2],
            edge_flags: vec![0, 0],
            edge_way_id: vec![7, 7],
            edge_end_control: vec![StopControl::Stop, StopControl::None],
            edge_reverse: vec![1, 0],
            edge_shape_start: vec![0, 2, 4],
            shape_lonlat: vec![[14.0, 35.0], [14.001, 35.0], [14.001, 35.0], [14.0, 35.0]],
            shape_elevation_m: vec![],
            shape_osm_id: vec![1, 2, 2, 1],
            edge_curve_start: vec![0, 1, 1],
            curves: vec![EdgeCurve {
                offset_m: 40.0,
                arc_length_m: 20.0,
                radius_m: 30.0,
                angle_deg: 38.0,
                side: Side::Left,
            }],
            restrictions: vec![TurnRestriction {
                from_edge: 0,
                via_node: 1,
                to_edge: 1,
                kind: RestrictionKind::No,
            }],
            first_in: vec![0, 1, 2],
            in_edges: vec![1, 0],
            edge_rank: vec![1, 0],
            edge_label: vec![1, 1],
            labels: vec![
                EdgeLabel::default(),
                EdgeLabel {
                    name: 1,
                    reference: 2,
                    ..EdgeLabel::default()
                },
            ],
            label_lang_start: vec![0, 0, 1],
            label_langs: vec![[3, 4]],
            exits: vec![NodeExit {
                node: 1,
                reference: 2,
                name: 0,
            }],
            string_start: vec![0, 0, 10, 12, 14, 24],
            string_bytes: b"Triq BajdaA1enWhite Road".to_vec(),
            charging_stations: vec![crate::graph::stations::ChargingStation {
                id: 3,
                name: 1,
                operator: 0,
                sockets: 2,
                lonlat: [14.0005, 35.0001],
                road_lonlat: [14.0005, 35.0],
                edge: 0,
                offset_m: 45.5,
                power_kw: 22.0,
                capacity: 2,
            }],
            dropped_road_start: vec![0, 2],
            dropped_road_lonlat: vec![[14.01, 35.01], [14.011, 35.01]],
        }
    }

    #[test]
    fn round_trip() {
        let g = tiny();
        g.validate().unwrap();
        let meta = GraphMeta {
            source_sha256: [3; 32],
            options: BuildOptions::default(),
        };
        let bytes = g.to_bytes(&meta);
        let (back, m) = RoadGraph::from_bytes(&bytes, Path::new("t.graph")).unwrap();
        assert_eq!(back, g);
        assert_eq!(m, meta);
        assert_eq!(back.edge_reverse[0], 1);
        assert_ne!(back.edge_reverse[0], NO_EDGE);
        assert_eq!(back.edge_name(0), "Triq Bajda");
        assert_eq!(back.edge_ref(1), "A1");
        assert_eq!(back.edge_name_in(0, "en"), "White Road");
        assert_eq!(back.edge_name_in(0, "fr"), "Triq Bajda");
        assert_eq!(
            back.node_exit(1).map(|x| back.string(x.reference)),
            Some("A1")
        );
        let mut bad = g.clone();
        bad.string_bytes[0] = 0xff;
        assert!(bad.validate().unwrap_err().contains("UTF-8"));
        let mut bad = g.clone();
        bad.edge_label[0] = 7;
        assert!(bad.validate().is_err());
        assert_eq!(back.charging_stations, g.charging_stations);
        let mut bad = g.clone();
        bad.charging_stations[0].edge = 9;
        assert!(bad.validate().unwrap_err().contains("charging station"));
    }

    #[test]
    fn damaged_files_are_named_errors() {
        let bytes = tiny().to_bytes(&GraphMeta::default());
        let p = Path::new("t.graph");
        let truncated = &bytes[..bytes.len() / 2];
        assert!(matches!(
            RoadGraph::from_bytes(truncated, p),
            Err(GraphFileError::Truncated { .. })
        ));
        let mut flipped = bytes.clone();
        let mid = flipped.len() - 20;
        flipped[mid] ^= 0x40;
        assert!(matches!(
            RoadGraph::from_bytes(&flipped, p),
            Err(GraphFileError::Checksum { .. })
        ));
        // A damaged count in the header is caught by the header's own checksum, not
        // mistaken for truncation.
        let mut count = bytes.clone();
        let opts = u32::from_le_bytes([bytes[48], bytes[49], bytes[50], bytes[51]]) as usize;
        count[52 + opts] ^= 0x01;
        assert!(matches!(
            RoadGraph::from_bytes(&count, p),
            Err(GraphFileError::Checksum { .. })
        ));
        let mut longer = bytes.clone();
        longer.extend_from_slice(b"junk");
        assert!(matches!(
            RoadGraph::from_bytes(&longer, p),
            Err(GraphFileError::Corrupt { .. })
        ));
        let mut version = bytes.clone();
        version[8] = 99;
        let err = RoadGraph::from_bytes(&version, p).unwrap_err();
        assert!(matches!(
            err,
            GraphFileError::WrongVersion { found: 99, .. }
        ));
        assert!(err.to_string().contains("rebuild"));
        assert!(matches!(
            RoadGraph::from_bytes(b"PK\x03\x04 not a graph at all", p),
            Err(GraphFileError::NotAGraph { .. })
        ));
        assert!(matches!(
            RoadGraph::from_bytes(b"ECO", p),
            Err(GraphFileError::Truncated { .. })
        ));
    }
}
