//! Generalised natural frequencies of a platform at a pose (BRIEF section 8; Wang et al.,
//! J. Zhejiang Univ. Sci. A 10(1), 2009): the legs as springs, the moving parts as masses,
//! K_q phi = w^2 M_q phi in platform twist coordinates xi = [v; omega] at P's origin.
//!
//! - K_q = J^T K_l J, J the legs' Jacobian (rows [u_i, r_i x u_i]), K_l the leg-space
//!   stiffness: each leg's own k_i (oil columns at its stroke, or given) on the diagonal,
//!   and per gas reservoir the coupling n p / V a a^T, a_i the group's piston areas (from
//!   dp = -n p dV / V with V = V_0 + sum A_k s_k). Geometric stiffness (the static forces
//!   times the change of J) is left out, as in the source.
//! - M_q from `dynamics::mass_matrix`: platform, payload and both bodies of every leg.
//! - Solved through a Cholesky factor: M_q = L L^T, C = L^-1 K_q L^-T, C y = w^2 y,
//!   phi = L^-T y. A mode is labelled by the DOF with the largest share of its kinetic
//!   energy, phi_k (M_q phi)_k / (phi^T M_q phi).

use nalgebra::{Matrix6, SymmetricEigen, Vector6};
use serde::Serialize;
use utoipa::ToSchema;

use crate::ground::budget::Budget;
use crate::ground::error::{Error, Result};
use crate::ground::pose::{Coords, DOF_NAMES, Dof};
use crate::model::kinematics::{self, KinematicsData};
use crate::model::{Mobility, Platform};
use crate::physics::dynamics::{self, DynamicsModel};
use crate::trajectory::Trajectory;

/// One mode at a pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct Mode {
    pub frequency_hz: f64,
    /// The DOF with the largest share of the mode's kinetic energy.
    pub dominant: Dof,
    /// Each DOF's share of the kinetic energy (surge ... yaw), in [0, 1] and summing to 1:
    /// phi_k (M_q phi)_k / phi^T M_q phi, the cross terms of coupled DOF split evenly
    /// between them, which can leave a share a hair below 0; those are set to 0 and the
    /// rest scaled back to a sum of 1 (`energy_shares`).
    pub energy_share: [f64; 6],
    /// The mode shape as a twist [v (m/s); omega (rad/s)], scaled to unit kinetic energy
    /// (1/2 phi^T M_q phi = 1 J).
    pub shape: [f64; 6],
}

/// The immutable data of a modal analysis: which legs contribute how.
#[derive(Debug, Clone)]
pub struct Modal<'a> {
    model: &'a Platform,
    /// Platform and payload; gravity and external loads play no part.
    dm: &'a DynamicsModel,
}

/// The per-call workspace.
#[derive(Debug, Clone)]
pub struct ModalData {
    kin: KinematicsData,
    gas_pressure: Vec<f64>,
}

impl<'a> Modal<'a> {
    /// The analysis of `model` with the masses of `dm`; every actuated leg needs a stiffness
    /// (and the platform no pivot).
    pub fn new(model: &'a Platform, dm: &'a DynamicsModel) -> Result<(Self, ModalData)> {
        if !matches!(model.mobility, Mobility::Free) {
            return Err(Error::invalid(
                "platform.pivot",
                "natural frequencies are computed for platforms without a pivot",
            ));
        }
        let missing: Vec<String> = model
            .legs
            .iter()
            .enumerate()
            .filter(|(_, l)| l.stiffness.is_none() && l.actuator.gas_spring.is_none())
            .map(|(i, l)| format!("{} (legs[{i}])", l.name))
            .collect();
        if !missing.is_empty() {
            return Err(Error::invalid(
                "platform.legs",
                format!(
                    "natural frequencies need every leg's stiffness: give `stiffness` (oil \
                     columns of a hydraulic cylinder, or a value) for {}",
                    missing.join(", ")
                ),
            ));
        }
        if dm.body.mass_kg <= 0.0 {
            return Err(Error::invalid(
                "dynamics.payload",
                "natural frequencies need a moving mass: a payload or a platform body",
            ));
        }
        let data = ModalData {
            kin: KinematicsData::new(model),
            gas_pressure: vec![0.0; dm.gas.len()],
        };
        Ok((Self { model, dm }, data))
    }

    /// K_q at the pose whose kinematics `data.kin` holds.
    fn stiffness(&self, data: &mut ModalData) -> Matrix6<f64> {
        let model = self.model;
        dynamics::gas_pressures(model, self.dm, &data.kin, &mut data.gas_pressure);
        let mut k = Matrix6::zeros();
        let mut groups = vec![Vector6::zeros(); self.dm.gas.len()];
        for (leg, s) in model.legs.iter().zip(&data.kin.legs) {
            let j = Vector6::from(kinematics::jacobian_row(s));
            if let Some(st) = &leg.stiffness {
                let ki = st.at(s.length - leg.min_length_m, leg.stroke_m());
                k += j * j.transpose() * ki;
            }
            if let Some(g) = leg
                .actuator
                .gas_spring
                .and_then(|g| g.group.map(|k| (k, g)))
            {
                groups[g.0] += j * g.1.area_m2;
            }
        }
        for ((a, gas), p) in groups.iter().zip(&self.dm.gas).zip(&data.gas_pressure) {
            // V from p V^n = p_0 V_0^n.
            let v = gas.volume_m3 * (gas.pressure_pa / p).powf(1.0 / gas.exponent);
            k += a * a.transpose() * (gas.exponent * p / v);
        }
        k
    }

