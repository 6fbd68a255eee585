//! Curves along a road polyline: where they are, how long, their radius, angle and side.
//!
//! Two readings, chosen per shape by how it is drawn ([`detect_curves`]):
//!
//! - **Clean drawings** (mapped from imagery: each vertex lies on the road and its heading
//!   change is the road's own; at most [`MAX_CLEAN_ALTERNATING_SHARE`] of the vertices
//!   turn against both neighbours). A bend is a run of vertices turning the same way; its
//!   angle is the sum of their turns (the angle between the straights either side), its
//!   radius a least-squares circle over the bend's vertices from three on; with one or two
//!   vertices (a kink) the drawing leaves the radius open and the bend gets the largest
//!   radius it allows ([`kink_radius_bound_m`]). Nothing is smoothed, so a roundabout
//!   drawn as 15° chords every 7.6 m measures its 29 m, vertices 50 m apart that turn 12°
//!   each their 240 m, a hairpin its 15 m, and an S-bend splits where the turns change
//!   sign. Checked against 129 labelled real bends (`tests/it/curves_real_bends.rs`).
//! - **Jittery shapes** (GPS traces, densely drawn noisy lines): the smoothed-curvature
//!   detector [`detect_curves_smoothed`] below.
//!
//! Closed loops (roundabouts drawn as rings) have their own circle fit, [`fit_loop`].
//!
//! Smoothed-curvature method (all lengths in metres, in a local equirectangular
//! projection of the shape):
//!
//! 1. Resample the polyline at a fixed spacing (`resample_spacing_m`, shrunk a little so
//!    that it divides the length exactly; the sampling is then symmetric, and detecting on
//!    the reversed shape gives the mirrored result).
//! 2. Heading of each resampled step, unwrapped; smoothed twice with a moving average of
//!    half the smoothing window (a triangular kernel `smoothing_window_m` wide, widened to
//!    2.5 input segments on coarsely drawn shapes so a single vertex's corner becomes a
//!    ramp). Curvature is the derivative of the smoothed heading, i.e. the raw curvature
//!    convolved with that kernel. The kernel is symmetric, so the smoothed curvature of a
//!    constant-radius arc crosses half its plateau exactly at the arc's ends.
//! 3. Runs: stretches where |curvature| ≥ 1/`max_radius_m` with one sign, extended outward
//!    (hysteresis) while the curvature keeps its sign and stays above a quarter of that
//!    threshold. Runs of one sign that touch are merged; a sign change always splits.
//! 4. Angle: the smoothed heading after the run minus the one before. Smoothing conserves
//!    the total heading change, so this is exact once the run spans the kernel's spread, and
//!    robust to vertex noise (it averages the heading of the straights either side); where
//!    both straights are long enough, their directions refine it. At an S-bend's inflection
//!    the smoothed heading is a rounded peak: the kernel's pull, which depends on the gap
//!    between the arcs, is added back, and touching curves are measured again from their
//!    neighbours' positions. Runs under `min_angle_deg` are dropped: that is the noise
//!    filter, since vertex jitter of a few decimetres cannot turn a road by 10°.
//! 5. Radius: a least-squares fit of straight–arc–straight, the arc tangent to both
//!    straights, to the input vertices (searched over log radius), the straights then
//!    re-measured up to the fitted tangent points and the arc fitted again. Past 160° (a
//!    hairpin or loop, where the straights are near parallel) or when that fit fails: a
//!    circle fit to the vertices of the curvature plateau when it has at least
//!    [`MIN_FIT_POINTS`] of them and agrees, else plateau length over angle. An arc never
//!    outruns the shape. Curves whose radius exceeds `max_radius_m` are dropped.
//! 6. Scales: the steps run with the smoothing window and again with four times it, for
//!    flat curves that vertex noise fragments at the fine scale; see [`detect_curves`] for
//!    which pass's curve is kept where both found one.

use crate::geometry::geodesy::{LocalProjection, polyline_length_m};
use crate::vocab::{EdgeCurve, Side};

/// Vertices needed in a curve's core before the circle fit is trusted over length/angle.
pub const MIN_FIT_POINTS: usize = 4;

/// Thresholds of [`detect_curves`]. The defaults suit OSM car roads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveParams {
    /// Spacing of the resampled polyline. Default 2 m: fine enough for a 10 m radius corner
    /// (a 90° one is 16 m of arc), cheap enough for a whole country.
    pub resample_spacing_m: f64,
    /// Width of the triangular smoothing kernel on heading. Default 30 m: averages out
    /// ±0.5 m vertex jitter on shapes drawn every 2 m; a tight corner shorter than the
    /// kernel is still measured, since the radius comes from a fit to the vertices, not
    /// from the smoothed curvature.
    pub smoothing_window_m: f64,
    /// A curve must turn at least this much in total. Default 10°.
    pub min_angle_deg: f64,
    /// Curves flatter than this are not curves. Default 1000 m: at 30 m/s that is 0.9 m/s²
    /// of lateral acceleration, below what makes a driver slow down (MODEL.md §2), while
    /// 500 m highway curves must still be found.
    pub max_radius_m: f64,
    /// Runs of curvature that turn less than this are taken as vertex noise and ignored
    /// before neighbouring runs are merged. Default 3°: above what ±0.5 m of vertex
    /// jitter turns the smoothed heading by, below any curve worth reporting.
    pub noise_angle_deg: f64,
    /// Curves tighter than this are reported at this radius: the tightest circle a
    /// passenger car can drive (its turning radius, `geometry::turns::MIN_TURN_RADIUS_M`);
    /// a centre line drawn tighter than that (a turning loop, a tiny roundabout) is
    /// followed on a wider path. Default 5 m. It is a physical limit, not a stand-in for
    /// an unknown radius: a bend whose radius the drawing leaves open gets the largest
    /// the drawing allows ([`kink_radius_bound_m`]).
    pub min_radius_m: f64,
}

impl Default for CurveParams {
    fn default() -> Self {
        Self {
            resample_spacing_m: 2.0,
            smoothing_window_m: 30.0,
            min_angle_deg: 10.0,
            max_radius_m: 1000.0,
            noise_angle_deg: 3.0,
            min_radius_m: crate::geometry::turns::MIN_TURN_RADIUS_M,
        }
    }
}

/// Curves along `shape_lonlat` (travel order), sorted by offset. Degenerate shapes
/// (fewer than three distinct points, non-finite coordinates) have none. A curve of the
/// coarse pass with radius at least its window replaces the fine curves it overlaps,
/// unless exactly one fine curve of its side overlaps it and turns at least 97 % as much
/// (85 % when another coarse curve lies within a coarse window: their kernels overlap).
///
/// A cleanly drawn shape (as mappers draw from imagery, [`MAX_CLEAN_ALTERNATING_SHARE`])
/// has its bends read off its vertices; a jittery one goes through
/// [`detect_curves_smoothed`].
pub fn detect_curves(shape_lonlat: &[[f64; 2]], params: &CurveParams) -> Vec<EdgeCurve> {
    let Some(line) = Polyline::new(shape_lonlat) else {
        return Vec::new();
    };
    if line.alternating_share() <= MAX_CLEAN_ALTERNATING_SHARE {
        return detect_on_vertices(&line, params);
    }
    detect_smoothed(&line, params)
}

/// The smoothed-curvature detector of the module docs, for shapes whose vertices are
/// noisy (steps 1–6).
pub fn detect_curves_smoothed(shape_lonlat: &[[f64; 2]], params: &CurveParams) -> Vec<EdgeCurve> {
    match Polyline::new(shape_lonlat) {
        Some(line) => detect_smoothed(&line, params),
        None => Vec::new(),
    }
}

fn detect_smoothed(line: &Polyline, params: &CurveParams) -> Vec<EdgeCurve> {
    if params.resample_spacing_m.is_nan()
        || params.resample_spacing_m <= 0.0
        || params.smoothing_window_m.is_nan()
        || params.smoothing_window_m <= 0.0
    {
        return Vec::new();
    }
    let steps = (line.length_m / params.resample_spacing_m).ceil().max(1.0) as usize;
    if steps < 3 {
        return Vec::new();
    }
    let ds = line.length_m / steps as f64;
    let samples: Vec<[f64; 2]> = (0..=steps).map(|j| line.point_at(j as f64 * ds)).collect();
    // Heading of step j (between samples j and j+1), unwrapped.
    let mut heading = Vec::with_capacity(steps);
    for w in samples.windows(2) {
        let h = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
        heading.push(match heading.last() {
            Some(&prev) => unwrap_near(h, prev),
            None => h,
        });
    }
    let window_m = params.smoothing_window_m.max(2.5 * line.median_segment_m);
    let fine = detect_at(line, &samples, &heading, ds, window_m, params);
    // Flat curves need a wider window to rise above vertex noise (their curvature is small,
    // the noise's falls with the window squared): a second pass at LARGE_WINDOW_FACTOR
    // times the window, whose curves replace the fine ones they overlap when their radius
    // is at least that wider window (so the wide kernel is short against the arc).
    let coarse_window_m = LARGE_WINDOW_FACTOR * window_m;
    if line.length_m < 2.0 * coarse_window_m {
        return fine;
    }
    let coarse: Vec<EdgeCurve> = detect_at(line, &samples, &heading, ds, coarse_window_m, params)
        .into_iter()
        .filter(|c| f64::from(c.radius_m) >= coarse_window_m)
        .collect();
    let span = |c: &EdgeCurve| {
        let half = f64::from(c.arc_length_m) / 2.0;
        (f64::from(c.offset_m) - half, f64::from(c.offset_m) + half)
    };
    let overlaps = |a: &EdgeCurve, b: &EdgeCurve| {
        let ((a0, a1), (b0, b1)) = (span(a), span(b));
        a1 >= b0 && b1 >= a0
    };
    // Where both passes saw the same single curve (one fine curve of the same side turning
    // at least 97 % as much, or 85 % when the coarse curve has a neighbour within its
    // window), the fine one is kept: its kernel is less disturbed by neighbouring curves.
    // Where the fine pass saw only a piece of the curve, several pieces or nothing, the
    // coarse one replaces them.
    // A coarse curve with another within a coarse window of it shares its kernel with
    // that neighbour, which skews its angle; the fine pass does not suffer from that.
    let crowded = |c: &EdgeCurve| {
        coarse.iter().any(|o| {
            !std::ptr::eq(o, c) && {
                let ((a0, a1), (b0, b1)) = (span(c), span(o));
                a1 + coarse_window_m >= b0 && b1 + coarse_window_m >= a0
            }
        })
    };
    let keep_coarse: Vec<bool> = coarse
        .iter()
        .map(|c| {
            let mut seen = fine.iter().filter(|f| overlaps(f, c));
            let fine_agrees = match (seen.next(), seen.next()) {
                (Some(f), None) => {
                    let share = f.angle_deg / c.angle_deg;
                    f.side == c.side && (share >= 0.97 || (share >= 0.85 && crowded(c)))
                }
                _ => false,
            };
            !fine_agrees
        })
        .collect();
    let coarse: Vec<EdgeCurve> = coarse
        .iter()
        .zip(&keep_coarse)
        .filter_map(|(c, &keep)| keep.then_some(*c))
        .collect();
    let mut curves: Vec<EdgeCurve> = fine
        .into_iter()
        .filter(|f| coarse.iter().all(|c| !overlaps(f, c)))
        .chain(coarse.iter().copied())
        .collect();
    curves.sort_by(|a, b| a.offset_m.total_cmp(&b.offset_m));
    curves
}

