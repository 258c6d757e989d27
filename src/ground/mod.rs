//! Ground: what every layer stands on, knowing no physics: errors and the `Errors`
//! collector with field paths (`error`), the physical ceiling of every input number
//! (`ceilings`), a computation's time budget and pace (`budget`), the pose conventions
//! (`pose`), condition numbers (`conditioning`), typed warnings (`warning`), the finite-answer
//! guard (`finite_answer`) and one request's extra CPU workers (`workers`).

pub mod budget;
pub(crate) mod ceilings;
pub(crate) mod conditioning;
pub mod error;
pub mod finite_answer;
pub mod pose;
pub mod warning;
pub mod workers;
