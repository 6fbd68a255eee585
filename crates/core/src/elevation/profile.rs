//! Heights along a road and the grades they give. Pure: heights come from a
//! [`HeightSource`], nothing here reads files or knows the road graph (the pass over a
//! whole graph is `ingest::heights`).
//!
//! - Vertices on the ground take the terrain height (bilinear in the DEM). A vertex with
//!   no height (outside the tiles) is interpolated along the road from its neighbours.
//! - Bridges and tunnels do not follow the terrain: their inner vertices are interpolated
//!   linearly, by distance, between the heights at the structure's two ends. In a graph a
//!   bridge may be split into several edges; a node all of whose edges are bridges or
//!   tunnels has its height interpolated the same way between the nearest ground nodes
//!   (a discrete Laplace equation weighted by edge length, which on a chain is exactly
//!   linear interpolation by distance).
//! - Ground heights are then lightly smoothed along the road with a triangular kernel
//!   [`ElevationParams::smoothing_window_m`] wide (weighted by the road length each vertex
//!   stands for): SRTM's bilinear surface has kinks at every 30 or 90 m posting and a few
//!   metres of noise, which would otherwise show as grade spikes. The ends of an edge are
//!   kept at their node's height so that edges meeting at a node agree.

use crate::geometry::geodesy::haversine_m;

use super::HeightSource;
use crate::vocab::{LonLat, RoadClass};

/// Grades steeper than this (±) in a grade profile are clipped: the steepest public roads
/// are around 35 %, and a steeper step is a DEM artefact (a cliff edge, a building) on a
/// short segment.
pub const MAX_GRADE: f64 = 0.35;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElevationParams {
    /// Width of the triangular smoothing kernel of [`way_heights`]. Default 40 m.
    pub smoothing_window_m: f64,
    /// Spacing of the DEM's samples (92.6 m for SRTM 3 arc-second tiles): sets the
    /// smoothing along roads of [`graph_shape_elevation`] ([`road_window_m`]).
    pub posting_m: f64,
    /// Keep each road's smoothed profile within the grade its class is built to
    /// ([`design_max_grade`], [`limit_grades`]). Default on.
    pub design_limits: bool,
}

impl Default for ElevationParams {
    fn default() -> Self {
        Self {
            smoothing_window_m: 40.0,
            posting_m: 92.6,
            design_limits: true,
        }
    }
}

/// Width of the smoothing kernel along a road of `class` on a DEM of `posting_m`, in DEM
/// postings: 3.3 on motorways and trunks (300 m on SRTM3: built to 6–8 % with vertical
/// curves hundreds of metres long, so anything shorter is DEM noise), 2.2 on primary and
/// secondary roads (200 m), 1.6 on tertiary and unclassified ones (150 m), 1.1 on
/// streets (100 m: steep short ramps are real there). Never under 40 m. The choice and
/// its effect on grades and energy: docs/model.md, "Grades".
pub fn road_window_m(class: RoadClass, posting_m: f64) -> f64 {
    use RoadClass as C;
    let postings = match class {
        C::Motorway | C::MotorwayLink | C::Trunk | C::TrunkLink => 3.3,
        C::Primary | C::PrimaryLink | C::Secondary | C::SecondaryLink => 2.2,
        C::Tertiary | C::TertiaryLink | C::Unclassified => 1.6,
        C::Residential | C::LivingStreet | C::Service | C::Ferry => 1.1,
    };
    (postings * posting_m).max(40.0)
}

/// The steepest grade a road of `class` is built to: the maximum grades of road design
/// norms for mountainous terrain at the design speeds of each class (AASHTO's Green Book:
/// 5–6 % on freeways, 8–10 % on arterials, 10–12 % on collectors, 12–16 % on local roads;
/// Spain's Norma 3.1-IC: 5–10 % with 2 % more as an exception). A smoothed DEM profile
/// steeper than this along a road is the DEM's error, not the road (a road cut into a
/// valley side sampled partly on the slope, a way drawn straight over a spur it winds
/// round or tunnels through), and [`limit_grades`] takes it out. Streets keep
/// [`MAX_GRADE`]: short steep ramps are real there. The choice and its effect on grades
/// and energy: docs/model.md, "Grades".
pub fn design_max_grade(class: RoadClass) -> f64 {
    use RoadClass as C;
    match class {
        C::Motorway | C::MotorwayLink => 0.07,
        C::Trunk | C::TrunkLink => 0.09,
        C::Primary | C::PrimaryLink => 0.11,
        C::Secondary | C::SecondaryLink => 0.13,
        C::Tertiary | C::TertiaryLink | C::Unclassified => 0.16,
        C::Residential | C::LivingStreet | C::Service | C::Ferry => MAX_GRADE,
    }
}

