//! Vehicle parameters: the glider (mass, road load, cornering stiffness, accessories) and
//! either a battery-electric or a combustion powertrain. A serde type, loadable from JSON or
//! TOML; unknown fields are rejected and [`Vehicle::validate`] names the first bad field.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Gravitational acceleration used throughout (MODEL.md §1).
pub const GRAVITY_MPS2: f64 = 9.81;

/// A vehicle parameter that is out of range. `field` is the dotted path as written in the
/// JSON/TOML file, e.g. `powertrain.electric.battery.capacity_wh`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("vehicle field `{field}` = {value}: {problem}")]
pub struct VehicleError {
    pub field: String,
    pub value: f64,
    pub problem: &'static str,
}

/// Road-load coefficients from a coast-down test: F_RL = A + B·v + C·v².
/// A and B are charged as rolling resistance, C as aerodynamic drag (thesis eq. 3-4…3-7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadLoad {
    pub a_n: f64,
    pub b_n_per_mps: f64,
    pub c_n_per_mps2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Short name, e.g. `volt-2013`.
    pub name: String,
    /// Where the numbers come from (document, file, package version).
    pub source: String,
    /// Test mass m (used for grade and cornering forces).
    pub mass_kg: f64,
    /// m_i / m: rotating parts add apparent mass under acceleration.
    pub inertial_mass_factor: f64,
    pub road_load: RoadLoad,
    /// C_α, for the cornering rolling resistance m²·a_lat²/(2·C_α).
    pub cornering_stiffness_n_per_rad: f64,
    /// Always-on accessory load (HVAC, lights, controllers).
    pub accessory_w: f64,
    pub powertrain: Powertrain,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Powertrain {
    Electric(Electric),
    Combustion(Combustion),
}

/// Battery-electric powertrain of MODEL.md §1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Electric {
    pub wheel_radius_m: f64,
    /// Motor speed / wheel speed: ω_motor = v·G/r_w.
    pub gear_ratio: f64,
    pub regen: Regen,
    pub motor: Motor,
    pub battery: Battery,
    /// Wall-to-battery efficiency: AC = DC / charger_efficiency.
    pub charger_efficiency: f64,
    /// How fast the battery charges at a station (charging stops on routes); a vehicle
    /// given without one gets [`ChargingCurve::default`].
    #[serde(default)]
    pub charging: super::charging::ChargingCurve,
}

/// Regenerative braking: fraction of the (clipped) braking force the motor takes.
/// Limits are magnitudes (positive numbers); the model applies them as negative bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Regen {
    pub fraction: f64,
    /// No regen below this speed (friction brakes only).
    pub min_speed_mps: f64,
    pub max_force_n: f64,
    /// Limit at the wheel (not the motor shaft).
    pub max_wheel_torque_nm: f64,
    pub max_power_w: f64,
}

/// Motor loss map L = copper·(T/T_ref)² + iron·(ω/ω_ref) + windage·(ω/ω_ref)³ + constant,
/// i.e. k_c·T_ref², k_i·ω_ref, k_w·ω_ref³ and C of thesis table 3-4; and the torque envelope
/// (max_torque up to max_power/max_torque, then max_power/ω) used for the feasibility check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motor {
    pub copper_loss_w: f64,
    pub iron_loss_w: f64,
    pub windage_loss_w: f64,
    pub constant_loss_w: f64,
    pub ref_torque_nm: f64,
    pub ref_speed_radps: f64,
    /// Drag torque T_loss charged as T_loss·ω whenever the motor turns.
    pub drag_torque_nm: f64,
    pub max_torque_nm: f64,
    pub max_power_w: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Battery {
    pub open_circuit_v: f64,
    pub internal_resistance_ohm: f64,
    pub capacity_wh: f64,
    /// State of charge at the start of a drive, in (0, 1].
    pub initial_soc: f64,
}

/// Combustion powertrain with a Willans-line engine: while the car moves, fuel power =
/// engine output / marginal efficiency + friction power; while stopped, a fixed idle fuel
/// power. No regeneration: all braking goes to the friction brakes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Combustion {
    /// Wheel power / engine power in traction (gearbox and final drive).
    pub driveline_efficiency: f64,
    /// Slope of the Willans line: d(engine output)/d(fuel power).
    pub willans_efficiency: f64,
    /// Intercept of the Willans line: fuel power burnt to overcome engine friction.
    pub friction_fuel_w: f64,
    /// Fuel power while the car is stopped (engine idling, accessories included).
    pub idle_fuel_w: f64,
    /// Rated engine power; a step that needs more cannot be followed.
    pub max_power_w: f64,
    /// Lower heating value per litre of fuel.
    pub fuel_energy_wh_per_l: f64,
    /// Tailpipe CO2 per litre burnt.
    pub co2_g_per_l: f64,
}

