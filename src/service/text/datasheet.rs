//! Plain-text datasheet tables (`hexguard envelope`, `frequencies`, `scan`).

use std::fmt::Write;

use crate::analysis::envelope::{Limit, Polygon};
use crate::description::{AngleUnit, Dof6};
use crate::ground::pose::Dof;
use crate::service::requests::{EnvelopeResponse, FrequenciesResponse, ScanResponse};

fn name(d: Dof) -> &'static str {
    d.into()
}

/// "m" or the angle unit for a DOF, with `suffix` ("", "/s", "/s^2").
fn unit(d: Dof, angle: AngleUnit, suffix: &str) -> String {
    let base = if (d as usize) < 3 { "m" } else { angle.label() };
    format!("{base}{suffix}")
}

fn limit(l: &Limit) -> String {
    format!("{:.4}", l.value)
}

fn why(l: &Limit) -> &str {
    l.binding.as_ref().map_or("search end", |b| b.text.as_str())
}

/// The brochure table, the amplitude-frequency chart and the combined polygons' extents.
pub fn envelope(r: &EnvelopeResponse) -> String {
    let mut s = String::new();
    let forces = if r.with_forces {
        "with forces"
    } else {
        "kinematic only"
    };
    let _ = writeln!(
        s,
        "envelope of {} ({forces}), from neutral{}",
        r.platform,
        axes_note(r.axes)
    );
    let _ = writeln!(
        s,
        "{:<6} {:>9} {:>9} {:>10} {:>11}  unit",
        "dof", "+excur", "-excur", "velocity", "accel"
    );
    for d in &r.envelope.dofs {
        let _ = writeln!(
            s,
            "{:<6} {:>9} {:>9} {:>10} {:>11}  {}, {}, {}",
            name(d.dof),
            limit(&d.positive),
            limit(&d.negative),
            limit(&d.max_velocity),
            limit(&d.max_acceleration),
            unit(d.dof, r.angle_unit, ""),
            unit(d.dof, r.angle_unit, "/s"),
            unit(d.dof, r.angle_unit, "/s^2"),
        );
    }
    let _ = writeln!(s, "\nwhat binds:");
    for d in &r.envelope.dofs {
        let _ = writeln!(
            s,
            "  {:<6} +: {}; -: {}; velocity: {}; acceleration: {}",
            name(d.dof),
            why(&d.positive),
            why(&d.negative),
            why(&d.max_velocity),
            why(&d.max_acceleration)
        );
    }
    amplitude_chart(&mut s, r);
    for p in &r.envelope.combined {
        polygon(&mut s, p, r.angle_unit);
    }
    let _ = writeln!(
        s,
        "\n{} poses balanced, {} sinusoid checks run",
        r.envelope.poses_evaluated, r.envelope.checks_run
    );
    super::tidy(s)
}

/// Largest passing amplitude per DOF (rows) and frequency (columns).
fn amplitude_chart(s: &mut String, r: &EnvelopeResponse) {
    let Some(first) = r.envelope.amplitude_frequency.first() else {
        return;
    };
    let _ = write!(
        s,
        "\nlargest sinusoid amplitude (m, {}) at\n{:<6}",
        r.angle_unit.label(),
        "Hz"
    );
    for p in &first.points {
        let _ = write!(s, " {:>8.3}", p.frequency_hz);
    }
    let _ = writeln!(s);
    for chart in &r.envelope.amplitude_frequency {
        let _ = write!(s, "{:<6}", name(chart.dof));
        for p in &chart.points {
            let _ = write!(s, " {:>8.4}", p.amplitude);
        }
        let _ = writeln!(s);
    }
}

/// A combined polygon's extent along each of its DOF.
fn polygon(s: &mut String, p: &Polygon, angle: AngleUnit) {
    let ext = |i: usize| {
        p.vertices
            .iter()
            .map(|v| v[i])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    };
    let (a, b) = (ext(0), ext(1));
    let _ = writeln!(
        s,
        "combined {0}-{1}: {2} vertices; {0} {3:.4} to {4:.4} {5}, {1} {6:.4} to {7:.4} {8}",
        name(p.dofs[0]),
        name(p.dofs[1]),
        p.vertices.len(),
        a.0,
        a.1,
        unit(p.dofs[0], angle, ""),
        b.0,
        b.1,
        unit(p.dofs[1], angle, ""),
    );
}

