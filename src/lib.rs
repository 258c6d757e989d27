//! hexguard: a safety and envelope checker for parallel motion platforms.
//!
//! The physics core (this library) knows nothing of HTTP: `description` holds what a caller
//! sends, `validate` turns a platform description into the immutable `model`, `trajectory`
//! samples the motion, `kinematics`, `dynamics`, `feasibility` and `hinges` compute each
//! sample, and `check` runs the monitors over a trajectory on a `machine`. `requests` answers
//! each call; `api` and the binary's CLI are thin shells over it. ARCHITECTURE.md has the
//! map.

// NaN must fail every limit check, so comparisons are written `!(x < limit)` on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Coordinates index several parallel arrays (q, q', q'', names) at once.
#![allow(clippy::needless_range_loop)]

pub(crate) mod advice;
pub mod api;
pub mod budget;
pub(crate) mod ceilings;
pub mod chart;
pub mod check;
pub(crate) mod conditioning;
pub mod description;
pub mod dynamics;
pub mod envelope;
pub mod error;
pub mod feasibility;
pub mod finite;
pub(crate) mod forward;
pub mod frequencies;
pub mod hinges;
pub mod kinematics;
pub mod machine;
pub mod model;
pub mod pose;
pub mod presets;
pub mod requests;
pub mod scan;
pub mod site;
pub mod state;
pub mod statics;
pub mod store;
#[cfg(test)]
mod test_support;
pub mod text;
pub mod tipover;
pub mod trajectory;
pub(crate) mod validate;
pub mod warning;
pub mod workers;

pub use error::{Error, FieldError, Result};
pub use model::Platform;
