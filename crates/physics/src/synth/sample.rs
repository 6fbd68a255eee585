//! Two ways to read a speed plan: sampled at a fixed step into a trace (for the CLI,
//! plots and `ecoroute cycle`), or integrated step by step into an energy sink without
//! allocating (for scoring routes fast).

use super::plan::{SpeedPlan, State};
use crate::powertrain::DriveTrace;

/// A sampled drive: the powertrain's trace plus, per sample, what plots need.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SynthTrace {
    pub trace: DriveTrace,
    pub distance_m: Vec<f64>,
    pub curvature_per_m: Vec<f64>,
    pub long_accel_mps2: Vec<f64>,
}

impl SpeedPlan {
    /// Samples every `dt_s` from 0, plus the final instant. Grade and curvature are
    /// read where the car is; lateral acceleration is k·v² (thesis eq. 2-3).
    /// A `dt_s` below 1 ms (or NaN) is taken as 1 ms (0.1 s for NaN), so a bad step can
    /// neither hang nor exhaust memory.
    pub fn sample(&self, dt_s: f64) -> SynthTrace {
        let dt_s = if dt_s.is_nan() { 0.1 } else { dt_s.max(1e-3) };
        let steps = (self.duration_s / dt_s).floor() as usize;
        let mut times: Vec<f64> = (0..=steps).map(|i| i as f64 * dt_s).collect();
        match times.last_mut() {
            // A last grid point a hair before the end is the end.
            Some(last) if self.duration_s - *last < 1e-6 * dt_s => *last = self.duration_s,
            _ => times.push(self.duration_s),
        }
        let n = times.len();
        let mut out = SynthTrace {
            trace: DriveTrace {
                time_s: Vec::with_capacity(n),
                speed_mps: Vec::with_capacity(n),
                grade: Vec::with_capacity(n),
                lat_accel_mps2: Vec::with_capacity(n),
            },
            distance_m: Vec::with_capacity(n),
            curvature_per_m: Vec::with_capacity(n),
            long_accel_mps2: Vec::with_capacity(n),
        };
        let mut piece_index = 0;
        for t_s in times {
            while piece_index + 1 < self.pieces.len()
                && self.pieces[piece_index].t0_s + self.pieces[piece_index].duration_s < t_s
            {
                piece_index += 1;
            }
            let state = match self.pieces.get(piece_index) {
                Some(piece) => piece.state_at((t_s - piece.t0_s).clamp(0.0, piece.duration_s)),
                None => State {
                    s_m: 0.0,
                    v_mps: 0.0,
                    a_mps2: 0.0,
                },
            };
            let k = self.curvature_at(state.s_m);
            out.trace.time_s.push(t_s);
            out.trace.speed_mps.push(state.v_mps);
            out.trace.grade.push(self.grade_at(state.s_m));
            out.trace.lat_accel_mps2.push(k * state.v_mps * state.v_mps);
            out.distance_m.push(state.s_m);
            out.curvature_per_m.push(k);
            out.long_accel_mps2.push(state.a_mps2);
        }
        out
    }
}

/// Anything that takes a drive one step at a time: the powertrain's streaming energy
/// accumulator, or a test's distance counter.
pub trait StepSink {
    /// One step of `dt_s` from `v_prev_mps` to `v_mps` on mean `grade` with effective
    /// lateral acceleration `lat_accel_mps2` over the step.
    fn step(&mut self, dt_s: f64, v_prev_mps: f64, v_mps: f64, grade: f64, lat_accel_mps2: f64);
}

/// Step length under constant acceleration (or cruise through a corner or across grade
/// changes), as a multiple of `StepOptions::max_step_s`.
const STEADY_STEP_FACTOR: f64 = 4.0;

/// How to step a plan into a sink.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOptions {
    /// Longest step inside a ramp or a corner. A cruise on one grade with no curvature
    /// is a single step whatever its length: the powertrain is exact there. The default
    /// 0.25 s keeps the energy within about 0.3 % of a 0.1 s trace (1 s steps under-
    /// estimate by up to 1 %: the powertrain sees only each step's mean speed and
    /// acceleration, and its losses grow with their squares).
    pub max_step_s: f64,
    /// False drops the cornering rolling resistance (thesis Table 2-2's "only velocity
    /// changes" case) while keeping the corners' speed changes.
    pub cornering_force: bool,
}

impl Default for StepOptions {
    fn default() -> Self {
        Self {
            max_step_s: 0.25,
            cornering_force: true,
        }
    }
}

