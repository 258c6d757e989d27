//! The charts of a check, from its report and series and the platform's limits.

use super::panel::{self, Level, Mark, Panel, Trace, YUnit};
use super::{Chart, ChartKind, polar, style};
use crate::analysis::check::{Series, Verdict, Violation, ViolationKind};
use crate::ground::error::{Error, Result};
use crate::model::Platform;
use crate::service::requests;
use crate::service::requests::Report;
use crate::trajectory::spectrum::Spectrum;

/// What the charts of a check are drawn from.
pub struct CheckInput<'a> {
    /// A report with its series (every sample, or every k-th of a very long one).
    pub report: &'a Report,
    pub platform: &'a Platform,
    /// The trajectory's acceleration spectrum (the frequencies chart).
    pub spectrum: Option<&'a Spectrum>,
    /// The six natural frequencies (Hz) where the lowest one occurs along the trajectory.
    pub natural_hz: Option<[f64; 6]>,
}

impl<'a> CheckInput<'a> {
    /// The charts' input of a check run with `requests::check_with(.., true)`, with the
    /// spectrum of its trajectory (without one, no frequencies chart: the modes are not
    /// computed either).
    pub fn of(checked: &'a requests::Checked, spectrum: Option<&'a Spectrum>) -> Self {
        Self {
            report: &checked.report,
            platform: &checked.machine.platform,
            spectrum,
            natural_hz: spectrum.is_some().then(|| checked.natural_hz()).flatten(),
        }
    }

    /// The charts this check can draw.
    pub fn available(&self) -> Vec<ChartKind> {
        ChartKind::CHECK
            .into_iter()
            .filter(|k| self.why_not(*k).is_none())
            .collect()
    }

    /// Why chart `kind` cannot be drawn for this check, if it cannot.
    fn why_not(&self, kind: ChartKind) -> Option<&'static str> {
        let s = self.report.check.series.as_ref()?;
        match kind {
            ChartKind::Strokes | ChartKind::Speeds => None,
            ChartKind::Forces if s.force_n.is_empty() => {
                Some("the forces chart needs dynamics: give a payload (or a platform body)")
            }
            ChartKind::Hinges if s.hinges.is_none() && s.base_supports.is_none() => {
                Some("the hinges chart needs payload hinges or base feet in the description")
            }
            ChartKind::Tipover if self.report.tipover.is_none() => {
                Some("the tip-over chart needs dynamics (a payload) and options.tipover")
            }
            ChartKind::Frequencies if self.natural_hz.is_none() || self.spectrum.is_none() => Some(
                "the frequencies chart needs every leg's stiffness, dynamics and a moving \
                 trajectory",
            ),
            ChartKind::Envelope | ChartKind::Polygons => {
                Some("a datasheet chart: POST /v1/envelope")
            }
            _ => None,
        }
    }
}

/// Which charts of a check to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wanted {
    /// This one; an error naming the field when the check has none.
    One(ChartKind),
    /// Every one this check has.
    All,
}

/// Draw chart `kind` of a check; an error naming `field` when this check has no such chart.
pub fn for_check(input: &CheckInput, kind: ChartKind, field: &str) -> Result<Chart> {
    if let Some(why) = input.why_not(kind) {
        return Err(Error::invalid(field, why));
    }
    let Some(s) = input.report.check.series.as_ref() else {
        return Err(Error::invalid(field, "the check kept no series"));
    };
    let r = input.report;
    let title = |what: &str, kinds: &[ViolationKind]| {
        let head = format!(
            "{} - {} - {what}",
            r.check.verdict.label().to_uppercase(),
            r.check.platform
        );
        let n = r
            .check
            .violations
            .iter()
            .filter(|v| kinds.contains(&v.kind))
            .count();
        match (kinds.is_empty(), r.check.violation_count) {
            (_, 0) => format!("{head} - no violation"),
            (true, all) => format!("{head} - {all} violation intervals in all"),
            (false, all) => format!("{head} - {n} of {all} violation intervals here"),
        }
    };
    let pass = Some(r.check.verdict == Verdict::Pass);
    let p = input.platform;
    match kind {
        ChartKind::Strokes => {
            let panels = strokes(p, r, s);
            let cols = if panels.len() > 6 { 3 } else { 2 };
            panel::draw(&title("leg strokes", STROKE), pass, &panels, cols, 300)
        }
        ChartKind::Speeds => panel::draw(
            &title("leg speeds and accelerations", RATE),
            pass,
            &rates(p, r, s),
            1,
            360,
        ),
        ChartKind::Forces => {
            let panels = forces(p, r, s);
            panel::draw(&title("actuator forces", FORCE), pass, &panels, 1, 420)
        }
        ChartKind::Hinges => {
            panel::draw(&title("supports", SUPPORT), pass, &supports(r, s), 1, 320)
        }
        ChartKind::Tipover => {
            let t = r.tipover.as_ref().expect("checked by why_not");
            polar::tipover(
                &format!(
                    "{} - {} - tip-over limit per tilt direction",
                    r.check.verdict.label().to_uppercase(),
                    r.check.platform
                ),
                pass,
                t,
            )
        }
        _ => frequencies(
            input,
            &title("natural frequencies and the trajectory's spectrum", &[]),
            pass,
        ),
    }
}

