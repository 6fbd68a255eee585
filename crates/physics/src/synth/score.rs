//! Scoring a speed plan with the powertrain, and what each corner costs.
//!
//! The powertrain knows nothing of synthesis, so the bridge lives here: its streaming
//! [`EnergyAccumulator`] is a [`StepSink`]. Build one accumulator per vehicle (that
//! validates the vehicle once) and clone it per candidate: a clone is a copy of a few
//! hundred bytes, with no allocation.

use super::plan::{AccelEnvelope, SpeedPlan, corner_span_m, plan};
use super::road::{Corner, Road};
use super::sample::{StepOptions, StepSink};
use super::{Driver, SynthError};
use crate::powertrain::{EnergyAccumulator, SimResult};

impl StepSink for EnergyAccumulator {
    #[inline]
    fn step(&mut self, dt_s: f64, v_prev_mps: f64, v_mps: f64, grade: f64, lat_accel_mps2: f64) {
        EnergyAccumulator::step(self, dt_s, v_prev_mps, v_mps, grade, lat_accel_mps2);
    }
}

impl AccelEnvelope for EnergyAccumulator {
    fn max_accel_mps2(&self, v_mps: f64, grade: f64, lat_accel_mps2: f64) -> f64 {
        EnergyAccumulator::max_accel_mps2(self, v_mps, grade, lat_accel_mps2)
    }
}

/// Drives `plan` through a fresh copy of `fresh` (an accumulator nothing has stepped yet).
pub fn score(plan: &SpeedPlan, fresh: &EnergyAccumulator, options: StepOptions) -> SimResult {
    let mut accumulator = fresh.clone();
    plan.drive(options, &mut accumulator);
    accumulator.finish()
}

/// What one corner adds to the drive: the road as given against the same road without
/// that corner (same length, limits, stops and grades), both driven the same way.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CornerPenalty {
    /// Index into the road's `corners`.
    pub index: usize,
    pub at_m: f64,
    pub radius_m: f64,
    pub angle_deg: f64,
    /// The cornering speed v_t the plan used (given, or from the driver's envelope,
    /// capped by the speed limit).
    pub speed_mps: f64,
    /// Whether the driver slows for it (v_t below the limit there).
    pub slows: bool,
    /// k·v_t², the lateral acceleration over the arc.
    pub peak_lat_accel_mps2: f64,
    pub time_s: f64,
    pub dc_wh: f64,
    /// `dc_wh` per mile of the whole road, the unit of thesis Table 3-5.
    pub dc_wh_per_mi: f64,
}

const METERS_PER_MILE: f64 = 1609.344;

/// The time and energy penalty of every corner of `road`, in the road's corner order.
pub fn corner_penalties(
    road: &Road,
    driver: &Driver,
    fresh: &EnergyAccumulator,
    options: StepOptions,
) -> Result<Vec<CornerPenalty>, SynthError> {
    let with = plan(road, driver)?;
    let with_result = score(&with, fresh, options);
    let miles = road.length_m() / METERS_PER_MILE;
    let mut without_road = road.clone();
    let mut penalties = Vec::with_capacity(road.corners.len());
    for corner_plan in {
        let mut by_index = with.corners.clone();
        by_index.sort_by_key(|corner| corner.index);
        by_index
    } {
        let index = corner_plan.index;
        without_road.corners.clone_from(&road.corners);
        let corner = without_road.corners.remove(index);
        let without = plan(&without_road, driver)?;
        let without_result = score(&without, fresh, options);
        let dc_wh = with_result.dc_wh - without_result.dc_wh;
        penalties.push(CornerPenalty {
            index,
            at_m: corner.at_m,
            radius_m: corner.radius_m,
            angle_deg: corner.angle_deg,
            speed_mps: corner_plan.target_speed_mps,
            slows: corner_plan.slows,
            peak_lat_accel_mps2: corner_plan.curvature_per_m * corner_plan.target_speed_mps.powi(2),
            time_s: with.duration_s - without.duration_s,
            dc_wh,
            dc_wh_per_mi: if miles > 0.0 { dc_wh / miles } else { 0.0 },
        });
    }
    Ok(penalties)
}

/// One point of the distance horizon (thesis Figures 2-17, 2-18).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HorizonPoint {
    /// Straight road before and after the corner, each side.
    pub straight_m: f64,
    /// DC energy of the whole stretch with the corner.
    pub with_dc_wh: f64,
    /// The same stretch with the corner left out.
    pub without_dc_wh: f64,
    /// (with − without) / with: the corner's share of the stretch's energy.
    pub share: f64,
}

/// A single corner between two straights of `straight_m` each (measured from the ends of
/// its clothoids), driven from and to
/// `cruise_mps` (steady cruise, so only the corner itself and its speed dip differ):
/// the corner's share of the energy as the straights grow.
pub fn distance_horizon(
    cruise_mps: f64,
    corner: Corner,
    straights_m: &[f64],
    driver: &Driver,
    fresh: &EnergyAccumulator,
    options: StepOptions,
) -> Result<Vec<HorizonPoint>, SynthError> {
    let span_m = corner_span_m(&corner, driver, cruise_mps);
    let mut points = Vec::with_capacity(straights_m.len());
    for &straight_m in straights_m {
        let mut road = Road::uniform(2.0 * straight_m + span_m, cruise_mps, 0.0);
        road.start_speed_mps = cruise_mps;
        road.end_speed_mps = cruise_mps;
        let without_dc_wh = score(&plan(&road, driver)?, fresh, options).dc_wh;
        road.corners.push(Corner {
            at_m: straight_m + span_m / 2.0,
            ..corner
        });
        let with_dc_wh = score(&plan(&road, driver)?, fresh, options).dc_wh;
        points.push(HorizonPoint {
            straight_m,
            with_dc_wh,
            without_dc_wh,
            share: (with_dc_wh - without_dc_wh) / with_dc_wh,
        });
    }
    Ok(points)
}