impl SpeedPlan {
    /// Feeds the plan to `sink` without building a trace.
    ///
    /// Grade is the distance-weighted mean over each step, so climbing energy is exact.
    /// Cornering resistance grows with a_lat², so the step gets the root mean square of
    /// k·v² (Simpson's rule over the step) rather than its mean.
    pub fn drive<S: StepSink>(&self, options: StepOptions, sink: &mut S) {
        // A zero, negative or NaN step would never finish; 1 ms is finer than any use.
        let max_step_s = if options.max_step_s >= 1e-3 {
            options.max_step_s
        } else if options.max_step_s.is_nan() {
            StepOptions::default().max_step_s
        } else {
            1e-3
        };
        let mut grade_cursor = 0;
        let mut curved_cursor = 0;
        for piece in &self.pieces {
            if piece.is_cruise() && piece.v0_mps > 0.0 {
                self.drive_cruise(
                    piece,
                    STEADY_STEP_FACTOR * max_step_s,
                    options.cornering_force,
                    sink,
                    &mut grade_cursor,
                    &mut curved_cursor,
                );
                continue;
            }
            let end = piece.end();
            let whole_cruise = piece.is_cruise()
                && self.single_grade(piece.s0_m, end.s_m, &mut grade_cursor)
                && !self.is_curved(piece.s0_m, end.s_m, &mut curved_cursor);
            // Under constant acceleration the powertrain's mean-speed step errs only
            // through the road load's curvature in v, so such pieces take longer steps;
            // jerk phases, where acceleration itself varies, take `max_step_s`.
            let piece_step_s = if piece.jerk_mps3 == 0.0 {
                STEADY_STEP_FACTOR * max_step_s
            } else {
                max_step_s
            };
            let steps = if whole_cruise {
                1
            } else {
                (piece.duration_s / piece_step_s).ceil().max(1.0) as usize
            };
            let dt_s = piece.duration_s / steps as f64;
            let mut from = piece.state_at(0.0);
            for step in 1..=steps {
                let to = if step == steps {
                    end
                } else {
                    piece.state_at(dt_s * step as f64)
                };
                let grade = self.mean_grade(from.s_m, to.s_m, &mut grade_cursor);
                let lat = if options.cornering_force
                    && self.is_curved(from.s_m, to.s_m, &mut curved_cursor)
                {
                    let middle = piece.state_at(dt_s * (step as f64 - 0.5));
                    let square = |state: State| {
                        let a = self.curvature_at(state.s_m) * state.v_mps * state.v_mps;
                        a * a
                    };
                    ((square(from) + 4.0 * square(middle) + square(to)) / 6.0).sqrt()
                } else {
                    0.0
                };
                sink.step(dt_s, from.v_mps, to.v_mps, grade, lat);
                from = to;
            }
        }
    }

    /// A cruise: one step per stretch of one grade and no curvature (the powertrain is
    /// exact at constant speed), steps of at most `step_s` through curves.
    fn drive_cruise<S: StepSink>(
        &self,
        piece: &super::plan::Piece,
        step_s: f64,
        cornering_force: bool,
        sink: &mut S,
        grade_cursor: &mut usize,
        curved_cursor: &mut usize,
    ) {
        let v = piece.v0_mps;
        let end_m = piece.s0_m + v * piece.duration_s;
        let mut s_m = piece.s0_m;
        while s_m < end_m {
            self.seek_segment(s_m, grade_cursor);
            let segment = &self.segments[*grade_cursor];
            let mut next_m = end_m.min(segment.end_m);
            while *curved_cursor < self.curved.len() && self.curved[*curved_cursor].end_m <= s_m {
                *curved_cursor += 1;
            }
            let mut curved = false;
            if let Some(stretch) = self.curved.get(*curved_cursor) {
                if stretch.start_m > s_m {
                    next_m = next_m.min(stretch.start_m);
                } else {
                    curved = true;
                    next_m = next_m.min(stretch.end_m);
                }
            }
            // Past the road's end by rounding: finish in one go rather than loop.
            if next_m <= s_m {
                next_m = end_m;
            }
            let span_s = (next_m - s_m) / v;
            if curved && cornering_force {
                let steps = (span_s / step_s).ceil().max(1.0) as usize;
                let dt_s = span_s / steps as f64;
                let ds_m = v * dt_s;
                let lat = |at_m: f64| {
                    let a = self.curvature_at(at_m) * v * v;
                    a * a
                };
                for step in 0..steps {
                    let from_m = s_m + ds_m * step as f64;
                    let square =
                        (lat(from_m) + 4.0 * lat(from_m + ds_m / 2.0) + lat(from_m + ds_m)) / 6.0;
                    sink.step(dt_s, v, v, segment.grade, square.sqrt());
                }
            } else {
                sink.step(span_s, v, v, segment.grade, 0.0);
            }
            s_m = next_m;
        }
    }

    /// Moves `cursor` to the segment holding `s_m`.
    fn seek_segment(&self, s_m: f64, cursor: &mut usize) {
        while *cursor + 1 < self.segments.len() && self.segments[*cursor].end_m <= s_m {
            *cursor += 1;
        }
    }

    fn single_grade(&self, from_m: f64, to_m: f64, cursor: &mut usize) -> bool {
        self.seek_segment(from_m, cursor);
        let mut i = *cursor;
        let grade = self.segments[i].grade;
        while i + 1 < self.segments.len() && self.segments[i].end_m < to_m {
            i += 1;
            if self.segments[i].grade != grade {
                return false;
            }
        }
        true
    }

