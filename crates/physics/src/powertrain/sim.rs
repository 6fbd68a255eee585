//! The backward-facing model of MODEL.md §1, one time step at a time.
//!
//! There is ONE implementation of the physics: [`EnergyAccumulator::step`]. [`simulate`]
//! feeds it a [`DriveTrace`]; synthesis and routing feed it directly, without building a
//! trace. The accumulator allocates nothing and does no I/O.
//!
//! # Energy accounting (the breakdown)
//!
//! Per step, with mid-step speed v, the wheel force F splits into inertia m_i·a, rolling
//! A + B·v, aerodynamic C·v², grade m·g·sin θ and cornering m²·a_lat²/(2·C_α); the wheel power
//! is P_w = F·v. In braking (F < 0) the motor takes F_regen (≤ 0) and the friction brakes take
//! the rest, dissipating −(F − F_regen)·v ≥ 0. The terms, each Σ(power)·dt:
//!
//! - `aerodynamic`, `rolling`, `cornering`: work against those forces over the whole drive,
//!   whether the battery paid for it or the car's kinetic energy did (coasting);
//! - `grade_up` (≥ 0) and `grade_down` (≤ 0, potential energy given back): grade work;
//! - `inertia` = net change of kinetic energy + the braking energy the motor took back at the
//!   wheel (Σ −F_regen·v·dt). Together with `friction_braking` it is the kinetic energy that
//!   was bought and later braked away (plus what is still in motion at the end);
//! - `regen_recovered` (≤ 0) = −(braking energy the motor took back at the wheel);
//! - `friction_braking` (≥ 0): heat in the friction brakes;
//! - `motor_loss`: electrical power minus the wheel-side mechanical power, i.e. drag torque,
//!   the loss map and, in regen steps where P_elec is capped at 0, the part of the braking
//!   energy the motor could not return. For a combustion car: fuel power minus wheel power
//!   minus accessories (engine, driveline and idle losses);
//! - `accessories`: P_acc·dt;
//! - `battery_loss`: I²·R_int·dt.
//!
//! Identity: the terms sum to the energy drawn from the vehicle's store, [`SimResult::source_wh`]:
//! for a battery-electric car that is the energy drawn from the cells, V_oc·∫I·dt =
//! `dc_wh + battery_loss` (the quadratic of step 7 gives V_oc·I = P_batt + I²R exactly); so
//! all terms except `battery_loss` sum to `dc_wh`, the battery-terminal energy of MODEL.md
//! step 8. For a combustion car the terms sum to the fuel energy.

use serde::Serialize;
use thiserror::Error;

use super::trace::{DriveTrace, TraceError};
use super::vehicle::{GRAVITY_MPS2, Powertrain, Vehicle, VehicleError};

const METERS_PER_MILE: f64 = 1609.344;
const J_PER_WH: f64 = 3600.0;
/// The slowest a climb is driven at by [`EnergyAccumulator::max_steady_speed_mps`]
/// (a walking pace).
pub const MIN_CLIMB_SPEED_MPS: f64 = 1.0;
/// Halvings of the speed interval in [`EnergyAccumulator::max_steady_speed_mps`]: 40 give
/// well under a millimetre per second.
const CLIMB_BISECTIONS: usize = 40;
/// How many infeasible step indices a result keeps (the count is always exact).
pub const MAX_INFEASIBLE_INDICES: usize = 16;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum PowertrainError {
    #[error("invalid trace: {0}")]
    Trace(#[from] TraceError),
    #[error("invalid vehicle: {0}")]
    Vehicle(#[from] VehicleError),
    #[error("initial SOC {0} is outside (0, 1]")]
    InitialSoc(f64),
}

/// Energy by cause, in Wh. See the module documentation for the exact accounting.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Breakdown {
    pub aerodynamic_wh: f64,
    pub rolling_wh: f64,
    pub grade_up_wh: f64,
    pub grade_down_wh: f64,
    pub cornering_wh: f64,
    pub inertia_wh: f64,
    pub motor_loss_wh: f64,
    pub battery_loss_wh: f64,
    pub accessories_wh: f64,
    pub regen_recovered_wh: f64,
    pub friction_braking_wh: f64,
}

impl Breakdown {
    /// Sum of all terms: the energy drawn from the store ([`SimResult::source_wh`]).
    pub fn total_wh(&self) -> f64 {
        self.aerodynamic_wh
            + self.rolling_wh
            + self.grade_up_wh
            + self.grade_down_wh
            + self.cornering_wh
            + self.inertia_wh
            + self.motor_loss_wh
            + self.battery_loss_wh
            + self.accessories_wh
            + self.regen_recovered_wh
            + self.friction_braking_wh
    }
}

/// Fuel use of a combustion car.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FuelResult {
    pub litres: f64,
    pub co2_g: f64,
    /// 0 when the drive covers no distance.
    pub l_per_100km: f64,
    /// Chemical energy of the fuel burnt.
    pub energy_wh: f64,
}