/// The heights closest to `h` (least squares, each point weighted by the road length it
/// stands for) whose every segment `j` (from point `j` to `j + 1`, `s` the distances along
/// the road) climbs or falls at most `max_grade[j]`: the projection onto the profiles the
/// road can have. Where `h` keeps within the limits it is left exactly as it is; a stretch
/// too steep is flattened and the height it cannot climb there is spread over the road
/// around it, as little as the limits allow. Dykstra's alternating projections over the
/// segments, swept forwards then backwards (each segment's constraint projects exactly in
/// closed form), until no height moves by more than a millimetre.
pub fn limit_grades(s: &[f64], h: &mut [f64], max_grade: &[f64]) {
    limit_grades_holding(s, h, max_grade, &[]);
}

/// [`limit_grades`] with the points where `fixed` is true held at their heights (a road's
/// nodes, once the roads meeting there agree on them): only the others move. A segment
/// between two held points stays as it is. `fixed` may be empty (nothing held).
pub fn limit_grades_holding(s: &[f64], h: &mut [f64], max_grade: &[f64], fixed: &[bool]) {
    let n = h.len();
    if n < 2 || s.len() != n || max_grade.len() + 1 != n || !(fixed.is_empty() || fixed.len() == n)
    {
        return;
    }
    let held = |i: usize| fixed.get(i).copied().unwrap_or(false);
    let span = |j: usize| {
        let a = if j > 0 { s[j] - s[j - 1] } else { 0.0 };
        let b = if j + 1 < n { s[j + 1] - s[j] } else { 0.0 };
        ((a + b) / 2.0).max(1e-3)
    };
    let w: Vec<f64> = (0..n).map(span).collect();
    let cap: Vec<f64> = (0..n - 1)
        .map(|j| max_grade[j].max(0.0) * (s[j + 1] - s[j]).max(0.0))
        .collect();
    if (0..n - 1).all(|j| (h[j + 1] - h[j]).abs() <= cap[j] || (held(j) && held(j + 1))) {
        return;
    }
    // Dykstra's increments, one pair per segment.
    let mut inc = vec![[0.0f64; 2]; n - 1];
    let mut project = |j: usize, h: &mut [f64]| -> f64 {
        let (a, b) = (h[j] + inc[j][0], h[j + 1] + inc[j][1]);
        let rise = b - a;
        let excess = rise.abs() - cap[j];
        let (a2, b2) = if excess <= 0.0 {
            (a, b)
        } else {
            let shift = excess * rise.signum();
            match (held(j), held(j + 1)) {
                (true, true) => (a, b),
                (true, false) => (a, b - shift),
                (false, true) => (a + shift, b),
                // Move the two ends towards each other in inverse proportion to their
                // weights.
                (false, false) => {
                    let shift = shift / (w[j] + w[j + 1]);
                    (a + shift * w[j + 1], b - shift * w[j])
                }
            }
        };
        inc[j] = [a - a2, b - b2];
        let moved = (h[j] - a2).abs().max((h[j + 1] - b2).abs());
        h[j] = a2;
        h[j + 1] = b2;
        moved
    };
    for sweep in 0..LIMIT_SWEEPS {
        let mut moved: f64 = 0.0;
        if sweep % 2 == 0 {
            for j in 0..n - 1 {
                moved = moved.max(project(j, h));
            }
        } else {
            for j in (0..n - 1).rev() {
                moved = moved.max(project(j, h));
            }
        }
        if moved < 1e-3 {
            break;
        }
    }
}

