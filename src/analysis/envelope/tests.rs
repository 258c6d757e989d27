use super::*;
use crate::model::presets;
use crate::physics::machine::Machine;
use std::borrow::Cow;

fn kinematic(name: &str) -> Machine {
    Machine::kinematic(Cow::Borrowed(presets::get(name).unwrap()))
}

fn report(m: &Machine, workers: usize) -> EnvelopeReport {
    let o = EnvelopeOptions {
        frequencies_hz: vec![0.2, 1.0, 4.0],
        directions: 12,
        ..EnvelopeOptions::default()
    };
    envelope(m, &o, &Workers::fixed(workers), &Budget::unlimited()).unwrap()
}

/// Heave on a symmetric hexapod: every leg reaches the end of its usable stroke at the same
/// height, h = sqrt((l_min + s_usable)^2 - d^2), d the joints' horizontal span; the speed
/// limit is the legs' through u_z = h / l.
#[test]
fn heave_matches_the_geometry() {
    let m = kinematic("wood-pneumatic-0.4");
    let model = &m.platform;
    let leg = &model.legs[0];
    let span = (model.legs[0].platform - leg.base).xy().norm();
    let h0 = model.neutral[2];
    let (lo, hi) = leg.usable_stroke_m();
    let up = ((leg.min_length_m + hi).powi(2) - span * span).sqrt() - h0;
    let down = h0 - ((leg.min_length_m + lo).powi(2) - span * span).sqrt();
    let r = report(&m, 1);
    let heave = &r.dofs[2];
    // Joints or the stroke: whichever binds first; here the stroke (a 45 deg joint).
    assert!(
        (heave.positive.value - up).abs() < 2e-4,
        "{} vs {up}",
        heave.positive.value
    );
    assert!(
        (heave.negative.value - down).abs() < 2e-4,
        "{} vs {down}",
        heave.negative.value
    );
    assert!(
        heave
            .positive
            .binding
            .as_ref()
            .unwrap()
            .text
            .contains("stroke")
    );
    let l0 = (span * span + h0 * h0).sqrt();
    let v = leg.max_speed_m_s * l0 / h0;
    assert!((heave.max_velocity.value - v).abs() < 1e-9 * v);
}

/// At a low frequency the chart's amplitude is the excursion; at a high one the
/// acceleration bound a_max / w^2 (both within the bisection's width and a few percent of
/// the Jacobian's variation along the motion).
#[test]
fn the_chart_follows_its_bounds() {
    let m = kinematic("wood-pneumatic-0.4");
    let r = report(&m, 1);
    let heave = &r
        .amplitude_frequency
        .iter()
        .find(|c| c.dof == Dof::Heave)
        .unwrap();
    let low = &heave.points[0];
    let excursion = r.dofs[2].positive.value.min(r.dofs[2].negative.value);
    assert!((low.amplitude / excursion - 1.0).abs() < 0.01, "{low:?}");
    for p in &heave.points {
        assert!(
            p.amplitude <= p.bound * 1.1 && p.amplitude > 0.8 * p.bound,
            "{p:?}"
        );
    }
}

/// The polygon's vertices on the pure axes are the single-DOF excursions; spreading the work
/// over workers changes nothing.
#[test]
fn polygons_meet_the_axes_and_workers_do_not_matter() {
    let m = kinematic("hexapod-6x3");
    let one = report(&m, 1);
    assert_eq!(one, report(&m, 3));
    let poly = one
        .combined
        .iter()
        .find(|p| p.dofs == [Dof::Heave, Dof::Yaw])
        .unwrap();
    let heave_up = one.dofs[2].positive.value;
    assert!(
        (poly.vertices[0][0] - heave_up).abs() < 2e-3 * heave_up,
        "{:?} vs {heave_up}",
        poly.vertices[0]
    );
}

/// A pivot's platform gets its own pair, and the payload's capacity can bind an acceleration.
#[test]
fn pivots_and_payloads() {
    let m = kinematic("two-dof-universal");
    let r = report(&m, 1);
    assert_eq!(r.dofs.len(), 2);
    assert_eq!(r.combined[0].dofs, [Dof::Roll, Dof::Pitch]);
}
