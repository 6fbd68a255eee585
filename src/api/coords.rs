//! Checking `[lon, lat]` coordinates, and reading OSRM's coordinate path segment.

use super::error::{ApiError, ErrorCode};
use super::polyline;
use crate::vocab::{CoordinateProblem, LonLat};

/// Checks that a `[lon, lat]` pair is finite and in range; `what` names it in the error
/// (e.g. `origin`, `vias[2]`, `coordinate 3`).
pub fn check_lonlat(what: &str, lonlat: [f64; 2]) -> Result<[f64; 2], ApiError> {
    let [lon, lat] = lonlat;
    let message = match LonLat::from(lonlat).problem() {
        None => return Ok(lonlat),
        Some(CoordinateProblem::NotFinite) => {
            format!("{what}: coordinates must be finite numbers, got [{lon}, {lat}]")
        }
        Some(CoordinateProblem::Longitude) => {
            format!("{what}: longitude {lon} is outside [-180, 180] (coordinates are [lon, lat])")
        }
        Some(CoordinateProblem::Latitude) => {
            format!("{what}: latitude {lat} is outside [-90, 90] (coordinates are [lon, lat])")
        }
    };
    Err(ApiError::invalid_coordinate(message))
}

/// The error osrm-routed gives for a path it cannot read.
fn invalid_url(position: usize) -> ApiError {
    ApiError::bad_request(
        ErrorCode::InvalidUrl,
        format!("URL string malformed close to position {position}"),
    )
}

/// Reads OSRM's `{coordinates}` path segment: `lon,lat;lon,lat;...`, `polyline(...)` or
/// `polyline6(...)`, with an optional `.json` format suffix. `offset` is where the segment
/// starts in the URL path, for OSRM's "close to position" messages. Values out of range
/// give OSRM's `InvalidValue`.
pub fn parse_osrm_coordinates(segment: &str, offset: usize) -> Result<Vec<[f64; 2]>, ApiError> {
    let segment = segment.strip_suffix(".json").unwrap_or(segment);
    let points = if let Some(inner) = strip_wrapper(segment, "polyline6(") {
        polyline::decode(inner, 6).map_err(|_| invalid_url(offset + 10))?
    } else if let Some(inner) = strip_wrapper(segment, "polyline(") {
        polyline::decode(inner, 5).map_err(|_| invalid_url(offset + 9))?
    } else {
        let mut points = Vec::new();
        let mut position = offset;
        for pair in segment.split(';') {
            let mut parts = pair.split(',');
            let (Some(lon), Some(lat), None) = (parts.next(), parts.next(), parts.next()) else {
                return Err(invalid_url(position));
            };
            let parse = |text: &str| -> Option<f64> {
                // OSRM's grammar takes plain decimals only: no `inf`, `nan` or exponents.
                let plain = !text.is_empty()
                    && text
                        .bytes()
                        .all(|b| b.is_ascii_digit() || b == b'.' || b == b'-' || b == b'+');
                if plain { text.parse().ok() } else { None }
            };
            let (Some(lon), Some(lat)) = (parse(lon), parse(lat)) else {
                return Err(invalid_url(position));
            };
            points.push([lon, lat]);
            position += pair.len() + 1;
        }
        points
    };
    if points.is_empty() {
        return Err(invalid_url(offset));
    }
    for (index, &point) in points.iter().enumerate() {
        check_lonlat(&format!("coordinate {index}"), point).map_err(|_| {
            ApiError::bad_request(ErrorCode::InvalidValue, "Invalid coordinate value.")
        })?;
    }
    Ok(points)
}

fn strip_wrapper<'a>(segment: &'a str, prefix: &str) -> Option<&'a str> {
    segment.strip_prefix(prefix)?.strip_suffix(')')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_plain_and_encoded_coordinates() {
        let points =
            parse_osrm_coordinates("14.4782881,35.8257961;14.4798934,35.8222762", 0).unwrap();
        assert_eq!(
            points,
            vec![[14.4782881, 35.8257961], [14.4798934, 35.8222762]]
        );
        let encoded = polyline::encode(&points, 5);
        let decoded = parse_osrm_coordinates(&format!("polyline({encoded})"), 0).unwrap();
        assert!((decoded[1][0] - 14.47989).abs() < 1e-5);
        let encoded6 = polyline::encode(&points, 6);
        let decoded = parse_osrm_coordinates(&format!("polyline6({encoded6}).json"), 0).unwrap();
        assert!((decoded[1][1] - 35.822276).abs() < 1e-6);
    }

    #[test]
    fn malformed_paths_are_invalid_url_and_ranges_invalid_value() {
        for bad in ["", "1,2;", "1;2", "1,2,3", "a,b", "inf,1", "nan,1", "1e3,2"] {
            let err = parse_osrm_coordinates(bad, 0).unwrap_err();
            assert_eq!(err.code, ErrorCode::InvalidUrl, "{bad}");
        }
        let err = parse_osrm_coordinates("14,91", 0).unwrap_err();
        assert_eq!(err.code, ErrorCode::InvalidValue);
        let err = parse_osrm_coordinates("181,1", 0).unwrap_err();
        assert_eq!(err.code, ErrorCode::InvalidValue);
    }

    #[test]
    fn native_check_names_the_field() {
        let err = check_lonlat("vias[1]", [f64::NAN, 1.0]).unwrap_err();
        assert_eq!(err.code, ErrorCode::InvalidCoordinate);
        assert!(err.message.contains("vias[1]"));
        assert!(check_lonlat("origin", [14.5, 35.9]).is_ok());
    }
}
