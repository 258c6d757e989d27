//! Force monitors of a check with dynamics: per leg the required (or, for gas springs, the
//! produced) axial force at every sample, its push and pull peaks, and the intervals where an
//! actuator would have to exceed its push or pull capacity (BRIEF sections 4 and 5).

use serde::Serialize;
use utoipa::ToSchema;

use super::feasible::{FeasibilityMonitor, FeasibilitySummary, HingeMonitor, HingeSummary};
use super::finite::NonFiniteMonitor;
use super::intervals::{MonitorInfo, Quantity, Sink, Tracker, ViolationKind};
use super::tube::{Tube, TubeUse, forces::ForceTube};
use crate::ground::pose::Motion;
use crate::model::kinematics::KinematicsData;
use crate::model::{Hydraulic, Platform, Supply};
use crate::physics::dynamics::hydraulics::Accumulators;
use crate::physics::dynamics::{self, DynamicsData, DynamicsModel};
use crate::physics::machine::Machine;
use crate::physics::state::StateData;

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
    pub precharge: Vec<crate::physics::dynamics::Precharge>,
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

/// A hydraulic leg's valve monitor: its interval tracker and its peak ratio with time.
struct ValveMonitor {
    valve: Hydraulic,
    tracker: Tracker,
    peak: (f64, f64),
}

/// The accumulators, their supply-pressure monitor and what the report gives of them.
struct SupplyMonitor {
    accumulators: Accumulators,
    tracker: Tracker,
    use_: SupplyUse,
}

impl SupplyMonitor {
    fn new(s: &Supply) -> Self {
        let accumulators = Accumulators::new(s);
        let oil = accumulators.usable_oil_m3();
        Self {
            accumulators,
            tracker: Tracker::new(MonitorInfo::new(
                ViolationKind::SupplyPressure,
                None,
                s.min_pressure_pa,
                "Pa",
            )),
            use_: SupplyUse {
                peak_demand_m3_s: 0.0,
                peak_demand_time_s: 0.0,
                pump_flow_m3_s: s.pump_flow_m3_s,
                min_pressure_pa: s.supply_pressure_pa,
                min_pressure_time_s: 0.0,
                min_oil_m3: oil,
                usable_oil_m3: oil,
            },
        }
    }

    /// The hydraulic legs' flow demand, and the accumulators' answer to it.
    #[inline]
    fn step(
        &mut self,
        model: &Platform,
        kin: &KinematicsData,
        t: f64,
        sink: &mut Sink,
        finite: &mut NonFiniteMonitor,
    ) {
        let demand: f64 = model
            .legs
            .iter()
            .zip(&kin.legs)
            .filter(|(l, _)| l.actuated)
            .filter_map(|(l, s)| l.actuator.hydraulic.map(|h| h.demand(s.rate)))
            .sum();
        let pressure = self.accumulators.step(t, demand);
        let u = &mut self.use_;
        if demand > u.peak_demand_m3_s {
            u.peak_demand_m3_s = demand;
            u.peak_demand_time_s = t;
        }
        if pressure < u.min_pressure_pa {
            u.min_pressure_pa = pressure;
            u.min_pressure_time_s = t;
        }
        u.min_oil_m3 = u.min_oil_m3.min(self.accumulators.oil_m3());
        if !pressure.is_finite() {
            finite.pose(Quantity::SupplyPressure);
        }
        let limit = self.tracker.info.limit;
        self.tracker.step(t, pressure, limit - pressure, sink);
    }
}

pub(super) struct ForceMonitors<'a> {
    dm: &'a DynamicsModel,
    push: Vec<Option<Tracker>>,
    pull: Vec<Option<Tracker>>,
    peaks: Vec<[(f64, f64); 2]>,
    gas: Vec<(f64, f64)>,
    singular: usize,
    valves: Vec<Option<ValveMonitor>>,
    supply: Option<SupplyMonitor>,
    feasibility: Option<FeasibilityMonitor>,
    hinges: Option<HingeMonitor<'a>>,
    feet: Option<HingeMonitor<'a>>,
    /// The push and pull limits widened by the tolerance tube, when the check has one.
    tube: Option<ForceTube>,
}

