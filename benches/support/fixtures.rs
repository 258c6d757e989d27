//! Models and trajectories shared by the feasibility benchmarks.
#![allow(dead_code)] // each benchmark uses a part

use std::borrow::Cow;

use hexguard::description::{ActuatorDescription, AngleUnit};
use hexguard::model::presets::{self, payloads};
use hexguard::model::{Body, Platform};
use hexguard::physics::dynamics::{DynamicsModel, STANDARD_GRAVITY};
use hexguard::physics::machine::Machine;
use hexguard::trajectory::{Trajectory, TrajectoryLimits};

#[allow(dead_code)]
#[path = "tc1.rs"]
mod tc1;

pub fn payload(name: &str) -> Body {
    Body::from_description(&payloads::get(name).unwrap().body, "payload").unwrap()
}

/// The 6x3 top assembly on `platform`, with standard gravity.
pub fn top_assembly(platform: &Platform) -> DynamicsModel {
    DynamicsModel::new(
        platform,
        Some(&payload("6x3-top-assembly")),
        STANDARD_GRAVITY,
        Default::default(),
    )
    .unwrap()
}

/// `platform` with `dm`, its dynamics (no hinges).
pub fn loaded(platform: &Platform, dm: DynamicsModel) -> Machine {
    Machine::with_dynamics(Cow::Owned(platform.clone()), dm, None).unwrap()
}

/// The driven-pneumatics 6x3 whose pneumatic legs may only pull (push capacity 0): the
/// least-squares split has them push at every sample of TC1, so a bound is active at every
/// sample and clarabel runs at every sample, while a distribution within the limits exists
/// (the hydraulic legs alone can carry the load).
pub fn pull_only_pneumatics() -> Platform {
    let mut d = presets::description("hexapod-6x3-driven-pneumatics").unwrap();
    for l in &mut d.legs {
        if matches!(l.actuator, Some(ActuatorDescription::Pneumatic { .. })) {
            l.actuator = Some(ActuatorDescription::Given {
                max_push_n: 0.0,
                max_pull_n: 1e5,
            });
        }
    }
    Platform::from_description(&d).unwrap()
}

/// TC1 (60 s at 1 kHz) on `platform`.
pub fn tc1_on(platform: &Platform) -> (Trajectory, AngleUnit) {
    let input = tc1::input();
    let tr = Trajectory::from_input(&input, platform, &TrajectoryLimits::default()).unwrap();
    (tr, input.angle_unit)
}
