//! Analyses over trajectories and sets of states, each reading the per-state evaluation:
//! the check and its monitors (`check`), tip-over limits (`tipover`), the advice for a
//! failing trajectory (`advice`), the datasheet's envelope (`envelope`) and the workspace
//! scan (`scan`).

pub(crate) mod advice;
pub mod check;
pub mod envelope;
pub mod scan;
pub mod tipover;
