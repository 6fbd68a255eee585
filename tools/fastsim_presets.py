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
- Loss map (bolt-2017, leaf-2016): k_c·(T/T_ref)² + k_i·(ω/ω_ref) + k_w·(ω/ω_ref)³ + C
  (T_ref = max torque, ω_ref = base speed), fitted over FASTSim's full load range, traction
  and regen (ecoroute charges the same map in regen, with T < 0). FASTSim's own drives are the
  operating points: its Rust core runs UDDS, HWFET and US06 flat, on rolling hills (grade
  0.06·sin(2π·d/4 km)) and over a pass (+6 % for the first half of the distance, −6 % for the
  second; the graded drives start at 80 % SOC so that a full battery never limits regen). At
  each step the wheel power and mid-step speed give ecoroute's torque and speed at the motor
  shaft, and FASTSim's motor-plus-transmission loss is its electrical power into the motor
  minus the wheel power. The coefficients are the non-negative least squares fit of the
  nine drives' loss energies (relative errors; flat drives weight 1, hilly 0.5 each, so
  flat and hilly driving count the same), i.e. the fit that minimises the energy error over
  that mix. FASTSim's efficiency depends on power only and makes the loss nearly linear in
  power (7–10 % of it from 20 % load up, 20 % at 1 %); the map has no term linear in torque,
  so no choice of the four follows it at low and high load at every speed. Printed for each
  fit: the drives' FASTSim loss energies (tests/it/powertrain_presets.rs compares ecoroute
  with them) and the map's error at the same steps, also on a whole cycle at ±6 % (checks,
  not fitted); by load band (|power| / rated), the map's loss energy error over the fitted
  drives and its rms relative error against FASTSim's curve over a grid of the whole
  envelope (2–36 m/s, 2–100 % of the torque limit, traction and regen).
- Loss map (model3-2022): the same fit would take its US06 battery energy to +7 % of
  FASTSim's (the thesis Volt's battery circuit already loses more than FASTSim's battery on
  US06), past the 6 % of tests/it/powertrain_presets.rs, so its preset keeps the earlier fit,
  printed as "40 % fit" for every car: relative errors over a grid of traction operating
  points up to 40 % of rated power, weighted towards low loads.
- Combustion: a Willans line fitted to FASTSim's engine map (fuel power against output power
  for outputs up to 40 %, where the map's efficiency rises as a Willans line says), idle fuel = the map's fuel power at the accessory load.
"""
import math

import numpy as np
from scipy.optimize import nnls
from fastsim import cycle, simdrive, vehicle

G = 9.81
RHO = 1.2

# Final-drive ratios are not in FASTSim's files: manufacturer specifications.
GEAR = {17: 7.05, 20: 8.19, 43: 9.04}
# Presets whose loss map is the full-range fit (the others keep the 40 % fit, see above).
FULL_RANGE_FIT = {17, 20}

CYCLES = ["udds", "hwfet", "us06"]
# Grade profiles against the trapezoid distance d (m) at each sample; weight in the fit.
PROFILES = {
    "flat": (lambda d: 0.0 * d, 1.0),
    "hills": (lambda d: 0.06 * np.sin(2.0 * math.pi * d / 4000.0), 0.5),
    "pass": (lambda d: np.where(d < d[-1] / 2.0, 0.06, -0.06), 0.5),
    # Checks only (not fitted): a whole cycle up or down a constant 6 %.
    "up6": (lambda d: 0.06 + 0.0 * d, 0.0),
    "down6": (lambda d: -0.06 + 0.0 * d, 0.0),
}
# Load bands, as |power| / rated power.
BANDS = [0.0, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0]


def features(t, w, t_ref, w_ref):
    """The loss map's four terms at shaft torque t and speed w (arrays)."""
    t = np.asarray(t, dtype=float) / t_ref
    w = np.asarray(w, dtype=float) / w_ref
    return np.stack([t * t, w, w ** 3, np.ones_like(w)], axis=-1)


