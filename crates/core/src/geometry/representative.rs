//! The direction a road leaves an intersection in, as osrm-routed's guidance measures it:
//! not the first segment (a mapper's kink at the node would decide the turn) but a
//! *representative coordinate* some way along the road, chosen by OSRM's
//! `CoordinateExtractor::ExtractRepresentativeCoordinate` (osrm-backend,
//! `src/extractor/intersection/coordinate_extractor.cpp`). Turn-by-turn modifiers that
//! agree with OSRM's have to start from the same bearings.
//!
//! Ported in plane metres around the intersection (OSRM works in fixed-point degrees;
//! the choices are the same, the numbers differ in the last centimetres). Where OSRM's
//! code has quirks that decide its answers (a length cache of per-segment lengths read as
//! if cumulative in its trim), the port keeps them: the point is to agree.

use super::geodesy::{LocalProjection, bearing_deg};

/// OSRM's assumed lane width (m).
const LANE_WIDTH_M: f64 = 3.25;
/// How far along a road OSRM looks without lanes (m).
const LOOKAHEAD_M: f64 = 10.0;
/// How far at most (m), before the lanes' share.
const FAR_LOOKAHEAD_M: f64 = 40.0;
/// Lanes assumed when none are tagged.
const ASSUMED_LANES: f64 = 2.0;
/// A corrected coordinate must lie this far beyond its base (m).
const DESIRED_DIFFERENCE_M: f64 = 2.0;
/// The distance a roundabout's road is looked along (m).
const RING_LOOK_M: f64 = 2.0;
/// Angles within this of straight read as straight in the curve test (degrees).
const FUZZY_ANGLE_DEG: f64 = 25.0;

/// What the extractor needs to know of a road besides its line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadKind {
    /// Part of a roundabout or circular junction.
    pub roundabout: bool,
    /// OSRM's "may be ignored" classes (service roads): looked at 10 m along, no more.
    pub low_priority: bool,
    /// OSRM's lane offset factor by class: 2.5 motorways, trunks and their links, 1.5
    /// primaries, 1 the rest.
    pub offset_factor: f64,
}

