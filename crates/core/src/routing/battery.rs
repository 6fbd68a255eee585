//! The battery along a drive: state of charge between a floor and full.
//!
//! A battery car's state of charge moves with every step of the drive, down while it
//! draws power and up while regen charges. Two limits make the figure path-dependent
//! rather than a plain sum: the battery cannot give more than it holds (the car stops
//! where it reaches the floor: `empty_at_m`), and it cannot take more than full (regen on
//! a long descent from a full battery goes to the friction brakes: `regen_wasted_wh`).
//! [`SocTrack`] applies both step by step for a scored route; the isochrone search
//! ([`super::reach`]) applies the same two rules edge by edge.

use serde::Serialize;

/// Route distance between two kept samples of the SOC profile.
pub const SOC_SAMPLE_M: f64 = 100.0;

/// State of charge at a point along the route.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SocSample {
    pub s_m: f64,
    pub soc: f64,
}

/// What the battery did over a route.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatteryReport {
    /// Whether the battery holds out to the destination.
    pub feasible: bool,
    /// Lowest state of charge along the drive and where (metres from the start).
    pub min_soc: f64,
    pub min_soc_at_m: f64,
    /// Where the battery runs empty, when it does.
    pub empty_at_m: Option<f64>,
    /// Regen energy the full battery could not take (Wh, at the battery terminals).
    pub regen_wasted_wh: f64,
    /// State of charge at arrival; 0 when the battery ran empty on the way.
    pub arrival_soc: f64,
    /// One sample every [`SOC_SAMPLE_M`] and at the end, when asked for.
    pub soc_profile: Vec<SocSample>,
    /// Charging stops along the way, in order (routes planned with charging).
    pub charges: Vec<SocCharge>,
}

/// A charge at a stop: the state of charge on arrival, and after charging.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SocCharge {
    pub at_m: f64,
    pub arrival_soc: f64,
    pub departure_soc: f64,
}

/// Follows the state of charge step by step (see the module docs).
#[derive(Debug, Clone)]
pub struct SocTrack {
    capacity_wh: f64,
    soc: f64,
    at_m: f64,
    min_soc: f64,
    min_soc_at_m: f64,
    empty_at_m: Option<f64>,
    wasted_wh: f64,
    keep_samples: bool,
    samples: Vec<SocSample>,
    charges: Vec<SocCharge>,
}

impl SocTrack {
    /// A battery of `capacity_wh` leaving at `departure_soc` (in (0, 1]).
    pub fn new(capacity_wh: f64, departure_soc: f64, keep_samples: bool) -> Self {
        let soc = departure_soc.clamp(0.0, 1.0);
        Self {
            capacity_wh,
            soc,
            at_m: 0.0,
            min_soc: soc,
            min_soc_at_m: 0.0,
            empty_at_m: None,
            wasted_wh: 0.0,
            keep_samples,
            samples: if keep_samples {
                vec![SocSample { s_m: 0.0, soc }]
            } else {
                Vec::new()
            },
            charges: Vec::new(),
        }
    }

    /// Charges to `soc` where the drive has got to (never down; nothing once empty: a
    /// stranded car reaches no station).
    pub fn charge_to(&mut self, soc: f64) {
        if self.empty_at_m.is_some() {
            return;
        }
        let departure = soc.clamp(self.soc, 1.0);
        self.charges.push(SocCharge {
            at_m: self.at_m,
            arrival_soc: self.soc,
            departure_soc: departure,
        });
        self.soc = departure;
        self.push_sample(self.at_m, true);
    }

    /// The battery gives `energy_wh` (negative: takes it back) on the way to `to_m`.
    pub fn spend(&mut self, to_m: f64, energy_wh: f64) {
        if self.empty_at_m.is_some() {
            return;
        }
        let from_m = self.at_m;
        self.at_m = to_m.max(from_m);
        let mut soc = self.soc - energy_wh / self.capacity_wh;
        if soc > 1.0 {
            self.wasted_wh += (soc - 1.0) * self.capacity_wh;
            soc = 1.0;
        }
        if soc <= 0.0 {
            // Where in this step the charge ran out, linearly.
            let share = if self.soc > soc {
                self.soc / (self.soc - soc)
            } else {
                1.0
            };
            let empty_m = from_m + share * (self.at_m - from_m);
            self.empty_at_m = Some(empty_m);
            self.soc = 0.0;
            self.min_soc = 0.0;
            self.min_soc_at_m = empty_m;
            self.push_sample(empty_m, true);
            return;
        }
        self.soc = soc;
        if soc < self.min_soc {
            self.min_soc = soc;
            self.min_soc_at_m = self.at_m;
        }
        self.push_sample(self.at_m, false);
    }

