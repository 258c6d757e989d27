//! The service around the library, HTTP apart from what it serves: each call's request and
//! answer types (`requests`), the database (`store`) and the store as the calls' catalog
//! (`store_services`), registering platforms and payloads (`register`), the CPU pool its
//! computations run on (`cpu`), the runner of check jobs (`job_runner`), a check with its
//! charts (`charted`), the summary of many checks (`screening`), text and SVG renderings (`text`, `chart`), RFC 9457 problems
//! (`problem`), and the HTTP shell (`api`), which only reads bodies and writes answers.

pub mod api;
pub mod chart;
pub mod charted;
pub mod cpu;
pub mod job_runner;
pub mod problem;
pub mod register;
pub mod requests;
pub mod screening;
pub mod store;
pub mod store_services;
pub mod text;