/// A shape with at most this share of vertices turning against both neighbours
/// ([`Polyline::alternating_share`]) is drawn cleanly, as mappers draw from imagery: each
/// vertex's heading change is then the road's own and the bends are read off the vertices
/// directly. Jittery shapes (GPS traces, the noisy test roads) go through the
/// smoothed-curvature detector.
const MAX_CLEAN_ALTERNATING_SHARE: f64 = 0.25;

/// A vertex whose heading changes less than this is on a straight (or a curve too flat
/// to matter: 1.5° per vertex is R ≈ 380 m at 10 m spacing).
const BEND_VERTEX_DEG: f64 = 1.5;

/// Vertices closer together than this are one vertex to the bend reading.
const MIN_VERTEX_GAP_M: f64 = 1.5;

/// A bend whose vertices turn by at most this on average is flat, and carries on
/// across a single weaker vertex.
const FLAT_VERTEX_DEG: f64 = 4.0;

/// Within a bend, end vertices that turn less than this share of the bend's median vertex
/// turn are the straights' last vertices, not part of the arc.
const BEND_TRIM_SHARE: f64 = 0.3;

/// Curves of a cleanly drawn shape, read off its vertices: a bend is a run of vertices
/// turning the same way by at least [`BEND_VERTEX_DEG`] (ends trimmed by
/// [`BEND_TRIM_SHARE`]); its angle is the sum of their turns, exactly the angle between
/// the straights either side; its radius a least-squares circle over those vertices
/// (they lie on the arc), from three vertices on. One or two vertices leave the radius
/// open, and the bend gets the largest the drawing allows ([`kink_radius_bound_m`],
/// [`two_vertex_bound`]).
fn detect_on_vertices(line: &Polyline, params: &CurveParams) -> Vec<EdgeCurve> {
    // Vertices closer than a road is wide cannot be told apart by a driver (a junction's
    // mouth drawn in detail): merged into one, so two vertices 0.5 m apart that turn
    // 10° each read as one 20° kink, not as a 3 m circle.
    let merged;
    let line = match line.without_close_vertices(MIN_VERTEX_GAP_M) {
        Some(l) => {
            merged = l;
            &merged
        }
        None => line,
    };
    let n = line.points.len();
    let turn = vertex_turns(&line.points);
    let min_vertex = BEND_VERTEX_DEG.to_radians();
    // Bends as (first, last) vertex of the arc, (k, last) of the whole run.
    let mut bends: Vec<((usize, usize), (usize, usize))> = Vec::new();
    let mut k = 1;
    while k + 1 < n {
        if turn[k].abs() < min_vertex {
            k += 1;
            continue;
        }
        let sign = turn[k].signum();
        let mut last = k;
        loop {
            while last + 2 < n && turn[last + 1] * sign >= min_vertex {
                last += 1;
            }
            // A flat curve (a few degrees per vertex) carries on across a single vertex
            // that turns less: vertex noise of a few decimetres does that on vertices
            // drawn far apart.
            let flat = |a: usize, b: usize| {
                turn[a..=b].iter().map(|t| t.abs()).sum::<f64>() / (b + 1 - a) as f64
                    <= FLAT_VERTEX_DEG.to_radians()
            };
            let resumes = last + 3 < n && turn[last + 2] * sign >= min_vertex;
            if resumes
                && turn[last + 1].abs() < min_vertex
                && flat(k, last)
                && flat(last + 2, last + 2)
            {
                last += 2;
            } else {
                break;
            }
        }
        let next = last + 1;
        let (mut first, mut end) = (k, last);
        let mut mags: Vec<f64> = turn[first..=end].iter().map(|t| t.abs()).collect();
        mags.sort_by(f64::total_cmp);
        let median = mags[mags.len() / 2];
        while end - first >= 3 && turn[first].abs() < BEND_TRIM_SHARE * median {
            first += 1;
        }
        while end - first >= 3 && turn[end].abs() < BEND_TRIM_SHARE * median {
            end -= 1;
        }
        bends.push(((first, end), (k, last)));
        k = next;
    }
    bends
        .into_iter()
        .filter_map(|((first, end), (k, last))| {
            // The angle is the whole run's (trimmed vertices still turn the road), with
            // the weak turn of a vertex either side that turns the same way (where the
            // straight meets the arc between two vertices).
            let sign = turn[k].signum();
            let weak = |v: f64| if v * sign > 0.0 { v } else { 0.0 };
            let angle: f64 =
                turn[k..=last].iter().sum::<f64>() + weak(turn[k - 1]) + weak(turn[last + 1]);
            (angle.abs().to_degrees() >= params.min_angle_deg)
                .then(|| vertex_bend(line, &turn, (first, end), (k, last), angle, params))
                .flatten()
        })
        .collect()
}

/// One bend over vertices `first..=last` turning `angle` (signed, radians) in all.
fn vertex_bend(
    line: &Polyline,
    turn: &[f64],
    (first, last): (usize, usize),
    (run_first, run_last): (usize, usize),
    angle: f64,
    params: &CurveParams,
) -> Option<EdgeCurve> {
    let p = &line.points;
    let theta = angle.abs();
    let radius_m = match last - first {
        0 => kink_bound_planar(p, turn, first)?,
        1 => two_vertex_bound(p, turn, first)?,
        _ => fit_circle(&p[first..=last])?,
    };
    // The arc lies about between the vertices either side of the bend: a fit on a few
    // nearly collinear vertices can run off to a radius whose arc would be more than
    // twice that long (the labelled real bends never come near).
    let room_m = line.cumulative_m[(run_last + 1).min(p.len() - 1)]
        - line.cumulative_m[run_first.saturating_sub(1)];
    let radius_m = radius_m
        .min(2.0 * room_m / theta.max(1e-9))
        .max(params.min_radius_m);
    if !radius_m.is_finite() || radius_m <= 0.0 || radius_m > params.max_radius_m {
        return None;
    }
    let to_geodesic = line.geodesic_per_planar;
    let middle_m = (line.cumulative_m[first] + line.cumulative_m[last]) / 2.0;
    Some(EdgeCurve {
        offset_m: (middle_m * to_geodesic) as f32,
        // A centre line drawn tighter than a car can turn (floored above) is followed
        // on a wider path whose length the shape does not give: no longer than the shape.
        arc_length_m: ((radius_m * theta).min(line.length_m) * to_geodesic) as f32,
        radius_m: (radius_m * to_geodesic) as f32,
        angle_deg: theta.to_degrees() as f32,
        side: if angle > 0.0 { Side::Left } else { Side::Right },
    })
}

/// Heading change at each vertex (radians, + = left; 0 at the two ends).
fn vertex_turns(p: &[[f64; 2]]) -> Vec<f64> {
    let n = p.len();
    let mut turn = vec![0.0; n];
    for k in 1..n.saturating_sub(1) {
        let h1 = (p[k][1] - p[k - 1][1]).atan2(p[k][0] - p[k - 1][0]);
        let h2 = (p[k + 1][1] - p[k][1]).atan2(p[k + 1][0] - p[k][0]);
        turn[k] = unwrap_near(h2 - h1, 0.0);
    }
    turn
}

/// The largest radius a bend drawn with two vertices (`first`, `first + 1`) allows: as a
/// kink at the point where the straights either side meet, `R = T / tan(θ/2)` with T the
/// shorter distance from there back to the straights' far vertices (halved where that
/// vertex turns too), and never less than the circle tangent at both vertices,
/// `d / (2·sin(θ/2))`, the smallest the drawing allows. Two vertices close together where
/// a road bends (1–3 m apart, common at junctions) otherwise read as a 3 m corner.
fn two_vertex_bound(p: &[[f64; 2]], turn: &[f64], first: usize) -> Option<f64> {
    let last = first + 1;
    if first == 0 || last + 1 >= p.len() {
        return None;
    }
    let theta = (turn[first] + turn[last]).abs();
    if theta >= std::f64::consts::PI - 1e-6 || theta <= 0.0 {
        return None;
    }
    let smallest = dist(p[first], p[last]) / (2.0 * (theta / 2.0).sin()).max(1e-9);
    // Where the incoming line (p[first-1] → p[first]) meets the outgoing one
    // (p[last] → p[last+1]).
    let (a, u) = (
        p[first],
        [p[first][0] - p[first - 1][0], p[first][1] - p[first - 1][1]],
    );
    let (b, v) = (
        p[last],
        [p[last + 1][0] - p[last][0], p[last + 1][1] - p[last][1]],
    );
    let cross = u[0] * v[1] - u[1] * v[0];
    if cross.abs() < 1e-12 {
        return Some(smallest);
    }
    let t = ((b[0] - a[0]) * v[1] - (b[1] - a[1]) * v[0]) / cross;
    let meet = [a[0] + t * u[0], a[1] + t * u[1]];
    let straight = STRAIGHT_VERTEX_DEG.to_radians();
    let reach = |far: usize| {
        let d = dist(meet, p[far]);
        if turn[far].abs() >= straight {
            d / 2.0
        } else {
            d
        }
    };
    let tangent_m = reach(first - 1).min(reach(last + 1));
    Some((tangent_m / (theta / 2.0).tan()).max(smallest))
}

/// [`kink_radius_bound_m`] on planar vertices with their turns.
fn kink_bound_planar(p: &[[f64; 2]], turn: &[f64], vertex: usize) -> Option<f64> {
    let theta = turn[vertex].abs();
    if vertex == 0 || vertex + 1 >= p.len() || theta >= std::f64::consts::PI - 1e-6 {
        return None;
    }
    let straight = STRAIGHT_VERTEX_DEG.to_radians();
    let side = |neighbour: usize, length_m: f64| {
        if turn[neighbour].abs() >= straight {
            length_m / 2.0
        } else {
            length_m
        }
    };
    let tangent_m = side(vertex - 1, dist(p[vertex - 1], p[vertex]))
        .min(side(vertex + 1, dist(p[vertex], p[vertex + 1])));
    (tangent_m > 0.0).then(|| tangent_m / (theta / 2.0).tan())
}

/// Wide-window pass for flat curves, as a multiple of the smoothing window.
const LARGE_WINDOW_FACTOR: f64 = 4.0;

