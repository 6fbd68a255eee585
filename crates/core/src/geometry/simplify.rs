//! Polyline simplification (Douglas–Peucker) in local metres, for drawing roads at a
//! zoom where detail below a pixel cannot be seen.

use super::geodesy::LocalProjection;

/// The vertices of `points` (`[lon, lat]`) that Douglas–Peucker keeps at `tolerance_m`:
/// every dropped vertex lies within `tolerance_m` of the simplified line. The ends are
/// always kept; a tolerance ≤ 0 (or NaN) keeps every vertex.
pub fn simplify_lonlat(points: &[[f64; 2]], tolerance_m: f64) -> Vec<[f64; 2]> {
    if points.len() <= 2 || tolerance_m.is_nan() || tolerance_m <= 0.0 {
        return points.to_vec();
    }
    let projection = LocalProjection::new(points[0]);
    let local: Vec<[f64; 2]> = points.iter().map(|&p| projection.to_local(p)).collect();
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    // An explicit stack: a long, finely drawn road must not recurse deeply.
    let mut stack = vec![(0usize, points.len() - 1)];
    while let Some((first, last)) = stack.pop() {
        if last <= first + 1 {
            continue;
        }
        let (mut worst, mut worst_m) = (first, -1.0);
        for (i, &p) in local.iter().enumerate().take(last).skip(first + 1) {
            let d = distance_to_segment_m(p, local[first], local[last]);
            if d > worst_m {
                worst = i;
                worst_m = d;
            }
        }
        if worst_m > tolerance_m {
            keep[worst] = true;
            stack.push((first, worst));
            stack.push((worst, last));
        }
    }
    points
        .iter()
        .zip(keep)
        .filter_map(|(&p, k)| k.then_some(p))
        .collect()
}

fn distance_to_segment_m(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    let t = if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (x, y) = (a[0] + t * dx, a[1] + t * dy);
    ((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_ends_and_drops_what_lies_within_the_tolerance() {
        let projection = LocalProjection::new([7.42, 43.73]);
        // A straight 1 km road with 1 m wiggles every 10 m, and one 30 m kink at 500 m.
        let points: Vec<[f64; 2]> = (0..=100)
            .map(|i| {
                let x = f64::from(i) * 10.0;
                let y = if i == 50 {
                    30.0
                } else if i % 2 == 0 {
                    1.0
                } else {
                    0.0
                };
                projection.to_lonlat([x, y])
            })
            .collect();
        let simplified = simplify_lonlat(&points, 5.0);
        assert_eq!(simplified.first(), points.first());
        assert_eq!(simplified.last(), points.last());
        assert!(simplified.contains(&points[50]), "the kink stays");
        assert!(simplified.len() <= 7, "{} vertices kept", simplified.len());
        // Every original vertex lies within the tolerance of the simplified line.
        let line: Vec<[f64; 2]> = simplified.iter().map(|&p| projection.to_local(p)).collect();
        for &p in &points {
            let q = projection.to_local(p);
            let d = line
                .windows(2)
                .map(|w| distance_to_segment_m(q, w[0], w[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(d <= 5.0 + 1e-6, "{d}");
        }
        // No tolerance, or too few points: unchanged.
        assert_eq!(simplify_lonlat(&points, 0.0), points);
        assert_eq!(simplify_lonlat(&points, f64::NAN), points);
        assert_eq!(simplify_lonlat(&points[..2], 100.0), points[..2].to_vec());
    }
}
