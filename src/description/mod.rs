//! Every input type a caller sends, as plain data: serde and the OpenAPI schema, SI units with
//! the unit in every field name, attitude angles in degrees. Nothing here computes; the
//! modules that consume a type validate it (`model` the platform, `trajectory` the motion,
//! `hinges` the supports, `dynamics` the wrenches). Imports nothing of the crate.

mod body;
mod chart;
mod hinge;
mod leg;
mod platform;
mod pose;
mod rows;
mod trajectory;
mod wrench;

pub use body::BodyDescription;
pub use chart::ChartKind;
pub use hinge::{HingeDescription, HingeType, up};
pub use leg::{
    ActuatorDescription, FrictionDescription, JointDescription, JointKind, LegDescription,
    LegMassDescription, LegPartDescription, StiffnessDescription,
};
pub use platform::{
    BaseSupportsDescription, GasGroupDescription, HydraulicSupplyDescription, PivotDescription,
    PivotKind, PlatformDescription, PoseDescription, SymmetricLayout, default_singularity_limit,
};
pub use pose::{Dof6, PoseInput};
pub use rows::{FlatRows, RowBounds, WIDTHS, within_bounds};
pub use trajectory::{
    AnalyticTrajectory, AngleUnit, Axes, DerivativeMethod, DerivativeOptions, DofMotion, RampShape,
    Sinusoid, SoftStart, TrajectoryInput, default_bandwidth_hz,
};
pub use wrench::{WrenchDescription, WrenchSeries};

/// Standard atmosphere (Pa): the default ambient and exhaust pressure.
pub fn atmosphere_pa() -> f64 {
    101_325.0
}
