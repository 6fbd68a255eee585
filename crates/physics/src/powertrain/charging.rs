//! How fast a battery charges: a tapered charging curve, constant power up to a knee state
//! of charge, then falling linearly to a small power at full (the shape every published
//! DC fast-charging curve roughly has, because the charger holds the cell voltage once
//! the pack nears full: constant current, then constant voltage).
//!
//! The curve is the battery's acceptance; what a stop delivers is the least of it, the
//! station's power and the driver's cap ([`ChargingCurve::charge_time_s`]).

use serde::{Deserialize, Serialize};

/// A vehicle's charging curve (battery side, DC): `max_power_kw` from empty to
/// `knee_soc`, then linear down to `full_power_kw` at a state of charge of 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargingCurve {
    pub max_power_kw: f64,
    /// In (0, 1): where the taper starts.
    pub knee_soc: f64,
    /// Power accepted at full, > 0 and at most `max_power_kw`.
    pub full_power_kw: f64,
}

impl Default for ChargingCurve {
    /// For a vehicle given without a curve: a generic 50 kW DC car (the CCS/CHAdeMO
    /// 50 kW class) tapering from 80 % to 5 kW.
    fn default() -> Self {
        Self {
            max_power_kw: 50.0,
            knee_soc: 0.8,
            full_power_kw: 5.0,
        }
    }
}

impl ChargingCurve {
    /// Power the battery accepts at `soc` (kW), before any station limit.
    pub fn power_kw(&self, soc: f64) -> f64 {
        let soc = soc.clamp(0.0, 1.0);
        if soc <= self.knee_soc {
            return self.max_power_kw;
        }
        let share = (soc - self.knee_soc) / (1.0 - self.knee_soc);
        self.max_power_kw - share * (self.max_power_kw - self.full_power_kw)
    }

    /// Seconds to charge a battery of `capacity_wh` from `from_soc` to `to_soc` when the
    /// power is also capped at `limit_kw` (the station's power, or the driver's cap):
    /// P(s) = min(limit, curve(s)), t = ∫ capacity ds / P(s), in closed form (a constant
    /// part and a linear part, whose integral is a logarithm). 0 when `to_soc ≤ from_soc`.
    pub fn charge_time_s(
        &self,
        capacity_wh: f64,
        from_soc: f64,
        to_soc: f64,
        limit_kw: f64,
    ) -> f64 {
        let (a, b) = (from_soc.clamp(0.0, 1.0), to_soc.clamp(0.0, 1.0));
        if b <= a || limit_kw <= 0.0 {
            return if b <= a { 0.0 } else { f64::INFINITY };
        }
        let cap_kw = limit_kw.min(self.max_power_kw);
        // Where the falling curve meets the cap: below it the power is the cap.
        let slope = (self.max_power_kw - self.full_power_kw) / (1.0 - self.knee_soc);
        let meet = if cap_kw >= self.max_power_kw {
            self.knee_soc
        } else if cap_kw <= self.full_power_kw {
            1.0
        } else {
            self.knee_soc + (self.max_power_kw - cap_kw) / slope
        };
        let hours_per_soc = capacity_wh / 1000.0; // kWh per unit of SOC
        let flat = (b.min(meet) - a).max(0.0) * hours_per_soc / cap_kw;
        let (lo, hi) = (a.max(meet), b);
        let taper = if hi > lo && slope > 0.0 {
            // ∫ ds / (P_k − slope·(s − knee)) = ln(P(lo)/P(hi)) / slope
            (self.power_kw(lo) / self.power_kw(hi)).ln() / slope * hours_per_soc
        } else if hi > lo {
            (hi - lo) * hours_per_soc / self.full_power_kw
        } else {
            0.0
        };
        (flat + taper) * 3600.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve() -> ChargingCurve {
        ChargingCurve {
            max_power_kw: 50.0,
            knee_soc: 0.5,
            full_power_kw: 10.0,
        }
    }

    /// The closed form against a fine numerical integral of capacity/P(s).
    fn numeric(c: &ChargingCurve, cap_wh: f64, a: f64, b: f64, limit: f64) -> f64 {
        let n = 200_000;
        let ds = (b - a) / f64::from(n);
        (0..n)
            .map(|i| {
                let s = a + (f64::from(i) + 0.5) * ds;
                cap_wh / 1000.0 * ds / c.power_kw(s).min(limit)
            })
            .sum::<f64>()
            * 3600.0
    }

    #[test]
    fn closed_form_matches_the_integral() {
        let c = curve();
        for (a, b, limit) in [
            (0.1, 0.4, 100.0),
            (0.1, 0.9, 100.0),
            (0.6, 1.0, 100.0),
            (0.1, 0.9, 22.0),
            (0.2, 0.95, 7.0),
            (0.0, 1.0, 50.0),
        ] {
            let exact = c.charge_time_s(60_000.0, a, b, limit);
            let approx = numeric(&c, 60_000.0, a, b, limit);
            assert!(
                (exact - approx).abs() < 1e-3 * approx,
                "{a} {b} {limit}: {exact} vs {approx}"
            );
        }
        // 30 kWh at 50 kW below the knee: 36 min.
        assert!((c.charge_time_s(60_000.0, 0.0, 0.5, 150.0) - 2160.0).abs() < 1e-9);
        assert_eq!(c.charge_time_s(60_000.0, 0.7, 0.6, 50.0), 0.0);
    }

    #[test]
    fn the_taper_makes_the_last_tenth_slowest() {
        let c = curve();
        let low = c.charge_time_s(60_000.0, 0.2, 0.3, 150.0);
        let high = c.charge_time_s(60_000.0, 0.9, 1.0, 150.0);
        assert!(high > 2.5 * low, "{low} {high}");
    }
}
