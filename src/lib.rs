//! hexguard: a safety and envelope checker for parallel motion platforms.
//!
//! The physics core (this library) knows nothing of HTTP: `model` validates a platform into
//! an immutable model, `trajectory` turns caller input into sampled coordinates, `kinematics`
//! and `conditioning` compute the legs' state, and `check` runs the monitors over a
//! trajectory. `api` and the binary's CLI are thin shells over these calls.

// NaN must fail every limit check, so comparisons are written `!(x < limit)` on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Coordinates index several parallel arrays (q, q', q'', names) at once.
#![allow(clippy::needless_range_loop)]

pub mod advice;
pub mod api;
pub mod budget;
pub mod ceilings;
pub mod check;
pub mod conditioning;
pub mod description;
pub mod dynamics;
pub mod error;
pub mod feasibility;
pub mod finite;
pub mod forward;
pub mod hinges;
pub mod kinematics;
pub mod machine;
pub mod model;
pub mod pose;
pub mod presets;
pub mod requests;
#[cfg(test)]
mod test_support;
pub mod text;
pub mod tipover;
pub mod trajectory;
pub mod validate;

pub use error::{Error, FieldError, Result};
pub use model::Platform;
