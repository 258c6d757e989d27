//! The datasheet's charts: the amplitude-frequency envelope per DOF and the combined-DOF
//! polygons of `/v1/envelope`.

use super::panel::{self, Level, Mark, Panel, Trace};
use super::{Chart, ChartKind, style};
use crate::analysis::envelope::EnvelopeReport;
use crate::ground::error::{Error, Result};

/// Unit of DOF `dof` in the datasheet (m or deg).
fn unit(dof: crate::ground::pose::Dof) -> &'static str {
    if (dof as usize) < 3 { "m" } else { "deg" }
}

/// Draw chart `kind` of a datasheet for `platform`; an error naming `field` when the
/// datasheet has no such part.
pub fn for_envelope(
    platform: &str,
    e: &EnvelopeReport,
    kind: ChartKind,
    field: &str,
) -> Result<Chart> {
    match kind {
        ChartKind::Envelope if !e.amplitude_frequency.is_empty() => panel::draw(
            &format!(
                "{platform} - amplitude-frequency envelope per DOF (sinusoid x = A sin 2 pi f t)"
            ),
            None,
            &amplitudes(e),
            3,
            360,
        ),
        ChartKind::Polygons if !e.combined.is_empty() => {
            let cols = e.combined.len().min(3);
            panel::draw(
                &format!("{platform} - combined-DOF envelope"),
                None,
                &polygons(e),
                cols,
                420,
            )
        }
        ChartKind::Envelope | ChartKind::Polygons => Err(Error::invalid(
            field,
            "this datasheet has no such part: ask for envelope.frequencies_hz (the chart) or envelope.pairs",
        )),
        _ => Err(Error::invalid(field, "a check's chart: POST /v1/check")),
    }
}

fn amplitudes(e: &EnvelopeReport) -> Vec<Panel> {
    e.amplitude_frequency
        .iter()
        .map(|c| {
            let f =
                |g: &dyn Fn(&crate::analysis::envelope::AmplitudePoint) -> f64| -> Vec<(f64, f64)> {
                    c.points
                        .iter()
                        .map(|p| (p.frequency_hz.log10(), g(p)))
                        .collect()
                };
            let (lo, hi) = c
                .points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.frequency_hz), b.max(p.frequency_hz))
                });
            let name: &str = c.dof.into();
            Panel {
                title: name.to_string(),
                x_label: "frequency (Hz)".into(),
                y_label: format!("amplitude ({})", unit(c.dof)),
                x_range: (lo.log10() - 0.05, hi.log10() + 0.05),
                x_log: true,
                y_log_when_wide: true,
                traces: vec![
                    Trace {
                        name: "largest passing amplitude".into(),
                        points: f(&|p| p.amplitude),
                        mark: Mark::Line,
                        colour: None,
                    },
                    Trace {
                        name: "datasheet bound".into(),
                        points: f(&|p| p.bound),
                        mark: Mark::Line,
                        colour: Some(style::REFERENCE),
                    },
                ],
                include_zero: true,
                ..Panel::default()
            }
        })
        .collect()
}

fn polygons(e: &EnvelopeReport) -> Vec<Panel> {
    e.combined
        .iter()
        .map(|p| {
            let (a, b): (&str, &str) = (p.dofs[0].into(), p.dofs[1].into());
            let mut pts: Vec<(f64, f64)> = p.vertices.iter().map(|v| (v[0], v[1])).collect();
            pts.extend(pts.first().copied());
            let (lo, hi) = pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| {
                    (l.min(q.0), h.max(q.0))
                });
            let pad = (hi - lo).abs().max(1e-6) * 0.08;
            Panel {
                title: format!("{a} and {b}"),
                x_label: format!("{a} ({})", unit(p.dofs[0])),
                y_label: format!("{b} ({})", unit(p.dofs[1])),
                x_range: (lo - pad, hi + pad),
                traces: vec![Trace {
                    name: "reachable boundary".into(),
                    points: pts,
                    mark: Mark::Line,
                    colour: Some(style::LIMIT),
                }],
                levels: vec![Level {
                    value: 0.0,
                    label: String::new(),
                    colour: style::MARGIN,
                }],
                include_zero: true,
                ..Panel::default()
            }
        })
        .collect()
}