const STROKE: &[ViolationKind] = &[ViolationKind::StrokeMin, ViolationKind::StrokeMax];
const RATE: &[ViolationKind] = &[ViolationKind::Speed, ViolationKind::Acceleration];
const FORCE: &[ViolationKind] = &[
    ViolationKind::ForcePush,
    ViolationKind::ForcePull,
    ViolationKind::ForceDistribution,
    ViolationKind::ValveFlow,
];
const SUPPORT: &[ViolationKind] = &[ViolationKind::PayloadHinges, ViolationKind::BaseSupports];

/// The time intervals of the violations of `kinds` (of leg `leg` when given, else every).
fn intervals(r: &Report, kinds: &[ViolationKind], leg: Option<usize>) -> Vec<(f64, f64)> {
    let minimum = r.check.duration_s / style::COLUMNS as f64;
    r.check
        .violations
        .iter()
        .filter(|v: &&Violation| kinds.contains(&v.kind))
        .filter(|v| leg.is_none() || v.leg == leg)
        .map(|v| (v.start_s, v.end_s.max(v.start_s + minimum)))
        .collect()
}

fn time_range(r: &Report) -> (f64, f64) {
    (
        r.check.start_s,
        r.check.start_s + r.check.duration_s.max(1e-9),
    )
}

/// Column `leg` of a series' rows against time, mapped by `f`.
fn column(
    s: &Series,
    rows: &crate::analysis::check::Rows,
    leg: usize,
    f: impl Fn(f64) -> f64,
) -> Vec<(f64, f64)> {
    (0..rows.len())
        .map(|i| {
            (
                s.time_s[i],
                rows.row(i).get(leg).map_or(f64::NAN, |&v| f(v)),
            )
        })
        .collect()
}

/// One panel per leg: stroke against time, the margins shaded to the end stops.
fn strokes(p: &Platform, r: &Report, s: &Series) -> Vec<Panel> {
    p.legs
        .iter()
        .enumerate()
        .map(|(i, leg)| {
            let (lo, hi) = leg.usable_stroke_m;
            let full = leg.stroke_m();
            Panel {
                title: format!("leg {} ({})", i + 1, leg.name),
                x_label: "time (s)".into(),
                x_time: true,
                y_label: "stroke".into(),
                y_unit: YUnit::Metre,
                x_range: time_range(r),
                traces: vec![Trace::line(
                    "stroke",
                    column(s, &s.length_m, i, |l| l - leg.min_length_m),
                )],
                levels: vec![
                    Level {
                        value: 0.0,
                        label: "end stop".into(),
                        colour: style::END_STOP,
                    },
                    Level {
                        value: full,
                        label: String::new(),
                        colour: style::END_STOP,
                    },
                    Level::limit(lo, "usable stroke"),
                    Level::limit(hi, ""),
                ],
                margins: vec![(0.0, lo), (hi, full)],
                intervals: intervals(r, STROKE, Some(i + 1)),
                ..Panel::default()
            }
        })
        .collect()
}

/// Distinct ± limits, labelled once.
fn symmetric(values: impl Iterator<Item = f64>, label: &str) -> Vec<Level> {
    let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.iter()
        .enumerate()
        .flat_map(|(k, &x)| {
            let l = if k == 0 {
                label.to_string()
            } else {
                String::new()
            };
            [Level::limit(x, l), Level::limit(-x, "")]
        })
        .collect()
}