/// A force-capacity monitor of leg `i` at `limit` (N; the capacity at the peak when it
/// falls with speed).
fn force_tracker(model: &Platform, i: usize, kind: ViolationKind, limit: f64) -> Tracker {
    let leg = &model.legs[i];
    Tracker::new(MonitorInfo {
        limit_varies: leg.speed_dependent(),
        ..MonitorInfo::new(kind, Some((i, &leg.name)), limit, "N")
    })
}

/// The valve monitor of an actuated hydraulic leg whose no-load flow is known.
fn valve_monitor(model: &Platform, i: usize) -> Option<ValveMonitor> {
    let leg = &model.legs[i];
    let valve = leg
        .actuator
        .hydraulic
        .filter(|h| leg.actuated && h.no_load_flow_m3_s.is_some())?;
    Some(ValveMonitor {
        valve,
        tracker: Tracker::new(MonitorInfo::new(
            ViolationKind::ValveFlow,
            Some((i, &leg.name)),
            1.0,
            "1",
        )),
        peak: (0.0, 0.0),
    })
}

impl<'a> ForceMonitors<'a> {
    pub fn new(
        model: &Platform,
        machine: &'a Machine,
        dm: &'a DynamicsModel,
        feasibility: bool,
        tube: Option<&Tube>,
    ) -> Self {
        let caps: Vec<_> = model
            .legs
            .iter()
            .map(|l| l.capacity_n().filter(|_| l.actuated))
            .collect();
        let n = model.legs.len();
        Self {
            dm,
            push: (0..n)
                .map(|i| caps[i].map(|c| force_tracker(model, i, ViolationKind::ForcePush, c.0)))
                .collect(),
            pull: (0..n)
                .map(|i| caps[i].map(|c| force_tracker(model, i, ViolationKind::ForcePull, c.1)))
                .collect(),
            peaks: vec![[(0.0, 0.0); 2]; n],
            gas: vec![(f64::INFINITY, f64::NEG_INFINITY); dm.gas.len()],
            singular: 0,
            valves: (0..n).map(|i| valve_monitor(model, i)).collect(),
            supply: model.supply.as_ref().map(SupplyMonitor::new),
            feasibility: feasibility
                .then(|| FeasibilityMonitor::new(&dm.program, ViolationKind::ForceDistribution)),
            hinges: machine
                .hinges
                .as_ref()
                .map(|h| HingeMonitor::new(h, ViolationKind::PayloadHinges)),
            feet: machine
                .feet
                .as_ref()
                .map(|h| HingeMonitor::new(h, ViolationKind::BaseSupports)),
            tube: tube.map(|t| ForceTube::new(t, model, dm)),
        }
    }

    /// With a tube: this sample's widening of the push and pull limits, from its evaluated
    /// state of motion `m` (`solved`: its forces exist).
    #[inline]
    pub(crate) fn widen(&mut self, model: &Platform, m: &Motion, state: &StateData, solved: bool) {
        if let Some(ft) = self.tube.as_mut().filter(|_| solved) {
            ft.set_state(model, self.dm, m, state);
        }
    }

    /// With a tube: per force limit, where it left the least margin.
    pub(crate) fn tube_uses(&self, model: &Platform) -> Option<Vec<TubeUse>> {
        self.tube.as_ref().map(|ft| ft.uses(model))
    }

    /// This sample's payload hinges and base feet: least resting normal reaction (N) and
    /// force-angle measure (deg), for the series.
    pub(crate) fn supports_sample(&self) -> [Option<(Option<f64>, Option<f64>)>; 2] {
        [
            self.hinges.as_ref().map(HingeMonitor::sample),
            self.feet.as_ref().map(HingeMonitor::sample),
        ]
    }

