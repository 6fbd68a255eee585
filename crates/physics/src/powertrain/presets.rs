//! Every built-in vehicle, in one place.
//!
//! Besides `volt-2013` (MODEL.md §1), the presets come from the vehicle files of the PyPI
//! package `fastsim` 2.1.5 (NREL, Apache-2.0), converted to this model's parameters by
//! `tools/fastsim_presets.py` (which documents each conversion). FASTSim has no coast-down
//! B term, no gear ratio, tyre cornering stiffness or battery circuit; where a number is not
//! FASTSim's, its doc comment says where it comes from.

use super::charging::ChargingCurve;
use super::vehicle::{Battery, Combustion, Electric, Motor, Powertrain, Regen, RoadLoad, Vehicle};

/// The vehicle used when a request, job or command names none (the thesis's car).
pub const DEFAULT_VEHICLE: &str = "volt-2013";

const NAMES: &[&str] = &[
    DEFAULT_VEHICLE,
    "bolt-2017",
    "leaf-2016",
    "model3-2022",
    "fusion-2012",
];

/// Names of the built-in vehicles.
pub fn names() -> &'static [&'static str] {
    NAMES
}

/// A built-in vehicle by name.
pub fn get(name: &str) -> Option<Vehicle> {
    match name {
        "volt-2013" => Some(volt_2013()),
        "bolt-2017" => Some(bolt_2017()),
        "leaf-2016" => Some(leaf_2016()),
        "model3-2022" => Some(model3_2022()),
        "fusion-2012" => Some(fusion_2012()),
        _ => None,
    }
}

/// 2013 Chevrolet Volt in charge-depleting mode, exactly MODEL.md §1: thesis tables
/// 3-1…3-4, except k_w·ω_ref³ = 175 W (the table's 450 W, recalibrated to the
/// dynamometer figures of table 2-1).
fn volt_2013() -> Vehicle {
    Vehicle {
        name: "volt-2013".into(),
        source: "MODEL.md §1: thesis tables 3-1..3-4 (2013 Chevrolet Volt, ANL D3 \
                 dynamometer database), k_w*w_ref^3 = 175 W calibrated (table: 450 W)"
            .into(),
        mass_kg: 1814.0,
        inertial_mass_factor: 1.04,
        road_load: RoadLoad {
            a_n: 116.6,
            b_n_per_mps: 2.87,
            c_n_per_mps2: 0.330,
        },
        cornering_stiffness_n_per_rad: 63_000.0,
        accessory_w: 750.0,
        powertrain: Powertrain::Electric(Electric {
            wheel_radius_m: 0.355,
            gear_ratio: 7.8,
            regen: Regen {
                fraction: 0.88,
                min_speed_mps: 2.0,
                max_force_n: 2170.0,
                max_wheel_torque_nm: 770.0,
                max_power_w: 45_000.0,
            },
            motor: Motor {
                copper_loss_w: 7000.0,
                iron_loss_w: 700.0,
                windage_loss_w: 175.0,
                constant_loss_w: 275.0,
                ref_torque_nm: 370.0,
                ref_speed_radps: 300.0,
                drag_torque_nm: 1.5,
                max_torque_nm: 370.0,
                max_power_w: 111_000.0,
            },
            battery: Battery {
                open_circuit_v: 355.0,
                internal_resistance_ohm: 0.150,
                capacity_wh: 16_500.0,
                initial_soc: 0.719,
            },
            charger_efficiency: 0.90,
            // The 2013 Volt has no DC fast charging: its on-board charger takes 3.3 kW
            // on a 240 V station (the 2013 Volt owner's manual, "Charging": about four
            // hours on a 230 V, 16 A station for the 16.5 kWh pack, of which ~10.8 kWh
            // is used). The taper above 90 % is an assumption: no measured AC curve.
            charging: ChargingCurve {
                max_power_kw: 3.3,
                knee_soc: 0.9,
                full_power_kw: 1.0,
            },
        }),
    }
}

