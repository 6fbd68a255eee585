//! Backward-facing vehicle model (MODEL.md §1): a speed trace in, energy out, with a
//! breakdown by cause. Pure physics: no I/O.

pub mod calibrate;
pub mod charging;
pub mod presets;
pub mod sim;
pub mod trace;
pub mod vehicle;

pub use charging::ChargingCurve;
pub use sim::{
    Breakdown, EnergyAccumulator, FuelResult, Infeasible, PowertrainError, SimResult, simulate,
    simulate_with_initial_soc,
};
pub use trace::{DriveTrace, TraceError};
pub use vehicle::{
    Battery, Combustion, Electric, Motor, Powertrain, Regen, RoadLoad, Vehicle, VehicleError,
    VehicleLoadError,
};