/// Bearing (degrees clockwise from north) from `line[0]`, the intersection, towards the
/// road's representative coordinate. `line` runs from the intersection along the road.
pub fn representative_bearing_deg(line: &[[f64; 2]], kind: RoadKind) -> f64 {
    let Some(&origin) = line.first() else {
        return 0.0;
    };
    let proj = LocalProjection::new(origin);
    let mut c: Vec<[f64; 2]> = Vec::with_capacity(line.len());
    for &p in line {
        let q = proj.to_local(p);
        if c.last() != Some(&q) {
            c.push(q);
        }
    }
    let rep = representative(c, kind);
    bearing_deg(origin, proj.to_lonlat(rep))
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn lerp(t: f64, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// OSRM's `ComputeInterpolationFactor`: where `d` lies between `d0` and `d1`, clamped.
fn factor(d: f64, d0: f64, d1: f64) -> f64 {
    if d1 - d0 <= 0.0 {
        return 1.0;
    }
    ((d - d0) / (d1 - d0)).clamp(0.0, 1.0)
}

/// The foot of `p` on the segment `a`–`b` (clamped to it).
fn project(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    if len2 < 1e-12 {
        return a;
    }
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
    [a[0] + t * dx, a[1] + t * dy]
}

/// The largest distance of `points` from the segment `a`–`b`.
fn max_deviation(points: &[[f64; 2]], a: [f64; 2], b: [f64; 2]) -> f64 {
    points
        .iter()
        .map(|&p| dist(p, project(a, b, p)))
        .fold(0.0, f64::max)
}

/// The point `d` metres along `c` (its last point if shorter).
fn at_length(d: f64, c: &[[f64; 2]]) -> [f64; 2] {
    let mut acc = 0.0;
    for w in c.windows(2) {
        let seg = dist(w[0], w[1]);
        if acc + seg >= d {
            return lerp(factor(d - acc, 0.0, seg), w[0], w[1]);
        }
        acc += seg;
    }
    c.last().copied().unwrap_or([0.0, 0.0])
}

/// [`at_length`] reading the segment lengths from the cache.
fn at_length_cached(d: f64, c: &[[f64; 2]], seg: &[f64]) -> [f64; 2] {
    let mut acc = 0.0;
    for i in 1..c.len().min(seg.len()) {
        if acc + seg[i] >= d {
            return lerp(factor(d - acc, 0.0, seg[i]), c[i - 1], c[i]);
        }
        acc += seg[i];
    }
    c.last().copied().unwrap_or([0.0, 0.0])
}

/// Per-segment lengths (entry 0 is 0) up to the first point `limit` metres along.
fn length_cache(c: &[[f64; 2]], limit: f64) -> Vec<f64> {
    let mut seg = vec![0.0];
    let mut acc = 0.0;
    for w in c.windows(2) {
        let d = dist(w[0], w[1]);
        acc += d;
        seg.push(d);
        if acc >= limit {
            break;
        }
    }
    seg
}

/// OSRM's `TrimCoordinatesByLengthFront` with its cache (quirk kept: the cache holds
/// per-segment lengths, compared as if cumulative).
fn trim_cached(mut c: Vec<[f64; 2]>, d: f64, seg: &[f64]) -> Vec<[f64; 2]> {
    let Some(&last) = seg.last() else {
        return c;
    };
    if last < d {
        c.truncate(seg.len());
        let n = c.len();
        if n >= 2 {
            let len = dist(c[n - 2], c[n - 1]);
            if len > 0.0 {
                c[n - 1] = lerp(factor(last, 0.0, len), c[n - 2], c[n - 1]);
            }
        }
        return c;
    }
    let mut prev = 0.0;
    for i in 1..c.len().min(seg.len()) {
        let cur = seg[i];
        if cur >= d {
            c.truncate(i + 1);
            c[i] = lerp(factor(d, prev, cur), c[i - 1], c[i]);
            break;
        }
        prev = cur;
    }
    c
}

/// The first `d` metres of `c`.
fn trim(mut c: Vec<[f64; 2]>, d: f64) -> Vec<[f64; 2]> {
    let mut prev = 0.0;
    for i in 1..c.len() {
        let cur = prev + dist(c[i - 1], c[i]);
        if cur >= d {
            c.truncate(i + 1);
            c[i] = lerp(factor(d, prev, cur), c[i - 1], c[i]);
            break;
        }
        prev = cur;
    }
    c
}

/// `c` without its first `d` metres (empty when shorter).
fn trim_front(c: &[[f64; 2]], d: f64) -> Vec<[f64; 2]> {
    let mut prev = 0.0;
    for j in 1..c.len() {
        let cur = prev + dist(c[j - 1], c[j]);
        if cur >= d {
            let mut out = vec![lerp(factor(d, prev, cur), c[j - 1], c[j])];
            out.extend_from_slice(&c[j..]);
            return out;
        }
        prev = cur;
    }
    Vec::new()
}

/// OSRM's `GetCorrectedCoordinate`: `head` moved back by most of `base`'s offset from
/// the intersection, so a road drawn offset from the node still points the way it runs.
fn corrected(turn: [f64; 2], base: [f64; 2], head: [f64; 2]) -> [f64; 2] {
    if dist(base, head) < DESIRED_DIFFERENCE_M {
        return head;
    }
    [
        head[0] - 0.9 * (base[0] - turn[0]),
        head[1] - 0.9 * (base[1] - turn[1]),
    ]
}

/// A least-squares line through `c` sampled every metre over its first 40 m, as the
/// two feet of `c`'s ends on it.
fn regression_line(c: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let (Some(&first), Some(&last)) = (c.first(), c.last()) else {
        return ([0.0; 2], [0.0; 2]);
    };
    let mut samples = vec![first];
    let (mut travelled, mut carry) = (0.0, 0.0);
    'walk: for w in c.windows(2) {
        let seg = dist(w[0], w[1]);
        let mut at = 1.0 - carry;
        while at <= seg {
            samples.push(lerp(at / seg, w[0], w[1]));
            travelled += 1.0;
            if travelled > FAR_LOOKAHEAD_M {
                break 'walk;
            }
            at += 1.0;
        }
        carry = seg - (at - 1.0);
    }
    if samples.len() < 2 {
        return (first, last);
    }
    let (p, q) = least_squares(&samples);
    (project(p, q, first), project(p, q, last))
}

/// Ordinary least squares of y on x (x on y for a line running more north–south), as
/// two points spanning the samples.
fn least_squares(s: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let span = |k: usize| {
        let (lo, hi) = s.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p[k]), hi.max(p[k]))
        });
        (lo, hi)
    };
    let ((x_lo, x_hi), (y_lo, y_hi)) = (span(0), span(1));
    if y_hi - y_lo > 2.0 * (x_hi - x_lo) {
        let swapped: Vec<[f64; 2]> = s.iter().map(|p| [p[1], p[0]]).collect();
        let (a, b) = least_squares(&swapped);
        return ([a[1], a[0]], [b[1], b[0]]);
    }
    let n = s.len() as f64;
    let (mx, my) = (
        s.iter().map(|p| p[0]).sum::<f64>() / n,
        s.iter().map(|p| p[1]).sum::<f64>() / n,
    );
    let sxx: f64 = s.iter().map(|p| (p[0] - mx).powi(2)).sum();
    let sxy: f64 = s.iter().map(|p| (p[0] - mx) * (p[1] - my)).sum();
    let syy: f64 = s.iter().map(|p| (p[1] - my).powi(2)).sum();
    if sxx < 1e-12 || syy < 1e-12 {
        return (s[0], s[s.len() - 1]);
    }
    let slope = sxy / sxx;
    let at = |x: f64| [x, my + slope * (x - mx)];
    (at(x_lo - 1e-3), at(x_hi + 1e-3))
}

