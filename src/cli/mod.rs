//! The datasheet subcommands and the progress bar, apart from `main`'s serve and check.

pub mod datasheet;
pub mod healthcheck;
pub mod progress;