/// One detection pass with a smoothing window of `window_m`: seed runs of curvature,
/// merge what belongs to one curve, then measure each (twice more where arcs touch, so
/// each S-bend half sees where its neighbour really ends).
fn detect_at(
    line: &Polyline,
    samples: &[[f64; 2]],
    heading: &[f64],
    ds: f64,
    window_m: f64,
    params: &CurveParams,
) -> Vec<EdgeCurve> {
    let pass = Pass::new(line, samples, heading, ds, window_m, params);
    let runs = pass.runs();
    let inflection = pass.inflections(&runs);
    let first_pass = pass.measure_all(&runs, &inflection, None);
    if !inflection.iter().any(|&i| i) {
        return first_pass.into_iter().flatten().map(|m| m.curve).collect();
    }
    // Second pass where arcs touch: the first pass located each arc, so the gap between
    // neighbours is known, and the straights either side may reach right up to the
    // neighbouring arcs rather than stopping at their (kernel-widened) runs.
    let mut measured = first_pass;
    for _ in 0..REFINE_PASSES {
        measured = pass.measure_all(&runs, &inflection, Some(&measured));
    }
    measured.into_iter().flatten().map(|m| m.curve).collect()
}

/// A run of same-sign curvature: `(first, last)` sample indices.
type Run = (usize, usize);

/// The state of one detection pass: the line, its samples and smoothed heading at one
/// window.
struct Pass<'a> {
    line: &'a Polyline,
    samples: &'a [[f64; 2]],
    heading: &'a [f64],
    ds: f64,
    detect_window_m: f64,
    smooth_h: Vec<f64>,
    params: &'a CurveParams,
}

impl<'a> Pass<'a> {
    fn new(
        line: &'a Polyline,
        samples: &'a [[f64; 2]],
        heading: &'a [f64],
        ds: f64,
        window_m: f64,
        params: &'a CurveParams,
    ) -> Self {
        let detect_window_m = window_m.min(line.length_m / 2.0);
        let smooth_h = smooth_triangle(heading, detect_window_m / ds);
        Self {
            line,
            samples,
            heading,
            ds,
            detect_window_m,
            smooth_h,
            params,
        }
    }

    fn turned(&self, (first, last): Run) -> f64 {
        self.smooth_h[last + 1] - self.smooth_h[first]
    }

    /// Mean turning rate of a run, per metre: its turn over its length less the kernel's
    /// spread (the run spans the arc plus about one window).
    fn rate(&self, run: Run) -> f64 {
        let len_m = (run.1 + 1 - run.0) as f64 * self.ds;
        self.turned(run).abs() / (len_m - self.detect_window_m).max(len_m / 3.0)
    }

    /// Same-sign runs `a` then `b` belong to one curve when the road keeps turning their
    /// way through the gap at no less than half the faster one's rate (noise dips inside a
    /// long flat arc); a weak same-sign wiggle beyond a tight corner does not qualify.
    fn continues(&self, a: Run, b: Run) -> bool {
        let sign = self.turned(a).signum();
        if self.turned(b).signum() != sign {
            return false;
        }
        let gap_m = b.0.saturating_sub(a.1 + 1) as f64 * self.ds;
        let gap_turn = (self.smooth_h[b.0.max(a.1 + 1)] - self.smooth_h[a.1 + 1]) * sign;
        gap_turn >= 0.5 * self.rate(a).max(self.rate(b)) * gap_m
    }

    /// Seed runs; drop the ones that turn less than vertex noise can; merge what belongs
    /// together, also across a short opposite wiggle that is no curve itself.
    fn runs(&self) -> Vec<Run> {
        let curvature = derivative(&self.smooth_h, self.ds);
        let k_on = 1.0 / self.params.max_radius_m;
        let k_off = k_on / 4.0;
        let noise_rad = self.params.noise_angle_deg.to_radians();
        let min_angle_rad = self.params.min_angle_deg.to_radians();
        let mut runs: Vec<Run> = Vec::new();
        let max_extend = (self.detect_window_m / 2.0 / self.ds).ceil() as usize + 1;
        for run in find_runs(&curvature, k_on, k_off, max_extend) {
            if self.turned(run).abs() < noise_rad {
                continue;
            }
            let n = runs.len();
            if n >= 1 && self.continues(runs[n - 1], run) {
                runs[n - 1].1 = run.1;
            } else if n >= 2
                && self.turned(runs[n - 1]).abs() < min_angle_rad
                && self.continues(runs[n - 2], run)
            {
                runs.pop();
                runs[n - 2].1 = run.1;
            } else {
                runs.push(run);
            }
        }
        // What turns too little is no curve, and must not cut short its neighbours'
        // straights.
        runs.retain(|&r| self.turned(r).abs() >= min_angle_rad);
        runs
    }

    /// Whether run `i` starts an S-bend's second half: it meets the previous run, of
    /// opposite sign (noise may open a few samples between them at the zero crossing).
    fn inflections(&self, runs: &[Run]) -> Vec<bool> {
        (0..runs.len())
            .map(|i| {
                i > 0 && {
                    let (a, b) = (runs[i - 1], runs[i]);
                    let run_gap_m = b.0.saturating_sub(a.1 + 1) as f64 * self.ds;
                    run_gap_m <= self.detect_window_m / 4.0
                        && self.turned(b).signum() == -self.turned(a).signum()
                }
            })
            .collect()
    }

    /// Where two runs of opposite sign meet (an S-bend's inflection) the smoothed heading
    /// is a rounded peak: the triangular kernel (support ±L, L = W/2) pulls it back from
    /// the true peak heading. With curvatures k1, k2 either side and a straight gap g
    /// between the arcs, the pull is (k1 + k2) m³ / (6 L²) with m = max(0, L - g/2)
    /// (k W / 6 for two arcs that touch, nothing once g ≥ W).
    fn peak_pull(&self, k1: f64, k2: f64, gap_m: f64) -> f64 {
        let half_kernel_m = self.detect_window_m / 2.0;
        let m = (half_kernel_m - gap_m.max(0.0) / 2.0).max(0.0);
        (k1 + k2) * m.powi(3) / (6.0 * half_kernel_m * half_kernel_m)
    }

    /// Measures every run. Without `previous` (the first pass) touching arcs are assumed
    /// to meet without a gap and the straights either side end at the neighbouring runs;
    /// with it, the pull and the straights come from where the neighbours' arcs were
    /// measured, and a run that cannot be measured again keeps its previous measure.
    fn measure_all(
        &self,
        runs: &[Run],
        inflection: &[bool],
        previous: Option<&[Option<Measured>]>,
    ) -> Vec<Option<Measured>> {
        let steps = self.heading.len();
        let mut h_start: Vec<f64> = runs.iter().map(|r| self.smooth_h[r.0]).collect();
        let mut h_end: Vec<f64> = runs.iter().map(|r| self.smooth_h[r.1 + 1]).collect();
        let measured_at = |r: usize| previous.and_then(|m| m[r].as_ref());
        for i in 1..runs.len() {
            if !inflection[i] {
                continue;
            }
            let sign = self.turned(runs[i - 1]).signum();
            let pull = match (measured_at(i - 1), measured_at(i)) {
                (Some(a), Some(b)) => self.peak_pull(
                    1.0 / a.radius_m,
                    1.0 / b.radius_m,
                    (b.arc_first as f64 - a.arc_last as f64) * self.ds,
                ),
                _ => self.peak_pull(self.rate(runs[i - 1]), self.rate(runs[i]), 0.0),
            };
            h_end[i - 1] += sign * pull;
            h_start[i] += sign * pull;
        }
        (0..runs.len())
            .map(|r| {
                let before_from = match r.checked_sub(1) {
                    None => 0,
                    Some(p) => match measured_at(p) {
                        Some(m) if inflection[r] => m.arc_last,
                        _ => runs[p].1 + 2,
                    },
                };
                let after_to = match runs.get(r + 1) {
                    None => steps,
                    Some(n) => match measured_at(r + 1) {
                        Some(m) if inflection[r + 1] => m.arc_first,
                        _ => n.0,
                    },
                };
                self.measure(runs[r], h_start[r], h_end[r], before_from, after_to)
                    .or_else(|| measured_at(r).cloned())
            })
            .collect()
    }

    /// The straights either side of the arc `arc_first..arc_last` (sample indices), sought
    /// within `before_from..` and `..after_to`.
    fn straights(
        &self,
        (arc_first, arc_last): Run,
        (hs, he): (f64, f64),
        before_from: usize,
        after_to: usize,
    ) -> (Tangent, Tangent) {
        let reach = (2.0 * self.detect_window_m / self.ds).ceil() as usize;
        let before = tangent(
            self.samples,
            arc_first.saturating_sub(reach).max(before_from),
            arc_first,
            hs,
        );
        let after = tangent(
            self.samples,
            arc_last,
            (arc_last + reach).min(after_to).max(arc_last),
            he,
        );
        (before, after)
    }

    /// The run's turn refined by the straights' directions when both are well measured
    /// (the turn may exceed 180°, so unwrapped near the run's value).
    fn refined_turn(&self, before: &Tangent, after: &Tangent, turned_rad: f64) -> f64 {
        let min_straight_m = self.detect_window_m / 2.0;
        if before.length_m < min_straight_m || after.length_m < min_straight_m {
            return turned_rad;
        }
        let between = (before.dir[0] * after.dir[1] - before.dir[1] * after.dir[0])
            .atan2(before.dir[0] * after.dir[0] + before.dir[1] * after.dir[1]);
        let refined = unwrap_near(between, turned_rad);
        if (refined - turned_rad).abs() < 0.5 {
            refined
        } else {
            turned_rad
        }
    }

