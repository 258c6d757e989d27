//! The subcommands apart from `main`'s serve: check, screen, the datasheet, the health
//! check, and the progress bar they show.

pub mod check;
pub mod datasheet;
pub mod healthcheck;
pub mod progress;
pub mod screen;