/// Sweeps [`limit_grades`] makes at most; a road converges in tens.
const LIMIT_SWEEPS: usize = 2000;

/// DEM samples along a road are taken at least this often (besides every vertex), so a
/// long straight segment averages the terrain under it rather than its two ends.
pub const ROAD_SAMPLE_M: f64 = 15.0;

/// Heights of a way's vertices (`points` as `[lon, lat]`). `on_structure[i]` tells whether
/// segment `i` (from vertex `i` to `i + 1`) is a bridge or tunnel; it may be empty (no
/// structures) or have one entry per segment. The way's end vertices are taken to be on
/// the ground. `None` when no vertex has a known height, or `on_structure` has a wrong
/// length.
pub fn way_heights(
    points: &[[f64; 2]],
    on_structure: &[bool],
    source: &impl HeightSource,
    params: &ElevationParams,
) -> Option<Vec<f64>> {
    let n = points.len();
    if n == 0 || !(on_structure.is_empty() || on_structure.len() + 1 == n) {
        return None;
    }
    let structure = |seg: usize| on_structure.get(seg).copied().unwrap_or(false);
    // A vertex between two structure segments is in the air.
    let in_air = |i: usize| i > 0 && i + 1 < n && structure(i - 1) && structure(i);
    let s = cumulative_m(points);
    let raw: Vec<Option<f64>> = (0..n)
        .map(|i| {
            if in_air(i) {
                None
            } else {
                source.height_m(LonLat::from(points[i]))
            }
        })
        .collect();
    // Ground vertices first: fill unknown ones along the road, smooth, then hang the
    // structures between their ends.
    let ground: Vec<usize> = (0..n).filter(|&i| !in_air(i)).collect();
    let ground_s: Vec<f64> = ground.iter().map(|&i| s[i]).collect();
    let ground_h = fill_along(
        &ground_s,
        &ground.iter().map(|&i| raw[i]).collect::<Vec<_>>(),
    )?;
    let fixed = vec![false; ground.len()];
    let smoothed = smooth_along(&ground_s, &ground_h, &fixed, params.smoothing_window_m);
    let mut known: Vec<Option<f64>> = vec![None; n];
    for (k, &i) in ground.iter().enumerate() {
        known[i] = Some(smoothed[k]);
    }
    fill_along(&s, &known)
}

/// Local linear regression at `x` over samples `(s, h)` (sorted by `s`), triangular kernel
/// `window_m` wide, each sample weighted by the road length it stands for; a steady slope
/// comes out exactly, even at a road's end where the kernel is one-sided. The nearest
/// sample's value where the kernel holds fewer than two.
pub fn local_linear(s: &[f64], h: &[f64], x: f64, window_m: f64) -> f64 {
    let half = window_m / 2.0;
    let lo = s.partition_point(|&v| v < x - half);
    let hi = s.partition_point(|&v| v <= x + half);
    let (mut sw, mut swd, mut swdd, mut swh, mut swdh) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for j in lo..hi {
        let d = s[j] - x;
        let span = {
            let a = if j > 0 { s[j] - s[j - 1] } else { 0.0 };
            let b = if j + 1 < s.len() {
                s[j + 1] - s[j]
            } else {
                0.0
            };
            ((a + b) / 2.0).max(1e-3)
        };
        let w = (1.0 - d.abs() / half).max(0.0) * span;
        sw += w;
        swd += w * d;
        swdd += w * d * d;
        swh += w * h[j];
        swdh += w * d * h[j];
    }
    if sw <= 0.0 || hi - lo < 2 {
        let k = s.partition_point(|&v| v < x).min(s.len() - 1);
        let k = if k > 0 && (x - s[k - 1]).abs() < (s[k] - x).abs() {
            k - 1
        } else {
            k
        };
        return h[k];
    }
    let det = sw * swdd - swd * swd;
    let slope = if det > 1e-9 * sw * sw * half * half {
        (sw * swdh - swd * swh) / det
    } else {
        0.0
    };
    (swh - slope * swd) / sw
}

