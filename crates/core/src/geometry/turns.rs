//! Turns at intersections: the angle between an incoming and an outgoing edge and the
//! effective radius a car turns on there.
//!
//! Headings come from the geometry within [`HEADING_LOOK_M`] of the node (the chord from the
//! node to the point that far along each shape), not from the last segment alone: OSM ways
//! often end in a short kink where they meet the other road.
//!
//! The corner radius is that of the circular arc tangent to both directions whose tangent
//! points lie at most [`CORNER_TANGENT_MAX_M`] from the node (and within each edge):
//! `R = T / tan(|θ|/2)`. OSM draws intersections as a point where the centre lines meet,
//! so the kerb geometry a driver actually follows is not mapped; the tangent cap stands in
//! for it. With 8 m a right-angle corner gets an 8 m radius, between the 6 m kerb returns of
//! tight urban corners and the ~9 m (30 ft) kerb radius US design guides (AASHTO) use for
//! passenger cars at urban intersections; a car's path runs a little outside the kerb.
//! Gentle deflections get large radii (30° → 30 m), and nothing is tighter than
//! [`MIN_TURN_RADIUS_M`], a passenger car's turning circle radius.

use crate::geometry::geodesy::{LocalProjection, Plane, point_along};

/// How far back along the incoming (and ahead along the outgoing) shape the heading is
/// measured.
pub const HEADING_LOOK_M: f64 = 15.0;
/// Largest distance from the node to the turn's tangent points (see the module docs).
pub const CORNER_TANGENT_MAX_M: f64 = 8.0;
/// Smallest radius reported: a passenger car's minimum turning radius (kerb to kerb about
/// 10–11 m diameter).
pub const MIN_TURN_RADIUS_M: f64 = 5.0;
/// Radius reported for a turn that goes (nearly) straight on: curvature ≈ 0 without an
/// infinity that JSON cannot carry.
pub const STRAIGHT_RADIUS_M: f64 = 10_000.0;

/// The geometry of going from one edge into the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnGeometry {
    /// Signed heading change: + = left, - = right, 0 = straight, 180 = U-turn (an exact
    /// reversal is reported as +180).
    pub angle_deg: f64,
    /// Effective radius of the turn, in `[MIN_TURN_RADIUS_M, STRAIGHT_RADIUS_M]`.
    pub radius_m: f64,
}