impl Vehicle {
    /// Inertial mass m_i = m · factor.
    pub fn inertial_mass_kg(&self) -> f64 {
        self.mass_kg * self.inertial_mass_factor
    }

    pub fn is_electric(&self) -> bool {
        matches!(self.powertrain, Powertrain::Electric(_))
    }

    /// Reads a vehicle from JSON text and validates it.
    pub fn from_json(text: &str) -> Result<Self, VehicleLoadError> {
        let vehicle: Vehicle =
            serde_json::from_str(text).map_err(|e| VehicleLoadError::Parse(e.to_string()))?;
        vehicle.validate()?;
        Ok(vehicle)
    }

    /// Reads a vehicle from TOML text and validates it.
    pub fn from_toml(text: &str) -> Result<Self, VehicleLoadError> {
        let vehicle: Vehicle =
            toml::from_str(text).map_err(|e| VehicleLoadError::Parse(e.to_string()))?;
        vehicle.validate()?;
        Ok(vehicle)
    }

    /// Checks every parameter; the error names the first bad field.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive(("", "mass_kg"), self.mass_kg)?;
        at_least(("", "inertial_mass_factor"), self.inertial_mass_factor, 1.0)?;
        non_negative(("", "road_load.a_n"), self.road_load.a_n)?;
        non_negative(("", "road_load.b_n_per_mps"), self.road_load.b_n_per_mps)?;
        non_negative(("", "road_load.c_n_per_mps2"), self.road_load.c_n_per_mps2)?;
        positive(
            ("", "cornering_stiffness_n_per_rad"),
            self.cornering_stiffness_n_per_rad,
        )?;
        non_negative(("", "accessory_w"), self.accessory_w)?;
        match &self.powertrain {
            Powertrain::Electric(e) => {
                let p = "powertrain.electric";
                positive((p, "wheel_radius_m"), e.wheel_radius_m)?;
                positive((p, "gear_ratio"), e.gear_ratio)?;
                efficiency((p, "charger_efficiency"), e.charger_efficiency)?;
                let r = &e.regen;
                unit_interval((p, "regen.fraction"), r.fraction)?;
                non_negative((p, "regen.min_speed_mps"), r.min_speed_mps)?;
                non_negative((p, "regen.max_force_n"), r.max_force_n)?;
                non_negative((p, "regen.max_wheel_torque_nm"), r.max_wheel_torque_nm)?;
                non_negative((p, "regen.max_power_w"), r.max_power_w)?;
                let m = &e.motor;
                non_negative((p, "motor.copper_loss_w"), m.copper_loss_w)?;
                non_negative((p, "motor.iron_loss_w"), m.iron_loss_w)?;
                non_negative((p, "motor.windage_loss_w"), m.windage_loss_w)?;
                non_negative((p, "motor.constant_loss_w"), m.constant_loss_w)?;
                positive((p, "motor.ref_torque_nm"), m.ref_torque_nm)?;
                positive((p, "motor.ref_speed_radps"), m.ref_speed_radps)?;
                non_negative((p, "motor.drag_torque_nm"), m.drag_torque_nm)?;
                positive((p, "motor.max_torque_nm"), m.max_torque_nm)?;
                positive((p, "motor.max_power_w"), m.max_power_w)?;
                let b = &e.battery;
                positive((p, "battery.open_circuit_v"), b.open_circuit_v)?;
                positive(
                    (p, "battery.internal_resistance_ohm"),
                    b.internal_resistance_ohm,
                )?;
                positive((p, "battery.capacity_wh"), b.capacity_wh)?;
                efficiency((p, "battery.initial_soc"), b.initial_soc)?;
                let c = &e.charging;
                positive((p, "charging.max_power_kw"), c.max_power_kw)?;
                within(
                    (p, "charging.max_power_kw"),
                    c.max_power_kw,
                    0.5,
                    1000.0,
                    "must be 0.5 to 1000 kW (a slow wall socket to the fastest DC charger)",
                )?;
                within(
                    (p, "charging.knee_soc"),
                    c.knee_soc,
                    0.05,
                    0.99,
                    "must be 0.05 to 0.99 (where the taper starts)",
                )?;
                positive((p, "charging.full_power_kw"), c.full_power_kw)?;
                within(
                    (p, "charging.full_power_kw"),
                    c.full_power_kw,
                    0.0,
                    c.max_power_kw,
                    "must be at most charging.max_power_kw",
                )?;
            }
            Powertrain::Combustion(c) => {
                let p = "powertrain.combustion";
                efficiency((p, "driveline_efficiency"), c.driveline_efficiency)?;
                efficiency((p, "willans_efficiency"), c.willans_efficiency)?;
                non_negative((p, "friction_fuel_w"), c.friction_fuel_w)?;
                non_negative((p, "idle_fuel_w"), c.idle_fuel_w)?;
                positive((p, "max_power_w"), c.max_power_w)?;
                positive((p, "fuel_energy_wh_per_l"), c.fuel_energy_wh_per_l)?;
                non_negative((p, "co2_g_per_l"), c.co2_g_per_l)?;
            }
        }
        self.validate_physical_ranges()
    }

    /// Ranges a real road vehicle falls in, wide enough for any of them (a microcar to a
    /// 60 t truck), narrow enough that a unit slip or an absurd value (mass 1e30, a
    /// 1 µW motor, a 1e-9 Wh battery) is refused with the reason, instead of taking the
    /// model where it answers nonsense.
    fn validate_physical_ranges(&self) -> Result<(), VehicleError> {
        within(
            ("", "mass_kg"),
            self.mass_kg,
            100.0,
            60_000.0,
            "must be 100 to 60 000 kg (a microcar to a 60 t truck)",
        )?;
        within(
            ("", "inertial_mass_factor"),
            self.inertial_mass_factor,
            1.0,
            1.5,
            "must be 1 to 1.5 (rotating parts add at most half the mass)",
        )?;
        within(
            ("", "road_load.a_n"),
            self.road_load.a_n,
            0.0,
            20_000.0,
            "must be at most 20 000 N (rolling resistance of a 60 t truck is ~4 kN)",
        )?;
        within(
            ("", "road_load.b_n_per_mps"),
            self.road_load.b_n_per_mps,
            0.0,
            2_000.0,
            "must be at most 2 000 N/(m/s)",
        )?;
        within(
            ("", "road_load.c_n_per_mps2"),
            self.road_load.c_n_per_mps2,
            0.0,
            20.0,
            "must be at most 20 N/(m/s)² (½·ρ·Cd·A of a truck is ~5)",
        )?;
        within(
            ("", "cornering_stiffness_n_per_rad"),
            self.cornering_stiffness_n_per_rad,
            1_000.0,
            10_000_000.0,
            "must be 1e3 to 1e7 N/rad",
        )?;
        within(
            ("", "accessory_w"),
            self.accessory_w,
            0.0,
            50_000.0,
            "must be at most 50 kW",
        )?;
        match &self.powertrain {
            Powertrain::Electric(e) => {
                let p = "powertrain.electric";
                within(
                    (p, "wheel_radius_m"),
                    e.wheel_radius_m,
                    0.15,
                    1.5,
                    "must be 0.15 to 1.5 m",
                )?;
                within(
                    (p, "gear_ratio"),
                    e.gear_ratio,
                    1.0,
                    40.0,
                    "must be 1 to 40",
                )?;
                within(
                    (p, "regen.min_speed_mps"),
                    e.regen.min_speed_mps,
                    0.0,
                    30.0,
                    "must be at most 30 m/s",
                )?;
                let m = &e.motor;
                within(
                    (p, "motor.max_power_w"),
                    m.max_power_w,
                    1_000.0,
                    2_000_000.0,
                    "must be 1 kW to 2 MW",
                )?;
                within(
                    (p, "motor.max_torque_nm"),
                    m.max_torque_nm,
                    10.0,
                    50_000.0,
                    "must be 10 to 50 000 N·m",
                )?;
                within(
                    (p, "motor.ref_speed_radps"),
                    m.ref_speed_radps,
                    10.0,
                    5_000.0,
                    "must be 10 to 5 000 rad/s",
                )?;
                within(
                    (p, "motor.ref_torque_nm"),
                    m.ref_torque_nm,
                    1.0,
                    50_000.0,
                    "must be 1 to 50 000 N·m",
                )?;
                for (name, value) in [
                    ("motor.copper_loss_w", m.copper_loss_w),
                    ("motor.iron_loss_w", m.iron_loss_w),
                    ("motor.windage_loss_w", m.windage_loss_w),
                    ("motor.constant_loss_w", m.constant_loss_w),
                ] {
                    within((p, name), value, 0.0, 200_000.0, "must be at most 200 kW")?;
                }
                power_to_mass((p, "motor.max_power_w"), m.max_power_w, self.mass_kg)?;
                let b = &e.battery;
                within(
                    (p, "battery.open_circuit_v"),
                    b.open_circuit_v,
                    12.0,
                    1_500.0,
                    "must be 12 to 1 500 V",
                )?;
                within(
                    (p, "battery.internal_resistance_ohm"),
                    b.internal_resistance_ohm,
                    0.0,
                    10.0,
                    "must be at most 10 Ω",
                )?;
                within(
                    (p, "battery.capacity_wh"),
                    b.capacity_wh,
                    500.0,
                    2_000_000.0,
                    "must be 0.5 kWh to 2 MWh",
                )?;
            }
            Powertrain::Combustion(c) => {
                let p = "powertrain.combustion";
                within(
                    (p, "max_power_w"),
                    c.max_power_w,
                    1_000.0,
                    2_000_000.0,
                    "must be 1 kW to 2 MW",
                )?;
                power_to_mass((p, "max_power_w"), c.max_power_w, self.mass_kg)?;
                within(
                    (p, "friction_fuel_w"),
                    c.friction_fuel_w,
                    0.0,
                    500_000.0,
                    "must be at most 500 kW",
                )?;
                within(
                    (p, "idle_fuel_w"),
                    c.idle_fuel_w,
                    0.0,
                    200_000.0,
                    "must be at most 200 kW",
                )?;
                within(
                    (p, "fuel_energy_wh_per_l"),
                    c.fuel_energy_wh_per_l,
                    1_000.0,
                    15_000.0,
                    "must be 1 000 to 15 000 Wh/l (gasoline ~8 900, diesel ~10 000)",
                )?;
                within(
                    (p, "co2_g_per_l"),
                    c.co2_g_per_l,
                    0.0,
                    5_000.0,
                    "must be at most 5 000 g/l (diesel ~2 650)",
                )?;
            }
        }
        Ok(())
    }
}

