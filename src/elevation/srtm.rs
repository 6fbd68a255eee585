//! SRTM `.hgt` tiles: one degree square, named after the south-west corner
//! (`N35E014.hgt` covers 35–36° N, 14–15° E), rows from north to south, big-endian `i16`
//! metres, `-32768` marking voids. A 3 arc-second tile has 1201×1201 samples, a 1
//! arc-second one 3601×3601; the resolution is told apart by the file size. Neighbouring
//! tiles share their edge rows and columns, so a point never needs two tiles.
//!
//! Voids are filled at load time from their neighbours, ring by ring inward: each void
//! sample next to known ones takes the mean of its known 4-neighbours, then the next ring.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{ElevationError, HeightSource};

/// The SRTM void marker.
pub const VOID: i16 = -32768;

/// One tile in memory, voids filled.
#[derive(Debug, Clone, PartialEq)]
pub struct SrtmTile {
    /// Latitude of the south edge, degrees.
    pub south_lat: i32,
    /// Longitude of the west edge, degrees.
    pub west_lon: i32,
    /// Samples per row and per column (1201 or 3601).
    size: usize,
    /// Row-major from the north-west corner, whole metres as in the file (half the
    /// memory of floats: a 1 arc-second tile is 26 MB); `None` only when the whole tile
    /// is void.
    heights_m: Option<Vec<i16>>,
}

impl SrtmTile {
    /// A tile from the raw bytes of a `.hgt` file. `None` when the length is not that of a
    /// 1 or 3 arc-second tile.
    pub fn from_bytes(south_lat: i32, west_lon: i32, bytes: &[u8]) -> Option<Self> {
        let size = samples_per_side(bytes.len() as u64)?;
        let raw: Vec<i16> = bytes
            .chunks_exact(2)
            .map(|b| i16::from_be_bytes([b[0], b[1]]))
            .collect();
        Some(Self::from_samples(south_lat, west_lon, size, &raw))
    }

    /// A tile from `size × size` samples, row-major from the north-west corner, [`VOID`]
    /// marking unknown heights. `size` must be at least 2 and `samples` that long.
    pub fn from_samples(south_lat: i32, west_lon: i32, size: usize, samples: &[i16]) -> Self {
        let heights_m = (size >= 2 && samples.len() == size * size)
            .then(|| fill_voids(size, samples))
            .flatten();
        Self {
            south_lat,
            west_lon,
            size,
            heights_m,
        }
    }

    /// Samples per side: 1201 (3 arc-second) or 3601 (1 arc-second).
    pub fn samples_per_side(&self) -> usize {
        self.size
    }

    /// Bilinear height at `(lat, lon)`, `None` outside the tile or when it is all void.
    pub fn height_m(&self, lat: f64, lon: f64) -> Option<f64> {
        let heights = self.heights_m.as_ref()?;
        let last = (self.size - 1) as f64;
        let row = (f64::from(self.south_lat) + 1.0 - lat) * last;
        let col = (lon - f64::from(self.west_lon)) * last;
        // A hair of slack so the shared edge rows answer for both tiles.
        const EPS: f64 = 1e-6;
        if !(row >= -EPS && row <= last + EPS && col >= -EPS && col <= last + EPS) {
            return None;
        }
        let (row, col) = (row.clamp(0.0, last), col.clamp(0.0, last));
        let r0 = (row.floor() as usize).min(self.size - 2);
        let c0 = (col.floor() as usize).min(self.size - 2);
        let (fr, fc) = (row - r0 as f64, col - c0 as f64);
        let at = |r: usize, c: usize| f64::from(heights[r * self.size + c]);
        let north = at(r0, c0) * (1.0 - fc) + at(r0, c0 + 1) * fc;
        let south = at(r0 + 1, c0) * (1.0 - fc) + at(r0 + 1, c0 + 1) * fc;
        Some(north * (1.0 - fr) + south * fr)
    }
}

/// 1201 or 3601 from a file length in bytes.
pub fn samples_per_side(bytes: u64) -> Option<usize> {
    [1201usize, 3601]
        .into_iter()
        .find(|&n| (n * n * 2) as u64 == bytes)
}

