//! Force monitors of a check with dynamics: per leg the required (or, for gas springs, the
//! produced) axial force at every sample, its push and pull peaks, and the intervals where an
//! actuator would have to exceed its push or pull capacity (BRIEF sections 4 and 5).

use serde::Serialize;
use utoipa::ToSchema;

use super::feasible::{FeasibilityMonitor, FeasibilitySummary, HingeMonitor, HingeSummary};
use super::finite::NonFiniteMonitor;
use super::intervals::{MonitorInfo, Quantity, Sink, Tracker, ViolationKind};
use crate::description::ActuatorDescription;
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

/// The valve envelope of one hydraulic leg: the largest ratio of the flow its motion needs to
/// what the fully open valve passes at the load, Q = K_q sqrt(1 - P_L / P_s).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct ValveUse {
    pub leg: usize,
    pub name: String,
    /// Largest flow ratio (1 = on the valve parabola).
    pub max_flow_ratio: f64,
    pub max_time_s: f64,
}

/// The hydraulic supply along the trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SupplyUse {
    /// Largest total flow the hydraulic legs need (m^3/s), and when.
    pub peak_demand_m3_s: f64,
    pub peak_demand_time_s: f64,
    /// Pump delivery (m^3/s).
    pub pump_flow_m3_s: f64,
    /// Lowest supply pressure (Pa; 0 once the accumulators are empty), and when.
    pub min_pressure_pa: f64,
    pub min_pressure_time_s: f64,
    /// Least oil left in the accumulators (m^3) of the usable volume at supply pressure.
    pub min_oil_m3: f64,
    pub usable_oil_m3: f64,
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
    /// Hydraulic legs whose valve no-load flow is known.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub valves: Vec<ValveUse>,
    /// The platform's hydraulic supply, when described.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub supply: Option<SupplyUse>,
    /// The force distribution within the capacities (absent when `options.feasibility` is
    /// false).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasibility: Option<FeasibilitySummary>,
    /// Payload hinge reactions, lift-off margin and force-angle stability, when the payload
    /// has hinges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hinges: Option<HingeSummary>,
    /// The machine on its feet: floor reactions, lift-off margin and force-angle stability,
    /// when the platform describes its base supports.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_supports: Option<HingeSummary>,
}

/// Areas and pressures of a hydraulic leg's valve.
#[derive(Debug, Clone, Copy)]
struct Valve {
    bore_m2: f64,
    annulus_m2: f64,
    supply_pa: f64,
    no_load_flow_m3_s: f64,
}

impl Valve {
    /// Flow needed over flow available at this force and rate (f > 0 pushes, l' > 0 extends).
    fn ratio(&self, force: f64, rate: f64) -> f64 {
        // Extending: oil into the bore side against P_L = f / A_bore; retracting: into the
        // annulus against P_L = -f / A_annulus.
        let (area, load) = if rate >= 0.0 {
            (self.bore_m2, force / self.bore_m2)
        } else {
            (self.annulus_m2, -force / self.annulus_m2)
        };
        let need = area * rate.abs();
        let room = 1.0 - load / self.supply_pa;
        if need == 0.0 {
            return 0.0;
        }
        if room <= 0.0 {
            return crate::conditioning::SINGULAR; // no flow at all against this load
        }
        need / (self.no_load_flow_m3_s * room.sqrt())
    }
}

/// A leg's valve, its interval tracker, and its peak ratio with time.
type ValveMonitor = (Valve, Tracker, (f64, f64));

/// Oil bookkeeping of pumps and accumulators.
struct Supply {
    pump: f64,
    p0: f64,
    volume: f64,
    oil_max: f64,
    oil: f64,
    last_t: Option<f64>,
    tracker: Tracker,
    use_: SupplyUse,
}

pub(super) struct ForceMonitors<'a> {
    dm: &'a DynamicsModel,
    pub data: DynamicsData,
    push: Vec<Option<Tracker>>,
    pull: Vec<Option<Tracker>>,
    peaks: Vec<[(f64, f64); 2]>,
    gas: Vec<(f64, f64)>,
    singular: usize,
    valves: Vec<Option<ValveMonitor>>,
    supply: Option<Supply>,
    feasibility: Option<FeasibilityMonitor>,
    hinges: Option<HingeMonitor<'a>>,
    feet: Option<HingeMonitor<'a>>,
}