/// Steps the vehicle cannot follow (torque or power beyond its envelope, or more power than
/// the battery can deliver). Step i runs from sample i−1 to sample i; `first_indices` holds
/// the first [`MAX_INFEASIBLE_INDICES`] values of i.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Infeasible {
    pub count: u64,
    pub first_indices: Vec<usize>,
}

/// The outcome of a simulation. Per-distance figures are 0 when the distance is 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimResult {
    pub distance_m: f64,
    pub duration_s: f64,
    /// Battery-terminal energy Σ P_batt·dt (0 for a combustion car).
    pub dc_wh: f64,
    /// Wall energy: dc_wh / charger efficiency (0 for a combustion car).
    pub ac_wh: f64,
    pub dc_wh_per_mi: f64,
    pub ac_wh_per_mi: f64,
    pub dc_wh_per_km: f64,
    pub ac_wh_per_km: f64,
    /// Energy drawn from the on-board store: the cells (dc_wh + I²R) or the fuel. Equals
    /// `breakdown.total_wh()`.
    pub source_wh: f64,
    /// Signed wheel energy Σ F·v·dt (kinetic change + road load + grade work).
    pub wheel_wh: f64,
    /// Energy absorbed at the wheels while braking, Σ −F·v·dt over steps with F < 0.
    pub braking_wh: f64,
    /// Electrical energy regen put back into the battery, Σ −min(P_elec, 0)·dt.
    pub regen_to_battery_wh: f64,
    /// State of charge at the end (None for a combustion car). Can fall below 0 on a drive
    /// longer than the battery allows; the model does not stop there.
    pub final_soc: Option<f64>,
    /// Largest battery discharge current (None for a combustion car).
    pub peak_current_a: Option<f64>,
    pub fuel: Option<FuelResult>,
    pub infeasible: Infeasible,
    pub breakdown: Breakdown,
}

/// Per-step constants derived from a [`Vehicle`] once, so the hot loop only multiplies.
#[derive(Debug, Clone, Copy)]
struct Glider {
    mass_kg: f64,
    inertial_mass_kg: f64,
    a_n: f64,
    b_n_per_mps: f64,
    c_n_per_mps2: f64,
    /// m²/(2·C_α): cornering force = this · a_lat².
    cornering_coeff: f64,
    accessory_w: f64,
}

#[derive(Debug, Clone, Copy)]
struct ElectricModel {
    /// G / r_w: ω = v · this.
    omega_per_mps: f64,
    /// r_w / G: T = F · this.
    torque_per_n: f64,
    regen_fraction: f64,
    regen_min_speed_mps: f64,
    /// Most negative regen force allowed by force and wheel-torque limits (≤ 0).
    regen_force_floor_n: f64,
    regen_max_power_w: f64,
    copper_w: f64,
    inv_ref_torque: f64,
    iron_w: f64,
    windage_w: f64,
    inv_ref_speed: f64,
    constant_w: f64,
    drag_torque_nm: f64,
    max_torque_nm: f64,
    max_power_w: f64,
    open_circuit_v: f64,
    resistance_ohm: f64,
    capacity_j: f64,
    charger_efficiency: f64,
}

#[derive(Debug, Clone, Copy)]
struct CombustionModel {
    inv_driveline_efficiency: f64,
    inv_willans_efficiency: f64,
    friction_fuel_w: f64,
    idle_fuel_w: f64,
    max_power_w: f64,
    fuel_energy_j_per_l: f64,
    co2_g_per_l: f64,
}

#[derive(Debug, Clone, Copy)]
enum Model {
    Electric(ElectricModel),
    Combustion(CombustionModel),
}