/// Fills voids ring by ring from known neighbours (their mean, rounded to the metre).
/// `None` when every sample is void.
fn fill_voids(size: usize, samples: &[i16]) -> Option<Vec<i16>> {
    let mut heights: Vec<i16> = samples.to_vec();
    let mut known: Vec<bool> = samples.iter().map(|&v| v != VOID).collect();
    if !known.iter().any(|&k| k) {
        return None;
    }
    let neighbours = |i: usize| {
        let (r, c) = (i / size, i % size);
        [
            (r > 0).then(|| i - size),
            (r + 1 < size).then(|| i + size),
            (c > 0).then(|| i - 1),
            (c + 1 < size).then(|| i + 1),
        ]
        .into_iter()
        .flatten()
    };
    let mut ring: Vec<usize> = (0..heights.len())
        .filter(|&i| !known[i] && neighbours(i).any(|j| known[j]))
        .collect();
    let mut queued = vec![false; heights.len()];
    for &i in &ring {
        queued[i] = true;
    }
    while !ring.is_empty() {
        let values: Vec<i16> = ring
            .iter()
            .map(|&i| {
                let (sum, n) = neighbours(i)
                    .filter(|&j| known[j])
                    .fold((0i32, 0i32), |(s, n), j| (s + i32::from(heights[j]), n + 1));
                // The mean of i16 values is an i16.
                (f64::from(sum) / f64::from(n.max(1))).round() as i16
            })
            .collect();
        for (&i, v) in ring.iter().zip(values) {
            heights[i] = v;
            known[i] = true;
        }
        let mut next = Vec::new();
        for &i in &ring {
            for j in neighbours(i) {
                if !known[j] && !queued[j] {
                    queued[j] = true;
                    next.push(j);
                }
            }
        }
        ring = next;
    }
    Some(heights)
}

/// `(south_lat, west_lon)` from a tile name such as `N35E014.hgt` or `s01w072.HGT`.
pub fn parse_tile_name(name: &str) -> Option<(i32, i32)> {
    let stem = name
        .strip_suffix(".hgt")
        .or_else(|| name.strip_suffix(".HGT"))?;
    let bytes = stem.as_bytes();
    if bytes.len() != 7 || !stem.is_ascii() {
        return None;
    }
    let lat: i32 = stem[1..3].parse().ok()?;
    let lon: i32 = stem[4..7].parse().ok()?;
    if !stem[1..3].bytes().all(|b| b.is_ascii_digit())
        || !stem[4..7].bytes().all(|b| b.is_ascii_digit())
    {
        return None;
    }
    let lat = match bytes[0].to_ascii_uppercase() {
        b'N' => lat,
        b'S' => -lat,
        _ => return None,
    };
    let lon = match bytes[3].to_ascii_uppercase() {
        b'E' => lon,
        b'W' => -lon,
        _ => return None,
    };
    ((-90..90).contains(&lat) && (-180..180).contains(&lon)).then_some((lat, lon))
}

/// A set of tiles, looked up by the degree square a point falls in.
#[derive(Debug, Clone, Default)]
pub struct SrtmTiles {
    tiles: BTreeMap<(i32, i32), SrtmTile>,
}

impl SrtmTiles {
    /// Every `.hgt` tile in `dir` (other files are ignored). An unreadable folder or tile,
    /// a `.hgt` file with a bad name or size, or a folder without tiles is an error.
    pub fn open_dir(dir: impl AsRef<Path>) -> Result<Self, ElevationError> {
        Self::open(dir.as_ref(), None)
    }

    /// The tiles of `dir` that touch `bbox = [min_lon, min_lat, max_lon, max_lat]`; the
    /// others are checked by name only and not read (a folder may hold a continent).
    pub fn open_dir_within(dir: impl AsRef<Path>, bbox: [f64; 4]) -> Result<Self, ElevationError> {
        Self::open(dir.as_ref(), Some(bbox))
    }

