//! Hydraulic legs and their supply (BRIEF section 5; the 6x3 report's ring main): the valve
//! envelope Q = K_q x_v sqrt(1 - sign(x_v) P_L / P_s) that bounds the speed under load, the
//! flow the legs draw, and the accumulators that make up what the pumps do not deliver.

use crate::model::{Hydraulic, Supply};

/// A flow ratio with no flow available at all (the load is at or past the supply pressure):
/// not a number the valve can meet, reported as this large finite ratio.
pub(crate) const UNBOUNDED_RATIO: f64 = 1e12;

impl Hydraulic {
    /// Flow needed over the flow the fully open valve passes at this load, for force `force`
    /// (N, > 0 pushes) and rate `rate` (m/s, > 0 extends); `None` without a no-load flow.
    /// Extending, oil goes into the bore side against P_L = f / A_bore; retracting, into the
    /// annulus against P_L = -f / A_annulus. 1 is on the valve parabola.
    #[inline]
    pub(crate) fn flow_ratio(&self, force: f64, rate: f64) -> Option<f64> {
        let no_load = self.no_load_flow_m3_s?;
        let (area, load) = if rate >= 0.0 {
            (self.bore_m2, force / self.bore_m2)
        } else {
            (self.annulus_m2, -force / self.annulus_m2)
        };
        let need = area * rate.abs();
        let room = 1.0 - load / self.supply_pa;
        Some(if need == 0.0 {
            0.0
        } else if room <= 0.0 {
            UNBOUNDED_RATIO
        } else {
            need / (no_load * room.sqrt())
        })
    }

    /// The leg's point on the valve chart: (P_L / P_s, |Q| / Q_0), with P_L and Q as in
    /// `flow_ratio`; the flow ratio is y / sqrt(1 - x) (1 on the parabola y = sqrt(1 - x)).
    /// `None` without a no-load flow.
    pub(crate) fn load_point(&self, force: f64, rate: f64) -> Option<(f64, f64)> {
        let no_load = self.no_load_flow_m3_s?;
        let (area, load) = if rate >= 0.0 {
            (self.bore_m2, force / self.bore_m2)
        } else {
            (self.annulus_m2, -force / self.annulus_m2)
        };
        Some((load / self.supply_pa, area * rate.abs() / no_load))
    }

    /// The oil flow the leg draws from the supply (m^3/s): A_bore l' extending, -A_annulus l'
    /// retracting.
    #[inline]
    pub(crate) fn demand(&self, rate: f64) -> f64 {
        if rate >= 0.0 {
            self.bore_m2 * rate
        } else {
            -self.annulus_m2 * rate
        }
    }
}

/// The accumulators' oil along a trajectory: the pumps fill them up to the relief at supply
/// pressure, the legs draw what they need, and their gas (isothermal, p V = p_0 V_0) sets
/// the supply pressure.
#[derive(Debug, Clone)]
pub struct Accumulators {
    supply: Supply,
    /// Oil at supply pressure, the most they hold (m^3).
    oil_max: f64,
    oil: f64,
    last_t: Option<f64>,
}

impl Accumulators {
    /// Full, at the supply pressure.
    pub fn new(supply: &Supply) -> Self {
        let oil_max = supply.accumulator_volume_m3
            * (1.0 - supply.precharge_pa / supply.supply_pressure_pa).max(0.0);
        Self {
            supply: *supply,
            oil_max,
            oil: oil_max,
            last_t: None,
        }
    }

    /// Usable oil when full (m^3).
    pub(crate) fn usable_oil_m3(&self) -> f64 {
        self.oil_max
    }

    /// Oil left (m^3).
    pub(crate) fn oil_m3(&self) -> f64 {
        self.oil
    }

    /// Advance to time `t` with the legs drawing `demand` (m^3/s) since the last call; the
    /// supply pressure then (Pa; 0 once the accumulators are empty).
    #[inline]
    pub(crate) fn step(&mut self, t: f64, demand: f64) -> f64 {
        let dt = self.last_t.map_or(0.0, |last| t - last);
        self.last_t = Some(t);
        let s = &self.supply;
        self.oil = (self.oil + (s.pump_flow_m3_s - demand) * dt).min(self.oil_max);
        let pressure = if self.oil >= 0.0 {
            s.precharge_pa * s.accumulator_volume_m3 / (s.accumulator_volume_m3 - self.oil)
        } else {
            0.0
        };
        self.oil = self.oil.max(0.0);
        pressure
    }
}