fn angular_deviation(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The angle at `b` from `a` to `c`, degrees in [0, 360) (180 straight), as OSRM's
/// `computeAngle`.
fn angle_at(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    if a == b || b == c {
        return 180.0;
    }
    let v1 = (a[0] - b[0], a[1] - b[1]);
    let v2 = (c[0] - b[0], c[1] - b[1]);
    let angle = (v2.1.atan2(v2.0) - v1.1.atan2(v1.0)).to_degrees();
    angle.rem_euclid(360.0)
}

/// Whether `p` lies left of the line `a`→`b`.
fn is_ccw(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) > 0.0
}

fn bearing_local(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0])
        .atan2(b[1] - a[1])
        .to_degrees()
        .rem_euclid(360.0)
}

/// OSRM's `IsDirectOffset`: the road leaves the node sideways for a few metres, then runs
/// straight.
fn is_direct_offset(
    c: &[[f64; 2]],
    straight_index: usize,
    straight_m: f64,
    len_m: f64,
    seg: &[f64],
    lanes: f64,
) -> bool {
    let k = straight_index.max(1);
    if k + 1 >= c.len() {
        return false;
    }
    let to_k: f64 = seg.iter().take(k + 1).sum();
    if to_k - 0.5 * lanes * LANE_WIDTH_M >= LANE_WIDTH_M {
        return false;
    }
    if len_m < 16.0 || len_m - straight_m.max(seg.get(1).copied().unwrap_or(0.0)) < 0.1 * len_m {
        return false;
    }
    let j = (k..seg.len())
        .find(|&j| seg[j] >= 30.0)
        .unwrap_or(seg.len());
    let e = c.len().min(j + 1);
    if e <= k {
        return false;
    }
    max_deviation(&c[k..e], c[k], c[e - 1]) < 0.5 * LANE_WIDTH_M
}

