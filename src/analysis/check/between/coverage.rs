//! What a verdict covers: per monitored quantity, certified over every instant, violated,
//! undecided between some samples, or checked at the samples only.

use serde::Serialize;
use utoipa::ToSchema;

use super::super::intervals::{MonitorInfo, ViolationKind};
use super::super::legs::LEG_KINDS;
use super::super::legs::LegMonitors;
use crate::trajectory::interpolant::InterpolantKind;

/// How much of the motion the verdict covers.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, ToSchema, strum::IntoStaticStr,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum CoverageLevel {
    /// Every monitored quantity holds (or is violated) at every instant of the motion
    /// between the first and the last sample, not only at the samples.
    Certified,
    /// At least one quantity was checked at the samples only, or is undecided between
    /// some of them (`reason` says which).
    Samples,
}

/// What is known of one monitored quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum CoverageStatus {
    /// Within its limit at every instant.
    Certified,
    /// Beyond its limit somewhere (at a sample or between samples: see the violations).
    Violated,
    /// Within at the samples; between some samples neither proven nor refuted.
    Undecided,
    /// Checked at the samples only.
    Samples,
}

/// The bound left where a quantity stayed undecided.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Undecided {
    /// 1-based leg number; absent for the condition number.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    /// Near this time (s).
    pub time_s: f64,
    /// The largest upper bound on the excess left there (in `unit`); the true excess may be
    /// anything up to it, or none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub excess_bound: Option<f64>,
    pub unit: &'static str,
}

/// One monitored quantity's coverage.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct QuantityCoverage {
    pub kind: ViolationKind,
    pub status: CoverageStatus,
    /// Steps whose first bound did not decide and that were bisected.
    #[serde(skip_serializing_if = "is_zero")]
    pub refined_steps: usize,
    /// Steps left undecided after bisection.
    #[serde(skip_serializing_if = "is_zero")]
    pub undecided_steps: usize,
    /// The worst of them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub undecided: Option<Undecided>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// What the verdict covers.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Coverage {
    pub level: CoverageLevel,
    /// The motion assumed between samples, when the check looked between them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interpolant: Option<InterpolantKind>,
    /// Why the level is `samples`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub quantities: Vec<QuantityCoverage>,
}

/// One leg limit's findings between samples.
#[derive(Debug, Clone, Copy, Default)]
pub(in crate::analysis::check) struct LegKindStats {
    pub refined_steps: usize,
    pub undecided_steps: usize,
    /// (0-based leg, time, bound) of the largest bound left undecided.
    worst: Option<(usize, f64, f64)>,
}

impl LegKindStats {
    /// These findings followed by `later`'s, the steps right after: as if one search had
    /// made both (the worst the earlier on a tie).
    pub(super) fn then(&mut self, later: &LegKindStats) {
        self.refined_steps += later.refined_steps;
        self.undecided_steps += later.undecided_steps;
        if let Some(w) = later.worst
            && self.worst.is_none_or(|s| !(w.2 <= s.2))
        {
            self.worst = Some(w);
        }
    }

    pub(super) fn undecided(&mut self, leg: usize, t: f64, bound: f64) {
        self.undecided_steps += 1;
        if self.worst.is_none_or(|w| !(bound <= w.2)) {
            self.worst = Some((leg, t, bound));
        }
    }
}

/// The search's findings, or why there was none.
pub(in crate::analysis::check) enum Findings {
    Searched {
        interpolant: InterpolantKind,
        stats: Box<[LegKindStats; 6]>,
        monitors: Vec<LegMonitors>,
        /// The condition number's findings and violations between samples.
        singularity: (LegKindStats, usize),
    },
    NotSearched(String),
}

impl Findings {
    /// The condition number was searched between samples.
    pub fn searched_singularity(&self) -> bool {
        matches!(self, Findings::Searched { .. })
    }
}

