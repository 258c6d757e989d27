//! What the tube took of each margin: per leg limit, the sample where the least was left.

use serde::Serialize;
use utoipa::ToSchema;

use super::super::intervals::ViolationKind;
use super::super::legs::{LEG_KINDS, LegMonitors};
use super::screen::{self, LegFloors, SampleBound, Screen};
use super::{TrackingError, Tube};
use crate::ground::error::Result;
use crate::ground::pose::Motion;
use crate::model::Platform;
use crate::model::kinematics::{LegExcess, LegState};

/// How much of one limit's margin the tube used, where it left the least (at the samples).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TubeUse {
    pub kind: ViolationKind,
    /// 1-based leg number.
    pub leg: usize,
    pub leg_name: String,
    /// The sample where the least margin was left (s).
    pub time_s: f64,
    /// The commanded motion's margin there (in `unit`).
    pub margin_commanded: f64,
    /// What the tube took of it (in `unit`).
    pub allowance: f64,
    /// margin_commanded - allowance: negative when some motion in the tube breaks the limit.
    pub margin_in_tube: f64,
    /// allowance / margin_commanded, when the commanded margin is positive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub share: Option<f64>,
    pub unit: &'static str,
}

/// The condition number in the tube, at the sample where its bound over
/// the tube came nearest the limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct TubeCondition {
    /// That sample (s).
    pub time_s: f64,
    /// The commanded motion's condition number there (1).
    pub commanded: f64,
    /// Its bound over every pose in the tube there (1): above `limit`, some pose in the tube
    /// may be too near a singularity.
    pub in_tube: f64,
    /// The platform's condition-number limit (1).
    pub limit: f64,
}

/// What the tube did to a check.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct TubeReport {
    /// The tracking error the check allowed for.
    pub tracking_error: TrackingError,
    /// Per leg limit: the leg and sample where the least margin was left in the tube.
    pub limits: Vec<TubeUse>,
    /// The condition number in the tube.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub condition: Option<TubeCondition>,
    /// Quantities the tube widens for part of the tracking error: the force limits, widened
    /// over every acceleration in the tube and each leg's rate range (its friction and
    /// force-speed curve), but taken at the commanded pose and velocity otherwise.
    pub partly_widened: Vec<ViolationKind>,
    /// Quantities the tube does not widen: checked on the commanded motion only.
    pub commanded_only: Vec<ViolationKind>,
}

/// Where one limit of one leg had the least margin in the tube: (score, x, time), the
/// least score kept. Strokes and rates: (margin left, allowance); joint angles: (the widened
/// angle's cosine, the commanded one's), turned into angles only for the report.
pub(in crate::analysis::check) type Least = (f64, f64, f64);

/// The tube of a check with what it has measured so far.
pub(in crate::analysis::check) struct TubeCheck {
    pub tube: Tube,
    pub input: TrackingError,
    /// Per leg, per `LEG_KINDS` entry.
    pub least: Vec<[Least; 6]>,
    /// The largest bound on the condition number over the tube so far.
    pub condition: Option<TubeCondition>,
    limit: f64,
    /// Per leg, the screen's floors from `least` (`floor`).
    floors: Vec<LegFloors>,
    /// Per leg, the cosines of its joints' angle limits (minus infinity for none).
    angle_cos: Vec<[f64; 2]>,
    /// The screen at the samples, where its premises hold (`screen`).
    screen: Option<Screen>,
    /// Its bound at the sample the legs are stepped at (`set_motion`).
    sample: Option<SampleBound>,
}

impl TubeCheck {
    pub fn new(input: &TrackingError, model: &Platform) -> Result<Self> {
        let tube = Tube::new(input, model)?;
        let floors = (tube.deltas_m.iter())
            .map(|&delta_m| LegFloors {
                excess: [0.0; 4],
                cos: [0.0; 2],
                delta_m,
            })
            .collect();
        let mut tc = Self {
            screen: Screen::new(&tube, model),
            tube,
            input: *input,
            least: vec![[(f64::INFINITY, 0.0, 0.0); 6]; model.legs.len()],
            floors,
            angle_cos: (model.legs.iter())
                .map(|l| [l.base_joint.max_angle_cos, l.platform_joint.max_angle_cos])
                .collect(),
            condition: None,
            limit: model.singularity_limit,
            sample: None,
        };
        tc.refresh_floors();
        Ok(tc)
    }

    /// The screen's floor of leg `i`'s limit `j` from its least score (see `Least`): a
    /// widened excess must stay at most 0 and at most minus the least margin; a widened
    /// cosine at least the limit's and the least noted, with 1e-12 for rounding
    /// (`screen::cos_stays_above`). A joint without a limit has no monitor and no note:
    /// every cosine passes.
    fn floor(&self, i: usize, j: usize) -> f64 {
        let least = self.least[i][j].0;
        match j {
            0..4 => (-least).min(0.0),
            _ if self.angle_cos[i][j - 4] == f64::NEG_INFINITY => f64::NEG_INFINITY,
            _ => self.angle_cos[i][j - 4].max(least) + 1e-12,
        }
    }