/// Rise over run of each segment of `shape_lonlat` with heights `heights_m`; 0 for a
/// segment without length. Raw (not clipped).
pub fn segment_grades(shape_lonlat: &[[f64; 2]], heights_m: &[f32]) -> Vec<f64> {
    shape_lonlat
        .windows(2)
        .zip(heights_m.windows(2))
        .map(|(p, h)| {
            let run = haversine_m(p[0], p[1]);
            if run > 1e-3 {
                f64::from(h[1] - h[0]) / run
            } else {
                0.0
            }
        })
        .collect()
}

pub fn cumulative_m(points: &[[f64; 2]]) -> Vec<f64> {
    let mut s = Vec::with_capacity(points.len());
    let mut total = 0.0;
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            total += haversine_m(points[i - 1], *p);
        }
        s.push(total);
    }
    s
}

/// Unknown values linearly interpolated by distance between known ones, held constant
/// beyond the first and last known. `None` when nothing is known.
fn fill_along(s: &[f64], values: &[Option<f64>]) -> Option<Vec<f64>> {
    let known: Vec<usize> = (0..values.len())
        .filter(|&i| values[i].is_some_and(f64::is_finite))
        .collect();
    let (&first, &last) = (known.first()?, known.last()?);
    let value = |i: usize| values[i].unwrap_or(0.0);
    let mut out = vec![0.0; values.len()];
    for (i, o) in out.iter_mut().enumerate() {
        *o = if i <= first {
            value(first)
        } else if i >= last {
            value(last)
        } else {
            // The known neighbours around i.
            let k = known.partition_point(|&j| j < i);
            let (a, b) = (known[k - 1], known[k]);
            if b == i {
                value(i)
            } else {
                let span = s[b] - s[a];
                let t = if span > 0.0 {
                    (s[i] - s[a]) / span
                } else {
                    0.5
                };
                value(a) + t * (value(b) - value(a))
            }
        };
    }
    Some(out)
}