impl<'a> ForceMonitors<'a> {
    pub fn new(model: &Platform, d: super::Dynamics<'a>, feasibility: bool) -> Self {
        let dm = d.model;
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
                    binding_names: None,
                    limit_varies: model.legs[i].speed_dependent(),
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
            valves: model
                .legs
                .iter()
                .enumerate()
                .map(|(i, l)| match &l.actuator {
                    Some(ActuatorDescription::Hydraulic {
                        bore_area_m2,
                        annulus_area_m2,
                        supply_pressure_pa,
                        no_load_flow_m3_s: Some(q),
                        ..
                    }) if l.actuated => {
                        let v = Valve {
                            bore_m2: *bore_area_m2,
                            annulus_m2: *annulus_area_m2,
                            supply_pa: *supply_pressure_pa,
                            no_load_flow_m3_s: *q,
                        };
                        tracker(i, ViolationKind::ValveFlow, Some(1.0)).map(|mut t| {
                            t.info.unit = "1";
                            (v, t, (0.0, 0.0))
                        })
                    }
                    _ => None,
                })
                .collect(),
            supply: model.description.hydraulic_supply.as_ref().map(|h| {
                let oil_max = h.accumulator_volume_m3
                    * (1.0 - h.precharge_pa / h.supply_pressure_pa).max(0.0);
                let min_p = h.min_pressure_pa.unwrap_or(h.precharge_pa);
                Supply {
                    pump: h.pump_flow_m3_s,
                    p0: h.precharge_pa,
                    volume: h.accumulator_volume_m3,
                    oil_max,
                    oil: oil_max,
                    last_t: None,
                    tracker: Tracker::new(MonitorInfo {
                        kind: ViolationKind::SupplyPressure,
                        leg: None,
                        leg_name: None,
                        limit: min_p,
                        unit: "Pa",
                        scale: 1.0,
                        hard_excess: None,
                        binding_names: None,
                        limit_varies: false,
                    }),
                    use_: SupplyUse {
                        peak_demand_m3_s: 0.0,
                        peak_demand_time_s: 0.0,
                        pump_flow_m3_s: h.pump_flow_m3_s,
                        min_pressure_pa: h.supply_pressure_pa,
                        min_pressure_time_s: 0.0,
                        min_oil_m3: oil_max,
                        usable_oil_m3: oil_max,
                    },
                }
            }),
            feasibility: feasibility
                .then(|| FeasibilityMonitor::new(&dm.program, ViolationKind::ForceDistribution)),
            hinges: d
                .hinges
                .map(|h| HingeMonitor::new(h, ViolationKind::PayloadHinges)),
            feet: d
                .feet
                .map(|h| HingeMonitor::new(h, ViolationKind::BaseSupports)),
        }
    }

    /// Flow demand of the hydraulic legs, and the accumulators' answer to it.
    fn step_supply(
        &mut self,
        model: &Platform,
        kin: &KinematicsData,
        t: f64,
        sink: &mut Sink,
        finite: &mut NonFiniteMonitor,
    ) {
        let Some(sup) = &mut self.supply else { return };
        let demand: f64 = model
            .legs
            .iter()
            .zip(&kin.legs)
            .filter_map(|(l, s)| match &l.actuator {
                Some(ActuatorDescription::Hydraulic {
                    bore_area_m2,
                    annulus_area_m2,
                    ..
                }) if l.actuated => Some(if s.rate >= 0.0 {
                    bore_area_m2 * s.rate
                } else {
                    -annulus_area_m2 * s.rate
                }),
                _ => None,
            })
            .sum();
        let dt = sup.last_t.map_or(0.0, |last| t - last);
        sup.last_t = Some(t);
        // Pumps fill up to the relief at supply pressure; the legs draw what they need.
        sup.oil = (sup.oil + (sup.pump - demand) * dt).min(sup.oil_max);
        let pressure = if sup.oil >= 0.0 {
            sup.p0 * sup.volume / (sup.volume - sup.oil)
        } else {
            0.0
        };
        let u = &mut sup.use_;
        if demand > u.peak_demand_m3_s {
            u.peak_demand_m3_s = demand;
            u.peak_demand_time_s = t;
        }
        if pressure < u.min_pressure_pa {
            u.min_pressure_pa = pressure;
            u.min_pressure_time_s = t;
        }
        u.min_oil_m3 = u.min_oil_m3.min(sup.oil.max(0.0));
        if !pressure.is_finite() {
            finite.pose(Quantity::SupplyPressure);
        }
        let limit = sup.tracker.info.limit;
        sup.tracker.step(t, pressure, limit - pressure, sink);
        sup.oil = sup.oil.max(0.0);
    }

    /// Solve the forces of this sample and feed the monitors; false if the system was
    /// singular (no finite forces: a non-finite sample).
    #[inline]
    pub fn step(
        &mut self,
        model: &Platform,
        m: &Motion,
        kin: &KinematicsData,
        t: f64,
        sink: &mut Sink,
        finite: &mut NonFiniteMonitor,
    ) -> bool {
        self.data.set_time(self.dm, t);
        if dynamics::inverse(model, self.dm, m, kin, &mut self.data).is_err() {
            self.singular += 1;
            finite.pose(Quantity::Force);
            return false;
        }
        if let Some(fm) = &mut self.feasibility {
            let o = dynamics::distribute(model, self.dm, kin, &mut self.data);
            fm.step(&self.dm.program, &o, t, sink);
            if !fm.margins(&self.dm.program, &self.data.program, o.status.feasible(), t) {
                finite.pose(Quantity::CapacityMargin);
            }
        }
        if let Some(h) = &mut self.hinges {
            if !h.step_payload(self.dm, &self.data.external, m, t, sink) {
                finite.pose(Quantity::HingeReaction);
            }
        }
        if let Some(f) = &mut self.feet {
            if !f.step_feet(model, self.dm, &self.data.external, m, kin, t, sink) {
                finite.pose(Quantity::SupportReaction);
            }
        }
        for (i, &f) in self.data.forces.iter().enumerate() {
            if !f.is_finite() {
                finite.leg(i, Quantity::Force);
            }
            let pk = &mut self.peaks[i];
            if f > pk[0].0 {
                pk[0] = (f, t);
            }
            if -f > pk[1].0 {
                pk[1] = (-f, t);
            }
            // The trackers' limit is the constant capacity unless the leg derates with speed.
            let derated = model.legs[i].derated_capacity(kin.legs[i].rate);
            if let Some(tr) = &mut self.push[i] {
                let lim = derated.map_or(tr.info.limit, |c| c.0);
                tr.step(t, f, f - lim, sink);
            }
            if let Some(tr) = &mut self.pull[i] {
                let lim = derated.map_or(tr.info.limit, |c| c.1);
                tr.step(t, -f, -f - lim, sink);
            }
        }
        for (g, &p) in self.gas.iter_mut().zip(&self.data.gas_pressure) {
            if !p.is_finite() {
                finite.pose(Quantity::GasPressure);
            }
            g.0 = g.0.min(p);
            g.1 = g.1.max(p);
        }
        for (i, v) in self.valves.iter_mut().enumerate() {
            if let Some((valve, tr, peak)) = v {
                let r = valve.ratio(self.data.forces[i], kin.legs[i].rate);
                if !r.is_finite() {
                    finite.leg(i, Quantity::ValveFlow);
                }
                if r > peak.0 {
                    *peak = (r, t);
                }
                tr.step(t, r, r - 1.0, sink);
            }
        }
        self.step_supply(model, kin, t, sink, finite);
        true
    }

    pub fn close(&mut self, sink: &mut Sink) {
        for tr in self.push.iter_mut().chain(self.pull.iter_mut()).flatten() {
            tr.close(sink);
        }
        for (_, tr, _) in self.valves.iter_mut().flatten() {
            tr.close(sink);
        }
        if let Some(s) = &mut self.supply {
            s.tracker.close(sink);
        }
        if let Some(f) = &mut self.feasibility {
            f.close(sink);
        }
        for h in self.hinges.iter_mut().chain(self.feet.iter_mut()) {
            h.close(sink);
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
            valves: self
                .valves
                .iter()
                .enumerate()
                .filter_map(|(i, v)| {
                    v.as_ref().map(|(_, _, peak)| ValveUse {
                        leg: i + 1,
                        name: model.legs[i].name.clone(),
                        max_flow_ratio: peak.0,
                        max_time_s: peak.1,
                    })
                })
                .collect(),
            supply: self.supply.as_ref().map(|s| s.use_.clone()),
            feasibility: self
                .feasibility
                .as_ref()
                .map(|f| f.summary(&self.dm.program)),
            hinges: self.hinges.as_ref().map(HingeMonitor::summary),
            base_supports: self.feet.as_ref().map(HingeMonitor::summary),
        }
    }
}
