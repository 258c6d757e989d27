//! The motion envelope, as a motion-base datasheet gives it, computed from the same model that
//! screens trajectories: per DOF and sign the largest excursion from neutral (others held
//! there) and what binds, the largest velocity and acceleration at neutral, the
//! amplitude-frequency chart (the largest sinusoid that passes a whole check at each
//! frequency), and the reachable set in pairs of DOF (combined motions, where single-DOF
//! figures mislead).
//!
//! Excursions and polygon radii: bracketing by steps, then bisection to `TRANSLATION_TOL_M`
//! or `ROTATION_TOL_DEG` on the quasi-static balance (`statics`): strokes, joint angles,
//! singularity, and with a payload the actuator capacities and the hinges. The limit is the
//! first loss of feasibility along the ray.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::analysis::check::{self, CheckOptions, RunLimits, Verdict, ViolationKind};
use crate::description::AngleUnit;
use crate::ground::budget::Budget;
use crate::ground::error::{Error, Result};
use crate::ground::pose::{Coords, DOF_NAMES, Dof};
use crate::ground::workers::{self, Workers};
use crate::model::kinematics::{self, KinematicsData, LegLimit};
use crate::physics::machine::Machine;
use crate::physics::state::{self, BindingReport};
use crate::physics::statics::Statics;
use crate::trajectory::Trajectory;

/// Bisection width of translational limits (m).
pub const TRANSLATION_TOL_M: f64 = 1e-4;
/// Bisection width of rotational limits (deg).
pub const ROTATION_TOL_DEG: f64 = 0.01;
/// Farthest a single-DOF search looks: translations (m), rotations (deg).
const REACH_M: f64 = 20.0;
const REACH_DEG: f64 = 90.0;
/// Samples per period of a trial sinusoid of the amplitude chart.
const SAMPLES_PER_PERIOD: f64 = 64.0;
/// Relative width at which the amplitude bisection stops.
const AMPLITUDE_TOL: f64 = 2e-3;

/// What the caller may choose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeOptions {
    /// Frequencies of the amplitude-frequency chart (Hz, increasing). Default 12 from 0.1 to
    /// 10 Hz, evenly on a log scale; empty: no chart.
    #[serde(default = "default_frequencies")]
    pub frequencies_hz: Vec<f64>,
    /// DOF pairs of the combined envelope. Default surge-pitch, sway-roll, heave-yaw (those
    /// of them the platform can move; a pivot's two DOF otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairs: Option<Vec<[Dof; 2]>>,
    /// Directions per combined polygon (8 to 360). Default 36.
    #[serde(default = "default_directions")]
    pub directions: usize,
}

fn default_frequencies() -> Vec<f64> {
    (0..12)
        .map(|i| 0.1 * 100f64.powf(i as f64 / 11.0))
        .collect()
}

/// The default pairs the platform's free DOF allow.
fn free_pairs(machine: &Machine) -> Vec<[Dof; 2]> {
    let free = machine.platform.free_dofs();
    let usual = [
        [Dof::Surge, Dof::Pitch],
        [Dof::Sway, Dof::Roll],
        [Dof::Heave, Dof::Yaw],
    ];
    let mut pairs: Vec<[Dof; 2]> = usual
        .into_iter()
        .filter(|p| free[p[0] as usize] && free[p[1] as usize])
        .collect();
    let f: Vec<usize> = (0..6).filter(|&k| free[k]).collect();
    if pairs.is_empty() && f.len() >= 2 {
        pairs.push([Dof::ALL[f[0]], Dof::ALL[f[1]]]);
    }
    pairs
}

fn default_directions() -> usize {
    36
}

impl Default for EnvelopeOptions {
    fn default() -> Self {
        Self {
            frequencies_hz: default_frequencies(),
            pairs: None,
            directions: default_directions(),
        }
    }
}

/// A limit and what sets it.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Limit {
    /// The value (m, deg, m/s, deg/s, m/s^2 or deg/s^2, as the field says).
    pub value: f64,
    /// What binds there; absent when the search reached its end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<BindingReport>,
}