/// Cornering stiffness of the thesis's Volt (table 3-1); FASTSim has no tyre model, so the
/// other cars borrow it.
const THESIS_CORNERING_STIFFNESS_N_PER_RAD: f64 = 63_000.0;
/// FASTSim models the battery by a round-trip efficiency (0.97), not a circuit: the other
/// BEVs take the Volt's open-circuit voltage and internal resistance (thesis table 3-4).
const THESIS_BATTERY_V: f64 = 355.0;
const THESIS_BATTERY_OHM: f64 = 0.150;

/// FASTSim-derived numbers of a battery-electric car (see `tools/fastsim_presets.py`).
struct FastsimBev {
    name: &'static str,
    source: &'static str,
    mass_kg: f64,
    inertial_mass_factor: f64,
    a_n: f64,
    c_n_per_mps2: f64,
    accessory_w: f64,
    wheel_radius_m: f64,
    gear_ratio: f64,
    regen_fraction: f64,
    traction_force_n: f64,
    max_power_w: f64,
    regen_max_power_w: f64,
    /// k_c·T_ref², k_i·ω_ref, k_w·ω_ref³, C: the copper, iron, windage and constant terms
    /// of [`Motor`] (see `tools/fastsim_presets.py` for each preset's fit).
    loss_w: [f64; 4],
    max_torque_nm: f64,
    capacity_wh: f64,
    initial_soc: f64,
    charger_efficiency: f64,
    charging: ChargingCurve,
}

fn fastsim_bev(b: FastsimBev) -> Vehicle {
    Vehicle {
        name: b.name.into(),
        source: b.source.into(),
        mass_kg: b.mass_kg,
        inertial_mass_factor: b.inertial_mass_factor,
        road_load: RoadLoad {
            a_n: b.a_n,
            b_n_per_mps: 0.0,
            c_n_per_mps2: b.c_n_per_mps2,
        },
        cornering_stiffness_n_per_rad: THESIS_CORNERING_STIFFNESS_N_PER_RAD,
        accessory_w: b.accessory_w,
        powertrain: Powertrain::Electric(Electric {
            wheel_radius_m: b.wheel_radius_m,
            gear_ratio: b.gear_ratio,
            regen: Regen {
                fraction: b.regen_fraction,
                // FASTSim fades regen out below a few mph; the thesis's cut-off stands in.
                min_speed_mps: 2.0,
                max_force_n: b.traction_force_n,
                max_wheel_torque_nm: b.max_torque_nm * b.gear_ratio,
                max_power_w: b.regen_max_power_w,
            },
            motor: Motor {
                copper_loss_w: b.loss_w[0],
                iron_loss_w: b.loss_w[1],
                windage_loss_w: b.loss_w[2],
                constant_loss_w: b.loss_w[3],
                ref_torque_nm: b.max_torque_nm,
                ref_speed_radps: b.max_power_w / b.max_torque_nm,
                drag_torque_nm: 0.0,
                max_torque_nm: b.max_torque_nm,
                max_power_w: b.max_power_w,
            },
            battery: Battery {
                open_circuit_v: THESIS_BATTERY_V,
                internal_resistance_ohm: THESIS_BATTERY_OHM,
                capacity_wh: b.capacity_wh,
                initial_soc: b.initial_soc,
            },
            charger_efficiency: b.charger_efficiency,
            charging: b.charging,
        }),
    }
}

