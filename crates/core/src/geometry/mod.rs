//! Road geometry: curves along a polyline (radius, angle, side), turn angle and effective
//! corner radius at intersections, the direction a road leaves an intersection in as
//! OSRM's guidance measures it, geodesic helpers, and polyline simplification for
//! drawing. Pure functions of coordinates: nothing here knows the road graph (the snapping
//! index over it is `graph::snap`).

pub mod curves;
pub mod geodesy;
pub mod representative;
pub mod simplify;
pub mod turns;
