//! HTTP shell (axum).