/// 2017 Chevrolet Bolt EV: PyPI `fastsim` 2.1.5, `fastsim/resources/FASTSim_py_veh_db.csv`
/// row 17 ("2017 CHEVROLET Bolt"), converted by `tools/fastsim_presets.py`. Final drive
/// 7.05:1 is the manufacturer's specification (not in FASTSim). The loss map is fitted over
/// FASTSim's full load range, traction and regen, to the loss energy of FASTSim's own drives
/// (UDDS, HWFET, US06 flat, on ±6 % hills and over a ±6 % pass): within ±10 % of it on the
/// flat and hilly drives, −21…−1 % over the pass (the map has no term linear in torque,
/// FASTSim's power-only efficiency makes the loss nearly linear in power).
fn bolt_2017() -> Vehicle {
    fastsim_bev(FastsimBev {
        name: "bolt-2017",
        source: "fastsim 2.1.5 resources/FASTSim_py_veh_db.csv row 17 (2017 CHEVROLET Bolt) \
                 via tools/fastsim_presets.py; final drive 7.05 (manufacturer); battery \
                 circuit and cornering stiffness from the thesis Volt",
        mass_kg: 1757.77,
        inertial_mass_factor: 1.0164,
        a_n: 125.88,
        c_n_per_mps2: 0.4950,
        accessory_w: 250.0,
        wheel_radius_m: 0.336,
        gear_ratio: 7.05,
        regen_fraction: 0.98,
        traction_force_n: 8449.4,
        max_power_w: 150_000.0,
        regen_max_power_w: 150_000.0,
        loss_w: [18_564.5, 992.5, 0.0, 24.5],
        max_torque_nm: 402.7,
        capacity_wh: 60_000.0,
        initial_soc: 0.98,
        charger_efficiency: 0.86,
        // DC fast charging (CCS) at up to 55 kW (50 kW on early builds). Knee and full
        // power are a least-squares fit of the tapered curve to InsideEVs' recorded
        // 0–100 % session of a 2017 Bolt EV on a 150 kW station (25 % at 19 min, 50 % at
        // 39 min, 75 % at 73 min: 55, 51 and 29 kW averaged over 0–25, 0–50 and
        // 50–75 %; the fit gives 55.0, 50.7 and 29.1). Green Car Reports also saw the
        // taper start well before 50 %.
        charging: ChargingCurve {
            max_power_kw: 55.0,
            knee_soc: 0.27,
            full_power_kw: 3.5,
        },
    })
}

/// 2016 Nissan Leaf 30 kWh: PyPI `fastsim` 2.1.5, `fastsim/resources/FASTSim_py_veh_db.csv`
/// row 20 ("2016 Nissan Leaf 30 kWh"), converted by `tools/fastsim_presets.py`. Final drive
/// 8.19:1 is the manufacturer's specification (not in FASTSim). Loss map fitted over the full
/// load range as the Bolt's: within ±10 % of FASTSim's loss energy on the flat and hilly
/// drives, −20…−5 % over the pass.
fn leaf_2016() -> Vehicle {
    fastsim_bev(FastsimBev {
        name: "leaf-2016",
        source: "fastsim 2.1.5 resources/FASTSim_py_veh_db.csv row 20 (2016 Nissan Leaf 30 kWh) \
                 via tools/fastsim_presets.py; final drive 8.19 (manufacturer); battery \
                 circuit and cornering stiffness from the thesis Volt",
        mass_kg: 1636.03,
        inertial_mass_factor: 1.0177,
        a_n: 128.40,
        c_n_per_mps2: 0.5207,
        accessory_w: 250.0,
        wheel_radius_m: 0.336,
        gear_ratio: 8.19,
        regen_fraction: 0.98,
        traction_force_n: 6628.4,
        max_power_w: 80_000.0,
        regen_max_power_w: 80_000.0,
        loss_w: [11_884.6, 498.0, 11.4, 0.0],
        max_torque_nm: 271.9,
        capacity_wh: 30_000.0,
        initial_soc: 0.95,
        charger_efficiency: 0.86,
        // CHAdeMO DC charging rated 50 kW: Le Circuit électrique's published curve for
        // the Leaf of this generation peaks near 45 kW with a warm battery and falls
        // from 50 %; full power is set so that Nissan's "low-battery warning to 80 % in
        // about 30 minutes" holds (15 → 80 % takes 30.2 min on this curve).
        charging: ChargingCurve {
            max_power_kw: 45.0,
            knee_soc: 0.5,
            full_power_kw: 10.0,
        },
    })
}

