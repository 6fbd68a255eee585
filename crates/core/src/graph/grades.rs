//! The grade profile of an edge, read off the heights stored in the graph.

use super::RoadGraph;
use crate::elevation::profile::{MAX_GRADE, segment_grades};
use crate::geometry::geodesy::haversine_m;

/// A stretch of constant grade along an edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradeStep {
    /// Where it starts, from the edge's tail.
    pub from_m: f64,
    pub length_m: f64,
    /// Rise over run, clipped to ±[`MAX_GRADE`].
    pub grade: f64,
}

/// The grade profile of `edge`, one step per shape segment. A graph without elevation
/// gives grade 0 throughout.
pub fn edge_grade_profile(graph: &RoadGraph, edge: u32) -> Vec<GradeStep> {
    let shape = graph.edge_shape(edge);
    let grades = match graph.edge_elevation_m(edge) {
        Some(h) if h.len() == shape.len() => segment_grades(shape, h),
        _ => vec![0.0; shape.len().saturating_sub(1)],
    };
    let mut from_m = 0.0;
    shape
        .windows(2)
        .zip(grades)
        .map(|(p, grade)| {
            let length_m = haversine_m(p[0], p[1]);
            let step = GradeStep {
                from_m,
                length_m,
                grade: grade.clamp(-MAX_GRADE, MAX_GRADE),
            };
            from_m += length_m;
            step
        })
        .collect()
}