    /// One curve from `run` with end headings `hs`, `he`; the straights either side are
    /// sought within `before_from..` and `..after_to` (sample indices).
    fn measure(
        &self,
        run: Run,
        hs: f64,
        he: f64,
        before_from: usize,
        after_to: usize,
    ) -> Option<Measured> {
        let (first, last) = run;
        let (ds, params, line) = (self.ds, self.params, self.line);
        let (before, after) = self.straights((first, last + 2), (hs, he), before_from, after_to);
        let mut turned_rad = self.refined_turn(&before, &after, he - hs);
        if turned_rad.abs().to_degrees() < params.min_angle_deg {
            return None;
        }
        let middle_m = half_turn_position(&self.smooth_h, ds, first, last, (hs, he));
        let from_m = first as f64 * ds;
        let to_m = ((last + 2) as f64 * ds).min(line.length_m);
        let vertices = line.vertices_between(from_m, to_m);
        let mut fitted = fit_tangent_arc(vertices, &before, &after, turned_rad, params);
        // The run reaches half a window past the arc on either side, so the first
        // straights stop short of it. Refit them from the tangent points the fit implies,
        // right up to the arc (still within the neighbouring runs), and fit again.
        for _ in 0..TANGENT_REFITS {
            let Some(radius_m) = fitted else { break };
            let half_arc_m = radius_m * turned_rad.abs() / 2.0;
            let arc_first = (((middle_m - half_arc_m) / ds).floor().max(0.0) as usize).max(first);
            let arc_last = (((middle_m + half_arc_m) / ds).ceil() as usize).min(last + 2);
            let (before, after) =
                self.straights((arc_first, arc_last), (hs, he), before_from, after_to);
            turned_rad = self.refined_turn(&before, &after, turned_rad);
            match fit_tangent_arc(vertices, &before, &after, turned_rad, params) {
                Some(radius) => fitted = Some(radius),
                None => break,
            }
        }
        let angle_deg = turned_rad.abs().to_degrees();
        if angle_deg < params.min_angle_deg {
            return None;
        }
        let radius_m = fitted.or_else(|| {
            fit_radius(
                line,
                self.heading,
                ds,
                (first, last),
                turned_rad.abs(),
                middle_m,
                self.detect_window_m,
            )
        })?;
        // The arc lies about within the run (a flat one may outrun it a little, the run
        // being where the noisy curvature clears the threshold): a fit implying an arc
        // twice as long went astray (seen on a multi-turn spiral ramp), and the run's
        // length over the angle is the better estimate.
        let run_len_m = to_m - from_m;
        let radius_m = if radius_m * turned_rad.abs() > 2.0 * run_len_m {
            run_len_m / turned_rad.abs()
        } else {
            // And never longer than the whole shape.
            radius_m.min(line.length_m / turned_rad.abs())
        };
        if radius_m > params.max_radius_m {
            return None;
        }
        let radius_m = radius_m.max(params.min_radius_m);
        let to_geodesic = line.geodesic_per_planar;
        let half_arc_m = radius_m * turned_rad.abs() / 2.0;
        let curve = EdgeCurve {
            offset_m: (middle_m * to_geodesic) as f32,
            arc_length_m: (radius_m * turned_rad.abs() * to_geodesic) as f32,
            radius_m: (radius_m * to_geodesic) as f32,
            angle_deg: angle_deg as f32,
            // Local frame is east/north: a positive heading change is counter-clockwise,
            // i.e. a left-hand bend.
            side: if turned_rad > 0.0 {
                Side::Left
            } else {
                Side::Right
            },
        };
        Some(Measured {
            curve,
            radius_m,
            arc_first: ((middle_m - half_arc_m) / ds).floor().max(0.0) as usize,
            arc_last: ((middle_m + half_arc_m) / ds).ceil().max(0.0) as usize,
        })
    }
}

/// Times the straights are re-measured from the arc's fitted tangent points and the arc
/// refitted (a second refit changed no result of the test sweep and costs a third more).
const TANGENT_REFITS: usize = 1;

/// Passes that re-measure touching curves from their neighbours' last positions.
const REFINE_PASSES: usize = 2;

/// A curve as measured, with where its arc lies (sample indices) for its neighbours.
#[derive(Debug, Clone)]
struct Measured {
    curve: EdgeCurve,
    /// Planar radius.
    radius_m: f64,
    arc_first: usize,
    arc_last: usize,
}

/// The curves of the opposite direction of travel on an edge of `edge_length_m`: same
/// radius, angle and length, offsets measured from the other end, side swapped, order
/// reversed. Equivalent (to resampling precision) to calling [`detect_curves`] on the
/// reversed shape, because the detection is symmetric in the direction of travel.
pub fn reverse_curves(curves: &[EdgeCurve], edge_length_m: f32) -> Vec<EdgeCurve> {
    curves
        .iter()
        .rev()
        .map(|c| EdgeCurve {
            offset_m: (edge_length_m - c.offset_m).max(0.0),
            side: match c.side {
                Side::Left => Side::Right,
                Side::Right => Side::Left,
            },
            ..*c
        })
        .collect()
}

/// A circle fitted to a closed loop of road (a roundabout drawn as a ring).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopFit {
    /// Geodesic radius.
    pub radius_m: f64,
    /// Centre, `[lon, lat]`.
    pub centre_lonlat: [f64; 2],
    /// True when the loop runs counter-clockwise (every turn along it is a left turn).
    pub left: bool,
}

/// Largest misfit (RMS distance of the vertices from the circle, as a share of the
/// radius) for a loop to count as a circle.
const LOOP_MAX_RMS_SHARE: f64 = 0.1;

/// The circle of a closed loop `shape_lonlat` (travel order; the closing vertex may be
/// repeated or not): a geometric least-squares circle over every vertex, accepted when the
/// vertices lie within [`LOOP_MAX_RMS_SHARE`] of its radius (RMS) and the loop turns once
/// around it. `None` for anything else (a block drawn as a ring, a figure of eight).
pub fn fit_loop(shape_lonlat: &[[f64; 2]]) -> Option<LoopFit> {
    let line = Polyline::new(shape_lonlat)?;
    let mut points = line.points.clone();
    if points.len() > 3 && dist(points[0], points[points.len() - 1]) < 0.5 {
        points.pop();
    }
    if points.len() < 5 {
        return None;
    }
    let (centre, radius) = fit_circle_centre(&points)?;
    let rms = (points
        .iter()
        .map(|&p| (dist(p, centre) - radius).powi(2))
        .sum::<f64>()
        / points.len() as f64)
        .sqrt();
    if rms > LOOP_MAX_RMS_SHARE * radius {
        return None;
    }
    // Winding: the angle swept around the centre, vertex to vertex, closing the loop.
    let angle = |p: [f64; 2]| (p[1] - centre[1]).atan2(p[0] - centre[0]);
    let mut swept = 0.0;
    for k in 0..points.len() {
        let (a, b) = (points[k], points[(k + 1) % points.len()]);
        swept += unwrap_near(angle(b) - angle(a), 0.0);
    }
    if (swept.abs() - std::f64::consts::TAU).abs() > 0.5 {
        return None;
    }
    let proj = LocalProjection::new(shape_lonlat[0]);
    Some(LoopFit {
        radius_m: radius * line.geodesic_per_planar,
        centre_lonlat: proj.to_lonlat(centre),
        left: swept > 0.0,
    })
}

/// How far (m) a car's path may stray from a road's drawn centre line within its lane: a
/// 3–3.5 m lane less a 1.8 m car leaves 0.6–0.85 m either side; half a metre keeps a
/// margin.
pub const LANE_SLACK_M: f64 = 0.5;

/// The radius a car drives through a bend drawn at `radius_m` turning `angle_deg` (the
/// whole bend, straight to straight), using [`LANE_SLACK_M`] of its lane: the widest arc
/// tangent to both straights whose apex stays within the slack of the drawn arc's,
/// `R + w / (sec(θ/2) − 1)`. A drawn jog of 20° over two metres (R 5 m) is driven at
/// R 37 m, not at walking pace; a 90° street corner gains 1.2 m; a hairpin or a ring
/// (θ ≥ 179°) nothing.
pub fn driven_radius_m(radius_m: f64, angle_deg: f64) -> f64 {
    let half = angle_deg.abs().to_radians() / 2.0;
    if !(1e-6..179f64.to_radians() / 2.0).contains(&half) {
        return radius_m;
    }
    radius_m + LANE_SLACK_M / (1.0 / half.cos() - 1.0)
}

/// Vertices next to a kink that turn less than this count as straight road.
const STRAIGHT_VERTEX_DEG: f64 = 2.0;

/// The largest radius a single-vertex bend at `vertex` of `shape_lonlat` can have: the arc
/// tangent to both segments whose tangent points lie on them, `R = T / tan(θ/2)`, with T
/// the shorter segment (half of it where the vertex at its other end turns as well, which
/// needs the rest). The drawing says nothing tighter: a mapper who clicks one point where
/// the road bends leaves its radius open, and the corner is driven at the speed of this,
/// the largest radius the geometry allows. `None` for an end vertex or one that does not
/// turn.
pub fn kink_radius_bound_m(shape_lonlat: &[[f64; 2]], vertex: usize) -> Option<f64> {
    if vertex == 0 || vertex + 1 >= shape_lonlat.len() {
        return None;
    }
    let proj = LocalProjection::new(shape_lonlat[vertex]);
    let p: Vec<[f64; 2]> = shape_lonlat.iter().map(|&q| proj.to_local(q)).collect();
    let turn_at = |k: usize| -> Option<f64> {
        if k == 0 || k + 1 >= p.len() {
            return None;
        }
        let h1 = (p[k][1] - p[k - 1][1]).atan2(p[k][0] - p[k - 1][0]);
        let h2 = (p[k + 1][1] - p[k][1]).atan2(p[k + 1][0] - p[k][0]);
        Some(unwrap_near(h2 - h1, 0.0))
    };
    let theta = turn_at(vertex)?.abs();
    if theta < 1f64.to_radians() || theta >= std::f64::consts::PI - 1e-6 {
        return None;
    }
    let side = |neighbour: usize, length_m: f64| {
        let turns = turn_at(neighbour).is_some_and(|t| t.abs() >= STRAIGHT_VERTEX_DEG.to_radians());
        if turns { length_m / 2.0 } else { length_m }
    };
    let tangent_m = side(vertex - 1, dist(p[vertex - 1], p[vertex]))
        .min(side(vertex + 1, dist(p[vertex], p[vertex + 1])));
    let geodesic = polyline_length_m(&shape_lonlat[vertex - 1..=vertex + 1])
        / (dist(p[vertex - 1], p[vertex]) + dist(p[vertex], p[vertex + 1])).max(1e-9);
    (tangent_m > 0.0).then(|| tangent_m / (theta / 2.0).tan() * geodesic)
}

/// The polyline in local metres with cumulative distances.
struct Polyline {
    points: Vec<[f64; 2]>,
    cumulative_m: Vec<f64>,
    length_m: f64,
    median_segment_m: f64,
    /// Ratio of geodesic to projected length, to report geodesic offsets and lengths.
    geodesic_per_planar: f64,
}

impl Polyline {
    fn new(shape_lonlat: &[[f64; 2]]) -> Option<Self> {
        let first = *shape_lonlat.first()?;
        if shape_lonlat
            .iter()
            .any(|p| !p[0].is_finite() || !p[1].is_finite())
        {
            return None;
        }
        let proj = LocalProjection::new(first);
        let mut points: Vec<[f64; 2]> = Vec::with_capacity(shape_lonlat.len());
        for &p in shape_lonlat {
            let q = proj.to_local(p);
            // Repeated vertices carry no direction.
            if points.last().is_none_or(|last| dist(*last, q) > 1e-6) {
                points.push(q);
            }
        }
        if points.len() < 3 {
            return None;
        }
        let mut cumulative_m = Vec::with_capacity(points.len());
        let mut segments: Vec<f64> = Vec::with_capacity(points.len() - 1);
        cumulative_m.push(0.0);
        for w in points.windows(2) {
            let d = dist(w[0], w[1]);
            segments.push(d);
            cumulative_m.push(cumulative_m[cumulative_m.len() - 1] + d);
        }
        let length_m = *cumulative_m.last()?;
        segments.sort_by(f64::total_cmp);
        let median_segment_m = segments[segments.len() / 2];
        let geodesic = polyline_length_m(shape_lonlat);
        let geodesic_per_planar = if length_m > 0.0 {
            geodesic / length_m
        } else {
            1.0
        };
        Some(Self {
            points,
            cumulative_m,
            length_m,
            median_segment_m,
            geodesic_per_planar,
        })
    }

