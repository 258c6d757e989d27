//! Gas-spring legs on shared reservoirs (BRIEF section 4; the 6x3 report's pneumatics):
//! V = V_0 + sum_k A_k s_k over the group's legs, p = p_0 (V_0 / V)^n, f = (p - p_amb) A.

use crate::description::{ActuatorDescription, GasGroupDescription};
use crate::error::Errors;
use crate::kinematics::KinematicsData;
use crate::model::{Leg, Platform};

use super::DynamicsModel;

/// A validated gas group.
#[derive(Debug, Clone, PartialEq)]
pub struct GasGroup {
    pub name: String,
    pub volume_m3: f64,
    pub pressure_pa: f64,
    pub exponent: f64,
    pub ambient_pa: f64,
}

impl GasGroup {
    pub fn from_description(d: &GasGroupDescription, path: &str, e: &mut Errors) -> GasGroup {
        e.positive(&format!("{path}.volume_m3"), d.volume_m3);
        e.positive(&format!("{path}.pressure_pa"), d.pressure_pa);
        e.positive(
            &format!("{path}.polytropic_exponent"),
            d.polytropic_exponent,
        );
        e.non_negative(
            &format!("{path}.ambient_pressure_pa"),
            d.ambient_pressure_pa,
        );
        GasGroup {
            name: d.name.clone(),
            volume_m3: d.volume_m3,
            pressure_pa: d.pressure_pa,
            exponent: d.polytropic_exponent,
            ambient_pa: d.ambient_pressure_pa,
        }
    }

    /// The axial force of gas-spring `leg` at absolute pressure `p` (N).
    pub fn force(&self, p: f64, leg: &Leg) -> f64 {
        match &leg.actuator {
            Some(ActuatorDescription::GasSpring { area_m2, .. }) => (p - self.ambient_pa) * area_m2,
            _ => 0.0,
        }
    }
}

/// The absolute pressure of every group at the strokes `kin` holds.
pub fn pressures(model: &Platform, dm: &DynamicsModel, kin: &KinematicsData, out: &mut [f64]) {
    for (k, g) in dm.gas.iter().enumerate() {
        let mut v = g.volume_m3;
        for (i, leg) in model.legs.iter().enumerate() {
            if dm.gas_of_leg[i] == Some(k) {
                if let Some(ActuatorDescription::GasSpring { area_m2, .. }) = &leg.actuator {
                    v += area_m2 * (kin.legs[i].length - leg.min_length_m);
                }
            }
        }
        out[k] = g.pressure_pa * (g.volume_m3 / v).powf(g.exponent);
    }
}
