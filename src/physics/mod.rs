//! Per-state physics: what the machine needs in one state and whether it can deliver it.
//! The force program (`feasibility`), inverse dynamics (`dynamics`), the payload's hinges
//! and the base's feet (`hinges`), natural frequencies (`frequencies`), forward kinematics
//! (`forward`), the machine a request resolves once (`machine`), the one evaluation of a
//! state every analysis reads (`state`) and the quasi-static balance built on it
//! (`statics`).

pub mod dynamics;
pub mod feasibility;
pub(crate) mod forward;
pub mod frequencies;
pub mod hinges;
pub mod machine;
pub mod state;
pub mod statics;