    /// Share of the interior vertices that turn (by at least [`BEND_VERTEX_DEG`]) against
    /// both neighbours: jitter makes every displaced vertex turn the road one way and its
    /// neighbours the other (0.4–0.6 with ±0.5 m on vertices 2–5 m apart), a road drawn
    /// by hand turns the same way over a bend's vertices (median 0.03 over the labelled
    /// real bends' shapes, 95 % below 0.2).
    fn alternating_share(&self) -> f64 {
        let turn = vertex_turns(&self.points);
        let n = turn.len();
        if n < 5 {
            return 0.0;
        }
        let min = BEND_VERTEX_DEG.to_radians();
        let alternating = (2..n - 2)
            .filter(|&k| {
                turn[k].abs() >= min && turn[k] * turn[k - 1] < 0.0 && turn[k] * turn[k + 1] < 0.0
            })
            .count();
        alternating as f64 / (n - 2) as f64
    }

    /// The polyline with every vertex closer than `gap_m` to the last one kept dropped
    /// (the ends stay), or `None` when nothing is dropped or too little would remain.
    fn without_close_vertices(&self, gap_m: f64) -> Option<Self> {
        let n = self.points.len();
        let mut keep: Vec<usize> = vec![0];
        for k in 1..n - 1 {
            let last = keep[keep.len() - 1];
            if self.cumulative_m[k] - self.cumulative_m[last] >= gap_m
                && self.cumulative_m[n - 1] - self.cumulative_m[k] >= gap_m
            {
                keep.push(k);
            }
        }
        keep.push(n - 1);
        if keep.len() == n || keep.len() < 3 {
            return None;
        }
        let points: Vec<[f64; 2]> = keep.iter().map(|&k| self.points[k]).collect();
        let mut cumulative_m = vec![0.0];
        for w in points.windows(2) {
            cumulative_m.push(cumulative_m[cumulative_m.len() - 1] + dist(w[0], w[1]));
        }
        let length_m = cumulative_m[cumulative_m.len() - 1];
        Some(Self {
            points,
            cumulative_m,
            length_m,
            median_segment_m: self.median_segment_m,
            // Offsets stay those of the original line: scale planar lengths back.
            geodesic_per_planar: self.geodesic_per_planar * self.length_m / length_m.max(1e-9),
        })
    }

    fn point_at(&self, s: f64) -> [f64; 2] {
        let s = s.clamp(0.0, self.length_m);
        let i = self
            .cumulative_m
            .partition_point(|&c| c <= s)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let seg = self.cumulative_m[i] - self.cumulative_m[i - 1];
        let t = if seg > 0.0 {
            (s - self.cumulative_m[i - 1]) / seg
        } else {
            0.0
        };
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }

    /// Input vertices with distance along the line in `[from_m, to_m]`.
    fn vertices_between(&self, from_m: f64, to_m: f64) -> &[[f64; 2]] {
        let a = self.cumulative_m.partition_point(|&c| c < from_m);
        let b = self.cumulative_m.partition_point(|&c| c <= to_m);
        &self.points[a..b.max(a)]
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn unwrap_near(h: f64, reference: f64) -> f64 {
    use std::f64::consts::TAU;
    h + ((reference - h) / TAU).round() * TAU
}

/// Moving average over `width` samples (at least 1), truncated symmetrically at the ends so
/// the average stays centred.
fn moving_average(values: &[f64], width: f64) -> Vec<f64> {
    let half = (width / 2.0).round() as usize;
    let n = values.len();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in values {
        prefix.push(prefix[prefix.len() - 1] + v);
    }
    (0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            (prefix[i + h + 1] - prefix[i - h]) / (2 * h + 1) as f64
        })
        .collect()
}

/// Triangular kernel `width` samples wide: two passes of a box half as wide. The ends are
/// padded with the mean of their first half-window, i.e. the road is taken to carry on
/// straight: an end vertex's jitter must not look like a bend.
fn smooth_triangle(values: &[f64], width: f64) -> Vec<f64> {
    let n = values.len();
    if n == 0 {
        return Vec::new();
    }
    let half_box = (width / 4.0).round().max(0.0) as usize;
    let pad = 2 * half_box;
    let take = pad.clamp(1, n);
    let head = values[..take].iter().sum::<f64>() / take as f64;
    let tail = values[n - take..].iter().sum::<f64>() / take as f64;
    let mut padded = Vec::with_capacity(n + 2 * pad);
    padded.extend(std::iter::repeat_n(head, pad));
    padded.extend_from_slice(values);
    padded.extend(std::iter::repeat_n(tail, pad));
    let once = moving_average(&padded, width / 2.0);
    let twice = moving_average(&once, width / 2.0);
    twice[pad..pad + n].to_vec()
}

fn derivative(values: &[f64], ds: f64) -> Vec<f64> {
    values.windows(2).map(|w| (w[1] - w[0]) / ds).collect()
}

/// Index ranges `(first, last)` (inclusive) of same-sign runs: seeded where |k| ≥ `k_on`,
/// grown while the sign holds and |k| ≥ `k_off`, by at most `max_extend` samples past the
/// seed (the kernel's reach; beyond that a same-sign tail is noise), merged when they touch.
fn find_runs(curvature: &[f64], k_on: f64, k_off: f64, max_extend: usize) -> Vec<(usize, usize)> {
    let n = curvature.len();
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if curvature[i].abs() < k_on {
            i += 1;
            continue;
        }
        let sign = curvature[i].signum();
        let same = |j: usize| curvature[j] * sign >= k_off;
        let seen = |j: usize| curvature[j] * sign >= k_on;
        let mut seed_last = i;
        while seed_last + 1 < n && seen(seed_last + 1) {
            seed_last += 1;
        }
        let mut first = i;
        while first > 0 && same(first - 1) && i - (first - 1) <= max_extend {
            first -= 1;
        }
        let mut last = seed_last;
        while last + 1 < n && same(last + 1) && (last + 1) - seed_last <= max_extend {
            last += 1;
        }
        match runs.last_mut() {
            Some(prev) if first <= prev.1 + 1 && curvature[prev.0] * sign > 0.0 => {
                prev.1 = prev.1.max(last)
            }
            _ => runs.push((first, last)),
        }
        i = last + 1;
    }
    runs
}

/// A straight stretch next to a curve: a point on it, its unit direction, its length.
struct Tangent {
    point: [f64; 2],
    dir: [f64; 2],
    length_m: f64,
}

/// The line through samples `from..=to` (their mean point and principal axis), or the smoothed heading at `to`/`from`
/// when the stretch is too short to have a direction of its own.
fn tangent(samples: &[[f64; 2]], from: usize, to: usize, fallback_heading: f64) -> Tangent {
    let to = to.min(samples.len() - 1);
    let from = from.min(to);
    let (a, b) = (samples[from], samples[to]);
    let length_m = dist(a, b);
    if to - from >= 2 && length_m > 1e-6 {
        // Total least squares: the principal axis of the samples, oriented like the chord.
        let pts = &samples[from..=to];
        let n = pts.len() as f64;
        let mean = pts
            .iter()
            .fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in pts {
            let (u, v) = (p[0] - mean[0], p[1] - mean[1]);
            sxx += u * u;
            sxy += u * v;
            syy += v * v;
        }
        let axis = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let mut dir = [axis.cos(), axis.sin()];
        if dir[0] * (b[0] - a[0]) + dir[1] * (b[1] - a[1]) < 0.0 {
            dir = [-dir[0], -dir[1]];
        }
        Tangent {
            point: mean,
            dir,
            length_m,
        }
    } else {
        Tangent {
            point: a,
            dir: [fallback_heading.cos(), fallback_heading.sin()],
            length_m: 0.0,
        }
    }
}

