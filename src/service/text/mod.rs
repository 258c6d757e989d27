//! Plain-text rendering of a report, for terminals and logs (`hexguard check --format text`).

use std::fmt::Write;

mod datasheet;
pub mod records;
pub use datasheet::{console_limits, envelope, frequencies, scan};

use crate::analysis::check::{
    DerivativesReport, DynamicsSummary, FeasibilitySummary, HingeSummary, LegDerivatives,
    StatusCounts,
};
use crate::analysis::tipover::{LimitStatus, TipoverReport};
use crate::ground::conditioning;
use crate::service::requests::{NaturalFrequencySummary, Report};

/// The report as a few aligned tables: summary, events (and with `rows` every violation
/// interval), legs, forces, feasibility, hinges, singularity, tip-over limits and advice.
pub fn render(r: &Report, rows: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", r.check.summary);
    let _ = writeln!(s, "derivatives: {}", derivatives(&r.check.derivatives));
    let _ = writeln!(s, "verdict: {}", coverage(&r.check));
    for w in &r.check.warnings {
        let _ = writeln!(s, "warning: {}", w.message);
    }
    events(&mut s, r, rows);
    if rows {
        violations(&mut s, r);
    }
    legs(&mut s, r);
    if let Some(t) = &r.check.tube {
        tube(&mut s, t);
    }
    if let Some(d) = &r.derated {
        let json = serde_json::to_string(d).unwrap_or_default();
        let _ = writeln!(s, "\nlimits derated (options.derate): {json}");
    }
    if let Some(d) = &r.check.dynamics {
        forces(&mut s, d);
    }
    if let Some(f) = r
        .check
        .dynamics
        .as_ref()
        .and_then(|d| d.feasibility.as_ref())
    {
        feasibility(&mut s, f);
    }
    if let Some(h) = r.check.dynamics.as_ref().and_then(|d| d.hinges.as_ref()) {
        hinges(&mut s, h);
    }
    let g = &r.check.singularity;
    let _ = writeln!(
        s,
        "\nsingularity: max condition number {} at t = {:.3} s (limit {})",
        conditioning::format(g.max_condition_number),
        g.max_time_s,
        g.limit
    );
    if let Some(n) = &r.natural_frequency {
        natural_frequency(&mut s, n);
    }
    if let Some(t) = &r.tipover {
        tipover(&mut s, t);
    }
    if let Some(a) = &r.advice {
        let _ = writeln!(s, "\nadvice: {}", a.summary);
    }
    tidy(s)
}

/// The text without the padding that left-aligned last columns leave at line ends (a
/// terminal shows none, a diff and a copy-paste do).
fn tidy(s: String) -> String {
    let mut out = String::with_capacity(s.len());
    for line in s.lines() {
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// "pass; certified (analytic between samples)" or "pass; at samples (checked at samples
/// only: singularity)".
fn coverage(c: &crate::analysis::check::CheckReport) -> String {
    let mut out = c.verdict_text().to_string();
    if let Some(i) = c.coverage.interpolant {
        let _ = write!(
            out,
            " ({} between samples)",
            <&str>::from(i).replace('_', " ")
        );
    }
    if let Some(why) = &c.coverage.reason {
        let _ = write!(out, "; {why}");
    }
    out
}

/// "differenced, smooth to 20 Hz (mean window 0.28 s); leg acceleration noise floor 0.021
/// to 0.024 m/s^2 (three-point: 180 to 200)".
fn derivatives(d: &DerivativesReport) -> String {
    let mut out = <&str>::from(d.source).to_string();
    if let Some(m) = d.method {
        let _ = write!(out, ", {}", <&str>::from(m).replace('_', "-"));
    }
    if let Some(b) = d.bandwidth_hz {
        // Windows of the DOF that move (a constant channel takes the widest, meaninglessly).
        let windows: Vec<f64> = d
            .dofs
            .iter()
            .filter(|x| x.three_point_acceleration_noise_floor > 0.0)
            .filter_map(|x| x.mean_window_s)
            .collect();
        let _ = write!(out, " to {b} Hz");
        if let (Some(lo), Some(hi)) = (
            windows.iter().copied().reduce(f64::min),
            windows.iter().copied().reduce(f64::max),
        ) {
            let _ = write!(out, " (mean windows {lo:.3} to {hi:.3} s)");
        }
    }
    let range = |f: &dyn Fn(&LegDerivatives) -> f64| {
        let lo = d.legs.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = d.legs.iter().map(f).fold(0.0, f64::max);
        format!("{} to {}", sig3(lo), sig3(hi))
    };
    if !d.legs.is_empty() {
        let _ = write!(
            out,
            "; leg acceleration noise floor {} m/s^2 (three-point: {})",
            range(&|l| l.acceleration_noise_floor_m_s2),
            range(&|l| l.three_point_acceleration_noise_floor_m_s2)
        );
    }
    out
}

/// "natural frequency: lowest 19.85 Hz (surge) at t = 1.250 s; content up to 0.50 Hz,
/// below half of it".
fn natural_frequency(s: &mut String, n: &NaturalFrequencySummary) {
    let content = match (n.content_hz, n.content_above_half_frequency) {
        (Some(c), Some(false)) => format!("; content up to {c:.2} Hz, below half of it"),
        (Some(c), _) => format!("; content up to {c:.2} Hz, ABOVE half of it"),
        _ => "; content not known".to_string(),
    };
    let _ = writeln!(
        s,
        "natural frequency: lowest {:.2} Hz ({}) at t = {:.3} s{content}",
        n.lowest_hz,
        <&str>::from(n.dominant),
        n.time_s
    );
}

/// A table number: five decimals for everyday sizes, an exponent beyond them (a numerically
/// singular condition number is 1e12, not 1000000000000.00000).
fn cell(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:.4e}")
    } else {
        format!("{x:.5}")
    }
}