/// One DOF's row of the datasheet. Translations in m, rotations in deg.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DofEnvelope {
    pub dof: Dof,
    /// Largest excursion from neutral in the positive and negative direction (both as
    /// magnitudes), the other DOF held at neutral.
    pub positive: Limit,
    pub negative: Limit,
    /// Largest rate at neutral (m/s or deg/s): the leg speed limits through the Jacobian.
    pub max_velocity: Limit,
    /// Largest acceleration at neutral, either sign (m/s^2 or deg/s^2): the leg acceleration
    /// limits through the Jacobian, and with a payload the actuator capacities.
    pub max_acceleration: Limit,
}

/// One point of the amplitude-frequency chart.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct AmplitudePoint {
    pub frequency_hz: f64,
    /// The largest amplitude of x = A sin(2 pi f t) (m or deg) whose whole check passes.
    pub amplitude: f64,
    /// The smallest of the three datasheet bounds: the excursion, v_max / w and a_max / w^2,
    /// with the rates at neutral. The checked amplitude may lie a little above or below it:
    /// the sinusoid reaches its extremes away from neutral, where the legs' lever arms and
    /// the gravity load differ.
    pub bound: f64,
    /// The first violation past the amplitude.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding: Option<ViolationKind>,
}

/// The chart of one DOF.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct AmplitudeChart {
    pub dof: Dof,
    pub points: Vec<AmplitudePoint>,
}

/// The reachable set in a pair of DOF: a polygon of radial limits.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Polygon {
    pub dofs: [Dof; 2],
    /// Vertices [first DOF, second DOF] (m or deg), one per direction, counterclockwise.
    pub vertices: Vec<[f64; 2]>,
}

/// The datasheet.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct EnvelopeReport {
    pub dofs: Vec<DofEnvelope>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub amplitude_frequency: Vec<AmplitudeChart>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub combined: Vec<Polygon>,
    /// Poses balanced (excursions and polygons) and whole checks run (the chart).
    pub poses_evaluated: usize,
    pub checks_run: usize,
}

/// SI per caller unit for DOF `k` (rotations in deg).
fn unit(k: usize) -> f64 {
    if k >= 3 { 1f64.to_radians() } else { 1.0 }
}

/// The limit along the ray `neutral + r d` (r >= 0; `d` in SI per unit, with unit steps
/// `step`), bracketed then bisected to `tol`: (r, binding).
fn ray(
    st: &mut Statics,
    neutral: &Coords,
    d: &Coords,
    step: f64,
    reach: f64,
    tol: f64,
) -> (f64, Option<BindingReport>) {
    let at = |r: f64| -> Coords { std::array::from_fn(|k| neutral[k] + r * d[k]) };
    let zero = [0.0; 6];
    if st.evaluate(&at(0.0), &zero, false).is_some() {
        let why = st.evaluate(&at(0.0), &zero, true);
        return (0.0, why.as_ref().map(BindingReport::from));
    }
    let (mut lo, mut hi) = (0.0, step);
    while st.evaluate(&at(hi), &zero, false).is_none() {
        if hi >= reach {
            return (reach, None);
        }
        lo = hi;
        hi = (hi + step).min(reach);
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if st.evaluate(&at(mid), &zero, false).is_none() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let why = st.evaluate(&at(hi), &zero, true);
    (lo, why.as_ref().map(BindingReport::from))
}

/// Unit vector of DOF `k`.
fn axis(k: usize) -> Coords {
    std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 })
}

/// One DOF's excursions both ways (in m or deg).
fn excursions(st: &mut Statics, machine: &Machine, k: usize) -> (Limit, Limit) {
    let model = &machine.platform;
    let stroke = model.legs.iter().map(|l| l.stroke_m()).fold(0.0, f64::max);
    let (step, reach, tol) = if k >= 3 {
        (1.0, REACH_DEG, ROTATION_TOL_DEG)
    } else {
        ((stroke / 20.0).max(1e-3), REACH_M, TRANSLATION_TOL_M)
    };
    let mut side = |sign: f64| {
        let d: Coords = std::array::from_fn(|j| if j == k { sign * unit(k) } else { 0.0 });
        let (r, binding) = ray(st, &model.neutral, &d, step, reach, tol);
        Limit { value: r, binding }
    };
    (side(1.0), side(-1.0))
}

