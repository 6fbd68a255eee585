//! Geodesic helpers on WGS84 `[lon, lat]` degrees. Distances use the haversine formula on
//! the mean Earth radius (error < 0.5 % against the ellipsoid, far below OSM's own noise);
//! local work (curves, snapping) uses an equirectangular projection around a reference
//! point, exact enough over the few kilometres it is used on.

/// Mean Earth radius (IUGG), metres.
pub const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// Great-circle distance between two `[lon, lat]` points, metres.
pub fn haversine_m(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (lon1, lat1) = (a[0].to_radians(), a[1].to_radians());
    let (lon2, lat2) = (b[0].to_radians(), b[1].to_radians());
    let h = ((lat2 - lat1) / 2.0).sin().powi(2)
        + lat1.cos() * lat2.cos() * ((lon2 - lon1) / 2.0).sin().powi(2);
    2.0 * EARTH_RADIUS_M * h.sqrt().min(1.0).asin()
}

/// Length of a polyline, metres.
pub fn polyline_length_m(points: &[[f64; 2]]) -> f64 {
    points.windows(2).map(|w| haversine_m(w[0], w[1])).sum()
}

/// What the points of a polyline are: `[lon, lat]` degrees (segments measured with
/// [`haversine_m`]) or metres in a [`LocalProjection`] (plain Euclidean segments).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    LonLat,
    LocalMetres,
}

impl Plane {
    fn segment_m(self, a: [f64; 2], b: [f64; 2]) -> f64 {
        match self {
            Plane::LonLat => haversine_m(a, b),
            Plane::LocalMetres => (b[0] - a[0]).hypot(b[1] - a[1]),
        }
    }
}

/// The point `distance_m` along `points` from its first point (clamped to the line: its
/// first point below 0, its last point past the end) and the distance actually walked.
/// `None` when the line has no length (or a segment is not finite).
pub fn point_along(points: &[[f64; 2]], distance_m: f64, plane: Plane) -> Option<([f64; 2], f64)> {
    let distance_m = distance_m.max(0.0);
    let mut walked = 0.0;
    for w in points.windows(2) {
        let seg = plane.segment_m(w[0], w[1]);
        if !seg.is_finite() {
            return None;
        }
        if walked + seg >= distance_m && seg > 0.0 {
            let t = (distance_m - walked) / seg;
            let p = [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ];
            return Some((p, distance_m));
        }
        walked += seg;
    }
    let last = *points.last()?;
    (walked > 1e-6).then_some((last, walked))
}

/// Initial bearing from `a` to `b`, degrees clockwise from north in `[0, 360)`.
pub fn bearing_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (lon1, lat1) = (a[0].to_radians(), a[1].to_radians());
    let (lon2, lat2) = (b[0].to_radians(), b[1].to_radians());
    let dlon = lon2 - lon1;
    let y = dlon.sin() * lat2.cos();
    let x = lat1.cos() * lat2.sin() - lat1.sin() * lat2.cos() * dlon.cos();
    y.atan2(x).to_degrees().rem_euclid(360.0)
}

/// Equirectangular projection to metres east/north of a reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalProjection {
    origin: [f64; 2],
    metres_per_deg_lon: f64,
    metres_per_deg_lat: f64,
}

impl LocalProjection {
    pub fn new(origin: [f64; 2]) -> Self {
        let metres_per_deg_lat = EARTH_RADIUS_M.to_radians();
        Self {
            origin,
            metres_per_deg_lon: metres_per_deg_lat * origin[1].to_radians().cos(),
            metres_per_deg_lat,
        }
    }

    /// `[east_m, north_m]` of a `[lon, lat]` point.
    pub fn to_local(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.origin[0]) * self.metres_per_deg_lon,
            (p[1] - self.origin[1]) * self.metres_per_deg_lat,
        ]
    }

    /// `[lon, lat]` of a local `[east_m, north_m]` point.
    pub fn to_lonlat(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.origin[0] + p[0] / self.metres_per_deg_lon,
            self.origin[1] + p[1] / self.metres_per_deg_lat,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_along_interpolates_and_clamps() {
        let shape = [[0.0, 0.0], [0.001, 0.0]];
        let length = haversine_m(shape[0], shape[1]);
        let (mid, walked) = point_along(&shape, length / 2.0, Plane::LonLat).unwrap();
        assert!((mid[0] - 0.0005).abs() < 1e-9 && (walked - length / 2.0).abs() < 1e-9);
        let (end, walked) = point_along(&shape, length * 3.0, Plane::LonLat).unwrap();
        assert_eq!(end, shape[1]);
        assert!((walked - length).abs() < 1e-9);
        assert_eq!(
            point_along(&shape, -5.0, Plane::LonLat).unwrap().0,
            shape[0]
        );
        let planar = [[0.0, 0.0], [3.0, 4.0]];
        assert_eq!(
            point_along(&planar, 2.5, Plane::LocalMetres).unwrap().0,
            [1.5, 2.0]
        );
        assert!(point_along(&[[1.0, 1.0]], 1.0, Plane::LocalMetres).is_none());
    }

    #[test]
    fn one_degree_of_latitude_is_about_111_km() {
        let d = haversine_m([14.5, 35.0], [14.5, 36.0]);
        assert!((d - 111_195.0).abs() < 10.0, "{d}");
    }

    #[test]
    fn bearings_point_the_right_way() {
        assert!((bearing_deg([0.0, 0.0], [0.0, 1.0]) - 0.0).abs() < 1e-9);
        assert!((bearing_deg([0.0, 0.0], [1.0, 0.0]) - 90.0).abs() < 1e-9);
        assert!((bearing_deg([0.0, 0.0], [0.0, -1.0]) - 180.0).abs() < 1e-9);
        assert!((bearing_deg([0.0, 0.0], [-1.0, 0.0]) - 270.0).abs() < 1e-9);
    }

    #[test]
    fn local_projection_round_trips_and_matches_haversine() {
        let proj = LocalProjection::new([14.5, 35.9]);
        let p = [14.51, 35.905];
        let local = proj.to_local(p);
        let back = proj.to_lonlat(local);
        assert!((back[0] - p[0]).abs() < 1e-12 && (back[1] - p[1]).abs() < 1e-12);
        let planar = (local[0].powi(2) + local[1].powi(2)).sqrt();
        let geodesic = haversine_m([14.5, 35.9], p);
        assert!((planar - geodesic).abs() / geodesic < 1e-3);
    }
}
