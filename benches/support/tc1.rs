//! TC1 of the 6x3 report, 60 s at 1 kHz, as the request bodies a motion console would send:
//! shared by the parse benchmark and the load example (`#[path]`-included by both).

use hexguard::description::TrajectoryInput;
use hexguard::model::presets;
use hexguard::trajectory::{Trajectory, TrajectoryLimits};

/// The analytic TC1 definition of `examples/tc1.json`.
pub fn input() -> TrajectoryInput {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/tc1.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// TC1 sampled into rows [t, surge, sway, heave, roll, pitch, yaw] (offsets; s, m, deg).
pub fn rows() -> Vec<[f64; 7]> {
    let model = presets::get("hexapod-6x3").unwrap();
    let tr = Trajectory::from_input(&input(), model, &TrajectoryLimits::default()).unwrap();
    (0..tr.len())
        .map(|i| {
            let mut r = [tr.time_s[i], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            for k in 0..6 {
                let off = tr.q[i][k] - model.neutral[k];
                r[k + 1] = if k >= 3 { off.to_degrees() } else { off };
            }
            r
        })
        .collect()
}

/// The rows as a JSON check request and as CSV text. TC1 continues a motion in progress
/// (the paper's test case starts at speed): the JSON says so, a CSV's query must
/// (`continues_motion=true`), or the start is a velocity step from rest.
pub fn bodies(rows: &[[f64; 7]]) -> (String, String) {
    let json = serde_json::json!({
        "platform": "hexapod-6x3",
        "trajectory": {"continues_motion": true, "rows": rows}
    })
    .to_string();
    let mut csv = String::from("t,surge,sway,heave,roll,pitch,yaw\n");
    for r in rows {
        csv.push_str(
            &r.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(","),
        );
        csv.push('\n');
    }
    (json, csv)
}
