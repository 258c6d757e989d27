//! Local remedies, one per event: the largest amplitude scale over the event's window
//! (blended in and out over `LOCAL_RAMP_S`) at which the window passes, checked on the
//! window's samples alone; then one whole check with every remedy applied together.

use serde::Serialize;
use utoipa::ToSchema;

use super::Pair;
use crate::analysis::check::events::Event;
use crate::analysis::check::{CheckReport, ViolationKind};
use crate::ground::error::Result;
use crate::trajectory::{LocalScale, Trajectory};

/// The blend on either side of an event's window (s): long enough that easing a 0.5 m
/// offset by half adds under 0.5 m/s and 1.5 m/s^2, no longer than `EVENT_GAP_S` so that
/// it never reaches the next event.
pub const LOCAL_RAMP_S: f64 = 1.0;

/// Most events (start steps apart) for which local remedies are tried: a motion that fails
/// more often fails throughout, and the global scale is its answer.
pub const MAX_EVENT_REMEDIES: usize = 10;

/// A window longer than this share of the motion is no local matter: the global scale
/// answers it.
const MOST_OF_THE_MOTION: f64 = 0.5;

/// Why an event has no local remedy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum NoLocalRemedy {
    /// Only start steps: the soft start is the remedy.
    StartStep,
    /// Its window covers most of the motion: see the global amplitude scale.
    SpansTheMotion,
    /// More than `MAX_EVENT_REMEDIES` events: the motion fails throughout, see the global
    /// amplitude scale.
    TooManyEvents,
    /// Not even the neutral pose over the window (with its blends) passes.
    NoScalePasses,
}

/// The local remedy of one event.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct EventAdvice {
    /// Index into the report's `events`.
    pub event: usize,
    /// The largest scale of the offsets from neutral over the window, to 0.001, at which
    /// the window's samples pass every check (`scale`), with where it applies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub remedy: Option<LocalScale>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_remedy: Option<NoLocalRemedy>,
}

/// What the local remedies come to.
pub(super) struct Local {
    pub events: Vec<EventAdvice>,
    /// The whole check with every remedy applied passes; None when no event has one.
    pub together_pass: Option<bool>,
}

/// A remedy for each of `failed`'s events, then one whole check of them all together.
pub(super) fn remedies(pair: &mut Pair, tr: &Trajectory, failed: &CheckReport) -> Result<Local> {
    let mut events = Vec::with_capacity(failed.events.len());
    let mut window = Trajectory::default();
    let moving = failed.events.iter().filter(|e| !only_steps(e)).count();
    let too_many = moving > MAX_EVENT_REMEDIES;
    for (i, e) in failed.events.iter().enumerate() {
        let advice = match why_not(tr, failed, e, too_many) {
            Some(why) => EventAdvice {
                event: i,
                remedy: None,
                no_remedy: Some(why),
            },
            None => one(pair, tr, e, i, &mut window)?,
        };
        events.push(advice);
    }
    let scales: Vec<LocalScale> = events.iter().filter_map(|e| e.remedy).collect();
    // Together only when every event but start steps has a remedy: else it fails anyway.
    let all = events
        .iter()
        .all(|a| a.remedy.is_some() || a.no_remedy == Some(NoLocalRemedy::StartStep));
    let together_pass = if scales.is_empty() || !all {
        None
    } else {
        let n = pair.a.machine.platform.neutral;
        let all = |_: f64, out: &mut Trajectory| tr.scaled_locally_into(&n, &scales, out);
        Some(pair.a.passes_at(&all, 1.0)?)
    };
    Ok(Local {
        events,
        together_pass,
    })
}

fn only_steps(e: &Event) -> bool {
    e.kinds.iter().all(|k| *k == ViolationKind::StartStep)
}

/// Why event `e` gets no remedy tried, if it does not.
fn why_not(
    tr: &Trajectory,
    failed: &CheckReport,
    e: &Event,
    too_many: bool,
) -> Option<NoLocalRemedy> {
    let span = e.end_s - e.start_s + 2.0 * LOCAL_RAMP_S;
    if only_steps(e) {
        Some(NoLocalRemedy::StartStep)
    } else if too_many {
        Some(NoLocalRemedy::TooManyEvents)
    } else if span > MOST_OF_THE_MOTION * tr.duration_s().max(failed.duration_s) {
        Some(NoLocalRemedy::SpansTheMotion)
    } else {
        None
    }
}

/// The largest scale over event `e`'s window at which the window's samples pass.
fn one(
    pair: &mut Pair,
    tr: &Trajectory,
    e: &Event,
    i: usize,
    window: &mut Trajectory,
) -> Result<EventAdvice> {
    let at = |scale: f64| LocalScale {
        start_s: e.start_s,
        end_s: e.end_s,
        ramp_s: LOCAL_RAMP_S,
        scale,
    };
    // The window's samples alone: outside it the motion is unchanged and, events being
    // `EVENT_GAP_S` apart, within its limits.
    tr.window_into(e.start_s - LOCAL_RAMP_S, e.end_s + LOCAL_RAMP_S, window);
    let n = pair.a.machine.platform.neutral;
    let w: &Trajectory = window;
    let fill = |s: f64, out: &mut Trajectory| w.scaled_locally_into(&n, &[at(s)], out);
    let scale = super::largest_scale(pair, &fill)?;
    Ok(EventAdvice {
        event: i,
        remedy: scale.map(at),
        no_remedy: scale.is_none().then_some(NoLocalRemedy::NoScalePasses),
    })
}

/// "At 400.00 to 400.20 s (speed, driven by heave, 92 %): scale the motion there to
/// 61.3 % (blended over 1.0 s either side)".
pub(super) fn sentence(e: &Event, a: &EventAdvice) -> String {
    let mut out = format!(
        "at {:.2} to {:.2} s ({}",
        e.start_s,
        e.end_s,
        e.binding_kind.label()
    );
    if let Some(d) = &e.driven_by {
        out += &format!(
            ", driven by {} {:.0} %",
            <&str>::from(d.dof),
            100.0 * d.share
        );
    }
    out += "): ";
    out += &match (a.remedy, a.no_remedy) {
        (Some(r), _) => format!(
            "scale the motion there to {:.1} % (blended over {:.1} s either side)",
            100.0 * r.scale,
            r.ramp_s
        ),
        (None, Some(NoLocalRemedy::StartStep)) => "the soft start is its remedy".into(),
        (None, Some(NoLocalRemedy::SpansTheMotion)) => {
            "it spans most of the motion, see the global scale".into()
        }
        (None, Some(NoLocalRemedy::TooManyEvents)) => {
            "too many events, see the global scale".into()
        }
        (None, _) => "no local scale passes".into(),
    };
    out
}
