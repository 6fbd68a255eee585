//! A position on the WGS84 ellipsoid, always longitude first.

use serde::{Deserialize, Serialize};

/// A WGS84 position in degrees. Longitude first, as in GeoJSON, OSRM's URLs and the graph's
/// `[lon, lat]` arrays: every function that takes a position takes this type, so a
/// `(lat, lon)` pair cannot be passed the wrong way round. Serialized as `[lon, lat]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct LonLat {
    pub lon: f64,
    pub lat: f64,
}

impl LonLat {
    pub const fn new(lon: f64, lat: f64) -> Self {
        Self { lon, lat }
    }

    /// Finite, latitude within ±90° and longitude within ±180°.
    pub fn is_valid(self) -> bool {
        self.problem().is_none()
    }

    /// What is wrong with the position, if anything: the one rule every layer checks
    /// coordinates by (each says it in its own words).
    pub fn problem(self) -> Option<CoordinateProblem> {
        if !self.lon.is_finite() || !self.lat.is_finite() {
            Some(CoordinateProblem::NotFinite)
        } else if !(-180.0..=180.0).contains(&self.lon) {
            Some(CoordinateProblem::Longitude)
        } else if !(-90.0..=90.0).contains(&self.lat) {
            Some(CoordinateProblem::Latitude)
        } else {
            None
        }
    }

    /// `[lon, lat]`, the layout of the graph's coordinate arrays.
    pub const fn to_array(self) -> [f64; 2] {
        [self.lon, self.lat]
    }
}

/// Why a position is not one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordinateProblem {
    NotFinite,
    /// Longitude outside [-180, 180].
    Longitude,
    /// Latitude outside [-90, 90].
    Latitude,
}

impl CoordinateProblem {
    pub fn reason(self) -> &'static str {
        match self {
            CoordinateProblem::NotFinite => "not a finite number",
            CoordinateProblem::Longitude => "longitude outside [-180, 180]",
            CoordinateProblem::Latitude => "latitude outside [-90, 90]",
        }
    }
}

impl From<[f64; 2]> for LonLat {
    fn from([lon, lat]: [f64; 2]) -> Self {
        Self { lon, lat }
    }
}

impl From<LonLat> for [f64; 2] {
    fn from(p: LonLat) -> Self {
        p.to_array()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serializes_longitude_first() {
        let p = LonLat::new(14.5, 35.9);
        assert_eq!(serde_json::to_string(&p).unwrap(), "[14.5,35.9]");
        let back: LonLat = serde_json::from_str("[14.5,35.9]").unwrap();
        assert_eq!(back, p);
        assert_eq!(LonLat::from([1.0, 2.0]).lat, 2.0);
    }

    #[test]
    fn validity_bounds_latitude_and_longitude() {
        assert!(LonLat::new(180.0, -90.0).is_valid());
        assert!(!LonLat::new(14.5, 91.0).is_valid());
        assert!(!LonLat::new(-180.5, 0.0).is_valid());
        assert!(!LonLat::new(f64::NAN, 0.0).is_valid());
    }
}