def fastsim_loss_w(v, p_wheel_w):
    """FASTSim 2.1.5's motor-plus-transmission loss at wheel power p (W, signed), as its
    simdrive computes it: the efficiency at the 1 % grid point at or below the power."""
    p = np.asarray(p_wheel_w, dtype=float)
    eff = np.array(v.mc_full_eff_array)
    out = np.zeros_like(p)
    trac = p > 0
    mech = p[trac] / v.trans_eff / 1000.0
    idx = np.maximum(1, np.searchsorted(np.array(v.mc_kw_out_array),
                                        np.minimum(v.mc_max_kw - 0.01, mech), side="right") - 1)
    e = np.where(mech >= v.mc_max_kw, eff[-1], eff[idx])
    out[trac] = mech * 1000.0 / e - p[trac]
    regen = p < 0
    mech = -p[regen] * v.trans_eff / 1000.0
    kw_in = np.array(v.mc_kw_in_array)
    idx = np.maximum(1, np.searchsorted(kw_in, np.minimum(kw_in.max() - 0.01, mech), side="right") - 1)
    out[regen] = -p[regen] - mech * 1000.0 * eff[idx]
    return out


def fastsim_drives(vid, gear, r):
    """FASTSim's drives of PROFILES: per drive the shaft torque, speed and step length of
    every step and FASTSim's motor-plus-transmission loss energy (Wh)."""
    drives = {}
    for name, (grade, weight) in PROFILES.items():
        for c in CYCLES:
            cyc = cycle.Cycle.from_file(c)
            d = np.concatenate([[0.0], np.cumsum(0.5 * (cyc.mps[1:] + cyc.mps[:-1]) * np.diff(cyc.time_s))])
            cyc.grade = grade(d)
            sd = simdrive.RustSimDrive(cyc.to_rust(), vehicle.Vehicle.from_vehdb(vid).to_rust())
            if name == "flat":
                sd.sim_drive()
            else:
                sd.sim_drive(0.8)
            p = np.array(sd.trans_kw_out_ach)[1:] * 1000.0
            loss = np.array(sd.mc_elec_kw_in_ach)[1:] * 1000.0 - p
            mps = np.array(sd.mps_ach)
            v_mid = 0.5 * (mps[1:] + mps[:-1])
            dt = np.diff(np.array(sd.cyc.time_s))
            w = v_mid * gear / r
            t = np.where(v_mid > 0.0, p / np.maximum(v_mid, 1e-9), 0.0) * r / gear
            drives[(name, c)] = dict(t=t, w=w, p=p, dt=dt, weight=weight,
                                     loss_wh=float(np.sum(loss * dt)) / 3600.0)
    return drives


def ecoroute_loss_w(coef, f, p):
    """ecoroute's loss at the drive's steps: the map, and in regen never more than the
    braking power (the motor's electrical power is capped at 0 there)."""
    loss = f @ coef
    return np.where((p < 0) & (p + loss > 0), -p, loss)


def fit_full_range(drives, t_max, w_base):
    """Non-negative least squares of the fitted drives' loss energies, relative errors."""
    rows, target = [], []
    for dr in drives.values():
        if dr["weight"] > 0:
            f = features(dr["t"], dr["w"], t_max, w_base) * dr["dt"][:, None] / 3600.0
            rows.append(math.sqrt(dr["weight"]) * f.sum(0) / dr["loss_wh"])
            target.append(math.sqrt(dr["weight"]))
    coef, _ = nnls(np.array(rows), np.array(target))
    return coef


def fit_40_percent(v, gear, r, t_max, p_max, w_base):
    """The earlier fit: FASTSim's interpolated curve on a traction grid up to 40 % load."""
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
    return coef, math.sqrt(np.mean((a @ coef - b) ** 2))


