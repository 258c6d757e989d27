//! Force monitors of a check with dynamics: per leg the required (or, for gas springs, the
//! produced) axial force at every sample, its push and pull peaks, and the intervals where an
//! actuator would have to exceed its push or pull capacity (BRIEF sections 4 and 5).

use serde::Serialize;
use utoipa::ToSchema;

use super::intervals::{MonitorInfo, Sink, Tracker, ViolationKind};
use crate::dynamics::{self, DynamicsData, DynamicsModel};
use crate::kinematics::KinematicsData;
use crate::model::Platform;
use crate::pose::Motion;

/// Force extremes of one leg.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LegForces {
    pub leg: usize,
    pub name: String,
    /// Driven (force required) or passive (force produced by the gas spring).
    pub actuated: bool,
    /// Largest push (compression) force, f > 0 (N); 0 when the leg only pulls.
    pub max_push_n: f64,
    pub max_push_time_s: f64,
    /// Largest pull (tension) force, as a positive number (N); 0 when the leg only pushes.
    pub max_pull_n: f64,
    pub max_pull_time_s: f64,
    /// Push and pull capacity of the actuator (N), when its data give one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_push_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub capacity_pull_n: Option<f64>,
    /// capacity - peak (N); negative when exceeded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin_push_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin_pull_n: Option<f64>,
}

/// Pressure range of a gas group (Pa, absolute).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct GasRange {
    pub group: String,
    pub min_pressure_pa: f64,
    pub max_pressure_pa: f64,
}

/// The dynamic part of a report.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DynamicsSummary {
    /// Mass of platform and payload together (kg).
    pub moving_mass_kg: f64,
    /// Legs without mass data, treated as massless.
    pub massless_legs: Vec<String>,
    pub legs: Vec<LegForces>,
    pub gas: Vec<GasRange>,
    /// Samples where the force system was singular (no finite forces); those samples are
    /// left out of the force peaks and are singularity violations.
    pub singular_samples: usize,
    /// Advice: per gas group, the reservoir pressure that would leave the least static load
    /// on the actuated legs at the neutral pose with this payload.
    pub precharge: Vec<crate::dynamics::Precharge>,
}

pub(super) struct ForceMonitors<'a> {
    dm: &'a DynamicsModel,
    pub data: DynamicsData,
    push: Vec<Option<Tracker>>,
    pull: Vec<Option<Tracker>>,
    peaks: Vec<[(f64, f64); 2]>,
    gas: Vec<(f64, f64)>,
    singular: usize,
}

impl<'a> ForceMonitors<'a> {
    pub fn new(model: &Platform, dm: &'a DynamicsModel) -> Self {
        let tracker = |i: usize, kind, limit: Option<f64>| {
            limit.map(|limit| {
                Tracker::new(MonitorInfo {
                    kind,
                    leg: Some(i + 1),
                    leg_name: Some(model.legs[i].name.clone()),
                    limit,
                    unit: "N",
                    scale: 1.0,
                    hard_excess: None,
                })
            })
        };
        let caps: Vec<_> = model
            .legs
            .iter()
            .map(|l| l.capacity_n().filter(|_| l.actuated))
            .collect();
        Self {
            dm,
            data: DynamicsData::new(model, dm),
            push: (0..model.legs.len())
                .map(|i| tracker(i, ViolationKind::ForcePush, caps[i].map(|c| c.0)))
                .collect(),
            pull: (0..model.legs.len())
                .map(|i| tracker(i, ViolationKind::ForcePull, caps[i].map(|c| c.1)))
                .collect(),
            peaks: vec![[(0.0, 0.0); 2]; model.legs.len()],
            gas: vec![(f64::INFINITY, f64::NEG_INFINITY); dm.gas.len()],
            singular: 0,
        }
    }

    /// Solve the forces of this sample and feed the monitors; false if the system was singular.
    #[inline]
    pub fn step(
        &mut self,
        model: &Platform,
        m: &Motion,
        kin: &KinematicsData,
        t: f64,
        sink: &mut Sink,
    ) -> bool {
        if dynamics::inverse(model, self.dm, m, kin, &mut self.data).is_err() {
            self.singular += 1;
            return false;
        }
        for (i, &f) in self.data.forces.iter().enumerate() {
            let pk = &mut self.peaks[i];
            if f > pk[0].0 {
                pk[0] = (f, t);
            }
            if -f > pk[1].0 {
                pk[1] = (-f, t);
            }
            if let Some(tr) = &mut self.push[i] {
                let lim = tr.info.limit;
                tr.step(t, f, f - lim, sink);
            }
            if let Some(tr) = &mut self.pull[i] {
                let lim = tr.info.limit;
                tr.step(t, -f, -f - lim, sink);
            }
        }
        for (g, &p) in self.gas.iter_mut().zip(&self.data.gas_pressure) {
            g.0 = g.0.min(p);
            g.1 = g.1.max(p);
        }
        true
    }

    pub fn close(&mut self, sink: &mut Sink) {
        for tr in self.push.iter_mut().chain(self.pull.iter_mut()).flatten() {
            tr.close(sink);
        }
    }

    pub fn summary(&self, model: &Platform) -> DynamicsSummary {
        let legs = model
            .legs
            .iter()
            .enumerate()
            .map(|(i, leg)| {
                let [push, pull] = self.peaks[i];
                let cap = leg.capacity_n().filter(|_| leg.actuated);
                LegForces {
                    leg: i + 1,
                    name: leg.name.clone(),
                    actuated: leg.actuated,
                    max_push_n: push.0,
                    max_push_time_s: push.1,
                    max_pull_n: pull.0,
                    max_pull_time_s: pull.1,
                    capacity_push_n: cap.map(|c| c.0),
                    capacity_pull_n: cap.map(|c| c.1),
                    margin_push_n: cap.map(|c| c.0 - push.0),
                    margin_pull_n: cap.map(|c| c.1 - pull.0),
                }
            })
            .collect();
        DynamicsSummary {
            moving_mass_kg: self.dm.body.mass_kg,
            massless_legs: self
                .dm
                .massless_legs()
                .iter()
                .map(|&i| model.legs[i].name.clone())
                .collect(),
            legs,
            gas: self
                .dm
                .gas
                .iter()
                .zip(&self.gas)
                .map(|(g, r)| GasRange {
                    group: g.name.clone(),
                    min_pressure_pa: if r.0.is_finite() { r.0 } else { 0.0 },
                    max_pressure_pa: if r.1.is_finite() { r.1 } else { 0.0 },
                })
                .collect(),
            singular_samples: self.singular,
            precharge: (0..self.dm.gas.len())
                .filter_map(|k| dynamics::precharge(model, self.dm, k))
                .collect(),
        }
    }
}