    fn push_sample(&mut self, s_m: f64, force: bool) {
        if !self.keep_samples {
            return;
        }
        let due = self
            .samples
            .last()
            .is_none_or(|last| s_m - last.s_m >= SOC_SAMPLE_M);
        if due || force {
            self.samples.push(SocSample { s_m, soc: self.soc });
        }
    }

    pub fn soc(&self) -> f64 {
        self.soc
    }

    /// The report, with a last sample at the end of the drive.
    pub fn finish(mut self) -> BatteryReport {
        if self.keep_samples
            && self.empty_at_m.is_none()
            && self.samples.last().is_none_or(|l| l.s_m < self.at_m)
        {
            self.samples.push(SocSample {
                s_m: self.at_m,
                soc: self.soc,
            });
        }
        BatteryReport {
            feasible: self.empty_at_m.is_none(),
            min_soc: self.min_soc,
            min_soc_at_m: self.min_soc_at_m,
            empty_at_m: self.empty_at_m,
            regen_wasted_wh: self.wasted_wh,
            arrival_soc: self.soc,
            soc_profile: self.samples,
            charges: self.charges,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_empty_part_way_through_a_step() {
        let mut t = SocTrack::new(1000.0, 0.5, true);
        t.spend(1000.0, 300.0);
        assert!((t.soc() - 0.2).abs() < 1e-12);
        // 400 Wh over the next 1000 m: the 200 Wh left last half of it.
        t.spend(2000.0, 400.0);
        t.spend(3000.0, 100.0);
        let r = t.finish();
        assert!(!r.feasible);
        assert!((r.empty_at_m.unwrap() - 1500.0).abs() < 1e-9, "{r:?}");
        assert_eq!(r.arrival_soc, 0.0);
        assert_eq!(r.min_soc, 0.0);
        assert_eq!(r.soc_profile.last().unwrap().s_m, r.empty_at_m.unwrap());
    }

    #[test]
    fn regen_above_full_is_wasted_and_the_minimum_is_kept() {
        let mut t = SocTrack::new(1000.0, 0.95, false);
        t.spend(500.0, 150.0); // 0.80
        t.spend(2500.0, -300.0); // would be 1.10: 100 Wh wasted
        t.spend(3000.0, 50.0); // 0.95
        let r = t.finish();
        assert!(r.feasible);
        assert!((r.min_soc - 0.8).abs() < 1e-12);
        assert_eq!(r.min_soc_at_m, 500.0);
        assert!((r.regen_wasted_wh - 100.0).abs() < 1e-9);
        assert!((r.arrival_soc - 0.95).abs() < 1e-12);
        assert!(r.soc_profile.is_empty());
    }

    #[test]
    fn a_charge_lifts_the_soc_and_is_recorded() {
        let mut t = SocTrack::new(1000.0, 0.5, false);
        t.spend(1000.0, 400.0);
        t.charge_to(0.8);
        t.spend(2000.0, 600.0);
        let r = t.finish();
        assert!(r.feasible);
        assert_eq!(r.charges.len(), 1);
        assert!((r.charges[0].arrival_soc - 0.1).abs() < 1e-12);
        assert!((r.arrival_soc - 0.2).abs() < 1e-12);
        // Once empty, no charge revives the car.
        let mut t = SocTrack::new(1000.0, 0.1, false);
        t.spend(1000.0, 200.0);
        t.charge_to(0.8);
        assert_eq!(t.finish().arrival_soc, 0.0);
    }

    #[test]
    fn samples_are_spaced_and_end_at_the_destination() {
        let mut t = SocTrack::new(10_000.0, 1.0, true);
        for i in 1..=1000 {
            t.spend(f64::from(i) * 1.5, 1.0);
        }
        let r = t.finish();
        let s: Vec<f64> = r.soc_profile.iter().map(|x| x.s_m).collect();
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        assert!(s.len() >= 15 && s.len() <= 17, "{}", s.len());
        assert_eq!(*s.last().unwrap(), 1500.0);
    }
}