/// Three significant digits, without an exponent for everyday sizes.
fn sig3(x: f64) -> String {
    if x == 0.0 || !(1e-4..1e6).contains(&x.abs()) {
        return format!("{x:.3e}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

/// One line per event: its span, binding limit, worst excess, what drives it, its legs and
/// kinds, and the local remedy the advice found.
fn events(s: &mut String, r: &Report, rows: bool) {
    let c = &r.check;
    if c.events.is_empty() {
        return;
    }
    let hint = if rows {
        ""
    } else {
        "; every interval with --rows or ?rows=true"
    };
    let _ = writeln!(
        s,
        "\nevents ({} from {} violation intervals{hint}):",
        c.events.len(),
        c.violations.len()
    );
    let _ = writeln!(
        s,
        "  {:>3} {:>10} {:>10} {:<21} {:<6} {:>12} {:<6} {:<15} {:>4}  {:<24} remedy",
        "#", "start_s", "end_s", "binding", "leg", "excess", "unit", "driven by", "legs", "kinds"
    );
    for (i, e) in c.events.iter().enumerate() {
        let driver = e.driven_by.as_ref().map_or("-".into(), |d| {
            format!("{} {:.0}%", <&str>::from(d.dof), 100.0 * d.share)
        });
        let kinds: Vec<&str> = e.kinds.iter().map(|k| k.label()).collect();
        let _ = writeln!(
            s,
            "  {:>3} {:>10.3} {:>10.3} {:<21} {:<6} {:>12} {:<6} {:<15} {:>4}  {:<24} {}",
            i + 1,
            e.start_s,
            e.end_s,
            e.binding_kind.label(),
            e.binding_leg.as_deref().unwrap_or("-"),
            cell(e.worst_excess),
            e.unit,
            driver,
            e.legs.len(),
            kinds.join(","),
            remedy(r, i),
        );
    }
}

/// "scale to 29.5% over 39.00..41.19 s", what the advice says for event `i`.
fn remedy(r: &Report, i: usize) -> String {
    use crate::analysis::advice::{AdviceStatus, NoLocalRemedy};
    let Some(a) = r.advice.as_ref() else {
        return "-".into();
    };
    if a.status == AdviceStatus::Incomplete {
        return "advice incomplete".into();
    }
    match a.events.iter().find(|e| e.event == i) {
        Some(e) => match (e.remedy, e.no_remedy) {
            (Some(w), _) => format!(
                "scale to {:.1}% over {:.2}..{:.2} s",
                100.0 * w.scale,
                w.start_s - w.ramp_s,
                w.end_s + w.ramp_s
            ),
            (None, Some(NoLocalRemedy::StartStep)) => "soft start".into(),
            (None, Some(NoLocalRemedy::SpansTheMotion)) => "global scale".into(),
            (None, Some(NoLocalRemedy::TooManyEvents)) => "global scale (many events)".into(),
            (None, _) => "none passes".into(),
        },
        None => "-".into(),
    }
}

fn violations(s: &mut String, r: &Report) {
    if r.check.violations.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\nviolations ({} of {}):",
        r.check.violations.len(),
        r.check.violation_count
    );
    let _ = writeln!(
        s,
        "  {:<21} {:<6} {:>10} {:>10} {:>12} {:>10} {:>12} {:>12}  unit",
        "kind", "leg", "start_s", "end_s", "peak", "peak_at_s", "limit", "excess"
    );
    for v in &r.check.violations {
        let note = if v.between_samples && v.samples == 0 {
            "  (only between samples)".to_string()
        } else if v.between_samples {
            "  (peak between samples)".to_string()
        } else if v.beyond_mechanical_end == Some(true) {
            "  (past the mechanical end stop)".to_string()
        } else if let Some(q) = v.quantity {
            format!("  ({} not computable)", q.label())
        } else {
            v.binding
                .as_deref()
                .map_or(String::new(), |b| format!("  ({b})"))
        };
        let _ = writeln!(
            s,
            "  {:<21} {:<6} {:>10.3} {:>10.3} {:>12} {:>10.3} {:>12} {:>12}  {}{note}",
            v.kind.label(),
            v.leg_name.as_deref().unwrap_or("-"),
            v.start_s,
            v.end_s,
            cell(v.peak),
            v.peak_time_s,
            cell(v.limit),
            cell(v.excess),
            v.unit,
        );
    }
}

fn legs(s: &mut String, r: &Report) {
    let _ = writeln!(s, "\nlegs:");
    let _ = writeln!(
        s,
        "  {:<6} {:>21} {:>21} {:>17} {:>19} {:>19}",
        "leg",
        "stroke used [m]",
        "usable [m]",
        "speed / max [m/s]",
        "accel / max [m/s^2]",
        format!("joints base/top [{}]", r.check.angle_unit.label())
    );
    for l in &r.check.legs {
        let _ = writeln!(
            s,
            "  {:<6} {:>10.4}..{:<9.4} {:>10.4}..{:<9.4} {:>8.3} / {:<6.3} {:>9.3} / {:<7.3} {:>9.2} / {:<7.2}{}",
            l.name,
            l.stroke.min_m,
            l.stroke.max_m,
            l.stroke.usable_min_m,
            l.stroke.usable_max_m,
            l.speed_m_s.value,
            l.speed_m_s.limit.unwrap_or(f64::NAN),
            l.acceleration_m_s2.value,
            l.acceleration_m_s2.limit.unwrap_or(f64::NAN),
            l.base_joint_angle.value,
            l.platform_joint_angle.value,
            if l.actuated { "" } else { "  passive" }
        );
    }
}

/// Per leg limit, where the tracking tube left the least margin.
fn tube(s: &mut String, t: &crate::analysis::check::tube::TubeReport) {
    let json = serde_json::to_string(&t.tracking_error).unwrap_or_default();
    let _ = writeln!(s, "\ntracking tube {json}, least margin left per limit:");
    let _ = writeln!(
        s,
        "  {:<20} {:<6} {:>9} {:>12} {:>12} {:>12} {:>7}  unit",
        "limit", "leg", "at [s]", "commanded", "tube takes", "left", "share"
    );
    for u in &t.limits {
        let share = u.share.map_or("-".into(), |x| format!("{:.1}%", 100.0 * x));
        let _ = writeln!(
            s,
            "  {:<20} {:<6} {:>9.3} {:>12.5} {:>12.5} {:>12.5} {:>7}  {}",
            u.kind.label(),
            u.leg_name,
            u.time_s,
            u.margin_commanded,
            u.allowance,
            u.margin_in_tube,
            share,
            u.unit
        );
    }
    if let Some(c) = &t.condition {
        let _ = writeln!(
            s,
            "  condition number: {} commanded, at most {} in the tube (limit {}) at {:.3} s",
            conditioning::format(c.commanded),
            conditioning::format(c.in_tube),
            c.limit,
            c.time_s
        );
    }
    let partly: Vec<&str> = t.partly_widened.iter().map(|k| k.label()).collect();
    if !partly.is_empty() {
        let _ = writeln!(
            s,
            "  over the tube's accelerations and rates, at the commanded pose and velocity: {}",
            partly.join(", ")
        );
    }
    let only: Vec<&str> = t.commanded_only.iter().map(|k| k.label()).collect();
    if !only.is_empty() {
        let _ = writeln!(s, "  on the commanded motion only: {}", only.join(", "));
    }
}

fn forces(s: &mut String, d: &DynamicsSummary) {
    let _ = writeln!(s, "\nforces (moving mass {:.1} kg):", d.moving_mass_kg);
    let _ = writeln!(
        s,
        "  {:<6} {:>14} {:>10} {:>14} {:>10} {:>14} {:>14}",
        "leg", "max push [N]", "at [s]", "max pull [N]", "at [s]", "push cap [N]", "pull cap [N]"
    );
    let cap = |c: Option<f64>| c.map_or("-".to_string(), |c| format!("{c:.0}"));
    for l in &d.legs {
        let _ = writeln!(
            s,
            "  {:<6} {:>14.1} {:>10.3} {:>14.1} {:>10.3} {:>14} {:>14}{}",
            l.name,
            l.max_push_n,
            l.max_push_time_s,
            l.max_pull_n,
            l.max_pull_time_s,
            cap(l.capacity_push_n),
            cap(l.capacity_pull_n),
            if l.actuated { "" } else { "  passive" }
        );
    }
    for g in &d.gas {
        let _ = writeln!(
            s,
            "  gas {}: {:.3} to {:.3} bar absolute",
            g.group,
            g.min_pressure_pa / 1e5,
            g.max_pressure_pa / 1e5
        );
    }
    if !d.massless_legs.is_empty() {
        let _ = writeln!(
            s,
            "  massless legs (no mass data): {}",
            d.massless_legs.join(", ")
        );
    }
}

fn counts(c: &StatusCounts) -> String {
    c.nonzero()
        .iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn feasibility(s: &mut String, f: &FeasibilitySummary) {
    let _ = writeln!(
        s,
        "\nforce distribution ({} unknowns): {}; solver calls {}",
        f.unknowns,
        counts(&f.samples),
        f.solver_calls
    );
    let margins: Vec<String> = f
        .capacity_margin
        .iter()
        .map(|m| {
            let sign = if m.sign > 0 { "+" } else { "-" };
            match m.min {
                Some(v) => format!("{sign}{} {v:.0} {} at {:.3} s", m.axis, m.unit, m.time_s),
                None => format!("{sign}{} unbounded", m.axis),
            }
        })
        .collect();
    let _ = writeln!(s, "  least capacity margin: {}", margins.join("; "));
}

fn hinges(s: &mut String, h: &HingeSummary) {
    let _ = writeln!(s, "\npayload hinges: {}", counts(&h.samples));
    let _ = writeln!(
        s,
        "  {:<12} {:<8} {:>16} {:>10} {:>16} {:>10} {:>14}",
        "hinge", "kind", "max force [N]", "at [s]", "min normal [N]", "at [s]", "friction use"
    );
    for u in &h.hinges {
        let _ = writeln!(
            s,
            "  {:<12} {:<8} {:>16.1} {:>10.3} {:>16.1} {:>10.3} {:>14}",
            u.name,
            <&str>::from(u.kind),
            u.max_reaction_n,
            u.max_reaction_time_s,
            u.min_normal_n,
            u.min_normal_time_s,
            u.max_friction_use
                .map_or("-".to_string(), |f| format!("{f:.3}"))
        );
    }
    if let Some(m) = h.lift_off_margin_n {
        let _ = writeln!(
            s,
            "  lift-off margin {m:.1} N at t = {:.3} s",
            h.lift_off_margin_time_s
        );
    }
    if let Some(a) = h.min_force_angle_deg {
        let _ = writeln!(
            s,
            "  least force-angle stability {a:.3} deg at t = {:.3} s",
            h.min_force_angle_time_s
        );
    }
}

/// The tip-over limits, and the paper's operator message in plain words when it applies.
pub fn tipover(s: &mut String, t: &TipoverReport) {
    let _ = writeln!(
        s,
        "\ntip-over limits at yaw {:.1} deg (searched to {:.0} deg):",
        t.yaw_deg, t.max_tilt_deg
    );
    for (name, d) in [
        ("roll +", &t.roll_positive),
        ("roll -", &t.roll_negative),
        ("pitch +", &t.pitch_positive),
        ("pitch -", &t.pitch_negative),
    ] {
        let what = match (d.status, d.limit_deg) {
            (LimitStatus::Limited, Some(l)) => format!("{l:.2} deg"),
            (LimitStatus::NotReached, _) => format!("beyond {:.0} deg", t.max_tilt_deg),
            _ => "infeasible at level".to_string(),
        };
        let _ = writeln!(
            s,
            "  {name:<8} {what:<22} {}",
            d.binding.as_ref().map_or("", |b| b.text.as_str())
        );
    }
    if let (Some(l), Some(dir)) = (t.least_limit_deg, t.least_limit_direction_deg) {
        let _ = writeln!(
            s,
            "  least over {} directions: {l:.2} deg towards {dir:.0} deg",
            t.sweep.len()
        );
    }
    if let Some(m) = &t.operator_message {
        let _ = writeln!(s, "  {m}");
    } else if let Some(l) = t.least_limit_deg {
        let first = t
            .sweep
            .iter()
            .find(|d| d.limit_deg == Some(l))
            .and_then(|d| d.binding.as_ref())
            .map(|b| b.text.as_str())
            .unwrap_or("a limit");
        let _ = writeln!(
            s,
            "  Keep the tilt below {l:.2} deg in every direction; beyond it: {first}."
        );
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn table_cells_keep_their_width() {
        assert_eq!(super::cell(1e12), "1.0000e12");
        assert_eq!(super::cell(0.1), "0.10000");
        assert_eq!(super::cell(0.0), "0.00000");
        assert_eq!(super::cell(123456.0), "123456.00000");
    }
}