fn within(
    field: Field<'_>,
    value: f64,
    min: f64,
    max: f64,
    reason: &'static str,
) -> Result<(), VehicleError> {
    if !(min..=max).contains(&value) {
        return bad(field, value, reason);
    }
    Ok(())
}

/// At least 5 W per kg: less cannot keep a car at road speed up a modest grade (a
/// 60 t truck has ~7 W/kg, a small car 40 or more).
fn power_to_mass(field: Field<'_>, power_w: f64, mass_kg: f64) -> Result<(), VehicleError> {
    if power_w < 5.0 * mass_kg {
        return bad(
            field,
            power_w,
            "must be at least 5 W per kg of mass_kg to drive on a road",
        );
    }
    Ok(())
}

/// Why a vehicle file could not be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VehicleLoadError {
    #[error("cannot parse vehicle: {0}")]
    Parse(String),
    #[error(transparent)]
    Invalid(#[from] VehicleError),
}

/// A field as (prefix, name): the dotted path is only built for an error, so validating a
/// good vehicle allocates nothing (routing builds accumulators often).
type Field<'a> = (&'a str, &'a str);

#[cold]
fn bad((prefix, name): Field<'_>, value: f64, problem: &'static str) -> Result<(), VehicleError> {
    let field = if prefix.is_empty() {
        name.to_owned()
    } else {
        format!("{prefix}.{name}")
    };
    Err(VehicleError {
        field,
        value,
        problem,
    })
}

