//! hexguard: a safety and envelope checker for parallel motion platforms.
//!
//! The layers, bottom up, each a folder: `ground` (errors, budgets, conventions),
//! `description` (what a caller sends), `model` (the validated platform, its kinematics,
//! the presets), `trajectory` (sampled motion with its derivatives), `physics` (one machine
//! state: forces, distribution, supports, frequencies), `analysis` (checks, tip-over,
//! envelope, scan over many states) and `service` (the calls, the store, text and charts,
//! the HTTP shell). The physics knows nothing of HTTP; the binary's CLI and the HTTP API
//! are thin shells over `service::requests`. ARCHITECTURE.md has the map; `tests/layers.rs`
//! holds the code to it.

// NaN must fail every limit check, so comparisons are written `!(x < limit)` on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Coordinates index several parallel arrays (q, q', q'', names) at once.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod description;
pub mod ground;
pub mod model;
pub mod physics;
pub mod service;
#[cfg(test)]
mod test_support;
pub mod trajectory;

pub use ground::error::{Error, FieldError, Result};
pub use model::Platform;