/// Speed and acceleration of every leg, against their limits.
fn rates(p: &Platform, r: &Report, s: &Series) -> Vec<Panel> {
    let panel =
        |title: &str, unit: &str, rows, limit: &dyn Fn(&crate::model::Leg) -> f64, kind| Panel {
            title: title.into(),
            x_label: "time (s)".into(),
            x_time: true,
            y_label: unit.into(),
            x_range: time_range(r),
            traces: (0..p.legs.len())
                .map(|i| Trace::line(format!("leg {}", i + 1), column(s, rows, i, |v| v)))
                .collect(),
            levels: symmetric(p.legs.iter().map(limit), "limit"),
            intervals: intervals(r, &[kind], None),
            include_zero: true,
            ..Panel::default()
        };
    vec![
        panel(
            "leg speed l'",
            "l' (m/s)",
            &s.rate_m_s,
            &|l| l.max_speed_m_s,
            ViolationKind::Speed,
        ),
        panel(
            "leg acceleration l''",
            "l'' (m/s^2)",
            &s.acceleration_m_s2,
            &|l| l.max_acceleration_m_s2,
            ViolationKind::Acceleration,
        ),
    ]
}

/// Leg forces against capacity (push > 0, pull < 0), and the valve locus where known.
fn forces(p: &Platform, r: &Report, s: &Series) -> Vec<Panel> {
    let mut traces: Vec<Trace> = (0..p.legs.len())
        .map(|i| Trace::line(format!("leg {}", i + 1), column(s, &s.force_n, i, |v| v)))
        .collect();
    let mut levels = Vec::new();
    let caps = p
        .legs
        .iter()
        .filter(|l| l.actuated && !l.speed_dependent())
        .filter_map(|l| l.capacity_n());
    let (mut push, mut pull): (Vec<f64>, Vec<f64>) = caps.unzip();
    for (v, sign, label) in [
        (&mut push, 1.0, "push capacity"),
        (&mut pull, -1.0, "pull capacity"),
    ] {
        v.sort_by(f64::total_cmp);
        v.dedup();
        levels.extend(
            v.iter()
                .enumerate()
                .map(|(k, &c)| Level::limit(sign * c, if k == 0 { label } else { "" })),
        );
    }
    for (i, leg) in p
        .legs
        .iter()
        .enumerate()
        .filter(|(_, l)| l.actuated && l.speed_dependent())
    {
        for (side, sign) in [(0, 1.0), (1, -1.0)] {
            let pts = column(s, &s.rate_m_s, i, |v| {
                leg.derated_capacity(v)
                    .map_or(f64::NAN, |c| sign * if side == 0 { c.0 } else { c.1 })
            });
            traces.push(Trace {
                name: if side == 0 {
                    format!("leg {} derated capacity", i + 1)
                } else {
                    String::new()
                },
                points: pts,
                mark: Mark::Line,
                colour: Some(style::DERATED),
            });
        }
    }
    let mut panels = vec![Panel {
        title: "actuator force (push > 0)".into(),
        x_label: "time (s)".into(),
        x_time: true,
        y_label: "force".into(),
        y_unit: YUnit::Newton,
        x_range: time_range(r),
        traces,
        levels,
        intervals: intervals(r, FORCE, None),
        include_zero: true,
        ..Panel::default()
    }];
    panels.extend(valves(p, s));
    panels
}

/// The load locus of every hydraulic leg with a known valve: load pressure over supply
/// against flow over no-load flow, with the parabola Q / Q_0 = sqrt(1 - P_L / P_s).
fn valves(p: &Platform, s: &Series) -> Option<Panel> {
    let legs: Vec<_> = p
        .legs
        .iter()
        .enumerate()
        .filter_map(|(i, l)| {
            l.actuator
                .hydraulic
                .filter(|h| l.actuated && h.no_load_flow_m3_s.is_some())
                .map(|h| (i, h))
        })
        .collect();
    if legs.is_empty() {
        return None;
    }
    let mut traces: Vec<Trace> = legs
        .iter()
        .map(|&(i, h)| Trace {
            name: format!("leg {}", i + 1),
            points: (0..s.force_n.len())
                .filter_map(|k| {
                    let f = *s.force_n.row(k).get(i)?;
                    h.load_point(f, s.rate_m_s.row(k)[i])
                })
                .collect(),
            mark: Mark::Dots,
            colour: None,
        })
        .collect();
    let parabola = (0..=200).map(|k| {
        let x = -1.0 + 2.0 * k as f64 / 200.0;
        (x, (1.0 - x).max(0.0).sqrt())
    });
    traces.push(Trace {
        name: "valve parabola".into(),
        points: parabola.collect(),
        mark: Mark::Line,
        colour: Some(style::LIMIT),
    });
    Some(Panel {
        title: "valve load locus (outside the parabola: the valve cannot pass the flow)".into(),
        x_label: "load pressure / supply pressure".into(),
        y_label: "flow / no-load flow".into(),
        x_range: (-1.0, 1.0),
        traces,
        include_zero: true,
        ..Panel::default()
    })
}