/// "heave +0.200 m, pitch -3.00 deg" (offsets from neutral), or "neutral".
fn offset(p: &Dof6, unit: AngleUnit) -> String {
    let v = [p.surge, p.sway, p.heave, p.roll, p.pitch, p.yaw];
    let parts: Vec<String> = Dof::ALL
        .iter()
        .zip(v)
        .filter(|(_, x)| *x != 0.0)
        .map(|(&d, x)| match d as usize {
            0..3 => format!("{} {x:+.3} m", name(d)),
            _ => format!("{} {x:+.2} {}", name(d), unit.label()),
        })
        .collect();
    if parts.is_empty() {
        "neutral".to_string()
    } else {
        parts.join(", ")
    }
}

/// The modes of each pose.
pub fn frequencies(r: &FrequenciesResponse) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "natural frequencies of {} (moving mass {:.1} kg){}",
        r.platform,
        r.moving_mass_kg,
        axes_note(r.axes)
    );
    for (i, p) in r.results.iter().enumerate() {
        let _ = writeln!(s, "\npose {}: {}", i + 1, offset(&p.offset, r.angle_unit));
        let _ = writeln!(
            s,
            "  {:>4} {:>10}  {:<6} {:>7}",
            "mode", "Hz", "dof", "share"
        );
        for (j, m) in p.modes.iter().enumerate() {
            let share = m.energy_share[m.dominant as usize];
            let _ = writeln!(
                s,
                "  {:>4} {:>10.3}  {:<6} {:>6.1}%",
                j + 1,
                m.frequency_hz,
                name(m.dominant),
                100.0 * share
            );
        }
    }
    super::tidy(s)
}

/// The worst value of each metric and where it occurs.
pub fn scan(r: &ScanResponse) -> String {
    let mut s = String::new();
    let sc = &r.scan;
    let verdict = if sc.pass { "PASS" } else { "FAIL" };
    let _ = writeln!(
        s,
        "{verdict}: workspace scan of {}: {} grid poses, {} within stroke, {} evaluated{}",
        r.platform,
        sc.grid_poses,
        sc.reachable_poses,
        sc.poses_evaluated,
        axes_note(r.axes)
    );
    let _ = writeln!(
        s,
        "{:<22} {:>10} {:>8} {:>5}  where (surge sway heave m, roll pitch yaw deg)",
        "metric", "worst", "limit", ""
    );
    for w in &sc.worst {
        let limit = w.limit.map_or("-".to_string(), |l| format!("{l:.3}"));
        let pose: Vec<String> = w.pose.iter().map(|x| format!("{x:.3}")).collect();
        let at =
            w.at.as_ref()
                .map_or(String::new(), |a| format!(" ({})", a.text));
        let _ = writeln!(
            s,
            "{:<22} {:>10.4} {:>8} {:>5}  [{}]{at}",
            <&str>::from(w.metric),
            w.value,
            limit,
            if w.pass { "ok" } else { "FAIL" },
            pose.join(", ")
        );
    }
    super::tidy(s)
}

/// The axes said after a heading, when they are not the default z-up ones.
fn axes_note(axes: crate::description::Axes) -> &'static str {
    match axes {
        crate::description::Axes::ZUp => "",
        crate::description::Axes::Aerospace => "; aerospace axes (x forward, y right, z down)",
    }
}

/// The console-limits export (`Accept: text/csv` on `/v1/envelope`, `hexguard envelope
/// --format csv`): per DOF the lowest and highest offset from neutral, the largest speed and
/// acceleration, in the answer's axes and units, for a console's soft limits.
pub fn console_limits(r: &EnvelopeResponse) -> String {
    let mut s = String::from("dof,unit,min,max,max_velocity,max_acceleration\n");
    for d in &r.envelope.dofs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            name(d.dof),
            unit(d.dof, r.angle_unit, ""),
            -d.negative.value + 0.0,
            d.positive.value,
            d.max_velocity.value,
            d.max_acceleration.value
        );
    }
    s
}