    fn open(dir: &Path, bbox: Option<[f64; 4]>) -> Result<Self, ElevationError> {
        let read_dir = |source| ElevationError::ReadDir {
            path: dir.to_path_buf(),
            source,
        };
        let mut paths: Vec<PathBuf> = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(read_dir)? {
            let path = entry.map_err(read_dir)?.path();
            if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("hgt"))
            {
                paths.push(path);
            }
        }
        if paths.is_empty() {
            return Err(ElevationError::NoTiles {
                path: dir.to_path_buf(),
            });
        }
        paths.sort();
        let mut names: BTreeMap<(i32, i32), PathBuf> = BTreeMap::new();
        let mut tiles = BTreeMap::new();
        for path in paths {
            let key = path
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(parse_tile_name)
                .ok_or_else(|| ElevationError::TileName { path: path.clone() })?;
            if let Some(other) = names.insert(key, path.clone()) {
                return Err(ElevationError::DuplicateTile { path, other });
            }
            let touches = bbox.is_none_or(|[min_lon, min_lat, max_lon, max_lat]| {
                let (lat, lon) = (f64::from(key.0), f64::from(key.1));
                lat <= max_lat && lat + 1.0 >= min_lat && lon <= max_lon && lon + 1.0 >= min_lon
            });
            if !touches {
                continue;
            }
            let bytes = std::fs::read(&path).map_err(|source| ElevationError::ReadTile {
                path: path.clone(),
                source,
            })?;
            let tile = SrtmTile::from_bytes(key.0, key.1, &bytes).ok_or_else(|| {
                ElevationError::TileSize {
                    path: path.clone(),
                    size: bytes.len() as u64,
                }
            })?;
            tiles.insert(key, tile);
        }
        Ok(Self { tiles })
    }

    /// A set from tiles already in memory (a later tile replaces an earlier one of the same
    /// square).
    pub fn from_tiles(tiles: impl IntoIterator<Item = SrtmTile>) -> Self {
        Self {
            tiles: tiles
                .into_iter()
                .map(|t| ((t.south_lat, t.west_lon), t))
                .collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.tiles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.tiles.is_empty()
    }

    /// Bilinear height at `(lat, lon)`, `None` where no tile covers it.
    pub fn height_m(&self, lat: f64, lon: f64) -> Option<f64> {
        if !lat.is_finite() || !lon.is_finite() {
            return None;
        }
        let (lat0, lon0) = (lat.floor() as i32, lon.floor() as i32);
        // A point on a tile edge is on both tiles: use whichever is there.
        let lats = [Some(lat0), (lat == f64::from(lat0)).then(|| lat0 - 1)];
        let lons = [Some(lon0), (lon == f64::from(lon0)).then(|| lon0 - 1)];
        lats.iter()
            .flatten()
            .flat_map(|&a| lons.iter().flatten().map(move |&o| (a, o)))
            .find_map(|key| self.tiles.get(&key)?.height_m(lat, lon))
    }
}