/// Radius of the circle tangent to both straights that best fits `vertices` (least squares
/// of the distance to straight-arc-straight), searched over log radius. `None` when the
/// straights are (nearly) parallel, as in a hairpin, where that circle is ill-defined, or
/// disagree with the run's turn `turned_rad`.
fn fit_tangent_arc(
    vertices: &[[f64; 2]],
    before: &Tangent,
    after: &Tangent,
    turned_rad: f64,
    params: &CurveParams,
) -> Option<f64> {
    let (u1, u2) = (before.dir, after.dir);
    let cross = u1[0] * u2[1] - u1[1] * u2[0];
    let theta = cross.atan2(u1[0] * u2[0] + u1[1] * u2[1]);
    // The straights' angle only says the turn modulo 360°: past 160° either way (a
    // hairpin, or a loop whose straights cross), or on the other side from the run's own
    // turn, it describes another curve.
    if theta.abs() < params.min_angle_deg.to_radians() / 2.0
        || theta.abs() > 160f64.to_radians()
        || turned_rad.abs() > 160f64.to_radians()
        || theta.signum() != turned_rad.signum()
        || vertices.len() < 3
    {
        return None;
    }
    let left = theta > 0.0;
    // Normals towards the centre.
    let normal = |u: [f64; 2]| if left { [-u[1], u[0]] } else { [u[1], -u[0]] };
    let (n1, n2) = (normal(u1), normal(u2));
    let cost = |radius_m: f64| -> Option<f64> {
        // Centre: on both lines offset by the radius towards the inside.
        let p1 = [
            before.point[0] + radius_m * n1[0],
            before.point[1] + radius_m * n1[1],
        ];
        let p2 = [
            after.point[0] + radius_m * n2[0],
            after.point[1] + radius_m * n2[1],
        ];
        // p1 + t u1 = p2 + s u2 → solve for t.
        let d = [p2[0] - p1[0], p2[1] - p1[1]];
        let t = (d[0] * u2[1] - d[1] * u2[0]) / cross;
        let c = [p1[0] + t * u1[0], p1[1] + t * u1[1]];
        let t1 = [c[0] - radius_m * n1[0], c[1] - radius_m * n1[1]];
        let t2 = [c[0] - radius_m * n2[0], c[1] - radius_m * n2[1]];
        let (r1, r2) = ([t1[0] - c[0], t1[1] - c[1]], [t2[0] - c[0], t2[1] - c[1]]);
        let turn = if left { 1.0 } else { -1.0 };
        let mut sum = 0.0;
        for &p in vertices {
            let along1 = (p[0] - t1[0]) * u1[0] + (p[1] - t1[1]) * u1[1];
            let along2 = (p[0] - t2[0]) * u2[0] + (p[1] - t2[1]) * u2[1];
            // Inside the arc's sector (it turns less than 180°): between the radii to the
            // tangent points, in the direction of the turn.
            let rp = [p[0] - c[0], p[1] - c[1]];
            let in_sector = turn * (r1[0] * rp[1] - r1[1] * rp[0]) >= 0.0
                && turn * (rp[0] * r2[1] - rp[1] * r2[0]) >= 0.0;
            // Squared distance to the nearest of arc, either straight and the tangent
            // points (hypot is slow and its care for overflow needless at these scales).
            let sq = |v: f64| v * v;
            let mut d2 = sq(p[0] - t1[0]) + sq(p[1] - t1[1]);
            d2 = d2.min(sq(p[0] - t2[0]) + sq(p[1] - t2[1]));
            if in_sector {
                d2 = d2.min(sq((rp[0] * rp[0] + rp[1] * rp[1]).sqrt() - radius_m));
            }
            if along1 <= 0.0 {
                d2 = d2.min(sq((p[0] - t1[0]) * n1[0] + (p[1] - t1[1]) * n1[1]));
            }
            if along2 >= 0.0 {
                d2 = d2.min(sq((p[0] - t2[0]) * n2[0] + (p[1] - t2[1]) * n2[1]));
            }
            sum += d2;
        }
        sum.is_finite().then_some(sum)
    };
    // Coarse scan over log radius (steps of about 27 %), then golden-section refinement
    // of the bracket around the best to 0.1 %.
    let (lo, hi) = (
        (params.min_radius_m / 2.0).max(0.5).ln(),
        (params.max_radius_m * 2.0).ln(),
    );
    let steps = 32;
    let at = |i: usize| lo + (hi - lo) * i as f64 / steps as f64;
    let mut best = (f64::INFINITY, 0usize);
    for i in 0..=steps {
        if let Some(c) = cost(at(i).exp())
            && c < best.0
        {
            best = (c, i);
        }
    }
    if !best.0.is_finite() {
        return None;
    }
    let (mut a, mut b) = (at(best.1.saturating_sub(1)), at((best.1 + 1).min(steps)));
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    let eval = |x: f64| cost(x.exp()).unwrap_or(f64::INFINITY);
    let (mut x1, mut x2) = (b - golden * (b - a), a + golden * (b - a));
    let (mut c1, mut c2) = (eval(x1), eval(x2));
    while b - a > 1e-3 {
        if c1 <= c2 {
            b = x2;
            (x2, c2) = (x1, c1);
            x1 = b - golden * (b - a);
            c1 = eval(x1);
        } else {
            a = x1;
            (x1, c1) = (x2, c2);
            x2 = a + golden * (b - a);
            c2 = eval(x2);
        }
    }
    Some(((a + b) / 2.0).exp())
}

/// Distance along the line where the smoothed heading has made half of the run's turn
/// from `h0` to `h1` (the run's end headings, corrected at an inflection): the curve's
/// middle, robust to where exactly the run's ends fall.
fn half_turn_position(
    smooth_h: &[f64],
    ds: f64,
    first: usize,
    last: usize,
    (h0, h1): (f64, f64),
) -> f64 {
    let target = (h0 + h1) / 2.0;
    let sign = (h1 - h0).signum();
    for i in first..=last {
        let (a, b) = (
            (smooth_h[i] - target) * sign,
            (smooth_h[i + 1] - target) * sign,
        );
        if a <= 0.0 && b >= 0.0 {
            let t = if b > a { -a / (b - a) } else { 0.5 };
            // heading i sits at (i + 0.5) ds.
            return (i as f64 + 0.5 + t) * ds;
        }
    }
    (first + last + 2) as f64 * ds / 2.0
}

/// Radius of the arc inside run `(first, last)` of curvature indices, which turns
/// `turned_rad` around `middle_m`.
fn fit_radius(
    line: &Polyline,
    heading: &[f64],
    ds: f64,
    (first, last): (usize, usize),
    turned_rad: f64,
    middle_m: f64,
    detect_window_m: f64,
) -> Option<f64> {
    // First guess: arc length over angle, the arc being where the curvature is above half
    // its peak, re-smoothed with a window matched to the run so that a short tight corner
    // still shows its plateau (the run spans the arc plus about one detection window).
    let run_m = (last + 1 - first) as f64 * ds;
    let rough_arc_m = (run_m - detect_window_m).max(run_m / 3.0);
    let min_window_m = (3.0 * ds).max(1.5 * line.median_segment_m);
    // The floor wins where vertices are sparser than the detection window (`clamp`
    // would panic there: a long edge drawn with few vertices).
    let window_m = (rough_arc_m / 1.5).min(detect_window_m).max(min_window_m);
    let margin = (window_m / ds).ceil() as usize + 2;
    let lo = first.saturating_sub(margin);
    let hi = (last + 1 + margin).min(heading.len() - 1);
    let local = smooth_triangle(&heading[lo..=hi], window_m / ds);
    let k = derivative(&local, ds);
    let (run_lo, run_hi) = (first - lo, (last - lo).min(k.len() - 1));
    let sign = (local[(run_hi + 1).min(local.len() - 1)] - local[run_lo]).signum();
    let peak = k[run_lo..=run_hi]
        .iter()
        .map(|v| v * sign)
        .fold(f64::MIN, f64::max);
    if peak.is_nan() || peak <= 0.0 {
        return None;
    }
    let core_first = (run_lo..=run_hi).find(|&i| k[i] * sign >= peak / 2.0)?;
    let core_last = (run_lo..=run_hi)
        .rev()
        .find(|&i| k[i] * sign >= peak / 2.0)?;
    let core_m = ((core_last + 1 - core_first) as f64 * ds).max(ds);
    let mut radius_m = core_m / turned_rad;
    // Then a circle through the input vertices on the inner 80 % of the arc that radius
    // implies, a few times over as the radius settles.
    for _ in 0..3 {
        let half_span_m = 0.4 * radius_m * turned_rad;
        let vertices = line.vertices_between(middle_m - half_span_m, middle_m + half_span_m);
        if vertices.len() < MIN_FIT_POINTS {
            break;
        }
        match fit_circle(vertices) {
            // A fit on a badly covered arc can run off to any radius: keep it only near
            // the previous estimate.
            Some(r) if r < 2.0 * radius_m && r > 0.5 * radius_m => radius_m = r,
            _ => break,
        }
    }
    (radius_m.is_finite() && radius_m > 0.0).then_some(radius_m)
}

/// Geometric least-squares circle through `points`: algebraic (Kåsa) start, then
/// Gauss-Newton on the true distances. Returns the radius.
fn fit_circle(points: &[[f64; 2]]) -> Option<f64> {
    fit_circle_centre(points).map(|(_, r)| r)
}

/// As [`fit_circle`], with the centre.
fn fit_circle_centre(points: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    // Kåsa: minimise Σ (u² + v² + D u + E v + F)² over D, E, F (centred coordinates).
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    for p in points {
        let (u, v) = (p[0] - mx, p[1] - my);
        let row = [u, v, 1.0];
        let rhs = -(u * u + v * v);
        for r in 0..3 {
            for c in 0..3 {
                a[r][c] += row[r] * row[c];
            }
            b[r] += row[r] * rhs;
        }
    }
    let [d, e, f] = solve3(a, b)?;
    let (mut cx, mut cy) = (-d / 2.0, -e / 2.0);
    let mut r = (cx * cx + cy * cy - f).sqrt();
    if !r.is_finite() {
        return None;
    }
    for _ in 0..20 {
        // Residual r_i = |p - c| - r; Jacobian rows [-(u-cx)/d, -(v-cy)/d, -1].
        let mut jtj = [[0.0f64; 3]; 3];
        let mut jtr = [0.0f64; 3];
        for p in points {
            let (u, v) = (p[0] - mx - cx, p[1] - my - cy);
            let di = u.hypot(v);
            if di < 1e-12 {
                return None;
            }
            let row = [-u / di, -v / di, -1.0];
            let res = di - r;
            for i in 0..3 {
                for j in 0..3 {
                    jtj[i][j] += row[i] * row[j];
                }
                jtr[i] -= row[i] * res;
            }
        }
        let Some([dx, dy, dr]) = solve3(jtj, jtr) else {
            break;
        };
        cx += dx;
        cy += dy;
        r += dr;
        if dx.abs() + dy.abs() + dr.abs() < 1e-9 * (1.0 + r.abs()) {
            break;
        }
    }
    (r.is_finite() && r > 0.0).then_some(([cx + mx, cy + my], r))
}