/// Running sums, in joules (W·s).
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    aero_j: f64,
    rolling_j: f64,
    grade_up_j: f64,
    grade_down_j: f64,
    cornering_j: f64,
    kinetic_j: f64,
    motor_loss_j: f64,
    battery_loss_j: f64,
    accessories_j: f64,
    regen_wheel_j: f64,
    friction_j: f64,
    wheel_j: f64,
    braking_j: f64,
    regen_battery_j: f64,
    /// Battery-terminal energy (BEV) or fuel energy (ICE).
    store_j: f64,
}

/// Streaming simulation: feed steps with [`step`](Self::step), read the result with
/// [`finish`](Self::finish). No allocation until `finish`.
#[derive(Debug, Clone)]
pub struct EnergyAccumulator {
    glider: Glider,
    model: Model,
    sums: Sums,
    distance_m: f64,
    duration_s: f64,
    soc: f64,
    peak_current_a: f64,
    steps: usize,
    infeasible_count: u64,
    infeasible_len: usize,
    infeasible_first: [usize; MAX_INFEASIBLE_INDICES],
}

impl EnergyAccumulator {
    /// A fresh accumulator for a validated vehicle.
    pub fn new(vehicle: &Vehicle) -> Result<Self, PowertrainError> {
        vehicle.validate()?;
        Ok(Self::new_unchecked(vehicle))
    }

    /// As [`new`](Self::new) with the battery's initial state of charge replaced.
    pub fn with_initial_soc(vehicle: &Vehicle, initial_soc: f64) -> Result<Self, PowertrainError> {
        if !(initial_soc > 0.0 && initial_soc <= 1.0) {
            return Err(PowertrainError::InitialSoc(initial_soc));
        }
        let mut acc = Self::new(vehicle)?;
        if matches!(acc.model, Model::Electric(_)) {
            acc.soc = initial_soc;
        }
        Ok(acc)
    }

    fn new_unchecked(vehicle: &Vehicle) -> Self {
        let glider = Glider {
            mass_kg: vehicle.mass_kg,
            inertial_mass_kg: vehicle.inertial_mass_kg(),
            a_n: vehicle.road_load.a_n,
            b_n_per_mps: vehicle.road_load.b_n_per_mps,
            c_n_per_mps2: vehicle.road_load.c_n_per_mps2,
            cornering_coeff: vehicle.mass_kg * vehicle.mass_kg
                / (2.0 * vehicle.cornering_stiffness_n_per_rad),
            accessory_w: vehicle.accessory_w,
        };
        let (model, soc) = match &vehicle.powertrain {
            Powertrain::Electric(e) => (
                Model::Electric(ElectricModel {
                    omega_per_mps: e.gear_ratio / e.wheel_radius_m,
                    torque_per_n: e.wheel_radius_m / e.gear_ratio,
                    regen_fraction: e.regen.fraction,
                    regen_min_speed_mps: e.regen.min_speed_mps,
                    regen_force_floor_n: -(e
                        .regen
                        .max_force_n
                        .min(e.regen.max_wheel_torque_nm / e.wheel_radius_m)),
                    regen_max_power_w: e.regen.max_power_w,
                    copper_w: e.motor.copper_loss_w,
                    inv_ref_torque: 1.0 / e.motor.ref_torque_nm,
                    iron_w: e.motor.iron_loss_w,
                    windage_w: e.motor.windage_loss_w,
                    inv_ref_speed: 1.0 / e.motor.ref_speed_radps,
                    constant_w: e.motor.constant_loss_w,
                    drag_torque_nm: e.motor.drag_torque_nm,
                    max_torque_nm: e.motor.max_torque_nm,
                    max_power_w: e.motor.max_power_w,
                    open_circuit_v: e.battery.open_circuit_v,
                    resistance_ohm: e.battery.internal_resistance_ohm,
                    capacity_j: e.battery.capacity_wh * J_PER_WH,
                    charger_efficiency: e.charger_efficiency,
                }),
                e.battery.initial_soc,
            ),
            Powertrain::Combustion(c) => (
                Model::Combustion(CombustionModel {
                    inv_driveline_efficiency: 1.0 / c.driveline_efficiency,
                    inv_willans_efficiency: 1.0 / c.willans_efficiency,
                    friction_fuel_w: c.friction_fuel_w,
                    idle_fuel_w: c.idle_fuel_w,
                    max_power_w: c.max_power_w,
                    fuel_energy_j_per_l: c.fuel_energy_wh_per_l * J_PER_WH,
                    co2_g_per_l: c.co2_g_per_l,
                }),
                f64::NAN,
            ),
        };
        Self {
            glider,
            model,
            sums: Sums::default(),
            distance_m: 0.0,
            duration_s: 0.0,
            soc,
            peak_current_a: 0.0,
            steps: 0,
            infeasible_count: 0,
            infeasible_len: 0,
            infeasible_first: [0; MAX_INFEASIBLE_INDICES],
        }
    }

