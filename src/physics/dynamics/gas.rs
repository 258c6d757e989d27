//! Gas-spring legs on shared reservoirs (BRIEF section 4; the 6x3 report's pneumatics):
//! V = V_0 + sum_k A_k s_k over the group's legs, p = p_0 (V_0 / V)^n, f = (p - p_amb) A.

use crate::model::kinematics::{self, KinematicsData};
use crate::model::{GasGroup, Platform};

use super::{DynamicsData, DynamicsModel};

impl GasGroup {
    /// The axial force of a gas-spring leg of piston area `area_m2` at absolute pressure `p`
    /// (N).
    #[inline]
    pub fn force(&self, p: f64, area_m2: f64) -> f64 {
        (p - self.ambient_pa) * area_m2
    }
}

/// The absolute pressure of every group at the strokes `kin` holds.
pub(crate) fn pressures(
    model: &Platform,
    dm: &DynamicsModel,
    kin: &KinematicsData,
    out: &mut [f64],
) {
    for (k, g) in dm.gas.iter().enumerate() {
        let mut v = g.volume_m3;
        for (leg, s) in model.legs.iter().zip(&kin.legs) {
            if let Some(spring) = leg.actuator.gas_spring.filter(|sp| sp.group == Some(k)) {
                v += spring.area_m2 * (s.length - leg.min_length_m);
            }
        }
        out[k] = g.pressure_pa * (g.volume_m3 / v).powf(g.exponent);
    }
}

/// The reservoir pressure of a gas group that leaves the least static load on the actuated
/// legs at the neutral pose, for one payload.
#[derive(Debug, Clone, PartialEq, serde::Serialize, utoipa::ToSchema)]
pub struct Precharge {
    pub group: String,
    /// Absolute pressure at the group's reference volume (Pa).
    pub pressure_pa: f64,
    /// The same less the ambient pressure (Pa).
    pub gauge_pressure_pa: f64,
    /// Largest |force| left on an actuated leg at that pressure (N): zero when the gas springs
    /// can carry the static load alone.
    pub residual_force_n: f64,
}

/// The actuated legs' static forces are affine in the group's pressure p_0 (the gas force is
/// (p_0 (V_0/V)^n - p_amb) A): two solves give f = f_a + p_0 f_b, and the least-squares
/// p_0 = -(f_a . f_b) / (f_b . f_b).
pub fn precharge(model: &Platform, dm: &DynamicsModel, group: usize) -> Option<Precharge> {
    let m = model.at_rest(&model.neutral);
    let mut kin = KinematicsData::new(model);
    kinematics::inverse(model, &m, &mut kin);
    let forces_at = |p0: f64| -> Option<Vec<f64>> {
        let mut trial = dm.clone();
        trial.gas[group].pressure_pa = p0;
        let mut out = DynamicsData::new(model, &trial);
        super::inverse(model, &trial, &m, &kin, &mut out).ok()?;
        Some(model.actuated.iter().map(|&i| out.forces[i]).collect())
    };
    let g = &dm.gas[group];
    let (p1, p2) = (g.ambient_pa, g.ambient_pa + 1e6);
    let (f1, f2) = (forces_at(p1)?, forces_at(p2)?);
    let fb: Vec<f64> = f1
        .iter()
        .zip(&f2)
        .map(|(a, b)| (b - a) / (p2 - p1))
        .collect();
    let fa: Vec<f64> = f1.iter().zip(&fb).map(|(a, b)| a - b * p1).collect();
    let bb: f64 = fb.iter().map(|b| b * b).sum();
    if bb <= 0.0 {
        return None;
    }
    let p0 = -fa.iter().zip(&fb).map(|(a, b)| a * b).sum::<f64>() / bb;
    let residual = fa
        .iter()
        .zip(&fb)
        .map(|(a, b)| (a + b * p0).abs())
        .fold(0.0, f64::max);
    Some(Precharge {
        group: g.name.clone(),
        pressure_pa: p0,
        gauge_pressure_pa: p0 - g.ambient_pa,
        residual_force_n: residual,
    })
}
