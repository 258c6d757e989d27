//! Plain-text rendering of a report, for terminals and logs (`hexguard check --format text`).

use std::fmt::Write;

use crate::check::Report;
use crate::conditioning;

/// The report as a few aligned tables: summary, violations, legs, singularity.
pub fn render(r: &Report) -> String {
    let mut s = String::new();
    let u = r.angle_unit.label();
    let _ = writeln!(s, "{}", r.summary);
    let _ = writeln!(
        s,
        "derivatives: {}",
        serde_json::to_value(r.derivatives)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    );
    for w in &r.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    if !r.violations.is_empty() {
        let _ = writeln!(
            s,
            "\nviolations ({} of {}):",
            r.violations.len(),
            r.violation_count
        );
        let _ = writeln!(
            s,
            "  {:<21} {:<6} {:>10} {:>10} {:>12} {:>10} {:>12} {:>12}  unit",
            "kind", "leg", "start_s", "end_s", "peak", "peak_at_s", "limit", "excess"
        );
        for v in &r.violations {
            let _ = writeln!(
                s,
                "  {:<21} {:<6} {:>10.3} {:>10.3} {:>12.5} {:>10.3} {:>12.5} {:>12.5}  {}{}",
                v.kind.label(),
                v.leg_name.as_deref().unwrap_or("-"),
                v.start_s,
                v.end_s,
                v.peak,
                v.peak_time_s,
                v.limit,
                v.excess,
                v.unit,
                if v.beyond_mechanical_end == Some(true) {
                    "  (past the mechanical end stop)"
                } else {
                    ""
                }
            );
        }
    }
    let _ = writeln!(s, "\nlegs:");
    let _ = writeln!(
        s,
        "  {:<6} {:>21} {:>21} {:>17} {:>19} {:>19}",
        "leg",
        "stroke used [m]",
        "usable [m]",
        "speed / max [m/s]",
        "accel / max [m/s^2]",
        format!("joints base/top [{u}]")
    );
    for l in &r.legs {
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
    if let Some(d) = &r.dynamics {
        let _ = writeln!(s, "\nforces (moving mass {:.1} kg):", d.moving_mass_kg);
        let _ = writeln!(
            s,
            "  {:<6} {:>14} {:>10} {:>14} {:>10} {:>14} {:>14}",
            "leg",
            "max push [N]",
            "at [s]",
            "max pull [N]",
            "at [s]",
            "push cap [N]",
            "pull cap [N]"
        );
        for l in &d.legs {
            let cap = |c: Option<f64>| c.map_or("-".to_string(), |c| format!("{c:.0}"));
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
    let g = &r.singularity;
    let _ = writeln!(
        s,
        "\nsingularity: max condition number {} at t = {:.3} s (limit {})",
        conditioning::format(g.max_condition_number),
        g.max_time_s,
        g.limit
    );
    s
}