    fn mean_grade(&self, from_m: f64, to_m: f64, cursor: &mut usize) -> f64 {
        self.seek_segment(from_m, cursor);
        let first = &self.segments[*cursor];
        if to_m <= first.end_m || to_m <= from_m {
            return first.grade;
        }
        let mut rise = 0.0;
        let mut i = *cursor;
        while i < self.segments.len() && self.segments[i].start_m < to_m {
            let segment = &self.segments[i];
            let overlap = to_m.min(segment.end_m) - from_m.max(segment.start_m);
            rise += segment.grade * overlap.max(0.0);
            i += 1;
        }
        rise / (to_m - from_m)
    }

    fn is_curved(&self, from_m: f64, to_m: f64, cursor: &mut usize) -> bool {
        while *cursor < self.curved.len() && self.curved[*cursor].end_m < from_m {
            *cursor += 1;
        }
        self.curved
            .get(*cursor)
            .is_some_and(|stretch| stretch.start_m < to_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::road::{Corner, Road, RoadSegment};
    use crate::synth::{drivers, plan};

    /// Integrates what a powertrain would: distance, time and ∫a_lat²·dt.
    #[derive(Default)]
    struct Tally {
        time_s: f64,
        distance_m: f64,
        rise_m: f64,
        lat_square_s: f64,
        steps: usize,
    }

    impl StepSink for Tally {
        fn step(&mut self, dt_s: f64, v_prev_mps: f64, v_mps: f64, grade: f64, lat: f64) {
            let distance_m = (v_prev_mps + v_mps) / 2.0 * dt_s;
            self.time_s += dt_s;
            self.distance_m += distance_m;
            self.rise_m += grade * distance_m;
            self.lat_square_s += lat * lat * dt_s;
            self.steps += 1;
        }
    }

    fn hilly_road() -> Road {
        Road {
            segments: vec![
                RoadSegment {
                    length_m: 700.0,
                    speed_limit_mps: 13.4,
                    grade: 0.03,
                },
                RoadSegment {
                    length_m: 900.0,
                    speed_limit_mps: 17.9,
                    grade: -0.02,
                },
                RoadSegment {
                    length_m: 400.0,
                    speed_limit_mps: 13.4,
                    grade: 0.0,
                },
            ],
            corners: vec![
                Corner {
                    at_m: 300.0,
                    radius_m: 20.0,
                    angle_deg: 90.0,
                    speed_mps: None,
                },
                Corner {
                    at_m: 1200.0,
                    radius_m: 150.0,
                    angle_deg: 30.0,
                    speed_mps: None,
                },
            ],
            stops_at_m: vec![1000.0],
            ..Road::default()
        }
    }

    #[test]
    fn stepping_covers_the_road_and_its_climb() {
        let plan = plan::plan(&hilly_road(), &drivers::get("typical").unwrap()).unwrap();
        let mut tally = Tally::default();
        plan.drive(StepOptions::default(), &mut tally);
        assert!((tally.time_s - plan.duration_s).abs() < 1e-6);
        // Trapezoidal distance over a cubic piece is within a few cm of the road.
        assert!(
            (tally.distance_m - 2000.0).abs() < 0.5,
            "{}",
            tally.distance_m
        );
        let climb_m = 700.0 * 0.03 - 900.0 * 0.02;
        assert!((tally.rise_m - climb_m).abs() < 0.05, "{}", tally.rise_m);
        // Far fewer steps than a 0.1 s trace.
        assert!(
            tally.steps * 2 < (plan.duration_s / 0.1) as usize,
            "{} steps",
            tally.steps
        );
    }

    #[test]
    fn coarse_steps_integrate_lateral_acceleration_like_fine_samples() {
        let plan = plan::plan(&hilly_road(), &drivers::get("typical").unwrap()).unwrap();
        let mut tally = Tally::default();
        plan.drive(StepOptions::default(), &mut tally);
        let fine = plan.sample(0.01);
        let fine_square_s: f64 = fine
            .trace
            .lat_accel_mps2
            .windows(2)
            .map(|pair| (pair[0] * pair[0] + pair[1] * pair[1]) / 2.0 * 0.01)
            .sum();
        assert!(fine_square_s > 1.0);
        let error = (tally.lat_square_s - fine_square_s).abs() / fine_square_s;
        assert!(
            error < 0.01,
            "coarse {} vs fine {fine_square_s}",
            tally.lat_square_s
        );
    }

    #[test]
    fn sampled_trace_is_valid_and_matches_the_plan() {
        let plan = plan::plan(&hilly_road(), &drivers::get("typical").unwrap()).unwrap();
        let sampled = plan.sample(0.1);
        sampled.trace.validate().unwrap();
        assert_eq!(*sampled.trace.time_s.last().unwrap(), plan.duration_s);
        assert!((sampled.distance_m.last().unwrap() - 2000.0).abs() < 1e-6);
        assert_eq!(*sampled.trace.speed_mps.first().unwrap(), 0.0);
        assert!(sampled.trace.speed_mps.last().unwrap().abs() < 1e-9);
        assert!(sampled.trace.lat_accel_mps2.iter().any(|&a| a > 2.0));
    }
}
