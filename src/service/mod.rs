//! The service around the library: each call's request and answer types (`requests`),
//! the database (`store`) and the store as the calls' catalog (`store_services`), text and
//! SVG renderings (`text`, `chart`), and the HTTP shell (`api`).

pub mod api;
pub mod chart;
pub mod requests;
pub mod store;
pub mod store_services;
pub mod text;