    /// Feed the monitors with this sample's evaluated state (`solved`: its forces exist);
    /// false if the system was singular (no finite forces: a non-finite sample).
    #[inline]
    pub(crate) fn step(
        &mut self,
        model: &Platform,
        state: &StateData,
        solved: bool,
        t: f64,
        sink: &mut Sink,
        finite: &mut NonFiniteMonitor,
    ) -> bool {
        let Some(data) = state.dynamics.as_ref().filter(|_| solved) else {
            self.singular += 1;
            finite.pose(Quantity::Force);
            return false;
        };
        if let (Some(fm), Some(o)) = (&mut self.feasibility, &state.distribution) {
            fm.step(&self.dm.program, o, t, sink);
            if !fm.margins(&self.dm.program, &data.program, o.status.feasible(), t) {
                finite.pose(Quantity::CapacityMargin);
            }
        }
        if let (Some(h), Some(s)) = (&mut self.hinges, &state.hinges)
            && !h.step(s, t, sink)
        {
            finite.pose(Quantity::HingeReaction);
        }
        if let (Some(f), Some(s)) = (&mut self.feet, &state.feet)
            && !f.step(s, t, sink)
        {
            finite.pose(Quantity::SupportReaction);
        }
        self.step_legs(model, state, data, t, sink, finite);
        for (g, &p) in self.gas.iter_mut().zip(&data.gas_pressure) {
            if !p.is_finite() {
                finite.pose(Quantity::GasPressure);
            }
            g.0 = g.0.min(p);
            g.1 = g.1.max(p);
        }
        self.step_valves(&state.kin, data, t, sink, finite);
        if let Some(s) = &mut self.supply {
            s.step(model, &state.kin, t, sink, finite);
        }
        true
    }

    /// Per leg: force peaks, push and pull capacity at the leg's rate.
    #[inline]
    fn step_legs(
        &mut self,
        model: &Platform,
        state: &StateData,
        data: &DynamicsData,
        t: f64,
        sink: &mut Sink,
        finite: &mut NonFiniteMonitor,
    ) {
        for (i, &f) in data.forces.iter().enumerate() {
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
            let cap = state.capacity[i];
            if let Some(ft) = self.tube.as_mut() {
                let Some(cap) = cap.or_else(|| model.legs[i].capacity_n()) else {
                    continue;
                };
                let rate = state.kin.legs[i].rate;
                let worst = ft.worst(&model.legs[i], i, f, rate, cap);
                for (j, tr) in [&mut self.push[i], &mut self.pull[i]]
                    .into_iter()
                    .enumerate()
                {
                    let Some(tr) = tr else { continue };
                    ft.note(i, j, &worst[j], t);
                    tr.step(t, worst[j].value, worst[j].value - worst[j].limit, sink);
                }
                continue;
            }
            if let Some(tr) = &mut self.push[i] {
                let lim = cap.map_or(tr.info.limit, |c| c.0);
                tr.step(t, f, f - lim, sink);
            }
            if let Some(tr) = &mut self.pull[i] {
                let lim = cap.map_or(tr.info.limit, |c| c.1);
                tr.step(t, -f, -f - lim, sink);
            }
        }
    }

    /// Per hydraulic leg with a known valve: the flow ratio at this force and rate.
    #[inline]
    fn step_valves(
        &mut self,
        kin: &KinematicsData,
        data: &DynamicsData,
        t: f64,
        sink: &mut Sink,
        finite: &mut NonFiniteMonitor,
    ) {
        for (i, v) in self.valves.iter_mut().enumerate() {
            let Some(v) = v else { continue };
            let r = v
                .valve
                .flow_ratio(data.forces[i], kin.legs[i].rate)
                .unwrap_or(0.0);
            if !r.is_finite() {
                finite.leg(i, Quantity::ValveFlow);
            }
            if r > v.peak.0 {
                v.peak = (r, t);
            }
            v.tracker.step(t, r, r - 1.0, sink);
        }
    }

    pub fn close(&mut self, sink: &mut Sink) {
        for tr in self.push.iter_mut().chain(self.pull.iter_mut()).flatten() {
            tr.close(sink);
        }
        for v in self.valves.iter_mut().flatten() {
            v.tracker.close(sink);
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
            massless_legs: DynamicsModel::massless_legs(model)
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
                    v.as_ref().map(|v| ValveUse {
                        leg: i + 1,
                        name: model.legs[i].name.clone(),
                        max_flow_ratio: v.peak.0,
                        max_time_s: v.peak.1,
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