/// Lift-off margin and force angle of the payload hinges and the base feet.
fn supports(r: &Report, s: &Series) -> Vec<Panel> {
    let which = [
        ("payload hinges", &s.hinges, ViolationKind::PayloadHinges),
        ("base feet", &s.base_supports, ViolationKind::BaseSupports),
    ];
    let mut panels = Vec::new();
    for (name, series, kind) in which {
        let Some(ss) = series else { continue };
        let pts = |v: &[Option<f64>]| {
            s.time_s
                .iter()
                .zip(v)
                .map(|(&t, x)| (t, x.unwrap_or(f64::NAN)))
                .collect()
        };
        for (what, label, y_unit, values) in [
            (
                "lift-off margin (least normal reaction)",
                "lift-off margin".to_string(),
                YUnit::Newton,
                &ss.lift_off_margin_n,
            ),
            (
                "force-angle stability",
                "force-angle stability (deg)".to_string(),
                YUnit::AsLabelled,
                &ss.force_angle_deg,
            ),
        ] {
            panels.push(Panel {
                title: format!("{name}: {what}"),
                x_label: "time (s)".into(),
                x_time: true,
                y_label: label,
                y_unit,
                x_range: time_range(r),
                traces: vec![Trace::line(what, pts(values))],
                levels: vec![Level::limit(0.0, "zero: lifts off or tips")],
                intervals: intervals(r, &[kind], None),
                include_zero: true,
                ..Panel::default()
            });
        }
    }
    panels
}

/// Each DOF's acceleration spectrum (relative to its own peak) on a log frequency axis,
/// with the natural frequencies, half the lowest, and the content frequency.
fn frequencies(input: &CheckInput, title: &str, pass: Option<bool>) -> Result<Chart> {
    let (spectrum, natural) = (
        input.spectrum.expect("checked"),
        input.natural_hz.expect("checked"),
    );
    let lowest = natural.iter().copied().fold(f64::INFINITY, f64::min);
    // Up to twice the highest natural frequency (or four times the content), not the
    // Nyquist frequency of a 1 kHz export.
    let highest = natural.iter().copied().fold(0.0, f64::max);
    let content = input
        .report
        .natural_frequency
        .as_ref()
        .and_then(|n| n.content_hz);
    let nyquist = spectrum.frequencies_hz.last().copied().unwrap_or(1.0);
    let fmax = (2.0 * highest)
        .max(4.0 * content.unwrap_or(0.0))
        .min(nyquist.max(2.0 * highest));
    let fmin = spectrum
        .frequencies_hz
        .get(1)
        .copied()
        .unwrap_or(0.01)
        .min(lowest / 4.0)
        .max(1e-4);
    let p = Panel {
        title: "acceleration spectrum per DOF, relative to its peak".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "relative amplitude".into(),
        x_range: (fmin.log10(), fmax.log10()),
        x_log: true,
        traces: spectrum_traces(spectrum),
        verticals: frequency_marks(&natural, lowest, content),
        include_zero: true,
        ..Panel::default()
    };
    panel::draw(title, pass, &[p], 1, 480)
}

/// One trace per DOF with motion: its spectrum over log10(f), relative to its peak.
fn spectrum_traces(spectrum: &crate::trajectory::spectrum::Spectrum) -> Vec<Trace> {
    crate::ground::pose::Dof::ALL
        .iter()
        .zip(&spectrum.amplitudes)
        .filter_map(|(dof, a)| {
            let peak = a.iter().copied().fold(0.0, f64::max);
            (peak > 0.0).then(|| {
                let pts = spectrum
                    .frequencies_hz
                    .iter()
                    .zip(a)
                    .skip(1)
                    .map(|(&f, &v)| (f.log10(), v / peak))
                    .collect();
                Trace::line(<&str>::from(*dof), pts)
            })
        })
        .collect()
}

/// The natural frequencies, half the lowest, and the content frequency, as verticals.
fn frequency_marks(natural: &[f64; 6], lowest: f64, content: Option<f64>) -> Vec<Level> {
    let mut verticals: Vec<Level> = natural
        .iter()
        .enumerate()
        .map(|(k, &f)| Level {
            value: f.log10(),
            label: if k == 0 {
                "natural frequencies".into()
            } else {
                String::new()
            },
            colour: style::REFERENCE,
        })
        .collect();
    verticals.push(Level::limit(
        (lowest / 2.0).log10(),
        "half the lowest natural frequency",
    ));
    if let Some(c) = content {
        verticals.push(Level {
            value: c.log10(),
            label: "content (99 % of the energy)".into(),
            colour: style::DERATED,
        });
    }
    verticals
}