/// Largest rate and acceleration of DOF `k` at neutral from the legs' limits: l' = J xi per
/// unit rate, l'' the same per unit acceleration at rest.
fn rate_limits(machine: &Machine, k: usize, kin: &mut KinematicsData) -> (Limit, Limit) {
    let model = &machine.platform;
    let (n, e, zero) = (model.neutral, axis(k), [0.0; 6]);
    // The leg whose limit allows the least: the first of the least, as a binding.
    let limit = |ratios: &mut dyn Iterator<Item = f64>, what: LegLimit| {
        let (v, who) =
            ratios.enumerate().fold(
                (f64::INFINITY, 0),
                |best, (i, r)| if r < best.0 { (r, i) } else { best },
            );
        Limit {
            value: v / unit(k),
            binding: v
                .is_finite()
                .then(|| BindingReport::from(&state::leg_limit(model, who, what))),
        }
    };
    kinematics::inverse(model, &model.motion(&n, &e, &zero), kin);
    let speeds = model.legs.iter().zip(&kin.legs);
    let v = limit(
        &mut speeds.map(|(l, s)| l.max_speed_m_s / s.rate.abs()),
        LegLimit::Speed,
    );
    kinematics::inverse(model, &model.motion(&n, &zero, &e), kin);
    let accelerations = model.legs.iter().zip(&kin.legs);
    let a = limit(
        &mut accelerations.map(|(l, s)| l.max_acceleration_m_s2 / s.acceleration.abs()),
        LegLimit::Acceleration,
    );
    (v, a)
}