/// Solves the 3×3 system `a x = b` by Cramer's rule; `None` when (nearly) singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    if !d.is_finite() || d.abs() <= 1e-14 * scale.powi(3) {
        return None;
    }
    let mut x = [0.0; 3];
    for (col, xi) in x.iter_mut().enumerate() {
        let mut m = a;
        for row in 0..3 {
            m[row][col] = b[row];
        }
        *xi = det(m) / d;
    }
    Some(x)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Tiny deterministic RNG (xorshift64*), so the sweeps are reproducible.
    struct XorShift(u64);
    impl XorShift {
        fn next_f64(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
        /// A displacement uniform in the disc of radius `a`.
        fn jitter(&mut self, a: f64) -> [f64; 2] {
            let r = a * self.next_f64().sqrt();
            let t = std::f64::consts::TAU * self.next_f64();
            [r * t.cos(), r * t.sin()]
        }
    }

    const ORIGIN: [f64; 2] = [14.5, 35.9];

    /// A road in local metres: straights and arcs, described as (length, curvature) pieces,
    /// sampled every `spacing_m` along its length, each vertex moved by up to `noise_m`
    /// in a uniformly random direction, returned as lon/lat. Starts heading east-north-east.
    pub(crate) fn road(
        pieces: &[(f64, f64)],
        spacing_m: f64,
        noise_m: f64,
        seed: u64,
    ) -> Vec<[f64; 2]> {
        let proj = LocalProjection::new(ORIGIN);
        let total: f64 = pieces.iter().map(|p| p.0).sum();
        let mut rng = XorShift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
        let n = (total / spacing_m).round() as usize;
        // Integrate the pieces finely, pick points at the sample distances.
        let (mut x, mut y, mut h) = (0.0f64, 0.0f64, 0.3f64);
        let mut s = 0.0;
        let step: f64 = 0.01;
        let mut out = Vec::new();
        let mut next = 0usize;
        for &(len, k) in pieces {
            let mut done = 0.0;
            while done < len {
                let d = step.min(len - done);
                while next <= n && (next as f64) * total / n as f64 <= s + 1e-9 {
                    let j = rng.jitter(noise_m);
                    out.push(proj.to_lonlat([x + j[0], y + j[1]]));
                    next += 1;
                }
                // Exact arc step.
                let h2 = h + k * d;
                if k.abs() > 1e-12 {
                    x += (h2.sin() - h.sin()) / k;
                    y -= (h2.cos() - h.cos()) / k;
                } else {
                    x += d * h.cos();
                    y += d * h.sin();
                }
                h = h2;
                s += d;
                done += d;
            }
        }
        while next <= n {
            let j = rng.jitter(noise_m);
            out.push(proj.to_lonlat([x + j[0], y + j[1]]));
            next += 1;
        }
        out
    }

    /// Arcs with at least this many vertices must give the radius within 10 %. On shorter
    /// ones (4 to 8 vertices) ±0.5 m of noise is a large part of the arc's sagitta (a 30°
    /// arc of 25 m radius bulges 0.9 m from its chord), so no estimator can promise 10 %:
    /// they are held to 25 %. The angle is held to 5° everywhere.
    const WELL_SAMPLED_VERTICES: f64 = 8.0;

    #[test]
    fn arcs_across_radii_spacings_and_seeds_give_radius_and_angle() {
        let params = CurveParams::default();
        let mut failures = Vec::new();
        let mut cases = 0;
        let (mut worst_radius, mut worst_angle, mut sum_radius) = (0.0f64, 0.0f64, 0.0f64);
        let (mut worst_radius_short, mut well_cases, mut within_10) = (0.0f64, 0usize, 0usize);
        for &radius in &[10.0, 15.0, 25.0, 50.0, 100.0, 200.0, 350.0, 500.0] {
            for &angle_deg in &[30.0f64, 60.0, 90.0, 150.0] {
                for &spacing in &[2.0, 5.0, 10.0, 20.0] {
                    let arc_m = radius * angle_deg.to_radians();
                    // A polyline cannot describe an arc it samples fewer than 4 times.
                    if arc_m < 4.0 * spacing {
                        continue;
                    }
                    for seed in 0..5u64 {
                        cases += 1;
                        let k = 1.0 / radius;
                        let side_k = if seed % 2 == 0 { k } else { -k };
                        let lead = 60.0 + 3.0 * spacing;
                        let shape = road(
                            &[(lead, 0.0), (arc_m, side_k), (lead, 0.0)],
                            spacing,
                            0.5,
                            seed,
                        );
                        let curves = detect_curves_smoothed(&shape, &params);
                        let well_sampled = arc_m >= WELL_SAMPLED_VERTICES * spacing;
                        let ok = curves.len() == 1 && {
                            let c = curves[0];
                            let r_err = (f64::from(c.radius_m) - radius).abs() / radius;
                            let a_err = (f64::from(c.angle_deg) - angle_deg).abs();
                            if well_sampled {
                                worst_radius = worst_radius.max(r_err);
                                well_cases += 1;
                            } else {
                                worst_radius_short = worst_radius_short.max(r_err);
                            }
                            worst_angle = worst_angle.max(a_err);
                            sum_radius += r_err;
                            within_10 += usize::from(r_err <= 0.10);
                            let side = if side_k > 0.0 {
                                Side::Left
                            } else {
                                Side::Right
                            };
                            let mid = lead + arc_m / 2.0;
                            r_err <= if well_sampled { 0.10 } else { 0.25 }
                                && a_err <= 5.0
                                && c.side == side
                                && (f64::from(c.offset_m) - mid).abs() < 0.2 * arc_m + spacing
                        };
                        if !ok {
                            failures.push(format!(
                                "R={radius} angle={angle_deg} spacing={spacing} seed={seed}: {curves:?}"
                            ));
                        }
                    }
                }
            }
        }
        // The figures docs/model.md quotes: run with `-- --nocapture` to see them.
        eprintln!(
            "arc sweep: {cases} cases ({well_cases} with >= {WELL_SAMPLED_VERTICES} vertices on the arc): \
             worst radius error {:.1} % on those, {:.1} % on shorter arcs, mean {:.2} %, \
             {within_10} of {cases} within 10 %; worst angle error {worst_angle:.2}°",
            100.0 * worst_radius,
            100.0 * worst_radius_short,
            100.0 * sum_radius / cases as f64
        );
        assert!(cases > 300, "sweep too small: {cases}");
        assert!(
            failures.is_empty(),
            "{} of {cases} failed:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }

    #[test]
    fn hairpins_give_their_radius_and_angle() {
        // Mountain hairpins turn 180° and more, where the straights either side are
        // parallel and the tangent-arc fit is ill-posed: the fallback must hold.
        let params = CurveParams::default();
        let mut failures = Vec::new();
        let mut worst: f64 = 0.0;
        for &radius in &[12.0f64, 20.0, 35.0, 60.0] {
            for &angle_deg in &[170.0f64, 180.0, 200.0] {
                for &spacing in &[2.0, 5.0] {
                    let arc_m = radius * angle_deg.to_radians();
                    for seed in 0..5u64 {
                        let shape = road(
                            &[(80.0, 0.0), (arc_m, 1.0 / radius), (80.0, 0.0)],
                            spacing,
                            0.5,
                            seed,
                        );
                        let curves = detect_curves_smoothed(&shape, &params);
                        let tol = if arc_m >= WELL_SAMPLED_VERTICES * spacing {
                            0.10
                        } else {
                            0.25
                        };
                        let ok = curves.len() == 1 && {
                            let c = curves[0];
                            let r_err = (f64::from(c.radius_m) - radius).abs() / radius;
                            worst = worst.max(r_err);
                            c.side == Side::Left
                                && (f64::from(c.angle_deg) - angle_deg).abs() <= 5.0
                                && r_err <= tol
                        };
                        if !ok {
                            failures.push(format!(
                                "R={radius} angle={angle_deg} spacing={spacing} seed={seed}: {curves:?}"
                            ));
                        }
                    }
                }
            }
        }
        eprintln!("hairpins: worst radius error {:.1} %", 100.0 * worst);
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }

    proptest::proptest! {
        // A fixed seed: CI must not meet a new random case on every run. The regression
        // file keeps the cases that once failed.
        #![proptest_config(proptest::test_runner::Config {
            cases: 256,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x00ec_0e07),
            ..proptest::test_runner::Config::default()
        })]
        /// Off the sweep's grid: any radius (10–500 m), angle (30–160°), spacing (2–20 m)
        /// and noise seed.
        #[test]
        fn random_arcs_give_radius_and_angle(
            log_radius in 10f64.ln()..500f64.ln(),
            angle_deg in 30.0f64..160.0,
            spacing in 2.0f64..20.0,
            left in proptest::bool::ANY,
            seed in 0u64..1_000_000,
        ) {
            let radius = log_radius.exp();
            let arc_m = radius * angle_deg.to_radians();
            proptest::prop_assume!(arc_m >= 4.0 * spacing);
            let k = if left { 1.0 / radius } else { -1.0 / radius };
            let lead = 60.0 + 3.0 * spacing;
            let shape = road(&[(lead, 0.0), (arc_m, k), (lead, 0.0)], spacing, 0.5, seed);
            let curves = detect_curves_smoothed(&shape, &CurveParams::default());
            proptest::prop_assert_eq!(curves.len(), 1, "{:?}", curves);
            let c = curves[0];
            // Short arcs (4 to 8 vertices) drawn at random spacings fare worse than on the
            // sweep's grid: ±0.5 m of noise is a large part of their bulge. A 50° arc of
            // 12 m radius at 2.3 m spacing came out at 8.2 m, a 31° arc of 23.8 m at 3.0 m
            // spacing at 33.4 m. They are held to 50 % here; well-sampled ones to the
            // sweep's 10 % only from 12 vertices on: off the grid a 30° arc of 73 m drawn
            // with 8.6 vertices came out at 62.7 m (15 %), so 8 to 12 vertices get 20 %.
            let vertices = arc_m / spacing;
            let tol = if vertices >= 12.0 {
                0.10
            } else if vertices >= WELL_SAMPLED_VERTICES {
                0.20
            } else {
                0.50
            };
            let r_err = (f64::from(c.radius_m) - radius).abs() / radius;
            proptest::prop_assert!(r_err <= tol, "radius {} vs {radius}: {c:?}", c.radius_m);
            proptest::prop_assert!((f64::from(c.angle_deg) - angle_deg).abs() <= 5.0, "{c:?}");
            proptest::prop_assert_eq!(c.side, if left { Side::Left } else { Side::Right });
        }
    }

    /// The vertex reading on arcs drawn as mappers draw them (vertices on the arc, noise
    /// 0.3 % of the spacing): radius within 5 % from four vertices on the arc (15 % below),
    /// angle within 2°, one curve per arc, on the right side.
    #[test]
    fn cleanly_drawn_arcs_are_read_off_their_vertices() {
        let params = CurveParams::default();
        let mut failures = Vec::new();
        let mut cases = 0;
        for &radius in &[8.0, 15.0, 30.0, 60.0, 120.0, 250.0, 500.0] {
            for &angle_deg in &[20.0f64, 45.0, 90.0, 135.0, 175.0] {
                for &spacing in &[3.0, 7.0, 15.0, 40.0] {
                    let arc_m = radius * angle_deg.to_radians();
                    // Vertices that turn less than 2° each are a flat curve's; at most
                    // one vertex inside the arc is a kink.
                    if arc_m < 2.0 * spacing
                        || spacing > radius
                        || spacing / radius < 2f64.to_radians()
                    {
                        continue;
                    }
                    // Three or fewer vertices on the arc: one of the fitted vertices may
                    // lie on the straight next to it.
                    let tol = if arc_m >= 4.0 * spacing { 0.05 } else { 0.15 };
                    for seed in 0..3u64 {
                        cases += 1;
                        let left = seed % 2 == 0;
                        let k = if left { 1.0 / radius } else { -1.0 / radius };
                        let lead = 100.0 + 2.0 * spacing;
                        // Mapping precision: 0.3 % of the vertex spacing (1 cm at 3 m).
                        let shape = road(
                            &[(lead, 0.0), (arc_m, k), (lead, 0.0)],
                            spacing,
                            0.003 * spacing,
                            seed,
                        );
                        let line = Polyline::new(&shape);
                        let clean = line
                            .as_ref()
                            .is_some_and(|l| l.alternating_share() <= MAX_CLEAN_ALTERNATING_SHARE);
                        let curves = detect_curves(&shape, &params);
                        let ok = clean
                            && curves.len() == 1
                            && (f64::from(curves[0].radius_m) - radius).abs() <= tol * radius
                            && (f64::from(curves[0].angle_deg) - angle_deg).abs() <= 2.0
                            && curves[0].side == if left { Side::Left } else { Side::Right };
                        if !ok {
                            failures.push(format!(
                                "R={radius} angle={angle_deg} spacing={spacing} seed={seed} clean={clean}: {curves:?}"
                            ));
                        }
                    }
                }
            }
        }
        assert!(cases > 100, "{cases}");
        assert!(
            failures.is_empty(),
            "{} of {cases}:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }

    #[test]
    fn jittered_dense_shapes_go_to_the_smoothed_detector() {
        for &spacing in &[2.0, 4.0] {
            for seed in 0..10u64 {
                let shape = road(
                    &[(100.0, 0.0), (80.0, 1.0 / 50.0), (100.0, 0.0)],
                    spacing,
                    0.5,
                    seed,
                );
                let line = Polyline::new(&shape).unwrap_or_else(|| panic!("degenerate"));
                assert!(
                    line.alternating_share() > MAX_CLEAN_ALTERNATING_SHARE,
                    "spacing {spacing} seed {seed}: {}",
                    line.alternating_share()
                );
                assert_eq!(
                    detect_curves(&shape, &CurveParams::default()),
                    detect_curves_smoothed(&shape, &CurveParams::default())
                );
            }
        }
    }

    #[test]
    fn a_kink_gets_the_largest_radius_its_drawing_allows() {
        // A 30° kink between 40 m and 25 m straights: T = 25 m, R = 25 / tan(15°).
        let proj = LocalProjection::new(ORIGIN);
        let a = 30f64.to_radians();
        let shape: Vec<[f64; 2]> = [[-40.0, 0.0], [0.0, 0.0], [25.0 * a.cos(), 25.0 * a.sin()]]
            .iter()
            .map(|&p| proj.to_lonlat(p))
            .collect();
        let want = 25.0 / 15f64.to_radians().tan();
        let bound = kink_radius_bound_m(&shape, 1).unwrap_or(0.0);
        assert!((bound - want).abs() < 0.01 * want, "{bound} vs {want}");
        let curves = detect_curves(&shape, &CurveParams::default());
        assert_eq!(curves.len(), 1, "{curves:?}");
        assert!(
            (f64::from(curves[0].radius_m) - want).abs() < 0.01 * want,
            "{curves:?}"
        );
        assert!(
            (f64::from(curves[0].angle_deg) - 30.0).abs() < 0.01,
            "{curves:?}"
        );
        assert_eq!(curves[0].side, Side::Left);
    }

    #[test]
    fn a_circular_loop_is_fitted_and_a_square_is_not() {
        let proj = LocalProjection::new(ORIGIN);
        let circle: Vec<[f64; 2]> = (0..=24)
            .map(|i| {
                let t = std::f64::consts::TAU * f64::from(i) / 24.0;
                proj.to_lonlat([29.0 * t.cos(), 29.0 * t.sin()])
            })
            .collect();
        let fit = fit_loop(&circle).unwrap_or_else(|| panic!("no fit"));
        assert!((fit.radius_m - 29.0).abs() < 0.1, "{fit:?}");
        assert!(fit.left);
        let mut reversed = circle.clone();
        reversed.reverse();
        assert!(fit_loop(&reversed).is_some_and(|f| !f.left));
        let square: Vec<[f64; 2]> = [
            [0.0, 0.0],
            [50.0, 0.0],
            [50.0, 50.0],
            [0.0, 50.0],
            [0.0, 0.0],
        ]
        .iter()
        .map(|&p| proj.to_lonlat(p))
        .collect();
        assert!(fit_loop(&square).is_none());
    }

    #[test]
    fn jittery_straight_roads_have_no_curves() {
        let params = CurveParams::default();
        for &spacing in &[2.0, 5.0, 10.0, 20.0] {
            for seed in 0..20u64 {
                let shape = road(&[(800.0, 0.0)], spacing, 0.5, seed);
                let curves = detect_curves(&shape, &params);
                assert!(
                    curves.is_empty(),
                    "spacing {spacing} seed {seed}: {curves:?}"
                );
            }
        }
    }

    #[test]
    fn s_bends_give_two_curves_of_opposite_sides() {
        let params = CurveParams::default();
        let mut failures = Vec::new();
        let mut cases = 0;
        for &(radius, angle_deg, gap) in &[
            (30.0f64, 60.0f64, 0.0),
            (30.0, 90.0, 20.0),
            (80.0, 45.0, 0.0),
            (150.0, 40.0, 50.0),
        ] {
            for &spacing in &[2.0, 5.0] {
                for seed in 0..5u64 {
                    let arc = radius * angle_deg.to_radians();
                    let shape = road(
                        &[
                            (60.0, 0.0),
                            (arc, 1.0 / radius),
                            (gap, 0.0),
                            (arc, -1.0 / radius),
                            (60.0, 0.0),
                        ],
                        spacing,
                        0.5,
                        seed,
                    );
                    let curves = detect_curves_smoothed(&shape, &params);
                    // Where the arcs meet without a straight between them, the tangent at
                    // the inflection is not observed and the fit leans on one noisy point:
                    // 15 %. Under-sampled arcs: 25 %, as in the single-arc sweep.
                    let radius_tol = if arc < WELL_SAMPLED_VERTICES * spacing {
                        0.25
                    } else if gap == 0.0 {
                        0.15
                    } else {
                        0.10
                    };
                    let ok = curves.len() == 2
                        && curves[0].side == Side::Left
                        && curves[1].side == Side::Right
                        && curves[0].offset_m < curves[1].offset_m
                        && curves.iter().all(|c| {
                            (f64::from(c.angle_deg) - angle_deg).abs() <= 5.0
                                && (f64::from(c.radius_m) - radius).abs() <= radius_tol * radius
                        });
                    cases += 1;
                    if !ok {
                        failures.push(format!(
                            "R={radius} angle={angle_deg} gap={gap} spacing={spacing} seed={seed}: {curves:?}"
                        ));
                    }
                }
            }
        }
        assert!(
            failures.is_empty(),
            "{} of {cases} failed:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }

    #[test]
    fn reversed_shape_gives_the_reversed_curves() {
        let params = CurveParams::default();
        for seed in 0..5u64 {
            let shape = road(
                &[
                    (50.0, 0.0),
                    (60.0, 1.0 / 40.0),
                    (30.0, 0.0),
                    (90.0, -1.0 / 120.0),
                    (40.0, 0.0),
                ],
                4.0,
                0.3,
                seed,
            );
            let length_m = polyline_length_m(&shape) as f32;
            let forward = detect_curves(&shape, &params);
            let mut reversed_shape = shape.clone();
            reversed_shape.reverse();
            let backward = detect_curves(&reversed_shape, &params);
            let mirrored = reverse_curves(&forward, length_m);
            assert_eq!(forward.len(), 2);
            assert_eq!(backward.len(), mirrored.len());
            for (b, m) in backward.iter().zip(&mirrored) {
                assert_eq!(b.side, m.side);
                assert!((b.offset_m - m.offset_m).abs() < 1.0, "{b:?} {m:?}");
                assert!(
                    (b.radius_m - m.radius_m).abs() < 0.02 * m.radius_m,
                    "{b:?} {m:?}"
                );
                assert!((b.angle_deg - m.angle_deg).abs() < 0.5, "{b:?} {m:?}");
            }
        }
    }

    #[test]
    fn coarsely_drawn_short_shapes_do_not_break_the_detector() {
        // Few vertices far apart on a short shape: every window bound collides. Found on
        // the Malta extract. Whatever is reported must be sane.
        let proj = LocalProjection::new(ORIGIN);
        let params = CurveParams::default();
        for (shape, expect_side) in [
            (
                vec![[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]],
                Some(Side::Left),
            ),
            (
                vec![[0.0, 0.0], [60.0, 0.0], [120.0, -60.0], [120.0, -120.0]],
                Some(Side::Right),
            ),
            (vec![[0.0, 0.0], [300.0, 0.0], [300.0, 3.0]], None),
            (
                vec![[0.0, 0.0], [5.0, 0.0], [5.0, 400.0], [0.0, 400.0]],
                None,
            ),
        ] {
            let lonlat: Vec<[f64; 2]> = shape.iter().map(|&p| proj.to_lonlat(p)).collect();
            let curves = detect_curves(&lonlat, &params);
            for c in &curves {
                assert!(c.radius_m.is_finite() && c.radius_m >= params.min_radius_m as f32);
                assert!(c.angle_deg > 0.0 && c.angle_deg <= 360.0, "{c:?}");
                assert!(c.offset_m >= 0.0 && c.arc_length_m > 0.0, "{c:?}");
            }
            if let Some(side) = expect_side {
                assert!(
                    curves.iter().any(|c| c.side == side),
                    "{shape:?}: {curves:?}"
                );
            }
        }
    }

    #[test]
    fn degenerate_shapes_give_no_curves() {
        let params = CurveParams::default();
        assert!(detect_curves(&[], &params).is_empty());
        assert!(detect_curves(&[ORIGIN], &params).is_empty());
        assert!(detect_curves(&[ORIGIN, ORIGIN, ORIGIN], &params).is_empty());
        assert!(detect_curves(&[ORIGIN, [f64::NAN, 35.9], [14.6, 35.9]], &params).is_empty());
    }

    #[test]
    fn circle_fit_recovers_an_exact_circle() {
        let pts: Vec<[f64; 2]> = (0..10)
            .map(|i| {
                let a = 0.1 * f64::from(i);
                [100.0 + 37.0 * a.cos(), -50.0 + 37.0 * a.sin()]
            })
            .collect();
        let r = fit_circle(&pts).unwrap_or(0.0);
        assert!((r - 37.0).abs() < 1e-6, "{r}");
    }

    #[test]
    fn a_car_drives_a_bend_wider_than_its_centre_line_by_its_lane() {
        // 90°: the apex of an arc R sits R·(√2 − 1) inside the corner; half a metre of
        // slack widens the arc by 0.5 / 0.414 = 1.21 m.
        assert!((driven_radius_m(5.0, 90.0) - 6.207).abs() < 1e-3);
        // A 20° jog drawn at R 5 m is driven at R 37.4 m; the sign of the turn does not
        // matter; a hairpin, a ring and a straight stay as drawn.
        assert!((driven_radius_m(5.0, -20.0) - 37.41).abs() < 0.01);
        assert_eq!(driven_radius_m(15.0, 179.5), 15.0);
        assert_eq!(driven_radius_m(15.0, 360.0), 15.0);
        assert_eq!(driven_radius_m(15.0, 0.0), 15.0);
        // The widened arc's apex is within the slack of the drawn arc's.
        for (r, a) in [(5.0f64, 30.0f64), (40.0, 60.0), (200.0, 10.0)] {
            let k = 1.0 / (a.to_radians() / 2.0).cos() - 1.0;
            let apart = (driven_radius_m(r, a) - r) * k;
            assert!((apart - LANE_SLACK_M).abs() < 1e-9, "{r} {a}: {apart}");
        }
    }
}