impl Coverage {
    /// From the sampled leg monitors, the search between samples, and the quantities
    /// checked at samples only with whether each was violated.
    pub(in crate::analysis::check) fn assemble(
        sampled: &[LegMonitors],
        singular_at_samples: bool,
        findings: Findings,
        samples_only: &[(ViolationKind, bool)],
    ) -> Coverage {
        let (interpolant, mut reasons) = match &findings {
            Findings::Searched { interpolant, .. } => (Some(*interpolant), Vec::new()),
            Findings::NotSearched(why) => (None, vec![why.clone()]),
        };
        let mut quantities = leg_quantities(sampled, &findings);
        if let Findings::Searched {
            singularity: (st, found),
            ..
        } = &findings
        {
            let kind = ViolationKind::Singularity;
            quantities.push(leg_coverage(
                kind,
                singular_at_samples || *found > 0,
                st,
                |_| None,
            ));
        }
        let undecided: Vec<&str> = quantities
            .iter()
            .filter(|q| q.status == CoverageStatus::Undecided)
            .map(|q| q.kind.label())
            .collect();
        if !undecided.is_empty() {
            reasons.push(format!(
                "undecided between samples: {}",
                undecided.join(", ")
            ));
        }
        let only: Vec<&str> = samples_only.iter().map(|(k, _)| k.label()).collect();
        if !only.is_empty() {
            reasons.push(format!("checked at samples only: {}", only.join(", ")));
        }
        quantities.extend(samples_only.iter().map(|&(k, v)| samples(k, v)));
        let certified = quantities.iter().all(|q| {
            matches!(
                q.status,
                CoverageStatus::Certified | CoverageStatus::Violated
            )
        });
        Coverage {
            level: if certified && interpolant.is_some() {
                CoverageLevel::Certified
            } else {
                CoverageLevel::Samples
            },
            interpolant,
            reason: (!reasons.is_empty()).then(|| reasons.join("; ")),
            quantities,
        }
    }
}

/// The leg limits' coverage: violated at samples or between them, or what the search left.
fn leg_quantities(sampled: &[LegMonitors], findings: &Findings) -> Vec<QuantityCoverage> {
    let mut quantities = Vec::new();
    for (j, &kind) in LEG_KINDS.iter().enumerate() {
        let mut present = false;
        let mut violated = false;
        for t in sampled.iter().filter_map(|m| m.get(kind)) {
            present = true;
            violated |= t.count() > 0;
        }
        if !present {
            continue;
        }
        quantities.push(match findings {
            Findings::Searched {
                stats, monitors, ..
            } => {
                let found = monitors
                    .iter()
                    .any(|m| m.get(kind).is_some_and(|t| t.count() > 0));
                leg_coverage(kind, violated || found, &stats[j], |leg| {
                    monitors[leg].get(kind).map(|t| &t.info)
                })
            }
            Findings::NotSearched(_) => samples(kind, violated),
        });
    }
    quantities
}

fn samples(kind: ViolationKind, violated: bool) -> QuantityCoverage {
    QuantityCoverage {
        kind,
        status: if violated {
            CoverageStatus::Violated
        } else {
            CoverageStatus::Samples
        },
        refined_steps: 0,
        undecided_steps: 0,
        undecided: None,
    }
}

/// One limit's coverage from its findings; `info` gives leg i's monitor (its unit and
/// scale), none for the pose's.
fn leg_coverage<'a>(
    kind: ViolationKind,
    violated: bool,
    st: &LegKindStats,
    info: impl Fn(usize) -> Option<&'a MonitorInfo>,
) -> QuantityCoverage {
    let status = if violated {
        CoverageStatus::Violated
    } else if st.undecided_steps > 0 {
        CoverageStatus::Undecided
    } else {
        CoverageStatus::Certified
    };
    let undecided = st.worst.filter(|_| !violated).map(|(leg, t, bound)| {
        let info = info(leg);
        let (unit, scale) = info.map_or(("1", 1.0), |i| (i.unit, i.scale));
        Undecided {
            leg: info.map(|_| leg + 1),
            time_s: t,
            excess_bound: bound.is_finite().then_some(bound * scale),
            unit,
        }
    });
    QuantityCoverage {
        kind,
        status,
        refined_steps: st.refined_steps,
        undecided_steps: st.undecided_steps,
        undecided,
    }
}