impl HeightSource for SrtmTiles {
    fn height_m(&self, lat: f64, lon: f64) -> Option<f64> {
        SrtmTiles::height_m(self, lat, lon)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3 arc-second tile whose height is `f(row, col)`.
    fn tile_bytes(f: impl Fn(usize, usize) -> i16) -> Vec<u8> {
        let n = 1201;
        let mut out = Vec::with_capacity(n * n * 2);
        for r in 0..n {
            for c in 0..n {
                out.extend_from_slice(&f(r, c).to_be_bytes());
            }
        }
        out
    }

    #[test]
    fn tile_names_parse() {
        assert_eq!(parse_tile_name("N35E014.hgt"), Some((35, 14)));
        assert_eq!(parse_tile_name("s01w072.HGT"), Some((-1, -72)));
        assert_eq!(parse_tile_name("N35E014.txt"), None);
        assert_eq!(parse_tile_name("X35E014.hgt"), None);
        assert_eq!(parse_tile_name("N3aE014.hgt"), None);
        assert_eq!(parse_tile_name("N95E014.hgt"), None);
        assert_eq!(parse_tile_name("N35E14.hgt"), None);
    }

    #[test]
    fn bilinear_between_samples_and_exact_on_them() {
        // Height rises 1 m per column eastward and 2 m per row southward.
        let bytes = tile_bytes(|r, c| (c + 2 * r) as i16);
        let tile = SrtmTile::from_bytes(35, 14, &bytes).unwrap_or_else(|| panic!("size"));
        assert_eq!(tile.samples_per_side(), 1201);
        let step = 1.0 / 1200.0;
        // North-west corner.
        assert_eq!(tile.height_m(36.0, 14.0), Some(0.0));
        // Half a sample east and a quarter south of (row 10, col 20).
        let lat = 36.0 - (10.25) * step;
        let lon = 14.0 + 20.5 * step;
        let h = tile.height_m(lat, lon).unwrap_or(f64::NAN);
        assert!((h - (20.5 + 2.0 * 10.25)).abs() < 1e-6, "{h}");
        // South-east corner and outside.
        let se = tile.height_m(35.0, 15.0).unwrap_or(f64::NAN);
        assert!((se - 3600.0).abs() < 1e-6, "{se}");
        assert_eq!(tile.height_m(34.9, 14.5), None);
    }

    #[test]
    fn voids_are_filled_from_their_neighbours() {
        // A flat 100 m tile with a 5×5 void hole and a void edge sample.
        let bytes = tile_bytes(|r, c| {
            if (500..505).contains(&r) && (600..605).contains(&c) || (r == 0 && c == 0) {
                VOID
            } else {
                100
            }
        });
        let tile = SrtmTile::from_bytes(35, 14, &bytes).unwrap_or_else(|| panic!("size"));
        let step = 1.0 / 1200.0;
        let h = tile
            .height_m(36.0 - 502.0 * step, 14.0 + 602.0 * step)
            .unwrap_or(f64::NAN);
        assert!((h - 100.0).abs() < 1e-3, "{h}");
        assert!((tile.height_m(36.0, 14.0).unwrap_or(f64::NAN) - 100.0).abs() < 1e-3);
        // A ramp with a void in it is filled with something between its neighbours.
        let ramp = tile_bytes(|r, c| if r == 7 && c == 7 { VOID } else { c as i16 });
        let tile = SrtmTile::from_bytes(35, 14, &ramp).unwrap_or_else(|| panic!("size"));
        let h = tile
            .height_m(36.0 - 7.0 * step, 14.0 + 7.0 * step)
            .unwrap_or(f64::NAN);
        assert!((h - 7.0).abs() < 1e-3, "{h}");
        // All void: no heights.
        let void = SrtmTile::from_bytes(35, 14, &tile_bytes(|_, _| VOID))
            .unwrap_or_else(|| panic!("size"));
        assert_eq!(void.height_m(35.5, 14.5), None);
    }

    #[test]
    fn one_arc_second_tiles_are_told_apart_by_size() {
        let n = 3601usize;
        let mut bytes = Vec::with_capacity(n * n * 2);
        for r in 0..n {
            for c in 0..n {
                // 1 m per 10 columns eastward, 1 m per 10 rows southward.
                bytes.extend_from_slice(&(((c + r) / 10) as i16).to_be_bytes());
            }
        }
        let tile = SrtmTile::from_bytes(35, 14, &bytes).unwrap_or_else(|| panic!("size"));
        assert_eq!(tile.samples_per_side(), 3601);
        let step = 1.0 / 3600.0;
        let h = tile
            .height_m(36.0 - 1000.0 * step, 14.0 + 2000.0 * step)
            .unwrap_or(f64::NAN);
        assert!((h - 300.0).abs() < 1e-6, "{h}");
    }

    #[test]
    fn wrong_sizes_are_rejected() {
        assert!(SrtmTile::from_bytes(35, 14, &[0u8; 1000]).is_none());
        assert_eq!(samples_per_side(3601 * 3601 * 2), Some(3601));
        assert_eq!(samples_per_side(1201 * 1201 * 2), Some(1201));
    }

    #[test]
    fn folders_load_tiles_and_report_bad_ones() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(err, Some(ElevationError::NoTiles { .. })),
            "{err:?}"
        );
        std::fs::write(dir.path().join("N35E014.hgt"), tile_bytes(|_, c| c as i16))
            .unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.path().join("README.txt"), "not a tile")
            .unwrap_or_else(|e| panic!("{e}"));
        let tiles = SrtmTiles::open_dir(dir.path()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tiles.len(), 1);
        let h = tiles.height_m(35.5, 14.5).unwrap_or(f64::NAN);
        assert!((h - 600.0).abs() < 1e-6, "{h}");
        assert_eq!(tiles.height_m(36.5, 14.5), None);
        // On the shared edges the tile that is present answers (N36E014 and N35E015 are
        // absent).
        assert_eq!(tiles.height_m(36.0, 14.5), Some(600.0));
        assert_eq!(tiles.height_m(35.5, 15.0), Some(1200.0));
        assert_eq!(tiles.height_m(f64::NAN, 14.5), None);
        // Outside the bbox: not loaded.
        let none = SrtmTiles::open_dir_within(dir.path(), [20.0, 40.0, 21.0, 41.0])
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(none.is_empty());
        // A truncated tile names the file and its size.
        std::fs::write(dir.path().join("N36E014.hgt"), [0u8; 10]).unwrap_or_else(|e| panic!("{e}"));
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(&err, Some(ElevationError::TileSize { size: 10, path }) if path.ends_with("N36E014.hgt")),
            "{err:?}"
        );
        std::fs::remove_file(dir.path().join("N36E014.hgt")).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(dir.path().join("tile.hgt"), [0u8; 10]).unwrap_or_else(|e| panic!("{e}"));
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(err, Some(ElevationError::TileName { .. })),
            "{err:?}"
        );
        let missing = SrtmTiles::open_dir(dir.path().join("nope")).err();
        assert!(
            matches!(missing, Some(ElevationError::ReadDir { .. })),
            "{missing:?}"
        );
    }
}