def report_fit(label, coef, v, drives, gear, r, t_max, p_max, w_base):
    """The coefficients, the loss energies on the drives and the errors by load band."""
    print(f"motor ({label}) copper {coef[0]:.1f} iron {coef[1]:.1f} windage {coef[2]:.1f} constant {coef[3]:.1f}")
    # Loss energy on FASTSim's drives, ecoroute's map at the same steps.
    for name in PROFILES:
        cells = []
        for c in CYCLES:
            dr = drives[(name, c)]
            f = features(dr["t"], dr["w"], t_max, w_base)
            eco = float(np.sum(ecoroute_loss_w(coef, f, dr["p"]) * dr["dt"])) / 3600.0
            cells.append(f"{c} {dr['loss_wh']:.1f} Wh {100 * (eco / dr['loss_wh'] - 1):+.1f} %")
        fitted = "fitted" if PROFILES[name][1] > 0 else "check"
        print(f"  loss {name:5} ({fitted}): FASTSim, map's error: " + ", ".join(cells))
    # By load band: the map's loss energy against FASTSim's over the fitted drives, and the
    # rms relative error against FASTSim's curve over a grid of the whole envelope.
    speeds = np.linspace(2.0, 36.0, 35) * gear / r
    gt, gw = [], []
    for w in speeds:
        t_lim = t_max if w <= w_base else p_max / w
        for frac in np.linspace(0.02, 1.0, 50):
            for sign in (1.0, -1.0):
                gt.append(sign * frac * t_lim)
                gw.append(w)
    gt, gw = np.array(gt), np.array(gw)
    gp = gt * gw
    grid_rel = features(gt, gw, t_max, w_base) @ coef / fastsim_loss_w(v, gp) - 1.0
    fitted = [dr for dr in drives.values() if dr["weight"] > 0]
    for sign, mode in [(1.0, "traction"), (-1.0, "regen")]:
        cells = []
        for lo, hi in zip(BANDS[:-1], BANDS[1:]):
            def band(p):
                x = sign * p / p_max
                return (x > lo) & (x <= hi) if lo > 0 else (x > 0) & (x <= hi)
            fs = eco = 0.0
            for dr in fitted:
                s = band(dr["p"])
                f = features(dr["t"][s], dr["w"][s], t_max, w_base)
                fs += dr["weight"] * float(np.sum(fastsim_loss_w(v, dr["p"][s]) * dr["dt"][s]))
                eco += dr["weight"] * float(np.sum(ecoroute_loss_w(coef, f, dr["p"][s]) * dr["dt"][s]))
            s = band(gp)
            rms = 100 * math.sqrt(np.mean(grid_rel[s] ** 2))
            drive = f"{100 * (eco / fs - 1):+.0f}" if fs > 0 else "-"
            cells.append(f"{100 * lo:.0f}-{100 * hi:.0f} %: {drive} / {rms:.0f}")
        print(f"  {mode} by load band, drives' loss energy error % / grid rms %: " + ", ".join(cells))


def bev(vid):
    v = vehicle.Vehicle.from_vehdb(vid)
    m = v.veh_kg
    r = v.wheel_radius_m
    gear = GEAR[vid]
    f_trac = v.wheel_coef_of_fric * v.drive_axle_weight_frac * m * G
    t_max = f_trac * r / gear
    p_max = v.mc_max_kw * 1000.0
    w_base = p_max / t_max
    drives = fastsim_drives(vid, gear, r)
    full = fit_full_range(drives, t_max, w_base)
    old, old_rms = fit_40_percent(v, gear, r, t_max, p_max, w_base)
    print(f"--- {vid} {v.scenario_name}")
    print(f"mass_kg {m:.2f}  inertial_mass_factor {1 + v.num_wheels * v.wheel_inertia_kg_m2 / (r * r * m):.4f}")
    print(f"road_load a_n {m * G * v.wheel_rr_coef:.2f} b 0 c {0.5 * RHO * v.drag_coef * v.frontal_area_m2:.4f}")
    print(f"accessory_w {v.aux_kw * 1000:.0f} wheel_radius_m {r} gear {gear}")
    print(f"regen fraction {v.max_regen} max_force_n {f_trac:.1f} max_wheel_torque_nm {t_max * gear:.1f} max_power_w {min(p_max, v.ess_max_kw * 1000):.0f}")
    print(f"motor ref_torque {t_max:.1f} ref_speed {w_base:.2f} max_torque {t_max:.1f} max_power {p_max:.0f}; "
          f"preset uses the {'full-range' if vid in FULL_RANGE_FIT else '40 %'} fit")
    report_fit("full-range fit", full, v, drives, gear, r, t_max, p_max, w_base)
    report_fit(f"40 % fit, its rms relative error {old_rms:.3f}", old, v, drives, gear, r, t_max, p_max, w_base)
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
