//! Velocity synthesis: the stop-to-stop hill model and the 9- and 7-region corner models
//! (thesis §2.4, §3.5; MODEL.md §2). Pure functions: no I/O.
//!
//! A [`Road`] (segments, corners, stops) and a [`Driver`] give a [`SpeedPlan`] of
//! analytic constant-jerk pieces ([`plan()`]). The plan is either sampled into a
//! [`SynthTrace`] (a `powertrain::DriveTrace` plus distance, curvature and longitudinal
//! acceleration per sample) or stepped straight into a [`StepSink`] for fast scoring.

pub mod calibrate;
pub mod driver;
pub mod drivers;
pub mod plan;
pub mod road;
pub mod sample;
pub mod score;

use thiserror::Error;

pub use calibrate::{DriverFit, calibrate_driver};
pub use driver::{CornerModel, Driver};
pub use plan::{
    AccelEnvelope, CornerPlan, DriverOnly, Piece, SpeedPlan, State, corner_span_m, plan,
    plan_within,
};
pub use road::{Corner, Road, RoadSegment, Scenario};
pub use sample::{StepOptions, StepSink, SynthTrace};
pub use score::{CornerPenalty, HorizonPoint, corner_penalties, distance_horizon, score};

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SynthError {
    #[error("road: {field}: {problem}")]
    InvalidRoad { field: String, problem: String },
    #[error("driver: {field}: {problem}")]
    InvalidDriver {
        field: &'static str,
        problem: String,
    },
    #[error("recording: {field}: {problem}")]
    InvalidRecording { field: String, problem: String },
    #[error("recording: not enough to fit a driver: {problem}")]
    NotEnoughData { problem: String },
    #[error("scenario: {problem}")]
    InvalidScenario { problem: String },
    #[error("the speed plan did not settle (a bug: please report the road)")]
    PlanDidNotConverge,
}
