//! Elevation from SRTM `.hgt` (or `.hgt.zip`) tiles: ground heights and grades.
//!
//! [`srtm`] reads the tiles (the only file I/O here); [`profile`] is pure: it turns any
//! [`HeightSource`] into heights along a way (bridges and tunnels interpolated between
//! their ends, lightly smoothed) and heights into grades. The pass over a whole road graph
//! is the ingest's (`ingest::heights`), so this module never sees the graph.

pub mod profile;
pub mod srtm;

use std::path::PathBuf;

use thiserror::Error;

use crate::vocab::LonLat;

pub use profile::{ElevationParams, segment_grades, way_heights};
pub use srtm::{SrtmTile, SrtmTiles};

/// Anything that knows the ground height at a coordinate.
pub trait HeightSource {
    /// Height above sea level in metres at `at`, or `None` where unknown (no tile, or a
    /// tile that is void there: both are handled alike).
    fn height_m(&self, at: LonLat) -> Option<f64>;
}

impl<F: Fn(LonLat) -> Option<f64>> HeightSource for F {
    fn height_m(&self, at: LonLat) -> Option<f64> {
        self(at)
    }
}

#[derive(Debug, Error)]
pub enum ElevationError {
    #[error("SRTM folder {path}: {source}")]
    ReadDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("SRTM tile {path}: {source}")]
    ReadTile {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(
        "SRTM tile {path}: {size} bytes is neither a 1 arc-second (3601×3601) nor a 3 arc-second (1201×1201) tile of big-endian i16"
    )]
    TileSize { path: PathBuf, size: u64 },
    #[error(
        "SRTM tile {path}: the name must be like N35E014.hgt (latitude and longitude of the south-west corner)"
    )]
    TileName { path: PathBuf },
    #[error("SRTM tile {path}: {message}")]
    Zip { path: PathBuf, message: String },
    #[error("SRTM folder {path} holds no .hgt or .hgt.zip tiles")]
    NoTiles { path: PathBuf },
    #[error("SRTM tile {path} appears twice in the folder (as {other})")]
    DuplicateTile { path: PathBuf, other: PathBuf },
}