/// Triangular-kernel smoothing by distance: at each vertex, the value at that point of a
/// straight line fitted by weighted least squares to its neighbours (local linear
/// regression), so a steady slope stays exactly itself even at a way's ends, where the
/// kernel is one-sided. Each vertex is weighted by the kernel and by the length of road it
/// stands for (half of each adjacent segment); `fixed` vertices keep their value.
fn smooth_along(s: &[f64], h: &[f64], fixed: &[bool], window_m: f64) -> Vec<f64> {
    let n = h.len();
    let half = window_m / 2.0;
    if n < 3 || half.is_nan() || half <= 0.0 {
        return h.to_vec();
    }
    let span = |j: usize| {
        let a = if j > 0 { s[j] - s[j - 1] } else { 0.0 };
        let b = if j + 1 < n { s[j + 1] - s[j] } else { 0.0 };
        ((a + b) / 2.0).max(1e-3)
    };
    let mut out = h.to_vec();
    let mut lo = 0;
    for i in 0..n {
        if fixed[i] {
            continue;
        }
        while s[i] - s[lo] > half {
            lo += 1;
        }
        let (mut sw, mut swd, mut swdd, mut swh, mut swdh) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut j = lo;
        while j < n && s[j] - s[i] <= half {
            let d = s[j] - s[i];
            let w = (1.0 - d.abs() / half).max(0.0) * span(j);
            sw += w;
            swd += w * d;
            swdd += w * d * d;
            swh += w * h[j];
            swdh += w * d * h[j];
            j += 1;
        }
        if sw <= 0.0 {
            continue;
        }
        let det = sw * swdd - swd * swd;
        // With a single neighbour in reach the slope is unknown: plain weighted mean.
        let slope = if det > 1e-9 * sw * sw * half * half {
            (sw * swdh - swd * swh) / det
        } else {
            0.0
        };
        out[i] = (swh - slope * swd) / sw;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::geodesy::LocalProjection;

    const ORIGIN: [f64; 2] = [14.5, 35.9];

    /// Points every `spacing_m` metres eastward from ORIGIN.
    fn east_line(count: usize, spacing_m: f64) -> Vec<[f64; 2]> {
        let proj = LocalProjection::new(ORIGIN);
        (0..count)
            .map(|i| proj.to_lonlat([i as f64 * spacing_m, 0.0]))
            .collect()
    }

    /// Terrain rising `grade` eastward from 100 m at ORIGIN.
    fn incline(grade: f64) -> impl Fn(LonLat) -> Option<f64> {
        let proj = LocalProjection::new(ORIGIN);
        move |at: LonLat| Some(100.0 + grade * proj.to_local(at.to_array())[0])
    }

    #[test]
    fn a_uniform_incline_gives_its_grade_after_smoothing() {
        let points = east_line(30, 10.0);
        let h = way_heights(&points, &[], &incline(0.05), &ElevationParams::default())
            .unwrap_or_default();
        let h32: Vec<f32> = h.iter().map(|&v| v as f32).collect();
        for g in segment_grades(&points, &h32) {
            assert!((g - 0.05).abs() < 2e-3, "{g}");
        }
    }

    #[test]
    fn bridges_are_interpolated_over_a_valley() {
        // Flat at 50 m except a 20 m deep valley between 100 and 200 m east; the bridge
        // spans 80..220 m.
        let proj = LocalProjection::new(ORIGIN);
        let valley = move |at: LonLat| {
            let x = proj.to_local(at.to_array())[0];
            Some(if (100.0..=200.0).contains(&x) {
                30.0
            } else {
                50.0
            })
        };
        let points = east_line(31, 10.0);
        let on_structure: Vec<bool> = (0..30).map(|i| (8..22).contains(&i)).collect();
        let params = ElevationParams {
            smoothing_window_m: 0.0,
            ..ElevationParams::default()
        };
        let h = way_heights(&points, &on_structure, &valley, &params).unwrap_or_default();
        for (i, v) in h.iter().enumerate() {
            assert!((v - 50.0).abs() < 1e-6, "vertex {i}: {v}");
        }
        // Without the bridge the road dives into the valley.
        let h = way_heights(&points, &[], &valley, &params).unwrap_or_default();
        assert!((h[15] - 30.0).abs() < 1e-6);
        // A wrong-length structure list is refused, not guessed.
        assert!(way_heights(&points, &[true; 3], &valley, &params).is_none());
    }

    #[test]
    fn unknown_heights_are_interpolated_and_nothing_known_is_none() {
        let points = east_line(5, 10.0);
        let proj = LocalProjection::new(ORIGIN);
        // Known only at x = 0 (10 m) and x = 40 (30 m).
        let sparse = move |at: LonLat| {
            let x = proj.to_local(at.to_array())[0];
            if x < 1.0 {
                Some(10.0)
            } else if x > 39.0 {
                Some(30.0)
            } else {
                None
            }
        };
        let params = ElevationParams {
            smoothing_window_m: 0.0,
            ..ElevationParams::default()
        };
        let h = way_heights(&points, &[], &sparse, &params).unwrap_or_default();
        assert!((h[2] - 20.0).abs() < 1e-6, "{h:?}");
        assert!(way_heights(&points, &[], &|_: LonLat| None, &params).is_none());
    }

    #[test]
    fn smoothing_removes_a_spike_and_keeps_fixed_ends() {
        let s: Vec<f64> = (0..11).map(|i| f64::from(i) * 10.0).collect();
        let mut h = vec![0.0; 11];
        h[5] = 10.0;
        let mut fixed = vec![false; 11];
        fixed[0] = true;
        fixed[10] = true;
        let out = smooth_along(&s, &h, &fixed, 40.0);
        assert!(out[5] < 6.0 && out[5] > 3.0, "{out:?}");
        assert!(out[4] > 0.0 && out[6] > 0.0);
        // Total "mass" is conserved away from the ends.
        let total: f64 = out.iter().sum();
        assert!((total - 10.0).abs() < 1e-9, "{total}");
    }

    #[test]
    fn limit_grades_leaves_a_road_within_its_limits_alone() {
        let s: Vec<f64> = (0..20).map(|i| 25.0 * f64::from(i)).collect();
        let mut h: Vec<f64> = s
            .iter()
            .map(|x| 100.0 + 0.08 * x + (x / 40.0).sin())
            .collect();
        let before = h.clone();
        limit_grades(&s, &mut h, &[0.11; 19]);
        assert_eq!(h, before);
    }

    #[test]
    fn limit_grades_is_the_least_squares_profile_within_the_limits() {
        // Two points 100 m apart, 20 m apart in height, 10 % allowed: each moves 5 m.
        let mut h = vec![0.0, 20.0];
        limit_grades(&[0.0, 100.0], &mut h, &[0.10]);
        assert!(
            (h[0] - 5.0).abs() < 1e-3 && (h[1] - 15.0).abs() < 1e-3,
            "{h:?}"
        );
        // A 30 m spur drawn over in 200 m of a flat 2 km road, 11 % allowed.
        let s: Vec<f64> = (0..=200).map(|i| 10.0 * f64::from(i)).collect();
        let raw: Vec<f64> = s
            .iter()
            .map(|&x| 30.0 * (1.0 - (x - 1000.0).abs() / 100.0).max(0.0))
            .collect();
        let mut h = raw.clone();
        limit_grades(&s, &mut h, &[0.11; 200]);
        for w in h.windows(2) {
            assert!((w[1] - w[0]).abs() <= 0.11 * 10.0 + 1e-3, "{w:?}");
        }
        // Shifting every height alike keeps the limits, so the projection keeps the
        // length-weighted mean height; the spur is lowered, the road beside it raised.
        let weights: Vec<f64> = (0..s.len())
            .map(|i| if i == 0 || i == 200 { 5.0 } else { 10.0 })
            .collect();
        let mean = |v: &[f64]| v.iter().zip(&weights).map(|(a, w)| a * w).sum::<f64>();
        assert!((mean(&h) - mean(&raw)).abs() < 0.05 * weights.iter().sum::<f64>() * 1e-2);
        let top = h.iter().copied().fold(f64::MIN, f64::max);
        assert!(top < 30.0 - 5.0 && top > 5.0, "{top}");
        assert!(h[90] > raw[90] - 1e-9 && h[0] > -1e-6, "{:?}", &h[85..95]);
        // Optimal: no small feasible move towards the raw heights lowers the squared error.
        let cost = |v: &[f64]| -> f64 {
            v.iter()
                .zip(&raw)
                .zip(&weights)
                .map(|((a, b), w)| w * (a - b) * (a - b))
                .sum()
        };
        let feasible = |v: &[f64]| {
            v.windows(2)
                .all(|w| (w[1] - w[0]).abs() <= 0.11 * 10.0 + 2e-3)
        };
        for t in [0.01, 0.05, 0.2] {
            let toward: Vec<f64> = h.iter().zip(&raw).map(|(a, b)| a + t * (b - a)).collect();
            assert!(!feasible(&toward) || cost(&toward) >= cost(&h) - 1e-6);
        }
    }

    #[test]
    fn limit_grades_holding_moves_only_the_free_points() {
        // A road bent to its node: 12 m down over the last 40 m of a 200 m road on the
        // level, the end held; 10 % allowed. The end stays, the road before it takes the
        // slope, and a segment between two held points is left as it is.
        let s: Vec<f64> = (0..=20).map(|i| 10.0 * f64::from(i)).collect();
        let mut h: Vec<f64> = s
            .iter()
            .map(|&x| {
                if x <= 160.0 {
                    0.0
                } else {
                    -12.0 * (x - 160.0) / 40.0
                }
            })
            .collect();
        let mut fixed = vec![false; 21];
        fixed[0] = true;
        fixed[20] = true;
        limit_grades_holding(&s, &mut h, &[0.10; 20], &fixed);
        assert_eq!(h[0], 0.0);
        assert_eq!(h[20], -12.0);
        for w in h.windows(2) {
            assert!((w[1] - w[0]).abs() <= 1.0 + 1e-3, "{h:?}");
        }
        let mut cliff = vec![0.0, 30.0];
        limit_grades_holding(&[0.0, 10.0], &mut cliff, &[0.10], &[true, true]);
        assert_eq!(cliff, vec![0.0, 30.0]);
    }
}