    /// The six modes at absolute pose `q` (SI), lowest first.
    pub fn modes(&self, q: &Coords, data: &mut ModalData) -> Result<[Mode; 6]> {
        let m = self.model.at_rest(q);
        kinematics::inverse(self.model, &m, &mut data.kin);
        let k = self.stiffness(data);
        let mq = dynamics::mass_matrix(self.model, &self.dm.body, &m.rotation, &data.kin);
        solve(&k, &mq)
    }
}

/// Each DOF's share of a mode's kinetic energy from its terms phi_k (M phi)_k, whose sum is
/// phi^T M phi: negative terms (cross-coupling, a few parts in 1e3 at most) count as 0, so
/// the shares read as proportions, each in [0, 1], summing to 1.
pub(crate) fn energy_shares(terms: &[f64; 6]) -> [f64; 6] {
    let positive = terms.map(|t| t.max(0.0));
    let total: f64 = positive.iter().sum();
    positive.map(|t| t / total)
}

/// The generalised eigenproblem K phi = w^2 M phi, through M's Cholesky factor.
pub(crate) fn solve(k: &Matrix6<f64>, m: &Matrix6<f64>) -> Result<[Mode; 6]> {
    let not_finite = || {
        Error::invalid(
            "",
            "the stiffness or mass at this pose is not a finite, positive-definite matrix",
        )
    };
    let chol = m.cholesky().ok_or_else(not_finite)?;
    let l_inv = chol.l().try_inverse().ok_or_else(not_finite)?;
    let c = l_inv * k * l_inv.transpose();
    let eig = SymmetricEigen::new((c + c.transpose()) * 0.5);
    let mut order: [usize; 6] = std::array::from_fn(|i| i);
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let modes = order.map(|j| {
        let phi = l_inv.transpose() * eig.eigenvectors.column(j);
        let mphi = m * phi;
        let energy = phi.dot(&mphi);
        let share = energy_shares(&std::array::from_fn(|d| phi[d] * mphi[d]));
        let dominant = (0..6)
            .max_by(|&a, &b| share[a].total_cmp(&share[b]))
            .unwrap_or(0);
        let scale = (2.0 / energy).sqrt();
        Mode {
            frequency_hz: eig.eigenvalues[j].max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
            dominant: Dof::ALL[dominant],
            energy_share: share,
            shape: std::array::from_fn(|d| phi[d] * scale),
        }
    });
    if modes.iter().any(|md| !md.frequency_hz.is_finite()) {
        return Err(not_finite());
    }
    Ok(modes)
}

/// "surge 19.85 Hz" for reports.
pub(crate) fn describe(m: &Mode) -> String {
    format!(
        "{} {:.2} Hz",
        DOF_NAMES[m.dominant as usize], m.frequency_hz
    )
}

/// Samples evaluated along a trajectory before the lowest is refined.
const ALONG: usize = 2000;

/// The lowest natural frequency along the trajectory: at every sample of a short one, else
/// at `ALONG` evenly spread samples and then every sample between the neighbours of the
/// lowest (the frequencies change slowly with the pose). (mode, time s).
pub fn lowest_along(
    modal: &Modal,
    data: &mut ModalData,
    tr: &Trajectory,
    budget: &Budget,
) -> Result<(Mode, f64)> {
    let n = tr.len();
    let stride = n.div_ceil(ALONG).max(1);
    let mut best: Option<(Mode, usize)> = None;
    let mut visit = |i: usize, best: &mut Option<(Mode, usize)>| -> Result<()> {
        let m = modal.modes(&tr.q[i], data)?[0];
        if best
            .as_ref()
            .is_none_or(|b| m.frequency_hz < b.0.frequency_hz)
        {
            *best = Some((m, i));
        }
        Ok(())
    };
    for i in (0..n).step_by(stride) {
        if i % (64 * stride) == 0 {
            budget.check()?;
        }
        visit(i, &mut best)?;
    }
    if stride > 1 {
        let at = best.as_ref().map_or(0, |b| b.1);
        for i in at.saturating_sub(stride)..(at + stride).min(n) {
            visit(i, &mut best)?;
        }
    }
    let (mode, i) = best.ok_or_else(|| Error::invalid("trajectory", "no samples"))?;
    Ok((mode, tr.time_s[i]))
}

#[cfg(test)]
mod tests;
