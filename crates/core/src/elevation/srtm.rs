//! SRTM `.hgt` tiles: one degree square, named after the south-west corner
//! (`N35E014.hgt` covers 35–36° N, 14–15° E), rows from north to south, big-endian `i16`
//! metres, `-32768` marking voids. A 3 arc-second tile has 1201×1201 samples, a 1
//! arc-second one 3601×3601; the resolution is told apart by the file size. Neighbouring
//! tiles share their edge rows and columns, so a point never needs two tiles.
//!
//! Tiles are read as `.hgt` files or zipped the way they are distributed (`NAME.hgt.zip`
//! holding `NAME.hgt`), with the `zip` crate (deflate only, pure Rust).
//!
//! A void is unknown ground, exactly like a point no tile covers: a height is asked of the
//! four postings around a point and is `None` when any of them is void. The road
//! profile ([`super::profile`]) then interpolates such vertices along the road from their
//! neighbours, as it does past the edge of the tiles, and the build reports how many it
//! had to.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{ElevationError, HeightSource};
use crate::vocab::LonLat;

/// The SRTM void marker.
pub const VOID: i16 = -32768;

/// One tile in memory, voids kept as [`VOID`].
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
    /// Postings that are [`VOID`].
    voids: usize,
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
        let voids = samples.iter().filter(|&&v| v == VOID).count();
        let usable = size >= 2 && samples.len() == size * size && voids < samples.len();
        Self {
            south_lat,
            west_lon,
            size,
            heights_m: usable.then(|| samples.to_vec()),
            voids: if usable { voids } else { size * size },
        }
    }

    /// Postings that are voids (all of them for a tile without any height).
    pub fn void_count(&self) -> usize {
        self.voids
    }

    /// Samples per side: 1201 (3 arc-second) or 3601 (1 arc-second).
    pub fn samples_per_side(&self) -> usize {
        self.size
    }

    /// Bilinear height at `(lat, lon)`; `None` outside the tile, or when one of the four
    /// postings around the point is void.
    pub fn height_m(&self, at: LonLat) -> Option<f64> {
        let LonLat { lon, lat } = at;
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
        let at = |r: usize, c: usize| match heights[r * self.size + c] {
            VOID => None,
            h => Some(f64::from(h)),
        };
        let north = at(r0, c0)? * (1.0 - fc) + at(r0, c0 + 1)? * fc;
        let south = at(r0 + 1, c0)? * (1.0 - fc) + at(r0 + 1, c0 + 1)? * fc;
        Some(north * (1.0 - fr) + south * fr)
    }
}

/// 1201 or 3601 from a file length in bytes.
pub fn samples_per_side(bytes: u64) -> Option<usize> {
    [1201usize, 3601]
        .into_iter()
        .find(|&n| (n * n * 2) as u64 == bytes)
}

/// `(south_lat, west_lon)` from a tile name such as `N35E014.hgt`, `s01w072.HGT` or
/// `N42E001.hgt.zip`.
pub fn parse_tile_name(name: &str) -> Option<(i32, i32)> {
    let name = strip_suffix_ignore_case(name, ".zip").unwrap_or(name);
    let stem = strip_suffix_ignore_case(name, ".hgt")?;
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

fn strip_suffix_ignore_case<'a>(name: &'a str, suffix: &str) -> Option<&'a str> {
    let cut = name.len().checked_sub(suffix.len())?;
    (name.is_char_boundary(cut) && name[cut..].eq_ignore_ascii_case(suffix)).then(|| &name[..cut])
}

/// How a tile file is stored, by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TileFile {
    Hgt,
    Zipped,
}

fn tile_file_kind(path: &Path) -> Option<TileFile> {
    let name = path.file_name()?.to_str()?;
    if strip_suffix_ignore_case(name, ".hgt.zip").is_some() {
        Some(TileFile::Zipped)
    } else if strip_suffix_ignore_case(name, ".hgt").is_some() {
        Some(TileFile::Hgt)
    } else {
        None
    }
}

/// The raw bytes of the one `.hgt` member of a zipped tile, checked for a tile's size
/// before it is inflated.
fn read_zipped_tile(path: &Path) -> Result<Vec<u8>, ElevationError> {
    let zip_error = |message: String| ElevationError::Zip {
        path: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|source| ElevationError::ReadTile {
        path: path.to_path_buf(),
        source,
    })?;
    let mut archive = zip::ZipArchive::new(std::io::BufReader::new(file))
        .map_err(|e| zip_error(e.to_string()))?;
    let members: Vec<usize> = (0..archive.len())
        .filter(|&i| {
            archive.name_for_index(i).is_some_and(|n| {
                n.is_ok_and(|n| !n.ends_with('/') && strip_suffix_ignore_case(&n, ".hgt").is_some())
            })
        })
        .collect();
    let &[member] = members.as_slice() else {
        return Err(zip_error(format!(
            "holds {} .hgt files; a zipped tile holds exactly one",
            members.len()
        )));
    };
    let mut entry = archive
        .by_index(member)
        .map_err(|e| zip_error(e.to_string()))?;
    let size = entry.size();
    if samples_per_side(size).is_none() {
        return Err(ElevationError::TileSize {
            path: path.to_path_buf(),
            size,
        });
    }
    let mut bytes = Vec::with_capacity(size as usize);
    std::io::Read::read_to_end(&mut entry, &mut bytes)
        .map_err(|e| zip_error(format!("cannot inflate its tile: {e}")))?;
    Ok(bytes)
}