    fn refresh_floors(&mut self) {
        for i in 0..self.least.len() {
            for j in 0..6 {
                self.refresh_floor(i, j);
            }
        }
    }

    fn refresh_floor(&mut self, i: usize, j: usize) {
        let floor = self.floor(i, j);
        let f = &mut self.floors[i];
        match j {
            0..4 => f.excess[j] = floor,
            _ => f.cos[j - 4] = floor,
        }
    }

    /// The legs stepped next are those of a sample moving as `m`.
    #[inline]
    pub fn set_motion(&mut self, m: &Motion) {
        self.sample = self
            .screen
            .as_ref()
            .filter(|_| screen::screening())
            .map(|sc| sc.at(m));
    }

    /// Whether leg `i` at state `s` (commanded excesses `e`) of the sample given to
    /// `set_motion` is settled: its exact allowance could change no monitor and no note.
    #[inline]
    pub fn settles(&self, i: usize, s: &LegState, e: &LegExcess) -> bool {
        self.sample
            .as_ref()
            .is_some_and(|b| screen::settles(b, s, e, &self.floors[i]))
    }

    /// The largest bound over the tube so far (0 before the first).
    pub fn widest_condition(&self) -> f64 {
        self.condition.map_or(0.0, |c| c.in_tube)
    }

    /// Note the condition number `commanded` at `t` and its bound `in_tube` over the tube.
    pub fn note_condition(&mut self, in_tube: f64, commanded: f64, t: f64) {
        if in_tube > self.widest_condition() || self.condition.is_none() {
            self.condition = Some(TubeCondition {
                time_s: t,
                commanded,
                in_tube,
                limit: self.limit,
            });
        }
    }

    /// These notes followed by `later`'s, of the samples right after: what noting both
    /// would keep (the earlier on a tie).
    pub fn then(&mut self, later: &TubeCheck) {
        for (a, b) in self.least.iter_mut().zip(&later.least) {
            for (slot, &l) in a.iter_mut().zip(b) {
                if l.0 < slot.0 {
                    *slot = l;
                }
            }
        }
        if let Some(c) = later.condition {
            self.note_condition(c.in_tube, c.commanded, c.time_s);
        }
        self.refresh_floors();
    }

    /// Note leg `i`'s `score` of limit `j` at `t` (see `Least`).
    #[inline]
    pub fn note(&mut self, i: usize, j: usize, score: f64, x: f64, t: f64) {
        let slot = &mut self.least[i][j];
        if score < slot.0 {
            *slot = (score, x, t);
            self.refresh_floor(i, j);
        }
    }
}

impl TubeCheck {
    /// The report: per leg limit, where the tube left the least margin, in the monitors'
    /// units.
    pub fn report(
        &self,
        monitors: &[LegMonitors],
        commanded_only: Vec<ViolationKind>,
        partly_widened: Vec<ViolationKind>,
    ) -> TubeReport {
        let mut limits = Vec::new();
        for (j, &kind) in LEG_KINDS.iter().enumerate() {
            let least = self
                .least
                .iter()
                .enumerate()
                .filter(|(_, l)| l[j].0 < f64::INFINITY)
                .min_by(|a, b| a.1[j].0.total_cmp(&b.1[j].0));
            let Some((i, l)) = least else { continue };
            let Some(info) = monitors[i].get(kind).map(|t| &t.info) else {
                continue;
            };
            let (score, x, time_s) = l[j];
            let (margin, allowance) = match kind {
                ViolationKind::BaseJointAngle | ViolationKind::PlatformJointAngle => {
                    let acos = |c: f64| c.clamp(-1.0, 1.0).acos();
                    (info.limit - acos(score), acos(score) - acos(x))
                }
                _ => (score, x),
            };
            let commanded = margin + allowance;
            limits.push(TubeUse {
                kind,
                leg: i + 1,
                leg_name: info.leg_name.clone().unwrap_or_default(),
                time_s,
                margin_commanded: commanded * info.scale,
                allowance: allowance * info.scale,
                margin_in_tube: margin * info.scale,
                share: (commanded > 0.0).then(|| allowance / commanded),
                unit: info.unit,
            });
        }
        TubeReport {
            tracking_error: self.input,
            limits,
            condition: self.condition,
            partly_widened,
            commanded_only,
        }
    }
}

impl TubeReport {
    /// "; in the tracking tube the least margin left is ...", for the summary line.
    pub(in crate::analysis::check) fn summary(&self) -> String {
        let least = self.limits.iter().min_by(|a, b| {
            let rel = |u: &TubeUse| u.margin_in_tube / u.margin_commanded.abs().max(1e-300);
            rel(a).total_cmp(&rel(b))
        });
        least.map_or(String::new(), |u| {
            format!(
                "; in the tracking tube {} {} keeps {:.4} {} of {:.4}",
                u.kind.label(),
                u.leg_name,
                u.margin_in_tube,
                u.unit,
                u.margin_commanded
            )
        })
    }
}