fn positive(field: Field<'_>, value: f64) -> Result<(), VehicleError> {
    if !value.is_finite() {
        return bad(field, value, "must be finite");
    }
    if value <= 0.0 {
        return bad(field, value, "must be positive");
    }
    Ok(())
}

fn non_negative(field: Field<'_>, value: f64) -> Result<(), VehicleError> {
    if !value.is_finite() {
        return bad(field, value, "must be finite");
    }
    if value < 0.0 {
        return bad(field, value, "must not be negative");
    }
    Ok(())
}

fn at_least(field: Field<'_>, value: f64, min: f64) -> Result<(), VehicleError> {
    if !value.is_finite() || value < min {
        return bad(field, value, "must be finite and at least 1");
    }
    Ok(())
}

/// An efficiency or share in (0, 1].
fn efficiency(field: Field<'_>, value: f64) -> Result<(), VehicleError> {
    if !(value > 0.0 && value <= 1.0) {
        return bad(field, value, "must be in (0, 1]");
    }
    Ok(())
}

/// A fraction in [0, 1] (zero allowed: e.g. a car without regen).
fn unit_interval(field: Field<'_>, value: f64) -> Result<(), VehicleError> {
    if !(0.0..=1.0).contains(&value) {
        return bad(field, value, "must be in [0, 1]");
    }
    Ok(())
}