/// OSRM's `IsCurve`: the road bends one way all along, with no long straight.
fn is_curve(c: &[[f64; 2]], seg: &[f64], len_m: f64, lane_width_m: f64, roundabout: bool) -> bool {
    if roundabout {
        return true;
    }
    let n = c.len();
    if n < 3 {
        return false;
    }
    if angular_deviation(bearing_local(c[0], c[1]), bearing_local(c[n - 2], c[n - 1])) <= 20.0 {
        return false;
    }
    let (first, last) = (c[0], c[n - 1]);
    let side = is_ccw(first, last, c[1]);
    if n > 3 && c[2..n - 1].iter().any(|&p| is_ccw(first, last, p) != side) {
        return false;
    }
    let dev = |p: [f64; 2]| dist(p, project(first, last, p));
    let (index, max_dev) = if n == 3 {
        (1, dev(c[1]))
    } else {
        let rest = &c[1..];
        let m = (1..rest.len())
            .find(|&i| dev(rest[i]) <= dev(rest[i - 1]))
            .unwrap_or(rest.len());
        if m == rest.len() {
            (n - 1, 0.0)
        } else if (m..rest.len()).all(|i| dev(rest[i]) < dev(rest[i - 1])) {
            (m, dev(rest[m - 1]))
        } else {
            return false;
        }
    };
    let to_max: f64 = seg.iter().take(index + 1).sum();
    if (to_max <= 0.35 * len_m || max_dev < (0.3 * lane_width_m).max(0.5 * LANE_WIDTH_M))
        && len_m > 10.0
    {
        return false;
    }
    let angles: Vec<f64> = c.windows(3).map(|w| angle_at(w[0], w[1], w[2])).collect();
    let mut straight_m = (seg.get(1).copied().unwrap_or(0.0) - lane_width_m).max(0.0);
    let mut last_straight = false;
    let mut it = 1usize;
    for w in angles.windows(2) {
        let (p, q) = (w[0], w[1]);
        if angular_deviation(p, 180.0) > FUZZY_ANGLE_DEG
            && angular_deviation(q, 180.0) > FUZZY_ANGLE_DEG
            && ((p > 180.0) == (q < 180.0))
        {
            return false;
        }
        let is_straight = angular_deviation(q, 180.0) < 5.0;
        it += 1;
        let here = seg.get(it).copied().unwrap_or(0.0);
        if is_straight {
            straight_m += here;
            if last_straight && straight_m > 0.3 * len_m {
                return false;
            }
        } else if straight_m > 0.3 * len_m {
            return false;
        } else {
            straight_m = here;
        }
        last_straight = is_straight;
    }
    len_m > 2.0 * lane_width_m
}