/// A set of tiles, looked up by the degree square a point falls in.
#[derive(Debug, Clone, Default)]
pub struct SrtmTiles {
    tiles: BTreeMap<(i32, i32), SrtmTile>,
}

impl SrtmTiles {
    /// Every `.hgt` and `.hgt.zip` tile in `dir` (other files are ignored). An unreadable
    /// folder or tile, a tile with a bad name or size, a zip that is not one tile, the same
    /// tile twice, or a folder without tiles is an error.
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
            if tile_file_kind(&path).is_some() {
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
            let bytes = match tile_file_kind(&path) {
                Some(TileFile::Zipped) => read_zipped_tile(&path)?,
                _ => std::fs::read(&path).map_err(|source| ElevationError::ReadTile {
                    path: path.clone(),
                    source,
                })?,
            };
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

    /// Spacing of the finest tile's samples north to south, metres (92.6 m for a 3
    /// arc-second tile, 30.9 m for a 1 arc-second one); `None` without tiles.
    pub fn posting_m(&self) -> Option<f64> {
        self.tiles
            .values()
            .map(|t| 111_195.0 / (t.samples_per_side() - 1) as f64)
            .min_by(f64::total_cmp)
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

    /// The tiles, south-west corner first.
    pub fn tiles(&self) -> impl Iterator<Item = &SrtmTile> {
        self.tiles.values()
    }

    /// Bilinear height at `(lat, lon)`, `None` where no tile covers it or the ground is
    /// void there.
    pub fn height_m(&self, at: LonLat) -> Option<f64> {
        let LonLat { lon, lat } = at;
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
            .find_map(|key| self.tiles.get(&key)?.height_m(at))
    }
}

impl HeightSource for SrtmTiles {
    fn height_m(&self, at: LonLat) -> Option<f64> {
        SrtmTiles::height_m(self, at)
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
        assert_eq!(tile.height_m(LonLat::new(14.0, 36.0)), Some(0.0));
        // Half a sample east and a quarter south of (row 10, col 20).
        let lat = 36.0 - (10.25) * step;
        let lon = 14.0 + 20.5 * step;
        let h = tile.height_m(LonLat::new(lon, lat)).unwrap_or(f64::NAN);
        assert!((h - (20.5 + 2.0 * 10.25)).abs() < 1e-6, "{h}");
        // South-east corner and outside.
        let se = tile.height_m(LonLat::new(15.0, 35.0)).unwrap_or(f64::NAN);
        assert!((se - 3600.0).abs() < 1e-6, "{se}");
        assert_eq!(tile.height_m(LonLat::new(14.5, 34.9)), None);
    }

    #[test]
    fn voids_are_unknown_ground_like_a_missing_tile() {
        // A flat 100 m tile with a 5×5 void hole and a void corner sample.
        let bytes = tile_bytes(|r, c| {
            if (500..505).contains(&r) && (600..605).contains(&c) || (r == 0 && c == 0) {
                VOID
            } else {
                100
            }
        });
        let tile = SrtmTile::from_bytes(35, 14, &bytes).unwrap_or_else(|| panic!("size"));
        assert_eq!(tile.void_count(), 26);
        let step = 1.0 / 1200.0;
        // Inside the hole, and between a void and a known posting: unknown.
        assert_eq!(
            tile.height_m(LonLat::new(14.0 + 602.0 * step, 36.0 - 502.0 * step)),
            None
        );
        assert_eq!(
            tile.height_m(LonLat::new(14.0 + 602.0 * step, 36.0 - 499.5 * step)),
            None
        );
        assert_eq!(tile.height_m(LonLat::new(14.0, 36.0)), None);
        // One posting away from the hole, all four neighbours are known.
        let h = tile
            .height_m(LonLat::new(14.0 + 602.0 * step, 36.0 - 498.5 * step))
            .unwrap_or(f64::NAN);
        assert!((h - 100.0).abs() < 1e-9, "{h}");
        // All void: no heights anywhere.
        let void = SrtmTile::from_bytes(35, 14, &tile_bytes(|_, _| VOID))
            .unwrap_or_else(|| panic!("size"));
        assert_eq!(void.height_m(LonLat::new(14.5, 35.5)), None);
        assert_eq!(void.void_count(), 1201 * 1201);
    }

    /// `bytes` zipped as `member` into `path`, as SRTM tiles are distributed.
    fn write_zip(path: &Path, members: &[(&str, &[u8])]) {
        let file = std::fs::File::create(path).unwrap_or_else(|e| panic!("{e}"));
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        for (name, bytes) in members {
            zip.start_file(*name, options)
                .unwrap_or_else(|e| panic!("{e}"));
            std::io::Write::write_all(&mut zip, bytes).unwrap_or_else(|e| panic!("{e}"));
        }
        zip.finish().unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn zipped_tiles_read_like_plain_ones() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let plain = tile_bytes(|r, c| (c + r) as i16);
        write_zip(
            &dir.path().join("N35E014.hgt.zip"),
            &[("N35E014.hgt", &plain)],
        );
        std::fs::write(dir.path().join("N36E014.hgt"), tile_bytes(|_, _| 7))
            .unwrap_or_else(|e| panic!("{e}"));
        let tiles = SrtmTiles::open_dir(dir.path()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(tiles.len(), 2);
        let direct = SrtmTile::from_bytes(35, 14, &plain).unwrap_or_else(|| panic!("size"));
        for (lat, lon) in [(35.5, 14.5), (35.01, 14.99), (35.77, 14.123)] {
            assert_eq!(
                tiles.height_m(LonLat::new(lon, lat)),
                direct.height_m(LonLat::new(lon, lat))
            );
        }
        assert_eq!(tiles.height_m(LonLat::new(14.5, 36.5)), Some(7.0));
        // The same tile zipped and plain is a duplicate.
        std::fs::write(dir.path().join("N35E014.hgt"), &plain).unwrap_or_else(|e| panic!("{e}"));
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(err, Some(ElevationError::DuplicateTile { .. })),
            "{err:?}"
        );
        std::fs::remove_file(dir.path().join("N35E014.hgt")).unwrap_or_else(|e| panic!("{e}"));
        // A zip with two tiles, with none, a truncated tile inside, or not a zip at all.
        let bad = dir.path().join("N37E014.hgt.zip");
        write_zip(&bad, &[("a.hgt", &plain), ("b.hgt", &plain)]);
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(&err, Some(ElevationError::Zip { message, .. }) if message.contains("holds 2")),
            "{err:?}"
        );
        write_zip(&bad, &[("readme.txt", b"no tile")]);
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(&err, Some(ElevationError::Zip { message, .. }) if message.contains("holds 0")),
            "{err:?}"
        );
        write_zip(&bad, &[("N37E014.hgt", &plain[..1000])]);
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(err, Some(ElevationError::TileSize { size: 1000, .. })),
            "{err:?}"
        );
        std::fs::write(&bad, b"not a zip").unwrap_or_else(|e| panic!("{e}"));
        let err = SrtmTiles::open_dir(dir.path()).err();
        assert!(
            matches!(&err, Some(ElevationError::Zip { path, .. }) if path == &bad),
            "{err:?}"
        );
        // Outside the bbox a broken zip is never opened.
        let within = SrtmTiles::open_dir_within(dir.path(), [14.2, 35.2, 14.3, 35.3])
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(within.len(), 1);
    }

    #[test]
    fn zipped_names_parse() {
        assert_eq!(parse_tile_name("N42E001.hgt.zip"), Some((42, 1)));
        assert_eq!(parse_tile_name("n42e001.HGT.ZIP"), Some((42, 1)));
        assert_eq!(parse_tile_name("N42E001.zip"), None);
        assert_eq!(
            tile_file_kind(Path::new("x/N42E001.hgt.zip")),
            Some(TileFile::Zipped)
        );
        assert_eq!(
            tile_file_kind(Path::new("N42E001.HGT")),
            Some(TileFile::Hgt)
        );
        assert_eq!(tile_file_kind(Path::new("N42E001.zip")), None);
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
            .height_m(LonLat::new(14.0 + 2000.0 * step, 36.0 - 1000.0 * step))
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
        let h = tiles.height_m(LonLat::new(14.5, 35.5)).unwrap_or(f64::NAN);
        assert!((h - 600.0).abs() < 1e-6, "{h}");
        assert_eq!(tiles.height_m(LonLat::new(14.5, 36.5)), None);
        // On the shared edges the tile that is present answers (N36E014 and N35E015 are
        // absent).
        assert_eq!(tiles.height_m(LonLat::new(14.5, 36.0)), Some(600.0));
        assert_eq!(tiles.height_m(LonLat::new(15.0, 35.5)), Some(1200.0));
        assert_eq!(tiles.height_m(LonLat::new(14.5, f64::NAN)), None);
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
