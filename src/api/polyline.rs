//! Google's encoded polyline format, as OSRM uses it: precision 5 (`polyline`) or 6
//! (`polyline6`), latitude before longitude in each pair, each value the difference to
//! the previous point, rounded half away from zero as OSRM does.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PolylineError {
    #[error("byte {index} ({byte:#04x}) is not a polyline character")]
    BadCharacter { index: usize, byte: u8 },
    #[error("the polyline ends in the middle of a value")]
    Truncated,
    #[error("the polyline ends after a latitude without its longitude")]
    OddValueCount,
    #[error("a value overflows")]
    Overflow,
}

/// Encodes `[lon, lat]` points (GeoJSON order) with `precision` decimal digits (5 or 6).
pub fn encode(points_lonlat: &[[f64; 2]], precision: u32) -> String {
    let factor = 10f64.powi(precision as i32);
    let mut out = String::with_capacity(points_lonlat.len() * 8);
    let (mut prev_lat, mut prev_lon) = (0i64, 0i64);
    for &[lon, lat] in points_lonlat {
        let lat_i = (lat * factor).round() as i64;
        let lon_i = (lon * factor).round() as i64;
        encode_value(lat_i - prev_lat, &mut out);
        encode_value(lon_i - prev_lon, &mut out);
        prev_lat = lat_i;
        prev_lon = lon_i;
    }
    out
}

fn encode_value(delta: i64, out: &mut String) {
    // Zig-zag: the sign goes to the lowest bit.
    let mut value = if delta < 0 {
        !((delta as u64) << 1)
    } else {
        (delta as u64) << 1
    };
    while value >= 0x20 {
        out.push(char::from((0x20 | (value & 0x1f)) as u8 + 63));
        value >>= 5;
    }
    out.push(char::from(value as u8 + 63));
}

/// Decodes a polyline into `[lon, lat]` points (GeoJSON order).
pub fn decode(encoded: &str, precision: u32) -> Result<Vec<[f64; 2]>, PolylineError> {
    let factor = 10f64.powi(precision as i32);
    let bytes = encoded.as_bytes();
    let mut values = Vec::new();
    let mut index = 0;
    while index < bytes.len() {
        let mut result: u64 = 0;
        let mut shift = 0u32;
        loop {
            let Some(&byte) = bytes.get(index) else {
                return Err(PolylineError::Truncated);
            };
            if !(63..=126).contains(&byte) {
                return Err(PolylineError::BadCharacter { index, byte });
            }
            if shift > 60 {
                return Err(PolylineError::Overflow);
            }
            let chunk = u64::from(byte - 63);
            result |= (chunk & 0x1f) << shift;
            shift += 5;
            index += 1;
            if chunk < 0x20 {
                break;
            }
        }
        let delta = if result & 1 == 1 {
            !(result >> 1) as i64
        } else {
            (result >> 1) as i64
        };
        values.push(delta);
    }
    if values.len() % 2 == 1 {
        return Err(PolylineError::OddValueCount);
    }
    let (mut lat, mut lon) = (0i64, 0i64);
    let mut points = Vec::with_capacity(values.len() / 2);
    for pair in values.chunks_exact(2) {
        lat = lat.checked_add(pair[0]).ok_or(PolylineError::Overflow)?;
        lon = lon.checked_add(pair[1]).ok_or(PolylineError::Overflow)?;
        points.push([lon as f64 / factor, lat as f64 / factor]);
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_googles_reference_example() {
        // The example of Google's format documentation, given there as (lat, lng).
        let points = [[-120.2, 38.5], [-120.95, 40.7], [-126.453, 43.252]];
        assert_eq!(encode(&points, 5), "_p~iF~ps|U_ulLnnqC_mqNvxq`@");
    }

    #[test]
    fn decodes_an_osrm_polyline6_geometry() {
        // Start of the geometry osrm-routed returned for Malta (peers/examples), whose
        // first waypoint it reports at [14.478288, 35.825796].
        let points = decode("ggsicA_|trZeE{z@", 6).unwrap();
        assert_eq!(points[0], [14.478288, 35.825796]);
        assert_eq!(points.len(), 2);
        assert_eq!(encode(&points, 6), "ggsicA_|trZeE{z@");
    }

    #[test]
    fn round_trips_at_both_precisions() {
        let points = [
            [14.5, 35.9],
            [14.500001, 35.899999],
            [-0.000001, 0.0],
            [179.999999, -89.5],
        ];
        for precision in [5, 6] {
            let decoded = decode(&encode(&points, precision), precision).unwrap();
            let tolerance = 0.51 / 10f64.powi(precision as i32);
            for (a, b) in points.iter().zip(&decoded) {
                assert!((a[0] - b[0]).abs() <= tolerance && (a[1] - b[1]).abs() <= tolerance);
            }
        }
    }

    #[test]
    fn rounds_half_away_from_zero_like_osrm() {
        assert_eq!(encode(&[[0.0, 0.000005]], 5), encode(&[[0.0, 0.00001]], 5));
        assert_eq!(
            encode(&[[0.0, -0.000005]], 5),
            encode(&[[0.0, -0.00001]], 5)
        );
    }

    #[test]
    fn rejects_broken_input() {
        assert_eq!(decode("_p~iF", 5), Err(PolylineError::OddValueCount));
        assert_eq!(decode("_p~i", 5), Err(PolylineError::Truncated));
        assert!(matches!(
            decode("_p iF~ps|U", 5),
            Err(PolylineError::BadCharacter { index: 2, .. })
        ));
        assert!(decode("", 5).unwrap().is_empty());
    }
}