/// The turn from `incoming_shape` (travel order, ending at the node) into `outgoing_shape`
/// (starting at the node). Degenerate shapes (fewer than two distinct points) give a
/// straight turn.
pub fn turn_between(incoming_shape: &[[f64; 2]], outgoing_shape: &[[f64; 2]]) -> TurnGeometry {
    let straight = TurnGeometry {
        angle_deg: 0.0,
        radius_m: STRAIGHT_RADIUS_M,
    };
    let Some(&node) = incoming_shape.last().or(outgoing_shape.first()) else {
        return straight;
    };
    if !node[0].is_finite() || !node[1].is_finite() {
        return straight;
    }
    let proj = LocalProjection::new(node);
    let back: Vec<[f64; 2]> = incoming_shape
        .iter()
        .rev()
        .map(|&p| proj.to_local(p))
        .collect();
    let ahead: Vec<[f64; 2]> = outgoing_shape.iter().map(|&p| proj.to_local(p)).collect();
    let (Some((back_point, back_len)), Some((ahead_point, ahead_len))) = (
        point_along(&back, HEADING_LOOK_M, Plane::LocalMetres),
        point_along(&ahead, HEADING_LOOK_M, Plane::LocalMetres),
    ) else {
        return straight;
    };
    // Heading in: from the point behind towards the node; heading out: node to point ahead.
    let back_origin = back[0];
    let ahead_origin = ahead[0];
    let h_in = (back_origin[1] - back_point[1]).atan2(back_origin[0] - back_point[0]);
    let h_out = (ahead_point[1] - ahead_origin[1]).atan2(ahead_point[0] - ahead_origin[0]);
    let mut turn = (h_out - h_in).rem_euclid(std::f64::consts::TAU);
    if turn > std::f64::consts::PI {
        turn -= std::f64::consts::TAU;
    }
    let angle_deg = turn.to_degrees();
    let tangent_m = CORNER_TANGENT_MAX_M.min(back_len).min(ahead_len);
    let half = turn.abs() / 2.0;
    let radius_m = if half.tan() <= tangent_m / STRAIGHT_RADIUS_M {
        STRAIGHT_RADIUS_M
    } else {
        (tangent_m / half.tan()).clamp(MIN_TURN_RADIUS_M, STRAIGHT_RADIUS_M)
    };
    TurnGeometry {
        angle_deg,
        radius_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NODE: [f64; 2] = [14.5, 35.9];

    /// Shapes from local metre offsets around NODE.
    fn shape(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let proj = LocalProjection::new(NODE);
        points.iter().map(|&p| proj.to_lonlat(p)).collect()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn right_angle_turns_have_the_urban_corner_radius() {
        // Driving north into the node, then west (left) or east (right).
        let incoming = shape(&[[0.0, -100.0], [0.0, 0.0]]);
        let left = turn_between(&incoming, &shape(&[[0.0, 0.0], [-100.0, 0.0]]));
        let right = turn_between(&incoming, &shape(&[[0.0, 0.0], [100.0, 0.0]]));
        assert!(close(left.angle_deg, 90.0, 0.01), "{left:?}");
        assert!(close(right.angle_deg, -90.0, 0.01), "{right:?}");
        // tan(45°) = 1: the radius equals the tangent cap.
        assert!(close(left.radius_m, CORNER_TANGENT_MAX_M, 0.01), "{left:?}");
        assert!(
            close(right.radius_m, CORNER_TANGENT_MAX_M, 0.01),
            "{right:?}"
        );
    }

    #[test]
    fn straight_on_gentle_sharp_and_u_turns() {
        let incoming = shape(&[[0.0, -100.0], [0.0, 0.0]]);
        let straight = turn_between(&incoming, &shape(&[[0.0, 0.0], [0.0, 100.0]]));
        assert!(close(straight.angle_deg, 0.0, 1e-6), "{straight:?}");
        assert_eq!(straight.radius_m, STRAIGHT_RADIUS_M);
        // 30° to the right: R = 8 / tan(15°) ≈ 29.86 m.
        let a = 30f64.to_radians();
        let gentle = turn_between(
            &incoming,
            &shape(&[[0.0, 0.0], [100.0 * a.sin(), 100.0 * a.cos()]]),
        );
        assert!(close(gentle.angle_deg, -30.0, 0.01), "{gentle:?}");
        assert!(
            close(gentle.radius_m, 8.0 / 15f64.to_radians().tan(), 0.05),
            "{gentle:?}"
        );
        // 150° left: 8 / tan(75°) ≈ 2.1 m, clamped to a car's turning radius.
        let b = 150f64.to_radians();
        let sharp = turn_between(
            &incoming,
            &shape(&[[0.0, 0.0], [-100.0 * b.sin(), 100.0 * b.cos()]]),
        );
        assert!(close(sharp.angle_deg, 150.0, 0.01), "{sharp:?}");
        assert_eq!(sharp.radius_m, MIN_TURN_RADIUS_M);
        let u = turn_between(&incoming, &shape(&[[0.0, 0.0], [0.0, -100.0]]));
        assert!(close(u.angle_deg.abs(), 180.0, 1e-6), "{u:?}");
        assert_eq!(u.radius_m, MIN_TURN_RADIUS_M);
    }

    #[test]
    fn headings_look_past_a_short_kink_at_the_node() {
        // The incoming way runs north but its last 2 m kink 45° to the east; the outgoing
        // way leaves east. Over 15 m the approach is still essentially northbound.
        let incoming = shape(&[[0.0, -100.0], [-2.0, -2.0], [0.0, 0.0]]);
        let outgoing = shape(&[[0.0, 0.0], [100.0, 0.0]]);
        let turn = turn_between(&incoming, &outgoing);
        // Chord from 15 m back: about 7° east of north → about -83°.
        assert!(turn.angle_deg < -75.0 && turn.angle_deg > -88.0, "{turn:?}");
        // The last segment alone would say -45°.
    }

    #[test]
    fn short_edges_limit_the_tangent_length() {
        // A 4 m incoming edge: the arc's tangent points must lie within it.
        let incoming = shape(&[[0.0, -4.0], [0.0, 0.0]]);
        let a = 60f64.to_radians();
        let outgoing = shape(&[[0.0, 0.0], [100.0 * a.sin(), 100.0 * a.cos()]]);
        let turn = turn_between(&incoming, &outgoing);
        assert!(close(turn.angle_deg, -60.0, 0.01), "{turn:?}");
        // 4 / tan(30°) ≈ 6.93 m.
        assert!(
            close(turn.radius_m, 4.0 / 30f64.to_radians().tan(), 0.02),
            "{turn:?}"
        );
    }

    #[test]
    fn degenerate_shapes_are_straight() {
        let incoming = shape(&[[0.0, -100.0], [0.0, 0.0]]);
        for t in [
            turn_between(&[], &[]),
            turn_between(&incoming, &[]),
            turn_between(&incoming, &shape(&[[0.0, 0.0], [0.0, 0.0]])),
            turn_between(&[[f64::NAN, 1.0]], &[[f64::NAN, 1.0]]),
        ] {
            assert_eq!(t.angle_deg, 0.0);
            assert_eq!(t.radius_m, STRAIGHT_RADIUS_M);
        }
    }

    proptest::proptest! {
        /// Any approach and exit: mirroring the junction negates the angle and keeps the
        /// radius; rotating it changes nothing; the radius stays in its documented range
        /// and follows R = T / tan(|θ| / 2) from the tangent cap.
        #[test]
        fn turns_are_mirror_and_rotation_invariant(
            approach_deg in 0.0f64..360.0,
            turn_deg in -179.0f64..179.0,
            rotate_deg in 0.0f64..360.0,
            in_len in 20.0f64..300.0,
            out_len in 20.0f64..300.0,
        ) {
            let dir = |deg: f64| [deg.to_radians().cos(), deg.to_radians().sin()];
            let junction = |a: f64, t: f64, mirror: bool| {
                let m = if mirror { -1.0 } else { 1.0 };
                let (d_in, d_out) = (dir(m * a), dir(m * (a + t)));
                (
                    shape(&[[-in_len * d_in[0], -in_len * d_in[1]], [0.0, 0.0]]),
                    shape(&[[0.0, 0.0], [out_len * d_out[0], out_len * d_out[1]]]),
                )
            };
            let (i, o) = junction(approach_deg, turn_deg, false);
            let base = turn_between(&i, &o);
            proptest::prop_assert!((base.angle_deg - turn_deg).abs() < 0.05, "{base:?}");
            let (mi, mo) = junction(approach_deg, turn_deg, true);
            let mirrored = turn_between(&mi, &mo);
            proptest::prop_assert!((mirrored.angle_deg + base.angle_deg).abs() < 0.05);
            proptest::prop_assert!((mirrored.radius_m - base.radius_m).abs() <= 1e-3 * base.radius_m);
            let (ri, ro) = junction(approach_deg + rotate_deg, turn_deg, false);
            let rotated = turn_between(&ri, &ro);
            proptest::prop_assert!((rotated.angle_deg - base.angle_deg).abs() < 0.05);
            proptest::prop_assert!((rotated.radius_m - base.radius_m).abs() <= 1e-2 * base.radius_m + 1e-3);
            proptest::prop_assert!((MIN_TURN_RADIUS_M..=STRAIGHT_RADIUS_M).contains(&base.radius_m));
            let half = turn_deg.abs().to_radians() / 2.0;
            let expected = (CORNER_TANGENT_MAX_M / half.tan()).clamp(MIN_TURN_RADIUS_M, STRAIGHT_RADIUS_M);
            proptest::prop_assert!((base.radius_m - expected).abs() <= 0.01 * expected + 0.05, "{base:?} vs {expected}");
        }
    }
}