/// The acceleration of DOF `k` at neutral the actuators can give (SI), both signs: the
/// smaller, by bracketing and bisection on the balance with that acceleration; `cap` bounds
/// the search (the kinematic limit).
fn force_acceleration(st: &mut Statics, machine: &Machine, k: usize, cap: f64) -> Option<Limit> {
    machine.dynamics.as_ref()?;
    let n = machine.platform.neutral;
    let mut best: Option<Limit> = None;
    for sign in [1.0, -1.0] {
        let qdd =
            |a: f64| -> Coords { std::array::from_fn(|j| if j == k { sign * a } else { 0.0 }) };
        if st.evaluate(&n, &qdd(cap), false).is_none() {
            continue;
        }
        let (mut lo, mut hi) = (0.0, cap);
        while hi - lo > 1e-4 * cap.max(1.0) {
            let mid = 0.5 * (lo + hi);
            if st.evaluate(&n, &qdd(mid), false).is_none() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let why = st.evaluate(&n, &qdd(hi), true);
        let why = why.as_ref().map(BindingReport::from);
        if best.as_ref().is_none_or(|b| lo / unit(k) < b.value) {
            best = Some(Limit {
                value: lo / unit(k),
                binding: why,
            });
        }
    }
    best
}

/// The datasheet rows of every free DOF.
fn table(
    machine: &Machine,
    workers: &Workers,
    budget: &Budget,
) -> Result<(Vec<DofEnvelope>, usize)> {
    let free = machine.platform.free_dofs();
    let dofs: Vec<usize> = (0..6).filter(|&k| free[k]).collect();
    let rows = workers::map(
        &dofs,
        workers,
        budget,
        || {
            (
                Statics::new(machine),
                KinematicsData::new(&machine.platform),
            )
        },
        |(st, kin), &k| {
            let before = st.evaluations;
            let (positive, negative) = excursions(st, machine, k);
            let (max_velocity, kin_acc) = rate_limits(machine, k, kin);
            let cap = kin_acc.value * unit(k);
            let max_acceleration = match force_acceleration(st, machine, k, cap) {
                Some(f) if f.value < kin_acc.value => f,
                _ => kin_acc,
            };
            Ok((
                DofEnvelope {
                    dof: Dof::ALL[k],
                    positive,
                    negative,
                    max_velocity,
                    max_acceleration,
                },
                st.evaluations - before,
            ))
        },
    )?;
    let evaluations = rows.iter().map(|r| r.1).sum();
    Ok((rows.into_iter().map(|r| r.0).collect(), evaluations))
}

/// x_k = A sin(2 pi f t) over one period and a quarter, sampled `SAMPLES_PER_PERIOD` a period.
fn sinusoid(machine: &Machine, k: usize, f: f64, amplitude: f64) -> Trajectory {
    let n = (1.25 * SAMPLES_PER_PERIOD).ceil() as usize + 1;
    let w = std::f64::consts::TAU * f;
    let a = amplitude * unit(k);
    let neutral = machine.platform.neutral;
    let mut tr = Trajectory::default();
    for i in 0..n {
        let t = i as f64 / (SAMPLES_PER_PERIOD * f);
        let (s, c) = (w * t).sin_cos();
        tr.time_s.push(t);
        tr.q.push(std::array::from_fn(|j| {
            neutral[j] + if j == k { a * s } else { 0.0 }
        }));
        tr.qd.push(std::array::from_fn(
            |j| if j == k { a * w * c } else { 0.0 },
        ));
        tr.qdd.push(std::array::from_fn(|j| {
            if j == k { -a * w * w * s } else { 0.0 }
        }));
    }
    tr.derivatives = Some(crate::trajectory::DerivativeSource::Analytic);
    // A steady sinusoid: what the machine sustains, not how it starts.
    tr.continues_motion = true;
    tr
}

/// The largest amplitude of DOF `k` at `f` whose whole check passes, bisected in
/// [0, 1.5 bound] (widened if that passes).
fn chart_point(
    machine: &Machine,
    row: &DofEnvelope,
    f: f64,
    budget: &Budget,
) -> Result<(AmplitudePoint, usize)> {
    let k = row.dof as usize;
    let w = std::f64::consts::TAU * f;
    let excursion = row.positive.value.min(row.negative.value);
    let bound = excursion
        .min(row.max_velocity.value / w)
        .min(row.max_acceleration.value / (w * w));
    // The chart's points are bisected on the samples (SAMPLES_PER_PERIOD a period), as the
    // datasheet's bounds are.
    let options = CheckOptions {
        tipover: false,
        advice: false,
        max_violations: 1,
        between_samples: false,
        ..CheckOptions::default()
    };
    let limits = RunLimits {
        budget: budget.clone(),
        max_series_rows: 0,
        workers: Workers::default(),
    };
    let mut runs = 0;
    // Some(kind) when the check fails (every failing check lists a violation).
    let mut check = |a: f64| -> Result<Option<ViolationKind>> {
        runs += 1;
        let r = check::run(
            machine,
            &sinusoid(machine, k, f, a),
            &options,
            AngleUnit::Deg,
            &limits,
        )?;
        Ok((r.verdict == Verdict::Fail).then(|| {
            r.violations
                .first()
                .map_or(ViolationKind::NonFinite, |v| v.kind)
        }))
    };
    let mut hi = (1.5 * bound).max(1e-9);
    let mut why = check(hi)?;
    while why.is_none() && hi < 1e3 * bound.max(1e-6) {
        hi *= 2.0;
        why = check(hi)?;
    }
    let mut lo = 0.0;
    while hi - lo > AMPLITUDE_TOL * hi {
        let mid = 0.5 * (lo + hi);
        match check(mid)? {
            None => lo = mid,
            Some(b) => {
                hi = mid;
                why = Some(b);
            }
        }
    }
    Ok((
        AmplitudePoint {
            frequency_hz: f,
            amplitude: lo,
            bound,
            binding: why,
        },
        runs,
    ))
}

/// One polygon: the radial limit per direction in the plane of `pair`, each DOF scaled by
/// its own single-DOF reach so that the directions spread evenly over the shape.
fn polygon(
    st: &mut Statics,
    machine: &Machine,
    rows: &[DofEnvelope],
    pair: [Dof; 2],
    n: usize,
) -> Polygon {
    let reach = |d: Dof| {
        rows.iter()
            .find(|r| r.dof == d)
            .map_or(1.0, |r| r.positive.value.max(r.negative.value).max(1e-6))
    };
    let (a, b) = (pair[0] as usize, pair[1] as usize);
    let (ra, rb) = (reach(pair[0]), reach(pair[1]));
    let tol = TRANSLATION_TOL_M.min(ROTATION_TOL_DEG) / ra.max(rb);
    let vertices = (0..n)
        .map(|j| {
            let th = std::f64::consts::TAU * j as f64 / n as f64;
            let (c, s) = (th.cos(), th.sin());
            let mut d = [0.0; 6];
            d[a] = c * ra * unit(a);
            d[b] = s * rb * unit(b);
            let (r, _) = ray(st, &machine.platform.neutral, &d, 0.05, 3.0, tol);
            [r * c * ra, r * s * rb]
        })
        .collect();
    Polygon {
        dofs: pair,
        vertices,
    }
}

/// Check the options.
fn validate(machine: &Machine, o: &EnvelopeOptions) -> Result<()> {
    let mut e = crate::ground::error::Errors::default();
    if o.frequencies_hz.len() > 200 {
        e.push("envelope.frequencies_hz", "at most 200 frequencies");
    }
    for (i, f) in o.frequencies_hz.iter().enumerate() {
        e.positive_bounded(&format!("envelope.frequencies_hz[{i}]"), *f, 1e3, "Hz");
    }
    if !(8..=360).contains(&o.directions) {
        e.push(
            "envelope.directions",
            format!("must be 8 to 360, got {}", o.directions),
        );
    }
    let free = machine.platform.free_dofs();
    for (i, p) in o.pairs.iter().flatten().enumerate() {
        if p[0] == p[1] || !free[p[0] as usize] || !free[p[1] as usize] {
            e.push(
                format!("envelope.pairs[{i}]"),
                format!(
                    "needs two different free DOF, got {}",
                    p.map(|d| DOF_NAMES[d as usize]).join(" and ")
                ),
            );
        }
    }
    e.finish(())
}

/// The whole datasheet of `machine`.
pub fn envelope(
    machine: &Machine,
    o: &EnvelopeOptions,
    workers: &Workers,
    budget: &Budget,
) -> Result<EnvelopeReport> {
    validate(machine, o)?;
    let (dofs, mut poses) = table(machine, workers, budget)?;
    let jobs: Vec<(usize, f64)> = (0..dofs.len())
        .flat_map(|i| o.frequencies_hz.iter().map(move |&f| (i, f)))
        .collect();
    budget.announce(jobs.len() as u64);
    let points = workers::map(
        &jobs,
        workers,
        budget,
        || (),
        |_, &(i, f)| {
            let p = chart_point(machine, &dofs[i], f, budget);
            budget.advance(1);
            p
        },
    )?;
    let checks_run = points.iter().map(|p| p.1).sum();
    let amplitude_frequency = dofs
        .iter()
        .enumerate()
        .filter(|_| !o.frequencies_hz.is_empty())
        .map(|(i, r)| AmplitudeChart {
            dof: r.dof,
            points: jobs
                .iter()
                .zip(&points)
                .filter(|(j, _)| j.0 == i)
                .map(|(_, p)| p.0.clone())
                .collect(),
        })
        .collect();
    let pairs = o.pairs.clone().unwrap_or_else(|| free_pairs(machine));
    let polys = workers::map(
        &pairs,
        workers,
        budget,
        || Statics::new(machine),
        |st, &pair| {
            let before = st.evaluations;
            let p = polygon(st, machine, &dofs, pair, o.directions);
            Ok((p, st.evaluations - before))
        },
    )?;
    poses += polys.iter().map(|p| p.1).sum::<usize>();
    if dofs.is_empty() {
        return Err(Error::invalid("platform", "the platform has no free DOF"));
    }
    Ok(EnvelopeReport {
        dofs,
        amplitude_frequency,
        combined: polys.into_iter().map(|p| p.0).collect(),
        poses_evaluated: poses,
        checks_run,
    })
}

#[cfg(test)]
mod tests;