    /// Number of steps fed so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Distance covered so far.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// Highest steady speed, at most `ceiling_mps`, at which the powertrain can hold
    /// `grade`: the road load plus the grade force within what it can pull at that speed
    /// (the motor's torque envelope at the wheel; the engine's power, less accessories,
    /// through the driveline). Cornering is left out. Never below
    /// [`MIN_CLIMB_SPEED_MPS`] (or `ceiling_mps` when that is lower): a climb the car
    /// cannot make at a walking pace is driven at it, and counted as infeasible.
    pub fn max_steady_speed_mps(&self, grade: f64, ceiling_mps: f64) -> f64 {
        let ceiling_mps = if ceiling_mps.is_finite() {
            ceiling_mps.max(0.0)
        } else {
            0.0
        };
        let holds = |v: f64| self.road_force_n(v, grade) <= self.max_tractive_force_n(v);
        if ceiling_mps == 0.0 || holds(ceiling_mps) {
            return ceiling_mps;
        }
        let floor = MIN_CLIMB_SPEED_MPS.min(ceiling_mps);
        if !holds(floor) {
            return floor;
        }
        // Road load grows with speed and the pull does not: one crossing, bisected.
        let (mut lo, mut hi) = (floor, ceiling_mps);
        for _ in 0..CLIMB_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if holds(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Most acceleration the powertrain gives at `v_mps` on `grade` while cornering at
    /// `lat_accel_mps2`: what its envelope pulls beyond road load, grade and the
    /// cornering drag (step 2's terms), over the inertial mass. Negative where it cannot
    /// even hold the speed.
    pub fn max_accel_mps2(&self, v_mps: f64, grade: f64, lat_accel_mps2: f64) -> f64 {
        let cornering_n = self.glider.cornering_coeff * lat_accel_mps2 * lat_accel_mps2;
        (self.max_tractive_force_n(v_mps) - self.road_force_n(v_mps, grade) - cornering_n)
            / self.glider.inertial_mass_kg
    }

    /// Wheel force to hold `v_mps` on `grade`: road load and grade (step 2 without
    /// inertia and cornering).
    fn road_force_n(&self, v_mps: f64, grade: f64) -> f64 {
        let g = &self.glider;
        g.a_n
            + g.b_n_per_mps * v_mps
            + g.c_n_per_mps2 * v_mps * v_mps
            + g.mass_kg * GRAVITY_MPS2 * grade / (1.0 + grade * grade).sqrt()
    }

    /// Most wheel force the powertrain gives at `v_mps` (step 9's envelope).
    fn max_tractive_force_n(&self, v_mps: f64) -> f64 {
        match &self.model {
            Model::Electric(e) => {
                let omega = v_mps * e.omega_per_mps;
                let torque_nm = if omega * e.max_torque_nm <= e.max_power_w {
                    e.max_torque_nm
                } else {
                    e.max_power_w / omega
                };
                torque_nm / e.torque_per_n
            }
            Model::Combustion(c) => {
                let wheel_w =
                    (c.max_power_w - self.glider.accessory_w).max(0.0) / c.inv_driveline_efficiency;
                wheel_w / v_mps.max(1e-6)
            }
        }
    }

    /// Steps so far that asked more torque or power than the powertrain has (see
    /// [`Infeasible`]): a running count, without [`finish`](Self::finish).
    pub fn infeasible_steps(&self) -> u64 {
        self.infeasible_count
    }

    /// Energy taken from the store so far, as [`SimResult::dc_wh`] (battery terminals)
    /// or the fuel's energy counts it: a running figure for a state-of-charge trace
    /// without [`finish`](Self::finish)'s allocation.
    pub fn store_wh(&self) -> f64 {
        self.sums.store_j / J_PER_WH
    }

    /// One step of MODEL.md §1 from speed `v_prev_mps` to `v_mps` over `dt_s` seconds.
    /// `grade` (rise/run) and `lat_accel_mps2` are the step's values (averaged over the step
    /// by the caller, as [`simulate`] does). The caller guarantees dt_s > 0 and finite,
    /// non-negative speeds (as [`DriveTrace::validate`] does); nothing here panics either
    /// way, but garbage in gives garbage out.
    #[inline]
    pub fn step(
        &mut self,
        dt_s: f64,
        v_prev_mps: f64,
        v_mps: f64,
        grade: f64,
        lat_accel_mps2: f64,
    ) {
        self.steps += 1;
        let g = &self.glider;
        // 1. mid-step discretization.
        let v = 0.5 * (v_mps + v_prev_mps);
        let a = (v_mps - v_prev_mps) / dt_s;
        self.distance_m += v * dt_s;
        self.duration_s += dt_s;

        // 2. wheel force by cause. sin(atan(x)) = x/√(1+x²).
        let moving = v > 0.0;
        let f_inertia = g.inertial_mass_kg * a;
        let (f_rolling, f_aero, f_corner) = if moving {
            (
                g.a_n + g.b_n_per_mps * v,
                g.c_n_per_mps2 * v * v,
                g.cornering_coeff * lat_accel_mps2 * lat_accel_mps2,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        let f_grade = if grade == 0.0 {
            0.0
        } else {
            g.mass_kg * GRAVITY_MPS2 * grade / (1.0 + grade * grade).sqrt()
        };
        let force_n = f_inertia + f_rolling + f_aero + f_grade + f_corner;
        let wheel_w = force_n * v;

        let s = &mut self.sums;
        s.kinetic_j += f_inertia * v * dt_s;
        s.rolling_j += f_rolling * v * dt_s;
        s.aero_j += f_aero * v * dt_s;
        s.cornering_j += f_corner * v * dt_s;
        let grade_j = f_grade * v * dt_s;
        if grade_j >= 0.0 {
            s.grade_up_j += grade_j;
        } else {
            s.grade_down_j += grade_j;
        }
        s.wheel_j += wheel_w * dt_s;
        s.accessories_j += g.accessory_w * dt_s;
        let accessory_w = g.accessory_w;

        let feasible = match &self.model {
            Model::Electric(e) => {
                // 3.–4. traction or braking; regen clipped first, then the fraction.
                let omega = v * e.omega_per_mps;
                let braking = force_n < 0.0;
                // Regen is active only when braking at or above its minimum speed; below
                // it the friction brakes take everything and the motor just spins along.
                let regen_active = braking && v >= e.regen_min_speed_mps;
                let (torque_nm, motor_wheel_w) = if !braking {
                    (force_n * e.torque_per_n, wheel_w)
                } else {
                    s.braking_j -= wheel_w * dt_s;
                    let f_regen = if !regen_active {
                        0.0
                    } else {
                        let floor = e.regen_force_floor_n.max(-e.regen_max_power_w / v);
                        e.regen_fraction * force_n.max(floor)
                    };
                    let regen_w = f_regen * v;
                    s.regen_wheel_j -= regen_w * dt_s;
                    s.friction_j -= (wheel_w - regen_w) * dt_s;
                    (f_regen * e.torque_per_n, regen_w)
                };
                // 5.–6. drag torque and loss map (L = constant only at standstill).
                let mut p_mech_w = motor_wheel_w;
                let loss_w = if omega > 0.0 {
                    p_mech_w += e.drag_torque_nm * omega;
                    let t = torque_nm * e.inv_ref_torque;
                    let w = omega * e.inv_ref_speed;
                    e.copper_w * t * t + e.iron_w * w + e.windage_w * w * w * w + e.constant_w
                } else {
                    e.constant_w
                };
                let mut p_elec_w = p_mech_w + loss_w;
                if regen_active && p_elec_w > 0.0 {
                    p_elec_w = 0.0; // regen never draws power
                }
                if p_elec_w < 0.0 {
                    s.regen_battery_j -= p_elec_w * dt_s;
                }
                s.motor_loss_j += (p_elec_w - motor_wheel_w) * dt_s;
                // 7. battery current from P = V_oc·I − R·I², written without cancellation.
                let p_batt_w = p_elec_w + accessory_w;
                let disc = e.open_circuit_v * e.open_circuit_v - 4.0 * e.resistance_ohm * p_batt_w;
                let deliverable = disc >= 0.0;
                let current_a = 2.0 * p_batt_w / (e.open_circuit_v + disc.max(0.0).sqrt());
                s.battery_loss_j += current_a * current_a * e.resistance_ohm * dt_s;
                if current_a > self.peak_current_a {
                    self.peak_current_a = current_a;
                }
                s.store_j += p_batt_w * dt_s;
                self.soc -= p_batt_w * dt_s / e.capacity_j;
                // 9. torque envelope: max torque up to the corner speed, then constant power.
                let torque_limit_nm = if omega * e.max_torque_nm <= e.max_power_w {
                    e.max_torque_nm
                } else {
                    e.max_power_w / omega
                };
                deliverable && torque_nm <= torque_limit_nm
            }
            Model::Combustion(c) => {
                // Willans line. No regen: friction brakes absorb every braking step.
                let engine_w = if force_n >= 0.0 {
                    wheel_w * c.inv_driveline_efficiency + accessory_w
                } else {
                    s.braking_j -= wheel_w * dt_s;
                    s.friction_j -= wheel_w * dt_s;
                    accessory_w
                };
                let fuel_w = if moving {
                    engine_w * c.inv_willans_efficiency + c.friction_fuel_w
                } else {
                    c.idle_fuel_w
                };
                s.motor_loss_j += (fuel_w - wheel_w.max(0.0) - accessory_w) * dt_s;
                s.store_j += fuel_w * dt_s;
                engine_w <= c.max_power_w
            }
        };
        if !feasible {
            self.record_infeasible();
        }
    }

    #[cold]
    fn record_infeasible(&mut self) {
        self.infeasible_count += 1;
        if self.infeasible_len < MAX_INFEASIBLE_INDICES {
            self.infeasible_first[self.infeasible_len] = self.steps;
            self.infeasible_len += 1;
        }
    }

    /// The result so far (the accumulator can keep going afterwards).
    pub fn finish(&self) -> SimResult {
        let s = &self.sums;
        let wh = |j: f64| j / J_PER_WH;
        let per_mi = |e_wh: f64| {
            if self.distance_m > 0.0 {
                e_wh / (self.distance_m / METERS_PER_MILE)
            } else {
                0.0
            }
        };
        let per_km = |e_wh: f64| {
            if self.distance_m > 0.0 {
                e_wh / (self.distance_m / 1000.0)
            } else {
                0.0
            }
        };
        let breakdown = Breakdown {
            aerodynamic_wh: wh(s.aero_j),
            rolling_wh: wh(s.rolling_j),
            grade_up_wh: wh(s.grade_up_j),
            grade_down_wh: wh(s.grade_down_j),
            cornering_wh: wh(s.cornering_j),
            inertia_wh: wh(s.kinetic_j + s.regen_wheel_j),
            motor_loss_wh: wh(s.motor_loss_j),
            battery_loss_wh: wh(s.battery_loss_j),
            accessories_wh: wh(s.accessories_j),
            regen_recovered_wh: -wh(s.regen_wheel_j),
            friction_braking_wh: wh(s.friction_j),
        };
        let (dc_wh, ac_wh, final_soc, peak_current_a, fuel) = match &self.model {
            Model::Electric(e) => {
                let dc = wh(s.store_j);
                (
                    dc,
                    dc / e.charger_efficiency,
                    Some(self.soc),
                    Some(self.peak_current_a),
                    None,
                )
            }
            Model::Combustion(c) => {
                let litres = s.store_j / c.fuel_energy_j_per_l;
                let l_per_100km = if self.distance_m > 0.0 {
                    litres / (self.distance_m / 100_000.0)
                } else {
                    0.0
                };
                let fuel = FuelResult {
                    litres,
                    co2_g: litres * c.co2_g_per_l,
                    l_per_100km,
                    energy_wh: wh(s.store_j),
                };
                (0.0, 0.0, None, None, Some(fuel))
            }
        };
        SimResult {
            distance_m: self.distance_m,
            duration_s: self.duration_s,
            dc_wh,
            ac_wh,
            dc_wh_per_mi: per_mi(dc_wh),
            ac_wh_per_mi: per_mi(ac_wh),
            dc_wh_per_km: per_km(dc_wh),
            ac_wh_per_km: per_km(ac_wh),
            source_wh: wh(s.store_j + s.battery_loss_j),
            wheel_wh: wh(s.wheel_j),
            braking_wh: wh(s.braking_j),
            regen_to_battery_wh: wh(s.regen_battery_j),
            final_soc,
            peak_current_a,
            fuel,
            infeasible: Infeasible {
                count: self.infeasible_count,
                first_indices: self.infeasible_first[..self.infeasible_len].to_vec(),
            },
            breakdown,
        }
    }
}

/// Simulates a whole trace with the vehicle's own initial state of charge.
pub fn simulate(vehicle: &Vehicle, trace: &DriveTrace) -> Result<SimResult, PowertrainError> {
    let acc = EnergyAccumulator::new(vehicle)?;
    run(acc, trace)
}

/// As [`simulate`], starting from `initial_soc` instead of the vehicle's.
pub fn simulate_with_initial_soc(
    vehicle: &Vehicle,
    trace: &DriveTrace,
    initial_soc: f64,
) -> Result<SimResult, PowertrainError> {
    let acc = EnergyAccumulator::with_initial_soc(vehicle, initial_soc)?;
    run(acc, trace)
}

fn run(mut acc: EnergyAccumulator, trace: &DriveTrace) -> Result<SimResult, PowertrainError> {
    trace.validate()?;
    feed(&mut acc, trace);
    Ok(acc.finish())
}

/// Feeds every step of a validated trace; grade and lateral acceleration are averaged over
/// each step like the speed (MODEL.md step 1).
fn feed(acc: &mut EnergyAccumulator, trace: &DriveTrace) {
    let t = &trace.time_s;
    let v = &trace.speed_mps;
    let n = t.len().min(v.len());
    let has_grade = trace.grade.len() == n;
    let has_lat = trace.lat_accel_mps2.len() == n;
    for i in 1..n {
        let grade = if has_grade {
            0.5 * (trace.grade[i] + trace.grade[i - 1])
        } else {
            0.0
        };
        let lat = if has_lat {
            0.5 * (trace.lat_accel_mps2[i] + trace.lat_accel_mps2[i - 1])
        } else {
            0.0
        };
        acc.step(t[i] - t[i - 1], v[i - 1], v[i], grade, lat);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertrain::presets;

    fn accumulator(name: &str) -> EnergyAccumulator {
        EnergyAccumulator::new(&presets::get(name).expect("preset")).expect("valid")
    }

    #[test]
    fn a_climb_caps_the_steady_speed_where_the_pull_runs_out() {
        let volt = accumulator("volt-2013");
        // Level and gentle climbs: any town or highway speed holds.
        assert_eq!(volt.max_steady_speed_mps(0.0, 40.0), 40.0);
        assert_eq!(volt.max_steady_speed_mps(0.08, 25.0), 25.0);
        // 111 kW at the wheel: on 30 % (about 5 kN of grade force) the Volt tops out near
        // 20 m/s, where road load and grade take all its power.
        let v = volt.max_steady_speed_mps(0.30, 40.0);
        assert!(v > 15.0 && v < 25.0, "{v}");
        let pull = volt.max_tractive_force_n(v);
        assert!((volt.road_force_n(v, 0.30) - pull).abs() < 1.0, "{v}");
        // Past its torque (370 N·m, about 7.9 kN at the wheel) it cannot climb at all.
        assert_eq!(volt.max_steady_speed_mps(0.60, 40.0), MIN_CLIMB_SPEED_MPS);
        // The cap never rises above the ceiling, and a standstill stays one.
        assert_eq!(volt.max_steady_speed_mps(0.30, 5.0), 5.0);
        assert_eq!(volt.max_steady_speed_mps(0.30, 0.0), 0.0);
        assert_eq!(volt.max_steady_speed_mps(0.30, f64::NAN), 0.0);
        // A combustion car is bounded by its engine's power.
        let fusion = accumulator("fusion-2012");
        let v = fusion.max_steady_speed_mps(0.25, 50.0);
        assert!(v < 50.0 && v > 10.0, "{v}");
    }
}
