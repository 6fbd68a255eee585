#!/usr/bin/env python3
"""Derive ecoroute presets (crates/physics/src/powertrain/presets.rs) from FASTSim 2.1.5 vehicle files.

    python3 -m venv /tmp/fsvenv && /tmp/fsvenv/bin/pip install fastsim==2.1.5   # Python 3.11
    /tmp/fsvenv/bin/python tools/fastsim_presets.py

FASTSim describes a car by Cd·A, rolling coefficient, a motor efficiency against output power
and so on; MODEL.md §1 wants coast-down A, B, C and a loss map in torque and speed. The
conversion (printed numbers are pasted into presets.rs):

- mass = FASTSim veh_kg (test mass with its 136 kg cargo); inertial factor = 1 + n·J/(r²·m)
  from the wheel inertia; A = m·g·Crr, B = 0, C = ½·ρ·Cd·A_f with FASTSim's ρ = 1.2 kg/m³.
- Torque envelope: FASTSim limits only power (mc_max_kw) and traction (μ·axle share·m·g);
  max torque = that traction force at the motor shaft, so the envelope matches FASTSim's.
- Loss map: least squares (non-negative) fit of k_c·(T/T_ref)² + k_i·(ω/ω_ref) +
  k_w·(ω/ω_ref)³ + C to FASTSim's motor-plus-transmission loss P/(η_trans·η_mc(P)) − P over a
  grid of traction operating points inside the envelope up to 40 % of rated power,
  weighted towards low loads (relative errors) (T_ref = max torque, ω_ref = base
  speed). FASTSim's map depends on power only, so the fit is approximate (rms printed).
- Combustion: a Willans line fitted to FASTSim's engine map (fuel power against output power
  for outputs up to 40 %, where the map's efficiency rises as a Willans line says), idle fuel = the map's fuel power at the accessory load.
"""
import math

import numpy as np
from scipy.optimize import nnls
from fastsim import vehicle

G = 9.81
RHO = 1.2

# Final-drive ratios are not in FASTSim's files: manufacturer specifications.
GEAR = {17: 7.05, 20: 8.19, 43: 9.04}


def bev(vid):
    v = vehicle.Vehicle.from_vehdb(vid)
    m = v.veh_kg
    r = v.wheel_radius_m
    gear = GEAR[vid]
    f_trac = v.wheel_coef_of_fric * v.drive_axle_weight_frac * m * G
    t_max = f_trac * r / gear
    p_max = v.mc_max_kw * 1000.0
    w_base = p_max / t_max
    pts, loss = [], []
    eff_p = np.array(v.mc_pwr_out_perc) * p_max
    eff = np.array(v.mc_eff_array)
    for speed in np.linspace(2.0, 36.0, 35):
        w = speed * gear / r
        t_lim = t_max if w <= w_base else p_max / w
        for frac in np.linspace(0.02, 1.0, 50):
            t = frac * t_lim
            p_out = t * w
            if p_out > 0.4 * p_max:
                continue
            eta = np.interp(p_out, eff_p, eff)
            p_wheel = p_out * v.trans_eff
            p_in = p_wheel / v.trans_eff / eta
            # Relative errors: a watt matters more at low load, where cars spend their time.
            weight = 1.0 / (p_in - p_wheel + 200.0)
            pts.append([weight * x for x in [(t / t_max) ** 2, w / w_base, (w / w_base) ** 3, 1.0]])
            loss.append(weight * (p_in - p_wheel))
    a, b = np.array(pts), np.array(loss)
    coef, _ = nnls(a, b)
    rms = math.sqrt(np.mean((a @ coef - b) ** 2))  # relative
    print(f"--- {vid} {v.scenario_name}")
    print(f"mass_kg {m:.2f}  inertial_mass_factor {1 + v.num_wheels * v.wheel_inertia_kg_m2 / (r * r * m):.4f}")
    print(f"road_load a_n {m * G * v.wheel_rr_coef:.2f} b 0 c {0.5 * RHO * v.drag_coef * v.frontal_area_m2:.4f}")
    print(f"accessory_w {v.aux_kw * 1000:.0f} wheel_radius_m {r} gear {gear}")
    print(f"regen fraction {v.max_regen} max_force_n {f_trac:.1f} max_wheel_torque_nm {t_max * gear:.1f} max_power_w {min(p_max, v.ess_max_kw * 1000):.0f}")
    print(f"motor copper {coef[0]:.1f} iron {coef[1]:.1f} windage {coef[2]:.1f} constant {coef[3]:.1f} "
          f"ref_torque {t_max:.1f} ref_speed {w_base:.2f} max_torque {t_max:.1f} max_power {p_max:.0f}  (fit rms relative error {rms:.3f})")
    print(f"battery capacity_wh {v.ess_max_kwh * 1000:.0f} initial_soc {v.max_soc} charger {v.chg_eff} round_trip {v.ess_round_trip_eff}")


def conv(vid):
    v = vehicle.Vehicle.from_vehdb(vid)
    p_max = v.fc_max_kw * 1000.0
    perc = np.array(v.fc_pwr_out_perc)
    eff = np.array(v.fc_eff_map)
    sel = (perc > 0.0) & (perc <= 0.4)
    p_out = perc[sel] * p_max
    p_fuel = p_out / eff[sel]
    slope, intercept = np.polyfit(p_out, p_fuel, 1)
    aux = v.aux_kw * 1000.0 / v.alt_eff
    idle = aux / np.interp(aux, perc * p_max, eff)
    m = v.veh_kg
    print(f"--- {vid} {v.scenario_name}")
    print(f"mass_kg {m:.2f}  inertial_mass_factor {1 + v.num_wheels * v.wheel_inertia_kg_m2 / (v.wheel_radius_m ** 2 * m):.4f}")
    print(f"road_load a_n {m * G * v.wheel_rr_coef:.2f} b 0 c {0.5 * RHO * v.drag_coef * v.frontal_area_m2:.4f}")
    print(f"accessory_w {aux:.0f} driveline_efficiency {v.trans_eff}")
    print(f"willans_efficiency {1 / slope:.4f} friction_fuel_w {intercept:.0f} idle_fuel_w {idle:.0f} max_power_w {p_max:.0f}")
    print(f"fuel_energy_wh_per_l {33.7e3 / 3.785411784:.1f}")


for vid in GEAR:
    bev(vid)
conv(29)