/// OSRM's `ExtractRepresentativeCoordinate` on `c` (plane metres, `c[0]` the node).
fn representative(c: Vec<[f64; 2]>, kind: RoadKind) -> [f64; 2] {
    let n = c.len();
    if n <= 2 {
        return c.last().copied().unwrap_or([0.0, 0.0]);
    }
    if kind.roundabout {
        return at_length(RING_LOOK_M, &c);
    }
    let turn = c[0];
    if kind.low_priority {
        let t = trim(c, LOOKAHEAD_M);
        return t.last().copied().unwrap_or(turn);
    }
    let lanes = kind.offset_factor * ASSUMED_LANES;
    let lane_width_m = lanes * LANE_WIDTH_M;
    if dist(c[0], c[1]) > lane_width_m + LOOKAHEAD_M {
        return c[1];
    }
    let look = FAR_LOOKAHEAD_M + lane_width_m;
    let mut seg = length_cache(&c, look);
    let c = trim_cached(c, look, &seg);
    seg.truncate(c.len());
    if let Some(last) = seg.last_mut() {
        *last = last.min(look);
    }
    let total: f64 = seg.iter().sum();
    let (first, last) = (c[0], c[c.len() - 1]);
    if c.len() == 2 || total <= 2.0 {
        return last;
    }
    if max_deviation(&c, first, last) < 0.5 * LANE_WIDTH_M {
        return if first == last {
            at_length(2.0, &c)
        } else {
            last
        };
    }
    let mut straight_m = seg[1];
    let mut i = 2;
    while i < c.len() && max_deviation(&c[..i], c[0], c[i]) < 0.25 * LANE_WIDTH_M {
        straight_m += seg[i];
        i += 1;
    }
    let straight_index = i - 1;
    if straight_m >= lane_width_m + LOOKAHEAD_M {
        return at_length_cached(5.0, &c, &seg);
    }
    let (rf, rb) = regression_line(&c);
    if max_deviation(&c, rf, rb) < 0.35 * LANE_WIDTH_M {
        return corrected(turn, project(rf, rb, first), project(rf, rb, last));
    }
    if is_direct_offset(&c, straight_index, straight_m, total, &seg, lanes.trunc()) {
        let k = straight_index.max(1);
        return corrected(turn, c[k], c[k + 1]);
    }
    if is_curve(&c, &seg, total, lane_width_m, kind.roundabout) {
        let mut short = trim_cached(c.clone(), 6.0, &seg);
        let mut short_seg: Vec<f64> = seg.iter().copied().take(short.len()).collect();
        let m = short.len();
        if m >= 2
            && let Some(l) = short_seg.last_mut()
        {
            *l = dist(short[m - 2], short[m - 1]);
        }
        let head = short.last().copied().unwrap_or(last);
        short = trim_cached(short, 4.0, &short_seg);
        short_seg.truncate(short.len());
        let base = short.last().copied().unwrap_or(turn);
        return corrected(turn, base, head);
    }
    let trimmed_len = 0.8 * lane_width_m;
    let t = trim_front(&c, 0.8 * trimmed_len);
    if t.len() >= 2 && total >= trimmed_len + 2.0 {
        let (a, b) = regression_line(&t);
        if max_deviation(&t, a, b) < 0.5 * LANE_WIDTH_M {
            return corrected(turn, a, b);
        }
    }
    let r = at_length_cached(LOOKAHEAD_M, &c, &seg);
    if r != turn {
        r
    } else {
        c.iter().copied().find(|&p| p != turn).unwrap_or(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLAIN: RoadKind = RoadKind {
        roundabout: false,
        low_priority: false,
        offset_factor: 1.0,
    };

    fn line(points_m: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let proj = LocalProjection::new([14.5, 35.9]);
        points_m.iter().map(|&p| proj.to_lonlat(p)).collect()
    }

    #[test]
    fn a_straight_road_points_along_itself() {
        let b = representative_bearing_deg(&line(&[[0.0, 0.0], [30.0, 0.0], [80.0, 0.0]]), PLAIN);
        assert!((b - 90.0).abs() < 0.5, "{b}");
    }

    #[test]
    fn a_kink_at_the_node_does_not_decide_the_bearing() {
        // 3 m north-east, then due east for 60 m: OSRM sees an eastbound road.
        let b = representative_bearing_deg(
            &line(&[[0.0, 0.0], [2.0, 2.0], [20.0, 2.0], [62.0, 2.0]]),
            PLAIN,
        );
        assert!((b - 90.0).abs() < 10.0, "{b}");
        // The first segment alone says 45°.
        let first = bearing_deg(
            line(&[[0.0, 0.0], [2.0, 2.0]])[0],
            line(&[[0.0, 0.0], [2.0, 2.0]])[1],
        );
        assert!((first - 45.0).abs() < 0.5);
    }

    #[test]
    fn a_ring_is_looked_at_two_metres_along() {
        let ring = RoadKind {
            roundabout: true,
            ..PLAIN
        };
        let b = representative_bearing_deg(&line(&[[0.0, 0.0], [0.0, 5.0], [50.0, 5.0]]), ring);
        assert!(b.abs() < 0.5 || (b - 360.0).abs() < 0.5, "{b}");
    }

    #[test]
    fn degenerate_lines_give_a_bearing() {
        assert_eq!(representative_bearing_deg(&[], PLAIN), 0.0);
        let one = line(&[[0.0, 0.0]]);
        assert!(representative_bearing_deg(&one, PLAIN).is_finite());
        let repeated = line(&[[0.0, 0.0], [0.0, 0.0], [0.0, 10.0]]);
        assert!(representative_bearing_deg(&repeated, PLAIN).abs() < 0.5);
    }
}