/// 2022 Tesla Model 3 RWD: PyPI `fastsim` 2.1.5,
/// `fastsim/resources/vehdb/2022_Tesla_Model_3_RWD.csv`, converted by
/// `tools/fastsim_presets.py`. Final drive 9.04:1 is the manufacturer's specification (not in
/// FASTSim). Regen power is capped by FASTSim's battery power (201.2 kW). The loss map is still
/// the fit up to 40 % load (traction only): the Bolt's and the Leaf's full-range fit would
/// take its US06 battery energy to +7 % of FASTSim's (the thesis battery circuit already loses
/// more than FASTSim's there), past the 6 % of `tests/it/powertrain_presets.rs`.
fn model3_2022() -> Vehicle {
    fastsim_bev(FastsimBev {
        name: "model3-2022",
        source: "fastsim 2.1.5 resources/vehdb/2022_Tesla_Model_3_RWD.csv via \
                 tools/fastsim_presets.py; final drive 9.04 (manufacturer); battery circuit \
                 and cornering stiffness from the thesis Volt",
        mass_kg: 1752.0,
        inertial_mass_factor: 1.0166,
        a_n: 120.31,
        c_n_per_mps2: 0.3064,
        accessory_w: 250.0,
        wheel_radius_m: 0.33435,
        gear_ratio: 9.04,
        regen_fraction: 0.98,
        traction_force_n: 7098.3,
        max_power_w: 239_000.0,
        regen_max_power_w: 201_227.0,
        loss_w: [4778.0, 2459.5, 0.0, 71.3],
        max_torque_nm: 262.5,
        capacity_wh: 54_000.0,
        initial_soc: 0.98,
        charger_efficiency: 0.86,
        // Supercharging peaks at 170 kW for this car, but only to ~11 % (evkx.net's
        // "Tesla Model 3 (GEN1) charging curve": 170 kW at 1–11 %, 129 kW at 20 %;
        // averages 76.4 kW over 10–80 %, 67.1 kW over 10–90 %, 47.4 kW over 10–100 %).
        // One knee and a linear taper cannot follow that early drop, so these are the
        // least-squares fit to the three averages (76.1, 67.4 and 47.6 kW here): an
        // effective plateau of 80 kW, not the momentary peak. With the 170 kW peak kept
        // the best fit overstates the 10–80 % average by 19 %.
        charging: ChargingCurve {
            max_power_kw: 80.0,
            knee_soc: 0.66,
            full_power_kw: 6.0,
        },
    })
}

/// 2012 Ford Fusion (gasoline, conventional): PyPI `fastsim` 2.1.5,
/// `fastsim/resources/vehdb/2012_Ford_Fusion.yaml`, converted by `tools/fastsim_presets.py`:
/// a Willans line fitted to FASTSim's engine map up to 40 % load, idle fuel = the map's fuel
/// power at the 700 W accessory load. Fuel energy: FASTSim's 33.7 kWh per US gallon; CO2:
/// EPA's 8887 g per gallon of gasoline (EPA-420-F-18-008).
fn fusion_2012() -> Vehicle {
    Vehicle {
        name: "fusion-2012".into(),
        source: "fastsim 2.1.5 resources/vehdb/2012_Ford_Fusion.yaml via \
                 tools/fastsim_presets.py; CO2 8887 g/gal (EPA-420-F-18-008); cornering \
                 stiffness from the thesis Volt"
            .into(),
        mass_kg: 1644.27,
        inertial_mass_factor: 1.0188,
        road_load: RoadLoad {
            a_n: 112.91,
            b_n_per_mps: 0.0,
            c_n_per_mps2: 0.4999,
        },
        cornering_stiffness_n_per_rad: THESIS_CORNERING_STIFFNESS_N_PER_RAD,
        accessory_w: 700.0,
        powertrain: Powertrain::Combustion(Combustion {
            driveline_efficiency: 0.875,
            willans_efficiency: 0.3695,
            friction_fuel_w: 5464.0,
            idle_fuel_w: 5763.0,
            max_power_w: 130_500.0,
            // 33.7 kWh/gal ÷ 3.785411784 L/gal.
            fuel_energy_wh_per_l: 8902.6,
            // 8887 g/gal ÷ 3.785411784 L/gal.
            co2_g_per_l: 2347.7,
        }),
    }
}
